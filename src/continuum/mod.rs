//! Continuum calculator: one defect cell (a regular n-gon frustum with spherical caps) in a
//! mean-field tissue (`sec:continuum`).
//!
//! - [`core`]: the defect cell itself: vertex line, cap heights from the volume constraint, E_core.
//! - [`tissue`]: the mean-field tissue terms, one function per term of the paper.
//! - [`rb`]: the buckling radius R_B minimising the tissue energy, and the 1D Brent minimiser.
//! - [`scene`]: plain data naming which terms a figure uses, and its energy.
//! - [`solve`]: VM reference, landscapes, local minima, folds.
//! - [`products`], [`accuracy`]: what the figures plot, and the solvers' speed against error.
//!
//! Imports run one way: `core`, `tissue`, `rb` ← `scene` ← `solve` ← `products`, `accuracy`.

pub mod accuracy;
pub mod core;
pub mod products;
pub mod rb;
pub mod scene;
pub mod solve;
pub mod tissue;

use crate::params::ParamError;

/// What went wrong in the continuum calculator, with the point at which it happened.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContinuumError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("infeasible: {reason} at δ/2 = {half_angle_deg:.6}°, a = {a:.6}")]
    Infeasible {
        reason: &'static str,
        half_angle_deg: f64,
        a: f64,
    },
    #[error("outside the domain: {0}")]
    Domain(String),
    #[error("solver failed: {0}")]
    Solver(String),
    /// `critical`: the bulged minimum was tracked down to Γ_defect = `lowest` and never gave way,
    /// so there is no critical tension (an answer, not a failure).
    #[error("no critical tension: the bulged minimum survives down to Γ_defect = {lowest:.3e}")]
    NoCrossing { lowest: f64 },
}

pub type Result<T> = std::result::Result<T, ContinuumError>;

pub(crate) fn infeasible(reason: &'static str, half_angle: f64, a: f64) -> ContinuumError {
    ContinuumError::Infeasible {
        reason,
        half_angle_deg: half_angle.to_degrees(),
        a,
    }
}
