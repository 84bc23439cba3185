"""Kelvin-Helmholtz validation run (McNally, Lyra & Passy 2012): growth of the seeded
mode against the linear rate of the scene's smoothed, compressible shear layer.

    python benchmarks/validation_kh.py [n]

writes docs/validation/kelvin_helmholtz.png (density at t_end),
kelvin_helmholtz_growth.png (mode amplitude against t with the linear rate) and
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
from gsph.problems.instabilities import kh_mode_amplitude

OUT = Path(__file__).resolve().parents[1] / "docs" / "validation"

#: Defaults: n = 128 (N = 24 663, 1368 steps) took 526 s to t = 2 on one (shared) core;
#: measured sigma = 1.60 over the fit window against the linear 2.82.
KH_OPTS = dict(n=128, t_end=2.0, dt_out=0.02, fit_window=(0.5, 1.2))


def kh_history(sim, t_end, dt_out):
    """Step ``sim`` to ``t_end``, recording (t, mode amplitude) at the first step past
    every multiple of ``dt_out`` (volumes m/rho from the step's own density)."""
    t, amp = [], []
    next_out = sim.time
    while True:
        if sim.time >= next_out - 1e-12 or sim.time >= t_end * (1 - 1e-14):
            ds = sim.snapshot()
            t.append(sim.time)
            amp.append(kh_mode_amplitude(ds["x"].values, ds["v"].values,
                                         ds["m"].values / ds["rho"].values))
            while next_out <= sim.time + 1e-12:
                next_out += dt_out
        if sim.time >= t_end * (1 - 1e-14):
            break
        sim.step(min(sim.timestep(), t_end - sim.time))
    return np.array(t), np.array(amp)


def fit_growth(t, amp, window):
    """Least-squares slope of ln(amplitude) against t over ``window`` = (t0, t1)."""
    sel = (t >= window[0]) & (t <= window[1])
    slope, icept = np.polyfit(t[sel], np.log(amp[sel]), 1)
    return float(slope), float(icept)


def run_kelvin_helmholtz(opts=None):
    """Run the scene (``KH_OPTS`` updated by ``opts``), fit sigma over ``fit_window``,
    draw both figures and return the result dict."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    o = dict(KH_OPTS, **(opts or {}))
    scene = gsph.problems.kelvin_helmholtz(n=o["n"], t_end=o["t_end"])
    ref = scene.reference
    sim = gsph.Simulation(scene)
    t0 = time.perf_counter()
    t, amp = kh_history(sim, o["t_end"], o["dt_out"])
    wall = time.perf_counter() - t0
    ds = sim.snapshot()
    d = sim.diagnostics()
    sigma_lin = kh_growth_rate(delta=ref["delta"], rho_light=ref["rho_light"],
                               rho_dense=ref["rho_dense"], pressure=ref["pressure"],
                               gamma=ref["gamma"])
    sigma, icept = fit_growth(t, amp, o["fit_window"])
    res = dict(problem="kelvin_helmholtz", n=o["n"], n_particles=scene.particles.n,
               steps=sim.step_count, wall_s=wall, t_end=sim.time,
               fit_window=list(o["fit_window"]), sigma_measured=sigma,
               sigma_linear=sigma_lin, sigma_ratio=sigma / sigma_lin,
               sigma_sharp_incompressible=kh_sharp_growth_rate(ref["k"], 1.0, 1.0, 2.0),
               amplitude_t0=float(amp[0]), amplitude_max=float(amp.max()),
               t_amplitude_max=float(t[np.argmax(amp)]),
               energy_drift=float(np.max(np.abs(d["E_tot"] / d["E_tot"][0] - 1))),
               rho_min=float(ds["rho"].min()), u_min=float(ds["u"].min()),
               history={"t": t.round(6).tolist(), "amplitude": amp.tolist()})

    OUT.mkdir(parents=True, exist_ok=True)
    x = ds["x"].values
    fig, ax = plt.subplots(figsize=(6, 5.4))
    sc = ax.scatter(x[:, 0], x[:, 1], c=ds["rho"].values, s=4.0 * (128 / o["n"]) ** 2,
                    cmap="viridis", vmin=0.9, vmax=2.1, linewidths=0, rasterized=True)
    ax.set(xlim=(0, 1), ylim=(0, 1), aspect="equal", xlabel="x", ylabel="y",
           title=f"Kelvin-Helmholtz, N = {scene.particles.n}, t = {sim.time:g}")
    fig.colorbar(sc, ax=ax, label=r"$\rho$", shrink=0.85)
    fig.tight_layout()
    fig.savefig(OUT / "kelvin_helmholtz.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogy(t, amp, "C3-", label=f"gsph, n = {o['n']}")
    w0, w1 = o["fit_window"]
    tt = np.linspace(w0, w1, 50)
    ax.semilogy(tt, np.exp(icept + sigma * tt), "k--",
                label=rf"fit over t in [{w0:g}, {w1:g}]: $\sigma$ = {sigma:.2f}")
    a0 = np.exp(icept + sigma * w0)
    tl = np.linspace(0, o["t_end"], 100)
    ax.semilogy(tl, a0 * np.exp(sigma_lin * (tl - w0)), "C0:",
                label=rf"linear theory $\sigma$ = {sigma_lin:.2f}")
    ax.set(xlabel="t", ylabel="mode amplitude M", ylim=(0.5 * amp.min(), 2 * amp.max()),
           title="Kelvin-Helmholtz mode growth (McNally et al. 2012 measure)")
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
    r.pop("history")
    print(json.dumps(r, indent=1))
