//! The mean-field tissue around the defect cell (`app:mean_field_energies`): a spherical-arc ring
//! ("cap segment") from the cut-out radius r0 to the buckling radius R_B, then a cone.
//!
//! One function per energy term; each names the paper's equation and our erratum where there is one.

use super::{ContinuumError, Result};
use crate::params::{BndryFaces, Formulas, Polygon};
use serde::Serialize;
use std::f64::consts::PI;

/// The cap arc f(r) = R0 − sqrt(R0² − (ρ + r)²) on r0 ≤ r ≤ R_B. Its slope angle is δ/2 at r0 and
/// θ_B = π/2 − γ/2 at R_B: (ρ + r0)/R0 = sin(δ/2), (ρ + R_B)/R0 = cos(γ/2) = sin θ_B.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CapArc {
    pub r0: f64,
    pub r_b: f64,
    /// Slope angle at r0: the defect's half opening angle δ/2.
    pub half_angle: f64,
    /// Slope angle at R_B: θ_B = π/2 − γ/2.
    pub theta_b: f64,
    /// Meridional radius of curvature R0 > 0.
    pub radius: f64,
    /// Radial offset ρ (any sign).
    pub rho: f64,
}

impl CapArc {
    /// The arc through the two slope conditions. Needs 0 ≤ r0 < R_B and 0 ≤ δ/2 < θ_B < π/2.
    pub fn new(r0: f64, r_b: f64, half_angle: f64, theta_b: f64) -> Result<Self> {
        if !(r0 >= 0.0 && r_b > r0 && r_b.is_finite()) {
            return Err(ContinuumError::Domain(format!(
                "cap ring needs 0 <= r0 < R_B, got r0 = {r0}, R_B = {r_b}"
            )));
        }
        if !(half_angle >= 0.0 && half_angle < theta_b && theta_b < PI / 2.0) {
            return Err(ContinuumError::Domain(format!(
                "cap arc needs 0 <= δ/2 < π/2 − γ/2 < π/2, got δ/2 = {:.6}°, π/2 − γ/2 = {:.6}°",
                half_angle.to_degrees(),
                theta_b.to_degrees()
            )));
        }
        // sin θ_B − sin(δ/2) = 2 cos((θ_B+δ/2)/2) sin((θ_B−δ/2)/2), free of cancellation.
        let dsin =
            2.0 * (0.5 * (theta_b + half_angle)).cos() * (0.5 * (theta_b - half_angle)).sin();
        let radius = (r_b - r0) / dsin;
        let rho = radius * half_angle.sin() - r0;
        Ok(Self {
            r0,
            r_b,
            half_angle,
            theta_b,
            radius,
            rho,
        })
    }

    /// ∫ dθ / r(θ) over the arc, r(θ) = R0 sin θ − ρ: the ρ² part of the mean-curvature integral,
    /// since dr / sqrt(R0² − (ρ+r)²) = dθ. Closed form in t = tan(θ/2), written through
    /// φ(w) = artanh(√w)/√w (w = A v² ≥ 0, A = R0² − ρ²) or its continuation atan2 (A < 0), so that
    /// the A → 0 limit has no cancellation. This is the paper's artanh (really arcoth) branch for
    /// ρ² < R0² and the arcsin branch for ρ² > R0², in one formula.
    pub fn inverse_radius_integral(&self) -> f64 {
        let (r, rho) = (self.radius, self.rho);
        let t1 = (0.5 * self.half_angle).tan();
        let t2 = (0.5 * self.theta_b).tan();
        // A = R0² − ρ² = (R0 − ρ)(R0 + ρ) with R0 − ρ = R0 (1 − sin(δ/2)) + r0 and
        // 1 − sin x = cos²x/(1 + sin x): no cancellation as ρ → +R0 (δ/2 → π/2).
        let (sin1, cos1) = self.half_angle.sin_cos();
        let a = (r * cos1 * cos1 / (1.0 + sin1) + self.r0) * (r + rho);
        // t2 − t1 = sin((θ_B − δ/2)/2) / (cos(δ/4) cos(θ_B/2)), accurate when the arc is short.
        let dt = (0.5 * (self.theta_b - self.half_angle)).sin()
            / ((0.5 * self.half_angle).cos() * (0.5 * self.theta_b).cos());
        // R0 (t1 + t2) − ρ (1 + t1 t2) with ρ = R0 sin(δ/2) − r0 simplifies to
        // R0 (t2 − t1) cos(δ/2) + r0 (1 + t1 t2): no cancellation as R0 → ∞ (δ/2 → θ_B).
        let neg_dn = r * dt * self.half_angle.cos() + self.r0 * (1.0 + t1 * t2);
        if a >= 0.0 {
            let v = dt / neg_dn;
            let w = a * v * v;
            if w < 0.5 {
                return 2.0 * v * artanh_over(w);
            }
            // Near w = 1 (r0 → 0, a log singularity of ∫dθ/r at r0) 1 − w cancels; in closed form
            // neg_dn² − A dt² = r0 [2 R0 dt (1 − t1 t2) + r0 ((1 + t1 t2)² + dt²)], and
            // artanh √w = ln(1 + √w) − ½ ln(1 − w).
            let one_minus_w = self.r0
                * (2.0 * r * dt * (1.0 - t1 * t2) + self.r0 * ((1.0 + t1 * t2).powi(2) + dt * dt))
                / (neg_dn * neg_dn);
            let sw = w.sqrt();
            2.0 * v / sw * (sw.ln_1p() - 0.5 * one_minus_w.ln())
        } else {
            let sigma = (-a).sqrt();
            2.0 / sigma * (sigma * dt).atan2(neg_dn)
        }
    }
}

/// φ(w) = artanh(√w)/√w for 0 ≤ w < 1 (series near 0).
fn artanh_over(w: f64) -> f64 {
    if w < 1e-4 {
        1.0 + w * (1.0 / 3.0 + w * (1.0 / 5.0 + w * (1.0 / 7.0 + w / 9.0)))
    } else {
        let s = w.sqrt();
        s.atanh() / s
    }
}

/// E_mean = κ/2 ∫ H² dS over the cap ring (`eq:extrusion_mean_bending_energy_cap`),
/// H = 2/R0 + ρ/(r R0). Evaluated as κπ [4 (cos(δ/2) − sin(γ/2)) + (ρ²/R0) ∫dθ/r].
///
/// ERRATUM: the ρ² term is ρ²/(R0 sqrt(R0² − ρ²)) · arcoth(...); the printed form lacks the 1/R0
/// (and its artanh argument exceeds 1). `Formulas::Printed` keeps the printed ρ² prefactor.
pub fn e_mean(kappa: f64, arc: &CapArc, formulas: Formulas) -> f64 {
    kappa * PI * (e_mean_sphere_part(arc) + e_mean_rho_part(arc, formulas))
}

/// The spherical part of E_mean/(κπ): 4 (cos(δ/2) − cos θ_B). Independent of R_B.
pub fn e_mean_sphere_part(arc: &CapArc) -> f64 {
    4.0 * cos_difference(arc.half_angle, arc.theta_b)
}

/// cos x − cos y = 2 sin((y + x)/2) sin((y − x)/2): no cancellation when x → y (δ/2 → θ_B).
fn cos_difference(x: f64, y: f64) -> f64 {
    2.0 * (0.5 * (y + x)).sin() * (0.5 * (y - x)).sin()
}

/// The ρ² part of E_mean/(κπ): (ρ²/R0) ∫dθ/r (corrected) or ρ² ∫dθ/r (printed).
pub fn e_mean_rho_part(arc: &CapArc, formulas: Formulas) -> f64 {
    if arc.rho * arc.rho == 0.0 {
        // Also when ρ² underflows: the integral grows only like ln(1/r0) as the ring closes.
        return 0.0;
    }
    let i = arc.inverse_radius_integral();
    match formulas {
        Formulas::Corrected => arc.rho * arc.rho / arc.radius * i,
        Formulas::Printed => arc.rho * arc.rho * i,
    }
}

/// E_Gauss = 2π κ_G [cos(δ/2) − sin(γ/2)] (`eq:extrusion_gauss_bending_energy_cap`, Gauss–Bonnet
/// over the ring), with sin(γ/2) = cos θ_B.
pub fn e_gauss(kappa_g: f64, half_angle: f64, theta_b: f64) -> f64 {
    2.0 * PI * kappa_g * cos_difference(half_angle, theta_b)
}

/// Cone slope f1_cone = [1/(1 − s/2π)² − 1]^{1/2} = [1/(1 − q_s)² − 1]^{1/2}: a cone whose base
/// circumference is that of a disc with a wedge s = 2π q_s removed. Needs 0 ≤ q_s < 1.
pub fn cone_slope(q_s: f64) -> f64 {
    // 1/(1 − q)² − 1 = q (2 − q)/(1 − q)², without the cancellation of the printed form as q → 0.
    (q_s * (2.0 - q_s)).max(0.0).sqrt() / (1.0 - q_s)
}

/// Outer slope angle θ_B = π/2 − γ/2 of the cone: sin(γ/2) = 1 − q_s, i.e. θ_B = arccos(1 − q_s).
pub fn cone_outer_angle(q_s: f64) -> f64 {
    // cos θ = 1 − 2 sin²(θ/2) = 1 − q_s: θ = 2 arcsin(sqrt(q_s/2)), accurate as q_s → 0.
    2.0 * (0.5 * q_s).sqrt().asin()
}

/// E_cone = P πκ log(R/R_B) (`eq:extrusion_bending_energy_cone`) with the log R term dropped (a
/// constant in energy differences): −P πκ ln R_B.
///
/// ERRATUM: P = f1²/sqrt(1 + f1²) (quadrature of κ/2 H² dS on the cone; → s for small s, Seung–Nelson);
/// the printed P = f1/sqrt(1 + f1²) is kept as `Formulas::Printed`.
pub fn e_cone(kappa: f64, q_s: f64, r_b: f64, formulas: Formulas) -> f64 {
    -cone_prefactor(q_s, formulas) * PI * kappa * r_b.ln()
}

/// P of [`e_cone`].
pub fn cone_prefactor(q_s: f64, formulas: Formulas) -> f64 {
    let f1 = cone_slope(q_s);
    match formulas {
        Formulas::Corrected => f1 * f1 / (1.0 + f1 * f1).sqrt(),
        Formulas::Printed => f1 / (1.0 + f1 * f1).sqrt(),
    }
}

/// Δs = q_s − (1 − 1/sqrt(1 + f1²)) with f1 = tan(δ/2), i.e. q_s − (1 − cos(δ/2))
/// (`eq:extrusion_delta_s_with_pentagon`). Zero at δ/2 = arccos(1 − q_s) (≈ 33.56° for a pentagon,
/// not π/6 as printed).
pub fn delta_s(q_s: f64, half_angle: f64) -> f64 {
    // 1 − cos x = 2 sin²(x/2), without cancellation for small angles.
    q_s - 2.0 * (0.5 * half_angle).sin().powi(2)
}

/// The ring bracket (R_B² − r0²)/8 − ½ R_B² r0²/(R_B² − r0²) ln²(R_B/r0) of E_stretch: r0² g(x),
/// x = ln(R_B/r0), with a Taylor series of g for small x (the two terms cancel to O(x³)).
pub fn stretch_ring_factor(r0: f64, r_b: f64) -> f64 {
    if r0 == 0.0 {
        return r_b * r_b / 8.0;
    }
    // ln R_B − ln r0, not ln(R_B/r0): the ratio overflows for a subnormal r0 (a collapsed core).
    let x = r_b.ln() - r0.ln();
    if x < 0.1 {
        // g(x) = x³/12 + x⁴/12 + 7x⁵/180 + x⁶/90 + x⁷/378 + x⁸/1260 + 13x⁹/56700 + x¹⁰/28350
        //        + x¹¹/935550 + x¹²/935550 + 901x¹³/1277025750 + …
        const C: [f64; 11] = [
            1.0 / 12.0,
            1.0 / 12.0,
            7.0 / 180.0,
            1.0 / 90.0,
            1.0 / 378.0,
            1.0 / 1260.0,
            13.0 / 56700.0,
            1.0 / 28350.0,
            1.0 / 935550.0,
            1.0 / 935550.0,
            901.0 / 1277025750.0,
        ];
        let poly = C.iter().rev().fold(0.0, |acc, c| acc * x + c);
        return r0 * r0 * x * x * x * poly;
    }
    // R_B² r0²/(R_B² − r0²) = r0² (1 + e)/e with e = (R_B/r0)² − 1, written as r0² (1 + 1/e) so that
    // it stays finite when e overflows; (R_B² − r0²)/8 is then the dominant, finite (or +∞) part.
    let e = (2.0 * x).exp_m1();
    (r_b * r_b - r0 * r0) / 8.0 - 0.5 * (r0 * x).powi(2) * (1.0 + 1.0 / e)
}

/// E_stretch = πY sqrt(1 + f1²) Δs² [(R_B² − r0²)/8 − ½ R_B² r0²/(R_B² − r0²) ln²(R_B/r0)]
/// (`eq:extrusion_stretching_energy_cap`), f1 = tan(δ/2): an annulus with a disclination of
/// strength 2πΔs and stress-free inner and outer edges, on a cone of slope f1.
pub fn e_stretch(young: f64, q_s: f64, half_angle: f64, r0: f64, r_b: f64) -> f64 {
    let ds = delta_s(q_s, half_angle);
    if ds == 0.0 {
        // No mismatch, no stress, at any ring size (avoids 0 · ∞ for huge rings).
        return 0.0;
    }
    PI * young / half_angle.cos() * ds * ds * stretch_ring_factor(r0, r_b)
}

/// E_bndry = m h̃/4 (2a + h̃ sin(δ/2)/η) − π r0 h̃ (`eq:extrusion_boundary_defect_energy`): the
/// defect's other half of its lateral energy, less the mean field's lateral energy along a circular
/// cut-out of radius r0 and slant h̃. The face count m is the printed 5 under [`BndryFaces::Five`] and
/// the polygon's n under [`BndryFaces::N`] (default, SPEC.md's reading; the two agree for n = 5).
/// η is the polygon's own in either reading.
pub fn e_bndry(
    polygon: &Polygon,
    faces: BndryFaces,
    height: f64,
    a: f64,
    half_angle: f64,
    r0: f64,
) -> f64 {
    let m = faces.count(polygon.n) as f64;
    m * height / 4.0 * (2.0 * a + height / polygon.eta * half_angle.sin()) - PI * r0 * height
}

/// E_line = n τ a (`eq:line_tension_energy`): apical (luminal) line tension on the defect's edges.
pub fn e_line(n: u32, tau: f64, a: f64) -> f64 {
    n as f64 * tau * a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delta_s_vanishes_at_arccos_five_sixths() {
        let x = (5.0f64 / 6.0).acos();
        assert!(delta_s(1.0 / 6.0, x).abs() < 1e-15);
        assert!((x.to_degrees() - 33.557).abs() < 1e-3);
        assert!(delta_s(1.0 / 6.0, PI / 6.0).abs() > 1e-3);
    }

    #[test]
    fn inverse_radius_integral_has_the_log_singularity_of_a_closing_ring() {
        // r(θ) ≈ r0 + R0 cos(δ/2) (θ − δ/2) near the inner edge: ∫dθ/r grows by
        // ln 10/(R0 cos(δ/2)) per decade of r0 as r0 → 0, and stays finite down to subnormal r0.
        let (r_b, d, th) = (2.0, 0.3, 0.9);
        let at = |r0: f64| CapArc::new(r0, r_b, d, th).unwrap();
        for r0 in [1e-100, 1e-200, 1e-300] {
            let (a, b) = (at(r0), at(r0 / 10.0));
            let step = b.inverse_radius_integral() - a.inverse_radius_integral();
            let want = 10f64.ln() / (a.radius * d.cos());
            assert!((step - want).abs() < 1e-9 * want, "{r0}: {step} vs {want}");
        }
        assert!(at(5e-324).inverse_radius_integral().is_finite());
        // The w ≥ 0.5 form joins the artanh form (w = A (t2 − t1)²/dn²).
        let mut near_one = 0;
        for r0 in [1e-6, 1e-3, 0.05, 0.1, 0.2, 0.4] {
            let a = at(r0);
            let i = a.inverse_radius_integral();
            let (t1, t2) = ((0.5 * d).tan(), (0.5 * th).tan());
            let rho = a.rho;
            let big_a = a.radius * a.radius - rho * rho;
            let dn = a.radius * (t1 + t2) - rho * (1.0 + t1 * t2);
            let w = big_a * (t2 - t1).powi(2) / (dn * dn);
            near_one += (w >= 0.5) as usize;
            let direct = 2.0 / big_a.sqrt() * (big_a.sqrt() * (t2 - t1) / dn).atanh();
            assert!(
                (i - direct).abs() < 1e-9 * direct.abs(),
                "{r0} (w {w}): {i} vs {direct}"
            );
        }
        assert!(near_one >= 3, "only {near_one} points with w ≥ 0.5");
    }

    #[test]
    fn ring_factor_of_a_collapsed_core_is_the_disc() {
        // r0 → 0 tends to the disc's R_B²/8, also when R_B/r0 overflows (subnormal r0).
        for r0 in [1e-12, 1e-200, 1e-300, 5e-324] {
            let v = stretch_ring_factor(r0, 1.5);
            assert!((v - 1.5f64.powi(2) / 8.0).abs() < 1e-12, "{r0}: {v}");
        }
    }

    #[test]
    fn ring_factor_series_joins_the_direct_form() {
        for &x in &[0.0999999, 0.1, 0.1000001] {
            let r_b: f64 = f64::exp(x);
            let direct = {
                let (rb2, r02) = (r_b * r_b, 1.0);
                (rb2 - r02) / 8.0 - 0.5 * rb2 * r02 / (rb2 - r02) * x * x
            };
            let v = stretch_ring_factor(1.0, r_b);
            assert!(
                ((v - direct) / direct).abs() < 1e-11,
                "{x}: {v} vs {direct}"
            );
        }
    }
}
