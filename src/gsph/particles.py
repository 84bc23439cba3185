"""Particles: a structure-of-arrays container of float64 fields in code units."""
from types import SimpleNamespace

import numpy as np

from .units import UnitSystem, _check_real, _unmasked

__all__ = ["Particles", "first_duplicate"]

_KINDS = {"pos": "length", "vel": "velocity", "mass": "mass", "u": "specific_energy",
          "h": "length"}


def _first_bad(mask):
    return int(np.flatnonzero(mask)[0])


def first_duplicate(values):
    """Indices (i, j), i < j, of two equal rows of ``values`` (shape (N,) or (N, d)), or
    None if all rows differ.

    Examples
    --------
    >>> first_duplicate(np.array([[0.0, 1.0], [0.5, 1.0], [0.0, 1.0]]))
    (0, 2)
    >>> first_duplicate([3, 1, 2]) is None
    True
    """
    rows = np.asarray(values).reshape(len(values), -1)
    order = np.lexsort(rows.T[::-1])
    ranked = rows[order]
    same = np.flatnonzero((ranked[1:] == ranked[:-1]).all(axis=1))
    if same.size == 0:
        return None
    k = same[0]
    return int(order[k]), int(order[k + 1])


def _mean_molecular_weight(mu, units):
    """The mean molecular weight ``mu`` as a float: a finite real number > 0, given with a
    ``units`` system that has units (mu sets a temperature scale, which pure code units
    lack)."""
    if (hasattr(mu, "unit") or hasattr(mu, "units") or isinstance(mu, (bool, np.bool_, str))
            or np.ndim(mu) != 0 or np.iscomplexobj(mu)):
        raise TypeError(f"mu must be a real number (the mean molecular weight), got "
                        f"{mu!r}")
    value = float(mu)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"mu must be a finite number > 0, got {mu!r}")
    if units.dimensionless:
        raise ValueError("mu needs a unit system with units (gsph.UnitSystem): without "
                         "them there is no temperature scale")
    return value


def _as_ids(ids, n):
    """Particle ids as int64: integers, or floats with integral values (e.g. read back from
    a float column); ValueError for NaN, fractional or out-of-range values, TypeError for
    other kinds."""
    arr = np.asarray(_unmasked(ids, "ids"))
    if arr.shape != (n,):
        raise ValueError(f"ids must have shape ({n},), got {arr.shape}")
    if arr.dtype.kind == "f":
        with np.errstate(invalid="ignore"):
            bad = ~(np.isfinite(arr) & (arr == np.round(arr)) & (np.abs(arr) < 2.0**63))
        if bad.any():
            i = _first_bad(bad)
            raise ValueError(f"ids must be integers; ids[{i}] = {arr[i]} (give int64 ids, "
                             "or floats with integral values)")
    elif arr.dtype.kind == "u":
        if (arr > np.iinfo(np.int64).max).any():
            i = _first_bad(arr > np.iinfo(np.int64).max)
            raise ValueError(f"ids must fit in int64; ids[{i}] = {arr[i]}")
    elif arr.dtype.kind != "i":
        raise TypeError(f"ids must be integers, got {arr.dtype} values")
    arr = arr.astype(np.int64)
    dup = first_duplicate(arr)
    if dup is not None:
        raise ValueError(f"ids must be unique; particles {dup[0]} and {dup[1]} both have id "
                         f"{arr[dup[0]]}")
    return arr


class Particles:
    """Gas particles: positions, velocities, masses, specific internal energies, ids.

    Inputs are astropy Quantities or unyt arrays in any compatible units; they are
    converted once to float64 code units of ``units``. Bare numbers are accepted only in
    the dimensionless unit system (the default). Attribute access (``pos``, ``vel``,
    ``mass``, ``u``, ``h``) returns astropy Quantities; ``arrays`` holds the code-unit
    float64 arrays the solver uses.

    Parameters
    ----------
    pos : array_like or Quantity, shape (N,) or (N, d)
        Positions; d (1, 2 or 3) sets the dimension of the problem.
    mass : array_like or Quantity
        Particle masses (> 0); a scalar applies to all particles.
    u : array_like or Quantity, optional
        Specific internal energy (> 0), e.g. in km^2/s^2. Give either ``u`` or
        ``temperature``.
    temperature : Quantity, optional
        Gas temperature (> 0, in K); needs ``mu`` and ``gamma``: u = k_B T / ((gamma - 1)
        mu m_H), with m_H the hydrogen atom mass (:data:`gsph.thermo.cooling.M_H`, as the
        snapshots' temperature and the cooling models use).
    mu : float, optional
        Mean molecular weight (e.g. 2.33 for molecular gas, 0.6 for ionised gas); kept as
        ``mu`` (also with ``u``), so that snapshots get a temperature. Needs a unit system
        with units.
    gamma : float, optional
        Adiabatic index used to convert the temperature (the Scene must use the same).
    vel : array_like or Quantity, optional
        Velocities, same shape as ``pos`` (default zero).
    h : array_like or Quantity, optional
        Initial smoothing lengths (> 0; Gaussian width); by default found from the density.
    ids : array_like of int, optional
        Unique particle identifiers (default 0 .. N-1); floats are accepted only where
        they hold integral values (3.0, not 3.5 or NaN).
    units : gsph.UnitSystem, optional
        Code units (default: dimensionless).

    Raises
    ------
    ValueError
        For NaN or inf, non-positive mass, energy or h, mismatched shapes, no particles,
        two particles at one position, duplicate or non-integral ids, masked elements,
        bare numbers with a dimensional unit system or incompatible units; the message
        names the field and the first bad index.
    TypeError
        For complex or bool values (never cast to float).

    Examples
    --------
    >>> p = Particles(pos=[0.1, 0.2, 0.3], mass=1.0, u=1.0)
    >>> p.n, p.dim, p.arrays.pos.shape
    (3, 1, (3, 3))
    """

    def __init__(self, pos, mass, u=None, vel=None, h=None, ids=None, units=None,
                 temperature=None, mu=None, gamma=None):
        units = UnitSystem() if units is None else units
        if not isinstance(units, UnitSystem):
            raise TypeError(f"units must be a gsph.UnitSystem, got {type(units).__name__}")
        self.units = units
        pos = self._convert("pos", pos)
        if pos.ndim == 1:
            pos = pos[:, None]
        if pos.ndim != 2 or not 1 <= pos.shape[1] <= 3:
            raise ValueError(f"pos must have shape (N,) or (N, d) with d in 1..3, got {pos.shape}")
        n, dim = pos.shape
        if n == 0:
            raise ValueError("a simulation needs at least one particle; pos is empty")
        dup = first_duplicate(pos)
        if dup is not None:
            raise ValueError(f"particles {dup[0]} and {dup[1]} are both at "
                             f"{pos[dup[0]].tolist()}; give every particle its own position "
                             "(or merge the two into one of their total mass)")
        self.n = n
        self.dim = dim
        a = SimpleNamespace(pos=np.zeros((n, 3)), vel=np.zeros((n, 3)))
        a.pos[:, :dim] = pos
        if vel is not None:
            vel = self._convert("vel", vel)
            vel = vel[:, None] if vel.ndim == 1 else vel
            if vel.shape != (n, dim):
                raise ValueError(f"vel must have the shape of pos {(n, dim)}, got {vel.shape}")
            a.vel[:, :dim] = vel
        a.mass = self._positive("mass", mass)
        self.mu = None if mu is None else _mean_molecular_weight(mu, units)
        self.gamma = None
        if (u is None) == (temperature is None):
            raise ValueError("give either u (specific internal energy) or temperature")
        if temperature is not None:
            u = self._energy_from_temperature(temperature, mu, gamma)
            self.gamma = float(gamma)
        a.u = self._positive("u", u)
        a.h = None if h is None else self._positive("h", h)
        a.ids = np.arange(n, dtype=np.int64) if ids is None else _as_ids(ids, n)
        self.arrays = a

    def _energy_from_temperature(self, temperature, mu, gamma):
        import astropy.constants as const
        import astropy.units as au

        from .thermo.cooling import M_H

        if mu is None or gamma is None:
            raise ValueError("temperature needs mu (mean molecular weight) and gamma")
        if not (float(mu) > 0 and float(gamma) > 1):
            raise ValueError(f"need mu > 0 and gamma > 1, got mu={mu!r}, gamma={gamma!r}")
        if not hasattr(temperature, "unit"):
            raise ValueError("temperature must be an astropy Quantity in K")
        temperature = _unmasked(temperature, "temperature")
        _check_real(temperature.value, "temperature")
        t = np.asarray(temperature.to_value(au.K, equivalencies=au.temperature()), dtype=float)
        if t.size and (not np.all(np.isfinite(t)) or np.any(t <= 0)):
            bad = ~(np.isfinite(np.atleast_1d(t)) & (np.atleast_1d(t) > 0))
            raise ValueError(f"temperature must be positive and finite (first bad index "
                             f"{_first_bad(bad)})")
        eps = const.k_B * t * au.K / ((float(gamma) - 1.0) * float(mu) * (M_H * au.g))
        if self.units.dimensionless:
            raise ValueError("temperature needs a unit system with units (gsph.UnitSystem)")
        return eps.to(au.km**2 / au.s**2)

    @classmethod
    def from_arrays(cls, pos, vel, mass, u, h, ids, dim, units=None):
        """Particles from code-unit arrays (``pos``, ``vel`` of shape (N, 3)), taken as they
        are, bit for bit (used by restarts)."""
        units = UnitSystem() if units is None else units
        parts = cls(pos=np.asarray(pos)[:, :dim], mass=np.asarray(mass), u=np.asarray(u),
                    vel=np.asarray(vel)[:, :dim], h=h, ids=ids)
        parts.units = units
        return parts

    def _convert(self, name, value):
        arr = self.units.to_code(value, _KINDS[name], dim=3, name=name)
        if arr.size and not np.all(np.isfinite(arr)):
            rows = ~np.isfinite(arr.reshape(len(arr), -1)).all(axis=1) if arr.ndim else [True]
            raise ValueError(f"{name} contains NaN or inf (first bad index {_first_bad(rows)})")
        return arr

    def _positive(self, name, value):
        arr = self._convert(name, value)
        arr = np.full(self.n, float(arr)) if arr.ndim == 0 else arr
        if arr.shape != (self.n,):
            raise ValueError(f"{name} must be a number or have shape ({self.n},), got {arr.shape}")
        if np.any(arr <= 0):
            i = _first_bad(arr <= 0)
            raise ValueError(f"{name} must be positive; {name}[{i}] = {arr[i]!r}")
        return arr

    def _quantity(self, name):
        arr = getattr(self.arrays, name)
        if arr is None:
            return None
        if arr.ndim == 2:
            arr = arr[:, :self.dim]
        return self.units.to_quantity(arr, _KINDS[name])

    pos = property(lambda self: self._quantity("pos"), doc="Positions (Quantity, (N, d)).")
    vel = property(lambda self: self._quantity("vel"), doc="Velocities (Quantity, (N, d)).")
    mass = property(lambda self: self._quantity("mass"), doc="Masses (Quantity).")
    u = property(lambda self: self._quantity("u"), doc="Specific internal energy (Quantity).")
    h = property(lambda self: self._quantity("h"), doc="Initial smoothing lengths or None.")

    @property
    def ids(self):
        """Particle identifiers (int64)."""
        return self.arrays.ids

    def to_unyt(self, name):
        """A field as a ``unyt_array`` (for yt pipelines)."""
        arr = getattr(self.arrays, name)
        return self.units.to_unyt(arr[:, :self.dim] if arr.ndim == 2 else arr, _KINDS[name])

    def __len__(self):
        return self.n

    def __repr__(self):
        return f"Particles(n={self.n}, dim={self.dim}, units={self.units!r})"
