"""Analytic reference solutions for validation problems."""
from .kelvin_helmholtz import kh_growth_rate, kh_sharp_growth_rate, shear_layer_phase_speed
from .noh import noh
from .riemann import riemann
from .sedov import sedov, sedov_xi0
from .simple_wave import simple_wave

__all__ = ["kh_growth_rate", "kh_sharp_growth_rate", "noh", "riemann", "sedov", "sedov_xi0", "shear_layer_phase_speed", "simple_wave"]
