//! Runs `fig --quick` into a temporary directory and checks its output: every expected file exists,
//! every CSV parses with a header and has no NaN/inf, every PNG decodes. Also the CLI's error path.

use std::path::Path;
use std::process::Command;

const STEMS: [&str; 14] = [
    "fig_shells_pentagonal_collapse",
    "fig_ico_shells_bubbly",
    "fig_modulation_pressure_rigidity",
    "fig_si_stabilization_linetension",
    "fig_energy_landscapes_extrusion_bvm",
    "fig_critical_tension_defect_bvm",
    "fig_extrusion_core_energy",
    "fig_energy_landscapes_extrusion",
    "fig_critical_tension_defect",
    "fig_energy_landscapes_linetension",
    "fig_extrusion_comparison_mean_field_VM",
    "speed_vs_error",
    "shell_speed_vs_error",
    "errata",
];

const CSVS: [&str; 30] = [
    "fig_shells_pentagonal_collapse",
    "fig_shells_pentagonal_collapse-cells",
    "fig_ico_shells_bubbly-asphericity",
    "fig_ico_shells_bubbly-area_ratio",
    "fig_modulation_pressure_rigidity",
    "fig_modulation_pressure_rigidity-cells",
    "fig_si_stabilization_linetension",
    "fig_si_stabilization_linetension-cells",
    "fig_energy_landscapes_extrusion_bvm",
    "fig_energy_landscapes_extrusion_bvm-sections",
    "fig_critical_tension_defect_bvm",
    "fig_critical_tension_defect_bvm-cells",
    "fig_extrusion_core_energy",
    "fig_energy_landscapes_extrusion",
    "fig_energy_landscapes_extrusion-landscapes",
    "fig_energy_landscapes_extrusion-marks",
    "fig_critical_tension_defect",
    "fig_critical_tension_defect-crit",
    "fig_critical_tension_defect-marks",
    "fig_energy_landscapes_linetension-landscapes",
    "fig_energy_landscapes_linetension-marks",
    "fig_extrusion_comparison_mean_field_VM",
    "fig_extrusion_comparison_mean_field_VM-gamma",
    "fig_extrusion_comparison_mean_field_VM-marks",
    "fig_extrusion_comparison_mean_field_VM-vm_shells",
    "speed_vs_error",
    "shell_speed_vs_error",
    "errata",
    // inputs written by this test
    "bench_speed_error",
    "bench_bvm_speed_error",
];

fn fig() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fig"))
}

fn check_csv(path: &Path) {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = r.headers().unwrap().clone();
    assert!(!header.is_empty(), "{}: no header", path.display());
    let mut n = 0;
    for rec in r.records() {
        let rec = rec.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(rec.len(), header.len(), "{}: ragged row", path.display());
        for f in rec.iter() {
            let l = f.to_ascii_lowercase();
            assert!(
                !l.contains("nan") && !l.contains("inf"),
                "{}: non-finite field {f:?}",
                path.display()
            );
            if let Ok(x) = f.parse::<f64>() {
                assert!(x.is_finite());
            }
        }
        n += 1;
    }
    assert!(n > 0, "{}: no rows", path.display());
}

#[test]
fn quick_run_writes_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let (out, data) = (dir.path().join("figures"), dir.path().join("data"));
    std::fs::create_dir_all(&data).unwrap();
    // Optional inputs other programs write: give both, so the figures that read them are exercised.
    std::fs::write(
        data.join("bench_speed_error.csv"),
        "solver,tolerance,time_us,error\nbrent,1e-6,12.5,3e-7\nbrent,1e-10,20.1,2e-11\nbisect,1e-6,40,8e-7\nbisect,1e-10,75,9e-11\n",
    )
    .unwrap();
    // The BVM benchmark's speed-against-error table (`cargo bench --bench bvm -- --speed-error`):
    // two bubbly levels, an Evolver trace (no δ/2 measured: empty fields) and its two marks.
    let h = "solver,shell,gamma,level,point,seconds,energy,energy_rel_error,pent_half_angle_deg,\
             pent_half_angle_error_deg,n_vertices,converged,reference,energy_h0,energy_h0_error,\
             pent_half_angle_h0_deg,pent_half_angle_h0_error_deg";
    let tail = "h->0,1.4399e2,2.1e-1,30.2,5.1e-1";
    std::fs::write(
        data.join("bench_bvm_speed_error.csv"),
        format!(
            "{h}\nbubbly,ck-2-0,0.9,1,minimum,0.2,1.4484e2,5.9e-3,28.19,2.03,1644,true,{tail}\n\
             bubbly,ck-2-0,0.9,2,minimum,0.9,1.4420e2,1.5e-3,29.71,0.51,7084,true,{tail}\n\
             evolver-cg,ck-2-0,0.9,2,trace,0.5,1.4430e2,2.1e-3,,,7084,false,{tail}\n\
             evolver-cg,ck-2-0,0.9,2,same_time,1.2,1.4429e2,2.0e-3,24.6,5.6,7084,false,{tail}\n\
             evolver-cg,ck-2-0,0.9,2,ten_times,9.5,1.4421e2,1.5e-3,28.0,2.2,7084,false,{tail}\n"
        ),
    )
    .unwrap();
    std::fs::write(
        data.join("vm_shells_tipvm.csv"),
        "t1,t2,gamma,n_cells,pentagon_half_angle_deg,pentagon_area_ratio,energy\n8,0,0.8,642,9.5,0.5,1\n8,0,1.2,642,14.0,0.3,1\n12,0,1.0,1442,12.0,0.4,1\n",
    )
    .unwrap();
    let res = fig()
        .arg("--quick")
        .arg("--out-dir")
        .arg(&out)
        .arg("--data-dir")
        .arg(&data)
        .output()
        .unwrap();
    assert!(
        res.status.success(),
        "fig --quick failed:\n{}\n{}",
        String::from_utf8_lossy(&res.stdout),
        String::from_utf8_lossy(&res.stderr)
    );
    for stem in STEMS {
        for ext in ["png", "svg"] {
            let p = out.join(format!("{stem}.{ext}"));
            assert!(p.exists(), "missing {}", p.display());
        }
        let img = image::open(out.join(format!("{stem}.png")))
            .unwrap_or_else(|e| panic!("{stem}.png: {e}"));
        assert!(img.width() > 500 && img.height() > 300);
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.trim_end().ends_with("</svg>"),
            "{stem}.svg is not a whole SVG"
        );
    }
    for name in CSVS {
        let p = data.join(format!("{name}.csv"));
        assert!(p.exists(), "missing {}", p.display());
        check_csv(&p);
    }
    // The shell figures' runs are cached, one JSON per run; a second run reads them all back and
    // runs nothing (a run prints a progress line only when it computes).
    let runs = data.join("bvm_runs");
    let n_runs = std::fs::read_dir(&runs).unwrap().count();
    assert!(n_runs >= 10, "only {n_runs} cached runs");
    let again = fig()
        .args([
            "--quick",
            "fig_si_stabilization_linetension",
            "fig_critical_tension_defect_bvm",
        ])
        .arg("--out-dir")
        .arg(&out)
        .arg("--data-dir")
        .arg(&data)
        .output()
        .unwrap();
    assert!(again.status.success());
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(
        !err.contains("cells, level"),
        "cached runs were run again:\n{err}"
    );
    assert_eq!(std::fs::read_dir(&runs).unwrap().count(), n_runs);
    // Every shell summary row says whether its run converged.
    let mut r = csv::Reader::from_path(data.join("fig_modulation_pressure_rigidity.csv")).unwrap();
    let conv = r
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "converged")
        .unwrap();
    for rec in r.records() {
        let v = rec.unwrap()[conv].to_string();
        assert!(v == "0" || v == "1", "converged = {v:?}");
    }
    // Every CSV present (including any not listed) is clean, and no temporary files are left.
    for d in [&out, &data, &runs] {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            assert!(
                !name.starts_with('.'),
                "temporary file left: {}",
                p.display()
            );
            if name.ends_with(".csv") && name != "vm_shells_tipvm.csv" {
                check_csv(&p);
            }
        }
    }
}

#[test]
fn missing_benchmark_data_is_measured_in_place() {
    // Without the benchmark's table the figure measures speed against error itself.
    let dir = tempfile::tempdir().unwrap();
    let res = fig()
        .arg("--quick")
        .arg("speed_vs_error")
        .arg("--out-dir")
        .arg(dir.path())
        .arg("--data-dir")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    assert!(dir.path().join("speed_vs_error.png").exists());
    let csv = dir.path().join("speed_vs_error.csv");
    check_csv(&csv);
    let mut r = csv::Reader::from_path(&csv).unwrap();
    assert!(r.records().count() >= 10, "both ladders measured");
}

#[test]
fn bad_arguments_exit_2_with_one_line() {
    for args in [vec!["--no-such-flag"], vec!["fig:no_such_figure"]] {
        let res = fig().args(&args).output().unwrap();
        assert_eq!(res.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&res.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("fig: error:"), "{err}");
    }
}
