//! Refine a stored BVM mesh (JSON, e.g. from `BVM_COLLAPSE_DUMP` of bvm_collapse_400) and minimise
//! each further level, by Newton (`free`) or the regularised scheme (`reg`). Usage:
//! `cargo run --release --example bvm_level_up -- mesh.json levels free|reg|regc seconds [max_rounds]`
//! (`regc`: regularised with collapse handling).
use bubbly::bvm::BvmMesh;
use bubbly::bvm::collapse::{CollapseOptions, min_relative_facet_area};
use bubbly::bvm::minimise::{Method, MinimiseOptions, minimise};
use bubbly::bvm::regularise::{RegulariseOptions, minimise_regularised};
use std::time::Instant;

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
                    collapses: (a[3] == "regc").then(CollapseOptions::default),
                    max_rounds: a.get(5).and_then(|s| s.parse().ok()).unwrap_or(200),
                    ..Default::default()
                },
            )
            .unwrap();
            println!(
                "collapse rounds {} edges {} faces {} folds {}",
                r.collapse_rounds, r.edges_contracted, r.faces_contracted, r.folds_resolved
            );
            largest_moves(&m);
            if std::env::var("BVM_DEBUG_CYCLE").is_ok() {
                let x0 = m.x.clone();
                bubbly::bvm::regularise::average_tangentially(&mut m, 20);
                let x1 = m.x.clone();
                let r2 = minimise(
                    &mut m,
                    &MinimiseOptions {
                        motion: bubbly::bvm::minimise::Motion::NormalJunctions,
                        max_iter: 8,
                        ..Default::default()
                    },
                )
                .unwrap();
                let d = |a: &[f64], b: &[f64], v: usize| {
                    (0..3)
                        .map(|k| (a[3 * v + k] - b[3 * v + k]).powi(2))
                        .sum::<f64>()
                        .sqrt()
                };
                let mut worst: Vec<(f64, usize)> =
                    (0..m.n_vertices()).map(|v| (d(&x0, &x1, v), v)).collect();
                worst.sort_by(|a, b| b.0.total_cmp(&a.0));
                for &(dd, v) in worst.iter().take(4) {
                    println!(
                        "  v {v}: averaging moved {dd:.2e}, newton moved {:.2e}, net {:.2e}, corner {}",
                        d(&x1, &m.x, v),
                        d(&x0, &m.x, v),
                        v < m.n_corners
                    );
                }
                let mut worstn: Vec<(f64, usize)> =
                    (0..m.n_vertices()).map(|v| (d(&x1, &m.x, v), v)).collect();
                worstn.sort_by(|a, b| b.0.total_cmp(&a.0));
                for &(dd, v) in worstn.iter().take(4) {
                    println!(
                        "  v {v}: newton moved {dd:.2e}, corner {} interior {:?}",
                        v < m.n_corners,
                        m.interior_of[v]
                    );
                }
                println!(
                    "  E after {:.13} |p| {:.2e}; non-rigid move of the round {:.2e}",
                    r2.energy,
                    r2.grad_norm,
                    bubbly::bvm::regularise::non_rigid_move(&x0, &m.x)
                );
            }
            println!(
                "level {} reg: {} E {:.10} |p| {:.2e} rounds {} {:.2} s min facet {:.2e}",
                m.level,
                r.message,
                r.last.energy,
                r.last.grad_norm,
                r.rounds.len(),
                t.elapsed().as_secs_f64(),
                min_relative_facet_area(&m)
            );
        } else {
            let r = minimise(
                &mut m,
                &MinimiseOptions {
                    max_seconds: Some(secs),
                    method: Method::Newton,
                    verbose_every: 10,
                    ..Default::default()
                },
            )
            .unwrap();
            println!(
                "level {} free: {} E {:.10} |p| {:.2e} it {} {:.2} s min facet {:.2e}",
                m.level,
                r.message,
                r.energy,
                r.grad_norm,
                r.iterations,
                t.elapsed().as_secs_f64(),
                min_relative_facet_area(&m)
            );
        }
    }
}

/// Debug: the vertices that one averaging sweep moves most, with their kind.
#[allow(dead_code)]
pub fn largest_moves(m: &BvmMesh) {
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
