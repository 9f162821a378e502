//! `bubbly shell --cell-attributes FILE.csv`: per-cell Γ_a, Γ_b, κ_if and flatness give the runs
//! the class flags and `--cell-tensions` give (the same energy, bit for bit: the same mesh), the
//! file overrides the class flags for the cells it lists, an empty field keeps the run's default,
//! and a bad file is refused (exit 2) naming the flag, the file, the line and the column.

use super::import_cli::{bubbly, refused, result, s};
use bubbly::pipeline::{self, CellAttributes, RunSpec, ShellSpec};
use std::path::{Path, PathBuf};

/// The (2,0) shell's hexagons and pentagons, by cell index (a Caspar–Klug shell keeps its cells'
/// order through the VM start and into the BVM).
fn classes() -> (Vec<usize>, Vec<usize>) {
    let shell = bubbly::shell::caspar_klug(2, 0, 0.9, 0.9).unwrap();
    let n = |k: usize| -> Vec<usize> {
        (0..shell.n_cells())
            .filter(|&c| shell.cells[c].len() == k)
            .collect()
    };
    let (hex, pent) = (n(6), n(5));
    assert_eq!((hex.len(), pent.len()), (30, 12));
    (hex, pent)
}

/// A CSV with `header` and one row `cell,value` per listed cell.
fn csv(dir: &Path, name: &str, header: &str, cells: &[usize], value: &str) -> PathBuf {
    let path = dir.join(name);
    let rows: String = cells.iter().map(|c| format!("{c},{value}\n")).collect();
    std::fs::write(&path, format!("{header}\n{rows}")).unwrap();
    path
}

/// The converged energy of a level-0 BVM run of the (2,0) shell with these flags. Level 0's fan
/// centres are averaged (`--tangential every-level`, bending's default): one curved hexagon among
/// flat ones with free fan centres (`average-all`) stalls under Newton at |p| = 0.195 (measured
/// 2026-12-23, docs/shells.md), and what is compared here is the attributes, not that scheme.
fn bvm0(extra: &[&str]) -> f64 {
    let args = [
        &[
            "--model",
            "bvm",
            "--ck",
            "2,0",
            "--refine",
            "0",
            "--tangential",
            "every-level",
            "--json",
            "-q",
        ][..],
        extra,
    ]
    .concat();
    let r = result(&bubbly(&args));
    assert_eq!(r["converged"], true, "{args:?}");
    r["energy"].as_f64().unwrap()
}

fn list(cells: &[usize]) -> String {
    cells
        .iter()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn flat_cells_from_the_file_equal_the_flat_flag() {
    let dir = tempfile::tempdir().unwrap();
    let (hex, _) = classes();
    let file = csv(dir.path(), "flat.csv", "cell,flat", &hex, "true");
    let by_flag = bvm0(&["--flat", "hexagons"]);
    let by_file = bvm0(&["--cell-attributes", s(&file)]);
    println!("--flat hexagons {by_flag:.15}, file {by_file:.15}");
    assert_eq!(by_flag, by_file);
    assert_ne!(by_flag, bvm0(&[]), "flat hexagons changed nothing");
    // The file overrides the class flag: one hexagon curved again is --flat with the others.
    let one = csv(dir.path(), "one.csv", "cell,flat", &hex[..1], "0");
    let over = bvm0(&["--flat", "hexagons", "--cell-attributes", s(&one)]);
    assert_eq!(over, bvm0(&["--flat", &list(&hex[1..])]));
    assert_ne!(over, by_flag);
}

#[test]
fn kappa_from_the_file_equals_the_bending_cells_flag() {
    // κ_if = 0.01 at level 0 converges in a few Newton steps (a larger κ_if there takes 10⁴).
    let dir = tempfile::tempdir().unwrap();
    let (hex, pent) = classes();
    let file = csv(dir.path(), "k.csv", "cell,kappa_if", &hex, "0.01");
    let by_flag = bvm0(&["--bending", "0.01", "--bending-cells", "hexagons"]);
    let by_file = bvm0(&["--cell-attributes", s(&file)]);
    println!("--bending-cells hexagons {by_flag:.15}, file {by_file:.15}");
    assert_eq!(by_flag, by_file);
    let everywhere = bvm0(&["--bending", "0.01"]);
    assert_ne!(
        by_flag, everywhere,
        "the pentagons' bending changed nothing"
    );
    assert_ne!(by_flag, bvm0(&[]), "the hexagons' bending changed nothing");
    // The file overrides --bending for the cells it lists.
    let off = csv(dir.path(), "off.csv", "cell,kappa_if", &pent, "0");
    assert_eq!(
        bvm0(&["--bending", "0.01", "--cell-attributes", s(&off)]),
        by_flag
    );
}

#[test]
fn tensions_from_the_file_equal_cell_tensions() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let vm = |flag: &str, file: &Path| -> f64 {
        let r = result(&bubbly(&["--ck", "2,0", "--json", "-q", flag, s(file)]));
        assert_eq!(r["cells_with_own_tensions"], 2);
        r["energy"].as_f64().unwrap()
    };
    let old = write("t.csv", "0,0.8,0.95\n7,1.0,0.85\n");
    let same = write("a.csv", "cell,gamma_a,gamma_b\n0,0.8,0.95\n7,1.0,0.85\n");
    let e_old = vm("--cell-tensions", &old);
    assert_eq!(e_old, vm("--cell-attributes", &same));
    // Empty fields are the run's Γ (0.9), columns in any order, comments.
    let partial = write(
        "p.csv",
        "gamma_b,cell,gamma_a\n# cell 0's own Γ_b\n0.95,0,\n,7,1.0\n",
    );
    let filled = write("f.csv", "0,0.9,0.95\n7,1.0,0.9\n");
    let e_partial = vm("--cell-attributes", &partial);
    assert_eq!(e_partial, vm("--cell-tensions", &filled));
    assert_ne!(e_partial, e_old);
}

#[test]
fn an_empty_tension_is_the_cells_default_in_the_bvm_too() {
    // A pentagon's default is its defect tension (the BVM's; the VM start keeps the tissue's Γ).
    let (hex, pent) = classes();
    let mut spec = RunSpec::new(ShellSpec::CasparKlug { t1: 2, t2: 0 }, 0.9, 0);
    spec.defect_gamma = Some(0.7);
    spec.max_seconds = None; // iteration limits only
    let own = |cell, gamma_a, gamma_b| CellAttributes {
        cell,
        gamma_a,
        gamma_b,
        ..CellAttributes::default()
    };
    spec.cell_attributes = vec![own(pent[0], Some(1.1), None), own(hex[0], None, Some(0.5))];
    let mut shell = bubbly::shell::caspar_klug(2, 0, 0.9, 0.9).unwrap();
    let mesh = pipeline::bvm_start(&spec, &shell).unwrap();
    assert_eq!(mesh.cell_tensions(pent[0]), (1.1, 0.7));
    assert_eq!(mesh.cell_tensions(pent[1]), (0.7, 0.7));
    assert_eq!(mesh.cell_tensions(hex[0]), (0.9, 0.5));
    assert_eq!(mesh.cell_tensions(hex[1]), (0.9, 0.9));
    // The VM start's shell takes the same rows over the tissue's Γ.
    spec.defect_gamma = None;
    let vm = pipeline::relax_vm(&spec, &mut |_| {}).unwrap();
    shell.set_cell_tensions(pent[0], 1.1, 0.9).unwrap();
    shell.set_cell_tensions(hex[0], 0.9, 0.5).unwrap();
    assert_eq!(
        (vm.shell.gamma_a, vm.shell.gamma_b),
        (shell.gamma_a, shell.gamma_b)
    );
}

#[test]
fn bad_attribute_files_are_refused_naming_flag_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    let cases: &[(&str, &[&str], &str)] = &[
        (
            "cell,gamma_a\n0,0.9\n1,abc\n",
            &[],
            "bad.csv:3: column gamma_a",
        ),
        ("cell,gamma_b\n0,-1\n", &[], "bad.csv:2: column gamma_b"),
        (
            "cell,kappa_if\n0,inf\n",
            &["--model", "bvm"],
            "bad.csv:2: column kappa_if",
        ),
        ("cell,gamma_a\n0,500\n", &[], "bad.csv:2: column gamma_a"),
        (
            "cell,kappa_if\n0,5000\n",
            &["--model", "bvm"],
            "bad.csv:2: column kappa_if",
        ),
        (
            "cell,flat\n42,true\n",
            &[],
            "bad.csv:2: column cell: cell 42",
        ),
        (
            "cell,flat\n3,true\n\n3,false\n",
            &["--model", "bvm"],
            "bad.csv:4: column cell",
        ),
        (
            "cell,gamma_c\n0,0.9\n",
            &[],
            "bad.csv:1: unknown column 'gamma_c'",
        ),
        ("0,0.9,0.9\n", &[], "bad.csv:1: expected a header"),
        ("gamma_a\n0.9\n", &[], "bad.csv:1: no column 'cell'"),
        (
            "cell,flat\n0,yes\n",
            &["--model", "bvm"],
            "bad.csv:2: column flat",
        ),
        (
            "cell,gamma_a\n0,0.9,1\n",
            &[],
            "bad.csv:2: expected 2 fields",
        ),
        ("cell,gamma_a\n,0.9\n", &[], "bad.csv:2: column cell"),
        (
            "cell,flat\n0,false\n",
            &[],
            "bad.csv:2: column flat: false needs --model bvm",
        ),
        (
            "cell,kappa_if\n0,0.1\n",
            &[],
            "bad.csv:2: column kappa_if: 0.1 needs --model bvm",
        ),
    ];
    for (text, flags, needle) in cases {
        std::fs::write(&path, text).unwrap();
        let args = [&["--ck", "2,0", "--cell-attributes", s(&path)][..], flags].concat();
        refused(&bubbly(&args), &["--cell-attributes", needle]);
    }
    // What the VM has anyway is accepted there: flat faces, no bending.
    std::fs::write(&path, "cell,flat,kappa_if\n0,true,0\n").unwrap();
    let plain = result(&bubbly(&["--ck", "2,0", "--json", "-q"]));
    let same = result(&bubbly(&[
        "--ck",
        "2,0",
        "--json",
        "-q",
        "--cell-attributes",
        s(&path),
    ]));
    assert_eq!(plain["energy"], same["energy"]);
    refused(
        &bubbly(&[
            "--ck",
            "2,0",
            "--cell-attributes",
            s(&path),
            "--cell-tensions",
            s(&path),
        ]),
        &["--cell-attributes", "--cell-tensions"],
    );
    refused(
        &bubbly(&["--ck", "2,0", "--cell-attributes", "/no/such.csv"]),
        &["--cell-attributes", "/no/such.csv"],
    );
}

/// `--flat-below LEVEL` is refused (exit 2, one line naming the flag) without flat cells to turn
/// curved, outside the run's refined levels, and on the VM.
#[test]
fn flat_below_is_refused_where_it_means_nothing() {
    let base = ["--model", "bvm", "--ck", "2,0", "--refine", "1"];
    let with = |extra: &[&str]| bubbly(&[&base[..], extra].concat());
    refused(&with(&["--flat-below", "1"]), &["--flat-below", "--flat"]);
    refused(
        &with(&["--flat", "hexagons", "--flat-below", "2"]),
        &["--flat-below 2", "1..=1"],
    );
    refused(
        &with(&["--flat", "hexagons", "--flat-below", "0"]),
        &["--flat-below 0"],
    );
    refused(
        &bubbly(&["--ck", "2,0", "--flat-below", "1"]),
        &["--flat-below"],
    );
}
