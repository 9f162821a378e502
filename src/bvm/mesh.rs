//! Triangulated-surface model of a BVM shell, in the spirit of Surface Evolver: vertices in one flat
//! array, triangles (facets) that each belong to one interface polygon and bound one or two bodies,
//! bodies (cells and an optional lumen) with target volumes, and the junction edges (the polygon
//! edges of the VM) for line tension.
//!
//! Refinement level 0 is the VM shell with every polygon's centre point made free: each apical,
//! basal and lateral polygon becomes a fan of triangles around a new vertex at its corners' mean, so
//! a VM configuration has the same energy and volumes in both models. Each refinement splits every
//! triangle into four at its edge midpoints; the new points are free too, so interfaces can curve.

use crate::shell::Shell;
use std::collections::HashMap;

/// Error of the BVM wing, with the context a user needs.
#[derive(Debug, thiserror::Error)]
pub enum BvmError {
    #[error("invalid BVM input: {0}")]
    Input(String),
    #[error(transparent)]
    Solve(#[from] crate::constrained::SolveError),
    #[error("cannot write {}: {source}", path.display())]
    Io {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("shell error: {0}")]
    Shell(String),
    /// A file that could not be read as a mesh (names the file and line).
    #[error(transparent)]
    Import(#[from] crate::shell::io::ImportError),
}

impl From<crate::geom::WriteError> for BvmError {
    fn from(e: crate::geom::WriteError) -> Self {
        BvmError::Io {
            path: e.path,
            source: e.source,
        }
    }
}

pub type Result<T> = std::result::Result<T, BvmError>;

/// Which interface a polygon is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum FaceKind {
    /// Inner (luminal) face of a cell.
    Apical,
    /// Outer face of a cell.
    Basal,
    /// Face between two neighbouring cells.
    Lateral,
}

/// One interface polygon of the VM: a set of facets with one tension.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Polygon {
    pub kind: FaceKind,
    /// The VM cells it belongs to: `cells[0]` sees the facets' normals pointing outward, `cells[1]`
    /// (lateral faces only) inward.
    pub cells: [Option<usize>; 2],
    /// `bodies[0]`: the body for which the facets are outward-oriented; `bodies[1]`: the body for
    /// which they are inward (a neighbour cell, or the lumen behind an apical face).
    pub bodies: [Option<usize>; 2],
    /// Corner vertices (VM vertices) in boundary order, oriented outward for `bodies[0]`.
    pub corners: Vec<usize>,
    pub tension: f64,
}

/// A triangle: vertex indices (orientation gives the normal) and its polygon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Facet {
    pub v: [usize; 3],
    pub poly: usize,
}

/// What a body is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum BodyKind {
    Cell(usize),
    Lumen,
}

/// A closed region with a fixed volume.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Body {
    pub kind: BodyKind,
    pub target: f64,
}

/// The BVM shell.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BvmMesh {
    /// Positions, `x[3v..3v+3]`. The first `2M` vertices are the VM shell's corner vertices in the
    /// shell's indexing (apical j, basal M + j).
    pub x: Vec<f64>,
    /// Number of VM polygon corners M.
    pub n_corners: usize,
    pub polygons: Vec<Polygon>,
    pub facets: Vec<Facet>,
    /// Cells first (body c is cell c), then the lumen if there is one.
    pub bodies: Vec<Body>,
    /// Junction edges (on VM polygon edges) as vertex pairs, and whether each is basal.
    pub junctions: Vec<([usize; 2], bool)>,
    /// For each vertex: `Some(p)` if it lies inside polygon p (not on a junction): the points that
    /// carry interfacial bending.
    pub interior_of: Vec<Option<usize>>,
    /// Number of refinements applied to the level-0 mesh.
    pub level: usize,
    /// Interfacial bending rigidity κ_if (0: none).
    pub kappa: f64,
    /// Line tension on each basal junction edge (0: none).
    pub line_tension: f64,
}

fn check_nonneg(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(BvmError::Input(format!(
            "{name} must be a finite number >= 0, got {v}"
        )))
    }
}

impl BvmMesh {
    /// Level 0 of the BVM from a VM shell: every polygon a fan around a new free centre vertex at its
    /// corners' mean. Tensions are the shell's per-cell Γ_a, Γ_b and its Γ_l; every cell's target is
    /// the shell's target volume.
    pub fn from_shell(shell: &Shell) -> Result<Self> {
        let m = shell.n_corners;
        if shell.x.len() != 6 * m || shell.n_cells() == 0 {
            return Err(BvmError::Input(format!(
                "shell has {} coordinates for {m} corners",
                shell.x.len()
            )));
        }
        if shell.x.iter().any(|v| !v.is_finite()) {
            return Err(BvmError::Input("shell has non-finite positions".into()));
        }
        let mut polygons = Vec::new();
        for c in 0..shell.n_cells() {
            polygons.push(Polygon {
                kind: FaceKind::Apical,
                cells: [Some(c), None],
                bodies: [Some(c), None],
                corners: shell.apical_face(c),
                tension: shell.gamma_a[c],
            });
            polygons.push(Polygon {
                kind: FaceKind::Basal,
                cells: [Some(c), None],
                bodies: [Some(c), None],
                corners: shell.basal_face(c),
                tension: shell.gamma_b[c],
            });
        }
        for l in &shell.laterals {
            polygons.push(Polygon {
                kind: FaceKind::Lateral,
                cells: [Some(l.cells[0]), Some(l.cells[1])],
                bodies: [Some(l.cells[0]), Some(l.cells[1])],
                corners: shell.lateral_quad(l.corners[0], l.corners[1]).to_vec(),
                tension: shell.gamma_l,
            });
        }
        let bodies = (0..shell.n_cells())
            .map(|c| Body {
                kind: BodyKind::Cell(c),
                target: shell.target_volume,
            })
            .collect();
        Self::from_polygons(shell.x.clone(), m, polygons, bodies)
    }

    /// Level 0 from any polygon complex: positions of the corner vertices, polygons (corners
    /// oriented outward for `bodies[0]`), and bodies. Each polygon becomes a fan around a new free
    /// centre vertex at its corners' mean. Used for single cells and bubble clusters as well.
    pub fn from_polygons(
        x: Vec<f64>,
        n_corners: usize,
        polygons: Vec<Polygon>,
        bodies: Vec<Body>,
    ) -> Result<Self> {
        if x.len() % 3 != 0 || x.iter().any(|v| !v.is_finite()) {
            return Err(BvmError::Input(
                "positions must be finite, three per vertex".into(),
            ));
        }
        let nv0 = x.len() / 3;
        for (pi, p) in polygons.iter().enumerate() {
            check_nonneg("tension", p.tension)?;
            if p.corners.len() < 3 || p.corners.iter().any(|&v| v >= nv0) {
                return Err(BvmError::Input(format!(
                    "polygon {pi} needs >= 3 corners among the {nv0} vertices"
                )));
            }
            if p.bodies.iter().flatten().any(|&b| b >= bodies.len()) {
                return Err(BvmError::Input(format!(
                    "polygon {pi} names a body >= {}",
                    bodies.len()
                )));
            }
        }
        for b in &bodies {
            if !(b.target.is_finite() && b.target > 0.0) {
                return Err(BvmError::Input(format!(
                    "target volumes must be finite and > 0, got {}",
                    b.target
                )));
            }
        }
        let mut x = x;
        let mut facets = Vec::new();
        let mut interior_of = vec![None; nv0];
        let mut junction_set: HashMap<(usize, usize), bool> = HashMap::new();
        for (pi, p) in polygons.iter().enumerate() {
            let k = p.corners.len();
            let mut centre = [0.0; 3];
            for &v in &p.corners {
                for a in 0..3 {
                    centre[a] += x[3 * v + a] / k as f64;
                }
            }
            let cv = x.len() / 3;
            x.extend_from_slice(&centre);
            interior_of.push(Some(pi));
            for i in 0..k {
                let (a, b) = (p.corners[i], p.corners[(i + 1) % k]);
                facets.push(Facet {
                    v: [cv, a, b],
                    poly: pi,
                });
                let key = (a.min(b), a.max(b));
                let basal = p.kind == FaceKind::Basal;
                let e = junction_set.entry(key).or_insert(false);
                *e |= basal;
            }
        }
        let mut junctions: Vec<([usize; 2], bool)> = junction_set
            .into_iter()
            .map(|((a, b), basal)| ([a, b], basal))
            .collect();
        junctions.sort_unstable();
        Ok(Self {
            x,
            n_corners,
            polygons,
            facets,
            bodies,
            junctions,
            interior_of,
            level: 0,
            kappa: 0.0,
            line_tension: 0.0,
        })
    }

    /// Mean facet edge length at x: the scale that caps line-search steps.
    pub fn mean_edge(&self, x: &[f64]) -> f64 {
        let mut s = 0.0;
        for f in &self.facets {
            for k in 0..3 {
                let (a, b) = (f.v[k], f.v[(k + 1) % 3]);
                s += ((x[3 * a] - x[3 * b]).powi(2)
                    + (x[3 * a + 1] - x[3 * b + 1]).powi(2)
                    + (x[3 * a + 2] - x[3 * b + 2]).powi(2))
                .sqrt();
            }
        }
        s / (3 * self.facets.len().max(1)) as f64
    }

    pub fn n_vertices(&self) -> usize {
        self.x.len() / 3
    }

    pub fn n_cells(&self) -> usize {
        self.bodies
            .iter()
            .filter(|b| matches!(b.kind, BodyKind::Cell(_)))
            .count()
    }

    /// Index of the lumen body, if any.
    pub fn lumen(&self) -> Option<usize> {
        self.bodies.iter().position(|b| b.kind == BodyKind::Lumen)
    }

    #[inline]
    pub fn pos(&self, v: usize) -> [f64; 3] {
        [self.x[3 * v], self.x[3 * v + 1], self.x[3 * v + 2]]
    }

    /// The two bodies of a facet (from its polygon): (outward-for, inward-for).
    #[inline]
    pub fn facet_bodies(&self, f: usize) -> [Option<usize>; 2] {
        self.polygons[self.facets[f].poly].bodies
    }

    /// Set the tensions of one cell's apical and basal polygons (e.g. a defect's Γ^(5)).
    pub fn set_cell_tensions(&mut self, cell: usize, gamma_a: f64, gamma_b: f64) -> Result<()> {
        check_nonneg("gamma_a", gamma_a)?;
        check_nonneg("gamma_b", gamma_b)?;
        if cell >= self.n_cells() {
            return Err(BvmError::Input(format!(
                "cell {cell} out of range (n = {})",
                self.n_cells()
            )));
        }
        for p in self.polygons.iter_mut() {
            if p.cells[0] == Some(cell) {
                match p.kind {
                    FaceKind::Apical => p.tension = gamma_a,
                    FaceKind::Basal => p.tension = gamma_b,
                    FaceKind::Lateral => {}
                }
            }
        }
        Ok(())
    }

    pub fn set_kappa(&mut self, kappa: f64) -> Result<()> {
        check_nonneg("bending rigidity kappa_if", kappa)?;
        self.kappa = kappa;
        Ok(())
    }

    pub fn set_line_tension(&mut self, tau: f64) -> Result<()> {
        check_nonneg("line tension", tau)?;
        self.line_tension = tau;
        Ok(())
    }

    /// Neighbour number (corners of the basal polygon) of each cell.
    pub fn neighbours(&self) -> Vec<usize> {
        let mut n = vec![0; self.n_cells()];
        for p in &self.polygons {
            if p.kind == FaceKind::Basal {
                n[p.cells[0].unwrap()] = p.corners.len();
            }
        }
        n
    }

    /// Split every triangle into four at its edge midpoints. Shared edges share their midpoint; a
    /// midpoint of a junction edge stays on the junction (and keeps it basal), one of an interior
    /// edge is interior to that polygon.
    pub fn refine(&mut self) {
        let mut mid: HashMap<(usize, usize), usize> = HashMap::new();
        let junction_kind: HashMap<(usize, usize), bool> = self
            .junctions
            .iter()
            .map(|&([a, b], basal)| ((a.min(b), a.max(b)), basal))
            .collect();
        let mut x = std::mem::take(&mut self.x);
        let mut interior_of = std::mem::take(&mut self.interior_of);
        let mut get = |a: usize, b: usize, poly: usize, x: &mut Vec<f64>| -> usize {
            let key = (a.min(b), a.max(b));
            if let Some(&m) = mid.get(&key) {
                return m;
            }
            let m = x.len() / 3;
            for c in 0..3 {
                let v = 0.5 * (x[3 * a + c] + x[3 * b + c]);
                x.push(v);
            }
            interior_of.push(if junction_kind.contains_key(&key) {
                None
            } else {
                Some(poly)
            });
            mid.insert(key, m);
            m
        };
        let mut facets = Vec::with_capacity(4 * self.facets.len());
        for f in &self.facets {
            let [a, b, c] = f.v;
            let ab = get(a, b, f.poly, &mut x);
            let bc = get(b, c, f.poly, &mut x);
            let ca = get(c, a, f.poly, &mut x);
            for v in [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]] {
                facets.push(Facet { v, poly: f.poly });
            }
        }
        let mut junctions = Vec::with_capacity(2 * self.junctions.len());
        for &([a, b], basal) in &self.junctions {
            let m = mid[&(a.min(b), a.max(b))];
            junctions.push(([a, m], basal));
            junctions.push(([m, b], basal));
        }
        self.x = x;
        self.interior_of = interior_of;
        self.facets = facets;
        self.junctions = junctions;
        self.level += 1;
    }

    /// For each vertex, its neighbours along junction lines (two for a point inside a junction).
    pub fn junction_neighbours(&self) -> Vec<Vec<usize>> {
        let mut nb = vec![Vec::new(); self.n_vertices()];
        for &([a, b], _) in &self.junctions {
            nb[a].push(b);
            nb[b].push(a);
        }
        nb
    }

    /// For each vertex, the facets that contain it (CSR: `offsets`, `facets`).
    pub fn vertex_facets(&self) -> (Vec<usize>, Vec<usize>) {
        let nv = self.n_vertices();
        let mut count = vec![0usize; nv + 1];
        for f in &self.facets {
            for &v in &f.v {
                count[v + 1] += 1;
            }
        }
        for i in 0..nv {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut list = vec![0; count[nv]];
        for (fi, f) in self.facets.iter().enumerate() {
            for &v in &f.v {
                list[fill[v]] = fi;
                fill[v] += 1;
            }
        }
        (count, list)
    }

    /// Vertices of polygon p (corners, junction points and interior points), sorted.
    pub fn polygon_vertices(&self, p: usize) -> Vec<usize> {
        let mut v: Vec<usize> = self
            .facets
            .iter()
            .filter(|f| f.poly == p)
            .flat_map(|f| f.v)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }
}
