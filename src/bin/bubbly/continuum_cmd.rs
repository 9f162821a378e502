//! The continuum subcommands: `core`, `tip-vm`, `tip`, `screened`, `critical`, `landscape`. Each
//! checks its flags up front (messages name the flag), builds a `SceneSpec` and calls
//! `bubbly::continuum::solve`. Units: Γ_l = 1 and cell volume V = 1, so tensions are in units of
//! Γ_l, lengths in V^{1/3}, energies in Γ_l V^{2/3}, angles in degrees.

use crate::report::{
    Done, Failure, Outcome, check_optional_output, check_output, emit, in_range, input, other,
    positive_up_to, progress, tension, write_file,
};
use bubbly::continuum::ContinuumError;
use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::continuum::solve::{self, LandscapeGrid};
use bubbly::params::{Formulas, FreeCap, KIco, Options, R0Choice, Tensions, Tissue};
use clap::{Args, ValueEnum};
use serde_json::{Value, json};
use std::path::PathBuf;

/// Largest polygon accepted for the defect cell.
const MAX_SIDES: u32 = 1000;
/// Largest R_bg/h̃ and line tension accepted.
const MAX_RBG: f64 = 1e6;
const MAX_LINE_TENSION: f64 = 1e3;
/// Landscapes above this many points need --force.
const LANDSCAPE_GUARD: usize = 10_000_000;

/// The model options: the paper's ambiguous readings (README, "Options").
#[derive(Args, Clone, Copy)]
pub struct OptionArgs {
    /// Inner radius r0 of the tissue ring: the defect's mid-plane, apical or basal inradius.
    #[arg(long, value_enum, default_value_t = R0Arg::Mid)]
    r0: R0Arg,
    /// Which face carries the free cap (basal = reading II, apical = reading I).
    #[arg(long, value_enum, default_value_t = FreeCapArg::Basal)]
    free_cap: FreeCapArg,
    /// Where the nonlinearity correction k_ico = 1/2 enters: nowhere, Y·k_ico, κ/k_ico, or κ/k_ico
    /// and κ_G/k_ico.
    #[arg(long, value_enum, default_value_t = KIcoArg::InBending)]
    k_ico: KIcoArg,
    /// Printed or corrected formulas (errata, SPEC.md).
    #[arg(long, value_enum, default_value_t = FormulasArg::Corrected)]
    formulas: FormulasArg,
    /// Absolute tolerance of the cap-height root (volume and height, units of V and V^{1/3}), in
    /// (0, 1e-2).
    #[arg(long, default_value = "1e-14")]
    cap_tol: f64,
    /// Print one JSON object {"version", "input", "result"} instead of text.
    #[arg(long)]
    pub json: bool,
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

/// The scenes a landscape can be drawn for: the ones with two free variables (δ/2, a).
#[derive(ValueEnum, Clone, Copy)]
enum LandscapeScene {
    Core,
    Tip,
    Screened,
    Line,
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

    fn validate(&self) -> Result<(), Failure> {
        if !(self.cap_tol > 0.0 && self.cap_tol < 1e-2) {
            return Err(input(format!(
                "--cap-tol must be in (0, 1e-2), got {}",
                self.cap_tol
            )));
        }
        Ok(())
    }
}

/// Tissue tensions: Γ for both faces, or Γ_a and Γ_b separately.
#[derive(Args, Clone, Copy)]
pub struct TensionArgs {
    /// Apical = basal tension Γ of the tissue (units of Γ_l), in [1e-2, 1e2].
    #[arg(long, default_value_t = 0.9)]
    gamma: f64,
    /// Apical tension Γ_a (units of Γ_l; overrides --gamma on the apical face).
    #[arg(long)]
    gamma_a: Option<f64>,
    /// Basal tension Γ_b (units of Γ_l; overrides --gamma on the basal face).
    #[arg(long)]
    gamma_b: Option<f64>,
}

impl TensionArgs {
    fn pair(&self) -> (f64, f64) {
        (
            self.gamma_a.unwrap_or(self.gamma),
            self.gamma_b.unwrap_or(self.gamma),
        )
    }

    fn validate(&self) -> Result<(), Failure> {
        tension("gamma", self.gamma)?;
        if let Some(g) = self.gamma_a {
            tension("gamma-a", g)?;
        }
        if let Some(g) = self.gamma_b {
            tension("gamma-b", g)?;
        }
        Ok(())
    }

    fn echo(&self) -> Value {
        let (a, b) = self.pair();
        json!({ "gamma": self.gamma, "gamma_a": a, "gamma_b": b })
    }
}

#[derive(Args)]
pub struct CoreArgs {
    /// Number of sides of the defect cell (3 ≤ n ≤ 1000).
    #[arg(long, default_value_t = 5)]
    n: u32,
    #[command(flatten)]
    tensions: TensionArgs,
    /// Half opening angle δ/2 in degrees, in [0, 90).
    #[arg(long)]
    half_angle_deg: f64,
    /// Apical edge length a (units of V^{1/3}), in [0, 1e3].
    #[arg(long)]
    a: f64,
    #[command(flatten)]
    pub opts: OptionArgs,
}

/// Arguments of the icosahedral-tip scenes (tip-vm and tip).
#[derive(Args)]
pub struct TipArgs {
    /// Number of sides of the defect cell (a disclination needs 3 ≤ n < 6).
    #[arg(long, default_value_t = 5)]
    n: u32,
    #[command(flatten)]
    tensions: TensionArgs,
    #[command(flatten)]
    pub opts: OptionArgs,
}

#[derive(Args)]
pub struct ScreenedArgs {
    /// Number of sides (5: q_s = 1/6; 6: q_s = 0; any 3 ≤ n ≤ 1000).
    #[arg(long, default_value_t = 5)]
    n: u32,
    #[command(flatten)]
    tensions: TensionArgs,
    /// The defect cell's own apical = basal tension Γ_defect (units of Γ_l) [default: the
    /// tissue's Γ].
    #[arg(long, alias = "defect-gamma")]
    gamma_defect: Option<f64>,
    /// Background radius R_bg in units of the tissue height h̃ (must exceed R_B/h̃ = 3 r0_hex/h̃).
    #[arg(long, default_value_t = 5.0)]
    rbg_over_h: f64,
    /// Apical line tension τ on the defect's edges (units of Γ_l V^{1/3}; the line scene when > 0).
    #[arg(long, alias = "tau", default_value_t = 0.0)]
    line_tension: f64,
    #[command(flatten)]
    pub opts: OptionArgs,
}

impl ScreenedArgs {
    /// `with_rbg`: the scene has a background sphere (screened, line).
    fn validate(&self, with_rbg: bool) -> Result<(), Failure> {
        sides(self.n)?;
        self.tensions.validate()?;
        self.opts.validate()?;
        if let Some(g) = self.gamma_defect {
            tension("gamma-defect", g)?;
        }
        in_range("line-tension", self.line_tension, 0.0, MAX_LINE_TENSION)?;
        if with_rbg {
            rbg("rbg-over-h", self.rbg_over_h, &self.tensions)?;
        }
        Ok(())
    }
}

#[derive(Args)]
pub struct CriticalArgs {
    /// Number of sides of the defect cell (3 ≤ n ≤ 1000).
    #[arg(long, default_value_t = 5)]
    n: u32,
    #[command(flatten)]
    tensions: TensionArgs,
    /// R_bg/h̃: one value, or a range START:END:COUNT (inclusive, COUNT ≥ 2 points).
    #[arg(long, default_value = "5")]
    rbg_over_h: String,
    /// Tolerance on Γ_defect^crit (units of Γ_l), in (0, 0.1).
    #[arg(long, default_value_t = 1e-6)]
    tol: f64,
    /// Write the curve as CSV to this file (its folder must exist); the report is then a summary.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    pub opts: OptionArgs,
}

#[derive(Args)]
pub struct LandscapeArgs {
    /// The scene: core (E_core only), tip, screened, or line (screened with --line-tension).
    #[arg(long, value_enum, default_value_t = LandscapeScene::Tip)]
    scene: LandscapeScene,
    /// Defect, tissue, background radius (screened and line scenes) and τ (line scene).
    #[command(flatten)]
    pub params: ScreenedArgs,
    /// Grid NHALFxNA: points along δ/2 and along a, e.g. 201x201.
    #[arg(long, default_value = "201x201")]
    grid: String,
    /// δ/2 range LO:HI in degrees [default: 0 to the scene's largest δ/2, arccos(1 − q_s) at a tip,
    /// arcsin(R_B/R_bg) in a screened sphere].
    #[arg(long)]
    half_angle_deg: Option<String>,
    /// Apical edge range LO:HI (units of V^{1/3}) [default: 0 to the vertex line at δ/2 = 0].
    #[arg(long)]
    a: Option<String>,
    /// Allow grids above 10^7 points (the CSV has ~60 bytes per point).
    #[arg(long)]
    force: bool,
    /// Output CSV file (its folder must exist): half_angle_deg, a, feasible (1/0), energy, delta_e
    /// (empty where infeasible or, for the core scene, where no reference exists).
    #[arg(long)]
    out: PathBuf,
}

fn sides(n: u32) -> Result<(), Failure> {
    if (3..=MAX_SIDES).contains(&n) {
        Ok(())
    } else {
        Err(input(format!("--n must be in [3, {MAX_SIDES}], got {n}")))
    }
}

/// R_bg/h̃ above R_B/h̃ (which depends on the tissue's tensions) and at most 1e6.
fn rbg(flag: &str, v: f64, t: &TensionArgs) -> Result<(), Failure> {
    positive_up_to(flag, v, MAX_RBG)?;
    let (ga, gb) = t.pair();
    let tissue = Tissue::new(Tensions::new(ga, gb).map_err(input)?);
    let min = 3.0 * tissue.r0_hex() / tissue.height;
    if v <= min {
        return Err(input(format!(
            "--{flag} must exceed R_B/h̃ = {min:.6} at these tensions, got {v}"
        )));
    }
    Ok(())
}

/// A library error: outside the domain is the user's input, the rest are failures.
fn lib(e: ContinuumError) -> Failure {
    match e {
        ContinuumError::Param(_) | ContinuumError::Domain(_) => input(e),
        _ => other(e),
    }
}

fn spec(kind: SceneKind, n: u32, t: &TensionArgs, o: &OptionArgs) -> Result<SceneSpec, Failure> {
    let mut s = SceneSpec::new(kind, n, 1.0).map_err(lib)?;
    let (ga, gb) = t.pair();
    s.tissue = Tensions::new(ga, gb).map_err(input)?;
    s.options = o.options();
    s.cap_tol = o.cap_tol;
    Ok(s)
}

fn finite_or_null(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// The inputs as the user gave them (after defaults), for the JSON's "input".
fn echo(kind: &str, n: u32, t: &TensionArgs, o: &OptionArgs) -> Value {
    let mut v = json!({ "scene": kind, "n": n, "options": o.options(), "cap_tol": o.cap_tol });
    for (k, x) in t.echo().as_object().into_iter().flatten() {
        v[k] = x.clone();
    }
    v
}

pub fn core(a: &CoreArgs) -> Outcome {
    sides(a.n)?;
    a.tensions.validate()?;
    a.opts.validate()?;
    in_range("a", a.a, 0.0, 1e3)?;
    if !(a.half_angle_deg.is_finite() && (0.0..90.0).contains(&a.half_angle_deg)) {
        return Err(input(format!(
            "--half-angle-deg must be in [0, 90), got {}",
            a.half_angle_deg
        )));
    }
    let s = spec(SceneKind::Core, a.n, &a.tensions, &a.opts)?;
    let scene = Scene::new(s).map_err(lib)?;
    let h = a.half_angle_deg.to_radians();
    let mut inputs = echo("core", a.n, &a.tensions, &a.opts);
    inputs["half_angle_deg"] = json!(a.half_angle_deg);
    inputs["a"] = json!(a.a);
    let a_max = finite_or_null(scene.cell.a_max(h).unwrap_or(f64::NAN));
    // Outside the domain (an error) is not the same as infeasible (reported as such).
    let res = match scene.core_state(h, a.a) {
        Ok(c) => json!({
            "feasible": true, "energy": c.energy, "h_a": c.h_a, "h_b": c.h_b, "b": c.b,
            "volume": c.volume, "a_max": a_max,
        }),
        Err(e @ ContinuumError::Infeasible { .. }) => json!({
            "feasible": false, "reason": e.to_string(), "a_max": a_max,
        }),
        Err(e) => return Err(lib(e)),
    };
    emit(a.opts.json, inputs, res)?;
    Ok(Done::Ok)
}

fn vm_json(r: &solve::VmReference) -> Value {
    json!({
        "half_angle_deg": r.half_angle.to_degrees(), "a": r.a, "b": r.b,
        "r_b": r.r_b, "energy": r.energy, "area_ratio": finite_or_null(r.area_ratio), "collapsed": r.collapsed,
    })
}

fn tip_sides(n: u32) -> Result<(), Failure> {
    if (3..6).contains(&n) {
        Ok(())
    } else {
        Err(input(format!(
            "--n must be 3, 4 or 5 at an icosahedral tip (a positive disclination), got {n}"
        )))
    }
}

pub fn tip_vm(a: &TipArgs) -> Outcome {
    tip_sides(a.n)?;
    a.tensions.validate()?;
    a.opts.validate()?;
    let s = spec(SceneKind::TipVm, a.n, &a.tensions, &a.opts)?;
    let r = solve::vm_reference(&Scene::new(s).map_err(lib)?).map_err(lib)?;
    emit(
        a.opts.json,
        echo("tip-vm", a.n, &a.tensions, &a.opts),
        vm_json(&r),
    )?;
    Ok(Done::Ok)
}

fn summary_json(s: &solve::SceneSummary) -> Value {
    json!({
        "converged": s.local_min.converged,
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

fn summary_done(s: &solve::SceneSummary) -> Done {
    if s.local_min.converged {
        Done::Ok
    } else {
        let p = s.local_min.projected_gradient;
        Done::NotConverged(format!(
            "the descent to the local minimum stopped after {} iterations at |p| = {}",
            s.local_min.iterations,
            if p.is_finite() {
                format!("{p:.3e}")
            } else {
                "(not finite)".into()
            }
        ))
    }
}

pub fn tip(a: &TipArgs) -> Outcome {
    tip_sides(a.n)?;
    a.tensions.validate()?;
    a.opts.validate()?;
    let s = spec(SceneKind::Tip, a.n, &a.tensions, &a.opts)?;
    let scene = Scene::new(s).map_err(lib)?;
    let sum = solve::summarise(&scene, &scene).map_err(lib)?;
    emit(
        a.opts.json,
        echo("tip", a.n, &a.tensions, &a.opts),
        summary_json(&sum),
    )?;
    Ok(summary_done(&sum))
}

/// The screened (or, with a line tension, line) scene of the flags, and its reference (the
/// defect at the tissue's tension).
fn screened_scenes(a: &ScreenedArgs, kind: SceneKind) -> Result<(SceneSpec, SceneSpec), Failure> {
    let mut s = spec(kind, a.n, &a.tensions, &a.opts)?;
    if matches!(kind, SceneKind::Screened | SceneKind::Line) {
        s.rbg_over_h = Some(a.rbg_over_h);
    }
    s.tau = a.line_tension;
    let reference = s;
    if let Some(gd) = a.gamma_defect {
        s.defect = Some(Tensions::equal(gd).map_err(input)?);
    }
    Ok((s, reference))
}

fn screened_echo(a: &ScreenedArgs, kind: &str) -> Value {
    let mut v = echo(kind, a.n, &a.tensions, &a.opts);
    v["gamma_defect"] = json!(a.gamma_defect.unwrap_or(a.tensions.gamma));
    v["rbg_over_h"] = json!(a.rbg_over_h);
    v["line_tension"] = json!(a.line_tension);
    v
}

pub fn screened(a: &ScreenedArgs) -> Outcome {
    a.validate(true)?;
    let (kind, name) = if a.line_tension > 0.0 {
        (SceneKind::Line, "line")
    } else {
        (SceneKind::Screened, "screened")
    };
    let (s, r) = screened_scenes(a, kind)?;
    let scene = Scene::new(s).map_err(lib)?;
    let reference = Scene::new(r).map_err(lib)?;
    let sum = solve::summarise(&scene, &reference).map_err(lib)?;
    emit(a.opts.json, screened_echo(a, name), summary_json(&sum))?;
    Ok(summary_done(&sum))
}

/// Parse `X` or `START:END:COUNT` for `--FLAG`.
fn parse_range(flag: &str, s: &str) -> Result<Vec<f64>, Failure> {
    let parts: Vec<&str> = s.split(':').collect();
    let num = |p: &str| -> Result<f64, Failure> {
        p.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| input(format!("--{flag}: malformed number '{p}' in '{s}'")))
    };
    match parts.as_slice() {
        [x] => Ok(vec![num(x)?]),
        [a, b, n] => {
            let (a, b) = (num(a)?, num(b)?);
            let n: usize = n
                .trim()
                .parse()
                .map_err(|_| input(format!("--{flag}: malformed count '{n}' in '{s}'")))?;
            if !(2..=100_000).contains(&n) {
                return Err(input(format!(
                    "--{flag}: a range needs 2 <= COUNT <= 100000, got {n} in '{s}'"
                )));
            }
            Ok((0..n)
                .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
                .collect())
        }
        _ => Err(input(format!(
            "--{flag}: malformed range '{s}': use X or START:END:COUNT"
        ))),
    }
}

/// Parse `LO:HI` for `--FLAG`, both in [0, max], LO < HI.
fn parse_interval(flag: &str, s: &str, max: f64) -> Result<(f64, f64), Failure> {
    let bad = || {
        input(format!(
            "--{flag} expects LO:HI with 0 <= LO < HI <= {max}, got '{s}'"
        ))
    };
    let (lo, hi) = s.split_once(':').ok_or_else(bad)?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
    if lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi && hi <= max {
        Ok((lo, hi))
    } else {
        Err(bad())
    }
}

fn csv_bytes(rows: impl IntoIterator<Item = Vec<String>>) -> Result<Vec<u8>, Failure> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.write_record(&r).map_err(other)?;
    }
    w.into_inner().map_err(other)
}

pub fn critical(a: &CriticalArgs) -> Outcome {
    sides(a.n)?;
    a.tensions.validate()?;
    a.opts.validate()?;
    check_optional_output("out", a.out.as_ref())?;
    let radii = parse_range("rbg-over-h", &a.rbg_over_h)?;
    for &r in &radii {
        rbg("rbg-over-h", r, &a.tensions)?;
    }
    if !(a.tol > 0.0 && a.tol < 0.1) {
        return Err(input(format!("--tol must be in (0, 0.1), got {}", a.tol)));
    }
    let mut s = spec(SceneKind::Screened, a.n, &a.tensions, &a.opts)?;
    let bar = (radii.len() > 1)
        .then(|| progress(radii.len() as u64, "Γ_crit(R_bg)"))
        .flatten();
    let mut rows = Vec::new();
    for &r in &radii {
        s.rbg_over_h = Some(r);
        let c = Scene::new(s)
            .and_then(|_| solve::critical_defect_tension(&s, a.tol))
            .map_err(|e| other(format!("R_bg/h̃ = {r}: {e}")))?;
        rows.push((r, c));
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let Some(out) = &a.out {
        let head = [
            "rbg_over_h",
            "gamma_defect_crit",
            "bracket",
            "last_half_angle_deg",
            "last_a",
        ]
        .map(String::from)
        .to_vec();
        let body = rows.iter().map(|(r, c)| {
            [
                *r,
                c.gamma_defect_crit,
                c.bracket,
                c.last_bulged.half_angle.to_degrees(),
                c.last_bulged.a,
            ]
            .map(|v| v.to_string())
            .to_vec()
        });
        write_file(out, &csv_bytes(std::iter::once(head).chain(body))?)?;
    }
    let mut inputs = echo("screened", a.n, &a.tensions, &a.opts);
    inputs["rbg_over_h"] = json!(a.rbg_over_h);
    inputs["tol"] = json!(a.tol);
    let crit = |i: usize| rows[i].1.gamma_defect_crit;
    let res = if rows.len() == 1 {
        let c = &rows[0].1;
        json!({ "gamma_defect_crit": c.gamma_defect_crit, "bracket": c.bracket,
                "last_bulged_half_angle_deg": c.last_bulged.half_angle.to_degrees(), "last_bulged_a": c.last_bulged.a,
                "descents": c.evaluations })
    } else {
        let (lo, hi) = (0..rows.len()).fold((0, 0), |(lo, hi), i| {
            (
                if crit(i) < crit(lo) { i } else { lo },
                if crit(i) > crit(hi) { i } else { hi },
            )
        });
        let point = |i: usize| json!({ "rbg_over_h": rows[i].0, "gamma_defect_crit": crit(i) });
        match &a.out {
            Some(out) => {
                json!({ "out": out, "points": rows.len(), "min": point(lo), "max": point(hi) })
            }
            None => {
                json!({ "curve": (0..rows.len()).map(point).collect::<Vec<_>>(), "min": point(lo), "max": point(hi) })
            }
        }
    };
    emit(a.opts.json, inputs, res)?;
    Ok(Done::Ok)
}

fn parse_grid(s: &str) -> Result<(usize, usize), Failure> {
    s.split_once('x')
        .and_then(|(x, y)| {
            Some((
                x.trim().parse::<usize>().ok()?,
                y.trim().parse::<usize>().ok()?,
            ))
        })
        .filter(|&(x, y)| x >= 2 && y >= 2 && x.checked_mul(y).is_some())
        .ok_or_else(|| {
            input(format!(
                "--grid: malformed '{s}': use NHALFxNA with both >= 2, e.g. 201x201"
            ))
        })
}

pub fn landscape(a: &LandscapeArgs) -> Outcome {
    let p = &a.params;
    p.validate(matches!(
        a.scene,
        LandscapeScene::Screened | LandscapeScene::Line
    ))?;
    check_output("out", &a.out)?;
    let (nh, na) = parse_grid(&a.grid)?;
    let points = nh * na;
    if points > LANDSCAPE_GUARD && !a.force {
        return Err(input(format!(
            "--grid {}: {points} points (~{} MB of CSV); above 10^7 points add --force",
            a.grid,
            points * 60 / 1_000_000
        )));
    }
    if points > 10 * LANDSCAPE_GUARD {
        return Err(input(format!(
            "--grid {}: {points} points is above the hard limit 10^8",
            a.grid
        )));
    }
    let (kind, name) = match a.scene {
        LandscapeScene::Core => (SceneKind::Core, "core"),
        LandscapeScene::Tip => (SceneKind::Tip, "tip"),
        LandscapeScene::Screened => (SceneKind::Screened, "screened"),
        LandscapeScene::Line => (SceneKind::Line, "line"),
    };
    if kind == SceneKind::Tip {
        tip_sides(p.n)?;
    }
    let (s, r) = screened_scenes(p, kind)?;
    let reference_energy = match kind {
        SceneKind::Core => None,
        _ => Some(
            solve::vm_reference(&Scene::new(r).map_err(lib)?)
                .map_err(lib)?
                .energy,
        ),
    };
    let scene = Scene::new(s).map_err(lib)?;
    let whole = LandscapeGrid::whole(&scene, nh, na).map_err(lib)?;
    // Kept in the user's degrees for the echo; radians for the library.
    let half_deg = match &a.half_angle_deg {
        Some(t) => parse_interval("half-angle-deg", t, 90.0)?,
        None => (
            whole.half_angle.0.to_degrees(),
            whole.half_angle.1.to_degrees(),
        ),
    };
    let half = (half_deg.0.to_radians(), half_deg.1.to_radians());
    let edge = match &a.a {
        Some(t) => parse_interval("a", t, 1e3)?,
        None => (whole.a.0, whole.a.1),
    };
    let grid = LandscapeGrid::new((half.0, half.1, nh), (edge.0, edge.1, na)).map_err(lib)?;
    let bar = progress(nh as u64, "landscape rows");
    let t0 = std::time::Instant::now();
    let l = solve::landscape_on(&scene, &grid, &|| {
        if let Some(b) = &bar {
            b.inc(1);
        }
    })
    .map_err(lib)?;
    let secs = t0.elapsed().as_secs_f64();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let mut feasible = 0usize;
    let head = ["half_angle_deg", "a", "feasible", "energy", "delta_e"]
        .map(String::from)
        .to_vec();
    let mut rows = vec![head];
    for (i, &h) in l.half_angles.iter().enumerate() {
        for (j, &ea) in l.edges.iter().enumerate() {
            let (f, en, de) = match l.energies[i * l.edges.len() + j] {
                Some(x) => {
                    feasible += 1;
                    let de = reference_energy.map(|r| (x - r).to_string());
                    ("1", x.to_string(), de.unwrap_or_default())
                }
                None => ("0", String::new(), String::new()),
            };
            rows.push(vec![
                h.to_degrees().to_string(),
                ea.to_string(),
                f.into(),
                en,
                de,
            ]);
        }
    }
    write_file(&a.out, &csv_bytes(rows)?)?;
    let mut inputs = screened_echo(p, name);
    if kind == SceneKind::Core || kind == SceneKind::Tip {
        for k in ["gamma_defect", "rbg_over_h", "line_tension"] {
            if let Some(m) = inputs.as_object_mut() {
                m.remove(k);
            }
        }
    }
    inputs["grid"] = json!(a.grid);
    inputs["half_angle_deg"] = json!([half_deg.0, half_deg.1]);
    inputs["a"] = json!([edge.0, edge.1]);
    inputs["out"] = json!(a.out);
    emit(
        p.opts.json,
        inputs,
        json!({ "out": a.out, "points": points, "feasible_points": feasible,
                "reference_energy": reference_energy, "seconds": secs }),
    )?;
    Ok(Done::Ok)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Wrap {
        #[command(flatten)]
        opts: OptionArgs,
    }

    /// `--cap-tol`'s default (written out so that `--help` shows 1e-14) is the library's.
    #[test]
    fn cap_tol_default_is_the_librarys() {
        let w = Wrap::parse_from(["x"]);
        assert_eq!(w.opts.cap_tol, bubbly::continuum::core::CAP_TOL);
    }
}
