"""Simulation: the time loop over a plan of steps built from what the scene asks for."""
import json
import math
import os
import sys
import time as _time

import numpy as np

from ._interrupt import DeferredInterrupt, caused_by_interrupt
from .boundaries import Box
from .gravity.softening import softening_accelerations
from .hydro.density import density_sums, gradients_and_signal_speed, smoothing_length
from .hydro import SCHEMES
from .hydro import from_config as hydro_from_config
from .hydro.godunov import Godunov
from .kernels import Gaussian
from .neighbours import find_pairs
from .particles import Particles, first_duplicate
from .scene import Scene
from .guards import check_guards
from .smoothing import H_MARGIN, H_MAX_ITER, H_ONE_STEP, H_TOL, consistent_h
from .timeline import GlobalSteps, IndividualSteps

__all__ = ["Simulation", "SimulationError"]

#: Snapshot variables: (quantity kind, long name, description).
SNAPSHOT_FIELDS = {
    "x": ("length", "position", "particle position"),
    "v": ("velocity", "velocity", "particle velocity"),
    "m": ("mass", "mass", "particle mass"),
    "u": ("specific_energy", "specific internal energy", "internal energy per unit mass"),
    "rho": ("density", "density", "summation density rho_i = sum_j m_j W(x_i - x_j, h_i)"),
    "p": ("pressure", "pressure", "ideal-gas pressure (gamma - 1) rho u"),
    "h": ("length", "smoothing length",
          "Gaussian kernel width h, W ~ exp(-r^2/h^2), truncated at q_max h"),
}


#: The potential, in snapshots of runs with self-gravity.
POTENTIAL_FIELD = ("specific_energy", "gravitational potential",
                   "kernel-convolved potential phi_i = -G sum_(j != i) m_j erf(r_ij/H_ij)/r_ij")


def _is_int(value):
    """An integer, not a bool (numpy integers included)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_real(value):
    """A real number, not a bool."""
    return isinstance(value, (int, float, np.integer, np.floating)) and \
        not isinstance(value, (bool, np.bool_))


def _check_snapshot_pattern(pattern):
    """Refuse a snapshot file pattern with unknown fields, or one that names every
    snapshot alike (each would replace the previous one)."""
    try:
        names = {pattern.format(index=i, step=i) for i in (0, 1)}
    except (KeyError, IndexError, ValueError, AttributeError) as err:
        raise ValueError(f"snapshot_path {pattern!r} is not a valid pattern ({err!r}): its "
                         "only fields are {index} (0, 1, ...) and {step}") from None
    if len(names) == 1:
        raise ValueError(f"snapshot_path {pattern!r} gives every snapshot the same name: "
                         "put {index} or {step} in it, e.g. 'snap_{index:04d}.h5'")


def available_memory():
    """Bytes of memory available to a new allocation (Linux MemAvailable; else the free
    physical pages), or None where the system does not say."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _check_modules(gravity, cooling, chemistry):
    """TypeError, saying what to give instead, for a physics module of the wrong kind
    (e.g. the string ``"tree"`` for ``gravity``)."""
    from .gravity.pairwise import Solver
    from .thermo import Cooling, Network

    for name, module, kind, example in (
            ("gravity", gravity, Solver, "gsph.gravity.Tree()"),
            ("cooling", cooling, Cooling, "gsph.thermo.ConstantCoolingTime(tau=1.0)"),
            ("chemistry", chemistry, Network, "gsph.thermo.HydrogenIonisation()")):
        if module is not None and not isinstance(module, kind):
            raise TypeError(f"{name} must be a gsph module object such as {example}, "
                            f"got {module!r}")


#: Output-schedule state of a run that has written no snapshot: the next file index, the
#: time of the last snapshot written, and the schedule t0 + k every (k = ``next``) of
#: ``snapshot_every`` (see :meth:`Simulation.run`).
_NO_OUTPUTS = {"index": 0, "last_time": None, "t0": None, "every": None, "next": 0}


def time_left(steps, wall, t_left, dt):
    """Pace and estimated wall-clock time still to go of a run: (steps/s, seconds).

    ``t_left / dt`` more steps at the pace of ``steps`` steps that took ``wall`` seconds;
    (None, None) before any step is timed. :meth:`Simulation.run` times the steps after
    its first one, which compiles the Numba kernels (seconds to minutes, once per
    installation; then they load from the cache) and would make the estimate far too long.

    Examples
    --------
    >>> time_left(steps=10, wall=2.0, t_left=1.0, dt=0.01)  # 100 steps at 5 steps/s
    (5.0, 20.0)
    >>> time_left(steps=0, wall=0.0, t_left=1.0, dt=0.01)
    (None, None)
    """
    if steps < 1 or not wall > 0:
        return None, None
    rate = steps / wall
    return rate, t_left / max(dt, 1e-300) / rate


class SimulationError(RuntimeError):
    """The state became unphysical (non-finite position, velocity or energy, or u <= 0), or
    the smoothing lengths did not converge, or a run guard (energy drift, h collapse)
    stopped the run."""


class _Fields:
    """Per-step fields of real particles followed by their ghosts (code units)."""

    def __init__(self, n_real, pos, vel, mass, h, u, parent, flip, dim, gamma, norm):
        self.n_real = n_real
        self.pos = pos
        self.vel = vel
        self.mass = mass
        self.h = h
        self.u = u
        self.parent = parent
        self.flip = flip
        self.dim = dim
        self.gamma = gamma
        self.norm = norm
        n = len(pos)
        self.rho = np.empty(n)
        self.p = np.empty(n)
        self.c = np.empty(n)
        self.grad_rho = np.zeros((n, 3))
        self.grad_p = np.zeros((n, 3))
        self.grad_v = np.zeros((n, 3, 3))

    def copy_to_ghosts(self, *names):
        """Give every ghost its parent's value of each named field (vectors mirrored)."""
        n, par, f = self.n_real, self.parent, self.flip
        for name in names:
            a = getattr(self, name)
            if a.ndim == 1:
                a[n:] = a[par]
            elif a.ndim == 2:
                a[n:] = a[par] * f
            else:
                a[n:] = a[par] * f[:, :, None] * f[:, None, :]


#: Module options with a physical dimension that checkpoints written before options took
#: Quantities hold as bare code-unit numbers (config key -> option -> kind).
_DIMENSIONAL_OPTIONS = {"gravity": {"G": (3, -1, -2), "softening": "length"},
                        "cooling": {"tau": "time", "u_floor": "specific_energy"}}


def _code_unit_options(meta, units):
    """``meta`` with the bare numbers of :data:`_DIMENSIONAL_OPTIONS` given the code units
    of ``units`` (older checkpoints of runs with units stored them bare, in code units); a
    Quantity of the code unit converts back to the same float."""
    if units.dimensionless:
        return meta
    meta = dict(meta)
    for key, options in _DIMENSIONAL_OPTIONS.items():
        cfg = meta.get(key)
        if cfg is None:
            continue
        cfg = dict(cfg)
        for name, kind in options.items():
            value = cfg.get(name)
            if isinstance(value, (int, float)) and not isinstance(value, bool) and value != 0:
                cfg[name] = value * units.unit(kind)
        meta[key] = cfg
    return meta


def _modules_from_config(meta, cooling=None, chemistry=None):
    """The hydro scheme and physics modules described by a checkpoint's metadata."""
    out = {"hydro": False if meta["hydro"] is None else hydro_from_config(meta["hydro"]),
           "gravity": None, "cooling": cooling, "chemistry": chemistry}
    if meta.get("gravity") is not None:
        from .gravity import from_config

        out["gravity"] = from_config(meta["gravity"])
    if cooling is None and meta.get("cooling") is not None:
        from .thermo import cooling_from_config

        out["cooling"] = cooling_from_config(meta["cooling"])
    if chemistry is None and meta.get("chemistry") is not None:
        from .thermo import chemistry_from_config

        out["chemistry"] = chemistry_from_config(meta["chemistry"])
    return out


class Simulation:
    """Evolve a :class:`gsph.Scene`.

    Parameters
    ----------
    scene : gsph.Scene
        Initial state, box and equation of state.
    hydro : gsph.hydro.Godunov or gsph.hydro.StandardSPH or False, optional
        Hydrodynamics scheme (default ``Godunov()``: order 2, cubic interpolation, exact
        solver, "monotone" limiter, the Gaussian kernel in 1D and 2D and Wendland C4 in
        3D). A scheme given no kernel takes the dimension's
        (:meth:`gsph.hydro.scheme.Scheme.for_dimension`): ``sim.hydro`` is then that copy.
        ``False``: no hydrodynamics (collisionless particles
        under ``gravity``; their smoothing lengths, the gravitational softening, are the
        scene's, or set once from the density at start-up where the scene has none).
    gravity : gsph.gravity.Tree or gsph.gravity.Direct, optional
        Kernel-convolved self-gravity (3D, open boundaries), with G from the scene's
        :class:`gsph.UnitSystem`. It enters as half kicks before and after the hydro step
        (kick-drift-kick), adds the step limit dt <= ``GRAVITY_ETA`` sqrt(h/|a|), ``E_pot``
        to :meth:`diagnostics` and ``phi`` (``Potential``) to snapshots. With the default
        softening (each particle's h) and ``dh_terms=True``, the forces of a hydro run
        include the dh/dx terms that conserve the energy as h changes
        (:mod:`gsph.gravity.softening`).
    cooling : gsph.thermo.Cooling, optional
        Per-particle heating/cooling, integrated over each step after the hydro update
        (operator splitting) at the step's density; limits the step only when its
        ``limit_dt`` is set.
    chemistry : gsph.thermo.Network, optional
        Per-particle species network, integrated after cooling; its abundances become
        snapshot fields ``x_<species>``.

    Attributes
    ----------
    time, step_count : float, int
        Current time (code units) and number of steps taken.
    pos, vel, mass, u, h, ids : ndarray
        Particle state (code units; ``pos`` and ``vel`` are (N, 3)).
    plan : list of str
        The ordered steps this run takes: only those of the physics it was given.
    E_radiated : float
        Energy the cooling has taken out since the start (code units; 0 without cooling):
        ``E_tot + E_radiated`` of :meth:`diagnostics` is conserved.

    Examples
    --------
    >>> import gsph
    >>> sim = gsph.Simulation(gsph.problems.sod(n=40))
    >>> sim.plan
    ['boundaries', 'neighbours', 'density', 'gradients', 'godunov_pairs', 'update']
    >>> sim.run(t_end=0.01, progress=False)
    >>> round(sim.time, 6)
    0.01
    """

    def __init__(self, scene, hydro=None, gravity=None, cooling=None, chemistry=None,
                 timesteps="global"):
        self._setup(scene, hydro, gravity, cooling, chemistry, timesteps)
        if self.hydro is not None or scene.particles.arrays.h is None:
            self._converge_h()
        if chemistry is not None:
            self.abundances = chemistry.initial(self._prepare(gradients=False).rho[:len(self.pos)],
                                                self.u)
        self._update_gravity()
        self._history = []
        self._record()

    def _setup(self, scene, hydro, gravity=None, cooling=None, chemistry=None,
               timesteps="global"):
        if not isinstance(scene, Scene):
            raise TypeError(f"scene must be a gsph.Scene, got {type(scene).__name__}")
        hydro = Godunov() if hydro is None else (None if hydro is False else hydro)
        if hydro is not None and not isinstance(hydro, SCHEMES):
            raise TypeError(f"hydro must be a gsph.hydro scheme or False, got "
                            f"{type(hydro).__name__}")
        _check_modules(gravity, cooling, chemistry)
        if hydro is None and gravity is None:
            raise ValueError("a run without hydro (hydro=False) needs gravity")
        if hydro is None and (cooling is not None or chemistry is not None):
            raise ValueError("cooling and chemistry act on gas: they need a hydro scheme")
        self.scene = scene
        # a kernel left to the default becomes the dimension's (Scheme.for_dimension)
        self.hydro = None if hydro is None else hydro.for_dimension(scene.dim)
        # gravity alone: h (the adaptive softening) from the Gaussian's rho*
        self._h_rule = self.hydro if hydro is not None else Godunov(kernel=Gaussian())
        self.gravity = gravity
        self.cooling = cooling
        self.chemistry = chemistry
        if gravity is not None:
            from .gravity import require_3d

            require_3d(scene.dim)
            if scene.box.periodic.any() or scene.box.walls.any():
                raise ValueError("self-gravity is implemented for open boundaries only (no "
                                 "periodic or mirror Green's function): use gsph.Box(lo, hi)")
        self.box = scene.box
        self.dim = scene.dim
        self.gamma = scene.gamma
        parts = scene.particles.arrays
        self.units = scene.particles.units
        self.ids = parts.ids.copy()
        self.pos = parts.pos.copy()
        self.vel = parts.vel.copy()
        self.mass = parts.mass.copy()
        self.u = parts.u.copy()
        self.abundances = None
        self.time = 0.0
        self.step_count = 0
        self.last_dt = 0.0
        self.E_radiated = 0.0
        self._outputs = dict(_NO_OUTPUTS)
        self._norm = self._h_rule.kernel.norm(self.dim)
        self._snorm = self._h_rule.kernel.smooth_norm(self.dim)
        self._reach_factor = self._h_rule.reach_factor
        self._fields = None
        self._next_density = None  # (pairs, rho, rho*) of the gravity update, for _prepare
        # the modules' options with units become code units of the particles' system
        if gravity is not None:
            gravity.bind(self.units)
        self.G = self.units.G if getattr(gravity, "G", None) is None else gravity.G
        for module in (cooling, chemistry):
            if module is not None:
                module.setup(self.units, self.gamma, self.dim)
        self.plan = self._build_plan()
        if timesteps not in ("global", "individual"):
            raise ValueError(f"timesteps must be 'global' or 'individual', got {timesteps!r}")
        self.timesteps = timesteps
        self._timeline = (IndividualSteps if timesteps == "individual" else GlobalSteps)(self)
        self.particle_updates = 0
        if "boundaries" in self.plan:  # start inside the box; step() keeps it so
            self.box.wrap(self.pos, self.vel)
            # Particles refused equal positions; wrapping can map periodic images onto one
            dup = first_duplicate(self.pos[:, :self.dim]) if self.box.periodic.any() else None
            if dup is not None:
                raise ValueError(f"particles {dup[0]} and {dup[1]} are at one point "
                                 f"{self.pos[dup[0], :self.dim].tolist()} once wrapped into "
                                 "the box (periodic images of each other): drop one of them")
        if hydro is not None or parts.h is None:
            self._check_spread()
        self.h = parts.h.copy() if parts.h is not None else self._initial_h_guess()
        self._check_memory()
        self.interrupted = False
        self._interrupt = None  # the DeferredInterrupt of a run() in progress

    # ------------------------------------------------------------ checkpoints
    def checkpoint(self, path, overwrite=False):
        """Write the full state to ``path`` (HDF5) for a bit-exact :meth:`restart`; a
        write-protected file is replaced only with ``overwrite=True``."""
        from .io.checkpoint import write_checkpoint

        write_checkpoint(self, path, overwrite=overwrite)

    @classmethod
    def restart(cls, path, cooling=None, chemistry=None):
        """Continue a run from a checkpoint written by :meth:`checkpoint`.

        The scheme, gravity, cooling and chemistry are rebuilt from their stored options;
        pass ``cooling`` or ``chemistry`` to supply a module whose hook cannot be re-imported
        by name (e.g. one defined in a notebook).

        Examples
        --------
        >>> import gsph, tempfile, os
        >>> sim = gsph.Simulation(gsph.problems.sod(n=20))
        >>> path = os.path.join(tempfile.mkdtemp(), "run.chk")
        >>> sim.checkpoint(path)
        >>> gsph.Simulation.restart(path).step_count
        0
        """
        from .io.checkpoint import read_checkpoint
        from .units import UnitSystem

        meta, state, history = read_checkpoint(path)
        sc = meta["scene"]
        units = UnitSystem.from_config(meta["units"])
        parts = Particles.from_arrays(state["pos"], state["vel"], state["mass"], state["u"],
                                      state["h"], state["ids"], sc["dim"], units=units)
        scene = Scene(parts, Box.from_config(sc["box"]), gamma=sc["gamma"], name=sc["name"],
                      reference=sc["reference"], t_end=sc["t_end"], mu=sc.get("mu"))
        modules = _modules_from_config(_code_unit_options(meta, units), cooling, chemistry)
        sim = cls.__new__(cls)
        sim._setup(scene, **modules, timesteps=meta.get("timesteps", "global"))
        sim.abundances = state.get("abundances")
        sim._update_gravity()
        sim.time = meta["time"]
        sim.step_count = meta["step_count"]
        sim.last_dt = meta["last_dt"]
        sim.E_radiated = meta.get("E_radiated", 0.0)  # older checkpoints: counted from here
        sim.particle_updates = meta.get("particle_updates", 0)
        sim.particle_updates = meta.get("particle_updates", 0)
        sim._outputs.update(meta.get("outputs", {}))
        sim._history = history
        return sim

    def write(self, path, overwrite=False):
        """Write the current snapshot as gsph-HDF5 (see :mod:`gsph.io.snapshot`); a
        write-protected file is replaced only with ``overwrite=True``."""
        from .io import write

        write(self.snapshot(), path, overwrite=overwrite)

    # ------------------------------------------------------------------ memory
    #: Peak bytes of a step per particle (real or ghost) and per neighbour pair (its two
    #: int32 indices: pair passes are streamed), an upper bound of the measured peak
    #: resident memory of periodic boxes (benchmarks/memory.py).
    BYTES_PER_PARTICLE = 1000
    BYTES_PER_PAIR = 8

    def memory_estimate(self):
        """Estimated peak memory of a step in bytes.

        Each particle has ``V_d (R eta)^d`` neighbours within its reach ``R h`` (h = eta
        (m/rho)^(1/d); V_d the volume of the unit d-ball), half of them as stored pairs;
        walls add mirror ghosts and periodic boxes narrower than twice the reach add
        periodic images (no pairs of their own) in a layer of width ``R h`` on each side.
        """
        n = len(self.pos)
        if self.hydro is None:
            return n * self.BYTES_PER_PARTICLE
        d = self.dim
        ball = math.pi ** (d / 2) / math.gamma(d / 2 + 1)
        pairs_per_particle = 0.5 * ball * (self._reach_factor * self._h_rule.eta) ** d
        reach = self._reach_factor * float(np.median(self.h))
        width = (self.box.hi - self.box.lo)[:d]
        small = self.box.periodic[:d] & (reach >= 0.5 * width)
        with_ghosts = float(np.prod(np.where(self.box.walls[:d] | small,
                                             1.0 + 2.0 * reach / width, 1.0)))
        return n * (with_ghosts * self.BYTES_PER_PARTICLE
                    + pairs_per_particle * self.BYTES_PER_PAIR)

    def _check_memory(self):
        """MemoryError with the estimate when a step would not fit in the memory available."""
        need = self.memory_estimate()
        have = available_memory()
        if have is not None and need > have:
            raise MemoryError(
                f"{len(self.pos)} particles need about {need / 2**30:.1f} GiB per step "
                f"({need / len(self.pos) / 1e3:.1f} kB per particle), but only "
                f"{have / 2**30:.1f} GiB of memory is available: use fewer particles, or a "
                "kernel with fewer neighbours (a smaller eta)")

    # ------------------------------------------------------------------ plan
    def _build_plan(self):
        plan = []
        if self.hydro is not None and (self.box.walls.any() or self.box.periodic.any()):
            plan.append("boundaries")
        if self.hydro is not None:
            plan += ["neighbours", "density"]
            if self.hydro.needs_gradients:
                plan.append("gradients")
            plan.append(f"{self.hydro.name}_pairs")
        if self.gravity is not None:
            plan.append("gravity")
        plan.append("update")
        plan += [m.name for m in (self.cooling, self.chemistry) if m is not None]
        return plan

    # ------------------------------------------------------------ smoothing length
    def _initial_h_guess(self):
        vol = self.box.volume if (self.box.periodic | self.box.walls)[:self.dim].all() else \
            float(np.prod(np.ptp(self.pos[:, :self.dim], axis=0) + 1e-300))
        rho_mean = self.mass.sum() / vol
        return self._h_rule.eta * (self.mass / rho_mean) ** (1.0 / self.dim)

    def _converge_h(self):
        """Solve for the self-consistent h at start-up (:meth:`_consistent_h`), from the
        scene's h or a guess from the mean density (Kitajima et al. 2025 iterate h at
        start-up too)."""
        self.h = self._consistent_h()

    #: The tolerance and iteration limits of :mod:`gsph.smoothing`.
    H_TOL, H_ONE_STEP, H_MARGIN, H_MAX_ITER = H_TOL, H_ONE_STEP, H_MARGIN, H_MAX_ITER

    def _consistent_h(self, rows=None, dt=None):
        """The self-consistent h of all particles, iterated for ``rows`` (default all;
        ``dt``: the time since the fields were computed, for the predictor):
        :func:`gsph.smoothing.consistent_h`."""
        return consistent_h(self, rows, dt)

    def _check_spread(self):
        """ValueError if all particles share one coordinate along an open dimension (one
        particle, or a line in 2D): SPH cannot find their neighbours there."""
        closed = (self.box.periodic | self.box.walls)[:self.dim]
        extent = np.ptp(self.pos[:, :self.dim], axis=0)
        flat = np.flatnonzero(~closed & (extent == 0))
        if flat.size:
            d = int(flat[0])
            raise ValueError(f"all {len(self.pos)} particles have the same coordinate "
                             f"{self.pos[0, d]} along open dimension {d}, so SPH cannot find "
                             "their neighbours: spread them along it, or give the box walls "
                             "or periodic boundaries there")

    # ------------------------------------------------------------------ step
    def _prepare(self, gradients=True, rows=None, stale=None):
        """Ghosts, neighbours, density, gradients and signal speeds at the current state.

        ``rows`` (a mask of the real particles) sums the density, gradients and signal
        speeds of those particles alone, over their pairs (``PairList.touching``); the
        others take theirs from ``stale`` (``rho``, ``grad_rho``, ``grad_p``, ``grad_v``,
        ``v_sig``: individual time steps' values of their last step; their pressure and
        sound speed follow from their current u). ``h_next`` is then that of ``rows``,
        and ``pairs`` only those of ``rows`` and their ghosts (a search restricted to
        them, or the one :func:`gsph.smoothing.consistent_h` left for them).
        """
        if self._fields is not None:
            return self._fields
        n = len(self.pos)
        reach = self._reach_factor * self.h
        if "boundaries" in self.plan:
            gpos, gvel, parent, flip = self.box.ghosts(self.pos, self.vel, reach.max())
        else:
            gpos, gvel = np.empty((0, 3)), np.empty((0, 3))
            parent, flip = np.empty(0, np.int64), np.empty((0, 3))
        rho, omega = None, np.empty(0)
        if self._next_density is not None:
            pairs, rho, rho_star, omega = self._next_density
            self._next_density = None
            if pairs.rows is not None and (rows is None
                                           or not np.array_equal(pairs.rows[:n], rows)):
                rho = None  # the pairs and sums of other particles
        if rho is None:
            pairs = self._find_pairs(np.concatenate([self.pos, gpos]),
                                     np.concatenate([reach, reach[parent]]), n, rows,
                                     parent)
        if len(pairs.image_of):  # periodic images of real particles and ghosts
            src = pairs.image_of
            gpos = pairs.pos[n:]
            gvel = np.concatenate([gvel, np.concatenate([self.vel, gvel])[src]])
            flip = np.concatenate([flip, np.concatenate([np.ones((n, 3)), flip])[src]])
            parent = np.concatenate([parent, np.concatenate([np.arange(n), parent])[src]])
        f = _Fields(n, np.concatenate([self.pos, gpos]), np.concatenate([self.vel, gvel]),
                    np.concatenate([self.mass, self.mass[parent]]),
                    np.concatenate([self.h, self.h[parent]]),
                    np.concatenate([self.u, self.u[parent]]),
                    parent, flip, self.dim, self.gamma, self._norm)
        rule = self._h_rule
        q_max = rule.kernel.q_max
        sub = pairs if rows is None else pairs.touching(rows)
        grad_h = rule.grad_h  # the grad-h force needs Omega
        if rho is None:
            omega = np.empty(n if grad_h else 0)
            rho, rho_star = self._density_sums(sub, f.mass, f.h, n, omega)
        elif grad_h and len(omega) != n:
            omega = np.empty(n)
            self._density_sums(sub, f.mass, f.h, n, omega)
        f.omega = omega if grad_h else None
        if rows is not None:
            rho = np.where(rows, rho, stale.rho)
        f.rho[:n] = rho
        f.p[:n] = (self.gamma - 1.0) * rho * self.u
        f.c[:n] = np.sqrt(self.gamma * f.p[:n] / rho)
        f.copy_to_ghosts("rho", "p", "c")
        f.h_next = smoothing_length(self.mass, rho_star, self.dim, rule.eta)
        if not gradients:
            return f
        f.v_sig = np.empty(n)
        gradients_and_signal_speed(sub.n_pairs, sub.i, sub.j, sub.pos, sub.wrap, sub.half,
                                   sub.owner, n, f.mass, f.h, f.rho, f.p, f.c, f.vel,
                                   self.dim, self._norm, q_max, rule.kernel.code,
                                   rule.needs_gradients,
                                   f.grad_rho, f.grad_p, f.grad_v, f.v_sig)
        if rows is not None:
            old = ~rows
            for name in ("grad_rho", "grad_p", "grad_v", "v_sig"):
                getattr(f, name)[:n][old] = getattr(stale, name)[old]
        if rule.needs_gradients:
            f.copy_to_ghosts("grad_rho", "grad_p", "grad_v")
        f.pairs = pairs
        self._fields = f
        return f

    def _find_pairs(self, pos, reach, n_real, rows=None, parent=None):
        """The neighbour pairs of ``pos`` (real particles, then ghosts) within ``reach``;
        with ``rows`` (a mask of the real particles) only those of ``rows`` and of their
        ghosts (``parent``: the real particle of each ghost), but all in a periodic box
        that needs images (narrower than twice the reach): the searches of later woken
        particles would number their images otherwise."""
        d = self.dim
        if rows is not None and len(reach) and np.any(
                self.box.periodic[:d] & (reach.max() >= 0.5 * self.box.length[:d])):
            rows = None
        if rows is not None:
            rows = np.concatenate([rows, rows[parent]])
        return find_pairs(pos, reach, self.dim, lo=self.box.lo, hi=self.box.hi,
                          periodic=self.box.periodic, n_real=n_real, rows=rows)

    def _density_sums(self, pairs, mass, h, n_real, omega):
        """rho and rho* of the real particles over ``pairs`` (and Omega into ``omega``)."""
        rule = self._h_rule
        return density_sums(pairs.n_pairs, pairs.i, pairs.j, pairs.pos, pairs.wrap, pairs.half,
                            pairs.owner, n_real, mass, h, rule.c_smooth, self.dim,
                            self._norm, self._snorm, rule.kernel.q_max, rule.kernel.code,
                            omega)

    #: Gravity step limit dt <= GRAVITY_ETA sqrt(h_i / |a_i|) (h: the Gaussian width).
    GRAVITY_ETA = 0.25

    def timestep_constraints(self):
        """The step limit of each active module at the current state (code units).

        ``"hydro"``: dt = cfl min_i (m_i/rho_i)^(1/d) / v_sig,i, the step of I02 §4 with the
        pairwise signal speed in place of the sound speed; ``"gravity"``: GRAVITY_ETA
        min_i sqrt(h_i/|a_i|); ``"cooling"``: the cooling model's own limit, only when its
        ``limit_dt`` is set.

        Examples
        --------
        >>> import gsph
        >>> sorted(gsph.Simulation(gsph.problems.sod(n=20)).timestep_constraints())
        ['hydro']
        """
        return {name: float(np.min(limit)) for name, limit in self._step_limits().items()}

    def _step_limits(self):
        """The step limits of :meth:`timestep_constraints` of every particle (arrays; the
        cooling's, one for all, a float)."""
        out = {}
        if self.hydro is not None:
            f = self._prepare()
            n = f.n_real
            dx = (self.mass / f.rho[:n]) ** (1.0 / self.dim)
            out["hydro"] = self.hydro.cfl * (dx / f.v_sig)
        if self.gravity is not None:
            a = np.sqrt(np.einsum("ij,ij->i", self._g_acc, self._g_acc))
            soft = self.h if self.gravity.softening is None else self.gravity.softening
            with np.errstate(divide="ignore"):
                out["gravity"] = self.GRAVITY_ETA * np.sqrt(soft / a)
        if self.cooling is not None and getattr(self.cooling, "limit_dt", False):
            out["cooling"] = float(self.cooling.timestep(self._prepare().rho[:len(self.pos)],
                                                         self.u, self._species(), self.time))
        return out

    def timestep(self):
        """The largest stable step: the smallest of :meth:`timestep_constraints`."""
        return min(self.timestep_constraints().values())

    def _species(self):
        """Abundances (N, n_species), or an (N, 0) array without chemistry."""
        return self.abundances if self.abundances is not None else np.empty((len(self.u), 0))

    def _update_gravity(self):
        """Self-gravity accelerations and potentials at the current positions and h.

        With ``dh_terms`` (softening h, which evolves in a hydro run) the accelerations
        include the terms through dh/dx that conserve the energy
        (:mod:`gsph.gravity.softening`), over the neighbour pairs, rho* and Omega that
        :meth:`_consistent_h` left (found here with the "lagged" rule, or at a restart):
        those of the next step's hydro (same positions and h, and no ghosts, since gravity
        needs open boundaries), which :meth:`_prepare` reuses.
        """
        if self.gravity is None:
            return
        soft = self.gravity.softening
        adaptive = self.gravity.dh_terms and self.hydro is not None and self.G > 0
        out = self.gravity.compute(self.pos, self.mass, self.h if soft is None else soft,
                                   G=self.G, dphi_dh=adaptive)
        self._g_acc, self._g_phi = out[0], out[1]
        if adaptive:
            rule = self._h_rule
            n = len(self.pos)
            if self._next_density is None or not len(self._next_density[3]):
                pairs = self._find_pairs(self.pos, self._reach_factor * self.h, n)
                omega = np.empty(n)
                rho, rho_star = self._density_sums(pairs, self.mass, self.h, n, omega)
                self._next_density = (pairs, rho, rho_star, omega)
            pairs, _, rho_star, omega = self._next_density
            self._g_acc += softening_accelerations(pairs, self.mass, self.h, rho_star, omega,
                                                   out[2], rule.c_smooth, self.dim,
                                                   self._snorm, rule.kernel.q_max,
                                                   rule.kernel.code)

    def step(self, dt=None):
        """Advance one step of at most ``dt`` (the smallest step limit when None), or with
        individual time steps one block (:mod:`gsph.timeline`, where the step is written:
        kick-drift-kick gravity around the time-centred hydro update of I02 §3.5, then
        cooling and chemistry over the step, whose energy taken out adds to
        ``E_radiated``).

        A step that would leave a particle with u <= 0 is retried shorter; each try is a
        complete conservative step. The state is checked after the hydro update, after
        each source term and by the run guards; if it is bad (:class:`SimulationError`)
        or anything inside the step raises or is interrupted, the state is restored to the
        one the step started from before the exception propagates.
        """
        if dt is not None:
            dt = self._code_time(dt, "dt")
            if not (math.isfinite(dt) and dt > 0):
                raise ValueError(f"dt must be a positive finite time step, got {dt!r}")
        self._timeline.step(dt)

    def _saved_state(self):
        """What :meth:`_restore_state` needs to undo a failed step."""
        return (self.pos.copy(), self.vel.copy(), self.u.copy(), self.h,
                None if self.abundances is None else self.abundances.copy(),
                getattr(self, "_g_acc", None), getattr(self, "_g_phi", None),
                self.particle_updates)

    def _restore_state(self, saved):
        """Return to the state of :meth:`_saved_state`."""
        (self.pos, self.vel, self.u, self.h, self.abundances, self._g_acc,
         self._g_phi, self.particle_updates) = saved
        self._fields = None
        self._next_density = None

    def _finish_step(self, dt, radiated):
        """Count a step of ``dt`` that took place and record the conserved quantities."""
        self._fields = None
        self.time += dt
        self.step_count += 1
        self.last_dt = dt
        self.E_radiated += radiated
        self._record()

    #: What to change when a module leaves a bad state.
    _HINTS = {"the hydro update": "try a smaller cfl",
              "cooling": "give the cooling a u_floor or T_floor, or limit_dt=True",
              "chemistry": "check the network's rates"}

    def _check_state(self, step, time, after):
        """Raise SimulationError naming the first particle left non-finite or with u <= 0
        (or, after chemistry, with non-finite abundances) by the module ``after``."""
        kinds = {"pos": "length", "vel": "velocity", "u": "specific_energy",
                 "abundances": "dimensionless"}
        names = ("pos", "vel", "u") + (("abundances",) if after == "chemistry" else ())
        when = f"after {after} at step {step}, t = {self._time_text(time)}"
        for name in names:
            a = getattr(self, name)
            bad = ~np.isfinite(a.reshape(len(a), -1)).all(axis=1)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                value = a[i, :self.dim] if name in ("pos", "vel") else a[i]
                unit = self.units.unit_string(kinds[name], self.dim)
                raise SimulationError(f"{name} of particle {i} (id {self.ids[i]}) became "
                                      f"{f'{value} {unit}'.strip()} {when}")
        if np.any(self.u <= 0):
            i = int(np.flatnonzero(self.u <= 0)[0])
            unit = self.units.unit_string("specific_energy", self.dim)
            raise SimulationError(f"internal energy of particle {i} (id {self.ids[i]}) became "
                                  f"{f'{self.u[i]:.3e} {unit}'.strip()} {when}; "
                                  f"{self._HINTS[after]}")

    #: Default ``energy_tol`` of :meth:`run`: the largest drift of E_tot + E_radiated from
    #: its initial value, relative to E_kin + E_th + abs(E_pot) at the start.
    ENERGY_TOL = 0.1
    #: The default h-collapse floor of :meth:`run` is the median h over
    #: COLLAPSE_CONTRAST^(1/d): a particle below it is about this many times denser than
    #: the median particle (equal masses).
    COLLAPSE_CONTRAST = 1e9
    #: ``(energy_tol, h_min)`` of the :meth:`run` in progress; None: the defaults.
    _guards = None

    def _check_guards(self, radiated=0.0):
        """The run guards after a step (:func:`gsph.guards.check_guards`)."""
        check_guards(self, radiated)

    def _time_text(self, t, spec=".6g"):
        """A code-unit time as text in the run's units: '0.42 Myr' ('0.42' unit-free)."""
        if self.units.dimensionless:
            return format(t, spec)
        q = self.units.time_quantity(t)
        return f"{format(q.value, spec)} {q.unit}"

    #: Seconds of wall-clock time between two progress lines of :meth:`run`.
    PROGRESS_EVERY = 2.0

    def _progress_line(self, t_end, steps, wall):
        """The progress line of :meth:`run`, times in the run's units, with the pace of
        ``steps`` steps that took ``wall`` seconds (:func:`time_left`)."""
        rate, left = time_left(steps, wall, t_end - self.time, self.last_dt)
        pace = "" if rate is None else f"  {rate:.1f} steps/s  ~{left:.0f} s left"
        return (f"gsph: step {self.step_count}  t = {self._time_text(self.time, '.5g')} / "
                f"{self._time_text(t_end, '.5g')}  dt = {self._time_text(self.last_dt, '.3e')}"
                f"{pace}")

    @property
    def time_quantity(self):
        """The current time as an astropy Quantity in the run's time unit
        (:attr:`gsph.UnitSystem.time_unit`, e.g. Myr); ``time`` is the same in code units."""
        return self.units.time_quantity(self.time)

    def run(self, t_end, progress=None, max_steps=None, snapshot_every=None,
            snapshot_steps=None, snapshot_path="snapshot_{index:04d}.h5", checkpoint_path=None,
            checkpoint_steps=None, checkpoint_wall=None, energy_tol=ENERGY_TOL, h_min=None):
        """Advance to time ``t_end``, writing snapshots and checkpoints on the way.

        Parameters
        ----------
        t_end : float or Quantity
            End time (a bare number is in code units); the last step is shortened to
            land on it exactly.
        progress : bool or None
            Print a progress line to stderr every ``PROGRESS_EVERY`` seconds, with times
            in the run's units ("t = 0.42 Myr / 1 Myr") and the time left at the pace of
            the steps after the first (which compiles the kernels; :func:`time_left`);
            None shows it only once the run has taken more than 5 s.
        max_steps : int, optional
            Stop after this many steps even if ``t_end`` is not reached.
        snapshot_every : float or Quantity, optional
            Write a gsph-HDF5 snapshot at the times t0 + k ``snapshot_every`` (k = 0, 1,
            ...), landing on each exactly (Outputs, below).
        snapshot_steps : int, optional
            Write a snapshot every this many steps.
        snapshot_path : str
            File name pattern of the snapshots; ``{index}`` counts the snapshots of this
            simulation from 0 (across run() calls and restarts), ``{step}`` is the step
            number.
        checkpoint_path : str, optional
            Where to write checkpoints (each replaces the previous one atomically).
        checkpoint_steps, checkpoint_wall : int, float, optional
            Checkpoint every this many steps, or every this many wall-clock seconds.
        energy_tol : float or None
            Energy guard: stop once E_tot + E_radiated (:meth:`diagnostics`) has drifted
            from its initial value by more than this fraction of E_kin + E_th + abs(E_pot) at
            the start (default ``ENERGY_TOL``, 0.1; None: no guard).
        h_min : float or Quantity, optional
            h-collapse guard: stop once a smoothing length falls below this length (0: no
            guard). Default: the median h over ``COLLAPSE_CONTRAST ** (1/d)``, a particle about
            1e9 times denser than the median one (1e-3 of the median h in 3D), which a
            resolved flow does not reach but a clump of particles far inside their kernels
            does.

        Notes
        -----
        On Ctrl-C the run finishes the current step (a second Ctrl-C abandons it and
        restores the state it started from), writes a checkpoint (to ``checkpoint_path``,
        or ``<scene>-interrupted.chk``) and returns with ``interrupted = True``. A failing
        step (a bad state after any module, or any exception raised inside it) restores the
        last good state, writes a checkpoint of it (``checkpoint_path`` or
        ``<scene>-failed.chk``) and raises :class:`SimulationError` chained to the cause;
        so does a step limit below ``MIN_DT_FRACTION`` of the run's length (a stalled run,
        which would need more than 1e9 steps), and so do the guards: like the tolerances in
        the parameter file of Gadget or Phantom they are options of the run, given again
        to the run() of a restart (they are not in the checkpoint; the initial energy is,
        in the history); :meth:`step` called alone checks their defaults.

        Outputs: ``snapshot_every`` starts a schedule t_k = t0 + k every, t0 the current
        time, and writes the t0 snapshot at once (unless a snapshot of this time was just
        written). A step that would cross t_k is shortened to end on it, the time set to
        t_k bitwise; a step that would end less than ``SLIVER`` of the step limit short of
        t_k (or t_end) is replaced by two halves of the time left, so no sliver step
        follows; no step is longer than the limit. An output time within ``OUTPUT_TOL``
        every of t_end is written at t_end. A later run() with the same ``snapshot_every``,
        on this simulation or one restarted from its checkpoint, continues the schedule
        and the ``{index}`` count (no output time is written twice); another value starts
        a new schedule at the current time (checkpoints written before schedules were
        stored restart with none: new schedule, index 0). Snapshots carry
        ``output_index`` and, those of the schedule, ``output_time`` (t0 + k every) and
        ``snapshot_every`` in their attrs; :func:`gsph.io.open_series` opens them as one
        Dataset along ``time``.
        """
        t_end = self._code_time(t_end, "t_end")
        if not math.isfinite(t_end) or t_end < self.time:
            raise ValueError(f"t_end must be a finite time >= the current time {self.time}, "
                             f"got {t_end!r}")
        every = None if snapshot_every is None else self._code_time(snapshot_every,
                                                                     "snapshot_every")
        if every is not None and not every > 0:
            raise ValueError(f"snapshot_every must be positive, got {snapshot_every!r}")
        for name, val in (("snapshot_steps", snapshot_steps), ("checkpoint_steps",
                                                                checkpoint_steps)):
            if val is not None and not (_is_int(val) and val >= 1):
                raise ValueError(f"{name} must be a positive integer, got {val!r}")
        if max_steps is not None and not (_is_int(max_steps) and max_steps >= 1):
            raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")
        if checkpoint_wall is not None and not (_is_real(checkpoint_wall)
                                                and math.isfinite(checkpoint_wall)
                                                and checkpoint_wall > 0):
            raise ValueError(f"checkpoint_wall must be a positive number of seconds, got "
                             f"{checkpoint_wall!r}")
        if (checkpoint_steps or checkpoint_wall) and checkpoint_path is None:
            raise ValueError("checkpoint_steps/checkpoint_wall need a checkpoint_path")
        if energy_tol is not None and not (_is_real(energy_tol) and math.isfinite(energy_tol)
                                           and energy_tol > 0):
            raise ValueError(f"energy_tol must be a positive number or None, got "
                             f"{energy_tol!r}")
        if h_min is not None:
            h_min = float(self.units.to_code(h_min, "length", name="h_min")) \
                if hasattr(h_min, "unit") or hasattr(h_min, "units") else h_min
            if not (_is_real(h_min) and math.isfinite(h_min) and h_min >= 0):
                raise ValueError(f"h_min must be a length >= 0 or None, got {h_min!r}")
        if every is not None or snapshot_steps is not None:
            _check_snapshot_pattern(snapshot_path)
        if checkpoint_path is not None:  # where the last good state goes, before any step
            from .io._atomic import check_writable

            try:
                check_writable(checkpoint_path)
            except PermissionError:
                raise PermissionError(f"checkpoint_path {os.fspath(checkpoint_path)!r} is "
                                      "write-protected: give run() a writable path (or make "
                                      "the file writable)") from None
        run_length = t_end - self.time
        start = _time.perf_counter()
        last_print = last_chk = start
        steps = 0
        if every is not None:
            self._start_schedule(every)
        self.interrupted = False
        self._interrupt = DeferredInterrupt()
        self._guards = (energy_tol, h_min)
        with self._interrupt as guard:
            try:
                if every is not None and self._output_time(t_end) == self.time:
                    self._write_output(snapshot_path, scheduled=True)
                while (self.time < t_end * (1 - 1e-14) and not guard.requested
                       and (max_steps is None or steps < max_steps)):
                    limit = self._timeline.step_limit()
                    if limit < self.MIN_DT_FRACTION * run_length:
                        self._raise_stalled(limit, run_length)
                    target = t_end if every is None else min(self._output_time(t_end), t_end)
                    dt, lands = self._dt_towards(target, limit)
                    self.step(dt)
                    if lands and self.last_dt == dt:  # not halved to keep u > 0
                        self._land_on(target)
                    steps += 1
                    now = _time.perf_counter()
                    scheduled = every is not None and self._output_time(t_end) == self.time
                    if scheduled or (snapshot_steps and self.step_count % snapshot_steps == 0):
                        self._write_output(snapshot_path, scheduled)
                    if checkpoint_path and ((checkpoint_steps and steps % checkpoint_steps == 0)
                                            or (checkpoint_wall
                                                and now - last_chk > checkpoint_wall)):
                        self.checkpoint(checkpoint_path)
                        last_chk = now
                    if steps == 1:
                        first_step_end = now  # the first step compiles: left out of the pace
                    show = progress if progress is not None else (now - start > 5.0)
                    if show and (now - last_print > self.PROGRESS_EVERY):
                        last_print = now
                        print(self._progress_line(t_end, steps - 1, now - first_step_end),
                              file=sys.stderr, flush=True)
                if guard.requested:
                    raise KeyboardInterrupt
            except (KeyboardInterrupt, Exception) as err:
                self._stop(err, checkpoint_path)
            finally:
                self._interrupt = None
                self._guards = None
                self.wall_time = _time.perf_counter() - start
                self.steps_taken = steps

    #: A step that would end less than this fraction of the step limit short of an output
    #: time (or t_end) is replaced by two halves of the time left (no sliver step).
    SLIVER = 0.1
    #: An output time within this fraction of ``snapshot_every`` of t_end (or of the
    #: current time, at the start of a run) is taken as that time.
    OUTPUT_TOL = 1e-9

    def _start_schedule(self, every):
        """Continue the output schedule of ``every`` (from an earlier run() or the
        checkpoint restarted from), or start one at the current time; skip the output
        times already past, and the current one if a snapshot of it was written."""
        out = self._outputs
        if out["every"] != every:
            out.update(t0=self.time, every=every, next=0)
        tol = self.OUTPUT_TOL * every
        while True:
            t = out["t0"] + out["next"] * every
            if t > self.time + tol or (t >= self.time - tol
                                       and out["last_time"] != self.time):
                return
            out["next"] += 1

    def _output_time(self, t_end):
        """The next output time t0 + k every of the schedule; one within ``OUTPUT_TOL``
        every of the current time or of ``t_end`` is that time."""
        out = self._outputs
        t = out["t0"] + out["next"] * out["every"]
        tol = self.OUTPUT_TOL * out["every"]
        for near in (self.time, t_end):
            if abs(t - near) <= tol:
                return near
        return t

    def _dt_towards(self, target, limit):
        """The next step towards time ``target`` within the step limit, and whether it
        ends there: the time left if it fits, half of it if a full step would leave less
        than ``SLIVER`` of one, else the limit."""
        left = target - self.time
        if left <= limit:
            return left, True
        if left < (1.0 + self.SLIVER) * limit:
            return 0.5 * left, False
        return limit, False

    def _land_on(self, target):
        """Set the time of the step just taken, shortened to end at ``target``, to
        ``target`` exactly (time + dt can differ from it in the last bit)."""
        self.time = target
        self._history[-1] = (target,) + self._history[-1][1:]

    def _write_output(self, pattern, scheduled):
        """Write run()'s next snapshot, numbered by the outputs' index, with its output
        attrs; advance the schedule when it is one of its output times."""
        from .io import write

        out = self._outputs
        ds = self.snapshot()
        ds.attrs["output_index"] = out["index"]
        if scheduled:
            ds.attrs.update(output_time=out["t0"] + out["next"] * out["every"],
                            snapshot_every=out["every"])
        write(ds, pattern.format(index=out["index"], step=self.step_count))
        out.update(index=out["index"] + 1, last_time=self.time,
                   next=out["next"] + scheduled)

    def _stop(self, err, checkpoint_path):
        """End :meth:`run` on an exception: checkpoint the last good state, then return
        as interrupted (Ctrl-C) or raise SimulationError (any other failure)."""
        if caused_by_interrupt(err):
            path = checkpoint_path or f"{self.scene.name}-interrupted.chk"
            self.checkpoint(path)
            self.interrupted = True
            print(f"gsph: interrupted at step {self.step_count}, t = {self.time:.6g}; "
                  f"checkpoint written to {path}", file=sys.stderr, flush=True)
            return
        path = checkpoint_path or f"{self.scene.name}-failed.chk"
        self.checkpoint(path)
        what = str(err) if isinstance(err, SimulationError) else \
            f"{type(err).__name__} after step {self.step_count}: {err}"
        raise SimulationError(f"{what}. The last good state (step {self.step_count}, "
                              f"t = {self.time:.6g}) is in {path}") from err

    #: A step limit below this fraction of the requested run length stops :meth:`run`.
    MIN_DT_FRACTION = 1e-9

    def _raise_stalled(self, limit, run_length):
        """Raise SimulationError for a step limit that has collapsed, naming its module."""
        limits = self.timestep_constraints()
        which = min(limits, key=limits.get)
        raise SimulationError(f"the time step collapsed to {limit:.3e} (limited by {which!r}), "
                              f"below {self.MIN_DT_FRACTION:g} of the run length "
                              f"{run_length:.3e}: the run has stalled")

    def _code_time(self, value, name):
        if hasattr(value, "unit") or hasattr(value, "units"):
            return float(self.units.to_code(value, "time", name=name))
        return float(value)

    # --------------------------------------------------------------- outputs
    def _record(self):
        m = self.mass
        mom = (m[:, None] * self.vel).sum(axis=0)
        ekin = 0.5 * float(np.sum(m * np.einsum("ij,ij->i", self.vel, self.vel)))
        eth = float(np.sum(m * self.u))
        epot = 0.5 * float(np.sum(m * self._g_phi)) if self.gravity is not None else 0.0
        self._history.append((self.time, self.step_count, self.last_dt, float(m.sum()),
                              mom, ekin, eth, ekin + eth + epot, epot, self.E_radiated))

    def diagnostics(self):
        """Conserved quantities over time as an ``xarray.Dataset`` on dimension ``time``.

        ``mass`` = sum m_i, ``momentum`` = sum m_i v_i, ``E_kin`` = sum m_i |v_i|^2 / 2,
        ``E_th`` = sum m_i u_i, with gravity ``E_pot`` = sum m_i phi_i / 2, and ``E_tot``
        their sum, in the scene's units (``units`` attributes); ``dt`` is the step that
        ended at each time. Cooling runs add ``E_radiated``, the energy the cooling has
        taken out since the start (negative for net heating): ``E_tot + E_radiated`` is
        conserved.
        """
        import xarray as xr

        h = self._history
        t = np.array([r[0] for r in h])
        ds = xr.Dataset(
            {"step": ("time", np.array([r[1] for r in h])),
             "dt": ("time", np.array([r[2] for r in h])),
             "mass": ("time", np.array([r[3] for r in h])),
             "momentum": (("time", "xyz"), np.array([r[4] for r in h])),
             "E_kin": ("time", np.array([r[5] for r in h])),
             "E_th": ("time", np.array([r[6] for r in h])),
             "E_tot": ("time", np.array([r[7] for r in h]))},
            coords={"time": t, "xyz": ["x", "y", "z"]})
        if self.gravity is not None:
            ds["E_pot"] = ("time", np.array([r[8] for r in h]))
        if self.cooling is not None:
            ds["E_radiated"] = ("time", np.array([r[9] for r in h]))
        kinds = {"step": ("dimensionless", "step number"),
                 "dt": ("time", "time step that ended here"),
                 "mass": ("mass", "total mass"), "momentum": ("momentum", "total momentum"),
                 "E_kin": ("energy", "kinetic energy"), "E_th": ("energy", "thermal energy"),
                 "E_tot": ("energy", "total energy"),
                 "E_pot": ("energy", "gravitational potential energy 1/2 sum_i m_i phi_i"),
                 "E_radiated": ("energy", "energy radiated by cooling since the start, "
                                          "sum over steps of sum_i m_i (u_i before - after)")}
        for k, (kind, long_name) in kinds.items():
            if k not in ds:
                continue
            ds[k].attrs.update(long_name=long_name,
                               units=self.units.unit_string(kind, self.dim))
        ds["time"].attrs.update(long_name="time", units=self.units.unit_string("time"))
        ds.attrs["unit_system"] = json.dumps(self.units.config())
        return ds

    def snapshot(self):
        """The current particle state as an ``xarray.Dataset`` with dims ("particle", "xyz").

        When the scene knows the mean molecular weight (``attrs["mu"]``), it also holds
        ``temperature``, T = (gamma - 1) mu m_H u / k_B, in K.
        """
        import xarray as xr

        from . import __version__

        f = self._prepare()
        n = f.n_real
        ds = xr.Dataset(
            {"x": (("particle", "xyz"), self.pos.copy()),
             "v": (("particle", "xyz"), self.vel.copy()),
             "m": ("particle", self.mass.copy()),
             "u": ("particle", self.u.copy()),
             "rho": ("particle", f.rho[:n].copy()),
             "p": ("particle", f.p[:n].copy()),
             "h": ("particle", self.h.copy())},
            coords={"particle_id": ("particle", self.ids.copy()), "xyz": ["x", "y", "z"]},
            attrs={"time": self.time, "step": self.step_count, "dim": self.dim,
                   "box_lo": self.box.lo[:self.dim].tolist(),
                   "box_hi": self.box.hi[:self.dim].tolist(),
                   "box_size": float(np.max(self.box.length[:self.dim])),
                   "box_kinds": self.box.kinds(),
                   "gamma": self.gamma, "scene": self.scene.name,
                   "kernel": repr(self._h_rule.kernel), "scheme": repr(self.hydro),
                   "physics": json.dumps(self.plan),
                   "gsph_version": __version__,
                   "unit_system": json.dumps(self.units.config()),
                   "time_units": self.units.unit_string("time", self.dim)})
        if self.cooling is not None:
            ds.attrs.update(E_radiated=self.E_radiated,
                            E_radiated_units=self.units.unit_string("energy", self.dim))
        fields = dict(SNAPSHOT_FIELDS)
        if self.gravity is not None:
            ds["phi"] = ("particle", self._g_phi.copy())
            fields["phi"] = POTENTIAL_FIELD
        for k, species in enumerate(getattr(self.chemistry, "species", ())):
            ds[f"x_{species}"] = ("particle", self.abundances[:, k].copy())
            fields[f"x_{species}"] = ("dimensionless", f"{species} abundance",
                                      f"abundance of {species} ({self.chemistry!r})")
        for name, (kind, long_name, description) in fields.items():
            ds[name].attrs.update(units=self.units.unit_string(kind, self.dim),
                                  long_name=long_name, description=description)
        if self.scene.mu is not None:
            from .thermo.cooling import K_B, M_H

            ul, _, ut = self.units.cgs_factors()
            mu = ds.attrs["mu"] = self.scene.mu
            temp = (self.gamma - 1.0) * mu * M_H * self.u * (float(ul) / float(ut)) ** 2 / K_B
            ds["temperature"] = ("particle", temp, {
                "units": "K", "long_name": "temperature",
                "description": "ideal-gas temperature (gamma - 1) mu m_H u / k_B"})
        return ds
