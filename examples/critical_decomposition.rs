//! Claims row 6, the R_bg shape of Γ_defect^crit: at the critical point of the screened scene
//! (Γ = 0.9, default options) for R_bg/h̃ = 2, 3, 4, 5, 8, 20 and n = 5, 6, the bulged minimum just
//! above the fold and the extruded corner, each decomposed into the scene's terms, and where the
//! bulged minimum sits: on the tissue bound δ/2 = π/2 − γ/2, on the volume limit a = a_max(δ/2)
//! (the vertex line), on a = 0 (fully bulged), or inside.
//!
//! `cargo run --release --example critical_decomposition`
use bubbly::continuum::scene::{Evaluation, Scene, SceneKind, SceneSpec, TermValues};
use bubbly::continuum::solve;

const GAMMA: f64 = 0.9;
/// A change made to every scene of a what-if fold.
type Alter = fn(Scene) -> Scene;
const RADII: [f64; 6] = [2.0, 3.0, 4.0, 5.0, 8.0, 20.0];

fn terms_row(label: &str, t: &TermValues) -> String {
    format!(
        "{label:<10} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4}",
        t.core, t.mean, t.gauss, t.stretch, t.bndry, t.total
    )
}

fn diff(a: &TermValues, b: &TermValues) -> TermValues {
    TermValues {
        core: a.core - b.core,
        mean: a.mean - b.mean,
        gauss: a.gauss - b.gauss,
        cone: a.cone - b.cone,
        stretch: a.stretch - b.stretch,
        bndry: a.bndry - b.bndry,
        line: a.line - b.line,
        total: a.total - b.total,
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!(
        "# screened scene, Γ = {GAMMA}, default options; Γ_defect at the fold's upper bracket end"
    );
    println!();
    println!(
        "| n | R_bg/h̃ | π/2−γ/2 (°) | vertex-line end (°) | Γ_crit | δ/2 (°) | a | a/a_max | sits on | ∂E/∂(δ/2) | ∂E/∂a | converged |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut decomps = Vec::new();
    for n in [5u32, 6] {
        for r in RADII {
            let mut spec = SceneSpec::new(SceneKind::Screened, n, GAMMA)?;
            spec.rbg_over_h = Some(r);
            let c = solve::critical_defect_tension(&spec, 1e-7)?;
            // The scene at the upper end of the bracket, where `last_bulged` is a minimum.
            let g_hi = c.gamma_defect_crit + 0.5 * c.bracket;
            let sc = solve::with_defect_tension(&spec, g_hi)?;
            let m = c.last_bulged;
            let theta_b = sc.theta_b;
            let top = sc.half_angle_max();
            let a_max = sc.cell.a_max(m.half_angle).unwrap_or(0.0);
            let s = if a_max > 0.0 { m.a / a_max } else { f64::NAN };
            let on_bound = theta_b - m.half_angle < 1e-6 * theta_b;
            let on_vertex_end = sc.cell.max_half_angle() - m.half_angle < 1e-6;
            let place = match (on_bound, s > 1.0 - 1e-6, m.a < 1e-9) {
                (true, _, _) => "δ/2 bound",
                (_, true, _) if on_vertex_end => "vertex-line end",
                (_, true, _) => "a_max (volume)",
                (_, _, true) => "a = 0",
                _ => "interior",
            };
            // One-sided slopes that stay inside the domain, for the sign of the force on a bound.
            let e = |d: f64, a: f64| sc.energy(d, a).unwrap_or(f64::NAN);
            let (hd, ha) = (1e-6, 1e-6);
            let e0 = e(m.half_angle, m.a);
            let de = if m.half_angle + hd <= top {
                (e(m.half_angle + hd, m.a) - e(m.half_angle - hd, m.a)) / (2.0 * hd)
            } else {
                (e0 - e(m.half_angle - hd, m.a)) / hd
            };
            let da = if m.a + ha <= a_max && m.a >= ha {
                (e(m.half_angle, m.a + ha) - e(m.half_angle, m.a - ha)) / (2.0 * ha)
            } else if m.a < ha {
                (e(m.half_angle, m.a + ha) - e0) / ha
            } else {
                (e0 - e(m.half_angle, m.a - ha)) / ha
            };
            println!(
                "| {n} | {r} | {:.3} | {:.3} | {:.5} | {:.3} | {:.4} | {:.3} | {place} | {de:.3e} | {da:.3e} | {} (|p| = {:.1e}) |",
                theta_b.to_degrees(),
                sc.cell.max_half_angle().to_degrees(),
                c.gamma_defect_crit,
                m.half_angle.to_degrees(),
                m.a,
                s,
                m.converged,
                m.projected_gradient,
            );
            let bulged: Evaluation = sc.evaluate(m.half_angle, m.a)?;
            let extruded = sc.evaluate(0.0, 0.0)?;
            // The VM reference (defect at the tissue's Γ) the paper's ΔE is measured from.
            let reference = solve::with_defect_tension(&spec, GAMMA)?;
            let summary = solve::summarise(&sc, &reference)?;
            decomps.push((n, r, g_hi, bulged, extruded, summary));
        }
    }
    println!();
    println!("# terms at the critical point (energies in Γ_l·V^(2/3))");
    for (n, r, g, b, x, s) in &decomps {
        println!();
        println!(
            "n = {n}, R_bg/h̃ = {r}, Γ_defect = {g:.6}; VM reference E = {:.4}; summarise's own descent: δ/2 = {:.3}°, a = {:.4}, extruded = {}",
            s.reference_energy,
            s.local_min.half_angle.to_degrees(),
            s.local_min.a,
            s.local_min.extruded
        );
        println!(
            "{:<10} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
            "state", "core", "mean", "gauss", "stretch", "bndry", "total"
        );
        println!("{}", terms_row("bulged", &b.terms));
        println!("{}", terms_row("extruded", &x.terms));
        println!("{}", terms_row("bulg−extr", &diff(&b.terms, &x.terms)));
    }
    // What-if folds: the same fold search with one term switched off in every scene. R_bg enters
    // only through θ_B = π/2 − γ/2: the bound δ/2 < θ_B, E_gauss and E_mean (the ring's shape).
    println!();
    println!("# Γ_crit with terms switched off (and where the last bulged minimum sits)");
    println!();
    let knockouts: [(&str, Alter); 7] = [
        ("all terms", |s| s),
        ("no mean", |mut s| {
            s.terms.mean = false;
            s
        }),
        ("no gauss", |mut s| {
            s.terms.gauss = false;
            s
        }),
        ("no mean, no gauss", |mut s| {
            s.terms.mean = false;
            s.terms.gauss = false;
            s
        }),
        ("no stretch", |mut s| {
            s.terms.stretch = false;
            s
        }),
        ("no mean, no stretch", |mut s| {
            s.terms.mean = false;
            s.terms.stretch = false;
            s
        }),
        ("no bndry", |mut s| {
            s.terms.bndry = false;
            s
        }),
    ];
    let wide = [2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 12.0, 20.0];
    let head: Vec<String> = wide.iter().map(|r| format!("{r}")).collect();
    println!("| n | scene | {} |", head.join(" | "));
    println!("|---|---|{}", "---|".repeat(wide.len()));
    for n in [5u32, 6] {
        for (name, alter) in knockouts {
            let mut cells = Vec::new();
            for r in wide {
                let mut spec = SceneSpec::new(SceneKind::Screened, n, GAMMA)?;
                spec.rbg_over_h = Some(r);
                let theta_b = solve::with_defect_tension(&spec, GAMMA)?.theta_b;
                cells.push(
                    match solve::critical_defect_tension_with(&spec, 1e-6, &alter) {
                        Ok(c) => {
                            let m = c.last_bulged;
                            let tag = if theta_b - m.half_angle < 1e-6 * theta_b {
                                "bound"
                            } else if m.a < 1e-9 {
                                "a=0"
                            } else {
                                "inside"
                            };
                            format!("{:.4} {tag}", c.gamma_defect_crit)
                        }
                        Err(e) => format!("({e})"),
                    },
                );
            }
            println!("| {n} | {name} | {} |", cells.join(" | "));
        }
    }
    Ok(())
}
