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


# Measured with the scheme of 27434b1 (shock radius / exact - 1, binned density peak;
# exact, HLLC and two-shock solvers within 0.003% / 0.05% of each other):
#   1D n=200:  order 1 -0.63%, 3.349;  order 2 +0.25%, 3.179 (exact 4: the kernel smooths
#              the spike)
#   2D 32^2:   order 1 +0.07%, 2.233;  order 2 +0.20%, 2.319 (24^2: +0.73% / +0.41%,
#              1.883 / 1.944)
#   3D 20^3 with the Gaussian: order 1 +0.14%, 1.354; order 2 -0.20%, 1.386 (16^3: -1.55%
#              / -3.2%, 1.231 / 1.257); with Wendland C4, the 3D default since the 3D
#              study: order 1 -0.40%, 1.477; order 2 -0.44%, 1.491 (16^3: +0.50% / +0.40%,
#              1.323 / 1.346)
# The peak lies in bin 18 of 30 (0.90-0.95 r_s) in 1D order 1, 2D and 3D, bin 19 in 1D
# order 2. Asserted: the radius within 2x the largest measured deviation of its dimension,
# the peak within 1.5% of its measured value (the orders differ by 4-5% in 1D and 2D and
# 1% in 3D, the next coarser lattice by 10-20%).
SEDOV_PEAK = {(1, 1): 3.349, (1, 2): 3.179, (2, 1): 2.233, (2, 2): 2.319,
              (3, 1): 1.477, (3, 2): 1.491}
SEDOV_FRONT_TOL = {1: {1: 0.01, 2: 0.005}, 2: {1: 0.004, 2: 0.004}, 3: {1: 0.009, 2: 0.009}}


def _check_sedov(c, prof, rs, dim, order):
    front = front_radius(c, prof["v_r"], 0.5 * np.nanmax(prof["v_r"])) / rs - 1
    assert abs(front) < SEDOV_FRONT_TOL[dim][order], front
    peak = np.nanmax(prof["rho"])
    assert peak == pytest.approx(SEDOV_PEAK[dim, order], rel=0.015)
    # the density peak a lattice spacing or less behind the shock (measured: bin 18 or 19)
    assert 0.85 * rs < c[np.nanargmax(prof["rho"])] < rs


@pytest.mark.parametrize("riemann", SOLVERS)
@pytest.mark.parametrize("order", [1, 2])
def test_sedov_1d(order, riemann):
    c, prof, rs, _ = _blast(gsph.problems.sedov(n=200, dim=1),
                            gsph.hydro.Godunov(order=order, riemann=riemann))
    _check_sedov(c, prof, rs, 1, order)


@pytest.mark.parametrize("dim,n", [(2, 32), (3, 20)])
@pytest.mark.parametrize("order", [1, 2])
def test_sedov_2d_3d_shock_radius_and_peak(dim, n, order):
    c, prof, rs, _ = _blast(gsph.problems.sedov(n=n, dim=dim), gsph.hydro.Godunov(order=order))
    _check_sedov(c, prof, rs, dim, order)


# measured post-shock density (median over 0.3-0.8 r_s) / 4 - 1 and shock radius / exact
# - 1, 1D n=200 (the same to 0.001% for every solver): order 1 +0.010%, +0.059%; order 2
# -0.003%, +0.050%
@pytest.mark.parametrize("riemann", SOLVERS)
@pytest.mark.parametrize("order", [1, 2])
def test_noh_1d(order, riemann):
    c, prof, rs, ds = _blast(gsph.problems.noh(n=200, dim=1),
                             gsph.hydro.Godunov(order=order, riemann=riemann))
    r = np.abs(ds["x"].values[:, 0])
    sel = (r > 0.3 * rs) & (r < 0.8 * rs)
    assert np.median(ds["rho"].values[sel]) == pytest.approx(4.0, rel=5e-4)
    assert abs(front_radius(c, prof["v_r"], -0.5) / rs - 1) < 1.5e-3


# Noh octants (radius 0.9) far from converged: the shock is smeared over a large part of
# r_s (with eta = 1 the 3D front does not even form a plateau: 24.4; the 10% of the
# validation page needs 100 particles across [-1, 1]). Measured with the scheme of 27434b1
# (post-shock density: median over 0.3-0.8 r_s; shock radius / exact - 1; HLLC within
# 0.01% of the exact solver):
#   2D eta 1,   exact 16:  n=60: order 1 14.36, +12.5%; order 2 14.45, +12.0%
#                          n=40: order 1 12.78, +23.0%; order 2 12.99, +21.4%
#   3D eta 0.7, exact 64:  n=32: order 1 40.36, +24.0%; order 2 41.96, +22.2%
#                          n=24: order 1 31.38, +40.7%; order 2 32.01, +37.9%
#   3D with the self-consistent h (smoothing="consistent", the default since f67877e):
#                          n=32: order 1 42.09, +22.4%; order 2 43.39, +20.4%
#                          n=24: order 1 32.76, +37.0%; order 2 33.55, +35.6%
#   3D with Wendland C4 (the 3D default since the 3D study; 44 neighbours at eta 0.7):
#                          n=32: order 1 60.10, +4.9%; order 2 62.25, +3.6%
#                          n=24: order 1 48.57, +13.8%; order 2 51.39, +12.9%
#                          (n=96, benchmarks/validation.py: 77.7, -5.3%: at eta 0.7 the
#                          C4 density overshoots once resolved; at eta 1 57.5, +6.1%)
# Asserted: the density at n within 2% and the radius within 1 point of the measured
# values, and the convergence: the density deficit and the radius error of the coarse
# lattice over those at n (measured 2D 1.96 / 1.94 and 1.84 / 1.78, 3D 3.96 / 7.19 and
# 2.83 / 3.54 (Gaussian: 1.43 / 1.48 and 1.65 / 1.74); the lattice spacings differ by 1.5
# and 1.33).
# dim: (n, coarse n, eta, exact post-shock density, {order: (density, radius error)},
#       least density-deficit ratio, least radius-error ratio)
NOH_MULTI_D = {2: (60, 40, 1.0, 16.0, {1: (14.36, 0.125), 2: (14.45, 0.120)}, 1.7, 1.6),
               3: (32, 24, 0.7, 64.0, {1: (60.10, 0.049), 2: (62.25, 0.036)}, 3.3, 2.4)}


def _noh_octant(dim, n, order, eta):
    scene = gsph.problems.noh(n=n, dim=dim, octant=True, radius=0.9)
    c, prof, rs, ds = _blast(scene, gsph.hydro.Godunov(order=order, eta=eta))
    r = np.linalg.norm(ds["x"].values[:, :dim], axis=1)
    sel = (r > 0.3 * rs) & (r < 0.8 * rs)
    return np.median(ds["rho"].values[sel]), front_radius(c, prof["v_r"], -0.5) / rs - 1


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("dim", [2, 3])
def test_noh_2d_3d_octant(dim, order):
    n, n_coarse, eta, rho_post, measured, rho_ratio, front_ratio = NOH_MULTI_D[dim]
    rho, front = _noh_octant(dim, n, order, eta)
    assert rho == pytest.approx(measured[order][0], rel=0.02)
    assert front == pytest.approx(measured[order][1], abs=0.01)
    rho_c, front_c = _noh_octant(dim, n_coarse, order, eta)
    assert (rho_post - rho_c) / (rho_post - rho) > rho_ratio, (rho_c, rho)
    assert front_c / front > front_ratio, (front_c, front)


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


def test_gresho_vortex_against_the_steady_solution():
    """L1 of v_phi - v_phi_exact over r < 0.45 at t = 1, measured with the scheme of 27434b1
    (HLLC within 0.2%): order 1: 0.2988 (24^2), 0.2741 (32^2), 0.2311 (48^2); order 2:
    0.0890 (24^2), 0.0412 (32^2), 0.0407 (48^2), 0.0522 (64^2); with the self-consistent h
    (the default since f67877e) 0.0383 at 48^2, the others within 3%. Order 2 converges by 2.2x
    from 24^2 to 32^2 and then stalls: at fixed eta the particle noise (annulus scatter of
    v_phi 0.03-0.07 at 0.15 < r < 0.4, the same at 32^2 and 64^2) and a slow systematic
    drift at 0.25 < r < 0.4 that grows with n dominate (the scheme before a81b594 was
    limited by its dissipation instead: 0.218 at 32^2, 0.138 at 64^2). Asserted: each value within 3% of its measurement,
    order 2 6x below order 1 at 32^2 (measured 6.7x) and the 24^2 -> 32^2 factor (> 1.9)."""
    e1 = _gresho_l1(32, 1)
    e2_coarse = _gresho_l1(24, 2)
    e2 = _gresho_l1(32, 2)
    e2_fine = _gresho_l1(48, 2)
    assert e1 == pytest.approx(0.2741, rel=0.03)
    assert e2_coarse == pytest.approx(0.0890, rel=0.03)
    assert e2 == pytest.approx(0.0412, rel=0.03)
    assert e2_fine == pytest.approx(0.0383, rel=0.03)
    assert e1 > 6 * e2
    assert e2_coarse > 1.9 * e2
