//! Parameter sweeps: a plan (TOML) names one kind of call (a continuum call or a shell run), its
//! base input (the CLI's flags, as [`crate::api`] takes them) and axes combined as a product or
//! zipped. Each run has an index (its place in the plan) and a key (a hash of its input), runs
//! one at a time through [`crate::api`], and leaves one JSON file `KEY.json` in the results folder
//! (atomically; `KEY.err` if it failed), so finished runs are skipped, shards and local pools
//! share one folder, and a BVM run killed in the middle resumes from `KEY.ckpt.json`. [`merge`]
//! writes one tidy table in index order: the same plan gives the same table whatever the sharding
//! or the order (machine-dependent timings are left out).

use crate::api::{self, ApiError};
use crate::geom::write_atomic;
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

/// A sweep plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    pub kind: Kind,
    #[serde(default)]
    pub combine: Combine,
    /// The input every run starts from.
    #[serde(default)]
    pub base: Map<String, Value>,
    #[serde(default, rename = "axis")]
    pub axes: Vec<Axis>,
}

/// One run of a plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Run {
    pub index: usize,
    pub key: String,
    /// The axes' values of this run, in the plan's axis order.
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

/// FNV-1a, 64 bits: a stable key of a run's input (not a security hash).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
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

    /// Every run, in index order; each input is checked against its call's fields (a misspelt
    /// axis or base key is an error, not silently ignored).
    pub fn runs(&self, path: &Path) -> Result<Vec<Run>> {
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
        combos
            .into_iter()
            .enumerate()
            .map(|(index, values)| {
                let mut input = self.base.clone();
                let params: Vec<(String, Value)> = axes
                    .iter()
                    .zip(values)
                    .map(|((name, _), v)| (name.clone(), v))
                    .collect();
                for (k, v) in &params {
                    input.insert(k.clone(), v.clone());
                }
                let input = Value::Object(input);
                check_fields(self.kind, &input)
                    .map_err(|m| plan_err(path, format!("run {index}: {m}")))?;
                let canon = serde_json::to_string(&json!({ "kind": self.kind, "input": input }))
                    .unwrap_or_default();
                Ok(Run {
                    index,
                    key: format!("{:016x}", fnv1a(canon.as_bytes())),
                    params,
                    input,
                })
            })
            .collect()
    }
}

/// The input's keys must be fields of its call: parse, write back, compare the keys.
fn check_fields(kind: Kind, input: &Value) -> std::result::Result<(), String> {
    use crate::api::continuum as c;
    fn back<T: serde::de::DeserializeOwned + Serialize>(
        v: &Value,
    ) -> std::result::Result<Value, String> {
        let t: T = serde_json::from_value(v.clone()).map_err(|e| e.to_string())?;
        serde_json::to_value(t).map_err(|e| e.to_string())
    }
    let known = match kind {
        Kind::Core => back::<c::CoreInput>(input),
        Kind::TipVm | Kind::Tip => back::<c::TipInput>(input),
        Kind::Screened => back::<c::ScreenedInput>(input),
        Kind::Critical => back::<c::CriticalInput>(input),
        Kind::Shell => back::<api::shell::ShellInput>(input),
    }?;
    for k in input.as_object().into_iter().flat_map(|m| m.keys()) {
        if known.get(k).is_none() {
            return Err(format!(
                "'{k}' is not an input of {kind:?} (a flag's snake_case name)"
            ));
        }
    }
    Ok(())
}

/// Where a run's files go.
pub fn result_path(dir: &Path, run: &Run) -> PathBuf {
    dir.join(format!("{}.json", run.key))
}

fn error_path(dir: &Path, run: &Run) -> PathBuf {
    dir.join(format!("{}.err", run.key))
}

fn checkpoint_path(dir: &Path, run: &Run) -> PathBuf {
    dir.join(format!("{}.ckpt.json", run.key))
}

/// What happened to a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Done,
    Failed,
    Missing,
}

pub fn status(dir: &Path, run: &Run) -> Status {
    if result_path(dir, run).exists() {
        Status::Done
    } else if error_path(dir, run).exists() {
        Status::Failed
    } else {
        Status::Missing
    }
}

/// Run one run unless its result exists; returns whether it ran. A failed run leaves `KEY.err`
/// with the one-line message (an input error there is the plan's); a BVM shell run saves its
/// checkpoint as `KEY.ckpt.json` and resumes from it.
pub fn run_one(kind: Kind, run: &Run, dir: &Path) -> Result<bool> {
    if result_path(dir, run).exists() {
        return Ok(false);
    }
    use crate::api::continuum as c;
    fn inp<T: serde::de::DeserializeOwned>(v: &Value) -> std::result::Result<T, ApiError> {
        serde_json::from_value(v.clone()).map_err(|e| ApiError::Input(e.to_string()))
    }
    let ckpt = checkpoint_path(dir, run);
    let report = match kind {
        Kind::Core => inp(&run.input).and_then(|i| c::core(&i)),
        Kind::TipVm => inp(&run.input).and_then(|i| c::tip_vm(&i)),
        Kind::Tip => inp(&run.input).and_then(|i| c::tip(&i)),
        Kind::Screened => inp(&run.input).and_then(|i| c::screened(&i)),
        Kind::Critical => {
            inp(&run.input).and_then(|i| c::critical(&i, &mut || {}).map(|c| c.report))
        }
        Kind::Shell => inp::<api::shell::ShellInput>(&run.input).and_then(|i| {
            let opts = crate::pipeline::RunOptions {
                checkpoint: (i.model == api::shell::Model::Bvm).then(|| {
                    crate::pipeline::CheckpointOptions {
                        resume: ckpt.exists(),
                        path: ckpt.clone(),
                        every_seconds: 30.0,
                        halt_after: None,
                    }
                }),
            };
            api::shell::relax(&i, &opts, &mut |_| {}).map(|r| r.0)
        }),
    };
    let io = |e: crate::geom::WriteError| SweepError::Io(e.to_string());
    match report {
        Ok(r) => {
            let record = json!({
                "index": run.index, "key": run.key, "params": Value::Object(run.params.iter().cloned().collect()),
                "converged": r.not_converged.is_none(), "termination": r.not_converged.clone().unwrap_or_else(|| "converged".into()),
                "report": r.envelope(),
            });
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
            let mut cell = Vec::new();
            flatten("", v, &mut cell);
            let text = match v {
                Value::Array(_) | Value::Object(_) => v.to_string(),
                _ => cell.first().map(|c| c.1.clone()).unwrap_or_default(),
            };
            row.push((k.clone(), text));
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
