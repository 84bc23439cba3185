"""Star-state Riemann solvers for the GSPH pair interaction.

Each solver returns the star-region pressure ``P*`` and the contact (normal) velocity
``v*`` of the one-dimensional Riemann problem between a left state ``(rhoL, pL, uL)`` and
a right state ``(rhoR, pR, uR)`` of an ideal gas with adiabatic index ``gamma``
(Inutsuka 2002, §3; formulation notes §2-§3).

All kernels are scalar ``numba.njit`` functions without allocation so that they can be
inlined into the pair loop of :mod:`gsph.hydro.godunov`.  Inputs are assumed validated
by the caller (finite, ``rho > 0``, ``p > 0``, ``gamma > 1``); the kernels do not check.

Solvers
-------
``EXACT``
    Exact solver of Toro (2009), ch. 4, with a safeguarded Newton iteration.
``HLLC``
    HLLC star state (Toro, Spruce & Speares 1994) with the wave speeds of
    Einfeldt et al. (1991) / Batten et al. (1997).
``TWO_SHOCK``
    Iterative two-shock solver in the Lagrangian form of van Leer (1979) and
    Colella & Woodward (1984) as written by Cha & Whitworth (2003), eqs. 17-22.

Use :func:`solve` in the hydro code: it makes every solver bitwise mirror-symmetric.
"""
import math

import numba

EXACT = 0
HLLC = 1
TWO_SHOCK = 2

SOLVERS = {"exact": EXACT, "hllc": HLLC, "two_shock": TWO_SHOCK}

# Exact solver controls: bound on the final Newton step in ln p, and iteration cap.
EXACT_TOL = 1e-6
EXACT_MAXITER = 200
# Two-shock solver controls.
TWO_SHOCK_TOL = 1e-10
TWO_SHOCK_MAXITER = 30
# Two-shock pressure protection: P* >= TWO_SHOCK_FLOOR * max(pL, pR).
TWO_SHOCK_FLOOR = 1e-30


def solver_code(name):
    """Integer code of a Riemann solver.

    Parameters
    ----------
    name : str
        One of the keys of :data:`SOLVERS` (``"exact"``, ``"hllc"``, ``"two_shock"``).

    Returns
    -------
    int
        The solver code accepted by :func:`solve`.

    Raises
    ------
    ValueError
        If `name` is not a known solver.
    """
    try:
        return SOLVERS[name]
    except (KeyError, TypeError):
        valid = ", ".join(repr(k) for k in SOLVERS)
        raise ValueError(f"unknown Riemann solver {name!r}; valid solvers are {valid}") from None


# ---------------------------------------------------------------------------------------
# Exact solver (Toro 2009, ch. 4)
# ---------------------------------------------------------------------------------------

@numba.njit(cache=True)
def _wave_function(p, rhoK, pK, cK, gamma):
    """Toro's pressure function f_K and its log-derivative p f_K'(p).

    Implements Toro (2009) eqs. 4.6-4.7 (f_K) and 4.37 (f_K'), for side K.

    Parameters
    ----------
    p : float
        Trial star pressure, ``p >= 0``.
    rhoK, pK, cK : float
        Density, pressure and sound speed of side K.
    gamma : float
        Adiabatic index.

    Returns
    -------
    f : float
        ``f_K(p)``: shock branch for ``p > pK``, rarefaction branch otherwise.
    pdf : float
        ``p * df_K/dp``, the derivative with respect to ``ln p``.
    """
    if p > pK:
        a = 2.0 / ((gamma + 1.0) * rhoK)
        b = (gamma - 1.0) / (gamma + 1.0) * pK
        q = math.sqrt(a / (p + b))
        f = (p - pK) * q
        pdf = p * q * (1.0 - 0.5 * (p - pK) / (b + p))
    else:
        z = 0.5 * (gamma - 1.0) / gamma
        r = (p / pK) ** z
        f = 2.0 * cK / (gamma - 1.0) * (r - 1.0)
        # p f' = p / (rho c) (p/pK)^(-(gamma+1)/(2 gamma)) = (c/gamma) (p/pK)^z
        pdf = cK / gamma * r
    return f, pdf


@numba.njit(cache=True)
def _exact_guess(rhoL, pL, uL, cL, rhoR, pR, uR, cR, gamma):
    """Adaptive initial guess for the exact solver (Toro 2009, §4.3.2 and §9.5).

    PVRS when ``pmax/pmin < 2`` and the PVRS value lies between them, two-rarefaction
    (TRRS) when PVRS is below ``pmin``, two-shock (TSRS) otherwise.
    """
    du = uR - uL
    pmin = min(pL, pR)
    pmax = max(pL, pR)
    ppv = 0.5 * (pL + pR) - 0.125 * du * (rhoL + rhoR) * (cL + cR)
    if pmax / pmin < 2.0 and pmin <= ppv <= pmax:
        return ppv
    if ppv < pmin:
        z = 0.5 * (gamma - 1.0) / gamma
        num = cL + cR - 0.5 * (gamma - 1.0) * du
        den = cL / pL ** z + cR / pR ** z
        return (num / den) ** (1.0 / z)
    p0 = max(0.0, ppv)
    gL = math.sqrt(2.0 / ((gamma + 1.0) * rhoL) / (p0 + (gamma - 1.0) / (gamma + 1.0) * pL))
    gR = math.sqrt(2.0 / ((gamma + 1.0) * rhoR) / (p0 + (gamma - 1.0) / (gamma + 1.0) * pR))
    return (gL * pL + gR * pR - du) / (gL + gR)


@numba.njit(cache=True)
def _exact_star_iter(rhoL, pL, uL, rhoR, pR, uR, gamma, tol, maxiter):
    """Exact star state with explicit controls; see :func:`exact_star`.

    Returns
    -------
    pstar, vstar : float
        Star pressure and contact velocity.
    niter : int
        Newton/bisection iterations used; ``0`` for vacuum, ``-1`` if the iteration cap
        was reached (the best bracketed value is then returned).
    """
    cL = math.sqrt(gamma * pL / rhoL)
    cR = math.sqrt(gamma * pR / rhoR)
    du = uR - uL
    # f(0) = du - 2 (cL + cR)/(gamma - 1); f(0) >= 0 means vacuum is generated (Toro eq. 4.40).
    f0 = du - 2.0 * (cL + cR) / (gamma - 1.0)
    if f0 >= 0.0:
        return 0.0, 0.5 * (uL + uR), 0

    # Bracket [a, b] with f(a) < 0 < f(b); a = 0 is valid since f(0) < 0, b is unknown
    # (infinite) until a trial pressure with f > 0 is met.
    a = 0.0
    fa = f0
    va = 0.5 * (uL + uR)
    b = math.inf
    fb = math.inf
    vb = va
    p = _exact_guess(rhoL, pL, uL, cL, rhoR, pR, uR, cR, gamma)
    if not (p > 0.0 and p < 1e300):
        p = min(pL, pR)
    # Safeguarded Newton in the variable ln p (f is increasing in ln p and, away from the
    # branch switch at p = p_K, convex, so the steps are well behaved across decades);
    # a step that leaves the bracket is replaced by bisection, or by doubling while no
    # upper end is known. Once the step is below ``tol`` the Newton update is taken and
    # v* is corrected to first order in that step (its error is second order, ~tol^2).
    for it in range(maxiter):
        fl, dl = _wave_function(p, rhoL, pL, cL, gamma)
        fr, dr = _wave_function(p, rhoR, pR, cR, gamma)
        fp = fl + fr + du
        v = 0.5 * (uL + uR) + 0.5 * (fr - fl)
        if fp == 0.0:
            return p, v, it + 1
        if fp < 0.0:
            if p > a:
                a = p
                fa = fp
                va = v
        elif p < b:
            b = p
            fb = fp
            vb = v
        dx = fp / (dl + dr)
        if abs(dx) < 0.1:
            pn = p * (1.0 - dx)  # Newton in p, same step to first order
        elif dx > -700.0:
            pn = p * math.exp(-dx)
        else:
            pn = math.inf
        if abs(dx) <= tol and pn > 0.0:
            return pn, v - 0.5 * (dr - dl) * dx, it + 1
        if not (pn > a and pn < b):
            if b == math.inf:
                pn = 2.0 * max(p, a)
            elif a > 0.0 and b > 10.0 * a:
                pn = math.sqrt(a) * math.sqrt(b)
            else:
                pn = 0.5 * (a + b)
            if b < math.inf and b - a <= tol * b:
                break
        p = pn
    # Not converged: best bracketed value (the end with the smaller |f|).
    if abs(fa) < abs(fb):
        return a, va, -1
    return b, vb, -1


@numba.njit(cache=True)
def exact_star(rhoL, pL, uL, rhoR, pR, uR, gamma):
    """Exact Riemann star state, Toro (2009) ch. 4.

    Solves ``f(p) = f_L(p) + f_R(p) + (uR - uL) = 0`` (Toro eq. 4.5) and sets
    ``v* = (uL + uR)/2 + (f_R(p*) - f_L(p*))/2`` (Toro eq. 4.9).

    The root is found by a safeguarded Newton iteration in ``ln p`` from Toro's adaptive
    guess: a bracket ``[a, b]`` with ``f(a) < 0 < f(b)`` is kept (``a = 0`` is valid when
    no vacuum forms; while no upper end is known a step that leaves the bracket doubles
    ``p``), and a Newton step leaving the bracket is replaced by bisection (geometric mean
    when ``b > 10 a > 0``, arithmetic otherwise). The iteration stops when the Newton step
    in ``ln p`` is below ``EXACT_TOL`` (1e-6): the update is taken and v* corrected to first
    order in it, so both carry an error of order ``EXACT_TOL**2``. If the bracket collapses
    or 200 iterations pass, the bracket end with the smaller ``|f|`` is returned
    (fallback; never NaN).

    Parameters
    ----------
    rhoL, pL, uL : float
        Left density, pressure, normal velocity (``rho, p > 0``, not checked).
    rhoR, pR, uR : float
        Right density, pressure, normal velocity.
    gamma : float
        Adiabatic index (``> 1``).

    Returns
    -------
    pstar, vstar : float
        Star pressure and contact velocity.  If vacuum is generated,
        ``2 (cL + cR)/(gamma - 1) <= uR - uL`` (Toro eq. 4.40), ``pstar = 0`` and
        ``vstar = (uL + uR)/2``.
    """
    p, v, _ = _exact_star_iter(rhoL, pL, uL, rhoR, pR, uR, gamma, EXACT_TOL, EXACT_MAXITER)
    return p, v


# ---------------------------------------------------------------------------------------
# HLLC (Toro, Spruce & Speares 1994)
# ---------------------------------------------------------------------------------------

@numba.njit(cache=True)
def hllc_star(rhoL, pL, uL, rhoR, pR, uR, gamma):
    """HLLC star state (Toro, Spruce & Speares 1994; Toro 2009 §10.4).

    Contact speed (Toro eq. 10.37)
    ``S* = [pR - pL + rhoL uL (SL - uL) - rhoR uR (SR - uR)] / [rhoL (SL - uL) - rhoR (SR - uR)]``,
    ``v* = S*`` and ``P* = pL + rhoL (SL - uL)(S* - uL)`` (Toro eq. 10.36), floored at 0.
    Wave speeds are the Einfeldt-Roe estimates (Einfeldt et al. 1991; Batten et al. 1997)
    ``SL = min(uL - cL, u~ - c~)``, ``SR = max(uR + cR, u~ + c~)``, with Roe averages
    ``u~`` and ``c~^2 = <c^2> + (gamma - 1)/2 wL wR (uR - uL)^2`` (weights
    ``w_K = sqrt(rho_K)/(sqrt(rhoL) + sqrt(rhoR))``), which equals
    ``(gamma - 1)(H~ - u~^2/2)`` and is never negative.

    Parameters
    ----------
    rhoL, pL, uL, rhoR, pR, uR : float
        Left and right density, pressure, normal velocity (validated by the caller).
    gamma : float
        Adiabatic index.

    Returns
    -------
    pstar, vstar : float
        Star pressure (``>= 0``) and contact velocity.
    """
    cL = math.sqrt(gamma * pL / rhoL)
    cR = math.sqrt(gamma * pR / rhoR)
    sl = math.sqrt(rhoL)
    sr = math.sqrt(rhoR)
    wl = sl / (sl + sr)
    wr = sr / (sl + sr)
    du = uR - uL
    ut = wl * uL + wr * uR
    ct = math.sqrt(wl * cL * cL + wr * cR * cR + 0.5 * (gamma - 1.0) * wl * wr * du * du)
    SL = min(uL - cL, ut - ct)
    SR = max(uR + cR, ut + ct)
    mL = rhoL * (SL - uL)  # <= -rhoL cL < 0
    mR = rhoR * (SR - uR)  # >= rhoR cR > 0
    sstar = (pR - pL + mL * uL - mR * uR) / (mL - mR)
    pstar = pL + mL * (sstar - uL)
    if not (pstar > 0.0):
        pstar = 0.0
    return pstar, sstar


# ---------------------------------------------------------------------------------------
# Iterative two-shock solver (van Leer 1979; Colella & Woodward 1984; CW03 eqs. 17-22)
# ---------------------------------------------------------------------------------------

@numba.njit(cache=True)
def two_shock_star(rhoL, pL, uL, rhoR, pR, uR, gamma):
    """Iterative two-shock star state in Lagrangian form (Cha & Whitworth 2003, eqs. 17-22).

    Shock branch on both sides (van Leer 1979; Colella & Woodward 1984): Lagrangian wave
    speed ``W_K = C_K sqrt(1 + (gamma+1)/(2 gamma) (P*/P_K - 1))``, ``C_K = sqrt(gamma P_K rho_K)``,
    Hugoniot slope ``Z_K = 2 W_K^3 / (W_K^2 + C_K^2)``,
    ``u*_R = uR + (P* - pR)/W_R``, ``u*_L = uL - (P* - pL)/W_L``,
    Newton update ``P* <- P* - Z_L Z_R (u*_R - u*_L)/(Z_L + Z_R)``, and finally
    ``v* = (Z_L u*_L + Z_R u*_R)/(Z_L + Z_R)``.  Start from the acoustic guess
    ``P* = (C_R pL + C_L pR - C_L C_R (uR - uL))/(C_L + C_R)``.

    Pressure protection: every iterate is floored at ``1e-30 * max(pL, pR)`` (``W_K``
    stays real for any ``P* >= 0``).  Stops when the relative change of ``P*`` is below
    ``1e-10`` or after 30 iterations (the last iterate is returned).

    Parameters
    ----------
    rhoL, pL, uL, rhoR, pR, uR : float
        Left and right density, pressure, normal velocity (validated by the caller).
    gamma : float
        Adiabatic index.

    Returns
    -------
    pstar, vstar : float
        Star pressure (``> 0``) and contact velocity.
    """
    CL = math.sqrt(gamma * pL * rhoL)
    CR = math.sqrt(gamma * pR * rhoR)
    g = 0.5 * (gamma + 1.0) / gamma
    pfloor = TWO_SHOCK_FLOOR * max(pL, pR)
    p = (CR * pL + CL * pR - CL * CR * (uR - uL)) / (CL + CR)
    if not (p > pfloor):
        p = pfloor
    for _ in range(TWO_SHOCK_MAXITER):
        WL = CL * math.sqrt(1.0 + g * (p / pL - 1.0))
        WR = CR * math.sqrt(1.0 + g * (p / pR - 1.0))
        ZL = 2.0 * WL * WL * WL / (WL * WL + CL * CL)
        ZR = 2.0 * WR * WR * WR / (WR * WR + CR * CR)
        usL = uL - (p - pL) / WL
        usR = uR + (p - pR) / WR
        pn = p - ZL * ZR * (usR - usL) / (ZL + ZR)
        if not (pn > pfloor):
            pn = pfloor
        done = abs(pn - p) <= TWO_SHOCK_TOL * 0.5 * (pn + p)
        p = pn
        if done:
            break
    WL = CL * math.sqrt(1.0 + g * (p / pL - 1.0))
    WR = CR * math.sqrt(1.0 + g * (p / pR - 1.0))
    ZL = 2.0 * WL * WL * WL / (WL * WL + CL * CL)
    ZR = 2.0 * WR * WR * WR / (WR * WR + CR * CR)
    usL = uL - (p - pL) / WL
    usR = uR + (p - pR) / WR
    return p, (ZL * usL + ZR * usR) / (ZL + ZR)


# ---------------------------------------------------------------------------------------
# Dispatcher
# ---------------------------------------------------------------------------------------

@numba.njit(cache=True)
def _solve_raw(code, rhoL, pL, uL, rhoR, pR, uR, gamma):
    if code == EXACT:
        return exact_star(rhoL, pL, uL, rhoR, pR, uR, gamma)
    elif code == HLLC:
        return hllc_star(rhoL, pL, uL, rhoR, pR, uR, gamma)
    elif code == TWO_SHOCK:
        return two_shock_star(rhoL, pL, uL, rhoR, pR, uR, gamma)
    raise ValueError("unknown Riemann solver code")


@numba.njit(cache=True)
def solve(code, rhoL, pL, uL, rhoR, pR, uR, gamma):
    """Star state of the Riemann problem (L, R) with a bitwise mirror-symmetric result.

    The mirror problem of (L, R) is (R-bar, L-bar), the bar reversing the velocity.  The
    problem is canonicalised: if ``(pL, rhoL, uL) > (pR, rhoR, -uR)`` lexicographically the
    mirror problem ``(rhoR, pR, -uR, rhoL, pL, -uL)`` is solved and ``(P*, -v*)`` returned.
    Hence ``solve(L, R)`` and ``solve(R-bar, L-bar)`` give bitwise identical ``P*`` and
    exactly opposite ``v*``, as momentum conservation to round-off requires.

    Parameters
    ----------
    code : int
        ``EXACT``, ``HLLC`` or ``TWO_SHOCK`` (see :func:`solver_code`).
    rhoL, pL, uL, rhoR, pR, uR : float
        Left and right density, pressure, normal velocity; the caller must ensure
        finite values with ``rho > 0`` and ``p > 0``.
    gamma : float
        Adiabatic index (``> 1``).

    Returns
    -------
    pstar, vstar : float
        Star pressure and contact velocity.
    """
    mR = -uR
    if pL > pR or (pL == pR and (rhoL > rhoR or (rhoL == rhoR and uL > mR))):
        p, v = _solve_raw(code, rhoR, pR, mR, rhoL, pL, -uL, gamma)
        return p, -v
    return _solve_raw(code, rhoL, pL, uL, rhoR, pR, uR, gamma)
