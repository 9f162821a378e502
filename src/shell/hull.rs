//! A small incremental convex hull for points on the unit sphere (all points are extreme), used as
//! the spherical Delaunay triangulation. O(N²) but N ≤ a few 10⁴ here; points are inserted in a
//! shuffled order so the visible regions stay small.

use super::{Result, ShellError};
use crate::geom::{cross, dot, sub};

/// Signed volume (×6) of (a, b, c, p): > 0 when p is above the plane of the ccw triangle abc.
#[inline]
fn orient(a: [f64; 3], b: [f64; 3], c: [f64; 3], p: [f64; 3]) -> f64 {
    dot(cross(sub(b, a), sub(c, a)), sub(p, a))
}

/// Triangles (counter-clockwise seen from outside) of the convex hull of `pts`, which must lie on
/// (or near) a sphere centred at the origin. `order` is the insertion order (a permutation).
pub fn sphere_hull(pts: &[[f64; 3]], order: &[usize]) -> Result<Vec<[usize; 3]>> {
    let n = pts.len();
    if n < 4 || order.len() != n {
        return Err(ShellError::Build(format!(
            "hull needs >= 4 points, got {n}"
        )));
    }
    // Initial tetrahedron from the first points of `order` that are not coplanar.
    let i0 = order[0];
    let i1 = order[1];
    let mut i2 = usize::MAX;
    let mut best = 0.0;
    for &i in &order[2..n.min(64)] {
        let a = cross(sub(pts[i1], pts[i0]), sub(pts[i], pts[i0]));
        let s = dot(a, a);
        if s > best {
            best = s;
            i2 = i;
        }
    }
    let mut i3 = usize::MAX;
    let mut bestv = 0.0;
    for &i in &order[2..n.min(64)] {
        if i == i2 {
            continue;
        }
        let v = orient(pts[i0], pts[i1], pts[i2], pts[i]).abs();
        if v > bestv {
            bestv = v;
            i3 = i;
        }
    }
    if i2 == usize::MAX || i3 == usize::MAX || bestv < 1e-12 {
        return Err(ShellError::Build("points are degenerate (coplanar)".into()));
    }
    let mut faces: Vec<[usize; 3]> = Vec::with_capacity(2 * n);
    let mut alive: Vec<bool> = Vec::with_capacity(2 * n);
    let (a, b, c) = if orient(pts[i0], pts[i1], pts[i2], pts[i3]) < 0.0 {
        (i0, i1, i2)
    } else {
        (i0, i2, i1)
    };
    // abc now has i3 below it.
    for f in [[a, b, c], [a, c, i3], [c, b, i3], [b, a, i3]] {
        faces.push(f);
        alive.push(true);
    }
    let eps = 1e-13;
    let mut visible = Vec::new();
    let mut horizon = std::collections::HashMap::new();
    for &p in order {
        if p == i0 || p == i1 || p == i2 || p == i3 {
            continue;
        }
        visible.clear();
        for (fi, f) in faces.iter().enumerate() {
            if alive[fi] && orient(pts[f[0]], pts[f[1]], pts[f[2]], pts[p]) > eps {
                visible.push(fi);
            }
        }
        if visible.is_empty() {
            return Err(ShellError::Build(format!(
                "point {p} is inside the hull (duplicate or not on the sphere)"
            )));
        }
        horizon.clear();
        for &fi in &visible {
            alive[fi] = false;
            let f = faces[fi];
            for e in 0..3 {
                let (u, v) = (f[e], f[(e + 1) % 3]);
                if horizon.remove(&(v, u)).is_none() {
                    horizon.insert((u, v), ());
                }
            }
        }
        let mut new_edges: Vec<(usize, usize)> = horizon.keys().copied().collect();
        // HashMap order is random per process: sort so the triangulation is reproducible.
        new_edges.sort_unstable();
        for (u, v) in new_edges {
            faces.push([u, v, p]);
            alive.push(true);
        }
    }
    let out: Vec<[usize; 3]> = faces
        .iter()
        .zip(&alive)
        .filter(|(_, a)| **a)
        .map(|(f, _)| *f)
        .collect();
    if out.len() != 2 * n - 4 {
        return Err(ShellError::Build(format!(
            "hull has {} triangles, expected 2N-4 = {} (points not in convex position)",
            out.len(),
            2 * n - 4
        )));
    }
    Ok(out)
}
