//! Per-term energies of the tip-vm scene along the vertex line (a diagnostic).
use bubbly::continuum::{scene::*, solve};
fn main() {
    let g: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1.4);
    let sc = Scene::new(SceneSpec::new(SceneKind::TipVm, 5, g).unwrap()).unwrap();
    println!(
        "kappa={:.4} kappa_g={:.4} Y={:.4} h={:.4} top={:.3}",
        sc.tissue.kappa,
        sc.tissue.kappa_g,
        sc.young,
        sc.tissue.height,
        sc.half_angle_max().to_degrees()
    );
    for deg in [0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 14.0, 18.0] {
        if let Ok(e) = solve::vertex_line_energy(&sc, f64::to_radians(deg)) {
            let t = e.terms;
            println!(
                "{deg:5.1} a={:.4} r0={:.4} rb={:.4} core={:.5} mean={:.5} gauss={:.5} cone={:.5} stretch={:.5} bndry={:.5} total={:.5}",
                e.core.a,
                e.r0.unwrap(),
                e.r_b.unwrap(),
                t.core,
                t.mean,
                t.gauss,
                t.cone,
                t.stretch,
                t.bndry,
                t.total
            );
        }
    }
}
