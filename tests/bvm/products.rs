//! The figures' BVM runs (`bubbly::pipeline`): a tiny run's measurements are finite and
//! consistent, its cache file round-trips, a cached run is not run again, and a rebuilt mesh has
//! the stored geometry.

use bubbly::pipeline::{
    RunSpec, ShellSpec, cache_path, load_cached, quantile, rebuild, run, run_cached, store,
};

fn tiny() -> RunSpec {
    let mut s = RunSpec::new(ShellSpec::CasparKlug { t1: 1, t2: 1 }, 0.9, 0);
    s.max_iter = 300;
    s.max_seconds = None; // iteration limits only
    s
}

#[test]
fn tiny_run_measures_finite_numbers() {
    let r = run(&tiny()).unwrap();
    assert_eq!(r.n_cells, 32);
    let vm = r.vm_side().unwrap();
    for side in [vm, &r.bvm] {
        assert_eq!(side.cells.len(), 32);
        assert!(side.energy.is_finite() && side.energy > 0.0);
        assert!(side.asphericity.is_finite() && side.asphericity >= 0.0);
        for c in &side.cells {
            assert!(c.half_angle_deg.is_finite());
            assert!(c.apical_area > 0.0 && c.basal_area > 0.0);
            assert!(c.height > 0.0 && c.radius > 0.0);
        }
        let classes = side.classes();
        assert_eq!(classes.iter().map(|c| c.count).sum::<usize>(), 32);
        let p = side.class(5).unwrap();
        assert_eq!(p.count, 12);
        assert!(p.half_angle_deg_q05 <= p.half_angle_deg_mean + 1e-12);
        assert!(p.half_angle_deg_mean <= p.half_angle_deg_q95 + 1e-12);
    }
    // The BVM relaxes from the VM minimum: its energy cannot be above the VM's.
    assert!(
        r.bvm.energy <= vm.energy + 1e-9,
        "{} > {}",
        r.bvm.energy,
        vm.energy
    );
    assert_eq!(r.levels.len(), 1);
    assert!(!r.message.is_empty());
}

#[test]
fn pentagon_tension_and_refinement_are_applied() {
    let mut s = tiny();
    s.level = 1;
    s.defect_gamma = Some(0.5);
    s.max_iter = 200;
    let r = run(&s).unwrap();
    assert_eq!(r.levels.len(), 2);
    assert!(r.levels[1].n_facets == 4 * r.levels[0].n_facets);
    let (_, mesh) = rebuild(&r).unwrap();
    assert_eq!(mesh.level, 1);
    assert_eq!(mesh.x, r.bvm.x);
    let nb = mesh.neighbours();
    let pent_tension: Vec<f64> = mesh
        .polygons
        .iter()
        .filter(|p| p.kind != bubbly::bvm::mesh::FaceKind::Lateral)
        .filter(|p| nb[p.cells[0].unwrap()] == 5)
        .map(|p| p.tension)
        .collect();
    assert!(!pent_tension.is_empty() && pent_tension.iter().all(|&t| t == 0.5));
}

#[test]
fn cache_round_trip_and_resume() {
    let dir = tempfile::tempdir().unwrap();
    let spec = tiny();
    assert!(load_cached(&spec, dir.path()).is_none());
    let (r1, cached1) = run_cached(&spec, dir.path()).unwrap();
    assert!(!cached1);
    assert!(cache_path(&spec, dir.path()).exists());
    let back = load_cached(&spec, dir.path()).unwrap();
    assert_eq!(back, r1);
    // A finished run is not run again: plant a marked result and get it back unchanged.
    let mut marked = r1.clone();
    marked.message = "marker: from the cache".into();
    store(&marked, dir.path()).unwrap();
    let (r2, cached2) = run_cached(&spec, dir.path()).unwrap();
    assert!(cached2);
    assert_eq!(r2.message, "marker: from the cache");
    // A different spec has a different file.
    let mut other = spec.clone();
    other.gamma_a = 0.8;
    assert_ne!(
        cache_path(&other, dir.path()),
        cache_path(&spec, dir.path())
    );
    assert!(load_cached(&other, dir.path()).is_none());
    // No temporary files are left behind.
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(name.ends_with(".json"), "stray file {name}");
    }
}

#[test]
fn bad_specs_are_refused() {
    let mut s = tiny();
    s.gamma_a = -1.0;
    assert!(run(&s).unwrap_err().to_string().contains("gamma_a"));
    let mut s = tiny();
    s.lumen_ratio = Some(f64::NAN);
    assert!(run(&s).unwrap_err().to_string().contains("lumen_ratio"));
    let mut s = tiny();
    s.level = 9;
    assert!(run(&s).is_err());
    // The minimiser is typed: an unknown one does not even parse.
    let text = serde_json::to_string(&tiny()).unwrap();
    assert!(text.contains(r#""method":"NewtonOrLbfgs""#), "{text}");
    let bad = text.replace(r#""method":"NewtonOrLbfgs""#, r#""method":"simplex""#);
    let err = serde_json::from_str::<RunSpec>(&bad)
        .unwrap_err()
        .to_string();
    assert!(err.contains("simplex"), "{err}");
    assert_eq!(serde_json::from_str::<RunSpec>(&text).unwrap(), tiny());
}

#[test]
fn quantiles_interpolate() {
    let v = [0.0, 1.0, 2.0, 3.0, 4.0];
    assert_eq!(quantile(&v, 0.0), 0.0);
    assert_eq!(quantile(&v, 1.0), 4.0);
    assert!((quantile(&v, 0.05) - 0.2).abs() < 1e-12);
    assert!((quantile(&v, 0.5) - 2.0).abs() < 1e-12);
}

/// Count occurrences of `pat` in `s`.
fn count(s: &str, pat: &str) -> usize {
    s.matches(pat).count()
}

/// The numbers inside the `<DataArray ... Name="name" ...>` element.
fn data_array(s: &str, name: &str) -> Vec<i64> {
    let tag = format!("Name=\"{name}\"");
    let start = s.find(&tag).unwrap_or_else(|| panic!("no array {name}"));
    let body_start = start + s[start..].find('>').unwrap() + 1;
    let body_end = body_start + s[body_start..].find("</DataArray>").unwrap();
    s[body_start..body_end]
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect()
}

fn check_vtp(s: &str, n_points: usize, n_polys: usize, n_cells: usize) {
    assert!(s.starts_with("<?xml"));
    assert!(s.trim_end().ends_with("</VTKFile>"));
    // Balanced elements.
    for el in [
        "VTKFile", "PolyData", "Piece", "Points", "Polys", "CellData",
    ] {
        assert_eq!(count(s, &format!("<{el}")), 1, "{el}");
        assert_eq!(count(s, &format!("</{el}>")), 1, "{el}");
    }
    assert_eq!(count(s, "<DataArray"), count(s, "</DataArray>"));
    assert!(s.contains(&format!("NumberOfPoints=\"{n_points}\"")));
    assert!(s.contains(&format!("NumberOfPolys=\"{n_polys}\"")));
    let offsets = data_array(s, "offsets");
    let conn = data_array(s, "connectivity");
    assert_eq!(offsets.len(), n_polys);
    assert_eq!(*offsets.last().unwrap() as usize, conn.len());
    assert!(conn.iter().all(|&v| v >= 0 && (v as usize) < n_points));
    for name in ["cell_id", "neighbours", "face_type"] {
        assert_eq!(data_array(s, name).len(), n_polys, "{name}");
    }
    let ids = data_array(s, "cell_id");
    assert!(ids.iter().all(|&c| c >= 0 && (c as usize) < n_cells));
    let nb = data_array(s, "neighbours");
    assert!(nb.iter().all(|&n| (3..=12).contains(&n)));
}

#[test]
fn vtp_files_have_the_right_counts() {
    let r = run(&tiny()).unwrap();
    let (shell, mesh) = rebuild(&r).unwrap();
    let s = bubbly::shell::io::vtp_string(&shell);
    let n_polys = 2 * shell.n_cells() + shell.laterals.len();
    check_vtp(&s, shell.n_vertices(), n_polys, shell.n_cells());
    // Pentagons: 12 cells, each with an apical and a basal polygon and its laterals' share.
    let nb = data_array(&s, "neighbours");
    let ft = data_array(&s, "face_type");
    let basal_pent = nb
        .iter()
        .zip(&ft)
        .filter(|(n, t)| **n == 5 && **t == 1)
        .count();
    assert_eq!(basal_pent, 12);
    let b = bubbly::bvm::io::vtp_string(&mesh);
    check_vtp(&b, mesh.n_vertices(), mesh.facets.len(), mesh.n_cells());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("shell.vtp");
    bubbly::bvm::io::write_vtp(path.to_str().unwrap(), &mesh).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), b);
}

/// Cache keys and file hashes are pinned: a change of the hash or of the spec's JSON would orphan
/// every cached run (values from the tree before the hash became one function, `bubbly::hash`;
/// re-pinned when `PRODUCTS_VERSION` went to 6, which changes every key on purpose).
#[test]
fn cache_keys_are_pinned() {
    let random = RunSpec::new(ShellSpec::Random { n: 100, seed: 7 }, 1.1, 2);
    let file = RunSpec::new(
        ShellSpec::File {
            path: "shell.fe".into(),
            format: bubbly::pipeline::FileFormat::Fe,
            hash: "0123456789abcdef".into(),
        },
        0.8,
        1,
    );
    // tiny() as it was when the keys were pinned.
    let mut small = RunSpec::new(ShellSpec::CasparKlug { t1: 1, t2: 1 }, 0.9, 0);
    small.max_iter = 300;
    small.max_seconds = Some(20.0);
    let keys: Vec<String> = [small, random, file].iter().map(RunSpec::key).collect();
    let hash = bubbly::pipeline::content_hash(b"bubbly cell complex\n");
    assert_eq!(
        keys,
        ["50b412791bee49c3", "a7fc674065972c98", "f709db132088fd8f"]
    );
    assert_eq!(hash, "01eb596e67296959");
}
