//! `bubbly shell`: build a discrete shell (Caspar–Klug or random), minimise it at V_c = 1, measure
//! it, and print a summary (text or JSON); optionally write VTK and Surface Evolver files.
//!
//! `--model vm` (default) is the vertex model; `--model bvm` continues from the VM minimum into the
//! bubbly vertex model (`bvm_cmd`), which is also what `bubbly bvm` runs. Both parse their flags
//! into one `bubbly::pipeline::RunSpec` ([`ShellArgs::spec`]) and run it through the library's
//! pipeline, the figures' path too.

use crate::report::{
    Done, Failure, Outcome, check_optional_output, emit, in_range, input, other, positive_up_to,
    spinner, tension,
};
use bubbly::pipeline::{
    self, Event, Method, PipelineError, RunSpec, ShellSpec, Tangential, Topology, VmStart,
};
use bubbly::shell::io::{write_fe, write_vtk, write_vtp};
use serde_json::json;
use std::path::PathBuf;

/// Which discrete model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Model {
    /// Vertex model: every polygon flat-triangulated around its corners' mean.
    Vm,
    /// Bubbly vertex model: free triangulation points, refinement, curved interfaces.
    Bvm,
}

/// Arguments of `bubbly shell` (and `bubbly bvm`).
#[derive(Debug, clap::Args)]
pub struct ShellArgs {
    /// Discrete model.
    #[arg(long, value_enum, default_value_t = Model::Vm)]
    pub model: Model,
    /// Caspar–Klug indices "T1,T2" (N = 10T + 2 cells). Default 8,0 (VM) or 2,0 (BVM) unless
    /// --random is given.
    #[arg(long)]
    pub ck: Option<String>,
    /// Random shell of this many cells (RSA + spherical Voronoi) instead of a CK shell.
    #[arg(long)]
    pub random: Option<usize>,
    /// Seed of the random shell.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Γ_a = Γ_b = Γ (units of Γ_l), in [1e-2, 1e2].
    #[arg(long, default_value_t = 0.9)]
    pub gamma: f64,
    /// Apical tension Γ_a (units of Γ_l; overrides --gamma on the apical side).
    #[arg(long)]
    pub gamma_a: Option<f64>,
    /// Basal tension Γ_b (units of Γ_l; overrides --gamma on the basal side).
    #[arg(long)]
    pub gamma_b: Option<f64>,
    /// Projected-gradient norm |p| at which a minimisation has converged (each BVM level; units of
    /// Γ_l V^{1/3}) [default: 1e-8 (VM) or 1e-6 (BVM)].
    #[arg(long)]
    pub tol: Option<f64>,
    /// Iteration limit per minimisation (per level): what decides a run's result.
    #[arg(long, default_value_t = 100_000)]
    pub max_iter: usize,
    /// Wall-clock safety net in seconds per level: a run stopped by it is reported unconverged
    /// (exit 3), and its numbers depend on the machine's speed [default: none].
    #[arg(long)]
    pub max_seconds: Option<f64>,
    /// Random shells: flip edges shorter than this (units of V^{1/3}) by T1 transitions between VM
    /// minimisation rounds.
    #[arg(long, default_value_t = 0.05)]
    pub t1_length: f64,
    /// Random shells: keep the Voronoi topology (no T1 transitions).
    #[arg(long)]
    pub no_t1: bool,
    /// Skip the minimisation (measure and export the initial, volume-restored shell; VM only).
    #[arg(long)]
    pub no_minimise: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write legacy VTK PolyData here (its folder must exist).
    #[arg(long)]
    pub vtk: Option<PathBuf>,
    /// Write a Surface Evolver datafile here (VM: centres pinned to corner means by fixed
    /// quantities; BVM: the final triangulated mesh).
    #[arg(long)]
    pub fe: Option<PathBuf>,
    /// Write VTK XML PolyData (.vtp, for ParaView) here, with cell id and neighbour number.
    #[arg(long)]
    pub vtp: Option<PathBuf>,
    /// VM: write the .fe without the centre pins (free interpolation points, a BVM start for
    /// Evolver).
    #[arg(long)]
    pub fe_unpinned: bool,
    /// Progress on stderr every this many iterations (0: none; the BVM reports each level anyway).
    #[arg(long, default_value_t = 0)]
    pub verbose: usize,
    #[command(flatten)]
    pub bvm: BvmExtras,
}

/// The BVM minimisers (`bubbly::bvm::minimise::Method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Projected L-BFGS.
    Lbfgs,
    /// Projected Newton (sparse KKT, Levenberg–Marquardt shift).
    Newton,
    /// L-BFGS, then Newton once the projected gradient is small.
    Auto,
    /// Newton, falling back to L-BFGS.
    NewtonOrLbfgs,
}

impl MethodArg {
    pub fn method(self) -> Method {
        match self {
            MethodArg::Lbfgs => Method::Lbfgs,
            MethodArg::Newton => Method::Newton,
            MethodArg::Auto => Method::Auto,
            MethodArg::NewtonOrLbfgs => Method::NewtonOrLbfgs,
        }
    }
}

/// `bubbly::pipeline::Topology`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TopologyArg {
    Fixed,
    T1,
}

/// How the vertices inside interfaces and along junction lines are placed at levels ≥ 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TangentialArg {
    /// Tangential vertex averaging alternated with normal-motion Newton solves
    /// (`bubbly::bvm::regularise`): a converged, well-posed minimum.
    Average,
    /// Every vertex free, as at levels 0–1: no smooth minimum at level ≥ 2 (triangles slide toward
    /// zero area), so runs stop on their limits on the energy plateau Surface Evolver's CG reaches.
    Free,
}

/// The BVM-only arguments of `bubbly shell --model bvm`.
#[derive(Debug, Clone, clap::Args)]
pub struct BvmExtras {
    /// BVM: refinement levels after level 0 (each triangle into four) [default: 1].
    #[arg(long)]
    pub refine: Option<usize>,
    /// BVM: interfacial bending rigidity κ_if (H = c1 + c2; units of Γ_l V^{2/3}) [default: 0].
    #[arg(long)]
    pub bending: Option<f64>,
    /// BVM: luminal volume constraint V/V_VM (a lumen body; none if not given).
    #[arg(long)]
    pub lumen_ratio: Option<f64>,
    /// BVM: line tension τ on each basal junction edge (each edge once; units of Γ_l V^{1/3})
    /// [default: 0].
    #[arg(long, alias = "tau")]
    pub line_tension: Option<f64>,
    /// BVM: the pentagons' own tension Γ_defect on both faces (units of Γ_l; the VM start keeps
    /// the tissue's Γ).
    #[arg(long, alias = "defect-gamma")]
    pub gamma_defect: Option<f64>,
    /// BVM: the pentagons' basal tension Γ_b^(5) (overrides --gamma-defect on the basal face).
    #[arg(long, alias = "defect-gamma-b")]
    pub gamma_defect_b: Option<f64>,
    /// BVM: minimiser [default: newton-or-lbfgs: Newton, falling back to L-BFGS from the start when
    /// it does not converge in 100 steps].
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// BVM: contract junction edges and faces that vanish and resolve folded triangles, then
    /// minimise again (`bubbly::bvm::collapse`; at levels >= 2 between the averaging rounds; no
    /// checkpoints inside a level).
    #[arg(long)]
    pub collapses: bool,
    /// BVM: vertex placement at levels >= 2 [default: average].
    #[arg(long, value_enum)]
    pub tangential: Option<TangentialArg>,
    /// BVM: topology policy [default: fixed: the VM's topology, as in the paper (contractions
    /// only with --collapses); t1: lateral faces that narrow on both sides flip at level 0 and
    /// what cannot flip is contracted (implies --collapses)].
    #[arg(long, value_enum)]
    pub topology: Option<TopologyArg>,
    /// BVM: save the run's state to this file after the VM start and every level (its folder must
    /// exist).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// BVM: continue from the --checkpoint file (it must exist and match the inputs; only
    /// --max-seconds may change).
    #[arg(long)]
    pub resume: bool,
    /// BVM: also save during a level, at most every this many seconds (0: after every step; when
    /// saved does not change the result).
    #[arg(long, default_value_t = 30.0)]
    pub checkpoint_every: f64,
    /// Test hook: exit with code 1 right after the K-th checkpoint is written, as if killed.
    #[arg(long, hide = true)]
    pub halt_after_checkpoints: Option<usize>,
}

impl BvmExtras {
    /// `--model vm` takes none of these.
    pub fn reject_for_vm(&self) -> Result<(), Failure> {
        let given = [
            ("refine", self.refine.is_some()),
            ("bending", self.bending.is_some()),
            ("lumen-ratio", self.lumen_ratio.is_some()),
            ("line-tension", self.line_tension.is_some()),
            ("gamma-defect", self.gamma_defect.is_some()),
            ("gamma-defect-b", self.gamma_defect_b.is_some()),
            ("method", self.method.is_some()),
            ("tangential", self.tangential.is_some()),
            ("topology", self.topology.is_some()),
            ("collapses", self.collapses),
            ("checkpoint", self.checkpoint.is_some()),
            ("resume", self.resume),
        ];
        match given.iter().find(|(_, g)| *g) {
            Some((name, _)) => Err(input(format!("--{name} needs --model bvm"))),
            None => Ok(()),
        }
    }

    pub fn refine(&self) -> usize {
        self.refine.unwrap_or(1)
    }

    fn tangential(&self) -> Tangential {
        match self.tangential {
            None | Some(TangentialArg::Average) => Tangential::Average,
            Some(TangentialArg::Free) => Tangential::Free,
        }
    }

    pub fn validate(&self) -> Result<(), Failure> {
        in_range("bending", self.bending.unwrap_or(0.0), 0.0, 1e3)?;
        in_range("line-tension", self.line_tension.unwrap_or(0.0), 0.0, 1e3)?;
        if let Some(r) = self.lumen_ratio {
            positive_up_to("lumen-ratio", r, 1e3)?;
        }
        if let Some(g) = self.gamma_defect {
            tension("gamma-defect", g)?;
        }
        if let Some(g) = self.gamma_defect_b {
            tension("gamma-defect-b", g)?;
        }
        if self.refine() > 5 {
            return Err(input(format!(
                "--refine {} is too fine (each level has 4x the triangles); use <= 5",
                self.refine()
            )));
        }
        in_range("checkpoint-every", self.checkpoint_every, 0.0, 1e9)?;
        if self.resume && self.checkpoint.is_none() {
            return Err(input("--resume needs --checkpoint FILE"));
        }
        check_optional_output("checkpoint", self.checkpoint.as_ref())
    }
}

fn parse_ck(s: &str, max_cells: u32) -> Result<(u32, u32), Failure> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        return Err(input(format!("--ck expects T1,T2 (e.g. 8,0), got '{s}'")));
    }
    let p = |t: &str| {
        t.parse::<u32>()
            .map_err(|_| input(format!("--ck expects non-negative integers, got '{s}'")))
    };
    let (a, b) = (p(parts[0])?, p(parts[1])?);
    if a == 0 && b == 0 {
        return Err(input("--ck 0,0 gives no shell: T1 + T2 must be >= 1"));
    }
    if a > 1000 || b > 1000 || 10 * (a * a + a * b + b * b) + 2 > max_cells {
        return Err(input(format!(
            "--ck {a},{b} is too large for this model (more than {max_cells} cells)"
        )));
    }
    Ok((a, b))
}

/// A library error: a spec outside its range, an unreadable input file or a checkpoint that
/// cannot be resumed is the user's input.
pub fn pipeline_failure(e: PipelineError) -> Failure {
    match e {
        PipelineError::BadValue { .. }
        | PipelineError::LevelTooFine { .. }
        | PipelineError::Param(_)
        | PipelineError::Read { .. }
        | PipelineError::Checkpoint { .. } => input(e),
        e => other(e),
    }
}

impl ShellArgs {
    /// (Γ_a, Γ_b) after the overrides.
    pub fn tensions(&self) -> (f64, f64) {
        (
            self.gamma_a.unwrap_or(self.gamma),
            self.gamma_b.unwrap_or(self.gamma),
        )
    }

    pub fn tol(&self) -> f64 {
        self.tol.unwrap_or(match self.model {
            Model::Vm => 1e-8,
            Model::Bvm => 1e-6,
        })
    }

    /// Check the arguments both models share, output paths included, before any work.
    pub fn validate(&self) -> Result<(), Failure> {
        tension("gamma", self.gamma)?;
        if let Some(g) = self.gamma_a {
            tension("gamma-a", g)?;
        }
        if let Some(g) = self.gamma_b {
            tension("gamma-b", g)?;
        }
        positive_up_to("tol", self.tol(), 1e3)?;
        positive_up_to("t1-length", self.t1_length, 1e3)?;
        if let Some(t) = self.max_seconds {
            positive_up_to("max-seconds", t, 1e9)?;
        }
        if self.ck.is_some() && self.random.is_some() {
            return Err(input("give either --ck or --random, not both"));
        }
        check_optional_output("vtk", self.vtk.as_ref())?;
        check_optional_output("fe", self.fe.as_ref())?;
        check_optional_output("vtp", self.vtp.as_ref())
    }

    /// The shell named by --ck / --random (within this model's size limit).
    fn shell_spec(&self) -> Result<ShellSpec, Failure> {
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
            Ok(ShellSpec::Random { n, seed: self.seed })
        } else {
            let default = match self.model {
                Model::Vm => "8,0",
                Model::Bvm => "2,0",
            };
            let (t1, t2) = parse_ck(self.ck.as_deref().unwrap_or(default), max_cells)?;
            Ok(ShellSpec::CasparKlug { t1, t2 })
        }
    }

    /// The run the flags describe. The VM start: `--tol` (VM) or 1e-8 (BVM), `--max-iter`,
    /// `--max-seconds`, 100 T1 rounds of edges below `--t1-length` (none with `--no-t1`), no
    /// minimisation with `--no-minimise`; the BVM levels: `--tol`, `--max-iter`, `--max-seconds`
    /// each, and the BVM extras.
    pub fn spec(&self) -> Result<RunSpec, Failure> {
        let (ga, gb) = self.tensions();
        let b = &self.bvm;
        let mut spec = RunSpec::new(self.shell_spec()?, ga, b.refine());
        spec.gamma_b = gb;
        spec.defect_gamma = b.gamma_defect;
        spec.defect_gamma_b = b.gamma_defect_b;
        spec.lumen_ratio = b.lumen_ratio;
        spec.kappa = b.bending.unwrap_or(0.0);
        spec.line_tension = b.line_tension.unwrap_or(0.0);
        spec.tol = self.tol();
        spec.max_iter = self.max_iter;
        spec.max_seconds = self.max_seconds;
        spec.method = b.method.map_or(Method::default(), MethodArg::method);
        spec.tangential = b.tangential();
        spec.collapses = b.collapses;
        spec.topology = match b.topology {
            None | Some(TopologyArg::Fixed) => Topology::Fixed,
            Some(TopologyArg::T1) => Topology::T1,
        };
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
        Ok(spec)
    }

    /// The JSON's "input": the model, the run spec and the output files.
    pub fn echo(&self, spec: &RunSpec) -> serde_json::Value {
        json!({
            "model": match self.model { Model::Vm => "vm", Model::Bvm => "bvm" },
            "spec": spec,
            "vtk": self.vtk, "vtp": self.vtp, "fe": self.fe,
        })
    }
}

/// `bubbly shell` (and `bubbly bvm`): the VM or the BVM run of the flags.
pub fn shell(a: &ShellArgs) -> Outcome {
    match a.model {
        Model::Vm => run(a),
        Model::Bvm => crate::bvm_cmd::run(a),
    }
}

/// `--verbose N`: one progress line on stderr every N iterations of a minimisation.
pub fn verbose_line(every: usize, iteration: usize, energy: f64, grad_norm: f64, seconds: f64) {
    if every > 0 && iteration % every == 0 {
        eprintln!(
            "iter {iteration:6}  E = {energy:.12e}  |p| = {grad_norm:.3e}  t = {seconds:.2}s"
        );
    }
}

/// Run `bubbly shell --model vm`.
pub fn run(args: &ShellArgs) -> Outcome {
    args.validate()?;
    args.bvm.reject_for_vm()?;
    let spec = args.spec()?;
    let verbose = args.verbose;
    let bar = spinner();
    let vm = pipeline::relax_vm(&spec, &mut |e| {
        if let Event::VmStep {
            iteration,
            energy,
            grad_norm,
            seconds,
        } = *e
        {
            verbose_line(verbose, iteration, energy, grad_norm, seconds);
            if let Some(b) = &bar {
                b.set_message(format!(
                    "VM: iteration {iteration}, E = {energy:.10}, |p| = {grad_norm:.2e}"
                ));
            }
        }
    })
    .map_err(pipeline_failure)?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let (shell, rep) = (&vm.shell, &vm.report);
    let summary = vm.summary(&spec).map_err(pipeline_failure)?;
    let (ga, gb, h) = (spec.gamma_a, spec.gamma_b, summary.h_tilde);
    if let Some(f) = &args.vtk {
        write_vtk(&f.to_string_lossy(), shell, &vm.measure).map_err(other)?;
    }
    if let Some(f) = &args.fe {
        write_fe(&f.to_string_lossy(), shell, !args.fe_unpinned).map_err(other)?;
    }
    if let Some(f) = &args.vtp {
        write_vtp(&f.to_string_lossy(), shell).map_err(other)?;
    }
    if args.json {
        emit(
            true,
            args.echo(&spec),
            serde_json::to_value(&summary).map_err(other)?,
        )?;
    } else {
        println!("shell            {}", summary.shell);
        println!("n_cells          {}", summary.n_cells);
        println!("gamma_a, gamma_b {}, {}  (h~ = {:.6})", ga, gb, h);
        println!("energy           {:.12}", summary.energy);
        println!("iterations       {}", summary.iterations);
        println!("t1_flips         {}", summary.t1_flips);
        println!("grad_norm        {:.3e}", summary.grad_norm);
        println!("max_volume_error {:.3e}", summary.max_volume_error);
        println!(
            "converged        {}  ({})",
            summary.converged, summary.message
        );
        println!("asphericity      {:.6e}", summary.asphericity);
        println!("wall_time        {:.3} s", summary.wall_seconds);
        println!("class  count  half_angle_deg(mean±std)  area_ratio_a/b  height");
        for c in &summary.classes {
            println!(
                "{:5}  {:5}  {:10.5} ± {:8.5}      {:10.6}  {:8.5}",
                c.neighbours,
                c.count,
                c.half_angle_deg_mean,
                c.half_angle_deg_std,
                c.area_ratio_mean,
                c.height_mean
            );
        }
    }
    if rep.converged() || args.no_minimise {
        Ok(Done::Ok)
    } else {
        Ok(Done::NotConverged(rep.termination.to_string()))
    }
}
