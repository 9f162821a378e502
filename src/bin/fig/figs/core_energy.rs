//! `fig:extrusion_core_energy`: E_core of a pentagonal defect cell vs a at fixed δ/2, the vertex line
//! (dashed), the minimum line (dotted), the feasible set (shaded); lower panels: both lines vs δ/2.

use super::{deg, finish, linspace};
use crate::out::{Cell, R, Table};
use crate::plot::{self, Band, Draw, LinePanel, PALETTE, Series, Style};
use crate::{Ctx, Outcome};
use bubbly::continuum::products;
use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use plotters::coord::Shift;
use plotters::prelude::*;

const GAMMAS: [f64; 2] = [0.65, 1.0];
const STEM: &str = "fig_extrusion_core_energy";

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let mut t = Table::new(
        STEM,
        &[
            "gamma",
            "kind",
            "half_angle_deg",
            "a",
            "energy",
            "energy_max",
        ],
    );
    let n_a = ctx.n(121, 21);
    let n_line = ctx.n(161, 21);
    for &g in &GAMMAS {
        let sc = Scene::new(SceneSpec::new(SceneKind::Core, 5, g)?)?;
        // δ/2 up to the end of the tissue scenes' range: the vertex line's end or the cone's
        // θ_B = arccos(1 − q_s) (the cap arc needs δ/2 < π/2 − γ/2), whichever comes first.
        let top = Scene::new(SceneSpec::new(SceneKind::Tip, 5, g)?)?.half_angle_max();
        // Fixed half angles: whole degrees at fractions of the vertex line's end.
        let mut fixed: Vec<f64> = [0.0, 0.15, 0.3, 0.45, 0.6, 0.75, 0.9]
            .iter()
            .map(|f| (f * deg(top)).round())
            .collect();
        fixed.dedup();
        for &d in &fixed {
            let h = d.to_radians();
            let a_max = sc.cell.a_max(h).ok_or("no vertex line point")?;
            for a in linspace(0.0, a_max, n_a) {
                let e = sc.energy(h, a)?;
                t.push(vec![
                    g.into(),
                    "fixed_half_angle".into(),
                    d.into(),
                    a.into(),
                    e.into(),
                    Cell::Empty,
                ]);
            }
        }
        let pts: Vec<_> = linspace(0.0, top, n_line)
            .iter()
            .map(|&h| products::minimum_line_point(&sc, h))
            .collect::<Result<_, _>>()?;
        for p in &pts {
            t.push(vec![
                g.into(),
                "vertex_line".into(),
                deg(p.half_angle).into(),
                p.vertex_a.into(),
                p.vertex_energy.into(),
                Cell::Empty,
            ]);
        }
        for p in &pts {
            t.push(vec![
                g.into(),
                "minimum_line".into(),
                deg(p.half_angle).into(),
                p.min_a.into(),
                p.min_energy.into(),
                Cell::Empty,
            ]);
        }
        for b in products::feasible_band(&sc, top, ctx.n(161, 21), ctx.n(121, 21))? {
            t.push(vec![
                g.into(),
                "feasible_band".into(),
                Cell::Empty,
                b.a.into(),
                b.energy_min.into(),
                b.energy_max.into(),
            ]);
        }
    }
    finish(ctx, STEM, &[&t], &Fig { t: t.clone() })
}

struct Fig {
    t: Table,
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
            "fig:extrusion_core_energy — core energy of a pentagonal defect cell (Γ_a = Γ_b = Γ, h~ of the hexagonal VM)",
            2,
            2,
        )?;
        for (col, g) in GAMMAS.iter().enumerate() {
            let gs = self
                .t
                .rows
                .iter()
                .filter(|r| r[0] == Cell::Num(*g))
                .cloned()
                .collect();
            let t = Table {
                file: self.t.file.clone(),
                columns: self.t.columns.clone(),
                rows: gs,
            };
            let fixed = t.filter("kind", "fixed_half_angle");
            let mut angles: Vec<f64> = fixed.f("half_angle_deg");
            angles.dedup();
            let mut series = Vec::new();
            for (k, &d) in angles.iter().enumerate() {
                let rows = fixed
                    .rows
                    .iter()
                    .filter(|r| r[2] == Cell::Num(d))
                    .cloned()
                    .collect();
                let s = Table {
                    rows,
                    ..fixed.clone()
                };
                series.push(Series::new(
                    format!("δ/2 = {d:.0}°"),
                    s.xy("a", "energy"),
                    PALETTE[k % PALETTE.len()],
                    Style::Solid,
                ));
            }
            let vl = t.filter("kind", "vertex_line");
            let ml = t.filter("kind", "minimum_line");
            series.push(Series::new(
                "vertex line (h_a = h_b = 0)",
                vl.xy("a", "energy"),
                BLACK,
                Style::Dashed,
            ));
            series.push(Series::new(
                "minimum line (a_min(δ/2))",
                ml.xy("a", "energy"),
                BLACK,
                Style::Dotted,
            ));
            let band = t.filter("kind", "feasible_band");
            let bp: Vec<(f64, f64, f64)> = band
                .xy("a", "energy")
                .into_iter()
                .zip(band.f("energy_max"))
                .map(|((a, lo), hi)| (a, lo, hi))
                .collect();
            let panel = LinePanel {
                title: format!("({}) Γ = {g}: E_core vs a at fixed δ/2", ["a", "b"][col]),
                x_label: "apical edge a (units of V^{1/3})".into(),
                y_label: "E_core (units of Γ_l V^{2/3})".into(),
                series,
                bands: vec![Band {
                    label: "feasible set (volume constraint)".into(),
                    points: bp,
                    color: RGBColor(150, 150, 150),
                }],
                legend: Some(SeriesLabelPosition::UpperRight),
                headroom: 0.7,
                ..Default::default()
            };
            plot::line_panel(&areas[col], &panel)?;
            let lower = LinePanel {
                title: format!(
                    "({}) Γ = {g}: vertex and minimum lines vs δ/2",
                    ["a", "b"][col]
                ),
                x_label: "half opening angle δ/2 (degrees)".into(),
                y_label: "E_core (units of Γ_l V^{2/3})".into(),
                series: vec![
                    Series::new(
                        "vertex line (VM, flat faces)",
                        vl.xy("half_angle_deg", "energy"),
                        BLACK,
                        Style::Dashed,
                    ),
                    Series::new(
                        "minimum line (bulged, a = a_min)",
                        ml.xy("half_angle_deg", "energy"),
                        PALETTE[1],
                        Style::Dotted,
                    ),
                ],
                legend: Some(SeriesLabelPosition::UpperLeft),
                headroom: 0.3,
                ..Default::default()
            };
            plot::line_panel(&areas[2 + col], &lower)?;
        }
        Ok(())
    }
}
