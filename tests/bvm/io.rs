//! Readers: a BVM mesh written as a Surface Evolver datafile (any level, with a lumen, curved) and
//! read back has the same energy and body volumes (1e-12) and the same structure (level,
//! polygons, junctions); a JSON that stores a mesh gives it back; a malformed file names its line.

use bubbly::bvm::BvmMesh;
use bubbly::bvm::energy::{Evaluator, volumes};
use bubbly::bvm::io::{fe_string, read_fe, read_json};
use bubbly::shell::caspar_klug;

use crate::common as bvm_common;

fn check_round_trip(m: &BvmMesh, what: &str) -> BvmMesh {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.fe");
    std::fs::write(&path, fe_string(m)).unwrap();
    let imp = read_fe(&path).unwrap();
    let mut back = imp.mesh;
    assert!(
        !imp.flat,
        "{what}: a perturbed mesh is not a VM configuration"
    );
    assert_eq!(imp.scale, 1.0);
    // The datafile's bending and line-tension quantities are not read: a run sets its own.
    back.set_kappa(m.kappa).unwrap();
    back.set_line_tension(m.line_tension).unwrap();
    assert_eq!(back.level, m.level, "{what}: level");
    assert_eq!(back.n_corners, m.n_corners, "{what}: corners");
    assert_eq!(back.facets.len(), m.facets.len());
    assert_eq!(back.polygons.len(), m.polygons.len());
    assert_eq!(back.bodies.len(), m.bodies.len());
    assert_eq!(
        back.junctions.len(),
        m.junctions.len(),
        "{what}: junction edges"
    );
    assert_eq!(
        back.interior_of.iter().filter(|p| p.is_some()).count(),
        m.interior_of.iter().filter(|p| p.is_some()).count(),
        "{what}: interior points"
    );
    assert_eq!(back.neighbours(), m.neighbours());
    for (a, b) in back.bodies.iter().zip(&m.bodies) {
        assert_eq!(a.kind, b.kind);
        assert!(
            (a.target - b.target).abs() <= 1e-12 * b.target,
            "{what}: targets"
        );
    }
    let e0 = Evaluator::new(m).energy(m, &m.x, None);
    let e1 = Evaluator::new(&back).energy(&back, &back.x, None);
    let rel = (e1.total() - e0.total()).abs() / e0.total();
    println!(
        "{what}: energy {:.15} -> {:.15} (rel {rel:.1e}), bending {:.3e} -> {:.3e}",
        e0.total(),
        e1.total(),
        e0.bending,
        e1.bending
    );
    assert!(rel <= 1e-12, "{what}: {e0:?} vs {e1:?}");
    let (v0, v1) = (volumes(m, &m.x), volumes(&back, &back.x));
    let dv = v0
        .iter()
        .zip(&v1)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    println!("{what}: max body volume difference {dv:.1e}");
    assert!(dv <= 1e-12, "{what}: volumes differ by {dv}");
    // The corners' VM shell has the mesh's corner positions.
    assert_eq!(imp.shell.x[..], back.x[..6 * back.n_corners]);
    back
}

#[test]
fn fe_round_trip_keeps_energy_and_volumes() {
    for refine in [0, 1, 2] {
        let m = bvm_common::perturbed_1_1(0.7, 0.3, true, refine, 5);
        check_round_trip(
            &m,
            &format!("(1,1) lumen, bending, line tension, level {refine}"),
        );
    }
    // No lumen: apical and basal faces told apart by their orientation.
    let shell = caspar_klug(2, 0, 0.9, 0.9).unwrap();
    let mut m = BvmMesh::from_shell(&shell).unwrap();
    m.set_cell_tensions(3, 0.4, 1.3).unwrap();
    m.refine();
    let mut rng = bubbly::shell::build::SplitMix64::new(9);
    for v in m.x.iter_mut() {
        *v += 0.02 * (rng.uniform() - 0.5);
    }
    let back = check_round_trip(&m, "(2,0) level 1, no lumen");
    let t = |mesh: &BvmMesh| -> Vec<f64> { mesh.polygons.iter().map(|p| p.tension).collect() };
    assert_eq!(t(&back), t(&m), "per-polygon tensions");
}

#[test]
fn a_vm_level0_file_is_flat() {
    let shell = caspar_klug(2, 0, 0.9, 0.9).unwrap();
    let m = BvmMesh::from_shell(&shell).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.fe");
    std::fs::write(&path, fe_string(&m)).unwrap();
    assert!(read_fe(&path).unwrap().flat);
}

#[test]
fn json_mesh_round_trip() {
    let m = bvm_common::perturbed_1_1(0.0, 0.0, true, 1, 3);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.json");
    std::fs::write(&path, serde_json::to_string(&m).unwrap()).unwrap();
    assert_eq!(read_json(&path).unwrap(), Some(m.clone()));
    std::fs::write(
        &path,
        format!("{{\"mesh\": {}}}", serde_json::to_string(&m).unwrap()),
    )
    .unwrap();
    assert_eq!(read_json(&path).unwrap(), Some(m));
    std::fs::write(&path, "{\"shell_cells\": []}").unwrap();
    assert_eq!(read_json(&path).unwrap(), None);
    std::fs::write(&path, "{\"mesh\": {\"x\": 3}}").unwrap();
    let e = read_json(&path).unwrap_err();
    assert!(e.to_string().contains("m.json"), "{e}");
}

#[test]
fn malformed_bvm_fe_names_the_line() {
    let m = bvm_common::perturbed_1_1(0.0, 0.0, false, 1, 3);
    let text = fe_string(&m);
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    // A face whose tension differs from the rest of its interface.
    let f = lines.iter().position(|l| l == "faces").unwrap() + 2;
    lines[f] = lines[f].replace("tension", "tension 0.123 density");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.fe");
    std::fs::write(&path, lines.join("\n")).unwrap();
    let e = read_fe(&path).unwrap_err();
    println!("{e}");
    assert_eq!(e.line, Some(f + 1), "{e}");
    assert!(e.to_string().contains("same interface"), "{e}");
}
