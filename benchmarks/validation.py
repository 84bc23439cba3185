"""Validation runs at higher resolution than the tests, against the exact solutions.

For each problem: L1 errors, the shock position, energy conservation and the wall time go
into docs/validation/validation.json, and a PNG of the profiles over the exact solution
into docs/validation/. Run on demand:

    python benchmarks/validation.py [problem ...]
"""
import json
import sys
import time
from pathlib import Path

import numpy as np

import gsph
from gsph.compare import l1_errors
from gsph.plotting import plot_radial, plot_tube

OUT = Path(__file__).resolve().parents[1] / "docs" / "validation"

TUBES = {"sod": dict(n=1280), "lax": dict(n=1200), "toro123": dict(n=400),
         "i02_extreme": dict(n=800), "pressure_ratio": dict(n=400),
         "cold_collision": dict(n=400)}
BLASTS = {"sedov_2d": ("sedov", dict(n=128, dim=2)), "noh_2d": ("noh", dict(n=100, dim=2))}
OTHER = {"woodward_colella": dict(n=1600), "gresho": dict(n=96)}


def _timed_run(scene):
    sim = gsph.Simulation(scene)
    t0 = time.perf_counter()
    sim.run(scene.t_end, progress=True)
    return sim, time.perf_counter() - t0, sim.snapshot()


def run_tube(name, opts):
    scene = getattr(gsph.problems, name)(**opts)
    sim, wall, ds = _timed_run(scene)
    lo, hi = scene.box.lo[0], scene.box.hi[0]
    err = l1_errors(ds, scene, x_range=(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)))
    x = ds["x"].values[np.argsort(sim.ids), 0]
    plot_tube(ds, scene, OUT / f"{name}.png")
    d = sim.diagnostics()
    return dict(problem=name, n=scene.particles.n, steps=sim.step_count, wall_s=wall,
                l1=err, energy_drift=float(abs(d["E_tot"][-1] / d["E_tot"][0] - 1)),
                order_kept=bool(np.all(np.diff(x) > 0)))


def run_blast(name, spec):
    kind, opts = spec
    scene = getattr(gsph.problems, kind)(**opts)
    sim, wall, ds = _timed_run(scene)
    ref = scene.reference
    dim = ref["dim"]
    if kind == "sedov":
        def exact(r):
            return gsph.analytic.sedov(r, sim.time, ref["energy"], ref["rho0"], ref["gamma"], dim)
    else:
        def exact(r):
            return gsph.analytic.noh(r, sim.time, dim, ref["gamma"])
    r = np.linalg.norm(ds["x"].values[:, :dim], axis=1)
    ex = exact(r)
    rs = ex["r_shock"]
    edges = np.linspace(0, 1.5 * rs, 61)
    idx = np.digitize(r, edges) - 1
    prof = np.array([ds["rho"].values[idx == k].mean() if np.any(idx == k) else 0.0
                     for k in range(60)])
    r_peak = float(0.5 * (edges[:-1] + edges[1:])[np.argmax(prof)])
    inner = (r > 0.3 * rs) & (r < 0.8 * rs)
    res = dict(problem=name, n=scene.particles.n, steps=sim.step_count, wall_s=wall,
               r_shock_exact=rs, r_density_peak=r_peak,
               l1_rho_inside=float(np.mean(np.abs(ds["rho"].values[r < rs] - ex["rho"][r < rs]))),
               energy_drift=float(abs(sim.diagnostics()["E_tot"][-1] / sim.diagnostics()["E_tot"][0] - 1)))
    if kind == "noh":
        res["post_shock_rho_median"] = float(np.median(ds["rho"].values[inner]))
        res["post_shock_rho_exact"] = float(ex["rho"][r < rs][0]) if np.any(r < rs) else None
    plot_radial(ds, exact, OUT / f"{name}.png", title=f"{name}: N = {scene.particles.n}, "
                f"t = {sim.time:.3g}")
    return res


def run_other(name, opts):
    """Problems without a closed-form solution in gsph.analytic: Woodward-Colella (against
    the features of the grid reference) and the steady Gresho vortex."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scene = getattr(gsph.problems, name)(**opts)
    sim, wall, ds = _timed_run(scene)
    d = sim.diagnostics()
    res = dict(problem=name, n=scene.particles.n, steps=sim.step_count, wall_s=wall,
               energy_drift=float(abs(d["E_tot"][-1] / d["E_tot"][0] - 1)))
    if name == "gresho":
        from gsph.problems.blasts import gresho_velocity
        x = ds["x"].values[:, :2]
        r = np.linalg.norm(x, axis=1)
        vphi = (x[:, 0] * ds["v"].values[:, 1] - x[:, 1] * ds["v"].values[:, 0]) / np.maximum(r, 1e-300)
        res["l1_vphi"] = float(np.mean(np.abs(vphi - gresho_velocity(r))[r < 0.45]))
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(r, vphi, ".", ms=1, color="C3", alpha=0.5, label="gsph")
        rf = np.linspace(0, 0.7, 500)
        ax.plot(rf, gresho_velocity(rf), "k-", label="steady solution")
        ax.set(xlabel="r", ylabel=r"$v_\phi$", title=f"Gresho vortex, N = {scene.particles.n}, t = {sim.time:g}")
    else:
        x, rho = ds["x"].values[:, 0], ds["rho"].values
        k = int(np.argmax(rho))
        res.update(rho_peak=float(rho[k]), x_peak=float(x[k]))
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(x, rho, ".", ms=2, color="C3")
        ax.set(xlabel="x", ylabel=r"$\rho$", xlim=(0.5, 0.9),
               title=f"Woodward-Colella, N = {scene.particles.n}, t = {sim.time:g}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(OUT / f"{name}.png", dpi=110)
    plt.close(fig)
    return res


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    wanted = sys.argv[1:] or list(TUBES) + list(BLASTS) + list(OTHER)
    path = OUT / "validation.json"
    results = json.loads(path.read_text()) if path.exists() else {}
    for name in wanted:
        if name in TUBES:
            res = run_tube(name, TUBES[name])
        elif name in BLASTS:
            res = run_blast(name, BLASTS[name])
        else:
            res = run_other(name, OTHER[name])
        results[name] = res
        print(json.dumps(res), flush=True)
        path.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
