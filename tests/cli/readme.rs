//! The README's worked examples cannot go stale: every `$ bubbly …` line in a ```console block of
//! README.md is run (in a scratch folder) and its stdout compared with the lines under it.
//!
//! Rules: each expected line is matched, in order, to the next output line with the same first
//! token (the key), so a block may show a subset of the lines. Within a line, a number matches when
//! the output's, rounded to the digits the README shows (in its notation), is the README's text:
//! every digit shown is compared, residuals too; `…` matches any one token (timings); other
//! tokens are equal. The README's Python block is run by python/tests/test_readme.py (in
//! scripts/test.sh, where the package is built).

use std::process::Command;

fn tokens(line: &str) -> Vec<&str> {
    line.split(|c: char| c.is_whitespace() || "=,()±".contains(c))
        .filter(|t| !t.is_empty())
        .collect()
}

fn same_token(want: &str, got: &str) -> bool {
    if want == "…" || want == got {
        return true;
    }
    let (Ok(_), Ok(g)) = (want.parse::<f64>(), got.parse::<f64>()) else {
        return false;
    };
    // The output rounded to the README's digits, written the README's way.
    let (mantissa, exp) = match want.split_once(['e', 'E']) {
        Some((m, e)) => (m, Some(e)),
        None => (want, None),
    };
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len());
    match exp {
        Some(_) => format!("{g:.decimals$e}") == want.replace('E', "e"),
        None => format!("{g:.decimals$}") == want,
    }
}

/// The (command, expected lines) pairs of README.md's console blocks.
fn examples(readme: &str) -> Vec<(String, Vec<String>)> {
    let mut out: Vec<(String, Vec<String>)> = Vec::new();
    let mut in_console = false;
    for line in readme.lines() {
        if line.starts_with("```") {
            in_console = line.trim() == "```console";
            continue;
        }
        if !in_console {
            continue;
        }
        if let Some(cmd) = line.strip_prefix("$ ") {
            out.push((cmd.to_string(), Vec::new()));
        } else if let Some(last) = out.last_mut() {
            last.1.push(line.to_string());
        }
    }
    out
}

fn check(cmd: &str, want: &[String], stdout: &str) -> Result<(), String> {
    let got: Vec<&str> = stdout.lines().collect();
    let mut at = 0;
    for w in want {
        let wt = tokens(w);
        let Some(key) = wt.first() else { continue };
        let found = (at..got.len()).find(|&i| tokens(got[i]).first() == Some(key));
        let Some(i) = found else {
            return Err(format!("`{cmd}`: no output line for `{w}` after line {at}"));
        };
        let gt = tokens(got[i]);
        if wt.len() != gt.len() || !wt.iter().zip(&gt).all(|(a, b)| same_token(a, b)) {
            return Err(format!("`{cmd}`:\n  README: {w}\n  output: {}", got[i]));
        }
        at = i + 1;
    }
    Ok(())
}

#[test]
fn every_readme_example_gives_its_output() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let examples = examples(&readme);
    assert!(
        examples.len() >= 9,
        "only {} examples found",
        examples.len()
    );
    let dir = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for (cmd, want) in &examples {
        let mut words = cmd.split_whitespace();
        assert_eq!(
            words.next(),
            Some("bubbly"),
            "a README example runs bubbly: {cmd}"
        );
        let out = Command::new(env!("CARGO_BIN_EXE_bubbly"))
            .args(words)
            .current_dir(dir.path())
            .output()
            .unwrap();
        if !out.status.success() {
            failures.push(format!(
                "`{cmd}` exited {:?}: {}",
                out.status.code(),
                String::from_utf8_lossy(&out.stderr)
            ));
            continue;
        }
        if let Err(e) = check(cmd, want, &String::from_utf8_lossy(&out.stdout)) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The comparison itself can fail: a changed digit, a missing key, a different word.
#[test]
fn the_comparison_rejects_a_changed_output() {
    let want = vec![
        "energy = 3.083473822140024".to_string(),
        "feasible = true".to_string(),
    ];
    assert!(
        check(
            "x",
            &want,
            "a = 1\nenergy = 3.083473822140024\nfeasible = true\n"
        )
        .is_ok()
    );
    assert!(check("x", &want, "energy = 3.0834739\nfeasible = true\n").is_err());
    assert!(check("x", &want, "energy = 3.0834738221\nfeasible = true\n").is_err());
    assert!(check("x", &want, "energy = 3.083473822140024\n").is_err());
    assert!(check("x", &want, "energy = 3.083473822140024\nfeasible = false\n").is_err());
    // Every digit shown counts, residuals too; more output digits round to the shown ones.
    assert!(check("x", &want, "energy = 3.083473822140025\nfeasible = true\n").is_err());
    let tiny = vec!["grad_norm 1.072e-9 ± 0.21134".to_string()];
    assert!(check("x", &tiny, "grad_norm 1.0724e-9 ± 0.211344").is_ok());
    assert!(check("x", &tiny, "grad_norm 1.073e-9 ± 0.21134").is_err());
    assert!(check("x", &tiny, "grad_norm 3.0e-9 ± 0.21134").is_err());
    assert!(check("x", &tiny, "grad_norm 1.072e-9 ± 0.21135").is_err());
}
