//! Output: a JSON summary (serde), legacy VTK PolyData for ParaView, and a Surface Evolver `.fe`
//! file of the same shell. Input: [`read`] (Surface Evolver datafiles, bubbly's own `.vtp` and
//! JSON, per-cell tension and attribute CSVs).

pub mod read;
pub use read::{
    CellAttributeRow, CellAttributes, ImportError, read_cell_attributes, read_cell_tensions,
    read_fe, read_json, read_vtp,
};

use super::measure::{ClassStats, ShellMeasure};
use super::mesh::Shell;
use super::{Result, ShellError};
use crate::constrained::Report;
use serde::Serialize;
use std::collections::HashMap;
use std::fmt::Write as _;

/// The summary `bubbly shell --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub shell: String,
    pub n_cells: usize,
    /// The run's Γ_a, Γ_b (cells listed with their own tensions aside: `cells_with_own_tensions`).
    pub gamma_a: f64,
    pub gamma_b: f64,
    pub gamma_l: f64,
    /// Cells whose tensions a `--cell-tensions` or `--cell-attributes` file sets.
    pub cells_with_own_tensions: usize,
    /// h̃ of the mean-field tissue at these tensions.
    pub h_tilde: f64,
    pub energy: f64,
    pub initial_energy: f64,
    /// Iterations of the last minimisation (after the T1 rounds, if any).
    pub iterations: usize,
    /// T1 transitions performed (random shells).
    pub t1_flips: usize,
    /// Energy+gradient evaluations (line-search trials included).
    pub energy_evaluations: usize,
    /// Conjugate-gradient iterations on the Gram system (projections and restorations).
    pub cg_iterations: usize,
    pub grad_norm: f64,
    pub max_volume_error: f64,
    pub converged: bool,
    pub message: String,
    pub asphericity: f64,
    pub mean_radius: f64,
    pub classes: Vec<ClassStats>,
    /// Mean pressure (Lagrange multiplier) per neighbour class, (n, mean P).
    pub pressure_by_class: Vec<(usize, f64)>,
    pub wall_seconds: f64,
}

impl Summary {
    pub fn new(label: &str, shell: &Shell, rep: &Report, m: &ShellMeasure, h_tilde: f64) -> Self {
        let n = shell.n_cells() as f64;
        let mut pc: std::collections::BTreeMap<usize, (f64, usize)> = Default::default();
        for (c, p) in rep.pressures.iter().enumerate() {
            let e = pc.entry(shell.cells[c].len()).or_insert((0.0, 0));
            e.0 += p;
            e.1 += 1;
        }
        Self {
            shell: label.to_string(),
            n_cells: shell.n_cells(),
            gamma_a: shell.gamma_a.iter().sum::<f64>() / n,
            gamma_b: shell.gamma_b.iter().sum::<f64>() / n,
            gamma_l: shell.gamma_l,
            cells_with_own_tensions: 0,
            h_tilde,
            energy: rep.energy,
            initial_energy: rep.initial_energy,
            iterations: rep.iterations,
            t1_flips: 0,
            energy_evaluations: rep.energy_evaluations,
            cg_iterations: rep.cg_iterations,
            grad_norm: rep.grad_norm,
            max_volume_error: rep.max_volume_error,
            converged: rep.converged(),
            message: rep.termination.to_string(),
            asphericity: m.asphericity,
            mean_radius: m.mean_radius,
            classes: m.classes.clone(),
            pressure_by_class: pc
                .into_iter()
                .map(|(k, (s, c))| (k, s / c as f64))
                .collect(),
            wall_seconds: rep.wall_seconds,
        }
    }
}

/// `std::fs::write` with the error naming the path.
fn write_file(path: &str, text: String) -> Result<()> {
    std::fs::write(path, text).map_err(|source| ShellError::Io {
        path: path.into(),
        source,
    })
}

/// Legacy ASCII VTK PolyData: every apical, basal and lateral polygon as one VTK polygon, with
/// cell data `cell_id` (owning cell; a lateral face's first cell), `face_type` (0 apical, 1 basal,
/// 2 lateral), `neighbours` and `height` of the owning cell.
pub fn vtk_string(shell: &Shell, m: &ShellMeasure) -> String {
    let points: Vec<[f64; 3]> = (0..shell.n_vertices()).map(|v| shell.pos(v)).collect();
    let polys = typed_faces(shell);
    let faces: Vec<&[usize]> = polys.iter().map(|p| p.0.as_slice()).collect();
    let cell_id: Vec<i64> = polys.iter().map(|p| p.1 as i64).collect();
    let face_type: Vec<i64> = polys.iter().map(|p| p.2 as i64).collect();
    let neighbours: Vec<i64> = polys
        .iter()
        .map(|p| m.cells[p.1].neighbours as i64)
        .collect();
    let height: Vec<f64> = polys.iter().map(|p| m.cells[p.1].height).collect();
    vtk_polydata(
        "bubbly shell",
        &points,
        12,
        &faces,
        &[
            ("cell_id", VtkScalars::Int(&cell_id)),
            ("face_type", VtkScalars::Int(&face_type)),
            ("neighbours", VtkScalars::Int(&neighbours)),
            ("height", VtkScalars::Double(&height)),
        ],
    )
}

/// One cell-data array of [`vtk_polydata`].
pub enum VtkScalars<'a> {
    Int(&'a [i64]),
    /// Written with 12 decimals.
    Double(&'a [f64]),
}

/// A legacy ASCII VTK PolyData document (both models' `--vtk`): `title` as its second line, the
/// points with `digits` decimals, the polygons, then each named cell-data array in order.
pub fn vtk_polydata(
    title: &str,
    points: &[[f64; 3]],
    digits: usize,
    polys: &[impl AsRef<[usize]>],
    scalars: &[(&str, VtkScalars<'_>)],
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# vtk DataFile Version 3.0\n{title}\nASCII\nDATASET POLYDATA\nPOINTS {} double",
        points.len()
    );
    for p in points {
        let _ = writeln!(
            s,
            "{:.*e} {:.*e} {:.*e}",
            digits, p[0], digits, p[1], digits, p[2]
        );
    }
    let size: usize = polys.iter().map(|p| p.as_ref().len() + 1).sum();
    let _ = writeln!(s, "POLYGONS {} {size}", polys.len());
    for p in polys {
        let p = p.as_ref();
        let _ = write!(s, "{}", p.len());
        for v in p {
            let _ = write!(s, " {v}");
        }
        s.push('\n');
    }
    let _ = writeln!(s, "CELL_DATA {}", polys.len());
    for (name, column) in scalars {
        match column {
            VtkScalars::Int(xs) => {
                let _ = writeln!(s, "SCALARS {name} int 1\nLOOKUP_TABLE default");
                for x in *xs {
                    let _ = writeln!(s, "{x}");
                }
            }
            VtkScalars::Double(xs) => {
                let _ = writeln!(s, "SCALARS {name} double 1\nLOOKUP_TABLE default");
                for x in *xs {
                    let _ = writeln!(s, "{x:.12e}");
                }
            }
        }
    }
    s
}

pub fn write_vtk(path: &str, shell: &Shell, m: &ShellMeasure) -> Result<()> {
    write_file(path, vtk_string(shell, m))
}

/// A polygon of the shell for export: its corner vertices (outward for `cells[0]`), tension, and the
/// one or two cells it bounds (the second sees it reversed).
struct Poly {
    verts: Vec<usize>,
    tension: f64,
    cells: [Option<usize>; 2],
}

fn polygons(shell: &Shell) -> Vec<Poly> {
    let mut out = Vec::new();
    for c in 0..shell.n_cells() {
        out.push(Poly {
            verts: shell.apical_face(c),
            tension: shell.gamma_a[c],
            cells: [Some(c), None],
        });
        out.push(Poly {
            verts: shell.basal_face(c),
            tension: shell.gamma_b[c],
            cells: [Some(c), None],
        });
    }
    for l in &shell.laterals {
        out.push(Poly {
            verts: shell.lateral_quad(l.corners[0], l.corners[1]).to_vec(),
            tension: shell.gamma_l,
            cells: [Some(l.cells[0]), Some(l.cells[1])],
        });
    }
    out
}

/// Surface Evolver datafile of the shell: corner vertices plus one centre vertex per polygon at its
/// corners' mean, each polygon as a fan of triangles around it (exactly bubbly's triangulation, so
/// the energy and volumes agree as written), tension per facet, one body per cell with `volume V₀`.
///
/// With `pin_centres`, each centre is tied to its corners' mean by three fixed named quantities
/// (Σ x_i/k − x_c = 0 per coordinate), so that Evolver relaxes the classical VM rather than a surface
/// with free interpolation points.
pub fn fe_string(shell: &Shell, pin_centres: bool) -> String {
    let polys = polygons(shell);
    let nv = shell.n_vertices();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "// bubbly shell: {} cells, classical VM (centres at corner means)",
        shell.n_cells()
    );
    let _ = writeln!(
        s,
        "// apical = inner (luminal) side; lateral facets carry gamma_l once (1/2 from each cell)\n"
    );
    if pin_centres {
        // One method instance per (polygon, coordinate, role); vertices name the instances they join.
        for (pi, p) in polys.iter().enumerate() {
            let k = p.verts.len();
            for (ax, name) in ["x", "y", "z"].iter().enumerate() {
                let _ = writeln!(
                    s,
                    "method_instance pa{pi}{ax} method vertex_scalar_integral"
                );
                let _ = writeln!(s, "scalar_integrand: {name}/{k}");
                let _ = writeln!(
                    s,
                    "method_instance pb{pi}{ax} method vertex_scalar_integral"
                );
                let _ = writeln!(s, "scalar_integrand: -{name}");
                let _ = writeln!(
                    s,
                    "quantity pin{pi}{ax} fixed = 0 function pa{pi}{ax}.value + pb{pi}{ax}.value"
                );
            }
        }
        s.push('\n');
    }
    // Which pin instances each corner vertex joins.
    let mut vert_pins: Vec<Vec<usize>> = vec![Vec::new(); nv];
    if pin_centres {
        for (pi, p) in polys.iter().enumerate() {
            for &v in &p.verts {
                vert_pins[v].push(pi);
            }
        }
    }
    let _ = writeln!(s, "vertices");
    for v in 0..nv {
        let p = shell.pos(v);
        let _ = write!(s, "{} {:.17e} {:.17e} {:.17e}", v + 1, p[0], p[1], p[2]);
        for &pi in &vert_pins[v] {
            let _ = write!(s, " pa{pi}0 pa{pi}1 pa{pi}2");
        }
        s.push('\n');
    }
    let mut centre = Vec::with_capacity(polys.len());
    for (pi, p) in polys.iter().enumerate() {
        let k = p.verts.len() as f64;
        let mut m = [0.0; 3];
        for &v in &p.verts {
            let q = shell.pos(v);
            for a in 0..3 {
                m[a] += q[a] / k;
            }
        }
        let id = nv + pi;
        centre.push(id);
        let _ = write!(s, "{} {:.17e} {:.17e} {:.17e}", id + 1, m[0], m[1], m[2]);
        if pin_centres {
            let _ = write!(s, " pb{pi}0 pb{pi}1 pb{pi}2");
        }
        s.push('\n');
    }
    // Edges, each stored once with a direction.
    let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
    let mut edge_list: Vec<(usize, usize)> = Vec::new();
    let mut edge = |a: usize, b: usize, list: &mut Vec<(usize, usize)>| -> i64 {
        if let Some(&e) = edges.get(&(a, b)) {
            return e as i64 + 1;
        }
        if let Some(&e) = edges.get(&(b, a)) {
            return -(e as i64 + 1);
        }
        edges.insert((a, b), list.len());
        list.push((a, b));
        list.len() as i64
    };
    let mut facets: Vec<([i64; 3], f64)> = Vec::new();
    let mut poly_facets: Vec<Vec<usize>> = Vec::with_capacity(polys.len());
    for (pi, p) in polys.iter().enumerate() {
        let k = p.verts.len();
        let c = centre[pi];
        let mut fl = Vec::with_capacity(k);
        for i in 0..k {
            let (a, b) = (p.verts[i], p.verts[(i + 1) % k]);
            let e = [
                edge(c, a, &mut edge_list),
                edge(a, b, &mut edge_list),
                edge(b, c, &mut edge_list),
            ];
            fl.push(facets.len());
            facets.push((e, p.tension));
        }
        poly_facets.push(fl);
    }
    let _ = writeln!(s, "\nedges");
    for (i, (a, b)) in edge_list.iter().enumerate() {
        let _ = writeln!(s, "{} {} {}", i + 1, a + 1, b + 1);
    }
    let _ = writeln!(s, "\nfaces");
    for (i, (e, t)) in facets.iter().enumerate() {
        let _ = writeln!(s, "{} {} {} {} tension {:.17e}", i + 1, e[0], e[1], e[2], t);
    }
    let mut body_facets: Vec<Vec<i64>> = vec![Vec::new(); shell.n_cells()];
    for (pi, p) in polys.iter().enumerate() {
        for (side, c) in p.cells.iter().enumerate() {
            if let Some(c) = c {
                for &f in &poly_facets[pi] {
                    let id = f as i64 + 1;
                    body_facets[*c].push(if side == 0 { id } else { -id });
                }
            }
        }
    }
    let _ = writeln!(s, "\nbodies");
    for (c, fl) in body_facets.iter().enumerate() {
        let _ = write!(s, "{}", c + 1);
        for f in fl {
            let _ = write!(s, " {f}");
        }
        let _ = writeln!(s, " volume {:.17e}", shell.target_volume);
    }
    s
}

pub fn write_fe(path: &str, shell: &Shell, pin_centres: bool) -> Result<()> {
    write_file(path, fe_string(shell, pin_centres))
}

/// Every apical, basal and lateral polygon with its owning cell (a lateral face's first cell) and
/// face type (0 apical, 1 basal, 2 lateral), as VTK and VTP draw them.
fn typed_faces(shell: &Shell) -> Vec<(Vec<usize>, usize, u8)> {
    let mut polys = Vec::new();
    for c in 0..shell.n_cells() {
        polys.push((shell.apical_face(c), c, 0));
        polys.push((shell.basal_face(c), c, 1));
    }
    for l in &shell.laterals {
        polys.push((
            shell.lateral_quad(l.corners[0], l.corners[1]).to_vec(),
            l.cells[0],
            2,
        ));
    }
    polys
}

/// VTK XML PolyData (`.vtp`, ASCII): every apical, basal and lateral polygon as one VTK polygon,
/// with cell data `cell_id` (owning cell; a lateral face's first cell), `neighbours` (of that cell)
/// and `face_type` (0 apical, 1 basal, 2 lateral). Opens in ParaView.
pub fn vtp_string(shell: &Shell) -> String {
    let nb = shell.neighbours();
    let polys = typed_faces(shell);
    let points: Vec<[f64; 3]> = (0..shell.n_vertices()).map(|v| shell.pos(v)).collect();
    let cells: Vec<(Vec<usize>, i64, usize, u8)> = polys
        .into_iter()
        .map(|(p, c, t)| (p, c as i64, nb[c], t))
        .collect();
    vtp_polydata(&points, &cells)
}

/// One ASCII `DataArray`, a value per line (doubles with 17 significant digits).
fn xml_array(s: &mut String, name: &str, data: &VtkScalars<'_>, indent: &str) {
    let (ty, n) = match data {
        VtkScalars::Int(v) => ("Int64", v.len()),
        VtkScalars::Double(v) => ("Float64", v.len()),
    };
    let _ = writeln!(
        s,
        "{indent}<DataArray type=\"{ty}\" Name=\"{name}\" NumberOfTuples=\"{n}\" format=\"ascii\">"
    );
    match data {
        VtkScalars::Int(v) => v.iter().for_each(|x| {
            let _ = writeln!(s, "{indent}  {x}");
        }),
        VtkScalars::Double(v) => v.iter().for_each(|x| {
            let _ = writeln!(s, "{indent}  {x:.16e}");
        }),
    }
    let _ = writeln!(s, "{indent}</DataArray>");
}

/// Write [`vtp_string`] atomically ([`crate::geom::write_atomic`]).
pub fn write_vtp(path: &str, shell: &Shell) -> Result<()> {
    Ok(crate::geom::write_atomic(path, vtp_string(shell))?)
}

/// A VTK XML PolyData document from points and polygons (vertex list, cell id (−1: none),
/// neighbour number, face type), ASCII.
pub fn vtp_polydata(points: &[[f64; 3]], polys: &[(Vec<usize>, i64, usize, u8)]) -> String {
    vtp_polydata_with(points, polys, &[], &[])
}

/// [`vtp_polydata`] with more cell-data arrays (one value per polygon) after the three, and
/// field-data arrays (whole-file values; a `Double` is written with 17 digits, so it reads back
/// bit for bit).
pub fn vtp_polydata_with(
    points: &[[f64; 3]],
    polys: &[(Vec<usize>, i64, usize, u8)],
    cell_data: &[(&str, VtkScalars<'_>)],
    field_data: &[(&str, VtkScalars<'_>)],
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">"
    );
    let _ = writeln!(s, "  <PolyData>");
    if !field_data.is_empty() {
        let _ = writeln!(s, "    <FieldData>");
        for (name, data) in field_data {
            xml_array(&mut s, name, data, "      ");
        }
        let _ = writeln!(s, "    </FieldData>");
    }
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">",
        points.len(),
        polys.len()
    );
    let _ = writeln!(s, "      <Points>");
    let _ = writeln!(
        s,
        "        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">"
    );
    for p in points {
        // 17 significant digits: the positions read back bit for bit (`read::read_vtp`).
        let _ = writeln!(s, "          {:.16e} {:.16e} {:.16e}", p[0], p[1], p[2]);
    }
    let _ = writeln!(s, "        </DataArray>\n      </Points>");
    let _ = writeln!(s, "      <Polys>");
    let _ = writeln!(
        s,
        "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
    );
    for (p, _, _, _) in polys {
        let _ = write!(s, "         ");
        for v in p {
            let _ = write!(s, " {v}");
        }
        s.push('\n');
    }
    let _ = writeln!(s, "        </DataArray>");
    let _ = writeln!(
        s,
        "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
    );
    let mut off = 0;
    for (p, _, _, _) in polys {
        off += p.len();
        let _ = writeln!(s, "          {off}");
    }
    let _ = writeln!(s, "        </DataArray>\n      </Polys>");
    let _ = writeln!(s, "      <CellData Scalars=\"neighbours\">");
    let arrays: [(&str, Box<dyn Fn(&(Vec<usize>, i64, usize, u8)) -> i64>); 3] = [
        ("cell_id", Box::new(|p| p.1)),
        ("neighbours", Box::new(|p| p.2 as i64)),
        ("face_type", Box::new(|p| p.3 as i64)),
    ];
    for (name, get) in &arrays {
        let _ = writeln!(
            s,
            "        <DataArray type=\"Int64\" Name=\"{name}\" format=\"ascii\">"
        );
        for p in polys {
            let _ = writeln!(s, "          {}", get(p));
        }
        let _ = writeln!(s, "        </DataArray>");
    }
    for (name, data) in cell_data {
        xml_array(&mut s, name, data, "        ");
    }
    let _ = writeln!(s, "      </CellData>");
    let _ = writeln!(s, "    </Piece>\n  </PolyData>\n</VTKFile>");
    s
}
