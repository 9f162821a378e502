//! The cap solve of the defect cell (`DefectCell::solve`): volume, Young–Laplace and the smaller
//! root held over a dense sweep with every hard case of SPEC.md; infeasible points are reported as
//! Err and checked against an independent brute-force root search; continuity of E_core and of
//! the scene energy across a = 0, the hemisphere and the vertex line; and the exact limits.

use crate::common as continuum_common;

use bubbly::continuum::ContinuumError;
use bubbly::continuum::core::DefectCell;
use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::params::{FreeCap, Polygon, Tensions, Tissue};
use continuum_common::{check_state, frustum_polyhedron, geometry, oracle_has_root, rel};
use std::f64::consts::PI;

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

// ---------------------------------------------------------------------------------------------
// Hard cases and exact limits
// ---------------------------------------------------------------------------------------------

#[test]
fn extruded_corner_is_a_sphere_in_the_wrapping_tension() {
    // (δ/2, a) = (0, 0): b = 0, the free cap is a whole sphere of volume 1 (diameter (6/π)^{1/3}),
    // E = Γ_free (36π)^{1/3}; reading II wraps it in Γ_b, reading I in Γ_a.
    let sphere = (36.0 * PI).cbrt();
    for (g_a, g_b) in [
        (0.9, 0.9),
        (0.65, 0.65),
        (0.3, 1.7),
        (1.7, 0.3),
        (0.05, 5.0),
    ] {
        for n in [3, 5, 6, 12] {
            for (free_cap, g) in [(FreeCap::Basal, g_b), (FreeCap::Apical, g_a)] {
                let c = cell(n, g_a, g_b, free_cap);
                let s = c.solve(0.0, 0.0).unwrap();
                check_state(&c, 0.0, 0.0, &s).unwrap();
                assert!(
                    rel(s.energy, g * sphere) <= 1e-13,
                    "{free_cap:?}: {} vs {}",
                    s.energy,
                    g * sphere
                );
                assert!(rel(c.extruded_energy(), g * sphere) <= 1e-15);
                let h_free = s.h_a.max(s.h_b);
                assert!(rel(h_free, (6.0 / PI).cbrt()) <= 1e-13);
                assert_eq!(s.h_a.min(s.h_b), 0.0);
            }
        }
    }
}

/// The VM energy of the flat frustum from its polyhedron: Γ_a A_a + Γ_b A_b + ½ A_lateral.
fn vm_frustum_energy(c: &DefectCell, d: f64, a: f64) -> f64 {
    let (_, lat, _, area_a, area_b) = frustum_polyhedron(c.polygon.n as usize, a, d, c.height);
    c.tensions.gamma_a * area_a + c.tensions.gamma_b * area_b + 0.5 * lat
}

#[test]
fn vertex_line_is_the_vm_frustum() {
    // On the vertex line the caps are flat and E_core is the VM energy of the polyhedral frustum,
    // whose volume is 1.
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for n in [3, 4, 5, 6, 7, 12] {
        for (g_a, g_b) in [
            (0.65, 0.65),
            (1.0, 1.0),
            (1.4, 1.4),
            (0.3, 1.7),
            (1.7, 0.3),
            (5.0, 5.0),
        ] {
            for free_cap in [FreeCap::Basal, FreeCap::Apical] {
                let c = cell(n, g_a, g_b, free_cap);
                let top = c.max_half_angle().min(PI / 2.0 - 1e-3) * (1.0 - 1e-12);
                for i in 0..=40 {
                    let d = top * i as f64 / 40.0;
                    let a = c.a_max(d).unwrap();
                    let s = c.solve(d, a).unwrap();
                    assert!(s.h_a <= 1e-12 && s.h_b <= 1e-12, "{s:?}");
                    let (vol, ..) = frustum_polyhedron(n as usize, a, d, c.height);
                    assert!((vol - 1.0).abs() <= 1e-13, "frustum volume {vol}");
                    let e = rel(s.energy, vm_frustum_energy(&c, d, a));
                    worst = worst.max(e);
                    count += 1;
                    assert!(
                        e <= 1e-12,
                        "n {n} Γ ({g_a}, {g_b}) δ/2 {d}: {} vs {}",
                        s.energy,
                        vm_frustum_energy(&c, d, a)
                    );
                }
            }
        }
    }
    println!("vertex line vs VM frustum: {count} points, worst relative error {worst:e}");
}

#[test]
fn tip_vm_core_term_is_the_vm_frustum() {
    for g in [0.65, 0.9, 1.2] {
        let sc = Scene::new(SceneSpec::new(SceneKind::TipVm, 5, g).unwrap()).unwrap();
        for i in 0..20 {
            let d = sc.half_angle_max() * i as f64 / 20.0;
            let ev = sc.evaluate(d, 0.0).unwrap();
            let a = sc.cell.a_max(d).unwrap();
            assert!(rel(ev.terms.core, vm_frustum_energy(&sc.cell, d, a)) <= 1e-12);
        }
    }
}

/// The free-cap height minus its base radius, along a line: > 0 past the hemisphere.
fn past_hemisphere(c: &DefectCell, d: f64, a: f64) -> f64 {
    let s = c.solve(d, a).unwrap();
    let (_, t_a, t_b, _) = geometry(c, d, a);
    match c.free_cap {
        FreeCap::Basal => s.h_b - t_b,
        FreeCap::Apical => s.h_a - t_a,
    }
}

/// The a at which the free cap is exactly a hemisphere (h = t), by bisection on (0, a_max).
fn hemisphere_edge(c: &DefectCell, d: f64) -> Option<f64> {
    let a_max = c.a_max(d)?;
    let (mut lo, mut hi) = (1e-9 * a_max, a_max);
    if !(c.solve(d, lo).is_ok()
        && past_hemisphere(c, d, lo) > 0.0
        && past_hemisphere(c, d, hi) < 0.0)
    {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if c.solve(d, mid).is_err() {
            return None;
        }
        if past_hemisphere(c, d, mid) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    Some(0.5 * (lo + hi))
}

#[test]
fn the_free_cap_passes_its_hemisphere() {
    for free_cap in [FreeCap::Basal, FreeCap::Apical] {
        let c = cell(5, 0.9, 0.9, free_cap);
        let mut found = 0;
        for i in 0..12 {
            let d = 0.4 * i as f64 / 12.0;
            let Some(a) = hemisphere_edge(&c, d) else {
                continue;
            };
            found += 1;
            for x in [a * (1.0 - 1e-12), a, a * (1.0 + 1e-12)] {
                let s = c.solve(d, x).unwrap();
                check_state(&c, d, x, &s).unwrap();
            }
        }
        // Reading I leaves infeasible regions where its cap would pass the hemisphere.
        let need = if free_cap == FreeCap::Basal { 6 } else { 1 };
        assert!(
            found >= need,
            "{free_cap:?}: the hemisphere was crossed on only {found} lines"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Continuity
// ---------------------------------------------------------------------------------------------

/// No jump in `f` at x0 above `tol`: shrinking symmetric (or one-sided) differences must follow
/// the local Lipschitz bound, |f(x0 + ε) − f(x0 − ε)| ≤ 2 L ε + tol, L from the coarsest pair
/// of the three coarsest (×4 for curvature); and on a fine line through x0 no step exceeds 1.5× the steepest step of a
/// 10× coarser line (a jump J shows up 10× larger, relative to the spacing, on the fine line).
fn assert_continuous(
    name: &str,
    f: &dyn Fn(f64) -> f64,
    x0: f64,
    width: f64,
    two_sided: bool,
    tol: f64,
) {
    let left = |e: f64| if two_sided { f(x0 - e) } else { f(x0) };
    let span = |e: f64| if two_sided { 2.0 * e } else { e };
    let l0 = [1.0, 0.1, 0.01]
        .iter()
        .map(|k| (f(x0 + k * width) - left(k * width)).abs() / span(k * width))
        .fold(0.0, f64::max);
    let bound = 4.0 * l0 + 1e-6;
    let mut e = width;
    while e > 1e-12 * width.max(1e-3) {
        let jump = (f(x0 + e) - left(e)).abs();
        assert!(
            jump <= bound * span(e) + tol,
            "{name}: |ΔE| = {jump:e} over ε = {e:e} at x0 = {x0} (L ≈ {l0:e})"
        );
        e *= 0.1;
    }
    let lo = if two_sided { x0 - width } else { x0 };
    let steepest = |n: usize| -> f64 {
        let xs: Vec<f64> = (0..=n)
            .map(|i| lo + (x0 + width - lo) * i as f64 / n as f64)
            .collect();
        let es: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
        es.windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max)
            / ((x0 + width - lo) / n as f64)
    };
    let (coarse, fine) = (steepest(100), steepest(1000));
    assert!(
        fine <= 1.5 * coarse + tol * 1000.0 / (x0 + width - lo),
        "{name}: fine slope {fine:e} vs coarse {coarse:e} at {x0}"
    );
}

fn core_energy(c: &DefectCell) -> impl Fn(f64, f64) -> f64 + '_ {
    move |d, a| c.solve(d, a).map(|s| s.energy).unwrap_or(f64::NAN)
}

/// The solver's energy tolerance: cap heights to 1e-14 in volume give E to ~1e-13.
const E_TOL: f64 = 1e-11;

#[test]
fn e_core_is_continuous_across_the_hard_lines() {
    for (n, g) in [(5, 0.65), (5, 0.9), (6, 1.0), (5, 1.4)] {
        for free_cap in [FreeCap::Basal, FreeCap::Apical] {
            let c = cell(n, g, g, free_cap);
            let e = core_energy(&c);
            let top = c.max_half_angle().min(1.2);
            for i in 0..6 {
                let d = top * (0.02 + 0.9 * i as f64 / 5.0);
                let Some(a_max) = c.a_max(d) else { continue };
                // a → 0 (the apical face vanishes or becomes a whole sphere), one-sided.
                if c.solve(d, 0.0).is_ok() && c.solve(d, 0.05 * a_max).is_ok() {
                    assert_continuous("a → 0", &|a| e(d, a), 0.0, 0.05 * a_max, false, E_TOL);
                }
                // The vertex line from below, one-sided (reflected so the line runs into it).
                assert_continuous(
                    "vertex line",
                    &|u| e(d, a_max - u),
                    0.0,
                    0.05 * a_max,
                    false,
                    E_TOL,
                );
                // Across the free cap's hemisphere, in a and in δ/2.
                if let Some(a_h) = hemisphere_edge(&c, d) {
                    let w = 0.02 * a_h.min(a_max - a_h);
                    assert_continuous("hemisphere in a", &|a| e(d, a), a_h, w, true, E_TOL);
                    let wd = 0.01 * d.min(top - d).max(1e-4);
                    if (0..=10).all(|k| c.solve(d - wd + 0.2 * wd * k as f64, a_h).is_ok()) {
                        assert_continuous("hemisphere in δ/2", &|x| e(x, a_h), d, wd, true, E_TOL);
                    }
                }
            }
            // δ/2 → 0 along a = 0 into the extruded corner, and along a fixed a.
            assert_continuous("δ/2 → 0 at a = 0", &|x| e(x, 0.0), 0.0, 0.01, false, E_TOL);
            // Reading I can lose this line: at δ/2 = 0 the faces are equal and its free cap may
            // pass the hemisphere; for δ/2 > 0 the dependent one cannot follow (infeasible).
            let a_mid = 0.5 * c.a_max(0.0).unwrap();
            if (0..=1000).all(|k| c.solve(0.01 * k as f64 / 1000.0, a_mid).is_ok()) {
                assert_continuous(
                    "δ/2 → 0 at a > 0",
                    &|x| e(x, a_mid),
                    0.0,
                    0.01,
                    false,
                    E_TOL,
                );
            } else {
                assert_eq!(
                    free_cap,
                    FreeCap::Apical,
                    "reading II must keep the line δ/2 → 0"
                );
            }
        }
    }
}

#[test]
fn scene_energy_is_continuous_across_the_hard_lines() {
    let mut screened = SceneSpec::new(SceneKind::Screened, 5, 0.9).unwrap();
    screened.rbg_over_h = Some(5.0);
    let mut screened6 = screened;
    screened6.n = 6;
    let specs = [
        SceneSpec::new(SceneKind::Tip, 5, 0.9).unwrap(),
        SceneSpec::new(SceneKind::Tip, 5, 0.65).unwrap(),
        screened,
        screened6,
    ];
    for spec in specs {
        let sc = Scene::new(spec).unwrap();
        let e = |d: f64, a: f64| sc.energy(d, a).unwrap_or(f64::NAN);
        let top = sc.half_angle_max();
        for i in 0..4 {
            let d = top * (0.05 + 0.8 * i as f64 / 3.0);
            let a_max = sc.cell.a_max(d).unwrap();
            let name = format!("{:?} n {}", spec.kind, spec.n);
            assert_continuous(
                &format!("{name}: a → 0"),
                &|a| e(d, a),
                0.0,
                0.05 * a_max,
                false,
                1e-10,
            );
            assert_continuous(
                &format!("{name}: vertex line"),
                &|u| e(d, a_max - u),
                0.0,
                0.05 * a_max,
                false,
                1e-10,
            );
            if let Some(a_h) = hemisphere_edge(&sc.cell, d) {
                let w = 0.02 * a_h.min(a_max - a_h);
                assert_continuous(
                    &format!("{name}: hemisphere"),
                    &|a| e(d, a),
                    a_h,
                    w,
                    true,
                    1e-10,
                );
            }
        }
    }
}

#[test]
#[should_panic(expected = "|ΔE|")]
fn the_continuity_check_sees_a_jump_of_1e_9() {
    // The checker itself must fail on a jump just above the tolerance used for the scene energy.
    let f = |x: f64| 2.0 * x + if x > 0.3 { 1e-9 } else { 0.0 };
    assert_continuous("step", &f, 0.3, 0.01, true, 1e-10);
}

#[test]
#[should_panic(expected = "|ΔE|")]
fn the_continuity_check_sees_a_one_sided_jump() {
    let f = |x: f64| 1.0 - x * x + if x > 0.0 { 1e-9 } else { 0.0 };
    assert_continuous("step", &f, 0.0, 0.05, false, 1e-10);
}
