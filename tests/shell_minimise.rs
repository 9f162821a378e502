//! Minimisation at fixed cell volumes: every cell ends at V = 1, the projected gradient is below
//! tolerance, the energy went down, and the icosahedral symmetry is kept (the 12 pentagons agree).

use bubbly::shell::energy::volumes;
use bubbly::shell::measure::measure;
use bubbly::shell::{MinimiseOptions, caspar_klug, minimise, random_shell};

#[test]
fn ck_shell_minimises_at_fixed_volumes() {
    let mut s = caspar_klug(4, 0, 0.9, 0.9).unwrap();
    let rep = minimise(
        &mut s,
        &MinimiseOptions {
            tol: 1e-9,
            ..Default::default()
        },
    )
    .unwrap();
    println!("{}", rep.message);
    println!(
        "iters {} E {} -> {} |p| {:.2e} dV {:.2e} t {:.2}s",
        rep.iterations,
        rep.initial_energy,
        rep.energy,
        rep.grad_norm,
        rep.max_volume_error,
        rep.wall_seconds
    );
    assert!(rep.converged, "{}", rep.message);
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
/// not converge, and the volumes must still be exact at every accepted step.
#[test]
fn random_shell_reports_honestly() {
    let mut s = random_shell(200, 3, 1.0, 1.0).unwrap();
    let rep = minimise(
        &mut s,
        &MinimiseOptions {
            tol: 1e-8,
            max_seconds: Some(3.0),
            ..Default::default()
        },
    )
    .unwrap();
    println!(
        "{} iters {} t {:.2}",
        rep.message, rep.iterations, rep.wall_seconds
    );
    assert_eq!(rep.converged, rep.grad_norm < 1e-8);
    if !rep.converged {
        assert!(rep.message.starts_with("not converged"), "{}", rep.message);
    }
    assert!(rep.energy < rep.initial_energy);
    let v = volumes(&s);
    let err = v.iter().fold(0.0f64, |m, v| m.max((v - 1.0).abs()));
    assert!(err <= 1e-10, "volume error {err}");
}
