//! What every subcommand shares: the exit codes, the one JSON layout, the text report, output
//! paths checked before any work, input ranges, and progress bars on stderr.

use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The exit codes, as `--help` shows them.
pub const EXIT_CODES: &str = "Exit codes: 0 done (converged), 2 bad input (a one-line message naming the flag), \
3 ran but did not converge (the report is still printed, with converged = false), 1 any other failure.";

/// How a command that ran to its end came out.
#[must_use]
pub enum Done {
    Ok,
    /// The report was printed; exit code 3.
    NotConverged(String),
}

/// Why a command stopped before its report.
pub enum Failure {
    /// The user's input is outside its domain: exit code 2.
    Input(String),
    /// Anything else: exit code 1.
    Other(String),
}

pub type Outcome = Result<Done, Failure>;

impl Failure {
    pub fn code(&self) -> u8 {
        match self {
            Failure::Input(_) => 2,
            Failure::Other(_) => 1,
        }
    }

    pub fn message(&self) -> &str {
        match self {
            Failure::Input(m) | Failure::Other(m) => m,
        }
    }
}

/// Bad input: exit code 2.
pub fn input(msg: impl std::fmt::Display) -> Failure {
    Failure::Input(msg.to_string())
}

/// Another failure: exit code 1.
pub fn other(msg: impl std::fmt::Display) -> Failure {
    Failure::Other(msg.to_string())
}

impl From<bubbly::api::ApiError> for Failure {
    fn from(e: bubbly::api::ApiError) -> Self {
        match e {
            bubbly::api::ApiError::Input(m) => Failure::Input(m),
            bubbly::api::ApiError::Failed(m) => Failure::Other(m),
            e @ bubbly::api::ApiError::Halted { .. } => Failure::Other(e.to_string()),
        }
    }
}

/// Print a library report (`--json`: its envelope) and turn its convergence into the outcome.
pub fn finish(json_mode: bool, r: bubbly::api::Report) -> Outcome {
    emit(json_mode, r.input, r.result)?;
    Ok(r.not_converged.map_or(Done::Ok, Done::NotConverged))
}

/// An output file named by `--FLAG`: its folder must exist and the path must not be a folder, so
/// a run never computes for minutes and then fails to write.
pub fn check_output(flag: &str, path: &Path) -> Result<(), Failure> {
    if path.as_os_str().is_empty() {
        return Err(input(format!("--{flag}: empty path")));
    }
    if path.is_dir() {
        return Err(input(format!(
            "--{flag} {}: is a folder, not a file",
            path.display()
        )));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(input(format!(
            "--{flag} {}: the folder {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    Ok(())
}

/// [`check_output`] for an optional flag.
pub fn check_optional_output(flag: &str, path: Option<&PathBuf>) -> Result<(), Failure> {
    path.map_or(Ok(()), |p| check_output(flag, p))
}

/// Print a result: the JSON envelope, or `key = value` lines with nested keys dotted. A
/// non-finite number never reaches the output: serde_json writes it as null, the text as "null".
pub fn emit(json_mode: bool, input: Value, result: Value) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    if json_mode {
        let report = bubbly::api::Report {
            input,
            result,
            not_converged: None,
        };
        let text = serde_json::to_string_pretty(&report.envelope()).map_err(other)?;
        let _ = writeln!(out, "{text}");
    } else {
        let mut lines = Vec::new();
        flatten("", &result, &mut lines);
        let width = lines.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
        for (k, v) in lines {
            let _ = writeln!(out, "{k:<width$} = {v}");
        }
    }
    Ok(())
}

fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, String)>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        Value::Array(xs) if xs.iter().any(|x| x.is_object()) => {
            for (i, x) in xs.iter().enumerate() {
                flatten(&format!("{prefix}[{i}]"), x, out);
            }
        }
        Value::String(s) => out.push((prefix.to_string(), s.clone())),
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

/// Write a file atomically ([`bubbly::geom::write_atomic`]); its folder was checked up front.
pub fn write_file(path: &Path, contents: &[u8]) -> Result<(), Failure> {
    bubbly::geom::write_atomic(path, contents).map_err(other)
}

/// A progress bar with `len` steps on stderr, if stderr is a terminal (None otherwise, so logs
/// and pipes stay clean).
pub fn progress(len: u64, what: &str) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{msg} [{bar:30}] {pos}/{len} ({elapsed}, eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_string());
    Some(bar)
}

/// A spinner on stderr for runs of unknown length, if stderr is a terminal.
pub fn spinner() -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new_spinner();
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    Some(bar)
}
