//! BVM benchmark (`cargo bench --bench bvm [-- --max-level L] [--gamma G] [--ck T1,T2]`): bubbly's
//! and Surface Evolver's wall time on the same shell and refinement level, from the same start
//! (bubbly's previous-level minimum, refined, written as .fe). bubbly minimises to a projected
//! gradient of 1e-7 and its time is when its energy first came within 1e-6 (relative) of that
//! minimum (the full time is in the CSV too); Evolver runs blocks of 50 conjugate-gradient steps (`U`, `g 50`) and its time
//! is the elapsed time (its own `clock`) when its energy first comes within 1e-6 (relative) of
//! bubbly's minimum. Writes `data/bench_bvm.csv` and prints the table. Default: (2,0), Γ = 0.6,
//! levels 0–1 (level 2 takes minutes in each program on this machine).

use bubbly::bvm::BvmMesh;
use bubbly::bvm::io::write_fe;
use bubbly::bvm::minimise::{MinimiseOptions, minimise};
use bubbly::shell::{MinimiseOptions as VmOptions, caspar_klug, minimise as vm_minimise};
use std::process::Command;
use std::time::Instant;

fn arg(name: &str) -> Option<String> {
    let a: Vec<String> = std::env::args().collect();
    a.iter()
        .position(|x| x == name)
        .and_then(|i| a.get(i + 1).cloned())
}

/// Evolver from the file: (seconds to reach within `rtol` of `target`, energy then, CG steps then,
/// final energy, total seconds).
fn evolver(
    fe: &std::path::Path,
    target: f64,
    rtol: f64,
    blocks: usize,
) -> Option<(Option<(f64, f64, usize)>, f64, f64)> {
    let cmd = fe.with_extension("cmd");
    let script = format!(
        "printf \"BUBBLY_T0 %.6f\\n\", clock\nU\nfor (inx := 1; inx <= {blocks}; inx += 1) {{ g 50; printf \"BUBBLY_T %.6f %.17g\\n\", clock, total_energy; if abs(total_energy - {target:.17e}) <= {rtol:e} * {target:.17e} then break }}\nq\nq\n"
    );
    std::fs::write(&cmd, script).ok()?;
    let t = Instant::now();
    let out = Command::new("evolver-nox-d")
        .arg("-x")
        .arg("-f")
        .arg(&cmd)
        .arg(fe)
        .stdin(std::process::Stdio::null())
        .output()
        .ok()?;
    let total = t.elapsed().as_secs_f64();
    let text = String::from_utf8_lossy(&out.stdout);
    let mut hit = None;
    let mut last = f64::NAN;
    let mut block = 0;
    let mut t0 = None;
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        // Evolver's clock counts from its start, which includes reading the file: subtract it.
        if f.first() == Some(&"BUBBLY_T0") && f.len() == 2 {
            t0 = f[1].parse().ok();
        }
        if f.first() == Some(&"BUBBLY_T") && f.len() == 3 {
            block += 1;
            let (c, e): (f64, f64) = (f[1].parse().ok()?, f[2].parse().ok()?);
            let c0 = t0.unwrap_or(0.0);
            last = e;
            if hit.is_none() && ((e - target) / target).abs() <= rtol {
                hit = Some((c - c0, e, 50 * block));
            }
        }
    }
    Some((hit, last, total))
}

fn main() {
    let max_level: usize = arg("--max-level").and_then(|s| s.parse().ok()).unwrap_or(1);
    let gamma: f64 = arg("--gamma").and_then(|s| s.parse().ok()).unwrap_or(0.6);
    let ck = arg("--ck").unwrap_or("2,0".into());
    let (t1, t2) = {
        let p: Vec<u32> = ck
            .split(',')
            .filter_map(|s| s.trim().parse().ok())
            .collect();
        (p[0], p[1])
    };
    let have_evolver = Command::new("evolver-nox-d")
        .arg("-h")
        .stdin(std::process::Stdio::null())
        .output()
        .is_ok();
    if !have_evolver {
        println!("evolver-nox-d not on PATH: bubbly times only");
    }
    let dir = tempfile::tempdir().unwrap();
    let mut s = caspar_klug(t1, t2, gamma, gamma).unwrap();
    vm_minimise(&mut s, &VmOptions::default()).unwrap();
    let mut m = BvmMesh::from_shell(&s).unwrap();
    let mut rows = Vec::new();
    println!(
        "{:>6} {:>5} {:>8} {:>10} {:>18} {:>8} {:>12} {:>18} {:>8} {:>9}",
        "shell",
        "level",
        "vertices",
        "bubbly_s",
        "bubbly_E",
        "iters",
        "evolver_s",
        "evolver_E",
        "steps",
        "speedup"
    );
    for level in 0..=max_level {
        if level > 0 {
            m.refine();
        }
        let fe = dir.path().join(format!("l{level}.fe"));
        write_fe(fe.to_str().unwrap(), &m).unwrap();
        let t = Instant::now();
        let rep = minimise(
            &mut m,
            &MinimiseOptions {
                tol: 1e-7,
                trace: true,
                ..Default::default()
            },
        )
        .unwrap();
        let tb_full = t.elapsed().as_secs_f64();
        // Time to the same accuracy as Evolver's: within 1e-6 of the final energy.
        let tb = rep.time_to(rep.energy, 1e-6).unwrap_or(tb_full);
        let (te, ee, steps) = if have_evolver {
            match evolver(&fe, rep.energy, 1e-6, 80 + 80 * level) {
                Some((Some((te, ee, st)), _, _)) => (te, ee, st),
                Some((None, last, total)) => {
                    println!(
                        "level {level}: Evolver did not reach 1e-6 of bubbly (last E {last:.12}, {total:.1}s)"
                    );
                    (f64::NAN, last, 0)
                }
                None => (f64::NAN, f64::NAN, 0),
            }
        } else {
            (f64::NAN, f64::NAN, 0)
        };
        println!(
            "{:>6} {:>5} {:>8} {:>10.3} {:>18.12} {:>8} {:>12.3} {:>18.12} {:>8} {:>9.1}",
            ck,
            level,
            rep.n_vertices,
            tb,
            rep.energy,
            rep.iterations,
            te,
            ee,
            steps,
            te / tb
        );
        rows.push(format!(
            "{t1},{t2},{gamma},{level},{},{tb:.6},{tb_full:.6},{:.15e},{},{},{te:.6},{ee:.15e},{steps},{:.3}",
            rep.n_vertices,
            rep.energy,
            rep.iterations,
            rep.converged,
            te / tb
        ));
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/bench_bvm.csv");
    let mut out = String::from(
        "t1,t2,gamma,level,n_vertices,bubbly_seconds_to_1e-6,bubbly_seconds_to_tol,bubbly_energy,bubbly_iterations,bubbly_converged,evolver_seconds_to_1e-6,evolver_energy,evolver_cg_steps,speedup\n",
    );
    for r in rows {
        out.push_str(&r);
        out.push('\n');
    }
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, out).unwrap();
    println!("wrote {}", path.display());
}
