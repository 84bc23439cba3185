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

The compact kernels (Wendland C4 and C6, Dehnen & Aly 2012, MNRAS 425, 1068, table 1),
W = c_d H^-d f(r/H), keep gsph's meaning of h, the width of the Gaussian of the same
resolution: their support radius is H = q_max h with q_max = (H/sigma) / sqrt2, sigma^2 =
(1/d) int r^2 W d^dr the kernel's standard deviation (D&A eq. 8) and H/sigma their 3D
value of D&A's table 1 (sqrt(19.5) = 4.416 for C4, sqrt(24) = 4.899 for C6), since the
Gaussian exp(-r^2/h^2) has sigma = h/sqrt2. In 3D both kernels then have the Gaussian's
standard deviation at the same h, h = eta (m/rho)^(1/d) keeps its meaning, and a particle
has (4 pi/3) (q_max eta)^3 neighbours within H: 127.5 eta^3 (C4) and 174.1 eta^3 (C6), so
D&A's recommended ~200 (C4) and ~300 (C6) are eta = 1.16 and 1.20. In 1D and 2D, where
D&A's H/sigma is smaller, the same q_max makes sigma 1.140 and 1.017 (C4), 1.109 and 1.014
(C6) times the Gaussian's. The kernels are C4 and C6 at r = H (W and dW/dr vanish there),
so rho*, which they also set (at width c_smooth h), needs no smooth cut-off.
Self-gravity (:mod:`gsph.gravity`) keeps its Gaussian-convolved softening of width h
with any of these kernels: a Wendland hydro run with gravity steps as a Gaussian one
does (its ``dh_terms`` still assume rho*'s Gaussian kernel).

The Numba loops select a kernel by its :attr:`code` (``kind``): :data:`GAUSSIAN_SHARP`
(also False), :data:`GAUSSIAN_SMOOTH` (also True), :data:`WENDLAND_C4`,
:data:`WENDLAND_C6`; the compact kernels' scalar forms are :func:`wendland_wd` (value)
and :func:`wendland_gf` (gradient factor, grad_i W = -F (x_i - x_j)).
"""
import functools
import math

import numba
import numpy as np

__all__ = ["Gaussian", "WendlandC4", "WendlandC6", "KERNELS", "gaussian_tail", "smooth_cut_wd",
           "wendland_shape", "wendland_wd", "wendland_gf", "GAUSSIAN_SHARP", "GAUSSIAN_SMOOTH",
           "WENDLAND_C4", "WENDLAND_C6"]

#: Volume of the unit ball in 1, 2, 3 dimensions.
_BALL = {1: 2.0, 2: math.pi, 3: 4.0 * math.pi / 3.0}

#: Kernel codes of the Numba loops (a kernel's :attr:`code`).
GAUSSIAN_SHARP, GAUSSIAN_SMOOTH, WENDLAND_C4, WENDLAND_C6 = 0, 1, 2, 3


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
    #: Width of Godunov SPH's pair-force kernel in units of h (the product of two
    #: Gaussians of width h is one of width sqrt2 h, Inutsuka 2002 eq. 36).
    pair_width = math.sqrt(2.0)
    #: Default rho* width factor c_smooth of the schemes (I02 §4).
    c_smooth = math.sqrt(2.0)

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

    @property
    def code(self):
        """The kernel's code in the Numba loops (:data:`GAUSSIAN_SHARP` or
        :data:`GAUSSIAN_SMOOTH`)."""
        return GAUSSIAN_SMOOTH if self.smooth else GAUSSIAN_SHARP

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


@numba.njit(cache=True)
def wendland_shape(q, kind, dim):
    """(f(q), -f'(q)/q) of the Wendland kernel ``kind`` (:data:`WENDLAND_C4` or
    :data:`WENDLAND_C6`) in ``dim`` dimensions, W = c_d H^-d f(r/H) (Dehnen & Aly 2012,
    table 1); (0, 0) for q >= 1. -f'/q is finite at q = 0."""
    if q >= 1.0:
        return 0.0, 0.0
    t = 1.0 - q
    t2 = t * t
    if kind == WENDLAND_C4:
        if dim == 1:
            return t2 * t2 * t * (1.0 + q * (5.0 + 8.0 * q)), 14.0 * t2 * t2 * (1.0 + 4.0 * q)
        t5 = t2 * t2 * t
        return t5 * t * (1.0 + q * (6.0 + 35.0 / 3.0 * q)), 56.0 / 3.0 * t5 * (1.0 + 5.0 * q)
    t6 = t2 * t2 * t2
    if dim == 1:
        return (t6 * t * (1.0 + q * (7.0 + q * (19.0 + 21.0 * q))),
                6.0 * t6 * (3.0 + q * (18.0 + 35.0 * q)))
    t7 = t6 * t
    return t7 * t * (1.0 + q * (8.0 + q * (25.0 + 32.0 * q))), 22.0 * t7 * (1.0 + q * (7.0 + 16.0 * q))


@numba.njit(cache=True, inline="always")
def wendland_wd(r2, hh, hinvd, norm, kind, dim):
    """Wendland kernel value from the squared distance ``r2``: W = norm hinvd f(r/hh), with
    ``hh`` the support radius H = q_max h and ``hinvd`` = H^-d (see :func:`wendland_shape`)."""
    return norm * hinvd * wendland_shape(math.sqrt(r2) / hh, kind, dim)[0]


@numba.njit(cache=True, inline="always")
def wendland_gf(r2, hh, hinvd, norm, kind, dim):
    """Gradient factor F = -(1/r) dW/dr = norm hinvd (-f'(q)/q) / H^2 of the Wendland
    kernel (arguments as :func:`wendland_wd`): grad_i W = -F (x_i - x_j)."""
    return norm * hinvd * wendland_shape(math.sqrt(r2) / hh, kind, dim)[1] / (hh * hh)


@numba.njit(cache=True)
def _shape_array(q, kind, dim):
    """:func:`wendland_shape` of every entry of the 1D array ``q``."""
    f = np.empty(q.shape[0])
    g = np.empty(q.shape[0])
    for k in range(q.shape[0]):
        f[k], g[k] = wendland_shape(q[k], kind, dim)
    return f, g


class _Wendland:
    """Base of the Wendland kernels: W(r, h) = c_d H^-d f(r/H) with support radius H =
    q_max h (see the module docstring for q_max)."""

    #: Godunov SPH's pair force uses the kernel itself (no sqrt2 h convolution).
    pair_width = 1.0
    #: Default rho* width factor c_smooth of the schemes: rho* is rho (the reach stays H).
    c_smooth = 1.0
    name = code = q_max = _norm = None

    def norm(self, dim):
        """Normalisation constant c_d (W = c_d H^-d f(q), D&A 2012 table 1)."""
        if dim not in self._norm:
            raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")
        return self._norm[dim]

    def smooth_norm(self, dim):
        """Normalisation of rho*'s kernel, the kernel itself (smooth at its support)."""
        return self.norm(dim)

    def support(self, h):
        """Radius beyond which W(r, h) is zero: H = q_max h."""
        return self.q_max * np.asarray(h, dtype=float)

    def _shape(self, r, h, dim):
        """(q, H, f(q), -f'(q)/q) of the numpy methods."""
        self.norm(dim)
        hh = self.support(h)
        q = np.clip(np.asarray(r, dtype=float) / hh, 0.0, 1.0)
        f, g = _shape_array(np.ascontiguousarray(q).ravel(), self.code, dim)
        return q, hh, f.reshape(q.shape), g.reshape(q.shape)

    def w(self, r, h, dim):
        """Kernel value (numpy, vectorised)."""
        _, hh, f, _ = self._shape(r, h, dim)
        return self.norm(dim) * hh ** (-dim) * f

    def dw_dr(self, r, h, dim):
        """Radial derivative dW/dr (numpy, vectorised)."""
        q, hh, _, g = self._shape(r, h, dim)
        return -self.norm(dim) * hh ** (-dim - 1) * q * g

    #: Gauss-Legendre nodes per piece of :meth:`pair_moments` along and across the axis.
    MOMENT_NODES = 40
    #: Intervals of :meth:`pair_moment_table` on 0 <= q <= 2.
    TABLE_INTERVALS = 256

    def pair_moments(self, q, dim, nodes=None):
        """Moments <s^2>/H^2, <s^4>/H^4, <s^6>/H^6 of the product kernel W(x - x_i, h)
        W(x - x_j, h) projected on the pair axis (s along it from the pair midpoint, q =
        r_ij / H; odd moments vanish), by Gauss-Legendre quadrature: the weight of Godunov
        SPH's V2_ij (:mod:`gsph.hydro.godunov`). Arrays like ``q``; 0 for q >= 2.

        For s >= 0 (the weight is even in s) the particle at -r/2 limits the lens of the
        two supports, y^2 <= 1 - (s + q/2)^2 (in units of H), and the integral runs over s
        in [0, q/2] and [q/2, 1 - q/2] (the kernel about +r/2 has a kink of order 5 or 7
        at its centre) and, across the axis, over the distance y from it (weight 2 dy in
        2D, 2 pi y dy in 3D); in 1D the pieces are polynomials, which ``nodes`` (default
        :attr:`MOMENT_NODES`) points integrate exactly."""
        n = self.MOMENT_NODES if nodes is None else nodes
        q = np.atleast_1d(np.asarray(q, dtype=float))
        x, wx = np.polynomial.legendre.leggauss(n)
        x, wx = 0.5 * (x + 1.0), 0.5 * wx  # on [0, 1]
        half = 0.5 * np.minimum(q, 2.0)[:, None]
        s_max = 1.0 - half
        cut = np.minimum(half, s_max)  # pieces [0, cut] and [cut, s_max]
        s = np.concatenate([cut * x, cut + (s_max - cut) * x], axis=1)
        ws = np.concatenate([cut * wx, (s_max - cut) * wx], axis=1)
        if dim == 1:
            weight = ws * self._f(np.abs(s - half), dim) * self._f(s + half, dim)
        else:
            y_max = np.sqrt(np.maximum(1.0 - (s + half) ** 2, 0.0))[..., None]
            y = y_max * x
            dy = (2.0 if dim == 2 else 2.0 * math.pi * y) * y_max * wx
            inner = dy * self._f(np.sqrt((s - half)[..., None] ** 2 + y * y), dim) \
                * self._f(np.sqrt((s + half)[..., None] ** 2 + y * y), dim)
            weight = ws * inner.sum(axis=-1)
        m0 = weight.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            out = [np.where(m0 > 0.0, (weight * s ** k).sum(axis=1) / m0, 0.0)
                   for k in (2, 4, 6)]
        return tuple(out)

    def _f(self, q, dim):
        """The shape f(q) of every entry of the array ``q`` (0 beyond 1)."""
        return _shape_array(np.ascontiguousarray(q, dtype=float).ravel(), self.code,
                            dim)[0].reshape(np.shape(q))

    def pair_moment_table(self, dim):
        """The table of :meth:`pair_moments` that Godunov SPH interpolates: <s^n> / ((1 -
        q/2) H)^n, n = 2, 4, 6 (in units of the half-length of the lens of the two
        supports, so that the entries stay of order one up to q = 2) at q = 2 k /
        TABLE_INTERVALS, k = 0 ... TABLE_INTERVALS, the last extrapolated (4th order), as
        a read-only (TABLE_INTERVALS + 1, 3) array built once per kernel and dimension.
        Interpolated by 4-point Lagrange (:func:`gsph.hydro.godunov._table_moments`) it
        gives the moments to 6e-9 of their values (measured at 400 random q < 2)."""
        return _moment_table(type(self), dim)

    def __repr__(self):
        return f"{type(self).__name__}()"


@functools.lru_cache(maxsize=None)
def _moment_table(cls, dim):
    """The cached table of :meth:`_Wendland.pair_moment_table`."""
    q = np.linspace(0.0, 2.0, cls.TABLE_INTERVALS + 1)
    table = np.stack(cls().pair_moments(q[:-1], dim), axis=1)
    table /= (1.0 - 0.5 * q[:-1, None]) ** np.array([2, 4, 6])
    table = np.concatenate([table, [4.0 * (table[-1] + table[-3]) - 6.0 * table[-2]
                                    - table[-4]]])
    table.setflags(write=False)
    return table


class WendlandC4(_Wendland):
    """Wendland C4 kernel (Dehnen & Aly 2012, table 1) with support radius H = q_max h,
    q_max = sqrt(39/4) = 3.1225 (the Gaussian's standard deviation at the same h in 3D,
    module docstring).

    1D: ``W = 3/(2H) (1-q)^5 (1 + 5q + 8q^2)``; 2D/3D: ``W = c_d/H^d (1-q)^6 (1 + 6q + 35/3 q^2)``
    with c_2 = 9/pi and c_3 = 495/(32 pi), for q = r/H < 1.

    Examples
    --------
    >>> k = WendlandC4()
    >>> float(k.w(k.q_max, 1.0, dim=3)), round(float(k.support(1.0)), 4)
    (0.0, 3.1225)
    """

    name = "wendland4"
    code = WENDLAND_C4
    q_max = math.sqrt(39.0 / 4.0)
    _norm = {1: 1.5, 2: 9.0 / math.pi, 3: 495.0 / (32.0 * math.pi)}


class WendlandC6(_Wendland):
    """Wendland C6 kernel (Dehnen & Aly 2012, table 1) with support radius H = q_max h,
    q_max = sqrt(12) = 3.4641 (the Gaussian's standard deviation at the same h in 3D,
    module docstring).

    1D: ``W = 55/(32H) (1-q)^7 (1 + 7q + 19q^2 + 21q^3)``; 2D/3D: ``W = c_d/H^d (1-q)^8
    (1 + 8q + 25q^2 + 32q^3)`` with c_2 = 78/(7 pi) and c_3 = 1365/(64 pi), for q = r/H < 1.

    Examples
    --------
    >>> k = WendlandC6()
    >>> round(float(k.w(0.0, 1.0, dim=3)), 6)
    0.163317
    """

    name = "wendland6"
    code = WENDLAND_C6
    q_max = math.sqrt(12.0)
    _norm = {1: 55.0 / 32.0, 2: 78.0 / (7.0 * math.pi), 3: 1365.0 / (64.0 * math.pi)}


#: The kernel classes by config name.
KERNELS = {cls.name: cls for cls in (Gaussian, WendlandC4, WendlandC6)}
