//! Readers: a BVM mesh written as a Surface Evolver datafile (any level, with a lumen, curved) and
//! read back has the same energy and body volumes (1e-12) and the same structure (level,
//! polygons, junctions); a JSON that stores a mesh gives it back; a malformed file names its line.

use bubbly::bvm::BvmMesh;
use bubbly::bvm::energy::{Evaluator, volumes};
use bubbly::bvm::io::{fe_string, read_fe, read_json, read_vtp, vtp_string};
use bubbly::bvm::mesh::FaceKind;
use bubbly::bvm::scutoid::{multicellular_vertices, split_vertex};
use bubbly::shell::caspar_klug;

use crate::common as bvm_common;

fn check_round_trip(m: &BvmMesh, what: &str) -> BvmMesh {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.fe");
    std::fs::write(&path, fe_string(m)).unwrap();
    let imp = read_fe(&path).unwrap();
    let mut back = imp.mesh;
    assert!(
        !imp.flat,
        "{what}: a perturbed mesh is not a VM configuration"
    );
    assert_eq!(imp.scale, 1.0);
    // The datafile's bending and line-tension quantities are not read: a run sets its own.
    back.set_kappa(m.kappa).unwrap();
    back.set_line_tension(m.line_tension).unwrap();
    assert_eq!(back.level, m.level, "{what}: level");
    assert_eq!(back.n_corners, m.n_corners, "{what}: corners");
    assert_eq!(back.facets.len(), m.facets.len());
    assert_eq!(back.polygons.len(), m.polygons.len());
    assert_eq!(back.bodies.len(), m.bodies.len());
    assert_eq!(
        back.junctions.len(),
        m.junctions.len(),
        "{what}: junction edges"
    );
    assert_eq!(
        back.interior_of.iter().filter(|p| p.is_some()).count(),
        m.interior_of.iter().filter(|p| p.is_some()).count(),
        "{what}: interior points"
    );
    assert_eq!(back.neighbours(), m.neighbours());
    for (a, b) in back.bodies.iter().zip(&m.bodies) {
        assert_eq!(a.kind, b.kind);
        assert!(
            (a.target - b.target).abs() <= 1e-12 * b.target,
            "{what}: targets"
        );
    }
    let e0 = Evaluator::new(m).energy(m, &m.x, None);
    let e1 = Evaluator::new(&back).energy(&back, &back.x, None);
    let rel = (e1.total() - e0.total()).abs() / e0.total();
    println!(
        "{what}: energy {:.15} -> {:.15} (rel {rel:.1e}), bending {:.3e} -> {:.3e}",
        e0.total(),
        e1.total(),
        e0.bending,
        e1.bending
    );
    assert!(rel <= 1e-12, "{what}: {e0:?} vs {e1:?}");
    let (v0, v1) = (volumes(m, &m.x), volumes(&back, &back.x));
    let dv = v0
        .iter()
        .zip(&v1)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    println!("{what}: max body volume difference {dv:.1e}");
    assert!(dv <= 1e-12, "{what}: volumes differ by {dv}");
    // The corners' VM shell has the mesh's corner positions.
    let shell = imp.shell.as_ref().expect("a monolayer has its VM shell");
    assert_eq!(shell.x[..], back.x[..6 * back.n_corners]);
    back
}

#[test]
fn fe_round_trip_keeps_energy_and_volumes() {
    for refine in [0, 1, 2] {
        let m = bvm_common::perturbed_1_1(0.7, 0.3, true, refine, 5);
        check_round_trip(
            &m,
            &format!("(1,1) lumen, bending, line tension, level {refine}"),
        );
    }
    // No lumen: apical and basal faces told apart by their orientation.
    let shell = caspar_klug(2, 0, 0.9, 0.9).unwrap();
    let mut m = BvmMesh::from_shell(&shell).unwrap();
    m.set_cell_tensions(3, 0.4, 1.3).unwrap();
    m.refine();
    let mut rng = bubbly::shell::build::SplitMix64::new(9);
    for v in m.x.iter_mut() {
        *v += 0.02 * (rng.uniform() - 0.5);
    }
    let back = check_round_trip(&m, "(2,0) level 1, no lumen");
    let t = |mesh: &BvmMesh| -> Vec<f64> { mesh.polygons.iter().map(|p| p.tension).collect() };
    assert_eq!(t(&back), t(&m), "per-polygon tensions");
}

#[test]
fn a_vm_level0_file_is_flat() {
    let shell = caspar_klug(2, 0, 0.9, 0.9).unwrap();
    let m = BvmMesh::from_shell(&shell).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.fe");
    std::fs::write(&path, fe_string(&m)).unwrap();
    assert!(read_fe(&path).unwrap().flat);
}

#[test]
fn json_mesh_round_trip() {
    let m = bvm_common::perturbed_1_1(0.0, 0.0, true, 1, 3);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.json");
    std::fs::write(&path, serde_json::to_string(&m).unwrap()).unwrap();
    assert_eq!(read_json(&path).unwrap(), Some(m.clone()));
    std::fs::write(
        &path,
        format!("{{\"mesh\": {}}}", serde_json::to_string(&m).unwrap()),
    )
    .unwrap();
    assert_eq!(read_json(&path).unwrap(), Some(m));
    std::fs::write(&path, "{\"shell_cells\": []}").unwrap();
    assert_eq!(read_json(&path).unwrap(), None);
    std::fs::write(&path, "{\"mesh\": {\"x\": 3}}").unwrap();
    let e = read_json(&path).unwrap_err();
    assert!(e.to_string().contains("m.json"), "{e}");
}

#[test]
fn malformed_bvm_fe_names_the_line() {
    let m = bvm_common::perturbed_1_1(0.0, 0.0, false, 1, 3);
    let text = fe_string(&m);
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    // A face whose tension differs from the rest of its interface.
    let f = lines.iter().position(|l| l == "faces").unwrap() + 2;
    lines[f] = lines[f].replace("tension", "tension 0.123 density");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.fe");
    std::fs::write(&path, lines.join("\n")).unwrap();
    let e = read_fe(&path).unwrap_err();
    println!("{e}");
    assert_eq!(e.line, Some(f + 1), "{e}");
    assert!(e.to_string().contains("same interface"), "{e}");
}

/// A polygon as data that does not depend on the polygon numbering: kind, cells, corner cycle
/// (rotated to start at its smallest vertex).
fn polygon_keys(m: &BvmMesh) -> Vec<(u8, [Option<usize>; 2], Vec<usize>)> {
    let mut keys: Vec<_> = m
        .polygons
        .iter()
        .map(|p| {
            let k = match p.kind {
                FaceKind::Apical => 0,
                FaceKind::Basal => 1,
                FaceKind::Lateral => 2,
            };
            let i = (0..p.corners.len()).min_by_key(|&i| p.corners[i]).unwrap();
            let mut c = p.corners.clone();
            c.rotate_left(i);
            (k, p.cells, c)
        })
        .collect();
    keys.sort();
    keys
}

fn sorted_junctions(m: &BvmMesh) -> Vec<([usize; 2], bool)> {
    let mut j: Vec<_> = m
        .junctions
        .iter()
        .map(|&([a, b], basal)| ([a.min(b), a.max(b)], basal))
        .collect();
    j.sort_unstable();
    j
}

/// A cell complex that is no VM shell: the 40-cell random shell's fixed-topology minimum (its
/// contracted junctions merged corners), a few scutoid splits, refined once, with a lumen,
/// bending and line tension.
fn scutoid_complex() -> BvmMesh {
    let (mut m, _) = crate::scutoid::random_40_fixed(2);
    let mut splits = 0;
    for (v, side, cells) in multicellular_vertices(&m) {
        let k = cells.len();
        if splits < 3 && split_vertex(&mut m, v, side, [cells[0], cells[2 % k]], 0.05).is_ok() {
            splits += 1;
        }
    }
    assert!(splits >= 2, "{splits} splits");
    assert_eq!(m.open_body_edges(), 0);
    m.refine();
    m.add_lumen(0.9).unwrap();
    m.set_kappa(0.5).unwrap();
    m.set_line_tension(0.2).unwrap();
    m
}

#[test]
fn a_scutoid_complex_round_trips_through_fe_vtp_and_json() {
    let m = scutoid_complex();
    let e0 = Evaluator::new(&m).energy(&m, &m.x, None);
    assert!(e0.bending > 0.0 && e0.line > 0.0, "{e0:?}");
    let v0 = volumes(&m, &m.x);
    let dir = tempfile::tempdir().unwrap();
    let (fe, vtp, json) = (
        dir.path().join("m.fe"),
        dir.path().join("m.vtp"),
        dir.path().join("m.json"),
    );
    std::fs::write(&fe, fe_string(&m)).unwrap();
    std::fs::write(&vtp, vtp_string(&m)).unwrap();
    std::fs::write(&json, serde_json::to_string(&m).unwrap()).unwrap();
    let from_fe = read_fe(&fe).unwrap();
    let from_vtp = read_vtp(&vtp).unwrap();
    // Merged corners and one-sided neighbours pair into no VM shell: the files are read as the
    // complex they are.
    assert!(from_fe.shell.is_none() && from_vtp.shell.is_none());
    let from_json = read_json(&json).unwrap().unwrap();
    for (what, mut back) in [
        ("fe", from_fe.mesh),
        ("vtp", from_vtp.mesh),
        ("json", from_json),
    ] {
        back.set_kappa(m.kappa).unwrap();
        back.set_line_tension(m.line_tension).unwrap();
        assert_eq!(back.level, m.level, "{what}");
        assert_eq!(back.n_corners, m.n_corners, "{what}");
        // 17 digits: every position bit for bit, in the mesh's own numbering.
        assert_eq!(back.x, m.x, "{what}");
        assert_eq!(back.facets.len(), m.facets.len(), "{what}");
        // (Refinement stores some junction pairs unsorted; a reader sorts them.)
        assert_eq!(sorted_junctions(&back), sorted_junctions(&m), "{what}");
        let (kb, km) = (polygon_keys(&back), polygon_keys(&m));
        for (a, b) in kb.iter().zip(&km) {
            assert_eq!(a, b, "{what}: polygon");
        }
        assert_eq!(kb.len(), km.len(), "{what}: polygons");
        assert_eq!(
            back.interior_of
                .iter()
                .map(Option::is_some)
                .collect::<Vec<_>>(),
            m.interior_of
                .iter()
                .map(Option::is_some)
                .collect::<Vec<_>>(),
            "{what}"
        );
        assert_eq!(back.bodies, m.bodies, "{what}");
        let e1 = Evaluator::new(&back).energy(&back, &back.x, None);
        let rel = (e1.total() - e0.total()).abs() / e0.total();
        println!(
            "{what}: energy {:.15} -> {:.15} (rel {rel:.1e})",
            e0.total(),
            e1.total()
        );
        assert!(rel <= 1e-12, "{what}: {e0:?} vs {e1:?}");
        let dv = volumes(&back, &back.x)
            .iter()
            .zip(&v0)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(dv <= 1e-12, "{what}: volumes differ by {dv}");
    }
}

#[test]
fn a_malformed_bvm_vtp_names_the_array_and_the_line() {
    let m = scutoid_complex();
    let text = vtp_string(&m);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.vtp");
    // An array the reader needs, missing.
    std::fs::write(&path, text.replace("Name=\"body_in\"", "Name=\"other\"")).unwrap();
    let e = read_vtp(&path).unwrap_err().to_string();
    assert!(e.contains("m.vtp") && e.contains("'body_in'"), "{e}");
    // A triangle that bounds no body: the line of its body_out value.
    let lines: Vec<&str> = text.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.contains("Name=\"body_out\""))
        .unwrap()
        + 1;
    let mut bad: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    let inn = lines
        .iter()
        .position(|l| l.contains("Name=\"body_in\""))
        .unwrap()
        + 1;
    bad[at] = "          -1".into();
    bad[inn] = "          -1".into();
    std::fs::write(&path, bad.join("\n")).unwrap();
    let e = read_vtp(&path).unwrap_err();
    assert_eq!(e.line, Some(at + 1), "{e}");
    assert!(e.to_string().contains("bounds no body"), "{e}");
}

/// A bubbly cell among VM cells (the arbiter's model (a)): the flat faces are marked in the .fe
/// (`bubbly_flat 1`) and the .vtp (`flat`), so they read back flat, with their tied points, and
/// the energy and every polygon's flatness are the mesh's. (Unmarked, they read back curved: the
/// same start relaxes to another minimum.)
#[test]
fn flat_faces_round_trip_through_fe_and_vtp() {
    let shell = caspar_klug(2, 0, 0.9, 0.9).unwrap();
    let mut m = BvmMesh::from_shell(&shell).unwrap();
    let flat: Vec<bool> = m.neighbours().iter().map(|&n| n == 6).collect();
    m.set_flat_cells(&flat, Default::default()).unwrap();
    m.refine();
    let mut rng = bubbly::shell::build::SplitMix64::new(4);
    for v in m.x.iter_mut() {
        *v += 0.02 * (rng.uniform() - 0.5);
    }
    m.sync_ties();
    let n_flat = m.polygons.iter().filter(|p| p.flat).count();
    assert!(n_flat > 0 && n_flat < m.polygons.len());
    let dir = tempfile::tempdir().unwrap();
    let (fe, vtp) = (dir.path().join("m.fe"), dir.path().join("m.vtp"));
    std::fs::write(&fe, fe_string(&m)).unwrap();
    std::fs::write(&vtp, vtp_string(&m)).unwrap();
    let flags = |mesh: &BvmMesh| -> Vec<bool> { mesh.polygons.iter().map(|p| p.flat).collect() };
    let e0 = Evaluator::new(&m).energy(&m, &m.x, None).total();
    for (what, back) in [
        ("fe", read_fe(&fe).unwrap().mesh),
        ("vtp", read_vtp(&vtp).unwrap().mesh),
    ] {
        assert_eq!(back.level, 1, "{what}");
        assert_eq!(back.n_vertices(), m.n_vertices(), "{what}");
        // Polygons may come back in another order: compare flatness per (kind, cells, corners).
        let flat_keys = |mesh: &BvmMesh| -> Vec<(u8, [Option<usize>; 2], Vec<usize>)> {
            let mut only = mesh.clone();
            only.polygons.retain(|p| p.flat);
            polygon_keys(&only)
        };
        assert_eq!(
            flags(&back).iter().filter(|&&f| f).count(),
            n_flat,
            "{what}"
        );
        assert_eq!(flat_keys(&back), flat_keys(&m), "{what}: flat polygons");
        let e1 = Evaluator::new(&back).energy(&back, &back.x, None).total();
        assert!((e1 - e0).abs() <= 1e-12 * e0, "{what}: energy {e0} -> {e1}");
        // The tied points are where their ties put them.
        let mut synced = back.clone();
        synced.sync_ties();
        let moved = synced
            .x
            .iter()
            .zip(&back.x)
            .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
        assert!(moved <= 1e-12, "{what}: tied points off by {moved}");
    }
}
