//! Scratch diagnostic: where the projected gradient of a bending run concentrates.
use bubbly::bvm::energy::Evaluator;
use bubbly::pipeline::CellSet;
use bubbly::pipeline::{RunSpec, ShellSpec, Tangential, rebuild, run};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let t1: u32 = a.get(1).map_or(2, |s| s.parse().unwrap());
    let kappa: f64 = a.get(2).map_or(10.0, |s| s.parse().unwrap());
    let level: usize = a.get(3).map_or(0, |s| s.parse().unwrap());
    let max_iter: usize = a.get(4).map_or(20000, |s| s.parse().unwrap());
    let mut s = RunSpec::new(ShellSpec::CasparKlug { t1, t2: 0 }, 0.9, level);
    s.kappa = kappa;
    s.bending_cells = CellSet::Hexagons;
    s.collapses = true;
    s.tangential = Tangential::AverageAll;
    s.max_iter = max_iter;
    s.max_seconds = None;
    if a.get(5).map(|s| s.as_str()) == Some("newton") {
        s.method = bubbly::constrained::Method::Newton;
    } else if a.get(5).map(|s| s.as_str()) == Some("switch") {
        s.method = bubbly::constrained::Method::NewtonOrLbfgs;
    }
    let res = run(&s).unwrap();
    println!(
        "converged {} |p| {:.3e} E {:.10}",
        res.converged,
        res.levels.last().unwrap().grad_norm,
        res.bvm.energy
    );
    let (_, mut m) = rebuild(&res).unwrap();
    if a.get(6).map(|s| s.as_str()) == Some("refine") {
        let e0 = Evaluator::new(&m).energy(&m, &m.x, None);
        m.refine();
        let e1 = Evaluator::new(&m).energy(&m, &m.x, None);
        println!("before refine {:?}\nafter refine {:?}", e0, e1);
        let ev = Evaluator::new(&m);
        // per bending vertex energy
        let mut per: Vec<(f64, usize)> = Vec::new();
        for i in 0..ev.n_bending_vertices() {
            let (v, star) = ev.bending_star(i);
            let _ = star;
            // energy of this vertex alone: finite difference trick not available; use gradient magnitude
            let mut g = vec![0.0; m.x.len()];
            ev.bending_gradient(&m, &m.x, &mut g);
            per.push((
                (g[3 * v].powi(2) + g[3 * v + 1].powi(2) + g[3 * v + 2].powi(2)).sqrt(),
                v,
            ));
            break;
        }
        let mut g = vec![0.0; m.x.len()];
        ev.bending_gradient(&m, &m.x, &mut g);
        let (off, vf) = m.vertex_facets();
        let mut mag: Vec<(f64, usize)> = (0..m.x.len() / 3)
            .map(|v| {
                (
                    (g[3 * v].powi(2) + g[3 * v + 1].powi(2) + g[3 * v + 2].powi(2)).sqrt(),
                    v,
                )
            })
            .collect();
        mag.sort_by(|a, b| b.0.total_cmp(&a.0));
        for &(gm, v) in mag.iter().take(8) {
            let fs = &vf[off[v]..off[v + 1]];
            let mut polys: Vec<usize> = fs.iter().map(|&f| m.facets[f].poly).collect();
            polys.sort();
            polys.dedup();
            let mina = fs
                .iter()
                .map(|&f| {
                    bubbly::bvm::energy::tri_area_grad([
                        m.pos(m.facets[f].v[0]),
                        m.pos(m.facets[f].v[1]),
                        m.pos(m.facets[f].v[2]),
                    ])
                    .0
                })
                .fold(f64::INFINITY, f64::min);
            let desc: Vec<String> = polys
                .iter()
                .map(|&q| {
                    format!(
                        "{}:{:?}{:?}k{}n{}",
                        q,
                        m.polygons[q].kind,
                        m.polygons[q].cells,
                        m.kappa_of(q),
                        m.polygons[q].corners.len()
                    )
                })
                .collect();
            println!(
                "refined v {v} |g_bend| {gm:.3e} nfacets {} min area {mina:.2e} {}",
                fs.len(),
                desc.join(" ")
            );
        }
        let _ = per;
    }
    let ev = Evaluator::new(&m);
    let x = m.x.clone();
    let n = x.len();
    let nb = m.bodies.len();
    let mut g = vec![0.0; n];
    let parts = ev.energy(&m, &x, Some(&mut g));
    println!("parts {:?}", parts);
    let mut gb = vec![0.0; n];
    ev.bending_gradient(&m, &x, &mut gb);
    let mut vols = vec![0.0; nb];
    let mut jac = vec![[0.0; 3]; ev.jac_vert.len()];
    ev.volumes(&m, &x, &mut vols, Some(&mut jac));
    // dense J (nb x n), least squares multipliers
    let mut jd = vec![vec![0.0; n]; nb];
    for b in 0..nb {
        for e in ev.jac_off[b]..ev.jac_off[b + 1] {
            for k in 0..3 {
                jd[b][3 * ev.jac_vert[e] + k] += jac[e][k];
            }
        }
    }
    let mut mtx = vec![vec![0.0; nb + 1]; nb];
    for i in 0..nb {
        for j in 0..nb {
            mtx[i][j] = (0..n).map(|k| jd[i][k] * jd[j][k]).sum();
        }
        mtx[i][nb] = (0..n).map(|k| jd[i][k] * g[k]).sum();
    }
    for c in 0..nb {
        let p = (c..nb)
            .max_by(|&a, &b| mtx[a][c].abs().total_cmp(&mtx[b][c].abs()))
            .unwrap();
        mtx.swap(c, p);
        for r in 0..nb {
            if r != c {
                let f = mtx[r][c] / mtx[c][c];
                for k in c..=nb {
                    mtx[r][k] -= f * mtx[c][k];
                }
            }
        }
    }
    let lam: Vec<f64> = (0..nb).map(|i| mtx[i][nb] / mtx[i][i]).collect();
    let mut p = g.clone();
    for b in 0..nb {
        for k in 0..n {
            p[k] -= lam[b] * jd[b][k];
        }
    }
    let nv = n / 3;
    let mut mag: Vec<(f64, usize)> = (0..nv)
        .map(|v| {
            (
                (p[3 * v].powi(2) + p[3 * v + 1].powi(2) + p[3 * v + 2].powi(2)).sqrt(),
                v,
            )
        })
        .collect();
    mag.sort_by(|a, b| b.0.total_cmp(&a.0));
    let tot: f64 = mag.iter().map(|m| m.0 * m.0).sum::<f64>().sqrt();
    println!("|p| (free, unfolded) {:.3e}", tot);
    let (off, vf) = m.vertex_facets();
    for &(pm, v) in mag.iter().take(12) {
        let fs = &vf[off[v]..off[v + 1]];
        let mut polys: Vec<usize> = fs.iter().map(|&f| m.facets[f].poly).collect();
        polys.sort();
        polys.dedup();
        let mina = fs
            .iter()
            .map(|&f| {
                bubbly::bvm::energy::tri_area_grad([
                    m.pos(m.facets[f].v[0]),
                    m.pos(m.facets[f].v[1]),
                    m.pos(m.facets[f].v[2]),
                ])
                .0
            })
            .fold(f64::INFINITY, f64::min);
        let gbv = (gb[3 * v].powi(2) + gb[3 * v + 1].powi(2) + gb[3 * v + 2].powi(2)).sqrt();
        let desc: Vec<String> = polys
            .iter()
            .map(|&q| {
                format!(
                    "{}:{:?}{:?}k{}n{}",
                    q,
                    m.polygons[q].kind,
                    m.polygons[q].cells,
                    m.kappa_of(q),
                    m.polygons[q].corners.len()
                )
            })
            .collect();
        println!(
            "v {v} |p| {pm:.3e} |g_bend| {gbv:.3e} tied {} min facet area {mina:.2e} polys {}",
            m.ties().is_tied(v),
            desc.join(" ")
        );
    }
}
