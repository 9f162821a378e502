//! The allowed displacements of one point: normal motion (Surface Evolver's `hessian_normal`)
//! restricts a point inside an interface to its normal line, a junction point to the plane
//! perpendicular to its junction. The driver projects gradients and the Jacobian with P = B Bᵀ;
//! a second-order problem solves its KKT system in the bases' coordinates.

use super::V3;
use serde::{Deserialize, Serialize};

/// The first `dim` columns of `cols`, orthonormal, span the allowed displacements.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Basis {
    pub dim: u8,
    pub cols: [V3; 3],
}

impl Basis {
    pub const FREE: Basis = Basis {
        dim: 3,
        cols: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };

    /// No motion at all (a point whose position follows others).
    pub const FIXED: Basis = Basis {
        dim: 0,
        cols: [[0.0; 3]; 3],
    };

    /// P v = B Bᵀ v: the part of v in the allowed space.
    pub fn project(&self, v: V3) -> V3 {
        if self.dim == 3 {
            return v;
        }
        let mut out = [0.0; 3];
        for col in &self.cols[..self.dim as usize] {
            let c = col[0] * v[0] + col[1] * v[1] + col[2] * v[2];
            for k in 0..3 {
                out[k] += c * col[k];
            }
        }
        out
    }

    /// Motion along the unit vector n only.
    pub fn line(n: V3) -> Basis {
        Basis {
            dim: 1,
            cols: [n, [0.0; 3], [0.0; 3]],
        }
    }

    /// Motion in the plane perpendicular to the unit vector t.
    pub fn plane_normal_to(t: V3) -> Basis {
        // The axis least aligned with t, made perpendicular to it.
        let k = (0..3)
            .min_by(|&a, &b| t[a].abs().total_cmp(&t[b].abs()))
            .unwrap();
        let mut u = [0.0; 3];
        u[k] = 1.0;
        let c = t[k];
        for a in 0..3 {
            u[a] -= c * t[a];
        }
        let l = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        u.iter_mut().for_each(|x| *x /= l);
        let w = [
            t[1] * u[2] - t[2] * u[1],
            t[2] * u[0] - t[0] * u[2],
            t[0] * u[1] - t[1] * u[0],
        ];
        Basis {
            dim: 2,
            cols: [u, w, [0.0; 3]],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dot(a: V3, b: V3) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    #[test]
    fn projections_are_idempotent_and_orthogonal() {
        let t = {
            let v = [0.3, -0.8, 0.52];
            let l = dot(v, v).sqrt();
            [v[0] / l, v[1] / l, v[2] / l]
        };
        let v = [1.0, 2.0, -0.5];
        for b in [Basis::line(t), Basis::plane_normal_to(t), Basis::FREE] {
            let p = b.project(v);
            let pp = b.project(p);
            for k in 0..3 {
                assert!((p[k] - pp[k]).abs() < 1e-14);
            }
            // The rejected part is orthogonal to the allowed space.
            let r = [v[0] - p[0], v[1] - p[1], v[2] - p[2]];
            for col in &b.cols[..b.dim as usize] {
                assert!(dot(r, *col).abs() < 1e-14);
            }
        }
        let plane = Basis::plane_normal_to(t);
        assert!(dot(plane.project(v), t).abs() < 1e-14);
    }
}
