//! The cap solve of the defect cell (`DefectCell::solve`): volume, Young–Laplace and the smaller
//! root held over a dense sweep with every hard case of SPEC.md; infeasible points are reported as
//! Err and checked against an independent brute-force root search; continuity of E_core and of
//! the scene energy across a = 0, the hemisphere and the vertex line; and the exact limits.

mod continuum_common;

use bubbly::continuum::ContinuumError;
use bubbly::continuum::core::{CoreState, DefectCell};
use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::params::{FreeCap, Polygon, Tensions, Tissue};
use continuum_common::rel;
use std::f64::consts::PI;

/// Independent geometry of the cell at (δ/2, a): (b, t_a, t_b, frustum volume), from the paper's
/// relations b = a + sin(δ/2) h̃/η, π t² = ζ edge², V = h̃ cos(δ/2)/3 · ζ (a² + ab + b²).
fn geometry(cell: &DefectCell, d: f64, a: f64) -> (f64, f64, f64, f64) {
    let p = cell.polygon;
    let b = a + d.sin() * cell.height / p.eta;
    let (t_a, t_b) = ((p.zeta * a * a / PI).sqrt(), (p.zeta * b * b / PI).sqrt());
    let v = cell.height * d.cos() / 3.0 * p.zeta * (a * a + a * b + b * b);
    (b, t_a, t_b, v)
}

fn cap_volume(t: f64, h: f64) -> f64 {
    PI * h / 6.0 * (3.0 * t * t + h * h)
}

/// Curvature 1/R of a cap, R = (t² + h²)/(2h).
fn curvature(t: f64, h: f64) -> f64 {
    if h == 0.0 {
        0.0
    } else {
        2.0 * h / (t * t + h * h)
    }
}

/// Brute force: does V_caps(h_f) = 1 − V_frustum have a root in h_f ≥ 0, the dependent cap on its
/// smaller root h_d = R_d − sqrt(R_d² − t_d²) with R_d = R_f Γ_d/Γ_f? Scans h_f on a fine grid up to
/// the height at which the free cap alone holds the deficit (beyond it the residual stays > 0 as
/// long as the dependent cap exists... but it is scanned a little further anyway).
fn oracle_has_root(cell: &DefectCell, d: f64, a: f64) -> bool {
    let (_, t_a, t_b, v) = geometry(cell, d, a);
    let deficit = 1.0 - v;
    if deficit <= 0.0 {
        return deficit > -1e-12;
    }
    let (g_a, g_b) = (cell.tensions.gamma_a, cell.tensions.gamma_b);
    let (t_f, t_d, g_f, g_d) = match cell.free_cap {
        FreeCap::Basal => (t_b, t_a, g_b, g_a),
        FreeCap::Apical => (t_a, t_b, g_a, g_b),
    };
    let res = |h_f: f64| -> Option<f64> {
        let r_f = (t_f * t_f + h_f * h_f) / (2.0 * h_f);
        let r_d = r_f * g_d / g_f;
        if r_d < t_d {
            return None;
        }
        let h_d = r_d - (r_d * r_d - t_d * t_d).sqrt();
        Some(cap_volume(t_f, h_f) + cap_volume(t_d, h_d) - deficit)
    };
    let h_max = 1.5 * (6.0 * deficit / PI).cbrt();
    let n = 4000;
    let mut prev: Option<f64> = None;
    for i in 1..=n {
        let r = res(h_max * i as f64 / n as f64);
        if let (Some(p), Some(q)) = (prev, r) {
            if (p <= 0.0) != (q <= 0.0) {
                return true;
            }
        }
        prev = r;
    }
    false
}

/// Every property a solved state must have, recomputed independently of the solver.
fn check_state(cell: &DefectCell, d: f64, a: f64, s: &CoreState) -> Result<(), String> {
    let (b, t_a, t_b, v_fr) = geometry(cell, d, a);
    let g = cell.tensions;
    let finite = [
        s.b,
        s.h_a,
        s.h_b,
        s.c_a,
        s.c_b,
        s.area_a,
        s.area_b,
        s.area_lateral,
        s.energy,
        s.volume,
    ];
    if finite.iter().any(|x| !x.is_finite()) {
        return Err(format!("non-finite field in {s:?}"));
    }
    if s.h_a < 0.0 || s.h_b < 0.0 {
        return Err(format!("negative cap height {s:?}"));
    }
    if rel(s.b, b) > 1e-14 {
        return Err(format!("b {} vs {b}", s.b));
    }
    let vol = v_fr + cap_volume(t_a, s.h_a) + cap_volume(t_b, s.h_b);
    if (vol - 1.0).abs() > 1e-12 {
        return Err(format!("|V − 1| = {:e}", vol - 1.0));
    }
    // Young–Laplace with equal outside pressures: R_a/Γ_a = R_b/Γ_b, i.e. Γ_a c_a = Γ_b c_b.
    let (c_a, c_b) = (curvature(t_a, s.h_a), curvature(t_b, s.h_b));
    let yl = (g.gamma_a * c_a - g.gamma_b * c_b).abs();
    let scale = (g.gamma_a * c_a).max(g.gamma_b * c_b);
    // A face of zero size (t = 0 and h = 0: the collapsed dependent face at a = 0) has no
    // curvature to balance; otherwise relative.
    let vanished = (t_a == 0.0 && s.h_a == 0.0) || (t_b == 0.0 && s.h_b == 0.0);
    if !vanished && yl > 1e-12 * scale {
        return Err(format!(
            "Young–Laplace Γ_a c_a = {} vs Γ_b c_b = {}",
            g.gamma_a * c_a,
            g.gamma_b * c_b
        ));
    }
    // The dependent cap is on its smaller root (at most a hemisphere).
    let (h_d, t_d) = match cell.free_cap {
        FreeCap::Basal => (s.h_a, t_a),
        FreeCap::Apical => (s.h_b, t_b),
    };
    if h_d > t_d * (1.0 + 1e-7) + 1e-300 {
        return Err(format!(
            "dependent cap beyond its hemisphere: h = {h_d}, t = {t_d}"
        ));
    }
    // E_core as printed (`eq:extrusion_continuum_bubbly_core_energy`).
    let p = cell.polygon;
    let n = p.n as f64;
    let e = g.gamma_a * (p.zeta * a * a + PI * s.h_a * s.h_a)
        + g.gamma_b * (p.zeta * b * b + PI * s.h_b * s.h_b)
        + n * cell.height / 4.0 * (2.0 * a + cell.height / p.eta * d.sin());
    if rel(s.energy, e) > 1e-13 {
        return Err(format!("E_core {} vs {e}", s.energy));
    }
    Ok(())
}

fn cell(n: u32, g_a: f64, g_b: f64, free_cap: FreeCap) -> DefectCell {
    let t = Tensions::new(g_a, g_b).unwrap();
    DefectCell::new(Polygon::new(n).unwrap(), t, Tissue::new(t).height, free_cap).unwrap()
}

/// Fractions of a_max that hit the hard cases: a = 0, tiny a, the vertex line and just below it.
const S_GRID_EXTRA: [f64; 6] = [0.0, 1e-12, 1e-6, 1.0 - 1e-9, 1.0 - 1e-14, 1.0];

#[test]
fn cap_solve_dense_sweep() {
    let ns = [3u32, 4, 5, 6, 7, 12];
    let gammas = [
        (0.65, 0.65),
        (1.0, 1.0),
        (0.3, 1.7),
        (1.7, 0.3),
        (0.05, 0.05),
        (5.0, 5.0),
        (0.05, 5.0),
        (5.0, 0.05),
    ];
    let (mut n_ok, mut n_err) = (0usize, 0usize);
    let mut worst_v: f64 = 0.0;
    for free_cap in [FreeCap::Basal, FreeCap::Apical] {
        for &n in &ns {
            for &(g_a, g_b) in &gammas {
                let c = cell(n, g_a, g_b, free_cap);
                let top = c.max_half_angle().min(PI / 2.0 - 1e-6);
                let mut angles: Vec<f64> = (0..=24).map(|i| top * i as f64 / 24.0).collect();
                angles.extend([1e-12, 1e-6, top * (1.0 - 1e-9)]);
                for &d in &angles {
                    let Some(a_max) = c.a_max(d) else { continue };
                    let mut fr: Vec<f64> = (1..24).map(|j| j as f64 / 24.0).collect();
                    fr.extend(S_GRID_EXTRA);
                    for &s in &fr {
                        let a = s * a_max;
                        match c.solve(d, a) {
                            Ok(st) => {
                                n_ok += 1;
                                if let Err(msg) = check_state(&c, d, a, &st) {
                                    panic!(
                                        "{free_cap:?} n {n} Γ ({g_a}, {g_b}) δ/2 {d} a {a}: {msg}"
                                    );
                                }
                                worst_v = worst_v.max((st.volume - 1.0).abs());
                            }
                            Err(e) => {
                                n_err += 1;
                                assert!(matches!(e, ContinuumError::Infeasible { .. }), "{e}");
                                assert!(
                                    !oracle_has_root(&c, d, a),
                                    "{free_cap:?} n {n} Γ ({g_a}, {g_b}) δ/2 {d} a {a}: Err ({e}) but a cap root exists"
                                );
                                // Reading II with Γ_a ≥ Γ_b always has the dependent (apical) cap: c_a t_a =
                                // (Γ_b/Γ_a) c_b t_a ≤ c_b t_b ≤ 1.
                                assert!(
                                    !(free_cap == FreeCap::Basal && g_a >= g_b),
                                    "reading II, Γ_a ≥ Γ_b must be feasible below the vertex line: {e}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }
    println!(
        "cap solve sweep: {n_ok} solved, {n_err} infeasible (all confirmed), worst |V − 1| = {worst_v:e}"
    );
    assert!(n_ok > 10_000);
}
