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
    let v: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("one JSON object on stdout");
    assert_eq!(v["version"], env!("CARGO_PKG_VERSION"), "{args:?}");
    v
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
    // Booleans are 0/1 (data/README.md); infeasible points have empty energies.
    assert!(
        rows.iter()
            .all(|r| r[2] == *"1" || (r[2] == *"0" && r[3].is_empty()))
    );
    // Leaves no temporary file behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

/// The landscape's ranges are settable and echoed; `critical --out` prints a summary, not the
/// curve; flags are one name per concept (the old names still work, hidden).
#[test]
fn landscape_ranges_critical_summary_and_flag_aliases() {
    let dir = tempfile::tempdir().unwrap();
    let land = dir.path().join("l.csv");
    let v = json(&[
        "landscape",
        "--scene",
        "screened",
        "--grid",
        "3x5",
        "--half-angle-deg",
        "2:12",
        "--a",
        "0.1:0.5",
        "--gamma-defect",
        "0.6",
        "--out",
        land.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["input"]["half_angle_deg"], serde_json::json!([2.0, 12.0]));
    assert_eq!(v["input"]["a"], serde_json::json!([0.1, 0.5]));
    assert_eq!(v["input"]["gamma_defect"], 0.6);
    let mut r = csv::Reader::from_path(&land).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 15);
    let col = |k: usize| -> Vec<f64> { rows.iter().map(|r| r[k].parse().unwrap()).collect() };
    let (h, a) = (col(0), col(1));
    assert!((h[0] - 2.0).abs() < 1e-12 && (h[14] - 12.0).abs() < 1e-12);
    assert!((a[0] - 0.1).abs() < 1e-12 && (a[4] - 0.5).abs() < 1e-12);
    let crit = dir.path().join("crit.csv");
    let v = json(&[
        "critical",
        "--rbg-over-h",
        "3:8:3",
        "--out",
        crit.to_str().unwrap(),
        "--json",
    ]);
    assert!(v["result"]["curve"].is_null(), "{v}");
    assert_eq!(v["result"]["points"], 3);
    assert!(v["result"]["min"]["gamma_defect_crit"].as_f64().unwrap() > 0.0);
    let new = json(&[
        "screened",
        "--gamma-defect",
        "0.7",
        "--line-tension",
        "0.05",
        "--json",
    ]);
    let old = json(&[
        "screened",
        "--defect-gamma",
        "0.7",
        "--tau",
        "0.05",
        "--json",
    ]);
    assert_eq!(new, old);
    assert_eq!(new["input"]["scene"], "line");
    assert_eq!(new["input"]["gamma"], 0.9, "echoed as given");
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
        &["tip", "--gamma", "1e308"],
        &["tip", "--gamma", "-1"],
        &["tip", "--gamma-a", "nan"],
        &["screened", "--gamma-defect", "0"],
        &["screened", "--gamma-defect", "1e308"],
        &["screened", "--line-tension", "-0.1"],
        &["screened", "--tau", "-0.1"],
        &["landscape", "--scene", "tip-vm", "--out", "/tmp/never.csv"],
        &[
            "landscape",
            "--grid",
            "5000x5000",
            "--out",
            "/tmp/never.csv",
        ],
        &[
            "landscape",
            "--half-angle-deg",
            "30:10",
            "--out",
            "/tmp/never.csv",
        ],
        &["landscape", "--a", "0:x", "--out", "/tmp/never.csv"],
        &["landscape", "--out", "/nonexistent/dir/l.csv"],
        &["landscape", "--out", "/tmp"],
        &["critical", "--out", "/nonexistent/dir/c.csv"],
        &[
            "core",
            "--half-angle-deg",
            "5",
            "--a",
            "0.1",
            "--cap-tol",
            "1",
        ],
    ];
    for args in cases {
        let out = bubbly(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
        // The message names the user's flag, not an internal quantity.
        let flag = args.iter().skip(1).find(|a| a.starts_with("--")).unwrap();
        if !err.contains("invalid value") {
            assert!(
                err.contains(flag.split('=').next().unwrap()) || err.contains("--"),
                "{args:?}: {err}"
            );
        }
    }
    let out = bubbly(&["screened", "--rbg-over-h", "0.5"]);
    assert_eq!(String::from_utf8_lossy(&out.stderr).lines().count(), 1);
}
