//! Every option set against the paper's stated behaviour:
//! 1. tip-vm minimum δ/2 vs Γ (δ/2 rising with Γ, the small face collapsing near Γ ≈ 1.4; `*` marks a
//!    collapsed minimum). The pentagon's boundary term is the same under both `bndry_faces` readings,
//!    so this part does not scan it.
//! 2. screened Γ_defect^crit(5), Γ_defect^crit(6) and their difference at Γ = 0.9, R_bg/h̃ = 5 (the
//!    paper: ≈ 0.1), where `bndry_faces` matters (the hexagon's boundary term).
use bubbly::continuum::{scene::*, solve};
use bubbly::params::*;

fn critical(n: u32, options: Options) -> String {
    let mut spec = SceneSpec::new(SceneKind::Screened, n, 0.9).unwrap();
    spec.rbg_over_h = Some(5.0);
    spec.options = options;
    match solve::critical_defect_tension(&spec, 1e-6) {
        Ok(c) => format!("{:.4}", c.gamma_defect_crit),
        Err(e) => format!("err({e})"),
    }
}

fn main() {
    let gammas = [0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 2.0];
    println!("tip-vm δ/2 (°) at Γ = {gammas:?}");
    for r0 in [R0Choice::Mid, R0Choice::Apical, R0Choice::Basal] {
        for k_ico in [KIco::Off, KIco::InYoung, KIco::InKappa, KIco::InBending] {
            for formulas in [Formulas::Corrected, Formulas::Printed] {
                let options = Options {
                    r0,
                    free_cap: FreeCap::Basal,
                    k_ico,
                    formulas,
                    ..Options::default()
                };
                let mut line = format!("{r0:?}/{k_ico:?}/{formulas:?}:");
                for &g in &gammas {
                    let mut spec = SceneSpec::new(SceneKind::TipVm, 5, g).unwrap();
                    spec.options = options;
                    match Scene::new(spec).and_then(|s| solve::vm_reference(&s)) {
                        Ok(r) => {
                            line += &format!(
                                " {:.1}{}",
                                r.half_angle.to_degrees(),
                                if r.collapsed { "*" } else { "" }
                            )
                        }
                        Err(e) => line += &format!(" err({e})"),
                    }
                }
                println!("{line}");
            }
        }
    }
    println!();
    println!("screened, Γ = 0.9, R_bg/h̃ = 5: Γ_crit(5) Γ_crit(6) Γ_crit(5) − Γ_crit(6)");
    for r0 in [R0Choice::Mid, R0Choice::Apical, R0Choice::Basal] {
        for k_ico in [KIco::Off, KIco::InYoung, KIco::InKappa, KIco::InBending] {
            for formulas in [Formulas::Corrected, Formulas::Printed] {
                for bndry_faces in [BndryFaces::N, BndryFaces::Five] {
                    let options = Options {
                        r0,
                        free_cap: FreeCap::Basal,
                        k_ico,
                        formulas,
                        bndry_faces,
                    };
                    let (c5, c6) = (critical(5, options), critical(6, options));
                    let gap = match (c5.parse::<f64>(), c6.parse::<f64>()) {
                        (Ok(x), Ok(y)) => format!("{:.4}", x - y),
                        _ => "–".into(),
                    };
                    println!("{r0:?}/{k_ico:?}/{formulas:?}/{bndry_faces:?}: {c5} {c6} {gap}");
                }
            }
        }
    }
}
