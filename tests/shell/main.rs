//! The VM shells' tests, one crate: builders, gradients against finite differences, the
//! constrained minimiser on VM shells, T1 flips, Surface Evolver cross-checks.

mod arbiter;
mod build;
mod evolver;
#[path = "../support/evolver.rs"]
mod evolver_support;
mod gradients;
mod io;
mod minimise;
mod t1;
