"""Per-particle radiative cooling and heating: du/dt from a rate function, integrated
isochorically over a time step (operator split, after the hydro update).

:class:`Cooling` takes any ``@numba.njit`` rate ``rate(rho, u, abundances, t, params)``
returning du/dt in code units and integrates it with the stiff-safe substepping of
``gsph.thermo._stiff`` (error-controlled, in ln u so u stays positive). The built-in
models are subclasses: :class:`PowerLaw` and :class:`ConstantCoolingTime` replace the
integrator by their exact solution; :class:`KoyamaInutsuka2002` is the ISM
heating/cooling function. A floor (``u_floor``, a specific energy, and/or ``T_floor``, a
temperature) bounds u from below for any step; without one, a particle that would radiate
all its energy within the step (u <= 0 exactly for a power law with beta < 1, u < 1e-150
for any rate) is an error, as is a rate that raises or is not finite.

Options with a dimension (``tau``, ``A``, ``u_floor``) take an astropy Quantity or unyt
quantity in any compatible unit, converted when the model is bound to the simulation's
:class:`gsph.UnitSystem` (:meth:`Cooling.setup`); a bare number is a code-unit value in
the dimensionless system and an error beside particles with units (zero excepted).
Temperatures are a Quantity or a number in K.
"""
import math

import astropy.constants as const
import astropy.units as un
import numba
import numpy as np
from numba import prange

from .._jit import hot_loop
from ..units import (_astropy, check_option, has_units, kelvin, option_config,
                     option_from_config)
from . import _stiff

__all__ = ["Cooling", "PowerLaw", "ConstantCoolingTime", "KoyamaInutsuka2002",
           "cooling_from_config", "SourceTermError", "M_H", "K_B", "KI_GAMMA"]

SourceTermError = _stiff.SourceTermError

#: Hydrogen atom mass (g) and Boltzmann constant (erg/K) used for temperatures.
M_H = 1.6735575e-24
K_B = float(const.k_B.cgs.value)

#: Heating rate per hydrogen atom (erg/s) of Koyama & Inutsuka (2002).
KI_GAMMA = 2e-26

GENERIC = 0
EXACT_POWER_LAW = 1
#: Status of a particle whose u fell to 0 (below U_MIN) with no floor to stop it.
RADIATED = -3


def _check_arrays(rho, u, abundances):
    """Validate the particle arrays the kernels read (Numba does not bounds-check)."""
    for name, a in (("rho", rho), ("u", u)):
        if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == 1
                and a.flags.c_contiguous):
            raise TypeError(f"{name} must be a C-contiguous 1D float64 array")
    if rho.shape != u.shape:
        raise ValueError(f"rho and u differ in shape: {rho.shape} vs {u.shape}")
    if not (isinstance(abundances, np.ndarray) and abundances.dtype == np.float64
            and abundances.ndim == 2 and abundances.shape[0] == u.shape[0]
            and abundances.flags.c_contiguous):
        raise TypeError(f"abundances must be a C-contiguous float64 array of shape "
                        f"({u.shape[0]}, n_species)")
    if not (np.all(np.isfinite(rho)) and np.all(rho > 0.0)):
        raise ValueError("rho must be finite and positive")
    if not (np.all(np.isfinite(u)) and np.all(u > 0.0)):
        raise ValueError("u must be finite and positive")


@hot_loop
def _cool(crate, nrate, method, rho, u, ab, t, dt, params, floor, rtol, max_steps, out,
          status):
    """out[i] = u_i(t + dt), at least ``floor``, for every particle; status[i] = substeps,
    or where it failed TOO_MANY_SUBSTEPS, BAD_RATE (also for an infinite u) or RADIATED
    (u reached 0, i.e. less than U_MIN, with floor = 0) and out[i] = u[i]. ``nrate`` is
    the placeholder network hook the shared integrator takes."""
    bottom = max(floor, _stiff.U_MIN)
    for i in prange(u.shape[0]):
        u0 = u[i]
        if method == EXACT_POWER_LAW:
            unew = _power_law_solution(rho[i], u0, dt, params)
            st = 1
        else:
            y = np.zeros(1)
            lo = math.log(bottom / u0)
            st = _stiff.integrate(_stiff.COOLING, crate, nrate, y, lo, math.inf, rho[i], u0,
                                  ab[i], t, dt, params, -1, rtol, 0.0, 0.5, max_steps, 0,
                                  floor == 0.0)
            unew = 0.0 if y[0] <= lo else u0 * math.exp(y[0])
        unew = max(unew, floor)
        if st >= 0 and unew < bottom:
            st = RADIATED
        elif st >= 0 and unew == math.inf:
            st = _stiff.BAD_RATE
        out[i] = unew if st >= 0 else u0
        status[i] = st


@hot_loop
def _cooling_times(crate, rho, u, ab, t, params, out):
    """out[i] = |u_i / (du/dt)_i| (inf where the rate vanishes, NaN where it is not
    finite)."""
    for i in prange(u.shape[0]):
        r = crate(rho[i], u[i], ab[i], t, params)
        if not math.isfinite(r):
            out[i] = math.nan
        else:
            out[i] = abs(u[i] / r) if r != 0.0 else math.inf


@numba.njit(cache=True)
def _power_law_rate(rho, u, abundances, t, params):
    """du/dt = -A rho^alpha u^beta with params = (A, alpha, beta)."""
    return -params[0] * rho ** params[1] * u ** params[2]


@numba.njit(cache=True)
def _power_law_solution(rho, u0, dt, params):
    """Exact isochoric solution of du/dt = -k u^beta, k = A rho^alpha:
    u = u0 [1 + (beta-1) k dt u0^(beta-1)]^(1/(1-beta)) (0 once a beta < 1 law has cooled
    the gas completely), u0 exp(-k dt) for beta = 1; written with log1p so that it is
    accurate for beta near 1."""
    k = params[0] * rho ** params[1]
    beta = params[2]
    if beta == 1.0:
        return u0 * math.exp(-k * dt)
    s = (beta - 1.0) * k * dt * u0 ** (beta - 1.0)
    if s <= -1.0:
        return 0.0
    return u0 * math.exp(math.log1p(s) / (1.0 - beta))


@numba.njit(cache=True)
def _ki_rate(rho, u, abundances, t, params):
    """Koyama & Inutsuka (2002) net heating, du/dt = (n Gamma - n^2 Lambda(T)) / rho.

    params = (mu, gamma, rho -> g/cm^3, u -> erg/g, (erg/g/s) -> code du/dt), n = rho/(mu m_H),
    T = (gamma-1) mu m_H u / k_B.
    """
    mu = params[0]
    rho_cgs = rho * params[2]
    temp = (params[1] - 1.0) * mu * M_H * u * params[3] / K_B
    n = rho_cgs / (mu * M_H)
    lam = KI_GAMMA * (1e7 * math.exp(-1.184e5 / (temp + 1000.0))
                      + 1.4e-2 * math.sqrt(temp) * math.exp(-92.0 / temp))
    return n * (KI_GAMMA - n * lam) / rho_cgs * params[4]


class SourceTerm:
    """What :class:`Cooling` and :class:`gsph.thermo.Network` share: a compiled rate hook
    with its parameters, the substep controls, and the binding to a unit system."""

    def _init_hook(self, rate, signature, what, params, rtol, max_substeps):
        self.rate = rate
        self._hook = _stiff.compile_hook(rate, signature, what)
        self.params = tuple(float(p) for p in params)
        self.rtol = _positive(rtol, "rtol")
        self.max_substeps = int(_positive(max_substeps, "max_substeps"))
        self.substeps = 0
        self._params = None

    def _bind(self, units, gamma, dim):
        self.gamma = _positive(gamma, "gamma")
        if gamma <= 1.0:
            raise ValueError(f"gamma must exceed 1, got {gamma}")
        if dim not in (1, 2, 3):
            raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")
        self._params = np.asarray(self._rate_params(units, gamma, dim), dtype=np.float64)

    def _rate_params(self, units, gamma, dim):
        """The params array the rate receives (code units of ``units``)."""
        return self.params

    def _ready(self):
        if self._params is None:
            raise RuntimeError(f"{self!r}: call setup(units, gamma) first")

    def _raise_failed(self, status, rho, u):
        """Raise :class:`SourceTermError` for the first particle whose ``status`` (from the
        particle loop) is negative; otherwise return the largest substep count."""
        failed = np.flatnonzero(status < 0)
        if failed.size == 0:
            return int(status.max()) if status.size else 0
        i = int(failed[0])
        at = f"particle {i} (rho={float(rho[i])!r}, u={float(u[i])!r})"
        if status[i] == _stiff.BAD_RATE:
            msg = (f"{self.name} rate {_stiff.hook_name(self.rate)!r} raised or returned a "
                   f"non-finite value at {at}")
        elif status[i] == RADIATED:
            msg = (f"cooling radiated all the energy of {at} within the step: set u_floor or "
                   f"T_floor")
        else:
            msg = f"{self!r}: {at} needed more than {self.max_substeps} substeps"
        more = f" ({failed.size} particles failed)" if failed.size > 1 else ""
        raise SourceTermError(msg + more)

    def _config(self, **options):
        """The model, its arguments (with a user rate's fingerprint) and ``options``,
        Quantities as :func:`gsph.units.option_config` writes them."""
        model, kwargs = self._model()
        if "rate" in kwargs:
            kwargs.update(rate=_stiff.function_ref(self.rate),
                          rate_sha256=_stiff.fingerprint(self.rate))
        return {"model": model, **{k: option_config(v) for k, v in {**kwargs, **options}.items()}}


class Cooling(SourceTerm):
    """Isochoric cooling/heating of every particle by a user rate du/dt (code units).

    Parameters
    ----------
    rate : numba.njit function
        ``rate(rho, u, abundances, t, params) -> du/dt``, all floats in code units,
        ``abundances`` a 1D float64 array (empty without chemistry), ``params`` a 1D float64
        array. Defined anywhere (module, script, test file).
    params : sequence of float
        Passed to ``rate`` as a float64 array (code units, like the rate itself).
    u_floor : float or Quantity
        Lowest specific energy (e.g. ``1 * u.km**2 / u.s**2``; a number is in code units),
        >= 0; a positive floor is at least 1e-150 code units (``gsph.thermo._stiff.U_MIN``).
        Without a floor, a particle that would radiate all its energy within a step raises
        :class:`SourceTermError`.
    T_floor : float or Quantity, optional
        Lowest temperature (a number is in K), converted in :meth:`setup` with
        u = k_B T / ((gamma-1) mu m_H); needs ``mu`` and a physical unit system. The floor
        is the larger of the two.
    mu : float, optional
        Mean molecular weight for ``T_floor``.
    limit_dt : bool
        Whether the simulation limits its time step by :meth:`timestep`.
    dt_factor : float
        C in the time-step limit C min_i |u_i / (du/dt)_i|.
    rtol : float
        Tolerance on the difference of one and two backward Euler substeps in ln u; the
        extrapolated result over several cooling times is then about this accurate
        (relative error of u; the cost grows as rtol^-1/2).
    max_substeps : int
        Substeps allowed per particle and call; more raise RuntimeError.

    Notes
    -----
    :meth:`apply` integrates du/dt = rate at fixed rho and abundances over [t, t + dt] per
    particle in ln u with Richardson-extrapolated backward Euler substeps (L-stable, second
    order, error-controlled, |Delta ln u| <= 0.5 per substep): stiff-safe for dt >> t_cool, u
    stays positive and never below the floor.

    Examples
    --------
    >>> import numba, numpy as np, gsph
    >>> @numba.njit
    ... def rate(rho, u, abundances, t, params):
    ...     return -u / params[0]
    >>> cool = Cooling(rate, params=(2.0,))
    >>> cool.setup(gsph.UnitSystem(), 5 / 3)
    >>> u = np.ones(3)
    >>> cool.apply(np.ones(3), u, np.zeros((3, 0)), 0.0, 1.0)
    >>> bool(np.allclose(u, np.exp(-0.5), rtol=1e-6))
    True
    """

    name = "cooling"
    _method = GENERIC

    def __init__(self, rate, params=(), u_floor=0.0, T_floor=None, mu=None, limit_dt=False,
                 dt_factor=0.3, rtol=1e-5, max_substeps=100000):
        self._init_hook(rate, _stiff.COOLING_SIG, "cooling", params, rtol, max_substeps)
        self.u_floor = check_option(u_floor, "u_floor", "specific_energy", allow_zero=True)
        self.T_floor = None if T_floor is None else kelvin(T_floor, "T_floor", allow_zero=True)
        self.mu = None if mu is None else _positive(mu, "mu")
        if self.T_floor is not None and self.mu is None:
            raise ValueError("T_floor needs the mean molecular weight mu")
        self.limit_dt = bool(limit_dt)
        self.dt_factor = _positive(dt_factor, "dt_factor")

    # --- set-up -------------------------------------------------------------------------
    def setup(self, units, gamma, dim=3):
        """Bind to a unit system (:class:`gsph.UnitSystem`), adiabatic index and the
        dimension of the density (:class:`gsph.Simulation` calls it at start-up): the
        options with units are converted to code units here."""
        self._bind(units, gamma, dim)
        floor = units.option_to_code(self.u_floor, "specific_energy", "u_floor")
        if self.T_floor is not None:
            ul, _, ut = _stiff.cgs_factors(units, "T_floor")
            u_t = K_B * self.T_floor / ((gamma - 1.0) * self.mu * M_H) / (ul / ut) ** 2
            floor = max(floor, u_t)
        self.floor = max(floor, _stiff.U_MIN) if floor > 0.0 else 0.0

    # --- per step -----------------------------------------------------------------------
    def apply(self, rho, u, abundances, t, dt):
        """u[i] <- u_i(t + dt) in place for every particle (code units).

        Raises :class:`SourceTermError` (a RuntimeError), leaving u unchanged, naming the
        first particle where the rate raised or was not finite, where u would fall to 0
        (below 1e-150) with no floor set, or that needed more than
        ``max_substeps`` substeps.
        """
        self._ready()
        _check_arrays(rho, u, abundances)
        dt = _positive(dt, "dt", allow_zero=True)
        out = np.empty_like(u)
        status = np.empty(u.shape[0], dtype=np.int64)
        _cool(u.shape[0], self._hook, _stiff.no_network(), self._method, rho, u, abundances,
              float(t), dt, self._params, self.floor, self.rtol, self.max_substeps, out, status)
        self.substeps = self._raise_failed(status, rho, u)
        u[:] = out

    def timestep(self, rho, u, abundances, t):
        """dt_factor min_i |u_i / (du/dt)_i| (code units), inf where nothing cools or heats;
        :class:`SourceTermError` where the rate raises or is not finite."""
        self._ready()
        _check_arrays(rho, u, abundances)
        out = np.empty(u.shape[0])
        _cooling_times(u.shape[0], self._hook, rho, u, abundances, float(t), self._params, out)
        self._raise_failed(np.where(np.isnan(out), _stiff.BAD_RATE, 0), rho, u)
        return self.dt_factor * float(out.min()) if out.size else math.inf

    # --- description --------------------------------------------------------------------
    def _model(self):
        """Model name and its own arguments (config and repr)."""
        return "Cooling", {"rate": _stiff.hook_name(self.rate), "params": list(self.params)}

    def config(self):
        """Plain dict describing this model (for checkpoints); see :func:`cooling_from_config`."""
        return self._config(u_floor=self.u_floor, T_floor=self.T_floor, mu=self.mu,
                            limit_dt=self.limit_dt, dt_factor=self.dt_factor, rtol=self.rtol,
                            max_substeps=self.max_substeps)

    def __repr__(self):
        model, kwargs = self._model()
        args = ", ".join(f"{k}={v!r}" for k, v in kwargs.items())
        floor = f", u_floor={self.u_floor!r}" if has_units(self.u_floor) or self.u_floor else ""
        floor += f", T_floor={self.T_floor!r}" if self.T_floor is not None else ""
        return f"{model}({args}{floor})"


class PowerLaw(Cooling):
    """Power-law cooling du/dt = -A rho^alpha u^beta, integrated exactly.

    With alpha = 1 this is n^2 Lambda(T) / rho for Lambda proportional to T^beta. The
    isochoric solution u(t) = u0 [1 + (beta-1) A rho^alpha u0^(beta-1) t]^(1/(1-beta))
    (u0 exp(-A rho^alpha t) for beta = 1) is the single-segment case of the exact
    integration scheme of Townsend (2009, ApJS 181, 391, eq. 26): :meth:`apply` uses it for
    any dt instead of substeps.

    Parameters
    ----------
    A : float or Quantity
        Coefficient, >= 0, of unit u^(1-beta) rho^(-alpha) / time, e.g.
        ``(u.cm**2 / u.s**2)**0.5 * u.cm**3 / u.g / u.s`` for beta = 1/2, alpha = 1 (rho
        is the scene's density, mass per length^dim); a number is in code units.
    beta : float
        Exponent of u.
    alpha : float
        Exponent of rho.
    **kwargs
        Floor and time-step options of :class:`Cooling`.

    Examples
    --------
    >>> import numpy as np, gsph
    >>> cool = PowerLaw(A=1.0, beta=2.0, alpha=0.0)
    >>> cool.setup(gsph.UnitSystem(), 5 / 3)
    >>> u = np.array([1.0])
    >>> cool.apply(np.ones(1), u, np.zeros((1, 0)), 0.0, 1.0)
    >>> float(u[0])  # 1 / (1 + t)
    0.5
    """

    _method = EXACT_POWER_LAW

    def __init__(self, A, beta, alpha=1.0, **kwargs):
        self.A = check_option(A, "A", None, allow_zero=True)
        self.beta = _finite(beta, "beta")
        self.alpha = _finite(alpha, "alpha")
        super().__init__(_power_law_rate, **kwargs)

    def _rate_params(self, units, gamma, dim):
        return (self._coefficient(units, dim), self.alpha, self.beta)

    def _coefficient(self, units, dim):
        """A in code units: (L, M, T) exponents of u^(1-beta) rho^(-alpha) / time."""
        b = 1.0 - self.beta
        kind = (2.0 * b + dim * self.alpha, -self.alpha, -2.0 * b - 1.0)
        return units.option_to_code(self.A, kind, "A", dim)

    def _model(self):
        return "PowerLaw", {"A": self.A, "beta": self.beta, "alpha": self.alpha}


class ConstantCoolingTime(PowerLaw):
    """du/dt = -u / tau, integrated exactly: u(t + dt) = u exp(-dt / tau).

    Parameters
    ----------
    tau : float or Quantity
        Cooling time, > 0: a Quantity (``2 * u.Myr``) in any unit of time, or a number in
        code units (dimensionless scenes only).
    **kwargs
        Floor and time-step options of :class:`Cooling`.

    Examples
    --------
    >>> import numpy as np, gsph
    >>> cool = ConstantCoolingTime(tau=2.0)
    >>> cool.setup(gsph.UnitSystem(), 5 / 3)
    >>> u = np.array([1.0])
    >>> cool.apply(np.ones(1), u, np.zeros((1, 0)), 0.0, 2.0)
    >>> bool(u[0] == np.exp(-1.0))
    True
    >>> import astropy.units as un
    >>> cool = ConstantCoolingTime(tau=2 * un.kyr)
    >>> cool.setup(gsph.UnitSystem(length=un.pc, mass=un.Msun, time=un.Myr), 5 / 3)
    >>> float(cool._params[0])  # 1 / tau in 1/Myr
    500.0
    """

    def __init__(self, tau, **kwargs):
        self.tau = check_option(tau, "tau", "time")
        super().__init__(A=1.0 / self.tau, beta=1.0, alpha=0.0, **kwargs)

    def _coefficient(self, units, dim):
        return 1.0 / units.option_to_code(self.tau, "time", "tau")

    def _model(self):
        return "ConstantCoolingTime", {"tau": self.tau}


class KoyamaInutsuka2002(Cooling):
    """Heating and cooling of the atomic ISM (Koyama & Inutsuka 2002, ApJ 564, L97).

    rho du/dt = n Gamma - n^2 Lambda(T) with Gamma = 2e-26 erg/s and the fit of
    Vazquez-Semadeni et al. (2007, ApJ 657, 870, eqs. 4-5, which corrects a typo of the
    original)

        Lambda(T) / Gamma = 1e7 exp(-1.184e5 / (T + 1000)) + 1.4e-2 sqrt(T) exp(-92 / T) cm^3,

    n = rho / (mu m_H) and T = (gamma - 1) mu m_H u / k_B. Integrated with the substepping of
    :class:`Cooling`. Needs a physical unit system; rho is taken as a volume density
    (3D code units, M/L^3).

    Parameters
    ----------
    mu : float
        Mean molecular weight (1.27 for neutral atomic gas with helium).
    **kwargs
        Floor and time-step options of :class:`Cooling` (``T_floor`` uses this ``mu``).

    Examples
    --------
    >>> import astropy.units as un, numpy as np, gsph
    >>> cool = KoyamaInutsuka2002()
    >>> cool.setup(gsph.UnitSystem(length=un.pc, mass=un.Msun, time=un.Myr), 5 / 3)
    >>> cool.timestep(np.ones(1), np.ones(1), np.zeros((1, 0)), 0.0) > 0
    True
    """

    def __init__(self, mu=1.27, **kwargs):
        super().__init__(_ki_rate, mu=mu, **kwargs)

    def _rate_params(self, units, gamma, dim):
        ul, um, ut = _stiff.cgs_factors(units, "KoyamaInutsuka2002")
        uv2 = (ul / ut) ** 2
        return (self.mu, gamma, um / ul**3, uv2, ut / uv2)

    def _model(self):
        return "KoyamaInutsuka2002", {"mu": self.mu}


_MODELS = {"Cooling": Cooling, "PowerLaw": PowerLaw, "ConstantCoolingTime": ConstantCoolingTime,
           "KoyamaInutsuka2002": KoyamaInutsuka2002}


def cooling_from_config(cfg):
    """The cooling model described by ``cfg`` (from a model's ``config()``).

    A user rate is looked up by its 'module:qualname' and checked against its fingerprint
    (:func:`gsph.thermo._stiff.import_function`): only gsph's modules are ever imported.

    Examples
    --------
    >>> cooling_from_config(ConstantCoolingTime(tau=3.0, u_floor=0.1).config())
    ConstantCoolingTime(tau=3.0, u_floor=0.1)
    """
    return model_from_config(cfg, _MODELS, Cooling, "cooling")


def model_from_config(cfg, models, generic, what):
    """Rebuild a source-term model from ``cfg``: ``models`` maps the names in
    ``cfg["model"]`` to classes; the ``generic`` class takes a user rate, stored as
    "module:qualname" with its fingerprint "rate_sha256" and looked up here."""
    cfg = {k: option_from_config(v) for k, v in cfg.items()}
    try:
        cls = models[cfg.pop("model")]
    except KeyError:
        raise ValueError(f"unknown {what} model {cfg.get('model')!r}; choose one of "
                         f"{sorted(models)}") from None
    if cls is generic:
        cfg["rate"] = _stiff.import_function(str(cfg.get("rate")), cfg.pop("rate_sha256", None),
                                             what)
    return cls(**cfg)


def _finite(value, name):
    """``value`` as a finite float (a dimensionless Quantity included); TypeError for a
    Quantity with a dimension, a bool or a non-number."""
    if has_units(value):
        q = _astropy(value)
        if q.unit.physical_type != "dimensionless" or not q.isscalar:
            raise TypeError(f"{name} is a plain (dimensionless) number, got {value!r}")
        value = q.to_value(un.dimensionless_unscaled)
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    return value


def _positive(value, name, allow_zero=False):
    value = _finite(value, name)
    if value < 0.0 or (value == 0.0 and not allow_zero):
        raise ValueError(f"{name} must be {'>= 0' if allow_zero else '> 0'}, got {value}")
    return value
