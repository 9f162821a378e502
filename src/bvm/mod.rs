//! Bubbly vertex model (BVM) shells: the VM shell's interfaces made free to curve (paper `sec:bvm`,
//! SPEC.md "Discrete shells").
//!
//! - [`mesh`]: triangulated surface (vertices, facets with tensions, bodies with target volumes,
//!   junction edges); conversion from a VM [`crate::shell::Shell`] (level 0) and refinement;
//! - [`energy`]: surface tension, basal line tension and interfacial bending, body volumes, all with
//!   analytic gradients;
//! - [`minimise`]: projected Newton (and L-BFGS) on the manifold of fixed body volumes, with an
//!   observer entry point and Richardson extrapolation;
//! - [`hessian`]: the sparse Hessian of the Lagrangian (area, volume, line tension analytic;
//!   bending by coloured finite differences of its analytic gradient);
//! - [`newton`]: the KKT step, factorised by faer's sparse LDLᵀ;
//! - [`regularise`]: levels ≥ 2 made well-posed, as Surface Evolver users do with `V` and
//!   `hessian_normal`: tangential vertex averaging alternated with normal-motion Newton solves
//!   (each in the vertices' allowed bases) until both are at their fixed point up to a rigid
//!   motion, optionally with collapse handling between the rounds;
//! - [`ladder`]: the one refinement ladder (minimise, refine, repeat) and [`ladder::Tangential`],
//!   which decides which levels are free and which regularised;
//! - [`collapse`]: contraction of vanishing junction edges and polygons, fold splits and flips,
//!   and the minimisation driver that applies them;
//! - [`remesh`]: flips, short-edge collapses and long-edge splits inside curved polygons (their
//!   boundaries, junction points and corners untouched), between regularised rounds or when a
//!   plain level's minimisation stops (`--remesh`);
//! - [`t1`]: T1 flips of lateral faces that narrow on both sides at level 0 (the `t1` topology
//!   policy), through the VM shell's flip, with a tabu rule against cycling;
//! - [`scutoid`]: one-sided neighbour changes at any level (the `scutoid` topology policy): a
//!   vertex where four or more cells meet on one side splits the other way there when it is pulled
//!   open, leaving a four-cell vertex inside the layer; tabu against cycling;
//! - [`measure`]: opening angles and areas per neighbour class;
//! - [`io`]: Surface Evolver `.fe` of the triangulated model, VTK, JSON report.
//!
//! Verified (tests/bvm/): analytic gradients against finite differences; one free cell → the
//! sphere with h² convergence, two cells → the double bubble; Surface Evolver evaluates the same
//! .fe to the same energy, bending, line and volume values (1e-12) and relaxes it to the same
//! energy (levels 0–2 and the lumen, bending, line-tension variants); every Hessian term matches
//! finite differences of the gradient (tests/bvm/newton.rs).
//!
//! Known limits: with every vertex free, the nearly flat faces' tangential modes are soft (L-BFGS
//! needs thousands of iterations at level 1, Newton tens), and at level ≥ 2 of a shell the
//! free-vertex problem has no smooth minimum: triangles slide into zero area while the energy
//! creeps down by ~1e-9 relative per hundred steps (Surface Evolver's conjugate gradients do the
//! same). `regularise` gives those levels a converged minimum instead, 9.5e-5 relative above that
//! plateau on the (2,0) shell at level 2, with the exact limits (sphere, double bubble) and h²
//! convergence kept. Where a face collapses (pentagons' luminal faces at Γ ≳ 0.9 on small CK
//! shells, short edges of random shells) the minimum is not smooth: a plain run stops on a stall
//! or time limit and says it did not converge; [`collapse`] handles these topologically
//! (contracting vanishing junction edges and faces, splitting a junction or flipping an edge where
//! a fan folds) and then converges, on a topology that depends on the order of the collapses. Under
//! the paper's fixed topology a merged fourfold vertex is never split the other way; [`t1`] flips
//! faces before they vanish, but only faces that narrow on both sides; [`scutoid`] splits such
//! vertices on one side.

pub mod collapse;
pub mod energy;
pub mod hessian;
pub mod io;
pub mod ladder;
pub mod measure;
pub mod mesh;
pub mod minimise;
pub mod newton;
pub mod regularise;
pub mod remesh;
pub mod scutoid;
pub mod t1;

pub use mesh::{BendingScheme, BvmError, BvmMesh, CellSet, Result, SharedFace, Ties};
