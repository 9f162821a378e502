//! Topology and geometry of a closed monolayer shell.
//!
//! The shell is the dual of a triangulation of the sphere: each triangulation vertex is a cell, each
//! triangle a polygon corner ("corner" j). Every corner carries two vertices, apical (index j) and
//! basal (index M + j), M = number of corners. Positions live in one flat array `x` of length 6M so
//! the minimiser sees a plain vector. Apical is the inner (luminal) side.

use super::{Result, ShellError};

/// A lateral face: the quadrilateral between two neighbouring cells along one polygon edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Lateral {
    /// `cells[0]` sees the edge `corners[0] → corners[1]` in its counter-clockwise order; for
    /// `cells[1]` the edge runs the other way.
    pub cells: [usize; 2],
    pub corners: [usize; 2],
}

/// A closed shell of polyhedral cells with fixed topology.
#[derive(Debug, Clone, PartialEq)]
pub struct Shell {
    /// Number of polygon corners M (apical vertices 0..M, basal M..2M).
    pub n_corners: usize,
    /// Vertex positions, `x[3v..3v+3]` for vertex v (length 6M).
    pub x: Vec<f64>,
    /// Corners of each cell, counter-clockwise seen from outside.
    pub cells: Vec<Vec<usize>>,
    /// Lateral faces, one per pair of neighbouring cells.
    pub laterals: Vec<Lateral>,
    /// Per-cell apical tension Γ_a.
    pub gamma_a: Vec<f64>,
    /// Per-cell basal tension Γ_b.
    pub gamma_b: Vec<f64>,
    /// Lateral tension Γ_l (= 1 in the paper's units).
    pub gamma_l: f64,
    /// Target cell volume (1 in the paper's units).
    pub target_volume: f64,
}

impl Shell {
    /// A shell from cell polygons (corner indices, counter-clockwise from outside) and positions.
    /// Lateral faces are derived from the shared polygon edges; every edge must be shared by exactly
    /// two cells in opposite directions (a closed, consistently oriented shell).
    pub fn from_cells(
        cells: Vec<Vec<usize>>,
        x: Vec<f64>,
        gamma_a: f64,
        gamma_b: f64,
    ) -> Result<Self> {
        check_tension("gamma_a", gamma_a)?;
        check_tension("gamma_b", gamma_b)?;
        let n_cells = cells.len();
        if n_cells < 12 {
            return Err(ShellError::Input(format!(
                "a closed shell needs at least 12 cells, got {n_cells}"
            )));
        }
        let n_corners = x.len() / 6;
        if x.len() != 6 * n_corners {
            return Err(ShellError::Input(format!(
                "position array length {} is not a multiple of 6",
                x.len()
            )));
        }
        let mut edges = std::collections::HashMap::new();
        for (c, poly) in cells.iter().enumerate() {
            if poly.len() < 3 {
                return Err(ShellError::Build(format!(
                    "cell {c} has only {} corners",
                    poly.len()
                )));
            }
            for i in 0..poly.len() {
                let (j, k) = (poly[i], poly[(i + 1) % poly.len()]);
                if j >= n_corners || k >= n_corners {
                    return Err(ShellError::Build(format!(
                        "cell {c} names corner {} >= {n_corners}",
                        j.max(k)
                    )));
                }
                if edges.insert((j, k), c).is_some() {
                    return Err(ShellError::Build(format!(
                        "edge {j}->{k} appears twice in the same direction"
                    )));
                }
            }
        }
        let mut laterals = Vec::with_capacity(edges.len() / 2);
        for (&(j, k), &c) in &edges {
            match edges.get(&(k, j)) {
                Some(&d) => {
                    if c < d {
                        laterals.push(Lateral {
                            cells: [c, d],
                            corners: [j, k],
                        });
                    }
                }
                None => {
                    return Err(ShellError::Build(format!(
                        "edge {j}->{k} of cell {c} has no neighbour: shell not closed"
                    )));
                }
            }
        }
        laterals.sort_by_key(|l| (l.cells, l.corners));
        Ok(Self {
            n_corners,
            x,
            gamma_a: vec![gamma_a; n_cells],
            gamma_b: vec![gamma_b; n_cells],
            cells,
            laterals,
            gamma_l: 1.0,
            target_volume: 1.0,
        })
    }

    pub fn n_cells(&self) -> usize {
        self.cells.len()
    }

    pub fn n_vertices(&self) -> usize {
        2 * self.n_corners
    }

    /// Index of the apical vertex of corner j.
    #[inline]
    pub fn apical(&self, j: usize) -> usize {
        j
    }

    /// Index of the basal vertex of corner j.
    #[inline]
    pub fn basal(&self, j: usize) -> usize {
        self.n_corners + j
    }

    #[inline]
    pub fn pos(&self, v: usize) -> [f64; 3] {
        [self.x[3 * v], self.x[3 * v + 1], self.x[3 * v + 2]]
    }

    /// Apical polygon of cell c as vertex indices, oriented outward for the cell (i.e. reversed:
    /// its outward normal points into the lumen).
    pub fn apical_face(&self, c: usize) -> Vec<usize> {
        self.cells[c]
            .iter()
            .rev()
            .map(|&j| self.apical(j))
            .collect()
    }

    /// Basal polygon of cell c, outward-oriented (normal pointing away from the lumen).
    pub fn basal_face(&self, c: usize) -> Vec<usize> {
        self.cells[c].iter().map(|&j| self.basal(j)).collect()
    }

    /// The lateral quad along cell-c edge j → k, outward-oriented for the cell.
    pub fn lateral_quad(&self, j: usize, k: usize) -> [usize; 4] {
        [self.apical(j), self.apical(k), self.basal(k), self.basal(j)]
    }

    /// Neighbour number (polygon class) of each cell.
    pub fn neighbours(&self) -> Vec<usize> {
        self.cells.iter().map(|p| p.len()).collect()
    }

    /// Set per-cell tensions after checking them.
    pub fn set_cell_tensions(&mut self, c: usize, gamma_a: f64, gamma_b: f64) -> Result<()> {
        check_tension("gamma_a", gamma_a)?;
        check_tension("gamma_b", gamma_b)?;
        if c >= self.n_cells() {
            return Err(ShellError::Input(format!(
                "cell {c} out of range (n = {})",
                self.n_cells()
            )));
        }
        self.gamma_a[c] = gamma_a;
        self.gamma_b[c] = gamma_b;
        Ok(())
    }

    /// For each corner, the cells that contain it and its slot in their polygon.
    pub fn corner_cells(&self) -> Vec<Vec<(usize, usize)>> {
        let mut cc = vec![Vec::with_capacity(3); self.n_corners];
        for (c, poly) in self.cells.iter().enumerate() {
            for (i, &j) in poly.iter().enumerate() {
                cc[j].push((c, i));
            }
        }
        cc
    }
}

/// Tensions must be finite and ≥ 0 (zero is allowed: a face without tension).
pub fn check_tension(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ShellError::Input(format!(
            "{name} must be a finite tension >= 0, got {v}"
        )))
    }
}
