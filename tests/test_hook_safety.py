"""Cooling and chemistry hooks fail loudly and configs never run code (issue 17, items 2,
4, 5 and 8).

A rate that raises, divides by zero or returns NaN or inf raises SourceTermError naming
the hook ('module:qualname') and the first failing particle, from ``apply``, ``timestep``
and a Simulation run (which restores the last good state); cooling that would take u to
0 without a floor is an error; a stored rate is re-bound only to a function whose
fingerprint matches; and a config never imports a module that is not gsph's or already
imported.
"""
import math
import re
import sys
import types

import astropy.units as un
import numba
import numpy as np
import pytest

import gsph
from conftest import assert_thread_independent, periodic_box
from gsph.thermo import (Cooling, KoyamaInutsuka2002, Network, PowerLaw, SourceTermError,
                         chemistry_from_config, cooling_from_config)
from gsph.thermo._stiff import function_ref

DIMLESS = gsph.UnitSystem()
GAMMA = 5.0 / 3.0
N = 40
BAD = 17  # the particle at which the hostile rates below fail: the only one with rho = 2
SCALE = 1.0


# --- hostile rates ----------------------------------------------------------------------
@numba.njit
def raising_rate(rho, u, abundances, t, params):
    if rho > 1.5:
        raise ValueError("the rate gave up")
    return -u


@numba.njit
def dividing_rate(rho, u, abundances, t, params):
    return -u / (2.0 - rho)


@numba.njit
def nan_rate(rho, u, abundances, t, params):
    return math.nan if rho > 1.5 else -u


@numba.njit
def inf_rate(rho, u, abundances, t, params):
    return -math.inf if rho > 1.5 else -u


@numba.njit
def cold_raising_rate(rho, u, abundances, t, params):
    """Fine at the particle's start, raises once the solver tries u < 0.5."""
    if rho > 1.5 and u < 0.5:
        raise ValueError("too cold")
    return -u


@numba.njit
def late_raising_rate(rho, u, abundances, t, params):
    """du/dt = -u / params[0] until t = params[1], then an exception."""
    if t >= params[1]:
        raise ValueError("late")
    return -u / params[0]


@numba.njit
def raising_network(rho, u, abundances, t, params, out):
    if rho > 1.5:
        raise ValueError("the network gave up")
    out[0] = -abundances[0]
    out[1] = abundances[0]


@numba.njit
def nan_network(rho, u, abundances, t, params, out):
    out[0] = math.nan if rho > 1.5 else -abundances[0]
    out[1] = abundances[0]


@numba.njit
def late_raising_network(rho, u, abundances, t, params, out):
    """A -> B at rate 1 until t = params[0], then an exception."""
    if t >= params[0]:
        raise ValueError("late")
    out[0] = -abundances[0]
    out[1] = abundances[0]


@numba.njit
def power_rate(rho, u, abundances, t, params):
    """du/dt = -A u^beta (params = A, beta) through the generic integrator."""
    return -params[0] * u ** params[1]


@numba.njit
def rate_a(rho, u, abundances, t, params):
    return -u


@numba.njit
def rate_b(rho, u, abundances, t, params):
    return -2.0 * u


@numba.njit
def scaled_rate(rho, u, abundances, t, params):
    return -SCALE * u


def _gas():
    rho = np.ones(N)
    rho[BAD] = 2.0
    return rho, np.ones(N), np.zeros((N, 0))


def _hook(rate):
    return re.escape(f"'{__name__}:{rate.py_func.__name__}'")


def _lattice(n=12):
    return periodic_box(n, dim=2, amp_v=0.0, amp_p=0.0, jitter=0.0)


# --- item 4: errors inside rates propagate ------------------------------------------------
@pytest.mark.parametrize("rate", [raising_rate, dividing_rate, nan_rate, inf_rate,
                                  cold_raising_rate])
def test_a_failing_cooling_rate_raises_naming_the_hook_and_the_particle(rate, capfd):
    cool = Cooling(rate)
    cool.setup(DIMLESS, GAMMA)
    rho, u, ab = _gas()
    with pytest.raises(SourceTermError, match=f"cooling rate {_hook(rate)} raised or returned "
                       rf"a non-finite value at particle {BAD} \(rho=2.0, u=1.0\)$"):
        cool.apply(rho, u, ab, 0.0, 2.0)
    assert np.array_equal(u, np.ones(N))  # apply changed nothing
    assert "Exception ignored" not in capfd.readouterr().err


@pytest.mark.parametrize("rate", [raising_rate, dividing_rate, nan_rate, inf_rate])
def test_a_failing_rate_fails_the_cooling_time_step(rate):
    cool = Cooling(rate, limit_dt=True)
    cool.setup(DIMLESS, GAMMA)
    with pytest.raises(SourceTermError, match=f"{_hook(rate)}.* at particle {BAD} "):
        cool.timestep(*_gas(), 0.0)


@pytest.mark.parametrize("rate", [raising_network, nan_network])
def test_a_failing_network_rate_raises_naming_the_hook_and_the_particle(rate, capfd):
    net = Network(("A", "B"), rate)
    net.setup(DIMLESS, GAMMA)
    rho, u, _ = _gas()
    ab = net.initial(rho, u)
    with pytest.raises(SourceTermError, match=f"chemistry rate {_hook(rate)} raised or "
                       rf"returned a non-finite value at particle {BAD} \(rho=2.0, u=1.0\)$"):
        net.apply(rho, u, ab, 0.0, 1.0)
    assert np.array_equal(ab, net.initial(rho, u))
    assert "Exception ignored" not in capfd.readouterr().err


def test_every_failing_particle_is_counted_and_the_first_named():
    cool = Cooling(raising_rate)
    cool.setup(DIMLESS, GAMMA)
    rho, u, ab = _gas()
    rho[[3, 30]] = 2.0
    with pytest.raises(SourceTermError, match=r"at particle 3 .*\(3 particles failed\)"):
        cool.apply(rho, u, ab, 0.0, 1.0)


@pytest.mark.parametrize("kind", ["cooling", "chemistry"])
def test_a_rate_failing_in_a_run_stops_it_at_the_last_good_state(kind, tmp_path):
    """The rate raises from t_fail on, within the third step or later."""
    t_fail = 2.5 * gsph.Simulation(_lattice()).timestep()
    tau = 0.5
    if kind == "cooling":
        hook, module = late_raising_rate, Cooling(late_raising_rate, params=(tau, t_fail))
    else:
        hook, module = late_raising_network, Network(("A", "B"), late_raising_network,
                                                     params=(t_fail,))
    sim = gsph.Simulation(_lattice(), **{kind: module})
    u0 = sim.u.copy()
    with pytest.raises(RuntimeError, match=f"{kind} rate {_hook(hook)} raised"):
        sim.run(10 * t_fail, progress=False, checkpoint_path=tmp_path / "failed.chk")
    assert sim.step_count > 0 and sim.time < t_fail
    if kind == "cooling":
        np.testing.assert_allclose(sim.u, u0 * np.exp(-sim.time / tau), rtol=1e-6)
    else:
        np.testing.assert_allclose(sim.abundances[:, 1], 1.0 - np.exp(-sim.time), rtol=1e-4)


FAILING_SCRIPT = r"""
import sys, numba, numpy as np, gsph, gsph.thermo
@numba.njit
def rate(rho, u, ab, t, p):
    if rho > 9.0:
        raise ValueError("hot")
    return -rho * u
rng = np.random.default_rng(5)
n = 20000
rho, u = rng.uniform(0.1, 10, n), rng.uniform(0.1, 10, n)
cool = gsph.thermo.Cooling(rate)
cool.setup(gsph.UnitSystem(), 5 / 3)
try:
    cool.apply(rho, u, np.zeros((n, 0)), 0.0, 0.01)
except gsph.thermo.SourceTermError as err:
    msg = str(err)
np.savez(sys.argv[1], msg=np.array(msg), u=u)
"""


def test_the_failure_reported_is_the_same_for_1_and_2_threads(tmp_path):
    assert_thread_independent(FAILING_SCRIPT, tmp_path, ["msg", "u"])


# --- item 2: cooling never leaves u <= 0 ----------------------------------------------------
@pytest.mark.parametrize("make", [lambda **kw: PowerLaw(A=1.0, beta=0.5, alpha=0.0, **kw),
                                  lambda **kw: PowerLaw(A=1.0, beta=-0.5, alpha=0.0, **kw),
                                  lambda **kw: Cooling(power_rate, params=(1.0, 0.5), **kw)])
def test_cooling_to_zero_within_a_step_needs_a_floor(make):
    """du/dt = -u^beta with beta < 1 reaches u = 0 at t = u0^(1-beta) / (1-beta): within
    the step of 0.5 only for particle BAD (u0 = 0.01), not for u0 = 1."""
    model = make()
    model.setup(DIMLESS, GAMMA)
    rho, u, ab = _gas()
    u[BAD] = 0.01
    u0 = u.copy()
    with pytest.raises(SourceTermError, match=f"cooling radiated all the energy of particle "
                       rf"{BAD} \(rho=2.0, u=0.01\) within the step: set u_floor or T_floor$"):
        model.apply(rho, u, ab, 0.0, 0.5)
    assert np.array_equal(u, u0)
    model = make(u_floor=1e-3)
    model.setup(DIMLESS, GAMMA)
    model.apply(rho, u, ab, 0.0, 0.5)
    assert u[BAD] == 1e-3 and np.all(np.delete(u, BAD) > 1e-3)


def test_koyama_inutsuka_keeps_u_positive_and_finite_for_huge_steps():
    units = gsph.UnitSystem(length=un.pc, mass=un.Msun, time=un.Myr)
    n_h = np.logspace(-3, 4, 15)  # cm^-3
    rho = (n_h * 1.27 * 1.6735575e-24 * un.g / un.cm**3).to_value(un.Msun / un.pc**3)
    u = np.logspace(-2, 4, 15)
    model = KoyamaInutsuka2002()
    model.setup(units, GAMMA)
    model.apply(rho, u, np.zeros((15, 0)), 0.0, 1e4)
    assert np.all(np.isfinite(u)) and np.all(u > 0)


# --- item 5: a stored rate is re-bound only to the same code -------------------------------
def test_a_rate_whose_code_changed_since_the_config_is_refused(monkeypatch):
    cfg = Cooling(rate_a).config()
    assert cooling_from_config(cfg).rate is rate_a
    refused = "is not the function the config was written with.*pass cooling="
    with pytest.raises(ValueError, match=refused):  # another function's ref, rate_a's hash
        cooling_from_config(dict(cfg, rate=function_ref(rate_b)))
    monkeypatch.setattr(sys.modules[__name__], "rate_a", rate_b)  # same name, other code
    with pytest.raises(ValueError, match=refused):
        cooling_from_config(cfg)
    cfg = Cooling(scaled_rate).config()
    monkeypatch.setattr(sys.modules[__name__], "SCALE", 3.0)  # a global Numba freezes
    with pytest.raises(ValueError, match=refused):
        cooling_from_config(cfg)
    del cfg["rate_sha256"]
    with pytest.raises(ValueError, match="records no fingerprint.*pass cooling="):
        cooling_from_config(cfg)


def test_a_network_rate_whose_code_changed_is_refused(monkeypatch):
    cfg = Network(("A", "B"), raising_network).config()
    assert chemistry_from_config(cfg).rate is raising_network
    monkeypatch.setattr(sys.modules[__name__], "raising_network", nan_network)
    with pytest.raises(ValueError, match="not the function.*pass chemistry="):
        chemistry_from_config(cfg)


def test_restart_refuses_a_rebound_rate_unless_given_explicitly(tmp_path, monkeypatch):
    sim = gsph.Simulation(_lattice(), cooling=Cooling(rate_a))
    sim.run(0.01, progress=False)
    path = tmp_path / "run.chk"
    sim.checkpoint(path)
    monkeypatch.setattr(sys.modules[__name__], "rate_a", rate_b)
    with pytest.raises(ValueError, match="not the function.*pass cooling="):
        gsph.Simulation.restart(path)
    again = gsph.Simulation.restart(path, cooling=Cooling(rate_b))
    assert again.cooling.rate is rate_b and again.step_count == sim.step_count


# --- item 8: a config never runs code -------------------------------------------------------
HELPER = """
import pathlib
pathlib.Path({marker!r}).write_text("helper.py ran")
import numba
@numba.njit
def rate(rho, u, abundances, t, params):
    return -u
"""


def _helper(tmp_path, monkeypatch, name):
    """A module file ``name``.py on sys.path that leaves a marker file when imported."""
    marker = tmp_path / "marker"
    (tmp_path / f"{name}.py").write_text(HELPER.format(marker=str(marker)))
    monkeypatch.syspath_prepend(str(tmp_path))
    assert name not in sys.modules
    return marker


def test_a_config_never_imports_a_module(tmp_path, monkeypatch):
    marker = _helper(tmp_path, monkeypatch, "gsph_test_helper")
    cfg = Cooling(rate_a).config()
    with pytest.raises(ValueError, match="which is not imported.*pass cooling="):
        cooling_from_config(dict(cfg, rate="gsph_test_helper:rate"))
    cfg = Network(("A", "B"), raising_network).config()
    with pytest.raises(ValueError, match="which is not imported.*pass chemistry="):
        chemistry_from_config(dict(cfg, rate="gsph_test_helper:rate"))
    assert not marker.exists() and "gsph_test_helper" not in sys.modules


def test_restart_from_a_folder_with_a_helper_module_does_not_run_it(tmp_path, monkeypatch):
    """The checkpoint names 'chk_helper:rate' and chk_helper.py lies beside it."""
    func = types.FunctionType(rate_a.py_func.__code__, rate_a.py_func.__globals__, "rate")
    func.__module__, func.__qualname__ = "chk_helper", "rate"
    sim = gsph.Simulation(_lattice(), cooling=Cooling(numba.njit(func)))
    sim.checkpoint(tmp_path / "run.chk")
    marker = _helper(tmp_path, monkeypatch, "chk_helper")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match="'chk_helper'.*not imported.*pass cooling="):
        gsph.Simulation.restart("run.chk")
    assert not marker.exists() and "chk_helper" not in sys.modules
    assert gsph.Simulation.restart("run.chk", cooling=Cooling(rate_a)).cooling.rate is rate_a


@pytest.mark.parametrize("ref, match", [("os:system", "not a @numba.njit function"),
                                        ("gsph.no_such_module:rate", "cannot re-import"),
                                        ("gsph.thermo:no_such_rate", "cannot re-import"),
                                        ("no colon", "not imported"),
                                        (":rate", "not imported"),
                                        ("..gsph:rate", "not imported")])
def test_hostile_refs_are_refused(ref, match):
    cfg = dict(Cooling(rate_a).config(), rate=ref)
    with pytest.raises(ValueError, match=match):
        cooling_from_config(cfg)


def test_gsph_rates_are_allowed():
    from gsph.thermo.cooling import _power_law_rate

    cfg = Cooling(_power_law_rate, params=(1.0, 0.0, 1.0)).config()
    assert cfg["rate"] == "gsph.thermo.cooling:_power_law_rate"
    assert cooling_from_config(cfg).rate is _power_law_rate


@pytest.mark.parametrize("value, match", [
    (1 + 2j, "tau must be a real number"),
    ("fast", "tau must be a real number"),
    (True, "tau must be a real number"),
])
def test_a_cooling_time_that_is_not_a_code_unit_number_says_what_to_give(value, match):
    with pytest.raises(TypeError, match=match):
        gsph.thermo.ConstantCoolingTime(tau=value)
