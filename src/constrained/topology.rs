//! The one restart-on-topology-change loop (tyssue's solver restarts the same way): minimise;
//! when the minimisation ends unconverged, or a watch on its progress sees that a change is due,
//! change the topology (T1 flips of short edges, contraction of vanishing elements, fold
//! resolutions: each an implementation of [`Change`]) and minimise again from there, with a
//! fresh solver state since the unknowns changed.
//!
//! Rounds: while fewer than `max_rounds` changes have been made, the minimisation runs "checked"
//! (the change's watch may stop it, and the caller may bound it); after that, or once a watch
//! fired on something the change could not handle and did not learn to ignore (at most
//! `max_rounds` such refusals), one last unchecked minimisation ends the run.

use super::{Control, Progress, Report};
use std::borrow::Borrow;

/// A topology change on a mesh of type M, failing with the model's error E.
pub trait Change<M, E> {
    /// During a checked minimisation, after every accepted step: is a change due now? (The
    /// minimisation then stops, and [`Change::apply`] runs.)
    fn due(&mut self, _mesh: &M, _progress: &Progress<'_>) -> bool {
        false
    }
    /// Make the changes due at the mesh's positions (`p`: the last projected gradient, if
    /// known); returns how many were made (0: nothing to do, or nothing that could be done).
    fn apply(&mut self, mesh: &mut M, p: Option<&[f64]>) -> Result<usize, E>;
    /// After an [`Change::apply`] that made no change: whether it remembered what it could not
    /// handle, so that [`Change::due`] will not fire on that again and the checked rounds can go
    /// on (otherwise the rest of the run is unchecked).
    fn learned(&mut self) -> bool {
        false
    }
}

/// What to do when a minimisation ended unconverged (not stopped by the watch) and the change
/// found nothing to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WhenNothingToChange {
    /// End with that minimisation's report.
    Finish,
    /// One last unchecked minimisation (e.g. without the checked rounds' iteration bound).
    FinalRun,
}

/// What [`minimise_with_changes`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome<R> {
    /// The last minimisation's report (a [`Report`] or a model's report holding one).
    pub report: R,
    /// Rounds that made changes, and the changes made over all of them.
    pub rounds: usize,
    pub changes: usize,
    /// Minimisation iterations, sparse factorisations and energy evaluations over all rounds.
    pub iterations: usize,
    pub factorisations: usize,
    pub energy_evaluations: usize,
}

/// The loop. `minimise(mesh, checked, watch)` runs one minimisation of the mesh as it is,
/// passing every accepted step to `watch` (which answers [`Control::Stop`] when the change is
/// due); `checked` tells it whether this is a checked round.
pub fn minimise_with_changes<M, E, R: Borrow<Report>>(
    mesh: &mut M,
    change: &mut dyn Change<M, E>,
    max_rounds: usize,
    nothing: WhenNothingToChange,
    minimise: &mut dyn FnMut(
        &mut M,
        bool,
        &mut dyn FnMut(&M, &Progress<'_>) -> Control,
    ) -> Result<R, E>,
) -> Result<Outcome<R>, E> {
    let (mut rounds, mut changes, mut iterations, mut refusals) = (0, 0, 0, 0);
    let (mut factorisations, mut energy_evaluations) = (0, 0);
    let mut checks_on = true;
    let report = loop {
        let checked = checks_on && rounds < max_rounds;
        let mut last_p: Option<Vec<f64>> = None;
        let mut fired = false;
        let rep = minimise(mesh, checked, &mut |m, pr| {
            let buf = last_p.get_or_insert_with(Vec::new);
            buf.clear();
            buf.extend_from_slice(&pr.state.p);
            if checked && change.due(m, pr) {
                fired = true;
                Control::Stop
            } else {
                Control::Continue
            }
        })?;
        iterations += rep.borrow().iterations;
        factorisations += rep.borrow().factorisations;
        energy_evaluations += rep.borrow().energy_evaluations;
        if rep.borrow().converged() || !checked {
            break rep;
        }
        let n = change.apply(mesh, last_p.as_deref())?;
        if n == 0 {
            if fired && refusals < max_rounds && change.learned() {
                // The watch will not fire on that again: go on checking.
                refusals += 1;
                continue;
            }
            if fired || nothing == WhenNothingToChange::FinalRun {
                // Nothing to handle: minimise on, unchecked.
                checks_on = false;
                continue;
            }
            break rep;
        }
        rounds += 1;
        changes += n;
    };
    Ok(Outcome {
        report,
        rounds,
        changes,
        iterations,
        factorisations,
        energy_evaluations,
    })
}
