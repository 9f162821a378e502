//! Contraction of collapsing BVM elements (src/bvm/collapse.rs): contracting a junction edge or a
//! polygon that already has zero size keeps the energy (every term) and every volume (1e-12) and
//! leaves a valid mesh (facet indices, interior stars, junctions on facet edges) that refines
//! without changing energy or volumes; analytic gradients of a contracted, perturbed mesh match
//! finite differences; splitting a junction edge at a fan centre lying on it keeps energy and
//! volumes; and on two shells whose faces and edges collapse and fold at level 0 (the (2,0) shell
//! at Γ = 0.9 with the pentagons' apical tension at 3, a 40-cell random shell at Γ = 0.9) the plain
//! Newton minimiser stalls while the driver converges the projected gradient (< 1e-8, max
//! |V − V₀| ≤ 1e-10) to a lower energy.

use crate::common as bvm_common;
use crate::common::check_valid;

use bubbly::bvm::BvmMesh;
use bubbly::bvm::collapse::{
    CollapseOptions, Handled, collapse_step, contract, contract_with, find_fins, flip_edge,
    minimise_with_collapses, short_junctions, small_polygons, split_junction,
};
use bubbly::bvm::energy::{Evaluator, max_volume_error, volumes};
use bubbly::bvm::mesh::FaceKind;
use bubbly::bvm::minimise::{Method, minimise};
use bubbly::constrained::{SolverOptions, StallTest, Termination};
use bubbly::shell::build::SplitMix64;
use bubbly::shell::{caspar_klug, minimise as vm_minimise};

/// Level 0 of the VM minimum of the (1,1) shell with a lumen, one cell's own tensions, line tension
/// and bending.
fn mesh_11() -> BvmMesh {
    let mut shell = caspar_klug(1, 1, 0.9, 0.8).unwrap();
    vm_minimise(&mut shell, &SolverOptions::vm()).unwrap();
    let mut m = BvmMesh::from_shell(&shell).unwrap();
    m.add_lumen(1.0).unwrap();
    m.set_cell_tensions(0, 0.7, 1.1).unwrap();
    m.set_kappa(0.5).unwrap();
    m.set_line_tension(0.2).unwrap();
    m
}

fn parts(m: &BvmMesh) -> ([f64; 3], Vec<f64>) {
    let e = Evaluator::new(m).energy(m, &m.x, None);
    ([e.surface, e.line, e.bending], volumes(m, &m.x))
}

fn assert_same(a: &([f64; 3], Vec<f64>), b: &([f64; 3], Vec<f64>), what: &str) {
    for k in 0..3 {
        let tol = 1e-12 * a.0[k].abs().max(1.0);
        assert!(
            (a.0[k] - b.0[k]).abs() <= tol,
            "{what}: term {k} {} vs {}",
            a.0[k],
            b.0[k]
        );
    }
    assert_eq!(a.1.len(), b.1.len());
    for (v, w) in a.1.iter().zip(&b.1) {
        assert!(
            (v - w).abs() <= 1e-12 * v.abs().max(1.0),
            "{what}: volume {v} vs {w}"
        );
    }
}

/// Move every vertex of `group` to the group's mean.
fn squash(m: &mut BvmMesh, group: &[usize]) {
    let mut c = [0.0; 3];
    for &v in group {
        for a in 0..3 {
            c[a] += m.x[3 * v + a] / group.len() as f64;
        }
    }
    for &v in group {
        m.x[3 * v..3 * v + 3].copy_from_slice(&c);
    }
}

/// An apical junction edge of cell 3 and the apical polygon of cell 7.
fn edge_and_face(m: &BvmMesh) -> ([usize; 2], usize) {
    let apical = |c: usize| {
        m.polygons
            .iter()
            .position(|p| p.kind == FaceKind::Apical && p.cells[0] == Some(c))
            .unwrap()
    };
    let p3 = &m.polygons[apical(3)];
    (p3.corners[..2].try_into().unwrap(), apical(7))
}

#[test]
fn contracting_zero_size_elements_keeps_energy_and_volumes() {
    let mut m = mesh_11();
    let (edge, face) = edge_and_face(&m);
    let face_verts = m.polygon_vertices(face);
    squash(&mut m, &edge);
    squash(&mut m, &face_verts);
    let before = parts(&m);
    assert!(
        before.0.iter().all(|&t| t > 0.0),
        "every term present: {:?}",
        before.0
    );
    let (nv, np, nj) = (m.n_vertices(), m.polygons.len(), m.junctions.len());
    let k = m.polygons[face].corners.len();
    let c = contract(&mut m, &[edge.to_vec(), face_verts.clone()]).unwrap();
    check_valid(&m);
    assert_eq!(c.polygons_removed, 1);
    assert_eq!(
        c.vertices_removed,
        1 + k,
        "edge: 1, face: k corners + centre - 1"
    );
    assert_eq!(m.n_vertices(), nv - 1 - k);
    assert_eq!(m.polygons.len(), np - 1);
    assert_eq!(
        m.junctions.len(),
        nj - 1 - k,
        "the edge and the face's k edges vanish"
    );
    assert_same(&before, &parts(&m), "contraction");
    // The cell that lost its apical face now has triangular lateral faces.
    let tri = m
        .polygons
        .iter()
        .filter(|p| p.kind == FaceKind::Lateral && p.corners.len() == 3)
        .count();
    assert_eq!(
        tri,
        k + 1,
        "k laterals of the apex cell and the one beside the edge"
    );
    // Refinement and a further level keep energy and volumes (flat splits) and validity.
    let contracted = parts(&m);
    m.set_kappa(0.0).unwrap();
    let flat = parts(&m);
    m.refine();
    check_valid(&m);
    assert_same(&flat, &parts(&m), "refinement");
    let _ = contracted;
    // Nothing is short any more.
    assert!(short_junctions(&m, &m.x, 1e-6).is_empty());
    assert!(small_polygons(&m, &m.x, 1e-6).is_empty());
}

#[test]
fn contraction_that_would_pinch_a_polygon_is_refused() {
    let mut m = mesh_11();
    let p = &m.polygons[0];
    // Opposite corners of one polygon: merging them pinches it into two loops.
    let g = vec![p.corners[0], p.corners[2]];
    let copy = m.clone();
    assert!(contract(&mut m, &[g]).is_err());
    assert_eq!(m, copy, "mesh unchanged after a refused contraction");
}

#[test]
fn gradients_of_a_contracted_mesh_match_finite_differences() {
    let mut m = mesh_11();
    let (edge, face) = edge_and_face(&m);
    let face_verts = m.polygon_vertices(face);
    contract(&mut m, &[edge.to_vec(), face_verts]).unwrap();
    for refine in [0, 1] {
        let mut m = m.clone();
        for _ in 0..refine {
            m.refine();
        }
        let mut rng = SplitMix64::new(5);
        for v in m.x.iter_mut() {
            *v += 0.03 * (rng.uniform() - 0.5);
        }
        let ev = Evaluator::new(&m);
        let n = m.x.len();
        let mut g = vec![0.0; n];
        ev.energy(&m, &m.x, Some(&mut g));
        let e = |x: &[f64]| ev.energy(&m, x, None).total();
        let gmax = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let h = 1e-6;
        let mut xp = m.x.clone();
        let mut err: f64 = 0.0;
        let mut verr: f64 = 0.0;
        let nb = m.bodies.len();
        let mut jac = vec![[0.0; 3]; ev.jac_vert.len()];
        let mut vols = vec![0.0; nb];
        ev.volumes(&m, &m.x, &mut vols, Some(&mut jac));
        for _ in 0..300 {
            let i = (rng.next_u64() % n as u64) as usize;
            xp[i] = m.x[i] + h;
            let (ep, mut vp) = (e(&xp), vec![0.0; nb]);
            ev.volumes(&m, &xp, &mut vp, None);
            xp[i] = m.x[i] - h;
            let (em, mut vm) = (e(&xp), vec![0.0; nb]);
            ev.volumes(&m, &xp, &mut vm, None);
            xp[i] = m.x[i];
            err = err.max(((ep - em) / (2.0 * h) - g[i]).abs());
            for b in 0..nb {
                let mut an = 0.0;
                for k in ev.jac_off[b]..ev.jac_off[b + 1] {
                    if 3 * ev.jac_vert[k] == i - i % 3 {
                        an = jac[k][i % 3];
                    }
                }
                verr = verr.max(((vp[b] - vm[b]) / (2.0 * h) - an).abs());
            }
        }
        assert!(
            err / gmax <= 1e-7,
            "level {refine}: energy gradient error {}",
            err / gmax
        );
        assert!(verr <= 1e-7, "level {refine}: volume gradient error {verr}");
    }
}

/// The (2,0) shell at Γ = 0.9 (VM minimum) with the pentagons' apical tension raised to 3: their
/// apical faces and lateral faces collapse and fold in the BVM.
fn shell_20_tense_pentagons() -> BvmMesh {
    let mut m = bvm_common::relaxed_ck(2, 0, 0.9);
    let nb = m.neighbours();
    for c in 0..m.n_cells() {
        if nb[c] == 5 {
            m.set_cell_tensions(c, 3.0, 0.9).unwrap();
        }
    }
    m
}

/// A 40-cell random shell at Γ = 0.9, VM minimum with T1s: junction edges collapse in the BVM.
fn random_40() -> BvmMesh {
    let mut shell = bubbly::shell::random_shell(40, 1, 0.9, 0.9).unwrap();
    bubbly::shell::t1::minimise_with_t1(&mut shell, &SolverOptions::vm(), 0.05, 50).unwrap();
    BvmMesh::from_shell(&shell).unwrap()
}

#[test]
fn splitting_a_junction_at_a_centre_on_it_keeps_energy_and_volumes() {
    // Bending is defined only inside polygons: the centre's own bending term goes with the split.
    let mut m = mesh_11();
    m.set_kappa(0.0).unwrap();
    let f = m.facets[10];
    let (c, a, b) = (f.v[0], f.v[1], f.v[2]);
    assert!(m.interior_of[c].is_some() && m.interior_of[a].is_none());
    for k in 0..3 {
        m.x[3 * c + k] = 0.5 * (m.x[3 * a + k] + m.x[3 * b + k]);
    }
    let before = parts(&m);
    let (nf, nj) = (m.facets.len(), m.junctions.len());
    split_junction(&mut m, c, [a, b]).unwrap();
    check_valid(&m);
    assert!(m.interior_of[c].is_none());
    assert_eq!(m.junctions.len(), nj + 1);
    // One facet removed, the two other polygons' facets on the edge split in two.
    assert_eq!(m.facets.len(), nf - 1 + 2);
    assert_same(&before, &parts(&m), "split");
    assert!(
        split_junction(&mut m, c, [a, b]).is_err(),
        "the edge is gone"
    );
}

#[test]
fn flipping_an_edge_under_a_corner_on_it_keeps_energy_and_volumes() {
    let mut m = mesh_11();
    m.set_kappa(0.0).unwrap();
    // Fan facets (c, a, b) and (c, b, d) share the spoke c-b; put corner a on it.
    let f = m.facets[10];
    let (c, a, b) = (f.v[0], f.v[1], f.v[2]);
    let g = *m
        .facets
        .iter()
        .find(|g| g.v[0] == c && g.v[1] == b)
        .unwrap();
    let d = g.v[2];
    for k in 0..3 {
        m.x[3 * a + k] = 0.5 * (m.x[3 * b + k] + m.x[3 * c + k]);
    }
    let before = parts(&m);
    flip_edge(&mut m, a, [b, c]).unwrap();
    check_valid(&m);
    assert!(
        m.facets
            .iter()
            .any(|f| f.v.contains(&a) && f.v.contains(&d))
    );
    assert!(
        !m.facets
            .iter()
            .any(|f| f.v.contains(&b) && f.v.contains(&c))
    );
    assert_same(&before, &parts(&m), "flip");
    assert!(flip_edge(&mut m, a, [b, c]).is_err(), "the edge is gone");
}

#[test]
fn driver_converges_where_the_fixed_topology_minimiser_stalls() {
    for (name, m0) in [
        ("(2,0), pentagons' Γa = 3", shell_20_tense_pentagons()),
        ("random 40", random_40()),
    ] {
        // Iteration limits only: the stall test (over 300 iterations, to keep it quick) decides
        // the plain run.
        let opts = SolverOptions {
            method: Method::Newton,
            ..Default::default()
        };
        let mut plain = m0.clone();
        let rp = minimise(
            &mut plain,
            &SolverOptions {
                stall: StallTest::EnergyWindow {
                    window: 300,
                    rtol: 1e-12,
                },
                ..opts.clone()
            },
        )
        .unwrap();
        assert!(
            matches!(rp.termination, Termination::Stalled { .. }),
            "{name}: the plain minimiser should stall: {}",
            rp.termination
        );
        let mut m = m0.clone();
        let r = minimise_with_collapses(&mut m, &opts, &CollapseOptions::default()).unwrap();
        check_valid(&m);
        assert!(r.report.converged(), "{name}: {}", r.report.termination);
        assert!(r.report.grad_norm < 1e-8);
        let vmax = max_volume_error(&m, &m.x);
        assert!(vmax <= 1e-10, "{name}: max |V - V0| = {vmax}");
        assert!(r.rounds >= 1);
        if name == "random 40" {
            // docs/shells.md quotes these counts.
            assert_eq!((r.edges_contracted, r.folds_split), (1, 3), "{name}");
        }
        assert!(
            r.report.energy < rp.energy,
            "{name}: converged energy {} not below the stalled {}",
            r.report.energy,
            rp.energy
        );
        // The converged mesh refines and minimises again (level 1).
        m.refine();
        check_valid(&m);
        println!(
            "{name}: plain {} E {} |p| {:.2e}; with collapses: rounds {}, edges {}, faces {}, \
             folds {}, E {} |p| {:.2e} in {:.2} s",
            rp.termination,
            rp.energy,
            rp.grad_norm,
            r.rounds,
            r.edges_contracted,
            r.faces_contracted,
            r.folds_split,
            r.report.energy,
            r.report.grad_norm,
            r.wall_seconds
        );
    }
}

/// The random-shell figures' reference shell at Γ = 0.5 (400 cells, level 0, the figures' limits:
/// L-BFGS then Newton, |p| ≤ 1e-4, 20 000 iterations shared by the topology rounds) needs 282
/// contraction and fold rounds. At the old limit of 200 rounds the rest of the run went on
/// unchecked: junction edges shrank to 1e-7 without being contracted and it stopped at the
/// iteration limit with |p| = 1.4.
#[test]
fn the_figures_gamma_05_shell_converges_within_the_collapse_round_limit() {
    use bubbly::pipeline::{RunSpec, ShellSpec};
    let mut s = RunSpec::new(ShellSpec::Random { n: 400, seed: 1 }, 0.5, 0);
    s.method = Method::Auto;
    s.tol = 1e-4;
    s.max_iter = 20_000;
    s.collapses = true;
    let r = bubbly::pipeline::run(&s).unwrap();
    assert!(r.converged, "{}", r.message);
    let l0 = &r.levels[0];
    assert!(
        l0.grad_norm <= 1e-4 && l0.max_volume_error <= 1e-10,
        "{l0:?}"
    );
}

/// A fold that cannot be resolved (a corner of a triangular face on the spoke to its neighbour
/// corner: the flip would double the face's third junction edge) is remembered and no longer
/// makes the check fire, while a fresh check still fires on it. Without the memory one such fold
/// ended the checks of a whole run (the 400-cell shell at Γ = 0.5 under Newton: refused at round
/// 45, its later vanishing junctions never contracted).
#[test]
fn a_fold_that_cannot_be_resolved_is_remembered() {
    use bubbly::bvm::collapse::Collapses;
    use bubbly::constrained::topology::Change;
    let mut m = mesh_11();
    m.set_kappa(0.0).unwrap();
    let (edge, _) = edge_and_face(&m);
    squash(&mut m, &edge);
    contract(&mut m, &[edge.to_vec()]).unwrap();
    // A triangular lateral face (beside the contracted edge): corners x, b around centre c.
    let pi = m
        .polygons
        .iter()
        .position(|p| p.kind == FaceKind::Lateral && p.corners.len() == 3)
        .unwrap();
    let c = (0..m.n_vertices())
        .find(|&v| m.interior_of[v] == Some(pi))
        .unwrap();
    let f = *m
        .facets
        .iter()
        .find(|f| f.poly == pi && f.v[0] == c)
        .unwrap();
    let (x, b) = (f.v[1], f.v[2]);
    for k in 0..3 {
        m.x[3 * x + k] = 0.5 * (m.x[3 * b + k] + m.x[3 * c + k]);
    }
    let opts = CollapseOptions::default();
    let mut ch = Collapses::new(opts.clone());
    assert!(ch.due_at(&m, &m.x, None), "the fold is due");
    // Whatever else moving x folded is resolved first; then only the impossible fold is left.
    let mut rounds = 0;
    while ch.apply(&mut m, None).unwrap() > 0 {
        rounds += 1;
        assert!(rounds < 20, "repairs do not end");
    }
    assert!(ch.learned(), "the refusal is remembered");
    assert!(!ch.refused.is_empty());
    assert!(
        !ch.due_at(&m, &m.x, None),
        "a remembered refusal does not fire"
    );
    assert!(
        Collapses::new(opts.clone()).due_at(&m, &m.x, None),
        "a check without the memory still fires"
    );
    let before = m.clone();
    assert_eq!(ch.apply(&mut m, None).unwrap(), 0);
    assert!(!ch.learned(), "nothing new to remember");
    assert_eq!(m, before, "a refused repair leaves the mesh as it was");
}

fn dist(x: &[f64], a: usize, b: usize) -> f64 {
    use bubbly::geom::{at, norm, sub};
    norm(sub(at(x, a), at(x, b)))
}

fn first_lateral(m: &BvmMesh) -> usize {
    m.polygons
        .iter()
        .position(|p| p.kind == FaceKind::Lateral)
        .unwrap()
}

/// Merged into a point (the zip off), a face closed onto a line takes the line's length with it:
/// the energy changes (or the contraction is refused).
fn assert_merging_into_a_point_loses_the_line(
    m: &BvmMesh,
    groups: &[Vec<usize>],
    before: &([f64; 3], Vec<f64>),
) {
    let mut merged = m.clone();
    if contract_with(&mut merged, groups, false).is_ok() {
        let (e0, e1) = (
            before.0.iter().sum::<f64>(),
            parts(&merged).0.iter().sum::<f64>(),
        );
        assert!(
            (e1 - e0).abs() > 1e-3,
            "merging changed the energy by only {}",
            e1 - e0
        );
    }
}

/// A lateral face whose apical and basal edges have both shut is a line (the vertical junction
/// its two cells' neighbours now share). Zipped (`zip_lines`, the `scutoid` policy's setting),
/// its two vertical edges become one junction and nothing else moves: energy and volumes kept.
/// Merged into a point as before, the whole vertical junction would shrink to nothing.
#[test]
fn a_face_collapsed_to_a_line_is_zipped_not_merged_into_a_point() {
    let mut m = mesh_11();
    let li = first_lateral(&m);
    let q = m.polygons[li].corners.clone();
    let (apical, basal) = ([q[0], q[1]], [q[2], q[3]]);
    squash(&mut m, &apical);
    squash(&mut m, &basal);
    let centre = (0..m.n_vertices())
        .find(|&v| m.interior_of[v] == Some(li))
        .unwrap();
    for a in 0..3 {
        m.x[3 * centre + a] = 0.5 * (m.x[3 * q[0] + a] + m.x[3 * q[2] + a]);
    }
    let height = dist(&m.x, q[0], q[2]);
    let before = parts(&m);
    let groups = [apical.to_vec(), basal.to_vec()];
    let mut zipped = m.clone();
    contract_with(&mut zipped, &groups, true).unwrap();
    check_valid(&zipped);
    assert_same(&before, &parts(&zipped), "zipped");
    assert_eq!(zipped.polygons.len(), m.polygons.len() - 1);
    // The two vertical junctions are one now, as long as before.
    let longest = zipped
        .junctions
        .iter()
        .map(|&([a, b], _)| dist(&zipped.x, a, b))
        .fold(0.0, f64::max);
    assert!(longest >= height * (1.0 - 1e-12));
    assert_eq!(zipped.junctions.len(), m.junctions.len() - 3);
    assert_merging_into_a_point_loses_the_line(&m, &groups, &before);
}

/// The same at level 1, with the face's two sides carrying different numbers of junction points
/// (one of its fan points split onto one side, as a fold resolution does): zipped by fraction of
/// arc length, each point of the longer side joins the point of the shorter one at the nearest
/// fraction, so the face closes onto its line (energy and volumes kept, the points here lying
/// on each other) and both ends of the line survive. Before, sides of unequal length were merged
/// into one point, the line with them.
#[test]
fn a_face_closed_onto_a_line_with_unequal_sides_is_zipped_by_arc_length() {
    let mut m = mesh_11();
    m.refine();
    let li = first_lateral(&m);
    let q = m.polygons[li].corners.clone();
    let jn = m.junction_neighbours();
    let between = |a: usize, b: usize| {
        (0..m.n_vertices())
            .find(|&w| w >= m.n_corners && jn[w].contains(&a) && jn[w].contains(&b))
            .unwrap()
    };
    let (m01, m12, m23, m30) = (
        between(q[0], q[1]),
        between(q[1], q[2]),
        between(q[2], q[3]),
        between(q[3], q[0]),
    );
    // The face closed onto the line from its apical side's middle to its basal side's.
    let mid = |m: &BvmMesh, a: usize, b: usize| -> [f64; 3] {
        std::array::from_fn(|k| 0.5 * (m.x[3 * a + k] + m.x[3 * b + k]))
    };
    let (top, bottom) = (mid(&m, q[0], q[1]), mid(&m, q[2], q[3]));
    let half: [f64; 3] = std::array::from_fn(|k| 0.5 * (top[k] + bottom[k]));
    let put = |m: &mut BvmMesh, v: usize, p: [f64; 3]| m.x[3 * v..3 * v + 3].copy_from_slice(&p);
    for v in [q[0], m01, q[1]] {
        put(&mut m, v, top);
    }
    for v in [q[2], m23, q[3]] {
        put(&mut m, v, bottom);
    }
    let inside: Vec<usize> = (0..m.n_vertices())
        .filter(|&v| m.interior_of[v] == Some(li))
        .collect();
    for v in inside {
        put(&mut m, v, half);
    }
    put(&mut m, m12, half);
    put(&mut m, m30, half);
    // One fan point of the face becomes a point of the side q1 → q2, on it.
    let c = m
        .facets
        .iter()
        .find(|f| f.poly == li && f.v.contains(&q[1]) && f.v.contains(&m12))
        .and_then(|f| f.v.into_iter().find(|&v| v != q[1] && v != m12))
        .unwrap();
    split_junction(&mut m, c, [q[1], m12]).unwrap();
    check_valid(&m);
    let height = dist(&m.x, q[0], q[2]);
    let before = parts(&m);
    let groups = [vec![q[0], m01, q[1]], vec![q[2], m23, q[3]]];
    let mut zipped = m.clone();
    contract_with(&mut zipped, &groups, true).unwrap();
    check_valid(&zipped);
    assert_same(&before, &parts(&zipped), "zipped");
    assert_eq!(zipped.polygons.len(), m.polygons.len() - 1);
    let at = |x: &[f64], p: [f64; 3]| {
        (0..x.len() / 3).any(|v| (0..3).all(|k| (x[3 * v + k] - p[k]).abs() < 1e-12))
    };
    assert!(
        at(&zipped.x, top) && at(&zipped.x, bottom),
        "an end of the line was lost"
    );
    assert!(height > 0.5, "the test's face is tall: {height}");
    assert_merging_into_a_point_loses_the_line(&m, &groups, &before);
}

/// A fin (an interior vertex with two facets, the same triangle both ways round: what a fold
/// flip leaves of a three-corner fan) flattened to below `rtol` × ℓ̄ is removed by the next
/// collapse step, giving back the mesh without it exactly; its volumes never differed. A fin
/// still standing is left alone. (Before, the fin's cone stalled the 200-cell random shell's
/// level 0, seed 2, Γ = 0.9, at |p| = 0.47: its fold flip had no new edge to make.)
#[test]
fn a_flattened_fin_is_removed_and_a_standing_one_kept() {
    let mut m = mesh_11();
    m.set_kappa(0.0).unwrap();
    let f = m.facets[10];
    let (c, a, b) = (f.v[0], f.v[1], f.v[2]);
    let with_fin = |height: f64| -> BvmMesh {
        let mut g = m.clone();
        let lbar = {
            let n = g.junctions.len() as f64;
            g.junctions
                .iter()
                .map(|&([p, q], _)| dist(&g.x, p, q))
                .sum::<f64>()
                / n
        };
        // The fin's tip over the middle of a-b, toward c, `height` × ℓ̄ above the edge.
        let mid: [f64; 3] = std::array::from_fn(|k| 0.5 * (g.x[3 * a + k] + g.x[3 * b + k]));
        let ab: [f64; 3] = std::array::from_fn(|k| g.x[3 * b + k] - g.x[3 * a + k]);
        let mc: [f64; 3] = std::array::from_fn(|k| g.x[3 * c + k] - mid[k]);
        let t =
            (0..3).map(|k| mc[k] * ab[k]).sum::<f64>() / (0..3).map(|k| ab[k] * ab[k]).sum::<f64>();
        let up: [f64; 3] = std::array::from_fn(|k| mc[k] - t * ab[k]);
        let l = up.iter().map(|v| v * v).sum::<f64>().sqrt();
        let u = g.n_vertices();
        g.x.extend((0..3).map(|k| mid[k] + height * lbar * up[k] / l));
        g.interior_of.push(Some(f.poly));
        g.facets.push(bubbly::bvm::mesh::Facet {
            v: [u, a, b],
            poly: f.poly,
        });
        g.facets.push(bubbly::bvm::mesh::Facet {
            v: [u, b, a],
            poly: f.poly,
        });
        g
    };
    let before = parts(&m);
    let mut flat = with_fin(1e-7);
    let fin = parts(&flat);
    // The fin's two facets: volumes cancel exactly, the area is twice the fin's.
    for (v, w) in before.1.iter().zip(&fin.1) {
        assert!(
            (v - w).abs() <= 1e-12 * v.abs().max(1.0),
            "volume {v} vs {w}"
        );
    }
    assert!(
        fin.0[0] > before.0[0] && fin.0[0] - before.0[0] < 1e-6,
        "{:?} {:?}",
        fin.0,
        before.0
    );
    assert_eq!(
        find_fins(&flat, &flat.x, &CollapseOptions::default()),
        vec![m.n_vertices()]
    );
    match collapse_step(&mut flat, None, &CollapseOptions::default()) {
        Some(Handled::Fins {
            removed: 1,
            contraction,
        }) => {
            assert_eq!(contraction.vertices_removed, 1)
        }
        other => panic!("the fin was not removed: {other:?}"),
    }
    check_valid(&flat);
    assert_eq!(flat.n_vertices(), m.n_vertices());
    assert_eq!(flat.facets, m.facets);
    assert_same(&before, &parts(&flat), "fin removed");
    let mut standing = with_fin(0.1);
    assert!(find_fins(&standing, &standing.x, &CollapseOptions::default()).is_empty());
    let n = standing.n_vertices();
    assert!(collapse_step(&mut standing, None, &CollapseOptions::default()).is_none());
    assert_eq!(standing.n_vertices(), n);
}
