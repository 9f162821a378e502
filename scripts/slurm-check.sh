#!/usr/bin/env bash
# A 4-run plan through a real SLURM (sbatch --wait on the cluster SLURM_CONF points at, e.g. from
# scripts/slurm-local.sh) and locally: the merged CSVs must be identical.
set -euo pipefail
cd "$(dirname "$0")/.."
bin="$PWD/target/release/bubbly"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/plan.toml" <<'PLAN'
kind = "shell"
[base]
model = "vm"
[[axis]]
name = "ck"
values = [[2, 0], [3, 0]]
[[axis]]
name = "gamma"
values = [0.6, 1.1]
PLAN
"$bin" sweep slurm "$work/plan.toml" --results "$work/slurm" --max-parallel 2 --time 00:10:00 --mem 500M --submit --wait
"$bin" sweep run "$work/plan.toml" --results "$work/local" 2>/dev/null
"$bin" sweep merge "$work/plan.toml" --results "$work/slurm" --out "$work/slurm.csv"
"$bin" sweep merge "$work/plan.toml" --results "$work/local" --out "$work/local.csv"
if ! cmp -s "$work/slurm.csv" "$work/local.csv"; then
  echo "slurm-check: the SLURM merge differs from the local one" >&2
  diff "$work/slurm.csv" "$work/local.csv" >&2 || true
  exit 1
fi
echo "slurm-check: 4 runs through sbatch, merged CSV identical to the local run's"
