//! `bubbly sweep`: a 6-run plan run as one job, as 3 shards and with --jobs 2 gives identical
//! merged CSVs; a run killed in the middle resumes and the merge is unchanged; bad plans are
//! one-line errors naming the file.

use std::path::Path;
use std::process::Command;

fn bubbly(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(args: &[&str]) {
    let out = bubbly(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

const PLAN: &str = r#"
kind = "shell"
[base]
model = "bvm"
refine = 1
[[axis]]
name = "ck"
values = [[1, 1], [2, 0]]
[[axis]]
name = "gamma"
values = [0.6, 0.65, 0.7]
"#;

fn merged(plan: &Path, dir: &Path) -> String {
    let out = dir.with_extension("csv");
    ok(&[
        "sweep",
        "merge",
        plan.to_str().unwrap(),
        "--results",
        dir.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    std::fs::read_to_string(out).unwrap()
}

#[test]
fn one_job_shards_and_a_pool_merge_alike_and_a_killed_run_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = tmp.path().join("plan.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let p = plan.to_str().unwrap();
    let list = bubbly(&["sweep", "list", p]);
    assert_eq!(String::from_utf8_lossy(&list.stdout).lines().count(), 6);
    let one = tmp.path().join("one");
    ok(&["sweep", "run", p, "--results", one.to_str().unwrap()]);
    let want = merged(&plan, &one);
    assert_eq!(want.lines().count(), 7, "{want}");
    assert!(want.lines().skip(1).all(|l| l.contains(",done,")), "{want}");
    let shards = tmp.path().join("shards");
    for i in 0..3 {
        ok(&[
            "sweep",
            "run",
            p,
            "--results",
            shards.to_str().unwrap(),
            "--shard",
            &format!("{i}/3"),
        ]);
    }
    assert_eq!(merged(&plan, &shards), want, "3 shards");
    let pool = tmp.path().join("pool");
    ok(&[
        "sweep",
        "run",
        p,
        "--results",
        pool.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    assert_eq!(merged(&plan, &pool), want, "--jobs 2");
    // SLURM's array variables pick the shard when no share is given.
    let slurm = tmp.path().join("slurm");
    for i in 0..2 {
        let out = Command::new(env!("CARGO_BIN_EXE_bubbly"))
            .args(["sweep", "run", p, "--results", slurm.to_str().unwrap()])
            .env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", "2")
            .output()
            .unwrap();
        assert!(out.status.success());
    }
    assert_eq!(merged(&plan, &slurm), want, "array tasks");
    // Kill a shard in the middle of its runs (after its first checkpoint), then run it again.
    let killed = tmp.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .args([
            "sweep",
            "run",
            p,
            "--results",
            killed.to_str().unwrap(),
            "--shard",
            "1/3",
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    let has_checkpoint = || {
        std::fs::read_dir(&killed)
            .into_iter()
            .flatten()
            .flatten()
            .any(|e| e.file_name().to_string_lossy().ends_with(".ckpt.json"))
    };
    while !has_checkpoint()
        && child.try_wait().unwrap().is_none()
        && started.elapsed().as_secs() < 120
    {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // Killed while running, with a checkpoint on disk (else "resumes" would not be exercised).
    let running = child.try_wait().unwrap().is_none();
    let _ = child.kill();
    let _ = child.wait();
    assert!(running, "the shard ended before it wrote a checkpoint");
    let ckpts: Vec<std::path::PathBuf> = std::fs::read_dir(&killed)
        .into_iter()
        .flatten()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".ckpt.json"))
        .collect();
    assert_eq!(ckpts.len(), 1, "one checkpoint after the kill: {ckpts:?}");
    // The resumed run starts from it: in a copy of the folder whose checkpoint says the VM start's
    // energy is 12345, the run reports that number (a fresh run would compute the VM again).
    let probe = tmp.path().join("probe");
    std::fs::create_dir(&probe).unwrap();
    for e in std::fs::read_dir(&killed).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), probe.join(e.file_name())).unwrap();
    }
    let name = ckpts[0].file_name().unwrap().to_string_lossy().to_string();
    let mut ck: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(probe.join(&name)).unwrap()).unwrap();
    ck["vm"]["energy"] = 12345.0.into();
    std::fs::write(probe.join(&name), ck.to_string()).unwrap();
    ok(&[
        "sweep",
        "run",
        p,
        "--results",
        probe.to_str().unwrap(),
        "--shard",
        "1/3",
    ]);
    let key = name.trim_end_matches(".ckpt.json");
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(probe.join(format!("{key}.json"))).unwrap())
            .unwrap();
    assert_eq!(
        record["report"]["result"]["vm_energy"], 12345.0,
        "the resumed run did not start from its checkpoint"
    );
    assert!(
        !probe.join(&name).exists(),
        "a finished run removes its checkpoint"
    );
    let status = bubbly(&["sweep", "status", p, "--results", killed.to_str().unwrap()]);
    assert_eq!(status.status.code(), Some(3), "not all done yet");
    for i in 0..3 {
        ok(&[
            "sweep",
            "run",
            p,
            "--results",
            killed.to_str().unwrap(),
            "--shard",
            &format!("{i}/3"),
        ]);
    }
    assert_eq!(merged(&plan, &killed), want, "after the kill");
    let status = bubbly(&["sweep", "status", p, "--results", killed.to_str().unwrap()]);
    assert!(status.status.success());
}

#[test]
fn bad_plans_are_one_line_errors() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, text) in [
        (
            "typo",
            "kind = \"shell\"\n[[axis]]\nname = \"gama\"\nvalues = [0.9]\n",
        ),
        ("kind", "kind = \"planet\"\n"),
        (
            "zip",
            "kind = \"tip\"\ncombine = \"zip\"\n[[axis]]\nname = \"gamma\"\nvalues = [0.5, 0.9]\n[[axis]]\nname = \"n\"\nvalues = [5]\n",
        ),
        (
            "empty",
            "kind = \"tip\"\n[[axis]]\nname = \"gamma\"\nvalues = []\n",
        ),
        ("toml", "kind = \n"),
        (
            "both",
            "kind = \"tip\"\n[[axis]]\nname = \"gamma\"\nvalues = [0.9]\n[[run]]\ngamma = 0.8\n",
        ),
        (
            "listed",
            "kind = \"tip\"\n[[run]]\ngamma = 0.8\n[[run]]\ngama = 0.8\n",
        ),
        ("spec", "kind = \"run\"\n[[run]]\ngamma_a = 0.8\n"),
    ] {
        let plan = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&plan, text).unwrap();
        let out = bubbly(&["sweep", "list", plan.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
        assert!(err.contains(&format!("{name}.toml")), "{name}: {err}");
    }
    // A run whose input is out of range fails the whole plan up front (issue 21), at `run` as at
    // `list`: exit 2, the run and the flag named, nothing written.
    let plan = tmp.path().join("range.toml");
    std::fs::write(
        &plan,
        "kind = \"tip\"\n[[axis]]\nname = \"gamma\"\nvalues = [0.9, 1e9]\n",
    )
    .unwrap();
    let dir = tmp.path().join("r");
    let out = bubbly(&[
        "sweep",
        "run",
        plan.to_str().unwrap(),
        "--results",
        dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("run 1") && err.contains("--gamma must be in"),
        "{err}"
    );
    assert!(!dir.exists() || std::fs::read_dir(&dir).unwrap().next().is_none());
}

/// The README's example plans are valid plans.
#[test]
fn the_example_plans_list() {
    for (plan, n) in [
        ("examples/sweeps/shells.toml", 6),
        ("examples/sweeps/tip_gamma.toml", 26),
    ] {
        let path = format!("{}/{plan}", env!("CARGO_MANIFEST_DIR"));
        let out = bubbly(&["sweep", "list", &path]);
        assert!(
            out.status.success(),
            "{plan}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            String::from_utf8_lossy(&out.stdout).lines().count(),
            n,
            "{plan}"
        );
    }
}
