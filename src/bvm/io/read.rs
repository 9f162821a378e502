//! Readers of a BVM mesh: a Surface Evolver datafile of a cell monolayer (what `bubbly shell
//! --model bvm --fe` writes, at any refinement level, and any other monolayer datafile that
//! [`crate::shell::io::read::read_monolayer`] accepts) and a JSON file that stores a whole mesh
//! (a BVM checkpoint, a pipeline result whose collapses changed the topology, or a serialised
//! [`BvmMesh`]).

use crate::bvm::mesh::{Body, BodyKind, BvmMesh, FaceKind, Facet, Polygon};
use crate::shell::Shell;
use crate::shell::io::read::{
    Complex, ImportError, ImportedPolygon, Interface, Monolayer, parse_complex_fe,
    parse_complex_vtp, parse_monolayer, parse_monolayer_vtp, read_json_value,
};
use std::collections::HashMap;
use std::path::Path;

/// A BVM mesh read from a file, with the VM shell of its corners if it has one.
#[derive(Debug, Clone)]
pub struct BvmImport {
    /// The triangulation as the file has it (every point free, tensions from the file, no bending
    /// or line tension: a run sets its own), at its refinement level.
    pub mesh: BvmMesh,
    /// The VM shell of the mesh's corners (file tensions), for a VM start; None for a cell complex
    /// whose corners are no VM shell's (collapses merged corners or contracted a face away,
    /// scutoid splits made apical and basal neighbours differ): a run then starts at the mesh.
    pub shell: Option<Shell>,
    /// Whether the file is a VM configuration (level 0, every centre at its corners' mean): then
    /// the mesh is exactly `BvmMesh::from_shell(&shell)`'s and a run may as well start from the VM.
    pub flat: bool,
    /// The factor the file's positions were scaled by to give mean cell volume 1.
    pub scale: f64,
}

/// The BVM mesh of an imported monolayer ([`mesh_from_parts`]).
pub fn mesh_from_monolayer(mono: &Monolayer) -> BvmMesh {
    mesh_from_parts(&Parts {
        n_cells: mono.n_cells(),
        n_corners: mono.n_corners,
        x: &mono.x,
        triangles: &mono.triangles,
        polygons: &mono.polygons,
        lumen_volume: mono.lumen_volume,
        level: mono.level,
    })
}

/// The BVM mesh of an imported cell complex ([`mesh_from_parts`]).
pub fn mesh_from_complex(cx: &Complex) -> BvmMesh {
    mesh_from_parts(&Parts {
        n_cells: cx.n_cells,
        n_corners: cx.n_corners,
        x: &cx.x,
        triangles: &cx.triangles,
        polygons: &cx.polygons,
        lumen_volume: cx.lumen_volume,
        level: cx.level,
    })
}

/// What a BVM mesh is built from: a [`Monolayer`]'s or a [`Complex`]'s polygons and triangles.
pub struct Parts<'a> {
    pub n_cells: usize,
    pub n_corners: usize,
    pub x: &'a [f64],
    pub triangles: &'a [([usize; 3], usize)],
    pub polygons: &'a [ImportedPolygon],
    pub lumen_volume: Option<f64>,
    pub level: Option<usize>,
}

/// The BVM mesh of imported polygons: their triangles as facets, cell bodies of target 1 and the
/// lumen (if the file has one with a volume); junctions are the polygons' boundary edges (basal if
/// on a basal polygon), every other point is interior to its polygon. The level is the file's
/// refinement level, 0 for a triangulation that is not a refined fan.
pub fn mesh_from_parts(parts: &Parts<'_>) -> BvmMesh {
    let n_cells = parts.n_cells;
    let lumen = parts.lumen_volume.map(|_| n_cells);
    let polygons: Vec<Polygon> = parts
        .polygons
        .iter()
        .map(|p| {
            let kind = match p.kind {
                Interface::Apical => FaceKind::Apical,
                Interface::Basal => FaceKind::Basal,
                Interface::Lateral => FaceKind::Lateral,
            };
            let bodies = match kind {
                FaceKind::Apical => [p.cells[0], lumen],
                _ => p.cells,
            };
            Polygon {
                kind,
                cells: p.cells,
                bodies,
                corners: p.corners.clone(),
                tension: p.tension,
                flat: p.flat,
                kappa: None,
            }
        })
        .collect();
    let facets: Vec<Facet> = parts
        .triangles
        .iter()
        .map(|&(v, poly)| Facet { v, poly })
        .collect();
    let nv = parts.x.len() / 3;
    // Boundary edges of each polygon: a directed edge whose reverse is not in the same polygon.
    let mut directed: HashMap<(usize, usize), usize> = HashMap::new();
    for f in &facets {
        for k in 0..3 {
            directed.insert((f.v[k], f.v[(k + 1) % 3]), f.poly);
        }
    }
    let mut junction_set: HashMap<(usize, usize), bool> = HashMap::new();
    for (&(a, b), &p) in &directed {
        if directed.get(&(b, a)) != Some(&p) {
            let basal = polygons[p].kind == FaceKind::Basal;
            *junction_set.entry((a.min(b), a.max(b))).or_insert(false) |= basal;
        }
    }
    let mut on_junction = vec![false; nv];
    for &(a, b) in junction_set.keys() {
        on_junction[a] = true;
        on_junction[b] = true;
    }
    let mut interior_of = vec![None; nv];
    for f in &facets {
        for &v in &f.v {
            if !on_junction[v] {
                interior_of[v] = Some(f.poly);
            }
        }
    }
    let mut junctions: Vec<([usize; 2], bool)> = junction_set
        .into_iter()
        .map(|((a, b), basal)| ([a, b], basal))
        .collect();
    junctions.sort_unstable();
    let mut bodies: Vec<Body> = (0..n_cells)
        .map(|c| Body {
            kind: BodyKind::Cell(c),
            target: 1.0,
        })
        .collect();
    if let Some(v) = parts.lumen_volume {
        bodies.push(Body {
            kind: BodyKind::Lumen,
            target: v,
        });
    }
    let mut mesh = BvmMesh {
        x: parts.x.to_vec(),
        n_corners: parts.n_corners,
        polygons,
        facets,
        bodies,
        junctions,
        interior_of,
        level: parts.level.unwrap_or(0),
        kappa: 0.0,
        line_tension: 0.0,
        bending_scale: 1.0,
        bending_scheme: Default::default(),
    };
    // Flat faces read back: their tied points where the ties say (the file's digits put them
    // there to rounding).
    mesh.sync_ties();
    mesh
}

/// A BVM mesh from a Surface Evolver datafile: a cell monolayer (see [`crate::shell::io::read`]
/// for what is read and how the interfaces are rebuilt), or, if its corners pair into no VM shell,
/// the cell complex it is ([`parse_complex_fe`]: then without a VM shell).
pub fn read_fe(path: &Path) -> Result<BvmImport, ImportError> {
    let hint = |mut e: ImportError| {
        if bubbly_header(path).is_some() {
            e.message +=
                " (bubbly wrote this file, and it cannot be read as a cell complex either)";
        }
        e
    };
    let text = crate::shell::io::read::read_text(path)?;
    let (mut mesh, shell, flat, scale) =
        match parse_monolayer(path, &text).and_then(|mono| Ok((mono.shell(path)?, mono))) {
            Ok((shell, mono)) => (
                mesh_from_monolayer(&mono),
                Some(shell),
                mono.flat,
                mono.scale,
            ),
            // A complex that is no monolayer: the monolayer's complaint says why, unless the
            // complex reads.
            Err(e) => {
                match parse_complex_fe(path, &text, bubbly_header(path).and_then(|h| h.corners)) {
                    Ok(cx) => (mesh_from_complex(&cx), None, false, cx.scale),
                    Err(_) => return Err(hint(e)),
                }
            }
        };
    // bubbly's own file states its level and sizes: a contracted or refined mesh is not a plain
    // refined fan, so its level cannot be counted from the triangles (once read as level 0, it
    // was minimised with free vertices and refined again).
    if let Some(h) = bubbly_header(path) {
        let why = |m: String| ImportError {
            path: path.to_path_buf(),
            line: Some(1),
            message: format!("cannot be read faithfully: {m}"),
        };
        let rebuilt = (mesh.bodies.len(), mesh.n_vertices(), mesh.facets.len());
        if rebuilt != (h.bodies, h.vertices, h.facets) {
            return Err(why(format!(
                "bubbly wrote {} bodies, {} vertices, {} facets; {} bodies, {} vertices, {} facets were rebuilt",
                h.bodies, h.vertices, h.facets, rebuilt.0, rebuilt.1, rebuilt.2
            )));
        }
        if mesh.level != h.level && h.level == 0 {
            return Err(why(format!(
                "a level-0 mesh in the header, a level-{} fan in the file",
                mesh.level
            )));
        }
        mesh.level = h.level;
    }
    Ok(BvmImport {
        mesh,
        shell,
        flat,
        scale,
    })
}

/// Whether a `.vtp`'s bytes are bubbly's BVM one (it carries the `body_out` array); else a VM
/// `.vtp`.
pub fn is_bvm_vtp(bytes: &[u8]) -> bool {
    let name = b"Name=\"body_out\"";
    bytes.windows(name.len()).any(|w| w == name)
}

/// A BVM mesh from bubbly's own BVM `.vtp` ([`parse_complex_vtp`]: exactly the mesh written),
/// with the VM shell of its corners if they pair into one ([`parse_monolayer_vtp`], as a `.fe`'s).
pub fn read_vtp(path: &Path) -> Result<BvmImport, ImportError> {
    let text = crate::shell::io::read::read_text(path)?;
    let cx = parse_complex_vtp(path, &text)?;
    let mesh = mesh_from_complex(&cx);
    let shell = parse_monolayer_vtp(path, &text)
        .and_then(|mono| mono.shell(path))
        .ok();
    Ok(BvmImport {
        mesh,
        shell,
        flat: false,
        scale: cx.scale,
    })
}

/// The first line `bubbly::bvm::io::write_fe` writes.
struct Header {
    bodies: usize,
    vertices: usize,
    facets: usize,
    level: usize,
    /// The mesh's corner count (files before it was written: None).
    corners: Option<usize>,
}

fn bubbly_header(path: &Path) -> Option<Header> {
    use std::io::BufRead;
    let f = std::fs::File::open(path).ok()?;
    let mut line = String::new();
    std::io::BufReader::new(f).read_line(&mut line).ok()?;
    let rest = line.trim().strip_prefix("// bubbly BVM mesh:")?;
    // "{b} bodies, {v} vertices, {f} facets, refinement level {l}[, {c} corners]"
    let nums: Vec<usize> = rest
        .split(|c: char| !c.is_ascii_digit())
        .filter(|t| !t.is_empty())
        .filter_map(|t| t.parse().ok())
        .collect();
    match nums[..] {
        [bodies, vertices, facets, level] => Some(Header {
            bodies,
            vertices,
            facets,
            level,
            corners: None,
        }),
        [bodies, vertices, facets, level, c] => Some(Header {
            bodies,
            vertices,
            facets,
            level,
            corners: Some(c),
        }),
        _ => None,
    }
}

/// The whole BVM mesh stored in a JSON file, if it stores one: the file itself a serialised
/// [`BvmMesh`], or its `mesh` field (a BVM checkpoint, or a pipeline result whose collapses changed
/// the topology). None for a JSON that holds only a VM shell (a pipeline result without `mesh`:
/// [`crate::shell::io::read_json`] reads its VM shell).
pub fn read_json(path: &Path) -> Result<Option<BvmMesh>, ImportError> {
    let v = read_json_value(path)?;
    let candidate = if v.get("facets").is_some() {
        Some(&v)
    } else {
        v.get("mesh").filter(|m| !m.is_null())
    };
    let Some(m) = candidate else {
        return Ok(None);
    };
    let mesh: BvmMesh = serde_json::from_value(m.clone()).map_err(|e| ImportError {
        path: path.to_path_buf(),
        line: None,
        message: format!("its mesh is not a bubbly BVM mesh: {e}"),
    })?;
    let nv = mesh.x.len() / 3;
    let bad = mesh.x.len() != 3 * nv
        || mesh.x.iter().any(|v| !v.is_finite())
        || mesh.interior_of.len() != nv
        || mesh
            .facets
            .iter()
            .any(|f| f.v.iter().any(|&v| v >= nv) || f.poly >= mesh.polygons.len())
        || mesh
            .polygons
            .iter()
            .any(|p| p.bodies.iter().flatten().any(|&b| b >= mesh.bodies.len()));
    if bad {
        return Err(ImportError {
            path: path.to_path_buf(),
            line: None,
            message: "its mesh is inconsistent (indices out of range or non-finite positions)"
                .into(),
        });
    }
    Ok(Some(mesh))
}

/// The VM shell of a mesh's corners: corner vertices 0..2M (apical j, basal M + j), each cell's
/// corners from its basal polygon; tensions the mesh's (each cell's apical and basal polygon, Γ_l
/// of the first lateral polygon). Fails for a mesh whose corners are not in that layout (e.g.
/// after collapses merged corners).
pub fn shell_of_mesh(mesh: &BvmMesh, path: &Path) -> Result<Shell, ImportError> {
    let err = |message: String| ImportError {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let m = mesh.n_corners;
    let n = mesh.n_cells();
    let mut cells: Vec<Option<Vec<usize>>> = vec![None; n];
    let mut tensions = vec![(1.0, 1.0); n];
    let mut gamma_l = None;
    for p in &mesh.polygons {
        let Some(c) = p.cells[0] else { continue };
        match p.kind {
            FaceKind::Basal => {
                if p.corners.iter().any(|&v| v < m || v >= 2 * m) {
                    return Err(err(format!(
                        "cell {c}'s basal corners are not the mesh's basal corner vertices {m}..{}: \
                         its corners cannot be read as a VM shell",
                        2 * m
                    )));
                }
                cells[c] = Some(p.corners.iter().map(|&v| v - m).collect());
                tensions[c].1 = p.tension;
            }
            FaceKind::Apical => tensions[c].0 = p.tension,
            FaceKind::Lateral => {
                gamma_l.get_or_insert(p.tension);
            }
        }
    }
    let cells: Vec<Vec<usize>> = cells
        .into_iter()
        .enumerate()
        .map(|(c, p)| p.ok_or_else(|| err(format!("cell {c} has no basal polygon"))))
        .collect::<Result<_, _>>()?;
    let mut shell = Shell::from_cells(cells, mesh.x[..6 * m].to_vec(), 1.0, 1.0)
        .map_err(|e| err(format!("its corners are not a closed VM shell: {e}")))?;
    for (c, &(a, b)) in tensions.iter().enumerate() {
        shell
            .set_cell_tensions(c, a, b)
            .map_err(|e| err(e.to_string()))?;
    }
    shell.gamma_l = gamma_l.unwrap_or(1.0);
    Ok(shell)
}
