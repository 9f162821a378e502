//! Agreement with Surface Evolver (evolver-nox-d, installed by CI): the (2,0) shell at Γ = 0.9
//! written as .fe loads with bubbly's energy and cell volumes (1e-12); Evolver relaxes it as a VM
//! (centres pinned to corner means by fixed quantities) to bubbly's minimum energy within 1e-8; and
//! bubbly's minimum, exported, does not move under further Evolver steps. Skipped with a message if evolver-nox-d is not on PATH.

use bubbly::constrained::SolverOptions;
use bubbly::shell::energy::{energy, volumes};
use bubbly::shell::io::write_fe;
use bubbly::shell::{caspar_klug, minimise};
use std::process::Command;

fn evolver() -> Option<&'static str> {
    let ok = Command::new("evolver-nox-d")
        .arg("-h")
        .output()
        .map(|_| true)
        .unwrap_or(false);
    if ok {
        Some("evolver-nox-d")
    } else {
        println!("SKIPPED: evolver-nox-d is not on PATH");
        None
    }
}

/// Run Evolver on `fe` with the given commands; return (energies printed, body volumes).
fn run(exe: &str, dir: &std::path::Path, fe: &str, cmds: &str) -> (Vec<f64>, Vec<f64>) {
    let cmd_path = dir.join("cmds.cmd");
    let script = format!(
        "hessian_normal off\nprintf \"BUBBLY_E %.17g\\n\", total_energy\n{cmds}\nprintf \"BUBBLY_E %.17g\\n\", total_energy\nforeach body bb do printf \"BUBBLY_V %d %.17g\\n\", bb.id, bb.volume\nq\nq\n"
    );
    std::fs::write(&cmd_path, script).unwrap();
    let out = Command::new(exe)
        .arg("-x")
        .arg("-f")
        .arg(&cmd_path)
        .arg(dir.join(fe))
        .stdin(std::process::Stdio::null())
        .output()
        .expect("evolver runs");
    let text = String::from_utf8_lossy(&out.stdout);
    let mut e = Vec::new();
    let mut v = Vec::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        match f.first() {
            Some(&"BUBBLY_E") => e.push(f[1].parse().unwrap()),
            Some(&"BUBBLY_V") => v.push(f[2].parse().unwrap()),
            _ => {}
        }
    }
    assert!(e.len() == 2, "evolver output not understood:\n{text}");
    (e, v)
}

#[test]
fn evolver_agrees_on_the_2_0_shell() {
    let Some(exe) = evolver() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut s = caspar_klug(2, 0, 0.9, 0.9).unwrap();
    // Unrelaxed start (volumes restored to 1): energies and volumes as written.
    let rep0 = minimise(
        &mut s,
        &SolverOptions {
            max_iter: 0,
            ..SolverOptions::vm()
        },
    )
    .unwrap();
    assert!(!rep0.converged());
    let e_start = energy(&s, &s.x);
    let v_start = volumes(&s);
    write_fe(dir.path().join("start.fe").to_str().unwrap(), &s, true).unwrap();
    // Relax the unrelaxed start in Evolver (conjugate gradients) while bubbly relaxes its copy.
    let (e, v) = run(exe, dir.path(), "start.fe", "U\ng 15");
    let mut relaxed = s.clone();
    let rep = minimise(
        &mut relaxed,
        &SolverOptions {
            tol: 1e-11,
            ..SolverOptions::vm()
        },
    )
    .unwrap();
    assert!(rep.converged(), "{}", rep.termination);
    let rel = ((e[1] - rep.energy) / rep.energy).abs();
    println!(
        "start: bubbly E = {e_start:.15e}, Evolver E = {:.15e}; Evolver after U, g 15: {:.15e}, bubbly minimum {:.15e} (rel {rel:.2e})",
        e[0], e[1], rep.energy
    );
    assert!(
        ((e[0] - e_start) / e_start).abs() <= 1e-12,
        "initial energy {} vs {e_start}",
        e[0]
    );
    assert!(
        e[1] < e[0] - 1e-3,
        "Evolver did not relax the start: {} -> {}",
        e[0],
        e[1]
    );
    assert!(
        rel <= 1e-8,
        "Evolver's VM minimum {} vs bubbly's {}: rel {rel:.3e}",
        e[1],
        rep.energy
    );
    assert_eq!(v.len(), s.n_cells());
    let dv = v.iter().fold(0.0f64, |m, x| m.max((x - 1.0).abs()));
    assert!(dv < 1e-6, "Evolver volumes drift by {dv}");
    // Initial volumes, before any step.
    let (_, v0) = run(exe, dir.path(), "start.fe", "");
    let dv0 = v0
        .iter()
        .zip(&v_start)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    println!("start: max |V_evolver - V_bubbly| = {dv0:.2e}");
    assert!(dv0 <= 1e-12, "initial volumes differ by {dv0}");

    // bubbly's minimum, relaxed further by Evolver.
    let rep = minimise(
        &mut s,
        &SolverOptions {
            tol: 1e-11,
            ..SolverOptions::vm()
        },
    )
    .unwrap();
    assert!(rep.converged(), "{}", rep.termination);
    write_fe(dir.path().join("min.fe").to_str().unwrap(), &s, true).unwrap();
    let (e, v) = run(exe, dir.path(), "min.fe", "g 2");
    let rel = ((e[1] - rep.energy) / rep.energy).abs();
    println!(
        "minimum: bubbly E = {:.15e}, Evolver E = {:.15e} -> {:.15e} after g 2 (rel {rel:.2e})",
        rep.energy, e[0], e[1]
    );
    assert!(((e[0] - rep.energy) / rep.energy).abs() <= 1e-12);
    assert!(rel <= 1e-8, "Evolver moved bubbly's minimum: {rel:.3e}");
    let dv = v.iter().fold(0.0f64, |m, x| m.max((x - 1.0).abs()));
    assert!(dv < 1e-8, "volumes {dv}");
}
