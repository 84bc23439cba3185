"""Unit-aware workflow: set up gas in pc, Msun and km/s, run, open the result in xarray
and yt, and plot. Writes ``units_workflow.png`` (and a projection) to the folder given as
the first argument (default: the current folder)."""
import sys
from pathlib import Path

import astropy.units as u
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import gsph

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")

# code units: parsec, solar mass, and the time in which 1 km/s crosses 1 pc
units = gsph.UnitSystem(length=u.pc, mass=u.Msun, time=u.pc / (u.km / u.s))

# a 10 pc periodic box of 100 K-ish gas (n = 14^3 particles on a lattice) with a hot spot
n, L = 14, 10.0 * u.pc
g = (np.arange(n) + 0.5) / n
pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3) * L
rho0 = 1.0 * u.Msun / u.pc**3
mass = np.full(len(pos), (rho0 * L**3 / len(pos)).to_value(u.Msun)) * u.Msun
r = np.linalg.norm(pos - L / 2, axis=1)
eps = np.where(r < 1.2 * u.pc, 400.0, 1.0) * (u.km / u.s) ** 2   # specific internal energy
parts = gsph.Particles(pos=pos, mass=mass, u=eps, units=units)
box = gsph.Box([0, 0, 0] * u.pc, [10, 10, 10] * u.pc, periodic=True)
scene = gsph.Scene(parts, box, gamma=5 / 3, name="hot_spot")

sim = gsph.Simulation(scene)
sim.run(t_end=0.1 * u.Myr, progress=False)          # a Quantity: converted to code units

# xarray: every variable carries its units
ds = sim.snapshot()
print(ds["rho"].attrs["units"], ds["v"].attrs["units"], ds.attrs["time"], ds.attrs["time_units"])
rho = ds["rho"].values * u.Unit(ds["rho"].attrs["units"])
print("peak density:", rho.max().to(u.Msun / u.pc**3))

# HDF5 and yt
path = out / "hot_spot.h5"
sim.write(path)
yds = gsph.io.yt_load(path)
ad = yds.all_data()
print("yt density:", ad["gas", "density"].max().to("Msun/pc**3"))
import yt

yt.ProjectionPlot(yds, "z", ("gas", "density")).save(str(out / "units_workflow_projection.png"))

# a radial profile in physical units
x = ds["x"].values * u.Unit(ds["x"].attrs["units"])
rr = np.linalg.norm(x - L / 2, axis=1)
vr = np.einsum("ij,ij->i", ds["v"].values, (x - L / 2).value) / np.maximum(rr.value, 1e-30)
vunit = u.Unit(ds["v"].attrs["units"])
fig, axes = plt.subplots(1, 2, figsize=(9, 3.5))
axes[0].plot(rr.to_value(u.pc), rho.to_value(u.Msun / u.pc**3), ".", ms=2)
axes[0].set(xlabel="r [pc]", ylabel=r"$\rho$ [M$_\odot$ pc$^{-3}$]")
axes[1].plot(rr.to_value(u.pc), (vr * vunit).to_value(u.km / u.s), ".", ms=2)
axes[1].set(xlabel="r [pc]", ylabel=r"$v_r$ [km/s]")
fig.suptitle(f"hot spot after {(sim.time * units.unit('time')).to(u.Myr):.2f}")
fig.tight_layout()
fig.savefig(out / "units_workflow.png", dpi=110)
