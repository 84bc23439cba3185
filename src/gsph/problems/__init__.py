"""Ready-made scenes (dimensionless code units)."""
from .shock_tube import shock_tube, sod

__all__ = ["shock_tube", "sod"]
