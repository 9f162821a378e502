//! Shells that mix flat (VM) and curved (BVM) faces: the tied vertices' gradients, Jacobian and
//! Hessian against finite differences of the energy as a function of the free vertices alone; an
//! all-flat mesh is the VM at every level; a bubbly pentagon among flat hexagons lies between the
//! BVM and the VM.

use crate::common::{converging_spec, lagrangian_gradient};
use bubbly::bvm::energy::Evaluator;
use bubbly::bvm::hessian::Hessian;
use bubbly::bvm::{BvmMesh, CellSet, SharedFace};
use bubbly::pipeline::{RunOptions, RunSpec, run_observed};
use bubbly::shell::build::SplitMix64;
use bubbly::shell::caspar_klug;

/// (2,0) with its hexagons flat, refined `refine` times, the free vertices moved by up to ±0.02.
fn perturbed_hybrid(refine: usize, kappa: f64, shared: SharedFace) -> BvmMesh {
    let shell = caspar_klug(2, 0, 0.9, 0.8).unwrap();
    let mut m = BvmMesh::from_shell(&shell).unwrap();
    let flat = CellSet::Hexagons.members(&m.neighbours()).unwrap();
    m.set_flat_cells(&flat, shared).unwrap();
    m.set_kappa(kappa).unwrap();
    for _ in 0..refine {
        m.refine();
    }
    let mut rng = SplitMix64::new(11);
    for v in m.x.iter_mut() {
        *v += 0.04 * (rng.uniform() - 0.5);
    }
    m.sync_ties();
    m
}

/// The free coordinates of a mesh (3 per untied vertex).
fn free_coords(m: &BvmMesh) -> Vec<usize> {
    let t = m.ties();
    (0..m.x.len()).filter(|&i| !t.is_tied(i / 3)).collect()
}

fn every_kth(v: &[usize], k: usize) -> Vec<usize> {
    v.iter().copied().step_by(k).collect()
}

#[test]
fn tied_vertices_fold_gradients_jacobian_and_hessian() {
    for shared in [SharedFace::Flat, SharedFace::Curved] {
        for (refine, kappa) in [(1, 0.0), (2, 0.0), (1, 0.8)] {
            let m = perturbed_hybrid(refine, kappa, shared);
            let ties = m.ties();
            assert!(ties.vert.len() > 100, "{} tied vertices", ties.vert.len());
            let ev = Evaluator::new(&m);
            let n = m.x.len();
            let mut g = vec![0.0; n];
            let parts = ev.energy(&m, &m.x, Some(&mut g));
            if kappa > 0.0 {
                assert!(parts.bending > 1e-4, "bending {}", parts.bending);
            }
            // Tied coordinates carry nothing; moving one changes nothing.
            for &v in &ties.vert {
                assert_eq!(&g[3 * v..3 * v + 3], &[0.0; 3]);
            }
            let mut shifted = m.x.clone();
            shifted[3 * ties.vert[0]] += 0.3;
            assert_eq!(ev.energy(&m, &shifted, None), parts);
            let coords = every_kth(&free_coords(&m), 7);
            let h = 1e-6;
            let gmax = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let mut err: f64 = 0.0;
            let mut xp = m.x.clone();
            for &i in &coords {
                xp[i] = m.x[i] + h;
                let ep = ev.energy(&m, &xp, None).total();
                xp[i] = m.x[i] - h;
                let em = ev.energy(&m, &xp, None).total();
                xp[i] = m.x[i];
                err = err.max(((ep - em) / (2.0 * h) - g[i]).abs());
            }
            assert!(
                err <= 1e-7 * gmax,
                "{shared:?} level {refine} κ {kappa}: gradient {err:e}"
            );

            // Volume Jacobian, folded onto the masters.
            let nb = m.bodies.len();
            let mut vols = vec![0.0; nb];
            let mut jac = vec![[0.0; 3]; ev.jac_vert.len()];
            ev.volumes(&m, &m.x, &mut vols, Some(&mut jac));
            let mut dense = vec![vec![0.0; n]; nb];
            for b in 0..nb {
                for e in ev.jac_off[b]..ev.jac_off[b + 1] {
                    for a in 0..3 {
                        dense[b][3 * ev.jac_vert[e] + a] += jac[e][a];
                    }
                }
            }
            let mut verr: f64 = 0.0;
            let (mut vp, mut vm) = (vec![0.0; nb], vec![0.0; nb]);
            for &i in &coords {
                xp[i] = m.x[i] + h;
                ev.volumes(&m, &xp, &mut vp, None);
                xp[i] = m.x[i] - h;
                ev.volumes(&m, &xp, &mut vm, None);
                xp[i] = m.x[i];
                for b in 0..nb {
                    verr = verr.max(((vp[b] - vm[b]) / (2.0 * h) - dense[b][i]).abs());
                }
            }
            assert!(verr <= 1e-8, "{shared:?} level {refine}: Jacobian {verr:e}");

            // Hessian of the Lagrangian E − λ·V against differences of its folded gradient.
            let lambda: Vec<f64> = (0..nb).map(|b| 0.3 + 0.01 * b as f64).collect();
            let lgrad = |x: &[f64]| lagrangian_gradient(&ev, &m, &lambda, x);
            let mut hess = Hessian::new(&m, &ev);
            hess.assemble(&m, &ev, &m.x, 1.0, &lambda);
            let hh = 1e-5;
            let mut herr: f64 = 0.0;
            let mut hmax: f64 = 0.0;
            for &j in every_kth(&coords, 5).iter() {
                xp[j] = m.x[j] + hh;
                let gp = lgrad(&xp);
                xp[j] = m.x[j] - hh;
                let gm = lgrad(&xp);
                xp[j] = m.x[j];
                for i in 0..n {
                    let fd = (gp[i] - gm[i]) / (2.0 * hh);
                    let an = hess.entry(i, j);
                    hmax = hmax.max(an.abs());
                    herr = herr.max((fd - an).abs());
                }
            }
            assert!(hmax > 0.1);
            assert!(
                herr <= 1e-5 * hmax,
                "{shared:?} level {refine} κ {kappa}: Hessian {herr:e} of {hmax}"
            );
        }
    }
}

#[test]
fn an_all_flat_mesh_is_the_vm_at_every_level() {
    let shell = caspar_klug(2, 0, 0.9, 0.8).unwrap();
    let e_vm = bubbly::shell::energy::energy(&shell, &shell.x);
    let mut m = BvmMesh::from_shell(&shell).unwrap();
    m.set_flat_cells(&vec![true; m.n_cells()], SharedFace::Flat)
        .unwrap();
    let nv = m.n_vertices();
    for level in 0..3 {
        let e = bubbly::bvm::energy::energy(&m, &m.x);
        assert!(
            (e - e_vm).abs() <= 1e-12 * e_vm,
            "level {level}: {e} vs {e_vm}"
        );
        // Nothing to refine: every face is a fan, every junction between flat faces.
        assert_eq!(m.n_vertices(), nv);
        m.refine();
    }
    // Made flat only at level 0.
    let mut r = BvmMesh::from_shell(&shell).unwrap();
    r.refine();
    assert!(
        r.set_flat_cells(&vec![true; r.n_cells()], SharedFace::Flat)
            .is_err()
    );
}

fn spec(flat: CellSet, level: usize) -> RunSpec {
    let mut s = converging_spec(2, 0.9, level);
    s.flat = flat;
    s
}

#[test]
fn a_bubbly_pentagon_among_flat_hexagons_lies_between_the_bvm_and_the_vm() {
    let level = 2;
    let hybrid = run_observed(
        &spec(CellSet::Hexagons, level),
        &RunOptions::default(),
        &mut |_| {},
    )
    .unwrap();
    assert!(hybrid.result.converged, "{}", hybrid.result.message);
    let bvm = run_observed(
        &spec(CellSet::None, level),
        &RunOptions::default(),
        &mut |_| {},
    )
    .unwrap();
    assert!(bvm.result.converged, "{}", bvm.result.message);
    let (e_h, e_b, e_v) = (
        hybrid.result.bvm.energy,
        bvm.result.bvm.energy,
        hybrid.result.vm_side().unwrap().energy,
    );
    assert!(e_b < e_h && e_h < e_v, "BVM {e_b}, hybrid {e_h}, VM {e_v}");
    // The hexagons' faces have no free points: every vertex a corner or tied.
    let m = &hybrid.mesh;
    let ties = m.ties();
    let n = m.neighbours();
    let jn = m.junction_neighbours();
    for (pi, p) in m.polygons.iter().enumerate() {
        let hex = p.cells.iter().flatten().any(|&c| n[c] == 6);
        if !hex {
            continue;
        }
        assert!(p.flat, "polygon {pi} of a hexagon is curved");
        for v in m.polygon_vertices(pi) {
            assert!(
                ties.is_tied(v) || jn[v].len() > 2,
                "polygon {pi}: vertex {v} is free"
            );
        }
    }
    // The pentagons did refine: curved faces have interior points.
    assert!(m.interior_of.iter().flatten().any(|&p| !m.polygons[p].flat));
}

/// The (1,1) shell at level 1, hexagons stiffened by κ_if (continuation in κ_if, fan centres
/// averaged at level 0), or with flat hexagons: (energy, mean pentagon δ/2 in degrees).
fn stiffened(kappa: f64, flat: bool) -> (f64, f64) {
    let mut s = converging_spec(1, 0.9, 1);
    s.shell = bubbly::pipeline::ShellSpec::CasparKlug { t1: 1, t2: 1 };
    s.tangential = bubbly::pipeline::Tangential::EveryLevel;
    if flat {
        s.flat = CellSet::Hexagons;
    } else {
        s.kappa = kappa;
        s.bending_cells = CellSet::Hexagons;
        // Start one decade below κ_if = 1 whatever κ_if is.
        s.bending_ramp = kappa.log10().round() as u32 + 1;
    }
    let r = run_observed(&s, &RunOptions::default(), &mut |_| {}).unwrap();
    assert!(r.result.converged, "κ_if {kappa}: {}", r.result.message);
    assert!(r.result.levels.iter().all(|l| l.grad_norm <= 1e-6));
    let p: Vec<f64> = r
        .result
        .bvm
        .cells
        .iter()
        .filter(|c| c.neighbours == 5)
        .map(|c| c.half_angle_deg)
        .collect();
    assert_eq!(p.len(), 12);
    (r.result.bvm.energy, p.iter().sum::<f64>() / 12.0)
}

/// Stiffening the hexagons' interfaces converges, and converges in κ_if: energy and pentagon
/// shape change ~10x less per decade of κ_if. But its limit is not the flat-hexagon shell: as
/// κ_if → ∞ a face tends to zero mean curvature (a minimal surface spanning junctions that still
/// curve), while a flat face also keeps its junctions straight (measured at (1,1), level 1: E
/// 114.186 / 114.201 / 114.203 at κ_if = 10 / 100 / 1000 against 116.002 flat; pentagon δ/2
/// 35.4° against 31.3°). So κ_if-stiffened hexagons are the paper's reading of "VM cells", not
/// the VM's (docs/shells.md, "Bending by continuation").
#[test]
fn stiffened_hexagons_converge_in_kappa_to_minimal_faces_not_to_flat_ones() {
    let runs: Vec<(f64, f64)> = [10.0, 100.0, 1000.0]
        .iter()
        .map(|&k| stiffened(k, false))
        .collect();
    let (e_flat, d_flat) = stiffened(0.0, true);
    println!("κ_if 10, 100, 1000: {runs:?}; flat hexagons: ({e_flat}, {d_flat})");
    let de: Vec<f64> = runs.windows(2).map(|w| w[1].0 - w[0].0).collect();
    let dd: Vec<f64> = runs.windows(2).map(|w| w[1].1 - w[0].1).collect();
    // Monotone in κ_if: stiffer faces cost more and bulge the pentagon a little further.
    assert!(de.iter().all(|&d| d > 0.0), "energy steps {de:?}");
    assert!(
        de[1] < 0.2 * de[0] && dd[1].abs() < 0.2 * dd[0].abs(),
        "no convergence in κ_if: energy steps {de:?}, δ/2 steps {dd:?}"
    );
    // The limit stays apart from the flat-hexagon shell, by far more than the last step.
    let (e_inf, d_inf) = runs[2];
    assert!(e_flat - e_inf > 100.0 * de[1], "{e_flat} vs {e_inf}");
    assert!((d_inf - d_flat).abs() > 2.0, "{d_flat}° vs {d_inf}°");
}

#[test]
fn bending_ramp_stages_end_at_full_kappa() {
    let mut s = RunSpec::new(
        bubbly::pipeline::ShellSpec::CasparKlug { t1: 2, t2: 0 },
        0.9,
        1,
    );
    assert_eq!(s.bending_scales(), vec![1.0]);
    s.bending_ramp = 2;
    // No bending: nothing to ramp.
    assert_eq!(s.bending_scales(), vec![1.0]);
    s.kappa = 5.0;
    let sc = s.bending_scales();
    assert_eq!(sc.len(), 3);
    assert_eq!(sc[2], 1.0);
    assert!((sc[0] - 0.01).abs() < 1e-15 && (sc[1] - 0.1).abs() < 1e-15);
    s.bending_ramp = 7;
    assert!(s.check().is_err());
}

/// Newton on a flat-hexagon shell takes its own steps: a hexagon's volume constraint has only the
/// cell's corners as unknowns, and an elimination order that put it before all of them met an exact
/// zero pivot in every factorisation (the solver then crept on its fallback: 29 / 27 / 67 steps per
/// level here, 148 / 137 / 221 on the (4,0)). With each such constraint behind its unknowns every
/// level converges in a handful of Newton steps (13 / 6 / 6, level 0's summed over its contraction
/// rounds).
#[test]
fn newton_on_flat_hexagons_converges_in_few_steps() {
    let mut s = spec(CellSet::Hexagons, 2);
    s.method = bubbly::pipeline::Method::Newton;
    let run = run_observed(&s, &RunOptions::default(), &mut |_| {}).unwrap();
    assert!(run.result.converged, "{}", run.result.message);
    let steps: Vec<usize> = run.result.levels.iter().map(|l| l.iterations).collect();
    assert_eq!(steps.len(), 3);
    assert!(
        steps.iter().all(|&n| n <= 15),
        "Newton steps per level {steps:?}"
    );
}

/// Continuation from flat faces (`RunSpec::flat_below`): (2,0), κ_if = 5 on the hexagons, whose
/// faces are flat at level 0 and curved from level 1. Making a converged flat mesh curved moves
/// nothing (same energy without bending); level 0 is the flat-hexagons shell's; level 1 converges
/// with every face curved and the hexagons' faces refined.
#[test]
fn a_flat_start_turns_curved_before_it_is_refined() {
    let mut flat = spec(CellSet::Hexagons, 0);
    flat.method = bubbly::pipeline::Method::Newton;
    flat.tangential = bubbly::pipeline::Tangential::EveryLevel;
    let f = run_observed(&flat, &RunOptions::default(), &mut |_| {}).unwrap();
    assert!(f.result.converged, "{}", f.result.message);
    // Unflattening a converged flat mesh keeps its energy (κ_if = 0: no bending appears).
    let mut m = f.mesh.clone();
    let before = Evaluator::new(&m).energy(&m, &m.x, None).total();
    m.set_flat_cells(&vec![false; m.n_cells()], SharedFace::Flat)
        .unwrap();
    assert!(!m.has_flat());
    let after = Evaluator::new(&m).energy(&m, &m.x, None).total();
    assert!(
        (after - before).abs() <= 1e-12 * before,
        "{before} → {after}"
    );

    let mut s = flat.clone();
    s.level = 1;
    s.flat_below = Some(1);
    s.kappa = 5.0;
    s.bending_cells = CellSet::Hexagons;
    // The CLI's defaults for a flat start: κ_if at once, 60 Newton steps per averaged round.
    s.bending_defaults();
    assert_eq!((s.bending_ramp, s.round_steps), (0, Some(60)));
    let r = run_observed(&s, &RunOptions::default(), &mut |_| {}).unwrap();
    assert!(r.result.converged, "{}", r.result.message);
    let l = &r.result.levels;
    assert_eq!(l.len(), 2);
    assert!(
        (l[0].energy - f.result.bvm.energy).abs() <= 1e-10 * l[0].energy,
        "level 0 {} against the flat shell's {}",
        l[0].energy,
        f.result.bvm.energy
    );
    assert!(l[1].grad_norm <= 1e-6, "|p| = {}", l[1].grad_norm);
    let m = &r.mesh;
    assert!(!m.has_flat(), "a face stayed flat");
    assert!(m.has_bending());
    let n = m.neighbours();
    let hex_interior = m.interior_of.iter().flatten().any(|&p| {
        m.polygons[p].kind != bubbly::bvm::mesh::FaceKind::Lateral
            && m.polygons[p].cells.iter().flatten().all(|&c| n[c] == 6)
    });
    assert!(hex_interior, "the hexagons' faces have no free points");
    // flat_below must name a refined level of the run.
    s.flat_below = Some(2);
    assert!(s.check().is_err());
    s.flat_below = Some(0);
    assert!(s.check().is_err());
}

/// A cell set reads from its serialised form, the CLI's text and a bare list (Python's), and
/// writes as before (cache keys unchanged); a bad one names what it expects.
#[test]
fn cell_sets_read_from_names_text_and_lists() {
    let read = |j: &str| serde_json::from_str::<CellSet>(j);
    let list = CellSet::Cells(vec![0, 7, 12]);
    assert_eq!(read(r#""hexagons""#).unwrap(), CellSet::Hexagons);
    assert_eq!(read(r#""non-pentagons""#).unwrap(), CellSet::NonPentagons);
    assert_eq!(read(r#""0,7,12""#).unwrap(), list);
    assert_eq!(read("[0, 7, 12]").unwrap(), list);
    assert_eq!(read(r#"{"cells": [0, 7, 12]}"#).unwrap(), list);
    assert_eq!(
        serde_json::to_string(&list).unwrap(),
        r#"{"cells":[0,7,12]}"#
    );
    assert_eq!(
        serde_json::to_string(&CellSet::Hexagons).unwrap(),
        r#""hexagons""#
    );
    for (bad, says) in [
        (r#""hexagon""#, "cell indices like 0,7,12"),
        ("[0, -1]", "-1"),
        ("3", "cell indices like 0,7,12"),
        (r#"{"cell": [1]}"#, "cells"),
    ] {
        let e = read(bad).unwrap_err().to_string();
        assert!(e.contains(says), "{bad}: {e}");
    }
}

/// A flat start's result rebuilds to the mesh the run ended with: without a stored mesh (no
/// contraction) `pipeline::rebuild` turns the flat faces curved before the refinement to
/// `flat_below`, as the run did (the quick extrusion figure failed on a run without contractions:
/// 4932 stored positions against a rebuilt mesh of 1812).
#[test]
fn a_flat_start_without_contractions_rebuilds_to_its_final_mesh() {
    let mut s = spec(CellSet::Hexagons, 1);
    s.collapses = false;
    s.flat_below = Some(1);
    s.max_iter = 30;
    s.stop_unconverged = false;
    let r = run_observed(&s, &RunOptions::default(), &mut |_| {}).unwrap();
    assert!(r.result.mesh.is_none(), "no contraction, so no stored mesh");
    assert_eq!(r.result.levels.len(), 2);
    let (_, back) = bubbly::pipeline::rebuild(&r.result).unwrap();
    assert!(!back.has_flat());
    assert_eq!(back.facets.len(), r.mesh.facets.len());
    assert_eq!(back.x, r.mesh.x);
    let e = |m: &BvmMesh| Evaluator::new(m).energy(m, &m.x, None).total();
    assert_eq!(e(&back), e(&r.mesh));
}
