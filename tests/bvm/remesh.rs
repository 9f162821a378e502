//! Interface remeshing (src/bvm/remesh.rs) on the Caspar–Klug (2,0) shell at level 2 (its VM
//! minimum refined: every level-0 fan triangle is 16 coplanar triangles, so an operation inside
//! one of them has an exact planar answer). For each operation: it is triggered where a vertex was
//! moved to make it due, the mesh stays valid (each closed body's edges used twice with opposite
//! orientations, volumes positive and origin-independent, each polygon a disc, polygon boundaries
//! and junction points unchanged), a planar operation keeps area and volumes, a lifted one jumps
//! by an amount that shrinks with the lift, and the volumes are restored to 1e-12. A healthy mesh
//! (the refined cube, a mesh already remeshed) triggers nothing.

use crate::common::{closed, cube, relaxed_ck, restore_volumes};
use bubbly::bvm::BvmMesh;
use bubbly::bvm::energy::{energy, max_volume_error, volumes};
use bubbly::bvm::remesh::{RemeshOptions, RemeshReport, min_quality, remesh};
use bubbly::geom::{V3, cross, dot, norm, sub};
use std::collections::{BTreeSet, HashMap};

/// The (2,0) shell's VM minimum at Γ = 0.9, refined twice.
fn level2() -> BvmMesh {
    let mut m = relaxed_ck(2, 0, 0.9);
    m.refine();
    m.refine();
    m
}

/// [`level2`] remeshed once with the defaults (its lateral faces' refined triangles are not
/// Delaunay), so that a later call does only what a perturbation made due.
fn clean_level2() -> BvmMesh {
    let mut m = level2();
    let r = remesh(&mut m, &RemeshOptions::default()).unwrap();
    assert!(r.flips > 0 && r.collapses == 0 && r.splits == 0, "{r:?}");
    m
}

/// Positions as exact bit patterns (vertex indices change when remeshing compacts them).
fn bits(p: V3) -> [u64; 3] {
    p.map(f64::to_bits)
}

/// Each polygon's boundary edges (edges of one of its facets only), by endpoint positions.
fn boundaries(m: &BvmMesh) -> Vec<BTreeSet<([u64; 3], [u64; 3])>> {
    (0..m.polygons.len())
        .map(|p| {
            let mut count: HashMap<(usize, usize), usize> = HashMap::new();
            for f in m.facets.iter().filter(|f| f.poly == p) {
                for k in 0..3 {
                    let (a, b) = (f.v[k], f.v[(k + 1) % 3]);
                    *count.entry((a.min(b), a.max(b))).or_default() += 1;
                }
            }
            count
                .into_iter()
                .filter(|&(_, c)| c == 1)
                .map(|((a, b), _)| {
                    let (pa, pb) = (bits(m.pos(a)), bits(m.pos(b)));
                    (pa.min(pb), pa.max(pb))
                })
                .collect()
        })
        .collect()
}

/// Junction points and corners (vertices not inside a polygon), by position.
fn junction_points(m: &BvmMesh) -> BTreeSet<[u64; 3]> {
    (0..m.n_vertices())
        .filter(|&v| m.interior_of[v].is_none())
        .map(|v| bits(m.pos(v)))
        .collect()
}

/// The invariants the energy and the minimiser rely on, and closed, positive bodies whose volume
/// does not depend on the origin, and polygons that are discs.
fn check_valid(m: &BvmMesh) {
    crate::common::check_valid(m);
    assert!(closed(m), "a body is not closed and consistently oriented");
    for (b, &vb) in volumes(m, &m.x).iter().enumerate() {
        let faces: Vec<([usize; 3], f64)> = m
            .facets
            .iter()
            .filter_map(|f| {
                let pb = m.polygons[f.poly].bodies;
                (pb[0] == Some(b))
                    .then_some(1.0)
                    .or((pb[1] == Some(b)).then_some(-1.0))
                    .map(|s| (f.v, s))
            })
            .collect();
        let n = 3.0 * faces.len() as f64;
        let o: V3 = std::array::from_fn(|a| {
            faces
                .iter()
                .flat_map(|(t, _)| t.iter())
                .map(|&v| m.pos(v)[a])
                .sum::<f64>()
                / n
        });
        // The volume about the body's own centre, against the evaluator's about the origin.
        let v: f64 = faces
            .iter()
            .map(|&(t, s)| {
                let [p, q, r] = t.map(|v| sub(m.pos(v), o));
                s * dot(p, cross(q, r)) / 6.0
            })
            .sum();
        assert!(v > 0.0, "body {b} volume {v}");
        assert!((v - vb).abs() <= 1e-12 * v, "body {b}: {v} vs {vb}");
    }
    for p in 0..m.polygons.len() {
        let fs: Vec<[usize; 3]> = m
            .facets
            .iter()
            .filter(|f| f.poly == p)
            .map(|f| f.v)
            .collect();
        let mut verts: Vec<usize> = fs.iter().flatten().copied().collect();
        verts.sort_unstable();
        verts.dedup();
        let mut edges: Vec<(usize, usize)> = fs
            .iter()
            .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
            .collect();
        edges.sort_unstable();
        edges.dedup();
        let chi = verts.len() as i64 - edges.len() as i64 + fs.len() as i64;
        assert_eq!(chi, 1, "polygon {p} is not a disc");
    }
}

/// Check what a remesh changed: validity, unchanged boundaries and junction points.
fn check_against(before: &BvmMesh, after: &BvmMesh) {
    check_valid(after);
    assert_eq!(
        boundaries(before),
        boundaries(after),
        "a polygon boundary changed"
    );
    assert_eq!(junction_points(before), junction_points(after));
    assert_eq!(after.junctions.len(), before.junctions.len());
}

/// Unit normal of a star whose triangles are coplanar (to 1e-12), else None.
fn planar_star(m: &BvmMesh, v: usize) -> Option<V3> {
    let ns: Vec<V3> = m
        .facets
        .iter()
        .filter(|f| f.v.contains(&v))
        .map(|f| {
            let [a, b, c] = f.v.map(|u| m.pos(u));
            let n = cross(sub(b, a), sub(c, a));
            n.map(|x| x / norm(n))
        })
        .collect();
    let n0 = ns[0];
    ns.iter()
        .all(|n| norm(cross(*n, n0)) < 1e-12 && dot(*n, n0) > 0.0)
        .then_some(n0)
}

/// Interior vertices of curved polygons whose star is planar, with the normal.
fn planar_interior(m: &BvmMesh) -> Vec<(usize, V3)> {
    (0..m.n_vertices())
        .filter(|&v| m.interior_of[v].is_some_and(|p| !m.polygons[p].flat))
        .filter_map(|v| planar_star(m, v).map(|n| (v, n)))
        .collect()
}

fn neighbours(m: &BvmMesh, v: usize) -> Vec<usize> {
    let mut n: Vec<usize> = m
        .facets
        .iter()
        .filter(|f| f.v.contains(&v))
        .flat_map(|f| f.v)
        .filter(|&u| u != v)
        .collect();
    n.sort_unstable();
    n.dedup();
    n
}

fn move_to(m: &mut BvmMesh, v: usize, p: V3) {
    m.x[3 * v..3 * v + 3].copy_from_slice(&p);
}

fn surface_area(m: &BvmMesh) -> f64 {
    m.facets
        .iter()
        .map(|f| {
            let [a, b, c] = f.v.map(|u| m.pos(u));
            0.5 * norm(cross(sub(b, a), sub(c, a)))
        })
        .sum()
}

/// Largest volume change between two meshes of the same bodies.
fn dv(a: &BvmMesh, b: &BvmMesh) -> f64 {
    volumes(a, &a.x)
        .iter()
        .zip(volumes(b, &b.x))
        .map(|(u, w)| (u - w).abs())
        .fold(0.0, f64::max)
}

/// Energy jumps of one operation at lifts `hs` (× the mesh's mean edge) off the plane:
/// `perturb(mesh, lift)` makes the operation due; returns (|ΔE| of the operation,
/// |ΔE| once the volumes are restored, the report) per lift, after checking the mesh and the
/// restoration.
fn jumps(
    base: &BvmMesh,
    hs: &[f64],
    opts: &RemeshOptions,
    perturb: &dyn Fn(&mut BvmMesh, f64),
) -> Vec<(f64, f64, RemeshReport)> {
    let h = base.mean_edge(&base.x);
    hs.iter()
        .map(|&lift| {
            let mut m = base.clone();
            perturb(&mut m, lift * h);
            let e0 = energy(&m, &m.x);
            let before = m.clone();
            let r = remesh(&mut m, opts).unwrap();
            check_against(&before, &m);
            let e1 = energy(&m, &m.x);
            let rep = restore_volumes(&mut m);
            let vmax = max_volume_error(&m, &m.x);
            assert!(
                vmax <= 1e-12,
                "volumes after restoring: {vmax:.1e} ({})",
                rep.solve.termination
            );
            let e2 = energy(&m, &m.x);
            println!(
                "lift {lift:.0e}: {r:?}; dE {:.3e}, max dV {:.3e}, dE restored {:.3e}",
                e1 - e0,
                dv(&before, &m),
                e2 - e0
            );
            ((e1 - e0).abs(), (e2 - e0).abs(), r)
        })
        .collect()
}

/// |ΔE| falls by at least 3 per decade of the lift (O(h) or better).
fn assert_shrinks(j: &[(f64, f64, RemeshReport)]) {
    for w in j.windows(2) {
        for (a, b) in [(w[0].0, w[1].0), (w[0].1, w[1].1)] {
            assert!(b < a / 3.0 || b < 1e-12, "jumps {a:.3e} -> {b:.3e}");
        }
    }
}

/// A planar interior vertex c, a triangle (a, b, c) of its star whose edge (a, b) has its other
/// triangle (b, a, d) in the same plane, d not joined to c.
fn flip_site(m: &BvmMesh) -> (usize, V3, [usize; 3]) {
    for (c, n) in planar_interior(m) {
        let nc = neighbours(m, c);
        for f in m.facets.iter().filter(|f| f.v.contains(&c)) {
            let r = f.v.iter().position(|&u| u == c).unwrap();
            let (a, b) = (f.v[(r + 1) % 3], f.v[(r + 2) % 3]);
            let other = m.facets.iter().find(|g| {
                g.poly == f.poly && g.v.contains(&a) && g.v.contains(&b) && !g.v.contains(&c)
            });
            let Some(g) = other else { continue };
            let d = *g.v.iter().find(|&&u| u != a && u != b).unwrap();
            let off = dot(sub(m.pos(d), m.pos(c)), n).abs();
            if off < 1e-12 && !nc.contains(&d) && m.interior_of[d].is_some() {
                return (c, n, [a, b, d]);
            }
        }
    }
    panic!("no planar flip site");
}

#[test]
fn a_flip_is_triggered_exact_when_planar_and_continuous_when_lifted() {
    let base = clean_level2();
    let (c, n, [a, b, _]) = flip_site(&base);
    let (pa, pb, pc) = (base.pos(a), base.pos(b), base.pos(c));
    // c to 90% of the way to the middle of (a, b): the angle at c nears π (in the plane: the
    // star's area and every volume stay as they were).
    let target: V3 = std::array::from_fn(|k| pc[k] + 0.9 * (0.5 * (pa[k] + pb[k]) - pc[k]));
    let perturb = |m: &mut BvmMesh, lift: f64| {
        move_to(m, c, std::array::from_fn(|k| target[k] + lift * n[k]));
    };
    let mut planar = base.clone();
    perturb(&mut planar, 0.0);
    let (a0, v0) = (surface_area(&planar), volumes(&planar, &planar.x));
    let before = planar.clone();
    let r = remesh(&mut planar, &RemeshOptions::default()).unwrap();
    println!("planar: {r:?}");
    assert!(r.flips >= 1 && r.collapses == 0 && r.splits == 0, "{r:?}");
    assert!(r.min_quality_after > r.min_quality_before);
    check_against(&before, &planar);
    let da = (surface_area(&planar) - a0).abs() / a0;
    assert!(da < 1e-10, "a planar flip changed the area by {da:.1e}");
    let dvol = dv(&before, &planar);
    assert!(
        dvol < 1e-13 && v0.len() == planar.bodies.len(),
        "volumes {dvol:.1e}"
    );
    let j = jumps(
        &base,
        &[1e-2, 1e-3, 1e-4],
        &RemeshOptions::default(),
        &perturb,
    );
    assert!(
        j.iter()
            .all(|(_, _, r)| r.flips >= 1 && r.collapses == 0 && r.splits == 0)
    );
    assert_shrinks(&j);
}

/// A collapse made due by `perturb` at lifts 1e-2 … 1e-4 happens each time, with energy jumps
/// that shrink with the lift.
fn collapses_continuously(base: &BvmMesh, perturb: &dyn Fn(&mut BvmMesh, f64)) {
    let j = jumps(
        base,
        &[1e-2, 1e-3, 1e-4],
        &RemeshOptions::default(),
        perturb,
    );
    assert!(j.iter().all(|(_, _, r)| r.collapses >= 1 && r.splits == 0));
    assert_shrinks(&j);
}

/// A planar interior vertex r and a junction point k joined to it.
fn collapse_site(m: &BvmMesh) -> (usize, V3, usize) {
    for (r, n) in planar_interior(m) {
        if let Some(&k) = neighbours(m, r)
            .iter()
            .find(|&&k| m.interior_of[k].is_none())
        {
            return (r, n, k);
        }
    }
    panic!("no planar collapse site");
}

#[test]
fn a_collapse_into_a_junction_point_is_triggered_keeps_the_boundary_and_is_continuous() {
    let base = clean_level2();
    let (r, n, k) = collapse_site(&base);
    let (pr, pk) = (base.pos(r), base.pos(k));
    let h = base.mean_edge(&base.x);
    let l = norm(sub(pk, pr));
    // r at 1e-3 of the mean edge from k along their edge (in the plane), lifted by `lift`.
    let t = 1.0 - 1e-3 * h / l;
    let perturb = |m: &mut BvmMesh, lift: f64| {
        move_to(
            m,
            r,
            std::array::from_fn(|i| pr[i] + t * (pk[i] - pr[i]) + lift * n[i]),
        );
    };
    let mut planar = base.clone();
    perturb(&mut planar, 0.0);
    let a0 = surface_area(&planar);
    let before = planar.clone();
    let r0 = remesh(&mut planar, &RemeshOptions::default()).unwrap();
    println!("planar: {r0:?}");
    assert!(r0.collapses >= 1 && r0.splits == 0, "{r0:?}");
    assert_eq!(planar.n_vertices(), before.n_vertices() - r0.collapses);
    check_against(&before, &planar);
    let da = (surface_area(&planar) - a0).abs() / a0;
    assert!(da < 1e-10, "a planar collapse changed the area by {da:.1e}");
    assert!(dv(&before, &planar) < 1e-13);
    collapses_continuously(&base, &perturb);
}

#[test]
fn a_collapse_of_two_interior_points_is_continuous() {
    let base = clean_level2();
    let (r, n, k) = planar_interior(&base)
        .into_iter()
        .find_map(|(r, n)| {
            neighbours(&base, r)
                .into_iter()
                .find(|&k| base.interior_of[k].is_some())
                .map(|k| (r, n, k))
        })
        .expect("two joined interior points");
    let (pr, pk) = (base.pos(r), base.pos(k));
    let perturb = |m: &mut BvmMesh, eps: f64| {
        // r at distance eps from k, off the plane by eps too.
        let l = norm(sub(pk, pr));
        move_to(
            m,
            r,
            std::array::from_fn(|i| pk[i] + eps * (pr[i] - pk[i]) / l + eps * n[i]),
        );
    };
    collapses_continuously(&base, &perturb);
}

/// The longest edge with two facets in its polygon, over that polygon's mean edge.
fn longest_interior_edge(m: &BvmMesh) -> f64 {
    let mut best: f64 = 0.0;
    for p in 0..m.polygons.len() {
        let mut count: HashMap<(usize, usize), usize> = HashMap::new();
        for f in m.facets.iter().filter(|f| f.poly == p) {
            for k in 0..3 {
                let (a, b) = (f.v[k], f.v[(k + 1) % 3]);
                *count.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let l = |&(a, b): &(usize, usize)| norm(sub(m.pos(a), m.pos(b)));
        let mean = count.keys().map(l).sum::<f64>() / count.len() as f64;
        for (e, c) in &count {
            if *c == 2 {
                best = best.max(l(e) / mean);
            }
        }
    }
    best
}

#[test]
fn a_split_is_exact_and_triggered_only_on_long_edges() {
    let base = clean_level2();
    // The limit just below the mesh's longest interior edge (relative to its polygon's mean),
    // so that some edge is due.
    let longest = longest_interior_edge(&base);
    println!("longest interior edge: {longest:.3} of its polygon's mean");
    let opts = RemeshOptions {
        split_ratio: 0.95 * longest,
        ..Default::default()
    };
    opts.check().unwrap();
    let mut idle = base.clone();
    let none = RemeshOptions {
        split_ratio: 1.01 * longest,
        ..opts.clone()
    };
    assert_eq!(remesh(&mut idle, &none).unwrap().changes(), 0);
    let mut m = base.clone();
    let (a0, e0) = (surface_area(&m), energy(&m, &m.x));
    let r = remesh(&mut m, &opts).unwrap();
    println!(
        "{r:?}; {} -> {} vertices",
        base.n_vertices(),
        m.n_vertices()
    );
    assert!(r.splits > 0 && r.collapses == 0, "{r:?}");
    assert_eq!(m.n_vertices(), base.n_vertices() + r.splits);
    check_against(&base, &m);
    // The midpoint lies on the edge: area, energy (no bending) and volumes unchanged. Flips made
    // after the splits are of the new, coplanar halves.
    let da = (surface_area(&m) - a0).abs() / a0;
    assert!(da < 1e-10, "area {da:.1e}");
    assert!((energy(&m, &m.x) - e0).abs() < 1e-10 * e0);
    assert!(dv(&base, &m) < 1e-13);
    // Every interior edge left is within the limit, or its split was refused by the hysteresis.
    let again = remesh(&mut m.clone(), &opts).unwrap();
    assert_eq!(again.changes(), 0, "a second call changed {again:?}");
}

#[test]
fn a_healthy_mesh_triggers_nothing() {
    // The refined unit cube: right isosceles triangles (q = 0.87), Delaunay, uniform edges.
    let mut cube2 = cube(1.0);
    cube2.refine();
    cube2.refine();
    let before = cube2.clone();
    let r = remesh(&mut cube2, &RemeshOptions::default()).unwrap();
    assert_eq!(r.changes(), 0, "{r:?}");
    assert_eq!(cube2, before, "an idle call changed the mesh");
    // The CK level-2 mesh: splits and collapses have nothing to do, and once flipped it is left
    // as it is (a second call does nothing: no flip is undone).
    let mut m = level2();
    let r = remesh(&mut m, &RemeshOptions::default()).unwrap();
    assert_eq!((r.collapses, r.splits), (0, 0), "{r:?}");
    let again = m.clone();
    let r2 = remesh(&mut m, &RemeshOptions::default()).unwrap();
    assert_eq!(r2.changes(), 0, "{r2:?}");
    assert_eq!(m, again);
    assert!(min_quality(&m) >= r.min_quality_before);
    // Level 0 is never remeshed (each polygon's one free point is its fan centre).
    let mut l0 = relaxed_ck(2, 0, 0.9);
    let before = l0.clone();
    assert_eq!(
        remesh(&mut l0, &RemeshOptions::default())
            .unwrap()
            .changes(),
        0
    );
    assert_eq!(l0, before);
}

#[test]
fn bad_options_are_refused_by_name() {
    let mut m = level2();
    for (opts, name) in [
        (
            RemeshOptions {
                split_ratio: 0.5,
                ..Default::default()
            },
            "split_ratio",
        ),
        (
            RemeshOptions {
                collapse_ratio: f64::NAN,
                ..Default::default()
            },
            "collapse_ratio",
        ),
        (
            RemeshOptions {
                collapse_ratio: 0.9,
                ..Default::default()
            },
            "split_ratio",
        ),
    ] {
        let e = remesh(&mut m, &opts).unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
}

/// The pipeline with `remesh`: the (2,0) shell at Γ = 0.9 to level 1, regularised from level 1
/// (the remeshing between its rounds) and plain (the remeshing when a minimisation stops). Each
/// level >= 1 reports its counts, level 0 none; the result keeps the remeshed mesh, so rebuilding
/// it gives the final mesh; the key differs from the same spec without remeshing, whose levels
/// report nothing.
#[test]
fn the_pipeline_remeshes_and_reports_per_level() {
    use bubbly::pipeline::{Tangential, rebuild, run};
    for tangential in [Tangential::AverageAll, Tangential::Average] {
        let mut spec = crate::common::converging_spec(2, 0.9, 1);
        spec.tangential = tangential;
        let plain = spec.clone();
        spec.remesh = true;
        assert_ne!(spec.key(), plain.key());
        let res = run(&spec).unwrap();
        let l = &res.levels;
        println!("{tangential:?}: {:?}; {}", l[1].remesh, res.message);
        assert!(l[0].remesh.is_none());
        let r = l[1].remesh.expect("level 1 counts");
        if r.changes() > 0 {
            let (_, m) = rebuild(&res).unwrap();
            assert_eq!(m.x, res.bvm.x);
            check_valid(&m);
            assert!(max_volume_error(&m, &m.x) <= 1e-10);
        }
        // The scheme of the runs (the plain level is only checked to run and report).
        if tangential == Tangential::AverageAll {
            assert!(res.converged, "{tangential:?}: {}", res.message);
        }
        let json = serde_json::to_string(&res.levels[0]).unwrap();
        assert!(!json.contains("remesh"), "{json}");
    }
}

/// A pinch ([`bubbly::bvm::remesh::pinched_faces`]): a lateral face of the (2,0) level-0 shell
/// whose fan centre was merged into a corner (as a contraction leaves a face) is a fan of
/// boundary points only; with one corner moved onto the opposite edge of its triangle it is
/// reported (the face, its cells, quality 0 to rounding), before that it is not, and a fan with
/// its centre is never reported however thin.
#[test]
fn a_face_pinched_along_its_boundary_is_found_and_a_healthy_one_not() {
    use bubbly::bvm::collapse::contract;
    use bubbly::bvm::mesh::FaceKind;
    use bubbly::bvm::remesh::{PINCH_QUALITY, pinched_faces};
    let mut m = relaxed_ck(2, 0, 0.9);
    assert!(pinched_faces(&m, &m.x).is_empty());
    let pi = m
        .polygons
        .iter()
        .position(|p| p.kind == FaceKind::Lateral)
        .unwrap();
    let centre = (0..m.n_vertices())
        .find(|&v| m.interior_of[v] == Some(pi))
        .unwrap();
    let corner = m.polygons[pi].corners[0];
    let cells = m.polygons[pi].cells;
    contract(&mut m, &[vec![corner, centre]]).unwrap();
    let pi = m.polygons.iter().position(|p| p.cells == cells).unwrap();
    assert!((0..m.n_vertices()).all(|v| m.interior_of[v] != Some(pi)));
    assert!(
        pinched_faces(&m, &m.x).is_empty(),
        "a healthy fan of corners"
    );
    // The fan's first triangle (apex a, then b, c): c onto the segment a–b.
    let f = m.facets.iter().find(|f| f.poly == pi).unwrap().v;
    let (a, b, c) = (m.pos(f[0]), m.pos(f[1]), m.pos(f[2]));
    let onto = [0.0, 1.0, 2.0].map(|k: f64| 0.6 * a[k as usize] + 0.4 * b[k as usize]);
    let mut x = m.x.clone();
    x[3 * f[2]..3 * f[2] + 3].copy_from_slice(&onto);
    let found = pinched_faces(&m, &x);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].cells, cells);
    assert_eq!(found[0].kind, FaceKind::Lateral);
    assert!(found[0].quality < 1e-12, "{found:?}");
    // Halfway back it is a thin triangle, not a pinch.
    let half = [0, 1, 2].map(|k| 0.5 * (onto[k] + c[k]));
    x[3 * f[2]..3 * f[2] + 3].copy_from_slice(&half);
    assert!(
        pinched_faces(&m, &x).is_empty(),
        "quality {} is above {PINCH_QUALITY}",
        bubbly::bvm::remesh::quality(a, b, half)
    );
}
