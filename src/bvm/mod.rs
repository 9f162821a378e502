//! Bubbly vertex model (BVM) shells: the VM shell's interfaces made free to curve (paper `sec:bvm`,
//! SPEC.md "Discrete shells").
//!
//! - [`mesh`]: triangulated surface (vertices, facets with tensions, bodies with target volumes,
//!   junction edges); conversion from a VM [`crate::shell::Shell`] (level 0) and refinement;
//! - [`energy`]: surface tension, basal line tension and interfacial bending, body volumes, all with
//!   analytic gradients;
//! - [`minimise`]: L-BFGS on the manifold of fixed body volumes, refinement ladders and Richardson
//!   extrapolation;
//! - [`measure`]: opening angles and areas per neighbour class;
//! - [`io`]: Surface Evolver `.fe` of the triangulated model, VTK, JSON report.

pub mod energy;
pub mod io;
pub mod measure;
pub mod mesh;
pub mod minimise;

pub use mesh::{BvmError, BvmMesh, Result};
