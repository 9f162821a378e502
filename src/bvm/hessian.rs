//! Sparse Hessian of the BVM Lagrangian L = w E − Σ_b λ_b V_b, for the Newton minimiser.
//!
//! Stored as 3×3 blocks over vertex pairs that share a facet (or, with bending, a bending star),
//! both (u, w) and (w, u), so products and entries are plain look-ups. Terms:
//!
//! - triangle area: A = ½ √Q, Q = |a|²|b|² − (a·b)² with a = p1 − p0, b = p2 − p0, so
//!   ∇²A = ∇²Q / (4√Q) − ∇Q ∇Qᵀ / (8 Q^{3/2}), mapped from (a, b) to (p0, p1, p2): a 9×9 block;
//! - signed volume ⅙ p0·(p1 × p2) of each facet's tetrahedron with the origin: its second
//!   derivative ∂²/∂p_a∂p_b is ⅙ ε p_c (Levi-Civita contracted with the third point), zero on the
//!   diagonal; weighted by the pressures λ (with the facet's sign for each of its bodies);
//! - basal line tension: τ (I − û ûᵀ) / ℓ on the edge's two vertices;
//! - interfacial bending: by central finite differences of its analytic gradient, star by star
//!   (a star's energy depends on its own vertices only; timings in docs/performance.md). An
//!   analytic Hessian of H² A would be a long formula; the
//!   differences are accurate to about 1e-10 relative, which Newton does not notice.

use super::energy::{Evaluator, Term};
use super::mesh::{BvmMesh, Ties};
use crate::geom::{at, dot, norm, sub};

type M3 = [[f64; 3]; 3];

#[inline]
fn outer(a: [f64; 3], b: [f64; 3]) -> M3 {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = a[i] * b[j];
        }
    }
    m
}
#[inline]
fn madd(a: M3, b: M3) -> M3 {
    let mut m = a;
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] += b[i][j];
        }
    }
    m
}
#[inline]
fn mscale(a: M3, s: f64) -> M3 {
    let mut m = a;
    m.iter_mut().flatten().for_each(|v| *v *= s);
    m
}
#[inline]
fn transpose(a: M3) -> M3 {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = a[j][i];
        }
    }
    m
}
const I3: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Hessian of one triangle's area, as 3×3 blocks `h[i][j]` = ∂²A/∂p_i∂p_j (zero if degenerate).
pub fn tri_area_hessian(p: [[f64; 3]; 3]) -> [[M3; 3]; 3] {
    let a = sub(p[1], p[0]);
    let b = sub(p[2], p[0]);
    let (aa, bb, ab) = (dot(a, a), dot(b, b), dot(a, b));
    let q = aa * bb - ab * ab;
    let mut out = [[[[0.0; 3]; 3]; 3]; 3];
    if !(q > 1e-300) {
        return out;
    }
    let s = q.sqrt();
    let ga = [0, 1, 2].map(|i| 2.0 * bb * a[i] - 2.0 * ab * b[i]);
    let gb = [0, 1, 2].map(|i| 2.0 * aa * b[i] - 2.0 * ab * a[i]);
    let mut qaa = mscale(I3, 2.0 * bb);
    let mut qbb = mscale(I3, 2.0 * aa);
    let mut qab = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            qaa[i][j] -= 2.0 * b[i] * b[j];
            qbb[i][j] -= 2.0 * a[i] * a[j];
            qab[i][j] = 4.0 * a[i] * b[j] - 2.0 * b[i] * a[j] - if i == j { 2.0 * ab } else { 0.0 };
        }
    }
    let c1 = 0.25 / s;
    let c2 = -0.125 / (q * s);
    let haa = madd(mscale(qaa, c1), mscale(outer(ga, ga), c2));
    let hbb = madd(mscale(qbb, c1), mscale(outer(gb, gb), c2));
    let hab = madd(mscale(qab, c1), mscale(outer(ga, gb), c2));
    let hba = transpose(hab);
    out[1][1] = haa;
    out[2][2] = hbb;
    out[1][2] = hab;
    out[2][1] = hba;
    let h01 = mscale(madd(haa, hba), -1.0);
    let h02 = mscale(madd(hab, hbb), -1.0);
    out[0][1] = h01;
    out[1][0] = transpose(h01);
    out[0][2] = h02;
    out[2][0] = transpose(h02);
    out[0][0] = madd(madd(haa, hab), madd(hba, hbb));
    out
}

/// M(v)[i][j] = ε_ijk v_k.
#[inline]
fn eps(v: [f64; 3]) -> M3 {
    [[0.0, v[2], -v[1]], [-v[2], 0.0, v[0]], [v[1], -v[0], 0.0]]
}

/// Sparse symmetric Hessian in 3×3 vertex-pair blocks.
#[derive(Debug, Clone)]
pub struct Hessian {
    nv: usize,
    /// CSR over vertices: sorted neighbours (including the vertex itself).
    pub(crate) nbr_off: Vec<usize>,
    pub(crate) nbr: Vec<usize>,
    /// Block (u, nbr[k]) row-major: `blocks[k][3a + b]` = ∂²/∂x_{u,a}∂x_{w,b}.
    pub(crate) blocks: Vec<[f64; 9]>,
    /// Each bending star's vertices (CSR, sorted): the rows and columns of its Hessian block.
    star_off: Vec<usize>,
    star_verts: Vec<usize>,
    /// Tied vertices (flat polygons): every block is folded onto their masters, H_red = Tᵀ H T,
    /// so a tied vertex's own row and column stay zero.
    ties: Ties,
}

impl Hessian {
    /// Pattern for `mesh` (facet pairs; bending-star pairs if κ > 0).
    pub fn new(mesh: &BvmMesh, ev: &Evaluator) -> Self {
        let nv = mesh.n_vertices();
        let ties = ev.ties().clone();
        let mut adj: Vec<Vec<usize>> = (0..nv).map(|v| vec![v]).collect();
        let couple = |adj: &mut Vec<Vec<usize>>, a: usize, b: usize| {
            for (ma, _) in ties.expand(a) {
                adj[ma].extend(ties.expand(b).map(|(mb, _)| mb));
            }
        };
        for f in &mesh.facets {
            for &a in &f.v {
                for &b in &f.v {
                    couple(&mut adj, a, b);
                }
            }
        }
        for &([a, b], _) in &mesh.junctions {
            couple(&mut adj, a, b);
            couple(&mut adj, b, a);
        }
        let mut star_off = vec![0];
        let mut star_verts = Vec::new();
        if ev.has_bending() {
            for i in 0..ev.n_bending_vertices() {
                let s = star_vertices(mesh, ev, i);
                for &a in &s {
                    for &b in &s {
                        couple(&mut adj, a, b);
                    }
                }
                star_verts.extend_from_slice(&s);
                star_off.push(star_verts.len());
            }
        }
        let mut nbr_off = vec![0];
        let mut nbr = Vec::new();
        for a in adj.iter_mut() {
            a.sort_unstable();
            a.dedup();
            nbr.extend_from_slice(a);
            nbr_off.push(nbr.len());
        }
        let nnz = nbr.len();
        Self {
            nv,
            nbr_off,
            nbr,
            blocks: vec![[0.0; 9]; nnz],
            star_off,
            star_verts,
            ties,
        }
    }

    /// Number of bending stars whose blocks the Hessian holds (0 without bending).
    pub fn n_bending_stars(&self) -> usize {
        self.star_off.len() - 1
    }

    #[inline]
    pub(crate) fn slot(&self, u: usize, w: usize) -> usize {
        let r = &self.nbr[self.nbr_off[u]..self.nbr_off[u + 1]];
        self.nbr_off[u] + r.binary_search(&w).expect("pair in the Hessian pattern")
    }

    /// Add block m at (u, w), folded onto the masters of tied vertices.
    #[inline]
    fn add(&mut self, u: usize, w: usize, m: M3) {
        if self.ties.is_tied(u) || self.ties.is_tied(w) {
            let ties = std::mem::take(&mut self.ties);
            for (mu, au) in ties.expand(u) {
                for (mw, aw) in ties.expand(w) {
                    self.add_block(mu, mw, mscale(m, au * aw));
                }
            }
            self.ties = ties;
            return;
        }
        self.add_block(u, w, m);
    }

    #[inline]
    fn add_block(&mut self, u: usize, w: usize, m: M3) {
        let k = self.slot(u, w);
        let b = &mut self.blocks[k];
        for i in 0..3 {
            for j in 0..3 {
                b[3 * i + j] += m[i][j];
            }
        }
    }

    /// H = w ∇²E − Σ_b λ_b ∇²V_b at x (`lambda` one per body; a shorter slice means zeros), with
    /// respect to the free vertices (tied ones placed from x's masters and folded).
    pub fn assemble(&mut self, mesh: &BvmMesh, ev: &Evaluator, x: &[f64], w: f64, lambda: &[f64]) {
        self.blocks.iter_mut().for_each(|b| *b = [0.0; 9]);
        let xt = ev.tied(x);
        let x: &[f64] = &xt;
        // The energy's terms, each its own block (`Term`); the facet pass also adds the volume
        // constraints' −λ ∇²V, facet by facet as before, so every block sums in the same order.
        for term in ev.terms(mesh) {
            match term {
                Term::Tension => self.add_tension_and_pressures(mesh, x, w, lambda),
                Term::LineTension => self.add_line_tension(mesh, x, w),
                Term::InterfacialBending => {
                    if w != 0.0 && self.n_bending_stars() > 0 {
                        self.add_bending_fd(mesh, ev, x, w);
                    }
                }
            }
        }
    }

    /// w Γ_f ∇²A_f (eq:continuum_bubbly_vertex_energy) and −Σ_b λ_b ∇²V_b, facet by facet.
    fn add_tension_and_pressures(&mut self, mesh: &BvmMesh, x: &[f64], w: f64, lambda: &[f64]) {
        for (fi, f) in mesh.facets.iter().enumerate() {
            let p = [at(x, f.v[0]), at(x, f.v[1]), at(x, f.v[2])];
            let t = w * mesh.polygons[f.poly].tension;
            if t != 0.0 {
                let h = tri_area_hessian(p);
                for i in 0..3 {
                    for j in 0..3 {
                        self.add(f.v[i], f.v[j], mscale(h[i][j], t));
                    }
                }
            }
            let mut c = 0.0;
            for (side, b) in mesh.facet_bodies(fi).into_iter().enumerate() {
                if let Some(b) = b {
                    let l = lambda.get(b).copied().unwrap_or(0.0);
                    c += if side == 0 { -l } else { l };
                }
            }
            if c != 0.0 {
                for (a, bq, cq) in [(0, 1, 2), (1, 2, 0), (2, 0, 1)] {
                    let m = mscale(eps(p[cq]), c / 6.0);
                    self.add(f.v[a], f.v[bq], m);
                    self.add(f.v[bq], f.v[a], transpose(m));
                }
            }
        }
    }

    /// w τ (I − û ûᵀ) / ℓ on each basal junction edge (eq:line_tension_energy).
    fn add_line_tension(&mut self, mesh: &BvmMesh, x: &[f64], w: f64) {
        let tau = w * mesh.line_tension;
        if tau == 0.0 {
            return;
        }
        for &([a, b], basal) in &mesh.junctions {
            if !basal {
                continue;
            }
            let d = sub(at(x, b), at(x, a));
            let l = norm(d);
            if l <= 1e-300 {
                continue;
            }
            let u = [d[0] / l, d[1] / l, d[2] / l];
            let m = mscale(madd(I3, mscale(outer(u, u), -1.0)), tau / l);
            self.add(a, a, m);
            self.add(b, b, m);
            self.add(a, b, mscale(m, -1.0));
            self.add(b, a, mscale(m, -1.0));
        }
    }

    /// Each star's block by central differences of that star's own gradient (the one kernel
    /// `Evaluator::star_bending`), perturbing one of its vertices at a time: a star's energy
    /// depends on its vertices only, so its m vertices cost 6m star evaluations, where
    /// whole-mesh gradients cost the mesh's every star per perturbation.
    fn add_bending_fd(&mut self, mesh: &BvmMesh, ev: &Evaluator, x: &[f64], w: f64) {
        let mut xp = x.to_vec();
        let scale = mesh.mean_edge(x).max(1e-300);
        let h = 1e-5 * scale;
        let c = w / (2.0 * h);
        let (mut gp, mut gm, mut block) = (Vec::new(), Vec::new(), Vec::new());
        let (star_off, star_verts) = (
            std::mem::take(&mut self.star_off),
            std::mem::take(&mut self.star_verts),
        );
        for i in 0..star_off.len() - 1 {
            let sv = &star_verts[star_off[i]..star_off[i + 1]];
            let m = sv.len();
            let local = |v: usize| sv.binary_search(&v).expect("star vertex");
            // block[(3r + b) * 3m + 3j + a] = ∂g_{r,b} / ∂x_{j,a}.
            block.clear();
            block.resize(9 * m * m, 0.0);
            for (j, &u) in sv.iter().enumerate() {
                for a in 0..3 {
                    for (sign, g) in [(1.0, &mut gp), (-1.0, &mut gm)] {
                        g.clear();
                        g.resize(3 * m, 0.0);
                        xp[3 * u + a] = x[3 * u + a] + sign * h;
                        ev.star_bending(mesh, &xp, i, |v, d| {
                            let r = local(v);
                            for b in 0..3 {
                                g[3 * r + b] += d[b];
                            }
                        });
                    }
                    xp[3 * u + a] = x[3 * u + a];
                    for rb in 0..3 * m {
                        block[rb * 3 * m + 3 * j + a] = c * (gp[rb] - gm[rb]);
                    }
                }
            }
            for r in 0..m {
                for j in 0..m {
                    let mut mb = [[0.0; 3]; 3];
                    for (b, row) in mb.iter_mut().enumerate() {
                        for (a, e) in row.iter_mut().enumerate() {
                            *e = block[(3 * r + b) * 3 * m + 3 * j + a];
                        }
                    }
                    self.add(sv[r], sv[j], mb);
                }
            }
        }
        self.star_off = star_off;
        self.star_verts = star_verts;
    }

    /// out = H v.
    pub fn mul(&self, v: &[f64], out: &mut [f64]) {
        for u in 0..self.nv {
            let mut s = [0.0; 3];
            for k in self.nbr_off[u]..self.nbr_off[u + 1] {
                let w = self.nbr[k];
                let b = &self.blocks[k];
                for i in 0..3 {
                    s[i] += b[3 * i] * v[3 * w]
                        + b[3 * i + 1] * v[3 * w + 1]
                        + b[3 * i + 2] * v[3 * w + 2];
                }
            }
            out[3 * u..3 * u + 3].copy_from_slice(&s);
        }
    }

    /// Entry (i, j) of the scalar matrix (0 outside the pattern).
    pub fn entry(&self, i: usize, j: usize) -> f64 {
        let (u, w) = (i / 3, j / 3);
        let r = &self.nbr[self.nbr_off[u]..self.nbr_off[u + 1]];
        match r.binary_search(&w) {
            Ok(k) => self.blocks[self.nbr_off[u] + k][3 * (i % 3) + j % 3],
            Err(_) => 0.0,
        }
    }
}

/// The vertices of bending star i (the centre and its ring), sorted.
fn star_vertices(mesh: &BvmMesh, ev: &Evaluator, i: usize) -> Vec<usize> {
    let (_, star) = ev.bending_star(i);
    let mut s: Vec<usize> = star.iter().flat_map(|&f| mesh.facets[f].v).collect();
    s.sort_unstable();
    s.dedup();
    s
}
