//! Regularised minimisation (tangential averaging + normal-motion Newton) at levels ≥ 2: the
//! averaging step moves only tangentially and never moves a VM corner; the regularised minimum is
//! a fixed point (the same energy whatever the number of sweeps per round), a stationary point of
//! the normal-motion problem with healthy triangles, and lies above the free-vertex plateau.
//!
//! Measured (`BVM_SWEEPS=S BVM_LEVEL=L cargo run --release --example bvm_measure --
//! regularised-ladder`, 2-core machine, 2026-12-13), (2,0) at Γ = 0.6, levels 0–1 free Newton
//! (122.128713568, 118.610817824): level 2 regularised E = 117.553042377 (7084 vertices; 85
//! rounds with 1 sweep per round, 21 with 5, 11 with 20 or 40, since the convergence test measures
//! the whole round's non-rigid move; they agree to 2e-12 relative; smallest triangle 0.23 of the
//! mean; 1.00 s with 20 sweeps, idle machine), 9.5e-5 relative above the free plateau 117.54189;
//! level 3 (BVM_LEVEL=3, 20 sweeps, before the round-move test) E = 117.260554615 (29484
//! vertices, 14 rounds, 3.84 s, smallest triangle 0.16 of the mean). Differences 3.518, 1.058,
//! 0.292: ratios 3.33, 3.62.

use crate::common as bvm_common;

use bubbly::bvm::BvmMesh;
use bubbly::bvm::collapse::min_relative_facet_area;
use bubbly::bvm::minimise::{Method, minimise};
use bubbly::bvm::regularise::{
    RegulariseOptions, average_tangentially, minimise_regularised, non_rigid_move,
};
use bubbly::constrained::SolverOptions;
use bvm_common::relaxed_ck;

fn shell_level_2(gamma: f64) -> BvmMesh {
    let mut m = relaxed_ck(2, 0, gamma);
    for _ in 0..2 {
        let r = minimise(&mut m, &SolverOptions::bvm()).unwrap();
        assert!(r.converged(), "{}", r.termination);
        m.refine();
    }
    m
}

fn normal(m: &BvmMesh, v: usize) -> [f64; 3] {
    let mut n = [0.0; 3];
    for f in m.facets.iter().filter(|f| f.v.contains(&v)) {
        let (a, b, c) = (m.pos(f.v[0]), m.pos(f.v[1]), m.pos(f.v[2]));
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        n[0] += u[1] * w[2] - u[2] * w[1];
        n[1] += u[2] * w[0] - u[0] * w[2];
        n[2] += u[0] * w[1] - u[1] * w[0];
    }
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    [n[0] / l, n[1] / l, n[2] / l]
}

#[test]
fn averaging_moves_interior_points_tangentially_and_junction_points_along_their_line() {
    let m0 = shell_level_2(0.9);
    let mut m = m0.clone();
    let moved = average_tangentially(&mut m, 1);
    assert!(moved > 1e-3, "refined midpoints should move, moved {moved}");
    let line = m.junction_neighbours();
    let (mut n_int, mut n_line) = (0, 0);
    for v in 0..m.n_vertices() {
        let (p, q) = (m0.pos(v), m.pos(v));
        let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
        let dl = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if v < m.n_corners {
            assert_eq!(dl, 0.0, "corner {v} moved");
        } else if m.interior_of[v].is_some() {
            let n = normal(&m0, v);
            let dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
            assert!(
                dn.abs() <= 1e-12 * dl.max(1e-300) + 1e-15,
                "vertex {v}: normal part {dn} of {dl}"
            );
            n_int += (dl > 0.0) as usize;
        } else {
            let (a, b) = (m0.pos(line[v][0]), m0.pos(line[v][1]));
            let t = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let tl = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
            let c = [
                d[1] * t[2] - d[2] * t[1],
                d[2] * t[0] - d[0] * t[2],
                d[0] * t[1] - d[1] * t[0],
            ];
            let cl = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            assert!(
                cl <= 1e-12 * tl * dl.max(1e-300) + 1e-15,
                "junction point {v} left its chord"
            );
            n_line += (dl > 0.0) as usize;
        }
    }
    assert!(
        n_int > 100 && n_line > 10,
        "{n_int} interior and {n_line} junction points moved"
    );
}

#[test]
fn the_regularised_minimum_is_a_fixed_point_whatever_the_sweeps() {
    // Γ = 0.6: at 0.9 the pentagons' luminal faces shrink toward a point (a physical collapse).
    let start = shell_level_2(0.6);
    let mut energies = Vec::new();
    for sweeps in [5, 20] {
        let mut m = start.clone();
        let opts = RegulariseOptions {
            sweeps,
            ..Default::default()
        };
        let r = minimise_regularised(&mut m, &opts).unwrap();
        println!(
            "sweeps {sweeps}: E = {:.12}, {} rounds, {:.2}s, min area/mean {:.2e}: {}",
            r.last.energy,
            r.rounds.len(),
            r.wall_seconds,
            min_relative_facet_area(&m),
            r.termination
        );
        assert!(r.converged(), "{}", r.termination);
        assert!(r.last.max_volume_error <= 1e-10);
        assert!(min_relative_facet_area(&m) > 0.05, "triangles degenerate");
        // A fixed point: one more round changes neither positions nor energy.
        let mut again = m.clone();
        let moved = average_tangentially(&mut again, 1);
        assert!(moved < 1e-5, "averaging still moves {moved}");
        energies.push(r.last.energy);
    }
    let rel = (energies[0] - energies[1]).abs() / energies[1];
    assert!(rel < 1e-9, "fixed points differ by {rel:e}");
    // Above the free-vertex plateau (a constrained minimum of the same energy), and close to it.
    let mut free = start.clone();
    let fr = minimise(
        &mut free,
        &SolverOptions {
            method: Method::Lbfgs,
            max_iter: 1500,
            ..Default::default()
        },
    )
    .unwrap();
    // The numbers the module doc and docs/shells.md quote, to the digits they show.
    assert!(
        (energies[1] - 117.553042377).abs() <= 5e-10,
        "regularised level 2: {:.12}",
        energies[1]
    );
    assert!(
        (fr.energy - 117.54189).abs() <= 5e-6,
        "free plateau: {:.8}",
        fr.energy
    );
    let gap = (energies[1] - fr.energy) / fr.energy;
    println!(
        "free L-BFGS plateau {:.12}: regularised {gap:.2e} above",
        fr.energy
    );
    assert!(gap > 0.0 && gap < 1e-3, "gap {gap:e}");
}

#[test]
fn a_rounds_averaging_move_is_the_whole_averagings_not_its_last_sweeps() {
    // From the free level-1 minimum refined: far from the spread the averaging asks for, so its
    // 20 sweeps move the mesh much further than the last of them does.
    let start = shell_level_2(0.6);
    let opts = |max_rounds| RegulariseOptions {
        max_rounds,
        ..Default::default()
    };
    let mut one = start.clone();
    minimise_regularised(&mut one, &opts(1)).unwrap();
    let mut two = start.clone();
    let r = minimise_regularised(&mut two, &opts(2)).unwrap();
    // The second round's averaging, done by hand from the first round's end.
    let mut avg = one.clone();
    let last_sweep = average_tangentially(&mut avg, RegulariseOptions::default().sweeps);
    let largest = (0..avg.n_vertices())
        .map(|v| {
            let (p, q) = (one.pos(v), avg.pos(v));
            ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max)
        / avg.mean_edge(&avg.x);
    let round = &r.rounds[1];
    println!(
        "averaging move {:.3e} (by hand {largest:.3e}), last sweep {:.3e}",
        round.averaging_move, round.max_move
    );
    assert!(
        (round.averaging_move - largest).abs() <= 1e-12 * largest,
        "{} against {largest}",
        round.averaging_move
    );
    assert!((round.max_move - last_sweep).abs() <= 1e-12 * last_sweep);
    assert!(
        round.averaging_move > 10.0 * round.max_move,
        "the whole averaging {} should dwarf its last sweep {}",
        round.averaging_move,
        round.max_move
    );
    assert_eq!(
        r.rounds[0].averaging_move, 0.0,
        "the first round does not average"
    );
}

#[test]
fn non_rigid_move_ignores_rigid_motions_and_sees_deformations() {
    let m = shell_level_2(0.9);
    // A finite angle: the fit is exact, not linearised (a linearised fit leaves ~θ² r = 1e-2 r).
    let (th, t) = (0.1f64, [0.3, -0.2, 0.1]);
    let (c, s) = (th.cos(), th.sin());
    let rotated: Vec<f64> =
        m.x.chunks(3)
            .flat_map(|p| {
                [
                    c * p[0] - s * p[1] + t[0],
                    s * p[0] + c * p[1] + t[1],
                    p[2] + t[2],
                ]
            })
            .collect();
    let r =
        m.x.chunks(3)
            .map(|p| p[0].hypot(p[1]).hypot(p[2]))
            .fold(0.0, f64::max);
    let rigid = non_rigid_move(&m.x, &rotated);
    assert!(rigid < 1e-12 * r, "rigid motion left {rigid:.3e}");
    // A mirror image is no rigid motion.
    let mirrored: Vec<f64> = m.x.chunks(3).flat_map(|p| [-p[0], p[1], p[2]]).collect();
    let d = non_rigid_move(&m.x, &mirrored);
    assert!(d > 0.1 * r, "mirror seen as rigid: {d:.3e}");
    let eps = 1e-3;
    let stretched: Vec<f64> =
        m.x.chunks(3)
            .flat_map(|p| [p[0] * (1.0 + eps), p[1], p[2]])
            .collect();
    let d = non_rigid_move(&m.x, &stretched);
    assert!(
        d > 0.5 * eps * r && d < 1.01 * eps * r,
        "stretch {d:.3e} vs {:.3e}",
        eps * r
    );
}

/// A 40-cell random shell: its level-0 minimum (with collapse handling) refined to level 1 has
/// faces and junction segments that close at the fixed topology. Regularised rounds with collapse
/// handling converge (gradient, shape and energy), at exact volumes; without it the rounds end at
/// the limit with a finite gradient. And the whole shell drifts by a rigid rotation from round to
/// round (no symmetry pins it), which the shape-move test ignores.
/// The 40-cell random shell (seed 3, Γ = 0.9) annealed as a VM, its level 0 converged with
/// contractions, refined once; and that level 0's energy.
fn random_40_level_1() -> (BvmMesh, f64) {
    use bubbly::bvm::collapse::{CollapseOptions, minimise_with_collapses};
    let mut s = bubbly::shell::random_shell(40, 3, 0.9, 0.9).unwrap();
    let (vr, _) =
        bubbly::shell::t1::minimise_with_t1(&mut s, &SolverOptions::vm(), 0.05, 50).unwrap();
    assert!(vr.converged(), "{}", vr.termination);
    let mut m = BvmMesh::from_shell(&s).unwrap();
    let opts = SolverOptions {
        method: Method::Newton,
        ..Default::default()
    };
    let r0 = minimise_with_collapses(&mut m, &opts, &CollapseOptions::default()).unwrap();
    assert!(r0.report.converged(), "{}", r0.report.termination);
    m.refine();
    (m, r0.report.energy)
}

#[test]
fn random_shell_level_1_regularised_with_collapses_converges() {
    use bubbly::bvm::collapse::CollapseOptions;
    use bubbly::bvm::energy::max_volume_error;
    let (mut m, e0) = random_40_level_1();
    let plain = RegulariseOptions {
        max_rounds: 60,
        ..Default::default()
    };
    let mut m_plain = m.clone();
    let rp = minimise_regularised(&mut m_plain, &plain).unwrap();
    let with = RegulariseOptions {
        collapses: Some(CollapseOptions::default()),
        ..plain.clone()
    };
    let r = minimise_regularised(&mut m, &with).unwrap();
    println!(
        "level 1: plain {} (E {:.10}); with collapses {} (E {:.10}, {} collapse rounds)",
        rp.termination, rp.last.energy, r.termination, r.last.energy, r.collapse_rounds
    );
    assert!(
        !rp.converged() && rp.last.grad_norm > 1e-3,
        "{}",
        rp.termination
    );
    assert!(r.converged(), "{}", r.termination);
    assert!(r.collapse_rounds > 0 && r.edges_contracted > 0);
    assert!(r.last.energy < rp.last.energy && r.last.energy < e0);
    let vmax = max_volume_error(&m, &m.x);
    assert!(vmax < 1e-10, "volume error {vmax:.1e}");
}

/// Looking for due contractions after every step of a round's solve (instead of at the round's
/// end) ends the solves that crawl toward a vanishing junction: the same shell's level 1 converges
/// in fewer Newton steps, to a fixed-topology minimum within 1e-5 of the round-end one (which
/// junctions vanish depends on the path, so not the same one). Fails if the check never stops a
/// solve (the same path, the same steps) or stops one it should not (no convergence).
#[test]
fn checking_for_contractions_every_step_converges_in_fewer_steps() {
    use bubbly::bvm::collapse::CollapseOptions;
    use bubbly::bvm::energy::max_volume_error;
    let (start, _) = random_40_level_1();
    let mut runs = Vec::new();
    for every in [0, 1] {
        let mut m = start.clone();
        let opts = RegulariseOptions {
            collapses: Some(CollapseOptions::default()),
            collapse_check_every: every,
            ..Default::default()
        };
        let r = minimise_regularised(&mut m, &opts).unwrap();
        let steps: usize = r.rounds.iter().map(|x| x.iterations).sum();
        println!(
            "check every {every}: {} E {:.10}, {} rounds, {steps} steps, {} edges contracted",
            r.termination,
            r.last.energy,
            r.rounds.len(),
            r.edges_contracted
        );
        assert!(r.converged(), "{}", r.termination);
        assert!(max_volume_error(&m, &m.x) < 1e-10);
        runs.push((r.last.energy, steps));
    }
    let (e_end, steps_end) = runs[0];
    let (e_step, steps_step) = runs[1];
    assert!(
        steps_step * 3 < steps_end * 2,
        "{steps_step} steps against {steps_end}"
    );
    assert!(
        (e_step - e_end).abs() < 1e-5 * e_end,
        "{e_step} against {e_end}"
    );
}

/// Anderson mixing of the rounds changes the path, not the fixed point: the (2,0) shell's level 2
/// (no topology change) reaches the plain rounds' minimum, and in fewer rounds. Fails if the
/// mixing's extrapolation is applied wrongly (it then wanders: a sign error in γ or mixing the
/// ends unaligned with the starts, which the shell's rigid drift turns into a residual that never
/// falls, measured at shape moves of 5e-3 on a 100-cell shell).
#[test]
fn anderson_mixing_reaches_the_same_fixed_point_in_fewer_rounds() {
    let start = shell_level_2(0.6);
    let run = |anderson: usize| {
        let mut m = start.clone();
        let r = minimise_regularised(
            &mut m,
            &RegulariseOptions {
                anderson,
                ..Default::default()
            },
        )
        .unwrap();
        println!(
            "anderson {anderson}: E = {:.12}, {} rounds: {}",
            r.last.energy,
            r.rounds.len(),
            r.termination
        );
        assert!(r.converged(), "{}", r.termination);
        assert!(r.last.max_volume_error <= 1e-10);
        (r.last.energy, r.rounds.len(), m)
    };
    let (e0, n0, m0) = run(0);
    let (e5, n5, m5) = run(5);
    let rel = (e0 - e5).abs() / e0;
    assert!(rel < 1e-10, "fixed points differ by {rel:e}");
    let shape = non_rigid_move(&m0.x, &m5.x) / m0.mean_edge(&m0.x);
    assert!(shape < 1e-4, "shapes differ by {shape:e} of an edge");
    assert!(n5 < n0, "mixing took {n5} rounds, plain {n0}");
}

/// The 100-cell random shell (seed 1, Γ = 0.9): its level 1 under regularised rounds with
/// contractions converges. It drifts by a slow rotation (~2e-2 of an edge per round); with the
/// rigid fit linearised the shape test floored at 1.46e-6 > 1e-6 and the run ended at any round
/// limit (measured: 200 rounds, |p| = 3.6e-7), so the test fails without the exact fit.
#[test]
fn a_drifting_random_shell_converges_at_level_1() {
    use bubbly::bvm::collapse::{CollapseOptions, minimise_with_collapses};
    use bubbly::bvm::energy::max_volume_error;
    let mut s = bubbly::shell::random_shell(100, 1, 0.9, 0.9).unwrap();
    bubbly::shell::t1::minimise_with_t1(&mut s, &SolverOptions::vm(), 0.05, 100).unwrap();
    let mut m = BvmMesh::from_shell(&s).unwrap();
    let opts = SolverOptions {
        tol: 1e-6,
        ..SolverOptions::bvm()
    };
    let copts = CollapseOptions::default();
    let r0 = minimise_with_collapses(&mut m, &opts, &copts).unwrap();
    assert!(r0.report.converged(), "{}", r0.report.solve.termination);
    m.refine();
    let r = minimise_regularised(
        &mut m,
        &RegulariseOptions {
            max_rounds: 400,
            collapses: Some(copts),
            ..Default::default()
        },
    )
    .unwrap();
    println!(
        "level 1: {} E {:.10}, {} rounds ({} with a contraction)",
        r.termination,
        r.last.energy,
        r.rounds.len(),
        r.collapse_rounds
    );
    assert!(r.converged(), "{}", r.termination);
    assert!(r.last.energy < r0.report.solve.energy);
    let vmax = max_volume_error(&m, &m.x);
    assert!(vmax < 1e-10, "volume error {vmax:.1e}");
}

/// Rounds that repeat one unconverged state end as stalled, not at the round limit: the (2,0)
/// shell's level-2 fixed point with a solve tolerance no step can meet (1e-300), so every round's
/// solve stops at its step cap with the energy unchanged. With the test off the same run goes
/// on to its round limit, so the test can fail.
#[test]
fn rounds_that_repeat_an_unconverged_state_stop_as_stalled() {
    use bubbly::constrained::Termination;
    let start = shell_level_2(0.6);
    let run = |stall_rounds: usize| {
        let mut m = start.clone();
        minimise_regularised(
            &mut m,
            &RegulariseOptions {
                inner: SolverOptions {
                    tol: 1e-300,
                    ..RegulariseOptions::default().inner
                },
                max_rounds: 25,
                stall_rounds,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let r = run(5);
    println!("{} after {} rounds", r.termination, r.rounds.len());
    assert!(
        matches!(r.termination, Termination::Stalled { .. }),
        "{}",
        r.termination
    );
    assert!(!r.converged());
    assert!(r.rounds.len() < 25);
    let last: Vec<f64> = r.rounds.iter().rev().take(5).map(|x| x.energy).collect();
    let (lo, hi) = last
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &e| {
            (a.min(e), b.max(e))
        });
    assert!(
        hi - lo <= 1e-11 * hi.abs(),
        "the window's energies span {}",
        hi - lo
    );
    let never = run(0);
    assert!(
        matches!(never.termination, Termination::RoundLimit { rounds: 25 }),
        "{}",
        never.termination
    );
}
