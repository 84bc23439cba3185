"""Per-particle chemical networks: abundances advanced implicitly over a time step
(operator split, after the hydro update).

:class:`Network` takes any ``@numba.njit`` rate ``rate(rho, u, abundances, t, params, out)``
filling d(abundances)/dt (code units) and integrates it with the stiff-safe substepping of
``gsph.thermo._stiff`` (error-controlled backward Euler, abundances clipped to [0, 1]).
:class:`HydrogenIonisation` is a built-in two-species network. Chemistry leaves u unchanged
(no ionisation cooling).
"""
import math

import numba
import numpy as np
from numba import prange

from .._jit import hot_loop
from ..units import kelvin
from . import _stiff
from .cooling import K_B, M_H, SourceTerm, _check_arrays, _positive, model_from_config

__all__ = ["Network", "HydrogenIonisation", "chemistry_from_config"]

#: Hydrogen ionisation temperature (K): 13.6 eV / k_B.
T_HI = 157807.0


@hot_loop
def _react(crate, nrate, rho, u, ab, t, dt, params, closure, atol, rtol, max_steps, status):
    """Advance ab[i] in place for every particle; status[i] = substeps, or
    TOO_MANY_SUBSTEPS or BAD_RATE where it failed (``crate`` is the placeholder cooling
    hook the shared integrator takes)."""
    ns = ab.shape[1]
    for i in prange(u.shape[0]):
        y = np.empty(ns - 1 if closure >= 0 else ns)
        j = 0
        for k in range(ns):
            if k != closure:
                y[j] = ab[i, k]
                j += 1
        status[i] = _stiff.integrate(_stiff.NETWORK, crate, nrate, y, 0.0, 1.0, rho[i], u[i],
                                     ab[i], t, dt, params, closure, atol, rtol, 0.2, max_steps,
                                     ns, False)
        j = 0
        s = 0.0
        for k in range(ns):
            if k != closure:
                ab[i, k] = y[j]
                s += y[j]
                j += 1
        if closure >= 0:
            ab[i, closure] = min(max(1.0 - s, 0.0), 1.0)


@numba.njit(cache=True)
def _k_ci(temp):
    """Collisional ionisation rate of HI (cm^3/s), Cen (1992, ApJS 78, 341, Table 3)."""
    return 5.85e-11 * math.sqrt(temp) * math.exp(-157809.1 / temp) / (1.0 + math.sqrt(temp / 1e5))


@numba.njit(cache=True)
def _alpha_b(temp):
    """Case-B recombination rate of HII (cm^3/s), Hui & Gnedin (1997, MNRAS 292, 27, Appendix A):
    2.753e-14 lam^1.5 / (1 + (lam/2.740)^0.407)^2.242, lam = 2 T_HI / T."""
    lam = 2.0 * T_HI / temp
    return 2.753e-14 * lam**1.5 / (1.0 + (lam / 2.740) ** 0.407) ** 2.242


@numba.njit(cache=True)
def _temperature(u, x, params):
    """T (K) from u (code units) and x = n_HII / n_H: T = (gamma-1) m_H u / ((1+x) k_B) for
    pure hydrogen (mu = 1/(1+x)), or the fixed temperature params[3] when > 0."""
    if params[3] > 0.0:
        return params[3]
    return params[1] * u / (1.0 + x)


@numba.njit(cache=True)
def _hydrogen_rate(rho, u, abundances, t, params, out):
    """dx/dt = n_e [k_ci(T) (1-x) - alpha_B(T) x], n_e = max(x, x_e_min) n_H (code units).

    params = (n_H per code density in cm^-3, T per code u for mu = 1, code time in s,
    fixed T or 0, x_e_min).
    """
    x = abundances[1]
    temp = _temperature(u, x, params)
    n_e = max(x, params[4]) * params[0] * rho
    r = n_e * (_k_ci(temp) * (1.0 - x) - _alpha_b(temp) * x) * params[2]
    out[0] = -r
    out[1] = r


@numba.njit(cache=True)
def _x_eq(u, params):
    """Equilibrium x = k_ci / (k_ci + alpha_B) at T(u, x), by bisection in x (T depends on
    x through mu unless T is fixed)."""
    lo = 0.0
    hi = 1.0
    for _ in range(200):
        x = 0.5 * (lo + hi)
        temp = _temperature(u, x, params)
        k = _k_ci(temp)
        g = x - k / (k + _alpha_b(temp))
        if g > 0.0:
            hi = x
        else:
            lo = x
        if hi - lo <= 1e-17:
            break
    return 0.5 * (lo + hi)


@hot_loop
def _equilibria(u, params, out):
    """out[i] = (1 - x_eq, x_eq) for every particle."""
    for i in prange(u.shape[0]):
        x = _x_eq(u[i], params)
        out[i, 1] = x
        out[i, 0] = 1.0 - x


class Network(SourceTerm):
    """A user chemical network integrated implicitly per particle (code units).

    Parameters
    ----------
    species : sequence of str
        Species names (per-particle fields), e.g. ``("HI", "HII")``.
    rate : numba.njit function
        ``rate(rho, u, abundances, t, params, out)``: fills ``out`` (1D float64, one entry
        per species) with d(abundances)/dt at fixed rho and u, code units.
    params : sequence of float
        Passed to ``rate`` as a float64 array.
    initial : sequence of float, optional
        Abundances of :meth:`initial`; default all in the first species.
    closure : str, optional
        A species not integrated but set to 1 minus the sum of the others after each call
        (a conserved element fraction); its entry of ``out`` is ignored.
    rtol, atol : float
        Relative and absolute error tolerance of one substep.
    max_substeps : int
        Substeps allowed per particle and call; more raise RuntimeError.

    Notes
    -----
    :meth:`apply` uses Richardson-extrapolated backward Euler substeps with error control
    and at most 0.2 change of an abundance per substep (stiff-safe for dt >> 1/rate);
    abundances are clipped to [0, 1] after every substep.

    Examples
    --------
    >>> import numba, numpy as np, gsph
    >>> @numba.njit
    ... def decay(rho, u, abundances, t, params, out):
    ...     out[0] = -params[0] * abundances[0]
    ...     out[1] = params[0] * abundances[0]
    >>> net = Network(("A", "B"), decay, params=(1.0,))
    >>> net.setup(gsph.UnitSystem(), 5 / 3)
    >>> ab = net.initial(np.ones(2), np.ones(2))
    >>> net.apply(np.ones(2), np.ones(2), ab, 0.0, 1.0)
    >>> bool(np.allclose(ab[:, 0], np.exp(-1.0), rtol=1e-4))
    True
    """

    name = "chemistry"

    def __init__(self, species, rate, params=(), initial=None, closure=None, rtol=1e-6,
                 atol=1e-12, max_substeps=100000):
        self.species = tuple(str(s) for s in species)
        if not self.species or len(set(self.species)) != len(self.species):
            raise ValueError(f"species must be distinct names, got {species!r}")
        self._init_hook(rate, _stiff.NETWORK_SIG, "chemistry", params, rtol, max_substeps)
        init = np.zeros(len(self.species))
        init[0] = 1.0
        if initial is not None:
            init = np.array(initial, dtype=np.float64)
            if init.shape != (len(self.species),) or np.any(init < 0) or np.any(init > 1):
                raise ValueError(f"initial must be {len(self.species)} abundances in [0, 1]")
        self._initial = init
        if closure is not None and closure not in self.species:
            raise ValueError(f"closure {closure!r} is not one of the species {self.species}")
        self.closure = closure
        self.atol = _positive(atol, "atol")

    def setup(self, units, gamma, dim=3):
        """Bind to a unit system (:class:`gsph.UnitSystem`), adiabatic index and the
        dimension of the density (:class:`gsph.Simulation` calls it at start-up)."""
        self._bind(units, gamma, dim)

    def initial(self, rho, u):
        """A default initial state, (N, n_species) float64."""
        return np.tile(self._initial, (np.shape(u)[0], 1))

    def equilibrium(self, rho, u):
        """The analytic equilibrium abundances, (N, n_species) float64."""
        raise NotImplementedError(f"{self!r} has no analytic equilibrium")

    def apply(self, rho, u, abundances, t, dt):
        """Advance ``abundances`` (N, n_species) in place from t to t + dt (code units).

        Raises :class:`gsph.thermo.SourceTermError` (a RuntimeError), leaving the
        abundances unchanged, naming the first particle where the rate raised or was not
        finite or that needed more than ``max_substeps`` substeps.
        """
        self._ready()
        _check_arrays(rho, u, abundances)
        if abundances.shape[1] != len(self.species):
            raise ValueError(f"abundances must have {len(self.species)} columns "
                             f"{self.species}, got {abundances.shape[1]}")
        if not (np.all(abundances >= 0.0) and np.all(abundances <= 1.0)):
            raise ValueError("abundances must lie in [0, 1]")
        dt = _positive(dt, "dt", allow_zero=True)
        closure = -1 if self.closure is None else self.species.index(self.closure)
        new = abundances.copy()
        status = np.empty(u.shape[0], dtype=np.int64)
        _react(u.shape[0], _stiff.no_cooling(), self._hook, rho, u, new, float(t), dt,
               self._params, closure, self.atol, self.rtol, self.max_substeps, status)
        self.substeps = self._raise_failed(status, rho, u)
        abundances[:] = new

    def _model(self):
        """Model name and its own arguments (config and repr)."""
        return "Network", {"species": list(self.species), "rate": _stiff.hook_name(self.rate),
                           "params": list(self.params), "initial": self._initial.tolist(),
                           "closure": self.closure}

    def config(self):
        """Plain dict describing this network (for checkpoints); see
        :func:`chemistry_from_config`."""
        return self._config(rtol=self.rtol, atol=self.atol, max_substeps=self.max_substeps)

    def __repr__(self):
        model, kwargs = self._model()
        return f"{model}({', '.join(f'{k}={v!r}' for k, v in kwargs.items())})"


class HydrogenIonisation(Network):
    """Collisional ionisation and case-B recombination of pure hydrogen.

    Species ("HI", "HII") with x = n_HII / n_H and

        dx/dt = n_e k_ci(T) (1 - x) - n_e alpha_B(T) x,   n_e = max(x, x_e_min) n_H,

    k_ci from Cen (1992, ApJS 78, 341), alpha_B from Hui & Gnedin (1997, MNRAS 292, 27);
    n_H = rho / m_H. HII is integrated and HI = 1 - HII. Without other electron sources
    x = 0 would be a fixed point; the electron floor x_e_min (trace ionisation, default
    1e-8) removes it and leaves the equilibrium x_eq = k_ci / (k_ci + alpha_B) unchanged.
    T = (gamma - 1) mu m_H u / k_B with mu = 1 / (1 + x), evaluated at the x being solved
    for (so the implicit solve is consistent), unless ``temperature`` fixes T (isothermal
    option). u itself is never changed (no ionisation cooling). Needs a physical unit system.

    Parameters
    ----------
    temperature : float or Quantity, optional
        Fixed temperature for the rates instead of T(u, x): a Quantity (``2e4 * u.K``) or
        a number in K.
    x_e_min : float
        Electron fraction floor in n_e.
    rtol, atol, max_substeps
        As for :class:`Network`.

    Examples
    --------
    >>> import astropy.units as un, numpy as np, gsph
    >>> net = HydrogenIonisation(temperature=2e4)
    >>> net.setup(gsph.UnitSystem(length=un.pc, mass=un.Msun, time=un.Myr), 5 / 3)
    >>> ab = net.initial(np.ones(1), np.ones(1))  # the equilibrium
    >>> print(f"{ab[0, 1]:.3f}")
    0.937
    """

    def __init__(self, temperature=None, x_e_min=1e-8, rtol=1e-6, atol=1e-12,
                 max_substeps=100000):
        self.temperature = None if temperature is None else kelvin(temperature, "temperature")
        self.x_e_min = _positive(x_e_min, "x_e_min")
        super().__init__(("HI", "HII"), _hydrogen_rate, closure="HI", rtol=rtol, atol=atol,
                         max_substeps=max_substeps)

    def _rate_params(self, units, gamma, dim):
        ul, um, ut = _stiff.cgs_factors(units, "HydrogenIonisation")
        t_per_u = (gamma - 1.0) * M_H * (ul / ut) ** 2 / K_B
        return (um / ul**3 / M_H, t_per_u, ut, self.temperature or 0.0, self.x_e_min)

    def initial(self, rho, u):
        """The equilibrium state (:meth:`equilibrium`)."""
        return self.equilibrium(rho, u)

    def equilibrium(self, rho, u):
        """(1 - x_eq, x_eq) per particle, x_eq = k_ci / (k_ci + alpha_B) at T(u, x_eq)."""
        self._ready()
        u = np.ascontiguousarray(u, dtype=np.float64)
        if not (u.ndim == 1 and np.all(np.isfinite(u)) and np.all(u > 0.0)):
            raise ValueError("u must be a 1D array of finite positive values")
        out = np.empty((u.shape[0], 2))
        _equilibria(u.shape[0], u, self._params, out)
        return out

    def _model(self):
        return "HydrogenIonisation", {"temperature": self.temperature, "x_e_min": self.x_e_min}


_MODELS = {"Network": Network, "HydrogenIonisation": HydrogenIonisation}


def chemistry_from_config(cfg):
    """The network described by ``cfg`` (from a network's ``config()``); a user rate is
    looked up as by :func:`gsph.thermo.cooling_from_config`.

    Examples
    --------
    >>> chemistry_from_config(HydrogenIonisation(temperature=1e4).config())
    HydrogenIonisation(temperature=10000.0, x_e_min=1e-08)
    """
    return model_from_config(cfg, _MODELS, Network, "chemistry")
