//! Scenes: plain data naming the terms a figure uses, the variables it frees and what it fixes.
//!
//! | scene    | terms                                              | R_B              | outer angle θ_B       |
//! |----------|----------------------------------------------------|------------------|-----------------------|
//! | core     | E_core                                             | –                | –                     |
//! | tip-vm   | E_core (vertex line) + mean + Gauss + cone + stretch + bndry | minimised | arccos(1 − q_s)  |
//! | tip      | bubbly E_core + mean + Gauss + cone + stretch + bndry | minimised     | arccos(1 − q_s)       |
//! | screened | bubbly E_core + mean + Gauss + stretch + bndry     | 3 r0_hex         | arcsin(R_B/R_bg)      |
//! | line     | screened + E_line                                  | 3 r0_hex         | arcsin(R_B/R_bg)      |

use super::core::{CAP_TOL, CoreState, DefectCell};
use super::rb::minimise_rb;
use super::tissue::{self, CapArc};
use super::{ContinuumError, Result, infeasible};
use crate::params::{self, Options, Polygon, R0Choice, Tensions, Tissue};
use serde::Serialize;

/// Which scene of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SceneKind {
    Core,
    TipVm,
    Tip,
    Screened,
    Line,
}

/// Which E_core: the bubbly one (caps from the volume root) or the VM one on the vertex line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum CoreTerm {
    Bubbly,
    VertexLine,
}

/// The terms a scene sums. Only these are evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Terms {
    pub core: CoreTerm,
    pub mean: bool,
    pub gauss: bool,
    pub cone: bool,
    pub stretch: bool,
    pub bndry: bool,
    pub line: bool,
}

impl Terms {
    /// Whether any tissue term is used (then a ring and R_B are needed).
    pub fn has_tissue(&self) -> bool {
        self.mean || self.gauss || self.cone || self.stretch || self.bndry
    }
}

/// How the buckling radius is set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum RbMode {
    /// Minimised at every point (unique minimum).
    Minimised,
    /// Fixed R_B.
    Fixed(f64),
}

/// What a user specifies; [`Scene::new`] validates it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SceneSpec {
    pub kind: SceneKind,
    /// Number of sides of the defect cell (n ≥ 3).
    pub n: u32,
    /// Tissue tensions (the mean-field constants and h̃ follow from these).
    pub tissue: Tensions,
    /// The defect cell's own apical/basal tensions (default: the tissue's).
    pub defect: Option<Tensions>,
    /// Background radius over h̃ (screened and line scenes).
    pub rbg_over_h: Option<f64>,
    /// Apical line tension τ (line scene).
    pub tau: f64,
    pub options: Options,
    /// Cap-height root tolerance.
    pub cap_tol: f64,
}

impl SceneSpec {
    /// A scene of the given kind with Γ_a = Γ_b = Γ for tissue and defect, default options.
    pub fn new(kind: SceneKind, n: u32, gamma: f64) -> Result<Self> {
        Ok(Self {
            kind,
            n,
            tissue: Tensions::equal(gamma)?,
            defect: None,
            rbg_over_h: None,
            tau: 0.0,
            options: Options::default(),
            cap_tol: CAP_TOL,
        })
    }
}

/// A validated scene, ready to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Scene {
    pub spec: SceneSpec,
    pub polygon: Polygon,
    pub tissue: Tissue,
    pub cell: DefectCell,
    pub terms: Terms,
    pub rb: RbMode,
    /// Outer slope angle θ_B = π/2 − γ/2 (fixed in every scene).
    pub theta_b: f64,
    /// Young's modulus used by the stretching term (after the k_ico option).
    pub young: f64,
    /// κ and κ_G used by the bending terms (after the k_ico option).
    pub kappa: f64,
    pub kappa_g: f64,
}

/// Every term's value at one point, and the total.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct TermValues {
    pub core: f64,
    pub mean: f64,
    pub gauss: f64,
    pub cone: f64,
    pub stretch: f64,
    pub bndry: f64,
    pub line: f64,
    pub total: f64,
}

/// The full state at one (δ/2, a).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Evaluation {
    pub core: CoreState,
    /// r0 of the tissue ring (if the scene has tissue terms).
    pub r0: Option<f64>,
    /// The buckling radius used (minimised or fixed).
    pub r_b: Option<f64>,
    pub terms: TermValues,
}

impl Scene {
    pub fn new(spec: SceneSpec) -> Result<Self> {
        let polygon = Polygon::new(spec.n)?;
        let tissue = Tissue::new(spec.tissue);
        let defect = spec.defect.unwrap_or(spec.tissue);
        let cell = DefectCell::new(polygon, defect, tissue.height, spec.options.free_cap)?;
        if !(spec.cap_tol > 0.0 && spec.cap_tol < 1e-2) {
            return Err(ContinuumError::Domain(format!(
                "cap tolerance must be in (0, 1e-2), got {}",
                spec.cap_tol
            )));
        }
        if !(spec.tau.is_finite() && spec.tau >= 0.0) {
            return Err(ContinuumError::Domain(format!(
                "line tension τ must be finite and >= 0, got {}",
                spec.tau
            )));
        }
        let all = |core| Terms {
            core,
            mean: true,
            gauss: true,
            cone: true,
            stretch: true,
            bndry: true,
            line: false,
        };
        let cone_angle = || -> Result<f64> {
            if !(polygon.q_s > 0.0) {
                return Err(ContinuumError::Domain(format!(
                    "an icosahedral tip needs a positive disclination (n < 6), got n = {}",
                    polygon.n
                )));
            }
            Ok(tissue::cone_outer_angle(polygon.q_s))
        };
        let screened = || -> Result<(f64, f64)> {
            let rbg_over_h = spec.rbg_over_h.ok_or_else(|| {
                ContinuumError::Domain("the screened and line scenes need R_bg/h̃".into())
            })?;
            params::positive("rbg_over_h", rbg_over_h)?;
            let r_b = 3.0 * tissue.r0_hex();
            let r_bg = rbg_over_h * tissue.height;
            if r_bg <= r_b {
                return Err(ContinuumError::Domain(format!(
                    "R_bg = {r_bg:.6} must exceed R_B = 3 r0_hex = {r_b:.6} (R_bg/h̃ > {:.6})",
                    r_b / tissue.height
                )));
            }
            Ok((r_b, (r_b / r_bg).asin()))
        };
        let (terms, rb, theta_b) = match spec.kind {
            SceneKind::Core => (
                Terms {
                    core: CoreTerm::Bubbly,
                    mean: false,
                    gauss: false,
                    cone: false,
                    stretch: false,
                    bndry: false,
                    line: false,
                },
                RbMode::Minimised,
                f64::NAN,
            ),
            SceneKind::TipVm => (all(CoreTerm::VertexLine), RbMode::Minimised, cone_angle()?),
            SceneKind::Tip => (all(CoreTerm::Bubbly), RbMode::Minimised, cone_angle()?),
            SceneKind::Screened | SceneKind::Line => {
                let (r_b, theta_b) = screened()?;
                let mut t = all(CoreTerm::Bubbly);
                t.cone = false;
                t.line = spec.kind == SceneKind::Line;
                (t, RbMode::Fixed(r_b), theta_b)
            }
        };
        let young = tissue.young_effective(spec.options.k_ico);
        let kappa = tissue.kappa_effective(spec.options.k_ico);
        let kappa_g = tissue.kappa_g_effective(spec.options.k_ico);
        Ok(Self {
            spec,
            polygon,
            tissue,
            cell,
            terms,
            rb,
            theta_b,
            young,
            kappa,
            kappa_g,
        })
    }

    /// The largest feasible half angle: the vertex line's end, and (with tissue) below θ_B.
    pub fn half_angle_max(&self) -> f64 {
        let v = self.cell.max_half_angle();
        if self.terms.has_tissue() {
            v.min(self.theta_b * (1.0 - 1e-9))
        } else {
            v
        }
    }

    /// The tissue ring's inner radius r0 under the r0 option.
    pub fn r0(&self, half_angle: f64, a: f64) -> f64 {
        let b = self.cell.basal_edge(half_angle, a);
        let eta = self.polygon.eta;
        match self.spec.options.r0 {
            R0Choice::Mid => eta * (a + b) / 2.0,
            R0Choice::Apical => eta * a,
            R0Choice::Basal => eta * b,
        }
    }

    /// The R_B-dependent tissue energy: E_mean's ρ² part + E_cone + E_stretch (those enabled).
    fn tissue_rb_part(&self, half_angle: f64, r0: f64, r_b: f64) -> Result<f64> {
        let arc = CapArc::new(r0, r_b, half_angle, self.theta_b)?;
        let mut e = 0.0;
        if self.terms.mean {
            e += self.kappa
                * std::f64::consts::PI
                * tissue::e_mean_rho_part(&arc, self.spec.options.formulas);
        }
        if self.terms.cone {
            e += tissue::e_cone(
                self.kappa,
                self.polygon.q_s,
                r_b,
                self.spec.options.formulas,
            );
        }
        if self.terms.stretch {
            e += tissue::e_stretch(self.young, self.polygon.q_s, half_angle, r0, r_b);
        }
        Ok(e)
    }

    /// The R_B the scene uses at (δ/2, r0): fixed, or the unique minimiser of the tissue energy.
    /// `hint`: a nearby R_B to start the search from (see [`minimise_rb`]).
    pub fn buckling_radius(&self, half_angle: f64, r0: f64, hint: Option<f64>) -> Result<f64> {
        match self.rb {
            RbMode::Fixed(r_b) => Ok(r_b),
            RbMode::Minimised => {
                minimise_rb(|r_b| self.tissue_rb_part(half_angle, r0, r_b), r0, hint)
            }
        }
    }

    /// The core state at (δ/2, a): the cap solve (bubbly) or the flat frustum on the vertex line.
    pub fn core_state(&self, half_angle: f64, a: f64) -> Result<CoreState> {
        self.cell.solve_with_tol(half_angle, a, self.spec.cap_tol)
    }

    /// Evaluate every enabled term at (δ/2, a). For tip-vm, `a` is ignored: the point is on the vertex line.
    pub fn evaluate(&self, half_angle: f64, a: f64) -> Result<Evaluation> {
        self.evaluate_hinted(half_angle, a, None)
    }

    /// [`Self::evaluate`] with a nearby R_B to start the R_B search from (landscape rows).
    pub fn evaluate_hinted(
        &self,
        half_angle: f64,
        a: f64,
        rb_hint: Option<f64>,
    ) -> Result<Evaluation> {
        let a = match self.terms.core {
            CoreTerm::VertexLine => self
                .cell
                .a_max(half_angle)
                .ok_or_else(|| infeasible("beyond the vertex line's end", half_angle, a))?,
            CoreTerm::Bubbly => a,
        };
        if self.terms.has_tissue() && half_angle >= self.theta_b {
            return Err(infeasible("δ/2 must stay below π/2 − γ/2", half_angle, a));
        }
        let core = self.core_state(half_angle, a)?;
        let mut t = TermValues {
            core: core.energy,
            ..Default::default()
        };
        let (mut r0_out, mut r_b_out) = (None, None);
        if self.terms.has_tissue() {
            let r0 = self.r0(half_angle, a);
            let r_b = self.buckling_radius(half_angle, r0, rb_hint)?;
            let arc = CapArc::new(r0, r_b, half_angle, self.theta_b)
                .map_err(|_| infeasible("R_B must exceed r0", half_angle, a))?;
            let opts = self.spec.options;
            if self.terms.mean {
                t.mean = tissue::e_mean(self.kappa, &arc, opts.formulas);
            }
            if self.terms.gauss {
                t.gauss = tissue::e_gauss(self.kappa_g, half_angle, self.theta_b);
            }
            if self.terms.cone {
                t.cone = tissue::e_cone(self.kappa, self.polygon.q_s, r_b, opts.formulas);
            }
            if self.terms.stretch {
                t.stretch = tissue::e_stretch(self.young, self.polygon.q_s, half_angle, r0, r_b);
            }
            if self.terms.bndry {
                t.bndry = tissue::e_bndry(
                    &self.polygon,
                    opts.bndry_faces,
                    self.tissue.height,
                    a,
                    half_angle,
                    r0,
                );
            }
            r0_out = Some(r0);
            r_b_out = Some(r_b);
        }
        if self.terms.line {
            t.line = tissue::e_line(self.polygon.n, self.spec.tau, a);
        }
        t.total = t.core + t.mean + t.gauss + t.cone + t.stretch + t.bndry + t.line;
        Ok(Evaluation {
            core,
            r0: r0_out,
            r_b: r_b_out,
            terms: t,
        })
    }

    /// Total energy at (δ/2, a).
    pub fn energy(&self, half_angle: f64, a: f64) -> Result<f64> {
        self.evaluate(half_angle, a).map(|e| e.terms.total)
    }
}
