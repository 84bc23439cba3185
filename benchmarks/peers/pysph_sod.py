"""PySPH's Godunov SPH on the Sod tube, as the peer of the work-precision benchmark.

Uses PySPH's own Sod set-up (pysph.examples.gas_dynamics.sod_shocktube: equal-mass
particles on [-0.5, 0.5], nl on the left, h = 1.2 dx, mirror walls, its fixed dt = 1e-4)
with its GSPH scheme configured as the work-precision issue asks: exact Riemann solver,
linear interpolation of the specific volume, the I02 monotonicity constraint, no thermal
conduction (g1 = g2 = 0) and no hybrid blending. Only the solve is timed (PySPH's
set-up, which compiles its kernels, is not). Needs ``pip install pysph``.

    python benchmarks/peers/pysph_sod.py 640 1280
"""
import os
import sys

import numpy as np

from _pysph import timed_solve


def run(nl, tf=0.15, openmp=False):
    """Run PySPH GSPH on Sod with ``nl`` particles on the left; returns a dict with the
    particle count, solve wall time (s), step count, L1(rho) over |x| < 0.4 and the
    final x, rho."""
    from pysph.examples.gas_dynamics.sod_shocktube import SodShockTube
    from pysph.sph.scheme import GSPHScheme

    import gsph

    class Peer(SodShockTube):
        def create_scheme(self):
            return GSPHScheme(fluids=["fluid"], solids=[], dim=1, gamma=1.4,
                              kernel_factor=None, g1=0.0, g2=0.0, rsolver=2, interpolation=1,
                              monotonicity=1, interface_zero=True, hybrid=False, niter=20,
                              tol=1e-6)

        def configure_scheme(self):
            self.scheme.configure(kernel_factor=self.hdx)
            self.scheme.configure_solver(tf=self.tf, dt=self.dt)

    app = Peer(fname="pysph_sod")
    out, wall = timed_solve(app, ["--nl", str(nl), "--tf", str(tf)], "pysph-sod-", openmp)
    pa = app.particles[0]
    x, rho = pa.x.copy(), pa.rho.copy()
    exact = gsph.analytic.riemann(dict(rho=1.0, p=1.0, v=0.0), dict(rho=0.125, p=0.1, v=0.0),
                                  1.4, x, app.solver.t)
    sel = np.abs(x) < 0.4
    return dict(n=len(x), wall_time=wall, steps=int(app.solver.count), time=app.solver.t,
                l1_rho=float(np.mean(np.abs(rho[sel] - exact["rho"][sel]))), x=x, rho=rho,
                output_dir=os.path.abspath(out))


if __name__ == "__main__":
    for nl in (int(a) for a in sys.argv[1:] or ["640"]):
        r = run(nl)
        print(f"PySPH GSPH Sod nl={nl}: N={r['n']} wall={r['wall_time']:.2f}s "
              f"steps={r['steps']} t={r['time']:.4f} L1(rho)={r['l1_rho']:.3e}")
