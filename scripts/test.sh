#!/usr/bin/env bash
# The test command of the README: the Rust tests, then the Python package built into a fresh
# virtual environment and its pytest suite run against the CLI just built, then (when a SLURM
# cluster answers, e.g. scripts/slurm-local.sh start) a sweep through sbatch.
#
# A check that cannot run here (Surface Evolver missing, no cluster) leaves a marker in
# $BUBBLY_SKIP_DIR; the count and the list are printed at the end, pass or fail. Where
# BUBBLY_REQUIRE_EVOLVER=1 (.ci/run) a missing evolver-nox-d fails the Evolver checks instead.
set -euo pipefail
cd "$(dirname "$0")/.."
export BUBBLY_SKIP_DIR="$PWD/target/test-skips"
rm -rf "$BUBBLY_SKIP_DIR"
mkdir -p "$BUBBLY_SKIP_DIR"
skipped() {
  local files=("$BUBBLY_SKIP_DIR"/*.skip)
  [ -e "${files[0]}" ] || files=()
  echo "${#files[@]} checks skipped${files:+:}"
  [ ${#files[@]} -eq 0 ] || sed 's/^/  /' "${files[@]}"
}
trap skipped EXIT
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
  echo "slurm-check: no SLURM cluster answers" >"$BUBBLY_SKIP_DIR/slurm-check.skip"
fi
