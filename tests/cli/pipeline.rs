//! One pipeline (`bubbly::pipeline`): a `RunSpec` run through `bubbly shell --model bvm --json` and
//! through the figures' library call (`run_cached`, what `fig` calls) gives the same energies,
//! opening angles and termination; the defect-tension rule; a library run halted after a
//! checkpoint resumes to the uninterrupted result.

use bubbly::pipeline::{
    self, CheckpointOptions, Method, PipelineError, RunOptions, RunSpec, ShellSpec, Tangential,
    VmStart,
};
use std::process::Command;

/// The `bubbly shell --model bvm` flags of `spec`; panics on a field the CLI cannot express
/// (the CLI's VM start uses --max-iter, tolerance 1e-8 and the default T1 rounds).
fn cli_args(spec: &RunSpec) -> Vec<String> {
    let ShellSpec::CasparKlug { t1, t2 } = spec.shell else {
        panic!("a CK shell");
    };
    assert_eq!(
        spec.vm,
        VmStart {
            max_iter: spec.max_iter,
            ..VmStart::default()
        },
        "not expressible by the CLI"
    );
    assert!(spec.defect_gamma_a.is_none(), "no --defect-gamma-a flag");
    let mut a: Vec<String> = [
        "shell",
        "--model",
        "bvm",
        "--json",
        "--ck",
        &format!("{t1},{t2}"),
        "--gamma-a",
        &spec.gamma_a.to_string(),
        "--gamma-b",
        &spec.gamma_b.to_string(),
        "--refine",
        &spec.level.to_string(),
        "--tol",
        &spec.tol.to_string(),
        "--max-iter",
        &spec.max_iter.to_string(),
        "--bending",
        &spec.kappa.to_string(),
        "--line-tension",
        &spec.line_tension.to_string(),
        "--t1-length",
        &spec.vm.t1_length.to_string(),
        "--method",
        match spec.method {
            Method::Lbfgs => "lbfgs",
            Method::Newton => "newton",
            Method::Auto => "auto",
            Method::NewtonOrLbfgs => "newton-or-lbfgs",
        },
        "--tangential",
        match spec.tangential {
            Tangential::Average => "average",
            Tangential::AverageAll => "average-all",
            Tangential::EveryLevel => "every-level",
            Tangential::Free => "free",
        },
        "--bending-ramp",
        &spec.bending_ramp.to_string(),
        // The CLI's default is 1 at levels >= 1; the spec's own value either way.
        "--collapse-check-every",
        &spec.collapse_check_every.to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut opt = |flag: &str, v: Option<f64>| {
        if let Some(v) = v {
            a.push(flag.into());
            a.push(v.to_string());
        }
    };
    opt("--max-seconds", spec.max_seconds);
    opt("--gamma-defect", spec.defect_gamma);
    opt("--gamma-defect-b", spec.defect_gamma_b);
    opt("--lumen-ratio", spec.lumen_ratio);
    // The CLI's default is collapses on; the spec's own value either way.
    a.push(
        if spec.collapses {
            "--collapses"
        } else {
            "--no-collapses"
        }
        .into(),
    );
    if spec.no_zip {
        a.push("--no-zip".into());
    }
    a
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-12 * a.abs().max(1.0),
        "{what}: CLI {a} vs library {b}"
    );
}

/// Run `spec` both ways and compare.
fn same_both_ways(spec: &RunSpec) -> pipeline::RunResult {
    let args = cli_args(spec);
    let out = Command::new(env!("CARGO_BIN_EXE_bubbly"))
        .args(&args)
        .output()
        .unwrap();
    let whole: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: {e}: {}", String::from_utf8_lossy(&out.stderr)));
    let cli = &whole["result"];
    let code = if cli["converged"] == true { 0 } else { 3 };
    assert_eq!(out.status.code(), Some(code), "{args:?}");
    // The echoed input is the library's spec, field for field.
    assert_eq!(whole["input"]["spec"], serde_json::to_value(spec).unwrap());
    let dir = tempfile::tempdir().unwrap();
    let (lib, cached) = pipeline::run_cached(spec, dir.path()).unwrap();
    assert!(!cached);
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    close(
        f(&cli["vm_energy"]),
        lib.vm_side().unwrap().energy,
        "VM energy",
    );
    assert_eq!(cli["vm_converged"], lib.vm_side().unwrap().converged);
    close(f(&cli["energy"]), lib.bvm.energy, "BVM energy");
    let levels = cli["levels"].as_array().unwrap();
    assert_eq!(levels.len(), lib.levels.len());
    for (c, l) in levels.iter().zip(&lib.levels) {
        close(f(&c["energy"]), l.energy, "level energy");
        assert_eq!(c["iterations"], l.iterations);
        assert_eq!(c["converged"], l.converged);
        assert_eq!(c["message"], l.message.as_str());
    }
    assert_eq!(cli["converged"], lib.converged);
    assert_eq!(cli["message"], lib.message.as_str());
    // Opening angles: every cell's, and the class means of both models.
    let cells = cli["measure"]["cells"].as_array().unwrap();
    assert_eq!(cells.len(), lib.bvm.cells.len());
    for (c, l) in cells.iter().zip(&lib.bvm.cells) {
        close(f(&c["half_angle_deg"]), l.half_angle_deg, "cell angle");
    }
    for c in cli["measure"]["classes"].as_array().unwrap() {
        let n = c["neighbours"].as_u64().unwrap() as usize;
        let l = lib.bvm.class(n).unwrap();
        assert_eq!(c["count"], l.count);
        assert!((f(&c["half_angle_deg_mean"]) - l.half_angle_deg_mean).abs() < 1e-10);
    }
    for c in cli["vm_half_angle_deg"].as_array().unwrap() {
        let n = c[0].as_u64().unwrap() as usize;
        assert!(
            (f(&c[1]) - lib.vm_side().unwrap().class(n).unwrap().half_angle_deg_mean).abs() < 1e-10
        );
    }
    lib
}

/// CK (2,0) at Γ = 0.9, BVM level 1, the CLI's defaults: converged at both levels.
#[test]
fn cli_and_figures_agree_on_a_converged_run() {
    let mut s = RunSpec::new(ShellSpec::CasparKlug { t1: 2, t2: 0 }, 0.9, 1);
    s.tol = 1e-6;
    s.max_iter = 100_000;
    s.max_seconds = None;
    s.vm.max_iter = s.max_iter;
    let r = same_both_ways(&s);
    assert!(
        r.converged && r.vm_side().unwrap().converged,
        "{}",
        r.message
    );
}

/// The same shell with the figures' settings (L-BFGS then Newton, collapses), its pentagons'
/// tensions lowered (apical 0.7, basal 0.8), stopped by its iteration limit at level 1.
#[test]
fn cli_and_figures_agree_on_a_run_at_its_limit() {
    let mut s = RunSpec::new(ShellSpec::CasparKlug { t1: 2, t2: 0 }, 0.9, 1);
    s.method = Method::Auto;
    s.tol = 1e-4;
    s.max_iter = 300;
    s.max_seconds = None;
    s.vm.max_iter = s.max_iter;
    s.collapses = true;
    s.defect_gamma = Some(0.7);
    s.defect_gamma_b = Some(0.8);
    let r = same_both_ways(&s);
    assert!(r.levels[0].converged);
    assert!(!r.converged, "{}", r.message);
    assert!(r.message.contains("iteration limit"), "{}", r.message);
    assert!(r.collapses.unwrap().rounds > 0);
    // The rule: both pentagon tensions set, the hexagons keep Γ.
    let (_, mesh) = pipeline::rebuild(&r).unwrap();
    let nb = mesh.neighbours();
    for p in &mesh.polygons {
        let Some(c) = p.cells[0] else { continue };
        let want = match (p.kind, nb[c]) {
            (bubbly::bvm::mesh::FaceKind::Apical, 5) => 0.7,
            (bubbly::bvm::mesh::FaceKind::Basal, 5) => 0.8,
            (bubbly::bvm::mesh::FaceKind::Lateral, _) => continue,
            _ => 0.9,
        };
        assert_eq!(p.tension, want);
    }
}

#[test]
fn defect_tension_rule() {
    let mut s = RunSpec::new(ShellSpec::CasparKlug { t1: 1, t2: 1 }, 0.9, 0);
    s.gamma_b = 1.0;
    assert_eq!(s.defect_tensions(), None);
    s.defect_gamma = Some(0.5);
    assert_eq!(s.defect_tensions(), Some((0.5, 0.5)));
    s.defect_gamma_b = Some(0.957);
    assert_eq!(s.defect_tensions(), Some((0.5, 0.957)));
    s.defect_gamma = None;
    assert_eq!(s.defect_tensions(), Some((0.9, 0.957)));
    s.defect_gamma_a = Some(0.3);
    assert_eq!(s.defect_tensions(), Some((0.3, 0.957)));
}

/// Resume `spec` from the checkpoint of `opts` (the halt hook off) to the end.
fn resume(spec: &RunSpec, opts: &mut RunOptions) -> pipeline::RunResult {
    let ck = opts.checkpoint.as_mut().unwrap();
    ck.halt_after = None;
    ck.resume = true;
    pipeline::run_observed(spec, opts, &mut |_| {})
        .unwrap()
        .result
}

/// The library's checkpoints: a converging run (Newton on (1,1) to level 1) halted right after
/// its 2nd checkpoint, one in the middle and its last but one (a save after every step, so the
/// halts land inside level 0, inside level 1 and after it), and resumed, ends exactly where the
/// uninterrupted run does (energy, positions, iterations to the last bit); another spec is refused.
#[test]
fn library_run_halts_and_resumes() {
    let mut spec = RunSpec::new(ShellSpec::CasparKlug { t1: 1, t2: 1 }, 0.6, 1);
    spec.max_seconds = None; // iteration limits only
    let whole = pipeline::run(&spec).unwrap();
    assert!(whole.converged, "{}", whole.message);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.ckpt.json");
    let every_step = |halt_after| {
        let mut ck = CheckpointOptions::new(&path);
        ck.every_seconds = 0.0;
        ck.halt_after = halt_after;
        RunOptions {
            checkpoint: Some(ck),
        }
    };
    let mut saved = 0;
    pipeline::run_observed(&spec, &every_step(None), &mut |e| {
        if let pipeline::Event::Saved { written } = e {
            saved = *written;
        }
    })
    .unwrap();
    assert!(saved > 10, "{saved} checkpoints");
    let mut opts = every_step(None);
    for halt in [2, saved / 2, saved - 1] {
        opts = every_step(Some(halt));
        let mut events = Vec::new();
        let err = pipeline::run_observed(&spec, &opts, &mut |e| events.push(format!("{e:?}")))
            .unwrap_err();
        assert!(
            matches!(err, PipelineError::Halted { checkpoints } if checkpoints == halt),
            "{err}"
        );
        assert!(events.iter().any(|e| e.starts_with("VmRelaxed")));
        let resumed = resume(&spec, &mut opts);
        assert_eq!(resumed.vm, whole.vm, "halt {halt}");
        assert_eq!(resumed.bvm.energy, whole.bvm.energy, "halt {halt}");
        assert_eq!(resumed.bvm.x, whole.bvm.x, "halt {halt}");
        assert_eq!(resumed.levels.len(), 2);
        for (a, b) in resumed.levels.iter().zip(&whole.levels) {
            assert_eq!(
                (a.energy, a.iterations, &a.message),
                (b.energy, b.iterations, &b.message),
                "halt {halt}"
            );
        }
    }
    let mut other = spec.clone();
    other.gamma_a = 0.7;
    let err = pipeline::run_observed(&other, &opts, &mut |_| {}).unwrap_err();
    assert!(err.to_string().contains("other inputs"), "{err}");
}

/// A checkpoint inside a level holds the minimiser's whole state: a run that ends at its
/// iteration limit (L-BFGS on (2,0) to level 1, 300 iterations a level), halted right after a
/// checkpoint inside a level and resumed, ends exactly where the uninterrupted run ends: same
/// termination, iterations and energy to the last bit.
#[test]
fn a_resumed_level_is_the_uninterrupted_level() {
    let mut spec = RunSpec::new(ShellSpec::CasparKlug { t1: 2, t2: 0 }, 0.9, 1);
    spec.max_iter = 300;
    spec.max_seconds = None;
    spec.tol = 1e-10;
    spec.method = Method::Lbfgs;
    let whole = pipeline::run(&spec).unwrap();
    let last = whole.levels.last().unwrap();
    assert!(
        !last.converged && last.message.contains("iteration limit"),
        "{}",
        last.message
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.ckpt.json");
    let mut ck = CheckpointOptions::new(&path);
    ck.every_seconds = 0.0;
    // One checkpoint after the VM start, one per step (every_seconds = 0) and one per level end.
    ck.halt_after = Some(200);
    let mut opts = RunOptions {
        checkpoint: Some(ck),
    };
    let err = pipeline::run_observed(&spec, &opts, &mut |_| {}).unwrap_err();
    assert!(matches!(err, PipelineError::Halted { .. }), "{err}");
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert!(
        saved["solver"].is_object(),
        "the solver state is in the checkpoint"
    );
    let resumed = resume(&spec, &mut opts);
    let rl = resumed.levels.last().unwrap();
    assert_eq!(rl.message, last.message);
    assert_eq!(rl.iterations, last.iterations);
    assert_eq!(resumed.bvm.energy, whole.bvm.energy);
    assert_eq!(resumed.bvm.x, whole.bvm.x);
}

/// A fixed-topology level that stalls gets the hint that fits its level: `t1` flips act on a
/// plain level 0 only, so above it the hint names the one-sided policy instead.
#[test]
fn a_stalled_fixed_level_is_pointed_to_the_policy_that_acts_there() {
    use bubbly::api::shell::stall_hint;
    let mut spec = RunSpec::new(ShellSpec::Random { n: 40, seed: 1 }, 0.9, 1);
    spec.collapses = true;
    // The CLI's default: regularised rounds from level 1.
    spec.tangential = Tangential::AverageAll;
    let stalled = "not converged: stalled, energy fell by 2.84e-13 over the last 400 iterations";
    let l0 = stall_hint(&spec, 0, stalled, 0.2);
    let l1 = stall_hint(&spec, 1, stalled, 0.2);
    assert!(l0.contains("--topology t1"), "{l0}");
    assert!(
        l1.contains("--topology scutoid") && !l1.contains("t1"),
        "{l1}"
    );
    // A level 1 at its safety net is pointed to the earlier contraction check, until it is on.
    let timed = "not converged: time limit 900 s reached, gradient norm 6.134e-8";
    let t1 = stall_hint(&spec, 1, timed, 6.1e-8);
    assert!(
        t1.contains("--collapse-check-every 1") && t1.contains("--max-seconds"),
        "{t1}"
    );
    assert!(!stall_hint(&spec, 0, timed, 6.1e-8).contains("collapse-check"));
    spec.collapse_check_every = 1;
    assert_eq!(
        stall_hint(&spec, 1, timed, 6.1e-8),
        "try a larger --max-seconds (or none)"
    );
    // Rounds at their limit: a neighbour change is named only while the solve is unconverged.
    let rounds = "not converged: round limit 2000 reached";
    let open = stall_hint(&spec, 1, rounds, 0.2);
    let settled = stall_hint(&spec, 1, rounds, 1.9e-10);
    assert!(open.contains("neighbour change"), "{open}");
    assert!(
        settled.contains("did not settle")
            && !settled.contains("neighbour change")
            && !settled.contains("zip shut"),
        "{settled}"
    );
    // At half the lateral tension on a side the lateral faces zip shut: the degenerate minimum
    // is named, whichever side it is.
    spec.gamma_b = 0.5;
    let threshold = stall_hint(&spec, 1, rounds, 1.9e-10);
    assert!(
        threshold.contains("zip shut") && threshold.contains("degenerate"),
        "{threshold}"
    );
}

/// A level that stalled on a pinched face is told so, not to raise --max-iter; without a pinch
/// the hint is `stall_hint`'s.
#[test]
fn a_level_stalled_on_a_pinched_face_names_the_face() {
    use bubbly::api::shell::{level_hint, stall_hint};
    use bubbly::bvm::io::LevelSummary;
    use bubbly::bvm::mesh::FaceKind;
    use bubbly::bvm::remesh::PinchedFace;
    let mut spec = RunSpec::new(ShellSpec::Random { n: 40, seed: 1 }, 1.1, 0);
    spec.collapses = true;
    let msg = "not converged: iteration limit 20000 reached, gradient norm 2.064e-1";
    let mut l = LevelSummary {
        level: 0,
        n_vertices: 0,
        n_facets: 0,
        energy: 0.0,
        iterations: 20000,
        factorisations: 0,
        energy_evaluations: 0,
        grad_norm: 0.2,
        max_volume_error: 0.0,
        converged: false,
        message: msg.into(),
        wall_seconds: 0.0,
        remesh: None,
        pinched: Vec::new(),
    };
    assert_eq!(level_hint(&spec, &l), stall_hint(&spec, 0, msg, 0.2));
    assert!(level_hint(&spec, &l).contains("--max-iter"));
    l.pinched = vec![
        PinchedFace {
            kind: FaceKind::Basal,
            cells: [Some(398), None],
            quality: 3e-15,
        },
        PinchedFace {
            kind: FaceKind::Lateral,
            cells: [Some(4), Some(56)],
            quality: 2e-8,
        },
    ];
    let h = level_hint(&spec, &l);
    assert!(
        h.contains("cell 398's basal face is pinched")
            && h.contains("2 faces in all")
            && h.contains("does not converge it"),
        "{h}"
    );
}

/// The CLI's contraction defaults: round-end checks at every level (every-step checks, faster on
/// random shells, leave the README's (2,0) minimum one a re-read moves: docs/shells.md), an
/// explicit N kept; `--no-zip` turns the zip off in the contractions the run makes, and
/// `scutoid` never zips.
#[test]
fn the_cli_checks_for_contractions_at_round_ends_and_zips_unless_told() {
    use bubbly::api::shell::{Model, ShellInput};
    use bubbly::pipeline::Topology;
    let input = |refine: usize| ShellInput {
        model: Model::Bvm,
        random: Some(40),
        refine: Some(refine),
        ..ShellInput::default()
    };
    assert_eq!(input(0).spec().unwrap().collapse_check_every, 0);
    assert_eq!(input(1).spec().unwrap().collapse_check_every, 0);
    let every = ShellInput {
        collapse_check_every: Some(1),
        ..input(2)
    };
    assert_eq!(every.spec().unwrap().collapse_check_every, 1);
    let spec = input(1).spec().unwrap();
    assert!(spec.collapse_options().zip_lines);
    let no_zip = ShellInput {
        no_zip: true,
        ..input(1)
    }
    .spec()
    .unwrap();
    assert!(!no_zip.collapse_options().zip_lines);
    let json = serde_json::to_value(&no_zip).unwrap();
    assert_eq!(json["no_zip"], true);
    assert!(serde_json::to_value(&spec).unwrap().get("no_zip").is_none());
    let scutoid = ShellInput {
        topology: Some(Topology::Scutoid),
        ..input(1)
    };
    assert!(!scutoid.spec().unwrap().collapse_options().zip_lines);
}
