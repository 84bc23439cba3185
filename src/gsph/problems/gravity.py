"""Self-gravitating scenes in 3D: Plummer and Evrard spheres (dimensionless units, G = 1)
and a molecular cloud in physical units."""
import astropy.units as au
import numpy as np

from ..boundaries import Box
from ..particles import Particles
from ..scene import Scene

__all__ = ["plummer", "evrard", "cloud"]


def _random_rotation(rng):
    """A rotation matrix drawn uniformly (QR of a Gaussian matrix, signs fixed)."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _directions(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1)[:, None]


def plummer(n=10000, seed=0, a=1.0, mass=1.0, mass_cut=0.999, u=1e-6, gamma=5.0 / 3.0,
            t_end=10.0):
    """Plummer (1911) sphere in equilibrium: rho = 3 M / (4 pi a^3) (1 + r^2/a^2)^(-5/2).

    Radii come from the inverse cumulative mass, r = a (X^(-2/3) - 1)^(-1/2) with X
    uniform in (0, ``mass_cut``) (the outermost 0.1% of the mass, r > 22 a, is left out;
    the ``n`` particles carry the full ``mass``). Speeds v = q v_esc(r), v_esc =
    sqrt(2 G M / a) (1 + r^2/a^2)^(-1/4), with q drawn from the isotropic distribution
    function, g(q) ~ q^2 (1 - q^2)^(7/2), by rejection (Aarseth, Henon & Wielen 1974,
    A&A 37, 183, eqs. A2-A4); isotropic directions. ``u`` is tiny (a collisionless
    test); h = (m / rho(r))^(1/3). The virial ratio 2T/|W| is 1 up to sampling noise, and
    W = -3 pi G M^2 / (32 a).

    Examples
    --------
    >>> s = plummer(n=1000)
    >>> s.dim, round(float(s.particles.arrays.mass.sum()), 12)
    (3, 1.0)
    """
    n = int(n)
    if n < 2:
        raise ValueError(f"n must be at least 2, got {n}")
    if not (a > 0 and mass > 0 and 0 < mass_cut < 1 and u > 0):
        raise ValueError("need a > 0, mass > 0, 0 < mass_cut < 1 and u > 0")
    rng = np.random.default_rng(seed)
    x = rng.uniform(0.0, mass_cut, n)
    x[x == 0.0] = mass_cut  # measure zero; r = 0 would make h infinite
    r = a / np.sqrt(x ** (-2.0 / 3.0) - 1.0)
    pos = r[:, None] * _directions(rng, n)
    q = np.empty(n)
    todo = np.arange(n)
    while todo.size:
        qq = rng.uniform(0.0, 1.0, todo.size)
        ok = rng.uniform(0.0, 0.1, todo.size) < qq ** 2 * (1.0 - qq ** 2) ** 3.5
        q[todo[ok]] = qq[ok]
        todo = todo[~ok]
    v_esc = np.sqrt(2.0 * mass / a) * (1.0 + (r / a) ** 2) ** -0.25
    vel = (q * v_esc)[:, None] * _directions(rng, n)
    m = mass / n
    rho = 3.0 * mass / (4.0 * np.pi * a ** 3) * (1.0 + (r / a) ** 2) ** -2.5
    parts = Particles(pos=pos, vel=vel, mass=m, u=u, h=(m / rho) ** (1.0 / 3.0))
    half = 1.01 * float(np.abs(pos).max())
    box = Box([-half] * 3, [half] * 3)
    ref = {"kind": "plummer", "a": a, "mass": mass}
    return Scene(parts, box, gamma=gamma, name="plummer", reference=ref, t_end=t_end)


def _lattice_ball(n):
    """A cubic lattice of about ``n`` points in the unit ball (spacing (4 pi / 3 n)^(1/3)):
    integer coordinates in units of half a spacing (odd, so no point is at the centre) and
    their exact squared lengths, so that lattice shells are exact ties."""
    dx = (4.0 * np.pi / (3.0 * n)) ** (1.0 / 3.0)
    k = int(np.ceil(1.0 / dx))
    odd = 2 * np.arange(-k, k) + 1
    idx = np.stack(np.meshgrid(odd, odd, odd, indexing="ij"), -1).reshape(-1, 3)
    s2 = np.sum(idx * idx, axis=1)
    keep = s2 * (0.5 * dx) ** 2 < 1.0
    return idx[keep], s2[keep], dx


def _check_start(start):
    if start not in ("lattice", "glass"):
        raise ValueError(f"start must be 'lattice' or 'glass', got {start!r}")


def evrard(n=10000, seed=0, u=0.05, gamma=5.0 / 3.0, t_end=3.0, start="lattice"):
    """Evrard (1988, MNRAS 235, 911) collapse: a cold gas sphere with rho = 1/(2 pi r).

    M = R = G = 1, u = 0.05, v = 0; about ``n`` particles of equal mass 1/N,
    h = (m / rho(r))^(1/3). The initial potential energy is -2/3 (a little less negative
    with the softening).

    ``start="lattice"``: a cubic lattice of spacing (4 pi / 3 n)^(1/3) cut to r < 1 is a
    quiet uniform sphere, M(<r) ~ r^3. Each lattice shell (points of equal radius) is
    moved radially to r = sqrt(f), f the fraction of points inside it plus half its own
    (the map r -> r^(3/2) with the lattice's own enclosed count, exact shell by shell),
    so M(<r) = r^2 and rho = 1/(2 pi r). The sphere is then turned by a random rotation
    (``seed``). ``start="glass"``: a ball cut from a relaxed glass
    (:func:`gsph.problems.glass_sphere`, ``seed``) stretched the same way, particle by
    particle (:func:`gsph.problems.stretch`): no lattice planes, no preferred axes.

    Examples
    --------
    >>> s = evrard(n=2000)
    >>> s.reference["kind"], round(float(s.particles.arrays.mass.sum()), 12)
    ('evrard', 1.0)
    """
    n = int(n)
    if n < 100:
        raise ValueError(f"n must be at least 100, got {n}")
    if not (u > 0 and gamma > 1):
        raise ValueError("need u > 0 and gamma > 1")
    _check_start(start)
    if start == "glass":
        from .glass import glass_sphere, stretch

        pos = stretch(glass_sphere(n, seed=seed), lambda r: 1.0 / r)
        r = np.linalg.norm(pos, axis=1)
    else:
        idx, s2, _ = _lattice_ball(n)
        _, shell, count = np.unique(s2, return_inverse=True, return_counts=True)
        below = np.cumsum(count) - count
        r = np.sqrt((below[shell] + 0.5 * count[shell]) / len(s2))  # M(<r) = r^2 per shell
        pos = idx / np.sqrt(s2)[:, None] * r[:, None]
        pos = pos @ _random_rotation(np.random.default_rng(seed)).T
    m = 1.0 / len(pos)
    rho = 1.0 / (2.0 * np.pi * r)
    parts = Particles(pos=pos, mass=m, u=u, h=(m / rho) ** (1.0 / 3.0))
    box = Box([-2.0] * 3, [2.0] * 3)
    return Scene(parts, box, gamma=gamma, name="evrard", reference={"kind": "evrard"},
                 t_end=t_end)


def cloud(n=4000, radius=1.0 * au.pc, mass=100.0 * au.Msun, temperature=10.0 * au.K, mu=2.33,
          gamma=5.0 / 3.0, start="glass", seed=0, units=None, t_end=None):
    """A uniform, cold molecular cloud at rest, in physical units, for self-gravity runs.

    About ``n`` equal-mass particles fill a ball of ``radius`` and total ``mass`` at
    ``temperature`` (u = k_B T / ((gamma - 1) mu m_p), :class:`gsph.Particles`), inside
    an open box of side 4 ``radius``; h = (m / rho_0)^(1/3). ``start="glass"`` (default)
    cuts the ball from a relaxed glass (:func:`gsph.problems.glass_sphere`, ``seed``),
    ``"lattice"`` from a cubic lattice (whose planes imprint on the collapse). The N
    particles cut from n cells per ball volume are moved radially by (n / N)^(1/3), so
    that their cells fill the ball and the density is rho_0 = 3 M / (4 pi R^3) (a lattice
    cut to r < R holds 5 % more cells than the ball's volume at n = 800: its particles,
    sharing M, would be 5 % too light for their spacing). The default end time is the
    free-fall time of a uniform pressureless sphere, t_ff = sqrt(3 pi / (32 G rho_0))
    (e.g. Spitzer 1978, *Physical Processes in the Interstellar Medium*): 1.66 Myr for
    the default 100 Msun in 1 pc (rho_0 = 23.9 Msun/pc^3; thermal over gravitational
    energy 0.21, so it collapses). Run it with ``gravity=gsph.gravity.Tree()``.

    Parameters
    ----------
    n : int
        About how many particles (at least 100).
    radius, mass, temperature : Quantity
        Cloud radius, total mass and (uniform) gas temperature.
    mu, gamma : float
        Mean molecular weight (2.33: molecular gas with helium) and adiabatic index.
    start : {"glass", "lattice"}
    seed : int
        Which glass.
    units : gsph.UnitSystem, optional
        Code units (default pc, Msun, Myr).
    t_end : float or Quantity, optional
        End time (default t_ff), stored in code units.

    Examples
    --------
    >>> s = cloud(n=500, start="lattice")
    >>> round(float(s.particles.mass.sum().to_value('Msun')), 9), round(s.t_end, 2)
    (100.0, 1.66)
    """
    from ..units import UnitSystem

    n = int(n)
    if n < 100:
        raise ValueError(f"n must be at least 100, got {n}")
    _check_start(start)
    units = UnitSystem(length=au.pc, mass=au.Msun, time=au.Myr) if units is None else units
    if not isinstance(units, UnitSystem) or units.dimensionless:
        raise ValueError("cloud is set up in physical units: give units=gsph.UnitSystem("
                         "length=..., mass=..., time=...)")
    r_code = float(units.to_code(radius, "length", name="radius"))
    m_code = float(units.to_code(mass, "mass", name="mass"))
    if not (np.isfinite(r_code) and r_code > 0 and np.isfinite(m_code) and m_code > 0):
        raise ValueError(f"radius and mass must be positive and finite, got {radius} and {mass}")
    if start == "glass":
        from .glass import glass_sphere

        ball = glass_sphere(n, seed=seed)
    else:
        idx, _, dx = _lattice_ball(n)
        ball = 0.5 * dx * idx
    ball *= (n / len(ball)) ** (1.0 / 3.0)  # the N particles' cells fill the ball
    length = units.unit("length")
    m = m_code / len(ball)
    rho0 = 3.0 * m_code / (4.0 * np.pi * r_code**3)
    parts = Particles(pos=ball * r_code * length, mass=m * units.unit("mass"),
                      temperature=temperature, mu=mu, gamma=gamma,
                      h=(m / rho0) ** (1.0 / 3.0) * length, units=units)
    box = Box([-2.0 * r_code] * 3 * length, [2.0 * r_code] * 3 * length)
    t_ff = float(np.sqrt(3.0 * np.pi / (32.0 * units.G * rho0)))
    if t_end is None:
        t_end = t_ff
    elif hasattr(t_end, "unit"):
        t_end = float(units.to_code(t_end, "time", name="t_end"))
    ref = {"kind": "cloud", "t_ff": t_ff, "radius": r_code, "mass": m_code, "rho0": rho0,
           "mu": float(mu)}
    return Scene(parts, box, gamma=gamma, name="cloud", reference=ref, t_end=float(t_end))
