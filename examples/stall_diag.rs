//! Diagnostic (not committed as a result): where the projected gradient of a stalled BVM run sits.
use bubbly::bvm::mesh::FaceKind;
use bubbly::constrained::{Control, SolverOptions};
use bubbly::pipeline::{RunSpec, ShellSpec, rebuild, run};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let t: u32 = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(2);
    let g: f64 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(1.4);
    let level: usize = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut s = RunSpec::new(ShellSpec::CasparKlug { t1: t, t2: 0 }, g, level);
    s.collapses = true;
    s.tol = 1e-6;
    s.max_iter = 100_000;
    s.max_seconds = Some(120.0);
    let r = run(&s).unwrap();
    println!("converged {} msg {}", r.converged, r.message);
    let (_, mut m) = rebuild(&r).unwrap();
    let mut p = vec![];
    let opts = SolverOptions {
        max_iter: 1,
        ..SolverOptions::bvm()
    };
    bubbly::bvm::minimise::minimise_observed(&mut m, &opts, &mut |pr| {
        p = pr.state.p.clone();
        Control::Stop
    })
    .unwrap();
    let nv = m.n_vertices();
    let mut rows: Vec<(f64, usize)> = (0..nv)
        .map(|v| {
            (
                (p[3 * v].powi(2) + p[3 * v + 1].powi(2) + p[3 * v + 2].powi(2)).sqrt(),
                v,
            )
        })
        .collect();
    rows.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (vf_off, vf) = m.vertex_facets();
    let ell = m.mean_edge(&m.x);
    println!(
        "n_vertices {nv} corners {} mean edge {ell:.4} |p| {:.3e}",
        m.n_corners,
        p.iter().map(|x| x * x).sum::<f64>().sqrt()
    );
    for &(pn, v) in rows.iter().take(25) {
        let kind = match m.interior_of[v] {
            Some(q) => format!(
                "interior of {:?} poly {q} (cells {:?})",
                m.polygons[q].kind, m.polygons[q].cells
            ),
            None => {
                if v < m.n_corners {
                    "corner".into()
                } else {
                    "junction pt".into()
                }
            }
        };
        let fs = &vf[vf_off[v]..vf_off[v + 1]];
        let amin = fs
            .iter()
            .map(|&f| {
                let t = m.facets[f].v;
                let (p0, p1, p2) = (m.pos(t[0]), m.pos(t[1]), m.pos(t[2]));
                let u = [p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]];
                let w = [p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]];
                let c = [
                    u[1] * w[2] - u[2] * w[1],
                    u[2] * w[0] - u[0] * w[2],
                    u[0] * w[1] - u[1] * w[0],
                ];
                0.5 * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        let polys: std::collections::BTreeSet<usize> =
            fs.iter().map(|&f| m.facets[f].poly).collect();
        let ks: Vec<String> = polys
            .iter()
            .map(|&q| {
                format!(
                    "{}{}",
                    match m.polygons[q].kind {
                        FaceKind::Apical => "A",
                        FaceKind::Basal => "B",
                        FaceKind::Lateral => "L",
                    },
                    q
                )
            })
            .collect();
        println!(
            "|p| {pn:.3e} v {v} {kind} facets {} min area {amin:.2e} polys {:?}",
            fs.len(),
            ks
        );
    }
    // Smallest polygons
    let mut ps: Vec<(f64, usize)> = (0..m.polygons.len())
        .map(|q| {
            let c = &m.polygons[q].corners;
            let mean = c.iter().fold([0.0; 3], |acc, &v| {
                let x = m.pos(v);
                [acc[0] + x[0], acc[1] + x[1], acc[2] + x[2]]
            });
            let k = c.len() as f64;
            let mean = [mean[0] / k, mean[1] / k, mean[2] / k];
            let sz = c
                .iter()
                .map(|&v| {
                    let x = m.pos(v);
                    ((x[0] - mean[0]).powi(2) + (x[1] - mean[1]).powi(2) + (x[2] - mean[2]).powi(2))
                        .sqrt()
                })
                .fold(0.0, f64::max);
            (sz / ell, q)
        })
        .collect();
    ps.sort_by(|a, b| a.0.total_cmp(&b.0));
    for &(sz, q) in ps.iter().take(10) {
        println!(
            "poly {q} {:?} cells {:?} corners {} size/ell {sz:.3e}",
            m.polygons[q].kind,
            m.polygons[q].cells,
            m.polygons[q].corners.len()
        );
    }
}
