"""Peak memory of a step against :meth:`gsph.Simulation.memory_estimate`.

Each case runs in a fresh process: it imports gsph, loads the compiled kernels (one step
of a small box), builds the scene, notes its resident memory, then starts the simulation and takes two steps; the peak resident memory
(``ru_maxrss``) above that baseline is what the run costs. Writes
docs/benchmarks/memory.json. Run on demand: ``python benchmarks/memory.py``.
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
n, dim = int(sys.argv[1]), int(sys.argv[2])
gsph.Simulation(periodic_box(12, dim=dim)).step()  # load the compiled kernels first
scene = periodic_box(n, dim=dim, amp_v=0.0, amp_p=0.0, jitter=0.0)
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
sim = gsph.Simulation(scene)
sim.step()
sim.step()
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps(dict(n=n, dim=dim, particles=len(sim.pos), measured=peak - base,
                      estimate=sim.memory_estimate())))
"""

CASES = [(64, 2), (128, 2), (256, 2), (16, 3), (24, 3), (32, 3), (40, 3)]


def main():
    rows = []
    for n, dim in CASES:
        out = subprocess.run([sys.executable, "-c", CHILD, str(n), str(dim)], check=True,
                             capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parents[1]).stdout
        row = json.loads(out.strip().splitlines()[-1])
        row["ratio"] = row["estimate"] / row["measured"]
        rows.append(row)
        print(f"{dim}D {n}^{dim}: measured {row['measured'] / row['particles'] / 1e3:.1f} kB, "
              f"estimate {row['estimate'] / row['particles'] / 1e3:.1f} kB per particle "
              f"(estimate/measured {row['ratio']:.2f})", flush=True)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
