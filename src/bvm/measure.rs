//! Measurements of a BVM shell, as for the VM shells (SPEC.md "Discrete shells"), on the curved
//! triangulated interfaces: face centroids are area-weighted over a face's triangles, the
//! apico-basal axis runs from the apical to the basal centroid, and each lateral face's normal is
//! the PCA normal of all its points (corners, junction and interior points), oriented into the cell;
//! δ/2 = asin(n_in · axis), averaged over the cell's lateral faces (> 0: the cell widens outward).

use super::energy::cell_areas;
use super::mesh::{BvmMesh, FaceKind};
use crate::geom::{V3, at, dot, norm, sub, tri_area_grad};
use crate::shell::measure::{pca_normal, summarise};

/// Per-cell measurements: the VM shells' type (the same quantities, measured on the BVM's facets).
pub use crate::shell::measure::CellMeasure as BvmCellMeasure;

/// Whole-shell measurements: the VM shells' type.
pub use crate::shell::measure::ShellMeasure as BvmMeasure;

/// Measure every cell of `mesh` and summarise by neighbour class.
pub fn measure(mesh: &BvmMesh) -> BvmMeasure {
    let x = &mesh.x;
    let nc = mesh.n_cells();
    let np = mesh.polygons.len();
    // Area-weighted centroid and area of each polygon; points of each polygon.
    let mut cen = vec![[0.0; 3]; np];
    let mut area = vec![0.0; np];
    let mut pts: Vec<Vec<usize>> = vec![Vec::new(); np];
    for f in &mesh.facets {
        let q = [at(x, f.v[0]), at(x, f.v[1]), at(x, f.v[2])];
        let (a, _) = tri_area_grad(q);
        for k in 0..3 {
            for c in 0..3 {
                cen[f.poly][c] += a * q[k][c] / 3.0;
            }
            pts[f.poly].push(f.v[k]);
        }
        area[f.poly] += a;
    }
    for i in 0..np {
        if area[i] > 0.0 {
            for c in 0..3 {
                cen[i][c] /= area[i];
            }
        }
        pts[i].sort_unstable();
        pts[i].dedup();
    }
    let mut ap = vec![None; nc];
    let mut ba = vec![None; nc];
    for (i, poly) in mesh.polygons.iter().enumerate() {
        match poly.kind {
            FaceKind::Apical => ap[poly.cells[0].unwrap()] = Some(cen[i]),
            FaceKind::Basal => ba[poly.cells[0].unwrap()] = Some(cen[i]),
            FaceKind::Lateral => {}
        }
    }
    // A face contracted to a point (crate::bvm::collapse): the point is the cell's lateral corners
    // off its other face, all merged into one.
    let ap = apex_fallback(mesh, ap, FaceKind::Basal);
    let ba = apex_fallback(mesh, ba, FaceKind::Apical);
    let mut sum_angle = vec![0.0; nc];
    let mut n_lat = vec![0usize; nc];
    let centre: Vec<V3> = (0..nc)
        .map(|c| std::array::from_fn(|k| 0.5 * (ap[c][k] + ba[c][k])))
        .collect();
    for (i, poly) in mesh.polygons.iter().enumerate() {
        if poly.kind != FaceKind::Lateral {
            continue;
        }
        let q: Vec<V3> = pts[i].iter().map(|&v| at(x, v)).collect();
        let nrm = pca_normal(&q);
        for c in poly.cells.into_iter().flatten() {
            let to_c = sub(centre[c], cen[i]);
            let s = if dot(nrm, to_c) < 0.0 { -1.0 } else { 1.0 };
            let axis = sub(ba[c], ap[c]);
            let l = norm(axis).max(1e-300);
            let d = s * dot(nrm, axis) / l;
            sum_angle[c] += d.clamp(-1.0, 1.0).asin();
            n_lat[c] += 1;
        }
    }
    let areas = cell_areas(mesh, x);
    let nb = mesh.neighbours();
    let mut shell_c = [0.0; 3];
    for c in &centre {
        for k in 0..3 {
            shell_c[k] += c[k] / nc as f64;
        }
    }
    let cells: Vec<BvmCellMeasure> = (0..nc)
        .map(|c| {
            let h = sub(ba[c], ap[c]);
            let r = sub(centre[c], shell_c);
            BvmCellMeasure {
                neighbours: nb[c],
                apical_area: areas[c][0],
                basal_area: areas[c][1],
                height: norm(h),
                half_angle: sum_angle[c] / n_lat[c].max(1) as f64,
                radius: norm(r),
            }
        })
        .collect();
    summarise(cells)
}

/// `face[c]`, or where cell c has no such face (it was contracted to a point), the mean of the
/// corners of c's lateral faces that are not corners of c's `other` face.
fn apex_fallback(mesh: &BvmMesh, face: Vec<Option<V3>>, other: FaceKind) -> Vec<V3> {
    let mut other_corners: Vec<Vec<usize>> = vec![Vec::new(); face.len()];
    for poly in &mesh.polygons {
        if poly.kind == other {
            other_corners[poly.cells[0].unwrap()] = poly.corners.clone();
        }
    }
    let mut out = Vec::with_capacity(face.len());
    for (c, f) in face.into_iter().enumerate() {
        out.push(f.unwrap_or_else(|| {
            let mut vs: Vec<usize> = mesh
                .polygons
                .iter()
                .filter(|p| p.kind == FaceKind::Lateral && p.cells.contains(&Some(c)))
                .flat_map(|p| p.corners.iter().copied())
                .filter(|v| !other_corners[c].contains(v))
                .collect();
            vs.sort_unstable();
            vs.dedup();
            let mut m = [0.0; 3];
            for &v in &vs {
                for k in 0..3 {
                    m[k] += mesh.x[3 * v + k] / vs.len().max(1) as f64;
                }
            }
            m
        }));
    }
    out
}
