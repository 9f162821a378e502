//! One volume-constrained minimiser for any problem: minimise E(x) subject to V_b(x) = V₀,b for
//! every body b, x the 3D positions of points. The VM shells ([`crate::shell`]) and the BVM meshes
//! ([`crate::bvm`]) are two [`Problem`]s; everything below the energy lives here once:
//!
//! - [`problem`]: the trait a model implements (energy and gradient, constraint values and sparse
//!   Jacobian, optionally a second-order KKT step);
//! - [`basis`]: per-point allowed displacement spaces (normal motion);
//! - [`gram`]: the sparse Gram matrix J Jᵀ and its Jacobi-preconditioned conjugate gradients;
//! - [`workspace`]: projection onto the tangent space and Newton restoration onto the manifold;
//! - [`lbfgs`]: the L-BFGS memory and two-loop recursion;
//! - [`driver`]: the minimisation loop (L-BFGS, projected Newton with a Levenberg–Marquardt shift,
//!   and their combinations), its options, the typed [`Termination`], the observer and the
//!   resumable [`SolverState`];
//! - [`topology`]: the one restart-on-topology-change loop (T1 flips, contractions, fold
//!   resolutions are its changes).

pub mod basis;
pub mod driver;
pub mod gram;
pub mod lbfgs;
pub mod problem;
pub mod topology;
pub mod workspace;

pub use basis::Basis;
pub use driver::{
    Control, Method, Progress, Report, Session, SolverOptions, SolverState, Stall, StallTest,
    Termination, minimise,
};
pub use problem::{Problem, SecondOrder, SecondOrderError};
pub use workspace::Workspace;

/// A point's 3-vector.
pub type V3 = [f64; 3];

/// What stopped a constrained minimisation before it could report a [`Termination`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    #[error("{what} must be a finite number > 0, got {value}")]
    BadOption { what: &'static str, value: f64 },
    #[error("the start is not finite ({what})")]
    NonFiniteStart { what: &'static str },
    #[error("volume restoration failed: non-finite volume")]
    NonFiniteVolume,
    #[error("volume restoration failed: max |V - V0| = {error:.3e} after {steps} Newton steps")]
    Restore { error: f64, steps: usize },
    #[error("volume restoration failed: cannot reach the target volumes from the start: {0}")]
    StartUnreachable(Box<SolveError>),
    #[error("{method:?} needs a second-order problem (a Hessian), which this one lacks")]
    NoHessian { method: Method },
    #[error("a resumed state does not fit the problem: {0}")]
    Resume(&'static str),
    #[error("Hessian or KKT set-up failed: {0}")]
    SecondOrder(#[from] SecondOrderError),
}

pub type Result<T> = std::result::Result<T, SolveError>;

/// Σ aᵢ bᵢ in index order (every reduction of the minimiser uses this order).
pub(crate) fn dotv(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
