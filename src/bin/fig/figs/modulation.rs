//! `fig:modulation_pressure_rigidity`: (a) pictures of the reference shell and of three modified
//! ones (lumen pressure, interfacial rigidity, the pentagons' basal tension); (b–g) the BVM opening
//! angles of pentagons, hexagons and
//! heptagons of random shells (the reference: `fig:fig_shells_pentagonal_collapse`'s shell,
//! Γ_a = Γ_b = 0.9) against (b) the number of cells, (c) ΔΓ = Γ_a − Γ_b at fixed Γ_a + Γ_b, (d) a
//! luminal volume constraint V/V_VM, (e) the interfacial bending rigidity κ_if, (f) the pentagons'
//! Γ^(5) = Γ_a^(5) = Γ_b^(5), (g) the pentagons' basal Γ_b^(5) alone. Markers: class means (open:
//! not converged); bands: 5–95 % quantiles; thin red lines: individual pentagons; dotted: the
//! reference.

use super::finish;
use super::shells::{
    self, CELL_COLUMNS, Model, OUTSIDE, Panel, Runs, SUMMARY_COLUMNS, draw_pic, oblique,
    panel_runs, pic, sweep, sweep_panel, unless_ref,
};
use crate::out::{R, Table};
use crate::plot::{self, Draw};
use crate::{Ctx, Outcome};
use bubbly::pipeline::ShellSpec;
use plotters::coord::Shift;
use plotters::prelude::*;

const STEM: &str = "fig_modulation_pressure_rigidity";
const G: f64 = 0.9;

/// Panels (b)–(g)'s runs: the reference shell with one thing changed.
fn panels(ctx: &Ctx) -> Vec<Panel> {
    let q = ctx.quick;
    let ns: Vec<f64> = if q {
        vec![42.0, 62.0]
    } else {
        vec![100.0, 200.0, 400.0, 800.0]
    };
    let dgs: Vec<f64> = if q {
        vec![-0.2, 0.0, 0.2]
    } else {
        vec![-0.2, -0.1, 0.0, 0.1, 0.2]
    };
    let lumens: Vec<f64> = if q {
        vec![1.0, 2.0]
    } else {
        vec![1.0, 1.5, 2.0, 3.0]
    };
    let kappas: Vec<f64> = if q {
        vec![0.0, 0.7]
    } else {
        vec![0.0, 0.35, 0.7, 1.4]
    };
    let g5s: Vec<f64> = if q {
        vec![0.6, 0.9]
    } else {
        vec![0.6, 0.75, 0.9, 1.05, 1.2]
    };
    let gb5s: Vec<f64> = if q {
        vec![0.9, 1.0]
    } else {
        vec![0.8, 0.9, 0.957, 1.0, 1.1]
    };
    let with = |panel, xs: &[f64], set, cells| Panel::of_reference(ctx, panel, xs, set, cells);
    vec![
        with(
            "b",
            &ns,
            |s, n| {
                s.shell = ShellSpec::Random {
                    n: n as usize,
                    seed: 1,
                }
            },
            false,
        ),
        with(
            "c",
            &dgs,
            |s, d| {
                s.gamma_a = G + d / 2.0;
                s.gamma_b = G - d / 2.0;
            },
            true,
        ),
        with("d", &lumens, |s, v| s.lumen_ratio = Some(v), true),
        with(
            "e",
            &kappas,
            |s, k| {
                s.kappa = k;
                if k > 0.0 {
                    // L-BFGS (the default's first phase) diverges with bending here.
                    shells::newton(s);
                }
            },
            true,
        ),
        with("f", &g5s, |s, g| s.defect_gamma = unless_ref(g, G), true),
        with("g", &gb5s, |s, g| s.defect_gamma_b = unless_ref(g, G), true),
    ]
}

pub fn runs(ctx: &Ctx) -> Runs {
    panel_runs(STEM, &panels(ctx))
}

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let mut summary = Table::new(STEM, &SUMMARY_COLUMNS);
    let mut cells = Table::new(format!("{STEM}-cells"), &CELL_COLUMNS);
    let q = ctx.quick;
    let panels = panels(ctx);
    let mut runs = Vec::new();
    for p in &panels {
        runs.push(sweep(ctx, STEM, p, &mut summary, &mut cells)?);
    }
    let (lumens, kappas, gb5s) = (panels[2].xs(), panels[3].xs(), panels[5].xs());
    let (runs_d, runs_e, runs_g) = (&runs[2], &runs[3], &runs[5]);
    // (a): the reference (κ_if = 0 is the unmodified shell) and the strongest modification of
    // (d) and (e), and Γb^(5) nearest the paper's 0.957 in (g).
    let size = if q { 300 } else { 460 };
    let g_pick = gb5s
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - 0.957).abs().total_cmp(&(b.1 - 0.957).abs()))
        .map_or(0, |(i, _)| i);
    let (last_d, last_e) = (lumens.len() - 1, kappas.len() - 1);
    let pics = vec![
        pic(
            &runs_e[0],
            Model::Bvm,
            &oblique(size),
            OUTSIDE,
            format!("(a) reference, Γa = Γb = {G}"),
        )?,
        pic(
            &runs_d[last_d],
            Model::Bvm,
            &oblique(size),
            OUTSIDE,
            format!("(a) V/V_VM = {}", lumens[last_d]),
        )?,
        pic(
            &runs_e[last_e],
            Model::Bvm,
            &oblique(size),
            OUTSIDE,
            format!("(a) κ_if = {}", kappas[last_e]),
        )?,
        pic(
            &runs_g[g_pick],
            Model::Bvm,
            &oblique(size),
            OUTSIDE,
            format!("(a) Γb^(5) = {}", gb5s[g_pick]),
        )?,
    ];
    let fig = Fig {
        pics,
        summary,
        cells,
        n_cells: runs_e[0].n_cells,
        level: runs_e[0].spec.level,
    };
    finish(ctx, STEM, &[&fig.summary, &fig.cells], &fig)
}

struct Fig {
    pics: Vec<shells::Pic>,
    summary: Table,
    cells: Table,
    n_cells: usize,
    level: usize,
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (2100, 2000)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let title = format!(
            "fig:modulation_pressure_rigidity — BVM level {}, random shells ({} cells unless varied), reference Γa = Γb = 0.9",
            self.level, self.n_cells
        );
        let body = root.titled(&title, plot::font(28.0))?;
        let (top, bottom) = body.split_vertically(body.dim_in_pixel().1 * 3 / 10);
        for (a, p) in top.split_evenly((1, 4)).iter().zip(&self.pics) {
            draw_pic(a, p)?;
        }
        let areas = bottom.split_evenly((2, 3));
        let c = Some(&self.cells);
        let panels = [
            sweep_panel(
                &self.summary,
                None,
                "b",
                "(b) number of cells",
                "N (cells)",
                Some(self.n_cells as f64),
                true,
                false,
            ),
            sweep_panel(
                &self.summary,
                c,
                "c",
                "(c) apico-basal difference",
                "ΔΓ = Γa − Γb (Γa + Γb = 1.8)",
                Some(0.0),
                false,
                true,
            ),
            sweep_panel(
                &self.summary,
                c,
                "d",
                "(d) luminal volume constraint",
                "V/V_VM",
                None,
                false,
                false,
            ),
            sweep_panel(
                &self.summary,
                c,
                "e",
                "(e) interfacial bending rigidity",
                "κ_if (units of Γ_l V^{2/3})",
                Some(0.0),
                false,
                false,
            ),
            sweep_panel(
                &self.summary,
                c,
                "f",
                "(f) pentagons' Γ^(5) = Γa^(5) = Γb^(5)",
                "Γ^(5) (units of Γ_l)",
                Some(G),
                false,
                false,
            ),
            sweep_panel(
                &self.summary,
                c,
                "g",
                "(g) pentagons' basal Γb^(5)",
                "Γb^(5) (units of Γ_l)",
                Some(G),
                false,
                false,
            ),
        ];
        for (a, p) in areas.iter().zip(&panels) {
            plot::line_panel(a, p)?;
        }
        Ok(())
    }
}
