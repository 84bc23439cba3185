"""The Evrard collapse with the adaptive softening (softening = h, the seed's eq. 55).

For each kernel (Gaussian, Wendland C4, given explicitly) and each set-up

* ``default``: ``Tree()``, the force of I02 (no dh/dx terms, no grad-h terms);
* ``dh_terms``: ``Tree(dh_terms=True)`` (Price & Monaghan 2007's softening terms);
* ``grad_h``: ``Godunov(grad_h=True)`` with ``Tree(dh_terms=True)``;
* ``grad_h_floor``: the same with ``Tree(dh_terms=True, softening_min=0.01)``;
* ``kernel_split``: ``Godunov(energy_split="kernel")`` with ``Tree(dh_terms=True)``;
* ``grad_h_kernel_split``: ``Godunov(grad_h=True, energy_split="kernel")`` with
  ``Tree(dh_terms=True)``,

``gsph.problems.evrard(n)`` runs from t = 0 towards 3 without the run guards (they would
stop it; the failures are recorded instead): at every step |E - E0| / |E0| (E with
E_pot) and the smallest h, and at the end why it stopped. A run stops at t = 3, at a
SimulationError (u <= 0 after the step halvings), where |dE/E0| > 0.5 or h < 1e-6 (a
runaway), or after ``--wall`` seconds.

Run: ``python benchmarks/evrard_adaptive.py [--n 1000] [--wall 1800] [case ...]`` (cases
as ``kernel:setup``, e.g. ``wendland4:grad_h``; named cases are rerun into the existing
results); writes ``docs/benchmarks/evrard_adaptive.json`` and ``evrard_adaptive.png``
(dE(t) of every run).
"""
import argparse
import json
import pathlib
import tempfile
import time

import numpy as np

import gsph
from gsph.simulation import SimulationError

OUT = pathlib.Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / "evrard_adaptive"
KERNELS = {"gaussian": gsph.kernels.Gaussian, "wendland4": gsph.kernels.WendlandC4}
DH = dict(dh_terms=True)
SETUPS = {"default": ({}, {}), "dh_terms": ({}, DH), "grad_h": (dict(grad_h=True), DH),
          "grad_h_floor": (dict(grad_h=True), dict(DH, softening_min=0.01)),
          "kernel_split": (dict(energy_split="kernel"), DH),
          "grad_h_kernel_split": (dict(grad_h=True, energy_split="kernel"), DH)}
T_END = 3.0


def energies(sim):
    m = sim.mass
    return (0.5 * float(np.sum(m * np.einsum("ij,ij->i", sim.vel, sim.vel))),
            float(np.sum(m * sim.u)), 0.5 * float(np.sum(m * sim._g_phi)))


def run(kernel, setup, n, wall):
    """One run: its dE(t), h_min(t), energies and the reason it stopped."""
    scheme, tree = SETUPS[setup]
    sim = gsph.Simulation(gsph.problems.evrard(n=n),
                          hydro=gsph.hydro.Godunov(kernel=KERNELS[kernel](), **scheme),
                          gravity=gsph.gravity.Tree(**tree))
    e0 = sum(energies(sim))
    rows, stop = [], f"reached t = {T_END}"
    start = time.perf_counter()
    failed = pathlib.Path(tempfile.mkdtemp()) / "failed.chk"  # run() keeps the last state
    while sim.time < T_END:
        try:
            sim.run(min(T_END, sim.time + sim.timestep()), progress=False, energy_tol=None,
                    h_min=0, checkpoint_path=failed)
        except SimulationError as err:
            stop = f"SimulationError at t = {sim.time:.4f}: {str(err).split(';')[0]}"
            break
        ek, et, ep = energies(sim)
        rows.append((sim.time, (ek + et + ep - e0) / abs(e0), float(sim.h.min()), ek, et, ep))
        if abs(rows[-1][1]) > 0.5 or sim.h.min() < 1e-6:
            stop = f"runaway at t = {sim.time:.4f} (dE/E0 {rows[-1][1]:.2e}, h_min " \
                   f"{sim.h.min():.2e})"
            break
        if time.perf_counter() - start > wall:
            stop = f"wall limit at t = {sim.time:.4f}"
            break
    t, de = np.array([r[0] for r in rows]), np.abs([r[1] for r in rows])

    def first_above(tol):
        k = np.flatnonzero(de > tol)
        return float(t[k[0]]) if len(k) else None

    print(f"{kernel}:{setup} n={n}: {stop}; max |dE/E0| {de.max():.2e}, above 1e-3 from "
          f"t = {first_above(1e-3)}, 1e-2 from {first_above(1e-2)} "
          f"({time.perf_counter() - start:.0f} s)", flush=True)
    return dict(n=len(sim.pos), stop=stop, t_end=float(sim.time), steps=int(sim.step_count),
                wall_s=time.perf_counter() - start, max_abs_dE=float(de.max()),
                t_dE_above_1e3=first_above(1e-3), t_dE_above_1e2=first_above(1e-2),
                t=t.tolist(), dE=[r[1] for r in rows], h_min=[r[2] for r in rows],
                E_kin=[r[3] for r in rows], E_th=[r[4] for r in rows],
                E_pot=[r[5] for r in rows])


def plot(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for col, kernel in enumerate(KERNELS):
        n = None
        for setup in SETUPS:
            r = results.get(f"{kernel}:{setup}")
            if r is None:
                continue
            n = r["n"]
            line, = axes[0, col].semilogy(r["t"], np.maximum(np.abs(r["dE"]), 1e-8),
                                          label=f"{setup} (to t = {r['t_end']:.2f})")
            axes[1, col].semilogy(r["t"], r["h_min"], color=line.get_color())
        axes[0, col].axhline(1e-3, color="k", lw=0.7, ls="--")
        axes[0, col].set_title(f"Evrard N = {n}, {kernel}")
        axes[0, col].set_ylabel("|E - E0| / |E0|")
        axes[0, col].set_ylim(1e-7, 1)
        axes[0, col].legend(fontsize=8)
        axes[1, col].set_ylabel("smallest h")
        axes[1, col].set_xlabel("t")
        axes[1, col].set_xlim(0, T_END)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cases", nargs="*", help="kernel:setup (default: all)")
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--wall", type=float, default=1800.0, help="seconds per run at most")
    args = ap.parse_args()
    path = OUT.with_suffix(".json")
    cases = args.cases or [f"{k}:{s}" for k in KERNELS for s in SETUPS]
    results = {}
    for case in cases:
        kernel, setup = case.split(":")
        result = run(kernel, setup, args.n, args.wall)
        # named cases go into the results there are (read again: another run may add)
        results = json.loads(path.read_text()) if args.cases and path.exists() else results
        results[case] = result
        path.write_text(json.dumps(results, indent=1))
    plot(results, OUT.with_suffix(".png"))


if __name__ == "__main__":
    main()
