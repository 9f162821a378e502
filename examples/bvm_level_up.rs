//! Refine a stored BVM mesh (JSON, e.g. from `BVM_COLLAPSE_DUMP` of bvm_collapse_400) and minimise
//! each further level, by Newton (`free`) or the regularised scheme (`reg`), printing each level's
//! result and the vertices an averaging sweep would still move most. Usage:
//! `cargo run --release --example bvm_level_up -- mesh.json levels free|reg|regc seconds [max_rounds]`
//! (`regc`: regularised with collapse handling; `BVM_RTOL`, `BVM_PULL_RTOL`, `BVM_INNER_ITER`,
//! `BVM_REMESH=1` set its collapse thresholds, inner Newton steps per round and remeshing).
use bubbly::bvm::BvmMesh;
use bubbly::bvm::collapse::{CollapseOptions, min_relative_facet_area};
use bubbly::bvm::minimise::{Method, minimise};
use bubbly::bvm::regularise::{RegulariseOptions, minimise_regularised};
use bubbly::constrained::SolverOptions;
use std::time::Instant;

/// A numeric setting from the environment (the experiments' knobs), else `default`.
fn env(name: &str, default: f64) -> f64 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut m: BvmMesh = serde_json::from_str(&std::fs::read_to_string(&a[1]).unwrap()).unwrap();
    let levels: usize = a[2].parse().unwrap();
    let secs: f64 = a[4].parse().unwrap();
    for _ in 0..levels {
        m.refine();
        let t = Instant::now();
        if a[3] == "reg" || a[3] == "regc" {
            let r = minimise_regularised(
                &mut m,
                &RegulariseOptions {
                    max_seconds: Some(secs),
                    collapses: (a[3] == "regc").then(|| CollapseOptions {
                        rtol: env("BVM_RTOL", 1e-4),
                        pull_rtol: env("BVM_PULL_RTOL", 1e-3),
                        ..Default::default()
                    }),
                    max_rounds: a.get(5).and_then(|s| s.parse().ok()).unwrap_or(200),
                    remesh: std::env::var("BVM_REMESH")
                        .is_ok()
                        .then(bubbly::bvm::remesh::RemeshOptions::default),
                    inner: SolverOptions {
                        max_iter: env("BVM_INNER_ITER", 8.0) as usize,
                        ..RegulariseOptions::default().inner
                    },
                    ..Default::default()
                },
            )
            .unwrap();
            println!(
                "collapse rounds {} edges {} faces {} folds {}",
                r.collapse_rounds, r.edges_contracted, r.faces_contracted, r.folds_resolved
            );
            println!(
                "level {} reg: {} E {:.10} |p| {:.2e} rounds {} {:.2} s min facet {:.2e}",
                m.level,
                r.termination,
                r.last.energy,
                r.last.grad_norm,
                r.rounds.len(),
                t.elapsed().as_secs_f64(),
                min_relative_facet_area(&m)
            );
            largest_moves(&m);
            if std::env::var("BVM_ROUNDS").is_ok() {
                for (i, x) in r.rounds.iter().enumerate() {
                    println!(
                        "  round {i}: E {:.10} |p| {:.2e} it {} inner converged {} shape move {:.1e} {:.1} s",
                        x.energy,
                        x.grad_norm,
                        x.iterations,
                        x.inner_converged,
                        x.shape_move,
                        x.seconds
                    );
                }
            }
            if let Ok(path) = std::env::var("BVM_DUMP") {
                std::fs::write(&path, serde_json::to_string(&m).unwrap()).unwrap();
            }
        } else {
            let r = minimise(
                &mut m,
                &SolverOptions {
                    max_seconds: Some(secs),
                    method: Method::Newton,
                    ..Default::default()
                },
            )
            .unwrap();
            println!(
                "level {} free: {} E {:.10} |p| {:.2e} it {} {:.2} s min facet {:.2e}",
                m.level,
                r.termination,
                r.energy,
                r.grad_norm,
                r.iterations,
                t.elapsed().as_secs_f64(),
                min_relative_facet_area(&m)
            );
        }
    }
}

/// The vertices that one averaging sweep would move most from the final state, with their kind
/// (a diagnostic for rounds that do not settle; absolute moves, so a rigid drift shows too).
fn largest_moves(m: &BvmMesh) {
    let mut t = m.clone();
    bubbly::bvm::regularise::average_tangentially(&mut t, 1);
    let nb = m.junction_neighbours();
    let mut mv: Vec<(f64, usize)> = (0..m.n_vertices())
        .map(|v| {
            let d: f64 = (0..3)
                .map(|k| (t.x[3 * v + k] - m.x[3 * v + k]).powi(2))
                .sum();
            (d.sqrt(), v)
        })
        .collect();
    mv.sort_by(|a, b| b.0.total_cmp(&a.0));
    for &(d, v) in mv.iter().take(5) {
        let nf = m.facets.iter().filter(|f| f.v.contains(&v)).count();
        println!(
            "  move {d:.2e} vertex {v} corner {} interior {:?} junction nbrs {:?} facets {nf}",
            v < m.n_corners,
            m.interior_of[v],
            nb[v]
        );
    }
}
