"""Kelvin-Helmholtz validation run (McNally, Lyra & Passy 2012): growth of the seeded
mode against the linear rate of the scene's smoothed, compressible shear layer.

    python benchmarks/validation_kh.py [n]

writes docs/validation/kelvin_helmholtz.png (density maps at t_end, both predictors),
kelvin_helmholtz_growth.png (mode amplitudes against t with the linear rate) and
kelvin_helmholtz.json (the result dict, with the amplitude history);
``run_kelvin_helmholtz(opts)`` is the function validation.py calls.
"""
import json
import sys
import time
from pathlib import Path

import numpy as np

import gsph
from gsph.analytic import kh_growth_rate, kh_sharp_growth_rate
from gsph.problems.instabilities import fit_growth_rate, kh_amplitude_history

OUT = Path(__file__).resolve().parents[1] / "docs" / "validation"

#: Defaults: n = 128 (N = 24 663, 1368 steps) took 526 s to t = 2 on one (shared) core;
#: measured sigma = 1.60 over the fit window against the linear 2.82.
KH_OPTS = dict(n=128, t_end=2.0, dt_out=0.02, fit_window=(0.5, 1.2))


PREDICTORS = ("characteristic", "hancock")


def _run(o, predictor):
    """One run with the given second-order states; returns (result dict, snapshot)."""
    scene = gsph.problems.kelvin_helmholtz(n=o["n"], t_end=o["t_end"])
    sim = gsph.Simulation(scene, hydro=gsph.hydro.Godunov(predictor=predictor))
    t0 = time.perf_counter()
    t, amp = kh_amplitude_history(sim, o["t_end"], o["dt_out"])
    wall = time.perf_counter() - t0
    ds = sim.snapshot()
    d = sim.diagnostics()
    sigma, icept = fit_growth_rate(t, amp, o["fit_window"])
    return dict(predictor=predictor, n_particles=scene.particles.n, steps=sim.step_count,
                wall_s=wall, sigma_measured=sigma, fit_intercept=icept,
                amplitude_max=float(amp.max()), t_amplitude_max=float(t[np.argmax(amp)]),
                energy_drift=float(np.max(np.abs(d["E_tot"] / d["E_tot"][0] - 1))),
                rho_min=float(ds["rho"].min()), u_min=float(ds["u"].min()),
                history={"t": t.round(6).tolist(), "amplitude": amp.tolist()}), ds, scene


def run_kelvin_helmholtz(opts=None):
    """Run the scene (``KH_OPTS`` updated by ``opts``) with both second-order predictors
    of :class:`gsph.hydro.Godunov`, fit sigma over ``fit_window``, draw the density maps
    and the growth curves; return the result dict (the default scheme's numbers at the top
    level, both runs under ``"runs"``)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    o = dict(KH_OPTS, **(opts or {}))
    runs, snaps = {}, {}
    for predictor in PREDICTORS:
        runs[predictor], snaps[predictor], scene = _run(o, predictor)
    ref = scene.reference
    sigma_lin = kh_growth_rate(delta=ref["delta"], rho_light=ref["rho_light"],
                               rho_dense=ref["rho_dense"], pressure=ref["pressure"],
                               gamma=ref["gamma"])
    base = runs["characteristic"]
    res = dict(problem="kelvin_helmholtz", n=o["n"], n_particles=base["n_particles"],
               steps=base["steps"], wall_s=base["wall_s"], t_end=o["t_end"],
               fit_window=list(o["fit_window"]), sigma_linear=sigma_lin,
               sigma_measured=base["sigma_measured"],
               sigma_ratio=base["sigma_measured"] / sigma_lin,
               sigma_hancock=runs["hancock"]["sigma_measured"],
               sigma_ratio_hancock=runs["hancock"]["sigma_measured"] / sigma_lin,
               sigma_sharp_incompressible=kh_sharp_growth_rate(ref["k"], 1.0, 1.0, 2.0),
               energy_drift=max(r["energy_drift"] for r in runs.values()), runs=runs)

    OUT.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
    for ax, predictor in zip(axes, PREDICTORS):
        ds = snaps[predictor]
        x = ds["x"].values
        sc = ax.scatter(x[:, 0], x[:, 1], c=ds["rho"].values, s=6.0 * (128 / o["n"]) ** 2,
                        cmap="viridis", vmin=0.9, vmax=2.1, linewidths=0, rasterized=True)
        ax.set(xlim=(0, 1), ylim=(0, 1), aspect="equal", xlabel="x", ylabel="y",
               title=f'predictor="{predictor}", t = {o["t_end"]:g}')
    fig.colorbar(sc, ax=axes, label=r"$\rho$", shrink=0.85)
    fig.suptitle(f"Kelvin-Helmholtz, N = {base['n_particles']}")
    fig.savefig(OUT / "kelvin_helmholtz.png", dpi=100)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    w0, w1 = o["fit_window"]
    tt = np.linspace(w0, w1, 50)
    for color, predictor in zip(("C3", "C2"), PREDICTORS):
        r = runs[predictor]
        t, amp = np.array(r["history"]["t"]), np.array(r["history"]["amplitude"])
        ax.semilogy(t, amp, "-", color=color, label=f'predictor="{predictor}"')
        ax.semilogy(tt, np.exp(r["fit_intercept"] + r["sigma_measured"] * tt), "k--", lw=0.8)
        ax.annotate(rf"$\sigma$ = {r['sigma_measured']:.2f}", (w1, np.exp(
            r["fit_intercept"] + r["sigma_measured"] * w1)), color=color, fontsize=8)
    r = runs["hancock"]
    a0 = np.exp(r["fit_intercept"] + r["sigma_measured"] * w0)
    tl = np.linspace(0, o["t_end"], 100)
    ax.semilogy(tl, a0 * np.exp(sigma_lin * (tl - w0)), "C0:",
                label=rf"linear theory $\sigma$ = {sigma_lin:.2f}")
    ax.set(xlabel="t", ylabel="mode amplitude M", ylim=(3e-3, 0.2),
           title=f"Kelvin-Helmholtz mode growth, n = {o['n']} (fit over t in [{w0:g}, {w1:g}])")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / "kelvin_helmholtz_growth.png", dpi=110)
    plt.close(fig)
    return res


if __name__ == "__main__":
    opts = {"n": int(sys.argv[1])} if len(sys.argv) > 1 else {}
    r = run_kelvin_helmholtz(opts)
    (OUT / "kelvin_helmholtz.json").write_text(json.dumps(r, indent=1))
    print(json.dumps({k: v for k, v in r.items() if k != "runs"}, indent=1))
