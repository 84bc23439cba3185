"""Riemann shock tubes in 1D, 2D and 3D (a 2D/3D tube is a slab periodic across x)."""
import math

import numpy as np

from ..boundaries import Box
from ..particles import Particles
from ..scene import Scene

__all__ = ["shock_tube", "sod", "lax", "toro123", "i02_extreme", "pressure_ratio",
           "cold_collision", "woodward_colella"]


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
               width=None, name="shock_tube", t_end=None, walls=True):
    """A Riemann problem between two uniform states, with reflecting walls at both ends
    (or open ends: ``walls=False``).

    Particles have (nearly) equal mass: the left part has ``n`` particles along x and the
    right part the spacing that its density implies (``n rho_R/rho_L`` particles in 1D).
    In 2D and 3D the tube is a slab periodic in y (and z) of the given ``width``
    (default: wide enough for the smoothing kernels, 12 lattice spacings of the sparser side).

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
    pos_r, vol_r = _slab(xi, x1, s_right if dim == 1 else
                         left["rho"] * vol_l / (right["rho"] * (width / n_tr) ** (dim - 1)),
                         width, n_tr, dim)
    pos = np.concatenate([pos_l, pos_r])
    nl = len(pos_l)
    rho = np.where(np.arange(len(pos)) < nl, left["rho"], right["rho"])
    p = np.where(np.arange(len(pos)) < nl, left["p"], right["p"])
    vx = np.where(np.arange(len(pos)) < nl, left["v"], right["v"])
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
    ref = {"kind": "riemann", "left": left, "right": right, "x_interface": xi, "gamma": gamma}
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


def pressure_ratio(n=100, dim=1, **kwargs):
    """Pressure ratio 1e10: rho 1 | 1, p 1000 | 1e-7, gamma 1.4 (Mach 6e4), t_end 0.012;
    P* = 460.89, shell density 6."""
    return shock_tube(dict(rho=1.0, p=1000.0), dict(rho=1.0, p=1e-7), n=n, gamma=1.4, dim=dim,
                      name="pressure_ratio", t_end=0.012, **kwargs)


def cold_collision(n=100, dim=1, gamma=1.4, **kwargs):
    """Two cold streams colliding: rho 1, p 1e-8, v = +1 | -1 (Mach 1e4), t_end 0.4; a
    wall shock at speed 0.2 (gamma 1.4) leaves gas at rest with P* = 1.2, rho = 6."""
    return shock_tube(dict(rho=1.0, p=1e-8, v=1.0), dict(rho=1.0, p=1e-8, v=-1.0), n=n,
                      gamma=gamma, dim=dim, name="cold_collision", t_end=0.4, **kwargs)


def woodward_colella(n=400, gamma=1.4):
    """Woodward & Colella (1984) interacting blast waves: rho = 1, v = 0 on [0, 1] between
    reflecting walls, p = 1000 (x < 0.1), 0.01, 100 (x > 0.9); t_end 0.038. No closed-form
    solution: at t_end the density peak (about 6) sits near x = 0.78-0.80."""
    n = int(n)
    if n < 20:
        raise ValueError(f"n must be at least 20 particles, got {n}")
    x = (np.arange(n) + 0.5) / n
    p = np.where(x < 0.1, 1000.0, np.where(x > 0.9, 100.0, 0.01))
    parts = Particles(pos=x, mass=1.0 / n, u=p / (gamma - 1.0), h=np.full(n, 1.0 / n))
    box = Box([0.0], [1.0], walls=True)
    return Scene(parts, box, gamma=gamma, name="woodward_colella", t_end=0.038)
