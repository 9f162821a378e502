//! The shell pipeline: one [`RunSpec`] → VM start → BVM ladder → measurements → report, the one
//! path that `bubbly shell` (both models), the figures (`fig`) and a library user all call, so the
//! same spec gives the same numbers everywhere.
//!
//! - [`spec`]: [`RunSpec`], typed serde data (the cache key and the checkpoint's inputs), with the
//!   defect-tension rule written once ([`RunSpec::defect_tensions`]);
//! - [`run`](mod@run): the stages ([`relax_vm`], [`bvm_start`], one level at a time) and the
//!   entry points [`run()`](fn@run) (plain) and [`run_observed`] (progress [`Event`]s to a
//!   caller's observer, optional checkpoints); [`rebuild`] of the meshes from a stored result;
//! - [`result`]: [`RunResult`] (what the figures plot and the cache stores), [`VmRun`] and
//!   [`BvmRun`] with the CLI's summaries;
//! - [`checkpoint`]: the run's state saved atomically after the VM start, inside a level and
//!   after every level; resume refuses a file written for another spec;
//! - [`cache`]: the figures' on-disk cache, one JSON file per spec, keyed by it and
//!   [`PRODUCTS_VERSION`].
//!
//! Layering: the pipeline sits above [`crate::shell`] and [`crate::bvm`] (which never import it)
//! and below the binaries. It does not print: progress reaches the caller through the observer.

pub mod cache;
pub mod checkpoint;
pub mod error;
pub mod result;
pub mod run;
pub mod spec;

pub use cache::{PRODUCTS_VERSION, cache_path, load_cached, run_cached, store};
pub use checkpoint::CheckpointOptions;
pub use error::{CheckpointProblem, PipelineError, Result};
pub use result::{BvmRun, CellRow, CollapseStats, RunResult, Side, VmRun, quantile};
pub use run::{
    Event, FileStart, RunOptions, bvm_start, bvm_start_from_file, read_file_shell, rebuild,
    rebuild_mesh, relax_vm, run, run_observed,
};
pub use spec::{
    BendingScheme, CellAttributes, CellSet, FileFormat, RunSpec, SharedFace, ShellSpec, Tangential,
    Topology, VmStart, content_hash,
};

pub use crate::bvm::io::LevelSummary;
pub use crate::bvm::minimise::Method;
