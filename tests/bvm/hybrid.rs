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
        hybrid.result.vm.energy,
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
