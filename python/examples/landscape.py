"""The tip scene's ΔE landscape at Γ = 0.9, plotted with matplotlib: python landscape.py [out.png]."""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import bubbly

l = bubbly.landscape("tip", gamma=0.9, grid=(201, 201))
fig, ax = plt.subplots(figsize=(5, 4))
de = l.delta_e
m = ax.pcolormesh(l.a, l.half_angle_deg, de, shading="auto", cmap="viridis",
                  vmin=float(de.min()), vmax=float(np.ma.median(de)) + 2.0)
fig.colorbar(m, label="ΔE (Γ_l V^(2/3))")
r = bubbly.tip(gamma=0.9)
ax.plot(r.local_min.a, r.local_min.half_angle_deg, "w*", ms=10, label="local minimum")
ax.plot(r.vm_reference.a, r.vm_reference.half_angle_deg, "wo", label="VM reference")
ax.set_xlabel("apical edge a (V^(1/3))")
ax.set_ylabel("δ/2 (degrees)")
ax.set_title("tip scene, Γ = 0.9 (grey: infeasible)")
ax.set_facecolor("0.8")
ax.legend(loc="upper right")
fig.tight_layout()
out = sys.argv[1] if len(sys.argv) > 1 else "landscape.png"
fig.savefig(out, dpi=120)
print(f"wrote {out}")
