//! The VM shells' tests, one crate: builders, gradients against finite differences, the
//! constrained minimiser on VM shells, T1 flips, Surface Evolver cross-checks.

mod build;
mod evolver;
mod gradients;
mod io;
mod minimise;
mod t1;
