"""Units all the way through: module options as Quantities, bare numbers refused beside
units, progress lines and errors in the run's units, quantity() of outputs."""
import re
import types

import astropy.constants as const
import astropy.units as u
import numpy as np
import pytest
import unyt

import gsph
import gsph.simulation as simmod
from gsph.gravity import Direct, Tree
from gsph.thermo import ConstantCoolingTime, HydrogenIonisation, KoyamaInutsuka2002, PowerLaw
from gsph.units import quantity

ISM = gsph.UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)
KMS = gsph.UnitSystem(length=u.pc, mass=u.Msun, time=u.pc / (u.km / u.s))
DIMLESS = gsph.UnitSystem()
#: The unit of G in the ISM system: G = 1 in it is G = 1 pc^3 / (Msun Myr^2).
G_UNIT = u.pc**3 / (u.Msun * u.Myr**2)


def _lattice(units=ISM, n=4):
    """n^3 particles on a jittered lattice in the unit cube, code values identical in every
    system (numbers when dimensionless, pc / Msun / code velocity otherwise), open box."""
    rng = np.random.default_rng(2)
    g = (np.arange(n) + 0.5) / n
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    pos = pos + rng.uniform(-0.05, 0.05, pos.shape) / n
    mass, eint = np.full(n**3, 1.0 / n**3), 1.0 + 0.2 * rng.uniform(size=n**3)
    lo, hi = [-1.0] * 3, [2.0] * 3
    if units.dimensionless:
        parts = gsph.Particles(pos=pos, mass=mass, u=eint)
        return gsph.Scene(parts, gsph.Box(lo, hi), gamma=5 / 3)
    parts = gsph.Particles(pos=pos * u.pc, mass=mass * u.Msun,
                           u=eint * units.unit("specific_energy"), units=units)
    return gsph.Scene(parts, gsph.Box(lo * u.pc, hi * u.pc), gamma=5 / 3)


def _run(scene, steps=3, **modules):
    sim = gsph.Simulation(scene, **modules)
    for _ in range(steps):
        sim.step(1e-3 if sim.units.dimensionless else 1e-3 * u.Myr)
    return sim


def _same(a, b, rtol=0.0):
    """Bitwise equal states, or equal to ``rtol`` of each field's largest value."""
    for name in ("pos", "vel", "u", "h"):
        x, y = getattr(a, name), getattr(b, name)
        if rtol == 0:
            assert np.array_equal(x, y), name
        else:
            np.testing.assert_allclose(x, y, rtol=0, atol=rtol * np.abs(x).max(), err_msg=name)
    assert np.abs(a.vel).max() > 0  # the states moved


def test_quantity_options_give_the_run_of_the_code_unit_numbers():
    plain = _run(_lattice(DIMLESS), gravity=Direct(G=1.0, softening=0.1),
                 cooling=ConstantCoolingTime(tau=2.0, u_floor=0.5))
    exact = _run(_lattice(ISM), gravity=Direct(G=1.0 * G_UNIT, softening=0.1 * u.pc),
                 cooling=ConstantCoolingTime(tau=2.0 * u.Myr,
                                             u_floor=0.5 * u.pc**2 / u.Myr**2))
    _same(plain, exact)  # the same code values: bitwise
    other = _run(_lattice(ISM),
                 gravity=Tree(theta=0.5, G=(1.0 * G_UNIT).to(u.km**3 / (u.g * u.s**2)),
                              softening=(0.1 * u.pc).to(u.AU)),
                 cooling=ConstantCoolingTime(tau=2e3 * u.kyr,
                                             u_floor=(0.5 * u.pc**2 / u.Myr**2).to(u.J / u.kg)))
    tree = _run(_lattice(DIMLESS), gravity=Tree(theta=0.5, G=1.0, softening=0.1),
                cooling=ConstantCoolingTime(tau=2.0, u_floor=0.5))
    _same(tree, other, rtol=1e-12)  # converted through other units: to round-off
    assert other.gravity.softening == pytest.approx(0.1, rel=1e-14)
    assert other.G == pytest.approx(1.0, rel=1e-14)
    # unyt quantities too (in pc: unyt's parsec differs from astropy's by 6e-10), and
    # astropy's G itself (G in code units computed another way: to round-off)
    yt = _run(_lattice(ISM), cooling=ConstantCoolingTime(tau=unyt.unyt_quantity(2.0, "Myr")),
              gravity=Tree(theta=0.5, G=const.G, softening=unyt.unyt_quantity(0.1, "pc")))
    ref = _run(_lattice(DIMLESS), gravity=Tree(theta=0.5, G=ISM.G, softening=0.1),
               cooling=ConstantCoolingTime(tau=2.0))
    _same(ref, yt, rtol=1e-12)


def test_power_law_coefficient_and_temperatures_as_quantities():
    beta, alpha = 0.5, 1.0
    A = 3e-27 * (u.erg / u.g) ** (1 - beta) * (u.g / u.cm**3) ** -alpha / u.s
    code = A.to_value(ISM.unit("specific_energy") ** (1 - beta)
                      * ISM.unit("density") ** -alpha / ISM.unit("time"))
    a, b = PowerLaw(A=A, beta=beta, alpha=alpha), PowerLaw(A=code, beta=beta, alpha=alpha)
    a.setup(ISM, 5 / 3)
    b.setup(DIMLESS, 5 / 3)
    assert a._params[0] == pytest.approx(b._params[0], rel=1e-12) and a._params[0] > 0
    for T in (100.0 * u.K, (100.0 * u.K).to(u.deg_C, equivalencies=u.temperature())):
        k = KoyamaInutsuka2002(T_floor=T)
        k.setup(ISM, 5 / 3)
        ref = KoyamaInutsuka2002(T_floor=100.0)
        ref.setup(ISM, 5 / 3)
        assert k.T_floor == pytest.approx(100.0, rel=1e-12)
        assert k.floor == pytest.approx(ref.floor, rel=1e-12)
    h = HydrogenIonisation(temperature=2e4 * u.K)
    assert h.temperature == 2e4 and repr(h) == repr(HydrogenIonisation(temperature=2e4))


def test_box_in_any_length_unit():
    parts = _lattice(ISM).particles
    boxes = [gsph.Box([-1.0] * 3 * u.pc, [2.0] * 3 * u.pc),
             gsph.Box(([-1.0] * 3 * u.pc).to(u.AU), ([2.0] * 3 * u.pc).to(u.lyr)),
             gsph.Box(unyt.unyt_array([-1.0] * 3, "pc"), unyt.unyt_array([2.0] * 3, "pc"))]
    for box in boxes:
        b = gsph.Scene(parts, box).box
        np.testing.assert_allclose(b.lo, -1.0, rtol=1e-12)
        np.testing.assert_allclose(b.hi[:3], 2.0, rtol=1e-12)


@pytest.mark.parametrize("make, match", [
    (lambda: ConstantCoolingTime(tau=2 * u.pc), r"tau must be a time \(e.g. in s or Myr\), "
                                                r"got 2.0 pc \(length\)"),
    (lambda: ConstantCoolingTime(tau=1.0, u_floor=3 * u.K), "u_floor must be a specific_energy"),
    (lambda: KoyamaInutsuka2002(T_floor=3 * u.km), "T_floor must be a temperature"),
    (lambda: HydrogenIonisation(temperature=1 * u.s), "temperature must be a temperature"),
    (lambda: Tree(softening=0.1 * u.Myr), r"softening must be a length \(e.g. in m\)"),
    (lambda: Direct(G=1.0 * u.pc), "G must be a quantity"),
    (lambda: gsph.Box([0, 0] * u.s, [1, 1] * u.s), "box lo must be a length"),
    (lambda: ConstantCoolingTime(tau=-2 * u.Myr), "tau must be a positive time"),
    (lambda: Tree(softening=[0.1, 0.2] * u.pc), "softening must be a single value"),
])
def test_a_quantity_of_the_wrong_dimension_names_the_option(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_a_wrong_dimension_found_when_binding_names_the_option():
    with pytest.raises(ValueError, match=r"A must be a quantity \(convertible to .*pc"):
        gsph.Simulation(_lattice(ISM), cooling=PowerLaw(A=1.0 / u.s, beta=1.0, alpha=1.0))


@pytest.mark.parametrize("name, modules", [
    ("tau", dict(cooling=ConstantCoolingTime(tau=2.0))),
    ("u_floor", dict(cooling=ConstantCoolingTime(tau=2.0 * u.Myr, u_floor=0.1))),
    ("A", dict(cooling=PowerLaw(A=1.0, beta=2.0))),
    ("softening", dict(gravity=Tree(softening=0.1))),
    ("G", dict(gravity=Direct(G=1.0))),
])
def test_a_bare_number_beside_particles_with_units_is_refused(name, modules):
    with pytest.raises(ValueError, match=rf"{name} is a bare number but the particles have "
                                         r"units \(UnitSystem\(.*\)\): give it as a Quantity"):
        gsph.Simulation(_lattice(ISM), **modules)


def test_a_bare_box_beside_particles_with_units_is_refused_zero_is_zero_in_any_unit():
    parts = _lattice(ISM).particles
    with pytest.raises(ValueError, match=r"box corners .* are bare numbers but the particles "
                                         r"have units .*gsph.Box\(\[0, 0\] \* u.pc"):
        gsph.Scene(parts, gsph.Box([-1.0] * 3, [2.0] * 3))
    sim = gsph.Simulation(_lattice(ISM), gravity=Direct(G=0),
                          cooling=ConstantCoolingTime(tau=1 * u.Myr, u_floor=0))
    assert sim.G == 0.0 and sim.cooling.floor == 0.0


def test_dimensionless_scenes_take_numbers_and_refuse_quantities():
    sim = _run(_lattice(DIMLESS), steps=1, gravity=Tree(softening=0.1),
               cooling=ConstantCoolingTime(tau=2.0, u_floor=0.1))
    assert sim.gravity.softening == 0.1 and sim.cooling._params[0] == 0.5
    with pytest.raises(ValueError, match="tau has units .* but the unit system is dimensionless"):
        gsph.Simulation(_lattice(DIMLESS), cooling=ConstantCoolingTime(tau=2.0 * u.Myr))
    with pytest.raises(ValueError, match="box lo has units"):
        gsph.Scene(_lattice(DIMLESS).particles, gsph.Box([-1.0] * 3 * u.pc, [2.0] * 3 * u.pc))


def test_checkpoint_restart_with_quantity_options_is_bit_exact(tmp_path):
    us = gsph.UnitSystem.from_G(length=u.pc, mass=u.Msun)  # a scaled time unit
    tau = 2.0 * us.unit("time") * (1 + 1e-16 * 3)  # a value with all its bits
    modules = lambda: dict(gravity=Direct(softening=(0.1 * u.pc).to(u.AU)),  # noqa: E731
                           cooling=ConstantCoolingTime(tau=tau, u_floor=1e-3 * u.km**2 / u.s**2))
    parts = gsph.Particles(pos=_lattice(DIMLESS).particles.arrays.pos * u.pc,
                           mass=np.full(64, 1 / 64) * u.Msun, u=np.full(64, 1.0) * u.km**2 / u.s**2,
                           units=us)
    scene = gsph.Scene(parts, gsph.Box([-1.0] * 3 * u.pc, [2.0] * 3 * u.pc))
    full = gsph.Simulation(scene, **modules())
    full.run(1.0 * u.Myr, max_steps=4, progress=False)
    half = gsph.Simulation(scene, **modules())
    half.run(1.0 * u.Myr, max_steps=2, progress=False)
    half.checkpoint(tmp_path / "q.chk")
    rest = gsph.Simulation.restart(tmp_path / "q.chk")
    assert rest.cooling.tau == tau and rest.gravity.config() == full.gravity.config()
    rest.run(1.0 * u.Myr, max_steps=2, progress=False)
    _same(rest, full)


def test_time_units_read_as_a_named_unit():
    assert ISM.unit_string("time") == "Myr"
    assert gsph.UnitSystem(length=u.AU, mass=u.Msun, time=u.yr).unit_string("time") == "yr"
    for us, name, scale in ((KMS, "Myr", 0.97779), (gsph.UnitSystem.from_G(length=u.kpc,
                                                                         mass=1e10 * u.Msun),
                                                   "Myr", 4.71482)):
        text = us.unit_string("time")
        assert re.fullmatch(rf"{scale}\d* {name}", text), text
        assert u.Unit(text).to(us.unit("time")) == pytest.approx(1.0, rel=1e-15)
    assert gsph.UnitSystem.from_config(ISM.config()).unit_string("time") == "Myr"
    assert DIMLESS.unit_string("time") == ""
    assert KMS.unit_string("velocity") == "km / s"


def test_quantity_round_trip_of_snapshots_and_diagnostics():
    sim = _run(_lattice(KMS), steps=2, cooling=ConstantCoolingTime(tau=1 * u.Myr))
    ds, diag = sim.snapshot(), sim.diagnostics()
    assert ds.attrs["time_units"] == KMS.unit_string("time")
    rho = quantity(ds["rho"])
    np.testing.assert_array_equal(rho.to_value(u.Msun / u.pc**3), ds["rho"].values)
    y = quantity(ds["rho"], to="unyt")
    np.testing.assert_allclose(y.to("g/cm**3").value, rho.to_value(u.g / u.cm**3), rtol=1e-12)
    t = quantity(diag["time"])
    np.testing.assert_allclose(t.to_value(u.s), diag["time"].values * (u.pc / (u.km / u.s)).to(u.s),
                               rtol=1e-15)
    np.testing.assert_allclose(quantity(diag["time"], to="unyt").to("s").value, t.to_value(u.s),
                               rtol=1e-15)
    assert sim.time_quantity.unit == u.Myr
    assert sim.time_quantity.to_value(u.s) == pytest.approx(t[-1].to_value(u.s), rel=1e-15)
    for name, unit in (("E_tot", u.erg), ("momentum", u.g * u.cm / u.s), ("mass", u.g),
                       ("dt", u.s), ("E_radiated", u.erg)):
        assert quantity(diag[name]).unit.is_equivalent(unit), name
    assert quantity(ds["u"]).unit == u.km**2 / u.s**2
    assert quantity(diag["step"]).unit == u.dimensionless_unscaled
    with pytest.raises(TypeError, match="one variable"):
        quantity(ds)
    with pytest.raises(ValueError, match="to must be"):
        quantity(ds["rho"], to="pint")


def test_state_errors_speak_the_run_units():
    sim = gsph.Simulation(_lattice(KMS))
    sim.time = 0.5
    sim.u[5] = -1.05
    with pytest.raises(gsph.SimulationError, match=r"particle 5 \(id 5\) became -1.050e\+00 "
                                                   r"km2 / s2 after cooling at step 3, "
                                                   r"t = 0.488896 Myr; give the cooling"):
        sim._check_state(3, sim.time, "cooling")
    sim.u[5], sim.vel[2, 1] = 1.0, np.nan
    with pytest.raises(gsph.SimulationError, match=r"vel of particle 2 \(id 2\) became "
                                                   r"\[ 0. nan  0.\] km / s after"):
        sim._check_state(3, sim.time, "the hydro update")


def _progress_lines(monkeypatch, capsys, scene, t_end, clock=None):
    monkeypatch.setattr(gsph.Simulation, "PROGRESS_EVERY", -1.0)  # a line after every step
    sim = gsph.Simulation(scene)
    if clock is not None:
        monkeypatch.setattr(simmod, "_time", types.SimpleNamespace(perf_counter=clock.now))
        step = sim.step

        def timed_step(dt=None):
            step(dt)
            clock.t += 100.0 if sim.step_count == 1 else 0.25  # compile, then 4 steps/s
        monkeypatch.setattr(sim, "step", timed_step)
    capsys.readouterr()
    sim.run(t_end, progress=True, max_steps=4)
    return sim, capsys.readouterr().err.strip().splitlines()


def test_progress_lines_speak_the_run_units(monkeypatch, capsys):
    sim, lines = _progress_lines(monkeypatch, capsys, _lattice(KMS), 10 * u.Myr)
    assert len(lines) == 4
    first = re.fullmatch(r"gsph: step 1  t = (\S+) Myr / 10 Myr  dt = (\S+) Myr", lines[0])
    assert first, lines[0]  # no pace yet: the first step compiles
    assert re.fullmatch(r"gsph: step 4  t = \S+ Myr / 10 Myr  dt = \S+ Myr  \S+ steps/s  "
                        r"~\d+ s left", lines[-1]), lines[-1]
    t_myr = float(lines[-1].split("t = ")[1].split()[0])
    assert t_myr == pytest.approx(sim.time_quantity.to_value(u.Myr), rel=1e-4)
    _, plain = _progress_lines(monkeypatch, capsys, _lattice(DIMLESS), 0.01)
    assert re.fullmatch(r"gsph: step 1  t = \S+ / 0.01  dt = \S+", plain[0]), plain[0]


def test_progress_estimate_leaves_out_the_first_step(monkeypatch, capsys):
    class Clock:
        t = 0.0

        def now(self):
            return self.t
    sim, lines = _progress_lines(monkeypatch, capsys, _lattice(DIMLESS), 10.0, clock=Clock())
    # steps 2-4 took 0.25 s each: 4 steps/s, however long the first (compiling) step was
    assert all("4.0 steps/s" in line for line in lines[1:]), lines
    left = float(re.search(r"~(\d+) s left", lines[-1]).group(1))
    assert left == pytest.approx((10.0 - sim.time) / sim.last_dt / 4.0, abs=0.5)


def test_time_left_from_synthetic_times():
    assert simmod.time_left(3, 0.75, t_left=1.0, dt=0.1) == (4.0, 2.5)
    assert simmod.time_left(0, 0.0, 1.0, 0.1) == (None, None)
    assert simmod.time_left(2, 0.0, 1.0, 0.1) == (None, None)  # no time measured yet
