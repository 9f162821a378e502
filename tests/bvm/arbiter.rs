//! The arbiter's pentagon quantities (`examples/bvm_arbiter.rs`) against an independent computation
//! on the mesh: face areas summed by hand over each polygon's facets, and δ/2 from each lateral
//! face's least-squares plane (found by inverse iteration, not the library's eigensolver) against
//! the radial axis through the pentagon (a Caspar–Klug pentagon sits on a fivefold axis of the
//! shell, so that axis is its apico-basal one), with the area-weighted face normals beside it.

use bubbly::bvm::mesh::FaceKind;
use bubbly::pipeline::{CellSet, RunOptions, run_observed};
use nalgebra::{Matrix3, Vector3};

/// The unit normal of the least-squares plane through `pts`: the covariance's smallest
/// eigenvector, by inverse iteration from `start`.
fn plane_normal(pts: &[[f64; 3]], start: [f64; 3]) -> [f64; 3] {
    let n = pts.len() as f64;
    let m: [f64; 3] = std::array::from_fn(|k| pts.iter().map(|p| p[k]).sum::<f64>() / n);
    let mut c = Matrix3::<f64>::zeros();
    for p in pts {
        let d = Vector3::new(p[0] - m[0], p[1] - m[1], p[2] - m[2]);
        c += d * d.transpose();
    }
    // Exactly coplanar points (a flat face whose luminal edge shut: a triangle with its fan
    // centre and straight-edge points) have a singular covariance: their plane is `start`'s.
    let Some(inv) = c.try_inverse() else {
        let l = (start[0] * start[0] + start[1] * start[1] + start[2] * start[2]).sqrt();
        return start.map(|v| v / l);
    };
    let mut v = Vector3::new(start[0], start[1], start[2]).normalize();
    for _ in 0..200 {
        v = (inv * v).normalize();
    }
    [v[0], v[1], v[2]]
}

fn cross(u: [f64; 3], w: [f64; 3]) -> [f64; 3] {
    [
        u[1] * w[2] - u[2] * w[1],
        u[2] * w[0] - u[0] * w[2],
        u[0] * w[1] - u[1] * w[0],
    ]
}

#[test]
fn pentagon_areas_and_opening_angle_match_a_hand_computation() {
    pentagon_against_hand(CellSet::None);
}

/// The arbiter's model (a): the hexagons flat, the pentagons curved (their lateral faces flat too,
/// as faces shared with flat cells).
#[test]
fn flat_hexagons_pentagon_matches_a_hand_computation() {
    pentagon_against_hand(CellSet::Hexagons);
}

fn pentagon_against_hand(flat: CellSet) {
    let mut s = crate::common::converging_spec(2, 0.9, 1);
    s.flat = flat;
    let run = run_observed(&s, &RunOptions::default(), &mut |_| {}).unwrap();
    assert!(run.result.converged, "{}", run.result.message);
    let m = &run.mesh;
    let p = |v: usize| [m.x[3 * v], m.x[3 * v + 1], m.x[3 * v + 2]];
    let nv = m.n_vertices() as f64;
    let centre: [f64; 3] =
        std::array::from_fn(|k| (0..m.n_vertices()).map(|v| p(v)[k]).sum::<f64>() / nv);
    // Per polygon: area (½|cross| summed), area-weighted normal, area-weighted centroid.
    let np = m.polygons.len();
    let (mut area, mut nrm, mut cen) = (vec![0.0; np], vec![[0.0; 3]; np], vec![[0.0; 3]; np]);
    for f in &m.facets {
        let [a, b, c] = f.v.map(p);
        let n = cross(
            std::array::from_fn(|k| b[k] - a[k]),
            std::array::from_fn(|k| c[k] - a[k]),
        );
        let ar = 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        area[f.poly] += ar;
        for k in 0..3 {
            nrm[f.poly][k] += 0.5 * n[k];
            cen[f.poly][k] += ar * (a[k] + b[k] + c[k]) / 3.0;
        }
    }
    for q in 0..np {
        for k in 0..3 {
            cen[q][k] /= area[q];
        }
    }
    let cell = run
        .measure
        .cells
        .iter()
        .position(|c| c.neighbours == 5)
        .unwrap();
    let face = |kind: FaceKind| {
        (0..np).find(|&q| m.polygons[q].kind == kind && m.polygons[q].cells[0] == Some(cell))
    };
    let ba = face(FaceKind::Basal).expect("the outer face");
    let got = &run.measure.cells[cell];
    assert!((got.basal_area - area[ba]).abs() <= 1e-12 * area[ba]);
    // A luminal face that shut was contracted away: it measures 0 (the flat-hexagons shell's
    // pentagons at Γ = 0.9); one that stayed is its facets' sum.
    let ap = match face(FaceKind::Apical) {
        Some(ap) => {
            assert!((got.apical_area - area[ap]).abs() <= 1e-12 * area[ap]);
            ap
        }
        None => {
            assert_eq!(got.apical_area, 0.0);
            ba
        }
    };
    // A point inside the cell: between the luminal and outer faces' centroids, or, with the
    // luminal face shut, between the outer face and the mean of the lateral faces' corners.
    let ap_centre = if ap == ba {
        let vs: Vec<usize> = m
            .facets
            .iter()
            .filter(|f| {
                let p = &m.polygons[f.poly];
                p.kind == FaceKind::Lateral && p.cells.contains(&Some(cell))
            })
            .flat_map(|f| f.v)
            .collect();
        let k = vs.len() as f64;
        std::array::from_fn(|a| vs.iter().map(|&v| p(v)[a]).sum::<f64>() / k)
    } else {
        cen[ap]
    };
    // The radial axis through the pentagon's outer face.
    let r: [f64; 3] = std::array::from_fn(|k| cen[ba][k] - centre[k]);
    let rl = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let mid: [f64; 3] = std::array::from_fn(|k| 0.5 * (ap_centre[k] + cen[ba][k]));
    // δ/2 of a face with unit normal n (either sign): asin(n_in · r̂), n_in pointing into the cell.
    let tilt = |n: [f64; 3], q: usize| {
        let nl = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let to_cell: [f64; 3] = std::array::from_fn(|k| mid[k] - cen[q][k]);
        let s = if (0..3).map(|k| n[k] * to_cell[k]).sum::<f64>() < 0.0 {
            -1.0
        } else {
            1.0
        };
        (s * (0..3).map(|k| n[k] * r[k]).sum::<f64>() / (nl * rl))
            .asin()
            .to_degrees()
    };
    let (mut fit, mut weighted) = (Vec::new(), Vec::new());
    for q in 0..np {
        let poly = &m.polygons[q];
        if poly.kind != FaceKind::Lateral || !poly.cells.contains(&Some(cell)) {
            continue;
        }
        let mut vs: Vec<usize> = m
            .facets
            .iter()
            .filter(|f| f.poly == q)
            .flat_map(|f| f.v)
            .collect();
        vs.sort_unstable();
        vs.dedup();
        let pts: Vec<[f64; 3]> = vs.into_iter().map(p).collect();
        fit.push(tilt(plane_normal(&pts, nrm[q]), q));
        weighted.push(tilt(nrm[q], q));
    }
    assert_eq!(fit.len(), 5);
    let hand = fit.iter().sum::<f64>() / 5.0;
    let measured = got.half_angle.to_degrees();
    assert!(
        (measured - hand).abs() < 1e-6,
        "measured δ/2 = {measured}°, by hand {hand}° (faces {fit:?})"
    );
    // Another reading of a curved face's tilt (its area-weighted normal) lies within half a
    // degree: the definition's spread, far below the differences the arbiter reports.
    let other = weighted.iter().sum::<f64>() / 5.0;
    assert!((other - hand).abs() < 0.5, "{other}° against {hand}°");
    assert!(hand > 1.0, "the pentagon opens outward at Γ = 0.9: {hand}°");
}
