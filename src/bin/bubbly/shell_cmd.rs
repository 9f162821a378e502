//! `bubbly shell`: build a discrete shell (Caspar–Klug or random), minimise it at V_c = 1, measure
//! it, and print a summary (text or JSON); optionally write VTK and Surface Evolver files.
//!
//! `--model vm` (default) is the vertex model; `--model bvm` continues from the VM minimum into the
//! bubbly vertex model (`bvm_cmd`), which is also what `bubbly bvm` runs.

use crate::bvm_cmd::{self, BvmExtras};
use bubbly::constrained::{Control, Report, SolverOptions};
use bubbly::params::{Tensions, Tissue};
use bubbly::shell::io::{Summary, write_fe, write_vtk, write_vtp};
use bubbly::shell::measure::measure;
use bubbly::shell::minimise::minimise_observed;
use bubbly::shell::t1::minimise_with_t1;
use bubbly::shell::{Shell, caspar_klug, random_shell};

/// Which discrete model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Model {
    /// Vertex model: every polygon flat-triangulated around its corners' mean.
    Vm,
    /// Bubbly vertex model: free triangulation points, refinement, curved interfaces.
    Bvm,
}

/// Arguments of `bubbly shell` (and `bubbly bvm`).
#[derive(Debug, clap::Args)]
pub struct ShellArgs {
    /// Discrete model.
    #[arg(long, value_enum, default_value_t = Model::Vm)]
    pub model: Model,
    /// Caspar–Klug indices "T1,T2" (N = 10T + 2 cells). Default 8,0 (VM) or 2,0 (BVM) unless
    /// --random is given.
    #[arg(long)]
    pub ck: Option<String>,
    /// Random shell of this many cells (RSA + spherical Voronoi) instead of a CK shell.
    #[arg(long)]
    pub random: Option<usize>,
    /// Seed of the random shell.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Γ_a = Γ_b = Γ (units of Γ_l).
    #[arg(long, default_value_t = 0.9)]
    pub gamma: f64,
    /// Apical tension (overrides --gamma for the apical side; ΔΓ = Γ_a − Γ_b).
    #[arg(long)]
    pub gamma_a: Option<f64>,
    /// Basal tension (overrides --gamma for the basal side).
    #[arg(long)]
    pub gamma_b: Option<f64>,
    /// Projected-gradient norm at which the minimisation stops (each BVM level). Default 1e-8
    /// (VM) or 1e-6 (BVM).
    #[arg(long)]
    pub tol: Option<f64>,
    /// Iteration limit (per level).
    #[arg(long, default_value_t = 100_000)]
    pub max_iter: usize,
    /// Wall-clock limit in seconds (per level).
    #[arg(long)]
    pub max_seconds: Option<f64>,
    /// Random shells: flip edges shorter than this by T1 transitions between VM minimisation
    /// rounds.
    #[arg(long, default_value_t = 0.05)]
    pub t1_length: f64,
    /// Random shells: keep the Voronoi topology (no T1 transitions).
    #[arg(long)]
    pub no_t1: bool,
    /// Skip the minimisation (measure and export the initial, volume-restored shell; VM only).
    #[arg(long)]
    pub no_minimise: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write legacy VTK PolyData here.
    #[arg(long)]
    pub vtk: Option<String>,
    /// Write a Surface Evolver datafile here (VM: centres pinned to corner means by fixed
    /// quantities; BVM: the final triangulated mesh).
    #[arg(long)]
    pub fe: Option<String>,
    /// Write VTK XML PolyData (.vtp, for ParaView) here, with cell id and neighbour number.
    #[arg(long)]
    pub vtp: Option<String>,
    /// VM: write the .fe without the centre pins (free interpolation points, a BVM start for
    /// Evolver).
    #[arg(long)]
    pub fe_unpinned: bool,
    /// Progress on stderr every this many iterations (0: none; the BVM reports each level anyway).
    #[arg(long, default_value_t = 0)]
    pub verbose: usize,
    #[command(flatten)]
    pub bvm: BvmExtras,
}

fn parse_ck(s: &str, max_cells: u32) -> Result<(u32, u32), String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        return Err(format!("--ck expects T1,T2 (e.g. 8,0), got '{s}'"));
    }
    let p = |t: &str| {
        t.parse::<u32>()
            .map_err(|_| format!("--ck expects non-negative integers, got '{s}'"))
    };
    let (a, b) = (p(parts[0])?, p(parts[1])?);
    if a == 0 && b == 0 {
        return Err("--ck 0,0 gives no shell: T1 + T2 must be >= 1".into());
    }
    if a > 1000 || b > 1000 || 10 * (a * a + a * b + b * b) + 2 > max_cells {
        return Err(format!(
            "--ck {a},{b} is too large for this model (more than {max_cells} cells)"
        ));
    }
    Ok((a, b))
}

pub fn positive(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("--{name} must be a finite number > 0, got {v}"))
    }
}

pub fn nonneg(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(format!("--{name} must be a finite number >= 0, got {v}"))
    }
}

impl ShellArgs {
    /// (Γ_a, Γ_b) after the overrides.
    pub fn tensions(&self) -> (f64, f64) {
        (
            self.gamma_a.unwrap_or(self.gamma),
            self.gamma_b.unwrap_or(self.gamma),
        )
    }

    pub fn tol(&self) -> f64 {
        self.tol.unwrap_or(match self.model {
            Model::Vm => 1e-8,
            Model::Bvm => 1e-6,
        })
    }

    /// Check the arguments both models share.
    pub fn validate(&self) -> Result<(), String> {
        let (ga, gb) = self.tensions();
        positive("gamma", self.gamma)?;
        positive("gamma-a", ga)?;
        positive("gamma-b", gb)?;
        positive("tol", self.tol())?;
        positive("t1-length", self.t1_length)?;
        if let Some(t) = self.max_seconds {
            positive("max-seconds", t)?;
        }
        if self.ck.is_some() && self.random.is_some() {
            return Err("give either --ck or --random, not both".into());
        }
        Ok(())
    }

    /// The shell named by --ck / --random, before minimisation, and its label.
    pub fn build(&self) -> Result<(Shell, String), String> {
        let (ga, gb) = self.tensions();
        let max_cells = match self.model {
            Model::Vm => 200_000,
            Model::Bvm => 20_000,
        };
        if let Some(n) = self.random {
            if !(12..=max_cells as usize).contains(&n) {
                return Err(format!("--random needs 12..={max_cells} cells, got {n}"));
            }
            Ok((
                random_shell(n, self.seed, ga, gb).map_err(|e| e.to_string())?,
                format!("random {n} seed {}", self.seed),
            ))
        } else {
            let default = match self.model {
                Model::Vm => "8,0",
                Model::Bvm => "2,0",
            };
            let (a, b) = parse_ck(self.ck.as_deref().unwrap_or(default), max_cells)?;
            Ok((
                caspar_klug(a, b, ga, gb).map_err(|e| e.to_string())?,
                format!("ck {a},{b}"),
            ))
        }
    }

    /// Minimise the VM shell (random shells with T1 transitions unless --no-t1): the VM result and
    /// the BVM's start. Returns the report and the number of T1 flips.
    pub fn relax_vm(&self, shell: &mut Shell, tol: f64) -> Result<(Report, usize), String> {
        let opts = SolverOptions {
            tol,
            max_iter: if self.no_minimise { 0 } else { self.max_iter },
            max_seconds: self.max_seconds,
            ..SolverOptions::vm()
        };
        if self.random.is_some() && !self.no_t1 && !self.no_minimise {
            minimise_with_t1(shell, &opts, self.t1_length, 100).map_err(|e| e.to_string())
        } else {
            let verbose = self.verbose;
            let rep = minimise_observed(shell, &opts, &mut |p| {
                if verbose > 0 && p.iteration % verbose == 0 {
                    eprintln!(
                        "iter {:6}  E = {:.12e}  |p| = {:.3e}  t = {:.2}s",
                        p.iteration, p.energy, p.grad_norm, p.seconds
                    );
                }
                Control::Continue
            });
            Ok((rep.map_err(|e| e.to_string())?, 0))
        }
    }
}

/// Run `bubbly shell`; errors become a one-line message and exit code 2 in main.
pub fn run(args: &ShellArgs) -> Result<(), String> {
    args.validate()?;
    match args.model {
        Model::Bvm => return bvm_cmd::run(args),
        Model::Vm => args.bvm.reject_for_vm()?,
    }
    let (ga, gb) = args.tensions();
    let (mut shell, label) = args.build()?;
    let clock = std::time::Instant::now();
    let (rep, flips) = args.relax_vm(&mut shell, args.tol())?;
    let m = measure(&shell);
    let h = Tissue::new(Tensions::new(ga, gb).map_err(|e| e.to_string())?).height;
    let mut summary = Summary::new(&label, &shell, &rep, &m, h);
    summary.t1_flips = flips;
    // All minimisation rounds (T1 included) and the measurement.
    summary.wall_seconds = clock.elapsed().as_secs_f64();
    if let Some(f) = &args.vtk {
        write_vtk(f, &shell, &m).map_err(|e| e.to_string())?;
    }
    if let Some(f) = &args.fe {
        write_fe(f, &shell, !args.fe_unpinned).map_err(|e| e.to_string())?;
    }
    if let Some(f) = &args.vtp {
        write_vtp(f, &shell).map_err(|e| e.to_string())?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?
        );
    } else {
        println!("shell            {}", summary.shell);
        println!("n_cells          {}", summary.n_cells);
        println!("gamma_a, gamma_b {}, {}  (h~ = {:.6})", ga, gb, h);
        println!("energy           {:.12}", summary.energy);
        println!("iterations       {}", summary.iterations);
        println!("t1_flips         {}", summary.t1_flips);
        println!("grad_norm        {:.3e}", summary.grad_norm);
        println!("max_volume_error {:.3e}", summary.max_volume_error);
        println!(
            "converged        {}  ({})",
            summary.converged, summary.message
        );
        println!("asphericity      {:.6e}", summary.asphericity);
        println!("wall_time        {:.3} s", summary.wall_seconds);
        println!("class  count  half_angle_deg(mean±std)  area_ratio_a/b  height");
        for c in &summary.classes {
            println!(
                "{:5}  {:5}  {:10.5} ± {:8.5}      {:10.6}  {:8.5}",
                c.neighbours,
                c.count,
                c.half_angle_deg_mean,
                c.half_angle_deg_std,
                c.area_ratio_mean,
                c.height_mean
            );
        }
    }
    if !rep.converged() {
        eprintln!("warning: {}", rep.termination);
    }
    Ok(())
}
