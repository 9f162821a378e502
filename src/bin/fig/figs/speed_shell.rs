//! `shell_speed_vs_error`: BVM shells, time against error for bubbly and Surface Evolver from the
//! same start, from the benchmark's `data/bench_bvm_speed_error.csv` (`cargo bench --bench bvm --
//! --speed-error`). Errors are against the h → 0 values extrapolated from bubbly's levels; the
//! dashed line is that extrapolation's own error estimate, below which no error is resolved.

use super::finish;
use crate::out::{Cell, R, Table, read_csv};
use crate::plot::{self, Draw, LinePanel, PALETTE, RefLine, Series, Style};
use crate::{Ctx, Outcome};
use plotters::coord::Shift;
use plotters::prelude::*;

const STEM: &str = "shell_speed_vs_error";
pub const INPUT: &str = "bench_bvm_speed_error.csv";

/// Needs the benchmark's table (it runs Surface Evolver for tens of minutes).
pub fn available(ctx: &Ctx) -> Result<(), String> {
    if ctx.data_dir.join(INPUT).exists() {
        Ok(())
    } else {
        Err(format!(
            "needs {}/{INPUT}: cargo bench --bench bvm -- --speed-error",
            ctx.data_dir.display()
        ))
    }
}

/// The benchmark's columns read here.
const INPUT_COLUMNS: [&str; 14] = [
    "solver",
    "shell",
    "gamma",
    "level",
    "point",
    "seconds",
    "energy_rel_error",
    "pent_half_angle_error_deg",
    "energy_h0",
    "energy_h0_error",
    "pent_half_angle_h0_error_deg",
    "reference",
    "energy",
    "pent_half_angle_deg",
];

/// The plotted table: the h → 0 energy's error estimate made relative, as the errors are.
const COLUMNS: [&str; 13] = [
    "solver",
    "shell",
    "gamma",
    "level",
    "point",
    "seconds",
    "energy_rel_error",
    "pent_half_angle_error_deg",
    "energy_h0_rel_error",
    "pent_half_angle_h0_error_deg",
    "reference",
    "energy",
    "pent_half_angle_deg",
];

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let p = ctx.data_dir.join(INPUT);
    let (header, rows) = read_csv(&p)?;
    let idx: Vec<usize> = INPUT_COLUMNS
        .iter()
        .map(|name| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| format!("{INPUT}: no column {name}"))
        })
        .collect::<Result<_, _>>()?;
    let mut t = Table::new(STEM, &COLUMNS);
    for r in &rows {
        let get = |k: usize| r.get(idx[k]).cloned().unwrap_or_default();
        let val = |k: usize| get(k).parse::<f64>().ok().filter(|x| x.is_finite());
        let num = |k: usize| -> Cell { val(k).into() };
        let floor = val(9).zip(val(8)).map(|(e, e0)| (e / e0).abs());
        t.push(vec![
            get(0).into(),
            get(1).into(),
            // Text: grouped by, not plotted.
            get(2).into(),
            get(3).into(),
            get(4).into(),
            num(5),
            num(6),
            num(7),
            floor.into(),
            num(10),
            get(11).into(),
            num(12),
            num(13),
        ]);
    }
    if t.rows.is_empty() {
        return Err(format!("{INPUT} has no rows").into());
    }
    let fig = Fig { t };
    finish(ctx, STEM, &[&fig.t], &fig)
}

struct Fig {
    t: Table,
}

/// Finite positive (x, y) only, sorted by x: time is on a log axis (and errors too).
fn positive(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.retain(|&(x, y)| x > 0.0 && y > 0.0 && x.is_finite() && y.is_finite());
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts
}

/// One shell's panel: `t` holds that shell's rows.
fn panel(
    t: &Table,
    err: &str,
    floor_col: &str,
    title: &str,
    y_label: &str,
    traces: bool,
    log_y: bool,
) -> LinePanel {
    let mut series = Vec::new();
    for (k, solver) in t.distinct("solver").iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let ts = t.filter("solver", solver);
        if solver == "bubbly" {
            let pts = positive(ts.filter("point", "minimum").xy("seconds", err));
            series.push(Series::new("", pts.clone(), color, Style::Solid));
            series.push(Series::new(
                "bubbly: each level's minimum (levels 1, 2, … left to right)",
                pts,
                color,
                Style::Markers(0),
            ));
            continue;
        }
        if traces {
            // One line per level: the energy along Evolver's run.
            let tr = ts.filter("point", "trace");
            for (j, level) in tr.distinct("level").iter().enumerate() {
                let pts = positive(tr.filter("level", level).xy("seconds", err));
                let label = if j == 0 {
                    format!("{solver}: along the run, per level")
                } else {
                    String::new()
                };
                series.push(Series::new(label, pts, color, Style::Thin));
            }
        }
        for (point, marker, what) in [
            ("same_time", 1u8, "at bubbly's time for that level"),
            ("ten_times", 2u8, "at 10× that time"),
        ] {
            let pts = positive(ts.filter("point", point).xy("seconds", err));
            series.push(Series::new(
                format!("{solver}: {what}"),
                pts,
                color,
                Style::Markers(marker),
            ));
        }
    }
    let floor = t
        .f(floor_col)
        .into_iter()
        .find(|v| v.is_finite() && *v > 0.0);
    LinePanel {
        title: title.into(),
        x_label: "seconds from the level-0 minimum (refinement included)".into(),
        y_label: y_label.into(),
        series,
        ref_lines: floor
            .map(|at| RefLine {
                vertical: false,
                at,
                label: "h → 0 extrapolation's error estimate".into(),
                color: RGBColor(120, 120, 120),
            })
            .into_iter()
            .collect(),
        log_x: true,
        log_y,
        legend: Some(SeriesLabelPosition::UpperRight),
        headroom: 0.6,
        ..Default::default()
    }
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (
            1600,
            100 + 650 * self.t.distinct("shell").len().max(1) as u32,
        )
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let shells = self.t.distinct("shell");
        let areas = plot::grid(
            root,
            "shell_speed_vs_error — BVM shells: time from the level-0 minimum against error",
            shells.len(),
            2,
        )?;
        for (i, shell) in shells.iter().enumerate() {
            let t = self.t.filter("shell", shell);
            let gamma = t.distinct("gamma").join(", ");
            // Errors against the h → 0 values; with one level there are none, and the values
            // themselves are drawn (bubbly's minimum among Evolver's run).
            let h0 = matches!(
                t.distinct("reference").first().map(String::as_str),
                Some("h->0") | None
            );
            let letter = |k: usize| (b'a' + (2 * i + k) as u8) as char;
            let (e_col, e_label, d_col, d_label) = if h0 {
                (
                    "energy_rel_error",
                    "|E − E(h → 0)| / E(h → 0)",
                    "pent_half_angle_error_deg",
                    "|δ/2 − δ/2(h → 0)| (degrees)",
                )
            } else {
                (
                    "energy",
                    "E (one level: bubbly's minimum against Evolver's run)",
                    "pent_half_angle_deg",
                    "δ/2 (degrees)",
                )
            };
            plot::line_panel(
                &areas[2 * i],
                &panel(
                    &t,
                    e_col,
                    "energy_h0_rel_error",
                    &format!("({}) {shell}, Γ = {gamma}: energy", letter(0)),
                    e_label,
                    true,
                    h0,
                ),
            )?;
            plot::line_panel(
                &areas[2 * i + 1],
                &panel(
                    &t,
                    d_col,
                    "pent_half_angle_h0_error_deg",
                    &format!("({}) {shell}: the pentagons' mean opening δ/2", letter(1)),
                    d_label,
                    false,
                    h0,
                ),
            )?;
        }
        Ok(())
    }
}
