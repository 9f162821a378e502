//! T1 transitions of the BVM at level 0: a lateral face (the junction between two cells, its
//! apical and its basal edge) that has become short is flipped to the other pair of cells, on the
//! apical and the basal side at once, as Surface Evolver users resolve a fourfold junction with
//! `t` and `pop`. The cells stay prisms (one lateral face per neighbour pair, identical apical
//! and basal networks, as the paper's model requires).
//!
//! One copy of each algorithm: the level-0 mesh is read back as the VM [`Shell`] it was built
//! from ([`to_shell`]: corners and their positions), flipped by [`crate::shell::t1::flip_laterals`],
//! and rebuilt by [`BvmMesh::from_shell`] ([`rebuild`]: per-cell tensions, lumen, κ_if, τ and the
//! centre points of the polygons that survive are carried over). The loop is
//! [`crate::constrained::topology::minimise_with_changes`] with [`JunctionFlips`] as its change.
//!
//! When: a face's width, the mean of its apical and basal edge lengths (the edge of the cells'
//! mid-plane network), falls below `rlen` × the mean junction length ℓ̄. The new face is born
//! with the same width (both its edges `rlen` ℓ̄ long, across the old edge's midpoint), so as
//! `rlen` → 0 the flip changes the energy by O(`rlen`) (energy continuity).
//!
//! Cannot cycle (a tabu rule): a pair of cells that lost its face by a flip never gets one back
//! by a flip. Every flip removes a pair for good, so a run makes at most as many flips as there
//! are neighbour pairs. A face that keeps shrinking after its flip is refused (it is tabu) and is
//! left to contraction ([`super::collapse`]), as are faces that shrink on one side only (a
//! scutoid-like shape a prism cannot take): a whole-face flip does not resolve those.

use super::collapse::{Collapses, dist, mean_junction_length as mean_junction};
use super::mesh::{BodyKind, BvmError, BvmMesh, FaceKind, Result};
use crate::constrained::Progress;
use crate::constrained::topology::Change;
use crate::shell::Shell;
use crate::shell::t1::{Flip, flip_laterals};
use std::collections::{HashMap, HashSet};

/// Settings of [`JunctionFlips`].
#[derive(Debug, Clone, PartialEq)]
pub struct T1Options {
    /// Flip a lateral face whose width (mean of its apical and basal edges) is below this × ℓ̄.
    pub rlen: f64,
    /// How often (in accepted steps) a running minimisation checks for short faces.
    pub check_every: usize,
    /// Rounds of flips at most.
    pub max_rounds: usize,
}

impl Default for T1Options {
    /// 0.1 ℓ̄, checked every 5 steps, at most 50 rounds.
    fn default() -> Self {
        Self {
            rlen: 0.1,
            check_every: 5,
            max_rounds: 50,
        }
    }
}

/// Is this mesh a plain level 0 built by [`BvmMesh::from_shell`] (no contraction, no fold split
/// or edge flip since)?
/// Then its first 2M vertices are the shell's corners, polygon 2c and 2c+1 are cell c's apical and
/// basal faces, and the rest are the lateral quads.
pub fn is_plain_level0(mesh: &BvmMesh) -> bool {
    let m = mesh.n_corners;
    let nc = mesh.n_cells();
    mesh.level == 0
        && mesh.n_vertices() == 2 * m + mesh.polygons.len()
        && mesh.polygons.len() >= 2 * nc
        // Still one fan per polygon around its own centre (no fold split since).
        && mesh.polygons.iter().map(|p| p.corners.len()).sum::<usize>() == mesh.facets.len()
        && mesh.facets.iter().all(|f| f.v[0] == 2 * m + f.poly)
        && (0..mesh.polygons.len()).all(|p| mesh.interior_of[2 * m + p] == Some(p))
        && mesh.polygons.iter().enumerate().all(|(i, p)| {
            if i < 2 * nc {
                let want = if i % 2 == 0 {
                    FaceKind::Apical
                } else {
                    FaceKind::Basal
                };
                p.kind == want && p.cells[0] == Some(i / 2)
            } else {
                p.kind == FaceKind::Lateral && p.corners.len() == 4
            }
        })
}

/// The VM shell a plain level-0 mesh stands for: cells from the basal polygons, the corners'
/// positions, per-cell tensions, Γ_l and the cell volume target. None if the mesh is not a plain
/// level 0 ([`is_plain_level0`]).
pub fn to_shell(mesh: &BvmMesh) -> Option<Shell> {
    if !is_plain_level0(mesh) {
        return None;
    }
    let m = mesh.n_corners;
    let nc = mesh.n_cells();
    let cells: Vec<Vec<usize>> = (0..nc)
        .map(|c| {
            mesh.polygons[2 * c + 1]
                .corners
                .iter()
                .map(|&v| v - m)
                .collect()
        })
        .collect();
    let mut shell = Shell::from_cells(cells, mesh.x[..6 * m].to_vec(), 1.0, 1.0).ok()?;
    for c in 0..nc {
        shell.gamma_a[c] = mesh.polygons[2 * c].tension;
        shell.gamma_b[c] = mesh.polygons[2 * c + 1].tension;
    }
    shell.gamma_l = mesh.polygons.get(2 * nc).map_or(1.0, |p| p.tension);
    shell.target_volume = mesh.bodies[0].target;
    Some(shell)
}

/// Which interface a polygon is, by the cells it separates (apical/basal: its cell).
fn polygon_key(p: &super::mesh::Polygon) -> (u8, usize, usize) {
    let a = p.cells[0].unwrap_or(usize::MAX);
    let b = p.cells[1].unwrap_or(usize::MAX);
    (p.kind as u8, a.min(b), a.max(b))
}

/// Level 0 of `shell`, with what `old` (a plain level 0) carried besides the shell: the lumen
/// (same target), κ_if, τ, and the centre points of the polygons between the same cells (new
/// polygons start at their corners' mean).
pub fn rebuild(old: &BvmMesh, shell: &Shell) -> Result<BvmMesh> {
    let mut mesh = BvmMesh::from_shell(shell)?;
    let m = old.n_corners;
    let old_centre: HashMap<_, usize> = old
        .polygons
        .iter()
        .enumerate()
        .map(|(i, p)| (polygon_key(p), 2 * m + i))
        .collect();
    let m_new = mesh.n_corners;
    for (i, p) in mesh.polygons.iter().enumerate() {
        if let Some(&v) = old_centre.get(&polygon_key(p)) {
            let w = 2 * m_new + i;
            for a in 0..3 {
                mesh.x[3 * w + a] = old.x[3 * v + a];
            }
        }
    }
    if let Some(l) = old.lumen() {
        let id = mesh.bodies.len();
        for p in mesh.polygons.iter_mut() {
            if p.kind == FaceKind::Apical {
                p.bodies[1] = Some(id);
            }
        }
        mesh.bodies.push(super::mesh::Body {
            kind: BodyKind::Lumen,
            target: old.bodies[l].target,
        });
    }
    mesh.kappa = old.kappa;
    mesh.line_tension = old.line_tension;
    Ok(mesh)
}

/// Width of each lateral face of `shell` at positions x (the mean of its apical and basal edge).
fn widths(shell: &Shell, x: &[f64]) -> Vec<f64> {
    shell
        .laterals
        .iter()
        .map(|l| {
            let (j, k) = (l.corners[0], l.corners[1]);
            0.5 * (dist(x, shell.apical(j), shell.apical(k))
                + dist(x, shell.basal(j), shell.basal(k)))
        })
        .collect()
}

/// T1 flips of short lateral faces of a plain level-0 mesh, with the tabu list that keeps them
/// from cycling, as a topology change.
#[derive(Debug, Clone, Default)]
pub struct JunctionFlips {
    pub opts: T1Options,
    /// Pairs of cells that lost their face by a flip (never re-created).
    pub tabu: HashSet<(usize, usize)>,
    /// Every flip made, in order.
    pub flips: Vec<Flip>,
    /// The cells of the mesh `due` checks against (rebuilt after every flip).
    shell: Option<Shell>,
}

impl JunctionFlips {
    pub fn new(opts: T1Options) -> Self {
        Self {
            opts,
            ..Self::default()
        }
    }

    /// The faces to flip at x (width below the threshold, the flip not tabu), widest last.
    fn candidates(&self, shell: &Shell, x: &[f64], lbar: f64) -> Vec<(f64, usize)> {
        let lim = self.opts.rlen * lbar;
        widths(shell, x)
            .into_iter()
            .enumerate()
            .filter(|&(_, w)| w < lim)
            .map(|(i, w)| (w, i))
            .collect()
    }

    /// One round of flips at the mesh's positions; returns the number made.
    pub fn flip(&mut self, mesh: &mut BvmMesh) -> Result<usize> {
        let Some(mut shell) = to_shell(mesh) else {
            return Ok(0);
        };
        let lbar = mean_junction(mesh, &mesh.x);
        let cand = self.candidates(&shell, &mesh.x, lbar);
        if cand.is_empty() {
            return Ok(0);
        }
        let tabu = &self.tabu;
        let made = flip_laterals(
            &mut shell,
            cand,
            self.opts.rlen * lbar,
            &mut |_, created| !tabu.contains(&created),
        )
        .map_err(|e| BvmError::Shell(e.to_string()))?;
        if made.is_empty() {
            return Ok(0);
        }
        *mesh = rebuild(mesh, &shell)?;
        for f in &made {
            self.tabu.insert(f.removed);
        }
        self.flips.extend_from_slice(&made);
        self.shell = None;
        Ok(made.len())
    }

    /// Is a flip due at positions x of `mesh`?
    pub fn is_due(&mut self, mesh: &BvmMesh, x: &[f64]) -> bool {
        // After a contraction or a fold split no flip can be made (and the cached shell is stale).
        if !is_plain_level0(mesh) {
            self.shell = None;
            return false;
        }
        if self
            .shell
            .as_ref()
            .is_none_or(|s| s.n_corners != mesh.n_corners)
        {
            self.shell = to_shell(mesh);
        }
        let Some(shell) = &self.shell else {
            return false;
        };
        let lbar = mean_junction(mesh, x);
        let lim = self.opts.rlen * lbar;
        let w = widths(shell, x);
        // Due only if some short face could be flipped (its new pair not tabu, not neighbours).
        let cand: Vec<usize> = (0..w.len()).filter(|&i| w[i] < lim).collect();
        if cand.is_empty() {
            return false;
        }
        let mut trial = shell.clone();
        let n = trial.x.len();
        trial.x.copy_from_slice(&x[..n]);
        let tabu = &self.tabu;
        flip_laterals(
            &mut trial,
            cand.into_iter().map(|i| (w[i], i)).collect(),
            lim,
            &mut |_, created| !tabu.contains(&created),
        )
        .is_ok_and(|f| !f.is_empty())
    }
}

impl Change<BvmMesh, BvmError> for JunctionFlips {
    fn due(&mut self, mesh: &BvmMesh, pr: &Progress<'_>) -> bool {
        pr.iteration.is_multiple_of(self.opts.check_every.max(1)) && self.is_due(mesh, &pr.state.x)
    }

    fn apply(&mut self, mesh: &mut BvmMesh, _p: Option<&[f64]>) -> Result<usize> {
        self.flip(mesh)
    }
}

/// The `t1` policy's change at level 0: T1 flips of short faces while the mesh is a plain level 0
/// and a flip is possible; otherwise, contraction of vanishing elements and fold resolution
/// ([`super::collapse::Collapses`]), after which the mesh is no longer a plain level 0 and no
/// further flips are made.
#[derive(Debug, Clone)]
pub struct FlipsThenCollapses {
    pub flips: JunctionFlips,
    pub collapses: Collapses,
}

impl Change<BvmMesh, BvmError> for FlipsThenCollapses {
    fn due(&mut self, mesh: &BvmMesh, pr: &Progress<'_>) -> bool {
        self.flips.due(mesh, pr) || self.collapses.due(mesh, pr)
    }

    fn apply(&mut self, mesh: &mut BvmMesh, p: Option<&[f64]>) -> Result<usize> {
        match self.flips.flip(mesh)? {
            0 => self.collapses.apply(mesh, p),
            n => Ok(n),
        }
    }

    fn learned(&mut self) -> bool {
        self.collapses.learned()
    }
}
