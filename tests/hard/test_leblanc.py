"""Leblanc tube (density ratio 1e3, pressure ratio 1e9, gamma 5/3) against the exact solution.

gsph.problems.leblanc(n=1000): 1000 + 197 particles, right spacing 10x the left, the jump
graded over 4 particles, each side on its own adiabat (see its docstring). Exact
(gsph.analytic.riemann): P* = 5.1558e-4, v* = 0.62184, rarefaction tail at 5.975, contact
at 6.731, shock at 7.9747.
"""
import numpy as np
import pytest

import gsph
from conftest import run_checked
from gsph.compare import front_radius, l1_errors

P_STAR, V_STAR, X_SHOCK = 5.1557792765097e-4, 0.6218386713917345, 7.97471

# Measured at n = 1000 (exact / hllc / two_shock; order 1 | order 2), relative to the exact
# star state: median v in the rarefied star gas (6.05 < x < 6.6, 9 | 11 particles)
# +1.50/+1.62/+1.50% | +0.02/+0.04%; median p there +2.5/+3.2/+2.5% | +0.58/+0.46%; in the
# shell (7.0 < x < 7.6) v +1.98/+2.15/+1.98% | +0.006%, p +3.8/+4.1/+3.8% | -0.05%.
# Shock (v = v*/2) at 8.096/8.086/8.096 | 7.962/7.964/7.962 (exact 7.9747): order 1 heats
# the shell and runs ahead (8.09 still at n = 2000), order 2 lags by the graded start
# (7.965 at n = 2000). L1 over 0.5 < x < 8.5: rho 4.7e-3 | 4.6e-3, v 1.3e-2 | 2.7e-3,
# p 4.5e-4 | 3.9e-4; v over the rarefaction (0.5, 5.9) 2.2e-3 | 2.4e-3. Energy drift
# <= 3.9e-15. The bounds leave about 1.5x room (at least 1e-3 on the plateaus).
BOUNDS = {
    1: dict(v_star=0.025, p_star=0.05, v_shell=0.033, p_shell=0.062, shock=(-0.05, 0.18),
            rho=7.0e-3, v=2.0e-2, p=6.8e-4, v_fan=3.4e-3),
    2: dict(v_star=1e-3, p_star=0.009, v_shell=1e-3, p_shell=1e-3, shock=(-0.02, 0.02),
            rho=7.0e-3, v=4.1e-3, p=5.8e-4, v_fan=3.5e-3),
}


@pytest.mark.parametrize("riemann", ["exact", "hllc", "two_shock"])
@pytest.mark.parametrize("order", [1, 2])
def test_leblanc_matches_the_exact_solution(order, riemann):
    scene = gsph.problems.leblanc(n=1000)
    # no NaN, rho, p, u > 0, energy to 1e-12 (and in 1D no particle passes another)
    sim, ds = run_checked(scene, hydro=gsph.hydro.Godunov(order=order, riemann=riemann))
    x_by_id = ds["x"].values[np.argsort(sim.ids), 0]
    assert np.all(np.diff(x_by_id) > 0), "particles changed order"
    b = BOUNDS[order]
    x, v, p = ds["x"].values[:, 0], ds["v"].values[:, 0], ds["p"].values
    star = (x > 6.05) & (x < 6.6)
    shell = (x > 7.0) & (x < 7.6)
    assert star.sum() >= 6 and shell.sum() >= 30
    assert abs(np.median(v[star]) / V_STAR - 1) < b["v_star"]
    assert abs(np.median(p[star]) / P_STAR - 1) < b["p_star"]
    assert abs(np.median(v[shell]) / V_STAR - 1) < b["v_shell"]
    assert abs(np.median(p[shell]) / P_STAR - 1) < b["p_shell"]
    x_shock = front_radius(np.sort(x), v[np.argsort(x)], 0.5 * V_STAR)
    assert b["shock"][0] < x_shock - X_SHOCK < b["shock"][1]
    err = l1_errors(ds, scene, x_range=(0.5, 8.5))
    for key in ("rho", "v", "p"):
        assert err[key] < b[key], (key, err)
    assert l1_errors(ds, scene, x_range=(0.5, 5.9))["v"] < b["v_fan"]


def test_leblanc_scene():
    scene = gsph.problems.leblanc(n=1000)
    a = scene.particles.arrays
    assert scene.particles.n == 1197 and scene.t_end == 6.0
    x = a.pos[:, 0]
    assert np.all(np.diff(x) > 0) and 0 < x[0] and x[-1] < 9
    # the ramp keeps mass and thermal energy near the sharp tube (3.006, 0.3): measured
    # -0.81% and -1.13%
    assert abs(a.mass.sum() / 3.006 - 1) < 0.012
    assert abs(np.sum(a.mass * a.u) / 0.3 - 1) < 0.015
    with pytest.raises(ValueError):
        gsph.problems.leblanc(n=10)
