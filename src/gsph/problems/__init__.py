"""Ready-made scenes (dimensionless code units)."""
from .blasts import noh, sedov
from .shock_tube import shock_tube, sod

__all__ = ["noh", "sedov", "shock_tube", "sod"]
