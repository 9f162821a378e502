//! The one 3-vector and triangle toolkit, and the one atomic file writer: plain functions on
//! `[f64; 3]`, below every model (shell, bvm, render) and above nothing.
//!
//! Every function spells out its arithmetic in a fixed order (e.g. [`dot`] sums x, y, z left to
//! right), so replacing a hand-written expression by a call here changes no bit of a result.
//!
//! - vectors: [`sub`], [`add`], [`scale`], [`cross`], [`dot`], [`norm`], [`normalize`],
//!   [`try_normalize`];
//! - flat coordinate arrays (vertex v at `x[3v..3v+3]`): [`at`], [`acc`];
//! - triangles: [`tri_area_grad`];
//! - files: [`write_atomic`], [`write_atomic_with`] (module [`atomic`]).

pub mod atomic;

pub use atomic::{WriteError, write_atomic, write_atomic_with};

/// A point or vector in 3D.
pub type V3 = [f64; 3];

/// a − b.
#[inline]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// a + b.
#[inline]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// s a (each component multiplied by s).
#[inline]
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// a × b.
#[inline]
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// a · b, summed x + y + z.
#[inline]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// |a| = √(a · a).
#[inline]
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// a / |a| (each component divided by the norm; a zero vector gives NaNs).
#[inline]
pub fn normalize(a: V3) -> V3 {
    let n = norm(a);
    [a[0] / n, a[1] / n, a[2] / n]
}

/// a / |a|, or None when |a| is zero or not finite.
#[inline]
pub fn try_normalize(a: V3) -> Option<V3> {
    let n = norm(a);
    (n.is_finite() && n > 0.0).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

/// Vertex v of a flat coordinate array: `x[3v..3v+3]`.
#[inline]
pub fn at(x: &[f64], v: usize) -> V3 {
    [x[3 * v], x[3 * v + 1], x[3 * v + 2]]
}

/// Add d into vertex v of a flat gradient: `g[3v..3v+3] += d`.
#[inline]
pub fn acc(g: &mut [f64], v: usize, d: V3) {
    g[3 * v] += d[0];
    g[3 * v + 1] += d[1];
    g[3 * v + 2] += d[2];
}

/// Area of triangle (p0, p1, p2) and its gradients with respect to the three points
/// (∇_{p0} A = ½ n̂ × (p2 − p1) and cyclic). A degenerate triangle has zero gradient.
#[inline]
pub fn tri_area_grad(p: [V3; 3]) -> (f64, [V3; 3]) {
    let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
    let nn = dot(n, n).sqrt();
    if nn <= 1e-300 {
        return (0.0, [[0.0; 3]; 3]);
    }
    let u = scale(n, 0.5 / nn);
    (
        0.5 * nn,
        [
            cross(u, sub(p[2], p[1])),
            cross(u, sub(p[0], p[2])),
            cross(u, sub(p[1], p[0])),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_and_norms() {
        let (a, b) = ([1.0, 2.0, 3.0], [-2.0, 0.5, 4.0]);
        assert_eq!(sub(a, b), [3.0, 1.5, -1.0]);
        assert_eq!(add(a, b), [-1.0, 2.5, 7.0]);
        assert_eq!(scale(a, 2.0), [2.0, 4.0, 6.0]);
        assert_eq!(dot(a, b), -2.0 + 1.0 + 12.0);
        let c = cross(a, b);
        assert_eq!(dot(c, a), 0.0);
        assert_eq!(dot(c, b), 0.0);
        assert_eq!(norm([3.0, 4.0, 12.0]), 13.0);
        assert_eq!(normalize([0.0, 0.0, 2.0]), [0.0, 0.0, 1.0]);
        assert_eq!(try_normalize([0.0; 3]), None);
        assert_eq!(try_normalize([0.0, -5.0, 0.0]), Some([0.0, -1.0, 0.0]));
    }

    #[test]
    fn flat_arrays() {
        let mut g = vec![0.0; 6];
        acc(&mut g, 1, [1.0, 2.0, 3.0]);
        acc(&mut g, 1, [1.0, 0.0, 0.0]);
        assert_eq!(at(&g, 1), [2.0, 2.0, 3.0]);
        assert_eq!(at(&g, 0), [0.0; 3]);
    }

    /// The area gradient against central differences; a degenerate triangle has none.
    #[test]
    fn triangle_area_gradient() {
        let p = [[0.1, 0.2, -0.3], [1.3, 0.1, 0.2], [0.4, 1.1, 0.5]];
        let (a, g) = tri_area_grad(p);
        assert!((a - 0.5 * norm(cross(sub(p[1], p[0]), sub(p[2], p[0])))).abs() < 1e-15);
        let h = 1e-6;
        for i in 0..3 {
            for k in 0..3 {
                let (mut q, mut r) = (p, p);
                q[i][k] += h;
                r[i][k] -= h;
                let fd = (tri_area_grad(q).0 - tri_area_grad(r).0) / (2.0 * h);
                assert!((fd - g[i][k]).abs() < 1e-8, "{i} {k}: {fd} vs {}", g[i][k]);
            }
        }
        let flat = [[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert_eq!(tri_area_grad(flat), (0.0, [[0.0; 3]; 3]));
    }
}
