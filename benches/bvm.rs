//! BVM benchmark (`cargo bench --bench bvm [-- --max-level L] [--gamma G] [--ck T1,T2]
//! [--tol T] [--method newton|lbfgs] [--evolver-cap SECONDS]`): bubbly's and Surface Evolver's wall time on the same shell
//! and refinement level, from the same start (bubbly's previous-level minimum, refined, written as
//! .fe), in one run. Default: (2,0), Γ = 0.6, levels 0–2. bubbly runs Newton (its default) to a
//! projected gradient of 1e-8 at levels 0–1; at level ≥ 2, where the free-vertex problem has no
//! smooth minimum (triangles slide into zero area, the energy keeps falling in tiny steps), it runs
//! 1500 L-BFGS iterations (`--method` forces one method at every level).
//!
//! Times: bubbly's is when its energy first came within 1e-6 (relative) of its final minimum (the
//! time to the gradient tolerance is in the CSV too). Evolver gets two scripts and the better one
//! counts: (a) conjugate gradients (`U`, blocks of `g 50`); (b) `U`, `g 50` blocks until within 1e-4
//! of the minimum, then `hessian_seek` steps (Newton direction with a line search; plain `hessian`
//! diverged here at levels 1–2; `hessian_normal` is off in the file). Its time is
//! its own `clock` (minus the time to read the file) when its energy first comes within 1e-6 of
//! bubbly's minimum. At levels ≥ 2 bubbly also runs its regularised discretisation
//! (`bubbly::bvm::regularise`: tangential averaging + normal Newton, converged) from the same
//! start; its wall time (to convergence, and until its round energy first came within 1e-6 of the
//! converged one, which the speed-up uses) and energy are extra columns, with the time Evolver's
//! conjugate gradients (free vertices) take from the same start to come down to that energy
//! (within 1e-6; the regularised minimum lies above the free-vertex plateau, so Evolver does get
//! there eventually), stopped after `--evolver-cap` seconds (default 600; then the speed-up is a
//! lower bound).
//! Writes `data/bench_bvm.csv` and prints the table.
//!
//! `--speed-error [--ck T1,T2 | --random N --seed S] [--gamma G] [--max-level L] [--paper]
//! [--evolver-factor F] [--evolver-scripts cg,cg-u]`: speed against error for the shells (see
//! [`speed_error`]), written to `data/bench_bvm_speed_error.csv`.

use bubbly::bvm::BvmMesh;
use bubbly::bvm::io::write_fe;
use bubbly::bvm::minimise::{Method, minimise};
use bubbly::bvm::regularise::{RegulariseOptions, minimise_regularised};
use bubbly::constrained::SolverOptions;
use bubbly::shell::{caspar_klug, minimise as vm_minimise};
use std::process::Command;
use std::time::Instant;

fn arg(name: &str) -> Option<String> {
    let a: Vec<String> = std::env::args().collect();
    a.iter()
        .position(|x| x == name)
        .and_then(|i| a.get(i + 1).cloned())
}

/// One Evolver run: every (seconds, energy) it printed, and its total wall time.
struct EvoRun {
    points: Vec<(f64, f64)>,
    total: f64,
}

impl EvoRun {
    fn first_within(&self, target: f64, rtol: f64) -> Option<(f64, f64)> {
        self.points
            .iter()
            .find(|(_, e)| ((e - target) / target).abs() <= rtol)
            .copied()
    }
    fn last(&self) -> f64 {
        self.points.last().map_or(f64::NAN, |p| p.1)
    }
}

fn run_evolver(fe: &std::path::Path, tag: &str, body: &str) -> Option<EvoRun> {
    let cmd = fe.with_extension(format!("{tag}.cmd"));
    let script = format!("printf \"BUBBLY_T0 %.6f\\n\", clock\n{body}\nq\nq\n");
    std::fs::write(&cmd, script).ok()?;
    let t = Instant::now();
    let out = Command::new("evolver-nox-d")
        .arg("-x")
        .arg("-f")
        .arg(&cmd)
        .arg(fe)
        .stdin(std::process::Stdio::null())
        .output()
        .ok()?;
    let total = t.elapsed().as_secs_f64();
    let text = String::from_utf8_lossy(&out.stdout);
    let mut t0 = 0.0;
    let mut points = Vec::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        // Evolver's clock counts from its start, which includes reading the file: subtract it.
        if f.first() == Some(&"BUBBLY_T0") && f.len() == 2 {
            t0 = f[1].parse().unwrap_or(0.0);
        }
        if f.first() == Some(&"BUBBLY_T") && f.len() == 3 {
            if let (Ok(c), Ok(e)) = (f[1].parse::<f64>(), f[2].parse::<f64>()) {
                points.push((c - t0, e));
            }
        }
    }
    Some(EvoRun { points, total })
}

/// Whether Surface Evolver (`evolver-nox-d`) is on PATH.
fn have_evolver() -> bool {
    Command::new("evolver-nox-d")
        .arg("-h")
        .stdin(std::process::Stdio::null())
        .output()
        .is_ok()
}

const PRINT: &str = "printf \"BUBBLY_T %.6f %.17g\\n\", clock, total_energy";

/// Evolver script: conjugate gradients in blocks of 50 steps, printing the energy after each,
/// until the Evolver condition `stop` holds, `blocks` blocks are done or `cap_seconds` of its clock
/// have passed.
fn cg_blocks(blocks: usize, stop: &str, cap_seconds: f64) -> String {
    format!(
        "U\nbubbly_c0 := clock\nfor (inx := 1; inx <= {blocks}; inx += 1) {{ g 50; {PRINT}; if {stop} then break; if clock - bubbly_c0 > {cap_seconds} then break }}"
    )
}

/// Evolver condition: the energy is within `rtol` of `target`.
fn within(target: f64, rtol: f64) -> String {
    format!("abs(total_energy - {target:.17e}) <= {rtol:e} * abs({target:.17e})")
}

/// Evolver condition: the energy is at or below `target` (1 + `rtol`): reached or passed.
fn at_or_below(target: f64, rtol: f64) -> String {
    format!("total_energy <= {target:.17e} + {rtol:e} * abs({target:.17e})")
}

/// Conjugate gradients until the Evolver condition `stop` holds (see [`cg_blocks`]).
fn evolver_cg(
    fe: &std::path::Path,
    tag: &str,
    stop: &str,
    blocks: usize,
    cap_seconds: f64,
) -> Option<EvoRun> {
    run_evolver(fe, tag, &cg_blocks(blocks, stop, cap_seconds))
}

/// Conjugate gradients to within 1e-4 of `target`, then Newton steps with a line search
/// (`hessian_seek`).
fn evolver_hessian(
    fe: &std::path::Path,
    target: f64,
    rtol: f64,
    blocks: usize,
    cap_seconds: f64,
) -> Option<EvoRun> {
    let within_rtol = within(target, rtol);
    let body = format!(
        "{}\nfor (inx := 1; inx <= 12; inx += 1) {{ hessian_seek; {PRINT}; if {within_rtol} then break }}",
        cg_blocks(blocks, &within(target, 1e-4), cap_seconds)
    );
    run_evolver(fe, "hess", &body)
}

fn main() {
    if std::env::args().any(|a| a == "--speed-error") {
        return speed_error();
    }
    let max_level: usize = arg("--max-level").and_then(|s| s.parse().ok()).unwrap_or(2);
    let gamma: f64 = arg("--gamma").and_then(|s| s.parse().ok()).unwrap_or(0.6);
    let tol: f64 = arg("--tol").and_then(|s| s.parse().ok()).unwrap_or(1e-8);
    let cap: f64 = arg("--evolver-cap")
        .and_then(|s| s.parse().ok())
        .unwrap_or(600.0);
    let forced = match arg("--method").as_deref() {
        Some("lbfgs") => Some(Method::Lbfgs),
        Some("newton") => Some(Method::Newton),
        Some("auto") => Some(Method::Auto),
        Some("newton-or-lbfgs") => Some(Method::NewtonOrLbfgs),
        _ => None,
    };
    let ck = arg("--ck").unwrap_or("2,0".into());
    let (t1, t2) = {
        let p: Vec<u32> = ck
            .split(',')
            .filter_map(|s| s.trim().parse().ok())
            .collect();
        (p[0], p[1])
    };
    let have_evolver = have_evolver();
    if !have_evolver {
        println!("evolver-nox-d not on PATH: bubbly times only");
    }
    let dir = tempfile::tempdir().unwrap();
    let mut s = caspar_klug(t1, t2, gamma, gamma).unwrap();
    vm_minimise(&mut s, &SolverOptions::vm()).unwrap();
    let mut m = BvmMesh::from_shell(&s).unwrap();
    let mut rows = Vec::new();
    println!(
        "{:>6} {:>5} {:>8} {:>9} {:>9} {:>19} {:>9} {:>6} {:>10} {:>10} {:>19} {:>9}",
        "shell",
        "level",
        "vertices",
        "bubbly_s",
        "b_tol_s",
        "bubbly_E",
        "|p|",
        "iters",
        "evo_cg_s",
        "evo_hess_s",
        "evolver_E",
        "speedup"
    );
    for level in 0..=max_level {
        if level > 0 {
            m.refine();
        }
        let fe = dir.path().join(format!("l{level}.fe"));
        write_fe(fe.to_str().unwrap(), &m).unwrap();
        let method = forced.unwrap_or(if level >= 2 {
            Method::Lbfgs
        } else {
            Method::Newton
        });
        let max_iter = if forced.is_none() && level >= 2 {
            1500
        } else {
            100_000
        };
        let (mut tr, mut tr_full, mut er, mut cr) = (f64::NAN, f64::NAN, f64::NAN, false);
        // Evolver CG's time to the regularised energy, and whether it got there within the cap.
        let (mut te_reg, mut reached_reg) = (f64::NAN, false);
        if level >= 2 {
            let mut mr = m.clone();
            let t = Instant::now();
            let r = minimise_regularised(
                &mut mr,
                &RegulariseOptions {
                    max_seconds: Some(1800.0),
                    ..Default::default()
                },
            )
            .unwrap();
            tr_full = t.elapsed().as_secs_f64();
            er = r.last.energy;
            // As for the free runs: the time its energy first came within 1e-6 of the final one.
            tr = r
                .rounds
                .iter()
                .find(|rd| (rd.energy - er).abs() <= 1e-6 * er.abs())
                .map_or(tr_full, |rd| rd.seconds);
            cr = r.converged();
            println!(
                "level {level}: bubbly regularised E = {er:.13} in {tr_full:.3} s (within 1e-6 after {tr:.3} s; {} rounds): {}",
                r.rounds.len(),
                r.termination
            );
            if have_evolver {
                if let Some(ev) = evolver_cg(&fe, "cgb", &at_or_below(er, 1e-6), 1_000_000, cap) {
                    match ev.points.iter().find(|(_, e)| *e <= er + 1e-6 * er.abs()) {
                        Some(&(t, _)) => {
                            te_reg = t;
                            reached_reg = true;
                        }
                        None => te_reg = ev.points.last().map_or(f64::NAN, |p| p.0),
                    }
                    println!(
                        "level {level}: Evolver CG {} bubbly's regularised energy{} in {te_reg:.1} s \
                         (last E {:.12}): bubbly {}{:.0}x faster",
                        if reached_reg {
                            "reached"
                        } else {
                            "did not reach"
                        },
                        if reached_reg {
                            ""
                        } else {
                            " (stopped at the cap)"
                        },
                        ev.last(),
                        if reached_reg { "" } else { ">" },
                        te_reg / tr
                    );
                }
            }
        }
        let t = Instant::now();
        let rep = minimise(
            &mut m,
            &SolverOptions {
                tol,
                trace: true,
                method,
                max_iter,
                max_seconds: Some(1800.0),
                ..Default::default()
            },
        )
        .unwrap();
        let tb_full = t.elapsed().as_secs_f64();
        // Time to the accuracy asked of Evolver: within 1e-6 of the final energy.
        let tb = rep.time_to(rep.energy, 1e-6).unwrap_or(tb_full);
        let target = rep.energy;
        let blocks = 80 * 4usize.pow(level as u32);
        let (mut te_cg, mut te_h, mut ee) = (f64::NAN, f64::NAN, f64::NAN);
        if have_evolver {
            if let Some(r) = evolver_cg(&fe, "cg", &within(target, 1e-6), blocks, cap) {
                match r.first_within(target, 1e-6) {
                    Some((t, e)) => {
                        te_cg = t;
                        ee = e;
                    }
                    None => println!(
                        "level {level}: Evolver CG did not reach 1e-6 of bubbly (last E {:.12}, {:.1}s)",
                        r.last(),
                        r.total
                    ),
                }
            }
            if let Some(r) = evolver_hessian(&fe, target, 1e-6, blocks, cap) {
                match r.first_within(target, 1e-6) {
                    Some((t, e)) => {
                        te_h = t;
                        if !(te_cg <= t) {
                            ee = e;
                        }
                    }
                    None => println!(
                        "level {level}: Evolver CG + hessian did not reach 1e-6 of bubbly (last E {:.12}, {:.1}s)",
                        r.last(),
                        r.total
                    ),
                }
            }
        }
        let te = te_cg.min(te_h);
        let te = if te.is_nan() { te_cg.max(te_h) } else { te };
        println!(
            "{:>6} {:>5} {:>8} {:>9.3} {:>9.3} {:>19.13} {:>9.1e} {:>6} {:>10.3} {:>10.3} {:>19.13} {:>9.1}",
            ck,
            level,
            rep.n_vertices,
            tb,
            tb_full,
            rep.energy,
            rep.grad_norm,
            rep.iterations,
            te_cg,
            te_h,
            ee,
            te / tb
        );
        if !rep.converged() {
            println!("level {level}: bubbly {}", rep.termination);
        }
        rows.push(format!(
            "{t1},{t2},{gamma},{level},{},{method:?},{tb:.6},{tb_full:.6},{:.15e},{:.3e},{},{},{te_cg:.6},{te_h:.6},{te:.6},{ee:.15e},{:.3},{:.3},{tr:.6},{tr_full:.6},{er:.15e},{cr},{te_reg:.6},{reached_reg},{:.3}",
            rep.n_vertices,
            rep.energy,
            rep.grad_norm,
            rep.iterations,
            rep.converged(),
            te / tb,
            te / tb_full,
            te_reg / tr
        ));
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/bench_bvm.csv");
    let mut out = String::from(
        "t1,t2,gamma,level,n_vertices,bubbly_method,bubbly_seconds_to_1e-6,bubbly_seconds_to_tol,bubbly_energy,bubbly_grad_norm,bubbly_iterations,bubbly_converged,evolver_cg_seconds_to_1e-6,evolver_hessian_seconds_to_1e-6,evolver_best_seconds_to_1e-6,evolver_energy,speedup_to_1e-6,speedup_vs_bubbly_to_tol,regularised_seconds_to_1e-6,regularised_seconds,regularised_energy,regularised_converged,evolver_cg_seconds_to_regularised_energy,evolver_reached_regularised_energy,speedup_regularised\n",
    );
    for r in rows {
        out.push_str(&r);
        out.push('\n');
    }
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, out).unwrap();
    println!("wrote {}", path.display());
}

/// The pentagons' mean opening δ/2 (degrees) of a measured mesh.
fn pentagon_half_angle(cells: &[bubbly::pipeline::CellRow]) -> f64 {
    let p: Vec<f64> = cells
        .iter()
        .filter(|c| c.neighbours == 5)
        .map(|c| c.half_angle_deg)
        .collect();
    p.iter().sum::<f64>() / p.len().max(1) as f64
}

/// Speed against error for a BVM shell, bubbly against Surface Evolver from the same start.
///
/// bubbly runs the CLI's defaults (`bubbly shell --model bvm … --refine L`: every level to
/// |p| ≤ 1e-6, the regularised scheme above level 0); the h → 0 values of the energy and of the
/// pentagons' mean δ/2 are the Richardson extrapolation of its levels (`bvm::minimise::richardson`,
/// error ∝ h²; its error estimate is the change between the last two pairs of levels). Evolver
/// starts from bubbly's level-0 minimum written as .fe (the same start as bubbly's level 1),
/// refines it (`r`, l times) and runs conjugate gradients (`U`, blocks of `g 10`; once plain,
/// `evolver-cg`, once with equiangulation `u` every 50 steps, `evolver-cg-u`) for 10× bubbly's time
/// from the level-0 minimum to its level-l minimum; its mesh is dumped at the first block end past
/// bubbly's time and at the end, and read back to measure δ/2. With fewer than two levels above 0
/// the reference is bubbly's own minimum (column `reference`). Times: bubbly's wall time per level
/// (refinement included); Evolver's own `clock` (its CPU time) from the file read. bubbly and
/// Evolver run one after the other, never at once.
///
/// `--paper`: the paper's model of its extrusion check (κ_if = 5 on the hexagons, from the flat
/// start: `--flat hexagons --flat-below 1 --bending 5 --bending-cells hexagons`), level 1 only.
/// Evolver then starts from bubbly's own level-1 start (the flat level-0 minimum turned curved and
/// refined, written by bubbly: Evolver's `r` would not give the new vertices their bending
/// quantity), so it runs no `r`.
///
/// `--evolver-factor F` (default 10): Evolver runs F × bubbly's time (its end point is
/// `ten_times` at 10, `times_F` otherwise); `--evolver-scripts` picks the scripts (default both).
/// Both exist for the large shells, where 10 × bubbly's time of both scripts is many hours.
fn speed_error() {
    use bubbly::api::shell::{Model, ShellInput};
    use bubbly::bvm::minimise::richardson;
    use bubbly::pipeline::{CellRow, CellSet, RunOptions, run_observed};
    let paper = std::env::args().any(|a| a == "--paper");
    let max_level: usize = if paper {
        1
    } else {
        arg("--max-level").and_then(|s| s.parse().ok()).unwrap_or(3)
    };
    let gamma: f64 = arg("--gamma").and_then(|s| s.parse().ok()).unwrap_or(0.9);
    let factor: f64 = arg("--evolver-factor")
        .and_then(|s| s.parse().ok())
        .filter(|f: &f64| *f >= 1.0)
        .unwrap_or(10.0);
    let end_point = if factor == 10.0 {
        "ten_times".to_string()
    } else {
        format!("times_{factor}")
    };
    let scripts = arg("--evolver-scripts").unwrap_or("cg,cg-u".into());
    let random: Option<usize> = arg("--random").and_then(|s| s.parse().ok());
    let seed: u64 = arg("--seed").and_then(|s| s.parse().ok()).unwrap_or(1);
    let ck: [u32; 2] = {
        let p: Vec<u32> = arg("--ck")
            .unwrap_or("4,0".into())
            .split(',')
            .filter_map(|s| s.trim().parse().ok())
            .collect();
        [p[0], *p.get(1).unwrap_or(&0)]
    };
    let label = match random {
        // No commas: a CSV field.
        Some(n) => format!("random-{n}-seed-{seed}"),
        None => format!("ck-{}-{}", ck[0], ck[1]),
    } + if paper { "-kappa5-hexagons" } else { "" };
    let input = |level: usize| ShellInput {
        model: Model::Bvm,
        ck: random.is_none().then_some(ck),
        random,
        seed,
        gamma,
        refine: Some(level),
        flat: paper.then_some(CellSet::Hexagons),
        flat_below: (paper && level > 0).then_some(1),
        bending: paper.then_some(5.0),
        bending_cells: paper.then_some(CellSet::Hexagons),
        ..Default::default()
    };
    let run = |level: usize| {
        let spec = input(level).spec().expect("a valid shell spec");
        run_observed(&spec, &RunOptions::default(), &mut |_| {}).expect("a bubbly run")
    };
    println!("{label}, Γ = {gamma}: bubbly levels 0–{max_level}");
    let b = run(max_level);
    let levels = &b.result.levels;
    let energies: Vec<f64> = levels.iter().map(|l| l.energy).collect();
    let deltas: Vec<f64> = b
        .result
        .level_cells
        .iter()
        .map(|c| pentagon_half_angle(c))
        .collect();
    // From level 1 on: level 0's fans (a free centre point per face) are another discretisation.
    // With one such level there is no h → 0 value: the errors are against bubbly's minimum of
    // that level (a same-level comparison), with no error estimate.
    let (reference, e_inf, d_inf, e_err, d_err) = if max_level >= 2 {
        let (e, d) = (richardson(&energies[1..]), richardson(&deltas[1..]));
        let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
        (
            "h->0",
            v(e.extrapolated),
            v(d.extrapolated),
            v(e.error_estimate),
            v(d.error_estimate),
        )
    } else {
        let (e, d) = (energies[max_level], deltas[max_level]);
        ("bubbly-minimum", e, d, f64::NAN, f64::NAN)
    };
    println!(
        "reference ({reference}): E = {e_inf:.10} ± {e_err:.2e}, pentagon δ/2 = {d_inf:.4}° ± {d_err:.2e}"
    );
    let mut rows: Vec<String> = Vec::new();
    let mut row = |solver: &str,
                   level: usize,
                   point: &str,
                   secs: f64,
                   e: f64,
                   d: f64,
                   nv: usize,
                   converged: bool| {
        // An unmeasured value (δ/2 along Evolver's run) is an empty field, never NaN.
        let f = |x: f64, p: usize, sci: bool| match (x.is_finite(), sci) {
            (false, _) => String::new(),
            (true, true) => format!("{x:.p$e}"),
            (true, false) => format!("{x:.p$}"),
        };
        let line = format!(
            "{solver},{label},{gamma},{level},{point},{secs:.6},{},{},{},{},{nv},{converged},{reference},{},{},{},{}",
            f(e, 15, true),
            f(((e - e_inf) / e_inf).abs(), 6, true),
            f(d, 9, false),
            f((d - d_inf).abs(), 6, true),
            f(e_inf, 15, true),
            f(e_err, 3, true),
            f(d_inf, 9, false),
            f(d_err, 3, true),
        );
        println!("{line}");
        rows.push(line);
    };
    // bubbly's time from its level-0 minimum (the common start) to each level's minimum.
    let mut since_l0 = 0.0;
    let mut times = Vec::new();
    for (l, s) in levels.iter().enumerate() {
        if l > 0 {
            since_l0 += s.wall_seconds;
        }
        times.push(since_l0);
        row(
            "bubbly",
            l,
            "minimum",
            since_l0,
            s.energy,
            deltas[l],
            s.n_vertices,
            s.converged,
        );
    }
    let have_evolver = have_evolver();
    if !have_evolver {
        println!("evolver-nox-d not on PATH: bubbly only");
    } else {
        let dir = tempfile::tempdir().unwrap();
        let start = dir.path().join("start.fe");
        let mut l0 = run(0).mesh;
        if paper {
            // As the ladder does at `flat_below`: curved, then refined.
            let curved = vec![false; l0.n_cells()];
            l0.set_flat_cells(&curved, Default::default()).unwrap();
            l0.refine();
        }
        write_fe(start.to_str().unwrap(), &l0).unwrap();
        // δ/2 of an Evolver dump read back; a dump that does not read is said, and left empty.
        let read = |p: &std::path::Path| -> Option<f64> {
            let m = match bubbly::bvm::io::read::read_fe(p) {
                Ok(i) => i.mesh,
                Err(e) => {
                    println!("{}: does not read back: {e}", p.display());
                    return None;
                }
            };
            let cells: Vec<CellRow> = bubbly::bvm::measure::measure(&m)
                .cells
                .iter()
                .map(CellRow::from)
                .collect();
            Some(pentagon_half_angle(&cells))
        };
        // Two scripts, both reported: plain conjugate gradients, and the same with
        // equiangulation every 50 steps (Surface Evolver users' mesh hygiene).
        for (solver, hygiene) in [
            ("evolver-cg", ""),
            ("evolver-cg-u", "if inx imod 5 == 0 then u; "),
        ] {
            let short = solver.trim_start_matches("evolver-");
            if !scripts.split(',').any(|x| x.trim() == short) {
                continue;
            }
            for (level, &same) in times.iter().enumerate().skip(1) {
                let cap = factor * same;
                let d_same = dir.path().join(format!("{solver}{level}_same.dmp"));
                let d_end = dir.path().join(format!("{solver}{level}_end.dmp"));
                let body = format!(
                    "bubbly_t0 := clock\n{}U\nbubbly_dumped := 0\nfor (inx := 1; inx <= 100000000; inx += 1) {{ g 10; {hygiene}{PRINT}; if bubbly_dumped == 0 and clock - bubbly_t0 >= {same} then {{ dump \"{}\"; bubbly_dumped := 1 }}; if clock - bubbly_t0 >= {cap} then break }}\ndump \"{}\"",
                    if paper {
                        String::new()
                    } else {
                        "r\n".repeat(level)
                    },
                    d_same.display(),
                    d_end.display()
                );
                let Some(ev) = run_evolver(&start, &format!("{solver}{level}"), &body) else {
                    println!("level {level}: {solver} did not run");
                    continue;
                };
                // The points' times count from the file read, bubbly's from its level-0 minimum.
                let nv = bubbly::bvm::io::read::read_fe(&d_end).map_or(0, |i| i.mesh.x.len() / 3);
                for &(t, e) in &ev.points {
                    row(solver, level, "trace", t, e, f64::NAN, nv, false);
                }
                if let Some(&(t, e)) = ev.points.iter().find(|p| p.0 >= same) {
                    let d = read(&d_same).unwrap_or(f64::NAN);
                    row(solver, level, "same_time", t, e, d, nv, false);
                }
                if let Some(&(t, e)) = ev.points.last() {
                    let d = read(&d_end).unwrap_or(f64::NAN);
                    row(solver, level, &end_point, t, e, d, nv, false);
                }
            }
        }
    }
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/bench_bvm_speed_error.csv");
    let header = "solver,shell,gamma,level,point,seconds,energy,energy_rel_error,pent_half_angle_deg,pent_half_angle_error_deg,n_vertices,converged,reference,energy_h0,energy_h0_error,pent_half_angle_h0_deg,pent_half_angle_h0_error_deg";
    // One table for every shell measured: this run replaces its own shell's rows (same shell and
    // Γ) and keeps the others.
    let mine = |r: &str| {
        let f: Vec<&str> = r.split(',').collect();
        f.get(1) == Some(&label.as_str()) && f.get(2) == Some(&gamma.to_string().as_str())
    };
    let kept: Vec<String> = std::fs::read_to_string(&path)
        .ok()
        .filter(|t| t.lines().next() == Some(header))
        .map(|t| {
            t.lines()
                .skip(1)
                .filter(|r| !mine(r))
                .map(String::from)
                .collect()
        })
        .unwrap_or_default();
    let mut out = format!("{header}\n");
    for r in kept.into_iter().chain(rows) {
        out.push_str(&r);
        out.push('\n');
    }
    bubbly::geom::write_atomic(&path, out.as_bytes()).unwrap();
    println!("wrote {}", path.display());
}
