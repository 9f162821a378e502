//! A new user's first hour (issue 21): units in every angle field, the reports' layout, edge cases
//! that once failed (the dodecahedron, `tip --gamma 100`, `critical` without a crossing).

use serde_json::Value;
use std::process::{Command, Output};

fn bubbly(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .args(args)
        .output()
        .expect("bubbly runs")
}

fn json(args: &[&str]) -> Value {
    let out = bubbly(args);
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!("{args:?}: {e}: {}", String::from_utf8_lossy(&out.stderr))
    })
}

/// Every key that names an angle, anywhere in `v`, carries its unit (`_deg` or `_rad`).
fn angle_keys_without_unit(prefix: &str, v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let lk = k.to_lowercase();
                let angle = ["angle", "theta", "phi", "psi"].iter().any(|a| lk.contains(a));
                if angle && !(lk.contains("_deg") || lk.contains("_rad")) {
                    out.push(format!("{prefix}.{k}"));
                }
                angle_keys_without_unit(&format!("{prefix}.{k}"), x, out);
            }
        }
        Value::Array(xs) => {
            for x in xs {
                angle_keys_without_unit(&format!("{prefix}[]"), x, out);
            }
        }
        _ => {}
    }
}

#[test]
fn every_angle_in_the_json_outputs_names_its_unit() {
    let dir = tempfile::tempdir().unwrap();
    let land = dir.path().join("l.csv");
    let land = land.to_str().unwrap();
    let runs: Vec<Vec<&str>> = vec![
        vec!["core", "--n", "5", "--gamma", "0.65", "--half-angle-deg", "10", "--a", "0.4"],
        vec!["tip-vm", "--gamma", "0.9"],
        vec!["tip", "--gamma", "0.9"],
        vec!["screened", "--gamma", "0.9", "--gamma-defect", "0.6"],
        vec!["critical", "--gamma", "0.9", "--rbg-over-h", "5"],
        vec!["landscape", "--scene", "tip", "--grid", "5x5", "--out", land],
        vec!["shell", "--ck", "2,0"],
        vec!["shell", "--model", "bvm", "--ck", "1,1", "--refine", "0", "--quiet"],
    ];
    let mut bad = Vec::new();
    for args in runs {
        let v = json(&[&args[..], &["--json"]].concat());
        angle_keys_without_unit(&args[0..1].join(" "), &v, &mut bad);
    }
    // The per-cell rows of a BVM shell are in degrees: their class mean is the class's.
    let v = json(&["bvm", "--ck", "1,1", "--refine", "0", "--quiet", "--json"]);
    let m = &v["result"]["measure"];
    let fives: Vec<f64> = m["cells"].as_array().unwrap().iter()
        .filter(|c| c["neighbours"] == 5)
        .map(|c| c["half_angle_deg"].as_f64().unwrap())
        .collect();
    let class = m["classes"].as_array().unwrap().iter().find(|c| c["neighbours"] == 5).unwrap();
    let mean = fives.iter().sum::<f64>() / fives.len() as f64;
    assert!((mean - class["half_angle_deg_mean"].as_f64().unwrap()).abs() < 1e-9, "{mean} vs {class}");
    assert!(bad.is_empty(), "angle fields without a unit: {bad:?}");
    let csv = std::fs::read_to_string(land).unwrap();
    let header = csv.lines().next().unwrap();
    for col in header.split(',') {
        let c = col.to_lowercase();
        if c.contains("angle") {
            assert!(c.contains("_deg") || c.contains("_rad"), "landscape column {col}");
        }
    }
}
