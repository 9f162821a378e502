//! The VM arbiter (docs/validation.md, "What the shells say"): the default option set's tip-vm
//! δ/2 against the pentagons of the (4,0), (8,0) and (12,0) VM shells bubbly computes at
//! Γ = 0.6, 0.9, 1.2. The RMS bounds are bubbly's measured values (1.30°, 2.16°, 1.59° on
//! 2026-12-18) rounded up to 0.1°; the docs' 2.0° is against the (20,0) shells over Γ = 0.4–1.4 (`cargo run --release --example arbiter`).
//! Surface Evolver checks the VM energy on the (2,0) shell (`evolver.rs`); on these shells its
//! `g 2` takes minutes each, so they are not compared here.

use bubbly::constrained::SolverOptions;
use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::continuum::solve;
use bubbly::shell::measure::measure;
use bubbly::shell::{caspar_klug, minimise};

const GAMMAS: [f64; 3] = [0.6, 0.9, 1.2];
/// (T, bound on the RMS difference of δ/2, degrees).
const SHELLS: [(u32, f64); 3] = [(4, 1.4), (8, 2.2), (12, 1.6)];

#[test]
fn default_tip_vm_follows_the_vm_shells_pentagons() {
    for (t, bound) in SHELLS {
        let mut sum = 0.0;
        for g in GAMMAS {
            let mut s = caspar_klug(t, 0, g, g).unwrap();
            let rep = minimise(&mut s, &SolverOptions::vm()).unwrap();
            assert!(rep.converged(), "({t},0) Γ = {g}: {}", rep.termination);
            let p = measure(&s).class(5).unwrap().half_angle_deg_mean;
            // SceneSpec::new: the default option set.
            let spec = SceneSpec::new(SceneKind::TipVm, 5, g).unwrap();
            let c = solve::vm_reference(&Scene::new(spec).unwrap())
                .unwrap()
                .half_angle
                .to_degrees();
            println!("({t},0) Γ = {g}: pentagon δ/2 {p:.4}°, tip-vm {c:.4}°");
            sum += (c - p).powi(2);
        }
        let rms = (sum / GAMMAS.len() as f64).sqrt();
        println!("({t},0): RMS {rms:.3}° (bound {bound}°)");
        assert!(rms <= bound, "({t},0): RMS {rms:.3}° above {bound}°");
    }
}
