"""Per-particle source terms applied after the hydro update: cooling and chemistry.

Rates are plain ``@numba.njit`` functions in code units; built-in models cover constant
cooling time, power laws, the ISM function of Koyama & Inutsuka (2002) and hydrogen
collisional ionisation/recombination. A failed step (a rate that raises or is not finite,
a particle cooled to u = 0 without a floor) raises :class:`SourceTermError`.
"""
from .chemistry import HydrogenIonisation, Network, chemistry_from_config
from .cooling import (ConstantCoolingTime, Cooling, KoyamaInutsuka2002, PowerLaw,
                      SourceTermError, cooling_from_config)

__all__ = ["Cooling", "ConstantCoolingTime", "PowerLaw", "KoyamaInutsuka2002",
           "cooling_from_config", "Network", "HydrogenIonisation", "chemistry_from_config",
           "SourceTermError"]
