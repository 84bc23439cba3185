"""The pair force of gsph.hydro.godunov.pair_fluxes against a numerical quadrature of the
Inutsuka (2002) pair integral: V2_ij(h) = integral of V(s)^2 over the product of the two
particles' kernels (eqs. 51-64), a Gaussian of width h/sqrt2 centred on the pair midpoint,
with V = 1/rho interpolated along the pair axis (constant, linear, cubic Hermite)."""
import math

import numpy as np
import pytest

from gsph.hydro.godunov import INTERPOLATIONS, Godunov, pair_fluxes
from gsph.hydro.riemann import EXACT
from gsph.kernels import Gaussian


def hermite(vi, vj, dvi, dvj, r):
    """Cubic with V(r/2) = vi, V(-r/2) = vj and slopes dvi, dvj there (i at +r/2), from
    the 4x4 linear system (independent of the code's closed-form coefficients)."""
    a = np.array([[s ** 3, s ** 2, s, 1.0] for s in (0.5 * r, -0.5 * r)]
                 + [[3 * s ** 2, 2 * s, 1.0, 0.0] for s in (0.5 * r, -0.5 * r)])
    return np.linalg.solve(a, [vi, vj, dvi, dvj])


def quadrature_v2(coef, h, n=200001):
    """Mean of V(s)^2 over the weight exp(-2 s^2/h^2) (the product of the Gaussians of
    width h about x_i and x_j, projected on the pair axis), by the trapezoid rule out to
    12 widths (the integrand is smooth and decays as exp(-s^2/sigma^2))."""
    sigma = h / math.sqrt(2.0)
    s = np.linspace(-12 * sigma, 12 * sigma, n)
    wgt = np.exp(-s ** 2 / sigma ** 2)
    v = np.polyval(coef, s)
    f = v * v * wgt
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(s)) / (sigma * math.sqrt(math.pi)))


def pair_force(interp, rho, grad_rho, h, dx, p=1.0, dim=3):
    """|G| of one pair (order 1, equal pressures at rest: P* = p) and the kernel factors
    g_K = norm (2 h_K^2)^(-d/2) exp(-r^2 / 2 h_K^2) / h_K^2 of I02 eq. 67."""
    kern = Gaussian()
    norm = kern.norm(dim)
    dx = np.asarray(dx, float).reshape(1, 3)
    r = np.array([np.linalg.norm(dx)])
    rho = np.asarray(rho, float)
    p_arr = np.full(2, p)
    c = np.sqrt(5 / 3 * p_arr / rho)
    zero3 = np.zeros((2, 3))
    pos = np.zeros((2, 3))
    pos[0] = dx[0]  # pos[0] - pos[1] == dx exactly
    acc = np.empty((2, 3))
    work = np.empty(2)
    pair_fluxes(1, np.array([0], np.int32), np.array([1], np.int32), pos, np.zeros(3),
                np.full(3, np.inf), np.arange(2, dtype=np.int32), rho, p_arr, c, zero3.copy(),
                np.asarray(h, float), np.asarray(grad_rho, float), zero3.copy(),
                np.zeros((2, 3, 3)), 0.0, 5 / 3, 1, INTERPOLATIONS[interp], EXACT, 1, 0, 3.0,
                dim, norm, kern.q_max, kern.code, zero3.copy(), 2, np.ones(2), acc, work,
                np.empty((5, 0)), acc, Godunov(kernel=kern)._moment_table(dim))
    g = -acc[:1]  # acc_i = -m_j P* G_ij with m_j = 1
    fac = [norm * (2 * hk * hk) ** (-0.5 * dim) * math.exp(-0.5 * r[0] ** 2 / hk ** 2) / hk ** 2
           for hk in h]
    return np.linalg.norm(g[0]), fac, r[0], g[0] / np.linalg.norm(g[0]), dx[0] / r[0]


CASES = {
    # rho_i, rho_j, e.grad rho_i, e.grad rho_j (along the pair axis), h_i, h_j
    "equal_h": (1.3, 0.8, 2.0, 1.5, 0.1, 0.1),
    "unequal_h": (1.3, 0.8, 2.0, 1.5, 0.09, 0.12),
    "steep": (4.0, 0.5, 30.0, 2.0, 0.1, 0.15),
}


@pytest.mark.parametrize("interp", ["none", "linear", "cubic"])
@pytest.mark.parametrize("case", CASES)
def test_pair_force_matches_the_quadrature_of_the_pair_integral(case, interp):
    rho_i, rho_j, dri, drj, hi, hj = CASES[case]
    e = np.array([0.48, -0.6, 0.64])  # a unit vector off the axes
    r = 0.13
    grad = np.array([dri * e, drj * e])  # gradients along the axis only
    force, fac, rr, axis, e_code = pair_force(interp, [rho_i, rho_j], grad, [hi, hj], r * e)
    # at rest along the pair axis: G_ij = -|G| e_ij (I02 eq. 67, grad_i W points to j)
    assert np.allclose(axis, -e_code, rtol=0, atol=1e-15)
    vi, vj = 1 / rho_i, 1 / rho_j
    if interp == "none":
        v2 = [0.5 * (vi * vi + vj * vj)] * 2
    else:
        if interp == "linear":
            coef = [0.0, 0.0, (vi - vj) / r, 0.5 * (vi + vj)]
        else:
            coef = hermite(vi, vj, -dri * vi * vi, -drj * vj * vj, r)
        v2 = [quadrature_v2(coef, hk) for hk in (hi, hj)]
        # these cases keep the cubic (its mean of V^2 within the end values squared)
        assert all(min(vi, vj) ** 2 <= x <= max(vi, vj) ** 2 for x in v2)
    expected = 1.0 * rr * (v2[0] * fac[0] + v2[1] * fac[1])
    assert force == pytest.approx(expected, rel=1e-12)


def test_cubic_that_overshoots_falls_back_to_linear():
    """An S-shaped cubic (end slopes far below the secant) whose Gaussian mean of V^2 lies
    outside [min V^2, max V^2] is replaced by the linear profile."""
    rho_i, rho_j, h = 1.3, 0.8, 0.2
    e = np.array([1.0, 0.0, 0.0])
    r = 0.1
    grad = np.array([-0.01 * e, -0.01 * e])
    force, fac, rr, _, _ = pair_force("cubic", [rho_i, rho_j], grad, [h, h], r * e)
    vi, vj = 1 / rho_i, 1 / rho_j
    cubic = quadrature_v2(hermite(vi, vj, 0.01 * vi * vi, 0.01 * vj * vj, r), h)
    assert not (min(vi, vj) ** 2 <= cubic <= max(vi, vj) ** 2)
    linear = quadrature_v2([0.0, 0.0, (vi - vj) / r, 0.5 * (vi + vj)], h)
    assert force == pytest.approx(rr * linear * (fac[0] + fac[1]), rel=1e-12)
