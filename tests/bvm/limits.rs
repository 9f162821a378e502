//! Exact limits of the BVM: one free cell (a unit cube, every face tension Γ) relaxes towards the
//! sphere of volume 1, E → Γ (36π)^{1/3}, with errors shrinking ~4× per refinement (h²), and the
//! Richardson extrapolation beating the finest level; two equal cells sharing a face tend to the
//! symmetric double bubble. Volumes stay at their targets throughout.

use crate::common as bvm_common;

use bubbly::bvm::energy::cell_areas;
use bubbly::bvm::ladder::{LadderOptions, Tangential, ladder};
use bubbly::bvm::mesh::{Body, BodyKind, BvmMesh, FaceKind, Polygon};
use bubbly::bvm::minimise::richardson;
use bubbly::constrained::SolverOptions;
use bvm_common::{check_sphere_ladder, cube, cube_corners, sphere_energy};

#[test]
fn one_free_cell_tends_to_the_sphere_with_h2_convergence() {
    let gamma = 0.9;
    let mut m = cube(gamma);
    let opts = SolverOptions {
        tol: 1e-9,
        ..Default::default()
    };
    let reps = ladder(&mut m, 4, &LadderOptions::new(Tangential::Free, opts)).unwrap();
    let e = check_sphere_ladder(&reps, gamma);
    let sphere = sphere_energy(gamma);
    // Monotone decrease towards the sphere.
    for w in e.windows(2) {
        assert!(w[1] < w[0]);
    }
    let err: Vec<f64> = e.iter().map(|v| v - sphere).collect();
    let rich = richardson(&e);
    let ext = rich.extrapolated.unwrap();
    let est = rich.error_estimate.unwrap();
    println!(
        "Richardson: E_inf = {ext:.10}, error {:.3e} (estimate {est:.3e}), finest level error {:.3e}",
        ext - sphere,
        err[err.len() - 1]
    );
    assert!((ext - sphere).abs() < 0.1 * err[err.len() - 1]);
    assert!(
        (ext - sphere).abs() <= 3.0 * est,
        "estimate {est} too optimistic"
    );
}

/// Two unit cubes sharing the face x = 1/2; every face tension 1.
fn double_cube() -> BvmMesh {
    let (x0, faces0) = cube_corners(0.0);
    let mut x = x0.clone();
    // Second cube: corners with x-index 0 coincide with the first cube's x-index 1.
    let mut map = [0usize; 8];
    for i in 0..8 {
        if i & 1 == 0 {
            map[i] = i + 1;
        } else {
            map[i] = 8 + i / 2;
            x.push(x0[3 * i] + 1.0);
            x.push(x0[3 * i + 1]);
            x.push(x0[3 * i + 2]);
        }
    }
    let mut polys = Vec::new();
    for (fi, f) in faces0.iter().enumerate() {
        if fi == 5 {
            // Shared face (x = +1/2 of cube 0): outward for cell 0, inward for cell 1.
            polys.push(Polygon {
                kind: FaceKind::Lateral,
                cells: [Some(0), Some(1)],
                bodies: [Some(0), Some(1)],
                corners: f.clone(),
                tension: 1.0,
                flat: false,
                kappa: None,
            });
        } else {
            polys.push(Polygon {
                kind: FaceKind::Basal,
                cells: [Some(0), None],
                bodies: [Some(0), None],
                corners: f.clone(),
                tension: 1.0,
                flat: false,
                kappa: None,
            });
        }
        if fi != 4 {
            polys.push(Polygon {
                kind: FaceKind::Basal,
                cells: [Some(1), None],
                bodies: [Some(1), None],
                corners: f.iter().map(|&v| map[v]).collect(),
                tension: 1.0,
                flat: false,
                kappa: None,
            });
        }
    }
    // Cube 1's x = 1/2 face (fi = 5 mapped) is its outer face; its x = -1/2 face is the shared one.
    let bodies = (0..2)
        .map(|c| Body {
            kind: BodyKind::Cell(c),
            target: 1.0,
        })
        .collect();
    BvmMesh::from_polygons(x, 14, polys, bodies).unwrap()
}

/// The symmetric double bubble of two unit volumes with unit tension: caps are spheres of radius r
/// cut at distance d = r/2 from the centre (120° junction); the wall is a flat disc of radius
/// r sin 60°; one cap region's volume is the sphere less the segment of height r/2:
/// V = 4/3 π r³ − π (r/2)² (3r − r/2)/3.
fn double_bubble_energy() -> f64 {
    let v_unit = 4.0 / 3.0 * std::f64::consts::PI - std::f64::consts::PI * 0.25 * 2.5 / 3.0;
    let r = (1.0 / v_unit).powf(1.0 / 3.0);
    let cap = 4.0 * std::f64::consts::PI * r * r - 2.0 * std::f64::consts::PI * r * (r / 2.0);
    let wall = std::f64::consts::PI * (r * 3f64.sqrt() / 2.0).powi(2);
    2.0 * cap + wall
}

#[test]
fn two_equal_cells_tend_to_the_double_bubble() {
    // Two unit cubes sharing the face x = 1/2; every face tension 1. The symmetric double bubble of
    // two volumes 1: outer caps of radius r and a flat wall, exact energy from the standard
    // construction (three 120° junctions): E = 2 · 2πr²(1 + cos 60°)... computed below.
    let mut m = double_cube();
    let opts = SolverOptions {
        tol: 1e-9,
        ..Default::default()
    };
    let reps = ladder(&mut m, 3, &LadderOptions::new(Tangential::Free, opts)).unwrap();
    let exact = double_bubble_energy();
    let e: Vec<f64> = reps.iter().map(|r| r.energy).collect();
    for r in &reps {
        println!(
            "level {}: E = {:.10}, E - exact = {:.3e}, {} iterations",
            r.level,
            r.energy,
            r.energy - exact,
            r.iterations
        );
        assert!(r.converged(), "{}", r.termination);
        assert!(r.energy > exact);
    }
    let rich = richardson(&e);
    let ext = rich.extrapolated.unwrap();
    println!(
        "double bubble: exact {exact:.10}, Richardson {ext:.10} (error {:.2e}), finest {:.2e}",
        ext - exact,
        e[e.len() - 1] - exact
    );
    assert!((ext - exact).abs() < 0.2 * (e[e.len() - 1] - exact));
    assert!((ext - exact).abs() < 2e-3 * exact);
    // The wall is shared symmetrically: equal outer areas of both cells.
    let a = cell_areas(&m, &m.x);
    assert!((a[0][1] - a[1][1]).abs() < 1e-6 * a[0][1]);
}

/// The regularised discretisation of levels ≥ 2 (tangential averaging + normal Newton,
/// `bubbly::bvm::regularise`) has the same exact limits: one cell → the sphere, two → the double
/// bubble, with h² errors and a Richardson extrapolation better than the finest level.
#[test]
fn regularised_levels_tend_to_the_sphere_and_the_double_bubble() {
    // Free levels 0–1 at tol 1e-9, regularised rounds of at most 8 steps at the same tol.
    let opts = LadderOptions::new(
        Tangential::Average,
        SolverOptions {
            tol: 1e-9,
            ..Default::default()
        },
    );
    let sphere = sphere_energy(0.9);
    for (name, mut m, top, exact) in [
        ("sphere", cube(0.9), 4, sphere),
        ("double bubble", double_cube(), 3, double_bubble_energy()),
    ] {
        let out = ladder(&mut m, top, &opts).unwrap();
        let e: Vec<f64> = out.iter().map(|r| r.energy).collect();
        for (l, r) in out.iter().enumerate() {
            let term = &r.termination;
            println!(
                "{name} level {l}: E - exact = {:.3e}: {term}",
                r.energy - exact
            );
            assert!(term.is_converged(), "{name} level {l}: {term}");
            assert!(r.energy > exact);
        }
        let err: Vec<f64> = e.iter().map(|v| v - exact).collect();
        let ratio = err[top - 1] / err[top];
        let ext = richardson(&e).extrapolated.unwrap();
        println!(
            "{name}: last error ratio {ratio:.3}, Richardson error {:.2e}, finest {:.2e}",
            ext - exact,
            err[top]
        );
        assert!((3.3..4.7).contains(&ratio), "{name}: ratio {ratio}");
        assert!((ext - exact).abs() < 0.2 * err[top], "{name}");
    }
}

/// Both bending schemes on a round sphere: the unit cube's faces refined and every vertex put on
/// the sphere of radius 1 about the centre, where κ/2 ∫ H² dA = 8πκ (H = 2). Junction points
/// carry no bending, so each level misses their share (a band of width ~h along the cube's
/// edges) and the error shrinks about 2× per level; the two schemes tend to the same value.
#[test]
fn both_bending_schemes_tend_to_the_spheres_8_pi_kappa() {
    use bubbly::bvm::BendingScheme;
    use bubbly::bvm::energy::Evaluator;
    let kappa = 0.5;
    let exact = 8.0 * std::f64::consts::PI * kappa;
    let mut errors = Vec::new();
    for level in 2..=5 {
        let mut m = cube(0.0);
        m.set_kappa(kappa).unwrap();
        for _ in 0..level {
            m.refine();
        }
        let n = m.n_vertices();
        let c: [f64; 3] =
            std::array::from_fn(|k| (0..n).map(|v| m.x[3 * v + k]).sum::<f64>() / n as f64);
        for v in 0..n {
            let d: [f64; 3] = std::array::from_fn(|k| m.x[3 * v + k] - c[k]);
            let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            for k in 0..3 {
                m.x[3 * v + k] = c[k] + d[k] / r;
            }
        }
        let e: Vec<f64> = [BendingScheme::StarPerp, BendingScheme::Star]
            .into_iter()
            .map(|s| {
                m.bending_scheme = s;
                Evaluator::new(&m).energy(&m, &m.x, None).bending
            })
            .collect();
        println!(
            "level {level}: star_perp {:.6}, star {:.6}, 8πκ {exact:.6}",
            e[0], e[1]
        );
        errors.push(
            e.iter()
                .map(|v| (v - exact).abs() / exact)
                .collect::<Vec<_>>(),
        );
    }
    for s in 0..2 {
        // Below 8πκ (the missing band), shrinking at every level, within 5% at level 5.
        for w in errors.windows(2) {
            assert!(w[1][s] < 0.7 * w[0][s], "scheme {s}: {errors:?}");
        }
        assert!(errors.last().unwrap()[s] < 0.05, "scheme {s}: {errors:?}");
    }
}
