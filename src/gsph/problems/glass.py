"""Glass initial conditions: particles without lattice imprints.

A glass (White 1996, in *Cosmology and Large Scale Structure*, Les Houches LX, 349) is a
disordered arrangement of equal-mass particles whose density is as uniform as a lattice's
but which has no preferred directions. :func:`glass` makes one with the code itself, as
SPH codes relax their initial conditions (Diehl et al. 2015, PASA 32, e048): random
positions in a periodic box evolve under the pressure forces of isothermal gas (u reset
after every step) with their velocities damped after every step, until the pressure, and
with it the density, is uniform. :func:`glass_sphere` cuts a ball from such a box and
:func:`stretch` maps it radially onto a density profile (the "stretched glass" that SPH
codes commonly start Evrard's collapse from).

Spheres are cut from a relaxed periodic box rather than relaxed inside a boundary: gsph
has planar walls only, and an open surface would let the gas expand while it relaxes.
A periodic glass is uniform everywhere, so any ball cut from it (with periodic wrap) is
uniform up to its surface, which is free in the problems that use it anyway.
"""
import functools
import json
import math

import numpy as np

from ..boundaries import Box
from ..particles import Particles
from ..scene import Scene

__all__ = ["glass", "glass_quality", "glass_sphere", "cut_sphere", "stretch", "default_steps",
           "structure_factor"]

#: Adiabatic index of the relaxation gas; its u is reset to give sound speed 1.
_GAMMA = 5.0 / 3.0

#: The fewest particles of a glass in 1D, 2D and 3D: with fewer, the reach of the kernel
#: (4.2 h, h ~ N^(-1/d)) of the sparsest particles of a random start can exceed half the
#: periodic box (no start failed in 100 seeds at 256 in 2D, 30 at 1728 in 3D).
MIN_N = {1: 16, 2: 256, 3: 1728}


def _check_count(n, dim, least):
    """``n`` as an int; TypeError or ValueError unless dim is 1-3 and n >= least[dim]."""
    if not (isinstance(n, (int, np.integer)) and not isinstance(n, bool)):
        raise TypeError(f"n must be an integer number of particles, got {n!r}")
    if dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")
    least = least[dim]
    if n < least:
        raise ValueError(f"n must be at least {least} particles in {dim}D, got {n}")
    return int(n)


def _unit_box_scene(pos):
    """Equal-mass particles of total mass 1 and sound speed 1 in the periodic unit box."""
    dim = pos.shape[1]
    n = len(pos)
    u0 = 1.0 / (_GAMMA * (_GAMMA - 1.0))
    parts = Particles(pos=pos, mass=1.0 / n, u=u0)
    return Scene(parts, Box([0.0] * dim, [1.0] * dim, periodic=True), gamma=_GAMMA,
                 name="glass")


def default_steps(n, dim):
    """Relaxation steps :func:`glass` takes by default: 60 + 3 N^(1/d).

    The damped sound waves of the largest scale need a few box crossings, N^(1/d)/cfl
    steps each. At cfl 0.6 and damping 0.9 this brings std(rho)/mean(rho) to 0.25 % in
    2D (N = 1024, 156 steps; 0.2 % after 300) and 0.47 % in 3D (N = 1728, 96 steps;
    0.38 % after 140); longer relaxation mostly grows crystalline order (see
    :func:`glass`).

    Examples
    --------
    >>> default_steps(4096, 3)
    108
    """
    return 60 + int(round(3.0 * n ** (1.0 / dim)))


def _relax(n, dim, seed, steps, damping, hydro):
    from ..hydro import StandardSPH
    from ..simulation import Simulation

    rng = np.random.default_rng(seed)
    if dim == 1:  # one random point in each of n equal cells
        pos = ((np.arange(n) + rng.uniform(0.0, 1.0, n)) / n)[:, None]
    else:
        pos = rng.uniform(0.0, 1.0, (n, dim))
    scene = _unit_box_scene(pos)
    sim = Simulation(scene, hydro=StandardSPH(cfl=0.6) if hydro is None else hydro)
    u0 = scene.particles.arrays.u
    for _ in range(steps):
        sim.step()
        sim.vel *= damping
        sim.u[:] = u0
    out = sim.pos[:, :dim].copy()
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=16)
def _relax_cached(n, dim, seed, steps, damping, hydro_config):
    from ..hydro import from_config

    hydro = None if hydro_config is None else from_config(json.loads(hydro_config))
    return _relax(n, dim, seed, steps, damping, hydro)


def glass(n=4096, dim=3, seed=0, steps=None, damping=0.9, hydro=None, cache=True):
    """Positions of ``n`` particles in the periodic unit box [0, 1)^dim relaxed into a glass.

    Random positions (``numpy.random.default_rng(seed)``; in 1D one in each of ``n``
    equal cells, since fully random points there leave gaps that the smoothing-length
    iteration cannot bridge) evolve as isothermal gas of sound speed 1 (u reset after
    every step) under ``hydro`` (default ``gsph.hydro.StandardSPH(cfl=0.6)``, which
    settles faster than the Godunov scheme), their velocities multiplied by ``damping``
    after every step, for ``steps`` steps (default :func:`default_steps`). The result is
    deterministic for a seed.

    :func:`glass_quality` measures the result. The density scatter std(rho)/mean(rho)
    falls from 0.38 (2D) and 0.23 (3D) for the random start to 0.25 % and 0.47 %
    (N = 1024 in 2D, 1728 in 3D); density fluctuations on scales above the spacing are
    suppressed (mean structure factor 1e-4 instead of 1). Equal-mass SPH particles order
    locally as they settle (hexagonal grains in 2D): the structure factor has a peak of
    about 20-35 near the spacing's wave number, where random points have up to 8 and a
    cubic lattice has Bragg peaks of N; the grains have no common axes.

    Parameters
    ----------
    n : int
        Number of particles: any number from ``MIN_N[dim]`` (16, 256, 1728) on (a glass
        has no lattice to fill).
    dim : {1, 2, 3}
    seed : int
        Seed of the random start.
    steps : int, optional
        Relaxation steps.
    damping : float
        Factor in (0, 1) applied to the velocities after every step.
    hydro : gsph.hydro.StandardSPH or gsph.hydro.Godunov, optional
        The scheme that relaxes the particles.
    cache : bool
        Keep the last 16 glasses in memory, keyed by all the arguments, and return copies
        of them (``cache=False`` relaxes anew).

    Returns
    -------
    ndarray, shape (n, dim)
        Positions in [0, 1)^dim (scale them to your box; the mean density of ``n``
        particles of mass ``M / n`` is M / L^dim).

    Examples
    --------
    >>> pos = glass(n=256, dim=2, steps=20)
    >>> pos.shape, bool(((pos >= 0) & (pos < 1)).all())
    ((256, 2), True)
    """
    n = _check_count(n, dim, MIN_N)
    steps = default_steps(n, dim) if steps is None else steps
    if not (isinstance(steps, (int, np.integer)) and not isinstance(steps, bool) and steps >= 0):
        raise ValueError(f"steps must be a non-negative integer, got {steps!r}")
    if not (isinstance(damping, (int, float)) and 0.0 < damping < 1.0):
        raise ValueError(f"damping must be a number in (0, 1), got {damping!r}")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
        raise TypeError(f"seed must be an integer, got {seed!r}")
    if hydro is not None:
        from ..hydro import SCHEMES

        if not isinstance(hydro, SCHEMES):
            raise TypeError(f"hydro must be a gsph.hydro scheme, got {type(hydro).__name__}")
    args = (n, dim, int(seed), int(steps), float(damping))
    if not cache:
        return _relax(*args, hydro).copy()
    config = None if hydro is None else json.dumps(hydro.config(), sort_keys=True)
    return _relax_cached(*args, config).copy()


def _nearest_distances(pos):
    """Distance of every particle in the periodic unit box to its nearest neighbour."""
    from ..neighbours import find_pairs

    n, dim = pos.shape
    p3 = np.zeros((n, 3))
    p3[:, :dim] = pos
    reach = 2.0 * n ** (-1.0 / dim)
    while True:
        reach = min(reach, 0.49)
        pairs = find_pairs(p3, np.full(n, reach), dim, lo=np.zeros(3), hi=np.ones(3),
                           periodic=(True,) * dim + (False,) * (3 - dim))
        nearest = np.full(n, np.inf)
        np.minimum.at(nearest, pairs.i, pairs.r)
        np.minimum.at(nearest, pairs.j, pairs.r)
        if np.isfinite(nearest).all() or reach == 0.49:
            return nearest
        reach *= 2.0


def structure_factor(pos, k_max):
    """S(k) = |sum_j exp(-i k.x_j)|^2 / N over the wave vectors k = 2 pi m (m integer,
    0 < |m| <= ``k_max``, one of each pair +-m) of the periodic unit box: the static
    structure factor of liquid theory (e.g. Hansen & McDonald, *Theory of Simple Liquids*).

    Returns ``(|m|, S)``. A lattice of spacing 1/s has Bragg peaks S = N at |m| = s;
    random positions have S = 1 on average; a glass has S << 1 at small |m|.

    Examples
    --------
    >>> g = (np.arange(8) + 0.5) / 8
    >>> m, s = structure_factor(g[:, None], 8)
    >>> float(s[m == 8][0]), float(s[m == 3][0]) < 1e-20
    (8.0, True)
    """
    n, dim = pos.shape
    mmax = int(math.floor(k_max))
    modes = np.arange(-mmax, mmax + 1)
    phase = [np.exp(-2j * np.pi * np.outer(modes, pos[:, d])) for d in range(dim)]
    if dim == 1:
        amp = phase[0].sum(axis=1)
    elif dim == 2:
        amp = phase[0] @ phase[1].T
    else:
        amp = np.stack([(row * phase[1]) @ phase[2].T for row in phase[0]])
    grids = np.meshgrid(*([modes] * dim), indexing="ij")
    m2 = sum(g * g for g in grids)
    # one of each pair +-m: the first non-zero component positive
    first = np.zeros(m2.shape, dtype=int)
    for g in grids[::-1]:
        first = np.where(g != 0, g, first)
    keep = (m2 > 0) & (m2 <= k_max * k_max) & (first > 0)
    return np.sqrt(m2[keep]), np.abs(amp[keep]) ** 2 / n


def glass_quality(pos, k_max=1.25):
    """How uniform and how free of lattice structure particles in the periodic unit box are.

    Parameters
    ----------
    pos : array_like, shape (N, dim)
        Positions in [0, 1)^dim (e.g. from :func:`glass`).
    k_max : float
        Largest wave number of the structure factor, in units of the mean spacing's,
        2 pi N^(1/d) (the first Bragg peak of a cubic lattice is at 1). The cost is
        N (2 k_max N^(1/d))^d complex products.

    Returns
    -------
    dict
        ``rho_scatter``: std(rho)/mean(rho) of the SPH summation density (the kernel and
        smoothing rule of ``gsph.hydro.Godunov()``); ``nn_min`` and ``nn_spread``: the
        smallest nearest-neighbour distance in units of the mean spacing N^(-1/d), and
        std/mean of those distances; ``s_max``: the largest structure factor
        (:func:`structure_factor`) up to ``k_max``; ``s_low``: its mean below half the
        mean spacing's wave number. A cubic lattice has rho_scatter 0, nn_spread 0 and
        s_max = N (its Bragg peaks); random positions have rho_scatter 0.2-0.4,
        nn_min ~ 0.01-0.06, s_max ~ 5-10 and s_low ~ 1; a glass from :func:`glass` has
        rho_scatter < 0.5 %, nn_min > 0.8, s_max 20-35 (local order) and s_low ~ 1e-4.
    """
    from ..simulation import Simulation

    pos = np.asarray(pos, dtype=float)
    if pos.ndim != 2 or not 1 <= pos.shape[1] <= 3:
        raise ValueError(f"pos must have shape (N, dim) with dim in 1..3, got {pos.shape}")
    if not ((pos >= 0.0) & (pos < 1.0)).all():
        raise ValueError("pos must lie in the periodic unit box [0, 1)^dim")
    n, dim = pos.shape
    rho = Simulation(_unit_box_scene(pos)).snapshot()["rho"].values
    nearest = _nearest_distances(pos)
    side = n ** (1.0 / dim)
    m, s = structure_factor(pos, k_max * side)
    low = m < 0.5 * side
    return {"rho_scatter": float(rho.std() / rho.mean()),
            "nn_min": float(nearest.min() * side),
            "nn_spread": float(nearest.std() / nearest.mean()),
            "s_max": float(s.max()),
            "s_low": float(s[low].mean()) if low.any() else float("nan")}


def cut_sphere(pos, radius=0.5, centre=None):
    """The particles of a periodic unit-box glass within ``radius`` of ``centre``.

    Distances are periodic (nearest image), so the ball may sit anywhere in the box;
    ``radius`` is at most 0.5. Returns the positions relative to ``centre`` (default the
    box centre), shape (M, dim), inside the ball |x| < ``radius`` centred on the origin.

    Examples
    --------
    >>> g = (np.arange(10) + 0.5) / 10
    >>> np.round(cut_sphere(g[:, None], 0.25, centre=[0.0]), 2).ravel().tolist()
    [0.05, 0.15, -0.15, -0.05]
    """
    pos = np.asarray(pos, dtype=float)
    if pos.ndim != 2 or not 1 <= pos.shape[1] <= 3:
        raise ValueError(f"pos must have shape (N, dim) with dim in 1..3, got {pos.shape}")
    dim = pos.shape[1]
    if not 0.0 < radius <= 0.5:
        raise ValueError(f"radius must be in (0, 0.5] (the box has side 1), got {radius!r}")
    centre = np.full(dim, 0.5) if centre is None else np.asarray(centre, dtype=float)
    if centre.shape != (dim,):
        raise ValueError(f"centre must have {dim} coordinates, got {centre.tolist()}")
    d = pos - centre
    d -= np.round(d)
    return d[np.einsum("ij,ij->i", d, d) < radius * radius]


def glass_sphere(n=4096, dim=3, seed=0, steps=None):
    """About ``n`` particles in the unit ball, cut from a periodic glass (:func:`glass`).

    The glass holds N = n 2^d / V_d particles (V_d the volume of the unit d-ball: 2, pi,
    4 pi / 3), at least ``MIN_N[dim]``; the ball of radius (n / (N V_d))^(1/d) (1/2
    unless N is that minimum) around the box centre is cut out and scaled to radius 1.
    The count differs from ``n`` by the surface's particles only (a glass has almost no
    large-scale density fluctuations).

    Examples
    --------
    >>> ball = glass_sphere(n=200, dim=2, steps=20)
    >>> bool(abs(len(ball) - 200) < 10), bool(np.linalg.norm(ball, axis=1).max() < 1)
    (True, True)
    """
    n = _check_count(n, dim, {1: 2, 2: 4, 3: 8})
    ball = math.pi ** (dim / 2) / math.gamma(dim / 2 + 1)
    size = max(int(round(n * 2**dim / ball)), MIN_N[dim])
    radius = min(0.5, (n / (size * ball)) ** (1.0 / dim))
    return cut_sphere(glass(size, dim=dim, seed=seed, steps=steps), radius) / radius


def stretch(pos, density, radius=1.0):
    """Map a uniform ball of particles radially onto a density profile rho(r).

    The particle of rank k in radius (k = 0 .. N-1) moves, along its own direction, to the
    radius that encloses the mass fraction (k + 1/2)/N of the profile,
    M(<r)/M(<R) with M(<r) = int_0^r rho(s) s^(d-1) ds (midpoint rule on 2^16 shells,
    so integrable singularities such as rho ~ 1/r are fine). Ranks give the enclosed
    counts exactly; the angular arrangement (a glass's) is kept.

    Parameters
    ----------
    pos : array_like, shape (N, dim)
        A ball of particles centred on the origin (e.g. :func:`glass_sphere`).
    density : callable
        rho(r), any normalisation, positive on (0, ``radius``) (vectorised).
    radius : float
        Radius R of the stretched ball.

    Examples
    --------
    >>> ball = np.array([[0.1, 0.0], [0.0, -0.5], [0.9, 0.0]])
    >>> np.round(stretch(ball, lambda r: 1.0 / r), 4).tolist()  # M(<r) = r: r = (k + 1/2)/3
    [[0.1667, 0.0], [0.0, -0.5], [0.8333, 0.0]]
    """
    pos = np.asarray(pos, dtype=float)
    if pos.ndim != 2 or not 1 <= pos.shape[1] <= 3:
        raise ValueError(f"pos must have shape (N, dim) with dim in 1..3, got {pos.shape}")
    if not radius > 0:
        raise ValueError(f"radius must be positive, got {radius!r}")
    n, dim = pos.shape
    r = np.linalg.norm(pos, axis=1)
    if (r == 0).any():
        raise ValueError("a particle sits at the centre, where it has no direction to move along")
    edges = np.linspace(0.0, radius, 2**16 + 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    rho = np.asarray(density(mid), dtype=float) * np.ones_like(mid)
    if not (np.isfinite(rho).all() and (rho > 0).all()):
        raise ValueError("density(r) must be positive and finite on (0, radius)")
    mass = np.concatenate([[0.0], np.cumsum(rho * mid ** (dim - 1) * np.diff(edges))])
    rank = np.empty(n)
    rank[np.argsort(r, kind="stable")] = np.arange(n)
    target = np.interp((rank + 0.5) / n * mass[-1], mass, edges)
    return pos * (target / r)[:, None]
