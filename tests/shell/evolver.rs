//! Agreement with Surface Evolver (evolver-nox-d): the (2,0) shell at Γ = 0.9 written as .fe loads
//! with bubbly's energy and cell volumes (1e-12); Evolver relaxes it as a VM (centres pinned to
//! corner means by fixed quantities) to bubbly's minimum energy within 1e-8; and bubbly's minimum,
//! exported, does not move under further Evolver steps. Evolver's energies are stored in
//! `tests/data/evolver/vm_2_0_g09.txt` (with the commands): without the binary bubbly is compared
//! with them and the live run is skipped visibly (an error where BUBBLY_REQUIRE_EVOLVER is set).

use crate::evolver_support as evolver;

use bubbly::constrained::SolverOptions;
use bubbly::shell::energy::{energy, volumes};
use bubbly::shell::io::write_fe;
use bubbly::shell::{caspar_klug, minimise};
use std::process::Command;

const DATA: &str = "vm_2_0_g09";

fn script(cmds: &str) -> String {
    format!(
        "hessian_normal off\nprintf \"BUBBLY_E %.17g\\n\", total_energy\n{cmds}\nprintf \"BUBBLY_E %.17g\\n\", total_energy\nforeach body bb do printf \"BUBBLY_V %d %.17g\\n\", bb.id, bb.volume\nq\nq\n"
    )
}

/// Run Evolver on `fe` with the given commands; return (energies printed, body volumes).
fn run(dir: &std::path::Path, fe: &str, cmds: &str) -> (Vec<f64>, Vec<f64>) {
    let cmd_path = dir.join("cmds.cmd");
    std::fs::write(&cmd_path, script(cmds)).unwrap();
    let out = Command::new(evolver::BINARY)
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
    let live = evolver::available("shell::evolver::evolver_agrees_on_the_2_0_shell");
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
    // bubbly's minimum, exported for Evolver to relax further.
    let rep_min = minimise(
        &mut s,
        &SolverOptions {
            tol: 1e-11,
            ..SolverOptions::vm()
        },
    )
    .unwrap();
    assert!(rep_min.converged(), "{}", rep_min.termination);
    write_fe(dir.path().join("min.fe").to_str().unwrap(), &s, true).unwrap();

    // Evolver's four energies: the start, the start after `U; g 15`, bubbly's minimum, after `g 2`.
    let ev: Vec<(String, f64)> = if live {
        // Relax the unrelaxed start in Evolver (conjugate gradients).
        let (e, v) = run(dir.path(), "start.fe", "U\ng 15");
        assert_eq!(v.len(), s.n_cells());
        let dv = v.iter().fold(0.0f64, |m, x| m.max((x - 1.0).abs()));
        assert!(dv < 1e-6, "Evolver volumes drift by {dv}");
        // Initial volumes, before any step.
        let (_, v0) = run(dir.path(), "start.fe", "");
        let dv0 = v0
            .iter()
            .zip(&v_start)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        println!("start: max |V_evolver - V_bubbly| = {dv0:.2e}");
        assert!(dv0 <= 1e-12, "initial volumes differ by {dv0}");
        let (em, vm) = run(dir.path(), "min.fe", "g 2");
        let dv = vm.iter().fold(0.0f64, |m, x| m.max((x - 1.0).abs()));
        assert!(dv < 1e-8, "volumes {dv}");
        let live: Vec<(String, f64)> = [
            ("start", e[0]),
            ("start_after_U_g15", e[1]),
            ("min", em[0]),
            ("min_after_g2", em[1]),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        let header = format!(
            "Surface Evolver on bubbly's (2,0) shell, Γ = 0.9 (tests/shell/evolver.rs writes the .fe files):\n\
             {} -x -f cmds.cmd start.fe (cmds: U; g 15) and min.fe (cmds: g 2), with cmds.cmd:\n{}",
            evolver::BINARY,
            script("<cmds>")
        );
        evolver::check_stored(DATA, &header, &live, 1e-9);
        live
    } else {
        evolver::Stored::load(DATA).lines
    };
    let get = |k: &str| ev.iter().find(|l| l.0 == k).unwrap().1;
    let rel = ((get("start_after_U_g15") - rep.energy) / rep.energy).abs();
    println!(
        "start: bubbly E = {e_start:.15e}, Evolver E = {:.15e}; Evolver after U, g 15: {:.15e}, bubbly minimum {:.15e} (rel {rel:.2e})",
        get("start"),
        get("start_after_U_g15"),
        rep.energy
    );
    assert!(
        ((get("start") - e_start) / e_start).abs() <= 1e-12,
        "initial energy {} vs {e_start}",
        get("start")
    );
    assert!(
        get("start_after_U_g15") < get("start") - 1e-3,
        "Evolver did not relax the start"
    );
    assert!(
        rel <= 1e-8,
        "Evolver's VM minimum {} vs bubbly's {}: rel {rel:.3e}",
        get("start_after_U_g15"),
        rep.energy
    );
    let rel = ((get("min_after_g2") - rep_min.energy) / rep_min.energy).abs();
    assert!(((get("min") - rep_min.energy) / rep_min.energy).abs() <= 1e-12);
    assert!(rel <= 1e-8, "Evolver moved bubbly's minimum: {rel:.3e}");
}
