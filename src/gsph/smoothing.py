"""Self-consistent smoothing lengths: h_i rho*_i(h_i)^(1/d) = eta m_i^(1/d) solved each
step (Springel & Hernquist 2002, MNRAS 333, 649, §2; Price & Monaghan 2007, MNRAS 374,
1347, §3), for :class:`gsph.Simulation` and its time loops (:mod:`gsph.timeline`)."""
import numpy as np

from .hydro.density import smoothed_density_rows, smoothing_length

__all__ = ["consistent_h", "H_TOL", "H_ONE_STEP", "H_MARGIN", "H_MAX_ITER"]

#: Relative tolerance of the smoothing lengths: each h_i solves h_i rho*_i(h_i)^(1/d) =
#: eta m_i^(1/d) to this residual (Phantom's default tolh is 1e-4, Price et al. 2018,
#: PASA 35, e031). With the adaptive softening the energy that the dh/dx terms miss is
#: of the order of this residual per step.
H_TOL = 1e-6
#: A residual below this takes its Newton step without a pass to check it before the
#: final one: Newton's error squares (the next residual was below 0.5 r^2 in Sedov,
#: Evrard and noisy boxes), so it lands within ``H_TOL``; the final pass checks it.
H_ONE_STEP = 1e-3
#: The neighbour search of the h iteration reaches (1 + H_MARGIN) times the kernel
#: support, so h may grow by that much before a new search.
H_MARGIN = 0.05
#: Passes of the smoothing-length iteration before :class:`SimulationError`.
H_MAX_ITER = 100


def consistent_h(sim, rows=None, dt=None):
    """The smoothing lengths of ``sim`` (a :class:`gsph.Simulation`) that solve h_i
    rho*_i(h_i)^(1/d) = eta m_i^(1/d) at the current positions to ``H_TOL`` (rho*_i
    depends on h_i alone, so each is a scalar equation).

    Newton's method on f(h) = h rho*(h)^(1/d) - eta m^(1/d), f'(h) = rho*^(1/d) Omega
    (Omega of :func:`gsph.hydro.density.density_sums`), kept inside the bracket of the
    values already tried (bisection where Newton leaves it; f grows with h, Omega >= 0),
    a step growing h at most twofold. It starts from the current h, or with ``dt`` (the
    time since the prepared fields were computed, a number or one per row) from h exp(dt
    div v / d), the continuity equation with their velocity divergence. Each pass sums
    only the rows not yet converged (:func:`gsph.hydro.density.smoothed_density_rows`),
    over a neighbour search of the rows reaching ``H_MARGIN`` beyond their h (searched
    again when an h outgrows it); a row within ``H_ONE_STEP`` takes its last step
    unchecked, and the final pass (a search at the new h and the sums) checks it.

    ``rows``: an int array of the real particles to iterate (default all); the others
    keep their h, and the searches and sums are those of the rows alone (the pairs of
    the rows and their ghosts: ``find_pairs(..., rows=)``), but for a final pass of all
    where the gravity's dh/dx terms need every particle's Omega. Returns the new h of
    all particles, and leaves the final pass's pairs and rho, rho*, Omega (Omega with the
    dh/dx terms only; rho and rho* complete for the rows only when the pairs are theirs,
    ``PairList.rows``) in ``sim._next_density`` for the next prepared fields and gravity
    update: those a restart computes from the same state. SimulationError if a particle
    does not converge in ``H_MAX_ITER`` passes, or has no solution (too few particles in
    reach).
    """
    from .simulation import SimulationError

    n, d = len(sim.pos), sim.dim
    rule = sim._h_rule
    some = None  # the mask of the rows, where not all
    if rows is None:
        rows = np.arange(n)
    else:
        rows = np.asarray(rows)
        if rows.ndim != 1 or not np.issubdtype(rows.dtype, np.integer) or \
                (rows.size and (rows.min() < 0 or rows.max() >= n
                                or np.unique(rows).size < rows.size)):
            raise ValueError(f"rows must be distinct indices of the {n} particles, got "
                             f"{rows!r}")
        some = np.zeros(n, bool)
        some[rows] = True
    closed = (sim.box.periodic | sim.box.walls)[:d]
    extent = np.where(closed, sim.box.length[:d], np.ptp(sim.pos[:, :d], axis=0))
    h_max = 2.0 * float(np.sqrt(np.sum(extent ** 2))) / sim._reach_factor

    def search(h_of, mask):
        """Pairs within the reach of ``h_of`` (those of the particles ``mask`` and their
        ghosts, or all where None), and the real particle each searched point (particles,
        mirror ghosts, periodic images) copies."""
        reach = sim._reach_factor * h_of
        src = np.arange(n)
        gpos, parent = np.empty((0, 3)), src[:0]
        if "boundaries" in sim.plan:
            gpos, _, parent, _ = sim.box.ghosts(sim.pos, sim.vel, reach.max())
            src = np.concatenate([src, parent])
        pairs = sim._find_pairs(np.concatenate([sim.pos, gpos]), reach[src], n, mask,
                                parent)
        return pairs, np.concatenate([src, src[pairs.image_of]])

    h = sim.h.copy()
    if dt is not None and sim._fields is not None:
        div_v = np.trace(sim._fields.grad_v[rows], axis1=1, axis2=2)
        h[rows] *= np.exp(np.asarray(dt) * div_v / d)
    lo, hi = np.zeros(len(rows)), np.full(len(rows), np.inf)
    unchecked = np.zeros(len(rows), bool)  # took a step that no pass has checked
    todo = np.arange(len(rows))  # the rows iterated, as indices of ``rows``
    h_search = near = failure = None
    for _ in range(H_MAX_ITER):
        if not todo.size:  # the final pass: the sums at h check the rows
            dh_terms = sim.gravity is not None and sim.gravity.dh_terms
            pairs, copies = search(h, None if dh_terms else some)
            # Omega for the softening's dh/dx terms and the grad-h force
            omega = np.empty(n if dh_terms or rule.grad_h else 0)
            rho, rho_star = sim._density_sums(pairs, sim.mass[copies], h[copies], n,
                                               omega)
            res = h[rows] / smoothing_length(sim.mass[rows], rho_star[rows], d,
                                             rule.eta) - 1.0
            todo = np.flatnonzero(unchecked & ~(np.abs(res) < H_TOL))
            if not todo.size:
                sim._next_density = (pairs, rho, rho_star, omega)
                return h
            unchecked[:] = False
            sel = np.arange(near.n_pairs)
            continue
        idx = rows[todo]
        if h_search is None or np.any(h[idx] > h_search[idx]):
            h_search = (1.0 + H_MARGIN) * (h if h_search is None else
                                                np.maximum(h_search, h))
            near, src = search(h_search, some)
            mass = sim.mass[src]
            sel = np.arange(near.n_pairs)
        slot = np.full(n, -1, np.int64)
        slot[idx] = np.arange(len(idx))
        own = near.owner
        hit = (own >= 0) & (slot[np.maximum(own, 0)] >= 0)
        sel = sel[hit[near.i[sel]] | hit[near.j[sel]]]
        rho_star, omega = smoothed_density_rows(
            len(sel), sel, near.i, near.j, near.pos, near.wrap, near.half, own, slot, idx,
            mass, h[idx], rule.c_smooth, d, sim._snorm, rule.kernel.q_max, rule.kernel.code)
        hh = h[idx]
        res = hh / smoothing_length(sim.mass[idx], rho_star, d, rule.eta) - 1.0
        tried = (idx, hh, res)
        low = res < 0  # f(h) = eta m^(1/d) res grows with h: the root is above
        lo[todo] = np.where(low, hh, lo[todo])
        hi[todo] = np.where(low, hi[todo], hh)
        if np.any(low & (hh >= h_max)):
            failure = (int(np.flatnonzero(low & (hh >= h_max))[0]), "has no solution: "
                       "with every particle in reach its rho* is still too small (too "
                       "few particles)")
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            new = np.minimum(hh - hh * res / ((1.0 + res) * omega), 2.0 * hh)
        out = ~((new > lo[todo]) & (new < hi[todo]))  # NaN included
        new[out] = np.where(np.isfinite(hi[todo]), 0.5 * (lo[todo] + hi[todo]),
                            2.0 * hh)[out]
        step = ~(np.abs(res) < H_TOL)
        h[idx[step]] = np.minimum(new[step], h_max)
        last = step & (np.abs(res) < H_ONE_STEP)
        unchecked[todo[last]] = True
        todo = todo[step & ~last]
    else:
        failure = (int(np.argmax(np.abs(tried[2]))),
                   f"did not converge in {H_MAX_ITER} passes")
    (idx, hh, res), (k, why) = tried, failure
    i = int(idx[k])
    raise SimulationError(
        f"the smoothing length of particle {i} (id {sim.ids[i]}, at "
        f"{sim.pos[i, :d].tolist()}, h = {hh[k]:.4g}) {why}; residual h rho*^(1/d) / "
        f"(eta m^(1/d)) - 1 = {res[k]:.2e}")
