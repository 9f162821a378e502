//! `bubbly._native`: the thin PyO3 layer under the `bubbly` Python package. Every call takes the
//! same serde input as the CLI (as JSON text) and returns the same `{version, input, result}`
//! report through `bubbly::api`, so Python and the CLI cannot disagree; the GIL is released while
//! the library computes. The Python side (`pysrc/bubbly/__init__.py`) builds the inputs from
//! keyword arguments and wraps the reports.

use bubbly::api::{self, ApiError, Report};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;

fn py_err(e: ApiError) -> PyErr {
    match e {
        ApiError::Input(m) => PyValueError::new_err(m),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

fn parse<T: serde::de::DeserializeOwned>(text: &str) -> PyResult<T> {
    serde_json::from_str(text).map_err(|e| PyValueError::new_err(format!("bad input: {e}")))
}

/// (envelope JSON, why not converged or None).
fn out(r: Report) -> (String, Option<String>) {
    (r.envelope().to_string(), r.not_converged)
}

/// A continuum call by name ("core", "tip_vm", "tip", "screened", "critical") on its JSON input.
#[pyfunction]
fn continuum(py: Python<'_>, name: &str, input: &str) -> PyResult<(String, Option<String>)> {
    use api::continuum as c;
    let name = name.to_string();
    let input = input.to_string();
    py.detach(move || -> PyResult<_> {
        let r = match name.as_str() {
            "core" => c::core(&parse(&input)?),
            "tip_vm" => c::tip_vm(&parse(&input)?),
            "tip" => c::tip(&parse(&input)?),
            "screened" => c::screened(&parse(&input)?),
            "critical" => c::critical(&parse(&input)?, &mut || {}).map(|c| c.report),
            other => {
                return Err(PyValueError::new_err(format!(
                    "no continuum call '{other}'"
                )));
            }
        };
        Ok(out(r.map_err(py_err)?))
    })
}

/// A landscape: (envelope JSON, δ/2 axis in degrees, a axis, energies row-major with NaN where
/// infeasible; the Python side turns NaN into a mask).
#[pyfunction]
fn landscape(py: Python<'_>, input: &str) -> PyResult<(String, Vec<f64>, Vec<f64>, Vec<f64>)> {
    let i: api::continuum::LandscapeInput = parse(input)?;
    py.detach(move || {
        let l = api::continuum::landscape(&i, &|| {}).map_err(py_err)?;
        let e = l
            .landscape
            .energies
            .iter()
            .map(|e| e.unwrap_or(f64::NAN))
            .collect();
        let h = l
            .landscape
            .half_angles
            .iter()
            .map(|h| h.to_degrees())
            .collect();
        Ok((
            l.report.envelope().to_string(),
            h,
            l.landscape.edges.clone(),
            e,
        ))
    })
}

/// A relaxed shell: its mesh, kept for the arrays and the writers.
#[pyclass(frozen)]
struct Relaxed {
    inner: api::shell::Relaxed,
}

#[pymethods]
impl Relaxed {
    /// (vertices flat [x0, y0, z0, …], triangles flat [i, j, k, …], cell id per triangle (−1:
    /// none), face type per triangle (0 apical, 1 basal, 2 lateral)). VM polygons are fanned
    /// from their first corner; BVM triangles are the mesh's facets.
    fn arrays(&self) -> (Vec<f64>, Vec<i64>, Vec<i64>, Vec<i64>) {
        use bubbly::bvm::mesh::FaceKind;
        match &self.inner {
            api::shell::Relaxed::Vm(vm) => {
                let s = &vm.shell;
                let m = s.n_corners;
                let (mut tri, mut cell, mut kind) = (Vec::new(), Vec::new(), Vec::new());
                let mut fan = |poly: &[usize], c: usize, k: i64| {
                    for w in 1..poly.len().saturating_sub(1) {
                        tri.extend([poly[0], poly[w], poly[w + 1]].map(|v| v as i64));
                        cell.push(c as i64);
                        kind.push(k);
                    }
                };
                for (c, corners) in s.cells.iter().enumerate() {
                    let apical: Vec<usize> = corners.iter().rev().copied().collect();
                    fan(&apical, c, 0);
                    let basal: Vec<usize> = corners.iter().map(|&j| m + j).collect();
                    fan(&basal, c, 1);
                }
                for l in &s.laterals {
                    let [a, b] = l.corners;
                    fan(&[a, b, m + b, m + a], l.cells[0], 2);
                }
                (s.x.clone(), tri, cell, kind)
            }
            api::shell::Relaxed::Bvm(run) => {
                let mesh = &run.mesh;
                let mut x = Vec::with_capacity(3 * mesh.n_vertices());
                for v in 0..mesh.n_vertices() {
                    x.extend(mesh.pos(v));
                }
                let mut tri = Vec::with_capacity(3 * mesh.facets.len());
                let (mut cell, mut kind) = (Vec::new(), Vec::new());
                for f in &mesh.facets {
                    tri.extend(f.v.map(|v| v as i64));
                    let p = &mesh.polygons[f.poly];
                    cell.push(p.cells[0].map_or(-1, |c| c as i64));
                    kind.push(match p.kind {
                        FaceKind::Apical => 0,
                        FaceKind::Basal => 1,
                        FaceKind::Lateral => 2,
                    });
                }
                (x, tri, cell, kind)
            }
        }
    }

    /// Per-cell measurements as JSON records (neighbours, areas, half_angle_deg, …).
    fn cells(&self) -> PyResult<String> {
        let v = match &self.inner {
            api::shell::Relaxed::Vm(vm) => serde_json::to_string(&vm.measure.cells),
            api::shell::Relaxed::Bvm(run) => serde_json::to_string(&run.measure.cells),
        };
        v.map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// Write VTK XML PolyData (.vtp) of the shell.
    fn write_vtp(&self, path: &str) -> PyResult<()> {
        let r = match &self.inner {
            api::shell::Relaxed::Vm(vm) => {
                bubbly::shell::io::write_vtp(path, &vm.shell).map_err(|e| e.to_string())
            }
            api::shell::Relaxed::Bvm(run) => {
                bubbly::bvm::io::write_vtp(path, &run.mesh).map_err(|e| e.to_string())
            }
        };
        r.map_err(PyValueError::new_err)
    }

    /// Write a Surface Evolver datafile of the shell (VM: centres pinned to corner means).
    fn write_fe(&self, path: &str) -> PyResult<()> {
        let r = match &self.inner {
            api::shell::Relaxed::Vm(vm) => {
                bubbly::shell::io::write_fe(path, &vm.shell, true).map_err(|e| e.to_string())
            }
            api::shell::Relaxed::Bvm(run) => {
                bubbly::bvm::io::write_fe(path, &run.mesh).map_err(|e| e.to_string())
            }
        };
        r.map_err(PyValueError::new_err)
    }
}

/// A shell input from `relax`'s keywords (a JSON object of `ShellInput` field names): an unknown
/// one is a TypeError, as Python's own for a misspelt keyword, a bad value a ValueError naming its
/// flag ([`api::from_keywords`]). The keywords are the struct's fields, so a new option needs no
/// edit here nor in Python.
fn shell_input(text: &str) -> PyResult<api::shell::ShellInput> {
    let kw: serde_json::Map<String, serde_json::Value> = parse(text)?;
    let keys = kw.keys().map(String::as_str);
    if let Some((k, near)) = api::unknown_field::<api::shell::ShellInput>(keys) {
        let hint = near.map_or(String::new(), |n| format!("; did you mean '{n}'?"));
        return Err(PyTypeError::new_err(format!(
            "relax() got an unexpected keyword argument '{k}' (bubbly shell has no {}){hint}",
            api::flag(k)
        )));
    }
    api::from_keywords(&kw).map_err(py_err)
}

/// The shell options' names (`ShellInput`'s fields): what `relax` takes as keywords.
#[pyfunction]
fn shell_fields() -> Vec<&'static str> {
    api::shell::ShellInput::fields().to_vec()
}

/// Check a shell input now (a file shell is read and parsed): the error names the flag.
#[pyfunction]
fn check_shell(py: Python<'_>, input: &str) -> PyResult<()> {
    let i: api::shell::ShellInput = parse(input)?;
    py.detach(move || i.spec().map(|_| ()).map_err(py_err))
}

/// Relax a shell (the CLI's `bubbly shell` input as JSON). `progress`, if given, is called with
/// (level, iteration, energy, |p|) every `every` iterations and at the end of every stage
/// (level −1: the VM start), whichever minimiser runs. `checkpoint`, `resume`,
/// `checkpoint_every`: the CLI's flags of the same names.
#[pyfunction]
#[pyo3(signature = (input, progress=None, every=100, checkpoint=None, resume=false, checkpoint_every=30.0))]
fn relax(
    py: Python<'_>,
    input: &str,
    progress: Option<Py<PyAny>>,
    every: usize,
    checkpoint: Option<std::path::PathBuf>,
    resume: bool,
    checkpoint_every: f64,
) -> PyResult<(String, Option<String>, Relaxed)> {
    use bubbly::pipeline::Event;
    let i = shell_input(input)?;
    let every = every.max(1);
    let opts = api::shell::run_options(checkpoint.as_deref(), resume, checkpoint_every, None)
        .map_err(py_err)?;
    py.detach(move || {
        let mut callback_error: Option<PyErr> = None;
        let mut observer = |e: &Event<'_>| {
            // (level, iteration, energy, |p|, whether a stage ended).
            let (level, iteration, energy, grad, last) = match *e {
                Event::VmStep {
                    iteration,
                    energy,
                    grad_norm,
                    ..
                } => (-1i64, iteration, energy, grad_norm, false),
                Event::VmRelaxed { report, .. } => {
                    (-1, report.iterations, report.energy, report.grad_norm, true)
                }
                Event::Step {
                    level,
                    iteration,
                    energy,
                    grad_norm,
                    ..
                } => (level as i64, iteration, energy, grad_norm, false),
                Event::LevelDone { summary } => (
                    summary.level as i64,
                    summary.iterations,
                    summary.energy,
                    summary.grad_norm,
                    true,
                ),
                _ => return,
            };
            if !(last || iteration % every == 0) || callback_error.is_some() {
                return;
            }
            if let Some(cb) = &progress {
                Python::attach(|py| {
                    if let Err(err) = cb.call1(py, (level, iteration, energy, grad)) {
                        callback_error = Some(err);
                    }
                });
            }
        };
        let (r, relaxed) = api::shell::relax(&i, &opts, &mut observer).map_err(py_err)?;
        if let Some(err) = callback_error {
            return Err(err);
        }
        let (text, why) = out(r);
        Ok((text, why, Relaxed { inner: relaxed }))
    })
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(continuum, m)?)?;
    m.add_function(wrap_pyfunction!(landscape, m)?)?;
    m.add_function(wrap_pyfunction!(relax, m)?)?;
    m.add_function(wrap_pyfunction!(check_shell, m)?)?;
    m.add_function(wrap_pyfunction!(shell_fields, m)?)?;
    m.add_class::<Relaxed>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
