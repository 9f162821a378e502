//! One-sided neighbour changes (scutoids) on the cell complex, at any refinement level: the
//! `scutoid` topology policy.
//!
//! Why: on a random shell junctions vanish on one side of the layer only (apical 2e-4 against
//! basal 1.3). Contraction ([`super::collapse`]) merges such a junction into a fourfold vertex of
//! that side, and the minimum with that vertex may still be on a boundary of the domain: the two
//! cells that now meet there want to touch (their pull opens the vertex the other way), or a cell
//! squeezed out at a five-cell vertex has a 0° corner. A vertex model whose apical and basal
//! neighbour pairs may differ (the scutoids of Gómez-Gálvez et al., the reversible network
//! reconnection of Okuda et al.) resolves both by one operation, done here on that side alone.
//!
//! The split ([`Plan`]): a junction vertex V of the apical (or basal) surface where k ≥ 4 cells
//! meet, in the cyclic order c_0 … c_{k−1}, and two of them c_i, c_j not next to each other. V
//! becomes two surface vertices, A1 (for c_i, the cells between i and j, c_j) and A2 (for c_j,
//! the others, c_i), joined by a new surface junction between c_i and c_j; V itself moves into the
//! layer, where it stays the end of its vertical junction lines, and is joined to A1 and A2 by
//! two new vertical lines. The new lateral face between c_i and c_j is the triangle (A1, A2, V):
//! V is a four-or-more-cell vertex inside the layer, and c_i, c_j are neighbours on this side
//! only. Every facet at V keeps its shape except that the fans of c_i's and c_j's surface faces,
//! and of the lateral faces along the junctions at V, each gain one triangle where they open; with
//! the three points ε apart the energy and the volumes change by O(ε) (continuity).
//!
//! When: a split is made if opening it lowers the Lagrangian E − Σ_b λ_b V_b (the pressures λ
//! fitted to the gradient, so volume changes are paid at the current pressures) at a rate above
//! `pull_tol` × ℓ̄ per unit of opening ε, the mirror of the contraction's "pulled shut" test. The
//! rate is measured exactly at ε = `rlen` ℓ̄ by evaluating the facets the split changes (the
//! bending term, if any, over the whole mesh).
//!
//! Cannot cycle (a tabu rule, as [`super::t1`]'s): a pair of cells that lost its junction on one
//! side (by any contraction, recorded by [`WithScutoids`]) never gets one back on that side by a
//! split, and a split never makes a pair that already shares a lateral face. Each split creates a
//! pair on its side; the pair is created at most once (to be created again it would first have to
//! be lost), so a run makes at most as many splits as there are pairs of cells.

use super::collapse::mean_junction_length;
use super::energy::{Evaluator, Term, tri_area_grad};
use super::mesh::{BvmError, BvmMesh, FaceKind, Facet, Polygon, Result};
use crate::constrained::Progress;
use crate::constrained::topology::Change;
use crate::geom::{V3, add, cross, dot, norm, scale, sub, try_normalize};
use std::collections::{HashMap, HashSet};

/// Which surface of the layer a split is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Apical,
    Basal,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Apical, Side::Basal];

    fn kind(self) -> FaceKind {
        match self {
            Side::Apical => FaceKind::Apical,
            Side::Basal => FaceKind::Basal,
        }
    }
}

/// Settings of [`Scutoids`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScutoidOptions {
    /// A split is born (and its rate measured) with its three points this × ℓ̄ from V: above the
    /// contraction's `pull_rtol` (1e-3), so a new junction is not contracted at birth.
    pub rlen: f64,
    /// Split if opening lowers the Lagrangian faster than this × ℓ̄ per unit of opening.
    pub pull_tol: f64,
    /// How often (in accepted steps) a running minimisation checks for splits.
    pub check_every: usize,
    /// Splits at most, over a run.
    pub max_splits: usize,
}

impl Default for ScutoidOptions {
    /// Born at 5e-3 ℓ̄, the contraction's pull threshold (1e-2), checked every 10 steps.
    fn default() -> Self {
        Self {
            rlen: 5e-3,
            pull_tol: 1e-2,
            check_every: 10,
            max_splits: 10_000,
        }
    }
}

/// One split made.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Split {
    pub side: Side,
    /// The cells that became neighbours on that side.
    pub cells: [usize; 2],
    /// How many cells met at the vertex.
    pub valence: usize,
    /// The Lagrangian's rate of change per unit of opening at birth (negative).
    pub slope: f64,
}

/// The surface faces around a junction vertex V on one side, in cyclic order: polygon k belongs
/// to cell k; ring edge k, from V to `ends[k]`, lies between polygons k and k + 1 and carries the
/// lateral face `laterals[k]`; `down` are the other ends of V's other junction edges (vertical).
#[derive(Debug, Clone)]
struct Ring {
    side: Side,
    v: usize,
    polys: Vec<usize>,
    cells: Vec<usize>,
    ends: Vec<usize>,
    laterals: Vec<usize>,
    down: Vec<usize>,
}

/// The facets of polygon `poly` at v, rotated to start at v, in fan order from the boundary edge
/// leaving v (v → out) to the one entering it (in → v); None unless v is on the polygon's boundary
/// exactly once (one edge out, one in, the fan connected).
fn fan(mesh: &BvmMesh, at_v: &[usize], poly: usize, v: usize) -> Option<Vec<(usize, [usize; 3])>> {
    let rot: Vec<(usize, [usize; 3])> = at_v
        .iter()
        .filter(|&&f| mesh.facets[f].poly == poly)
        .map(|&f| {
            let t = mesh.facets[f].v;
            let r = t.iter().position(|&w| w == v).expect("facet at v");
            (f, [t[r], t[(r + 1) % 3], t[(r + 2) % 3]])
        })
        .collect();
    // The out-edge's end is a second vertex that is no facet's third.
    let thirds: HashSet<usize> = rot.iter().map(|(_, t)| t[2]).collect();
    let seconds: HashSet<usize> = rot.iter().map(|(_, t)| t[1]).collect();
    let starts: Vec<usize> = rot
        .iter()
        .map(|(_, t)| t[1])
        .filter(|u| !thirds.contains(u))
        .collect();
    let ends: Vec<usize> = rot
        .iter()
        .map(|(_, t)| t[2])
        .filter(|u| !seconds.contains(u))
        .collect();
    let ([start], [_]) = (&starts[..], &ends[..]) else {
        return None;
    };
    let by_second: HashMap<usize, (usize, [usize; 3])> =
        rot.iter().map(|&(f, t)| (t[1], (f, t))).collect();
    if by_second.len() != rot.len() {
        return None;
    }
    let mut out = Vec::with_capacity(rot.len());
    let mut cur = *start;
    while let Some(&(f, t)) = by_second.get(&cur) {
        out.push((f, t));
        cur = t[2];
        if out.len() > rot.len() {
            return None;
        }
    }
    (out.len() == rot.len()).then_some(out)
}

/// Vertex → facets containing it ([`BvmMesh::vertex_facets`], CSR).
struct At(Vec<usize>, Vec<usize>);

impl At {
    fn new(mesh: &BvmMesh) -> Self {
        let (off, list) = mesh.vertex_facets();
        Self(off, list)
    }

    fn of(&self, v: usize) -> &[usize] {
        &self.1[self.0[v]..self.0[v + 1]]
    }
}

/// The ring of surface faces of `side` around v; None if v is not a clean junction vertex there
/// (a face touching it twice, an edge without exactly one lateral face, a cell met twice).
fn ring(mesh: &BvmMesh, at: &At, jnb: &[Vec<usize>], v: usize, side: Side) -> Option<Ring> {
    let kind = side.kind();
    let mut polys: Vec<usize> = at
        .of(v)
        .iter()
        .map(|&f| mesh.facets[f].poly)
        .filter(|&p| mesh.polygons[p].kind == kind)
        .collect();
    polys.sort_unstable();
    polys.dedup();
    if polys.len() < 3 {
        return None;
    }
    // Each surface face's out-end and in-end at v.
    let mut out_end = HashMap::new();
    let mut by_in_end = HashMap::new();
    for &p in &polys {
        let f = fan(mesh, at.of(v), p, v)?;
        let out = f.first()?.1[1];
        let inn = f.last()?.1[2];
        out_end.insert(p, out);
        if by_in_end.insert(inn, p).is_some() {
            return None;
        }
    }
    let mut order = vec![polys[0]];
    let mut ends = Vec::new();
    loop {
        let y = out_end[order.last()?];
        ends.push(y);
        let next = *by_in_end.get(&y)?;
        if next == order[0] {
            break;
        }
        if order.len() >= polys.len() {
            return None;
        }
        order.push(next);
    }
    if order.len() != polys.len() {
        return None;
    }
    let cells: Vec<usize> = order
        .iter()
        .map(|&p| mesh.polygons[p].cells[0])
        .collect::<Option<_>>()?;
    let mut seen = cells.clone();
    seen.sort_unstable();
    seen.dedup();
    if seen.len() != cells.len() {
        return None;
    }
    let mut laterals = Vec::with_capacity(ends.len());
    for &y in &ends {
        let mut l: Vec<usize> = at
            .of(v)
            .iter()
            .filter(|&&f| mesh.facets[f].v.contains(&y))
            .map(|&f| mesh.facets[f].poly)
            .filter(|&p| mesh.polygons[p].kind == FaceKind::Lateral)
            .collect();
        l.dedup();
        let [l] = l[..] else { return None };
        laterals.push(l);
    }
    let down: Vec<usize> = jnb[v]
        .iter()
        .copied()
        .filter(|u| !ends.contains(u))
        .collect();
    if down.is_empty() {
        return None;
    }
    Some(Ring {
        side,
        v,
        polys: order,
        cells,
        ends,
        laterals,
        down,
    })
}

/// Every change a split makes (new vertices are `n` and `n + 1`, `n` the mesh's vertex count).
#[derive(Debug, Clone)]
struct Plan {
    side: Side,
    v: usize,
    cells: [usize; 2],
    valence: usize,
    /// New positions of V, A1 (= n) and A2 (= n + 1).
    pos: [V3; 3],
    /// Facets whose vertices change (index, new vertices), and new facets.
    replace: Vec<(usize, [usize; 3])>,
    add: Vec<Facet>,
    new_poly: Polygon,
    /// Polygons whose corner V becomes two corners (polygon, the two in boundary order), and
    /// polygons whose corner V becomes one other vertex.
    corners2: Vec<(usize, [usize; 2])>,
    corners1: Vec<(usize, usize)>,
    /// Junction edges whose V end moves to another vertex (edge, new vertex), and new junctions.
    moved: Vec<([usize; 2], usize)>,
    new_junctions: Vec<([usize; 2], bool)>,
}

/// Split a fan (from out-edge to in-edge) at its middle: the first half takes `o` for v, the rest
/// `n`, and a new facet (o, w, n) fills the opening at the vertex w between them.
fn split_fan(
    fan: &[(usize, [usize; 3])],
    o: usize,
    n: usize,
    poly: usize,
    replace: &mut Vec<(usize, [usize; 3])>,
    add: &mut Vec<Facet>,
) {
    let s = fan.len().div_ceil(2);
    for (k, &(f, t)) in fan.iter().enumerate() {
        let w = if k < s { o } else { n };
        if w != t[0] {
            replace.push((f, [w, t[1], t[2]]));
        }
    }
    add.push(Facet {
        v: [o, fan[s - 1].1[2], n],
        poly,
    });
}

fn unit_mean(x: &[f64], v: usize, to: impl Iterator<Item = usize>) -> Option<V3> {
    let pv = crate::geom::at(x, v);
    let s = to
        .filter_map(|u| try_normalize(sub(crate::geom::at(x, u), pv)))
        .fold([0.0; 3], add);
    try_normalize(s)
}

/// The split of ring `r` between ring positions i and j (not adjacent), born at size `eps`.
fn plan(mesh: &BvmMesh, at: &At, r: &Ring, i: usize, j: usize, eps: f64) -> Option<Plan> {
    let k = r.cells.len();
    let v = r.v;
    let (a1, a2) = (mesh.n_vertices(), mesh.n_vertices() + 1);
    // Ring edge e lies on arc 1 (from i forward to j) or arc 2.
    let on_arc1 = |e: usize| (e + k - i) % k < (j + k - i) % k;
    let mut replace = Vec::new();
    let mut add = Vec::new();
    let mut corners1 = Vec::new();
    let mut corners2 = Vec::new();
    for (pos, &p) in r.polys.iter().enumerate() {
        let f = fan(mesh, at.of(v), p, v)?;
        if pos == i || pos == j {
            // Out-edge is ring edge pos, in-edge ring edge pos − 1.
            let (o, n) = if on_arc1(pos) { (a1, a2) } else { (a2, a1) };
            split_fan(&f, o, n, p, &mut replace, &mut add);
            corners2.push((p, [n, o]));
        } else {
            // Strictly inside one arc: both its edges are on it.
            let w = if on_arc1(pos) { a1 } else { a2 };
            replace.extend(f.iter().map(|&(fi, t)| (fi, [w, t[1], t[2]])));
            corners1.push((p, w));
        }
    }
    for (e, &l) in r.laterals.iter().enumerate() {
        let f = fan(mesh, at.of(v), l, v)?;
        let a = if on_arc1(e) { a1 } else { a2 };
        let surface_out = f.first()?.1[1] == r.ends[e];
        if !surface_out && f.last()?.1[2] != r.ends[e] {
            return None;
        }
        let (o, n) = if surface_out { (a, v) } else { (v, a) };
        split_fan(&f, o, n, l, &mut replace, &mut add);
        corners2.push((l, [n, o]));
    }
    let ci = r.cells[i];
    let cj = r.cells[j];
    let lateral_tension = mesh.polygons[r.laterals[0]].tension;
    let kap = |c: usize| mesh.polygons[r.polys[c]].kappa;
    let kappa = match (kap(i), kap(j)) {
        (None, None) => None,
        (a, b) => Some(0.5 * (a.unwrap_or(mesh.kappa) + b.unwrap_or(mesh.kappa))),
    };
    let np = mesh.polygons.len();
    add.push(Facet {
        v: [a1, a2, v],
        poly: np,
    });
    let new_poly = Polygon {
        kind: FaceKind::Lateral,
        cells: [Some(ci), Some(cj)],
        bodies: [Some(ci), Some(cj)],
        corners: vec![a1, a2, v],
        tension: lateral_tension,
        flat: false,
        kappa,
    };
    let arc = |first: bool| (0..k).filter(move |&e| on_arc1(e) == first);
    let d1 = unit_mean(&mesh.x, v, arc(true).map(|e| r.ends[e]))?;
    let d2 = unit_mean(&mesh.x, v, arc(false).map(|e| r.ends[e]))
        .filter(|d| dot(*d, d1) < 0.999)
        .unwrap_or(scale(d1, -1.0));
    let dv = unit_mean(&mesh.x, v, r.down.iter().copied())?;
    let pv = mesh.pos(v);
    let pos = [
        crate::geom::add(pv, scale(dv, eps)),
        crate::geom::add(pv, scale(d1, eps)),
        crate::geom::add(pv, scale(d2, eps)),
    ];
    let moved = (0..k)
        .map(|e| {
            let y = r.ends[e];
            ([v.min(y), v.max(y)], if on_arc1(e) { a1 } else { a2 })
        })
        .collect();
    let basal = r.side == Side::Basal;
    Some(Plan {
        side: r.side,
        v,
        cells: [ci, cj],
        valence: k,
        pos,
        replace,
        add,
        new_poly,
        corners2,
        corners1,
        moved,
        new_junctions: vec![([a1, a2], basal), ([v, a1], false), ([v, a2], false)],
    })
}

/// A junction's vertex pair, sorted (refinement writes some unsorted).
fn key(e: [usize; 2]) -> [usize; 2] {
    [e[0].min(e[1]), e[0].max(e[1])]
}

/// Make the split (checked first: a plan that does not fit leaves the mesh unchanged).
fn apply_plan(mesh: &mut BvmMesh, p: &Plan) -> Result<()> {
    let n = mesh.n_vertices();
    let err = |m: String| BvmError::Input(format!("scutoid split at vertex {}: {m}", p.v));
    let index: HashMap<[usize; 2], usize> = mesh
        .junctions
        .iter()
        .enumerate()
        .map(|(i, &(e, _))| (key(e), i))
        .collect();
    let moved: Vec<(usize, usize)> = p
        .moved
        .iter()
        .map(|&(e, w)| index.get(&key(e)).map(|&j| (j, w)))
        .collect::<Option<_>>()
        .ok_or_else(|| err("a ring edge is not a junction".into()))?;
    let polys = p
        .corners1
        .iter()
        .map(|c| c.0)
        .chain(p.corners2.iter().map(|c| c.0));
    for poly in polys {
        if !mesh.polygons[poly].corners.contains(&p.v) {
            return Err(err(format!("polygon {poly} does not have it as a corner")));
        }
    }
    let [pv, p1, p2] = p.pos;
    mesh.x[3 * p.v..3 * p.v + 3].copy_from_slice(&pv);
    mesh.x.extend_from_slice(&p1);
    mesh.x.extend_from_slice(&p2);
    mesh.interior_of.extend([None, None]);
    for &(f, t) in &p.replace {
        mesh.facets[f].v = t;
    }
    mesh.facets.extend_from_slice(&p.add);
    mesh.polygons.push(p.new_poly.clone());
    for &(poly, w) in &p.corners1 {
        let c = &mut mesh.polygons[poly].corners;
        let k = c.iter().position(|&u| u == p.v).expect("checked");
        c[k] = w;
    }
    for &(poly, [a, b]) in &p.corners2 {
        let c = &mut mesh.polygons[poly].corners;
        let k = c.iter().position(|&u| u == p.v).expect("checked");
        c.splice(k..=k, [a, b]);
    }
    for (j, w) in moved {
        let [a, b] = mesh.junctions[j].0;
        let o = if a == p.v { b } else { a };
        mesh.junctions[j].0 = [o.min(w), o.max(w)];
    }
    for &([a, b], basal) in &p.new_junctions {
        mesh.junctions.push(([a.min(b), a.max(b)], basal));
    }
    mesh.junctions.sort_unstable();
    debug_assert!(n + 2 == mesh.n_vertices());
    Ok(())
}

/// Pressures λ fitted to the gradient at x: least squares ∇E ≈ Σ_b λ_b ∇V_b.
pub fn pressures(mesh: &BvmMesh, x: &[f64]) -> Option<Vec<f64>> {
    let ev = Evaluator::new(mesh);
    let mut g = vec![0.0; x.len()];
    ev.energy(mesh, x, Some(&mut g));
    let nb = mesh.bodies.len();
    // Per vertex, its (body, ∇V) entries.
    let mut jv: Vec<Vec<(usize, V3)>> = vec![Vec::new(); mesh.n_vertices()];
    for (fi, f) in mesh.facets.iter().enumerate() {
        let p = f.v.map(|u| crate::geom::at(x, u));
        let gr = [cross(p[1], p[2]), cross(p[2], p[0]), cross(p[0], p[1])];
        for (side, b) in mesh.facet_bodies(fi).into_iter().enumerate() {
            let Some(b) = b else { continue };
            let s = if side == 0 { 1.0 } else { -1.0 } / 6.0;
            for k in 0..3 {
                let list = &mut jv[f.v[k]];
                let d = scale(gr[k], s);
                match list.iter_mut().find(|(c, _)| *c == b) {
                    Some((_, acc)) => *acc = add(*acc, d),
                    None => list.push((b, d)),
                }
            }
        }
    }
    let mut jjt = nalgebra::DMatrix::<f64>::zeros(nb, nb);
    let mut jg = nalgebra::DVector::<f64>::zeros(nb);
    for (v, list) in jv.iter().enumerate() {
        let gv = crate::geom::at(&g, v);
        for &(b, jb) in list {
            jg[b] += dot(jb, gv);
            for &(c, jc) in list {
                jjt[(b, c)] += dot(jb, jc);
            }
        }
    }
    let l = jjt.cholesky()?.solve(&jg);
    Some(l.iter().copied().collect())
}

/// Tension minus the pressures' work of facet `t` (in polygon `poly`) at positions `pos`.
fn facet_lagrangian(
    poly: &Polygon,
    t: [usize; 3],
    pos: &dyn Fn(usize) -> V3,
    lambda: &[f64],
) -> f64 {
    let p = t.map(pos);
    let (a, _) = tri_area_grad(p);
    let v6 = dot(p[0], cross(p[1], p[2])) / 6.0;
    let mut l = poly.tension * a;
    for (side, b) in poly.bodies.into_iter().enumerate() {
        if let Some(b) = b {
            l -= lambda[b] * if side == 0 { v6 } else { -v6 };
        }
    }
    l
}

/// The Lagrangian's change by the split (exact: the facets and junctions it touches, and the
/// bending over the whole mesh if there is any).
fn lagrangian_change(mesh: &BvmMesh, at: &At, plan: &Plan, lambda: &[f64]) -> f64 {
    let v = plan.v;
    let n = mesh.n_vertices();
    let old = |u: usize| mesh.pos(u);
    let new = |u: usize| {
        if u == v {
            plan.pos[0]
        } else if u == n {
            plan.pos[1]
        } else if u == n + 1 {
            plan.pos[2]
        } else {
            mesh.pos(u)
        }
    };
    let repl: HashMap<usize, [usize; 3]> = plan.replace.iter().copied().collect();
    let mut d = 0.0;
    for &f in at.of(v) {
        let poly = &mesh.polygons[mesh.facets[f].poly];
        d -= facet_lagrangian(poly, mesh.facets[f].v, &old, lambda);
        let t = repl.get(&f).copied().unwrap_or(mesh.facets[f].v);
        d += facet_lagrangian(poly, t, &new, lambda);
    }
    for f in &plan.add {
        let poly = mesh.polygons.get(f.poly).unwrap_or(&plan.new_poly);
        d += facet_lagrangian(poly, f.v, &new, lambda);
    }
    let tau = mesh.line_tension;
    if tau != 0.0 {
        let len = |pos: &dyn Fn(usize) -> V3, a: usize, b: usize| norm(sub(pos(a), pos(b)));
        let moved: HashMap<[usize; 2], usize> = plan.moved.iter().copied().collect();
        for &([a, b], basal) in &mesh.junctions {
            if !basal || (a != v && b != v) {
                continue;
            }
            d -= tau * len(&old, a, b);
            let o = if a == v { b } else { a };
            let w = moved.get(&key([a, b])).copied().unwrap_or(v);
            d += tau * len(&new, o, w);
        }
        for &([a, b], basal) in &plan.new_junctions {
            if basal {
                d += tau * len(&new, a, b);
            }
        }
    }
    if mesh.has_bending() {
        let mut trial = mesh.clone();
        if apply_plan(&mut trial, plan).is_err() {
            return f64::INFINITY;
        }
        let b0 = Evaluator::new(mesh).term(Term::InterfacialBending, mesh, &mesh.x, None);
        let b1 = Evaluator::new(&trial).term(Term::InterfacialBending, &trial, &trial.x, None);
        d += b1 - b0;
    }
    d
}

/// The neighbour pairs of cells on each side: pairs whose lateral face has an edge on that
/// side's surface.
pub fn neighbour_pairs(mesh: &BvmMesh, side: Side) -> HashSet<(usize, usize)> {
    let kind = side.kind();
    let key = |a: usize, b: usize| (a.min(b), a.max(b));
    let mut surface_edges = HashSet::new();
    for f in &mesh.facets {
        if mesh.polygons[f.poly].kind == kind {
            for r in 0..3 {
                surface_edges.insert(key(f.v[r], f.v[(r + 1) % 3]));
            }
        }
    }
    let mut pairs = HashSet::new();
    for f in &mesh.facets {
        let p = &mesh.polygons[f.poly];
        if p.kind != FaceKind::Lateral {
            continue;
        }
        let (Some(a), Some(b)) = (p.cells[0], p.cells[1]) else {
            continue;
        };
        if (0..3).any(|r| surface_edges.contains(&key(f.v[r], f.v[(r + 1) % 3]))) {
            pairs.insert(key(a, b));
        }
    }
    pairs
}

/// The pairs of cells that are neighbours on one surface only, per side ([`Side::BOTH`]'s
/// order): apical and basal neighbours differ there (a junction contracted on the other side, or
/// a split's new junction).
pub fn one_sided_pairs(mesh: &BvmMesh) -> [HashSet<(usize, usize)>; 2] {
    let [a, b] = Side::BOTH.map(|s| neighbour_pairs(mesh, s));
    [
        a.difference(&b).copied().collect(),
        b.difference(&a).copied().collect(),
    ]
}

/// Pairs of cells that share a lateral face anywhere.
fn lateral_pairs(mesh: &BvmMesh) -> HashSet<(usize, usize)> {
    mesh.polygons
        .iter()
        .filter(|p| p.kind == FaceKind::Lateral)
        .filter_map(|p| Some((p.cells[0]?, p.cells[1]?)))
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect()
}

/// The vertices where four or more cells meet on one side: (vertex, side, the cells in cyclic
/// order).
pub fn multicellular_vertices(mesh: &BvmMesh) -> Vec<(usize, Side, Vec<usize>)> {
    let at = At::new(mesh);
    let jnb = mesh.junction_neighbours();
    (0..mesh.n_vertices())
        .filter(|&v| mesh.interior_of[v].is_none())
        .flat_map(|v| Side::BOTH.map(|s| (v, s)))
        .filter_map(|(v, s)| ring(mesh, &at, &jnb, v, s))
        .filter(|r| r.cells.len() >= 4)
        .map(|r| (r.v, r.side, r.cells))
        .collect()
}

/// The ring at v on `side` and the positions of `cells` in it (ordered), or why not.
fn ring_and_pair(
    mesh: &BvmMesh,
    v: usize,
    side: Side,
    cells: [usize; 2],
) -> Result<(At, Ring, usize, usize)> {
    let err = |m: &str| {
        BvmError::Input(format!(
            "no scutoid split at vertex {v} ({side:?}) between cells {cells:?}: {m}"
        ))
    };
    let at = At::new(mesh);
    let jnb = mesh.junction_neighbours();
    let r =
        ring(mesh, &at, &jnb, v, side).ok_or_else(|| err("not a junction vertex of that side"))?;
    let pos = |c: usize| r.cells.iter().position(|&d| d == c);
    let (Some(i), Some(j)) = (pos(cells[0]), pos(cells[1])) else {
        return Err(err("a cell does not meet there"));
    };
    let (i, j) = (i.min(j), i.max(j));
    let k = r.cells.len();
    if j == i + 1 || (j + 1) % k == i || i == j {
        return Err(err("the cells are next to each other there"));
    }
    Ok((at, r, i, j))
}

/// Split vertex v on `side` so that `cells` become neighbours there, born at size `eps` (see the
/// module docs). Refused (mesh unchanged) where the vertex or the pair does not allow it.
pub fn split_vertex(
    mesh: &mut BvmMesh,
    v: usize,
    side: Side,
    cells: [usize; 2],
    eps: f64,
) -> Result<()> {
    let (at, r, i, j) = ring_and_pair(mesh, v, side, cells)?;
    let p = plan(mesh, &at, &r, i, j, eps).ok_or_else(|| {
        BvmError::Input(format!(
            "no scutoid split at vertex {v}: a fan is not simple"
        ))
    })?;
    apply_plan(mesh, &p)
}

/// The rate of change of E − Σ λ_b V_b (λ fitted to the gradient) per unit of opening of that
/// split at size `eps`: negative where the split is pulled open.
pub fn opening_rate(
    mesh: &BvmMesh,
    v: usize,
    side: Side,
    cells: [usize; 2],
    eps: f64,
) -> Result<f64> {
    let (at, r, i, j) = ring_and_pair(mesh, v, side, cells)?;
    let p = plan(mesh, &at, &r, i, j, eps).ok_or_else(|| {
        BvmError::Input(format!(
            "no scutoid split at vertex {v}: a fan is not simple"
        ))
    })?;
    let lambda = pressures(mesh, &mesh.x)
        .ok_or_else(|| BvmError::Input("the volume constraints are degenerate".into()))?;
    Ok(lagrangian_change(mesh, &at, &p, &lambda) / eps)
}

/// Scutoid splits as a topology change, with their tabu list and record.
#[derive(Debug, Clone, Default)]
pub struct Scutoids {
    pub opts: ScutoidOptions,
    /// Pairs that lost their junction on a side (never given one back there).
    pub lost: HashSet<(Side, usize, usize)>,
    pub made: Vec<Split>,
}

impl Scutoids {
    pub fn new(opts: ScutoidOptions) -> Self {
        Self {
            opts,
            ..Self::default()
        }
    }

    /// The splits due at the mesh's positions, steepest first: (plan, rate).
    fn candidates(&self, mesh: &BvmMesh) -> Vec<(Plan, f64)> {
        if self.made.len() >= self.opts.max_splits || mesh.has_flat() {
            return Vec::new();
        }
        let at = At::new(mesh);
        let jnb = mesh.junction_neighbours();
        let lbar = mean_junction_length(mesh, &mesh.x);
        let eps = self.opts.rlen * lbar;
        let rings: Vec<Ring> = (0..mesh.n_vertices())
            .filter(|&v| mesh.interior_of[v].is_none() && jnb[v].len() >= 5)
            .flat_map(|v| Side::BOTH.map(|s| (v, s)))
            .filter_map(|(v, s)| ring(mesh, &at, &jnb, v, s))
            .filter(|r| r.cells.len() >= 4)
            .collect();
        if rings.is_empty() {
            return Vec::new();
        }
        let Some(lambda) = pressures(mesh, &mesh.x) else {
            return Vec::new();
        };
        let pairs = lateral_pairs(mesh);
        let mut out = Vec::new();
        for r in &rings {
            let k = r.cells.len();
            let mut best: Option<(Plan, f64)> = None;
            for i in 0..k {
                for j in i + 2..k {
                    if (j + 1) % k == i {
                        continue;
                    }
                    let (a, b) = (r.cells[i].min(r.cells[j]), r.cells[i].max(r.cells[j]));
                    if pairs.contains(&(a, b)) || self.lost.contains(&(r.side, a, b)) {
                        continue;
                    }
                    let Some(p) = plan(mesh, &at, r, i, j, eps) else {
                        continue;
                    };
                    let rate = lagrangian_change(mesh, &at, &p, &lambda) / eps;
                    if rate < -self.opts.pull_tol * lbar && best.as_ref().is_none_or(|b| rate < b.1)
                    {
                        best = Some((p, rate));
                    }
                }
            }
            out.extend(best);
        }
        out.sort_by(|a, b| a.1.total_cmp(&b.1));
        out
    }

    /// The splits due at the mesh's positions (at most one per vertex), steepest first.
    pub fn survey(&self, mesh: &BvmMesh) -> Vec<Split> {
        self.candidates(mesh)
            .into_iter()
            .map(|(p, slope)| Split {
                side: p.side,
                cells: p.cells,
                valence: p.valence,
                slope,
            })
            .collect()
    }

    /// Is a split due at positions x?
    pub fn is_due(&self, mesh: &BvmMesh, x: &[f64]) -> bool {
        let mut m = mesh.clone();
        m.x.copy_from_slice(x);
        !self.candidates(&m).is_empty()
    }

    /// Make the splits due, steepest first, each at a vertex whose neighbourhood no earlier split
    /// of this round touched; returns how many.
    pub fn split(&mut self, mesh: &mut BvmMesh) -> Result<usize> {
        let cands = self.candidates(mesh);
        let mut touched: HashSet<usize> = HashSet::new();
        let mut made = 0;
        for (p, rate) in cands {
            if self.made.len() >= self.opts.max_splits {
                break;
            }
            // Re-planned on the current mesh (its new vertices are numbered after earlier ones).
            let Ok((at, r, i, j)) = ring_and_pair(mesh, p.v, p.side, p.cells) else {
                continue;
            };
            // The vertices of the candidate's star: disjoint from what changed.
            let near: HashSet<usize> = at.of(p.v).iter().flat_map(|&f| mesh.facets[f].v).collect();
            if near.iter().any(|u| touched.contains(u)) {
                continue;
            }
            let eps = norm(sub(p.pos[0], mesh.pos(p.v)));
            let Some(q) = plan(mesh, &at, &r, i, j, eps) else {
                continue;
            };
            apply_plan(mesh, &q)?;
            touched.extend(near);
            touched.extend([mesh.n_vertices() - 2, mesh.n_vertices() - 1]);
            self.made.push(Split {
                side: q.side,
                cells: q.cells,
                valence: q.valence,
                slope: rate,
            });
            made += 1;
        }
        Ok(made)
    }

    /// Record the pairs that lost their junction between `before` and the mesh now.
    pub fn record_losses(&mut self, before: &[HashSet<(usize, usize)>; 2], mesh: &BvmMesh) {
        for (s, old) in Side::BOTH.into_iter().zip(before) {
            let now = neighbour_pairs(mesh, s);
            self.lost
                .extend(old.difference(&now).map(|&(a, b)| (s, a, b)));
        }
    }
}

impl Change<BvmMesh, BvmError> for Scutoids {
    fn due(&mut self, mesh: &BvmMesh, pr: &Progress<'_>) -> bool {
        pr.iteration.is_multiple_of(self.opts.check_every.max(1)) && self.is_due(mesh, &pr.state.x)
    }

    fn apply(&mut self, mesh: &mut BvmMesh, _p: Option<&[f64]>) -> Result<usize> {
        self.split(mesh)
    }
}

/// Another change (contractions, folds, remeshing) first, scutoid splits when it has nothing to
/// do; the pairs its changes cost a junction are recorded so that no split gives them back.
#[derive(Debug, Clone)]
pub struct WithScutoids<C> {
    pub inner: C,
    pub scutoids: Scutoids,
}

/// `inner`'s change, then (if it made none) the splits, recording what `inner` cost.
pub fn apply_then_split(
    inner: &mut dyn Change<BvmMesh, BvmError>,
    scutoids: &mut Scutoids,
    mesh: &mut BvmMesh,
    p: Option<&[f64]>,
) -> Result<usize> {
    let before = Side::BOTH.map(|s| neighbour_pairs(mesh, s));
    let n = inner.apply(mesh, p)?;
    if n > 0 {
        scutoids.record_losses(&before, mesh);
        return Ok(n);
    }
    scutoids.split(mesh)
}

impl<C: Change<BvmMesh, BvmError>> Change<BvmMesh, BvmError> for WithScutoids<C> {
    fn due(&mut self, mesh: &BvmMesh, pr: &Progress<'_>) -> bool {
        self.inner.due(mesh, pr) || self.scutoids.due(mesh, pr)
    }

    fn apply(&mut self, mesh: &mut BvmMesh, p: Option<&[f64]>) -> Result<usize> {
        apply_then_split(&mut self.inner, &mut self.scutoids, mesh, p)
    }

    fn learned(&mut self) -> bool {
        self.inner.learned()
    }
}
