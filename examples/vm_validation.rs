//! Validation of the continuum tip-vm prediction against discrete VM shells (issue: discrete VM
//! shells, item 8). For (T,0) Caspar–Klug shells and Γ_a = Γ_b = Γ from 0.4 to 1.6, minimise at
//! V_c = 1 and record the pentagons' opening half-angle and apical/basal area ratio beside the
//! continuum `vm_reference` of the tip-vm scene (default options) in `data/vm_shells_tipvm.csv`.
//! The continuum prediction for every option set goes to `data/vm_shells_tipvm_options.csv`, and
//! the RMS distance of each option set to the largest shells is printed.
//!
//! Resumable: converged (or collapsed) rows already in the CSV are kept and skipped (their
//! continuum columns are recomputed with the current default options). Usage:
//! `cargo run --release --example vm_validation [-- --t 4,8,12,16,20 --gammas 0.4:1.6:0.1
//! --max-seconds 600 --redo-collapsed]`

use bubbly::constrained::SolverOptions;
use bubbly::continuum::{
    scene::{Scene, SceneKind, SceneSpec},
    solve,
};
use bubbly::params::{Formulas, FreeCap, KIco, Options, R0Choice, Tensions, Tissue};
use bubbly::shell::measure::measure;
use bubbly::shell::{caspar_klug, minimise};
use std::collections::HashSet;
use std::io::Write;

const CSV: &str = "data/vm_shells_tipvm.csv";
const CSV_OPT: &str = "data/vm_shells_tipvm_options.csv";
const HEADER: &str = "t1,t2,gamma,n_cells,pentagon_half_angle_deg,pentagon_area_ratio,hexagon_height_mean,continuum_half_angle_deg,continuum_area_ratio,converged";

fn continuum(gamma: f64, options: Options) -> Option<(f64, f64, bool)> {
    let mut spec = SceneSpec::new(SceneKind::TipVm, 5, gamma).ok()?;
    spec.options = options;
    let scene = Scene::new(spec).ok()?;
    let r = solve::vm_reference(&scene).ok()?;
    Some((r.half_angle.to_degrees(), r.area_ratio, r.collapsed))
}

fn fmt(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.10}"),
        _ => String::new(),
    }
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let mut ts: Vec<u32> = vec![4, 8, 12, 16, 20];
    let mut gammas: Vec<f64> = (0..=12).map(|i| 0.4 + 0.1 * i as f64).collect();
    let mut max_seconds = 600.0;
    let mut redo_collapsed = false;
    let mut i = 1;
    while i < args.len() {
        match args[i].as_str() {
            "--t" => {
                ts = args
                    .get(i + 1)
                    .ok_or("--t needs a list")?
                    .split(',')
                    .map(|s| s.parse().map_err(|_| format!("bad T '{s}'")))
                    .collect::<Result<_, _>>()?;
                i += 2;
            }
            "--gammas" => {
                let p: Vec<f64> = args
                    .get(i + 1)
                    .ok_or("--gammas needs lo:hi:step")?
                    .split(':')
                    .map(|s| s.parse().map_err(|_| format!("bad number '{s}'")))
                    .collect::<Result<_, _>>()?;
                if p.len() != 3 || !(p[2] > 0.0) {
                    return Err("--gammas expects lo:hi:step".into());
                }
                let n = ((p[1] - p[0]) / p[2] + 1e-9).floor() as usize;
                gammas = (0..=n).map(|k| p[0] + p[2] * k as f64).collect();
                i += 2;
            }
            "--max-seconds" => {
                max_seconds = args
                    .get(i + 1)
                    .and_then(|s| s.parse().ok())
                    .ok_or("--max-seconds needs a number")?;
                i += 2;
            }
            "--redo-collapsed" => {
                redo_collapsed = true;
                i += 1;
            }
            other => return Err(format!("unknown argument '{other}'")),
        }
    }
    std::fs::create_dir_all("data").map_err(|e| e.to_string())?;
    // Resume: keep rows already written that converged or whose pentagon collapsed (a non-smooth
    // minimum that never converges); rows cut off by the time limit are redone.
    let mut done: HashSet<(u32, u32, String)> = HashSet::new();
    let existing = std::fs::read_to_string(CSV).unwrap_or_default();
    let mut kept = vec![HEADER.to_string()];
    if existing.starts_with(HEADER) {
        for line in existing.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            if f.len() < 10 {
                continue;
            }
            let collapsed = f[5].parse::<f64>().map(|r| r < 1e-3).unwrap_or(false);
            if f[9] == "true" || (collapsed && !redo_collapsed) {
                done.insert((
                    f[0].parse().unwrap_or(0),
                    f[1].parse().unwrap_or(0),
                    f[2].to_string(),
                ));
                // The continuum columns follow the library's current default options.
                let g: f64 = f[2]
                    .parse()
                    .map_err(|_| format!("bad gamma in {CSV}: {line}"))?;
                let cont = continuum(g, Options::default());
                let mut f: Vec<String> = f.iter().map(|s| s.to_string()).collect();
                f[7] = fmt(cont.map(|c| c.0));
                f[8] = fmt(cont.map(|c| c.1));
                kept.push(f.join(","));
            }
        }
    }
    std::fs::write(CSV, kept.join("\n") + "\n").map_err(|e| e.to_string())?;
    let mut out = std::fs::OpenOptions::new()
        .append(true)
        .open(CSV)
        .map_err(|e| e.to_string())?;
    let total = ts.len() * gammas.len();
    let mut k = 0;
    for &t in &ts {
        for &g in &gammas {
            k += 1;
            let gs = format!("{g:.4}");
            if done.contains(&(t, 0, gs.clone())) {
                continue;
            }
            let mut shell = caspar_klug(t, 0, g, g).map_err(|e| e.to_string())?;
            let rep = minimise(
                &mut shell,
                &SolverOptions {
                    tol: 1e-8,
                    max_seconds: Some(max_seconds),
                    ..SolverOptions::vm()
                },
            )
            .map_err(|e| e.to_string())?;
            let m = measure(&shell);
            let p = m.class(5).ok_or("no pentagons")?;
            let hex_h = m.class(6).map(|c| c.height_mean);
            let cont = continuum(g, Options::default());
            writeln!(
                out,
                "{t},0,{gs},{},{:.10},{:.10},{},{},{},{}",
                shell.n_cells(),
                p.half_angle_deg_mean,
                p.area_ratio_mean,
                fmt(hex_h),
                fmt(cont.map(|c| c.0)),
                fmt(cont.map(|c| c.1)),
                rep.converged()
            )
            .map_err(|e| e.to_string())?;
            out.flush().map_err(|e| e.to_string())?;
            eprintln!(
                "[{k}/{total}] ({t},0) Γ={g:.2}: δ/2 = {:.4}°, A_a/A_b = {:.4}, hex h = {:.4} (h̃ = {:.4}); continuum {:?}; {} iters, |p| = {:.1e}, {:.1}s {}",
                p.half_angle_deg_mean,
                p.area_ratio_mean,
                hex_h.unwrap_or(f64::NAN),
                Tissue::new(Tensions::equal(g).map_err(|e| e.to_string())?).height,
                cont,
                rep.iterations,
                rep.grad_norm,
                rep.wall_seconds,
                if rep.converged() { "" } else { "NOT CONVERGED" }
            );
        }
    }
    // Continuum predictions for every option set, and their distance to the largest shells.
    let rows = std::fs::read_to_string(CSV).map_err(|e| e.to_string())?;
    let tmax = ts.iter().copied().max().unwrap_or(0);
    let shells: Vec<(f64, f64, f64)> = rows
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f.len() >= 10 && f[0].parse::<u32>().ok() == Some(tmax) && f[9] == "true")
                .then(|| Some((f[2].parse().ok()?, f[4].parse().ok()?, f[5].parse().ok()?)))
                .flatten()
        })
        .collect();
    let mut opt = std::fs::File::create(CSV_OPT).map_err(|e| e.to_string())?;
    writeln!(
        opt,
        "r0,free_cap,k_ico,formulas,gamma,half_angle_deg,area_ratio,collapsed"
    )
    .map_err(|e| e.to_string())?;
    eprintln!(
        "option set (r0, free_cap, k_ico, formulas): RMS Δ(δ/2) [deg] and RMS Δ(area ratio) vs the ({tmax},0) shells over {} Γ",
        shells.len()
    );
    for r0 in [R0Choice::Mid, R0Choice::Apical, R0Choice::Basal] {
        for free_cap in [FreeCap::Basal, FreeCap::Apical] {
            for k_ico in [KIco::Off, KIco::InYoung, KIco::InKappa, KIco::InBending] {
                for formulas in [Formulas::Corrected, Formulas::Printed] {
                    let o = Options {
                        r0,
                        free_cap,
                        k_ico,
                        formulas,
                        ..Options::default()
                    };
                    let (mut sa, mut sr, mut n) = (0.0, 0.0, 0usize);
                    for &g in &gammas {
                        let c = continuum(g, o);
                        writeln!(
                            opt,
                            "{r0:?},{free_cap:?},{k_ico:?},{formulas:?},{g:.4},{},{},{}",
                            fmt(c.map(|c| c.0)),
                            fmt(c.map(|c| c.1)),
                            c.map(|c| c.2.to_string()).unwrap_or_default()
                        )
                        .map_err(|e| e.to_string())?;
                        if let (Some(c), Some(s)) =
                            (c, shells.iter().find(|s| (s.0 - g).abs() < 1e-9))
                        {
                            if c.0.is_finite() && c.1.is_finite() {
                                sa += (c.0 - s.1).powi(2);
                                sr += (c.1 - s.2).powi(2);
                                n += 1;
                            }
                        }
                    }
                    if n > 0 {
                        eprintln!(
                            "  {r0:?}, {free_cap:?}, {k_ico:?}, {formulas:?}: {:.3}, {:.4}  (n = {n})",
                            (sa / n as f64).sqrt(),
                            (sr / n as f64).sqrt()
                        );
                    } else {
                        eprintln!(
                            "  {r0:?}, {free_cap:?}, {k_ico:?}, {formulas:?}: no comparable points"
                        );
                    }
                }
            }
        }
    }
    Ok(())
}
