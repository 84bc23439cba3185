"""Sod shock tube in Python: run, compare with the exact solution, check conservation."""
import numpy as np

import gsph
from gsph.analytic import riemann
from gsph.compare import l1_errors

# 320 equal-mass particles in the left state, 40 in the right one, walls at x = -0.5, 0.5
scene = gsph.problems.sod(n=320)
sim = gsph.Simulation(scene)            # default scheme: gsph.hydro.Godunov()
sim.run(t_end=0.2, progress=False)
print(f"t = {sim.time:g} after {sim.step_count} steps")

# the particles: an xarray.Dataset with dimensions ("particle", "xyz")
ds = sim.snapshot()
x = ds["x"].values[:, 0]

# the exact solution at the particle positions
exact = riemann(dict(rho=1.0, p=1.0, v=0.0), dict(rho=0.125, p=0.1, v=0.0),
                gamma=1.4, x=x, t=sim.time)
print(f"exact P* = {exact['pstar']:.5f}, v* = {exact['vstar']:.5f}")
plateau = (x > 0.25) & (x < 0.3)        # between the contact and the shock
print("median post-shock pressure:", np.median(ds["p"].values[plateau]))

# mean |f - f_exact| of rho, v, p, u, away from the walls
print(l1_errors(ds, scene, x_range=(-0.4, 0.4)))

# conserved quantities against time: an xarray.Dataset on dimension "time"
diag = sim.diagnostics()
e_tot = diag["E_tot"].values
print("relative change of the total energy:", abs(e_tot[-1] / e_tot[0] - 1.0))
