//! The figures' on-disk cache of runs: one JSON file per [`RunSpec`] under a directory, named by
//! its label and key, written atomically; a file is reused only for exactly its spec.

use super::error::{PipelineError, Result};
use super::result::RunResult;
use super::run::run;
use super::spec::RunSpec;
use std::path::{Path, PathBuf};

/// Bump when the runner or the measurements change, so old cache files are not reused.
/// 4: the one pipeline (typed spec, regularised levels ≥ 2, 100 T1 rounds, defect-tension rule).
/// 5: a level's topology rounds share its iteration limit; every level's cells measured.
/// 6: averaged rounds damp themselves once they stop contracting (`stagnant_rounds`).
pub const PRODUCTS_VERSION: u32 = 6;

impl RunSpec {
    /// Stable 64-bit key: FNV-1a of the spec's JSON and [`PRODUCTS_VERSION`].
    pub fn key(&self) -> String {
        let text = format!(
            "v{PRODUCTS_VERSION}:{}",
            serde_json::to_string(self).unwrap_or_default()
        );
        crate::hash::fnv1a_hex(text.as_bytes())
    }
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
    std::fs::create_dir_all(dir).map_err(|source| PipelineError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    let path = cache_path(&res.spec, dir);
    let text = serde_json::to_string(res).map_err(PipelineError::Serialise)?;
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
