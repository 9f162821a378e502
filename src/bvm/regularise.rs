//! A well-posed discretisation for refinement levels ≥ 2.
//!
//! With every vertex free, the refined BVM has no smooth minimum: tangential sliding of the
//! vertices inside an interface (and along a junction line) changes the energy only through the
//! discretisation error, and lowers it slowly by squeezing triangles toward zero area. Surface
//! Evolver users fix the tangential positions by a rule and minimise only the normal ones: vertex
//! averaging (`V`) alternated with `hessian_normal`. The same here:
//!
//! 1. [`average_tangentially`]: each vertex inside an interface moves, within its tangent plane,
//!    to the area-weighted centroid of its star; each junction point (not a VM corner) moves along
//!    its junction line to the midpoint of its two junction neighbours;
//! 2. a [`Motion::NormalJunctions`] minimisation: interior points along their normal, junction
//!    points perpendicular to their line, VM corners free.
//!
//! Rounds repeat until a round's Newton solve converges and neither the round's displacement
//! (rigid motion removed, [`non_rigid_move`]) nor its energy change exceed their tolerances: the
//! result is the normal equilibrium of a uniformly spread triangulation, a fixed point of both
//! steps up to a rigid motion. (The rigid part matters: on a shell without symmetry the free VM
//! corners and the averaged points settle while the whole shell keeps rotating by ~1e-2 of an edge
//! per round, a zero-energy mode.)
//!
//! With [`RegulariseOptions::collapses`], each round ends with the topological repairs of
//! [`super::collapse`] (vanishing junction edges and faces contracted, folds resolved): a random
//! shell's fixed-topology minimum has such elements at every level.

use super::collapse::{CollapseOptions, Collapses, RoundProgress};
use super::energy::V3;
use super::mesh::{BvmError, BvmMesh, Result};
use super::minimise::{BvmReport, Motion, Reuse, minimise_with};
use super::remesh::{CollapsesThenRemesh, RemeshOptions, RemeshReport};
use super::scutoid::{ScutoidOptions, Scutoids, apply_then_split};
use crate::constrained::topology::Change;
use crate::constrained::{Control, SolverOptions, Stall, StallTest, Termination};
use serde::Serialize;

/// Settings of [`minimise_regularised`].
#[derive(Debug, Clone, PartialEq)]
pub struct RegulariseOptions {
    /// The inner (normal-motion) solves: their `tol`, method, time budget per solve; `max_iter`
    /// caps each round's steps. They run with [`Motion::NormalJunctions`] and no stall test.
    pub inner: SolverOptions,
    pub max_rounds: usize,
    /// The whole level's budget of inner steps, summed over its rounds (None: only the rounds
    /// limit): what `--max-iter` means at a regularised level, so that a small limit stops it.
    pub max_iter: Option<usize>,
    /// Jacobi averaging sweeps per round (20: fewest seconds on the (2,0) shell at level 2).
    pub sweeps: usize,
    /// Converged when the round's largest displacement, rigid motion removed ([`Round::shape_move`]),
    /// is below this times the mean edge ...
    pub move_tol: f64,
    /// ... and the energy changed by less than this times |E| over the round.
    pub energy_rtol: f64,
    /// Wall-clock budget of the whole run (None: unlimited).
    pub max_seconds: Option<f64>,
    /// If set, after every round vanishing junction edges and faces are contracted and folds
    /// resolved ([`super::collapse::collapse_step`]) before the next round: the fixed-topology
    /// minimum of a random shell has such elements at every level.
    pub collapses: Option<CollapseOptions>,
    /// With `collapses`: every this many accepted steps of a round's solve, whether a contraction
    /// or fold is already due; if so the solve ends there and the round goes on to it (0: checked
    /// at the round's end only, the default). Why: a vanishing junction segment stops each Newton
    /// step just short of zero length (its three triangles would turn over), so a solve that
    /// reaches the contraction size early otherwise spends the rest of its round crawling; every
    /// step (1) took the 400-cell random shell's level 1 (seed 1, Γ = 0.9) from 8188 Newton steps
    /// to 747, to a different minimum of the fixed topology (4e-5 lower, 346 junction edges contracted
    /// against 363: which junctions vanish depends on the path; docs/shells.md).
    pub collapse_check_every: usize,
    /// If set (with `collapses`), a round whose check contracted and resolved nothing ends with
    /// the scutoid splits that are due ([`super::scutoid`]).
    pub scutoids: Option<ScutoidOptions>,
    /// If set, after every round (and its collapses) the curved polygons are remeshed
    /// ([`super::remesh`]): flips, short-edge collapses, long-edge splits.
    pub remesh: Option<RemeshOptions>,
    /// Anderson acceleration of the rounds' fixed-point map (round start → round end), with this
    /// many earlier rounds remembered (0: plain rounds; default 5). The rounds converge only linearly (a
    /// shape-move factor of 0.81 per round on a 100-cell random shell at level 1, 0.96 on the
    /// 400-cell one); mixing changes the path, not the fixed point. The memory is cleared by
    /// every repair (new topology), and by a round whose solve did not converge.
    pub anderson: usize,
    /// Stop as stalled after this many rounds in a row whose solves did not converge, that
    /// repaired nothing and whose energies all lie within `energy_rtol` × |E| of each other (0:
    /// never). Such rounds repeat one state: a random shell's fixed-topology level 1 (100 cells,
    /// seed 2, Γ = 0.9) sat at E = 342.552459010644, |p| = 0.229 for 2000 steps, 99 % of |p|² at
    /// a face corner closed to 0° beside a five-cell vertex, until its safety net.
    pub stall_rounds: usize,
    /// Damp the rounds once they stop contracting: after this many rounds in a row (each one's
    /// solve converged, nothing repaired, the averaging done) whose shape move is no smaller than
    /// the smallest since the last change, the mixing weight β is halved (from 1, down to 1/8) and
    /// the next start is x + β (g − x) (with Anderson mixing, Walker & Ni's damped form). 0: never.
    /// Why: (12,0), κ_if = 5 on the hexagons, Γ = 0.6, level 1: every solve converges, yet each
    /// moves the hexagon layer by 0.55–0.64 mean edges and the averaging then re-spreads its faces
    /// by 0.4–0.6; the rounds swing without settling, plain or mixed. With β = 1/2 the shape move
    /// falls by 0.88 per round (docs/shells.md, "Row 20"). A repair resets it (new topology).
    pub stagnant_rounds: usize,
}

impl Default for RegulariseOptions {
    fn default() -> Self {
        Self {
            inner: SolverOptions {
                max_iter: 8,
                ..SolverOptions::bvm()
            },
            // The 400-cell random shell's level 1 (seed 1, Γ = 0.9, fixed topology with
            // contractions) converges after 958 rounds (Anderson mixing) or 1109 (plain), 207 of
            // them ending in a contraction; 200 stopped it at |p| = 0.17. The level's step budget
            // (`max_iter`, `--max-iter`) bounds a run as well.
            max_rounds: 2000,
            max_iter: None,
            sweeps: 20,
            move_tol: 1e-6,
            energy_rtol: 1e-11,
            max_seconds: None,
            collapses: None,
            collapse_check_every: 0,
            scutoids: None,
            remesh: None,
            anderson: 5,
            stall_rounds: 50,
            stagnant_rounds: 3,
        }
    }
}

/// One round of [`minimise_regularised`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Round {
    /// Largest move in the averaging's last sweep over the mean edge length: how far the sweeps
    /// are from their own fixed point, not how far the averaging moved the mesh.
    pub max_move: f64,
    /// Largest displacement of the whole averaging (all its sweeps) over the mean edge length:
    /// how far the last solve left the mesh from the spread the averaging asks for.
    pub averaging_move: f64,
    /// Largest displacement over the whole round (averaging and solve), rigid motion removed
    /// ([`non_rigid_move`]), over the mean edge length: the convergence test's measure.
    pub shape_move: f64,
    /// The energy at the start of the round's solve (after the averaging) and at its end: a
    /// round's rise from the last one's `energy` is the averaging's and the repairs' doing.
    pub initial_energy: f64,
    pub energy: f64,
    pub grad_norm: f64,
    pub iterations: usize,
    /// The round's solve: its sparse factorisations (every μ tried counts) and energy
    /// evaluations (every line-search trial counts): what a step cost.
    pub factorisations: usize,
    pub energy_evaluations: usize,
    pub inner_converged: bool,
    /// Whether the round ended in a repair (contraction, fold resolution, scutoid split or
    /// remeshing).
    pub repaired: bool,
    /// Wall-clock seconds since the start of the run, at the end of this round.
    pub seconds: f64,
    /// The weight β the next start was mixed with ([`RegulariseOptions::stagnant_rounds`]).
    pub beta: f64,
}

/// What [`minimise_regularised`] did; `last` is the final inner solve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegularisedReport {
    /// Converged: the last round's inner solve converged, its shape move and energy change are
    /// below `move_tol` and `energy_rtol` (the [`Round`]s say by how much); otherwise the round
    /// or time limit.
    pub termination: Termination,
    pub rounds: Vec<Round>,
    pub last: BvmReport,
    pub wall_seconds: f64,
    /// Rounds that ended in a contraction or fold resolution (with `RegulariseOptions::collapses`),
    /// and what they did.
    pub collapse_rounds: usize,
    pub edges_contracted: usize,
    pub faces_contracted: usize,
    pub folds_resolved: usize,
    /// Scutoid splits made (with `RegulariseOptions::scutoids`).
    pub scutoids: usize,
    /// What remeshing did over the rounds (with `RegulariseOptions::remesh`), and in how many
    /// rounds it changed the mesh.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub remesh: Option<RemeshReport>,
    pub remesh_rounds: usize,
}

impl RegularisedReport {
    pub fn converged(&self) -> bool {
        self.termination.is_converged()
    }

    /// The level reported like a plain minimisation (a ladder's level, the pipeline's summary):
    /// the last solve, with the rounds' termination, their summed iterations, factorisations and
    /// evaluations, and the whole level's seconds.
    pub fn into_level(self) -> BvmReport {
        let mut r = self.last;
        r.solve.termination = self.termination;
        r.solve.iterations = self.rounds.iter().map(|x| x.iterations).sum();
        r.solve.factorisations = self.rounds.iter().map(|x| x.factorisations).sum();
        r.solve.energy_evaluations = self.rounds.iter().map(|x| x.energy_evaluations).sum();
        r.solve.wall_seconds = self.wall_seconds;
        r
    }
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `sweeps` Jacobi sweeps of tangential averaging (module docs); returns the largest move of the
/// last sweep over the mean edge length. VM corners never move; volumes are not restored here
/// (the moves are tangential, so they change volumes only at second order).
pub fn average_tangentially(mesh: &mut BvmMesh, sweeps: usize) -> f64 {
    let nv = mesh.n_vertices();
    let h = mesh.mean_edge(&mesh.x).max(f64::MIN_POSITIVE);
    let line_nbrs = mesh.junction_neighbours();
    // Tied vertices (flat polygons) follow their masters, not the averaging.
    let ties = mesh.ties();
    let mut last = 0.0;
    for _ in 0..sweeps {
        let x = &mesh.x;
        let p = |v: usize| -> V3 { [x[3 * v], x[3 * v + 1], x[3 * v + 2]] };
        // Star sums per interior vertex: Σ n_f (twice the area vector), Σ A_f c_f, Σ A_f.
        let mut nsum = vec![[0.0; 3]; nv];
        let mut csum = vec![[0.0; 3]; nv];
        let mut asum = vec![0.0; nv];
        for f in &mesh.facets {
            let [a, b, c] = f.v;
            let n = cross(sub(p(b), p(a)), sub(p(c), p(a)));
            let area = 0.5 * dot(n, n).sqrt();
            let cen: V3 = std::array::from_fn(|k| (p(a)[k] + p(b)[k] + p(c)[k]) / 3.0);
            for v in f.v {
                if mesh.interior_of[v].is_some() {
                    for k in 0..3 {
                        nsum[v][k] += n[k];
                        csum[v][k] += area * cen[k];
                    }
                    asum[v] += area;
                }
            }
        }
        let mut dx = vec![[0.0; 3]; nv];
        let mut max_move: f64 = 0.0;
        for v in 0..nv {
            if ties.is_tied(v) {
                continue;
            }
            let d = if mesh.interior_of[v].is_some() {
                let nl = dot(nsum[v], nsum[v]).sqrt();
                if !(asum[v] > 0.0 && nl > 0.0) {
                    continue;
                }
                let n: V3 = std::array::from_fn(|k| nsum[v][k] / nl);
                let t: V3 = std::array::from_fn(|k| csum[v][k] / asum[v] - p(v)[k]);
                let tn = dot(t, n);
                std::array::from_fn(|k| t[k] - tn * n[k])
            } else if v >= mesh.n_corners && line_nbrs[v].len() == 2 {
                let (a, b) = (p(line_nbrs[v][0]), p(line_nbrs[v][1]));
                let chord = sub(b, a);
                let l2 = dot(chord, chord);
                if !(l2 > 0.0) {
                    continue;
                }
                let mid: V3 = std::array::from_fn(|k| 0.5 * (a[k] + b[k]) - p(v)[k]);
                let s = dot(mid, chord) / l2;
                std::array::from_fn(|k| s * chord[k])
            } else {
                continue;
            };
            max_move = max_move.max(dot(d, d).sqrt());
            dx[v] = d;
        }
        for (v, d) in dx.iter().enumerate() {
            for k in 0..3 {
                mesh.x[3 * v + k] += d[k];
            }
        }
        ties.apply(&mut mesh.x);
        last = max_move / h;
    }
    last
}

/// Rounds of [`average_tangentially`] and a normal-motion solve (module docs) until both are at
/// their fixed point. Meant for levels ≥ 2; at levels 0–1 the free-vertex minimum is smooth.
pub fn minimise_regularised(
    mesh: &mut BvmMesh,
    opts: &RegulariseOptions,
) -> Result<RegularisedReport> {
    minimise_regularised_observed(mesh, opts, &mut |_, _, _| {})
}

/// [`minimise_regularised`], calling `progress` after every accepted step of the inner solves
/// (the iteration count is summed over the rounds).
pub fn minimise_regularised_observed(
    mesh: &mut BvmMesh,
    opts: &RegulariseOptions,
    progress: RoundProgress<'_>,
) -> Result<RegularisedReport> {
    if opts.max_rounds == 0 || opts.sweeps == 0 {
        return Err(BvmError::Input(
            "regularised minimisation needs max_rounds >= 1 and sweeps >= 1".into(),
        ));
    }
    for (name, v) in [
        ("move_tol", opts.move_tol),
        ("energy_rtol", opts.energy_rtol),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(BvmError::Input(format!(
                "{name} must be a finite number > 0, got {v}"
            )));
        }
    }
    let clock = std::time::Instant::now();
    let inner = SolverOptions {
        stall: StallTest::Never,
        ..opts.inner.clone()
    };
    let mut collapses = opts.collapses.clone().map(Collapses::new);
    let mut scutoids = opts.scutoids.clone().map(Scutoids::new);
    let mut remesher = opts
        .remesh
        .clone()
        .map(|o| CollapsesThenRemesh::new(None, o));
    let mut remesh_rounds = 0;
    let mut rounds = Vec::new();
    let mut e_prev = f64::NAN;
    let mut reuse = Reuse::default();
    let mut collapse_rounds = 0;
    let mut mixer = Anderson::new(opts.anderson);
    let mut damping = Damping::new(opts.stagnant_rounds);
    // The current run of still rounds (unconverged, unrepaired): its first round, its energies'
    // range and its steps.
    let mut still: Option<(usize, f64, f64, usize)> = None;
    loop {
        let x_start = mesh.x.clone();
        let max_move = if rounds.is_empty() {
            0.0
        } else {
            average_tangentially(mesh, opts.sweeps)
        };
        let averaging_move =
            largest_move(&x_start, &mesh.x) / mesh.mean_edge(&mesh.x).max(f64::MIN_POSITIVE);
        // The last projected gradient, for the collapse check's "pulled shut" test.
        let mut last_p: Option<Vec<f64>> = None;
        let want_p = opts.collapses.is_some();
        let done_before: usize = rounds.iter().map(|r: &Round| r.iterations).sum();
        let topo = mesh.clone();
        let watch = collapses.as_ref().filter(|_| opts.collapse_check_every > 0);
        let r = minimise_with(
            mesh,
            &inner,
            Motion::NormalJunctions,
            &mut |pr| {
                progress(&topo, done_before + pr.iteration, pr);
                if want_p {
                    let buf = last_p.get_or_insert_with(Vec::new);
                    buf.clear();
                    buf.extend_from_slice(&pr.state.p);
                }
                match watch {
                    Some(c)
                        if pr.iteration.is_multiple_of(opts.collapse_check_every)
                            && c.due_at(&topo, &pr.state.x, Some(&pr.state.p)) =>
                    {
                        Control::Stop
                    }
                    _ => Control::Continue,
                }
            },
            &mut reuse,
            None,
        )?;
        let shape_move =
            non_rigid_move(&x_start, &mesh.x) / mesh.mean_edge(&mesh.x).max(f64::MIN_POSITIVE);
        let round = Round {
            max_move,
            averaging_move,
            shape_move,
            initial_energy: r.initial_energy,
            energy: r.energy,
            grad_norm: r.grad_norm,
            iterations: r.iterations,
            factorisations: r.factorisations,
            energy_evaluations: r.energy_evaluations,
            inner_converged: r.converged(),
            repaired: false,
            seconds: clock.elapsed().as_secs_f64(),
            beta: 1.0,
        };
        let de = (r.energy - e_prev).abs();
        rounds.push(round);
        let contracted = match (collapses.as_mut(), scutoids.as_mut()) {
            (Some(c), Some(s)) => apply_then_split(c, s, mesh, last_p.as_deref())? > 0,
            (Some(c), None) => c.apply(mesh, last_p.as_deref())? > 0,
            _ => false,
        };
        collapse_rounds += contracted as usize;
        if let (true, Some(r)) = (contracted, remesher.as_mut()) {
            // The contraction renumbered the vertices the remeshing's memory names.
            r.tabu.clear();
        }
        // Remeshed at the round's positions; the next round's solve restores the volumes.
        let remeshed = match remesher.as_mut() {
            Some(r) => r.remesh(mesh)? > 0,
            None => false,
        };
        remesh_rounds += remeshed as usize;
        let repaired = contracted || remeshed;
        if let Some(last) = rounds.last_mut() {
            last.repaired = repaired;
        }
        if repaired {
            // New topology: new setup.
            reuse = Reuse::default();
        }
        // A round that ended in a repair is not a fixed point.
        let done = !repaired
            && r.converged()
            && rounds.len() > 1
            && shape_move < opts.move_tol
            && de <= opts.energy_rtol * r.energy.abs();
        // A start already at the fixed point (a mesh read back at its level): the first solve
        // took no step, and a whole round (averaging, then the solve) run on a copy changes
        // neither shape nor energy beyond the tolerances. Done, unmoved: a round trip through a
        // file relaxes in 0 iterations to the same energy (the copy's steps moved nothing kept).
        let settled = !repaired && rounds.len() == 1 && r.iterations == 0 && r.converged() && {
            let mut probe = mesh.clone();
            average_tangentially(&mut probe, opts.sweeps);
            let pr = minimise_with(
                &mut probe,
                &inner,
                Motion::NormalJunctions,
                &mut |_| Control::Continue,
                &mut reuse,
                None,
            )?;
            pr.converged()
                && non_rigid_move(&mesh.x, &probe.x)
                    / mesh.mean_edge(&mesh.x).max(f64::MIN_POSITIVE)
                    < opts.move_tol
                && (pr.energy - r.energy).abs() <= opts.energy_rtol * r.energy.abs()
        };
        let done = done || settled;
        still = if repaired || r.converged() {
            None
        } else {
            match still {
                Some((first, lo, hi, n))
                    if hi.max(r.energy) - lo.min(r.energy) <= opts.energy_rtol * r.energy.abs() =>
                {
                    Some((first, lo.min(r.energy), hi.max(r.energy), n + r.iterations))
                }
                _ => Some((rounds.len(), r.energy, r.energy, r.iterations)),
            }
        };
        let stalled = still.filter(|&(first, ..)| {
            opts.stall_rounds > 0 && rounds.len() + 1 - first >= opts.stall_rounds
        });
        let secs = clock.elapsed().as_secs_f64();
        let out_of_time = opts.max_seconds.is_some_and(|t| secs > t);
        let steps: usize = rounds.iter().map(|r| r.iterations).sum();
        let out_of_steps = opts.max_iter.is_some_and(|n| steps >= n);
        if done
            || rounds.len() >= opts.max_rounds
            || out_of_steps
            || out_of_time
            || stalled.is_some()
        {
            let termination = if done {
                Termination::Converged {
                    grad_norm: r.grad_norm,
                    tol: inner.tol,
                }
            } else if let Some((_, lo, hi, window)) = stalled {
                Termination::Stalled {
                    stall: Stall::EnergyWindow {
                        fell: hi - lo,
                        window,
                    },
                    grad_norm: r.grad_norm,
                }
            } else if out_of_steps {
                Termination::IterationLimit {
                    limit: opts.max_iter.unwrap_or(steps),
                    grad_norm: r.grad_norm,
                }
            } else if out_of_time {
                Termination::TimeLimit {
                    seconds: opts.max_seconds.unwrap_or(secs),
                    grad_norm: r.grad_norm,
                }
            } else {
                Termination::RoundLimit {
                    rounds: rounds.len(),
                }
            };
            let c = collapses.unwrap_or_default();
            return Ok(RegularisedReport {
                termination,
                rounds,
                last: r,
                wall_seconds: secs,
                collapse_rounds,
                edges_contracted: c.edges,
                faces_contracted: c.faces,
                folds_resolved: c.folds,
                scutoids: scutoids.map_or(0, |s| s.made.len()),
                remesh: remesher.and_then(|r| r.report),
                remesh_rounds,
            });
        }
        e_prev = if repaired { f64::NAN } else { r.energy };
        if repaired {
            damping.reset();
        } else if r.converged() && rounds.len() > 1 && damping.record(shape_move) {
            // A new weight: the history was mixed under the old one.
            mixer.clear();
        }
        let beta = damping.beta;
        if let Some(last) = rounds.last_mut() {
            last.beta = beta;
        }
        if repaired || !r.converged() {
            mixer.clear();
        } else if let Some(x) = mixer.mix(&x_start, &mesh.x, beta) {
            mesh.x = x;
            mesh.sync_ties();
        } else if beta < 1.0 {
            mesh.x = damped(&x_start, &aligned_to(&x_start, &mesh.x), beta);
            mesh.sync_ties();
        }
    }
}

/// The rounds' mixing weight β ([`RegulariseOptions::stagnant_rounds`]): halved when the shape
/// move has not reached a new low for `patience` rounds, never raised within a topology.
struct Damping {
    patience: usize,
    beta: f64,
    best: f64,
    since: usize,
}

impl Damping {
    const MIN_BETA: f64 = 0.125;

    fn new(patience: usize) -> Self {
        Self {
            patience,
            beta: 1.0,
            best: f64::INFINITY,
            since: 0,
        }
    }

    fn reset(&mut self) {
        *self = Self::new(self.patience);
    }

    /// Records a clean round's shape move; true if β changed.
    fn record(&mut self, shape_move: f64) -> bool {
        if self.patience == 0 {
            return false;
        }
        if shape_move < self.best {
            self.best = shape_move;
            self.since = 0;
            return false;
        }
        self.since += 1;
        if self.since < self.patience || self.beta <= Self::MIN_BETA {
            return false;
        }
        self.beta = (0.5 * self.beta).max(Self::MIN_BETA);
        self.best = f64::INFINITY;
        self.since = 0;
        true
    }
}

/// Anderson acceleration (type II, "Anderson mixing") of a fixed-point map x ↦ g(x): from the last
/// m pairs (x_i, g_i) the next start is g_k − ΔG γ, γ the least-squares fit of the residual
/// f_k = g_k − x_k by the residual differences ΔF (Walker & Ni, SIAM J. Numer. Anal. 49, 2011).
struct Anderson {
    m: usize,
    /// The last rounds' (start, end) positions, oldest first.
    hist: std::collections::VecDeque<(Vec<f64>, Vec<f64>)>,
}

impl Anderson {
    fn new(m: usize) -> Self {
        Self {
            m,
            hist: Default::default(),
        }
    }

    fn clear(&mut self) {
        self.hist.clear();
    }

    /// Records the round (x, g) and returns the mixed next start, if there is history to mix:
    /// x_k + β f_k − (ΔX + β ΔF) γ, which is g_k − ΔG γ at β = 1.
    fn mix(&mut self, x: &[f64], g: &[f64], beta: f64) -> Option<Vec<f64>> {
        if self.m == 0 {
            return None;
        }
        if self.hist.front().is_some_and(|(h, _)| h.len() != x.len()) {
            self.hist.clear();
        }
        // The end placed where the start was: the shell's slow rigid drift is no residual.
        self.hist.push_back((x.to_vec(), aligned_to(x, g)));
        if self.hist.len() > self.m + 1 {
            self.hist.pop_front();
        }
        let k = self.hist.len() - 1;
        if k == 0 {
            return None;
        }
        let f = |i: usize| -> Vec<f64> {
            let (x, g) = &self.hist[i];
            g.iter().zip(x).map(|(g, x)| g - x).collect()
        };
        let fs: Vec<Vec<f64>> = (0..=k).map(f).collect();
        let n = x.len();
        let df = nalgebra::DMatrix::from_fn(n, k, |r, c| fs[c + 1][r] - fs[c][r]);
        let fk = nalgebra::DVector::from_column_slice(&fs[k]);
        // Least squares by the normal equations, with a small ridge: the columns can be nearly
        // dependent once the rounds have converged.
        let mut a = df.transpose() * &df;
        let scale = (0..k).map(|i| a[(i, i)]).fold(0.0, f64::max);
        if scale.is_nan() || scale <= 0.0 {
            return None;
        }
        for i in 0..k {
            a[(i, i)] += 1e-10 * scale;
        }
        let gamma = a.cholesky()?.solve(&(df.transpose() * fk));
        if gamma.iter().any(|v| !v.is_finite()) {
            self.clear();
            return None;
        }
        // β = 1 by the undamped formula, so that runs that never damp keep their paths bit for bit.
        if beta == 1.0 {
            let mut out = self.hist[k].1.clone();
            for c in 0..k {
                let (g1, g0) = (&self.hist[c + 1].1, &self.hist[c].1);
                for r in 0..n {
                    out[r] -= gamma[c] * (g1[r] - g0[r]);
                }
            }
            return Some(out);
        }
        let mut out = damped(&self.hist[k].0, &self.hist[k].1, beta);
        for c in 0..k {
            let (x1, x0) = (&self.hist[c + 1].0, &self.hist[c].0);
            for r in 0..n {
                out[r] -= gamma[c] * ((x1[r] - x0[r]) + beta * (fs[c + 1][r] - fs[c][r]));
            }
        }
        Some(out)
    }
}

/// Largest displacement between two configurations of the same mesh (flat position arrays) once
/// the best-fitting rigid motion (translation and proper rotation, least squares: the Kabsch
/// solution by SVD) is removed. Why: on a shell without symmetry the averaging rounds can drift
/// the whole shell by a slow rotation (a zero-energy mode), so positions never settle even when the
/// shape has; the shape's fixed point is what the convergence test asks for. The rotation is fitted
/// exactly, not linearised: a linearised fit leaves ~θ² r of a rotation by θ, and a random 100-cell
/// shell rotating by 2e-2 of an edge per round then never passes a 1e-6 shape test (measured: it
/// floored at 1.46e-6 while the energy had settled to 1e-12).
pub fn non_rigid_move(x0: &[f64], x1: &[f64]) -> f64 {
    debug_assert_eq!(x0.len(), x1.len(), "configurations of different meshes");
    let Some(fit) = RigidFit::new(x0, x1) else {
        return 0.0;
    };
    (0..x0.len() / 3)
        .map(|v| (fit.p(x1, v) - fit.c1 - fit.rot * (fit.p(x0, v) - fit.c0)).norm())
        .fold(0.0, f64::max)
}

/// x + β (g − x): the damped step from a round's start x toward its end g.
fn damped(x: &[f64], g: &[f64], beta: f64) -> Vec<f64> {
    x.iter().zip(g).map(|(x, g)| x + beta * (g - x)).collect()
}

/// Largest displacement of any vertex between two configurations of the same mesh.
fn largest_move(x0: &[f64], x1: &[f64]) -> f64 {
    use crate::geom::{at, norm, sub};
    (0..x0.len() / 3)
        .map(|v| norm(sub(at(x1, v), at(x0, v))))
        .fold(0.0, f64::max)
}

/// `x1` moved back by the rigid motion that best maps `x0` onto it: the same shape, placed where
/// `x0` was.
pub fn aligned_to(x0: &[f64], x1: &[f64]) -> Vec<f64> {
    let Some(fit) = RigidFit::new(x0, x1) else {
        return x1.to_vec();
    };
    let back = fit.rot.transpose();
    (0..x1.len() / 3)
        .flat_map(|v| {
            let q = back * (fit.p(x1, v) - fit.c1) + fit.c0;
            [q[0], q[1], q[2]]
        })
        .collect()
}

/// The least-squares rigid motion x ↦ c1 + rot (x − c0) from one configuration onto another.
struct RigidFit {
    c0: nalgebra::Vector3<f64>,
    c1: nalgebra::Vector3<f64>,
    rot: nalgebra::Matrix3<f64>,
}

impl RigidFit {
    fn p(&self, x: &[f64], v: usize) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(x[3 * v], x[3 * v + 1], x[3 * v + 2])
    }

    fn new(x0: &[f64], x1: &[f64]) -> Option<Self> {
        use nalgebra::{Matrix3, Vector3};
        let n = x0.len() / 3;
        if n == 0 {
            return None;
        }
        let p = |x: &[f64], v: usize| Vector3::new(x[3 * v], x[3 * v + 1], x[3 * v + 2]);
        let c0 = (0..n).map(|v| p(x0, v)).sum::<Vector3<f64>>() / n as f64;
        let c1 = (0..n).map(|v| p(x1, v)).sum::<Vector3<f64>>() / n as f64;
        // Cross-covariance H = Σ (x1 − c1)(x0 − c0)ᵀ; the best rotation is U diag(1, 1, ±1) Vᵀ.
        let mut h = Matrix3::zeros();
        for v in 0..n {
            h += (p(x1, v) - c1) * (p(x0, v) - c0).transpose();
        }
        let svd = h.svd(true, true);
        let rot = match (svd.u, svd.v_t) {
            (Some(u), Some(vt)) => {
                let d = (u * vt).determinant().signum();
                u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * vt
            }
            _ => Matrix3::identity(),
        };
        Some(Self { c0, c1, rot })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damping_halves_after_its_patience_down_to_an_eighth_and_a_new_low_resets_the_count() {
        let mut d = Damping::new(3);
        // Contracting rounds: no change.
        for m in [0.5, 0.4, 0.3] {
            assert!(!d.record(m));
        }
        // Three rounds without a new low: halved on the third.
        assert!(!d.record(0.35));
        assert!(!d.record(0.31));
        assert!(d.record(0.32));
        assert_eq!(d.beta, 0.5);
        // A new low after the change counts from scratch (best was forgotten).
        assert!(!d.record(0.9));
        assert!(!d.record(0.8));
        for _ in 0..20 {
            d.record(1.0);
        }
        assert_eq!(d.beta, Damping::MIN_BETA);
        d.reset();
        assert_eq!(d.beta, 1.0);
        let mut never = Damping::new(0);
        assert!((0..10).all(|_| !never.record(1.0)));
        assert_eq!(never.beta, 1.0);
    }

    /// Anderson's damped form against the formula worked by hand for one remembered round:
    /// γ = Δf·f₁ / Δf·Δf (the ridge is 1e-10 of Δf·Δf), next = x₁ + β f₁ − γ (Δx + β Δf).
    #[test]
    fn damped_anderson_mixing_is_walker_and_nis_formula() {
        let pts = |seed: f64| -> Vec<f64> {
            (0..30)
                .map(|i| ((i as f64 + 1.0) * seed).sin() * 2.0)
                .collect()
        };
        let (x0, x1) = (pts(0.7), pts(1.3));
        // Ends: a non-rigid map of the starts.
        let map = |x: &[f64]| -> Vec<f64> {
            x.iter()
                .enumerate()
                .map(|(i, v)| v + 0.1 * (v * (i as f64)).cos())
                .collect()
        };
        let (g0, g1) = (map(&x0), map(&x1));
        for beta in [1.0, 0.5, 0.125] {
            let mut a = Anderson::new(5);
            assert!(
                a.mix(&x0, &g0, beta).is_none(),
                "nothing to mix after one round"
            );
            let got = a.mix(&x1, &g1, beta).unwrap();
            let (g0a, g1a) = (aligned_to(&x0, &g0), aligned_to(&x1, &g1));
            let f0: Vec<f64> = g0a.iter().zip(&x0).map(|(g, x)| g - x).collect();
            let f1: Vec<f64> = g1a.iter().zip(&x1).map(|(g, x)| g - x).collect();
            let df: Vec<f64> = f1.iter().zip(&f0).map(|(a, b)| a - b).collect();
            let dd: f64 = df.iter().map(|v| v * v).sum();
            let gamma = df.iter().zip(&f1).map(|(a, b)| a * b).sum::<f64>() / (dd * (1.0 + 1e-10));
            for r in 0..x1.len() {
                let want = x1[r] + beta * f1[r] - gamma * ((x1[r] - x0[r]) + beta * df[r]);
                assert!(
                    (got[r] - want).abs() <= 1e-9 * want.abs().max(1.0),
                    "β = {beta}, entry {r}: {} against {want}",
                    got[r]
                );
            }
        }
    }
}
