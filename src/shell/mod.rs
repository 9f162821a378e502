//! Discrete vertex-model shells (SPEC.md "Discrete shells"): closed monolayers of polyhedral cells
//! with exact volume constraints.
//!
//! - [`mesh`]: topology (cells, lateral faces) and the flat vertex array;
//! - [`build`]: Caspar–Klug icosahedral shells and random (RSA + spherical Voronoi) shells;
//! - [`energy`]: surface energy and cell volumes with analytic gradients (classical VM: each polygon
//!   triangulated around the mean of its corners);
//! - [`minimise`]: the shell as a [`crate::constrained::Problem`] (L-BFGS on the manifold
//!   {V_c = 1 for every cell}, with Newton restoration);
//! - [`measure`]: neighbour numbers, opening angles, areas, heights, asphericity;
//! - [`io`]: JSON summary, legacy VTK, Surface Evolver `.fe`; readers of `.fe`, `.vtp`, JSON and
//!   per-cell tension CSVs ([`io::read`]).
//!
//! - [`t1`]: T1 transitions between minimisation rounds, for random shells.
//!
//! Limits: a minimisation keeps its topology, so a random shell minimised without [`t1`] usually
//! ends on a non-smooth point (an edge at zero length) and is reported as not converged; the same
//! holds when a face collapses (e.g. the pentagons' apical faces of CK shells at Γ ≳ 1.5).

pub mod build;
pub mod energy;
pub mod hull;
pub mod io;
pub mod measure;
pub mod mesh;
pub mod minimise;
pub mod t1;

pub use build::{caspar_klug, random_shell};
pub use mesh::Shell;
pub use minimise::{VmProblem, minimise};

/// Errors of the discrete-shell wing, each with the context a user needs.
#[derive(Debug, thiserror::Error)]
pub enum ShellError {
    #[error("invalid shell input: {0}")]
    Input(String),
    #[error(transparent)]
    Solve(#[from] crate::constrained::SolveError),
    #[error("shell construction failed: {0}")]
    Build(String),
    /// A file that could not be read as a shell (names the file and line).
    #[error(transparent)]
    Import(#[from] io::ImportError),
    #[error("cannot write {}: {source}", path.display())]
    Io {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl From<crate::geom::WriteError> for ShellError {
    fn from(e: crate::geom::WriteError) -> Self {
        ShellError::Io {
            path: e.path,
            source: e.source,
        }
    }
}

pub type Result<T> = std::result::Result<T, ShellError>;
