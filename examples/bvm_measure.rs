//! BVM measurements (timings, gradient norms, energies) quoted in docs/shells.md and in the module
//! docs of tests/bvm/{normal,regularise}.rs; not checks, so not tests. Wall-clock caps are allowed
//! here (they are in the settings printed), never in tests.
//!
//! `cargo run --release --example bvm_measure -- NAME`, NAME one of `random-400` (the 400-cell
//! random shell to level 2), `normal-vs-free`, `normal-alternation` (the (2,0) shell at Γ = 0.6,
//! free against normal motion; BVM_LEVEL, BVM_SECONDS, BVM_ROUNDS, BVM_FREE_ITERS, BVM_METHOD,
//! BVM_MOTION), `regularised-ladder` (BVM_GAMMA, BVM_LEVEL, BVM_SWEEPS, BVM_STEPS) and
//! `bending-fans` (why bending needs `every-level` and a κ_if ramp: docs/shells.md, "Bending by
//! continuation") and `bending-rounds` (the averaged rounds of a bending level one by one: docs/
//! shells.md, "Two bending schemes") and `refine-bending` (the paper's model (b) of the arbiter,
//! κ_if = 5 on the hexagons by the flat route, converged to BVM_LEVEL (default 1) on the (BVM_T,0)
//! shell (default 3) at BVM_GAMMA (0.6): its bending, then the same positions refined once, by
//! where the bending sits: docs/shells.md, "Model (b)").

use bubbly::bvm::collapse::min_relative_facet_area;
use bubbly::bvm::ladder::{Scheme, Tangential, climb};
use bubbly::bvm::minimise::{Method, Motion, minimise, minimise_moving};
use bubbly::bvm::regularise::{RegulariseOptions, minimise_regularised};
use bubbly::bvm::{BvmError, BvmMesh};
use bubbly::constrained::SolverOptions;

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T
where
    T::Err: std::fmt::Debug,
{
    std::env::var(name).map_or(default, |s| s.parse().unwrap())
}

/// The VM minimum of the (t1, t2) shell at Γ, as a BVM mesh.
fn relaxed_ck(t1: u32, t2: u32, gamma: f64) -> BvmMesh {
    let mut s = bubbly::shell::caspar_klug(t1, t2, gamma, gamma).unwrap();
    let r = bubbly::shell::minimise(&mut s, &SolverOptions::vm()).unwrap();
    assert!(r.converged(), "VM start: {}", r.termination);
    BvmMesh::from_shell(&s).unwrap()
}

fn max_vol_err(m: &BvmMesh) -> f64 {
    bubbly::bvm::energy::max_volume_error(m, &m.x)
}

fn main() {
    match std::env::args().nth(1).as_deref() {
        Some("random-400") => measure_random_400_to_level_2(),
        Some("normal-vs-free") => shell_2_0_normal_vs_free(),
        Some("normal-alternation") => shell_2_0_normal_alternation(),
        Some("regularised-ladder") => shell_2_0_regularised_ladder(),
        Some("bending-fans") => bending_fans(),
        Some("bending-rounds") => bending_rounds(),
        Some("refine-bending") => refine_bending(),
        _ => {
            eprintln!(
                "usage: bvm_measure random-400|normal-vs-free|normal-alternation|regularised-ladder|bending-fans|bending-rounds|refine-bending"
            );
            std::process::exit(2);
        }
    }
}

/// A 400-cell random shell relaxed as a VM with
/// T1s, then the BVM to level 2 (minimising at every level). Prints time and gradient norms.
fn measure_random_400_to_level_2() {
    let t0 = std::time::Instant::now();
    let mut s = bubbly::shell::random_shell(400, 1, 0.9, 0.9).unwrap();
    let (vr, flips) =
        bubbly::shell::t1::minimise_with_t1(&mut s, &SolverOptions::vm(), 0.05, 50).unwrap();
    println!(
        "VM: converged {}, E {:.10}, {flips} flips, {:.1}s",
        vr.converged(),
        vr.energy,
        t0.elapsed().as_secs_f64()
    );
    let mut m = BvmMesh::from_shell(&s).unwrap();
    let t1 = std::time::Instant::now();
    let opts = SolverOptions {
        max_seconds: Some(60.0),
        ..Default::default()
    };
    for level in 0..=2 {
        if level > 0 {
            m.refine();
        }
        let r = minimise(&mut m, &opts).unwrap();
        println!(
            "level {level}: {} vertices, E {:.12}, |p| {:.2e}, {} iterations ({} Newton), {:.1}s, max|V-1| {:.1e}: {}",
            r.n_vertices,
            r.energy,
            r.grad_norm,
            r.iterations,
            r.newton_iterations,
            r.wall_seconds,
            max_vol_err(&m),
            r.termination
        );
    }
    println!("BVM levels 0-2: {:.1}s", t1.elapsed().as_secs_f64());
}

/// Measurement on the (2,0) shell at Γ = 0.6: free and normal motion level by level (each level
/// refined from the free run's minimum, so both start from the same positions).
fn shell_2_0_normal_vs_free() {
    let max_level: usize = env_or("BVM_LEVEL", 2);
    let secs: f64 = env_or("BVM_SECONDS", 120.0);
    let mut m = relaxed_ck(2, 0, 0.6);
    for level in 0..=max_level {
        if level > 0 {
            m.refine();
        }
        let m0 = m.clone();
        let mut free_mesh = None;
        for (motion, method) in [
            (Motion::Free, Method::Lbfgs),
            (Motion::Normal, Method::Newton),
            (Motion::Normal, Method::Lbfgs),
            (Motion::NormalJunctions, Method::Newton),
            (Motion::NormalJunctions, Method::Lbfgs),
        ] {
            let mut mm = m0.clone();
            let r = minimise_moving(
                &mut mm,
                &SolverOptions {
                    method,
                    tol: 1e-8,
                    max_iter: if motion == Motion::Free && level >= 2 {
                        1500
                    } else {
                        100_000
                    },
                    max_seconds: Some(secs),
                    ..Default::default()
                },
                motion,
            )
            .unwrap();
            println!(
                "level {level} {motion:?} {method:?}: {} vertices, E = {:.12}, |p| = {:.2e}, {} iterations ({} Newton), {:.2}s, max|dV| = {:.1e}, min area/mean {:.1e}: {}",
                r.n_vertices,
                r.energy,
                r.grad_norm,
                r.iterations,
                r.newton_iterations,
                r.wall_seconds,
                max_vol_err(&mm),
                min_relative_facet_area(&mm),
                r.termination
            );
            if motion == Motion::Free {
                free_mesh = Some(mm);
            }
        }
        m = free_mesh.unwrap();
    }
}

/// Measurement: Evolver-like alternation on the (2,0) shell at Γ = 0.6. From the refined free
/// minimum of the level below, repeated Normal calls (normals re-solved at every call), and
/// repeated (free L-BFGS for `BVM_FREE_ITERS` iterations, then Normal) rounds.
fn shell_2_0_normal_alternation() {
    let level: usize = env_or("BVM_LEVEL", 1);
    let rounds: usize = env_or("BVM_ROUNDS", 6);
    let free_iters: usize = env_or("BVM_FREE_ITERS", 200);
    let secs: f64 = env_or("BVM_SECONDS", 30.0);
    let method = match std::env::var("BVM_METHOD").as_deref() {
        Ok("newton") => Method::Newton,
        _ => Method::Lbfgs,
    };
    let mut m = relaxed_ck(2, 0, 0.6);
    for l in 0..level {
        minimise(
            &mut m,
            &SolverOptions {
                method: Method::Lbfgs,
                tol: 1e-8,
                max_seconds: Some(secs),
                ..Default::default()
            },
        )
        .unwrap();
        println!("free level {l} done");
        m.refine();
    }
    let start = m.clone();
    let motion = match std::env::var("BVM_MOTION").as_deref() {
        Ok("junctions") => Motion::NormalJunctions,
        _ => Motion::Normal,
    };
    for with_free in [false, true] {
        let mut mm = start.clone();
        let mut total = 0.0;
        for k in 0..rounds {
            if with_free {
                let r = minimise(
                    &mut mm,
                    &SolverOptions {
                        method: Method::Lbfgs,
                        max_iter: free_iters,
                        tol: 1e-8,
                        ..Default::default()
                    },
                )
                .unwrap();
                total += r.wall_seconds;
                println!(
                    "  round {k} free L-BFGS {free_iters}: E = {:.12}, |p| = {:.2e}",
                    r.energy, r.grad_norm
                );
            }
            let r = minimise_moving(
                &mut mm,
                &SolverOptions {
                    method,
                    tol: 1e-8,
                    max_seconds: Some(secs),
                    ..Default::default()
                },
                motion,
            )
            .unwrap();
            total += r.wall_seconds;
            println!(
                "level {level} {} round {k} {motion:?} {method:?}: E = {:.12}, |p| = {:.2e}, {} iterations, {:.2}s (total {total:.1}s), min area/mean {:.1e}: {}",
                if with_free {
                    "free+normal"
                } else {
                    "normal only"
                },
                r.energy,
                r.grad_norm,
                r.iterations,
                r.wall_seconds,
                min_relative_facet_area(&mm),
                r.termination
            );
        }
    }
}

/// Measurement: (2,0) at Γ = BVM_GAMMA (0.6): free Newton at levels 0–1, then regularised
/// rounds at levels 2.. BVM_LEVEL (2).
fn shell_2_0_regularised_ladder() {
    let gamma: f64 = env_or("BVM_GAMMA", 0.6);
    let top: usize = env_or("BVM_LEVEL", 2);
    let sweeps: usize = env_or("BVM_SWEEPS", 1);
    let steps: usize = env_or("BVM_STEPS", 8);
    let mut m = relaxed_ck(2, 0, gamma);
    let each_level = |m: &mut BvmMesh, level: usize, scheme: Scheme| {
        if scheme == Scheme::Free {
            let r = minimise(
                m,
                &SolverOptions {
                    method: Method::Newton,
                    ..Default::default()
                },
            )?;
            println!(
                "level {level} free: E = {:.12}, |p| = {:.2e}, {} its, {:.2}s",
                r.energy, r.grad_norm, r.iterations, r.wall_seconds
            );
            return Ok::<_, BvmError>(true);
        }
        let opts = RegulariseOptions {
            inner: SolverOptions {
                method: Method::Newton,
                max_iter: steps,
                ..Default::default()
            },
            sweeps,
            max_seconds: Some(300.0),
            ..Default::default()
        };
        let r = minimise_regularised(m, &opts)?;
        for (k, rd) in r.rounds.iter().enumerate() {
            if k < 10 || k % 10 == 0 || k + 1 == r.rounds.len() {
                println!(
                    "  round {k}: move {:.2e}, shape move {:.2e}, E = {:.12}, |p| = {:.2e}, {} its, \
                     inner converged {}",
                    rd.max_move,
                    rd.shape_move,
                    rd.energy,
                    rd.grad_norm,
                    rd.iterations,
                    rd.inner_converged
                );
            }
        }
        println!(
            "level {level} regularised: {} vertices, E = {:.12}, {:.2}s, min area/mean {:.1e}: {}",
            m.n_vertices(),
            r.last.energy,
            r.wall_seconds,
            min_relative_facet_area(m),
            r.termination
        );
        Ok(true)
    };
    // The default `--tangential average`: free at levels 0–1, regularised from level 2.
    climb(&mut m, 0..=top, Tangential::Average, each_level).unwrap();
}

/// The (2,0) shell at Γ = 0.9 with κ_if = 10 on the hexagons, level 0: with free fan centres
/// (300 Newton steps), the smallest fan triangle and the largest bending gradient; with averaged
/// centres (`every-level`, converged), the bending energy before and after one refinement.
fn bending_fans() {
    use bubbly::bvm::energy::Evaluator;
    use bubbly::pipeline::{CellSet, RunSpec, ShellSpec, Tangential, rebuild, run};
    let level0 = |tangential: Tangential, max_iter: usize| {
        let mut s = RunSpec::new(ShellSpec::CasparKlug { t1: 2, t2: 0 }, 0.9, 0);
        s.kappa = 10.0;
        s.bending_cells = CellSet::Hexagons;
        s.collapses = true;
        s.tangential = tangential;
        s.method = Method::Newton;
        s.max_iter = max_iter;
        s.max_seconds = None;
        let r = run(&s).unwrap();
        println!(
            "{tangential:?} level 0: converged {}, |p| {:.2e}, E {:.10}",
            r.converged, r.levels[0].grad_norm, r.bvm.energy
        );
        rebuild(&r).unwrap().1
    };
    let m = level0(Tangential::AverageAll, 300);
    let ev = Evaluator::new(&m);
    let mut g = vec![0.0; m.x.len()];
    ev.bending_gradient(&m, &m.x, &mut g);
    let gmax = g
        .chunks(3)
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .fold(0.0, f64::max);
    println!(
        "  free fans: smallest facet / mean facet {:.2e}, largest bending gradient {gmax:.3e}",
        min_relative_facet_area(&m)
    );
    let mut m = level0(Tangential::EveryLevel, 2000);
    let before = Evaluator::new(&m).energy(&m, &m.x, None);
    m.refine();
    let after = Evaluator::new(&m).energy(&m, &m.x, None);
    println!(
        "  averaged fans: bending {:.4} -> {:.4} on refining (surface {:.10} -> {:.10})",
        before.bending, after.bending, before.surface, after.surface
    );
}

/// The regularised rounds of a bending level one by one: energy after the averaging, after the
/// normal solve and after the collapse step, and the star with the largest bending energy
/// ((2,0), κ_if on the hexagons; BVM_GAMMA, BVM_KAPPA, BVM_SCALES the ramp's factors, BVM_ROUNDS
/// per stage, BVM_STEPS per round, BVM_METHOD, BVM_SCHEME=star).
fn bending_rounds() {
    use bubbly::bvm::collapse::{CollapseOptions, Collapses};
    use bubbly::bvm::energy::Evaluator;
    use bubbly::bvm::minimise::{Reuse, minimise_with};
    use bubbly::bvm::regularise::average_tangentially;
    use bubbly::constrained::Control;
    use bubbly::constrained::topology::Change;
    use bubbly::pipeline::{CellSet, RunSpec, ShellSpec, Tangential, rebuild, run};
    let gamma = env_or("BVM_GAMMA", 1.2);
    let kappa = env_or("BVM_KAPPA", 5.0);
    let mut s = RunSpec::new(ShellSpec::CasparKlug { t1: 2, t2: 0 }, gamma, 0);
    s.kappa = kappa;
    s.bending_cells = CellSet::Hexagons;
    s.collapses = true;
    s.tangential = Tangential::EveryLevel;
    s.bending_ramp = s.auto_bending_ramp();
    if std::env::var("BVM_SCHEME").as_deref() == Ok("star") {
        s.bending_scheme = bubbly::bvm::BendingScheme::Star;
    }
    s.max_seconds = None;
    let r = run(&s).unwrap();
    println!(
        "level 0 ({:?}): converged {}, E {:.10}",
        s.bending_scheme, r.converged, r.bvm.energy
    );
    let mut m = rebuild(&r).unwrap().1;
    m.refine();
    let mut c = Collapses::new(CollapseOptions::default());
    let mut reuse;
    let inner = SolverOptions {
        method: match std::env::var("BVM_METHOD").as_deref() {
            Ok("newton") => Method::Newton,
            _ => Method::NewtonOrLbfgs,
        },
        tol: env_or("BVM_TOL", 1e-6),
        max_iter: env_or("BVM_STEPS", 8),
        stall: bubbly::constrained::StallTest::Never,
        ..SolverOptions::bvm()
    };
    let e_of = |m: &BvmMesh| Evaluator::new(m).energy(m, &m.x, None);
    let scales: Vec<f64> = std::env::var("BVM_SCALES")
        .unwrap_or("0.01,0.1,1".into())
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    for &scale in &scales {
        m.bending_scale = scale;
        reuse = Reuse::default();
        println!("stage: κ_if × {scale}");
        let mut e_last = f64::NAN;
        for round in 0..env_or("BVM_ROUNDS", 30) {
            let e0 = e_of(&m);
            if round > 0 {
                average_tangentially(&mut m, 20);
            }
            let e1 = e_of(&m);
            let mut last_p = Vec::new();
            let rep = minimise_with(
                &mut m,
                &inner,
                Motion::NormalJunctions,
                &mut |pr| {
                    last_p.clear();
                    last_p.extend_from_slice(&pr.state.p);
                    Control::Continue
                },
                &mut reuse,
                None,
            )
            .unwrap();
            let e2 = e_of(&m);
            let changed = c.apply(&mut m, Some(&last_p)).unwrap();
            if changed > 0 {
                reuse = Reuse::default();
            }
            let e3 = e_of(&m);
            // The vertex with the largest bending gradient, and what it is.
            let ev = Evaluator::new(&m);
            let mut g = vec![0.0; m.x.len()];
            ev.bending_gradient(&m, &m.x, &mut g);
            let (wv, worst) = g
                .chunks(3)
                .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                .enumerate()
                .fold((0, 0.0), |a, (v, n)| if n > a.1 { (v, n) } else { a });
            let what = match m.interior_of[wv] {
                Some(p) => format!("inside {:?} {:?}", m.polygons[p].kind, m.polygons[p].cells),
                None if wv < m.n_corners => "a corner".to_string(),
                None => "a junction point".to_string(),
            };
            println!(
                "round {round}: E avg {:.6} -> {:.6} (bend {:.4} -> {:.4}), solve -> {:.6} (bend {:.4}, |p| {:.2e}, {} its, {}), repair {} -> {:.6}; folds {} edges {}, min area {:.1e}; largest bending gradient {:.2e} at {} ({})",
                e0.surface + e0.bending,
                e1.surface + e1.bending,
                e0.bending,
                e1.bending,
                e2.surface + e2.bending,
                e2.bending,
                rep.grad_norm,
                rep.iterations,
                rep.converged(),
                changed,
                e3.surface + e3.bending,
                c.folds,
                c.edges,
                min_relative_facet_area(&m),
                worst,
                wv,
                what
            );
            if rep.converged() && changed == 0 && (rep.energy - e_last).abs() < 1e-11 * rep.energy {
                break;
            }
            e_last = rep.energy;
        }
    }
}

/// The bending κ/2 Σ H_v² A_v (the `star` scheme, H = |∇_v A_star| / A_v, A_v = A_star/3) of
/// the bending vertices, summed in four groups: vertices numbered below `n_old` or not, and
/// whose star touches a junction or not. [total, by group [[new: inside, touching], [old: …]]]
fn bending_by_group(m: &BvmMesh, n_old: usize) -> (f64, [[f64; 2]; 2], [[usize; 2]; 2]) {
    use bubbly::bvm::energy::tri_area_grad;
    let (off, star) = m.vertex_facets();
    let mut sum = [[0.0; 2]; 2];
    let mut count = [[0; 2]; 2];
    for v in 0..m.n_vertices() {
        let own = &star[off[v]..off[v + 1]];
        let Some(poly) = m.interior_of[v] else {
            continue;
        };
        let k = m.kappa_of(poly);
        if k == 0.0 {
            continue;
        }
        let (mut f, mut area, mut touches) = ([0.0; 3], 0.0, false);
        for &fi in own {
            let t = m.facets[fi].v;
            let (a, g) = tri_area_grad([m.pos(t[0]), m.pos(t[1]), m.pos(t[2])]);
            area += a;
            let slot = t.iter().position(|&u| u == v).unwrap();
            for c in 0..3 {
                f[c] += g[slot][c];
            }
            touches |= t.iter().any(|&u| m.interior_of[u].is_none());
        }
        let av = area / 3.0;
        let e = 0.5 * k * (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]) / av;
        let (old, t) = ((v < n_old) as usize, touches as usize);
        sum[old][t] += e;
        count[old][t] += 1;
    }
    (sum.iter().flatten().sum(), sum, count)
}

fn refine_bending() {
    use bubbly::bvm::energy::Evaluator;
    use bubbly::pipeline::{CellSet, Method as PMethod, RunSpec, ShellSpec, rebuild, run};
    let t = env_or("BVM_T", 3u32);
    let gamma = env_or("BVM_GAMMA", 0.6);
    let level = env_or("BVM_LEVEL", 1usize);
    let mut s = RunSpec::new(ShellSpec::CasparKlug { t1: t, t2: 0 }, gamma, level);
    s.kappa = 5.0;
    s.bending_cells = CellSet::Hexagons;
    s.flat = CellSet::Hexagons;
    s.flat_below = Some(1);
    s.collapses = true;
    s.method = PMethod::Newton;
    s.tol = 1e-6;
    s.max_iter = 2000;
    s.max_seconds = None;
    s.bending_defaults();
    let r = run(&s).unwrap();
    let mut m = rebuild(&r).unwrap().1;
    let e = Evaluator::new(&m).energy(&m, &m.x, None);
    let (b, _, n) = bending_by_group(&m, m.n_vertices());
    println!(
        "({t},0) Γ = {gamma}, level {level}: converged {}, |p| {:.2e}, E {:.10} (bending {:.6}; by the \
         star formula {b:.6}, {} bending vertices of which {} touch a junction)",
        r.converged,
        r.levels.last().map_or(f64::NAN, |l| l.grad_norm),
        e.total(),
        e.bending,
        n[1][0] + n[1][1],
        n[1][1]
    );
    let n_old = m.n_vertices();
    m.refine();
    let e = Evaluator::new(&m).energy(&m, &m.x, None);
    let (b, by, n) = bending_by_group(&m, n_old);
    println!(
        "refined to level {}: surface {:.10} (unchanged), bending {:.6} (star formula {b:.6}); \
         old vertices {:.6} ({}), new inside {:.6} ({}), new touching a junction {:.6} ({})",
        level + 1,
        e.surface,
        e.bending,
        by[1][0] + by[1][1],
        n[1][0] + n[1][1],
        by[0][0],
        n[0][0],
        by[0][1],
        n[0][1]
    );
}
