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
    assert_eq!(v["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(v["input"]["model"], "vm");
    assert_eq!(v["input"]["spec"]["gamma_a"], 1.1);
    assert_eq!(v["input"]["vtk"], vtk.to_str().unwrap());
    let v = &v["result"];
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
    let out = bubbly(&["--random", "60", "--seed", "3"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(s.contains("n_cells                      = 60"), "{s}");
    assert!(!s.contains("NaN"), "{s}");
    assert!(s.contains("converged                    = true"), "{s}");
}

/// A run stopped by its iteration limit prints its report and exits 3, so a script can tell.
#[test]
fn an_unconverged_run_exits_3_with_its_report() {
    let out = bubbly(&["--ck", "3,0", "--max-iter", "5", "--json"]);
    assert_eq!(out.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert_eq!(v["result"]["converged"], false);
    assert_eq!(v["result"]["iterations"], 5);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not converged"), "{err}");
}

/// Output files are checked before the run: a missing folder is named, nothing is computed.
#[test]
fn output_paths_are_checked_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/s.vtk");
    for flag in ["--vtk", "--vtp", "--fe"] {
        let out = bubbly(&["--ck", "12,0", flag, missing.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{flag}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(flag) && err.contains("does not exist") && err.contains("no/such"),
            "{flag}: {err}"
        );
        let out = bubbly(&["--ck", "12,0", flag, dir.path().to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{flag}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("is a folder"));
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "nothing written"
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
        vec!["--ck", "2,0", "--gamma", "1e308"],
        vec!["--ck", "2,0", "--gamma", "-1"],
        vec!["--ck", "2,0", "--gamma", "nan"],
        vec!["--gamma-defect", "0.5"],
        vec!["--ck", "2,0", "--max-seconds", "inf"],
        vec!["--model", "bvm", "--ck", "2,0", "--round-steps", "0"],
        // A BVM-only flag on a VM run.
        vec!["--ck", "2,0", "--round-steps", "60"],
        vec!["--ck", "2,0", "--collapse-check-every", "1"],
        vec!["--ck", "2,0", "--no-zip"],
        vec![
            "--model",
            "bvm",
            "--ck",
            "2,0",
            "--collapse-check-every",
            "-1",
        ],
    ] {
        let out = bubbly(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
        for flag in ["--round-steps", "--collapse-check-every", "--no-zip"] {
            if args.contains(&flag) {
                assert!(err.contains(&flag[2..]), "{args:?}: {err}");
            }
        }
    }
}

/// VM and BVM files name their arrays alike (cell_id, neighbours, face_type), legacy and XML.
#[test]
fn vm_and_bvm_vtk_share_array_names() {
    let dir = tempfile::tempdir().unwrap();
    let names = |text: &str, legacy: bool| -> Vec<String> {
        let mut v: Vec<String> = text
            .lines()
            .filter_map(|l| {
                if legacy {
                    l.strip_prefix("SCALARS ")?
                        .split_whitespace()
                        .next()
                        .map(String::from)
                } else {
                    let i = l.find("Name=\"")? + 6;
                    Some(l[i..].split('"').next()?.to_string())
                }
            })
            .filter(|n| ["cell_id", "neighbours", "face_type"].contains(&n.as_str()))
            .collect();
        v.sort();
        v
    };
    let want = vec!["cell_id", "face_type", "neighbours"];
    for model in ["vm", "bvm"] {
        let (vtk, vtp) = (dir.path().join("s.vtk"), dir.path().join("s.vtp"));
        let out = bubbly(&[
            "--model",
            model,
            "--ck",
            "1,1",
            "--gamma",
            "0.6",
            "--vtk",
            vtk.to_str().unwrap(),
            "--vtp",
            vtp.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{model}");
        assert_eq!(
            names(&std::fs::read_to_string(&vtk).unwrap(), true),
            want,
            "{model} .vtk"
        );
        assert_eq!(
            names(&std::fs::read_to_string(&vtp).unwrap(), false),
            want,
            "{model} .vtp"
        );
    }
}
