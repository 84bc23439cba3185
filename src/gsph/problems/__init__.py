"""Ready-made scenes (dimensionless code units, except :func:`cloud`'s physical ones) and
glass initial conditions (:mod:`gsph.problems.glass`)."""
from .blasts import gresho, noh, sedov
from .glass import cut_sphere, glass, glass_quality, glass_sphere, stretch
from .gravity import cloud, evrard, plummer
from .instabilities import kelvin_helmholtz
from .riemann2d import riemann_2d
from .shock_tube import (cold_collision, i02_extreme, lax, leblanc, pressure_ratio,
                         shock_tube, sod, toro123, woodward_colella)
from .waves import simple_wave

__all__ = ["cloud", "cold_collision", "cut_sphere", "evrard", "glass", "glass_quality",
           "glass_sphere", "gresho", "i02_extreme", "kelvin_helmholtz", "lax", "leblanc",
           "noh", "plummer", "pressure_ratio", "riemann_2d", "sedov", "shock_tube",
           "simple_wave", "sod", "stretch", "toro123", "woodward_colella"]
