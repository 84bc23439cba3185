"""Cooling models on plain particle arrays, against exact solutions."""
import math

import astropy.units as un
import numba
import numpy as np
import pytest

import gsph
from conftest import assert_thread_independent
from gsph.thermo import (ConstantCoolingTime, Cooling, KoyamaInutsuka2002, PowerLaw,
                         cooling_from_config)

DIMLESS = gsph.UnitSystem()
ISM = gsph.UnitSystem(length=un.pc, mass=un.Msun, time=un.Myr)
GAMMA = 5.0 / 3.0


@numba.njit
def linear_rate(rho, u, abundances, t, params):
    """du/dt = -u / tau, written here as a user hook."""
    return -u / params[0]


@numba.njit
def power_rate(rho, u, abundances, t, params):
    """du/dt = -A rho u^beta through the generic integrator."""
    return -params[0] * rho * u ** params[1]


@numba.njit
def zero_rate(rho, u, abundances, t, params):
    return 0.0


def _gas(n, u0=1.0, rho=1.0):
    return np.full(n, rho), np.full(n, u0), np.zeros((n, 0))


def _evolve(model, rho, u, ab, t_end, n_steps):
    dt = t_end / n_steps
    for k in range(n_steps):
        model.apply(rho, u, ab, k * dt, dt)
    return u


@pytest.mark.parametrize("make", [lambda: ConstantCoolingTime(tau=0.7),
                                  lambda: Cooling(linear_rate, params=(0.7,))])
@pytest.mark.parametrize("n_steps", [1, 7, 40])
def test_constant_cooling_time_is_exponential(make, n_steps):
    model = make()
    model.setup(DIMLESS, GAMMA)
    rho, u, ab = _gas(5, u0=3.0)
    t_end = 4.0 * 0.7
    _evolve(model, rho, u, ab, t_end, n_steps)
    np.testing.assert_allclose(u, 3.0 * math.exp(-t_end / 0.7), rtol=1e-6, atol=0)


def _power_law_exact(u0, k, beta, t):
    # integrate du / u^beta = -k dt by hand: u^(1-beta) = u0^(1-beta) - (1-beta) k t
    if beta == 1.0:
        return u0 * np.exp(-k * t)
    w = u0 ** (1.0 - beta) - (1.0 - beta) * k * t
    return np.where(w > 0, np.abs(w) ** (1.0 / (1.0 - beta)), 0.0)


@pytest.mark.parametrize("beta", [-0.5, 0.5, 1.0, 2.0, 3.5])
def test_power_law_matches_analytic(beta):
    rho = np.array([0.5, 1.0, 2.0, 4.0])
    u = np.array([1.0, 2.0, 3.0, 4.0])
    u0 = u.copy()
    model = PowerLaw(A=0.1, beta=beta, alpha=1.0)
    model.setup(DIMLESS, GAMMA)
    t_end = 1.5
    _evolve(model, rho, u, np.zeros((4, 0)), t_end, 3)
    exact = _power_law_exact(u0, 0.1 * rho, beta, t_end)
    assert np.all(exact > 0)
    np.testing.assert_allclose(u, exact, rtol=1e-6, atol=0)


@pytest.mark.parametrize("beta", [0.5, 2.0])
def test_generic_integrator_on_a_power_law(beta):
    """A nonlinear rate through the substepping path, several cooling times in one call."""
    rho = np.array([0.5, 1.0, 4.0])
    u = np.array([1.0, 2.0, 3.0])
    u0 = u.copy()
    model = Cooling(power_rate, params=(0.1, beta), rtol=1e-7)
    model.setup(DIMLESS, GAMMA)
    model.apply(rho, u, np.zeros((3, 0)), 0.0, 3.0)
    exact = _power_law_exact(u0, 0.1 * rho, beta, 3.0)
    np.testing.assert_allclose(u, exact, rtol=1e-6, atol=0)


@pytest.mark.parametrize("make", [lambda f: ConstantCoolingTime(tau=1.0, u_floor=f),
                                  lambda f: Cooling(linear_rate, params=(1.0,), u_floor=f),
                                  lambda f: PowerLaw(A=1.0, beta=0.5, u_floor=f)])
def test_huge_step_respects_floor(make):
    floor = 1e-3
    rho, u, ab = _gas(4)
    u[:] = [1.0, 0.5, 2e-3, 1e-3]
    model = make(floor)
    model.setup(DIMLESS, GAMMA)
    model.apply(rho, u, ab, 0.0, 100.0)  # dt = 100 tau: the exact solution is below the floor
    assert np.all(u == floor)
    model = make(0.0)
    model.setup(DIMLESS, GAMMA)
    rho, u, ab = _gas(4)
    if isinstance(model, PowerLaw) and model.beta < 1.0:  # reaches u = 0 within the step
        with pytest.raises(RuntimeError, match="set u_floor or T_floor"):
            model.apply(rho, u, ab, 0.0, 100.0)
        return
    model.apply(rho, u, ab, 0.0, 100.0)
    assert np.all(u > 0.0)
    np.testing.assert_allclose(u, math.exp(-100.0), rtol=1e-6)


def test_temperature_floor():
    model = ConstantCoolingTime(tau=1.0 * un.Myr, T_floor=100.0, mu=1.27)
    model.setup(ISM, GAMMA)
    rho, u, ab = _gas(3, u0=10.0)
    model.apply(rho, u, ab, 0.0, 1e3)
    u_cgs = u * (un.pc / un.Myr).to(un.cm / un.s) ** 2
    T = (GAMMA - 1) * 1.27 * 1.6735575e-24 * u_cgs / 1.380649e-16
    np.testing.assert_allclose(T, 100.0, rtol=1e-12)


@pytest.mark.parametrize("make", [lambda: Cooling(zero_rate), lambda: PowerLaw(A=0.0, beta=2.0)])
def test_zero_rate_leaves_u_bitwise(make):
    model = make()
    model.setup(DIMLESS, GAMMA)
    rng = np.random.default_rng(3)
    u = rng.uniform(0.1, 10.0, 50)
    u0 = u.copy()
    model.apply(rng.uniform(0.1, 10.0, 50), u, np.zeros((50, 0)), 0.0, 123.0)
    assert np.array_equal(u, u0)


def _ki_lambda(T):
    return 2e-26 * (1e7 * np.exp(-1.184e5 / (T + 1000.0)) + 1.4e-2 * np.sqrt(T) * np.exp(-92.0 / T))


def _ki_equilibrium_T(n):
    """n Lambda(T) = Gamma by bisection in log T (Lambda rises with T)."""
    lo, hi = 10.0, 1e5
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if n * _ki_lambda(mid) > 2e-26:
            hi = mid
        else:
            lo = mid
    return math.sqrt(lo * hi)


def test_koyama_inutsuka_relaxes_to_equilibrium():
    mu = 1.27
    n = np.array([0.1, 1.0, 3.0, 10.0, 100.0])  # cm^-3
    m_h = 1.6735575e-24
    rho = (n * mu * m_h * un.g / un.cm**3).to_value(un.Msun / un.pc**3)
    rng = np.random.default_rng(0)
    T0 = rng.uniform(50.0, 2e4, n.size)
    v2 = (un.pc / un.Myr).to(un.cm / un.s) ** 2
    u = 1.380649e-16 * T0 / ((GAMMA - 1) * mu * m_h) / v2
    model = KoyamaInutsuka2002(mu=mu)
    model.setup(ISM, GAMMA)
    for k in range(5):
        model.apply(rho, u, np.zeros((n.size, 0)), 100.0 * k, 100.0)  # many cooling times
    T = (GAMMA - 1) * mu * m_h * u * v2 / 1.380649e-16
    T_eq = np.array([_ki_equilibrium_T(x) for x in n])
    np.testing.assert_allclose(T, T_eq, rtol=1e-4)
    assert model.timestep(rho, u, np.zeros((n.size, 0)), 0.0) > 0


def test_koyama_inutsuka_needs_physical_units():
    with pytest.raises(ValueError, match="physical unit system"):
        KoyamaInutsuka2002().setup(DIMLESS, GAMMA)


def test_timestep_is_the_cooling_time():
    model = PowerLaw(A=2.0, beta=1.0, alpha=1.0, limit_dt=True, dt_factor=0.5)
    model.setup(DIMLESS, GAMMA)
    rho = np.array([1.0, 4.0, 2.0])
    assert model.timestep(rho, np.ones(3), np.zeros((3, 0)), 0.0) == 0.5 / (2.0 * 4.0)
    zero = Cooling(zero_rate)
    zero.setup(DIMLESS, GAMMA)
    assert zero.timestep(rho, np.ones(3), np.zeros((3, 0)), 0.0) == math.inf


@pytest.mark.parametrize("model", [ConstantCoolingTime(tau=2.0, u_floor=0.1, limit_dt=True),
                                   PowerLaw(A=0.3, beta=1.5, alpha=0.0, T_floor=10.0, mu=0.6),
                                   KoyamaInutsuka2002(mu=1.3, T_floor=20.0),
                                   Cooling(linear_rate, params=(3.0,), rtol=1e-9)])
def test_config_round_trip(model):
    cfg = model.config()
    again = cooling_from_config(cfg)
    assert type(again) is type(model) and again.config() == cfg and repr(again) == repr(model)


def test_user_rate_round_trips_to_the_same_function():
    again = cooling_from_config(Cooling(linear_rate, params=(3.0,)).config())
    assert again.rate is linear_rate


def test_bad_input():
    with pytest.raises(TypeError, match="numba"):
        Cooling(3.0)
    with pytest.raises(TypeError, match="numba.njit"):
        Cooling(lambda rho, u, ab, t, p: -u)
    with pytest.raises(ValueError, match="tau"):
        ConstantCoolingTime(tau=-1.0)
    with pytest.raises(ValueError, match="u_floor"):
        ConstantCoolingTime(tau=1.0, u_floor=-1.0)
    with pytest.raises(ValueError, match="mu"):
        ConstantCoolingTime(tau=1.0, T_floor=10.0)

    @numba.njit
    def wrong_signature(rho, u):
        return -u
    with pytest.raises(TypeError, match="signature"):
        Cooling(wrong_signature)
    model = ConstantCoolingTime(tau=1.0)
    rho, u, ab = _gas(3)
    with pytest.raises(RuntimeError, match="setup"):
        model.apply(rho, u, ab, 0.0, 1.0)
    model.setup(DIMLESS, GAMMA)
    with pytest.raises(ValueError, match="u must be"):
        model.apply(rho, -u, ab, 0.0, 1.0)
    with pytest.raises(TypeError, match="abundances"):
        model.apply(rho, u, np.zeros((2, 0)), 0.0, 1.0)
    with pytest.raises(ValueError, match="dt"):
        model.apply(rho, u, ab, 0.0, -1.0)
    with pytest.raises(ValueError, match="inside a function"):
        Cooling(_local()).config()


def _local():
    @numba.njit
    def local_rate(rho, u, abundances, t, params):
        return -u
    return local_rate


SCRIPT = r"""
import sys, numba, numpy as np, gsph, gsph.thermo
@numba.njit
def rate(rho, u, ab, t, p):
    return -rho * u * u + 0.01 * np.sin(t)
rng = np.random.default_rng(5)
n = 20000
rho, u = rng.uniform(0.1, 10, n), rng.uniform(0.1, 10, n)
a = gsph.thermo.Cooling(rate)
a.setup(gsph.UnitSystem(), 5 / 3)
a.apply(rho, u, np.zeros((n, 0)), 0.0, 0.002)
b = gsph.thermo.KoyamaInutsuka2002()
b.setup(gsph.UnitSystem(length="pc", mass="Msun", time="Myr"), 5 / 3)
u2 = rng.uniform(1, 100, n)
b.apply(rho, u2, np.zeros((n, 0)), 0.0, 0.002)
np.savez(sys.argv[1], u=u, u2=u2)
"""


def test_bitwise_identical_for_1_and_2_threads(tmp_path):
    assert_thread_independent(SCRIPT, tmp_path, ["u", "u2"])
