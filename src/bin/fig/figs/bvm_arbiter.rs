//! `bvm_arbiter`: the Caspar–Klug BVM shells of `examples/bvm_arbiter.rs` (its
//! `data/bvm_arbiter.csv`) as symbols on the continuum `tip` scene's local minimum against Γ:
//! the pentagon's δ/2, luminal edge a, outer area and luminal/outer area ratio. Continuum curves:
//! the default option set and the one with the smallest δ/2 RMS in `data/bvm_arbiter_rms.csv`
//! (against the flat-hexagons shells where there are any: the tip scene's own model). Symbols:
//! colour per T, shape per shell model (the CSV's `model` column; files without one are the
//! all-bubbly shells), filled at level 2 and outlined at level 1 where a shell has no level 2.

use super::finish;
use crate::out::{Cell, R, Table, read_csv};
use crate::plot::{self, Draw, LinePanel, PALETTE, Series, Style};
use crate::{Ctx, Outcome};
use bubbly::continuum::{scene::*, solve};
use bubbly::params::*;
use plotters::coord::Shift;
use plotters::prelude::*;

const STEM: &str = "fig_bvm_arbiter";
pub const INPUT: &str = "bvm_arbiter.csv";
const RMS: &str = "bvm_arbiter_rms.csv";
const QUANTITIES: [(&str, &str); 4] = [
    ("pent_half_angle_deg", "δ/2 (°)"),
    ("pent_a", "luminal edge a = √(A_luminal/ζ₅)"),
    ("pent_outer_area", "outer area"),
    ("pent_area_ratio", "luminal / outer area"),
];

pub fn available(ctx: &Ctx) -> Result<(), String> {
    if ctx.data_dir.join(INPUT).exists() {
        Ok(())
    } else {
        Err(format!(
            "needs {}/{INPUT}: cargo run --release --example bvm_arbiter",
            ctx.data_dir.display()
        ))
    }
}

/// An option set from its five columns (the options' serde names, as the example writes them).
fn parse_options(r: &[String]) -> Option<Options> {
    let keys = ["r0", "free_cap", "k_ico", "formulas", "bndry_faces"];
    let obj: serde_json::Map<String, serde_json::Value> = keys
        .iter()
        .zip(r)
        .map(|(k, v)| (k.to_string(), serde_json::Value::String(v.clone())))
        .collect();
    serde_json::from_value(serde_json::Value::Object(obj)).ok()
}

/// The option set with the smallest δ/2 RMS, if the RMS table is there.
fn best_options(ctx: &Ctx) -> R<Option<(Options, String)>> {
    let p = ctx.data_dir.join(RMS);
    if !p.exists() {
        return Ok(None);
    }
    let (header, rows) = read_csv(&p)?;
    let find = |name: &str| header.iter().position(|h| h == name);
    let col =
        find("rms_half_angle_deg").ok_or_else(|| format!("{RMS}: no column rms_half_angle_deg"))?;
    let first = find("r0").ok_or_else(|| format!("{RMS}: no column r0"))?;
    let model = find("model");
    let flat = |r: &&Vec<String>| model.is_some_and(|m| r[m] == "flat-hexagons");
    let pool: Vec<&Vec<String>> = if rows.iter().any(|r| flat(&r)) {
        rows.iter().filter(flat).collect()
    } else {
        rows.iter().collect()
    };
    let best = pool
        .into_iter()
        .filter_map(|r| Some((r.get(col)?.parse::<f64>().ok()?, r)))
        .filter(|(v, _)| v.is_finite())
        .min_by(|a, b| a.0.total_cmp(&b.0));
    Ok(best.and_then(|(_, r)| {
        let o = &r[first..first + 5];
        parse_options(o).map(|opt| (opt, o.join("/")))
    }))
}

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let (header, rows) = read_csv(&ctx.data_dir.join(INPUT))?;
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("{INPUT}: no column {name}"))
    };
    let (ct, cg, cl, cu) = (col("t")?, col("gamma")?, col("level")?, col("usable")?);
    let cm = header.iter().position(|h| h == "model");
    let model_of = |r: &[String]| cm.map_or("bubbly".to_string(), |c| r[c].clone());
    let qcols: Vec<usize> = QUANTITIES
        .iter()
        .map(|(c, _)| col(c))
        .collect::<Result<_, _>>()?;
    let mut t = Table::new(
        STEM,
        &["source", "t", "level", "gamma", "quantity", "value"],
    );
    // Level 2 of every shell; level 1 where a (model, T, Γ) has no usable level 2 (the bending
    // models' larger shells run to level 1 only: `--bending-level-1-from`); and level 0 (flat fans
    // around free centres) of the largest all-bubbly shell.
    let largest = rows
        .iter()
        .filter_map(|r| r[ct].parse::<u32>().ok())
        .max()
        .unwrap_or(0);
    let has_level_2: std::collections::HashSet<(String, String, String)> = rows
        .iter()
        .filter(|r| r[cu] == "1" && r[cl] == "2")
        .map(|r| (model_of(r), r[ct].clone(), r[cg].clone()))
        .collect();
    for r in &rows {
        let level: u32 = r[cl].parse()?;
        let t_cell: u32 = r[ct].parse()?;
        let model = model_of(r);
        let level0 = level == 0 && t_cell == largest && model == "bubbly";
        let level1 =
            level == 1 && !has_level_2.contains(&(model.clone(), r[ct].clone(), r[cg].clone()));
        if r[cu] != "1" || !(level == 2 || level1 || level0) {
            continue;
        }
        for (qi, &c) in qcols.iter().enumerate() {
            t.push(vec![
                format!("bvm {model}").into(),
                format!("({t_cell},0)").into(),
                (level as f64).into(),
                r[cg].parse::<f64>()?.into(),
                QUANTITIES[qi].0.into(),
                r[c].parse::<f64>()?.into(),
            ]);
        }
    }
    let mut sets = vec![(Options::default(), "default".to_string())];
    if let Some((o, name)) = best_options(ctx)? {
        if o != Options::default() {
            sets.push((o, format!("best δ/2 RMS: {name}")));
        }
    }
    let n = ctx.n(41, 11);
    for (o, name) in &sets {
        for i in 0..n {
            let g = 0.4 + 1.0 * i as f64 / (n - 1) as f64;
            let mut sp = SceneSpec::new(SceneKind::Tip, 5, g).map_err(|e| e.to_string())?;
            sp.options = *o;
            let Ok(scene) = Scene::new(sp) else { continue };
            let Ok(s) = solve::summarise(&scene, &scene) else {
                continue;
            };
            let lm = s.local_min;
            if !lm.converged {
                continue;
            }
            let Ok(ev) = scene.evaluate(lm.half_angle, lm.a) else {
                continue;
            };
            let vals = [
                lm.half_angle.to_degrees(),
                lm.a,
                s.local_min_outer_area,
                ev.core.area_a / ev.core.area_b,
            ];
            for (qi, v) in vals.into_iter().enumerate() {
                t.push(vec![
                    format!("continuum {name}").into(),
                    "".into(),
                    None.into(),
                    g.into(),
                    QUANTITIES[qi].0.into(),
                    v.into(),
                ]);
            }
        }
    }
    let fig = Fig { t };
    finish(ctx, STEM, &[&fig.t], &fig)
}

struct Fig {
    t: Table,
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (1400, 1000)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let areas = plot::grid(
            root,
            "bvm_arbiter — CK (T,0) pentagons by shell model (converged; filled level 2, outlined level 1) vs the tip minimum",
            2,
            2,
        )?;
        for (qi, (q, label)) in QUANTITIES.iter().enumerate() {
            // One legend, on panel (b), whose values leave its upper half empty; the other panels
            // keep their data range.
            let legend = qi == 1;
            let lbl = |s: String| if legend { s } else { String::new() };
            let tq = self.t.filter("quantity", q);
            let mut series = Vec::new();
            let sources = tq.distinct("source");
            for (k, src) in sources.iter().filter(|s| !s.starts_with("bvm")).enumerate() {
                let mut pts = tq.filter("source", src).xy("gamma", "value");
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let style = if k == 0 { Style::Solid } else { Style::Dashed };
                series.push(Series::new(lbl(src.clone()), pts, RGBColor(0, 0, 0), style));
            }
            let models: Vec<String> = sources
                .iter()
                .filter(|s| s.starts_with("bvm"))
                .cloned()
                .collect();
            let all_t = tq.distinct("t");
            for (mi, src) in models.iter().enumerate() {
                let bvm = tq.filter("source", src);
                for tt in bvm.distinct("t").iter() {
                    let k = all_t.iter().position(|x| x == tt).unwrap_or(0);
                    let bt = bvm.filter("t", tt);
                    for level in [2.0, 1.0, 0.0] {
                        let rows = bt
                            .rows
                            .iter()
                            .filter(|r| r[2] == Cell::Num(level))
                            .cloned()
                            .collect::<Vec<_>>();
                        if rows.is_empty() {
                            continue;
                        }
                        let pts = Table { rows, ..bt.clone() }.xy("gamma", "value");
                        let style = if level == 2.0 {
                            Style::Markers((mi % 4) as u8)
                        } else if level == 1.0 {
                            Style::Outline((mi % 4) as u8)
                        } else {
                            Style::Open
                        };
                        let name = src.trim_start_matches("bvm ");
                        series.push(Series::new(
                            lbl(format!("{name} {tt}, level {level}")),
                            pts,
                            PALETTE[k % PALETTE.len()],
                            style,
                        ));
                    }
                }
            }
            let p = LinePanel {
                title: format!("({}) pentagon {label}", (b'a' + qi as u8) as char),
                x_label: "Γ".into(),
                y_label: label.to_string(),
                series,
                legend: Some(SeriesLabelPosition::UpperRight),
                headroom: if legend { 1.6 } else { 0.05 },
                ..Default::default()
            };
            plot::line_panel(&areas[qi], &p)?;
        }
        Ok(())
    }
}
