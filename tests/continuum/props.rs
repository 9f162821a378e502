//! proptest over the whole input domain of the continuum calculator, in and out of domain:
//! no panic, no NaN; a solved state satisfies V = 1, Young–Laplace and the smaller root; an Err
//! is `Infeasible`, and inside the domain it is confirmed by a brute-force root search; every
//! energy that is returned is finite. Seeds are proptest's own (failures persist and shrink).

use crate::common as continuum_common;

use bubbly::continuum::ContinuumError;
use bubbly::continuum::core::DefectCell;
use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::continuum::tissue::{self, CapArc};
use bubbly::params::{Formulas, FreeCap, Polygon, Tensions, Tissue};
use continuum_common::{check_state, oracle_has_root, scene_kind, scene_or_refusal};
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_2;

/// Half angles: mostly a fraction of the largest feasible one (so that most points are solvable),
/// plus raw values: anywhere in [0, π/2), negatives, beyond π/2, and the special values.
#[derive(Debug, Clone, Copy)]
enum Angle {
    Fraction(f64),
    Raw(f64),
}

impl Angle {
    fn value(self, top: f64) -> f64 {
        match self {
            Angle::Fraction(f) => f * top,
            Angle::Raw(x) => x,
        }
    }
}

fn half_angle() -> impl Strategy<Value = Angle> {
    prop_oneof![
        6 => (0.0..=1.0f64).prop_map(Angle::Fraction),
        2 => (0.0..FRAC_PI_2).prop_map(Angle::Raw),
        1 => (-2.0..0.0f64).prop_map(Angle::Raw),
        1 => (FRAC_PI_2..4.0f64).prop_map(Angle::Raw),
        1 => prop::sample::select(vec![0.0, -0.0, 1e-300, 1e-12, FRAC_PI_2, f64::NAN, f64::INFINITY, f64::NEG_INFINITY])
            .prop_map(Angle::Raw),
    ]
}

/// Edge fractions of the vertex line (1 = on it, > 1 above it) or raw out-of-domain edges.
#[derive(Debug, Clone, Copy)]
enum Edge {
    Fraction(f64),
    Raw(f64),
}

fn edge() -> impl Strategy<Value = Edge> {
    prop_oneof![
        6 => (0.0..=1.0f64).prop_map(Edge::Fraction),
        1 => prop::sample::select(vec![0.0, 1e-12, 1.0 - 1e-12, 1.0, 1.0 + 1e-9, 2.0]).prop_map(Edge::Fraction),
        1 => prop::sample::select(vec![-1.0, -1e-300, 1e10, f64::NAN, f64::INFINITY, 0.0]).prop_map(Edge::Raw),
        1 => (0.0..5.0f64).prop_map(Edge::Raw),
    ]
}

fn free_cap() -> impl Strategy<Value = FreeCap> {
    prop_oneof![Just(FreeCap::Basal), Just(FreeCap::Apical)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    #[test]
    fn cap_solve_never_nan_and_err_means_infeasible(
        n in 3u32..=12,
        g_a in 0.05..5.0f64,
        g_b in 0.05..5.0f64,
        equal in any::<bool>(),
        fc in free_cap(),
        d in half_angle(),
        e in edge(),
    ) {
        let g_b = if equal { g_a } else { g_b };
        let t = Tensions::new(g_a, g_b).unwrap();
        let c = DefectCell::new(Polygon::new(n).unwrap(), t, Tissue::new(t).height, fc).unwrap();
        let d = d.value(c.max_half_angle().min(FRAC_PI_2 - 1e-9));
        let a_max = c.a_max(d);
        let a = match e {
            Edge::Fraction(s) => s * a_max.unwrap_or(1.0),
            Edge::Raw(a) => a,
        };
        let in_domain = d.is_finite() && a.is_finite() && d >= 0.0 && a >= 0.0
            && a_max.is_some_and(|m| a <= m);
        match c.solve(d, a) {
            Ok(s) => {
                prop_assert!(d.is_finite() && a.is_finite() && d >= 0.0 && a >= 0.0);
                prop_assert!(a_max.is_some_and(|m| a <= m * (1.0 + 1e-13)), "solved above the vertex line");
                if let Err(msg) = check_state(&c, d, a, &s) {
                    return Err(TestCaseError::fail(format!("{msg} at δ/2 {d}, a {a}")));
                }
            }
            Err(err) => {
                prop_assert!(matches!(err, ContinuumError::Infeasible { .. }), "{}", err);
                if in_domain {
                    prop_assert!(!oracle_has_root(&c, d, a), "Err ({}) but a cap root exists", err);
                }
            }
        }
    }

    #[test]
    fn tissue_terms_finite_or_domain_error(
        r0 in prop_oneof![3 => 1e-3..3.0f64, 1 => Just(0.0), 1 => -1.0..0.0f64, 1 => Just(f64::NAN)],
        ratio in prop_oneof![4 => 1.0..1e3f64, 1 => 0.0..1.0f64, 1 => Just(f64::INFINITY)],
        th in prop_oneof![4 => 1e-3..FRAC_PI_2, 1 => FRAC_PI_2..3.0f64, 1 => -1.0..0.0f64],
        frac in prop_oneof![4 => 0.0..1.0f64, 1 => 1.0..2.0f64, 1 => Just(f64::NAN)],
        kappa in 0.01..10.0f64,
        q_s in prop_oneof![Just(1.0 / 6.0), Just(0.0), Just(-1.0 / 6.0), -1.0..0.95f64],
    ) {
        let r_b = r0 * ratio;
        let d = th * frac;
        match CapArc::new(r0, r_b, d, th) {
            Ok(arc) => {
                prop_assert!(arc.radius.is_finite() && arc.radius > 0.0 && arc.rho.is_finite());
                for f in [Formulas::Corrected, Formulas::Printed] {
                    let e = tissue::e_mean(kappa, &arc, f);
                    // r0 = 0 with ρ ≠ 0 makes ∫H² dS diverge (log) at the centre: +∞, never NaN.
                    prop_assert!(!e.is_nan(), "E_mean NaN at {:?}", arc);
                    prop_assert!(e.is_finite() || (arc.r0 == 0.0 && arc.rho != 0.0), "E_mean {} at {:?}", e, arc);
                    prop_assert!(e >= 0.0);
                }
                prop_assert!(tissue::e_gauss(kappa, d, th).is_finite());
                let s = tissue::e_stretch(1.5, q_s, d, r0, r_b);
                prop_assert!(s.is_finite() && s >= 0.0, "E_stretch {} at r0 {}, R_B {}", s, r0, r_b);
            }
            Err(ContinuumError::Domain(_)) => {
                let ok = r0 >= 0.0 && r_b > r0 && r_b.is_finite() && d >= 0.0 && d < th && th < FRAC_PI_2;
                prop_assert!(!ok, "rejected a valid arc r0 {} R_B {} δ/2 {} θ_B {}", r0, r_b, d, th);
            }
            Err(e) => return Err(TestCaseError::fail(format!("unexpected {e}"))),
        }
        if (0.0..1.0).contains(&q_s) {
            for f in [Formulas::Corrected, Formulas::Printed] {
                prop_assert!(tissue::cone_prefactor(q_s, f).is_finite());
                prop_assert!(tissue::e_cone(kappa, q_s, 1.0 + ratio.min(1e3), f).is_finite());
            }
        }
    }
}

/// Every scene over (and beyond) its parameters and domain: never NaN; in the domain
/// (`Scene::new` accepts the parameters, 0 ≤ δ/2 < δ/2_max, 0 ≤ a ≤ a_max(δ/2)) finite terms,
/// V = 1 and R_B > r0, or an `Infeasible` error; parameters are refused with a parameter or domain
/// error. Scene points cost an R_B minimisation each: 600 cases, at least 100 in the domain
/// (about 190 are).
#[test]
fn scene_energies_finite_or_err() {
    let strategy = (
        scene_kind(),
        3u32..=12,
        0.05..5.0f64,
        prop_oneof![Just(None), (0.05..5.0f64).prop_map(Some)],
        prop_oneof![1.0..30.0f64, 0.01..1.0f64],
        0.0..1.0f64,
        free_cap(),
        half_angle(),
        edge(),
    );
    continuum_common::run_counting(
        file!(),
        600,
        100,
        strategy,
        |(kind, n, g, g_def, rbg, tau, fc, d, e)| {
            let mut spec = SceneSpec::new(kind, n, g).unwrap();
            spec.rbg_over_h = Some(rbg);
            spec.tau = tau;
            spec.options.free_cap = fc;
            spec.defect = g_def.map(|x| Tensions::equal(x).unwrap());
            let Some(sc) = scene_or_refusal(spec)? else {
                return Ok(false);
            };
            let d = d.value(sc.half_angle_max());
            let a_max = sc.cell.a_max(d);
            let a = match e {
                Edge::Fraction(s) => s * a_max.unwrap_or(1.0),
                Edge::Raw(a) => a,
            };
            let in_domain =
                d >= 0.0 && d < sc.half_angle_max() && a >= 0.0 && a_max.is_some_and(|m| a <= m);
            match sc.evaluate(d, a) {
                Ok(ev) => {
                    let t = ev.terms;
                    for (name, v) in [
                        ("core", t.core),
                        ("mean", t.mean),
                        ("gauss", t.gauss),
                        ("cone", t.cone),
                        ("stretch", t.stretch),
                        ("bndry", t.bndry),
                        ("line", t.line),
                        ("total", t.total),
                    ] {
                        prop_assert!(
                            v.is_finite(),
                            "{} = {} at {:?} δ/2 {} a {}",
                            name,
                            v,
                            kind,
                            d,
                            a
                        );
                    }
                    prop_assert!((ev.core.volume - 1.0).abs() <= 1e-12);
                    if let Some(r_b) = ev.r_b {
                        prop_assert!(r_b.is_finite() && r_b > ev.r0.unwrap());
                    }
                }
                Err(err) => {
                    if in_domain {
                        prop_assert!(
                            matches!(err, ContinuumError::Infeasible { .. }),
                            "in the domain: {} at {:?} δ/2 {} a {}",
                            err,
                            kind,
                            d,
                            a
                        );
                    }
                    // A NaN may only be echoed back from a NaN input.
                    let msg = err.to_string();
                    prop_assert!(!msg.contains("NaN") || d.is_nan() || a.is_nan(), "{}", msg);
                }
            }
            Ok(in_domain)
        },
    );
}

#[test]
fn bad_parameters_are_errors_not_panics() {
    for g in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(Tensions::new(g, 1.0).is_err());
        assert!(Tensions::new(1.0, g).is_err());
        assert!(SceneSpec::new(SceneKind::Tip, 5, g).is_err());
    }
    assert!(Polygon::new(2).is_err());
    let t = Tensions::equal(0.9).unwrap();
    for h in [0.0, -1.0, f64::NAN] {
        assert!(DefectCell::new(Polygon::pentagon(), t, h, FreeCap::Basal).is_err());
    }
}

#[test]
fn screened_scene_at_a_collapsed_core_is_finite() {
    // The case CI's proptest found: δ/2 = 1e-300, a = 0 made R_B/r0 overflow and E_stretch NaN.
    let mut spec = SceneSpec::new(SceneKind::Screened, 3, 3.6223066937411192).unwrap();
    spec.rbg_over_h = Some(1.0);
    spec.options.free_cap = FreeCap::Basal;
    let sc = Scene::new(spec).unwrap();
    for d in [1e-300, 5e-324, 1e-200] {
        match sc.evaluate(d, 0.0) {
            Ok(ev) => assert!(
                ev.terms.total.is_finite() && ev.terms.stretch.is_finite(),
                "{d}: {:?}",
                ev.terms
            ),
            Err(e) => assert!(!e.to_string().contains("NaN"), "{d}: {e}"),
        }
    }
}
