"""gsph against PySPH 1.0b2's GSPH on the same 3D periodic box, in one run.

The box of ``benchmarks/cost_per_particle_step.py`` (n^3 particles, random velocity and
pressure perturbations). Each code and scheme runs in a fresh process on 1 thread
(NUMBA_NUM_THREADS=1; PySPH without OpenMP), PySPH and gsph interleaved over ``REPEATS``
rounds; the cost is the median wall time per particle-step (gsph: the median step after a
warm-up step; PySPH: its solve over ``STEPS`` fixed steps). Writes
docs/benchmarks/peer_box3d.json.

    python benchmarks/peer_box3d.py [n ...]
"""
import json
import multiprocessing as mp
import sys
from pathlib import Path

import numpy as np

from cost_per_particle_step import run as gsph_run

sys.path.insert(0, str(Path(__file__).resolve().parent / "peers"))

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "benchmarks" / "peer_box3d.json"
REPEATS = 3
STEPS = 3


def _schemes():
    """The gsph schemes compared: the default and the 3D candidates."""
    from gsph.hydro import Godunov
    from gsph.kernels import Gaussian, WendlandC4

    return {"gsph default": None,
            "gsph eta 0.8, smooth cut": Godunov(eta=0.8, kernel=Gaussian(cut="smooth")).config(),
            "gsph Wendland C4": Godunov(kernel=WendlandC4()).config()}


def _pysph(n, queue):
    from pysph_box3d import run

    queue.put(run(n, steps=STEPS))


def pysph_run(n):
    """PySPH in a fresh process (its compiled modules and OpenMP state stay there)."""
    queue = mp.get_context("spawn").Queue()
    proc = mp.get_context("spawn").Process(target=_pysph, args=(n, queue))
    proc.start()
    out = queue.get()
    proc.join()
    return out


def main(sizes):
    rows = []
    for n in sizes:
        cost = {}
        for _ in range(REPEATS):
            cost.setdefault("PySPH 1.0b2 GSPH", []).append(
                pysph_run(n)["us_per_particle_step"])
            for name, cfg in _schemes().items():
                r = gsph_run(f"box{n}", 1, STEPS, cfg)
                cost.setdefault(name, []).append(r["us_per_particle_step"])
        peer = float(np.median(cost["PySPH 1.0b2 GSPH"]))
        for name, values in cost.items():
            row = dict(n=n ** 3, code=name, us_per_particle_step=float(np.median(values)),
                       repeats=values, speedup_over_pysph=peer / float(np.median(values)))
            rows.append(row)
            print(json.dumps(row), flush=True)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(rows, indent=1) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [16, 24])
