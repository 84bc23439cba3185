"""Self-gravity: the Gaussian pair law, direct sum, Barnes-Hut tree and the gravity scenes."""
import math

import numpy as np
import pytest

from conftest import assert_thread_independent
from gsph.gravity import Direct, Tree, from_config, require_3d
from gsph.problems.gravity import evrard, plummer


def closed_form(r, H):
    """Force factor M(r)/r^3 and potential factor erf(r/H)/r, written out with math.erf."""
    if r == 0.0:
        return 4.0 / (3.0 * math.sqrt(math.pi) * H ** 3), 2.0 / (math.sqrt(math.pi) * H)
    x = r / H
    m = math.erf(x) - 2.0 / math.sqrt(math.pi) * x * math.exp(-x * x)
    return m / r ** 3, math.erf(x) / r


def two_body(r, h1, h2, m2=1.0, G=1.0):
    pos = np.array([[0.3, -0.2, 0.1], [0.3 + r, -0.2, 0.1]])
    return Direct().compute(pos, np.array([2.0, m2]), np.array([h1, h2]), G=G)


def plummer_cloud(n, seed=3):
    rng = np.random.default_rng(seed)
    r = 1.0 / np.sqrt(rng.uniform(0, 0.999, n) ** (-2.0 / 3.0) - 1.0)
    v = rng.normal(size=(n, 3))
    return r[:, None] * v / np.linalg.norm(v, axis=1)[:, None], rng


def rel_err(a, ref):
    return np.linalg.norm(a - ref, axis=1) / np.linalg.norm(ref, axis=1)


@pytest.mark.parametrize("x", [0.0, 0.05, 0.1, 0.2, 0.25, 0.3, 0.5, 1.0, 2.0, 3.0, 4.0,
                               6.0, 6.6, 10.0])
def test_pair_law_matches_closed_form(x):
    h1, h2, G, m2 = 0.3, 0.4, 2.5, 1.5
    H = math.hypot(h1, h2)
    r = x * H
    acc, phi = two_body(r, h1, h2, m2=m2, G=G)
    f, p = closed_form(r, H)
    # acceleration of particle 0 points to particle 1 (+x): G m2 f r
    # the closed form cancels for r << H (eps H^2/r^2): x >= 0.05 here, see the next test
    assert acc[0, 0] == pytest.approx(G * m2 * f * r, rel=1e-12, abs=0.0)
    assert phi[0] == pytest.approx(-G * m2 * p, rel=1e-12)
    assert np.all(acc[:, 1:] == 0.0)
    assert acc[1, 0] * 1.5 == pytest.approx(-2.0 * acc[0, 0], rel=1e-14, abs=1e-300)


def test_pair_law_small_r_series_against_high_precision():
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 40
    h1 = h2 = 0.5
    H = math.hypot(h1, h2)
    for x in (1e-8, 1e-4, 1e-3, 0.03, 0.1, 0.2499, 0.2501):
        r = x * H
        acc, phi = two_body(r, h1, h2)
        X = mpmath.mpf(x)
        m = mpmath.erf(X) - 2 / mpmath.sqrt(mpmath.pi) * X * mpmath.exp(-X * X)
        f = float(m / (X * H) ** 3)
        p = float(mpmath.erf(X) / (X * H))
        assert acc[0, 0] == pytest.approx(f * r, rel=1e-12)
        assert phi[0] == pytest.approx(-p, rel=1e-12)


@pytest.mark.parametrize("x", [4.0, 5.0, 8.0, 20.0])
def test_pair_law_newtonian_beyond_4H(x):
    H = math.sqrt(2.0) * 0.1
    r = x * H
    acc, phi = two_body(r, 0.1, 0.1)
    assert acc[0, 0] == pytest.approx(1.0 / r ** 2, rel=1e-6)
    assert phi[0] == pytest.approx(-1.0 / r, rel=1e-6)


def test_direct_action_reaction_and_coincident_points():
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(300, 3))
    pos[5] = pos[7]  # r = 0 exactly: finite, zero force between them
    mass = rng.uniform(0.5, 1.5, 300)
    h = rng.uniform(0.05, 0.3, 300)
    acc, phi = Direct().compute(pos, mass, h)
    assert np.all(np.isfinite(acc)) and np.all(np.isfinite(phi))
    scale = np.sum(mass[:, None] * np.abs(acc), axis=0)
    assert np.all(np.abs(np.sum(mass[:, None] * acc, axis=0)) < 1e-13 * scale)
    sub_acc, sub_phi = Direct().compute(pos, mass, h, targets=[7, 2])
    assert np.array_equal(sub_acc, acc[[7, 2]]) and np.array_equal(sub_phi, phi[[7, 2]])


def test_tree_matches_direct_on_plummer():
    n = 20000
    pos, rng = plummer_cloud(n)
    mass = np.full(n, 1.0 / n)
    h = 0.01 * np.ones(n)
    idx = rng.choice(n, 1500, replace=False)
    ref, ref_phi = Direct().compute(pos, mass, h, targets=idx)
    acc, phi = Tree().compute(pos, mass, h, targets=idx)
    err = rel_err(acc, ref)
    # measured 4.6e-4, 2.9e-3 and 4.3e-4
    assert np.median(err) <= 7e-4 and np.percentile(err, 99) <= 4e-3
    assert np.max(np.abs(phi / ref_phi - 1.0)) < 1e-3
    # all targets, or any subset in any order with repeats: the same sums bitwise
    full, full_phi = Tree().compute(pos, mass, h)
    assert np.array_equal(full[idx], acc) and np.array_equal(full_phi[idx], phi)
    some = np.r_[idx[::-7], idx[3]]
    sub, sub_phi = Tree().compute(pos, mass, h, targets=some)
    assert np.array_equal(sub, full[some]) and np.array_equal(sub_phi, full_phi[some])
    none = Tree().compute(pos, mass, h, targets=[])
    assert none[0].shape == (0, 3) and none[1].shape == (0,)


def test_tree_at_tiny_theta_is_the_direct_sum():
    """At theta = 1e-3 only nodes of one or two particles are taken whole (as point
    masses), so the tree sums the direct sum's pairs: Newtonian ones (tiny h, the
    vectorised point-mass loops) and softened ones (h = 0.3 for 10% of the particles, the
    exact pair law), and differs from it only where a pair between 4 H and 6.5 H is taken
    as Newtonian (5e-7 of that pair's term; 4e-10 of |a| here, measured)."""
    rng = np.random.default_rng(7)
    n = 2000
    pos = rng.normal(size=(n, 3))
    mass = rng.uniform(0.5, 1.5, n) / n
    h = np.where(rng.random(n) < 0.1, 0.3, 1e-4)
    acc, phi = Tree(theta=1e-3).compute(pos, mass, h)
    ref, ref_phi = Direct().compute(pos, mass, h)
    assert np.max(np.abs(acc - ref) / np.linalg.norm(ref, axis=1)[:, None]) < 3e-9
    assert np.max(np.abs(phi / ref_phi - 1.0)) < 1e-10
    # tiny h everywhere: the error falls at least as theta^3 (quadrupoles; monopoles'
    # theta^2 would give a ratio of 4): measured 6.3e-6 at 0.2 and 1.1e-4 at 0.4
    errs = [np.median(rel_err(Tree(theta=t).accelerations(pos, mass, 1e-4),
                              Direct().accelerations(pos, mass, 1e-4))) for t in (0.2, 0.4)]
    assert errs[0] < 1e-5 and 8 < errs[1] / errs[0] < 32


def test_tree_groups_are_runs_of_siblings():
    """Target groups tile the Morton-sorted particles, each at most group_size (or one
    leaf), and merged siblings fill them: the mean is over half of group_size."""
    from gsph.gravity.tree import _build, _groups, _morton_keys
    pos, _ = plummer_cloud(20000)
    keys = np.sort(_morton_keys(pos))
    for leaf_size, group_size in ((12, 32), (12, 64), (16, 8)):
        start, end, skip, leaf, parent = _build(keys, leaf_size)
        lo, hi = _groups(start, end, skip, leaf, parent, group_size)
        assert lo[0] == 0 and hi[-1] == len(pos) and np.array_equal(lo[1:], hi[:-1])
        assert np.all(hi - lo <= max(group_size, leaf_size))
        if group_size > leaf_size:
            assert np.mean(hi - lo) > 0.6 * group_size


def test_tree_uses_exact_pair_law_at_short_range():
    # softening much larger than the cloud: every pair is inside 4H, so the tree is exact
    rng = np.random.default_rng(2)
    pos = rng.uniform(-1, 1, (3000, 3))
    acc, phi = Tree(theta=1.0).compute(pos, 1.0, 1.0)
    ref, ref_phi = Direct().compute(pos, 1.0, 1.0)
    assert np.allclose(acc, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    assert np.allclose(phi, ref_phi, rtol=1e-12)


def test_softening_derivative_matches_finite_differences():
    """dphi_dh_i = dphi_i/dh_i = (1/m_i) dE_pot/dh_i (Direct, against central differences
    of phi_i) and the tree's, which sums it over the opened leaves only (every pair within
    4 H)."""
    rng = np.random.default_rng(6)
    n = 600
    pos = rng.normal(size=(n, 3))
    mass = rng.uniform(0.5, 1.5, n) / n
    h = rng.uniform(0.05, 0.3, n)
    acc, phi, dphi_dh = Direct().compute(pos, mass, h, G=2.0, dphi_dh=True)
    assert np.array_equal(Direct().compute(pos, mass, h, G=2.0)[0], acc)
    order = np.argsort(dphi_dh)
    for i in (order[-1], order[-50], order[n // 2]):
        eps = 1e-5 * h[i]
        side = []
        for sgn in (1, -1):
            hh = h.copy()
            hh[i] += sgn * eps
            side.append(Direct().compute(pos, mass, hh, G=2.0, targets=[i])[1][0])
        assert (side[0] - side[1]) / (2 * eps) == pytest.approx(dphi_dh[i], rel=1e-7)
    tree = Tree().compute(pos, mass, h, G=2.0, dphi_dh=True)[2]
    assert np.max(np.abs(tree - dphi_dh)) < 1e-7 * np.max(dphi_dh)


@pytest.mark.slow
@pytest.mark.parametrize("scene", ["plummer", "cube"])
def test_tree_default_theta_on_1e5(scene):
    n = 100000
    pos, rng = plummer_cloud(n, seed=5)
    if scene == "cube":
        pos = rng.random((n, 3))
    mass = np.full(n, 1.0 / n)
    idx = rng.choice(n, 3000, replace=False)
    err = rel_err(Tree().accelerations(pos, mass, 1e-3, targets=idx),
                  Direct().accelerations(pos, mass, 1e-3, targets=idx))
    assert np.median(err) <= 1e-3 and np.percentile(err, 99) <= 5e-3


THREAD_SCRIPT = r"""
import sys, numpy as np
from gsph.gravity import Tree
rng = np.random.default_rng(4)
pos = rng.normal(size=(30000, 3))
acc, phi, dphi_dh = Tree().compute(pos, rng.uniform(0.5, 1, 30000),
                                   rng.uniform(0.01, 0.1, 30000), dphi_dh=True)
# tiny softening: the vectorised point-mass and multipole loops carry the sums
fast, fast_phi = Tree(theta=0.5).compute(pos, 1.0, 1e-4, targets=np.arange(0, 30000, 3))
np.savez(sys.argv[1], acc=acc, phi=phi, dphi_dh=dphi_dh, fast=fast, fast_phi=fast_phi)
"""


def test_tree_bitwise_identical_for_1_and_2_threads(tmp_path):
    assert_thread_independent(THREAD_SCRIPT, tmp_path, ["acc", "phi", "dphi_dh", "fast",
                                                         "fast_phi"])


@pytest.mark.parametrize("solver", [Direct(), Tree()])
def test_input_validation(solver):
    pos = np.zeros((4, 3))
    pos[:, 0] = np.arange(4)
    with pytest.raises(ValueError, match="3D Green"):
        solver.accelerations(pos[:, :2], 1.0, 0.1)
    with pytest.raises(ValueError, match="shape"):
        solver.accelerations(pos, np.ones(3), 0.1)
    with pytest.raises(ValueError, match="finite"):
        solver.accelerations(np.where(pos == 3, np.nan, pos), 1.0, 0.1)
    with pytest.raises(ValueError, match="h must be > 0"):
        solver.accelerations(pos, 1.0, np.array([0.1, 0.1, 0.0, 0.1]))
    with pytest.raises(ValueError, match="mass must be >= 0"):
        solver.accelerations(pos, -1.0, 0.1)
    with pytest.raises(ValueError, match="targets"):
        solver.accelerations(pos, 1.0, 0.1, targets=[4])
    with pytest.raises(ValueError, match="targets"):
        solver.accelerations(pos, 1.0, 0.1, targets=[0.5])
    with pytest.raises(ValueError, match="G"):
        solver.accelerations(pos, 1.0, 0.1, G=-1.0)


def test_require_3d_configs_and_repr():
    require_3d(3)
    for dim in (1, 2):
        with pytest.raises(ValueError, match="1D/2D scenes are not supported"):
            require_3d(dim)
    for solver in (Direct(), Tree(theta=0.45, leaf_size=8, group_size=16),
                   Direct(dh_terms=True)):
        cfg = solver.config()
        assert cfg["kind"] == solver.kind and solver.name == "gravity"
        assert repr(from_config(cfg)) == repr(solver)
        assert from_config(cfg).dh_terms == solver.dh_terms
    assert repr(Tree(dh_terms=True)) == "Tree(theta=0.7, leaf_size=12, group_size=32, " \
                                        "dh_terms=True)"
    cfg = Direct().config()
    del cfg["dh_terms"]  # a config written before the option existed
    assert from_config(cfg).dh_terms is False
    with pytest.raises(ValueError, match="unknown gravity"):
        from_config({"kind": "fmm"})
    with pytest.raises(ValueError, match="theta"):
        Tree(theta=1.5)
    with pytest.raises(ValueError, match="fixed softening has no dh/dx"):
        Tree(softening=0.05, dh_terms=True)
    with pytest.raises(ValueError, match="True or False"):
        Direct(dh_terms="yes")


def test_plummer_scene_mass_and_virial_ratio():
    s = plummer(n=10000, seed=0)
    p = s.particles.arrays
    assert s.dim == 3 and s.gamma == pytest.approx(5.0 / 3.0)
    assert p.mass.sum() == pytest.approx(1.0, rel=1e-12)
    r = np.sort(np.linalg.norm(p.pos, axis=1))
    # half-mass radius of a Plummer sphere: a / sqrt(2^(2/3) - 1) = 1.305 a (noise ~1%)
    assert r[len(r) // 2] == pytest.approx(1.0 / math.sqrt(2 ** (2 / 3) - 1), rel=0.03)
    _, phi = Direct().compute(p.pos, p.mass, 1e-4)
    w = 0.5 * np.sum(p.mass * phi)
    t = 0.5 * np.sum(p.mass * np.sum(p.vel ** 2, axis=1))
    assert w == pytest.approx(-3 * math.pi / 32, rel=0.02)
    assert 2 * t / abs(w) == pytest.approx(1.0, abs=0.03)


def test_evrard_scene_profile_and_potential_energy():
    s = evrard(n=5000, seed=1)
    p = s.particles.arrays
    assert s.reference == {"kind": "evrard"} and s.t_end == 3.0
    assert s.gamma == pytest.approx(5.0 / 3.0)
    assert np.all(p.u == 0.05) and np.all(p.vel == 0.0)
    assert p.mass.sum() == pytest.approx(1.0, rel=1e-12)
    r = np.linalg.norm(p.pos, axis=1)
    assert r.max() < 1.0
    for x in np.linspace(0.1, 1.0, 19):
        # lattice shells hold up to ~100 of the 4900 particles: steps of ~0.02 in M(<r)
        assert np.mean(r < x) == pytest.approx(x * x, abs=0.02)
    _, phi = Direct().compute(p.pos, p.mass, p.h)
    e_pot = 0.5 * np.sum(p.mass * phi)
    # -2/3 for the smooth profile; softening (h ~ 0.03-0.1) makes it less negative
    assert -2.0 / 3.0 < e_pot < -2.0 / 3.0 + 0.02
