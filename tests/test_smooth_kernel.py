"""The Gaussian with a smooth cut-off as the density, gradient and force kernel
(gsph.kernels.Gaussian(cut="smooth")): normalisation, continuity at the cut-off, the
convergence it restores on a smooth 2D flow, and conservation."""
import math

import numpy as np
import pytest

import gsph
from conftest import periodic_box
from gsph.analytic import simple_wave
from gsph.kernels import Gaussian

SMOOTH = Gaussian(cut="smooth")


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("q_max", [2.0, 3.0])
def test_smooth_kernel_integrates_to_one_and_vanishes_smoothly(dim, q_max):
    k = Gaussian(q_max=q_max, cut="smooth")
    r = np.linspace(0.0, q_max, 200001)
    shell = {1: 2.0, 2: 2.0 * math.pi * r, 3: 4.0 * math.pi * r * r}[dim]
    f = k.w(r, 1.0, dim) * shell
    assert np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(r)) == pytest.approx(1.0, abs=1e-9)
    # W and dW/dr are continuous (zero) at the cut-off, and dW/dr is W's derivative
    edge = np.array([q_max * (1 - 1e-6), q_max])  # W ~ d^2 and W' ~ d at distance d
    assert np.all(np.abs(k.w(edge, 1.0, dim)) < 1e-12 * k.w(0.0, 1.0, dim))
    steepest = np.max(np.abs(k.dw_dr(r, 1.0, dim)))
    assert np.all(np.abs(k.dw_dr(edge, 1.0, dim)) < 1e-5 * steepest)
    x = np.linspace(0.1, q_max - 0.1, 7)
    numeric = (k.w(x + 1e-6, 1.0, dim) - k.w(x - 1e-6, 1.0, dim)) / 2e-6
    np.testing.assert_allclose(k.dw_dr(x, 1.0, dim), numeric, rtol=1e-6)


def _acceleration_error(n, hydro):
    """Mean error of the first step's acceleration on a plane simple wave in a 2D periodic
    box against -dP/dx / rho, relative to its largest value."""
    sim = gsph.Simulation(gsph.problems.simple_wave(n=n, dim=2), hydro=hydro)
    x = sim.pos[:, 0].copy()
    v0 = sim.vel[:, 0].copy()
    dt = 1e-7
    sim.step(dt)
    acc = (sim.vel[:, 0] - v0) / dt

    def p(xx):
        return simple_wave(xx, 0.0, 0.01, 5 / 3)["p"]

    exact = -(p(x + 1e-6) - p(x - 1e-6)) / 2e-6 / simple_wave(x, 0.0, 0.01, 5 / 3)["rho"]
    return np.mean(np.abs(acc - exact)) / np.max(np.abs(exact))


def test_smooth_cut_off_restores_convergence_on_a_2d_plane_wave():
    """With the sharp cut the pressure force of a plane wave levels off at 1.3% (32^2:
    1.9%, 64^2: 1.35%, 128^2: 1.32%); cut off smoothly it converges at second order
    (1.45%, 0.40%, 0.16%)."""
    smooth = [_acceleration_error(n, gsph.hydro.Godunov(kernel=SMOOTH)) for n in (32, 64)]
    sharp = _acceleration_error(64, gsph.hydro.Godunov())
    assert smooth[1] < 0.006 and smooth[1] < 0.35 * smooth[0]
    assert smooth[1] < 0.4 * sharp


@pytest.mark.parametrize("hydro", [gsph.hydro.Godunov(kernel=SMOOTH),
                                   gsph.hydro.StandardSPH(kernel=SMOOTH)],
                         ids=["godunov", "sph"])
def test_smooth_kernel_conserves_energy_and_momentum(hydro):
    sim = gsph.Simulation(periodic_box(8, dim=3, amp_v=0.3), hydro=hydro)
    for _ in range(4):
        sim.step()
    d = sim.diagnostics()
    e = d["E_tot"].values
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-13
    assert np.max(np.abs(d["momentum"].values - d["momentum"].values[0])) < 1e-14


def test_smooth_kernel_config_round_trip_and_bad_cut():
    scheme = gsph.hydro.Godunov(kernel=SMOOTH)
    cfg = scheme.config()
    assert cfg["cut"] == "smooth"
    again = gsph.hydro.Godunov.from_config(cfg)
    assert again.kernel.smooth and again.config() == cfg
    assert "cut" not in gsph.hydro.Godunov().config()  # sharp configs stay as they were
    assert repr(SMOOTH) == "Gaussian(q_max=3.0, cut='smooth')"
    with pytest.raises(ValueError, match="cut must be 'sharp' or 'smooth'"):
        Gaussian(cut="soft")
