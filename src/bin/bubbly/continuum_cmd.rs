//! The continuum subcommands: `core`, `tip-vm`, `tip`, `screened`, `critical`, `landscape`. Each
//! checks its flags up front (messages name the flag), builds a `SceneSpec` and calls
//! `bubbly::continuum::solve`. Units: Γ_l = 1 and cell volume V = 1, so tensions are in units of
//! Γ_l, lengths in V^{1/3}, energies in Γ_l V^{2/3}, angles in degrees.

use crate::report::{
    Failure, Outcome, check_optional_output, check_output, finish, input, other, progress,
    write_file,
};
use bubbly::api::continuum::{
    self as api, CoreInput, CriticalInput, LandscapeInput, LandscapeScene as Scene, Model,
    ScreenedInput, TipInput,
};
use bubbly::params::{BndryFaces, Formulas, FreeCap, KIco, Options, R0Choice};
use clap::{Args, ValueEnum};
use serde_json::json;
use std::path::PathBuf;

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
    /// Face count of the boundary term (`eq:extrusion_boundary_defect_energy`): n = the defect's own
    /// n lateral faces (SPEC.md's reading), five = the printed literal 5 for every n.
    #[arg(long, value_enum, default_value_t = BndryFacesArg::N)]
    bndry_faces: BndryFacesArg,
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
#[derive(ValueEnum, Clone, Copy)]
enum BndryFacesArg {
    N,
    Five,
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
            bndry_faces: match self.bndry_faces {
                BndryFacesArg::N => BndryFaces::N,
                BndryFacesArg::Five => BndryFaces::Five,
            },
        }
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
    fn model(&self, n: u32, o: &OptionArgs) -> Model {
        Model {
            n,
            gamma: self.gamma,
            gamma_a: self.gamma_a,
            gamma_b: self.gamma_b,
            options: o.options(),
            cap_tol: o.cap_tol,
        }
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
    fn input(&self) -> ScreenedInput {
        ScreenedInput {
            model: self.tensions.model(self.n, &self.opts),
            gamma_defect: self.gamma_defect,
            rbg_over_h: self.rbg_over_h,
            line_tension: self.line_tension,
        }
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
    /// δ/2 range LO:HI in degrees [default: 0 to the scene's largest feasible δ/2: where the
    /// vertex line reaches a = 0, capped below arccos(1 − q_s) = 33.56° (pentagon) at a tip or
    /// arcsin(R_B/R_bg) in a screened sphere; e.g. 30.39° for the tip at Γ = 0.9; the JSON echoes
    /// it].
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

pub fn core(a: &CoreArgs) -> Outcome {
    let i = CoreInput {
        model: a.tensions.model(a.n, &a.opts),
        half_angle_deg: a.half_angle_deg,
        a: a.a,
    };
    finish(a.opts.json, api::core(&i)?)
}

pub fn tip_vm(a: &TipArgs) -> Outcome {
    let i = TipInput {
        model: a.tensions.model(a.n, &a.opts),
    };
    finish(a.opts.json, api::tip_vm(&i)?)
}

pub fn tip(a: &TipArgs) -> Outcome {
    let i = TipInput {
        model: a.tensions.model(a.n, &a.opts),
    };
    finish(a.opts.json, api::tip(&i)?)
}

pub fn screened(a: &ScreenedArgs) -> Outcome {
    finish(a.opts.json, api::screened(&a.input())?)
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

/// Parse `LO:HI` for `--FLAG` (the range itself is checked by the library).
fn parse_interval(flag: &str, s: &str) -> Result<[f64; 2], Failure> {
    let bad = || input(format!("--{flag} expects LO:HI, e.g. 0:30, got '{s}'"));
    let (lo, hi) = s.split_once(':').ok_or_else(bad)?;
    Ok([
        lo.trim().parse().map_err(|_| bad())?,
        hi.trim().parse().map_err(|_| bad())?,
    ])
}

fn csv_bytes(rows: impl IntoIterator<Item = Vec<String>>) -> Result<Vec<u8>, Failure> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.write_record(&r).map_err(other)?;
    }
    w.into_inner().map_err(other)
}

pub fn critical(a: &CriticalArgs) -> Outcome {
    check_optional_output("out", a.out.as_ref())?;
    let i = CriticalInput {
        model: a.tensions.model(a.n, &a.opts),
        rbg_over_h: parse_range("rbg-over-h", &a.rbg_over_h)?,
        tol: a.tol,
    };
    let bar = (i.rbg_over_h.len() > 1)
        .then(|| progress(i.rbg_over_h.len() as u64, "Γ_crit(R_bg)"))
        .flatten();
    let c = api::critical(&i, &mut || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let mut report = c.report;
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
        let body = c.rows.iter().map(|(r, c)| {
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
        // The curve is in the file: the report keeps a summary.
        if let Some(m) = report.result.as_object_mut() {
            m.remove("curve");
        }
        report.result["out"] = json!(out);
        report.result["points"] = json!(c.rows.len());
        report.input["out"] = json!(out);
    }
    finish(a.opts.json, report)
}

fn parse_grid(s: &str) -> Result<[usize; 2], Failure> {
    s.split_once('x')
        .and_then(|(x, y)| Some([x.trim().parse().ok()?, y.trim().parse().ok()?]))
        .ok_or_else(|| {
            input(format!(
                "--grid: malformed '{s}': use NHALFxNA with both >= 2, e.g. 201x201"
            ))
        })
}

pub fn landscape(a: &LandscapeArgs) -> Outcome {
    check_output("out", &a.out)?;
    let i = LandscapeInput {
        scene: match a.scene {
            LandscapeScene::Core => Scene::Core,
            LandscapeScene::Tip => Scene::Tip,
            LandscapeScene::Screened => Scene::Screened,
            LandscapeScene::Line => Scene::Line,
        },
        params: a.params.input(),
        grid: parse_grid(&a.grid)?,
        half_angle_deg: a
            .half_angle_deg
            .as_deref()
            .map(|t| parse_interval("half-angle-deg", t))
            .transpose()?,
        a: a.a.as_deref().map(|t| parse_interval("a", t)).transpose()?,
        force: a.force,
    };
    let bar = progress(i.grid[0] as u64, "landscape rows");
    let out = api::landscape(&i, &|| {
        if let Some(b) = &bar {
            b.inc(1);
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let l = &out.landscape;
    let head = ["half_angle_deg", "a", "feasible", "energy", "delta_e"]
        .map(String::from)
        .to_vec();
    let mut rows = vec![head];
    for (k, &h) in l.half_angles.iter().enumerate() {
        for (j, &ea) in l.edges.iter().enumerate() {
            let (f, en, de) = match l.energies[k * l.edges.len() + j] {
                Some(x) => {
                    let de = out.reference_energy.map(|r| (x - r).to_string());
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
    let mut report = out.report;
    report.input["out"] = json!(a.out);
    report.result["out"] = json!(a.out);
    finish(a.params.opts.json, report)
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
