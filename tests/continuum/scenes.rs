//! Scenes and solvers: the R_B minimum, the VM reference, landscapes, descents and folds.

use crate::common::{scene_kind, scene_or_refusal};
use bubbly::continuum::ContinuumError;
use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::continuum::solve;
use bubbly::params::Tensions;
use proptest::prelude::*;

fn scene(kind: SceneKind, n: u32, gamma: f64) -> Scene {
    let mut s = SceneSpec::new(kind, n, gamma).unwrap();
    if matches!(kind, SceneKind::Screened | SceneKind::Line) {
        s.rbg_over_h = Some(5.0);
    }
    Scene::new(s).unwrap()
}

#[test]
fn buckling_radius_is_the_minimum_of_the_total_energy() {
    // Perturbing R_B away from the solver's choice must raise the energy; a brute-force scan over
    // R_B finds no lower value.
    let tip = scene(SceneKind::Tip, 5, 0.9);
    for &(deg, frac) in &[(3.0, 0.5), (12.0, 0.3), (20.0, 0.0), (25.0, 0.9)] {
        let h = f64::to_radians(deg);
        let a = tip.cell.a_max(h).unwrap() * frac;
        let ev = tip.evaluate(h, a).unwrap();
        let r_b = ev.r_b.unwrap();
        let r0 = ev.r0.unwrap();
        let at = |rb: f64| {
            let mut sc = tip;
            sc.rb = bubbly::continuum::scene::RbMode::Fixed(rb);
            sc.energy(h, a).unwrap()
        };
        let e0 = at(r_b);
        assert!((e0 - ev.terms.total).abs() < 1e-12 * e0.abs());
        let mut best = f64::INFINITY;
        for k in 1..2000 {
            let rb = r0 * (1.0 + 0.005 * k as f64);
            best = best.min(at(rb));
        }
        assert!(
            e0 <= best + 1e-12 * e0.abs(),
            "δ/2 = {deg}°: {e0} vs scan {best}"
        );
        assert!(at(r_b * 1.01) > e0 && at(r_b * 0.99) > e0);
    }
}

#[test]
fn tip_landscape_on_the_vertex_line_equals_the_tip_vm_curve() {
    let tip = scene(SceneKind::Tip, 5, 0.9);
    let vm = scene(SceneKind::TipVm, 5, 0.9);
    for deg in [0.0, 5.0, 10.0, 20.0, 28.0] {
        let h = f64::to_radians(deg);
        let a = tip.cell.a_max(h).unwrap();
        let e_tip = tip.energy(h, a).unwrap();
        let e_vm = solve::vertex_line_energy(&vm, h).unwrap().terms.total;
        assert!(
            (e_tip - e_vm).abs() < 1e-10 * e_vm.abs(),
            "{deg}: {e_tip} vs {e_vm}"
        );
    }
    let r1 = solve::vm_reference(&tip).unwrap();
    let r2 = solve::vm_reference(&vm).unwrap();
    assert!((r1.energy - r2.energy).abs() < 1e-12 * r1.energy.abs());
}

#[test]
fn vm_reference_is_a_minimum_along_the_vertex_line() {
    for g in [0.5, 0.9, 1.3] {
        let vm = scene(SceneKind::TipVm, 5, g);
        let r = solve::vm_reference(&vm).unwrap();
        let top = vm.half_angle_max();
        for k in 0..=400 {
            let h = top * k as f64 / 400.0;
            if let Ok(e) = solve::vertex_line_energy(&vm, h) {
                assert!(
                    e.terms.total >= r.energy - 1e-10,
                    "Γ = {g}: δ/2 = {h} beats the reference"
                );
            }
        }
    }
}

#[test]
fn landscape_is_deterministic_across_thread_counts() {
    let tip = scene(SceneKind::Tip, 5, 0.9);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let l1 = one.install(|| solve::landscape(&tip, 31, 29).unwrap());
    let l2 = solve::landscape(&tip, 31, 29).unwrap();
    assert_eq!(l1, l2);
    // Points above the vertex line are infeasible, points below feasible.
    for (i, &h) in l1.half_angles.iter().enumerate() {
        let m = tip.cell.a_max(h);
        for (j, &a) in l1.edges.iter().enumerate() {
            let v = l1.energies[i * l1.edges.len() + j];
            match m {
                Some(m) if a <= m => assert!(v.is_some_and(f64::is_finite), "({h}, {a})"),
                Some(m) if a > m * (1.0 + 1e-12) => {
                    assert!(v.is_none(), "({h}, {a}) above the vertex line")
                }
                None => assert!(v.is_none()),
                _ => {}
            }
        }
    }
}

#[test]
fn descent_ends_at_a_stationary_point_below_its_start() {
    for (kind, g) in [
        (SceneKind::Tip, 0.65),
        (SceneKind::Tip, 0.9),
        (SceneKind::Tip, 1.3),
        (SceneKind::Screened, 0.9),
    ] {
        let sc = scene(kind, 5, g);
        let r = solve::vm_reference(&sc).unwrap();
        let m = solve::local_minimum(&sc, r.half_angle, r.a).unwrap();
        assert!(m.converged, "{kind:?} Γ = {g}: {m:?}");
        assert!(m.energy <= r.energy + 1e-12);
        // No feasible neighbour is lower (a local minimum on the box, in (δ/2, a)).
        for (dh, da) in [
            (1e-4, 0.0),
            (-1e-4, 0.0),
            (0.0, 1e-4),
            (0.0, -1e-4),
            (1e-4, 1e-4),
            (-1e-4, -1e-4),
        ] {
            if let Ok(e) = sc.energy(m.half_angle + dh, m.a + da) {
                assert!(
                    e >= m.energy - 1e-9,
                    "{kind:?} Γ = {g}: neighbour lower by {}",
                    m.energy - e
                );
            }
        }
    }
}

#[test]
fn papers_tip_regimes_below_and_above_half() {
    // `sec:continuum`: for Γ < 0.5 extrusion is reached from the VM reference without a barrier;
    // for Γ > 0.5 a bulged minimum and the extruded corner coexist.
    let low = scene(SceneKind::Tip, 5, 0.35);
    let r = solve::vm_reference(&low).unwrap();
    assert!(
        solve::local_minimum(&low, r.half_angle, r.a)
            .unwrap()
            .extruded
    );
    for g in [0.65, 0.9] {
        let sc = scene(SceneKind::Tip, 5, g);
        let r = solve::vm_reference(&sc).unwrap();
        let m = solve::local_minimum(&sc, r.half_angle, r.a).unwrap();
        assert!(!m.extruded, "Γ = {g}");
        let corner = solve::local_minimum(&sc, 1e-3, 1e-3).unwrap();
        assert!(
            corner.extruded,
            "Γ = {g}: the extruded corner is a local minimum too"
        );
    }
}

#[test]
fn critical_tension_brackets_the_fold() {
    let mut spec = SceneSpec::new(SceneKind::Screened, 5, 0.9).unwrap();
    spec.rbg_over_h = Some(5.0);
    let c = solve::critical_defect_tension(&spec, 1e-7).unwrap();
    assert!(c.bracket <= 1e-7);
    let above = solve::with_defect_tension(&spec, c.gamma_defect_crit + 1e-5).unwrap();
    let m = solve::local_minimum(&above, c.last_bulged.half_angle, c.last_bulged.a).unwrap();
    assert!(!m.extruded, "just above the fold the bulged minimum exists");
    let below = solve::with_defect_tension(&spec, c.gamma_defect_crit - 1e-5).unwrap();
    let m = solve::local_minimum(&below, c.last_bulged.half_angle, c.last_bulged.a).unwrap();
    assert!(
        m.extruded,
        "just below the fold the descent reaches the extruded corner"
    );
}

#[test]
fn critical_tension_reports_a_converged_bulged_minimum() {
    // Just below the fold a descent can stop at its iteration limit on its way to the extruded
    // corner (n = 5, R_bg/h̃ = 4 did, at |p| = 0.2); such a point is neither bulged nor a minimum.
    for n in [5, 6] {
        for r in [4.0, 5.0, 8.0] {
            let mut spec = SceneSpec::new(SceneKind::Screened, n, 0.9).unwrap();
            spec.rbg_over_h = Some(r);
            let c = solve::critical_defect_tension(&spec, 1e-7).unwrap();
            let m = c.last_bulged;
            assert!(
                m.converged && !m.extruded && m.projected_gradient < 1e-6,
                "n {n}, R_bg/h̃ {r}: last bulged {m:?}"
            );
        }
    }
}

#[test]
fn without_the_bending_terms_the_critical_tension_does_not_depend_on_r_bg() {
    // R_bg enters the screened scene only through θ_B = arcsin(R_B/R_bg): in E_mean, E_gauss and
    // the bound δ/2 < θ_B. With both bending terms off, a fold that stays off the bound is the same
    // for every R_bg.
    let off = |mut s: Scene| {
        s.terms.mean = false;
        s.terms.gauss = false;
        s
    };
    for n in [5, 6] {
        let at = |r: f64| {
            let mut spec = SceneSpec::new(SceneKind::Screened, n, 0.9).unwrap();
            spec.rbg_over_h = Some(r);
            let c = solve::critical_defect_tension_with(&spec, 1e-7, &off).unwrap();
            let theta_b = solve::with_defect_tension(&spec, 0.9).unwrap().theta_b;
            assert!(
                c.last_bulged.half_angle < theta_b * (1.0 - 1e-3),
                "n {n}, R {r}"
            );
            c.gamma_defect_crit
        };
        let g2 = at(2.0);
        for r in [5.0, 20.0] {
            assert!((at(r) - g2).abs() < 1e-6, "n {n}: R_bg/h̃ {r} vs 2");
        }
        // ... and differs from the full scene's, so the switch is not a no-op.
        let mut spec = SceneSpec::new(SceneKind::Screened, n, 0.9).unwrap();
        spec.rbg_over_h = Some(5.0);
        let full = solve::critical_defect_tension(&spec, 1e-7).unwrap();
        assert!((full.gamma_defect_crit - g2).abs() > 1e-2);
    }
}

#[test]
fn scenes_reject_bad_input() {
    assert!(SceneSpec::new(SceneKind::Tip, 5, -0.1).is_err());
    assert!(
        Scene::new(SceneSpec::new(SceneKind::Tip, 6, 0.9).unwrap()).is_err(),
        "no cone for a hexagon"
    );
    assert!(Scene::new(SceneSpec::new(SceneKind::Tip, 2, 0.9).unwrap()).is_err());
    let mut s = SceneSpec::new(SceneKind::Screened, 5, 0.9).unwrap();
    assert!(Scene::new(s).is_err(), "screened needs R_bg");
    s.rbg_over_h = Some(0.5);
    assert!(Scene::new(s).is_err(), "R_bg <= R_B");
    s.rbg_over_h = Some(5.0);
    s.tau = -1.0;
    assert!(Scene::new(s).is_err());
}

/// Every scene, anywhere in (and beyond) its domain: a finite energy with V = 1, or an error;
/// in the domain (0 ≤ δ/2 < δ/2_max, 0 ≤ a ≤ a_max(δ/2)) only an `Infeasible` one. 256 cases, at
/// least 60 in the domain (about 110 are; before δ/2 was drawn as a fraction of its range, 20).
#[test]
fn scene_energies_are_finite_or_errors() {
    let strategy = (
        scene_kind(),
        3u32..10,
        0.05f64..4.0,
        0.05f64..4.0,
        0.5f64..30.0,
        // δ/2 and a as fractions of their largest values, a little beyond both ends.
        -0.1f64..1.2,
        -0.1f64..1.2,
    );
    crate::common::run_counting(
        file!(),
        256,
        60,
        strategy,
        |(kind, n, g, gd, rbg, h_frac, frac)| {
            let mut s = SceneSpec::new(kind, n, g).unwrap();
            s.rbg_over_h = Some(rbg);
            s.tau = 0.05;
            s.defect = Some(Tensions::equal(gd).unwrap());
            let Some(sc) = scene_or_refusal(s)? else {
                return Ok(false);
            };
            let h = h_frac * sc.half_angle_max();
            let a_max = sc.cell.a_max(h.max(0.0));
            let a = a_max.unwrap_or(1.0) * frac;
            let in_domain = h >= 0.0
                && h < sc.half_angle_max()
                && (0.0..=1.0).contains(&frac)
                && a_max.is_some();
            match sc.evaluate(h, a) {
                Ok(ev) => {
                    prop_assert!(ev.terms.total.is_finite(), "{ev:?}");
                    prop_assert!((ev.core.volume - 1.0).abs() < 1e-12);
                }
                Err(err) => prop_assert!(
                    !in_domain || matches!(err, ContinuumError::Infeasible { .. }),
                    "in the domain: {} at {:?} δ/2 {} a {}",
                    err,
                    kind,
                    h,
                    a
                ),
            }
            Ok(in_domain)
        },
    );
}

#[test]
fn descent_leaves_the_collapsed_vertex_line_end() {
    // At Γ = 1.4 the VM reference sits at the vertex line's end (a = 0), a spurious stationary point
    // of the box coordinates; the bubbly minimum below it is the fully bulged state.
    let sc = scene(SceneKind::Tip, 5, 1.4);
    let r = solve::vm_reference(&sc).unwrap();
    assert!(r.collapsed, "{r:?}");
    let m = solve::local_minimum(&sc, r.half_angle, r.a).unwrap();
    let fb = solve::fully_bulged(&sc)
        .unwrap()
        .expect("a fully bulged minimum exists");
    assert!(m.energy < r.energy - 0.1, "{m:?} vs {r:?}");
    assert!(
        (m.energy - fb.1).abs() < 1e-8 && m.a < 1e-9,
        "{m:?} vs {fb:?}"
    );
}
