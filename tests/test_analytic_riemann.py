"""Tests for the exact Riemann-problem sampler gsph.analytic.riemann."""
import math

import numpy as np
import pytest

from gsph.analytic import riemann

SOD_L = {"rho": 1.0, "p": 1.0, "v": 0.0}
SOD_R = {"rho": 0.125, "p": 0.1, "v": 0.0}
GAMMA = 1.4


def midpoint_grid(a, b, n):
    """Cell centres and width of the composite midpoint rule on [a, b] with n cells."""
    dx = (b - a) / n
    x = a + (np.arange(n) + 0.5) * dx
    return x, dx


# --------------------------------------------------------------------------- Sod

def test_sod_structure():
    t = 0.2
    sol = riemann(SOD_L, SOD_R, GAMMA, np.array([-0.4, 0.1, 0.3, 0.45]), t)
    assert sol["pstar"] == pytest.approx(0.30313, rel=1e-4)
    assert sol["vstar"] == pytest.approx(0.92745, rel=1e-4)
    assert sol["rho"][0] == 1.0 and sol["p"][0] == 1.0 and sol["v"][0] == 0.0
    # contact at vstar t = 0.1855: x = 0.1 is left of it, x = 0.3 right of it
    assert sol["rho"][1] == pytest.approx(0.42632, rel=1e-4)
    assert sol["rho"][2] == pytest.approx(0.26557, rel=1e-4)
    assert sol["p"][1] == sol["p"][2] == pytest.approx(0.30313, rel=1e-4)
    assert sol["v"][1] == sol["v"][2] == pytest.approx(0.92745, rel=1e-4)
    assert sol["rho"][3] == 0.125 and sol["p"][3] == 0.1 and sol["v"][3] == 0.0
    assert sol["u"] == pytest.approx(sol["p"] / (0.4 * sol["rho"]), rel=1e-14)


def test_sod_wave_positions():
    t = 0.2
    x = np.linspace(-0.5, 0.5, 200001)  # dx = 5e-6
    dx = x[1] - x[0]
    sol = riemann(SOD_L, SOD_R, GAMMA, x, t)
    rho = sol["rho"]
    # Shock: last point above the pre-shock density; Toro's shock speed 1.75216.
    i = np.nonzero(rho > 0.2)[0][-1]
    assert abs(x[i] - 1.75216 * t) <= 2 * dx
    assert x[i] == pytest.approx(0.3504, abs=1e-4)
    # Rarefaction head at -c_L t: density is 1 up to it and below 1 after it.
    head = -math.sqrt(GAMMA) * t
    j = np.nonzero(rho < 1.0)[0][0]
    assert abs(x[j] - head) <= 2 * dx
    # Contact at v* t: density jumps from 0.42632 to 0.26557.
    k = np.nonzero(rho < 0.3)[0][0]
    assert abs(x[k] - sol["vstar"] * t) <= 2 * dx
    assert np.all(np.isfinite(rho)) and np.all(np.diff(rho) <= 1e-15)  # monotone for Sod


def test_sod_conservation():
    # Mass, momentum and energy over [-1, 1] (waves stay inside |x| < 0.4 at t = 0.2):
    # d/dt int rho v = pL - pR; mass and energy are conserved (v = 0 at both ends).
    t = 0.2
    n = 2_000_000
    x, dx = midpoint_grid(-1.0, 1.0, n)
    sol = riemann(SOD_L, SOD_R, GAMMA, x, t)
    rho, v, p = sol["rho"], sol["v"], sol["p"]
    mass = rho.sum() * dx
    mom = (rho * v).sum() * dx
    energy = (0.5 * rho * v * v + p / (GAMMA - 1.0)).sum() * dx
    assert mass == pytest.approx(1.0 + 0.125, abs=1e-6)
    assert mom == pytest.approx((1.0 - 0.1) * t, abs=1e-6)
    assert energy == pytest.approx((1.0 + 0.1) / (GAMMA - 1.0), abs=1e-6)


def test_t0_returns_initial_states():
    x = np.array([-1.0, -1e-12, 0.0, 0.5])
    sol = riemann(SOD_L, SOD_R, GAMMA, x, 0.0)
    np.testing.assert_array_equal(sol["rho"], [1.0, 1.0, 0.125, 0.125])
    np.testing.assert_array_equal(sol["p"], [1.0, 1.0, 0.1, 0.1])
    np.testing.assert_array_equal(sol["v"], [0.0, 0.0, 0.0, 0.0])
    assert sol["pstar"] == pytest.approx(0.30313, rel=1e-4)


def test_shape_and_interface_shift():
    x = np.linspace(-0.5, 0.5, 12).reshape(3, 4)
    sol = riemann(SOD_L, SOD_R, GAMMA, x, 0.2)
    for key in ("rho", "v", "p", "u"):
        assert sol[key].shape == (3, 4)
    shifted = riemann(SOD_L, SOD_R, GAMMA, x + 2.0, 0.2, x_interface=2.0)
    for key in ("rho", "v", "p", "u"):
        np.testing.assert_allclose(shifted[key], sol[key], rtol=1e-12)
    scalar = riemann(SOD_L, SOD_R, GAMMA, 0.1, 0.2)
    assert scalar["rho"].shape == () and float(scalar["rho"]) == pytest.approx(0.42632, rel=1e-4)


def test_mirror_symmetry():
    # (L, R) at x equals (R-bar, L-bar) at -x with v reversed (Lax tube, shock + fan).
    left = {"rho": 0.445, "p": 3.528, "v": 0.698}
    right = {"rho": 0.5, "p": 0.571, "v": 0.0}
    x = np.linspace(-0.5, 0.5, 1001) + 1e-7  # avoid sampling exactly on a discontinuity
    a = riemann(left, right, GAMMA, x, 0.13)
    b = riemann({**right, "v": -right["v"]}, {**left, "v": -left["v"]}, GAMMA, -x, 0.13)
    np.testing.assert_allclose(a["rho"], b["rho"], rtol=1e-12)
    np.testing.assert_allclose(a["p"], b["p"], rtol=1e-12)
    np.testing.assert_allclose(a["v"], -b["v"], rtol=1e-12, atol=1e-14)
    assert a["pstar"] == pytest.approx(2.4661, rel=1e-4)


# --------------------------------------------------------------------------- extreme

def test_toro123_near_vacuum():
    left = {"rho": 1.0, "p": 0.4, "v": -2.0}
    right = {"rho": 1.0, "p": 0.4, "v": 2.0}
    x = np.linspace(-0.5, 0.5, 2001)
    sol = riemann(left, right, GAMMA, x, 0.15)
    for key in ("rho", "v", "p", "u"):
        assert np.all(np.isfinite(sol[key])), key
    assert np.all(sol["p"] >= 0.0) and np.all(sol["rho"] > 0.0)
    mid = np.abs(x) < 0.01
    assert np.all(sol["p"][mid] == pytest.approx(0.0018939, rel=1e-4))
    assert np.all(sol["p"][mid] < 0.002)
    assert sol["vstar"] == 0.0


def test_vacuum_generation():
    left = {"rho": 1.0, "p": 1.0, "v": -10.0}
    right = {"rho": 1.0, "p": 1.0, "v": 10.0}
    t = 0.1
    x = np.linspace(-2.0, 2.0, 4001)
    sol = riemann(left, right, GAMMA, x, t)
    for key in ("rho", "v", "p", "u"):
        assert np.all(np.isfinite(sol[key])), key
    assert sol["pstar"] == 0.0 and sol["vstar"] == 0.0
    assert np.all(sol["rho"] >= 0.0) and np.all(sol["p"] >= 0.0) and np.all(sol["u"] >= 0.0)
    # Vacuum between the fan tails uL + 2c/(g-1) and uR - 2c/(g-1) (Toro §4.6).
    front = (-10.0 + 2.0 * math.sqrt(GAMMA) / (GAMMA - 1.0)) * t
    vac = np.abs(x) < -front - 1e-9
    assert vac.sum() > 100
    assert np.all(sol["rho"][vac] == 0.0) and np.all(sol["p"][vac] == 0.0)
    assert np.all(sol["u"][vac] == 0.0)
    assert np.all(sol["rho"][np.abs(x) > -front + 1e-3] > 0.0)
    # undisturbed beyond the fan heads
    far = np.abs(x) > (10.0 + math.sqrt(GAMMA)) * t + 1e-9
    assert np.all(sol["rho"][far] == 1.0)


def test_leblanc():
    g = 5.0 / 3.0
    left = {"rho": 1.0, "p": (g - 1.0) * 1.0 * 0.1, "v": 0.0}
    right = {"rho": 1e-3, "p": (g - 1.0) * 1e-3 * 1e-7, "v": 0.0}
    x = np.linspace(0.0, 9.0, 90001)
    sol = riemann(left, right, g, x, 6.0, x_interface=3.0)
    assert sol["pstar"] == pytest.approx(5.156e-4, rel=1e-3)
    assert sol["vstar"] == pytest.approx(0.6218, rel=1e-3)
    i = np.nonzero(sol["rho"] > 2e-3)[0][-1]
    assert x[i] == pytest.approx(7.97, abs=0.01)  # formulation §7
    assert sol["rho"][i] == pytest.approx(4e-3, rel=1e-3)  # (g+1)/(g-1) rhoR, strong shock
    assert np.all(np.isfinite(sol["u"]))


# --------------------------------------------------------------------------- validation

@pytest.mark.parametrize("side,key,val", [("left", "rho", 0.0), ("left", "p", -1.0),
                                          ("right", "rho", -0.1), ("right", "p", 0.0)])
def test_nonpositive_state_rejected(side, key, val):
    left, right = dict(SOD_L), dict(SOD_R)
    (left if side == "left" else right)[key] = val
    with pytest.raises(ValueError, match=f"{side} state '{key}' must be positive"):
        riemann(left, right, GAMMA, [0.0], 0.1)


def test_bad_inputs_rejected():
    with pytest.raises(ValueError, match="gamma must be > 1"):
        riemann(SOD_L, SOD_R, 1.0, [0.0], 0.1)
    with pytest.raises(ValueError, match="t must be >= 0"):
        riemann(SOD_L, SOD_R, GAMMA, [0.0], -0.1)
    with pytest.raises(ValueError, match="right state is missing the key 'v'"):
        riemann(SOD_L, {"rho": 1.0, "p": 1.0}, GAMMA, [0.0], 0.1)
    with pytest.raises(ValueError, match="left state 'p' must be finite"):
        riemann({**SOD_L, "p": float("nan")}, SOD_R, GAMMA, [0.0], 0.1)
