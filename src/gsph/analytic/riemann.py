"""Exact solution of the one-dimensional Riemann problem for an ideal gas.

Self-similar solution sampled at ``S = (x - x_interface)/t`` following Toro (2009),
"Riemann Solvers and Numerical Methods for Fluid Dynamics", ch. 4 (§4.4-4.6): shocks,
rarefaction fans, the contact, and vacuum generated between two receding states.
The star state comes from :func:`gsph.hydro.riemann.exact_star`.
"""
import math
import numbers

import numpy as np

from ..hydro.riemann import exact_star

__all__ = ["riemann"]


def _check_state(state, side):
    """Return ``(rho, p, v)`` of a state dict, raising ValueError on bad input."""
    if not hasattr(state, "__getitem__"):
        raise ValueError(f"{side} state must be a dict with keys 'rho', 'p', 'v'")
    out = []
    for key in ("rho", "p", "v"):
        try:
            val = state[key]
        except (KeyError, IndexError, TypeError):
            raise ValueError(f"{side} state is missing the key {key!r} "
                             "(needs 'rho', 'p', 'v')") from None
        if isinstance(val, (bool, np.bool_)) or not isinstance(val, (numbers.Real, np.ndarray)) \
                or np.ndim(val) != 0:
            raise ValueError(f"{side} state {key!r} must be a real number, got {val!r}")
        val = float(val)
        if not math.isfinite(val):
            raise ValueError(f"{side} state {key!r} must be finite, got {val!r}")
        if key != "v" and val <= 0.0:
            raise ValueError(f"{side} state {key!r} must be positive, got {val!r}")
        out.append(val)
    return tuple(out)


def _sample_left(S, rho, p, u, c, pstar, vstar, gamma, vacuum):
    """Left-wave solution for points with ``S <= v*`` (Toro §4.5).

    With ``vacuum=True`` the wave is a rarefaction into vacuum whose tail moves at
    ``u + 2c/(gamma - 1)`` (Toro §4.6); only points up to the tail may be passed.
    """
    g1 = (gamma - 1.0) / (gamma + 1.0)
    z = 0.5 * (gamma - 1.0) / gamma
    r = np.full_like(S, rho)
    v = np.full_like(S, u)
    P = np.full_like(S, p)
    if vacuum:
        s_head = u - c
        fan = S >= s_head
        base = np.maximum(2.0 / (gamma + 1.0) + g1 / c * (u - S[fan]), 0.0)
        r[fan] = rho * base ** (2.0 / (gamma - 1.0))
        v[fan] = 2.0 / (gamma + 1.0) * (c + 0.5 * (gamma - 1.0) * u + S[fan])
        P[fan] = p * base ** (1.0 / z)
    elif pstar > p:  # shock, Toro eqs. 4.50, 4.52
        ratio = pstar / p
        s_shock = u - c * math.sqrt(0.5 * (gamma + 1.0) / gamma * ratio + z)
        star = S >= s_shock
        r[star] = rho * (ratio + g1) / (g1 * ratio + 1.0)
        v[star] = vstar
        P[star] = pstar
    else:  # rarefaction, Toro eqs. 4.53-4.56
        s_head = u - c
        s_tail = vstar - c * (pstar / p) ** z
        star = S > s_tail
        fan = (S >= s_head) & ~star
        r[star] = rho * (pstar / p) ** (1.0 / gamma)
        v[star] = vstar
        P[star] = pstar
        base = np.maximum(2.0 / (gamma + 1.0) + g1 / c * (u - S[fan]), 0.0)
        r[fan] = rho * base ** (2.0 / (gamma - 1.0))
        v[fan] = 2.0 / (gamma + 1.0) * (c + 0.5 * (gamma - 1.0) * u + S[fan])
        P[fan] = p * base ** (1.0 / z)
    return r, v, P


def riemann(left, right, gamma, x, t, x_interface=0.0):
    """Exact solution of the 1D ideal-gas Riemann problem (Toro 2009, ch. 4).

    Parameters
    ----------
    left, right : dict
        Initial states with float keys ``"rho"`` (> 0), ``"p"`` (> 0) and ``"v"``;
        `left` occupies ``x < x_interface``.
    gamma : float
        Adiabatic index, ``> 1``.
    x : array_like
        Sample positions.
    t : float
        Time, ``>= 0``.  At ``t == 0`` the initial states are returned (``x < x_interface``
        left, otherwise right).
    x_interface : float, optional
        Initial position of the discontinuity.

    Returns
    -------
    dict
        ``"rho"``, ``"v"``, ``"p"``, ``"u"`` : ndarray of the shape of `x` (``u`` is the
        specific internal energy ``p/((gamma - 1) rho)``, 0 in vacuum), and floats
        ``"pstar"``, ``"vstar"`` (from :func:`gsph.hydro.riemann.exact_star`).
        If vacuum is generated (``2 (cL + cR)/(gamma - 1) <= vR - vL``, Toro §4.6) the
        region between the two fan tails has ``rho = p = u = 0`` and ``v = (x - x_interface)/t``
        (continuous with both fans); then ``pstar = 0`` and ``vstar = (vL + vR)/2``.

    Raises
    ------
    ValueError
        For a missing or non-finite field, non-positive density or pressure, ``gamma <= 1``
        or ``t < 0``.
    """
    rhoL, pL, uL = _check_state(left, "left")
    rhoR, pR, uR = _check_state(right, "right")
    try:
        gamma = float(gamma)
        t = float(t)
        x_interface = float(x_interface)
    except (TypeError, ValueError):
        raise ValueError("gamma, t and x_interface must be real numbers") from None
    if not (math.isfinite(gamma) and gamma > 1.0):
        raise ValueError(f"gamma must be > 1, got {gamma!r}")
    if not (math.isfinite(t) and t >= 0.0):
        raise ValueError(f"t must be >= 0, got {t!r}")
    if not math.isfinite(x_interface):
        raise ValueError(f"x_interface must be finite, got {x_interface!r}")
    x = np.asarray(x, dtype=float)
    shape = x.shape
    xs = x.ravel()

    pstar, vstar = exact_star(rhoL, pL, uL, rhoR, pR, uR, gamma)
    pstar = float(pstar)
    vstar = float(vstar)
    cL = math.sqrt(gamma * pL / rhoL)
    cR = math.sqrt(gamma * pR / rhoR)

    if t == 0.0:
        isl = xs < x_interface
        rho = np.where(isl, rhoL, rhoR)
        v = np.where(isl, uL, uR)
        p = np.where(isl, pL, pR)
    else:
        S = (xs - x_interface) / t
        rho = np.empty_like(S)
        v = np.empty_like(S)
        p = np.empty_like(S)
        vacuum = 2.0 * (cL + cR) / (gamma - 1.0) <= uR - uL
        if vacuum:
            # Toro §4.6: left fan ends at uL + 2cL/(gamma-1), right fan starts at
            # uR - 2cR/(gamma-1); each fan is sampled with p* = 0 and v* = its front speed.
            sL = uL + 2.0 * cL / (gamma - 1.0)
            sR = uR - 2.0 * cR / (gamma - 1.0)
            lm = S <= sL
            rm = S >= sR
            vm = ~(lm | rm)
            rho[vm] = 0.0
            v[vm] = S[vm]
            p[vm] = 0.0
        else:
            lm = S <= vstar
            rm = ~lm
        r_, v_, p_ = _sample_left(S[lm], rhoL, pL, uL, cL, pstar, vstar, gamma, vacuum)
        rho[lm], v[lm], p[lm] = r_, v_, p_
        # Right wave by mirror symmetry: x -> -x, v -> -v.
        r_, v_, p_ = _sample_left(-S[rm], rhoR, pR, -uR, cR, pstar, -vstar, gamma, vacuum)
        rho[rm], v[rm], p[rm] = r_, -v_, p_

    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(rho > 0.0, p / ((gamma - 1.0) * np.where(rho > 0.0, rho, 1.0)), 0.0)
    return {
        "rho": rho.reshape(shape),
        "v": v.reshape(shape),
        "p": p.reshape(shape),
        "u": u.reshape(shape),
        "pstar": pstar,
        "vstar": vstar,
    }
