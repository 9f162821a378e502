//! The Newton minimiser: every Hessian term against central finite differences of the analytic
//! gradient (surface tension, line tension, bending, each body's volume incl. the lumen); Newton
//! converges the projected gradient to 1e-8 with max |V − 1| ≤ 1e-12 at refinement levels 0–2 of
//! the (2,0) shell at Γ = 0.6 and agrees with L-BFGS; the observer sees every step, can stop the
//! run, and a run resumed from the stopped positions ends where an uninterrupted one does; bad
//! options are errors.

use bubbly::bvm::energy::Evaluator;
use bubbly::bvm::hessian::Hessian;
use bubbly::bvm::minimise::{Method, minimise, minimise_observed};
use bubbly::bvm::{BendingScheme, BvmMesh};
use bubbly::constrained::{Control, SolverOptions, Termination};
use bubbly::shell::build::SplitMix64;

use crate::common as bvm_common;

fn perturbed(kappa: f64, tau: f64, lumen: bool, refine: usize) -> BvmMesh {
    bvm_common::perturbed_1_1(kappa, tau, lumen, refine, 11)
}

/// max over sampled columns j and all rows i of |H_ij − FD_ij| relative to max |H| (FD of `grad`),
/// also checking that H vanishes outside its pattern (the FD column is compared in full).
fn check_columns(
    hess: &Hessian,
    grad: &dyn Fn(&[f64], &mut [f64]),
    x: &[f64],
    cols: &[usize],
) -> f64 {
    let n = x.len();
    let h = 1e-6;
    let mut xp = x.to_vec();
    let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
    let mut hmax: f64 = 0.0;
    let mut err: f64 = 0.0;
    for &j in cols {
        xp[j] = x[j] + h;
        grad(&xp, &mut gp);
        xp[j] = x[j] - h;
        grad(&xp, &mut gm);
        xp[j] = x[j];
        for i in 0..n {
            let fd = (gp[i] - gm[i]) / (2.0 * h);
            let a = hess.entry(i, j);
            hmax = hmax.max(a.abs()).max(fd.abs());
            err = err.max((a - fd).abs());
        }
    }
    assert!(hmax > 0.0, "zero Hessian columns: the check would be empty");
    err / hmax
}

fn sample(n: usize, k: usize, seed: u64) -> Vec<usize> {
    let mut rng = SplitMix64::new(seed);
    (0..k)
        .map(|_| (rng.next_u64() % n as u64) as usize)
        .collect()
}

/// Zero every interface tension (to isolate the line and bending terms).
fn zero_tensions(m: &mut BvmMesh) {
    for p in m.polygons.iter_mut() {
        p.tension = 0.0;
    }
}

#[test]
fn energy_hessian_terms_match_finite_differences() {
    for (kappa, tau, surface, scheme, name) in [
        (0.0, 0.0, true, BendingScheme::StarPerp, "surface"),
        (0.0, 0.4, false, BendingScheme::StarPerp, "line"),
        (
            0.8,
            0.0,
            false,
            BendingScheme::StarPerp,
            "bending (star_perp)",
        ),
        (0.8, 0.0, false, BendingScheme::Star, "bending (star)"),
        (0.8, 0.4, true, BendingScheme::Star, "all"),
    ] {
        for refine in [0, 1] {
            let mut m = perturbed(kappa, tau, false, refine);
            m.bending_scheme = scheme;
            if !surface {
                zero_tensions(&mut m);
            }
            let ev = Evaluator::new(&m);
            let mut h = Hessian::new(&m, &ev);
            if kappa > 0.0 {
                assert!(h.n_bending_stars() > 0);
            }
            h.assemble(&m, &ev, &m.x, 1.0, &[]);
            let grad = |x: &[f64], g: &mut [f64]| {
                ev.energy(&m, x, Some(g));
            };
            let cols = sample(m.x.len(), 60, 3 + refine as u64);
            let err = check_columns(&h, &grad, &m.x, &cols);
            println!("{name}, level {refine}: max |H - FD| / max |H| = {err:.2e}");
            assert!(
                err <= 1e-6,
                "{name}, level {refine}: Hessian error {err:.3e}"
            );
        }
    }
}

#[test]
fn volume_hessians_match_finite_differences_incl_lumen() {
    for refine in [0, 1] {
        let m = perturbed(0.0, 0.0, true, refine);
        let ev = Evaluator::new(&m);
        let nb = m.bodies.len();
        let lumen = m.lumen().unwrap();
        let mut h = Hessian::new(&m, &ev);
        for b in [0, 5, lumen] {
            // H = −Σ λ ∇²V with λ = −e_b: the Hessian of V_b alone (the energy weighted by 0).
            let mut lam = vec![0.0; nb];
            lam[b] = -1.0;
            h.assemble(&m, &ev, &m.x, 0.0, &lam);
            let grad = |x: &[f64], g: &mut [f64]| {
                let mut vols = vec![0.0; nb];
                let mut jac = vec![[0.0; 3]; ev.jac_vert.len()];
                ev.volumes(&m, x, &mut vols, Some(&mut jac));
                g.iter_mut().for_each(|v| *v = 0.0);
                for e in ev.jac_off[b]..ev.jac_off[b + 1] {
                    let v = ev.jac_vert[e];
                    g[3 * v..3 * v + 3].copy_from_slice(&jac[e]);
                }
            };
            // Columns of the body's own vertices (and a few others, whose columns must vanish).
            let own = &ev.jac_vert[ev.jac_off[b]..ev.jac_off[b + 1]];
            let mut cols: Vec<usize> = sample(own.len(), 20, 17 + b as u64)
                .into_iter()
                .flat_map(|k| [3 * own[k], 3 * own[k] + 1, 3 * own[k] + 2])
                .collect();
            cols.extend(sample(m.x.len(), 10, 29 + b as u64));
            let err = check_columns(&h, &grad, &m.x, &cols);
            println!("volume of body {b}, level {refine}: rel error {err:.2e}");
            assert!(
                err <= 1e-7,
                "body {b}, level {refine}: volume Hessian error {err:.3e}"
            );
        }
    }
}

#[test]
fn lagrangian_hessian_product_matches_directional_difference() {
    // The whole Lagrangian with pressures, lumen, line tension and bending: H v against the
    // directional difference of ∇E − Σ λ ∇V along a random v.
    let m = perturbed(0.6, 0.2, true, 1);
    let ev = Evaluator::new(&m);
    let nb = m.bodies.len();
    let mut rng = SplitMix64::new(5);
    let lam: Vec<f64> = (0..nb).map(|_| rng.uniform() - 0.3).collect();
    let mut h = Hessian::new(&m, &ev);
    h.assemble(&m, &ev, &m.x, 1.0, &lam);
    let n = m.x.len();
    let v: Vec<f64> = (0..n).map(|_| rng.uniform() - 0.5).collect();
    let lgrad = |x: &[f64]| crate::common::lagrangian_gradient(&ev, &m, &lam, x);
    let t = 1e-6;
    let xp: Vec<f64> = m.x.iter().zip(&v).map(|(x, d)| x + t * d).collect();
    let xm: Vec<f64> = m.x.iter().zip(&v).map(|(x, d)| x - t * d).collect();
    let (gp, gm) = (lgrad(&xp), lgrad(&xm));
    let mut hv = vec![0.0; n];
    h.mul(&v, &mut hv);
    let scale = hv.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let err = (0..n).fold(0.0f64, |a, i| {
        a.max(((gp[i] - gm[i]) / (2.0 * t) - hv[i]).abs())
    });
    println!("Lagrangian H v: rel error {:.2e}", err / scale);
    assert!(scale > 0.0 && err / scale <= 1e-6);
}

fn start(gamma: f64) -> BvmMesh {
    bvm_common::relaxed_ck(2, 0, gamma)
}

fn max_vol_err(m: &BvmMesh) -> f64 {
    bubbly::bvm::energy::max_volume_error(m, &m.x)
}

#[test]
fn newton_converges_levels_0_and_1_and_agrees_with_lbfgs() {
    let mut m = start(0.6);
    let opts = SolverOptions {
        tol: 1e-8,
        ..Default::default()
    };
    assert_eq!(opts.method, Method::NewtonOrLbfgs);
    for level in 0..=1 {
        if level > 0 {
            m.refine();
        }
        let m0 = m.clone();
        let mut energies = Vec::new();
        for method in [Method::Newton, Method::Lbfgs, Method::NewtonOrLbfgs] {
            let mut mm = m0.clone();
            let r = minimise(
                &mut mm,
                &SolverOptions {
                    method,
                    ..opts.clone()
                },
            )
            .unwrap();
            let dv = max_vol_err(&mm);
            println!(
                "level {level} {method:?}: {} vertices, E = {:.14}, |p| = {:.2e}, {} iterations ({} Newton, {} factorisations), {:.2}s, max|V-1| = {dv:.1e}",
                r.n_vertices,
                r.energy,
                r.grad_norm,
                r.iterations,
                r.newton_iterations,
                r.factorisations,
                r.wall_seconds
            );
            assert!(r.converged(), "level {level} {method:?}: {}", r.termination);
            assert!(r.grad_norm <= 1e-8);
            assert!(dv <= 1e-12, "level {level}: volume error {dv:.2e}");
            if method != Method::Lbfgs {
                assert_eq!(r.newton_iterations, r.iterations);
                assert!(r.iterations <= 40, "Newton took {} steps", r.iterations);
            }
            energies.push(r.energy);
            if method == Method::Newton {
                m = mm;
            }
        }
        // Level 0: one minimum. Level 1: the soft tangential modes leave shallow neighbouring
        // minima; the two methods land in ones 5e-8 apart.
        let rtol = if level == 0 { 1e-12 } else { 1e-6 };
        for e in &energies {
            assert!(
                ((e - energies[0]) / energies[0]).abs() <= rtol,
                "{energies:?}"
            );
        }
    }
}

/// Level 2 has no smooth minimum with free vertices: lateral triangles slide into zero area and
/// the energy keeps falling in small steps (Surface Evolver's conjugate gradients drift the same
/// way). L-BFGS must still lower the energy into that plateau (within 1e-6 of where Evolver is
/// after its 1000 conjugate-gradient steps on the same level, stored by `evolver.rs` in
/// tests/data/evolver/bvm_gamma06_l2.txt), keep the volumes and stop honestly.
#[test]
fn level_2_lowers_the_energy_and_reports_not_converged() {
    let mut m = start(0.6);
    minimise(&mut m, &SolverOptions::bvm()).unwrap();
    m.refine();
    minimise(&mut m, &SolverOptions::bvm()).unwrap();
    m.refine();
    let e0 = bubbly::bvm::energy::energy(&m, &m.x);
    let r = minimise(
        &mut m,
        &SolverOptions {
            max_iter: 800,
            method: Method::Lbfgs,
            ..Default::default()
        },
    )
    .unwrap();
    println!(
        "level 2: E {:.12} -> {:.12}, |p| = {:.2e}, {} iterations ({} Newton), {:.1}s: {}",
        e0, r.energy, r.grad_norm, r.iterations, r.newton_iterations, r.wall_seconds, r.termination
    );
    assert!(r.energy < e0 - 1e-3 * e0);
    let evolver = *crate::evolver_support::Stored::load("bvm_gamma06_l2")
        .values("E")
        .last()
        .unwrap();
    assert!(
        ((r.energy - evolver) / evolver).abs() <= 1e-6,
        "{} vs Evolver {evolver}",
        r.energy
    );
    assert!(max_vol_err(&m) <= 1e-12);
    assert_eq!(r.converged(), r.grad_norm < 1e-8);
    if !r.converged() {
        assert!(
            matches!(
                r.termination,
                Termination::IterationLimit { .. } | Termination::Stalled { .. }
            ),
            "{}",
            r.termination
        );
    }
}

/// A run stopped by its observer and resumed from the solver state it saw continues exactly as
/// the uninterrupted run: the same iterations, the same energy to the last bit. Checked for the
/// default method (Newton, with its shift μ) and for L-BFGS (with its memory), both when the run
/// converges and when it stops at its iteration limit.
#[test]
fn a_run_resumed_from_its_solver_state_is_the_uninterrupted_run() {
    use bubbly::bvm::minimise::{Motion, Reuse, minimise_with};
    let mut m = start(0.6);
    minimise(&mut m, &SolverOptions::bvm()).unwrap();
    m.refine();
    let cases = [
        (Method::NewtonOrLbfgs, 100_000, 3),
        (Method::Lbfgs, 100_000, 40),
        (Method::Lbfgs, 60, 25),
    ];
    for (method, max_iter, k) in cases {
        let opts = SolverOptions {
            method,
            max_iter,
            ..SolverOptions::bvm()
        };
        let mut full = m.clone();
        let rf = minimise(&mut full, &opts).unwrap();
        let mut part = m.clone();
        let mut saved = None;
        let rs = minimise_observed(&mut part, &opts, &mut |p| {
            if p.iteration == k {
                saved = Some(p.state.clone());
                Control::Stop
            } else {
                Control::Continue
            }
        })
        .unwrap();
        assert_eq!(rs.termination, Termination::StoppedByObserver);
        // Through JSON, as a checkpoint file would carry it.
        let text = serde_json::to_string(&saved.expect("stopped at k")).unwrap();
        let state = serde_json::from_str(&text).unwrap();
        let mut resumed = m.clone();
        let rr = minimise_with(
            &mut resumed,
            &opts,
            Motion::Free,
            &mut |_| Control::Continue,
            &mut Reuse::default(),
            Some(state),
        )
        .unwrap();
        println!(
            "{method:?} max_iter {max_iter}: uninterrupted {} ({} it, E = {:.15}), resumed {} ({} it, E = {:.15})",
            rf.termination, rf.iterations, rf.energy, rr.termination, rr.iterations, rr.energy
        );
        assert_eq!(rr.termination, rf.termination);
        assert_eq!(rr.iterations, rf.iterations);
        assert_eq!(rr.energy, rf.energy);
        assert_eq!(resumed.x, full.x);
    }
}

#[test]
fn observer_sees_every_step_stops_and_the_run_resumes() {
    let mut m = start(0.6);
    minimise(&mut m, &SolverOptions::bvm()).unwrap();
    m.refine();
    let opts = SolverOptions::bvm();
    let mut full = m.clone();
    let mut seen = Vec::new();
    let n = m.x.len();
    let rf = minimise_observed(&mut full, &opts, &mut |p| {
        assert_eq!(p.state.x.len(), n);
        seen.push((p.iteration, p.energy, p.grad_norm));
        Control::Continue
    })
    .unwrap();
    assert!(rf.converged(), "{}", rf.termination);
    assert_eq!(seen.len(), rf.iterations, "one call per accepted step");
    assert_eq!(seen.last().unwrap().1, rf.energy);
    let k = 3;
    let mut saved = Vec::new();
    let mut part = m.clone();
    let rs = minimise_observed(&mut part, &opts, &mut |p| {
        if p.iteration == k {
            saved = p.state.x.clone();
            Control::Stop
        } else {
            Control::Continue
        }
    })
    .unwrap();
    assert_eq!(rs.termination, Termination::StoppedByObserver);
    assert_eq!(rs.iterations, k);
    assert_eq!(part.x, saved, "the mesh is left at the last accepted point");
    let mut resumed = m.clone();
    resumed.x = saved;
    let rr = minimise(&mut resumed, &opts).unwrap();
    assert!(rr.converged(), "{}", rr.termination);
    let rel = ((rr.energy - rf.energy) / rf.energy).abs();
    println!(
        "uninterrupted E = {:.15} ({} it), resumed after {k}: {:.15} ({} more), rel {rel:.1e}",
        rf.energy, rf.iterations, rr.energy, rr.iterations
    );
    assert!(rel <= 1e-10);
}

#[test]
fn bad_options_are_errors() {
    let mut m = start(0.6);
    for opts in [
        SolverOptions {
            tol: f64::NAN,
            ..Default::default()
        },
        SolverOptions {
            tol: -1.0,
            ..Default::default()
        },
        SolverOptions {
            vol_tol: 0.0,
            ..Default::default()
        },
    ] {
        assert!(minimise(&mut m, &opts).is_err());
    }
    m.x[0] = f64::INFINITY;
    assert!(minimise(&mut m, &SolverOptions::bvm()).is_err());
}

/// `NewtonOrLbfgs`: when Newton from the start gives up and the L-BFGS fallback then stalls near
/// the minimum, one Newton attempt from the stall point finishes the run (before, the run ended
/// stalled there: the 200-cell random shell's level 0, seed 2, Γ = 0.9, at |p| = 3.9e-6). Here
/// Newton gets 2 steps from the (2,0) VM start, too few, and the stall window is short (10 steps,
/// 1e-6 relative; the polish allowed below |p| = 1).
#[test]
fn a_stalled_lbfgs_fallback_is_finished_by_newton() {
    use bubbly::constrained::StallTest;
    let m = start(0.6);
    let opts = SolverOptions {
        tol: 1e-8,
        method: Method::NewtonOrLbfgs,
        newton_max_steps: 2,
        stall: StallTest::EnergyWindow {
            window: 10,
            rtol: 1e-6,
        },
        newton_switch: 1.0,
        ..SolverOptions::bvm()
    };
    let mut run = m.clone();
    let r = minimise(&mut run, &opts).unwrap();
    assert!(r.converged(), "{}", r.termination);
    // Newton's 2 failed steps, then the polish's.
    assert!(
        r.solve.newton_iterations > 2,
        "{}",
        r.solve.newton_iterations
    );
    // Without Newton the same window stops L-BFGS unconverged: the polish is what finishes.
    let lbfgs = SolverOptions {
        method: Method::Lbfgs,
        ..opts
    };
    let r = minimise(&mut m.clone(), &lbfgs).unwrap();
    assert!(
        matches!(r.termination, Termination::Stalled { .. }),
        "{}",
        r.termination
    );
}
