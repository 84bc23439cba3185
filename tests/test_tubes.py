"""Classic tubes against the exact Riemann solution: Lax and Toro's 123 (near vacuum)."""
import numpy as np
import pytest

import gsph
from gsph.compare import l1_errors

# measured L1(rho) at the default resolution (order 1 / order 2): Lax 9.4e-3 / 8.0e-3,
# Toro-123 1.29e-2 / 5.4e-3; the bounds leave 1.5x room and require order 2 < order 1
BOUNDS = {"lax": (1.5e-2, 1.2e-2), "toro123": (2.0e-2, 8.0e-3)}


@pytest.mark.parametrize("name", sorted(BOUNDS))
def test_tube_matches_the_exact_solution(name):
    errs = []
    for order in (1, 2):
        scene = getattr(gsph.problems, name)()
        sim = gsph.Simulation(scene, hydro=gsph.hydro.Godunov(order=order))
        sim.run(scene.t_end, progress=False)
        ds = sim.snapshot()
        assert np.all(ds["rho"].values > 0) and np.all(ds["u"].values > 0)
        x = ds["x"].values[np.argsort(sim.ids), 0]
        assert np.all(np.diff(x) > 0), "particles changed order"
        e = sim.diagnostics()["E_tot"].values
        assert np.max(np.abs(e / e[0] - 1)) < 1e-12
        lo, hi = scene.box.lo[0], scene.box.hi[0]
        err = l1_errors(ds, scene, x_range=(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)))
        assert err["rho"] < BOUNDS[name][order - 1], (order, err)
        errs.append(err["rho"])
    assert errs[1] < errs[0]


def test_toro123_keeps_the_near_vacuum_positive():
    scene = gsph.problems.toro123()
    sim = gsph.Simulation(scene)
    sim.run(scene.t_end, progress=False)
    ds = sim.snapshot()
    # the two particles next to the centre, where the exact solution has P* = 1.89e-3 and
    # rho* = 0.0219 (the kernel smooths the minimum upwards)
    centre = np.argsort(np.abs(ds["x"].values[:, 0]))[:2]
    assert np.all(ds["p"].values[centre] > 0) and np.all(ds["p"].values[centre] < 0.02)
    assert np.all(ds["rho"].values[centre] > 0) and np.all(ds["rho"].values[centre] < 0.1)
