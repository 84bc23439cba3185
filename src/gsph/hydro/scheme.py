"""What every hydro scheme shares: the smoothing-length rule, the kernel, the Courant
factor, and rebuilding from a config."""
import copy
import inspect
import math
import numbers

from ..kernels import KERNELS, Gaussian, WendlandC4

__all__ = ["Scheme", "C_SMOOTH_MAX", "SMOOTHING", "DEFAULT_KERNELS_3D"]

#: Largest rho* width factor (Inutsuka 2002 §4 uses 1-2).
C_SMOOTH_MAX = 2.0

#: Smoothing-length rules: "consistent", h_i rho*_i(h_i)^(1/d) = eta m_i^(1/d) solved at the
#: positions of every step (Newton iteration; Springel & Hernquist 2002, Price & Monaghan
#: 2007); "lagged", h of step n + 1 = eta (m / rho*)^(1/d) with rho* of step n (one
#: iteration per step, the rule before the consistent one; configs without the key).
SMOOTHING = ("consistent", "lagged")

#: The kernel a scheme given none takes in 3D, by scheme name (:meth:`Scheme.for_dimension`;
#: the Gaussian in 1D and 2D, and for the schemes not named): Wendland C4 for Godunov SPH,
#: which reaches the Gaussian's errors on Sedov 3D, the 3D simple wave, Noh 3D and the Sod
#: slab in 0.43-0.48 of its wall time (docs, "What accuracy costs": the 3D study).
DEFAULT_KERNELS_3D = {"godunov": WendlandC4}


def check_number(name, value, lo, hi, lo_open=True):
    """``value`` as a float; ValueError unless it is a finite real number (not a bool) in
    (lo, hi] (or [lo, hi] if not lo_open)."""
    ok = (isinstance(value, numbers.Real) and not isinstance(value, bool)
          and math.isfinite(value) and (value > lo if lo_open else value >= lo) and value <= hi)
    if not ok:
        bracket = "(" if lo_open else "["
        close = ")" if hi == math.inf else "]"
        raise ValueError(f"{name} must be a finite number in {bracket}{lo}, {hi}{close}, "
                         f"got {value!r}")
    return float(value)


def check_choice(name, value, choices):
    """``value`` if it is one of ``choices`` (str or None), else ValueError listing them."""
    if not (value is None or isinstance(value, str)) or value not in choices:
        raise ValueError(f"unknown {name} {value!r}; choose one of {list(choices)}")
    return value


class Scheme:
    """Base of :class:`gsph.hydro.Godunov` and :class:`gsph.hydro.StandardSPH`.

    Subclasses set ``name``, implement ``accelerations(pairs, state, dt, n_rows) ->
    (acc, work)``, ``needs_gradients`` and ``config()`` (a dict with ``scheme``, the
    options, and the common part :meth:`_kernel_config`), and call :meth:`_set_common`.
    """

    name = None
    #: Whether the pair force takes the grad-h (Omega) factors, so that the prepared
    #: fields must carry Omega (an option of :class:`gsph.hydro.Godunov`).
    grad_h = False

    def _set_common(self, cfl, eta, c_smooth, kernel, smoothing="consistent"):
        """cfl in (0, 1]; h = eta (m/rho*)^(1/d), rho* summed with width c_smooth h
        (c_smooth in (0, 2], I02's range; None: the kernel's default, sqrt2 for the
        Gaussian, 1 for a compact kernel; the neighbour reach is :attr:`reach_factor` h),
        solved each step by the rule ``smoothing`` (one of :data:`SMOOTHING`); the kernel,
        an instance of one of :data:`gsph.kernels.KERNELS` (None: the dimension's default,
        :meth:`for_dimension`; ``Gaussian()`` until a run resolves it)."""
        self.cfl = check_number("cfl", cfl, 0.0, 1.0)
        self.eta = check_number("eta", eta, 0.0, math.inf)
        self.smoothing = smoothing
        self.default_kernel = kernel is None
        self._c_smooth_given = c_smooth is not None
        kernel = Gaussian() if kernel is None else kernel
        if type(kernel) not in KERNELS.values():
            raise TypeError(f"kernel must be an instance of one of gsph.kernels."
                            f"{', '.join(cls.__name__ for cls in KERNELS.values())}, got "
                            f"{kernel!r} ({type(kernel).__name__})")
        self.kernel = kernel
        self.c_smooth = check_number("c_smooth", kernel.c_smooth if c_smooth is None
                                     else c_smooth, 0.0, C_SMOOTH_MAX)

    @property
    def smoothing(self):
        """The smoothing-length rule, one of :data:`SMOOTHING` ("consistent" by default)."""
        return self._smoothing

    @smoothing.setter
    def smoothing(self, value):
        self._smoothing = check_choice("smoothing", value, SMOOTHING)

    def for_dimension(self, dim):
        """The scheme as a run in ``dim`` dimensions uses it: itself where a kernel was
        given, else a copy with the dimension's default kernel (:data:`DEFAULT_KERNELS_3D`
        in 3D, the Gaussian otherwise) and, unless c_smooth was given, that kernel's
        c_smooth. ``default_kernel`` says whether a scheme's kernel is still left to the
        dimension (False on the copy).

        >>> from gsph.hydro import Godunov
        >>> Godunov().for_dimension(3).kernel
        WendlandC4()
        >>> Godunov().for_dimension(2).kernel
        Gaussian(q_max=3.0)
        """
        if not self.default_kernel:
            return self
        out = copy.copy(self)
        out.default_kernel = False
        kernel_cls = DEFAULT_KERNELS_3D.get(self.name, Gaussian) if dim == 3 else Gaussian
        out.kernel = kernel_cls()
        if not self._c_smooth_given:
            out.c_smooth = out.kernel.c_smooth
        return out

    def _kernel_config(self):
        """The part of ``config()`` every scheme shares: c_smooth, the kernel's name and
        q_max, and ``cut`` if a smooth Gaussian (so that the configs of sharp kernels stay
        as they were), and the ``smoothing`` rule. A kernel left to the dimension's default
        is written as kernel and q_max None (and c_smooth None unless given), so that the
        config rebuilds a scheme that resolves it again."""
        out = dict(c_smooth=self.c_smooth, kernel=self.kernel.name, q_max=self.kernel.q_max)
        if self.default_kernel:
            out.update(kernel=None, q_max=None)
            if not self._c_smooth_given:
                out["c_smooth"] = None
        elif isinstance(self.kernel, Gaussian) and self.kernel.smooth:
            out["cut"] = self.kernel.cut
        out["smoothing"] = self.smoothing
        return out

    @property
    def reach_factor(self):
        """Neighbour reach in units of h: the support q_max of the wider of Godunov's pair
        force kernel (width ``kernel.pair_width`` h: sqrt2 h for the Gaussian, h for a
        compact kernel) and rho*'s kernel (width c_smooth h)."""
        return self.kernel.q_max * max(self.kernel.pair_width, self.c_smooth)

    @classmethod
    def from_config(cls, cfg):
        """Inverse of ``config()``; ValueError naming any missing or unknown key. A config
        without ``smoothing`` (written before the consistent rule) gets "lagged", the rule
        it was run with, so that its checkpoints restart bit-exact."""
        valid = ["scheme"] + [k for k in inspect.signature(cls).parameters
                              if k not in ("kernel", "smoothing")] + ["kernel", "q_max"]
        missing = [k for k in valid if k not in cfg]
        # "cut": only a smooth kernel's; "smoothing": not in configs before it
        unknown = sorted(set(cfg) - set(valid) - {"cut", "smoothing"})
        if missing or unknown:
            wrong = [f"{what} {keys}" for what, keys in (("missing", missing),
                                                          ("unknown", unknown)) if keys]
            raise ValueError(f"bad {cls.name!r} scheme config ({'; '.join(wrong)}): it holds "
                             f"the keys {valid}; give gsph.hydro.{cls.__name__}(...).config() "
                             "or the scheme itself")
        kernel_cls = KERNELS.get(cfg["kernel"])
        if cfg["kernel"] is None and cfg["q_max"] is None and "cut" not in cfg:
            kernel = None  # the dimension's default
        elif kernel_cls is None:
            raise ValueError(f"kernel must be {' or '.join(map(repr, KERNELS))} (or None with "
                             f"q_max None: the dimension's default), got {cfg['kernel']!r}")
        elif kernel_cls is Gaussian:
            kernel = Gaussian(q_max=cfg["q_max"], cut=cfg.get("cut", "sharp"))
        elif cfg["q_max"] != kernel_cls.q_max or "cut" in cfg:
            raise ValueError(f"a {cfg['kernel']!r} kernel has q_max {kernel_cls.q_max!r} and "
                             f"no cut, got q_max {cfg['q_max']!r}"
                             + (f", cut {cfg['cut']!r}" if "cut" in cfg else ""))
        else:
            kernel = kernel_cls()
        opts = {k: cfg[k] for k in valid if k not in ("scheme", "kernel", "q_max", "cut")}
        scheme = cls(kernel=kernel, **opts)
        scheme.smoothing = cfg.get("smoothing", "lagged")
        return scheme
