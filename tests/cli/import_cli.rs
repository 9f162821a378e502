//! `bubbly shell --from-fe/--from-vtp/--from-json` and `--cell-tensions`: a shell exported by
//! bubbly and imported again converges to the energy it had (1e-9), VM and BVM; bad files and
//! flags give exit code 2 and one line naming the flag, the file and the line; a file spec's key
//! follows the content and a changed file is refused.

use bubbly::pipeline::{self, FileFormat, PipelineError, RunSpec, ShellSpec};
use std::path::Path;
use std::process::Command;

pub(crate) fn bubbly(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .arg("shell")
        .args(args)
        .output()
        .expect("bubbly runs")
}

/// The JSON result of a successful run.
pub(crate) fn result(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    v["result"].clone()
}

/// Exit code 2 and a one-line message containing every needle.
pub(crate) fn refused(out: &std::process::Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' not in: {err}");
    }
}

pub(crate) fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn vm_fe_export_import_converges_to_the_same_energy() {
    let dir = tempfile::tempdir().unwrap();
    let fe = dir.path().join("ck40.fe");
    let vtp = dir.path().join("ck40.vtp");
    let first = result(&bubbly(&[
        "--ck",
        "4,0",
        "--gamma",
        "0.9",
        "--json",
        "--fe",
        s(&fe),
        "--vtp",
        s(&vtp),
    ]));
    for (flag, file) in [("--from-fe", &fe), ("--from-vtp", &vtp)] {
        let again = result(&bubbly(&[flag, s(file), "--gamma", "0.9", "--json"]));
        let (e0, e1) = (
            first["energy"].as_f64().unwrap(),
            again["energy"].as_f64().unwrap(),
        );
        println!(
            "{flag}: energy {e0:.15} -> {e1:.15} ({} iterations)",
            again["iterations"]
        );
        assert!((e1 - e0).abs() <= 1e-9 * e0, "{flag}: {e0} vs {e1}");
        assert_eq!(again["converged"], true);
        assert_eq!(again["n_cells"], 162);
    }
}

#[test]
fn bvm_fe_export_import_starts_at_its_level_with_the_same_energy() {
    let dir = tempfile::tempdir().unwrap();
    let fe = dir.path().join("bvm.fe");
    let ck = dir.path().join("bvm.ckpt");
    let args = [
        "--model", "bvm", "--ck", "2,0", "--gamma", "0.9", "--refine", "1", "--json",
    ];
    let first = result(&bubbly(
        &[&args[..], &["--fe", s(&fe), "--checkpoint", s(&ck)]].concat(),
    ));
    let e0 = first["energy"].as_f64().unwrap();
    for (flag, file) in [("--from-fe", &fe), ("--from-json", &ck)] {
        let again = result(&bubbly(&[
            flag,
            s(file),
            "--model",
            "bvm",
            "--gamma",
            "0.9",
            "--json",
        ]));
        let e1 = again["energy"].as_f64().unwrap();
        println!(
            "{flag}: energy {e0:.15} -> {e1:.15}, levels {}",
            again["levels"]
        );
        assert!((e1 - e0).abs() <= 1e-9 * e0, "{flag}: {e0} vs {e1}");
        assert_eq!(again["converged"], true);
        // The mesh starts at its own level 1: no level-0 minimisation is redone.
        let levels = again["levels"].as_array().unwrap();
        assert_eq!(levels.len(), 1, "{flag}");
        assert_eq!(levels[0]["level"], 1);
    }
    // A final level below the file's is refused up front.
    refused(
        &bubbly(&["--from-fe", s(&fe), "--model", "bvm", "--refine", "0"]),
        &["--refine 0", "level 1", "bvm.fe"],
    );
}

/// A flat start's curved level read back with the same flags continues from there (the Γ
/// continuation of docs/shells.md, "Row 20"): (2,0), κ_if = 5 on the hexagons, `--flat hexagons
/// --flat-below 1`, level 1 written as .fe, read at the same Γ (level 1 only, 0 steps, the same
/// energy) and at another (converged there); the flags without `--flat-below` would make a refined
/// mesh's faces flat, and are refused naming `--flat`.
#[test]
fn a_flat_start_continues_from_its_curved_level_in_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let fe = dir.path().join("paper.fe");
    let model = [
        "--model",
        "bvm",
        "--flat",
        "hexagons",
        "--bending",
        "5",
        "--bending-cells",
        "hexagons",
        "--method",
        "newton",
        "--refine",
        "1",
        "--json",
    ];
    fn and<'a>(model: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        [model, &["--flat-below", "1"], extra].concat()
    }
    let first = result(&bubbly(&and(
        &model,
        &["--ck", "2,0", "--gamma", "0.7", "--fe", s(&fe)],
    )));
    assert_eq!(first["converged"], true);
    let e0 = first["energy"].as_f64().unwrap();
    let again = result(&bubbly(&and(
        &model,
        &["--from-fe", s(&fe), "--gamma", "0.7"],
    )));
    let levels = again["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 1);
    assert_eq!(levels[0]["level"], 1);
    let e1 = again["energy"].as_f64().unwrap();
    assert!((e1 - e0).abs() <= 1e-9 * e0, "{e0} vs {e1}");
    assert!(levels[0]["iterations"].as_u64().unwrap() <= 1, "{levels:?}");
    let next = result(&bubbly(&and(
        &model,
        &["--from-fe", s(&fe), "--gamma", "0.6"],
    )));
    assert_eq!(next["converged"], true, "{next}");
    assert!(
        next["energy"].as_f64().unwrap() < e0,
        "a lower Γ, a lower energy"
    );
    refused(
        &bubbly(&[&model[..], &["--from-fe", s(&fe), "--gamma", "0.7"]].concat()),
        &["--flat", "level 0"],
    );
}

#[test]
fn a_scutoid_shell_reads_back_through_fe_vtp_and_json_without_a_vm_start() {
    // 100 cells, seed 1, level 0 under scutoid: 17 splits, contractions and a contracted face (a
    // complex that is no VM shell); every file route starts at that mesh, converged as it was.
    let dir = tempfile::tempdir().unwrap();
    let (fe, vtp, ck) = (
        dir.path().join("s.fe"),
        dir.path().join("s.vtp"),
        dir.path().join("s.ckpt"),
    );
    let run = [
        "--model",
        "bvm",
        "--gamma",
        "0.9",
        "--topology",
        "scutoid",
        "--json",
    ];
    let first = result(&bubbly(
        &[
            &run[..],
            &["--random", "100", "--seed", "1", "--refine", "0"],
            &["--fe", s(&fe), "--vtp", s(&vtp), "--checkpoint", s(&ck)],
        ]
        .concat(),
    ));
    assert_eq!(first["converged"], true);
    assert!(first["vm_energy"].as_f64().is_some());
    let e0 = first["energy"].as_f64().unwrap();
    for (flag, file) in [
        ("--from-fe", &fe),
        ("--from-vtp", &vtp),
        ("--from-json", &ck),
    ] {
        let again = result(&bubbly(&[&run[..], &[flag, s(file)]].concat()));
        let e1 = again["energy"].as_f64().unwrap();
        assert_eq!(e1, e0, "{flag}");
        assert!(
            again["vm_energy"].is_null(),
            "{flag}: {}",
            again["vm_energy"]
        );
        let levels = again["levels"].as_array().unwrap();
        assert_eq!(levels.len(), 1, "{flag}");
        assert_eq!(levels[0]["iterations"], 0, "{flag}");
        assert_eq!(again["converged"], true, "{flag}");
    }
    // No VM shell to start a VM run from: refused in one line naming the flag and why.
    refused(
        &bubbly(&["--from-fe", s(&fe), "--model", "vm"]),
        &["--from-fe", "s.fe", "no VM shell"],
    );
}

#[test]
fn bad_files_and_flags_are_refused_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let fe = dir.path().join("s.fe");
    let summary = dir.path().join("summary.json");
    let out = bubbly(&["--ck", "2,0", "--fe", s(&fe), "--json"]);
    std::fs::write(&summary, &out.stdout).unwrap();
    let text = std::fs::read_to_string(&fe).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let at = lines.iter().position(|l| *l == "faces").unwrap() + 3;
    lines[at] = "3 1 2 banana";
    let bad = dir.path().join("bad.fe");
    std::fs::write(&bad, lines.join("\n")).unwrap();
    refused(
        &bubbly(&["--from-fe", s(&bad)]),
        &["--from-fe", "bad.fe", &format!(":{}:", at + 1)],
    );
    refused(
        &bubbly(&["--from-fe", "/no/such.fe"]),
        &["--from-fe", "/no/such.fe"],
    );
    refused(&bubbly(&["--from-vtp", s(&fe)]), &["--from-vtp", "s.fe"]);
    refused(
        &bubbly(&["--from-json", s(&summary)]),
        &["--from-json", "summary.json", "no cell topology"],
    );
    refused(
        &bubbly(&["--from-fe", s(&fe), "--ck", "2,0"]),
        &["--from-fe", "--ck"],
    );
    refused(
        &bubbly(&["--from-fe", s(&fe), "--from-vtp", s(&fe)]),
        &["--from-fe"],
    );
    let csv = dir.path().join("t.csv");
    std::fs::write(&csv, "cell,gamma_a,gamma_b\n0,0.9,0.9\n42,0.9,0.9\n").unwrap();
    refused(
        &bubbly(&["--from-fe", s(&fe), "--cell-tensions", s(&csv)]),
        &["--cell-tensions", "t.csv:3:", "cell 42", "0..41"],
    );
    std::fs::write(&csv, "0,0.9\n").unwrap();
    refused(
        &bubbly(&["--ck", "2,0", "--cell-tensions", s(&csv)]),
        &["--cell-tensions", "t.csv:1:", "3 columns"],
    );
}

#[test]
fn cell_tensions_change_the_run_as_the_library_does() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    std::fs::write(&csv, "cell,gamma_a,gamma_b\n0,0.8,0.95\n7,1.0,0.85\n").unwrap();
    let plain = result(&bubbly(&["--ck", "2,0", "--gamma", "0.9", "--json"]));
    let cli = result(&bubbly(&[
        "--ck",
        "2,0",
        "--gamma",
        "0.9",
        "--json",
        "--cell-tensions",
        s(&csv),
    ]));
    assert_eq!(cli["converged"], true);
    let mut spec = RunSpec::new(ShellSpec::CasparKlug { t1: 2, t2: 0 }, 0.9, 0);
    spec.max_seconds = None; // iteration limits only
    spec.cell_tensions = vec![(0, 0.8, 0.95), (7, 1.0, 0.85)];
    let lib = pipeline::relax_vm(&spec, &mut |_| {}).unwrap();
    assert_eq!(lib.shell.gamma_a[0], 0.8);
    assert_eq!(lib.shell.gamma_b[7], 0.85);
    let (e_cli, e_lib, e_plain) = (
        cli["energy"].as_f64().unwrap(),
        lib.report.energy,
        plain["energy"].as_f64().unwrap(),
    );
    println!("per-cell tensions: {e_cli:.12} (library {e_lib:.12}), uniform {e_plain:.12}");
    assert!((e_cli - e_lib).abs() <= 1e-9 * e_lib);
    assert!(
        (e_cli - e_plain).abs() > 1e-3,
        "the tensions changed nothing"
    );
}

#[test]
fn a_file_spec_is_keyed_by_content_and_refuses_a_changed_file() {
    let dir = tempfile::tempdir().unwrap();
    let fe = dir.path().join("s.fe");
    let shell = bubbly::shell::caspar_klug(2, 0, 0.9, 0.9).unwrap();
    bubbly::shell::io::write_fe(s(&fe), &shell, true).unwrap();
    let mut spec = RunSpec::new(ShellSpec::file(&fe, FileFormat::Fe).unwrap(), 0.9, 0);
    spec.max_seconds = None;
    let key = spec.key();
    assert!(
        pipeline::relax_vm(&spec, &mut |_| {})
            .unwrap()
            .report
            .converged()
    );
    let mut other = shell.clone();
    other.x[0] += 1e-3;
    bubbly::shell::io::write_fe(s(&fe), &other, true).unwrap();
    match pipeline::relax_vm(&spec, &mut |_| {}) {
        Err(e @ PipelineError::FileChanged { .. }) => println!("{e}"),
        r => panic!(
            "a changed file must be refused, got {:?}",
            r.map(|v| v.report.energy)
        ),
    }
    let mut respec = RunSpec::new(ShellSpec::file(&fe, FileFormat::Fe).unwrap(), 0.9, 0);
    respec.max_seconds = None;
    assert_ne!(respec.key(), key, "another content, another key");
    // Specs without per-cell tensions keep their JSON (and so their cache keys).
    let ck = RunSpec::new(ShellSpec::CasparKlug { t1: 2, t2: 0 }, 0.9, 1);
    assert!(
        !serde_json::to_string(&ck)
            .unwrap()
            .contains("cell_tensions")
    );
}
