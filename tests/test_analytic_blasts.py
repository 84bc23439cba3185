"""The Sedov-Taylor and Noh solutions (gsph.analytic): constants, conservation, jumps."""
import math

import numpy as np
import pytest

from gsph.analytic import noh, sedov, sedov_xi0


@pytest.mark.parametrize("gamma,dim,xi0", [(1.4, 3, 1.0328), (5 / 3, 3, 1.1517),
                                           (1.4, 2, 1.0040), (5 / 3, 2, 1.1538)])
def test_sedov_constant_matches_the_similarity_integration(gamma, dim, xi0):
    # values of formulation §7 (integrated independently, 5 significant digits)
    assert sedov_xi0(gamma, dim) == pytest.approx(xi0, rel=1e-4)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("gamma", [1.4, 5 / 3])
def test_sedov_profile_holds_the_blast_energy_and_jump(dim, gamma):
    t, energy, rho0 = 0.05, 2.0, 1.5
    rs = sedov([0.0], t, energy, rho0, gamma, dim)["r_shock"]
    r = np.linspace(0.0, rs, 400001)[:-1] + rs / 800000
    s = sedov(r, t, energy, rho0, gamma, dim)
    shell = {1: 2.0, 2: 2 * math.pi * r, 3: 4 * math.pi * r**2}[dim]
    e = np.sum((0.5 * s["rho"] * s["v"] ** 2 + s["p"] / (gamma - 1)) * shell) * (rs / 400000)
    assert e == pytest.approx(energy, rel=2e-3)
    m = np.sum(s["rho"] * shell) * (rs / 400000)
    m0 = rho0 * {1: 2 * rs, 2: math.pi * rs**2, 3: 4 / 3 * math.pi * rs**3}[dim]
    assert m == pytest.approx(m0, rel=2e-3)  # the swept-up mass is all inside the shock
    just = sedov([rs * (1 - 1e-9)], t, energy, rho0, gamma, dim)
    assert just["rho"][0] == pytest.approx(rho0 * (gamma + 1) / (gamma - 1), rel=1e-6)
    out = sedov([rs * 1.01], t, energy, rho0, gamma, dim)
    assert out["rho"][0] == rho0 and out["p"][0] == 0.0


def test_noh_solution():
    s = noh([0.1, 0.3, 0.5], t=0.6, dim=3)
    assert s["r_shock"] == pytest.approx(0.2)
    assert s["rho"][0] == pytest.approx(64.0)
    assert s["rho"][1] == pytest.approx((1 + 0.6 / 0.3) ** 2)
    assert s["p"][0] == pytest.approx(2 / 3 * 64 * 0.5)
    assert s["v"][2] == -1.0
    with pytest.raises(ValueError):
        noh([0.1], t=0.1, dim=4)
