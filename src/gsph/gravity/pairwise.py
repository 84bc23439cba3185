"""The kernel-convolved gravitational pair law of two Gaussian particles.

Each particle is a Gaussian cloud rho ~ exp(-r^2/h^2) (the kernel of :mod:`gsph.kernels`).
Two clouds of widths h_i and h_j interact as a point and one cloud of width
H = sqrt(h_i^2 + h_j^2) (the convolution of two Gaussians; see :doc:`/gravity`), so that

    Phi_ij = -G m_i m_j erf(r/H) / r,
    F_i    = -G m_i m_j M(r) / r^2 e_ij,   M(r) = erf(r/H) - (2/sqrt(pi)) (r/H) exp(-r^2/H^2),
    dPhi_ij/dH = G m_i m_j (2/sqrt(pi)) exp(-r^2/H^2) / H^2,

with e_ij = (x_i - x_j) / r. Beyond r = 6.5 H both are Newtonian to round-off; below
r = H/4 they are summed as power series in (r/H)^2, which are exact at r = 0 (no 0/0)
and avoid the cancellation in M(r) ~ r^3.
"""
import math

import numpy as np
from numba import njit

from ..units import check_option, has_units, option_config, option_from_config

__all__ = ["Solver", "pair_factors"]

_TWO_OVER_SQRT_PI = 2.0 / math.sqrt(math.pi)
#: (r/H)^2 beyond which erf(x) = 1 and x exp(-x^2) < 1e-17 relative: pure Newtonian.
NEWTON_X2 = 6.5 ** 2
#: (r/H)^2 below which the series are used.
SERIES_X2 = 0.25 ** 2
_N_SERIES = 10  # the last term is below (1/16)^9 / 9! ~ 4e-17 of the first
# erf(x)/x = c sum_k (-1)^k x^2k / (k! (2k+1)) and
# M(x)/x^3 = c sum_k (-1)^k 2(k+1) x^2k / ((k+1)! (2k+3)),  c = 2/sqrt(pi)
_SERIES_P = np.array([(-1) ** k / (math.factorial(k) * (2 * k + 1)) for k in range(_N_SERIES)])
_SERIES_F = np.array([(-1) ** k * 2 * (k + 1) / (math.factorial(k + 1) * (2 * k + 3))
                      for k in range(_N_SERIES)])


@njit(cache=True)
def pair_factors(r2, H2):
    """Force and potential factors of the Gaussian pair law (code units, G = m = 1).

    Parameters
    ----------
    r2 : float
        Squared separation r^2.
    H2 : float
        Squared convolved width H^2 = h_i^2 + h_j^2 (> 0).

    Returns
    -------
    f, p, s : float
        f = M(r) / r^3 (so the acceleration of i is -G m_j f (x_i - x_j)),
        p = erf(r/H) / r (so the potential is -G m_j p) and s = (2/sqrt(pi)) exp(-r^2/H^2)
        / H^3 = -(1/H) dp/dH (so dPhi_ij/dh_i = G m_i m_j s h_i). At r = 0:
        f = 4/(3 sqrt(pi) H^3), p = 2/(sqrt(pi) H), s = 2/(sqrt(pi) H^3).

    Examples
    --------
    >>> f, p, s = pair_factors(0.0, 1.0)
    >>> round(f, 6), round(p, 6), round(s, 6)
    (0.752253, 1.128379, 1.128379)
    """
    x2 = r2 / H2
    if x2 > NEWTON_X2:
        rinv = 1.0 / math.sqrt(r2)
        return rinv * rinv * rinv, rinv, 0.0
    if x2 < SERIES_X2:
        sp = 0.0
        sf = 0.0
        for k in range(_N_SERIES - 1, -1, -1):  # Horner, smallest term first
            sp = sp * x2 + _SERIES_P[k]
            sf = sf * x2 + _SERIES_F[k]
        H = math.sqrt(H2)
        H3 = H2 * H
        return (_TWO_OVER_SQRT_PI * sf / H3, _TWO_OVER_SQRT_PI * sp / H,
                _TWO_OVER_SQRT_PI * math.exp(-x2) / H3)
    H = math.sqrt(H2)
    r = math.sqrt(r2)
    x = r / H
    e = math.erf(x)
    ex = math.exp(-x2)
    rinv = 1.0 / r
    return ((e - _TWO_OVER_SQRT_PI * x * ex) * rinv * rinv * rinv, e * rinv,
            _TWO_OVER_SQRT_PI * ex / (H2 * H))



def require_3d(dim):
    """Raise ValueError unless ``dim`` is 3: the pair law is the 3D Green's function.

    Examples
    --------
    >>> require_3d(3)
    >>> require_3d(2)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: self-gravity needs the 3D Green's function; 1D/2D scenes are not ...
    """
    if dim != 3:
        raise ValueError(f"self-gravity needs the 3D Green's function; 1D/2D scenes are not "
                         f"supported (got dim={dim})")


def _check_G(G):
    G = float(G)
    if not (math.isfinite(G) and G >= 0):
        raise ValueError(f"G must be a finite number >= 0, got {G!r}")
    return G


def check_inputs(pos, mass, h, G, targets):
    """Validate and convert solver inputs (Numba does not bounds-check).

    Returns ``pos`` (N, 3), ``mass`` (N,), ``h2`` = h^2 (N,) as contiguous float64, ``G``
    as a float and ``targets`` as an int64 array (all particles when None).
    """
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        require_3d(pos.shape[1] if pos.ndim == 2 else pos.ndim)
        raise ValueError(f"pos must have shape (N, 3), got {pos.shape}")
    n = pos.shape[0]
    if n == 0:
        raise ValueError("need at least one particle")
    if not np.all(np.isfinite(pos)):
        raise ValueError("pos must be finite")
    fields = {}
    for name, value in (("mass", mass), ("h", h)):
        a = np.asarray(value, dtype=np.float64)
        if a.ndim == 0:
            a = np.full(n, float(a))
        if a.shape != (n,):
            raise ValueError(f"{name} must be a scalar or have shape ({n},), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be finite")
        fields[name] = np.ascontiguousarray(a)
    if np.any(fields["mass"] < 0):
        raise ValueError("mass must be >= 0")
    if not np.all(fields["h"] > 0):
        raise ValueError("h must be > 0")
    G = _check_G(G)
    if targets is None:
        targets = np.arange(n, dtype=np.int64)
    else:
        t = np.asarray(targets)
        if t.ndim != 1 or not (t.size == 0 or np.issubdtype(t.dtype, np.integer)):
            raise ValueError("targets must be a 1D array of particle indices")
        targets = t.astype(np.int64)
        if targets.size and (targets.min() < 0 or targets.max() >= n):
            raise ValueError(f"targets must lie in 0..{n - 1}")
    return pos, fields["mass"], fields["h"] ** 2, G, targets


class Solver:
    """Interface of the gravity solvers: :meth:`compute`, :meth:`accelerations`, configs.

    Subclasses set ``kind``, implement ``_sum(pos, mass, h2, G, targets)`` returning
    (acc, phi, dphi_dh) for the target rows and ``_options()``, and take the keywords that
    set how a :class:`gsph.Simulation` uses them: ``G``, the gravitational constant (None,
    the default: the scene's unit system's; G = 0 switches the force off, e.g. to check
    that the gravity step leaves hydro untouched; else a Quantity such as
    ``astropy.constants.G``), and ``softening``, the Gaussian width of every particle (None,
    the default: each particle's smoothing length, the kernel-convolved gravity of the
    formulation's §6; a length such as ``0.1 * u.pc``: fixed softening). Both are converted
    to code units when the simulation binds the solver (:meth:`bind`); bare numbers are code
    units, accepted only in the dimensionless system. ``dh_terms``: with the adaptive
    softening of a hydro run, add
    the dh/dx force terms of :mod:`gsph.gravity.softening`, which conserve the energy as
    h changes (off by default: they deepen the well where a few particles clump at the
    centre of a collapse, which then runs away earlier; see :doc:`/gravity`).
    ``softening_min``: with the adaptive softening, a floor under it (a length, as
    ``softening``): particle i is softened by max(h_i, softening_min), and where h_i is
    below the floor its softening, and so its dh/dx terms, no longer change with h_i (the
    minimum softening of adaptive-softening codes, e.g. Iannuzzi & Dolag 2011, MNRAS 417,
    2846; Gadget-2's MinGasHsmlFractional bounds h by the softening instead). Energy stays
    conserved; a clump of particles whose h shrinks with them cannot deepen its own
    softened well beyond G m / softening_min (:doc:`/gravity`, known limits).
    """

    name = "gravity"
    kind = None

    def __init__(self, G=None, softening=None, dh_terms=False, softening_min=None):
        self._options_given = {
            "G": None if G is None else check_option(G, "G", (3, -1, -2), allow_zero=True),
            "softening": None if softening is None else check_option(softening, "softening",
                                                                     "length"),
            "softening_min": None if softening_min is None else check_option(
                softening_min, "softening_min", "length")}
        if softening is not None and softening_min is not None:
            raise ValueError("softening_min is a floor under the adaptive softening "
                             "(softening=None); a fixed softening needs none")
        # code-unit values as given, until bind() converts the Quantities
        self.G, self.softening, self.softening_min = (None if has_units(v) else v
                                                      for v in self._options_given.values())
        if dh_terms not in (True, False):
            raise ValueError(f"dh_terms must be True or False, got {dh_terms!r}")
        if dh_terms and softening is not None:
            raise ValueError("dh_terms belong to the adaptive softening (softening=None); "
                             "a fixed softening has no dh/dx terms")
        self.dh_terms = bool(dh_terms)

    def bind(self, units):
        """Set ``G`` and ``softening`` in the code units of ``units`` (a
        :class:`gsph.UnitSystem`; :class:`gsph.Simulation` calls it at start-up):
        Quantities are converted, and a bare number beside particles with units is a
        ValueError (G = 0 excepted)."""
        given = self._options_given
        self.G = units.option_to_code(given["G"], (3, -1, -2), "G")
        self.softening = units.option_to_code(given["softening"], "length", "softening")
        self.softening_min = units.option_to_code(given["softening_min"], "length",
                                                  "softening_min")

    def compute(self, pos, mass, h, G=1.0, targets=None, dphi_dh=False):
        """Accelerations and potentials (code units) of the particles ``targets``.

        Parameters
        ----------
        pos : array_like, shape (N, 3)
            Positions.
        mass : float or array_like, shape (N,)
            Masses (>= 0).
        h : float or array_like, shape (N,)
            Smoothing lengths (> 0, Gaussian widths); each softens as max(h_i,
            ``softening_min``) where the solver has that floor.
        G : float
            Gravitational constant in code units.
        targets : array_like of int, optional
            Particle indices to compute (default all).

        Returns
        -------
        acc : ndarray, shape (len(targets), 3)
            a_i = -G sum_{j != i} m_j M(r_ij)/r_ij^3 (x_i - x_j).
        phi : ndarray, shape (len(targets),)
            phi_i = -G sum_{j != i} m_j erf(r_ij/H_ij)/r_ij (the self term -2 G m_i /
            (sqrt(pi) sqrt(2) h_i) is excluded), so E_pot = sum_i m_i phi_i / 2.
        dphi_dh : ndarray, shape (len(targets),)
            Only when ``dphi_dh`` is True: (1/m_i) dE_pot/dh_i = G h_i sum_{j != i} m_j
            (2/sqrt(pi)) exp(-r_ij^2/H_ij^2) / H_ij^3, the softening derivative that the
            force terms of an adaptive softening need (:mod:`gsph.gravity.softening`);
            zero where h_i is below ``softening_min``.
        """
        pos, mass, h2, G, targets = check_inputs(pos, mass, h, G, targets)
        floor2 = 0.0 if self.softening_min is None else float(self.softening_min) ** 2
        acc, phi, dh = self._sum(pos, mass, np.maximum(h2, floor2), G, targets)
        if floor2 > 0.0:
            dh[h2[targets] < floor2] = 0.0
        return (acc, phi, dh) if dphi_dh else (acc, phi)

    def accelerations(self, pos, mass, h, G=1.0, targets=None):
        """Accelerations only; see :meth:`compute`."""
        return self.compute(pos, mass, h, G, targets)[0]

    def config(self):
        """Options as a plain dict (for snapshots and checkpoints), with ``kind``; G and
        softening as given (Quantities as :func:`gsph.units.option_config` writes them)."""
        given = {k: option_config(v) for k, v in self._options_given.items()
                 if k != "softening_min" or v is not None}  # configs before the floor
        return dict(kind=self.kind, **given, dh_terms=self.dh_terms, **self._options())

    @classmethod
    def from_config(cls, cfg):
        """Inverse of :meth:`config`."""
        if cfg.get("kind") != cls.kind:
            raise ValueError(f"not a {cls.kind!r} gravity config: {cfg!r}")
        return cls(**{k: option_from_config(v) for k, v in cfg.items() if k != "kind"})

    def __repr__(self):
        opts = dict(self._options(), **{k: v for k, v in (*self._options_given.items(),
                                                          ("dh_terms", self.dh_terms or None))
                                         if v is not None})
        opts = ", ".join(f"{k}={v!r}" for k, v in opts.items())
        return f"{type(self).__name__}({opts})"
