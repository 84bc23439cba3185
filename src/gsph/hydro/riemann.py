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
    Exact solver of Toro (2009), ch. 4: the root of Toro's pressure function from his
    adaptive estimate (§9.5.2), by a bracketing iteration in ``ln p`` that converges
    for every input (each evaluation narrows the bracket by the Newton points in ``p``
    and in ``ln p``, which lie on either side of the root; the next trial pressure is
    the bracket's midpoint), to a bracket ``EXACT_TOL`` = 1e-11 wide in ``ln p``.
``HLLC``
    HLLC star state (Toro, Spruce & Speares 1994) with pressure-based wave speeds
    (Toro 2009 §10.6) from the same adaptive estimate; ``v* = S*``, and ``P*`` the
    estimate refined once on the exact wave curves (within 0.1 % of the exact ``P*`` on
    the test tubes; see :ref:`riemann-accuracy`).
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

# Exact solver controls: width in ln p of the final bracket of the root (the result is
# within EXACT_TOL/2 of the root), and evaluations before the bisection fallback.
EXACT_TOL = 1e-11
EXACT_MAXITER = 100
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
# Shared pieces: wave curves, star-pressure estimates, bounds (Toro 2009, ch. 4 and 9)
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
def _two_rarefaction(pL, uL, cL, pR, uR, cR, gamma):
    """Two-rarefaction star state (TRRS; Toro 2009 eq. 4.46 and §9.4.1).

    ``P_TR = [(cL + cR - (gamma-1)/2 (uR - uL)) / (cL pL^-z + cR pR^-z)]^(1/z)`` with
    ``z = (gamma-1)/(2 gamma)``, and ``v = (uL + uR)/2 + (f_R - f_L)/2`` on the rarefaction
    branches (Toro eq. 4.9), with ``(P_TR/p_K)^z`` taken from the same quotient.  This is
    the exact solution when both waves are rarefactions, i.e. when ``P_TR <= min(pL, pR)``.
    The caller ensures that no vacuum forms (the numerator is then positive).
    """
    z = 0.5 * (gamma - 1.0) / gamma
    wL = pL ** z
    wR = pR ** z
    w = (cL + cR - 0.5 * (gamma - 1.0) * (uR - uL)) / (cL / wL + cR / wR)  # P_TR^z
    p = w ** (1.0 / z)
    v = 0.5 * (uL + uR) + (cR * (w / wR - 1.0) - cL * (w / wL - 1.0)) / (gamma - 1.0)
    return p, v


@numba.njit(cache=True, inline="always")
def _weak_wave_estimate(rhoL, pL, uL, cL, rhoR, pR, uR, cR, gamma):
    """Star pressure of weak waves to second order in the jumps.

    Shock and rarefaction curves agree to second order in y = (p - p_K)/p_K (Toro 2009
    eqs. 4.6-4.7 expanded): f_K(p) = (p - p_K)/W_K [1 - (gamma + 1)/(4 gamma) y] + O(y^3),
    W_K = rho_K c_K. The linear root p1 = (pL/W_L + pR/W_R - (uR - uL))/(1/W_L + 1/W_R)
    (the two-sided acoustic solution) corrected once by the quadratic term is within
    O(jump^3) of the exact root, where PVRS (Toro eq. 9.20) is within O(jump^2): for jumps
    of a few per cent one evaluation of f then brings the exact solver's bracket below
    ``EXACT_TOL``.
    """
    iwL = 1.0 / (rhoL * cL)
    iwR = 1.0 / (rhoR * cR)
    p1 = (pL * iwL + pR * iwR - (uR - uL)) / (iwL + iwR)
    k = 0.25 * (gamma + 1.0) / gamma
    dL = p1 - pL
    dR = p1 - pR
    return p1 + k * (dL * dL * iwL / pL + dR * dR * iwR / pR) / (iwL + iwR)


@numba.njit(cache=True)
def _star_estimate(rhoL, pL, uL, cL, rhoR, pR, uR, cR, gamma):
    """Adaptive non-iterative star-pressure estimate (Toro 2009 §9.5.2, Q_user = 2).

    * where PVRS, ``p_PV = (pL + pR)/2 - (uR - uL)(rhoL + rhoR)(cL + cR)/8`` (Toro eq.
      9.20), would be used (``max(pL, pR) < 2 min(pL, pR)`` and ``min(pL, pR) <= p_PV <=
      max(pL, pR)``), the weak-wave root of :func:`_weak_wave_estimate`, accurate to
      second order in the jumps where PVRS is accurate to first;
    * TRRS (:func:`_two_rarefaction`) when ``p_PV < min(pL, pR)``; if also
      ``P_TR <= min(pL, pR)`` it is the exact star state and ``exact`` is True;
    * otherwise TSRS ``p = (g_L pL + g_R pR - (uR - uL))/(g_L + g_R)``,
      ``g_K = [A_K/(p0 + B_K)]^(1/2)`` (Toro eq. 9.42), from
      ``p0 = max(p_PV, p_SS)`` where ``p_SS = [(uR - uL)/(A_L^(1/2) + A_R^(1/2))]^2`` for
      ``uR < uL`` (0 otherwise) is the strong-shock limit of the two-shock relation
      (f_K -> (A_K p)^(1/2)), and applied a second time with ``p0`` set to the first
      result.  If the two-shock value is not positive (strongly separating flows),
      the TRRS value is used instead.

    Returns
    -------
    p : float
        The estimate (``> 0``, or the exact value, possibly 0 by underflow, if ``exact``).
    v : float
        The exact contact velocity if ``exact``, else 0 (unused).
    exact : bool
        True when the estimate is the exact two-rarefaction solution.
    """
    du = uR - uL
    pmin = min(pL, pR)
    pmax = max(pL, pR)
    ppv = 0.5 * (pL + pR) - 0.125 * du * (rhoL + rhoR) * (cL + cR)
    if ppv < pmin:
        p, v = _two_rarefaction(pL, uL, cL, pR, uR, cR, gamma)
        return p, v, p <= pmin
    if pmax < 2.0 * pmin and ppv <= pmax:
        return _weak_wave_estimate(rhoL, pL, uL, cL, rhoR, pR, uR, cR, gamma), 0.0, False
    aL = 2.0 / ((gamma + 1.0) * rhoL)
    aR = 2.0 / ((gamma + 1.0) * rhoR)
    bL = (gamma - 1.0) / (gamma + 1.0) * pL
    bR = (gamma - 1.0) / (gamma + 1.0) * pR
    p0 = ppv
    if du < 0.0:
        pss = du / (math.sqrt(aL) + math.sqrt(aR))
        p0 = max(p0, pss * pss)
    gL = math.sqrt(aL / (p0 + bL))
    gR = math.sqrt(aR / (p0 + bR))
    p1 = (gL * pL + gR * pR - du) / (gL + gR)
    if p1 > 0.0 and p1 < math.inf:
        gL = math.sqrt(aL / (p1 + bL))
        gR = math.sqrt(aR / (p1 + bR))
        p = (gL * pL + gR * pR - du) / (gL + gR)
        if p > 0.0:
            return p, 0.0, False
        return p1, 0.0, False
    p, v = _two_rarefaction(pL, uL, cL, pR, uR, cR, gamma)
    if p <= pmin:
        return p, v, True
    if not (p < math.inf):
        p = pmax
    return p, 0.0, False


@numba.njit(cache=True)
def _upper_bound(rhoL, pL, rhoR, pR, du, gamma):
    """A finite upper bound of the star pressure (no vacuum assumed).

    For ``p >= 3 max(pL, pR)`` both waves are shocks and ``f_K(p) >= (A_K p / 3)^(1/2)``
    (Toro eq. 4.6 with ``B_K < p_K <= p/3``), so ``f(p) >= 0`` at
    ``p_u = max(3 max(pL, pR), 3 [(uR - uL)/(A_L^(1/2) + A_R^(1/2))]^2)``.
    """
    pu = 3.0 * max(pL, pR)
    if du < 0.0:
        s = du / (math.sqrt(2.0 / ((gamma + 1.0) * rhoL)) + math.sqrt(2.0 / ((gamma + 1.0) * rhoR)))
        pu = max(pu, 3.0 * s * s)
    return pu


# ---------------------------------------------------------------------------------------
# Exact solver (Toro 2009, ch. 4)
# ---------------------------------------------------------------------------------------

@numba.njit(cache=True)
def _exact_bracketed(rhoL, pL, uL, cL, rhoR, pR, uR, cR, gamma, p, a, b, it0, tol, maxiter):
    """Iteration of :func:`_exact_star_iter` from trial pressure p and bracket [a, b],
    after ``it0`` evaluations, with missing ends (``a = 0``, ``b = inf``) supplied and the
    bisection fallback after ``maxiter`` evaluations.  Kept apart from the first loop
    so that the common path stays small.  Returns (pstar, vstar, niter)."""
    du = uR - uL
    vm = 0.5 * (uL + uR)
    pmin = min(pL, pR)
    wmin = max(tol, 1e-12)
    v = vm
    for it in range(it0, maxiter + 200):
        n = it + 1 if it < maxiter else -1
        # make both ends of the bracket finite and positive
        if b == math.inf:
            b = max(_upper_bound(rhoL, pL, rhoR, pR, du, gamma), 4.0 * a)
        if a == 0.0:
            pt, vt = _two_rarefaction(pL, uL, cL, pR, uR, cR, gamma)
            if pt <= pmin or b <= pmin:
                # p* < pmin: both waves are rarefactions, the closed form is exact
                return pt, vt, n
            a = pmin
        if not (p > a and p < b):
            p = math.sqrt(a) * math.sqrt(b)
        fl, dl = _wave_function(p, rhoL, pL, cL, gamma)
        fr, dr = _wave_function(p, rhoR, pR, cR, gamma)
        fp = fl + fr + du
        d = dl + dr
        v = vm + 0.5 * (fr - fl)
        if fp == 0.0:
            return p, v, n
        if fp < 0.0:
            a = p
        else:
            b = p
        newton = it < maxiter and d > 0.0
        if newton:
            a, b = _tangent_bracket(p, fp / d, a, b)
        if b <= a * (1.0 + (tol if newton else wmin)):
            pn = 0.5 * (a + b)
            return pn, v + 0.5 * (dr - dl) * (pn / p - 1.0), n
        p = math.sqrt(a) * math.sqrt(b)
    return p, v, -1  # not reached: the bracket halves at every step


@numba.njit(cache=True)
def _tangent_bracket(p, dx, a, b):
    """Tighten [a, b] by the Newton points ``p (1 - dx) <= p* <= p exp(-dx)``, with
    ``dx = f(p)/(p f'(p))``; for ``|dx| <= 1/2`` the upper one is replaced by the slightly
    larger ``p (1 - dx + dx^2 (1 + |dx|)/2)`` (no exp). Returns the new (a, b)."""
    lo = p * (1.0 - dx)
    if lo > a:
        a = lo
    if abs(dx) <= 0.5:
        # exp(-dx) <= 1 - dx + dx^2 (1 + |dx|)/2 for |dx| <= 1/2 (Taylor remainder)
        hi = p * (1.0 - dx + 0.5 * dx * dx * (1.0 + abs(dx)))
    elif dx > -700.0:
        hi = p * math.exp(-dx)
    else:
        hi = math.inf
    if hi < b:
        b = hi
    return a, b


@numba.njit(cache=True)
def _exact_star_iter(rhoL, pL, uL, rhoR, pR, uR, gamma, tol, maxiter):
    """Exact star state with explicit controls; see :func:`exact_star`.

    Parameters
    ----------
    rhoL, pL, uL, rhoR, pR, uR, gamma : float
        The Riemann problem, as for :func:`exact_star`.
    tol : float
        Stop when the bracket of the root is narrower than ``tol`` in ``ln p``.
    maxiter : int
        Evaluations of f before the fallback (pure bisection in ``ln p``) takes over.

    Returns
    -------
    pstar, vstar : float
        Star pressure and contact velocity.
    niter : int
        Evaluations of f used; ``0`` for vacuum and for the closed-form two-rarefaction
        solution, ``-1`` if ``maxiter`` was reached (the fallback then bisected the
        bracket to a width of ``max(tol, 1e-12)`` in ``ln p``).
    """
    cL = math.sqrt(gamma * pL / rhoL)
    cR = math.sqrt(gamma * pR / rhoR)
    du = uR - uL
    vm = 0.5 * (uL + uR)
    # f(0) = du - 2 (cL + cR)/(gamma - 1); f(0) >= 0 means vacuum is generated (Toro eq. 4.40).
    if du - 2.0 * (cL + cR) / (gamma - 1.0) >= 0.0:
        return 0.0, vm, 0
    p, v, exact = _star_estimate(rhoL, pL, uL, cL, rhoR, pR, uR, cR, gamma)
    if exact:
        return p, v, 0
    # Bracket a <= p* <= b. f is increasing, concave in p and convex in ln p (both
    # branches; f is C^2 at p = p_K), so from one evaluation the Newton step in p lands
    # at or below the root and the Newton step in ln p at or above it: with
    # dx = f/(p f'), p (1 - dx) <= p* <= p exp(-dx).  The next trial pressure is the
    # midpoint of the bracket in ln p: at least a bisection step, and quadratically
    # convergent since the bracket from the two tangents is ~dx^2/2 wide.
    a = 0.0
    b = math.inf
    it = 0
    while it < maxiter:
        fl, dl = _wave_function(p, rhoL, pL, cL, gamma)
        fr, dr = _wave_function(p, rhoR, pR, cR, gamma)
        fp = fl + fr + du
        d = dl + dr
        it += 1
        if fp == 0.0:
            return p, vm + 0.5 * (fr - fl), it
        if fp < 0.0:
            a = p
        else:
            b = p
        if not (d > 0.0):
            break
        a, b = _tangent_bracket(p, fp / d, a, b)
        if a == 0.0 or b == math.inf:
            break  # an end is missing: supplied by _exact_bracketed
        if b <= a * (1.0 + tol):
            pn = 0.5 * (a + b)
            # v* to first order in ln(pn/p); the error is second order (<~ tol)
            return pn, vm + 0.5 * (fr - fl) + 0.5 * (dr - dl) * (pn / p - 1.0), it
        # next trial: the midpoint in ln p (the arithmetic one where they agree to 1e-3)
        if b < 1.1 * a:
            p = 0.5 * (a + b)
        else:
            p = math.sqrt(a) * math.sqrt(b)
    return _exact_bracketed(rhoL, pL, uL, cL, rhoR, pR, uR, cR, gamma, p, a, b, it, tol, maxiter)


@numba.njit(cache=True)
def exact_star(rhoL, pL, uL, rhoR, pR, uR, gamma):
    """Exact Riemann star state, Toro (2009) ch. 4.

    Solves ``f(p) = f_L(p) + f_R(p) + (uR - uL) = 0`` (Toro eq. 4.5) and sets
    ``v* = (uL + uR)/2 + (f_R(p*) - f_L(p*))/2`` (Toro eq. 4.9).

    Algorithm: vacuum test (Toro eq. 4.40); Toro's adaptive estimate (PVRS, TRRS or
    TSRS, §9.5.2; see :func:`_star_estimate`), which is returned directly when it is
    the exact two-rarefaction solution; otherwise a bracket ``a <= p* <= b`` is narrowed
    until it is ``EXACT_TOL`` (1e-11) wide in ``ln p`` and its midpoint returned.  Each
    evaluation of ``f`` at ``p`` tightens the bracket by the two Newton points
    ``p (1 - dx) <= p* <= p exp(-dx)``, ``dx = f/(p f')`` (valid because ``f`` is concave
    in ``p`` and convex in ``ln p``), and the next trial pressure is the bracket's
    midpoint in ``ln p``: every step at least halves the bracket, and near the root the
    convergence is quadratic.  Missing ends come from the finite bound of
    :func:`_upper_bound` and from ``min(pL, pR)`` (valid unless the two-rarefaction
    solution is exact, in which case that is returned).  The result is within
    ``EXACT_TOL/2`` of the root in ``ln p``, up to the round-off of ``f`` itself
    (relative error ``~ eps (|f_L| + |f_R| + |du|)/(p f')``, large only near vacuum);
    v* is corrected to first order from the last evaluation.  Typical states take 1-3
    evaluations of ``f``, extreme ones up to about 10.  After ``EXACT_MAXITER`` (100)
    evaluations (not reached in practice) the bracket is bisected in ``ln p`` to a width
    of 1e-12.  Never NaN.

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
# HLLC (Toro, Spruce & Speares 1994) with pressure-based wave speeds
# ---------------------------------------------------------------------------------------

@numba.njit(cache=True)
def _lagrangian_speed(p, rhoK, pK, cK, fK, gamma):
    """Lagrangian speed ``W_K = |p - p_K| / |f_K(p)|`` of wave K at star pressure p.

    Shock (``p > p_K``): ``W_K = [(p + B_K)/A_K]^(1/2)`` (Toro 2009 §4.2.2).  Rarefaction:
    the chord ``(p_K - p)/(2 c_K/(gamma-1) (1 - (p/p_K)^z))``; for ``1 - p/p_K < 1e-4``
    its expansion ``rho_K c_K / (1 + (1 - z)(1 - p/p_K)/2)`` (no 0/0).
    """
    if p > pK:
        return math.sqrt((p + (gamma - 1.0) / (gamma + 1.0) * pK) * (gamma + 1.0) * rhoK * 0.5)
    y = 1.0 - p / pK
    if y < 1e-4:
        z = 0.5 * (gamma - 1.0) / gamma
        return rhoK * cK / (1.0 + 0.5 * (1.0 - z) * y)
    return (pK - p) / (-fK)


@numba.njit(cache=True)
def hllc_star(rhoL, pL, uL, rhoR, pR, uR, gamma):
    """HLLC star state with pressure-based wave speeds (Toro, Spruce & Speares 1994;
    Toro 2009 §10.4-10.6), with the star pressure refined once on the exact wave curves.

    1. Star-pressure estimate ``p^`` by the adaptive PVRS/TRRS/TSRS choice of Toro (2009)
       §9.5.2 (see :func:`_star_estimate`).  If it is the exact two-rarefaction solution,
       that solution is returned.
    2. One evaluation of the wave curves ``f_K(p^)`` and ``p^ f_K'(p^)`` (Toro eqs. 4.6,
       4.7, 4.37) gives the wave speeds ``SL = uL - W_L/rhoL``, ``SR = uR + W_R/rhoR``
       with the Lagrangian speed ``W_K = |p^ - p_K| / |f_K(p^)|`` of wave K: the shock
       mass flux ``[(p^ + B_K)/A_K]^(1/2)`` (Toro §4.2.2, i.e. Toro's pressure-based
       ``S_K = u_K -/+ c_K q_K``, §10.6) for ``p^ > p_K``, and the chord of the isentrope
       for a rarefaction (``-> rho_K c_K`` as ``p^ -> p_K``), where Toro's head speed
       ``q_K = 1`` would make the single HLLC star state far from the true one.
    3. ``v* = S*`` (Toro eq. 10.37), i.e. ``(pL - pR + W_L uL + W_R uR)/(W_L + W_R)``.
    4. ``P*``: the geometric mean of the Newton points in ``p`` and in ``ln p`` from
       ``p^``, ``p^ (1 - dx)`` and ``p^ exp(-dx)`` with ``dx = f(p^)/(p^ f'(p^))``, which
       bracket the exact root (``f`` is concave in ``p``, convex in ``ln p``; the upper
       one as computed by :func:`_tangent_bracket`); the upper one is capped by the bound
       of :func:`_upper_bound`, and used alone when the lower one is not positive.  The
       HLLC pressure of Toro eq. 10.36, ``pL + rhoL (SL - uL)(S* - uL)``, is less
       accurate with the same wave speeds (Leblanc: +8 % against +0.09 %; see
       :ref:`riemann-accuracy`).

    Vacuum (``uR - uL >= 2 (cL + cR)/(gamma - 1)``, Toro eq. 4.40): ``P* = 0``,
    ``v* = (uL + uR)/2``, as for :func:`exact_star`.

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
    du = uR - uL
    if du - 2.0 * (cL + cR) / (gamma - 1.0) >= 0.0:
        return 0.0, 0.5 * (uL + uR)
    p, v, exact = _star_estimate(rhoL, pL, uL, cL, rhoR, pR, uR, cR, gamma)
    if exact:
        return p, v
    fl, dl = _wave_function(p, rhoL, pL, cL, gamma)
    fr, dr = _wave_function(p, rhoR, pR, cR, gamma)
    wl = _lagrangian_speed(p, rhoL, pL, cL, fl, gamma)
    wr = _lagrangian_speed(p, rhoR, pR, cR, fr, gamma)
    sstar = (pL - pR + wl * uL + wr * uR) / (wl + wr)
    # P*: the midpoint in ln p of the bracket [lo, hi] from the two Newton points
    d = dl + dr
    if not (d > 0.0):
        return p, sstar
    lo, hi = _tangent_bracket(p, (fl + fr + du) / d, 0.0, math.inf)
    if hi > p:
        hi = min(hi, max(_upper_bound(rhoL, pL, rhoR, pR, du, gamma), lo))
    if lo > 0.0:
        return math.sqrt(lo) * math.sqrt(hi), sstar
    return hi, sstar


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
