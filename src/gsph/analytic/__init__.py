"""Analytic reference solutions for validation problems."""
from .riemann import riemann

__all__ = ["riemann"]
