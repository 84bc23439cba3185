"""Particles: a structure-of-arrays container of float64 fields in code units."""
import numpy as np

__all__ = ["Particles"]


def _first_bad(mask):
    return int(np.flatnonzero(mask)[0])


def _as_array(name, value):
    if value is None:
        return None
    if hasattr(value, "unit") or hasattr(value, "units"):
        raise TypeError(f"{name}: this version takes plain numbers in code units; "
                        "strip the units first (e.g. quantity.to_value(unit))")
    arr = np.array(value, dtype=float)
    if arr.size and not np.all(np.isfinite(arr)):
        flat = ~np.isfinite(arr.reshape(len(arr), -1)).all(axis=1) if arr.ndim else [0]
        raise ValueError(f"{name} contains NaN or inf (first bad index {_first_bad(flat)})")
    return arr


class Particles:
    """Gas particles in code units.

    Parameters
    ----------
    pos : array_like, shape (N,) or (N, d)
        Positions; d (1, 2 or 3) sets the dimension of the problem.
    mass : array_like or float
        Particle masses (> 0).
    u : array_like or float
        Specific internal energy (> 0).
    vel : array_like, optional
        Velocities, same shape as ``pos`` (default zero).
    h : array_like, optional
        Initial smoothing lengths (> 0); by default they are found from the density.
    ids : array_like of int, optional
        Particle identifiers (default 0 .. N-1).

    Examples
    --------
    >>> p = Particles(pos=[0.1, 0.2, 0.3], mass=1.0, u=1.0)
    >>> p.n, p.dim, p.pos.shape
    (3, 1, (3, 3))
    """

    def __init__(self, pos, mass, u, vel=None, h=None, ids=None):
        pos = _as_array("pos", pos)
        if pos.ndim == 1:
            pos = pos[:, None]
        if pos.ndim != 2 or not 1 <= pos.shape[1] <= 3:
            raise ValueError(f"pos must have shape (N,) or (N, d) with d in 1..3, got {pos.shape}")
        n, dim = pos.shape
        if n == 0:
            raise ValueError("a simulation needs at least one particle; pos is empty")
        self.n = n
        self.dim = dim
        self.pos = np.zeros((n, 3))
        self.pos[:, :dim] = pos
        self.vel = np.zeros((n, 3))
        if vel is not None:
            vel = _as_array("vel", vel)
            vel = vel[:, None] if vel.ndim == 1 else vel
            if vel.shape != (n, dim):
                raise ValueError(f"vel must have the shape of pos {(n, dim)}, got {vel.shape}")
            self.vel[:, :dim] = vel
        self.mass = self._positive("mass", mass)
        self.u = self._positive("u", u)
        self.h = None if h is None else self._positive("h", h)
        self.ids = np.arange(n, dtype=np.int64) if ids is None else np.asarray(ids, np.int64)
        if self.ids.shape != (n,):
            raise ValueError(f"ids must have shape ({n},), got {self.ids.shape}")
        if len(np.unique(self.ids)) != n:
            raise ValueError("ids must be unique")

    def _positive(self, name, value):
        arr = _as_array(name, value)
        arr = np.broadcast_to(arr, (self.n,)).copy() if arr.ndim == 0 else arr
        if arr.shape != (self.n,):
            raise ValueError(f"{name} must be a number or have shape ({self.n},), got {arr.shape}")
        if np.any(arr <= 0):
            i = _first_bad(arr <= 0)
            raise ValueError(f"{name} must be positive; {name}[{i}] = {arr[i]!r}")
        return arr

    def __len__(self):
        return self.n

    def __repr__(self):
        return f"Particles(n={self.n}, dim={self.dim})"
