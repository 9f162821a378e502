//! The paper's qualitative BVM findings on a Caspar–Klug shell, measured: pentagon and hexagon
//! half opening angles δ/2 in the VM and the BVM, and their response to the pentagons' tension
//! Γ^(5), a lumen at V/V_VM, interfacial bending κ_if and basal line tension τ.
//! `cargo run --release --example bvm_findings -- [T1 T2 GAMMA LEVEL SECONDS]` (default 2 0 0.9 1 30).
//! Each BVM run is capped at SECONDS per level and says whether it converged (pentagons whose
//! luminal face collapses never converge their gradient: the minimum is not smooth).

use bubbly::bvm::BvmMesh;
use bubbly::bvm::measure::measure;
use bubbly::bvm::minimise::minimise;
use bubbly::constrained::SolverOptions;
use bubbly::shell::measure::measure as vm_measure;
use bubbly::shell::{caspar_klug, minimise as vm_minimise};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let f = |i: usize, d: f64| a.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (t1, t2, gamma, level, secs) = (
        f(0, 2.0) as u32,
        f(1, 0.0) as u32,
        f(2, 0.9),
        f(3, 1.0) as usize,
        f(4, 30.0),
    );
    let mut shell = caspar_klug(t1, t2, gamma, gamma).expect("shell");
    let vm = vm_minimise(&mut shell, &SolverOptions::vm()).expect("VM");
    let vmm = vm_measure(&shell);
    let cls = |n: usize| {
        vmm.class(n)
            .map(|c| c.half_angle_deg_mean)
            .unwrap_or(f64::NAN)
    };
    println!("({t1},{t2}) Gamma = {gamma}, BVM level {level}, {secs} s per level");
    println!(
        "VM: E = {:.6}, converged {}, pentagon {:.3} deg, hexagon {:.3} deg",
        vm.energy,
        vm.converged(),
        cls(5),
        cls(6)
    );
    println!(
        "{:<22} {:>12} {:>9} {:>10} {:>10} {:>10}",
        "variant", "E", "converged", "pent_deg", "hex_deg", "pent_a/b"
    );
    type Setup = Box<dyn Fn(&mut BvmMesh)>;
    let five = |m: &mut BvmMesh, ga: f64, gb: f64| {
        let nb = m.neighbours();
        for (c, &n) in nb.iter().enumerate() {
            if n == 5 {
                m.set_cell_tensions(c, ga, gb).unwrap();
            }
        }
    };
    let mut variants: Vec<(String, Setup)> = vec![("reference".into(), Box::new(|_| {}))];
    for g5 in [0.8, 1.0] {
        variants.push((format!("Gamma5 = {g5}"), Box::new(move |m| five(m, g5, g5))));
    }
    variants.push((
        "Gamma_b5 = 1.0".into(),
        Box::new(move |m| five(m, gamma, 1.0)),
    ));
    for r in [1.5, 2.0] {
        variants.push((
            format!("V/V_VM = {r}"),
            Box::new(move |m| {
                m.add_lumen(r).unwrap();
            }),
        ));
    }
    for k in [0.7] {
        variants.push((
            format!("kappa_if = {k}"),
            Box::new(move |m| m.set_kappa(k).unwrap()),
        ));
    }
    for t in [0.05, 0.2] {
        variants.push((
            format!("tau = {t}"),
            Box::new(move |m| m.set_line_tension(t).unwrap()),
        ));
    }
    let opts = SolverOptions {
        tol: 1e-6,
        max_seconds: Some(secs),
        ..Default::default()
    };
    for (name, setup) in &variants {
        let mut m = BvmMesh::from_shell(&shell).expect("mesh");
        setup(&mut m);
        let mut conv = true;
        let mut e = f64::NAN;
        for l in 0..=level {
            if l > 0 {
                m.refine();
            }
            let r = minimise(&mut m, &opts).expect("minimise");
            conv &= r.converged();
            e = r.energy;
        }
        let mm = measure(&m);
        let c5 = mm.class(5).unwrap();
        let c6 = mm
            .class(6)
            .map(|c| c.half_angle_deg_mean)
            .unwrap_or(f64::NAN);
        println!(
            "{name:<22} {e:>12.6} {conv:>9} {:>10.3} {c6:>10.3} {:>10.4}",
            c5.half_angle_deg_mean, c5.area_ratio_mean
        );
    }
}
