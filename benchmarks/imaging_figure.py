"""Figures of docs/imaging.rst: SPH images of a 3D Sedov blast and a 2D Kelvin-Helmholtz run.

Runs the 3D Sedov-Taylor blast (20^3 particles, t = 0.05; about a minute) and the 2D
Kelvin-Helmholtz instability (n = 48, 3464 particles, t = 1.5; about three minutes), and
draws them with :func:`gsph.plotting.plot_image`. Writes ``imaging_sedov_projection.png``,
``imaging_sedov_slice.png`` and ``imaging_kh.png`` to the folder given as the first
argument (default: docs/_static), and prints the mass in each projection against the
particles' mass.

    python benchmarks/imaging_figure.py [OUTDIR]
"""
import sys
from pathlib import Path

import numpy as np

import gsph
from gsph.imaging import project
from gsph.plotting import plot_image

_STATIC = Path(__file__).resolve().parents[1] / "docs" / "_static"
out = Path(sys.argv[1]) if len(sys.argv) > 1 else _STATIC

sedov = gsph.Simulation(gsph.problems.sedov(n=20, dim=3))
sedov.run(t_end=0.05, progress=False)
ds = sedov.snapshot()
plot_image(ds, "rho", kind="projection", npix=200, path=out / "imaging_sedov_projection.png",
           title="Sedov blast, 20$^3$ particles, t = 0.05: surface density")
plot_image(ds, "rho", kind="slice", npix=200, path=out / "imaging_sedov_slice.png",
           title="Sedov blast, t = 0.05: density in the plane z = 0")

kh = gsph.Simulation(gsph.problems.kelvin_helmholtz(n=48))
kh.run(t_end=1.5, progress=False)
ds_kh = kh.snapshot()
plot_image(ds_kh, "rho", npix=300, log=False, cmap="magma", path=out / "imaging_kh.png",
           title="Kelvin-Helmholtz, 3464 particles, t = 1.5: density")

for name, snap in (("sedov", ds), ("kelvin_helmholtz", ds_kh)):
    img = project(snap, "rho", npix=200)
    area = (img.x_edges[1] - img.x_edges[0]) * (img.y_edges[1] - img.y_edges[0])
    mass = float(np.sum(img.values * area))
    print(f"{name}: mass in the projection {mass:.15f}, particles {float(snap['m'].sum()):.15f}")
