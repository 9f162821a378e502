//! Shell construction: Caspar–Klug cell counts and 12 pentagons for all classes ((T,0), (T,T),
//! chiral), closed topology, mean cell volume 1 at thickness h̃, mirror-image chiral shells equal in
//! energy, random shells seeded and reproducible, bad input rejected.

use bubbly::constrained::SolverOptions;
use bubbly::params::{Tensions, Tissue};
use bubbly::shell::energy::{energy, volumes};
use bubbly::shell::measure::measure;
use bubbly::shell::{caspar_klug, minimise, random_shell};

#[test]
fn caspar_klug_counts_and_pentagons() {
    for (t1, t2) in [
        (1, 0),
        (1, 1),
        (2, 0),
        (2, 1),
        (1, 2),
        (3, 0),
        (3, 1),
        (2, 2),
        (4, 0),
        (5, 3),
        (7, 0),
        (6, 6),
    ] {
        let s = caspar_klug(t1, t2, 0.9, 0.9).unwrap();
        let t = (t1 * t1 + t1 * t2 + t2 * t2) as usize;
        let n = 10 * t + 2;
        assert_eq!(s.n_cells(), n, "({t1},{t2})");
        let nb = s.neighbours();
        assert_eq!(
            nb.iter().filter(|&&k| k == 5).count(),
            12,
            "({t1},{t2}) pentagons"
        );
        assert_eq!(
            nb.iter().filter(|&&k| k == 6).count(),
            n - 12,
            "({t1},{t2}) hexagons"
        );
        // Dual of a sphere triangulation: 2N − 4 corners, 3N − 6 lateral faces.
        assert_eq!(s.n_corners, 2 * n - 4);
        assert_eq!(s.laterals.len(), 3 * n - 6);
        // Thickness h̃ and mean volume 1.
        let v = volumes(&s);
        let mean = v.iter().sum::<f64>() / n as f64;
        assert!((mean - 1.0).abs() < 1e-10, "({t1},{t2}) mean volume {mean}");
        assert!(
            v.iter().all(|&x| x > 0.5 && x < 1.5),
            "({t1},{t2}) volumes out of range"
        );
        let h = Tissue::new(Tensions::equal(0.9).unwrap()).height;
        let (a, b) = (s.pos(s.apical(0)), s.pos(s.basal(0)));
        let ra = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        let rb = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
        // (1,0) and (1,1) are too small for h~ (even R_in = 0 holds more than N): scaled instead.
        if n > 40 {
            assert!(
                (rb - ra - h).abs() < 1e-12,
                "({t1},{t2}) thickness {} vs h~ {h}",
                rb - ra
            );
        }
    }
}

#[test]
fn mirror_chiral_shells_have_equal_minima() {
    let mut a = caspar_klug(2, 1, 1.1, 1.1).unwrap();
    let mut b = caspar_klug(1, 2, 1.1, 1.1).unwrap();
    let o = SolverOptions {
        tol: 1e-10,
        ..SolverOptions::vm()
    };
    let (ra, rb) = (minimise(&mut a, &o).unwrap(), minimise(&mut b, &o).unwrap());
    assert!(ra.converged() && rb.converged());
    println!("(2,1): {:.14}  (1,2): {:.14}", ra.energy, rb.energy);
    assert!(((ra.energy - rb.energy) / ra.energy).abs() < 1e-12);
    let (ma, mb) = (measure(&a), measure(&b));
    let (pa, pb) = (ma.class(5).unwrap(), mb.class(5).unwrap());
    assert!((pa.half_angle_deg_mean - pb.half_angle_deg_mean).abs() < 1e-8);
}

#[test]
fn random_shells_are_seeded() {
    let a = random_shell(150, 42, 1.0, 1.0).unwrap();
    let b = random_shell(150, 42, 1.0, 1.0).unwrap();
    let c = random_shell(150, 43, 1.0, 1.0).unwrap();
    assert_eq!(a.n_cells(), 150);
    assert!(
        a.x == b.x && a.cells == b.cells,
        "same seed, different shell"
    );
    assert!(a.x != c.x, "different seeds, same shell");
    let nb = a.neighbours();
    // Euler: Σ (6 − n) = 12 for any closed shell of 3-valent corners.
    assert_eq!(nb.iter().map(|&k| 6 - k as i64).sum::<i64>(), 12);
    assert!(energy(&a, &a.x).is_finite());
}

#[test]
fn bad_input_is_rejected() {
    assert!(caspar_klug(0, 0, 1.0, 1.0).is_err());
    assert!(caspar_klug(2, 0, -1.0, 1.0).is_err());
    assert!(caspar_klug(2, 0, 1.0, f64::NAN).is_err());
    assert!(random_shell(11, 1, 1.0, 1.0).is_err());
    assert!(random_shell(100, 1, 1.0, -0.1).is_err());
    let e = caspar_klug(0, 0, 1.0, 1.0).unwrap_err().to_string();
    assert!(e.contains("(0,0)"), "{e}");
}
