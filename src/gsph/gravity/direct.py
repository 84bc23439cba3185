"""Direct summation of the Gaussian pair law: exact, O(N_targets N)."""
import math

import numpy as np
from numba import prange

from .._jit import hot_loop
from .pairwise import Solver, pair_factors

__all__ = ["Direct"]


@hot_loop
def _direct_sum(targets, pos, mass, h2, G, acc, phi, dphi_dh):
    """acc[t], phi[t], dphi_dh[t] of particle targets[t] summed over all j != targets[t]
    in index order."""
    n = pos.shape[0]
    for t in prange(targets.shape[0]):
        i = targets[t]
        xi, yi, zi, hi2 = pos[i, 0], pos[i, 1], pos[i, 2], h2[i]
        ax = 0.0
        ay = 0.0
        az = 0.0
        p = 0.0
        d = 0.0
        for j in range(n):
            if j == i:
                continue
            dx = xi - pos[j, 0]
            dy = yi - pos[j, 1]
            dz = zi - pos[j, 2]
            f, q, w = pair_factors(dx * dx + dy * dy + dz * dz, hi2 + h2[j])
            mf = mass[j] * f
            ax -= mf * dx
            ay -= mf * dy
            az -= mf * dz
            p -= mass[j] * q
            d += mass[j] * w
        acc[t, 0] = G * ax
        acc[t, 1] = G * ay
        acc[t, 2] = G * az
        phi[t] = G * p
        dphi_dh[t] = G * math.sqrt(hi2) * d


class Direct(Solver):
    """Exact self-gravity: the pair law of :mod:`gsph.gravity.pairwise` over all pairs.

    Costs N_targets x N pair evaluations; use it for small N and as the reference of
    :class:`gsph.gravity.Tree`.

    Parameters
    ----------
    G, softening : float, optional
        For :class:`gsph.Simulation` runs: G (None: the scene's) and a fixed softening
        width (None: the smoothing lengths); see :class:`gsph.gravity.pairwise.Solver`.
    dh_terms : bool
        With the adaptive softening, add the energy-conserving dh/dx force terms
        (:mod:`gsph.gravity.softening`); default False.
    softening_min : float or Quantity, optional
        A floor under the adaptive softening (see :class:`gsph.gravity.pairwise.Solver`).

    Examples
    --------
    >>> import numpy as np
    >>> pos = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    >>> acc = Direct().accelerations(pos, 1.0, 0.01)
    >>> acc[:, 0].tolist()
    [1.0, -1.0]
    >>> Direct.from_config(Direct().config())
    Direct()
    """

    kind = "direct"

    def _options(self):
        return {}

    def _sum(self, pos, mass, h2, G, targets):
        acc = np.empty((targets.shape[0], 3))
        phi = np.empty(targets.shape[0])
        dphi_dh = np.empty(targets.shape[0])
        _direct_sum(targets.shape[0] * pos.shape[0], targets, pos, mass, h2, G, acc, phi,
                    dphi_dh)
        return acc, phi, dphi_dh
