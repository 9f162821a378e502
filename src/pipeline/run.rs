//! The stages of a run and its two entry points: [`run`] (what the figures call, through
//! [`super::run_cached`]) and [`run_observed`] (what `bubbly shell --model bvm` calls: progress to
//! an observer, optional checkpoints and resume). Both execute the same code, so a spec gives the
//! same numbers in either.

use super::checkpoint::{self, CheckpointOptions, Saver, State};
use super::error::{PipelineError, Result};
use super::result::{BvmRun, CellRow, CollapseStats, RunResult, Side, VmRun};
use super::spec::{FileFormat, RunSpec, ShellSpec, Topology, content_hash, file_bytes};
use crate::bvm::collapse::{CollapseOptions, Collapses, minimise_changing_observed};
use crate::bvm::io::LevelSummary;
use crate::bvm::ladder::{LadderOptions, Rungs, Scheme, climb};
use crate::bvm::mesh::FaceKind;
use crate::bvm::minimise::{BvmReport, Motion, Reuse, minimise_with};
use crate::bvm::regularise::{RegulariseOptions, minimise_regularised_observed};
use crate::bvm::remesh::{CollapsesThenRemesh, RemeshOptions, RemeshReport};
use crate::bvm::scutoid::{ScutoidOptions, Scutoids, WithScutoids};
use crate::bvm::t1::{FlipsThenCollapses, JunctionFlips, T1Options, is_plain_level0};
use crate::bvm::{BvmError, BvmMesh};
use crate::constrained::{Control, Report as VmReport, SolverOptions};
use crate::shell::t1::minimise_with_t1;
use crate::shell::{self, Shell, caspar_klug, random_shell};
use std::path::Path;
use std::time::Instant;

/// A step's max |V − 1| (every body against its target), computed only when asked: a progress
/// line needs it every N steps, and a volume pass on every step would slow the minimisation.
#[derive(Clone, Copy)]
pub struct VolumeError<'a>(pub &'a dyn Fn() -> f64);

impl VolumeError<'_> {
    pub fn get(&self) -> f64 {
        (self.0)()
    }
}

impl std::fmt::Debug for VolumeError<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("VolumeError(..)")
    }
}

/// What a run tells its observer, in order.
#[derive(Debug, Clone, Copy)]
pub enum Event<'a> {
    /// The shell is built; the VM start begins.
    Built { name: &'a str, n_cells: usize },
    /// An accepted step of the VM start's minimisation (not reported inside T1 rounds).
    VmStep {
        iteration: usize,
        energy: f64,
        grad_norm: f64,
        seconds: f64,
        max_volume_error: VolumeError<'a>,
    },
    /// The VM start is done.
    VmRelaxed {
        report: &'a VmReport,
        t1_flips: usize,
    },
    /// The run continues from a checkpoint with `levels_done` of `levels` levels finished.
    Resumed {
        path: &'a Path,
        levels_done: usize,
        levels: usize,
    },
    /// An accepted step at `level` (of `last_level`); `iteration` counts the level's steps, over
    /// its collapse or averaging rounds and before a resume included; `seconds` since the
    /// current minimisation (round) began.
    Step {
        level: usize,
        last_level: usize,
        iteration: usize,
        energy: f64,
        grad_norm: f64,
        seconds: f64,
        max_volume_error: VolumeError<'a>,
    },
    /// A regularised level starts its averaging + normal-Newton rounds.
    Regularising { level: usize, last_level: usize },
    /// A stage of a κ_if ramp starts at `level`: stage `stage` (1-based) of `stages`, κ_if times
    /// `scale` (only when `RunSpec::bending_ramp` makes more than one stage).
    BendingStage {
        level: usize,
        stage: usize,
        stages: usize,
        scale: f64,
    },
    /// What collapse handling did at `level` (only when the spec asks for collapses).
    Collapses {
        level: usize,
        stats: &'a CollapseStats,
    },
    /// `level` is finished (converged or at its limits).
    LevelDone { summary: &'a LevelSummary },
    /// The `written`-th checkpoint of this session was saved.
    Saved { written: usize },
}

/// How to execute a run (none of this changes its result).
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Save (and maybe resume from) a checkpoint.
    pub checkpoint: Option<CheckpointOptions>,
}

/// What a file shell starts from: the VM shell and, when the file holds a BVM mesh (curved or
/// refined), that mesh, at its level. A mesh whose corners are no VM shell's (collapses merged
/// corners or contracted a face away, scutoid splits) has no shell: a BVM run starts at the mesh.
/// One of the two is always there.
#[derive(Debug, Clone)]
pub struct FileStart {
    pub shell: Option<Shell>,
    pub mesh: Option<BvmMesh>,
}

impl FileStart {
    /// The number of cells (of the shell, or of the mesh).
    pub fn n_cells(&self) -> usize {
        match (&self.shell, &self.mesh) {
            (Some(s), _) => s.n_cells(),
            (None, Some(m)) => m.n_cells(),
            (None, None) => 0,
        }
    }
}

/// Read a [`ShellSpec::File`] (after checking its content hash): the VM shell with the spec's
/// tensions (uniform Γ_a, Γ_b, Γ_l = 1, volume 1, then `cell_tensions`) and the BVM mesh if the
/// file holds one (tensions not yet the spec's: [`bvm_start`] sets them). A `.fe` that is a VM
/// configuration gives no mesh: the run starts from the VM as for a built shell.
pub fn read_file_shell(spec: &RunSpec) -> Result<FileStart> {
    let ShellSpec::File { path, format, hash } = &spec.shell else {
        return Err(PipelineError::BadValue {
            field: "shell (not a file shell)",
            value: f64::NAN,
            need: "a file",
        });
    };
    let bytes = file_bytes(path)?;
    let found = content_hash(&bytes);
    if &found != hash {
        return Err(PipelineError::FileChanged {
            path: path.clone(),
            expected: hash.clone(),
            found,
        });
    }
    let (mut shell, mesh) = match format {
        FileFormat::Fe => {
            let imp = crate::bvm::io::read_fe(path)?;
            let mesh = (!imp.flat || imp.shell.is_none()).then_some(imp.mesh);
            (imp.shell, mesh)
        }
        FileFormat::Vtp if crate::bvm::io::is_bvm_vtp(&bytes) => {
            let imp = crate::bvm::io::read_vtp(path)?;
            (imp.shell, Some(imp.mesh))
        }
        FileFormat::Vtp => (Some(shell::io::read_vtp(path)?), None),
        FileFormat::Json => match crate::bvm::io::read_json(path)? {
            Some(m) => (crate::bvm::io::shell_of_mesh(&m, path).ok(), Some(m)),
            None => (Some(shell::io::read_json(path)?), None),
        },
    };
    if let Some(shell) = shell.as_mut() {
        for c in 0..shell.n_cells() {
            shell.set_cell_tensions(c, spec.gamma_a, spec.gamma_b)?;
        }
        shell.gamma_l = 1.0;
        shell.target_volume = 1.0;
        apply_cell_tensions(spec, shell)?;
    }
    if let Some(m) = mesh.as_ref().filter(|m| spec.level < m.level) {
        return Err(PipelineError::LevelBelowFile {
            level: spec.level,
            file_level: m.level,
            path: path.clone(),
        });
    }
    Ok(FileStart { shell, mesh })
}

/// Every cell the spec lists (`cell_tensions`, `cell_attributes`) is one of the shell's `n`.
fn listed_cells_in_range(spec: &RunSpec, n: usize) -> Result<()> {
    let tensions = spec.cell_tensions.iter().map(|t| ("cell_tensions", t.0));
    let attributes = spec
        .cell_attributes
        .iter()
        .map(|a| ("cell_attributes", a.cell));
    match tensions.chain(attributes).find(|&(_, c)| c >= n) {
        Some((list, cell)) => Err(PipelineError::CellTension {
            list,
            cell,
            problem: format!(
                "is out of range: the shell has cells 0..{}",
                n.saturating_sub(1)
            ),
        }),
        None => Ok(()),
    }
}

/// The spec's per-cell tensions on a VM shell: `cell_tensions`, then the tensions of
/// `cell_attributes` (an unset one keeps the cell's).
fn apply_cell_tensions(spec: &RunSpec, shell: &mut Shell) -> Result<()> {
    listed_cells_in_range(spec, shell.n_cells())?;
    for &(c, a, b) in &spec.cell_tensions {
        shell.set_cell_tensions(c, a, b)?;
    }
    for a in spec.cell_attributes.iter().filter(|a| a.has_tension()) {
        let c = a.cell;
        let (ga, gb) = (shell.gamma_a[c], shell.gamma_b[c]);
        shell.set_cell_tensions(c, a.gamma_a.unwrap_or(ga), a.gamma_b.unwrap_or(gb))?;
    }
    Ok(())
}

/// The shell of a spec, and the file's mesh if it holds one (a file's cell complex that is no VM
/// shell gives no shell).
fn build_shell(spec: &RunSpec) -> Result<(Option<Shell>, Option<BvmMesh>)> {
    let mut shell = match spec.shell {
        ShellSpec::CasparKlug { t1, t2 } => caspar_klug(t1, t2, spec.gamma_a, spec.gamma_b)?,
        ShellSpec::Random { n, seed } => random_shell(n, seed, spec.gamma_a, spec.gamma_b)?,
        ShellSpec::File { .. } => {
            let f = read_file_shell(spec)?;
            return Ok((f.shell, f.mesh));
        }
    };
    apply_cell_tensions(spec, &mut shell)?;
    Ok((Some(shell), None))
}

/// Build the shell and minimise it as a VM ([`super::VmStart`]): random shells with T1 rounds
/// unless `spec.vm.t1_rounds` is 0, with `spec.max_seconds` as the time budget.
pub fn relax_vm(spec: &RunSpec, observer: &mut dyn FnMut(&Event<'_>)) -> Result<VmRun> {
    spec.check()?;
    match build_shell(spec)? {
        (Some(shell), _) => relax_shell(spec, shell, observer),
        (None, _) => Err(PipelineError::NoVmShell(spec.shell.name())),
    }
}

/// [`relax_vm`] of an already built shell.
fn relax_shell(
    spec: &RunSpec,
    mut shell: Shell,
    observer: &mut dyn FnMut(&Event<'_>),
) -> Result<VmRun> {
    observer(&Event::Built {
        name: &spec.shell.name(),
        n_cells: shell.n_cells(),
    });
    let clock = Instant::now();
    let opts = SolverOptions {
        tol: spec.vm.tol,
        max_iter: spec.vm.max_iter,
        max_seconds: spec.max_seconds,
        ..SolverOptions::vm()
    };
    let (report, t1_flips) = match spec.shell {
        ShellSpec::Random { .. } if spec.vm.t1_rounds > 0 => {
            minimise_with_t1(&mut shell, &opts, spec.vm.t1_length, spec.vm.t1_rounds)?
        }
        _ => {
            let topo = shell.clone();
            let r = shell::minimise::minimise_observed(&mut shell, &opts, &mut |p| {
                let dv = || {
                    let t = topo.target_volume;
                    shell::energy::volumes_at(&topo, &p.state.x)
                        .iter()
                        .fold(0.0f64, |a, v| a.max((v - t).abs()))
                };
                observer(&Event::VmStep {
                    iteration: p.iteration,
                    energy: p.energy,
                    grad_norm: p.grad_norm,
                    seconds: p.seconds,
                    max_volume_error: VolumeError(&dv),
                });
                Control::Continue
            })?;
            (r, 0)
        }
    };
    observer(&Event::VmRelaxed {
        report: &report,
        t1_flips,
    });
    let measure = shell::measure::measure(&shell);
    Ok(VmRun {
        shell,
        report,
        t1_flips,
        measure,
        wall_seconds: clock.elapsed().as_secs_f64(),
    })
}

/// The level-0 BVM mesh of a relaxed VM shell with the spec's options: the defect tensions
/// ([`RunSpec::defect_tensions`]) on the pentagons, the per-cell tensions, the lumen, κ_if, τ.
pub fn bvm_start(spec: &RunSpec, shell: &Shell) -> Result<BvmMesh> {
    bvm_options(spec, BvmMesh::from_shell(shell)?)
}

/// A mesh read from a file with the spec's options: every polygon's tension the spec's (Γ_a,
/// Γ_b, Γ_l = 1), then as [`bvm_start`]. A lumen the file has is kept (with its volume);
/// `lumen_ratio` then is refused.
pub fn bvm_start_from_file(spec: &RunSpec, mut mesh: BvmMesh) -> Result<BvmMesh> {
    for p in mesh.polygons.iter_mut() {
        p.tension = match p.kind {
            FaceKind::Apical => spec.gamma_a,
            FaceKind::Basal => spec.gamma_b,
            FaceKind::Lateral => 1.0,
        };
    }
    bvm_options(spec, mesh)
}

fn bvm_options(spec: &RunSpec, mut mesh: BvmMesh) -> Result<BvmMesh> {
    if let Some((a5, b5)) = spec.defect_tensions() {
        for (c, &n) in mesh.neighbours().iter().enumerate() {
            if n == 5 {
                mesh.set_cell_tensions(c, a5, b5)?;
            }
        }
    }
    listed_cells_in_range(spec, mesh.n_cells())?;
    for &(c, a, b) in &spec.cell_tensions {
        mesh.set_cell_tensions(c, a, b)?;
    }
    // After the defect rule, so that an unset tension of a listed pentagon stays its defect's.
    for a in spec.cell_attributes.iter().filter(|a| a.has_tension()) {
        let (ga, gb) = mesh.cell_tensions(a.cell);
        mesh.set_cell_tensions(a.cell, a.gamma_a.unwrap_or(ga), a.gamma_b.unwrap_or(gb))?;
    }
    if let Some(r) = spec.lumen_ratio {
        mesh.add_lumen(r)?;
    }
    mesh.set_kappa(spec.kappa)?;
    mesh.bending_scheme = spec.bending_scheme;
    let neighbours = mesh.neighbours();
    // The class options give every cell its default; the attribute file overrides listed cells.
    let own_kappa = spec.cell_attributes.iter().any(|a| a.kappa_if.is_some());
    if !spec.bending_cells.is_all() || own_kappa {
        let bends = spec.bending_cells.members(&neighbours)?;
        let mut k: Vec<f64> = bends
            .iter()
            .map(|&b| if b { spec.kappa } else { 0.0 })
            .collect();
        for a in &spec.cell_attributes {
            if let Some(v) = a.kappa_if {
                k[a.cell] = v;
            }
        }
        mesh.set_cell_kappa(&k)?;
    }
    let own_flat = spec.cell_attributes.iter().any(|a| a.flat.is_some());
    if !spec.flat.is_none() || own_flat {
        let mut flat = spec.flat.members(&neighbours)?;
        for a in &spec.cell_attributes {
            if let Some(f) = a.flat {
                flat[a.cell] = f;
            }
        }
        // A mesh read at or past `flat_below` (a continuation from another run's curved level)
        // is already curved there, as the ladder makes it.
        if spec.flat_below.is_some_and(|b| mesh.level >= b) {
            flat.fill(false);
        }
        let level = mesh.level;
        mesh.set_flat_cells(&flat, spec.shared_face)
            .map_err(|e| match level {
                0 => e.into(),
                _ => PipelineError::Conflict(
                    "--flat (or a flat column of --cell-attributes) changes a refined mesh's \
                     faces; faces turn flat only at level 0 (read a level-0 file, or say with \
                     --flat-below where the flat start ended)",
                ),
            })?;
    }
    mesh.set_line_tension(spec.line_tension)?;
    Ok(mesh)
}

/// Run a spec (no observer, no checkpoint): the figures' runs.
pub fn run(spec: &RunSpec) -> Result<RunResult> {
    Ok(run_observed(spec, &RunOptions::default(), &mut |_| {})?.result)
}

/// Run a spec, telling `observer` what happens and saving checkpoints if `opts` asks for them.
pub fn run_observed(
    spec: &RunSpec,
    opts: &RunOptions,
    observer: &mut dyn FnMut(&Event<'_>),
) -> Result<BvmRun> {
    spec.check()?;
    let clock = Instant::now();
    let ck = opts.checkpoint.as_ref();
    let mut saver = Saver {
        opts: ck,
        written: 0,
    };
    let want = checkpoint::inputs(spec);
    let mut st = match ck {
        Some(c) if c.resume => {
            let st = checkpoint::load(&c.path, &want)?;
            observer(&Event::Resumed {
                path: &c.path,
                levels_done: st.levels.len(),
                levels: spec.level + 1,
            });
            st
        }
        _ => {
            let (shell, imported) = build_shell(spec)?;
            // A file's cell complex that is no VM shell starts at its mesh, without a VM start.
            let vm = shell
                .map(|shell| relax_shell(spec, shell, observer))
                .transpose()?;
            let mesh = match (imported, &vm) {
                (Some(m), _) => bvm_start_from_file(spec, m)?,
                (None, Some(vm)) => bvm_start(spec, &vm.shell)?,
                (None, None) => unreachable!("a file start has a shell or a mesh"),
            };
            let st = State {
                format: checkpoint::FORMAT.into(),
                inputs: want,
                shell_cells: vm.as_ref().map_or(Vec::new(), |v| v.shell.cells.clone()),
                t1_flips: vm.as_ref().map_or(0, |v| v.t1_flips),
                vm: vm.as_ref().map(VmRun::side),
                vm_half_angle_deg: vm.as_ref().map_or(Vec::new(), VmRun::half_angle_deg),
                levels: Vec::new(),
                parts: Default::default(),
                collapses: spec.contracts().then(CollapseStats::default),
                mesh,
                level_cells: Vec::new(),
                level_iterations: 0,
                solver: None,
                seconds: 0.0,
            };
            save(&mut saver, &st, observer)?;
            st
        }
    };
    let before = st.seconds;
    // The free levels' solver; the regularised levels' rounds run it too (their repairs are set
    // per level below).
    let mut ladder = LadderOptions::new(
        spec.tangential,
        SolverOptions {
            tol: spec.tol,
            max_iter: spec.max_iter,
            max_seconds: spec.max_seconds,
            method: spec.method,
            ..SolverOptions::bvm()
        },
    );
    if let Some(n) = spec.round_steps {
        ladder.regularise.inner.max_iter = n;
    }
    ladder.regularise.collapse_check_every = spec.collapse_check_every as usize;
    let lopts = &ladder.solver;
    // Inside a level positions are saved only when it is one minimisation (not a κ_if ramp).
    let every = match ck {
        Some(c) if spec.bending_scales().len() == 1 => c.every_seconds,
        _ => f64::INFINITY,
    };
    let last_level = spec.level;
    // A mesh read from a file starts at its own level; built shells at level 0.
    let first = st.levels.first().map_or(st.mesh.level, |s| s.level);
    // One level at a time up the one ladder (a resumed run from its first unfinished level), each
    // saved as soon as it is done; inside a plain level the current positions are saved every
    // `every` seconds.
    let stopped =
        |st: &State| spec.stop_unconverged && st.levels.last().is_some_and(|l| !l.converged);
    if stopped(&st) {
        return Ok(finish(spec, st));
    }
    let levels = first + st.levels.len()..=last_level;
    climb(
        &mut st,
        levels,
        spec.tangential,
        |st: &mut State, l: usize, scheme: Scheme| -> Result<bool> {
            let mut mesh = st.mesh.clone();
            // A saved solver state counts its own iterations; positions alone restart the count.
            let resume = st.solver.take();
            let done_before = if resume.is_some() {
                0
            } else {
                st.level_iterations
            };
            let averaging = scheme == Scheme::Regularised;
            if averaging {
                observer(&Event::Regularising {
                    level: l,
                    last_level,
                });
            }
            // Steps of a collapse or averaging level (checkpoints there come between levels only).
            // Continuation in κ_if (RunSpec::bending_ramp): the level is minimised at κ_if/10^r, …,
            // κ_if/10, κ_if, each stage from the last one's minimum; one stage (scale 1) otherwise.
            // (A level whose bending cells are all flat bends nowhere: one stage.)
            let scales = if mesh.has_bending() {
                spec.bending_scales()
            } else {
                vec![1.0]
            };
            let mut resume = resume;
            let mut last: Option<BvmReport> = None;
            let mut spent = (0usize, 0.0f64);
            let mut repairs: Option<CollapseStats> = None;
            // Remeshing from its first level on (RemeshOptions::min_level), never on a plain level 0.
            let remesh_opts = (spec.remesh && l >= RemeshOptions::default().min_level)
                .then(RemeshOptions::default);
            // The last stage's remeshing counts.
            let mut remeshed: Option<RemeshReport> = None;
            for (stage, &scale) in scales.iter().enumerate() {
                let remesh = remesh_opts.clone();
                if scales.len() > 1 {
                    observer(&Event::BendingStage {
                        level: l,
                        stage: stage + 1,
                        stages: scales.len(),
                        scale,
                    });
                }
                mesh.bending_scale = scale;
                let resume = resume.take();
                let mut round_step =
                    |topo: &BvmMesh, iteration: usize, p: &crate::constrained::Progress<'_>| {
                        let dv = || crate::bvm::energy::max_volume_error(topo, &p.state.x);
                        observer(&Event::Step {
                            level: l,
                            last_level,
                            iteration,
                            energy: p.energy,
                            grad_norm: p.grad_norm,
                            seconds: p.seconds,
                            max_volume_error: VolumeError(&dv),
                        });
                    };
                let (r, stats) = if averaging {
                    let ropts = RegulariseOptions {
                        collapses: spec.contracts().then(|| spec.collapse_options()),
                        scutoids: spec.scutoids(),
                        remesh,
                        ..ladder.regularise.clone()
                    };
                    let (r, stats, rm) = regularised_level(&mut mesh, &ropts, &mut round_step)?;
                    remeshed = rm;
                    (r, stats)
                } else if let Some(ropts) = remesh {
                    // Collapses (if asked) first, then remeshing, whenever a minimisation stops.
                    let change = CollapsesThenRemesh::new(
                        spec.contracts()
                            .then(|| Collapses::new(spec.collapse_options())),
                        ropts,
                    );
                    let (out, secs, change, splits) = changing_level_with(
                        &mut mesh,
                        lopts,
                        change,
                        spec.scutoids(),
                        &mut round_step,
                    )?;
                    remeshed = Some(change.report.unwrap_or_else(|| RemeshReport::idle(&mesh)));
                    let c = change.collapses.unwrap_or_default().report(out, secs);
                    let stats = spec.contracts().then(|| CollapseStats {
                        scutoids: splits,
                        ..CollapseStats::of(&c, 0)
                    });
                    // The level's steps and time, not its last round's.
                    (c.into_level(), stats)
                } else if spec.contracts() {
                    let copts = spec.collapse_options();
                    let (c, t1_flips, splits) =
                        if spec.topology == Topology::T1 && is_plain_level0(&mesh) {
                            let mut change = FlipsThenCollapses {
                                flips: JunctionFlips::new(T1Options::default()),
                                collapses: Collapses::new(copts.clone()),
                            };
                            let (out, secs) =
                                changing_level(&mut mesh, lopts, &mut change, &mut round_step)?;
                            (
                                change.collapses.report(out, secs),
                                change.flips.flips.len(),
                                0,
                            )
                        } else {
                            let (out, secs, change, splits) = changing_level_with(
                                &mut mesh,
                                lopts,
                                Collapses::new(copts.clone()),
                                spec.scutoids(),
                                &mut round_step,
                            )?;
                            (change.report(out, secs), 0, splits)
                        };
                    let stats = CollapseStats {
                        scutoids: splits,
                        ..CollapseStats::of(&c, t1_flips)
                    };
                    // The level's steps and time, not its last round's.
                    (c.into_level(), Some(stats))
                } else {
                    let mut last_save = Instant::now();
                    let mut failed: Option<PipelineError> = None;
                    let r = minimise_with(
                        &mut mesh,
                        lopts,
                        Motion::Free,
                        &mut |p| {
                            let topo = &st.mesh;
                            let dv = || crate::bvm::energy::max_volume_error(topo, &p.state.x);
                            observer(&Event::Step {
                                level: l,
                                last_level,
                                iteration: done_before + p.iteration,
                                energy: p.energy,
                                grad_norm: p.grad_norm,
                                seconds: p.seconds,
                                max_volume_error: VolumeError(&dv),
                            });
                            if ck.is_some() && last_save.elapsed().as_secs_f64() >= every {
                                st.mesh.x.copy_from_slice(&p.state.x);
                                st.level_iterations = done_before + p.iteration;
                                st.solver = Some(p.state.clone());
                                st.seconds = before + clock.elapsed().as_secs_f64();
                                let saved = save(&mut saver, &st, observer);
                                st.solver = None;
                                if let Err(e) = saved {
                                    failed = Some(e);
                                    return Control::Stop;
                                }
                                last_save = Instant::now();
                            }
                            Control::Continue
                        },
                        &mut Reuse::default(),
                        resume,
                    )?;
                    if let Some(e) = failed {
                        return Err(e);
                    }
                    (r, None)
                };
                // The stages' iterations, seconds and repairs add up; the last stage is the level's.
                if let Some(before) = &last {
                    spent.0 += before.solve.iterations;
                    spent.1 += before.solve.wall_seconds;
                }
                if let Some(s) = &stats {
                    repairs.get_or_insert_with(CollapseStats::default).add(s);
                }
                last = Some(r);
            }
            mesh.bending_scale = 1.0;
            let mut r = last.expect("at least one stage");
            r.solve.iterations += spent.0;
            r.solve.wall_seconds += spent.1;
            let stats = repairs;
            r.solve.iterations += done_before;
            if let (Some(s), Some(total)) = (&stats, &mut st.collapses) {
                observer(&Event::Collapses { level: l, stats: s });
                total.add(s);
            }
            let mut summary = LevelSummary {
                remesh: remeshed,
                ..LevelSummary::from(&r)
            };
            if !summary.converged {
                summary.pinched = crate::bvm::remesh::pinched_faces(&mesh, &mesh.x);
            }
            observer(&Event::LevelDone { summary: &summary });
            st.mesh = mesh;
            st.levels.push(summary);
            st.level_cells.push(
                crate::bvm::measure::measure(&st.mesh)
                    .cells
                    .iter()
                    .map(CellRow::from)
                    .collect(),
            );
            // Continuation from flat faces (RunSpec::flat_below): the last flat level's minimum,
            // measured above, turns curved before the ladder refines it, so the next level has
            // the regular triangulation of a curved face, at the same positions and energy.
            if spec.flat_below == Some(l + 1) && l < last_level {
                let curved = vec![false; st.mesh.n_cells()];
                st.mesh.set_flat_cells(&curved, spec.shared_face)?;
            }
            st.parts = r.parts;
            st.level_iterations = 0;
            st.seconds = before + clock.elapsed().as_secs_f64();
            save(&mut saver, st, observer)?;
            Ok(!stopped(st))
        },
    )?;
    Ok(finish(spec, st))
}

fn save(saver: &mut Saver<'_>, st: &State, observer: &mut dyn FnMut(&Event<'_>)) -> Result<()> {
    if saver.save(st)? {
        observer(&Event::Saved {
            written: saver.written,
        });
    }
    Ok(())
}

/// A plain level under a topology change ([`minimise_changing_observed`], the collapses' round
/// limit): its outcome and wall-clock seconds.
fn changing_level(
    mesh: &mut BvmMesh,
    opts: &SolverOptions,
    change: &mut dyn crate::constrained::topology::Change<BvmMesh, BvmError>,
    progress: crate::bvm::collapse::RoundProgress<'_>,
) -> Result<(crate::constrained::topology::Outcome<BvmReport>, f64)> {
    let clock = Instant::now();
    let rounds = CollapseOptions::default().max_rounds;
    let out = minimise_changing_observed(mesh, opts, change, rounds, progress)?;
    Ok((out, clock.elapsed().as_secs_f64()))
}

/// [`changing_level`] with `inner`, wrapped in scutoid splits ([`WithScutoids`]) if `scutoids`
/// is set: the outcome, the seconds, the inner change (its totals) and the splits made.
fn changing_level_with<C: crate::constrained::topology::Change<BvmMesh, BvmError>>(
    mesh: &mut BvmMesh,
    opts: &SolverOptions,
    inner: C,
    scutoids: Option<ScutoidOptions>,
    progress: crate::bvm::collapse::RoundProgress<'_>,
) -> Result<(
    crate::constrained::topology::Outcome<BvmReport>,
    f64,
    C,
    usize,
)> {
    match scutoids {
        None => {
            let mut c = inner;
            let (out, secs) = changing_level(mesh, opts, &mut c, progress)?;
            Ok((out, secs, c, 0))
        }
        Some(so) => {
            let mut w = WithScutoids {
                inner,
                scutoids: Scutoids::new(so),
            };
            let (out, secs) = changing_level(mesh, opts, &mut w, progress)?;
            Ok((out, secs, w.inner, w.scutoids.made.len()))
        }
    }
}

/// One refined level by [`minimise_regularised_observed`] (with repairs between rounds if `ropts`
/// asks), reported like a plain minimisation ([`crate::bvm::regularise::RegularisedReport::into_level`]), with what its
/// collapses and remeshing did.
fn regularised_level(
    mesh: &mut BvmMesh,
    ropts: &RegulariseOptions,
    progress: crate::bvm::collapse::RoundProgress<'_>,
) -> Result<(BvmReport, Option<CollapseStats>, Option<RemeshReport>)> {
    let mut rr = minimise_regularised_observed(mesh, ropts, progress)?;
    let stats = ropts.collapses.is_some().then_some(CollapseStats {
        rounds: rr.collapse_rounds,
        edges_contracted: rr.edges_contracted,
        faces_contracted: rr.faces_contracted,
        folds_resolved: rr.folds_resolved,
        t1_flips: 0,
        scutoids: rr.scutoids,
    });
    // With remeshing on, a level that never changed anything reports zeros, not nothing.
    let rm = ropts
        .remesh
        .as_ref()
        .map(|_| rr.remesh.take().unwrap_or_else(|| RemeshReport::idle(mesh)));
    Ok((rr.into_level(), stats, rm))
}

/// The ladder refines the checkpoint's mesh; a refined level starts its iteration count afresh.
impl Rungs for State {
    fn mesh(&mut self) -> &mut BvmMesh {
        &mut self.mesh
    }

    fn refined(&mut self) {
        self.level_iterations = 0;
        self.solver = None;
    }
}

/// The result of a finished state.
fn finish(spec: &RunSpec, st: State) -> BvmRun {
    let m = crate::bvm::measure::measure(&st.mesh);
    let last = st.levels.last().expect("level 0 at least");
    let converged = st.levels.iter().all(|l| l.converged);
    let bvm = Side {
        converged,
        message: last.message.clone(),
        energy: last.energy,
        asphericity: m.asphericity,
        mean_radius: m.mean_radius,
        cells: m.cells.iter().map(CellRow::from).collect(),
        x: st.mesh.x.clone(),
    };
    // A file shell's mesh is stored too: a mesh read at its own level cannot be rebuilt by
    // refining the VM shell.
    let remeshed = st
        .levels
        .iter()
        .any(|l| l.remesh.is_some_and(|r| r.changes() > 0));
    let contracted = st.collapses.is_some_and(|c| c.rounds > 0)
        || remeshed
        || matches!(spec.shell, ShellSpec::File { .. });
    let result = RunResult {
        spec: spec.clone(),
        n_cells: st.mesh.n_cells(),
        t1_flips: st.t1_flips,
        converged,
        message: last.message.clone(),
        collapses: st.collapses,
        wall_seconds: st.seconds,
        mesh: contracted.then(|| st.mesh.clone()),
        shell_cells: st.shell_cells,
        vm: st.vm,
        bvm,
        levels: st.levels,
        level_cells: st.level_cells,
    };
    BvmRun {
        result,
        mesh: st.mesh,
        measure: m,
        parts: st.parts,
        vm_half_angle_deg: st.vm_half_angle_deg,
    }
}

/// The final BVM mesh of a result (a run without a VM start too), rebuilt as [`rebuild`] does.
pub fn rebuild_mesh(res: &RunResult) -> Result<BvmMesh> {
    match (&res.mesh, &res.vm) {
        (Some(m), None) => Ok(m.clone()),
        _ => Ok(rebuild(res)?.1),
    }
}

/// The relaxed VM shell and the final BVM mesh of a result, rebuilt from its stored topology and
/// positions (no minimisation). A run without a VM start has no shell: [`rebuild_mesh`].
pub fn rebuild(res: &RunResult) -> Result<(Shell, BvmMesh)> {
    let spec = &res.spec;
    let vm = res
        .vm
        .as_ref()
        .ok_or_else(|| PipelineError::NoVmShell(spec.shell.name()))?;
    let mut shell = Shell::from_cells(
        res.shell_cells.clone(),
        vm.x.clone(),
        spec.gamma_a,
        spec.gamma_b,
    )?;
    shell.target_volume = 1.0;
    apply_cell_tensions(spec, &mut shell)?;
    if let Some(m) = &res.mesh {
        return Ok((shell, m.clone()));
    }
    let mut mesh = bvm_start(spec, &shell)?;
    for l in 0..spec.level {
        // As the run did: a flat start turns curved before the refinement to `flat_below`.
        if spec.flat_below == Some(l + 1) {
            let curved = vec![false; mesh.n_cells()];
            mesh.set_flat_cells(&curved, spec.shared_face)?;
        }
        mesh.refine();
    }
    if mesh.x.len() != res.bvm.x.len() {
        return Err(BvmError::Input(format!(
            "stored BVM positions ({}) do not fit the rebuilt mesh ({})",
            res.bvm.x.len(),
            mesh.x.len()
        ))
        .into());
    }
    mesh.x = res.bvm.x.clone();
    Ok((shell, mesh))
}
