"""Peak memory of a step against :meth:`gsph.Simulation.memory_estimate`.

Each case runs in a fresh process: it imports gsph, loads the compiled kernels (one step
of a small box), builds the scene, notes its resident memory, then starts the simulation
and takes two steps; the peak resident memory (``ru_maxrss``) above that baseline is what
the run costs. Writes docs/benchmarks/memory.json. Run on demand: ``python
benchmarks/memory.py``; ``--large`` runs instead a 100^3 (10^6 particles) periodic box for
one step and a 126^3 (2.0 10^6) one up to its first step's start (h converged, neighbours
found), with their wall times, into docs/benchmarks/memory_large.json.
"""
import json
import subprocess
import sys
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / "memory.json"

CHILD = """
import resource, sys, json
import numpy as np
import gsph
sys.path.insert(0, "tests")
from conftest import periodic_box
import time
n, dim, steps = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
gsph.Simulation(periodic_box(12, dim=dim)).step()  # load the compiled kernels first
scene = periodic_box(n, dim=dim, amp_v=0.0, amp_p=0.0, jitter=0.0)
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
t0 = time.perf_counter()
sim = gsph.Simulation(scene)
sim._prepare()
t1 = time.perf_counter()
for _ in range(steps):
    sim.step()
t2 = time.perf_counter()
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps(dict(n=n, dim=dim, particles=len(sim.pos), steps=steps, measured=peak - base,
                      estimate=sim.memory_estimate(), start_s=t1 - t0,
                      step_s=(t2 - t1) / max(steps, 1), threads=gsph._jit.numba.get_num_threads())))
"""

CASES = [(64, 2, 2), (128, 2, 2), (256, 2, 2), (16, 3, 2), (24, 3, 2), (32, 3, 2), (40, 3, 2)]
LARGE = [(100, 3, 1), (126, 3, 0)]


def main():
    large = "--large" in sys.argv[1:]
    rows = []
    for n, dim, steps in LARGE if large else CASES:
        out = subprocess.run([sys.executable, "-c", CHILD, str(n), str(dim), str(steps)],
                             check=True,
                             capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parents[1]).stdout
        row = json.loads(out.strip().splitlines()[-1])
        row["ratio"] = row["estimate"] / row["measured"]
        rows.append(row)
        print(f"{dim}D {n}^{dim}: measured {row['measured'] / row['particles'] / 1e3:.1f} kB, "
              f"estimate {row['estimate'] / row['particles'] / 1e3:.1f} kB per particle "
              f"(estimate/measured {row['ratio']:.2f})", flush=True)
    out = OUT.with_name("memory_large.json") if large else OUT
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
