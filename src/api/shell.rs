//! The shell call: a VM or BVM run from the CLI's flags (serde, snake_case, with the CLI's
//! defaults) through [`crate::pipeline`], reported as JSON beside the relaxed mesh.

use super::{ApiError, Report, Result, in_range, input, positive_up_to, tension, tension_opt};
use crate::pipeline::{
    self, BendingScheme, BvmRun, CellSet, Event, FileFormat, Method, PipelineError, RunOptions,
    RunSpec, SharedFace, ShellSpec, Tangential, Topology, VmRun, VmStart,
};
use crate::shell::io::Summary;
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::path::PathBuf;

/// Which discrete model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Model {
    /// Vertex model: every polygon flat-triangulated around its corners' mean.
    #[default]
    Vm,
    /// Bubbly vertex model: free triangulation points, refinement, curved interfaces.
    Bvm,
}

/// The BVM minimisers, by the CLI's names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum MethodName {
    /// Projected L-BFGS.
    Lbfgs,
    /// Projected Newton (sparse KKT, Levenberg–Marquardt shift).
    Newton,
    /// L-BFGS, then Newton once the projected gradient is small.
    Auto,
    /// Newton, falling back to L-BFGS.
    NewtonOrLbfgs,
}

impl MethodName {
    pub fn method(self) -> Method {
        match self {
            MethodName::Lbfgs => Method::Lbfgs,
            MethodName::Newton => Method::Newton,
            MethodName::Auto => Method::Auto,
            MethodName::NewtonOrLbfgs => Method::NewtonOrLbfgs,
        }
    }
}

/// A shell run as the CLI's flags give it (`bubbly shell`'s arguments are this struct's, derived
/// with the `cli` feature: each field's doc comment is its flag's help). `None` fields take the
/// model's default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(default)]
pub struct ShellInput {
    /// Discrete model.
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value_t = Model::Vm))]
    pub model: Model,
    /// Caspar–Klug indices "T1,T2" (N = 10T + 2 cells). Default 8,0 (VM) or 2,0 (BVM) unless
    /// --random is given.
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse_ck))]
    pub ck: Option<[u32; 2]>,
    /// Random shell of this many cells (RSA + spherical Voronoi) instead of a CK shell.
    #[cfg_attr(feature = "cli", arg(long))]
    pub random: Option<usize>,
    /// Seed of the random shell.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = ShellInput::default().seed))]
    pub seed: u64,
    /// Γ_a = Γ_b = Γ (units of Γ_l), in [1e-2, 1e2].
    #[cfg_attr(feature = "cli", arg(long, default_value_t = ShellInput::default().gamma))]
    pub gamma: f64,
    /// Apical tension Γ_a (units of Γ_l; overrides --gamma on the apical side).
    #[cfg_attr(feature = "cli", arg(long))]
    pub gamma_a: Option<f64>,
    /// Basal tension Γ_b (units of Γ_l; overrides --gamma on the basal side).
    #[cfg_attr(feature = "cli", arg(long))]
    pub gamma_b: Option<f64>,
    /// Projected-gradient norm |p| at which a minimisation has converged (each BVM level; units of
    /// Γ_l V^{1/3}) [default: 1e-8 (VM) or 1e-6 (BVM)].
    #[cfg_attr(feature = "cli", arg(long))]
    pub tol: Option<f64>,
    /// Iteration limit per minimisation (per level): what decides a run's result.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = ShellInput::default().max_iter))]
    pub max_iter: usize,
    /// Wall-clock safety net in seconds per level: a run stopped by it is reported unconverged
    /// (exit 3), and its numbers depend on the machine's speed [default: none].
    #[cfg_attr(feature = "cli", arg(long))]
    pub max_seconds: Option<f64>,
    /// Random shells: flip edges shorter than this (units of V^{1/3}) by T1 transitions between VM
    /// minimisation rounds.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = ShellInput::default().t1_length))]
    pub t1_length: f64,
    /// Random shells: keep the Voronoi topology (no T1 transitions).
    #[cfg_attr(feature = "cli", arg(long))]
    pub no_t1: bool,
    /// Skip the minimisation (measure and export the initial, volume-restored shell; VM only).
    #[cfg_attr(feature = "cli", arg(long))]
    pub no_minimise: bool,
    /// BVM: refinement levels after level 0 (each triangle into four) [default: 1].
    #[cfg_attr(feature = "cli", arg(long))]
    pub refine: Option<usize>,
    /// BVM: interfacial bending rigidity κ_if (H = c1 + c2; units of Γ_l V^{2/3}) [default: 0].
    #[cfg_attr(feature = "cli", arg(long))]
    pub bending: Option<f64>,
    /// BVM: luminal volume constraint V/V_VM (a lumen body; none if not given).
    #[cfg_attr(feature = "cli", arg(long))]
    pub lumen_ratio: Option<f64>,
    /// BVM: line tension τ on each basal junction edge (each edge once; units of Γ_l V^{1/3})
    /// [default: 0].
    #[cfg_attr(feature = "cli", arg(long, alias = "tau"))]
    pub line_tension: Option<f64>,
    /// BVM: the pentagons' own tension Γ_defect on both faces (units of Γ_l; the VM start keeps
    /// the tissue's Γ).
    #[cfg_attr(feature = "cli", arg(long, alias = "defect-gamma"))]
    pub gamma_defect: Option<f64>,
    /// BVM: the pentagons' basal tension Γ_b^(5) (overrides --gamma-defect on the basal face).
    #[cfg_attr(feature = "cli", arg(long, alias = "defect-gamma-b"))]
    pub gamma_defect_b: Option<f64>,
    /// BVM: minimiser [default: newton-or-lbfgs: Newton, falling back to L-BFGS from the start when
    /// it does not converge in 100 steps].
    #[cfg_attr(feature = "cli", arg(long, value_enum))]
    pub method: Option<MethodName>,
    /// BVM: contract vanishing elements [default: true; false is the CLI's `--no-collapses`]. Two
    /// flags set it (`--collapses`, `--no-collapses`: the CLI's own).
    #[cfg_attr(feature = "cli", arg(skip))]
    pub collapses: Option<bool>,
    /// BVM: vertex placement at refined levels [default: average-all: regularised from level 1,
    /// the scheme that converges Caspar–Klug shells; with bending: every-level].
    #[cfg_attr(feature = "cli", arg(long, value_enum))]
    pub tangential: Option<Tangential>,
    /// BVM: topology policy [default: fixed].
    #[cfg_attr(feature = "cli", arg(long, value_enum))]
    pub topology: Option<Topology>,
    /// Read the shell from a Surface Evolver datafile of a cell monolayer (bodies = cells, faces
    /// with tensions; bubbly's --fe output or OrganoidChaste's) instead of building one. A VM
    /// configuration starts from the VM; a curved or refined BVM mesh (--model bvm) starts the
    /// BVM at its own level (--refine defaults to it). Topology and positions come from the file,
    /// tensions from --gamma/--gamma-a/--gamma-b/--cell-tensions/--cell-attributes (Γ_l = 1);
    /// positions are scaled so that the mean cell volume is 1.
    #[cfg_attr(feature = "cli", arg(long, value_name = "FILE",
        conflicts_with_all = ["ck", "random", "from_vtp", "from_json"]))]
    pub from_fe: Option<PathBuf>,
    /// Read the shell from bubbly's own .vtp (--vtp): a VM one, or a BVM one (started at its level,
    /// as a --fe file; a mesh whose collapses or scutoid splits changed its topology starts there
    /// without a VM start).
    #[cfg_attr(feature = "cli", arg(long, value_name = "FILE",
        conflicts_with_all = ["ck", "random", "from_json"]))]
    pub from_vtp: Option<PathBuf>,
    /// Read the shell from a JSON that carries one: a --checkpoint file or a pipeline result (the
    /// figures' cache). The --json summaries carry no topology and cannot be read.
    #[cfg_attr(feature = "cli", arg(long, value_name = "FILE", conflicts_with_all = ["ck", "random"]))]
    pub from_json: Option<PathBuf>,
    /// Per-cell tensions: a CSV of lines "cell,gamma_a,gamma_b" (cell = bubbly's 0-based cell
    /// index, e.g. the VTK cell_id; an optional header line). Listed cells override --gamma* in
    /// the VM start and in the BVM (and the defect tensions there).
    #[cfg_attr(
        feature = "cli",
        arg(long, value_name = "FILE.csv", conflicts_with = "cell_attributes")
    )]
    pub cell_tensions: Option<PathBuf>,
    /// Per-cell attributes: a CSV whose header names its columns, "cell" and any of gamma_a,
    /// gamma_b, kappa_if, flat (true/false/1/0); an empty field keeps the run's default for that
    /// cell. Listed values override --gamma*, the defect tensions, --bending/--bending-cells and
    /// --flat for those cells (kappa_if and flat=false need --model bvm).
    #[cfg_attr(feature = "cli", arg(long, value_name = "FILE.csv"))]
    pub cell_attributes: Option<PathBuf>,
    /// BVM: the cells whose faces stay flat (the VM's: no free points, straight edges), so a
    /// bubbly cell sits in a VM tissue: none, all, hexagons, pentagons, non-pentagons, or cell
    /// indices 0,7,12 [default: none].
    #[cfg_attr(feature = "cli", arg(long))]
    pub flat: Option<CellSet>,
    /// BVM: keep --flat's cells flat only at the levels below this one, then curved: a
    /// continuation from the VM's faces (the κ_if → ∞ limit) for stiffened cells, e.g. --flat
    /// hexagons --flat-below 1 --bending 5 --bending-cells hexagons [default: flat at every
    /// level].
    #[cfg_attr(feature = "cli", arg(long, value_name = "LEVEL"))]
    pub flat_below: Option<usize>,
    /// BVM: a lateral face between a flat and a curved cell: flat (the continuum core's flat
    /// lateral faces) or curved [default: flat].
    #[cfg_attr(feature = "cli", arg(long))]
    pub shared_face: Option<SharedFace>,
    /// BVM: the cells whose interfaces carry --bending (a lateral face takes the mean of its two
    /// cells'): the classes of --flat or indices [default: all].
    #[cfg_attr(feature = "cli", arg(long))]
    pub bending_cells: Option<CellSet>,
    /// BVM: continuation in κ_if: each level minimised at --bending/10^N, …, /10, then in full,
    /// each stage from the last one's minimum (stiff bending switched on at once on a refined
    /// level tangles its mesh) [default with bending: ⌈log10 κ_if⌉ + 1, at least 1; 0 from a flat
    /// start, --flat-below].
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub bending_ramp: Option<u32>,
    /// BVM: the discretisation of the mean curvature H at a bending vertex [default with
    /// bending: star, what converges stiff bending under the averaged rounds (docs/shells.md)].
    #[cfg_attr(feature = "cli", arg(long, value_enum))]
    pub bending_scheme: Option<BendingScheme>,
    /// BVM: Newton steps per averaged round of a regularised level before the next averaging
    /// [default: 8; 60 with bending from a flat start, --flat-below, where 8 let the rounds
    /// climb: docs/shells.md, "Model (b)"]
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub round_steps: Option<usize>,
    /// BVM: remesh the curved interfaces at levels >= 1 (flips, collapses, splits inside
    /// polygons) [default: off; then absent from the JSON, so sweep keys are unchanged].
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub remesh: bool,
    /// BVM: at a regularised level with contractions, look for a due contraction every N steps
    /// of a round's solve and contract there [default: 0, at each round's end only. 1 took the
    /// 400-cell level 1 from 6666 steps to 684 and halved the CPU on the random shells measured,
    /// to other fixed-topology minima; not the default because a re-read of its (2,0) minimum
    /// moves: docs/shells.md]
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub collapse_check_every: Option<u32>,
    /// BVM: merge a face closed onto a line into one point with its corners, as before the zip
    /// [default: off, a two-corner face is zipped onto its line; `scutoid` never zips]
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub no_zip: bool,
}

/// `--ck T1,T2`: the Caspar–Klug indices.
pub fn parse_ck(s: &str) -> std::result::Result<[u32; 2], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let p = |t: &str| {
        t.parse::<u32>()
            .map_err(|_| format!("--ck expects non-negative integers T1,T2, got '{s}'"))
    };
    match parts.as_slice() {
        [a, b] => Ok([p(a)?, p(b)?]),
        _ => Err(format!("--ck expects T1,T2 (e.g. 8,0), got '{s}'")),
    }
}

impl Default for ShellInput {
    fn default() -> Self {
        Self {
            model: Model::Vm,
            ck: None,
            random: None,
            seed: 1,
            gamma: 0.9,
            gamma_a: None,
            gamma_b: None,
            tol: None,
            max_iter: 100_000,
            max_seconds: None,
            t1_length: 0.05,
            no_t1: false,
            no_minimise: false,
            refine: None,
            bending: None,
            lumen_ratio: None,
            line_tension: None,
            gamma_defect: None,
            gamma_defect_b: None,
            method: None,
            collapses: None,
            tangential: None,
            topology: None,
            from_fe: None,
            from_vtp: None,
            from_json: None,
            cell_tensions: None,
            cell_attributes: None,
            flat: None,
            flat_below: None,
            shared_face: None,
            bending_cells: None,
            bending_ramp: None,
            bending_scheme: None,
            round_steps: None,
            remesh: false,
            collapse_check_every: None,
            no_zip: false,
        }
    }
}

/// A library error: a spec outside its range, an unreadable input file or a checkpoint that
/// cannot be resumed is the user's input.
pub fn pipeline_error(e: PipelineError) -> ApiError {
    match e {
        PipelineError::BadValue { .. }
        | PipelineError::LevelTooFine { .. }
        | PipelineError::Param(_)
        | PipelineError::Read { .. }
        | PipelineError::Checkpoint { .. }
        | PipelineError::Import(_)
        | PipelineError::FileChanged { .. }
        | PipelineError::CellTension { .. }
        | PipelineError::Conflict(_)
        | PipelineError::LevelBelowFile { .. } => input(e),
        PipelineError::Halted { checkpoints } => ApiError::Halted { checkpoints },
        e => super::failed(e),
    }
}

impl ShellInput {
    /// The options' names (the CLI's flags in snake_case; Python's `relax` keywords), from the
    /// struct itself ([`super::field_names`]).
    pub fn fields() -> &'static [&'static str] {
        super::field_names::<ShellInput>()
    }

    pub fn tol(&self) -> f64 {
        self.tol.unwrap_or(match self.model {
            Model::Vm => 1e-8,
            Model::Bvm => 1e-6,
        })
    }

    /// The BVM flags given to a VM run.
    fn bvm_only_given(&self) -> Option<&'static str> {
        [
            ("refine", self.refine.is_some()),
            ("bending", self.bending.is_some()),
            ("lumen-ratio", self.lumen_ratio.is_some()),
            ("line-tension", self.line_tension.is_some()),
            ("gamma-defect", self.gamma_defect.is_some()),
            ("gamma-defect-b", self.gamma_defect_b.is_some()),
            ("method", self.method.is_some()),
            ("tangential", self.tangential.is_some()),
            ("topology", self.topology.is_some()),
            ("collapses", self.collapses == Some(true)),
            ("no-collapses", self.collapses == Some(false)),
            ("flat", self.flat.is_some()),
            ("flat-below", self.flat_below.is_some()),
            ("shared-face", self.shared_face.is_some()),
            ("bending-cells", self.bending_cells.is_some()),
            ("bending-ramp", self.bending_ramp.is_some()),
            ("bending-scheme", self.bending_scheme.is_some()),
            ("round-steps", self.round_steps.is_some()),
            ("remesh", self.remesh),
            ("collapse-check-every", self.collapse_check_every.is_some()),
            ("no-zip", self.no_zip),
        ]
        .into_iter()
        .find_map(|(name, g)| g.then_some(name))
    }

    /// Every range, before any work.
    pub fn validate(&self) -> Result<()> {
        tension("gamma", self.gamma)?;
        tension_opt("gamma-a", self.gamma_a)?;
        tension_opt("gamma-b", self.gamma_b)?;
        positive_up_to("tol", self.tol(), 1e3)?;
        positive_up_to("t1-length", self.t1_length, 1e3)?;
        if let Some(t) = self.max_seconds {
            positive_up_to("max-seconds", t, 1e9)?;
        }
        let sources = [
            ("ck", self.ck.is_some()),
            ("random", self.random.is_some()),
            ("from-fe", self.from_fe.is_some()),
            ("from-vtp", self.from_vtp.is_some()),
            ("from-json", self.from_json.is_some()),
        ];
        if self.cell_tensions.is_some() && self.cell_attributes.is_some() {
            return Err(input(
                "give --cell-tensions or --cell-attributes, not both (a cell-attributes file \
                 takes the columns cell,gamma_a,gamma_b too)",
            ));
        }
        let given: Vec<&str> = sources.iter().filter(|s| s.1).map(|s| s.0).collect();
        if given.len() > 1 {
            return Err(input(format!(
                "give one shell, not --{}",
                given.join(" and --")
            )));
        }
        match self.model {
            Model::Vm => {
                if let Some(name) = self.bvm_only_given() {
                    return Err(input(format!("--{name} needs --model bvm")));
                }
            }
            Model::Bvm => {
                if self.no_minimise {
                    return Err(input("--no-minimise is a VM option (--model vm)"));
                }
                in_range("bending", self.bending.unwrap_or(0.0), 0.0, 1e3)?;
                in_range("line-tension", self.line_tension.unwrap_or(0.0), 0.0, 1e3)?;
                if let Some(r) = self.lumen_ratio {
                    positive_up_to("lumen-ratio", r, 1e3)?;
                }
                tension_opt("gamma-defect", self.gamma_defect)?;
                tension_opt("gamma-defect-b", self.gamma_defect_b)?;
                if self.bending_cells.is_some() && self.bending.is_none() {
                    return Err(input("--bending-cells needs --bending K"));
                }
                if self.bending_scheme.is_some()
                    && self.bending.is_none()
                    && self.cell_attributes.is_none()
                {
                    return Err(input(
                        "--bending-scheme needs --bending K (or kappa_if in --cell-attributes)",
                    ));
                }
                if let Some(r) = self.bending_ramp {
                    if self.bending.is_none() && self.cell_attributes.is_none() {
                        return Err(input(
                            "--bending-ramp needs --bending K (or kappa_if in --cell-attributes)",
                        ));
                    }
                    if r > crate::pipeline::spec::MAX_BENDING_RAMP {
                        return Err(input(format!(
                            "--bending-ramp {r} is more decades than make a difference; use <= {}",
                            crate::pipeline::spec::MAX_BENDING_RAMP
                        )));
                    }
                }
                if self.round_steps == Some(0) {
                    return Err(input("--round-steps must be at least 1"));
                }
                if let Some(b) = self.flat_below {
                    if self.flat.is_none() && self.cell_attributes.is_none() {
                        return Err(input(
                            "--flat-below needs --flat CELLS (or flat in --cell-attributes)",
                        ));
                    }
                    if b == 0 || b > self.refine() {
                        return Err(input(format!(
                            "--flat-below {b} is not a refined level of this run: use 1..={}",
                            self.refine()
                        )));
                    }
                }
                if self.refine() > 5 {
                    return Err(input(format!(
                        "--refine {} is too fine (each level has 4x the triangles); use <= 5",
                        self.refine()
                    )));
                }
            }
        }
        Ok(())
    }

    pub fn refine(&self) -> usize {
        self.refine.unwrap_or(1)
    }

    /// The shell named by `ck` / `random` (within this model's size limit).
    fn shell_spec(&self) -> Result<ShellSpec> {
        let max_cells = match self.model {
            Model::Vm => 200_000,
            Model::Bvm => 20_000,
        };
        if let Some(n) = self.random {
            if !(12..=max_cells as usize).contains(&n) {
                return Err(input(format!(
                    "--random needs 12..={max_cells} cells, got {n}"
                )));
            }
            return Ok(ShellSpec::Random { n, seed: self.seed });
        }
        let [a, b] = self.ck.unwrap_or(match self.model {
            Model::Vm => [8, 0],
            Model::Bvm => [2, 0],
        });
        if a == 0 && b == 0 {
            return Err(input("--ck 0,0 gives no shell: T1 + T2 must be >= 1"));
        }
        if a > 1000 || b > 1000 || 10 * (a * a + a * b + b * b) + 2 > max_cells {
            return Err(input(format!(
                "--ck {a},{b} is too large for this model (more than {max_cells} cells)"
            )));
        }
        Ok(ShellSpec::CasparKlug { t1: a, t2: b })
    }

    /// The run the flags describe. The VM start: `tol` (VM) or 1e-8 (BVM), `max_iter`,
    /// `max_seconds`, 100 T1 rounds of edges below `t1_length` (none with `no_t1`), no
    /// minimisation with `no_minimise`; the BVM levels: `tol`, `max_iter`, `max_seconds` each.
    pub fn spec(&self) -> Result<RunSpec> {
        self.validate()?;
        let mut spec = RunSpec::new(
            self.shell_spec()?,
            self.gamma_a.unwrap_or(self.gamma),
            self.refine(),
        );
        spec.gamma_b = self.gamma_b.unwrap_or(self.gamma);
        spec.defect_gamma = self.gamma_defect;
        spec.defect_gamma_b = self.gamma_defect_b;
        spec.lumen_ratio = self.lumen_ratio;
        spec.kappa = self.bending.unwrap_or(0.0);
        spec.line_tension = self.line_tension.unwrap_or(0.0);
        spec.tol = self.tol();
        spec.max_iter = self.max_iter;
        spec.max_seconds = self.max_seconds;
        spec.method = self.method.map_or(Method::default(), MethodName::method);
        // The scheme that converges Caspar–Klug shells whose luminal faces shut (docs/shells.md);
        // `RunSpec::new` (the figures' cached runs) keeps its own defaults.
        spec.tangential = self.tangential.unwrap_or(DEFAULT_TANGENTIAL);
        spec.collapses = self.collapses.unwrap_or(true);
        spec.topology = self.topology.unwrap_or_default();
        spec.flat = self.flat.clone().unwrap_or_default();
        spec.flat_below = self.flat_below;
        spec.shared_face = self.shared_face.unwrap_or_default();
        spec.bending_cells = self.bending_cells.clone().unwrap_or(CellSet::All);
        spec.bending_ramp = self.bending_ramp.unwrap_or(0);
        spec.remesh = self.remesh;
        spec.round_steps = self.round_steps;
        // Round-end checks by default: every-step checks (1) take fewer steps on random shells,
        // but their minimum of the README's (2,0) shell is not one a re-read settles at (3 more
        // steps, 3.9e-10 lower: docs/shells.md, "--collapse-check-every N").
        spec.collapse_check_every = self.collapse_check_every.unwrap_or(0);
        spec.no_zip = self.no_zip;
        spec.vm = VmStart {
            tol: match self.model {
                Model::Vm => self.tol(),
                Model::Bvm => 1e-8,
            },
            max_iter: if self.no_minimise { 0 } else { self.max_iter },
            t1_rounds: if self.no_t1 || self.no_minimise {
                0
            } else {
                VmStart::default().t1_rounds
            },
            t1_length: self.t1_length,
        };
        self.apply_import(&mut spec)?;
        // With bending (from --bending or a per-cell file), every level averaged and κ_if reached
        // by continuation: what converges bending shells (docs/shells.md, "Bending by
        // continuation").
        if spec.max_kappa() > 0.0 {
            if self.tangential.is_none() {
                spec.tangential = Tangential::EveryLevel;
            }
            if self.bending_ramp.is_none() {
                spec.bending_ramp = spec.auto_bending_ramp();
            }
            if self.round_steps.is_none() {
                spec.round_steps = spec.auto_round_steps();
            }
            spec.bending_scheme = self.bending_scheme.unwrap_or(BendingScheme::Star);
        }
        Ok(spec)
    }

    /// The file shell, if one of `from_*` is given, with the flag's name.
    fn file(&self) -> Option<(&'static str, &PathBuf, FileFormat)> {
        [
            ("from-fe", &self.from_fe, FileFormat::Fe),
            ("from-vtp", &self.from_vtp, FileFormat::Vtp),
            ("from-json", &self.from_json, FileFormat::Json),
        ]
        .into_iter()
        .find_map(|(flag, p, f)| p.as_ref().map(|p| (flag, p, f)))
    }

    /// Complete a spec with the file shell and the per-cell tensions. The file is read now, so a
    /// bad one fails before any computation with an error naming the flag, the file and the line;
    /// a BVM mesh's level is the default of `refine`.
    fn apply_import(&self, spec: &mut RunSpec) -> Result<()> {
        let mut n_cells = spec.shell.n_cells();
        if let Some((flag, path, format)) = self.file() {
            spec.shell =
                ShellSpec::file(path, format).map_err(|e| input(format!("--{flag}: {e}")))?;
            let mut probe = spec.clone();
            probe.level = pipeline::spec::MAX_LEVEL;
            probe.cell_tensions.clear();
            probe.cell_attributes.clear();
            let start =
                pipeline::read_file_shell(&probe).map_err(|e| input(format!("--{flag}: {e}")))?;
            n_cells = Some(start.n_cells());
            if start.shell.is_none() && self.model == Model::Vm {
                return Err(input(format!(
                    "--{flag}: {}: its cell complex is no VM shell (collapses or scutoid splits changed its topology): it starts a --model bvm run at its mesh",
                    path.display()
                )));
            }
            if let Some(m) = &start.mesh {
                if self.refine.is_none() {
                    spec.level = m.level;
                } else if spec.level < m.level {
                    return Err(input(format!(
                        "--refine {} is below the level {} of the mesh in {}: a run refines, never coarsens",
                        spec.level,
                        m.level,
                        path.display()
                    )));
                }
            }
        }
        if let Some(path) = &self.cell_tensions {
            let rows = crate::shell::io::read_cell_tensions(path)
                .map_err(|e| input(format!("--cell-tensions: {e}")))?;
            if let (Some(n), Some(r)) = (n_cells, rows.iter().find(|r| Some(r.cell) >= n_cells)) {
                return Err(input(format!(
                    "--cell-tensions: {}:{}: cell {} is out of range: the shell has cells 0..{}",
                    path.display(),
                    r.line,
                    r.cell,
                    n - 1
                )));
            }
            for r in &rows {
                for (name, v) in [("gamma_a", r.gamma_a), ("gamma_b", r.gamma_b)] {
                    tension(name, v).map_err(|e| {
                        input(format!(
                            "--cell-tensions: {}:{}: {}",
                            path.display(),
                            r.line,
                            e.to_string().trim_start_matches("--")
                        ))
                    })?;
                }
            }
            spec.cell_tensions = rows
                .iter()
                .map(|r| (r.cell, r.gamma_a, r.gamma_b))
                .collect();
        }
        if let Some(path) = &self.cell_attributes {
            spec.cell_attributes = self.cell_attributes(path, n_cells)?;
        }
        Ok(())
    }

    /// The rows of a `--cell-attributes` file, checked as the flags they override are (the
    /// errors name the flag, the file, the line and the column). A VM run's faces are all flat and
    /// it has no bending: `flat=true` and `kappa_if=0` are accepted there (and dropped), anything
    /// else refused.
    fn cell_attributes(
        &self,
        path: &std::path::Path,
        n_cells: Option<usize>,
    ) -> Result<Vec<pipeline::CellAttributes>> {
        const FLAG: &str = "--cell-attributes";
        let rows = crate::shell::io::read_cell_attributes(path)
            .map_err(|e| input(format!("{FLAG}: {e}")))?;
        // A range check's message names its flag ("--gamma_a must be ..."): here the column does.
        let at = |line: usize, column: &str, what: String| {
            let what = what.strip_prefix(&format!("--{column} ")).unwrap_or(&what);
            input(format!(
                "{FLAG}: {}:{line}: column {column}: {what}",
                path.display()
            ))
        };
        let vm = self.model == Model::Vm;
        let mut out = Vec::with_capacity(rows.len());
        for r in rows {
            let mut a = r.attrs;
            if let Some(n) = n_cells.filter(|&n| a.cell >= n) {
                let what = format!(
                    "cell {} is out of range: the shell has cells 0..{}",
                    a.cell,
                    n - 1
                );
                return Err(at(r.line, "cell", what));
            }
            for (name, v) in [("gamma_a", a.gamma_a), ("gamma_b", a.gamma_b)] {
                tension_opt(name, v).map_err(|e| at(r.line, name, e.to_string()))?;
            }
            if let Some(k) = a.kappa_if {
                if vm && k != 0.0 {
                    let what = format!("{k} needs --model bvm (the VM has no bending)");
                    return Err(at(r.line, "kappa_if", what));
                }
                in_range("kappa_if", k, 0.0, 1e3)
                    .map_err(|e| at(r.line, "kappa_if", e.to_string()))?;
            }
            if vm && a.flat == Some(false) {
                let what = "false needs --model bvm (every VM face is flat)".to_string();
                return Err(at(r.line, "flat", what));
            }
            if vm {
                (a.kappa_if, a.flat) = (None, None);
            }
            // A row that sets nothing is the run's defaults: left out of the spec (and its key).
            if a.has_tension() || a.kappa_if.is_some() || a.flat.is_some() {
                out.push(a);
            }
        }
        Ok(out)
    }
}

/// A VM minimisation that stalled because faces shrank to points: the minimum sits on the kink
/// of the area at zero (the dodecahedron at Γ = 0.9, whose 12 apical faces shut: the projected
/// gradient there is the kink's one-sided slope and cannot vanish). Reported as converged, with
/// why; a stall without a collapsed face stays unconverged.
fn collapsed_minimum(vm: &VmRun) -> Option<String> {
    use crate::constrained::Termination;
    if !matches!(vm.report.termination, Termination::Stalled { .. }) {
        return None;
    }
    let cells = &vm.measure.cells;
    let mean = cells
        .iter()
        .map(|c| c.apical_area + c.basal_area)
        .sum::<f64>()
        / (2 * cells.len().max(1)) as f64;
    let tiny = |a: f64| a <= 1e-9 * mean;
    let apical = cells.iter().filter(|c| tiny(c.apical_area)).count();
    let basal = cells.iter().filter(|c| tiny(c.basal_area)).count();
    (apical + basal > 0).then(|| {
        format!(
            "converged to collapsed faces ({apical} apical, {basal} basal of {} cells shut to points; \
             |p| = {:.3e} is the kink's slope there)",
            cells.len(),
            vm.report.grad_norm
        )
    })
}

/// How a BVM run saves and resumes (`--checkpoint FILE`, `--resume`, `--checkpoint-every S`),
/// checked before any work: the messages name the flags.
pub fn run_options(
    checkpoint: Option<&std::path::Path>,
    resume: bool,
    every_seconds: f64,
    halt_after: Option<usize>,
) -> Result<RunOptions> {
    if !(every_seconds.is_finite() && every_seconds >= 0.0) {
        return Err(input(format!(
            "--checkpoint-every must be a finite number >= 0, got {every_seconds}"
        )));
    }
    match checkpoint {
        None if resume => Err(input("--resume needs --checkpoint FILE")),
        Some(p) if resume && !p.is_file() => Err(input(format!(
            "--resume: the --checkpoint file {} does not exist (run without --resume to start one)",
            p.display()
        ))),
        _ => Ok(RunOptions {
            checkpoint: checkpoint.map(|path| pipeline::CheckpointOptions {
                path: path.to_path_buf(),
                resume,
                every_seconds,
                halt_after,
            }),
        }),
    }
}

/// The BVM's vertex placement when none is given.
pub const DEFAULT_TANGENTIAL: Tangential = Tangential::AverageAll;

/// [`stall_hint`] for an unconverged level's summary: a pinched face first
/// ([`crate::bvm::remesh::PinchedFace`]), which no flag heals.
pub fn level_hint(spec: &RunSpec, l: &crate::bvm::io::LevelSummary) -> String {
    use crate::bvm::mesh::FaceKind;
    let Some(p) = l.pinched.first() else {
        return stall_hint(spec, l.level, &l.message, l.grad_norm);
    };
    let cell = |c: Option<usize>| c.map_or("?".to_string(), |c| c.to_string());
    let face = match p.kind {
        FaceKind::Apical => format!("cell {}'s apical face", cell(p.cells[0])),
        FaceKind::Basal => format!("cell {}'s basal face", cell(p.cells[0])),
        FaceKind::Lateral => format!(
            "the lateral face between cells {} and {}",
            cell(p.cells[0]),
            cell(p.cells[1])
        ),
    };
    let more = match l.pinched.len() {
        1 => String::new(),
        n => format!("; {n} faces in all"),
    };
    format!(
        "{face} is pinched shut along a junction (a triangle of its boundary points has quality \
         {:.0e}{more}): the minimum of this topology is not smooth there, so a larger --max-iter \
         does not converge it; the face would part only by a neighbour change (docs/shells.md, \
         \"Pinched faces\")",
        p.quality
    )
}

/// What to try when `level` of the run `spec` stopped unconverged with `message` and projected
/// gradient `grad_norm`: the flag that helps, as the CLI prints it the moment the level ends.
pub fn stall_hint(spec: &RunSpec, level: usize, message: &str, grad_norm: f64) -> String {
    if level >= 1 && spec.tangential.scheme(level) == crate::bvm::ladder::Scheme::Free {
        let c = if spec.contracts() { "" } else { " --collapses" };
        return format!(
            "try --tangential average-all{c} (free vertices fold beside a shutting face)"
        );
    }
    if !spec.contracts() {
        return "try --collapses (contract the vanishing junction edges and faces)".into();
    }
    let larger = if message.contains("iteration limit") {
        Some("--max-iter")
    } else if message.contains("time limit") {
        Some("--max-seconds (or none)")
    } else {
        None
    };
    if let Some(flag) = larger {
        // Above level 0 (averaged rounds: free levels returned above) the solves otherwise run on
        // past a due contraction (docs/shells.md, "--collapse-check-every N").
        return if level >= 1 && spec.collapse_check_every == 0 {
            format!(
                "try --collapse-check-every 1 (contract as soon as due: fewer steps) or a larger {flag}"
            )
        } else {
            format!("try a larger {flag}")
        };
    }
    // Rounds at their limit whose last solve converged: the averaging and the normal solve keep
    // moving a few faces' points, not a topology that is due (docs/shells.md).
    if level >= 1 && message.contains("round limit") && grad_norm <= spec.tol {
        // At Γ ≤ Γ_l / 2 on a side the two faces of that side can no longer balance the lateral
        // face at its junction: the lateral faces zip shut and the minimum is degenerate.
        if spec.gamma_a.min(spec.gamma_b) <= 0.5 {
            return "every round's solve converged but the rounds did not settle: at an apical or \
                    basal tension <= 1/2 (half the lateral one) the lateral faces zip shut and \
                    the minimum is degenerate; no flag converges it (docs/shells.md, \"The \
                    lateral faces' threshold\")"
                .into();
        }
        return "every round's solve converged but the rounds did not settle (the tangential \
                averaging and the normal solve keep moving a few faces' points); no flag \
                converges this level yet (docs/shells.md, \"Faces that close onto a line\")"
            .into();
    }
    // `t1` flips only on a plain level 0; above it the change that is due (e.g. a face corner
    // closed to 0° beside a five-cell vertex) is one-sided.
    if spec.topology == Topology::Fixed {
        return if level == 0 {
            "the fixed-topology minimum has no smooth end here; try --topology t1 (docs/shells.md)"
        } else {
            "the fixed-topology minimum has no smooth end here (a neighbour change is due); \
             --topology scutoid makes one-sided ones but converges few random shells above level \
             0 yet (docs/shells.md)"
        }
        .into();
    }
    "no flag converges this level yet (docs/shells.md, \"Not reached\")".into()
}

/// A relaxed shell: the VM's run (shell, report, measurements) or the BVM's (mesh, result).
pub enum Relaxed {
    Vm(Box<VmRelaxed>),
    Bvm(Box<BvmRun>),
}

/// A VM run beside the summary its report was made of (it derefs to the run).
pub struct VmRelaxed {
    pub run: VmRun,
    pub summary: Summary,
}

impl std::ops::Deref for VmRelaxed {
    type Target = VmRun;
    fn deref(&self) -> &VmRun {
        &self.run
    }
}

/// Run the shell; `observer` sees the pipeline's events (progress). The report's input is
/// `{"model", "spec"}` (the library's [`RunSpec`]); its result the VM summary or the BVM report.
pub fn relax(
    i: &ShellInput,
    opts: &RunOptions,
    observer: &mut dyn FnMut(&Event<'_>),
) -> Result<(Report, Relaxed)> {
    let spec = i.spec()?;
    let input = json!({ "model": i.model, "spec": spec });
    let ser = |e: serde_json::Error| super::failed(e);
    match i.model {
        Model::Vm => {
            let vm = pipeline::relax_vm(&spec, observer).map_err(pipeline_error)?;
            let mut summary = vm.summary(&spec).map_err(pipeline_error)?;
            if let Some(why) = collapsed_minimum(&vm) {
                summary.converged = true;
                summary.message = why;
            }
            let converged = summary.converged || i.no_minimise;
            let report = Report {
                input,
                result: serde_json::to_value(&summary).map_err(ser)?,
                not_converged: (!converged).then(|| vm.report.termination.to_string()),
            };
            Ok((
                report,
                Relaxed::Vm(Box::new(VmRelaxed { run: vm, summary })),
            ))
        }
        Model::Bvm => {
            let done = pipeline::run_observed(&spec, opts, observer).map_err(pipeline_error)?;
            let r = done.report();
            let hint = r
                .levels
                .iter()
                .find(|l| !l.converged)
                .map(|l| format!("; level {}: {}", l.level, level_hint(&spec, l)))
                .unwrap_or_default();
            let mut result = serde_json::to_value(&r).map_err(ser)?;
            // Per-level measurements (each level's cells), as the figures' results keep them.
            result["level_cells"] = serde_json::to_value(&done.result.level_cells).map_err(ser)?;
            let report = Report {
                input,
                result,
                not_converged: (!r.converged)
                    .then(|| format!("not every level converged: {}{hint}", r.message)),
            };
            Ok((report, Relaxed::Bvm(Box::new(done))))
        }
    }
}
