"""Cost per particle-step of Godunov SPH (default scheme) with 1 and 2 Numba threads.

Cases: 1D Sod with 720 and 2880 particles, and a 3D periodic box of 32^3 particles with
random velocity and pressure perturbations. Each case runs in a fresh process per thread
count (NUMBA_NUM_THREADS is read at import), after a warm-up step; the step time is the
median over repeats. Writes docs/benchmarks/cost_per_particle_step.json.

    python benchmarks/cost_per_particle_step.py [--quick]
"""
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "benchmarks" / "cost_per_particle_step.json"

WORKER = r"""
import json, sys, time
import numpy as np, numba, gsph
sys.path.insert(0, {tests!r})
from conftest import periodic_box
case, steps = sys.argv[1], int(sys.argv[2])
hydro = gsph.hydro.from_config(json.loads(sys.argv[3])) if len(sys.argv) > 3 else None
if case.startswith("sod"):
    scene = gsph.problems.sod(n=int(case[3:]))
else:
    scene = periodic_box(int(case[3:]), dim=3)
sim = gsph.Simulation(scene, hydro=hydro)
sim.step()                                       # warm-up (compilation is cached)
times = []
for _ in range(steps):
    t = time.perf_counter(); sim.step(); times.append(time.perf_counter() - t)
pairs = sim._prepare().pairs
n = scene.particles.n
nb = float(np.mean(pairs.neighbour_counts()[:n]))
print(json.dumps(dict(case=case, n=n, threads=numba.get_num_threads(), steps=steps,
                      step_s=float(np.median(times)),
                      us_per_particle_step=1e6 * float(np.median(times)) / n,
                      neighbours=nb)))
"""


def run(case, threads, steps, hydro=None):
    """One case (``sodN`` or ``boxN``) in a fresh process with ``threads`` Numba threads;
    ``hydro``: a scheme's config() (default: the default scheme)."""
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
    code = WORKER.format(tests=str(ROOT / "tests"))
    extra = [] if hydro is None else [json.dumps(hydro)]
    res = subprocess.run([sys.executable, "-c", code, case, str(steps)] + extra, env=env,
                         check=True, capture_output=True, text=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main():
    quick = "--quick" in sys.argv
    cases = [("sod640", 50), ("sod2560", 20), ("box32", 3)]
    if quick:
        cases = [("sod640", 10), ("box12", 2)]
    rows = []
    for case, steps in cases:
        for threads in (1, 2):
            row = run(case, threads, steps)
            rows.append(row)
            print(f"{case:8s} N={row['n']:6d} threads={threads} "
                  f"{row['us_per_particle_step']:8.2f} us/particle-step "
                  f"neighbours={row['neighbours']:.1f}", flush=True)
    if not quick:
        OUT.parent.mkdir(parents=True, exist_ok=True)
        OUT.write_text(json.dumps(rows, indent=1))
        print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
