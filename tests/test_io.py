"""Snapshots: xarray layout, netCDF round trip, gsph-HDF5 v1 layout, yt."""
import astropy.units as u
import h5py
import numpy as np
import pytest

import gsph
from conftest import periodic_box


@pytest.fixture(scope="module")
def sim3d():
    us = gsph.UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)
    base = periodic_box(10, dim=3)
    a = base.particles.arrays
    parts = gsph.Particles(pos=a.pos * u.pc, vel=a.vel * u.pc / u.Myr, mass=a.mass * u.Msun,
                           u=a.u * (u.pc / u.Myr) ** 2, units=us)
    box = gsph.Box(base.box.lo * u.pc, base.box.hi * u.pc, periodic=True)
    sim = gsph.Simulation(gsph.Scene(parts, box, gamma=base.gamma))
    sim.run(1.0, max_steps=2, progress=False)
    return sim


def test_snapshot_layout_and_units(sim3d):
    ds = sim3d.snapshot()
    assert ds["x"].dims == ("particle", "xyz") and "particle_id" in ds.coords
    for name in ("x", "v", "m", "u", "rho", "p", "h"):
        attrs = ds[name].attrs
        assert attrs["long_name"] and attrs["description"]
        u.Unit(attrs["units"])  # astropy parses every unit string
    assert u.Unit(ds["rho"].attrs["units"]).is_equivalent(u.g / u.cm**3)
    for key in ("time", "gamma", "kernel", "scheme", "gsph_version", "unit_system"):
        assert key in ds.attrs


def test_netcdf_round_trip(sim3d, tmp_path):
    import xarray as xr
    ds = sim3d.snapshot()
    ds.to_netcdf(tmp_path / "s.nc", engine="h5netcdf")
    back = xr.open_dataset(tmp_path / "s.nc", engine="h5netcdf")
    assert np.array_equal(back["rho"].values, ds["rho"].values)
    assert back["p"].attrs["units"] == ds["p"].attrs["units"]
    d = sim3d.diagnostics()
    d.to_netcdf(tmp_path / "d.nc", engine="h5netcdf")
    assert np.array_equal(xr.open_dataset(tmp_path / "d.nc", engine="h5netcdf")["E_tot"], d["E_tot"])


def test_hdf5_layout_checks(sim3d, tmp_path):
    path = tmp_path / "s.h5"
    sim3d.write(path)
    assert gsph.io.check(path) == []
    back = gsph.io.read(path)
    assert np.array_equal(back["h"].values, sim3d.h)
    with h5py.File(path, "a") as f:
        f.create_group("Config")
        del f["PartType0/Masses"]
        f["Header"].attrs["BoxSize"] = np.ones(3)
    problems = gsph.io.check(path)
    assert any("'Config'" in p for p in problems)
    assert any("Masses" in p for p in problems)
    assert any("BoxSize" in p for p in problems)
    bad = tmp_path / "not.h5"
    bad.write_text("hello")
    assert "cannot open" in gsph.io.check(bad)[0]


def test_yt_opens_the_snapshot(sim3d, tmp_path):
    yt = pytest.importorskip("yt")
    path = tmp_path / "s.h5"
    sim3d.write(path)
    ds = gsph.io.yt_load(path)
    ad = ds.all_data()
    snap = sim3d.snapshot()
    order = np.argsort(ad["PartType0", "ParticleIDs"].d)
    # compare in cgs: yt (unyt) and astropy differ in the solar mass by 3e-6

    def cgs(name, values):
        return (values * u.Unit(snap[name].attrs["units"])).cgs.value

    rho = ad["gas", "density"][order]
    assert np.allclose(rho.to_value("g/cm**3"), cgs("rho", snap["rho"].values), rtol=1e-12)
    mass = ad["gas", "mass"][order]
    assert np.allclose(mass.to_value("g"), cgs("m", snap["m"].values), rtol=1e-12)
    vx = ad["gas", "velocity_x"][order]
    assert np.allclose(vx.to_value("cm/s"), cgs("v", snap["v"].values[:, 0]), rtol=1e-12)
    proj = yt.ProjectionPlot(ds, "z", ("gas", "density"))
    img = proj.frb["gas", "density"]
    assert np.all(np.isfinite(img)) and float(img.max()) > 0


def test_pynbody_opens_the_snapshot(sim3d, tmp_path):
    """swiftsimio cannot read the file: it wants a 3-vector BoxSize and length-1 header
    arrays, which the Gadget readers (yt) do not accept; pynbody's Gadget-HDF reader opens
    it (it does not read the SWIFT unit keys, so only raw values are compared)."""
    pynbody = pytest.importorskip("pynbody")
    path = tmp_path / "s.h5"
    sim3d.write(path)
    with pytest.warns(RuntimeWarning):
        f = pynbody.load(str(path))
    assert len(f.gas) == sim3d.pos.shape[0]
    order = np.argsort(np.asarray(f.gas["iord"]))
    assert np.allclose(np.asarray(f.gas["rho"])[order], sim3d.snapshot()["rho"].values, rtol=1e-12)
