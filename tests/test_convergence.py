"""Order of accuracy on a smooth flow: the simple wave against its exact solution.

With the Gaussian truncated at q_max = 3 (the default), a neighbour crossing the cut-off
changes a pair force by ~1e-3 of its size, which on this wave (A = 0.01) leaves an error
floor of ~0.6% of the amplitude from n ~ 128 on (measured: 0.59%, 0.92%, 2.2% at n = 128,
256, 512 for order 2). Smooth-flow convergence is therefore measured with q_max = 4, where
the cut-off jump is 1e-7 of the peak.
"""
import numpy as np
import pytest

import gsph
from gsph.compare import l1_errors
from gsph.kernels import Gaussian


def _order(hydro, ns, amplitude=1e-2):
    errs = []
    for n in ns:
        scene = gsph.problems.simple_wave(n=n, amplitude=amplitude)
        sim = gsph.Simulation(scene, hydro=hydro)
        sim.run(scene.t_end, progress=False)
        errs.append(l1_errors(sim.snapshot(), scene)["v"] / amplitude)
    slope = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    return slope, errs


def test_simple_wave_exact_solution_is_consistent():
    """The characteristic solution conserves mass and keeps J- uniform."""
    x = np.linspace(0, 1, 4001)
    s = gsph.analytic.simple_wave(x, 0.8, 0.05, 5 / 3)
    c = np.sqrt(5 / 3 * s["p"] / s["rho"])
    j_minus = s["v"] - 2 * c / (2 / 3)
    assert np.ptp(j_minus) < 1e-12
    mass = np.trapezoid(s["rho"], x) if hasattr(np, "trapezoid") else np.trapz(s["rho"], x)
    s0 = gsph.analytic.simple_wave(x, 0.0, 0.05, 5 / 3)
    mass0 = np.trapezoid(s0["rho"], x) if hasattr(np, "trapezoid") else np.trapz(s0["rho"], x)
    assert mass == pytest.approx(mass0, rel=1e-9)
    with pytest.raises(ValueError, match="broken"):
        gsph.analytic.simple_wave(x, 20.0, 0.05, 5 / 3)


def test_second_order_godunov_converges_at_second_order():
    """Measured: L1(v)/A = 1.46e-2, 3.87e-3, 7.9e-4 at n = 64, 128, 256 (order 2.1)."""
    slope, errs = _order(gsph.hydro.Godunov(order=2, kernel=Gaussian(q_max=4.0)),
                         [64, 128, 256])
    assert slope >= 1.8, errs
    assert errs[-1] < 2e-3


def test_hancock_predictor_converges_at_second_order():
    """Measured: 2.35e-2, 6.65e-3, 2.21e-3 at n = 64, 128, 256 (order 1.71): less accurate
    on sound waves than the characteristic states of I02, which it trades for no
    dissipation of steady shear."""
    slope, errs = _order(gsph.hydro.Godunov(order=2, predictor="hancock",
                                            kernel=Gaussian(q_max=4.0)), [64, 128, 256])
    assert slope >= 1.5, errs
    assert errs[-1] < 4e-3


def test_first_order_godunov_converges_at_first_order():
    """Measured: 0.135, 0.072, 0.037 at n = 64, 128, 256 (order 0.94)."""
    slope, errs = _order(gsph.hydro.Godunov(order=1, kernel=Gaussian(q_max=4.0)),
                         [64, 128, 256])
    assert 0.8 <= slope <= 1.2, errs
