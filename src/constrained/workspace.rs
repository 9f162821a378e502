//! The constraint manifold's machinery, built once per topology: the Jacobian's values, the Gram
//! matrix, projection onto the tangent space (p = v − Jᵀλ with (J Jᵀ) λ = J v; λ are the
//! pressures) and Newton restoration x ← x − Jᵀ (J Jᵀ)⁻¹ (V − V₀). With per-point bases the
//! Jacobian is held projected (J P), restoration moves along P Jᵀ and projection first applies P.

use super::gram::Gram;
use super::{Basis, Problem, Result, SolveError, V3};

pub struct Workspace {
    off: Vec<usize>,
    point: Vec<usize>,
    /// ∂V_b/∂x at the pattern's entries (projected with the bases when set), at the last x
    /// evaluated.
    pub jac: Vec<V3>,
    gram: Gram,
    /// V_b at the last x evaluated.
    pub vols: Vec<f64>,
    mu: Vec<f64>,
    rhs: Vec<f64>,
    /// Conjugate-gradient iterations so far.
    pub cg_iterations: usize,
    /// Per point an orthonormal basis of its allowed displacements (None: all free).
    pub bases: Option<Vec<Basis>>,
}

impl Workspace {
    pub fn new(problem: &dyn Problem) -> Self {
        let (off, point) = problem.jacobian_pattern();
        let nb = off.len() - 1;
        let gram = Gram::new(off, point, problem.n_dof() / 3);
        Self {
            jac: vec![[0.0; 3]; point.len()],
            off: off.to_vec(),
            point: point.to_vec(),
            gram,
            vols: vec![0.0; nb],
            mu: vec![0.0; nb],
            rhs: vec![0.0; nb],
            cg_iterations: 0,
            bases: None,
        }
    }

    /// Whether this workspace was built for the problem's Jacobian pattern.
    pub fn fits(&self, problem: &dyn Problem) -> bool {
        let (off, point) = problem.jacobian_pattern();
        self.off == off && self.point == point
    }

    /// Volumes and Jacobian at x (the Jacobian projected when there are bases).
    pub fn volumes_jac(&mut self, problem: &mut dyn Problem, x: &[f64]) {
        problem.constraints(x, &mut self.vols, Some(&mut self.jac));
        if let Some(bases) = &self.bases {
            for (e, j) in self.jac.iter_mut().enumerate() {
                *j = bases[self.point[e]].project(*j);
            }
        }
    }

    /// Fix the bases (None: free) and evaluate the Jacobian and Gram matrix at x with them.
    pub fn set_bases(&mut self, problem: &mut dyn Problem, x: &[f64], bases: Option<Vec<Basis>>) {
        self.bases = bases;
        self.volumes_jac(problem, x);
        self.gram.assemble(&self.jac);
    }

    /// v ← P v (identity without bases).
    pub fn restrict(&self, v: &mut [f64]) {
        if let Some(bases) = &self.bases {
            for (i, b) in bases.iter().enumerate() {
                let w = b.project([v[3 * i], v[3 * i + 1], v[3 * i + 2]]);
                v[3 * i..3 * i + 3].copy_from_slice(&w);
            }
        }
    }

    /// out += s Jᵀ mu.
    pub fn apply_t_add(&self, mu: &[f64], s: f64, out: &mut [f64]) {
        for (b, &m) in mu.iter().enumerate() {
            let f = s * m;
            for e in self.off[b]..self.off[b + 1] {
                let v = self.point[e];
                let j = self.jac[e];
                out[3 * v] += f * j[0];
                out[3 * v + 1] += f * j[1];
                out[3 * v + 2] += f * j[2];
            }
        }
    }

    /// out = J d (one entry per body).
    pub fn apply(&self, d: &[f64], out: &mut [f64]) {
        for b in 0..out.len() {
            let mut s = 0.0;
            for e in self.off[b]..self.off[b + 1] {
                let v = self.point[e];
                let j = self.jac[e];
                s += j[0] * d[3 * v] + j[1] * d[3 * v + 1] + j[2] * d[3 * v + 2];
            }
            out[b] = s;
        }
    }

    /// Newton steps onto V = targets, at most `max_steps`; leaves the Jacobian and Gram matrix
    /// at the final x. Fails when the error does not reach `tol` or stops halving (the caller
    /// then shortens its step).
    pub fn restore(
        &mut self,
        problem: &mut dyn Problem,
        x: &mut [f64],
        targets: &[f64],
        tol: f64,
        max_steps: usize,
    ) -> Result<f64> {
        let mut last = f64::INFINITY;
        for step in 0..=max_steps {
            self.volumes_jac(problem, x);
            let mut err: f64 = 0.0;
            for b in 0..self.vols.len() {
                self.rhs[b] = self.vols[b] - targets[b];
                err = err.max(self.rhs[b].abs());
            }
            if !err.is_finite() {
                return Err(SolveError::NonFiniteVolume);
            }
            self.gram.assemble(&self.jac);
            if err <= tol {
                return Ok(err);
            }
            if step == max_steps || (step > 2 && err > 0.5 * last) {
                // Newton has stopped gaining: the volumes' own rounding (a body of thousands of
                // facets sums to ~1e-12) is reached. Accepted up to 100 × tol (at most 1e-10,
                // what a run's max |V − V₀| is held to): the 200-cell random shell (seed 3,
                // Γ = 1.1, level 1) ended in an error at 1.232e-12 against 1e-12.
                if err <= (100.0 * tol).min(1e-10) {
                    return Ok(err);
                }
                return Err(SolveError::Restore {
                    error: err,
                    steps: step,
                });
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

    /// Bring x onto the targets from an arbitrary start by continuation in the targets (large
    /// initial deviations, e.g. of random shells, would break plain Newton).
    pub fn restore_from_start(
        &mut self,
        problem: &mut dyn Problem,
        x: &mut Vec<f64>,
        targets: &[f64],
        vol_tol: f64,
    ) -> Result<()> {
        let mut start = vec![0.0; targets.len()];
        problem.constraints(x, &mut start, None);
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
            match self.restore(problem, &mut xt, &tg, tol, 40) {
                Ok(_) => {
                    *x = xt;
                    t = tn;
                    dt = (dt * 2.0).min(1.0);
                }
                Err(e) => {
                    dt *= 0.25;
                    if dt < 1e-4 {
                        return Err(SolveError::StartUnreachable(Box::new(e)));
                    }
                }
            }
        }
        Ok(())
    }

    /// Project v onto the tangent space: v − Jᵀ (J Jᵀ)⁻¹ J v; multipliers in `lambda` (warm start
    /// from its content).
    pub fn project(&mut self, v: &mut [f64], lambda: &mut [f64]) {
        self.restrict(v);
        let mut rhs = std::mem::take(&mut self.rhs);
        self.apply(v, &mut rhs);
        self.cg_iterations += self.gram.solve(&rhs, lambda, 1e-14);
        self.rhs = rhs;
        self.apply_t_add(lambda, -1.0, v);
    }

    /// max_b |V_b − target_b| at the last evaluation.
    pub fn vol_error(&self, targets: &[f64]) -> f64 {
        self.vols
            .iter()
            .zip(targets)
            .fold(0.0f64, |m, (v, t)| m.max((v - t).abs()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One body whose "volume" x₀ + x₁ + x₂ is off by ±3e-12, the sign flipping at every
    /// evaluation: Newton gains nothing below that, as on a body whose volume sum rounds.
    struct Wiggly(u32);

    impl Problem for Wiggly {
        fn n_dof(&self) -> usize {
            3
        }
        fn jacobian_pattern(&self) -> (&[usize], &[usize]) {
            (&[0, 1], &[0])
        }
        fn targets(&self) -> Vec<f64> {
            vec![1.0]
        }
        fn energy_grad(&mut self, _x: &[f64], g: &mut [f64]) -> f64 {
            g.iter_mut().for_each(|v| *v = 0.0);
            0.0
        }
        fn constraints(&mut self, x: &[f64], values: &mut [f64], jac: Option<&mut [V3]>) {
            self.0 += 1;
            let sign = if self.0 % 2 == 0 { 1.0 } else { -1.0 };
            values[0] = x[0] + x[1] + x[2] + sign * 3e-12;
            if let Some(j) = jac {
                j[0] = [1.0, 1.0, 1.0];
            }
        }
        fn step_scale(&self, _x: &[f64]) -> f64 {
            1.0
        }
    }

    #[test]
    fn restoration_stalled_at_rounding_level_is_accepted_and_far_above_it_is_not() {
        let mut p = Wiggly(0);
        let mut ws = Workspace::new(&p);
        let mut x = vec![0.5, 0.1, 0.2];
        // Held to 1e-13, below the wiggle: Newton stops gaining within 100 × tol.
        let err = ws.restore(&mut p, &mut x, &[1.0], 1e-13, 8).unwrap();
        assert!(err > 1e-13 && err <= 1e-11, "{err}");
        // Held to 1e-16, the wiggle is far above 100 × tol: still an error.
        let mut x = vec![0.5, 0.1, 0.2];
        assert!(matches!(
            ws.restore(&mut p, &mut x, &[1.0], 1e-16, 8),
            Err(SolveError::Restore { .. })
        ));
    }
}
