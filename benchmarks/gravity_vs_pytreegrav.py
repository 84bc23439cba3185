"""Work-precision of gsph.gravity.Tree against pytreegrav's Barnes-Hut tree (same run).

Scenes: a uniform unit cube and a Plummer sphere (a = 1, outermost 0.1% of the mass left
out), N = 1e5 and 1e6, total mass 1, G = 1. Softening is tiny for both codes (gsph
h = 1e-4, pytreegrav softening = 1e-4, its kernel's support radius), so both solve the
Newtonian problem. Each code runs at several opening angles (gsph: quadrupoles, its
defaults otherwise; pytreegrav: its defaults, monopoles and ``group_size=8``,
``method="tree"``). Timings include the tree build: the median wall time of ``repeats``
calls on one thread, the two codes' calls interleaved, after one warm-up call per code
that compiles the kernels. Errors: |a - a_ref| / |a_ref| on 1000 random targets, a_ref
from gsph.gravity.Direct(targets=...).

Matched-error comparison: log(time) is interpolated linearly in log(median error) on each
code's curve at 3e-4, 5e-4 and 1e-3 (None where a curve does not reach that error); the
speed-up is pytreegrav's time over gsph's. Two threads: gsph at its default theta (and
pytreegrav at theta 0.5) with 1 and 2 Numba threads (pytreegrav's ``parallel=True`` uses
the same thread pool). The machine's load average (``os.getloadavg``) is recorded before
and after each scene.

Run: ``python benchmarks/gravity_vs_pytreegrav.py [--quick]`` (``--quick``: N = 1e5
only); writes ``docs/benchmarks/gravity.json`` and the work-precision figure
``docs/benchmarks/gravity_vs_pytreegrav.png`` (needs matplotlib).
"""
import json
import os
import pathlib
import sys
import time

import numba
import numpy as np
import pytreegrav

from gsph.gravity import Direct, Tree

DOCS = pathlib.Path(__file__).resolve().parents[1] / "docs" / "benchmarks"
OUT = DOCS / "gravity.json"
FIGURE = DOCS / "gravity_vs_pytreegrav.png"
SOFT = 1e-4
#: Opening angles per code and N, chosen so that both curves span 3e-4 to 1e-3
THETAS = {100_000: {"gsph": (0.5, 0.6, 0.7, 0.8, 0.9, 1.0),
                    "pytreegrav": (0.3, 0.4, 0.5, 0.6, 0.7)},
          1_000_000: {"gsph": (0.5, 0.6, 0.7, 0.8, 0.9, 1.0),
                      "pytreegrav": (0.4, 0.5, 0.6, 0.7, 0.8)}}
MATCH = (3e-4, 5e-4, 1e-3)


def scene(kind, n, rng):
    if kind == "cube":
        return rng.random((n, 3))
    r = 1.0 / np.sqrt(rng.uniform(0.0, 0.999, n) ** (-2.0 / 3.0) - 1.0)
    v = rng.normal(size=(n, 3))
    return r[:, None] * v / np.linalg.norm(v, axis=1)[:, None]


def solver(code, theta, pos, mass, threads):
    """A call computing all N accelerations with one code, at ``threads`` threads."""
    if code == "gsph":
        tree = Tree(theta=theta)
        return lambda: tree.accelerations(pos, mass, SOFT)
    soft = np.full(pos.shape[0], SOFT)
    return lambda: pytreegrav.Accel(pos, mass, soft, theta=theta, parallel=threads > 1,
                                    method="tree")


def timed(calls, repeats):
    """Median wall times of ``calls`` (name -> (threads, func)), interleaved, and each
    call's first result."""
    results, times = {}, {name: [] for name in calls}
    for rep in range(repeats):
        for name, (threads, func) in calls.items():
            numba.set_num_threads(threads)
            t0 = time.perf_counter()
            out = func()
            times[name].append(time.perf_counter() - t0)
            results.setdefault(name, out)
    return {name: float(np.median(t)) for name, t in times.items()}, results


def errors(acc, ref):
    e = np.linalg.norm(acc - ref, axis=1) / np.linalg.norm(ref, axis=1)
    return float(np.median(e)), float(np.percentile(e, 99))


def at_error(rows, err):
    """Wall time interpolated (log-log) at median error ``err``; None outside the curve."""
    pts = sorted((r["median_err"], r["seconds"]) for r in rows)
    e, t = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    if not e[0] <= np.log(err) <= e[-1]:
        return None
    return float(np.exp(np.interp(np.log(err), e, t)))


def main(quick=False):
    rng = np.random.default_rng(2024)
    sizes = (100_000,) if quick else (100_000, 1_000_000)
    most = numba.config.NUMBA_NUM_THREADS
    warm = scene("cube", 5000, rng)
    for code in ("gsph", "pytreegrav"):  # compile both codes (serial and parallel) first
        for threads in (1, min(2, most)):
            numba.set_num_threads(threads)
            solver(code, 0.7, warm, np.full(5000, 2e-4), threads)()
    rows, matched, scaling, load = [], [], [], []
    print(f"{'scene':>8} {'N':>8} {'code':>10} {'theta':>5} {'s':>8} {'median':>8} {'p99':>8}")
    for n in sizes:
        repeats = 5 if n <= 100_000 else 1
        for kind in ("cube", "plummer"):
            before = os.getloadavg()[0]
            pos = scene(kind, n, rng)
            mass = np.full(n, 1.0 / n)
            idx = rng.choice(n, 1000, replace=False)
            numba.set_num_threads(most)
            ref = Direct().accelerations(pos, mass, SOFT, targets=idx)
            calls = {(code, th): (1, solver(code, th, pos, mass, 1))
                     for code, thetas in THETAS[n].items() for th in thetas}
            secs, results = timed(calls, repeats)
            for (code, th), t in secs.items():
                med, p99 = errors(results[code, th][idx], ref)
                rows.append(dict(scene=kind, n=n, code=code, theta=th, threads=1, seconds=t,
                                 acc_per_s=n / t, median_err=med, p99_err=p99,
                                 repeats=repeats))
                print(f"{kind:>8} {n:>8} {code:>10} {th:>5} {t:>8.3f} {med:>8.2e} "
                      f"{p99:>8.2e}", flush=True)
            curves = {code: [r for r in rows if r["scene"] == kind and r["n"] == n
                             and r["code"] == code] for code in THETAS[n]}
            for err in MATCH:
                g, p = at_error(curves["gsph"], err), at_error(curves["pytreegrav"], err)
                matched.append(dict(scene=kind, n=n, median_err=err, gsph_seconds=g,
                                    pytreegrav_seconds=p,
                                    speedup=None if g is None or p is None else p / g))
                print(f"  matched {err:.0e}: gsph {g} s, pytreegrav {p} s, speed-up "
                      f"{matched[-1]['speedup']}", flush=True)
            calls = {(code, th, k): (k, solver(code, th, pos, mass, k))
                     for code, th in (("gsph", Tree().theta), ("pytreegrav", 0.5))
                     for k in (1, min(2, most))}
            secs, _ = timed(calls, repeats)
            for code, th in (("gsph", Tree().theta), ("pytreegrav", 0.5)):
                t1, t2 = secs[code, th, 1], secs[code, th, min(2, most)]
                scaling.append(dict(scene=kind, n=n, code=code, theta=th, seconds_1=t1,
                                    seconds_2=t2, speedup=t1 / t2))
                print(f"  {code} theta {th}: 1 thread {t1:.3f} s, 2 threads {t2:.3f} s "
                      f"({t1 / t2:.2f}x)", flush=True)
            load.append(dict(scene=kind, n=n, before=before, after=os.getloadavg()[0]))
    meta = dict(numba=numba.__version__, pytreegrav=pytreegrav_version(), softening=SOFT,
                targets=1000, cpus=os.cpu_count(),
                note="build included; 1 thread; median wall time of repeats, codes "
                     "interleaved; load = 1-min load average before/after each scene")
    DOCS.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(dict(meta=meta, runs=rows, matched=matched, threads=scaling,
                                   load=load), indent=1) + "\n")
    print(f"wrote {OUT}")
    plot(rows, sizes)


def pytreegrav_version():
    from importlib.metadata import version
    return version("pytreegrav")


def plot(rows, sizes):
    """Time against median error, one panel per scene, both codes and both N."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    styles = {"gsph": ("C0", "o"), "pytreegrav": ("C3", "s")}
    for ax, kind in zip(axes, ("cube", "plummer")):
        for code, (color, marker) in styles.items():
            for n, line in zip(sizes, ("-", "--")):
                r = sorted((x for x in rows if x["scene"] == kind and x["n"] == n
                            and x["code"] == code), key=lambda x: x["median_err"])
                ax.loglog([x["median_err"] for x in r], [x["seconds"] for x in r],
                          line, color=color, marker=marker,
                          label=f"{code}, N = {n:.0e}".replace("+0", ""))
                for x in r:
                    ax.annotate(f"{x['theta']:g}", (x["median_err"], x["seconds"]),
                                fontsize=7, xytext=(3, 3), textcoords="offset points")
        for err in MATCH:
            ax.axvline(err, color="0.8", lw=0.8, zorder=0)
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_title({"cube": "uniform cube", "plummer": "Plummer sphere"}[kind])
        ax.set_xlabel("median relative force error")
    axes[0].set_ylabel("wall time, 1 thread, build included [s]")
    axes[1].legend(fontsize=8)
    fig.suptitle("gsph Tree vs pytreegrav (labels: opening angle)")
    fig.tight_layout()
    fig.savefig(FIGURE, dpi=120)
    print(f"wrote {FIGURE}")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
