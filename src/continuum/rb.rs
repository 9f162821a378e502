//! The buckling radius R_B: the unique minimiser of a scene's R_B-dependent tissue energy
//! (`app:verification_mean_field_ico_shells`), and the 1D Brent minimiser it and the solvers use.
//!
//! This sits below [`super::scene`] (which calls [`minimise_rb`] at every evaluation) and below
//! [`super::solve`] and [`super::products`] (which use [`brent_min`]); it imports neither.

use super::{ContinuumError, Result};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentOpt;

struct Scalar<F>(F);

impl<F: Fn(f64) -> f64> CostFunction for Scalar<F> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, x: &f64) -> std::result::Result<f64, argmin::core::Error> {
        Ok((self.0)(*x))
    }
}

/// Brent minimisation of f on [lo, hi] (a bracket of its minimum). Returns (x, f(x)).
pub fn brent_min(f: impl Fn(f64) -> f64, lo: f64, hi: f64, xtol: f64) -> Result<(f64, f64)> {
    let solver = BrentOpt::new(lo, hi).set_tolerance(1.5e-8, xtol);
    let res = Executor::new(Scalar(&f), solver)
        .configure(|s| s.max_iters(200))
        .timer(false)
        .run()
        .map_err(|e| ContinuumError::Solver(format!("Brent minimisation on [{lo}, {hi}]: {e}")))?;
    let st = res.state();
    let x = *st
        .get_best_param()
        .ok_or_else(|| ContinuumError::Solver("Brent returned no point".into()))?;
    Ok((x, st.get_best_cost()))
}

/// The buckling radius minimising the R_B-dependent tissue energy `f(R_B)` on R_B > r0 (unique
/// minimum, `app:verification_mean_field_ico_shells`). Works in u = ln R_B; brackets by doubling
/// steps from the inner edge, where the energy diverges.
///
/// `hint` (e.g. the R_B of a neighbouring grid point) is tried first: if ln R_B ± 0.05 around it
/// brackets the minimum, Brent starts there, which saves most of the bracketing and iterations.
pub fn minimise_rb(f: impl Fn(f64) -> Result<f64>, r0: f64, hint: Option<f64>) -> Result<f64> {
    let g = |u: f64| f(u.exp()).unwrap_or(f64::INFINITY);
    if let Some(r) = hint.filter(|&r| r.is_finite() && r > r0 * 1.2) {
        let (u, w) = (r.ln(), 0.05);
        let (fl, fm, fr) = (g(u - w), g(u), g(u + w));
        if fm.is_finite() && fm < fl && fm < fr {
            let (x, _) = brent_min(g, u - w, u + w, 1e-12)?;
            return Ok(x.exp());
        }
    }
    let (u_lo, mut step) = if r0 > 0.0 {
        (r0.ln(), 0.25)
    } else {
        (f64::NEG_INFINITY, 1.0)
    };
    // Walk outward until the energy rises: then [previous-but-one, current] brackets the minimum.
    let mut u_prev2 = if r0 > 0.0 { u_lo } else { -10.0 };
    let mut u_prev = if r0 > 0.0 { u_lo + step } else { -9.0 };
    let mut f_prev = g(u_prev);
    let mut found = false;
    for _ in 0..80 {
        step *= 2.0;
        let u = u_prev + step;
        let fu = g(u);
        if fu > f_prev && f_prev.is_finite() {
            let (x, _) = brent_min(g, u_prev2.max(u_lo + 1e-14), u, 1e-12)?;
            return Ok(x.exp());
        }
        if !fu.is_finite() && !f_prev.is_finite() {
            // Still inside the divergent region near r0.
        }
        u_prev2 = u_prev;
        u_prev = u;
        f_prev = fu;
        found |= fu.is_finite();
    }
    Err(ContinuumError::Solver(format!(
        "no minimum of the tissue energy in R_B (r0 = {r0}, finite values seen: {found})"
    )))
}
