//! Energy minimisation of a BVM mesh at fixed body volumes (every cell V = its target, and the
//! lumen if there is one), and refinement ladders with Richardson extrapolation.
//!
//! Two methods on the constraint manifold, sharing the projection, restoration and line search:
//!
//! - L-BFGS (as for the VM shells, `crate::shell::minimise`). The gradient is projected onto the
//!   tangent space (p = g − Jᵀλ with (J Jᵀ) λ = J g; λ are the pressures), so is the search
//!   direction. Cheap steps, but the soft tangential modes of vertices in nearly flat interfaces
//!   make it take thousands of them at level ≥ 1.
//! - Projected Newton ([`super::newton`], [`super::hessian`]): the KKT step with the sparse
//!   Hessian of the Lagrangian and a Levenberg–Marquardt shift μ, raised ×10 until the step
//!   descends and lowered ×10 after every full step; converges those soft modes quadratically.
//!
//! Each trial point is pulled back by Newton steps x ← x − Jᵀ (J Jᵀ)⁻¹ (V − V₀). The Gram matrix
//! J Jᵀ is sparse (bodies couple only through shared vertices; the lumen couples to every cell) and
//! is solved by Jacobi-preconditioned conjugate gradients. Near convergence energy differences sink
//! below round-off, so the line search then accepts on the directional derivative (or, for Newton,
//! a falling gradient norm) instead of on Armijo.

use super::energy::{EnergyParts, Evaluator, V3};
use super::hessian::Hessian;
use super::mesh::{BvmError, BvmMesh, Result};
use super::newton::{Basis, Kkt};
use crate::lbfgs::{Memory, dotv};
use serde::Serialize;
use std::time::Instant;

/// Settings of [`minimise`].
#[derive(Debug, Clone, PartialEq)]
pub struct MinimiseOptions {
    /// Stop when the Euclidean norm of the projected gradient (all coordinates) is below this.
    pub tol: f64,
    pub max_iter: usize,
    /// L-BFGS memory.
    pub memory: usize,
    /// Restoration target: max |V − V₀| after every accepted step (capped at 1e-10).
    pub vol_tol: f64,
    /// Wall-clock budget in seconds (None: unlimited).
    pub max_seconds: Option<f64>,
    /// Progress on stderr every this many iterations (0: silent).
    pub verbose_every: usize,
    /// Stop (not converged) when the energy fell by less than `stall_rtol`·|E| over this many
    /// iterations (0: never): a non-smooth minimum, e.g. a face collapsing to a point, where the
    /// gradient never vanishes.
    pub stall_window: usize,
    pub stall_rtol: f64,
    /// Record (seconds, energy) after every accepted step in the report's `trace`.
    pub trace: bool,
    /// Which minimiser runs (default: [`Method::NewtonOrLbfgs`]).
    pub method: Method,
    /// [`Method::Auto`]: switch from L-BFGS to Newton once the projected-gradient norm is below
    /// this.
    pub newton_switch: f64,
    /// [`Method::NewtonOrLbfgs`]: Newton steps allowed before falling back to L-BFGS.
    pub newton_max_steps: usize,
    /// Which displacements are allowed (default: [`Motion::Free`]).
    pub motion: Motion,
}

/// The displacement space of [`minimise`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum Motion {
    /// Every vertex moves in 3D.
    #[default]
    Free,
    /// Vertices inside an interface (`BvmMesh::interior_of` is `Some`) move only along a unit
    /// normal n_v fixed at the start of the `minimise` call (the area-weighted normal of the
    /// vertex star, i.e. the direction of the volume gradient); junction vertices move freely.
    /// Like Surface Evolver's `hessian_normal`: it removes the tangential sliding that leaves the
    /// free-vertex problem without a smooth minimum at level ≥ 2. The minimum is over
    /// x₀ + range(P), P the per-vertex projector (n nᵀ or I), so calling `minimise` again
    /// re-solves the normals at the new positions. On its own a poor discretisation of a refined
    /// mesh (the tangential positions stay where refinement put them); `super::regularise`
    /// alternates it with tangential averaging.
    Normal,
    /// [`Motion::Normal`], and junction vertices other than the VM corners move only in the plane
    /// perpendicular to their junction line (tangent: the chord between their two junction
    /// neighbours at the start of the call), as in Surface Evolver's `hessian_normal` on triple
    /// lines; corners move freely.
    NormalJunctions,
}

impl Default for MinimiseOptions {
    fn default() -> Self {
        Self {
            tol: 1e-8,
            max_iter: 100_000,
            memory: 30,
            vol_tol: 1e-12,
            max_seconds: None,
            verbose_every: 0,
            stall_window: 3000,
            stall_rtol: 1e-12,
            trace: false,
            method: Method::default(),
            newton_switch: 1e-3,
            newton_max_steps: 100,
            motion: Motion::Free,
        }
    }
}

/// What a minimisation did and where it ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MinimiseReport {
    pub converged: bool,
    pub message: String,
    pub level: usize,
    pub n_vertices: usize,
    pub n_facets: usize,
    pub iterations: usize,
    pub energy: f64,
    pub parts: EnergyParts,
    pub initial_energy: f64,
    /// Euclidean norm of the projected gradient at the end.
    pub grad_norm: f64,
    /// max_b |V_b − V₀,b| at the end (cells and lumen).
    pub max_volume_error: f64,
    /// Lagrange multipliers (pressures) of the volume constraints, cells first, then the lumen.
    pub pressures: Vec<f64>,
    pub energy_evaluations: usize,
    pub cg_iterations: usize,
    /// Sparse LDLᵀ factorisations and Newton steps (of `iterations`).
    pub factorisations: usize,
    pub newton_iterations: usize,
    pub method: Method,
    pub wall_seconds: f64,
    /// (seconds, energy) after each accepted step, if asked for.
    #[serde(skip)]
    pub trace: Vec<(f64, f64)>,
}

impl MinimiseReport {
    /// Seconds until the energy first came within `rtol`·|target| of `target` (None: never).
    pub fn time_to(&self, target: f64, rtol: f64) -> Option<f64> {
        self.trace
            .iter()
            .find(|(_, e)| (e - target).abs() <= rtol * target.abs())
            .map(|(t, _)| *t)
    }
}

/// Sparse Gram matrix J Jᵀ (CSR, fixed pattern).
struct Gram {
    rowptr: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
    diag: Vec<usize>,
    terms: Vec<(usize, usize, usize)>,
}

impl Gram {
    fn new(ev: &Evaluator, nb: usize, nv: usize) -> Self {
        let mut vert_entries: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nv];
        for b in 0..nb {
            for e in ev.jac_off[b]..ev.jac_off[b + 1] {
                vert_entries[ev.jac_vert[e]].push((b, e));
            }
        }
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); nb];
        for ents in &vert_entries {
            for &(c, _) in ents {
                for &(d, _) in ents {
                    adj[c].push(d);
                }
            }
        }
        let mut rowptr = vec![0];
        let mut col = Vec::new();
        for (b, a) in adj.iter_mut().enumerate() {
            a.push(b);
            a.sort_unstable();
            a.dedup();
            col.extend_from_slice(a);
            rowptr.push(col.len());
        }
        let pos = |c: usize, d: usize| {
            rowptr[c]
                + col[rowptr[c]..rowptr[c + 1]]
                    .binary_search(&d)
                    .expect("in pattern")
        };
        let mut terms = Vec::new();
        for ents in &vert_entries {
            for &(c, ec) in ents {
                for &(d, ed) in ents {
                    terms.push((pos(c, d), ec, ed));
                }
            }
        }
        terms.sort_unstable();
        let diag = (0..nb).map(|c| pos(c, c)).collect();
        let nnz = col.len();
        Self {
            rowptr,
            col,
            val: vec![0.0; nnz],
            diag,
            terms,
        }
    }

    fn assemble(&mut self, jac: &[V3]) {
        self.val.iter_mut().for_each(|v| *v = 0.0);
        for &(p, ec, ed) in &self.terms {
            let (a, b) = (jac[ec], jac[ed]);
            self.val[p] += a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        }
    }

    fn mul(&self, x: &[f64], y: &mut [f64]) {
        for r in 0..self.rowptr.len() - 1 {
            let mut s = 0.0;
            for e in self.rowptr[r]..self.rowptr[r + 1] {
                s += self.val[e] * x[self.col[e]];
            }
            y[r] = s;
        }
    }

    /// Jacobi-preconditioned CG for G x = b, warm-started from x; returns the iteration count.
    fn solve(&self, b: &[f64], x: &mut [f64], rtol: f64) -> usize {
        let n = b.len();
        let bn = dotv(b, b).sqrt();
        if bn == 0.0 {
            x.iter_mut().for_each(|v| *v = 0.0);
            return 0;
        }
        let dinv: Vec<f64> = self
            .diag
            .iter()
            .map(|&p| {
                if self.val[p] > 0.0 {
                    1.0 / self.val[p]
                } else {
                    1.0
                }
            })
            .collect();
        let mut r = vec![0.0; n];
        self.mul(x, &mut r);
        for i in 0..n {
            r[i] = b[i] - r[i];
        }
        let mut z: Vec<f64> = (0..n).map(|i| r[i] * dinv[i]).collect();
        let mut p = z.clone();
        let mut rz = dotv(&r, &z);
        let mut q = vec![0.0; n];
        let max_it = 10 * n + 100;
        for it in 0..max_it {
            if dotv(&r, &r).sqrt() <= rtol * bn {
                return it;
            }
            self.mul(&p, &mut q);
            let pq = dotv(&p, &q);
            if !(pq > 0.0) {
                return it;
            }
            let alpha = rz / pq;
            for i in 0..n {
                x[i] += alpha * p[i];
                r[i] -= alpha * q[i];
                z[i] = r[i] * dinv[i];
            }
            let rz_new = dotv(&r, &z);
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..n {
                p[i] = z[i] + beta * p[i];
            }
        }
        max_it
    }
}

/// Evaluator, Jacobian and Gram matrix of one mesh topology.
pub struct Workspace {
    pub ev: Evaluator,
    pub(crate) jac: Vec<V3>,
    gram: Gram,
    pub(crate) vols: Vec<f64>,
    mu: Vec<f64>,
    rhs: Vec<f64>,
    pub cg_iterations: usize,
    /// [`Motion::Normal`] / [`Motion::NormalJunctions`]: per vertex an orthonormal basis B_v of
    /// its allowed displacements, P_v = B_v B_vᵀ (None: all free). When set, `jac` holds J P
    /// (each entry projected), restoration moves along P Jᵀ, `project` first applies P, and
    /// Newton solves its KKT system in the bases' coordinates.
    bases: Option<Vec<Basis>>,
}

impl Workspace {
    pub fn new(mesh: &BvmMesh) -> Self {
        let ev = Evaluator::new(mesh);
        let nb = mesh.bodies.len();
        let gram = Gram::new(&ev, nb, mesh.n_vertices());
        let jac = vec![[0.0; 3]; ev.jac_vert.len()];
        Self {
            ev,
            jac,
            gram,
            vols: vec![0.0; nb],
            mu: vec![0.0; nb],
            rhs: vec![0.0; nb],
            cg_iterations: 0,
            bases: None,
        }
    }

    /// Volumes and Jacobian at x; the Jacobian projected (J P) under [`Motion::Normal`].
    fn volumes_jac(&mut self, mesh: &BvmMesh, x: &[f64]) {
        self.ev
            .volumes(mesh, x, &mut self.vols, Some(&mut self.jac));
        if let Some(bases) = &self.bases {
            for (e, j) in self.jac.iter_mut().enumerate() {
                *j = bases[self.ev.jac_vert[e]].project(*j);
            }
        }
    }

    /// Fix the normals of [`Motion::Normal`] at x: for each interface-interior vertex the volume
    /// gradient of the first body it bounds (the area-weighted star normal), normalised.
    fn set_normals(&mut self, mesh: &BvmMesh, x: &[f64], junctions: bool) {
        self.bases = None;
        self.ev
            .volumes(mesh, x, &mut self.vols, Some(&mut self.jac));
        let mut bases = vec![Basis::FREE; mesh.n_vertices()];
        for (e, j) in self.jac.iter().enumerate() {
            let v = self.ev.jac_vert[e];
            // The first body's entry only (dim 3: not set yet).
            if mesh.interior_of[v].is_some() && bases[v].dim == 3 {
                let l = (j[0] * j[0] + j[1] * j[1] + j[2] * j[2]).sqrt();
                if l > 0.0 {
                    bases[v] = Basis::line([j[0] / l, j[1] / l, j[2] / l]);
                }
            }
        }
        if junctions {
            for (v, nb) in mesh.junction_neighbours().iter().enumerate() {
                if v < mesh.n_corners || nb.len() != 2 || mesh.interior_of[v].is_some() {
                    continue;
                }
                let t: Vec<f64> = (0..3)
                    .map(|a| x[3 * nb[1] + a] - x[3 * nb[0] + a])
                    .collect();
                let l = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
                if l > 0.0 {
                    bases[v] = Basis::plane_normal_to([t[0] / l, t[1] / l, t[2] / l]);
                }
            }
        }
        self.bases = Some(bases);
        self.volumes_jac(mesh, x);
        self.gram.assemble(&self.jac);
    }

    /// v ← P v (identity unless [`Motion::Normal`]).
    fn restrict(&self, v: &mut [f64]) {
        if let Some(bases) = &self.bases {
            for (i, b) in bases.iter().enumerate() {
                let w = b.project([v[3 * i], v[3 * i + 1], v[3 * i + 2]]);
                v[3 * i..3 * i + 3].copy_from_slice(&w);
            }
        }
    }

    /// out += s Jᵀ mu.
    fn apply_t_add(&self, mu: &[f64], s: f64, out: &mut [f64]) {
        for (b, &m) in mu.iter().enumerate() {
            let f = s * m;
            for e in self.ev.jac_off[b]..self.ev.jac_off[b + 1] {
                let v = self.ev.jac_vert[e];
                let j = self.jac[e];
                out[3 * v] += f * j[0];
                out[3 * v + 1] += f * j[1];
                out[3 * v + 2] += f * j[2];
            }
        }
    }

    /// Newton steps onto V = targets; leaves Jacobian and Gram matrix at the final x.
    fn restore(
        &mut self,
        mesh: &BvmMesh,
        x: &mut [f64],
        targets: &[f64],
        tol: f64,
        max_steps: usize,
    ) -> Result<f64> {
        let mut last = f64::INFINITY;
        for step in 0..=max_steps {
            self.volumes_jac(mesh, x);
            let mut err: f64 = 0.0;
            for b in 0..self.vols.len() {
                self.rhs[b] = self.vols[b] - targets[b];
                err = err.max(self.rhs[b].abs());
            }
            if !err.is_finite() {
                return Err(BvmError::Restore("non-finite volume".into()));
            }
            self.gram.assemble(&self.jac);
            if err <= tol {
                return Ok(err);
            }
            if step == max_steps || (step > 2 && err > 0.5 * last) {
                return Err(BvmError::Restore(format!(
                    "max |V - V0| = {err:.3e} after {step} Newton steps"
                )));
            }
            last = err;
            self.mu.iter_mut().for_each(|v| *v = 0.0);
            self.cg_iterations += self.gram.solve(&self.rhs, &mut self.mu, 1e-14);
            let mu = std::mem::take(&mut self.mu);
            self.apply_t_add(&mu, -1.0, x);
            self.mu = mu;
        }
        unreachable!()
    }

    /// out = J d (one entry per body).
    fn apply(&self, d: &[f64], out: &mut [f64]) {
        for b in 0..out.len() {
            let mut s = 0.0;
            for e in self.ev.jac_off[b]..self.ev.jac_off[b + 1] {
                let v = self.ev.jac_vert[e];
                let j = self.jac[e];
                s += j[0] * d[3 * v] + j[1] * d[3 * v + 1] + j[2] * d[3 * v + 2];
            }
            out[b] = s;
        }
    }

    /// Project v onto the tangent space: v − Jᵀ (J Jᵀ)⁻¹ J v; multipliers in `lambda` (warm start).
    fn project(&mut self, v: &mut [f64], lambda: &mut [f64]) {
        self.restrict(v);
        let mut rhs = std::mem::take(&mut self.rhs);
        self.apply(v, &mut rhs);
        self.cg_iterations += self.gram.solve(&rhs, lambda, 1e-14);
        self.rhs = rhs;
        self.apply_t_add(lambda, -1.0, v);
    }

    fn vol_error(&self, targets: &[f64]) -> f64 {
        self.vols
            .iter()
            .zip(targets)
            .fold(0.0f64, |m, (v, t)| m.max((v - t).abs()))
    }
}

/// Bring the mesh onto its target volumes from an arbitrary start, by continuation in the targets.
fn restore_from_start(
    mesh: &BvmMesh,
    ws: &mut Workspace,
    x: &mut Vec<f64>,
    targets: &[f64],
    vol_tol: f64,
) -> Result<()> {
    let mut start = vec![0.0; targets.len()];
    ws.ev.volumes(mesh, x, &mut start, None);
    let mut t: f64 = 0.0;
    let mut dt: f64 = 1.0;
    while t < 1.0 {
        let tn = (t + dt).min(1.0);
        let tg: Vec<f64> = start
            .iter()
            .zip(targets)
            .map(|(&v, &v0)| v + tn * (v0 - v))
            .collect();
        let mut xt = x.clone();
        let tol = if tn >= 1.0 { vol_tol } else { 1e-6 };
        match ws.restore(mesh, &mut xt, &tg, tol, 40) {
            Ok(_) => {
                *x = xt;
                t = tn;
                dt = (dt * 2.0).min(1.0);
            }
            Err(e) => {
                dt *= 0.25;
                if dt < 1e-4 {
                    return Err(BvmError::Restore(format!(
                        "cannot reach the target volumes from the start: {e}"
                    )));
                }
            }
        }
    }
    Ok(())
}

/// Mean facet edge length: the scale that caps line-search steps.
pub(crate) fn mean_edge(mesh: &BvmMesh, x: &[f64]) -> f64 {
    let mut s = 0.0;
    for f in &mesh.facets {
        for k in 0..3 {
            let (a, b) = (f.v[k], f.v[(k + 1) % 3]);
            s += ((x[3 * a] - x[3 * b]).powi(2)
                + (x[3 * a + 1] - x[3 * b + 1]).powi(2)
                + (x[3 * a + 2] - x[3 * b + 2]).powi(2))
            .sqrt();
        }
    }
    s / (3 * mesh.facets.len().max(1)) as f64
}

/// Which minimiser [`minimise`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum Method {
    /// Limited-memory BFGS on the constraint manifold: cheap steps, but thousands of them at
    /// refinement level ≥ 1, where tangential sliding of vertices in nearly flat interfaces is soft.
    Lbfgs,
    /// Projected Newton: the analytic sparse Hessian of the Lagrangian, a KKT step with a
    /// Levenberg–Marquardt shift raised until the step descends (see [`super::newton`]); converges
    /// quadratically, soft modes included, at the price of a sparse factorisation per step.
    /// At refinement levels 0–1 of the CK shells it converges the gradient to 1e-12 in tens of
    /// steps. Where the landscape is not smooth it can stall: at level ≥ 2 the free-vertex problem
    /// has no smooth minimum (lateral triangles slide into zero area) and its long steps along the
    /// soft tangential modes end well above the energy L-BFGS reaches; with interfacial bending
    /// its steps can run into the region where the star normals degenerate.
    Newton,
    /// L-BFGS until the projected gradient is below `MinimiseOptions::newton_switch`, then
    /// Newton. L-BFGS's short steps keep the triangulation regular on the way into the basin; but
    /// where the landscape has kinks Newton may then stall (level 1 of the (2,0) shell at Γ = 0.6
    /// does, at |p| ≈ 6e-4).
    Auto,
    /// The default: Newton; if it has not converged within `MinimiseOptions::newton_max_steps`
    /// steps, or its gradient norm grew above 10× the starting one, L-BFGS from the start point
    /// instead (the Newton steps are discarded, so the result is L-BFGS's).
    #[default]
    NewtonOrLbfgs,
}

/// What the observer of [`minimise_observed`] sees after every accepted step.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    pub iteration: usize,
    pub energy: f64,
    /// Euclidean norm of the projected gradient.
    pub grad_norm: f64,
    /// Wall-clock seconds since the start of this minimisation.
    pub seconds: f64,
    /// Current positions (on the constraint manifold), e.g. for a checkpoint: a later `minimise`
    /// started from them resumes the run.
    pub x: &'a [f64],
    /// The projected gradient at `x` (e.g. to see which collapsing elements are pulled shut).
    pub projected_gradient: &'a [f64],
    /// The method that made this step (L-BFGS or Newton).
    pub method: Method,
}

/// The observer's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    Continue,
    /// End now; the report says not converged, "stopped by observer".
    Stop,
}

/// Minimise the energy of `mesh` at fixed body volumes; updates `mesh.x`. Reports `converged` only
/// if the projected-gradient norm is below `opts.tol` and every volume is within `vol_tol`.
pub fn minimise(mesh: &mut BvmMesh, opts: &MinimiseOptions) -> Result<MinimiseReport> {
    minimise_observed(mesh, opts, &mut |_| Control::Continue)
}

/// [`minimise`], calling `observer` after every accepted step (for progress bars and checkpoints);
/// it may stop the run. `mesh.x` is left at the last accepted point in every case.
pub fn minimise_observed(
    mesh: &mut BvmMesh,
    opts: &MinimiseOptions,
    observer: &mut dyn FnMut(&Progress<'_>) -> Control,
) -> Result<MinimiseReport> {
    minimise_reusing(mesh, opts, observer, &mut Reuse::default())
}

/// The setup one [`minimise_reusing`] call leaves for the next on the same mesh topology (same
/// vertices, facets and bodies): the evaluator, the Gram and Hessian patterns and the KKT
/// system's symbolic factorisation. `super::regularise` calls `minimise` once a round.
#[derive(Default)]
pub struct Reuse {
    ws: Option<Workspace>,
    newton: Option<(Hessian, Kkt)>,
    key: (usize, usize, usize),
}

/// [`minimise_observed`] with its setup taken from, and left in, `reuse` (rebuilt if the mesh's
/// topology changed since).
pub fn minimise_reusing(
    mesh: &mut BvmMesh,
    opts: &MinimiseOptions,
    observer: &mut dyn FnMut(&Progress<'_>) -> Control,
    reuse: &mut Reuse,
) -> Result<MinimiseReport> {
    if !(opts.tol.is_finite() && opts.tol > 0.0) {
        return Err(BvmError::Input(format!(
            "tolerance must be a finite number > 0, got {}",
            opts.tol
        )));
    }
    if !(opts.vol_tol.is_finite() && opts.vol_tol > 0.0) {
        return Err(BvmError::Input(format!(
            "volume tolerance must be a finite number > 0, got {}",
            opts.vol_tol
        )));
    }
    if mesh.x.iter().any(|v| !v.is_finite()) {
        return Err(BvmError::Input("mesh has non-finite positions".into()));
    }
    let clock = Instant::now();
    let nb = mesh.bodies.len();
    let ndof = mesh.x.len();
    let vol_tol = opts.vol_tol.min(1e-10);
    let targets: Vec<f64> = mesh.bodies.iter().map(|b| b.target).collect();
    let key = (mesh.n_vertices(), mesh.facets.len(), nb);
    if reuse.key != key {
        *reuse = Reuse::default();
    }
    let mut ws = reuse.ws.take().unwrap_or_else(|| Workspace::new(mesh));
    ws.bases = None;
    ws.cg_iterations = 0;
    let mut x = mesh.x.clone();
    restore_from_start(mesh, &mut ws, &mut x, &targets, vol_tol)?;
    if opts.motion != Motion::Free {
        ws.set_normals(mesh, &x, opts.motion == Motion::NormalJunctions);
    }
    // A kept KKT system serves while every vertex keeps its number of unknowns.
    let mut newton = reuse.newton.take();
    if let Some((_, kkt)) = &mut newton {
        if !kkt.set_bases(ws.bases.as_deref()) {
            newton = None;
        }
    }
    let mut g = vec![0.0; ndof];
    let mut parts = ws.ev.energy(mesh, &x, Some(&mut g));
    let mut e = parts.total();
    if !e.is_finite() {
        return Err(BvmError::Input("energy is not finite at the start".into()));
    }
    let initial_energy = e;
    let mut evals = 1usize;
    let mut lambda = vec![0.0; nb];
    let mut p = g.clone();
    ws.project(&mut p, &mut lambda);
    let mut gnorm = dotv(&p, &p).sqrt();
    let method = opts.method;
    let mut cur = match method {
        Method::Auto if gnorm >= opts.newton_switch => Method::Lbfgs,
        Method::Auto | Method::NewtonOrLbfgs => Method::Newton,
        m => m,
    };
    // Auto's fallback: the start, to restart L-BFGS from.
    let start = (
        x.clone(),
        g.clone(),
        p.clone(),
        lambda.clone(),
        parts,
        gnorm,
    );
    let mut newton_iterations = 0usize;
    // L-BFGS state.
    let mut memory = Memory::new(opts.memory);
    // Newton state.
    let mut mu = 1e-3;
    let mut factorisations = 0usize;
    let mut d = vec![0.0; ndof];
    let mut xt = vec![0.0; ndof];
    let mut gt = vec![0.0; ndof];
    let mut pt = vec![0.0; ndof];
    let mut lam_d = vec![0.0; nb];
    let mut message;
    let mut converged = false;
    let mut iter = 0usize;
    let mut fails = 0usize;
    let step_cap = mean_edge(mesh, &x);
    let mut e_window = e;
    let mut trace = Vec::new();
    if opts.trace {
        trace.push((clock.elapsed().as_secs_f64(), e));
    }
    let mut last_check = 0usize;
    loop {
        if opts.stall_window > 0 && iter >= last_check + opts.stall_window {
            last_check = iter;
            if e_window - e < opts.stall_rtol * e.abs() {
                message = format!(
                    "not converged: stalled, energy fell by {:.2e} over the last {} iterations \
                     with gradient norm {gnorm:.3e} (non-smooth minimum, e.g. a collapsing face)",
                    e_window - e,
                    opts.stall_window
                );
                break;
            }
            e_window = e;
        }
        if gnorm < opts.tol {
            converged = true;
            message = format!("projected-gradient norm {gnorm:.3e} < tol {:.1e}", opts.tol);
            break;
        }
        if iter >= opts.max_iter {
            message = format!(
                "not converged: iteration limit {} reached, gradient norm {gnorm:.3e}",
                opts.max_iter
            );
            break;
        }
        if let Some(tmax) = opts.max_seconds {
            if clock.elapsed().as_secs_f64() > tmax {
                message = format!(
                    "not converged: time limit {tmax} s reached, gradient norm {gnorm:.3e}"
                );
                break;
            }
        }
        iter += 1;
        let mut slope;
        let mut first_try_full = false;
        if cur == Method::Lbfgs && method == Method::Auto && gnorm < opts.newton_switch {
            cur = Method::Newton;
        }
        if cur == Method::Newton
            && method == Method::NewtonOrLbfgs
            && (newton_iterations >= opts.newton_max_steps || gnorm > 10.0 * start.5)
        {
            cur = Method::Lbfgs;
            (x, g, p, lambda, parts, gnorm) = start.clone();
            e = parts.total();
            e_window = e;
            if opts.verbose_every > 0 {
                eprintln!("bvm: Newton did not converge, L-BFGS from the start");
            }
        }
        match cur {
            Method::Lbfgs | Method::Auto | Method::NewtonOrLbfgs => {
                memory.direction(&p, &mut d);
                ws.project(&mut d, &mut lam_d);
                slope = dotv(&p, &d);
                if !(slope < 0.0) {
                    memory.clear();
                    d.iter_mut().zip(&p).for_each(|(di, pi)| *di = -pi);
                    slope = -gnorm * gnorm;
                }
            }
            Method::Newton => {
                newton_iterations += 1;
                if newton.is_none() {
                    let h = Hessian::new(mesh, &ws.ev);
                    let k = Kkt::new(&h, &ws.ev, nb, ws.bases.as_deref())?;
                    newton = Some((h, k));
                }
                let (hess, kkt) = newton.as_mut().unwrap();
                ws.volumes_jac(mesh, &x);
                hess.assemble(mesh, &ws.ev, &x, 1.0, &lambda);
                slope = f64::NAN;
                for _try in 0..30 {
                    match kkt.solve(hess, &ws.jac, mu, &p, &mut d) {
                        Ok(res) if res < 1e-8 => {
                            ws.project(&mut d, &mut lam_d);
                            let s = dotv(&p, &d);
                            let dn = dotv(&d, &d).sqrt();
                            if s < -1e-12 * gnorm * dn {
                                slope = s;
                                break;
                            }
                        }
                        _ => {}
                    }
                    mu = (mu * 10.0).max(1e-8);
                }
                factorisations = kkt.factorisations;
                if slope.is_nan() {
                    d.iter_mut().zip(&p).for_each(|(di, pi)| *di = -pi);
                    slope = -gnorm * gnorm;
                } else {
                    first_try_full = true;
                }
            }
        }
        let dmax = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let cap = if cur == Method::Lbfgs && memory.is_empty() {
            0.05 * step_cap
        } else {
            0.3 * step_cap
        };
        let mut alpha = if dmax > cap { cap / dmax } else { 1.0 };
        let full = alpha == 1.0 && first_try_full;
        let mut accepted = false;
        let mut lam_t = lambda.clone();
        let mut parts_t = parts;
        let mut n_ls = 0;
        for _ls in 0..60 {
            n_ls += 1;
            xt.iter_mut()
                .zip(x.iter().zip(&d))
                .for_each(|(t, (xi, di))| *t = xi + alpha * di);
            if ws.restore(mesh, &mut xt, &targets, vol_tol, 8).is_err() {
                alpha *= 0.25;
                continue;
            }
            parts_t = ws.ev.energy(mesh, &xt, Some(&mut gt));
            let et = parts_t.total();
            evals += 1;
            pt.copy_from_slice(&gt);
            ws.project(&mut pt, &mut lam_t);
            let slope_t = dotv(&pt, &d);
            let noise = 1e-12 * e.abs().max(1.0);
            let armijo = et <= e + 1e-4 * alpha * slope;
            let in_noise = (alpha * slope).abs() < noise && (et - e).abs() < 10.0 * noise;
            let curvature_ok = slope_t <= 0.9 * slope.abs();
            let gn_t = dotv(&pt, &pt).sqrt();
            let newton_ok = cur == Method::Newton && in_noise && gn_t < gnorm;
            if et.is_finite() && ((armijo && !in_noise) || (in_noise && curvature_ok) || newton_ok)
            {
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if cur == Method::Newton {
            if accepted && full && n_ls == 1 {
                mu = (mu * 0.1).max(1e-10);
            } else if !(accepted && n_ls <= 2) {
                mu = (mu * 10.0).max(1e-8);
            }
        }
        if !accepted {
            fails += 1;
            memory.clear();
            let mut xr = x.clone();
            ws.restore(mesh, &mut xr, &targets, vol_tol, 8)?;
            if fails > 3 + 10 * (cur == Method::Newton) as usize {
                message = format!("not converged: line search failed, gradient norm {gnorm:.3e}");
                break;
            }
            continue;
        }
        fails = 0;
        if cur == Method::Lbfgs {
            memory.push(&xt, &x, &pt, &p);
        }
        std::mem::swap(&mut x, &mut xt);
        std::mem::swap(&mut g, &mut gt);
        std::mem::swap(&mut p, &mut pt);
        lambda.copy_from_slice(&lam_t);
        parts = parts_t;
        e = parts.total();
        gnorm = dotv(&p, &p).sqrt();
        let seconds = clock.elapsed().as_secs_f64();
        if opts.trace {
            trace.push((seconds, e));
        }
        if opts.verbose_every > 0 && iter % opts.verbose_every == 0 {
            eprintln!(
                "bvm level {}  iter {iter:6}  E = {e:.12e}  |p| = {gnorm:.3e}  mu = {mu:.1e}  t = {seconds:.2}s",
                mesh.level,
            );
        }
        let ctl = observer(&Progress {
            iteration: iter,
            energy: e,
            grad_norm: gnorm,
            seconds,
            x: &x,
            projected_gradient: &p,
            method: cur,
        });
        if ctl == Control::Stop {
            message = "stopped by observer".into();
            break;
        }
    }
    let mut xr = x.clone();
    ws.restore(mesh, &mut xr, &targets, vol_tol, 8)?;
    let max_volume_error = ws.vol_error(&targets);
    mesh.x = x;
    let cg_iterations = ws.cg_iterations;
    *reuse = Reuse {
        ws: Some(ws),
        newton,
        key,
    };
    if converged && max_volume_error > vol_tol {
        converged = false;
        message = format!("not converged: volume error {max_volume_error:.3e} above {vol_tol:.1e}");
    }
    Ok(MinimiseReport {
        converged,
        message,
        level: mesh.level,
        n_vertices: mesh.n_vertices(),
        n_facets: mesh.facets.len(),
        iterations: iter,
        energy: e,
        parts,
        initial_energy,
        grad_norm: gnorm,
        max_volume_error,
        pressures: lambda,
        energy_evaluations: evals,
        cg_iterations,
        factorisations,
        newton_iterations,
        method,
        wall_seconds: clock.elapsed().as_secs_f64(),
        trace,
    })
}

/// Richardson (h²) extrapolation of energies at successive refinement levels.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Extrapolation {
    /// E_L per level.
    pub energies: Vec<f64>,
    /// E∞ ≈ E_L − (E_{L−1} − E_L)/3 from the last two levels (None with fewer than two).
    pub extrapolated: Option<f64>,
    /// Error estimate of `extrapolated`: the change of the extrapolation between the last two
    /// pairs of levels when there are three or more, else the size of the correction itself.
    pub error_estimate: Option<f64>,
    /// (E_{L−2} − E_{L−1}) / (E_{L−1} − E_L): about 4 when the h² law holds.
    pub convergence_ratio: Option<f64>,
}

/// Richardson extrapolation of `energies` (level 0 first), assuming errors ∝ h², h halving a level.
pub fn richardson(energies: &[f64]) -> Extrapolation {
    let n = energies.len();
    let ext = |l: usize| energies[l] - (energies[l - 1] - energies[l]) / 3.0;
    let extrapolated = (n >= 2).then(|| ext(n - 1));
    let error_estimate = if n >= 3 {
        Some((ext(n - 1) - ext(n - 2)).abs())
    } else if n == 2 {
        Some(((energies[0] - energies[1]) / 3.0).abs())
    } else {
        None
    };
    let convergence_ratio =
        (n >= 3).then(|| (energies[n - 3] - energies[n - 2]) / (energies[n - 2] - energies[n - 1]));
    Extrapolation {
        energies: energies.to_vec(),
        extrapolated,
        error_estimate,
        convergence_ratio,
    }
}

/// Minimise at level `mesh.level`, then refine and minimise again until `max_level`; returns the
/// report of every level (the mesh ends at `max_level`).
pub fn ladder(
    mesh: &mut BvmMesh,
    max_level: usize,
    opts: &MinimiseOptions,
) -> Result<Vec<MinimiseReport>> {
    if max_level < mesh.level {
        return Err(BvmError::Input(format!(
            "refinement level {max_level} is below the mesh's level {}",
            mesh.level
        )));
    }
    let mut out = Vec::new();
    loop {
        let rep = minimise(mesh, opts)?;
        if opts.verbose_every > 0 {
            eprintln!(
                "bvm level {}: E = {:.12e}, {} iterations, converged = {}",
                rep.level, rep.energy, rep.iterations, rep.converged
            );
        }
        out.push(rep);
        if mesh.level >= max_level {
            break;
        }
        mesh.refine();
    }
    Ok(out)
}
