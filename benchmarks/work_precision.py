"""What accuracy costs: the work-precision study, with PySPH's GSPH on Sod when installed.

Runs :func:`gsph.workprecision.study` over every problem and scheme (1 and 2 Numba
threads, median of 3 repeats), then PySPH's GSPH on the same Sod tube (exact solver,
linear interpolation, I02 limiter, no conduction; benchmarks/peers/pysph_sod.py) at the
same N, and writes into docs/benchmarks/:

- work_precision.nc: the study (xarray Dataset on dimension ``run``);
- work_precision_<problem>.png: error against wall time and against N;
- work_precision.json: fitted orders, the wall time at which each scheme reaches
  L1(rho) = 1e-3 on Sod, and PySPH's L1(rho) at N = 1440 with the time gsph needs for
  the same error (the ratio). Without PySPH installed, its curve stored in the previous
  work_precision.json is kept (``pysph_source`` says so) and gsph's side is rerun.

Run on demand on a quiet machine (timings!): ``python benchmarks/work_precision.py``;
``python benchmarks/work_precision.py sod`` reruns the listed problems only and replaces
their rows in the existing work_precision.nc (the PySPH peer runs again with Sod).
"""
import json
import math
import sys
from pathlib import Path

import numpy as np

from gsph import workprecision as wp

OUT = Path(__file__).resolve().parents[1] / "docs" / "benchmarks"
PEER_NL = (160, 320, 640, 1280)  # N = 180 ... 1440 particles
REPEATS = 3


def pysph_curve(threads):
    """PySPH GSPH on Sod over PEER_NL: (n_particles, median wall, L1) or None."""
    try:
        sys.path.insert(0, str(Path(__file__).parent / "peers"))
        import pysph_sod
        import pysph  # noqa: F401
    except ImportError:
        print("PySPH is not installed (pip install pysph): no peer comparison")
        return None
    rows = []
    for nl in PEER_NL:
        runs = [pysph_sod.run(nl, openmp=threads > 1) for _ in range(REPEATS)]
        rows.append((runs[0]["n"], float(np.median([r["wall_time"] for r in runs])),
                     runs[0]["l1_rho"], runs[0]["steps"]))
        print(f"PySPH GSPH Sod N={rows[-1][0]} ({threads} thr): wall {rows[-1][1]:.2f} s, "
              f"{rows[-1][3]} steps, L1(rho) {rows[-1][2]:.3e}", flush=True)
    return [np.array(c) for c in zip(*rows)]


def main(problems=None):
    OUT.mkdir(parents=True, exist_ok=True)
    ds = wp.study(problems, threads=(1, 2), repeats=REPEATS,
                  output_dir="/tmp/gsph-work-precision")
    path = OUT / "work_precision.nc"
    if problems:
        ds = wp.merge_saved(ds, path, "problem")
    ds.to_netcdf(path)
    summary = {"repeats": REPEATS, "orders": {}, "sod_time_to_1e-3": {}}
    dims = {p: spec["kwargs"].get("dim", 1) for p, spec in wp.PROBLEMS.items()}
    for prob in wp.DEFAULT_PROBLEMS:
        summary["orders"][prob] = {}
        for scheme in wp.DEFAULT_SCHEMES:
            sel = ds.where((ds.problem == prob) & (ds.scheme == scheme) & (ds.threads == 1)
                           & (ds.status == "ok"), drop=True)
            summary["orders"][prob][scheme] = wp.fitted_order(sel["n_particles"].values,
                                                              sel["error"].values, dims[prob])
    for scheme in wp.DEFAULT_SCHEMES:
        summary["sod_time_to_1e-3"][scheme] = {
            f"{t}_threads": wp.time_to_reach(ds, "sod", scheme, 1e-3, threads=t) for t in (1, 2)}
    failed = ds.where(ds.status != "ok", drop=True)
    summary["failed"] = [f"{p}/{s}/n={n}: {m}" for p, s, n, m in zip(
        failed.problem.values, failed.scheme.values, failed.n.values, failed.message.values)]
    peers = {}
    old_json = OUT / "work_precision.json"
    if problems and "sod" not in problems and old_json.exists():
        summary.update({k: v for k, v in json.loads(old_json.read_text()).items()
                        if k.startswith("pysph_")})
        peers = {t: tuple(np.array(summary[f"pysph_{t}_threads"][k]) for k in
                          ("n_particles", "wall_time", "l1_rho"))
                 for t in (1, 2) if f"pysph_{t}_threads" in summary}
    stored = json.loads(old_json.read_text()) if old_json.exists() else {}
    for threads in (1, 2) if not problems or "sod" in problems else ():
        curve = pysph_curve(threads)
        if curve is None:  # keep PySPH's measured curve; gsph's side is measured anew
            old = stored.get(f"pysph_{threads}_threads")
            if old is None:
                break
            curve = tuple(np.array(old[k]) for k in ("n_particles", "wall_time", "l1_rho",
                                                     "steps"))
            summary["pysph_source"] = ("PySPH was not installed for this run: its curves are "
                                       "those stored by an earlier run of this script")
        npart, wall, err, steps = curve
        peers[threads] = (npart, wall, err)
        target = float(err[-1])  # PySPH's L1(rho) at N = 1440
        t_gsph = wp.time_to_reach(ds, "sod", "gsph2_cubic", target, threads=threads)
        summary[f"pysph_{threads}_threads"] = {
            "n_particles": npart.tolist(), "wall_time": wall.tolist(), "l1_rho": err.tolist(),
            "steps": steps.tolist(), "target_l1_rho_at_1440": target,
            "gsph2_cubic_time_to_target": t_gsph,
            "speed-up": float(wall[-1] / t_gsph) if t_gsph > 0 else math.nan}
        print(f"{threads} thread(s): PySPH reaches L1(rho) = {target:.3e} at N = {npart[-1]} in "
              f"{wall[-1]:.2f} s; gsph (gsph2_cubic) reaches it in {t_gsph:.3f} s: "
              f"{wall[-1] / t_gsph:.1f}x faster", flush=True)
    for prob in wp.DEFAULT_PROBLEMS:
        for threads in (1, 2):
            extra = ({f"PySPH GSPH ({threads} thr)": peers[threads]}
                     if prob == "sod" and threads in peers else None)
            suffix = "" if threads == 1 else "_2threads"
            wp.plot(ds, prob, OUT / f"work_precision_{prob}{suffix}.png", threads=threads,
                    target=1e-3 if prob == "sod" else None, extra=extra)
    (OUT / "work_precision.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:] or None)
