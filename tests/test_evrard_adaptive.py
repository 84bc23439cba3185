"""What the adaptive softening needs to survive a collapse: the grad-h form of Godunov
SPH's pair force (``Godunov(grad_h=True)``) and a floor under the softening
(``Tree(softening_min=...)``). The Evrard runs themselves are in
benchmarks/evrard_adaptive.py (docs/benchmarks/evrard_adaptive.json)."""
import astropy.units as u
import numpy as np
import pytest

import gsph
from gsph.gravity import Direct, Tree, from_config
from gsph.hydro import Godunov
from gsph.hydro import from_config as hydro_from_config
from gsph.gravity.softening import softening_accelerations
from gsph.hydro.godunov import INTERPOLATIONS, LIMITERS, pair_fluxes
from gsph.hydro.riemann import EXACT
from test_gravity_softening import _rho_star, _self_consistent_h

KERNELS = {"gaussian": gsph.kernels.Gaussian, "wendland4": gsph.kernels.WendlandC4}


def test_options_config_and_refusals():
    assert Godunov(grad_h=True).grad_h and not Godunov().grad_h
    cfg = Godunov().config()
    assert "grad_h" not in cfg and "energy_split" not in cfg  # I02's configs unchanged
    both = hydro_from_config(Godunov(grad_h=True, energy_split="kernel").config())
    assert both.grad_h and both.energy_split == "kernel"
    old = hydro_from_config(cfg)
    assert not old.grad_h and old.energy_split == "riemann"
    assert repr(both).endswith("grad_h=True, energy_split='kernel')")
    with pytest.raises(ValueError, match="grad_h must be True or False"):
        Godunov(grad_h=1)
    with pytest.raises(ValueError, match="unknown energy_split"):
        Godunov(energy_split="upwind")


def _pair_heating(split):
    """du/dt of both particles of one converging pair whose separation lies inside the
    Wendland support of i (h_i = 0.1) but outside that of j (h_j = 0.02), and their
    sum."""
    kern = gsph.kernels.WendlandC4()
    pos = np.array([[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]])
    vel = np.array([[-0.1, 0.02, 0.0], [0.05, 0.0, 0.0]])
    rho, p = np.array([1.0, 3.0]), np.array([1.0, 2.0])
    c = np.sqrt(5 / 3 * p / rho)
    acc, work = np.empty((2, 3)), np.empty(2)
    pair_fluxes(1, np.array([0], np.int32), np.array([1], np.int32), pos, np.zeros(3),
                np.full(3, np.inf), np.arange(2, dtype=np.int32), rho, p, c, vel,
                np.array([0.1, 0.02]), np.zeros((2, 3)), np.zeros((2, 3)),
                np.zeros((2, 3, 3)), 0.0, 5 / 3, 1, INTERPOLATIONS["linear"], EXACT,
                LIMITERS["monotone"], 0, 3.0, 3, kern.norm(3), kern.q_max, kern.code,
                vel.copy(), 2, np.ones(2), acc, work, np.empty((5, 0)), acc,
                kern.pair_moment_table(3), None, split == "kernel")
    dudt = -work - np.einsum("ij,ij->i", vel, acc)
    return dudt, dudt.sum()


def test_kernel_split_heats_each_particle_by_its_own_kernel():
    """The pair lies in i's kernel only: with energy_split="kernel" all its heating goes
    to i, with I02's contact-velocity split j gets a share (here it cools, -1.2 times the
    pair's heating, although the pair converges); the pair's total heating is the same
    (the split does not change the energy)."""
    (ki, kj), k_sum = _pair_heating("kernel")
    (ri, rj), r_sum = _pair_heating("riemann")
    assert k_sum > 0 and abs(kj) < 1e-12 * k_sum and ki == pytest.approx(k_sum, rel=1e-12)
    assert rj < -r_sum
    assert k_sum == pytest.approx(r_sum, rel=1e-12)


def _clump(kernel, grad_h, alpha=1e-3, seed=3):
    """An isolated ball of 33 jittered lattice points, contracting homologously (v = -alpha
    x), order 1: the scheme's total heating rate over the adiabatic one, sum m P/rho^2
    drho/dt with drho/dt = 3 alpha rho (exact: h and all distances scale together)."""
    g = np.arange(-2, 3) * 0.1
    pos = np.array(np.meshgrid(g, g, g)).reshape(3, -1).T
    pos = pos[np.linalg.norm(pos, axis=1) < 0.21]
    pos = pos + np.random.default_rng(seed).normal(scale=0.005, size=pos.shape)
    n = len(pos)
    parts = gsph.Particles(pos=pos, vel=-alpha * pos, mass=np.full(n, 1.0 / n),
                           u=np.full(n, 1.0))
    scene = gsph.Scene(parts, gsph.Box([-2.0] * 3, [2.0] * 3), gamma=5 / 3)
    sim = gsph.Simulation(scene, hydro=Godunov(order=1, kernel=kernel(), grad_h=grad_h))
    f = sim._prepare()
    acc, work = sim.hydro.accelerations(f.pairs, f, 0.0, n)
    heating = np.sum(sim.mass * (-work - np.einsum("ij,ij->i", sim.vel, acc)))
    rho = f.rho[:n]
    return heating / np.sum(sim.mass * f.p[:n] / rho ** 2 * 3 * alpha * rho)


def test_grad_h_heats_a_contracting_clump_adiabatically():
    """The pressure work of a clump whose h shrinks with it (Omega 0.71 with the Wendland
    kernel, 0.42 with the Gaussian): with the Wendland kernel (rho* = rho) the grad-h
    force gives the adiabatic heating to +9% (measured 1.089), I02's force 21% less
    (0.787); with the Gaussian (rho* of width sqrt2 h, the pressure's rho of width h)
    grad-h recovers the factor 1/Omega but not the rest (0.291 -> 0.691)."""
    assert abs(_clump(gsph.kernels.WendlandC4, True) - 1.0) < 0.12
    assert _clump(gsph.kernels.WendlandC4, False) < 0.85
    assert _clump(gsph.kernels.Gaussian, True) > 2.0 * _clump(gsph.kernels.Gaussian, False)


@pytest.mark.parametrize("kernel", list(KERNELS))
def test_options_conserve_energy_and_momentum_in_3d(kernel):
    """Sedov 3D 8^3 in a periodic box (images, whose Omega is their particle's): with
    grad-h and the kernel split the pair terms stay antisymmetric, so E and p are
    conserved to round-off (measured 0-2e-16 and 1e-17-7e-17 at 12^3); and each option
    changes the run."""
    runs = {}
    for opts in ({}, dict(grad_h=True), dict(grad_h=True, energy_split="kernel")):
        sim = gsph.Simulation(gsph.problems.sedov(n=8, dim=3),
                              hydro=Godunov(kernel=KERNELS[kernel](), **opts))
        for _ in range(4):
            sim.step()
        d = sim.diagnostics()
        e = d["E_tot"].values
        assert abs(e[-1] / e[0] - 1) < 1e-12
        assert np.max(np.abs(d["momentum"].values)) < 1e-14
        runs[len(opts)] = sim
    assert np.max(np.abs(runs[1].pos - runs[0].pos)) > 1e-8
    assert np.max(np.abs(runs[2].u - runs[1].u)) > 1e-8


def test_grad_h_is_refused_with_individual_steps():
    sim = gsph.Simulation(gsph.problems.sedov(n=8, dim=3), timesteps="individual",
                          hydro=Godunov(kernel=gsph.kernels.WendlandC4(), grad_h=True))
    with pytest.raises(NotImplementedError, match="timesteps=\"global\""):
        sim.step()


def test_softening_floor_equals_clipped_softening():
    rng = np.random.default_rng(2)
    pos = rng.normal(size=(200, 3))
    h = rng.uniform(0.05, 0.4, 200)
    floor = float(np.median(h))
    got = Direct(softening_min=floor).compute(pos, 1 / 200, h, dphi_dh=True)
    want = Direct().compute(pos, 1 / 200, np.maximum(h, floor), dphi_dh=True)
    below = h < floor
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])
    assert np.all(got[2][below] == 0) and np.all(got[2][~below] == want[2][~below])
    assert np.all(want[2][below] > 0)
    tree = Tree(softening_min=floor).compute(pos, 1 / 200, h, targets=np.arange(50))
    np.testing.assert_allclose(tree[1], want[1][:50], rtol=1e-3)


def test_softening_floor_options():
    tree = Tree(dh_terms=True, softening_min=0.01)
    assert repr(from_config(tree.config())) == repr(tree)
    assert "softening_min" not in Tree().config()  # configs written before the floor
    assert from_config(Tree().config()).softening_min is None
    with pytest.raises(ValueError, match="fixed softening needs none"):
        Tree(softening=0.05, softening_min=0.01)
    with pytest.raises(ValueError, match="softening_min must be a length"):
        Tree(softening_min=1 * u.s)
    us = gsph.UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)
    tree = Tree(softening_min=2 * u.au)
    tree.bind(us)
    assert tree.softening_min == pytest.approx((2 * u.au).to_value(u.pc))


@pytest.mark.parametrize("kernel", ["gaussian", "wendland4"])
def test_floored_forces_are_the_gradient_of_the_potential_energy(kernel):
    """With the floor, the forces with the dh/dx terms (zero where h is below it) are
    still -grad E_pot(x, max(h(x), floor)): energy stays conserved."""
    scheme = Godunov(kernel=KERNELS[kernel]())
    rng = np.random.default_rng(5)
    n = 300
    pos = rng.normal(size=(n, 3)) * np.array([1.0, 0.7, 0.5])
    mass = rng.uniform(0.5, 1.5, n) / n
    h = _self_consistent_h(pos, mass, np.full(n, 0.3), scheme)
    hs = np.sort(h)
    k = np.argmax(np.diff(hs[n // 4: 3 * n // 4])) + n // 4  # the floor in a gap of h
    floor = 0.5 * (hs[k] + hs[k + 1])
    solver = Direct(softening_min=floor)
    acc, _, dphi_dh = solver.compute(pos, mass, h, dphi_dh=True)
    omega = np.empty(n)
    p, rho_star = _rho_star(pos, mass, h, omega, scheme)
    k = scheme.kernel
    corr = softening_accelerations(p, mass, h, rho_star, omega, dphi_dh, scheme.c_smooth, 3,
                                   k.smooth_norm(3), k.q_max, k.code)
    v = rng.normal(size=pos.shape)
    eps = 1e-6

    def energy(x):
        return 0.5 * np.sum(mass * solver.compute(x, mass, _self_consistent_h(
            x, mass, h, scheme))[1])

    de = (energy(pos + eps * v) - energy(pos - eps * v)) / (2 * eps)
    work = -np.sum(mass[:, None] * v * (acc + corr))
    assert abs(de - work) < 1e-7 * abs(de)
    assert abs(de + np.sum(mass[:, None] * v * acc)) > 1e-3 * abs(de)  # the terms matter
