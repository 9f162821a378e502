//! `bubbly`: the command-line face of the library. Each subcommand prints a short text report, or
//! with `--json` one JSON object echoing the parameters and options used. Errors go to stderr as
//! one line, with exit code 2.

mod bvm_cmd;
mod shell_cmd;

use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::continuum::{ContinuumError, solve};
use bubbly::params::{Formulas, FreeCap, KIco, Options, R0Choice, Tensions};
use clap::{Args, Parser, Subcommand, ValueEnum};
use serde_json::{Value, json};
use std::io::Write;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "bubbly",
    version,
    about = "Cell bulging and extrusion at topological defects in curved epithelia"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// E_core of a defect cell at one (δ/2, a): cap heights from the volume constraint.
    Core(CoreArgs),
    /// The VM reference at an icosahedral tip: δ/2 minimising the defect model on the vertex line.
    TipVm(TipArgs),
    /// A bubbly defect at an icosahedral tip: VM reference, local minimum, extruded, fully bulged.
    Tip(TipArgs),
    /// A defect in a curvature-screened sphere (fixed R_B = 3 r0_hex, background radius R_bg).
    Screened(ScreenedArgs),
    /// The critical defect tension below which the bulged minimum gives way (screened scene).
    Critical(CriticalArgs),
    /// An energy landscape ΔE(δ/2, a) written as CSV.
    Landscape(LandscapeArgs),
    /// Discrete shells: vertex model (--model vm) or bubbly vertex model (--model bvm).
    Shell(shell_cmd::ShellArgs),
    /// Bubbly vertex-model shells: the same as `shell --model bvm`.
    Bvm(shell_cmd::ShellArgs),
}

/// The model options: the paper's ambiguous readings (see README, "Options").
#[derive(Args, Clone, Copy)]
struct OptionArgs {
    /// Inner radius r0 of the tissue ring.
    #[arg(long, value_enum, default_value_t = R0Arg::Mid)]
    r0: R0Arg,
    /// Which face carries the free cap (basal = reading II, apical = reading I).
    #[arg(long, value_enum, default_value_t = FreeCapArg::Basal)]
    free_cap: FreeCapArg,
    /// Where the nonlinearity correction k_ico = 1/2 enters: nowhere, Y·k_ico, κ/k_ico, or κ/k_ico and κ_G/k_ico.
    #[arg(long, value_enum, default_value_t = KIcoArg::InBending)]
    k_ico: KIcoArg,
    /// Printed or corrected formulas (errata).
    #[arg(long, value_enum, default_value_t = FormulasArg::Corrected)]
    formulas: FormulasArg,
    /// Absolute tolerance of the cap-height root (volume and height).
    #[arg(long, default_value_t = bubbly::continuum::core::CAP_TOL)]
    cap_tol: f64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(ValueEnum, Clone, Copy)]
enum R0Arg {
    Mid,
    Apical,
    Basal,
}
#[derive(ValueEnum, Clone, Copy)]
enum FreeCapArg {
    Basal,
    Apical,
}
#[derive(ValueEnum, Clone, Copy)]
enum KIcoArg {
    Off,
    InYoung,
    InKappa,
    InBending,
}
#[derive(ValueEnum, Clone, Copy)]
enum FormulasArg {
    Corrected,
    Printed,
}
#[derive(ValueEnum, Clone, Copy)]
enum SceneArg {
    Core,
    TipVm,
    Tip,
    Screened,
    Line,
}

impl SceneArg {
    fn kind(self) -> SceneKind {
        match self {
            SceneArg::Core => SceneKind::Core,
            SceneArg::TipVm => SceneKind::TipVm,
            SceneArg::Tip => SceneKind::Tip,
            SceneArg::Screened => SceneKind::Screened,
            SceneArg::Line => SceneKind::Line,
        }
    }
}

impl OptionArgs {
    fn options(&self) -> Options {
        Options {
            r0: match self.r0 {
                R0Arg::Mid => R0Choice::Mid,
                R0Arg::Apical => R0Choice::Apical,
                R0Arg::Basal => R0Choice::Basal,
            },
            free_cap: match self.free_cap {
                FreeCapArg::Basal => FreeCap::Basal,
                FreeCapArg::Apical => FreeCap::Apical,
            },
            k_ico: match self.k_ico {
                KIcoArg::Off => KIco::Off,
                KIcoArg::InYoung => KIco::InYoung,
                KIcoArg::InKappa => KIco::InKappa,
                KIcoArg::InBending => KIco::InBending,
            },
            formulas: match self.formulas {
                FormulasArg::Corrected => Formulas::Corrected,
                FormulasArg::Printed => Formulas::Printed,
            },
        }
    }
}

/// Tissue tensions: Γ for both faces, or Γ_a and Γ_b separately.
#[derive(Args, Clone, Copy)]
struct TensionArgs {
    /// Apical = basal tension Γ of the tissue (units of Γ_l).
    #[arg(long, default_value_t = 0.9)]
    gamma: f64,
    /// Apical tension Γ_a (overrides --gamma for the apical face).
    #[arg(long)]
    gamma_a: Option<f64>,
    /// Basal tension Γ_b (overrides --gamma for the basal face).
    #[arg(long)]
    gamma_b: Option<f64>,
}

impl TensionArgs {
    fn tensions(&self) -> Result<Tensions, ContinuumError> {
        Ok(Tensions::new(
            self.gamma_a.unwrap_or(self.gamma),
            self.gamma_b.unwrap_or(self.gamma),
        )?)
    }
}

#[derive(Args)]
struct CoreArgs {
    /// Number of sides of the defect cell (n ≥ 3).
    #[arg(long, default_value_t = 5)]
    n: u32,
    #[command(flatten)]
    tensions: TensionArgs,
    /// Half opening angle δ/2 in degrees.
    #[arg(long)]
    half_angle_deg: f64,
    /// Apical edge length a.
    #[arg(long)]
    a: f64,
    #[command(flatten)]
    opts: OptionArgs,
}

/// Arguments of the icosahedral-tip scenes (tip-vm and tip).
#[derive(Args)]
struct TipArgs {
    /// Number of sides of the defect cell (a disclination needs n < 6).
    #[arg(long, default_value_t = 5)]
    n: u32,
    #[command(flatten)]
    tensions: TensionArgs,
    #[command(flatten)]
    opts: OptionArgs,
}

#[derive(Args)]
struct ScreenedArgs {
    /// Number of sides (5: q_s = 1/6; 6: q_s = 0; any n ≥ 3).
    #[arg(long, default_value_t = 5)]
    n: u32,
    #[command(flatten)]
    tensions: TensionArgs,
    /// The defect cell's own apical = basal tension Γ_defect (default: the tissue's Γ).
    #[arg(long)]
    gamma_defect: Option<f64>,
    /// Background radius R_bg in units of h̃.
    #[arg(long, default_value_t = 5.0)]
    rbg_over_h: f64,
    /// Apical line tension τ on the defect's edges (the line scene when > 0).
    #[arg(long, default_value_t = 0.0)]
    tau: f64,
    #[command(flatten)]
    opts: OptionArgs,
}

#[derive(Args)]
struct CriticalArgs {
    #[arg(long, default_value_t = 5)]
    n: u32,
    #[command(flatten)]
    tensions: TensionArgs,
    /// R_bg/h̃: one value, or a range START:END:COUNT (inclusive, COUNT ≥ 2 points).
    #[arg(long, default_value = "5")]
    rbg_over_h: String,
    /// Tolerance on Γ_defect^crit.
    #[arg(long, default_value_t = 1e-6)]
    tol: f64,
    /// Write the curve as CSV to this file (ranges).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    #[command(flatten)]
    opts: OptionArgs,
}

#[derive(Args)]
struct LandscapeArgs {
    #[arg(long, value_enum, default_value_t = SceneArg::Tip)]
    scene: SceneArg,
    /// Defect, tissue, background radius (screened and line scenes) and τ (line scene).
    #[command(flatten)]
    params: ScreenedArgs,
    /// Grid NHALFxNA, e.g. 201x201.
    #[arg(long, default_value = "201x201")]
    grid: String,
    /// Output CSV file.
    #[arg(long)]
    out: std::path::PathBuf,
}

fn main() -> ExitCode {
    // A closed pipe (`bubbly ... | head`) ends the process quietly, as for other Unix tools,
    // instead of a panic in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default action of one signal before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("bubbly: error: {msg}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<(), String> {
    let err = |e: ContinuumError| e.to_string();
    match cli.command {
        Command::Core(a) => cmd_core(&a).map_err(err),
        Command::TipVm(a) => cmd_tip_vm(&a).map_err(err),
        Command::Tip(a) => cmd_tip(&a).map_err(err),
        Command::Screened(a) => cmd_screened(&a).map_err(err),
        Command::Critical(a) => cmd_critical(&a),
        Command::Landscape(a) => cmd_landscape(&a),
        Command::Shell(a) => shell(&a),
        Command::Bvm(mut a) => {
            a.model = shell_cmd::Model::Bvm;
            shell(&a)
        }
    }
}

/// `bubbly shell` (and `bubbly bvm`): the VM or the BVM run of the flags.
fn shell(a: &shell_cmd::ShellArgs) -> Result<(), String> {
    match a.model {
        shell_cmd::Model::Vm => shell_cmd::run(a),
        shell_cmd::Model::Bvm => bvm_cmd::run(a),
    }
}

fn spec(
    kind: SceneKind,
    n: u32,
    t: &TensionArgs,
    o: &OptionArgs,
) -> Result<SceneSpec, ContinuumError> {
    let mut s = SceneSpec::new(kind, n, 1.0)?;
    s.tissue = t.tensions()?;
    s.options = o.options();
    s.cap_tol = o.cap_tol;
    Ok(s)
}

fn finite_or_null(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// Print a result: JSON (with the echoed inputs) or `key = value` lines, nested keys dotted.
fn emit(json_mode: bool, inputs: Value, result: Value) {
    let mut out = std::io::stdout().lock();
    if json_mode {
        let v = json!({ "input": inputs, "result": result });
        let _ = writeln!(
            out,
            "{}",
            serde_json::to_string_pretty(&v).unwrap_or_default()
        );
    } else {
        let mut lines = Vec::new();
        flatten("", &result, &mut lines);
        let width = lines.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
        for (k, v) in lines {
            let _ = writeln!(out, "{k:<width$} = {v}");
        }
    }
}

fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, String)>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        Value::Array(xs) if xs.iter().any(|x| x.is_object()) => {
            for (i, x) in xs.iter().enumerate() {
                flatten(&format!("{prefix}[{i}]"), x, out);
            }
        }
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

fn echo(spec: &SceneSpec) -> Value {
    json!({
        "scene": spec.kind, "n": spec.n, "gamma_a": spec.tissue.gamma_a, "gamma_b": spec.tissue.gamma_b,
        "defect": spec.defect, "rbg_over_h": spec.rbg_over_h, "tau": spec.tau,
        "options": spec.options, "cap_tol": spec.cap_tol,
    })
}

fn cmd_core(a: &CoreArgs) -> Result<(), ContinuumError> {
    let s = spec(SceneKind::Core, a.n, &a.tensions, &a.opts)?;
    let scene = Scene::new(s)?;
    // Outside the domain (an error) is not the same as infeasible (reported as such).
    if !(a.a.is_finite() && a.a >= 0.0) {
        return Err(ContinuumError::Domain(format!(
            "--a must be finite and >= 0, got {}",
            a.a
        )));
    }
    if !(a.half_angle_deg.is_finite() && (0.0..90.0).contains(&a.half_angle_deg)) {
        return Err(ContinuumError::Domain(format!(
            "--half-angle-deg must be in [0, 90), got {}",
            a.half_angle_deg
        )));
    }
    let h = a.half_angle_deg.to_radians();
    let mut inputs = echo(&s);
    inputs["half_angle_deg"] = json!(a.half_angle_deg);
    inputs["a"] = json!(a.a);
    let res = match scene.core_state(h, a.a) {
        Ok(c) => json!({
            "feasible": true, "energy": c.energy, "h_a": c.h_a, "h_b": c.h_b, "b": c.b,
            "volume": c.volume, "a_max": finite_or_null(scene.cell.a_max(h).unwrap_or(f64::NAN)),
        }),
        Err(e @ ContinuumError::Infeasible { .. }) => json!({
            "feasible": false, "reason": e.to_string(),
            "a_max": finite_or_null(scene.cell.a_max(h).unwrap_or(f64::NAN)),
        }),
        Err(e) => return Err(e),
    };
    emit(a.opts.json, inputs, res);
    Ok(())
}

fn vm_json(r: &solve::VmReference) -> Value {
    json!({
        "half_angle_deg": r.half_angle.to_degrees(), "a": r.a, "b": r.b,
        "r_b": r.r_b, "energy": r.energy, "area_ratio": finite_or_null(r.area_ratio), "collapsed": r.collapsed,
    })
}

fn cmd_tip_vm(a: &TipArgs) -> Result<(), ContinuumError> {
    let s = spec(SceneKind::TipVm, a.n, &a.tensions, &a.opts)?;
    let r = solve::vm_reference(&Scene::new(s)?)?;
    emit(a.opts.json, echo(&s), vm_json(&r));
    Ok(())
}

fn summary_json(s: &solve::SceneSummary) -> Value {
    json!({
        "vm_reference": vm_json(&s.vm_reference),
        "local_min": {
            "half_angle_deg": s.local_min.half_angle.to_degrees(), "a": s.local_min.a,
            "delta_e": s.local_min_delta_e, "outer_area": s.local_min_outer_area,
            "extruded": s.local_min.extruded, "converged": s.local_min.converged,
            "iterations": s.local_min.iterations, "projected_gradient": s.local_min.projected_gradient,
        },
        "extruded_delta_e": s.extruded_delta_e,
        "fully_bulged": match (s.fully_bulged_half_angle, s.fully_bulged_delta_e) {
            (Some(h), Some(e)) => json!({ "half_angle_deg": h.to_degrees(), "delta_e": e }),
            _ => Value::Null,
        },
    })
}

fn cmd_tip(a: &TipArgs) -> Result<(), ContinuumError> {
    let s = spec(SceneKind::Tip, a.n, &a.tensions, &a.opts)?;
    let scene = Scene::new(s)?;
    let sum = solve::summarise(&scene, &scene)?;
    emit(a.opts.json, echo(&s), summary_json(&sum));
    Ok(())
}

fn cmd_screened(a: &ScreenedArgs) -> Result<(), ContinuumError> {
    let kind = if a.tau > 0.0 {
        SceneKind::Line
    } else {
        SceneKind::Screened
    };
    let mut s = spec(kind, a.n, &a.tensions, &a.opts)?;
    s.rbg_over_h = Some(a.rbg_over_h);
    s.tau = a.tau;
    let reference = Scene::new(s)?;
    if let Some(gd) = a.gamma_defect {
        s.defect = Some(Tensions::equal(gd)?);
    }
    let scene = Scene::new(s)?;
    let sum = solve::summarise(&scene, &reference)?;
    emit(a.opts.json, echo(&s), summary_json(&sum));
    Ok(())
}

/// Parse `X` or `START:END:COUNT`.
fn parse_range(s: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let num = |p: &str| -> Result<f64, String> {
        p.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("malformed number '{p}' in range '{s}'"))
    };
    match parts.as_slice() {
        [x] => Ok(vec![num(x)?]),
        [a, b, n] => {
            let (a, b) = (num(a)?, num(b)?);
            let n: usize = n
                .trim()
                .parse()
                .map_err(|_| format!("malformed count '{n}' in range '{s}'"))?;
            if n < 2 {
                return Err(format!("a range needs COUNT >= 2, got {n} in '{s}'"));
            }
            Ok((0..n)
                .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
                .collect())
        }
        _ => Err(format!("malformed range '{s}': use X or START:END:COUNT")),
    }
}

/// Write a file atomically ([`bubbly::geom::write_atomic`]), creating its folder if needed.
fn write_atomic(path: &std::path::Path, contents: &[u8]) -> Result<(), String> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    bubbly::geom::write_atomic(path, contents).map_err(|e| e.to_string())
}

fn cmd_critical(a: &CriticalArgs) -> Result<(), String> {
    let radii = parse_range(&a.rbg_over_h)?;
    if !(a.tol > 0.0 && a.tol < 0.1) {
        return Err(format!("--tol must be in (0, 0.1), got {}", a.tol));
    }
    let mut s = spec(SceneKind::Screened, a.n, &a.tensions, &a.opts).map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for &r in &radii {
        s.rbg_over_h = Some(r);
        let c = Scene::new(s)
            .and_then(|_| solve::critical_defect_tension(&s, a.tol))
            .map_err(|e| format!("R_bg/h̃ = {r}: {e}"))?;
        rows.push((r, c));
    }
    if let Some(out) = &a.out {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record([
            "rbg_over_h",
            "gamma_defect_crit",
            "bracket",
            "last_half_angle_deg",
            "last_a",
        ])
        .map_err(|e| e.to_string())?;
        for (r, c) in &rows {
            w.write_record(
                [
                    r,
                    &c.gamma_defect_crit,
                    &c.bracket,
                    &c.last_bulged.half_angle.to_degrees(),
                    &c.last_bulged.a,
                ]
                .map(|v| v.to_string()),
            )
            .map_err(|e| e.to_string())?;
        }
        write_atomic(out, &w.into_inner().map_err(|e| e.to_string())?)?;
    }
    let mut inputs = echo(&s);
    inputs["rbg_over_h"] = json!(radii);
    inputs["tol"] = json!(a.tol);
    let res = if rows.len() == 1 {
        let c = &rows[0].1;
        json!({ "gamma_defect_crit": c.gamma_defect_crit, "bracket": c.bracket,
                "last_bulged_half_angle_deg": c.last_bulged.half_angle.to_degrees(), "last_bulged_a": c.last_bulged.a,
                "descents": c.evaluations })
    } else {
        json!({ "curve": rows.iter().map(|(r, c)| json!({"rbg_over_h": r, "gamma_defect_crit": c.gamma_defect_crit})).collect::<Vec<_>>() })
    };
    emit(a.opts.json, inputs, res);
    Ok(())
}

fn cmd_landscape(a: &LandscapeArgs) -> Result<(), String> {
    let (nh, na) = a
        .grid
        .split_once('x')
        .and_then(|(x, y)| {
            Some((
                x.trim().parse::<usize>().ok()?,
                y.trim().parse::<usize>().ok()?,
            ))
        })
        .filter(|&(x, y)| x >= 2 && y >= 2 && x * y <= 25_000_000)
        .ok_or_else(|| {
            format!(
                "malformed grid '{}': use NHALFxNA with both >= 2, e.g. 201x201",
                a.grid
            )
        })?;
    let e = |e: ContinuumError| e.to_string();
    let kind = a.scene.kind();
    let mut s = spec(kind, a.params.n, &a.params.tensions, &a.params.opts).map_err(e)?;
    if matches!(kind, SceneKind::Screened | SceneKind::Line) {
        s.rbg_over_h = Some(a.params.rbg_over_h);
    }
    s.tau = a.params.tau;
    let reference_energy = match kind {
        SceneKind::Core => None,
        SceneKind::TipVm => {
            return Err(
                "a landscape needs a two-variable scene (core, tip, screened, line)".into(),
            );
        }
        _ => Some(
            solve::vm_reference(&Scene::new(s).map_err(e)?)
                .map_err(e)?
                .energy,
        ),
    };
    if let Some(gd) = a.params.gamma_defect {
        s.defect = Some(Tensions::equal(gd).map_err(|x| x.to_string())?);
    }
    let scene = Scene::new(s).map_err(e)?;
    let t0 = std::time::Instant::now();
    let l = solve::landscape(&scene, nh, na).map_err(e)?;
    let secs = t0.elapsed().as_secs_f64();
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["half_angle_deg", "a", "feasible", "energy", "delta_e"])
        .map_err(|e| e.to_string())?;
    let mut feasible = 0usize;
    for (i, &h) in l.half_angles.iter().enumerate() {
        for (j, &ea) in l.edges.iter().enumerate() {
            let v = l.energies[i * l.edges.len() + j];
            let (f, en, de) = match v {
                Some(x) => {
                    feasible += 1;
                    (
                        "true",
                        x.to_string(),
                        reference_energy
                            .map(|r| (x - r).to_string())
                            .unwrap_or_default(),
                    )
                }
                None => ("false", String::new(), String::new()),
            };
            w.write_record([h.to_degrees().to_string(), ea.to_string(), f.into(), en, de])
                .map_err(|e| e.to_string())?;
        }
    }
    write_atomic(&a.out, &w.into_inner().map_err(|e| e.to_string())?)?;
    let inputs = echo(&s);
    emit(
        a.params.opts.json,
        inputs,
        json!({ "out": a.out, "points": nh * na, "feasible_points": feasible, "reference_energy": reference_energy, "seconds": secs }),
    );
    Ok(())
}
