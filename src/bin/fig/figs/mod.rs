//! The figures, one module each, named by the paper's labels.

use crate::out::{R, Table};
use crate::plot::{Draw, render};
use crate::{Ctx, Outcome};

mod comparison;
mod core_energy;
mod critical;
mod errata;
mod landscapes;
mod linetension;
mod speed;

pub struct Figure {
    /// The paper's label (or our own name for figures the paper has not).
    pub name: &'static str,
    /// File stem in figures/ and data/.
    pub stem: &'static str,
    pub about: &'static str,
    pub run: fn(&Ctx) -> R<Outcome>,
    /// Ok, or why the figure is skipped (a missing input file).
    pub available: fn(&Ctx) -> Result<(), String>,
}

impl Figure {
    pub fn stem_csv(&self) -> String {
        format!("{}*.csv", self.stem)
    }
}

fn always(_: &Ctx) -> Result<(), String> {
    Ok(())
}

pub fn registry() -> Vec<Figure> {
    vec![
        Figure {
            name: "fig:extrusion_core_energy",
            stem: "fig_extrusion_core_energy",
            about: "E_core vs a at fixed δ/2, vertex and minimum lines (Γ = 0.65, 1.0)",
            run: core_energy::run,
            available: always,
        },
        Figure {
            name: "fig:energy_landscapes_extrusion",
            stem: "fig_energy_landscapes_extrusion",
            about: "tip ΔE landscapes (a–c) and the minimum/extruded states vs Γ (d–f)",
            run: landscapes::run,
            available: always,
        },
        Figure {
            name: "fig:critical_tension_defect",
            stem: "fig_critical_tension_defect",
            about: "screened ΔE vs Γ_defect (b), critical Γ_defect vs R_bg/h̃ (f), n = 5 minus n = 6 (g)",
            run: critical::run,
            available: always,
        },
        Figure {
            name: "fig:energy_landscapes_linetension",
            stem: "fig_energy_landscapes_linetension",
            about: "screened pentagon ΔE landscapes for several apical line tensions τ",
            run: linetension::run,
            available: always,
        },
        Figure {
            name: "fig:extrusion_comparison_mean_field_VM",
            stem: "fig_extrusion_comparison_mean_field_VM",
            about: "tip-vm energy vs δ/2 (b); δ/2 and area ratio vs Γ, defect vs spherical-cap model (c)",
            run: comparison::run,
            available: always,
        },
        Figure {
            name: "speed_vs_error",
            stem: "speed_vs_error",
            about: "solver time against error, from the benchmark's data/bench_speed_error.csv",
            run: speed::run,
            available: speed::available,
        },
        Figure {
            name: "errata",
            stem: "errata",
            about: "printed vs corrected formulas of the paper and what they change",
            run: errata::run,
            available: always,
        },
    ]
}

/// Find a figure by its label, with or without "fig:", or by its file stem.
pub fn find<'a>(all: &'a [Figure], name: &str) -> Option<&'a Figure> {
    let bare = |s: &str| {
        s.trim_start_matches("fig:")
            .trim_start_matches("fig_")
            .to_ascii_lowercase()
    };
    all.iter()
        .find(|f| f.name == name || f.stem == name || bare(f.name) == bare(name))
}

/// Write every table (data first), then draw the figure from them.
pub fn finish(ctx: &Ctx, stem: &str, tables: &[&Table], fig: &impl Draw) -> R<Outcome> {
    let mut files = Vec::new();
    for t in tables {
        files.push(t.write(&ctx.data_dir)?);
    }
    files.extend(render(fig, &ctx.out_dir, stem, ctx.thumbs.as_deref())?);
    Ok(Outcome::Drawn(files))
}

pub fn deg(x: f64) -> f64 {
    x.to_degrees()
}

/// n evenly spaced points on [lo, hi].
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![lo];
    }
    // Interior points rounded to 12 decimals (Γ = 0.6 is written 0.6, not 0.6000000000000001);
    // the end points are exact (they may be a bound such as a_max).
    (0..n)
        .map(|i| match i {
            0 => lo,
            i if i == n - 1 => hi,
            _ => (((lo + (hi - lo) * i as f64 / (n - 1) as f64) * 1e12).round() / 1e12)
                .clamp(lo.min(hi), hi.max(lo)),
        })
        .collect()
}

/// n log-spaced points on [lo, hi].
pub fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let mut v: Vec<f64> = linspace(lo.ln(), hi.ln(), n)
        .into_iter()
        .map(|x| (x.exp() * 1e12).round() / 1e12)
        .collect();
    // Interior points rounded to 12 decimals; the end points exact.
    if let Some(f) = v.first_mut() {
        *f = lo;
    }
    if let Some(l) = v.last_mut() {
        *l = hi;
    }
    v
}
