//! `bubbly bvm`: a JSON report with the converged level energies, Richardson extrapolation and
//! opening angles; bad input gets a one-line error and exit code 2, never a panic.

use std::process::Command;

fn bubbly() -> Command {
    Command::new(env!("CARGO_BIN_EXE_bubbly"))
}

#[test]
fn json_report_of_a_small_shell() {
    let out = bubbly()
        .args([
            "bvm", "--ck", "1,1", "--gamma", "0.6", "--refine", "1", "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["n_cells"], 32);
    let levels = v["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 2);
    let e0 = levels[0]["energy"].as_f64().unwrap();
    let e1 = levels[1]["energy"].as_f64().unwrap();
    let vm = v["vm_energy"].as_f64().unwrap();
    // Freeing the centres and refining can only lower the energy at fixed volumes.
    assert!(e0 < vm && e1 < e0, "{vm} {e0} {e1}");
    assert!(v["max_volume_error"].as_f64().unwrap() <= 1e-10);
    let ext = v["extrapolation"]["extrapolated"].as_f64().unwrap();
    assert!((ext - (e1 - (e0 - e1) / 3.0)).abs() < 1e-9);
    let classes = v["measure"]["classes"].as_array().unwrap();
    assert!(classes.iter().any(|c| c["neighbours"] == 5));
    assert!(
        !String::from_utf8_lossy(&out.stderr).is_empty(),
        "no progress on stderr"
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    for args in [
        vec!["bvm", "--gamma", "-1"],
        vec!["bvm", "--ck", "0,0"],
        vec!["bvm", "--ck", "a,b"],
        vec!["bvm", "--lumen-ratio", "0"],
        vec!["bvm", "--bending", "nan"],
        vec!["bvm", "--line-tension", "-0.1"],
        vec!["bvm", "--refine", "9"],
        vec!["bvm", "--random", "5"],
        vec!["bvm", "--ck", "2,0", "--random", "100"],
    ] {
        let out = bubbly().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            err.contains("--") || err.contains("error"),
            "{args:?}: {err}"
        );
    }
}
