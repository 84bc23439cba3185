"""Individual against global time steps, side by side in one run.

Cases (each run with ``timesteps="global"`` and ``"individual"``, same scheme):

* ``hot_spot``: a blast in a periodic 2D box whose step limits span a factor 86 at
  t = 0 (``sedov(dim=2, p0=0.01)``): energy and momentum conservation, the levels used.
* ``sedov_2d``, ``sedov_3d``: the Sedov-Taylor blast to its t_end: shock radius (where
  the binned radial velocity falls through half its peak) of both runs and against the
  similarity solution, and the peak binned density.
* ``evrard``: the Evrard collapse (tree gravity, fixed softening 0.05) to t = 1.2:
  energy drift and the energies at the end.

For each: particle updates (sum over steps of the particles advanced), wall time (both
runs in this process, each case after a short untimed step of both, so that the kernels
are compiled), steps (global) or blocks and sync points (individual).

Run: ``python benchmarks/individual_timesteps.py [--quick] [case ...]`` (named cases are
rerun into the existing results); writes ``docs/benchmarks/individual_timesteps.json``.
"""
import json
import os
import pathlib
import sys
import time

import numba
import numpy as np

import gsph
from gsph.analytic import sedov_xi0
from gsph.compare import front_radius, radial_profile

OUT = pathlib.Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / \
    "individual_timesteps.json"


def shock(sim, dim):
    """Shock radius (v_r through half its peak) and peak binned density."""
    c, prof = radial_profile(sim.snapshot(), dim, np.linspace(0.0, 0.5, 101))
    return (front_radius(c, prof["v_r"], 0.5 * np.nanmax(prof["v_r"])),
            float(np.nanmax(prof["rho"])))


def run_case(name, scene, t_end, **options):
    """Both runs of one case: a dict of results per mode (after a short step of each, so
    that no kernel compiles inside a timed run)."""
    for mode in ("global", "individual"):
        gsph.Simulation(scene, timesteps=mode, **options).step(dt=1e-3 * t_end)
    out = {}
    for mode in ("global", "individual"):
        sim = gsph.Simulation(scene, timesteps=mode, **options)
        start = time.perf_counter()
        sim.run(t_end, progress=True)
        wall = time.perf_counter() - start
        d = sim.diagnostics()
        e = d["E_tot"].values
        res = dict(wall_s=wall, particle_updates=int(sim.particle_updates),
                   steps=int(sim.step_count),
                   max_rel_energy_error=float(np.max(np.abs(e / e[0] - 1.0))),
                   max_abs_momentum=float(np.abs(d["momentum"].values).max()),
                   E_th_end=float(d["E_th"].values[-1]),
                   E_kin_end=float(d["E_kin"].values[-1]))
        if mode == "individual":
            tl = sim._timeline
            res.update(sync_points=tl.sync_points, wakeups=tl.wakeups,
                       finest_level_last_block=tl.finest_level)
        ref = scene.reference or {}
        if ref.get("kind") == "sedov":
            dim = scene.dim
            res["shock_radius"], res["peak_rho"] = shock(sim, dim)
            res["shock_radius_exact"] = sedov_xi0(ref["gamma"], dim) * (
                ref["energy"] * t_end ** 2 / ref["rho0"]) ** (1.0 / (dim + 2))
        out[mode] = res
        print(name, mode, res, flush=True)
    g, i = out["global"], out["individual"]
    out["updates_ratio"] = g["particle_updates"] / i["particle_updates"]
    out["wall_ratio"] = g["wall_s"] / i["wall_s"]
    if "shock_radius" in g:
        out["shock_radius_rel_diff"] = i["shock_radius"] / g["shock_radius"] - 1.0
    return out


def main(quick=False, only=()):
    n2, n3, ne = (32, 16, 500) if quick else (64, 24, 1000)
    cases = {
        "hot_spot": (gsph.problems.sedov(n=n2, dim=2, p0=0.01), 0.05, {}),
        "sedov_2d": (gsph.problems.sedov(n=n2, dim=2), 0.1, {}),
        "sedov_3d": (gsph.problems.sedov(n=n3, dim=3), 0.05, {}),
        # to t = 1.2: at N = 1000 both time loops stop near t = 1.35 (u < 0 at the edge)
        "evrard": (gsph.problems.evrard(n=ne), 1.2,
                   {"gravity": gsph.gravity.Tree(softening=0.05)}),
    }
    results = json.loads(OUT.read_text()) if only and OUT.exists() else {}
    results["numba_threads"] = numba.get_num_threads()
    results["source"] = ("benchmarks/individual_timesteps.py: global and individual runs of "
                         "a case back to back in one process; load average at the start "
                         f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for name, (scene, t_end, options) in cases.items():
        if only and name not in only:
            continue
        results[name] = dict(n_particles=scene.particles.n, t_end=t_end,
                             **run_case(name, scene, t_end, **options))
        OUT.write_text(json.dumps(results, indent=1))
    print("wrote", OUT)


if __name__ == "__main__":
    main(quick="--quick" in sys.argv, only=[a for a in sys.argv[1:] if not a.startswith("-")])
