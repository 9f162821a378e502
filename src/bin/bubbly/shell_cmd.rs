//! `bubbly shell`: build a discrete shell (Caspar–Klug or random), minimise it at V_c = 1, measure
//! it, and print a summary (text or JSON); optionally write VTK and Surface Evolver files.
//!
//! `--model vm` (default) is the vertex model; `--model bvm` continues from the VM minimum into the
//! bubbly vertex model, which is also what `bubbly bvm` runs. Both turn their flags into one
//! `bubbly::api::shell::ShellInput` ([`ShellArgs::input`]), which the library makes a
//! `bubbly::pipeline::RunSpec` and runs through the pipeline, the figures' path too; `bvm_cmd`
//! shows the BVM's progress and prints its report.

use crate::report::{Failure, Outcome, check_optional_output, emit, input, other, spinner};
use bubbly::api::shell::{self as api, Model, Relaxed, ShellInput};
use bubbly::pipeline::RunOptions;
use bubbly::shell::io::{write_fe, write_vtk, write_vtp};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `bubbly shell` (and `bubbly bvm`): the run's (the library's `ShellInput`, each
/// flag declared there once), then the outputs and how the run is executed.
#[derive(Debug, clap::Args)]
pub struct ShellArgs {
    #[command(flatten)]
    pub input: ShellInput,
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
}

/// The BVM-only arguments of `bubbly shell --model bvm` that are the CLI's own: the two flags of
/// `ShellInput::collapses` and the checkpoints.
#[derive(Debug, Clone, clap::Args)]
pub struct BvmExtras {
    /// BVM: contract junction edges and faces that vanish and resolve folded triangles, then
    /// minimise again (`bubbly::bvm::collapse`; between the averaging rounds of a regularised
    /// level; no checkpoints inside a level) [default: on; --no-collapses: off].
    /// Now the default; the flag stays for old scripts.
    #[arg(long, conflicts_with = "no_collapses")]
    pub collapses: bool,
    /// BVM: keep vanishing elements (the scheme before collapses became the default).
    #[arg(long)]
    pub no_collapses: bool,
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

impl ShellArgs {
    /// The library's input of these flags.
    pub fn input(&self) -> ShellInput {
        let b = &self.bvm;
        ShellInput {
            collapses: if b.no_collapses {
                Some(false)
            } else {
                b.collapses.then_some(true)
            },
            ..self.input.clone()
        }
    }

    /// Check the flags, output paths included, before any work.
    fn validate(&self) -> Result<ShellInput, Failure> {
        let i = self.input();
        i.validate()?;
        match i.model {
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
    let bvm = args.input.model == Model::Bvm;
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
            format!("{} (per-cell file)", summary.cells_with_own_tensions),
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
