//! The shell figures as a sweep: `fig --quick --plan P FIGURE` writes its runs as a plan,
//! `bubbly sweep run P --results D --jobs 2` computes them, and `fig --quick --results D FIGURE`
//! draws tables identical, byte for byte, to those `fig --quick FIGURE` draws from its own cache;
//! a run missing from D is a one-line error naming it, D and how to compute it, and nothing is
//! written. The figure is `fig:fig_ico_shells_bubbly`, the cheapest shell figure under --quick
//! (4 small runs, each stopped by its tolerance or its iteration limit, never by the clock, so
//! their results do not depend on the machine's load).

use std::path::Path;
use std::process::{Command, Output};

const FIGURE: &str = "fig_ico_shells_bubbly";

fn run(exe: &str, args: &[&str]) -> Output {
    let out = Command::new(exe).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{exe} {args:?}:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn fig(args: &[&str]) -> Output {
    run(env!("CARGO_BIN_EXE_fig"), args)
}

fn bubbly(args: &[&str]) -> Output {
    run(env!("CARGO_BIN_EXE_bubbly"), args)
}

/// The CSV files of a data folder, by name, with their bytes.
fn csvs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_figure_drawn_from_a_sweep_equals_the_figure_drawn_from_its_cache() {
    let tmp = tempfile::tempdir().unwrap();
    let t = |name: &str| tmp.path().join(name);
    let (plan, results) = (t("plan.toml"), t("results"));
    let out = fig(&["--quick", "--plan", s(&plan), FIGURE]);
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        format!("4 shell runs -> {}", plan.display())
    );
    assert!(
        !t("figures").exists() && !t("data").exists(),
        "--plan draws nothing"
    );
    bubbly(&[
        "sweep",
        "run",
        s(&plan),
        "--results",
        s(&results),
        "--jobs",
        "2",
    ]);
    fig(&[
        "--quick",
        "--results",
        s(&results),
        FIGURE,
        "--data-dir",
        s(&t("swept")),
        "--out-dir",
        s(&t("swept-figures")),
    ]);
    let own = fig(&[
        "--quick",
        FIGURE,
        "--data-dir",
        s(&t("own")),
        "--out-dir",
        s(&t("own-figures")),
    ]);
    let (want, got) = (csvs(&t("own")), csvs(&t("swept")));
    assert_eq!(want.len(), 2, "{want:?}");
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&got), names(&want));
    for ((name, a), (_, b)) in want.iter().zip(&got) {
        assert!(
            a == b,
            "{name} differs:\n{}\n---\n{}",
            String::from_utf8_lossy(a),
            String::from_utf8_lossy(b)
        );
    }
    assert!(
        !t("swept").join("bvm_runs").exists(),
        "--results ran nothing"
    );
    assert!(t("swept-figures").join(format!("{FIGURE}.png")).exists());
    // The plan's keys (read back from its TOML) are the keys of the figure's own cache.
    let mut cached: Vec<String> = std::fs::read_dir(t("own").join("bvm_runs"))
        .unwrap()
        .flatten()
        .map(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.trim_end_matches(".json")
                .rsplit('-')
                .next()
                .unwrap()
                .to_string()
        })
        .collect();
    let list = bubbly(&["sweep", "list", s(&plan)]);
    let mut keys: Vec<String> = String::from_utf8_lossy(&list.stdout)
        .lines()
        .map(|l| l.split_whitespace().nth(1).unwrap().to_string())
        .collect();
    cached.sort();
    keys.sort();
    assert_eq!(keys, cached);
    assert!(String::from_utf8_lossy(&own.stderr).contains("cells, level"));
    // The merge: a row per run, done, with the spec's parameters and the scalar outputs.
    let table = t("table.csv");
    bubbly(&[
        "sweep",
        "merge",
        s(&plan),
        "--results",
        s(&results),
        "--out",
        s(&table),
    ]);
    let csv = std::fs::read_to_string(&table).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "shell.CasparKlug.t1",
        "gamma_a",
        "status",
        "energy",
        "grad_norm",
        "n_cells",
    ] {
        assert!(header.split(',').any(|c| c == col), "{col}: {header}");
    }
    assert!(!header.contains("seconds"), "{header}");
    assert_eq!(csv.lines().count(), 5);
    assert!(csv.lines().skip(1).all(|l| l.contains(",done,")), "{csv}");

    // A run missing from the results folder: one line naming it, the folder and the commands,
    // exit 1, nothing written.
    let partial = t("partial");
    std::fs::create_dir(&partial).unwrap();
    for (i, e) in std::fs::read_dir(&results).unwrap().flatten().enumerate() {
        if i > 0 {
            std::fs::copy(e.path(), partial.join(e.file_name())).unwrap();
        }
    }
    let gone = std::fs::read_dir(&results)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .find(|n| !partial.join(n).exists())
        .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fig"))
        .args(["--quick", "--results", s(&partial), FIGURE])
        .args(["--data-dir", s(&t("partial-data"))])
        .args(["--out-dir", s(&t("partial-figures"))])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    for want in [
        "fig: error: 1 of the 4 shell runs are not in",
        gone.trim_end_matches(".json"),
        s(&partial),
        "is missing",
        "bubbly sweep run PLAN --results",
        "fig --quick --plan PLAN",
    ] {
        assert!(err.contains(want), "{want:?} not in: {err}");
    }
    assert!(!t("partial-data").exists() && !t("partial-figures").exists());
}
