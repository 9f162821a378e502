//! Analytic energy and volume gradients against central finite differences on randomly perturbed
//! shells (CK and random), per-cell tensions included.

use bubbly::shell::build::SplitMix64;
use bubbly::shell::energy::{VolumeJacobian, energy, energy_grad, volumes_at, volumes_jacobian};
use bubbly::shell::{Shell, caspar_klug, random_shell};

fn perturbed(mut s: Shell, seed: u64, amp: f64) -> Shell {
    let mut rng = SplitMix64::new(seed);
    for v in s.x.iter_mut() {
        *v += amp * (2.0 * rng.uniform() - 1.0);
    }
    for c in 0..s.n_cells() {
        let (a, b) = (0.5 + rng.uniform(), 0.5 + rng.uniform());
        s.set_cell_tensions(c, a, b).unwrap();
    }
    s
}

/// Norm-wise relative error max_i |analytic − FD| / max_i |analytic| over sampled coordinates.
fn check(s: &Shell, seed: u64) -> (f64, f64) {
    check_h(s, seed, 1e-4)
}

fn check_h(s: &Shell, seed: u64, h: f64) -> (f64, f64) {
    let n = s.x.len();
    let mut g = vec![0.0; n];
    energy_grad(s, &s.x, &mut g);
    let mut jac = VolumeJacobian::new(s);
    let mut vols = vec![0.0; s.n_cells()];
    volumes_jacobian(s, &s.x, &mut jac, &mut vols);
    let gscale = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let jscale = jac.val.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut rng = SplitMix64::new(seed);
    let (mut err_e, mut err_v) = (0.0f64, 0.0f64);
    for _ in 0..60 {
        let i = (rng.next_u64() % n as u64) as usize;
        let at = |d: f64| {
            let mut x = s.x.clone();
            x[i] += d;
            x
        };
        let (xp2, xp, xm, xm2) = (at(2.0 * h), at(h), at(-h), at(-2.0 * h));
        // Fourth-order central differences: truncation ~h⁴, round-off ~ε|E|/h.
        let fd4 = |f: &dyn Fn(&[f64]) -> f64| {
            (-f(&xp2) + 8.0 * f(&xp) - 8.0 * f(&xm) + f(&xm2)) / (12.0 * h)
        };
        let fd = fd4(&|x| energy(s, x));
        err_e = err_e.max((fd - g[i]).abs() / gscale);
        let (vp2, vp, vm, vm2) = (
            volumes_at(s, &xp2),
            volumes_at(s, &xp),
            volumes_at(s, &xm),
            volumes_at(s, &xm2),
        );
        // Analytic ∂V_c/∂x_i for every cell that touches vertex i / 3.
        let (v, a) = (i / 3, i % 3);
        let mut analytic = vec![0.0; s.n_cells()];
        for c in 0..s.n_cells() {
            for e in jac.offset[c]..jac.offset[c + 1] {
                if jac.vert[e] == v {
                    analytic[c] += jac.val[e][a];
                }
            }
        }
        for c in 0..s.n_cells() {
            let fdv = (-vp2[c] + 8.0 * vp[c] - 8.0 * vm[c] + vm2[c]) / (12.0 * h);
            err_v = err_v.max((fdv - analytic[c]).abs() / jscale);
        }
    }
    (err_e, err_v)
}

#[test]
fn gradients_match_finite_differences_ck() {
    for (t1, t2, seed) in [(2, 0, 1u64), (2, 1, 2), (3, 3, 3)] {
        let s = perturbed(caspar_klug(t1, t2, 0.9, 0.9).unwrap(), seed, 0.05);
        for h in [1e-3, 1e-4, 1e-5] {
            let (ee, ev) = check_h(&s, seed + 100, h);
            println!("  h = {h:.0e}: {ee:.2e} {ev:.2e}");
        }
        let (ee, ev) = check(&s, seed + 100);
        println!(
            "CK ({t1},{t2}): energy gradient rel err {ee:.2e}, volume gradient rel err {ev:.2e}"
        );
        assert!(ee < 1e-7, "energy gradient error {ee}");
        assert!(ev < 1e-7, "volume gradient error {ev}");
    }
}

#[test]
fn gradients_match_finite_differences_random() {
    let s = perturbed(random_shell(60, 7, 1.2, 0.7).unwrap(), 9, 0.05);
    for h in [1e-3, 1e-4, 1e-5, 1e-6] {
        let (ee, ev) = check_h(&s, 11, h);
        println!("  h = {h:.0e}: {ee:.2e} {ev:.2e}");
    }
    // Short Voronoi edges make the area function stiff: a smaller step keeps truncation down.
    let (ee, ev) = check_h(&s, 11, 1e-5);
    println!("random 60: energy gradient rel err {ee:.2e}, volume gradient rel err {ev:.2e}");
    assert!(ee < 1e-7 && ev < 1e-7, "errors {ee} {ev}");
}

/// The comparison must be able to fail: a gradient off by 1e-6 relative in one coordinate is seen.
#[test]
fn gradient_check_detects_errors() {
    let s = perturbed(caspar_klug(2, 0, 0.9, 0.9).unwrap(), 5, 0.05);
    let mut g = vec![0.0; s.x.len()];
    energy_grad(&s, &s.x, &mut g);
    let (h, i) = (1e-4, 17);
    let at = |d: f64| {
        let mut x = s.x.clone();
        x[i] += d;
        energy(&s, &x)
    };
    let fd = (-at(2.0 * h) + 8.0 * at(h) - 8.0 * at(-h) + at(-2.0 * h)) / (12.0 * h);
    assert!((fd - g[i]).abs() / g[i].abs() < 1e-7);
    assert!((fd - g[i] * (1.0 + 1e-6)).abs() / g[i].abs() > 1e-7);
}
