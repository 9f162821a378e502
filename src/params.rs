//! Parameters: tensions, regular-polygon constants, mean-field tissue constants, and the model
//! options (the paper's ambiguous points, each a named choice with a documented default).
//!
//! Units: lateral tension Γ_l = 1, cell volume V = 1.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// An invalid parameter, named, with the value that was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("{name} must be a finite number > 0, got {value}")]
    NotPositive { name: &'static str, value: f64 },
    #[error("polygon needs n >= 3 sides, got {0}")]
    TooFewSides(u32),
    #[error("{name} must be finite, got {value}")]
    NotFinite { name: &'static str, value: f64 },
}

pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParamError::NotPositive { name, value })
    }
}

/// Apical and basal surface tensions of one cell, in units of the lateral tension Γ_l = 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tensions {
    /// Γ_a: apical (luminal, +z, the side toward which the tissue curves).
    pub gamma_a: f64,
    /// Γ_b: basal (outer).
    pub gamma_b: f64,
}

impl Tensions {
    /// Γ_a and Γ_b, both finite and > 0.
    pub fn new(gamma_a: f64, gamma_b: f64) -> Result<Self, ParamError> {
        Ok(Self {
            gamma_a: positive("gamma_a", gamma_a)?,
            gamma_b: positive("gamma_b", gamma_b)?,
        })
    }

    /// Γ_a = Γ_b = Γ, the paper's default (no apico-basal polarity).
    pub fn equal(gamma: f64) -> Result<Self, ParamError> {
        Self::new(gamma, gamma)
    }

    /// Γ_a + Γ_b, the combination the mean-field constants depend on.
    pub fn sum(&self) -> f64 {
        self.gamma_a + self.gamma_b
    }
}

/// Constants of a regular n-gon: area = ζ·edge², inradius = η·edge, topological charge q_s = (6 − n)/6.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Polygon {
    pub n: u32,
    /// ζ = n / (4 tan(π/n)).
    pub zeta: f64,
    /// η = 1 / (2 tan(π/n)).
    pub eta: f64,
    /// q_s = (6 − n)/6: the fraction of azimuthal material removed (1/6 for a pentagon).
    pub q_s: f64,
}

impl Polygon {
    pub fn new(n: u32) -> Result<Self, ParamError> {
        if n < 3 {
            return Err(ParamError::TooFewSides(n));
        }
        let tan = (PI / n as f64).tan();
        Ok(Self {
            n,
            zeta: n as f64 / (4.0 * tan),
            eta: 1.0 / (2.0 * tan),
            q_s: (6.0 - n as f64) / 6.0,
        })
    }

    pub fn pentagon() -> Self {
        Self::new(5).expect("n = 5 is valid")
    }

    pub fn hexagon() -> Self {
        Self::new(6).expect("n = 6 is valid")
    }

    /// Disclination angle s = 2π q_s.
    pub fn disclination(&self) -> f64 {
        2.0 * PI * self.q_s
    }
}

/// Mean-field constants of a hexagonal vertex-model tissue (`app:continuum_params`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tissue {
    pub tensions: Tensions,
    /// h̃ = 2^{1/3} 3^{-1/6} (Γ_a+Γ_b)^{2/3} (`eq:equilibrium_cell_height_hex`).
    pub height: f64,
    /// Lamé μ, with 2μ = λ = Γ_a + Γ_b (`eq:lame_coefficients_mean_field`).
    pub mu: f64,
    pub lambda: f64,
    /// 2D Young's modulus Y = 4μ(μ+λ)/(2μ+λ) = 3/2 (Γ_a+Γ_b) (`eq:youngs_poisson_mean_field`).
    pub young: f64,
    /// Poisson ratio ν = λ/(2μ+λ) = 1/2.
    pub poisson: f64,
    /// κ (`eq:kappa_kappag_mean_field`).
    pub kappa: f64,
    /// κ_G (`eq:kappa_kappag_mean_field`).
    pub kappa_g: f64,
    /// Nonlinearity correction of the icosahedral instability, k_ico = 1/2.
    pub k_ico: f64,
}

impl Tissue {
    pub fn new(tensions: Tensions) -> Self {
        let s = tensions.sum();
        let mu = s / 2.0;
        let lambda = s;
        let denom = 2f64.powf(1.0 / 3.0) * 3f64.powf(4.0 / 3.0);
        Self {
            tensions,
            height: 2f64.powf(1.0 / 3.0) * 3f64.powf(-1.0 / 6.0) * s.powf(2.0 / 3.0),
            mu,
            lambda,
            young: 4.0 * mu * (mu + lambda) / (2.0 * mu + lambda),
            poisson: lambda / (2.0 * mu + lambda),
            kappa: 9.0 / 8.0 * 1.26 / denom * s.powf(1.0 / 3.0),
            kappa_g: (s * s / 2.0 + 1.5 - 9.0 / 4.0 * 1.26) * s.powf(1.0 / 3.0) / denom,
            k_ico: 0.5,
        }
    }

    /// Inradius of a tissue hexagon of volume 1 and height h̃: sqrt(1/(h̃ ζ_6)) η_6.
    /// For Γ_a = Γ_b = Γ this is 3^{-1/6} 2^{-2/3} (2Γ)^{-1/3}.
    pub fn r0_hex(&self) -> f64 {
        let hex = Polygon::hexagon();
        (1.0 / (self.height * hex.zeta)).sqrt() * hex.eta
    }

    /// The Young's modulus the stretching term uses under the given option.
    pub fn young_effective(&self, k_ico: KIco) -> f64 {
        match k_ico {
            KIco::InYoung => self.k_ico * self.young,
            KIco::Off | KIco::InKappa | KIco::InBending => self.young,
        }
    }

    /// The bending rigidity κ the bending terms use under the given option.
    pub fn kappa_effective(&self, k_ico: KIco) -> f64 {
        match k_ico {
            KIco::InKappa | KIco::InBending => self.kappa / self.k_ico,
            KIco::Off | KIco::InYoung => self.kappa,
        }
    }

    /// The saddle-splay modulus κ_G the Gauss term uses under the given option.
    pub fn kappa_g_effective(&self, k_ico: KIco) -> f64 {
        match k_ico {
            KIco::InBending => self.kappa_g / self.k_ico,
            KIco::Off | KIco::InYoung | KIco::InKappa => self.kappa_g,
        }
    }
}

/// Which inner radius r0 of the tissue ring the defect cell's cut-out has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum R0Choice {
    /// Mid-plane inradius η(a+b)/2 (default; the boundary term's π r0 h̃ is half the lateral area of a
    /// circular cut-out of slant h̃).
    #[default]
    Mid,
    /// Apical inradius η a.
    Apical,
    /// Basal inradius η b.
    Basal,
}

/// Which face's cap height is the free unknown of the volume root; the other follows Young–Laplace
/// and takes the smaller root.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FreeCap {
    /// Reading II (default): the outer, larger basal face carries the free cap; the luminal apical
    /// cap takes the smaller root, so the luminal face is the one that collapses.
    #[default]
    Basal,
    /// Reading I: the apical cap is free, the basal cap takes the smaller root (leaves regions with no
    /// root: reported infeasible).
    Apical,
}

/// Where the nonlinearity correction k_ico = 1/2 enters (`app:continuum_params`: "a nonlinearity
/// correction for the icosahedral instability is necessary ... k_ico = 1/2"). The correction scales
/// the Föppl–von Kármán number Y R²/κ by k_ico; in the defect model, where the core energy is not
/// scaled, putting it on Y or on the bending rigidities are different models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum KIco {
    /// Not applied: Y = 3/2 (Γ_a+Γ_b), κ and κ_G as in `eq:kappa_kappag_mean_field` (the literal
    /// formulas; δ/2 at the tip stays ≈ 6° for every Γ).
    Off,
    /// On the stretching modulus: Y → k_ico Y.
    InYoung,
    /// On the mean bending rigidity only: κ → κ/k_ico.
    InKappa,
    /// On both bending moduli: κ → κ/k_ico and κ_G → κ_G/k_ico (default: the reading the discrete
    /// VM shells support, see `examples/arbiter.rs` and the README's claims table).
    #[default]
    InBending,
}

/// The printed formulas of the paper, or our corrected ones (SPEC.md errata).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Formulas {
    /// E_mean's ρ² term with 1/R0, cone prefactor f1²/sqrt(1+f1²) (default).
    #[default]
    Corrected,
    /// As printed: ρ² term without 1/R0 (real arcoth form), cone prefactor f1/sqrt(1+f1²).
    Printed,
}

/// How many lateral faces the first term of the boundary energy counts
/// (`eq:extrusion_boundary_defect_energy`: E_bndry = 5 h̃/4 (2a + h̃ sin(δ/2)/η) − π r0 h̃ as printed).
/// The printed 5 is a pentagon's face count; the screened section's hexagon paragraph updates η and ζ
/// for n = 6 but not that 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum BndryFaces {
    /// n, the defect's own number of lateral faces (default; SPEC.md's reading: the term is half the
    /// defect frustum's lateral area, which has n trapezoids).
    #[default]
    N,
    /// The printed literal 5 for every n: a hexagon then carries 5/6 of its lateral boundary energy.
    Five,
}

impl BndryFaces {
    /// The face count the boundary term uses for an n-gon.
    pub fn count(self, n: u32) -> u32 {
        match self {
            BndryFaces::N => n,
            BndryFaces::Five => 5,
        }
    }
}

/// The model options: every ambiguous reading of the paper, with defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(default)]
pub struct Options {
    pub r0: R0Choice,
    pub free_cap: FreeCap,
    pub k_ico: KIco,
    pub formulas: Formulas,
    /// The boundary term's face count; absent in JSON written before it existed, which then reads
    /// as the default `n`.
    #[serde(default)]
    pub bndry_faces: BndryFaces,
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn polygon_constants_match_the_papers_values() {
        let p = Polygon::pentagon();
        assert_relative_eq!(
            p.zeta,
            (5.0 * (5.0 + 2.0 * 5f64.sqrt())).sqrt() / 4.0,
            max_relative = 1e-14
        );
        assert_relative_eq!(
            p.eta,
            1.0 / (2.0 * (5.0 - 20f64.sqrt()).sqrt()),
            max_relative = 1e-14
        );
        let h = Polygon::hexagon();
        assert_relative_eq!(h.zeta, 3f64.powf(1.5) / 2.0, max_relative = 1e-14);
        assert_relative_eq!(h.eta, 3f64.sqrt() / 2.0, max_relative = 1e-14);
        assert_eq!(h.q_s, 0.0);
        assert_relative_eq!(Polygon::new(7).unwrap().q_s, -1.0 / 6.0);
        assert!(Polygon::new(2).is_err());
    }

    #[test]
    fn tissue_constants() {
        let g = 0.9;
        let t = Tissue::new(Tensions::equal(g).unwrap());
        assert_relative_eq!(t.young, 1.5 * 2.0 * g, max_relative = 1e-14);
        assert_relative_eq!(t.poisson, 0.5, max_relative = 1e-14);
        let r0 = 3f64.powf(-1.0 / 6.0) * 2f64.powf(-2.0 / 3.0) * (2.0 * g).powf(-1.0 / 3.0);
        assert_relative_eq!(t.r0_hex(), r0, max_relative = 1e-13);
        // A hexagon of inradius r0_hex and height h̃ has volume 1.
        let hex = Polygon::hexagon();
        let edge = t.r0_hex() / hex.eta;
        assert_relative_eq!(hex.zeta * edge * edge * t.height, 1.0, max_relative = 1e-13);
        assert!(Tensions::new(-1.0, 1.0).is_err());
        assert!(Tensions::new(f64::NAN, 1.0).is_err());
    }
}
