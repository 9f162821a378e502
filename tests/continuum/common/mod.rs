//! Shared numerics for the continuum verification tests: a seeded RNG, adaptive Gauss–Legendre
//! quadrature, an RK4 integrator and the curvatures of a surface of revolution z = f(r).
//!
//! Everything here is written from scratch so that it is independent of the closed forms it checks.
#![allow(dead_code)]

use bubbly::continuum::core::{CoreState, DefectCell};
use bubbly::params::FreeCap;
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
    type Tri = ([f64; 3], [f64; 3], [f64; 3], bool);
    let mut tris: Vec<Tri> = Vec::new();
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

// ---------------------------------------------------------------------------------------------
// The defect cell, recomputed independently of the solver
// ---------------------------------------------------------------------------------------------

/// Independent geometry of the cell at (δ/2, a): (b, t_a, t_b, frustum volume), from the paper's
/// relations b = a + sin(δ/2) h̃/η, π t² = ζ edge², V = h̃ cos(δ/2)/3 · ζ (a² + ab + b²).
pub fn geometry(cell: &DefectCell, d: f64, a: f64) -> (f64, f64, f64, f64) {
    let p = cell.polygon;
    let b = a + d.sin() * cell.height / p.eta;
    let (t_a, t_b) = ((p.zeta * a * a / PI).sqrt(), (p.zeta * b * b / PI).sqrt());
    let v = cell.height * d.cos() / 3.0 * p.zeta * (a * a + a * b + b * b);
    (b, t_a, t_b, v)
}

pub fn cap_volume(t: f64, h: f64) -> f64 {
    PI * h / 6.0 * (3.0 * t * t + h * h)
}

/// Curvature 1/R of a cap, R = (t² + h²)/(2h).
pub fn curvature(t: f64, h: f64) -> f64 {
    if h == 0.0 {
        0.0
    } else {
        2.0 * h / (t * t + h * h)
    }
}

/// Brute force: does V_caps(h_f) = 1 − V_frustum have a root in h_f ≥ 0, the dependent cap on its
/// smaller root h_d = R_d − sqrt(R_d² − t_d²) with R_d = R_f Γ_d/Γ_f? Scans h_f on a fine grid up to
/// the height at which the free cap alone holds the deficit (and a little beyond).
pub fn oracle_has_root(cell: &DefectCell, d: f64, a: f64) -> bool {
    let (_, t_a, t_b, v) = geometry(cell, d, a);
    let deficit = 1.0 - v;
    if deficit <= 0.0 {
        return deficit > -1e-12;
    }
    let (g_a, g_b) = (cell.tensions.gamma_a, cell.tensions.gamma_b);
    let (t_f, t_d, g_f, g_d) = match cell.free_cap {
        FreeCap::Basal => (t_b, t_a, g_b, g_a),
        FreeCap::Apical => (t_a, t_b, g_a, g_b),
    };
    let res = |h_f: f64| -> Option<f64> {
        let r_f = (t_f * t_f + h_f * h_f) / (2.0 * h_f);
        let r_d = r_f * g_d / g_f;
        if r_d < t_d {
            return None;
        }
        let h_d = r_d - (r_d * r_d - t_d * t_d).sqrt();
        Some(cap_volume(t_f, h_f) + cap_volume(t_d, h_d) - deficit)
    };
    // A cap of base t has radius ≥ t (= t at its hemisphere), so when t_f Γ_d/Γ_f < t_d the
    // dependent cap fails somewhere below h_f = t_f and the first sheet ends there: scan only it.
    let first_sheet_ends = t_f > 0.0 && t_f * g_d / g_f < t_d;
    let h_max = if first_sheet_ends {
        t_f
    } else {
        1.5 * (6.0 * deficit / PI).cbrt()
    };
    // A geometric grid from 1e-16 h_max (the first sheet can be very short when t_f is tiny)
    // merged with a uniform one.
    let mut hs: Vec<f64> = (0..=2000)
        .map(|i| h_max * 10f64.powf(-16.0 + 16.0 * i as f64 / 2000.0))
        .collect();
    hs.extend((1..=4000).map(|i| h_max * i as f64 / 4000.0));
    hs.sort_by(f64::total_cmp);
    let mut prev: Option<f64> = None;
    for (k, &h) in hs.iter().enumerate() {
        let r = res(h);
        if k == 0 && r.is_none() && t_f > 0.0 {
            // The first sheet ended below the finest sample: it holds no volume.
            return false;
        }
        if let (Some(p), Some(q)) = (prev, r)
            && (p <= 0.0) != (q <= 0.0)
        {
            return true;
        }
        // Only the first sheet of solutions counts: the one that starts at h_f = 0 (or, for a
        // free face of zero base, where the dependent cap first exists). Once the dependent cap
        // has passed its hemisphere, later roots lie on the sheet the solver does not use.
        if prev.is_some() && r.is_none() {
            return false;
        }
        prev = r;
    }
    false
}

/// Every property a solved state must have, recomputed independently of the solver.
pub fn check_state(cell: &DefectCell, d: f64, a: f64, s: &CoreState) -> Result<(), String> {
    let (b, t_a, t_b, v_fr) = geometry(cell, d, a);
    let g = cell.tensions;
    let finite = [
        s.b,
        s.h_a,
        s.h_b,
        s.c_a,
        s.c_b,
        s.area_a,
        s.area_b,
        s.area_lateral,
        s.energy,
        s.volume,
    ];
    if finite.iter().any(|x| !x.is_finite()) {
        return Err(format!("non-finite field in {s:?}"));
    }
    if s.h_a < 0.0 || s.h_b < 0.0 {
        return Err(format!("negative cap height {s:?}"));
    }
    if rel(s.b, b) > 1e-14 {
        return Err(format!("b {} vs {b}", s.b));
    }
    let vol = v_fr + cap_volume(t_a, s.h_a) + cap_volume(t_b, s.h_b);
    if (vol - 1.0).abs() > 1e-12 {
        return Err(format!("|V − 1| = {:e}", vol - 1.0));
    }
    // Young–Laplace with equal outside pressures: R_a/Γ_a = R_b/Γ_b, i.e. Γ_a c_a = Γ_b c_b.
    let (c_a, c_b) = (curvature(t_a, s.h_a), curvature(t_b, s.h_b));
    let yl = (g.gamma_a * c_a - g.gamma_b * c_b).abs();
    let scale = (g.gamma_a * c_a).max(g.gamma_b * c_b);
    // A face of zero size (t = 0 and h = 0: the collapsed dependent face at a = 0) has no
    // curvature to balance; otherwise relative.
    let vanished = (t_a == 0.0 && s.h_a == 0.0) || (t_b == 0.0 && s.h_b == 0.0);
    if !vanished && yl > 1e-12 * scale {
        return Err(format!(
            "Young–Laplace Γ_a c_a = {} vs Γ_b c_b = {}",
            g.gamma_a * c_a,
            g.gamma_b * c_b
        ));
    }
    // The dependent cap is on its smaller root (at most a hemisphere).
    let (h_d, t_d) = match cell.free_cap {
        FreeCap::Basal => (s.h_a, t_a),
        FreeCap::Apical => (s.h_b, t_b),
    };
    if h_d > t_d * (1.0 + 1e-7) + 1e-300 {
        return Err(format!(
            "dependent cap beyond its hemisphere: h = {h_d}, t = {t_d}"
        ));
    }
    // E_core as printed (`eq:extrusion_continuum_bubbly_core_energy`).
    let p = cell.polygon;
    let n = p.n as f64;
    let e = g.gamma_a * (p.zeta * a * a + PI * s.h_a * s.h_a)
        + g.gamma_b * (p.zeta * b * b + PI * s.h_b * s.h_b)
        + n * cell.height / 4.0 * (2.0 * a + cell.height / p.eta * d.sin());
    if rel(s.energy, e) > 1e-13 {
        return Err(format!("E_core {} vs {e}", s.energy));
    }
    Ok(())
}

/// Run `cases` proptest cases of `strategy` (failures persisted next to `source_file`, as
/// `proptest!` does); `case` returns whether its point was in the domain (and so fully checked).
/// Panics on a failed case, and when fewer than `floor` in-domain points were exercised.
pub fn run_counting<S: proptest::strategy::Strategy>(
    source_file: &'static str,
    cases: u32,
    floor: usize,
    strategy: S,
    case: impl Fn(S::Value) -> Result<bool, proptest::test_runner::TestCaseError>,
) -> usize {
    use proptest::test_runner::{Config, FileFailurePersistence, TestRunner};
    let mut runner = TestRunner::new(Config {
        cases,
        source_file: Some(source_file),
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..Config::default()
    });
    let in_domain = std::cell::Cell::new(0usize);
    let result = runner.run(&strategy, |v| {
        if case(v)? {
            in_domain.set(in_domain.get() + 1);
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let n = in_domain.get();
    println!("{n} of {cases} cases in the domain");
    assert!(
        n >= floor,
        "only {n} of {cases} cases were in the domain (floor {floor})"
    );
    n
}

/// Every scene kind, for the scene proptests (in the order props.rs's stored seeds were drawn).
pub fn scene_kind() -> impl proptest::strategy::Strategy<Value = bubbly::continuum::scene::SceneKind>
{
    use bubbly::continuum::scene::SceneKind;
    use proptest::strategy::Just;
    proptest::prop_oneof![
        Just(SceneKind::Core),
        Just(SceneKind::TipVm),
        Just(SceneKind::Tip),
        Just(SceneKind::Screened),
        Just(SceneKind::Line)
    ]
}

/// `Scene::new`, whose refusal must be a parameter or domain error (then `None`).
pub fn scene_or_refusal(
    spec: bubbly::continuum::scene::SceneSpec,
) -> Result<Option<bubbly::continuum::scene::Scene>, proptest::test_runner::TestCaseError> {
    use bubbly::continuum::ContinuumError;
    match bubbly::continuum::scene::Scene::new(spec) {
        Ok(sc) => Ok(Some(sc)),
        Err(err) => {
            proptest::prop_assert!(
                matches!(err, ContinuumError::Param(_) | ContinuumError::Domain(_)),
                "Scene::new: {}",
                err
            );
            Ok(None)
        }
    }
}
