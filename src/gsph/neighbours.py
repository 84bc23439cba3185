"""Cell-list neighbour search for SPH particle pairs.

`find_pairs` finds every unordered pair ``{a, b}`` with
``r_ab < max(reach_a, reach_b)`` (minimum image in periodic dimensions),
each pair exactly once, and returns it as two int32 index arrays (the
pair vectors are recomputed where they are needed, :func:`pair_vector`).

Strategy
--------
Particles are split into *reach levels*: level ``k`` holds the particles
with ``2**k <= reach / min(reach) < 2**(k+1)`` (empty levels are dropped).
Each level has its own cell grid (cell size about ``rmax / _SUBDIV[dim]``,
``rmax`` the largest reach in the level, at most ``2 * n_level`` cells),
and particles are counting-sorted by (level, cell), so a row of cells is
one contiguous range of candidates.

* A pair spanning two levels is found by the smaller-reach member, which
  scans each higher level within that level's ``rmax``.  No particle scans
  a grid with cells much smaller than its search radius, so very unequal
  reach costs only a few extra cell rows per level.
* A pair within one level is found either by its larger-reach member
  (ties: smaller sorted slot) scanning its own reach, or, in levels with
  nearly uniform reach, by the member with the smaller sorted slot scanning
  the later half of the candidates within ``rmax`` (half the work).

In one dimension a sort and sweep replaces the grid: particles are sorted by x and each
scans its sorted neighbours on both sides out to its own reach, keeping the pairs it owns
(the larger reach; ties: the smaller index), so no candidate beyond a particle's own reach
is ever looked at.

Determinism: every particle's search is independent; the parallel count
pass, the serial prefix sum and the parallel fill pass write disjoint slots,
and the CSR view is a stable transposition, so all outputs are bitwise
identical for any thread count.
"""

import math

import numba as nb
import numpy as np

from ._jit import hot_loop

__all__ = ["PairList", "find_pairs", "pair_vector"]

# Cells per largest reach of a level, by dimension (tuning constants).
_SUBDIV = {1: 2.0, 2: 1.0, 3: 1.25}
# At most this many cells per particle of a level (plus a small floor).
_CELLS_PER_PARTICLE = 2
_MIN_CELLS = 64
# Most pair-list chunks (parallel tasks) when building the CSR view.
_MAX_CSR_CHUNKS = 16
# Candidates per chunk in the fill pass.
_CHUNK = 256
# Above this fraction of rows, a restricted search is the full one and PairList.touching
# (measured cost of the rowwise search: about 3x / 2x the fraction of a full one in
# 3D / 2D, scattered or compact rows).
_ROWWISE_MAX = {1: 0.3, 2: 0.4, 3: 0.3}


class PairList:
    """Neighbour pairs, stored as two int32 index arrays (8 bytes a pair).

    The pair vectors are not stored: a kernel recomputes them from the positions with
    :func:`pair_vector` (a few flops, bitwise the value the search accepted), so a pair
    costs 8 bytes of memory in every phase of a step.

    Attributes
    ----------
    i, j : ndarray of int32, shape (P,)
        Pair members (``i`` is the particle whose search found the pair; it
        carries no other meaning).  Pairs are grouped by ``i``, the groups in
        a deterministic spatial (cell) order.
    pos : ndarray of float64, shape (N, 3)
        The positions searched (columns beyond ``dim`` zero).
    wrap, half : ndarray of float64, shape (3,)
        Box length in periodic dimensions searched by minimum image (0 in the others)
        and half of it (inf in the others): the minimum image of :func:`pair_vector`.
    image_of, shift : ndarray of int64, shapes (M,) and (M, 3)
        Periodic images, in a box too small for the minimum image: particle ``N + k``
        (``N`` the number of particles searched) is ``image_of[k]`` moved by ``shift[k]``
        box lengths. Empty when no image is needed.
    owner : ndarray of int32, shape (N + M,)
        The particle a pair term of each particle goes to: itself for the real particles,
        the real particle of a periodic image, -1 (none) for ghosts and their images.
    rows : ndarray of bool, shape (N + M,), or None
        None when it holds all the pairs of the points; else the points all of whose pairs
        it holds (``find_pairs(..., rows=)``: those pairs and no other; :meth:`touching`).

    Notes
    -----
    ``dx``, ``r`` and the per-particle CSR view (``offsets``, ``pair``, ``other``,
    ``sign``: ``56 * P`` bytes more) are built on first access, for inspection; the
    solver's kernels use none of them.
    """

    __slots__ = ("i", "j", "pos", "wrap", "half", "owner", "image_of", "shift", "rows", "_n",
                 "_poff", "_order", "_csr", "_geom")

    def __init__(self, i, j, pos, wrap, half, owner, poff, order,
                 image_of=np.empty(0, np.int64), shift=np.empty((0, 3), np.int64), rows=None):
        self.i, self.j = i, j
        self.pos, self.wrap, self.half = pos, wrap, half
        self.owner, self.image_of, self.shift = owner, image_of, shift
        self.rows = rows
        self._n, self._poff, self._order = len(pos), poff, order
        self._csr = None
        self._geom = None

    def _csr_arrays(self):
        """The CSR arrays ``(offsets, pair, other, sign)``, built once."""
        if self._csr is None:
            self._csr = _make_csr(self.i.astype(np.int64), self.j.astype(np.int64),
                                  self._poff, self._order, self._n)
            self._poff = self._order = None
        return self._csr

    def _geometry(self):
        """``(dx, r)`` of every pair, built once."""
        if self._geom is None:
            self._geom = _pair_geometry(self.i, self.j, self.pos, self.wrap, self.half)
        return self._geom

    @property
    def dx(self):
        """ndarray of float64, shape (P, 3): ``pos[i] - pos[j]``, minimum image in periodic
        dimensions (columns beyond ``dim`` zero)."""
        return self._geometry()[0]

    @property
    def r(self):
        """ndarray of float64, shape (P,): ``|dx|``."""
        return self._geometry()[1]

    @property
    def offsets(self):
        """ndarray of int64, shape (N + 1,): CSR row offsets (row ``a`` is
        ``offsets[a]:offsets[a + 1]``)."""
        return self._csr_arrays()[0]

    @property
    def pair(self):
        """ndarray of int64, shape (2P,): pair index of each CSR entry (sorted within a
        row)."""
        return self._csr_arrays()[1]

    @property
    def other(self):
        """ndarray of int64, shape (2P,): the other particle of each entry."""
        return self._csr_arrays()[2]

    @property
    def sign(self):
        """ndarray of float64, shape (2P,): +1 if the row particle is ``i`` (then
        ``sign * dx[pair] == pos[row] - pos[other]``), -1 if it is ``j``."""
        return self._csr_arrays()[3]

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
        counts = np.bincount(self.i, minlength=self._n)
        counts += np.bincount(self.j, minlength=self._n)
        return counts.astype(np.int64, copy=False)

    def touching(self, rows, real_of=None):
        """The pairs in which a real particle of the mask ``rows`` (shape (n_real,)) takes
        part: a PairList of those pairs, in their order, over the same positions (every
        sum over it is complete, and in the same order, for those particles). A pair
        member counts as the particle that ``real_of`` gives for its row (default
        ``owner``: itself or the particle of its periodic image; wall ghosts, owner -1,
        count as none; pass their parents to include them).

        Examples
        --------
        >>> pl = find_pairs(np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]]), np.full(3, 1.5), 1)
        >>> sub = pl.touching(np.array([True, False, False]))
        >>> sub.n_pairs, sorted({int(sub.i[0]), int(sub.j[0])})
        (1, [0, 1])
        """
        of = self.owner if real_of is None else real_of
        hit = np.zeros(len(of), bool)
        real = of >= 0
        hit[real] = rows[of[real]]
        keep = np.flatnonzero(hit[self.i] | hit[self.j])
        return PairList(self.i[keep], self.j[keep], self.pos, self.wrap, self.half,
                        self.owner, None, None, self.image_of, self.shift,
                        hit if self.rows is None else hit & self.rows)

    def __repr__(self):
        images = f", n_images={len(self.image_of)}" if len(self.image_of) else ""
        return f"PairList(n_particles={self._n}{images}, n_pairs={self.n_pairs})"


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


@nb.njit(cache=True, inline="always")
def pair_vector(pos, wrap, half, i, j):
    """``(dx, dy, dz, r)``: ``pos[i] - pos[j]`` with the minimum image (``wrap``, ``half``
    of a :class:`PairList`) and its length, bitwise the values the search accepted."""
    d0 = _image(pos[i, 0] - pos[j, 0], wrap[0], half[0])
    d1 = _image(pos[i, 1] - pos[j, 1], wrap[1], half[1])
    d2 = _image(pos[i, 2] - pos[j, 2], wrap[2], half[2])
    return d0, d1, d2, math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@nb.njit(cache=True)
def _pair_geometry(pi, pj, pos, wrap, half):
    """dx (P, 3) and r (P,) of every pair (:func:`pair_vector`)."""
    npair = pi.shape[0]
    dx = np.empty((npair, 3))
    r = np.empty(npair)
    for k in range(npair):
        dx[k, 0], dx[k, 1], dx[k, 2], r[k] = pair_vector(pos, wrap, half, pi[k], pj[k])
    return dx, r


# Search modes of a finder in one level (see `_search_one`).
_OWN = 0      # own level: find the pairs where the finder has the larger reach
_GATHER = 1   # higher level: find the pairs whose other member reaches the finder
_HALF = 2     # own level, half-space: find the pairs with later sorted slots


@nb.njit(cache=True, inline="always")
def _accept(mode, r, ra, rb, q, qt):
    """Pair rule for candidate ``q`` (reach `ra`) of a finder with reach `rb`."""
    if mode == _GATHER:
        return r < ra
    if mode == _HALF:
        return r < max(ra, rb)
    return (r < rb) & ((ra < rb) | ((ra == rb) & (q > qt)))


# The candidate loops below run over slices (indices provably >= 0), which
# lets LLVM vectorise them with contiguous loads.


@nb.njit(cache=True)
def _count_gather(x0, x1, x2, ax, ay, az, ah, w0, w1, w2, h0, h1, h2):
    """Count candidates closer than their own reach."""
    c = 0
    for q in range(ax.shape[0]):
        d0 = _image(x0 - ax[q], w0, h0)
        d1 = _image(x1 - ay[q], w1, h1)
        d2 = _image(x2 - az[q], w2, h2)
        c += math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < ah[q]
    return c


@nb.njit(cache=True)
def _count_half(x0, x1, x2, rb, ax, ay, az, ah, w0, w1, w2, h0, h1, h2):
    """Count candidates closer than the larger of the two reaches."""
    c = 0
    for q in range(ax.shape[0]):
        d0 = _image(x0 - ax[q], w0, h0)
        d1 = _image(x1 - ay[q], w1, h1)
        d2 = _image(x2 - az[q], w2, h2)
        c += math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < max(ah[q], rb)
    return c


@nb.njit(cache=True)
def _count_own(qt, x0, x1, x2, rb, ax, ay, az, ah, w0, w1, w2, h0, h1, h2):
    """Count same-level candidates owned by the finder (ties: ``q > qt``)."""
    c = 0
    for q in range(ax.shape[0]):
        d0 = _image(x0 - ax[q], w0, h0)
        d1 = _image(x1 - ay[q], w1, h1)
        d2 = _image(x2 - az[q], w2, h2)
        ra = ah[q]
        c += (math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < rb) & (
            (ra < rb) | ((ra == rb) & (q > qt)))
    return c


@nb.njit(cache=True)
def _accept_mask(mode, qt, x0, x1, x2, rb, ax, ay, az, ah, w0, w1, w2, h0, h1, h2,
                 okb):
    """``okb[q] = candidate q is accepted`` (vectorisable)."""
    for q in range(ax.shape[0]):
        d0 = _image(x0 - ax[q], w0, h0)
        d1 = _image(x1 - ay[q], w1, h1)
        d2 = _image(x2 - az[q], w2, h2)
        okb[q] = _accept(mode, math.sqrt(d0 * d0 + d1 * d1 + d2 * d2), ah[q], rb, q,
                         qt)


@nb.njit(cache=True)
def _fill_run(k, kend, mode, qt, x0, x1, x2, rb, ax, ay, az, ah, ai, w0, w1, w2, h0,
              h1, h2, okb, sel, oj):
    """Write the accepted candidates from pair slot ``k``; return the new k.

    Works in chunks of ``len(okb)``: a vectorised accept mask, a branch-free
    compaction into `sel`, then the writes for the accepted candidates only
    (never at or beyond `kend`).
    """
    m = ax.shape[0]
    ch = okb.shape[0]
    for c0 in range(0, m, ch):
        c1 = min(c0 + ch, m)
        _accept_mask(mode, qt - c0, x0, x1, x2, rb, ax[c0:c1], ay[c0:c1], az[c0:c1],
                     ah[c0:c1], w0, w1, w2, h0, h1, h2, okb)
        na = 0
        for q in range(c1 - c0):
            sel[na] = c0 + q
            na += okb[q]
        for e in range(min(na, kend - k)):
            q = sel[e]
            d0 = _image(x0 - ax[q], w0, h0)
            d1 = _image(x1 - ay[q], w1, h1)
            d2 = _image(x2 - az[q], w2, h2)
            oj[k + e] = ai[q]
        k += na  # counts past kend too, so a disagreement is detected
    return k


@nb.njit(cache=True)
def _ghost_run(write, k, kend, mode, qt, n_real, x0, x1, x2, rb, ax, ay, az, ah, ai,
               w0, w1, w2, h0, h1, h2, oj):
    """Count or fill loop for a ghost finder (real candidates only)."""
    for q in range(ax.shape[0]):
        if ai[q] >= n_real:
            continue
        d0 = _image(x0 - ax[q], w0, h0)
        d1 = _image(x1 - ay[q], w1, h1)
        d2 = _image(x2 - az[q], w2, h2)
        r = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if _accept(mode, r, ah[q], rb, q, qt):
            if write and k < kend:
                oj[k] = ai[q]
            k += 1
    return k


@nb.njit(cache=True, inline="always")
def _scan_run(s0, s1, t, x0, x1, x2, rb, mode, ghost_b, n_real, sx, sy, sz, sh,
              sidx, wrap, half, write, k, kend, okb, sel, oj):
    """Test sorted candidates ``s0:s1`` against the finder at sorted slot ``t``.

    Returns the updated pair counter ``k``; writes pairs if `write`.
    """
    ax = sx[s0:s1]
    ay = sy[s0:s1]
    az = sz[s0:s1]
    ah = sh[s0:s1]
    qt = t - s0
    w0, w1, w2 = wrap[0], wrap[1], wrap[2]
    h0, h1, h2 = half[0], half[1], half[2]
    if ghost_b:
        return _ghost_run(write, k, kend, mode, qt, n_real, x0, x1, x2, rb, ax, ay, az,
                          ah, sidx[s0:s1], w0, w1, w2, h0, h1, h2, oj)
    if write:
        return _fill_run(k, kend, mode, qt, x0, x1, x2, rb, ax, ay, az, ah,
                         sidx[s0:s1], w0, w1, w2, h0, h1, h2, okb, sel, oj)
    if mode == _GATHER:
        return k + _count_gather(x0, x1, x2, ax, ay, az, ah, w0, w1, w2, h0, h1, h2)
    if mode == _HALF:
        return k + _count_half(x0, x1, x2, rb, ax, ay, az, ah, w0, w1, w2, h0, h1, h2)
    return k + _count_own(qt, x0, x1, x2, rb, ax, ay, az, ah, w0, w1, w2, h0, h1, h2)


@nb.njit(cache=True)
def _search_one(t, write, k, kend, sp, sidx, slev, n_real, start, lo, wrap, half,
                per, ncell, inv, csz, cell_base, rmax, halfsp, slack, okb, sel, oj,
                rowwise):
    """All pairs found by the particle in sorted slot ``t`` (``rowwise``: all its pairs,
    itself included, whoever would find them).

    Returns the pair counter after the search, starting from `k`; when
    `write`, pairs go to slots ``k:kend``.
    """
    b = sidx[t]
    sx = sp[0]
    sy = sp[1]
    sz = sp[2]
    sh = sp[3]
    x0 = sx[t]
    x1 = sy[t]
    x2 = sz[t]
    rb = sh[t]
    lb = slev[t]
    ghost_b = b >= n_real
    for lv in range(0 if rowwise else lb, rmax.shape[0]):
        # Which pairs this finder is responsible for, and how far it looks:
        # a pair of two levels is found by the smaller reach (it looks as far
        # as the largest reach of the other level); a pair within one level
        # by the larger reach (ties: smaller sorted slot), or, in half-space
        # levels (nearly uniform reach), by the smaller sorted slot. Rowwise,
        # every level as far as its largest reach or the finder's, the rule of
        # the half-space levels taking every candidate (r < the larger reach).
        smin = 0
        if rowwise:
            mode = _HALF
            rad = max(rb, rmax[lv])
        elif lv != lb:
            mode = _GATHER
            rad = rmax[lv]
        elif halfsp[lv]:
            mode = _HALF
            rad = rmax[lv]
            smin = t + 1
        else:
            mode = _OWN
            rad = rb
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
            czw = cz + nz if cz < 0 else (cz - nz if cz >= nz else cz)
            for cy in range(y0, y1 + 1):
                gy = 0.0
                if not yfull:
                    gy = _slab_gap(x1, cy, lo[1], csz[lv, 1])
                rem = rs2 - gz2 - gy * gy
                if rem < 0.0:
                    continue
                cyw = cy + ny if cy < 0 else (cy - ny if cy >= ny else cy)
                row = base + (czw * ny + cyw) * nx
                if xfull:
                    c0 = 0
                    c1 = nx - 1
                else:
                    c0, c1, _ = _cell_range(x0, math.sqrt(rem), lo[0], inv[lv, 0], nx,
                                            per[0])
                # A periodic run that crosses the box edge is split in two.
                if c0 < 0:
                    s0 = max(start[row + c0 + nx], smin)
                    s1 = start[row + nx]
                    if s0 < s1:
                        k = _scan_run(s0, s1, t, x0, x1, x2, rb, mode, ghost_b,
                                      n_real, sx, sy, sz, sh, sidx, wrap, half, write,
                                      k, kend, okb, sel, oj)
                    c0 = 0
                elif c1 >= nx:
                    s0 = max(start[row], smin)
                    s1 = start[row + c1 - nx + 1]
                    if s0 < s1:
                        k = _scan_run(s0, s1, t, x0, x1, x2, rb, mode, ghost_b,
                                      n_real, sx, sy, sz, sh, sidx, wrap, half, write,
                                      k, kend, okb, sel, oj)
                    c1 = nx - 1
                s0 = max(start[row + c0], smin)
                s1 = start[row + c1 + 1]
                if s0 < s1:
                    k = _scan_run(s0, s1, t, x0, x1, x2, rb, mode, ghost_b, n_real,
                                  sx, sy, sz, sh, sidx, wrap, half, write, k, kend,
                                  okb, sel, oj)
    return k


@hot_loop
def _count_pairs(slots, blocks, bsize, sp, sidx, slev, n_real, start, lo, wrap, half,
                 per, ncell, inv, csz, cell_base, rmax, halfsp, slack, rowwise):
    """Number of pairs found by each finder of ``slots`` (sorted slots; count pass).

    Finders are processed in blocks of `bsize`, visited in the scattered order
    `blocks` so that the static thread partition stays load-balanced.
    """
    m = slots.shape[0]
    db = np.empty(0, np.int64)
    di = np.empty(0, np.int32)
    counts = np.empty(m, np.int64)
    for q in nb.prange(blocks.shape[0]):
        u0 = blocks[q] * bsize
        for u in range(u0, min(u0 + bsize, m)):
            counts[u] = _search_one(slots[u], False, 0, 0, sp, sidx, slev, n_real, start,
                                    lo, wrap, half, per, ncell, inv, csz, cell_base, rmax,
                                    halfsp, slack, db, db, di, rowwise)
    return counts


@hot_loop
def _fill_pairs(slots, blocks, bsize, poff, sp, sidx, slev, n_real, start, lo, wrap,
                half, per, ncell, inv, csz, cell_base, rmax, halfsp, slack, rowwise, oi,
                oj):
    """Fill pass: finder ``u`` (sorted slot ``slots[u]``) writes its pairs at
    ``poff[u]:poff[u + 1]``.

    Returns the number of finders whose fill disagreed with the count pass
    (always 0 unless something is badly wrong; then the caller raises).
    """
    m = slots.shape[0]
    bad = np.zeros(blocks.shape[0], np.int64)
    for q in nb.prange(blocks.shape[0]):
        okb = np.empty(_CHUNK, np.int64)
        sel = np.empty(_CHUNK, np.int64)
        u0 = blocks[q] * bsize
        for u in range(u0, min(u0 + bsize, m)):
            t = slots[u]
            k = _search_one(t, True, poff[u], poff[u + 1], sp, sidx, slev, n_real,
                            start, lo, wrap, half, per, ncell, inv, csz, cell_base,
                            rmax, halfsp, slack, okb, sel, oj, rowwise)
            if k != poff[u + 1]:
                bad[q] += 1
            b = sidx[t]
            for k in range(poff[u], poff[u + 1]):
                oi[k] = b
    return bad.sum()


@nb.njit(cache=True, parallel=True)
def _build_csr(oi, oj, poff, sidx, nchunk, pair, other, sign):
    """Per-particle CSR rows, each sorted by pair index; returns the offsets.

    Pairs are grouped by the sorted slot of ``i``.  Row ``x`` holds the
    pairs with ``j == x`` found before its own block, then its own block
    (``i == x``, contiguous in pair order), then the remaining ``j == x``
    pairs.  The pair list is cut into `nchunk` contiguous chunks; per-chunk
    row counts give every ``j`` entry its final position, so the result does
    not depend on `nchunk` or on the thread count.
    """
    n = sidx.shape[0]
    npair = oi.shape[0]
    csize = max(1, (npair + nchunk - 1) // nchunk)
    slot_of = np.empty(n, np.int64)
    for t in range(n):
        slot_of[sidx[t]] = t
    # Per-chunk j-counts of every row; `mixed[x]`: j entries before the own
    # block of x within the one chunk that contains the block's start.
    cnt = np.zeros((nchunk, n), np.int32)
    mixed = np.zeros(n, np.int64)
    for c in nb.prange(nchunk):
        p0 = c * csize
        p1 = min(p0 + csize, npair)
        for p in range(p0, p1):
            x = oj[p]
            cnt[c, x] += 1
            bx = poff[slot_of[x]]
            if p < bx and bx // csize == c:
                mixed[x] += 1
    # Row offsets, chunk bases (exclusive prefix over chunks) and `before`.
    deg = np.empty(n, np.int64)
    before = np.empty(n, np.int64)
    for x in nb.prange(n):
        t = slot_of[x]
        cb = poff[t] // csize
        acc = 0
        bef = mixed[x]
        for c in range(nchunk):
            if c < cb:
                bef += cnt[c, x]
            h = cnt[c, x]
            cnt[c, x] = acc
            acc += h
        deg[x] = acc + poff[t + 1] - poff[t]
        before[x] = bef
    offsets = np.empty(n + 1, np.int64)
    offsets[0] = 0
    for x in range(n):
        offsets[x + 1] = offsets[x] + deg[x]
    # Own blocks (sign +1), contiguous.
    for t in nb.prange(n):
        x = sidx[t]
        q = offsets[x] + before[x]
        for p in range(poff[t], poff[t + 1]):
            pair[q] = p
            other[q] = oj[p]
            sign[q] = 1.0
            q += 1
    # j entries (sign -1), in pair order within each chunk.
    for c in nb.prange(nchunk):
        for p in range(c * csize, min((c + 1) * csize, npair)):
            x = oj[p]
            r = cnt[c, x]
            cnt[c, x] = r + 1
            t = slot_of[x]
            q = offsets[x] + r
            if p >= poff[t]:
                q += poff[t + 1] - poff[t]
            pair[q] = p
            other[q] = oi[p]
            sign[q] = -1.0
    return offsets


@nb.njit(cache=True)
def _build_csr_serial(oi, oj, n, pair, other, sign):
    """Serial equivalent of `_build_csr` (one pass; faster on one thread)."""
    npair = oi.shape[0]
    offsets = np.zeros(n + 1, np.int64)
    for p in range(npair):
        offsets[oi[p] + 1] += 1
        offsets[oj[p] + 1] += 1
    for a in range(n):
        offsets[a + 1] += offsets[a]
    cursor = offsets[:-1].copy()
    for p in range(npair):
        a = oi[p]
        b = oj[p]
        q = cursor[a]
        pair[q] = p
        other[q] = b
        sign[q] = 1.0
        cursor[a] = q + 1
        q = cursor[b]
        pair[q] = p
        other[q] = a
        sign[q] = -1.0
        cursor[b] = q + 1
    return offsets


# --------------------------------------------------------------------------
# Python driver
# --------------------------------------------------------------------------


def _first_bad(mask):
    """Index of the first True entry of `mask`."""
    return int(np.flatnonzero(mask)[0])


def _validate(pos, reach, dim, lo, hi, periodic, n_real):
    """Check and convert the arguments of `find_pairs` (raises ValueError)."""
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
    if n > np.iinfo(np.int32).max:
        raise ValueError(f"pos holds {n} particles; pairs index them as int32 (at most "
                         f"{np.iinfo(np.int32).max})")
    try:
        pos = np.ascontiguousarray(pos, dtype=np.float64)
        reach = np.ascontiguousarray(reach, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"pos and reach must be convertible to float64: {exc}") \
            from None
    if reach.shape != (n,):
        raise ValueError(f"reach must have shape ({n},), got {reach.shape}")
    bad = ~np.isfinite(pos[:, :dim]).all(axis=1)
    if bad.any():
        raise ValueError("pos has a non-finite value at particle index "
                         f"{_first_bad(bad)}")
    bad = ~np.isfinite(reach)
    if bad.any():
        raise ValueError("reach has a non-finite value at particle index "
                         f"{_first_bad(bad)}")
    bad = reach <= 0.0
    if bad.any():
        raise ValueError(f"reach must be > 0; reach[{_first_bad(bad)}] = "
                         f"{reach[_first_bad(bad)]!r}")
    try:
        per = tuple(bool(p) for p in periodic)
    except TypeError:
        per = ()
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
    if n_real is None:
        n_real = n
    elif (isinstance(n_real, (bool, np.bool_))
          or not isinstance(n_real, (int, np.integer)) or not 0 <= n_real <= n):
        raise ValueError(f"n_real must be an integer in [0, {n}], got {n_real!r}")
    return pos, reach, dim, lo, hi, per, int(n_real)


def _scattered_blocks(nblk):
    """A fixed permutation of ``range(nblk)`` spreading neighbours apart."""
    step = max(1, int(round(0.6180339887 * nblk)))
    while math.gcd(step, nblk) != 1:
        step += 1
    return (np.arange(nblk, dtype=np.int64) * step) % nblk


def _level_grids(reach, dim, boxl):
    """Reach levels; per level the largest reach, the search style and grid.

    Returns ``level`` (per particle), and per level ``rmax``, ``halfsp``,
    ``ncell`` (cells per dimension), ``inv`` and ``csz`` (inverse cell size
    and cell size), and ``cell_base`` (first global cell key of each level).
    """
    q = np.minimum(reach / reach.min(), 2.0 ** 60)  # (monotone) cap on levels
    _, e = np.frexp(q)
    levels, level = np.unique(e.astype(np.int64), return_inverse=True)
    level = level.astype(np.int64).reshape(-1)
    nlev = levels.shape[0]
    rmax = np.zeros(nlev)
    np.maximum.at(rmax, level, reach)
    npart = np.bincount(level, minlength=nlev)
    # Half-space search (radius rmax, half the candidates) beats searching
    # each particle's own sphere when the reach is nearly uniform.
    mean_vol = np.bincount(level, weights=reach ** dim, minlength=nlev) / npart
    halfsp = rmax ** dim < 2.0 * mean_vol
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
    return level, rmax, halfsp, ncell, inv, csz, cell_base


def find_pairs(pos, reach, dim, lo=None, hi=None, periodic=(False, False, False),
               n_real=None, rows=None):
    """Find all particle pairs closer than the larger of their two reaches (or those
    of some particles only).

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
    rows : array_like of bool, shape (N,), optional
        Only the pairs with a member in ``rows`` (a periodic image counting as the
        particle it copies), found by the rows alone on the same cell grid: exactly the
        pairs of the full search that touch ``rows``, each once and with its ``i``, in a
        deterministic order (by row, in the rows' sorted cell order), at a cost
        proportional to the rows' pairs (plus an O(N) sort); where the rows are more
        than ``_ROWWISE_MAX`` of the particles, the full search's, in its order.
    Returns
    -------
    PairList
        Each unordered pair ``{a, b}``, ``a != b``, with
        ``r_ab < max(reach_a, reach_b)`` exactly once.  Where the largest reach
        is at least half a periodic box length, that dimension is searched
        with as many periodic images as the reach needs (``PairList.image_of``,
        ``shift``): then every interaction of a particle with another one's
        image, or with its own, is one pair of a particle and an image, once.
        With ``rows``, the pairs that touch them (``PairList.rows``: the mask over
        particles and images).

    Raises
    ------
    ValueError
        On bad shapes, non-finite values, non-positive reach, particles
        outside a periodic box, or ``rows`` not a boolean mask of the particles.

    Notes
    -----
    The output is bitwise deterministic and independent of the number of
    Numba threads.  Memory: the pair list holds ``8 * P`` bytes (and a copy of
    the positions); scratch is ``O(N)``.  The
    grid has ``O(N)`` cells; the search is fast as long as a cell row does
    not hold far more particles than their neighbour counts (a tiny dense
    clump in a huge, otherwise empty open box would degrade it).
    """
    pos, reach, dim, lo, hi, per, n_real = _validate(pos, reach, dim, lo, hi,
                                                     periodic, n_real)
    n = pos.shape[0]
    if rows is not None:
        rows = np.asarray(rows)
        if rows.dtype != np.bool_ or rows.shape != (n,):
            raise ValueError(f"rows must be a boolean mask of shape ({n},), got dtype "
                             f"{rows.dtype} and shape {rows.shape}")
        if rows.all():
            rows = None
        elif np.count_nonzero(rows) > _ROWWISE_MAX[dim] * n:
            full = find_pairs(pos, reach, dim, lo, hi, periodic, n_real)
            return full.touching(rows, np.concatenate([np.arange(n), full.image_of]))
    rmax = float(reach.max())
    small = tuple(per[d] and rmax >= 0.5 * (hi[d] - lo[d]) for d in range(3))
    if not any(small):
        return _search(pos, reach, dim, lo, hi, per, n_real, rows)
    img, image_of, shift = _periodic_images(pos, rmax, lo, hi, small)
    search_per = tuple(p and not s for p, s in zip(per, small))
    if rows is not None:
        rows = np.concatenate([rows, rows[image_of]])
    pl = _search(np.concatenate([pos, img]), np.concatenate([reach, reach[image_of]]), dim,
                 lo, hi, search_per, n_real, rows)
    keep = _unique_image_pairs(pl.i, pl.j, n, n_real, image_of, shift)
    owner = pl.owner
    real_image = image_of < n_real
    owner[n:][real_image] = image_of[real_image]
    return PairList(pl.i[keep], pl.j[keep], pl.pos, pl.wrap, pl.half, owner, None, None,
                    image_of, shift, rows)


def _periodic_images(pos, rmax, lo, hi, small):
    """Images of ``pos`` within ``rmax`` of the box in the periodic dimensions ``small``
    (too small for the minimum image): positions, the particle each copies, and its
    shift in box lengths, ordered by shift, then particle."""
    dims = [d for d in range(3) if small[d]]
    length = np.zeros(3)
    for d in dims:
        length[d] = hi[d] - lo[d]
    reach = rmax * (1.0 + 1e-9)
    ranges = [range(-math.ceil(reach / length[d]), math.ceil(reach / length[d]) + 1)
              if small[d] else range(1) for d in range(3)]
    out, src, shifts = [], [], []
    for s in np.array(np.meshgrid(*ranges, indexing="ij")).reshape(3, -1).T:
        if not s.any():
            continue
        p = pos + s * length
        inside = np.ones(len(pos), bool)
        for d in dims:
            inside &= (p[:, d] >= lo[d] - reach) & (p[:, d] < hi[d] + reach)
        idx = np.flatnonzero(inside)
        out.append(p[idx])
        src.append(idx)
        shifts.append(np.broadcast_to(s, (len(idx), 3)))
    return (np.concatenate(out), np.concatenate(src).astype(np.int64),
            np.concatenate(shifts).astype(np.int64))


@nb.njit(cache=True)
def _unique_image_pairs(pi, pj, n, n_real, image_of, shift):
    """Mask of the pairs to keep: a real particle ``a`` and the image of real ``b`` by
    ``s`` are the pair ``b`` and the image of ``a`` by ``-s``; the one with ``a < b`` (for
    ``a == b``, the first non-zero component of ``s`` positive) is kept."""
    keep = np.ones(pi.shape[0], np.bool_)
    for k in range(pi.shape[0]):
        a = pi[k]
        g = pj[k]
        if a >= n:
            a, g = g, a
        if g < n:
            continue
        b = image_of[g - n]
        if b >= n_real:
            continue
        if a == b:
            s = shift[g - n]
            first = s[0] if s[0] != 0 else (s[1] if s[1] != 0 else s[2])
            keep[k] = first > 0
        else:
            keep[k] = a < b
    return keep


def _search(pos, reach, dim, lo, hi, per, n_real, rows):
    """The search of :func:`find_pairs` on validated arguments, minimum image in the
    periodic dimensions ``per``, restricted to the pairs of ``rows`` (a mask, or None).

    A restricted search is rowwise: every row finds all its pairs, on the same grid and
    with the same distances as the full search, and :func:`_as_found` keeps each once,
    as the full search's finder would have found it.
    """
    if dim == 1:
        return _find_pairs_1d(pos, reach, lo, hi, bool(per[0]), n_real, rows)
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
    level, rmax, halfsp, ncell, inv, csz, cell_base = _level_grids(reach, dim, boxl)
    scale = max(float(np.abs(p3).max()), float(np.abs(lo3).max() + boxl.max()),
                float(rmax[-1]))
    slack = 16.0 * np.finfo(np.float64).eps * scale
    order, start = _bin_and_sort(p3, level, lo3, inv, ncell, cell_base)
    sp = np.empty((4, n))  # sorted x, y, z, reach (one contiguous row each)
    sp[:3] = p3[order].T
    sp[3] = reach[order]
    slev = level[order]
    per_arr = np.array(per, dtype=np.bool_)
    wrap = np.where(per_arr, boxl, 0.0)  # image shift, zero in open dims
    grid = (start, lo3, wrap, half, per_arr, ncell, inv, csz, cell_base, rmax, halfsp,
            slack)
    bsize = 64
    rowwise = rows is not None
    slots = np.flatnonzero(rows[order]) if rowwise else np.arange(n)
    blocks = _scattered_blocks(-(-len(slots) // bsize))
    work = 8 * len(slots)  # a rough count of candidate pairs: the serial or parallel loop
    counts = _count_pairs(work, slots, blocks, bsize, sp, order, slev, n_real, *grid,
                          rowwise)
    poff, oi, oj = _pair_arrays(counts)
    bad = _fill_pairs(work, slots, blocks, bsize, poff, sp, order, slev, n_real, *grid,
                      rowwise, oi, oj)
    if bad:
        raise RuntimeError("neighbour search: fill pass disagrees with count pass")
    if rowwise:
        rank = np.empty(n, np.int64)
        rank[order] = np.arange(n)
        oi, oj = _as_found(oi, oj, rows, rank, level, halfsp[level], reach)
        return PairList(oi, oj, p3, wrap, half, _owners(n, n_real), None, None, rows=rows)
    return PairList(oi, oj, p3, wrap, half, _owners(n, n_real), poff, order)


def _as_found(oi, oj, rows, rank, level, halfsp, reach):
    """The pairs of a rowwise search (``oi`` the row that found them, itself included),
    each once, as the full search finds it: the lower reach level finds, in one level
    the smaller sorted slot (``rank``) where the level is searched by half-space
    (``halfsp``, per particle), else the larger reach (ties: the smaller slot); in 1D
    (``level`` None) the larger reach, ties the smaller index."""
    keep = (oi != oj) & ~(rows[oj] & (rank[oj] < rank[oi]))  # a pair of two rows: once
    i, j = oi[keep], oj[keep]
    ri, rj = reach[i], reach[j]
    if level is None:
        flip = (rj > ri) | ((rj == ri) & (j < i))
    else:
        li, lj = level[i], level[j]
        first = rank[j] < rank[i]
        flip = (lj < li) | ((lj == li) & np.where(halfsp[i], first,
                                                   (rj > ri) | ((rj == ri) & first)))
    return np.where(flip, j, i), np.where(flip, i, j)


def _owners(n, n_real):
    """Owner of each searched particle's pair terms: itself if real, none (-1) if a ghost."""
    owner = np.arange(n, dtype=np.int32)
    owner[n_real:] = -1
    return owner


@hot_loop
def _sweep_1d(slots, xs, rs, sidx, n_real, length, periodic, write, poff, oi, oj, counts,
              rowwise, radius):
    """1D pair search on positions sorted by x (`xs`, reaches `rs`, particle `sidx`) by
    the finders in the sorted slots ``slots``.

    Slot ``t`` keeps the pairs within its reach that it owns: the larger reach, ties
    to the smaller particle index, so each pair is found once (``rowwise``: all its
    pairs, out to ``radius``, the largest reach, each at the distance its owner
    measures). Periodic: the sorted ring is walked past its ends with an image shift of
    ``length`` (reach < length/2 keeps the two directions from finding the same pair).
    Count pass (``write`` False) or fill pass at ``poff[u]`` for finder ``u``; dx = x_i -
    x_j, i the finder.
    """
    n = xs.shape[0]
    for u in nb.prange(slots.shape[0]):
        t = slots[u]
        xt = xs[t]
        rt = rs[t]
        a = sidx[t]
        ghost = a >= n_real
        k = poff[u] if write else 0
        for direction in (1, -1):
            for step in range(1, n):
                s = t + direction * step
                shift = 0.0
                if s >= n or s < 0:
                    if not periodic:
                        break
                    s -= direction * n
                    shift = direction * length
                d = direction * (xs[s] + shift - xt)
                if d >= (radius if rowwise else rt):
                    break
                b = sidx[s]
                if ghost and b >= n_real:
                    continue
                rb = rs[s]
                own = rt > rb or (rt == rb and a < b)
                if rowwise and not own:  # as s measures it, walking back to t
                    d = -direction * (xt - shift - xs[s])
                if (d < max(rt, rb)) if rowwise else own:
                    if write:
                        oi[k] = a
                        oj[k] = b
                    k += 1
        counts[u] = k - (poff[u] if write else 0)


def _find_pairs_1d(pos, reach, lo, hi, periodic, n_real, rows):
    """`find_pairs` in 1D by sort and sweep (see the module notes), restricted to the
    pairs of ``rows`` (a mask, or None) as :func:`_search` does."""
    x = np.ascontiguousarray(pos[:, 0])
    order = np.argsort(x, kind="stable")
    xs = x[order]
    rs = reach[order]
    n = x.shape[0]
    length = float(hi[0] - lo[0]) if periodic else 0.0
    rowwise = rows is not None
    slots = np.flatnonzero(rows[order]) if rowwise else np.arange(n)
    work = 8 * len(slots)
    counts = np.empty(len(slots), np.int64)
    none = np.empty(0, np.int32)
    args = (xs, rs, order, n_real, length, periodic)
    _sweep_1d(work, slots, *args, False, np.empty(0, np.int64), none, none, counts,
              rowwise, float(rs.max()))
    poff, oi, oj = _pair_arrays(counts)
    _sweep_1d(work, slots, *args, True, poff, oi, oj, counts, rowwise, float(rs.max()))
    p3 = np.zeros((n, 3))
    p3[:, 0] = x
    wrap = np.array([length, 0.0, 0.0])
    half = np.array([0.5 * length if periodic else np.inf, np.inf, np.inf])
    if rowwise:
        rank = np.empty(n, np.int64)
        rank[order] = np.arange(n)
        oi, oj = _as_found(oi, oj, rows, rank, None, None, reach)
        return PairList(oi, oj, p3, wrap, half, _owners(n, n_real), None, None, rows=rows)
    return PairList(oi, oj, p3, wrap, half, _owners(n, n_real), poff, order)


def _pair_arrays(counts):
    """Pair offsets from per-slot counts, and the empty pair arrays (i, j: int32 particle
    indices) they size. Large outputs are allocated by NumPy (which requests huge pages)."""
    poff = np.zeros(len(counts) + 1, np.int64)
    np.cumsum(counts, out=poff[1:])
    npair = int(poff[-1])
    return poff, np.empty(npair, np.int32), np.empty(npair, np.int32)


def _make_csr(oi, oj, poff, order, n):
    """Build the CSR view (see `PairList`); returns offsets, pair, other, sign."""
    npair = oi.shape[0]
    pair = np.empty(2 * npair, np.int64)
    other = np.empty(2 * npair, np.int64)
    sign = np.empty(2 * npair)
    # The CSR layout does not depend on the chunk count; more chunks only
    # add parallelism (and 4 * N bytes of counts each).
    nchunk = max(1, min(nb.get_num_threads(), _MAX_CSR_CHUNKS, npair // 65536))
    if nchunk == 1 or poff is None:
        offsets = _build_csr_serial(oi, oj, n, pair, other, sign)
    else:
        offsets = _build_csr(oi, oj, poff, order, nchunk, pair, other, sign)
    return offsets, pair, other, sign
