"""The time loops of :class:`gsph.Simulation`: global steps, and hierarchical individual
time steps in flux-exchange form.

:class:`GlobalSteps` (``timesteps="global"``, the default) advances every particle by
the smallest step limit (I02 §3.5, kick-drift-kick gravity around it).
:class:`IndividualSteps` (``Simulation(..., timesteps="individual")``) advances in
blocks. A block of length T is
an integer time line of ``TICKS`` = 2**MAX_LEVEL ticks; a particle on level b takes steps
of T / 2**b, each starting at a multiple of its length (power-of-two bins, as in Gadget:
Springel 2005, MNRAS 364, 1105, §5). At every tick where some particle's step ends (a
sync point) the particles starting a step are *active*:

1. gravity: the closing half kick of the step that ended, with the accelerations at the
   sync point (kick-drift-kick per particle);
2. levels: each active particle's level from its own limits (hydro signal speed,
   gravity), no more than ``LEVEL_GAP`` levels (a factor 4 in step) coarser than any
   neighbour's (Saitoh & Makino 2009, ApJ 697, L99), and aligned (a step starts at a
   multiple of its length). An inactive particle more than ``LEVEL_GAP`` levels coarser
   than a neighbour that starts a step is woken: its step ends now and it starts a new
   one (this is how a shock reaches cold gas that took a long step). As in Saitoh &
   Makino, only the pairs of particles starting a step are checked (those of the woken
   ones searched in turn, until none is woken): two inactive particles that drift into
   reach are checked when the finer one's step ends;
3. hydro, in flux-exchange form (as in AREPO, Springel 2010, §7, and GIZMO, Hopkins
   2015, §2.7): every pair with an active member solves its Riemann problem and
   exchanges momentum and energy, applied to *both* particles, over the time from the
   end of the pair's previous interval, min(old ends), to the end of its new one,
   N = min(new ends) (:func:`gsph.hydro.godunov.pair_fluxes`). Each pair's exchanges
   cover time exactly once (a woken particle's pairs are paid back for the part of
   their old interval it cuts off), and are equal and opposite, so total momentum and
   energy are conserved to round-off in pure hydro whatever the levels. Each particle
   takes the exchanges as v += dv, u += de - v*.dv (v* = v + dv/2: the kinetic energy
   change is exact, I02 §3.5) and moves by -(N - now) dv / 2, so that its position at
   the end of the pair's interval is that of a kick centred on it; with a single level
   this is the global step;
4. the opening half kick of gravity for the active particles, then every particle drifts
   to the next sync point.

Only the particles that start a step sum their density, gradients and signal speed
afresh, over the pairs of a neighbour search restricted to them
(``find_pairs(..., rows=)``: the h iteration's, :func:`gsph.smoothing.consistent_h`); the
others' density is predicted from their last, rho exp(-div v dt) (as Gadget, Springel
2005, §5), their pressure follows their current u, and their gradients are kept. A sync
point thus costs in proportion to the pairs of its free particles, plus O(N) array
operations. Gravity walks the tree for the active particles only (for all with the
adaptive softening's dh/dx terms, which need every neighbour's dE_pot/dh).

All particles are synchronised at the block's end (their velocities fully kicked), where
``run()`` writes outputs and checkpoints: a block leaves no state behind but the
particles', so restarts stay bit-exact. The block length is the largest step allowed,
the smallest particle limit times the largest power of two below the ratio of the
largest to the smallest (:meth:`IndividualSteps.step_limit`), so a flow whose limits all
agree within a factor 2 takes global steps.
"""
import math
import types

import numba
import numpy as np

from .hydro.godunov import time_centred_update
from .neighbours import PairList

__all__ = ["GlobalSteps", "IndividualSteps", "MAX_LEVEL", "LEVEL_GAP"]

#: The finest level: a block is 2**MAX_LEVEL ticks.
MAX_LEVEL = 40
TICKS = 1 << MAX_LEVEL
#: Neighbours' levels differ by at most this (a factor 2**LEVEL_GAP = 4 in step).
LEVEL_GAP = 2


def aligned_level(tau):
    """The coarsest level whose steps can start at tick ``tau``."""
    if tau == 0:
        return 0
    return MAX_LEVEL - ((tau & -tau).bit_length() - 1)


@numba.njit(cache=True)
def limit_levels(pi, pj, real_of, level, free, floor):
    """Raise ``level`` until no pair's levels differ by more than LEVEL_GAP; a particle
    raised that does not start a step now gets woken (``free`` set). Each raised level is
    at least ``floor``, the coarsest aligned one. Pairs hold rows (``real_of``: their
    particles). Returns the number of passes.

    :meth:`IndividualSteps._limit` runs it over the pairs of the particles whose level
    changes (the free ones), as Saitoh & Makino (2009) check the neighbours of the active
    particles."""
    passes = 0
    changed = True
    while changed:
        changed = False
        passes += 1
        for k in range(pi.shape[0]):
            a = real_of[pi[k]]
            b = real_of[pj[k]]
            if a < 0 or b < 0 or a == b:
                continue
            for side in range(2):
                x, y = (a, b) if side == 0 else (b, a)
                need = level[y] - LEVEL_GAP
                if level[x] < need:
                    free[x] = True
                    level[x] = max(need, floor)
                    changed = True
    return passes


def desired_levels(T, limits):
    """The coarsest level b >= 0 with T / 2**b <= each limit."""
    with np.errstate(divide="ignore"):
        b = np.ceil(np.log2(np.maximum(T / limits, 1.0)))
    b = np.where(np.isfinite(b), b, MAX_LEVEL + 1).astype(np.int64)
    b[np.ldexp(T, -np.minimum(b, 1000).astype(np.int64)) > limits] += 1  # log2 rounding
    return b


class _Steps:
    """What both time loops share: a step is atomic (a failure or an interrupt inside it
    restores the state it started from, and the exception propagates), and a step that
    took place is counted and recorded."""

    def __init__(self, sim):
        self.sim = sim

    def step(self, dt=None):
        """Advance one step of at most ``dt`` (a block, for individual steps)."""
        sim = self.sim
        saved = sim._saved_state()
        guard = sim._interrupt
        try:
            if guard is not None:
                guard.abortable = True
            dt, radiated = self._advance(dt)
            sim._check_guards(radiated)
        except BaseException:
            if guard is not None:
                guard.abortable = False
            sim._restore_state(saved)
            raise
        if guard is not None:
            guard.abortable = False
        sim._finish_step(dt, radiated)


class GlobalSteps(_Steps):
    """One step for all particles: kick-drift-kick gravity around the time-centred hydro
    update of I02 §3.5, then cooling and chemistry over the step at the density of its
    start (operator splitting).

    Where the step would leave a particle with u <= 0 (a cold particle next to a strong
    pressure jump pushed past v* by a step too long for it), it is retried with half the
    step, up to ``MAX_HALVINGS`` times; each try is a complete conservative step.
    """

    #: How often one step may be halved to keep the internal energy positive.
    MAX_HALVINGS = 10

    def step_limit(self):
        """The longest step allowed: the smallest of the modules' limits."""
        return self.sim.timestep()

    def _advance(self, dt):
        """The step's update; returns (dt taken, energy the cooling took out)."""
        sim = self.sim
        n = len(sim.pos)
        f = sim._prepare() if sim.hydro is not None else None
        if dt is None:
            dt = sim.timestep()
        for attempt in range(self.MAX_HALVINGS + 1):
            vel = sim.vel if sim.gravity is None else sim.vel + 0.5 * dt * sim._g_acc
            if sim.hydro is None:
                acc, work = np.zeros((n, 3)), np.zeros(n)
                break
            acc, work = sim.hydro.accelerations(
                f.pairs, f, dt, n, vel_drift=None if sim.gravity is None else vel)
            if attempt == self.MAX_HALVINGS or self._energy_stays_positive(vel, acc, work,
                                                                            dt):
                break
            dt *= 0.5
        sim.vel = vel
        time_centred_update(n, sim.pos, sim.vel, sim.u, acc, work, dt)
        if "boundaries" in sim.plan:
            sim.box.wrap(sim.pos, sim.vel)
        if f is not None:
            sim.h = sim._consistent_h(dt=dt) if sim._h_rule.smoothing == "consistent" \
                else f.h_next
        if sim.gravity is not None:
            sim._update_gravity()
            sim.vel += 0.5 * dt * sim._g_acc
        sim._check_state(sim.step_count + 1, sim.time + dt, "the hydro update")
        radiated = 0.0
        if sim.cooling is not None:
            u_before = sim.u.copy()
            sim.cooling.apply(f.rho[:n], sim.u, sim._species(), sim.time, dt)
            sim._check_state(sim.step_count + 1, sim.time + dt, "cooling")
            radiated = float(np.sum(sim.mass * (u_before - sim.u)))
        if sim.chemistry is not None:
            sim.chemistry.apply(f.rho[:n], sim.u, sim.abundances, sim.time, dt)
            sim._check_state(sim.step_count + 1, sim.time + dt, "chemistry")
        sim.particle_updates += n
        return dt, radiated

    def _energy_stays_positive(self, vel, acc, work, dt):
        """Whether the time-centred update with ``dt`` keeps every u > 0 (I02 §3.5)."""
        dv = dt * acc
        du = -dt * work - np.einsum("ij,ij->i", vel + 0.5 * dv, dv)
        return bool(np.all(self.sim.u + du > 0.0))


class IndividualSteps(_Steps):
    """The time loop of individual time steps for one :class:`gsph.Simulation`.

    Attributes
    ----------
    sync_points, wakeups : int
        Sync points taken (each a pass over the pairs of the active particles), and steps
        cut short by a wake-up, since the start.
    finest_level : int
        The finest level of the last block (its steps span a factor 2**finest_level).
    """

    def __init__(self, sim):
        if sim.hydro is not None and sim.hydro.name != "godunov":
            raise ValueError("individual time steps need the Godunov scheme (its pair "
                             "exchanges are applied to both particles): use "
                             "timesteps='global' with StandardSPH")
        super().__init__(sim)
        self.sync_points = 0
        self.wakeups = 0
        self.finest_level = 0

    def _limits(self):
        """Each particle's step limit (the smallest of its modules')."""
        out = None
        for limit in self.sim._step_limits().values():
            out = limit if out is None else np.minimum(out, limit)
        return np.broadcast_to(out, (len(self.sim.pos),)).astype(float)

    def step_limit(self):
        """The longest block: the smallest limit times 2**k, k the largest with that at
        most the largest limit (so limits within a factor 2 of each other give one level)."""
        limits = self._limits()
        lo, hi = float(limits.min()), float(limits.max())
        if not lo > 0:
            return lo
        if not math.isfinite(hi):
            hi = lo * 2.0 ** MAX_LEVEL
        k = min(MAX_LEVEL, int(math.floor(math.log2(hi / lo))))
        return lo * 2.0 ** max(k, 0)

    def _advance(self, dt):
        """One block of length ``dt`` (:meth:`step_limit` when None); returns (dt, energy
        the cooling took out)."""
        dt = self.step_limit() if dt is None else dt
        self.radiated = 0.0
        self._block(dt)
        return dt, self.radiated

    #: How often the levels at one sync point may be refined to keep u > 0.
    MAX_REFINES = 10

    def _block(self, T):
        """Advance the particles by one block of length T (steps 1-4 of the module)."""
        sim = self.sim
        n = len(sim.pos)
        self.T, self.tick = T, T / TICKS
        self.level = np.zeros(n, np.int64)
        self.start = np.zeros(n, np.int64)
        self.end = np.zeros(n, np.int64)
        self.g_open = np.zeros((n, 3))
        self.finest_level = 0
        if sim.gravity is not None:  # updated row by row below: copies, for a restore
            sim._g_acc, sim._g_phi = sim._g_acc.copy(), sim._g_phi.copy()
        tau = 0
        while True:
            ending = self.end == tau
            self.fresh = ending.copy()  # whose gravity is that of tick tau
            if sim.gravity is not None and tau > 0:
                self._gravity_at(ending, all_rows=tau == TICKS)
                span = self.tick * (self.end - self.start)[ending]
                sim.vel[ending] += (0.5 * span)[:, None] * sim._g_acc[ending]
            if tau == TICKS:
                self._source_terms(ending, tau)
                return
            nxt = self._sync(tau, ending)
            sim.pos += sim.vel * ((nxt - tau) * self.tick)
            if "boundaries" in sim.plan:
                sim.box.wrap(sim.pos, sim.vel)
            if sim.hydro is not None and sim._h_rule.smoothing == "consistent":
                starting = np.flatnonzero(self.end == nxt)
                sim.h = sim._consistent_h(rows=starting,
                                          dt=(nxt - self.fresh_tick[starting]) * self.tick)
            sim._fields = None
            sim._check_state(sim.step_count + 1, sim.time + nxt * self.tick,
                             "the hydro update")
            tau = nxt

    def _sync(self, tau, ending):
        """Levels, kicks and pair exchanges of the particles starting a step at tick
        ``tau`` (``ending``: those whose step ends there); returns the next sync tick."""
        sim = self.sim
        n = len(sim.pos)
        f = self._prepare(tau, ending) if sim.hydro is not None else None
        limits = self._limits()
        want = desired_levels(self.T, limits)
        floor = aligned_level(tau)
        free = ending.copy()
        level = np.where(free, np.maximum(want, floor), self.level)
        vel_tau = sim.vel
        if f is not None:
            real_of = self._real_of(f)
            pairs = f.pairs
            queried = np.ones(n, bool) if pairs.rows is None else pairs.rows[:n].copy()
        for attempt in range(self.MAX_REFINES + 1):
            if f is not None:
                pairs = self._limit(f, pairs, queried, real_of, level, free, floor)
            self._check_levels(level, limits)
            woken = free & ~ending
            end = np.where(free, tau + (TICKS >> level), self.end)
            vel = vel_tau.copy()
            if sim.gravity is not None:
                if tau > 0:
                    self._gravity_at(woken & ~self.fresh)
                g = sim._g_acc
                if woken.any():  # a cut step: pay back the rest of its opening kick
                    vel[woken] += (0.5 * self.tick * (tau - self.start[woken]))[:, None] \
                        * g[woken] - (0.5 * self.tick * (self.end[woken] - tau))[:, None] \
                        * self.g_open[woken]
                    if f is not None:
                        f.vel[:n][woken] = vel[woken]
                vel[free] += (0.5 * self.tick * (end - tau)[free])[:, None] * g[free]
            if f is None:
                break
            dv, work, shift = self._exchange(f, pairs, real_of, free, end, tau, vel)
            vs = vel + 0.5 * dv
            u = sim.u - work - np.einsum("ij,ij->i", vs, dv)
            bad = u <= 0.0
            if not bad.any() or attempt == self.MAX_REFINES:
                break
            level = np.where(bad, np.maximum(level + 1, floor), level)
            free |= bad
        if sim.gravity is not None:
            self.g_open[free] = sim._g_acc[free]
        if f is not None:
            sim.u = u
            vel += dv
            sim.pos -= shift
            if sim._h_rule.smoothing == "lagged":
                sim.h = np.where(ending, f.h_next, sim.h)
        sim.vel = vel
        if tau > 0:
            self._source_terms(free, tau, f)
        self.level = level
        self.finest_level = max(self.finest_level, int(level.max()))
        self.wakeups += int(woken.sum())
        self.start = np.where(free, tau, self.start)
        self.end = end
        sim.particle_updates += int(free.sum())
        self.sync_points += 1
        return int(end.min())

    def _prepare(self, tau, rows):
        """The fields at tick ``tau``: summed afresh for the particles ``rows`` (those
        starting a step), the others' density predicted from their last, rho exp(-div v
        dt) (as Gadget does, Springel 2005 §5), and their gradients and signal speeds
        kept; a block's first sync point sums them all."""
        sim = self.sim
        n = len(sim.pos)
        if tau == 0:
            f = sim._prepare()
            rows = np.ones(n, bool)
            self.fresh_tick = np.zeros(n, np.int64)
            self.stale = types.SimpleNamespace(rho=np.empty(n), grad_rho=np.empty((n, 3)),
                                               grad_p=np.empty((n, 3)),
                                               grad_v=np.empty((n, 3, 3)), v_sig=np.empty(n),
                                               div_v=np.empty(n), rho_fresh=np.empty(n))
        else:
            st = self.stale
            st.rho = st.rho_fresh * np.exp(-st.div_v * ((tau - self.fresh_tick) * self.tick))
            f = sim._prepare(rows=rows, stale=st)
        st = self.stale
        for name in ("grad_rho", "grad_p", "grad_v", "v_sig"):
            getattr(st, name)[rows] = getattr(f, name)[:n][rows]
        st.rho_fresh[rows] = f.rho[:n][rows]
        st.div_v[rows] = np.trace(f.grad_v[:n][rows], axis1=1, axis2=2)
        self.fresh_tick[rows] = tau
        return f

    def _source_terms(self, rows, tau, f=None):
        """Cooling, then chemistry, of the particles ``rows`` over the steps they end at
        tick ``tau`` (cut short for the woken), at their density there (operator
        splitting, as the global step), one call per step length; the energy the cooling
        takes out adds to ``radiated``."""
        sim = self.sim
        if sim.cooling is None and sim.chemistry is None:
            return
        f = sim._prepare() if f is None else f
        n = len(sim.pos)
        when = sim.step_count + 1, sim.time + tau * self.tick
        span = np.where(rows, tau - self.start, 0)
        for length in np.unique(span[span > 0]):
            idx = np.flatnonzero(span == length)
            t0, dt = sim.time + (tau - length) * self.tick, length * self.tick
            rho, u = f.rho[:n][idx], sim.u[idx]
            species = sim._species()[idx]
            if sim.cooling is not None:
                before = u.copy()
                sim.cooling.apply(rho, u, species, t0, dt)
                sim.u[idx] = u
                sim._check_state(*when, "cooling")
                self.radiated += float(np.sum(sim.mass[idx] * (before - u)))
            if sim.chemistry is not None:
                sim.chemistry.apply(rho, u, species, t0, dt)
                sim.abundances[idx] = species
                sim._check_state(*when, "chemistry")

    def _gravity_at(self, rows, all_rows=False):
        """Self-gravity at the current positions for the particles ``rows`` (a mask): a
        tree walk for them alone, or for all with the adaptive softening's dh/dx terms
        (which need every neighbour's dE_pot/dh) or ``all_rows``."""
        sim = self.sim
        if not (rows.any() or all_rows):
            return
        if all_rows or (sim.gravity.dh_terms and sim.hydro is not None and sim.G > 0):
            sim._update_gravity()
            self.fresh[:] = True
            return
        soft = sim.h if sim.gravity.softening is None else sim.gravity.softening
        idx = np.flatnonzero(rows)
        sim._g_acc[idx], sim._g_phi[idx] = sim.gravity.compute(sim.pos, sim.mass, soft,
                                                               G=sim.G, targets=idx)
        self.fresh[idx] = True

    def _check_levels(self, level, limits):
        """SimulationError for a particle whose limit needs a level beyond MAX_LEVEL."""
        bad = np.flatnonzero(level > MAX_LEVEL)
        if bad.size:
            from .simulation import SimulationError

            i = int(bad[np.argmin(limits[bad])])
            raise SimulationError(
                f"particle {i} (id {self.sim.ids[i]}) needs a step of {limits[i]:.3e}, below "
                f"2^-{MAX_LEVEL} of the block of {self.T:.3e}: the steps span too many "
                "levels")

    def _real_of(self, f):
        """The particle of every row of the prepared fields (ghosts: their parents)."""
        return np.concatenate([np.arange(f.n_real), f.parent]).astype(np.int64)

    def _limit(self, f, pairs, queried, real_of, level, free, floor):
        """:func:`limit_levels` over the pairs of the free particles (step 2): ``pairs``
        (of the prepared fields ``f``) hold those of ``queried`` (updated); the pairs of
        particles it frees are searched (``find_pairs(..., rows=)``, the points and reach
        of ``f``) and it runs again, until it frees none. Returns the pairs of all the free
        particles (those searched later after the others)."""
        sim = self.sim
        while True:
            limit_levels(pairs.i, pairs.j, real_of, level, free, floor)
            new = free & ~queried
            if not new.any():
                return pairs
            m = len(f.pos) - len(pairs.image_of)  # particles and wall ghosts
            more = sim._find_pairs(f.pos[:m], sim._reach_factor * f.h[:m], f.n_real, new,
                                   f.parent[:m - f.n_real])
            old = queried[real_of]
            keep = ~(old[more.i] | old[more.j])  # not yet in ``pairs``
            queried |= new
            rows = queried[real_of]
            pairs = PairList(np.concatenate([pairs.i, more.i[keep]]),
                             np.concatenate([pairs.j, more.j[keep]]), pairs.pos, pairs.wrap,
                             pairs.half, pairs.owner, None, None, pairs.image_of,
                             pairs.shift, None if rows.all() else rows)

    def _exchange(self, f, pairs, real_of, free, end, tau, vel):
        """Velocity impulses, specific energy losses and position offsets of every
        particle from the pairs (of ``pairs``) with a member in ``free`` (step 3;
        ``real_of``: the particle of each row of ``f``)."""
        sim = self.sim
        schedule = np.empty((5, len(f.pos)))
        schedule[0] = free[real_of]
        schedule[1] = self.end[real_of]
        schedule[2] = end[real_of]
        schedule[3, 0] = tau
        schedule[4, 0] = self.tick
        vel_drift = f.vel if sim.gravity is None else vel
        return sim.hydro.impulses(pairs.touching(free, real_of), f, schedule,
                                  len(sim.pos), vel_drift)
