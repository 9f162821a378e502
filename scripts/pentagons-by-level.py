#!/usr/bin/env python3
"""Mean opening half-angle δ/2 per cell class of `bubbly shell --model bvm --json` results, at
every level, the classes taken at level 0 (the cells that are pentagons after level 0's
contractions) and, for the last level, by that level's own classes; the VM's per-class means
beside them. Usage: scripts/pentagons-by-level.py RUN.json [RUN.json ...]"""
import json
import statistics
import sys

for path in sys.argv[1:]:
    r = json.load(open(path))["result"]
    levels = r["level_cells"]
    vm = dict((n, a) for n, a in r["vm_half_angle_deg"])
    print(f"{path}: converged {r['converged']}, E {r['energy']:.10f}, |p| {r['grad_norm']:.1e}")
    for n in (5, 6, 7):
        cells = [i for i, c in enumerate(levels[0]) if c["neighbours"] == n]
        by_level = " / ".join(
            f"{statistics.mean(lc[i]['half_angle_deg'] for i in cells):.2f}" for lc in levels
        )
        own = [c["half_angle_deg"] for c in levels[-1] if c["neighbours"] == n]
        print(
            f"  {n} neighbours ({len(cells)} at level 0): VM {vm.get(n, float('nan')):.2f}, "
            f"levels 0.. {by_level}; level {len(levels) - 1}'s own class: "
            f"{len(own)} cells, {statistics.mean(own):.2f}"
        )
