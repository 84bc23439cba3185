"""Hostile input (issue 17, items 7 and 9): every case is refused with a message that names
what is wrong, or accepted exactly (never truncated, cast or unmasked silently)."""
import math

import astropy.units as u
import numpy as np
import pytest
from astropy.utils.masked import Masked

import gsph
from gsph.hydro import Godunov, StandardSPH
from gsph.particles import first_duplicate

PC = dict(mass=u.Msun, time=u.Myr)


@pytest.mark.parametrize("kwargs, message", [
    (dict(length=-1 * u.pc, **PC), "length must be a positive, finite length"),
    (dict(length=0 * u.pc, **PC), "length must be a positive"),
    (dict(length=math.nan * u.pc, **PC), "length must be a positive"),
    (dict(length=math.inf * u.pc, **PC), "length must be a positive"),
    (dict(length=u.pc, mass=-2 * u.Msun, time=u.Myr), "mass must be a positive"),
    (dict(length=u.pc, mass=u.Msun, time="-1 Myr"), "time must be a positive"),
])
def test_non_positive_unit_scales(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gsph.UnitSystem(**kwargs)


def test_non_positive_unit_scales_in_from_G():
    with pytest.raises(ValueError, match="length must be a positive"):
        gsph.UnitSystem.from_G(length=-1 * u.kpc, mass=1e10 * u.Msun)
    assert gsph.UnitSystem(length=2 * u.pc, **PC).G > 0


@pytest.mark.parametrize("kwargs, message", [
    (dict(order=True), r"order must be 1 or 2 \(an int\), got True"),
    (dict(order=False), "order must be 1 or 2"),
    (dict(order=2.0), "order must be 1 or 2"),
    (dict(order=1.5), "order must be 1 or 2"),
    (dict(order="2"), "order must be 1 or 2"),
    (dict(cfl=True), r"cfl must be a finite number in \(0.0, 1.0\], got True"),
    (dict(cfl=math.nan), "cfl must be a finite number"),
    (dict(cfl="0.5"), "cfl must be a finite number"),
    (dict(eta=math.inf), r"eta must be a finite number in \(0.0, inf\)"),
    (dict(eta=False), "eta must be"),
    (dict(c_smooth=math.nan), "c_smooth must be"),
    (dict(c_shock=math.inf), "c_shock must be"),
    (dict(interpolation=["cubic"]), r"unknown interpolation \['cubic'\]; choose one of"),
    (dict(limiter=None), "unknown limiter None"),
    (dict(predictor=1), "unknown predictor 1"),
    (dict(riemann=["exact"]), "unknown Riemann solver"),
])
def test_type_sloppy_godunov_options(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Godunov(**kwargs)


@pytest.mark.parametrize("kwargs, message", [
    (dict(alpha=math.nan), "alpha must be a finite number in \\[0.0, inf\\)"),
    (dict(beta=math.inf), "beta must be"),
    (dict(alpha=True), "alpha must be"),
    (dict(switch=True), "unknown viscosity switch True"),
    (dict(switch="Balsara"), "unknown viscosity switch 'Balsara'; choose one of"),
    (dict(cfl=np.nan), "cfl must be"),
])
def test_type_sloppy_standard_sph_options(kwargs, message):
    with pytest.raises(ValueError, match=message):
        StandardSPH(**kwargs)


def test_exact_integer_options_are_kept():
    assert Godunov(order=np.int64(1)).config() == Godunov(order=1).config()
    assert Godunov(cfl=np.float64(0.25)).cfl == 0.25


@pytest.mark.parametrize("cfg, message", [
    (dict(scheme="godunov", order=1), r"missing \[.*'q_max'\]"),
    (dict(Godunov().config(), ordr=1), r"unknown \['ordr'\]"),
    (dict(Godunov().config(), kernel="wendland"), "kernel must be 'gaussian'"),
])
def test_bad_scheme_configs(cfg, message):
    with pytest.raises(ValueError, match=message):
        gsph.hydro.from_config(cfg)


GOOD = dict(pos=[0.1, 0.2, 0.3], mass=1.0, u=1.0)


@pytest.mark.parametrize("ids, error, message", [
    ([0, 1.5, 2], ValueError, r"ids must be integers; ids\[1\] = 1.5"),
    ([0, np.nan, 2], ValueError, r"ids\[1\] = nan"),
    ([0, 1, np.inf], ValueError, r"ids\[2\] = inf"),
    ([0, 1, 1e30], ValueError, r"ids\[2\]"),
    ([0, 1, -2.0**63], ValueError, r"ids\[2\]"),
    (np.array([0, 1, 2**63], dtype=np.uint64), ValueError, "fit in int64"),
    (["a", "b", "c"], TypeError, "ids must be integers"),
    ([True, False, True], TypeError, "ids must be integers"),
    ([0, 1j, 2], TypeError, "ids must be integers"),
    ([0, 7, 7], ValueError, "ids must be unique; particles 1 and 2 both have id 7"),
    (np.ma.array([0, 1, 2], mask=[0, 1, 0]), ValueError, "ids is a masked array with element 1"),
])
def test_bad_ids(ids, error, message):
    with pytest.raises(error, match=message):
        gsph.Particles(ids=ids, **GOOD)


def test_integral_float_ids_are_kept_exactly():
    parts = gsph.Particles(ids=[7.0, 3.0, 5.0], **GOOD)
    assert parts.ids.dtype == np.int64 and parts.ids.tolist() == [7, 3, 5]


@pytest.mark.parametrize("field, value", [
    ("pos", [0.1, 0.2 + 1e-3j, 0.3]),
    ("vel", np.array([0.0, 1.0, 2.0]) * (1 + 1j)),
    ("mass", [1.0 + 0j, 1.0, 1.0]),
    ("u", 1.0 + 2j),
    ("h", np.full(3, 0.1, dtype=complex)),
    ("mass", [True, True, True]),
])
def test_complex_and_bool_fields_are_refused(field, value):
    with pytest.raises(TypeError, match=f"{field} must be"):
        gsph.Particles(**dict(GOOD, **{field: value}))


def test_complex_quantities_are_refused_in_any_unit_system():
    us = gsph.UnitSystem(length=u.pc, **PC)
    with pytest.raises(TypeError, match="pos must be real, got complex"):
        gsph.Particles(pos=[0.1, 0.2j] * u.pc, mass=1 * u.Msun, u=1 * u.km**2 / u.s**2,
                       units=us)
    with pytest.raises(TypeError, match="temperature must be real"):
        gsph.Particles(pos=[0.1, 0.2] * u.pc, mass=1 * u.Msun, temperature=[10, 10j] * u.K,
                       mu=2.33, gamma=5 / 3, units=us)


@pytest.mark.parametrize("field, value, index", [
    ("pos", np.ma.array([0.1, 0.2, 0.3], mask=[0, 0, 1]), 2),
    ("mass", np.ma.array([1.0, 1.0, 1.0], mask=[1, 0, 0]), 0),
    ("u", Masked([1.0, 1.0, 1.0], mask=[False, True, False]), 1),
    ("vel", np.ma.array([[0.0], [1.0], [2.0]], mask=[[0], [0], [1]]), 2),
])
def test_masked_elements_are_refused(field, value, index):
    with pytest.raises(ValueError, match=f"{field} is a masked array with element {index}"):
        gsph.Particles(**dict(GOOD, **{field: value}))


def test_masked_arrays_without_masked_elements_are_their_data():
    plain = gsph.Particles(**GOOD)
    masked = gsph.Particles(pos=np.ma.array(GOOD["pos"]), mass=Masked(np.ones(3)),
                            u=np.ma.array([1.0, 1.0, 1.0], mask=False))
    for name in ("pos", "mass", "u"):
        assert np.array_equal(getattr(masked.arrays, name), getattr(plain.arrays, name))


@pytest.mark.parametrize("pos, pair", [
    ([0.1, 0.5, 0.1], "particles 0 and 2 are both at \\[0.1\\]"),
    ([[0.0, 0.5], [0.2, 0.5], [0.3, 0.1], [0.2, 0.5]], "particles 1 and 3 are both at"),
    ([[0.0, 0.0, 0.0], [-0.0, 0.0, 0.0]], "particles 0 and 1"),
])
def test_duplicate_positions_name_both_particles(pos, pair):
    with pytest.raises(ValueError, match=pair):
        gsph.Particles(pos=pos, mass=1.0, u=1.0)


def test_first_duplicate():
    assert first_duplicate(np.array([[0.0, 1.0], [0.0, 2.0]])) is None
    assert first_duplicate(np.array([5, 3, 9, 3, 5])) == (1, 3)
    assert first_duplicate(np.zeros((1, 3))) is None


@pytest.mark.parametrize("dim", [1, 2])
def test_huge_density_ratio_tube_says_what_n_it_needs(dim):
    with pytest.raises(ValueError, match=r"gets no particle .* raise n to at least about"):
        gsph.problems.shock_tube(dict(rho=1.0, p=1.0), dict(rho=1e-6, p=1e-6), n=64, dim=dim)
    s = gsph.problems.shock_tube(dict(rho=1.0, p=1.0), dict(rho=1e-2, p=1e-2), n=64)
    assert s.particles.n == 64 + 1
