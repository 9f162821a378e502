//! The one refinement ladder: minimise a level, refine, minimise the next, up to a top level, each
//! level by the [`Scheme`] that [`Tangential::scheme`] gives it. [`climb`] is the loop; the
//! pipeline's runs (`pipeline::run`, with κ_if ramps, repairs, checkpoints and events inside a
//! level), the library's [`ladder`] and the measurement examples all run through it, so which
//! level is free and which regularised is decided in one place.

use super::mesh::{BvmError, BvmMesh, Result};
use super::minimise::{BvmReport, Motion, minimise_moving};
use super::regularise::{RegulariseOptions, minimise_regularised};
use crate::constrained::SolverOptions;
use serde::{Deserialize, Serialize};
use std::ops::RangeInclusive;

/// How the vertices inside interfaces and along junction lines are placed at refined levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Tangential {
    // The variants' doc comments are also the CLI's help of `--tangential`'s values.
    /// At levels ≥ 2, tangential vertex averaging alternated with normal-motion Newton solves
    /// (`bvm::regularise::minimise_regularised`): a converged, well-posed minimum; level 1 free.
    #[default]
    Average,
    /// The same scheme from level 1 on: it converges Caspar–Klug shells whose luminal faces shut
    /// (with free vertices at level 1 the triangles beside a shutting face fold and slide: (3,0)
    /// and (4,0) at Γ = 0.9 stop at |p| ≈ 0.2 after 150 s where this converges in 4 s and 11 s,
    /// docs/shells.md).
    // Written `average_all`; the CLI's spelling `average-all` is read too.
    #[serde(alias = "average-all")]
    AverageAll,
    /// The same scheme at every level, level 0's fan centres included: for bending, where a free
    /// level-0 centre slides until a fan triangle has no area and the bending gradient is singular
    /// ((2,0), κ_if = 10 on the hexagons, bending scheme star-perp: |p| = 6e-3 after 21 000
    /// iterations; this: 28).
    // Written `every_level`; the CLI's `every-level` is read too.
    #[serde(alias = "every-level")]
    EveryLevel,
    /// Every vertex free, as at levels 0–1: no smooth minimum at level ≥ 2 (triangles slide toward
    /// zero area), so runs stop on their limits on the energy plateau Surface Evolver's CG reaches.
    Free,
}

/// How one level is minimised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// One minimisation with every vertex free ([`super::minimise`]; the pipeline adds its
    /// repairs, [`super::collapse`], [`super::remesh`], [`super::t1`], around it).
    Free,
    /// Rounds of tangential averaging and normal-motion solves ([`super::regularise`]).
    Regularised,
}

impl Tangential {
    /// The scheme refinement level `level` is minimised by (the only place that decides it).
    pub fn scheme(self, level: usize) -> Scheme {
        let averages = match self {
            Tangential::Average => level >= 2,
            Tangential::AverageAll => level >= 1,
            Tangential::EveryLevel => true,
            Tangential::Free => false,
        };
        if averages {
            Scheme::Regularised
        } else {
            Scheme::Free
        }
    }
}

/// What a ladder climbs: the mesh it refines and, for a caller that keeps more state (the
/// pipeline's checkpoint), what a refinement resets.
pub trait Rungs {
    fn mesh(&mut self) -> &mut BvmMesh;
    /// Called after each refinement.
    fn refined(&mut self) {}
}

impl Rungs for BvmMesh {
    fn mesh(&mut self) -> &mut BvmMesh {
        self
    }
}

/// The refinement ladder: for each level of `levels`, refine the mesh up to it (a level the mesh
/// already has is not refined: the first, or a resumed run's current one), then minimise it by
/// `level(rungs, l, scheme)` with `tangential`'s scheme for it; `level` returns whether to go on.
/// Levels below the mesh's own are refused.
pub fn climb<R, E>(
    rungs: &mut R,
    levels: RangeInclusive<usize>,
    tangential: Tangential,
    mut level: impl FnMut(&mut R, usize, Scheme) -> std::result::Result<bool, E>,
) -> std::result::Result<(), E>
where
    R: Rungs + ?Sized,
    E: From<BvmError>,
{
    let at = rungs.mesh().level;
    // (An empty range past the mesh's level, a resumed run with every level done, is fine.)
    let low = (*levels.start()).min(*levels.end());
    if low < at {
        return Err(BvmError::Input(format!(
            "refinement level {low} is below the mesh's level {at}"
        ))
        .into());
    }
    for l in levels {
        while rungs.mesh().level < l {
            rungs.mesh().refine();
            rungs.refined();
        }
        if !level(rungs, l, tangential.scheme(l))? {
            break;
        }
    }
    Ok(())
}

/// Settings of [`ladder`].
#[derive(Debug, Clone, PartialEq)]
pub struct LadderOptions {
    pub tangential: Tangential,
    /// The free levels' minimisation.
    pub solver: SolverOptions,
    /// The free levels' displacement space: [`Motion::Free`], or another for a measurement of it.
    pub motion: Motion,
    /// The regularised levels.
    pub regularise: RegulariseOptions,
}

impl LadderOptions {
    /// `solver` at the free levels; at the regularised ones the same solver with each round
    /// capped at [`RegulariseOptions`]' default steps, `solver.max_iter` the level's steps over
    /// all its rounds and `solver.max_seconds` also the budget of each level's rounds (what `bubbly shell` runs).
    pub fn new(tangential: Tangential, solver: SolverOptions) -> Self {
        let regularise = RegulariseOptions {
            inner: SolverOptions {
                max_iter: RegulariseOptions::default().inner.max_iter,
                ..solver.clone()
            },
            max_seconds: solver.max_seconds,
            max_iter: Some(solver.max_iter),
            ..Default::default()
        };
        Self {
            tangential,
            solver,
            motion: Motion::Free,
            regularise,
        }
    }
}

/// Minimise `mesh` at its level, then refine and minimise again up to `max_level`, each level by
/// its scheme; returns every level's report (a regularised level's as
/// [`super::regularise::RegularisedReport::into_level`] gives it). The mesh ends at `max_level`.
pub fn ladder(
    mesh: &mut BvmMesh,
    max_level: usize,
    opts: &LadderOptions,
) -> Result<Vec<BvmReport>> {
    let mut out = Vec::new();
    let from = mesh.level;
    climb(mesh, from..=max_level, opts.tangential, |m, _, scheme| {
        out.push(match scheme {
            Scheme::Free => minimise_moving(m, &opts.solver, opts.motion)?,
            Scheme::Regularised => minimise_regularised(m, &opts.regularise)?.into_level(),
        });
        Ok::<_, BvmError>(true)
    })?;
    Ok(out)
}
