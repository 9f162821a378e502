//! [`RunSpec`]: everything that determines a shell run, as typed serde data. It is the cache key of
//! the figures' runs ([`super::cache`]) and what a checkpoint must match to be resumed
//! ([`super::checkpoint`]); `bubbly shell` builds one from its flags.

use super::error::{PipelineError, Result};
pub use crate::bvm::ladder::Tangential;
use crate::bvm::minimise::Method;
pub use crate::bvm::{BendingScheme, CellSet, SharedFace};
pub use crate::shell::io::CellAttributes;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Which shell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ShellSpec {
    /// Caspar–Klug (T1, T2): N = 10 T + 2 cells.
    CasparKlug { t1: u32, t2: u32 },
    /// Random (RSA + spherical Voronoi), relaxed with T1 flips.
    Random { n: usize, seed: u64 },
    /// A shell read from a file ([`FileFormat`]): its topology and positions; the run's tensions
    /// are the spec's (`gamma_a`, `gamma_b`, `cell_tensions`; Γ_l = 1), not the file's. No T1
    /// flips: the file's topology is kept.
    ///
    /// `hash` is the FNV-1a 64-bit hash of the file's bytes when the spec was made
    /// ([`ShellSpec::file`]), so the spec, and with it the cache key and a checkpoint's inputs,
    /// name the content and not only the path: a cached result is reused only for the same
    /// content, and a run refuses a file whose content changed since ([`PipelineError::FileChanged`]).
    /// The path is part of the key too (the same content under another path is another spec).
    File {
        path: PathBuf,
        format: FileFormat,
        hash: String,
    },
}

/// The formats a shell can be read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FileFormat {
    /// A Surface Evolver datafile of a cell monolayer ([`crate::shell::io::read`]): a VM
    /// configuration (level 0, centres at their corners' mean, or polygonal faces) starts from the
    /// VM like a built shell; a curved or refined BVM mesh starts the BVM at its own level.
    Fe,
    /// bubbly's own VM `.vtp` ([`crate::shell::io::read_vtp`]); a BVM `.vtp` is refused.
    Vtp,
    /// A JSON that carries a shell: a BVM mesh (checkpoint, result with `mesh`, a serialised
    /// mesh), which starts the BVM at its level, or a VM shell (`shell_cells` + `vm.x` of a
    /// pipeline result).
    Json,
}

impl FileFormat {
    pub fn name(self) -> &'static str {
        match self {
            FileFormat::Fe => "fe",
            FileFormat::Vtp => "vtp",
            FileFormat::Json => "json",
        }
    }
}

/// A file's content hash ([`ShellSpec::File`]): FNV-1a 64-bit of its bytes, as 16 hex digits.
pub fn content_hash(bytes: &[u8]) -> String {
    crate::hash::fnv1a_hex(bytes)
}

/// The file's bytes, with the error naming it.
pub(super) fn file_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| PipelineError::Read {
        path: path.to_path_buf(),
        source,
    })
}

impl ShellSpec {
    /// A file shell, its content hashed now (see [`ShellSpec::File`]).
    pub fn file(path: impl Into<PathBuf>, format: FileFormat) -> Result<Self> {
        let path = path.into();
        let hash = content_hash(&file_bytes(&path)?);
        Ok(ShellSpec::File { path, format, hash })
    }

    /// Short label for file names: `ck2_0`, `rand400s1`, `file-NAME-HASH8`.
    pub fn label(&self) -> String {
        match self {
            ShellSpec::CasparKlug { t1, t2 } => format!("ck{t1}_{t2}"),
            ShellSpec::Random { n, seed } => format!("rand{n}s{seed}"),
            ShellSpec::File { path, hash, .. } => {
                let stem: String = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
                    .chars()
                    .map(|c| {
                        if c.is_ascii_alphanumeric() || c == '_' {
                            c
                        } else {
                            '_'
                        }
                    })
                    .collect();
                format!("file-{stem}-{}", &hash[..hash.len().min(8)])
            }
        }
    }

    /// The name reports print: `ck 2,0`, `random 400 seed 1`, `file PATH`.
    pub fn name(&self) -> String {
        match self {
            ShellSpec::CasparKlug { t1, t2 } => format!("ck {t1},{t2}"),
            ShellSpec::Random { n, seed } => format!("random {n} seed {seed}"),
            ShellSpec::File { path, .. } => format!("file {}", path.display()),
        }
    }

    /// Number of cells, when the spec alone tells it (CK: 10 T + 2; random: n; a file: None).
    pub fn n_cells(&self) -> Option<usize> {
        match *self {
            ShellSpec::CasparKlug { t1, t2 } => {
                let (a, b) = (t1 as usize, t2 as usize);
                Some(10 * (a * a + a * b + b * b) + 2)
            }
            ShellSpec::Random { n, .. } => Some(n),
            ShellSpec::File { .. } => None,
        }
    }
}

/// What may change the cells' neighbour topology inside the BVM (after the VM start, whose random
/// shells always anneal with T1 flips, [`VmStart`]).
///
/// The default (serde, [`RunSpec::new`], the CLI) is `Fixed`: what the paper does ("this
/// topology is then fixed for the comparison between VM and BVM shapes"), what every spec written
/// before this field existed ran with (so cached results keep their meaning), and on the
/// T1-annealed random shells `T1` converges no more runs: there no lateral face narrows on both
/// sides (the junctions that vanish do so on one side only, apical 2e-4 against basal 1.3), so it
/// flips nothing and equals `Fixed` with `collapses` (docs/shells.md, "Topology policies").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Topology {
    // The variants' doc comments are also the CLI's help of `--topology`'s values.
    /// The VM's topology, as in the paper; vanishing elements are contracted only with
    /// `collapses` (`--collapses`).
    #[default]
    Fixed,
    /// At level 0, a lateral face narrower (mean of its apical and basal edge) than 0.1 of the
    /// mean junction length flips to the other pair of cells, and the minimisation goes on
    /// (`bvm::t1`; a pair that lost its face never gets it back, so flips cannot cycle); what flips
    /// cannot resolve (faces shrinking on one side only, vanishing polygons, folds) is contracted,
    /// as with `collapses`, which this policy implies.
    T1,
    /// Beyond the paper: vanishing elements are contracted (as with `collapses`, which this
    /// policy implies), and a vertex where four or more cells meet on one side splits there the
    /// other way when the two cells that would meet pull it open (`bvm::scutoid`): apical and
    /// basal neighbour pairs may differ. A pair that lost its junction on a side never gets one
    /// back there, so splits cannot cycle.
    Scutoid,
}

/// The VM start: the shell minimised as a vertex model at every cell volume 1 (the BVM's start,
/// as in the paper; a `--model vm` run is this stage alone).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VmStart {
    /// Projected-gradient tolerance of the VM minimisation.
    pub tol: f64,
    /// Its iteration limit (0: no minimisation, only the volume restoration).
    pub max_iter: usize,
    /// Random shells: rounds of T1 flips of edges shorter than `t1_length` between bounded
    /// minimisations ([`crate::shell::t1::minimise_with_t1`]); 0: keep the Voronoi topology (a
    /// plain minimisation). Caspar–Klug shells never flip.
    pub t1_rounds: usize,
    /// T1 threshold length of random shells.
    pub t1_length: f64,
}

impl Default for VmStart {
    /// Tolerance 1e-8, 20 000 iterations, 100 T1 rounds of edges below 0.05.
    fn default() -> Self {
        Self {
            tol: 1e-8,
            max_iter: 20_000,
            t1_rounds: 100,
            t1_length: 0.05,
        }
    }
}

/// Everything that determines a run (and its cache key).
///
/// A run: build the shell; minimise it as a VM ([`VmStart`]); convert it to level 0 of the BVM
/// (every polygon a fan around a free centre point); apply the BVM options (the pentagons' own
/// tensions, a lumen at V/V_VM, κ_if, basal line tension τ); minimise; refine and minimise again
/// until `level`. Levels 0–1 are plain minimisations by `method` (with collapse handling if
/// `collapses`); levels ≥ 2 follow `tangential`.
///
/// **Defect tensions, one rule.** The pentagons' (five-neighbour cells') own tensions in the BVM
/// (the VM start keeps Γ_a, Γ_b everywhere):
///
/// - apical Γ_a^(5) = `defect_gamma_a`, else `defect_gamma`, else `gamma_a`;
/// - basal Γ_b^(5) = `defect_gamma_b`, else `defect_gamma`, else `gamma_b`.
///
/// So `defect_gamma` is the paper's Γ^(5)_defect, "the apical and basal defect tension" lowered in
/// `sec:bvm` (`fig:critical_tension_defect` c–e; Γ^(5) = Γ_a^(5) = Γ_b^(5) in
/// `fig:modulation_pressure_rigidity` f), and `defect_gamma_b` alone is that figure's panel g
/// (only the pentagons' basal, outer tension changed). [`RunSpec::defect_tensions`] is the rule's
/// one implementation; the CLI's `--defect-gamma` and `--defect-gamma-b` set the two fields.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    pub shell: ShellSpec,
    /// Apical (luminal) and basal (outer) tension of every cell; ΔΓ = Γ_a − Γ_b.
    pub gamma_a: f64,
    pub gamma_b: f64,
    /// The pentagons' apical and basal tension Γ^(5) (see the rule above; None: Γ_a, Γ_b).
    pub defect_gamma: Option<f64>,
    /// The pentagons' apical tension, overriding `defect_gamma` on the apical side.
    pub defect_gamma_a: Option<f64>,
    /// The pentagons' basal tension, overriding `defect_gamma` on the basal side.
    pub defect_gamma_b: Option<f64>,
    /// Luminal volume constraint V/V_VM (None: no lumen body).
    pub lumen_ratio: Option<f64>,
    /// Interfacial bending rigidity κ_if.
    pub kappa: f64,
    /// Basal line tension τ.
    pub line_tension: f64,
    /// Final refinement level (0: the VM's polygons with free centre points).
    pub level: usize,
    /// Projected-gradient tolerance of each BVM level.
    pub tol: f64,
    /// Iteration limit per BVM level (the deterministic limit).
    pub max_iter: usize,
    /// Wall-clock limit in seconds of the VM start and of each BVM level (the safety net; None:
    /// unlimited).
    pub max_seconds: Option<f64>,
    /// The BVM minimiser at levels 0–1 (and of the inner solves at levels ≥ 2).
    pub method: Method,
    /// Vertex placement at levels ≥ 2.
    pub tangential: Tangential,
    /// Contract vanishing junction edges and faces and resolve folds
    /// ([`crate::bvm::collapse`]), as Surface Evolver users do with `t` and `w`: inside the
    /// minimisation at levels 0–1 (and at levels ≥ 2 with [`Tangential::Free`]), between the
    /// averaging rounds at levels ≥ 2 with [`Tangential::Average`].
    pub collapses: bool,
    /// The topology policy inside the BVM (absent in older specs: [`Topology::Fixed`]).
    #[serde(default)]
    pub topology: Topology,
    /// The VM start.
    pub vm: VmStart,
    /// Per-cell tensions (cell, Γ_a, Γ_b) overriding `gamma_a`, `gamma_b` for the cells listed,
    /// in the VM start and in the BVM (where they also override the defect-tension rule). Empty:
    /// none (and then absent from the spec's JSON, so existing cache keys are unchanged).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cell_tensions: Vec<(usize, f64, f64)>,
    /// Per-cell attributes (Γ_a, Γ_b, κ_if, flat; an unset one is the run's default for that
    /// cell), applied after `cell_tensions` and the class options: a listed κ_if or flatness
    /// overrides `kappa`/`bending_cells` and `flat` for that cell. Empty: absent from the JSON.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cell_attributes: Vec<CellAttributes>,
    /// Stop the ladder at the first level that does not converge instead of refining its
    /// unconverged minimum (false, the default, is absent from the JSON: existing keys unchanged).
    /// Why: a level started from an unconverged one costs its whole round limit and measures
    /// nothing a comparison can use.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub stop_unconverged: bool,
    /// The cells whose faces stay flat (the VM's) in the BVM: a bubbly cell in a VM tissue when
    /// the others are flat ([`CellSet::None`], the default, is absent from the JSON).
    #[serde(default, skip_serializing_if = "CellSet::is_none")]
    pub flat: CellSet,
    /// Keep `flat`'s cells (and a per-cell file's flat ones) flat only at the levels below this
    /// one: the last of them is minimised with flat faces and made curved before it is refined
    /// (None, the default: flat at every level; absent from the JSON then). Why: continuation
    /// from the VM's faces, the κ_if → ∞ limit of stiffened cells, which converges where
    /// switching on κ_if on a coarse curved level does not ((12,0), κ_if = 5 on the hexagons,
    /// level 0: |p| = 0.2 after 220 steps; docs/shells.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flat_below: Option<usize>,
    /// A lateral face between a flat and a curved cell (default flat; absent from the JSON then).
    #[serde(default, skip_serializing_if = "SharedFace::is_default")]
    pub shared_face: SharedFace,
    /// The cells whose interfaces carry κ_if (default every cell; absent from the JSON then).
    #[serde(default = "CellSet::all", skip_serializing_if = "CellSet::is_all")]
    pub bending_cells: CellSet,
    /// Continuation in κ_if: every level is minimised at κ_if/10^r, …, κ_if/10, κ_if, each stage
    /// from the last one's minimum (0, the default: κ_if at once; absent from the JSON then).
    /// Why: a refined level starts from the level below, whose coarse fans carry creases that
    /// only the finer level's bending sees (the (2,0) shell with κ_if = 10 on the hexagons: 0.04
    /// of bending before refining, 70 after), and a stiff term switched on at full strength
    /// there tangles the mesh (docs/shells.md, "Bending by continuation").
    #[serde(default, skip_serializing_if = "is_zero")]
    pub bending_ramp: u32,
    /// The discretisation of H at a bending vertex (default `star_perp`, what runs without this
    /// field were made with; absent from the JSON then, so existing keys are unchanged).
    #[serde(default, skip_serializing_if = "BendingScheme::is_star_perp")]
    pub bending_scheme: BendingScheme,
    /// Newton steps each averaged round of a regularised level may take before the next averaging
    /// (None: [`crate::bvm::regularise::RegulariseOptions`]' default 8; absent from the JSON then).
    /// Why more: a stiff bending level whose rounds never let the normal solve converge is
    /// pushed off by every averaging and climbs (docs/shells.md, "Model (b)").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub round_steps: Option<usize>,
    /// Remesh the curved interfaces at levels >= 1 ([`crate::bvm::remesh`], default options):
    /// between the averaging rounds of a regularised level, and when a plain level's
    /// minimisation stops (after its collapses). Off (the default) is absent from the JSON, so
    /// existing keys are unchanged.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub remesh: bool,
    /// With contractions at a regularised level: check for a due contraction or fold every this
    /// many steps of a round's solve and end the solve there
    /// ([`crate::bvm::regularise::RegulariseOptions::collapse_check_every`]; 0, the default: at
    /// the round's end only, absent from the JSON then, so existing keys are unchanged).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub collapse_check_every: u32,
    /// Contractions merge a face closed onto a line into one point, corners included, instead
    /// of zipping it onto the line ([`crate::bvm::collapse::CollapseOptions::zip_lines`] off).
    /// Off (zip, the default) is absent from the JSON.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub no_zip: bool,
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

impl RunSpec {
    /// A run with the paper's defaults: Γ_a = Γ_b = `gamma`, no lumen, κ_if = τ = 0, no defect
    /// tensions; BVM tolerance 1e-5, 4000 iterations and 60 s per level, the default minimiser,
    /// tangential averaging at levels ≥ 2, no collapses; [`VmStart::default`].
    pub fn new(shell: ShellSpec, gamma: f64, level: usize) -> Self {
        Self {
            shell,
            gamma_a: gamma,
            gamma_b: gamma,
            defect_gamma: None,
            defect_gamma_a: None,
            defect_gamma_b: None,
            lumen_ratio: None,
            kappa: 0.0,
            line_tension: 0.0,
            level,
            tol: 1e-5,
            max_iter: 4000,
            max_seconds: Some(60.0),
            method: Method::default(),
            tangential: Tangential::default(),
            collapses: false,
            topology: Topology::Fixed,
            vm: VmStart::default(),
            cell_tensions: Vec::new(),
            cell_attributes: Vec::new(),
            stop_unconverged: false,
            flat: CellSet::None,
            flat_below: None,
            shared_face: SharedFace::Flat,
            bending_cells: CellSet::All,
            bending_ramp: 0,
            bending_scheme: BendingScheme::StarPerp,
            round_steps: None,
            remesh: false,
            collapse_check_every: 0,
            no_zip: false,
        }
    }

    /// The largest κ_if of any cell: `kappa`, or a per-cell file's.
    pub fn max_kappa(&self) -> f64 {
        self.cell_attributes
            .iter()
            .filter_map(|c| c.kappa_if)
            .fold(self.kappa, f64::max)
    }

    /// What converges a bending run, the CLI's and the API's defaults when it has κ_if: every
    /// level averaged (level 0's fan centres too), κ_if reached by [`RunSpec::auto_bending_ramp`],
    /// [`RunSpec::auto_round_steps`] per averaged round, the `star` scheme (docs/shells.md,
    /// "Bending by continuation", "Two bending schemes", "Model (b)"). Set `flat_below` first.
    pub fn bending_defaults(&mut self) {
        self.tangential = Tangential::EveryLevel;
        self.bending_ramp = self.auto_bending_ramp();
        self.round_steps = self.auto_round_steps();
        self.bending_scheme = crate::bvm::BendingScheme::Star;
    }

    /// Decades of a κ_if ramp that start it one decade below κ_if = 1 (at most κ_if/10): the
    /// CLI's and the API's default for a bending run. None (0) from a flat start (`flat_below`):
    /// there the ramp's first stage stalled ((3,0), κ_if = 5 on the hexagons, Γ = 0.6, level 2)
    /// and κ_if at once converges (docs/shells.md, "Model (b)").
    pub fn auto_bending_ramp(&self) -> u32 {
        let k = self.max_kappa();
        if k > 0.0 && self.flat_below.is_none() {
            (k.log10().ceil().max(0.0) as u32 + 1).min(MAX_BENDING_RAMP)
        } else {
            0
        }
    }

    /// Newton steps per averaged round for a bending run: 60 from a flat start, where 8 let the
    /// rounds climb; otherwise the default (None: 8).
    pub fn auto_round_steps(&self) -> Option<usize> {
        (self.max_kappa() > 0.0 && self.flat_below.is_some()).then_some(FLAT_START_ROUND_STEPS)
    }

    /// The factors on κ_if of a level's stages ([`RunSpec::bending_ramp`]): the last is 1.
    pub fn bending_scales(&self) -> Vec<f64> {
        let r = if self.max_kappa() > 0.0 {
            self.bending_ramp
        } else {
            0
        };
        (0..=r as i32).rev().map(|k| 10f64.powi(-k)).collect()
    }

    /// Short label for file names and logs ([`ShellSpec::label`]).
    pub fn label(&self) -> String {
        self.shell.label()
    }

    /// The pentagons' (apical, basal) tensions in the BVM, or None when no defect tension is
    /// given (every cell keeps Γ_a, Γ_b): the rule of the type's doc comment.
    pub fn defect_tensions(&self) -> Option<(f64, f64)> {
        if self.defect_gamma.is_none()
            && self.defect_gamma_a.is_none()
            && self.defect_gamma_b.is_none()
        {
            return None;
        }
        Some((
            self.defect_gamma_a
                .or(self.defect_gamma)
                .unwrap_or(self.gamma_a),
            self.defect_gamma_b
                .or(self.defect_gamma)
                .unwrap_or(self.gamma_b),
        ))
    }

    /// Whether vanishing elements are contracted: asked for, or implied by [`Topology::T1`] or
    /// [`Topology::Scutoid`].
    pub fn contracts(&self) -> bool {
        self.collapses || self.topology != Topology::Fixed
    }

    /// The contractions' settings: the defaults, with the fold flips' tabu under the `scutoid`
    /// policy (its splits made the flips cycle; the fixed policy's runs keep their results), and
    /// there without the zip of faces closed onto a line: with it that policy's runs end lower
    /// but converge less (100 cells, seed 1, Γ = 0.9, level 0: E = 339.03 with |p| = 4.4 at 300 s,
    /// against 345.3546314138 converged; docs/shells.md).
    pub fn collapse_options(&self) -> crate::bvm::collapse::CollapseOptions {
        let scutoid = self.topology == Topology::Scutoid;
        crate::bvm::collapse::CollapseOptions {
            fold_tabu: scutoid,
            zip_lines: !scutoid && !self.no_zip,
            ..Default::default()
        }
    }

    /// The scutoid splits' settings, if the policy makes them.
    pub fn scutoids(&self) -> Option<crate::bvm::scutoid::ScutoidOptions> {
        (self.topology == Topology::Scutoid).then(Default::default)
    }

    /// Refuse a spec no run can honour (the errors name the fields).
    pub fn check(&self) -> Result<()> {
        let positive = [
            ("gamma_a", self.gamma_a),
            ("gamma_b", self.gamma_b),
            ("tol", self.tol),
            ("vm.tol", self.vm.tol),
            ("vm.t1_length", self.vm.t1_length),
        ]
        .into_iter()
        .chain(self.max_seconds.map(|t| ("max_seconds", t)))
        .chain(self.lumen_ratio.map(|r| ("lumen_ratio", r)))
        .map(|(f, v)| (f, v, v > 0.0, "> 0"));
        let nonneg = [("kappa", self.kappa), ("line_tension", self.line_tension)]
            .into_iter()
            .chain(self.defect_gamma.map(|g| ("defect_gamma", g)))
            .chain(self.defect_gamma_a.map(|g| ("defect_gamma_a", g)))
            .chain(self.defect_gamma_b.map(|g| ("defect_gamma_b", g)))
            .map(|(f, v)| (f, v, v >= 0.0, ">= 0"));
        if self.bending_ramp > MAX_BENDING_RAMP {
            return Err(PipelineError::BadValue {
                field: "bending_ramp",
                value: self.bending_ramp as f64,
                need: "<= 6",
            });
        }
        if self.round_steps == Some(0) {
            return Err(PipelineError::BadValue {
                field: "round_steps",
                value: 0.0,
                need: ">= 1",
            });
        }
        if self.topology == Topology::Scutoid && !(self.flat.is_none() && self.flat_below.is_none())
        {
            // The splits are made on curved faces only (a flat face's fan has no room to open).
            return Err(PipelineError::Conflict(
                "--topology scutoid needs curved faces (no --flat, no flat_below)",
            ));
        }
        if let Some(b) = self.flat_below {
            if b == 0 || b > self.level {
                return Err(PipelineError::BadValue {
                    field: "flat_below",
                    value: b as f64,
                    need: "a refined level of the run: 1..=level",
                });
            }
        }
        for (field, value, ok, need) in positive.chain(nonneg) {
            if !(value.is_finite() && ok) {
                return Err(PipelineError::BadValue { field, value, need });
            }
        }
        let tensions = self.cell_tensions.iter().map(|&(c, a, b)| {
            (
                c,
                [
                    ("cell_tensions gamma_a", Some(a)),
                    ("cell_tensions gamma_b", Some(b)),
                ]
                .to_vec(),
            )
        });
        let attributes = self.cell_attributes.iter().map(|a| {
            (
                a.cell,
                [
                    ("cell_attributes gamma_a", a.gamma_a),
                    ("cell_attributes gamma_b", a.gamma_b),
                    ("cell_attributes kappa_if", a.kappa_if),
                ]
                .to_vec(),
            )
        });
        for (list, rows) in [
            ("cell_tensions", tensions.collect::<Vec<_>>()),
            ("cell_attributes", attributes.collect()),
        ] {
            let mut seen = std::collections::HashSet::new();
            for (c, values) in rows {
                for (field, value) in values {
                    if let Some(value) = value.filter(|v| !(v.is_finite() && *v >= 0.0)) {
                        return Err(PipelineError::BadValue {
                            field,
                            value,
                            need: ">= 0",
                        });
                    }
                }
                if !seen.insert(c) {
                    return Err(PipelineError::CellTension {
                        list,
                        cell: c,
                        problem: "is listed twice".into(),
                    });
                }
            }
        }
        if self.level > MAX_LEVEL {
            return Err(PipelineError::LevelTooFine {
                level: self.level,
                max: MAX_LEVEL,
            });
        }
        Ok(())
    }
}

/// The finest refinement level a run accepts.
pub const MAX_LEVEL: usize = 5;

/// [`RunSpec::auto_round_steps`] of a flat start with bending.
pub const FLAT_START_ROUND_STEPS: usize = 60;

/// Most decades of [`RunSpec::bending_ramp`] (κ_if/10⁶ is no bending at any tension in range).
pub const MAX_BENDING_RAMP: u32 = 6;
