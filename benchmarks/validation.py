"""Validation runs at higher resolution than the tests, against the exact solutions.

For each problem: L1 errors, shock positions and plateaus, energy conservation, whether
1D particles kept their order, and the wall time go into docs/validation/validation.json,
and a PNG of the profiles over the exact solution into docs/validation/. Run on demand:

    python benchmarks/validation.py [problem ...]
"""
import json
import sys
import time
from pathlib import Path

import numpy as np

import gsph
from gsph.compare import exact_profiles, front_radius, l1_errors, radial_profile
from gsph.plotting import plot_radial, plot_tube

OUT = Path(__file__).resolve().parents[1] / "docs" / "validation"

TUBES = {"sod": dict(n=1280), "lax": dict(n=1200), "toro123": dict(n=400),
         "i02_extreme": dict(n=800), "pressure_ratio": dict(n=400),
         "cold_collision": dict(n=400)}
#: Strong-shock tubes: also run at first order; their shocked plateau is measured.
STRONG = ("i02_extreme", "pressure_ratio", "cold_collision")
BLASTS = {"sedov_1d": ("sedov", dict(n=800, dim=1)),
          "sedov_2d": ("sedov", dict(n=128, dim=2)),
          "sedov_3d": ("sedov", dict(n=40, dim=3)),
          "noh_1d": ("noh", dict(n=800, dim=1)),
          "noh_2d": ("noh", dict(n=200, dim=2, octant=True, radius=0.9)),
          "noh_3d": ("noh", dict(n=96, dim=3, octant=True, radius=0.9)),
          # eta 0.7: a force kernel of 0.7 the width (the default Gaussian of width sqrt2 h,
          # eta = 1, has the standard deviation of a whole lattice spacing)
          "noh_3d_eta0.7": ("noh", dict(n=96, dim=3, octant=True, radius=0.9), dict(eta=0.7))}
OTHER = {"woodward_colella": dict(n=1600), "gresho": dict(n=96)}


def _timed_run(scene, order=2, **options):
    sim = gsph.Simulation(scene, hydro=gsph.hydro.Godunov(order=order, **options))
    t0 = time.perf_counter()
    sim.run(scene.t_end, progress=True)
    return sim, time.perf_counter() - t0, sim.snapshot()


def _energy_drift(sim):
    e = sim.diagnostics()["E_tot"].values
    return float(np.max(np.abs(e / e[0] - 1)))


def _plateau(ds, scene):
    """Median density over the middle 60% of the exact shocked shell (the densest state of
    the strong-shock tubes), against its exact value."""
    lo, hi = scene.box.lo[0], scene.box.hi[0]
    t = float(ds.attrs["time"])
    xf = np.linspace(lo, hi, 20001)
    rho = exact_profiles(scene, xf, t)["rho"]
    shell = xf[rho > rho.max() * (1 - 1e-9)]
    a, b = shell.min(), shell.max()
    a, b = a + 0.2 * (b - a), b - 0.2 * (b - a)
    x = ds["x"].values[:, 0]
    med = float(np.median(ds["rho"].values[(x > a) & (x < b)]))
    return dict(range=[float(a), float(b)], rho_median=med, rho_exact=float(rho.max()),
                rel=med / float(rho.max()) - 1)


def _tube_result(name, scene, order):
    sim, wall, ds = _timed_run(scene, order)
    lo, hi = scene.box.lo[0], scene.box.hi[0]
    x = ds["x"].values[np.argsort(sim.ids), 0]
    res = dict(problem=name, order=order, n=scene.particles.n, steps=sim.step_count,
               wall_s=wall,
               l1=l1_errors(ds, scene, x_range=(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))),
               energy_drift=_energy_drift(sim), order_kept=bool(np.all(np.diff(x) > 0)))
    if name in STRONG:
        res["plateau"] = _plateau(ds, scene)
    return res, ds


def run_tube(name, opts):
    scene = getattr(gsph.problems, name)(**opts)
    res, ds = _tube_result(name, scene, 2)
    plot_tube(ds, scene, OUT / f"{name}.png")
    if name in STRONG:
        res["order1"], _ = _tube_result(name, scene, 1)
    return res


def run_blast(name, spec):
    kind, opts, hydro_opts = (spec + ({},))[:3]
    scene = getattr(gsph.problems, kind)(**opts)
    sim, wall, ds = _timed_run(scene, **hydro_opts)
    ref = scene.reference
    dim = ref["dim"]
    if kind == "sedov":
        def exact(r):
            return gsph.analytic.sedov(r, sim.time, ref["energy"], ref["rho0"], ref["gamma"], dim)
    else:
        def exact(r):
            return gsph.analytic.noh(r, sim.time, dim, ref["gamma"])
    rs = float(exact([0.0])["r_shock"])
    # bins of about one initial lattice spacing (at least 30 inside 1.5 r_s)
    spacing = (np.prod(scene.box.hi[:dim] - scene.box.lo[:dim]) / scene.particles.n) ** (1 / dim)
    nbin = int(np.clip(1.5 * rs / spacing, 30, 400))
    c, prof = radial_profile(ds, dim, np.linspace(0, 1.5 * rs, nbin + 1))
    level = 0.5 * np.nanmax(prof["v_r"]) if kind == "sedov" else -0.5 * ref["v0"]
    r_front = front_radius(c, prof["v_r"], level)
    r = np.linalg.norm(ds["x"].values[:, :dim], axis=1)
    inside = r < rs
    res = dict(problem=name, n=scene.particles.n, steps=sim.step_count, wall_s=wall,
               eta=sim.hydro.eta, kernel=sim.hydro.kernel.name, r_shock_exact=rs, r_shock=r_front, r_shock_rel=r_front / rs - 1,
               r_density_peak=float(c[np.nanargmax(prof["rho"])]),
               rho_peak_binned=float(np.nanmax(prof["rho"])),
               l1_rho_inside=float(np.mean(np.abs(ds["rho"].values[inside]
                                                  - exact(r[inside])["rho"]))),
               energy_drift=_energy_drift(sim))
    if kind == "noh":
        post = (r > 0.3 * rs) & (r < 0.8 * rs)
        res["post_shock_rho_median"] = float(np.median(ds["rho"].values[post]))
        res["post_shock_rho_exact"] = float(exact([0.5 * rs])["rho"][0])
        res["post_shock_rho_rel"] = res["post_shock_rho_median"] / res["post_shock_rho_exact"] - 1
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
    res = dict(problem=name, n=scene.particles.n, steps=sim.step_count, wall_s=wall,
               energy_drift=_energy_drift(sim))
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
        res.update(rho_peak=float(rho[k]), x_peak=float(x[k]),
                   order_kept=bool(np.all(np.diff(x[np.argsort(sim.ids)]) > 0)))
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(x, rho, ".", ms=2, color="C3")
        ax.set(xlabel="x", ylabel=r"$\rho$", xlim=(0.5, 0.9),
               title=f"Woodward-Colella, N = {scene.particles.n}, t = {sim.time:g}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(OUT / f"{name}.png", dpi=110)
    plt.close(fig)
    return res


def _external():
    """Problems whose runs live in their own scripts (benchmarks/validation_*.py)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from validation_kh import run_kelvin_helmholtz
    from validation_lax_liu import run_lax_liu
    from validation_leblanc import run_leblanc
    return {"kelvin_helmholtz": run_kelvin_helmholtz, "leblanc": run_leblanc,
            "lax_liu_3": run_lax_liu}


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    external = _external()
    wanted = sys.argv[1:] or list(TUBES) + list(BLASTS) + list(OTHER) + list(external)
    path = OUT / "validation.json"
    results = json.loads(path.read_text()) if path.exists() else {}
    for name in wanted:
        if name in TUBES:
            res = run_tube(name, TUBES[name])
        elif name in BLASTS:
            res = run_blast(name, BLASTS[name])
        elif name in OTHER:
            res = run_other(name, OTHER[name])
        elif name in external:
            res = external[name]()
        else:
            raise SystemExit(f"unknown problem {name!r}")
        results[name] = res
        print(json.dumps(res), flush=True)
        path.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
