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
    /// Flat (the VM's face: a fan around its corners' mean, never refined inside, its edges
    /// straight) instead of curved. See [`Ties`].
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub flat: bool,
    /// Its own interfacial bending rigidity κ_if (None: the mesh's [`BvmMesh::kappa`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kappa: Option<f64>,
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

/// A set of cells named by class or listed: which cells keep flat faces (`--flat`), which carry
/// interfacial bending (`--bending-cells`). Serialised as `"hexagons"` or `{"cells": [0, 7]}`;
/// read from those, from the CLI's text (`"0,7,12"`) and from a bare list (`[0, 7, 12]`, as Python
/// passes one).
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CellSet {
    /// No cell.
    #[default]
    None,
    /// Every cell.
    All,
    /// The cells with six neighbours.
    Hexagons,
    /// The cells with five neighbours.
    Pentagons,
    /// Every cell but the five-neighbour ones (on a Caspar–Klug shell, the hexagons).
    NonPentagons,
    /// These cells, by index.
    Cells(Vec<usize>),
}

impl CellSet {
    pub fn is_none(&self) -> bool {
        *self == CellSet::None
    }

    pub fn is_all(&self) -> bool {
        *self == CellSet::All
    }

    pub fn all() -> Self {
        CellSet::All
    }

    /// Membership of each cell, given each cell's neighbour number; a listed cell out of range is
    /// an error naming it.
    pub fn members(&self, neighbours: &[usize]) -> Result<Vec<bool>> {
        let n = neighbours.len();
        Ok(match self {
            CellSet::None => vec![false; n],
            CellSet::All => vec![true; n],
            CellSet::Hexagons => neighbours.iter().map(|&k| k == 6).collect(),
            CellSet::Pentagons => neighbours.iter().map(|&k| k == 5).collect(),
            CellSet::NonPentagons => neighbours.iter().map(|&k| k != 5).collect(),
            CellSet::Cells(list) => {
                let mut m = vec![false; n];
                for &c in list {
                    if c >= n {
                        return Err(BvmError::Input(format!(
                            "cell {c} out of range (the shell has {n} cells)"
                        )));
                    }
                    m[c] = true;
                }
                m
            }
        })
    }
}

impl std::str::FromStr for CellSet {
    type Err = String;

    /// `none`, `all`, `hexagons`, `pentagons`, `non-pentagons`, or cell indices `3,17,40`.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Ok(match s.trim() {
            "none" => CellSet::None,
            "all" => CellSet::All,
            "hexagons" => CellSet::Hexagons,
            "pentagons" => CellSet::Pentagons,
            "non-pentagons" => CellSet::NonPentagons,
            list => CellSet::Cells(
                list.split(',')
                    .map(|t| t.trim().parse::<usize>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| {
                        format!(
                            "expected none, all, hexagons, pentagons, non-pentagons or cell \
                             indices like 0,7,12, got '{s}'"
                        )
                    })?,
            ),
        })
    }
}

impl<'de> serde::Deserialize<'de> for CellSet {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::{Error, MapAccess, SeqAccess, Visitor};
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = CellSet;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "none, all, hexagons, pentagons, non-pentagons or cell indices like 0,7,12",
                )
            }
            fn visit_str<E: Error>(self, v: &str) -> std::result::Result<CellSet, E> {
                v.parse().map_err(E::custom)
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> std::result::Result<CellSet, A::Error> {
                let mut cells = Vec::new();
                while let Some(c) = a.next_element::<usize>()? {
                    cells.push(c);
                }
                Ok(CellSet::Cells(cells))
            }
            fn visit_map<A: MapAccess<'de>>(
                self,
                mut a: A,
            ) -> std::result::Result<CellSet, A::Error> {
                let Some(key) = a.next_key::<String>()? else {
                    return Err(A::Error::custom("an empty map is not a cell set"));
                };
                if key != "cells" {
                    return Err(A::Error::unknown_field(&key, &["cells"]));
                }
                let cells: Vec<usize> = a.next_value()?;
                if a.next_key::<String>()?.is_some() {
                    return Err(A::Error::custom("a cell set has one key, cells"));
                }
                Ok(CellSet::Cells(cells))
            }
        }
        d.deserialize_any(V)
    }
}

/// The discretisation of a lateral face between a flat cell and a curved one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SharedFace {
    /// Flat: a flat cell's faces are all the VM's, so a bubbly cell among flat ones bulges only
    /// through its apical and basal faces, as the continuum core's lateral faces are flat.
    #[default]
    Flat,
    /// Curved: only faces between flat cells stay flat (their junctions with curved faces stay
    /// straight).
    Curved,
}

impl SharedFace {
    pub fn is_default(&self) -> bool {
        *self == SharedFace::Flat
    }
}

impl std::str::FromStr for SharedFace {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.trim() {
            "flat" => Ok(SharedFace::Flat),
            "curved" => Ok(SharedFace::Curved),
            _ => Err(format!("expected flat or curved, got '{s}'")),
        }
    }
}

/// How a bending vertex's mean curvature H is taken from its star (eq:interfacial_bending_energy;
/// F_v = ∇_v A_star, N_v = ∇_v V_star, A_v = A_star / 3; module docs of [`super::energy`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum BendingScheme {
    // The variants' doc comments are also the CLI's help of `--bending-scheme`'s values.
    /// H = F·N / N·N, only the normal part of the area gradient (Surface Evolver's
    /// star_perp_sq_mean_curvature): tangential zigzags cost nothing, and under the averaged
    /// rounds stiff bending runs away ((2,0), κ_if = 5 on the hexagons, Γ = 1.2: E 169 → 4e4)
    #[default]
    #[serde(alias = "star-perp")]
    StarPerp,
    /// H = |F| / A_v, the whole area gradient (Surface Evolver's star_sq_mean_curvature): the
    /// same H on a smooth surface, and a tangential zigzag costs energy (that run: converged at
    /// levels 0–2)
    Star,
}

impl BendingScheme {
    pub fn is_star_perp(&self) -> bool {
        *self == BendingScheme::StarPerp
    }

    /// Surface Evolver's method of the same energy.
    pub fn evolver_method(self) -> &'static str {
        match self {
            BendingScheme::StarPerp => "star_perp_sq_mean_curvature",
            BendingScheme::Star => "star_sq_mean_curvature",
        }
    }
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
    /// Factor on every polygon's κ_if while a run continues in κ_if (`pipeline::RunSpec::
    /// bending_ramp`): the stages minimise with κ_if scaled by 1/100, 1/10, 1. Always 1 outside a
    /// ramp, so not written then.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub bending_scale: f64,
    /// How H is discretised (absent in older meshes: [`BendingScheme::StarPerp`], what they were
    /// relaxed with; not written then).
    #[serde(default, skip_serializing_if = "BendingScheme::is_star_perp")]
    pub bending_scheme: BendingScheme,
}

fn one() -> f64 {
    1.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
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
                flat: false,
                kappa: None,
            });
            polygons.push(Polygon {
                kind: FaceKind::Basal,
                cells: [Some(c), None],
                bodies: [Some(c), None],
                corners: shell.basal_face(c),
                tension: shell.gamma_b[c],
                flat: false,
                kappa: None,
            });
        }
        for l in &shell.laterals {
            polygons.push(Polygon {
                kind: FaceKind::Lateral,
                cells: [Some(l.cells[0]), Some(l.cells[1])],
                bodies: [Some(l.cells[0]), Some(l.cells[1])],
                corners: shell.lateral_quad(l.corners[0], l.corners[1]).to_vec(),
                tension: shell.gamma_l,
                flat: false,
                kappa: None,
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
            bending_scale: 1.0,
            bending_scheme: BendingScheme::default(),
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

    /// Cell `cell`'s (apical, basal) tension (0 for a cell out of range, which has no faces).
    pub fn cell_tensions(&self, cell: usize) -> (f64, f64) {
        let mut t = (0.0, 0.0);
        for p in self.polygons.iter().filter(|p| p.cells[0] == Some(cell)) {
            match p.kind {
                FaceKind::Apical => t.0 = p.tension,
                FaceKind::Basal => t.1 = p.tension,
                FaceKind::Lateral => {}
            }
        }
        t
    }

    /// Make the faces of the `flat` cells flat (the VM's), by `shared` for a lateral face between
    /// a flat and a curved cell. Only at level 0 (a refined curved face cannot become a fan), or
    /// as no change (a refined mesh's own flat faces); moves the flat faces' centres to their
    /// corners' mean.
    pub fn set_flat_cells(&mut self, flat: &[bool], shared: SharedFace) -> Result<()> {
        if flat.len() != self.n_cells() {
            return Err(BvmError::Input(format!(
                "{} flat flags for {} cells",
                flat.len(),
                self.n_cells()
            )));
        }
        let wanted: Vec<bool> = self
            .polygons
            .iter()
            .map(|p| {
                let mut cells = p.cells.iter().flatten().map(|&c| flat[c]);
                match shared {
                    SharedFace::Flat => cells.any(|f| f),
                    SharedFace::Curved => cells.all(|f| f),
                }
            })
            .collect();
        // A refined mesh read back keeps the flat faces it has; asking for them again is no change.
        let same = self.polygons.iter().zip(&wanted).all(|(p, &w)| p.flat == w);
        if self.level != 0 && !same {
            return Err(BvmError::Input(format!(
                "faces can be made flat or curved only at level 0, this mesh is at level {}",
                self.level
            )));
        }
        for (p, w) in self.polygons.iter_mut().zip(wanted) {
            p.flat = w;
        }
        self.sync_ties();
        Ok(())
    }

    /// Each cell's κ_if on its own interfaces: apical and basal faces take their cell's, a lateral
    /// face the mean of its two cells' (each cell owns half of it, as of its tension).
    pub fn set_cell_kappa(&mut self, kappa: &[f64]) -> Result<()> {
        if kappa.len() != self.n_cells() {
            return Err(BvmError::Input(format!(
                "{} bending rigidities for {} cells",
                kappa.len(),
                self.n_cells()
            )));
        }
        for &k in kappa {
            check_nonneg("bending rigidity kappa_if", k)?;
        }
        for p in self.polygons.iter_mut() {
            let ks: Vec<f64> = p.cells.iter().flatten().map(|&c| kappa[c]).collect();
            p.kappa = Some(ks.iter().sum::<f64>() / ks.len() as f64);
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

    /// Split every triangle of a curved polygon into four at its edge midpoints. Shared edges share
    /// their midpoint; a midpoint of a junction edge stays on the junction (and keeps it basal), one
    /// of an interior edge is interior to that polygon. A flat polygon is not refined inside: its
    /// fan triangles are split only where a curved neighbour put a midpoint on its boundary (a
    /// point of a straight junction, see [`Ties`]).
    pub fn refine(&mut self) {
        self.sync_ties();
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
            if self.polygons[f.poly].flat {
                continue;
            }
            let [a, b, c] = f.v;
            let ab = get(a, b, f.poly, &mut x);
            let bc = get(b, c, f.poly, &mut x);
            let ca = get(c, a, f.poly, &mut x);
            for v in [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]] {
                facets.push(Facet { v, poly: f.poly });
            }
        }
        for f in &self.facets {
            if self.polygons[f.poly].flat {
                split_at_midpoints(f.v, f.poly, &mid, &mut facets);
            }
        }
        let mut junctions = Vec::with_capacity(2 * self.junctions.len());
        for &([a, b], basal) in &self.junctions {
            match mid.get(&(a.min(b), a.max(b))) {
                Some(&m) => {
                    junctions.push(([a, m], basal));
                    junctions.push(([m, b], basal));
                }
                // Between flat polygons only: not refined.
                None => junctions.push(([a, b], basal)),
            }
        }
        self.x = x;
        self.interior_of = interior_of;
        self.facets = facets;
        self.junctions = junctions;
        self.level += 1;
    }

    /// Whether any polygon is flat (so some vertices are tied).
    pub fn has_flat(&self) -> bool {
        self.polygons.iter().any(|p| p.flat)
    }

    /// The bending rigidity of polygon p: its own, else the mesh's, times `bending_scale`; 0 for a
    /// flat polygon.
    pub fn kappa_of(&self, p: usize) -> f64 {
        let poly = &self.polygons[p];
        if poly.flat {
            0.0
        } else {
            poly.kappa.unwrap_or(self.kappa) * self.bending_scale
        }
    }

    /// Whether any polygon carries interfacial bending.
    pub fn has_bending(&self) -> bool {
        (0..self.polygons.len()).any(|p| self.kappa_of(p) != 0.0)
    }

    /// The tied vertices of this mesh (see [`Ties`]), derived from its structure.
    pub fn ties(&self) -> Ties {
        Ties::of(self)
    }

    /// Put every tied vertex where its ties say (after anything that moved the free ones).
    pub fn sync_ties(&mut self) {
        if self.has_flat() {
            let t = self.ties();
            t.apply(&mut self.x);
        }
    }

    /// How many oriented edges of the bodies' boundaries do not cancel: 0 when every body is a
    /// closed surface (each edge of a body's facets met once in each direction).
    pub fn open_body_edges(&self) -> usize {
        let mut count: HashMap<(usize, usize, usize), i64> = HashMap::new();
        for (fi, f) in self.facets.iter().enumerate() {
            for (side, b) in self.facet_bodies(fi).into_iter().enumerate() {
                let Some(b) = b else { continue };
                for r in 0..3 {
                    let (mut a, mut c) = (f.v[r], f.v[(r + 1) % 3]);
                    if side == 1 {
                        std::mem::swap(&mut a, &mut c);
                    }
                    let (k, s) = if a < c {
                        ((b, a, c), 1)
                    } else {
                        ((b, c, a), -1)
                    };
                    *count.entry(k).or_default() += s;
                }
            }
        }
        count.values().filter(|&&s| s != 0).count()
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

/// Split triangle `v` (of polygon `poly`) wherever one of its edges has a midpoint in `mid`,
/// recursively, so that it conforms to refined neighbours.
fn split_at_midpoints(
    v: [usize; 3],
    poly: usize,
    mid: &HashMap<(usize, usize), usize>,
    out: &mut Vec<Facet>,
) {
    for k in 0..3 {
        let (a, b, c) = (v[k], v[(k + 1) % 3], v[(k + 2) % 3]);
        if let Some(&m) = mid.get(&(a.min(b), a.max(b))) {
            split_at_midpoints([a, m, c], poly, mid, out);
            split_at_midpoints([m, b, c], poly, mid, out);
            return;
        }
    }
    out.push(Facet { v, poly });
}

/// The vertices of a mesh whose positions are fixed linear combinations of others: the
/// discretisation of flat polygons inside a curved mesh.
///
/// - The centre of a flat polygon (its one interior vertex) sits at its corners' mean, so the
///   polygon is the VM's fan and has no degrees of freedom of its own.
/// - A junction that borders a flat polygon is straight: its points between two nodes (vertices
///   with other than two junction neighbours: corners) sit evenly on the segment, as refinement
///   put them. A curved polygon beside a flat one therefore meets it along straight edges.
///
/// Every master is a free vertex. The minimiser sees tied vertices as points without unknowns;
/// energies and volumes are evaluated at the tied positions and their gradients folded onto the
/// masters (the chain rule of x = T y).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Ties {
    /// Tied vertices, ascending; masters of `vert[i]` at `off[i]..off[i + 1]`.
    pub vert: Vec<usize>,
    off: Vec<usize>,
    master: Vec<usize>,
    weight: Vec<f64>,
    /// For each vertex of the mesh: its index in `vert`, if tied.
    index: Vec<Option<usize>>,
}

impl Ties {
    fn of(mesh: &BvmMesh) -> Self {
        let nv = mesh.n_vertices();
        let mut ties: Vec<Option<Vec<(usize, f64)>>> = vec![None; nv];
        if mesh.has_flat() {
            for (v, p) in mesh.interior_of.iter().enumerate() {
                if let Some(p) = *p {
                    let poly = &mesh.polygons[p];
                    if poly.flat {
                        let w = 1.0 / poly.corners.len() as f64;
                        ties[v] = Some(poly.corners.iter().map(|&c| (c, w)).collect());
                    }
                }
            }
            let mut flat_edges = std::collections::HashSet::new();
            for f in &mesh.facets {
                if mesh.polygons[f.poly].flat {
                    for k in 0..3 {
                        let (a, b) = (f.v[k], f.v[(k + 1) % 3]);
                        flat_edges.insert((a.min(b), a.max(b)));
                    }
                }
            }
            let jn = mesh.junction_neighbours();
            let node = |v: usize| jn[v].len() != 2;
            for a in 0..nv {
                if !node(a) {
                    continue;
                }
                for &first in &jn[a] {
                    // Walk the junction line a → … → b between two nodes.
                    let mut chain = vec![a, first];
                    while !node(*chain.last().unwrap()) {
                        let (prev, cur) = (chain[chain.len() - 2], chain[chain.len() - 1]);
                        let next = if jn[cur][0] == prev {
                            jn[cur][1]
                        } else {
                            jn[cur][0]
                        };
                        if next == a {
                            break;
                        }
                        chain.push(next);
                    }
                    let b = *chain.last().unwrap();
                    if chain.len() < 3 || !node(b) || b <= a {
                        continue;
                    }
                    let borders_flat = chain
                        .windows(2)
                        .any(|w| flat_edges.contains(&(w[0].min(w[1]), w[0].max(w[1]))));
                    if !borders_flat {
                        continue;
                    }
                    let n = (chain.len() - 1) as f64;
                    for (i, &v) in chain.iter().enumerate().take(chain.len() - 1).skip(1) {
                        let t = i as f64 / n;
                        ties[v] = Some(vec![(a, 1.0 - t), (b, t)]);
                    }
                }
            }
        }
        let mut out = Ties {
            index: vec![None; nv],
            off: vec![0],
            ..Ties::default()
        };
        for (v, t) in ties.into_iter().enumerate() {
            if let Some(t) = t {
                out.index[v] = Some(out.vert.len());
                out.vert.push(v);
                for (m, w) in t {
                    out.master.push(m);
                    out.weight.push(w);
                }
                out.off.push(out.master.len());
            }
        }
        out
    }

    pub fn is_empty(&self) -> bool {
        self.vert.is_empty()
    }

    pub fn is_tied(&self, v: usize) -> bool {
        self.index.get(v).is_some_and(|i| i.is_some())
    }

    /// The masters and weights of tied vertex v (empty if v is free).
    pub fn masters(&self, v: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = match self.index.get(v).copied().flatten() {
            Some(i) => self.off[i]..self.off[i + 1],
            None => 0..0,
        };
        r.map(|k| (self.master[k], self.weight[k]))
    }

    /// v itself with weight 1 if free, else its masters: what a derivative at v acts on.
    pub fn expand(&self, v: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let free = !self.is_tied(v);
        std::iter::once((v, 1.0))
            .filter(move |_| free)
            .chain(self.masters(v))
    }

    /// Set every tied vertex of x from its masters.
    pub fn apply(&self, x: &mut [f64]) {
        for (i, &v) in self.vert.iter().enumerate() {
            let mut p = [0.0; 3];
            for k in self.off[i]..self.off[i + 1] {
                let (m, w) = (self.master[k], self.weight[k]);
                for a in 0..3 {
                    p[a] += w * x[3 * m + a];
                }
            }
            x[3 * v..3 * v + 3].copy_from_slice(&p);
        }
    }

    /// Fold a gradient at the tied positions onto the masters: g_m += w g_v, g_v = 0.
    pub fn fold(&self, g: &mut [f64]) {
        for (i, &v) in self.vert.iter().enumerate() {
            let gv = [g[3 * v], g[3 * v + 1], g[3 * v + 2]];
            for k in self.off[i]..self.off[i + 1] {
                let (m, w) = (self.master[k], self.weight[k]);
                for a in 0..3 {
                    g[3 * m + a] += w * gv[a];
                }
            }
            g[3 * v..3 * v + 3].iter_mut().for_each(|c| *c = 0.0);
        }
    }
}
