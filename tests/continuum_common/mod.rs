//! Shared numerics for the continuum verification tests: a seeded RNG, adaptive Gauss–Legendre
//! quadrature, an RK4 integrator and the curvatures of a surface of revolution z = f(r).
//!
//! Everything here is written from scratch so that it is independent of the closed forms it checks.
#![allow(dead_code)]

use std::f64::consts::PI;

/// SplitMix64: a tiny seeded generator, so that every failure reproduces.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// 10^U(lo, hi).
    pub fn log10_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        10f64.powf(self.uniform(lo, hi))
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1], by Newton iteration on P_n.
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        // Recompute the derivative at the converged node for the weight.
        let (mut p0, mut p1) = (1.0, z);
        for k in 2..=n {
            let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
            p0 = p1;
            p1 = p2;
        }
        dp = if n > 1 {
            n as f64 * (z * p1 - p0) / (z * z - 1.0)
        } else {
            dp
        };
        x[i] = -z;
        x[n - 1 - i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
        w[n - 1 - i] = w[i];
    }
    (x, w)
}

/// Adaptive Gauss–Legendre quadrature (20 nodes per panel, bisection until a panel agrees with its
/// two halves to `rel_tol` of the running total).
pub struct Quad {
    x: Vec<f64>,
    w: Vec<f64>,
}

impl Default for Quad {
    fn default() -> Self {
        let (x, w) = gauss_legendre(20);
        Self { x, w }
    }
}

impl Quad {
    fn panel(&self, f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
        h * self
            .x
            .iter()
            .zip(&self.w)
            .map(|(x, w)| w * f(m + h * x))
            .sum::<f64>()
    }

    /// ∫_a^b f with relative tolerance `rel_tol` (and absolute floor `abs_tol`).
    pub fn integrate(
        &self,
        f: &dyn Fn(f64) -> f64,
        a: f64,
        b: f64,
        rel_tol: f64,
        abs_tol: f64,
    ) -> f64 {
        // A first coarse estimate of the scale, so that the per-panel test is relative to the total.
        let coarse: f64 = (0..8)
            .map(|i| {
                self.panel(
                    f,
                    a + (b - a) * i as f64 / 8.0,
                    a + (b - a) * (i + 1) as f64 / 8.0,
                )
            })
            .sum();
        let scale = coarse.abs();
        let mut stack = vec![(a, b, self.panel(f, a, b), 0u32)];
        let mut total = 0.0;
        while let Some((lo, hi, whole, depth)) = stack.pop() {
            let mid = 0.5 * (lo + hi);
            let (l, r) = (self.panel(f, lo, mid), self.panel(f, mid, hi));
            let err = (l + r - whole).abs();
            // Panels get a share of the tolerance proportional to their width.
            let share = (hi - lo) / (b - a);
            // Floor at the rounding level of the panel sums, so an unreachable tolerance cannot
            // make the bisection run away.
            let floor = 64.0 * f64::EPSILON * (l.abs() + r.abs());
            if err <= (rel_tol * scale + abs_tol) * share.max(1e-3) || err <= floor || depth > 50 {
                total += l + r;
            } else {
                stack.push((lo, mid, l, depth + 1));
                stack.push((mid, hi, r, depth + 1));
            }
        }
        total
    }
}

/// Principal curvatures of the surface of revolution z = f(r) from f' and f'' at radius r:
/// meridional c1 = f''/(1 + f'²)^{3/2}, azimuthal c2 = f'/(r (1 + f'²)^{1/2}).
pub fn revolution_curvatures(r: f64, fp: f64, fpp: f64) -> (f64, f64) {
    let g = 1.0 + fp * fp;
    (fpp / (g * g.sqrt()), fp / (r * g.sqrt()))
}

/// Classical RK4 for y' = F(s, y) with `n` equal steps from s0 to s1.
pub fn rk4<const N: usize>(
    f: &dyn Fn(f64, &[f64; N]) -> [f64; N],
    y0: [f64; N],
    s0: f64,
    s1: f64,
    n: usize,
) -> [f64; N] {
    let h = (s1 - s0) / n as f64;
    let mut y = y0;
    let add = |y: &[f64; N], k: &[f64; N], c: f64| -> [f64; N] {
        let mut o = *y;
        for i in 0..N {
            o[i] += c * k[i];
        }
        o
    };
    for i in 0..n {
        let s = s0 + h * i as f64;
        let k1 = f(s, &y);
        let k2 = f(s + 0.5 * h, &add(&y, &k1, 0.5 * h));
        let k3 = f(s + 0.5 * h, &add(&y, &k2, 0.5 * h));
        let k4 = f(s + h, &add(&y, &k3, h));
        for j in 0..N {
            y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    y
}

/// Relative error |x − y| / |y| (absolute when y = 0).
pub fn rel(x: f64, y: f64) -> f64 {
    if y == 0.0 {
        x.abs()
    } else {
        ((x - y) / y).abs()
    }
}

/// Running worst relative error, printed at the end of a test (`cargo test -- --nocapture`).
#[derive(Default)]
pub struct Worst {
    pub name: &'static str,
    pub err: f64,
    pub count: usize,
}

impl Worst {
    pub fn new(name: &'static str) -> Self {
        Self {
            name,
            err: 0.0,
            count: 0,
        }
    }
    pub fn record(&mut self, err: f64) {
        self.count += 1;
        if err > self.err || err.is_nan() {
            self.err = err;
        }
    }
    pub fn report(&self) {
        println!(
            "{}: {} points, worst relative error {:.3e}",
            self.name, self.count, self.err
        );
    }
}

/// A regular n-gon frustum from vertex coordinates: apical n-gon of edge a in the plane z = 0, each
/// lateral face tilted outward by δ/2 from the vertical with slant height h̃ at its centre line.
/// Returns (volume by the divergence theorem, lateral area, basal edge, apical area, basal area).
pub fn frustum_polyhedron(
    n: usize,
    a: f64,
    half_angle: f64,
    slant: f64,
) -> (f64, f64, f64, f64, f64) {
    let poly = |edge: f64, z: f64| -> Vec<[f64; 3]> {
        let circ = edge / (2.0 * (PI / n as f64).sin());
        (0..n)
            .map(|k| {
                let phi = 2.0 * PI * k as f64 / n as f64;
                [circ * phi.cos(), circ * phi.sin(), z]
            })
            .collect()
    };
    // Apical edge midpoint radius (inradius) from the circumradius; moving it by h̃ along the face
    // centre line (sin(δ/2) outward, cos(δ/2) up) gives the basal inradius and height.
    let circ_a = a / (2.0 * (PI / n as f64).sin());
    let in_a = circ_a * (PI / n as f64).cos();
    let in_b = in_a + slant * half_angle.sin();
    let height = slant * half_angle.cos();
    let b = 2.0 * in_b * (PI / n as f64).tan();
    let top = poly(a, 0.0);
    let bot = poly(b, height);
    let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    let cross = |u: [f64; 3], v: [f64; 3]| {
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    };
    let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let norm = |u: [f64; 3]| dot(u, u).sqrt();
    // Oriented triangles (outward normals); volume = Σ det(p0, p1, p2)/6.
    let mut tris: Vec<([f64; 3], [f64; 3], [f64; 3], bool)> = Vec::new();
    for k in 1..n - 1 {
        tris.push((top[0], top[k + 1], top[k], false));
        tris.push((bot[0], bot[k], bot[k + 1], false));
    }
    for k in 0..n {
        let k1 = (k + 1) % n;
        tris.push((top[k], top[k1], bot[k1], true));
        tris.push((top[k], bot[k1], bot[k], true));
    }
    let (mut vol, mut lat) = (0.0, 0.0);
    for (p0, p1, p2, lateral) in &tris {
        vol += dot(*p0, cross(*p1, *p2)) / 6.0;
        if *lateral {
            lat += 0.5 * norm(cross(sub(*p1, *p0), sub(*p2, *p0)));
        }
    }
    let shoelace = |pts: &[[f64; 3]]| {
        (0..n)
            .map(|k| pts[k][0] * pts[(k + 1) % n][1] - pts[(k + 1) % n][0] * pts[k][1])
            .sum::<f64>()
            / 2.0
    };
    (vol, lat, b, shoelace(&top), shoelace(&bot))
}
