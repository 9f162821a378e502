//! Continuum benchmark (`cargo bench --bench continuum`): time per landscape point, per 201×201
//! landscape (one core and all cores), per critical tension, and speed against error for the cap
//! root and the critical-tension bisection. Writes `data/bench_continuum.csv` and
//! `data/bench_speed_error.csv` (columns solver,tolerance,time_us,error), and prints the table.

use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::continuum::solve;
use std::hint::black_box;
use std::time::Instant;

/// Median wall time of `reps` runs of `f`, in seconds.
fn time<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    let mut ts: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            black_box(f());
            t.elapsed().as_secs_f64()
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    ts[reps / 2]
}

fn scene(kind: SceneKind, n: u32, gamma: f64) -> SceneSpec {
    let mut s = SceneSpec::new(kind, n, gamma).unwrap();
    if matches!(kind, SceneKind::Screened | SceneKind::Line) {
        s.rbg_over_h = Some(5.0);
    }
    s
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let reps = if quick { 1 } else { 5 };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut rows: Vec<(String, f64, String)> = Vec::new();

    for (name, kind) in [
        ("core", SceneKind::Core),
        ("tip", SceneKind::Tip),
        ("screened", SceneKind::Screened),
    ] {
        let sc = Scene::new(scene(kind, 5, 0.9)).unwrap();
        let t1 = one.install(|| time(reps, || solve::landscape(&sc, 201, 201).unwrap()));
        let tn = time(reps, || solve::landscape(&sc, 201, 201).unwrap());
        rows.push((
            format!("{name} landscape 201x201, 1 thread"),
            t1,
            "s".into(),
        ));
        rows.push((
            format!(
                "{name} landscape 201x201, {} threads",
                rayon::current_num_threads()
            ),
            tn,
            "s".into(),
        ));
        rows.push((
            format!("{name} landscape point, 1 thread"),
            t1 / (201.0 * 201.0) * 1e6,
            "us".into(),
        ));
    }
    let crit = scene(SceneKind::Screened, 5, 0.9);
    let tc = time(reps.max(3), || {
        solve::critical_defect_tension(&crit, 1e-6).unwrap()
    });
    rows.push((
        "critical tension (n=5, Γ=0.9, R_bg/h=5, tol 1e-6)".into(),
        tc * 1e3,
        "ms".into(),
    ));
    let tip = Scene::new(scene(SceneKind::TipVm, 5, 0.9)).unwrap();
    let tv = time(reps.max(3), || solve::vm_reference(&tip).unwrap());
    rows.push(("tip-vm reference (Γ=0.9)".into(), tv * 1e3, "ms".into()));

    // Speed against error, measured by the library (shared with the speed_vs_error figure).
    let se: Vec<(String, f64, f64, f64)> = bubbly::continuum::accuracy::speed_vs_error(reps.max(3))
        .unwrap()
        .into_iter()
        .map(|r| (r.solver, r.tolerance, r.time_us, r.error))
        .collect();

    println!("{:<55} {:>12} unit", "benchmark", "value");
    for (k, v, u) in &rows {
        println!("{k:<55} {v:>12.4} {u}");
    }
    println!(
        "\n{:<32} {:>9} {:>12} {:>10}",
        "solver", "tolerance", "time_us", "rel_error"
    );
    for (s, tol, t, e) in &se {
        println!("{s:<32} {tol:>9.0e} {t:>12.3} {e:>10.2e}");
    }
    std::fs::create_dir_all("data").unwrap();
    let mut w = csv::Writer::from_path("data/.bench_continuum.csv.tmp").unwrap();
    w.write_record(["benchmark", "value", "unit"]).unwrap();
    for (k, v, u) in &rows {
        w.write_record([k.clone(), v.to_string(), u.clone()])
            .unwrap();
    }
    w.flush().unwrap();
    std::fs::rename("data/.bench_continuum.csv.tmp", "data/bench_continuum.csv").unwrap();
    let mut w = csv::Writer::from_path("data/.bench_speed_error.csv.tmp").unwrap();
    w.write_record(["solver", "tolerance", "time_us", "error"])
        .unwrap();
    for (s, tol, t, e) in &se {
        w.write_record([s.clone(), tol.to_string(), t.to_string(), e.to_string()])
            .unwrap();
    }
    w.flush().unwrap();
    std::fs::rename(
        "data/.bench_speed_error.csv.tmp",
        "data/bench_speed_error.csv",
    )
    .unwrap();
}
