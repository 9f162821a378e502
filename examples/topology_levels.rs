//! Measurement (not a test): a random shell's level 0 under a topology policy (collapses only, or
//! T1 flips then collapses), then level 1 by regularised rounds with collapse handling (round
//! limit decides). Usage: `cargo run --release --example topology_levels -- N SEED GAMMA
//! fixed|t1 ANNEAL(0|1) ROUNDS`. Environment: ROUNDS=1 (print every round), ANDERSON, SWEEPS,
//! STEPS, CHECK_EVERY (the rounds' settings), PULL_RTOL (level 1's contraction threshold), NOZIP=1, TABU=1 (CollapseOptions::zip_lines off, fold_tabu on), TRACE=1 and
//! TRACE_EVERY=k (every step's short junction edges), DUMP=F (the level-1 mesh as JSON), MOVERS=1 (what one more round moves most, its rigid motion removed).
use bubbly::bvm::BvmMesh;
use bubbly::bvm::collapse::{
    CollapseOptions, Collapses, min_relative_facet_area, minimise_changing,
};
use bubbly::bvm::energy::max_volume_error;
use bubbly::bvm::regularise::RegulariseOptions;
use bubbly::bvm::t1::{FlipsThenCollapses, JunctionFlips, T1Options};
use bubbly::constrained::SolverOptions;
use std::time::Instant;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a[1].parse().unwrap();
    let seed: u64 = a[2].parse().unwrap();
    let gamma: f64 = a[3].parse().unwrap();
    let t1 = a[4] == "t1";
    let anneal = a[5] == "1";
    let rounds: usize = a[6].parse().unwrap();
    let clock = Instant::now();
    let mut s = bubbly::shell::random_shell(n, seed, gamma, gamma).unwrap();
    let vm_flips = if anneal {
        bubbly::shell::t1::minimise_with_t1(&mut s, &SolverOptions::vm(), 0.05, 100)
            .unwrap()
            .1
    } else {
        bubbly::shell::minimise::minimise(&mut s, &SolverOptions::vm()).unwrap();
        0
    };
    let mut m = BvmMesh::from_shell(&s).unwrap();
    let opts = SolverOptions {
        tol: 1e-6,
        max_iter: 20_000,
        ..SolverOptions::bvm()
    };
    // NOZIP=1: a face left with two corners is merged into a point, not zipped (both levels).
    let copts = CollapseOptions {
        zip_lines: std::env::var_os("NOZIP").is_none(),
        fold_tabu: std::env::var_os("TABU").is_some(),
        ..CollapseOptions::default()
    };
    let (out, flips, edges, folds) = if t1 {
        let mut ch = FlipsThenCollapses {
            flips: JunctionFlips::new(T1Options::default()),
            collapses: Collapses::new(copts.clone()),
        };
        let out = minimise_changing(&mut m, &opts, &mut ch, copts.max_rounds).unwrap();
        (
            out,
            ch.flips.flips.len(),
            ch.collapses.edges,
            ch.collapses.folds,
        )
    } else {
        let mut ch = Collapses::new(copts.clone());
        let out = minimise_changing(&mut m, &opts, &mut ch, copts.max_rounds).unwrap();
        (out, 0, ch.edges, ch.folds)
    };
    println!(
        "N {n} seed {seed} gamma {gamma} policy {} anneal {anneal} (VM flips {vm_flips}): level 0 {} E {:.10} |p| {:.2e} max|V-1| {:.1e} minq {:.2e}; {} rounds, {flips} T1 flips, {edges} edges contracted, {folds} folds; {:.1} s",
        a[4],
        out.report.solve.termination,
        out.report.solve.energy,
        out.report.solve.grad_norm,
        max_volume_error(&m, &m.x),
        min_relative_facet_area(&m),
        out.rounds,
        clock.elapsed().as_secs_f64()
    );
    m.refine();
    // TRACE=1: after every step, the junction edges below 1e-2 and 1e-3 of the mean junction
    // length, the shortest one, E and |p| (where the rounds' unconverged solves come from).
    let trace = std::env::var_os("TRACE").is_some();
    let mut step = |topo: &BvmMesh, it: usize, p: &bubbly::constrained::Progress<'_>| {
        if !trace {
            return;
        }
        let x = &p.state.x;
        let len = |&([a, b], _): &([usize; 2], bool)| {
            (0..3)
                .map(|k| (x[3 * a + k] - x[3 * b + k]).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let ls: Vec<f64> = topo.junctions.iter().map(len).collect();
        let mean = ls.iter().sum::<f64>() / ls.len() as f64;
        let below = |t: f64| ls.iter().filter(|&&l| l < t * mean).count();
        let min = ls.iter().copied().fold(f64::INFINITY, f64::min) / mean;
        // The share of |p|² at the ends of the junction edges below 1e-2 of the mean.
        let mut at_short = vec![false; x.len() / 3];
        for (j, &l) in topo.junctions.iter().zip(&ls) {
            if l < 1e-2 * mean {
                at_short[j.0[0]] = true;
                at_short[j.0[1]] = true;
            }
        }
        let pv = &p.state.p;
        let p2 = |v: usize| (0..3).map(|k| pv[3 * v + k].powi(2)).sum::<f64>();
        let total: f64 = (0..at_short.len()).map(p2).sum();
        let short: f64 = (0..at_short.len()).filter(|&v| at_short[v]).map(p2).sum();
        // TRACE_EVERY=k: every k-th step, each short edge: its ends (corner or not, junction
        // degree), basal, length over the mean, and the projected gradient at each end along the
        // edge (> 0: pushing the ends apart) and across it.
        let every: usize = std::env::var("TRACE_EVERY").map_or(0, |s| s.parse().unwrap());
        if every > 0 && it.is_multiple_of(every) {
            let jn = topo.junction_neighbours();
            for (&([a, b], basal), &l) in topo.junctions.iter().zip(&ls) {
                if l >= 1e-2 * mean {
                    continue;
                }
                let u: Vec<f64> = (0..3).map(|k| (x[3 * b + k] - x[3 * a + k]) / l).collect();
                let along = |v: usize, sgn: f64| {
                    let pa: f64 = (0..3).map(|k| pv[3 * v + k] * u[k]).sum::<f64>() * sgn;
                    let n2: f64 = (0..3).map(|k| pv[3 * v + k].powi(2)).sum();
                    (pa, (n2 - pa * pa).max(0.0).sqrt())
                };
                let kind = |v: usize| {
                    format!(
                        "{v}{}/{}",
                        if v < topo.n_corners { "c" } else { "j" },
                        jn[v].len()
                    )
                };
                let (pa, qa) = along(a, -1.0);
                let (pb, qb) = along(b, 1.0);
                println!(
                    "    edge {} {} basal {basal} len {:.2e} p_along {pa:.2e} {pb:.2e} p_across {qa:.2e} {qb:.2e}",
                    kind(a),
                    kind(b),
                    l / mean
                );
            }
        }
        println!(
            "  step {it}: E {:.12} |p| {:.2e} below1e-2 {} below1e-3 {} min {:.2e} p2short {:.2}",
            p.energy,
            p.grad_norm,
            below(1e-2),
            below(1e-3),
            min,
            short / total.max(f64::MIN_POSITIVE)
        );
    };
    let r = bubbly::bvm::regularise::minimise_regularised_observed(
        &mut m,
        &RegulariseOptions {
            max_rounds: rounds,
            // PULL_RTOL: the level-1 contractions' pull threshold (level 0 keeps the default).
            collapses: Some(CollapseOptions {
                pull_rtol: std::env::var("PULL_RTOL")
                    .map_or(copts.pull_rtol, |s| s.parse().unwrap()),
                ..copts
            }),
            collapse_check_every: std::env::var("CHECK_EVERY").map_or(0, |s| s.parse().unwrap()),
            sweeps: std::env::var("SWEEPS").map_or(20, |s| s.parse().unwrap()),
            anderson: std::env::var("ANDERSON")
                .map_or(RegulariseOptions::default().anderson, |s| {
                    s.parse().unwrap()
                }),
            inner: SolverOptions {
                max_iter: std::env::var("STEPS").map_or(8, |s| s.parse().unwrap()),
                ..RegulariseOptions::default().inner
            },
            ..Default::default()
        },
        &mut step,
    )
    .unwrap();
    println!(
        "  level 1 regularised: {} E {:.10} |p| {:.2e} max|V-1| {:.1e} minq {:.2e}; {} rounds ({} collapse rounds: {} edges, {} faces, {} folds); total {:.1} s",
        r.termination,
        r.last.energy,
        r.last.grad_norm,
        max_volume_error(&m, &m.x),
        min_relative_facet_area(&m),
        r.rounds.len(),
        r.collapse_rounds,
        r.edges_contracted,
        r.faces_contracted,
        r.folds_resolved,
        clock.elapsed().as_secs_f64()
    );
    // MOVERS=1: one more round (averaging, then the normal solve) on a copy, and the vertices it
    // moved most (which part of the mesh keeps the rounds from their fixed point).
    if std::env::var_os("MOVERS").is_some() {
        let mut c = m.clone();
        let x0 = c.x.clone();
        bubbly::bvm::regularise::average_tangentially(&mut c, 20);
        let xa = c.x.clone();
        let inner = SolverOptions {
            stall: bubbly::constrained::StallTest::Never,
            ..RegulariseOptions::default().inner
        };
        let r = bubbly::bvm::minimise::minimise_with(
            &mut c,
            &inner,
            bubbly::bvm::minimise::Motion::NormalJunctions,
            &mut |_| bubbly::constrained::Control::Continue,
            &mut Default::default(),
            None,
        )
        .unwrap();
        let h = c.mean_edge(&c.x);
        let jn = c.junction_neighbours();
        // Rigid motion removed (the shell may turn as a whole, a zero-energy mode).
        let xa = bubbly::bvm::regularise::aligned_to(&x0, &xa);
        let moved = bubbly::bvm::regularise::aligned_to(&x0, &c.x);
        let rigid = (0..c.n_vertices())
            .map(|v| {
                (0..3)
                    .map(|k| (c.x[3 * v + k] - moved[3 * v + k]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max)
            / h;
        c.x = moved;
        let d = |a: &[f64], b: &[f64], v: usize| {
            (0..3)
                .map(|k| (a[3 * v + k] - b[3 * v + k]).powi(2))
                .sum::<f64>()
                .sqrt()
                / h
        };
        let mut order: Vec<usize> = (0..c.n_vertices()).collect();
        order.sort_by(|&a, &b| d(&x0, &c.x, b).total_cmp(&d(&x0, &c.x, a)));
        println!(
            "  movers (one more round: E {:.10} -> {:.10}, {} steps; rigid part up to {rigid:.3e} of the mean edge, removed):",
            r.initial_energy, r.energy, r.iterations
        );
        for &v in order.iter().take(8) {
            let kind = match c.interior_of[v] {
                Some(p) => format!("interior of {:?} polygon {p}", c.polygons[p].kind),
                None if v < c.n_corners => format!("corner, {} junctions", jn[v].len()),
                None => format!("junction point, {} junctions", jn[v].len()),
            };
            println!(
                "    vertex {v} ({kind}): moved {:.3e} (averaging {:.3e}) of the mean edge",
                d(&x0, &c.x, v),
                d(&x0, &xa, v)
            );
        }
    }
    // DUMP=F: the level-1 mesh as JSON, for `bvm_where_p F`.
    if let Some(f) = std::env::var_os("DUMP") {
        std::fs::write(f, serde_json::to_string(&m).unwrap()).unwrap();
    }
    if std::env::var_os("ROUNDS").is_some() {
        for (i, x) in r.rounds.iter().enumerate() {
            println!(
                "  round {i}: max_move {:.3e} shape_move {:.3e} E0 {:.12} E {:.12} |p| {:.2e} it {} conv {} repaired {}",
                x.max_move,
                x.shape_move,
                x.initial_energy,
                x.energy,
                x.grad_norm,
                x.iterations,
                x.inner_converged,
                x.repaired
            );
        }
    }
}
