//! Bubbly vertex model (BVM) shells: the VM shell's interfaces made free to curve (paper `sec:bvm`,
//! SPEC.md "Discrete shells").
//!
//! - [`mesh`]: triangulated surface (vertices, facets with tensions, bodies with target volumes,
//!   junction edges); conversion from a VM [`crate::shell::Shell`] (level 0) and refinement;
//! - [`energy`]: surface tension, basal line tension and interfacial bending, body volumes, all with
//!   analytic gradients;
//! - [`minimise`]: projected Newton (and L-BFGS) on the manifold of fixed body volumes, with an
//!   observer entry point, refinement ladders and Richardson extrapolation;
//! - [`hessian`]: the sparse Hessian of the Lagrangian (area, volume, line tension analytic;
//!   bending by coloured finite differences of its analytic gradient);
//! - [`newton`]: the KKT step, factorised by faer's sparse LDLᵀ;
//! - [`collapse`]: contraction of vanishing junction edges and polygons, fold splits, and the
//!   minimisation driver that applies them;
//! - [`measure`]: opening angles and areas per neighbour class;
//! - [`io`]: Surface Evolver `.fe` of the triangulated model, VTK, JSON report.
//!
//! Verified (tests/bvm_*.rs): analytic gradients against finite differences; one free cell → the
//! sphere with h² convergence, two cells → the double bubble; Surface Evolver evaluates the same
//! .fe to the same energy, bending, line and volume values (1e-12) and relaxes it to the same
//! energy (levels 0–2 and the lumen, bending, line-tension variants); every Hessian term matches
//! finite differences of the gradient (tests/bvm_newton.rs).
//!
//! Known limits: vertices slide freely, so the nearly flat faces' tangential modes are soft: L-BFGS
//! needs thousands of iterations to converge the gradient at level 1, Newton tens. At level 2 the
//! free-vertex problem has no smooth minimum: lateral triangles slide into zero area and the
//! energy keeps falling in steps of ~1e-9 relative (Surface Evolver's conjugate gradients do the
//! same), so no method converges the gradient there; runs stop on their iteration or time limit
//! with the energy on that plateau. Where a face collapses (pentagons' luminal faces at Γ ≳ 0.9 on small
//! CK shells, short edges of unannealed random shells) the minimum is not smooth: the run stops on
//! a stall or time limit and says it did not converge; [`collapse`] handles these topologically
//! (contracting vanishing junction edges and faces, splitting a junction where a fan folds onto it)
//! and then converges, on a topology that depends on the order of the collapses. No T1 transitions
//! (a merged fourfold vertex is never split the other way).

pub mod collapse;
pub mod energy;
pub mod hessian;
pub mod io;
pub mod measure;
pub mod mesh;
pub mod minimise;
pub mod newton;
pub mod products;

pub use mesh::{BvmError, BvmMesh, Result};
