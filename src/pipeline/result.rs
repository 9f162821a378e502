//! What a run gives: [`RunResult`] (plain data, what the figures plot and the cache stores), and
//! the fuller [`VmRun`] / [`BvmRun`] the CLI prints ([`VmRun::summary`], [`BvmRun::report`]).

use super::error::Result;
use super::spec::RunSpec;
use crate::bvm::BvmMesh;
use crate::bvm::energy::EnergyParts;
use crate::bvm::io::{LevelSummary, Report, lumen_volume};
use crate::bvm::measure::BvmMeasure;
use crate::bvm::minimise::richardson;
use crate::constrained::Report as VmReport;
use crate::params::{Tensions, Tissue};
use crate::shell::Shell;
use crate::shell::io::Summary;
pub use crate::shell::measure::{CellRow, quantile};
use crate::shell::measure::{ClassStats, ShellMeasure, class_stats};
use serde::{Deserialize, Serialize};

/// One model's side of a run (VM or BVM).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Side {
    pub converged: bool,
    pub message: String,
    pub energy: f64,
    pub asphericity: f64,
    pub mean_radius: f64,
    pub cells: Vec<CellRow>,
    /// Final vertex positions (for [`super::rebuild`]).
    pub x: Vec<f64>,
}

/// What collapse handling did over a run's levels ([`crate::bvm::collapse`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct CollapseStats {
    /// Minimisation (or averaging) rounds that ended in a repair.
    pub rounds: usize,
    pub edges_contracted: usize,
    pub faces_contracted: usize,
    pub folds_resolved: usize,
    /// T1 flips of short lateral faces ([`crate::bvm::t1`], the `t1` topology policy).
    #[serde(default)]
    pub t1_flips: usize,
    /// One-sided neighbour changes ([`crate::bvm::scutoid`], the `scutoid` topology policy).
    #[serde(default)]
    pub scutoids: usize,
}

impl CollapseStats {
    /// A level's collapse handling, with its T1 flips.
    pub(super) fn of(c: &crate::bvm::collapse::CollapseReport, t1_flips: usize) -> Self {
        Self {
            rounds: c.rounds,
            edges_contracted: c.edges_contracted,
            faces_contracted: c.faces_contracted,
            folds_resolved: c.folds_split,
            t1_flips,
            scutoids: 0,
        }
    }

    pub(super) fn add(&mut self, o: &CollapseStats) {
        self.rounds += o.rounds;
        self.edges_contracted += o.edges_contracted;
        self.faces_contracted += o.faces_contracted;
        self.folds_resolved += o.folds_resolved;
        self.t1_flips += o.t1_flips;
        self.scutoids += o.scutoids;
    }
}

/// The result of a run: plain data, cached by the figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    pub spec: RunSpec,
    pub n_cells: usize,
    /// The VM shell's polygons after T1 flips (corner indices), for [`super::rebuild`] (empty
    /// without a VM start).
    pub shell_cells: Vec<Vec<usize>>,
    pub t1_flips: usize,
    /// The VM start; None for a run from a file's cell complex that is no VM shell (its topology
    /// changed by collapses or scutoid splits): it starts at the mesh.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vm: Option<Side>,
    pub bvm: Side,
    pub levels: Vec<LevelSummary>,
    /// Every cell measured at each level's minimum, `level_cells[k]` at `levels[k]` (so the
    /// level-to-level change of a shape can be read from one run; absent in older results).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub level_cells: Vec<Vec<CellRow>>,
    /// Every BVM level converged (the VM's state, if it ran, is in `vm.converged`).
    pub converged: bool,
    /// The last BVM level's minimiser message.
    pub message: String,
    /// Collapse handling summed over the levels (None: `spec.collapses` is off).
    pub collapses: Option<CollapseStats>,
    /// Wall time of the whole run (all sessions of a resumed one).
    pub wall_seconds: f64,
    /// The final BVM mesh when collapses changed its topology (for [`super::rebuild`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<BvmMesh>,
}

impl RunResult {
    /// The VM start's side; an error for a run started at a file's cell complex (no VM start).
    pub fn vm_side(&self) -> super::Result<&Side> {
        self.vm
            .as_ref()
            .ok_or_else(|| super::PipelineError::NoVmShell(self.spec.shell.name()))
    }
}

impl Side {
    /// Per-class statistics ([`class_stats`]), classes in increasing neighbour number.
    pub fn classes(&self) -> Vec<ClassStats> {
        class_stats(&self.cells)
    }

    pub fn class(&self, n: usize) -> Option<ClassStats> {
        self.classes().into_iter().find(|c| c.neighbours == n)
    }
}

/// The VM start of a run (a `--model vm` run is this alone).
#[derive(Debug, Clone)]
pub struct VmRun {
    /// The relaxed shell (after T1 flips).
    pub shell: Shell,
    pub report: VmReport,
    pub t1_flips: usize,
    pub measure: ShellMeasure,
    /// Wall time of building, relaxing and measuring.
    pub wall_seconds: f64,
}

impl VmRun {
    /// The VM side of a [`RunResult`].
    pub fn side(&self) -> Side {
        Side {
            converged: self.report.converged(),
            message: self.report.termination.to_string(),
            energy: self.report.energy,
            asphericity: self.measure.asphericity,
            mean_radius: self.measure.mean_radius,
            cells: self.measure.cells.iter().map(CellRow::from).collect(),
            x: self.shell.x.clone(),
        }
    }

    /// Mean opening angle (degrees) per neighbour class, as the shell measurement gives it.
    pub fn half_angle_deg(&self) -> Vec<(usize, f64)> {
        self.measure
            .classes
            .iter()
            .map(|c| (c.neighbours, c.half_angle_deg_mean))
            .collect()
    }

    /// The summary `bubbly shell --model vm` prints (h̃ from the continuum tissue of Γ_a, Γ_b).
    pub fn summary(&self, spec: &RunSpec) -> Result<Summary> {
        let h = Tissue::new(Tensions::new(spec.gamma_a, spec.gamma_b)?).height;
        let mut s = Summary::new(
            &spec.shell.name(),
            &self.shell,
            &self.report,
            &self.measure,
            h,
        );
        s.t1_flips = self.t1_flips;
        s.wall_seconds = self.wall_seconds;
        // The run's tensions, not the per-cell mean (0.9000000000000027 after a sum, or a mean
        // that hides the --cell-tensions cells).
        s.gamma_a = spec.gamma_a;
        s.gamma_b = spec.gamma_b;
        s.cells_with_own_tensions = spec.cell_tensions.len()
            + spec
                .cell_attributes
                .iter()
                .filter(|a| a.has_tension())
                .count();
        Ok(s)
    }
}

/// A whole run: the cached result and what the CLI prints and writes besides.
#[derive(Debug, Clone)]
pub struct BvmRun {
    pub result: RunResult,
    /// The final BVM mesh (at `spec.level`).
    pub mesh: BvmMesh,
    pub measure: BvmMeasure,
    /// Energy terms of the last level.
    pub parts: EnergyParts,
    /// The VM start's mean opening angle per class ([`VmRun::half_angle_deg`]).
    pub vm_half_angle_deg: Vec<(usize, f64)>,
}

impl BvmRun {
    /// The report `bubbly shell --model bvm --json` prints.
    pub fn report(&self) -> Report {
        let r = &self.result;
        let spec = &r.spec;
        let last = r.levels.last().expect("level 0 at least");
        let energies: Vec<f64> = r.levels.iter().map(|l| l.energy).collect();
        Report {
            shell: spec.shell.name(),
            n_cells: self.mesh.n_cells(),
            gamma_a: spec.gamma_a,
            gamma_b: spec.gamma_b,
            kappa_if: spec.kappa,
            line_tension: spec.line_tension,
            lumen_ratio: spec.lumen_ratio,
            defect_gamma: spec.defect_gamma,
            vm_energy: r.vm.as_ref().map(|v| v.energy),
            vm_converged: r.vm.as_ref().map(|v| v.converged),
            level: self.mesh.level,
            energy: last.energy,
            parts: self.parts,
            iterations: last.iterations,
            grad_norm: last.grad_norm,
            max_volume_error: last.max_volume_error,
            converged: r.converged,
            message: last.message.clone(),
            extrapolation: richardson(&energies),
            levels: r.levels.clone(),
            vm_half_angle_deg: self.vm_half_angle_deg.clone(),
            lumen_volume: lumen_volume(&self.mesh),
            measure: self.measure.clone(),
            wall_seconds: r.wall_seconds,
        }
    }
}
