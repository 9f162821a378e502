//! The vertex-model energy of the paper's `eq:continuum_bubbly_vertex_energy` with flat polygons
//! (the classical VM): E = Σ_c Γ_a A_a + Γ_b A_b + Σ_lateral Γ_l A_l (each lateral face once: the ½
//! of both cells) and cell volumes, with analytic gradients. Every polygon is triangulated around the
//! mean of its corners (the classical VM); the mean is a function of the corners, so its gradient is
//! spread back onto them.

use super::mesh::Shell;

// The vector helpers are re-exported for `shell::t1`, which still imports them from here.
pub use crate::geom::{V3, add, cross, dot, norm, scale, sub};
use crate::geom::{acc, at};

/// Largest polygon handled without allocation.
const MAXK: usize = 32;

/// Area of the polygon `verts` (triangulated around its corner mean); if `grad` is given, adds
/// w·∂A/∂x to it.
pub fn face_area(x: &[f64], verts: &[usize], w: f64, grad: Option<&mut [f64]>) -> f64 {
    let k = verts.len();
    debug_assert!(k <= MAXK);
    let mut p = [[0.0; 3]; MAXK];
    let mut m = [0.0; 3];
    for (i, &v) in verts.iter().enumerate() {
        p[i] = at(x, v);
        m = add(m, p[i]);
    }
    m = scale(m, 1.0 / k as f64);
    let mut area = 0.0;
    match grad {
        None => {
            for i in 0..k {
                area += 0.5 * norm(cross(sub(p[i], m), sub(p[(i + 1) % k], m)));
            }
        }
        Some(g) => {
            let mut gm = [0.0; 3];
            for i in 0..k {
                let i1 = (i + 1) % k;
                let n = cross(sub(p[i], m), sub(p[i1], m));
                let nn = norm(n);
                area += 0.5 * nn;
                if nn <= 1e-300 {
                    continue; // Degenerate triangle: its area gradient is not defined; contributes 0.
                }
                let u = scale(n, 0.5 * w / nn);
                // Triangle (m, p_i, p_i1): ∂A/∂m = ½ n̂ × (p_i1 − p_i), ∂A/∂p_i = ½ n̂ × (m − p_i1),
                // ∂A/∂p_i1 = ½ n̂ × (p_i − m).
                gm = add(gm, cross(u, sub(p[i1], p[i])));
                let gi = cross(u, sub(m, p[i1]));
                let gi1 = cross(u, sub(p[i], m));
                acc(g, verts[i], gi);
                acc(g, verts[i1], gi1);
            }
            let gm = scale(gm, 1.0 / k as f64);
            for &v in verts {
                acc(g, v, gm);
            }
        }
    }
    area
}

/// Total energy at positions x.
pub fn energy(shell: &Shell, x: &[f64]) -> f64 {
    energy_impl(shell, x, None)
}

/// Total energy at x; writes its gradient into `grad` (overwritten).
pub fn energy_grad(shell: &Shell, x: &[f64], grad: &mut [f64]) -> f64 {
    grad.iter_mut().for_each(|g| *g = 0.0);
    energy_impl(shell, x, Some(grad))
}

fn energy_impl(shell: &Shell, x: &[f64], mut grad: Option<&mut [f64]>) -> f64 {
    let mut e = 0.0;
    let mut buf = [0usize; MAXK];
    for (c, poly) in shell.cells.iter().enumerate() {
        let k = poly.len();
        for (i, &j) in poly.iter().enumerate() {
            buf[i] = shell.apical(j);
        }
        e += shell.gamma_a[c] * face_area(x, &buf[..k], shell.gamma_a[c], grad.as_deref_mut());
        for (i, &j) in poly.iter().enumerate() {
            buf[i] = shell.basal(j);
        }
        e += shell.gamma_b[c] * face_area(x, &buf[..k], shell.gamma_b[c], grad.as_deref_mut());
    }
    for l in &shell.laterals {
        let q = shell.lateral_quad(l.corners[0], l.corners[1]);
        e += shell.gamma_l * face_area(x, &q, shell.gamma_l, grad.as_deref_mut());
    }
    e
}

/// Volume of one outward-oriented local face `idx` (into the local positions `p`) with reference
/// point r; adds ∂V/∂p to `g` when given.
fn face_volume(p: &[V3], idx: &[usize], r: V3, g: Option<&mut [V3]>) -> f64 {
    let k = idx.len();
    let mut m = [0.0; 3];
    for &i in idx {
        m = add(m, p[i]);
    }
    m = scale(m, 1.0 / k as f64);
    let a = sub(m, r);
    let mut vol = 0.0;
    match g {
        None => {
            for i in 0..k {
                vol += dot(a, cross(sub(p[idx[i]], r), sub(p[idx[(i + 1) % k]], r)));
            }
        }
        Some(g) => {
            let mut gm = [0.0; 3];
            for i in 0..k {
                let (vi, vi1) = (idx[i], idx[(i + 1) % k]);
                let b = sub(p[vi], r);
                let c = sub(p[vi1], r);
                let bc = cross(b, c);
                vol += dot(a, bc);
                gm = add(gm, bc);
                g[vi] = add(g[vi], scale(cross(c, a), 1.0 / 6.0));
                g[vi1] = add(g[vi1], scale(cross(a, b), 1.0 / 6.0));
            }
            let gm = scale(gm, 1.0 / (6.0 * k as f64));
            for &i in idx {
                g[i] = add(g[i], gm);
            }
        }
    }
    vol / 6.0
}

/// Volume of cell c from its local positions (apical corners 0..k, basal k..2k); gradient into `g`
/// (local slots, overwritten) when given. The reference point is the first apical corner: a closed
/// surface's volume does not depend on it, and it keeps the triple products small.
fn cell_volume_local(p: &[V3], k: usize, mut g: Option<&mut [V3]>) -> f64 {
    if let Some(g) = g.as_deref_mut() {
        g.iter_mut().for_each(|v| *v = [0.0; 3]);
    }
    let r = p[0];
    let mut idx = [0usize; MAXK];
    let mut v = 0.0;
    for i in 0..k {
        idx[i] = k - 1 - i; // apical, reversed (outward = into the lumen)
    }
    v += face_volume(p, &idx[..k], r, g.as_deref_mut());
    for i in 0..k {
        idx[i] = k + i;
    }
    v += face_volume(p, &idx[..k], r, g.as_deref_mut());
    for i in 0..k {
        let i1 = (i + 1) % k;
        let q = [i, i1, k + i1, k + i];
        v += face_volume(p, &q, r, g.as_deref_mut());
    }
    v
}

fn gather(shell: &Shell, x: &[f64], c: usize, p: &mut [V3; 2 * MAXK]) -> usize {
    let poly = &shell.cells[c];
    let k = poly.len();
    for (i, &j) in poly.iter().enumerate() {
        p[i] = at(x, shell.apical(j));
        p[k + i] = at(x, shell.basal(j));
    }
    k
}

/// Volume of every cell at the shell's own positions.
pub fn volumes(shell: &Shell) -> Vec<f64> {
    volumes_at(shell, &shell.x)
}

/// Volume of every cell at positions x.
pub fn volumes_at(shell: &Shell, x: &[f64]) -> Vec<f64> {
    let mut p = [[0.0; 3]; 2 * MAXK];
    (0..shell.n_cells())
        .map(|c| {
            let k = gather(shell, x, c, &mut p);
            cell_volume_local(&p[..2 * k], k, None)
        })
        .collect()
}

/// Sparse Jacobian of the cell volumes: row c holds ∂V_c/∂(vertex) for the cell's 2k vertices.
#[derive(Debug, Clone, PartialEq)]
pub struct VolumeJacobian {
    /// Row c spans `offset[c]..offset[c+1]`.
    pub offset: Vec<usize>,
    /// Global vertex of each entry.
    pub vert: Vec<usize>,
    /// ∂V_c/∂x_vertex.
    pub val: Vec<V3>,
}

impl VolumeJacobian {
    pub fn new(shell: &Shell) -> Self {
        let mut offset = vec![0];
        let mut vert = Vec::new();
        for poly in &shell.cells {
            for &j in poly {
                vert.push(shell.apical(j));
            }
            for &j in poly {
                vert.push(shell.basal(j));
            }
            offset.push(vert.len());
        }
        let n = vert.len();
        Self {
            offset,
            vert,
            val: vec![[0.0; 3]; n],
        }
    }

    /// (J d)_c = ∂V_c/∂x · d.
    pub fn apply(&self, d: &[f64], out: &mut [f64]) {
        for c in 0..self.offset.len() - 1 {
            let mut s = 0.0;
            for e in self.offset[c]..self.offset[c + 1] {
                s += dot(self.val[e], at(d, self.vert[e]));
            }
            out[c] = s;
        }
    }

    /// out += s · Jᵀ μ.
    pub fn apply_t_add(&self, mu: &[f64], s: f64, out: &mut [f64]) {
        for c in 0..self.offset.len() - 1 {
            let w = s * mu[c];
            for e in self.offset[c]..self.offset[c + 1] {
                let v = self.vert[e];
                for a in 0..3 {
                    out[3 * v + a] += w * self.val[e][a];
                }
            }
        }
    }
}

/// Volumes at x, and their Jacobian written into `jac` (built by [`VolumeJacobian::new`]).
pub fn volumes_jacobian(shell: &Shell, x: &[f64], jac: &mut VolumeJacobian, vols: &mut [f64]) {
    let mut p = [[0.0; 3]; 2 * MAXK];
    for c in 0..shell.n_cells() {
        let k = gather(shell, x, c, &mut p);
        let (o0, o1) = (jac.offset[c], jac.offset[c + 1]);
        vols[c] = cell_volume_local(&p[..2 * k], k, Some(&mut jac.val[o0..o1]));
    }
}
