"""Strong shocks stay stable and land on the exact plateaus (formulation §7).

The I02 extreme tube (p 3000 | 1e-7, gamma 5/3, Mach 1e5), a pressure ratio of 1e10
(gamma 1.4, Mach 6e4) and two colliding cold streams (Mach 1e4) with 100 particles on the
left: no NaN, positive density and energy throughout (the run raises otherwise), energy
conserved to round-off (mirror walls do no work) and the shocked plateau within 2% of the
exact Riemann solution, for both orders and every Riemann solver.
"""
import numpy as np
import pytest

import gsph
from conftest import run_checked
from gsph.compare import exact_profiles

CASES = {
    "i02_extreme": (dict(rho=1, p=3000, v=0), dict(rho=1, p=1e-7, v=0), 5 / 3, 0.01, (0.33, 0.38)),
    "p_ratio_1e10": (dict(rho=1, p=1000, v=0), dict(rho=1, p=1e-7, v=0), 1.4, 0.012, (0.245, 0.27)),
    "cold_collision": (dict(rho=1, p=1e-8, v=1), dict(rho=1, p=1e-8, v=-1), 1.4, 0.4, (-0.06, 0.06)),
}


@pytest.mark.parametrize("riemann", ["exact", "hllc", "two_shock"])
@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("case", sorted(CASES))
def test_strong_shock_is_stable_and_accurate(case, order, riemann):
    left, right, gamma, t_end, shell = CASES[case]
    scene = gsph.problems.shock_tube(left, right, n=100, gamma=gamma)
    _, ds = run_checked(scene, hydro=gsph.hydro.Godunov(order=order, riemann=riemann),
                        t_end=t_end)
    x = ds["x"].values[:, 0]
    sel = (x > shell[0]) & (x < shell[1])
    exact = exact_profiles(scene, np.array([0.5 * sum(shell)]), t_end)
    assert abs(np.median(ds["p"].values[sel]) / exact["p"][0] - 1) < 0.02
    assert abs(np.median(ds["rho"].values[sel]) / exact["rho"][0] - 1) < 0.02
