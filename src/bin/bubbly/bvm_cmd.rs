//! `bubbly shell --model bvm` (alias `bubbly bvm`): a bubbly vertex-model shell. Builds a VM shell
//! (Caspar–Klug or random, random shells with T1 transitions), minimises it as a VM (the BVM's
//! start, as in the paper), frees every polygon's centre (level 0), refines `--refine` times
//! relaxing each level at fixed cell volumes, and reports energies per level with their Richardson
//! extrapolation, the convergence state and the opening angles by class next to the VM's. SolverOptions:
//! interfacial bending, a lumen at V/V_VM, basal line tension, defect tensions.
//!
//! Levels ≥ 2 use `--tangential average` by default (tangential vertex averaging alternated with
//! normal-motion Newton solves, `bubbly::bvm::regularise`): the free-vertex problem has no smooth
//! minimum there.
//!
//! With `--checkpoint FILE` the run saves its state (atomically: temporary file, then rename) after
//! the VM start and after every level; `--resume` continues from that file: finished levels are not
//! redone, the current level restarts from its saved positions. The file records the inputs and a
//! resume with different inputs is refused.

use crate::shell_cmd::{ShellArgs, nonneg, positive};
use bubbly::bvm::BvmMesh;
use bubbly::bvm::collapse::{CollapseOptions, minimise_with_collapses};
use bubbly::bvm::energy::EnergyParts;
use bubbly::bvm::io::{LevelSummary, Report, lumen_volume, write_fe, write_vtk, write_vtp};
use bubbly::bvm::measure::measure;
use bubbly::bvm::minimise::{BvmReport, Method, minimise_observed, richardson};
use bubbly::bvm::regularise::{RegulariseOptions, minimise_regularised};
use bubbly::constrained::{Control, Progress, SolverOptions};
use bubbly::shell::measure::measure as vm_measure;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The BVM minimisers (`bubbly::bvm::minimise::Method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Projected L-BFGS.
    Lbfgs,
    /// Projected Newton (sparse KKT, Levenberg–Marquardt shift).
    Newton,
    /// L-BFGS, then Newton once the projected gradient is small.
    Auto,
    /// Newton, falling back to L-BFGS.
    NewtonOrLbfgs,
}

impl MethodArg {
    fn method(self) -> Method {
        match self {
            MethodArg::Lbfgs => Method::Lbfgs,
            MethodArg::Newton => Method::Newton,
            MethodArg::Auto => Method::Auto,
            MethodArg::NewtonOrLbfgs => Method::NewtonOrLbfgs,
        }
    }
}

/// How the vertices inside interfaces and along junction lines are placed at levels ≥ 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TangentialArg {
    /// Tangential vertex averaging alternated with normal-motion Newton solves
    /// (`bubbly::bvm::regularise`): a converged, well-posed minimum.
    Average,
    /// Every vertex free, as at levels 0–1: no smooth minimum at level ≥ 2 (triangles slide toward
    /// zero area), so runs stop on their limits on the energy plateau Surface Evolver's CG reaches.
    Free,
}

/// The BVM-only arguments of `bubbly shell --model bvm`.
#[derive(Debug, Clone, clap::Args)]
pub struct BvmExtras {
    /// BVM: refinement levels after level 0 (each triangle into four) [default: 1].
    #[arg(long)]
    pub refine: Option<usize>,
    /// BVM: interfacial bending rigidity κ_if (H = c1 + c2) [default: 0].
    #[arg(long)]
    pub bending: Option<f64>,
    /// BVM: luminal volume constraint V/V_VM (a lumen body; none if not given).
    #[arg(long)]
    pub lumen_ratio: Option<f64>,
    /// BVM: line tension τ on each basal junction edge (each edge once) [default: 0].
    #[arg(long)]
    pub line_tension: Option<f64>,
    /// BVM: apical and basal tension Γ^(5) of the pentagons (the VM start keeps Γ).
    #[arg(long)]
    pub defect_gamma: Option<f64>,
    /// BVM: basal tension Γ_b^(5) of the pentagons (overrides --defect-gamma on the basal side).
    #[arg(long)]
    pub defect_gamma_b: Option<f64>,
    /// BVM: minimiser [default: newton-or-lbfgs: Newton, falling back to L-BFGS from the start when
    /// it does not converge in 100 steps].
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// BVM: contract junction edges and faces that vanish and resolve folded triangles, then
    /// minimise again (`bubbly::bvm::collapse`; at levels >= 2 between the averaging rounds; no
    /// checkpoints inside a level).
    #[arg(long)]
    pub collapses: bool,
    /// BVM: vertex placement at levels >= 2 [default: average].
    #[arg(long, value_enum)]
    pub tangential: Option<TangentialArg>,
    /// BVM: save the run's state to this file after the VM start and every level.
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// BVM: continue from the --checkpoint file (it must exist and match the inputs).
    #[arg(long)]
    pub resume: bool,
    /// BVM: also save during a level, at most every this many seconds (0: after every step).
    #[arg(long, default_value_t = 30.0)]
    pub checkpoint_every: f64,
    /// Test hook: exit with code 3 right after the K-th checkpoint is written, as if killed.
    #[arg(long, hide = true)]
    pub halt_after_checkpoints: Option<usize>,
}

impl BvmExtras {
    /// `--model vm` takes none of these.
    pub fn reject_for_vm(&self) -> Result<(), String> {
        let given = [
            ("refine", self.refine.is_some()),
            ("bending", self.bending.is_some()),
            ("lumen-ratio", self.lumen_ratio.is_some()),
            ("line-tension", self.line_tension.is_some()),
            ("defect-gamma", self.defect_gamma.is_some()),
            ("defect-gamma-b", self.defect_gamma_b.is_some()),
            ("method", self.method.is_some()),
            ("tangential", self.tangential.is_some()),
            ("collapses", self.collapses),
            ("checkpoint", self.checkpoint.is_some()),
            ("resume", self.resume),
        ];
        match given.iter().find(|(_, g)| *g) {
            Some((name, _)) => Err(format!("--{name} needs --model bvm")),
            None => Ok(()),
        }
    }

    fn refine(&self) -> usize {
        self.refine.unwrap_or(1)
    }

    fn tangential(&self) -> TangentialArg {
        self.tangential.unwrap_or(TangentialArg::Average)
    }

    fn validate(&self) -> Result<(), String> {
        nonneg("bending", self.bending.unwrap_or(0.0))?;
        nonneg("line-tension", self.line_tension.unwrap_or(0.0))?;
        if let Some(r) = self.lumen_ratio {
            positive("lumen-ratio", r)?;
        }
        if let Some(g) = self.defect_gamma {
            nonneg("defect-gamma", g)?;
        }
        if let Some(g) = self.defect_gamma_b {
            nonneg("defect-gamma-b", g)?;
        }
        if self.refine() > 5 {
            return Err(format!(
                "--refine {} is too fine (each level has 4x the triangles); use <= 5",
                self.refine()
            ));
        }
        nonneg("checkpoint-every", self.checkpoint_every)?;
        if self.resume && self.checkpoint.is_none() {
            return Err("--resume needs --checkpoint FILE".into());
        }
        Ok(())
    }
}

/// Everything that determines a run's result: a checkpoint is only resumed with the same inputs.
fn inputs(args: &ShellArgs) -> Value {
    let (ga, gb) = args.tensions();
    let b = &args.bvm;
    serde_json::json!({
        "ck": args.ck, "random": args.random, "seed": args.seed,
        "gamma_a": ga, "gamma_b": gb, "tol": args.tol(), "max_iter": args.max_iter,
        "t1_length": args.t1_length, "no_t1": args.no_t1,
        "refine": b.refine(), "bending": b.bending.unwrap_or(0.0),
        "lumen_ratio": b.lumen_ratio, "line_tension": b.line_tension.unwrap_or(0.0),
        "defect_gamma": b.defect_gamma, "defect_gamma_b": b.defect_gamma_b,
        "method": b.method.map(|m| format!("{m:?}")),
        "tangential": format!("{:?}", b.tangential()),
        "collapses": b.collapses,
    })
}

const FORMAT: &str = "bubbly-bvm-checkpoint-2";

/// The state of a run between stages.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Checkpoint {
    format: String,
    inputs: Value,
    label: String,
    vm_energy: f64,
    vm_converged: bool,
    vm_t1_flips: usize,
    vm_half_angle_deg: Vec<(usize, f64)>,
    /// Finished levels 0..levels.len().
    levels: Vec<LevelSummary>,
    /// Energy terms of the last finished level.
    parts: EnergyParts,
    /// The mesh at level `levels.len()` (not yet minimised there), or the last level's minimum
    /// when every level is done.
    mesh: BvmMesh,
    /// Iterations already spent on the current (unfinished) level's mesh.
    level_iterations: usize,
    /// Wall time spent before this checkpoint.
    seconds: f64,
}

/// Writes checkpoints and counts them (for the test hook).
struct Saver<'a> {
    path: Option<&'a Path>,
    written: usize,
    halt_after: Option<usize>,
}

impl Saver<'_> {
    fn save(&mut self, ck: &Checkpoint) -> Result<(), String> {
        let Some(path) = self.path else {
            return Ok(());
        };
        save(path, ck)?;
        self.written += 1;
        if self.halt_after == Some(self.written) {
            eprintln!(
                "bvm: halted after checkpoint {} (--halt-after-checkpoints)",
                self.written
            );
            std::process::exit(3);
        }
        Ok(())
    }
}

fn save(path: &Path, ck: &Checkpoint) -> Result<(), String> {
    let text = serde_json::to_string(ck).map_err(|e| e.to_string())?;
    bubbly::geom::write_atomic(path, text).map_err(|e| e.to_string())
}

fn load(path: &Path, want: &Value) -> Result<Checkpoint, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let ck: Checkpoint = serde_json::from_str(&text)
        .map_err(|e| format!("{}: not a bubbly checkpoint ({e})", path.display()))?;
    if ck.format != FORMAT {
        return Err(format!(
            "{}: checkpoint format '{}', expected '{FORMAT}'",
            path.display(),
            ck.format
        ));
    }
    if &ck.inputs != want {
        return Err(format!(
            "{}: checkpoint was written for other inputs ({}); rerun with those or drop --resume",
            path.display(),
            ck.inputs
        ));
    }
    let nb = ck.mesh.bodies.len();
    if ck.mesh.x.len() != 3 * ck.mesh.n_vertices()
        || ck.mesh.x.iter().any(|v| !v.is_finite())
        || ck
            .mesh
            .facets
            .iter()
            .any(|f| f.v.iter().any(|&v| v >= ck.mesh.n_vertices()))
        || ck
            .mesh
            .polygons
            .iter()
            .any(|p| p.bodies.iter().flatten().any(|&b| b >= nb))
        || ck.levels.len() > ck.mesh.level + 1
    {
        return Err(format!(
            "{}: checkpoint mesh is inconsistent",
            path.display()
        ));
    }
    Ok(ck)
}

/// The VM start and the level-0 BVM mesh with the options applied.
fn start(args: &ShellArgs, inputs: Value) -> Result<Checkpoint, String> {
    let b = &args.bvm;
    let (mut shell, label) = args.build()?;
    eprintln!("bvm: {label}, {} cells: VM start ...", shell.n_cells());
    let (vm, flips) = args.relax_vm(&mut shell, 1e-8)?;
    let vm_m = vm_measure(&shell);
    eprintln!(
        "bvm: VM E = {:.10} ({} iterations, {flips} T1 flips, converged = {})",
        vm.energy,
        vm.iterations,
        vm.converged()
    );
    let mut mesh = BvmMesh::from_shell(&shell).map_err(|e| e.to_string())?;
    if b.defect_gamma.is_some() || b.defect_gamma_b.is_some() {
        let nb = mesh.neighbours();
        for (c, &n) in nb.iter().enumerate() {
            if n == 5 {
                let a5 = b.defect_gamma.unwrap_or(shell.gamma_a[c]);
                let b5 = b
                    .defect_gamma_b
                    .or(b.defect_gamma)
                    .unwrap_or(shell.gamma_b[c]);
                mesh.set_cell_tensions(c, a5, b5)
                    .map_err(|e| e.to_string())?;
            }
        }
    }
    if let Some(r) = b.lumen_ratio {
        mesh.add_lumen(r).map_err(|e| e.to_string())?;
    }
    mesh.set_kappa(b.bending.unwrap_or(0.0))
        .map_err(|e| e.to_string())?;
    mesh.set_line_tension(b.line_tension.unwrap_or(0.0))
        .map_err(|e| e.to_string())?;
    Ok(Checkpoint {
        format: FORMAT.into(),
        inputs,
        label,
        vm_energy: vm.energy,
        vm_converged: vm.converged(),
        vm_t1_flips: flips,
        vm_half_angle_deg: vm_m
            .classes
            .iter()
            .map(|c| (c.neighbours, c.half_angle_deg_mean))
            .collect(),
        levels: Vec::new(),
        parts: EnergyParts::default(),
        mesh,
        level_iterations: 0,
        seconds: 0.0,
    })
}

/// A spinner with the current level and iteration on stderr, if stderr is a terminal.
fn progress_bar() -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new_spinner();
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    Some(bar)
}

/// Run the BVM; errors become a one-line message and exit code 2 in main.
pub fn run(args: &ShellArgs) -> Result<(), String> {
    let b = &args.bvm;
    b.validate()?;
    if args.no_minimise || args.fe_unpinned {
        return Err("--no-minimise and --fe-unpinned are VM options (--model vm)".into());
    }
    let refine = b.refine();
    let clock = std::time::Instant::now();
    let want = inputs(args);
    let mut saver = Saver {
        path: b.checkpoint.as_deref(),
        written: 0,
        halt_after: b.halt_after_checkpoints,
    };
    let mut ck = match (&b.checkpoint, b.resume) {
        (Some(path), true) => {
            let ck = load(path, &want)?;
            eprintln!(
                "bvm: resuming from {} ({} of {} levels done)",
                path.display(),
                ck.levels.len(),
                refine + 1
            );
            ck
        }
        _ => {
            let ck = start(args, want)?;
            saver.save(&ck)?;
            ck
        }
    };
    let before = ck.seconds;
    let opts = SolverOptions {
        tol: args.tol(),
        max_iter: args.max_iter,
        max_seconds: args.max_seconds,
        ..SolverOptions::bvm()
    };
    let opts = match b.method {
        Some(m) => SolverOptions {
            method: m.method(),
            ..opts
        },
        None => opts,
    };
    // One level at a time so each level's result shows on stderr and is saved as soon as it is
    // there; within a level the observer saves the current positions every --checkpoint-every s.
    let bar = progress_bar();
    while ck.levels.len() <= refine {
        let l = ck.levels.len();
        if ck.mesh.level < l {
            ck.mesh.refine();
            ck.level_iterations = 0;
        }
        let mut mesh = ck.mesh.clone();
        let done_before = ck.level_iterations;
        let mut last_save = std::time::Instant::now();
        let mut failed: Option<String> = None;
        let mut observer = |p: &Progress<'_>| {
            if let Some(bar) = &bar {
                bar.set_message(format!(
                    "level {l}/{refine}: iteration {}, E = {:.10}, |p| = {:.2e}",
                    done_before + p.iteration,
                    p.energy,
                    p.grad_norm
                ));
            }
            if saver.path.is_some() && last_save.elapsed().as_secs_f64() >= b.checkpoint_every {
                ck.mesh.x.copy_from_slice(&p.state.x);
                ck.level_iterations = done_before + p.iteration;
                ck.seconds = before + clock.elapsed().as_secs_f64();
                if let Err(e) = saver.save(&ck) {
                    failed = Some(e);
                    return Control::Stop;
                }
                last_save = std::time::Instant::now();
            }
            Control::Continue
        };
        let mut r = if l >= 2 && b.tangential() == TangentialArg::Average {
            drop(observer);
            if let Some(bar) = &bar {
                bar.set_message(format!(
                    "level {l}/{refine}: averaging + normal Newton rounds"
                ));
            }
            regularised_level(&mut mesh, &opts, b.collapses)?
        } else if b.collapses {
            drop(observer);
            let c = minimise_with_collapses(&mut mesh, &opts, &CollapseOptions::default())
                .map_err(|e| e.to_string())?;
            eprintln!(
                "bvm: level {l}: {} collapse rounds, {} junction edges and {} faces contracted, {} folds resolved",
                c.rounds, c.edges_contracted, c.faces_contracted, c.folds_split
            );
            c.report
        } else {
            minimise_observed(&mut mesh, &opts, &mut observer).map_err(|e| e.to_string())?
        };
        if let Some(e) = failed {
            return Err(e);
        }
        r.solve.iterations += done_before;
        if let Some(bar) = &bar {
            bar.set_message(String::new());
        }
        eprintln!(
            "bvm: level {l}: E = {:.10}, {} iterations, |p| = {:.2e}, max|dV| = {:.1e}, converged = {}, {:.1}s",
            r.energy,
            r.iterations,
            r.grad_norm,
            r.max_volume_error,
            r.converged(),
            r.wall_seconds
        );
        ck.mesh = mesh;
        ck.levels.push(LevelSummary::from(&r));
        ck.parts = r.parts;
        ck.level_iterations = 0;
        ck.seconds = before + clock.elapsed().as_secs_f64();
        saver.save(&ck)?;
    }
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    report(args, &ck)
}

/// One level ≥ 2 by [`minimise_regularised`] (with collapse handling between rounds if asked),
/// reported like a plain minimisation: its converged flag and message are the rounds', iterations
/// are summed over them. No checkpoints inside.
fn regularised_level(
    mesh: &mut BvmMesh,
    opts: &SolverOptions,
    collapses: bool,
) -> Result<BvmReport, String> {
    let ropts = RegulariseOptions {
        inner: SolverOptions {
            max_iter: 8,
            ..opts.clone()
        },
        max_seconds: opts.max_seconds,
        collapses: collapses.then(CollapseOptions::default),
        ..Default::default()
    };
    let rr = minimise_regularised(mesh, &ropts).map_err(|e| e.to_string())?;
    if collapses {
        eprintln!(
            "bvm: {} collapse rounds, {} junction edges and {} faces contracted, {} folds resolved",
            rr.collapse_rounds, rr.edges_contracted, rr.faces_contracted, rr.folds_resolved
        );
    }
    let mut r = rr.last;
    r.solve.termination = rr.termination;
    r.solve.iterations = rr.rounds.iter().map(|x| x.iterations).sum();
    r.solve.wall_seconds = rr.wall_seconds;
    Ok(r)
}

fn report(args: &ShellArgs, ck: &Checkpoint) -> Result<(), String> {
    let (ga, gb) = args.tensions();
    let b = &args.bvm;
    let mesh = &ck.mesh;
    let last = ck.levels.last().expect("level 0 at least");
    let energies: Vec<f64> = ck.levels.iter().map(|r| r.energy).collect();
    let m = measure(mesh);
    let report = Report {
        shell: ck.label.clone(),
        n_cells: mesh.n_cells(),
        gamma_a: ga,
        gamma_b: gb,
        kappa_if: b.bending.unwrap_or(0.0),
        line_tension: b.line_tension.unwrap_or(0.0),
        lumen_ratio: b.lumen_ratio,
        defect_gamma: b.defect_gamma,
        vm_energy: ck.vm_energy,
        vm_converged: ck.vm_converged,
        level: mesh.level,
        energy: last.energy,
        parts: ck.parts,
        iterations: last.iterations,
        grad_norm: last.grad_norm,
        max_volume_error: last.max_volume_error,
        converged: ck.levels.iter().all(|r| r.converged),
        message: last.message.clone(),
        extrapolation: richardson(&energies),
        levels: ck.levels.clone(),
        vm_half_angle_deg: ck.vm_half_angle_deg.clone(),
        lumen_volume: lumen_volume(mesh),
        measure: m,
        wall_seconds: ck.seconds,
    };
    if let Some(f) = &args.vtk {
        write_vtk(f, mesh).map_err(|e| e.to_string())?;
    }
    if let Some(f) = &args.fe {
        write_fe(f, mesh).map_err(|e| e.to_string())?;
    }
    if let Some(f) = &args.vtp {
        write_vtp(f, mesh).map_err(|e| e.to_string())?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?
        );
    } else {
        print_text(&report);
    }
    if !report.converged {
        eprintln!("warning: not every level converged: {}", report.message);
    }
    Ok(())
}

fn print_text(report: &Report) {
    let kv = |k: &str, v: String| println!("{k:<28} = {v}");
    kv("shell", report.shell.clone());
    kv("n_cells", report.n_cells.to_string());
    kv("gamma_a", report.gamma_a.to_string());
    kv("gamma_b", report.gamma_b.to_string());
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
    if let (Some(e), Some(err)) = (
        report.extrapolation.extrapolated,
        report.extrapolation.error_estimate,
    ) {
        kv("energy_extrapolated", format!("{e:.12}"));
        kv("energy_extrapolated_error", format!("{err:.3e}"));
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
        let n = c.neighbours;
        kv(&format!("class[{n}].count"), c.count.to_string());
        kv(
            &format!("class[{n}].half_angle_deg_bvm"),
            format!("{:.4}", c.half_angle_deg_mean),
        );
        if let Some((_, a)) = report.vm_half_angle_deg.iter().find(|(k, _)| *k == n) {
            kv(&format!("class[{n}].half_angle_deg_vm"), format!("{a:.4}"));
        }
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
