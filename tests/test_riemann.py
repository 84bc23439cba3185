"""Tests for the star-state Riemann solvers in gsph.hydro.riemann."""
import math

import numpy as np
import pytest

from gsph.hydro import riemann as rs
from gsph.hydro.riemann import (EXACT, HLLC, SOLVERS, TWO_SHOCK, exact_star, hllc_star,
                                solve, solver_code, two_shock_star)
from test_riemann_random import reference_star

CODES = (EXACT, HLLC, TWO_SHOCK)
KERNELS = {EXACT: exact_star, HLLC: hllc_star, TWO_SHOCK: two_shock_star}

G53 = 5.0 / 3.0
# (rhoL, pL, uL, rhoR, pR, uR, gamma); Leblanc's states are given as specific internal
# energy e, converted with p = (gamma - 1) rho e.
PROBLEMS = {
    "sod": (1.0, 1.0, 0.0, 0.125, 0.1, 0.0, 1.4),
    "tube1": (1.0, 1.0, 0.0, 0.5, 0.2, 0.0, 1.4),
    "lax": (0.445, 3.528, 0.698, 0.5, 0.571, 0.0, 1.4),
    "toro123": (1.0, 0.4, -2.0, 1.0, 0.4, 2.0, 1.4),
    "toro3": (1.0, 1000.0, 0.0, 1.0, 0.01, 0.0, 1.4),
    "i02_extreme": (1.0, 3000.0, 0.0, 1.0, 1e-7, 0.0, G53),
    "leblanc": (1.0, (G53 - 1.0) * 1.0 * 0.1, 0.0, 1e-3, (G53 - 1.0) * 1e-3 * 1e-7, 0.0, G53),
}
# Formulation notes §3 (exact solver), to the digits given there; tube1's v* (not given
# there) is the 5-digit value of the reference solve (test_riemann_random.reference_star).
# v* = 0.0: zero by symmetry.
STAR = {
    "sod": (0.30313, 0.92745),
    "tube1": (0.50986, 0.54277),
    "lax": (2.4661, 1.5287),
    "toro123": (0.0018939, 0.0),
    "toro3": (460.894, 19.5975),
    "i02_extreme": (1336.86, 31.665),
    "leblanc": (5.156e-4, 0.6218),
}
# Two more states of the HLLC accuracy test: the cold collision (formulation §7) and the
# pressure-ratio 1e10 tube of the validation page.
MORE = {
    "cold_collision": (1.0, 1e-8, 1.0, 1.0, 1e-8, -1.0, 1.4),
    "p_ratio_1e10": (1.0, 1.0, 0.0, 1.0, 1e-10, 0.0, 1.4),
}
ALL = {**PROBLEMS, **MORE}


def f_total(p, rhoL, pL, uL, rhoR, pR, uR, gamma):
    """Independent implementation of Toro's f(p) = f_L + f_R + du (eqs. 4.5-4.7).

    Returns f and the scale |f_L| + |f_R| + |du| + p|f'| used to judge round-off.
    """
    def fk(rho, pk):
        c = math.sqrt(gamma * pk / rho)
        if p > pk:
            a, b = 2.0 / ((gamma + 1.0) * rho), (gamma - 1.0) / (gamma + 1.0) * pk
            val = (p - pk) * math.sqrt(a / (p + b))
            der = math.sqrt(a / (p + b)) * (1.0 - (p - pk) / (2.0 * (b + p)))
        else:
            val = 2.0 * c / (gamma - 1.0) * ((p / pk) ** ((gamma - 1.0) / (2.0 * gamma)) - 1.0)
            der = (p / pk) ** (-(gamma + 1.0) / (2.0 * gamma)) / (rho * c)
        return val, der
    fl, dl = fk(rhoL, pL)
    fr, dr = fk(rhoR, pR)
    du = uR - uL
    return fl + fr + du, abs(fl) + abs(fr) + abs(du) + p * (dl + dr)


def extreme_cases():
    """Grid of extreme states: p ratios 1e-12..1e12, rho ratios 1e-6..1e6, strong
    approaching and receding flows (the latter generate vacuum)."""
    out = []
    for gamma in (1.4, G53):
        for pr in 10.0 ** np.arange(-12, 13, 4):
            for dr in 10.0 ** np.arange(-6, 7, 3):
                for du in (-1e4, -1e2, -3.0, -0.1, 0.0, 0.1, 3.0, 1e2, 1e4):
                    out.append((1.0, 1.0, -0.5 * du, float(dr), float(pr), 0.5 * du, gamma))
    return out


# --------------------------------------------------------------------------- names

def test_solver_codes():
    assert (EXACT, HLLC, TWO_SHOCK) == (0, 1, 2)
    assert SOLVERS == {"exact": 0, "hllc": 1, "two_shock": 2}
    for name, code in SOLVERS.items():
        assert solver_code(name) == code


def test_solver_code_unknown():
    with pytest.raises(ValueError, match="'roe'.*'exact', 'hllc', 'two_shock'"):
        solver_code("roe")


# --------------------------------------------------------------------------- exact

@pytest.mark.parametrize("name", list(STAR))
def test_exact_star_values(name):
    prob = PROBLEMS[name]
    pstar, vstar = exact_star(*prob)
    p_ref, v_ref = STAR[name]
    # the published digits: 1e-4 relative (5 significant figures)
    assert pstar == pytest.approx(p_ref, rel=1e-4)
    if v_ref == 0.0:
        assert abs(vstar) < 1e-12
    else:
        assert vstar == pytest.approx(v_ref, rel=1e-4)
    f, scale = f_total(pstar, *prob)
    assert abs(f) <= 1e-12 * scale


@pytest.mark.parametrize("name", list(ALL))
def test_exact_star_vs_reference(name):
    # against the independent long-double bisection: P* to 1e-10 relative, v* to 1e-10 of
    # the velocity scale |uL| + |uR| + cL + cR (these states are well conditioned)
    prob = ALL[name]
    rhoL, pL, uL, rhoR, pR, uR, gamma = prob
    p_ref, v_ref, _, vac = reference_star(np.array([prob]))
    assert not vac[0]
    pstar, vstar = exact_star(*prob)
    scale = abs(uL) + abs(uR) + math.sqrt(gamma * pL / rhoL) + math.sqrt(gamma * pR / rhoR)
    assert abs(pstar / float(p_ref[0]) - 1.0) <= 1e-10
    assert abs(vstar - float(v_ref[0])) <= 1e-10 * scale


def test_exact_tube1_mach():
    # I02 tube 1: shock Mach number 1.526 (Toro eq. 4.51 with p*/pR).
    rhoL, pL, uL, rhoR, pR, uR, gamma = PROBLEMS["tube1"]
    pstar, _ = exact_star(rhoL, pL, uL, rhoR, pR, uR, gamma)
    mach = math.sqrt((gamma + 1.0) / (2.0 * gamma) * pstar / pR + (gamma - 1.0) / (2.0 * gamma))
    assert mach == pytest.approx(1.526, abs=1e-3)


def test_exact_vacuum():
    pstar, vstar = exact_star(1.0, 1.0, -10.0, 1.0, 1.0, 10.0, 1.4)
    assert pstar == 0.0 and vstar == 0.0
    pstar, vstar = exact_star(1.0, 1.0, -5.0, 2.0, 3.0, 20.0, 1.4)
    assert pstar == 0.0 and vstar == 7.5


def test_exact_extreme_grid():
    """Finite, bracketing and residual-small star states for extreme inputs."""
    nvac = 0
    for prob in extreme_cases():
        rhoL, pL, uL, rhoR, pR, uR, gamma = prob
        pstar, vstar, niter = rs._exact_star_iter(*prob, rs.EXACT_TOL, rs.EXACT_MAXITER)
        assert np.isfinite(pstar) and np.isfinite(vstar), prob
        assert pstar >= 0.0, prob
        assert niter >= 0, prob  # converged within the cap
        cL, cR = math.sqrt(gamma * pL / rhoL), math.sqrt(gamma * pR / rhoR)
        if 2.0 * (cL + cR) / (gamma - 1.0) <= uR - uL:
            assert pstar == 0.0 and vstar == 0.5 * (uL + uR), prob
            nvac += 1
            continue
        assert pstar > 0.0, prob
        f, scale = f_total(pstar, *prob)
        assert abs(f) <= 1e-11 * scale, prob
        # The root is bracketed: f changes sign across p* (1e-9 relative).
        assert f_total(pstar * (1.0 - 1e-9), *prob)[0] <= 0.0 <= f_total(pstar * (1.0 + 1e-9), *prob)[0], prob
        # Escape-speed bounds: uR - 2cR/(g-1) <= v* <= uL + 2cL/(g-1) (f_K >= -2c_K/(g-1)).
        slack = 1e-9 * (abs(uL) + abs(uR) + cL + cR)
        assert uR - 2.0 * cR / (gamma - 1.0) - slack <= vstar <= uL + 2.0 * cL / (gamma - 1.0) + slack, prob
    assert nvac > 0  # the grid does exercise vacuum generation


def test_exact_beyond_1e12():
    for pr in (1e-20, 1e20, 1e-30, 1e30):
        for gamma in (1.4, G53):
            prob = (1.0, 1.0, 0.0, 1.0, pr, 0.0, gamma)
            pstar, vstar = exact_star(*prob)
            assert np.isfinite(pstar) and np.isfinite(vstar) and pstar > 0.0
            f, scale = f_total(pstar, *prob)
            assert abs(f) <= 1e-11 * scale


def test_exact_near_vacuum_threshold():
    # Receding flows just short of vacuum: p* tiny but positive, no NaN.
    gamma = 1.4
    c = math.sqrt(gamma)
    ucrit = 2.0 * c / (gamma - 1.0)  # vacuum iff uR - uL = 2u >= 4c/(gamma-1), i.e. u >= ucrit
    for eps in (1e-2, 1e-4, 1e-6, 1e-8):
        u = ucrit * (1.0 - eps)
        pstar, vstar = exact_star(1.0, 1.0, -u, 1.0, 1.0, u, gamma)
        assert np.isfinite(pstar) and pstar >= 0.0 and vstar == 0.0
        assert pstar < 1.0


def test_exact_fallback_cap():
    # With the iteration cap at 0-2 and an unreachable tolerance the fallback bisects the
    # bracket in ln p to a width of 1e-12: flagged (niter = -1), but still within 1e-12 of
    # the converged root. (toro123 is the closed-form two-rarefaction solution, niter = 0;
    # a bracket that closes by round-off within the cap ends the iteration unflagged.)
    for name, prob in ALL.items():
        rhoL, pL, uL, rhoR, pR, uR, gamma = prob
        pe, ve = exact_star(*prob)
        scale = abs(uL) + abs(uR) + math.sqrt(gamma * pL / rhoL) + math.sqrt(gamma * pR / rhoR)
        for maxiter in (0, 1, 2):
            p, v, niter = rs._exact_star_iter(*prob, 1e-300, maxiter)
            if name == "toro123":
                assert niter == 0
            else:
                assert niter == -1 or 1 <= niter <= maxiter, name
            assert np.isfinite(p) and np.isfinite(v) and p > 0.0, name
            assert abs(p / pe - 1.0) <= 1e-12, name
            assert abs(v - ve) <= 1e-12 * scale, name


def test_exact_converges_within_tolerance():
    # The returned P* lies within EXACT_TOL/2 of the root in ln p (the final bracket is
    # EXACT_TOL wide): against the long-double reference, up to round-off (~1e-15 here).
    st = np.array(list(ALL.values()))
    p_ref, _, _, _ = reference_star(st)
    for prob, pr in zip(st, p_ref):
        p, _, niter = rs._exact_star_iter(*prob, rs.EXACT_TOL, rs.EXACT_MAXITER)
        assert 0 <= niter <= 4
        assert abs(math.log(p / float(pr))) <= 0.5 * rs.EXACT_TOL + 1e-14


# --------------------------------------------------------------------------- all solvers

@pytest.mark.parametrize("code", CODES)
def test_all_solvers_extreme_grid(code):
    kern = KERNELS[code]
    for prob in extreme_cases():
        for pstar, vstar in (kern(*prob), solve(code, *prob)):
            assert np.isfinite(pstar) and np.isfinite(vstar), (code, prob)
            assert pstar >= 0.0, (code, prob)


@pytest.mark.parametrize("code", CODES)
def test_solve_matches_kernel(code):
    kern = KERNELS[code]
    for prob in PROBLEMS.values():
        p1, v1 = solve(code, *prob)
        p2, v2 = kern(*prob)
        # solve may have solved the mirror problem; agreement to round-off / tolerance.
        assert p1 == pytest.approx(p2, rel=1e-9, abs=1e-300)
        assert v1 == pytest.approx(v2, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("code", CODES)
def test_mirror_symmetry_bitwise(code):
    rng = np.random.default_rng(12345 + code)
    n = 2000
    rho = 10.0 ** rng.uniform(-4.0, 4.0, (n, 2))
    p = 10.0 ** rng.uniform(-8.0, 8.0, (n, 2))
    u = rng.normal(0.0, 3.0, (n, 2)) * np.sqrt(p / rho)
    gam = rng.choice([1.4, G53, 1.1], n)
    cases = [(rho[k, 0], p[k, 0], u[k, 0], rho[k, 1], p[k, 1], u[k, 1], gam[k]) for k in range(n)]
    # exact ties in p and rho (symmetric problems and the tie-break on u)
    cases += [(1.0, 1.0, 0.3, 1.0, 1.0, 0.7, 1.4), (1.0, 1.0, 0.3, 1.0, 1.0, -0.3, 1.4),
              (2.0, 1.0, -1.0, 2.0, 1.0, 1.0, G53), (1.0, 1.0, -10.0, 1.0, 1.0, 10.0, 1.4)]
    for rl, pl, ul, rr, pr, ur, g in cases:
        a = solve(code, rl, pl, ul, rr, pr, ur, g)
        b = solve(code, rr, pr, -ur, rl, pl, -ul, g)
        assert a[0] == b[0], (code, rl, pl, ul, rr, pr, ur, g)
        assert a[1] == -b[1], (code, rl, pl, ul, rr, pr, ur, g)


# Approximate solvers against the exact star state.
#
# Two-shock: the rarefaction branch is replaced by the shock Hugoniot, which osculates the
# isentrope to second order in the wave strength (Toro 2009 §9.4.2; Landau & Lifshitz
# §86), so the error in P* is third order in ln(p*/pK) of the rarefaction. For the
# moderate tubes below (rarefactions p*/pL >= 0.3) that means errors of order 1e-3; we
# allow 1 % (measured <= 0.26 %, see module report). It is known to be poor for very
# strong rarefactions (Leblanc: ~50 % low), which are not tested against exact here.
TWO_SHOCK_TOL = {"sod": 0.01, "tube1": 0.01, "lax": 0.01, "toro3": 0.01, "i02_extreme": 0.01}
# HLLC with pressure-based wave speeds (see hllc_star): P* is the adaptive estimate refined
# once on the exact wave curves, v* = S* with the Lagrangian wave speeds at the estimate.
# Measured errors against the exact star state (P* | v*, relative; v* = 0 states against
# the velocity scale): sod -1.6e-6 | -1.2e-3, tube1 -1.7e-7 | -4.3e-4, lax -5.9e-10 |
# -2.2e-5, toro123 0 | 0 (the two-rarefaction solution is exact), toro3 and the 1e10 tube
# -4.1e-7 | -7.7e-4, i02_extreme -2.4e-7 | +6.2e-4, leblanc +9.3e-4 | -2.4e-2, cold
# collision 0 | 0 (the strong-shock start of the two-shock estimate is exact). The bounds
# are about 3x those (at least 1e-8 | 1e-12); the old Einfeldt-Roe HLLC was off by 2-100 %
# in P* (Sod -35 %, Leblanc -87 %, toro123 -100 %, cold +21 %) and 10-68 % in v*.
HLLC_TOL = {
    "sod": (5e-6, 4e-3),
    "tube1": (5e-7, 1.5e-3),
    "lax": (1e-8, 7e-5),
    "toro123": (1e-12, 1e-12),
    "toro3": (1.5e-6, 2.5e-3),
    "i02_extreme": (1e-6, 2e-3),
    "leblanc": (3e-3, 7e-2),
    "cold_collision": (1e-12, 1e-12),
    "p_ratio_1e10": (1.5e-6, 2.5e-3),
}


@pytest.mark.parametrize("name", list(TWO_SHOCK_TOL))
def test_two_shock_vs_exact(name):
    prob = PROBLEMS[name]
    pe, ve = exact_star(*prob)
    pt, vt = two_shock_star(*prob)
    assert pt == pytest.approx(pe, rel=TWO_SHOCK_TOL[name])
    assert vt == pytest.approx(ve, rel=TWO_SHOCK_TOL[name])


@pytest.mark.parametrize("name", list(HLLC_TOL))
def test_hllc_vs_exact(name):
    prob = ALL[name]
    rhoL, pL, uL, rhoR, pR, uR, gamma = prob
    pe, ve = exact_star(*prob)
    ph, vh = hllc_star(*prob)
    ptol, vtol = HLLC_TOL[name]
    assert abs(ph / pe - 1.0) <= ptol
    if ve == 0.0:
        scale = abs(uL) + abs(uR) + math.sqrt(gamma * pL / rhoL) + math.sqrt(gamma * pR / rhoR)
        assert abs(vh) <= vtol * scale
    else:
        assert abs(vh / ve - 1.0) <= vtol


def test_two_shock_is_exact_for_two_shocks():
    # With shocks on both sides the two-shock iteration solves the exact problem.
    for prob in [(1.0, 1.0, 1.0, 1.0, 1.0, -1.0, 1.4), (1.0, 1e-8, 1.0, 1.0, 1e-8, -1.0, 1.4),
                 (5.99924, 460.894, 19.5975, 5.99242, 46.095, -6.19633, 1.4)]:
        pe, ve = exact_star(*prob)
        pt, vt = two_shock_star(*prob)
        assert pt == pytest.approx(pe, rel=1e-8)
        assert vt == pytest.approx(ve, rel=1e-8, abs=1e-10 * abs(prob[2]))


def test_cold_collision():
    # Cold collision (formulation §7): P* = 1.2 for gamma = 1.4 (strong-shock limit).
    prob = (1.0, 1e-8, 1.0, 1.0, 1e-8, -1.0, 1.4)
    pe, ve = exact_star(*prob)
    assert pe == pytest.approx(1.2, rel=1e-6) and ve == 0.0
    ph, vh = hllc_star(*prob)
    # (the old Einfeldt-Roe speeds overestimated the wall-shock speed: P* = 1.447)
    assert ph == pytest.approx(pe, rel=1e-12) and vh == 0.0


def test_vacuum_approximate_solvers():
    prob = (1.0, 1.0, -10.0, 1.0, 1.0, 10.0, 1.4)
    assert hllc_star(*prob)[0] == 0.0
    pt, vt = two_shock_star(*prob)
    assert 0.0 < pt <= rs.TWO_SHOCK_FLOOR * 1.0 and vt == 0.0


def test_weak_wave_estimate_is_second_order_and_saves_an_evaluation():
    """Where PVRS was the estimate, the weak-wave root is within O(jump^3) of the exact
    star pressure (PVRS: O(jump^2)), so that one evaluation of f ends the exact solver
    for jumps of one per cent, and nearly always for three (measured over these states:
    max error / jump^3 = 0.28 and 0.19, PVRS's error / jump^2 = 0.64 and 0.54; 287 of
    287 and 279 of 282 states take one evaluation)."""
    from gsph.hydro.riemann import _exact_star_iter, _star_estimate

    rng = np.random.default_rng(3)
    for jump, share in ((1e-2, 1.0), (3e-2, 0.95)):
        worst, evals = 0.0, []
        for _ in range(400):
            rhoL, rhoR = 1.0 + jump * rng.uniform(-1, 1, 2)
            pL, pR = 1.0 + jump * rng.uniform(-1, 1, 2)
            uL, uR = jump * rng.uniform(-1, 1, 2)
            gamma = rng.choice([1.4, 5.0 / 3.0])
            cL, cR = math.sqrt(gamma * pL / rhoL), math.sqrt(gamma * pR / rhoR)
            p, _, exact = _star_estimate(rhoL, pL, uL, cL, rhoR, pR, uR, cR, gamma)
            if exact:  # the two-rarefaction solution
                continue
            pe, _, n = _exact_star_iter(rhoL, pL, uL, rhoR, pR, uR, gamma, 1e-11, 100)
            worst = max(worst, abs(p / pe - 1.0) / jump ** 3)
            evals.append(n)
        assert worst < 0.4
        assert np.mean(np.array(evals) == 1) >= share
