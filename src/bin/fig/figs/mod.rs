//! The figures, one module each, named by the paper's labels.

use crate::out::{R, Table};
use crate::plot::{Draw, render};
use crate::{Ctx, Outcome};
use bubbly::pipeline::RunSpec;

mod bvm_arbiter;
mod comparison;
mod core_energy;
mod critical;
mod critical_bvm;
mod errata;
mod extrusion_bvm;
mod ico;
mod landscapes;
mod linetension;
mod modulation;
mod pentagonal;
pub mod shells;
mod si_linetension;
mod speed;
mod speed_shell;

pub struct Figure {
    /// The paper's label (or our own name for figures the paper has not).
    pub name: &'static str,
    /// File stem in figures/ and data/.
    pub stem: &'static str,
    pub about: &'static str,
    pub run: fn(&Ctx) -> R<Outcome>,
    /// Ok, or why the figure is skipped (a missing input file).
    pub available: fn(&Ctx) -> Result<(), String>,
    /// A shell figure's runs (named), without running them: what `run` runs, for `fig --plan`
    /// and the check of a `--results` folder.
    pub runs: Option<fn(&Ctx) -> shells::Runs>,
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
            runs: None,
        },
        Figure {
            name: "fig:energy_landscapes_extrusion",
            stem: "fig_energy_landscapes_extrusion",
            about: "tip ΔE landscapes (a–c) and the minimum/extruded states vs Γ (d–f)",
            run: landscapes::run,
            available: always,
            runs: None,
        },
        Figure {
            name: "fig:critical_tension_defect",
            stem: "fig_critical_tension_defect",
            about: "screened ΔE vs Γ_defect (b), critical Γ_defect vs R_bg/h̃ (f), n = 5 minus n = 6 (g)",
            run: critical::run,
            available: always,
            runs: None,
        },
        Figure {
            name: "fig:energy_landscapes_linetension",
            stem: "fig_energy_landscapes_linetension",
            about: "screened pentagon ΔE landscapes for several apical line tensions τ",
            run: linetension::run,
            available: always,
            runs: None,
        },
        Figure {
            name: "fig:extrusion_comparison_mean_field_VM",
            stem: "fig_extrusion_comparison_mean_field_VM",
            about: "tip-vm energy vs δ/2 (b); δ/2 and area ratio vs Γ, defect vs spherical-cap model (c)",
            run: comparison::run,
            available: always,
            runs: None,
        },
        Figure {
            name: "fig:fig_shells_pentagonal_collapse",
            stem: "fig_shells_pentagonal_collapse",
            about: "random 400-cell shell, VM vs BVM: renders (b), angles by class (c), class means vs Γ (d)",
            run: pentagonal::run,
            available: always,
            runs: Some(pentagonal::runs),
        },
        Figure {
            name: "fig:fig_ico_shells_bubbly",
            stem: "fig_ico_shells_bubbly",
            about: "CK shells VM vs BVM: (8,0) renders (a, b), asphericity vs γ_FvK (c), (2,0) luminal/outer area vs Γ (d)",
            run: ico::run,
            available: always,
            runs: Some(ico::runs),
        },
        Figure {
            name: "fig:modulation_pressure_rigidity",
            stem: "fig_modulation_pressure_rigidity",
            about: "BVM opening angles vs N, ΔΓ, V/V_VM, κ_if, Γ^(5), Γ_b^(5) (b–g)",
            run: modulation::run,
            available: always,
            runs: Some(modulation::runs),
        },
        Figure {
            name: "fig:si_stabilization_linetension",
            stem: "fig_si_stabilization_linetension",
            about: "BVM opening angles vs basal line tension τ (a), the shell at τ = 0.05 (b)",
            run: si_linetension::run,
            available: always,
            runs: Some(si_linetension::runs),
        },
        Figure {
            name: "fig:energy_landscapes_extrusion_bvm",
            stem: "fig_energy_landscapes_extrusion_bvm",
            about: "BVM panels g–i of fig:energy_landscapes_extrusion: (12,0), κ_if = 5, sections, δ/2 and outer area vs Γ",
            run: extrusion_bvm::run,
            available: always,
            runs: Some(extrusion_bvm::runs),
        },
        Figure {
            name: "fig:critical_tension_defect_bvm",
            stem: "fig_critical_tension_defect_bvm",
            about: "BVM panels c–e of fig:critical_tension_defect: shells and a section at several Γ^(5)_defect, outer area",
            run: critical_bvm::run,
            available: always,
            runs: Some(critical_bvm::runs),
        },
        Figure {
            name: "bvm_arbiter",
            stem: "fig_bvm_arbiter",
            about: "CK BVM shells (levels 0–2) against the tip scene's local minimum vs Γ, from data/bvm_arbiter.csv",
            run: bvm_arbiter::run,
            available: bvm_arbiter::available,
            runs: None,
        },
        Figure {
            name: "speed_vs_error",
            stem: "speed_vs_error",
            about: "solver time against error, from the benchmark's data/bench_speed_error.csv",
            run: speed::run,
            available: speed::available,
            runs: None,
        },
        Figure {
            name: "shell_speed_vs_error",
            stem: "shell_speed_vs_error",
            about: "BVM shells: time against error (energy, pentagon δ/2 vs h → 0), bubbly and Surface Evolver from the same start, from data/bench_bvm_speed_error.csv",
            run: speed_shell::run,
            available: speed_shell::available,
            runs: None,
        },
        Figure {
            name: "errata",
            stem: "errata",
            about: "printed vs corrected formulas of the paper and what they change",
            run: errata::run,
            available: always,
            runs: None,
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

/// Every shell run the chosen figures need, once each (by key; the first figure and name that
/// needs a run keeps it), in the figures' order: (figure, name, spec).
pub fn needed(ctx: &Ctx, chosen: &[&Figure]) -> Vec<(&'static str, String, RunSpec)> {
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    for f in chosen {
        for (name, spec) in f.runs.map_or_else(Vec::new, |runs| runs(ctx)) {
            if seen.insert(spec.key()) {
                out.push((f.name, name, spec));
            }
        }
    }
    out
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
