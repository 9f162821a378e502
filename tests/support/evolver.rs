//! Shared by the shell and BVM test crates (`#[path]`-included): whether Surface Evolver
//! (`evolver-nox-d`) runs here, and the Evolver outputs stored under `tests/data/evolver/`.
//!
//! Without the binary a check is an error when `BUBBLY_REQUIRE_EVOLVER` is set (CI sets it in
//! `.ci/run`); otherwise it is skipped visibly: a marker file in `$BUBBLY_SKIP_DIR` (or
//! `target/tmp/skipped`), which `scripts/test.sh` counts and prints.
#![allow(dead_code)] // each crate uses its part

use std::path::PathBuf;
use std::process::{Command, Stdio};

pub const BINARY: &str = "evolver-nox-d";

/// Whether `evolver-nox-d` runs; if not, panic (CI) or record the skip of `check` and say so.
pub fn available(check: &str) -> bool {
    let runs = Command::new(BINARY)
        .arg("-h")
        .stdin(Stdio::null())
        .output()
        .is_ok();
    if runs {
        return true;
    }
    let required = std::env::var("BUBBLY_REQUIRE_EVOLVER").is_ok_and(|v| !v.is_empty() && v != "0");
    assert!(
        !required,
        "{BINARY} (Surface Evolver) is not on PATH and BUBBLY_REQUIRE_EVOLVER is set: `{check}` \
         needs it (apt-get install evolver-nox)"
    );
    let dir = std::env::var_os("BUBBLY_SKIP_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("skipped"));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join(format!("{check}.skip")),
        format!("{check}: {BINARY} is not on PATH\n"),
    )
    .unwrap();
    println!("SKIPPED: {check} ({BINARY} is not on PATH)");
    false
}

/// A stored Evolver run: the command and script that produced it, then `KEY value` lines.
pub struct Stored {
    pub path: PathBuf,
    pub lines: Vec<(String, f64)>,
}

fn data_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/evolver/{name}.txt"))
}

impl Stored {
    pub fn load(name: &str) -> Stored {
        let path = data_path(name);
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let lines = text
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
            .map(|l| {
                let (k, v) = l.split_once(' ').expect("KEY value");
                (k.to_string(), v.trim().parse().expect("a number"))
            })
            .collect();
        Stored { path, lines }
    }

    /// The values of `key`, in file order.
    pub fn values(&self, key: &str) -> Vec<f64> {
        self.lines
            .iter()
            .filter(|(k, _)| k == key)
            .map(|&(_, v)| v)
            .collect()
    }
}

/// Compare a live Evolver run with its stored output (same keys, values within `rtol`); with
/// `BUBBLY_UPDATE_EVOLVER_DATA=1` write it instead. `header`: the command and script, as comments.
pub fn check_stored(name: &str, header: &str, live: &[(String, f64)], rtol: f64) {
    let path = data_path(name);
    if std::env::var("BUBBLY_UPDATE_EVOLVER_DATA").is_ok_and(|v| v == "1") {
        let mut text: String = header.lines().map(|l| format!("# {l}\n")).collect();
        for (k, v) in live {
            text += &format!("{k} {v:.17e}\n");
        }
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        return;
    }
    let stored = Stored::load(name);
    assert_eq!(
        stored.lines.iter().map(|l| &l.0).collect::<Vec<_>>(),
        live.iter().map(|l| &l.0).collect::<Vec<_>>(),
        "{}: keys differ from the live run",
        path.display()
    );
    for ((k, s), (_, l)) in stored.lines.iter().zip(live) {
        assert!(
            (s - l).abs() <= rtol * s.abs().max(1.0),
            "{}: {k} stored {s} vs live Evolver {l} (rtol {rtol:e})",
            path.display()
        );
    }
}
