"""Scene: particles + box + equation of state + the physics the problem asks for."""
import numpy as np

from .boundaries import Box
from .particles import Particles, _mean_molecular_weight

__all__ = ["Scene"]


class Scene:
    """A ready-to-run initial state.

    Parameters
    ----------
    particles : gsph.Particles
        The gas particles (code units).
    box : gsph.Box
        Domain and boundary kinds; its dimension must match the particles'.
    gamma : float
        Adiabatic index of the ideal-gas equation of state P = (gamma - 1) rho u.
    name : str
        Short problem name (for outputs and plots).
    reference : dict, optional
        How to compute the exact solution, e.g. ``{"kind": "riemann", "left": {...},
        "right": {...}, "x_interface": 0.0, "gamma": 1.4}`` for shock tubes.
    t_end : float or Quantity, optional
        The problem's customary end time (a bare number is in code units).
    mu : float, optional
        Mean molecular weight, for the snapshots' temperature (default: the particles'
        ``mu``; if both are given they must agree).

    Examples
    --------
    >>> import numpy as np
    >>> x = (np.arange(10) + 0.5) / 10
    >>> s = Scene(Particles(pos=x, mass=0.1, u=1.0), Box([0], [1], periodic=True), gamma=1.4)
    >>> s.dim
    1
    """

    def __init__(self, particles, box, gamma=5.0 / 3.0, name="custom", reference=None,
                 t_end=None, mu=None):
        if not isinstance(particles, Particles):
            raise TypeError(f"particles must be a gsph.Particles, got {type(particles).__name__}")
        if not isinstance(box, Box):
            raise TypeError(f"box must be a gsph.Box, got {type(box).__name__}")
        box = box.in_units(particles.units)
        if box.dim != particles.dim:
            raise ValueError(f"the box is {box.dim}D but the particles are {particles.dim}D")
        gamma = float(gamma)
        if not (np.isfinite(gamma) and gamma > 1.0):
            raise ValueError(f"gamma must be a number > 1, got {gamma!r}")
        pos = particles.arrays.pos
        if particles.gamma is not None and abs(particles.gamma - gamma) > 1e-12 * gamma:
            raise ValueError(f"the particles' temperatures were converted with gamma = "
                             f"{particles.gamma}, but the scene uses gamma = {gamma}")
        if mu is not None:
            mu = _mean_molecular_weight(mu, particles.units)
            if particles.mu is not None and mu != particles.mu:
                raise ValueError(f"the particles have mu = {particles.mu}, but the scene is "
                                 f"given mu = {mu}")
        inside = box.contains(pos)
        if not inside.all():
            i = int(np.flatnonzero(~inside)[0])
            raise ValueError(f"particle {i} at {pos[i, :box.dim].tolist()} lies outside "
                             f"the box {box.lo[:box.dim].tolist()}..{box.hi[:box.dim].tolist()}")
        self.particles = particles
        self.box = box
        self.gamma = gamma
        self.mu = particles.mu if mu is None else mu
        self.name = name
        self.reference = reference
        if t_end is not None and (hasattr(t_end, "unit") or hasattr(t_end, "units")):
            t_end = float(particles.units.to_code(t_end, "time", name="t_end"))
        self.t_end = t_end

    @property
    def dim(self):
        """Number of spatial dimensions."""
        return self.box.dim

    def __repr__(self):
        return f"Scene({self.name!r}, n={self.particles.n}, dim={self.dim}, gamma={self.gamma})"
