"""Smoothing kernels.

The Godunov SPH equations of Inutsuka (2002, JCP 179, 238, eq. 13) rest on the Gaussian

    W(r, h) = (h sqrt(pi))^-d exp(-r^2 / h^2),

because the product of two Gaussians is a Gaussian (the pair force is a kernel of width
sqrt(2) h).  In practice it is truncated at ``r = q_max h``; the truncated kernel is
renormalised so that it still integrates to one.  The relative weight the truncation
discards is the regularised upper incomplete gamma function Gamma(d/2, q_max^2) / Gamma(d/2)
(1D: erfc(q), 2D: exp(-q^2), 3D: erfc(q) + 2 q exp(-q^2)/sqrt(pi)); for the default
``q_max = 3`` this is 2.2e-5, 1.2e-4 and 4.4e-4 in 1, 2 and 3 dimensions, and the kernel
value at the cut is exp(-9) = 1.2e-4 of its central value.

The smoothed density rho* that sets h (Inutsuka 2002 §4) uses the same Gaussian with a
smooth cut-off, W_s = c_s h^-d [exp(-q^2) - exp(-Q^2) (1 + Q^2 - q^2)] for q < Q = q_max
(:func:`smooth_cut_wd`): W_s and dW_s/dq vanish at the cut, so rho*, and with it h, is a
continuous and differentiable function of the positions and the rule h = eta (m /
rho*(h))^(1/d) has a fixed point. With the plain truncation a lattice whose shell sits at
the cut has none (the shell enters and leaves the sum as h crosses it), and the iteration
ended in a limit cycle that left equivalent particles with different h.

A compact kernel (Wendland C4, Dehnen & Aly 2012, MNRAS 425, 1068, table 1) is provided
for schemes that do not rely on the Gaussian product identity.
"""
import math

import numba
import numpy as np

__all__ = ["Gaussian", "WendlandC4", "gaussian_tail", "smooth_cut_wd"]

#: Volume of the unit ball in 1, 2, 3 dimensions.
_BALL = {1: 2.0, 2: math.pi, 3: 4.0 * math.pi / 3.0}


def gaussian_tail(q, dim):
    """Weight of a unit Gaussian kernel beyond ``r = q h`` in ``dim`` dimensions."""
    if dim == 1:
        return math.erfc(q)
    if dim == 2:
        return math.exp(-q * q)
    if dim == 3:
        return math.erfc(q) + 2.0 * q * math.exp(-q * q) / math.sqrt(math.pi)
    raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")


@numba.njit(cache=True, inline="always")
def gaussian_wd(r2, h, hinvd, norm, q_max2):
    """Truncated Gaussian from the squared distance ``r2``: W = norm * h^-d exp(-r2/h^2).

    ``hinvd`` is h^-d, ``q_max2`` = q_max^2. Returns 0 beyond the truncation radius.
    The gradient is ``grad_i W = -2 (x_i - x_j) / h^2 * W`` (Inutsuka 2002, eq. 13).
    """
    q2 = r2 / (h * h)
    if q2 >= q_max2:
        return 0.0
    return norm * hinvd * math.exp(-q2)


@numba.njit(cache=True, inline="always")
def smooth_cut_wd(r2, h, hinvd, norm, q_max2):
    """Gaussian with a smooth cut-off from the squared distance ``r2``:
    W = norm h^-d [exp(-q^2) - exp(-Q^2) (1 + Q^2 - q^2)] for q^2 < Q^2 = ``q_max2``, else 0.

    W and dW/dq vanish at q = Q; ``norm`` is :meth:`Gaussian.smooth_norm`. The gradient is
    grad_i W = -2 (x_i - x_j) / h^2 norm h^-d [exp(-q^2) - exp(-Q^2)].
    """
    q2 = r2 / (h * h)
    if q2 >= q_max2:
        return 0.0
    return norm * hinvd * (math.exp(-q2) - math.exp(-q_max2) * (1.0 + q_max2 - q2))


class Gaussian:
    """Gaussian kernel ``W = (h sqrt(pi))^-d exp(-r^2/h^2)`` truncated at ``q_max h``.

    Parameters
    ----------
    q_max : float
        Truncation radius in units of h (default 3, at least 2). The kernel is
        renormalised so that its integral stays one; see the module docstring for the
        discarded weight.
    cut : {"sharp", "smooth"}
        "sharp" (default): W jumps to zero at q_max h. "smooth": the density, gradient and
        force kernels are the Gaussian with a smooth cut-off of :func:`smooth_cut_wd`
        (W and dW/dr vanish at q_max h), whose neighbour sums have no jump as particles
        cross the cut-off: on a plane wave in a 2D periodic box the sharp cut leaves an
        error floor of 1.3% in the acceleration (at N = 64^2 and 128^2), which the smooth
        cut removes (0.16% at 128^2, second order).

    Examples
    --------
    >>> k = Gaussian()
    >>> round(float(k.w(0.0, 1.0, dim=1)), 6)
    0.564202
    """

    name = "gaussian"

    def __init__(self, q_max=3.0, cut="sharp"):
        q_max = float(q_max)
        if not (math.isfinite(q_max) and q_max >= 2.0):
            raise ValueError(f"q_max must be a finite number >= 2, got {q_max!r}")
        if cut not in ("sharp", "smooth"):
            raise ValueError(f"cut must be 'sharp' or 'smooth', got {cut!r}")
        self.q_max = q_max
        self.cut = cut

    @property
    def smooth(self):
        """Whether the kernel is cut off smoothly (``cut == "smooth"``)."""
        return self.cut == "smooth"

    def norm(self, dim):
        """Normalisation constant c_d such that W integrates to 1: of W = c_d h^-d
        exp(-r^2/h^2) for the sharp cut, :meth:`smooth_norm` for the smooth one."""
        if self.smooth:
            return self.smooth_norm(dim)
        return math.pi ** (-0.5 * dim) / (1.0 - gaussian_tail(self.q_max, dim))

    def smooth_norm(self, dim):
        """Normalisation c_s of the smoothly cut Gaussian (:func:`smooth_cut_wd`): one over
        pi^(d/2) (1 - tail) - exp(-Q^2) V_d Q^d [1 + Q^2 - d Q^2 / (d + 2)], V_d the volume
        of the unit ball (the integrals of exp(-q^2), 1 and q^2 over q < Q)."""
        q = self.q_max
        inner = math.pi ** (0.5 * dim) * (1.0 - gaussian_tail(q, dim))
        poly = _BALL[dim] * q ** dim * (1.0 + q * q - dim * q * q / (dim + 2.0))
        return 1.0 / (inner - math.exp(-q * q) * poly)

    def truncation_error(self, dim):
        """Fraction of the untruncated kernel's weight that lies beyond ``q_max h``."""
        return gaussian_tail(self.q_max, dim)

    def support(self, h):
        """Radius beyond which W(r, h) is zero."""
        return self.q_max * np.asarray(h)

    def w(self, r, h, dim):
        """Kernel value (numpy, vectorised)."""
        r = np.asarray(r, dtype=float)
        h = np.asarray(h, dtype=float)
        q = r / h
        val = np.exp(-q * q)
        if self.smooth:
            big = self.q_max * self.q_max
            val = val - math.exp(-big) * (1.0 + big - q * q)
        return np.where(q < self.q_max, self.norm(dim) * h ** (-dim) * val, 0.0)

    def dw_dr(self, r, h, dim):
        """Radial derivative dW/dr (numpy, vectorised)."""
        r = np.asarray(r, dtype=float)
        h = np.asarray(h, dtype=float)
        q = r / h
        cut = math.exp(-self.q_max * self.q_max) if self.smooth else 0.0
        val = self.norm(dim) * h ** (-dim) * (np.exp(-q * q) - cut)
        return np.where(q < self.q_max, -2.0 * r / (h * h) * val, 0.0)

    def __repr__(self):
        cut = ", cut='smooth'" if self.smooth else ""
        return f"Gaussian(q_max={self.q_max}{cut})"


class WendlandC4:
    """Wendland C4 kernel with compact support radius ``H`` (Dehnen & Aly 2012, table 1).

    1D: ``W = 3/(2H) (1-q)^5 (1 + 5q + 8q^2)``; 2D/3D: ``W = c_d/H^d (1-q)^6 (1 + 6q + 35/3 q^2)``
    with c_2 = 9/pi and c_3 = 495/(32 pi), for q = r/H < 1.

    Examples
    --------
    >>> k = WendlandC4()
    >>> float(k.w(1.0, 1.0, dim=3))
    0.0
    """

    name = "wendland4"
    q_max = 1.0

    _norm = {1: 1.5, 2: 9.0 / math.pi, 3: 495.0 / (32.0 * math.pi)}

    def norm(self, dim):
        """Normalisation constant c_d (W = c_d H^-d f(q))."""
        if dim not in self._norm:
            raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")
        return self._norm[dim]

    def support(self, h):
        """Radius beyond which W is zero (the support radius H itself)."""
        return np.asarray(h, dtype=float)

    def w(self, r, h, dim):
        """Kernel value (numpy, vectorised)."""
        q = np.clip(np.asarray(r, dtype=float) / np.asarray(h, dtype=float), 0.0, 1.0)
        if dim == 1:
            f = (1 - q) ** 5 * (1 + 5 * q + 8 * q * q)
        else:
            f = (1 - q) ** 6 * (1 + 6 * q + 35.0 / 3.0 * q * q)
        return self.norm(dim) * np.asarray(h, dtype=float) ** (-dim) * f

    def dw_dr(self, r, h, dim):
        """Radial derivative dW/dr (numpy, vectorised)."""
        h = np.asarray(h, dtype=float)
        q = np.clip(np.asarray(r, dtype=float) / h, 0.0, 1.0)
        if dim == 1:
            df = -14.0 * q * (1 + 4 * q) * (1 - q) ** 4
        else:
            df = -56.0 / 3.0 * q * (1 + 5 * q) * (1 - q) ** 5
        return self.norm(dim) * h ** (-dim - 1) * df

    def __repr__(self):
        return "WendlandC4()"
