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
    assert_eq!(v["input"]["spec"]["gamma_a"], 0.6);
    let v = &v["result"];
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
        vec!["bvm", "--resume"],
        vec!["bvm", "--checkpoint", "/nonexistent/dir/x.json", "--resume"],
        vec!["shell", "--model", "bvm", "--no-minimise"],
        vec!["bvm", "--tangential", "sideways"],
        vec!["bvm", "--topology", "scutoid", "--flat", "hexagons"],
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

/// The JSON report's "result"; the exit code is 0 when it says converged and 3 when not.
fn run_json(args: &[&str]) -> serde_json::Value {
    let out = bubbly().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    let v: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}: {err}"));
    assert_eq!(v["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(v["input"]["model"], "bvm");
    let r = v["result"].clone();
    let code = if r["converged"] == true { 0 } else { 3 };
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    r
}

#[test]
fn shell_model_bvm_is_bvm() {
    let common = ["--ck", "1,1", "--gamma", "0.6", "--refine", "0", "--json"];
    let a = run_json(&[&["bvm"], &common[..]].concat());
    let b = run_json(&[&["shell", "--model", "bvm"], &common[..]].concat());
    assert_eq!(a["energy"], b["energy"]);
    assert_eq!(a["measure"], b["measure"]);
    // Each minimiser reaches the same level-0 minimum.
    for method in ["lbfgs", "newton", "auto", "newton-or-lbfgs"] {
        let c = run_json(&[&["bvm", "--method", method], &common[..]].concat());
        let (ea, ec) = (a["energy"].as_f64().unwrap(), c["energy"].as_f64().unwrap());
        assert!((ea - ec).abs() <= 1e-9 * ea, "{method}: {ea} vs {ec}");
        assert_eq!(c["converged"], true, "{method}");
    }
    // BVM options are refused by the VM model.
    for extra in [
        vec!["--refine", "1"],
        vec!["--bending", "1"],
        vec!["--checkpoint", "x.json"],
        vec!["--method", "newton"],
        vec!["--tangential", "free"],
        vec!["--collapses"],
    ] {
        let out = bubbly()
            .args([&["shell", "--ck", "1,1"], &extra[..]].concat())
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&out.stderr).contains("--model bvm"));
    }
}

/// Level 2 converges by default (tangential averaging + normal Newton); with every vertex free
/// (and no collapse handling, the old plain scheme) it stops on its iteration limit, unconverged, nearby. The energies are bubbly's own regression
/// values (89.64332 averaged, 89.64395 free after 300 iterations), asserted to the digits shown.
#[test]
fn level_2_converges_with_tangential_averaging() {
    let common = ["--ck", "1,1", "--gamma", "0.6", "--refine", "2", "--json"];
    let a = run_json(&[&["bvm"], &common[..]].concat());
    assert_eq!(a["converged"], true, "{}", a["message"]);
    let free = run_json(
        &[
            &[
                "bvm",
                "--tangential",
                "free",
                "--no-collapses",
                "--max-iter",
                "300",
            ],
            &common[..],
        ]
        .concat(),
    );
    let (ea, ef) = (
        a["energy"].as_f64().unwrap(),
        free["energy"].as_f64().unwrap(),
    );
    println!(
        "average {ea:.12} ({}), free {ef:.12} ({})",
        a["message"], free["message"]
    );
    assert_eq!(free["converged"], false);
    assert!((ea - ef).abs() < 1e-3 * ea, "average {ea} vs free {ef}");
    assert!((ea - 89.64332).abs() <= 5e-6, "average {ea:.7}");
    assert!((ef - 89.64395).abs() <= 5e-6, "free {ef:.7}");
}

/// A small random shell whose BVM minimum has a vanishing junction edge: collapses (the default)
/// contract it and converge; the plain run (`--no-collapses`) does not. bubbly's own regression
/// values, asserted to the digits shown (docs/shells.md quotes |p|): 140.7234533 converged;
/// 140.7246072 unconverged, |p| = 0.26 after 2000 iterations. (The 1 edge and 3 folds:
/// tests/bvm/collapse.rs.)
#[test]
fn collapses_converge_a_random_shell() {
    let common = [
        "--random", "40", "--seed", "1", "--gamma", "0.9", "--refine", "0", "--json",
    ];
    let c = run_json(&[&["bvm", "--collapses"], &common[..]].concat());
    assert_eq!(c["converged"], true, "{}", c["message"]);
    let plain = run_json(
        &[
            &["bvm", "--no-collapses", "--max-iter", "2000"],
            &common[..],
        ]
        .concat(),
    );
    assert_eq!(plain["converged"], false, "{}", plain["message"]);
    let (ec, ep) = (
        c["energy"].as_f64().unwrap(),
        plain["energy"].as_f64().unwrap(),
    );
    assert!(ec < ep, "contracted {ec} vs plain {ep}");
    assert!((ec - 140.7234533).abs() <= 5e-8, "contracted {ec:.9}");
    assert!((ep - 140.7246072).abs() <= 5e-8, "plain {ep:.9}");
    let gp = plain["grad_norm"].as_f64().unwrap();
    assert!((gp - 0.26).abs() <= 5e-3, "plain |p| {gp}");
}

/// A run halted right after one of its checkpoints (exit 1, as if killed there: the file is
/// replaced atomically, so a kill leaves the previous or the next one) and resumed gives the
/// uninterrupted run's result. With --checkpoint-every 0 a checkpoint follows every accepted step,
/// so the halts below land after the VM start, inside levels and between them. Plain levels
/// (free vertices, no collapses) save inside a level; the default's collapse and averaging
/// rounds only between levels.
#[test]
fn halted_run_resumes_to_the_same_result() {
    let dir = tempfile::tempdir().unwrap();
    let ck = dir.path().join("run.ckpt.json");
    let ck = ck.to_str().unwrap();
    let common = [
        "--ck",
        "1,1",
        "--gamma",
        "0.6",
        "--refine",
        "1",
        "--json",
        "--tangential",
        "average",
        "--no-collapses",
    ];
    let whole = run_json(&[&["shell", "--model", "bvm"], &common[..]].concat());
    let mut mid_level = 0;
    let mut halted = 0;
    for halt in ["1", "2", "4", "8", "16", "32"] {
        let out = bubbly()
            .args(
                [
                    &[
                        "bvm",
                        "--checkpoint",
                        ck,
                        "--checkpoint-every",
                        "0",
                        "--halt-after-checkpoints",
                        halt,
                    ],
                    &common[..],
                ]
                .concat(),
            )
            .output()
            .unwrap();
        if out.status.code() == Some(0) {
            break; // fewer checkpoints than `halt`: the run finished
        }
        assert_eq!(
            out.status.code(),
            Some(1),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        halted += 1;
        assert!(out.stdout.is_empty(), "a halted run prints no report");
        // No temporary file (`.NAME.tmpPID`, bubbly::geom::write_atomic) is left behind.
        for e in std::fs::read_dir(dir.path()).unwrap() {
            let name = e.unwrap().file_name();
            assert!(
                !name.to_string_lossy().starts_with('.'),
                "{name:?} left behind"
            );
        }
        let saved: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(ck).unwrap()).unwrap();
        if saved["level_iterations"].as_u64().unwrap() > 0 {
            mid_level += 1;
        }
        let resumed = run_json(&[&["bvm", "--checkpoint", ck, "--resume"], &common[..]].concat());
        let (e0, e1) = (
            whole["energy"].as_f64().unwrap(),
            resumed["energy"].as_f64().unwrap(),
        );
        assert!(
            (e0 - e1).abs() <= 1e-9 * e0.abs(),
            "halt {halt}: {e0} vs {e1}"
        );
        assert_eq!(resumed["levels"].as_array().unwrap().len(), 2);
        assert_eq!(resumed["converged"], true);
        assert_eq!(whole["vm_energy"], resumed["vm_energy"]);
        assert_eq!(whole["measure"]["classes"].as_array().unwrap().len(), 2);
        for (a, b) in whole["measure"]["classes"]
            .as_array()
            .unwrap()
            .iter()
            .zip(resumed["measure"]["classes"].as_array().unwrap())
        {
            let (a, b) = (
                a["half_angle_deg_mean"].as_f64().unwrap(),
                b["half_angle_deg_mean"].as_f64().unwrap(),
            );
            assert!((a - b).abs() < 1e-4, "halt {halt}: {a} vs {b}");
        }
    }
    assert!(halted >= 3, "only {halted} halts");
    assert!(mid_level >= 1, "no halt inside a level");
    // Other inputs: refused, the checkpoint is left alone.
    let before = std::fs::read(ck).unwrap();
    let out = bubbly()
        .args([
            "bvm",
            "--ck",
            "1,1",
            "--gamma",
            "0.7",
            "--refine",
            "1",
            "--checkpoint",
            ck,
            "--resume",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("other inputs"));
    assert_eq!(before, std::fs::read(ck).unwrap());
    // A missing or corrupt checkpoint is a clear error too.
    std::fs::write(ck, "{ not json").unwrap();
    let out = bubbly()
        .args([&["bvm", "--checkpoint", ck, "--resume"], &common[..]].concat())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a bubbly checkpoint"));
}

/// `--max-iter` decides a regularised level too: the (2,0) level 1 under the averaged rounds
/// needs more than 5 inner steps, so a limit of 5 stops it there (exit 3, the limit named), where
/// it once ran on to its 200-round limit whatever the flag said.
#[test]
fn max_iter_stops_a_regularised_level() {
    let out = bubbly()
        .args([
            "shell",
            "--model",
            "bvm",
            "--ck",
            "2,0",
            "--refine",
            "1",
            "--tangential",
            "average-all",
            "--max-iter",
            "5",
            "--json",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let last = v["result"]["levels"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    assert_eq!(last["level"], 1);
    let msg = last["message"].as_str().unwrap();
    assert!(msg.contains("iteration limit 5"), "{msg}");
    let steps = last["iterations"].as_u64().unwrap();
    // The round in which the limit is reached finishes (at most 8 inner steps per round).
    assert!((5..5 + 8).contains(&steps), "{steps} steps");
}
