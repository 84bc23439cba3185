"""Smooth flows with known solutions, for convergence studies."""
import numpy as np

from ..boundaries import Box
from ..particles import Particles
from ..scene import Scene

__all__ = ["simple_wave"]


def simple_wave(n=64, amplitude=1e-2, gamma=5.0 / 3.0, rho0=1.0, t_end=1.0, dim=1):
    """A right-moving simple wave, v = A sin(2 pi x) at t = 0, in the periodic tube [0, 1]
    (one wavelength, sound speed 1) with ``n`` equal-mass particles; for ``dim`` 2 or 3 the
    same plane wave along x in the periodic box [0, 1]^dim, each particle of the tube
    repeated on an n^(dim-1) lattice across it (n^dim particles).

    The exact solution is :func:`gsph.analytic.simple_wave` (by characteristics, no
    linearisation); with the default A = 0.01 the wave would break at t = 12, so at
    ``t_end = 1`` (one crossing) it is smooth and its error measures a scheme's order.
    Particles sit at equal steps of the enclosed mass (inverted from a fine quadrature of
    rho), with v and u from the exact solution.

    Examples
    --------
    >>> scene = simple_wave(n=32)
    >>> scene.particles.n, scene.reference["kind"]
    (32, 'simple_wave')
    """
    from ..analytic import simple_wave as exact

    n = int(n)
    if n < 8:
        raise ValueError(f"n must be at least 8, got {n}")
    if not (0 < amplitude < 0.2 and rho0 > 0 and gamma > 1):
        raise ValueError("need 0 < amplitude < 0.2, rho0 > 0 and gamma > 1")
    fine = np.linspace(0.0, 1.0, 2**16 + 1)
    rho = exact(fine, 0.0, amplitude, gamma, rho0)["rho"]
    mass = np.concatenate([[0.0], np.cumsum(0.5 * (rho[1:] + rho[:-1]) * np.diff(fine))])
    if dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")
    x = np.interp((np.arange(n) + 0.5) / n * mass[-1], mass, fine)
    s = exact(x, 0.0, amplitude, gamma, rho0)
    across = (np.arange(n) + 0.5) / n
    grid = np.meshgrid(x, *([across] * (dim - 1)), indexing="ij")
    pos = np.stack(grid, -1).reshape(-1, dim)
    vel = np.zeros_like(pos)
    vel[:, 0] = np.repeat(s["v"], n ** (dim - 1))
    parts = Particles(pos=pos, vel=vel, mass=mass[-1] / n ** dim,
                      u=np.repeat(s["u"], n ** (dim - 1)))
    ref = {"kind": "simple_wave", "amplitude": amplitude, "gamma": gamma, "rho0": rho0}
    return Scene(parts, Box([0.0] * dim, [1.0] * dim, periodic=True), gamma=gamma,
                 name="simple_wave", reference=ref, t_end=t_end)
