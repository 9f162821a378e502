//! Which small random shells have a basal vertex where four cells meet at their fixed-topology
//! minimum (a case for the scutoid tests). Usage: `... -- N SEEDS`.
use bubbly::bvm::BvmMesh;
use bubbly::bvm::collapse::{CollapseOptions, minimise_with_collapses};
use bubbly::bvm::minimise::Method;
use bubbly::bvm::scutoid::multicellular_vertices;
use bubbly::constrained::SolverOptions;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a[1].parse().unwrap();
    let seeds: u64 = a[2].parse().unwrap();
    for seed in 1..=seeds {
        let mut shell = bubbly::shell::random_shell(n, seed, 0.9, 0.9).unwrap();
        bubbly::shell::t1::minimise_with_t1(&mut shell, &SolverOptions::vm(), 0.05, 50).unwrap();
        let mut m = BvmMesh::from_shell(&shell).unwrap();
        let o = SolverOptions {
            method: Method::Newton,
            max_iter: 20000,
            ..Default::default()
        };
        let r = minimise_with_collapses(&mut m, &o, &CollapseOptions::default()).unwrap();
        let mv = multicellular_vertices(&m);
        println!(
            "seed {seed}: converged {} vertices {:?}",
            r.report.converged(),
            mv.iter()
                .map(|(v, s, c)| (*v, *s, c.len()))
                .collect::<Vec<_>>()
        );
    }
}
