"""Code units: conversion between astropy/unyt quantities and the float64 the kernels use.

A unit system fixes the code units of length, mass and time; every other unit follows
from them (velocity L/T, specific energy L^2/T^2, density M/L^d, pressure M L^(2-d)/T^2
in d dimensions) and the gravitational constant in code units follows from CODATA G.

Module options with a dimension (a cooling time, a softening, the box) are checked by
:func:`check_option` when made and converted by :meth:`UnitSystem.option_to_code` when a
simulation binds them. Outputs write times in a named unit (:attr:`UnitSystem.time_unit`:
Myr rather than "pc s / km"), and :func:`quantity` turns any output variable into an
astropy Quantity or unyt array.
"""
import math

import astropy.constants as const
import astropy.units as u
import numpy as np
from astropy.utils.masked import Masked

__all__ = ["UnitSystem", "QUANTITY_EXPONENTS", "TIME_UNITS", "quantity", "has_units"]

#: The named units a time is read in (:attr:`UnitSystem.time_unit` picks the nearest).
TIME_UNITS = (u.s, u.h, u.day, u.yr, u.kyr, u.Myr, u.Gyr)


def QUANTITY_EXPONENTS(kind, dim=3):
    """Exponents (L, M, T) of a named quantity kind in ``dim`` dimensions.

    Kinds: length, mass, time, velocity, acceleration, specific_energy, energy, momentum,
    density (M L^-dim), pressure (M L^(2-dim) T^-2: force per unit "area" in dim
    dimensions) and dimensionless.

    Examples
    --------
    >>> QUANTITY_EXPONENTS("density", dim=2)
    (-2, 1, 0)
    """
    table = {
        "length": (1, 0, 0), "mass": (0, 1, 0), "time": (0, 0, 1),
        "velocity": (1, 0, -1), "acceleration": (1, 0, -2),
        "specific_energy": (2, 0, -2), "energy": (2, 1, -2),
        "momentum": (1, 1, -1),
        "density": (-dim, 1, 0), "pressure": (2 - dim, 1, -2),
        "dimensionless": (0, 0, 0),
    }
    try:
        return table[kind]
    except KeyError:
        raise ValueError(f"unknown quantity kind {kind!r}; known: {sorted(table)}") from None


def has_units(value):
    """Whether ``value`` carries units: an astropy Quantity or a unyt array."""
    return isinstance(value, u.Quantity) or (hasattr(value, "units")
                                             and hasattr(value, "to_value"))


def _astropy(value):
    """``value`` as an astropy Quantity if it is a unyt array; anything else as it is."""
    if hasattr(value, "units") and not isinstance(value, u.Quantity):
        return u.Quantity(np.asarray(value.to_value()), str(value.units))
    return value


def _exponents(kind, dim):
    """(L, M, T) exponents of a quantity kind, or ``kind`` itself if it is such a tuple."""
    return tuple(kind) if isinstance(kind, tuple) else QUANTITY_EXPONENTS(kind, dim)


def check_option(value, name, kind, allow_zero=False, dim=3):
    """Validate a constructor option with a physical dimension, before any unit system.

    ``value`` is a real number (code units, resolved by :meth:`UnitSystem.option_to_code`)
    or a scalar astropy Quantity or unyt quantity of the dimension of ``kind`` (a kind of
    :func:`QUANTITY_EXPONENTS`, or None to leave the dimension to the binding). Returns a
    float or an astropy Quantity; ValueError for a wrong dimension, a negative value (zero
    with ``allow_zero``) or a non-finite one, TypeError for anything but a number.

    Examples
    --------
    >>> import astropy.units as u
    >>> check_option(2 * u.Myr, "tau", "time")
    <Quantity 2. Myr>
    >>> check_option(2 * u.pc, "tau", "time")
    Traceback (most recent call last):
    ...
    ValueError: tau must be a time (e.g. in s or Myr), got 2.0 pc (length)
    """
    if has_units(value):
        value = _astropy(value)
        if not value.isscalar:
            raise ValueError(f"{name} must be a single value, got an array {value}")
        _check_real(value.value, name)
        if kind is not None:
            el, em, et = _exponents(kind, dim)
            si = u.m**el * u.kg**em * u.s**et
            if not value.unit.is_equivalent(si):
                example = "s or Myr" if kind == "time" else si
                raise ValueError(f"{name} must be {_a(kind)} (e.g. in {example}), got {value} "
                                 f"({value.unit.physical_type})")
        number = float(value.value)
    else:
        bad = TypeError(f"{name} must be a real number or a Quantity, got {value!r}")
        if (isinstance(value, (bool, np.bool_, str, bytes)) or np.ndim(value) != 0
                or np.iscomplexobj(value)):
            raise bad
        try:
            number = value = float(value)
        except (TypeError, ValueError):
            raise bad from None
    if not math.isfinite(number) or number < 0 or (number == 0 and not allow_zero):
        sign = "non-negative" if allow_zero else "positive"
        what = kind if isinstance(kind, str) else "value"
        raise ValueError(f"{name} must be a {sign} {what} (finite, {'>=' if allow_zero else '>'} "
                         f"0), got {value}")
    return value


def _a(kind):
    """'a time', 'a specific_energy' (a kind), or 'a quantity' for (L, M, T) exponents."""
    return f"a {kind}" if isinstance(kind, str) else "a quantity"


def kelvin(value, name, allow_zero=False):
    """A temperature option in K: a number (taken as K) or a Quantity of temperature (K,
    deg_C, ...); ValueError for another dimension or a value not finite and > 0 (>= 0
    with ``allow_zero``)."""
    if has_units(value):
        value = _astropy(value)
        try:
            value = value.to(u.K, equivalencies=u.temperature())
        except u.UnitConversionError:
            raise ValueError(f"{name} must be a temperature (e.g. in K), got {value} "
                             f"({value.unit.physical_type})") from None
    value = check_option(value, name, None, allow_zero=allow_zero)
    return float(value.value if has_units(value) else value)


def option_config(value):
    """A JSON-ready form of an option: a number as it is, a Quantity as {"value", "unit"}
    (with "scale" where the unit is a scaled one, which astropy prints rounded), so that
    :func:`option_from_config` rebuilds the same Quantity bit for bit."""
    if not isinstance(value, u.Quantity):
        return value
    unit = value.unit
    out = {"value": float(value.value)}
    if unit.scale != 1.0:
        out["scale"] = float(unit.scale)
        unit = u.CompositeUnit(1.0, unit.bases, unit.powers)
    out["unit"] = unit.to_string()
    return out


def option_from_config(value):
    """Inverse of :func:`option_config`."""
    if not isinstance(value, dict):
        return value
    unit = u.Unit(value["unit"])
    if "scale" in value:
        unit = u.CompositeUnit(value["scale"], [unit], [1])
    return u.Quantity(value["value"], unit)


def _as_unit(value, name, physical_type):
    if value is None:
        return None
    given = value
    if isinstance(value, u.Quantity):
        if not value.isscalar:
            raise ValueError(f"{name} must be a scalar unit or quantity, got an array")
        ok = np.isfinite(value.value) and value.value > 0
        value = u.Unit(value.unit * value.value) if ok else None
    elif isinstance(value, str):
        try:
            value = u.Unit(value)
        except u.UnitScaleError:
            value = None
    elif not isinstance(value, u.UnitBase):
        try:  # unyt units and quantities
            value = u.Unit(str(value.units if hasattr(value, "units") else value))
        except (ValueError, TypeError):
            raise TypeError(f"{name} must be an astropy unit or quantity, got {value!r}") from None
    scale = None if value is None else value.decompose().scale
    if scale is None or not (math.isfinite(scale) and scale > 0):
        raise ValueError(f"{name} must be a positive, finite {physical_type} (a code unit), "
                         f"got {given}")
    if value.physical_type != physical_type:
        raise ValueError(f"{name} must be a {physical_type}, got {value} "
                         f"({value.physical_type})")
    return value


def _unmasked(value, name):
    """``value`` without its mask (numpy or astropy masked arrays); ValueError naming the
    first masked particle if any element is masked (a mask is never dropped silently)."""
    if not isinstance(value, (np.ma.MaskedArray, Masked)):
        return value
    mask = np.ma.getmaskarray(value) if isinstance(value, np.ma.MaskedArray) else value.mask
    if mask.any():
        i = int(np.argwhere(np.atleast_1d(mask))[0][0])
        raise ValueError(f"{name} is a masked array with element {i} masked; give every "
                         "value (fill or drop the masked ones)")
    return value.unmasked if hasattr(value, "unmasked") else np.ma.getdata(value)


def _check_real(values, name):
    """TypeError for complex or bool ``values`` (never cast to float silently)."""
    kind = np.asarray(values).dtype.kind
    if kind == "c":
        raise TypeError(f"{name} must be real, got complex values; give the real part "
                        "(np.real) if that is what you mean")
    if kind == "b":
        raise TypeError(f"{name} must be numbers, got bools")


class UnitSystem:
    """Code units of length, mass and time.

    Parameters
    ----------
    length, mass, time : astropy unit, Quantity, or str
        The code units, e.g. ``length=u.pc, mass=u.Msun, time=u.Myr`` (positive and
        finite: ``-1 * u.pc`` raises ValueError). All three, or none for the dimensionless
        system (``UnitSystem()``), where bare numbers are accepted.

    Examples
    --------
    >>> import astropy.units as u
    >>> us = UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)
    >>> round(float(us.G), 5)
    0.0045
    >>> float(us.to_code(1.0 * u.km / u.s, "velocity"))  # doctest: +ELLIPSIS
    1.0227...
    """

    def __init__(self, length=None, mass=None, time=None):
        given = [v is not None for v in (length, mass, time)]
        if any(given) and not all(given):
            raise ValueError("give all of length, mass and time, or none for a dimensionless "
                             "system (UnitSystem.from_G builds one from two with G = 1)")
        self.length = _as_unit(length, "length", "length")
        self.mass = _as_unit(mass, "mass", "mass")
        self.time = _as_unit(time, "time", "time")

    @classmethod
    def from_G(cls, length=None, mass=None, time=None, velocity=None):
        """A system with G = 1 from two of length, mass, time and velocity.

        Examples
        --------
        >>> import astropy.units as u
        >>> us = UnitSystem.from_G(length=u.kpc, mass=1e10 * u.Msun)
        >>> round(float(us.G), 12)
        1.0
        """
        G = const.G.cgs.value
        vals = {k: v for k, v in dict(length=length, mass=mass, time=time,
                                      velocity=velocity).items() if v is not None}
        if len(vals) != 2:
            raise ValueError(f"from_G needs exactly two of length, mass, time, velocity; "
                             f"got {sorted(vals)}")
        cgs = {}
        for k, v in vals.items():
            ptype = "speed" if k == "velocity" else k
            cgs[k] = _as_unit(v, k, ptype).to({"length": u.cm, "mass": u.g, "time": u.s,
                                                "velocity": u.cm / u.s}[k])
        L, M, T = cgs.get("length"), cgs.get("mass"), cgs.get("time")
        V = cgs.get("velocity")
        # G M T^2 / L^3 = 1 with L = V T where a velocity is given
        if L is not None and M is not None:
            T = math.sqrt(L**3 / (G * M))
        elif L is not None and T is not None:
            M = L**3 / (G * T**2)
        elif M is not None and T is not None:
            L = (G * M * T**2) ** (1.0 / 3.0)
        elif V is not None and L is not None:
            T = L / V
            M = L**3 / (G * T**2)
        elif V is not None and M is not None:
            L = G * M / V**2
            T = L / V
        else:  # velocity and time
            L = V * T
            M = L**3 / (G * T**2)
        return cls(length=L * u.cm, mass=M * u.g, time=T * u.s)

    @property
    def dimensionless(self):
        """True for the unit-free system of test problems."""
        return self.length is None

    @property
    def G(self):
        """Gravitational constant in code units (1 in the dimensionless system)."""
        if self.dimensionless:
            return 1.0
        return float((const.G * self.mass * self.time**2 / self.length**3).decompose())

    def cgs_factors(self):
        """(U_L, U_M, U_t): the code units in cm, g and s (1, 1, 1 when dimensionless)."""
        if self.dimensionless:
            return 1.0, 1.0, 1.0
        return (self.length.to(u.cm), self.mass.to(u.g), self.time.to(u.s))

    def unit(self, kind, dim=3):
        """The astropy unit of a quantity kind (or (L, M, T) exponents) in this system
        (dimensionless if unit-free)."""
        el, em, et = _exponents(kind, dim)
        if self.dimensionless:
            return u.dimensionless_unscaled
        return self.length**el * self.mass**em * self.time**et

    @property
    def time_unit(self):
        """The named unit the code time is read in: the code unit of time itself if it
        has a name (s, d, yr, Myr, ...), else the one of :data:`TIME_UNITS` nearest to it
        in log (Myr for pc / (km/s) = 0.978 Myr); dimensionless when unit-free."""
        if self.dimensionless:
            return u.dimensionless_unscaled
        if isinstance(self.time, u.NamedUnit):
            return self.time
        seconds = self.time.to(u.s)
        return min(TIME_UNITS, key=lambda t: abs(math.log(seconds / t.to(u.s))))

    def time_quantity(self, t):
        """Code-unit time(s) ``t`` as an astropy Quantity in :attr:`time_unit`.

        Examples
        --------
        >>> import astropy.units as u
        >>> UnitSystem(length=u.pc, mass=u.Msun, time=u.pc / (u.km / u.s)).time_quantity(1.0)
        <Quantity 0.97779222 Myr>
        """
        return self.to_quantity(t, "time").to(self.time_unit)

    def unit_string(self, kind, dim=3):
        """The unit as a string astropy can parse ('' when dimensionless).

        Times read in :attr:`time_unit`: "Myr", or a multiple of it such as
        "0.9777922216807892 Myr" where the code unit of time has no name (pc / (km/s)).
        """
        unit = self.unit(kind, dim)
        if unit == u.dimensionless_unscaled:
            return ""
        if kind == "time":
            scale = float(self.time.to(self.time_unit))
            name = self.time_unit.to_string()
            return name if scale == 1.0 else f"{scale!r} {name}"
        return unit.to_string()

    def to_code(self, value, kind, dim=3, name=None):
        """Strip units: a Quantity or unyt array -> float64 ndarray in code units.

        A bare number is accepted only in the dimensionless system. Complex or bool values
        raise TypeError, a masked array with a masked element ValueError.
        """
        name = name or kind
        if value is None:
            return None
        value = _astropy(_unmasked(value, name))
        _check_real(value.value if isinstance(value, u.Quantity) else value, name)
        if isinstance(value, u.Quantity):
            if self.dimensionless:
                if value.unit.physical_type == "dimensionless":
                    return np.asarray(value.to_value(u.dimensionless_unscaled), dtype=float)
                raise ValueError(f"{name} has units ({value.unit}) but the unit system is "
                                 "dimensionless; give gsph.Particles a units=gsph.UnitSystem(...)")
            target = self.unit(kind, dim)
            try:
                return np.asarray(value.to_value(target), dtype=float)
            except u.UnitConversionError:
                raise ValueError(f"{name} must be {_a(kind)} (convertible to {target}), "
                                 f"got {value.unit}") from None
        if not self.dimensionless:
            example = self.time_unit if kind == "time" else self.unit(kind, dim)
            raise ValueError(f"{name} is a bare number but the particles have units ({self!r}): "
                             f"give it as a Quantity, e.g. in {example}")
        return np.asarray(value, dtype=float)

    def option_to_code(self, value, kind, name, dim=3):
        """A module option (a number or Quantity from :func:`check_option`) as a float in
        code units: Quantities converted, bare numbers taken as code units in the
        dimensionless system and refused (ValueError) in one with units, zero excepted (it
        is zero in every unit); ``None`` stays None.

        Examples
        --------
        >>> import astropy.units as u
        >>> UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr).option_to_code(2 * u.kyr,
        ...                                                                 "time", "tau")
        0.002
        >>> UnitSystem().option_to_code(2.0, "time", "tau")
        2.0
        """
        if value is None:
            return None
        if not has_units(value) and value == 0:
            return 0.0
        return float(self.to_code(value, kind, dim, name=name))

    def to_quantity(self, array, kind, dim=3):
        """Attach units: code-unit array -> astropy Quantity."""
        return u.Quantity(np.asarray(array), self.unit(kind, dim), copy=False)

    def to_unyt(self, array, kind, dim=3):
        """Code-unit array -> unyt_array in cgs (for yt pipelines; '' when dimensionless)."""
        import unyt

        if self.dimensionless:
            return unyt.unyt_array(np.asarray(array, dtype=float), "")
        el, em, et = QUANTITY_EXPONENTS(kind, dim)
        ul, um, ut = self.cgs_factors()
        factor = ul**el * um**em * ut**et
        unit = "*".join(f"{b}**{e}" for b, e in (("cm", el), ("g", em), ("s", et)) if e) or ""
        return unyt.unyt_array(np.asarray(array, dtype=float) * factor, unit)

    def config(self):
        """Plain description (for snapshots and checkpoints): cgs values of the units."""
        if self.dimensionless:
            return {"dimensionless": True}
        ul, um, ut = self.cgs_factors()
        return {"dimensionless": False, "length_cm": float(ul), "mass_g": float(um),
                "time_s": float(ut)}

    @classmethod
    def from_config(cls, cfg):
        """Inverse of :meth:`config`."""
        if cfg.get("dimensionless", False):
            return cls()
        return cls(length=cfg["length_cm"] * u.cm, mass=cfg["mass_g"] * u.g,
                   time=cfg["time_s"] * u.s)

    def __eq__(self, other):
        return isinstance(other, UnitSystem) and self.config() == other.config()

    def __repr__(self):
        if self.dimensionless:
            return "UnitSystem(dimensionless)"
        return f"UnitSystem(length={self.length}, mass={self.mass}, time={self.time})"


def quantity(da, to="astropy"):
    """A snapshot or diagnostics variable with its units, in one call.

    Parameters
    ----------
    da : xarray.DataArray
        A variable of :meth:`gsph.Simulation.snapshot`, :meth:`~gsph.Simulation.diagnostics`
        or :func:`gsph.io.read` (or any DataArray whose ``units`` attribute astropy parses;
        '' is dimensionless).
    to : {"astropy", "unyt"}
        The kind of array returned.

    Returns
    -------
    astropy.units.Quantity or unyt.unyt_array
        The values in the variable's units (code units of the run), e.g. Msun / pc3, for
        astropy; in cgs for unyt (as :meth:`UnitSystem.to_unyt`: unyt's own Msun and pc
        differ from astropy's, which gsph uses, by up to 3e-6). Convert with ``.to(...)``.

    Examples
    --------
    >>> import gsph, astropy.units as u
    >>> ds = gsph.Simulation(gsph.problems.sod(n=20)).snapshot()
    >>> quantity(ds["rho"]).unit == u.dimensionless_unscaled
    True
    """
    import xarray as xr

    if to not in ("astropy", "unyt"):
        raise ValueError(f"to must be 'astropy' or 'unyt', got {to!r}")
    if not isinstance(da, xr.DataArray):
        raise TypeError(f"quantity() takes one variable (an xarray.DataArray such as "
                        f"ds['rho']), got {type(da).__name__}")
    if "units" not in da.attrs:
        raise ValueError(f"{da.name!r} has no 'units' attribute: gsph cannot tell its units")
    try:
        unit = u.Unit(da.attrs["units"] or u.dimensionless_unscaled)
    except ValueError as err:
        raise ValueError(f"the units {da.attrs['units']!r} of {da.name!r} are not a unit "
                         f"astropy reads: {err}") from None
    q = u.Quantity(np.asarray(da.values), unit)
    if to == "astropy":
        return q
    import unyt

    return unyt.unyt_array.from_astropy(q.cgs)  # .cgs folds a unit's scale into the values
