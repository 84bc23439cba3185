"""Periodic boxes smaller than the neighbour reach: find_pairs uses as many periodic images
as the reach needs (gsph.neighbours), against a brute-force sum over image shifts; a small
box evolves as the same state tiled into a box large enough for the minimum image, and
conserves momentum and energy to round-off."""
import itertools

import numpy as np
import pytest

import gsph
from conftest import assert_thread_independent, periodic_box
from gsph.neighbours import find_pairs


def _canonical(a, b, s):
    """(a, b, shift) of the interaction of a with b's image by s, one key for both orders."""
    s = tuple(int(x) for x in s)
    if a < b or (a == b and [x for x in s if x][0] > 0):
        return a, b, s
    return b, a, tuple(-x for x in s)


def _brute_force(pos, reach, dim, periodic, kmax):
    """Every (a, b, s) with |x_a - x_b - s| < max(reach_a, reach_b) in a unit box."""
    shifts = itertools.product(*[range(-kmax, kmax + 1) if d < dim and periodic[d] else (0,)
                                 for d in range(3)])
    shifts = [np.array(s) for s in shifts]
    out = {}
    for a in range(len(pos)):
        for b in range(a, len(pos)):
            for s in shifts:
                if a == b and not s.any():
                    continue
                r = np.linalg.norm(pos[a] - pos[b] - s)
                if r < max(reach[a], reach[b]):
                    out[_canonical(a, b, s)] = r
    return out


def _found(pl, pos):
    """The pairs of ``pl`` as {(a, b, shift): r}, images resolved to their particles."""
    n = len(pos)
    out = {}
    for i, j, dx, r in zip(pl.i, pl.j, pl.dx, pl.r):
        a, b = (x if x < n else pl.image_of[x - n] for x in (i, j))
        # dx = x_a - x_b - s: the image shift plus the minimum image where it is used
        key = _canonical(a, b, np.rint(pos[a] - pos[b] - dx))
        assert key not in out, f"interaction {key} found twice"
        out[key] = r
    return out


CASES = {
    "3d_reach_0.9": (3, 30, 0.9, (True, True, True)),
    "3d_reach_2_boxes": (3, 12, 2.0, (True, True, True)),
    "2d_mixed_open": (2, 20, 1.7, (True, False, False)),
    "2d_reach_0.6": (2, 25, 0.6, (True, True, False)),
    "1d_reach_2_boxes": (1, 7, 2.0, (True, False, False)),
    "3d_minimum_image": (3, 40, 0.3, (True, True, True)),
}


@pytest.mark.parametrize("case", CASES)
def test_pairs_with_images_match_brute_force(case):
    dim, n, rmax, periodic = CASES[case]
    rng = np.random.default_rng(len(case))
    pos = np.zeros((n, 3))
    pos[:, :dim] = rng.uniform(0.0, 1.0, (n, dim))
    reach = rmax * rng.uniform(0.5, 1.0, n)
    pl = find_pairs(pos, reach, dim, lo=np.zeros(3), hi=np.ones(3), periodic=periodic)
    want = _brute_force(pos, reach, dim, periodic, kmax=3)
    got = _found(pl, pos)
    assert set(got) == set(want)
    for key, r in want.items():
        assert abs(got[key] - r) < 1e-14, key
    assert (len(pl.image_of) > 0) == (rmax >= 0.5 and case != "3d_minimum_image")
    # every image term goes to its real particle
    real = pl.image_of < n
    assert np.array_equal(pl.owner[n:][real], pl.image_of[real])


def _tiled(scene, k):
    """The periodic unit-box scene repeated k times along every axis (a k-wide box)."""
    p = scene.particles
    dim = scene.box.dim
    shifts = np.array(list(itertools.product(range(k), repeat=dim)), float)
    pos = (p.pos[None, :, :dim] + shifts[:, None, :]).reshape(-1, dim)
    vel = np.tile(p.vel[:, :dim], (len(shifts), 1))
    parts = gsph.Particles(pos=pos, vel=vel, mass=np.tile(p.mass, len(shifts)),
                           u=np.tile(p.u, len(shifts)))
    return gsph.Scene(parts, gsph.Box([0.0] * dim, [float(k)] * dim, periodic=True),
                      gamma=scene.gamma)


@pytest.mark.parametrize("dim,n,k", [(3, 6, 2), (2, 4, 3)])
def test_small_box_evolves_as_its_tiling(dim, n, k):
    """A box of n^d particles (reach 3 sqrt2 h = 0.71 and 1.06 box lengths) against the same
    state tiled k^d times (no images needed): the same flow to round-off."""
    small = periodic_box(n, dim=dim)
    sim = gsph.Simulation(small)
    assert len(sim._prepare().pairs.image_of) > 0
    big = gsph.Simulation(_tiled(small, k))
    assert len(big._prepare().pairs.image_of) == 0
    for _ in range(3):
        dt = sim.timestep()
        assert dt == pytest.approx(big.timestep(), rel=1e-12)
        sim.step(dt)
        big.step(dt)
    m = len(sim.pos)
    np.testing.assert_allclose(big.pos[:m], sim.pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(big.vel[:m], sim.vel, rtol=0, atol=1e-12)
    np.testing.assert_allclose(big.u[:m], sim.u, rtol=1e-12)
    np.testing.assert_allclose(big.h[:m], sim.h, rtol=1e-12)


def test_small_box_conserves_momentum_and_energy():
    """Each interaction with an image is one pair applied to both real particles."""
    sim = gsph.Simulation(periodic_box(5, dim=3, amp_v=0.3))
    sim.run(t_end=0.05, progress=False)
    d = sim.diagnostics()
    e = d["E_tot"].values
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-13
    mom = d["momentum"].values
    assert np.max(np.abs(mom - mom[0])) < 1e-14
    assert sim.step_count >= 3


THREAD_SCRIPT = r"""
import sys, numpy as np, gsph
sys.path.insert(0, "tests")
from conftest import periodic_box
sim = gsph.Simulation(periodic_box(6, dim=3))
for _ in range(2):
    sim.step()
np.savez(sys.argv[1], pos=sim.pos, vel=sim.vel, u=sim.u, h=sim.h)
"""


def test_small_box_bitwise_identical_for_1_and_2_threads(tmp_path):
    assert_thread_independent(THREAD_SCRIPT, tmp_path, ["pos", "vel", "u", "h"])
