//! BVM energy and body volumes with analytic gradients.
//!
//! E = Σ_facets Γ_f A_f + τ Σ_basal junction edges ℓ_e + κ_if/2 Σ_v H_v² A_v.
//!
//! - Surface term: a lateral facet carries Γ_l once (the ½ Γ_l of each of its two cells,
//!   eq:continuum_bubbly_vertex_energy); apical and basal facets carry their cell's Γ_a, Γ_b.
//! - Line tension: τ per basal junction edge, each edge once (Surface Evolver's edge tension). The
//!   per-cell reading E_line = τ Σ_c P_b,c (eq:line_tension_energy summed over cells) counts every
//!   edge twice, i.e. it is this term with 2τ.
//! - Interfacial bending (eq:interfacial_bending_energy), at every vertex v inside an interface
//!   polygon (not on a junction, where the interface has a kink and H is not defined). With the star
//!   of v (its triangles, all in one polygon): F_v = ∇_v A_star, the area gradient, which is the
//!   cotangent Laplacian ½ Σ_j (cot α_j + cot β_j)(x_v − x_j); N_v = ∇_v V_star (the volume gradient,
//!   ⅓ Σ_t A_t n_t, the area-weighted normal); A_v = A_star / 3. Then
//!   E_v = κ_if/2 H_v² A_v, with H_v the total mean curvature c1 + c2 (a sphere of radius R gives
//!   2/R) by one of two schemes ([`BendingScheme`]): `star_perp`, H_v = (F_v·N_v) / (N_v·N_v),
//!   only the normal component of F; or `star`, H_v = |F_v| / A_v, the whole of it. On a smooth,
//!   evenly triangulated surface F_v ≈ H n A_v and N_v ≈ n A_v, so both give H. They differ in
//!   what a zigzag costs: with `star_perp` a star whose F is tangential has no energy, and the
//!   normal solves of the averaged rounds find such stars (docs/shells.md, "Two bending schemes").
//!   Surface Evolver's mean curvature is half of H, so its `star_perp_sq_mean_curvature` and
//!   `star_sq_mean_curvature` energies h² A_v equal these with modulus 2κ_if. A flat star has
//!   F = 0 in both, however irregular its triangles.
//!
//! Volumes by the divergence theorem: V_b = Σ_f ±⅙ x0·(x1 × x2), + for facets oriented outward for
//! b. Every body is closed (cells, and the lumen bounded by the apical faces), so this does not
//! depend on the origin.

use super::mesh::{BendingScheme, Body, BodyKind, BvmError, BvmMesh, FaceKind, Result, Ties};
use std::borrow::Cow;

// `V3` and `tri_area_grad` are re-exported for `bvm::{minimise, regularise, collapse}`, which
// still import them from here.
pub use crate::geom::{V3, tri_area_grad};
use crate::geom::{acc, add, at, cross, dot, norm, scale, sub};

/// The terms of the BVM energy, in the order they are evaluated. Each has its energy and gradient
/// in [`Evaluator`] (one function per term) and its Hessian block in [`super::hessian`]; a mesh
/// evaluates only the terms it carries ([`Evaluator::terms`]). The volume constraints (cells and
/// the lumen) are not energy terms: their multipliers are the pressures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Term {
    /// Σ_f Γ_f A_f: apical, basal and lateral tensions (eq:continuum_bubbly_vertex_energy).
    Tension,
    /// τ Σ ℓ over basal junction edges, each once (eq:line_tension_energy; see the module docs).
    LineTension,
    /// κ_if/2 Σ_v H_v² A_v inside curved interfaces (eq:interfacial_bending_energy).
    InterfacialBending,
}

impl Term {
    pub const ALL: [Term; 3] = [Term::Tension, Term::LineTension, Term::InterfacialBending];

    /// The paper's equation label.
    pub fn equation(self) -> &'static str {
        match self {
            Term::Tension => "eq:continuum_bubbly_vertex_energy",
            Term::LineTension => "eq:line_tension_energy",
            Term::InterfacialBending => "eq:interfacial_bending_energy",
        }
    }
}

/// Energy terms separately.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct EnergyParts {
    pub surface: f64,
    pub line: f64,
    pub bending: f64,
}

impl EnergyParts {
    pub fn total(&self) -> f64 {
        self.surface + self.line + self.bending
    }

    /// The value of one term.
    pub fn get(&self, term: Term) -> f64 {
        match term {
            Term::Tension => self.surface,
            Term::LineTension => self.line,
            Term::InterfacialBending => self.bending,
        }
    }

    fn slot(&mut self, term: Term) -> &mut f64 {
        match term {
            Term::Tension => &mut self.surface,
            Term::LineTension => &mut self.line,
            Term::InterfacialBending => &mut self.bending,
        }
    }
}

/// Precomputed topology for fast evaluation: vertex stars for bending and the volume Jacobian's
/// sparsity. Build once per mesh topology (again after refinement or adding a lumen).
#[derive(Debug, Clone)]
pub struct Evaluator {
    /// Bending vertices, each one's κ_if, and, CSR, the facets of each one's star.
    bend_verts: Vec<usize>,
    bend_kappa: Vec<f64>,
    /// Some bending vertex has κ_if ≠ 0 (fixed per topology: not rescanned per evaluation).
    bending: bool,
    /// The mesh's discretisation of H.
    scheme: BendingScheme,
    star_off: Vec<usize>,
    star_facets: Vec<usize>,
    /// Volume Jacobian: for body b, entries `jac_off[b]..jac_off[b+1]` name vertices `jac_vert`.
    pub jac_off: Vec<usize>,
    pub jac_vert: Vec<usize>,
    /// For facet f and its side s (0: outward-for body, 1: inward-for), the Jacobian entries of its
    /// three vertices (usize::MAX when the side has no body).
    facet_slots: Vec<[[usize; 3]; 2]>,
    /// The flat polygons' tied vertices, and the Jacobian folds (from entry, to entry, weight)
    /// that move a tied vertex's volume gradient onto its masters.
    ties: Ties,
    jac_fold: Vec<(usize, usize, f64)>,
}

impl Evaluator {
    pub fn new(mesh: &BvmMesh) -> Self {
        let (off, list) = mesh.vertex_facets();
        let mut bend_verts = Vec::new();
        let mut bend_kappa = Vec::new();
        let mut star_off = vec![0];
        let mut star_facets = Vec::new();
        // Without any bending, every interior vertex stays listed (κ = 0 costs nothing), as before
        // per-polygon κ existed; with some, only the vertices of polygons that bend.
        let any_bending = mesh.has_bending();
        for v in 0..mesh.n_vertices() {
            if let Some(p) = mesh.interior_of[v] {
                let star = &list[off[v]..off[v + 1]];
                // A vertex inside a polygon has all its facets in that polygon by construction.
                debug_assert!(star.iter().all(|&f| mesh.facets[f].poly == p));
                let k = mesh.kappa_of(p);
                if star.len() >= 3 && (k != 0.0 || !any_bending) && !mesh.polygons[p].flat {
                    bend_verts.push(v);
                    bend_kappa.push(k);
                    star_facets.extend_from_slice(star);
                    star_off.push(star_facets.len());
                }
            }
        }
        let ties = mesh.ties();
        let nb = mesh.bodies.len();
        let mut body_verts: Vec<Vec<usize>> = vec![Vec::new(); nb];
        for (fi, f) in mesh.facets.iter().enumerate() {
            for b in mesh.facet_bodies(fi).into_iter().flatten() {
                body_verts[b].extend_from_slice(&f.v);
                for &v in &f.v {
                    body_verts[b].extend(ties.masters(v).map(|(m, _)| m));
                }
            }
        }
        let mut jac_off = vec![0];
        let mut jac_vert = Vec::new();
        for bv in body_verts.iter_mut() {
            bv.sort_unstable();
            bv.dedup();
            jac_vert.extend_from_slice(bv);
            jac_off.push(jac_vert.len());
        }
        let facet_slots = mesh
            .facets
            .iter()
            .enumerate()
            .map(|(fi, f)| {
                let mut s = [[usize::MAX; 3]; 2];
                for (side, b) in mesh.facet_bodies(fi).into_iter().enumerate() {
                    if let Some(b) = b {
                        let range = &jac_vert[jac_off[b]..jac_off[b + 1]];
                        for k in 0..3 {
                            s[side][k] = jac_off[b] + range.binary_search(&f.v[k]).unwrap();
                        }
                    }
                }
                s
            })
            .collect();
        let mut jac_fold = Vec::new();
        for b in 0..nb {
            let range = &jac_vert[jac_off[b]..jac_off[b + 1]];
            for (i, &v) in range.iter().enumerate() {
                for (m, w) in ties.masters(v) {
                    let to = jac_off[b] + range.binary_search(&m).expect("master in the pattern");
                    jac_fold.push((jac_off[b] + i, to, w));
                }
            }
        }
        Self {
            bending: bend_kappa.iter().any(|&k| k != 0.0),
            scheme: mesh.bending_scheme,
            bend_verts,
            bend_kappa,
            star_off,
            star_facets,
            jac_off,
            jac_vert,
            facet_slots,
            ties,
            jac_fold,
        }
    }

    /// The mesh's tied vertices (flat polygons), as this evaluator folds them.
    pub fn ties(&self) -> &Ties {
        &self.ties
    }

    /// x with every tied vertex at its tied position (x itself when nothing is tied).
    pub fn tied<'x>(&self, x: &'x [f64]) -> Cow<'x, [f64]> {
        if self.ties.is_empty() {
            Cow::Borrowed(x)
        } else {
            let mut y = x.to_vec();
            self.ties.apply(&mut y);
            Cow::Owned(y)
        }
    }

    /// Number of bending vertices.
    pub fn n_bending_vertices(&self) -> usize {
        self.bend_verts.len()
    }

    /// Bending vertex i and the facets of its star.
    pub fn bending_star(&self, i: usize) -> (usize, &[usize]) {
        (
            self.bend_verts[i],
            &self.star_facets[self.star_off[i]..self.star_off[i + 1]],
        )
    }

    /// The bending term alone at x; `grad` is overwritten with its gradient (for the Hessian's
    /// finite differences).
    /// Positions are taken as given (tied vertices included) and the gradient is not folded: the
    /// Hessian folds its blocks itself.
    pub fn bending_gradient(&self, mesh: &BvmMesh, x: &[f64], grad: &mut [f64]) -> f64 {
        grad.iter_mut().for_each(|v| *v = 0.0);
        if !self.has_bending() {
            return 0.0;
        }
        self.bending(mesh, x, Some(grad))
    }

    /// Whether some bending vertex has κ_if ≠ 0.
    pub fn has_bending(&self) -> bool {
        self.bending
    }

    /// Energy parts at x; if `grad` is given, it is overwritten with ∇E with respect to the free
    /// vertices (tied vertices: zero; see [`Ties`]).
    pub fn energy(&self, mesh: &BvmMesh, x: &[f64], mut grad: Option<&mut [f64]>) -> EnergyParts {
        let xt = self.tied(x);
        let parts = self.energy_at(mesh, &xt, grad.as_deref_mut());
        if let Some(g) = grad {
            self.ties.fold(g);
        }
        parts
    }

    /// The terms this mesh carries, in evaluation order: tensions always, the line tension where
    /// τ ≠ 0, bending where some interface has κ_if ≠ 0.
    pub fn terms(&self, mesh: &BvmMesh) -> impl Iterator<Item = Term> + use<> {
        let (line, bending) = (mesh.line_tension != 0.0, self.has_bending());
        Term::ALL.into_iter().filter(move |t| match t {
            Term::Tension => true,
            Term::LineTension => line,
            Term::InterfacialBending => bending,
        })
    }

    /// One term's energy at positions x taken as given; its gradient added to `grad`.
    pub fn term(&self, term: Term, mesh: &BvmMesh, x: &[f64], grad: Option<&mut [f64]>) -> f64 {
        match term {
            Term::Tension => self.tension(mesh, x, grad),
            Term::LineTension => self.line_tension(mesh, x, grad),
            Term::InterfacialBending => self.bending(mesh, x, grad),
        }
    }

    /// Energy parts at positions x taken as given; `grad`, if given, overwritten with ∇E.
    fn energy_at(&self, mesh: &BvmMesh, x: &[f64], mut grad: Option<&mut [f64]>) -> EnergyParts {
        if let Some(g) = grad.as_deref_mut() {
            g.iter_mut().for_each(|v| *v = 0.0);
        }
        let mut parts = EnergyParts::default();
        for t in self.terms(mesh) {
            *parts.slot(t) = self.term(t, mesh, x, grad.as_deref_mut());
        }
        parts
    }

    /// Σ_f Γ_f A_f (eq:continuum_bubbly_vertex_energy); adds its gradient to `grad`.
    fn tension(&self, mesh: &BvmMesh, x: &[f64], mut grad: Option<&mut [f64]>) -> f64 {
        let mut e = 0.0;
        for f in &mesh.facets {
            let t = mesh.polygons[f.poly].tension;
            if t == 0.0 {
                continue;
            }
            let p = [at(x, f.v[0]), at(x, f.v[1]), at(x, f.v[2])];
            let (a, g3) = tri_area_grad(p);
            e += t * a;
            if let Some(g) = grad.as_deref_mut() {
                for k in 0..3 {
                    acc(g, f.v[k], scale(g3[k], t));
                }
            }
        }
        e
    }

    /// τ Σ ℓ over basal junction edges (eq:line_tension_energy); adds its gradient to `grad`.
    fn line_tension(&self, mesh: &BvmMesh, x: &[f64], mut grad: Option<&mut [f64]>) -> f64 {
        let tau = mesh.line_tension;
        let mut e = 0.0;
        for &([a, b], basal) in &mesh.junctions {
            if !basal {
                continue;
            }
            let d = sub(at(x, b), at(x, a));
            let l = norm(d);
            e += tau * l;
            if l > 1e-300 {
                if let Some(g) = grad.as_deref_mut() {
                    let u = scale(d, tau / l);
                    acc(g, b, u);
                    acc(g, a, scale(u, -1.0));
                }
            }
        }
        e
    }

    /// κ/2 Σ_v H_v² A_v (eq:interfacial_bending_energy, see the module docs); adds its gradient
    /// to `grad`.
    fn bending(&self, mesh: &BvmMesh, x: &[f64], mut grad: Option<&mut [f64]>) -> f64 {
        let mut e = 0.0;
        for i in 0..self.bend_verts.len() {
            e += match grad.as_deref_mut() {
                Some(g) => self.star_bending(mesh, x, i, |v, d| acc(g, v, d)),
                None => self.star_terms(mesh, x, i).map_or(0.0, |t| t.energy),
            };
        }
        e
    }

    /// F_v, N_v, A_v of star i and its energy (None where it has no area or normal, or κ = 0).
    fn star_terms(&self, mesh: &BvmMesh, x: &[f64], i: usize) -> Option<StarTerms> {
        let kappa = self.bend_kappa[i];
        if kappa == 0.0 {
            return None;
        }
        let v = self.bend_verts[i];
        let mut fvec = [0.0; 3];
        let mut nvec = [0.0; 3];
        let mut astar = 0.0;
        for &f in self.star(i) {
            let (_, p) = star_triangle(mesh, x, f, v);
            let (a, g3) = tri_area_grad(p);
            astar += a;
            fvec = add(fvec, g3[0]);
            nvec = add(nvec, scale(cross(p[1], p[2]), 1.0 / 6.0));
        }
        let av = astar / 3.0;
        let q = dot(nvec, nvec);
        if !(q > 1e-300) || !(av > 1e-300) {
            return None;
        }
        let s = dot(fvec, nvec);
        let h = s / q;
        let energy = match self.scheme {
            BendingScheme::Star => 0.5 * kappa * dot(fvec, fvec) / av,
            BendingScheme::StarPerp => 0.5 * kappa * h * h * av,
        };
        Some(StarTerms {
            kappa,
            fvec,
            nvec,
            av,
            s,
            q,
            energy,
        })
    }

    /// The facets of bending star i.
    fn star(&self, i: usize) -> &[usize] {
        &self.star_facets[self.star_off[i]..self.star_off[i + 1]]
    }

    /// Star i's bending energy; its gradient is handed out as (vertex, contribution) pairs to
    /// `add`, in a fixed order (the global gradient and the Hessian's per-star differences both
    /// run this one kernel).
    pub(crate) fn star_bending(
        &self,
        mesh: &BvmMesh,
        x: &[f64],
        i: usize,
        mut add_to: impl FnMut(usize, V3),
    ) -> f64 {
        let Some(t) = self.star_terms(mesh, x, i) else {
            return 0.0;
        };
        let StarTerms {
            kappa,
            fvec,
            nvec,
            av,
            s,
            q,
            energy,
        } = t;
        // ∂E/∂F (c_F), ∂E/∂N (c_N), ∂E/∂A_star (c_A).
        let (c_f, c_n, c_a) = match self.scheme {
            // E = κ/2 F·F / A, A = A_star / 3.
            BendingScheme::Star => {
                let ff = dot(fvec, fvec);
                (
                    scale(fvec, kappa / av),
                    [0.0; 3],
                    -kappa * ff / (2.0 * av * av) / 3.0,
                )
            }
            // E = κ/2 s² A / q², s = F·N, q = N·N.
            BendingScheme::StarPerp => (
                scale(nvec, kappa * s * av / (q * q)),
                sub(
                    scale(fvec, kappa * s * av / (q * q)),
                    scale(nvec, 2.0 * kappa * s * s * av / (q * q * q)),
                ),
                kappa * s * s / (2.0 * q * q) / 3.0,
            ),
        };
        let v = self.bend_verts[i];
        for &f in self.star(i) {
            let (ids, p) = star_triangle(mesh, x, f, v);
            let (_, g3) = tri_area_grad(p);
            // Area term.
            for k in 0..3 {
                add_to(ids[k], scale(g3[k], c_a));
            }
            // c_N · N_t, N_t = (p1 × p2)/6: ∂/∂p1 = (p2 × c_N)/6, ∂/∂p2 = (c_N × p1)/6.
            add_to(ids[1], scale(cross(p[2], c_n), 1.0 / 6.0));
            add_to(ids[2], scale(cross(c_n, p[1]), 1.0 / 6.0));
            // c_F · ∇_{p0} A_t: its gradient is the Hessian of A_t applied to c_F at p0, i.e.
            // the change of each ∇_{pm} A_t when p0 moves along u = c_F.
            let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            let nn = norm(n);
            if nn <= 1e-300 {
                continue;
            }
            let nh = scale(n, 1.0 / nn);
            let u = c_f;
            let dn = cross(u, sub(p[1], p[2]));
            let dnh = scale(sub(dn, scale(nh, dot(nh, dn))), 1.0 / nn);
            let d0 = scale(cross(dnh, sub(p[2], p[1])), 0.5);
            let d1 = scale(add(cross(dnh, sub(p[0], p[2])), cross(nh, u)), 0.5);
            let d2 = scale(sub(cross(dnh, sub(p[1], p[0])), cross(nh, u)), 0.5);
            add_to(ids[0], d0);
            add_to(ids[1], d1);
            add_to(ids[2], d2);
        }
        energy
    }

    /// Body volumes at x into `vols`; if `jac` is given (length `jac_vert.len()`), the volume
    /// gradients: entry e is ∂V_b/∂x_{jac_vert[e]} for the body b whose range contains e.
    /// Tied vertices are placed first and their gradients folded onto their masters.
    pub fn volumes(&self, mesh: &BvmMesh, x: &[f64], vols: &mut [f64], mut jac: Option<&mut [V3]>) {
        let xt = self.tied(x);
        self.volumes_at(mesh, &xt, vols, jac.as_deref_mut());
        if let Some(j) = jac {
            for &(from, to, w) in &self.jac_fold {
                j[to] = add(j[to], scale(j[from], w));
            }
            for &(from, _, _) in &self.jac_fold {
                j[from] = [0.0; 3];
            }
        }
    }

    fn volumes_at(&self, mesh: &BvmMesh, x: &[f64], vols: &mut [f64], mut jac: Option<&mut [V3]>) {
        vols.iter_mut().for_each(|v| *v = 0.0);
        if let Some(j) = jac.as_deref_mut() {
            j.iter_mut().for_each(|v| *v = [0.0; 3]);
        }
        for (fi, f) in mesh.facets.iter().enumerate() {
            let bodies = mesh.facet_bodies(fi);
            if bodies[0].is_none() && bodies[1].is_none() {
                continue;
            }
            let p = [at(x, f.v[0]), at(x, f.v[1]), at(x, f.v[2])];
            let v6 = dot(p[0], cross(p[1], p[2])) / 6.0;
            let gr = [
                scale(cross(p[1], p[2]), 1.0 / 6.0),
                scale(cross(p[2], p[0]), 1.0 / 6.0),
                scale(cross(p[0], p[1]), 1.0 / 6.0),
            ];
            for (side, b) in bodies.into_iter().enumerate() {
                let Some(b) = b else { continue };
                let sgn = if side == 0 { 1.0 } else { -1.0 };
                vols[b] += sgn * v6;
                if let Some(j) = jac.as_deref_mut() {
                    for k in 0..3 {
                        let e = self.facet_slots[fi][side][k];
                        j[e] = add(j[e], scale(gr[k], sgn));
                    }
                }
            }
        }
    }
}

/// A bending star's ingredients (see the module docs): κ, F_v, N_v, A_v, s = F·N, q = N·N.
struct StarTerms {
    kappa: f64,
    fvec: V3,
    nvec: V3,
    av: f64,
    s: f64,
    q: f64,
    energy: f64,
}

/// Facet f's vertex ids and positions rotated so that v comes first: (v, j, k) keeps the
/// orientation.
#[inline]
fn star_triangle(mesh: &BvmMesh, x: &[f64], f: usize, v: usize) -> ([usize; 3], [V3; 3]) {
    let fv = mesh.facets[f].v;
    let r = fv
        .iter()
        .position(|&w| w == v)
        .expect("star facet holds its centre");
    let ids = [fv[r], fv[(r + 1) % 3], fv[(r + 2) % 3]];
    (ids, [at(x, ids[0]), at(x, ids[1]), at(x, ids[2])])
}

/// Total energy at x (builds an [`Evaluator`]; use one directly in loops).
pub fn energy(mesh: &BvmMesh, x: &[f64]) -> f64 {
    Evaluator::new(mesh).energy(mesh, x, None).total()
}

/// Body volumes at x (cells first, then the lumen).
pub fn volumes(mesh: &BvmMesh, x: &[f64]) -> Vec<f64> {
    let ev = Evaluator::new(mesh);
    let mut v = vec![0.0; mesh.bodies.len()];
    ev.volumes(mesh, x, &mut v, None);
    v
}

/// max_b |V_b − V₀,b| at x over all bodies (cells and lumen): how far x is from the constraints.
pub fn max_volume_error(mesh: &BvmMesh, x: &[f64]) -> f64 {
    volumes(mesh, x)
        .iter()
        .zip(&mesh.bodies)
        .fold(0.0f64, |a, (v, b)| a.max((v - b.target).abs()))
}

/// Total area of each kind of interface of each cell: (apical, basal, lateral/2), for measurements.
pub fn cell_areas(mesh: &BvmMesh, x: &[f64]) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; mesh.n_cells()];
    for f in &mesh.facets {
        let p = &mesh.polygons[f.poly];
        let (a, _) = tri_area_grad([at(x, f.v[0]), at(x, f.v[1]), at(x, f.v[2])]);
        match p.kind {
            FaceKind::Apical => out[p.cells[0].unwrap()][0] += a,
            FaceKind::Basal => out[p.cells[0].unwrap()][1] += a,
            FaceKind::Lateral => {
                for c in p.cells.into_iter().flatten() {
                    out[c][2] += 0.5 * a;
                }
            }
        }
    }
    out
}

/// Adding a lumen needs the apical surface's volume, so it lives with the volumes (the mesh module
/// stays below the energy).
impl BvmMesh {
    /// Add a luminal body bounded by the apical faces, with target volume `ratio` × its current
    /// volume (V/V_VM when the mesh is at the VM minimum). The apical facets are oriented outward for
    /// their cells, i.e. into the lumen, so they bound the lumen with the inward sign.
    pub fn add_lumen(&mut self, ratio: f64) -> Result<usize> {
        if !(ratio.is_finite() && ratio > 0.0) {
            return Err(BvmError::Input(format!(
                "lumen ratio V/V_VM must be a finite number > 0, got {ratio}"
            )));
        }
        if self.lumen().is_some() {
            return Err(BvmError::Input("the mesh already has a lumen".into()));
        }
        let id = self.bodies.len();
        for p in self.polygons.iter_mut() {
            if p.kind == FaceKind::Apical {
                p.bodies[1] = Some(id);
            }
        }
        self.bodies.push(Body {
            kind: BodyKind::Lumen,
            target: 1.0,
        });
        let v = volumes(self, &self.x)[id];
        if !(v > 0.0) {
            return Err(BvmError::Input(format!(
                "the apical surface encloses a non-positive volume {v}: no lumen"
            )));
        }
        self.bodies[id].target = ratio * v;
        Ok(id)
    }
}
