"""The neighbour search restricted to some rows (``find_pairs(..., rows=)``): exactly the
pairs of the full search that touch the rows, each once and oriented as the full search
finds it, in 1D-3D, open, periodic, with wall ghosts, unequal reach and small periodic
boxes with images."""
import numpy as np
import pytest

from gsph.neighbours import find_pairs


def restricted_equals_full(pos, reach, dim, rows, **kw):
    """Assert that the restricted search gives the full search's pairs touching ``rows``
    (ghosts and images count as the point they are / copy), each once with the same
    ``i``, and that a second search gives them in the same order."""
    full = find_pairs(pos, reach, dim, **kw)
    real_of = np.concatenate([np.arange(len(pos)), full.image_of])
    want = full.touching(rows, real_of=real_of)
    got = find_pairs(pos, reach, dim, rows=rows, **kw)
    assert got.n_pairs == want.n_pairs
    key = lambda pl: pl.i.astype(np.int64) * len(full.pos) + pl.j
    assert np.array_equal(np.sort(key(got)), np.sort(key(want)))
    again = find_pairs(pos, reach, dim, rows=rows, **kw)
    assert np.array_equal(again.i, got.i) and np.array_equal(again.j, got.j)
    assert np.array_equal(got.image_of, full.image_of)
    assert np.array_equal(got.pos, full.pos) and np.array_equal(got.owner, full.owner)
    hit = rows[real_of]
    assert np.array_equal(got.rows, hit)
    # and no pair is missing: every pair with a row is there (count them directly)
    assert want.n_pairs == int(np.count_nonzero(hit[full.i] | hit[full.j]))
    return got


def cloud(rng, n, dim, spread=1.0):
    pos = np.zeros((n, 3))
    pos[:, :dim] = rng.random((n, dim))
    return pos, spread


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("periodic", [False, True])
def test_rows_give_the_full_search_pairs(dim, periodic):
    rng = np.random.default_rng(10 * dim + periodic)
    n = {1: 300, 2: 600, 3: 900}[dim]
    pos, _ = cloud(rng, n, dim)
    # unequal reach over a factor 8 (several reach levels), mean ~25 neighbours
    base = {1: 0.04, 2: 0.06, 3: 0.12}[dim]
    reach = base * np.exp2(rng.uniform(-1.5, 1.5, n))
    kw = dict(lo=np.zeros(3), hi=np.ones(3), periodic=(periodic,) * 3)
    for frac in (0.0, 0.02, 0.2, 0.6):  # 0.6: the full search and touching
        rows = rng.random(n) < frac
        got = restricted_equals_full(pos, reach, dim, rows, **kw)
        if not rows.any():
            assert got.n_pairs == 0
    # a compact region of rows: the cost is that of the rows' pairs
    rows = np.linalg.norm(pos[:, :dim] - 0.5, axis=1) < 0.15
    restricted_equals_full(pos, reach, dim, rows, **kw)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_uniform_reach_half_space_levels(dim):
    """Nearly uniform reach: one level searched by half-space (its own pair rule)."""
    rng = np.random.default_rng(dim)
    n = {1: 200, 2: 400, 3: 700}[dim]
    pos, _ = cloud(rng, n, dim)
    reach = {1: 0.03, 2: 0.08, 3: 0.15}[dim] * (1.0 + 0.01 * rng.random(n))
    kw = dict(lo=np.zeros(3), hi=np.ones(3), periodic=(True, False, True))
    restricted_equals_full(pos, reach, dim, rng.random(n) < 0.1, **kw)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_wall_ghosts(dim):
    """Ghosts (index >= n_real) pair only with real particles; a row may be a ghost."""
    rng = np.random.default_rng(5 + dim)
    n_real = {1: 200, 2: 400, 3: 600}[dim]
    pos, _ = cloud(rng, n_real, dim)
    h = {1: 0.03, 2: 0.08, 3: 0.15}[dim]
    near = pos[:, 0] < h
    ghosts = pos[near].copy()
    ghosts[:, 0] *= -1.0  # mirrored at the wall x = 0
    pos = np.concatenate([pos, ghosts])
    reach = h * np.exp2(rng.uniform(-0.5, 0.5, len(pos)))
    rows = rng.random(len(pos)) < 0.2
    got = restricted_equals_full(pos, reach, dim, rows, n_real=n_real)
    assert np.any(got.i >= n_real) or np.any(got.j >= n_real)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_small_periodic_box_with_images(dim):
    """Reach beyond half the box: periodic images (counted as the particle they copy)."""
    rng = np.random.default_rng(20 + dim)
    n = {1: 12, 2: 30, 3: 40}[dim]
    pos, _ = cloud(rng, n, dim)
    reach = 0.7 * np.exp2(rng.uniform(-0.3, 0.3, n))
    kw = dict(lo=np.zeros(3), hi=np.ones(3), periodic=(True, True, True))
    for seed in range(3):
        rows = np.random.default_rng(seed).random(n) < 0.25
        got = restricted_equals_full(pos, reach, dim, rows, **kw)
        assert len(got.image_of) > 0


def test_all_rows_is_the_full_search():
    rng = np.random.default_rng(3)
    pos, _ = cloud(rng, 500, 2)
    reach = np.full(500, 0.07)
    full = find_pairs(pos, reach, 2)
    got = find_pairs(pos, reach, 2, rows=np.ones(500, bool))
    assert got.rows is None and np.array_equal(got.i, full.i) and \
        np.array_equal(got.j, full.j)


def test_rows_must_be_a_mask_of_the_particles():
    pos = np.zeros((4, 3))
    pos[:, 0] = np.arange(4)
    with pytest.raises(ValueError, match="boolean mask of shape"):
        find_pairs(pos, np.full(4, 1.5), 1, rows=np.array([0, 1]))
    with pytest.raises(ValueError, match="boolean mask of shape"):
        find_pairs(pos, np.full(4, 1.5), 1, rows=np.ones(3, bool))
