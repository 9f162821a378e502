//! The continuum calculator's tests, one crate (one binary to build and link): closed forms
//! against independent computations, the defect core, property tests over the input domain, the
//! scenes, the paper's organoid numbers.

mod bndry_faces;
mod closed_forms;
mod common;
mod defect_core;
mod organoid;
mod props;
mod scenes;
