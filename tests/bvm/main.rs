//! The BVM's tests, one crate: mesh and refinement, gradients and Hessian against finite
//! differences, exact limits (sphere, double bubble), Newton and resume, normal motion,
//! regularised levels, collapse handling, the pipeline's products, Surface Evolver cross-checks.

mod arbiter;
mod collapse;
mod common;
mod evolver;
#[path = "../support/evolver.rs"]
mod evolver_support;
mod gradients;
mod hybrid;
mod io;
mod limits;
mod mesh;
mod newton;
mod normal;
mod products;
mod regularise;
mod remesh;
mod scutoid;
mod t1;
