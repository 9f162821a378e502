//! The defect cell: a frustum of a regular n-gon pyramid (slant height h̃ at the lateral face
//! centres, half opening angle δ/2, apical edge a, basal edge b) with spherical caps on its apical
//! and basal faces (`sec:continuum`, `eq:extrusion_continuum_bubbly_core_energy`).
//!
//! The cap heights follow from the volume constraint V = 1 and Young–Laplace with equal outside
//! pressures, R_a/Γ_a = R_b/Γ_b. One cap is free (a bracketed 1D root); the other takes the smaller
//! root h = R − sqrt(R² − t²). Curvatures c = 1/R = 2h/(t² + h²) are used instead of radii, so that
//! flat caps (c = 0) and whole spheres (t = 0) need no special case.

use super::{Result, infeasible};
use crate::params::{FreeCap, Polygon, Tensions};
use serde::Serialize;
use std::f64::consts::PI;

/// A defect cell: its polygon, its own apical/basal tensions and the tissue's slant height h̃.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DefectCell {
    pub polygon: Polygon,
    pub tensions: Tensions,
    /// Lateral slant height h̃ (the tissue's equilibrium height).
    pub height: f64,
    pub free_cap: FreeCap,
}

/// The solved state of the cell at one (δ/2, a).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CoreState {
    pub half_angle: f64,
    pub a: f64,
    pub b: f64,
    /// Cap heights h_S^a, h_S^b (≥ 0).
    pub h_a: f64,
    pub h_b: f64,
    /// Cap curvatures 1/R_S^a, 1/R_S^b (0 for a flat face).
    pub c_a: f64,
    pub c_b: f64,
    /// Interfacial areas: apical and basal caps (ζ edge² + π h²) and the lateral surface.
    pub area_a: f64,
    pub area_b: f64,
    pub area_lateral: f64,
    /// E_core.
    pub energy: f64,
    /// Total volume (1 up to the root tolerance).
    pub volume: f64,
}

/// Volume of a spherical cap of base radius t and height h: πh(3t² + h²)/6.
pub fn cap_volume(t: f64, h: f64) -> f64 {
    PI * h * (3.0 * t * t + h * h) / 6.0
}

/// Area of a spherical cap of base radius t and height h: π(t² + h²).
pub fn cap_area(t: f64, h: f64) -> f64 {
    PI * (t * t + h * h)
}

/// Curvature 1/R of a cap of base radius t and height h, R = (t² + h²)/(2h); 0 for h = 0.
pub fn cap_curvature(t: f64, h: f64) -> f64 {
    if h == 0.0 {
        0.0
    } else {
        2.0 * h / (t * t + h * h)
    }
}

/// Smaller cap height for base radius t and curvature c: h = R − sqrt(R² − t²), written as
/// t² c / (1 + sqrt(1 − c² t²)) so it has no cancellation for flat caps. None if c t > 1.
pub fn cap_height_smaller(t: f64, c: f64) -> Option<f64> {
    let ct = c * t;
    if ct > 1.0 {
        // A rounding excess of a few ulp at the hemisphere is the hemisphere itself.
        if ct <= 1.0 + 4.0 * f64::EPSILON {
            Some(t)
        } else {
            None
        }
    } else {
        Some(t * ct / (1.0 + (1.0 - ct * ct).sqrt()))
    }
}

/// Absolute tolerances on the free cap height and the volume residual of the root solve.
#[derive(Debug, Clone, Copy)]
struct RootTol {
    x: f64,
    f: f64,
    max_iter: usize,
}

impl roots::Convergency<f64> for RootTol {
    fn is_root_found(&mut self, y: f64) -> bool {
        y.abs() <= self.f
    }
    fn is_converged(&mut self, a: f64, b: f64) -> bool {
        // Also stop at the resolution of f64, where the residual cannot improve any further.
        (a - b).abs() <= self.x || (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs())
    }
    fn is_iteration_limit_reached(&mut self, iter: usize) -> bool {
        iter >= self.max_iter
    }
}

/// Default tolerance of the cap-height root: the absolute volume residual.
pub const CAP_TOL: f64 = 1e-14;

impl DefectCell {
    pub fn new(
        polygon: Polygon,
        tensions: Tensions,
        height: f64,
        free_cap: FreeCap,
    ) -> Result<Self> {
        crate::params::positive("height", height)?;
        Ok(Self {
            polygon,
            tensions,
            height,
            free_cap,
        })
    }

    /// Basal edge b = a + sin(δ/2) h̃/η.
    pub fn basal_edge(&self, half_angle: f64, a: f64) -> f64 {
        a + half_angle.sin() * self.height / self.polygon.eta
    }

    /// Frustum volume h̃ cos(δ/2)/3 · ζ (a² + ab + b²).
    pub fn frustum_volume(&self, half_angle: f64, a: f64) -> f64 {
        let b = self.basal_edge(half_angle, a);
        self.height * half_angle.cos() / 3.0 * self.polygon.zeta * (a * a + a * b + b * b)
    }

    /// Lateral area n h̃ (a + b)/2: n trapezoids of height h̃ at the face centres.
    pub fn lateral_area(&self, half_angle: f64, a: f64) -> f64 {
        let b = self.basal_edge(half_angle, a);
        self.polygon.n as f64 * self.height * (a + b) / 2.0
    }

    /// The vertex line: the largest a at which the frustum alone has volume 1 (h_a = h_b = 0).
    /// None where even a = 0 overfills the cell (δ/2 beyond [`Self::max_half_angle`]) or cos(δ/2) ≤ 0.
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x >= 0)` also rejects NaN, on purpose
    pub fn a_max(&self, half_angle: f64) -> Option<f64> {
        let cos = half_angle.cos();
        if !(half_angle >= 0.0) || cos <= 0.0 {
            return None;
        }
        // 3a² + 3ad + d² = K with d = b − a, K = 3/(ζ h̃ cos).
        let d = half_angle.sin() * self.height / self.polygon.eta;
        let k = 3.0 / (self.polygon.zeta * self.height * cos);
        let disc = 12.0 * k - 3.0 * d * d;
        if d * d > k {
            return None;
        }
        // Root of 3a² + 3da + (d² − K) = 0 in the form without cancellation.
        let c0 = d * d - k; // ≤ 0
        let q = -0.5 * (3.0 * d + disc.max(0.0).sqrt());
        let a = if q != 0.0 { c0 / q } else { 0.0 };
        Some(a.max(0.0))
    }

    /// The half angle at which the vertex line reaches a = 0 (the small face collapses in the VM):
    /// sin²(δ/2) cos(δ/2) = 3η²/(ζ h̃³).
    pub fn max_half_angle(&self) -> f64 {
        let target = 3.0 * self.polygon.eta.powi(2) / (self.polygon.zeta * self.height.powi(3));
        // g(x) = sin²x cos x rises on [0, arctan √2]; beyond its maximum every angle is feasible up to it.
        let x_peak = 2f64.sqrt().atan();
        let g = |x: f64| x.sin().powi(2) * x.cos() - target;
        if g(x_peak) <= 0.0 {
            // sin²x cos x never reaches the target: every angle below π/2 keeps a ≥ 0 feasible.
            return std::f64::consts::FRAC_PI_2;
        }
        let mut tol = RootTol {
            x: 1e-16,
            f: 0.0,
            max_iter: 200,
        };
        roots::find_root_brent(0.0, x_peak, g, &mut tol).unwrap_or(x_peak)
    }

    /// Solve the cap heights at (δ/2, a) with the default tolerance.
    pub fn solve(&self, half_angle: f64, a: f64) -> Result<CoreState> {
        self.solve_with_tol(half_angle, a, CAP_TOL)
    }

    /// Solve the cap heights at (δ/2, a): a bracketed Brent root with absolute tolerance `tol` on
    /// the volume residual, on the branch that joins the vertex line (the smallest free height;
    /// see `first_root`). Err(Infeasible) where no cap pair fills the volume.
    pub fn solve_with_tol(&self, half_angle: f64, a: f64, tol: f64) -> Result<CoreState> {
        if !(half_angle.is_finite() && a.is_finite()) {
            return Err(infeasible("non-finite input", half_angle, a));
        }
        if a < 0.0 || half_angle < 0.0 {
            return Err(infeasible("negative edge or angle", half_angle, a));
        }
        let a_max = self
            .a_max(half_angle)
            .ok_or_else(|| infeasible("no vertex-line point (δ/2 too large)", half_angle, a))?;
        if a > a_max * (1.0 + 1e-14) + 1e-300 {
            return Err(infeasible("above the vertex line", half_angle, a));
        }
        let b = self.basal_edge(half_angle, a);
        let zeta_pi = (self.polygon.zeta / PI).sqrt();
        let (t_a, t_b) = (zeta_pi * a, zeta_pi * b);
        let (gamma_a, gamma_b) = (self.tensions.gamma_a, self.tensions.gamma_b);
        // (free base radius, dependent base radius, c_dep / c_free = Γ_free/Γ_dep).
        let (t_f, t_d, ratio) = match self.free_cap {
            FreeCap::Basal => (t_b, t_a, gamma_b / gamma_a),
            FreeCap::Apical => (t_a, t_b, gamma_a / gamma_b),
        };
        let v_frustum = self.frustum_volume(half_angle, a);
        let deficit = 1.0 - v_frustum;
        // The dependent cap exists iff c_f(h_f) s ≤ 1, s = ratio t_d, c_f(h) = 2h/(t_f² + h²):
        // for all h_f if s ≤ t_f, else outside (h1, h2), the roots of h² − 2 s h + t_f² = 0.
        let s_dep = ratio * t_d;
        let fold = if s_dep > t_f && t_d > 0.0 {
            let h2 = s_dep + ((s_dep - t_f) * (s_dep + t_f)).sqrt();
            Some((t_f * t_f / h2, h2))
        } else {
            None
        };
        // The dependent cap's smaller root t_d ct/(1 + sqrt(1 − ct²)), ct = c_d t_d. Near its
        // hemisphere 1 − ct is taken from the factored quadratic, (h − h1)(h − h2)/(t_f² + h²) or
        // ((h − s)² + (t_f − s)(t_f + s))/(t_f² + h²), so that V keeps full precision there.
        // Rounding may push it below 0 by 1e-12 inside the feasible set; further is infeasible.
        let dep_height_in = |h_f: f64| -> Option<f64> {
            if h_f == 0.0 || t_d == 0.0 {
                return Some(0.0);
            }
            let denom = t_f * t_f + h_f * h_f;
            let ct = 2.0 * s_dep * h_f / denom;
            let num = match fold {
                Some((h1, h2)) => (h_f - h1) * (h_f - h2),
                None => (h_f - s_dep).powi(2) + (t_f - s_dep) * (t_f + s_dep),
            };
            let one_minus = num / denom;
            if one_minus < -1e-12 {
                None
            } else {
                let one_minus = one_minus.max(0.0);
                Some(t_d * ct.min(1.0) / (1.0 + (one_minus * (1.0 + ct)).sqrt()))
            }
        };
        let residual = |h_f: f64| -> f64 {
            match dep_height_in(h_f) {
                Some(h_d) => cap_volume(t_f, h_f) + cap_volume(t_d, h_d) - deficit,
                None => f64::NAN,
            }
        };
        // Where the dependent cap can reach its hemisphere (`fold`), V(h_f) has a square-root
        // singularity at h1, so on [0, h1] the root is taken in the dependent height h_d ∈ [0, t_d]
        // instead: the free cap then stays on its smaller root, below c_f t_f = t_f/s < 1, and
        // V(h_d) is smooth and rising.
        let free_of_dep = |h_d: f64| -> f64 {
            let ct = cap_curvature(t_d, h_d) / ratio * t_f;
            t_f * ct / (1.0 + ((1.0 - ct) * (1.0 + ct)).sqrt())
        };
        let (h_f, h_d) = if deficit <= 0.0 {
            (0.0, 0.0)
        } else if fold.is_some() && t_f > 0.0 {
            // Only the sheet h_f ∈ [0, h1] joins the vertex line; past h1 the dependent cap would
            // need its larger root. (For h_f ≥ h2 it exists again, but that sheet is disconnected
            // from the vertex line and would put a jump into E: infeasible here, as SPEC.md has it.)
            if cap_volume(t_f, free_of_dep(t_d)) + cap_volume(t_d, t_d) < deficit {
                return Err(infeasible(
                    "no cap root: the dependent cap would pass its hemisphere",
                    half_angle,
                    a,
                ));
            }
            let res_d =
                |h_d: f64| cap_volume(t_f, free_of_dep(h_d)) + cap_volume(t_d, h_d) - deficit;
            let h_d = self.root(&res_d, 0.0, t_d, tol, half_angle, a)?;
            (free_of_dep(h_d), h_d)
        } else {
            // The free cap alone holds the deficit at hi, so V(hi) ≥ deficit wherever the
            // dependent cap exists there.
            let hi = (6.0 * deficit / PI)
                .cbrt()
                .min(2.0 * deficit / (PI * t_f * t_f))
                * (1.0 + 1e-12);
            let h_f = self.first_root(&residual, t_f, fold, hi, tol, half_angle, a)?;
            let h_d = dep_height_in(h_f)
                .ok_or_else(|| infeasible("no dependent cap height", half_angle, a))?;
            (h_f, h_d)
        };
        let (h_a, h_b) = match self.free_cap {
            FreeCap::Basal => (h_d, h_f),
            FreeCap::Apical => (h_f, h_d),
        };
        let area_a = cap_area(t_a, h_a);
        let area_b = cap_area(t_b, h_b);
        let area_lateral = self.lateral_area(half_angle, a);
        Ok(CoreState {
            half_angle,
            a,
            b,
            h_a,
            h_b,
            c_a: cap_curvature(t_a, h_a),
            c_b: cap_curvature(t_b, h_b),
            area_a,
            area_b,
            area_lateral,
            energy: e_core(self.tensions, area_a, area_b, area_lateral),
            volume: v_frustum + cap_volume(t_a, h_a) + cap_volume(t_b, h_b),
        })
    }

    fn root(
        &self,
        f: &dyn Fn(f64) -> f64,
        lo: f64,
        hi: f64,
        tol: f64,
        half_angle: f64,
        a: f64,
    ) -> Result<f64> {
        // The volume residual decides: a small cap feeding a strongly curved partner makes V
        // steep in h_f (dV/dh_f ~ 1/t_f²), so a tolerance on h_f alone does not bound |V − 1|.
        let mut conv = RootTol {
            x: 0.0,
            f: tol,
            max_iter: 200,
        };
        roots::find_root_brent(lo, hi, f, &mut conv)
            .map_err(|_| infeasible("cap-height root did not converge", half_angle, a))
    }

    /// The smallest free height h_f in [0, hi] at which the caps fill the deficit (residual 0),
    /// where the dependent cap exists on all of [0, hi] (`fold` None) or, for a free face of zero
    /// base (t_f = 0: the free cap is a whole sphere, c_f = 2/h_f), on [h2, hi] (`fold` =
    /// Some((0, h2))).
    ///
    /// On [0, t_f] both caps grow with h_f, so the residual rises and a root there is unique;
    /// beyond, the dependent cap shrinks again as the free one passes its hemisphere, and the first
    /// sign change on a sampled grid is refined. The smallest root is the one that joins the vertex
    /// line (h_f = 0) continuously.
    #[allow(clippy::too_many_arguments)]
    fn first_root(
        &self,
        residual: &dyn Fn(f64) -> f64,
        t_f: f64,
        fold: Option<(f64, f64)>,
        hi: f64,
        tol: f64,
        half_angle: f64,
        a: f64,
    ) -> Result<f64> {
        // Feasible intervals of h_f (the dependent cap exists), in increasing order.
        let mut intervals: Vec<(f64, f64)> = Vec::with_capacity(2);
        match fold {
            None => intervals.push((0.0, hi)),
            Some((_, h2)) => {
                if h2 < hi {
                    intervals.push((h2, hi));
                }
            }
        }
        for (k, &(lo, up)) in intervals.iter().enumerate() {
            // The rising part: one root at most.
            let mono = if k == 0 && t_f > 0.0 { up.min(t_f) } else { lo };
            if mono > lo {
                let r_mono = residual(mono);
                if r_mono >= 0.0 {
                    return self.root(residual, lo, mono, tol, half_angle, a);
                }
            }
            if up <= mono {
                continue;
            }
            // The rest: first sign change on a grid, then Brent.
            const N: usize = 48;
            let mut x0 = mono;
            let mut r0 = residual(x0);
            for i in 1..=N {
                let x1 = mono + (up - mono) * i as f64 / N as f64;
                let r1 = residual(x1);
                if r0.is_finite() && r1.is_finite() && (r0 <= 0.0) != (r1 <= 0.0) {
                    return self.root(residual, x0, x1, tol, half_angle, a);
                }
                if r0 == 0.0 {
                    return Ok(x0);
                }
                x0 = x1;
                r0 = r1;
            }
        }
        Err(infeasible(
            "no cap root: the dependent cap would pass its hemisphere",
            half_angle,
            a,
        ))
    }

    /// The extruded corner (δ/2, a) = (0, 0): a sphere of volume 1 wrapped by the free face,
    /// E = Γ_free (36π)^{1/3}.
    pub fn extruded_energy(&self) -> f64 {
        let gamma = match self.free_cap {
            FreeCap::Basal => self.tensions.gamma_b,
            FreeCap::Apical => self.tensions.gamma_a,
        };
        gamma * (36.0 * PI).cbrt()
    }
}

/// E_core = Γ_a A_a + Γ_b A_b + ½ Γ_l A_lat with Γ_l = 1
/// (`eq:extrusion_continuum_bubbly_core_energy`; cap areas ζ edge² + π h², lateral n h̃ (a+b)/2).
pub fn e_core(tensions: Tensions, area_a: f64, area_b: f64, area_lateral: f64) -> f64 {
    tensions.gamma_a * area_a + tensions.gamma_b * area_b + 0.5 * area_lateral
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Tissue;
    use approx::assert_relative_eq;

    fn pentagon(gamma: f64) -> DefectCell {
        let t = Tensions::equal(gamma).unwrap();
        DefectCell::new(
            Polygon::pentagon(),
            t,
            Tissue::new(t).height,
            FreeCap::Basal,
        )
        .unwrap()
    }

    #[test]
    fn extruded_corner_is_a_sphere() {
        let cell = pentagon(0.9);
        let s = cell.solve(0.0, 0.0).unwrap();
        assert_relative_eq!(s.energy, 0.9 * (36.0 * PI).cbrt(), max_relative = 1e-12);
        assert_relative_eq!(s.energy, cell.extruded_energy(), max_relative = 1e-12);
        assert!((s.volume - 1.0).abs() < 1e-12);
    }

    #[test]
    fn vertex_line_is_the_flat_frustum() {
        let cell = pentagon(0.65);
        for deg in [0.0, 5.0, 10.0, 20.0] {
            let h = f64::to_radians(deg);
            let a = cell.a_max(h).unwrap();
            assert_relative_eq!(cell.frustum_volume(h, a), 1.0, max_relative = 1e-13);
            let s = cell.solve(h, a).unwrap();
            assert!(s.h_a < 1e-9 && s.h_b < 1e-9, "{s:?}");
        }
        // At Γ = 0.65 the a = 0 frustum never overfills (sin²x cos x stays below 3η²/(ζ h̃³)), so
        // the vertex line only ends at π/2; at Γ = 1 it reaches a = 0 at max_half_angle.
        assert_eq!(cell.max_half_angle(), std::f64::consts::FRAC_PI_2);
        let cell = pentagon(1.0);
        let top = cell.max_half_angle();
        assert!(top < std::f64::consts::FRAC_PI_2);
        assert!(cell.a_max(top).unwrap() < 1e-6);
        assert!(cell.a_max(top + 1e-3).is_none());
    }
}
