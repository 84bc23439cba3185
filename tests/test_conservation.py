"""Momentum and total energy are conserved to round-off (I02 eq. CoE, formulation §5)."""
import numpy as np
import pytest

import gsph
from conftest import periodic_box


@pytest.mark.parametrize("order,interpolation,riemann,predictor", [
    (1, "linear", "exact", "characteristic"), (2, "cubic", "exact", "characteristic"),
    (2, "none", "hllc", "characteristic"), (2, "linear", "two_shock", "characteristic"),
    (2, "cubic", "exact", "hancock")])
def test_periodic_3d_box_conserves_energy_and_momentum(order, interpolation, riemann,
                                                       predictor):
    scene = periodic_box(10, dim=3)
    sim = gsph.Simulation(scene, hydro=gsph.hydro.Godunov(order=order,
                                                          interpolation=interpolation,
                                                          riemann=riemann,
                                                          predictor=predictor))
    sim.run(10.0, max_steps=50, progress=False)
    assert sim.step_count == 50
    d = sim.diagnostics()
    e = d["E_tot"].values
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-12
    mom = d["momentum"].values
    a = scene.particles.arrays
    scale = float(np.sum(a.mass * np.linalg.norm(a.vel, axis=1)))
    assert np.max(np.abs(mom - mom[0])) < 1e-12 * scale
    assert np.ptp(d["mass"].values) == 0.0
    # the flow really evolved: kinetic energy changed by far more than round-off
    assert abs(d["E_kin"].values[-1] / d["E_kin"].values[0] - 1.0) > 1e-3


def test_energy_conserved_in_2d_with_walls():
    """Mirror walls push (x momentum changes) but do no work.

    A particle and its own mirror image meet with v* = 0; the pair (i, ghost of j) changes
    the energy of i by -dt m_i m_j P* v*.G and its mirror (j, ghost of i) that of j by the
    opposite amount, so the walls conserve energy for any masses.
    """
    rng = np.random.default_rng(3)
    n = 16
    g = (np.arange(n) + 0.5) / n
    pos = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    vel = rng.normal(0, 0.1, pos.shape)
    parts = gsph.Particles(pos=pos, vel=vel, mass=1.0 / n**2, u=1.5 + 0.2 * rng.random(n * n))
    box = gsph.Box([0, 0], [1, 1], walls=[True, False], periodic=[False, True])
    sim = gsph.Simulation(gsph.Scene(parts, box, gamma=5 / 3))
    sim.run(10.0, max_steps=40, progress=False)
    d = sim.diagnostics()
    e = d["E_tot"].values
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-12
    py = d["momentum"].values[:, 1]
    assert np.max(np.abs(py - py[0])) < 1e-13
    px = d["momentum"].values[:, 0]
    assert np.ptp(px) > 1e-6  # the walls do push
    assert np.all(sim.pos[:, 0] >= 0.0) and np.all(sim.pos[:, 0] <= 1.0)


def test_closed_3d_box_with_unequal_masses_conserves_energy():
    """Walls on all six faces (edge and corner ghosts) and masses varying by a factor 3."""
    rng = np.random.default_rng(5)
    n = 10
    g = (np.arange(n) + 0.5) / n
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    parts = gsph.Particles(pos=pos, vel=rng.normal(0, 0.2, pos.shape),
                           mass=rng.uniform(0.5, 1.5, n**3) / n**3, u=1 + 0.3 * rng.random(n**3))
    sim = gsph.Simulation(gsph.Scene(parts, gsph.Box([0] * 3, [1] * 3, walls=True), gamma=5 / 3))
    sim.run(10.0, max_steps=30, progress=False)
    e = sim.diagnostics()["E_tot"].values
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-12
    assert np.all((sim.pos >= 0.0) & (sim.pos <= 1.0))
