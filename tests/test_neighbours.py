"""Tests for gsph.neighbours.find_pairs against a brute-force reference."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from gsph.neighbours import PairList, find_pairs

BOX_LO = np.zeros(3)
BOX_HI = np.ones(3)


def brute_pairs(pos, reach, dim, lo, hi, periodic, n_real=None):
    """O(N^2) reference: {(a, b): pos[a] - pos[b]} for a < b (minimum image)."""
    n = pos.shape[0]
    n_real = n if n_real is None else n_real
    d = pos[:, None, :] - pos[None, :, :]
    d[..., dim:] = 0.0
    for k in range(dim):
        if periodic[k]:
            box = hi[k] - lo[k]
            dk = d[..., k]
            dk = np.where(dk > 0.5 * box, dk - box, dk)
            dk = np.where(dk < -0.5 * box, dk + box, dk)
            d[..., k] = dk
    r = np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2 + d[..., 2] ** 2)
    keep = r < np.maximum(reach[:, None], reach[None, :])
    keep &= np.triu(np.ones((n, n), dtype=bool), 1)
    keep &= (np.arange(n)[:, None] < n_real) | (np.arange(n)[None, :] < n_real)
    a, b = np.nonzero(keep)
    return {(int(x), int(y)): d[x, y] for x, y in zip(a, b)}


def check_against_brute(pl, pos, reach, dim, lo, hi, periodic, n_real=None):
    ref = brute_pairs(pos, reach, dim, lo, hi, periodic, n_real)
    got = list(zip(np.minimum(pl.i, pl.j).tolist(), np.maximum(pl.i, pl.j).tolist()))
    assert len(got) == len(set(got)), "a pair appears twice"
    assert set(got) == set(ref)
    assert pl.n_pairs == len(ref)
    want = np.array([ref[key] for key in got]).reshape(-1, 3)
    want = np.where((pl.i < pl.j)[:, None], want, -want)
    np.testing.assert_allclose(pl.dx, want, rtol=0, atol=1e-14)
    np.testing.assert_allclose(pl.r, np.sqrt((pl.dx ** 2).sum(axis=1)), rtol=0,
                               atol=1e-14)
    assert np.all(pl.dx[:, dim:] == 0.0)
    check_csr(pl, pos.shape[0])


def check_csr(pl, n):
    assert pl.offsets.shape == (n + 1,) and pl.offsets[0] == 0
    assert pl.offsets[-1] == 2 * pl.n_pairs
    assert np.all(np.diff(pl.offsets) >= 0)
    np.testing.assert_array_equal(pl.neighbour_counts(), np.diff(pl.offsets))
    row = np.repeat(np.arange(n), np.diff(pl.offsets))
    # Rows sorted by pair index; row particle and other consistent with sign.
    same_row = row[1:] == row[:-1]
    assert np.all(pl.pair[1:][same_row] > pl.pair[:-1][same_row])
    plus = pl.sign == 1.0
    assert np.all(plus | (pl.sign == -1.0))
    np.testing.assert_array_equal(np.where(plus, pl.i[pl.pair], pl.j[pl.pair]), row)
    np.testing.assert_array_equal(np.where(plus, pl.j[pl.pair], pl.i[pl.pair]),
                                  pl.other)
    # Each pair exactly twice, once with each sign.
    np.testing.assert_array_equal(np.bincount(pl.pair[plus], minlength=pl.n_pairs), 1)
    np.testing.assert_array_equal(np.bincount(pl.pair[~plus], minlength=pl.n_pairs), 1)


def random_pos(rng, n, dim):
    pos = np.zeros((n, 3))
    pos[:, :dim] = rng.random((n, dim))
    return pos


def typical_reach(n, dim, nngb=20):
    """Reach giving about `nngb` neighbours in the unit box."""
    unit = {1: 2.0, 2: np.pi, 3: 4.0 / 3.0 * np.pi}[dim]
    return (nngb / (unit * n)) ** (1.0 / dim)


PERIODIC = {
    "open": (False, False, False),
    "periodic": (True, True, True),
    "mixed": (True, False, True),
}


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("case", sorted(PERIODIC))
def test_matches_brute_force(dim, case):
    rng = np.random.default_rng(10 * dim + len(case))
    n = 400
    pos = random_pos(rng, n, dim)
    reach = typical_reach(n, dim) * rng.uniform(0.7, 1.3, n)
    per = PERIODIC[case]
    pl = find_pairs(pos, reach, dim, BOX_LO, BOX_HI, per)
    assert isinstance(pl, PairList)
    check_against_brute(pl, pos, reach, dim, BOX_LO, BOX_HI, per)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_equal_reach_and_near_faces(dim):
    """Particles hugging the faces so that most pairs go through the wrap."""
    rng = np.random.default_rng(dim)
    n = 300
    h = 0.08
    pos = random_pos(rng, n, dim)
    side = rng.random((n, dim)) < 0.5
    pos[:, :dim] = np.where(side, pos[:, :dim] * h, 1.0 - pos[:, :dim] * h)
    pos[:, :dim] = np.minimum(pos[:, :dim], np.nextafter(1.0, 0.0))
    pos[0, :dim] = 0.0  # exactly on the lower face
    reach = np.full(n, h)
    lo = np.array([0.0, -1.0, 0.0])
    hi = np.array([1.0, 1.0, 1.0])
    per = (True, True, True)
    pl = find_pairs(pos, reach, dim, lo, hi, per)
    check_against_brute(pl, pos, reach, dim, lo, hi, per)
    wrapped = np.abs(pl.dx).max(axis=1) < np.abs(pos[pl.i] - pos[pl.j]).max(axis=1)
    assert wrapped.any()


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("periodic", [False, True])
def test_two_populations_factor_50(dim, periodic):
    rng = np.random.default_rng(7 + dim)
    n = 600
    pos = random_pos(rng, n, dim)
    small = 0.4 / 50.0  # big reach 0.4 still fits the unit periodic box
    reach = np.where(rng.random(n) < 0.1, 50.0 * small, small)
    # A dense clump of small-reach particles so they have small neighbours too.
    pos[:200, :dim] = 0.3 + 0.1 * pos[:200, :dim]
    per = (periodic,) * 3
    pl = find_pairs(pos, reach, dim, BOX_LO, BOX_HI, per)
    check_against_brute(pl, pos, reach, dim, BOX_LO, BOX_HI, per)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_log_uniform_reach_mixture(dim):
    rng = np.random.default_rng(3 * dim)
    n = 400
    pos = random_pos(rng, n, dim)
    reach = typical_reach(n, dim, nngb=3) * 10.0 ** rng.uniform(0.0, 2.0, n)
    reach = np.minimum(reach, 0.49)
    reach[:50] = reach[50]  # plenty of exact ties too
    per = (True, False, True)
    pl = find_pairs(pos, reach, dim, BOX_LO, BOX_HI, per)
    check_against_brute(pl, pos, reach, dim, BOX_LO, BOX_HI, per)


@pytest.mark.parametrize("periodic", [False, True])
def test_ghost_ghost_pairs_skipped(periodic):
    rng = np.random.default_rng(5)
    n, n_real = 400, 250
    pos = random_pos(rng, n, 3)
    reach = typical_reach(n, 3) * rng.uniform(0.5, 2.0, n)
    per = (periodic,) * 3
    pl = find_pairs(pos, reach, 3, BOX_LO, BOX_HI, per, n_real=n_real)
    check_against_brute(pl, pos, reach, 3, BOX_LO, BOX_HI, per, n_real=n_real)
    assert not np.any((pl.i >= n_real) & (pl.j >= n_real))
    assert np.any((pl.i >= n_real) | (pl.j >= n_real))
    full = find_pairs(pos, reach, 3, BOX_LO, BOX_HI, per)
    assert full.n_pairs > pl.n_pairs
    none_real = find_pairs(pos, reach, 3, BOX_LO, BOX_HI, per, n_real=0)
    assert none_real.n_pairs == 0


def test_open_box_ignores_lo_hi_and_extra_columns():
    rng = np.random.default_rng(11)
    n = 300
    pos = random_pos(rng, n, 2) * 5.0 - 2.0
    pos[:, 2] = np.nan  # beyond dim: must be ignored
    reach = np.full(n, 0.4)
    pl = find_pairs(pos, reach, 2, lo=[0.0, 0.0, 0.0], hi=[1.0, 1.0, 1.0])
    clean = pos.copy()
    clean[:, 2] = 0.0
    check_against_brute(pl, clean, reach, 2, BOX_LO, BOX_HI, (False,) * 3)
    pl2 = find_pairs(clean, reach, 2)
    np.testing.assert_array_equal(pl.i, pl2.i)
    np.testing.assert_array_equal(pl.j, pl2.j)


def test_degenerate_inputs():
    # One particle, coincident particles, a flat 3D set.
    pl = find_pairs(np.zeros((1, 3)), [1.0], 3)
    assert pl.n_pairs == 0 and pl.offsets.tolist() == [0, 0]
    pl = find_pairs(np.zeros((4, 3)), np.ones(4), 3)
    assert pl.n_pairs == 6 and np.all(pl.r == 0.0)
    check_csr(pl, 4)
    rng = np.random.default_rng(2)
    pos = random_pos(rng, 200, 2)
    reach = np.full(200, 0.1)
    pl = find_pairs(pos, reach, 3)
    check_against_brute(pl, pos, reach, 3, BOX_LO, BOX_HI, (False,) * 3)


def test_csr_and_sign_convention():
    rng = np.random.default_rng(4)
    n = 300
    pos = random_pos(rng, n, 3)
    reach = 0.1 * rng.uniform(0.5, 3.0, n)
    pl = find_pairs(pos, reach, 3, BOX_LO, BOX_HI, (True,) * 3)
    counts = pl.neighbour_counts()  # before the (lazy) CSR view exists
    np.testing.assert_array_equal(counts, np.diff(pl.offsets))
    assert repr(pl) == f"PairList(n_particles={n}, n_pairs={pl.n_pairs})"
    check_csr(pl, n)
    for a in (0, 17, 123):
        rows = slice(pl.offsets[a], pl.offsets[a + 1])
        xab = pl.sign[rows, None] * pl.dx[pl.pair[rows]]
        want = pos[a] - pos[pl.other[rows]]
        want -= np.round(want)  # minimum image in the unit box
        np.testing.assert_allclose(xab, want, rtol=0, atol=1e-14)


def _fields(pl):
    return [pl.i, pl.j, pl.dx, pl.r, pl.offsets, pl.pair, pl.other, pl.sign]


def test_bitwise_deterministic():
    rng = np.random.default_rng(8)
    n = 3000
    pos = random_pos(rng, n, 3)
    reach = 0.03 * 10.0 ** rng.uniform(0.0, 1.0, n)
    args = (pos, reach, 3, BOX_LO, BOX_HI, (True, True, False))
    a = find_pairs(*args, n_real=2500)
    b = find_pairs(*args, n_real=2500)
    for x, y in zip(_fields(a), _fields(b)):
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes()


@pytest.mark.parametrize("nchunk", [1, 2, 3, 7])
def test_csr_independent_of_chunking(nchunk):
    import gsph.neighbours as nbm

    rng = np.random.default_rng(9)
    n = 2000
    pos = random_pos(rng, n, 3)
    reach = 0.05 * 10.0 ** rng.uniform(0.0, 0.7, n)
    pl = find_pairs(pos, reach, 3, BOX_LO, BOX_HI, (True, False, True), n_real=1800)
    # Recover the finder slot order: pairs are grouped by i in slot order.
    first = np.r_[0, np.flatnonzero(np.diff(pl.i)) + 1]
    finders = pl.i[first]
    order = np.r_[finders, np.setdiff1d(np.arange(n), finders)]
    poff = np.zeros(n + 1, np.int64)
    poff[1:len(first) + 1] = np.r_[first[1:], pl.n_pairs]
    poff[len(first) + 1:] = pl.n_pairs
    for build in ("parallel", "serial"):
        out = [np.empty_like(pl.pair), np.empty_like(pl.other), np.empty_like(pl.sign)]
        if build == "parallel":
            offsets = nbm._build_csr(pl.i, pl.j, poff, order, nchunk, *out)
        else:
            offsets = nbm._build_csr_serial(pl.i, pl.j, n, *out)
        assert offsets.tobytes() == pl.offsets.tobytes()
        for x, y in zip(out, (pl.pair, pl.other, pl.sign)):
            assert x.tobytes() == y.tobytes()


def test_same_result_for_1_and_2_threads(tmp_path):
    script = textwrap.dedent("""
        import sys
        import numpy as np
        from gsph.neighbours import find_pairs
        rng = np.random.default_rng(21)
        n = 4000
        pos = rng.random((n, 3))
        reach = 0.06 * 10.0 ** rng.uniform(0.0, 0.8, n)
        pl = find_pairs(pos, reach, 3, np.zeros(3), np.ones(3), (True, False, True),
                        n_real=3500)
        np.savez(sys.argv[1], i=pl.i, j=pl.j, dx=pl.dx, r=pl.r, offsets=pl.offsets,
                 pair=pl.pair, other=pl.other, sign=pl.sign)
    """)
    out = {}
    for nthreads in (1, 2):
        path = tmp_path / f"t{nthreads}.npz"
        env = dict(os.environ, NUMBA_NUM_THREADS=str(nthreads))
        subprocess.run([sys.executable, "-c", script, str(path)], env=env, check=True,
                       timeout=600)
        with np.load(path) as f:
            out[nthreads] = {k: f[k] for k in f.files}
    assert out[1]["i"].size > 0
    for k in out[1]:
        assert out[1][k].tobytes() == out[2][k].tobytes(), k


def _raises(match, *args, **kwargs):
    with pytest.raises(ValueError, match=match):
        find_pairs(*args, **kwargs)


def test_validation_errors():
    rng = np.random.default_rng(0)
    pos = rng.random((10, 3))
    reach = np.full(10, 0.1)
    per = (True, True, True)
    bad = pos.copy()
    bad[3, 1] = np.nan
    _raises(r"pos.*non-finite.*index 3", bad, reach, 3)
    badr = reach.copy()
    badr[4] = np.inf
    _raises(r"reach.*non-finite.*index 4", pos, badr, 3)
    badr[4] = 0.0
    _raises(r"reach must be > 0.*\[4\]", pos, badr, 3)
    out = pos.copy()
    out[6, 2] = 1.0
    _raises(r"particle 6 lies outside the periodic box", out, reach, 3, BOX_LO, BOX_HI,
            per)
    out[6, 2] = -1e-12
    _raises(r"particle 6 lies outside", out, reach, 3, BOX_LO, BOX_HI, per)
    _raises(r"shape \(N, 3\)", pos[:, :2], reach, 2)
    _raises(r"shape \(N, 3\)", pos[0], reach[:1], 3)
    _raises(r"reach must have shape", pos, reach[:5], 3)
    _raises(r"zero particles", np.zeros((0, 3)), np.zeros(0), 3)
    _raises(r"dim must be", pos, reach, 4)
    _raises(r"lo and hi are required", pos, reach, 3, periodic=per)
    _raises(r"lo < hi", pos, reach, 3, BOX_HI, BOX_LO, per)
    _raises(r"n_real", pos, reach, 3, n_real=11)
    _raises(r"periodic must hold 3", pos, reach, 3, periodic=(True,))
    _raises(r"periodic must hold 3", pos, reach, 3, periodic=True)
    # A periodic dimension beyond dim is not checked.
    flat = pos.copy()
    flat[:, 2] = 7.0
    find_pairs(flat, reach, 2, BOX_LO, BOX_HI, per)
