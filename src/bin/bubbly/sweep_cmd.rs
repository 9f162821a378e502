//! `bubbly sweep`: list, run (all, one index, a shard; a local pool with --jobs; SLURM's array
//! variables when no share is given), status, merge and a SLURM script of a plan
//! (`bubbly::sweep`).

use crate::report::{Done, Failure, Outcome, check_output, input, other, write_file};
use bubbly::sweep::{self, Plan, Run, Share, SlurmOptions, Status};
use clap::{Args, Subcommand};
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum SweepCommand {
    /// Print the plan's runs: index, key, the axes' values.
    List(PlanArg),
    /// Run a share of the plan (default: SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT if set, else
    /// all); finished runs are skipped, a killed BVM run resumes from its checkpoint.
    Run(RunArgs),
    /// Count done, failed and missing runs (exit 3 unless all are done).
    Status(ResultsArgs),
    /// One CSV, a row per run in index order (parameters, status, converged, termination, outputs).
    Merge(MergeArgs),
    /// Write an sbatch script running the plan as a job array (one run per task).
    Slurm(SlurmArgs),
}

#[derive(Args)]
pub struct PlanArg {
    /// The plan file (TOML: kind, combine, [base], [[axis]] or [[run]]; README, "Sweeps").
    plan: PathBuf,
}

#[derive(Args)]
pub struct ResultsArgs {
    plan: PathBuf,
    /// The results folder (one KEY.json per finished run).
    #[arg(long)]
    results: PathBuf,
}

#[derive(Args)]
pub struct RunArgs {
    #[command(flatten)]
    r: ResultsArgs,
    /// Run only this index.
    #[arg(long, conflicts_with = "shard")]
    index: Option<usize>,
    /// Run shard I of N (the runs whose index is I mod N), e.g. 0/3.
    #[arg(long)]
    shard: Option<String>,
    /// Runs at once on this machine.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
}

#[derive(Args)]
pub struct MergeArgs {
    #[command(flatten)]
    r: ResultsArgs,
    /// The merged CSV (its folder must exist).
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args)]
pub struct SlurmArgs {
    #[command(flatten)]
    r: ResultsArgs,
    /// Where to write the sbatch script [default: RESULTS/sweep.sbatch].
    #[arg(long)]
    script: Option<PathBuf>,
    /// Time limit per task (sbatch --time).
    #[arg(long, default_value = "01:00:00")]
    time: String,
    /// Memory per task (sbatch --mem).
    #[arg(long, default_value = "2G")]
    mem: String,
    #[arg(long)]
    partition: Option<String>,
    /// At most this many tasks at once (the array's %K).
    #[arg(long)]
    max_parallel: Option<usize>,
    /// Submit it with sbatch (and with --wait, wait for the whole array).
    #[arg(long)]
    submit: bool,
    #[arg(long, requires = "submit")]
    wait: bool,
}

fn load(plan: &std::path::Path) -> Result<(Plan, Vec<Run>), Failure> {
    let p = Plan::read(plan).map_err(input)?;
    let runs = p.runs(plan).map_err(input)?;
    Ok((p, runs))
}

fn shard(s: &str) -> Result<Share, Failure> {
    let bad = || input(format!("--shard expects I/N with 0 <= I < N, got '{s}'"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok(Share::Shard { i, n })
}

/// SLURM's array task, if the run is one.
fn slurm_share() -> Result<Option<Share>, Failure> {
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<usize>().ok());
    match (var("SLURM_ARRAY_TASK_ID"), var("SLURM_ARRAY_TASK_COUNT")) {
        (Some(i), Some(n)) if i < n => Ok(Some(Share::Shard { i, n })),
        (Some(i), _) => Ok(Some(Share::Index(i))),
        _ => Ok(None),
    }
}

pub fn sweep(cmd: &SweepCommand) -> Outcome {
    match cmd {
        SweepCommand::List(a) => {
            let (_, runs) = load(&a.plan)?;
            for r in &runs {
                let params: Vec<String> = r
                    .params
                    .iter()
                    .filter(|(_, v)| !v.is_null())
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect();
                println!("{:5}  {}  {}", r.index, r.key, params.join(" "));
            }
            Ok(Done::Ok)
        }
        SweepCommand::Run(a) => {
            let (plan, runs) = load(&a.r.plan)?;
            let share = match (&a.index, &a.shard) {
                (Some(i), _) if *i >= runs.len() => {
                    return Err(input(format!(
                        "--index {i}: the plan has runs 0..{}",
                        runs.len() - 1
                    )));
                }
                (Some(i), _) => Share::Index(*i),
                (None, Some(s)) => shard(s)?,
                (None, None) => slurm_share()?.unwrap_or(Share::All),
            };
            if a.jobs == 0 || a.jobs > 256 {
                return Err(input(format!("--jobs must be in [1, 256], got {}", a.jobs)));
            }
            sweep::run_share(
                plan.kind,
                &runs,
                share,
                a.jobs,
                &a.r.results,
                &|run, ran| {
                    let s = sweep::status(&a.r.results, run);
                    let what = match (ran, s) {
                        (false, _) => "skipped (done)",
                        (true, Status::Done) => "done",
                        _ => "failed",
                    };
                    eprintln!("sweep: run {} ({}): {what}", run.index, run.key);
                },
            )
            .map_err(other)?;
            let mine: Vec<&Run> = runs.iter().filter(|r| share.takes(r.index)).collect();
            let failed = mine
                .iter()
                .filter(|r| sweep::status(&a.r.results, r) != Status::Done)
                .count();
            if failed > 0 {
                return Err(other(format!(
                    "{failed} of {} runs failed (see their .err files)",
                    mine.len()
                )));
            }
            Ok(Done::Ok)
        }
        SweepCommand::Status(a) => {
            let (_, runs) = load(&a.plan)?;
            let count = |s: Status| {
                runs.iter()
                    .filter(|r| sweep::status(&a.results, r) == s)
                    .count()
            };
            let (d, f, m) = (
                count(Status::Done),
                count(Status::Failed),
                count(Status::Missing),
            );
            println!("runs {}  done {d}  failed {f}  missing {m}", runs.len());
            Ok(if d == runs.len() {
                Done::Ok
            } else {
                Done::NotConverged(format!("{f} failed, {m} missing"))
            })
        }
        SweepCommand::Merge(a) => {
            check_output("out", &a.out)?;
            let (_, runs) = load(&a.r.plan)?;
            let dir = &a.r.results;
            if !dir.is_dir() {
                return Err(input(format!(
                    "--results {}: no such folder",
                    dir.display()
                )));
            }
            if !runs.iter().any(|r| sweep::status(dir, r) == Status::Done) {
                return Err(input(format!(
                    "--results {}: none of the plan's {} runs has a result there (a misspelt folder, or run `bubbly sweep run` first)",
                    dir.display(),
                    runs.len()
                )));
            }
            let csv = sweep::merge(&runs, &a.r.results).map_err(other)?;
            write_file(&a.out, csv.as_bytes())?;
            println!("{} rows -> {}", runs.len(), a.out.display());
            Ok(Done::Ok)
        }
        SweepCommand::Slurm(a) => {
            let (_, runs) = load(&a.r.plan)?;
            std::fs::create_dir_all(a.r.results.join("logs"))
                .map_err(|e| input(format!("--results {}: {e}", a.r.results.display())))?;
            let abs = |p: &PathBuf| std::path::absolute(p).unwrap_or_else(|_| p.clone());
            let opts = SlurmOptions {
                exe: std::env::current_exe().map_err(other)?,
                plan: abs(&a.r.plan),
                results: abs(&a.r.results),
                time: a.time.clone(),
                mem: a.mem.clone(),
                partition: a.partition.clone(),
                max_parallel: a.max_parallel,
            };
            let script = a
                .script
                .clone()
                .unwrap_or_else(|| a.r.results.join("sweep.sbatch"));
            check_output("script", &script)?;
            write_file(&script, sweep::slurm_script(runs.len(), &opts).as_bytes())?;
            println!("{} tasks -> {}", runs.len(), script.display());
            if a.submit {
                let mut cmd = std::process::Command::new("sbatch");
                cmd.arg("--parsable");
                if a.wait {
                    cmd.arg("--wait");
                }
                let out = cmd
                    .arg(&script)
                    .output()
                    .map_err(|e| other(format!("sbatch: {e}")))?;
                if !out.status.success() {
                    return Err(other(format!(
                        "sbatch: {}",
                        String::from_utf8_lossy(&out.stderr).trim()
                    )));
                }
                println!(
                    "submitted job {}",
                    String::from_utf8_lossy(&out.stdout).trim()
                );
            }
            Ok(Done::Ok)
        }
    }
}
