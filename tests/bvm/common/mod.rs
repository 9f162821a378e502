//! Shared BVM test fixtures.
#![allow(dead_code)]

use bubbly::bvm::mesh::{Body, BodyKind, BvmMesh, FaceKind, Polygon};

/// Unit cube (volume 1), faces counter-clockwise from outside.
pub fn cube_corners(offset: f64) -> (Vec<f64>, Vec<Vec<usize>>) {
    let mut x = Vec::new();
    for i in 0..8 {
        x.push((i & 1) as f64 - 0.5 + offset);
        x.push(((i >> 1) & 1) as f64 - 0.5);
        x.push(((i >> 2) & 1) as f64 - 0.5);
    }
    let faces = vec![
        vec![0, 2, 3, 1], // z = -1/2
        vec![4, 5, 7, 6], // z = +1/2
        vec![0, 1, 5, 4], // y = -1/2
        vec![2, 6, 7, 3], // y = +1/2
        vec![0, 4, 6, 2], // x = -1/2
        vec![1, 3, 7, 5], // x = +1/2
    ];
    (x, faces)
}

pub fn cube(gamma: f64) -> BvmMesh {
    let (x, faces) = cube_corners(0.0);
    let polys = faces
        .into_iter()
        .map(|corners| Polygon {
            kind: FaceKind::Basal,
            cells: [Some(0), None],
            bodies: [Some(0), None],
            corners,
            tension: gamma,
            flat: false,
            kappa: None,
        })
        .collect();
    BvmMesh::from_polygons(
        x,
        8,
        polys,
        vec![Body {
            kind: BodyKind::Cell(0),
            target: 1.0,
        }],
    )
    .unwrap()
}

/// A (1,1) shell (32 cells) with optional lumen (V/V_VM = 1.3), cell 0's tensions changed, bending
/// κ_if and line tension τ, refined `refine` times, and every vertex moved off its flat position by
/// up to ±0.015 (seeded) so that interfaces curve and bending is non-zero.
pub fn perturbed_1_1(kappa: f64, tau: f64, lumen: bool, refine: usize, seed: u64) -> BvmMesh {
    let shell = bubbly::shell::caspar_klug(1, 1, 0.9, 0.8).unwrap();
    let mut m = BvmMesh::from_shell(&shell).unwrap();
    if lumen {
        m.add_lumen(1.3).unwrap();
    }
    m.set_cell_tensions(0, 0.7, 1.1).unwrap();
    m.set_kappa(kappa).unwrap();
    m.set_line_tension(tau).unwrap();
    for _ in 0..refine {
        m.refine();
    }
    let mut rng = bubbly::shell::build::SplitMix64::new(seed);
    for v in m.x.iter_mut() {
        *v += 0.03 * (rng.uniform() - 0.5);
    }
    m
}

/// Γ (36π)^{1/3}: the energy of a sphere of volume 1 with surface tension Γ.
pub fn sphere_energy(gamma: f64) -> f64 {
    gamma * (36.0 * std::f64::consts::PI).powf(1.0 / 3.0)
}

/// Checks a one-cell refinement ladder against the sphere: every level converged and above the
/// sphere (isoperimetric inequality), and h² convergence (successive error ratios in 3.3–4.7
/// from level 2 on). Prints each level; returns the energies.
pub fn check_sphere_ladder(reps: &[bubbly::bvm::minimise::BvmReport], gamma: f64) -> Vec<f64> {
    let sphere = sphere_energy(gamma);
    for r in reps {
        println!(
            "level {}: E = {:.12}, E - sphere = {:.3e}, iterations {}, |p| {:.1e}, max|dV| {:.1e}, {:.2}s",
            r.level,
            r.energy,
            r.energy - sphere,
            r.iterations,
            r.grad_norm,
            r.max_volume_error,
            r.wall_seconds
        );
        assert!(r.converged(), "level {}: {}", r.level, r.termination);
        assert!(r.max_volume_error <= 1e-10);
        assert!(r.energy > sphere);
    }
    let e: Vec<f64> = reps.iter().map(|r| r.energy).collect();
    let err: Vec<f64> = e.iter().map(|v| v - sphere).collect();
    for l in 2..err.len() {
        let ratio = err[l - 1] / err[l];
        println!("error ratio level {}/{}: {ratio:.3}", l - 1, l);
        assert!((3.3..4.7).contains(&ratio), "ratio {ratio} at level {l}");
    }
    e
}

/// Level 0 of the BVM from the Caspar–Klug (t1, t2) shell at Γ_a = Γ_b = `gamma`, relaxed as a VM
/// first (which must converge).
pub fn relaxed_ck(t1: u32, t2: u32, gamma: f64) -> BvmMesh {
    let mut s = bubbly::shell::caspar_klug(t1, t2, gamma, gamma).unwrap();
    let r = bubbly::shell::minimise(&mut s, &bubbly::constrained::SolverOptions::vm()).unwrap();
    assert!(r.converged(), "VM start: {}", r.termination);
    BvmMesh::from_shell(&s).unwrap()
}

/// The environment variable `name` parsed (measurement settings), or `default` if unset.
pub fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T
where
    T::Err: std::fmt::Debug,
{
    std::env::var(name).map_or(default, |s| s.parse().unwrap())
}

/// ∇(E − Σ_b λ_b V_b) at x: the gradient whose differences the Hessian tests compare with.
pub fn lagrangian_gradient(
    ev: &bubbly::bvm::energy::Evaluator,
    m: &BvmMesh,
    lambda: &[f64],
    x: &[f64],
) -> Vec<f64> {
    let nb = m.bodies.len();
    let mut g = vec![0.0; x.len()];
    ev.energy(m, x, Some(&mut g));
    let mut vols = vec![0.0; nb];
    let mut jac = vec![[0.0; 3]; ev.jac_vert.len()];
    ev.volumes(m, x, &mut vols, Some(&mut jac));
    for b in 0..nb {
        for e in ev.jac_off[b]..ev.jac_off[b + 1] {
            for a in 0..3 {
                g[3 * ev.jac_vert[e] + a] -= lambda[b] * jac[e][a];
            }
        }
    }
    g
}

/// A (T1,T2) run that converges in the arbiter's way: collapses, the regularised scheme from
/// level 1, Newton falling back to L-BFGS, |p| ≤ 1e-6, iteration limits only.
pub fn converging_spec(t1: u32, gamma: f64, level: usize) -> bubbly::pipeline::RunSpec {
    use bubbly::pipeline::{Method, RunSpec, ShellSpec, Tangential};
    let mut s = RunSpec::new(ShellSpec::CasparKlug { t1, t2: 0 }, gamma, level);
    s.collapses = true;
    s.tangential = Tangential::AverageAll;
    s.method = Method::NewtonOrLbfgs;
    s.tol = 1e-6;
    s.max_iter = 20_000;
    s.max_seconds = None;
    s
}

/// Restore the volumes onto their targets: a minimisation without descent steps (its start
/// projects onto the volume manifold), as the next minimisation after a topology change does.
pub fn restore_volumes(m: &mut BvmMesh) -> bubbly::bvm::minimise::BvmReport {
    bubbly::bvm::minimise::minimise(
        m,
        &bubbly::constrained::SolverOptions {
            max_iter: 0,
            ..bubbly::constrained::SolverOptions::bvm()
        },
    )
    .unwrap()
}

/// Facet, interior and junction invariants the energy, Hessian, refine and io rely on.
pub fn check_valid(m: &BvmMesh) {
    let nv = m.n_vertices();
    assert_eq!(m.interior_of.len(), nv);
    let mut used = vec![false; nv];
    let mut edges = std::collections::HashSet::new();
    for f in &m.facets {
        assert!(f.poly < m.polygons.len());
        let [a, b, c] = f.v;
        assert!(a < nv && b < nv && c < nv && a != b && b != c && c != a);
        for v in f.v {
            used[v] = true;
            if let Some(p) = m.interior_of[v] {
                assert_eq!(
                    p, f.poly,
                    "interior vertex {v} in a facet of another polygon"
                );
            }
        }
        for (p, q) in [(a, b), (b, c), (c, a)] {
            edges.insert((p.min(q), p.max(q)));
        }
    }
    assert!(used.iter().all(|&u| u), "orphan vertex");
    for &([a, b], _) in &m.junctions {
        assert!(
            edges.contains(&(a.min(b), a.max(b))),
            "junction {a}-{b} is no facet edge"
        );
        assert!(m.interior_of[a].is_none() && m.interior_of[b].is_none());
    }
    for p in &m.polygons {
        assert!(p.corners.len() >= 3);
        assert!(
            p.corners
                .iter()
                .all(|&v| v < nv && m.interior_of[v].is_none())
        );
    }
}

/// Whether every body is closed and consistently oriented: each edge of its facets is used by
/// exactly two of them, once in each direction.
pub fn closed(m: &BvmMesh) -> bool {
    (0..m.bodies.len()).all(|b| {
        let mut count: std::collections::HashMap<(usize, usize), (i64, usize)> =
            std::collections::HashMap::new();
        for f in &m.facets {
            let pb = m.polygons[f.poly].bodies;
            let s = if pb[0] == Some(b) {
                1
            } else if pb[1] == Some(b) {
                -1
            } else {
                continue;
            };
            for k in 0..3 {
                let (u, v) = (f.v[k], f.v[(k + 1) % 3]);
                let e = count.entry((u.min(v), u.max(v))).or_default();
                e.0 += if u < v { s } else { -s };
                e.1 += 1;
            }
        }
        count
            .values()
            .all(|&(signed, times)| signed == 0 && times == 2)
    })
}
