"""The 1D spherical Lagrangian Evrard reference (benchmarks/evrard_reference.py).

Energy conservation, the exact pressure-free collapse of a uniform sphere (cycloid) and the
rarefaction head of a gas sphere expanding into vacuum.
"""
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("evrard_reference",
                                               ROOT / "benchmarks" / "evrard_reference.py")
ref = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = ref  # numba's cache finds the kernels' module by name
_spec.loader.exec_module(ref)

GAMMA = 5.0 / 3.0


def uniform_sphere(n, u0):
    """Equal-mass shells of a uniform sphere, M = R = 1: interface k at (k / n)^(1/3)."""
    return (np.arange(n + 1) / n) ** (1.0 / 3.0), np.full(n, 1.0 / n), np.full(n, u0)


def test_evrard_energy_conserved_and_peaks_near_reference():
    """400 shells to t = 1.5 (through the bounce): the compatible update and the discrete
    gradient gravity keep E_tot to round-off (measured 1.2e-14; bound 1e-12), and the peaks
    lie near the recorded finest run: the shell-count error at 400 shells, measured -0.54%
    (max E_th), -0.93% (max E_kin), -0.53% (min E_pot), peak times within 9e-4."""
    res = ref.evrard(400, t_end=1.5, n_out=151)
    assert res["max_rel_energy_error"] < 1e-12
    e_tot = res["E_th"] + res["E_kin"] + res["E_pot"]
    np.testing.assert_allclose(e_tot, res["E_tot"], rtol=0, atol=1e-14)
    assert res["E_tot"][0] == pytest.approx(-2.0 / 3.0 + 0.05, abs=1e-4)  # -2/3 + u
    best = ref.load_reference()
    assert best["n_shells"] >= 2000
    assert set(best) >= {"time", "E_th", "E_kin", "E_pot", "E_tot"}
    for key in ("E_th_max", "E_kin_max", "E_pot_min"):
        assert res["peaks"][key] == pytest.approx(best["peaks"][key], rel=0.015)
    for key in ("t_E_th_max", "t_E_kin_max", "t_E_pot_min"):
        assert res["peaks"][key] == pytest.approx(best["peaks"][key], abs=0.003)


def cycloid(t, gm=1.0, r0=1.0):
    """Radius of a pressure-free shell falling from rest at r0 with mass gm inside:
    r = r0 cos^2(beta), t = sqrt(r0^3 / (2 G M)) (beta + sin(beta) cos(beta))."""
    beta = np.linspace(0.0, 0.5 * np.pi, 200001)
    t_beta = np.sqrt(r0**3 / (2.0 * gm)) * (beta + np.sin(beta) * np.cos(beta))
    return r0 * np.cos(np.interp(t, t_beta, beta)) ** 2


def test_cold_uniform_collapse_follows_cycloid():
    """u = 1e-8: every shell of a uniform sphere falls on the same cycloid and reaches the
    centre at t_ff = pi/2 sqrt(R^3/(2 G M)). Up to 0.9 t_ff (r = 0.35) an interior shell
    (the mass inside it exact) is within 1.2e-4 (time-step error, second order: 9.4e-5 at
    cfl 0.25, 2.4e-5 at 0.125); the surface shell, which feels the thin-shell M = 1 - m/4,
    within 4e-3 (measured 3.4e-3 with 200 shells, 1.7e-3 with 400)."""
    n = 200
    r, m, u = uniform_sphere(n, 1e-8)
    t_ff = 0.5 * np.pi * np.sqrt(0.5)
    t = np.linspace(0.0, 0.9 * t_ff, 7)
    exact = cycloid(t)
    assert exact[-1] == pytest.approx(0.3514, abs=1e-4)
    errors = []
    for cfl in (0.25, 0.125):
        res = ref.run(r, m, u, t, cfl=cfl, keep_radii=True)
        errors.append(np.abs(res["radii"][:, n // 2] / (r[n // 2] * exact) - 1.0).max())
        np.testing.assert_allclose(res["radii"][:, -1], exact, rtol=4e-3)
        np.testing.assert_allclose(res["radii"][:, 1] / r[1], res["radii"][:, n // 2] / r[n // 2],
                                   rtol=1e-9)  # homologous: q stays off
    assert errors[0] < 1.2e-4
    assert errors[0] / errors[1] > 3.5  # second order in dt


def test_rarefaction_head_moves_at_sound_speed():
    """No gravity, uniform pressure into vacuum: the rarefaction head moves inward at c0
    (a characteristic of the undisturbed gas in any geometry), so at t = 0.5 (c0 = 1) the
    gas inside r = 0.4 is untouched and |v| first passes 0.01 c0 at r = 0.5 +- 0.01
    (measured 0.493, 0.500, 0.503 with 100, 200, 400 shells); E_th + E_kin is conserved."""
    n = 200
    r, m, u = uniform_sphere(n, 1.0 / (GAMMA * (GAMMA - 1.0)))  # c0 = 1
    res = ref.run(r, m, u, [0.0, 0.5], G=0.0)
    assert np.abs(res["v"][r < 0.4]).max() < 1e-6
    np.testing.assert_allclose(res["u"][r[1:] < 0.4], u[0], rtol=1e-6)
    head = r[np.argmax(np.abs(res["v"]) > 0.01)]
    assert head == pytest.approx(0.5, abs=0.01)
    assert res["v"][-1] > 2.0  # the surface accelerates outward, towards 2 c0/(gamma - 1)
    assert res["E_pot"][-1] == 0.0 and res["max_rel_energy_error"] < 1e-12


def test_bad_input_is_refused():
    r, m, u = uniform_sphere(10, 0.1)
    with pytest.raises(ValueError, match="r must increase"):
        ref.run(r[::-1], m, u, [0.0, 1.0])
    with pytest.raises(ValueError, match="positive"):
        ref.run(r, m, -u, [0.0, 1.0])
    with pytest.raises(ValueError, match="non-finite"):
        ref.run(r, m, np.full(10, np.nan), [0.0, 1.0])
    with pytest.raises(ValueError, match="increasing times"):
        ref.run(r, m, u, [1.0, 0.0])
