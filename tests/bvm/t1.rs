//! T1 transitions of the BVM at level 0 (src/bvm/t1.rs): reading a level-0 mesh back as its VM
//! shell and rebuilding it is exact; a flip of a lateral face squashed to width ε changes the
//! energy by O(ε) and, after the volume restoration, keeps every volume at its target (1e-12); the
//! tabu rule refuses the flip back that a face squashed again would ask for; and a 40-cell random
//! shell (Voronoi topology, not annealed as a VM, so faces do vanish on both sides) converges at
//! level 0 and, regularised with collapses, at level 1 under both topology policies.

use crate::common::closed;
use crate::common::restore_volumes as restore;
use bubbly::bvm::BvmMesh;
use bubbly::bvm::collapse::{CollapseOptions, Collapses, minimise_changing};
use bubbly::bvm::energy::{energy, max_volume_error, volumes};
use bubbly::bvm::minimise::minimise;
use bubbly::bvm::regularise::{RegulariseOptions, minimise_regularised};
use bubbly::bvm::t1::{FlipsThenCollapses, JunctionFlips, T1Options, rebuild, to_shell};
use bubbly::constrained::SolverOptions;
use bubbly::shell::Shell;
use std::collections::HashSet;

/// Level 0 of the 40-cell random shell (seed `seed`, Γ = 0.9) at its VM minimum with the Voronoi
/// topology (no T1 annealing), minimised as a BVM for `iters` steps at fixed topology.
fn level0(seed: u64, iters: usize) -> BvmMesh {
    let mut s = bubbly::shell::random_shell(40, seed, 0.9, 0.9).unwrap();
    bubbly::shell::minimise::minimise(&mut s, &SolverOptions::vm()).unwrap();
    let mut m = BvmMesh::from_shell(&s).unwrap();
    if iters > 0 {
        minimise(
            &mut m,
            &SolverOptions {
                max_iter: iters,
                ..SolverOptions::bvm()
            },
        )
        .unwrap();
    }
    m
}

fn pairs(s: &Shell) -> HashSet<(usize, usize)> {
    s.laterals
        .iter()
        .map(|l| (l.cells[0].min(l.cells[1]), l.cells[0].max(l.cells[1])))
        .collect()
}

/// Squash lateral face `li` of the mesh's shell to width `eps`: its apical corners to their
/// midpoint ± ε/2 along the edge, the basal ones likewise. Returns the face's cells.
fn squash(m: &mut BvmMesh, li: usize, eps: f64) -> (usize, usize) {
    let s = to_shell(m).unwrap();
    let l = s.laterals[li];
    for (vj, vk) in [
        (s.apical(l.corners[0]), s.apical(l.corners[1])),
        (s.basal(l.corners[0]), s.basal(l.corners[1])),
    ] {
        let (pj, pk) = (m.pos(vj), m.pos(vk));
        let d: Vec<f64> = (0..3).map(|a| pk[a] - pj[a]).collect();
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        for a in 0..3 {
            let mid = 0.5 * (pj[a] + pk[a]);
            m.x[3 * vj + a] = mid - 0.5 * eps * d[a] / n;
            m.x[3 * vk + a] = mid + 0.5 * eps * d[a] / n;
        }
    }
    // The face's centre point to its corners' mean (polygon 2 n_cells + li, as from_shell orders
    // them), so the squashed face has O(ε) area.
    let pi = 2 * s.n_cells() + li;
    let cv = 2 * s.n_corners + pi;
    let corners = m.polygons[pi].corners.clone();
    for a in 0..3 {
        m.x[3 * cv + a] = corners.iter().map(|&v| m.x[3 * v + a]).sum::<f64>() / 4.0;
    }
    (l.cells[0].min(l.cells[1]), l.cells[0].max(l.cells[1]))
}

/// A lateral face of cells with ≥ 5 sides whose two other cells (at its ends) are not neighbours:
/// one that can be flipped.
fn flippable(s: &Shell) -> usize {
    let nb = pairs(s);
    let n = s.neighbours();
    let cc = s.corner_cells();
    (0..s.laterals.len())
        .find(|&i| {
            let l = s.laterals[i];
            let third = |j: usize| {
                cc[j]
                    .iter()
                    .map(|&(c, _)| c)
                    .find(|&c| c != l.cells[0] && c != l.cells[1])
                    .unwrap()
            };
            let (e, f) = (third(l.corners[0]), third(l.corners[1]));
            n[l.cells[0]] >= 5
                && n[l.cells[1]] >= 5
                && e != f
                && !nb.contains(&(e.min(f), e.max(f)))
        })
        .unwrap()
}

/// Width (mean of the apical and basal edge) of lateral face `li` of the mesh's shell.
fn width(m: &BvmMesh, li: usize) -> f64 {
    let s = to_shell(m).unwrap();
    let l = s.laterals[li];
    let d = |a: usize, b: usize| {
        let (p, q) = (m.pos(a), m.pos(b));
        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
    };
    let (j, k) = (l.corners[0], l.corners[1]);
    0.5 * (d(s.apical(j), s.apical(k)) + d(s.basal(j), s.basal(k)))
}

fn mean_junction(m: &BvmMesh) -> f64 {
    m.junctions
        .iter()
        .map(|&([a, b], _)| {
            let (p, q) = (m.pos(a), m.pos(b));
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .sum::<f64>()
        / m.junctions.len() as f64
}

#[test]
fn reading_back_and_rebuilding_a_level_0_mesh_is_exact() {
    let mut m = level0(1, 20);
    m.add_lumen(1.0).unwrap();
    m.set_kappa(0.3).unwrap();
    m.set_line_tension(0.1).unwrap();
    m.set_cell_tensions(4, 0.5, 1.2).unwrap();
    let back = rebuild(&m, &to_shell(&m).unwrap()).unwrap();
    assert_eq!(back.facets, m.facets);
    assert_eq!(back.bodies, m.bodies);
    assert_eq!(back.x, m.x);
    assert_eq!(energy(&back, &back.x), energy(&m, &m.x));
    assert_eq!(volumes(&back, &back.x), volumes(&m, &m.x));
}

#[test]
fn a_t1_flip_keeps_energy_continuity_and_the_volumes() {
    let base = level0(1, 20);
    let li = flippable(&to_shell(&base).unwrap());
    let mut jumps = Vec::new();
    for eps in [1e-2, 1e-3, 1e-4, 1e-5] {
        let mut m = base.clone();
        let removed = squash(&mut m, li, eps);
        let e0 = energy(&m, &m.x);
        let v0 = volumes(&m, &m.x);
        // Flip faces narrower than 1.01 × this one's width (this one only); the new face is
        // born that wide.
        let w = width(&m, li);
        assert!(w < 2.0 * eps, "width {w:.2e} at eps {eps:.0e}");
        let mut flips = JunctionFlips::new(T1Options {
            rlen: 1.01 * w / mean_junction(&m),
            ..Default::default()
        });
        assert_eq!(flips.flip(&mut m).unwrap(), 1);
        assert!(closed(&m));
        let s = to_shell(&m).unwrap();
        let created = flips.flips[0].created;
        assert_eq!(flips.flips[0].removed, removed);
        assert!(!pairs(&s).contains(&removed) && pairs(&s).contains(&created));
        let e1 = energy(&m, &m.x);
        let dv = volumes(&m, &m.x)
            .iter()
            .zip(&v0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // Restore the volumes (no descent step) and compare again.
        let r = restore(&mut m);
        let vmax = max_volume_error(&m, &m.x);
        println!(
            "eps {eps:.0e}: width {w:.2e}, dE of the flip {:.3e}, max dV of the flip {dv:.3e}; \
             restored: max|V-1| {vmax:.1e} ({})",
            e1 - e0,
            r.solve.termination
        );
        assert!(vmax <= 1e-12, "volumes after the flip: {vmax:.1e}");
        assert!(dv < 5.0 * eps, "volume jump {dv:.1e} at eps {eps:.0e}");
        assert!((e1 - e0).abs() < 5.0 * eps, "energy jump {:.1e}", e1 - e0);
        jumps.push((e1 - e0).abs());
    }
    // O(ε): the jump shrinks with ε (by ~10 a decade).
    assert!(
        jumps.windows(2).all(|w| w[1] < 0.2 * w[0] || w[1] < 1e-9),
        "jumps {jumps:?}"
    );
}

#[test]
fn a_face_squashed_again_after_its_flip_is_not_flipped_back() {
    let base = level0(1, 20);
    let li = flippable(&to_shell(&base).unwrap());
    let lbar = mean_junction(&base);
    let eps = 1e-4;
    let opts = T1Options {
        rlen: 1.5 * eps / lbar,
        ..Default::default()
    };
    let mut m = base.clone();
    let removed = squash(&mut m, li, eps);
    let mut flips = JunctionFlips::new(opts.clone());
    assert_eq!(flips.flip(&mut m).unwrap(), 1);
    let created = flips.flips[0].created;
    // Squash the new face: a flip would give the old pair its face back.
    let s = to_shell(&m).unwrap();
    let new_li = s
        .laterals
        .iter()
        .position(|l| (l.cells[0].min(l.cells[1]), l.cells[0].max(l.cells[1])) == created)
        .unwrap();
    squash(&mut m, new_li, eps);
    let mut fresh = m.clone();
    // Without the memory of the first flip, the flip back happens (the test can fail) ...
    let mut no_memory = JunctionFlips::new(opts);
    assert_eq!(no_memory.flip(&mut fresh).unwrap(), 1);
    assert_eq!(no_memory.flips[0].created, removed);
    // ... with it, it is refused, and nothing is due.
    assert!(!flips.is_due(&m, &m.x.clone()));
    assert_eq!(flips.flip(&mut m).unwrap(), 0);
    assert!(pairs(&to_shell(&m).unwrap()).contains(&created));
    assert!(flips.tabu.contains(&removed));
}

/// Level 0 under a policy (T1 flips then collapses, or collapses only), then level 1
/// regularised with collapses.
fn two_levels(t1: bool) -> (f64, f64, usize, usize) {
    let mut m = level0(1, 0);
    let opts = SolverOptions {
        tol: 1e-6,
        max_iter: 20_000,
        ..SolverOptions::bvm()
    };
    let copts = CollapseOptions::default();
    let (out, flips) = if t1 {
        let mut ch = FlipsThenCollapses {
            flips: JunctionFlips::new(T1Options::default()),
            collapses: Collapses::new(copts.clone()),
        };
        let out = minimise_changing(&mut m, &opts, &mut ch, copts.max_rounds).unwrap();
        (out, ch.flips.flips.len())
    } else {
        let mut ch = Collapses::new(copts.clone());
        (
            minimise_changing(&mut m, &opts, &mut ch, copts.max_rounds).unwrap(),
            0,
        )
    };
    assert!(
        out.report.converged(),
        "level 0: {}",
        out.report.solve.termination
    );
    let e0 = out.report.energy;
    m.refine();
    let r = minimise_regularised(
        &mut m,
        &RegulariseOptions {
            max_rounds: 200,
            collapses: Some(copts),
            ..Default::default()
        },
    )
    .unwrap();
    let vmax = max_volume_error(&m, &m.x);
    println!(
        "t1 {t1}: level 0 E {e0:.10} ({flips} flips, {} rounds); level 1 {} E {:.10} |p| {:.2e} max|V-1| {vmax:.1e}, {} rounds",
        out.rounds,
        r.termination,
        r.last.energy,
        r.last.grad_norm,
        r.rounds.len()
    );
    assert!(r.converged(), "level 1: {}", r.termination);
    assert!(r.last.grad_norm <= 1e-6 && vmax <= 1e-10);
    (e0, r.last.energy, flips, out.rounds)
}

#[test]
fn a_random_shell_converges_at_level_1_under_both_policies() {
    let (e_fixed, _, _, _) = two_levels(false);
    let (e_t1, _, flips, _) = two_levels(true);
    // The unannealed shell has faces that vanish on both sides: the T1 policy flips them, and
    // its level-0 minimum differs from the contracted one.
    assert!(flips > 0, "no T1 flip");
    assert!(e_t1 != e_fixed);
}

/// A T1 flip keeps every element count but changes the connectivity: the reused setup of a
/// minimisation (`Reuse`, keyed on `topology_key`) is rebuilt, so a minimisation after the flip
/// with the setup of one before it ends exactly where one with a fresh setup does.
#[test]
fn a_t1_flip_changes_the_topology_key_and_the_setup_is_rebuilt() {
    use bubbly::bvm::minimise::{Motion, Reuse, minimise_with, topology_key};
    use bubbly::constrained::Control;
    let mut m = level0(1, 20);
    let li = flippable(&to_shell(&m).unwrap());
    squash(&mut m, li, 1e-4);
    let opts = SolverOptions {
        max_iter: 30,
        ..SolverOptions::bvm()
    };
    let run = |m: &mut BvmMesh, reuse: &mut Reuse| {
        minimise_with(
            m,
            &opts,
            Motion::Free,
            &mut |_| Control::Continue,
            reuse,
            None,
        )
        .unwrap()
    };
    let mut reuse = Reuse::default();
    run(&mut m.clone(), &mut reuse);
    let counts = |m: &BvmMesh| {
        (
            m.n_vertices(),
            m.facets.len(),
            m.bodies.len(),
            m.polygons.len(),
        )
    };
    let (before, key) = (counts(&m), topology_key(&m));
    let mut flips = JunctionFlips::new(T1Options {
        rlen: 1.01 * width(&m, li) / mean_junction(&m),
        ..Default::default()
    });
    assert_eq!(flips.flip(&mut m).unwrap(), 1);
    assert_eq!(counts(&m), before, "a T1 keeps every count");
    assert_ne!(topology_key(&m), key);
    let (mut reused, mut fresh) = (m.clone(), m.clone());
    let a = run(&mut reused, &mut reuse);
    let b = run(&mut fresh, &mut Reuse::default());
    assert_eq!((a.energy, a.iterations), (b.energy, b.iterations));
    assert_eq!(reused.x, fresh.x);
}
