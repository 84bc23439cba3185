"""The force terms of the adaptive softening (gsph.gravity.softening): exact gradient of
E_pot(x, h(x)), action-reaction and thread independence (the Evrard energy test is in
test_gravity_simulation.py)."""
import math

import numpy as np
import pytest

import gsph
from conftest import assert_thread_independent
from gsph.gravity import Direct
from gsph.gravity.softening import softening_accelerations
from gsph.hydro.density import density_sums, smoothing_length
from gsph.neighbours import find_pairs

# the default scheme: rho*'s kernel is cut off smoothly, so the h iteration has a fixed
# point to 1e-13 and E_pot(x, h(x)) is differentiable; a compact kernel is smooth at its
# support
SCHEME = gsph.hydro.Godunov()
SCHEMES = {"gaussian": SCHEME, "wendland4": gsph.hydro.Godunov(kernel=gsph.kernels.WendlandC4())}


def _pairs(pos, h, scheme=SCHEME):
    return find_pairs(pos, scheme.reach_factor * h, 3)


def _rho_star(pos, mass, h, omega, scheme):
    p = _pairs(pos, h, scheme)
    kernel = scheme.kernel
    _, rho_star = density_sums(0, p.i, p.j, p.pos, p.wrap, p.half, p.owner, len(mass),
                               mass, h, scheme.c_smooth, 3, kernel.norm(3),
                               kernel.smooth_norm(3), kernel.q_max, kernel.code, omega)
    return p, rho_star


def _self_consistent_h(pos, mass, h, scheme=SCHEME):
    """The fixed point h = eta (m / rho*(x, c h))^(1/3) of the smoothing-length rule."""
    for _ in range(200):
        _, rho_star = _rho_star(pos, mass, h, np.empty(0), scheme)
        h_new = smoothing_length(mass, rho_star, 3, scheme.eta)
        if np.max(np.abs(h_new / h - 1.0)) < 1e-13:
            return h_new
        h = h_new
    raise AssertionError("h did not converge")


def _cloud(n=400, seed=3):
    rng = np.random.default_rng(seed)
    pos = rng.normal(size=(n, 3)) * np.array([1.0, 0.7, 0.5])
    return pos, rng.uniform(0.5, 1.5, n) / n, rng


def _correction(pos, mass, h, G=1.0, scheme=SCHEME):
    acc, _, dphi_dh = Direct().compute(pos, mass, h, G=G, dphi_dh=True)
    omega = np.empty(len(mass))
    p, rho_star = _rho_star(pos, mass, h, omega, scheme)
    kernel = scheme.kernel
    return acc, softening_accelerations(p, mass, h, rho_star, omega, dphi_dh,
                                        scheme.c_smooth, 3, kernel.smooth_norm(3),
                                        kernel.q_max, kernel.code)


@pytest.mark.parametrize("kernel", list(SCHEMES))
def test_forces_are_the_gradient_of_the_potential_energy_through_h(kernel):
    """d/de E_pot(x + e v, h(x + e v)) = -sum_i m_i v_i . (a_i + a_corr,i), with h the
    self-consistent smoothing length: the correction is the whole dh/dx part (measured to
    5e-10 of the total; without it 13% is missing), for rho*'s Gaussian and for a
    Wendland kernel (rho* with the kernel itself)."""
    scheme = SCHEMES[kernel]
    pos, mass, rng = _cloud()
    h = _self_consistent_h(pos, mass, np.full(len(mass), 0.3), scheme)
    acc, corr = _correction(pos, mass, h, scheme=scheme)
    v = rng.normal(size=pos.shape)
    eps = 1e-5

    def energy(x):
        return 0.5 * np.sum(mass * Direct().compute(x, mass, _self_consistent_h(x, mass, h,
                                                                               scheme))[1])

    de = (energy(pos + eps * v) - energy(pos - eps * v)) / (2 * eps)
    plain = -np.sum(mass[:, None] * v * acc)
    full = -np.sum(mass[:, None] * v * (acc + corr))
    assert abs(plain / de - 1) > 0.05  # the dh/dx part matters here
    assert full == pytest.approx(de, rel=1e-7)


def test_correction_conserves_momentum_and_scales_with_G():
    pos, mass, _ = _cloud(seed=5)
    h = _self_consistent_h(pos, mass, np.full(len(mass), 0.3))
    _, corr = _correction(pos, mass, h)
    scale = np.sum(mass[:, None] * np.abs(corr), axis=0)
    assert np.all(np.abs(np.sum(mass[:, None] * corr, axis=0)) < 1e-13 * scale)
    assert np.allclose(_correction(pos, mass, h, G=3.0)[1], 3.0 * corr, rtol=1e-12,
                       atol=1e-14 * np.abs(corr).max())


def test_particle_without_neighbours_gets_no_correction():
    """An isolated particle has Omega = 0 (its rho* is its own kernel): bounded by
    OMEGA_MIN, it gets a finite (zero) correction, and its far pair none."""
    pos = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.5, 0.0, 0.0]])
    mass = np.ones(3)
    h = np.full(3, 0.3)
    _, corr = _correction(pos, mass, h)
    assert np.all(np.isfinite(corr)) and np.all(corr[0] == 0.0)
    assert corr[1, 0] > 0 and corr[1, 0] == -corr[2, 0]  # the close pair attracts


THREAD_SCRIPT = r"""
import math, sys, numpy as np, gsph
from gsph.gravity import Tree
from gsph.gravity.softening import softening_accelerations
from gsph.hydro.density import density_sums
from gsph.neighbours import find_pairs
rng = np.random.default_rng(4)
n = 20000
pos = rng.normal(size=(n, 3))
mass = np.full(n, 1.0 / n)
h = 0.1 * (1.0 + np.sum(pos ** 2, axis=1)) ** 0.5
_, _, dphi_dh = Tree().compute(pos, mass, h, dphi_dh=True)
k = gsph.kernels.Gaussian()
pairs = find_pairs(pos, k.q_max * math.sqrt(2.0) * h, 3)
omega = np.empty(n)
rho, rho_star = density_sums(pairs.n_pairs, pairs.i, pairs.j, pairs.pos, pairs.wrap,
                             pairs.half, pairs.owner, n, mass, h, math.sqrt(2.0), 3, k.norm(3),
                             k.smooth_norm(3), k.q_max, k.code, omega)
corr = softening_accelerations(pairs, mass, h, rho_star, omega, dphi_dh, math.sqrt(2.0), 3,
                               k.smooth_norm(3), k.q_max)
np.savez(sys.argv[1], corr=corr, omega=omega, rho_star=rho_star)
"""


def test_correction_bitwise_identical_for_1_and_2_threads(tmp_path):
    assert_thread_independent(THREAD_SCRIPT, tmp_path, ["corr", "omega", "rho_star"])



def test_next_step_reuses_the_gravity_pairs_and_densities():
    """The pairs and densities of the dh/dx terms, found after the drift, are the next
    step's hydro ones: the same as a fresh search and density pass give (so the run is
    unchanged), consumed by that step."""
    sim = gsph.Simulation(gsph.problems.evrard(n=300),
                          gravity=gsph.gravity.Tree(dh_terms=True))
    sim.step()
    pairs, rho, rho_star, omega = sim._next_density
    fresh = find_pairs(sim.pos, sim._reach_factor * sim.h, 3)
    for name in ("i", "j", "dx", "r"):
        assert np.array_equal(getattr(pairs, name), getattr(fresh, name)), name
    fresh_omega = np.empty(len(sim.mass))
    fresh_rho, fresh_star = sim._density_sums(fresh, sim.mass, sim.h, len(sim.mass),
                                              fresh_omega)
    assert np.array_equal(rho, fresh_rho) and np.array_equal(rho_star, fresh_star)
    assert np.array_equal(omega, fresh_omega)
    sim.timestep()
    f = sim._prepare()
    assert sim._next_density is None and f.pairs is pairs
    assert np.array_equal(f.rho[:len(rho)], rho)
