//! `fig`: every continuum figure of the paper from one command.
//!
//! `cargo run --release --bin fig` draws every figure into `figures/` (PNG + SVG) and writes every
//! plotted number to `data/` (CSV) first; `--list` lists the figures, `NAME...` draws some, `--quick`
//! uses coarse grids (for CI). The binary holds no physics: it calls `bubbly::continuum` and
//! `bubbly::pipeline`. The shell figures' runs can be computed elsewhere as a sweep: `--plan FILE`
//! writes them as a `bubbly sweep` plan, `--results DIR` draws from that sweep's results folder.

mod figs;
mod out;
mod plot;

use clap::Parser;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use out::R;
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Parser, Debug)]
#[command(
    name = "fig",
    about = "Draw the paper's figures, continuum and shell (PNG + SVG), and every plotted number (CSV)."
)]
struct Cli {
    /// List the figures (name, files, status) and exit.
    #[arg(long)]
    list: bool,
    /// Coarse grids, cheap enough for CI.
    #[arg(long)]
    quick: bool,
    /// Where the PNG and SVG files go.
    #[arg(long, default_value = "figures")]
    out_dir: PathBuf,
    /// Where the CSV files go (and where the optional input CSVs are read from).
    #[arg(long, default_value = "data")]
    data_dir: PathBuf,
    /// Also write half-size PNG copies into this directory (the README's embedded images,
    /// figures/readme/).
    #[arg(long, value_name = "DIR")]
    thumbs: Option<PathBuf>,
    /// Write the plan (a `bubbly sweep` plan, kind "run") of every shell run the chosen figures
    /// need to FILE, print how many, and exit without drawing.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["list", "results"])]
    plan: Option<PathBuf>,
    /// Read the shell runs from this sweep results folder (`bubbly sweep run PLAN --results DIR`
    /// of a `--plan` plan) instead of computing or caching them; a run missing there is an error.
    #[arg(long, value_name = "DIR")]
    results: Option<PathBuf>,
    /// Figures to draw, by the paper's label (e.g. fig:extrusion_core_energy, or without "fig:");
    /// default: all.
    names: Vec<String>,
}

/// What the figures get: output places and the grid resolution.
pub struct Ctx {
    pub out_dir: PathBuf,
    pub data_dir: PathBuf,
    pub quick: bool,
    pub thumbs: Option<PathBuf>,
    /// Where the shell runs are read from (`--results`); None: computed and cached.
    pub results: Option<PathBuf>,
}

impl Ctx {
    /// `full` points normally, `quick` points with --quick.
    pub fn n(&self, full: usize, quick: usize) -> usize {
        if self.quick { quick } else { full }
    }
}

/// The result of one figure.
pub enum Outcome {
    Drawn(Vec<PathBuf>),
    Skipped(String),
}

fn fail(msg: &str) -> ! {
    eprintln!("fig: error: {msg}");
    std::process::exit(2);
}

fn main() {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => match e.kind() {
            clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion => {
                print!("{e}");
                return;
            }
            _ => {
                let text = e.to_string();
                let first = text
                    .lines()
                    .next()
                    .unwrap_or("bad arguments")
                    .trim_start_matches("error: ");
                fail(&format!("{first} (see --help)"));
            }
        },
    };
    let ctx = Ctx {
        out_dir: cli.out_dir.clone(),
        data_dir: cli.data_dir.clone(),
        quick: cli.quick,
        thumbs: cli.thumbs.clone(),
        results: cli.results.clone(),
    };
    let all = figs::registry();
    if cli.list {
        for f in &all {
            let status = match (f.available)(&ctx) {
                Ok(()) => String::new(),
                Err(note) => format!("  [skipped: {note}]"),
            };
            println!(
                "{:<42} {}.{{png,svg}}, {}  {}{status}",
                f.name,
                f.stem,
                f.stem_csv(),
                f.about
            );
        }
        return;
    }
    let chosen: Vec<&figs::Figure> = if cli.names.is_empty() {
        all.iter().collect()
    } else {
        cli.names
            .iter()
            .map(|n| {
                figs::find(&all, n)
                    .unwrap_or_else(|| fail(&format!("unknown figure {n:?} (see --list)")))
            })
            .collect()
    };
    if let Some(path) = &cli.plan {
        match write_plan(&ctx, &chosen, path) {
            Ok(n) => println!("{n} shell runs -> {}", path.display()),
            Err(e) => fail(&e),
        }
        return;
    }
    if let Some(dir) = &ctx.results {
        check_results(&ctx, &chosen, dir);
    }
    if let Err(e) = run(&ctx, &chosen) {
        eprintln!("fig: error: {e}");
        std::process::exit(1);
    }
}

/// Write the sweep plan of the chosen figures' shell runs; returns how many runs it has.
fn write_plan(
    ctx: &Ctx,
    chosen: &[&figs::Figure],
    path: &std::path::Path,
) -> Result<usize, String> {
    let needed = figs::needed(ctx, chosen);
    if needed.is_empty() {
        return Err("none of the chosen figures has shell runs (see --list)".into());
    }
    let inputs: Vec<serde_json::Value> = needed
        .iter()
        .map(|(_, _, spec)| serde_json::to_value(spec).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    let plan = bubbly::sweep::Plan::listing(bubbly::sweep::Kind::Run, &inputs);
    let mut figures: Vec<&str> = needed.iter().map(|n| n.0).collect();
    figures.dedup();
    let quick = if ctx.quick { " --quick" } else { "" };
    let text = format!(
        "# The shell runs of {} ({} runs), written by `fig{quick} --plan`.\n\
         # Compute: bubbly sweep run THIS --results DIR [--jobs J] (or bubbly sweep slurm ...)\n\
         # Draw:    fig{quick} --results DIR {}\n{}",
        figures.join(", "),
        needed.len(),
        figures.join(" "),
        plan.to_toml().map_err(|e| e.to_string())?
    );
    bubbly::geom::write_atomic(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(needed.len())
}

/// Before drawing from `--results DIR`: every run the chosen figures need must be there, else one
/// line (how many are not, the first, how to compute them) and exit 1, with nothing drawn.
fn check_results(ctx: &Ctx, chosen: &[&figs::Figure], dir: &std::path::Path) {
    let needed = figs::needed(ctx, chosen);
    let absent: Vec<(String, String, &bubbly::pipeline::RunSpec)> = needed
        .iter()
        .filter_map(|(_, name, spec)| {
            figs::shells::absent(dir, spec).map(|why| (name.clone(), why, spec))
        })
        .collect();
    if let Some((name, why, spec)) = absent.first() {
        eprintln!(
            "fig: error: {} of the {} shell runs are not in {} (the first: {name}, run {} {why}); {}",
            absent.len(),
            needed.len(),
            dir.display(),
            figs::shells::run_name(spec),
            figs::shells::how_to_compute(ctx, dir)
        );
        std::process::exit(1);
    }
}

fn run(ctx: &Ctx, chosen: &[&figs::Figure]) -> R<()> {
    for d in [Some(&ctx.out_dir), Some(&ctx.data_dir), ctx.thumbs.as_ref()]
        .into_iter()
        .flatten()
    {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    let t0 = Instant::now();
    let bar = if std::io::stdout().is_terminal() {
        let b =
            ProgressBar::with_draw_target(Some(chosen.len() as u64), ProgressDrawTarget::stdout());
        b.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} figures  {elapsed}  {msg}").unwrap(),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    // Every shell run of the chosen figures first, as one pool over runs (the figures' run lists
    // are uneven: one figure holds half of them), so both cores stay busy; each run is
    // independent and cached, so the order does not change a number.
    if ctx.results.is_none() {
        let drawable: Vec<&figs::Figure> = chosen
            .iter()
            .copied()
            .filter(|f| (f.available)(ctx).is_ok())
            .collect();
        let dir = figs::shells::cache_dir(ctx);
        // Cached runs are left to the figures (a cache file that does not match its spec is
        // recomputed there, as before).
        let runs: Vec<_> = figs::needed(ctx, &drawable)
            .into_iter()
            .filter(|(_, _, s)| !bubbly::pipeline::cache_path(s, &dir).exists())
            .collect();
        if !runs.is_empty() {
            eprintln!("fig: {} shell runs to compute", runs.len());
        }
        let failed: Vec<String> = runs
            .par_iter()
            .filter_map(|(_, what, s)| figs::shells::get(ctx, what, s).err().map(|e| e.to_string()))
            .collect();
        if let Some(e) = failed.first() {
            return Err(format!("{} shell run(s) failed, first: {e}", failed.len()).into());
        }
    }
    let results: Vec<(String, R<Outcome>, f64)> = chosen
        .par_iter()
        .map(|f| {
            let t = Instant::now();
            let r = match (f.available)(ctx) {
                Err(note) => Ok(Outcome::Skipped(note)),
                Ok(()) => (f.run)(ctx),
            };
            bar.inc(1);
            bar.set_message(f.name.to_string());
            (f.name.to_string(), r, t.elapsed().as_secs_f64())
        })
        .collect();
    bar.finish_and_clear();
    let mut failed = Vec::new();
    for (name, r, secs) in &results {
        match r {
            Ok(Outcome::Drawn(files)) => {
                println!("{name:<42} {:>5.2} s  {} files", secs, files.len())
            }
            Ok(Outcome::Skipped(note)) => println!("{name:<42} skipped: {note}"),
            Err(e) => {
                println!("{name:<42} FAILED: {e}");
                failed.push(name.clone());
            }
        }
    }
    println!("total {:.2} s", t0.elapsed().as_secs_f64());
    if failed.is_empty() {
        Ok(())
    } else {
        Err(format!("{} figure(s) failed: {}", failed.len(), failed.join(", ")).into())
    }
}
