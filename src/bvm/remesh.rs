//! Interface remeshing inside curved polygons: edge flips, short-edge collapses and long-edge
//! splits, as Surface Evolver users keep refined interfaces healthy with `u` (equiangulation),
//! `t` / `K` (tiny edges, skinny triangles) and refinement of long edges.
//!
//! Why: on a random shell at level ≥ 1, beside each contracted fourfold vertex the refined
//! lateral faces keep "zipping": their triangles degenerate while the junctions they hang on
//! shorten, and no fixed triangulation of that face has a smooth minimum (issue 24). The
//! operations here change only the triangulation *inside* a polygon:
//!
//! - only curved polygons (a flat polygon is the VM's fan, see [`super::Ties`]);
//! - only vertices interior to the polygon (`interior_of == Some(p)`, not tied) are removed or
//!   created; junction points and corners never move and polygon boundaries stay as they are;
//! - every facet keeps its polygon and its orientation (a flip or split rewires triangles in the
//!   orientation of the ones they replace; a collapse renames one vertex).
//!
//! Quality of a triangle: q = 4√3 A / Σℓ² (1 equilateral, 0 degenerate). Lengths are relative to
//! ℓ̄_p, the mean edge of polygon p when the call starts (fixed during the call, so the thresholds
//! do not drift with the operations).
//!
//! **No cycling.** A flip is made only if it raises the pair's minimum quality by the factor
//! `1 + flip_margin` (so within a call the ascending vector of all qualities grows
//! lexicographically with every flip: flips terminate). Across calls the vertices move in
//! between, so a level also remembers every edge a flip or split removed ([`Tabu`]) and never
//! creates it again: each vertex pair is flipped away at most once between two contractions. A
//! collapse is refused if it would create an
//! edge longer than `split_ratio ℓ̄ / HYSTERESIS`, a split if it would create an edge shorter than
//! `HYSTERESIS collapse_ratio ℓ̄` or a triangle of quality below `HYSTERESIS needle_quality`: no
//! split creates a collapse candidate and no collapse a split candidate. A call runs at most
//! `max_passes` passes.
//!
//! Volumes and energy: a split is exact in area and volumes (the midpoint lies on the edge); a
//! flip of a non-planar pair and a collapse change areas and volumes by the size of the deformed
//! element. The caller restores the volumes: the next minimisation starts by projecting onto the
//! volume manifold (`constrained::minimise`'s start restoration; [`super::minimise::Reuse`] sees
//! the new topology key and rebuilds the evaluator, patterns and factorisation).

use super::collapse::Collapses;
use super::mesh::{BvmError, BvmMesh, Facet, Result, Ties};
use crate::constrained::Progress;
use crate::constrained::topology::Change;
use crate::geom::{V3, at, cross, dot, norm, sub};
use std::collections::{BTreeMap, HashSet};

/// Collapses never create an edge longer than the split limit over this, splits never an edge
/// shorter than (or a triangle worse than) this times the collapse limits.
pub const HYSTERESIS: f64 = 1.5;

/// Settings of [`remesh`]; lengths are relative to the polygon's mean edge ℓ̄_p.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct RemeshOptions {
    /// Meshes below this refinement level are left alone (level 0 is a fan per polygon whose
    /// centre is the polygon's one free point).
    pub min_level: usize,
    /// Flip candidates: pairs whose worse triangle has quality below this ...
    pub flip_quality: f64,
    /// ... or whose angles opposite the shared edge sum to more than π + this (radians; not
    /// Delaunay).
    pub flip_angle: f64,
    /// A candidate flips only if the pair's minimum quality rises by the factor 1 + this.
    pub flip_margin: f64,
    /// Interior edges shorter than this × ℓ̄_p collapse ...
    pub collapse_ratio: f64,
    /// ... and so does the shortest edge of a triangle of quality below this (a needle).
    pub needle_quality: f64,
    /// Interior edges longer than this × ℓ̄_p are split at their midpoint.
    pub split_ratio: f64,
    /// Passes (flips, collapses, splits) per polygon and call.
    pub max_passes: usize,
}

impl Default for RemeshOptions {
    fn default() -> Self {
        Self {
            min_level: 1,
            flip_quality: 0.3,
            flip_angle: 0.5,
            flip_margin: 0.05,
            collapse_ratio: 0.1,
            needle_quality: 0.02,
            split_ratio: 2.5,
            max_passes: 8,
        }
    }
}

impl RemeshOptions {
    /// Refuse settings that are out of range or whose hysteresis does not hold (the error names
    /// the field).
    pub fn check(&self) -> Result<()> {
        let fields = [
            ("flip_quality", self.flip_quality, 0.0, 1.0),
            ("flip_angle", self.flip_angle, 0.0, std::f64::consts::PI),
            ("flip_margin", self.flip_margin, 0.0, 1.0),
            ("collapse_ratio", self.collapse_ratio, 0.0, 1.0),
            ("needle_quality", self.needle_quality, 0.0, 1.0 / HYSTERESIS),
            ("split_ratio", self.split_ratio, 1.0, 1e3),
        ];
        for (name, v, lo, hi) in fields {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(BvmError::Input(format!(
                    "remesh {name} must be in [{lo}, {hi}], got {v}"
                )));
            }
        }
        // A split edge's halves must not be collapse candidates.
        if self.split_ratio < 2.0 * HYSTERESIS * self.collapse_ratio {
            return Err(BvmError::Input(format!(
                "remesh split_ratio {} must be >= {HYSTERESIS} x 2 x collapse_ratio {}",
                self.split_ratio, self.collapse_ratio
            )));
        }
        Ok(())
    }
}

/// What [`remesh`] did (summed over calls by [`RemeshReport::absorb`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct RemeshReport {
    pub flips: usize,
    pub collapses: usize,
    pub splits: usize,
    /// Smallest triangle quality in the curved polygons before the (first) call and after the
    /// (last) one.
    pub min_quality_before: f64,
    pub min_quality_after: f64,
}

impl RemeshReport {
    /// No operation, at the mesh's current quality (a level whose remeshing never ran).
    pub fn idle(mesh: &BvmMesh) -> Self {
        let q = min_quality(mesh);
        Self {
            min_quality_before: q,
            min_quality_after: q,
            ..Self::default()
        }
    }

    /// Operations made.
    pub fn changes(&self) -> usize {
        self.flips + self.collapses + self.splits
    }

    /// Add a later call's counts (the qualities become "before the first, after the last").
    pub fn absorb(&mut self, later: &RemeshReport) {
        self.flips += later.flips;
        self.collapses += later.collapses;
        self.splits += later.splits;
        self.min_quality_after = later.min_quality_after;
    }
}

/// q = 4√3 A / Σℓ² of triangle (a, b, c); 0 for a degenerate one.
pub fn quality(a: V3, b: V3, c: V3) -> f64 {
    let l2 = dot(sub(b, a), sub(b, a)) + dot(sub(c, b), sub(c, b)) + dot(sub(a, c), sub(a, c));
    if l2.is_nan() || l2 <= 0.0 {
        return 0.0;
    }
    2.0 * 3f64.sqrt() * norm(cross(sub(b, a), sub(c, a))) / l2
}

/// A face pinched shut along part of its boundary: a triangle whose three points all lie on the
/// face's junctions (no interior point can move to heal it) has closed to a segment, one boundary
/// point pressed onto the opposite junction. Level-0 fans whose centre a contraction or zip
/// merged into the boundary end so; the energy is not smooth there (|p| stays finite while the
/// energy does not move), and the face would part only by a neighbour change.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PinchedFace {
    pub kind: super::mesh::FaceKind,
    /// The face's cell and, for a lateral face, its neighbour.
    pub cells: [Option<usize>; 2],
    /// Its worst triangle's quality ([`quality`]).
    pub quality: f64,
}

/// Triangles of boundary points below this quality are pinches: those measured were 1e-17 …
/// 5e-6, the next-worst triangles of the same shells 1e-3 and above.
pub const PINCH_QUALITY: f64 = 1e-4;

/// The faces of `mesh` pinched at positions `x` ([`PinchedFace`]), worst first.
pub fn pinched_faces(mesh: &BvmMesh, x: &[f64]) -> Vec<PinchedFace> {
    let mut worst: BTreeMap<usize, f64> = BTreeMap::new();
    for f in &mesh.facets {
        if f.v.iter().any(|&v| mesh.interior_of[v].is_some()) {
            continue;
        }
        let q = quality(at(x, f.v[0]), at(x, f.v[1]), at(x, f.v[2]));
        if q < PINCH_QUALITY {
            let w = worst.entry(f.poly).or_insert(q);
            *w = w.min(q);
        }
    }
    let mut out: Vec<PinchedFace> = worst
        .into_iter()
        .map(|(p, quality)| PinchedFace {
            kind: mesh.polygons[p].kind,
            cells: mesh.polygons[p].cells,
            quality,
        })
        .collect();
    out.sort_by(|a, b| a.quality.total_cmp(&b.quality).then(a.cells.cmp(&b.cells)));
    out
}

/// Smallest triangle quality over the facets of curved polygons (1 if there are none).
pub fn min_quality(mesh: &BvmMesh) -> f64 {
    mesh.facets
        .iter()
        .filter(|f| !mesh.polygons[f.poly].flat)
        .map(|f| quality(mesh.pos(f.v[0]), mesh.pos(f.v[1]), mesh.pos(f.v[2])))
        .fold(1.0, f64::min)
}

fn key(a: usize, b: usize) -> (usize, usize) {
    (a.min(b), a.max(b))
}

/// Twice the area vector of (a, b, c).
fn area_vec(x: &[f64], t: [usize; 3]) -> V3 {
    let (a, b, c) = (at(x, t[0]), at(x, t[1]), at(x, t[2]));
    cross(sub(b, a), sub(c, a))
}

fn tri_quality(x: &[f64], t: [usize; 3]) -> f64 {
    quality(at(x, t[0]), at(x, t[1]), at(x, t[2]))
}

fn len(x: &[f64], a: usize, b: usize) -> f64 {
    norm(sub(at(x, a), at(x, b)))
}

/// Angle at vertex c of triangle (a, b, c).
fn angle(x: &[f64], a: usize, b: usize, c: usize) -> f64 {
    let (u, v) = (sub(at(x, a), at(x, c)), sub(at(x, b), at(x, c)));
    norm(cross(u, v)).atan2(dot(u, v))
}

/// `t` rotated so that it starts with the directed edge a → b, if it has it.
fn starting(t: [usize; 3], a: usize, b: usize) -> Option<[usize; 3]> {
    (0..3)
        .find(|&r| t[r] == a && t[(r + 1) % 3] == b)
        .map(|r| [t[r], t[(r + 1) % 3], t[(r + 2) % 3]])
}

/// One polygon's triangles while it is being remeshed, with what they need of the mesh.
struct Local<'a> {
    p: usize,
    tris: Vec<[usize; 3]>,
    lbar: f64,
    interior_of: &'a mut Vec<Option<usize>>,
    ties: &'a Ties,
    x: &'a mut Vec<f64>,
    /// Every edge of the mesh (a boundary pair may be joined in another polygon).
    edges: &'a mut HashSet<(usize, usize)>,
    /// Edges removed by a flip or a split, never created again (see [`Tabu`]).
    tabu: &'a mut HashSet<(usize, usize)>,
    dead: &'a mut Vec<bool>,
    opts: &'a RemeshOptions,
}

impl Local<'_> {
    /// A vertex the remeshing may remove: inside this polygon and free.
    fn movable(&self, v: usize) -> bool {
        self.interior_of[v] == Some(self.p) && !self.ties.is_tied(v)
    }

    /// Edge → the triangles on it, in a deterministic order.
    fn edge_map(&self) -> BTreeMap<(usize, usize), Vec<usize>> {
        let mut m: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
        for (i, t) in self.tris.iter().enumerate() {
            for k in 0..3 {
                m.entry(key(t[k], t[(k + 1) % 3])).or_default().push(i);
            }
        }
        m
    }

    /// The two triangles on interior edge e as (a, b, c) and (b, a, d), with their indices.
    fn pair(
        &self,
        e: (usize, usize),
        on: &[usize],
    ) -> Option<([usize; 3], [usize; 3], usize, usize)> {
        let [i, j] = on else { return None };
        let (ti, tj) = (self.tris[*i], self.tris[*j]);
        if let (Some(a), Some(b)) = (starting(ti, e.0, e.1), starting(tj, e.1, e.0)) {
            return Some((a, b, *i, *j));
        }
        let (a, b) = (starting(ti, e.1, e.0)?, starting(tj, e.0, e.1)?);
        Some((a, b, *i, *j))
    }

    /// The best acceptable flip (worst pair first), applied; false if none.
    fn flip_one(&mut self) -> bool {
        let x = &*self.x;
        let o = self.opts;
        // (old minimum quality, edge, triangle indices, new triangles)
        type Flip = (f64, (usize, usize), [usize; 2], [[usize; 3]; 2]);
        let mut best: Option<Flip> = None;
        for (e, on) in self.edge_map() {
            let Some((t1, t2, i, j)) = self.pair(e, &on) else {
                continue;
            };
            let ([a, b, c], d) = (t1, t2[2]);
            let q_old = tri_quality(x, t1).min(tri_quality(x, t2));
            let non_delaunay =
                angle(x, a, b, c) + angle(x, b, a, d) > std::f64::consts::PI + o.flip_angle;
            if !(q_old < o.flip_quality || non_delaunay)
                || c == d
                || self.edges.contains(&key(c, d))
                || self.tabu.contains(&key(c, d))
            {
                continue;
            }
            let (n1, n2) = ([a, d, c], [d, b, c]);
            let q_new = tri_quality(x, n1).min(tri_quality(x, n2));
            // The old pair's mean normal: the new triangles must not fold against it.
            let nm: V3 = std::array::from_fn(|k| area_vec(x, t1)[k] + area_vec(x, t2)[k]);
            let folds = dot(area_vec(x, n1), nm) <= 0.0 || dot(area_vec(x, n2), nm) <= 0.0;
            if folds || q_new.is_nan() || q_new <= (1.0 + o.flip_margin) * q_old {
                continue;
            }
            if best.as_ref().is_none_or(|b| q_old < b.0) {
                best = Some((q_old, e, [i, j], [n1, n2]));
            }
        }
        let Some((_, e, [i, j], [n1, n2])) = best else {
            return false;
        };
        self.edges.remove(&e);
        self.tabu.insert(e);
        self.edges.insert(key(n1[1], n1[2]));
        self.tris[i] = n1;
        self.tris[j] = n2;
        true
    }

    /// Whether removing interior vertex r into its neighbour k is allowed (module docs).
    fn can_collapse(&self, r: usize, k: usize) -> bool {
        let x = &*self.x;
        let star: Vec<[usize; 3]> = self
            .tris
            .iter()
            .copied()
            .filter(|t| t.contains(&r))
            .collect();
        let on_edge: Vec<&[usize; 3]> = star.iter().filter(|t| t.contains(&k)).collect();
        if on_edge.len() != 2 {
            return false;
        }
        let opp: Vec<usize> = on_edge
            .iter()
            .map(|t| *t.iter().find(|&&v| v != r && v != k).unwrap())
            .collect();
        if opp[0] == opp[1] {
            return false;
        }
        let mut nbrs: Vec<usize> = star.iter().flatten().copied().filter(|&v| v != r).collect();
        nbrs.sort_unstable();
        nbrs.dedup();
        let limit = self.opts.split_ratio * self.lbar / HYSTERESIS;
        for &w in &nbrs {
            if w == k {
                continue;
            }
            // Link condition: only the two opposite vertices may be joined to both (else an edge
            // would be doubled, a non-manifold edge).
            if !opp.contains(&w) && self.edges.contains(&key(k, w)) {
                return false;
            }
            if len(x, k, w) > limit || self.tabu.contains(&key(k, w)) {
                return false;
            }
        }
        let degree = |v: usize| {
            let mut n: Vec<usize> = self
                .tris
                .iter()
                .filter(|t| t.contains(&v))
                .flatten()
                .copied()
                .filter(|&u| u != v)
                .collect();
            n.sort_unstable();
            n.dedup();
            n.len()
        };
        for &c in &opp {
            if self.movable(c) && degree(c) < 4 {
                return false;
            }
            if self.tris.iter().filter(|t| t.contains(&c)).count() < 2 {
                return false;
            }
        }
        if self.movable(k) && degree(k) + nbrs.len() < 7 {
            return false;
        }
        // No triangle of the star may turn over.
        star.iter().filter(|t| !t.contains(&k)).all(|&t| {
            let moved = t.map(|v| if v == r { k } else { v });
            dot(area_vec(x, moved), area_vec(x, t)) > 0.0
        })
    }

    /// The shortest acceptable collapse, applied; false if none.
    fn collapse_one(&mut self) -> bool {
        let x = &*self.x;
        let o = self.opts;
        let mut cands: Vec<(f64, usize, usize)> = Vec::new();
        for (e, on) in self.edge_map() {
            if on.len() != 2 {
                continue;
            }
            let l = len(x, e.0, e.1);
            let needle = on.iter().any(|&i| {
                let t = self.tris[i];
                let shortest = (0..3)
                    .map(|r| len(x, t[r], t[(r + 1) % 3]))
                    .fold(f64::INFINITY, f64::min);
                tri_quality(x, t) < o.needle_quality && l <= shortest
            });
            if !(l < o.collapse_ratio * self.lbar || needle) {
                continue;
            }
            for (r, k) in [(e.0, e.1), (e.1, e.0)] {
                if self.movable(r) {
                    cands.push((l, r, k));
                }
            }
        }
        cands.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
        let Some(&(_, r, k)) = cands.iter().find(|&&(_, r, k)| self.can_collapse(r, k)) else {
            return false;
        };
        let mut nbrs = Vec::new();
        self.tris.retain(|t| !(t.contains(&r) && t.contains(&k)));
        for t in self.tris.iter_mut() {
            if let Some(s) = t.iter().position(|&v| v == r) {
                t[s] = k;
                nbrs.extend(t.iter().copied().filter(|&v| v != k));
            }
        }
        self.edges.retain(|&(a, b)| a != r && b != r);
        for w in nbrs {
            self.edges.insert(key(k, w));
        }
        self.dead[r] = true;
        true
    }

    /// The longest acceptable split, applied; false if none.
    fn split_one(&mut self) -> bool {
        let x = &*self.x;
        let o = self.opts;
        // (length, triangles (a, b, c) and (b, a, d), their indices, midpoint)
        type Split = (f64, [[usize; 3]; 2], [usize; 2], V3);
        let mut best: Option<Split> = None;
        for (e, on) in self.edge_map() {
            let Some((t1, t2, i, j)) = self.pair(e, &on) else {
                continue;
            };
            let l = len(x, e.0, e.1);
            if l.is_nan()
                || l <= o.split_ratio * self.lbar
                || best.as_ref().is_some_and(|b| b.0 >= l)
            {
                continue;
            }
            let ([a, b, c], d) = (t1, t2[2]);
            let m: V3 = std::array::from_fn(|k| 0.5 * (at(x, a)[k] + at(x, b)[k]));
            let short = norm(sub(m, at(x, c))).min(norm(sub(m, at(x, d))));
            let q = [
                quality(at(x, a), m, at(x, c)),
                quality(m, at(x, b), at(x, c)),
                quality(at(x, b), m, at(x, d)),
                quality(m, at(x, a), at(x, d)),
            ]
            .into_iter()
            .fold(1.0, f64::min);
            if short < HYSTERESIS * o.collapse_ratio * self.lbar
                || q < HYSTERESIS * o.needle_quality
            {
                continue;
            }
            best = Some((l, [t1, t2], [i, j], m));
        }
        let Some((_, [[a, b, c], t2], [i, j], m)) = best else {
            return false;
        };
        let d = t2[2];
        let mv = self.x.len() / 3;
        self.x.extend_from_slice(&m);
        self.interior_of.push(Some(self.p));
        self.dead.push(false);
        self.tris[i] = [a, mv, c];
        self.tris[j] = [b, mv, d];
        self.tris.push([mv, b, c]);
        self.tris.push([mv, a, d]);
        self.edges.remove(&key(a, b));
        self.tabu.insert(key(a, b));
        for w in [a, b, c, d] {
            self.edges.insert(key(mv, w));
        }
        true
    }

    /// Passes of flips, collapses and splits until one changes nothing (at most `max_passes`).
    fn run(&mut self, report: &mut RemeshReport) {
        // Each loop below ends: flips by the lexicographic argument, collapses remove a vertex,
        // splits add one only where an edge exceeds a fixed length; the cap is a safety net.
        let cap = 4 * self.tris.len() + 16;
        for _ in 0..self.opts.max_passes {
            let before = report.changes();
            for _ in 0..cap {
                if !self.flip_one() {
                    break;
                }
                report.flips += 1;
            }
            for _ in 0..cap {
                if !self.collapse_one() {
                    break;
                }
                report.collapses += 1;
            }
            for _ in 0..cap {
                if !self.split_one() {
                    break;
                }
                report.splits += 1;
            }
            if report.changes() == before {
                break;
            }
        }
    }
}

/// Remesh the inside of every curved polygon (module docs) at the mesh's positions. Volumes are
/// not restored here. Vertex indices are compacted afterwards (removed interior points dropped,
/// new ones appended), so anything derived from the mesh (evaluator, ties, topology key, a kept
/// factorisation) must be rebuilt when the report shows changes; a call that changes nothing
/// leaves the mesh exactly as it was.
pub fn remesh(mesh: &mut BvmMesh, opts: &RemeshOptions) -> Result<RemeshReport> {
    remesh_with(mesh, opts, &mut Tabu::default())
}

/// The edges a level's remeshing removed by flips and splits, as vertex pairs: a later call
/// never creates them again (by a flip, or by a collapse that would rejoin a split edge's ends).
/// Why: between two calls the minimiser and the averaging move the vertices, so the strict
/// quality rule alone does not stop a pair from flipping back and forth from round to round (it
/// did on a 40-cell random shell: every round flipped, and no round was a fixed point). With the
/// memory, each vertex pair can be flipped away at most once, so flips stop. [`remesh_with`]
/// renumbers it with the mesh; anything else that renumbers vertices (a contraction) must
/// [`Tabu::clear`] it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tabu(HashSet<(usize, usize)>);

impl Tabu {
    pub fn clear(&mut self) {
        self.0.clear();
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// [`remesh`] with the memory of earlier calls at this level (see [`Tabu`]).
pub fn remesh_with(
    mesh: &mut BvmMesh,
    opts: &RemeshOptions,
    tabu: &mut Tabu,
) -> Result<RemeshReport> {
    opts.check()?;
    let mut report = RemeshReport::idle(mesh);
    if mesh.level < opts.min_level {
        return Ok(report);
    }
    let ties = mesh.ties();
    let np = mesh.polygons.len();
    let mut by_poly: Vec<Vec<[usize; 3]>> = vec![Vec::new(); np];
    let mut edges = HashSet::new();
    for f in &mesh.facets {
        by_poly[f.poly].push(f.v);
        for k in 0..3 {
            edges.insert(key(f.v[k], f.v[(k + 1) % 3]));
        }
    }
    let mut dead = vec![false; mesh.n_vertices()];
    let mut changed: Vec<Option<Vec<[usize; 3]>>> = vec![None; np];
    for p in 0..np {
        if mesh.polygons[p].flat || by_poly[p].is_empty() {
            continue;
        }
        let tris = std::mem::take(&mut by_poly[p]);
        let mut e = HashSet::new();
        for t in &tris {
            for k in 0..3 {
                e.insert(key(t[k], t[(k + 1) % 3]));
            }
        }
        let lbar = e.iter().map(|&(a, b)| len(&mesh.x, a, b)).sum::<f64>() / e.len() as f64;
        let before = report.changes();
        let mut local = Local {
            p,
            tris,
            lbar,
            interior_of: &mut mesh.interior_of,
            ties: &ties,
            x: &mut mesh.x,
            edges: &mut edges,
            tabu: &mut tabu.0,
            dead: &mut dead,
            opts,
        };
        local.run(&mut report);
        if report.changes() > before {
            changed[p] = Some(local.tris);
        }
    }
    if report.changes() == 0 {
        return Ok(report);
    }
    // Unchanged polygons keep their facets in order; remeshed ones are appended.
    let mut facets: Vec<Facet> = mesh
        .facets
        .iter()
        .copied()
        .filter(|f| changed[f.poly].is_none())
        .collect();
    for (p, tris) in changed.into_iter().enumerate() {
        for v in tris.into_iter().flatten() {
            facets.push(Facet { v, poly: p });
        }
    }
    mesh.facets = facets;
    let new_index = compact(mesh, &dead);
    tabu.0 = tabu
        .0
        .iter()
        .map(|&(a, b)| (new_index[a], new_index[b]))
        .filter(|&(a, b)| a != usize::MAX && b != usize::MAX)
        .map(|(a, b)| key(a, b))
        .collect();
    report.min_quality_after = min_quality(mesh);
    Ok(report)
}

/// Drop the `dead` vertices (interior points only: corners and junctions keep their order, so
/// the first `n_corners` vertices stay the corners) and renumber everything that names vertices.
fn compact(mesh: &mut BvmMesh, dead: &[bool]) -> Vec<usize> {
    let nv = mesh.n_vertices();
    let mut new_index = vec![usize::MAX; nv];
    let mut n = 0;
    for v in 0..nv {
        if !dead[v] {
            new_index[v] = n;
            n += 1;
        }
    }
    let mut x = Vec::with_capacity(3 * n);
    let mut interior_of = Vec::with_capacity(n);
    for v in (0..nv).filter(|&v| !dead[v]) {
        x.extend_from_slice(&mesh.x[3 * v..3 * v + 3]);
        interior_of.push(mesh.interior_of[v]);
    }
    mesh.n_corners -= dead[..mesh.n_corners].iter().filter(|&&d| d).count();
    for f in mesh.facets.iter_mut() {
        f.v = f.v.map(|v| new_index[v]);
    }
    for p in mesh.polygons.iter_mut() {
        p.corners.iter_mut().for_each(|v| *v = new_index[*v]);
    }
    for (e, _) in mesh.junctions.iter_mut() {
        *e = e.map(|v| new_index[v]);
    }
    mesh.x = x;
    mesh.interior_of = interior_of;
    new_index
}

/// Remeshing as a topology change of [`super::collapse::minimise_changing`] (plain levels), after
/// the collapses if there are any: when a minimisation stops (a collapse is due, or it ended
/// unconverged), contract what collapsed; if nothing did, remesh. Remeshing is never "due" by
/// itself during a minimisation (its checks would cost a pass over the mesh per step).
#[derive(Debug, Clone)]
pub struct CollapsesThenRemesh {
    pub collapses: Option<Collapses>,
    pub opts: RemeshOptions,
    /// Over all calls (None before the first).
    pub report: Option<RemeshReport>,
    pub tabu: Tabu,
}

impl CollapsesThenRemesh {
    pub fn new(collapses: Option<Collapses>, opts: RemeshOptions) -> Self {
        Self {
            collapses,
            opts,
            report: None,
            tabu: Tabu::default(),
        }
    }

    /// One [`remesh`] call, counted in `report`; returns its number of operations.
    pub fn remesh(&mut self, mesh: &mut BvmMesh) -> Result<usize> {
        let r = remesh_with(mesh, &self.opts, &mut self.tabu)?;
        match self.report.as_mut() {
            Some(total) => total.absorb(&r),
            None => self.report = Some(r),
        }
        Ok(r.changes())
    }
}

impl Change<BvmMesh, BvmError> for CollapsesThenRemesh {
    fn due(&mut self, mesh: &BvmMesh, pr: &Progress<'_>) -> bool {
        self.collapses.as_mut().is_some_and(|c| c.due(mesh, pr))
    }

    fn apply(&mut self, mesh: &mut BvmMesh, p: Option<&[f64]>) -> Result<usize> {
        if let Some(c) = self.collapses.as_mut() {
            let n = c.apply(mesh, p)?;
            if n > 0 {
                // The contraction renumbered the vertices.
                self.tabu.clear();
                return Ok(n);
            }
        }
        self.remesh(mesh)
    }

    fn learned(&mut self) -> bool {
        self.collapses.as_mut().is_some_and(|c| c.learned())
    }
}
