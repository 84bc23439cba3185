"""Summation density, smoothing length from density, gradients and signal speeds.

All kernels stream over the pairs of a :class:`gsph.neighbours.PairList` in chunks (see
:mod:`gsph._jit`): each particle sums its pair terms in pair order, so the result does not
depend on the number of threads.

References: Inutsuka (2002, JCP 179, 238) §4 (h from a smoothed density) and eq. (13)
(Gaussian kernel); Kitajima, Inutsuka & Seno (2025, arXiv:2510.18251) for iterating h at
start-up; Springel & Hernquist (2002, MNRAS 333, 649) §2 and Price & Monaghan (2007, MNRAS
374, 1347) §3 for the Newton iteration of the self-consistent h (the per-row pass
:func:`smoothed_density_rows`).
"""
import math

import numba
import numpy as np
from numba import prange

from .._jit import PAIR_CHUNK, hot_loop
from ..kernels import (GAUSSIAN_SHARP, GAUSSIAN_SMOOTH, WENDLAND_C4, gaussian_wd, smooth_cut_wd,
                       wendland_gf, wendland_shape, wendland_wd)
from ..neighbours import pair_vector

__all__ = ["density_sums", "gradients_and_signal_speed", "smoothed_density_rows",
           "smoothing_length"]


@numba.njit(cache=True, inline="always")
def _smoothed_term(r2, mo, hs, hsinvd, snorm, q2, e_cut, dim, with_omega, kind):
    """A neighbour's term of rho* and of the Omega sum of :func:`density_sums`: m_o W_s(r,
    hs) and m_o W_s - m_o snorm hs^-d 2 q^2 g(q) / d (0 where W_s is or not
    ``with_omega``), from the squared distance ``r2``. For a compact kernel ``kind``, hs is
    its support radius and the terms are m_o W and m_o snorm hs^-d [f(q) - q^2 (-f'/q) / d]
    (:func:`gsph.kernels.wendland_shape`)."""
    if kind >= WENDLAND_C4:
        f, g = wendland_shape(math.sqrt(r2) / hs, kind, dim)
        ws = mo * snorm * hsinvd * f
        if not with_omega or ws == 0.0:
            return ws, 0.0
        return ws, ws - mo * snorm * hsinvd * g * (r2 / (hs * hs)) / dim
    ws = mo * smooth_cut_wd(r2, hs, hsinvd, snorm, q2)
    if not with_omega or ws == 0.0:
        return ws, 0.0
    qq = r2 / (hs * hs)
    return ws, ws - mo * snorm * hsinvd * 2.0 * qq * (math.exp(-qq) - e_cut) / dim


@numba.njit(cache=True, inline="always")
def _kernel_widths(h, c_smooth, q_max, compact, dim):
    """(hk, hk^-d, hs, hs^-d) of a particle: the widths of W and of rho*'s kernel, h and
    c_smooth h, or for a compact kernel their support radii q_max h and q_max c_smooth h."""
    hk = q_max * h if compact else h
    hs = c_smooth * hk
    return hk, hk ** (-dim), hs, hs ** (-dim)


@hot_loop
def density_sums(pi, pj, pos, wrap, half, owner, n_rows, mass, h, c_smooth, dim, norm, snorm,
                 q_max, kind, omega):
    """Summation density rho_i = sum_j m_j W(x_i - x_j, h_i) (I02 eq. 11) and the smoothed
    density rho*_i = sum_j m_j W_s(x_i - x_j, c_smooth h_i) that sets h (I02 §4), self terms
    included, in one streamed pass over the pairs ``pi, pj`` of a
    :class:`gsph.neighbours.PairList` (``pos, wrap, half, owner``: its positions, images
    and the particle each pair term goes to) for the first ``n_rows`` particles. The
    kernel is ``kind`` (:attr:`gsph.kernels.Gaussian.code`; False and True: the sharp and
    smooth Gaussian). W is the truncated Gaussian (normalisation ``norm``), or for
    GAUSSIAN_SMOOTH the Gaussian with a smooth cut-off; W_s is the latter always
    (:func:`gsph.kernels.smooth_cut_wd`, normalisation ``snorm``), so that h is a
    continuous function of the positions. A compact kernel (support q_max h) is smooth at
    its support and is both W and W_s (:func:`gsph.kernels.wendland_wd`).

    Where ``omega`` has ``n_rows`` entries (an empty array skips it) it is filled with
    Omega_i = 1 + (h_i / (d rho*_i)) drho*_i/dh_i = 1 - sum_j m_j snorm H^-d [f(q) - 2 q^2
    g(q) / d] / rho*_i, H = c_smooth h_i, q = r_ij / H, f the bracket of W_s and g(q) =
    exp(-q^2) - exp(-Q^2) (q f'(q) = -2 q^2 g): the factor of the self-consistent h (for the
    dh/dx terms of :mod:`gsph.gravity.softening`); for a compact kernel the same with
    its own f and -f'/q in place of 2 g (H = q_max c_smooth h)."""
    rho = np.empty(n_rows)
    rho_star = np.empty(n_rows)
    with_omega = omega.shape[0] > 0
    q2 = q_max * q_max
    e_cut = math.exp(-q2)
    compact = kind >= WENDLAND_C4
    n_all = h.shape[0]
    hk = np.empty(n_all)
    hinvd = np.empty(n_all)
    hs = np.empty(n_all)
    hsinvd = np.empty(n_all)
    for a in prange(n_all):
        hk[a], hinvd[a], hs[a], hsinvd[a] = _kernel_widths(h[a], c_smooth, q_max, compact, dim)
    for a in prange(n_rows):
        if compact:
            rho[a] = mass[a] * wendland_wd(0.0, hk[a], hinvd[a], norm, kind, dim)
        elif kind == GAUSSIAN_SMOOTH:
            rho[a] = mass[a] * smooth_cut_wd(0.0, h[a], hinvd[a], norm, q2)
        else:
            rho[a] = mass[a] * norm * hinvd[a]
        rho_star[a], _ = _smoothed_term(0.0, mass[a], hs[a], hsinvd[a], snorm, q2, e_cut, dim,
                                        False, kind)
        if with_omega:
            omega[a] = rho_star[a]
    npair = pi.shape[0]
    buf = np.empty((min(PAIR_CHUNK, npair), 6))
    for c0 in range(0, npair, PAIR_CHUNK):
        c1 = min(c0 + PAIR_CHUNK, npair)
        for k in prange(c0, c1):
            i = pi[k]
            j = pj[k]
            rp = pair_vector(pos, wrap, half, i, j)[3]
            r2 = rp * rp
            b = buf[k - c0]
            for side in range(2):
                a, o = (i, j) if side == 0 else (j, i)
                mo = mass[o]
                if compact:
                    b[3 * side] = mo * wendland_wd(r2, hk[a], hinvd[a], norm, kind, dim)
                elif kind == GAUSSIAN_SMOOTH:
                    b[3 * side] = mo * smooth_cut_wd(r2, h[a], hinvd[a], norm, q2)
                else:
                    b[3 * side] = mo * gaussian_wd(r2, h[a], hinvd[a], norm, q2)
                b[3 * side + 1], b[3 * side + 2] = _smoothed_term(
                    r2, mo, hs[a], hsinvd[a], snorm, q2, e_cut, dim, with_omega, kind)
        for k in range(c0, c1):
            b = buf[k - c0]
            for side in range(2):
                a = owner[pi[k] if side == 0 else pj[k]]
                if a >= 0:
                    rho[a] += b[3 * side]
                    rho_star[a] += b[3 * side + 1]
                    if with_omega and b[3 * side + 1] != 0.0:
                        omega[a] += b[3 * side + 2]
    if with_omega:
        for a in prange(n_rows):
            omega[a] = 1.0 - omega[a] / rho_star[a]
    return rho, rho_star


@hot_loop
def smoothed_density_rows(sel, pi, pj, pos, wrap, half, owner, slot, rows, mass, h, c_smooth,
                          dim, snorm, q_max, kind=GAUSSIAN_SHARP):
    """rho* and Omega (as :func:`density_sums`) of the particles ``rows[s]`` with smoothing
    lengths ``h[s]``, summed over only the pairs ``sel`` (indices into ``pi, pj``) of a
    :class:`gsph.neighbours.PairList`: those with a member whose ``owner`` is a row
    (``slot[owner]`` is its index s in ``rows``, -1 for the other particles). The pass of
    the smoothing-length iteration: its cost is that of the rows' pairs. ``mass`` covers
    every particle of the pair list (ghosts and images included); ``kind`` the kernel's
    code (the Gaussian's rho* kernel is the smoothly cut one for either code).

    Returns ``(rho_star, omega)``, one entry per row; with the same pairs and h the values
    are bitwise those of :func:`density_sums` (the same terms in the same order)."""
    n_slots = rows.shape[0]
    rho_star = np.empty(n_slots)
    omega = np.empty(n_slots)
    q2 = q_max * q_max
    e_cut = math.exp(-q2)
    compact = kind >= WENDLAND_C4
    hs = np.empty(n_slots)
    hsinvd = np.empty(n_slots)
    for s in prange(n_slots):
        _, _, hs[s], hsinvd[s] = _kernel_widths(h[s], c_smooth, q_max, compact, dim)
        rho_star[s], _ = _smoothed_term(0.0, mass[rows[s]], hs[s], hsinvd[s], snorm, q2, e_cut,
                                        dim, False, kind)
        omega[s] = rho_star[s]
    npair = sel.shape[0]
    buf = np.empty((min(PAIR_CHUNK, npair), 4))
    for c0 in range(0, npair, PAIR_CHUNK):
        c1 = min(c0 + PAIR_CHUNK, npair)
        for kk in prange(c0, c1):
            k = sel[kk]
            i = pi[k]
            j = pj[k]
            rp = pair_vector(pos, wrap, half, i, j)[3]
            b = buf[kk - c0]
            for side in range(2):
                a, o = (i, j) if side == 0 else (j, i)
                s = slot[owner[a]] if owner[a] >= 0 else -1
                if s >= 0:
                    b[2 * side], b[2 * side + 1] = _smoothed_term(
                        rp * rp, mass[o], hs[s], hsinvd[s], snorm, q2, e_cut, dim, True, kind)
                else:
                    b[2 * side] = 0.0
        for kk in range(c0, c1):
            b = buf[kk - c0]
            k = sel[kk]
            for side in range(2):
                a = owner[pi[k] if side == 0 else pj[k]]
                if a >= 0 and slot[a] >= 0 and b[2 * side] != 0.0:
                    rho_star[slot[a]] += b[2 * side]
                    omega[slot[a]] += b[2 * side + 1]
    for s in prange(n_slots):
        omega[s] = 1.0 - omega[s] / rho_star[s]
    return rho_star, omega


def smoothing_length(mass, rho_star, dim, eta):
    """h_i = eta (m_i / rho*_i)^(1/d) (I02 §4)."""
    return eta * (mass / rho_star) ** (1.0 / dim)


@hot_loop
def gradients_and_signal_speed(pi, pj, pos, wrap, half, owner, n_rows, mass, h, rho, p, c, vel,
                               dim, norm, q_max, kind, with_gradients, grad_rho, grad_p,
                               grad_v, v_sig):
    """Gradients of rho, P and v and the pairwise signal speed of the first ``n_rows``
    particles, in one streamed pass over the pairs (as :func:`density_sums`).

    Gradients use the difference form grad f_i = sum_j (m_j/rho_j)(f_j - f_i) grad_i W(h_i)
    with grad_i W = -2 (x_i - x_j)/h_i^2 W (I02 eq. 13), W in it replaced by norm h^-d
    [exp(-q^2) - exp(-q_max^2)] for GAUSSIAN_SMOOTH (the gradient of the smoothly cut
    Gaussian), or grad_i W = -F (x_i - x_j) with F of :func:`gsph.kernels.wendland_gf` for
    a compact kernel ``kind`` (support q_max h); ``grad_v[i, a, b]`` = d v_b / d x_a.
    They are filled only when ``with_gradients`` (second order or cubic interpolation).

    The signal speed is v_sig,i = max(c_i, max_j [ (c_i + c_j)/2 - 3/2 min(0, v_ij . e_ij) ]),
    which reduces to c_i in uniform gas (the Lagrangian CFL of I02 §4) and bounds the step
    of colliding cold flows, where c alone would allow an unbounded step.
    """
    q2 = q_max * q_max
    e_cut = math.exp(-q2)
    compact = kind >= WENDLAND_C4
    n_all = h.shape[0]
    hk = np.empty(n_all)
    hinvd = np.empty(n_all)
    for a in prange(n_all):
        hk[a], hinvd[a], _, _ = _kernel_widths(h[a], 1.0, q_max, compact, dim)
    for a in prange(n_rows):
        v_sig[a] = c[a]
        if with_gradients:
            for x in range(3):
                grad_rho[a, x] = 0.0
                grad_p[a, x] = 0.0
                for y in range(3):
                    grad_v[a, x, y] = 0.0
    npair = pi.shape[0]
    buf = np.empty((min(PAIR_CHUNK, npair), 7))
    for c0 in range(0, npair, PAIR_CHUNK):
        c1 = min(c0 + PAIR_CHUNK, npair)
        for k in prange(c0, c1):
            i = pi[k]
            j = pj[k]
            b = buf[k - c0]
            b[0], b[1], b[2], rr = pair_vector(pos, wrap, half, i, j)
            b[3] = -math.inf
            if rr > 0.0:
                w_ij = ((vel[i, 0] - vel[j, 0]) * b[0] + (vel[i, 1] - vel[j, 1]) * b[1]
                        + (vel[i, 2] - vel[j, 2]) * b[2]) / rr
                b[3] = 0.5 * (c[i] + c[j]) - 1.5 * min(0.0, w_ij)
            if with_gradients:
                for side in range(2):
                    a, o = (i, j) if side == 0 else (j, i)
                    if compact:
                        b[4 + side] = -mass[o] / rho[o] * wendland_gf(rr * rr, hk[a], hinvd[a],
                                                                      norm, kind, dim)
                        continue
                    wk = gaussian_wd(rr * rr, h[a], hinvd[a], norm, q2)
                    if kind == GAUSSIAN_SMOOTH and wk != 0.0:
                        wk -= norm * hinvd[a] * e_cut
                    b[4 + side] = mass[o] / rho[o] * (-2.0 / (h[a] * h[a])) * wk
        for k in range(c0, c1):
            b = buf[k - c0]
            for side in range(2):
                a, o = (pi[k], pj[k]) if side == 0 else (pj[k], pi[k])
                t = owner[a]
                if t < 0:
                    continue
                if b[3] > v_sig[t]:
                    v_sig[t] = b[3]
                f = b[4 + side]
                if not with_gradients or f == 0.0:
                    continue
                s = 1.0 if side == 0 else -1.0
                gx = f * (s * b[0])
                gy = f * (s * b[1])
                gz = f * (s * b[2])
                d = rho[o] - rho[a]
                grad_rho[t, 0] += d * gx
                grad_rho[t, 1] += d * gy
                grad_rho[t, 2] += d * gz
                d = p[o] - p[a]
                grad_p[t, 0] += d * gx
                grad_p[t, 1] += d * gy
                grad_p[t, 2] += d * gz
                for y in range(3):
                    d = vel[o, y] - vel[a, y]
                    grad_v[t, 0, y] += d * gx
                    grad_v[t, 1, y] += d * gy
                    grad_v[t, 2, y] += d * gz
