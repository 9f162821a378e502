//! Readers: a VM shell exported (`.fe` pinned and unpinned, `.vtp`) and read back has the same
//! energy and cell volumes (1e-12), per-cell tensions included; a hand-made OrganoidChaste-style
//! datafile loads; malformed files give an error naming the file and the line, never a panic.

use bubbly::shell::build::SplitMix64;
use bubbly::shell::energy::{energy, volumes};
use bubbly::shell::io::read::{
    Interface, parse_cell_tensions, parse_monolayer, parse_vtp, read_monolayer,
};
use bubbly::shell::io::{fe_string, read_fe, read_json, read_vtp, vtp_string};
use bubbly::shell::{Shell, caspar_klug, random_shell};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// A shell off its symmetric state with per-cell tensions, so that every term and cell differs.
fn varied(mut s: Shell, seed: u64) -> Shell {
    let mut rng = SplitMix64::new(seed);
    for v in s.x.iter_mut() {
        *v += 0.02 * (2.0 * rng.uniform() - 1.0);
    }
    for c in 0..s.n_cells() {
        s.set_cell_tensions(c, 0.5 + rng.uniform(), 0.5 + rng.uniform())
            .unwrap();
    }
    s
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

fn assert_same(a: &Shell, b: &Shell, what: &str) {
    assert_eq!(a.n_cells(), b.n_cells(), "{what}");
    assert_eq!(
        a.neighbours(),
        b.neighbours(),
        "{what}: neighbour numbers per cell"
    );
    let (ea, eb) = (energy(a, &a.x), energy(b, &b.x));
    println!(
        "{what}: energy {ea:.15} -> {eb:.15} (rel {:.1e})",
        rel(eb, ea)
    );
    assert!(rel(eb, ea) <= 1e-12, "{what}: energy {ea} vs {eb}");
    let dv = volumes(a)
        .iter()
        .zip(volumes(b))
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    println!("{what}: max cell volume difference {dv:.1e}");
    assert!(dv <= 1e-12, "{what}: volumes differ by {dv}");
}

#[test]
fn fe_round_trip_keeps_energy_volumes_and_tensions() {
    let dir = tempfile::tempdir().unwrap();
    for (name, shell) in [
        ("ck 2,0", varied(caspar_klug(2, 0, 0.9, 0.9).unwrap(), 1)),
        ("ck 2,1", varied(caspar_klug(2, 1, 0.9, 0.9).unwrap(), 2)),
        (
            "random 40",
            varied(random_shell(40, 3, 1.0, 1.0).unwrap(), 3),
        ),
    ] {
        for pinned in [true, false] {
            let path = dir.path().join("s.fe");
            std::fs::write(&path, fe_string(&shell, pinned)).unwrap();
            let back = read_fe(&path).unwrap();
            assert_same(&shell, &back, &format!("{name} .fe pinned={pinned}"));
            assert_eq!(
                back.gamma_a, shell.gamma_a,
                "{name}: apical tensions per cell"
            );
            assert_eq!(
                back.gamma_b, shell.gamma_b,
                "{name}: basal tensions per cell"
            );
            assert_eq!(back.gamma_l, shell.gamma_l);
            let mono = read_monolayer(&path).unwrap();
            assert!(
                mono.flat && mono.level == Some(0) && mono.scale == 1.0,
                "{name}"
            );
        }
    }
}

#[test]
fn vtp_round_trip_keeps_energy_and_volumes() {
    let dir = tempfile::tempdir().unwrap();
    let shell = varied(caspar_klug(3, 0, 0.9, 0.9).unwrap(), 4);
    let path = dir.path().join("s.vtp");
    std::fs::write(&path, vtp_string(&shell)).unwrap();
    let mut back = read_vtp(&path).unwrap();
    assert_eq!(back.x, shell.x, "positions bit for bit");
    // A .vtp holds no tensions: give the imported shell the original's.
    back.gamma_a = shell.gamma_a.clone();
    back.gamma_b = shell.gamma_b.clone();
    assert_same(&shell, &back, ".vtp");
}

#[test]
fn organoidchaste_style_datafile_loads() {
    let path = data("dodecahedron_organoidchaste.fe");
    let mono = read_monolayer(&path).unwrap();
    assert_eq!(mono.n_cells(), 12);
    assert_eq!(mono.n_corners, 20);
    // Polygonal faces become fans around their corners' mean: a VM configuration at level 0.
    assert!(mono.flat && mono.level == Some(0));
    // The lumen body states no volume: dropped; the cells' stated volume 0.718572 is scaled to 1.
    assert_eq!(mono.lumen_volume, None);
    assert!((mono.scale - 0.718572f64.powf(-1.0 / 3.0)).abs() < 1e-12);
    assert_eq!(
        mono.polygons
            .iter()
            .filter(|p| p.kind == Interface::Lateral)
            .count(),
        30
    );
    let shell = read_fe(&path).unwrap();
    assert!(shell.neighbours().iter().all(|&n| n == 5));
    assert!(shell.gamma_a.iter().all(|&g| g == 0.8));
    assert!(shell.gamma_b.iter().all(|&g| g == 1.2));
    assert_eq!(shell.gamma_l, 1.0);
    // Apical is the inner side: the apical corners lie inside the basal ones.
    let r = |v: usize| shell.pos(v).iter().map(|c| c * c).sum::<f64>().sqrt();
    assert!((0..20).all(|j| r(shell.apical(j)) < r(shell.basal(j))));
    // Stated volumes were given to 6 digits: after scaling the cells are at volume 1 to that.
    for v in volumes(&shell) {
        assert!((v - 1.0).abs() < 1e-5, "volume {v}");
    }
}

/// Malformed datafiles: each error names the file and the line at fault.
#[test]
fn malformed_fe_files_name_the_file_and_line() {
    let good = std::fs::read_to_string(data("dodecahedron_organoidchaste.fe")).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let find = |prefix: &str| lines.iter().position(|l| l.starts_with(prefix)).unwrap();
    let (v1, e1, f1) = (find("vertices") + 1, find("edges") + 1, find("faces") + 1);
    let b1 = find("bodies") + 1;
    let replace = |at: usize, with: &str| {
        let mut l = lines.clone();
        l[at] = with;
        (l.join("\n"), at + 1)
    };
    let cases: Vec<(&str, (String, usize), &str)> = vec![
        (
            "coordinate not a number",
            replace(v1, "1\t0.1\tabc\t0.3"),
            "not a number",
        ),
        ("missing coordinate", replace(v1, "1\t0.1\t0.2"), "missing"),
        (
            "edge to an unknown vertex",
            replace(e1, "1\t1\t999"),
            "vertex 999",
        ),
        (
            "face with an unknown edge",
            replace(f1, "1\t1\t2\t3\t4\t999\ttension\t0.8"),
            "edge 999",
        ),
        (
            "face whose edges do not close",
            replace(f1, "1\t1\t2\t3\t5\t4\ttension\t0.8"),
            "closed loop",
        ),
        (
            "bad tension",
            replace(f1, "1\t1\t2\t3\t4\t5\ttension\tx"),
            "not a number",
        ),
        (
            "body with an unknown face",
            replace(b1, "1\t1\t2\t999\tvolume\t1"),
            "face 999",
        ),
        (
            "negative volume",
            replace(b1 + 1, "2\t3\t4\tvolume\t-1"),
            "volume",
        ),
        (
            "line without a number",
            replace(v1 + 2, "x 1 2 3"),
            "element number",
        ),
    ];
    let path = Path::new("/some/where/broken.fe");
    for (name, (text, line), needle) in cases {
        let e = parse_monolayer(path, &text).expect_err(name);
        let msg = e.to_string();
        println!("{name}: {msg}");
        assert!(msg.starts_with("/some/where/broken.fe:"), "{name}: {msg}");
        assert_eq!(e.line, Some(line), "{name}: {msg}");
        assert!(msg.contains(needle), "{name}: {msg}");
    }
    // Whole-file problems name the file.
    for (name, text) in [
        ("empty", String::new()),
        ("no bodies", lines[..find("bodies")].join("\n")),
        ("a string model", format!("STRING\n{good}")),
        ("a body missing (surface not closed)", {
            let mut l = lines.clone();
            l.remove(b1);
            l.join("\n")
        }),
        ("truncated", good[..good.len() / 2].to_string()),
    ] {
        let e = parse_monolayer(path, &text).expect_err(name);
        println!("{name}: {e}");
        assert!(
            e.to_string().starts_with("/some/where/broken.fe"),
            "{name}: {e}"
        );
    }
    let missing = read_fe(Path::new("/no/such/file.fe")).unwrap_err();
    assert!(
        missing.to_string().contains("/no/such/file.fe"),
        "{missing}"
    );
}

#[test]
fn malformed_vtp_and_json_are_refused_with_the_reason() {
    let shell = caspar_klug(2, 0, 0.9, 0.9).unwrap();
    let path = Path::new("bad.vtp");
    let good = vtp_string(&shell);
    let e = parse_vtp(path, &good.replace("face_type", "kind")).unwrap_err();
    assert!(e.to_string().contains("face_type"), "{e}");
    let line = good
        .lines()
        .position(|l| l.contains("connectivity"))
        .unwrap()
        + 2;
    let mut l: Vec<&str> = good.lines().collect();
    l[line - 1] = "          0 1 x";
    let e = parse_vtp(path, &l.join("\n")).unwrap_err();
    assert_eq!(e.line, Some(line), "{e}");
    // A BVM .vtp is triangles: refused as a VM shell, and the message says what reads it.
    let mesh = bubbly::bvm::BvmMesh::from_shell(&shell).unwrap();
    let e = parse_vtp(path, &bubbly::bvm::io::vtp_string(&mesh)).unwrap_err();
    assert!(e.to_string().contains("--from-vtp"), "{e}");
    // A run summary carries no topology.
    let dir = tempfile::tempdir().unwrap();
    let j = dir.path().join("summary.json");
    std::fs::write(&j, r#"{"shell": "ck 2,0", "n_cells": 42, "energy": 1.0}"#).unwrap();
    let e = read_json(&j).unwrap_err();
    assert!(e.to_string().contains("no cell topology"), "{e}");
    std::fs::write(&j, "{\"a\": 1,\n\"b\": }").unwrap();
    assert_eq!(read_json(&j).unwrap_err().line, Some(2));
}

#[test]
fn cell_tension_csv() {
    let p = Path::new("t.csv");
    let rows = parse_cell_tensions(
        p,
        "cell,gamma_a,gamma_b\n0,0.5,0.6\n# comment\n 7 , 1.2, 0\n",
    )
    .unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(
        (rows[1].cell, rows[1].gamma_a, rows[1].gamma_b, rows[1].line),
        (7, 1.2, 0.0, 4)
    );
    for (text, line, needle) in [
        ("cell,gamma_a,gamma_b\n0,0.5\n", 2, "3 columns"),
        ("0,0.5,0.6\n1,abc,0.6\n", 2, "gamma_a"),
        ("0,0.5,0.6\n-1,0.5,0.6\n", 2, "cell id"),
        ("0,0.5,0.6\n1,0.5,-2\n", 2, "gamma_b"),
        ("0,0.5,0.6\n1,0.5,inf\n", 2, "gamma_b"),
        ("0,0.5,0.6\n0,0.5,0.6\n", 2, "twice"),
    ] {
        let e = parse_cell_tensions(p, text).unwrap_err();
        assert_eq!(e.line, Some(line), "{e}");
        assert!(
            e.to_string().starts_with("t.csv:") && e.to_string().contains(needle),
            "{e}"
        );
    }
    assert!(parse_cell_tensions(p, "cell,gamma_a,gamma_b\n").is_err());
}
