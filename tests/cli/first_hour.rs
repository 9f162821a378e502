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
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: {e}: {}", String::from_utf8_lossy(&out.stderr)))
}

/// Every key that names an angle, anywhere in `v`, carries its unit (`_deg` or `_rad`).
fn angle_keys_without_unit(prefix: &str, v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let lk = k.to_lowercase();
                let angle = ["angle", "theta", "phi", "psi"]
                    .iter()
                    .any(|a| lk.contains(a));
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
        vec![
            "core",
            "--n",
            "5",
            "--gamma",
            "0.65",
            "--half-angle-deg",
            "10",
            "--a",
            "0.4",
        ],
        vec!["tip-vm", "--gamma", "0.9"],
        vec!["tip", "--gamma", "0.9"],
        vec!["screened", "--gamma", "0.9", "--gamma-defect", "0.6"],
        vec!["critical", "--gamma", "0.9", "--rbg-over-h", "5"],
        vec![
            "landscape",
            "--scene",
            "tip",
            "--grid",
            "5x5",
            "--out",
            land,
        ],
        vec!["shell", "--ck", "2,0"],
        vec![
            "shell", "--model", "bvm", "--ck", "1,1", "--refine", "0", "--quiet",
        ],
    ];
    let mut bad = Vec::new();
    for args in runs {
        let v = json(&[&args[..], &["--json"]].concat());
        angle_keys_without_unit(&args[0..1].join(" "), &v, &mut bad);
    }
    // The per-cell rows of a BVM shell are in degrees: their class mean is the class's.
    let v = json(&["bvm", "--ck", "1,1", "--refine", "0", "--quiet", "--json"]);
    let m = &v["result"]["measure"];
    let fives: Vec<f64> = m["cells"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["neighbours"] == 5)
        .map(|c| c["half_angle_deg"].as_f64().unwrap())
        .collect();
    let class = m["classes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["neighbours"] == 5)
        .unwrap();
    let mean = fives.iter().sum::<f64>() / fives.len() as f64;
    assert!(
        (mean - class["half_angle_deg_mean"].as_f64().unwrap()).abs() < 1e-9,
        "{mean} vs {class}"
    );
    assert!(bad.is_empty(), "angle fields without a unit: {bad:?}");
    let csv = std::fs::read_to_string(land).unwrap();
    let header = csv.lines().next().unwrap();
    for col in header.split(',') {
        let c = col.to_lowercase();
        if c.contains("angle") {
            assert!(
                c.contains("_deg") || c.contains("_rad"),
                "landscape column {col}"
            );
        }
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn reports_are_key_value_and_runs_log_under_their_model() {
    let vm = bubbly(&["shell", "--ck", "2,0", "--gamma", "0.9"]);
    assert!(vm.status.success(), "{}", stderr(&vm));
    let text = String::from_utf8_lossy(&vm.stdout);
    for line in text.lines() {
        assert!(line.contains(" = "), "not key = value: {line}");
    }
    // The run's Γ, not a per-cell mean (once 0.9000000000000002).
    assert!(
        text.lines()
            .any(|l| l.split_whitespace().collect::<Vec<_>>() == ["gamma_a", "=", "0.9"]),
        "{text}"
    );
    let err = stderr(&vm);
    assert!(!err.contains("bvm:") && err.contains("vm:"), "{err}");
    let quiet = bubbly(&["shell", "--ck", "2,0", "--quiet"]);
    assert!(quiet.stderr.is_empty(), "{}", stderr(&quiet));
    // --cell-tensions: the report says how many cells have their own.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    std::fs::write(&csv, "cell,gamma_a,gamma_b\n0,0.5,0.5\n3,0.6,0.7\n").unwrap();
    let ct = bubbly(&[
        "shell",
        "--ck",
        "2,0",
        "--cell-tensions",
        csv.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&ct.stdout).contains("cells_with_own_tensions      = 2"));
    // Tensions beyond --gamma's range are refused as --gamma's are.
    std::fs::write(&csv, "0,5000,1\n").unwrap();
    let bad = bubbly(&[
        "shell",
        "--ck",
        "2,0",
        "--cell-tensions",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("[0.01, 100]"), "{}", stderr(&bad));
}

#[test]
fn resume_without_its_checkpoint_names_the_flags() {
    let dir = tempfile::tempdir().unwrap();
    let ck = dir.path().join("none.json");
    let o = bubbly(&[
        "bvm",
        "--ck",
        "1,1",
        "--checkpoint",
        ck.to_str().unwrap(),
        "--resume",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("--resume") && e.contains("--checkpoint") && e.contains("none.json"),
        "{e}"
    );
}

#[test]
fn edge_cases_that_once_failed() {
    // The dodecahedron: its apical faces shut to points; that kink is the minimum, not a stall.
    let o = bubbly(&["shell", "--ck", "1,0", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        v["result"]["message"]
            .as_str()
            .unwrap()
            .contains("collapsed")
    );
    // tip at Γ = 100: the local minimum is not above the fully bulged state.
    let t = json(&["tip", "--gamma", "100", "--json"]);
    let lm = t["result"]["local_min"]["delta_e"].as_f64().unwrap();
    let fb = t["result"]["fully_bulged"]["delta_e"].as_f64().unwrap();
    assert!(lm <= fb, "local_min {lm} above fully_bulged {fb}");
    // critical without a crossing: null and why, exit 0.
    let c = bubbly(&["critical", "--gamma", "10", "--rbg-over-h", "5", "--json"]);
    assert_eq!(c.status.code(), Some(0), "{}", stderr(&c));
    let v: Value = serde_json::from_slice(&c.stdout).unwrap();
    assert!(v["result"]["gamma_defect_crit"].is_null());
    assert!(v["result"]["why"].as_str().unwrap().contains("survives"));
    // Help text as the outputs: the default δ/2 range of a tip at Γ = 0.9 is 30.39°.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("l.csv");
    let l = json(&[
        "landscape",
        "--scene",
        "tip",
        "--grid",
        "3x3",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let hi = l["input"]["half_angle_deg"][1].as_f64().unwrap();
    let help = String::from_utf8_lossy(&bubbly(&["landscape", "--help"]).stdout).into_owned();
    assert!(help.contains(&format!("{hi:.2}°")), "{hi} not in the help");
    let fig = Command::new(env!("CARGO_BIN_EXE_fig"))
        .arg("--help")
        .output()
        .unwrap();
    assert!(!String::from_utf8_lossy(&fig.stdout).contains("continuum figures of"));
}

#[test]
fn the_bvm_json_has_per_level_cells_and_a_stalled_level_says_what_helps() {
    let v = json(&[
        "bvm", "--ck", "1,1", "--gamma", "0.6", "--refine", "1", "--quiet", "--json",
    ]);
    let lc = v["result"]["level_cells"].as_array().unwrap();
    assert_eq!(lc.len(), 2);
    assert_eq!(lc[0].as_array().unwrap().len(), 32);
    // The old free-vertex scheme, stopped early: the level says so with the flag that helps.
    let o = bubbly(&[
        "bvm",
        "--ck",
        "3,0",
        "--refine",
        "1",
        "--tangential",
        "average",
        "--no-collapses",
        "--max-iter",
        "5",
    ]);
    assert_eq!(o.status.code(), Some(3));
    let e = stderr(&o);
    assert!(
        e.contains("level 0 stalled") && e.contains("try --collapses"),
        "{e}"
    );
    // A time limit is reported as the limit given, not what was left of it.
    let o = bubbly(&[
        "bvm",
        "--ck",
        "3,0",
        "--refine",
        "0",
        "--max-seconds",
        "0.01",
        "--quiet",
        "--json",
    ]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let m = v["result"]["levels"][0]["message"]
        .as_str()
        .unwrap()
        .to_string();
    if m.contains("time limit") {
        assert!(m.contains("time limit 0.01 s"), "{m}");
    }
}

/// A collapsed (3,0) level-2 mesh exported and read back: the same level, 0 iterations, the same
/// energy (measured: 312.7710715819238 both times, 48 junction edges contracted at level 0).
#[test]
fn a_collapsed_level_2_mesh_round_trips_through_fe_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let fe = dir.path().join("m.fe");
    let ck = dir.path().join("m.ckpt");
    let first = json(&[
        "bvm",
        "--ck",
        "3,0",
        "--gamma",
        "0.9",
        "--refine",
        "2",
        "--quiet",
        "--json",
        "--fe",
        fe.to_str().unwrap(),
        "--checkpoint",
        ck.to_str().unwrap(),
    ]);
    let r = &first["result"];
    assert_eq!(r["converged"], true, "{}", r["message"]);
    let e0 = r["energy"].as_f64().unwrap();
    for (flag, file) in [("--from-fe", &fe), ("--from-json", &ck)] {
        let again = json(&[
            "bvm",
            flag,
            file.to_str().unwrap(),
            "--gamma",
            "0.9",
            "--quiet",
            "--json",
        ]);
        let a = &again["result"];
        let levels = a["levels"].as_array().unwrap();
        assert_eq!(levels.len(), 1, "{flag}");
        assert_eq!(levels[0]["level"], 2, "{flag}");
        assert_eq!(levels[0]["iterations"], 0, "{flag}");
        let e1 = a["energy"].as_f64().unwrap();
        assert!((e1 - e0).abs() <= 1e-12 * e0, "{flag}: {e0} vs {e1}");
    }
    // A file whose stated sizes do not match what is rebuilt is refused, naming it and why.
    let text = std::fs::read_to_string(&fe).unwrap();
    let bad = dir.path().join("bad.fe");
    std::fs::write(&bad, text.replacen(" facets,", "1 facets,", 1)).unwrap();
    let o = bubbly(&["bvm", "--from-fe", bad.to_str().unwrap(), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("bad.fe") && e.contains("faithfully"), "{e}");
}

#[test]
fn sweep_plans_fail_whole_and_merge_needs_results() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("p.toml");
    std::fs::write(
        &plan,
        "kind = \"tip\"\n[base]\ngamma = 0.9\n[[axis]]\nname = \"gamma\"\nvalues = [0.5, -1.0]\n",
    )
    .unwrap();
    for sub in ["list", "run"] {
        let mut args = vec!["sweep", sub, plan.to_str().unwrap()];
        let res = dir.path().join("r");
        if sub == "run" {
            args.extend(["--results", res.to_str().unwrap()]);
        }
        let o = bubbly(&args);
        assert_eq!(o.status.code(), Some(2), "{sub}: {}", stderr(&o));
        assert!(stderr(&o).contains("--gamma"), "{sub}: {}", stderr(&o));
    }
    std::fs::write(&plan, "kind = \"critical\"\n[base]\nrbg_over_h = 5\n").unwrap();
    let o = bubbly(&["sweep", "list", plan.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("rbg_over_h"), "{}", stderr(&o));
    std::fs::write(&plan, "kind = \"tip\"\n[base]\ngamma = 0.9\n").unwrap();
    let out = dir.path().join("m.csv");
    let o = bubbly(&[
        "sweep",
        "merge",
        plan.to_str().unwrap(),
        "--results",
        dir.path().join("misspelt").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("misspelt") && !out.exists());
}

/// A bending run with the defaults converges (exit 0): every level averaged, κ_if reached by
/// continuation. The same level 0 with free fan centres and κ_if at once stops unconverged
/// (exit 3; under star-perp, the default when measured: |p| = 6e-3 after 21 000 iterations), which
/// the explicit flags still reproduce.
#[test]
fn a_bending_run_with_the_defaults_converges() {
    let base = [
        "shell",
        "--model",
        "bvm",
        "--ck",
        "2,0",
        "--gamma",
        "0.9",
        "--refine",
        "0",
        "--bending",
        "10",
        "--bending-cells",
        "hexagons",
        "--quiet",
    ];
    let out = bubbly(&base);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let mut free = base.to_vec();
    free.extend([
        "--tangential",
        "average-all",
        "--bending-ramp",
        "0",
        "--max-iter",
        "3000",
    ]);
    let out = bubbly(&free);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
}

/// Stiff bending on a shell whose pentagons' luminal faces shut (the paper's κ_if = 5 on the (2,0)
/// hexagons at Γ = 1.2): with the defaults (the `star` scheme) level 1 converges in ~3 s; under
/// `--bending-scheme star-perp` the same level ran away (E 169 → 4e4, 200-round limit, 127 s;
/// docs/shells.md, "Two bending schemes"), too slow to repeat here.
#[test]
fn stiff_bending_on_a_shutting_shell_converges_with_the_defaults() {
    let out = bubbly(&[
        "shell",
        "--model",
        "bvm",
        "--ck",
        "2,0",
        "--gamma",
        "1.2",
        "--refine",
        "1",
        "--bending",
        "5",
        "--bending-cells",
        "hexagons",
        "--json",
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = &j["result"];
    assert_eq!(j["input"]["spec"]["bending_scheme"], "star");
    assert_eq!(r["converged"], true);
    assert_eq!(r["level"], 1);
    assert!(r["grad_norm"].as_f64().unwrap() <= 1e-6);
    assert!(r["parts"]["bending"].as_f64().unwrap() > 0.0);
}
