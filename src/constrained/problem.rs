//! What a model gives the constrained minimiser. Positions are 3 coordinates per point; the
//! constraints are one value per body (its volume) with a sparse Jacobian whose pattern is fixed
//! for a topology: body b's entries `off[b]..off[b+1]` sit at points `point[e]`.

use super::{Basis, V3};

pub trait Problem {
    /// Number of coordinates (3 per point).
    fn n_dof(&self) -> usize;
    /// The Jacobian's pattern (off: one more than the number of bodies; point per entry).
    fn jacobian_pattern(&self) -> (&[usize], &[usize]);
    /// The constraint targets V₀,b.
    fn targets(&self) -> Vec<f64>;
    /// E(x), its gradient written into `g` (every entry).
    fn energy_grad(&mut self, x: &[f64], g: &mut [f64]) -> f64;
    /// V_b(x) into `values`, and ∂V_b/∂x at the pattern's entries into `jac` if given.
    fn constraints(&mut self, x: &[f64], values: &mut [f64], jac: Option<&mut [V3]>);
    /// A typical edge length at x: caps line-search steps.
    fn step_scale(&self, x: &[f64]) -> f64;
    /// The points' allowed displacements for the whole minimisation, fixed at the start x
    /// (None: every point moves freely).
    fn bases(&mut self, _x: &[f64]) -> Option<Vec<Basis>> {
        None
    }
    /// The Hessian and KKT solve for Newton steps (None: first order only).
    fn second_order(&mut self) -> Option<&mut dyn SecondOrder> {
        None
    }
}

/// Why a [`SecondOrder`] step could not be set up or solved: the solver's failure, never the
/// user's input (the driver raises μ on a failed solve; a failed set-up ends the run).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SecondOrderError {
    #[error("sparse symbolic factorisation failed: {0}")]
    Symbolic(String),
    #[error("out of memory for the sparse factorisation")]
    OutOfMemory,
    /// A zero pivot (or another failure of the numeric LDLᵀ).
    #[error("numeric factorisation failed: {0}")]
    Numeric(String),
    #[error("non-finite solution")]
    NonFinite,
    #[error("KKT system not prepared")]
    NotPrepared,
}

/// The KKT system of a projected Newton step,
/// `[H + μI, Jᵀ; J, 0] [d; ν] = [−p; 0]`, H the Hessian of the Lagrangian E − λ·V.
pub trait SecondOrder {
    /// Assemble H at x with multipliers λ (the KKT's symbolic analysis on first use; `bases` the
    /// driver's, so the system is solved in their coordinates).
    fn prepare(
        &mut self,
        x: &[f64],
        lambda: &[f64],
        bases: Option<&[Basis]>,
    ) -> Result<(), SecondOrderError>;
    /// Solve for the tangent step d with shift μ, `jac` the (projected) Jacobian at x; returns
    /// the relative residual, or Err on a failed factorisation.
    fn solve(
        &mut self,
        jac: &[V3],
        mu: f64,
        p: &[f64],
        d: &mut [f64],
    ) -> Result<f64, SecondOrderError>;
    /// Numeric factorisations so far.
    fn factorisations(&self) -> usize;
}
