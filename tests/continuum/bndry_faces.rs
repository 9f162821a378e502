//! The boundary term's face count (`eq:extrusion_boundary_defect_energy`, option `bndry_faces`):
//! the printed literal 5 (`five`) against the defect's own n (`n`, default), wired through the
//! screened scene.

use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::params::{BndryFaces, Options};
use std::f64::consts::PI;

fn screened(n: u32, gamma: f64, faces: BndryFaces) -> Scene {
    let mut s = SceneSpec::new(SceneKind::Screened, n, gamma).unwrap();
    s.rbg_over_h = Some(5.0);
    s.options.bndry_faces = faces;
    Scene::new(s).unwrap()
}

/// Points (δ/2 in degrees, a as a fraction of the vertex line's a_max) inside the screened scene's
/// domain at Γ = 0.9, R_bg/h̃ = 5 (δ/2 < π/2 − γ/2 ≈ 9.6°).
const POINTS: [(f64, f64); 5] = [(0.0, 0.5), (2.0, 0.1), (4.5, 0.8), (7.0, 0.35), (9.0, 0.0)];

#[test]
fn five_reading_of_a_hexagon_matches_a_hand_computation() {
    // By hand, for a regular hexagon: tan(π/6) = 1/√3, so the basal edge is
    // b = a + 2 h̃ sin(δ/2)/√3 (the inradius grows by h̃ sin(δ/2) along the slant h̃), the mid-plane
    // inradius is r0 = (√3/2)(a + b)/2, and one lateral trapezoid has area h̃ (a + b)/2. The printed
    // formula with its literal 5 and η = √3/2 is 5 h̃/4 (2a + h̃ sin(δ/2)·2/√3) = 5 h̃ (a + b)/4:
    // five halves of trapezoids, less π r0 h̃. The n reading counts six.
    let gamma: f64 = 0.9;
    let h = 2f64.cbrt() * 3f64.powf(-1.0 / 6.0) * (2.0 * gamma).powf(2.0 / 3.0);
    let five = screened(6, gamma, BndryFaces::Five);
    let six = screened(6, gamma, BndryFaces::N);
    assert!((five.tissue.height - h).abs() < 1e-14 * h);
    for (deg, frac) in POINTS {
        let d = deg.to_radians();
        let a = frac * five.cell.a_max(d).unwrap();
        let b = a + 2.0 * h * d.sin() / 3f64.sqrt();
        let r0 = 3f64.sqrt() / 2.0 * (a + b) / 2.0;
        let trapezoid = h * (a + b) / 2.0;
        let want_five = 5.0 * trapezoid / 2.0 - PI * r0 * h;
        let want_six = 6.0 * trapezoid / 2.0 - PI * r0 * h;
        let ev5 = five.evaluate(d, a).unwrap();
        let ev6 = six.evaluate(d, a).unwrap();
        let scale = 3.0 * trapezoid; // half the hexagon's lateral area
        assert!(
            (ev5.terms.bndry - want_five).abs() < 1e-12 * scale,
            "δ/2 {deg}°, a {a}: five {} vs hand {want_five}",
            ev5.terms.bndry
        );
        assert!(
            (ev6.terms.bndry - want_six).abs() < 1e-12 * scale,
            "δ/2 {deg}°, a {a}: n {} vs hand {want_six}",
            ev6.terms.bndry
        );
        // Only the boundary term changes: the totals differ by one half trapezoid.
        let dt = ev6.terms.total - ev5.terms.total;
        assert!(
            (dt - trapezoid / 2.0).abs() < 1e-12 * ev6.terms.total.abs().max(1.0),
            "δ/2 {deg}°, a {a}: total differs by {dt}, want {}",
            trapezoid / 2.0
        );
        assert_eq!(ev5.terms.core, ev6.terms.core);
        assert_eq!(ev5.terms.mean, ev6.terms.mean);
        assert_eq!(ev5.terms.gauss, ev6.terms.gauss);
        assert_eq!(ev5.terms.stretch, ev6.terms.stretch);
    }
}

#[test]
fn n_and_five_readings_agree_for_a_pentagon() {
    for gamma in [0.6, 0.9, 1.2] {
        let n = screened(5, gamma, BndryFaces::N);
        let five = screened(5, gamma, BndryFaces::Five);
        let top = n.half_angle_max();
        for (deg, frac) in POINTS {
            let d = deg.to_radians().min(top);
            let a = frac * n.cell.a_max(d).unwrap();
            let (e_n, e_5) = (n.evaluate(d, a).unwrap(), five.evaluate(d, a).unwrap());
            assert_eq!(e_n.terms, e_5.terms, "Γ {gamma}, δ/2 {deg}°, a {a}");
        }
    }
}

#[test]
fn options_json_without_bndry_faces_reads_as_n() {
    // JSON written before the option existed (cached runs) still loads, as the default reading.
    let old = r#"{"r0":"mid","free_cap":"basal","k_ico":"in-bending","formulas":"corrected"}"#;
    let o: Options = serde_json::from_str(old).unwrap();
    assert_eq!(o, Options::default());
    assert_eq!(o.bndry_faces, BndryFaces::N);
    let five = Options {
        bndry_faces: BndryFaces::Five,
        ..Options::default()
    };
    let s = serde_json::to_string(&five).unwrap();
    assert!(s.contains(r#""bndry_faces":"five""#), "{s}");
    assert_eq!(serde_json::from_str::<Options>(&s).unwrap(), five);
}
