//! Tip-vm minimum (δ/2, area ratio) vs Γ under every option set: which reading of the paper
//! gives its stated behaviour (δ/2 rising with Γ, the small face collapsing near Γ ≈ 1.4).
use bubbly::continuum::{scene::*, solve};
use bubbly::params::*;
fn main() {
    let gammas = [0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 2.0];
    for r0 in [R0Choice::Mid, R0Choice::Apical, R0Choice::Basal] {
        for k_ico in [KIco::Off, KIco::InYoung, KIco::InKappa, KIco::InBending] {
            for formulas in [Formulas::Corrected, Formulas::Printed] {
                let options = Options {
                    r0,
                    free_cap: FreeCap::Basal,
                    k_ico,
                    formulas,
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
}
