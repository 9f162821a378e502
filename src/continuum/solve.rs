//! Solvers over scenes: the VM reference, landscapes, the local minimum reached from the VM
//! reference, the extruded and fully bulged states, and folds (critical tensions). The R_B minimum
//! a scene evaluates with lives below scenes, in [`super::rb`].
//!
//! Each solver returns a report, never a bare number. The 1D minimisations use
//! [`super::rb::brent_min`] (argmin's BrentOpt) on a bracket found by a scan; the 2D descent is a
//! small projected Newton method on the box (δ/2, s) with a = s · a_max(δ/2), so the vertex line is
//! the face s = 1.

use super::rb::brent_min;
use super::scene::{CoreTerm, Evaluation, Scene, SceneKind, SceneSpec};
use super::{ContinuumError, Result};
use crate::params::Tensions;
use rayon::prelude::*;
use serde::Serialize;

/// The VM reference: the minimum over δ/2 of the scene's energy on the vertex line (caps flat).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VmReference {
    pub half_angle: f64,
    pub a: f64,
    pub b: f64,
    pub r_b: Option<f64>,
    pub energy: f64,
    /// Apical/basal face area ratio a²/b².
    pub area_ratio: f64,
    /// True when the minimum sits at the vertex line's end (the small face has collapsed).
    pub collapsed: bool,
}

/// The scene evaluated on the vertex line a = a_max(δ/2).
pub fn vertex_line_energy(scene: &Scene, half_angle: f64) -> Result<Evaluation> {
    let a = scene
        .cell
        .a_max(half_angle)
        .ok_or_else(|| super::infeasible("beyond the vertex line's end", half_angle, 0.0))?;
    scene.evaluate(half_angle, a)
}

/// Minimise a function of δ/2 on [0, top]: a scan of `samples` points, then Brent around the best.
fn minimise_angle(f: &dyn Fn(f64) -> f64, top: f64, samples: usize) -> Result<(f64, f64)> {
    let xs: Vec<f64> = (0..=samples)
        .map(|i| top * i as f64 / samples as f64)
        .collect();
    let fs: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
    let (i, &fbest) = fs
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .min_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| ContinuumError::Solver("no feasible angle".into()))?;
    let lo = xs[i.saturating_sub(1)];
    let hi = xs[(i + 1).min(samples)];
    if i == 0 || i == samples {
        // A boundary minimum: refine within the end cell, keep the better of Brent and the end.
        let (x, fx) = brent_min(f, lo, hi, 1e-12)?;
        return Ok(if fx < fbest { (x, fx) } else { (xs[i], fbest) });
    }
    brent_min(f, lo, hi, 1e-12)
}

/// The VM reference of a scene (`fig:extrusion_comparison_mean_field_VM` (b, c)).
pub fn vm_reference(scene: &Scene) -> Result<VmReference> {
    let top = scene.half_angle_max();
    let f = |x: f64| {
        vertex_line_energy(scene, x)
            .map(|e| e.terms.total)
            .unwrap_or(f64::INFINITY)
    };
    let (x, _) = minimise_angle(&f, top, 48)?;
    let e = vertex_line_energy(scene, x)?;
    Ok(VmReference {
        half_angle: x,
        a: e.core.a,
        b: e.core.b,
        r_b: e.r_b,
        energy: e.terms.total,
        area_ratio: if e.core.b > 0.0 {
            (e.core.a / e.core.b).powi(2)
        } else {
            f64::NAN
        },
        collapsed: top - x < 1e-6 * top.max(1.0),
    })
}

/// A (δ/2, a) grid of total energies; infeasible points are `None`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Landscape {
    pub half_angles: Vec<f64>,
    pub edges: Vec<f64>,
    /// Row-major: `energies[i * edges.len() + j]` at (half_angles[i], edges[j]).
    pub energies: Vec<Option<f64>>,
}

/// Energies on an n_half × n_a grid over δ/2 ∈ [0, δ_max/2], a ∈ [0, a_max(0)]: [`landscape_on`]
/// on the scene's whole domain.
pub fn landscape(scene: &Scene, n_half: usize, n_a: usize) -> Result<Landscape> {
    let grid = LandscapeGrid::whole(scene, n_half, n_a)?;
    landscape_on(scene, &grid, &|| {})
}

/// The axes of a landscape: `n` evenly spaced points from `lo` to `hi` inclusive, δ/2 in radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LandscapeGrid {
    pub half_angle: (f64, f64, usize),
    pub a: (f64, f64, usize),
}

impl LandscapeGrid {
    /// The scene's whole domain: δ/2 ∈ [0, δ_max/2], a ∈ [0, a_max(0)] (the vertex line at δ/2 = 0).
    pub fn whole(scene: &Scene, n_half: usize, n_a: usize) -> Result<Self> {
        let a_top = scene.cell.a_max(0.0).unwrap_or(0.0);
        Self::new((0.0, scene.half_angle_max(), n_half), (0.0, a_top, n_a))
    }

    /// Fallible: at least 2 points per axis, finite bounds with lo < hi (lo = hi for a = 0 only).
    pub fn new(half_angle: (f64, f64, usize), a: (f64, f64, usize)) -> Result<Self> {
        for (name, (lo, hi, n)) in [("δ/2", half_angle), ("a", a)] {
            if n < 2 {
                return Err(ContinuumError::Domain(format!(
                    "a landscape needs at least 2 points along {name}, got {n}"
                )));
            }
            if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo <= hi) {
                return Err(ContinuumError::Domain(format!(
                    "a landscape needs 0 <= lo <= hi along {name}, got {lo}..{hi}"
                )));
            }
        }
        Ok(Self { half_angle, a })
    }

    fn axis((lo, hi, n): (f64, f64, usize)) -> Vec<f64> {
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    }
}

/// Energies on a grid; points outside the scene's domain or infeasible are `None`. Rows run in
/// parallel (rayon); each row is computed serially, so the output does not depend on threads.
/// `on_row` is called once per finished row (progress).
pub fn landscape_on(
    scene: &Scene,
    grid: &LandscapeGrid,
    on_row: &(dyn Fn() + Sync),
) -> Result<Landscape> {
    let half_angles = LandscapeGrid::axis(grid.half_angle);
    let edges = LandscapeGrid::axis(grid.a);
    // Along a row R_B varies smoothly, so each point starts its R_B search from its neighbour's.
    let rows: Vec<Vec<Option<f64>>> = half_angles
        .par_iter()
        .map(|&h| {
            let mut hint = None;
            let row = edges
                .iter()
                .map(|&a| {
                    let ev = scene.evaluate_hinted(h, a, hint).ok()?;
                    hint = ev.r_b.or(hint);
                    Some(ev.terms.total).filter(|e| e.is_finite())
                })
                .collect();
            on_row();
            row
        })
        .collect();
    Ok(Landscape {
        half_angles,
        edges,
        energies: rows.into_iter().flatten().collect(),
    })
}

/// A local minimum found by descent, with its report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LocalMinimum {
    pub half_angle: f64,
    pub a: f64,
    pub energy: f64,
    pub iterations: usize,
    /// Norm of the projected gradient in (δ/2, s) at the end.
    pub projected_gradient: f64,
    pub converged: bool,
    /// At the extruded corner (δ/2, a) = (0, 0).
    pub extruded: bool,
}

/// Box-constrained descent in (δ/2, s), a = s a_max(δ/2): projected Newton steps (finite-difference
/// gradient and Hessian; steepest descent where the Hessian is not positive definite), a step cap
/// that keeps the path local, and Armijo backtracking. Infeasible points cost +∞.
pub fn local_minimum(scene: &Scene, half_angle: f64, a: f64) -> Result<LocalMinimum> {
    let top = scene.half_angle_max();
    let to_a = |x: [f64; 2]| scene.cell.a_max(x[0]).map(|m| x[1] * m);
    let cost = |x: [f64; 2]| -> f64 {
        match to_a(x) {
            Some(a) => scene.energy(x[0], a).unwrap_or(f64::INFINITY),
            None => f64::INFINITY,
        }
    };
    // At the vertex line's end a_max = 0, so every s is the same point and the box coordinates see a
    // spurious stationary corner; step back along the vertex line by 1e-4 of the angle so the descent
    // sees the bulged directions.
    let collapsed_end = scene.cell.a_max(half_angle).is_none_or(|m| m < 1e-9);
    let h0 = if collapsed_end {
        half_angle.min(top) * (1.0 - 1e-4)
    } else {
        half_angle
    };
    let s0 = match scene.cell.a_max(h0) {
        Some(m) if m > 0.0 => {
            if collapsed_end {
                1.0
            } else {
                (a / m).clamp(0.0, 1.0)
            }
        }
        _ => 0.0,
    };
    let lo = [0.0, 0.0];
    let hi = [top, 1.0];
    let mut rep = box_newton(&cost, [h0.clamp(0.0, top), s0], lo, hi, 1e-7, 400);
    // Ending on the vertex line's end is stationary in (δ/2, s) whatever the energy does along a = 0:
    // try the a = 0 edge just inside the corner, and keep it if the descent from there goes lower.
    if scene.cell.a_max(rep.x[0]).is_none_or(|m| m < 1e-9) {
        let retry = box_newton(&cost, [rep.x[0] * (1.0 - 1e-3), 0.0], lo, hi, 1e-7, 400);
        if retry.f < rep.f {
            rep = BoxReport {
                iterations: rep.iterations + retry.iterations,
                ..retry
            };
        }
    }
    let a_end = to_a(rep.x).unwrap_or(0.0);
    Ok(LocalMinimum {
        half_angle: rep.x[0],
        a: a_end,
        energy: rep.f,
        iterations: rep.iterations,
        projected_gradient: rep.pg,
        converged: rep.converged,
        extruded: rep.x[0] < 1e-5 && a_end < 1e-5,
    })
}

struct BoxReport {
    x: [f64; 2],
    f: f64,
    iterations: usize,
    pg: f64,
    converged: bool,
}

/// Slope and second derivative of f along axis i at x from three points spaced h that stay inside
/// the box (central where possible, one-sided at a bound; the slope is second order either way).
fn fd_axis(
    f: &dyn Fn([f64; 2]) -> f64,
    x: [f64; 2],
    fx: f64,
    i: usize,
    h: f64,
    lo: [f64; 2],
    hi: [f64; 2],
) -> (f64, f64) {
    let at = |d: f64| {
        let mut y = x;
        y[i] += d;
        f(y)
    };
    if hi[i] - x[i] >= h && x[i] - lo[i] >= h {
        let (fp, fm) = (at(h), at(-h));
        ((fp - fm) / (2.0 * h), (fp - 2.0 * fx + fm) / (h * h))
    } else {
        // Step away from the nearer bound.
        let s = if hi[i] - x[i] >= 2.0 * h { h } else { -h };
        let (f1, f2) = (at(s), at(2.0 * s));
        (
            (-3.0 * fx + 4.0 * f1 - f2) / (2.0 * s),
            (fx - 2.0 * f1 + f2) / (s * s),
        )
    }
}

fn box_newton(
    f: &dyn Fn([f64; 2]) -> f64,
    x0: [f64; 2],
    lo: [f64; 2],
    hi: [f64; 2],
    gtol: f64,
    max_iter: usize,
) -> BoxReport {
    let project = |x: [f64; 2]| [x[0].clamp(lo[0], hi[0]), x[1].clamp(lo[1], hi[1])];
    let mut x = project(x0);
    let mut fx = f(x);
    let mut trust = 0.05;
    // Energies carry ~1e-14 relative noise (cap root, R_B minimum): a gradient step of 1e-5 keeps
    // its noise near 1e-9, a Hessian step of 1e-4 keeps the curvature's noise near 1e-6.
    let h = 1e-5;
    let hh = 1e-4;
    let mut pg = f64::INFINITY;
    for it in 0..max_iter {
        let g = [0, 1].map(|i| fd_axis(f, x, fx, i, h, lo, hi).0);
        let hd = [0, 1].map(|i| fd_axis(f, x, fx, i, hh, lo, hi).1);
        // Active set: at a bound with the gradient pushing outward.
        let active = [0, 1].map(|i| {
            (x[i] <= lo[i] + 1e-14 && g[i] > 0.0) || (x[i] >= hi[i] - 1e-14 && g[i] < 0.0)
        });
        let gf = [0, 1].map(|i| if active[i] { 0.0 } else { g[i] });
        pg = (gf[0] * gf[0] + gf[1] * gf[1]).sqrt();
        if !pg.is_finite() {
            return BoxReport {
                x,
                f: fx,
                iterations: it,
                pg,
                converged: false,
            };
        }
        if pg < gtol {
            return BoxReport {
                x,
                f: fx,
                iterations: it,
                pg,
                converged: true,
            };
        }
        // Newton direction on the free subspace when the Hessian there is positive definite.
        let mut d = [-gf[0], -gf[1]];
        let free: Vec<usize> = (0..2).filter(|&i| !active[i]).collect();
        if free.len() == 2 && hd[0] > 0.0 && hd[1] > 0.0 {
            let (mut xc1, mut xc2) = (x, x);
            let s0 = if hi[0] - x[0] >= hh { hh } else { -hh };
            let s1 = if hi[1] - x[1] >= hh { hh } else { -hh };
            xc1[0] += s0;
            xc1[1] += s1;
            xc2[0] += s0;
            let mut xc3 = x;
            xc3[1] += s1;
            let h01 = (f(xc1) - f(xc2) - f(xc3) + fx) / (s0 * s1);
            let det = hd[0] * hd[1] - h01 * h01;
            if det > 0.0 && det.is_finite() {
                d = [
                    -(hd[1] * g[0] - h01 * g[1]) / det,
                    -(-h01 * g[0] + hd[0] * g[1]) / det,
                ];
            }
        } else if free.len() == 1 && hd[free[0]] > 0.0 {
            let i = free[0];
            d = [0.0; 2];
            d[i] = -g[i] / hd[i];
        }
        // Never push against an active bound; fall back to steepest descent if not a descent direction.
        for i in 0..2 {
            if active[i] {
                d[i] = 0.0;
            }
        }
        if d[0] * gf[0] + d[1] * gf[1] >= 0.0 {
            d = [-gf[0], -gf[1]];
        }
        let norm = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if norm > trust {
            d = [d[0] * trust / norm, d[1] * trust / norm];
        }
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..60 {
            let xn = project([x[0] + alpha * d[0], x[1] + alpha * d[1]]);
            let fnew = f(xn);
            let decrease = g[0] * (xn[0] - x[0]) + g[1] * (xn[1] - x[1]);
            if xn == x {
                break;
            }
            if fnew.is_finite() && fnew <= fx + 1e-4 * decrease.min(0.0) && fnew < fx {
                let moved = ((xn[0] - x[0]).powi(2) + (xn[1] - x[1]).powi(2)).sqrt();
                x = xn;
                let df = fx - fnew;
                fx = fnew;
                accepted = true;
                if alpha == 1.0 {
                    trust = (trust * 2.0).min(0.2);
                }
                if moved < 1e-14 && df.abs() < 1e-15 * fx.abs().max(1.0) {
                    // Stalled at the resolution of the finite differences.
                    return BoxReport {
                        x,
                        f: fx,
                        iterations: it + 1,
                        pg,
                        converged: pg < 1e-5,
                    };
                }
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            trust *= 0.25;
            if trust < 1e-12 {
                return BoxReport {
                    x,
                    f: fx,
                    iterations: it + 1,
                    pg,
                    converged: pg < 1e-5,
                };
            }
        }
    }
    BoxReport {
        x,
        f: fx,
        iterations: max_iter,
        pg,
        converged: false,
    }
}

/// The fully bulged state: a = 0 (apical face collapsed) with δ/2 > 0 at a local minimum of
/// E(δ/2, 0) in δ/2 (`fig:extrusion_schematic_defect_cell_in_mean_field_tissue` (b)). The lowest such
/// minimum, or None when E(δ/2, 0) only falls toward the extruded corner δ/2 = 0.
pub fn fully_bulged(scene: &Scene) -> Result<Option<(f64, f64)>> {
    let f = |x: f64| scene.energy(x, 0.0).unwrap_or(f64::INFINITY);
    let top = scene.half_angle_max();
    let n = 96;
    let xs: Vec<f64> = (0..=n).map(|i| top * i as f64 / n as f64).collect();
    let fs: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
    let mut best: Option<(f64, f64)> = None;
    for i in 1..=n {
        let left_ok = fs[i] <= fs[i - 1];
        let right_ok = i == n || fs[i] <= fs[i + 1];
        if !(fs[i].is_finite() && left_ok && right_ok) {
            continue;
        }
        let (x, fx) = brent_min(f, xs[i - 1], xs[(i + 1).min(n)], 1e-12)?;
        let cand = if fx <= fs[i] { (x, fx) } else { (xs[i], fs[i]) };
        // A minimum that slid to δ/2 = 0 is the extruded corner, not a bulged state.
        if cand.0 > 1e-6 && best.is_none_or(|b| cand.1 < b.1) {
            best = Some(cand);
        }
    }
    Ok(best)
}

/// Everything the `tip` and `screened` commands report, energies relative to `reference_energy`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SceneSummary {
    pub vm_reference: VmReference,
    pub reference_energy: f64,
    pub local_min: LocalMinimum,
    pub local_min_delta_e: f64,
    /// Area of the outer (basal) interface at the local minimum: ζ b² + π h_b².
    pub local_min_outer_area: f64,
    pub extruded_energy: f64,
    pub extruded_delta_e: f64,
    /// The fully bulged local minimum (a = 0, δ/2 > 0), if E(δ/2, 0) has one.
    pub fully_bulged_half_angle: Option<f64>,
    pub fully_bulged_delta_e: Option<f64>,
}

/// Summarise a bubbly scene: VM reference (of `reference`, the scene with the defect at the tissue's
/// tensions), local minimum descended from this scene's own VM reference, extruded and fully bulged.
pub fn summarise(scene: &Scene, reference: &Scene) -> Result<SceneSummary> {
    if scene.terms.core != CoreTerm::Bubbly || !scene.terms.has_tissue() {
        return Err(ContinuumError::Domain(
            "summaries need a bubbly scene with tissue terms (tip, screened, line)".into(),
        ));
    }
    let vm_ref = vm_reference(reference)?;
    let own_ref = if scene == reference {
        vm_ref
    } else {
        vm_reference(scene)?
    };
    let mut lm = local_minimum(scene, own_ref.half_angle, own_ref.a)?;
    let fb = fully_bulged(scene)?;
    // A descent that starts on a = 0 (a collapsed VM reference, e.g. Γ = 100) stalls there: the
    // coordinate s = a / a_max degenerates. Along a = 0 it slides, without a barrier, to the fully
    // bulged minimum when that is lower; then that is the local minimum.
    if let Some((x, e)) = fb {
        let on_edge = lm.a <= 1e-12 * scene.cell.a_max(0.0).unwrap_or(1.0).max(1.0);
        let downhill = (1..32).all(|k| {
            let t = lm.half_angle + (x - lm.half_angle) * k as f64 / 32.0;
            scene.energy(t, 0.0).is_ok_and(|v| v <= lm.energy)
        });
        if on_edge && !lm.extruded && e < lm.energy && downhill {
            lm = LocalMinimum {
                half_angle: x,
                a: 0.0,
                energy: e,
                projected_gradient: 0.0,
                converged: true,
                ..lm
            };
        }
    }
    let st = scene.evaluate(lm.half_angle, lm.a)?;
    let e_ex = scene.energy(0.0, 0.0)?;
    Ok(SceneSummary {
        vm_reference: vm_ref,
        reference_energy: vm_ref.energy,
        local_min: lm,
        local_min_delta_e: lm.energy - vm_ref.energy,
        local_min_outer_area: st.core.area_b,
        extruded_energy: e_ex,
        extruded_delta_e: e_ex - vm_ref.energy,
        fully_bulged_half_angle: fb.map(|b| b.0),
        fully_bulged_delta_e: fb.map(|b| b.1 - vm_ref.energy),
    })
}

/// The screened (or line) scene with the defect cell at Γ_defect (both faces).
pub fn with_defect_tension(spec: &SceneSpec, gamma_defect: f64) -> Result<Scene> {
    let mut s = *spec;
    s.defect = Some(Tensions::equal(gamma_defect)?);
    Scene::new(s)
}

/// The critical defect tension: the fold below which the bulged local minimum reached from the VM
/// reference disappears (descent then ends at the extruded corner).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CriticalTension {
    pub gamma_defect_crit: f64,
    /// Bracket width at the end of the bisection.
    pub bracket: f64,
    /// The last bulged minimum (just above the fold).
    pub last_bulged: LocalMinimum,
    pub evaluations: usize,
}

/// How many times [`critical_defect_tension`] continues an unconverged descent.
const MAX_RESTARTS: usize = 3;

/// Solve for Γ_defect^crit: continuation downward from Γ_defect = Γ (warm-started descents), then
/// bisection on the existence of the tracked bulged minimum, to `tol` in Γ_defect.
pub fn critical_defect_tension(spec: &SceneSpec, tol: f64) -> Result<CriticalTension> {
    critical_defect_tension_with(spec, tol, &|sc| sc)
}

/// [`critical_defect_tension`] on scenes changed by `alter` after they are built (e.g. one term
/// switched off in [`Scene::terms`]): what-if folds that show which term a result depends on.
pub fn critical_defect_tension_with(
    spec: &SceneSpec,
    tol: f64,
    alter: &dyn Fn(Scene) -> Scene,
) -> Result<CriticalTension> {
    if !matches!(
        spec.kind,
        SceneKind::Screened | SceneKind::Line | SceneKind::Tip
    ) {
        return Err(ContinuumError::Domain(
            "critical tensions are defined for the tip, screened and line scenes".into(),
        ));
    }
    let g0 = spec.tissue.gamma_a.min(spec.tissue.gamma_b);
    // A descent that stops at its iteration limit neither at a minimum nor at the extruded corner
    // (it can crawl through the bottleneck just below the fold) is continued from where it stopped,
    // so that a non-stationary point is not taken for the bulged minimum.
    let descend = |gd: f64, from: (f64, f64)| -> Result<LocalMinimum> {
        let sc = alter(with_defect_tension(spec, gd)?);
        let mut m = local_minimum(&sc, from.0, from.1)?;
        for _ in 0..MAX_RESTARTS {
            if m.converged || m.extruded {
                break;
            }
            let next = local_minimum(&sc, m.half_angle, m.a)?;
            m = LocalMinimum {
                iterations: m.iterations + next.iterations,
                ..next
            };
        }
        Ok(m)
    };
    // Start: the descent from the VM reference of the scene at Γ_defect = Γ.
    let start_scene = alter(with_defect_tension(spec, g0)?);
    let vm = vm_reference(&start_scene)?;
    let mut evals = 1;
    let mut hi = g0;
    let mut hi_min = descend(hi, (vm.half_angle, vm.a))?;
    if hi_min.extruded {
        return Err(ContinuumError::Domain(format!(
            "no bulged minimum even at Γ_defect = Γ = {g0}: nothing to destabilise"
        )));
    }
    // Continuation: step down until the tracked minimum is lost.
    let mut step = 0.05 * g0;
    let mut lo;
    loop {
        let g = hi - step;
        if g <= 1e-6 {
            return Err(ContinuumError::NoCrossing { lowest: hi });
        }
        let m = descend(g, (hi_min.half_angle, hi_min.a))?;
        evals += 1;
        if m.extruded {
            lo = g;
            break;
        }
        hi = g;
        hi_min = m;
    }
    // Bisection, warm-started from the last bulged minimum above the fold.
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        let m = descend(mid, (hi_min.half_angle, hi_min.a))?;
        evals += 1;
        if m.extruded {
            lo = mid;
        } else {
            hi = mid;
            hi_min = m;
        }
        step = hi - lo;
    }
    let _ = step;
    Ok(CriticalTension {
        gamma_defect_crit: 0.5 * (lo + hi),
        bracket: hi - lo,
        last_bulged: hi_min,
        evaluations: evals,
    })
}

/// Bisection in the tissue tension Γ (Γ_a = Γ_b, defect at the tissue's tension) for the point at
/// which `pred` switches from false (at `lo`) to true (at `hi`), to `tol`.
fn bisect_gamma(
    spec: &SceneSpec,
    lo: f64,
    hi: f64,
    tol: f64,
    what: &str,
    pred: impl Fn(&Scene) -> Result<bool>,
) -> Result<f64> {
    let at = |g: f64| -> Result<bool> {
        let mut s = *spec;
        s.tissue = Tensions::equal(g)?;
        s.defect = None;
        pred(&Scene::new(s)?)
    };
    let (mut lo, mut hi) = (lo, hi);
    if at(lo)? || !at(hi)? {
        return Err(ContinuumError::Domain(format!(
            "{what} does not switch between Γ = {lo} and Γ = {hi}"
        )));
    }
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        if at(mid)? { hi = mid } else { lo = mid }
    }
    Ok(0.5 * (lo + hi))
}

/// The local minimum descended from the scene's own VM reference.
pub fn minimum_from_reference(scene: &Scene) -> Result<LocalMinimum> {
    let vm = vm_reference(scene)?;
    local_minimum(scene, vm.half_angle, vm.a)
}

/// The tissue tension Γ at which the luminal (apical) face of the local minimum collapses (a → 0),
/// by bisection on Γ in [lo, hi] (the minimum must be open at lo and collapsed at hi).
pub fn luminal_collapse_gamma(spec: &SceneSpec, lo: f64, hi: f64, tol: f64) -> Result<f64> {
    bisect_gamma(spec, lo, hi, tol, "the luminal face's collapse", |sc| {
        Ok(minimum_from_reference(sc)?.a < 1e-6)
    })
}

/// Γ at which the VM reference reaches the vertex line's end (the small face collapses in the VM).
pub fn vm_collapse_gamma(spec: &SceneSpec, lo: f64, hi: f64, tol: f64) -> Result<f64> {
    bisect_gamma(spec, lo, hi, tol, "the VM minimum's collapse", |sc| {
        Ok(vm_reference(sc)?.collapsed)
    })
}

/// Γ above which the descent from the VM reference stops at a bulged minimum instead of reaching the
/// extruded corner (`sec:continuum`: "for Γ < 0.5 ... extruded ... without passing over a barrier").
pub fn barrier_gamma(spec: &SceneSpec, lo: f64, hi: f64, tol: f64) -> Result<f64> {
    bisect_gamma(spec, lo, hi, tol, "barrier-free extrusion", |sc| {
        Ok(!minimum_from_reference(sc)?.extruded)
    })
}
