//! The front ends' one entry point: each continuum subcommand and shell run as a function from
//! plain serde input (the CLI's flags, by the same names) to a JSON report `{input, result}`.
//! The `bubbly` CLI and the Python package both call these, so they check the same ranges, say
//! the same messages and give the same numbers.
//!
//! Errors distinguish the user's input ([`ApiError::Input`], a one-line message naming the flag
//! as `--name`) from other failures; a run that did not converge is not an error: its
//! [`Report::not_converged`] says why.

pub mod continuum;
pub mod shell;

use serde_json::{Value, json};

/// Why a call gave no report.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApiError {
    /// The input is outside its domain (the message names the flag).
    #[error("{0}")]
    Input(String),
    /// Anything else.
    #[error("{0}")]
    Failed(String),
    /// The run stopped right after its `checkpoints`-th checkpoint, as asked (a test hook that
    /// stands for a kill).
    #[error("halted after checkpoint {checkpoints}")]
    Halted { checkpoints: usize },
}

pub type Result<T> = std::result::Result<T, ApiError>;

/// One call's report: the inputs as given, the result, and whether every minimisation converged.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub input: Value,
    pub result: Value,
    /// `Some(why)` when a minimisation stopped unconverged (the CLI's exit code 3).
    pub not_converged: Option<String>,
}

impl Report {
    /// `{"version", "input", "result"}`: what `--json` prints.
    pub fn envelope(&self) -> Value {
        json!({ "version": env!("CARGO_PKG_VERSION"), "input": self.input, "result": self.result })
    }
}

pub(crate) fn input(msg: impl std::fmt::Display) -> ApiError {
    ApiError::Input(msg.to_string())
}

pub(crate) fn failed(msg: impl std::fmt::Display) -> ApiError {
    ApiError::Failed(msg.to_string())
}

/// A number as a message shows it: plain when moderate, in exponent form when huge or tiny.
pub fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// Tensions (units of Γ_l) accepted by every call: 10^-2 to 10^2 times the lateral tension covers
/// every epithelium the model describes; beyond, the cells' aspect ratio exceeds ~100 and the
/// continuum descents stop unconverged (measured: `bubbly tip --gamma 1000` before this bound).
pub const TENSION_RANGE: (f64, f64) = (1e-2, 1e2);

/// `--NAME` must be a finite number in [lo, hi].
pub fn in_range(name: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(input(format!(
            "--{name} must be in [{}, {}], got {}",
            num(lo),
            num(hi),
            num(v)
        )))
    }
}

/// `--NAME` must be a finite number in (0, hi].
pub fn positive_up_to(name: &str, v: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 && v <= hi {
        Ok(())
    } else {
        Err(input(format!(
            "--{name} must be in (0, {}], got {}",
            num(hi),
            num(v)
        )))
    }
}

/// A tension flag.
pub fn tension(name: &str, v: f64) -> Result<()> {
    in_range(name, v, TENSION_RANGE.0, TENSION_RANGE.1)
}

/// An optional tension flag.
pub fn tension_opt(name: &str, v: Option<f64>) -> Result<()> {
    v.map_or(Ok(()), |g| tension(name, g))
}
