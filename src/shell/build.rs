//! Shell builders: Caspar–Klug (T1, T2) icosahedral shells and random shells (random sequential
//! adsorption on the sphere + spherical Voronoi). Both go through the same path: unit points on the
//! sphere → convex hull (spherical Delaunay) → dual polygons (cells) → apical/basal radii chosen so
//! the total volume is N (mean cell volume 1) at thickness h̃.

use super::hull::sphere_hull;
use super::mesh::{Shell, check_tension};
use super::{Result, ShellError};
use crate::geom::{cross, dot, normalize, sub};
use crate::params::{Tensions, Tissue};
use std::collections::HashMap;

/// A small deterministic PRNG (SplitMix64): reproducible shells from a seed without pulling in a
/// crate for a few thousand uniform numbers.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x5DEECE66D_u64.wrapping_mul(0x9E3779B97F4A7C15))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Fisher–Yates permutation of 0..n.
    pub fn permutation(&mut self, n: usize) -> Vec<usize> {
        let mut p: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = (self.next_u64() % (i as u64 + 1)) as usize;
            p.swap(i, j);
        }
        p
    }
    /// Uniform point on the unit sphere.
    pub fn sphere_point(&mut self) -> [f64; 3] {
        let z = 2.0 * self.uniform() - 1.0;
        let phi = 2.0 * std::f64::consts::PI * self.uniform();
        let s = (1.0 - z * z).max(0.0).sqrt();
        [s * phi.cos(), s * phi.sin(), z]
    }
}

/// The 12 vertices and 20 outward (counter-clockwise) faces of the unit icosahedron.
fn icosahedron() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let v: Vec<[f64; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&p| normalize(p))
    .collect();
    let mut f = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for tri in f.iter_mut() {
        let (a, b, c) = (v[tri[0]], v[tri[1]], v[tri[2]]);
        let n = cross(sub(b, a), sub(c, a));
        if dot(n, a) < 0.0 {
            tri.swap(1, 2);
        }
    }
    (v, f)
}

/// Unit-sphere points of the Caspar–Klug (h, k) geodesic triangulation: the triangular-lattice points
/// of each icosahedron face's big triangle (0, h e1 + k e2, its 60° rotation), mapped barycentrically
/// onto the face and projected to the sphere; duplicates on shared edges removed.
pub fn caspar_klug_points(h: u32, k: u32) -> Result<Vec<[f64; 3]>> {
    if h == 0 && k == 0 {
        return Err(ShellError::Input(
            "Caspar-Klug indices (0,0) give no shell: need T1 + T2 >= 1".into(),
        ));
    }
    let (hf, kf) = (h as f64, k as f64);
    let s3 = 3f64.sqrt() / 2.0;
    // Lattice basis e1 = (1, 0), e2 = (1/2, √3/2).
    let p1 = [hf + 0.5 * kf, s3 * kf];
    let p2 = [-kf + 0.5 * (hf + kf), s3 * (hf + kf)];
    let det = p1[0] * p2[1] - p1[1] * p2[0];
    let (v, faces) = icosahedron();
    let tcount = (h * h + h * k + k * k) as usize;
    let n_expected = 10 * tcount + 2;
    let mut pts: Vec<[f64; 3]> = Vec::with_capacity(n_expected);
    // Spatial hash for de-duplication (points closer than 1e-9 are the same lattice point).
    let cell = 1e-6;
    let mut seen: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let key = |p: [f64; 3]| {
        [
            (p[0] / cell).floor() as i64,
            (p[1] / cell).floor() as i64,
            (p[2] / cell).floor() as i64,
        ]
    };
    let tol = 1e-7 * (1.0 / (h + k) as f64);
    for f in &faces {
        let (a, b, c) = (v[f[0]], v[f[1]], v[f[2]]);
        for i in -(k as i64)..=(h as i64) {
            for j in 0..=((h + k) as i64) {
                let q = [i as f64 + 0.5 * j as f64, s3 * j as f64];
                let l1 = (q[0] * p2[1] - q[1] * p2[0]) / det;
                let l2 = (p1[0] * q[1] - p1[1] * q[0]) / det;
                let l0 = 1.0 - l1 - l2;
                if l0 < -1e-9 || l1 < -1e-9 || l2 < -1e-9 {
                    continue;
                }
                let p = normalize([
                    l0 * a[0] + l1 * b[0] + l2 * c[0],
                    l0 * a[1] + l1 * b[1] + l2 * c[1],
                    l0 * a[2] + l1 * b[2] + l2 * c[2],
                ]);
                let kk = key(p);
                let mut dup = false;
                'outer: for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            if let Some(list) = seen.get(&[kk[0] + dx, kk[1] + dy, kk[2] + dz]) {
                                for &m in list {
                                    let q = pts[m];
                                    let d = (q[0] - p[0]).powi(2)
                                        + (q[1] - p[1]).powi(2)
                                        + (q[2] - p[2]).powi(2);
                                    if d < tol * tol {
                                        dup = true;
                                        break 'outer;
                                    }
                                }
                            }
                        }
                    }
                }
                if !dup {
                    seen.entry(kk).or_default().push(pts.len());
                    pts.push(p);
                }
            }
        }
    }
    if pts.len() != n_expected {
        return Err(ShellError::Build(format!(
            "Caspar-Klug ({h},{k}) gave {} points, expected 10T+2 = {n_expected}",
            pts.len()
        )));
    }
    Ok(pts)
}

/// Random sequential adsorption of n points on the unit sphere: candidates uniform on the sphere,
/// rejected when closer than d to an accepted point; d is set for a coverage of 0.45 (jamming is
/// ≈ 0.547) and shrunk if adsorption stalls, so the run always ends.
pub fn rsa_points(n: usize, seed: u64) -> Result<Vec<[f64; 3]>> {
    if n < 12 {
        return Err(ShellError::Input(format!(
            "a random shell needs at least 12 cells, got {n}"
        )));
    }
    let mut rng = SplitMix64::new(seed);
    let mut d = 4.0 * (0.45 / n as f64).sqrt();
    let mut pts: Vec<[f64; 3]> = Vec::with_capacity(n);
    // Grid in (z, φ) bins for the neighbour search.
    let mut fails = 0usize;
    while pts.len() < n {
        let p = rng.sphere_point();
        let d2 = d * d;
        let ok = pts
            .iter()
            .all(|q| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2) >= d2);
        if ok {
            pts.push(p);
            fails = 0;
        } else {
            fails += 1;
            if fails > 20_000 {
                d *= 0.97;
                fails = 0;
            }
        }
    }
    Ok(pts)
}

/// Spherical Delaunay triangulation of unit points and its dual polygons.
/// Returns (corner directions on the unit sphere, cells as ccw corner lists).
pub fn spherical_voronoi(pts: &[[f64; 3]], seed: u64) -> Result<(Vec<[f64; 3]>, Vec<Vec<usize>>)> {
    let mut rng = SplitMix64::new(seed.wrapping_add(0xABCDEF));
    let order = rng.permutation(pts.len());
    let tris = sphere_hull(pts, &order)?;
    // Voronoi vertex of a triangle: the outward unit normal of its plane (its circumcentre direction).
    let corners: Vec<[f64; 3]> = tris
        .iter()
        .map(|f| {
            let (a, b, c) = (pts[f[0]], pts[f[1]], pts[f[2]]);
            normalize(cross(sub(b, a), sub(c, a)))
        })
        .collect();
    let cells = cells_from_triangles(&tris, pts.len())?;
    Ok((corners, cells))
}

/// Cells as ccw corner fans around each point of a closed, consistently oriented triangulation:
/// cell p lists, in order, the triangles around point p (the dual polygon of the triangulation).
pub(crate) fn cells_from_triangles(
    tris: &[[usize; 3]],
    n_points: usize,
) -> Result<Vec<Vec<usize>>> {
    let mut edge_tri: HashMap<(usize, usize), usize> = HashMap::with_capacity(3 * tris.len());
    let mut first_tri = vec![usize::MAX; n_points];
    for (t, f) in tris.iter().enumerate() {
        for e in 0..3 {
            edge_tri.insert((f[e], f[(e + 1) % 3]), t);
            first_tri[f[e]] = t;
        }
    }
    let mut cells = Vec::with_capacity(n_points);
    for p in 0..n_points {
        let t0 = first_tri[p];
        if t0 == usize::MAX {
            return Err(ShellError::Build(format!("point {p} is in no triangle")));
        }
        let mut poly = vec![t0];
        let mut t = t0;
        loop {
            let f = tris[t];
            let r = f.iter().position(|&q| q == p).expect("p in its triangle");
            // Triangle (p, a, b) ccw: the next one ccw around p holds the directed edge p → b.
            let b = f[(r + 2) % 3];
            t = *edge_tri
                .get(&(p, b))
                .ok_or_else(|| ShellError::Build(format!("open fan around point {p}")))?;
            if t == t0 {
                break;
            }
            poly.push(t);
            if poly.len() > 64 {
                return Err(ShellError::Build(format!(
                    "fan around point {p} does not close"
                )));
            }
        }
        cells.push(poly);
    }
    Ok(cells)
}

/// Total volume of the shell with apical radius r and basal radius r + h on unit corner directions.
fn total_volume(
    cells: &[Vec<usize>],
    dirs: &[[f64; 3]],
    r: f64,
    h: f64,
    ga: f64,
    gb: f64,
) -> Result<f64> {
    let shell = place(cells, dirs, r, h, ga, gb)?;
    Ok(super::energy::volumes(&shell).iter().sum())
}

fn place(
    cells: &[Vec<usize>],
    dirs: &[[f64; 3]],
    r: f64,
    h: f64,
    ga: f64,
    gb: f64,
) -> Result<Shell> {
    let m = dirs.len();
    let mut x = vec![0.0; 6 * m];
    for (j, d) in dirs.iter().enumerate() {
        for a in 0..3 {
            x[3 * j + a] = r * d[a];
            x[3 * (m + j) + a] = (r + h) * d[a];
        }
    }
    Shell::from_cells(cells.to_vec(), x, ga, gb)
}

/// Shell from corner directions and cells at thickness h̃(Γ_a, Γ_b), apical radius solved so the total
/// volume is N (secant on the exact polyhedral volume, a cubic in R). Shells too small for h̃ (no
/// root R > 0) are scaled uniformly to volume N instead, at a thickness other than h̃.
pub fn shell_from_dual(
    dirs: &[[f64; 3]],
    cells: Vec<Vec<usize>>,
    gamma_a: f64,
    gamma_b: f64,
) -> Result<Shell> {
    check_tension("gamma_a", gamma_a)?;
    check_tension("gamma_b", gamma_b)?;
    let n = cells.len() as f64;
    let h = if gamma_a + gamma_b > 0.0 {
        Tissue::new(Tensions { gamma_a, gamma_b }).height
    } else {
        return Err(ShellError::Input(
            "gamma_a + gamma_b must be > 0 (the thickness h̃ follows from it)".into(),
        ));
    };
    // Spherical-shell estimate: 4π/3 ((R+h)³ − R³) = N.
    let f_sph = |r: f64| 4.0 * std::f64::consts::PI / 3.0 * ((r + h).powi(3) - r.powi(3)) - n;
    let mut lo = 0.0;
    let mut hi = 1.0;
    while f_sph(hi) < 0.0 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f_sph(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    let mut r0 = 0.5 * (lo + hi);
    let mut f0 = total_volume(&cells, dirs, r0, h, gamma_a, gamma_b)? - n;
    let mut r1 = r0 * 1.05;
    let mut f1 = total_volume(&cells, dirs, r1, h, gamma_a, gamma_b)? - n;
    for _ in 0..50 {
        if f1.abs() < 1e-12 * n || f1 == f0 {
            break;
        }
        let r2 = (r1 - f1 * (r1 - r0) / (f1 - f0)).max(0.05 * r1);
        r0 = r1;
        f0 = f1;
        r1 = r2;
        f1 = total_volume(&cells, dirs, r1, h, gamma_a, gamma_b)? - n;
    }
    let mut shell = place(&cells, dirs, r1, h, gamma_a, gamma_b)?;
    if (f1 / n).abs() > 1e-10 {
        // No apical radius > 0 gives volume N at thickness h̃ (very small shells, e.g. (1,0)):
        // scale the shell uniformly instead, so the mean cell volume is still 1.
        let v: f64 = super::energy::volumes(&shell).iter().sum();
        let sc = (n / v).cbrt();
        shell.x.iter_mut().for_each(|x| *x *= sc);
    }
    Ok(shell)
}

/// Caspar–Klug (T1, T2) shell, N = 10T + 2 cells, T = T1² + T1T2 + T2², tensions Γ_a, Γ_b, Γ_l = 1.
pub fn caspar_klug(t1: u32, t2: u32, gamma_a: f64, gamma_b: f64) -> Result<Shell> {
    check_tension("gamma_a", gamma_a)?;
    check_tension("gamma_b", gamma_b)?;
    let pts = caspar_klug_points(t1, t2)?;
    let (dirs, cells) = spherical_voronoi(&pts, (t1 as u64) << 32 | t2 as u64)?;
    let n5 = cells.iter().filter(|c| c.len() == 5).count();
    let n6 = cells.iter().filter(|c| c.len() == 6).count();
    if n5 != 12 || n5 + n6 != cells.len() {
        return Err(ShellError::Build(format!(
            "Caspar-Klug ({t1},{t2}) dual has {n5} pentagons and {} other non-hexagons (degenerate hull)",
            cells.len() - n5 - n6
        )));
    }
    shell_from_dual(&dirs, cells, gamma_a, gamma_b)
}

/// Random shell of n cells: RSA points (seeded) and their spherical Voronoi diagram.
pub fn random_shell(n: usize, seed: u64, gamma_a: f64, gamma_b: f64) -> Result<Shell> {
    check_tension("gamma_a", gamma_a)?;
    check_tension("gamma_b", gamma_b)?;
    let pts = rsa_points(n, seed)?;
    let (dirs, cells) = spherical_voronoi(&pts, seed)?;
    shell_from_dual(&dirs, cells, gamma_a, gamma_b)
}
