#!/usr/bin/env bash
# The test command of the README: the Rust tests, then the Python package built into a fresh
# virtual environment and its pytest suite run against the CLI just built, then (when a SLURM
# cluster answers, e.g. scripts/slurm-local.sh start) a sweep through sbatch.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release
venv=target/py-venv
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/pip" install -q --upgrade pip
"$venv/bin/pip" install -q "./python[test]"
set +e
BUBBLY_BIN="$PWD/target/release/bubbly" "$venv/bin/python" -m pytest -q python/tests
code=$?
set -e
# pytest: 0 all passed; 5 no tests collected (a broken suite, not a pass); anything else failed.
if [ "$code" -ne 0 ]; then
  echo "python tests failed (pytest exit code $code)" >&2
  exit 1
fi
if command -v sbatch >/dev/null 2>&1 && sinfo -h >/dev/null 2>&1; then
  scripts/slurm-check.sh
else
  echo "SKIPPED: the SLURM sweep check (no cluster answers; scripts/slurm-local.sh start makes one)"
fi
