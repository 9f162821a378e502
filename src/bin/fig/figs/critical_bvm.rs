//! The BVM panels (c–e) of `fig:critical_tension_defect`: the reference random shell
//! (`fig:fig_shells_pentagonal_collapse`, Γ = 0.9) with the pentagons' apical and basal tension
//! lowered to Γ^(5)_defect: (c) the shells at three Γ^(5)_defect, (d) a cross section through the
//! pentagon that extrudes most, at the lowest and the reference tension, (e) the mean outer
//! (basal) interface area of the pentagons against Γ^(5)_defect; the dashed line is our reading of
//! "fully extruded": a free sphere of volume 1, A = (36π)^{1/3} ≈ 4.84.

use super::finish;
use super::shells::{
    self, CELL_COLUMNS, HEX, Model, OUTSIDE, PENT, Panel, Runs, SUMMARY_COLUMNS, cell_axis,
    draw_pic, oblique, panel_runs, pic, section_view, select, sweep, unless_ref,
};
use crate::out::{R, Table};
use crate::plot::{self, Draw, LinePanel, RefLine, Series, Style};
use crate::{Ctx, Outcome};
use bubbly::render::Faces;
use plotters::coord::Shift;
use plotters::prelude::*;

const STEM: &str = "fig_critical_tension_defect_bvm";
const G: f64 = 0.9;

/// Panel (e)'s runs: the reference shell at every Γ^(5)_defect.
fn panel(ctx: &Ctx) -> Panel {
    let g5s: Vec<f64> = if ctx.quick {
        vec![0.3, 0.6, 0.9]
    } else {
        vec![0.3, 0.45, 0.6, 0.75, 0.9]
    };
    Panel::of_reference(
        ctx,
        "e",
        &g5s,
        |s, g| s.defect_gamma = unless_ref(g, G),
        true,
    )
}

pub fn runs(ctx: &Ctx) -> Runs {
    panel_runs(STEM, &[panel(ctx)])
}

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let mut summary = Table::new(STEM, &SUMMARY_COLUMNS);
    let mut cells = Table::new(format!("{STEM}-cells"), &CELL_COLUMNS);
    let e = panel(ctx);
    let g5s = e.xs();
    let runs = sweep(ctx, STEM, &e, &mut summary, &mut cells)?;
    let size = if ctx.quick { 360 } else { 520 };
    let mut top = Vec::new();
    for k in [0, g5s.len() / 2, g5s.len() - 1] {
        top.push(pic(
            &runs[k],
            Model::Bvm,
            &oblique(size),
            OUTSIDE,
            format!("(c) Γ^(5)_defect = {}", g5s[k]),
        )?);
    }
    // The pentagon that extrudes most: the smallest luminal area at the lowest tension.
    let low = &runs[0];
    let cell = (0..low.bvm.cells.len())
        .filter(|&c| low.bvm.cells[c].neighbours == 5)
        .min_by(|&a, &b| {
            low.bvm.cells[a]
                .apical_area
                .total_cmp(&low.bvm.cells[b].apical_area)
        })
        .ok_or("no pentagon")?;
    let mut sections = Vec::new();
    for k in [0, g5s.len() - 1] {
        let r = &runs[k];
        let (centre, axis) = cell_axis(r, Model::Bvm, cell)?;
        let h = r.bvm.cells[cell].height.max(0.5);
        sections.push(pic(
            r,
            Model::Bvm,
            &section_view(
                axis,
                centre,
                2.6 * h,
                0.5 * r.bvm.cells[cell].basal_area.sqrt(),
                size,
            ),
            Faces::default(),
            format!("(d) section, pentagon {cell}, Γ^(5)_defect = {}", g5s[k]),
        )?);
    }
    let fig = Fig {
        summary,
        cells,
        top,
        sections,
        n_cells: low.n_cells,
        level: low.spec.level,
    };
    finish(ctx, STEM, &[&fig.summary, &fig.cells], &fig)
}

struct Fig {
    summary: Table,
    cells: Table,
    top: Vec<shells::Pic>,
    sections: Vec<shells::Pic>,
    n_cells: usize,
    level: usize,
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (1800, 1320)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let title = format!(
            "fig:critical_tension_defect (c–e, BVM) — random shell ({} cells), Γ = 0.9, BVM level {}",
            self.n_cells, self.level
        );
        let a = plot::grid(root, &title, 2, 3)?;
        for (k, p) in self.top.iter().enumerate() {
            draw_pic(&a[k], p)?;
        }
        for (k, p) in self.sections.iter().enumerate() {
            draw_pic(&a[3 + k], p)?;
        }
        let mut e = LinePanel {
            title: "(e) mean outer interface area".into(),
            x_label: "Γ^(5)_defect (units of Γ_l)".into(),
            y_label: "⟨A_outer⟩ (V^{2/3})".into(),
            headroom: 0.3,
            legend: Some(SeriesLabelPosition::UpperRight),
            ..Default::default()
        };
        for (n, name, color) in [(5usize, "pentagons", PENT), (6, "hexagons", HEX)] {
            let t = select(&self.summary, "e", "BVM", n);
            e.series.push(Series::new(
                format!("{name}, BVM"),
                t.xy("x", "basal_area_mean"),
                color,
                Style::Solid,
            ));
            let pts = t.xy("x", "basal_area_mean");
            let conv = t.opt("converged");
            let (f, o): (Vec<_>, Vec<_>) = pts
                .into_iter()
                .zip(conv)
                .partition(|(_, c)| *c == Some(1.0));
            e.series.push(Series::new(
                "",
                f.into_iter().map(|p| p.0).collect(),
                color,
                Style::Markers(0),
            ));
            e.series.push(Series::new(
                if n == 5 { "not converged" } else { "" },
                o.into_iter().map(|p| p.0).collect(),
                color,
                Style::Open,
            ));
        }
        // A fully extruded cell, read as a free sphere of volume 1: A = (36π)^{1/3}.
        e.ref_lines.push(RefLine {
            vertical: false,
            at: (36.0 * std::f64::consts::PI).powf(1.0 / 3.0),
            label: "sphere of V = 1 (fully extruded)".into(),
            color: RGBColor(90, 90, 90),
        });
        plot::line_panel(&a[5], &e)
    }
}
