//! bubbly: mechanics of cell bulging and extrusion at topological defects in curved epithelial sheets.
//!
//! The wings share one set of parameters:
//! - [`continuum`]: a defect cell (any regular n-gon) in a mean-field tissue, after the paper's
//!   `sec:continuum` and its appendices (see `../shared/SPEC.md` for our reading and errata);
//! - [`shell`]: discrete vertex-model shells (Caspar–Klug and random) with exact volume constraints;
//! - [`bvm`]: the bubbly vertex model on those shells (curved interfaces, refinement);
//! - [`constrained`]: the one volume-constrained minimiser both shell models use;
//! - [`pipeline`]: one run of a shell as data ([`pipeline::RunSpec`]): VM start, BVM ladder,
//!   measurements, cache and checkpoints; what the CLI and the figures both call;
//! - [`api`]: each CLI subcommand as a function of plain serde input (the flags), returning the
//!   JSON report: what the CLI and the Python package call.
//!
//! Below all: [`params`], [`geom`] (3-vectors, triangles, atomic file writes) and [`hash`] (the
//! one FNV-1a of cache keys and file hashes).
//!
//! Dimensionless units throughout: lateral tension Γ_l = 1 and cell volume V = 1.
//!
//! Cargo features: `render` (the shell renderer `render`, PNG via `png`), `cli` (the `bubbly`
//! binary's crates: clap, csv, indicatif, libc) and `plot` (the `fig` binary: plotters), all on by
//! default. `--no-default-features` builds the library alone, without any front-end crate.

pub mod api;
pub mod bvm;
pub mod constrained;
pub mod continuum;
pub mod geom;
pub mod hash;
pub mod params;
pub mod pipeline;
#[cfg(feature = "render")]
pub mod render;
pub mod shell;
pub mod sweep;

pub use params::{Options, Polygon, Tensions, Tissue};
