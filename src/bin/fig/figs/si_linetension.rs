//! `fig:si_stabilization_linetension`: a basal (outer) line tension τ on every basal junction of
//! the reference random shell (`fig:fig_shells_pentagonal_collapse`, Γ_a = Γ_b = 0.9): (a) the
//! BVM opening angles against τ (class means with 5–95 % bands, individual pentagons as thin red
//! lines), (b) the shell at τ = 0.05.

use super::finish;
use super::shells::{
    self, CELL_COLUMNS, Model, OUTSIDE, Panel, Runs, SUMMARY_COLUMNS, draw_pic, oblique,
    panel_runs, pic, sweep, sweep_panel,
};
use crate::out::{R, Table};
use crate::plot::{self, Draw};
use crate::{Ctx, Outcome};
use plotters::coord::Shift;
use plotters::prelude::*;

const STEM: &str = "fig_si_stabilization_linetension";

/// Panel (a)'s runs: the reference shell at every τ.
fn panel(ctx: &Ctx) -> Panel {
    let taus: Vec<f64> = if ctx.quick {
        vec![0.0, 0.05]
    } else {
        vec![0.0, 0.02, 0.05, 0.1, 0.2]
    };
    Panel::of_reference(ctx, "a", &taus, |s, t| s.line_tension = t, true)
}

pub fn runs(ctx: &Ctx) -> Runs {
    panel_runs(STEM, &[panel(ctx)])
}

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let mut summary = Table::new(STEM, &SUMMARY_COLUMNS);
    let mut cells = Table::new(format!("{STEM}-cells"), &CELL_COLUMNS);
    let a = panel(ctx);
    let taus = a.xs();
    let runs = sweep(ctx, STEM, &a, &mut summary, &mut cells)?;
    let at = taus.iter().position(|&t| t == 0.05).unwrap_or(0);
    let p = pic(
        &runs[at],
        Model::Bvm,
        &oblique(if ctx.quick { 420 } else { 640 }),
        OUTSIDE,
        format!("(b) BVM, τ = {}", taus[at]),
    )?;
    let fig = Fig {
        summary,
        cells,
        pic: p,
        level: runs[0].spec.level,
        n_cells: runs[0].n_cells,
    };
    finish(ctx, STEM, &[&fig.summary, &fig.cells], &fig)
}

struct Fig {
    summary: Table,
    cells: Table,
    pic: shells::Pic,
    level: usize,
    n_cells: usize,
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (1600, 760)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let title = format!(
            "fig:si_stabilization_linetension — basal line tension, random shell ({} cells), BVM level {}, Γa = Γb = 0.9",
            self.n_cells, self.level
        );
        let areas = plot::grid(root, &title, 1, 2)?;
        let p = sweep_panel(
            &self.summary,
            Some(&self.cells),
            "a",
            "(a) opening angles vs line tension",
            "τ (units of Γ_l V^{1/3})",
            None,
            false,
            true,
        );
        plot::line_panel(&areas[0], &p)?;
        draw_pic(&areas[1], &self.pic)
    }
}
