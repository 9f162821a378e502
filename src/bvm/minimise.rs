//! The BVM mesh as a [`constrained::Problem`]: surface tension, basal line tension and
//! interfacial bending (`super::energy`) at fixed body volumes (every cell V = its target, and the
//! lumen if there is one), with the sparse Hessian of the Lagrangian ([`super::hessian`]) and the
//! KKT solve ([`super::newton`]) as its second order; Richardson extrapolation of a ladder's
//! energies ([`super::ladder`]). The minimisation loop itself is [`constrained::minimise`], shared with the VM.
//!
//! L-BFGS takes thousands of cheap steps at level ≥ 1, where the soft tangential modes of
//! vertices in nearly flat interfaces are slow; projected Newton converges them quadratically.

use super::energy::{EnergyParts, Evaluator, V3};
use super::hessian::Hessian;
use super::mesh::{BodyKind, BvmError, BvmMesh, Result};
use super::newton::Kkt;
use crate::constrained::{
    self, Basis, Control, Progress, Report, SecondOrder, SecondOrderError, Session, SolverOptions,
    SolverState, Workspace,
};
use crate::hash::Fnv1a;
use serde::Serialize;

pub use crate::constrained::Method;

/// The displacement space of a BVM minimisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
pub enum Motion {
    /// Every vertex moves in 3D.
    #[default]
    Free,
    /// Vertices inside an interface (`BvmMesh::interior_of` is `Some`) move only along a unit
    /// normal n_v fixed at the start of the minimisation (the area-weighted normal of the vertex
    /// star, i.e. the direction of the volume gradient); junction vertices move freely. Like
    /// Surface Evolver's `hessian_normal`: it removes the tangential sliding that leaves the
    /// free-vertex problem without a smooth minimum at level ≥ 2. The minimum is over
    /// x₀ + range(P), P the per-vertex projector (n nᵀ or I), so minimising again re-solves the
    /// normals at the new positions. On its own a poor discretisation of a refined mesh (the
    /// tangential positions stay where refinement put them); `super::regularise` alternates it
    /// with tangential averaging.
    Normal,
    /// [`Motion::Normal`], and junction vertices other than the VM corners move only in the plane
    /// perpendicular to their junction line (tangent: the chord between their two junction
    /// neighbours at the start), as in Surface Evolver's `hessian_normal` on triple lines;
    /// corners move freely.
    NormalJunctions,
}

/// The BVM mesh at fixed body volumes, as the constrained minimiser sees it.
pub struct BvmProblem<'a> {
    mesh: &'a BvmMesh,
    ev: &'a Evaluator,
    motion: Motion,
    newton: &'a mut Option<(Hessian, Kkt)>,
    /// Whether a kept KKT system was checked against this minimisation's bases.
    bases_checked: bool,
}

impl<'a> BvmProblem<'a> {
    /// `newton`: a Hessian and KKT system kept from an earlier minimisation of the same topology
    /// (None: built on the first Newton step).
    pub fn new(
        mesh: &'a BvmMesh,
        ev: &'a Evaluator,
        motion: Motion,
        newton: &'a mut Option<(Hessian, Kkt)>,
    ) -> Self {
        Self {
            mesh,
            ev,
            motion,
            newton,
            bases_checked: false,
        }
    }
}

impl constrained::Problem for BvmProblem<'_> {
    fn n_dof(&self) -> usize {
        self.mesh.x.len()
    }

    fn jacobian_pattern(&self) -> (&[usize], &[usize]) {
        (&self.ev.jac_off, &self.ev.jac_vert)
    }

    fn targets(&self) -> Vec<f64> {
        self.mesh.bodies.iter().map(|b| b.target).collect()
    }

    fn energy_grad(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
        self.ev.energy(self.mesh, x, Some(g)).total()
    }

    fn constraints(&mut self, x: &[f64], values: &mut [f64], jac: Option<&mut [V3]>) {
        self.ev.volumes(self.mesh, x, values, jac);
    }

    fn step_scale(&self, x: &[f64]) -> f64 {
        self.mesh.mean_edge(x)
    }

    /// [`Motion::Normal`]: for each interface-interior vertex the volume gradient of the first
    /// body it bounds (the area-weighted star normal), normalised; [`Motion::NormalJunctions`]
    /// adds the junction planes.
    fn bases(&mut self, x: &[f64]) -> Option<Vec<Basis>> {
        let ties = self.ev.ties();
        if self.motion == Motion::Free && ties.is_empty() {
            return None;
        }
        let mesh = self.mesh;
        let mut bases = vec![Basis::FREE; mesh.n_vertices()];
        if self.motion != Motion::Free {
            let mut vols = vec![0.0; mesh.bodies.len()];
            let mut jac = vec![[0.0; 3]; self.ev.jac_vert.len()];
            self.ev.volumes(mesh, x, &mut vols, Some(&mut jac));
            for (e, j) in jac.iter().enumerate() {
                let v = self.ev.jac_vert[e];
                // The first body's entry only (dim 3: not set yet).
                if mesh.interior_of[v].is_some() && bases[v].dim == 3 {
                    let l = (j[0] * j[0] + j[1] * j[1] + j[2] * j[2]).sqrt();
                    if l > 0.0 {
                        bases[v] = Basis::line([j[0] / l, j[1] / l, j[2] / l]);
                    }
                }
            }
            if self.motion == Motion::NormalJunctions {
                for (v, nb) in mesh.junction_neighbours().iter().enumerate() {
                    if v < mesh.n_corners || nb.len() != 2 || mesh.interior_of[v].is_some() {
                        continue;
                    }
                    let t: Vec<f64> = (0..3)
                        .map(|a| x[3 * nb[1] + a] - x[3 * nb[0] + a])
                        .collect();
                    let l = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
                    if l > 0.0 {
                        bases[v] = Basis::plane_normal_to([t[0] / l, t[1] / l, t[2] / l]);
                    }
                }
            }
        }
        // Tied vertices (flat polygons) have no unknowns of their own.
        ties.vert.iter().for_each(|&v| bases[v] = Basis::FIXED);
        Some(bases)
    }

    fn second_order(&mut self) -> Option<&mut dyn SecondOrder> {
        Some(self)
    }
}

impl SecondOrder for BvmProblem<'_> {
    fn prepare(
        &mut self,
        x: &[f64],
        lambda: &[f64],
        bases: Option<&[Basis]>,
    ) -> std::result::Result<(), SecondOrderError> {
        // A kept KKT system serves while every vertex keeps its number of unknowns.
        if !self.bases_checked {
            self.bases_checked = true;
            if let Some((_, kkt)) = self.newton.as_mut() {
                if !kkt.set_bases(bases) {
                    *self.newton = None;
                }
            }
        }
        if self.newton.is_none() {
            let h = Hessian::new(self.mesh, self.ev);
            let k = Kkt::new(&h, self.ev, self.mesh.bodies.len(), bases)?;
            *self.newton = Some((h, k));
        }
        let (hess, _) = self.newton.as_mut().expect("built above");
        hess.assemble(self.mesh, self.ev, x, 1.0, lambda);
        Ok(())
    }

    fn solve(
        &mut self,
        jac: &[V3],
        mu: f64,
        p: &[f64],
        d: &mut [f64],
    ) -> std::result::Result<f64, SecondOrderError> {
        let (hess, kkt) = self.newton.as_mut().ok_or(SecondOrderError::NotPrepared)?;
        kkt.solve(hess, jac, mu, p, d)
    }

    fn factorisations(&self) -> usize {
        self.newton.as_ref().map_or(0, |(_, k)| k.factorisations)
    }
}

/// What a BVM minimisation did: the solver's [`Report`] (reached through `Deref`) and the mesh it
/// ended on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BvmReport {
    #[serde(flatten)]
    pub solve: Report,
    pub level: usize,
    pub n_vertices: usize,
    pub n_facets: usize,
    /// The energy's terms at the end.
    pub parts: EnergyParts,
}

impl std::borrow::Borrow<Report> for BvmReport {
    fn borrow(&self) -> &Report {
        &self.solve
    }
}

impl std::ops::Deref for BvmReport {
    type Target = Report;
    fn deref(&self) -> &Report {
        &self.solve
    }
}

/// The setup one minimisation leaves for the next on the same mesh topology: the evaluator, the
/// Gram and Hessian patterns and the KKT system's symbolic factorisation. `super::regularise`
/// minimises once a round. Keyed on [`topology_key`], not on element counts: a T1 flip keeps
/// every count and changes the patterns.
#[derive(Default)]
pub struct Reuse {
    ev: Option<Evaluator>,
    ws: Option<Workspace>,
    newton: Option<(Hessian, Kkt)>,
    key: Option<u64>,
}

/// A hash of everything the reused setup is built from: the vertex count, the facets (vertices
/// and polygon), the polygons' kinds, cells and bodies, the bodies' kinds, the junctions and the
/// interior points. Equal keys: the same patterns (a collision is 2⁻⁶⁴-unlikely).
pub fn topology_key(mesh: &BvmMesh) -> u64 {
    let mut h = Fnv1a::default();
    let opt = |h: &mut Fnv1a, v: Option<usize>| h.write_usize(v.map_or(usize::MAX, |v| v));
    h.write_usize(mesh.n_vertices());
    h.write_usize(mesh.facets.len());
    for f in &mesh.facets {
        f.v.iter().for_each(|&v| h.write_usize(v));
        h.write_usize(f.poly);
    }
    h.write_usize(mesh.polygons.len());
    for p in &mesh.polygons {
        h.write_usize(p.kind as usize);
        p.cells
            .iter()
            .chain(&p.bodies)
            .for_each(|&c| opt(&mut h, c));
    }
    h.write_usize(mesh.bodies.len());
    for b in &mesh.bodies {
        opt(
            &mut h,
            match b.kind {
                BodyKind::Cell(c) => Some(c),
                BodyKind::Lumen => None,
            },
        );
    }
    h.write_usize(mesh.junctions.len());
    for &([a, b], basal) in &mesh.junctions {
        [a, b, basal as usize]
            .iter()
            .for_each(|&v| h.write_usize(v));
    }
    mesh.interior_of.iter().for_each(|&p| opt(&mut h, p));
    h.finish()
}

/// Minimise the energy of `mesh` at fixed body volumes, every vertex free; updates `mesh.x`.
/// `opts` usually starts from [`SolverOptions::bvm`].
pub fn minimise(mesh: &mut BvmMesh, opts: &SolverOptions) -> Result<BvmReport> {
    minimise_observed(mesh, opts, &mut |_| Control::Continue)
}

/// [`minimise`] in the displacement space `motion`.
pub fn minimise_moving(
    mesh: &mut BvmMesh,
    opts: &SolverOptions,
    motion: Motion,
) -> Result<BvmReport> {
    let mut none = |_: &Progress<'_>| Control::Continue;
    minimise_with(mesh, opts, motion, &mut none, &mut Reuse::default(), None)
}

/// [`minimise`], calling `observer` after every accepted step (for progress bars and checkpoints);
/// it may stop the run. `mesh.x` is left at the last accepted point in every case.
pub fn minimise_observed(
    mesh: &mut BvmMesh,
    opts: &SolverOptions,
    observer: &mut dyn FnMut(&Progress<'_>) -> Control,
) -> Result<BvmReport> {
    minimise_with(
        mesh,
        opts,
        Motion::Free,
        observer,
        &mut Reuse::default(),
        None,
    )
}

/// The general call: a displacement space, an observer, the setup taken from and left in
/// `reuse` (rebuilt if the mesh's topology changed since), and optionally a solver state to
/// resume from (a checkpoint of an earlier run of the same mesh and options).
pub fn minimise_with(
    mesh: &mut BvmMesh,
    opts: &SolverOptions,
    motion: Motion,
    observer: &mut dyn FnMut(&Progress<'_>) -> Control,
    reuse: &mut Reuse,
    resume: Option<SolverState>,
) -> Result<BvmReport> {
    if mesh.x.iter().any(|v| !v.is_finite()) {
        return Err(BvmError::Input("mesh has non-finite positions".into()));
    }
    let key = Some(topology_key(mesh));
    if reuse.key != key {
        *reuse = Reuse {
            key,
            ..Reuse::default()
        };
    }
    let ev = reuse.ev.take().unwrap_or_else(|| Evaluator::new(mesh));
    let mut x = mesh.x.clone();
    let solved = {
        let mut problem = BvmProblem::new(mesh, &ev, motion, &mut reuse.newton);
        constrained::minimise(
            &mut problem,
            &mut x,
            opts,
            Session {
                observer,
                workspace: &mut reuse.ws,
                resume,
            },
        )
    };
    mesh.x = x;
    ev.ties().apply(&mut mesh.x);
    let parts = ev.energy(mesh, &mesh.x, None);
    reuse.ev = Some(ev);
    Ok(BvmReport {
        solve: solved?,
        level: mesh.level,
        n_vertices: mesh.n_vertices(),
        n_facets: mesh.facets.len(),
        parts,
    })
}

/// Richardson (h²) extrapolation of energies at successive refinement levels.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Extrapolation {
    /// E_L per level.
    pub energies: Vec<f64>,
    /// E∞ ≈ E_L − (E_{L−1} − E_L)/3 from the last two levels (None with fewer than two).
    pub extrapolated: Option<f64>,
    /// Error estimate of `extrapolated`: the change of the extrapolation between the last two
    /// pairs of levels when there are three or more, else the size of the correction itself.
    pub error_estimate: Option<f64>,
    /// (E_{L−2} − E_{L−1}) / (E_{L−1} − E_L): about 4 when the h² law holds.
    pub convergence_ratio: Option<f64>,
}

/// Richardson extrapolation of `energies` (level 0 first), assuming errors ∝ h², h halving a level.
pub fn richardson(energies: &[f64]) -> Extrapolation {
    let n = energies.len();
    let ext = |l: usize| energies[l] - (energies[l - 1] - energies[l]) / 3.0;
    let extrapolated = (n >= 2).then(|| ext(n - 1));
    let error_estimate = if n >= 3 {
        Some((ext(n - 1) - ext(n - 2)).abs())
    } else if n == 2 {
        Some(((energies[0] - energies[1]) / 3.0).abs())
    } else {
        None
    };
    let convergence_ratio =
        (n >= 3).then(|| (energies[n - 3] - energies[n - 2]) / (energies[n - 2] - energies[n - 1]));
    Extrapolation {
        energies: energies.to_vec(),
        extrapolated,
        error_estimate,
        convergence_ratio,
    }
}
