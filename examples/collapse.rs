//! Γ thresholds of the tip scenes under the r0 readings: the VM reference's small-face collapse,
//! the luminal collapse of the bubbly minimum, and the onset of the extrusion barrier.
use bubbly::continuum::{scene::*, solve};
use bubbly::params::*;
fn main() {
    for (r0, k_ico) in [
        (R0Choice::Mid, KIco::Off),
        (R0Choice::Mid, KIco::InBending),
        (R0Choice::Basal, KIco::Off),
    ] {
        let mut spec = SceneSpec::new(SceneKind::TipVm, 5, 1.0).unwrap();
        spec.options.r0 = r0;
        spec.options.k_ico = k_ico;
        println!(
            "{r0:?}/{k_ico:?} tip-vm collapse: {:?}",
            solve::vm_collapse_gamma(&spec, 0.3, 6.0, 1e-6)
        );
        spec.kind = SceneKind::Tip;
        println!(
            "{r0:?}/{k_ico:?} tip luminal collapse: {:?}",
            solve::luminal_collapse_gamma(&spec, 0.6, 3.0, 1e-6)
        );
        println!(
            "{r0:?}/{k_ico:?} tip barrier onset: {:?}",
            solve::barrier_gamma(&spec, 0.2, 0.9, 1e-6)
        );
    }
}
