"""PySPH's Godunov SPH on a 3D periodic box, the peer of ``benchmarks/peer_box3d.py``.

The box is gsph's cost benchmark box (``tests/conftest.py`` ``periodic_box``: n^3 equal-mass
particles on a jittered lattice in the unit box, random velocities and pressures), given
to PySPH as it is: periodic in x, y and z (DomainManager), h = dx (kernel_factor 1), its
GSPH scheme with the exact Riemann solver, linear interpolation, the I02 monotonicity
constraint, no conduction and no hybrid blending (the configuration of
``pysph_sod.py``), a fixed step. Only the solve is timed: PySPH's set-up compiles its
kernels. Needs ``pip install pysph``.

    python benchmarks/peers/pysph_box3d.py 16 [steps]
"""
import sys
from pathlib import Path

import numpy as np

from _pysph import timed_solve

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))


def run(n, steps=5, dt=1e-4, openmp=False):
    """Run PySPH GSPH for ``steps`` steps of ``dt`` on the n^3 box; returns a dict with N,
    the solve wall time (s), steps and the wall time per particle-step (us)."""
    from pysph.base.nnps import DomainManager
    from pysph.base.utils import get_particle_array
    from pysph.solver.application import Application
    from pysph.sph.scheme import GSPHScheme

    from conftest import periodic_box

    scene = periodic_box(n, dim=3)
    arrays, gamma = scene.particles.arrays, scene.gamma
    x, v, m, u = arrays.pos, arrays.vel, arrays.mass, arrays.u

    class Box(Application):
        def create_domain(self):
            return DomainManager(xmin=0.0, xmax=1.0, ymin=0.0, ymax=1.0, zmin=0.0, zmax=1.0,
                                 periodic_in_x=True, periodic_in_y=True, periodic_in_z=True)

        def create_particles(self):
            dx = 1.0 / n
            rho = np.full(len(m), float(np.sum(m)))
            p = (gamma - 1.0) * rho * u
            fluid = get_particle_array(name="fluid", x=x[:, 0], y=x[:, 1], z=x[:, 2],
                                       u=v[:, 0], v=v[:, 1], w=v[:, 2], m=m, rho=rho, p=p,
                                       e=u, cs=np.sqrt(gamma * p / rho),
                                       h=np.full(len(m), dx), h0=np.full(len(m), dx))
            self.scheme.setup_properties([fluid])
            return [fluid]

        def create_scheme(self):
            return GSPHScheme(fluids=["fluid"], solids=[], dim=3, gamma=gamma,
                              kernel_factor=1.0, g1=0.0, g2=0.0, rsolver=2, interpolation=1,
                              monotonicity=1, interface_zero=True, hybrid=False, niter=20,
                              tol=1e-6, has_ghosts=True)

        def configure_scheme(self):
            self.scheme.configure_solver(dt=dt, tf=steps * dt, adaptive_timestep=False)

    app = Box(fname="pysph_box3d")
    _, wall = timed_solve(app, [], "pysph-box3d-", openmp)
    count = int(app.solver.count)
    return dict(code="PySPH 1.0b2 GSPH", n=len(m), steps=count, wall_time=wall,
                us_per_particle_step=1e6 * wall / (count * len(m)))


if __name__ == "__main__":
    print(run(int(sys.argv[1]) if len(sys.argv) > 1 else 16,
              int(sys.argv[2]) if len(sys.argv) > 2 else 5))
