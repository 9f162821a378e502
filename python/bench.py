"""The Python binding's overhead: per continuum call and per 201×201 landscape, against the Rust
time of the same work measured inside the same call (the report's `seconds`) and a direct CLI
run. python bench.py  (prints a table; medians of repeated runs)."""
import statistics
import subprocess
import sys
import time

import bubbly


def median_time(f, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


core = median_time(lambda: bubbly.core(half_angle_deg=10, a=0.4, gamma=0.65), 2000)
tipvm = median_time(lambda: bubbly.tip_vm(gamma=0.9), 200)
walls, inner = [], []
for _ in range(9):
    t0 = time.perf_counter()
    l = bubbly.landscape("tip", gamma=0.9, grid=(201, 201))
    walls.append(time.perf_counter() - t0)
    inner.append(l.report.seconds)
w, s = statistics.median(walls), statistics.median(inner)
print("| call | Python | Rust inside the call | overhead |")
print("|---|---|---|---|")
print(f"| core (one E_core point) | {core * 1e6:.1f} µs | | |")
print(f"| tip_vm (VM reference) | {tipvm * 1e3:.3f} ms | | |")
print(f"| landscape tip 201×201 | {w * 1e3:.1f} ms | {s * 1e3:.1f} ms | {100 * (w - s) / s:.1f} % |")
if len(sys.argv) > 1:
    cli = median_time(lambda: subprocess.run([sys.argv[1], "landscape", "--scene", "tip", "--gamma", "0.9",
                                              "--out", "/tmp/bench_land.csv"], check=True,
                                             capture_output=True), 5)
    print(f"| CLI `bubbly landscape` (with the CSV) | {cli * 1e3:.1f} ms | | |")
