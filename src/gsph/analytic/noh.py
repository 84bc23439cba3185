"""The Noh (1987, J. Comput. Phys. 72, 78) implosion: cold gas falling onto the centre at
speed v0; a shock moves out at r_s = (gamma - 1) v0 t / 2, behind it the gas is at rest with
rho = rho0 ((gamma + 1)/(gamma - 1))^d and specific energy v0^2 / 2; ahead of it
rho = rho0 (1 + v0 t / r)^(d - 1), v = -v0, p = 0."""
import math

import numpy as np

__all__ = ["noh"]


def noh(r, t, dim, gamma=5.0 / 3.0, rho0=1.0, v0=1.0):
    """Density, radial velocity, pressure and specific energy at radii ``r``, time ``t``.

    Examples
    --------
    >>> s = noh([0.1, 0.5], t=0.6, dim=2)
    >>> s["rho"].round(3).tolist(), round(s["r_shock"], 3)
    ([16.0, 2.2], 0.2)
    """
    if dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")
    if not (gamma > 1 and t >= 0 and rho0 > 0 and v0 > 0):
        raise ValueError("need gamma > 1, t >= 0, rho0 > 0 and v0 > 0")
    r = np.abs(np.asarray(r, dtype=float))
    rs = 0.5 * (gamma - 1.0) * v0 * t
    inside = r < rs
    with np.errstate(divide="ignore"):
        rho = np.where(inside, rho0 * ((gamma + 1.0) / (gamma - 1.0)) ** dim,
                       rho0 * (1.0 + v0 * t / np.where(r > 0, r, math.inf)) ** (dim - 1))
    v = np.where(inside, 0.0, -v0)
    e = np.where(inside, 0.5 * v0 * v0, 0.0)
    p = (gamma - 1.0) * rho * e
    return {"rho": rho, "v": v, "p": p, "u": e, "r_shock": rs}
