//! Checkpoints of a run ([`super::run_observed`]): the state is saved atomically (temporary file,
//! then rename) after the VM start, after every level and, inside a plain level, every
//! [`CheckpointOptions::every_seconds`] with the current positions and the minimiser's whole
//! [`crate::constrained::SolverState`]. A resumed run skips the finished levels and continues a
//! plain level from that state; a collapse or regularised level is not saved inside, so it is
//! redone from its start (positions round-trip exactly: serde_json's `float_roundtrip`). Either
//! way the resumed run is the uninterrupted one bit for bit, a wall-clock limit aside (tested on
//! plain levels: `library_run_halts_and_resumes`, `a_resumed_level_is_the_uninterrupted_level`
//! in tests/cli/pipeline.rs). The file records the spec, and a resume with
//! another spec is refused.

use super::error::{CheckpointProblem, PipelineError, Result};
use super::result::{CellRow, CollapseStats, Side};
use super::spec::RunSpec;
use crate::bvm::BvmMesh;
use crate::bvm::energy::EnergyParts;
use crate::bvm::io::LevelSummary;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Where and how often a run saves its state, and whether it starts from it.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckpointOptions {
    pub path: PathBuf,
    /// Continue from `path` (it must exist and match the spec) instead of starting afresh.
    pub resume: bool,
    /// Inside a level, save at most every this many seconds (0: after every accepted step).
    /// Levels ≥ 2 with tangential averaging and levels with collapse handling save only at their
    /// end.
    pub every_seconds: f64,
    /// Test hook: stop with [`PipelineError::Halted`] right after the K-th checkpoint is written,
    /// as a kill at that moment would.
    pub halt_after: Option<usize>,
}

impl CheckpointOptions {
    /// Save to `path` every 30 s inside a level; no resume, no halt.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            resume: false,
            every_seconds: 30.0,
            halt_after: None,
        }
    }
}

pub const FORMAT: &str = "bubbly-bvm-checkpoint-4";

/// What a checkpoint must match: the spec without its wall-clock limit (a resumed run gets its own
/// time budget; every other field determines the result).
pub fn inputs(spec: &RunSpec) -> Value {
    let mut v = serde_json::to_value(spec).unwrap_or(Value::Null);
    if let Value::Object(m) = &mut v {
        m.remove("max_seconds");
    }
    v
}

/// The state of a run between its stages (what a checkpoint file holds).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct State {
    pub format: String,
    /// [`inputs`] of the spec.
    pub inputs: Value,
    /// The relaxed VM shell's polygons and its side of the result (None: no VM start, a run
    /// from a file's cell complex).
    pub shell_cells: Vec<Vec<usize>>,
    pub t1_flips: usize,
    pub vm: Option<Side>,
    pub vm_half_angle_deg: Vec<(usize, f64)>,
    /// Finished levels 0..levels.len().
    pub levels: Vec<LevelSummary>,
    /// Every cell measured at each finished level's minimum (absent in older checkpoints).
    #[serde(default)]
    pub level_cells: Vec<Vec<CellRow>>,
    /// Energy terms of the last finished level.
    pub parts: EnergyParts,
    /// Collapse handling so far (None: not asked for).
    pub collapses: Option<CollapseStats>,
    /// The mesh at level `levels.len()` (not yet minimised there), or the last level's minimum
    /// when every level is done.
    pub mesh: BvmMesh,
    /// Iterations already spent on the current (unfinished) level's mesh.
    pub level_iterations: usize,
    /// The minimiser's whole state inside the current plain level (positions, gradients, L-BFGS
    /// memory, Newton shift, counters), so a resumed level continues exactly where it stopped.
    #[serde(default)]
    pub solver: Option<crate::constrained::SolverState>,
    /// Wall time spent before this checkpoint.
    pub seconds: f64,
}

/// Writes checkpoints (if asked for) and counts them, for the halt hook.
pub(super) struct Saver<'a> {
    pub(super) opts: Option<&'a CheckpointOptions>,
    pub(super) written: usize,
}

impl Saver<'_> {
    /// Save `st` if checkpoints are on; [`PipelineError::Halted`] right after the K-th one if the
    /// halt hook says so. Returns whether a file was written.
    pub(super) fn save(&mut self, st: &State) -> Result<bool> {
        let Some(o) = self.opts else {
            return Ok(false);
        };
        let text = serde_json::to_string(st).map_err(PipelineError::Serialise)?;
        crate::geom::write_atomic(&o.path, text)?;
        self.written += 1;
        if o.halt_after == Some(self.written) {
            return Err(PipelineError::Halted {
                checkpoints: self.written,
            });
        }
        Ok(true)
    }
}

/// Read a checkpoint and check it belongs to `want` ([`inputs`]) and is consistent.
pub fn load(path: &Path, want: &Value) -> Result<State> {
    let bad = |problem| PipelineError::Checkpoint {
        path: path.to_path_buf(),
        problem,
    };
    let text = std::fs::read_to_string(path).map_err(|source| PipelineError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let st: State =
        serde_json::from_str(&text).map_err(|e| bad(CheckpointProblem::NotACheckpoint(e)))?;
    if st.format != FORMAT {
        return Err(bad(CheckpointProblem::Format {
            found: st.format,
            expected: FORMAT,
        }));
    }
    if &st.inputs != want {
        return Err(bad(CheckpointProblem::OtherInputs { found: st.inputs }));
    }
    let m = &st.mesh;
    let (nv, nb) = (m.n_vertices(), m.bodies.len());
    if m.x.len() != 3 * nv
        || m.x.iter().any(|v| !v.is_finite())
        || m.facets.iter().any(|f| f.v.iter().any(|&v| v >= nv))
        || m.polygons
            .iter()
            .any(|p| p.bodies.iter().flatten().any(|&b| b >= nb))
        || st.levels.len() > m.level + 1
        || st
            .vm
            .as_ref()
            .is_some_and(|vm| st.shell_cells.len() != vm.cells.len())
    {
        return Err(bad(CheckpointProblem::Inconsistent));
    }
    Ok(st)
}
