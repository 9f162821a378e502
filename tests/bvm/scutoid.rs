//! Scutoid splits (`bvm::scutoid`): a split keeps every body closed, changes energy and volumes
//! continuously, and its opening rate, measured on the facets it touches, equals the whole mesh's
//! finite difference; the tabu rule holds; on a random shell the splits lower the energy below
//! the fixed-topology minimum and are kept.

use crate::common::check_valid;
use bubbly::bvm::BvmMesh;
use bubbly::bvm::collapse::{
    CollapseOptions, Collapses, minimise_changing, minimise_with_collapses,
};
use bubbly::bvm::energy::{energy, volumes};
use bubbly::bvm::minimise::Method;
use bubbly::bvm::scutoid::{
    ScutoidOptions, Scutoids, WithScutoids, multicellular_vertices, neighbour_pairs,
    one_sided_pairs, opening_rate, pressures, split_vertex,
};
use bubbly::constrained::SolverOptions;

fn newton(max_iter: usize) -> SolverOptions {
    SolverOptions {
        method: Method::Newton,
        max_iter,
        ..Default::default()
    }
}

/// A 40-cell random shell at its fixed-topology minimum. Seed 1 (tests/bvm/collapse.rs's): one
/// junction contracted, an apical fourfold vertex; seed 2: apical four- and fivefold vertices and
/// a basal fourfold one.
pub(crate) fn random_40_fixed(seed: u64) -> (BvmMesh, f64) {
    let mut shell = bubbly::shell::random_shell(40, seed, 0.9, 0.9).unwrap();
    bubbly::shell::t1::minimise_with_t1(&mut shell, &SolverOptions::vm(), 0.05, 50).unwrap();
    let mut m = BvmMesh::from_shell(&shell).unwrap();
    let r = minimise_with_collapses(&mut m, &newton(20_000), &CollapseOptions::default()).unwrap();
    assert!(r.report.converged(), "{}", r.report.termination);
    (m, r.report.energy)
}

/// Every split of every fourfold-or-more vertex of `m`: closed bodies, O(ε) changes, and the
/// opening rate equal to the whole mesh's difference of E − Σ λ V.
fn check_splits(m: &BvmMesh, what: &str) -> usize {
    let verts = multicellular_vertices(m);
    assert!(!verts.is_empty(), "{what}: no vertex where four cells meet");
    let lambda = pressures(m, &m.x).unwrap();
    let (e0, v0) = (energy(m, &m.x), volumes(m, &m.x));
    let mut tried = 0;
    for (v, side, cells) in &verts {
        let k = cells.len();
        for i in 0..k {
            for j in i + 2..k {
                if (j + 1) % k == i {
                    continue;
                }
                let pair = [cells[i], cells[j]];
                for eps in [1e-7, 1e-4] {
                    let mut s = m.clone();
                    if split_vertex(&mut s, *v, *side, pair, eps).is_err() {
                        continue;
                    }
                    tried += 1;
                    check_valid(&s);
                    assert_eq!(
                        s.open_body_edges(),
                        0,
                        "{what}: split {v} {pair:?} opens a body"
                    );
                    let (e1, v1) = (energy(&s, &s.x), volumes(&s, &s.x));
                    let dv = v0
                        .iter()
                        .zip(&v1)
                        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
                    assert!(
                        (e1 - e0).abs() <= 10.0 * eps && dv <= 10.0 * eps,
                        "{what}: dE {} dV {dv} at eps {eps}",
                        e1 - e0
                    );
                    let full = (e1
                        - e0
                        - lambda
                            .iter()
                            .zip(v1.iter().zip(&v0))
                            .map(|(l, (a, b))| l * (a - b))
                            .sum::<f64>())
                        / eps;
                    let local = opening_rate(m, *v, *side, pair, eps).unwrap();
                    assert!(
                        (full - local).abs() <= 1e-6 * (1.0 + full.abs()) + 1e-9 / eps,
                        "{what}: split {v} {pair:?} at {eps}: local rate {local} whole-mesh {full}"
                    );
                }
            }
        }
    }
    assert!(tried > 0, "{what}: no split could be made");
    tried
}

#[test]
fn a_split_keeps_bodies_closed_is_continuous_and_its_rate_is_exact() {
    let (m, _) = random_40_fixed(2);
    let sides: std::collections::HashSet<_> = multicellular_vertices(&m)
        .iter()
        .map(|v| (v.1, v.2.len()))
        .collect();
    assert_eq!(sides.len(), 3, "seed 2's vertices: {sides:?}");
    let n0 = check_splits(&m, "level 0");
    let mut m1 = m.clone();
    m1.refine();
    let n1 = check_splits(&m1, "level 1");
    // With a basal line tension the basal split's rate has a line term (refinement writes some
    // junctions with their ends unsorted).
    m1.set_line_tension(0.2).unwrap();
    let n2 = check_splits(&m1, "level 1, line tension 0.2");
    println!("splits checked: {n0} at level 0, {n1} at level 1, {n2} with line tension");
    assert!(
        n0 == n1 && n1 == n2,
        "a split made at level 0 fails at level 1"
    );
}

#[test]
fn a_pair_that_shares_a_face_or_lost_its_junction_is_never_split_together() {
    let (m, _) = random_40_fixed(1);
    let (v, side, cells) = multicellular_vertices(&m).into_iter().next().unwrap();
    // The fourfold vertex of the contraction: the pair whose junction vanished still shares
    // its (now triangular) lateral face, so splitting it back is refused.
    let lateral: std::collections::HashSet<(usize, usize)> = m
        .polygons
        .iter()
        .filter_map(|p| Some((p.cells[0]?.min(p.cells[1]?), p.cells[0]?.max(p.cells[1]?))))
        .collect();
    let met = (0..cells.len())
        .flat_map(|i| (0..cells.len()).map(move |j| (i, j)))
        .filter(|&(i, j)| {
            let (a, b) = (cells[i].min(cells[j]), cells[i].max(cells[j]));
            i != j && lateral.contains(&(a, b))
        })
        .count();
    assert!(
        met >= 2,
        "the contracted pair should meet at {v} ({side:?}): {cells:?}"
    );
    let mut sc = Scutoids::new(ScutoidOptions::default());
    let due = sc.survey(&m);
    for d in &due {
        let key = (d.cells[0].min(d.cells[1]), d.cells[0].max(d.cells[1]));
        assert!(
            !lateral.contains(&key),
            "a split between neighbours is due: {d:?}"
        );
    }
    // Every due pair, once recorded as lost on its side, is no longer due.
    for d in &due {
        sc.lost.insert((
            d.side,
            d.cells[0].min(d.cells[1]),
            d.cells[0].max(d.cells[1]),
        ));
    }
    assert!(sc.survey(&m).is_empty(), "lost pairs are split again");
    println!("{} splits due at the fixed-topology minimum", due.len());
}

#[test]
fn splits_lower_the_energy_below_the_fixed_minimum_and_are_kept() {
    let (_, e_fixed) = random_40_fixed(1);
    let mut shell = bubbly::shell::random_shell(40, 1, 0.9, 0.9).unwrap();
    bubbly::shell::t1::minimise_with_t1(&mut shell, &SolverOptions::vm(), 0.05, 50).unwrap();
    let mut m = BvmMesh::from_shell(&shell).unwrap();
    let mut w = WithScutoids {
        inner: Collapses::new(CollapseOptions::default()),
        scutoids: Scutoids::new(ScutoidOptions::default()),
    };
    let out = minimise_changing(&mut m, &newton(5_000), &mut w, 2000).unwrap();
    check_valid(&m);
    assert_eq!(m.open_body_edges(), 0);
    let made = &w.scutoids.made;
    assert!(!made.is_empty(), "no split made");
    assert!(made.iter().all(|s| s.slope < 0.0));
    for s in made {
        let key = (s.cells[0].min(s.cells[1]), s.cells[0].max(s.cells[1]));
        let kept = neighbour_pairs(&m, s.side).contains(&key);
        let lost = w.scutoids.lost.contains(&(s.side, key.0, key.1));
        assert!(
            kept || lost,
            "split {s:?} neither kept nor recorded as lost"
        );
    }
    let kept = made
        .iter()
        .filter(|s| {
            neighbour_pairs(&m, s.side)
                .contains(&(s.cells[0].min(s.cells[1]), s.cells[0].max(s.cells[1])))
        })
        .count();
    assert!(
        2 * kept > made.len(),
        "most splits undone: {kept} of {}",
        made.len()
    );
    println!(
        "fixed minimum {e_fixed:.10}; with splits {:.10} ({}; {} splits, {kept} kept, {} pairs lost)",
        out.report.energy,
        out.report.termination,
        made.len(),
        w.scutoids.lost.len()
    );
    assert!(
        out.report.energy < e_fixed - 0.05,
        "{} not below {e_fixed}",
        out.report.energy
    );
}

/// Under `scutoid` the fold flips once cycled: the 40-cell shell of seed 2 at level 0 made 1096
/// fold resolutions in 755 rounds from the CLI (one fold flipped back and forth 362 times), 370
/// by this spec, stalled. With the policy's tabu on fold flips (`CollapseOptions::fold_tabu`) no
/// flip puts back an edge a flip removed: 54 resolutions (still stalled, lower, 3.5 s).
#[test]
fn fold_flips_do_not_cycle_under_the_scutoid_policy() {
    use bubbly::pipeline::{RunSpec, ShellSpec, Topology};
    let mut spec = RunSpec::new(ShellSpec::Random { n: 40, seed: 2 }, 0.9, 0);
    spec.topology = Topology::Scutoid;
    assert!(spec.collapse_options().fold_tabu);
    let r = bubbly::pipeline::run(&spec).unwrap();
    let c = r.collapses.expect("collapse stats");
    println!("{c:?}, E = {}", r.bvm.energy);
    assert!(c.scutoids > 0);
    assert!(
        c.folds_resolved < 200,
        "{} fold resolutions",
        c.folds_resolved
    );
}

#[cfg(feature = "render")]
#[test]
fn a_split_junction_is_one_sided_and_drawn_as_such() {
    use bubbly::bvm::scutoid::Side;
    use bubbly::render::{Faces, Soup, one_sided_junctions};
    let (m, _) = random_40_fixed(2);
    // The fixed topology's own one-sided pairs: a junction contracted on one side leaves its two
    // cells neighbours on the other only.
    let before = one_sided_junctions(&m);
    assert!(
        !before.is_empty(),
        "seed 2's minimum has contracted junctions"
    );
    let (v, side, cells) = multicellular_vertices(&m)
        .into_iter()
        .find(|(_, s, c)| *s == Side::Apical && c.len() == 4)
        .expect("seed 2 has an apical fourfold vertex");
    let pair = [cells[0], cells[2]];
    let mut s = m.clone();
    split_vertex(&mut s, v, side, pair, 1e-2).unwrap();
    let after = one_sided_junctions(&s);
    // By cell pairs (the split renumbers the vertex it moves): the fixed minimum's one-sided
    // pairs and the split's pair, apical only.
    let one_sided = |mesh: &BvmMesh| {
        let [a, b] = one_sided_pairs(mesh);
        let mut out: std::collections::BTreeSet<_> = a.into_iter().map(|p| (true, p)).collect();
        out.extend(b.into_iter().map(|p| (false, p)));
        out
    };
    let key = (pair[0].min(pair[1]), pair[0].max(pair[1]));
    let mut want = one_sided(&m);
    assert!(
        want.insert((true, key)),
        "the pair was apical neighbours already"
    );
    assert_eq!(one_sided(&s), want);
    assert!(neighbour_pairs(&s, Side::Apical).contains(&key));
    assert!(!neighbour_pairs(&s, Side::Basal).contains(&key));
    // The new junction is one edge at level 0, between two new apical vertices.
    assert_eq!(after.len(), before.len() + 1);
    // The picture marks each one-sided junction edge on both surface facets along it.
    let soup = Soup::from_bvm(&s, Faces::default(), None);
    let marked: usize = soup
        .tris
        .iter()
        .map(|t| t.one_sided.iter().filter(|&&x| x).count())
        .sum();
    let marked_before: usize = Soup::from_bvm(&m, Faces::default(), None)
        .tris
        .iter()
        .map(|t| t.one_sided.iter().filter(|&&x| x).count())
        .sum();
    assert_eq!((marked_before, marked), (2 * before.len(), 2 * after.len()));
}
