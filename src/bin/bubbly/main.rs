//! `bubbly`: the command-line face of the library. Each subcommand prints a short text report, or
//! with `--json` one JSON object `{"version", "input", "result"}` (docs/json.md). Errors go to
//! stderr as one line naming the flag; the exit codes are in [`report::EXIT_CODES`].

mod bvm_cmd;
mod continuum_cmd;
mod report;
mod shell_cmd;
mod sweep_cmd;

use clap::{Parser, Subcommand};
use report::{Done, EXIT_CODES};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "bubbly",
    version,
    about = "Cell bulging and extrusion at topological defects in curved epithelia",
    long_about = "Cell bulging and extrusion at topological defects in curved epithelia.\n\n\
        Units: Γ_l = 1 and cell volume V = 1, so tensions are in units of Γ_l, lengths in V^(1/3), \
        energies in Γ_l V^(2/3); angles are in degrees.",
    after_help = EXIT_CODES
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// E_core of a defect cell at one (δ/2, a): cap heights from the volume constraint.
    #[command(after_help = EXIT_CODES, allow_negative_numbers = true)]
    Core(continuum_cmd::CoreArgs),
    /// The VM reference at an icosahedral tip: δ/2 minimising the defect model on the vertex line.
    #[command(after_help = EXIT_CODES, allow_negative_numbers = true)]
    TipVm(continuum_cmd::TipArgs),
    /// A bubbly defect at an icosahedral tip: VM reference, local minimum, extruded, fully bulged.
    #[command(after_help = EXIT_CODES, allow_negative_numbers = true)]
    Tip(continuum_cmd::TipArgs),
    /// A defect in a curvature-screened sphere (fixed R_B = 3 r0_hex, background radius R_bg);
    /// the line scene with --line-tension > 0.
    #[command(after_help = EXIT_CODES, allow_negative_numbers = true)]
    Screened(continuum_cmd::ScreenedArgs),
    /// The critical defect tension below which the bulged minimum gives way (screened scene).
    #[command(after_help = EXIT_CODES, allow_negative_numbers = true)]
    Critical(continuum_cmd::CriticalArgs),
    /// An energy landscape E(δ/2, a) and ΔE against the VM reference, written as CSV.
    #[command(after_help = EXIT_CODES, allow_negative_numbers = true)]
    Landscape(continuum_cmd::LandscapeArgs),
    /// Discrete shells: vertex model (--model vm) or bubbly vertex model (--model bvm).
    #[command(after_help = EXIT_CODES, allow_negative_numbers = true)]
    Shell(shell_cmd::ShellArgs),
    /// Bubbly vertex-model shells: the same as `shell --model bvm`.
    #[command(after_help = EXIT_CODES, allow_negative_numbers = true)]
    Bvm(shell_cmd::ShellArgs),
    /// Parameter sweeps from a TOML plan, locally or as a SLURM job array.
    #[command(subcommand, after_help = EXIT_CODES)]
    Sweep(sweep_cmd::SweepCommand),
}

fn main() -> ExitCode {
    // A closed pipe (`bubbly ... | head`) ends the process quietly, as for other Unix tools,
    // instead of a panic in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default action of one signal before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            // clap's usage errors on one line too, exit code 2.
            let text = e.to_string();
            let lines: Vec<&str> = text
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
                .collect();
            let msg = lines.join("; ");
            eprintln!(
                "bubbly: {}",
                msg.strip_prefix("error: ")
                    .map_or(msg.clone(), |m| format!("error: {m}"))
            );
            return ExitCode::from(2);
        }
    };
    let outcome = match cli.command {
        Command::Core(a) => continuum_cmd::core(&a),
        Command::TipVm(a) => continuum_cmd::tip_vm(&a),
        Command::Tip(a) => continuum_cmd::tip(&a),
        Command::Screened(a) => continuum_cmd::screened(&a),
        Command::Critical(a) => continuum_cmd::critical(&a),
        Command::Landscape(a) => continuum_cmd::landscape(&a),
        Command::Shell(a) => shell_cmd::shell(&a),
        Command::Sweep(c) => sweep_cmd::sweep(&c),
        Command::Bvm(mut a) => {
            a.input.model = bubbly::api::shell::Model::Bvm;
            shell_cmd::shell(&a)
        }
    };
    match outcome {
        Ok(Done::Ok) => ExitCode::SUCCESS,
        Ok(Done::NotConverged(why)) => {
            let why = why.strip_prefix("not converged: ").unwrap_or(&why);
            eprintln!("bubbly: not converged: {why}");
            ExitCode::from(3)
        }
        Err(f) => {
            eprintln!("bubbly: error: {}", f.message());
            ExitCode::from(f.code())
        }
    }
}
