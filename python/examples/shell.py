"""A (4,0) shell as a VM and as a BVM (level 0): per-class opening angles. python shell.py"""
import numpy as np

import bubbly

shell = bubbly.Shell.caspar_klug(4, 0)
# BVM level 0 (free interface points) takes about a second; refine=1 takes minutes on 2 cores.
for model, kw in (("vm", {}), ("bvm", {"refine": 0})):
    r = bubbly.relax(shell, model, gamma=0.9, on_unconverged="warn", **kw)
    cells = r.cells
    angles = np.asarray(cells["half_angle_deg"])
    nb = np.asarray(cells["neighbours"])
    print(f"{model}: E = {r.energy:.6f}, converged = {r.converged} ({r.termination})")
    for n in sorted(set(nb)):
        sel = angles[nb == n]
        print(f"  {n}-cells: {sel.size:4d}, δ/2 = {sel.mean():7.3f} ± {sel.std():.3f} deg")
    print(f"  mesh: {r.vertices.shape[0]} vertices, {r.triangles.shape[0]} triangles")
