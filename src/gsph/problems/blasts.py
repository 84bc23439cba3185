"""Point explosions and implosions on lattices: Sedov-Taylor and Noh, in 1D, 2D and 3D."""
import numpy as np

from ..boundaries import Box
from ..particles import Particles
from ..scene import Scene

__all__ = ["sedov", "noh", "gresho", "gresho_velocity", "gresho_pressure"]


def _lattice(n, dim, half):
    g = (np.arange(n) + 0.5) / n * 2 * half - half
    return np.stack(np.meshgrid(*([g] * dim), indexing="ij"), -1).reshape(-1, dim)


def sedov(n=32, dim=3, energy=1.0, gamma=5.0 / 3.0, rho0=1.0, p0=1e-6, t_end=None,
          periodic=True):
    """Sedov-Taylor blast in the box [-0.5, 0.5]^d with n particles per dimension.

    The energy is given to the particles near the centre with a Gaussian weight of the
    lattice spacing's width (a kernel-size spot); the ambient pressure ``p0`` is tiny
    (Mach ~ 1e3 at t = 0.1). ``t_end`` defaults to 0.1 in 1D and 2D and 0.05 in 3D (for
    gamma 5/3 the shock is then at r = 0.26, 0.36 and 0.35: clear of the box edge and its
    periodic images). Reference: Sedov (1959), Taylor (1950), the similarity solution
    :func:`gsph.analytic.sedov`. The box is periodic,
    or open with ``periodic=False`` (the lattice's edge then slowly expands into vacuum,
    far from the blast; needed to switch on self-gravity, which has no periodic form).
    """
    n = int(n)
    if n < 8:
        raise ValueError(f"n must be at least 8 particles per dimension, got {n}")
    if not (energy > 0 and rho0 > 0 and p0 > 0 and gamma > 1):
        raise ValueError("need energy, rho0, p0 > 0 and gamma > 1")
    if t_end is None:
        t_end = 0.05 if dim == 3 else 0.1
    pos = _lattice(n, dim, 0.5)
    dx = 1.0 / n
    m = rho0 * dx**dim
    r2 = np.sum(pos**2, axis=1)
    w = np.exp(-r2 / dx**2)
    u = p0 / ((gamma - 1.0) * rho0) + energy * w / (m * w.sum())
    parts = Particles(pos=pos, mass=m, u=u, h=np.full(len(pos), dx))
    box = Box([-0.5] * dim, [0.5] * dim, periodic=bool(periodic))
    ref = {"kind": "sedov", "energy": energy, "rho0": rho0, "gamma": gamma, "dim": dim}
    return Scene(parts, box, gamma=gamma, name="sedov", reference=ref, t_end=t_end)


def noh(n=32, dim=2, gamma=5.0 / 3.0, rho0=1.0, v0=1.0, u0=1e-6, t_end=0.6, smooth=None,
        octant=False, radius=None):
    """Noh implosion: cold gas on the lattice in [-1, 1]^d (open boundaries) falling onto
    the centre at speed ``v0``. The outer edge moves in at v0 without disturbing the
    interior, so the solution is exact inside r < 1 - v0 t. Reference: Noh (1987,
    J. Comput. Phys. 72, 78), :func:`gsph.analytic.noh`.

    ``smooth``: the inflow speed ramps up as v0 tanh(r / (smooth dx)) over the first
    lattice spacings dx; default 2 in 1D (where the problem is two cold streams colliding:
    with a sharp start the two central particles pass each other, see
    :func:`gsph.problems.shock_tube`), 0 (uniform inflow) in 2D and 3D.

    ``octant=True`` keeps only [0, 1]^d (the same lattice: n/2 particles per dimension)
    between mirror walls: the symmetry planes through the centre become walls, and the
    outer walls only see gas moving away from them (cold gas carries no signal inwards),
    so the solution inside r < 1 - v0 t is the same at 1/2^d of the cost.

    ``radius`` (at most 1) keeps only the lattice points with r < radius: the solution is
    then exact inside r < radius - v0 t (at t_end 0.6 the shock is at 0.2, so radius 0.9
    leaves the pre-shock gas out to r = 0.3 untouched), at pi/6 of the cost in 3D.
    """
    n = int(n)
    if n < 8:
        raise ValueError(f"n must be at least 8 particles per dimension, got {n}")
    smooth = (2.0 if dim == 1 else 0.0) if smooth is None else float(smooth)
    if not smooth >= 0:
        raise ValueError(f"smooth must be a non-negative number of spacings, got {smooth!r}")
    pos = _lattice(n, dim, 1.0)
    dx = 2.0 / n
    if octant:
        if n % 2:
            raise ValueError(f"octant=True needs an even n, got {n}")
        pos = pos[np.all(pos > 0, axis=1)]
    if radius is not None:
        if not 0 < radius <= 1:
            raise ValueError(f"radius must be in (0, 1], got {radius!r}")
        pos = pos[np.linalg.norm(pos, axis=1) < radius]
    r = np.linalg.norm(pos, axis=1)
    speed = v0 * np.tanh(r / (smooth * dx)) if smooth > 0 else np.full(len(r), float(v0))
    vel = -speed[:, None] * pos / r[:, None]
    parts = Particles(pos=pos, vel=vel, mass=rho0 * dx**dim, u=u0, h=np.full(len(pos), dx))
    box = Box([0.0] * dim, [1.0] * dim, walls=True) if octant else Box([-1.0] * dim, [1.0] * dim)
    ref = {"kind": "noh", "gamma": gamma, "dim": dim, "rho0": rho0, "v0": v0}
    return Scene(parts, box, gamma=gamma, name="noh", reference=ref, t_end=t_end)


def gresho_velocity(r):
    """Azimuthal velocity of the Gresho-Chan vortex: 5r (r < 0.2), 2 - 5r (r < 0.4), 0."""
    r = np.asarray(r, dtype=float)
    return np.where(r < 0.2, 5.0 * r, np.where(r < 0.4, 2.0 - 5.0 * r, 0.0))


def gresho_pressure(r):
    """Pressure balancing the Gresho-Chan vortex (rho = 1)."""
    r = np.asarray(r, dtype=float)
    rs = np.maximum(r, 1e-300)
    return np.where(r < 0.2, 5.0 + 12.5 * r**2,
                    np.where(r < 0.4, 9.0 + 12.5 * r**2 - 20.0 * r + 4.0 * np.log(5.0 * rs),
                             3.0 + 4.0 * np.log(2.0)))


def gresho(n=48, gamma=5.0 / 3.0, t_end=1.0):
    """Gresho & Chan (1990) vortex: a steady, pressure-supported rotation in the periodic
    box [-0.5, 0.5]^2 (rho = 1). The exact solution is the initial state at all times
    (:func:`gresho_velocity`, :func:`gresho_pressure`)."""
    n = int(n)
    if n < 8:
        raise ValueError(f"n must be at least 8 particles per dimension, got {n}")
    pos = _lattice(n, 2, 0.5)
    r = np.linalg.norm(pos, axis=1)
    vphi = gresho_velocity(r)
    vel = np.stack([-vphi * pos[:, 1], vphi * pos[:, 0]], axis=1) / np.maximum(r, 1e-300)[:, None]
    u = gresho_pressure(r) / (gamma - 1.0)
    parts = Particles(pos=pos, vel=vel, mass=1.0 / n**2, u=u, h=np.full(len(pos), 1.0 / n))
    box = Box([-0.5, -0.5], [0.5, 0.5], periodic=True)
    return Scene(parts, box, gamma=gamma, name="gresho", reference={"kind": "gresho"},
                 t_end=t_end)
