//! Products of the BVM shells used by the figures: plain-data run specifications, the runner
//! (build → VM relax → BVM options → refine and minimise per level → measure), and a resumable
//! on-disk cache (one JSON file per run, keyed by its spec, written atomically).
//!
//! A run: build the shell (Caspar–Klug, or random relaxed with T1 flips between minimisation
//! rounds), minimise it as a VM at every cell volume 1 (the BVM's start, as in the paper), convert
//! it to level 0 of the BVM ([`BvmMesh::from_shell`]), set the options (the pentagons' own
//! tensions Γ_a^(5), Γ_b^(5), a lumen at V/V_VM, κ_if, basal line tension τ), minimise, refine and
//! minimise again until `level`. Measured on both the VM and the BVM shell: per-cell opening angle,
//! luminal (apical) and outer (basal) areas, height, radius; asphericity and mean radius. Every
//! result says whether every minimisation converged and carries the minimisers' messages: an
//! unconverged run is kept (and flagged), not dropped. The final positions are stored too, so a
//! figure can draw the shells from the cache alone ([`rebuild`]).

use super::collapse::{CollapseOptions, minimise_with_collapses};
use super::measure::measure as bvm_measure;
use super::mesh::{BvmError, BvmMesh, Result};
use super::minimise::{Method, minimise};
use crate::constrained::SolverOptions;
use crate::shell::measure::measure as vm_measure;
use crate::shell::t1::minimise_with_t1;
use crate::shell::{Shell, caspar_klug, minimise as vm_minimise, random_shell};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Bump when the runner or the measurements change, so old cache files are not reused.
pub const PRODUCTS_VERSION: u32 = 3;

/// Which shell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ShellSpec {
    /// Caspar–Klug (T1, T2): N = 10 T + 2 cells.
    CasparKlug { t1: u32, t2: u32 },
    /// Random (RSA + spherical Voronoi), relaxed with T1 flips.
    Random { n: usize, seed: u64 },
}

/// Everything that determines a run (and its cache key).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    pub shell: ShellSpec,
    /// Apical (luminal) and basal (outer) tension of every cell; ΔΓ = Γ_a − Γ_b.
    pub gamma_a: f64,
    pub gamma_b: f64,
    /// The pentagons' own apical / basal tension in the BVM (None: Γ_a / Γ_b).
    pub pentagon_gamma_a: Option<f64>,
    pub pentagon_gamma_b: Option<f64>,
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
    /// Wall-clock limit per minimisation in seconds (the safety net).
    pub max_seconds: f64,
    /// T1 threshold length of random shells.
    pub t1_length: f64,
    /// The BVM minimiser: "lbfgs", "newton", "auto" or "newton_or_lbfgs" (None: the minimiser's default). Left out
    /// of the cache key when None.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bvm_method: Option<String>,
    /// Contract vanishing junction edges and faces and resolve folds during the levels < 2
    /// (`super::collapse::minimise_with_collapses`), as Surface Evolver users do with `t` and `w`.
    /// Left out of the cache key when false.
    #[serde(default, skip_serializing_if = "is_false")]
    pub collapses: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

impl RunSpec {
    /// A run with the paper's defaults: Γ_a = Γ_b = `gamma`, no lumen, κ_if = τ = 0.
    pub fn new(shell: ShellSpec, gamma: f64, level: usize) -> Self {
        Self {
            shell,
            gamma_a: gamma,
            gamma_b: gamma,
            pentagon_gamma_a: None,
            pentagon_gamma_b: None,
            lumen_ratio: None,
            kappa: 0.0,
            line_tension: 0.0,
            level,
            tol: 1e-5,
            max_iter: 4000,
            max_seconds: 60.0,
            t1_length: 0.05,
            bvm_method: None,
            collapses: false,
        }
    }

    /// Short label for file names and logs.
    pub fn label(&self) -> String {
        match self.shell {
            ShellSpec::CasparKlug { t1, t2 } => format!("ck{t1}_{t2}"),
            ShellSpec::Random { n, seed } => format!("rand{n}s{seed}"),
        }
    }

    /// Stable 64-bit key: FNV-1a of the spec's JSON and [`PRODUCTS_VERSION`].
    pub fn key(&self) -> String {
        let text = format!(
            "v{PRODUCTS_VERSION}:{}",
            serde_json::to_string(self).unwrap_or_default()
        );
        let mut h: u64 = 0xcbf29ce484222325;
        for b in text.bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
        format!("{h:016x}")
    }

    fn check(&self) -> Result<()> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(BvmError::Input(format!(
                    "{name} must be a finite number > 0, got {v}"
                )))
            }
        };
        let nonneg = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(BvmError::Input(format!(
                    "{name} must be a finite number >= 0, got {v}"
                )))
            }
        };
        pos("gamma_a", self.gamma_a)?;
        pos("gamma_b", self.gamma_b)?;
        pos("tol", self.tol)?;
        pos("max_seconds", self.max_seconds)?;
        pos("t1_length", self.t1_length)?;
        nonneg("kappa", self.kappa)?;
        nonneg("line_tension", self.line_tension)?;
        if let Some(g) = self.pentagon_gamma_a {
            nonneg("pentagon_gamma_a", g)?;
        }
        if let Some(g) = self.pentagon_gamma_b {
            nonneg("pentagon_gamma_b", g)?;
        }
        if let Some(r) = self.lumen_ratio {
            pos("lumen_ratio", r)?;
        }
        if let Some(m) = &self.bvm_method {
            method_of(m)?;
        }
        if self.level > 4 {
            return Err(BvmError::Input(format!(
                "refinement level {} is too fine for a figure run (<= 4)",
                self.level
            )));
        }
        Ok(())
    }
}

/// One refinement level of a run (the CLI's report type, so cache files and reports agree).
pub use super::io::LevelSummary;

/// One cell's measurements (degrees for the angle).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellRow {
    pub neighbours: usize,
    pub half_angle_deg: f64,
    /// Luminal (apical) and outer (basal) interface areas.
    pub apical_area: f64,
    pub basal_area: f64,
    pub height: f64,
    pub radius: f64,
}

impl From<&crate::shell::measure::CellMeasure> for CellRow {
    fn from(c: &crate::shell::measure::CellMeasure) -> Self {
        Self {
            neighbours: c.neighbours,
            half_angle_deg: c.half_angle.to_degrees(),
            apical_area: c.apical_area,
            basal_area: c.basal_area,
            height: c.height,
            radius: c.radius,
        }
    }
}

/// One model's side of a run (VM or BVM).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Side {
    pub converged: bool,
    pub message: String,
    pub energy: f64,
    pub asphericity: f64,
    pub mean_radius: f64,
    pub cells: Vec<CellRow>,
    /// Final vertex positions (for [`rebuild`]).
    pub x: Vec<f64>,
}

/// Statistics of one neighbour class of one side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassSummary {
    pub neighbours: usize,
    pub count: usize,
    pub half_angle_deg_mean: f64,
    pub half_angle_deg_q05: f64,
    pub half_angle_deg_q95: f64,
    pub half_angle_deg_min: f64,
    pub half_angle_deg_max: f64,
    pub apical_area_mean: f64,
    pub basal_area_mean: f64,
    /// Mean of A_apical / A_basal over the class.
    pub area_ratio_mean: f64,
}

/// The result of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    pub spec: RunSpec,
    pub n_cells: usize,
    /// The VM shell's polygons after T1 flips (corner indices), for [`rebuild`].
    pub shell_cells: Vec<Vec<usize>>,
    pub t1_flips: usize,
    pub vm: Side,
    pub bvm: Side,
    pub levels: Vec<LevelSummary>,
    /// Every BVM level converged (the VM's state is in `vm.converged`).
    pub converged: bool,
    /// The last BVM level's minimiser message.
    pub message: String,
    pub wall_seconds: f64,
    /// The final BVM mesh when collapses changed its topology (for [`rebuild`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<BvmMesh>,
}

impl Side {
    /// Per-class statistics, classes in increasing neighbour number.
    pub fn classes(&self) -> Vec<ClassSummary> {
        let mut ns: Vec<usize> = self.cells.iter().map(|c| c.neighbours).collect();
        ns.sort_unstable();
        ns.dedup();
        ns.into_iter()
            .map(|n| {
                let rows: Vec<&CellRow> = self.cells.iter().filter(|c| c.neighbours == n).collect();
                let mut a: Vec<f64> = rows.iter().map(|c| c.half_angle_deg).collect();
                a.sort_by(f64::total_cmp);
                let k = rows.len() as f64;
                ClassSummary {
                    neighbours: n,
                    count: rows.len(),
                    half_angle_deg_mean: a.iter().sum::<f64>() / k,
                    half_angle_deg_q05: quantile(&a, 0.05),
                    half_angle_deg_q95: quantile(&a, 0.95),
                    half_angle_deg_min: a[0],
                    half_angle_deg_max: a[a.len() - 1],
                    apical_area_mean: rows.iter().map(|c| c.apical_area).sum::<f64>() / k,
                    basal_area_mean: rows.iter().map(|c| c.basal_area).sum::<f64>() / k,
                    area_ratio_mean: rows
                        .iter()
                        .map(|c| c.apical_area / c.basal_area.max(1e-300))
                        .sum::<f64>()
                        / k,
                }
            })
            .collect()
    }

    pub fn class(&self, n: usize) -> Option<ClassSummary> {
        self.classes().into_iter().find(|c| c.neighbours == n)
    }
}

/// Linear-interpolation quantile of sorted data (q in [0, 1]).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let t = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (i, f) = (t.floor() as usize, t.fract());
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

fn method_of(name: &str) -> Result<Method> {
    match name {
        "lbfgs" => Ok(Method::Lbfgs),
        "newton" => Ok(Method::Newton),
        "auto" => Ok(Method::Auto),
        "newton_or_lbfgs" => Ok(Method::NewtonOrLbfgs),
        _ => Err(BvmError::Input(format!(
            "bvm_method must be lbfgs, newton, auto or newton_or_lbfgs, got {name:?}"
        ))),
    }
}

fn shell_err(e: crate::shell::ShellError) -> BvmError {
    BvmError::Shell(e.to_string())
}

fn build_shell(spec: &RunSpec) -> Result<Shell> {
    match spec.shell {
        ShellSpec::CasparKlug { t1, t2 } => {
            caspar_klug(t1, t2, spec.gamma_a, spec.gamma_b).map_err(shell_err)
        }
        ShellSpec::Random { n, seed } => {
            random_shell(n, seed, spec.gamma_a, spec.gamma_b).map_err(shell_err)
        }
    }
}

/// The BVM mesh of a run at level 0 with the spec's options (from a relaxed VM shell).
fn bvm_from(spec: &RunSpec, shell: &Shell) -> Result<BvmMesh> {
    let mut mesh = BvmMesh::from_shell(shell)?;
    if spec.pentagon_gamma_a.is_some() || spec.pentagon_gamma_b.is_some() {
        for (c, &n) in mesh.neighbours().iter().enumerate() {
            if n == 5 {
                mesh.set_cell_tensions(
                    c,
                    spec.pentagon_gamma_a.unwrap_or(shell.gamma_a[c]),
                    spec.pentagon_gamma_b.unwrap_or(shell.gamma_b[c]),
                )?;
            }
        }
    }
    if let Some(r) = spec.lumen_ratio {
        mesh.add_lumen(r)?;
    }
    mesh.set_kappa(spec.kappa)?;
    mesh.set_line_tension(spec.line_tension)?;
    Ok(mesh)
}

/// Run a spec (no cache).
pub fn run(spec: &RunSpec) -> Result<RunResult> {
    spec.check()?;
    let clock = Instant::now();
    let mut shell = build_shell(spec)?;
    let vm_opts = SolverOptions {
        tol: 1e-8,
        max_iter: 20_000,
        max_seconds: Some(spec.max_seconds),
        ..SolverOptions::vm()
    };
    let (vm_rep, flips) = match spec.shell {
        ShellSpec::Random { .. } => {
            minimise_with_t1(&mut shell, &vm_opts, spec.t1_length, 20).map_err(shell_err)?
        }
        ShellSpec::CasparKlug { .. } => (vm_minimise(&mut shell, &vm_opts)?, 0),
    };
    let vm_m = vm_measure(&shell);
    let vm = Side {
        converged: vm_rep.converged(),
        message: vm_rep.termination.to_string(),
        energy: vm_rep.energy,
        asphericity: vm_m.asphericity,
        mean_radius: vm_m.mean_radius,
        cells: vm_m.cells.iter().map(CellRow::from).collect(),
        x: shell.x.clone(),
    };
    let mut mesh = bvm_from(spec, &shell)?;
    let mut opts = SolverOptions {
        tol: spec.tol,
        max_iter: spec.max_iter,
        max_seconds: Some(spec.max_seconds),
        ..SolverOptions::bvm()
    };
    if let Some(m) = &spec.bvm_method {
        opts.method = method_of(m)?;
    }
    let mut levels = Vec::new();
    let mut contracted = false;
    let last = loop {
        let r = if spec.collapses && mesh.level < 2 {
            let c = minimise_with_collapses(&mut mesh, &opts, &CollapseOptions::default())?;
            contracted |= c.rounds > 0;
            let r = c.report;
            let mut level = LevelSummary::from(&r);
            if c.rounds > 0 {
                level.message = format!(
                    "{} (after {} collapse rounds: {} junction edges and {} faces contracted, {} \
                     folds resolved)",
                    level.message, c.rounds, c.edges_contracted, c.faces_contracted, c.folds_split
                );
            }
            levels.push(level);
            r
        } else {
            let r = minimise(&mut mesh, &opts)?;
            levels.push(LevelSummary::from(&r));
            r
        };
        if mesh.level >= spec.level {
            break r;
        }
        mesh.refine();
    };
    let m = bvm_measure(&mesh);
    let bvm = Side {
        converged: levels.iter().all(|l| l.converged),
        message: levels.last().expect("one level at least").message.clone(),
        energy: last.energy,
        asphericity: m.asphericity,
        mean_radius: m.mean_radius,
        cells: m.cells.iter().map(CellRow::from).collect(),
        x: mesh.x.clone(),
    };
    Ok(RunResult {
        spec: spec.clone(),
        n_cells: shell.n_cells(),
        shell_cells: shell.cells.clone(),
        t1_flips: flips,
        converged: bvm.converged,
        message: bvm.message.clone(),
        vm,
        bvm,
        levels,
        wall_seconds: clock.elapsed().as_secs_f64(),
        mesh: contracted.then_some(mesh),
    })
}

/// The relaxed VM shell and the final BVM mesh of a result, rebuilt from its stored topology and
/// positions (no minimisation).
pub fn rebuild(res: &RunResult) -> Result<(Shell, BvmMesh)> {
    let spec = &res.spec;
    let mut shell = Shell::from_cells(
        res.shell_cells.clone(),
        res.vm.x.clone(),
        spec.gamma_a,
        spec.gamma_b,
    )
    .map_err(shell_err)?;
    shell.target_volume = 1.0;
    if let Some(m) = &res.mesh {
        return Ok((shell, m.clone()));
    }
    let mut mesh = bvm_from(spec, &shell)?;
    for _ in 0..spec.level {
        mesh.refine();
    }
    if mesh.x.len() != res.bvm.x.len() {
        return Err(BvmError::Input(format!(
            "stored BVM positions ({}) do not fit the rebuilt mesh ({})",
            res.bvm.x.len(),
            mesh.x.len()
        )));
    }
    mesh.x = res.bvm.x.clone();
    Ok((shell, mesh))
}

/// Where a spec's result is cached under `dir`.
pub fn cache_path(spec: &RunSpec, dir: &Path) -> PathBuf {
    dir.join(format!("{}-{}.json", spec.label(), spec.key()))
}

/// The cached result of `spec` under `dir`, if there is one for exactly this spec.
pub fn load_cached(spec: &RunSpec, dir: &Path) -> Option<RunResult> {
    let text = std::fs::read_to_string(cache_path(spec, dir)).ok()?;
    let res: RunResult = serde_json::from_str(&text).ok()?;
    (res.spec == *spec).then_some(res)
}

/// Write a result into the cache atomically (temporary file, then rename).
pub fn store(res: &RunResult, dir: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).map_err(|source| BvmError::Io {
        path: dir.into(),
        source,
    })?;
    let path = cache_path(&res.spec, dir);
    let text = serde_json::to_string(res).map_err(|e| BvmError::Io {
        path: path.clone(),
        source: e.into(),
    })?;
    crate::geom::write_atomic(&path, text)?;
    Ok(path)
}

/// The result of `spec`: from the cache under `dir` if it is there, else run and store it.
/// Returns the result and whether it came from the cache.
pub fn run_cached(spec: &RunSpec, dir: &Path) -> Result<(RunResult, bool)> {
    if let Some(r) = load_cached(spec, dir) {
        return Ok((r, true));
    }
    let r = run(spec)?;
    store(&r, dir)?;
    Ok((r, false))
}
