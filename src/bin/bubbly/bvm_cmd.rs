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

use crate::report::verbose_line;
use bubbly::bvm::io::Report;
use bubbly::pipeline::Event;

/// Progress of a run on stderr: one line per stage, the spinner inside a level, and with
/// `--verbose N` a line every N iterations of the VM start and of each plain level.
pub fn show(bar: Option<&indicatif::ProgressBar>, verbose: usize, e: &Event<'_>) {
    match *e {
        Event::Built { name, n_cells } => eprintln!("bvm: {name}, {n_cells} cells: VM start ..."),
        Event::VmStep {
            iteration,
            energy,
            grad_norm,
            seconds,
        } => verbose_line(verbose, iteration, energy, grad_norm, seconds),
        Event::VmRelaxed { report, t1_flips } => eprintln!(
            "bvm: VM E = {:.10} ({} iterations, {t1_flips} T1 flips, converged = {})",
            report.energy,
            report.iterations,
            report.converged()
        ),
        Event::Resumed {
            path,
            levels_done,
            levels,
        } => eprintln!(
            "bvm: resuming from {} ({levels_done} of {levels} levels done)",
            path.display()
        ),
        Event::Step {
            level,
            last_level,
            iteration,
            energy,
            grad_norm,
            seconds,
        } => {
            verbose_line(verbose, iteration, energy, grad_norm, seconds);
            if let Some(bar) = bar {
                bar.set_message(format!(
                    "level {level}/{last_level}: iteration {iteration}, E = {energy:.10}, |p| = {grad_norm:.2e}"
                ));
            }
        }
        Event::Regularising { level, last_level } => {
            if let Some(bar) = bar {
                bar.set_message(format!(
                    "level {level}/{last_level}: averaging + normal Newton rounds"
                ));
            }
        }
        Event::Collapses { level, stats } => eprintln!(
            "bvm: level {level}: {} topology rounds, {} T1 flips, {} junction edges and {} faces contracted, {} folds resolved",
            stats.rounds,
            stats.t1_flips,
            stats.edges_contracted,
            stats.faces_contracted,
            stats.folds_resolved
        ),
        Event::LevelDone { summary: r } => {
            if let Some(bar) = bar {
                bar.set_message(String::new());
            }
            eprintln!(
                "bvm: level {}: E = {:.10}, {} iterations, |p| = {:.2e}, max|dV| = {:.1e}, converged = {}, {:.1}s",
                r.level,
                r.energy,
                r.iterations,
                r.grad_norm,
                r.max_volume_error,
                r.converged,
                r.wall_seconds
            );
        }
        Event::Saved { .. } => {}
    }
}

/// The BVM's text report.
pub fn print_text(report: &Report) {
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
