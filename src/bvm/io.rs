//! Output of a BVM mesh: a Surface Evolver datafile of exactly this triangulation (so both programs
//! relax the same discrete surface), legacy VTK PolyData for ParaView, and the JSON report.
//! Input: [`read`] (a mesh from a Surface Evolver datafile or a JSON that stores one).

pub mod read;
pub use read::{BvmImport, is_bvm_vtp, read_fe, read_json, read_vtp, shell_of_mesh};

use super::energy::EnergyParts;
use super::measure::BvmMeasure;
use super::mesh::{BvmError, BvmMesh, FaceKind, Result};
use super::minimise::{BvmReport, Extrapolation};
use std::collections::HashMap;
use std::fmt::Write as _;

/// Surface Evolver datafile of the mesh at its current positions: every vertex (all free), every
/// facet edge once, every facet with its polygon's tension, one body per cell (and the lumen) with
/// its target volume. Interfacial bending is the quantity `bend` (`bend2`, … per distinct κ_if),
/// the method of the mesh's [`super::BendingScheme`] (`star_perp_sq_mean_curvature` or
/// `star_sq_mean_curvature`), modulus 2κ_if (Evolver's mean curvature is half of bubbly's H), on
/// the vertices inside polygons; line tension is the quantity `linet` (`edge_length`, modulus τ)
/// on the basal junction edges. Flat faces (the VM's, whose points are tied) have no Evolver form:
/// their facets carry the attribute `bubbly_flat 1`, so bubbly reads them back flat, while Evolver
/// moves their points freely. `hessian_normal` is switched off in the file's `read` section, so
/// that Hessian commands move vertices in every direction like bubbly does.
pub fn fe_string(mesh: &BvmMesh) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "// bubbly BVM mesh: {} bodies, {} vertices, {} facets, refinement level {}, {} corners",
        mesh.bodies.len(),
        mesh.n_vertices(),
        mesh.facets.len(),
        mesh.level,
        mesh.n_corners
    );
    let _ = writeln!(
        s,
        "// lateral facets carry gamma_l once (1/2 from each cell); apical = inner side\n"
    );
    // One Evolver quantity per distinct κ_if (per-cell bending): a vertex carries the quantity of
    // the polygon it lies inside; Evolver's modulus is 2κ_if (its mean curvature is half of H).
    let (off, _) = mesh.vertex_facets();
    let mut moduli: Vec<f64> = Vec::new();
    let bend_vertex: Vec<Option<usize>> = (0..mesh.n_vertices())
        .map(|v| {
            let p = mesh.interior_of[v]?;
            let k = mesh.kappa_of(p);
            if k <= 0.0 || off[v + 1] - off[v] < 3 {
                return None;
            }
            Some(match moduli.iter().position(|&m| m == k) {
                Some(i) => i,
                None => {
                    moduli.push(k);
                    moduli.len() - 1
                }
            })
        })
        .collect();
    let line = mesh.line_tension > 0.0;
    // Flat faces are marked (this function's doc says why).
    let flat = mesh.has_flat();
    if flat {
        let _ = writeln!(s, "define facet attribute bubbly_flat integer\n");
    }
    for (i, k) in moduli.iter().enumerate() {
        let _ = writeln!(
            s,
            "quantity {} energy modulus {:.17e} method {}",
            bend_name(i),
            2.0 * k,
            mesh.bending_scheme.evolver_method()
        );
    }
    if line {
        let _ = writeln!(
            s,
            "quantity linet energy modulus {:.17e} method edge_length",
            mesh.line_tension
        );
    }
    let _ = writeln!(s, "\nvertices");
    for v in 0..mesh.n_vertices() {
        let p = mesh.pos(v);
        let _ = write!(s, "{} {:.17e} {:.17e} {:.17e}", v + 1, p[0], p[1], p[2]);
        if let Some(i) = bend_vertex[v] {
            let _ = write!(s, " {}", bend_name(i));
        }
        s.push('\n');
    }
    let line_edges: std::collections::HashSet<(usize, usize)> = mesh
        .junctions
        .iter()
        .filter(|(_, basal)| *basal)
        .map(|([a, b], _)| (*a.min(b), *a.max(b)))
        .collect();
    let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
    let mut edge_list: Vec<(usize, usize)> = Vec::new();
    let mut facet_edges: Vec<[i64; 3]> = Vec::with_capacity(mesh.facets.len());
    for f in &mesh.facets {
        let mut fe = [0i64; 3];
        for k in 0..3 {
            let (a, b) = (f.v[k], f.v[(k + 1) % 3]);
            fe[k] = if let Some(&e) = edges.get(&(a, b)) {
                e as i64 + 1
            } else if let Some(&e) = edges.get(&(b, a)) {
                -(e as i64 + 1)
            } else {
                edges.insert((a, b), edge_list.len());
                edge_list.push((a, b));
                edge_list.len() as i64
            };
        }
        facet_edges.push(fe);
    }
    let _ = writeln!(s, "\nedges");
    for (i, &(a, b)) in edge_list.iter().enumerate() {
        let _ = write!(s, "{} {} {}", i + 1, a + 1, b + 1);
        if line && line_edges.contains(&(a.min(b), a.max(b))) {
            s.push_str(" linet");
        }
        s.push('\n');
    }
    let _ = writeln!(s, "\nfaces");
    for (i, (f, e)) in mesh.facets.iter().zip(&facet_edges).enumerate() {
        let _ = writeln!(
            s,
            "{} {} {} {} tension {:.17e}{}",
            i + 1,
            e[0],
            e[1],
            e[2],
            mesh.polygons[f.poly].tension,
            if flat && mesh.polygons[f.poly].flat {
                " bubbly_flat 1"
            } else {
                ""
            }
        );
    }
    let mut body_facets: Vec<Vec<i64>> = vec![Vec::new(); mesh.bodies.len()];
    for fi in 0..mesh.facets.len() {
        let [b0, b1] = mesh.facet_bodies(fi);
        if let Some(b) = b0 {
            body_facets[b].push(fi as i64 + 1);
        }
        if let Some(b) = b1 {
            body_facets[b].push(-(fi as i64 + 1));
        }
    }
    let _ = writeln!(s, "\nbodies");
    for (b, fl) in body_facets.iter().enumerate() {
        let _ = write!(s, "{}", b + 1);
        for (i, f) in fl.iter().enumerate() {
            // Long bodies: continuation lines keep the file readable for Evolver's parser.
            if i > 0 && i % 16 == 0 {
                s.push_str(" \\\n ");
            }
            let _ = write!(s, " {f}");
        }
        let _ = writeln!(s, " volume {:.17e}", mesh.bodies[b].target);
    }
    let _ = writeln!(s, "\nread\nhessian_normal off");
    s
}

/// The Evolver quantity of the i-th distinct κ_if: `bend` for the first (as every file with one κ
/// had it), then `bend2`, `bend3`, …
fn bend_name(i: usize) -> String {
    if i == 0 {
        "bend".into()
    } else {
        format!("bend{}", i + 1)
    }
}

pub fn write_fe(path: &str, mesh: &BvmMesh) -> Result<()> {
    write_file(path, fe_string(mesh))
}

/// Legacy VTK PolyData of the triangulation, with the VM's array names: per-triangle `cell_id`
/// (its polygon's first cell, −1 if none), `neighbours` of that cell and `face_type` (0 apical,
/// 1 basal, 2 lateral).
pub fn vtk_string(mesh: &BvmMesh) -> String {
    use crate::shell::io::{VtkScalars, vtk_polydata};
    let points: Vec<[f64; 3]> = (0..mesh.n_vertices()).map(|v| mesh.pos(v)).collect();
    let faces: Vec<[usize; 3]> = mesh.facets.iter().map(|f| f.v).collect();
    let rows = facet_rows(mesh);
    let cell_id: Vec<i64> = rows.iter().map(|r| r.0).collect();
    let neighbours: Vec<i64> = rows.iter().map(|r| r.1 as i64).collect();
    let face_type: Vec<i64> = rows.iter().map(|r| r.2 as i64).collect();
    vtk_polydata(
        &format!("bubbly BVM level {}", mesh.level),
        &points,
        10,
        &faces,
        &[
            ("cell_id", VtkScalars::Int(&cell_id)),
            ("neighbours", VtkScalars::Int(&neighbours)),
            ("face_type", VtkScalars::Int(&face_type)),
        ],
    )
}

/// Each facet's cell data, as both exports write it: its polygon's first cell (−1 if none), that
/// cell's neighbour number (0 if none) and the face type (0 apical, 1 basal, 2 lateral).
fn facet_rows(mesh: &BvmMesh) -> Vec<(i64, usize, u8)> {
    let nb = mesh.neighbours();
    mesh.facets
        .iter()
        .map(|f| {
            let p = &mesh.polygons[f.poly];
            let c = p.cells[0];
            let t = match p.kind {
                FaceKind::Apical => 0,
                FaceKind::Basal => 1,
                FaceKind::Lateral => 2,
            };
            (c.map_or(-1, |c| c as i64), c.map_or(0, |c| nb[c]), t)
        })
        .collect()
}

pub fn write_vtk(path: &str, mesh: &BvmMesh) -> Result<()> {
    write_file(path, vtk_string(mesh))
}

/// The JSON report of `bubbly bvm`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Report {
    pub shell: String,
    pub n_cells: usize,
    pub gamma_a: f64,
    pub gamma_b: f64,
    pub kappa_if: f64,
    pub line_tension: f64,
    pub lumen_ratio: Option<f64>,
    pub defect_gamma: Option<f64>,
    /// The VM start (level-0 BVM with centres at corner means, minimised as a VM); None for a run
    /// from a file's cell complex that is no VM shell.
    pub vm_energy: Option<f64>,
    pub vm_converged: Option<bool>,
    pub level: usize,
    pub energy: f64,
    pub parts: EnergyParts,
    pub iterations: usize,
    pub grad_norm: f64,
    pub max_volume_error: f64,
    pub converged: bool,
    pub message: String,
    /// Energies of every level and their Richardson extrapolation.
    pub extrapolation: Extrapolation,
    pub levels: Vec<LevelSummary>,
    pub measure: BvmMeasure,
    /// VM half opening angles by class, for comparison (n, mean δ/2 in degrees).
    pub vm_half_angle_deg: Vec<(usize, f64)>,
    pub lumen_volume: Option<f64>,
    pub wall_seconds: f64,
}

/// One refinement level of a run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LevelSummary {
    pub level: usize,
    pub n_vertices: usize,
    pub n_facets: usize,
    pub energy: f64,
    pub iterations: usize,
    /// The level's sparse factorisations (every Levenberg–Marquardt shift tried counts) and
    /// energy evaluations (every line-search trial counts), over all its rounds: what its steps
    /// cost. (Absent from results stored before they were counted: read as 0.)
    #[serde(default)]
    pub factorisations: usize,
    #[serde(default)]
    pub energy_evaluations: usize,
    pub grad_norm: f64,
    pub max_volume_error: f64,
    pub converged: bool,
    /// The minimiser's closing message.
    pub message: String,
    pub wall_seconds: f64,
    /// What interface remeshing did at this level (None: remeshing off; then absent from the
    /// JSON, so stored results read and write as before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub remesh: Option<super::remesh::RemeshReport>,
    /// An unconverged level's pinched faces ([`super::remesh::pinched_faces`]), worst first: why
    /// its projected gradient stays finite. Empty (absent from the JSON) for a converged level.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pinched: Vec<super::remesh::PinchedFace>,
}

impl From<&BvmReport> for LevelSummary {
    fn from(r: &BvmReport) -> Self {
        Self {
            level: r.level,
            n_vertices: r.n_vertices,
            n_facets: r.n_facets,
            energy: r.energy,
            iterations: r.iterations,
            factorisations: r.factorisations,
            energy_evaluations: r.energy_evaluations,
            grad_norm: r.grad_norm,
            max_volume_error: r.max_volume_error,
            converged: r.converged(),
            message: r.termination.to_string(),
            wall_seconds: r.wall_seconds,
            remesh: None,
            pinched: Vec::new(),
        }
    }
}

/// Volume of the lumen body, if there is one.
pub fn lumen_volume(mesh: &BvmMesh) -> Option<f64> {
    let l = mesh.lumen()?;
    Some(super::energy::volumes(mesh, &mesh.x)[l])
}

/// VTK XML PolyData (`.vtp`, ASCII) of the triangulation: every facet one triangle, with cell data
/// `cell_id` (the facet's polygon's first cell, −1 if none), `neighbours` of that cell and
/// `face_type` (0 apical, 1 basal, 2 lateral), and what reading it back needs
/// ([`read::read_vtp`]): `body_out`, `body_in` (the bodies the facet points out of and into, −1
/// none; cells first, then the lumen), `tension` and, for a mesh with flat faces, `flat` (1 on
/// a flat face's facets); field data `level` and, with a lumen, its
/// target `lumen_volume`, and `n_corners` (the mesh's first that many points are its corners).
/// Positions with 17 digits. Opens in ParaView.
pub fn vtp_string(mesh: &BvmMesh) -> String {
    use crate::shell::io::VtkScalars;
    let points: Vec<[f64; 3]> = (0..mesh.n_vertices()).map(|v| mesh.pos(v)).collect();
    let polys: Vec<(Vec<usize>, i64, usize, u8)> = mesh
        .facets
        .iter()
        .zip(facet_rows(mesh))
        .map(|(f, (c, n, t))| (f.v.to_vec(), c, n, t))
        .collect();
    let body = |k: usize| -> Vec<i64> {
        (0..mesh.facets.len())
            .map(|f| mesh.facet_bodies(f)[k].map_or(-1, |b| b as i64))
            .collect()
    };
    let (out, inn) = (body(0), body(1));
    let tension: Vec<f64> = mesh
        .facets
        .iter()
        .map(|f| mesh.polygons[f.poly].tension)
        .collect();
    let level = [mesh.level as i64];
    let corners = [mesh.n_corners as i64];
    let lumen: Vec<f64> = mesh
        .lumen()
        .map(|l| mesh.bodies[l].target)
        .into_iter()
        .collect();
    let mut field = vec![
        ("level", VtkScalars::Int(&level)),
        ("n_corners", VtkScalars::Int(&corners)),
    ];
    if !lumen.is_empty() {
        field.push(("lumen_volume", VtkScalars::Double(&lumen)));
    }
    // Only a mesh with flat faces has the array, so other files are unchanged.
    let flat: Option<Vec<i64>> = mesh.has_flat().then(|| {
        mesh.facets
            .iter()
            .map(|f| mesh.polygons[f.poly].flat as i64)
            .collect()
    });
    let mut cell_data = vec![
        ("body_out", VtkScalars::Int(&out)),
        ("body_in", VtkScalars::Int(&inn)),
        ("tension", VtkScalars::Double(&tension)),
    ];
    if let Some(flat) = &flat {
        cell_data.push(("flat", VtkScalars::Int(flat)));
    }
    crate::shell::io::vtp_polydata_with(&points, &polys, &cell_data, &field)
}

/// Write [`vtp_string`] atomically ([`crate::geom::write_atomic`]).
pub fn write_vtp(path: &str, mesh: &BvmMesh) -> Result<()> {
    Ok(crate::geom::write_atomic(path, vtp_string(mesh))?)
}

/// `std::fs::write` with the error naming the path.
fn write_file(path: &str, text: String) -> Result<()> {
    std::fs::write(path, text).map_err(|source| BvmError::Io {
        path: path.into(),
        source,
    })
}
