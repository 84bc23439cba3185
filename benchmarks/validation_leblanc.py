"""Leblanc tube at higher resolution than tests/hard/test_leblanc.py, against the exact
solution (Loubere & Shashkov 2005, J. Comput. Phys. 209, 105): profiles on log axes in
docs/validation/leblanc.png, numbers in docs/validation/leblanc.json. Run on demand:

    NUMBA_NUM_THREADS=1 python benchmarks/validation_leblanc.py [n]
"""
import json
import sys
import time
from pathlib import Path

import numpy as np

import gsph
from gsph.compare import exact_profiles, front_radius, l1_errors
from gsph.plotting import plot_tube

OUT = Path(__file__).resolve().parents[1] / "docs" / "validation"


def run_leblanc(opts=None, plot=True):
    """Run ``gsph.problems.leblanc(**opts)`` (default n = 5000) to t = 6 with the default
    Godunov scheme; return n, steps, wall time, L1 errors, the shock position against the
    exact one, energy drift and whether the particles kept their order."""
    opts = {"n": 5000, **(opts or {})}
    scene = gsph.problems.leblanc(**opts)
    sim = gsph.Simulation(scene)
    t0 = time.perf_counter()
    sim.run(scene.t_end, progress=True)
    wall = time.perf_counter() - t0
    ds = sim.snapshot()
    x, v, p = ds["x"].values[:, 0], ds["v"].values[:, 0], ds["p"].values
    ref = exact_profiles(scene, np.array([6.3]), scene.t_end)
    vstar, pstar = float(ref["vstar"]), float(ref["pstar"])
    star, shell = (x > 6.05) & (x < 6.6), (x > 7.0) & (x < 7.8)
    contact = (x > 6.4) & (x < 7.1)
    ex_shell = exact_profiles(scene, np.array([7.4]), scene.t_end)
    u_exact_shell, rho2 = float(ex_shell["u"][0]), float(ex_shell["rho"][0])
    rho_r = scene.reference["right"]["rho"]
    e = sim.diagnostics()["E_tot"].values
    x_by_id = ds["x"].values[np.argsort(sim.ids), 0]
    out = dict(
        problem="leblanc", n=scene.particles.n, n_left=opts["n"], steps=sim.step_count,
        wall_s=round(wall, 2),
        l1=l1_errors(ds, scene, x_range=(0.5, 8.5)),
        l1_rarefaction=l1_errors(ds, scene, x_range=(0.5, 5.9)),
        x_shock=front_radius(np.sort(x), v[np.argsort(x)], 0.5 * vstar),
        x_shock_exact=3.0 + 6.0 * vstar * rho2 / (rho2 - rho_r),
        v_star_rel=float(np.median(v[star]) / vstar - 1),
        p_star_rel=float(np.median(p[star]) / pstar - 1),
        v_shell_rel=float(np.median(v[shell]) / vstar - 1),
        p_shell_rel=float(np.median(p[shell]) / pstar - 1),
        u_contact_max_rel=float(ds["u"].values[contact].max() / u_exact_shell - 1),
        energy_drift=float(np.max(np.abs(e / e[0] - 1))),
        order_kept=bool(np.all(np.diff(x_by_id) > 0)))
    if plot:
        OUT.mkdir(parents=True, exist_ok=True)
        plot_tube(ds, scene, OUT / "leblanc.png", log=("rho", "p", "u"),
                  title=f"Leblanc tube: N = {scene.particles.n}, t = 6, Godunov order 2; "
                  f"shock at {out['x_shock']:.3f} (exact {out['x_shock_exact']:.3f})")
    return out


if __name__ == "__main__":
    res = run_leblanc(dict(n=int(sys.argv[1])) if len(sys.argv) > 1 else None)
    (OUT / "leblanc.json").write_text(json.dumps(res, indent=1) + "\n")
    print(json.dumps(res, indent=1))
