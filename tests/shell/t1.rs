//! T1 transitions let random shells reach a smooth, converged minimum: the topology stays a closed
//! shell (Σ(6 − n) = 12), volumes stay exact, and the energy ends below the fixed-topology run,
//! which stalls. Iteration limits only.

use bubbly::constrained::{SolverOptions, Termination};
use bubbly::shell::energy::volumes;
use bubbly::shell::t1::minimise_with_t1;
use bubbly::shell::{minimise, random_shell};

#[test]
fn random_shell_relaxes_with_t1() {
    let mut s = random_shell(200, 3, 1.0, 1.0).unwrap();
    let mut fixed = s.clone();
    let o = SolverOptions {
        tol: 1e-8,
        ..SolverOptions::vm()
    };
    // Iteration limits only (no wall clock): the fixed topology gets 3000 iterations.
    let rf = minimise(
        &mut fixed,
        &SolverOptions {
            max_iter: 3000,
            ..o.clone()
        },
    )
    .unwrap();
    let (rep, flips) = minimise_with_t1(&mut s, &o, 0.05, 50).unwrap();
    println!(
        "fixed topology: {} (E = {}); with {flips} T1s: {} (E = {}, {} iters)",
        rf.termination, rf.energy, rep.termination, rep.energy, rep.iterations
    );
    // Without T1s this shell stalls (as in minimise.rs), inside its 3000 iterations.
    assert!(
        matches!(rf.termination, Termination::Stalled { .. }),
        "{}",
        rf.termination
    );
    assert!(flips > 0);
    assert!(rep.converged(), "{}", rep.termination);
    assert!(rep.energy < rf.energy);
    assert_eq!(
        s.neighbours().iter().map(|&k| 6 - k as i64).sum::<i64>(),
        12
    );
    let err = volumes(&s)
        .iter()
        .fold(0.0f64, |m, v| m.max((v - 1.0).abs()));
    assert!(err <= 1e-10);
}
