"""Rate hooks and the stiff per-particle integrator shared by cooling and chemistry.

A rate is a plain ``@numba.njit`` function. It is compiled once more as a C callback of a
fixed signature (:func:`compile_hook`), so the integrator and the particle loops take it as
a first-class function argument of one Numba type: they compile and cache once for every
hook, and a hook defined anywhere (a script, a test file) runs without recompiling them.

The integrator advances a small state vector ``y`` (``ln(u/u0)`` for cooling, abundances
for chemistry) over ``dt`` in substeps. Each substep of length h is Richardson-extrapolated
backward Euler: one step of h (y_a) and two of h/2 (y_b) give y = 2 y_b - y_a (second
order, L-stable: R(z) = 2/(1-z/2)^2 - 1/(1-z) -> 0 as z -> -inf) and the error estimate
|y_b - y_a|. The implicit equations are solved by Newton's method with a finite-difference
Jacobian. A substep is accepted when the error is below ``atol + rtol |y|`` and the change
of every component is below ``dy_max``; the result is clipped to [lo, hi], and where lo
is a hard end (cooling without a floor: u has reached 0) the integration stops there.

Failures are never silent: a user rate runs inside ``try``/``except`` (an exception
becomes NaN), and the first non-finite rate ends the integration of that particle with
:data:`BAD_RATE`, which the particle loops report and Python raises as
:class:`SourceTermError`. A checkpoint's rate is re-imported only from gsph or from a
module already imported, and only when its code matches the stored fingerprint.
"""
import hashlib
import importlib
import math
import os
import sys
import types as pytypes

import numba
import numpy as np
from numba import types

__all__ = ["COOLING_SIG", "NETWORK_SIG", "SourceTermError", "compile_hook", "hook_name",
           "function_ref", "fingerprint", "import_function", "cgs_factors", "integrate",
           "no_cooling", "no_network", "COOLING", "NETWORK", "TOO_MANY_SUBSTEPS", "BAD_RATE",
           "U_MIN"]

#: rate(rho, u, abundances, t, params) -> du/dt
COOLING_SIG = types.float64(types.float64, types.float64, types.float64[::1], types.float64,
                            types.float64[::1])
#: rate(rho, u, abundances, t, params, out): fills d(abundances)/dt in out
NETWORK_SIG = types.void(types.float64, types.float64, types.float64[::1], types.float64,
                         types.float64[::1], types.float64[::1])
COOLING = 0
NETWORK = 1
MAX_NEWTON = 30
#: What :func:`integrate` returns instead of a substep count: more than ``max_steps``
#: substeps were needed; the rate raised or was not finite.
TOO_MANY_SUBSTEPS = -1
BAD_RATE = -2
#: The smallest u a cooling rate is evaluated at and cooling may leave; less is u = 0.
#: Well above the smallest float64, so that rate / u stays finite for any usual rate.
U_MIN = 1e-150
_HOOKS = {}


class SourceTermError(RuntimeError):
    """A cooling or chemistry step failed: its rate raised or was not finite, a particle
    lost all its energy, or the substeps did not suffice."""


def _guarded(rate, sig):
    """A function calling ``rate`` with signature ``sig`` that turns an exception raised
    inside it into a NaN rate (Numba's ``try``/``except``, which catches ``Exception``)."""
    if sig == COOLING_SIG:
        def guarded(rho, u, abundances, t, params):
            try:
                r = rate(rho, u, abundances, t, params)
            except Exception:
                r = math.nan
            return r
    else:
        def guarded(rho, u, abundances, t, params, out):
            try:
                rate(rho, u, abundances, t, params, out)
            except Exception:
                out[:] = math.nan
    return guarded


def compile_hook(rate, sig, what):
    """``rate`` (an ``@numba.njit`` function) as a Numba C callback of signature ``sig``.

    Built-in rates (defined in gsph) are compiled as they are and cached on disk; a user
    rate is compiled once per process inside a guard that turns its exceptions into NaN
    (:func:`_guarded`). Raises TypeError with the expected signature when ``rate`` does
    not fit.
    """
    if not callable(rate):
        raise TypeError(f"{what} rate must be a @numba.njit function, got {rate!r}")
    if not numba.extending.is_jitted(rate):
        raise TypeError(f"{what} rate {getattr(rate, '__qualname__', rate)!r} is not a Numba "
                        "function: decorate it with @numba.njit")
    key = (rate.py_func, str(sig))
    if key not in _HOOKS:
        builtin = os.path.dirname(rate.py_func.__code__.co_filename) == os.path.dirname(__file__)
        try:
            _HOOKS[key] = (numba.cfunc(sig, cache=True)(rate.py_func) if builtin
                           else numba.cfunc(sig)(_guarded(rate, sig)))
        except (numba.core.errors.TypingError, TypeError) as err:
            raise TypeError(f"{what} rate {rate.py_func.__qualname__!r} does not compile for "
                            f"the signature {sig}: {err}") from None
    return _HOOKS[key]


def hook_name(func):
    """'module:qualname' of a function (for messages)."""
    func = getattr(func, "py_func", func)
    return f"{func.__module__}:{func.__qualname__}"


def function_ref(func):
    """'module:qualname' of a module-level function (for configs)."""
    func = getattr(func, "py_func", func)
    if "<locals>" in func.__qualname__:
        raise ValueError(f"rate {func.__qualname__!r} is defined inside a function and cannot "
                         "be stored in a config; define it at module level")
    return hook_name(func)


def fingerprint(func):
    """sha256 of what Numba compiles for ``func``: the bytecode, constants and names of
    its code, and the same of the functions, constants and arrays it reads from its
    globals (Numba freezes those), so a config can tell whether a re-imported rate is the
    one it was written with."""
    digest = hashlib.sha256()
    _digest_function(getattr(func, "py_func", func), digest, set())
    return digest.hexdigest()


_SCALARS = (bool, int, float, complex, str, bytes)


def _digest_function(func, digest, seen):
    seen.add(func)
    for name in _digest_code(func.__code__, digest):
        value = func.__globals__.get(name)
        value = getattr(value, "py_func", value)
        if isinstance(value, pytypes.FunctionType):
            if value not in seen:
                _digest_function(value, digest, seen)
        elif isinstance(value, np.ndarray):
            digest.update(f"{name}={value.dtype}{value.shape}".encode() + value.tobytes())
        elif isinstance(value, _SCALARS) or (isinstance(value, tuple)
                                             and all(isinstance(v, _SCALARS) for v in value)):
            digest.update(f"{name}={value!r}".encode())


def _digest_code(code, digest):
    """Feed a code object (and the code objects among its constants) to ``digest``;
    returns the global and attribute names it uses."""
    digest.update(code.co_code)
    names = list(code.co_names)
    digest.update(repr(names).encode())
    for const in code.co_consts:
        if isinstance(const, pytypes.CodeType):
            names += _digest_code(const, digest)
        elif isinstance(const, frozenset):
            digest.update(repr(sorted(map(repr, const))).encode())
        else:
            digest.update(repr(const).encode())
    return names


def import_function(ref, sha256, what):
    """Inverse of :func:`function_ref` for a config, with ``sha256`` its
    :func:`fingerprint`. Nothing is imported but gsph's own modules: a rate from any other
    module is looked up only where that module is already imported (``__main__``, a
    module of the user's), so a config never runs code; and it must match ``sha256``.
    Raises ValueError otherwise, saying to pass the model to ``Simulation.restart``."""
    module, _, qualname = ref.partition(":")
    explicit = f"pass {what}= (the model with its rate) to Simulation.restart"
    if module != "gsph" and not module.startswith("gsph.") and module not in sys.modules:
        raise ValueError(f"{what} rate {ref!r} is in module {module!r}, which is not "
                         f"imported, and a config never imports code: {explicit}, or import "
                         f"that module first")
    try:
        obj = importlib.import_module(module)
        for part in qualname.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError, TypeError, ValueError) as err:
        raise ValueError(f"cannot re-import {what} rate {ref!r} ({err}): {explicit}") from None
    if not numba.extending.is_jitted(obj):
        raise ValueError(f"{what} rate {ref!r} is {obj!r}, not a @numba.njit function: "
                         f"{explicit}")
    if sha256 is None:
        raise ValueError(f"the config records no fingerprint of {what} rate {ref!r}, so the "
                         f"function found under that name cannot be checked: {explicit}")
    if fingerprint(obj) != sha256:
        raise ValueError(f"{what} rate {ref!r} is not the function the config was written "
                         f"with (its code or constants differ, or another Python version "
                         f"compiled it): {explicit}")
    return obj


def cgs_factors(units, what):
    """(U_L, U_M, U_t) of ``units`` as floats in cm, g, s; error for a dimensionless system."""
    if units.dimensionless:
        raise ValueError(f"{what} uses cgs rate coefficients and needs a physical unit system: "
                         "give the particles units=gsph.UnitSystem(length=..., mass=..., time=...)")
    return tuple(float(getattr(q, "value", q)) for q in units.cgs_factors())


@numba.njit(cache=True)
def _rhs(kind, crate, nrate, y, out, rho, u0, ab, full, fout, t, params, closure):
    """dy/dt: d ln(u)/dt for cooling (the rate sees u >= U_MIN), the solved species' rates
    for a network; False where the rate is not finite."""
    if kind == COOLING:
        u = max(u0 * math.exp(y[0]), U_MIN)
        r = crate(rho, u, ab, t, params)
        out[0] = r / u
        return math.isfinite(r)
    j = 0
    s = 0.0
    for k in range(full.shape[0]):
        if k != closure:
            full[k] = y[j]
            s += y[j]
            j += 1
    if closure >= 0:
        full[closure] = 1.0 - s
    nrate(rho, u0, full, t, params, fout)
    finite = True
    j = 0
    for k in range(full.shape[0]):
        if k != closure:
            out[j] = fout[k]
            finite = finite and math.isfinite(fout[k])
            j += 1
    return finite


@numba.njit(cache=True)
def _solve(a, b):
    """Solve a x = b in place (x in b) by Gaussian elimination with partial pivoting;
    False if a is singular."""
    n = b.shape[0]
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(a[r, c]) > abs(a[p, c]):
                p = r
        if a[p, c] == 0.0:
            return False
        if p != c:
            for k in range(n):
                a[c, k], a[p, k] = a[p, k], a[c, k]
            b[c], b[p] = b[p], b[c]
        for r in range(c + 1, n):
            f = a[r, c] / a[c, c]
            for k in range(c, n):
                a[r, k] -= f * a[c, k]
            b[r] -= f * b[c]
    for c in range(n - 1, -1, -1):
        s = b[c]
        for k in range(c + 1, n):
            s -= a[c, k] * b[k]
        b[c] = s / a[c, c]
    return True


@numba.njit(cache=True)
def _backward_euler(kind, crate, nrate, y0, h, y, rho, u0, ab, t1, params, closure, atol, rtol,
                    dy_max, work, jac, full, fout):
    """Solve y = y0 + h f(y, t1) by Newton's method (finite-difference Jacobian), starting
    from y = y0; 0 when it converges, 1 when not, BAD_RATE for a non-finite rate."""
    n = y0.shape[0]
    f = work[0]
    f2 = work[1]
    dy = work[2]
    for k in range(n):
        y[k] = y0[k]
    for _ in range(MAX_NEWTON):
        if not _rhs(kind, crate, nrate, y, f, rho, u0, ab, full, fout, t1, params, closure):
            return BAD_RATE
        for c in range(n):
            d = 1.5e-8 * max(abs(y[c]), atol / rtol if rtol > 0.0 else 1.0)
            yc = y[c]
            y[c] = yc + d
            finite = _rhs(kind, crate, nrate, y, f2, rho, u0, ab, full, fout, t1, params,
                          closure)
            y[c] = yc
            if not finite:
                return BAD_RATE
            for r in range(n):
                jac[r, c] = -h * (f2[r] - f[r]) / d
            jac[c, c] += 1.0
        big = 0.0
        for k in range(n):
            dy[k] = y0[k] + h * f[k] - y[k]
            if not math.isfinite(dy[k]):
                return 1
        if not _solve(jac, dy):
            return 1
        for k in range(n):
            big = max(big, abs(dy[k]))
        scale = 1.0 if big <= 2.0 * dy_max else 2.0 * dy_max / big
        done = True
        for k in range(n):
            y[k] += scale * dy[k]
            if abs(dy[k]) > 1e-3 * (atol + rtol * abs(y[k])):
                done = False
        if done:
            return 0
    return 1


@numba.njit(cache=True)
def integrate(kind, crate, nrate, y, lo, hi, rho, u0, ab, t, dt, params, closure, atol, rtol,
              dy_max, max_steps, n_full, stop_at_lo):
    """Advance ``y`` in place from t to t + dt, or with ``stop_at_lo`` until a component
    reaches ``lo`` (module docstring); returns the number of substeps tried,
    TOO_MANY_SUBSTEPS when ``max_steps`` did not suffice, or BAD_RATE at the first
    non-finite rate."""
    n = y.shape[0]
    work = np.empty((8, n))
    jac = np.empty((n, n))
    full = np.empty(n_full)
    fout = np.empty(n_full)
    ya = work[3]
    ym = work[4]
    yb = work[5]
    ynew = work[6]
    f0 = work[7]
    if not _rhs(kind, crate, nrate, y, f0, rho, u0, ab, full, fout, t, params, closure):
        return BAD_RATE
    h = dt
    for k in range(n):
        if f0[k] != 0.0:
            h = min(h, dy_max / abs(f0[k]))
    elapsed = 0.0
    tries = 0
    while elapsed < dt:
        if tries >= max_steps:
            return TOO_MANY_SUBSTEPS
        tries += 1
        last = h >= dt - elapsed
        if last:
            h = dt - elapsed
        ts = t + elapsed
        st = _backward_euler(kind, crate, nrate, y, h, ya, rho, u0, ab, ts + h, params, closure,
                             atol, rtol, dy_max, work, jac, full, fout)
        if st == 0:
            st = _backward_euler(kind, crate, nrate, y, 0.5 * h, ym, rho, u0, ab, ts + 0.5 * h,
                                 params, closure, atol, rtol, dy_max, work, jac, full, fout)
        if st == 0:
            st = _backward_euler(kind, crate, nrate, ym, 0.5 * h, yb, rho, u0, ab, ts + h,
                                 params, closure, atol, rtol, dy_max, work, jac, full, fout)
        if st == BAD_RATE:
            return BAD_RATE
        if st != 0:
            h *= 0.25
            continue
        err = 0.0
        change = 0.0
        for k in range(n):
            err = max(err, abs(yb[k] - ya[k]) / (atol + rtol * abs(yb[k])))
            ynew[k] = min(max(2.0 * yb[k] - ya[k], lo), hi)
            change = max(change, abs(ynew[k] - y[k]))
        grow = min(5.0, 0.9 / math.sqrt(max(err, 1e-12)), 0.9 * dy_max / max(change, 1e-300))
        if err > 1.0 or change > dy_max:
            h *= max(0.1, grow)
            continue
        stop = False
        for k in range(n):
            y[k] = ynew[k]
            stop = stop or (stop_at_lo and y[k] <= lo)
        if stop:
            return tries
        elapsed = dt if last else elapsed + h
        h *= max(0.2, grow)
    return tries


@numba.njit(cache=True)
def _no_cooling(rho, u, abundances, t, params):
    """Placeholder cooling rate passed where only a network rate is used."""
    return 0.0


@numba.njit(cache=True)
def _no_network(rho, u, abundances, t, params, out):
    """Placeholder network rate passed where only a cooling rate is used."""
    out[:] = 0.0


def no_cooling():
    """The placeholder cooling hook."""
    return compile_hook(_no_cooling, COOLING_SIG, "placeholder")


def no_network():
    """The placeholder network hook."""
    return compile_hook(_no_network, NETWORK_SIG, "placeholder")
