"""Unit systems, unit-aware particles and units in outputs."""
import astropy.constants as const
import astropy.units as u
import numpy as np
import pytest
import unyt

import gsph
from gsph.units import UnitSystem

PHYS = UnitSystem(length=u.pc, mass=u.Msun, time=u.pc / (u.km / u.s))


def test_G_in_code_units():
    us = UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)
    expected = (const.G * u.Msun * u.Myr**2 / u.pc**3).decompose().value
    assert us.G == pytest.approx(expected, rel=1e-14)
    for two in (dict(length=u.kpc, mass=1e10 * u.Msun), dict(length=u.pc, time=u.Myr),
                dict(mass=u.Msun, time=u.yr), dict(velocity=u.km / u.s, length=u.pc),
                dict(velocity=u.km / u.s, mass=u.Msun), dict(velocity=u.km / u.s, time=u.Myr)):
        assert UnitSystem.from_G(**two).G == pytest.approx(1.0, rel=1e-12), two
    with pytest.raises(ValueError, match="exactly two"):
        UnitSystem.from_G(length=u.pc)
    with pytest.raises(ValueError, match="give all of"):
        UnitSystem(length=u.pc)
    with pytest.raises(ValueError, match="must be a length"):
        UnitSystem(length=u.s, mass=u.g, time=u.s)


def test_conversions_round_trip_astropy_and_unyt():
    v = np.array([1.0, 2.5]) * u.m / u.s
    code = PHYS.to_code(v, "velocity")
    assert np.allclose(code, [1e-3, 2.5e-3], rtol=1e-15)
    back = PHYS.to_quantity(code, "velocity")
    assert np.allclose(back.to_value(u.m / u.s), v.value, rtol=1e-15)
    w = unyt.unyt_array([3.0, 4.0], "au")
    assert np.allclose(PHYS.to_code(w, "length"), (w.to_value("pc")), rtol=1e-14)
    assert str(PHYS.to_unyt(code, "velocity").units) != ""
    with pytest.raises(ValueError, match="must be a velocity"):
        PHYS.to_code(1.0 * u.kg, "velocity")
    assert UnitSystem.from_config(PHYS.config()) == PHYS


def test_bare_numbers_need_a_dimensionless_system():
    with pytest.raises(ValueError, match="pos is a bare number"):
        gsph.Particles(pos=[0.1, 0.2], mass=1 * u.Msun, u=1 * u.km**2 / u.s**2, units=PHYS)
    with pytest.raises(ValueError, match="mass has units"):
        gsph.Particles(pos=[0.1, 0.2], mass=1 * u.Msun, u=1.0)
    p = gsph.Particles(pos=[0.1, 0.2] * u.pc, mass=2e33 * u.g, u=1 * u.km**2 / u.s**2,
                       units=PHYS)
    assert p.mass.unit.is_equivalent(u.Msun)
    assert p.mass.to_value(u.g)[0] == pytest.approx(2e33, rel=1e-14)
    assert p.pos.shape == (2, 1)
    assert str(p.to_unyt("u").units) != ""


def _physical_sod(units_in):
    """The Sod tube of gsph.problems.sod, rebuilt from quantities in other units."""
    ref = gsph.problems.sod(n=100)
    a = ref.particles.arrays
    L, M, T = (1.0 * u.pc, 1.0 * u.Msun, 1.0 * u.pc / (u.km / u.s))
    lu, mu_, vu = units_in
    parts = gsph.Particles(pos=(a.pos[:, :1] * L).to(lu), vel=(a.vel[:, :1] * L / T).to(vu),
                           mass=(a.mass * M).to(mu_), u=(a.u * (L / T) ** 2).to(vu**2),
                           h=(a.h * L).to(lu), units=PHYS)
    box = gsph.Box(ref.box.lo[:1] * L, ref.box.hi[:1] * L, walls=True)
    return ref, gsph.Scene(parts, box, gamma=ref.gamma, name="sod", reference=ref.reference)


def test_sod_in_physical_units_matches_the_dimensionless_run():
    ref, phys = _physical_sod((u.pc, u.Msun, u.km / u.s))
    a, b = ref.particles.arrays, phys.particles.arrays
    for name in ("pos", "vel", "mass", "u", "h"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    runs = []
    for scene in (ref, phys):
        sim = gsph.Simulation(scene)
        sim.run(0.05 * (1.0 * u.pc / (u.km / u.s)) if scene is phys else 0.05, progress=False)
        runs.append(sim.snapshot())
    assert np.array_equal(runs[0]["rho"].values, runs[1]["rho"].values)
    assert runs[1]["rho"].attrs["units"] == "solMass / pc"  # 1D density: mass per length
    assert u.Unit(runs[1]["v"].attrs["units"]).is_equivalent(u.km / u.s)
    assert u.Unit(runs[1]["p"].attrs["units"]).is_equivalent(u.Msun * u.km**2 / u.s**2 / u.pc)
    # other input units convert to the same code values to round-off
    _, other = _physical_sod((u.au, u.kg, u.m / u.s))
    c = other.particles.arrays
    for name in ("pos", "vel", "mass", "u", "h"):
        assert np.allclose(getattr(c, name), getattr(a, name), rtol=1e-13, atol=0), name


def test_hdf5_unit_attributes(tmp_path):
    _, phys = _physical_sod((u.pc, u.Msun, u.km / u.s))
    sim = gsph.Simulation(phys)
    path = tmp_path / "s.h5"
    gsph.io.write(sim.snapshot(), path)
    import h5py
    with h5py.File(path, "r") as f:
        assert f["Units"].attrs["Unit length in cgs (U_L)"][0] == pytest.approx(u.pc.to(u.cm))
        assert f["Units"].attrs["Unit mass in cgs (U_M)"][0] == pytest.approx(u.Msun.to(u.g))
        d = f["PartType0/Velocities"]
        assert (d.attrs["U_L exponent"], d.attrs["U_t exponent"]) == (1.0, -1.0)
        assert f["PartType0/Density"].attrs["U_L exponent"] == -1.0  # 1D
    back = gsph.io.read(path)
    assert back["rho"].attrs["units"] == "solMass / pc"


def test_temperature_input():
    us = UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)
    p = gsph.Particles(pos=[1.0, 2.0] * u.pc, mass=[1.0, 1.0] * u.Msun,
                       temperature=[10.0, 100.0] * u.K, mu=2.33, gamma=5 / 3, units=us)
    m_h = 1.6735575e-24 * u.g  # the hydrogen atom mass
    expected = (const.k_B * 10 * u.K / (2 / 3 * 2.33 * m_h)).to(u.km**2 / u.s**2)
    assert p.u[0].to(u.km**2 / u.s**2).value == pytest.approx(expected.value, rel=1e-12)
    assert float(p.u[1] / p.u[0]) == pytest.approx(10.0, rel=1e-12)
    with pytest.raises(ValueError, match="needs mu"):
        gsph.Particles(pos=[1.0] * u.pc, mass=[1.0] * u.Msun, temperature=[10.0] * u.K,
                       units=us)
    with pytest.raises(ValueError, match="either u"):
        gsph.Particles(pos=[1.0] * u.pc, mass=[1.0] * u.Msun, units=us)
    with pytest.raises(ValueError, match="gamma = 1.4"):
        gsph.Scene(p, gsph.Box([0.0] * u.pc, [3.0] * u.pc, periodic=True), gamma=1.4)


def test_every_bad_particle_input_names_its_field():
    us = UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)
    good = dict(pos=[[0.1, 0.2], [0.3, 0.4]] * u.pc, mass=[1.0, 1.0] * u.Msun,
                u=[1.0, 1.0] * u.km**2 / u.s**2, units=us)
    cases = [("pos", [[0.1, np.inf], [0.3, 0.4]] * u.pc, r"pos contains NaN or inf \(first bad index 0\)"),
             ("vel", [[0.0, 0.0], [np.nan, 0.0]] * u.km / u.s, r"vel contains NaN or inf \(first bad index 1\)"),
             ("mass", [1.0, -1.0] * u.Msun, r"mass\[1\]"),
             ("u", [0.0, 1.0] * u.km**2 / u.s**2, r"u\[0\]"),
             ("mass", [1.0, 1.0, 1.0] * u.Msun, "mass must be a number or have shape"),
             ("vel", [[0.0, 0.0, 0.0]] * u.km / u.s, "vel must have the shape of pos"),
             ("u", [1.0, 1.0] * u.s, "u must be a specific_energy"),
             ("h", [1.0, 0.0] * u.pc, r"h\[1\]")]
    for field, value, message in cases:
        with pytest.raises(ValueError, match=message):
            gsph.Particles(**dict(good, **{field: value}))
    parts = gsph.Particles(**good)
    with pytest.raises(ValueError, match="particle 1 .* outside"):
        gsph.Scene(parts, gsph.Box([0, 0] * u.pc, [0.25, 1.0] * u.pc, walls=True))


def test_diagnostics_carry_units():
    us = UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)
    x = (np.arange(20) + 0.5) / 20
    parts = gsph.Particles(pos=x * u.pc, mass=np.full(20, 0.05) * u.Msun,
                           u=np.ones(20) * u.pc**2 / u.Myr**2, units=us)
    sim = gsph.Simulation(gsph.Scene(parts, gsph.Box([0] * u.pc, [1] * u.pc, periodic=True)))
    d = sim.diagnostics()
    assert u.Unit(d["E_tot"].attrs["units"]).is_equivalent(u.erg)
    assert u.Unit(d["momentum"].attrs["units"]).is_equivalent(u.g * u.cm / u.s)
    assert u.Unit(d["time"].attrs["units"]).is_equivalent(u.s)
