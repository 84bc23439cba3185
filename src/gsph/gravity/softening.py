"""Force terms of the adaptive softening: the softening is h, and h follows the density.

With the softening of every particle equal to its smoothing length, h_i = eta (m_i /
rho*_i)^(1/d) with rho*_i = sum_k m_k W(x_i - x_k, c h_i) (Inutsuka 2002 §4; c is the
scheme's ``c_smooth``), the potential energy E_pot(x, h(x)) changes as the particles move
also through h. Energy is conserved when the force carries that derivative too (Price &
Monaghan 2007, MNRAS 374, 1347, §2-3). For the self-consistent h, dh_i/drho*_i =
-h_i / (d rho*_i Omega_i) with Omega_i = 1 + (h_i / (d rho*_i)) drho*_i/dh_i, and

    a_i += -sum_k m_k [zeta_i grad_i W(x_i - x_k, c h_i) + zeta_k grad_i W(x_i - x_k, c h_k)],
    zeta_i = -(h_i / (d rho*_i Omega_i)) (1/m_i) dE_pot/dh_i,

which is antisymmetric in each pair (momentum is conserved) and does the work
-sum_i dE_pot/dh_i dh_i/dt. With the scheme's default ``smoothing="consistent"`` a
:class:`gsph.Simulation` solves for that h at the positions of every step (Newton
iteration to a relative residual ``Simulation.H_TOL`` = 1e-6), so the terms are those of
the h the forces see and the energy error left is that of the kick-drift-kick step; with
``"lagged"`` h of step n + 1 comes from the rho* of step n (one iteration per step), which
adds an error first order in the step. W is rho*'s kernel, the Gaussian with a smooth cut-off Q
(:func:`gsph.kernels.smooth_cut_wd`), whose gradient is grad_i W(r, w) = -2 (x_i - x_k) /
w^2 c_s w^-d [exp(-r^2/w^2) - exp(-Q^2)], or with a Wendland kernel the kernel itself of
support w = q_max c h, grad_i W = -c_d w^-(d+2) (-f'(q)/q) (x_i - x_k)
(:func:`gsph.kernels.wendland_shape`). The softening of the potential stays the seed's
Gaussian-convolved one with softening h (eq. 55) for every hydro kernel.
"""
import math

import numpy as np
from numba import prange

from .._jit import PAIR_CHUNK, hot_loop
from ..kernels import WENDLAND_C4, wendland_shape
from ..neighbours import pair_vector

__all__ = ["softening_accelerations", "OMEGA_MIN"]

#: Omega is bounded below by this: where the h iteration barely contracts (Omega -> 0,
#: e.g. a particle with no neighbours, which has Omega = 0) h does not reach its fixed
#: point, and 1/Omega, its response summed over all later steps, would diverge.
OMEGA_MIN = 0.25


@hot_loop
def _pair_sum(pi, pj, pos, wrap, half, owner, n_rows, mass, coef, inv_w2, q_max, kind, dim,
              acc):
    """acc_i = -sum_k m_k [zeta_i grad W(c h_i) + zeta_k grad W(c h_k)] of the first
    ``n_rows`` particles, streamed over the pairs (:mod:`gsph._jit`), with grad_i W(w) =
    coef / zeta * (exp(-r^2 / w^2) - exp(-q_max^2)) (x_i - x_k), coef = -2 zeta c_s
    w^-(d+2) and inv_w2 = 1 / w^2 per particle (w = c h); for a Wendland kernel (``kind``
    >= WENDLAND_C4) grad_i W(w) = coef / zeta * (-f'(q)/q) (x_i - x_k), q = r / w, with
    coef = -zeta c_d w^-(d+2) and w = q_max c h its support."""
    q2 = q_max * q_max
    compact = kind >= WENDLAND_C4
    e_cut = math.exp(-q2)
    for a in prange(n_rows):
        for x in range(3):
            acc[a, x] = 0.0
    npair = pi.shape[0]
    buf = np.empty((min(PAIR_CHUNK, npair), 4))
    for c0 in range(0, npair, PAIR_CHUNK):
        c1 = min(c0 + PAIR_CHUNK, npair)
        for k in prange(c0, c1):
            i = pi[k]
            j = pj[k]
            b = buf[k - c0]
            b[0], b[1], b[2], r = pair_vector(pos, wrap, half, i, j)
            rr = r * r
            g = 0.0
            if compact:
                if rr * inv_w2[i] < 1.0:
                    g += coef[i] * wendland_shape(math.sqrt(rr * inv_w2[i]), kind, dim)[1]
                if rr * inv_w2[j] < 1.0:
                    g += coef[j] * wendland_shape(math.sqrt(rr * inv_w2[j]), kind, dim)[1]
            else:
                if rr * inv_w2[i] < q2:
                    g += coef[i] * (math.exp(-rr * inv_w2[i]) - e_cut)
                if rr * inv_w2[j] < q2:
                    g += coef[j] * (math.exp(-rr * inv_w2[j]) - e_cut)
            b[3] = g
        for k in range(c0, c1):
            b = buf[k - c0]
            for side in range(2):
                a, o = (pi[k], pj[k]) if side == 0 else (pj[k], pi[k])
                t = owner[a]
                if t < 0:
                    continue
                s = -mass[o] * b[3] * (1.0 if side == 0 else -1.0)
                acc[t, 0] += s * b[0]
                acc[t, 1] += s * b[1]
                acc[t, 2] += s * b[2]


def softening_accelerations(pairs, mass, h, rho_star, omega, dphi_dh, c_smooth, dim, norm,
                            q_max, kind=0):
    """The accelerations that make an adaptive (h-following) softening conserve energy.

    Parameters
    ----------
    pairs : gsph.neighbours.PairList
        All pairs within the support of the smoothing kernel of width ``c_smooth`` h.
    mass, h : ndarray, shape (N,)
        Masses and smoothing lengths (the softening), code units.
    rho_star, omega : ndarray, shape (N,)
        rho* and Omega over ``pairs``, from :func:`gsph.hydro.density.density_sums`.
    dphi_dh : ndarray, shape (N,)
        (1/m_i) dE_pot/dh_i, from a gravity solver's ``compute(..., dphi_dh=True)``.
    c_smooth, dim, norm, q_max : float
        The scheme's rho* width factor, the dimension, the normalisation of rho*'s kernel
        (:meth:`gsph.kernels.Gaussian.smooth_norm`, or a Wendland kernel's c_d) and its
        cut-off in units of the width.
    kind : int
        rho*'s kernel (``kernel.code``: the Gaussian with its smooth cut-off, or
        :data:`gsph.kernels.WENDLAND_C4` / ``WENDLAND_C6``).

    Returns
    -------
    ndarray, shape (N, 3)
        The accelerations of the module docstring's equation (Omega bounded below by
        :data:`OMEGA_MIN`).
    """
    n = len(mass)
    zeta = -h / (dim * rho_star * np.maximum(omega, OMEGA_MIN)) * dphi_dh
    compact = kind >= WENDLAND_C4
    w = (q_max if compact else 1.0) * c_smooth * h
    coef = (-1.0 if compact else -2.0) * zeta * norm * w ** (-dim - 2.0)
    acc = np.empty((n, 3))
    _pair_sum(pairs.n_pairs, pairs.i, pairs.j, pairs.pos, pairs.wrap, pairs.half, pairs.owner,
              n, mass, coef, 1.0 / w ** 2, float(q_max), int(kind), int(dim), acc)
    return acc
