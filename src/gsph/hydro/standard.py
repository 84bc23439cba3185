"""Standard SPH with artificial viscosity: the baseline Godunov SPH is measured against.

Equation of motion of Monaghan (1992, ARA&A 30, 543, eq. 3.3) with the kernel average
grad W_ij = [grad W(h_i) + grad W(h_j)] / 2 and the signal-velocity viscosity of Monaghan
(1997, J. Comput. Phys. 136, 298, eq. 4.7):

    dv_i/dt = -sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2 + Pi_ij) grad_i W_ij,
    Pi_ij = -(alpha_ij / 2) v_sig w_ij / rho_ij  (w_ij = v_ij . e_ij < 0, else 0),
    v_sig = c_i + c_j - beta w_ij,  rho_ij = (rho_i + rho_j)/2,

optionally with the Balsara (1995, J. Comput. Phys. 121, 357) switch
alpha_ij = alpha (f_i + f_j)/2, f = |div v| / (|div v| + |curl v| + 1e-4 c/h).

The energy equation is the standard one, du_i/dt = sum_j m_j (P_i/rho_i^2 + Pi_ij/2)
v_ij . grad_i W_ij (Monaghan 1992, eq. 3.5 with the viscous heating), evaluated with the
time-centred velocities v* = v + a dt/2 of the update
(:func:`gsph.hydro.godunov.time_centred_update`): each pair then exchanges the work
(A_i v*_j + A_j v*_i) . grad_i W_ij with A = P/rho^2 + Pi/2, and total energy is conserved
to round-off, as in the Godunov scheme. Density, smoothing lengths, neighbours, time step
and integrator are the ones Godunov SPH uses, so the comparison isolates the force law.
"""
import math

import numba
import numpy as np
from numba import prange

from .._jit import PAIR_CHUNK, hot_loop
from ..kernels import GAUSSIAN_SMOOTH, WENDLAND_C4, wendland_gf
from ..neighbours import pair_vector
from .godunov import half_step_axis, scatter_pair_terms
from .scheme import Scheme, check_choice, check_number

__all__ = ["StandardSPH", "sph_pair_terms"]

SWITCHES = (None, "balsara")


@numba.njit(cache=True, inline="always")
def _pair_coefficients(i, j, d0, d1, d2, rr, rho, c, vel, h, kfac, alpha, beta, q2, e_cut,
                       kind, dim, q_max):
    """(gw, Pi_ij) of pair (i, j): grad_i W_ij = -(x_i - x_j) gw (the kernel average of
    Monaghan 1992 eq. 3.3; ``kfac`` = norm h^-d of each particle, norm H^-d for a compact
    kernel ``kind`` with support H = q_max h; ``e_cut`` = exp(-q_max^2) for the smooth
    cut-off's gradient, else 0) and the viscosity of Monaghan (1997) eq. 4.7."""
    r2 = rr * rr
    gw = 0.0
    if kind >= WENDLAND_C4:  # grad_i W(h) = -dx F(h): the pair average is -dx * gw
        gw = 0.5 * (wendland_gf(r2, q_max * h[i], kfac[i], 1.0, kind, dim)
                    + wendland_gf(r2, q_max * h[j], kfac[j], 1.0, kind, dim))
    else:  # grad_i W(h) = -2 dx / h^2 W: the pair average is -dx * gw
        hi2 = h[i] * h[i]
        if r2 < q2 * hi2:
            gw += kfac[i] * (math.exp(-r2 / hi2) - e_cut) / hi2
        hj2 = h[j] * h[j]
        if r2 < q2 * hj2:
            gw += kfac[j] * (math.exp(-r2 / hj2) - e_cut) / hj2
    w_ij = ((vel[i, 0] - vel[j, 0]) * d0 + (vel[i, 1] - vel[j, 1]) * d1
            + (vel[i, 2] - vel[j, 2]) * d2) / rr
    visc = 0.0
    if w_ij < 0.0:
        v_sig = c[i] + c[j] - beta * w_ij
        visc = -0.5 * (alpha[i] + alpha[j]) * v_sig * w_ij / (rho[i] + rho[j])
    return gw, visc


@hot_loop
def sph_pair_terms(pi, pj, pos, wrap, half, owner, rho, p, c, vel, h, alpha, beta, dim, norm,
                   q_max, kind, vel_drift, hdt, vstar, n_rows, mass, acc, work):
    """One streamed pass over the pairs ``pi, pj`` of a :class:`gsph.neighbours.PairList`
    (``pos, wrap, half, owner``: its positions, images and term owners) for the first
    ``n_rows`` particles: with ``vstar`` empty, the force pass acc_i = -sum_j m_j (P_i/rho_i^2
    + P_j/rho_j^2 + Pi_ij) grad_i W_ij (Monaghan 1992 eq. 3.3 with Pi of Monaghan 1997 eq.
    4.7) into ``acc``; with the time-centred velocities ``vstar`` (N, 3), the work pass
    work_i = sum_j m_j (A_i v*_j + A_j v*_i) . grad_i W_ij, A = P/rho^2 + Pi_ij/2, into
    ``work`` (with the update's du = -dt W - v*.dv, the standard energy equation,
    Monaghan 1992 eq. 3.5, conserving total energy to round-off).

    ``rho, p, c, vel, h``: per-particle density, pressure, sound speed, velocity (N, 3)
    and smoothing length, real particles then ghosts, code units; ``alpha`` per particle
    (Balsara-limited, or the constant), ``beta`` of v_sig; ``dim``, ``norm``, ``q_max``,
    ``kind``: the dimension, and the kernel's normalisation, support in units of h and
    code (:attr:`gsph.kernels.Gaussian.code`; False/True: the sharp/smooth Gaussian). Both act
    along the pair axis at the half step (:func:`gsph.hydro.godunov.half_step_axis`,
    ``hdt`` = dt/2), which conserves the angular momentum."""
    q2 = q_max * q_max
    e_cut = math.exp(-q2) if kind == GAUSSIAN_SMOOTH else 0.0
    compact = kind >= WENDLAND_C4
    work_pass = vstar.shape[0] > 0
    kfac = np.empty(h.shape[0])
    for a in prange(h.shape[0]):
        kfac[a] = norm * (q_max * h[a] if compact else h[a]) ** (-dim)
    for a in prange(n_rows):
        if work_pass:
            work[a] = 0.0
        else:
            for x in range(3):
                acc[a, x] = 0.0
    npair = pi.shape[0]
    chunk = min(PAIR_CHUNK, npair)
    g = np.empty((0 if work_pass else chunk, 3))
    w = np.empty(chunk if work_pass else 0)
    for c0 in range(0, npair, PAIR_CHUNK):
        c1 = min(c0 + PAIR_CHUNK, npair)
        for k in prange(c0, c1):
            i = pi[k]
            j = pj[k]
            d0, d1, d2, rr = pair_vector(pos, wrap, half, i, j)
            gw, visc = _pair_coefficients(i, j, d0, d1, d2, rr, rho, c, vel, h, kfac, alpha,
                                          beta, q2, e_cut, kind, dim, q_max)
            ux, uy, uz = half_step_axis(d0, d1, d2, rr, vel_drift, i, j, hdt)
            q = k - c0
            if work_pass:
                half_visc = 0.5 * visc
                ai = p[i] / (rho[i] * rho[i]) + half_visc
                aj = p[j] / (rho[j] * rho[j]) + half_visc
                s = ((ai * vstar[j, 0] + aj * vstar[i, 0]) * ux
                     + (ai * vstar[j, 1] + aj * vstar[i, 1]) * uy
                     + (ai * vstar[j, 2] + aj * vstar[i, 2]) * uz)
                w[q] = -gw * rr * s
            else:
                f = -(p[i] / (rho[i] * rho[i]) + p[j] / (rho[j] * rho[j]) + visc) * gw
                g[q, 0] = f * rr * ux
                g[q, 1] = f * rr * uy
                g[q, 2] = f * rr * uz
        scatter_pair_terms(c0, c1, pi, pj, owner, mass, g, w, acc, work)


class StandardSPH(Scheme):
    """Standard SPH with the Monaghan (1997) signal-velocity artificial viscosity.

    Parameters
    ----------
    alpha, beta : float
        Viscosity coefficients of Pi_ij (defaults 1 and 2).
    switch : {None, "balsara"}
        Limit alpha in shear flows with the Balsara (1995) switch (needs velocity gradients).
    cfl : float
        Courant factor of dt = cfl min_i (m_i/rho_i)^(1/d) / v_sig,i (default 0.3).
    eta, c_smooth : float
        Smoothing length h_i = eta (m_i / rho*_i)^(1/d), rho* summed with width c_smooth h
        (as in :class:`gsph.hydro.Godunov`; c_smooth None: the kernel's default).
    kernel : gsph.kernels.Gaussian, gsph.kernels.WendlandC4 or gsph.kernels.WendlandC6
        The kernel (default ``Gaussian()``, W ~ exp(-r^2/h^2) truncated at q_max h).
    smoothing : {"consistent", "lagged"}
        "consistent" (default): h_i rho*_i(h_i)^(1/d) = eta m_i^(1/d) solved at every
        step (Newton, to ``Simulation.H_TOL``); "lagged": h of step n + 1 from the rho*
        of step n (the rule of configs written before the option).

    Examples
    --------
    >>> import gsph
    >>> sph = StandardSPH(alpha=1.0, switch="balsara")
    >>> sph
    StandardSPH(alpha=1.0, beta=2.0, switch='balsara', cfl=0.3)
    >>> sim = gsph.Simulation(gsph.problems.sod(n=40), hydro=sph)
    >>> sim.run(t_end=0.01, progress=False)
    """

    name = "sph"

    def __init__(self, alpha=1.0, beta=2.0, switch=None, cfl=0.3, eta=1.0,
                 c_smooth=None, kernel=None, smoothing="consistent"):
        self.alpha = check_number("alpha", alpha, 0.0, math.inf, lo_open=False)
        self.beta = check_number("beta", beta, 0.0, math.inf, lo_open=False)
        self.switch = check_choice("viscosity switch", switch, SWITCHES)
        self._set_common(cfl, eta, c_smooth, kernel, smoothing)

    @property
    def needs_gradients(self):
        """Velocity gradients are needed only by the Balsara switch."""
        return self.switch == "balsara"

    def config(self):
        """Options as a plain dict (for snapshots and checkpoints)."""
        return dict(scheme=self.name, alpha=self.alpha, beta=self.beta, switch=self.switch,
                    cfl=self.cfl, eta=self.eta, **self._kernel_config())

    def viscosity_coefficients(self, state):
        """alpha_i of every particle (real and ghost): constant, or Balsara-limited."""
        n = len(state.rho)
        if self.switch is None:
            return np.full(n, self.alpha)
        gv = state.grad_v  # gv[i, a, b] = d v_b / d x_a
        div = np.abs(np.einsum("iaa->i", gv))
        curl = np.sqrt((gv[:, 1, 2] - gv[:, 2, 1]) ** 2 + (gv[:, 2, 0] - gv[:, 0, 2]) ** 2
                       + (gv[:, 0, 1] - gv[:, 1, 0]) ** 2)
        return self.alpha * div / (div + curl + 1e-4 * state.c / state.h)

    def accelerations(self, pairs, state, dt, n_rows, vel_drift=None):
        """Two streamed pair passes: (acc, work) for the first ``n_rows`` particles; the work
        uses v* = v + acc dt/2 (mirrored onto the ghosts). ``vel_drift`` as in
        :meth:`gsph.hydro.Godunov.accelerations`."""
        vel_drift = state.vel if vel_drift is None else vel_drift
        alpha = self.viscosity_coefficients(state)
        geometry = (pairs.n_pairs, pairs.i, pairs.j, pairs.pos, pairs.wrap, pairs.half,
                    pairs.owner)
        common = (state.rho, state.p, state.c, state.vel, state.h, alpha, self.beta,
                  state.dim, state.norm, self.kernel.q_max, self.kernel.code)
        acc = np.empty((n_rows, 3))
        work = np.empty(n_rows)
        sph_pair_terms(*geometry, *common, vel_drift, 0.5 * dt, np.empty((0, 3)), n_rows,
                       state.mass, acc, work)  # the forces
        vstar = state.vel.copy()
        vstar[:n_rows] += 0.5 * dt * acc
        vstar[n_rows:] = vstar[state.parent] * state.flip
        sph_pair_terms(*geometry, *common, vel_drift, 0.5 * dt, vstar, n_rows, state.mass,
                       acc, work)  # the work, with v*
        return acc, work

    def __repr__(self):
        extra = "" if self.smoothing == "consistent" else f", smoothing={self.smoothing!r}"
        return (f"StandardSPH(alpha={self.alpha}, beta={self.beta}, switch={self.switch!r}, "
                f"cfl={self.cfl}{extra})")
