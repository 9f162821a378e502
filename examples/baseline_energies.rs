//! The numbers the architecture refactor must keep (issue 10's acceptance): the VM energies of
//! Caspar–Klug shells (1,1) … (12,0) at Γ = 0.9 (default VM options) and the BVM (2,0) shell's
//! energies at levels 0–3 (free minimisation at 0–1, regularised at 2–3), printed to 17 digits.
//! `cargo run --release --example baseline_energies`.
use bubbly::bvm::BvmMesh;
use bubbly::bvm::ladder::{LadderOptions, Tangential, ladder};
use bubbly::constrained::SolverOptions;
use bubbly::shell::{caspar_klug, minimise};

fn main() {
    for (t1, t2) in [
        (1, 1),
        (2, 0),
        (2, 1),
        (3, 0),
        (4, 0),
        (6, 0),
        (8, 0),
        (12, 0),
    ] {
        let mut s = caspar_klug(t1, t2, 0.9, 0.9).expect("shell");
        let r = minimise(&mut s, &SolverOptions::vm()).expect("VM");
        println!(
            "vm ({t1},{t2}) E = {:.17e} iterations {} converged {}",
            r.energy,
            r.iterations,
            r.converged()
        );
    }
    let mut s = caspar_klug(2, 0, 0.9, 0.9).expect("shell");
    minimise(&mut s, &SolverOptions::vm()).expect("VM");
    let mut m = BvmMesh::from_shell(&s).expect("BVM");
    let opts = LadderOptions::new(Tangential::Average, SolverOptions::bvm());
    let out = ladder(&mut m, 3, &opts).expect("ladder");
    for (l, r) in out.iter().enumerate() {
        println!(
            "bvm (2,0) level {l} E = {:.17e} converged {}",
            r.energy,
            r.converged()
        );
    }
}
