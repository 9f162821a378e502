//! The `bubbly` binary: outputs parse, bad input gives one line on stderr and exit code 2.

use std::process::Command;

fn bubbly(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .args(args)
        .output()
        .expect("run bubbly")
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = bubbly(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

#[test]
fn core_reports_energy_and_echoes_inputs() {
    let v = json(&[
        "core",
        "--n",
        "5",
        "--gamma",
        "0.65",
        "--half-angle-deg",
        "10",
        "--a",
        "0.4",
        "--json",
    ]);
    assert_eq!(v["input"]["n"], 5);
    assert_eq!(v["input"]["options"]["free_cap"], "basal");
    let r = &v["result"];
    assert_eq!(r["feasible"], true);
    assert!((r["volume"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    assert!(r["h_a"].as_f64().unwrap() > 0.0 && r["h_b"].as_f64().unwrap() > 0.0);
}

#[test]
fn core_above_the_vertex_line_is_reported_infeasible() {
    let v = json(&["core", "--half-angle-deg", "10", "--a", "5", "--json"]);
    assert_eq!(v["result"]["feasible"], false);
    assert!(
        v["result"]["reason"]
            .as_str()
            .unwrap()
            .contains("vertex line")
    );
}

#[test]
fn tip_and_screened_and_critical_run() {
    let v = json(&["tip", "--gamma", "0.9", "--json"]);
    let lm = &v["result"]["local_min"];
    assert!(
        lm["delta_e"].as_f64().unwrap() < 0.0,
        "bulging lowers the energy below the VM reference"
    );
    assert!(
        v["result"]["extruded_delta_e"]
            .as_f64()
            .unwrap()
            .is_finite()
    );
    let v = json(&[
        "screened",
        "--n",
        "6",
        "--gamma",
        "0.9",
        "--gamma-defect",
        "0.7",
        "--rbg-over-h",
        "5",
        "--json",
    ]);
    assert!(
        v["result"]["local_min"]["half_angle_deg"]
            .as_f64()
            .unwrap()
            .is_finite()
    );
    let v = json(&[
        "critical",
        "--n",
        "5",
        "--gamma",
        "0.9",
        "--rbg-over-h",
        "5",
        "--json",
    ]);
    let g = v["result"]["gamma_defect_crit"].as_f64().unwrap();
    assert!(g > 0.0 && g < 0.9);
}

#[test]
fn critical_curve_and_landscape_write_csv() {
    let dir = tempfile::tempdir().unwrap();
    let crit = dir.path().join("crit.csv");
    let out = bubbly(&[
        "critical",
        "--rbg-over-h",
        "3:8:3",
        "--out",
        crit.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut r = csv::Reader::from_path(&crit).unwrap();
    assert_eq!(r.records().count(), 3);
    let land = dir.path().join("l.csv");
    let out = bubbly(&[
        "landscape",
        "--scene",
        "tip",
        "--gamma",
        "0.9",
        "--grid",
        "9x7",
        "--out",
        land.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut r = csv::Reader::from_path(&land).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 63);
    for row in &rows {
        for f in row.iter() {
            assert!(!f.contains("NaN") && !f.contains("inf"), "{row:?}");
        }
    }
    // Leaves no temporary file behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let cases: &[&[&str]] = &[
        &["tip", "--gamma=-1"],
        &["core", "--n", "2", "--half-angle-deg", "1", "--a", "0.1"],
        &["core", "--half-angle-deg", "-3", "--a", "0.1"],
        &["core", "--half-angle-deg", "5", "--a", "-0.1"],
        &["screened", "--rbg-over-h", "0.5"],
        &["landscape", "--grid", "20by3", "--out", "/tmp/never.csv"],
        &["critical", "--rbg-over-h", "2:3"],
        &["critical", "--rbg-over-h", "2:x:4"],
        &["tip", "--n", "6"],
    ];
    for args in cases {
        let out = bubbly(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
    }
    let out = bubbly(&["screened", "--rbg-over-h", "0.5"]);
    assert_eq!(String::from_utf8_lossy(&out.stderr).lines().count(), 1);
}
