//! `fig:energy_landscapes_extrusion` (a–f): ΔE landscapes of the tip scene over (δ/2, a) for three Γ,
//! and, over Γ, ΔE, δ/2 and the outer area of the minimum reached from the VM reference and of the
//! extruded state. The landscape machinery is shared with `fig:energy_landscapes_linetension`.

use super::{deg, finish, linspace};
use crate::out::{Cell, R, Table};
use crate::plot::{self, Draw, Heatmap, LinePanel, Mark, Norm, PALETTE, Series, Style};
use crate::{Ctx, Outcome};
use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::continuum::{products, solve};
use bubbly::params::Options;
use plotters::coord::Shift;
use plotters::prelude::*;

const STEM: &str = "fig_energy_landscapes_extrusion";
const GAMMAS: [f64; 3] = [0.4, 0.65, 1.0];

/// The landscape tables: the grid, and the lines/points drawn on it.
pub struct LandscapeTables {
    pub grid: Table,
    pub marks: Table,
}

impl LandscapeTables {
    pub fn new(stem: &str) -> Self {
        Self {
            grid: Table::new(
                format!("{stem}-landscapes"),
                &[
                    "panel",
                    "param",
                    "half_angle_deg",
                    "a",
                    "delta_e",
                    "feasible",
                ],
            ),
            marks: Table::new(
                format!("{stem}-marks"),
                &["panel", "param", "kind", "half_angle_deg", "a", "delta_e"],
            ),
        }
    }

    /// Add one landscape of `scene`, ΔE relative to `reference_energy`; `vm` is the VM reference
    /// (red circle), from which the local minimum is descended.
    pub fn add(
        &mut self,
        panel: &str,
        param: f64,
        scene: &Scene,
        n: usize,
        reference_energy: f64,
    ) -> R<()> {
        let ls = solve::landscape(scene, n, n)?;
        let ny = ls.edges.len();
        for (i, &h) in ls.half_angles.iter().enumerate() {
            for (j, &a) in ls.edges.iter().enumerate() {
                let e = ls.energies[i * ny + j];
                self.grid.push(vec![
                    panel.into(),
                    param.into(),
                    deg(h).into(),
                    a.into(),
                    e.map(|e| e - reference_energy).into(),
                    e.is_some().into(),
                ]);
            }
        }
        let mut mark = |kind: &str, h: f64, a: f64, e: Option<f64>| {
            self.marks.push(vec![
                panel.into(),
                param.into(),
                kind.into(),
                deg(h).into(),
                a.into(),
                e.map(|e| e - reference_energy).into(),
            ]);
        };
        let top = scene.half_angle_max();
        for h in linspace(0.0, top, 4 * n) {
            if let Some(a) = scene.cell.a_max(h) {
                mark("vertex_line", h, a, scene.energy(h, a).ok());
            }
        }
        let vm = solve::vm_reference(scene)?;
        mark("vm_minimum", vm.half_angle, vm.a, Some(vm.energy));
        let lm = solve::local_minimum(scene, vm.half_angle, vm.a)?;
        mark("local_minimum", lm.half_angle, lm.a, Some(lm.energy));
        mark("extruded", 0.0, 0.0, scene.energy(0.0, 0.0).ok());
        mark("maximally_bent", top, 0.0, scene.energy(top, 0.0).ok());
        Ok(())
    }
}

/// Draw one landscape panel from the tables.
pub fn draw_landscape<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &LandscapeTables,
    panel: &str,
    title: &str,
) -> R<()>
where
    DB::ErrorType: 'static,
{
    let g = t.grid.filter("panel", panel);
    let m = t.marks.filter("panel", panel);
    let hs = g.f("half_angle_deg");
    let as_ = g.f("a");
    let vals = g.opt("delta_e");
    let mut xs = hs.clone();
    xs.dedup();
    let ny = hs.len() / xs.len();
    let ys: Vec<f64> = as_[..ny].to_vec();
    let feasible: Vec<f64> = vals.iter().flatten().copied().collect();
    let lo = feasible
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .min(0.0);
    let hi = feasible
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max)
        .max(0.0);
    let pick = |kind: &str| m.filter("kind", kind);
    let pt = |kind: &str| {
        pick(kind)
            .xy("half_angle_deg", "a")
            .first()
            .copied()
            .unwrap_or((0.0, 0.0))
    };
    let de = |kind: &str| pick(kind).f("delta_e").first().copied();
    let fmt = |v: Option<f64>| v.map_or("infeasible".to_string(), |v| format!("ΔE = {v:+.3}"));
    let hm = Heatmap {
        title: title.to_string(),
        x_label: "half opening angle δ/2 (degrees)".into(),
        y_label: "apical edge a (units of V^{1/3})".into(),
        bar_label: "ΔE (units of Γ_l V^{2/3})".into(),
        xs,
        ys,
        values: vals,
        norm: Norm::new(lo, hi),
        lines: vec![Series::new(
            "VM limit (vertex line)",
            pick("vertex_line").xy("half_angle_deg", "a"),
            BLACK,
            Style::Solid,
        )],
        marks: vec![
            Mark {
                label: "VM minimum (ΔE = 0)".into(),
                at: pt("vm_minimum"),
                color: RED,
                kind: 0,
            },
            Mark {
                label: format!("local min. from VM, {}", fmt(de("local_minimum"))),
                at: pt("local_minimum"),
                color: RGBColor(0, 150, 0),
                kind: 4,
            },
            Mark {
                label: format!("extruded (0, 0), {}", fmt(de("extruded"))),
                at: pt("extruded"),
                color: RGBColor(120, 0, 160),
                kind: 2,
            },
            Mark {
                label: format!("maximally bent (δ_max/2, 0), {}", fmt(de("maximally_bent"))),
                at: pt("maximally_bent"),
                color: RGBColor(230, 120, 0),
                kind: 1,
            },
        ],
    };
    plot::heatmap(area, &hm)
}

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let mut lt = LandscapeTables::new(STEM);
    let n = ctx.n(201, 31);
    for (k, &g) in GAMMAS.iter().enumerate() {
        let scene = Scene::new(SceneSpec::new(SceneKind::Tip, 5, g)?)?;
        // ΔE relative to the tip-vm minimum (= the VM reference of the tip scene).
        let vm = solve::vm_reference(&scene)?;
        lt.add(["a", "b", "c"][k], g, &scene, n, vm.energy)?;
    }
    let gammas = linspace(0.3, 1.6, ctx.n(53, 8));
    let sweep = products::tip_gamma_sweep(5, &gammas, Options::default())?;
    let mut t = Table::new(
        STEM,
        &[
            "gamma",
            "local_min_delta_e",
            "local_min_half_angle_deg",
            "local_min_a",
            "local_min_outer_area",
            "local_min_extruded",
            "local_min_converged",
            "extruded_delta_e",
            "extruded_half_angle_deg",
            "extruded_outer_area",
            "vm_half_angle_deg",
            "vm_a",
        ],
    );
    for p in &sweep {
        t.push(vec![
            p.gamma.into(),
            p.local_min_delta_e.into(),
            deg(p.local_min.half_angle).into(),
            p.local_min.a.into(),
            p.local_min_outer_area.into(),
            p.local_min.extruded.into(),
            p.local_min.converged.into(),
            p.extruded_delta_e.into(),
            Cell::Num(0.0),
            p.extruded_outer_area.into(),
            deg(p.vm.half_angle).into(),
            p.vm.a.into(),
        ]);
    }
    // The two thresholds over Γ: where the descent stops extruding, where the luminal face collapses.
    let mut tm = Table::new(format!("{STEM}-thresholds"), &["kind", "gamma"]);
    let tol = if ctx.quick { 1e-2 } else { 1e-4 };
    if let Ok(g) = products::tip_extrusion_threshold_gamma(5, 0.3, 1.0, tol, Options::default()) {
        tm.push(vec!["descent_stops_extruding".into(), g.into()]);
    }
    if let Ok(g) =
        solve::luminal_collapse_gamma(&SceneSpec::new(SceneKind::Tip, 5, 1.0)?, 0.6, 1.6, tol)
    {
        tm.push(vec!["luminal_face_collapses".into(), g.into()]);
    }
    let fig = Fig { lt, t, tm };
    finish(
        ctx,
        STEM,
        &[&fig.lt.grid, &fig.lt.marks, &fig.t, &fig.tm],
        &fig,
    )
}

struct Fig {
    lt: LandscapeTables,
    t: Table,
    tm: Table,
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (2100, 1350)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let body = root.titled(
            "fig:energy_landscapes_extrusion — bubbly pentagon at an icosahedral tip (ΔE relative to the VM minimum)",
            plot::font(28.0),
        )?;
        let (top, bottom) = body.split_vertically((body.dim_in_pixel().1 as f64 * 0.56) as u32);
        let upper = top.split_evenly((1, 3));
        for (k, &g) in GAMMAS.iter().enumerate() {
            let p = ["a", "b", "c"][k];
            draw_landscape(&upper[k], &self.lt, p, &format!("({p}) Γ = {g}"))?;
        }
        let lower = bottom.split_evenly((1, 3));
        let x = "tension Γ = Γ_a = Γ_b (units of Γ_l)";
        let solid = |y: &str| self.t.xy("gamma", y);
        let panels = [
            LinePanel {
                title: "(d) ΔE from the VM reference".into(),
                x_label: x.into(),
                y_label: "ΔE (units of Γ_l V^{2/3})".into(),
                series: vec![
                    Series::new(
                        "minimum reached from the VM reference",
                        solid("local_min_delta_e"),
                        PALETTE[0],
                        Style::Solid,
                    ),
                    Series::new(
                        "extruded (δ/2, a) = (0, 0)",
                        solid("extruded_delta_e"),
                        PALETTE[1],
                        Style::Dashed,
                    ),
                ],
                ref_lines: vec![plot::RefLine {
                    vertical: false,
                    at: 0.0,
                    label: String::new(),
                    color: RGBColor(120, 120, 120),
                }],
                legend: Some(SeriesLabelPosition::UpperLeft),
                headroom: 0.25,
                ..Default::default()
            },
            LinePanel {
                title: "(e) opening angle".into(),
                x_label: x.into(),
                y_label: "δ/2 (degrees)".into(),
                series: vec![
                    Series::new(
                        "minimum reached from the VM reference",
                        solid("local_min_half_angle_deg"),
                        PALETTE[0],
                        Style::Solid,
                    ),
                    Series::new(
                        "extruded",
                        solid("extruded_half_angle_deg"),
                        PALETTE[1],
                        Style::Dashed,
                    ),
                    Series::new(
                        "VM reference (tip-vm minimum)",
                        solid("vm_half_angle_deg"),
                        BLACK,
                        Style::Dotted,
                    ),
                ],
                legend: Some(SeriesLabelPosition::UpperRight),
                headroom: 0.55,
                ..Default::default()
            },
            LinePanel {
                title: "(f) outer interfacial area".into(),
                x_label: x.into(),
                y_label: "A_outer = ζ b² + π h_b² (units of V^{2/3})".into(),
                series: vec![
                    Series::new(
                        "minimum reached from the VM reference",
                        solid("local_min_outer_area"),
                        PALETTE[0],
                        Style::Solid,
                    ),
                    Series::new(
                        "extruded: sphere, (36π)^{1/3}",
                        solid("extruded_outer_area"),
                        PALETTE[1],
                        Style::Dashed,
                    ),
                ],
                legend: Some(SeriesLabelPosition::UpperRight),
                headroom: 0.5,
                ..Default::default()
            },
        ];
        let thresholds: Vec<plot::RefLine> = [
            (
                "descent_stops_extruding",
                "descent stops extruding",
                RGBColor(0, 140, 0),
            ),
            (
                "luminal_face_collapses",
                "luminal (apical) face collapses",
                RGBColor(150, 0, 150),
            ),
        ]
        .iter()
        .flat_map(|(kind, what, color)| {
            self.tm
                .filter("kind", kind)
                .f("gamma")
                .into_iter()
                .map(move |g| plot::RefLine {
                    vertical: true,
                    at: g,
                    label: format!("{what}, Γ = {g:.3}"),
                    color: *color,
                })
        })
        .collect();
        for (a, p) in lower.iter().zip(panels) {
            let mut p = p;
            p.ref_lines.extend(thresholds.iter().cloned());
            plot::line_panel(a, &p)?;
        }
        Ok(())
    }
}
