//! `fig:critical_tension_defect` (b, f, g): the screened scene (Γ = 0.9). (b) ΔE vs Γ_defect for
//! n = 5 and 6 at R_bg/h̃ = 5, local minimum from the VM reference (solid) and extruded (dashed);
//! (f) the critical Γ_defect (the fold of the bulged minimum) vs R_bg/h̃; (g) n = 5 minus n = 6.

use super::{finish, linspace, logspace};
use crate::out::{Cell, R, Table};
use crate::plot::{self, Draw, LinePanel, RefLine, Series, Style};
use crate::{Ctx, Outcome};
use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::continuum::{products, solve};
use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::prelude::*;

const STEM: &str = "fig_critical_tension_defect";
const GAMMA: f64 = 0.9;
const RBG: f64 = 5.0;
const PENT: RGBColor = RGBColor(214, 39, 40);
const HEX: RGBColor = RGBColor(0, 0, 0);

fn spec(n: u32, rbg: f64) -> R<SceneSpec> {
    let mut s = SceneSpec::new(SceneKind::Screened, n, GAMMA)?;
    s.rbg_over_h = Some(rbg);
    Ok(s)
}

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let tol = if ctx.quick { 1e-3 } else { 1e-5 };
    let gds = linspace(0.2, 1.2, ctx.n(101, 11));
    let mut tb = Table::new(
        STEM,
        &[
            "n",
            "gamma_defect",
            "local_min_delta_e",
            "extruded_delta_e",
            "local_min_half_angle_deg",
            "local_min_a",
            "local_min_extruded",
        ],
    );
    let mut crit_at = Vec::new();
    for n in [5u32, 6] {
        let sp = spec(n, RBG)?;
        for p in products::defect_tension_sweep(&sp, &gds)? {
            tb.push(vec![
                n.into(),
                p.gamma_defect.into(),
                p.local_min_delta_e.into(),
                p.extruded_delta_e.into(),
                p.local_min.half_angle.to_degrees().into(),
                p.local_min.a.into(),
                p.local_min.extruded.into(),
            ]);
        }
        crit_at.push(solve::critical_defect_tension(&sp, tol)?.gamma_defect_crit);
    }
    // The smallest R_bg/h̃ the scene allows: R_bg > R_B = 3 r0_hex.
    let probe = Scene::new(spec(5, 100.0)?)?;
    let rbg_min = 3.0 * probe.tissue.r0_hex() / probe.tissue.height;
    let rbgs = logspace(rbg_min * 1.02, 40.0, ctx.n(48, 6));
    let crit: Vec<(f64, Option<f64>, Option<f64>)> = rbgs
        .par_iter()
        .map(|&r| {
            let c = |n| {
                spec(n, r)
                    .ok()
                    .and_then(|s| solve::critical_defect_tension(&s, tol).ok())
                    .map(|c| c.gamma_defect_crit)
            };
            (r, c(5), c(6))
        })
        .collect();
    let mut tc = Table::new(
        format!("{STEM}-crit"),
        &["rbg_over_h", "crit_n5", "crit_n6", "difference"],
    );
    for &(r, c5, c6) in &crit {
        let d = match (c5, c6) {
            (Some(a), Some(b)) => Some(a - b),
            _ => None,
        };
        tc.push(vec![r.into(), c5.into(), c6.into(), d.into()]);
    }
    let mut tm = Table::new(format!("{STEM}-marks"), &["n", "rbg_over_h", "crit"]);
    tm.push(vec![Cell::Num(5.0), RBG.into(), crit_at[0].into()]);
    tm.push(vec![Cell::Num(6.0), RBG.into(), crit_at[1].into()]);
    let fig = Fig { tb, tc, tm };
    finish(ctx, STEM, &[&fig.tb, &fig.tc, &fig.tm], &fig)
}

struct Fig {
    tb: Table,
    tc: Table,
    tm: Table,
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (2100, 720)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let areas = plot::grid(
            root,
            "fig:critical_tension_defect — defect cell in a screened spherical shell (Γ = 0.9, R_B = 3 r0_hex, no cone)",
            1,
            3,
        )?;
        let mut series = Vec::new();
        let mut refs = Vec::new();
        let crits = self.tm.f("crit");
        for (k, (n, color, name)) in [(5.0, PENT, "pentagon"), (6.0, HEX, "hexagon")]
            .into_iter()
            .enumerate()
        {
            let rows = self
                .tb
                .rows
                .iter()
                .filter(|r| r[0] == Cell::Num(n))
                .cloned()
                .collect();
            let t = Table {
                rows,
                ..self.tb.clone()
            };
            series.push(Series::new(
                format!("{name}: local min. from VM"),
                t.xy("gamma_defect", "local_min_delta_e"),
                color,
                Style::Solid,
            ));
            series.push(Series::new(
                format!("{name}: extruded"),
                t.xy("gamma_defect", "extruded_delta_e"),
                color,
                Style::Dashed,
            ));
            refs.push(RefLine {
                vertical: true,
                at: crits[k],
                label: format!("Γ_defect^crit (n = {n}) = {:.3}", crits[k]),
                color,
            });
        }
        let b = LinePanel {
            title: format!("(b) ΔE vs Γ_defect, R_bg/h~ = {RBG}"),
            x_label: "defect tension Γ_defect (units of Γ_l)".into(),
            y_label: "ΔE from the VM case with Γ_defect = Γ (units of Γ_l V^{2/3})".into(),
            series,
            ref_lines: refs,
            legend: Some(SeriesLabelPosition::UpperLeft),
            headroom: 0.45,
            ..Default::default()
        };
        plot::line_panel(&areas[0], &b)?;
        let f = LinePanel {
            title: "(f) critical defect tension".into(),
            x_label: "background radius R_bg/h~".into(),
            y_label: "Γ_defect^crit (units of Γ_l)".into(),
            series: vec![
                Series::new(
                    "pentagon (n = 5)",
                    self.tc.xy("rbg_over_h", "crit_n5"),
                    PENT,
                    Style::Solid,
                ),
                Series::new(
                    "hexagon (n = 6)",
                    self.tc.xy("rbg_over_h", "crit_n6"),
                    HEX,
                    Style::Solid,
                ),
            ],
            log_x: true,
            legend: Some(SeriesLabelPosition::UpperRight),
            headroom: 0.3,
            ..Default::default()
        };
        plot::line_panel(&areas[1], &f)?;
        let g = LinePanel {
            title: "(g) Γ_defect^crit(5) − Γ_defect^crit(6)".into(),
            x_label: "background radius R_bg/h~".into(),
            y_label: "difference of critical tensions (units of Γ_l)".into(),
            series: vec![Series::new(
                "n = 5 minus n = 6",
                self.tc.xy("rbg_over_h", "difference"),
                PENT,
                Style::Solid,
            )],
            ref_lines: vec![RefLine {
                vertical: true,
                at: RBG,
                label: format!("R_bg/h~ = {RBG} (panel b)"),
                color: RGBColor(120, 120, 120),
            }],
            log_x: true,
            legend: Some(SeriesLabelPosition::UpperRight),
            headroom: 0.3,
            ..Default::default()
        };
        plot::line_panel(&areas[2], &g)
    }
}
