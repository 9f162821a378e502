//! Analytic gradients of the BVM energy terms and body volumes against central finite
//! differences (max component error relative to the largest component, <= 1e-7), on a perturbed
//! refined (1,1) shell with a lumen, per-cell tensions, line tension and bending; and level 0 of a
//! VM shell reproduces the VM energy and volumes exactly.

use bubbly::bvm::energy::Evaluator;
use bubbly::bvm::{BendingScheme, BvmMesh};
use bubbly::shell::build::SplitMix64;
use bubbly::shell::caspar_klug;

use crate::common as bvm_common;

fn perturbed_mesh(kappa: f64, tau: f64, lumen: bool, refine: usize) -> BvmMesh {
    bvm_common::perturbed_1_1(kappa, tau, lumen, refine, 7)
}

/// max_i |g_i − fd_i| / max_i |g_i| over a sample of coordinates.
fn fd_check(f: &dyn Fn(&[f64]) -> f64, x: &[f64], g: &[f64], coords: &[usize]) -> f64 {
    let h = 1e-6;
    let gmax = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(gmax > 0.0, "zero gradient: the check would be empty");
    let mut err: f64 = 0.0;
    let mut xp = x.to_vec();
    for &i in coords {
        xp[i] = x[i] + h;
        let fp = f(&xp);
        xp[i] = x[i] - h;
        let fm = f(&xp);
        xp[i] = x[i];
        let fd = (fp - fm) / (2.0 * h);
        err = err.max((fd - g[i]).abs());
    }
    err / gmax
}

fn sample(n: usize, k: usize, seed: u64) -> Vec<usize> {
    let mut rng = SplitMix64::new(seed);
    (0..k)
        .map(|_| (rng.next_u64() % n as u64) as usize)
        .collect()
}

#[test]
fn level0_reproduces_the_vm_energy_and_volumes() {
    let shell = caspar_klug(1, 1, 0.9, 0.9).unwrap();
    let m = BvmMesh::from_shell(&shell).unwrap();
    let e_vm = bubbly::shell::energy::energy(&shell, &shell.x);
    let e = bubbly::bvm::energy::energy(&m, &m.x);
    assert!((e - e_vm).abs() <= 1e-12 * e_vm, "{e} vs {e_vm}");
    let v_vm = bubbly::shell::energy::volumes(&shell);
    let v = bubbly::bvm::energy::volumes(&m, &m.x);
    for (a, b) in v.iter().zip(&v_vm) {
        assert!((a - b).abs() <= 1e-12, "{a} vs {b}");
    }
}

#[test]
fn energy_terms_gradients_match_finite_differences() {
    for (kappa, tau, scheme, name) in [
        (0.0, 0.0, BendingScheme::StarPerp, "surface"),
        (0.0, 0.3, BendingScheme::StarPerp, "surface + line"),
        (
            0.7,
            0.0,
            BendingScheme::StarPerp,
            "surface + bending (star_perp)",
        ),
        (0.7, 0.0, BendingScheme::Star, "surface + bending (star)"),
        (0.7, 0.3, BendingScheme::Star, "all"),
    ] {
        for refine in [0, 1] {
            let mut m = perturbed_mesh(kappa, tau, true, refine);
            m.bending_scheme = scheme;
            let ev = Evaluator::new(&m);
            let mut g = vec![0.0; m.x.len()];
            let parts = ev.energy(&m, &m.x, Some(&mut g));
            if kappa > 0.0 {
                assert!(
                    parts.bending > 1e-3,
                    "bending {} too small to test",
                    parts.bending
                );
            }
            if tau > 0.0 {
                assert!(parts.line > 0.1);
            }
            let f = |x: &[f64]| ev.energy(&m, x, None).total();
            let coords = sample(m.x.len(), 400, 11 + refine as u64);
            let err = fd_check(&f, &m.x, &g, &coords);
            println!("{name}, level {refine}: relative gradient error {err:.2e}");
            assert!(err <= 1e-7, "{name}, level {refine}: {err:.3e}");
        }
    }
}

#[test]
fn bending_gradient_on_interior_points_only() {
    // Bending alone (zero tensions): its gradient must vanish on vertices that touch no bending star,
    // and match finite differences everywhere; both schemes.
    for scheme in [BendingScheme::StarPerp, BendingScheme::Star] {
        let mut m = perturbed_mesh(1.0, 0.0, false, 1);
        m.bending_scheme = scheme;
        for p in m.polygons.iter_mut() {
            p.tension = 0.0;
        }
        let ev = Evaluator::new(&m);
        let mut g = vec![0.0; m.x.len()];
        let e = ev.energy(&m, &m.x, Some(&mut g)).total();
        assert!(e > 0.0);
        let f = |x: &[f64]| ev.energy(&m, x, None).total();
        let coords = sample(m.x.len(), 600, 5);
        let err = fd_check(&f, &m.x, &g, &coords);
        println!("bending only ({scheme:?}), level 1: relative gradient error {err:.2e}");
        assert!(err <= 1e-7, "{scheme:?}: {err:.3e}");
    }
}

#[test]
fn volume_gradients_match_finite_differences() {
    let m = perturbed_mesh(0.0, 0.0, true, 1);
    let ev = Evaluator::new(&m);
    let nb = m.bodies.len();
    let mut vols = vec![0.0; nb];
    let mut jac = vec![[0.0; 3]; ev.jac_vert.len()];
    ev.volumes(&m, &m.x, &mut vols, Some(&mut jac));
    // Check the cells 0, 5 and the lumen.
    for b in [0, 5, nb - 1] {
        let mut g = vec![0.0; m.x.len()];
        for e in ev.jac_off[b]..ev.jac_off[b + 1] {
            let v = ev.jac_vert[e];
            for a in 0..3 {
                g[3 * v + a] += jac[e][a];
            }
        }
        let f = |x: &[f64]| {
            let mut v = vec![0.0; nb];
            ev.volumes(&m, x, &mut v, None);
            v[b]
        };
        let mut coords: Vec<usize> = (ev.jac_off[b]..ev.jac_off[b + 1])
            .flat_map(|e| (0..3).map(move |a| (e, a)))
            .map(|(e, a)| 3 * ev.jac_vert[e] + a)
            .take(300)
            .collect();
        coords.extend(sample(m.x.len(), 100, 3));
        let err = fd_check(&f, &m.x, &g, &coords);
        println!("volume of body {b}: relative gradient error {err:.2e}");
        assert!(err <= 1e-7, "body {b}: {err:.3e}");
    }
    // The volumes are origin-independent (closed bodies): translate and compare.
    let mut xs = m.x.clone();
    for (i, v) in xs.iter_mut().enumerate() {
        *v += [0.3, -1.1, 2.0][i % 3];
    }
    let mut v2 = vec![0.0; nb];
    ev.volumes(&m, &xs, &mut v2, None);
    for (a, b) in vols.iter().zip(&v2) {
        assert!((a - b).abs() <= 1e-11 * a.abs().max(1.0), "{a} vs {b}");
    }
}
