//! The BVM panels (g–i) of `fig:energy_landscapes_extrusion`: a (12,0) Caspar–Klug shell with
//! interfacial bending κ_if = 5 against Γ = Γ_a = Γ_b: (g) cross sections through a pentagon at
//! Γ = 0.5, 0.7, 1.0; (h) the pentagons' opening angle and (i) their outer (basal) interface area,
//! BVM against the VM start.

use super::finish;
use super::shells::{self, HEX, Model, PENT, Runs, cell_axis, draw_pic, pic, section_view};
use crate::out::{R, Table};
use crate::plot::{self, Draw, LinePanel, Series, Style};
use crate::{Ctx, Outcome};
use bubbly::pipeline::{RunSpec, ShellSpec};
use bubbly::render::Faces;
use plotters::coord::Shift;
use plotters::prelude::*;

const STEM: &str = "fig_energy_landscapes_extrusion_bvm";
const KAPPA: f64 = 5.0;

/// The (T1, 0) shell's size.
fn t1(ctx: &Ctx) -> u32 {
    if ctx.quick { 2 } else { 12 }
}

/// The run at every Γ = Γ_a = Γ_b.
pub fn runs(ctx: &Ctx) -> Runs {
    let gs: Vec<f64> = if ctx.quick {
        vec![0.5, 0.7, 1.0]
    } else {
        vec![0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
    };
    gs.into_iter()
        .map(|g| {
            let mut s = RunSpec::new(ShellSpec::CasparKlug { t1: t1(ctx), t2: 0 }, g, 0);
            shells::limits(ctx, &mut s);
            s.kappa = KAPPA;
            // L-BFGS (the default's first phase) diverges with bending here.
            shells::newton(&mut s);
            (format!("{STEM} (Γ = {g})"), s)
        })
        .collect()
}

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let t1 = t1(ctx);
    let mut t = Table::new(
        STEM,
        &[
            "t1",
            "t2",
            "n_cells",
            "level",
            "kappa_if",
            "gamma",
            "pentagon_half_angle_deg_vm",
            "pentagon_half_angle_deg_bvm",
            "hexagon_half_angle_deg_vm",
            "hexagon_half_angle_deg_bvm",
            "pentagon_outer_area_vm",
            "pentagon_outer_area_bvm",
            "pentagon_luminal_area_bvm",
            "vm_converged",
            "bvm_converged",
            "message",
        ],
    );
    let mut pics = Vec::new();
    let mut level = 0;
    for (what, s) in runs(ctx) {
        let g = s.gamma_a;
        level = s.level;
        let r = shells::get(ctx, &what, &s)?;
        let (p5v, p5b) = (r.vm.class(5), r.bvm.class(5));
        let (p6v, p6b) = (r.vm.class(6), r.bvm.class(6));
        t.push(vec![
            (t1 as f64).into(),
            0.0.into(),
            (r.n_cells as f64).into(),
            (s.level as f64).into(),
            KAPPA.into(),
            g.into(),
            p5v.as_ref().map(|c| c.half_angle_deg_mean).into(),
            p5b.as_ref().map(|c| c.half_angle_deg_mean).into(),
            p6v.as_ref().map(|c| c.half_angle_deg_mean).into(),
            p6b.as_ref().map(|c| c.half_angle_deg_mean).into(),
            p5v.as_ref().map(|c| c.basal_area_mean).into(),
            p5b.as_ref().map(|c| c.basal_area_mean).into(),
            p5b.as_ref().map(|c| c.apical_area_mean).into(),
            r.vm.converged.into(),
            r.converged.into(),
            r.message.clone().into(),
        ]);
        if [0.5, 0.7, 1.0].iter().any(|&x| (x - g).abs() < 1e-9) {
            let cell = r
                .bvm
                .cells
                .iter()
                .position(|c| c.neighbours == 5)
                .ok_or("no pentagon")?;
            let (centre, axis) = cell_axis(&r, Model::Bvm, cell)?;
            let h = r.bvm.cells[cell].height.max(0.5);
            let v = section_view(
                axis,
                centre,
                2.6 * h,
                0.5 * r.bvm.cells[cell].basal_area.sqrt(),
                if ctx.quick { 360 } else { 520 },
            );
            pics.push(pic(
                &r,
                Model::Bvm,
                &v,
                Faces::default(),
                format!("(g) Γ = {g}: section through a pentagon"),
            )?);
        }
    }
    let fig = Fig { t, pics, t1, level };
    finish(ctx, STEM, &[&fig.t], &fig)
}

struct Fig {
    t: Table,
    pics: Vec<shells::Pic>,
    t1: u32,
    level: usize,
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (1800, 1250)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let title = format!(
            "fig:energy_landscapes_extrusion (g–i, BVM) — ({},0) shell, κ_if = {KAPPA}, BVM level {}",
            self.t1, self.level
        );
        let body = root.titled(&title, plot::font(28.0))?;
        let (top, bottom) = body.split_vertically(body.dim_in_pixel().1 * 52 / 100);
        let tops = top.split_evenly((1, 3));
        for (a, p) in tops.iter().zip(&self.pics) {
            draw_pic(a, p)?;
        }
        let bots = bottom.split_evenly((1, 2));
        let conv = self.t.opt("bvm_converged");
        let split = |y: &str| {
            let pts = self.t.xy("gamma", y);
            let (a, b): (Vec<_>, Vec<_>) = pts
                .into_iter()
                .zip(conv.clone())
                .partition(|(_, c)| *c == Some(1.0));
            (
                a.into_iter().map(|p| p.0).collect::<Vec<_>>(),
                b.into_iter().map(|p| p.0).collect::<Vec<_>>(),
            )
        };
        let mut h = LinePanel {
            title: "(h) opening angle".into(),
            x_label: "Γ = Γa = Γb (units of Γ_l)".into(),
            y_label: "δ/2 (°)".into(),
            headroom: 0.3,
            legend: Some(SeriesLabelPosition::UpperLeft),
            ..Default::default()
        };
        h.series.push(Series::new(
            "pentagons, BVM",
            self.t.xy("gamma", "pentagon_half_angle_deg_bvm"),
            PENT,
            Style::Solid,
        ));
        h.series.push(Series::new(
            "pentagons, VM",
            self.t.xy("gamma", "pentagon_half_angle_deg_vm"),
            PENT,
            Style::Dashed,
        ));
        h.series.push(Series::new(
            "hexagons, BVM",
            self.t.xy("gamma", "hexagon_half_angle_deg_bvm"),
            HEX,
            Style::Solid,
        ));
        h.series.push(Series::new(
            "hexagons, VM",
            self.t.xy("gamma", "hexagon_half_angle_deg_vm"),
            HEX,
            Style::Dashed,
        ));
        let (f, o) = split("pentagon_half_angle_deg_bvm");
        h.series.push(Series::new("", f, PENT, Style::Markers(0)));
        h.series
            .push(Series::new("not converged", o, PENT, Style::Open));
        plot::line_panel(&bots[0], &h)?;
        let mut i = LinePanel {
            title: "(i) pentagons' outer interface area".into(),
            x_label: "Γ = Γa = Γb (units of Γ_l)".into(),
            y_label: "A_outer (V^{2/3})".into(),
            headroom: 0.3,
            ..Default::default()
        };
        i.series.push(Series::new(
            "BVM",
            self.t.xy("gamma", "pentagon_outer_area_bvm"),
            PENT,
            Style::Solid,
        ));
        i.series.push(Series::new(
            "VM",
            self.t.xy("gamma", "pentagon_outer_area_vm"),
            PENT,
            Style::Dashed,
        ));
        let (f, o) = split("pentagon_outer_area_bvm");
        i.series.push(Series::new("", f, PENT, Style::Markers(0)));
        i.series
            .push(Series::new("not converged", o, PENT, Style::Open));
        plot::line_panel(&bots[1], &i)
    }
}
