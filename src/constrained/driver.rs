//! The minimisation loop on the manifold {V_b(x) = V₀,b}: a search direction (L-BFGS on the
//! projected gradient, or a projected Newton step from the problem's KKT system with a
//! Levenberg–Marquardt shift μ, raised ×10 until the step descends and lowered ×10 after every
//! full step), projected onto the tangent space; a backtracking line search whose trial points
//! are pulled back onto the manifold; a typed [`Termination`].
//!
//! Near convergence energy differences sink below round-off, so the line search then accepts on
//! the directional derivative (or, for Newton, a falling gradient norm) instead of on Armijo.
//! Rigid motions are exact zero modes of E and V: the projected gradient has no component along
//! them, so they never enter a direction.
//!
//! The loop's whole state is a [`SolverState`] (positions, gradients, multipliers, the L-BFGS
//! memory, μ, the counters, the stall test's memory): the observer sees it after every accepted
//! step, and a run resumed from it continues exactly as the uninterrupted run would have.
//! Results depend on iteration limits only; `max_seconds` is a safety net that flags the run.

use super::lbfgs::Memory;
use super::{Basis, Problem, Result, SolveError, Workspace, dotv};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Which direction the loop takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Method {
    /// Limited-memory BFGS on the constraint manifold: cheap steps, but thousands of them at
    /// refinement level ≥ 1 of a BVM mesh, where tangential sliding of vertices in nearly flat
    /// interfaces is soft.
    Lbfgs,
    /// Projected Newton: the problem's sparse Hessian of the Lagrangian, a KKT step with a
    /// Levenberg–Marquardt shift raised until the step descends; converges quadratically, soft
    /// modes included, at the price of a sparse factorisation per step. Where the landscape is not
    /// smooth it can stall (at BVM level ≥ 2 the free-vertex problem has no smooth minimum). Needs
    /// a second-order problem.
    Newton,
    /// L-BFGS until the projected gradient is below [`SolverOptions::newton_switch`], then Newton
    /// (first-order problems stay with L-BFGS).
    Auto,
    /// Newton; if it has not converged within [`SolverOptions::newton_max_steps`] steps, or its
    /// gradient norm grew above 10× the starting one, L-BFGS from the start point instead (the
    /// Newton steps are discarded, so the result is L-BFGS's). First-order problems run L-BFGS.
    #[default]
    NewtonOrLbfgs,
}

/// When a run that is not converging gives up (a minimum on a collapsed face, where the energy is
/// not differentiable, otherwise runs to the limits).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum StallTest {
    Never,
    /// The projected-gradient norm has not halved in this many iterations.
    GradientNotHalved {
        iterations: usize,
    },
    /// The energy fell by less than `rtol`·|E| over a window of this many iterations.
    EnergyWindow {
        window: usize,
        rtol: f64,
    },
}

/// Settings of [`minimise`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverOptions {
    /// Converged when the Euclidean norm of the projected gradient (all coordinates) is below this.
    pub tol: f64,
    /// The deterministic limit on accepted-or-failed iterations.
    pub max_iter: usize,
    /// L-BFGS memory.
    pub memory: usize,
    /// Restoration target: max |V − V₀| after every accepted step (capped at 1e-10).
    pub vol_tol: f64,
    /// Wall-clock safety net in seconds (None: none); a run stopped by it says so.
    pub max_seconds: Option<f64>,
    pub stall: StallTest,
    /// Record (seconds, energy) after every accepted step in the report's `trace`.
    pub trace: bool,
    pub method: Method,
    /// [`Method::Auto`]: switch from L-BFGS to Newton below this projected-gradient norm.
    pub newton_switch: f64,
    /// [`Method::NewtonOrLbfgs`]: Newton steps allowed before falling back to L-BFGS.
    pub newton_max_steps: usize,
}

impl SolverOptions {
    /// The VM shells' settings: L-BFGS, stalled when the gradient has not halved in 2000 steps.
    pub fn vm() -> Self {
        Self {
            max_iter: 200_000,
            stall: StallTest::GradientNotHalved { iterations: 2000 },
            method: Method::Lbfgs,
            ..Self::bvm()
        }
    }

    /// The BVM meshes' settings: Newton falling back to L-BFGS, stalled when the energy fell by
    /// less than 1e-12 relative over 3000 steps.
    pub fn bvm() -> Self {
        Self {
            tol: 1e-8,
            max_iter: 100_000,
            memory: 30,
            vol_tol: 1e-12,
            max_seconds: None,
            stall: StallTest::EnergyWindow {
                window: 3000,
                rtol: 1e-12,
            },
            trace: false,
            method: Method::NewtonOrLbfgs,
            newton_switch: 1e-3,
            newton_max_steps: 100,
        }
    }

    fn check(&self) -> Result<()> {
        for (what, value) in [("tolerance", self.tol), ("volume tolerance", self.vol_tol)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SolveError::BadOption { what, value });
            }
        }
        Ok(())
    }
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self::bvm()
    }
}

/// Why a stalled run gave up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Stall {
    GradientNotHalved {
        iterations: usize,
    },
    EnergyWindow {
        fell: f64,
        window: usize,
    },
    /// No step along the direction (nor along steepest descent) lowered the energy.
    LineSearch,
}

/// Why a minimisation stopped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Termination {
    /// The projected-gradient norm fell below `tol` with every volume within the tolerance.
    Converged {
        grad_norm: f64,
        tol: f64,
    },
    IterationLimit {
        limit: usize,
        grad_norm: f64,
    },
    /// The wall-clock safety net.
    TimeLimit {
        seconds: f64,
        grad_norm: f64,
    },
    Stalled {
        stall: Stall,
        grad_norm: f64,
    },
    /// The gradient test passed but the volumes could not be restored to the tolerance.
    VolumeError {
        error: f64,
        tol: f64,
    },
    StoppedByObserver,
    /// A loop of rounds (e.g. regularisation's) used up its rounds before its fixed point.
    RoundLimit {
        rounds: usize,
    },
}

impl Termination {
    pub fn is_converged(&self) -> bool {
        matches!(self, Termination::Converged { .. })
    }
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Termination::Converged { grad_norm, tol } => {
                write!(f, "projected-gradient norm {grad_norm:.3e} < tol {tol:.1e}")
            }
            Termination::IterationLimit { limit, grad_norm } => write!(
                f,
                "not converged: iteration limit {limit} reached, gradient norm {grad_norm:.3e}"
            ),
            Termination::TimeLimit { seconds, grad_norm } => write!(
                f,
                "not converged: time limit {seconds} s reached, gradient norm {grad_norm:.3e}"
            ),
            Termination::Stalled { stall, grad_norm } => match stall {
                Stall::GradientNotHalved { iterations } => write!(
                    f,
                    "not converged: stalled, gradient norm {grad_norm:.3e} has not halved in \
                     {iterations} iterations (non-smooth minimum, e.g. a collapsing face)"
                ),
                Stall::EnergyWindow { fell, window } => write!(
                    f,
                    "not converged: stalled, energy fell by {fell:.2e} over the last {window} \
                     iterations with gradient norm {grad_norm:.3e} (non-smooth minimum, e.g. a \
                     collapsing face)"
                ),
                Stall::LineSearch => write!(
                    f,
                    "not converged: line search failed, gradient norm {grad_norm:.3e}"
                ),
            },
            Termination::VolumeError { error, tol } => {
                write!(f, "not converged: volume error {error:.3e} above {tol:.1e}")
            }
            Termination::StoppedByObserver => write!(f, "not converged: stopped by observer"),
            Termination::RoundLimit { rounds } => {
                write!(f, "not converged: round limit {rounds} reached")
            }
        }
    }
}

/// What a minimisation did and where it ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub termination: Termination,
    pub iterations: usize,
    pub energy: f64,
    pub initial_energy: f64,
    /// Euclidean norm of the projected gradient at the end.
    pub grad_norm: f64,
    /// max_b |V_b − V₀,b| at the end.
    pub max_volume_error: f64,
    /// Lagrange multipliers (pressures) of the constraints: ∇E = Σ λ_b ∇V_b on the manifold.
    pub pressures: Vec<f64>,
    pub energy_evaluations: usize,
    pub cg_iterations: usize,
    /// Sparse factorisations and Newton steps (of `iterations`).
    pub factorisations: usize,
    pub newton_iterations: usize,
    pub method: Method,
    pub wall_seconds: f64,
    /// (seconds, energy) after each accepted step, if asked for.
    #[serde(skip)]
    pub trace: Vec<(f64, f64)>,
}

impl Report {
    pub fn converged(&self) -> bool {
        self.termination.is_converged()
    }

    /// Seconds until the energy first came within `rtol`·|target| of `target` (None: never).
    pub fn time_to(&self, target: f64, rtol: f64) -> Option<f64> {
        self.trace
            .iter()
            .find(|(_, e)| (e - target).abs() <= rtol * target.abs())
            .map(|(t, _)| *t)
    }
}

/// The start point kept by [`Method::NewtonOrLbfgs`] to restart L-BFGS from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartPoint {
    pub x: Vec<f64>,
    pub g: Vec<f64>,
    pub p: Vec<f64>,
    pub lambda: Vec<f64>,
    pub energy: f64,
    pub grad_norm: f64,
}

/// The loop's whole state after an accepted step: enough to continue bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverState {
    /// Positions (on the manifold), gradient, projected gradient, multipliers and the warm start
    /// of the direction's projection.
    pub x: Vec<f64>,
    pub g: Vec<f64>,
    pub p: Vec<f64>,
    pub lambda: Vec<f64>,
    pub lambda_d: Vec<f64>,
    pub energy: f64,
    pub grad_norm: f64,
    pub initial_energy: f64,
    pub iteration: usize,
    pub evaluations: usize,
    pub cg_iterations: usize,
    pub factorisations: usize,
    pub newton_iterations: usize,
    /// The method making the steps now ([`Method::Lbfgs`] or [`Method::Newton`]).
    pub current: Method,
    pub mu: f64,
    pub fails: usize,
    pub memory: Memory,
    /// Stall tests: the best gradient norm and its iteration; the energy at the window's start
    /// and the window's start iteration.
    pub best: f64,
    pub best_iter: usize,
    pub energy_window: f64,
    pub last_check: usize,
    pub start: Option<StartPoint>,
    pub bases: Option<Vec<Basis>>,
    /// The step-length scale, fixed at the start.
    pub step_cap: f64,
    /// Wall-clock seconds spent up to this state.
    pub seconds: f64,
    pub trace: Vec<(f64, f64)>,
    /// [`Method::NewtonOrLbfgs`]: whether the L-BFGS fallback has had its Newton polish (one per
    /// run), and the Newton steps made before the current Newton attempt began.
    #[serde(default)]
    pub polished: bool,
    #[serde(default)]
    pub newton_base: usize,
}

/// What the observer sees after every accepted step.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    pub iteration: usize,
    pub energy: f64,
    /// Euclidean norm of the projected gradient.
    pub grad_norm: f64,
    /// Wall-clock seconds since the start of this minimisation (resumed runs included).
    pub seconds: f64,
    /// The method that made this step (L-BFGS or Newton).
    pub method: Method,
    /// The whole state: positions on the manifold, the projected gradient (e.g. to see which
    /// collapsing elements are pulled shut), and everything a checkpoint needs.
    pub state: &'a SolverState,
}

/// The observer's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    Continue,
    /// End now; the report's termination is [`Termination::StoppedByObserver`].
    Stop,
}

/// How one call runs besides the problem and options: who watches it, the workspace it may reuse
/// (kept for the next call while the Jacobian pattern stays), and a state to resume from.
pub struct Session<'a> {
    pub observer: &'a mut dyn FnMut(&Progress<'_>) -> Control,
    pub workspace: &'a mut Option<Workspace>,
    pub resume: Option<SolverState>,
}

/// Minimise the problem's energy from `x` (or from `session.resume`) at its constraint targets;
/// `x` is left at the last accepted point in every case. Converged only if the projected-gradient
/// norm is below `opts.tol` and every volume is within `opts.vol_tol` (capped at 1e-10).
pub fn minimise(
    problem: &mut dyn Problem,
    x: &mut Vec<f64>,
    opts: &SolverOptions,
    session: Session<'_>,
) -> Result<Report> {
    opts.check()?;
    if x.len() != problem.n_dof() {
        return Err(SolveError::Resume("positions of the wrong length"));
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(SolveError::NonFiniteStart { what: "positions" });
    }
    let has_hessian = problem.second_order().is_some();
    if opts.method == Method::Newton && !has_hessian {
        return Err(SolveError::NoHessian {
            method: opts.method,
        });
    }
    let clock = Instant::now();
    let ndof = x.len();
    let vol_tol = opts.vol_tol.min(1e-10);
    let targets = problem.targets();
    let nb = targets.len();
    let mut ws = match session.workspace.take() {
        Some(ws) if ws.fits(problem) => ws,
        _ => Workspace::new(problem),
    };
    ws.cg_iterations = 0;
    let observer = session.observer;
    let fact_base = problem.second_order().map_or(0, |s| s.factorisations());
    let mut st = match session.resume {
        Some(st) => {
            if st.x.len() != ndof || st.lambda.len() != nb {
                return Err(SolveError::Resume("state of another topology"));
            }
            ws.bases = st.bases.clone();
            // The state is on the manifold: this only re-evaluates the Jacobian and Gram matrix
            // there, as the accepted step left them.
            let mut xr = st.x.clone();
            ws.restore(problem, &mut xr, &targets, vol_tol, 8)?;
            ws.cg_iterations = st.cg_iterations;
            st
        }
        None => start_state(problem, &mut ws, x, opts, &targets, vol_tol, has_hessian)?,
    };
    let fact_base = fact_base.saturating_sub(st.factorisations);
    let seconds_before = st.seconds;
    let seconds = |clock: &Instant| seconds_before + clock.elapsed().as_secs_f64();
    let method = opts.method;
    let mut d = vec![0.0; ndof];
    let mut xt = vec![0.0; ndof];
    let mut gt = vec![0.0; ndof];
    let mut pt = vec![0.0; ndof];
    let step_cap = st.step_cap;
    let termination = loop {
        let gnorm = st.grad_norm;
        match opts.stall {
            StallTest::Never => {}
            StallTest::GradientNotHalved { iterations } => {
                if gnorm < 0.5 * st.best {
                    st.best = gnorm;
                    st.best_iter = st.iteration;
                }
                if gnorm >= opts.tol && st.iteration - st.best_iter > iterations.max(1) {
                    break Termination::Stalled {
                        stall: Stall::GradientNotHalved { iterations },
                        grad_norm: gnorm,
                    };
                }
            }
            StallTest::EnergyWindow { window, rtol } => {
                if window > 0 && st.iteration >= st.last_check + window {
                    st.last_check = st.iteration;
                    let fell = st.energy_window - st.energy;
                    if fell < rtol * st.energy.abs() {
                        // NewtonOrLbfgs: the L-BFGS fallback stalled close to a minimum gets one
                        // Newton attempt from where it stands (Newton from the start had failed;
                        // from here it may converge: the 200-cell random shell's level 0, seed 2,
                        // Γ = 0.9, stalled at |p| = 3.9e-6 where one Newton step gives 1.6e-7).
                        if method == Method::NewtonOrLbfgs
                            && st.current == Method::Lbfgs
                            && has_hessian
                            && !st.polished
                            && gnorm < opts.newton_switch
                        {
                            st.polished = true;
                            st.current = Method::Newton;
                            st.newton_base = st.newton_iterations;
                            st.start = Some(StartPoint {
                                x: st.x.clone(),
                                g: st.g.clone(),
                                p: st.p.clone(),
                                lambda: st.lambda.clone(),
                                energy: st.energy,
                                grad_norm: gnorm,
                            });
                        } else {
                            break Termination::Stalled {
                                stall: Stall::EnergyWindow { fell, window },
                                grad_norm: gnorm,
                            };
                        }
                    }
                    st.energy_window = st.energy;
                }
            }
        }
        if gnorm < opts.tol {
            break Termination::Converged {
                grad_norm: gnorm,
                tol: opts.tol,
            };
        }
        if st.iteration >= opts.max_iter {
            break Termination::IterationLimit {
                limit: opts.max_iter,
                grad_norm: gnorm,
            };
        }
        if let Some(tmax) = opts.max_seconds {
            if seconds(&clock) > tmax {
                break Termination::TimeLimit {
                    seconds: tmax,
                    grad_norm: gnorm,
                };
            }
        }
        st.iteration += 1;
        if st.current == Method::Lbfgs
            && method == Method::Auto
            && has_hessian
            && gnorm < opts.newton_switch
        {
            st.current = Method::Newton;
        }
        if st.current == Method::Newton
            && method == Method::NewtonOrLbfgs
            && let Some(start) = &st.start
            && (st.newton_iterations - st.newton_base >= opts.newton_max_steps
                || gnorm > 10.0 * start.grad_norm)
        {
            // Newton did not converge: L-BFGS from the start.
            let start = st.start.take().expect("checked");
            st.current = Method::Lbfgs;
            st.x = start.x;
            st.g = start.g;
            st.p = start.p;
            st.lambda = start.lambda;
            st.energy = start.energy;
            st.grad_norm = start.grad_norm;
            st.energy_window = st.energy;
        }
        let gnorm = st.grad_norm;
        let e = st.energy;
        let mut slope = f64::NAN;
        let mut first_try_full = false;
        if st.current == Method::Newton {
            st.newton_iterations += 1;
            ws.volumes_jac(problem, &st.x);
            let so = problem
                .second_order()
                .expect("Newton needs a second-order problem");
            so.prepare(&st.x, &st.lambda, ws.bases.as_deref())
                .map_err(SolveError::SecondOrder)?;
            for _try in 0..30 {
                if let Ok(res) = so.solve(&ws.jac, st.mu, &st.p, &mut d) {
                    if res < 1e-8 {
                        ws.project(&mut d, &mut st.lambda_d);
                        let s = dotv(&st.p, &d);
                        let dn = dotv(&d, &d).sqrt();
                        if s < -1e-12 * gnorm * dn {
                            slope = s;
                            break;
                        }
                    }
                }
                st.mu = (st.mu * 10.0).max(1e-8);
            }
            st.factorisations = so.factorisations() - fact_base;
            if slope.is_nan() {
                d.iter_mut().zip(&st.p).for_each(|(di, pi)| *di = -pi);
                slope = -gnorm * gnorm;
            } else {
                first_try_full = true;
            }
        } else {
            st.memory.direction(&st.p, &mut d);
            ws.project(&mut d, &mut st.lambda_d);
            slope = dotv(&st.p, &d);
            if !(slope < 0.0) {
                st.memory.clear();
                d.iter_mut().zip(&st.p).for_each(|(di, pi)| *di = -pi);
                slope = -gnorm * gnorm;
            }
        }
        let newton = st.current == Method::Newton;
        let dmax = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let cap = if !newton && st.memory.is_empty() {
            0.05 * step_cap
        } else {
            0.3 * step_cap
        };
        let mut alpha = if dmax > cap { cap / dmax } else { 1.0 };
        let full = alpha == 1.0 && first_try_full;
        let mut accepted = false;
        let mut lam_t = st.lambda.clone();
        let mut et = e;
        let mut n_ls = 0;
        for _ls in 0..60 {
            n_ls += 1;
            xt.iter_mut()
                .zip(st.x.iter().zip(&d))
                .for_each(|(t, (xi, di))| *t = xi + alpha * di);
            if ws.restore(problem, &mut xt, &targets, vol_tol, 8).is_err() {
                alpha *= 0.25;
                continue;
            }
            et = problem.energy_grad(&xt, &mut gt);
            st.evaluations += 1;
            pt.copy_from_slice(&gt);
            ws.project(&mut pt, &mut lam_t);
            let slope_t = dotv(&pt, &d);
            let noise = 1e-12 * e.abs().max(1.0);
            let armijo = et <= e + 1e-4 * alpha * slope;
            let in_noise = (alpha * slope).abs() < noise && (et - e).abs() < 10.0 * noise;
            let curvature_ok = slope_t <= 0.9 * slope.abs();
            let newton_ok = newton && in_noise && dotv(&pt, &pt).sqrt() < gnorm;
            if et.is_finite() && ((armijo && !in_noise) || (in_noise && curvature_ok) || newton_ok)
            {
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if newton {
            if accepted && full && n_ls == 1 {
                st.mu = (st.mu * 0.1).max(1e-10);
            } else if !(accepted && n_ls <= 2) {
                st.mu = (st.mu * 10.0).max(1e-8);
            }
        }
        if !accepted {
            st.fails += 1;
            st.memory.clear();
            // Leave the workspace at x again.
            let mut xr = st.x.clone();
            ws.restore(problem, &mut xr, &targets, vol_tol, 8)?;
            if st.fails > 3 + 10 * newton as usize {
                break Termination::Stalled {
                    stall: Stall::LineSearch,
                    grad_norm: gnorm,
                };
            }
            continue;
        }
        st.fails = 0;
        if !newton {
            st.memory.push(&xt, &st.x, &pt, &st.p);
        }
        std::mem::swap(&mut st.x, &mut xt);
        std::mem::swap(&mut st.g, &mut gt);
        std::mem::swap(&mut st.p, &mut pt);
        st.lambda.copy_from_slice(&lam_t);
        st.energy = et;
        st.grad_norm = dotv(&st.p, &st.p).sqrt();
        st.cg_iterations = ws.cg_iterations;
        st.seconds = seconds(&clock);
        if opts.trace {
            st.trace.push((st.seconds, st.energy));
        }
        let ctl = observer(&Progress {
            iteration: st.iteration,
            energy: st.energy,
            grad_norm: st.grad_norm,
            seconds: st.seconds,
            method: st.current,
            state: &st,
        });
        if ctl == Control::Stop {
            break Termination::StoppedByObserver;
        }
    };
    // The workspace at the last accepted x, for the final volume error.
    let mut xr = st.x.clone();
    ws.restore(problem, &mut xr, &targets, vol_tol, 8)?;
    let max_volume_error = ws.vol_error(&targets);
    let termination = match termination {
        Termination::Converged { .. } if max_volume_error > vol_tol => Termination::VolumeError {
            error: max_volume_error,
            tol: vol_tol,
        },
        t => t,
    };
    let cg_iterations = ws.cg_iterations;
    *session.workspace = Some(ws);
    *x = st.x;
    Ok(Report {
        termination,
        iterations: st.iteration,
        energy: st.energy,
        initial_energy: st.initial_energy,
        grad_norm: st.grad_norm,
        max_volume_error,
        pressures: st.lambda,
        energy_evaluations: st.evaluations,
        cg_iterations,
        factorisations: st.factorisations,
        newton_iterations: st.newton_iterations,
        method,
        wall_seconds: seconds(&clock),
        trace: st.trace,
    })
}

/// The state at the start: x restored onto the manifold, the bases fixed there, the energy, the
/// projected gradient and the first method.
fn start_state(
    problem: &mut dyn Problem,
    ws: &mut Workspace,
    x: &[f64],
    opts: &SolverOptions,
    targets: &[f64],
    vol_tol: f64,
    has_hessian: bool,
) -> Result<SolverState> {
    let ndof = x.len();
    let nb = targets.len();
    let mut x = x.to_vec();
    ws.bases = None;
    ws.restore_from_start(problem, &mut x, targets, vol_tol)?;
    let bases = problem.bases(&x);
    if bases.is_some() {
        ws.set_bases(problem, &x, bases.clone());
    }
    let mut g = vec![0.0; ndof];
    let e = problem.energy_grad(&x, &mut g);
    if !e.is_finite() {
        return Err(SolveError::NonFiniteStart { what: "energy" });
    }
    let mut lambda = vec![0.0; nb];
    let mut p = g.clone();
    ws.project(&mut p, &mut lambda);
    let gnorm = dotv(&p, &p).sqrt();
    let current = match opts.method {
        _ if !has_hessian => Method::Lbfgs,
        Method::Auto if gnorm >= opts.newton_switch => Method::Lbfgs,
        Method::Auto | Method::NewtonOrLbfgs => Method::Newton,
        m => m,
    };
    let start =
        (opts.method == Method::NewtonOrLbfgs && current == Method::Newton).then(|| StartPoint {
            x: x.clone(),
            g: g.clone(),
            p: p.clone(),
            lambda: lambda.clone(),
            energy: e,
            grad_norm: gnorm,
        });
    let trace = if opts.trace {
        vec![(0.0, e)]
    } else {
        Vec::new()
    };
    let step_cap = problem.step_scale(&x);
    Ok(SolverState {
        x,
        g,
        p,
        lambda,
        lambda_d: vec![0.0; nb],
        energy: e,
        grad_norm: gnorm,
        initial_energy: e,
        iteration: 0,
        evaluations: 1,
        cg_iterations: ws.cg_iterations,
        factorisations: 0,
        newton_iterations: 0,
        current,
        mu: 1e-3,
        fails: 0,
        memory: Memory::new(opts.memory),
        best: gnorm,
        best_iter: 0,
        energy_window: e,
        last_check: 0,
        start,
        bases,
        step_cap,
        seconds: 0.0,
        trace,
        polished: false,
        newton_base: 0,
    })
}
