//! `fig:fig_ico_shells_bubbly`: Caspar–Klug shells in the VM and the BVM. (a, b) (8,0) at Γ = 0.6,
//! VM and BVM; (c) asphericity against the rescaled radius γ_FvK = k_ico Y R²/κ (mean-field Y, κ of
//! `app:continuum_params`, k_ico = 1/2, R the VM shell's mean cell radius), BVM symbols beside the
//! VM shells' own values (the paper's continuum VM curve is from other work and not computed here);
//! (d) (2,0): the mean luminal/outer area ratio against Γ, BVM solid and VM dashed.

use super::finish;
use super::shells::{self, HEX, Model, OUTSIDE, PENT, Runs, draw_pic, oblique, pic};
use crate::out::{R, Table};
use crate::plot::{self, Draw, LinePanel, RefLine, Series, Style};
use crate::{Ctx, Outcome};
use bubbly::pipeline::{RunResult, RunSpec, ShellSpec, Side};
use bubbly::{Tensions, Tissue};
use plotters::coord::Shift;
use plotters::prelude::*;

const STEM: &str = "fig_ico_shells_bubbly";
const G_AB: f64 = 0.6;

fn ck(ctx: &Ctx, t1: u32, gamma: f64, level: usize) -> RunSpec {
    let mut s = RunSpec::new(ShellSpec::CasparKlug { t1, t2: 0 }, gamma, level);
    shells::limits(ctx, &mut s);
    s
}

/// Mean over all cells of A_apical / A_basal.
fn ratio(side: &Side) -> f64 {
    side.cells
        .iter()
        .map(|c| c.apical_area / c.basal_area.max(1e-300))
        .sum::<f64>()
        / side.cells.len() as f64
}

/// The figure's runs: (a, b)'s (big, 0) shell; (c)'s shells by T1 at Γ = 0.6; (d)'s (2,0) shell
/// by Γ.
struct Specs {
    big: u32,
    level_ab: usize,
    ab: RunSpec,
    c: Vec<(u32, RunSpec)>,
    d: Vec<(f64, RunSpec)>,
}

fn specs(ctx: &Ctx) -> Specs {
    let q = ctx.quick;
    let big = if q { 2 } else { 8 };
    let level_ab = if q { 0 } else { 1 };
    let ts: Vec<u32> = if q {
        vec![1, 2]
    } else {
        vec![2, 3, 4, 5, 6, 8]
    };
    let gs: Vec<f64> = if q {
        vec![0.6, 1.0]
    } else {
        vec![0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2]
    };
    Specs {
        big,
        level_ab,
        ab: ck(ctx, big, G_AB, level_ab),
        c: ts.into_iter().map(|t| (t, ck(ctx, t, G_AB, 0))).collect(),
        d: gs
            .into_iter()
            .map(|g| (g, ck(ctx, 2, g, LEVEL_D)))
            .collect(),
    }
}

const LEVEL_D: usize = 1;

fn name(panel: &str) -> String {
    format!("{STEM} ({panel})")
}

fn name_c(t: u32) -> String {
    name(&format!("c, T1 = {t}"))
}

fn name_d(g: f64) -> String {
    name(&format!("d, Γ = {g}"))
}

pub fn runs(ctx: &Ctx) -> Runs {
    let s = specs(ctx);
    std::iter::once((name("a, b"), s.ab))
        .chain(s.c.into_iter().map(|(t, x)| (name_c(t), x)))
        .chain(s.d.into_iter().map(|(g, x)| (name_d(g), x)))
        .collect()
}

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let q = ctx.quick;
    let sp = specs(ctx);
    let (big, level_ab) = (sp.big, sp.level_ab);
    let r8 = shells::get(ctx, &name("a, b"), &sp.ab)?;
    let size = if q { 420 } else { 640 };
    let pics = [
        pic(
            &r8,
            Model::Vm,
            &oblique(size),
            OUTSIDE,
            format!("(a) VM ({big},0), Γ = {G_AB}"),
        )?,
        pic(
            &r8,
            Model::Bvm,
            &oblique(size),
            OUTSIDE,
            format!("(b) BVM ({big},0), Γ = {G_AB}"),
        )?,
    ];
    // (c) asphericity vs rescaled radius.
    let mut asph = Table::new(
        format!("{STEM}-asphericity"),
        &[
            "t1",
            "t2",
            "n_cells",
            "gamma",
            "level",
            "mean_radius",
            "gamma_fvk",
            "asphericity_vm",
            "asphericity_bvm",
            "vm_converged",
            "bvm_converged",
        ],
    );
    let tissue = Tissue::new(Tensions::equal(G_AB)?);
    for (t, s) in &sp.c {
        let t = *t;
        let r = if *s == sp.ab {
            r8.clone()
        } else {
            shells::get(ctx, &name_c(t), s)?
        };
        let vm = r.vm_side()?;
        let rad = vm.mean_radius;
        let fvk = tissue.k_ico * tissue.young * rad * rad / tissue.kappa;
        asph.push(vec![
            (t as f64).into(),
            0.0.into(),
            (r.n_cells as f64).into(),
            G_AB.into(),
            (r.spec.level as f64).into(),
            rad.into(),
            fvk.into(),
            vm.asphericity.into(),
            r.bvm.asphericity.into(),
            r.vm_side()?.converged.into(),
            r.converged.into(),
        ]);
    }
    // (d) (2,0) area ratio vs Γ.
    let mut areas = Table::new(
        format!("{STEM}-area_ratio"),
        &[
            "gamma",
            "level",
            "ratio_vm",
            "ratio_bvm",
            "pentagon_ratio_vm",
            "pentagon_ratio_bvm",
            "vm_converged",
            "bvm_converged",
        ],
    );
    let level_d = LEVEL_D;
    let mut inset: Option<RunResult> = None;
    for (g, s) in &sp.d {
        let g = *g;
        let r = shells::get(ctx, &name_d(g), s)?;
        let p5 = |s: &Side| s.class(5).map(|c| c.area_ratio_mean);
        areas.push(vec![
            g.into(),
            (level_d as f64).into(),
            ratio(r.vm_side()?).into(),
            ratio(&r.bvm).into(),
            p5(r.vm_side()?).into(),
            p5(&r.bvm).into(),
            r.vm_side()?.converged.into(),
            r.converged.into(),
        ]);
        if (g - 1.0).abs() < 1e-9 {
            inset = Some(r);
        }
    }
    let inset = match inset {
        Some(r) => Some(pic(
            &r,
            Model::Bvm,
            &oblique(210),
            OUTSIDE,
            "(d) inset: BVM, Γ = 1.0",
        )?),
        None => None,
    };
    let fig = Fig {
        pics,
        asph,
        areas,
        inset,
        level_ab,
    };
    finish(ctx, STEM, &[&fig.asph, &fig.areas], &fig)
}

struct Fig {
    pics: [shells::Pic; 2],
    asph: Table,
    areas: Table,
    inset: Option<shells::Pic>,
    level_ab: usize,
}

fn split_conv(t: &Table, x: &str, y: &str, conv: &str) -> (Vec<(f64, f64)>, Vec<(f64, f64)>) {
    let pts = t.xy(x, y);
    let c = t.opt(conv);
    let (a, b): (Vec<_>, Vec<_>) = pts.into_iter().zip(c).partition(|(_, c)| *c == Some(1.0));
    (
        a.into_iter().map(|p| p.0).collect(),
        b.into_iter().map(|p| p.0).collect(),
    )
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (1600, 1480)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let title = format!(
            "fig:fig_ico_shells_bubbly — Caspar–Klug shells, VM vs BVM (a, b: level {}; c: level 0; d: level 1)",
            self.level_ab
        );
        let a = plot::grid(root, &title, 2, 2)?;
        draw_pic(&a[0], &self.pics[0])?;
        draw_pic(&a[1], &self.pics[1])?;
        let mut c = LinePanel {
            title: format!("(c) asphericity, Γ = {G_AB}"),
            x_label: "rescaled radius γ_FvK = k_ico Y R²/κ".into(),
            y_label: "asphericity α".into(),
            log_x: true,
            log_y: true,
            headroom: 0.3,
            legend: Some(SeriesLabelPosition::UpperLeft),
            ..Default::default()
        };
        let (f, o) = split_conv(&self.asph, "gamma_fvk", "asphericity_bvm", "bvm_converged");
        c.series
            .push(Series::new("BVM", f, PENT, Style::Markers(0)));
        c.series
            .push(Series::new("BVM, not converged", o, PENT, Style::Open));
        c.series.push(Series::new(
            "VM (bubbly's VM shells)",
            self.asph.xy("gamma_fvk", "asphericity_vm"),
            HEX,
            Style::Markers(2),
        ));
        c.ref_lines.push(RefLine {
            vertical: true,
            at: 154.0,
            label: "γ_FvK ≈ 154 (buckling, Lidmar et al.)".into(),
            color: RGBColor(90, 90, 90),
        });
        plot::line_panel(&a[2], &c)?;
        let (dl, dr) = a[3].split_horizontally(a[3].dim_in_pixel().0 * 64 / 100);
        let mut d = LinePanel {
            title: "(d) (2,0): luminal / outer area".into(),
            x_label: "Γ = Γa = Γb (units of Γ_l)".into(),
            y_label: "⟨A_luminal / A_outer⟩".into(),
            headroom: 0.35,
            ..Default::default()
        };
        d.series.push(Series::new(
            "all cells, BVM",
            self.areas.xy("gamma", "ratio_bvm"),
            HEX,
            Style::Solid,
        ));
        d.series.push(Series::new(
            "all cells, VM",
            self.areas.xy("gamma", "ratio_vm"),
            HEX,
            Style::Dashed,
        ));
        d.series.push(Series::new(
            "pentagons, BVM",
            self.areas.xy("gamma", "pentagon_ratio_bvm"),
            PENT,
            Style::Solid,
        ));
        d.series.push(Series::new(
            "pentagons, VM",
            self.areas.xy("gamma", "pentagon_ratio_vm"),
            PENT,
            Style::Dashed,
        ));
        let (f, o) = split_conv(&self.areas, "gamma", "ratio_bvm", "bvm_converged");
        d.series.push(Series::new("", f, HEX, Style::Markers(0)));
        d.series
            .push(Series::new("BVM not converged", o, HEX, Style::Open));
        plot::line_panel(&dl, &d)?;
        if let Some(p) = &self.inset {
            draw_pic(&dr, p)?;
        }
        Ok(())
    }
}
