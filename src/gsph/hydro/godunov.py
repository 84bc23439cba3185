"""Godunov SPH pair forces (Inutsuka 2002, JCP 179, 238).

Every pair (i, j) exchanges momentum and energy through the solution (P*, v*) of a 1D
Riemann problem along the pair axis ``e_ij = (x_i - x_j) / r_ij``.  With variable h the pair vector is
(I02 eqs. 67-68, "EoM7/EoE7")

    G_ij = V2_ij(h_i) grad_i W(x_i - x_j, sqrt2 h_i) + V2_ij(h_j) grad_i W(x_i - x_j, sqrt2 h_j),

and the equations of motion and energy are

    dv_i/dt = -sum_j m_j P*_ij G_ij,     du_i/dt = -sum_j m_j P*_ij (v*_ij - v*_i) . G_ij,

integrated with the time-centred velocity v*_i = v_i + dv_i/2 so that total energy is
conserved to round-off (I02 eq. CoE).  Each pair's Riemann problem is solved once, in
parallel over a chunk of pairs, and its terms are added to both particles in pair order
(:mod:`gsph._jit`), so the result is bitwise independent of the number of threads.

V2_ij(h) is the 1D-projected kernel-weighted mean of 1/rho^2 (I02 eqs. 51-64): constant
("none"), linear or cubic Hermite interpolation of V = 1/rho along the pair axis.

Compact kernels (:class:`gsph.kernels.WendlandC4`, :class:`~gsph.kernels.WendlandC6`).
The product of two of them is no kernel of the family, so the sqrt2 h convolution does
not apply and the pair force uses the kernel itself (Cha & Whitworth 2003, MNRAS 340,
73; Murante et al. 2011, MNRAS 417, 136),

    G_ij = V2_ij(h_i) grad_i W(x_i - x_j, h_i) + V2_ij(h_j) grad_i W(x_i - x_j, h_j).

V2_ij(h) is, as I02's, the mean of V(s)^2 under the product kernel W(x - x_i, h) W(x -
x_j, h) projected on the pair axis, w(s) = int W(x - x_i, h) W(x - x_j, h) d^(d-1)x_perp
(for the Gaussian the Gaussian of width h/sqrt2 about the midpoint). For any radial
kernel w is even in s, so with V = a s^3 + b s^2 + c s + d

    <V^2> = a^2 <s^6> + (2ac + b^2) <s^4> + (2bd + c^2) <s^2> + d^2,
    <s V^2> = 2ab <s^6> + 2(ad + bc) <s^4> + 2cd <s^2>

(:func:`_v2_mean`; s* = <s V^2> / <V^2> at h_m^2 = (h_i^2 + h_j^2)/2, as before), with the
Gaussian's moments h^2/4, 3h^4/16, 15h^6/64 or, for a compact kernel of support H, <s^n> =
H^n mu_n(q) at q = r_ij / H (zero for q >= 2, where the supports do not overlap). mu_n is
computed by quadrature over the lens of the two supports
(:meth:`gsph.kernels.WendlandC4.pair_moments`, converged to 1e-13), tabulated once per
kernel and dimension at 257 q in units of the lens half-length, mu_n / (1 - q/2)^n, and
interpolated (:func:`_table_moments`, 4-point Lagrange, 6e-9 of the moments). The pair
terms stay antisymmetric: momentum and energy are conserved to round-off.

Grad-h terms (option ``grad_h``). With h_i set by rho*_i (h_i rho*_i^(1/d) = eta
m_i^(1/d)), the density a particle sees changes also through its h: drho*_i/dt =
(1/Omega_i) sum_j m_j v_ij . grad_i W(x_i - x_j, c h_i), Omega_i = 1 + (h_i / (d rho*_i))
drho*_i/dh_i (Springel & Hernquist 2002, MNRAS 333, 649, eqs. 7-8; Price & Monaghan 2007,
MNRAS 374, 1347, eq. 12). Each side's kernel term of the pair force then carries its own
particle's factor,

    G_ij = V2_ij(h_i) grad_i W(x_i - x_j, w h_i) / Omega_i + V2_ij(h_j) grad_i W(x_i - x_j,
    w h_j) / Omega_j

(w = sqrt2 for the Gaussian, 1 for a compact kernel), as the f_i of Springel & Hernquist's
eq. 7 multiply theirs. G_ij is still antisymmetric and enters the momentum and energy
equations alike, so both stay conserved to round-off; the pressure work now follows the
density rise of a clump whose h shrinks with it. Omega is that of rho*
(:func:`gsph.hydro.density.density_sums`), the density whose kernel the force's is for a
compact kernel (c_smooth 1) and for the Gaussian at its default c_smooth = sqrt2 (the
width of I02's product kernel); it is bounded below by
:data:`gsph.gravity.softening.OMEGA_MIN`, as in the softening's terms.

Energy split (option ``energy_split``). The pair's heating, m_i m_j P* (v_i - v_j) . G_ij
per unit time, is shared between the two particles by the interface velocity V of the
work term w = V . P* G_ij (du_i/dt gets -m_j (w - v_i . P* G_ij), du_j the rest; their sum
does not depend on V, so any V conserves the energy to round-off). "riemann" (I02): V =
v*, the contact velocity of the pair's Riemann problem. "kernel": V = (1 - a_i) v_i + a_i
v_j along the force axis, a_i = T_i / (T_i + T_j) with T_i = V2_ij(h_i) |grad W(w h_i)| /
Omega_i the pair's kernel term of particle i, so that each particle is heated by its own
kernel's share, as in the energy equation of SPH with variable h, du_i/dt = (P_i /
(Omega_i rho_i^2)) sum_j m_j v_ij . grad_i W(h_i) (Springel & Hernquist 2002, eq. 9; Price
2012, J. Comput. Phys. 231, 759, eq. 76). Where h_i and h_j differ little (a_i ~ 1/2) V
is the pair's mean velocity. Limitation: V is taken at the step's start, so the kinetic
energy a particle gains within the step is paid from its own u (second order in the
step), where I02's v* has the pair's interface do that work; a cold particle struck by a
strong blast can then reach u <= 0 (a Sedov hot spot with individual time steps does).
Where a dense clump of small h meets diffuse gas of large
h, "riemann" gives the clump particles half of the work of the diffuse neighbours'
kernels, so a contracting clump that its surroundings recede from cools while its density
rises (measured in the Evrard collapse: :doc:`/gravity`, known limits), "kernel" does not.
"""
import math
import numbers

import numba
import numpy as np
from numba import prange

from .._jit import PAIR_CHUNK, hot_loop
from ..gravity.softening import OMEGA_MIN
from ..kernels import GAUSSIAN_SMOOTH, WENDLAND_C4, Gaussian, wendland_shape
from ..neighbours import pair_vector
from .riemann import solve, solver_code
from .scheme import Scheme, check_choice, check_number

__all__ = ["Godunov"]

INTERPOLATIONS = {"none": 0, "linear": 1, "cubic": 2}
LIMITERS = {"i02": 0, "monotone": 1, "van_leer": 2}
PREDICTORS = {"characteristic": 0, "hancock": 1}
#: How a pair's heating is shared (module docstring, "Energy split").
ENERGY_SPLITS = ("riemann", "kernel")
#: The empty moment table of the Gaussian, read-only like the compact kernels' tables so
#: that the pair pass compiles once for every kernel.
_NO_TABLE = np.zeros((0, 3))
_NO_TABLE.setflags(write=False)

#: The limiters' sign tests treat a projected slope as zero where it lies below SLOPE_NOISE
#: times its pair's scale: (abs(q_i) + abs(q_j)) / r plus the two particles' gradient norms
#: for q = rho, P (V = 1/rho for the cubic), abs(v_i - v_j) / r plus the gradient norms for
#: the velocity (Galilean invariant). In a symmetric flow the slope across a symmetry plane
#: is zero, and its computed value is round-off whose sign depends on the particle
#: numbering; without this floor that sign switched whole slopes on and off. The round-off
#: reaches 1e-11 of the scale (with 1e-12 the Lax-Liu problem of tests/test_symmetry.py
#: loses its diagonal symmetry at 2e-5); a slope of 1e-10 of its scale changes a state by
#: 1e-10 of its value.
SLOPE_NOISE = 1e-10


@numba.njit(cache=True, inline="always")
def _above_noise(a, b, scale):
    """Whether both slopes ``a`` and ``b`` exceed SLOPE_NOISE times their pair's ``scale``
    in magnitude (the callers first test the cheap sign product, so that the scale is only
    computed for slopes of opposite signs)."""
    return min(abs(a), abs(b)) > SLOPE_NOISE * scale


@numba.njit(cache=True, inline="always")
def _norm1(g, i):
    """Sum of abs(g[i, a]) over the three components of a vector field ``g``."""
    return abs(g[i, 0]) + abs(g[i, 1]) + abs(g[i, 2])


@numba.njit(cache=True, inline="always")
def _velocity_scale(vel, grad_v, i, j, rr):
    """Slope scale of the velocity in pair (i, j): abs(v_i - v_j) / r plus the norms of both
    velocity gradients (Galilean invariant)."""
    s = (abs(vel[i, 0] - vel[j, 0]) + abs(vel[i, 1] - vel[j, 1])
         + abs(vel[i, 2] - vel[j, 2])) / rr
    for a in range(3):
        s += _norm1(grad_v[i], a) + _norm1(grad_v[j], a)
    return s


@numba.njit(cache=True, inline="always")
def _bounded(delta, jump):
    """``delta`` clipped to the interval between 0 and ``jump``."""
    if jump >= 0.0:
        return min(max(delta, 0.0), jump)
    return max(min(delta, 0.0), jump)


@numba.njit(cache=True, inline="always")
def _mc_slope(slope, dq, rr):
    """Van Leer's monotonised-central limit of one particle's slope against the pair jump
    dq = q_i - q_j, with the far-side difference reconstructed as 2 slope rr - dq
    (Iwasaki & Inutsuka 2011 form)."""
    d = slope * rr
    dp = 2.0 * d - dq
    if d * dq <= 0.0 or d * dp <= 0.0:
        return 0.0
    m = min(2.0 * abs(dq), abs(d), 2.0 * abs(dp))
    return math.copysign(m, d) / rr


@numba.njit(cache=True, inline="always")
def _gaussian_moments(h2):
    """<s^2>, <s^4>, <s^6> of the Gaussian pair weight W_1D(s, h/sqrt2): h^2/4, 3h^4/16,
    15h^6/64 (I02 eqs. 52, 63-64)."""
    h4 = h2 * h2
    return 0.25 * h2, 3.0 / 16.0 * h4, 15.0 / 64.0 * (h4 * h2)


@numba.njit(cache=True, inline="always")
def _table_moments(table, q, hh2):
    """<s^2>, <s^4>, <s^6> of a compact kernel's pair weight at q = r/H (``hh2`` = H^2),
    interpolated (4-point Lagrange) in its :meth:`gsph.kernels.WendlandC4.pair_moment_table`
    (uniform in q on [0, 2], in units of the lens half-length (1 - q/2) H); zero for q >= 2,
    where the two supports do not overlap."""
    n = table.shape[0] - 1
    x = 0.5 * n * q
    if x >= n:
        return 0.0, 0.0, 0.0
    lens = (1.0 - 0.5 * q) * (1.0 - 0.5 * q) * hh2
    k = min(max(int(x), 1), n - 2)
    t = x - k
    w0 = -t * (t - 1.0) * (t - 2.0) / 6.0
    w1 = 0.5 * (t + 1.0) * (t - 1.0) * (t - 2.0)
    w2 = -0.5 * (t + 1.0) * t * (t - 2.0)
    w3 = (t + 1.0) * t * (t - 1.0) / 6.0
    m2 = w0 * table[k - 1, 0] + w1 * table[k, 0] + w2 * table[k + 1, 0] + w3 * table[k + 2, 0]
    m4 = w0 * table[k - 1, 1] + w1 * table[k, 1] + w2 * table[k + 1, 1] + w3 * table[k + 2, 1]
    m6 = w0 * table[k - 1, 2] + w1 * table[k, 2] + w2 * table[k + 1, 2] + w3 * table[k + 2, 2]
    return m2 * lens, m4 * (lens * lens), m6 * (lens * lens * lens)


@numba.njit(cache=True, inline="always")
def _v2_mean(a, b, c, d, moments):
    """<V^2> and <s V^2> for V = a s^3 + b s^2 + c s + d over a pair weight even in s
    with the ``moments`` <s^2>, <s^4>, <s^6> (I02 eqs. 51-64)."""
    m2, m4, m6 = moments
    v2 = m6 * a * a + m4 * (2.0 * a * c + b * b) + m2 * (2.0 * b * d + c * c) + d * d
    sv2 = 2.0 * m6 * a * b + 2.0 * m4 * (a * d + b * c) + 2.0 * m2 * c * d
    return v2, sv2


@numba.njit(cache=True, inline="always")
def half_step_axis(d0, d1, d2, rr, vel_drift, i, j, hdt):
    """Unit vector of the pair axis at the half step, x_i - x_j + (v_i - v_j) dt/2 (``d0,
    d1, d2``: x_i - x_j, ``rr`` its length, ``hdt`` = dt/2, ``vel_drift`` the velocities
    the update drifts with): pair forces along it are
    central about the positions x + v dt/2 at which the time-centred update applies its
    kick, so they conserve the total angular momentum to round-off. A pair that would
    meet or pass within half a step (not met in a stable run) keeps its axis at the step's
    start."""
    ax = d0 + hdt * (vel_drift[i, 0] - vel_drift[j, 0])
    ay = d1 + hdt * (vel_drift[i, 1] - vel_drift[j, 1])
    az = d2 + hdt * (vel_drift[i, 2] - vel_drift[j, 2])
    ra = math.sqrt(ax * ax + ay * ay + az * az)
    if ax * d0 + ay * d1 + az * d2 > 0.5 * ra * rr:
        return ax / ra, ay / ra, az / ra
    return d0 / rr, d1 / rr, d2 / rr


@numba.njit(cache=True, inline="always")
def scatter_pair_terms(c0, c1, pi, pj, owner, mass, g, w, acc, work):
    """Add the terms of pairs ``c0:c1`` (rows ``0:c1 - c0`` of the chunk buffers ``g``
    (3 columns) and ``w``) to both particles, in pair order: acc_i -= m_j g, work_i += m_j
    w, acc_j += m_i g, work_j -= m_i w (I02 eqs. 67-68), each into the row ``owner`` names
    (a periodic image's real particle; none, -1, for a wall ghost). An empty ``g`` or ``w``
    leaves ``acc`` or ``work`` alone."""
    with_g = g.shape[0] > 0
    with_w = w.shape[0] > 0
    for k in range(c0, c1):
        q = k - c0
        for side in range(2):
            a, o = (pi[k], pj[k]) if side == 0 else (pj[k], pi[k])
            t = owner[a]
            if t < 0:
                continue
            f = (1.0 if side == 0 else -1.0) * mass[o]
            if with_g:
                acc[t, 0] -= f * g[q, 0]
                acc[t, 1] -= f * g[q, 1]
                acc[t, 2] -= f * g[q, 2]
            if with_w:
                work[t] += f * w[q]


@hot_loop
def pair_fluxes(pi, pj, pos, wrap, half, owner, rho, p, c, vel, h, grad_rho, grad_p, grad_v, dt,
                gamma, order, interp, solver, limiter, predictor, c_shock, dim, norm, q_max,
                kind, vel_drift, n_rows, mass, acc, work, schedule, shift, table,
                inv_omega=None, kernel_split=False):
    """acc_i = -sum_j m_j P*_ij G_ij and work_i = sum_j m_j P*_ij v*_ij . G_ij (I02 eqs.
    67-68) of the first ``n_rows`` particles, streamed over the pairs ``pi, pj`` (``pos,
    wrap, half, owner``: the positions, images and term owners of their
    :class:`gsph.neighbours.PairList`).
    For every pair: V2_ij, the Riemann states, (P*, v*), then P* G_ij and P* v* e.G_ij
    added to both particles (:func:`scatter_pair_terms`).

    G_ij has the magnitude of I02 eq. 67 at the positions of the step's start and the
    direction of the pair axis at the half step (:func:`half_step_axis`; ``vel_drift``:
    the velocities the update drifts with, before this step's hydro kick). The
    time-centred update changes the total angular momentum by sum_i m_i (x_i + v_i dt/2) x
    dv_i, so forces central about those positions conserve it to round-off (in 1D the
    direction is that of x_i - x_j).
    A pair beyond both force kernels' reach (possible with c_smooth > sqrt2) is skipped.

    ``kind``: the kernel's code (:attr:`gsph.kernels.Gaussian.code`; False and True select
    the sharp and smooth Gaussian); ``norm``, ``q_max``: its normalisation and support in
    units of h; ``table``: a compact kernel's
    :meth:`~gsph.kernels.WendlandC4.pair_moment_table` in ``dim`` dimensions (empty for
    the Gaussian); ``inv_omega``: 1/Omega of every row (ghosts and images included) for
    the grad-h form of G_ij (module docstring), left out (or None) for I02's;
    ``kernel_split``: the pair's heating shared by the kernel terms (energy split
    "kernel" of the module docstring), left out for I02's contact-velocity split.

    Individual time steps (:mod:`gsph.timeline`): ``schedule`` (5, rows) holds, per row
    (ghosts and images included), whether it starts a step now, the end tick of the step
    it was in and of the step it takes, and in ``schedule[3, 0]``, ``schedule[4, 0]`` the
    current tick and the length of a tick (all as float64, ticks exact integers). Then
    only pairs with a member that starts are computed, over the time from the end of
    their last interval, min(old ends), to the end of the new one, N = min(new ends)
    (the half-step states over N - now), and ``acc``, ``work`` get impulses: the terms
    times that time; ``shift`` (rows, 3) gets each impulse times (N - now) / 2, the
    position offset that centres the kick on the pair's interval. An empty ``schedule``
    (0 columns): one step ``dt`` for all pairs, rates out, ``shift`` untouched.

    Second order, ``predictor`` 0 (I02 §3.2): each side is its linear profile averaged over
    the domain of dependence c Δt next to the interface s*, evaluated at s* ± c Δt/2 and
    kept inside the pair segment. ``predictor`` 1 (MUSCL-Hancock, van Leer 1984; Toro 2009
    §14.4, in Lagrangian form): each side is its linear profile at s*, advanced by Δt/2
    with its own gradients, drho = -rho div v, dP = -gamma P div v, du = -e.grad P / rho.
    Velocity slopes of opposite sign are zeroed, all slopes are zeroed where
    C_shock e.(v_j - v_i) > min(c_i, c_j); a pair whose reconstructed density or pressure
    is not positive falls back to first order.
    """
    q2 = q_max * q_max
    hdt = 0.5 * dt
    individual = schedule.shape[1] > 0
    for a in prange(n_rows):
        for x in range(3):
            acc[a, x] = 0.0
            if individual:
                shift[a, x] = 0.0
        work[a] = 0.0
    e_cut = math.exp(-q2) if kind == GAUSSIAN_SMOOTH else 0.0  # the smooth cut's bracket
    compact = kind >= WENDLAND_C4
    kfac = np.empty(h.shape[0])  # norm (2 h^2)^(-d/2): W(sqrt2 h) = kfac exp(-r^2 / 2h^2)
    for a in prange(h.shape[0]):
        if compact:  # norm H^-d
            kfac[a] = norm * (q_max * h[a]) ** (-dim)
        else:
            kfac[a] = norm * (2.0 * (h[a] * h[a])) ** (-0.5 * dim)
    if inv_omega is not None:  # grad-h: each side's kernel term over its Omega
        for a in prange(h.shape[0]):
            kfac[a] *= inv_omega[a]
    npair = pi.shape[0]
    g_out = np.empty((min(PAIR_CHUNK, npair), 3))
    w_out = np.empty(min(PAIR_CHUNK, npair))
    s_out = np.empty((min(PAIR_CHUNK, npair) if individual else 0, 3))
    no_w = np.empty(0)
    for c0 in range(0, npair, PAIR_CHUNK):
        c1 = min(c0 + PAIR_CHUNK, npair)
        for k in prange(c0, c1):
            q = k - c0
            i = pi[k]
            j = pj[k]
            if not individual:
                g_out[q, 0], g_out[q, 1], g_out[q, 2], w_out[q], a_i = _pair_flux(
                    i, j, pos, wrap, half, rho, p, c, vel, h, kfac, grad_rho, grad_p,
                    grad_v, dt, hdt, gamma, order, interp, solver, limiter, predictor,
                    c_shock, q2, e_cut, vel_drift, kind, dim, q_max, table)
                if kernel_split:
                    w_out[q] = _split_work(vel, i, j, a_i, g_out[q])
                continue
            if schedule[0, i] == 0.0 and schedule[0, j] == 0.0:
                g_out[q, 0] = g_out[q, 1] = g_out[q, 2] = w_out[q] = 0.0
                s_out[q, 0] = s_out[q, 1] = s_out[q, 2] = 0.0
                continue
            now = schedule[3, 0]
            tick = schedule[4, 0]
            end = min(schedule[2, i], schedule[2, j])
            span = (end - now) * tick
            weight = (end - min(schedule[1, i], schedule[1, j])) * tick
            gx, gy, gz, wq, a_i = _pair_flux(
                i, j, pos, wrap, half, rho, p, c, vel, h, kfac, grad_rho, grad_p, grad_v,
                span, 0.5 * span, gamma, order, interp, solver, limiter, predictor, c_shock,
                q2, e_cut, vel_drift, kind, dim, q_max, table)
            g_out[q, 0] = weight * gx
            g_out[q, 1] = weight * gy
            g_out[q, 2] = weight * gz
            w_out[q] = _split_work(vel, i, j, a_i, g_out[q]) if kernel_split else weight * wq
            s_out[q, 0] = 0.5 * span * g_out[q, 0]
            s_out[q, 1] = 0.5 * span * g_out[q, 1]
            s_out[q, 2] = 0.5 * span * g_out[q, 2]
        scatter_pair_terms(c0, c1, pi, pj, owner, mass, g_out, w_out, acc, work)
        if individual:
            scatter_pair_terms(c0, c1, pi, pj, owner, mass, s_out, no_w, shift, work)


@numba.njit(cache=True, inline="always")
def _pair_flux(i, j, pos, wrap, half, rho, p, c, vel, h, kfac, grad_rho, grad_p, grad_v, dt,
               hdt, gamma, order, interp, solver, limiter, predictor, c_shock, q2, e_cut,
               vel_drift, kind, dim, q_max, table):
    """P* G_ij (3 components), P* v* e.G_ij and the share a_i of particle i's kernel term
    in G_ij (for the energy split "kernel" of the module docstring) of pair (i, j): the body of
    :func:`pair_fluxes` (``kfac``: the kernel factor norm (2 h^2)^(-d/2) of each
    particle, norm H^-d for a compact kernel; ``e_cut``: exp(-q_max^2) for the smooth
    cut-off's gradient, else 0)."""
    # --- pair vector G_ij = -gi (x_i - x_j): the Gaussian of width sqrt2 h (grad_i W =
    # -dx/h^2 W), or a compact kernel itself, gi = -(1/r) dW(r, h_i)/dr
    d0, d1, d2, rr = pair_vector(pos, wrap, half, i, j)
    r2 = rr * rr
    hi2 = h[i] * h[i]
    hj2 = h[j] * h[j]
    compact = kind >= WENDLAND_C4
    hh_i = q_max * h[i]  # a compact kernel's support radii
    hh_j = q_max * h[j]
    gi = 0.0
    gj = 0.0
    if compact:
        gi = kfac[i] * wendland_shape(rr / hh_i, kind, dim)[1] / (hh_i * hh_i)
        gj = kfac[j] * wendland_shape(rr / hh_j, kind, dim)[1] / (hh_j * hh_j)
    else:
        if r2 < q2 * 2.0 * hi2:
            gi = kfac[i] * (math.exp(-0.5 * r2 / hi2) - e_cut) / hi2
        if r2 < q2 * 2.0 * hj2:
            gj = kfac[j] * (math.exp(-0.5 * r2 / hj2) - e_cut) / hj2
    if gi == 0.0 and gj == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.5
    ex = d0 / rr
    ey = d1 / rr
    ez = d2 / rr
    vi = 1.0 / rho[i]
    vj = 1.0 / rho[j]
    hm2 = 0.5 * (hi2 + hj2)
    # --- interpolation of V = 1/rho along s (origin at the pair midpoint, i at +r/2)
    if interp == 0:
        v2i = 0.5 * (vi * vi + vj * vj)
        v2j = v2i
        sstar = 0.0
    else:
        if compact:  # the moments at q = r/H of each h (and of h_m, for s*)
            hhm2 = q_max * q_max * hm2
            mi = _table_moments(table, rr / hh_i, hh_i * hh_i)
            mj = _table_moments(table, rr / hh_j, hh_j * hh_j)
            mm = _table_moments(table, rr / math.sqrt(hhm2), hhm2)
        else:
            mi = _gaussian_moments(hi2)
            mj = _gaussian_moments(hj2)
            mm = _gaussian_moments(hm2)
        ca = 0.0
        cb = 0.0
        cc = (vi - vj) / rr
        cd = 0.5 * (vi + vj)
        if interp == 2:
            dvi = -(ex * grad_rho[i, 0] + ey * grad_rho[i, 1] + ez * grad_rho[i, 2]) * vi * vi
            dvj = -(ex * grad_rho[j, 0] + ey * grad_rho[j, 1] + ez * grad_rho[j, 2]) * vj * vj
            if not (dvi * dvj < 0.0 and _above_noise(
                    dvi, dvj, (vi + vj) / rr + _norm1(grad_rho, i) * vi * vi
                    + _norm1(grad_rho, j) * vj * vj)):
                ca = -2.0 * (vi - vj) / (rr * rr * rr) + (dvi + dvj) / (rr * rr)
                cb = (dvi - dvj) / (2.0 * rr)
                cc = 1.5 * (vi - vj) / rr - 0.25 * (dvi + dvj)
                cd = 0.5 * (vi + vj) - 0.125 * (dvi - dvj) * rr
        v2i, _ = _v2_mean(ca, cb, cc, cd, mi)
        v2j, _ = _v2_mean(ca, cb, cc, cd, mj)
        if ca != 0.0:
            # The pair weight samples the cubic well beyond the pair segment (the
            # Gaussian's width h/2 exceeds r/2 for close pairs), where an S-shaped cubic (end
            # slopes far below the secant) grows as s^3. A weighted mean of V^2 must
            # lie between the end values squared: where it does not, use linear.
            lo2 = min(vi, vj) ** 2
            hi2v = max(vi, vj) ** 2
            if not (lo2 <= v2i <= hi2v and lo2 <= v2j <= hi2v):
                ca = 0.0
                cb = 0.0
                cc = (vi - vj) / rr
                cd = 0.5 * (vi + vj)
                v2i, _ = _v2_mean(ca, cb, cc, cd, mi)
                v2j, _ = _v2_mean(ca, cb, cc, cd, mj)
        v2m, sv2m = _v2_mean(ca, cb, cc, cd, mm)
        sstar = sv2m / v2m
        half = 0.5 * rr
        if sstar > half:
            sstar = half
        elif sstar < -half:
            sstar = -half
    # --- Riemann states: R from i, L from j
    uR = vel[i, 0] * ex + vel[i, 1] * ey + vel[i, 2] * ez
    uL = vel[j, 0] * ex + vel[j, 1] * ey + vel[j, 2] * ez
    rhoR = rho[i]
    pR = p[i]
    rhoL = rho[j]
    pL = p[j]
    if order == 2 and c_shock * (uL - uR) <= min(c[i], c[j]):
        dri = ex * grad_rho[i, 0] + ey * grad_rho[i, 1] + ez * grad_rho[i, 2]
        drj = ex * grad_rho[j, 0] + ey * grad_rho[j, 1] + ez * grad_rho[j, 2]
        dpi = ex * grad_p[i, 0] + ey * grad_p[i, 1] + ez * grad_p[i, 2]
        dpj = ex * grad_p[j, 0] + ey * grad_p[j, 1] + ez * grad_p[j, 2]
        dui = 0.0
        duj = 0.0
        e0 = (ex, ey, ez)
        for a in range(3):
            for b in range(3):
                dui += e0[a] * e0[b] * grad_v[i, a, b]
                duj += e0[a] * e0[b] * grad_v[j, a, b]
        if limiter <= 1 and dui * duj < 0.0 and _above_noise(
                dui, duj, _velocity_scale(vel, grad_v, i, j, rr)):
            dui = 0.0
            duj = 0.0
        if limiter == 1:
            if dri * drj < 0.0 and _above_noise(dri, drj, (rhoR + rhoL) / rr
                                                + _norm1(grad_rho, i) + _norm1(grad_rho, j)):
                dri = 0.0
                drj = 0.0
            if dpi * dpj < 0.0 and _above_noise(dpi, dpj, (pR + pL) / rr
                                                + _norm1(grad_p, i) + _norm1(grad_p, j)):
                dpi = 0.0
                dpj = 0.0
        elif limiter == 2:
            dri = _mc_slope(dri, rhoR - rhoL, rr)
            drj = _mc_slope(drj, rhoR - rhoL, rr)
            dpi = _mc_slope(dpi, pR - pL, rr)
            dpj = _mc_slope(dpj, pR - pL, rr)
            dui = _mc_slope(dui, uR - uL, rr)
            duj = _mc_slope(duj, uR - uL, rr)
        half = 0.5 * rr
        if predictor == 0:
            offR = min(sstar + 0.5 * c[i] * dt, half) - half
            offL = max(sstar - 0.5 * c[j] * dt, -half) + half
        else:
            offR = sstar - half
            offL = sstar + half
        drR = dri * offR
        dpR = dpi * offR
        duR = dui * offR
        drL = drj * offL
        dpL = dpj * offL
        duL = duj * offL
        if limiter == 1:
            # no new extremum and no crossing at the interface: each side moves at
            # most half-way to the other particle's value. Bounding by the whole jump
            # would let the two states swap, which turns a separating pair (a cold
            # flow leaving a wall) into a colliding one of the same speed.
            drR = _bounded(drR, 0.5 * (rhoL - rhoR))
            dpR = _bounded(dpR, 0.5 * (pL - pR))
            duR = _bounded(duR, 0.5 * (uL - uR))
            drL = _bounded(drL, 0.5 * (rhoR - rhoL))
            dpL = _bounded(dpL, 0.5 * (pR - pL))
            duL = _bounded(duL, 0.5 * (uR - uL))
        if predictor == 1:
            # the half-step change, after the limiter (which bounds the spatial part)
            divi = grad_v[i, 0, 0] + grad_v[i, 1, 1] + grad_v[i, 2, 2]
            divj = grad_v[j, 0, 0] + grad_v[j, 1, 1] + grad_v[j, 2, 2]
            drR -= hdt * rhoR * divi
            dpR -= hdt * gamma * pR * divi
            duR -= hdt * dpi / rhoR
            drL -= hdt * rhoL * divj
            dpL -= hdt * gamma * pL * divj
            duL -= hdt * dpj / rhoL
        rR = rhoR + drR
        qR = pR + dpR
        rL = rhoL + drL
        qL = pL + dpL
        if rR > 0.0 and qR > 0.0 and rL > 0.0 and qL > 0.0:
            rhoR = rR
            pR = qR
            rhoL = rL
            pL = qL
            uR = uR + duR
            uL = uL + duL
    pstar, vstar = solve(solver, rhoL, pL, uL, rhoR, pR, uR, gamma)
    f = -pstar * (v2i * gi + v2j * gj) * rr
    ux, uy, uz = half_step_axis(d0, d1, d2, rr, vel_drift, i, j, hdt)
    # work with the contact velocity v* e + (mean velocity across e) along the force
    # axis: Galilean invariant where that axis is tilted from e (in 1D it is v* f)
    e_u = ex * ux + ey * uy + ez * uz
    m_u = 0.5 * ((vel[i, 0] + vel[j, 0]) * ux + (vel[i, 1] + vel[j, 1]) * uy
                 + (vel[i, 2] + vel[j, 2]) * uz)
    m_e = 0.5 * ((vel[i, 0] + vel[j, 0]) * ex + (vel[i, 1] + vel[j, 1]) * ey
                 + (vel[i, 2] + vel[j, 2]) * ez)
    return (f * ux, f * uy, f * uz, (vstar * e_u + m_u - m_e * e_u) * f,
            v2i * gi / (v2i * gi + v2j * gj))


@numba.njit(cache=True, inline="always")
def _split_work(vel, i, j, a_i, g):
    """The work term V . g of the energy split "kernel" (module docstring): V = (1 - a_i)
    v_i + a_i v_j, so that particle i gets the share a_i of the pair's heating."""
    return ((1.0 - a_i) * (vel[i, 0] * g[0] + vel[i, 1] * g[1] + vel[i, 2] * g[2])
            + a_i * (vel[j, 0] * g[0] + vel[j, 1] * g[1] + vel[j, 2] * g[2]))


@hot_loop
def time_centred_update(pos, vel, u, acc, work, dt):
    """dv = a dt, v* = v + dv/2, du = -dt W - v*.dv, x += v* dt (I02 §3.5, eq. CoE)."""
    for i in prange(pos.shape[0]):
        vdv = 0.0
        for a in range(3):
            dv = dt * acc[i, a]
            vs = vel[i, a] + 0.5 * dv
            vdv += vs * dv
            pos[i, a] += vs * dt
            vel[i, a] += dv
        u[i] += -dt * work[i] - vdv


class Godunov(Scheme):
    """Godunov SPH of Inutsuka (2002).

    Parameters
    ----------
    order : {1, 2}
        1: first-order Riemann states (the particle values); 2 (default): MUSCL-type
        states with half-step characteristic tracing (I02 §3.2), a slope limiter (see
        ``limiter``) and a first-order fallback that keeps every state positive.
    interpolation : {"none", "linear", "cubic"}
        Interpolation of V = 1/rho along the pair axis for V2_ij (I02 eqs. 51-64);
        default "cubic".
    riemann : {"exact", "hllc", "two_shock"}
        Riemann solver (see :mod:`gsph.hydro.riemann`).
    limiter : {"monotone", "i02", "van_leer"}
        Second-order slope limiter. "i02": the constraint of I02 §3.2 (velocity slopes of
        opposite sign are zeroed); "monotone" (default): the same product test applied to
        the density and pressure slopes too, and each reconstructed state kept between
        its own particle's value and the pair mean (the states never cross);
        "van_leer": the monotonised-central limiter in the form of Iwasaki & Inutsuka
        (2011). All three keep the I02 shock switch.
    predictor : {"characteristic", "hancock"}
        Second-order states at the half step. "characteristic" (default, I02 §3.2): each
        linear profile averaged over the sound-crossing distance c Δt next to the
        interface. "hancock": the profile at the interface advanced by Δt/2 with the
        particle's own gradients (MUSCL-Hancock in Lagrangian form). The first leaves a
        jump of about c Δt |grad v| between the two states of a steadily sheared pair,
        which the Riemann solver dissipates; the second leaves none (in the
        Kelvin-Helmholtz test the mode then grows faster, see :ref:`validation`).
    cfl : float
        Courant factor (default 0.5) of dt = cfl min_i (m_i/rho_i)^(1/d) / v_sig,i: the
        I02 §4 step with the sound speed replaced by a pairwise signal speed
        (:func:`gsph.hydro.density.gradients_and_signal_speed`).
    c_shock : float
        Shock-detector constant of the monotonicity constraint (default 3, as in I02).
    eta : float
        h_i = eta (m_i / rho*_i)^(1/d) (I02 §4); default 1.
    c_smooth : float or None
        rho*_i is summed with kernel width c_smooth h_i (I02: 1-2), at most 2; None
        (default): the kernel's ``c_smooth``, sqrt2 for the Gaussian, 1 for a compact
        kernel (rho* is then rho). The neighbour reach is q_max max(w, c_smooth) h, w the
        force kernel's width (sqrt2 for the Gaussian, 1 for a compact kernel), and the
        cost grows with it.
    kernel : gsph.kernels.Gaussian, gsph.kernels.WendlandC4 or gsph.kernels.WendlandC6
        The kernel (default None: the dimension's, ``WendlandC4()`` in 3D and
        ``Gaussian()`` in 1D and 2D, :meth:`~gsph.hydro.scheme.Scheme.for_dimension`).
        With the Gaussian the pair force is the product kernel of I02 (width sqrt2 h); with
        a compact kernel it is the kernel itself, G_ij = V2_ij(h_i) grad_i W(r, h_i) +
        V2_ij(h_j) grad_i W(r, h_j) (module docstring).
    smoothing : {"consistent", "lagged"}
        "consistent" (default): h_i rho*_i(h_i)^(1/d) = eta m_i^(1/d) solved at every
        step (Newton, to ``Simulation.H_TOL``); "lagged": h of step n + 1 from the rho*
        of step n (the rule of configs written before the option).
    grad_h : bool
        True: each side's kernel term of the pair force divided by its particle's Omega
        (the grad-h terms of Springel & Hernquist 2002; module docstring; Omega from the
        density sums of the step's smoothing lengths); global time steps only. Default
        False (I02's force).
    energy_split : {"riemann", "kernel"}
        How a pair's heating is shared between its two particles (module docstring):
        "riemann" (default, I02), by the contact velocity of its Riemann problem;
        "kernel", by the two kernel terms of the pair force, each particle heated by its
        own kernel's share (the energy equation of SPH with variable h). Both conserve
        energy to round-off.

    Examples
    --------
    >>> Godunov(order=2, interpolation="cubic", riemann="exact")
    Godunov(order=2, interpolation='cubic', riemann='exact', limiter='monotone', cfl=0.5)
    >>> g = Godunov(grad_h=True, energy_split="kernel")
    >>> g.grad_h, g.energy_split
    (True, 'kernel')
    """

    name = "godunov"

    def __init__(self, order=2, interpolation="cubic", riemann="exact", limiter="monotone", cfl=0.5,
                 c_shock=3.0, eta=1.0, c_smooth=None, kernel=None,
                 predictor="characteristic", smoothing="consistent", grad_h=False,
                 energy_split="riemann"):
        if isinstance(order, bool) or not isinstance(order, numbers.Integral) \
                or order not in (1, 2):
            raise ValueError(f"order must be 1 or 2 (an int), got {order!r}")
        self.interpolation = check_choice("interpolation", interpolation, INTERPOLATIONS)
        self.solver = solver_code(riemann)
        self.limiter = check_choice("limiter", limiter, LIMITERS)
        self.predictor = check_choice("predictor", predictor, PREDICTORS)
        self.c_shock = check_number("c_shock", c_shock, 0.0, math.inf)
        if not isinstance(grad_h, (bool, np.bool_)):
            raise ValueError(f"grad_h must be True or False, got {grad_h!r}")
        self.grad_h = bool(grad_h)
        self.energy_split = check_choice("energy_split", energy_split, ENERGY_SPLITS)
        self._set_common(cfl, eta, c_smooth, kernel, smoothing)
        self.order = int(order)
        self.riemann = str(riemann)

    @property
    def needs_gradients(self):
        """Gradients are computed only for second order or cubic interpolation."""
        return self.order == 2 or self.interpolation == "cubic"

    def config(self):
        """Options as a plain dict (for snapshots and checkpoints); ``grad_h`` and
        ``energy_split`` only where they differ from I02's, so that the configs of I02's
        scheme stay as they were."""
        out = dict(scheme=self.name, order=self.order, interpolation=self.interpolation,
                   riemann=self.riemann, limiter=self.limiter, predictor=self.predictor,
                   cfl=self.cfl, c_shock=self.c_shock, eta=self.eta,
                   **self._kernel_config())
        if self.grad_h:
            out["grad_h"] = True
        if self.energy_split != "riemann":
            out["energy_split"] = self.energy_split
        return out

    @classmethod
    def from_config(cls, cfg):
        """Inverse of :meth:`config` (a config without ``grad_h`` or ``energy_split``
        has I02's)."""
        return super().from_config({"grad_h": False, "energy_split": "riemann", **cfg})

    def accelerations(self, pairs, state, dt, n_rows, vel_drift=None):
        """Streamed pair pass: (acc, work) for the first ``n_rows`` particles.

        ``vel_drift``: the velocities (every row of ``state``) the update will drift with
        before this kick (default ``state.vel``; a gravity run passes its half-kicked ones).
        """
        vel_drift = state.vel if vel_drift is None else vel_drift
        if vel_drift.shape != state.vel.shape:
            raise ValueError(f"vel_drift must have the shape {state.vel.shape} of the state's "
                             f"velocities (ghosts included), got {vel_drift.shape}")
        acc = np.empty((n_rows, 3))
        work = np.empty(n_rows)
        variant = self._variant(self._inv_omega(state) if self.grad_h else None)
        pair_fluxes(pairs.n_pairs, pairs.i, pairs.j, pairs.pos, pairs.wrap, pairs.half,
                    pairs.owner, state.rho, state.p, state.c, state.vel, state.h, state.grad_rho,
                    state.grad_p, state.grad_v, dt, state.gamma, self.order,
                    INTERPOLATIONS[self.interpolation], self.solver, LIMITERS[self.limiter],
                    PREDICTORS[self.predictor], self.c_shock, state.dim, state.norm,
                    self.kernel.q_max, self.kernel.code, vel_drift, n_rows, state.mass, acc,
                    work, np.empty((5, 0)), acc, self._moment_table(state.dim), *variant)
        return acc, work

    def _variant(self, inv_omega):
        """The trailing arguments of :func:`pair_fluxes` for the grad-h force and the
        energy split (none for I02's scheme, which compiles as before)."""
        if self.energy_split == "kernel":
            return inv_omega, True
        return () if inv_omega is None else (inv_omega,)

    @staticmethod
    def _inv_omega(state):
        """1/Omega of every row of ``state`` (``state.omega``: Omega of rho* of the real
        particles, from the density sums that prepared it; bounded below by OMEGA_MIN;
        ghosts and images take their particle's), for the grad-h force."""
        inv = 1.0 / np.maximum(state.omega, OMEGA_MIN)
        return np.concatenate([inv, inv[state.parent]])

    def _moment_table(self, dim):
        """The pair-weight moments a compact kernel's V2_ij interpolates (an empty table
        for the Gaussian's closed form)."""
        if isinstance(self.kernel, Gaussian):
            return _NO_TABLE
        return self.kernel.pair_moment_table(dim)

    def impulses(self, pairs, state, schedule, n_rows, vel_drift):
        """Streamed pair pass of individual time steps (:mod:`gsph.timeline`): velocity
        impulses ``dv``, minus the specific energy changes ``work`` and position offsets
        ``shift`` of the first ``n_rows`` particles from the pairs with a member that
        starts a step (``schedule``: see :func:`pair_fluxes`)."""
        if self.grad_h:
            raise NotImplementedError(
                "grad_h=True needs every particle's Omega at each pair pass, which the sync "
                "points of individual time steps do not sum; use timesteps=\"global\"")
        dv = np.empty((n_rows, 3))
        work = np.empty(n_rows)
        shift = np.empty((n_rows, 3))
        pair_fluxes(pairs.n_pairs, pairs.i, pairs.j, pairs.pos, pairs.wrap, pairs.half,
                    pairs.owner, state.rho, state.p, state.c, state.vel, state.h, state.grad_rho,
                    state.grad_p, state.grad_v, 0.0, state.gamma, self.order,
                    INTERPOLATIONS[self.interpolation], self.solver, LIMITERS[self.limiter],
                    PREDICTORS[self.predictor], self.c_shock, state.dim, state.norm,
                    self.kernel.q_max, self.kernel.code, vel_drift, n_rows, state.mass, dv,
                    work, schedule, shift, self._moment_table(state.dim),
                    *self._variant(None))
        return dv, work, shift

    def __repr__(self):
        extra = "" if self.predictor == "characteristic" else f", predictor={self.predictor!r}"
        extra += "" if self.smoothing == "consistent" else f", smoothing={self.smoothing!r}"
        extra += ", grad_h=True" if self.grad_h else ""
        extra += "" if self.energy_split == "riemann" else \
            f", energy_split={self.energy_split!r}"
        return (f"Godunov(order={self.order}, interpolation={self.interpolation!r}, "
                f"riemann={self.riemann!r}, limiter={self.limiter!r}, cfl={self.cfl}{extra})")
