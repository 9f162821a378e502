//! Planar cross sections of a BVM mesh: every body's outline in a plane, as closed polygons.
//!
//! [`section`] intersects every facet of a [`BvmMesh`] with a [`Plane`]. A facet that the plane
//! crosses gives one segment between the points where the plane meets two of its edges; the
//! segment belongs to each of the (up to two) bodies the facet's polygon bounds
//! ([`Polygon::bodies`](crate::bvm::mesh::Polygon)), and remembers the polygon's [`FaceKind`], so
//! an outline can be drawn by interface (apical, basal, lateral). Each body's segments are then
//! chained into loops by the mesh edge their ends lie on (an edge's crossing point is computed once,
//! so the two facets beside it meet exactly), never by comparing coordinates.
//!
//! Segments are oriented: a loop runs counter-clockwise around its body seen from the side the
//! plane's normal points to, so [`Chain::signed_area`] is the area of the body's cut (holes, if a
//! body had any, come out clockwise and subtract). The orientation is read off the facets' corner
//! order (outward for `bodies[0]`), not from coordinates, so short segments cannot flip it.
//!
//! A vertex exactly on the plane counts as lying on the normal's side: the plane is moved by an
//! infinitesimal amount against its normal (symbolic perturbation), so every vertex is strictly on
//! one side, every crossed edge is crossed once and chaining needs no tolerance; the crossing point
//! of an edge with an end on the plane is that end, so the section is the limit of nearby ones.
//! Where a body's surface is not closed (a mesh with a hole) its segments form open chains, which
//! are reported in [`BodySection::open`], never dropped.
//!
//! [`Plane::basis`] and [`Chain::project`] give in-plane coordinates; [`clip_polygon`] and
//! [`clip_polyline`] cut 2D outlines to a rectangular window for drawing.

use crate::bvm::BvmMesh;
use crate::bvm::mesh::{BodyKind, FaceKind};
use crate::geom::{V3, add, cross, dot, scale, sub, try_normalize};
use std::collections::HashMap;

/// A plane through `point` with unit normal `normal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub point: V3,
    pub normal: V3,
}

impl Plane {
    /// The plane through `point` perpendicular to `normal` (normalised here); None if `normal` is
    /// zero or anything is not finite.
    pub fn new(point: V3, normal: V3) -> Option<Plane> {
        if point.iter().chain(&normal).any(|v| !v.is_finite()) {
            return None;
        }
        Some(Plane {
            point,
            normal: try_normalize(normal)?,
        })
    }

    /// The plane through `point` spanned by the directions `u` and `w` (not parallel), with its
    /// in-plane basis: `u` normalised, `w` made orthogonal to it, normal u × w. Loops are then
    /// counter-clockwise in (u, w) coordinates.
    pub fn spanned(point: V3, u: V3, w: V3) -> Option<(Plane, V3, V3)> {
        let u = try_normalize(u)?;
        let w = try_normalize(sub(w, scale(u, dot(w, u))))?;
        let plane = Plane::new(point, cross(u, w))?;
        Some((plane, u, w))
    }

    /// Signed distance of `p` from the plane (positive on the normal's side).
    pub fn distance(&self, p: V3) -> f64 {
        dot(sub(p, self.point), self.normal)
    }

    /// An orthonormal in-plane basis (u, w) with u along the in-plane part of `hint` and
    /// u × w = normal (so loops are counter-clockwise in (u, w)); None if `hint` is along the
    /// normal.
    pub fn basis(&self, hint: V3) -> Option<(V3, V3)> {
        let u = try_normalize(sub(hint, scale(self.normal, dot(hint, self.normal))))?;
        Some((u, cross(self.normal, u)))
    }

    /// In-plane coordinates of `p` (projected onto the plane) in the basis (u, w) from `point`.
    pub fn to_2d(&self, p: V3, u: V3, w: V3) -> [f64; 2] {
        let d = sub(p, self.point);
        [dot(d, u), dot(d, w)]
    }
}

/// Where one segment of a section comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SegmentInfo {
    /// The interface kind of the facet's polygon.
    pub kind: FaceKind,
    /// The polygon (index into `BvmMesh::polygons`).
    pub poly: usize,
    /// The facet (index into `BvmMesh::facets`).
    pub facet: usize,
    /// The body on the other side of the facet (a neighbour cell, the lumen), if any.
    pub other: Option<usize>,
}

/// A chain of section segments of one body: `points[i]` → `points[i + 1]` is segment `segs[i]`;
/// a closed chain has as many segments as points (the last one back to `points[0]`, which is not
/// repeated), an open one one fewer.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    pub points: Vec<V3>,
    pub segs: Vec<SegmentInfo>,
    pub closed: bool,
}

impl Chain {
    /// Signed area enclosed (closing an open chain by a straight segment), seen from the side
    /// `normal` points to: positive for counter-clockwise.
    pub fn signed_area(&self, normal: V3) -> f64 {
        let n = self.points.len();
        if n < 3 {
            return 0.0;
        }
        let p0 = self.points[0];
        let mut a = 0.0;
        for i in 1..n - 1 {
            a += dot(
                cross(sub(self.points[i], p0), sub(self.points[i + 1], p0)),
                normal,
            );
        }
        0.5 * a
    }

    /// Length of the chain's segments.
    pub fn length(&self) -> f64 {
        let n = self.points.len();
        (0..self.segs.len())
            .map(|i| {
                let d = sub(self.points[(i + 1) % n], self.points[i]);
                dot(d, d).sqrt()
            })
            .sum()
    }

    /// The points in in-plane coordinates (see [`Plane::to_2d`]).
    pub fn project(&self, plane: &Plane, u: V3, w: V3) -> Vec<[f64; 2]> {
        self.points.iter().map(|&p| plane.to_2d(p, u, w)).collect()
    }

    /// The chain split into maximal runs of segments from one interface kind, each a polyline of
    /// its points (a closed chain of one kind: one run ending where it starts). A closed chain's
    /// runs start where the kind changes, so no run is split at `points[0]`.
    pub fn runs(&self) -> Vec<(FaceKind, Vec<V3>)> {
        let m = self.segs.len();
        if m == 0 {
            return Vec::new();
        }
        let n = self.points.len();
        let start = if self.closed {
            (0..m)
                .find(|&i| self.segs[i].kind != self.segs[(i + m - 1) % m].kind)
                .unwrap_or(0)
        } else {
            0
        };
        let mut out: Vec<(FaceKind, Vec<V3>)> = Vec::new();
        for k in 0..m {
            let i = (start + k) % m;
            let kind = self.segs[i].kind;
            let (a, b) = (self.points[i], self.points[(i + 1) % n]);
            match out.last_mut() {
                Some((kk, pts)) if *kk == kind => pts.push(b),
                _ => out.push((kind, vec![a, b])),
            }
        }
        out
    }
}

/// One body's cut.
#[derive(Debug, Clone, PartialEq)]
pub struct BodySection {
    pub body: usize,
    pub kind: BodyKind,
    /// Closed loops, counter-clockwise around the body seen from the normal's side.
    pub loops: Vec<Chain>,
    /// Open chains: where the body's surface is not closed. Empty for a closed mesh.
    pub open: Vec<Chain>,
}

impl BodySection {
    /// Area of the cut: the loops' signed areas summed (holes subtract).
    pub fn area(&self, normal: V3) -> f64 {
        self.loops.iter().map(|l| l.signed_area(normal)).sum()
    }
}

/// A mesh's section: the bodies the plane cuts, in body order.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub plane: Plane,
    pub bodies: Vec<BodySection>,
    /// Number of mesh vertices exactly on the plane (counted on the normal's side).
    pub on_plane: usize,
}

impl Section {
    /// The cut of body `b`, if the plane meets it.
    pub fn body(&self, b: usize) -> Option<&BodySection> {
        self.bodies.iter().find(|s| s.body == b)
    }

    /// Whether every body's chains are closed.
    pub fn is_closed(&self) -> bool {
        self.bodies.iter().all(|b| b.open.is_empty())
    }
}

/// A crossing point's key: the mesh edge it lies on, as a sorted vertex pair.
type Node = (usize, usize);

struct Seg {
    from: Node,
    to: Node,
    info: SegmentInfo,
}

/// The cross section of `mesh` by `plane` (see the module docs).
pub fn section(mesh: &BvmMesh, plane: &Plane) -> Section {
    let nv = mesh.n_vertices();
    let s: Vec<f64> = (0..nv).map(|v| plane.distance(mesh.pos(v))).collect();
    let on_plane = s.iter().filter(|&&d| d == 0.0).count();
    // Symbolic perturbation: a vertex on the plane counts as on the positive side.
    let pos = |v: usize| s[v] >= 0.0;
    let mut points: HashMap<Node, V3> = HashMap::new();
    let mut per_body: Vec<Vec<Seg>> = (0..mesh.bodies.len()).map(|_| Vec::new()).collect();
    for (fi, f) in mesh.facets.iter().enumerate() {
        let sides = [pos(f.v[0]), pos(f.v[1]), pos(f.v[2])];
        if sides[0] == sides[1] && sides[1] == sides[2] {
            continue;
        }
        // Going around the facet (outward for bodies[0]), the plane is left once (+ to −) and
        // entered once (− to +); for bodies[0] the segment runs from the leaving crossing to the
        // entering one, which is counter-clockwise around the body seen from +normal.
        let (mut leave, mut enter) = (None, None);
        for i in 0..3 {
            let (a, b) = (f.v[i], f.v[(i + 1) % 3]);
            let key = (a.min(b), a.max(b));
            match (sides[i], sides[(i + 1) % 3]) {
                (true, false) => leave = Some(key),
                (false, true) => enter = Some(key),
                _ => continue,
            }
            points.entry(key).or_insert_with(|| {
                let (pa, pb) = (mesh.pos(key.0), mesh.pos(key.1));
                let (sa, sb) = (s[key.0], s[key.1]);
                // The signs differ, so sa − sb ≠ 0; t = 0 for an end on the plane.
                let t = sa / (sa - sb);
                add(pa, scale(sub(pb, pa), t))
            });
        }
        let (Some(leave), Some(enter)) = (leave, enter) else {
            continue;
        };
        let poly = &mesh.polygons[f.poly];
        let info = |other| SegmentInfo {
            kind: poly.kind,
            poly: f.poly,
            facet: fi,
            other,
        };
        if let Some(b) = poly.bodies[0] {
            per_body[b].push(Seg {
                from: leave,
                to: enter,
                info: info(poly.bodies[1]),
            });
        }
        if let Some(b) = poly.bodies[1] {
            per_body[b].push(Seg {
                from: enter,
                to: leave,
                info: info(poly.bodies[0]),
            });
        }
    }
    let bodies = per_body
        .into_iter()
        .enumerate()
        .filter(|(_, segs)| !segs.is_empty())
        .map(|(b, segs)| {
            let (loops, open) = chain(&segs, &points);
            BodySection {
                body: b,
                kind: mesh.bodies[b].kind,
                loops,
                open,
            }
        })
        .collect();
    Section {
        plane: *plane,
        bodies,
        on_plane,
    }
}

/// Chain one body's oriented segments into closed loops and open chains: first the walks from
/// nodes with more segments leaving than arriving (open chains), then the cycles left.
fn chain(segs: &[Seg], points: &HashMap<Node, V3>) -> (Vec<Chain>, Vec<Chain>) {
    let mut out: HashMap<Node, Vec<usize>> = HashMap::new();
    let mut excess: HashMap<Node, i64> = HashMap::new();
    // Pushed in reverse so that popping takes the segments in facet order (deterministic).
    for (i, s) in segs.iter().enumerate().rev() {
        out.entry(s.from).or_default().push(i);
    }
    for s in segs {
        *excess.entry(s.from).or_default() += 1;
        *excess.entry(s.to).or_default() -= 1;
    }
    let walk = |start: usize, out: &mut HashMap<Node, Vec<usize>>, stop_at_start: bool| {
        let first = segs[start].from;
        let mut pts = vec![points[&first]];
        let mut infos = Vec::new();
        let mut cur = start;
        loop {
            let s = &segs[cur];
            infos.push(s.info);
            if stop_at_start && s.to == first {
                return Chain {
                    points: pts,
                    segs: infos,
                    closed: true,
                };
            }
            pts.push(points[&s.to]);
            match out.get_mut(&s.to).and_then(|v| v.pop()) {
                Some(next) => cur = next,
                None => {
                    return Chain {
                        points: pts,
                        segs: infos,
                        closed: false,
                    };
                }
            }
        }
    };
    let (mut loops, mut open) = (Vec::new(), Vec::new());
    for s in segs {
        let e = excess.get_mut(&s.from).expect("every start node counted");
        while *e > 0 {
            *e -= 1;
            let Some(first) = out.get_mut(&s.from).and_then(|v| v.pop()) else {
                break;
            };
            open.push(walk(first, &mut out, false));
        }
    }
    for s in segs {
        while let Some(first) = out.get_mut(&s.from).and_then(|v| v.pop()) {
            let c = walk(first, &mut out, true);
            if c.closed {
                loops.push(c);
            } else {
                open.push(c);
            }
        }
    }
    (loops, open)
}

/// The part of a 2D polygon inside the rectangle [lo, hi] (Sutherland–Hodgman; a concave polygon
/// cut in several pieces comes back as one polygon joined along the window's edges, which fills
/// the same region). Empty if nothing is inside.
pub fn clip_polygon(poly: &[[f64; 2]], lo: [f64; 2], hi: [f64; 2]) -> Vec<[f64; 2]> {
    let mut cur: Vec<[f64; 2]> = poly.to_vec();
    // (axis, bound, keep values ≥ bound?)
    for (ax, bound, keep_above) in [
        (0, lo[0], true),
        (0, hi[0], false),
        (1, lo[1], true),
        (1, hi[1], false),
    ] {
        if cur.is_empty() {
            break;
        }
        let inside = |p: &[f64; 2]| {
            if keep_above {
                p[ax] >= bound
            } else {
                p[ax] <= bound
            }
        };
        let cross_at = |a: [f64; 2], b: [f64; 2]| {
            let t = (bound - a[ax]) / (b[ax] - a[ax]);
            let mut p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            p[ax] = bound;
            p
        };
        let mut next = Vec::with_capacity(cur.len() + 4);
        for i in 0..cur.len() {
            let (a, b) = (cur[i], cur[(i + 1) % cur.len()]);
            match (inside(&a), inside(&b)) {
                (true, true) => next.push(b),
                (true, false) => next.push(cross_at(a, b)),
                (false, true) => {
                    next.push(cross_at(a, b));
                    next.push(b);
                }
                (false, false) => {}
            }
        }
        cur = next;
    }
    if cur.len() < 3 { Vec::new() } else { cur }
}

/// The pieces of a 2D polyline inside the rectangle [lo, hi] (each segment clipped by
/// Liang–Barsky; consecutive inside pieces are joined).
pub fn clip_polyline(line: &[[f64; 2]], lo: [f64; 2], hi: [f64; 2]) -> Vec<Vec<[f64; 2]>> {
    let mut pieces: Vec<Vec<[f64; 2]>> = Vec::new();
    let mut open = false;
    for w in line.windows(2) {
        let (a, b) = (w[0], w[1]);
        let d = [b[0] - a[0], b[1] - a[1]];
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut hit = true;
        for ax in 0..2 {
            for (p, q) in [(-d[ax], a[ax] - lo[ax]), (d[ax], hi[ax] - a[ax])] {
                if p == 0.0 {
                    if q < 0.0 {
                        hit = false;
                    }
                } else {
                    let r = q / p;
                    if p < 0.0 {
                        t0 = t0.max(r);
                    } else {
                        t1 = t1.min(r);
                    }
                }
            }
        }
        if !hit || t0 > t1 {
            open = false;
            continue;
        }
        let at = |t: f64| [a[0] + t * d[0], a[1] + t * d[1]];
        if open && t0 == 0.0 {
            pieces.last_mut().expect("an open piece").push(at(t1));
        } else {
            pieces.push(vec![at(t0), at(t1)]);
        }
        open = t1 == 1.0;
    }
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvm::mesh::{Body, Polygon};

    /// A box [0, a] × [0, b] × [0, c] as one cell (level 0: each face a fan around its centre),
    /// faces counter-clockwise from outside, basal except the bottom (z = 0, apical).
    fn boxed(a: f64, b: f64, c: f64) -> BvmMesh {
        let mut x = Vec::new();
        for i in 0..8 {
            x.push((i & 1) as f64 * a);
            x.push(((i >> 1) & 1) as f64 * b);
            x.push(((i >> 2) & 1) as f64 * c);
        }
        let faces = [
            (vec![0, 2, 3, 1], FaceKind::Apical),
            (vec![4, 5, 7, 6], FaceKind::Basal),
            (vec![0, 1, 5, 4], FaceKind::Lateral),
            (vec![2, 6, 7, 3], FaceKind::Lateral),
            (vec![0, 4, 6, 2], FaceKind::Lateral),
            (vec![1, 3, 7, 5], FaceKind::Lateral),
        ];
        let polys = faces
            .into_iter()
            .map(|(corners, kind)| Polygon {
                kind,
                cells: [Some(0), None],
                bodies: [Some(0), None],
                corners,
                tension: 1.0,
                flat: false,
                kappa: None,
            })
            .collect();
        let body = Body {
            kind: BodyKind::Cell(0),
            target: a * b * c,
        };
        BvmMesh::from_polygons(x, 8, polys, vec![body]).unwrap()
    }

    /// Volume of every body by the divergence theorem (independent of the section code).
    fn volumes(mesh: &BvmMesh) -> Vec<f64> {
        let mut v = vec![0.0; mesh.bodies.len()];
        for f in &mesh.facets {
            let [a, b, c] = f.v.map(|i| mesh.pos(i));
            let d = dot(a, cross(b, c)) / 6.0;
            let p = &mesh.polygons[f.poly];
            if let Some(b0) = p.bodies[0] {
                v[b0] += d;
            }
            if let Some(b1) = p.bodies[1] {
                v[b1] -= d;
            }
        }
        v
    }

    fn assert_closed(s: &Section) {
        assert!(s.is_closed(), "open chains: {:?}", s.bodies);
        for b in &s.bodies {
            assert!(!b.loops.is_empty());
            for l in &b.loops {
                assert!(l.closed && l.points.len() >= 3);
                assert_eq!(l.points.len(), l.segs.len());
            }
        }
    }

    #[test]
    fn section_of_a_box_is_its_rectangle() {
        let (a, b, c) = (1.0, 2.0, 3.0);
        for level in 0..3 {
            let mut m = boxed(a, b, c);
            for _ in 0..level {
                m.refine();
            }
            // Perpendicular to each axis through an interior point: the rectangle of the other two.
            for (normal, area, off) in [
                ([1.0, 0.0, 0.0], b * c, 0.37 * a),
                ([0.0, 1.0, 0.0], a * c, 0.61 * b),
                ([0.0, 0.0, 1.0], a * b, 0.23 * c),
                ([0.0, 0.0, -1.0], a * b, 0.5 * c),
            ] {
                let p = Plane::new(normal.map(|n: f64| n.abs() * off), normal).unwrap();
                let s = section(&m, &p);
                assert_closed(&s);
                assert_eq!(s.bodies.len(), 1);
                let bs = s.body(0).unwrap();
                assert_eq!(bs.loops.len(), 1);
                assert!(
                    (bs.area(p.normal) - area).abs() < 1e-12,
                    "level {level}, normal {normal:?}: area {} != {area}",
                    bs.area(p.normal)
                );
                // The outline is the rectangle's perimeter; every point lies in the plane.
                let perim: f64 = 2.0
                    * [a, b, c]
                        .iter()
                        .zip(normal)
                        .filter(|(_, n)| *n == 0.0)
                        .map(|(l, _)| l)
                        .sum::<f64>();
                assert!((bs.loops[0].length() - perim).abs() < 1e-12);
                for q in &bs.loops[0].points {
                    assert!(p.distance(*q).abs() < 1e-12);
                }
            }
            // Oblique, tilted by φ about x through the centre, crossing the y faces: a rectangle
            // a × b / cos φ.
            let phi: f64 = 30f64.to_radians();
            let p = Plane::new([a / 2.0, b / 2.0, c / 2.0], [0.0, -phi.sin(), phi.cos()]).unwrap();
            let s = section(&m, &p);
            assert_closed(&s);
            let want = a * b / phi.cos();
            let got = s.body(0).unwrap().area(p.normal);
            assert!((got - want).abs() < 1e-12, "oblique: {got} != {want}");
        }
    }

    #[test]
    fn section_records_face_kinds() {
        // Perpendicular to x: the loop runs along the apical bottom, a lateral side, the basal top
        // and the other lateral side; the segments' lengths per kind are the rectangle's sides.
        let m = boxed(1.0, 2.0, 3.0);
        let p = Plane::new([0.4, 0.0, 0.0], [1.0, 0.0, 0.0]).unwrap();
        let s = section(&m, &p);
        let l = &s.body(0).unwrap().loops[0];
        let runs = l.runs();
        let kinds: Vec<FaceKind> = runs.iter().map(|r| r.0).collect();
        assert_eq!(kinds.len(), 4, "{kinds:?}");
        let len = |pts: &[V3]| -> f64 {
            pts.windows(2)
                .map(|w| {
                    let d = sub(w[1], w[0]);
                    dot(d, d).sqrt()
                })
                .sum()
        };
        for (k, pts) in &runs {
            let want = match k {
                FaceKind::Apical | FaceKind::Basal => 2.0,
                FaceKind::Lateral => 3.0,
            };
            assert!((len(pts) - want).abs() < 1e-12, "{k:?}: {}", len(pts));
        }
        assert_eq!(kinds.iter().filter(|&&k| k == FaceKind::Apical).count(), 1);
        assert_eq!(kinds.iter().filter(|&&k| k == FaceKind::Basal).count(), 1);
        // In (u, w) = (y, z) the loop is counter-clockwise: positive shoelace area.
        let (u, w) = p.basis([0.0, 1.0, 0.0]).unwrap();
        assert!((w[2] - 1.0).abs() < 1e-15);
        let q = l.project(&p, u, w);
        let shoelace: f64 = (0..q.len())
            .map(|i| {
                let (a, b) = (q[i], q[(i + 1) % q.len()]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>()
            / 2.0;
        assert!((shoelace - 6.0).abs() < 1e-12, "{shoelace}");
    }

    #[test]
    fn section_through_vertices_and_faces() {
        // x = a/2 passes exactly through the fan centres of four faces; x = a holds a whole face:
        // both still give one closed rectangle.
        let m = boxed(1.0, 2.0, 3.0);
        for off in [0.5, 1.0] {
            let p = Plane::new([off, 0.0, 0.0], [1.0, 0.0, 0.0]).unwrap();
            let s = section(&m, &p);
            assert!(s.on_plane > 0);
            assert_closed(&s);
            assert!((s.body(0).unwrap().area(p.normal) - 6.0).abs() < 1e-12);
        }
    }

    #[test]
    fn section_missing_the_mesh_is_empty() {
        let m = boxed(1.0, 2.0, 3.0);
        for (pt, n) in [
            ([0.0, 0.0, 3.5], [0.0, 0.0, 1.0]),
            ([-0.1, 0.0, 0.0], [1.0, 0.0, 0.0]),
            ([5.0, 5.0, 5.0], [1.0, 1.0, 1.0]),
        ] {
            let s = section(&m, &Plane::new(pt, n).unwrap());
            assert!(s.bodies.is_empty(), "{:?}", s.bodies);
        }
    }

    #[test]
    fn section_reports_open_chains() {
        // A facet removed from the top face: the plane through it leaves one open chain.
        let mut m = boxed(1.0, 2.0, 3.0);
        let p = Plane::new([0.3, 0.0, 0.0], [1.0, 0.0, 0.0]).unwrap();
        let hole = section(&m, &p).body(0).unwrap().loops[0]
            .segs
            .iter()
            .find(|s| s.kind == FaceKind::Basal)
            .unwrap()
            .facet;
        m.facets.remove(hole);
        let s = section(&m, &p);
        let b = s.body(0).unwrap();
        assert!(!s.is_closed());
        assert!(b.loops.is_empty());
        assert_eq!(b.open.len(), 1);
        assert!(!b.open[0].closed);
        assert_eq!(b.open[0].points.len(), b.open[0].segs.len() + 1);
    }

    #[test]
    fn section_of_a_shell_integrates_to_cell_volumes() {
        // A (1,1) Caspar–Klug shell at level 1, unrelaxed: every cell's cut closes, and the cut
        // areas integrated across the shell give each cell's volume (divergence theorem).
        let shell = crate::shell::caspar_klug(1, 1, 0.9, 0.9).unwrap();
        let mut m = BvmMesh::from_shell(&shell).unwrap();
        m.refine();
        let vol = volumes(&m);
        let n = try_normalize([0.3, -0.5, 0.8]).unwrap();
        let (lo, hi) = (0..m.n_vertices())
            .map(|v| dot(m.pos(v), n))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), d| {
                (a.min(d), b.max(d))
            });
        // The area is piecewise quadratic in the offset: the midpoint rule converges as 1/k².
        let k = 3000;
        let dh = (hi - lo) / k as f64;
        let mut integral = vec![0.0; m.bodies.len()];
        for i in 0..k {
            let p = Plane::new(scale(n, lo + (i as f64 + 0.5) * dh), n).unwrap();
            let s = section(&m, &p);
            assert_closed(&s);
            for b in &s.bodies {
                let a = b.area(n);
                // (> 0 up to rounding in slivers near a cell's extreme vertex)
                assert!(a > -1e-12, "cell {} has area {a}", b.body);
                integral[b.body] += a * dh;
            }
        }
        for (c, (i, v)) in integral.iter().zip(&vol).enumerate() {
            assert!((i - v).abs() < 1e-4 * v, "cell {c}: ∫A dh = {i}, V = {v}");
        }
        // A central cut meets many cells, each in one piece, with lateral segments shared by
        // exactly two neighbours.
        let p = Plane::new([0.0; 3], n).unwrap();
        let s = section(&m, &p);
        assert!(s.bodies.len() >= 6);
        for b in &s.bodies {
            for l in &b.loops {
                for seg in &l.segs {
                    assert_eq!(seg.other.is_some(), seg.kind == FaceKind::Lateral);
                }
            }
        }
    }

    #[test]
    fn clipping_to_a_window() {
        let sq = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
        let c = clip_polygon(&sq, [0.0, -2.0], [2.0, 0.5]);
        let area: f64 = (0..c.len())
            .map(|i| {
                let (a, b) = (c[i], c[(i + 1) % c.len()]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>()
            / 2.0;
        assert!((area - 1.5).abs() < 1e-15, "{area}");
        assert!(clip_polygon(&sq, [2.0, 2.0], [3.0, 3.0]).is_empty());
        let line = [
            [-2.0, 0.0],
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 5.0],
            [0.0, 5.0],
            [0.0, 0.5],
        ];
        let pieces = clip_polyline(&line, [-1.0, -1.0], [1.0, 1.0]);
        let want = vec![
            vec![[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0]],
            vec![[0.0, 1.0], [0.0, 0.5]],
        ];
        assert_eq!(pieces.len(), want.len(), "{pieces:?}");
        for (p, w) in pieces.iter().zip(&want) {
            assert_eq!(p.len(), w.len(), "{pieces:?}");
            for (a, b) in p.iter().zip(w) {
                assert!(
                    (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12,
                    "{pieces:?}"
                );
            }
        }
    }
}
