"""Evrard (1988) adiabatic collapse: energies over t in [0, 3] with self-gravity.

M = R = G = 1, rho = 1/(2 pi r), u = 0.05, gamma = 5/3 (gsph.problems.evrard), Godunov
SPH with the Barnes-Hut tree. Writes docs/gravity/evrard_energies.png and
docs/gravity/evrard.json (energies over time, total-energy drift, steps, wall time).

    python benchmarks/evrard.py [N] [order] [softening|adaptive]
    python benchmarks/evrard.py --plot      # redraw the figure from evrard.json
    python benchmarks/evrard.py --plot docs/gravity/evrard.json docs/gravity/evrard_n10000.json

The last form draws the given results on one figure with the 1D Lagrangian reference
(benchmarks/evrard_reference.py, dashed), docs/gravity/evrard_vs_reference.png, and prints
their peak energies and times against the reference's.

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

sys.path.insert(0, str(Path(__file__).resolve().parent))
from evrard_reference import load_reference  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "docs" / "gravity"
ENERGIES = (("E_kin", "kinetic"), ("E_th", "thermal"), ("E_pot", "potential"),
            ("E_tot", "total"))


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
    res["peaks"] = peaks(res)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "evrard.json").write_text(json.dumps(res, indent=1) + "\n")
    plot(res)
    print({k: v for k, v in res.items() if not isinstance(v, list)})


def plot(res):
    """The energies of a result of :func:`main` (or of docs/gravity/evrard.json)."""
    plt = _pyplot(OUT)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for key, label in ENERGIES:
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


def peaks(res):
    """Max E_th, max E_kin and min E_pot of a result and their times (at its samples)."""
    t = np.asarray(res["time"])
    out = {}
    for key, name, pick in (("E_th", "E_th_max", np.argmax), ("E_kin", "E_kin_max", np.argmax),
                            ("E_pot", "E_pot_min", np.argmin)):
        i = int(pick(res[key]))
        out[name], out["t_" + name] = float(res[key][i]), float(t[i])
    return out


def _label(res):
    soft = "h" if res["softening"] is None else f"{res['softening']:g}"
    return f"3D, N = {res['n_particles']}, order {res['order']}, softening {soft}"


def compare(paths, reference=None, path=OUT / "evrard_vs_reference.png"):
    """Results of :func:`main` (JSON files) on one figure with the 1D reference, dashed.

    Prints a table of the peak energies and their times of every run and of the reference
    (:func:`evrard_reference.load_reference`, from ``reference`` if given) with the relative
    difference of each run's E_th peak from the reference's; returns the table's rows. A
    run's peaks are at its samples (0.011 apart in docs/gravity/evrard.json: the
    reference's E_th peak sampled there reads 0.06% low), the reference's at its steps.
    """
    runs = sorted((json.loads(Path(p).read_text()) for p in paths),
                  key=lambda res: res["n_particles"])
    ref = load_reference(reference)
    plt = _pyplot(path)
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, len(runs)))
    for ax, (key, label) in zip(axes.ravel(), ENERGIES):
        for res, colour in zip(runs, colours):
            ax.plot(res["time"], res[key], color=colour, lw=1.4, label=_label(res))
        ax.plot(ref["time"], ref[key], "k--", lw=1.2,
                label=f"1D reference, {ref['n_shells']} shells")
        ax.set(ylabel=f"{key} ({label})")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set(xlabel="t")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Evrard collapse: gsph 3D against the 1D Lagrangian reference")
    _finish(fig, plt, path)

    rows = [dict(run=f"1D reference, {ref['n_shells']} shells", **ref["peaks"], dE_th=0.0)]
    for res in runs:
        row = peaks(res)
        rows.append(dict(run=_label(res), **row,
                         dE_th=row["E_th_max"] / ref["peaks"]["E_th_max"] - 1.0))
    print(f"{'run':44s} {'E_th max':>8s} {'t':>6s} {'dE_th':>7s} {'E_kin max':>9s} {'t':>6s} "
          f"{'E_pot min':>9s} {'t':>6s}")
    for row in rows:
        print(f"{row['run']:44s} {row['E_th_max']:8.4f} {row['t_E_th_max']:6.3f} "
              f"{row['dE_th']:+7.1%} {row['E_kin_max']:9.4f} {row['t_E_kin_max']:6.3f} "
              f"{row['E_pot_min']:9.4f} {row['t_E_pot_min']:6.3f}")
    return rows


if __name__ == "__main__":
    args = sys.argv[1:]
    if args == ["--plot"]:  # redraw from the recorded result
        plot(json.loads((OUT / "evrard.json").read_text()))
        sys.exit()
    if args[:1] == ["--plot"]:  # the given results against the 1D reference
        compare(args[1:])
        sys.exit()
    soft = None if len(args) > 2 and args[2] == "adaptive" else (
        float(args[2]) if len(args) > 2 else 0.05)
    main(n=int(args[0]) if args else 4000, order=int(args[1]) if len(args) > 1 else 1,
         softening=soft)
