//! Where a BVM mesh's projected gradient sits: load a mesh (a `--checkpoint` file's `mesh`, or a
//! bare BvmMesh JSON), take one step of a free minimisation (the projected gradient after it),
//! list what a collapse check finds there and whether each repair can be made, then the vertices
//! with the largest |p| with their kind (cells around, junction degree), the shortest junction
//! edge and the worst triangle at them.
//! Usage: `cargo run --release --example bvm_where_p -- FILE.json [N] [normal]`.
use bubbly::bvm::BvmMesh;
use bubbly::bvm::minimise::{Motion, Reuse, minimise_with};
use bubbly::bvm::remesh::quality;
use bubbly::constrained::{Control, SolverOptions};
use bubbly::geom::{at, norm, sub};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let text = std::fs::read_to_string(&a[1]).expect("read");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let m: BvmMesh = serde_json::from_value(v.get("mesh").cloned().unwrap_or(v)).expect("mesh");
    let n: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let motion = if a.get(3).map(String::as_str) == Some("normal") {
        Motion::NormalJunctions
    } else {
        Motion::Free
    };
    let mut p0: Option<Vec<f64>> = None;
    let opts = SolverOptions {
        max_iter: 1,
        ..SolverOptions::bvm()
    };
    let mut obs = |pr: &bubbly::constrained::Progress<'_>| {
        if p0.is_none() {
            p0 = Some(pr.state.p.clone());
        }
        Control::Continue
    };
    let r = minimise_with(
        &mut m.clone(),
        &opts,
        motion,
        &mut obs,
        &mut Reuse::default(),
        None,
    )
    .expect("minimise");
    let p = p0.expect("a step");
    println!(
        "level {} |p| after one step {:.3e}",
        m.level, r.solve.grad_norm
    );
    report_collapses(&m);
    let jn = m.junction_neighbours();
    let nv = m.n_vertices();
    let mut cells = vec![std::collections::BTreeSet::new(); nv];
    let mut worst = vec![1.0f64; nv];
    for f in &m.facets {
        let q = quality(m.pos(f.v[0]), m.pos(f.v[1]), m.pos(f.v[2]));
        for &u in &f.v {
            cells[u].extend(m.polygons[f.poly].cells.iter().flatten().copied());
            worst[u] = worst[u].min(q);
        }
    }
    let mut order: Vec<(f64, usize)> = (0..nv)
        .map(|u| ((0..3).map(|k| p[3 * u + k].powi(2)).sum::<f64>().sqrt(), u))
        .collect();
    order.sort_by(|x, y| y.0.total_cmp(&x.0));
    let total: f64 = order.iter().map(|x| x.0 * x.0).sum::<f64>();
    let mut acc = 0.0;
    for &(pv, u) in order.iter().take(n) {
        acc += pv * pv;
        let shortest = jn[u]
            .iter()
            .map(|&w| norm(sub(at(&m.x, u), at(&m.x, w))))
            .fold(f64::INFINITY, f64::min);
        println!(
            "|p| {pv:.3e} (cum {:.0}%) v {u} {} cells {:?} jdeg {} shortest junction {shortest:.2e} worst q {:.2e}",
            100.0 * acc / total,
            match m.interior_of[u] {
                Some(pi) => format!("interior of {:?}", m.polygons[pi].kind),
                None => "junction".into(),
            },
            cells[u],
            jn[u].len(),
            worst[u]
        );
    }
}

/// The collapses a check would find at the mesh's positions, and whether each contracts alone.
fn report_collapses(m: &BvmMesh) {
    use bubbly::bvm::collapse::{CollapseOptions, contract, find_collapses, find_folds};
    let copts = CollapseOptions::default();
    let (groups, ne, nf) = find_collapses(m, &m.x, None, &copts);
    println!("collapsed (no pull test): {ne} junction edges, {nf} polygons");
    for g in groups.iter().take(12) {
        let r = contract(&mut m.clone(), std::slice::from_ref(g));
        println!(
            "  group {g:?}: {}",
            r.map_or_else(|e| e.to_string(), |_| "contracts".into())
        );
    }
    let folds = find_folds(m, &m.x, None, &copts);
    println!("folds: {}", folds.len());
    for &(v, e) in folds.iter().take(12) {
        let r = bubbly::bvm::collapse::resolve_fold(&mut m.clone(), v, e);
        println!(
            "  fold {v} on {e:?}: {}",
            r.map_or_else(|e| e.to_string(), |_| "resolves".into())
        );
    }
}
