"""Hydrodynamics schemes."""
from .godunov import Godunov

__all__ = ["Godunov"]
