//! `bubbly shell`: build a discrete shell (Caspar–Klug or random), minimise it at V_c = 1, measure
//! it, and print a summary (text or JSON); optionally write VTK and Surface Evolver files.
//!
//! `--model vm` (default) is the vertex model; `--model bvm` continues from the VM minimum into the
//! bubbly vertex model, which is also what `bubbly bvm` runs. Both turn their flags into one
//! `bubbly::api::shell::ShellInput` ([`ShellArgs::input`]), which the library makes a
//! `bubbly::pipeline::RunSpec` and runs through the pipeline, the figures' path too; `bvm_cmd`
//! shows the BVM's progress and prints its report.

use crate::report::{Failure, Outcome, check_optional_output, emit, input, other, spinner};
use bubbly::api::shell::{self as api, MethodName, Relaxed, ShellInput};
use bubbly::pipeline::{RunOptions, Tangential, Topology};
use bubbly::shell::io::{write_fe, write_vtk, write_vtp};
use serde_json::json;
use std::path::PathBuf;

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
    /// Γ_a = Γ_b = Γ (units of Γ_l), in [1e-2, 1e2].
    #[arg(long, default_value_t = 0.9)]
    pub gamma: f64,
    /// Apical tension Γ_a (units of Γ_l; overrides --gamma on the apical side).
    #[arg(long)]
    pub gamma_a: Option<f64>,
    /// Basal tension Γ_b (units of Γ_l; overrides --gamma on the basal side).
    #[arg(long)]
    pub gamma_b: Option<f64>,
    /// Projected-gradient norm |p| at which a minimisation has converged (each BVM level; units of
    /// Γ_l V^{1/3}) [default: 1e-8 (VM) or 1e-6 (BVM)].
    #[arg(long)]
    pub tol: Option<f64>,
    /// Iteration limit per minimisation (per level): what decides a run's result.
    #[arg(long, default_value_t = 100_000)]
    pub max_iter: usize,
    /// Wall-clock safety net in seconds per level: a run stopped by it is reported unconverged
    /// (exit 3), and its numbers depend on the machine's speed [default: none].
    #[arg(long)]
    pub max_seconds: Option<f64>,
    /// Random shells: flip edges shorter than this (units of V^{1/3}) by T1 transitions between VM
    /// minimisation rounds.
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
    /// Write legacy VTK PolyData here (its folder must exist).
    #[arg(long)]
    pub vtk: Option<PathBuf>,
    /// Write a Surface Evolver datafile here (VM: centres pinned to corner means by fixed
    /// quantities; BVM: the final triangulated mesh).
    #[arg(long)]
    pub fe: Option<PathBuf>,
    /// Write VTK XML PolyData (.vtp, for ParaView) here, with cell id and neighbour number.
    #[arg(long)]
    pub vtp: Option<PathBuf>,
    /// VM: write the .fe without the centre pins (free interpolation points, a BVM start for
    /// Evolver).
    #[arg(long)]
    pub fe_unpinned: bool,
    /// Progress on stderr every this many iterations of each minimisation (0: none; a line per
    /// stage and level anyway) [default: every 10 steps of a BVM level, 1000 of the VM start].
    #[arg(long)]
    pub verbose: Option<usize>,
    /// No progress on stderr (errors only).
    #[arg(long, short = 'q', conflicts_with = "verbose")]
    pub quiet: bool,
    #[command(flatten)]
    pub bvm: BvmExtras,
    #[command(flatten)]
    pub import: ImportArgs,
}

/// Your own shell and per-cell tensions (`bubbly::shell::io::read`, `bubbly::bvm::io::read`).
#[derive(Debug, Clone, clap::Args)]
pub struct ImportArgs {
    /// Read the shell from a Surface Evolver datafile of a cell monolayer (bodies = cells, faces
    /// with tensions; bubbly's --fe output or OrganoidChaste's) instead of building one. A VM
    /// configuration starts from the VM; a curved or refined BVM mesh (--model bvm) starts the
    /// BVM at its own level (--refine defaults to it). Topology and positions come from the file,
    /// tensions from --gamma/--gamma-a/--gamma-b/--cell-tensions (Γ_l = 1); positions are scaled
    /// so that the mean cell volume is 1.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["ck", "random", "from_vtp", "from_json"])]
    pub from_fe: Option<PathBuf>,
    /// Read the shell from bubbly's own VM .vtp (--vtp of --model vm). A BVM .vtp cannot be read
    /// (it does not record a lateral facet's second cell nor the tensions): use its --fe file.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["ck", "random", "from_json"])]
    pub from_vtp: Option<PathBuf>,
    /// Read the shell from a JSON that carries one: a --checkpoint file or a pipeline result (the
    /// figures' cache). The --json summaries carry no topology and cannot be read.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["ck", "random"])]
    pub from_json: Option<PathBuf>,
    /// Per-cell tensions: a CSV of lines "cell,gamma_a,gamma_b" (cell = bubbly's 0-based cell
    /// index, e.g. the VTK cell_id; an optional header line). Listed cells override --gamma* in
    /// the VM start and in the BVM (and the defect tensions there).
    #[arg(long, value_name = "FILE.csv")]
    pub cell_tensions: Option<PathBuf>,
}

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
    fn name(self) -> MethodName {
        match self {
            MethodArg::Lbfgs => MethodName::Lbfgs,
            MethodArg::Newton => MethodName::Newton,
            MethodArg::Auto => MethodName::Auto,
            MethodArg::NewtonOrLbfgs => MethodName::NewtonOrLbfgs,
        }
    }
}

/// `bubbly::pipeline::Topology`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TopologyArg {
    Fixed,
    T1,
}

/// How the vertices inside interfaces and along junction lines are placed at refined levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TangentialArg {
    /// At levels >= 2, tangential vertex averaging alternated with normal-motion Newton solves
    /// (`bubbly::bvm::regularise`): a converged, well-posed minimum; level 1 free.
    Average,
    /// The same scheme from level 1 on (converges Caspar–Klug shells whose luminal faces shut).
    AverageAll,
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
    /// BVM: interfacial bending rigidity κ_if (H = c1 + c2; units of Γ_l V^{2/3}) [default: 0].
    #[arg(long)]
    pub bending: Option<f64>,
    /// BVM: luminal volume constraint V/V_VM (a lumen body; none if not given).
    #[arg(long)]
    pub lumen_ratio: Option<f64>,
    /// BVM: line tension τ on each basal junction edge (each edge once; units of Γ_l V^{1/3})
    /// [default: 0].
    #[arg(long, alias = "tau")]
    pub line_tension: Option<f64>,
    /// BVM: the pentagons' own tension Γ_defect on both faces (units of Γ_l; the VM start keeps
    /// the tissue's Γ).
    #[arg(long, alias = "defect-gamma")]
    pub gamma_defect: Option<f64>,
    /// BVM: the pentagons' basal tension Γ_b^(5) (overrides --gamma-defect on the basal face).
    #[arg(long, alias = "defect-gamma-b")]
    pub gamma_defect_b: Option<f64>,
    /// BVM: minimiser [default: newton-or-lbfgs: Newton, falling back to L-BFGS from the start when
    /// it does not converge in 100 steps].
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// BVM: contract junction edges and faces that vanish and resolve folded triangles, then
    /// minimise again (`bubbly::bvm::collapse`; between the averaging rounds of a regularised
    /// level; no checkpoints inside a level) [default: on; --no-collapses: off].
    /// Now the default; the flag stays for old scripts.
    #[arg(long, conflicts_with = "no_collapses")]
    pub collapses: bool,
    /// BVM: keep vanishing elements (the scheme before collapses became the default).
    #[arg(long)]
    pub no_collapses: bool,
    /// BVM: vertex placement at refined levels [default: average-all: regularised from level 1,
    /// the scheme that converges Caspar–Klug shells; average: free vertices at level 1].
    #[arg(long, value_enum)]
    pub tangential: Option<TangentialArg>,
    /// BVM: topology policy [default: fixed: the VM's topology, as in the paper (contractions
    /// only with --collapses); t1: lateral faces that narrow on both sides flip at level 0 and
    /// what cannot flip is contracted (implies --collapses)].
    #[arg(long, value_enum)]
    pub topology: Option<TopologyArg>,
    /// BVM: the cells whose faces stay flat (the VM's: no free points, straight edges), so a
    /// bubbly cell sits in a VM tissue: none, all, hexagons, pentagons, non-pentagons, or cell
    /// indices 0,7,12 [default: none].
    #[arg(long, value_parser = clap::value_parser!(bubbly::bvm::CellSet))]
    pub flat: Option<bubbly::bvm::CellSet>,
    /// BVM: a lateral face between a flat and a curved cell: flat (the continuum core's flat
    /// lateral faces) or curved [default: flat].
    #[arg(long)]
    pub shared_face: Option<bubbly::bvm::SharedFace>,
    /// BVM: the cells whose interfaces carry --bending (a lateral face takes the mean of its two
    /// cells'): the classes of --flat or indices [default: all].
    #[arg(long)]
    pub bending_cells: Option<bubbly::bvm::CellSet>,
    /// BVM: remesh the curved interfaces at levels >= 1: edge flips toward better triangles,
    /// collapses of short edges and needles, splits of long edges, inside polygons only
    /// (`bubbly::bvm::remesh`) [default: off].
    #[arg(long)]
    pub remesh: bool,
    /// BVM: save the run's state to this file after the VM start and every level (its folder must
    /// exist).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// BVM: continue from the --checkpoint file (it must exist and match the inputs; only
    /// --max-seconds may change).
    #[arg(long)]
    pub resume: bool,
    /// BVM: also save during a level, at most every this many seconds (0: after every step; when
    /// saved does not change the result).
    #[arg(long, default_value_t = 30.0)]
    pub checkpoint_every: f64,
    /// Test hook: exit with code 1 right after the K-th checkpoint is written, as if killed.
    #[arg(long, hide = true)]
    pub halt_after_checkpoints: Option<usize>,
}

impl BvmExtras {
    /// The CLI-only BVM flags (checkpoints) given to a VM run.
    fn reject_for_vm(&self) -> Result<(), Failure> {
        if self.checkpoint.is_some() || self.resume {
            return Err(input(format!(
                "--{} needs --model bvm",
                if self.resume { "resume" } else { "checkpoint" }
            )));
        }
        Ok(())
    }

    fn validate(&self) -> Result<(), Failure> {
        self.run_options()?;
        check_optional_output("checkpoint", self.checkpoint.as_ref())
    }

    fn run_options(&self) -> Result<RunOptions, Failure> {
        Ok(api::run_options(
            self.checkpoint.as_deref(),
            self.resume,
            self.checkpoint_every,
            self.halt_after_checkpoints,
        )?)
    }
}

fn parse_ck(s: &str) -> Result<[u32; 2], Failure> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let p = |t: &str| {
        t.parse::<u32>().map_err(|_| {
            input(format!(
                "--ck expects non-negative integers T1,T2, got '{s}'"
            ))
        })
    };
    match parts.as_slice() {
        [a, b] => Ok([p(a)?, p(b)?]),
        _ => Err(input(format!("--ck expects T1,T2 (e.g. 8,0), got '{s}'"))),
    }
}

impl ShellArgs {
    /// The library's input of these flags.
    pub fn input(&self) -> Result<ShellInput, Failure> {
        let b = &self.bvm;
        Ok(ShellInput {
            model: match self.model {
                Model::Vm => api::Model::Vm,
                Model::Bvm => api::Model::Bvm,
            },
            ck: self.ck.as_deref().map(parse_ck).transpose()?,
            random: self.random,
            seed: self.seed,
            gamma: self.gamma,
            gamma_a: self.gamma_a,
            gamma_b: self.gamma_b,
            tol: self.tol,
            max_iter: self.max_iter,
            max_seconds: self.max_seconds,
            t1_length: self.t1_length,
            no_t1: self.no_t1,
            no_minimise: self.no_minimise,
            refine: b.refine,
            bending: b.bending,
            lumen_ratio: b.lumen_ratio,
            line_tension: b.line_tension,
            gamma_defect: b.gamma_defect,
            gamma_defect_b: b.gamma_defect_b,
            method: b.method.map(MethodArg::name),
            collapses: if b.no_collapses {
                Some(false)
            } else {
                b.collapses.then_some(true)
            },
            tangential: b.tangential.map(|t| match t {
                TangentialArg::Average => Tangential::Average,
                TangentialArg::AverageAll => Tangential::AverageAll,
                TangentialArg::Free => Tangential::Free,
            }),
            topology: b.topology.map(|t| match t {
                TopologyArg::Fixed => Topology::Fixed,
                TopologyArg::T1 => Topology::T1,
            }),
            from_fe: self.import.from_fe.clone(),
            from_vtp: self.import.from_vtp.clone(),
            from_json: self.import.from_json.clone(),
            cell_tensions: self.import.cell_tensions.clone(),
            flat: b.flat.clone(),
            shared_face: b.shared_face,
            bending_cells: b.bending_cells.clone(),
            remesh: b.remesh,
        })
    }

    /// Check the flags, output paths included, before any work.
    fn validate(&self) -> Result<ShellInput, Failure> {
        let i = self.input()?;
        i.validate()?;
        match self.model {
            Model::Vm => self.bvm.reject_for_vm()?,
            Model::Bvm => {
                self.bvm.validate()?;
                if self.fe_unpinned {
                    return Err(input("--fe-unpinned is a VM option (--model vm)"));
                }
            }
        }
        check_optional_output("vtk", self.vtk.as_ref())?;
        check_optional_output("fe", self.fe.as_ref())?;
        check_optional_output("vtp", self.vtp.as_ref())?;
        Ok(i)
    }
}

/// `bubbly shell` (and `bubbly bvm`): the VM or the BVM run of the flags; the
/// `--halt-after-checkpoints` hook exits with code 1, as if killed.
pub fn shell(args: &ShellArgs) -> Outcome {
    let i = args.validate()?;
    let bvm = args.model == Model::Bvm;
    let progress = crate::bvm_cmd::Progress {
        prefix: if bvm { "bvm" } else { "vm" },
        vm_every: Some(args.verbose.unwrap_or(crate::bvm_cmd::VM_EVERY)),
        bvm_every: Some(args.verbose.unwrap_or(crate::bvm_cmd::BVM_EVERY)),
        quiet: args.quiet,
        input: bvm.then(|| i.clone()),
        clock: std::time::Instant::now(),
        bar: if args.quiet { None } else { spinner() },
    };
    let opts = if bvm {
        args.bvm.run_options()?
    } else {
        RunOptions::default()
    };
    let relaxed = api::relax(&i, &opts, &mut |e| progress.show(e));
    if let Some(b) = &progress.bar {
        b.finish_and_clear();
    }
    let (report, relaxed) = match relaxed {
        Ok(r) => r,
        Err(e @ bubbly::api::ApiError::Halted { .. }) => {
            eprintln!("bvm: {e} (--halt-after-checkpoints)");
            std::process::exit(1);
        }
        Err(e) => return Err(e.into()),
    };
    let path = |f: &PathBuf| f.to_string_lossy().into_owned();
    match &relaxed {
        Relaxed::Vm(vm) => {
            if let Some(f) = &args.vtk {
                write_vtk(&path(f), &vm.shell, &vm.measure).map_err(other)?;
            }
            if let Some(f) = &args.fe {
                write_fe(&path(f), &vm.shell, !args.fe_unpinned).map_err(other)?;
            }
            if let Some(f) = &args.vtp {
                write_vtp(&path(f), &vm.shell).map_err(other)?;
            }
        }
        Relaxed::Bvm(run) => {
            use bubbly::bvm::io as bio;
            if let Some(f) = &args.vtk {
                bio::write_vtk(&path(f), &run.mesh).map_err(other)?;
            }
            if let Some(f) = &args.fe {
                bio::write_fe(&path(f), &run.mesh).map_err(other)?;
            }
            if let Some(f) = &args.vtp {
                bio::write_vtp(&path(f), &run.mesh).map_err(other)?;
            }
        }
    }
    let mut input = report.input.clone();
    input["vtk"] = json!(args.vtk);
    input["vtp"] = json!(args.vtp);
    input["fe"] = json!(args.fe);
    if args.json {
        emit(true, input, report.result.clone())?;
    } else {
        match &relaxed {
            Relaxed::Vm(vm) => print_vm(&vm.summary),
            Relaxed::Bvm(run) => crate::bvm_cmd::print_text(&run.report()),
        }
    }
    Ok(report
        .not_converged
        .map_or(crate::report::Done::Ok, crate::report::Done::NotConverged))
}

/// The VM's text report, from the summary its JSON was made of: `key = value` lines, as every
/// other report.
fn print_vm(summary: &bubbly::shell::io::Summary) {
    let kv = |k: &str, v: String| println!("{k:<28} = {v}");
    kv("shell", summary.shell.clone());
    kv("n_cells", summary.n_cells.to_string());
    kv("gamma_a", summary.gamma_a.to_string());
    kv("gamma_b", summary.gamma_b.to_string());
    if summary.cells_with_own_tensions > 0 {
        kv(
            "cells_with_own_tensions",
            format!("{} (--cell-tensions)", summary.cells_with_own_tensions),
        );
    }
    kv("h_tilde", format!("{:.6}", summary.h_tilde));
    kv("energy", format!("{:.12}", summary.energy));
    kv("iterations", summary.iterations.to_string());
    kv("t1_flips", summary.t1_flips.to_string());
    kv("grad_norm", format!("{:.3e}", summary.grad_norm));
    kv(
        "max_volume_error",
        format!("{:.3e}", summary.max_volume_error),
    );
    kv("converged", summary.converged.to_string());
    kv("message", summary.message.clone());
    kv("asphericity", format!("{:.6e}", summary.asphericity));
    for c in &summary.classes {
        let n = c.neighbours;
        kv(&format!("class[{n}].count"), c.count.to_string());
        kv(
            &format!("class[{n}].half_angle_deg_mean"),
            format!("{:.5}", c.half_angle_deg_mean),
        );
        kv(
            &format!("class[{n}].half_angle_deg_std"),
            format!("{:.5}", c.half_angle_deg_std),
        );
        kv(
            &format!("class[{n}].area_ratio_a_b"),
            format!("{:.6}", c.area_ratio_mean),
        );
        kv(
            &format!("class[{n}].height"),
            format!("{:.5}", c.height_mean),
        );
    }
    kv("wall_seconds", format!("{:.3}", summary.wall_seconds));
}
