//! Topological handling of collapsing interfaces: contraction of vanishing junction edges and
//! polygons, resolution of folded facets, and a minimisation driver that applies them whenever
//! something collapses and minimises again.
//!
//! Why: where a face or a junction edge of the BVM shrinks to zero size (pentagons' luminal faces,
//! short edges of random shells), the minimum of the fixed-topology energy lies on the boundary of
//! its domain and the projected gradient never vanishes there (the energy of a vanishing face is a
//! cone, |x|, at its tip). Merging the vanishing element's vertices into one removes that boundary:
//! the contracted mesh has a smooth minimum that Newton converges. A contraction of an element that
//! already has zero size changes neither the energy nor the volumes, so the contracted minimum is
//! the same configuration with the gradient now well defined (merged junction vertices carry the
//! sum of the forces of the vertices they replace).
//!
//! The same cone appears where a facet folds: a fan centre reaches the junction edge opposite it
//! (the face wants to bend beyond what one fan can), or a corner reaches an interior edge (the
//! polygon is no longer star-shaped from its centre). The first is resolved by making the centre a
//! point of that junction ([`split_junction`], which adds a point the junction can bend at: the
//! level-0 energy can then fall below that of a plain fan), the second by an edge flip
//! ([`flip_edge`]).
//!
//! Layout after a contraction: vertex indices are compacted in their old order (each merged class
//! takes the place of its lowest index), so the first `n_corners` vertices are still the surviving
//! VM corners; polygons that lost all but two corners are removed (their interior points merge into
//! their corners' class) and the remaining polygons, facets and `interior_of` are renumbered.
//! Bodies and their targets are unchanged. Not done: T1 splitting of a merged (fourfold) vertex in
//! the other direction, and faces that collapse to a line rather than a point.

use super::energy::tri_area_grad;
use super::mesh::{BvmError, BvmMesh, Facet, Polygon, Result};
use super::minimise::{BvmReport, minimise_observed};
use crate::constrained::topology::{Change, Outcome, WhenNothingToChange, minimise_with_changes};
use crate::constrained::{Progress, SolverOptions, Termination};
use std::collections::HashMap;
use std::time::Instant;

/// Settings of [`minimise_with_collapses`]. Sizes are relative to the mean junction-edge length
/// ℓ̄; an element is a junction edge (its two ends) or a polygon (all its vertices), its size the
/// largest distance of its corners from their mean.
#[derive(Debug, Clone, PartialEq)]
pub struct CollapseOptions {
    /// Elements smaller than this × ℓ̄ are contracted in any case.
    pub rtol: f64,
    /// Elements smaller than this × ℓ̄ are contracted if they are being pulled shut: shrinking
    /// them uniformly lowers the energy at a rate (projected gradient, per unit of size) above
    /// `pull_tol` × ℓ̄ (tensions are O(1)). A collapsing element keeps a finite pull as its size goes
    /// to zero (its energy is a cone there); at a smooth minimum the pull vanishes with the
    /// gradient, so short but stable elements are kept.
    pub pull_rtol: f64,
    pub pull_tol: f64,
    /// How often (in accepted steps) a running minimisation checks for collapsed elements.
    pub check_every: usize,
    /// Maximum number of contraction rounds (the iteration limit, shared by the rounds, bounds a
    /// run too): 200 stopped the 400-cell random shell at Γ = 0.5 short of its level-0 minimum,
    /// which takes 282–326 rounds (most of them fold resolutions).
    pub max_rounds: usize,
    /// A face left with two corners by a contraction is zipped along its two chains instead of
    /// merged into a point ([`contract_with`]). On by default: merged into a point, a lateral
    /// face whose apical and basal junctions have shut takes its whole vertical junction (both
    /// its corners) with it, which at level 1 of a tall random shell (100 cells, seed 1, Γ = 0.5)
    /// raised the energy by up to 13 in one contraction and made the level climb from 263 to 304
    /// (docs/shells.md, "Faces that close onto a line"). Off, the earlier behaviour, which the
    /// `scutoid` policy keeps (`RunSpec::collapse_options`: it converges more of its runs).
    pub zip_lines: bool,
    /// An edge that a fold's flip removed is not flipped back in again until the next contraction
    /// (renumbering). Off (only the `scutoid` policy sets it): without it the flips cycled on a
    /// 40-cell shell under `scutoid` (1617 fold resolutions, one fold 362 times).
    pub fold_tabu: bool,
}

impl Default for CollapseOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-4,
            pull_rtol: 1e-3,
            pull_tol: 1e-2,
            check_every: 5,
            max_rounds: 2000,
            zip_lines: true,
            fold_tabu: false,
        }
    }
}

/// What [`minimise_with_collapses`] did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CollapseReport {
    /// The last minimisation.
    pub report: BvmReport,
    /// Contraction rounds (minimisations stopped for a contraction).
    pub rounds: usize,
    /// Contracted junction edges and polygons, over all rounds.
    pub edges_contracted: usize,
    pub faces_contracted: usize,
    /// Vertices removed by merging, and polygons removed because they vanished.
    pub vertices_removed: usize,
    pub polygons_removed: usize,
    /// Folded facets resolved by [`resolve_fold`] (junction splits and edge flips) and fins
    /// removed ([`remove_fins`]).
    pub folds_split: usize,
    /// Minimisation iterations, sparse factorisations and energy evaluations over all rounds, and
    /// total wall-clock seconds.
    pub iterations: usize,
    pub factorisations: usize,
    pub energy_evaluations: usize,
    pub wall_seconds: f64,
}

impl CollapseReport {
    /// The level reported like a plain minimisation: the last round's report with the whole
    /// level's steps, factorisations, evaluations and seconds.
    pub fn into_level(self) -> BvmReport {
        let mut r = self.report;
        r.solve.iterations = self.iterations;
        r.solve.factorisations = self.factorisations;
        r.solve.energy_evaluations = self.energy_evaluations;
        r.solve.wall_seconds = self.wall_seconds;
        r
    }
}

/// What [`contract`] removed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Contraction {
    pub vertices_removed: usize,
    pub polygons_removed: usize,
    pub facets_removed: usize,
}

/// Mean length of the junction edges at x.
pub(crate) fn mean_junction_length(mesh: &BvmMesh, x: &[f64]) -> f64 {
    let n = mesh.junctions.len().max(1) as f64;
    mesh.junctions
        .iter()
        .map(|&([a, b], _)| dist(x, a, b))
        .sum::<f64>()
        / n
}

/// Distance between vertices a and b at positions x.
pub(crate) fn dist(x: &[f64], a: usize, b: usize) -> f64 {
    (0..3)
        .map(|k| (x[3 * a + k] - x[3 * b + k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Mean of the vertices `group` at x, and their largest distance from it.
fn centre_and_size(x: &[f64], group: &[usize]) -> ([f64; 3], f64) {
    let k = group.len() as f64;
    let mut c = [0.0; 3];
    for &v in group {
        for a in 0..3 {
            c[a] += x[3 * v + a] / k;
        }
    }
    let r = group
        .iter()
        .map(|&v| {
            (0..3)
                .map(|a| (x[3 * v + a] - c[a]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    (c, r)
}

/// Rate of change of the energy (projected gradient p) when the vertices of `group` move toward
/// their mean at unit speed for the farthest one: negative if shrinking the element lowers it.
fn shrink_slope(x: &[f64], p: &[f64], group: &[usize]) -> f64 {
    let (c, r) = centre_and_size(x, group);
    if r == 0.0 {
        return f64::NEG_INFINITY;
    }
    group
        .iter()
        .map(|&v| {
            (0..3)
                .map(|a| p[3 * v + a] * (c[a] - x[3 * v + a]) / r)
                .sum::<f64>()
        })
        .sum()
}

/// Whether an element (vertex group) counts as collapsed at x (see [`CollapseOptions`]).
fn collapsed(
    x: &[f64],
    p: Option<&[f64]>,
    group: &[usize],
    lbar: f64,
    c: &CollapseOptions,
) -> bool {
    let corner_size = centre_and_size(x, group).1;
    corner_size < c.rtol * lbar
        || (corner_size < c.pull_rtol * lbar
            && p.is_some_and(|p| shrink_slope(x, p, group) < -c.pull_tol * lbar))
}

/// Junction edges shorter than `rtol` × the mean junction length at x.
pub fn short_junctions(mesh: &BvmMesh, x: &[f64], rtol: f64) -> Vec<[usize; 2]> {
    let lim = rtol * mean_junction_length(mesh, x);
    mesh.junctions
        .iter()
        .filter(|&&([a, b], _)| dist(x, a, b) < lim)
        .map(|&(e, _)| e)
        .collect()
}

/// Polygons whose corners all lie within `rtol` × the mean junction length of their mean at x.
pub fn small_polygons(mesh: &BvmMesh, x: &[f64], rtol: f64) -> Vec<usize> {
    let lim = rtol * mean_junction_length(mesh, x);
    (0..mesh.polygons.len())
        .filter(|&p| centre_and_size(x, &mesh.polygons[p].corners).1 < lim)
        .collect()
}

/// Union-find over vertex indices (path halving; the root is the lowest index of its class).
struct Classes(Vec<usize>);

impl Classes {
    fn find(&mut self, mut v: usize) -> usize {
        while self.0[v] != v {
            self.0[v] = self.0[self.0[v]];
            v = self.0[v];
        }
        v
    }
    /// Merge the classes of a and b; true if they were different.
    fn union(&mut self, a: usize, b: usize) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        let (lo, hi) = (ra.min(rb), ra.max(rb));
        self.0[hi] = lo;
        true
    }
}

/// A polygon's corners mapped to their classes with cyclically repeated neighbours removed; Err if
/// a class appears twice non-consecutively (the contraction would pinch the polygon).
fn mapped_corners(corners: &[usize], uf: &mut Classes) -> std::result::Result<Vec<usize>, ()> {
    let mut out: Vec<usize> = Vec::with_capacity(corners.len());
    for &v in corners {
        let r = uf.find(v);
        if out.last() != Some(&r) {
            out.push(r);
        }
    }
    while out.len() > 1 && out.first() == out.last() {
        out.pop();
    }
    let mut s = out.clone();
    s.sort_unstable();
    s.dedup();
    if s.len() != out.len() {
        return Err(());
    }
    Ok(out)
}

/// Zip the two boundary chains of polygon `pi` between its two remaining corner classes `c`,
/// point by point (equal lengths) or by arc length: false (nothing merged) if its boundary is
/// not one cycle.
fn zip_chains(mesh: &BvmMesh, pi: usize, c: &[usize], uf: &mut Classes) -> bool {
    let Some(cycle) = boundary_cycle(mesh, pi) else {
        return false;
    };
    let mut mapped: Vec<usize> = Vec::with_capacity(cycle.len());
    for v in cycle {
        let r = uf.find(v);
        if mapped.last() != Some(&r) {
            mapped.push(r);
        }
    }
    while mapped.len() > 1 && mapped.first() == mapped.last() {
        mapped.pop();
    }
    let (Some(i0), Some(i1)) = (
        mapped.iter().position(|&v| v == c[0]),
        mapped.iter().position(|&v| v == c[1]),
    ) else {
        return false;
    };
    let n = mapped.len();
    let chain = |from: usize, to: usize| -> Vec<usize> {
        let mut out = Vec::new();
        let mut k = (from + 1) % n;
        while k != to {
            out.push(mapped[k]);
            k = (k + 1) % n;
        }
        out
    };
    let (a, b) = (chain(i0, i1), chain(i1, i0));
    if a.len() == b.len() {
        for (x, y) in a.iter().zip(b.iter().rev()) {
            uf.union(*x, *y);
        }
        return true;
    }
    // Chains of different lengths (one side refined further, or a corner passed on one side
    // only): each point of the longer one joins the point of the other, its ends included, at
    // the nearest fraction of arc length, so the face still closes onto a line and not a point.
    let b: Vec<usize> = b.into_iter().rev().collect();
    let (long, short) = if a.len() > b.len() { (a, b) } else { (b, a) };
    // Each side with its ends, and each point's fraction of the side's length.
    let whole = |inner: &[usize]| -> Vec<usize> {
        std::iter::once(c[0])
            .chain(inner.iter().copied())
            .chain(std::iter::once(c[1]))
            .collect()
    };
    let fractions = |pts: &[usize]| -> Vec<f64> {
        let mut s = vec![0.0];
        for w in pts.windows(2) {
            let d = dist_pts(mesh_pos(&mesh.x, w[0]), mesh_pos(&mesh.x, w[1]));
            s.push(s.last().unwrap() + d);
        }
        let total = *s.last().unwrap();
        s.iter()
            .map(|t| if total > 0.0 { t / total } else { 0.0 })
            .collect()
    };
    let (long, short) = (whole(&long), whole(&short));
    let (fl, fs) = (fractions(&long), fractions(&short));
    for (i, &v) in long.iter().enumerate().take(long.len() - 1).skip(1) {
        let j = (0..fs.len())
            .min_by(|&j, &k| (fs[j] - fl[i]).abs().total_cmp(&(fs[k] - fl[i]).abs()))
            .expect("two ends at least");
        uf.union(v, short[j]);
    }
    true
}

/// Merge the vertices of each group (e.g. the two ends of a short junction edge, or all vertices of
/// a vanishing polygon) into one vertex at their mean, and rebuild facets, polygons, junctions and
/// `interior_of` (see the module docs). Polygons left with fewer than three corners vanish with
/// all their vertices merged into one. Fails, leaving the mesh unchanged, if a contraction would
/// pinch a polygon (a corner class met twice along its boundary) or empty a body.
pub fn contract(mesh: &mut BvmMesh, groups: &[Vec<usize>]) -> Result<Contraction> {
    contract_with(mesh, groups, false)
}

/// The boundary of polygon `pi` as a vertex cycle in its orientation (None unless it is one
/// simple cycle).
fn boundary_cycle(mesh: &BvmMesh, pi: usize) -> Option<Vec<usize>> {
    let mut count: HashMap<[usize; 2], i32> = HashMap::new();
    let mut next: HashMap<usize, usize> = HashMap::new();
    let fs: Vec<&Facet> = mesh.facets.iter().filter(|f| f.poly == pi).collect();
    for f in &fs {
        for r in 0..3 {
            let (a, b) = (f.v[r], f.v[(r + 1) % 3]);
            *count.entry([a.min(b), a.max(b)]).or_default() += 1;
        }
    }
    for f in &fs {
        for r in 0..3 {
            let (a, b) = (f.v[r], f.v[(r + 1) % 3]);
            if count[&[a.min(b), a.max(b)]] == 1 && next.insert(a, b).is_some() {
                return None;
            }
        }
    }
    let &start = next.keys().min()?;
    let mut cycle = vec![start];
    let mut v = next[&start];
    while v != start {
        cycle.push(v);
        v = *next.get(&v)?;
        if cycle.len() > next.len() {
            return None;
        }
    }
    (cycle.len() == next.len()).then_some(cycle)
}

/// [`contract`]; with `zip_lines`, a polygon left with two corners (a face collapsing to a line,
/// such as a triangle whose one edge contracted) vanishes by zipping its two boundary chains
/// together, point by point, instead of merging all its vertices into one: the faces beyond the
/// chains meet along one junction, and a face that is long in one direction is not shrunk to a
/// point (merging one so cost 0.15–0.8 in energy at once on a 40-cell shell under the `scutoid`
/// policy). Chains of different lengths are zipped by fraction of arc length.
pub fn contract_with(
    mesh: &mut BvmMesh,
    groups: &[Vec<usize>],
    zip_lines: bool,
) -> Result<Contraction> {
    let nv = mesh.n_vertices();
    let mut uf = Classes((0..nv).collect());
    for g in groups {
        if let Some(&v) = g.iter().find(|&&v| v >= nv) {
            return Err(BvmError::Input(format!(
                "contraction names vertex {v} >= {nv}"
            )));
        }
        for w in g.windows(2) {
            uf.union(w[0], w[1]);
        }
    }
    // Vanishing polygons merge all their vertices, which may make further polygons vanish.
    let np = mesh.polygons.len();
    let mut poly_verts: Vec<Vec<usize>> = vec![Vec::new(); np];
    for f in &mesh.facets {
        poly_verts[f.poly].extend_from_slice(&f.v);
    }
    let mut gone = vec![false; np];
    loop {
        let mut changed = false;
        for (pi, p) in mesh.polygons.iter().enumerate() {
            if gone[pi] {
                continue;
            }
            let c = mapped_corners(&p.corners, &mut uf)
                .map_err(|_| BvmError::Input(format!("contraction would pinch polygon {pi}")))?;
            if c.len() < 3 {
                gone[pi] = true;
                changed = true;
                if zip_lines && c.len() == 2 && zip_chains(mesh, pi, &c, &mut uf) {
                    continue;
                }
                let v0 = p.corners[0];
                for &v in &poly_verts[pi] {
                    uf.union(v0, v);
                }
            }
        }
        if !changed {
            break;
        }
    }
    // Surviving polygons, renumbered.
    let mut poly_new = vec![usize::MAX; np];
    let mut polygons = Vec::new();
    for (pi, p) in mesh.polygons.iter().enumerate() {
        if !gone[pi] {
            poly_new[pi] = polygons.len();
            let corners = mapped_corners(&p.corners, &mut uf).expect("checked above");
            polygons.push(Polygon {
                corners,
                ..p.clone()
            });
        }
    }
    // Surviving facets (in old vertex classes).
    let mut facets = Vec::new();
    for f in &mesh.facets {
        if gone[f.poly] {
            continue;
        }
        let v = f.v.map(|v| uf.find(v));
        if v[0] == v[1] || v[1] == v[2] || v[2] == v[0] {
            continue;
        }
        facets.push(Facet {
            v,
            poly: poly_new[f.poly],
        });
    }
    let mut has_facet = vec![false; mesh.bodies.len()];
    for f in &facets {
        for b in polygons[f.poly].bodies.into_iter().flatten() {
            has_facet[b] = true;
        }
    }
    if let Some(b) = has_facet.iter().position(|&h| !h) {
        return Err(BvmError::Input(format!(
            "contraction would remove every facet of body {b}"
        )));
    }
    // Compact the vertices: the classes that still carry a facet, in the order of their roots.
    let mut used = vec![false; nv];
    for f in &facets {
        for &v in &f.v {
            used[v] = true;
        }
    }
    let mut new_index = vec![usize::MAX; nv];
    let mut n_new = 0;
    let mut n_corners = 0;
    for v in 0..nv {
        if uf.find(v) == v && used[v] {
            new_index[v] = n_new;
            n_new += 1;
            if v < mesh.n_corners {
                n_corners += 1;
            }
        }
    }
    // Positions: the mean of each class; interior_of: a class inside one polygon stays inside it,
    // any class touching a junction is a junction point.
    let mut x = vec![0.0; 3 * n_new];
    let mut count = vec![0usize; n_new];
    let mut interior: Vec<Option<Option<usize>>> = vec![None; n_new];
    for v in 0..nv {
        let r = uf.find(v);
        let i = new_index[r];
        if i == usize::MAX {
            continue;
        }
        for a in 0..3 {
            x[3 * i + a] += mesh.x[3 * v + a];
        }
        count[i] += 1;
        let here = mesh.interior_of[v].map(|p| poly_new[p]);
        interior[i] = Some(match interior[i] {
            None => here,
            Some(prev) if prev == here => prev,
            Some(_) => None,
        });
    }
    for i in 0..n_new {
        for a in 0..3 {
            x[3 * i + a] /= count[i] as f64;
        }
    }
    let interior_of: Vec<Option<usize>> = interior
        .into_iter()
        .map(|s| s.flatten().filter(|&p| p != usize::MAX))
        .collect();
    for f in facets.iter_mut() {
        f.v = f.v.map(|v| new_index[v]);
    }
    for p in polygons.iter_mut() {
        for v in p.corners.iter_mut() {
            *v = new_index[*v];
        }
    }
    let mut jset: HashMap<[usize; 2], bool> = HashMap::new();
    for &([a, b], basal) in &mesh.junctions {
        let (ra, rb) = (new_index[uf.find(a)], new_index[uf.find(b)]);
        if ra == rb || ra == usize::MAX || rb == usize::MAX {
            continue;
        }
        *jset.entry([ra.min(rb), ra.max(rb)]).or_insert(false) |= basal;
    }
    let mut junctions: Vec<([usize; 2], bool)> = jset.into_iter().collect();
    junctions.sort_unstable();
    let stats = Contraction {
        vertices_removed: nv - n_new,
        polygons_removed: np - polygons.len(),
        facets_removed: mesh.facets.len() - facets.len(),
    };
    mesh.x = x;
    mesh.n_corners = n_corners;
    mesh.polygons = polygons;
    mesh.facets = facets;
    mesh.junctions = junctions;
    mesh.interior_of = interior_of;
    Ok(stats)
}

/// The merge groups of the collapsed elements at x (projected gradient p, if known): junction
/// edges (both ends) and polygons (all their vertices, the size measured on the corners); returns
/// (groups, number of edges, number of polygons).
pub fn find_collapses(
    mesh: &BvmMesh,
    x: &[f64],
    p: Option<&[f64]>,
    copts: &CollapseOptions,
) -> (Vec<Vec<usize>>, usize, usize) {
    let lbar = mean_junction_length(mesh, x);
    let mut groups: Vec<Vec<usize>> = mesh
        .junctions
        .iter()
        .filter(|(e, _)| collapsed(x, p, e, lbar, copts))
        .map(|(e, _)| e.to_vec())
        .collect();
    let ne = groups.len();
    for (pi, poly) in mesh.polygons.iter().enumerate() {
        let size = centre_and_size(x, &poly.corners).1;
        if size >= copts.pull_rtol * lbar {
            continue;
        }
        let all = mesh.polygon_vertices(pi);
        if size < copts.rtol * lbar
            || p.is_some_and(|p| shrink_slope(x, p, &all) < -copts.pull_tol * lbar)
        {
            groups.push(all);
        }
    }
    let nf = groups.len() - ne;
    (groups, ne, nf)
}

/// Facets with a vertex that has reached the edge opposite it (the polygon's triangulation folds
/// over that edge; the facet's area is a cone there, as for a vanishing element): an interior
/// vertex on a junction edge, or any vertex on an edge inside a polygon. Returned as (vertex,
/// edge), for [`resolve_fold`]. Same size and pull criteria as [`find_collapses`], with the
/// vertex's distance from the edge as the size.
pub fn find_folds(
    mesh: &BvmMesh,
    x: &[f64],
    p: Option<&[f64]>,
    copts: &CollapseOptions,
) -> Vec<(usize, [usize; 2])> {
    let lbar = mean_junction_length(mesh, x);
    let junctions: std::collections::HashSet<[usize; 2]> = mesh
        .junctions
        .iter()
        .map(|&([a, b], _)| [a.min(b), a.max(b)])
        .collect();
    let (mut used_v, mut used_e) = (
        std::collections::HashSet::new(),
        std::collections::HashSet::new(),
    );
    let mut out = Vec::new();
    for f in &mesh.facets {
        for r in 0..3 {
            let (c, a, b) = (f.v[r], f.v[(r + 1) % 3], f.v[(r + 2) % 3]);
            let key = [a.min(b), a.max(b)];
            // A junction is split at an interior vertex; an edge inside a polygon is flipped.
            if junctions.contains(&key) && mesh.interior_of[c].is_none() {
                continue;
            }
            let (pa, pb, pc) = (mesh_pos(x, a), mesh_pos(x, b), mesh_pos(x, c));
            let ab: [f64; 3] = std::array::from_fn(|k| pb[k] - pa[k]);
            let l2 = ab.iter().map(|v| v * v).sum::<f64>();
            let t = (0..3).map(|k| (pc[k] - pa[k]) * ab[k]).sum::<f64>() / l2;
            if !(t > 0.0 && t < 1.0) {
                continue;
            }
            let foot: [f64; 3] = std::array::from_fn(|k| pa[k] + t * ab[k]);
            let d = dist_pts(pc, foot);
            let pulled = || {
                p.is_some_and(|p| {
                    d > 0.0
                        && (0..3)
                            .map(|k| p[3 * c + k] * (foot[k] - pc[k]) / d)
                            .sum::<f64>()
                            < -copts.pull_tol * lbar
                })
            };
            if (d < copts.rtol * lbar || (d < copts.pull_rtol * lbar && pulled()))
                && !used_v.contains(&c)
                && used_e.insert(key)
            {
                used_v.insert(c);
                out.push((c, key));
            }
        }
    }
    out
}

/// Fins: interior vertices with exactly two facets, the same triangle twice (opposite ways
/// round), whose height over the triangle's other edge is below `copts.rtol` × ℓ̄. A fold flip in
/// a polygon with three corners leaves its fan centre so; the two facets' volumes cancel
/// exactly, their area is a cone at zero height, so the minimisation flattens the fin and stalls
/// on it (200-cell random shell, seed 2, Γ = 0.9, level 0: 96 % of |p|² = 0.21 at one fin).
pub fn find_fins(mesh: &BvmMesh, x: &[f64], copts: &CollapseOptions) -> Vec<usize> {
    use crate::geom::{at, cross, norm, sub};
    let lbar = mean_junction_length(mesh, x);
    // Per interior vertex: its facet count (capped at 3) and its first two facets. Checked at
    // every step under `collapse_check_every`, so no per-vertex lists.
    let mut count = vec![0u8; mesh.n_vertices()];
    let mut first = vec![[0usize; 2]; mesh.n_vertices()];
    for (fi, f) in mesh.facets.iter().enumerate() {
        for &v in &f.v {
            if mesh.interior_of[v].is_some() && count[v] < 3 {
                if count[v] < 2 {
                    first[v][count[v] as usize] = fi;
                }
                count[v] += 1;
            }
        }
    }
    let sorted = |f: usize| {
        let mut v = mesh.facets[f].v;
        v.sort_unstable();
        v
    };
    (0..mesh.n_vertices())
        .filter(|&c| {
            let [f1, f2] = first[c];
            if count[c] != 2 || sorted(f1) != sorted(f2) {
                return false;
            }
            let mut others = mesh.facets[f1].v.into_iter().filter(|&u| u != c);
            let (Some(a), Some(b)) = (others.next(), others.next()) else {
                return false;
            };
            let (pa, pb, pc) = (at(x, a), at(x, b), at(x, c));
            let l = norm(sub(pb, pa));
            // The fin's height over a-b: twice its area over the edge.
            l > 0.0 && norm(cross(sub(pb, pa), sub(pc, pa))) / l < copts.rtol * lbar
        })
        .collect()
}

/// Remove the fins `fins` ([`find_fins`]): their two facets, then the vertex (the mesh is
/// renumbered as by a contraction). Volumes unchanged exactly; the energy falls by the fins'
/// area, below `rtol` × ℓ̄ × their length.
pub fn remove_fins(mesh: &mut BvmMesh, fins: &[usize]) -> Result<Contraction> {
    let gone: std::collections::HashSet<usize> = fins.iter().copied().collect();
    let facets: Vec<Facet> = mesh
        .facets
        .iter()
        .filter(|f| !f.v.iter().any(|v| gone.contains(v)))
        .cloned()
        .collect();
    let mut trial = mesh.clone();
    trial.facets = facets;
    // No merge groups: the contraction only compacts away the vertices left without a facet.
    let c = contract_with(&mut trial, &[], false)?;
    *mesh = trial;
    Ok(c)
}

fn mesh_pos(x: &[f64], v: usize) -> [f64; 3] {
    [x[3 * v], x[3 * v + 1], x[3 * v + 2]]
}

fn dist_pts(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// Resolve a fold found by [`find_folds`]: [`split_junction`] if `e` is a junction edge, else
/// [`flip_edge`].
pub fn resolve_fold(mesh: &mut BvmMesh, v: usize, e: [usize; 2]) -> Result<()> {
    if is_junction(mesh, e) {
        split_junction(mesh, v, e)
    } else {
        flip_edge(mesh, v, e)
    }
}

/// Whether edge `e` (either order) is a junction edge.
fn is_junction(mesh: &BvmMesh, e: [usize; 2]) -> bool {
    let key = [e[0].min(e[1]), e[0].max(e[1])];
    mesh.junctions
        .iter()
        .any(|&([a, b], _)| [a.min(b), a.max(b)] == key)
}

/// Flip the edge `e` inside a polygon, opposite vertex `v`: its two facets (v, p, q) and (w, q, p)
/// become (v, p, w) and (v, w, q). Exact in energy and volumes when v lies on the edge (bending
/// stars of the four vertices change).
pub fn flip_edge(mesh: &mut BvmMesh, v: usize, e: [usize; 2]) -> Result<()> {
    let on_edge: Vec<usize> = (0..mesh.facets.len())
        .filter(|&f| mesh.facets[f].v.contains(&e[0]) && mesh.facets[f].v.contains(&e[1]))
        .collect();
    let err = |m: &str| Err(BvmError::Input(format!("cannot flip {e:?} at {v}: {m}")));
    if on_edge.len() != 2 || mesh.facets[on_edge[0]].poly != mesh.facets[on_edge[1]].poly {
        return err("not an edge between two facets of one polygon");
    }
    let (f1, f2) = if mesh.facets[on_edge[0]].v.contains(&v) {
        (on_edge[0], on_edge[1])
    } else {
        (on_edge[1], on_edge[0])
    };
    let fv = mesh.facets[f1].v;
    let Some(r) = fv.iter().position(|&u| u == v) else {
        return err("vertex not on the edge's facets");
    };
    let (p, q) = (fv[(r + 1) % 3], fv[(r + 2) % 3]);
    let Some(&w) = mesh.facets[f2].v.iter().find(|&&u| u != p && u != q) else {
        return err("degenerate facet");
    };
    if w == v
        || mesh
            .facets
            .iter()
            .any(|f| f.v.contains(&v) && f.v.contains(&w))
    {
        return err("the new edge exists already");
    }
    let poly = mesh.facets[f1].poly;
    mesh.facets[f1] = Facet { v: [v, p, w], poly };
    mesh.facets[f2] = Facet { v: [v, w, q], poly };
    Ok(())
}

/// Make interior vertex `c` a point of junction edge `e`: its facet on `e` is removed, every other
/// facet on `e` is split at `c` (orientation kept), the junction becomes two, and `c` a junction
/// point. Exact in surface and line energy and in volumes when `c` lies on the edge; `c`'s bending
/// term is dropped (junction points carry none: the interface has a kink there).
pub fn split_junction(mesh: &mut BvmMesh, c: usize, e: [usize; 2]) -> Result<()> {
    let Some(ji) = mesh
        .junctions
        .iter()
        .position(|&([a, b], _)| [a.min(b), a.max(b)] == [e[0].min(e[1]), e[0].max(e[1])])
    else {
        return Err(BvmError::Input(format!("{e:?} is not a junction edge")));
    };
    if mesh.interior_of[c].is_none() {
        return Err(BvmError::Input(format!("vertex {c} is not interior")));
    }
    let mut facets = Vec::with_capacity(mesh.facets.len() + 2);
    let mut removed = 0;
    for f in &mesh.facets {
        let r = (0..3).find(|&r| {
            let (a, b) = (f.v[r], f.v[(r + 1) % 3]);
            (a == e[0] && b == e[1]) || (a == e[1] && b == e[0])
        });
        let Some(r) = r else {
            facets.push(*f);
            continue;
        };
        let (a, b, o) = (f.v[r], f.v[(r + 1) % 3], f.v[(r + 2) % 3]);
        if o == c {
            removed += 1;
            continue;
        }
        facets.push(Facet {
            v: [o, a, c],
            poly: f.poly,
        });
        facets.push(Facet {
            v: [o, c, b],
            poly: f.poly,
        });
    }
    if removed != 1 {
        return Err(BvmError::Input(format!(
            "vertex {c} is in {removed} facets on edge {e:?}, not one"
        )));
    }
    let ([a, b], basal) = mesh.junctions.swap_remove(ji);
    mesh.junctions.push(([a.min(c), a.max(c)], basal));
    mesh.junctions.push(([c.min(b), c.max(b)], basal));
    mesh.junctions.sort_unstable();
    mesh.facets = facets;
    mesh.interior_of[c] = None;
    Ok(())
}

/// Smallest facet area relative to the mean facet area (a diagnostic of collapse).
pub fn min_relative_facet_area(mesh: &BvmMesh) -> f64 {
    let areas: Vec<f64> = mesh
        .facets
        .iter()
        .map(|f| tri_area_grad([mesh.pos(f.v[0]), mesh.pos(f.v[1]), mesh.pos(f.v[2])]).0)
        .collect();
    let mean = areas.iter().sum::<f64>() / areas.len().max(1) as f64;
    areas.iter().fold(f64::INFINITY, |m, &a| m.min(a / mean))
}

/// Contract `groups`; if that would pinch a polygon, contract only the groups that can each be
/// contracted alone (tried on a copy). Returns None if none can.
fn contract_what_can(
    mesh: &mut BvmMesh,
    groups: &[Vec<usize>],
    zip_lines: bool,
) -> Option<Contraction> {
    let mut trial = mesh.clone();
    if let Ok(c) = contract_with(&mut trial, groups, zip_lines) {
        *mesh = trial;
        return Some(c);
    }
    let ok: Vec<Vec<usize>> = groups
        .iter()
        .filter(|g| contract_with(&mut mesh.clone(), std::slice::from_ref(*g), zip_lines).is_ok())
        .cloned()
        .collect();
    if ok.is_empty() {
        return None;
    }
    contract_with(mesh, &ok, zip_lines).ok()
}

/// What one [`collapse_step`] changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handled {
    /// Collapsed junction edges and polygons found (`edges`, `faces`) and contracted.
    Contracted {
        edges: usize,
        faces: usize,
        contraction: Contraction,
    },
    /// No collapse, but this many folded facets resolved.
    Folds(usize),
    /// No collapse, but this many fins ([`find_fins`]) removed.
    Fins {
        removed: usize,
        contraction: Contraction,
    },
}

/// One topological repair at the current positions (projected gradient `p`, if known): contract
/// the collapsed elements that can be contracted, or, if nothing has collapsed (or nothing
/// collapsed can be contracted), resolve the folds. None if there was nothing to do (or nothing
/// that could be done).
pub fn collapse_step(
    mesh: &mut BvmMesh,
    p: Option<&[f64]>,
    copts: &CollapseOptions,
) -> Option<Handled> {
    collapse_step_except(mesh, p, copts, &mut Refused::default(), None)
}

/// What a [`Collapses`] could not handle on the current topology: merge groups that would pinch
/// a polygon or empty a body, folds whose flip or split is impossible. Vertex indices are the
/// current mesh's, so the memory is cleared whenever the mesh changes.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Refused {
    groups: std::collections::HashSet<Vec<usize>>,
    folds: std::collections::HashSet<(usize, [usize; 2])>,
}

impl Refused {
    pub fn len(&self) -> usize {
        self.groups.len() + self.folds.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Forget everything (the mesh changed: its indices or its facets).
    fn clear(&mut self) {
        self.groups.clear();
        self.folds.clear();
    }

    fn sorted(g: &[usize]) -> Vec<usize> {
        let mut g = g.to_vec();
        g.sort_unstable();
        g
    }

    /// The collapsed elements and folds at x that are not known to be impossible.
    fn due(&self, mesh: &BvmMesh, x: &[f64], p: Option<&[f64]>, copts: &CollapseOptions) -> Due {
        let (all, ne, _) = find_collapses(mesh, x, p, copts);
        let mut due = Due::default();
        for (i, g) in all.into_iter().enumerate() {
            if !self.groups.contains(&Self::sorted(&g)) {
                if i < ne {
                    due.edges += 1;
                } else {
                    due.faces += 1;
                }
                due.groups.push(g);
            }
        }
        due.folds = find_folds(mesh, x, p, copts)
            .into_iter()
            .filter(|f| !self.folds.contains(f))
            .collect();
        due.fins = find_fins(mesh, x, copts);
        due
    }
}

/// What a check finds to repair: merge groups (of `edges` junction edges and `faces` polygons)
/// and folds.
#[derive(Debug, Default)]
struct Due {
    groups: Vec<Vec<usize>>,
    edges: usize,
    faces: usize,
    folds: Vec<(usize, [usize; 2])>,
    fins: Vec<usize>,
}

impl Due {
    fn is_empty(&self) -> bool {
        self.groups.is_empty() && self.folds.is_empty() && self.fins.is_empty()
    }
}

/// [`collapse_step`] skipping what `refused` names, and adding to it what cannot be handled now;
/// with `flipped`, no fold flip puts back an edge it names, and each flip adds the edge it removed
/// (cleared by a contraction, which renumbers the vertices).
fn collapse_step_except(
    mesh: &mut BvmMesh,
    p: Option<&[f64]>,
    copts: &CollapseOptions,
    refused: &mut Refused,
    mut flipped: Option<&mut std::collections::HashSet<[usize; 2]>>,
) -> Option<Handled> {
    let Due {
        groups,
        edges,
        faces,
        folds,
        fins,
    } = refused.due(mesh, &mesh.x, p, copts);
    if !groups.is_empty() {
        if let Some(contraction) = contract_what_can(mesh, &groups, copts.zip_lines) {
            refused.clear();
            if let Some(f) = flipped.as_deref_mut() {
                f.clear();
            }
            return Some(Handled::Contracted {
                edges,
                faces,
                contraction,
            });
        }
        // Nothing here can be contracted (each would pinch a polygon or empty a body): remember
        // that, and let the folds be resolved rather than blocked behind it.
        refused
            .groups
            .extend(groups.iter().map(|g| Refused::sorted(g)));
    }
    // Fins before folds: a fold flip beside a fin has no new edge to make.
    if !fins.is_empty()
        && let Ok(contraction) = remove_fins(mesh, &fins)
    {
        refused.clear();
        if let Some(f) = flipped.as_deref_mut() {
            f.clear();
        }
        return Some(Handled::Fins {
            removed: fins.len(),
            contraction,
        });
    }
    let mut n = 0;
    for (c, e) in folds {
        // Under the tabu a flip (the fold of an interior edge) may not put back an edge that a
        // flip removed: its new edge runs from c to the vertex across e.
        let flips = flipped.is_some() && !is_junction(mesh, e);
        if let (true, Some(f)) = (flips, flipped.as_deref()) {
            let across = mesh
                .facets
                .iter()
                .find(|t| t.v.contains(&e[0]) && t.v.contains(&e[1]) && !t.v.contains(&c))
                .and_then(|t| t.v.into_iter().find(|&u| u != e[0] && u != e[1]));
            if across.is_none_or(|w| f.contains(&[c.min(w), c.max(w)])) {
                refused.folds.insert((c, e));
                continue;
            }
        }
        if resolve_fold(mesh, c, e).is_ok() {
            n += 1;
            if let (true, Some(f)) = (flips, flipped.as_deref_mut()) {
                f.insert([e[0].min(e[1]), e[0].max(e[1])]);
            }
        } else {
            refused.folds.insert((c, e));
        }
    }
    if n > 0 {
        // Fold resolutions keep the vertex numbering, but the facets changed.
        refused.clear();
    }
    (n > 0).then_some(Handled::Folds(n))
}

/// Contraction of collapsed elements and fold resolution ([`collapse_step`]) as a topology
/// change, with its running totals.
#[derive(Debug, Clone, Default)]
pub struct Collapses {
    pub opts: CollapseOptions,
    pub edges: usize,
    pub faces: usize,
    pub vertices_removed: usize,
    pub polygons_removed: usize,
    pub folds: usize,
    /// What could not be handled on the current topology (not watched for again until the mesh
    /// changes): without it one impossible fold ended the checks for the rest of a run, and
    /// edges shrinking afterwards were never contracted (400-cell random shell, Γ = 0.5, level 0:
    /// junctions of 1e-7 at the iteration limit).
    pub refused: Refused,
    /// Edges removed by fold flips since the last contraction (`CollapseOptions::fold_tabu`).
    flipped: std::collections::HashSet<[usize; 2]>,
    /// Whether the last [`Change::apply`] added to `refused`.
    learned: bool,
}

impl Collapses {
    pub fn new(opts: CollapseOptions) -> Self {
        Self {
            opts,
            ..Self::default()
        }
    }

    /// Whether anything not already refused has collapsed or folded at x (projected gradient p).
    pub fn due_at(&self, mesh: &BvmMesh, x: &[f64], p: Option<&[f64]>) -> bool {
        !self.refused.due(mesh, x, p, &self.opts).is_empty()
    }

    fn count(&mut self, h: Handled) {
        match h {
            Handled::Contracted {
                edges,
                faces,
                contraction,
            } => {
                self.edges += edges;
                self.faces += faces;
                self.vertices_removed += contraction.vertices_removed;
                self.polygons_removed += contraction.polygons_removed;
            }
            Handled::Folds(n) => self.folds += n,
            // Counted with the folds they resolve.
            Handled::Fins {
                removed,
                contraction,
            } => {
                self.folds += removed;
                self.vertices_removed += contraction.vertices_removed;
            }
        }
    }
}

impl Change<BvmMesh, BvmError> for Collapses {
    /// Checked every `check_every` steps: anything collapsed or folded at the current positions?
    fn due(&mut self, topo: &BvmMesh, pr: &Progress<'_>) -> bool {
        pr.iteration.is_multiple_of(self.opts.check_every.max(1))
            && self.due_at(topo, &pr.state.x, Some(&pr.state.p))
    }

    fn apply(&mut self, mesh: &mut BvmMesh, p: Option<&[f64]>) -> Result<usize> {
        let before = self.refused.len();
        let flipped = self.opts.fold_tabu.then_some(&mut self.flipped);
        let step = collapse_step_except(mesh, p, &self.opts, &mut self.refused, flipped);
        self.learned = step.is_none() && self.refused.len() > before;
        Ok(match step {
            Some(h) => {
                self.count(h);
                1
            }
            None => 0,
        })
    }

    fn learned(&mut self) -> bool {
        std::mem::take(&mut self.learned)
    }
}

/// Minimise at fixed volumes; whenever a junction edge or polygon has collapsed or a facet folded
/// (see [`CollapseOptions`]; checked every `copts.check_every` steps), stop, contract the collapsed
/// elements (or, if there are none, resolve the folds) and minimise again
/// ([`crate::constrained::topology`]'s loop). Ends when a minimisation converges, or stops with
/// nothing to contract or resolve, or after `copts.max_rounds` rounds (then one last
/// minimisation without checks; also when a check stops a minimisation on something that cannot
/// be contracted or resolved). `opts.max_seconds` bounds the whole run.
pub fn minimise_with_collapses(
    mesh: &mut BvmMesh,
    opts: &SolverOptions,
    copts: &CollapseOptions,
) -> Result<CollapseReport> {
    minimise_with_collapses_observed(mesh, opts, copts, &mut |_, _, _| {})
}

/// [`minimise_with_collapses`], calling `progress` after every accepted step ([`RoundProgress`]).
pub fn minimise_with_collapses_observed(
    mesh: &mut BvmMesh,
    opts: &SolverOptions,
    copts: &CollapseOptions,
    progress: RoundProgress<'_>,
) -> Result<CollapseReport> {
    let clock = Instant::now();
    let mut change = Collapses::new(copts.clone());
    let out = minimise_changing_observed(mesh, opts, &mut change, copts.max_rounds, progress)?;
    Ok(change.report(out, clock.elapsed().as_secs_f64()))
}

/// A progress observer of a run made of several minimisations: the mesh of the current round
/// (its topology; positions are the step's), the run's iteration count so far, the step.
pub type RoundProgress<'a> = &'a mut dyn FnMut(&BvmMesh, usize, &Progress<'_>);

impl Collapses {
    /// The report of a [`minimise_changing`] run with this change.
    pub fn report(&self, out: Outcome<BvmReport>, wall_seconds: f64) -> CollapseReport {
        CollapseReport {
            report: out.report,
            rounds: out.rounds,
            edges_contracted: self.edges,
            faces_contracted: self.faces,
            vertices_removed: self.vertices_removed,
            polygons_removed: self.polygons_removed,
            folds_split: self.folds,
            iterations: out.iterations,
            factorisations: out.factorisations,
            energy_evaluations: out.energy_evaluations,
            wall_seconds,
        }
    }
}

/// The driver of [`minimise_with_collapses`] for any topology change of the BVM mesh (collapses,
/// T1 flips, both): checked minimisations stopped when `change` is due, the change applied, at
/// most `max_rounds` rounds (then one last unchecked minimisation). `opts.max_iter` is the budget
/// of the whole run, shared by its rounds (so the iteration count, not the machine's speed,
/// bounds it); `opts.max_seconds` is the wall-clock safety net of the whole run.
pub fn minimise_changing(
    mesh: &mut BvmMesh,
    opts: &SolverOptions,
    change: &mut dyn Change<BvmMesh, BvmError>,
    max_rounds: usize,
) -> Result<Outcome<BvmReport>> {
    minimise_changing_observed(mesh, opts, change, max_rounds, &mut |_, _, _| {})
}

/// [`minimise_changing`], calling `progress` after every accepted step of every round.
pub fn minimise_changing_observed(
    mesh: &mut BvmMesh,
    opts: &SolverOptions,
    change: &mut dyn Change<BvmMesh, BvmError>,
    max_rounds: usize,
    progress: RoundProgress<'_>,
) -> Result<Outcome<BvmReport>> {
    let clock = Instant::now();
    let mut used = 0usize;
    minimise_with_changes(
        mesh,
        change,
        max_rounds,
        WhenNothingToChange::Finish,
        &mut |mesh, _checked, watch| {
            let round_opts = SolverOptions {
                max_iter: opts.max_iter.saturating_sub(used),
                max_seconds: opts
                    .max_seconds
                    .map(|t| (t - clock.elapsed().as_secs_f64()).max(0.0)),
                ..opts.clone()
            };
            let topo = mesh.clone();
            let base = used;
            let mut r = minimise_observed(mesh, &round_opts, &mut |pr| {
                progress(&topo, base + pr.iteration, pr);
                watch(&topo, pr)
            })?;
            used += r.solve.iterations;
            // The limits reached are the run's budgets, not what was left of them for this round
            // (a time limit once read "time limit 0 s" after the whole budget was spent).
            match &mut r.solve.termination {
                Termination::IterationLimit { limit, .. } => *limit = opts.max_iter,
                Termination::TimeLimit { seconds, .. } => {
                    if let Some(t) = opts.max_seconds {
                        *seconds = t;
                    }
                }
                _ => {}
            }
            Ok(r)
        },
    )
}
