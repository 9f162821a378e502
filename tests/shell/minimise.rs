//! Minimisation at fixed cell volumes: every cell ends at V = 1, the projected gradient is below
//! tolerance, the energy went down, and the icosahedral symmetry is kept (the 12 pentagons agree).

use bubbly::constrained::{SolverOptions, Termination};
use bubbly::shell::energy::volumes;
use bubbly::shell::measure::measure;
use bubbly::shell::{caspar_klug, minimise, random_shell};

#[test]
fn ck_shell_minimises_at_fixed_volumes() {
    let mut s = caspar_klug(4, 0, 0.9, 0.9).unwrap();
    let rep = minimise(
        &mut s,
        &SolverOptions {
            tol: 1e-9,
            ..SolverOptions::vm()
        },
    )
    .unwrap();
    println!("{}", rep.termination);
    println!(
        "iters {} E {} -> {} |p| {:.2e} dV {:.2e} t {:.2}s",
        rep.iterations,
        rep.initial_energy,
        rep.energy,
        rep.grad_norm,
        rep.max_volume_error,
        rep.wall_seconds
    );
    assert!(rep.converged(), "{}", rep.termination);
    assert!(rep.grad_norm < 1e-9);
    assert!(rep.energy < rep.initial_energy);
    let v = volumes(&s);
    let err = v.iter().fold(0.0f64, |m, v| m.max((v - 1.0).abs()));
    assert!(err <= 1e-10, "volume error {err}");
    assert!((err - rep.max_volume_error).abs() < 1e-12);
    // Pentagons are symmetry-equivalent: their opening angles agree.
    let m = measure(&s);
    let pent: Vec<f64> = m
        .cells
        .iter()
        .filter(|c| c.neighbours == 5)
        .map(|c| c.half_angle)
        .collect();
    let spread = pent.iter().cloned().fold(f64::MIN, f64::max)
        - pent.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread < 1e-6, "pentagon angles differ by {spread}");
}

/// Random shells keep their topology here (no T1 transitions), so short edges may want to shrink
/// through zero and the minimum can sit on a kink of the area function: the run must then say it did
/// not converge, and the volumes must still be exact at every accepted step. This shell (200 cells,
/// seed 3) is such a case: its stall test fires (|p| stays ~3 after 2000 iterations) well inside
/// the 3000-iteration limit.
#[test]
fn random_shell_reports_honestly() {
    let mut s = random_shell(200, 3, 1.0, 1.0).unwrap();
    let rep = minimise(
        &mut s,
        &SolverOptions {
            tol: 1e-8,
            // An iteration limit, not a time limit: the outcome must not depend on the machine.
            max_iter: 3000,
            ..SolverOptions::vm()
        },
    )
    .unwrap();
    println!(
        "{} iters {} t {:.2}",
        rep.termination, rep.iterations, rep.wall_seconds
    );
    assert!(
        matches!(rep.termination, Termination::Stalled { .. }),
        "{}",
        rep.termination
    );
    assert!(
        !rep.converged() && rep.grad_norm > 1e-8,
        "{}",
        rep.termination
    );
    assert!(rep.energy < rep.initial_energy);
    let v = volumes(&s);
    let err = v.iter().fold(0.0f64, |m, v| m.max((v - 1.0).abs()));
    assert!(err <= 1e-10, "volume error {err}");
}

/// Hexagon heights approach the mean-field h̃ as the shell grows (curvature effects fade).
#[test]
fn hexagon_heights_approach_h_tilde() {
    let h = bubbly::params::Tissue::new(bubbly::params::Tensions::equal(0.9).unwrap()).height;
    let mut last = f64::INFINITY;
    for t in [2, 4, 8] {
        let mut s = caspar_klug(t, 0, 0.9, 0.9).unwrap();
        let rep = minimise(&mut s, &SolverOptions::vm()).unwrap();
        assert!(rep.converged(), "{}", rep.termination);
        let hh = measure(&s).class(6).unwrap().height_mean;
        let d = (hh - h).abs() / h;
        println!("({t},0): hexagon height {hh:.5}, h~ {h:.5}, rel diff {d:.2e}");
        assert!(d < last, "({t},0) hexagon height moved away from h~");
        last = d;
    }
    assert!(last < 0.01);
}

/// A rigidly moved start (rotation + translation) reaches the same minimum: rigid motions are zero
/// modes of E and V and must not stall or change the minimisation.
#[test]
fn rigid_motions_do_not_matter() {
    let mut a = caspar_klug(3, 1, 1.0, 0.8).unwrap();
    let mut b = a.clone();
    let (c, s) = (0.6f64.cos(), 0.6f64.sin());
    for v in b.x.chunks_mut(3) {
        let (x, y, z) = (v[0], v[1], v[2]);
        v[0] = c * x - s * z + 3.0;
        v[1] = y - 2.0;
        v[2] = s * x + c * z + 0.5;
    }
    let o = SolverOptions {
        tol: 1e-9,
        ..SolverOptions::vm()
    };
    let (ra, rb) = (minimise(&mut a, &o).unwrap(), minimise(&mut b, &o).unwrap());
    assert!(
        ra.converged() && rb.converged(),
        "{} / {}",
        ra.termination,
        rb.termination
    );
    println!(
        "E {:.14} vs {:.14}; iterations {} vs {}",
        ra.energy, rb.energy, ra.iterations, rb.iterations
    );
    assert!(((ra.energy - rb.energy) / ra.energy).abs() < 1e-11);
}
