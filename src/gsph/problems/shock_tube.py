"""Riemann shock tubes in 1D, 2D and 3D (a 2D/3D tube is a slab periodic across x)."""
import math

import numpy as np

from ..boundaries import Box
from ..particles import Particles
from ..scene import Scene

__all__ = ["shock_tube", "sod", "lax", "toro123", "i02_extreme", "pressure_ratio",
           "cold_collision", "woodward_colella", "leblanc"]


def _check_state(name, state):
    if not isinstance(state, dict):
        raise TypeError(f"{name} must be a dict with keys rho, p and optionally v")
    unknown = set(state) - {"rho", "p", "v"}
    if unknown:
        raise ValueError(f"{name} state has unknown keys {sorted(unknown)}; use rho, p, v")
    out = {}
    for key in ("rho", "p"):
        if key not in state:
            raise ValueError(f"{name} state needs {key!r}")
        val = float(state[key])
        if not (math.isfinite(val) and val > 0):
            raise ValueError(f"{name} state: {key} must be positive and finite, got {state[key]!r}")
        out[key] = val
    v = float(state.get("v", 0.0))
    if not math.isfinite(v):
        raise ValueError(f"{name} state: v must be finite, got {state.get('v')!r}")
    out["v"] = v
    return out


def _slab(x0, x1, spacing, width, n_t, dim):
    """Lattice of cells of size spacing x (width/n_t)^(dim-1) filling [x0, x1] x [0, width)^(d-1)."""
    nx = int(round((x1 - x0) / spacing))
    dx = (x1 - x0) / nx
    xs = x0 + (np.arange(nx) + 0.5) * dx
    if dim == 1:
        return xs[:, None], dx
    dy = width / n_t
    ys = (np.arange(n_t) + 0.5) * dy
    grids = np.meshgrid(xs, *([ys] * (dim - 1)), indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1), dx * dy ** (dim - 1)


def shock_tube(left, right, n=640, gamma=1.4, dim=1, x_range=(-0.5, 0.5), x_interface=0.0,
               width=None, name="shock_tube", t_end=None, walls=True, smooth=0.0):
    """A Riemann problem between two uniform states, with reflecting walls at both ends
    (or open ends: ``walls=False``).

    Particles have (nearly) equal mass: the left part has ``n`` particles along x and the
    right part the spacing that its density implies (``n rho_R/rho_L`` particles in 1D).
    In 2D and 3D the tube is a slab periodic in y (and z) of the given ``width``
    (default: wide enough for the smoothing kernels, 12 lattice spacings of the sparser side).
    A density ratio too large for the right part to get one particle at this ``n`` raises
    ValueError with the ``n`` it needs.

    Parameters
    ----------
    left, right : dict
        States ``dict(rho=..., p=..., v=...)`` (v along x, default 0).
    n : int
        Number of particles along x in the left part.
    gamma : float
        Adiabatic index.
    dim : {1, 2, 3}
    x_range : (float, float)
        Extent of the tube; walls sit at both ends.
    x_interface : float
        Position of the initial discontinuity.
    walls : bool
        Mirror walls at both ends (default); with False the ends are open and the gas
        expands freely there (right for flows that leave the tube, e.g. Toro's 123).
    smooth : float
        Width, in left-state particle spacings, of a tanh ramp of v and p across the
        interface (density stays sharp: it is set by the spacing); 0 (default) keeps the
        sharp Riemann problem. A kernel cannot resolve the first few particles of a
        collision at Mach 1e4: the pair force vanishes as r -> 0, so with a sharp jump the
        two particles at the interface pass each other before h can follow the 4-6x
        compression. A ramp of 1-2 spacings lets the shock form over a few particles;
        it shifts nothing at t_end beyond a smoothing length.

    Returns
    -------
    gsph.Scene
        With ``reference = {"kind": "riemann", ...}`` for :func:`gsph.analytic.riemann`.

    Examples
    --------
    >>> s = shock_tube(dict(rho=1, p=1), dict(rho=0.125, p=0.1), n=64)
    >>> s.particles.n
    72
    """
    left = _check_state("left", left)
    right = _check_state("right", right)
    n = int(n)
    if n < 4:
        raise ValueError(f"n must be at least 4 particles, got {n}")
    if dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")
    x0, x1 = (float(v) for v in x_range)
    xi = float(x_interface)
    if not x0 < xi < x1:
        raise ValueError(f"x_interface {xi} must lie inside x_range {(x0, x1)}")
    gamma = float(gamma)
    if not gamma > 1:
        raise ValueError(f"gamma must be > 1, got {gamma}")
    s_left = (xi - x0) / n
    s_right = s_left * (left["rho"] / right["rho"]) ** (1.0 / dim)
    if width is None:
        width = 12.0 * max(s_left, s_right)
    n_tl = max(1, int(round(width / s_left)))
    n_tr = max(1, int(round(width / s_right)))
    pos_l, vol_l = _slab(x0, xi, s_left, width, n_tl, dim)
    sx_right = s_right if dim == 1 else \
        left["rho"] * vol_l / (right["rho"] * (width / n_tr) ** (dim - 1))
    if round((x1 - xi) / sx_right) < 1:
        n_min = math.ceil(0.5 * n * sx_right / (x1 - xi))
        raise ValueError(f"with particles of equal mass, the right state (rho = {right['rho']:g}"
                         f", {right['rho'] / left['rho']:.3g} of the left's) gets no particle "
                         f"in its {x1 - xi:g} of the tube at n = {n} (its spacing would be "
                         f"{sx_right:.3g}); raise n to at least about {n_min} or the right "
                         "density")
    pos_r, vol_r = _slab(xi, x1, sx_right, width, n_tr, dim)
    pos = np.concatenate([pos_l, pos_r])
    nl = len(pos_l)
    smooth = float(smooth)
    if not (math.isfinite(smooth) and smooth >= 0):
        raise ValueError(f"smooth must be a non-negative number of spacings, got {smooth!r}")
    rho = np.where(np.arange(len(pos)) < nl, left["rho"], right["rho"])
    if smooth > 0:
        ramp = 0.5 * (1.0 + np.tanh((pos[:, 0] - xi) / (smooth * s_left)))
    else:
        ramp = (np.arange(len(pos)) >= nl).astype(float)
    p = left["p"] + (right["p"] - left["p"]) * ramp
    vx = left["v"] + (right["v"] - left["v"]) * ramp
    mass = np.where(np.arange(len(pos)) < nl, left["rho"] * vol_l, right["rho"] * vol_r)
    vel = np.zeros_like(pos)
    vel[:, 0] = vx
    u = p / ((gamma - 1.0) * rho)
    spacing = np.where(np.arange(len(pos)) < nl, vol_l, vol_r) ** (1.0 / dim)
    parts = Particles(pos=pos, vel=vel, mass=mass, u=u, h=spacing)
    lo = [x0] + [0.0] * (dim - 1)
    hi = [x1] + [width] * (dim - 1)
    box = Box(lo, hi, periodic=[False] + [True] * (dim - 1),
              walls=[bool(walls)] + [False] * (dim - 1))
    ref = {"kind": "riemann", "left": left, "right": right, "x_interface": xi, "gamma": gamma,
           "smooth": smooth}
    return Scene(parts, box, gamma=gamma, name=name, reference=ref, t_end=t_end)


def sod(n=640, dim=1, gamma=1.4, **kwargs):
    """Sod (1978) shock tube: (rho, p) = (1, 1) | (0.125, 0.1) on [-0.5, 0.5], t_end = 0.2.

    With ``n = 640`` the right part gets 80 particles (equal mass).
    """
    return shock_tube(dict(rho=1.0, p=1.0, v=0.0), dict(rho=0.125, p=0.1, v=0.0), n=n,
                      gamma=gamma, dim=dim, name="sod", t_end=0.2, **kwargs)


def lax(n=600, dim=1, **kwargs):
    """Lax (1954) tube: (rho, v, p) = (0.445, 0.698, 3.528) | (0.5, 0, 0.571), gamma 1.4,
    t_end 0.13; P* = 2.4661, v* = 1.5287. The tube spans [-1.5, 1.5]: the left gas moves
    away from its wall, and the rarefaction that starts there (at 2.6 per unit time) must
    stay clear of the central 80%."""
    kwargs.setdefault("x_range", (-1.5, 1.5))
    return shock_tube(dict(rho=0.445, p=3.528, v=0.698), dict(rho=0.5, p=0.571, v=0.0), n=n,
                      gamma=1.4, dim=dim, name="lax", t_end=0.13, **kwargs)


def toro123(n=200, dim=1, **kwargs):
    """Toro's test 1-2-3 (Einfeldt et al. 1991): rho = 1, p = 0.4, v = -2 | +2, gamma 1.4,
    t_end 0.15; two rarefactions leave a near-vacuum centre (P* = 1.89e-3). Open ends: the
    gas leaves the tube."""
    kwargs.setdefault("walls", False)
    return shock_tube(dict(rho=1.0, p=0.4, v=-2.0), dict(rho=1.0, p=0.4, v=2.0), n=n,
                      gamma=1.4, dim=dim, name="toro123", t_end=0.15, **kwargs)


def i02_extreme(n=200, dim=1, **kwargs):
    """The extreme tube of Inutsuka (2002): rho 1 | 1, p 3000 | 1e-7, gamma 5/3 (Mach 1e5);
    t_end 0.01 (our choice: the shock is at x = 0.42). The tube spans [-1, 0.5] so that the
    rarefaction head (speed 70.7) does not reach the left wall."""
    kwargs.setdefault("x_range", (-1.0, 0.5))
    return shock_tube(dict(rho=1.0, p=3000.0), dict(rho=1.0, p=1e-7), n=n, gamma=5.0 / 3.0,
                      dim=dim, name="i02_extreme", t_end=0.01, **kwargs)


def pressure_ratio(n=100, dim=1, smooth=1.0, **kwargs):
    """Pressure ratio 1e10 (formulation §7, after the extreme tubes of Inutsuka 2002):
    rho 1 | 1, p 1000 | 1e-7, gamma 1.4 (Mach 6e4), t_end 0.012; P* = 460.89, shell
    density 6. The jump is a tanh ramp of one spacing (``smooth``, see
    :func:`shock_tube`): with a sharp jump second order lets two of the first shocked
    particles pass each other."""
    return shock_tube(dict(rho=1.0, p=1000.0), dict(rho=1.0, p=1e-7), n=n, gamma=1.4, dim=dim,
                      name="pressure_ratio", t_end=0.012, smooth=smooth, **kwargs)


def cold_collision(n=100, dim=1, gamma=1.4, smooth=2.0, **kwargs):
    """Two cold streams colliding (the wall shock of Noh 1987 in its symmetric form):
    rho 1, p 1e-8, v = +1 | -1 (Mach 1e4), t_end 0.4; a wall shock at speed 0.2 (gamma
    1.4) leaves gas at rest with P* = 1.2, rho = 6. The
    velocity jump is a tanh ramp of two spacings (``smooth``, see :func:`shock_tube`):
    with a sharp jump the two particles at the collision point pass each other in the
    first steps, before any neighbour can stop them."""
    return shock_tube(dict(rho=1.0, p=1e-8, v=1.0), dict(rho=1.0, p=1e-8, v=-1.0), n=n,
                      gamma=gamma, dim=dim, name="cold_collision", t_end=0.4, smooth=smooth,
                      **kwargs)


def _graded_tube(left, right, n, gamma, x_range, x_interface, spacing_ratio, grade, name,
                 t_end):
    """1D tube whose log spacing and log density change over ~``grade`` particles on each
    side of the interface (a tanh in particle index), uniform beyond; each ramp particle
    keeps the entropy of its side (u = u_side (rho/rho_side)^(gamma-1))."""
    x0, x1 = (float(v) for v in x_range)
    xi = float(x_interface)
    s_l = (xi - x0) / n
    s_r = s_l * spacing_ratio
    k = np.arange(int(math.ceil(3.0 * grade)) + 1) + 0.5      # ramp particles per side
    f_r = 0.5 * (1.0 + np.tanh(k / grade))
    f_l = 1.0 - f_r
    ds_r, ds_l = s_l * spacing_ratio ** f_r, s_l * spacing_ratio ** f_l
    e_l, e_r = xi - ds_l.sum(), xi + ds_r.sum()
    n_l, n_r = int(round((e_l - x0) / s_l)), int(round((x1 - e_r) / s_r))
    if n_l < 4 or n_r < 4:
        raise ValueError(f"n = {n} is too small for a ramp of {grade} particles")
    spacing = np.concatenate([np.full(n_l, (e_l - x0) / n_l), ds_l[::-1], ds_r,
                              np.full(n_r, (x1 - e_r) / n_r)])
    frac = np.concatenate([np.zeros(n_l), f_l[::-1], f_r, np.ones(n_r)])
    edges = x0 + np.concatenate([[0.0], np.cumsum(spacing)])
    pos = 0.5 * (edges[1:] + edges[:-1])
    u_l = left["p"] / ((gamma - 1.0) * left["rho"])
    u_r = right["p"] / ((gamma - 1.0) * right["rho"])
    rho = left["rho"] * (right["rho"] / left["rho"]) ** frac
    side_l = np.arange(len(pos)) < n_l + len(k)
    u = np.where(side_l, u_l * (rho / left["rho"]) ** (gamma - 1.0),
                 u_r * (rho / right["rho"]) ** (gamma - 1.0))
    vel = left["v"] + (right["v"] - left["v"]) * frac
    parts = Particles(pos=pos, vel=vel, mass=rho * spacing, u=u, h=spacing)
    ref = {"kind": "riemann", "left": left, "right": right, "x_interface": xi, "gamma": gamma,
           "spacing_ratio": spacing_ratio, "grade": grade}
    return Scene(parts, Box([x0], [x1], walls=True), gamma=gamma, name=name, reference=ref,
                 t_end=t_end)


def leblanc(n=1000, spacing_ratio=10.0, grade=4.0):
    """Leblanc tube (Loubere & Shashkov 2005, J. Comput. Phys. 209, 105): rho
    1 | 1e-3, u 0.1 | 1e-7 (p 2/30 | 2/3e-10), v = 0, gamma 5/3 on [0, 9] with walls,
    interface at 3, t_end 6. Exact: P* = 5.1558e-4, v* = 0.62184, rarefaction over
    [1, 5.975], contact at 6.731 (rho 0.05408 | 0.004, u 0.01430 | 0.1933), shock at 7.9747.

    ``n`` particles on the left; the right side has ``spacing_ratio`` times the left
    spacing (default 10: masses 1 : 1/100). No sharp arrangement starts: with any mass
    ratio the start-up iteration h = (m/rho*)^(1/d) does not converge across a density
    jump of 1000 (it oscillates between the two sides' spacings). Log spacing and density
    therefore change over ``grade`` particles (a tanh in index), each side's ramp on its
    own adiabat (a log-linear u ramp instead puts low-entropy gas at the contact: a
    density spike there and a shock lag of 0.26 at n = 1000, order 2). Equal masses
    (``spacing_ratio=1000``) need n of order 1e5: the right side gets 2n/1000 particles,
    the shocked shell n/600, and the ramp spans ~3 ``grade`` right-side spacings. Equal
    spacing (1) resolves the shell (1.7 n particles) but leaves the rarefied gas left of
    the contact n/70 particles of 1000x the mass, and the compressed shell sets a 12x
    smaller step (n = 1000: 21786 steps instead of 1800). 10 balances both (shell 0.05 n,
    rarefied star gas 0.014 n particles); 31.6 does not start at grade 4. Order 2 at n =
    1000 (2000): shock at 7.952 (7.965), plateaus within 0.1%.
    """
    n = int(n)
    spacing_ratio = float(spacing_ratio)
    grade = float(grade)
    if not (math.isfinite(spacing_ratio) and spacing_ratio > 0):
        raise ValueError(f"spacing_ratio must be positive, got {spacing_ratio!r}")
    if not (math.isfinite(grade) and grade > 0):
        raise ValueError(f"grade must be a positive number of particles, got {grade!r}")
    gamma = 5.0 / 3.0
    left = dict(rho=1.0, p=(gamma - 1.0) * 1.0 * 0.1, v=0.0)
    right = dict(rho=1e-3, p=(gamma - 1.0) * 1e-3 * 1e-7, v=0.0)
    return _graded_tube(left, right, n, gamma, (0.0, 9.0), 3.0, spacing_ratio, grade,
                        "leblanc", 6.0)


def woodward_colella(n=400, gamma=1.4, smooth=1.0):
    """Woodward & Colella (1984) interacting blast waves: rho = 1, v = 0 on [0, 1] between
    reflecting walls, p = 1000 (x < 0.1), 0.01, 100 (x > 0.9); t_end 0.038. No closed-form
    solution: at t_end the density peak (about 6) sits near x = 0.78-0.80. The two pressure
    jumps are tanh ramps of ``smooth`` spacings (see :func:`shock_tube`; with sharp jumps
    two of the first shocked particles pass each other)."""
    n = int(n)
    if n < 20:
        raise ValueError(f"n must be at least 20 particles, got {n}")
    smooth = float(smooth)
    if not smooth >= 0:
        raise ValueError(f"smooth must be a non-negative number of spacings, got {smooth!r}")
    x = (np.arange(n) + 0.5) / n
    if smooth > 0:
        w = smooth / n
        p = (0.01 + (1000.0 - 0.01) * 0.5 * (1.0 - np.tanh((x - 0.1) / w))
             + (100.0 - 0.01) * 0.5 * (1.0 + np.tanh((x - 0.9) / w)))
    else:
        p = np.where(x < 0.1, 1000.0, np.where(x > 0.9, 100.0, 0.01))
    parts = Particles(pos=x, mass=1.0 / n, u=p / (gamma - 1.0), h=np.full(n, 1.0 / n))
    box = Box([0.0], [1.0], walls=True)
    return Scene(parts, box, gamma=gamma, name="woodward_colella", t_end=0.038)
