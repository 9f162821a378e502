//! Agreement with Surface Evolver (evolver-nox-d) on identical triangulations: bubbly writes the
//! BVM shell (2,0) as .fe at each refinement level (level L + 1 is bubbly's level-L minimum,
//! refined), both programs evaluate it (energy, every term, volumes: 1e-12), both relax it from
//! that same start, and the relaxed energies agree within 1e-6 relative per level; so do their
//! Richardson extrapolations (1e-4). Also Γ = 0.9, the lumen (V/V_VM), bending and line-tension
//! variants at level 0. Evolver's energies are stored in `tests/data/evolver/bvm_*.txt` (with the
//! script): without the binary bubbly is compared with them and the live run is skipped visibly
//! (an error where BUBBLY_REQUIRE_EVOLVER is set).
//!
//! Γ = 0.6 for the refined levels: at Γ = 0.9 the pentagons' luminal faces of this small shell
//! collapse in the BVM (the paper's fig:fig_ico_shells_bubbly d) once they can curve, the minimum
//! is then not smooth and neither program converges its gradient (energies still agree to the
//! size of their residual).
//!
//! Levels 0 and 1: bubbly converges its projected gradient (Newton, 1e-7). Level 2 has no smooth
//! minimum with free vertices: lateral triangles slide into zero area and the energy keeps falling
//! in steps of ~1e-9 relative, in both programs. There bubbly runs 1500 L-BFGS iterations and
//! Evolver 2000 conjugate-gradient steps; both are then on that plateau, and the test asserts
//! their energies agree within 1e-6 (they do to ~1e-7), not that either gradient converged.

use bubbly::bvm::BvmMesh;
use bubbly::bvm::energy::{Evaluator, volumes};
use bubbly::bvm::io::write_fe;
use bubbly::bvm::minimise::{Method, minimise, richardson};
use bubbly::constrained::SolverOptions;
use bubbly::shell::{caspar_klug, minimise as vm_minimise};
use std::process::Command;

use crate::evolver_support as evolver;

struct EvolverRun {
    /// Energy before any step, then after each block of conjugate-gradient steps.
    energies: Vec<f64>,
    /// Live runs only (the stored outputs keep energies).
    volumes: Option<Vec<f64>>,
    bend: Option<f64>,
    seconds: f64,
}

/// Evaluate `mesh` in Evolver and relax it with `blocks` blocks of 200 conjugate-gradient steps
/// (`live`), or read that run's stored energies; a live run is checked against the stored one.
fn run_evolver(
    dir: &std::path::Path,
    name: &str,
    mesh: &BvmMesh,
    blocks: usize,
    live: bool,
) -> EvolverRun {
    let data = format!("bvm_{name}");
    if !live {
        let st = evolver::Stored::load(&data);
        return EvolverRun {
            energies: st.values("E"),
            volumes: None,
            bend: st.values("B").first().copied(),
            seconds: 0.0,
        };
    }
    let fe = dir.join(format!("{name}.fe"));
    write_fe(fe.to_str().unwrap(), mesh).unwrap();
    // The writer makes one quantity per distinct κ_if: bend, bend2, … (every non-flat polygon
    // has an interior point at level 0, so its κ_if is among them).
    let mut kappas: Vec<f64> = (0..mesh.polygons.len())
        .map(|p| mesh.kappa_of(p))
        .filter(|&k| k > 0.0)
        .collect();
    kappas.sort_by(f64::total_cmp);
    kappas.dedup();
    let bend = if kappas.is_empty() {
        String::new()
    } else {
        let sum: Vec<String> = (0..kappas.len())
            .map(|i| match i {
                0 => "bend.value".to_string(),
                _ => format!("bend{}.value", i + 1),
            })
            .collect();
        format!("printf \"BUBBLY_B %.17g\\n\", {}\n", sum.join(" + "))
    };
    let script = format!(
        "printf \"BUBBLY_E %.17g\\n\", total_energy\n{bend}\
         foreach body bb do printf \"BUBBLY_V %d %.17g\\n\", bb.id, bb.volume\n\
         U\nfor (inx := 1; inx <= {blocks}; inx += 1) {{ g 200; printf \"BUBBLY_E %.17g\\n\", total_energy }}\n\
         foreach body bb do printf \"BUBBLY_W %d %.17g\\n\", bb.id, bb.volume\nq\nq\n"
    );
    let cmd = dir.join(format!("{name}.cmd"));
    std::fs::write(&cmd, &script).unwrap();
    let t = std::time::Instant::now();
    let out = Command::new(evolver::BINARY)
        .arg("-x")
        .arg("-f")
        .arg(&cmd)
        .arg(&fe)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("evolver runs");
    let seconds = t.elapsed().as_secs_f64();
    let text = String::from_utf8_lossy(&out.stdout);
    let (mut energies, mut vols, mut bendv, mut after) = (Vec::new(), Vec::new(), None, Vec::new());
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        match f.first() {
            Some(&"BUBBLY_E") => energies.push(f[1].parse::<f64>().unwrap()),
            Some(&"BUBBLY_B") => bendv = Some(f[1].parse::<f64>().unwrap()),
            Some(&"BUBBLY_V") => vols.push(f[2].parse::<f64>().unwrap()),
            Some(&"BUBBLY_W") => after.push(f[2].parse::<f64>().unwrap()),
            _ => {}
        }
    }
    assert_eq!(
        energies.len(),
        blocks + 1,
        "evolver output not understood:\n{text}"
    );
    let dv = after
        .iter()
        .zip(&mesh.bodies)
        .fold(0.0f64, |m, (v, b)| m.max((v - b.target).abs()));
    assert!(dv < 1e-8, "Evolver volumes drift by {dv}");
    let stored: Vec<(String, f64)> = bendv
        .iter()
        .map(|&b| ("B".to_string(), b))
        .chain(energies.iter().map(|&e| ("E".to_string(), e)))
        .collect();
    let header = format!(
        "Surface Evolver on bubbly's BVM mesh `{name}` (tests/bvm/evolver.rs writes {name}.fe):\n\
         {} -x -f {name}.cmd {name}.fe, with {name}.cmd:\n{script}\n\
         B: bending energy at the start; E: total energy at the start, then after each `g 200`",
        evolver::BINARY
    );
    evolver::check_stored(&data, &header, &stored, 1e-9);
    EvolverRun {
        energies,
        volumes: Some(vols),
        bend: bendv,
        seconds,
    }
}

fn vm_start(t1: u32, t2: u32, gamma: f64) -> BvmMesh {
    let mut s = caspar_klug(t1, t2, gamma, gamma).unwrap();
    let r = vm_minimise(&mut s, &SolverOptions::vm()).unwrap();
    assert!(r.converged(), "VM start: {}", r.termination);
    BvmMesh::from_shell(&s).unwrap()
}

/// Both evaluate the start alike; both relax it; returns (bubbly E, Evolver E).
fn compare(
    dir: &std::path::Path,
    name: &str,
    mesh: &mut BvmMesh,
    blocks: usize,
    tol: f64,
    live: bool,
) -> (f64, f64) {
    compare_with(
        dir,
        name,
        mesh,
        blocks,
        &SolverOptions {
            tol,
            ..Default::default()
        },
        true,
        live,
    )
}

/// [`compare`] with bubbly's options given; `converge`: bubbly must converge its gradient.
fn compare_with(
    dir: &std::path::Path,
    name: &str,
    mesh: &mut BvmMesh,
    blocks: usize,
    opts: &SolverOptions,
    converge: bool,
    live: bool,
) -> (f64, f64) {
    let ev = Evaluator::new(mesh);
    let parts = ev.energy(mesh, &mesh.x, None);
    let e0 = parts.total();
    let v0 = volumes(mesh, &mesh.x);
    let evo = run_evolver(dir, name, mesh, blocks, live);
    assert!(
        ((evo.energies[0] - e0) / e0).abs() <= 1e-12,
        "{name}: start energy Evolver {} vs bubbly {e0}",
        evo.energies[0]
    );
    if let Some(b) = evo.bend {
        assert!(parts.bending > 0.0);
        assert!(
            ((b - parts.bending) / parts.bending).abs() <= 1e-10,
            "{name}: bending Evolver {b} vs bubbly {}",
            parts.bending
        );
    }
    if let Some(vols) = &evo.volumes {
        assert_eq!(vols.len(), v0.len());
        for (a, b) in vols.iter().zip(&v0) {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                "{name}: volume {a} vs {b}"
            );
        }
    }
    let t = std::time::Instant::now();
    let rep = minimise(mesh, opts).unwrap();
    let tb = t.elapsed().as_secs_f64();
    if converge {
        assert!(rep.converged(), "{name}: {}", rep.termination);
    }
    let n = evo.energies.len();
    let (e_ev, e_prev) = (evo.energies[n - 1], evo.energies[n - 2]);
    let rel = ((e_ev - rep.energy) / rep.energy).abs();
    println!(
        "{name}: start {e0:.12}, bubbly {:.12} ({} it, |p| {:.1e}, {tb:.2}s), Evolver {e_ev:.12} ({} CG steps, {:.2}s; last block moved {:.1e}), rel diff {rel:.2e}",
        rep.energy,
        rep.iterations,
        rep.grad_norm,
        200 * (n - 1),
        evo.seconds,
        ((e_prev - e_ev) / e_ev).abs()
    );
    assert!(rep.energy < e0 - 1e-6 * e0, "{name}: nothing relaxed");
    assert!(rel <= 1e-6, "{name}: relaxed energies differ by {rel:.3e}");
    (rep.energy, e_ev)
}

/// `levels`: (level, Evolver blocks of 200 CG steps, `Ok(bubbly's gradient tolerance)`, or
/// `Err(n)` for a level without a smooth minimum: bubbly runs n L-BFGS iterations, unconverged).
fn ladder_agreement(check: &str, levels: &[(usize, usize, Result<f64, usize>)]) {
    let live = evolver::available(check);
    let dir = tempfile::tempdir().unwrap();
    let mut m = vm_start(2, 0, 0.6);
    let mut eb = Vec::new();
    let mut ee = Vec::new();
    for &(level, blocks, tol) in levels {
        if level > 0 {
            m.refine();
        }
        let name = format!("gamma06_l{level}");
        let (b, e) = match tol {
            Ok(tol) => compare(dir.path(), &name, &mut m, blocks, tol, live),
            Err(iters) => compare_with(
                dir.path(),
                &name,
                &mut m,
                blocks,
                &SolverOptions {
                    method: Method::Lbfgs,
                    max_iter: iters,
                    ..Default::default()
                },
                false,
                live,
            ),
        };
        eb.push(b);
        ee.push(e);
    }
    let (rb, re) = (richardson(&eb), richardson(&ee));
    let (xb, xe) = (rb.extrapolated.unwrap(), re.extrapolated.unwrap());
    let rel = ((xb - xe) / xb).abs();
    println!(
        "extrapolated: bubbly {xb:.10} (estimate ±{:.2e}), Evolver {xe:.10}, rel diff {rel:.2e}",
        rb.error_estimate.unwrap()
    );
    assert!(rel <= 1e-4);
}

#[test]
fn evolver_agrees_per_level_and_extrapolated() {
    ladder_agreement(
        "bvm::evolver::evolver_agrees_per_level_and_extrapolated",
        &[(0, 4, Ok(1e-7)), (1, 8, Ok(1e-7)), (2, 5, Err(1500))],
    );
}

#[test]
fn evolver_agrees_at_gamma_09_with_lumen_and_bending_at_level_0() {
    let live = evolver::available(
        "bvm::evolver::evolver_agrees_at_gamma_09_with_lumen_and_bending_at_level_0",
    );
    let dir = tempfile::tempdir().unwrap();
    let mut m = vm_start(2, 0, 0.9);
    compare(dir.path(), "gamma09", &mut m, 4, 1e-7, live);
    let mut m = vm_start(2, 0, 0.9);
    m.add_lumen(1.5).unwrap();
    compare(dir.path(), "gamma09_lumen15", &mut m, 4, 1e-7, live);
    // Bending: start from the relaxed BVM (curved fans) so the bending term is not zero.
    let mut m = vm_start(2, 0, 0.9);
    minimise(&mut m, &SolverOptions::bvm()).unwrap();
    m.set_kappa(0.5).unwrap();
    compare(dir.path(), "gamma09_kappa05", &mut m, 4, 1e-7, live);
    // Per-cell κ_if (the paper's stiffened hexagons): one Evolver quantity per κ_if.
    let mut m = vm_start(2, 0, 0.9);
    minimise(&mut m, &SolverOptions::bvm()).unwrap();
    let k: Vec<f64> = m
        .neighbours()
        .iter()
        .map(|&n| if n == 6 { 0.5 } else { 0.2 })
        .collect();
    m.set_cell_kappa(&k).unwrap();
    // Both evaluate it alike (every term); the relaxed minima are not compared: from this start
    // Evolver's CG ends 2.9e-5 below bubbly's converged one (|p| 1.6e-13), another basin.
    let parts = Evaluator::new(&m).energy(&m, &m.x, None);
    let evo = run_evolver(dir.path(), "gamma09_kappa_cells", &m, 1, live);
    assert!(((evo.energies[0] - parts.total()) / parts.total()).abs() <= 1e-12);
    let b = evo.bend.expect("bending printed");
    assert!(parts.bending > 0.0 && ((b - parts.bending) / parts.bending).abs() <= 1e-10);
    // The same mesh under the `star` scheme: the .fe names star_sq_mean_curvature.
    m.bending_scheme = bubbly::bvm::BendingScheme::Star;
    let parts = Evaluator::new(&m).energy(&m, &m.x, None);
    let evo = run_evolver(dir.path(), "gamma09_kappa_cells_star", &m, 1, live);
    assert!(((evo.energies[0] - parts.total()) / parts.total()).abs() <= 1e-12);
    let b = evo.bend.expect("bending printed");
    assert!(parts.bending > 0.0 && ((b - parts.bending) / parts.bending).abs() <= 1e-10);
    // Line tension on the basal junctions.
    let mut m = vm_start(2, 0, 0.9);
    m.set_line_tension(0.1).unwrap();
    compare(dir.path(), "gamma09_tau01", &mut m, 4, 1e-7, live);
}
