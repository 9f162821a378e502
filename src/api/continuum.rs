//! The continuum calls: `core`, `tip_vm`, `tip`, `screened`, `critical`, `landscape`. Inputs are
//! plain serde data whose fields are the CLI's flags (snake_case) and whose `Default` is the CLI's
//! defaults; each call checks its ranges first, with messages naming the flag.

use super::{
    ApiError, Report, Result, failed, in_range, input, positive_up_to, tension, tension_opt,
};
use crate::continuum::scene::{Scene, SceneKind, SceneSpec};
use crate::continuum::solve::{self, CriticalTension, Landscape, LandscapeGrid};
use crate::continuum::{ContinuumError, core::CAP_TOL};
use crate::params::{Options, Tensions, Tissue};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

/// Largest polygon accepted for the defect cell.
pub const MAX_SIDES: u32 = 1000;
/// Largest R_bg/h̃ and line tension accepted.
pub const MAX_RBG: f64 = 1e6;
pub const MAX_LINE_TENSION: f64 = 1e3;
/// Landscapes above this many points need `force`; above 10× this they are refused.
pub const LANDSCAPE_GUARD: usize = 10_000_000;

/// The defect cell and its tissue: what every continuum call takes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Model {
    /// Sides of the defect cell.
    pub n: u32,
    /// Apical = basal tension Γ of the tissue (units of Γ_l).
    pub gamma: f64,
    /// Apical tension Γ_a, overriding `gamma` on the apical face.
    pub gamma_a: Option<f64>,
    /// Basal tension Γ_b, overriding `gamma` on the basal face.
    pub gamma_b: Option<f64>,
    /// The paper's ambiguous readings.
    pub options: Options,
    /// Absolute tolerance of the cap-height root.
    pub cap_tol: f64,
}

impl Default for Model {
    fn default() -> Self {
        Self {
            n: 5,
            gamma: 0.9,
            gamma_a: None,
            gamma_b: None,
            options: Options::default(),
            cap_tol: CAP_TOL,
        }
    }
}

impl Model {
    fn tensions(&self) -> (f64, f64) {
        (
            self.gamma_a.unwrap_or(self.gamma),
            self.gamma_b.unwrap_or(self.gamma),
        )
    }

    fn validate(&self, sides: std::ops::RangeInclusive<u32>, what: &str) -> Result<()> {
        if !sides.contains(&self.n) {
            return Err(input(format!(
                "--n must be in [{}, {}]{what}, got {}",
                sides.start(),
                sides.end(),
                self.n
            )));
        }
        tension("gamma", self.gamma)?;
        tension_opt("gamma-a", self.gamma_a)?;
        tension_opt("gamma-b", self.gamma_b)?;
        if !(self.cap_tol > 0.0 && self.cap_tol < 1e-2) {
            return Err(input(format!(
                "--cap-tol must be in (0, 1e-2), got {}",
                self.cap_tol
            )));
        }
        Ok(())
    }

    fn any_n(&self) -> Result<()> {
        self.validate(3..=MAX_SIDES, "")
    }

    /// An icosahedral tip needs a positive disclination.
    fn tip_n(&self) -> Result<()> {
        self.validate(3..=5, " at an icosahedral tip (a positive disclination)")
    }

    fn spec(&self, kind: SceneKind) -> Result<SceneSpec> {
        let mut s = SceneSpec::new(kind, self.n, 1.0).map_err(lib)?;
        let (ga, gb) = self.tensions();
        s.tissue = Tensions::new(ga, gb).map_err(input)?;
        s.options = self.options;
        s.cap_tol = self.cap_tol;
        Ok(s)
    }
}

/// `core`: E_core at one (δ/2, a).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CoreInput {
    #[serde(flatten)]
    pub model: Model,
    /// Half opening angle δ/2 in degrees.
    pub half_angle_deg: f64,
    /// Apical edge length a.
    pub a: f64,
}

/// `tip-vm` and `tip`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct TipInput {
    #[serde(flatten)]
    pub model: Model,
}

/// `screened` (and the line scene when `line_tension > 0`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ScreenedInput {
    #[serde(flatten)]
    pub model: Model,
    /// The defect's own apical = basal tension Γ_defect (None: the tissue's Γ).
    pub gamma_defect: Option<f64>,
    /// Background radius R_bg in units of h̃.
    pub rbg_over_h: f64,
    /// Apical line tension τ on the defect's edges.
    pub line_tension: f64,
}

impl Default for ScreenedInput {
    fn default() -> Self {
        Self {
            model: Model::default(),
            gamma_defect: None,
            rbg_over_h: 5.0,
            line_tension: 0.0,
        }
    }
}

/// `critical`: Γ_defect^crit at each R_bg/h̃.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CriticalInput {
    #[serde(flatten)]
    pub model: Model,
    pub rbg_over_h: Vec<f64>,
    /// Tolerance on Γ_defect^crit.
    pub tol: f64,
}

impl Default for CriticalInput {
    fn default() -> Self {
        Self {
            model: Model::default(),
            rbg_over_h: vec![5.0],
            tol: 1e-6,
        }
    }
}

/// The scenes a landscape can be drawn for: those with two free variables (δ/2, a).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LandscapeScene {
    Core,
    #[default]
    Tip,
    Screened,
    Line,
}

/// `landscape`: E and ΔE on a grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LandscapeInput {
    pub scene: LandscapeScene,
    #[serde(flatten)]
    pub params: ScreenedInput,
    /// Points along δ/2 and along a.
    pub grid: [usize; 2],
    /// δ/2 range in degrees (None: 0 to the scene's largest δ/2).
    pub half_angle_deg: Option<[f64; 2]>,
    /// a range (None: 0 to the vertex line at δ/2 = 0).
    pub a: Option<[f64; 2]>,
    /// Allow more than [`LANDSCAPE_GUARD`] points.
    pub force: bool,
}

impl Default for LandscapeInput {
    fn default() -> Self {
        Self {
            scene: LandscapeScene::Tip,
            params: ScreenedInput::default(),
            grid: [201, 201],
            half_angle_deg: None,
            a: None,
            force: false,
        }
    }
}

/// A library error: outside the domain is the user's input, the rest are failures.
fn lib(e: ContinuumError) -> ApiError {
    match e {
        ContinuumError::Param(_) | ContinuumError::Domain(_) => input(e),
        _ => failed(e),
    }
}

fn echo<T: Serialize>(x: &T, scene: &str) -> Value {
    let mut v = serde_json::to_value(x).unwrap_or(Value::Null);
    v["scene"] = json!(scene);
    v
}

fn finite_or_null(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// R_bg/h̃ above R_B/h̃ (which depends on the tissue's tensions) and at most [`MAX_RBG`].
fn check_rbg(v: f64, m: &Model) -> Result<()> {
    positive_up_to("rbg-over-h", v, MAX_RBG)?;
    let (ga, gb) = m.tensions();
    let tissue = Tissue::new(Tensions::new(ga, gb).map_err(input)?);
    let min = 3.0 * tissue.r0_hex() / tissue.height;
    if v <= min {
        return Err(input(format!(
            "--rbg-over-h must exceed R_B/h̃ = {min:.6} at these tensions, got {v}"
        )));
    }
    Ok(())
}

impl CoreInput {
    /// Every range, before any work (also what a sweep plan is checked with).
    pub fn validate(&self) -> Result<()> {
        self.model.any_n()?;
        in_range("a", self.a, 0.0, 1e3)?;
        if !(self.half_angle_deg.is_finite() && (0.0..90.0).contains(&self.half_angle_deg)) {
            return Err(input(format!(
                "--half-angle-deg must be in [0, 90), got {}",
                self.half_angle_deg
            )));
        }
        Ok(())
    }
}

impl TipInput {
    /// Every range, before any work.
    pub fn validate(&self) -> Result<()> {
        self.model.tip_n()
    }
}

impl CriticalInput {
    /// Every range, before any work.
    pub fn validate(&self) -> Result<()> {
        self.model.any_n()?;
        if self.rbg_over_h.is_empty() {
            return Err(input("--rbg-over-h: no value given"));
        }
        for &r in &self.rbg_over_h {
            check_rbg(r, &self.model)?;
        }
        if !(self.tol > 0.0 && self.tol < 0.1) {
            return Err(input(format!(
                "--tol must be in (0, 0.1), got {}",
                self.tol
            )));
        }
        Ok(())
    }
}

pub fn core(i: &CoreInput) -> Result<Report> {
    i.validate()?;
    let scene = Scene::new(i.model.spec(SceneKind::Core)?).map_err(lib)?;
    let h = i.half_angle_deg.to_radians();
    let a_max = finite_or_null(scene.cell.a_max(h).unwrap_or(f64::NAN));
    // Outside the domain (an error) is not the same as infeasible (reported as such).
    let result = match scene.core_state(h, i.a) {
        Ok(c) => json!({
            "feasible": true, "energy": c.energy, "h_a": c.h_a, "h_b": c.h_b, "b": c.b,
            "volume": c.volume, "a_max": a_max,
        }),
        Err(e @ ContinuumError::Infeasible { .. }) => json!({
            "feasible": false, "reason": e.to_string(), "a_max": a_max,
        }),
        Err(e) => return Err(lib(e)),
    };
    Ok(Report {
        input: echo(i, "core"),
        result,
        not_converged: None,
    })
}

fn vm_json(r: &solve::VmReference) -> Value {
    json!({
        "half_angle_deg": r.half_angle.to_degrees(), "a": r.a, "b": r.b,
        "r_b": r.r_b, "energy": r.energy, "area_ratio": finite_or_null(r.area_ratio), "collapsed": r.collapsed,
    })
}

pub fn tip_vm(i: &TipInput) -> Result<Report> {
    i.validate()?;
    let scene = Scene::new(i.model.spec(SceneKind::TipVm)?).map_err(lib)?;
    let r = solve::vm_reference(&scene).map_err(lib)?;
    Ok(Report {
        input: echo(i, "tip-vm"),
        result: vm_json(&r),
        not_converged: None,
    })
}

fn summary(input: Value, s: &solve::SceneSummary) -> Report {
    let lm = &s.local_min;
    let result = json!({
        "converged": lm.converged,
        "vm_reference": vm_json(&s.vm_reference),
        "local_min": {
            "half_angle_deg": lm.half_angle.to_degrees(), "a": lm.a,
            "delta_e": s.local_min_delta_e, "outer_area": s.local_min_outer_area,
            "extruded": lm.extruded, "converged": lm.converged,
            "iterations": lm.iterations, "projected_gradient": finite_or_null(lm.projected_gradient),
        },
        "extruded_delta_e": s.extruded_delta_e,
        "fully_bulged": match (s.fully_bulged_half_angle, s.fully_bulged_delta_e) {
            (Some(h), Some(e)) => json!({ "half_angle_deg": h.to_degrees(), "delta_e": e }),
            _ => Value::Null,
        },
    });
    let p = lm.projected_gradient;
    let not_converged = (!lm.converged).then(|| {
        format!(
            "the descent to the local minimum stopped after {} iterations at |p| = {}",
            lm.iterations,
            if p.is_finite() {
                format!("{p:.3e}")
            } else {
                "(not finite)".into()
            }
        )
    });
    Report {
        input,
        result,
        not_converged,
    }
}

pub fn tip(i: &TipInput) -> Result<Report> {
    i.validate()?;
    let scene = Scene::new(i.model.spec(SceneKind::Tip)?).map_err(lib)?;
    let s = solve::summarise(&scene, &scene).map_err(lib)?;
    Ok(summary(echo(i, "tip"), &s))
}

impl ScreenedInput {
    /// Every range of `screened` (and `line`), before any work.
    pub fn check(&self) -> Result<()> {
        self.validate(true)
    }

    /// `with_rbg`: the scene has a background sphere (screened, line).
    fn validate(&self, with_rbg: bool) -> Result<()> {
        self.model.any_n()?;
        tension_opt("gamma-defect", self.gamma_defect)?;
        in_range("line-tension", self.line_tension, 0.0, MAX_LINE_TENSION)?;
        if with_rbg {
            check_rbg(self.rbg_over_h, &self.model)?;
        }
        Ok(())
    }

    /// The scene of `kind` with the defect's own tension, and its reference (the defect at the
    /// tissue's tension).
    fn scenes(&self, kind: SceneKind) -> Result<(Scene, Scene)> {
        let mut s = self.model.spec(kind)?;
        if matches!(kind, SceneKind::Screened | SceneKind::Line) {
            s.rbg_over_h = Some(self.rbg_over_h);
        }
        s.tau = self.line_tension;
        let reference = Scene::new(s).map_err(lib)?;
        if let Some(gd) = self.gamma_defect {
            s.defect = Some(Tensions::equal(gd).map_err(input)?);
        }
        Ok((Scene::new(s).map_err(lib)?, reference))
    }
}

pub fn screened(i: &ScreenedInput) -> Result<Report> {
    i.validate(true)?;
    let (kind, name) = if i.line_tension > 0.0 {
        (SceneKind::Line, "line")
    } else {
        (SceneKind::Screened, "screened")
    };
    let (scene, reference) = i.scenes(kind)?;
    let s = solve::summarise(&scene, &reference).map_err(lib)?;
    Ok(summary(echo(i, name), &s))
}

/// `critical`'s rows, one per R_bg/h̃, beside its report.
pub struct Critical {
    pub report: Report,
    pub rows: Vec<(f64, CriticalTension)>,
}

/// Γ_defect^crit at each R_bg/h̃; `on_point` is called after each (progress).
pub fn critical(i: &CriticalInput, on_point: &mut dyn FnMut()) -> Result<Critical> {
    i.validate()?;
    let mut s = i.model.spec(SceneKind::Screened)?;
    let mut rows = Vec::new();
    let mut none = Vec::new();
    for &r in &i.rbg_over_h {
        s.rbg_over_h = Some(r);
        match Scene::new(s).and_then(|_| solve::critical_defect_tension(&s, i.tol)) {
            Ok(c) => rows.push((r, c)),
            // No crossing is an answer: null, with why.
            Err(e @ ContinuumError::NoCrossing { .. }) => none.push((r, e.to_string())),
            Err(e) => return Err(failed(format!("R_bg/h̃ = {r}: {e}"))),
        }
        on_point();
    }
    let crit = |k: usize| rows[k].1.gamma_defect_crit;
    let result = if i.rbg_over_h.len() == 1 {
        match (rows.first(), none.first()) {
            (Some((_, c)), _) => {
                json!({ "gamma_defect_crit": c.gamma_defect_crit, "bracket": c.bracket,
                "last_bulged_half_angle_deg": c.last_bulged.half_angle.to_degrees(),
                "last_bulged_a": c.last_bulged.a, "descents": c.evaluations })
            }
            (None, Some((_, why))) => json!({ "gamma_defect_crit": null, "why": why }),
            (None, None) => unreachable!("one value, one outcome"),
        }
    } else {
        let point = |k: usize| json!({ "rbg_over_h": rows[k].0, "gamma_defect_crit": crit(k) });
        let mut curve: Vec<(f64, Value)> = (0..rows.len()).map(|k| (rows[k].0, point(k))).collect();
        curve.extend(none.iter().map(|(r, why)| {
            (
                *r,
                json!({ "rbg_over_h": r, "gamma_defect_crit": null, "why": why }),
            )
        }));
        curve.sort_by(|a, b| a.0.total_cmp(&b.0));
        let curve: Vec<Value> = curve.into_iter().map(|(_, v)| v).collect();
        if rows.is_empty() {
            json!({ "curve": curve, "min": null, "max": null })
        } else {
            let (lo, hi) = (0..rows.len()).fold((0, 0), |(lo, hi), k| {
                (
                    if crit(k) < crit(lo) { k } else { lo },
                    if crit(k) > crit(hi) { k } else { hi },
                )
            });
            json!({ "curve": curve, "min": point(lo), "max": point(hi) })
        }
    };
    Ok(Critical {
        report: Report {
            input: echo(i, "screened"),
            result,
            not_converged: None,
        },
        rows,
    })
}

/// A landscape beside its report; `reference_energy` is None for the core scene.
pub struct LandscapeOut {
    pub report: Report,
    pub landscape: Landscape,
    pub reference_energy: Option<f64>,
}

fn interval(flag: &str, r: [f64; 2], max: f64) -> Result<(f64, f64)> {
    let [lo, hi] = r;
    if lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi && hi <= max {
        Ok((lo, hi))
    } else {
        Err(input(format!(
            "--{flag} expects LO:HI with 0 <= LO < HI <= {max}, got {lo}:{hi}"
        )))
    }
}

/// E(δ/2, a) on the grid; `on_row` is called once per finished row (from worker threads).
pub fn landscape(i: &LandscapeInput, on_row: &(dyn Fn() + Sync)) -> Result<LandscapeOut> {
    let p = &i.params;
    let (kind, name) = match i.scene {
        LandscapeScene::Core => (SceneKind::Core, "core"),
        LandscapeScene::Tip => (SceneKind::Tip, "tip"),
        LandscapeScene::Screened => (SceneKind::Screened, "screened"),
        LandscapeScene::Line => (SceneKind::Line, "line"),
    };
    p.validate(matches!(kind, SceneKind::Screened | SceneKind::Line))?;
    if kind == SceneKind::Tip {
        p.model.tip_n()?;
    }
    let [nh, na] = i.grid;
    let points = nh
        .checked_mul(na)
        .filter(|_| nh >= 2 && na >= 2)
        .ok_or_else(|| input(format!("--grid {nh}x{na}: both must be >= 2")))?;
    if points > LANDSCAPE_GUARD && !i.force {
        return Err(input(format!(
            "--grid {nh}x{na}: {points} points (~{} MB of CSV); above 10^7 points add --force",
            points * 60 / 1_000_000
        )));
    }
    if points > 10 * LANDSCAPE_GUARD {
        return Err(input(format!(
            "--grid {nh}x{na}: {points} points is above the hard limit 10^8"
        )));
    }
    let (scene, reference) = p.scenes(kind)?;
    let reference_energy = match kind {
        SceneKind::Core => None,
        _ => Some(solve::vm_reference(&reference).map_err(lib)?.energy),
    };
    let whole = LandscapeGrid::whole(&scene, nh, na).map_err(lib)?;
    // Kept in the user's degrees for the echo; radians for the library.
    let half_deg = match i.half_angle_deg {
        Some(r) => interval("half-angle-deg", r, 90.0)?,
        None => (
            whole.half_angle.0.to_degrees(),
            whole.half_angle.1.to_degrees(),
        ),
    };
    let edge = match i.a {
        Some(r) => interval("a", r, 1e3)?,
        None => (whole.a.0, whole.a.1),
    };
    let grid = LandscapeGrid::new(
        (half_deg.0.to_radians(), half_deg.1.to_radians(), nh),
        (edge.0, edge.1, na),
    )
    .map_err(lib)?;
    let t0 = std::time::Instant::now();
    let l = solve::landscape_on(&scene, &grid, on_row).map_err(lib)?;
    let seconds = t0.elapsed().as_secs_f64();
    let feasible = l.energies.iter().filter(|e| e.is_some()).count();
    let mut input = echo(i, name);
    if matches!(kind, SceneKind::Core | SceneKind::Tip)
        && let Some(m) = input.as_object_mut()
    {
        for k in ["gamma_defect", "rbg_over_h", "line_tension"] {
            m.remove(k);
        }
    }
    input["half_angle_deg"] = json!([half_deg.0, half_deg.1]);
    input["a"] = json!([edge.0, edge.1]);
    Ok(LandscapeOut {
        report: Report {
            input,
            result: json!({ "points": points, "feasible_points": feasible,
                            "reference_energy": reference_energy, "seconds": seconds }),
            not_converged: None,
        },
        landscape: l,
        reference_energy,
    })
}
