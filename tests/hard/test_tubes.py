"""Classic tubes against the exact Riemann solution: Lax and Toro's 123 (near vacuum)."""
import numpy as np
import pytest

import gsph
from conftest import run_checked
from gsph.compare import l1_errors

# measured L1(rho) at the default resolution (order 1 / order 2), the same to 2% for the
# exact, HLLC and two-shock solvers: Lax 9.4e-3 / 8.0e-3, Toro-123 1.29e-2 / 5.4e-3 (5.5e-3
# HLLC); the bounds leave 1.5x room and require order 2 < order 1
BOUNDS = {"lax": (1.5e-2, 1.2e-2), "toro123": (2.0e-2, 8.0e-3)}


@pytest.mark.parametrize("riemann", ["exact", "hllc", "two_shock"])
@pytest.mark.parametrize("name", sorted(BOUNDS))
def test_tube_matches_the_exact_solution(name, riemann):
    errs = []
    for order in (1, 2):
        scene = getattr(gsph.problems, name)()
        sim, ds = run_checked(scene, hydro=gsph.hydro.Godunov(order=order, riemann=riemann))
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


def test_woodward_colella_blast_waves():
    """Two blast waves between reflecting walls (no closed-form solution). At t = 0.038 the
    grid reference of Woodward & Colella (1984) has the density shell (peak about 6)
    between x = 0.77 and 0.80 and the shocks at 0.65 and 0.87."""
    _, ds = run_checked(gsph.problems.woodward_colella(n=400))
    x, rho, v = ds["x"].values[:, 0], ds["rho"].values, ds["v"].values[:, 0]
    k = np.argmax(rho)
    assert 0.75 < x[k] < 0.81 and 5.0 < rho[k] < 7.5
    # the velocity jumps of the two shocks: the steepest descent of v on either side of
    # the shell
    order = np.argsort(x)
    xo, dv = x[order][1:], np.diff(v[order])
    for side, expected in ((xo < 0.76, 0.65), (xo > 0.81, 0.87)):
        assert abs(xo[side][np.argmin(dv[side])] - expected) < 0.01
