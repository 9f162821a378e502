use bubbly::continuum::{scene::*, solve};
fn main() {
    for g in [0.4, 0.65, 0.9, 1.2, 1.4, 1.6] {
        let sc = Scene::new(SceneSpec::new(SceneKind::TipVm, 5, g).unwrap()).unwrap();
        let r = solve::vm_reference(&sc).unwrap();
        let tip = Scene::new(SceneSpec::new(SceneKind::Tip, 5, g).unwrap()).unwrap();
        let s = solve::summarise(&tip, &tip).unwrap();
        println!(
            "G={g} vm: half={:.3}deg a={:.4} rb={:?} E={:.5} ratio={:.3} coll={} top={:.3} | lm half={:.3} a={:.4} dE={:.4} it={} conv={} ext dE={:.4} fb dE={:.4}",
            r.half_angle.to_degrees(),
            r.a,
            r.r_b,
            r.energy,
            r.area_ratio,
            r.collapsed,
            sc.half_angle_max().to_degrees(),
            s.local_min.half_angle.to_degrees(),
            s.local_min.a,
            s.local_min_delta_e,
            s.local_min.iterations,
            s.local_min.converged,
            s.extruded_delta_e,
            s.fully_bulged_delta_e
        );
    }
    let mut spec = SceneSpec::new(SceneKind::Screened, 5, 0.9).unwrap();
    spec.rbg_over_h = Some(5.0);
    let t = std::time::Instant::now();
    let c = solve::critical_defect_tension(&spec, 1e-6);
    println!("crit5 {:?} {:?}", c, t.elapsed());
    spec.n = 6;
    let c = solve::critical_defect_tension(&spec, 1e-6);
    println!("crit6 {:?}", c);
}
