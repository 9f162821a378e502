//! Derived products the figures plot (minimum lines, curves over Γ, the spherical-cap model, ...),
//! built on [`super::solve`]. Each function names the figure panel it serves.

use super::rb::brent_min;
use super::scene::{Evaluation, RbMode, Scene, SceneKind, SceneSpec};
use super::solve::{self, LocalMinimum, VmReference};
use super::tissue::{self, CapArc};
use super::{ContinuumError, Result};
use crate::params::{Formulas, Options, Tensions};
use rayon::prelude::*;
use serde::Serialize;

/// Minimise `f` on [lo, hi]: a scan of `samples` + 1 points, then Brent in the best cell; boundary
/// minima are kept when Brent does not improve on them. Infeasible points should return +∞.
fn minimise_1d(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, samples: usize) -> Result<(f64, f64)> {
    let xs: Vec<f64> = (0..=samples)
        .map(|i| lo + (hi - lo) * i as f64 / samples as f64)
        .collect();
    let (i, fbest) = xs
        .iter()
        .map(|&x| f(x))
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or_else(|| ContinuumError::Solver("no feasible point on the interval".into()))?;
    if hi - lo <= 0.0 {
        return Ok((xs[i], fbest));
    }
    let a = xs[i.saturating_sub(1)];
    let b = xs[(i + 1).min(samples)];
    let (x, fx) = brent_min(f, a, b, 1e-12)?;
    Ok(if fx.is_finite() && fx <= fbest {
        (x, fx)
    } else {
        (xs[i], fbest)
    })
}

/// One point of the core figure's two lines at a fixed half angle (`fig:extrusion_core_energy`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MinimumLinePoint {
    pub half_angle: f64,
    /// The vertex line: a_max(δ/2) (flat caps) and the energy there.
    pub vertex_a: f64,
    pub vertex_energy: f64,
    /// The minimum line: the a in [0, a_max(δ/2)] minimising the scene energy at this δ/2.
    pub min_a: f64,
    pub min_energy: f64,
}

/// The vertex line and the minimum line of a scene at one δ/2 (`fig:extrusion_core_energy`, lower
/// panels; in the core scene the energy is E_core). The minimum line is the edge a_min minimising the
/// energy over a ∈ [0, a_max(δ/2)] (the caption: "finding the edge length a_min that minimizes
/// E_core for a given δ/2"); it may sit at a = 0 (the fully bulged cell).
pub fn minimum_line_point(scene: &Scene, half_angle: f64) -> Result<MinimumLinePoint> {
    let a_max = scene
        .cell
        .a_max(half_angle)
        .ok_or_else(|| super::infeasible("beyond the vertex line's end", half_angle, 0.0))?;
    let vertex_energy = scene.energy(half_angle, a_max)?;
    let f = |a: f64| scene.energy(half_angle, a).unwrap_or(f64::INFINITY);
    let (min_a, min_energy) = minimise_1d(&f, 0.0, a_max, 48)?;
    Ok(MinimumLinePoint {
        half_angle,
        vertex_a: a_max,
        vertex_energy,
        min_a,
        min_energy,
    })
}

/// The half angle at which the vertex line reaches the edge a: the δ/2 with a_max(δ/2) = a
/// (a_max falls monotonically from a_max(0) to 0 at the vertex line's end). For a ≥ a_max(0): 0.
pub fn vertex_line_half_angle(scene: &Scene, a: f64) -> f64 {
    let top = scene.cell.max_half_angle();
    let a0 = scene.cell.a_max(0.0).unwrap_or(0.0);
    if a >= a0 {
        return 0.0;
    }
    if a <= 0.0 {
        return top;
    }
    let (mut lo, mut hi) = (0.0, top);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        match scene.cell.a_max(mid) {
            Some(m) if m >= a => lo = mid,
            _ => hi = mid,
        }
    }
    lo
}

/// The feasible set of the core figure's upper panels projected on (a, E): at each edge a, the
/// lowest and highest energy over the feasible half angles 0 ≤ δ/2 ≤ δ*(a) (a ≤ a_max(δ/2)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FeasibleBand {
    pub a: f64,
    pub energy_min: f64,
    pub energy_max: f64,
}

/// [`FeasibleBand`] on `n_a` edges in [0, a_max(0)], each from `n_half` half angles in
/// [0, min(δ*(a), half_angle_max)] (sampled; the band's edges are accurate to the sampling). Points
/// without a solution are skipped. `half_angle_max` caps the angles (e.g. at the tissue scenes'
/// θ_B; the bare core scene is feasible up to 90° when sin²x cos x never reaches 3η²/(ζ h̃³)).
pub fn feasible_band(
    scene: &Scene,
    half_angle_max: f64,
    n_a: usize,
    n_half: usize,
) -> Result<Vec<FeasibleBand>> {
    if n_a < 2 || n_half < 2 {
        return Err(ContinuumError::Domain(
            "feasible band needs at least 2x2 samples".into(),
        ));
    }
    let a0 = scene.cell.a_max(0.0).unwrap_or(0.0);
    let top = scene.half_angle_max().min(half_angle_max);
    Ok((0..n_a)
        .into_par_iter()
        .filter_map(|j| {
            let a = a0 * j as f64 / (n_a - 1) as f64;
            let h_top = vertex_line_half_angle(scene, a).min(top);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for i in 0..n_half {
                let h = h_top * i as f64 / (n_half - 1) as f64;
                if let Ok(e) = scene.energy(h, a.min(scene.cell.a_max(h).unwrap_or(0.0))) {
                    lo = lo.min(e);
                    hi = hi.max(e);
                }
            }
            (lo.is_finite() && hi.is_finite()).then_some(FeasibleBand {
                a,
                energy_min: lo,
                energy_max: hi,
            })
        })
        .collect())
}

/// One Γ of the tip scene's curves (`fig:energy_landscapes_extrusion` d–f).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TipGammaPoint {
    pub gamma: f64,
    /// The VM reference (the tip-vm minimum); ΔE is relative to its energy.
    pub vm: VmReference,
    /// The local minimum reached by descent from the VM reference.
    pub local_min: LocalMinimum,
    pub local_min_delta_e: f64,
    /// Outer (basal) interface area at the local minimum, ζ b² + π h_b².
    pub local_min_outer_area: f64,
    /// The extruded corner (0, 0): ΔE and its outer area (a unit-volume sphere, (36π)^{1/3}).
    pub extruded_delta_e: f64,
    pub extruded_outer_area: f64,
}

/// The tip scene at each Γ (n-gon, Γ_a = Γ_b = Γ, `options`), in parallel over Γ.
pub fn tip_gamma_sweep(n: u32, gammas: &[f64], options: Options) -> Result<Vec<TipGammaPoint>> {
    gammas
        .par_iter()
        .map(|&gamma| {
            let mut spec = SceneSpec::new(SceneKind::Tip, n, gamma)?;
            spec.options = options;
            let scene = Scene::new(spec)?;
            let s = solve::summarise(&scene, &scene)?;
            let ex = scene.evaluate(0.0, 0.0)?;
            Ok(TipGammaPoint {
                gamma,
                vm: s.vm_reference,
                local_min: s.local_min,
                local_min_delta_e: s.local_min_delta_e,
                local_min_outer_area: s.local_min_outer_area,
                extruded_delta_e: s.extruded_delta_e,
                extruded_outer_area: ex.core.area_b,
            })
        })
        .collect()
}

/// The tension Γ of the tip scene (n-gon, Γ_a = Γ_b = Γ) at which the descent from the VM reference
/// stops ending at the extruded corner: below it extrusion is reached without a barrier
/// (`fig:energy_landscapes_extrusion`: "for Γ < 0.5 ... the extruded case ... can directly be
/// reached"), above it a bulged minimum holds the cell. Bisection on Γ in [lo, hi] to `tol`; the
/// descent must end extruded at `lo` and bulged at `hi`.
pub fn tip_extrusion_threshold_gamma(
    n: u32,
    lo: f64,
    hi: f64,
    tol: f64,
    options: Options,
) -> Result<f64> {
    let mut spec = SceneSpec::new(SceneKind::Tip, n, 1.0)?;
    spec.options = options;
    solve::barrier_gamma(&spec, lo, hi, tol)
}

/// The tip-vm minimum (the defect model of `fig:extrusion_comparison_mean_field_VM` c) at each Γ.
pub fn tipvm_gamma_sweep(n: u32, gammas: &[f64], options: Options) -> Result<Vec<VmReference>> {
    gammas
        .par_iter()
        .map(|&gamma| {
            let mut spec = SceneSpec::new(SceneKind::TipVm, n, gamma)?;
            spec.options = options;
            solve::vm_reference(&Scene::new(spec)?)
        })
        .collect()
}

/// One Γ_defect of the screened scene (`fig:critical_tension_defect` b).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DefectTensionPoint {
    pub gamma_defect: f64,
    /// The local minimum descended from the VM reference of the scene at this Γ_defect.
    pub local_min: LocalMinimum,
    /// ΔE relative to the VM reference with Γ_defect = Γ (the tissue's tension).
    pub local_min_delta_e: f64,
    pub extruded_delta_e: f64,
}

/// The screened (or line) scene of `spec` at each Γ_defect, energies relative to the VM reference of
/// the same scene with the defect at the tissue's tensions (`spec.defect = None`).
pub fn defect_tension_sweep(
    spec: &SceneSpec,
    gammas_defect: &[f64],
) -> Result<Vec<DefectTensionPoint>> {
    let mut base = *spec;
    base.defect = None;
    let reference = Scene::new(base)?;
    let vm = solve::vm_reference(&reference)?;
    gammas_defect
        .par_iter()
        .map(|&gd| {
            let mut s = *spec;
            s.defect = Some(Tensions::equal(gd)?);
            let scene = Scene::new(s)?;
            let own = solve::vm_reference(&scene)?;
            let lm = solve::local_minimum(&scene, own.half_angle, own.a)?;
            let ex = scene.energy(0.0, 0.0)?;
            Ok(DefectTensionPoint {
                gamma_defect: gd,
                local_min: lm,
                local_min_delta_e: lm.energy - vm.energy,
                extruded_delta_e: ex - vm.energy,
            })
        })
        .collect()
}

/// The buckling radius of the spherical-cap model at a half angle on the vertex line: the R_B at
/// which the cap arc has no radial offset, ρ = 0. With ρ = 0 the arc is a sphere centred on the axis,
/// r0/R0 = sin(δ/2) and R_B/R0 = sin θ_B, so R_B = r0 sin θ_B / sin(δ/2). None at δ/2 = 0 (flat).
pub fn spherical_cap_rb(scene: &Scene, half_angle: f64) -> Option<f64> {
    let a = scene.cell.a_max(half_angle)?;
    let r0 = scene.r0(half_angle, a);
    let s = half_angle.sin();
    (s > 0.0 && half_angle < scene.theta_b).then(|| r0 * scene.theta_b.sin() / s)
}

/// The tip-vm scene evaluated on the vertex line at δ/2 with R_B fixed by ρ = 0
/// ([`spherical_cap_rb`]) instead of minimised.
pub fn spherical_cap_energy(scene: &Scene, half_angle: f64) -> Result<Evaluation> {
    let r_b = spherical_cap_rb(scene, half_angle)
        .ok_or_else(|| super::infeasible("spherical cap needs 0 < δ/2 < θ_B", half_angle, 0.0))?;
    let mut fixed = *scene;
    fixed.rb = RbMode::Fixed(r_b);
    solve::vertex_line_energy(&fixed, half_angle)
}

/// The spherical-cap model's state (`fig:extrusion_comparison_mean_field_VM` c, dashed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SphericalCapState {
    pub half_angle: f64,
    pub a: f64,
    pub b: f64,
    pub r_b: f64,
    pub energy: f64,
    /// Apical/basal face area ratio a²/b².
    pub area_ratio: f64,
}

/// The spherical-cap model (`app:verification_mean_field_ico_shells`: "δ/2 is chosen such that it
/// matches R0 with ρ = 0"). Our reading: the tip-vm energy (flat caps, a on the vertex line) with the
/// tissue arc constrained to ρ = 0, i.e. the defect's opening angle follows the ring's own curvature
/// (sin(δ/2) = r0/R0) instead of being free. ρ = 0 ties R_B to δ/2 ([`spherical_cap_rb`]), so
/// "minimised over R_B subject to ρ = 0" is a minimisation over this one-parameter family, done here
/// in δ/2 ∈ (0, δ_max/2] (a scan, then Brent).
pub fn spherical_cap_model(scene: &Scene) -> Result<SphericalCapState> {
    if scene.spec.kind != SceneKind::TipVm {
        return Err(ContinuumError::Domain(
            "the spherical-cap model is a tip-vm product".into(),
        ));
    }
    let top = scene.half_angle_max();
    let f = |h: f64| {
        spherical_cap_energy(scene, h)
            .map(|e| e.terms.total)
            .unwrap_or(f64::INFINITY)
    };
    let (h, _) = minimise_1d(&f, top * 1e-4, top, 96)?;
    let e = spherical_cap_energy(scene, h)?;
    Ok(SphericalCapState {
        half_angle: h,
        a: e.core.a,
        b: e.core.b,
        r_b: e.r_b.unwrap_or(f64::NAN),
        energy: e.terms.total,
        area_ratio: (e.core.a / e.core.b).powi(2),
    })
}

/// [`spherical_cap_model`] at each Γ (n-gon, default options otherwise `options`).
pub fn spherical_cap_gamma_sweep(
    n: u32,
    gammas: &[f64],
    options: Options,
) -> Result<Vec<SphericalCapState>> {
    gammas
        .par_iter()
        .map(|&gamma| {
            let mut spec = SceneSpec::new(SceneKind::TipVm, n, gamma)?;
            spec.options = options;
            spherical_cap_model(&Scene::new(spec)?)
        })
        .collect()
}

/// E_mean with the printed and the corrected ρ² term at one point of a scene, both on the arc the
/// scene itself uses there (its R_B: minimised under its own formulas, or fixed). For the errata figure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanBendingForms {
    pub half_angle: f64,
    pub r0: f64,
    pub r_b: f64,
    pub rho: f64,
    pub radius: f64,
    pub corrected: f64,
    pub printed: f64,
}

/// [`MeanBendingForms`] at (δ/2, a) of a scene with tissue terms.
pub fn mean_bending_forms(scene: &Scene, half_angle: f64, a: f64) -> Result<MeanBendingForms> {
    let ev = scene.evaluate(half_angle, a)?;
    let (r0, r_b) = match (ev.r0, ev.r_b) {
        (Some(r0), Some(r_b)) => (r0, r_b),
        _ => {
            return Err(ContinuumError::Domain(
                "E_mean needs a scene with tissue terms".into(),
            ));
        }
    };
    let arc = CapArc::new(r0, r_b, half_angle, scene.theta_b)?;
    Ok(MeanBendingForms {
        half_angle,
        r0,
        r_b,
        rho: arc.rho,
        radius: arc.radius,
        corrected: tissue::e_mean(scene.kappa, &arc, Formulas::Corrected),
        printed: tissue::e_mean(scene.kappa, &arc, Formulas::Printed),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn scene(kind: SceneKind, gamma: f64) -> Scene {
        Scene::new(SceneSpec::new(kind, 5, gamma).unwrap()).unwrap()
    }

    #[test]
    fn minimum_line_lies_below_the_vertex_line_and_at_its_minimum() {
        let sc = scene(SceneKind::Core, 0.65);
        for deg in [0.0, 5.0, 15.0, 25.0] {
            let h = f64::to_radians(deg);
            let p = minimum_line_point(&sc, h).unwrap();
            assert!(p.min_energy <= p.vertex_energy + 1e-12, "{p:?}");
            assert!(p.min_a >= 0.0 && p.min_a <= p.vertex_a);
            // No sampled edge does better than the minimum line.
            for k in 0..=50 {
                let a = p.vertex_a * k as f64 / 50.0;
                assert!(sc.energy(h, a).unwrap() >= p.min_energy - 1e-9);
            }
        }
        // Bulging the flat frustum lowers E_core (the paper: "the energy initially decreases").
        let p = minimum_line_point(&sc, 0.0).unwrap();
        assert!(p.min_energy < p.vertex_energy);
    }

    #[test]
    fn vertex_line_half_angle_inverts_a_max() {
        let sc = scene(SceneKind::Core, 1.0);
        for deg in [3.0, 10.0, 18.0] {
            let h = f64::to_radians(deg);
            let a = sc.cell.a_max(h).unwrap();
            assert_relative_eq!(vertex_line_half_angle(&sc, a), h, epsilon = 1e-12);
        }
    }

    #[test]
    fn feasible_band_contains_the_vertex_line() {
        let sc = scene(SceneKind::Core, 1.0);
        let band = feasible_band(&sc, sc.half_angle_max(), 21, 41).unwrap();
        assert!(band.len() >= 20);
        // At each a, the vertex-line point (δ*(a), a) and the flat one (0, a), solved here on their
        // own, lie within the band's [min, max].
        for b in &band {
            let h = vertex_line_half_angle(&sc, b.a).min(sc.half_angle_max());
            let on_line = sc.energy(h, b.a.min(sc.cell.a_max(h).unwrap())).unwrap();
            let flat = sc.energy(0.0, b.a).unwrap();
            for e in [on_line, flat] {
                let tol = 1e-12 * e.abs();
                assert!(
                    b.energy_min - tol <= e && e <= b.energy_max + tol,
                    "{b:?}: {e} outside"
                );
            }
        }
    }

    #[test]
    fn spherical_cap_has_no_radial_offset() {
        let sc = scene(SceneKind::TipVm, 0.9);
        for deg in [2.0, 6.0, 12.0] {
            let h = f64::to_radians(deg);
            let ev = spherical_cap_energy(&sc, h).unwrap();
            let arc = CapArc::new(ev.r0.unwrap(), ev.r_b.unwrap(), h, sc.theta_b).unwrap();
            assert!(arc.rho.abs() < 1e-10 * arc.radius, "{arc:?}");
        }
        let m = spherical_cap_model(&sc).unwrap();
        // The constrained minimum cannot beat the free (R_B-minimised) defect model.
        let free = solve::vm_reference(&sc).unwrap();
        assert!(m.energy >= free.energy - 1e-9, "{m:?} vs {free:?}");
        assert!(m.half_angle > 0.0 && m.half_angle <= sc.half_angle_max());
    }

    #[test]
    fn printed_and_corrected_mean_bending_differ_only_by_the_rho_term() {
        let sc = scene(SceneKind::TipVm, 1.0);
        let h = f64::to_radians(10.0);
        let a = sc.cell.a_max(h).unwrap();
        let m = mean_bending_forms(&sc, h, a).unwrap();
        let ev = sc.evaluate(h, a).unwrap();
        assert_relative_eq!(m.corrected, ev.terms.mean, max_relative = 1e-12);
        let arc = CapArc::new(m.r0, m.r_b, h, sc.theta_b).unwrap();
        let rho_part = tissue::e_mean_rho_part(&arc, Formulas::Corrected);
        assert_relative_eq!(
            m.printed - m.corrected,
            sc.kappa * std::f64::consts::PI * rho_part * (m.radius - 1.0),
            max_relative = 1e-9
        );
    }

    #[test]
    fn extrusion_threshold_is_bracketed_by_the_sweep() {
        let g = tip_extrusion_threshold_gamma(5, 0.3, 1.0, 1e-3, Options::default()).unwrap();
        let t = tip_gamma_sweep(5, &[g - 2e-3, g + 2e-3], Options::default()).unwrap();
        assert!(
            t[0].local_min.extruded && !t[1].local_min.extruded,
            "{g}: {t:?}"
        );
        assert!(tip_extrusion_threshold_gamma(5, 0.8, 1.0, 1e-3, Options::default()).is_err());
    }

    #[test]
    fn sweeps_run() {
        let t = tip_gamma_sweep(5, &[0.35, 1.0], Options::default()).unwrap();
        assert!(
            t[0].local_min.extruded,
            "Γ = 0.35 descends to extrusion: {:?}",
            t[0]
        );
        assert!(
            !t[1].local_min.extruded,
            "Γ = 1.0 keeps a bulged minimum: {:?}",
            t[1]
        );
        assert_relative_eq!(
            t[1].extruded_outer_area,
            (36.0 * std::f64::consts::PI).cbrt(),
            max_relative = 1e-9
        );
        let mut spec = SceneSpec::new(SceneKind::Screened, 5, 0.9).unwrap();
        spec.rbg_over_h = Some(5.0);
        let d = defect_tension_sweep(&spec, &[0.9, 0.3]).unwrap();
        assert!(d[0].local_min_delta_e <= 1e-9);
        assert!(d[1].local_min.extruded);
    }
}
