//! Diagnostic (not a test): the 400-cell shell's level 0 at fixed topology, no contractions,
//! N iterations; prints the lateral faces with the shortest apical or basal edge.
use bubbly::bvm::BvmMesh;
use bubbly::bvm::minimise::minimise;
use bubbly::constrained::SolverOptions;

fn main() {
    let arg = |i: usize, d: f64| {
        std::env::args()
            .nth(i)
            .and_then(|s| s.parse().ok())
            .unwrap_or(d)
    };
    let (n, seed, iters, gamma) = (
        arg(1, 400.0) as usize,
        arg(2, 1.0) as u64,
        arg(3, 300.0) as usize,
        arg(4, 0.9),
    );
    let mut s = bubbly::shell::random_shell(n, seed, gamma, gamma).unwrap();
    let (vr, flips) =
        bubbly::shell::t1::minimise_with_t1(&mut s, &SolverOptions::vm(), 0.05, 100).unwrap();
    println!("VM E {} flips {flips}", vr.energy);
    let mut m = BvmMesh::from_shell(&s).unwrap();
    let r = minimise(
        &mut m,
        &SolverOptions {
            max_iter: iters,
            ..SolverOptions::bvm()
        },
    )
    .unwrap();
    println!(
        "level 0 E {} |p| {:.3e} it {}",
        r.solve.energy, r.solve.grad_norm, r.solve.iterations
    );
    let sh = bubbly::bvm::t1::to_shell(&m).unwrap();
    let d = |a: usize, b: usize| {
        let p = sh.pos(a);
        let q = sh.pos(b);
        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
    };
    let mut rows: Vec<(f64, f64, f64, f64, [usize; 2])> = sh
        .laterals
        .iter()
        .map(|l| {
            let (j, k) = (l.corners[0], l.corners[1]);
            let la = d(sh.apical(j), sh.apical(k));
            let lb = d(sh.basal(j), sh.basal(k));
            (la.min(lb), la, lb, 0.5 * (la + lb), l.cells)
        })
        .collect();
    let mean: f64 = rows.iter().map(|r| r.1 + r.2).sum::<f64>() / (2 * rows.len()) as f64;
    println!("mean edge {mean:.4}");
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    for r in rows.iter().take(60) {
        println!(
            "min {:.4} apical {:.4} basal {:.4} width {:.4} cells {:?}",
            r.0, r.1, r.2, r.3, r.4
        );
    }
}
