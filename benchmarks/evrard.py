"""Evrard (1988) adiabatic collapse: energies over t in [0, 3] with self-gravity.

M = R = G = 1, rho = 1/(2 pi r), u = 0.05, gamma = 5/3 (gsph.problems.evrard), Godunov
SPH with the Barnes-Hut tree. Writes docs/gravity/evrard_energies.png and
docs/gravity/evrard.json (energies over time, total-energy drift, steps, wall time).

    python benchmarks/evrard.py [N] [order] [softening|adaptive]
    python benchmarks/evrard.py --plot      # redraw the figure from evrard.json

Defaults: N = 4000, order 1, fixed softening 0.05 (docs/gravity.rst, "Known limits",
says why the adaptive softening is not used here). The figure on the gravity page is
``python benchmarks/evrard.py 20000 2 0.05``.
"""
import json
import sys
import time
from pathlib import Path

import numpy as np

import gsph
from gsph.plotting import _finish, _pyplot

OUT = Path(__file__).resolve().parents[1] / "docs" / "gravity"


def main(n=4000, order=1, softening=0.05, t_end=3.0):
    scene = gsph.problems.evrard(n=n)
    sim = gsph.Simulation(scene, hydro=gsph.hydro.Godunov(order=order),
                          gravity=gsph.gravity.Tree(softening=softening))
    start = time.perf_counter()
    sim.run(t_end, progress=True)
    wall = time.perf_counter() - start
    d = sim.diagnostics()
    t = d["time"].values
    e_tot = d["E_tot"].values
    drift = float(np.max(np.abs(e_tot / e_tot[0] - 1.0)))
    keep = np.unique(np.searchsorted(t, np.linspace(0.0, t_end, 301)).clip(0, len(t) - 1))
    res = dict(n_particles=scene.particles.n, order=order, softening=softening, t_end=t_end,
               steps=sim.step_count, wall_s=wall, max_rel_energy_drift=drift,
               final_rel_energy_drift=float(e_tot[-1] / e_tot[0] - 1.0),
               time=t[keep].tolist(),
               **{k: d[k].values[keep].tolist() for k in ("E_kin", "E_th", "E_pot", "E_tot")})
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "evrard.json").write_text(json.dumps(res, indent=1) + "\n")
    plot(res)
    print({k: v for k, v in res.items() if not isinstance(v, list)})


def plot(res):
    """The energies of a result of :func:`main` (or of docs/gravity/evrard.json)."""
    plt = _pyplot(OUT)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for key, label in (("E_kin", "kinetic"), ("E_th", "thermal"), ("E_pot", "potential"),
                       ("E_tot", "total")):
        ax.plot(res["time"], res[key], label=label, lw=2 if key == "E_tot" else 1.2)
    soft = ("adaptive (h)" if res["softening"] is None
            else f"fixed {res['softening']:g}")
    ax.set(xlabel="t", ylabel="energy",
           title=f"Evrard collapse, N = {res['n_particles']}, Godunov order {res['order']}, "
                 f"softening {soft}\nmax |E_tot/E_tot(0) - 1| = "
                 f"{res['max_rel_energy_drift']:.1e} over t = 0 ... {res['t_end']:g}")
    ax.grid(alpha=0.3)
    ax.legend()
    _finish(fig, plt, OUT / "evrard_energies.png")


if __name__ == "__main__":
    args = sys.argv[1:]
    if args == ["--plot"]:  # redraw from the recorded result
        plot(json.loads((OUT / "evrard.json").read_text()))
        sys.exit()
    soft = None if len(args) > 2 and args[2] == "adaptive" else (
        float(args[2]) if len(args) > 2 else 0.05)
    main(n=int(args[0]) if args else 4000, order=int(args[1]) if len(args) > 1 else 1,
         softening=soft)
