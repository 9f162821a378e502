//! Topology of the BVM mesh: level 0 from a VM shell and each refinement keep a closed,
//! consistently oriented surface per body; every interior edge lies in two facets of one polygon,
//! every junction edge in three polygons (two cells' faces and their lateral face); splitting flat
//! triangles at their midpoints leaves energy and volumes unchanged.

use bubbly::bvm::BvmMesh;
use bubbly::bvm::energy::{energy, volumes};
use bubbly::shell::caspar_klug;
use std::collections::HashMap;

#[test]
fn refinement_keeps_a_closed_oriented_complex() {
    let shell = caspar_klug(1, 1, 0.9, 0.9).unwrap();
    let mut m = BvmMesh::from_shell(&shell).unwrap();
    m.add_lumen(1.0).unwrap();
    let e0 = energy(&m, &m.x);
    let v0 = volumes(&m, &m.x);
    for level in 0..3 {
        assert_eq!(m.level, level);
        // Each body's oriented facets: every directed edge is matched by its reverse.
        for b in 0..m.bodies.len() {
            let mut count: HashMap<(usize, usize), i32> = HashMap::new();
            for (fi, f) in m.facets.iter().enumerate() {
                let [p, q] = m.facet_bodies(fi);
                let sgn = if p == Some(b) {
                    1
                } else if q == Some(b) {
                    -1
                } else {
                    continue;
                };
                for k in 0..3 {
                    let (a, c) = (f.v[k], f.v[(k + 1) % 3]);
                    let key = if sgn > 0 { (a, c) } else { (c, a) };
                    *count.entry(key).or_default() += 1;
                }
            }
            for (&(a, c), &n) in &count {
                assert_eq!(n, 1, "body {b}: directed edge {a}->{c} used {n} times");
                assert_eq!(
                    count.get(&(c, a)),
                    Some(&1),
                    "body {b} not closed at {a}-{c}"
                );
            }
        }
        // Edge multiplicities.
        let mut polys_of_edge: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
        for f in &m.facets {
            for k in 0..3 {
                let (a, c) = (f.v[k], f.v[(k + 1) % 3]);
                polys_of_edge
                    .entry((a.min(c), a.max(c)))
                    .or_default()
                    .push(f.poly);
            }
        }
        let junctions: std::collections::HashSet<(usize, usize)> = m
            .junctions
            .iter()
            .map(|([a, c], _)| (*a.min(c), *a.max(c)))
            .collect();
        for (e, ps) in &polys_of_edge {
            if junctions.contains(e) {
                assert_eq!(ps.len(), 3, "junction edge {e:?} in {} facets", ps.len());
            } else {
                assert_eq!(ps.len(), 2, "interior edge {e:?} in {} facets", ps.len());
                assert_eq!(ps[0], ps[1]);
                assert!(m.interior_of[e.0].is_some() || m.interior_of[e.1].is_some());
            }
        }
        assert_eq!(
            junctions.len(),
            (1 << level) * (2 * shell.laterals.len() + shell.n_corners)
        );
        // Flat start: refinement changes neither energy nor volumes.
        let e = energy(&m, &m.x);
        assert!((e - e0).abs() <= 1e-11 * e0, "level {level}: {e} vs {e0}");
        for (a, b) in volumes(&m, &m.x).iter().zip(&v0) {
            assert!((a - b).abs() <= 1e-11 * b.abs().max(1.0));
        }
        let nf = m.facets.len();
        m.refine();
        assert_eq!(m.facets.len(), 4 * nf);
    }
}

#[test]
fn bad_options_are_errors() {
    let shell = caspar_klug(1, 1, 0.9, 0.9).unwrap();
    let mut m = BvmMesh::from_shell(&shell).unwrap();
    assert!(m.add_lumen(0.0).is_err());
    assert!(m.add_lumen(f64::NAN).is_err());
    assert!(m.set_kappa(-1.0).is_err());
    assert!(m.set_line_tension(f64::INFINITY).is_err());
    assert!(m.set_cell_tensions(10_000, 1.0, 1.0).is_err());
    assert!(m.set_cell_tensions(0, -1.0, 1.0).is_err());
    assert!(m.add_lumen(2.0).is_ok());
    assert!(m.add_lumen(2.0).is_err(), "a second lumen must be refused");
}

/// A failed export is a typed i/o error naming the path, with the OS error as its source, for the
/// VM and the BVM alike (atomic writes onto a directory, plain ones into a missing folder); the
/// atomic writes leave no temporary file behind.
#[test]
fn failed_writes_name_the_path_and_leave_nothing() {
    use bubbly::bvm::BvmError;
    use bubbly::shell::ShellError;
    let shell = caspar_klug(1, 1, 0.9, 0.9).unwrap();
    let m = BvmMesh::from_shell(&shell).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("out.vtp");
    std::fs::create_dir(&target).unwrap();
    let missing = dir.path().join("no").join("such.fe");
    for (p, atomic) in [(&target, true), (&missing, false)] {
        let s = p.to_str().unwrap();
        let (vm, bvm) = if atomic {
            (
                bubbly::shell::io::write_vtp(s, &shell),
                bubbly::bvm::io::write_vtp(s, &m),
            )
        } else {
            (
                bubbly::shell::io::write_fe(s, &shell, false),
                bubbly::bvm::io::write_fe(s, &m),
            )
        };
        let (vm, bvm) = (vm.unwrap_err(), bvm.unwrap_err());
        assert!(
            matches!(&vm, ShellError::Io { path, .. } if path == p),
            "{vm:?}"
        );
        assert!(
            matches!(&bvm, BvmError::Io { path, .. } if path == p),
            "{bvm:?}"
        );
        for e in [&vm as &dyn std::error::Error, &bvm] {
            let msg = e.to_string();
            assert!(msg.starts_with(&format!("cannot write {s}: ")), "{msg}");
            assert!(e.source().is_some(), "{msg}");
        }
    }
    // Only the directory target: no temporary file was left behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}
