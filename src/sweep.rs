//! Parameter sweeps: a plan (TOML) names one kind of call (a continuum call, a shell run as the CLI
//! flags give it, or a whole [`RunSpec`]), its base input (the CLI's flags, as [`crate::api`] takes
//! them, or the spec's fields) and either axes combined as a product or zipped, or a list of
//! explicit runs (`[[run]]` tables, each merged onto the base). Each run has an index (its place
//! in the plan) and a key (a hash of its input; for `kind = "run"` the pipeline's own
//! [`RunSpec::key`], so the figures find their runs by it), runs one at a time, and leaves one JSON
//! file `KEY.json` in the results folder (atomically; `KEY.err` if it failed), so finished runs
//! are skipped, shards and local pools share one folder, and a BVM run killed in the middle
//! resumes from `KEY.ckpt.json`. [`merge`] writes one tidy table in index order: the same plan
//! gives the same table whatever the sharding or the order (machine-dependent timings are left
//! out).

use crate::api::{self, ApiError};
use crate::geom::write_atomic;
use crate::pipeline::{CheckpointOptions, RunOptions, RunResult, RunSpec};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};
use std::path::{Path, PathBuf};

/// What a plan runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    Core,
    TipVm,
    Tip,
    Screened,
    Critical,
    Shell,
    /// A whole pipeline run: the input is a [`RunSpec`] (its serde fields; TOML has no null, so
    /// a field that is None is left out), the record keeps its [`RunResult`] (what `fig --results`
    /// draws from) and the merge its scalar outputs.
    Run,
}

/// How the axes combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Combine {
    /// Every combination, the last axis fastest.
    #[default]
    Product,
    /// The i-th value of every axis together (all axes of one length).
    Zip,
}

/// One axis: a list of values, or `range = [start, stop, count]` (inclusive, evenly spaced,
/// rounded to 12 significant digits).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// The input field it sets (a flag's snake_case name, e.g. `gamma`, `seed`, `ck`).
    pub name: String,
    #[serde(default)]
    pub values: Option<Vec<Value>>,
    #[serde(default)]
    pub range: Option<(f64, f64, usize)>,
}

/// A sweep plan: `base` with either axes or a list of explicit runs (not both).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    pub kind: Kind,
    #[serde(default, skip_serializing_if = "is_default")]
    pub combine: Combine,
    /// The input every run starts from.
    #[serde(default)]
    pub base: Map<String, Value>,
    #[serde(default, rename = "axis", skip_serializing_if = "Vec::is_empty")]
    pub axes: Vec<Axis>,
    /// Explicit runs (`[[run]]` tables): each one's keys replace the base's keys of the same name
    /// (a whole value, e.g. a whole `shell`, not merged field by field).
    #[serde(default, rename = "run", skip_serializing_if = "Vec::is_empty")]
    pub listed: Vec<Map<String, Value>>,
}

fn is_default(c: &Combine) -> bool {
    *c == Combine::default()
}

/// One run of a plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Run {
    pub index: usize,
    pub key: String,
    /// The axes' values of this run, in the plan's axis order; for a plan of `[[run]]` tables,
    /// this run's value of every field some table sets (null: none).
    pub params: Vec<(String, Value)>,
    /// The whole input: base with the params set.
    pub input: Value,
}

/// Why a plan or a results folder cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("{path}: {msg}")]
    Plan { path: String, msg: String },
    #[error("{0}")]
    Io(String),
}

pub type Result<T> = std::result::Result<T, SweepError>;

fn plan_err(path: &Path, msg: impl std::fmt::Display) -> SweepError {
    SweepError::Plan {
        path: path.display().to_string(),
        msg: msg.to_string(),
    }
}

impl Axis {
    fn values(&self, path: &Path) -> Result<Vec<Value>> {
        match (&self.values, self.range) {
            (Some(v), None) if !v.is_empty() => Ok(v.clone()),
            // Rounded to 12 significant digits, so 0.4..1.6 in 13 steps gives 0.6, not 0.6000000000000001.
            (None, Some((a, b, n))) if n >= 2 && a.is_finite() && b.is_finite() => Ok((0..n)
                .map(|i| {
                    let x = (a * (n - 1 - i) as f64 + b * i as f64) / (n - 1) as f64;
                    json!(format!("{x:.11e}").parse::<f64>().unwrap_or(x))
                })
                .collect()),
            (None, Some((_, _, 1))) => Ok(vec![json!(self.range.unwrap().0)]),
            _ => Err(plan_err(
                path,
                format!(
                    "axis '{}' needs either values = [...] (non-empty) or range = [start, stop, count]",
                    self.name
                ),
            )),
        }
    }
}

impl Plan {
    /// Read a TOML plan.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| plan_err(path, e))?;
        toml::from_str(&text).map_err(|e| plan_err(path, e.to_string().trim().replace('\n', " ")))
    }

    /// A plan of explicit runs of one kind: a field every input has goes into the base with its
    /// most frequent value (the first on a tie), and each run's table lists what differs from
    /// the base (a field only some inputs have stays in theirs). Nulls are left out (TOML has
    /// none; a missing Option field reads back as None), so [`Plan::to_toml`] and [`Plan::read`]
    /// give the same runs and keys.
    pub fn listing(kind: Kind, inputs: &[Value]) -> Plan {
        let maps: Vec<Map<String, Value>> = inputs
            .iter()
            .map(|v| match without_nulls(v) {
                Value::Object(m) => m,
                _ => Map::new(),
            })
            .collect();
        let mut base = Map::new();
        for k in maps.first().map(|m| m.keys()).into_iter().flatten() {
            let values: Option<Vec<&Value>> = maps.iter().map(|m| m.get(k)).collect();
            let Some(values) = values else { continue };
            let count = |v: &Value| values.iter().filter(|w| **w == v).count();
            let mut best = values[0];
            for v in &values {
                if count(v) > count(best) {
                    best = v;
                }
            }
            base.insert(k.clone(), best.clone());
        }
        let listed = maps
            .into_iter()
            .map(|mut m| {
                m.retain(|k, v| base.get(k) != Some(v));
                m
            })
            .collect();
        Plan {
            kind,
            combine: Combine::default(),
            base,
            axes: Vec::new(),
            listed,
        }
    }

    /// The plan as TOML text.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| SweepError::Io(format!("plan as TOML: {e}")))
    }

    /// Every run, in index order; each input is checked against its call's fields (a misspelt
    /// axis, base or run key is an error, not silently ignored).
    pub fn runs(&self, path: &Path) -> Result<Vec<Run>> {
        if !self.listed.is_empty() && !self.axes.is_empty() {
            return Err(plan_err(
                path,
                "give [[axis]] tables or [[run]] tables, not both",
            ));
        }
        let axes: Vec<(String, Vec<Value>)> = self
            .axes
            .iter()
            .map(|a| Ok((a.name.clone(), a.values(path)?)))
            .collect::<Result<_>>()?;
        let combos: Vec<Vec<Value>> = match self.combine {
            Combine::Product => axes.iter().fold(vec![Vec::new()], |acc, (_, vs)| {
                acc.iter()
                    .flat_map(|c| {
                        vs.iter().map(move |v| {
                            let mut c = c.clone();
                            c.push(v.clone());
                            c
                        })
                    })
                    .collect()
            }),
            Combine::Zip => {
                let n = axes.first().map_or(1, |a| a.1.len());
                if let Some((name, vs)) = axes.iter().find(|a| a.1.len() != n) {
                    return Err(plan_err(
                        path,
                        format!(
                            "combine = \"zip\" needs axes of one length: '{name}' has {}, the first {n}",
                            vs.len()
                        ),
                    ));
                }
                (0..n)
                    .map(|i| axes.iter().map(|a| a.1[i].clone()).collect())
                    .collect()
            }
        };
        // Each run's own values (the axes' or its [[run]] table's) and the names the listing
        // shows: the axes, or every field some [[run]] table sets, with each run's value of it
        // (its table's or the base's; null where neither has it).
        let (own, shown): (Vec<Vec<(String, Value)>>, Vec<String>) = if self.listed.is_empty() {
            let own = combos
                .into_iter()
                .map(|values| {
                    axes.iter()
                        .zip(values)
                        .map(|((name, _), v)| (name.clone(), v))
                        .collect()
                })
                .collect();
            (own, axes.iter().map(|a| a.0.clone()).collect())
        } else {
            let mut shown: Vec<String> = Vec::new();
            for k in self.listed.iter().flat_map(|m| m.keys()) {
                if !shown.contains(k) {
                    shown.push(k.clone());
                }
            }
            let own = self
                .listed
                .iter()
                .map(|m| m.iter().map(|(k, v)| (k.clone(), v.clone())).collect())
                .collect();
            (own, shown)
        };
        own.into_iter()
            .enumerate()
            .map(|(index, own)| {
                let mut input = self.base.clone();
                input.extend(own);
                let params = shown
                    .iter()
                    .map(|k| (k.clone(), input.get(k).cloned().unwrap_or(Value::Null)))
                    .collect();
                let input = Value::Object(input);
                check_fields(self.kind, &input)
                    .map_err(|m| plan_err(path, format!("run {index}: {m}")))?;
                Ok(Run {
                    index,
                    key: key(self.kind, &input),
                    params,
                    input,
                })
            })
            .collect()
    }
}

/// A run's key: for `kind = "run"` the spec's own [`RunSpec::key`] (of the parsed spec, so a spec
/// read from TOML has the key it has in memory), else FNV-1a of the kind and the input as given.
/// Call after [`check_fields`].
fn key(kind: Kind, input: &Value) -> String {
    match kind {
        Kind::Run => serde_json::from_value::<RunSpec>(input.clone())
            .map(|s| s.key())
            .unwrap_or_default(),
        _ => {
            let canon =
                serde_json::to_string(&json!({ "kind": kind, "input": input })).unwrap_or_default();
            crate::hash::fnv1a_hex(canon.as_bytes())
        }
    }
}

/// `v` without its null values (in objects, at any depth).
fn without_nulls(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(_, x)| !x.is_null())
                .map(|(k, x)| (k.clone(), without_nulls(x)))
                .collect(),
        ),
        Value::Array(xs) => Value::Array(xs.iter().map(without_nulls).collect()),
        x => x.clone(),
    }
}

/// Every key of `input` must be a field of `known` (its call's input parsed and written back),
/// at any depth of nested tables (e.g. a spec's `vm` or `shell`).
/// The first key of `input` that `known` (the input parsed and written back) lacks; `fields` are
/// the top level's declared names, known even when written back without them (a field skipped at
/// its default, such as `remesh = false`, leaves the round trip).
fn unknown_key(input: &Value, known: &Value, at: &str, fields: &[&str]) -> Option<String> {
    let m = input.as_object()?;
    m.iter().find_map(|(k, v)| {
        let name = if at.is_empty() {
            k.clone()
        } else {
            format!("{at}.{k}")
        };
        match known.get(k) {
            None if fields.contains(&k.as_str()) => None,
            None => Some(name),
            Some(kv) => unknown_key(v, kv, &name, &[]),
        }
    })
}

/// The input's keys must be fields of its call: parse, write back, compare the keys; then its
/// call's range checks, so a plan fails whole at `list`/`run` time, not run by run.
fn check_fields(kind: Kind, input: &Value) -> std::result::Result<(), String> {
    use crate::api::continuum as c;
    type Check<T> = fn(&T) -> std::result::Result<(), String>;
    fn back<T: serde::de::DeserializeOwned + Serialize>(
        v: &Value,
        check: Check<T>,
    ) -> std::result::Result<(Value, &'static [&'static str]), String> {
        let t: T = serde_json::from_value(v.clone()).map_err(|e| {
            // serde_json does not say which key; the one whose removal changes the error does.
            let msg = e.to_string();
            let culprit = v.as_object().and_then(|m| {
                m.keys().find(|k| {
                    let mut w = m.clone();
                    w.remove(*k);
                    serde_json::from_value::<T>(Value::Object(w))
                        .map_or_else(|e2| e2.to_string() != msg, |_| true)
                })
            });
            match culprit {
                Some(k) => format!("{k}: {msg}"),
                None => msg,
            }
        })?;
        check(&t)?;
        let known = serde_json::to_value(t).map_err(|e| e.to_string())?;
        Ok((known, api::field_names::<T>()))
    }
    fn api(e: ApiError) -> String {
        e.to_string()
    }
    let (known, fields) = match kind {
        Kind::Core => back::<c::CoreInput>(input, |i| i.validate().map_err(api)),
        Kind::TipVm | Kind::Tip => back::<c::TipInput>(input, |i| i.validate().map_err(api)),
        Kind::Screened => back::<c::ScreenedInput>(input, |i| i.check().map_err(api)),
        Kind::Critical => back::<c::CriticalInput>(input, |i| i.validate().map_err(api)),
        Kind::Shell => back::<api::shell::ShellInput>(input, |i| i.spec().map(|_| ()).map_err(api)),
        Kind::Run => back::<RunSpec>(input, |s| s.check().map_err(|e| e.to_string())),
    }?;
    match unknown_key(input, &known, "", fields) {
        Some(k) if kind == Kind::Run => Err(format!("'{k}' is not a field of a RunSpec")),
        Some(k) => Err(format!(
            "'{k}' is not an input of {kind:?} (a flag's snake_case name)"
        )),
        None => Ok(()),
    }
}

/// A run's file `KEY.EXT` in the results folder.
fn key_file(dir: &Path, key: &str, ext: &str) -> PathBuf {
    dir.join(format!("{key}.{ext}"))
}

/// Where a run's result goes.
pub fn result_path(dir: &Path, run: &Run) -> PathBuf {
    key_file(dir, &run.key, "json")
}

fn error_path(dir: &Path, run: &Run) -> PathBuf {
    key_file(dir, &run.key, "err")
}

fn checkpoint_path(dir: &Path, run: &Run) -> PathBuf {
    key_file(dir, &run.key, "ckpt.json")
}

/// What happened to a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Done,
    Failed,
    Missing,
}

pub fn status(dir: &Path, run: &Run) -> Status {
    status_of(dir, &run.key)
}

/// What happened to the run of this key (its files exist or not; nothing is read).
pub fn status_of(dir: &Path, key: &str) -> Status {
    if key_file(dir, key, "json").exists() {
        Status::Done
    } else if key_file(dir, key, "err").exists() {
        Status::Failed
    } else {
        Status::Missing
    }
}

/// The checkpoint options of a BVM run of a sweep: save to `path` every 30 s, resume if it is there.
fn checkpointed(path: &Path) -> RunOptions {
    RunOptions {
        checkpoint: Some(CheckpointOptions {
            resume: path.exists(),
            ..CheckpointOptions::new(path)
        }),
    }
}

/// A `kind = "run"` result's scalar outputs, the merge's columns (no timings, no per-cell rows):
/// the shell, its size and level, the BVM's energy, last projected-gradient norm, iterations
/// (all levels), volume error and shape, the VM start's, collapse counts, and per neighbour class
/// and model the count, mean opening angle and interface areas.
fn run_outputs(r: &RunResult) -> Value {
    let last = r.levels.last();
    let classes = |side: &crate::pipeline::Side| -> Map<String, Value> {
        side.classes()
            .into_iter()
            .map(|c| {
                (
                    format!("n{}", c.neighbours),
                    json!({
                        "count": c.count, "half_angle_deg_mean": c.half_angle_deg_mean,
                        "apical_area_mean": c.apical_area_mean, "basal_area_mean": c.basal_area_mean,
                    }),
                )
            })
            .collect()
    };
    json!({
        "label": r.spec.label(), "n_cells": r.n_cells, "level": r.spec.level,
        "message": r.message, "t1_flips": r.t1_flips,
        "energy": r.bvm.energy, "grad_norm": last.map(|l| l.grad_norm),
        "iterations": r.levels.iter().map(|l| l.iterations).sum::<usize>(),
        "max_volume_error": last.map(|l| l.max_volume_error),
        "asphericity": r.bvm.asphericity, "mean_radius": r.bvm.mean_radius,
        // null for a run started at a file's cell complex (no VM start).
        "vm": r.vm.as_ref().map(|vm| json!({ "energy": vm.energy, "converged": vm.converged,
                "message": vm.message, "asphericity": vm.asphericity,
                "mean_radius": vm.mean_radius })),
        "collapses": r.collapses,
        "classes": { "bvm": classes(&r.bvm), "vm": r.vm.as_ref().map(classes) },
    })
}

/// Run one run unless its result exists; returns whether it ran. A failed run leaves `KEY.err`
/// with the one-line message (an input error there is the plan's); a BVM run (a BVM shell run or
/// a `kind = "run"` spec) saves its checkpoint as `KEY.ckpt.json` and resumes from it (bit for bit,
/// [`crate::pipeline::checkpoint`]).
/// A `kind = "run"` record keeps the whole [`RunResult`] under `"run"`.
pub fn run_one(kind: Kind, run: &Run, dir: &Path) -> Result<bool> {
    if result_path(dir, run).exists() {
        return Ok(false);
    }
    use crate::api::continuum as c;
    fn inp<T: serde::de::DeserializeOwned>(v: &Value) -> std::result::Result<T, ApiError> {
        serde_json::from_value(v.clone()).map_err(|e| ApiError::Input(e.to_string()))
    }
    let ckpt = checkpoint_path(dir, run);
    let mut whole: Option<RunResult> = None;
    let report = match kind {
        Kind::Core => inp(&run.input).and_then(|i| c::core(&i)),
        Kind::TipVm => inp(&run.input).and_then(|i| c::tip_vm(&i)),
        Kind::Tip => inp(&run.input).and_then(|i| c::tip(&i)),
        Kind::Screened => inp(&run.input).and_then(|i| c::screened(&i)),
        Kind::Critical => {
            inp(&run.input).and_then(|i| c::critical(&i, &mut || {}).map(|c| c.report))
        }
        Kind::Shell => inp::<api::shell::ShellInput>(&run.input).and_then(|i| {
            let opts = if i.model == api::shell::Model::Bvm {
                checkpointed(&ckpt)
            } else {
                RunOptions::default()
            };
            api::shell::relax(&i, &opts, &mut |_| {}).map(|r| r.0)
        }),
        Kind::Run => inp::<RunSpec>(&run.input).and_then(|spec| {
            let done = crate::pipeline::run_observed(&spec, &checkpointed(&ckpt), &mut |_| {})
                .map_err(api::shell::pipeline_error)?;
            let r = done.result;
            let report = api::Report {
                input: json!(spec),
                result: run_outputs(&r),
                not_converged: (!r.converged)
                    .then(|| format!("not every level converged: {}", r.message)),
            };
            whole = Some(r);
            Ok(report)
        }),
    };
    let io = |e: crate::geom::WriteError| SweepError::Io(e.to_string());
    match report {
        Ok(r) => {
            let mut record = json!({
                "index": run.index, "key": run.key, "params": Value::Object(run.params.iter().cloned().collect()),
                "converged": r.not_converged.is_none(), "termination": r.not_converged.clone().unwrap_or_else(|| "converged".into()),
                "report": r.envelope(),
            });
            if let Some(w) = whole {
                record["run"] =
                    serde_json::to_value(w).map_err(|e| SweepError::Io(e.to_string()))?;
            }
            let text =
                serde_json::to_string_pretty(&record).map_err(|e| SweepError::Io(e.to_string()))?;
            write_atomic(result_path(dir, run), text).map_err(io)?;
            let _ = std::fs::remove_file(error_path(dir, run));
            let _ = std::fs::remove_file(&ckpt);
        }
        Err(e) => {
            let what = match e {
                ApiError::Input(_) => "bad input",
                _ => "failed",
            };
            write_atomic(error_path(dir, run), format!("{what}: {e}\n")).map_err(io)?;
        }
    }
    Ok(true)
}

/// What a results folder holds for one [`RunSpec`] of a `kind = "run"` plan (found by its key).
#[derive(Debug, Clone)]
pub enum Stored {
    Done(Box<RunResult>),
    /// The run failed: its `.err` message.
    Failed(String),
    Missing,
}

/// The result of `spec` in `dir`, as a `kind = "run"` plan's run left it. An unreadable record,
/// or one whose spec is not `spec` (a key collision), is an error naming the file.
pub fn stored(dir: &Path, spec: &RunSpec) -> Result<Stored> {
    let key = spec.key();
    let path = key_file(dir, &key, "json");
    let bad = |m: String| SweepError::Io(format!("{}: {m}", path.display()));
    match std::fs::read_to_string(&path) {
        Ok(text) => {
            #[derive(Deserialize)]
            struct Record {
                run: RunResult,
            }
            let rec: Record = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
            if rec.run.spec != *spec {
                return Err(bad("its run is of another spec".into()));
            }
            Ok(Stored::Done(Box::new(rec.run)))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            match std::fs::read_to_string(key_file(dir, &key, "err")) {
                Ok(msg) => Ok(Stored::Failed(msg.trim().to_string())),
                Err(_) => Ok(Stored::Missing),
            }
        }
        Err(e) => Err(bad(e.to_string())),
    }
}

/// Which runs a share takes: all, one index, or shard i of n (indices ≡ i mod n).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Share {
    All,
    Index(usize),
    Shard { i: usize, n: usize },
}

impl Share {
    pub fn takes(&self, index: usize) -> bool {
        match *self {
            Share::All => true,
            Share::Index(k) => k == index,
            Share::Shard { i, n } => index % n == i,
        }
    }
}

/// Run a share of the plan with `jobs` worker threads (each run is deterministic, so the pool's
/// order does not change any result). `on_done(run, ran)` is called after each run.
pub fn run_share(
    kind: Kind,
    runs: &[Run],
    share: Share,
    jobs: usize,
    dir: &Path,
    on_done: &(dyn Fn(&Run, bool) + Sync),
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| SweepError::Io(format!("{}: {e}", dir.display())))?;
    let mine: Vec<&Run> = runs.iter().filter(|r| share.takes(r.index)).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let first_error = std::sync::Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1).min(mine.len().max(1)) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some(run) = mine.get(k) else { break };
                    match run_one(kind, run, dir) {
                        Ok(ran) => on_done(run, ran),
                        Err(e) => {
                            first_error.lock().unwrap().get_or_insert(e);
                            break;
                        }
                    }
                }
            });
        }
    });
    match first_error.into_inner().unwrap() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// A report's scalar fields as dotted columns; timings (keys ending in "seconds") are left out,
/// since they are the only numbers that depend on the machine.
fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, String)>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                if k.ends_with("seconds") {
                    continue;
                }
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        Value::Array(xs) => {
            for (i, x) in xs.iter().enumerate() {
                flatten(&format!("{prefix}[{i}]"), x, out);
            }
        }
        Value::Bool(b) => out.push((prefix.to_string(), if *b { "1" } else { "0" }.into())),
        Value::Null => out.push((prefix.to_string(), String::new())),
        Value::String(s) => out.push((prefix.to_string(), s.clone())),
        Value::Number(n) => out.push((prefix.to_string(), n.to_string())),
    }
}

/// One tidy table: a row per run in index order (index, key, the axes, status, converged,
/// termination, then the result's scalar fields, dotted), as CSV text.
pub fn merge(runs: &[Run], dir: &Path) -> Result<String> {
    let mut rows: Vec<Vec<(String, String)>> = Vec::new();
    let mut columns: Vec<String> = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for run in runs {
        let mut row: Vec<(String, String)> = vec![
            ("index".into(), run.index.to_string()),
            ("key".into(), run.key.clone()),
        ];
        for (k, v) in &run.params {
            match v {
                // A table (a spec's `shell`, `vm`): one dotted column per field.
                Value::Object(_) => flatten(k, v, &mut row),
                Value::Array(_) => row.push((k.clone(), v.to_string())),
                _ => {
                    let mut cell = Vec::new();
                    flatten("", v, &mut cell);
                    row.push((
                        k.clone(),
                        cell.first().map(|c| c.1.clone()).unwrap_or_default(),
                    ));
                }
            }
        }
        match status(dir, run) {
            Status::Done => {
                let text = std::fs::read_to_string(result_path(dir, run))
                    .map_err(|e| SweepError::Io(e.to_string()))?;
                let rec: Value =
                    serde_json::from_str(&text).map_err(|e| SweepError::Io(e.to_string()))?;
                row.push(("status".into(), "done".into()));
                row.push((
                    "converged".into(),
                    if rec["converged"] == true { "1" } else { "0" }.into(),
                ));
                row.push((
                    "termination".into(),
                    rec["termination"].as_str().unwrap_or("").into(),
                ));
                flatten("", &rec["report"]["result"], &mut row);
            }
            s => {
                let msg = std::fs::read_to_string(error_path(dir, run)).unwrap_or_default();
                row.push((
                    "status".into(),
                    if s == Status::Failed {
                        "failed"
                    } else {
                        "missing"
                    }
                    .into(),
                ));
                row.push(("converged".into(), String::new()));
                row.push(("termination".into(), msg.trim().to_string()));
            }
        }
        for (k, _) in &row {
            if seen.insert(k.clone()) {
                columns.push(k.clone());
            }
        }
        rows.push(row);
    }
    let mut w = String::new();
    let esc = |s: &str| {
        if s.contains([',', '"', '\n']) {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s.to_string()
        }
    };
    w.push_str(&columns.iter().map(|c| esc(c)).collect::<Vec<_>>().join(","));
    w.push('\n');
    for row in rows {
        let map: std::collections::HashMap<&str, &str> =
            row.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        let line: Vec<String> = columns
            .iter()
            .map(|c| esc(map.get(c.as_str()).copied().unwrap_or("")))
            .collect();
        w.push_str(&line.join(","));
        w.push('\n');
    }
    Ok(w)
}

/// An sbatch script running the plan as a job array, one run per task.
pub struct SlurmOptions {
    pub exe: PathBuf,
    pub plan: PathBuf,
    pub results: PathBuf,
    pub time: String,
    pub mem: String,
    pub partition: Option<String>,
    pub max_parallel: Option<usize>,
}

pub fn slurm_script(n_runs: usize, o: &SlurmOptions) -> String {
    let throttle = o.max_parallel.map_or(String::new(), |k| format!("%{k}"));
    let partition = o
        .partition
        .as_ref()
        .map_or(String::new(), |p| format!("#SBATCH --partition={p}\n"));
    format!(
        "#!/bin/bash\n\
         # bubbly sweep: one run of {plan} per array task; results in {res}.\n\
         #SBATCH --job-name=bubbly-sweep\n\
         #SBATCH --array=0-{last}{throttle}\n\
         #SBATCH --time={time}\n\
         #SBATCH --mem={mem}\n\
         #SBATCH --cpus-per-task=1\n\
         {partition}\
         #SBATCH --output={res}/logs/%A_%a.out\n\
         exec {exe} sweep run {plan} --results {res} --index \"$SLURM_ARRAY_TASK_ID\"\n",
        plan = o.plan.display(),
        res = o.results.display(),
        last = n_runs.saturating_sub(1),
        time = o.time,
        mem = o.mem,
        exe = o.exe.display(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::{Method, ShellSpec};

    /// Specs as the figures make them: options set and unset, awkward floats, several shells.
    fn specs() -> Vec<RunSpec> {
        let mut a = RunSpec::new(ShellSpec::Random { n: 62, seed: 1 }, 0.9, 0);
        a.method = Method::Auto;
        a.tol = 1e-4;
        a.max_seconds = Some(5.0);
        a.collapses = true;
        let mut b = a.clone();
        b.gamma_a = 0.9 + 0.1 / 2.0;
        b.gamma_b = 0.9 - 0.1 / 2.0;
        b.defect_gamma_b = Some(0.957);
        let mut c = a.clone();
        c.shell = ShellSpec::CasparKlug { t1: 2, t2: 0 };
        c.kappa = 0.1 + 0.2;
        c.lumen_ratio = Some(1.5);
        c.max_seconds = None;
        c.method = Method::Newton;
        c.level = 1;
        let mut d = a.clone();
        d.line_tension = 1e-300;
        d.cell_tensions = vec![(3, 0.5, 0.7)];
        vec![a, b, c, d]
    }

    #[test]
    fn a_run_plan_round_trips_through_toml_with_the_same_keys() {
        let specs = specs();
        let inputs: Vec<Value> = specs.iter().map(|s| json!(s)).collect();
        let plan = Plan::listing(Kind::Run, &inputs);
        let text = plan.to_toml().unwrap();
        assert!(!text.contains("null"), "{text}");
        let back: Plan = toml::from_str(&text).unwrap();
        let runs = back.runs(Path::new("plan.toml")).unwrap();
        assert_eq!(runs.len(), specs.len());
        for (r, s) in runs.iter().zip(&specs) {
            assert_eq!(r.key, s.key(), "{text}");
            assert_eq!(
                serde_json::from_value::<RunSpec>(r.input.clone()).unwrap(),
                *s
            );
        }
        // The most frequent values are the base; each run lists what differs from it.
        assert_eq!(back.base["shell"], json!({"Random": {"n": 62, "seed": 1}}));
        // A field some specs leave None (out of the TOML) is in the tables of the others only.
        assert!(!back.base.contains_key("lumen_ratio") && !back.base.contains_key("max_seconds"));
        assert_eq!(back.listed[0].keys().collect::<Vec<_>>(), ["max_seconds"]);
        assert!(
            back.listed[2].contains_key("shell") && !back.listed[2].contains_key("max_seconds")
        );
    }

    #[test]
    fn fields_at_their_defaults_are_known_though_not_written_back() {
        // `remesh` and `flat` are skipped when default, so the round trip drops them.
        let mut m = json!(specs()[0]).as_object().unwrap().clone();
        m.insert("remesh".into(), json!(false));
        m.insert("flat".into(), json!("none"));
        let plan = Plan::listing(Kind::Run, &[Value::Object(m.clone())]);
        assert!(plan.runs(Path::new("p.toml")).is_ok());
        m.insert("remesh_".into(), json!(false));
        let plan = Plan::listing(Kind::Run, &[Value::Object(m)]);
        let err = plan.runs(Path::new("p.toml")).unwrap_err().to_string();
        assert!(err.contains("'remesh_'"), "{err}");
    }

    #[test]
    fn misspelt_fields_of_a_run_plan_are_errors_naming_them() {
        let s = json!(specs()[0]);
        for (bad, name) in [
            (("gama_a", json!(0.9)), "gama_a"),
            (
                (
                    "vm",
                    json!({"tol": 1e-8, "max_iter": 1, "t1_rounds": 0, "t1_length": 0.05, "tl": 1}),
                ),
                "vm.tl",
            ),
        ] {
            let mut m = s.as_object().unwrap().clone();
            m.insert(bad.0.into(), bad.1);
            let plan = Plan::listing(Kind::Run, &[Value::Object(m)]);
            let err = plan.runs(Path::new("p.toml")).unwrap_err().to_string();
            assert!(
                err.contains("p.toml") && err.contains(&format!("'{name}'")),
                "{err}"
            );
        }
    }
}
