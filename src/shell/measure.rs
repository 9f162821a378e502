//! Measurements of a shell (SPEC.md "Discrete shells"): neighbour numbers, opening angles from a PCA
//! of each lateral face, apical/basal areas, heights, asphericity, and statistics per class (the
//! one [`class_stats`], the BVM's and the pipeline's too).

use super::energy::face_area;
use super::mesh::Shell;
use crate::geom::{V3, add, dot, norm, scale, sub};
use nalgebra::{Matrix3, SymmetricEigen};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Per-cell measurements.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CellMeasure {
    pub neighbours: usize,
    pub apical_area: f64,
    pub basal_area: f64,
    /// Distance between apical and basal face centroids (corner means).
    pub height: f64,
    /// Opening half-angle δ/2 in radians, averaged over the cell's lateral faces; > 0 when the cell
    /// widens from apical (luminal) to basal. Written in degrees, as `half_angle_deg`, like every
    /// angle bubbly outputs.
    #[serde(rename = "half_angle_deg", serialize_with = "degrees")]
    pub half_angle: f64,
    /// Distance of the cell centre (mean of apical and basal centroids) from the shell centre.
    pub radius: f64,
}

fn degrees<S: serde::Serializer>(rad: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(rad.to_degrees())
}

/// Statistics of one neighbour class: the one summary of the VM's and the BVM's cells and of a
/// pipeline result's rows ([`class_stats`] of [`CellRow`]s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassStats {
    pub neighbours: usize,
    pub count: usize,
    pub half_angle_deg_mean: f64,
    /// Population standard deviation.
    pub half_angle_deg_std: f64,
    pub half_angle_deg_min: f64,
    pub half_angle_deg_max: f64,
    /// 5 % and 95 % quantiles ([`quantile`]).
    pub half_angle_deg_q05: f64,
    pub half_angle_deg_q95: f64,
    /// Mean over the class of A_apical / A_basal.
    pub area_ratio_mean: f64,
    pub apical_area_mean: f64,
    pub basal_area_mean: f64,
    pub height_mean: f64,
}

/// One cell's measurements, degrees for the angle: a pipeline result's rows and what
/// [`class_stats`] reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellRow {
    pub neighbours: usize,
    pub half_angle_deg: f64,
    /// Luminal (apical) and outer (basal) interface areas.
    pub apical_area: f64,
    pub basal_area: f64,
    pub height: f64,
    pub radius: f64,
}

impl From<&CellMeasure> for CellRow {
    fn from(c: &CellMeasure) -> Self {
        Self {
            neighbours: c.neighbours,
            half_angle_deg: c.half_angle.to_degrees(),
            apical_area: c.apical_area,
            basal_area: c.basal_area,
            height: c.height,
            radius: c.radius,
        }
    }
}

/// Statistics per neighbour class, classes in increasing neighbour number; every mean sums its
/// class's cells in their order.
pub fn class_stats(cells: &[CellRow]) -> Vec<ClassStats> {
    let mut by: BTreeMap<usize, Vec<&CellRow>> = BTreeMap::new();
    for c in cells {
        by.entry(c.neighbours).or_default().push(c);
    }
    by.into_iter()
        .map(|(n, cs)| {
            let k = cs.len() as f64;
            let mean = |f: &dyn Fn(&CellRow) -> f64| cs.iter().map(|c| f(c)).sum::<f64>() / k;
            let deg: Vec<f64> = cs.iter().map(|c| c.half_angle_deg).collect();
            let ang_mean = deg.iter().sum::<f64>() / k;
            let ang_var = deg.iter().map(|d| (d - ang_mean).powi(2)).sum::<f64>() / k;
            let mut sorted = deg;
            sorted.sort_by(f64::total_cmp);
            ClassStats {
                neighbours: n,
                count: cs.len(),
                half_angle_deg_mean: ang_mean,
                half_angle_deg_std: ang_var.sqrt(),
                half_angle_deg_min: sorted[0],
                half_angle_deg_max: sorted[sorted.len() - 1],
                half_angle_deg_q05: quantile(&sorted, 0.05),
                half_angle_deg_q95: quantile(&sorted, 0.95),
                area_ratio_mean: mean(&|c| c.apical_area / c.basal_area.max(1e-300)),
                apical_area_mean: mean(&|c| c.apical_area),
                basal_area_mean: mean(&|c| c.basal_area),
                height_mean: mean(&|c| c.height),
            }
        })
        .collect()
}

/// Linear-interpolation quantile of sorted data (q in [0, 1]).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let t = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (i, f) = (t.floor() as usize, t.fract());
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

/// Whole-shell measurements (of either model: [`crate::bvm::measure::BvmMeasure`] is this type).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShellMeasure {
    pub cells: Vec<CellMeasure>,
    pub classes: Vec<ClassStats>,
    /// α = ⟨(R − ⟨R⟩)²⟩ / ⟨R²⟩.
    pub asphericity: f64,
    pub mean_radius: f64,
}

fn centroid(shell: &Shell, verts: &[usize]) -> V3 {
    let mut m = [0.0; 3];
    for &v in verts {
        m = add(m, shell.pos(v));
    }
    scale(m, 1.0 / verts.len() as f64)
}

/// Unit normal of the best-fit plane of `pts` (eigenvector of the smallest covariance eigenvalue).
pub fn pca_normal(pts: &[V3]) -> V3 {
    let n = pts.len() as f64;
    let mut m = [0.0; 3];
    for p in pts {
        m = add(m, *p);
    }
    m = scale(m, 1.0 / n);
    let mut c = Matrix3::<f64>::zeros();
    for p in pts {
        let d = sub(*p, m);
        for i in 0..3 {
            for j in 0..3 {
                c[(i, j)] += d[i] * d[j];
            }
        }
    }
    let eig = SymmetricEigen::new(c);
    let mut imin = 0;
    for i in 1..3 {
        if eig.eigenvalues[i] < eig.eigenvalues[imin] {
            imin = i;
        }
    }
    let v = eig.eigenvectors.column(imin);
    [v[0], v[1], v[2]]
}

/// Measure every cell and summarise by class.
pub fn measure(shell: &Shell) -> ShellMeasure {
    let n = shell.n_cells();
    let mut centres = Vec::with_capacity(n);
    let mut cells = Vec::with_capacity(n);
    let mut shell_centre = [0.0; 3];
    let mut pre = Vec::with_capacity(n);
    for c in 0..n {
        let poly = &shell.cells[c];
        let ap: Vec<usize> = poly.iter().map(|&j| shell.apical(j)).collect();
        let ba: Vec<usize> = poly.iter().map(|&j| shell.basal(j)).collect();
        let ca = centroid(shell, &ap);
        let cb = centroid(shell, &ba);
        let cc = scale(add(ca, cb), 0.5);
        shell_centre = add(shell_centre, cc);
        centres.push(cc);
        let axis = sub(cb, ca);
        let height = norm(axis);
        let axis_u = scale(axis, 1.0 / height.max(1e-300));
        let k = poly.len();
        let mut sum_angle = 0.0;
        for i in 0..k {
            let q = shell.lateral_quad(poly[i], poly[(i + 1) % k]);
            let pts: Vec<V3> = q.iter().map(|&v| shell.pos(v)).collect();
            let mut nrm = pca_normal(&pts);
            let fc = scale(add(add(pts[0], pts[1]), add(pts[2], pts[3])), 0.25);
            if dot(nrm, sub(cc, fc)) < 0.0 {
                nrm = scale(nrm, -1.0);
            }
            // δ/2 = π/2 − φ with cos φ = n_in · axis, i.e. δ/2 = asin(n_in · axis).
            sum_angle += dot(nrm, axis_u).clamp(-1.0, 1.0).asin();
        }
        pre.push((
            k,
            face_area(&shell.x, &ap, 1.0, None),
            face_area(&shell.x, &ba, 1.0, None),
            height,
            sum_angle / k as f64,
        ));
    }
    shell_centre = scale(shell_centre, 1.0 / n as f64);
    for (c, (k, aa, ab, h, ang)) in pre.into_iter().enumerate() {
        let r = norm(sub(centres[c], shell_centre));
        cells.push(CellMeasure {
            neighbours: k,
            apical_area: aa,
            basal_area: ab,
            height: h,
            half_angle: ang,
            radius: r,
        });
    }
    summarise(cells)
}

/// The whole-shell numbers of measured cells (each `radius` from the shell's centre): the
/// asphericity, the mean radius and the per-class statistics. Both models' measurements end here.
pub fn summarise(cells: Vec<CellMeasure>) -> ShellMeasure {
    let n = cells.len() as f64;
    let r_mean = cells.iter().map(|c| c.radius).sum::<f64>() / n;
    let r2_mean = cells.iter().map(|c| c.radius * c.radius).sum::<f64>() / n;
    let var = cells
        .iter()
        .map(|c| (c.radius - r_mean).powi(2))
        .sum::<f64>()
        / n;
    let classes = class_stats(&cells.iter().map(CellRow::from).collect::<Vec<_>>());
    ShellMeasure {
        cells,
        classes,
        asphericity: var / r2_mean,
        mean_radius: r_mean,
    }
}

impl ShellMeasure {
    /// Statistics of the class with `n` neighbours, if present.
    pub fn class(&self, n: usize) -> Option<&ClassStats> {
        self.classes.iter().find(|c| c.neighbours == n)
    }
}
