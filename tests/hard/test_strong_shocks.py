"""Strong shocks stay stable and land on the exact plateaus (formulation §7).

The I02 extreme tube (p 3000 | 1e-7, gamma 5/3, Mach 1e5), a pressure ratio of 1e10
(gamma 1.4, Mach 6e4) and two colliding cold streams (Mach 1e4) with 100 particles on the
left, for both orders (second order with both predictors) and every Riemann solver:
after every step u > 0, everything finite and every particle still in its place
(``run_checked``); energy conserved to round-off (mirror walls do no work); the shocked
plateau within 2% of the exact Riemann solution.
"""
import numpy as np
import pytest

import gsph
from conftest import run_checked
from gsph.compare import exact_profiles

# scene, end time, x range of the shocked plateau at the end time
CASES = {
    "i02_extreme": (lambda: gsph.problems.i02_extreme(n=100, x_range=(-0.5, 0.5)), 0.01,
                    (0.33, 0.38)),
    "pressure_ratio": (lambda: gsph.problems.pressure_ratio(n=100), 0.012, (0.245, 0.27)),
    "cold_collision": (lambda: gsph.problems.cold_collision(n=100), 0.4, (-0.06, 0.06)),
}


@pytest.mark.parametrize("riemann", ["exact", "hllc", "two_shock"])
@pytest.mark.parametrize("order,predictor", [(1, "characteristic"), (2, "characteristic"),
                                             (2, "hancock")])
@pytest.mark.parametrize("case", sorted(CASES))
def test_strong_shock_is_stable_and_accurate(case, order, predictor, riemann):
    make, t_end, shell = CASES[case]
    scene = make()
    hydro = gsph.hydro.Godunov(order=order, riemann=riemann, predictor=predictor)
    _, ds = run_checked(scene, hydro=hydro, t_end=t_end)
    x = ds["x"].values[:, 0]
    sel = (x > shell[0]) & (x < shell[1])
    exact = exact_profiles(scene, np.array([0.5 * sum(shell)]), t_end)
    assert abs(np.median(ds["p"].values[sel]) / exact["p"][0] - 1) < 0.02
    assert abs(np.median(ds["rho"].values[sel]) / exact["rho"][0] - 1) < 0.02


@pytest.mark.parametrize("case", ["pressure_ratio", "cold_collision"])
def test_a_sharp_jump_lets_two_particles_pass(case):
    """Why these two tubes start from a ramp: with the sharp jump (smooth=0) two particles
    at the interface pass each other within the first 20 steps (the pair force vanishes
    as r -> 0, and h cannot follow the 6x compression of the first pair in time)."""
    scene = getattr(gsph.problems, case)(n=100, smooth=0.0)
    with pytest.raises(AssertionError, match="passed each other"):
        run_checked(scene, t_end=0.01)
