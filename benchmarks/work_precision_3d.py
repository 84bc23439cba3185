"""The 3D work-precision study: error against wall time for the kernel's reach (q_max),
the neighbour number (eta), the Riemann solver and the order, on Sedov 3D (radial density
L1 against the similarity solution) and a plane simple wave in a 3D periodic box (L1(v)/A
against the exact solution by characteristics).

Runs :func:`gsph.workprecision.study` over :data:`~gsph.workprecision.PROBLEMS_3D` and
:data:`~gsph.workprecision.SCHEMES_3D` (1 Numba thread, median of ``REPEATS``) and writes
docs/benchmarks/work_precision_3d.nc, work_precision_3d.json (per problem and scheme the
neighbours, error and wall time at each N, and the wall-time ratio to the default at the
largest N) and work_precision_3d_<problem>.png. Run on demand on a quiet machine:
``python benchmarks/work_precision_3d.py``; ``python benchmarks/work_precision_3d.py
SCHEME ... [--problems PROBLEM ...]`` runs the listed schemes (problems) only and replaces
their rows in the stored study.
"""
import json
from pathlib import Path

from gsph import workprecision as wp

OUT = Path(__file__).resolve().parents[1] / "docs" / "benchmarks"
REPEATS = 1


def main(schemes=None, problems=None, sizes=None):
    """Run the study (all of it, or the ``schemes`` on the ``problems`` at ``sizes``, a
    dict of ladders, merged into the saved study) and write the summary and diagrams."""
    OUT.mkdir(parents=True, exist_ok=True)
    ds = wp.study(problems or wp.PROBLEMS_3D, schemes or wp.SCHEMES_3D, sizes=sizes,
                  threads=(1,), repeats=REPEATS, output_dir="/tmp/gsph-work-precision-3d")
    path = OUT / "work_precision_3d.nc"
    if schemes or problems or sizes:
        ds = wp.merge_saved(ds, path, ("problem", "scheme", "n"))
    ds.to_netcdf(path)
    write_summary(ds)


def write_summary(ds):
    """work_precision_3d.json and the diagrams from the study ``ds``."""
    summary = {"repeats": REPEATS}
    for prob in (p for p in wp.PROBLEMS_3D if p in set(ds.problem.values.tolist())):
        rows = {}
        for scheme in (s for s in wp.SCHEMES_3D if s in set(ds.scheme.values.tolist())):
            n, npart, wall, err = wp._curve(ds, prob, scheme, 1)
            if not len(n):
                continue
            rows[scheme] = {"n": n.tolist(), "wall_time": wall.tolist(), "error": err.tolist(),
                            "order": wp.fitted_order(npart, err, wp.resolution_dim(prob))}
            for m in wp.PROBLEMS[prob].get("measures", ()):
                rows[scheme][m] = wp._curve(ds, prob, scheme, 1, f"error_{m}")[3].tolist()
        base = rows["gsph2_cubic"]["wall_time"][-1]
        for row in rows.values():
            row["wall_ratio_to_default_at_largest_n"] = row["wall_time"][-1] / base
        summary[prob] = rows
        wp.plot(ds, prob, OUT / f"work_precision_3d_{prob}.png", threads=1)
        for m in wp.PROBLEMS[prob].get("measures", ()):
            wp.plot(ds, prob, OUT / f"work_precision_3d_{prob}_{m}.png", threads=1, measure=m)
    (OUT / "work_precision_3d.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("schemes", nargs="*", help="schemes to (re)run (default: all)")
    parser.add_argument("--problems", nargs="+", help="problems to (re)run (default: all)")
    args = parser.parse_args()
    main(args.schemes or None, args.problems)
