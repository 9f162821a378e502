//! `Motion::Normal`: interface-interior vertices move only along their star normal, fixed at the
//! start of each `minimise` call (Surface Evolver's `hessian_normal`). Checks: the displacement of
//! every interior vertex is parallel to its start normal; at a converged Normal minimum the
//! restricted gradient is balanced by the pressures, and finite differences of the energy along
//! allowed directions match the analytic gradient; one free cell still tends to the sphere with
//! h² convergence; the (2,0) shell at Γ = 0.6 (levels 0–2) measured against the free-vertex run.
//!
//! Measured (`cargo run --release --example bvm_measure -- normal-vs-free` and `-- normal-alternation`,
//! 2-core machine, 2026-12-13), (2,0) shell at Γ = 0.6, each level
//! refined from the free L-BFGS minimum of the level below:
//! - one Normal call from the refined mesh is NOT a good discretisation: level 1 converges
//!   (Newton 21 steps, |p| 3e-13) but to E = 118.697555 vs the free minimum 118.610812 (7e-4
//!   relative higher; NormalJunctions 118.709748); repeated Normal calls (normals re-solved each
//!   call) stop at 118.697513. At level 2 a Normal call does not converge at all (|p| ~ 0.1–0.5
//!   after 150 s, E ≈ 117.5696–117.5799 vs the free plateau 117.54189) and triangles still
//!   collapse (min area/mean 1e-8): the junction vertices move, the interior ones cannot follow.
//! - alternating free L-BFGS (300 iterations) with a Normal solve does converge at level 2: round
//!   4 of Normal L-BFGS reached |p| = 9.1e-9 at E = 117.541893489 (130 s in all, min area/mean
//!   3e-3), NormalJunctions round 3 |p| = 8.8e-9 at E = 117.541912690 (73 s); the free L-BFGS run
//!   stops at 117.541890176 with |p| = 2.2e-3 after 1500 iterations (min area/mean 2.4e-7).
//!   With Newton for the Normal solves (BVM_METHOD=newton): rounds 1–2 time out (25 s each, min
//!   area/mean 1e-9), rounds 3 and 4 converge in 11 and 7 Newton steps (0.7 s, 0.5 s) to
//!   |p| = 1.6e-11 / 4.6e-12 at E = 117.541903984 / 117.541893152 (55 s in all). The Normal
//!   minimum is not path independent: it falls with every free round, tracking the free plateau
//!   from ~3e-8 relative above it.

use crate::common as bvm_common;

use bubbly::bvm::BvmMesh;
use bubbly::bvm::energy::{Evaluator, energy};
use bubbly::bvm::ladder::{LadderOptions, Tangential, ladder};
use bubbly::bvm::minimise::{Method, Motion, minimise, minimise_moving, richardson};
use bubbly::constrained::SolverOptions;
use bubbly::shell::build::SplitMix64;
use bvm_common::{check_sphere_ladder, cube, sphere_energy};

/// The normals `Motion::Normal` uses at positions x (volume gradient of the first body).
fn normals(m: &BvmMesh, x: &[f64]) -> Vec<Option<[f64; 3]>> {
    let ev = Evaluator::new(m);
    let mut vols = vec![0.0; m.bodies.len()];
    let mut jac = vec![[0.0; 3]; ev.jac_vert.len()];
    ev.volumes(m, x, &mut vols, Some(&mut jac));
    let mut out: Vec<Option<[f64; 3]>> = vec![None; m.n_vertices()];
    for (e, j) in jac.iter().enumerate() {
        let v = ev.jac_vert[e];
        if m.interior_of[v].is_some() && out[v].is_none() {
            let l = (j[0] * j[0] + j[1] * j[1] + j[2] * j[2]).sqrt();
            out[v] = Some([j[0] / l, j[1] / l, j[2] / l]);
        }
    }
    out
}

fn restrict(nrm: &[Option<[f64; 3]>], v: &mut [f64]) {
    for (i, n) in nrm.iter().enumerate() {
        if let Some(n) = n {
            let s = n[0] * v[3 * i] + n[1] * v[3 * i + 1] + n[2] * v[3 * i + 2];
            for a in 0..3 {
                v[3 * i + a] = s * n[a];
            }
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Checks at a converged Normal minimum `m` reached from start positions `x0`.
fn check_minimum(m: &BvmMesh, x0: &[f64], pressures: &[f64], nrm: &[Option<[f64; 3]>]) {
    let n = m.x.len();
    // Interior vertices moved along their start normal only.
    let mut off: f64 = 0.0;
    let mut moved: f64 = 0.0;
    for (v, nv) in nrm.iter().enumerate() {
        if let Some(nv) = nv {
            let d: Vec<f64> = (0..3).map(|a| m.x[3 * v + a] - x0[3 * v + a]).collect();
            let s = dot(&d, nv);
            moved = moved.max(s.abs());
            off = off.max((0..3).map(|a| (d[a] - s * nv[a]).abs()).fold(0.0, f64::max));
        }
    }
    println!("interior displacement: max normal {moved:.3e}, max tangential {off:.1e}");
    assert!(off <= 1e-12, "tangential displacement {off}");
    // Restricted stationarity: P (g − Jᵀ λ) ≈ 0 with the reported pressures.
    let ev = Evaluator::new(m);
    let mut g = vec![0.0; n];
    ev.energy(m, &m.x, Some(&mut g));
    let mut vols = vec![0.0; m.bodies.len()];
    let mut jac = vec![[0.0; 3]; ev.jac_vert.len()];
    ev.volumes(m, &m.x, &mut vols, Some(&mut jac));
    let mut r = g.clone();
    for b in 0..m.bodies.len() {
        for e in ev.jac_off[b]..ev.jac_off[b + 1] {
            let v = ev.jac_vert[e];
            for a in 0..3 {
                r[3 * v + a] -= pressures[b] * jac[e][a];
            }
        }
    }
    restrict(nrm, &mut r);
    let (rn, gn) = (dot(&r, &r).sqrt(), dot(&g, &g).sqrt());
    println!("|P(g - J^T lambda)| = {rn:.2e} (|g| = {gn:.2e})");
    assert!(rn <= 1e-7 * gn.max(1.0));
    // Finite differences of E along random allowed directions match g·d; restricted to the
    // tangent space (J P d = 0 to first order) g·d vanishes at the minimum.
    let mut rng = SplitMix64::new(5);
    for _ in 0..3 {
        let mut d: Vec<f64> = (0..n).map(|_| rng.uniform() - 0.5).collect();
        restrict(nrm, &mut d);
        let t = 1e-5;
        let xp: Vec<f64> = m.x.iter().zip(&d).map(|(x, d)| x + t * d).collect();
        let xm: Vec<f64> = m.x.iter().zip(&d).map(|(x, d)| x - t * d).collect();
        let fd = (energy(m, &xp) - energy(m, &xm)) / (2.0 * t);
        let an = dot(&g, &d);
        println!("allowed direction: FD {fd:.10e}, analytic {an:.10e}");
        assert!((fd - an).abs() <= 1e-6 * an.abs().max(1.0));
    }
}

#[test]
fn normal_motion_is_exact_on_its_subspace_and_stationary_at_its_minimum() {
    // Cube refined twice, relaxed with free vertices at level 1, then with normal motion at 2.
    let mut m = cube(0.9);
    m.refine();
    minimise(&mut m, &SolverOptions::bvm()).unwrap();
    m.refine();
    let x0 = m.x.clone();
    let nrm = normals(&m, &x0);
    assert!(nrm.iter().filter(|n| n.is_some()).count() > 0);
    for method in [Method::Newton, Method::Lbfgs] {
        let mut mm = m.clone();
        let r = minimise_moving(
            &mut mm,
            &SolverOptions {
                method,
                tol: 1e-9,
                ..Default::default()
            },
            Motion::Normal,
        )
        .unwrap();
        println!(
            "{method:?}: E = {:.14}, |p| = {:.2e}, {} iterations, {:.2}s: {}",
            r.energy, r.grad_norm, r.iterations, r.wall_seconds, r.termination
        );
        assert!(r.converged(), "{}", r.termination);
        assert!(r.max_volume_error <= 1e-10);
        check_minimum(&mm, &x0, &r.pressures, &nrm);
    }
}

#[test]
fn one_free_cell_with_normal_motion_tends_to_the_sphere_with_h2_convergence() {
    let gamma = 0.9;
    let mut m = cube(gamma);
    let opts = SolverOptions {
        tol: 1e-9,
        ..Default::default()
    };
    let opts = LadderOptions {
        motion: Motion::Normal,
        ..LadderOptions::new(Tangential::Free, opts)
    };
    let reps = ladder(&mut m, 4, &opts).unwrap();
    let e = check_sphere_ladder(&reps, gamma);
    let sphere = sphere_energy(gamma);
    let rich = richardson(&e);
    println!(
        "Richardson: E_inf - sphere = {:.3e}",
        rich.extrapolated.unwrap() - sphere
    );
}
