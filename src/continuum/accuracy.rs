//! Speed against error of the continuum solvers: each solver run at a ladder of tolerances, timed,
//! and compared with its own converged answer. Used by `cargo bench --bench continuum` and by the
//! `speed_vs_error` figure (which measures it itself when no benchmark table is present).

use super::Result;
use super::scene::{Scene, SceneKind, SceneSpec};
use super::solve;
use serde::Serialize;
use std::time::Instant;

/// One rung of the ladder: a solver at one tolerance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedError {
    pub solver: String,
    pub tolerance: f64,
    /// Median wall time of one solve, in microseconds.
    pub time_us: f64,
    /// Largest relative error against the converged answer.
    pub error: f64,
}

fn median_secs<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    let mut ts: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(f());
            t.elapsed().as_secs_f64()
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    ts[ts.len() / 2]
}

/// The cap root (E_core on a 40×40 grid under the vertex line, pentagon, Γ = 0.9) at tolerances
/// 1e-4 … 1e-14 against 1e-15, and the critical defect tension (screened, Γ = 0.9, R_bg/h̃ = 5) at
/// 1e-2 … 1e-8 against 1e-11. `reps` timings per rung (median).
pub fn speed_vs_error(reps: usize) -> Result<Vec<SpeedError>> {
    let mut out = Vec::new();
    let core = SceneSpec::new(SceneKind::Core, 5, 0.9)?;
    let sc = Scene::new(core)?;
    let top = sc.half_angle_max().min(sc.cell.max_half_angle());
    let pts: Vec<(f64, f64)> = (0..40)
        .flat_map(|i| (0..40).map(move |j| (i, j)))
        .filter_map(|(i, j)| {
            let h = top * i as f64 / 40.0;
            sc.cell.a_max(h).map(|m| (h, m * j as f64 / 40.0))
        })
        .collect();
    let energies = |tol: f64| -> Result<Vec<f64>> {
        let mut s = core;
        s.cap_tol = tol;
        let sc = Scene::new(s)?;
        pts.iter()
            .map(|&(h, a)| sc.core_state(h, a).map(|c| c.energy))
            .collect()
    };
    let exact = energies(1e-15)?;
    for tol in [1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 1e-14] {
        let t = median_secs(reps, || energies(tol));
        let e = energies(tol)?;
        let err = e
            .iter()
            .zip(&exact)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max);
        out.push(SpeedError {
            solver: "cap root (E_core, per point)".into(),
            tolerance: tol,
            time_us: t / pts.len() as f64 * 1e6,
            error: err,
        });
    }
    let mut crit = SceneSpec::new(SceneKind::Screened, 5, 0.9)?;
    crit.rbg_over_h = Some(5.0);
    let exact = solve::critical_defect_tension(&crit, 1e-11)?.gamma_defect_crit;
    for tol in [1e-2, 1e-3, 1e-4, 1e-6, 1e-8] {
        let t = median_secs(reps, || solve::critical_defect_tension(&crit, tol));
        let c = solve::critical_defect_tension(&crit, tol)?.gamma_defect_crit;
        out.push(SpeedError {
            solver: "critical tension".into(),
            tolerance: tol,
            time_us: t * 1e6,
            error: ((c - exact) / exact).abs(),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    /// Errors shrink with the tolerance (fall at every rung of a solver's ladder, until they
    /// reach rounding, 1e-14) and stay within a small factor of it.
    #[test]
    fn errors_follow_the_tolerance() {
        let rows = super::speed_vs_error(1).unwrap();
        for r in &rows {
            assert!(r.time_us > 0.0 && r.error.is_finite(), "{r:?}");
            assert!(r.error <= 10.0 * r.tolerance, "{r:?}");
        }
        for solver in ["cap root (E_core, per point)", "critical tension"] {
            let ladder: Vec<_> = rows.iter().filter(|r| r.solver == solver).collect();
            assert!(ladder.len() >= 5, "{solver}");
            for w in ladder.windows(2) {
                assert!(w[1].tolerance < w[0].tolerance);
                assert!(
                    w[1].error < w[0].error || w[1].error <= 1e-14,
                    "{solver}: error did not shrink from {:?} to {:?}",
                    w[0],
                    w[1]
                );
            }
            // The loosest rung is not already at the reference (else nothing shrinks): measured
            // errors are 0.05–1 × the tolerance.
            assert!(
                ladder[0].error >= 1e-2 * ladder[0].tolerance,
                "{:?}",
                ladder[0]
            );
        }
    }
}
