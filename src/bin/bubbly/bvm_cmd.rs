//! `bubbly bvm`: a bubbly vertex-model shell. Builds a VM shell (Caspar–Klug or random), minimises
//! it as a VM (the BVM's start, as in the paper), frees every polygon's centre (level 0), refines
//! `--refine` times relaxing each level at fixed cell volumes, and reports energies per level with
//! their Richardson extrapolation, the convergence state and the opening angles by class next to
//! the VM's. Options: interfacial bending, a lumen at V/V_VM, basal line tension, defect tensions.

use bubbly::bvm::BvmMesh;
use bubbly::bvm::io::{LevelSummary, Report, lumen_volume, write_fe, write_vtk};
use bubbly::bvm::measure::measure;
use bubbly::bvm::minimise::{MinimiseOptions, minimise, richardson};
use bubbly::shell::measure::measure as vm_measure;
use bubbly::shell::{
    MinimiseOptions as VmOptions, caspar_klug, minimise as vm_minimise, random_shell,
};

/// Arguments of `bubbly bvm`.
#[derive(Debug, clap::Args)]
pub struct BvmArgs {
    /// Caspar–Klug indices "T1,T2" (N = 10T + 2 cells). Default 2,0 unless --random is given.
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
    /// Apical tension (overrides --gamma on the apical side; ΔΓ = Γ_a − Γ_b).
    #[arg(long)]
    pub gamma_a: Option<f64>,
    /// Basal tension (overrides --gamma on the basal side).
    #[arg(long)]
    pub gamma_b: Option<f64>,
    /// Refinement levels after level 0 (each triangle into four).
    #[arg(long, default_value_t = 1)]
    pub refine: usize,
    /// Interfacial bending rigidity κ_if (H = c1 + c2).
    #[arg(long, default_value_t = 0.0)]
    pub bending: f64,
    /// Luminal volume constraint V/V_VM (a lumen body; none if not given).
    #[arg(long)]
    pub lumen_ratio: Option<f64>,
    /// Line tension τ on each basal junction edge (each edge once).
    #[arg(long, default_value_t = 0.0)]
    pub line_tension: f64,
    /// Apical and basal tension Γ^(5) of the pentagons (BVM only; the VM start keeps Γ).
    #[arg(long)]
    pub defect_gamma: Option<f64>,
    /// Basal tension Γ_b^(5) of the pentagons (overrides --defect-gamma on the basal side).
    #[arg(long)]
    pub defect_gamma_b: Option<f64>,
    /// Projected-gradient norm at which each level stops.
    #[arg(long, default_value_t = 1e-6)]
    pub tol: f64,
    /// Iteration limit per level.
    #[arg(long, default_value_t = 100_000)]
    pub max_iter: usize,
    /// Wall-clock limit per level in seconds.
    #[arg(long)]
    pub max_seconds: Option<f64>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write legacy VTK PolyData of the final mesh here.
    #[arg(long)]
    pub vtk: Option<String>,
    /// Write a Surface Evolver datafile of the final mesh here.
    #[arg(long)]
    pub fe: Option<String>,
    /// Iteration progress on stderr every this many iterations (0: per level only).
    #[arg(long, default_value_t = 0)]
    pub verbose: usize,
}

fn parse_ck(s: &str) -> Result<(u32, u32), String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        return Err(format!("--ck expects T1,T2 (e.g. 2,0), got '{s}'"));
    }
    let p = |t: &str| {
        t.parse::<u32>()
            .map_err(|_| format!("--ck expects non-negative integers, got '{s}'"))
    };
    let (a, b) = (p(parts[0])?, p(parts[1])?);
    if a == 0 && b == 0 {
        return Err("--ck 0,0 gives no shell: T1 + T2 must be >= 1".into());
    }
    if 10 * (a * a + a * b + b * b) + 2 > 20_000 {
        return Err(format!(
            "--ck {a},{b} is too large for the BVM (more than 20000 cells)"
        ));
    }
    Ok((a, b))
}

fn positive(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("--{name} must be a finite number > 0, got {v}"))
    }
}

fn nonneg(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(format!("--{name} must be a finite number >= 0, got {v}"))
    }
}

/// Run `bubbly bvm`; errors become a one-line message and exit code 2 in main.
pub fn run(args: &BvmArgs) -> Result<(), String> {
    let ga = args.gamma_a.unwrap_or(args.gamma);
    let gb = args.gamma_b.unwrap_or(args.gamma);
    positive("gamma", args.gamma)?;
    positive("gamma-a", ga)?;
    positive("gamma-b", gb)?;
    positive("tol", args.tol)?;
    nonneg("bending", args.bending)?;
    nonneg("line-tension", args.line_tension)?;
    if let Some(r) = args.lumen_ratio {
        positive("lumen-ratio", r)?;
    }
    if let Some(g) = args.defect_gamma {
        nonneg("defect-gamma", g)?;
    }
    if let Some(g) = args.defect_gamma_b {
        nonneg("defect-gamma-b", g)?;
    }
    if args.refine > 5 {
        return Err(format!(
            "--refine {} is too fine (each level has 4x the triangles); use <= 5",
            args.refine
        ));
    }
    if let Some(t) = args.max_seconds {
        positive("max-seconds", t)?;
    }
    if args.ck.is_some() && args.random.is_some() {
        return Err("give either --ck or --random, not both".into());
    }
    let clock = std::time::Instant::now();
    let (mut shell, label) = if let Some(n) = args.random {
        if !(12..=20_000).contains(&n) {
            return Err(format!("--random needs 12..=20000 cells, got {n}"));
        }
        (
            random_shell(n, args.seed, ga, gb).map_err(|e| e.to_string())?,
            format!("random {n} seed {}", args.seed),
        )
    } else {
        let (a, b) = parse_ck(args.ck.as_deref().unwrap_or("2,0"))?;
        (
            caspar_klug(a, b, ga, gb).map_err(|e| e.to_string())?,
            format!("ck {a},{b}"),
        )
    };
    eprintln!("bvm: {label}, {} cells: VM start ...", shell.n_cells());
    let vm = vm_minimise(
        &mut shell,
        &VmOptions {
            tol: 1e-8,
            max_iter: args.max_iter,
            max_seconds: args.max_seconds,
            ..Default::default()
        },
    )
    .map_err(|e| e.to_string())?;
    let vm_m = vm_measure(&shell);
    eprintln!(
        "bvm: VM E = {:.10} ({} iterations, converged = {})",
        vm.energy, vm.iterations, vm.converged
    );
    let mut mesh = BvmMesh::from_shell(&shell).map_err(|e| e.to_string())?;
    if args.defect_gamma.is_some() || args.defect_gamma_b.is_some() {
        let nb = mesh.neighbours();
        for (c, &n) in nb.iter().enumerate() {
            if n == 5 {
                let a5 = args.defect_gamma.unwrap_or(shell.gamma_a[c]);
                let b5 = args
                    .defect_gamma_b
                    .or(args.defect_gamma)
                    .unwrap_or(shell.gamma_b[c]);
                mesh.set_cell_tensions(c, a5, b5)
                    .map_err(|e| e.to_string())?;
            }
        }
    }
    if let Some(r) = args.lumen_ratio {
        mesh.add_lumen(r).map_err(|e| e.to_string())?;
    }
    mesh.set_kappa(args.bending).map_err(|e| e.to_string())?;
    mesh.set_line_tension(args.line_tension)
        .map_err(|e| e.to_string())?;
    let opts = MinimiseOptions {
        tol: args.tol,
        max_iter: args.max_iter,
        max_seconds: args.max_seconds,
        verbose_every: args.verbose,
        ..Default::default()
    };
    let mut reps = Vec::new();
    // One level at a time so each level's result shows on stderr as soon as it is there.
    for l in 0..=args.refine {
        let r = minimise(&mut mesh, &opts).map_err(|e| e.to_string())?;
        eprintln!(
            "bvm: level {l}: E = {:.10}, {} iterations, |p| = {:.2e}, max|dV| = {:.1e}, converged = {}, {:.1}s",
            r.energy, r.iterations, r.grad_norm, r.max_volume_error, r.converged, r.wall_seconds
        );
        reps.push(r);
        if l < args.refine {
            mesh.refine();
        }
    }
    let last = reps.last().expect("level 0 at least").clone();
    let energies: Vec<f64> = reps.iter().map(|r| r.energy).collect();
    let m = measure(&mesh);
    let report = Report {
        shell: label,
        n_cells: mesh.n_cells(),
        gamma_a: ga,
        gamma_b: gb,
        kappa_if: args.bending,
        line_tension: args.line_tension,
        lumen_ratio: args.lumen_ratio,
        defect_gamma: args.defect_gamma,
        vm_energy: vm.energy,
        vm_converged: vm.converged,
        level: mesh.level,
        energy: last.energy,
        parts: last.parts,
        iterations: last.iterations,
        grad_norm: last.grad_norm,
        max_volume_error: last.max_volume_error,
        converged: reps.iter().all(|r| r.converged),
        message: last.message.clone(),
        extrapolation: richardson(&energies),
        levels: reps.iter().map(LevelSummary::from).collect(),
        vm_half_angle_deg: vm_m
            .classes
            .iter()
            .map(|c| (c.neighbours, c.half_angle_deg_mean))
            .collect(),
        lumen_volume: lumen_volume(&mesh),
        measure: m,
        wall_seconds: clock.elapsed().as_secs_f64(),
    };
    if let Some(f) = &args.vtk {
        write_vtk(f, &mesh).map_err(|e| e.to_string())?;
    }
    if let Some(f) = &args.fe {
        write_fe(f, &mesh).map_err(|e| e.to_string())?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?
        );
    } else {
        let kv = |k: &str, v: String| println!("{k:<28} = {v}");
        kv("shell", report.shell.clone());
        kv("n_cells", report.n_cells.to_string());
        kv("gamma_a", ga.to_string());
        kv("gamma_b", gb.to_string());
        kv("vm_energy", format!("{:.12}", report.vm_energy));
        for l in &report.levels {
            kv(
                &format!("levels[{}].energy", l.level),
                format!("{:.12}", l.energy),
            );
            kv(
                &format!("levels[{}].iterations", l.level),
                l.iterations.to_string(),
            );
            kv(
                &format!("levels[{}].converged", l.level),
                l.converged.to_string(),
            );
        }
        kv("energy", format!("{:.12}", report.energy));
        kv("energy.surface", format!("{:.12}", report.parts.surface));
        kv("energy.line", format!("{:.12}", report.parts.line));
        kv("energy.bending", format!("{:.12}", report.parts.bending));
        if let Some(e) = report.extrapolation.extrapolated {
            kv("energy_extrapolated", format!("{e:.12}"));
            kv(
                "energy_extrapolated_error",
                format!(
                    "{:.3e}",
                    report.extrapolation.error_estimate.unwrap_or(f64::NAN)
                ),
            );
        }
        kv("grad_norm", format!("{:.3e}", report.grad_norm));
        kv(
            "max_volume_error",
            format!("{:.3e}", report.max_volume_error),
        );
        kv("converged", report.converged.to_string());
        kv("message", report.message.clone());
        if let Some(v) = report.lumen_volume {
            kv("lumen_volume", format!("{v:.10}"));
        }
        kv("asphericity", format!("{:.6e}", report.measure.asphericity));
        for c in &report.measure.classes {
            let vm_a = report
                .vm_half_angle_deg
                .iter()
                .find(|(n, _)| *n == c.neighbours)
                .map(|(_, a)| *a)
                .unwrap_or(f64::NAN);
            let n = c.neighbours;
            kv(&format!("class[{n}].count"), c.count.to_string());
            kv(
                &format!("class[{n}].half_angle_deg_bvm"),
                format!("{:.4}", c.half_angle_deg_mean),
            );
            kv(
                &format!("class[{n}].half_angle_deg_vm"),
                format!("{vm_a:.4}"),
            );
            kv(
                &format!("class[{n}].half_angle_deg_std"),
                format!("{:.4}", c.half_angle_deg_std),
            );
            kv(
                &format!("class[{n}].area_ratio_a_b"),
                format!("{:.5}", c.area_ratio_mean),
            );
        }
        kv("wall_seconds", format!("{:.2}", report.wall_seconds));
    }
    if !report.converged {
        eprintln!("warning: not every level converged: {}", report.message);
    }
    Ok(())
}
