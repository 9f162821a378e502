//! The 400-cell random shell at Γ = 0.9 in the BVM with collapse handling: VM relaxed with T1s,
//! level 0 minimised by Newton with contractions of vanishing junction edges and faces, then (if
//! it converged) refined to level 1 and minimised again. Usage:
//! `cargo run --release --example bvm_collapse_400 -- [n_cells] [seed] [seconds] [pull_rtol] [level-1 seconds] [gamma]`.
use bubbly::bvm::BvmMesh;
use bubbly::bvm::collapse::{CollapseOptions, min_relative_facet_area, minimise_with_collapses};
use bubbly::bvm::energy::max_volume_error;
use bubbly::bvm::minimise::Method;
use bubbly::constrained::SolverOptions;

fn main() {
    let arg = |i: usize, d: f64| {
        std::env::args()
            .nth(i)
            .and_then(|s| s.parse().ok())
            .unwrap_or(d)
    };
    let (n, seed, secs, rtol) = (
        arg(1, 400.0) as usize,
        arg(2, 1.0) as u64,
        arg(3, 60.0),
        arg(4, 1e-3),
    );
    let gamma = arg(6, 0.9);
    let mut s = bubbly::shell::random_shell(n, seed, gamma, gamma).unwrap();
    let (vr, flips) =
        bubbly::shell::t1::minimise_with_t1(&mut s, &SolverOptions::vm(), 0.05, 50).unwrap();
    println!(
        "VM converged {} E {} T1 flips {flips}",
        vr.converged(),
        vr.energy
    );
    let mut m = BvmMesh::from_shell(&s).unwrap();
    let opts = SolverOptions {
        max_seconds: Some(secs),
        method: Method::Newton,
        ..Default::default()
    };
    let copts = CollapseOptions {
        pull_rtol: rtol,
        ..Default::default()
    };
    for level in 0..2 {
        let mut opts = opts.clone();
        if level == 1 {
            m.refine();
            opts.max_seconds = Some(arg(5, secs));
        }
        let r = minimise_with_collapses(&mut m, &opts, &copts).unwrap();
        let vmax = max_volume_error(&m, &m.x);
        println!(
            "level {level}: converged {} ({}) E {:.10} |p| {:.3e} max|V-V0| {vmax:.1e} \
             rounds {} edges {} faces {} folds {} vertices removed {} polygons removed {} iterations {} \
             time {:.1} s; min facet area/mean {:.2e}",
            r.report.converged(),
            r.report.termination,
            r.report.energy,
            r.report.grad_norm,
            r.rounds,
            r.edges_contracted,
            r.faces_contracted,
            r.folds_split,
            r.vertices_removed,
            r.polygons_removed,
            r.iterations,
            r.wall_seconds,
            min_relative_facet_area(&m)
        );
        smallest_facets(&m, 6);
        if let Ok(path) = std::env::var("BVM_COLLAPSE_DUMP") {
            std::fs::write(
                format!("{path}.{level}"),
                serde_json::to_string(&m).unwrap(),
            )
            .unwrap();
        }
        if !r.report.converged() {
            break;
        }
    }
}

/// The `k` smallest facets: polygon, kind, corners, the facet's edge lengths and the polygon's
/// area, relative to the means.
fn smallest_facets(m: &BvmMesh, k: usize) {
    use bubbly::geom::tri_area_grad;
    let area = |f: &bubbly::bvm::mesh::Facet| tri_area_grad(f.v.map(|v| m.pos(v))).0;
    let areas: Vec<f64> = m.facets.iter().map(area).collect();
    let mean = areas.iter().sum::<f64>() / areas.len() as f64;
    let mut pa = vec![0.0; m.polygons.len()];
    for (f, a) in m.facets.iter().zip(&areas) {
        pa[f.poly] += a;
    }
    let pmean = pa.iter().sum::<f64>() / pa.len() as f64;
    let len = |a: usize, b: usize| {
        let (p, q) = (m.pos(a), m.pos(b));
        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
    };
    let jmean = m
        .junctions
        .iter()
        .map(|&([a, b], _)| len(a, b))
        .sum::<f64>()
        / m.junctions.len() as f64;
    let mut idx: Vec<usize> = (0..areas.len()).collect();
    idx.sort_by(|a, b| areas[*a].total_cmp(&areas[*b]));
    for &i in idx.iter().take(k) {
        let f = m.facets[i];
        let p = &m.polygons[f.poly];
        let [a, b, c] = f.v;
        println!(
            "  facet {i} area/mean {:.2e} poly {} {:?} corners {} poly area/mean {:.2e} edges/mean {:.2e} {:.2e} {:.2e} interior {:?}",
            areas[i] / mean,
            f.poly,
            p.kind,
            p.corners.len(),
            pa[f.poly] / pmean,
            len(a, b) / jmean,
            len(b, c) / jmean,
            len(c, a) / jmean,
            f.v.map(|v| m.interior_of[v].is_some())
        );
    }
}
