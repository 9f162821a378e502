//! A random shell at level 0 under fixed topology with contractions, then with scutoid splits:
//! energies, rounds, splits. Usage: `cargo run --release --example bvm_scutoid_run -- N SEED GAMMA`
//! (`LOUD=1`: every change; `DUMP=F`: the final mesh as JSON; `ZIP=1`: faces that collapse to a
//! line zipped, `CollapseOptions::zip_lines`).
use bubbly::bvm::BvmMesh;
use bubbly::bvm::collapse::{CollapseOptions, Collapses, minimise_changing};
use bubbly::bvm::energy::max_volume_error;
use bubbly::bvm::minimise::Method;
use bubbly::bvm::scutoid::{ScutoidOptions, Scutoids, WithScutoids, neighbour_pairs};
use bubbly::constrained::SolverOptions;

/// WithScutoids, printing what each change did.
struct Loud(WithScutoids<Collapses>, usize);

impl bubbly::constrained::topology::Change<BvmMesh, bubbly::bvm::BvmError> for Loud {
    fn due(&mut self, m: &BvmMesh, pr: &bubbly::constrained::Progress<'_>) -> bool {
        self.1 = pr.iteration;
        self.0.due(m, pr)
    }
    fn apply(
        &mut self,
        m: &mut BvmMesh,
        p: Option<&[f64]>,
    ) -> Result<usize, bubbly::bvm::BvmError> {
        let before = (
            self.0.inner.edges,
            self.0.inner.faces,
            self.0.inner.folds,
            self.0.scutoids.made.len(),
            self.0.scutoids.lost.clone(),
        );
        let n = self.0.apply(m, p)?;
        let s = &self.0.scutoids;
        let new_lost: Vec<_> = s.lost.difference(&before.4).collect();
        let new_splits: Vec<_> = s.made[before.3..]
            .iter()
            .map(|x| (x.side, x.cells, x.valence, (x.slope * 1e3).round() / 1e3))
            .collect();
        if std::env::var("LOUD").is_ok() {
            println!(
                "  it {:5} E {:.8}: edges +{} faces +{} folds +{} splits {:?} lost {:?}",
                self.1,
                bubbly::bvm::energy::energy(m, &m.x),
                self.0.inner.edges - before.0,
                self.0.inner.faces - before.1,
                self.0.inner.folds - before.2,
                new_splits,
                new_lost
            );
        }
        Ok(n)
    }
    fn learned(&mut self) -> bool {
        self.0.learned()
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(40);
    let seed: u64 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let g: f64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.9);
    let mut shell = bubbly::shell::random_shell(n, seed, g, g).unwrap();
    bubbly::shell::t1::minimise_with_t1(&mut shell, &SolverOptions::vm(), 0.05, 50).unwrap();
    let m0 = BvmMesh::from_shell(&shell).unwrap();
    let opts = SolverOptions {
        method: Method::Newton,
        max_iter: 20000,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let mut m = m0.clone();
    let mut c = Collapses::new(CollapseOptions::default());
    let out = minimise_changing(&mut m, &opts, &mut c, 2000).unwrap();
    println!(
        "fixed:   E {:.10} |p| {:.2e} conv {} rounds {} edges {} folds {} dV {:.1e} {:.1} s",
        out.report.energy,
        out.report.grad_norm,
        out.report.converged(),
        out.rounds,
        c.edges,
        c.folds,
        max_volume_error(&m, &m.x),
        t.elapsed().as_secs_f64()
    );
    let t = std::time::Instant::now();
    let mut m = m0.clone();
    let mut loud = Loud(
        WithScutoids {
            inner: Collapses::new(CollapseOptions {
                zip_lines: std::env::var("ZIP").is_ok(),
                ..Default::default()
            }),
            scutoids: Scutoids::new(ScutoidOptions::default()),
        },
        0,
    );
    let out = minimise_changing(&mut m, &opts, &mut loud, 2000).unwrap();
    println!("{}", out.report.termination);
    let w = loud.0;
    if let Ok(f) = std::env::var("DUMP") {
        std::fs::write(f, serde_json::to_string(&m).unwrap()).unwrap();
    }
    println!(
        "scutoid: E {:.10} |p| {:.2e} conv {} rounds {} edges {} folds {} splits {} dV {:.1e} {:.1} s",
        out.report.energy,
        out.report.grad_norm,
        out.report.converged(),
        out.rounds,
        w.inner.edges,
        w.inner.folds,
        w.scutoids.made.len(),
        max_volume_error(&m, &m.x),
        t.elapsed().as_secs_f64()
    );
    let kept = w
        .scutoids
        .made
        .iter()
        .filter(|s| {
            let p = neighbour_pairs(&m, s.side);
            p.contains(&(s.cells[0].min(s.cells[1]), s.cells[0].max(s.cells[1])))
        })
        .count();
    println!(
        "kept {kept} of {} splits; lost pairs {}",
        w.scutoids.made.len(),
        w.scutoids.lost.len()
    );
}
