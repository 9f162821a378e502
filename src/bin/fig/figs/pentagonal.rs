//! `fig:fig_shells_pentagonal_collapse` (b–d): a 400-cell random shell (T1-relaxed VM start) at
//! Γ_a = Γ_b = 0.9 in the VM and the BVM, coloured by neighbour number (b); the cells' opening
//! angles by neighbour class, VM against BVM, every cell a dot and the mean a bar (c); the class
//! means against Γ_a = Γ_b over several random shells (d).

use super::finish;
use super::shells::{
    self, CELL_COLUMNS, HEPT, HEX, Model, OUTSIDE, PENT, Panel, Runs, SUMMARY_COLUMNS, class_rgb,
    draw_pic, filter_num, oblique, panel_runs, pic, select, sweep,
};
use crate::out::{R, Table};
use crate::plot::{self, Draw, LinePanel, Series, Style};
use crate::{Ctx, Outcome};
use bubbly::pipeline::{RunSpec, ShellSpec};
use plotters::coord::Shift;
use plotters::prelude::*;

const STEM: &str = "fig_shells_pentagonal_collapse";

/// Panel (c)'s run (the reference shell) and panel (d)'s (several shells at every Γ).
fn panels(ctx: &Ctx) -> [Panel; 2] {
    let reference = shells::random_ref(ctx);
    let gammas: Vec<f64> = if ctx.quick {
        vec![0.7, 1.1]
    } else {
        vec![0.5, 0.7, 0.9, 1.1]
    };
    let seeds: Vec<u64> = if ctx.quick { vec![1] } else { vec![1, 2, 3] };
    let mut d = Vec::new();
    for &g in &gammas {
        for &seed in &seeds {
            let mut s = RunSpec::new(
                ShellSpec::Random {
                    n: if ctx.quick { 62 } else { 400 },
                    seed,
                },
                g,
                0,
            );
            shells::limits(ctx, &mut s);
            d.push((g, s));
        }
    }
    [
        Panel {
            panel: "c",
            runs: vec![(0.9, reference)],
            cells: true,
        },
        Panel {
            panel: "d",
            runs: d,
            cells: false,
        },
    ]
}

pub fn runs(ctx: &Ctx) -> Runs {
    panel_runs(STEM, &panels(ctx))
}

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let mut summary = Table::new(STEM, &SUMMARY_COLUMNS);
    let mut cells = Table::new(format!("{STEM}-cells"), &CELL_COLUMNS);
    let [c, d] = panels(ctx);
    let r = sweep(ctx, STEM, &c, &mut summary, &mut cells)?.remove(0);
    sweep(ctx, STEM, &d, &mut summary, &mut cells)?;
    let size = if ctx.quick { 420 } else { 640 };
    let pics = [
        pic(&r, Model::Vm, &oblique(size), OUTSIDE, "(b) VM, Γ = 0.9")?,
        pic(&r, Model::Bvm, &oblique(size), OUTSIDE, "(b) BVM, Γ = 0.9")?,
    ];
    let fig = Fig {
        summary,
        cells,
        pics,
        level: r.spec.level,
        n_cells: r.n_cells,
    };
    finish(ctx, STEM, &[&fig.summary, &fig.cells], &fig)
}

struct Fig {
    summary: Table,
    cells: Table,
    pics: [shells::Pic; 2],
    level: usize,
    n_cells: usize,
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
            "fig:fig_shells_pentagonal_collapse — random shells ({} cells), BVM level {}, Γ_l = 1",
            self.n_cells, self.level
        );
        let areas = plot::grid(root, &title, 2, 2)?;
        draw_pic(&areas[0], &self.pics[0])?;
        draw_pic(&areas[1], &self.pics[1])?;
        strip_panel(
            &areas[2],
            &self.cells.filter("panel", "c"),
            "(c) opening angles by class, Γa = Γb = 0.9",
        )?;
        let mut p = LinePanel {
            title: "(d) class means over random shells".into(),
            x_label: "Γa = Γb (units of Γ_l)".into(),
            y_label: "mean opening angle δ/2 (°)".into(),
            headroom: 0.3,
            ..Default::default()
        };
        for (n, name) in [(5usize, "pentagons"), (6, "hexagons"), (7, "heptagons")] {
            for (model, style) in [("BVM", Style::Solid), ("VM", Style::Dashed)] {
                let t = select(&self.summary, "d", model, n);
                let xs = t.f("x");
                let mut gs = xs.clone();
                gs.sort_by(f64::total_cmp);
                gs.dedup();
                // Mean over shells at each Γ, and every shell's mean as a marker.
                let line: Vec<(f64, f64)> = gs
                    .iter()
                    .map(|&g| {
                        let v = filter_num(&t, "x", g).f("half_angle_deg_mean");
                        (g, v.iter().sum::<f64>() / v.len() as f64)
                    })
                    .collect();
                p.series.push(Series::new(
                    format!("{name}, {model}"),
                    line,
                    class_rgb(n),
                    style,
                ));
                if model == "BVM" {
                    let conv = t.opt("converged");
                    let pts = t.xy("x", "half_angle_deg_mean");
                    let (f, o): (Vec<_>, Vec<_>) = pts
                        .into_iter()
                        .zip(conv)
                        .partition(|(_, c)| *c == Some(1.0));
                    p.series.push(Series::new(
                        "",
                        f.into_iter().map(|x| x.0).collect(),
                        class_rgb(n),
                        Style::Markers(0),
                    ));
                    p.series.push(Series::new(
                        "",
                        o.into_iter().map(|x| x.0).collect(),
                        class_rgb(n),
                        Style::Open,
                    ));
                }
            }
        }
        p.series.push(Series::new(
            "open: not converged",
            vec![],
            RGBColor(90, 90, 90),
            Style::Open,
        ));
        plot::line_panel(&areas[3], &p)
    }
}

/// Every cell's δ/2 as a jittered dot per class, VM left and BVM right of the class, with the mean
/// as a bar.
pub fn strip_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    cells: &Table,
    title: &str,
) -> R<()>
where
    DB::ErrorType: 'static,
{
    let ns: Vec<f64> = {
        let mut v = cells.f("neighbours");
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let ys = cells.f("half_angle_deg");
    let lo = ys.iter().copied().fold(f64::INFINITY, f64::min).min(0.0);
    let hi = ys
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max)
        .max(1.0);
    let pad = 0.08 * (hi - lo);
    let (x0, x1) = (
        ns.first().copied().unwrap_or(5.0) - 0.6,
        ns.last().copied().unwrap_or(7.0) + 0.6,
    );
    let mut c = ChartBuilder::on(area)
        .caption(title, plot::font(22.0))
        .margin(12)
        .x_label_area_size(52)
        .y_label_area_size(78)
        .build_cartesian_2d(x0..x1, (lo - pad)..(hi + 2.5 * pad))?;
    c.configure_mesh()
        .disable_x_mesh()
        .x_labels(((x1 - x0) as usize).max(2))
        .x_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-9 {
                format!("{}", v.round())
            } else {
                String::new()
            }
        })
        .y_label_formatter(&|v| plot::tick(*v))
        .x_desc("neighbour number (VM left, BVM right of each class)")
        .y_desc("opening angle δ/2 (°)")
        .label_style(plot::font(17.0))
        .axis_desc_style(plot::font(19.0))
        .draw()?;
    c.draw_series(std::iter::once(PathElement::new(
        vec![(x0, 0.0), (x1, 0.0)],
        RGBColor(150, 150, 150).stroke_width(1),
    )))?;
    for &n in &ns {
        for (model, dx) in [("VM", -0.2), ("BVM", 0.2)] {
            let t = filter_num(&cells.filter("model", model), "neighbours", n);
            let v = t.f("half_angle_deg");
            if v.is_empty() {
                continue;
            }
            let color = class_rgb(n as usize);
            let filled = model == "BVM";
            // Deterministic jitter.
            let pts: Vec<(f64, f64)> = v
                .iter()
                .enumerate()
                .map(|(i, &y)| {
                    let j = ((i as f64 * 0.618_033_988_75).fract() - 0.5) * 0.22;
                    (n + dx + j, y)
                })
                .collect();
            if filled {
                c.draw_series(
                    pts.iter()
                        .map(|&q| Circle::new(q, 3, color.mix(0.6).filled())),
                )?;
            } else {
                c.draw_series(
                    pts.iter()
                        .map(|&q| Circle::new(q, 3, color.mix(0.7).stroke_width(1))),
                )?;
            }
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            c.draw_series(std::iter::once(PathElement::new(
                vec![(n + dx - 0.17, mean), (n + dx + 0.17, mean)],
                color.stroke_width(4),
            )))?;
            c.draw_series(std::iter::once(Text::new(
                format!("{mean:.1}°"),
                (n + dx - 0.15, hi + 1.2 * pad),
                plot::font(15.0).color(&color),
            )))?;
        }
    }
    // Legend by hand: open dots VM, filled BVM.
    c.draw_series(std::iter::once(Circle::new(
        (x0 + 0.1, hi + 2.1 * pad),
        4,
        HEX.stroke_width(1),
    )))?;
    c.draw_series(std::iter::once(Text::new(
        "VM (open)   BVM (filled); bar and number: class mean",
        (x0 + 0.2, hi + 2.3 * pad),
        plot::font(15.0),
    )))?;
    let _ = (PENT, HEPT);
    Ok(())
}
