//! Scutoid splits on a saved mesh: which are due, what one round of them does to the energy and
//! the volumes, and whether every body stays closed.
//! Usage: `cargo run --release --example bvm_scutoid_probe -- FILE.json`.
use bubbly::bvm::BvmMesh;
use bubbly::bvm::energy::{energy, max_volume_error};
use bubbly::bvm::scutoid::{ScutoidOptions, Scutoids};
use std::collections::HashMap;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let text = std::fs::read_to_string(&a[1]).expect("read");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let mut m: BvmMesh = serde_json::from_value(v.get("mesh").cloned().unwrap_or(v)).expect("mesh");
    println!("loose boundary edges: {:?}", loose_boundary(&m));
    let mut r = m.clone();
    r.refine();
    println!("after refine: {:?}", loose_boundary(&r).len());
    let mut s = Scutoids::new(ScutoidOptions::default());
    let t = std::time::Instant::now();
    let due = s.survey(&m);
    println!(
        "level {} open edges {} survey {:.2} s: {} due",
        m.level,
        m.open_body_edges(),
        t.elapsed().as_secs_f64(),
        due.len()
    );
    for d in due.iter().take(20) {
        println!("  {:?}", d);
    }
    let (e0, v0) = (energy(&m, &m.x), max_volume_error(&m, &m.x));
    let n = s.split(&mut m).expect("split");
    let (e1, v1) = (energy(&m, &m.x), max_volume_error(&m, &m.x));
    println!(
        "made {n}: E {e0:.10} -> {e1:.10} (dE {:.3e}), max|dV| {v0:.2e} -> {v1:.2e}, open edges {}",
        e1 - e0,
        m.open_body_edges()
    );
    if let Some(out) = a.get(2) {
        std::fs::write(out, serde_json::to_string(&m).unwrap()).unwrap();
    }
}

/// Polygon boundary edges (in one facet of their polygon) that are not junctions.
pub fn loose_boundary(m: &BvmMesh) -> Vec<(usize, [usize; 2])> {
    let j: std::collections::HashSet<[usize; 2]> = m.junctions.iter().map(|&(e, _)| e).collect();
    let mut count: HashMap<(usize, [usize; 2]), usize> = HashMap::new();
    for f in &m.facets {
        for r in 0..3 {
            let (a, b) = (f.v[r], f.v[(r + 1) % 3]);
            *count.entry((f.poly, [a.min(b), a.max(b)])).or_default() += 1;
        }
    }
    count
        .into_iter()
        .filter(|&(k, c)| c == 1 && !j.contains(&k.1))
        .map(|(k, _)| k)
        .collect()
}
