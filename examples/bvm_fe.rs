//! Write a CK BVM shell's start meshes at levels 0..=L as Surface Evolver files and relax each
//! in bubbly (level L+1 starts from bubbly's level-L minimum, refined):
//! `cargo run --release --example bvm_fe -- DIR T1 T2 L [kappa] [tau] [lumen]`.
//! With PERTURB set, positions are perturbed before writing (for energy-evaluation checks).
use bubbly::bvm::BvmMesh;
use bubbly::bvm::io::write_fe;
use bubbly::bvm::minimise::minimise as bmin;
use bubbly::constrained::SolverOptions;
use bubbly::shell::{caspar_klug, minimise};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let arg = |i: usize, d: f64| a.get(i).map(|s| s.parse().unwrap()).unwrap_or(d);
    let dir = a.get(1).cloned().unwrap_or("/tmp".into());
    let (t1, t2, lmax) = (arg(2, 1.0) as u32, arg(3, 1.0) as u32, arg(4, 2.0) as usize);
    let (kappa, tau, lumen) = (arg(5, 0.0), arg(6, 0.0), arg(7, 0.0));
    let g: f64 = std::env::var("GAMMA")
        .map(|s| s.parse().unwrap())
        .unwrap_or(0.9);
    let mut s = caspar_klug(t1, t2, g, g).unwrap();
    minimise(&mut s, &SolverOptions::bvm()).unwrap();
    let mut m = BvmMesh::from_shell(&s).unwrap();
    if lumen > 0.0 {
        m.add_lumen(lumen).unwrap();
    }
    m.set_kappa(kappa).unwrap();
    m.set_line_tension(tau).unwrap();
    let perturb = std::env::var("PERTURB").is_ok();
    for l in 0..=lmax {
        if perturb {
            let mut rng = bubbly::shell::build::SplitMix64::new(l as u64 + 3);
            for v in m.x.iter_mut() {
                *v += 0.02 * (rng.uniform() - 0.5);
            }
        }
        write_fe(&format!("{dir}/l{l}.fe"), &m).unwrap();
        if perturb {
            let p = bubbly::bvm::energy::Evaluator::new(&m).energy(&m, &m.x, None);
            println!(
                "level {l}: parts {:.15e} {:.15e} {:.15e}",
                p.surface, p.line, p.bending
            );
        } else {
            let r = bmin(&mut m, &SolverOptions::bvm()).unwrap();
            println!(
                "level {l}: E = {:.15e} it {} |p| {:.2e} conv {} {:.2}s nv {}",
                r.energy,
                r.iterations,
                r.grad_norm,
                r.converged(),
                r.wall_seconds,
                r.n_vertices
            );
        }
        m.refine();
    }
}
