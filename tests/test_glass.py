"""Glass initial conditions (gsph.problems.glass): uniform density without lattice peaks,
determinism, balls cut from a glass, stretched profiles, and the scenes that start from
them. The 3D glass (the smallest, 1728 particles) is relaxed once and cached for all."""
import astropy.constants as const
import astropy.units as u
import numpy as np
import pytest

import gsph
from gsph.problems import cut_sphere, glass, glass_quality, glass_sphere, stretch

N3 = 1728


def _lattice(side, dim):
    g = (np.arange(side) + 0.5) / side
    return np.stack(np.meshgrid(*([g] * dim), indexing="ij"), -1).reshape(-1, dim)


def test_glass_is_uniform_without_lattice_peaks():
    q_glass = glass_quality(glass(N3, dim=3))
    q_random = glass_quality(np.random.default_rng(0).uniform(0.0, 1.0, (N3, 3)))
    q_lattice = glass_quality(_lattice(12, 3))
    # density scatter: glass 0.47 %, random start 23 %, lattice 0 (round-off)
    assert q_glass["rho_scatter"] < 0.01
    assert q_random["rho_scatter"] > 0.15
    assert q_lattice["rho_scatter"] < 1e-10
    # structure factor: the lattice's Bragg peaks are N; the glass's largest S is 21
    assert q_lattice["s_max"] == pytest.approx(N3, rel=1e-9)
    assert q_glass["s_max"] < 0.03 * N3
    # large-scale fluctuations suppressed: mean S below half the spacing's wave number
    # 3e-4 for the glass, 1 for random points
    assert q_glass["s_low"] < 0.01 and q_random["s_low"] > 0.5
    # no close pairs (nearest neighbour 0.82 spacings; random 0.06), yet not a lattice
    # (whose nearest-neighbour distances are all one: spread 0; glass 0.044)
    assert q_glass["nn_min"] > 0.6 and q_random["nn_min"] < 0.2
    assert q_glass["nn_spread"] > 0.02 and q_lattice["nn_spread"] < 1e-12


def test_glass_is_deterministic_for_a_seed_and_the_cache_hands_out_copies():
    a = glass(256, dim=2, seed=7, steps=40, cache=False)
    b = glass(256, dim=2, seed=7, steps=40, cache=False)
    c = glass(256, dim=2, seed=8, steps=40, cache=False)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    d = glass(256, dim=2, seed=7, steps=40)
    assert np.array_equal(d, a)
    d[:] = 0.0
    assert np.array_equal(glass(256, dim=2, seed=7, steps=40), a)


def test_1d_glass_relaxes_to_equal_spacing():
    q = glass_quality(glass(64, dim=1))
    assert q["rho_scatter"] < 2e-3 and q["nn_min"] > 0.99  # stratified start: 0.4, 0.01


def test_glass_sphere_and_periodic_cuts_hold_the_right_count():
    ball = glass_sphere(800)  # cut from the 1728-particle glass
    r = np.linalg.norm(ball, axis=1)
    assert abs(len(ball) - 800) < 16  # 807
    assert 0.98 < r.max() < 1.0
    assert np.mean(r < 0.5) == pytest.approx(0.125, abs=0.01)  # uniform: M(<r) ~ r^3
    assert np.abs(ball.mean(axis=0)).max() < 0.02
    # a ball of radius 0.4 anywhere in the periodic box (wrapped) holds 4/3 pi 0.4^3 N =
    # 463.2 particles: 464, 465, 467 (random points would scatter by 18)
    g = glass(N3)
    for centre in ([0.5] * 3, [0.0] * 3, [0.1, 0.9, 0.3]):
        assert abs(len(cut_sphere(g, 0.4, centre)) - 4 / 3 * np.pi * 0.4**3 * N3) < 8


def test_stretch_maps_ranks_onto_the_enclosed_mass():
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1.0, 1.0, (3000, 3))
    ball = pts[np.linalg.norm(pts, axis=1) < 1.0]
    out = stretch(ball, lambda r: np.exp(-r), radius=2.0)
    r_out = np.linalg.norm(out, axis=1)
    # M(<r) = 2 - exp(-r) (r^2 + 2 r + 2) for rho = exp(-r) in 3D
    mass = 2.0 - np.exp(-r_out) * (r_out**2 + 2 * r_out + 2)
    rank = np.argsort(np.argsort(np.linalg.norm(ball, axis=1)))
    m_total = 2.0 - np.exp(-2.0) * 10.0
    assert np.allclose(mass / m_total, (rank + 0.5) / len(ball), atol=1e-8)
    # each particle keeps its direction
    unit = ball / np.linalg.norm(ball, axis=1)[:, None]
    assert np.allclose(out / r_out[:, None], unit, atol=1e-12)


def test_evrard_from_glass_follows_rho_one_over_r_and_runs():
    s = gsph.problems.evrard(n=800, start="glass")
    r = np.linalg.norm(s.particles.arrays.pos, axis=1)
    n = len(r)
    edges = np.linspace(0.2, 1.0, 9)
    exact = n * np.diff(edges**2)  # M(<r) = r^2
    # shells hold N (r2^2 - r1^2) particles to within one (rank mapping; the lattice
    # start's shells are off by up to 33 %)
    assert np.abs(np.histogram(r, edges)[0] - exact).max() <= 1.0
    lattice = gsph.problems.evrard(n=800)
    r_lat = np.linalg.norm(lattice.particles.arrays.pos, axis=1)
    assert np.abs(np.histogram(r_lat, edges)[0] / (len(r_lat) * np.diff(edges**2)) - 1).max() > 0.1
    sim = gsph.Simulation(s, gravity=gsph.gravity.Direct())
    rho = sim.snapshot()["rho"].values
    for lo, hi in zip(edges[:5], edges[1:6]):  # SPH density within 1 % of 1/(2 pi r)
        sel = (r >= lo) & (r < hi)
        assert np.mean(rho[sel] * 2 * np.pi * r[sel]) == pytest.approx(1.0, abs=0.01)
    sim.step()
    e_tot = sim.diagnostics()["E_tot"].values
    assert sim.step_count == 1 and abs(e_tot[-1] / e_tot[0] - 1) < 1e-3  # 3e-5


def test_cloud_from_glass_has_its_mass_density_and_free_fall_time():
    c = gsph.problems.cloud(n=800)  # 100 Msun in 1 pc, from the glass
    assert c.particles.mass.sum().to_value(u.Msun) == pytest.approx(100.0, rel=1e-12)
    r = np.linalg.norm(c.particles.pos.to_value(u.pc), axis=1)
    assert r.max() < 1.0
    rho0 = 100 * u.Msun / (4 / 3 * np.pi * u.pc**3)
    t_ff = np.sqrt(3 * np.pi / (32 * const.G * rho0)).to_value(u.Myr)
    assert c.t_end == pytest.approx(t_ff, rel=1e-9)  # 1.656 Myr
    rho = gsph.Simulation(c, gravity=gsph.gravity.Tree()).snapshot()["rho"].values
    inner = rho[r < 0.6] / rho0.to_value(u.Msun / u.pc**3)
    assert inner.mean() == pytest.approx(1.0, abs=0.005) and inner.std() < 0.01


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="at least 1728"):
        glass(1000, dim=3)
    with pytest.raises(ValueError, match="damping"):
        glass(256, dim=2, damping=1.0)
    with pytest.raises(ValueError, match="radius"):
        cut_sphere(np.zeros((4, 2)), radius=0.7)
    with pytest.raises(ValueError, match="centre"):
        stretch(np.array([[0.0, 0.0], [0.5, 0.0]]), lambda r: 1.0 / r)
    with pytest.raises(ValueError, match="positive"):
        stretch(np.array([[0.1, 0.0]]), lambda r: -r)
    with pytest.raises(ValueError, match="start"):
        gsph.problems.evrard(n=200, start="grid")
    with pytest.raises(ValueError, match="bare number"):
        gsph.problems.cloud(n=200, radius=1.0, start="lattice")
