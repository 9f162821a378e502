//! Diagnostic (not a test): refine a stored level-0 mesh and minimise level 1 with collapse
//! handling, logging every round (what was contracted, where, and each minimisation's end).
use bubbly::bvm::BvmMesh;
use bubbly::bvm::collapse::{CollapseOptions, Collapses, find_collapses, find_folds, minimise_changing};
use bubbly::bvm::mesh::FaceKind;
use bubbly::constrained::topology::Change;
use bubbly::constrained::{Progress, SolverOptions};
use bubbly::bvm::BvmError;

struct Log {
    inner: Collapses,
    round: usize,
    t: std::time::Instant,
}

impl Change<BvmMesh, BvmError> for Log {
    fn due(&mut self, m: &BvmMesh, pr: &Progress<'_>) -> bool {
        self.inner.due(m, pr)
    }
    fn apply(&mut self, m: &mut BvmMesh, p: Option<&[f64]>) -> bubbly::bvm::Result<usize> {
        let copts = &self.inner.opts;
        let e0 = bubbly::bvm::energy::energy(m, &m.x);
        let (groups, ne, nf) = find_collapses(m, &m.x, p, copts);
        let folds = find_folds(m, &m.x, p, copts);
        let jn = m.junction_neighbours();
        let desc: Vec<String> = groups
            .iter()
            .take(6)
            .map(|g| {
                let kinds: Vec<String> = g
                    .iter()
                    .map(|&v| {
                        if v < 2 * m.n_corners {
                            format!("C{}", if v < m.n_corners { "a" } else { "b" })
                        } else if let Some(pp) = m.interior_of[v] {
                            format!("I{:?}", m.polygons[pp].kind).chars().take(3).collect()
                        } else {
                            format!("J{}", jn[v].len())
                        }
                    })
                    .collect();
                format!("{:?}", kinds)
            })
            .collect();
        let n = self.inner.apply(m, p)?;
        let e1 = bubbly::bvm::energy::energy(m, &m.x);
        self.round += 1;
        println!(
            "round {} t {:.1}s: {} edges {} faces {} folds; dE {:.2e}; {}",
            self.round,
            self.t.elapsed().as_secs_f64(),
            ne,
            nf,
            folds.len(),
            e1 - e0,
            desc.join(" ")
        );
        Ok(n)
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut m: BvmMesh = serde_json::from_str(&std::fs::read_to_string(&a[1]).unwrap()).unwrap();
    let secs: f64 = a[2].parse().unwrap();
    m.refine();
    let _ = FaceKind::Apical;
    let opts = SolverOptions {
        tol: 1e-6,
        max_seconds: Some(secs),
        ..SolverOptions::bvm()
    };
    let mut ch = Log {
        inner: Collapses::new(CollapseOptions::default()),
        round: 0,
        t: std::time::Instant::now(),
    };
    let out = minimise_changing(&mut m, &opts, &mut ch, 200).unwrap();
    println!(
        "level 1: {} E {:.10} |p| {:.3e} rounds {} iterations {}",
        out.report.solve.termination, out.report.solve.energy, out.report.solve.grad_norm, out.rounds, out.iterations
    );
}
