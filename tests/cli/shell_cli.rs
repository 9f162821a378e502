//! `bubbly shell` end to end: JSON summary of a converged CK shell, VTK and .fe files, and bad
//! input as a one-line error with exit code 2.

use std::process::Command;

fn bubbly(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .arg("shell")
        .args(args)
        .output()
        .expect("bubbly runs")
}

#[test]
fn json_summary_of_a_ck_shell() {
    let dir = tempfile::tempdir().unwrap();
    let vtk = dir.path().join("s.vtk");
    let fe = dir.path().join("s.fe");
    let out = bubbly(&[
        "--ck",
        "3,0",
        "--gamma",
        "1.1",
        "--json",
        "--vtk",
        vtk.to_str().unwrap(),
        "--fe",
        fe.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert_eq!(v["n_cells"], 92);
    assert_eq!(v["converged"], true);
    assert!(v["grad_norm"].as_f64().unwrap() < 1e-8);
    assert!(v["max_volume_error"].as_f64().unwrap() <= 1e-10);
    assert!(v["energy"].as_f64().unwrap() < v["initial_energy"].as_f64().unwrap());
    let classes = v["classes"].as_array().unwrap();
    let pent = classes.iter().find(|c| c["neighbours"] == 5).unwrap();
    assert_eq!(pent["count"], 12);
    // Pentagons widen outward (δ/2 > 0) and their apical face is the smaller one.
    assert!(pent["half_angle_deg_mean"].as_f64().unwrap() > 0.0);
    assert!(pent["area_ratio_mean"].as_f64().unwrap() < 1.0);
    assert!(v["asphericity"].as_f64().unwrap() >= 0.0);
    let text = std::fs::read_to_string(&vtk).unwrap();
    assert!(text.starts_with("# vtk DataFile Version 3.0"));
    let n_faces = 2 * 92 + 3 * 92 - 6;
    assert!(
        text.contains(&format!("POLYGONS {n_faces} ")),
        "polygon count"
    );
    assert!(text.contains("SCALARS height double 1"));
    let fe_text = std::fs::read_to_string(&fe).unwrap();
    assert_eq!(
        fe_text
            .lines()
            .filter(|l| l.ends_with("volume 1.00000000000000000e0"))
            .count(),
        92
    );
}

#[test]
fn text_summary_of_a_random_shell() {
    let out = bubbly(&["--random", "60", "--seed", "3", "--max-seconds", "2"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(s.contains("n_cells          60"), "{s}");
    assert!(!s.contains("NaN"), "{s}");
    // Converged or not, it says which.
    assert!(
        s.contains("converged        true") || s.contains("converged        false  (not converged"),
        "{s}"
    );
}

#[test]
fn bad_input_exits_2_with_one_line() {
    for args in [
        vec!["--ck", "0,0"],
        vec!["--ck", "2"],
        vec!["--ck", "a,1"],
        vec!["--random", "5"],
        vec!["--gamma=-1"],
        vec!["--ck", "2,0", "--gamma-b=-0.5"],
        vec!["--ck", "2,0", "--tol=0"],
        vec!["--ck", "2,0", "--random", "50"],
    ] {
        let out = bubbly(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}
