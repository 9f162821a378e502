//! `errata`: the paper's printed formulas against our corrected ones (SPEC.md), and what the
//! difference changes: the cone prefactor, E_mean's ρ² term, the zero of Δs, and the tip-vm δ/2.

use super::{deg, finish, linspace};
use crate::out::{R, Table};
use crate::plot::{self, Draw, LinePanel, PALETTE, RefLine, Series, Style};
use crate::{Ctx, Outcome};
use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::continuum::{products, tissue};
use bubbly::params::{Formulas, Options};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::f64::consts::PI;

const STEM: &str = "errata";

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let mut t = Table::new(STEM, &["panel", "series", "x", "y"]);
    let mut push =
        |p: &str, s: &str, x: f64, y: f64| t.push(vec![p.into(), s.into(), x.into(), y.into()]);
    // (a) cone prefactor.
    for q in linspace(0.0, 0.5, ctx.n(101, 11)) {
        push(
            "a",
            "printed",
            q,
            tissue::cone_prefactor(q, Formulas::Printed),
        );
        push(
            "a",
            "corrected",
            q,
            tissue::cone_prefactor(q, Formulas::Corrected),
        );
        push("a", "small_q_limit", q, 2.0 * q);
    }
    // (b) E_mean along the tip-vm vertex line, Γ = 1, on the corrected R_B.
    let sc = Scene::new(SceneSpec::new(SceneKind::TipVm, 5, 1.0)?)?;
    for h in linspace(0.0, sc.half_angle_max() * 0.999, ctx.n(121, 13)) {
        let a = sc.cell.a_max(h).ok_or("no vertex line point")?;
        if let Ok(m) = products::mean_bending_forms(&sc, h, a) {
            push("b", "corrected", deg(h), m.corrected);
            push("b", "printed", deg(h), m.printed);
        }
    }
    // (c) Δs for a pentagon.
    for d in linspace(0.0, 40.0, ctx.n(161, 21)) {
        push(
            "c",
            "delta_s",
            d,
            tissue::delta_s(1.0 / 6.0, d.to_radians()),
        );
    }
    push("c", "zero_corrected", deg((5.0f64 / 6.0).acos()), 0.0);
    push(
        "c",
        "zero_printed",
        30.0,
        tissue::delta_s(1.0 / 6.0, PI / 6.0),
    );
    // (d) tip-vm δ/2 vs Γ under both formula sets.
    let gammas = linspace(0.3, 2.0, ctx.n(69, 8));
    for (name, f) in [
        ("corrected", Formulas::Corrected),
        ("printed", Formulas::Printed),
    ] {
        let opts = Options {
            formulas: f,
            ..Options::default()
        };
        for (g, r) in gammas
            .iter()
            .zip(products::tipvm_gamma_sweep(5, &gammas, opts)?)
        {
            push("d", name, *g, deg(r.half_angle));
        }
    }
    let fig = Fig { t };
    finish(ctx, STEM, &[&fig.t], &fig)
}

struct Fig {
    t: Table,
}

impl Fig {
    fn s(&self, panel: &str, series: &str) -> Vec<(f64, f64)> {
        self.t
            .filter("panel", panel)
            .filter("series", series)
            .xy("x", "y")
    }
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (1600, 1250)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let areas = plot::grid(
            root,
            "errata — the paper's printed formulas vs our corrected ones",
            2,
            2,
        )?;
        let grey = RGBColor(120, 120, 120);
        let a = LinePanel {
            title: "(a) cone prefactor P in E_cone = −P πκ ln R_B".into(),
            x_label: "disclination charge q_s = s/2π".into(),
            y_label: "P (dimensionless)".into(),
            series: vec![
                Series::new(
                    "printed: f1/√(1+f1²)",
                    self.s("a", "printed"),
                    PALETTE[1],
                    Style::Dashed,
                ),
                Series::new(
                    "corrected: f1²/√(1+f1²) (quadrature)",
                    self.s("a", "corrected"),
                    PALETTE[0],
                    Style::Solid,
                ),
                Series::new(
                    "small-q_s limit 2q_s (Seung–Nelson κ s ln R)",
                    self.s("a", "small_q_limit"),
                    BLACK,
                    Style::Dotted,
                ),
            ],
            ref_lines: vec![RefLine {
                vertical: true,
                at: 1.0 / 6.0,
                label: "pentagon, q_s = 1/6".into(),
                color: grey,
            }],
            legend: Some(SeriesLabelPosition::UpperLeft),
            headroom: 0.45,
            ..Default::default()
        };
        plot::line_panel(&areas[0], &a)?;
        let b = LinePanel {
            title: "(b) E_mean along the tip-vm vertex line, Γ = 1 (same R_B)".into(),
            x_label: "half opening angle δ/2 (degrees)".into(),
            y_label: "E_mean (units of Γ_l V^{2/3})".into(),
            series: vec![
                Series::new(
                    "printed: ρ²/√(R0²−ρ²) · arcoth(…)",
                    self.s("b", "printed"),
                    PALETTE[1],
                    Style::Dashed,
                ),
                Series::new(
                    "corrected: ρ²/(R0 √(R0²−ρ²)) · arcoth(…)",
                    self.s("b", "corrected"),
                    PALETTE[0],
                    Style::Solid,
                ),
            ],
            legend: Some(SeriesLabelPosition::UpperLeft),
            headroom: 0.35,
            ..Default::default()
        };
        plot::line_panel(&areas[1], &b)?;
        let zc = self.s("c", "zero_corrected")[0].0;
        let c = LinePanel {
            title: "(c) Δs = q_s − (1 − cos δ/2), pentagon".into(),
            x_label: "half opening angle δ/2 (degrees)".into(),
            y_label: "Δs (dimensionless)".into(),
            series: vec![Series::new(
                "Δs(δ/2)",
                self.s("c", "delta_s"),
                PALETTE[0],
                Style::Solid,
            )],
            ref_lines: vec![
                RefLine {
                    vertical: true,
                    at: zc,
                    label: format!("zero: arccos(5/6) = {zc:.2}°"),
                    color: PALETTE[0],
                },
                RefLine {
                    vertical: true,
                    at: 30.0,
                    label: "printed: π/6 = 30° (Δs ≠ 0 there)".into(),
                    color: PALETTE[1],
                },
                RefLine {
                    vertical: false,
                    at: 0.0,
                    label: String::new(),
                    color: grey,
                },
            ],
            legend: Some(SeriesLabelPosition::UpperRight),
            headroom: 0.35,
            ..Default::default()
        };
        plot::line_panel(&areas[2], &c)?;
        let d = LinePanel {
            title: "(d) tip-vm minimum δ/2 vs Γ under each formula set".into(),
            x_label: "tension Γ = Γ_a = Γ_b (units of Γ_l)".into(),
            y_label: "δ/2 of the tip-vm minimum (degrees)".into(),
            series: vec![
                Series::new(
                    "printed formulas",
                    self.s("d", "printed"),
                    PALETTE[1],
                    Style::Dashed,
                ),
                Series::new(
                    "corrected formulas (default)",
                    self.s("d", "corrected"),
                    PALETTE[0],
                    Style::Solid,
                ),
            ],
            legend: Some(SeriesLabelPosition::UpperLeft),
            headroom: 0.35,
            ..Default::default()
        };
        plot::line_panel(&areas[3], &d)
    }
}
