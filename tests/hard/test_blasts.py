"""Sedov-Taylor and Noh runs against their similarity solutions, and the Gresho vortex.

Every run goes through ``run_checked`` (u > 0 and finite after every step, 1D particles
keep their order, energy conserved to round-off). The shock of a blast is measured where
the binned radial velocity falls through half its peak (the density peak of a smoothed
shell lies a smoothing length behind the shock); that of the Noh problem where v_r rises
through -1/2.
"""
import numpy as np
import pytest

import gsph
from conftest import run_checked
from gsph.compare import front_radius, radial_profile

SOLVERS = ["exact", "hllc", "two_shock"]


def _blast(scene, hydro):
    """Run; return (radial bin centres, profile, exact shock radius, snapshot)."""
    sim, ds = run_checked(scene, hydro=hydro)
    ref = scene.reference
    if ref["kind"] == "sedov":
        rs = gsph.analytic.sedov([0.0], sim.time, ref["energy"], ref["rho0"], ref["gamma"],
                                 ref["dim"])["r_shock"]
    else:
        rs = gsph.analytic.noh([0.0], sim.time, ref["dim"], ref["gamma"])["r_shock"]
    c, prof = radial_profile(ds, ref["dim"], np.linspace(0.0, 1.5 * rs, 31))
    return c, prof, rs, ds


# measured shock radius / exact - 1 (order 1 / order 2): 1D n=200 -0.6% / +0.3% (HLLC
# -1.0% / +0.1%), 2D 32^2 +0.1% / +0.2%, 3D 20^3 +0.3% / -0.2%; binned density peak 1D
# 3.35 / 3.18 (exact 4: the kernel smooths the spike)
@pytest.mark.parametrize("riemann", SOLVERS)
@pytest.mark.parametrize("order", [1, 2])
def test_sedov_1d(order, riemann):
    c, prof, rs, _ = _blast(gsph.problems.sedov(n=200, dim=1),
                            gsph.hydro.Godunov(order=order, riemann=riemann))
    assert abs(front_radius(c, prof["v_r"], 0.5 * np.nanmax(prof["v_r"])) / rs - 1) < 0.02
    assert 2.8 < np.nanmax(prof["rho"]) < 4.0


@pytest.mark.parametrize("dim,n", [(2, 32), (3, 20)])
@pytest.mark.parametrize("order", [1, 2])
def test_sedov_2d_3d_shock_radius(dim, n, order):
    c, prof, rs, _ = _blast(gsph.problems.sedov(n=n, dim=dim), gsph.hydro.Godunov(order=order))
    assert abs(front_radius(c, prof["v_r"], 0.5 * np.nanmax(prof["v_r"])) / rs - 1) < 0.03
    # the density peak: a lattice spacing or two behind the shock, compressed at least 1.3x
    k = np.nanargmax(prof["rho"])
    assert rs - 2.5 / n < c[k] < rs and np.nanmax(prof["rho"]) > 1.3


# measured post-shock density (median over 0.3-0.8 r_s) and shock radius / exact - 1: 1D
# n=200: 4.00, +0.1% for every order and solver
@pytest.mark.parametrize("riemann", SOLVERS)
@pytest.mark.parametrize("order", [1, 2])
def test_noh_1d(order, riemann):
    c, prof, rs, ds = _blast(gsph.problems.noh(n=200, dim=1),
                             gsph.hydro.Godunov(order=order, riemann=riemann))
    r = np.abs(ds["x"].values[:, 0])
    sel = (r > 0.3 * rs) & (r < 0.8 * rs)
    assert np.median(ds["rho"].values[sel]) == pytest.approx(4.0, rel=0.02)
    assert abs(front_radius(c, prof["v_r"], -0.5) / rs - 1) < 0.02


# (n, eta, exact post-shock density, tolerance of the density, tolerance of the radius).
# Measured (order 1 / order 2): 2D octant n=60, eta 1: 14.40 / 14.46, +12.5% / +12.0%;
# 3D octant n=32 inside r < 0.9, eta 0.7: 41.9 (order 2), +22%. At these resolutions the
# shock is smeared over a large part of r_s (with eta = 1 the 3D front does not even form
# a plateau: 24.4); the 10% of the validation page needs 100 particles across [-1, 1].
NOH_MULTI_D = {2: (60, 1.0, 16.0, 0.15, 0.2), 3: (32, 0.7, 64.0, 0.45, 0.35)}


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("dim", [2, 3])
def test_noh_2d_3d_octant(dim, order):
    n, eta, rho_post, tol_rho, tol_front = NOH_MULTI_D[dim]
    scene = gsph.problems.noh(n=n, dim=dim, octant=True, radius=0.9)
    c, prof, rs, ds = _blast(scene, gsph.hydro.Godunov(order=order, eta=eta))
    r = np.linalg.norm(ds["x"].values[:, :dim], axis=1)
    sel = (r > 0.3 * rs) & (r < 0.8 * rs)
    assert np.median(ds["rho"].values[sel]) == pytest.approx(rho_post, rel=tol_rho)
    assert abs(front_radius(c, prof["v_r"], -0.5) / rs - 1) < tol_front


def test_noh_octant_is_the_full_problem():
    """The mirror walls of the octant reproduce the full implosion (first order). Not
    bitwise: the initial h iteration stops at a relative tolerance of 1e-4 at a different
    iterate; measured at t = 0.2 inside r < 0.6: |dx| 1.6e-5, |du/u| 4.5e-3."""
    full = gsph.Simulation(gsph.problems.noh(n=24, dim=2), hydro=gsph.hydro.Godunov(order=1))
    octant = gsph.Simulation(gsph.problems.noh(n=24, dim=2, octant=True),
                             hydro=gsph.hydro.Godunov(order=1))
    for sim in (full, octant):
        sim.run(0.2, progress=False)
    # compare inside r < 0.6, clear of the outer edge (open there, walled in the octant)
    def inner(sim, quadrant):
        keep = np.linalg.norm(sim.pos[:, :2], axis=1) < 0.6
        if quadrant:
            keep &= np.all(sim.pos[:, :2] > 0, axis=1)
        order = np.lexsort(np.round(sim.pos[keep, :2], 6).T)
        return sim.pos[keep][order], sim.u[keep][order]

    (x_f, u_f), (x_o, u_o) = inner(full, True), inner(octant, False)
    assert x_f.shape == x_o.shape
    np.testing.assert_allclose(x_o, x_f, rtol=0, atol=1e-4)
    np.testing.assert_allclose(u_o, u_f, rtol=1e-2)


def test_a_too_long_step_next_to_a_hot_spot_is_halved():
    """A kernel-size hot spot in gas 1e8 times colder, stepped with 10 times its CFL step:
    that step would push the cold neighbours past v* (u < 0), so it is halved (here once:
    measured 5.0 CFL steps) until every u stays positive, conserving energy."""
    scene = gsph.problems.sedov(n=24, dim=2, p0=1e-8)
    sim = gsph.Simulation(scene)
    cfl_dt = sim.timestep()
    sim.step(10 * cfl_dt)
    assert cfl_dt < sim.last_dt < 10 * cfl_dt
    assert np.all(sim.u > 0)
    e = sim.diagnostics()["E_tot"].values
    assert abs(e[-1] / e[0] - 1) < 1e-12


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
