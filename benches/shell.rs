//! Discrete-shell benchmark (plain timing, harness = false): minimisation time and iterations
//! against the number of cells and against the tolerance (speed against energy error), and Surface
//! Evolver's time on the same small shell when `evolver-nox-d` is installed. Writes
//! `data/bench_shell.csv` and prints a table.
//!
//! `cargo bench --bench shell` (env BUBBLY_BENCH_SIZES="4,8,12,16,20", BUBBLY_BENCH_EVOLVER_STEPS="5,15,30"; Evolver runs conjugate gradients, `U`).

use bubbly::constrained::SolverOptions;
use bubbly::shell::io::write_fe;
use bubbly::shell::{caspar_klug, minimise};
use std::io::Write;
use std::process::Command;
use std::time::Instant;

fn env_list(name: &str, default: &str) -> Vec<u32> {
    std::env::var(name)
        .unwrap_or_else(|_| default.into())
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect()
}

fn main() {
    std::fs::create_dir_all("data").expect("data/");
    let mut rows: Vec<String> = vec![
        "kind,shell,n_cells,tol,iterations,grad_norm,energy,rel_energy_error,seconds,converged"
            .into(),
    ];
    let gamma = 0.9;
    println!(
        "{:<10} {:>8} {:>7} {:>9} {:>6} {:>10} {:>10} {:>8}",
        "kind", "shell", "cells", "tol", "iters", "|p|", "rel dE", "seconds"
    );
    let push = |rows: &mut Vec<String>,
                kind: &str,
                shell: &str,
                n: usize,
                tol: f64,
                it: usize,
                g: f64,
                e: f64,
                de: f64,
                t: f64,
                c: bool| {
        println!(
            "{kind:<10} {shell:>8} {n:>7} {tol:>9.0e} {it:>6} {g:>10.2e} {de:>10.2e} {t:>8.3}"
        );
        rows.push(format!(
            "{kind},{shell},{n},{tol:e},{it},{g:e},{e:.15e},{de:e},{t:.6},{c}"
        ));
    };
    // Against N, to |p| < 1e-8.
    for t in env_list("BUBBLY_BENCH_SIZES", "4,8,12,16,20") {
        let mut s = caspar_klug(t, 0, gamma, gamma).expect("CK shell");
        let rep = minimise(
            &mut s,
            &SolverOptions {
                tol: 1e-8,
                max_seconds: Some(300.0),
                ..SolverOptions::vm()
            },
        )
        .expect("minimise");
        push(
            &mut rows,
            "size",
            &format!("{t}_0"),
            s.n_cells(),
            1e-8,
            rep.iterations,
            rep.grad_norm,
            rep.energy,
            f64::NAN,
            rep.wall_seconds,
            rep.converged(),
        );
    }
    // Against tolerance, on (12,0): energy error relative to a 1e-11 reference.
    let mut reference = caspar_klug(12, 0, gamma, gamma).expect("CK shell");
    let r_ref = minimise(
        &mut reference,
        &SolverOptions {
            tol: 1e-11,
            ..SolverOptions::vm()
        },
    )
    .expect("minimise");
    for tol in [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10] {
        let mut s = caspar_klug(12, 0, gamma, gamma).expect("CK shell");
        let rep = minimise(
            &mut s,
            &SolverOptions {
                tol,
                ..SolverOptions::vm()
            },
        )
        .expect("minimise");
        let de = (rep.energy - r_ref.energy) / r_ref.energy;
        push(
            &mut rows,
            "tolerance",
            "12_0",
            s.n_cells(),
            tol,
            rep.iterations,
            rep.grad_norm,
            rep.energy,
            de,
            rep.wall_seconds,
            rep.converged(),
        );
    }
    // Surface Evolver on the (2,0) shell from the same start: energy error after k conjugate-gradient
    // steps (`U`, then `g k`), against bubbly's minimum.
    if Command::new("evolver-nox-d").arg("-h").output().is_ok() {
        let dir = std::env::temp_dir().join(format!("bubbly_bench_{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp dir");
        let mut s = caspar_klug(2, 0, gamma, gamma).expect("CK shell");
        let mut start = s.clone();
        minimise(
            &mut start,
            &SolverOptions {
                max_iter: 0,
                ..SolverOptions::vm()
            },
        )
        .expect("restore");
        let rep = minimise(
            &mut s,
            &SolverOptions {
                tol: 1e-11,
                ..SolverOptions::vm()
            },
        )
        .expect("minimise");
        push(
            &mut rows,
            "bubbly",
            "2_0",
            s.n_cells(),
            1e-11,
            rep.iterations,
            rep.grad_norm,
            rep.energy,
            0.0,
            rep.wall_seconds,
            rep.converged(),
        );
        let fe = dir.join("start.fe");
        write_fe(fe.to_str().unwrap(), &start, true).expect("write .fe");
        for steps in env_list("BUBBLY_BENCH_EVOLVER_STEPS", "5,15,30") {
            let cmd = dir.join("run.cmd");
            std::fs::write(&cmd, format!("hessian_normal off\nU\ng {steps}\nprintf \"BUBBLY_E %.17g\\n\", total_energy\nq\nq\n")).expect("cmd");
            let t0 = Instant::now();
            let out = Command::new("evolver-nox-d")
                .arg("-x")
                .arg("-f")
                .arg(&cmd)
                .arg(&fe)
                .stdin(std::process::Stdio::null())
                .output()
                .expect("evolver");
            let secs = t0.elapsed().as_secs_f64();
            let text = String::from_utf8_lossy(&out.stdout);
            let e: f64 = text
                .lines()
                .filter_map(|l| l.strip_prefix("BUBBLY_E "))
                .filter_map(|v| v.trim().parse().ok())
                .next()
                .unwrap_or(f64::NAN);
            let de = (e - rep.energy) / rep.energy;
            push(
                &mut rows,
                "evolver",
                "2_0",
                s.n_cells(),
                f64::NAN,
                steps as usize,
                f64::NAN,
                e,
                de,
                secs,
                de.abs() < 1e-8,
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    } else {
        println!("evolver-nox-d not on PATH: Surface Evolver timings skipped");
    }
    let mut f = std::fs::File::create("data/bench_shell.csv").expect("data/bench_shell.csv");
    for r in &rows {
        writeln!(f, "{r}").expect("write");
    }
    println!("wrote data/bench_shell.csv");
}
