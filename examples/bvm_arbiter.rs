//! The bubbly arbiter: Caspar–Klug (T,0) BVM shells against the continuum `tip` scene, over
//! shell models that differ in what the tissue around the pentagons is:
//!
//! - `flat-hexagons`: every hexagon's faces flat (the VM's), the twelve pentagons curved — the
//!   discrete counterpart of the tip scene (a bubbly defect cell in a VM tissue);
//! - `paper`: every cell curved, κ_if = 5 on the hexagons' interfaces only (a lateral face between
//!   a pentagon and a hexagon takes the mean, 2.5) — the paper's Fig. energy_landscapes_extrusion
//!   (g–i) reading "a bubbly defect cell surrounded by VM cells";
//! - `paper-all`: κ_if = 5 on every interface (the sentence's other reading);
//!
//!   both bending models start flat: level 0 has the stiffened cells' faces flat (κ_if → ∞) and
//!   turns them curved before refining (`RunSpec::flat_below`), so their level-0 rows are that
//!   limit, not level 0 with bending;
//! - `bubbly`: every cell curved, no bending (the measured effect of a bubbly tissue).
//!
//! Every shell (T, Γ) is one pipeline run (`bubbly::pipeline`, cached under
//! `data/bvm_arbiter_runs/`, so a rerun resumes): VM start, then BVM levels 0–2 with collapse
//! handling and the regularised scheme from level 1 on (`Tangential::AverageAll`); each level's
//! minimum is measured (`RunResult::level_cells`). Limits are iteration and round counts; the
//! wall-clock limit is only a safety net (a run stopped by it is reported unconverged).
//!
//! Writes `data/bvm_arbiter.csv` (one row per (T, Γ, level): convergence, |p|, max |V − 1|, the
//! pentagons' δ/2, luminal edge a = sqrt(A_luminal / ζ₅), luminal/outer area ratio, outer area,
//! collapsed luminal faces, the level's time), `data/bvm_arbiter_limit.csv` (per Γ: the largest
//! usable shell's level-2 values, the level-1 → 2 change and the h → 0 extrapolation) and
//! `data/bvm_arbiter_rms.csv` (per continuum option set: the tip local minimum from the VM
//! reference against those shells, RMS over Γ, and the continuum's luminal-collapse Γ).
//!
//! Every CSV row names its model.
//!
//! Usage: `cargo run --release --example bvm_arbiter [-- --models flat-hexagons,bubbly --t 2,3,4,6
//! --t-bending 2,3 --t-bubbly 2 --gammas 0.6,0.9 --jobs 2]` (`--t-bending`, `--t-bubbly`: the sizes
//! of the bending models and of `bubbly`, default those of `--t`; `--gammas`: a subset of the Γ grid;
//! the CSVs hold only the runs asked for, so a subset run rewrites them with fewer rows;
//! `--cached-only`: only the runs already cached, the others listed as not run;
//! `--bending-level-1-from T`: the bending models' shells of size T and larger run to level 1 only;
//! (8,0) all-bubbly runs take minutes each, and at Γ = 0.6 its level 1 stopped at the round limit).
use bubbly::continuum::{scene::*, solve};
use bubbly::params::*;
use bubbly::pipeline::{
    CellRow, CellSet, Method, RunResult, RunSpec, ShellSpec, Tangential, load_cached, run_cached,
};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

const GAMMAS: [f64; 11] = [0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4];
const LEVEL: usize = 2;
/// A level counts if it converged to these (the acceptance).
const P_TOL: f64 = 1e-6;
const V_TOL: f64 = 1e-10;
/// A luminal face counts as collapsed below this fraction of the outer face's area.
const COLLAPSED: f64 = 1e-6;

/// The shell models (module docs), by their CSV names.
const MODELS: [&str; 4] = ["flat-hexagons", "paper", "paper-all", "bubbly"];

/// The run of one (model, T, Γ); `level1_from`: the bending models' sizes run to level 1 only
/// (`--bending-level-1-from`). Why: their level 2 starts from the level-1 minimum refined, far
/// above level 2's minimum, and on (6,0) at Γ = 0.9 it was still above level 1 after 420 Newton
/// steps and 1948 s (docs/shells.md, "Model (b)").
fn spec(model: &str, t: u32, gamma: f64, level1_from: Option<u32>) -> RunSpec {
    let bending = matches!(model, "paper" | "paper-all");
    let level = if bending && level1_from.is_some_and(|t0| t >= t0) {
        1
    } else {
        LEVEL
    };
    let mut s = RunSpec::new(ShellSpec::CasparKlug { t1: t, t2: 0 }, gamma, level);
    match model {
        "flat-hexagons" => s.flat = CellSet::Hexagons,
        "paper" => {
            s.kappa = 5.0;
            s.bending_cells = CellSet::Hexagons;
            // Level 0 is the κ_if → ∞ limit (the hexagons flat: model (a)'s level 0), turned
            // curved before the first refinement: from there levels 1–2 converge where bending
            // on level 0's fans ran away ((2,0) at Γ = 0.6) and reach the same minimum where both
            // converge ((2,0) Γ = 0.9, level 2: 13 digits; docs/shells.md).
            s.flat = CellSet::Hexagons;
            s.flat_below = Some(1);
        }
        "paper-all" => {
            s.kappa = 5.0;
            // The same continuation: level 0 all flat (the VM on level 0's mesh), every face
            // curved from level 1.
            s.flat = CellSet::All;
            s.flat_below = Some(1);
        }
        _ => {}
    }
    s.collapses = true;
    s.stop_unconverged = true;
    s.tangential = Tangential::AverageAll;
    if s.kappa > 0.0 {
        // The CLI's bending defaults: every level averaged (level 0's fan centres too), the `star`
        // scheme (star_perp runs away at level 1 or 2 on (2,0) at Γ = 0.4–0.6), and from this
        // flat start κ_if at once with 60 Newton steps per averaged round (under the κ_if ramp
        // the (3,0) level 2 at Γ = 0.6 stalled; docs/shells.md, "Model (b)").
        s.bending_defaults();
    }
    // Projected Newton throughout (the inner solves of the regularised levels too): at level 0 it
    // converges shells where the default's L-BFGS fallback stalls just above the tolerance
    // ((6,0) at Γ = 0.6: |p| = 4.8e-6 after 20 000 L-BFGS steps).
    s.method = Method::Newton;
    s.tol = P_TOL;
    s.max_iter = 2000;
    // Safety net only: every run here ends on its tolerance or its iteration/round limits.
    s.max_seconds = Some(1800.0);
    s
}

/// The pentagons' measurements at one level.
#[derive(Debug, Clone, Copy)]
struct Pent {
    half_angle_deg: f64,
    a: f64,
    ratio: f64,
    outer_area: f64,
    collapsed: usize,
}

fn pentagons(cells: &[CellRow]) -> Pent {
    let zeta = Polygon::new(5).expect("pentagon").zeta;
    let p: Vec<&CellRow> = cells.iter().filter(|c| c.neighbours == 5).collect();
    let k = p.len().max(1) as f64;
    let mean = |f: &dyn Fn(&CellRow) -> f64| p.iter().map(|c| f(c)).sum::<f64>() / k;
    Pent {
        half_angle_deg: mean(&|c| c.half_angle_deg),
        a: mean(&|c| (c.apical_area / zeta).sqrt()),
        ratio: mean(&|c| c.apical_area / c.basal_area),
        outer_area: mean(&|c| c.basal_area),
        collapsed: p
            .iter()
            .filter(|c| c.apical_area < COLLAPSED * c.basal_area)
            .count(),
    }
}

fn arg(name: &str) -> Option<String> {
    let a: Vec<String> = std::env::args().collect();
    a.iter()
        .position(|x| x == name)
        .and_then(|i| a.get(i + 1).cloned())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sizes = |flag: &str, default: &str| -> Result<Vec<u32>, std::num::ParseIntError> {
        arg(flag)
            .unwrap_or_else(|| default.into())
            .split(',')
            .map(|s| s.trim().parse())
            .collect()
    };
    let ts = sizes("--t", "2,3,4,6")?;
    let t_list = arg("--t").unwrap_or_else(|| "2,3,4,6".into());
    // The sizes of the bending models (`paper`, `paper-all`) and of `bubbly`, if not those of --t.
    let ts_bending = sizes("--t-bending", &t_list)?;
    let ts_bubbly = sizes("--t-bubbly", &t_list)?;
    let jobs: usize = arg("--jobs").map_or(Ok(2), |s| s.parse())?;
    let level1_from: Option<u32> = arg("--bending-level-1-from")
        .map(|s| s.parse())
        .transpose()?;
    // Only the runs already in the cache: the CSVs from what is done, nothing computed (the runs
    // left out are listed).
    let cached_only = std::env::args().any(|a| a == "--cached-only");
    // A subset of the Γ grid (each must be one of GAMMAS), e.g. to rerun one failing shell.
    let gammas: Vec<f64> = match arg("--gammas") {
        None => GAMMAS.to_vec(),
        Some(list) => list
            .split(',')
            .map(|g| {
                g.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| GAMMAS.iter().any(|k| (k - v).abs() < 1e-9))
                    .ok_or_else(|| format!("--gammas: '{g}' is not one of {GAMMAS:?}"))
            })
            .collect::<Result<_, _>>()?,
    };
    let models: Vec<&'static str> = match arg("--models") {
        None => MODELS.to_vec(),
        Some(list) => list
            .split(',')
            .map(|m| {
                MODELS
                    .iter()
                    .copied()
                    .find(|k| *k == m.trim())
                    .ok_or_else(|| format!("--models: unknown model '{m}' (know {MODELS:?})"))
            })
            .collect::<Result<_, _>>()?,
    };
    let cache = Path::new("data/bvm_arbiter_runs");
    std::fs::create_dir_all(cache)?;
    // Largest shells first, so the pool's last runs are short.
    let mut todo: Vec<(&str, u32, f64)> = models
        .iter()
        .flat_map(|&m| {
            let sizes = match m {
                "paper" | "paper-all" => &ts_bending,
                "bubbly" => &ts_bubbly,
                _ => &ts,
            };
            let gammas = &gammas;
            sizes
                .iter()
                .flat_map(move |&t| gammas.iter().map(move |&g| (m, t, g)))
        })
        .collect();
    todo.sort_by_key(|&(_, t, _)| std::cmp::Reverse(t));
    let clock = Instant::now();
    let next = AtomicUsize::new(0);
    let done: Mutex<BTreeMap<(&str, u32, i64), RunResult>> = Mutex::new(BTreeMap::new());
    let failed: Mutex<Vec<String>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&(model, t, g)) = todo.get(i) else {
                        break;
                    };
                    let t0 = Instant::now();
                    if cached_only && load_cached(&spec(model, t, g, level1_from), cache).is_none()
                    {
                        failed
                            .lock()
                            .unwrap()
                            .push(format!("{model} ({t},0) Γ = {g}: not run (--cached-only)"));
                        continue;
                    }
                    match run_cached(&spec(model, t, g, level1_from), cache) {
                        Ok((r, cached)) => {
                            if !cached {
                                eprintln!(
                                    "{model} ({t},0) Γ = {g}: converged = {} in {:.1} s ({})",
                                    r.converged,
                                    t0.elapsed().as_secs_f64(),
                                    r.message
                                );
                            }
                            done.lock()
                                .unwrap()
                                .insert((model, t, (g * 1000.0).round() as i64), r);
                        }
                        Err(e) => failed
                            .lock()
                            .unwrap()
                            .push(format!("{model} ({t},0) Γ = {g}: {e}")),
                    }
                }
            });
        }
    });
    for f in failed.lock().unwrap().iter() {
        eprintln!("failed: {f}");
    }
    let done = done.into_inner().unwrap();
    eprintln!("shell runs: {:.1} s wall", clock.elapsed().as_secs_f64());

    // Per (T, Γ, level) rows; a level is usable if it and every level before it converged.
    let mut out = std::fs::File::create("data/bvm_arbiter.csv")?;
    writeln!(
        out,
        "model,t,gamma,level,n_cells,converged,usable,grad_norm,max_volume_error,energy,\
         pent_half_angle_deg,pent_a,pent_area_ratio,pent_outer_area,pent_collapsed,seconds,message"
    )?;
    // best[(model, Γ key)] = (T, [Pent per level])
    let mut best: BTreeMap<(&str, i64), (u32, Vec<Pent>)> = BTreeMap::new();
    for (&(model, t, gk), r) in &done {
        let mut ok_so_far = true;
        let mut pents = Vec::new();
        for (l, (lev, cells)) in r.levels.iter().zip(&r.level_cells).enumerate() {
            let usable = ok_so_far
                && lev.converged
                && lev.grad_norm <= P_TOL
                && lev.max_volume_error <= V_TOL;
            ok_so_far = usable;
            let p = pentagons(cells);
            if usable {
                pents.push(p);
            }
            writeln!(
                out,
                "{model},{t},{},{l},{},{},{},{:e},{:e},{},{},{},{},{},{},{:.3},\"{}\"",
                gk as f64 / 1000.0,
                r.n_cells,
                lev.converged as u8,
                usable as u8,
                lev.grad_norm,
                lev.max_volume_error,
                lev.energy,
                p.half_angle_deg,
                p.a,
                p.ratio,
                p.outer_area,
                p.collapsed,
                lev.wall_seconds,
                lev.message.replace('"', "'")
            )?;
        }
        // The largest shell whose levels 0..=LEVEL are all usable.
        if pents.len() == LEVEL + 1 && best.get(&(model, gk)).is_none_or(|b| b.0 < t) {
            best.insert((model, gk), (t, pents));
        }
    }

    // Per Γ: level 2, its change from level 1, and the h → 0 extrapolation (error ∝ h², h halves
    // per level) where the change shrinks from level to level; else level 2 itself.
    let mut lim = std::fs::File::create("data/bvm_arbiter_limit.csv")?;
    writeln!(
        lim,
        "model,gamma,t,quantity,level0,level1,level2,change_1_2,converging,limit"
    )?;
    type Get = fn(&Pent) -> f64;
    let quantities: [(&str, Get); 4] = [
        ("half_angle_deg", |p| p.half_angle_deg),
        ("a", |p| p.a),
        ("area_ratio", |p| p.ratio),
        ("outer_area", |p| p.outer_area),
    ];
    let mut limits: BTreeMap<(&str, i64), [f64; 4]> = BTreeMap::new();
    println!(
        "BVM shells (largest usable T per model and Γ; values at h → 0 where levels converge):"
    );
    println!(
        "{:<14} {:>5} {:>4} {:>10} {:>8} {:>8} {:>9} {:>10}",
        "model", "Γ", "T", "δ/2 (°)", "a", "ratio", "outer A", "collapsed"
    );
    for (&(model, gk), (t, p)) in &best {
        let mut vals = [0.0; 4];
        for (qi, (name, get)) in quantities.iter().enumerate() {
            let v: Vec<f64> = p.iter().map(get).collect();
            let (d01, d12) = (v[1] - v[0], v[2] - v[1]);
            let converging = d12.abs() < d01.abs();
            let limit = if converging { v[2] + d12 / 3.0 } else { v[2] };
            vals[qi] = limit;
            writeln!(
                lim,
                "{model},{},{t},{name},{},{},{},{},{},{}",
                gk as f64 / 1000.0,
                v[0],
                v[1],
                v[2],
                d12,
                converging as u8,
                limit
            )?;
        }
        limits.insert((model, gk), vals);
        println!(
            "{model:<14} {:>5.2} {:>4} {:>10.3} {:>8.4} {:>8.4} {:>9.4} {:>10}",
            gk as f64 / 1000.0,
            t,
            vals[0],
            vals[1],
            vals[2],
            vals[3],
            p[LEVEL].collapsed
        );
    }
    if limits.is_empty() {
        return Err("no (T,0) shell converged at every level".into());
    }

    // The continuum tip scene's local minimum from the VM reference, per option set.
    let mut rms = std::fs::File::create("data/bvm_arbiter_rms.csv")?;
    writeln!(
        rms,
        "model,r0,free_cap,k_ico,formulas,bndry_faces,rms_half_angle_deg,rms_a,rms_area_ratio,\
         rms_outer_area,luminal_collapse_gamma,points,unconverged"
    )?;
    println!("\ncontinuum tip local minimum against the shells above (RMS over Γ):");
    println!(
        "{:<14} {:<7} {:<7} {:<10} {:<10} {:<5} {:>9} {:>7} {:>7} {:>8} {:>9}",
        "model",
        "r0",
        "cap",
        "k_ico",
        "formulas",
        "faces",
        "δ/2 (°)",
        "a",
        "ratio",
        "outer A",
        "collapse Γ"
    );
    for &model in &models {
        for r0 in [R0Choice::Mid, R0Choice::Apical, R0Choice::Basal] {
            for free_cap in [FreeCap::Basal, FreeCap::Apical] {
                for k_ico in [KIco::Off, KIco::InYoung, KIco::InKappa, KIco::InBending] {
                    for formulas in [Formulas::Corrected, Formulas::Printed] {
                        for bndry_faces in [BndryFaces::N, BndryFaces::Five] {
                            let options = Options {
                                r0,
                                free_cap,
                                k_ico,
                                formulas,
                                bndry_faces,
                            };
                            let mut sq = [0.0; 4];
                            let (mut n, mut skipped) = (0usize, 0usize);
                            for (&(_, gk), v) in limits.iter().filter(|(k, _)| k.0 == model) {
                                let mut sp = SceneSpec::new(SceneKind::Tip, 5, gk as f64 / 1000.0)?;
                                sp.options = options;
                                let Ok(scene) = Scene::new(sp) else { continue };
                                let Ok(s) = solve::summarise(&scene, &scene) else {
                                    continue;
                                };
                                let lm = s.local_min;
                                // An unconverged descent is no minimum to compare with.
                                if !lm.converged {
                                    skipped += 1;
                                    continue;
                                }
                                // Curved areas on both sides: the continuum's caps ζ a² + π h²,
                                // the shells' triangulated faces.
                                let Ok(ev) = scene.evaluate(lm.half_angle, lm.a) else {
                                    continue;
                                };
                                let c = [
                                    lm.half_angle.to_degrees(),
                                    lm.a,
                                    ev.core.area_a / ev.core.area_b,
                                    s.local_min_outer_area,
                                ];
                                for k in 0..4 {
                                    sq[k] += (c[k] - v[k]).powi(2);
                                }
                                n += 1;
                            }
                            let mut sp = SceneSpec::new(SceneKind::Tip, 5, 1.0)?;
                            sp.options = options;
                            let collapse = solve::luminal_collapse_gamma(&sp, 0.6, 3.0, 1e-5)
                                .map(|g| format!("{g:.3}"))
                                .unwrap_or_else(|_| "none".into());
                            let r: Vec<f64> = sq
                                .iter()
                                .map(|s| {
                                    if n > 0 {
                                        (s / n as f64).sqrt()
                                    } else {
                                        f64::NAN
                                    }
                                })
                                .collect();
                            // The options' own (serde, CLI) names, which `fig bvm_arbiter` reads back.
                            let v = serde_json::to_value(options)?;
                            let name = |k: &str| v[k].as_str().unwrap_or("?").to_string();
                            println!(
                                "{model:<14} {:<7} {:<7} {:<10} {:<10} {:<5} {:>9.2} {:>7.4} {:>7.4} {:>8.4} {:>9}  ({n} Γ, {skipped} unconverged)",
                                name("r0"),
                                name("free_cap"),
                                name("k_ico"),
                                name("formulas"),
                                name("bndry_faces"),
                                r[0],
                                r[1],
                                r[2],
                                r[3],
                                collapse
                            );
                            writeln!(
                                rms,
                                "{model},{},{},{},{},{},{},{},{},{},{},{n},{skipped}",
                                name("r0"),
                                name("free_cap"),
                                name("k_ico"),
                                name("formulas"),
                                name("bndry_faces"),
                                r[0],
                                r[1],
                                r[2],
                                r[3],
                                collapse
                            )?;
                        }
                    }
                }
            }
        }
    }
    eprintln!("total {:.1} s wall", clock.elapsed().as_secs_f64());
    Ok(())
}
