//! Readers: a shell brought in from a file.
//!
//! - [`read_fe`]: a Surface Evolver datafile of a closed monolayer (bodies = cells, facets with
//!   tensions): what `bubbly shell --fe` writes for the VM (fans around pinned or free centres) and
//!   for the BVM (any refinement level, curved), and what OrganoidChaste's
//!   `MonolayerVertexMeshSurfaceEvolverWriter` writes (polygonal faces, tab-separated, `color`,
//!   `facetype`/`faceid` attributes, `fixed` marks, an optional lumen body without `volume`).
//!   The general part is [`read_monolayer`], which rebuilds the interface polygons and the
//!   apical/basal corner pairing; `crate::bvm::io` builds its triangulated mesh from the same.
//! - [`read_vtp`]: bubbly's own VM `.vtp` (`bubbly shell --vtp`): one polygon per apical, basal and
//!   lateral face with `cell_id` and `face_type`. A BVM `.vtp` (triangles with `body_out`,
//!   `body_in`, `tension`) is a mesh: [`parse_complex_vtp`] and [`parse_monolayer_vtp`] read it.
//! - [`parse_complex_fe`], [`parse_complex_vtp`]: any closed monolayer as a [`Complex`] (its
//!   interfaces and triangles, no VM corner pairing): a BVM mesh whose collapses merged corners or
//!   contracted a face away, or whose scutoid splits made apical and basal neighbours differ.
//! - [`read_json`]: a JSON file that carries the shell's topology: a pipeline result (the figures'
//!   cache files, `shell_cells` + `vm.x`) or a BVM checkpoint (`--checkpoint`). The summaries
//!   `bubbly shell --json` prints carry no topology or positions and are refused with that reason.
//! - [`read_cell_tensions`]: a CSV of per-cell tensions (cell id, Γ_a, Γ_b);
//!   [`read_cell_attributes`]: a CSV with a header naming any of Γ_a, Γ_b, κ_if and flatness per cell.
//!
//! Every error is an [`ImportError`] naming the file and, where one line is at fault, that line.
//!
//! What a .fe reader takes from the file: the vertices, the faces (a face of k > 3 edges is a
//! polygon and becomes a fan around a new point at its corners' mean, as Evolver itself does), the
//! bodies and their `volume`s, and each face's `tension` (`density` is its synonym; 1 if absent).
//! Quantities, method instances, constraints, `fixed` marks, colours and the `read` section are
//! ignored. Bodies are cells in file order (cell c = the c-th body that is not the lumen); the
//! lumen is the one body none of whose faces is free (every cell has a free, basal face), and it is
//! dropped if it states no `volume`. Cell volumes are bubbly's unit: if the stated (or, when none
//! is stated, the geometric) mean cell volume V̄ is not 1, every position is scaled by V̄^(−1/3)
//! ([`Monolayer::scale`]).

use crate::geom::{V3, add, cross, dot, scale as vscale, sub};
use crate::shell::mesh::Shell;
use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// A file that could not be read as a shell: the file, the line at fault (1-based) if one is, and
/// what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportError {
    pub path: PathBuf,
    pub line: Option<usize>,
    pub message: String,
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.path.display(), self.message),
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

impl std::error::Error for ImportError {}

type Result<T> = std::result::Result<T, ImportError>;

#[derive(Clone, Copy)]
struct Ctx<'a> {
    path: &'a Path,
}

impl Ctx<'_> {
    fn at(&self, line: usize, message: impl Into<String>) -> ImportError {
        ImportError {
            path: self.path.to_path_buf(),
            line: Some(line),
            message: message.into(),
        }
    }
    fn whole(&self, message: impl Into<String>) -> ImportError {
        ImportError {
            path: self.path.to_path_buf(),
            line: None,
            message: message.into(),
        }
    }
}

/// The file's text, with the error naming the path.
pub fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| ImportError {
        path: path.to_path_buf(),
        line: None,
        message: format!("cannot read: {e}"),
    })
}

// ------------------------------------------------------------------------------------------------
// Surface Evolver datafile: the syntax

/// One element line of a datafile: its id, its other tokens, and where it starts.
#[derive(Debug, Clone)]
struct Element {
    id: i64,
    tokens: Vec<String>,
    line: usize,
}

/// The element sections of a datafile.
#[derive(Debug, Default)]
struct FeSections {
    vertices: Vec<Element>,
    edges: Vec<Element>,
    faces: Vec<Element>,
    bodies: Vec<Element>,
}

/// Logical lines (comments removed, `\` continuations joined) with the number of their first line.
fn logical_lines(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut in_block = false;
    let mut pending: Option<(usize, String)> = None;
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let mut s = String::new();
        let mut rest = raw;
        loop {
            if in_block {
                match rest.find("*/") {
                    Some(p) => {
                        in_block = false;
                        rest = &rest[p + 2..];
                    }
                    None => break,
                }
            } else {
                let lc = rest.find("//");
                let bc = rest.find("/*");
                match (lc, bc) {
                    (Some(l), Some(b)) if b < l => {
                        s.push_str(&rest[..b]);
                        s.push(' ');
                        in_block = true;
                        rest = &rest[b + 2..];
                    }
                    (None, Some(b)) => {
                        s.push_str(&rest[..b]);
                        s.push(' ');
                        in_block = true;
                        rest = &rest[b + 2..];
                    }
                    (Some(l), _) => {
                        s.push_str(&rest[..l]);
                        break;
                    }
                    (None, None) => {
                        s.push_str(rest);
                        break;
                    }
                }
            }
        }
        let trimmed = s.trim_end();
        let (body, cont) = match trimmed.strip_suffix('\\') {
            Some(b) => (b.to_string(), true),
            None => (trimmed.to_string(), false),
        };
        let (start, mut acc) = pending.take().unwrap_or((n, String::new()));
        acc.push(' ');
        acc.push_str(&body);
        if cont {
            pending = Some((start, acc));
        } else if !acc.trim().is_empty() {
            out.push((start, acc));
        }
    }
    if let Some((start, acc)) = pending.filter(|(_, a)| !a.trim().is_empty()) {
        out.push((start, acc));
    }
    out
}

fn parse_sections(ctx: &Ctx<'_>, text: &str) -> Result<FeSections> {
    #[derive(PartialEq, Clone, Copy)]
    enum Sec {
        Header,
        Vertices,
        Edges,
        Faces,
        Bodies,
    }
    let mut sec = Sec::Header;
    let mut out = FeSections::default();
    for (line, l) in logical_lines(text) {
        let tokens: Vec<String> = l.split_whitespace().map(str::to_string).collect();
        let Some(first) = tokens.first() else {
            continue;
        };
        let key = first.to_ascii_lowercase();
        let next = match key.as_str() {
            "vertices" => Some(Sec::Vertices),
            "edges" => Some(Sec::Edges),
            "faces" | "facets" => Some(Sec::Faces),
            "bodies" => Some(Sec::Bodies),
            "read" => break,
            _ => None,
        };
        if let Some(n) = next {
            if tokens.len() > 1 {
                return Err(ctx.at(line, format!("unexpected text after '{first}'")));
            }
            sec = n;
            continue;
        }
        if sec == Sec::Header {
            match key.as_str() {
                "string" => {
                    return Err(ctx.at(
                        line,
                        "a string-model (2D) datafile is not a 3D cell monolayer",
                    ));
                }
                "space_dimension" if tokens.get(1).map(String::as_str) != Some("3") => {
                    return Err(ctx.at(line, "only space_dimension 3 is a cell monolayer"));
                }
                "#include" => {
                    return Err(ctx.at(line, "#include is not supported: inline the file"));
                }
                _ => {}
            }
            continue;
        }
        let id: i64 = first.parse().map_err(|_| {
            ctx.at(
                line,
                format!("expected an element number at the start of the line, got '{first}'"),
            )
        })?;
        let el = Element {
            id,
            tokens: tokens[1..].to_vec(),
            line,
        };
        match sec {
            Sec::Vertices => out.vertices.push(el),
            Sec::Edges => out.edges.push(el),
            Sec::Faces => out.faces.push(el),
            Sec::Bodies => out.bodies.push(el),
            Sec::Header => unreachable!(),
        }
    }
    if out.vertices.is_empty() {
        return Err(
            ctx.whole("no 'vertices' section: not a Surface Evolver datafile of a cell monolayer")
        );
    }
    for (name, v) in [
        ("edges", &out.edges),
        ("faces", &out.faces),
        ("bodies", &out.bodies),
    ] {
        if v.is_empty() {
            return Err(ctx.whole(format!(
                "no '{name}' section (or it is empty): a cell monolayer needs vertices, edges, faces and bodies"
            )));
        }
    }
    Ok(out)
}

fn number(ctx: &Ctx<'_>, line: usize, what: &str, tok: Option<&String>) -> Result<f64> {
    let t = tok.ok_or_else(|| ctx.at(line, format!("missing {what}")))?;
    let v: f64 = t
        .parse()
        .map_err(|_| ctx.at(line, format!("{what} '{t}' is not a number")))?;
    if !v.is_finite() {
        return Err(ctx.at(line, format!("{what} {t} is not finite")));
    }
    Ok(v)
}

/// Leading signed integers of `tokens`, and the index of the first token that is not one.
fn leading_ints(tokens: &[String]) -> (Vec<i64>, usize) {
    let mut v = Vec::new();
    for (i, t) in tokens.iter().enumerate() {
        match t.parse::<i64>() {
            Ok(n) => v.push(n),
            Err(_) => return (v, i),
        }
    }
    (v, tokens.len())
}

/// The value after keyword `key` (case-insensitive) among `tokens`, if the keyword is there.
fn keyword_value(
    ctx: &Ctx<'_>,
    line: usize,
    tokens: &[String],
    keys: &[&str],
) -> Result<Option<f64>> {
    for (i, t) in tokens.iter().enumerate() {
        let lower = t.to_ascii_lowercase();
        if keys.contains(&lower.as_str()) {
            return number(ctx, line, &lower, tokens.get(i + 1)).map(Some);
        }
    }
    Ok(None)
}

// ------------------------------------------------------------------------------------------------
// The monolayer rebuilt from a triangulated surface with bodies

/// Which interface of the monolayer a polygon is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// Inner (luminal) face of a cell.
    Apical,
    /// Outer face of a cell.
    Basal,
    /// Face between two neighbouring cells.
    Lateral,
}

/// One interface polygon of an imported monolayer.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedPolygon {
    pub kind: Interface,
    /// Its cell (and for a lateral face the neighbour: the triangles are outward for `cells[0]`).
    pub cells: [Option<usize>; 2],
    /// Corner vertices (new numbering) in boundary order, outward for `cells[0]`.
    pub corners: Vec<usize>,
    pub tension: f64,
    /// Flat (a BVM mesh's VM face, [`crate::bvm::mesh::Polygon::flat`]): every triangle of it
    /// carries bubbly's `bubbly_flat 1` (.fe) or `flat` = 1 (.vtp).
    pub flat: bool,
    /// Line of the file where its first face is defined.
    pub line: usize,
}

/// A closed monolayer read from a file: the corner structure of a VM shell plus the whole
/// triangulation (what a BVM mesh needs).
#[derive(Debug, Clone, PartialEq)]
pub struct Monolayer {
    /// Number of VM corners M: vertex j < M is corner j's apical vertex, M + j its basal one.
    pub n_corners: usize,
    /// Corners of each cell, counter-clockwise seen from outside ([`Shell::cells`]).
    pub cells: Vec<Vec<usize>>,
    /// Every vertex's position (corners first, as above, then the other points in file order),
    /// scaled by [`Self::scale`].
    pub x: Vec<f64>,
    /// Triangles (vertices outward for their polygon's `cells[0]`) and their polygon.
    pub triangles: Vec<([usize; 3], usize)>,
    /// Each cell's apical polygon at 2c, basal at 2c + 1, then the lateral ones.
    pub polygons: Vec<ImportedPolygon>,
    /// Target volume of the lumen body (scaled), if the file has one with a `volume`.
    pub lumen_volume: Option<f64>,
    /// Refinement level L when every polygon is a refined fan (4^L triangles per corner), else
    /// None (a triangulation of its own).
    pub level: Option<usize>,
    /// Whether this is a VM configuration: level 0 and every polygon's one interior point at its
    /// corners' mean (or a polygon that is a single triangle).
    pub flat: bool,
    /// The factor every position was multiplied by so that the mean cell volume is 1.
    pub scale: f64,
}

impl Monolayer {
    pub fn n_cells(&self) -> usize {
        self.cells.len()
    }

    /// The VM shell of the corners (its positions are the first 6M of [`Self::x`]), with the
    /// file's tensions: each cell's apical and basal polygon tension, and Γ_l, which must be the
    /// same on every lateral face (the VM has one lateral tension).
    pub fn shell(&self, path: &Path) -> Result<Shell> {
        let ctx = Ctx { path };
        let m = self.n_corners;
        let mut shell = Shell::from_cells(self.cells.clone(), self.x[..6 * m].to_vec(), 1.0, 1.0)
            .map_err(|e| ctx.whole(format!("not a closed cell monolayer: {e}")))?;
        for c in 0..self.n_cells() {
            let (a, b) = (&self.polygons[2 * c], &self.polygons[2 * c + 1]);
            shell
                .set_cell_tensions(c, a.tension, b.tension)
                .map_err(|e| ctx.at(a.line, e.to_string()))?;
        }
        let mut gl: Option<(f64, usize)> = None;
        for p in &self.polygons[2 * self.n_cells()..] {
            match gl {
                None => gl = Some((p.tension, p.line)),
                Some((t, l)) if (p.tension - t).abs() > 1e-12 * t.abs().max(1.0) => {
                    return Err(ctx.at(
                        p.line,
                        format!(
                            "lateral tension {} differs from {t} (line {l}): the VM has one lateral tension",
                            p.tension
                        ),
                    ));
                }
                _ => {}
            }
        }
        shell.gamma_l = gl.map_or(1.0, |g| g.0);
        shell.target_volume = 1.0;
        Ok(shell)
    }
}

/// A triangle of the surface as read: vertices (file indices, outward for `out`), its two bodies,
/// tension and line.
struct Tri {
    v: [usize; 3],
    out: Option<usize>,
    inn: Option<usize>,
    tension: f64,
    flat: bool,
    line: usize,
}

struct Dsu(Vec<usize>);

impl Dsu {
    fn find(&mut self, a: usize) -> usize {
        let mut r = a;
        while self.0[r] != r {
            r = self.0[r];
        }
        let mut a = a;
        while self.0[a] != r {
            let n = self.0[a];
            self.0[a] = r;
            a = n;
        }
        r
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.0[ra.max(rb)] = ra.min(rb);
        }
    }
}

/// Read a Surface Evolver datafile as a [`Monolayer`] (see the module docs for what is read).
pub fn read_monolayer(path: &Path) -> Result<Monolayer> {
    let text = read_text(path)?;
    parse_monolayer(path, &text)
}

/// [`read_monolayer`] of a datafile's text (`path` only names it in errors). The steps below run
/// in this order, each refusing what it cannot take with the line to blame.
pub fn parse_monolayer(path: &Path, text: &str) -> Result<Monolayer> {
    let ctx = Ctx { path };
    let sec = parse_sections(&ctx, text)?;
    let o = fe_oriented(&ctx, &sec)?;
    monolayer_of(&ctx, &|v| vname(&sec, v), &o)
}

/// bubbly's BVM `.vtp` read as a [`Monolayer`] (what [`parse_monolayer`] rebuilds from a
/// datafile, from the `.vtp`'s triangles and bodies; [`parse_complex_vtp`] for the arrays).
pub fn parse_monolayer_vtp(path: &Path, text: &str) -> Result<Monolayer> {
    let ctx = Ctx { path };
    let (o, _) = vtp_oriented(&ctx, text)?;
    monolayer_of(&ctx, &|v| format!("point {v}"), &o)
}

/// The monolayer of an oriented surface: interfaces, apical and basal faces, corner pairing.
fn monolayer_of(ctx: &Ctx<'_>, name: &dyn Fn(usize) -> String, o: &Oriented) -> Result<Monolayer> {
    let ctx = *ctx;
    let Oriented {
        surf,
        bodies,
        lumen,
        n_cells,
        cell_line,
        keep_lumen,
        sig,
    } = &o;
    let (n_cells, keep_lumen, lumen) = (*n_cells, *keep_lumen, *lumen);
    let (pos, tris) = (&surf.pos, &surf.tris);
    let (comps, tri_comp) = interfaces(&ctx, name, tris, sig)?;
    let comp_tension = interface_tensions(&ctx, tris, &comps)?;
    let sides = cell_sides(&ctx, pos, tris, &comps, sig, n_cells, cell_line)?;
    let (loops, comp_verts) = boundary_loops(&ctx, tris, &comps)?;
    // The corners: the points where four or more interfaces meet.
    let mut n_interfaces = vec![0usize; pos.len()];
    for lp in &loops {
        for &v in lp {
            n_interfaces[v] += 1;
        }
    }
    let corners: Vec<Vec<usize>> = loops
        .iter()
        .map(|lp| {
            lp.iter()
                .copied()
                .filter(|&v| n_interfaces[v] >= 4)
                .collect()
        })
        .collect();
    let (new_ix, m, nv) = pair_corners(&ctx, name, pos.len(), tris, &comps, &corners, &sides)?;
    let cells = cell_cycles(&ctx, &corners, &sides, &new_ix, m, cell_line)?;
    let s = volume_scale(&ctx, tris, pos, bodies, lumen, n_cells)?;
    let mut x = vec![0.0; 3 * nv];
    for v in 0..pos.len() {
        if new_ix[v] != usize::MAX {
            for k in 0..3 {
                x[3 * new_ix[v] + k] = if s == 1.0 { pos[v][k] } else { s * pos[v][k] };
            }
        }
    }
    let (polygons, poly_of_comp) = polygons(
        &ctx,
        tris,
        &comps,
        sig,
        &corners,
        sides,
        &new_ix,
        &comp_tension,
    )?;
    let triangles: Vec<([usize; 3], usize)> = tris
        .iter()
        .enumerate()
        .map(|(t, tri)| (tri.v.map(|v| new_ix[v]), poly_of_comp[tri_comp[t]]))
        .collect();
    Ok(Monolayer {
        n_corners: m,
        cells,
        x,
        triangles,
        polygons,
        lumen_volume: if keep_lumen {
            lumen.and_then(|l| bodies.volume[l]).map(|v| v * s * s * s)
        } else {
            None
        },
        level: level(&comps, &corners),
        flat: flat(pos, &comps, &comp_verts, &loops, &corners),
        scale: s,
    })
}

/// A surface with its bodies, each triangle turned outward for the cell it bounds: what both
/// readers of a monolayer ([`parse_monolayer`], [`parse_complex_fe`], [`parse_complex_vtp`])
/// start from.
struct Oriented {
    surf: Surface,
    bodies: Bodies,
    lumen: Option<usize>,
    n_cells: usize,
    /// Each cell's body line (for errors).
    cell_line: Vec<usize>,
    /// Whether the lumen is kept as a body (it states a volume).
    keep_lumen: bool,
    /// Per triangle: the cell it is outward for and what is on its other side.
    sig: Vec<(usize, Other)>,
}

/// A datafile's surface and bodies, oriented.
fn fe_oriented(ctx: &Ctx<'_>, sec: &FeSections) -> Result<Oriented> {
    let (vid, pos) = read_vertices(ctx, sec)?;
    let edges = read_edges(ctx, sec, &vid)?;
    let surf = read_faces(ctx, sec, &edges, pos)?;
    let bodies = read_bodies(ctx, sec, &surf)?;
    oriented(ctx, surf, bodies)
}

/// Find the lumen, number the cells (the other bodies in file order) and orient every triangle.
fn oriented(ctx: &Ctx<'_>, mut surf: Surface, bodies: Bodies) -> Result<Oriented> {
    let lumen = find_lumen(ctx, &bodies)?;
    let nb = bodies.volume.len();
    let mut cell_of = vec![None; nb];
    let mut n_cells = 0;
    for (b, c) in cell_of.iter_mut().enumerate() {
        if Some(b) != lumen {
            *c = Some(n_cells);
            n_cells += 1;
        }
    }
    let cell_line: Vec<usize> = (0..nb)
        .filter(|&b| Some(b) != lumen)
        .map(|b| bodies.line[b])
        .collect();
    let keep_lumen = lumen.is_some_and(|l| bodies.volume[l].is_some());
    let sig = orient_faces(ctx, &mut surf, &bodies, lumen, keep_lumen, &cell_of)?;
    Ok(Oriented {
        surf,
        bodies,
        lumen,
        n_cells,
        cell_line,
        keep_lumen,
        sig,
    })
}

/// The surface as read: positions (the file's vertices, then a centre per face of more than three
/// edges), triangles (polygons as fans around their corner mean), and per face its triangles and
/// line.
struct Surface {
    pos: Vec<V3>,
    tris: Vec<Tri>,
    face_ix: HashMap<i64, usize>,
    face_tris: Vec<Vec<usize>>,
    face_line: Vec<usize>,
}

/// The bodies as read: per face the body on each side, per body its stated volume, line and faces.
struct Bodies {
    side: Vec<[Option<usize>; 2]>,
    volume: Vec<Option<f64>>,
    line: Vec<usize>,
    faces: Vec<Vec<usize>>,
}

/// What is on the other side of a cell's face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Other {
    Free,
    Lumen,
    Cell(usize),
}

/// Per cell its apical and basal interface, and the lateral interfaces.
struct CellSides {
    apical: Vec<usize>,
    basal: Vec<usize>,
    laterals: Vec<usize>,
}

/// A point's name in errors: the file's vertex number, or a face centre.
fn vname(sec: &FeSections, v: usize) -> String {
    match sec.vertices.get(v) {
        Some(e) => format!("vertex {}", e.id),
        None => "a face's centre point".to_string(),
    }
}

fn read_vertices(ctx: &Ctx<'_>, sec: &FeSections) -> Result<(HashMap<i64, usize>, Vec<V3>)> {
    let mut vid: HashMap<i64, usize> = HashMap::new();
    let mut pos: Vec<V3> = Vec::new();
    for el in &sec.vertices {
        let mut p = [0.0; 3];
        for (k, name) in ["x", "y", "z"].iter().enumerate() {
            p[k] = number(
                ctx,
                el.line,
                &format!("vertex {} coordinate {name}", el.id),
                el.tokens.get(k),
            )?;
        }
        if vid.insert(el.id, pos.len()).is_some() {
            return Err(ctx.at(el.line, format!("vertex {} is defined twice", el.id)));
        }
        pos.push(p);
    }
    Ok((vid, pos))
}

fn read_edges(
    ctx: &Ctx<'_>,
    sec: &FeSections,
    vid: &HashMap<i64, usize>,
) -> Result<HashMap<i64, ([usize; 2], usize)>> {
    let mut edges: HashMap<i64, ([usize; 2], usize)> = HashMap::new();
    for el in &sec.edges {
        let (ends, _) = leading_ints(&el.tokens);
        if ends.len() < 2 {
            return Err(ctx.at(el.line, format!("edge {} needs two vertex numbers", el.id)));
        }
        let mut v = [0; 2];
        for k in 0..2 {
            v[k] = *vid.get(&ends[k]).ok_or_else(|| {
                ctx.at(
                    el.line,
                    format!(
                        "edge {} names vertex {}, which is not defined",
                        el.id, ends[k]
                    ),
                )
            })?;
        }
        if v[0] == v[1] {
            return Err(ctx.at(el.line, format!("edge {} joins a vertex to itself", el.id)));
        }
        if edges.insert(el.id, (v, el.line)).is_some() {
            return Err(ctx.at(el.line, format!("edge {} is defined twice", el.id)));
        }
    }
    Ok(edges)
}

fn read_faces(
    ctx: &Ctx<'_>,
    sec: &FeSections,
    edges: &HashMap<i64, ([usize; 2], usize)>,
    mut pos: Vec<V3>,
) -> Result<Surface> {
    let mut face_ix: HashMap<i64, usize> = HashMap::new();
    let mut face_tris: Vec<Vec<usize>> = Vec::new();
    let mut face_line: Vec<usize> = Vec::new();
    let mut tris: Vec<Tri> = Vec::new();
    for el in &sec.faces {
        let (es, rest) = leading_ints(&el.tokens);
        if es.len() < 3 {
            return Err(ctx.at(
                el.line,
                format!("face {} needs at least three edges", el.id),
            ));
        }
        let tension = keyword_value(ctx, el.line, &el.tokens[rest..], &["tension", "density"])?
            .unwrap_or(1.0);
        if tension < 0.0 {
            return Err(ctx.at(
                el.line,
                format!("face {} has a negative tension {tension}", el.id),
            ));
        }
        let flat = keyword_value(ctx, el.line, &el.tokens[rest..], &["bubbly_flat"])?
            .is_some_and(|f| f != 0.0);
        let mut loop_v = Vec::with_capacity(es.len());
        let mut heads = Vec::with_capacity(es.len());
        for &e in &es {
            let (ends, _) = *edges.get(&e.abs()).ok_or_else(|| {
                ctx.at(
                    el.line,
                    format!(
                        "face {} names edge {}, which is not defined",
                        el.id,
                        e.abs()
                    ),
                )
            })?;
            let (t, h) = if e > 0 {
                (ends[0], ends[1])
            } else {
                (ends[1], ends[0])
            };
            loop_v.push(t);
            heads.push(h);
        }
        for i in 0..es.len() {
            if heads[i] != loop_v[(i + 1) % es.len()] {
                return Err(ctx.at(
                    el.line,
                    format!(
                        "face {}: edge {} does not end where edge {} starts (the edges must form a closed loop)",
                        el.id,
                        es[i],
                        es[(i + 1) % es.len()]
                    ),
                ));
            }
        }
        if face_ix.insert(el.id, face_tris.len()).is_some() {
            return Err(ctx.at(el.line, format!("face {} is defined twice", el.id)));
        }
        let mut mine = Vec::new();
        if loop_v.len() == 3 {
            mine.push(tris.len());
            tris.push(Tri {
                v: [loop_v[0], loop_v[1], loop_v[2]],
                out: None,
                inn: None,
                tension,
                flat,
                line: el.line,
            });
        } else {
            let k = loop_v.len() as f64;
            let mut m = [0.0; 3];
            for &v in &loop_v {
                m = add(m, vscale(pos[v], 1.0 / k));
            }
            let c = pos.len();
            pos.push(m);
            for i in 0..loop_v.len() {
                mine.push(tris.len());
                tris.push(Tri {
                    v: [c, loop_v[i], loop_v[(i + 1) % loop_v.len()]],
                    out: None,
                    inn: None,
                    tension,
                    flat,
                    line: el.line,
                });
            }
        }
        face_tris.push(mine);
        face_line.push(el.line);
    }
    Ok(Surface {
        pos,
        tris,
        face_ix,
        face_tris,
        face_line,
    })
}

/// Which side of each face the bodies are on; every face bounds one.
fn read_bodies(ctx: &Ctx<'_>, sec: &FeSections, surf: &Surface) -> Result<Bodies> {
    let (face_ix, face_line) = (&surf.face_ix, &surf.face_line);
    let nf = surf.face_tris.len();
    let mut side: Vec<[Option<usize>; 2]> = vec![[None; 2]; nf];
    let mut body_volume: Vec<Option<f64>> = Vec::new();
    let mut body_line: Vec<usize> = Vec::new();
    let mut body_faces: Vec<Vec<usize>> = Vec::new();
    let mut body_ids: HashMap<i64, usize> = HashMap::new();
    for el in &sec.bodies {
        let b = body_volume.len();
        if body_ids.insert(el.id, b).is_some() {
            return Err(ctx.at(el.line, format!("body {} is defined twice", el.id)));
        }
        let (fs, rest) = leading_ints(&el.tokens);
        if fs.is_empty() {
            return Err(ctx.at(el.line, format!("body {} lists no faces", el.id)));
        }
        let vol = keyword_value(ctx, el.line, &el.tokens[rest..], &["volume"])?;
        if let Some(v) = vol.filter(|&v| v <= 0.0) {
            return Err(ctx.at(
                el.line,
                format!("body {} has volume {v}: a cell's volume must be > 0", el.id),
            ));
        }
        let mut mine = Vec::with_capacity(fs.len());
        for &f in &fs {
            let fi = *face_ix.get(&f.abs()).ok_or_else(|| {
                ctx.at(
                    el.line,
                    format!(
                        "body {} names face {}, which is not defined",
                        el.id,
                        f.abs()
                    ),
                )
            })?;
            let s = usize::from(f < 0);
            if let Some(other) = side[fi][s] {
                return Err(ctx.at(
                    el.line,
                    format!(
                        "face {} bounds body {} and body {} from the same side",
                        f.abs(),
                        sec.bodies[other].id,
                        el.id
                    ),
                ));
            }
            if side[fi][1 - s] == Some(b) {
                return Err(ctx.at(
                    el.line,
                    format!("body {} lists face {} with both signs", el.id, f.abs()),
                ));
            }
            side[fi][s] = Some(b);
            mine.push(fi);
        }
        body_volume.push(vol);
        body_line.push(el.line);
        body_faces.push(mine);
    }
    for fi in 0..nf {
        if side[fi] == [None, None] {
            return Err(ctx.at(
                face_line[fi],
                "this face bounds no body: a monolayer's every face bounds a cell",
            ));
        }
    }
    Ok(Bodies {
        side,
        volume: body_volume,
        line: body_line,
        faces: body_faces,
    })
}

/// The lumen: the one body without a free face (None: no such body).
fn find_lumen(ctx: &Ctx<'_>, bodies: &Bodies) -> Result<Option<usize>> {
    let (side, body_line, body_faces) = (&bodies.side, &bodies.line, &bodies.faces);
    let nb = bodies.volume.len();
    let enclosed: Vec<usize> = (0..nb)
        .filter(|&b| {
            body_faces[b]
                .iter()
                .all(|&f| side[f][0].is_some() && side[f][1].is_some())
        })
        .collect();
    if enclosed.len() > 1 {
        return Err(ctx.at(
            body_line[enclosed[1]],
            format!(
                "this body and the one at line {} have no free face: a monolayer has one lumen and cells with an outer face",
                body_line[enclosed[0]]
            ),
        ));
    }
    Ok(enclosed.first().copied())
}

/// Each face's (cell it is outward for, other side), per triangle; its triangles turned so that
/// they are outward for that cell.
fn orient_faces(
    ctx: &Ctx<'_>,
    surf: &mut Surface,
    bodies: &Bodies,
    lumen: Option<usize>,
    keep_lumen: bool,
    cell_of: &[Option<usize>],
) -> Result<Vec<(usize, Other)>> {
    let (tris, face_tris, face_line) = (&mut surf.tris, &surf.face_tris, &surf.face_line);
    let (nf, side) = (face_tris.len(), &bodies.side);
    let mut sig: Vec<(usize, Other)> = vec![(0, Other::Free); tris.len()];
    for fi in 0..nf {
        let as_side = |b: Option<usize>| match b {
            None => Other::Free,
            Some(b) if Some(b) == lumen => {
                if keep_lumen {
                    Other::Lumen
                } else {
                    Other::Free
                }
            }
            Some(b) => Other::Cell(cell_of[b].unwrap()),
        };
        let (o, i) = (as_side(side[fi][0]), as_side(side[fi][1]));
        let (c0, other, flip) = match (o, i) {
            (Other::Cell(a), Other::Cell(b)) if a < b => (a, Other::Cell(b), false),
            (Other::Cell(a), Other::Cell(b)) => (b, Other::Cell(a), true),
            (Other::Cell(a), x) => (a, x, false),
            (x, Other::Cell(b)) => (b, x, true),
            _ => {
                return Err(ctx.at(
                    face_line[fi],
                    "this face bounds no cell (only the lumen or nothing)",
                ));
            }
        };
        for &t in &face_tris[fi] {
            if flip {
                tris[t].v.swap(1, 2);
            }
            tris[t].out = Some(c0);
            tris[t].inn = match other {
                Other::Cell(d) => Some(d),
                _ => None,
            };
        }
        for &t in &face_tris[fi] {
            sig[t] = (c0, other);
        }
    }
    Ok(sig)
}

/// Interface polygons: triangles of one signature joined across edges only they share. Returns
/// the components' triangles and each triangle's component.
fn interfaces(
    ctx: &Ctx<'_>,
    name: &dyn Fn(usize) -> String,
    tris: &[Tri],
    sig: &[(usize, Other)],
) -> Result<(Vec<Vec<usize>>, Vec<usize>)> {
    let nt = tris.len();
    let ekey = |a: usize, b: usize| (a.min(b), a.max(b));
    let mut edge_tris: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
    for (t, tri) in tris.iter().enumerate() {
        for k in 0..3 {
            edge_tris
                .entry(ekey(tri.v[k], tri.v[(k + 1) % 3]))
                .or_default()
                .push(t);
        }
    }
    let mut dsu = Dsu((0..nt).collect());
    for ts in edge_tris.values() {
        if ts.len() == 2 && sig[ts[0]] == sig[ts[1]] {
            dsu.union(ts[0], ts[1]);
        }
    }
    for (&(a, b), ts) in &edge_tris {
        if ts.len() < 2 {
            return Err(ctx.at(
                tris[ts[0]].line,
                format!(
                    "the edge between {} and {} belongs to this face only: the surface is not closed",
                    name(a),
                    name(b)
                ),
            ));
        }
    }
    let mut comp_of_root: HashMap<usize, usize> = HashMap::new();
    let mut comps: Vec<Vec<usize>> = Vec::new();
    let mut tri_comp = vec![0; nt];
    for (t, tc) in tri_comp.iter_mut().enumerate() {
        let r = dsu.find(t);
        let c = *comp_of_root.entry(r).or_insert_with(|| {
            comps.push(Vec::new());
            comps.len() - 1
        });
        comps[c].push(t);
        *tc = c;
    }
    Ok((comps, tri_comp))
}

/// Each component's tension (one per interface).
fn interface_tensions(ctx: &Ctx<'_>, tris: &[Tri], comps: &[Vec<usize>]) -> Result<Vec<f64>> {
    let mut comp_tension = Vec::with_capacity(comps.len());
    for ts in comps {
        let t0 = tris[ts[0]].tension;
        for &t in ts {
            if (tris[t].tension - t0).abs() > 1e-12 * t0.abs().max(1.0) {
                return Err(ctx.at(
                    tris[t].line,
                    format!(
                        "tension {} differs from {t0} (line {}) on the same interface",
                        tris[t].tension, tris[ts[0]].line
                    ),
                ));
            }
        }
        comp_tension.push(t0);
    }
    Ok(comp_tension)
}

/// Apical and basal faces of each cell (against the lumen, or by orientation about the centre),
/// and the lateral ones.
fn cell_sides(
    ctx: &Ctx<'_>,
    pos: &[V3],
    tris: &[Tri],
    comps: &[Vec<usize>],
    sig: &[(usize, Other)],
    n_cells: usize,
    cell_line: &[usize],
) -> Result<CellSides> {
    let centre = {
        let mut m = [0.0; 3];
        for p in pos {
            m = add(m, vscale(*p, 1.0 / pos.len() as f64));
        }
        m
    };
    let mut apical = vec![None; n_cells];
    let mut basal = vec![None; n_cells];
    let mut singles: Vec<Vec<usize>> = vec![Vec::new(); n_cells];
    let mut laterals = Vec::new();
    for (ci, ts) in comps.iter().enumerate() {
        let (c, other) = sig[ts[0]];
        match other {
            Other::Cell(_) => laterals.push(ci),
            Other::Lumen => {
                if apical[c].replace(ci).is_some() {
                    return Err(ctx.at(
                        cell_line[c],
                        "this cell meets the lumen in two separate faces",
                    ));
                }
            }
            Other::Free => singles[c].push(ci),
        }
    }
    for c in 0..n_cells {
        let need = if apical[c].is_some() { 1 } else { 2 };
        if singles[c].len() != need {
            return Err(ctx.at(
                cell_line[c],
                format!(
                    "this cell has {} faces not shared with another cell; a monolayer cell has {need} (apical and basal{})",
                    singles[c].len(),
                    if need == 1 { ", the apical one against the lumen" } else { "" }
                ),
            ));
        }
        if need == 1 {
            basal[c] = Some(singles[c][0]);
        } else {
            // Outward for the cell: the basal face points away from the shell's centre, the apical
            // one toward it.
            let score = |ci: usize| outward_score(pos, tris, &comps[ci], centre);
            let (s0, s1) = (score(singles[c][0]), score(singles[c][1]));
            let (a, b) = if s0 < s1 {
                (singles[c][0], singles[c][1])
            } else {
                (singles[c][1], singles[c][0])
            };
            apical[c] = Some(a);
            basal[c] = Some(b);
        }
    }
    // Every cell has both by now (or the loop above returned).
    Ok(CellSides {
        apical: apical.into_iter().map(Option::unwrap).collect(),
        basal: basal.into_iter().map(Option::unwrap).collect(),
        laterals,
    })
}

/// How far an interface faces away from `centre`: Σ over its triangles of (outward normal ×
/// 2 area) · (centroid − centre); the basal face of a cell scores higher than its apical one.
fn outward_score(pos: &[V3], tris: &[Tri], comp: &[usize], centre: V3) -> f64 {
    comp.iter()
        .map(|&t| {
            let p = tris[t].v.map(|v| pos[v]);
            let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            let g = vscale(add(add(p[0], p[1]), p[2]), 1.0 / 3.0);
            dot(n, sub(g, centre))
        })
        .sum()
}

/// The order of lateral interfaces: by their cells, then the line of their first triangle.
fn lateral_order(tris: &[Tri], sig: &[(usize, Other)], comp: &[usize]) -> (usize, usize, usize) {
    let (c, o) = sig[comp[0]];
    let d = match o {
        Other::Cell(d) => d,
        _ => 0,
    };
    (c, d, tris[comp[0]].line)
}

/// Each component's boundary loop (it must be a disc) and its points.
fn boundary_loops(
    ctx: &Ctx<'_>,
    tris: &[Tri],
    comps: &[Vec<usize>],
) -> Result<(Vec<Vec<usize>>, Vec<Vec<usize>>)> {
    let ncomp = comps.len();
    let mut loops: Vec<Vec<usize>> = Vec::with_capacity(ncomp);
    let mut comp_verts: Vec<Vec<usize>> = Vec::with_capacity(ncomp);
    for ts in comps {
        let mut directed: HashMap<(usize, usize), usize> = HashMap::new();
        for &t in ts {
            let v = tris[t].v;
            for k in 0..3 {
                *directed.entry((v[k], v[(k + 1) % 3])).or_default() += 1;
            }
        }
        let mut next: HashMap<usize, usize> = HashMap::new();
        for (&(a, b), &n) in &directed {
            if n > 1 {
                return Err(ctx.at(
                    tris[ts[0]].line,
                    "two triangles of one interface run along an edge the same way: inconsistent orientation",
                ));
            }
            if !directed.contains_key(&(b, a)) && next.insert(a, b).is_some() {
                return Err(ctx.at(
                    tris[ts[0]].line,
                    "an interface's boundary passes through one point twice (it is not a disc)",
                ));
            }
        }
        let Some(&start) = next.keys().min() else {
            return Err(ctx.at(
                tris[ts[0]].line,
                "an interface has no boundary (a closed surface)",
            ));
        };
        let mut lp = vec![start];
        let mut v = next[&start];
        while v != start {
            lp.push(v);
            v = *next
                .get(&v)
                .ok_or_else(|| ctx.at(tris[ts[0]].line, "an interface's boundary is not closed"))?;
            if lp.len() > next.len() {
                break;
            }
        }
        if lp.len() != next.len() {
            return Err(ctx.at(
                tris[ts[0]].line,
                "an interface's boundary has more than one loop (it is not a disc)",
            ));
        }
        let mut vs: Vec<usize> = ts.iter().flat_map(|&t| tris[t].v).collect();
        vs.sort_unstable();
        vs.dedup();
        comp_verts.push(vs);
        loops.push(lp);
    }
    Ok((loops, comp_verts))
}

/// Apical–basal pairing of corners along the lateral faces, and the new numbering: apical corner
/// j, its basal partner M + j, then the other points in use. Returns (numbering, M, points).
fn pair_corners(
    ctx: &Ctx<'_>,
    name: &dyn Fn(usize) -> String,
    n_pos: usize,
    tris: &[Tri],
    comps: &[Vec<usize>],
    corners: &[Vec<usize>],
    sides: &CellSides,
) -> Result<(Vec<usize>, usize, usize)> {
    let n_cells = sides.apical.len();
    let mut is_apical = vec![false; n_pos];
    let mut is_basal = vec![false; n_pos];
    for c in 0..n_cells {
        for &v in &corners[sides.apical[c]] {
            is_apical[v] = true;
        }
        for &v in &corners[sides.basal[c]] {
            is_basal[v] = true;
        }
    }
    for v in 0..n_pos {
        if is_apical[v] && is_basal[v] {
            return Err(ctx.whole(format!(
                "{} is a corner of an apical and of a basal face: not a monolayer of prism-like cells",
                name(v)
            )));
        }
    }
    let mut partner: HashMap<usize, usize> = HashMap::new();
    let mut partner_b: HashMap<usize, usize> = HashMap::new();
    for &ci in &sides.laterals {
        let cs = &corners[ci];
        let k = cs.len();
        for i in 0..k {
            let (u, w) = (cs[i], cs[(i + 1) % k]);
            let pair = if is_apical[u] && is_basal[w] {
                Some((u, w))
            } else if is_basal[u] && is_apical[w] {
                Some((w, u))
            } else {
                None
            };
            if let Some((a, b)) = pair {
                let line = tris[comps[ci][0]].line;
                if *partner.entry(a).or_insert(b) != b || *partner_b.entry(b).or_insert(a) != a {
                    return Err(ctx.at(
                        line,
                        "an apical corner is joined to two basal corners (or the reverse): not a monolayer of prism-like cells",
                    ));
                }
            }
        }
    }
    let mut apical_corners: Vec<usize> = (0..n_pos).filter(|&v| is_apical[v]).collect();
    apical_corners.sort_unstable();
    let m = apical_corners.len();
    let n_basal = is_basal.iter().filter(|&&b| b).count();
    if partner.len() != m || n_basal != m {
        return Err(ctx.whole(format!(
            "{m} apical corners, {n_basal} basal corners and {} lateral junctions between them: every apical corner needs one basal partner",
            partner.len()
        )));
    }
    let mut new_ix = vec![usize::MAX; n_pos];
    for (j, &a) in apical_corners.iter().enumerate() {
        new_ix[a] = j;
        new_ix[partner[&a]] = m + j;
    }
    let mut used = vec![false; n_pos];
    for t in tris {
        for &v in &t.v {
            used[v] = true;
        }
    }
    let mut nv = 2 * m;
    for v in 0..n_pos {
        if used[v] && new_ix[v] == usize::MAX {
            new_ix[v] = nv;
            nv += 1;
        }
    }
    Ok((new_ix, m, nv))
}

/// Cells' corner cycles from the basal faces; the apical faces must run the other way.
fn cell_cycles(
    ctx: &Ctx<'_>,
    corners: &[Vec<usize>],
    sides: &CellSides,
    new_ix: &[usize],
    m: usize,
    cell_line: &[usize],
) -> Result<Vec<Vec<usize>>> {
    let n_cells = sides.apical.len();
    let mut cells = Vec::with_capacity(n_cells);
    for c in 0..n_cells {
        let b: Vec<usize> = corners[sides.basal[c]]
            .iter()
            .map(|&v| new_ix[v] - m)
            .collect();
        let a: Vec<usize> = corners[sides.apical[c]]
            .iter()
            .rev()
            .map(|&v| new_ix[v])
            .collect();
        let same_cycle = a.len() == b.len()
            && !b.is_empty()
            && b.iter()
                .position(|&j| j == a[0])
                .is_some_and(|s| (0..a.len()).all(|i| a[i] == b[(s + i) % b.len()]));
        if !same_cycle {
            return Err(ctx.at(
                cell_line[c],
                "this cell's apical and basal faces do not have matching corners: not a prism-like cell",
            ));
        }
        if b.len() < 3 {
            return Err(ctx.at(cell_line[c], "this cell has fewer than three corners"));
        }
        cells.push(b);
    }
    Ok(cells)
}

/// The length scale that makes the cells' mean volume 1: from the stated volumes, else measured.
fn volume_scale(
    ctx: &Ctx<'_>,
    tris: &[Tri],
    pos: &[V3],
    bodies: &Bodies,
    lumen: Option<usize>,
    n_cells: usize,
) -> Result<f64> {
    let (nb, body_volume) = (bodies.volume.len(), &bodies.volume);
    let stated: Vec<f64> = (0..nb)
        .filter(|&b| Some(b) != lumen)
        .filter_map(|b| body_volume[b])
        .collect();
    let mean_volume = if !stated.is_empty() {
        stated.iter().sum::<f64>() / stated.len() as f64
    } else {
        let mut v = vec![0.0; n_cells];
        for t in tris {
            let p = t.v.map(|i| pos[i]);
            let v6 = dot(p[0], cross(p[1], p[2])) / 6.0;
            if let Some(c) = t.out {
                v[c] += v6;
            }
            if let Some(d) = t.inn {
                v[d] -= v6;
            }
        }
        let mean = v.iter().sum::<f64>() / n_cells.max(1) as f64;
        if mean.is_nan() || mean <= 0.0 {
            return Err(ctx.whole(format!(
                "the cells' mean volume is {mean}: the faces are oriented inward (bodies must list a face with + where it points out of the body)"
            )));
        }
        mean
    };
    Ok(if (mean_volume - 1.0).abs() <= 1e-12 {
        1.0
    } else {
        mean_volume.powf(-1.0 / 3.0)
    })
}

/// Polygons: apical 2c, basal 2c + 1, then the laterals by their cells. Returns them and each
/// component's polygon.
#[allow(clippy::too_many_arguments)]
fn polygons(
    ctx: &Ctx<'_>,
    tris: &[Tri],
    comps: &[Vec<usize>],
    sig: &[(usize, Other)],
    corners: &[Vec<usize>],
    sides: CellSides,
    new_ix: &[usize],
    comp_tension: &[f64],
) -> Result<(Vec<ImportedPolygon>, Vec<usize>)> {
    let CellSides {
        apical,
        basal,
        mut laterals,
    } = sides;
    let (n_cells, ncomp) = (apical.len(), comps.len());
    laterals.sort_by_key(|&ci| lateral_order(tris, sig, &comps[ci]));
    let mut order: Vec<(usize, Interface)> = Vec::new();
    for c in 0..n_cells {
        order.push((apical[c], Interface::Apical));
        order.push((basal[c], Interface::Basal));
    }
    for &ci in &laterals {
        order.push((ci, Interface::Lateral));
    }
    let mut poly_of_comp = vec![0; ncomp];
    let mut polygons = Vec::with_capacity(order.len());
    for (pi, &(ci, kind)) in order.iter().enumerate() {
        poly_of_comp[ci] = pi;
        let (c, o) = sig[comps[ci][0]];
        let corners: Vec<usize> = corners[ci].iter().map(|&v| new_ix[v]).collect();
        if corners.len() < 3 {
            return Err(ctx.at(
                tris[comps[ci][0]].line,
                "an interface has fewer than three corners",
            ));
        }
        polygons.push(ImportedPolygon {
            kind,
            cells: [
                Some(c),
                match o {
                    Other::Cell(d) => Some(d),
                    _ => None,
                },
            ],
            corners,
            tension: comp_tension[ci],
            flat: comps[ci].iter().all(|&t| tris[t].flat),
            line: tris[comps[ci][0]].line,
        });
    }
    Ok((polygons, poly_of_comp))
}

/// The refinement level: every interface has (its corners) × 4^level triangles (None: no one level).
fn level(comps: &[Vec<usize>], corners: &[Vec<usize>]) -> Option<usize> {
    let mut level: Option<usize> = None;
    let mut consistent = true;
    for (ci, ts) in comps.iter().enumerate() {
        let k = corners[ci].len();
        let (mut l, mut n) = (0usize, k);
        while n < ts.len() {
            n *= 4;
            l += 1;
        }
        if n != ts.len() || level.is_some_and(|l0| l0 != l) {
            consistent = false;
            break;
        }
        level = Some(l);
    }
    if !consistent {
        level = None;
    }
    level
}

/// Every interface is one triangle, or a fan around a point at its corners' mean (a VM file).
fn flat(
    pos: &[V3],
    comps: &[Vec<usize>],
    comp_verts: &[Vec<usize>],
    loops: &[Vec<usize>],
    corners: &[Vec<usize>],
) -> bool {
    let span = pos
        .iter()
        .flat_map(|p| p.iter())
        .fold(0.0f64, |a, v| a.max(v.abs()))
        .max(1e-300);
    comps.iter().enumerate().all(|(ci, ts)| {
        let inner: Vec<usize> = comp_verts[ci]
            .iter()
            .copied()
            .filter(|v| !loops[ci].contains(v))
            .collect();
        if ts.len() == 1 && inner.is_empty() {
            return true;
        }
        let cs = &corners[ci];
        if inner.len() != 1 || ts.len() != cs.len() || cs.len() != loops[ci].len() {
            return false;
        }
        let k = cs.len() as f64;
        let mut mean = [0.0; 3];
        for &v in cs {
            mean = add(mean, vscale(pos[v], 1.0 / k));
        }
        let d = sub(pos[inner[0]], mean);
        dot(d, d).sqrt() <= 1e-12 * span
    })
}

// ------------------------------------------------------------------------------------------------
// A cell complex: a closed monolayer whose topology is no longer a VM shell's

/// A closed cell complex read from a file: its interface polygons and their triangles, without the
/// apical–basal corner pairing of a [`Monolayer`]. What a BVM mesh is once collapses merged corners,
/// a cell's face was contracted away or scutoid splits made apical and basal neighbours differ.
#[derive(Debug, Clone, PartialEq)]
pub struct Complex {
    pub n_cells: usize,
    /// The corners (points where four or more interfaces meet) are the first `n_corners` points,
    /// in file order; then the other points, in file order.
    pub n_corners: usize,
    /// Every point's position, scaled by [`Self::scale`].
    pub x: Vec<f64>,
    /// Triangles (vertices outward for their polygon's `cells[0]`) and their polygon.
    pub triangles: Vec<([usize; 3], usize)>,
    /// Per cell its apical polygon (if it has one) then its basal one (if it has one); then the
    /// lateral ones by their cells.
    pub polygons: Vec<ImportedPolygon>,
    /// Target volume of the lumen body (scaled), if the file has one with a volume.
    pub lumen_volume: Option<f64>,
    /// Refinement level as the file states it (bubbly's `.vtp` field `level`) or, failing that, as
    /// counted from refined fans (None: neither).
    pub level: Option<usize>,
    /// The factor every position was multiplied by so that the mean cell volume is 1.
    pub scale: f64,
}

/// A Surface Evolver datafile's text as a [`Complex`] (what is read: the module docs).
/// `stated_corners`: the number of corners the writer states (bubbly's header): then the points
/// keep the file's order and the first that many are the corners, as in the mesh that was
/// written (so the mesh reads back exactly, its corner set too).
pub fn parse_complex_fe(path: &Path, text: &str, stated_corners: Option<usize>) -> Result<Complex> {
    let ctx = Ctx { path };
    let sec = parse_sections(&ctx, text)?;
    let o = fe_oriented(&ctx, &sec)?;
    complex_of(&ctx, &|v| vname(&sec, v), &o, stated_corners)
}

/// The interfaces of an oriented surface as polygons: corners where four or more interfaces meet
/// (a VM corner, a merged one, a scutoid's vertex inside the layer); a cell's face against the
/// lumen is apical; of two free faces the one facing the shell's centre is apical, a lone free
/// face is basal if it faces away from the centre.
fn complex_of(
    ctx: &Ctx<'_>,
    name: &dyn Fn(usize) -> String,
    o: &Oriented,
    stated_corners: Option<usize>,
) -> Result<Complex> {
    let (pos, tris, sig, n_cells) = (&o.surf.pos, &o.surf.tris, &o.sig, o.n_cells);
    let (comps, tri_comp) = interfaces(ctx, name, tris, sig)?;
    let comp_tension = interface_tensions(ctx, tris, &comps)?;
    let (loops, _) = boundary_loops(ctx, tris, &comps)?;
    let mut used = vec![false; pos.len()];
    for t in tris {
        for &v in &t.v {
            used[v] = true;
        }
    }
    if let Some(n) = stated_corners.filter(|&n| n > pos.len() || used.iter().any(|&u| !u)) {
        return Err(ctx.whole(format!(
            "the file states {n} corners of {} points, and every point is used by a triangle; it does not hold",
            pos.len()
        )));
    }
    // A polygon's corner: a point of its boundary where the junction turns, i.e. where the two
    // boundary edges at it are shared by different sets of interfaces (a junction line keeps its
    // interfaces from corner to corner), and the points the writer states are corners (a merged
    // VM corner can be left inside one junction line).
    let ekey = |a: usize, b: usize| (a.min(b), a.max(b));
    let mut edge_comps: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
    for (ci, lp) in loops.iter().enumerate() {
        for i in 0..lp.len() {
            edge_comps
                .entry(ekey(lp[i], lp[(i + 1) % lp.len()]))
                .or_default()
                .push(ci);
        }
    }
    for cs in edge_comps.values_mut() {
        cs.sort_unstable();
    }
    let stated = |v: usize| stated_corners.is_some_and(|n| v < n);
    let loop_corners: Vec<Vec<usize>> = loops
        .iter()
        .map(|lp| {
            let k = lp.len();
            (0..k)
                .filter(|&i| {
                    let (a, v, b) = (lp[(i + k - 1) % k], lp[i], lp[(i + 1) % k]);
                    stated(v) || edge_comps[&ekey(a, v)] != edge_comps[&ekey(v, b)]
                })
                .map(|i| lp[i])
                .collect()
        })
        .collect();
    let mut is_corner = vec![false; pos.len()];
    for &v in loop_corners.iter().flatten() {
        is_corner[v] = true;
    }
    let is_corner = |v: usize| is_corner[v];
    let mut new_ix = vec![usize::MAX; pos.len()];
    let mut k = 0;
    let n_corners = if let Some(n) = stated_corners {
        for (v, ix) in new_ix.iter_mut().enumerate() {
            *ix = v;
        }
        k = pos.len();
        n
    } else {
        for corners_pass in [true, false] {
            for v in 0..pos.len() {
                if used[v] && is_corner(v) == corners_pass {
                    new_ix[v] = k;
                    k += 1;
                }
            }
        }
        (0..pos.len()).filter(|&v| used[v] && is_corner(v)).count()
    };
    let s = volume_scale(ctx, tris, pos, &o.bodies, o.lumen, n_cells)?;
    let mut x = vec![0.0; 3 * k];
    for v in (0..pos.len()).filter(|&v| used[v]) {
        for d in 0..3 {
            x[3 * new_ix[v] + d] = if s == 1.0 { pos[v][d] } else { s * pos[v][d] };
        }
    }
    // Which free interface is which: as `cell_sides` tells a cell's two apart (the basal one
    // points away from the centre), and the same test for a cell left with one.
    let centre = {
        let n = used.iter().filter(|&&u| u).count().max(1) as f64;
        (0..pos.len())
            .filter(|&v| used[v])
            .fold([0.0; 3], |m, v| add(m, vscale(pos[v], 1.0 / n)))
    };
    let score = |ci: usize| outward_score(pos, tris, &comps[ci], centre);
    let mut kind = vec![Interface::Lateral; comps.len()];
    let mut free: Vec<Vec<usize>> = vec![Vec::new(); n_cells];
    let mut luminal: Vec<Vec<usize>> = vec![Vec::new(); n_cells];
    for (ci, ts) in comps.iter().enumerate() {
        let (c, other) = sig[ts[0]];
        match other {
            Other::Cell(_) => {}
            Other::Lumen => {
                kind[ci] = Interface::Apical;
                luminal[c].push(ci);
            }
            Other::Free => free[c].push(ci),
        }
    }
    for c in 0..n_cells {
        if luminal[c].len() > 1 {
            return Err(ctx.at(
                o.cell_line[c],
                "this cell meets the lumen in two separate faces",
            ));
        }
        match (free[c].as_slice(), luminal[c].is_empty()) {
            ([], _) => {}
            (&[b], false) => kind[b] = Interface::Basal,
            (&[f], true) => {
                kind[f] = if score(f) > 0.0 {
                    Interface::Basal
                } else {
                    Interface::Apical
                }
            }
            (&[f, g], true) => {
                let (a, b) = if score(f) < score(g) { (f, g) } else { (g, f) };
                kind[a] = Interface::Apical;
                kind[b] = Interface::Basal;
            }
            _ => {
                return Err(ctx.at(
                    o.cell_line[c],
                    format!(
                        "this cell has {} faces not shared with another cell; a monolayer cell has at most {} (apical and basal{})",
                        free[c].len(),
                        if luminal[c].is_empty() { 2 } else { 1 },
                        if luminal[c].is_empty() { "" } else { ", the apical one against the lumen" }
                    ),
                ));
            }
        }
    }
    let corners_of = |ci: usize| -> Vec<usize> { loop_corners[ci].clone() };
    // Polygon order: each cell's apical, then basal, then the laterals by (cell, neighbour, line).
    let mut order: Vec<usize> = Vec::with_capacity(comps.len());
    for c in 0..n_cells {
        for want in [Interface::Apical, Interface::Basal] {
            order.extend(
                (0..comps.len()).filter(|&ci| sig[comps[ci][0]].0 == c && kind[ci] == want),
            );
        }
    }
    let mut laterals: Vec<usize> = (0..comps.len())
        .filter(|&ci| kind[ci] == Interface::Lateral)
        .collect();
    laterals.sort_by_key(|&ci| lateral_order(tris, sig, &comps[ci]));
    order.extend(laterals);
    let mut poly_of_comp = vec![0; comps.len()];
    let mut polygons = Vec::with_capacity(order.len());
    for (pi, &ci) in order.iter().enumerate() {
        poly_of_comp[ci] = pi;
        let (c, other) = sig[comps[ci][0]];
        let corners: Vec<usize> = corners_of(ci).iter().map(|&v| new_ix[v]).collect();
        if corners.len() < 3 {
            return Err(ctx.at(
                tris[comps[ci][0]].line,
                format!(
                    "an interface has {} corners (points where four or more interfaces meet); a polygon needs three",
                    corners.len()
                ),
            ));
        }
        polygons.push(ImportedPolygon {
            kind: kind[ci],
            cells: [
                Some(c),
                match other {
                    Other::Cell(d) => Some(d),
                    _ => None,
                },
            ],
            corners,
            tension: comp_tension[ci],
            flat: comps[ci].iter().all(|&t| tris[t].flat),
            line: tris[comps[ci][0]].line,
        });
    }
    let triangles = tris
        .iter()
        .enumerate()
        .map(|(t, tri)| (tri.v.map(|v| new_ix[v]), poly_of_comp[tri_comp[t]]))
        .collect();
    let corners: Vec<Vec<usize>> = (0..comps.len()).map(corners_of).collect();
    Ok(Complex {
        n_cells,
        n_corners,
        x,
        triangles,
        polygons,
        lumen_volume: if o.keep_lumen {
            o.lumen
                .and_then(|l| o.bodies.volume[l])
                .map(|v| v * s * s * s)
        } else {
            None
        },
        level: level(&comps, &corners),
        scale: s,
    })
}

/// bubbly's BVM `.vtp` (`bubbly shell --model bvm --vtp`) as a [`Complex`]: its triangles with
/// `body_out`, `body_in` and `tension`, and the field data `level`, `n_corners` (as
/// [`parse_complex_fe`]'s stated corners) and `lumen_volume`. Bodies are numbered as the mesh
/// numbers them (cells, then the lumen); every cell's target volume is 1.
pub fn parse_complex_vtp(path: &Path, text: &str) -> Result<Complex> {
    let ctx = Ctx { path };
    let (o, arrays) = vtp_oriented(&ctx, text)?;
    let need = "bubbly's BVM .vtp has Points, connectivity, offsets, body_out, body_in, tension";
    let field = |name: &str| -> Result<Option<usize>> {
        if !arrays.contains_key(name) {
            return Ok(None);
        }
        let (l, line) = vtp_ints(&ctx, &arrays, name, need)?[0];
        usize::try_from(l)
            .map(Some)
            .map_err(|_| ctx.at(line, format!("{name} {l} is negative")))
    };
    let mut cx = complex_of(&ctx, &|v| format!("point {v}"), &o, field("n_corners")?)?;
    if let Some(l) = field("level")? {
        cx.level = Some(l);
    }
    Ok(cx)
}

/// The triangles and bodies of bubbly's BVM `.vtp`, oriented, and its arrays.
fn vtp_oriented(ctx: &Ctx<'_>, text: &str) -> Result<(Oriented, VtpArrays)> {
    let ctx = *ctx;
    if !text.contains("<VTKFile") || !text.contains("PolyData") {
        return Err(ctx.whole("not a VTK XML PolyData (.vtp) file"));
    }
    let arrays = vtp_arrays(&ctx, text)?;
    let need = "bubbly's BVM .vtp has Points, connectivity, offsets, body_out, body_in, tension";
    let pts = vtp_floats(&ctx, &arrays, "Points", need)?;
    if pts.len() % 3 != 0 || pts.is_empty() {
        return Err(ctx.whole(format!("{} point coordinates: 3 per point", pts.len())));
    }
    let pos: Vec<V3> = pts.chunks(3).map(|c| [c[0].0, c[1].0, c[2].0]).collect();
    let conn = vtp_ints(&ctx, &arrays, "connectivity", need)?;
    let offs = vtp_ints(&ctx, &arrays, "offsets", need)?;
    let out = vtp_ints(&ctx, &arrays, "body_out", need)?;
    let inn = vtp_ints(&ctx, &arrays, "body_in", need)?;
    let tension = vtp_floats(&ctx, &arrays, "tension", need)?;
    // Written only for a mesh with flat faces.
    let flat = arrays
        .contains_key("flat")
        .then(|| vtp_ints(&ctx, &arrays, "flat", need))
        .transpose()?;
    if let Some(f) = flat.as_ref().filter(|f| f.len() != offs.len()) {
        return Err(ctx.whole(format!(
            "{} triangles but {} flat values",
            offs.len(),
            f.len()
        )));
    }
    if [out.len(), inn.len(), tension.len()] != [offs.len(); 3] {
        return Err(ctx.whole(format!(
            "{} triangles but {} body_out, {} body_in and {} tension values",
            offs.len(),
            out.len(),
            inn.len(),
            tension.len()
        )));
    }
    let n_bodies = out.iter().chain(&inn).map(|b| b.0).max().unwrap_or(-1) + 1;
    let body = |(b, l): (i64, usize)| -> Result<Option<usize>> {
        match b {
            -1 => Ok(None),
            b if b >= 0 => Ok(Some(b as usize)),
            _ => Err(ctx.at(
                l,
                format!("body {b}: bubbly writes -1 (none) or a body index"),
            )),
        }
    };
    let mut tris = Vec::with_capacity(offs.len());
    let mut side = Vec::with_capacity(offs.len());
    let mut body_faces: Vec<Vec<usize>> = vec![Vec::new(); n_bodies.max(0) as usize];
    let mut body_line = vec![0; body_faces.len()];
    let mut start = 0usize;
    for (i, &(end, line)) in offs.iter().enumerate() {
        if end != start as i64 + 3 || end as usize > conn.len() {
            return Err(ctx.at(
                line,
                format!("offset {end}: bubbly's BVM .vtp holds triangles (3 points each) within the connectivity"),
            ));
        }
        let mut v = [0usize; 3];
        for (k, &(p, l)) in conn[start..start + 3].iter().enumerate() {
            v[k] = usize::try_from(p)
                .ok()
                .filter(|&p| p < pos.len())
                .ok_or_else(|| ctx.at(l, format!("point {p} out of range (0..{})", pos.len())))?;
        }
        start += 3;
        let t = tension[i].0;
        if t < 0.0 {
            return Err(ctx.at(tension[i].1, format!("negative tension {t}")));
        }
        let s = [body(out[i])?, body(inn[i])?];
        if s == [None, None] || s[0] == s[1] {
            return Err(ctx.at(
                out[i].1,
                "this triangle bounds no body, or one body from both sides",
            ));
        }
        for b in s.into_iter().flatten() {
            if body_faces[b].is_empty() {
                body_line[b] = out[i].1;
            }
            body_faces[b].push(i);
        }
        tris.push(Tri {
            v,
            out: None,
            inn: None,
            tension: t,
            flat: flat.as_ref().is_some_and(|f| f[i].0 != 0),
            line,
        });
        side.push(s);
    }
    if let Some(b) = body_faces.iter().position(|f| f.is_empty()) {
        return Err(ctx.whole(format!("body {b} bounds no triangle")));
    }
    let n = tris.len();
    let lines: Vec<usize> = tris.iter().map(|t| t.line).collect();
    let surf = Surface {
        pos,
        tris,
        face_ix: (0..n).map(|i| (i as i64, i)).collect(),
        face_tris: (0..n).map(|i| vec![i]).collect(),
        face_line: lines,
    };
    let nb = body_faces.len();
    let mut bodies = Bodies {
        side,
        volume: vec![Some(1.0); nb],
        line: body_line,
        faces: body_faces,
    };
    // The lumen states its target in the field data; without one it is dropped (as a .fe lumen
    // without a volume).
    if let Some(l) = find_lumen(&ctx, &bodies)? {
        bodies.volume[l] = match arrays.get("lumen_volume") {
            Some(_) => Some(vtp_floats(&ctx, &arrays, "lumen_volume", need)?[0].0),
            None => None,
        };
    }
    Ok((oriented(&ctx, surf, bodies)?, arrays))
}

/// A `.vtp`'s arrays by name: each value's token and line.
type VtpArrays = HashMap<String, Vec<(String, usize)>>;

/// A `.vtp` array's integers with their lines.
fn vtp_ints(
    ctx: &Ctx<'_>,
    arrays: &VtpArrays,
    name: &str,
    need: &str,
) -> Result<Vec<(i64, usize)>> {
    vtp_array(ctx, arrays, name, need)?
        .iter()
        .map(|(t, l)| {
            t.parse::<i64>()
                .map(|v| (v, *l))
                .map_err(|_| ctx.at(*l, format!("'{t}' in {name} is not an integer")))
        })
        .collect()
}

/// A `.vtp` array's finite numbers with their lines.
fn vtp_floats(
    ctx: &Ctx<'_>,
    arrays: &VtpArrays,
    name: &str,
    need: &str,
) -> Result<Vec<(f64, usize)>> {
    let vals = vtp_array(ctx, arrays, name, need)?;
    if vals.is_empty() {
        return Err(ctx.whole(format!("the '{name}' array is empty")));
    }
    vals.iter()
        .map(|(t, l)| match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok((v, *l)),
            _ => Err(ctx.at(*l, format!("'{t}' in {name} is not a finite number"))),
        })
        .collect()
}

fn vtp_array<'a>(
    ctx: &Ctx<'_>,
    arrays: &'a VtpArrays,
    name: &str,
    need: &str,
) -> Result<&'a Vec<(String, usize)>> {
    arrays
        .get(name)
        .ok_or_else(|| ctx.whole(format!("no '{name}' array ({need})")))
}

/// A VM shell from a Surface Evolver datafile: the corners of [`read_monolayer`]'s monolayer
/// with the file's tensions ([`Monolayer::shell`]); the points inside the faces (fan centres,
/// refinement points of a BVM file) are dropped: the VM puts each face's centre at its corners'
/// mean.
pub fn read_fe(path: &Path) -> Result<Shell> {
    read_monolayer(path)?.shell(path)
}

// ------------------------------------------------------------------------------------------------
// VTK XML PolyData (bubbly's own VM .vtp)

/// The numbers of one `<DataArray>` and the line of each.
fn vtp_arrays(ctx: &Ctx<'_>, text: &str) -> Result<HashMap<String, Vec<(String, usize)>>> {
    let mut out: HashMap<String, Vec<(String, usize)>> = HashMap::new();
    let mut current: Option<(String, usize)> = None;
    let mut in_points = false;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let l = raw.trim();
        if l.starts_with("<Points") {
            in_points = true;
        } else if l.starts_with("</Points") {
            in_points = false;
        }
        if l.starts_with("<DataArray") {
            if l.contains("format=\"binary\"") || l.contains("format=\"appended\"") {
                return Err(ctx.at(
                    line,
                    "binary or appended VTK data is not supported (bubbly writes ASCII)",
                ));
            }
            let name = match l.find("Name=\"") {
                Some(p) => {
                    let rest = &l[p + 6..];
                    rest[..rest.find('"').unwrap_or(rest.len())].to_string()
                }
                None if in_points => "Points".to_string(),
                None => return Err(ctx.at(line, "a DataArray without a Name")),
            };
            out.insert(name.clone(), Vec::new());
            current = Some((name, line));
            continue;
        }
        if l.starts_with("</DataArray") {
            current = None;
            continue;
        }
        if l.starts_with('<') {
            continue;
        }
        if let Some((name, _)) = &current {
            let v = out.get_mut(name).unwrap();
            for t in l.split_whitespace() {
                v.push((t.to_string(), line));
            }
        }
    }
    if let Some((name, line)) = current {
        return Err(ctx.at(line, format!("DataArray '{name}' is not closed")));
    }
    Ok(out)
}

/// A VM shell from bubbly's own `.vtp` (`bubbly shell --vtp` with `--model vm`): apical polygons
/// (face_type 0) over vertices 0..M, basal ones (1) over M..2M, lateral quads (2). A `.vtp` holds
/// no tensions: the shell gets Γ_a = Γ_b = Γ_l = 1 (a run sets its own). A BVM `.vtp` (triangles)
/// is refused here: it is a mesh ([`parse_monolayer_vtp`], [`parse_complex_vtp`]).
pub fn read_vtp(path: &Path) -> Result<Shell> {
    let text = read_text(path)?;
    parse_vtp(path, &text)
}

/// [`read_vtp`] of a file's text.
pub fn parse_vtp(path: &Path, text: &str) -> Result<Shell> {
    let ctx = Ctx { path };
    if !text.contains("<VTKFile") || !text.contains("PolyData") {
        return Err(ctx.whole("not a VTK XML PolyData (.vtp) file"));
    }
    let arrays = vtp_arrays(&ctx, text)?;
    let need =
        "not a bubbly shell .vtp (bubbly writes Points, connectivity, offsets, cell_id, face_type)";
    let ints = |name: &str| vtp_ints(&ctx, &arrays, name, need);
    let pts = vtp_array(&ctx, &arrays, "Points", need)?;
    let mut x = Vec::with_capacity(pts.len());
    for (t, l) in pts {
        let v: f64 = t
            .parse()
            .map_err(|_| ctx.at(*l, format!("point coordinate '{t}' is not a number")))?;
        if !v.is_finite() {
            return Err(ctx.at(*l, format!("point coordinate {t} is not finite")));
        }
        x.push(v);
    }
    if x.len() % 6 != 0 || x.is_empty() {
        return Err(ctx.whole(format!(
            "{} coordinates: a VM shell has 3 per point and as many basal points as apical ones",
            x.len()
        )));
    }
    let m = x.len() / 6;
    let conn = ints("connectivity")?;
    let offs = ints("offsets")?;
    let cid = ints("cell_id")?;
    let ftype = ints("face_type")?;
    if cid.len() != offs.len() || ftype.len() != offs.len() {
        return Err(ctx.whole(format!(
            "{} polygons but {} cell_id and {} face_type values",
            offs.len(),
            cid.len(),
            ftype.len()
        )));
    }
    let mut start = 0usize;
    let n_cells = cid.iter().map(|c| c.0).max().unwrap_or(-1) + 1;
    if n_cells <= 0 {
        return Err(ctx.whole("no cells"));
    }
    let n_cells = n_cells as usize;
    let mut basal: Vec<Option<Vec<usize>>> = vec![None; n_cells];
    let mut apical: Vec<Option<(Vec<usize>, usize)>> = vec![None; n_cells];
    let mut n_lateral = 0;
    for (i, &(end, line)) in offs.iter().enumerate() {
        let end = usize::try_from(end)
            .ok()
            .filter(|&e| e > start && e <= conn.len())
            .ok_or_else(|| {
                ctx.at(
                    line,
                    format!("offset {end} out of order or past the connectivity"),
                )
            })?;
        let mut verts = Vec::with_capacity(end - start);
        for &(v, l) in &conn[start..end] {
            let v = usize::try_from(v)
                .ok()
                .filter(|&v| v < 2 * m)
                .ok_or_else(|| ctx.at(l, format!("point {v} out of range (0..{})", 2 * m)))?;
            verts.push(v);
        }
        start = end;
        let (c, cl) = cid[i];
        let c = usize::try_from(c).map_err(|_| ctx.at(cl, format!("cell_id {c} is negative")))?;
        let (t, tl) = ftype[i];
        match t {
            0 | 1 if verts.len() == 3 && apical[c].is_some() => {
                return Err(ctx.at(
                    tl,
                    "a cell with several apical triangles: this is a BVM .vtp (triangulated), not a VM shell's: bubbly::bvm::io::read_vtp reads it (the CLI's --from-vtp does)",
                ));
            }
            0 => {
                if apical[c].replace((verts, tl)).is_some() {
                    return Err(ctx.at(tl, format!("cell {c} has a second apical polygon")));
                }
            }
            1 => {
                if basal[c].replace(verts).is_some() {
                    return Err(ctx.at(tl, format!("cell {c} has a second basal polygon")));
                }
            }
            2 => n_lateral += 1,
            _ => return Err(ctx.at(tl, format!("face_type {t}: bubbly writes 0, 1 or 2"))),
        }
    }
    let mut cells = Vec::with_capacity(n_cells);
    for c in 0..n_cells {
        let (Some(b), Some((a, al))) = (&basal[c], &apical[c]) else {
            return Err(ctx.whole(format!("cell {c} lacks an apical or a basal polygon")));
        };
        if b.iter().any(|&v| v < m) || a.iter().any(|&v| v >= m) {
            return Err(ctx.at(
                *al,
                format!(
                    "cell {c}: apical polygons must use points 0..{m}, basal ones {m}..{}",
                    2 * m
                ),
            ));
        }
        let corners: Vec<usize> = b.iter().map(|&v| v - m).collect();
        let rev: Vec<usize> = corners.iter().rev().copied().collect();
        if *a != rev {
            return Err(ctx.at(
                *al,
                format!("cell {c}: its apical polygon is not its basal one reversed"),
            ));
        }
        cells.push(corners);
    }
    let shell = Shell::from_cells(cells, x, 1.0, 1.0)
        .map_err(|e| ctx.whole(format!("not a closed cell monolayer: {e}")))?;
    if shell.laterals.len() != n_lateral {
        return Err(ctx.whole(format!(
            "{n_lateral} lateral polygons, but the cells' polygons have {} shared edges",
            shell.laterals.len()
        )));
    }
    Ok(shell)
}

// ------------------------------------------------------------------------------------------------
// JSON

/// The parsed JSON of a file, with the error naming the file and line.
pub fn read_json_value(path: &Path) -> Result<serde_json::Value> {
    let text = read_text(path)?;
    serde_json::from_str(&text).map_err(|e| ImportError {
        path: path.to_path_buf(),
        line: Some(e.line()),
        message: format!("not JSON: {e}"),
    })
}

/// A VM shell from a JSON file that carries one: `shell_cells` (corner cycles) and `vm.x` (the
/// relaxed VM positions), as the pipeline's results (the figures' cache files) and BVM checkpoints
/// hold them; tensions from its `spec` (result) or `inputs` (checkpoint), else 1. The summaries of
/// `bubbly shell --json` carry no topology and are refused with that reason.
pub fn read_json(path: &Path) -> Result<Shell> {
    let v = read_json_value(path)?;
    shell_from_json(path, &v)
}

/// [`read_json`] of parsed JSON.
pub fn shell_from_json(path: &Path, v: &serde_json::Value) -> Result<Shell> {
    let ctx = Ctx { path };
    let cells = v.get("shell_cells");
    let x = v.get("vm").and_then(|s| s.get("x"));
    let (Some(cells), Some(x)) = (cells, x) else {
        let summary =
            v.get("energy").is_some() && v.get("n_cells").is_some() || v.get("result").is_some();
        return Err(ctx.whole(if summary {
            "this is a run summary (bubbly shell --json): it carries no cell topology or positions, \
             so no shell can be rebuilt from it; import the run's --fe or --vtp output, a \
             --checkpoint file or a pipeline result (fig cache) instead"
        } else {
            "no 'shell_cells' and 'vm.x': not a bubbly pipeline result or checkpoint"
        }));
    };
    let cells: Vec<Vec<usize>> = serde_json::from_value(cells.clone())
        .map_err(|e| ctx.whole(format!("'shell_cells' is not a list of corner lists: {e}")))?;
    let x: Vec<f64> = serde_json::from_value(x.clone())
        .map_err(|e| ctx.whole(format!("'vm.x' is not a list of numbers: {e}")))?;
    let spec = v.get("spec").or_else(|| v.get("inputs"));
    let g = |k: &str| {
        spec.and_then(|s| s.get(k))
            .and_then(|g| g.as_f64())
            .unwrap_or(1.0)
    };
    Shell::from_cells(cells, x, g("gamma_a"), g("gamma_b"))
        .map_err(|e| ctx.whole(format!("not a closed cell monolayer: {e}")))
}

// ------------------------------------------------------------------------------------------------
// Per-cell tensions

/// One row of a per-cell tension file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellTension {
    /// bubbly's cell index (0-based: the VTK `cell_id`, the Evolver body number − 1 when the file
    /// has no lumen body before it).
    pub cell: usize,
    pub gamma_a: f64,
    pub gamma_b: f64,
    /// Line of the file.
    pub line: usize,
}

/// Per-cell tensions from a CSV file: `cell,gamma_a,gamma_b` per line (commas or whitespace),
/// an optional header line, `#` comments. Tensions must be finite, ≥ 0 and ≤ 1e6; a cell may be
/// listed once.
pub fn read_cell_tensions(path: &Path) -> Result<Vec<CellTension>> {
    let text = read_text(path)?;
    parse_cell_tensions(path, &text)
}

/// [`read_cell_tensions`] of a file's text.
pub fn parse_cell_tensions(path: &Path, text: &str) -> Result<Vec<CellTension>> {
    let ctx = Ctx { path };
    let mut out: Vec<CellTension> = Vec::new();
    let mut seen: HashMap<usize, usize> = HashMap::new();
    let mut first_data = true;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let l = raw.split('#').next().unwrap_or("").trim();
        if l.is_empty() {
            continue;
        }
        let cols: Vec<&str> = l
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .collect();
        if first_data && cols.first().is_some_and(|c| c.parse::<f64>().is_err()) {
            first_data = false;
            continue; // header
        }
        first_data = false;
        if cols.len() != 3 {
            return Err(ctx.at(
                line,
                format!(
                    "expected 3 columns (cell, gamma_a, gamma_b), got {}",
                    cols.len()
                ),
            ));
        }
        let cell: usize = cols[0].parse().map_err(|_| {
            ctx.at(
                line,
                format!("cell id '{}' is not a non-negative integer", cols[0]),
            )
        })?;
        let mut g = [0.0; 2];
        for (k, name) in ["gamma_a", "gamma_b"].iter().enumerate() {
            let v: f64 = cols[k + 1]
                .parse()
                .map_err(|_| ctx.at(line, format!("{name} '{}' is not a number", cols[k + 1])))?;
            if !(v.is_finite() && (0.0..=1e6).contains(&v)) {
                return Err(ctx.at(
                    line,
                    format!("{name} must be a finite tension in [0, 1e6], got {v}"),
                ));
            }
            g[k] = v;
        }
        if let Some(l0) = seen.insert(cell, line) {
            return Err(ctx.at(
                line,
                format!("cell {cell} is listed twice (first at line {l0})"),
            ));
        }
        out.push(CellTension {
            cell,
            gamma_a: g[0],
            gamma_b: g[1],
            line,
        });
    }
    if out.is_empty() {
        return Err(ctx.whole("no rows: expected lines 'cell,gamma_a,gamma_b'"));
    }
    Ok(out)
}

// ------------------------------------------------------------------------------------------------
// Per-cell attributes

/// What a per-cell attribute file can set for one cell; `None` is the run's default for it (the
/// tissue's or the defect's tension, the class flags' κ_if and flatness).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct CellAttributes {
    /// bubbly's cell index (as in [`CellTension`]).
    pub cell: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_a: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_b: Option<f64>,
    /// The cell's interfacial bending rigidity κ_if (BVM).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kappa_if: Option<f64>,
    /// Whether the cell's faces stay flat, the VM's (BVM).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flat: Option<bool>,
}

impl CellAttributes {
    /// Whether the row sets a tension.
    pub fn has_tension(&self) -> bool {
        self.gamma_a.is_some() || self.gamma_b.is_some()
    }
}

/// One row of a per-cell attribute file, with its line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellAttributeRow {
    pub attrs: CellAttributes,
    pub line: usize,
}

/// The columns an attribute file may have (`cell` is required).
pub const CELL_ATTRIBUTE_COLUMNS: [&str; 5] = ["cell", "gamma_a", "gamma_b", "kappa_if", "flat"];

/// Per-cell attributes from a CSV file: a header row naming the columns (`cell`, and any of
/// [`CELL_ATTRIBUTE_COLUMNS`], in any order), then one row per cell, fields separated by commas,
/// `#` comments. An empty field leaves that attribute at the run's default. Numbers must be finite
/// and ≥ 0, `flat` one of true/false/1/0, a cell listed once. Errors name the line and column.
pub fn read_cell_attributes(path: &Path) -> Result<Vec<CellAttributeRow>> {
    let text = read_text(path)?;
    parse_cell_attributes(path, &text)
}

/// [`read_cell_attributes`] of a file's text.
pub fn parse_cell_attributes(path: &Path, text: &str) -> Result<Vec<CellAttributeRow>> {
    let ctx = Ctx { path };
    let mut lines = text.lines().enumerate().filter_map(|(i, raw)| {
        let l = raw.split('#').next().unwrap_or("").trim();
        (!l.is_empty()).then(|| (i + 1, l.split(',').map(str::trim).collect::<Vec<_>>()))
    });
    let expected = "a header row naming the columns: cell and any of gamma_a, gamma_b, kappa_if, \
                    flat, separated by commas";
    let Some((header_line, header)) = lines.next() else {
        return Err(ctx.whole(format!("empty: expected {expected}")));
    };
    let mut columns: Vec<&str> = Vec::with_capacity(header.len());
    for name in &header {
        if name.parse::<f64>().is_ok() {
            return Err(ctx.at(header_line, format!("expected {expected}, got a data row")));
        }
        if !CELL_ATTRIBUTE_COLUMNS.contains(name) {
            return Err(ctx.at(
                header_line,
                format!("unknown column '{name}': expected {expected}"),
            ));
        }
        if columns.contains(name) {
            return Err(ctx.at(header_line, format!("column {name} is named twice")));
        }
        columns.push(name);
    }
    let Some(cell_col) = columns.iter().position(|&c| c == "cell") else {
        return Err(ctx.at(header_line, "no column 'cell' in the header"));
    };
    let mut out: Vec<CellAttributeRow> = Vec::new();
    let mut seen: HashMap<usize, usize> = HashMap::new();
    for (line, fields) in lines {
        if fields.len() != columns.len() {
            return Err(ctx.at(
                line,
                format!(
                    "expected {} fields (the header's {}), got {}",
                    columns.len(),
                    columns.join(","),
                    fields.len()
                ),
            ));
        }
        let bad = |col: &str, what: String| ctx.at(line, format!("column {col}: {what}"));
        let c = fields[cell_col];
        if c.is_empty() {
            return Err(bad("cell", "empty: every row names its cell".into()));
        }
        let mut a = CellAttributes {
            cell: c.parse().map_err(|_| {
                bad(
                    "cell",
                    format!("'{c}' is not a non-negative integer cell index"),
                )
            })?,
            ..CellAttributes::default()
        };
        for (&col, &f) in columns.iter().zip(&fields) {
            if f.is_empty() || col == "cell" {
                continue;
            }
            let number = || -> Result<f64> {
                let v: f64 = f
                    .parse()
                    .map_err(|_| bad(col, format!("'{f}' is not a number")))?;
                if v.is_finite() && v >= 0.0 {
                    Ok(v)
                } else {
                    Err(bad(col, format!("must be finite and >= 0, got {f}")))
                }
            };
            match col {
                "gamma_a" => a.gamma_a = Some(number()?),
                "gamma_b" => a.gamma_b = Some(number()?),
                "kappa_if" => a.kappa_if = Some(number()?),
                _ => {
                    a.flat = Some(match f.to_ascii_lowercase().as_str() {
                        "true" | "1" => true,
                        "false" | "0" => false,
                        _ => {
                            return Err(bad(col, format!("'{f}' is not true, false, 1 or 0")));
                        }
                    })
                }
            }
        }
        if let Some(l0) = seen.insert(a.cell, line) {
            return Err(bad(
                "cell",
                format!("cell {} is listed twice (first at line {l0})", a.cell),
            ));
        }
        out.push(CellAttributeRow { attrs: a, line });
    }
    if out.is_empty() {
        return Err(ctx.whole("no rows after the header"));
    }
    Ok(out)
}
