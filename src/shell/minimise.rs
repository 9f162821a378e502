//! Energy minimisation at fixed cell volumes V_c = V₀ (every cell, exactly).
//!
//! L-BFGS on the constraint manifold: the gradient is projected onto the tangent space
//! (p = g − Jᵀλ with (J Jᵀ) λ = J g, λ the pressures), the search direction is projected too, and each
//! trial point is pulled back onto the manifold by Newton steps x ← x − Jᵀ (J Jᵀ)⁻¹ (V − V₀). The Gram
//! matrix J Jᵀ is sparse (cells touch only their neighbours) and is solved by Jacobi-preconditioned
//! conjugate gradients. Rigid motions are exact zero modes of E and V, so the projected gradient has
//! no component along them and they never enter the search direction.
//!
//! Near convergence energy differences drop below round-off, so the line search then accepts a step
//! on the directional derivative (a curvature test) instead of on the energy (Armijo).

use super::energy::{VolumeJacobian, energy_grad, volumes_jacobian};
use super::mesh::Shell;
use super::{Result, ShellError};
use crate::lbfgs::{Memory, dotv};
use serde::Serialize;
use std::time::Instant;

/// Settings of [`minimise`].
#[derive(Debug, Clone, PartialEq)]
pub struct MinimiseOptions {
    /// Stop when the Euclidean norm of the projected gradient (over all 6M coordinates) is below this.
    pub tol: f64,
    pub max_iter: usize,
    /// L-BFGS memory.
    pub memory: usize,
    /// Restoration target: max |V − V₀| after every accepted step.
    pub vol_tol: f64,
    /// Wall-clock budget in seconds (None: unlimited).
    pub max_seconds: Option<f64>,
    /// Print progress to stderr every this many iterations (0: silent).
    pub verbose_every: usize,
    /// Give up when the projected-gradient norm has not halved in this many iterations (a minimum
    /// on a collapsed face, where the energy is not differentiable, otherwise runs to the limits).
    pub stall_iter: usize,
}

impl Default for MinimiseOptions {
    fn default() -> Self {
        Self {
            tol: 1e-8,
            max_iter: 200_000,
            memory: 30,
            vol_tol: 1e-12,
            max_seconds: None,
            verbose_every: 0,
            stall_iter: 2000,
        }
    }
}

/// What a minimisation did and where it ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MinimiseReport {
    pub converged: bool,
    /// Why it stopped, in words.
    pub message: String,
    pub iterations: usize,
    pub energy: f64,
    pub initial_energy: f64,
    /// Euclidean norm of the projected gradient at the end.
    pub grad_norm: f64,
    /// max_c |V_c − V₀| at the end.
    pub max_volume_error: f64,
    /// Lagrange multipliers of the volume constraints (∇E = Σ P_c ∇V_c).
    pub pressures: Vec<f64>,
    pub energy_evaluations: usize,
    pub cg_iterations: usize,
    pub wall_seconds: f64,
}

/// The sparse Gram matrix J Jᵀ of the volume gradients, CSR with a fixed pattern.
struct Gram {
    rowptr: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
    diag: Vec<usize>,
    /// (position in `val`, Jacobian entry of row c, Jacobian entry of row d) for each shared vertex.
    terms: Vec<(usize, usize, usize)>,
}

impl Gram {
    fn new(shell: &Shell, jac: &VolumeJacobian) -> Self {
        let n = shell.n_cells();
        let nv = shell.n_vertices();
        let mut vert_entries: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nv];
        for c in 0..n {
            for e in jac.offset[c]..jac.offset[c + 1] {
                vert_entries[jac.vert[e]].push((c, e));
            }
        }
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
        for ents in &vert_entries {
            for &(c, _) in ents {
                for &(d, _) in ents {
                    adj[c].push(d);
                }
            }
        }
        let mut rowptr = vec![0];
        let mut col = Vec::new();
        for a in adj.iter_mut() {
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
        let diag = (0..n).map(|c| pos(c, c)).collect();
        let nnz = col.len();
        Self {
            rowptr,
            col,
            val: vec![0.0; nnz],
            diag,
            terms,
        }
    }

    fn assemble(&mut self, jac: &VolumeJacobian) {
        self.val.iter_mut().for_each(|v| *v = 0.0);
        for &(p, ec, ed) in &self.terms {
            let (a, b) = (jac.val[ec], jac.val[ed]);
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

    /// Jacobi-preconditioned CG for G x = b, warm-started from x; relative residual `rtol`.
    /// Returns the iteration count.
    fn solve(&self, b: &[f64], x: &mut [f64], rtol: f64) -> usize {
        let n = b.len();
        let bn = b.iter().map(|v| v * v).sum::<f64>().sqrt();
        if bn == 0.0 {
            x.iter_mut().for_each(|v| *v = 0.0);
            return 0;
        }
        let dinv: Vec<f64> = self.diag.iter().map(|&p| 1.0 / self.val[p]).collect();
        let mut r = vec![0.0; n];
        self.mul(x, &mut r);
        for i in 0..n {
            r[i] = b[i] - r[i];
        }
        let mut z: Vec<f64> = (0..n).map(|i| r[i] * dinv[i]).collect();
        let mut p = z.clone();
        let mut rz: f64 = (0..n).map(|i| r[i] * z[i]).sum();
        let mut q = vec![0.0; n];
        for it in 0..(10 * n + 100) {
            let rn = r.iter().map(|v| v * v).sum::<f64>().sqrt();
            if rn <= rtol * bn {
                return it;
            }
            self.mul(&p, &mut q);
            let pq: f64 = (0..n).map(|i| p[i] * q[i]).sum();
            if pq <= 0.0 {
                return it;
            }
            let alpha = rz / pq;
            for i in 0..n {
                x[i] += alpha * p[i];
                r[i] -= alpha * q[i];
                z[i] = r[i] * dinv[i];
            }
            let rz_new: f64 = (0..n).map(|i| r[i] * z[i]).sum();
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..n {
                p[i] = z[i] + beta * p[i];
            }
        }
        10 * n + 100
    }
}

/// Working state: Jacobian, Gram matrix and scratch of one shell.
pub struct Workspace {
    jac: VolumeJacobian,
    gram: Gram,
    vols: Vec<f64>,
    mu: Vec<f64>,
    rhs: Vec<f64>,
    pub cg_iterations: usize,
}

impl Workspace {
    pub fn new(shell: &Shell) -> Self {
        let jac = VolumeJacobian::new(shell);
        let gram = Gram::new(shell, &jac);
        let n = shell.n_cells();
        Self {
            jac,
            gram,
            vols: vec![0.0; n],
            mu: vec![0.0; n],
            rhs: vec![0.0; n],
            cg_iterations: 0,
        }
    }

    /// Newton steps onto V = targets; the Jacobian and Gram matrix are left evaluated at the final x.
    /// Returns the final max |V − target| or an error if it does not get below `tol`.
    fn restore(
        &mut self,
        shell: &Shell,
        x: &mut [f64],
        targets: &[f64],
        tol: f64,
        max_steps: usize,
    ) -> Result<f64> {
        let mut last = f64::INFINITY;
        for step in 0..=max_steps {
            volumes_jacobian(shell, x, &mut self.jac, &mut self.vols);
            let mut err: f64 = 0.0;
            for c in 0..self.vols.len() {
                self.rhs[c] = self.vols[c] - targets[c];
                err = err.max(self.rhs[c].abs());
            }
            if !err.is_finite() {
                return Err(ShellError::Restore("non-finite volume".into()));
            }
            self.gram.assemble(&self.jac);
            if err <= tol {
                return Ok(err);
            }
            // Diverging or stalled Newton: give up, the caller shortens the step.
            if step == max_steps || (step > 2 && err > 0.5 * last) {
                return Err(ShellError::Restore(format!(
                    "max |V - V0| = {err:.3e} after {step} Newton steps"
                )));
            }
            last = err;
            self.mu.iter_mut().for_each(|v| *v = 0.0);
            self.cg_iterations += self.gram.solve(&self.rhs, &mut self.mu, 1e-14);
            self.jac.apply_t_add(&self.mu, -1.0, x);
        }
        unreachable!()
    }

    /// Project v onto the tangent space at the current Jacobian: v − Jᵀ (J Jᵀ)⁻¹ J v; returns the
    /// multipliers in `lambda` (warm start from its content).
    fn project(&mut self, v: &mut [f64], lambda: &mut [f64]) {
        self.jac.apply(v, &mut self.rhs);
        self.cg_iterations += self.gram.solve(&self.rhs, lambda, 1e-14);
        self.jac.apply_t_add(lambda, -1.0, v);
    }

    /// Max |V − V0| at the last evaluation.
    fn vol_error(&self, v0: f64) -> f64 {
        self.vols.iter().fold(0.0f64, |m, v| m.max((v - v0).abs()))
    }
}

/// Smallest apical or basal polygon area at x (a collapsed face signals a non-smooth minimum).
pub fn smallest_face_area(shell: &Shell, x: &[f64]) -> f64 {
    let mut amin = f64::INFINITY;
    for c in 0..shell.n_cells() {
        for f in [shell.apical_face(c), shell.basal_face(c)] {
            amin = amin.min(super::energy::face_area(x, &f, 1.0, None));
        }
    }
    amin
}

/// Bring the shell onto the constraint manifold from an arbitrary start (continuation in the
/// target volumes, so large initial deviations, e.g. of random shells, do not break Newton).
pub fn restore_volumes(shell: &mut Shell, ws: &mut Workspace, vol_tol: f64) -> Result<f64> {
    let v0 = shell.target_volume;
    let start = super::energy::volumes(shell);
    let mut x = shell.x.clone();
    let mut t: f64 = 0.0;
    let mut dt: f64 = 1.0;
    while t < 1.0 {
        let tn = (t + dt).min(1.0);
        let targets: Vec<f64> = start.iter().map(|&v| v + tn * (v0 - v)).collect();
        let mut xt = x.clone();
        let tol = if tn >= 1.0 { vol_tol } else { 1e-6 };
        match ws.restore(shell, &mut xt, &targets, tol, 40) {
            Ok(_) => {
                x = xt;
                t = tn;
                dt = (dt * 2.0).min(1.0);
            }
            Err(e) => {
                dt *= 0.25;
                if dt < 1e-4 {
                    return Err(ShellError::Restore(format!(
                        "cannot reach the target volumes from the start: {e}"
                    )));
                }
            }
        }
    }
    shell.x = x;
    Ok(ws.vol_error(v0))
}

/// Minimise the energy of `shell` at V_c = target_volume for every cell; updates `shell.x`.
/// Never reports `converged` unless the projected-gradient norm is below `opts.tol` and the volume
/// error is below `opts.vol_tol` (≤ 1e-10).
pub fn minimise(shell: &mut Shell, opts: &MinimiseOptions) -> Result<MinimiseReport> {
    if !(opts.tol > 0.0) || !opts.tol.is_finite() {
        return Err(ShellError::Input(format!(
            "tolerance must be a finite number > 0, got {}",
            opts.tol
        )));
    }
    let clock = Instant::now();
    let n = shell.n_cells();
    let ndof = shell.x.len();
    let v0 = shell.target_volume;
    let vol_tol = opts.vol_tol.min(1e-10);
    let mut ws = Workspace::new(shell);
    restore_volumes(shell, &mut ws, vol_tol)?;
    let targets = vec![v0; n];
    let mut x = shell.x.clone();
    let mut g = vec![0.0; ndof];
    let mut e = energy_grad(shell, &x, &mut g);
    let initial_energy = e;
    let mut evals = 1usize;
    // The workspace's Jacobian is at x (restore leaves it there).
    let mut lambda = vec![0.0; n];
    let mut p = g.clone();
    ws.project(&mut p, &mut lambda);
    let mut gnorm = dotv(&p, &p).sqrt();
    let mut memory = Memory::new(opts.memory);
    let mut d = vec![0.0; ndof];
    let mut message;
    let mut converged = false;
    let mut iter = 0usize;
    let mut lam_d = vec![0.0; n];
    let mut fails = 0usize;
    // Typical edge length, to cap the first step.
    let step_cap = {
        let l = &shell.laterals[0];
        let a = shell.pos(shell.apical(l.corners[0]));
        let b = shell.pos(shell.apical(l.corners[1]));
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let (mut best, mut best_iter) = (gnorm, 0usize);
    loop {
        if gnorm < 0.5 * best {
            best = gnorm;
            best_iter = iter;
        }
        if gnorm >= opts.tol && iter - best_iter > opts.stall_iter.max(1) {
            let amin = smallest_face_area(shell, &x);
            message = format!(
                "not converged: stalled, gradient norm {gnorm:.3e} has not halved in {} iterations (smallest apical/basal face area {amin:.2e}{})",
                opts.stall_iter,
                if amin < 1e-3 {
                    ": a face has collapsed, the minimum is not smooth"
                } else {
                    ""
                }
            );
            break;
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
        memory.direction(&p, &mut d);
        ws.project(&mut d, &mut lam_d);
        let mut slope = dotv(&p, &d);
        if !(slope < 0.0) {
            memory.clear();
            d.iter_mut().zip(&p).for_each(|(di, pi)| *di = -pi);
            slope = -gnorm * gnorm;
        }
        let dmax = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let cap = if memory.is_empty() {
            0.05 * step_cap
        } else {
            0.3 * step_cap
        };
        let mut alpha = if dmax * 1.0 > cap { cap / dmax } else { 1.0 };
        let mut accepted = false;
        let mut xt = vec![0.0; ndof];
        let mut gt = vec![0.0; ndof];
        let mut pt = vec![0.0; ndof];
        let mut lam_t = lambda.clone();
        let mut et = e;
        for _ls in 0..60 {
            xt.iter_mut()
                .zip(x.iter().zip(&d))
                .for_each(|(t, (xi, di))| *t = xi + alpha * di);
            if ws.restore(shell, &mut xt, &targets, vol_tol, 8).is_err() {
                alpha *= 0.25;
                continue;
            }
            et = energy_grad(shell, &xt, &mut gt);
            evals += 1;
            pt.copy_from_slice(&gt);
            ws.project(&mut pt, &mut lam_t);
            let slope_t = dotv(&pt, &d);
            let noise = 1e-12 * e.abs().max(1.0);
            let armijo = et <= e + 1e-4 * alpha * slope;
            let in_noise = (alpha * slope).abs() < noise && (et - e).abs() < 10.0 * noise;
            let curvature_ok = slope_t <= 0.9 * slope.abs();
            if et.is_finite() && ((armijo && !in_noise) || (in_noise && curvature_ok)) {
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            fails += 1;
            // Retry once from steepest descent with a fresh memory before giving up.
            memory.clear();
            // Restore the workspace to x.
            let mut xr = x.clone();
            ws.restore(shell, &mut xr, &targets, vol_tol, 8)?;
            if fails > 3 {
                message = format!("not converged: line search failed, gradient norm {gnorm:.3e}");
                break;
            }
            continue;
        }
        fails = 0;
        // L-BFGS pair from the accepted step.
        memory.push(&xt, &x, &pt, &p);
        std::mem::swap(&mut x, &mut xt);
        std::mem::swap(&mut g, &mut gt);
        std::mem::swap(&mut p, &mut pt);
        lambda.copy_from_slice(&lam_t);
        e = et;
        gnorm = dotv(&p, &p).sqrt();
        if opts.verbose_every > 0 && iter % opts.verbose_every == 0 {
            eprintln!(
                "iter {iter:6}  E = {e:.12e}  |p| = {gnorm:.3e}  alpha = {alpha:.2e}  t = {:.2}s",
                clock.elapsed().as_secs_f64()
            );
        }
    }
    // Final state: the workspace holds the Jacobian at the last accepted x.
    let mut xr = x.clone();
    ws.restore(shell, &mut xr, &targets, vol_tol, 8)?;
    let max_volume_error = ws.vol_error(v0);
    shell.x = x;
    if converged && max_volume_error > vol_tol {
        converged = false;
        message = format!("not converged: volume error {max_volume_error:.3e} above {vol_tol:.1e}");
    }
    Ok(MinimiseReport {
        converged,
        message,
        iterations: iter,
        energy: e,
        initial_energy,
        grad_norm: gnorm,
        max_volume_error,
        pressures: lambda,
        energy_evaluations: evals,
        cg_iterations: ws.cg_iterations,
        wall_seconds: clock.elapsed().as_secs_f64(),
    })
}
