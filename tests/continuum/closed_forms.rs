//! Every closed form of the continuum calculator against an independent computation, at ≥ 200
//! seeded random points per closed form (per branch for E_mean), ≤ 1e-10 relative.
//!
//! - E_mean, E_Gauss: adaptive quadrature of κ/2 ∫H² dS and κ_G ∫K dS over the arc
//!   f(r) = R0 − sqrt(R0² − (ρ + r)²), with the curvatures from f' and f'' (general surface of
//!   revolution), not from the closed form's H = 2/R0 + ρ/(r R0).
//! - E_cone: quadrature on a cone whose slope comes from the circumference deficit.
//! - E_stretch: RK4 shooting solve of `eq:extrusion_euler_lagrange_radial_position_w` with
//!   σ_rr(r0) = σ_rr(R_B) = 0, energy density integrated along the solution.
//! - Caps: divergence-theorem quadrature over the spherical surface; frustum: an explicit
//!   polyhedron built from vertex coordinates.
//!
//! Run with `-- --nocapture` to see the worst error of each check.

use crate::common as continuum_common;

use bubbly::continuum::core::{
    DefectCell, cap_area, cap_curvature, cap_height_smaller, cap_volume,
};
use bubbly::continuum::tissue::{self, CapArc};
use bubbly::params::{BndryFaces, Formulas, FreeCap, Polygon, Tensions, Tissue};
use continuum_common::{Quad, Rng, Worst, frustum_polyhedron, rel, revolution_curvatures, rk4};
use std::f64::consts::{FRAC_PI_2, PI};

const TOL: f64 = 1e-10;

// ---------------------------------------------------------------------------------------------
// The cap arc: quadrature of the bending energies
// ---------------------------------------------------------------------------------------------

/// The arc's r(θ) and the integrand pieces at slope angle θ: r = r0 + R0 (sin θ − sin(δ/2)),
/// written through a product so that it stays accurate for R0 → ∞. f' and f'' are those of
/// f(r) = R0 − sqrt(R0² − u²), u = ρ + r = R0 sin θ, with sqrt(R0² − u²) = R0 cos θ evaluated
/// directly (R0 − u would cancel near θ = π/2).
struct ArcPoint {
    r: f64,
    fp: f64,
    fpp: f64,
    /// dS/dθ = 2π r sqrt(1 + f'²) dr/dθ, dr/dθ = R0 cos θ.
    ds_dtheta: f64,
}

/// The argument is the offset τ = θ − δ/2 (not θ): on short arcs (δ/2 → θ_B) the nodes θ would be
/// quantised to ulp(θ), a visible fraction of the arc.
fn arc_point(arc: &CapArc, tau: f64) -> ArcPoint {
    let (r0, big_r, d) = (arc.r0, arc.radius, arc.half_angle);
    let theta = d + tau;
    let r = r0 + 2.0 * big_r * (d + 0.5 * tau).cos() * (0.5 * tau).sin();
    let u = big_r * theta.sin();
    let sq = big_r * theta.cos();
    let fp = u / sq;
    let fpp = big_r * big_r / (sq * sq * sq);
    let ds_dtheta = 2.0 * PI * r * (1.0 + fp * fp).sqrt() * big_r * theta.cos();
    ArcPoint {
        r,
        fp,
        fpp,
        ds_dtheta,
    }
}

fn e_mean_quadrature(q: &Quad, kappa: f64, arc: &CapArc) -> f64 {
    let f = |theta: f64| {
        let p = arc_point(arc, theta);
        let (c1, c2) = revolution_curvatures(p.r, p.fp, p.fpp);
        0.5 * kappa * (c1 + c2).powi(2) * p.ds_dtheta
    };
    q.integrate(&f, 0.0, arc.theta_b - arc.half_angle, 1e-14, 0.0)
}

fn e_gauss_quadrature(q: &Quad, kappa_g: f64, arc: &CapArc) -> f64 {
    let f = |theta: f64| {
        let p = arc_point(arc, theta);
        let (c1, c2) = revolution_curvatures(p.r, p.fp, p.fpp);
        kappa_g * c1 * c2 * p.ds_dtheta
    };
    q.integrate(&f, 0.0, arc.theta_b - arc.half_angle, 1e-14, 0.0)
}

/// The arc must satisfy its two slope conditions: (ρ + r0)/R0 = sin(δ/2), (ρ + R_B)/R0 = sin θ_B.
fn check_arc_geometry(arc: &CapArc, w: &mut Worst) {
    let e1 = ((arc.rho + arc.r0) / arc.radius - arc.half_angle.sin()).abs();
    let e2 = ((arc.rho + arc.r_b) / arc.radius - arc.theta_b.sin()).abs();
    // Absolute in the sines (both O(1)); scaled by |ρ|/R0 + 1 for the rounding of ρ + r.
    let scale = 1.0 + (arc.rho.abs() + arc.r_b) / arc.radius;
    w.record(e1.max(e2) / scale);
    assert!(
        e1.max(e2) <= 1e-13 * scale,
        "slope conditions fail for {arc:?}: {e1:e} {e2:e}"
    );
}

/// One random arc from a branch generator: (r0, R_B, δ/2, θ_B).
type Gen = fn(&mut Rng) -> (f64, f64, f64, f64);

fn generic(rng: &mut Rng) -> (f64, f64, f64, f64) {
    let th = rng.uniform(0.02, FRAC_PI_2 - 0.02);
    let d = th * rng.uniform(0.0, 0.98);
    let r0 = rng.log10_uniform(-2.0, 0.5);
    let r_b = r0 * (1.0 + rng.log10_uniform(-3.0, 2.0));
    (r0, r_b, d, th)
}

/// Thin rings, ρ < −R0 (ρ² > R0²: the arcsin branch): R_B − r0 < r0 (sin θ_B − sin(δ/2))/(1 + sin(δ/2)).
fn thin_ring(rng: &mut Rng) -> (f64, f64, f64, f64) {
    let th = rng.uniform(0.02, FRAC_PI_2 - 0.02);
    let d = th * rng.uniform(0.0, 0.98);
    let r0 = rng.log10_uniform(-2.0, 0.5);
    let crit = r0 * (th.sin() - d.sin()) / (1.0 + d.sin());
    (r0, r0 + crit * rng.uniform(0.02, 0.98), d, th)
}

/// ρ within 1e-12 … 1e-4 (relative) of −R0, on either side: the A = R0² − ρ² → 0 join.
fn near_minus_r0(rng: &mut Rng) -> (f64, f64, f64, f64) {
    let th = rng.uniform(0.02, FRAC_PI_2 - 0.02);
    let d = th * rng.uniform(0.0, 0.98);
    let r0 = rng.log10_uniform(-2.0, 0.5);
    let crit = r0 * (th.sin() - d.sin()) / (1.0 + d.sin());
    let sign = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
    (
        r0,
        r0 + crit * (1.0 + sign * rng.log10_uniform(-12.0, -4.0)),
        d,
        th,
    )
}

/// ρ → +R0: both angles near π/2 (R0 ≫ the ring, ρ/R0 → sin(δ/2) → 1).
fn near_plus_r0(rng: &mut Rng) -> (f64, f64, f64, f64) {
    let gap = rng.log10_uniform(-4.0, -2.0);
    let th = FRAC_PI_2 - gap;
    let d = FRAC_PI_2 - gap * rng.uniform(1.5, 10.0);
    let r0 = rng.log10_uniform(-2.0, 0.0);
    (r0, r0 * (1.0 + rng.log10_uniform(-2.0, 1.0)), d, th)
}

/// ρ = 0 up to rounding: r0 = R0 sin(δ/2), R_B = R0 sin θ_B (a sphere zone).
fn rho_zero(rng: &mut Rng) -> (f64, f64, f64, f64) {
    let th = rng.uniform(0.02, FRAC_PI_2 - 0.02);
    let d = if rng.unit() < 0.1 {
        0.0
    } else {
        th * rng.uniform(0.0, 0.98)
    };
    let big_r = rng.log10_uniform(-1.0, 1.5);
    (big_r * d.sin(), big_r * th.sin(), d, th)
}

/// δ/2 within 1e-12 … 1e-3 (relative) of θ_B: R0 → ∞, the ring tends to a cone.
fn near_theta_b(rng: &mut Rng) -> (f64, f64, f64, f64) {
    let th = rng.uniform(0.02, FRAC_PI_2 - 0.02);
    let d = th * (1.0 - rng.log10_uniform(-12.0, -3.0));
    let r0 = rng.log10_uniform(-2.0, 0.5);
    (r0, r0 * (1.0 + rng.log10_uniform(-3.0, 2.0)), d, th)
}

/// Draw arcs from `gen` until `want` of them satisfy `keep`; check E_mean against quadrature.
fn e_mean_branch(
    name: &'static str,
    seed: u64,
    gen_fn: Gen,
    keep: fn(&CapArc) -> bool,
    want: usize,
) -> Worst {
    let q = Quad::default();
    let mut rng = Rng::new(seed);
    let mut w = Worst::new(name);
    let mut geo = Worst::new("arc slope conditions");
    let mut tries = 0;
    while w.count < want {
        tries += 1;
        assert!(
            tries < 50 * want,
            "{name}: generator rarely hits the branch"
        );
        let (r0, r_b, d, th) = gen_fn(&mut rng);
        let arc = CapArc::new(r0, r_b, d, th).unwrap();
        if !keep(&arc) {
            continue;
        }
        check_arc_geometry(&arc, &mut geo);
        let kappa = rng.log10_uniform(-1.0, 1.0);
        let closed = tissue::e_mean(kappa, &arc, Formulas::Corrected);
        let quad = e_mean_quadrature(&q, kappa, &arc);
        let e = rel(closed, quad);
        w.record(e);
        assert!(
            e <= TOL,
            "{name}: E_mean {closed} vs quadrature {quad} (rel {e:e}) at {arc:?}"
        );
        // The ρ² integral alone, ∫dθ/r, against quadrature of 1/r(θ).
        // (It diverges for r0 = 0, where ρ = 0 and the ρ² term vanishes.)
        if arc.r0 == 0.0 {
            continue;
        }
        let inv = q.integrate(&|t| 1.0 / arc_point(&arc, t).r, 0.0, th - d, 1e-14, 0.0);
        let ei = rel(arc.inverse_radius_integral(), inv);
        assert!(
            ei <= TOL,
            "{name}: ∫dθ/r {} vs {inv} (rel {ei:e}) at {arc:?}",
            arc.inverse_radius_integral()
        );
    }
    w.report();
    geo.report();
    w
}

#[test]
fn e_mean_rho_positive_inside() {
    e_mean_branch(
        "E_mean, 0 < ρ < R0",
        11,
        generic,
        |a| a.rho > 1e-3 * a.radius && a.rho < a.radius,
        200,
    );
}

#[test]
fn e_mean_rho_negative_inside() {
    e_mean_branch(
        "E_mean, −R0 < ρ < 0",
        12,
        generic,
        |a| a.rho < -1e-3 * a.radius && a.rho > -a.radius,
        200,
    );
}

#[test]
fn e_mean_thin_rings_rho_below_minus_r0() {
    e_mean_branch(
        "E_mean, ρ < −R0 (ρ² > R0²)",
        13,
        thin_ring,
        |a| a.rho < -a.radius,
        200,
    );
}

#[test]
fn e_mean_rho_near_minus_r0() {
    e_mean_branch(
        "E_mean, ρ ≈ −R0",
        14,
        near_minus_r0,
        |a| ((a.rho + a.radius) / a.radius).abs() < 1e-3,
        200,
    );
}

#[test]
fn e_mean_rho_near_plus_r0() {
    e_mean_branch(
        "E_mean, ρ ≈ +R0",
        15,
        near_plus_r0,
        |a| a.rho > 0.99 * a.radius,
        200,
    );
}

#[test]
fn e_mean_rho_zero_is_the_sphere_zone() {
    let w = e_mean_branch(
        "E_mean, ρ ≈ 0",
        16,
        rho_zero,
        |a| a.rho.abs() <= 1e-12 * a.radius,
        200,
    );
    assert!(w.err <= TOL);
    // Exactly ρ = 0: H = 2/R0 on a zone of area 2π R0² (cos(δ/2) − cos θ_B).
    let mut rng = Rng::new(17);
    let mut zone = Worst::new("E_mean(ρ = 0) vs the sphere-zone value");
    for _ in 0..200 {
        let th = rng.uniform(0.01, FRAC_PI_2 - 1e-3);
        let d = th * rng.uniform(0.0, 0.999);
        let big_r = rng.log10_uniform(-1.0, 1.5);
        let kappa = rng.log10_uniform(-1.0, 1.0);
        let arc = CapArc {
            r0: big_r * d.sin(),
            r_b: big_r * th.sin(),
            half_angle: d,
            theta_b: th,
            radius: big_r,
            rho: 0.0,
        };
        let area = 2.0 * PI * big_r * big_r * (d.cos() - th.cos());
        let sphere = 0.5 * kappa * (2.0 / big_r).powi(2) * area;
        let e = rel(tissue::e_mean(kappa, &arc, Formulas::Corrected), sphere);
        zone.record(e);
        assert!(e <= 1e-12, "ρ = 0: {e:e}");
    }
    zone.report();
}

#[test]
fn e_mean_half_angle_near_theta_b() {
    e_mean_branch("E_mean, δ/2 → θ_B", 18, near_theta_b, |_| true, 200);
}

#[test]
fn e_mean_printed_differs_by_r0_in_the_rho_term() {
    // The printed ρ² prefactor lacks 1/R0 (SPEC erratum): printed ρ part = R0 · corrected ρ part.
    let mut rng = Rng::new(19);
    for _ in 0..200 {
        let (r0, r_b, d, th) = generic(&mut rng);
        let arc = CapArc::new(r0, r_b, d, th).unwrap();
        let c = tissue::e_mean_rho_part(&arc, Formulas::Corrected);
        let p = tissue::e_mean_rho_part(&arc, Formulas::Printed);
        assert!(rel(p, arc.radius * c) <= 1e-14, "{p} vs {}", arc.radius * c);
    }
}

#[test]
fn e_gauss_matches_quadrature() {
    let q = Quad::default();
    let mut rng = Rng::new(21);
    let mut w = Worst::new("E_Gauss vs quadrature of κ_G ∫K dS");
    let gens: [Gen; 5] = [generic, thin_ring, near_plus_r0, rho_zero, near_theta_b];
    for i in 0..250 {
        let (r0, r_b, d, th) = gens[i % gens.len()](&mut rng);
        let arc = CapArc::new(r0, r_b, d, th).unwrap();
        let kappa_g = rng.uniform(-2.0, 2.0);
        let closed = tissue::e_gauss(kappa_g, d, th);
        let quad = e_gauss_quadrature(&q, kappa_g, &arc);
        let e = rel(closed, quad);
        w.record(e);
        assert!(
            e <= TOL,
            "E_Gauss {closed} vs {quad} (rel {e:e}) at {arc:?}"
        );
    }
    w.report();
}

// ---------------------------------------------------------------------------------------------
// The cone
// ---------------------------------------------------------------------------------------------

/// A cone of slope f1 has circumference 2π r at slant length L = r sqrt(1 + f1²); removing the
/// wedge s = 2π q_s leaves 2π L (1 − q_s), so 1/sqrt(1 + f1²) = 1 − q_s.
fn cone_slope_from_wedge(q_s: f64) -> f64 {
    // f1 = sqrt(1 − c²)/c with c = 1 − q_s and 1 − c² = (1 − c)(1 + c) = q_s (2 − q_s).
    let c = 1.0 - q_s;
    (q_s * (1.0 + c)).sqrt() / c
}

#[test]
fn cone_slope_and_prefactor() {
    let mut rng = Rng::new(31);
    let mut w = Worst::new("cone slope and prefactor");
    for _ in 0..300 {
        let q_s = if rng.unit() < 0.3 {
            rng.log10_uniform(-12.0, -2.0)
        } else {
            rng.uniform(0.0, 0.95)
        };
        let f1 = cone_slope_from_wedge(q_s);
        let e1 = rel(tissue::cone_slope(q_s), f1);
        // P = f1²/sqrt(1 + f1²) = q_s (2 − q_s)/(1 − q_s) and printed P = sqrt(q_s (2 − q_s)).
        let e2 = rel(
            tissue::cone_prefactor(q_s, Formulas::Corrected),
            q_s * (2.0 - q_s) / (1.0 - q_s),
        );
        let e3 = rel(
            tissue::cone_prefactor(q_s, Formulas::Printed),
            (q_s * (2.0 - q_s)).sqrt(),
        );
        // The outer angle θ_B = arccos(1 − q_s) is the cone's slope angle: tan θ_B = f1.
        let e4 = rel(tissue::cone_outer_angle(q_s).tan(), f1);
        for e in [e1, e2, e3, e4] {
            w.record(e);
        }
        assert!(
            e1.max(e2).max(e3).max(e4) <= TOL,
            "q_s = {q_s}: {e1:e} {e2:e} {e3:e} {e4:e}"
        );
    }
    w.report();
}

#[test]
fn cone_prefactor_small_s_limit_is_seung_nelson() {
    // π P → s = 2π q_s as q_s → 0 (E_cone → s κ log): π P / s = 1 + q_s/(2(1 − q_s)).
    let mut prev = f64::INFINITY;
    for k in 2..12 {
        let q_s = 10f64.powi(-k);
        let ratio = PI * tissue::cone_prefactor(q_s, Formulas::Corrected) / (2.0 * PI * q_s);
        let dev = (ratio - 1.0).abs();
        assert!(dev < prev, "not converging: {dev} at q_s = {q_s}");
        assert!(dev <= q_s, "π P/s − 1 = {dev} at q_s = {q_s}");
        prev = dev;
    }
    // The printed prefactor does not have this limit (it goes like sqrt(2 q_s)).
    let q_s = 1e-6;
    assert!(PI * tissue::cone_prefactor(q_s, Formulas::Printed) / (2.0 * PI * q_s) > 100.0);
}

#[test]
fn e_cone_matches_quadrature() {
    let q = Quad::default();
    let mut rng = Rng::new(32);
    let mut w = Worst::new("E_cone(r1) − E_cone(r2) vs quadrature on the cone");
    for _ in 0..250 {
        let q_s = rng.uniform(1e-4, 0.9);
        let kappa = rng.log10_uniform(-1.0, 1.0);
        let r1 = rng.log10_uniform(-2.0, 1.0);
        let r2 = r1 * rng.log10_uniform(-3.0, 0.7).exp();
        let f1 = cone_slope_from_wedge(q_s);
        let f = |r: f64| {
            let (c1, c2) = revolution_curvatures(r, f1, 0.0);
            0.5 * kappa * (c1 + c2).powi(2) * 2.0 * PI * r * (1.0 + f1 * f1).sqrt()
        };
        // In u = ln r the integrand is constant; integrate in r to keep the check literal.
        let quad = q.integrate(&f, r1, r2, 1e-14, 0.0);
        let closed = tissue::e_cone(kappa, q_s, r1, Formulas::Corrected)
            - tissue::e_cone(kappa, q_s, r2, Formulas::Corrected);
        let e = rel(closed, quad);
        w.record(e);
        assert!(
            e <= TOL,
            "E_cone {closed} vs {quad} (rel {e:e}) at q_s = {q_s}, [{r1}, {r2}]"
        );
    }
    w.report();
}

// ---------------------------------------------------------------------------------------------
// Stretching: the Euler–Lagrange equation solved numerically
// ---------------------------------------------------------------------------------------------

/// The annulus r0 ≤ r ≤ R_B on a cone of slope f1 with azimuthal charge q_s: RK4 shooting solve of
/// `eq:extrusion_euler_lagrange_radial_position_w` (f'' = 0) with σ_rr = 0 at both ends, and the
/// energy ∫ ½ (2μ ε_ij² + λ ε_kk²) dS, dS = sqrt(1 + f1²) r dr dφ.
///
/// Strains (large-slope version): ε_rr = w' − 1/sqrt(1 + f1²), ε_θθ = w/r − 1 + q_s. We write
/// w = r/sqrt(1 + f1²) + u, an exact shift of the unknown: the equation keeps its form in u with the
/// effective Δs, ε_rr = u', ε_θθ = u/r + Δs, and the strains carry no cancellation against 1.
/// Independent variable s = ln(r/r0) (rings up to R_B/r0 = e^7); Richardson on two step sizes.
fn stretch_ode(mu: f64, lambda: f64, q_s: f64, f1: f64, r0: f64, r_b: f64) -> f64 {
    let g = (1.0 + f1 * f1).sqrt();
    // 1 − 1/sqrt(1 + f1²) = f1²/(g (1 + g)), free of cancellation for small slopes.
    let ds = q_s - f1 * f1 / (g * (1.0 + g));
    let k = 2.0 * mu / (2.0 * mu + lambda);
    let energy_density = |r: f64, u: f64, p: f64| {
        let (err, ett) = (p, u / r + ds);
        0.5 * (2.0 * mu * (err * err + ett * ett) + lambda * (err + ett).powi(2))
    };
    // y = [u, u', E]; d/ds with r = r0 e^s: u_s = r u', (u')_s = r u'' = u/r − u' + k Δs (the EL
    // equation u/r − u' − r u'' + k Δs = 0).
    let rhs = |s: f64, y: &[f64; 3]| -> [f64; 3] {
        let r = r0 * s.exp();
        [
            r * y[1],
            y[0] / r - y[1] + k * ds,
            r * 2.0 * PI * r * g * energy_density(r, y[0], y[1]),
        ]
    };
    // s = ln(r/r0) from 0 to ln(R_B/r0): for thin rings ln R_B − ln r0 would lose digits.
    let (s0, s1) = (0.0, (r_b / r0).ln());
    let start = |u0: f64| [u0, -lambda * (u0 / r0 + ds) / (2.0 * mu + lambda), 0.0];
    let sigma_end = |y: &[f64; 3]| (2.0 * mu + lambda) * y[1] + lambda * (y[0] / r_b + ds);
    let solve = |n: usize| {
        // σ_rr(R_B) is affine in u(r0): two shots fix it, a third integrates the energy.
        let (ua, ub) = (0.0, -ds * r0);
        let sa = sigma_end(&rk4(&rhs, start(ua), s0, s1, n));
        let sb = sigma_end(&rk4(&rhs, start(ub), s0, s1, n));
        let u0 = ua - sa * (ub - ua) / (sb - sa);
        rk4(&rhs, start(u0), s0, s1, n)[2]
    };
    let n = ((s1 - s0) * 600.0).ceil().max(64.0) as usize;
    let (e1, e2) = (solve(n), solve(2 * n));
    (16.0 * e2 - e1) / 15.0
}

#[test]
fn e_stretch_matches_the_euler_lagrange_solve() {
    let mut rng = Rng::new(41);
    let mut w = Worst::new("E_stretch vs ODE shooting solve (2μ = λ)");
    let q_choices = [1.0 / 6.0, 0.0, -1.0 / 6.0];
    for i in 0..240 {
        let q_s = if i % 4 < 3 {
            q_choices[i % 4]
        } else {
            rng.uniform(-0.5, 0.9)
        };
        let d = rng.uniform(0.0, 1.4);
        let r0 = rng.log10_uniform(-3.0, 0.5);
        let x = rng.log10_uniform(-3.5, 7f64.log10());
        let r_b = r0 * x.exp();
        let mu = rng.log10_uniform(-1.0, 1.0);
        let lambda = 2.0 * mu;
        let young = 4.0 * mu * (mu + lambda) / (2.0 * mu + lambda);
        let ode = stretch_ode(mu, lambda, q_s, d.tan(), r0, r_b);
        let closed = tissue::e_stretch(young, q_s, d, r0, r_b);
        if q_s == 0.0 && d == 0.0 {
            assert_eq!(closed, 0.0);
            continue;
        }
        let e = rel(closed, ode);
        w.record(e);
        assert!(
            e <= TOL,
            "E_stretch {closed} vs ODE {ode} (rel {e:e}) at q_s {q_s}, δ/2 {d}, r0 {r0}, R_B {r_b}"
        );
    }
    w.report();
}

#[test]
fn stretch_ring_bracket_and_slope_factor_separately() {
    // The bracket alone (flat ring, Δs = 1) and the sqrt(1 + f1²) factor alone, each against the ODE.
    // Stress-free ends make the bracket independent of the Poisson ratio: any λ/μ.
    let mut rng = Rng::new(42);
    let mut wb = Worst::new("ring bracket vs ODE (f1 = 0, Δs = 1, any λ/μ)");
    let mut wf = Worst::new("slope factor E(f1)/E(0) at equal Δs vs ODE");
    for _ in 0..200 {
        let r0 = rng.log10_uniform(-3.0, 0.5);
        let x = rng.log10_uniform(-4.0, 7f64.log10());
        let r_b = r0 * x.exp();
        let mu = rng.log10_uniform(-1.0, 1.0);
        let lambda = mu * rng.log10_uniform(-1.0, 1.0);
        let young = 4.0 * mu * (mu + lambda) / (2.0 * mu + lambda);
        let ode = stretch_ode(mu, lambda, 1.0, 0.0, r0, r_b);
        // The thinnest rings (x ~ 1e-4) are the worst conditioned: the bracket ~ x³ inherits 3×
        // the rounding of R_B/r0 relative to x (~1e-11); still inside TOL.
        let e = rel(tissue::stretch_ring_factor(r0, r_b), ode / (PI * young));
        wb.record(e);
        assert!(e <= TOL, "bracket at r0 {r0}, R_B {r_b}: rel {e:e}");
        // Same Δs on a slope f1: q_s chosen so that q_s − (1 − 1/sqrt(1 + f1²)) = 1.
        let f1: f64 = rng.uniform(0.0, 3.0);
        let g = (1.0 + f1 * f1).sqrt();
        let sloped = stretch_ode(mu, lambda, 1.0 + f1 * f1 / (g * (1.0 + g)), f1, r0, r_b);
        let ef = rel(sloped / ode, g);
        wf.record(ef);
        assert!(
            ef <= TOL,
            "slope factor at f1 {f1}: {} vs {g}",
            sloped / ode
        );
    }
    wb.report();
    wf.report();
}

#[test]
fn stretch_disc_limit() {
    // r0 → 0: the Seung–Nelson disc, bracket R_B²/8 (r0 = 0 is the exact closed form's special case).
    for r_b in [0.1, 1.0, 3.0] {
        let ode = stretch_ode(1.0, 2.0, 1.0, 0.0, 1e-7 * r_b, r_b);
        let young = 3.0;
        assert!(rel(ode / (PI * young), r_b * r_b / 8.0) < 1e-10);
        assert!(rel(tissue::stretch_ring_factor(0.0, r_b), r_b * r_b / 8.0) < 1e-15);
        assert!(
            rel(
                tissue::stretch_ring_factor(1e-7 * r_b, r_b),
                ode / (PI * young)
            ) < 1e-10
        );
    }
}

#[test]
fn stretch_ring_factor_series_joins_the_direct_form() {
    // The series (x < 0.1) against the direct form where the latter still has ≥ 12 digits, and
    // continuity across the switch at x = 0.1.
    let mut rng = Rng::new(43);
    for _ in 0..300 {
        let x = rng.uniform(0.05, 0.2);
        let r0 = rng.log10_uniform(-2.0, 1.0);
        let r_b = r0 * x.exp();
        let (rb2, r02) = (r_b * r_b, r0 * r0);
        let direct = (rb2 - r02) / 8.0 - 0.5 * rb2 * r02 / (rb2 - r02) * x * x;
        let v = tissue::stretch_ring_factor(r0, r_b);
        // The direct form loses ~log10(x^-2) digits to cancellation: 1e-12 is its own accuracy here.
        assert!(rel(v, direct) < 1e-11, "x = {x}: {v} vs {direct}");
    }
    let below = tissue::stretch_ring_factor(1.0, (0.1f64 - 1e-15).exp());
    let above = tissue::stretch_ring_factor(1.0, (0.1f64 + 1e-15).exp());
    assert!(rel(below, above) < 1e-12);
}

#[test]
fn delta_s_definition_and_zero() {
    let mut rng = Rng::new(44);
    for _ in 0..300 {
        let q_s = rng.uniform(-1.0, 1.0);
        let d = rng.uniform(0.0, 1.5);
        let f1 = d.tan();
        let g = (1.0 + f1 * f1).sqrt();
        let want = q_s - f1 * f1 / (g * (1.0 + g));
        assert!((tissue::delta_s(q_s, d) - want).abs() <= 1e-14 * (1.0 + q_s.abs()));
    }
    // Δs = 0 at δ/2 = arccos(5/6) for the pentagon, not at π/6 as printed.
    let x = (5.0f64 / 6.0).acos();
    assert!(tissue::delta_s(1.0 / 6.0, x).abs() < 1e-16);
    assert!(tissue::delta_s(1.0 / 6.0, PI / 6.0).abs() > 1e-2);
    assert!(tissue::e_stretch(3.0, 1.0 / 6.0, x, 0.5, 2.0) < 1e-30);
}

// ---------------------------------------------------------------------------------------------
// Caps and frustum
// ---------------------------------------------------------------------------------------------

/// Volume and area of a spherical cap of base radius t and height h (t = 0: a whole sphere of
/// diameter h), by quadrature over the spherical surface in the polar angle φ ∈ [0, α]: area
/// ∫ 2π R² sin φ dφ; volume by the divergence theorem, (1/3) ∫ x·n dA with the origin at the base
/// centre (the flat base contributes 0).
fn cap_by_quadrature(q: &Quad, t: f64, h: f64) -> (f64, f64) {
    let big_r = (t * t + h * h) / (2.0 * h);
    // cos α = (R − h)/R; α from atan2 to keep both halves of the sphere.
    let alpha = t.atan2(big_r - h);
    let area = q.integrate(
        &|p: f64| 2.0 * PI * big_r * big_r * p.sin(),
        0.0,
        alpha,
        1e-15,
        0.0,
    );
    let vol = q.integrate(
        &|p: f64| {
            // Point (R sin φ, R cos φ − (R − h)) with outward normal (sin φ, cos φ).
            // x·n = R − (R − h) cos φ, written as 2R sin²(φ/2) + h cos φ (flat caps: R ≫ h).
            let x_dot_n = 2.0 * big_r * (0.5 * p).sin().powi(2) + h * p.cos();
            x_dot_n * 2.0 * PI * big_r * big_r * p.sin() / 3.0
        },
        0.0,
        alpha,
        1e-15,
        0.0,
    );
    (vol, area)
}

#[test]
fn caps_match_quadrature() {
    let q = Quad::default();
    let mut rng = Rng::new(51);
    let mut w = Worst::new("cap volume, area, curvature vs quadrature over the sphere");
    for i in 0..300 {
        let t = if i % 10 == 0 {
            0.0
        } else {
            rng.log10_uniform(-3.0, 1.0)
        };
        // Heights from nearly flat through the hemisphere (h = t) to nearly a whole sphere.
        let h = match i % 3 {
            0 => t * rng.log10_uniform(-6.0, 0.0),
            1 => t * (1.0 + rng.uniform(-1e-6, 1e-6)),
            _ => rng.log10_uniform(-3.0, 1.0).max(1e-3 * t),
        };
        let h = if t == 0.0 {
            rng.log10_uniform(-3.0, 1.0)
        } else {
            h
        };
        let (vol, area) = cap_by_quadrature(&q, t, h);
        let ev = rel(cap_volume(t, h), vol);
        let ea = rel(cap_area(t, h), area);
        let big_r = (t * t + h * h) / (2.0 * h);
        let ec = rel(cap_curvature(t, h), 1.0 / big_r);
        for e in [ev, ea, ec] {
            w.record(e);
        }
        assert!(
            ev <= TOL && ea <= TOL && ec <= 1e-14,
            "t {t}, h {h}: {ev:e} {ea:e} {ec:e}"
        );
    }
    assert_eq!(cap_volume(1.0, 0.0), 0.0);
    assert_eq!(cap_curvature(1.0, 0.0), 0.0);
    assert_eq!(cap_area(2.0, 0.0), 4.0 * PI);
    w.report();
}

#[test]
fn smaller_cap_root_inverts_the_curvature() {
    // h = cap_height_smaller(t, c) must have curvature c and be the root below the hemisphere.
    let mut rng = Rng::new(52);
    let mut w = Worst::new("smaller cap root");
    for i in 0..300 {
        let t = rng.log10_uniform(-3.0, 1.0);
        let ct = match i % 3 {
            0 => rng.log10_uniform(-12.0, 0.0),
            1 => 1.0 - rng.log10_uniform(-15.0, -1.0),
            _ => rng.unit(),
        };
        let c = ct / t;
        let h = cap_height_smaller(t, c).unwrap();
        assert!(h <= t * (1.0 + 1e-15) && h >= 0.0);
        let e = rel(2.0 * h / (t * t + h * h), c);
        w.record(e);
        // Near the hemisphere dc/dh → 0, so h is only determined to sqrt(ε); the curvature is exact.
        assert!(e <= 1e-14, "t {t}, c t {ct}: {e:e}");
    }
    assert_eq!(cap_height_smaller(1.0, 0.0), Some(0.0));
    assert_eq!(cap_height_smaller(0.0, 5.0), Some(0.0));
    assert_eq!(cap_height_smaller(1.0, 1.0), Some(1.0));
    assert!(cap_height_smaller(1.0, 1.0 + 1e-9).is_none());
    w.report();
}

#[test]
fn frustum_matches_an_explicit_polyhedron() {
    let mut rng = Rng::new(61);
    let mut w = Worst::new("frustum volume, lateral area, b, faces vs polyhedron");
    for i in 0..300 {
        let n = 3 + (i % 10) as u32;
        let polygon = Polygon::new(n).unwrap();
        let gamma = rng.log10_uniform(-1.3, 0.7);
        let t = Tensions::equal(gamma).unwrap();
        let slant = Tissue::new(t).height;
        let cell = DefectCell::new(polygon, t, slant, FreeCap::Basal).unwrap();
        let d = rng.uniform(0.0, 1.5);
        let a = if i % 7 == 0 {
            0.0
        } else {
            rng.log10_uniform(-3.0, 0.5)
        };
        let (vol, lat, b, area_a, area_b) = frustum_polyhedron(n as usize, a, d, slant);
        let errs = [
            rel(cell.frustum_volume(d, a), vol),
            rel(cell.lateral_area(d, a), lat),
            rel(cell.basal_edge(d, a), b),
            if a > 0.0 {
                rel(polygon.zeta * a * a, area_a)
            } else {
                area_a.abs()
            },
            rel(polygon.zeta * b * b, area_b),
        ];
        for e in errs {
            w.record(e);
            assert!(e <= TOL, "n {n}, δ/2 {d}, a {a}: {errs:?}");
        }
        // The cap's base disc has the polygon's area: π t² = ζ edge², t = sqrt(ζ/π) edge.
    }
    w.report();
}

#[test]
fn e_bndry_and_e_line_match_the_polyhedron() {
    // E_bndry = ½ A_lateral(defect frustum) − ½ A_lateral(circular cut-out of mid radius r0 and
    // slant h̃), the latter by quadrature over its surface of revolution; E_line = τ × apical
    // perimeter.
    let q = Quad::default();
    let mut rng = Rng::new(71);
    let mut w = Worst::new("E_bndry, E_line vs polyhedron and cut-out quadrature");
    for i in 0..250 {
        let n = 3 + (i % 10) as u32;
        let polygon = Polygon::new(n).unwrap();
        let slant = rng.uniform(0.3, 3.0);
        let d = rng.uniform(0.0, 1.4);
        let a = rng.log10_uniform(-3.0, 0.5);
        let r0 = rng.uniform(0.2, 3.0);
        let (_, lat, ..) = frustum_polyhedron(n as usize, a, d, slant);
        // Cut-out: radius r(l) = r0 + (l − h̃/2) sin(δ/2) along the slant l ∈ [0, h̃]; dA = 2π r dl.
        let cut = q.integrate(
            &|l: f64| 2.0 * PI * (r0 + (l - 0.5 * slant) * d.sin()),
            0.0,
            slant,
            1e-15,
            0.0,
        );
        let want = 0.5 * lat - 0.5 * cut;
        let got = tissue::e_bndry(&polygon, BndryFaces::N, slant, a, d, r0);
        // E_bndry is a difference; measure it against the size of its parts.
        let e = (got - want).abs() / (0.5 * lat).max(0.5 * cut);
        w.record(e);
        assert!(e <= TOL, "n {n}: E_bndry {got} vs {want}");
        let tau = rng.uniform(0.0, 2.0);
        // Perimeter from the inradius η a: each edge is 2 η a tan(π/n).
        let perimeter = n as f64 * 2.0 * (polygon.eta * a) * (PI / n as f64).tan();
        let el = rel(tissue::e_line(n, tau, a), tau * perimeter);
        w.record(el);
        assert!(el <= TOL);
    }
    w.report();
}

#[test]
fn stretch_terms_on_huge_rings_are_infinite_not_nan() {
    // The R_B search of the tip scene walks out in ln R_B and may probe R_B/r0 beyond e^354.
    for x in [300.0, 354.0, 400.0, 1e4] {
        let r_b = if x < 700.0 { f64::exp(x) } else { f64::MAX };
        let g = tissue::stretch_ring_factor(1.0, r_b);
        assert!(!g.is_nan() && g > 0.0, "x = {x}: {g}");
        assert!(!tissue::e_stretch(3.0, 1.0 / 6.0, 0.1, 1.0, r_b).is_nan());
    }
    let zero = (5.0f64 / 6.0).acos();
    if tissue::delta_s(1.0 / 6.0, zero) == 0.0 {
        assert_eq!(tissue::e_stretch(3.0, 1.0 / 6.0, zero, 1.0, f64::MAX), 0.0);
    }
    assert_eq!(tissue::e_stretch(3.0, 0.0, 0.0, 1.0, f64::MAX), 0.0);
}
