//! `bubbly shell`: build a discrete VM shell (Caspar–Klug or random), minimise it at V_c = 1, measure
//! it, and print a summary (text or JSON); optionally write VTK and Surface Evolver files.

use bubbly::params::{Tensions, Tissue};
use bubbly::shell::io::{Summary, write_fe, write_vtk};
use bubbly::shell::measure::measure;
use bubbly::shell::t1::minimise_with_t1;
use bubbly::shell::{MinimiseOptions, caspar_klug, minimise, random_shell};

/// Arguments of `bubbly shell`.
#[derive(Debug, clap::Args)]
pub struct ShellArgs {
    /// Caspar–Klug indices "T1,T2" (N = 10T + 2 cells). Default 8,0 unless --random is given.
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
    /// Apical tension (overrides --gamma for the apical side).
    #[arg(long)]
    pub gamma_a: Option<f64>,
    /// Basal tension (overrides --gamma for the basal side).
    #[arg(long)]
    pub gamma_b: Option<f64>,
    /// Projected-gradient norm at which the minimisation stops.
    #[arg(long, default_value_t = 1e-8)]
    pub tol: f64,
    /// Iteration limit.
    #[arg(long, default_value_t = 100_000)]
    pub max_iter: usize,
    /// Wall-clock limit in seconds.
    #[arg(long)]
    pub max_seconds: Option<f64>,
    /// Random shells: flip edges shorter than this by T1 transitions between minimisation rounds.
    #[arg(long, default_value_t = 0.05)]
    pub t1_length: f64,
    /// Random shells: keep the Voronoi topology (no T1 transitions).
    #[arg(long)]
    pub no_t1: bool,
    /// Skip the minimisation (measure and export the initial, volume-restored shell).
    #[arg(long)]
    pub no_minimise: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write legacy VTK PolyData here.
    #[arg(long)]
    pub vtk: Option<String>,
    /// Write a Surface Evolver datafile here (centres pinned to corner means by fixed quantities).
    #[arg(long)]
    pub fe: Option<String>,
    /// Write the .fe without the centre pins: free interpolation points, a BVM start for Evolver.
    #[arg(long)]
    pub fe_unpinned: bool,
    /// Progress on stderr every this many iterations (0: none).
    #[arg(long, default_value_t = 0)]
    pub verbose: usize,
}

fn parse_ck(s: &str) -> Result<(u32, u32), String> {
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
    if 10 * (a * a + a * b + b * b) + 2 > 200_000 {
        return Err(format!(
            "--ck {a},{b} is too large (more than 200000 cells)"
        ));
    }
    Ok((a, b))
}

/// Run `bubbly shell`; errors become a one-line message and exit code 2 in main.
pub fn run(args: &ShellArgs) -> Result<(), String> {
    let ga = args.gamma_a.unwrap_or(args.gamma);
    let gb = args.gamma_b.unwrap_or(args.gamma);
    for (name, v) in [("gamma", args.gamma), ("gamma-a", ga), ("gamma-b", gb)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("--{name} must be a finite tension > 0, got {v}"));
        }
    }
    if !(args.tol.is_finite() && args.tol > 0.0) {
        return Err(format!(
            "--tol must be a finite number > 0, got {}",
            args.tol
        ));
    }
    if args.ck.is_some() && args.random.is_some() {
        return Err("give either --ck or --random, not both".into());
    }
    let (mut shell, label) = if let Some(n) = args.random {
        if n < 12 {
            return Err(format!("--random needs at least 12 cells, got {n}"));
        }
        (
            random_shell(n, args.seed, ga, gb).map_err(|e| e.to_string())?,
            format!("random {n} seed {}", args.seed),
        )
    } else {
        let (a, b) = parse_ck(args.ck.as_deref().unwrap_or("8,0"))?;
        (
            caspar_klug(a, b, ga, gb).map_err(|e| e.to_string())?,
            format!("ck {a},{b}"),
        )
    };
    let opts = MinimiseOptions {
        tol: args.tol,
        max_iter: if args.no_minimise { 0 } else { args.max_iter },
        max_seconds: args.max_seconds,
        verbose_every: args.verbose,
        ..Default::default()
    };
    let clock = std::time::Instant::now();
    if !(args.t1_length.is_finite() && args.t1_length > 0.0) {
        return Err(format!(
            "--t1-length must be a finite length > 0, got {}",
            args.t1_length
        ));
    }
    let (rep, flips) = if args.random.is_some() && !args.no_t1 && !args.no_minimise {
        minimise_with_t1(&mut shell, &opts, args.t1_length, 100).map_err(|e| e.to_string())?
    } else {
        (minimise(&mut shell, &opts).map_err(|e| e.to_string())?, 0)
    };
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
    if !rep.converged {
        eprintln!("warning: {}", rep.message);
    }
    Ok(())
}
