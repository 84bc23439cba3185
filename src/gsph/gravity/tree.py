"""Barnes-Hut octree with quadrupole moments for the Gaussian pair law.

Build: particles are sorted along a Morton (Z-order) curve of 21 bits per axis; nodes are
the Morton cells, split top-down into their non-empty octants (cells with a single
non-empty octant are skipped, so every internal node has 2-8 children) until they hold
at most ``leaf_size`` particles. Nodes are stored in depth-first order with a skip index
(the next node outside the subtree), so the walk needs no stack.

Moments: mass, centre of mass, traceless quadrupole Q_ab = sum m (3 x_a x_b - x^2 delta_ab)
about the centre of mass, the bounding box and the largest h in the node.

Walk: targets are walked in groups, runs of consecutive sibling nodes of at most
``group_size`` particles in all (cache-ordered: consecutive in Morton order), one
stackless depth-first walk per group. A node at distance d from the nearest point of the
group's bounding box to its centre of mass takes the node's multipole expansion
(Newtonian, to quadrupole order; e.g. Hernquist 1987, ApJS 64, 715, eq. 2.4) for every
member of the group when

    d > l / theta + delta  and  d > 4 sqrt(h_g^2 + h_max^2) + b,

with l the largest side of the node's bounding box, delta the distance of the centre of
mass from the box centre (Barnes 1994, in Computational Astrophysics, eq. 1; Salmon &
Warren 1994, J. Comp. Phys. 111, 136), h_g the group's largest h and b the largest member
distance from the centre of mass, so every member is beyond 4 H of every target, where the
pair law is Newtonian to 5e-7. Nodes of one or two particles are summed as point masses
instead (cheaper than the expansion, and exact). Otherwise the node is opened; the
members of an opened leaf are summed with the pair law of :mod:`gsph.gravity.pairwise`:
as point masses where the leaf's box is beyond 6.5 H of the group's (where the pair law is
Newtonian to round-off, so the sums are the same), else pair by pair with
:func:`~gsph.gravity.pairwise.pair_factors`. The point-mass and multipole sums run over the
group's targets in the innermost loop, which the compiler vectorises.
"""
import math

import numba
import numpy as np
from numba import njit, prange

from .._jit import hot_loop
from .pairwise import NEWTON_X2, Solver, pair_factors

__all__ = ["Tree"]

_BITS = 21  # Morton bits per axis
#: Softened pairs are summed exactly inside this many H = sqrt(h_i^2 + h_max^2).
SOFT_OPEN = 4.0
# Columns of the node table: those the walk tests first, then the moments
_CX, _CY, _CZ, _ROPEN2, _HMAX2, _B, _M, _QXX, _QYY, _QZZ, _QXY, _QXZ, _QYZ = range(13)
_NCOL = 16  # padded to two cache lines
_DIRECT = 2  # accepted nodes of at most this many particles are summed as point masses
_LANES = 4  # group sums are padded to a multiple of the SIMD width (float64, AVX2)
_GROUPS_PER_CHUNK = 16  # dynamic scheduling of the parallel walk, in groups


@njit(cache=True)
def _morton_keys(pos):
    """Morton keys (21 bits per axis, in an int64) of positions in their bounding cube."""
    n = pos.shape[0]
    lo = np.empty(3)
    hi = np.empty(3)
    for a in range(3):
        lo[a] = pos[:, a].min()
        hi[a] = pos[:, a].max()
    side = max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2])
    scale = (1 << _BITS) / side if side > 0 else 0.0
    top = (1 << _BITS) - 1
    keys = np.empty(n, dtype=np.int64)
    for i in range(n):
        key = 0
        for a in range(3):
            c = min(int((pos[i, a] - lo[a]) * scale), top)
            for b in range(_BITS):
                key |= ((c >> b) & 1) << (3 * b + 2 - a)
        keys[i] = key
    return keys


@njit(cache=True)
def _build(keys, leaf_size):
    """Depth-first node list of sorted Morton ``keys``: (start, end, skip, leaf, parent)."""
    n = keys.shape[0]
    cap = 2 * n + 1
    start = np.empty(cap, dtype=np.int64)
    end = np.empty(cap, dtype=np.int64)
    parent = np.empty(cap, dtype=np.int64)
    leaf = np.empty(cap, dtype=np.bool_)
    st_s = np.empty(8 * _BITS + 8, dtype=np.int64)
    st_e = np.empty(8 * _BITS + 8, dtype=np.int64)
    st_l = np.empty(8 * _BITS + 8, dtype=np.int64)
    st_p = np.empty(8 * _BITS + 8, dtype=np.int64)
    bounds = np.empty(9, dtype=np.int64)
    top = 0
    st_s[0], st_e[0], st_l[0], st_p[0] = 0, n, 0, -1
    nn = 0
    while top >= 0:
        s, e, level, par = st_s[top], st_e[top], st_l[top], st_p[top]
        top -= 1
        k = nn
        nn += 1
        start[k], end[k], parent[k] = s, e, par
        leaf[k] = True
        if e - s <= leaf_size:
            continue
        while level < _BITS:  # descend until the cell splits into two or more octants
            shift = 3 * (_BITS - 1 - level)
            bounds[0] = s
            bounds[8] = e
            for c in range(1, 8):  # first index whose octant is >= c (binary search)
                a, b = bounds[c - 1], e
                while a < b:
                    mid = (a + b) >> 1
                    if (keys[mid] >> shift) & 7 < c:
                        a = mid + 1
                    else:
                        b = mid
                bounds[c] = a
            nonempty = 0
            for c in range(8):
                if bounds[c + 1] > bounds[c]:
                    nonempty += 1
            level += 1
            if nonempty > 1:
                leaf[k] = False
                for c in range(7, -1, -1):  # pushed in reverse: popped in octant order
                    if bounds[c + 1] > bounds[c]:
                        top += 1
                        st_s[top], st_e[top], st_l[top], st_p[top] = (bounds[c], bounds[c + 1],
                                                                      level, k)
                break
    size = np.ones(nn, dtype=np.int64)
    for k in range(nn - 1, 0, -1):
        size[parent[k]] += size[k]
    skip = np.arange(nn) + size
    return start[:nn].copy(), end[:nn].copy(), skip, leaf[:nn].copy(), parent[:nn].copy()


@hot_loop
def _moments(start, end, xs, ms, h2s, inv_theta, nodes, box):
    """Fill the node table (centre of mass, opening radius^2, h_max^2, b, mass, quadrupole)
    and the nodes' bounding boxes (lo, hi)."""
    for k in prange(start.shape[0]):
        s, e = start[k], end[k]
        m = 0.0
        cx = 0.0
        cy = 0.0
        cz = 0.0
        lo0, lo1, lo2 = xs[s, 0], xs[s, 1], xs[s, 2]
        hi0, hi1, hi2 = lo0, lo1, lo2
        hmax2 = 0.0
        for j in range(s, e):
            x, y, z = xs[j, 0], xs[j, 1], xs[j, 2]
            m += ms[j]
            cx += ms[j] * x
            cy += ms[j] * y
            cz += ms[j] * z
            lo0, lo1, lo2 = min(lo0, x), min(lo1, y), min(lo2, z)
            hi0, hi1, hi2 = max(hi0, x), max(hi1, y), max(hi2, z)
            hmax2 = max(hmax2, h2s[j])
        g0, g1, g2 = 0.5 * (lo0 + hi0), 0.5 * (lo1 + hi1), 0.5 * (lo2 + hi2)
        if m > 0:
            cx, cy, cz = cx / m, cy / m, cz / m
        else:
            cx, cy, cz = g0, g1, g2
        qxx = 0.0
        qyy = 0.0
        qzz = 0.0
        qxy = 0.0
        qxz = 0.0
        qyz = 0.0
        b2 = 0.0
        for j in range(s, e):
            dx, dy, dz = xs[j, 0] - cx, xs[j, 1] - cy, xs[j, 2] - cz
            r2 = dx * dx + dy * dy + dz * dz
            mj = ms[j]
            qxx += mj * (3.0 * dx * dx - r2)
            qyy += mj * (3.0 * dy * dy - r2)
            qzz += mj * (3.0 * dz * dz - r2)
            qxy += mj * 3.0 * dx * dy
            qxz += mj * 3.0 * dx * dz
            qyz += mj * 3.0 * dy * dz
            b2 = max(b2, r2)
        side = max(hi0 - lo0, hi1 - lo1, hi2 - lo2)
        delta = math.sqrt((cx - g0) ** 2 + (cy - g1) ** 2 + (cz - g2) ** 2)
        ropen = side * inv_theta + delta
        row = nodes[k]
        row[_CX], row[_CY], row[_CZ], row[_M] = cx, cy, cz, m
        row[_QXX], row[_QYY], row[_QZZ] = qxx, qyy, qzz
        row[_QXY], row[_QXZ], row[_QYZ] = qxy, qxz, qyz
        row[_ROPEN2], row[_HMAX2], row[_B] = ropen * ropen, hmax2, math.sqrt(b2)
        bk = box[k]
        bk[0], bk[1], bk[2], bk[3], bk[4], bk[5] = lo0, lo1, lo2, hi0, hi1, hi2


@njit(cache=True)
def _groups(start, end, skip, leaf, parent, group_size):
    """Target groups as particle ranges [lo, hi): runs of consecutive siblings among the
    largest nodes holding at most ``group_size`` particles (or leaves), merged while the
    run holds at most ``group_size`` particles; in depth-first (Morton) order."""
    nn = start.shape[0]
    lo = np.empty(nn, dtype=np.int64)
    hi = np.empty(nn, dtype=np.int64)
    ng = 0
    run_parent = -2  # parent of the open run (-2: none)
    k = 0
    while k < nn:
        if leaf[k] or end[k] - start[k] <= group_size:
            if parent[k] == run_parent and end[k] - lo[ng - 1] <= group_size:
                hi[ng - 1] = end[k]
            else:
                lo[ng], hi[ng] = start[k], end[k]
                ng += 1
                run_parent = parent[k]
            k = skip[k]
        else:
            run_parent = -2
            k += 1
    return lo[:ng].copy(), hi[:ng].copy()


@njit(cache=True, error_model="numpy")
def _rsqrt(r2):
    """1 / sqrt(r2), compiled without Python's zero-division check so that the loops
    calling it vectorise (r2 > 0 wherever it is called)."""
    return 1.0 / math.sqrt(r2)


@njit(cache=True, inline="always")
def _point_masses(xs, ms, j0, j1, px, py, pz, sx, sy, sz, sp, nt):
    """Add the Newtonian field of particles j0..j1-1 to the targets 0..nt-1 (the
    arithmetic of :func:`~gsph.gravity.pairwise.pair_factors` beyond 6.5 H)."""
    for j in range(j0, j1):
        xj, yj, zj, mj = xs[j, 0], xs[j, 1], xs[j, 2], ms[j]
        for t in range(nt):
            dx = px[t] - xj
            dy = py[t] - yj
            dz = pz[t] - zj
            rinv = _rsqrt(dx * dx + dy * dy + dz * dz)
            mf = mj * (rinv * rinv * rinv)
            sx[t] -= mf * dx
            sy[t] -= mf * dy
            sz[t] -= mf * dz
            sp[t] -= mj * rinv


@hot_loop
def _walk(glo, ghi, tlo, thi, targets, xs, ms, h2s, nodes, box, start, end, skip, leaf, G,
          acc, phi, dphi_dh):
    """acc[t], phi[t], dphi_dh[t] of the sorted particles targets[t], t in tlo[g]..thi[g]
    for group g (the targets among the particles glo[g]..ghi[g]-1).

    The group's bounding box and largest h are those of all its particles, so a target's
    sums do not depend on which other targets were asked for. A node overlapping the
    group's particle range is always opened (its own members are never in an expansion).
    """
    nn = start.shape[0]
    cap = (np.max(thi - tlo) + _LANES - 1) // _LANES * _LANES if tlo.shape[0] else 0
    for g in prange(glo.shape[0]):
        t0, t1 = tlo[g], thi[g]
        nt = t1 - t0
        ntp = (nt + _LANES - 1) // _LANES * _LANES  # padded with copies of the last target
        buf = np.zeros((8, cap))  # members' positions and sums, contiguous for SIMD loops
        px, py, pz, sx, sy, sz, sp, sd = buf[0], buf[1], buf[2], buf[3], buf[4], buf[5], \
            buf[6], buf[7]
        for t in range(ntp):
            i = targets[t0 + min(t, nt - 1)]
            px[t], py[t], pz[t] = xs[i, 0], xs[i, 1], xs[i, 2]
        gs, ge = glo[g], ghi[g]
        lo0, lo1, lo2 = xs[gs, 0], xs[gs, 1], xs[gs, 2]
        hi0, hi1, hi2 = lo0, lo1, lo2
        hg2 = 0.0
        for j in range(gs, ge):
            lo0, lo1, lo2 = min(lo0, xs[j, 0]), min(lo1, xs[j, 1]), min(lo2, xs[j, 2])
            hi0, hi1, hi2 = max(hi0, xs[j, 0]), max(hi1, xs[j, 1]), max(hi2, xs[j, 2])
            hg2 = max(hg2, h2s[j])
        k = 0
        while k < nn:
            row = nodes[k]
            cx, cy, cz = row[_CX], row[_CY], row[_CZ]
            ex = max(lo0 - cx, 0.0, cx - hi0)  # centre of mass to the group's box
            ey = max(lo1 - cy, 0.0, cy - hi1)
            ez = max(lo2 - cz, 0.0, cz - hi2)
            d2 = ex * ex + ey * ey + ez * ez
            hh2 = hg2 + row[_HMAX2]
            dpair = math.sqrt(d2) - row[_B]  # lower bound of the pair distances
            outside = start[k] >= ge or end[k] <= gs
            if (outside and dpair > 0 and dpair * dpair > SOFT_OPEN * SOFT_OPEN * hh2
                    and d2 > row[_ROPEN2]):
                if end[k] - start[k] <= _DIRECT:
                    _point_masses(xs, ms, start[k], end[k], px, py, pz, sx, sy, sz, sp, ntp)
                else:
                    m = row[_M]
                    qxx, qyy, qzz = row[_QXX], row[_QYY], row[_QZZ]
                    qxy, qxz, qyz = row[_QXY], row[_QXZ], row[_QYZ]
                    for t in range(ntp):
                        dx = px[t] - cx
                        dy = py[t] - cy
                        dz = pz[t] - cz
                        rinv = _rsqrt(dx * dx + dy * dy + dz * dz)
                        rinv2 = rinv * rinv
                        rinv3 = rinv * rinv2
                        rinv5 = rinv3 * rinv2
                        qx = qxx * dx + qxy * dy + qxz * dz
                        qy = qxy * dx + qyy * dy + qyz * dz
                        qz = qxz * dx + qyz * dy + qzz * dz
                        q = dx * qx + dy * qy + dz * qz
                        radial = m * rinv3 + 2.5 * q * rinv5 * rinv2
                        sx[t] += qx * rinv5 - radial * dx
                        sy[t] += qy * rinv5 - radial * dy
                        sz[t] += qz * rinv5 - radial * dz
                        sp[t] -= m * rinv + 0.5 * q * rinv5
                k = skip[k]
            elif leaf[k]:
                bk = box[k]  # gap between the leaf's box and the group's
                fx = max(bk[0] - hi0, 0.0, lo0 - bk[3])
                fy = max(bk[1] - hi1, 0.0, lo1 - bk[4])
                fz = max(bk[2] - hi2, 0.0, lo2 - bk[5])
                if outside and fx * fx + fy * fy + fz * fz > NEWTON_X2 * hh2:
                    _point_masses(xs, ms, start[k], end[k], px, py, pz, sx, sy, sz, sp, ntp)
                else:
                    for t in range(nt):
                        i = targets[t0 + t]
                        xi, yi, zi, hi2_t = px[t], py[t], pz[t], h2s[i]
                        ax = 0.0
                        ay = 0.0
                        az = 0.0
                        p = 0.0
                        d = 0.0
                        for j in range(start[k], end[k]):
                            if j == i:
                                continue
                            dx = xi - xs[j, 0]
                            dy = yi - xs[j, 1]
                            dz = zi - xs[j, 2]
                            f, pj, w = pair_factors(dx * dx + dy * dy + dz * dz,
                                                    hi2_t + h2s[j])
                            mf = ms[j] * f
                            ax -= mf * dx
                            ay -= mf * dy
                            az -= mf * dz
                            p -= ms[j] * pj
                            d += ms[j] * w
                        sx[t] += ax
                        sy[t] += ay
                        sz[t] += az
                        sp[t] += p
                        sd[t] += d
                k = skip[k]
            else:
                k += 1
        for t in range(nt):
            acc[t0 + t, 0] = G * sx[t]
            acc[t0 + t, 1] = G * sy[t]
            acc[t0 + t, 2] = G * sz[t]
            phi[t0 + t] = G * sp[t]
            dphi_dh[t0 + t] = G * math.sqrt(h2s[targets[t0 + t]]) * sd[t]


class Tree(Solver):
    """Barnes-Hut octree gravity with quadrupoles and the exact pair law at short range.

    Parameters
    ----------
    theta : float
        Opening angle (0 < theta <= 1); smaller is more accurate. The default 0.7 gives
        median and 99th-percentile relative force errors of 4e-4 and 2.1e-3 on a Plummer
        sphere of 1e5 particles and 1.0e-3 and 4.0e-3 in a uniform cube
        (``benchmarks/gravity_vs_pytreegrav.py``, ``docs/benchmarks/gravity.json``).
    leaf_size : int
        Largest number of particles in a leaf.
    group_size : int
        Targets in one run of sibling nodes of at most this many particles share one
        tree walk.
    G, softening : float, optional
        For :class:`gsph.Simulation` runs: G (None: the scene's) and a fixed softening
        width (None: the smoothing lengths); see :class:`gsph.gravity.pairwise.Solver`.
    dh_terms : bool
        With the adaptive softening, add the energy-conserving dh/dx force terms
        (:mod:`gsph.gravity.softening`); default False.
    softening_min : float or Quantity, optional
        A floor under the adaptive softening (see :class:`gsph.gravity.pairwise.Solver`).

    Notes
    -----
    Each target's sum runs over the nodes in one fixed depth-first order, so the results
    are bitwise identical for any number of threads, and for any other set of targets
    asked for with it. The tree is rebuilt at every call; the walks cost
    O(len(targets) log N).

    Examples
    --------
    >>> import numpy as np
    >>> from gsph.gravity import Direct
    >>> pos = np.random.default_rng(1).normal(size=(500, 3))
    >>> acc = Tree().accelerations(pos, 1.0 / 500, 0.05)
    >>> ref = Direct().accelerations(pos, 1.0 / 500, 0.05)
    >>> bool(np.median(np.linalg.norm(acc - ref, axis=1) / np.linalg.norm(ref, axis=1)) < 1e-3)
    True
    >>> Tree.from_config(Tree(theta=0.5).config())
    Tree(theta=0.5, leaf_size=12, group_size=32)
    """

    kind = "tree"

    def __init__(self, theta=0.7, leaf_size=12, group_size=32, G=None, softening=None,
                 dh_terms=False, softening_min=None):
        super().__init__(G, softening, dh_terms, softening_min)
        theta = float(theta)
        if not (0.0 < theta <= 1.0):
            raise ValueError(f"theta must lie in (0, 1], got {theta!r}")
        if int(leaf_size) != leaf_size or not 1 <= leaf_size <= 64:
            raise ValueError(f"leaf_size must be an integer in 1..64, got {leaf_size!r}")
        self.theta = theta
        self.leaf_size = int(leaf_size)
        if int(group_size) != group_size or not 1 <= group_size <= 1024:
            raise ValueError(f"group_size must be an integer in 1..1024, got {group_size!r}")
        self.group_size = int(group_size)

    def _options(self):
        return dict(theta=self.theta, leaf_size=self.leaf_size, group_size=self.group_size)

    def _sum(self, pos, mass, h2, G, targets):
        n = pos.shape[0]
        keys = _morton_keys(pos)
        order = np.argsort(keys, kind="stable")
        keys = keys[order]
        xs = pos[order]
        ms = mass[order]
        h2s = h2[order]
        start, end, skip, leaf, parent = _build(keys, self.leaf_size)
        nodes = np.empty((start.shape[0], _NCOL))
        box = np.empty((start.shape[0], 8))  # lo, hi, padded to a cache line
        _moments(n * 8, start, end, xs, ms, h2s, 1.0 / self.theta, nodes, box)
        if targets.shape[0] == n and np.array_equal(targets, np.arange(n)):
            by_key = order  # all particles: walk them in Morton order
            walk_targets = np.arange(n)
        else:
            rank = np.empty(n, dtype=np.int64)
            rank[order] = np.arange(n)
            sorted_targets = rank[targets]
            by_key = np.argsort(sorted_targets, kind="stable")  # walk in Morton order
            walk_targets = sorted_targets[by_key]
        glo, ghi = _groups(start, end, skip, leaf, parent, self.group_size)
        tlo = np.searchsorted(walk_targets, glo)
        thi = np.searchsorted(walk_targets, ghi)
        keep = thi > tlo
        glo, ghi, tlo, thi = glo[keep], ghi[keep], tlo[keep], thi[keep]
        walk_acc = np.empty((targets.shape[0], 3))
        walk_phi = np.empty(targets.shape[0])
        walk_dphi_dh = np.empty(targets.shape[0])
        chunk = numba.set_parallel_chunksize(_GROUPS_PER_CHUNK)  # groups vary in cost
        try:
            _walk(targets.shape[0] * 1000, glo, ghi, tlo, thi, walk_targets, xs, ms, h2s,
                  nodes, box, start, end, skip, leaf, G, walk_acc, walk_phi, walk_dphi_dh)
        finally:
            numba.set_parallel_chunksize(chunk)
        acc = np.empty_like(walk_acc)
        phi = np.empty_like(walk_phi)
        dphi_dh = np.empty_like(walk_dphi_dh)
        acc[by_key] = walk_acc
        phi[by_key] = walk_phi
        dphi_dh[by_key] = walk_dphi_dh
        return acc, phi, dphi_dh
