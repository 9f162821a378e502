//! bubbly: mechanics of cell bulging and extrusion at topological defects in curved epithelial sheets.
//!
//! Two wings share one set of parameters:
//! - [`continuum`]: a defect cell (any regular n-gon) in a mean-field tissue, after the paper's
//!   `sec:continuum` and its appendices (see `../shared/SPEC.md` for our reading and errata);
//! - [`shell`]: discrete vertex-model shells (Caspar–Klug and random) with exact volume constraints.
//!
//! Dimensionless units throughout: lateral tension Γ_l = 1 and cell volume V = 1.

pub mod bvm;
pub mod constrained;
pub mod continuum;
pub mod estimates;
pub mod geom;
pub mod params;
pub mod render;
pub mod shell;

pub use params::{Options, Polygon, Tensions, Tissue};
