"""Sedov-Taylor and Noh: the analytic solutions and short runs against them."""
import math

import numpy as np
import pytest

import gsph
from conftest import run_checked
from gsph.analytic import noh, sedov, sedov_xi0


@pytest.mark.parametrize("gamma,dim,xi0", [(1.4, 3, 1.0328), (5 / 3, 3, 1.1517),
                                           (1.4, 2, 1.0040), (5 / 3, 2, 1.1538)])
def test_sedov_constant_matches_the_similarity_integration(gamma, dim, xi0):
    # values of formulation §7 (integrated independently, 5 significant digits)
    assert sedov_xi0(gamma, dim) == pytest.approx(xi0, rel=1e-4)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("gamma", [1.4, 5 / 3])
def test_sedov_profile_holds_the_blast_energy_and_jump(dim, gamma):
    t, energy, rho0 = 0.05, 2.0, 1.5
    rs = sedov([0.0], t, energy, rho0, gamma, dim)["r_shock"]
    r = np.linspace(0.0, rs, 400001)[:-1] + rs / 800000
    s = sedov(r, t, energy, rho0, gamma, dim)
    shell = {1: 2.0, 2: 2 * math.pi * r, 3: 4 * math.pi * r**2}[dim]
    e = np.sum((0.5 * s["rho"] * s["v"] ** 2 + s["p"] / (gamma - 1)) * shell) * (rs / 400000)
    assert e == pytest.approx(energy, rel=2e-3)
    m = np.sum(s["rho"] * shell) * (rs / 400000)
    m0 = rho0 * {1: 2 * rs, 2: math.pi * rs**2, 3: 4 / 3 * math.pi * rs**3}[dim]
    assert m == pytest.approx(m0, rel=2e-3)  # the swept-up mass is all inside the shock
    just = sedov([rs * (1 - 1e-9)], t, energy, rho0, gamma, dim)
    assert just["rho"][0] == pytest.approx(rho0 * (gamma + 1) / (gamma - 1), rel=1e-6)
    out = sedov([rs * 1.01], t, energy, rho0, gamma, dim)
    assert out["rho"][0] == rho0 and out["p"][0] == 0.0


def test_noh_solution():
    s = noh([0.1, 0.3, 0.5], t=0.6, dim=3)
    assert s["r_shock"] == pytest.approx(0.2)
    assert s["rho"][0] == pytest.approx(64.0)
    assert s["rho"][1] == pytest.approx((1 + 0.6 / 0.3) ** 2)
    assert s["p"][0] == pytest.approx(2 / 3 * 64 * 0.5)
    assert s["v"][2] == -1.0
    with pytest.raises(ValueError):
        noh([0.1], t=0.1, dim=4)


def test_sedov_2d_run_is_stable_and_finds_the_shock():
    sim, ds = run_checked(gsph.problems.sedov(n=32, dim=2))
    r = np.linalg.norm(ds["x"].values[:, :2], axis=1)
    edges = np.linspace(0, 0.5, 14)  # bins of about 1.2 lattice spacings
    idx = np.digitize(r, edges) - 1
    prof = np.array([ds["rho"].values[idx == k].mean() if np.any(idx == k) else 0.0
                     for k in range(13)])
    r_peak = 0.5 * (edges[:-1] + edges[1:])[np.argmax(prof)]
    rs = gsph.analytic.sedov([0.0], sim.time, 1.0, 1.0, 5 / 3, 2)["r_shock"]
    # 32^2 particles smear the shock over ~2 spacings (0.06): the density peak sits
    # within 0.05 behind the exact shock
    assert rs - 0.05 < r_peak <= rs + 0.01


def test_cold_neighbours_of_a_hot_spot_survive_the_first_step():
    """A kernel-size hot spot in gas 1e8 times colder: the full CFL step would push the cold
    neighbours past v* (u < 0); the step is halved until every u stays positive."""
    scene = gsph.problems.sedov(n=24, dim=2, p0=1e-8)
    sim = gsph.Simulation(scene)
    cfl_dt = sim.timestep()
    sim.run(0.01, progress=False)
    d = sim.diagnostics()
    assert d["dt"].values[1] < cfl_dt  # the first step was shortened
    assert np.all(sim.u > 0)
    e = d["E_tot"].values
    assert np.max(np.abs(e / e[0] - 1)) < 1e-12


def _gresho_l1(n, order):
    from gsph.problems.blasts import gresho_velocity
    sim, _ = run_checked(gsph.problems.gresho(n=n), hydro=gsph.hydro.Godunov(order=order))
    x = sim.pos[:, :2]
    r = np.linalg.norm(x, axis=1)
    vphi = (x[:, 0] * sim.vel[:, 1] - x[:, 1] * sim.vel[:, 0]) / np.maximum(r, 1e-300)
    sel = r < 0.45
    return float(np.mean(np.abs(vphi[sel] - gresho_velocity(r[sel]))))


def test_gresho_vortex_converges_and_order_2_beats_order_1():
    # measured at t = 1: order 1, 32^2: 0.327; order 2: 0.218 (32^2), 0.138 (64^2)
    e1 = _gresho_l1(32, 1)
    e2 = _gresho_l1(32, 2)
    e2_fine = _gresho_l1(48, 2)
    assert e2 < 0.3 and e2 < e1
    assert e2_fine < e2
