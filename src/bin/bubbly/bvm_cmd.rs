//! `bubbly shell --model bvm` (alias `bubbly bvm`): a bubbly vertex-model shell. Builds a VM shell
//! (Caspar–Klug or random, random shells with T1 transitions), minimises it as a VM (the BVM's
//! start, as in the paper), frees every polygon's centre (level 0), refines `--refine` times
//! relaxing each level at fixed cell volumes, and reports energies per level with their Richardson
//! extrapolation, the convergence state and the opening angles by class next to the VM's. Options:
//! interfacial bending, a lumen at V/V_VM, basal line tension, defect tensions.
//!
//! The run itself is `bubbly::pipeline::run_observed` on the flags' `RunSpec` (the figures' runs
//! too); this module shows its progress (a spinner on a terminal, one line per stage on stderr)
//! and prints the report. Levels ≥ 2 use `--tangential average` by default (tangential vertex
//! averaging alternated with normal-motion Newton solves, `bubbly::bvm::regularise`): the
//! free-vertex problem has no smooth minimum there.
//!
//! With `--checkpoint FILE` the pipeline saves the run's state (atomically: temporary file, then
//! rename) after the VM start, every `--checkpoint-every` seconds inside a level and after every
//! level; `--resume` continues from that file: finished levels are not redone, a plain level
//! continues from the minimiser's saved state and a collapse or regularised level (not saved
//! inside) is redone from its start, so the result is the uninterrupted run's, bit for bit. The
//! file records the inputs and a resume with different inputs is refused.

use bubbly::api::shell::ShellInput;
use bubbly::bvm::io::Report;
use bubbly::pipeline::Event;
use std::time::Instant;

/// Default progress: a line every this many steps of a BVM level (a (4,0) level-1 Newton step
/// took 0.11 s, so a line every ~1 s there; 10 s needs steps of 1 s, a level-2 (6,0) one) ...
pub const BVM_EVERY: usize = 10;
/// ... and of the VM start (an L-BFGS step of the (20,0) VM takes ~2 ms).
pub const VM_EVERY: usize = 1000;

/// How a run reports its progress on stderr: `prefix` names the model (`vm:`, `bvm:`), `every`
/// the step lines (None: none; `--quiet` silences everything), `input` the stall hints' spec.
pub struct Progress {
    pub prefix: &'static str,
    pub vm_every: Option<usize>,
    pub bvm_every: Option<usize>,
    pub quiet: bool,
    pub input: Option<ShellInput>,
    pub clock: Instant,
    pub bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    fn line(&self, msg: std::fmt::Arguments<'_>) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(b) => b.println(format!("{}: {msg}", self.prefix)),
            None => eprintln!("{}: {msg}", self.prefix),
        }
    }

    /// Whether step `iteration` gets a line (the volume error is computed only then).
    fn due(every: Option<usize>, iteration: usize) -> bool {
        every.is_some_and(|n| n > 0 && iteration > 0 && iteration.is_multiple_of(n))
    }

    fn step(&self, stage: &str, iteration: usize, energy: f64, grad: f64, dv: f64) {
        self.line(format_args!(
            "{stage} iter {iteration:6}  E = {energy:.10}  |p| = {grad:.3e}  max|V-1| = {dv:.1e}  {:.1} s",
            self.clock.elapsed().as_secs_f64()
        ));
    }

    /// One event of the run: a line per stage, every N steps, the spinner inside a level.
    pub fn show(&self, e: &Event<'_>) {
        match *e {
            Event::Built { name, n_cells } => {
                self.line(format_args!("{name}, {n_cells} cells: VM start ..."))
            }
            Event::VmStep {
                iteration,
                energy,
                grad_norm,
                max_volume_error,
                ..
            } => {
                if Self::due(self.vm_every, iteration) {
                    self.step("VM", iteration, energy, grad_norm, max_volume_error.get());
                }
            }
            Event::VmRelaxed { report, t1_flips } => self.line(format_args!(
                "VM E = {:.10} ({} iterations, {t1_flips} T1 flips, converged = {})",
                report.energy,
                report.iterations,
                report.converged()
            )),
            Event::Resumed {
                path,
                levels_done,
                levels,
            } => self.line(format_args!(
                "resuming from {} ({levels_done} of {levels} levels done)",
                path.display()
            )),
            Event::Step {
                level,
                last_level,
                iteration,
                energy,
                grad_norm,
                max_volume_error,
                ..
            } => {
                if Self::due(self.bvm_every, iteration) {
                    let stage = format!("level {level}/{last_level}");
                    self.step(&stage, iteration, energy, grad_norm, max_volume_error.get());
                }
                if let Some(bar) = &self.bar {
                    bar.set_message(format!(
                        "level {level}/{last_level}: iteration {iteration}, E = {energy:.10}, |p| = {grad_norm:.2e}"
                    ));
                }
            }
            Event::Regularising { level, last_level } => {
                self.line(format_args!(
                    "level {level}/{last_level}: tangential averaging + normal Newton rounds"
                ));
            }
            Event::BendingStage {
                level,
                stage,
                stages,
                scale,
            } => self.line(format_args!(
                "level {level}: κ_if × {scale:e} (stage {stage}/{stages} of the κ_if ramp)"
            )),
            Event::Collapses { level, stats } => self.line(format_args!(
                "level {level}: {} topology rounds, {} T1 flips, {} scutoid splits, {} junction edges and {} faces contracted, {} folds resolved",
                stats.rounds,
                stats.t1_flips,
                stats.scutoids,
                stats.edges_contracted,
                stats.faces_contracted,
                stats.folds_resolved
            )),
            Event::LevelDone { summary: r } => {
                if let Some(bar) = &self.bar {
                    bar.set_message(String::new());
                }
                self.line(format_args!(
                    "level {}: E = {:.10}, {} iterations, |p| = {:.2e}, max|dV| = {:.1e}, converged = {}, {:.1}s",
                    r.level,
                    r.energy,
                    r.iterations,
                    r.grad_norm,
                    r.max_volume_error,
                    r.converged,
                    r.wall_seconds
                ));
                if let Some(m) = &r.remesh {
                    self.line(format_args!("level {}: remeshed: {}", r.level, remesh_line(m)));
                }
                if !r.converged {
                    // The spec is rebuilt only here, when a level stalls.
                    let spec = self.input.as_ref().and_then(|i| i.spec().ok());
                    let hint = spec.map_or(String::new(), |s| {
                        format!(": {}", bubbly::api::shell::level_hint(&s, r))
                    });
                    self.line(format_args!("level {} stalled ({}){hint}", r.level, r.message));
                }
            }
            Event::Saved { .. } => {}
        }
    }
}

/// A level's remeshing counts in one line.
fn remesh_line(m: &bubbly::bvm::remesh::RemeshReport) -> String {
    format!(
        "{} flips, {} collapses, {} splits, min quality {:.3e} -> {:.3e}",
        m.flips, m.collapses, m.splits, m.min_quality_before, m.min_quality_after
    )
}

/// The BVM's text report.
pub fn print_text(report: &Report) {
    let kv = |k: &str, v: String| println!("{k:<28} = {v}");
    kv("shell", report.shell.clone());
    kv("n_cells", report.n_cells.to_string());
    kv("gamma_a", report.gamma_a.to_string());
    kv("gamma_b", report.gamma_b.to_string());
    kv(
        "vm_energy",
        report.vm_energy.map_or(
            "none (started at the file's mesh: no VM shell)".into(),
            |e| format!("{e:.12}"),
        ),
    );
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
        if let Some(m) = &l.remesh {
            kv(&format!("levels[{}].remesh", l.level), remesh_line(m));
        }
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
