//! `speed_vs_error`: solver time against error, from the benchmark's `data/bench_speed_error.csv`
//! (columns solver, tolerance, time_us, error), or measured here when that file is absent.

use super::finish;
use crate::out::{Cell, R, Table, read_csv};
use crate::plot::{self, Draw, LinePanel, PALETTE, Series, Style};
use crate::{Ctx, Outcome};
use plotters::coord::Shift;
use plotters::prelude::*;

const STEM: &str = "speed_vs_error";
pub const INPUT: &str = "bench_speed_error.csv";

/// Always drawable: from the benchmark's table when present, else measured here (one timing a rung).
pub fn available(_ctx: &Ctx) -> Result<(), String> {
    Ok(())
}

/// The benchmark's rows (solver, tolerance, time_us, error) as strings, or a fresh measurement.
fn rows(ctx: &Ctx) -> R<Vec<Vec<String>>> {
    let p = ctx.data_dir.join(INPUT);
    if !p.exists() {
        let reps = if ctx.quick { 1 } else { 3 };
        let m = bubbly::continuum::accuracy::speed_vs_error(reps).map_err(|e| e.to_string())?;
        return Ok(m
            .into_iter()
            .map(|r| {
                vec![
                    r.solver,
                    r.tolerance.to_string(),
                    r.time_us.to_string(),
                    r.error.to_string(),
                ]
            })
            .collect());
    }
    let (header, rows) = read_csv(&p)?;
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("{INPUT}: no column {name}"))
    };
    let idx = [
        col("solver")?,
        col("tolerance")?,
        col("time_us")?,
        col("error")?,
    ];
    Ok(rows
        .iter()
        .map(|r| {
            idx.iter()
                .map(|&i| r.get(i).cloned().unwrap_or_default())
                .collect()
        })
        .collect())
}

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let rows = rows(ctx)?;
    let (is, it, iu, ie) = (0, 1, 2, 3);
    let mut t = Table::new(
        STEM,
        &["solver", "tolerance", "time_us", "error", "plotted"],
    );
    for r in &rows {
        let num = |i: usize| {
            r.get(i)
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|x| x.is_finite())
        };
        let (tol, time, err) = (num(it), num(iu), num(ie));
        let plotted = matches!((time, err), (Some(a), Some(b)) if a > 0.0 && b > 0.0);
        t.push(vec![
            r.get(is).cloned().unwrap_or_default().into(),
            tol.into(),
            time.into(),
            err.into(),
            plotted.into(),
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

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (1100, 800)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let areas = plot::grid(
            root,
            "speed_vs_error — solver time against error (benchmark)",
            1,
            1,
        )?;
        let mut series = Vec::new();
        for (k, s) in self.t.distinct("solver").iter().enumerate() {
            let ts = self.t.filter("solver", s);
            let rows = ts
                .rows
                .iter()
                .filter(|r| r[4] == Cell::Num(1.0))
                .cloned()
                .collect();
            let ts = Table { rows, ..ts };
            let mut pts = ts.xy("time_us", "error");
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let color = PALETTE[k % PALETTE.len()];
            series.push(Series::new("", pts.clone(), color, Style::Solid));
            series.push(Series::new(
                s.clone(),
                pts,
                color,
                Style::Markers((k % 4) as u8),
            ));
        }
        let p = LinePanel {
            title: "each point: one tolerance".into(),
            x_label: "time per solve (µs)".into(),
            y_label: "relative error vs the tightest solve, |x − x_ref| / |x_ref|".into(),
            series,
            log_x: true,
            log_y: true,
            legend: Some(SeriesLabelPosition::UpperRight),
            headroom: 0.2,
            ..Default::default()
        };
        plot::line_panel(&areas[0], &p)
    }
}
