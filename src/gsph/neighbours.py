"""Cell-list neighbour search for SPH particle pairs.

The search finds every unordered pair ``{a, b}`` with
``r_ab < max(reach_a, reach_b)`` (minimum image in periodic dimensions),
each pair exactly once, and returns it both as a flat pair list and as a
per-particle CSR structure.

Strategy
--------
Particles are split into *reach levels*: level ``k`` holds the particles
with ``2**k <= reach / min(reach) < 2**(k+1)`` (empty levels are dropped).
Each level has its own uniform cell grid, sized from the largest reach in
that level and capped at ``O(number of particles in the level)`` cells.
A pair of two particles in the same level is found by its larger-reach
member (ties: smaller index), which scans its own level within its own
reach.  A pair spanning two levels is found by the smaller-reach member,
which scans each higher level within that level's largest reach.  So no
particle ever scans a grid whose cells are much smaller than its search
radius, and very unequal reach costs only a few extra grid lookups.

All kernels are deterministic: parallel loops only run a count pass and a
fill pass into pre-computed, disjoint output slots.
"""

import math

import numba as nb
import numpy as np

__all__ = ["PairList", "find_pairs"]

# Cells per largest reach of a level, by dimension (tuning constants).
_SUBDIV = {1: 2.0, 2: 2.0, 3: 2.0}
# At most this many cells per particle of a level (plus a small floor).
_CELLS_PER_PARTICLE = 2
_MIN_CELLS = 64


class PairList:
    """Neighbour pairs and their per-particle CSR view.

    Attributes
    ----------
    i, j : ndarray of int64, shape (P,)
        Pair members.  Pairs are ordered by ``i`` ascending (``i`` is the
        particle whose search found the pair; it carries no other meaning).
    dx : ndarray of float64, shape (P, 3)
        ``pos[i] - pos[j]`` with the minimum image in periodic dimensions;
        columns beyond ``dim`` are zero.
    r : ndarray of float64, shape (P,)
        ``|dx|``.
    offsets : ndarray of int64, shape (N + 1,)
        Row ``a`` of the CSR view is ``offsets[a]:offsets[a + 1]``.
    pair, other : ndarray of int64, shape (2P,)
        Pair index and the other particle of each CSR entry; within a row,
        entries are sorted by pair index.
    sign : ndarray of float64, shape (2P,)
        ``+1.0`` if the row particle is ``i`` of the pair, ``-1.0`` if it is
        ``j``, so ``sign * dx[pair] == pos[row] - pos[other]`` (minimum image).
    """

    __slots__ = ("i", "j", "dx", "r", "offsets", "pair", "other", "sign")

    def __init__(self, i, j, dx, r, offsets, pair, other, sign):
        self.i, self.j, self.dx, self.r = i, j, dx, r
        self.offsets, self.pair, self.other, self.sign = offsets, pair, other, sign

    @property
    def n_pairs(self):
        """int: Number of pairs ``P``."""
        return int(self.i.shape[0])

    def neighbour_counts(self):
        """Return the number of pairs of each particle.

        Returns
        -------
        ndarray of int64, shape (N,)
        """
        return np.diff(self.offsets)

    def __repr__(self):
        return f"PairList(n_particles={self.offsets.shape[0] - 1}, n_pairs={self.n_pairs})"


# --------------------------------------------------------------------------
# Numba kernels
# --------------------------------------------------------------------------


@nb.njit(cache=True)
def _bin_and_sort(p3, level, lo, inv, ncell, cell_base):
    """Cell key of every particle, then a stable counting sort by key."""
    n = p3.shape[0]
    nkeys = cell_base[-1]
    key = np.empty(n, np.int64)
    for a in range(n):
        lv = level[a]
        c = 0
        for d in range(2, -1, -1):
            nd = ncell[lv, d]
            k = 0
            if nd > 1:
                k = math.floor((p3[a, d] - lo[d]) * inv[lv, d])
                if k < 0:
                    k = 0
                elif k >= nd:
                    k = nd - 1
            c = c * nd + k
        key[a] = cell_base[lv] + c
    start = np.zeros(nkeys + 1, np.int64)
    for a in range(n):
        start[key[a] + 1] += 1
    for k in range(nkeys):
        start[k + 1] += start[k]
    cursor = start[:-1].copy()
    order = np.empty(n, np.int64)
    for a in range(n):
        k = key[a]
        order[cursor[k]] = a
        cursor[k] += 1
    return order, start


@nb.njit(cache=True, inline="always")
def _cell_range(x, rs, lo, inv, n, per):
    """Cell index range ``[c0, c1]`` covering ``[x - rs, x + rs]``.

    Returns ``(c0, c1, full)``; ``full`` means the whole periodic row is
    scanned once (indices are then in ``[0, n)``, no unwrapping needed).
    Periodic ranges are otherwise unwrapped (may leave ``[0, n)``).
    """
    if n == 1:
        return 0, 0, True
    c0 = math.floor((x - rs - lo) * inv)
    c1 = math.floor((x + rs - lo) * inv)
    if per:
        if c1 - c0 + 1 >= n:
            return 0, n - 1, True
        return c0, c1, False
    if c0 < 0:
        c0 = 0
    if c1 > n - 1:
        c1 = n - 1
    return c0, c1, False


@nb.njit(cache=True, inline="always")
def _slab_gap(x, c, lo, cs):
    """Distance from ``x`` to the slab of (unwrapped) cell ``c``."""
    s0 = lo + c * cs
    g = s0 - x
    if g > 0.0:
        return g
    g = x - (s0 + cs)
    if g > 0.0:
        return g
    return 0.0


@nb.njit(cache=True, inline="always")
def _image(d, w, h):
    """Minimum image of a coordinate difference (``w = 0`` when open)."""
    return d - (w if d > h else 0.0) + (w if d < -h else 0.0)


@nb.njit(cache=True)
def _count_gather(s0, s1, x0, x1, x2, sp4, wrap, half):
    """Count candidates ``s0:s1`` closer than their own reach."""
    c = 0
    for s in range(s0, s1):
        d0 = _image(x0 - sp4[s, 0], wrap[0], half[0])
        d1 = _image(x1 - sp4[s, 1], wrap[1], half[1])
        d2 = _image(x2 - sp4[s, 2], wrap[2], half[2])
        c += math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < sp4[s, 3]
    return c


@nb.njit(cache=True)
def _count_scatter(s0, s1, t, x0, x1, x2, rb, sp4, wrap, half):
    """Count same-level candidates ``s0:s1`` owned by the finder."""
    c = 0
    for s in range(s0, s1):
        d0 = _image(x0 - sp4[s, 0], wrap[0], half[0])
        d1 = _image(x1 - sp4[s, 1], wrap[1], half[1])
        d2 = _image(x2 - sp4[s, 2], wrap[2], half[2])
        ra = sp4[s, 3]
        c += (math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < rb) & (
            (ra < rb) | ((ra == rb) & (s > t)))
    return c


@nb.njit(cache=True)
def _fill_run(s0, s1, t, x0, x1, x2, rb, gather, sp4, sidx, wrap, half, k, kend,
              oj, odx, orr):
    """Write the accepted candidates of ``s0:s1`` from slot ``k`` (branch-free:
    every candidate is written, and the slot only advances when accepted)."""
    for s in range(s0, s1):
        d0 = _image(x0 - sp4[s, 0], wrap[0], half[0])
        d1 = _image(x1 - sp4[s, 1], wrap[1], half[1])
        d2 = _image(x2 - sp4[s, 2], wrap[2], half[2])
        r = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        ra = sp4[s, 3]
        if gather:
            ok = r < ra
        else:
            ok = (r < rb) & ((ra < rb) | ((ra == rb) & (s > t)))
        if k < kend:
            oj[k] = sidx[s]
            odx[k, 0] = d0
            odx[k, 1] = d1
            odx[k, 2] = d2
            orr[k] = r
        k += ok
    return k


@nb.njit(cache=True, inline="always")
def _scan_run(s0, s1, t, x0, x1, x2, rb, gather, ghost_b, n_real, sp4, sidx,
              wrap, half, write, k, kend, oj, odx, orr):
    """Test sorted candidates ``s0:s1`` against the finder at sorted slot ``t``.

    Returns the updated pair counter ``k``; writes pairs if `write`.
    Same-level pairs belong to the larger reach (ties: smaller sorted slot);
    cross-level pairs are found by the smaller reach (`gather`).
    """
    if not ghost_b:
        if write:
            return _fill_run(s0, s1, t, x0, x1, x2, rb, gather, sp4, sidx, wrap, half,
                             k, kend, oj, odx, orr)
        if gather:
            return k + _count_gather(s0, s1, x0, x1, x2, sp4, wrap, half)
        return k + _count_scatter(s0, s1, t, x0, x1, x2, rb, sp4, wrap, half)
    # Ghost finder: real candidates only.
    for s in range(s0, s1):
        if sidx[s] >= n_real:
            continue
        d0 = _image(x0 - sp4[s, 0], wrap[0], half[0])
        d1 = _image(x1 - sp4[s, 1], wrap[1], half[1])
        d2 = _image(x2 - sp4[s, 2], wrap[2], half[2])
        r = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        ra = sp4[s, 3]
        if gather:
            ok = r < ra
        else:
            ok = (r < rb) & ((ra < rb) | ((ra == rb) & (s > t)))
        if ok:
            if write:
                oj[k] = sidx[s]
                odx[k, 0] = d0
                odx[k, 1] = d1
                odx[k, 2] = d2
                orr[k] = r
            k += 1
    return k


@nb.njit(cache=True)
def _search_one(t, write, k, kend, sp4, sidx, slev, n_real, start, lo, wrap, half,
                per, ncell, inv, csz, cell_base, rmax, uniform, slack, oj, odx, orr):
    """All pairs found by the particle in sorted slot ``t``.

    Returns the pair counter after the search, starting from `k`.
    """
    b = sidx[t]
    x0 = sp4[t, 0]
    x1 = sp4[t, 1]
    x2 = sp4[t, 2]
    rb = sp4[t, 3]
    lb = slev[t]
    ghost_b = b >= n_real
    for lv in range(lb, rmax.shape[0]):
        gather = lv != lb
        rad = rmax[lv] if gather else rb
        # Candidates of a uniform-reach level in earlier slots own the pair.
        smin = t + 1 if (not gather and uniform[lv]) else 0
        rs = rad * (1.0 + 1e-9) + slack
        rs2 = rs * rs
        nx = ncell[lv, 0]
        ny = ncell[lv, 1]
        nz = ncell[lv, 2]
        z0, z1, zfull = _cell_range(x2, rs, lo[2], inv[lv, 2], nz, per[2])
        y0, y1, yfull = _cell_range(x1, rs, lo[1], inv[lv, 1], ny, per[1])
        xfull = _cell_range(x0, rs, lo[0], inv[lv, 0], nx, per[0])[2]
        base = cell_base[lv]
        for cz in range(z0, z1 + 1):
            gz = 0.0
            if not zfull:
                gz = _slab_gap(x2, cz, lo[2], csz[lv, 2])
            gz2 = gz * gz
            if gz2 > rs2:
                continue
            czw = cz % nz
            for cy in range(y0, y1 + 1):
                gy = 0.0
                if not yfull:
                    gy = _slab_gap(x1, cy, lo[1], csz[lv, 1])
                rem = rs2 - gz2 - gy * gy
                if rem < 0.0:
                    continue
                row = base + (czw * ny + cy % ny) * nx
                if xfull:
                    c0 = 0
                    c1 = nx - 1
                else:
                    c0, c1, _ = _cell_range(x0, math.sqrt(rem), lo[0], inv[lv, 0], nx,
                                            per[0])
                # A periodic run that crosses the box edge is split in two.
                if c0 < 0:
                    s1 = start[row + nx]
                    s0 = max(start[row + c0 + nx], smin)
                    if s0 < s1:
                        k = _scan_run(s0, s1, t, x0, x1, x2, rb, gather, ghost_b,
                                      n_real, sp4, sidx, wrap, half, write, k, kend,
                                      oj, odx, orr)
                    c0 = 0
                elif c1 >= nx:
                    s1 = start[row + c1 - nx + 1]
                    s0 = max(start[row], smin)
                    if s0 < s1:
                        k = _scan_run(s0, s1, t, x0, x1, x2, rb, gather, ghost_b,
                                      n_real, sp4, sidx, wrap, half, write, k, kend,
                                      oj, odx, orr)
                    c1 = nx - 1
                s1 = start[row + c1 + 1]
                s0 = max(start[row + c0], smin)
                if s0 < s1:
                    k = _scan_run(s0, s1, t, x0, x1, x2, rb, gather, ghost_b, n_real,
                                  sp4, sidx, wrap, half, write, k, kend, oj, odx, orr)
    return k


@nb.njit(cache=True, parallel=True)
def _count_pairs(blocks, bsize, sp4, sidx, slev, n_real, start, lo, wrap, half, per,
                 ncell, inv, csz, cell_base, rmax, uniform, slack):
    """Number of pairs found by each sorted slot (count pass).

    Slots are processed in blocks of `bsize`, visited in the scattered order
    `blocks` so that the static thread partition stays load-balanced.
    """
    n = sp4.shape[0]
    di = np.empty(0, np.int64)
    dx = np.empty((0, 3))
    dr = np.empty(0)
    counts = np.empty(n, np.int64)
    for q in nb.prange(blocks.shape[0]):
        t0 = blocks[q] * bsize
        for t in range(t0, min(t0 + bsize, n)):
            counts[t] = _search_one(t, False, 0, 0, sp4, sidx, slev, n_real, start, lo,
                                    wrap, half, per, ncell, inv, csz, cell_base, rmax,
                                    uniform, slack, di, dx, dr)
    return counts


@nb.njit(cache=True, parallel=True)
def _fill_pairs(blocks, bsize, poff, sp4, sidx, slev, n_real, start, lo, wrap, half,
                per, ncell, inv, csz, cell_base, rmax, uniform, slack, oi, oj, odx,
                orr):
    """Fill pass: slot ``t`` writes its pairs at ``poff[t]:poff[t + 1]``."""
    n = sp4.shape[0]
    for q in nb.prange(blocks.shape[0]):
        t0 = blocks[q] * bsize
        for t in range(t0, min(t0 + bsize, n)):
            _search_one(t, True, poff[t], poff[t + 1], sp4, sidx, slev, n_real, start,
                        lo, wrap, half, per, ncell, inv, csz, cell_base, rmax, uniform,
                        slack, oj, odx, orr)
            b = sidx[t]
            for k in range(poff[t], poff[t + 1]):
                oi[k] = b


@nb.njit(cache=True, parallel=True)
def _build_csr(oi, oj, poff, sidx, nchunk, rows_per, nbuck, pair, other, sign):
    """Per-particle CSR rows, each sorted by pair index.

    Row ``x`` holds the pairs with ``j == x`` found before its own block,
    then its own block (``i == x``, contiguous in pair order), then the
    remaining ``j == x`` pairs.  The ``j`` entries are first partitioned by
    row bucket (stable, in pair order), then each bucket of rows is filled
    by one thread, so the result does not depend on the thread count.
    """
    n = sidx.shape[0]
    npair = oi.shape[0]
    csize = (npair + nchunk - 1) // nchunk
    # A: per-chunk bucket histogram.
    hist = np.zeros((nchunk, nbuck), np.int64)
    for c in nb.prange(nchunk):
        for p in range(c * csize, min((c + 1) * csize, npair)):
            hist[c, oj[p] // rows_per] += 1
    # B: staging offsets, bucket-major then chunk (keeps pair order).
    bstart = np.zeros(nbuck + 1, np.int64)
    acc = 0
    for k in range(nbuck):
        bstart[k] = acc
        for c in range(nchunk):
            h = hist[c, k]
            hist[c, k] = acc
            acc += h
    bstart[nbuck] = acc
    # C: stage the j-side entries by bucket.
    st_p = np.empty(npair, np.int64)
    st_x = np.empty(npair, np.int64)
    st_o = np.empty(npair, np.int64)
    for c in nb.prange(nchunk):
        for p in range(c * csize, min((c + 1) * csize, npair)):
            x = oj[p]
            k = x // rows_per
            q = hist[c, k]
            hist[c, k] = q + 1
            st_p[q] = p
            st_x[q] = x
            st_o[q] = oi[p]
    # D: per-row j-degree and the number of j entries before the own block.
    slot_of = np.empty(n, np.int64)
    for t in nb.prange(n):
        slot_of[sidx[t]] = t
    degj = np.zeros(n, np.int64)
    before = np.zeros(n, np.int64)
    for k in nb.prange(nbuck):
        for q in range(bstart[k], bstart[k + 1]):
            x = st_x[q]
            degj[x] += 1
            if st_p[q] < poff[slot_of[x]]:
                before[x] += 1
    offsets = np.empty(n + 1, np.int64)
    offsets[0] = 0
    for x in range(n):
        t = slot_of[x]
        offsets[x + 1] = offsets[x] + degj[x] + poff[t + 1] - poff[t]
    # E: own blocks (sign +1), contiguous.
    for t in nb.prange(n):
        x = sidx[t]
        q = offsets[x] + before[x]
        for p in range(poff[t], poff[t + 1]):
            pair[q] = p
            other[q] = oj[p]
            sign[q] = 1.0
            q += 1
    # F: j-side entries (sign -1), one bucket of rows per thread.
    for k in nb.prange(nbuck):
        for q in range(bstart[k], bstart[k + 1]):
            x = st_x[q]
            r = degj[x] - 1 if False else 0
            r = offsets[x] + (before[x] - 0)
            # cursor kept in `before`-relative form below
        for x in range(k * rows_per, min((k + 1) * rows_per, n)):
            degj[x] = 0
        for q in range(bstart[k], bstart[k + 1]):
            x = st_x[q]
            r = degj[x]
            degj[x] = r + 1
            t = slot_of[x]
            w = offsets[x] + r
            if r >= before[x]:
                w += poff[t + 1] - poff[t]
            pair[w] = st_p[q]
            other[w] = st_o[q]
            sign[w] = -1.0
    return offsets


# --------------------------------------------------------------------------
# Python driver
# --------------------------------------------------------------------------


def _first_bad(mask):
    return int(np.flatnonzero(mask)[0])


def _validate(pos, reach, dim, lo, hi, periodic, n_real):
    if isinstance(dim, (bool, np.bool_)) or not isinstance(dim, (int, np.integer)) \
            or dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")
    dim = int(dim)
    pos = np.asarray(pos)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ValueError(f"pos must have shape (N, 3), got {pos.shape}")
    n = pos.shape[0]
    if n == 0:
        raise ValueError("pos holds zero particles")
    try:
        pos = np.ascontiguousarray(pos, dtype=np.float64)
        reach = np.ascontiguousarray(reach, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"pos and reach must be convertible to float64: {exc}") from None
    if reach.shape != (n,):
        raise ValueError(f"reach must have shape ({n},), got {reach.shape}")
    bad = ~np.isfinite(pos[:, :dim]).all(axis=1)
    if bad.any():
        raise ValueError(f"pos has a non-finite value at particle index {_first_bad(bad)}")
    bad = ~np.isfinite(reach)
    if bad.any():
        raise ValueError(f"reach has a non-finite value at particle index {_first_bad(bad)}")
    bad = reach <= 0.0
    if bad.any():
        raise ValueError(f"reach must be > 0; reach[{_first_bad(bad)}] = "
                         f"{reach[_first_bad(bad)]!r}")
    per = tuple(bool(p) for p in periodic)
    if len(per) != 3:
        raise ValueError(f"periodic must hold 3 booleans, got {periodic!r}")
    per = per[:dim] + (False,) * (3 - dim)
    boxes = []
    for name, v in (("lo", lo), ("hi", hi)):
        if v is None:
            boxes.append(None)
            continue
        v = np.asarray(v, dtype=np.float64).reshape(-1)
        if v.shape != (3,):
            raise ValueError(f"{name} must have length 3, got shape {v.shape}")
        boxes.append(v)
    lo, hi = boxes
    if any(per):
        if lo is None or hi is None:
            raise ValueError("lo and hi are required when a dimension is periodic")
        for d in range(dim):
            if not per[d]:
                continue
            if not (np.isfinite(lo[d]) and np.isfinite(hi[d]) and lo[d] < hi[d]):
                raise ValueError(f"periodic dimension {d}: need finite lo < hi, "
                                 f"got lo={lo[d]!r}, hi={hi[d]!r}")
            x = pos[:, d]
            bad = (x < lo[d]) | (x >= hi[d])
            if bad.any():
                a = _first_bad(bad)
                raise ValueError(f"particle {a} lies outside the periodic box in "
                                 f"dimension {d}: pos={x[a]!r} not in [{lo[d]!r}, "
                                 f"{hi[d]!r}); wrap positions first")
            half = 0.5 * (hi[d] - lo[d])
            bad = reach >= half
            if bad.any():
                a = _first_bad(bad)
                raise ValueError(f"periodic box too small for the smoothing length: "
                                 f"reach[{a}] = {reach[a]!r} >= half the box length "
                                 f"{half!r} in dimension {d}")
    if n_real is None:
        n_real = n
    elif isinstance(n_real, (bool, np.bool_)) or not isinstance(n_real, (int, np.integer)) \
            or not 0 <= n_real <= n:
        raise ValueError(f"n_real must be an integer in [0, {n}], got {n_real!r}")
    return pos, reach, dim, lo, hi, per, int(n_real)


def _scattered_blocks(nblk):
    """A fixed permutation of ``range(nblk)`` spreading neighbours apart."""
    step = max(1, int(round(0.6180339887 * nblk)))
    while math.gcd(step, nblk) != 1:
        step += 1
    return (np.arange(nblk, dtype=np.int64) * step) % nblk


def _level_grids(reach, dim, boxl):
    """Reach levels, and per level the cell counts, inverse and cell sizes."""
    q = reach / reach.min()
    _, e = np.frexp(q)
    levels, level = np.unique(e.astype(np.int64), return_inverse=True)
    level = level.astype(np.int64).reshape(-1)
    nlev = levels.shape[0]
    rmax = np.zeros(nlev)
    np.maximum.at(rmax, level, reach)
    rmin = np.full(nlev, np.inf)
    np.minimum.at(rmin, level, reach)
    uniform = rmin == rmax
    npart = np.bincount(level, minlength=nlev)
    ncell = np.ones((nlev, 3), np.int64)
    inv = np.zeros((nlev, 3))
    csz = np.full((nlev, 3), np.inf)
    active = [d for d in range(dim) if boxl[d] > 0.0]
    for lv in range(nlev):
        cap = max(_MIN_CELLS, _CELLS_PER_PARTICLE * int(npart[lv]))
        c = rmax[lv] / _SUBDIV[dim]
        while True:
            nd = [max(1, int(min(boxl[d] / c, float(cap)))) for d in active]
            total = int(np.prod(nd)) if nd else 1
            if total <= cap:
                break
            c *= (total / cap) ** (1.0 / len(active)) * 1.0001
        for d, m in zip(active, nd):
            ncell[lv, d] = m
            if m > 1:
                inv[lv, d] = m / boxl[d]
                csz[lv, d] = boxl[d] / m
    cell_base = np.zeros(nlev + 1, np.int64)
    cell_base[1:] = np.cumsum(np.prod(ncell, axis=1))
    return level, rmax, uniform, ncell, inv, csz, cell_base


def find_pairs(pos, reach, dim, lo=None, hi=None, periodic=(False, False, False),
               n_real=None):
    """Find all particle pairs closer than the larger of their two reaches.

    Parameters
    ----------
    pos : array_like, shape (N, 3)
        Positions; columns beyond `dim` are ignored.
    reach : array_like, shape (N,)
        Search radius of each particle (> 0), e.g. the kernel support.
    dim : {1, 2, 3}
        Number of spatial dimensions.
    lo, hi : array_like of length 3, optional
        Box corners.  Required for periodic dimensions, where every particle
        must lie in ``[lo, hi)``; ignored in open dimensions (the particles'
        bounding box is used).
    periodic : sequence of 3 bool
        Periodicity per dimension (only the first `dim` are used).
    n_real : int, optional
        Particles with index ``>= n_real`` are ghosts; ghost-ghost pairs are
        skipped.  Default: all particles are real.

    Returns
    -------
    PairList
        Each unordered pair ``{a, b}``, ``a != b``, with
        ``r_ab < max(reach_a, reach_b)`` exactly once.

    Raises
    ------
    ValueError
        On bad shapes, non-finite values, non-positive reach, particles
        outside a periodic box, or ``reach >= (hi - lo) / 2`` in a periodic
        dimension.
    """
    pos, reach, dim, lo, hi, per, n_real = _validate(pos, reach, dim, lo, hi,
                                                     periodic, n_real)
    n = pos.shape[0]
    p3 = np.zeros((n, 3))
    p3[:, :dim] = pos[:, :dim]
    lo3 = np.zeros(3)
    boxl = np.zeros(3)
    half = np.full(3, np.inf)
    for d in range(dim):
        if per[d]:
            lo3[d] = lo[d]
            boxl[d] = hi[d] - lo[d]
            half[d] = 0.5 * boxl[d]
        else:
            lo3[d] = p3[:, d].min()
            boxl[d] = p3[:, d].max() - lo3[d]
    level, rmax, uniform, ncell, inv, csz, cell_base = _level_grids(reach, dim, boxl)
    scale = max(float(np.abs(p3).max()), float(np.abs(lo3).max() + boxl.max()),
                float(rmax[-1]))
    slack = 16.0 * np.finfo(np.float64).eps * scale
    order, start = _bin_and_sort(p3, level, lo3, inv, ncell, cell_base)
    sp4 = np.empty((n, 4))
    sp4[:, :3] = p3[order]
    sp4[:, 3] = reach[order]
    slev = level[order]
    per_arr = np.array(per, dtype=np.bool_)
    wrap = np.where(per_arr, boxl, 0.0)  # image shift, zero in open dims
    grid = (start, lo3, wrap, half, per_arr, ncell, inv, csz, cell_base, rmax, uniform,
            slack)
    bsize = 64
    blocks = _scattered_blocks((n + bsize - 1) // bsize)
    counts = _count_pairs(blocks, bsize, sp4, order, slev, n_real, *grid)
    poff = np.zeros(n + 1, np.int64)
    np.cumsum(counts, out=poff[1:])
    npair = int(poff[-1])
    # Large outputs are allocated by NumPy (which requests huge pages).
    oi = np.empty(npair, np.int64)
    oj = np.empty(npair, np.int64)
    odx = np.empty((npair, 3))
    orr = np.empty(npair)
    _fill_pairs(blocks, bsize, poff, sp4, order, slev, n_real, *grid, oi, oj, odx, orr)
    pair = np.empty(2 * npair, np.int64)
    other = np.empty(2 * npair, np.int64)
    sign = np.empty(2 * npair)
    nchunk = max(1, min(256, npair // 32768))
    nbuck = max(1, min(n, max(64, npair // 16384)))
    rows_per = (n + nbuck - 1) // nbuck
    nbuck = (n + rows_per - 1) // rows_per
    offsets = _build_csr(oi, oj, poff, order, nchunk, rows_per, nbuck, pair, other, sign)
    return PairList(oi, oj, odx, orr, offsets, pair, other, sign)
