//! The pipeline's errors: typed, the shell, BVM and parameter errors kept as their sources.

use serde_json::Value;
use std::path::PathBuf;

/// Errors of a pipeline run. The shell, BVM and parameter errors keep their own text.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// A spec field out of its range.
    #[error("invalid run spec: {field} must be a finite number {need}, got {value}")]
    BadValue {
        field: &'static str,
        value: f64,
        /// "> 0" or ">= 0".
        need: &'static str,
    },
    /// A refinement level above [`super::spec::MAX_LEVEL`].
    #[error(
        "invalid run spec: refinement level {level} is too fine (each level has 4x the \
         triangles); use <= {max}"
    )]
    LevelTooFine { level: usize, max: usize },
    /// A shell file that cannot be read (names the file and line).
    #[error(transparent)]
    Import(#[from] crate::shell::io::ImportError),
    /// Two settings a run cannot honour together (names both, as the CLI spells them).
    #[error("invalid run spec: {0}")]
    Conflict(&'static str),
    /// A file shell whose content is not the one the spec was made for.
    #[error(
        "{}: the file changed since the run spec was made (content hash {expected}, now {found})",
        path.display()
    )]
    FileChanged {
        path: PathBuf,
        expected: String,
        found: String,
    },
    /// A per-cell value (of `list`: `cell_tensions`, `cell_attributes`) the shell cannot take.
    #[error("invalid run spec: {list}: cell {cell} {problem}")]
    CellTension {
        list: &'static str,
        cell: usize,
        problem: String,
    },
    /// A final level below the level the imported mesh already has.
    #[error(
        "invalid run spec: level {level} is below the level {file_level} of the mesh in {}; \
         a run refines, never coarsens",
        path.display()
    )]
    LevelBelowFile {
        level: usize,
        file_level: usize,
        path: PathBuf,
    },
    /// A VM shell asked of a file's cell complex whose corners are no VM shell's.
    #[error(
        "{0}: its cell complex is no VM shell (collapses or scutoid splits changed its topology): \
         it starts a BVM run at its mesh, not a VM run"
    )]
    NoVmShell(String),
    #[error(transparent)]
    Shell(#[from] crate::shell::ShellError),
    #[error(transparent)]
    Bvm(#[from] crate::bvm::BvmError),
    #[error(transparent)]
    Solve(#[from] crate::constrained::SolveError),
    #[error(transparent)]
    Param(#[from] crate::params::ParamError),
    /// A file could not be read.
    #[error("{}: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file could not be written (or its directory made).
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A result or checkpoint could not be serialised.
    #[error("cannot serialise: {0}")]
    Serialise(#[source] serde_json::Error),
    /// A checkpoint that cannot be resumed.
    #[error("{}: {problem}", path.display())]
    Checkpoint {
        path: PathBuf,
        #[source]
        problem: CheckpointProblem,
    },
    /// [`super::CheckpointOptions::halt_after`] was reached: the run stopped right after writing its
    /// `checkpoints`-th checkpoint, as if killed there (a test hook).
    #[error("halted after checkpoint {checkpoints}")]
    Halted { checkpoints: usize },
}

pub type Result<T> = std::result::Result<T, PipelineError>;

/// Why a checkpoint file cannot be resumed.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointProblem {
    #[error("not a bubbly checkpoint ({0})")]
    NotACheckpoint(#[source] serde_json::Error),
    #[error("checkpoint format '{found}', expected '{expected}'")]
    Format {
        found: String,
        expected: &'static str,
    },
    #[error("checkpoint was written for other inputs ({found}); rerun with those or drop --resume")]
    OtherInputs { found: Value },
    #[error("checkpoint mesh is inconsistent")]
    Inconsistent,
}

impl From<crate::geom::WriteError> for PipelineError {
    fn from(e: crate::geom::WriteError) -> Self {
        PipelineError::Write {
            path: e.path,
            source: e.source,
        }
    }
}
