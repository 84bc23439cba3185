"""gsph's yt frontend: periodic boxes project uniform, open boxes keep every particle, the
temperature uses the run's mu and gamma, and plain ``yt.load`` picks the frontend for gsph
files only. Also the mean molecular weight from Particles/Scene to snapshots and
checkpoints."""
import shutil
import subprocess
import sys

import astropy.constants as const
import astropy.units as u
import h5py
import numpy as np
import pytest

import gsph

yt = pytest.importorskip("yt")
yt.set_log_level("error")

US = gsph.UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)
L = 10.0  # pc
MU = 1.27
M_H = 1.6735575e-24 * u.g  # the hydrogen mass of gsph.thermo (1.00784 u)


def _lattice(n):
    g = (np.arange(n) + 0.5) / n * L
    return np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)


@pytest.fixture(scope="module")
def periodic(tmp_path_factory):
    """A uniform periodic 10 pc box of 10^3 particles, 1 Msun/pc^3, at 100-200 K (mu =
    1.27): (simulation, snapshot, path of its gsph-HDF5 file)."""
    pos = _lattice(10)
    temp = (100.0 + 10.0 * pos[:, 0]) * u.K
    parts = gsph.Particles(pos=pos * u.pc, mass=L**3 / len(pos) * u.Msun, temperature=temp,
                           mu=MU, gamma=5 / 3, units=US)
    scene = gsph.Scene(parts, gsph.Box([0.0] * 3 * u.pc, [L] * 3 * u.pc, periodic=True))
    sim = gsph.Simulation(scene)
    path = tmp_path_factory.mktemp("yt") / "periodic.h5"
    sim.write(path)
    return sim, sim.snapshot(), path


def test_periodic_box_loads_periodic_and_projects_uniform(periodic):
    """Column density rho0 L = 10 Msun/pc^2 everywhere, corners and edges included (yt's
    Gadget frontend with a bounding box gave 5.2 at an edge, 2.7 at a corner)."""
    ds = gsph.io.yt_load(periodic[2])
    assert ds.periodicity == (True, True, True)
    assert np.allclose(ds.domain_left_edge.to_value("pc"), 0.0)
    assert np.allclose(ds.domain_right_edge.to_value("pc"), L)
    proj = yt.ProjectionPlot(ds, "z", ("gas", "density"), buff_size=(48, 48))
    img = proj.frb["gas", "density"].to_value("Msun/pc**2")
    for name, value in (("centre", img[24, 24]), ("edge", img[24, 0]), ("corner", img[0, 0]),
                        ("min", img.min()), ("max", img.max())):
        assert value == pytest.approx(10.0, rel=0.01), name


def test_temperature_uses_mu_and_gamma(periodic):
    """T = (gamma - 1) mu m_H u / k_B in the snapshot, in the file and in yt (yt's Gadget
    frontend assumed mu = 0.592)."""
    sim, snap, path = periodic
    u_phys = snap["u"].values * u.Unit(snap["u"].attrs["units"])
    expected = ((2 / 3) * MU * M_H * u_phys / const.k_B).to_value(u.K)
    assert snap.attrs["mu"] == MU and snap["temperature"].attrs["units"] == "K"
    assert np.allclose(snap["temperature"].values, expected, rtol=1e-12)
    # the input temperatures, converted by Particles with the proton mass (m_H/m_p - 1 =
    # 5.6e-4): the same temperatures, not the ones of mu = 0.592
    assert np.allclose(snap["temperature"].values, 100.0 + 10.0 * snap["x"].values[:, 0],
                       rtol=1e-3)
    with h5py.File(path, "r") as f:
        assert f["PartType0/Temperature"].attrs["U_T exponent"] == 1.0
    assert np.array_equal(gsph.io.read(path)["temperature"].values, snap["temperature"].values)
    ds = gsph.io.yt_load(path)
    assert ds.mu == MU and ds.gamma == pytest.approx(5 / 3, rel=1e-15)
    ad = ds.all_data()
    order = np.argsort(ad["PartType0", "ParticleIDs"].d)
    assert np.allclose(ad["gas", "temperature"][order].to_value("K"), expected, rtol=1e-12)
    p = (snap["p"].values * u.Unit(snap["p"].attrs["units"])).cgs.value
    assert np.allclose(ad["gas", "pressure"][order].to_value("dyn/cm**2"), p, rtol=1e-12)


def test_snapshots_without_mu_or_box_kinds(tmp_path):
    """No mu: no temperature in the snapshot or in yt (not one for mu = 0.592). No box
    kinds (snapshots of earlier gsph versions): the box loads open, holding every
    kernel."""
    pos = _lattice(10)
    parts = gsph.Particles(pos=pos * u.pc, mass=L**3 / len(pos) * u.Msun,
                           u=1.0 * u.km**2 / u.s**2, units=US)
    sim = gsph.Simulation(gsph.Scene(parts, gsph.Box([0.0] * 3 * u.pc, [L] * 3 * u.pc,
                                                     periodic=True)))
    snap = sim.snapshot()
    assert "mu" not in snap.attrs and "temperature" not in snap
    sim.write(tmp_path / "s.h5")
    ds = gsph.io.yt_load(tmp_path / "s.h5")
    assert ds.mu is None and ds.periodicity == (True, True, True)
    assert ("gas", "temperature") not in ds.derived_field_list
    del snap.attrs["box_kinds"]
    gsph.io.write(snap, tmp_path / "old.h5")
    ds = yt.load(str(tmp_path / "old.h5"))
    reach = float(snap["h"].max()) * gsph.io.snapshot.CUBIC_EQUIVALENT
    assert ds.periodicity == (False, False, False)
    assert np.allclose(ds.domain_left_edge.to_value("pc"), 0.05 * L - reach)
    assert np.allclose(ds.domain_right_edge.to_value("pc"), 0.95 * L + reach)


def test_open_box_keeps_every_particle(tmp_path):
    """An open box holds only some of the particles; yt's domain holds them all, each with
    its kernel, and nothing is periodic."""
    rng = np.random.default_rng(3)
    pos = rng.uniform(-0.5 * L, 1.5 * L, (600, 3))
    parts = gsph.Particles(pos=pos * u.pc, mass=0.5 * u.Msun, temperature=50.0 * u.K,
                           mu=MU, gamma=5 / 3, units=US)
    box = gsph.Box([0.0] * 3 * u.pc, [L] * 3 * u.pc)
    sim = gsph.Simulation(gsph.Scene(parts, box))
    outside = ~np.all((pos >= 0) & (pos < L), axis=1)
    assert outside.sum() > 400  # most particles lie outside the box
    sim.write(tmp_path / "open.h5")
    ds = yt.load(str(tmp_path / "open.h5"))
    assert ds.periodicity == (False, False, False)
    ad = ds.all_data()
    assert len(ad["PartType0", "ParticleIDs"]) == 600
    assert float(ad["gas", "mass"].sum().to_value("Msun")) == pytest.approx(300.0, rel=1e-5)
    x = ad["PartType0", "Coordinates"].to_value("pc")
    hsml = ad["PartType0", "smoothing_length"].to_value("pc")[:, None]
    assert np.all(x - hsml >= ds.domain_left_edge.to_value("pc") - 1e-9)
    assert np.all(x + hsml <= ds.domain_right_edge.to_value("pc") + 1e-9)


def test_plain_yt_load_picks_the_gsph_frontend(periodic):
    """Through the ``yt.frontends`` entry point, in a fresh interpreter that never imported
    gsph."""
    script = ("import sys, yt; yt.set_log_level('error'); before = 'gsph' in sys.modules; "
              "ds = yt.load(sys.argv[1]); "
              "print(before, type(ds).__module__, type(ds).__name__, ds.periodicity, ds.mu)")
    proc = subprocess.run([sys.executable, "-c", script, str(periodic[2])],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split(maxsplit=3) == ["False", "gsph.io.yt_frontend", "GsphHDF5Dataset",
                   f"(True, True, True) {MU}\n"]


def test_other_gadget_files_are_not_claimed(periodic, tmp_path):
    from yt.frontends.gadget.api import GadgetHDF5Dataset

    from gsph.io.yt_frontend import GsphHDF5Dataset

    other = tmp_path / "gadget.hdf5"
    shutil.copy(periodic[2], other)
    with h5py.File(other, "a") as f:
        f["Header"].attrs["Code"] = np.bytes_("GADGET")
        del f["gsph"]
    assert not GsphHDF5Dataset._is_valid(str(other))
    assert type(yt.load(str(other))) is GadgetHDF5Dataset
    with pytest.raises(ValueError, match="not a gsph snapshot: .*Code is 'GADGET'"):
        gsph.io.yt_load(other)
    with h5py.File(other, "a") as f:  # gsph's code name alone is not enough
        f["Header"].attrs["Code"] = np.bytes_("gsph")
    assert not GsphHDF5Dataset._is_valid(str(other))
    text = tmp_path / "notes.txt"
    text.write_text("not HDF5")
    assert not GsphHDF5Dataset._is_valid(str(text))
    assert not GsphHDF5Dataset._is_valid(str(tmp_path))
    assert GsphHDF5Dataset._is_valid(str(periodic[2]))


def test_two_dimensional_and_corrupted_snapshots_are_refused(periodic, tmp_path):
    g = (np.arange(12) + 0.5) / 12 * L
    pos = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    parts = gsph.Particles(pos=pos * u.pc, mass=1.0 * u.Msun, u=1.0 * u.km**2 / u.s**2,
                           units=US)
    sim = gsph.Simulation(gsph.Scene(parts, gsph.Box([0.0] * 2 * u.pc, [L] * 2 * u.pc,
                                                     periodic=True)))
    sim.write(tmp_path / "flat.h5")
    for load in (gsph.io.yt_load, lambda p: yt.load(str(p))):
        with pytest.raises(ValueError, match="is a 2D snapshot"):
            load(tmp_path / "flat.h5")
    bad = tmp_path / "bad.h5"
    shutil.copy(periodic[2], bad)
    with h5py.File(bad, "a") as f:
        f["Header"].attrs["Time"] = 5.0  # attributes no longer match their SHA-256
    with pytest.raises(ValueError, match="not a valid gsph snapshot"):
        yt.load(str(bad))


def test_mu_flows_from_particles_and_scene_to_checkpoints(periodic, tmp_path):
    sim = periodic[0]
    sim.checkpoint(tmp_path / "run.chk")
    meta, _, _ = gsph.io.checkpoint.read_checkpoint(tmp_path / "run.chk")
    assert meta["scene"]["mu"] == MU
    parts = gsph.Particles(pos=[[1.0, 1.0, 1.0], [2.0, 2.0, 2.0]] * u.pc, mass=1.0 * u.Msun,
                           u=1.0 * u.km**2 / u.s**2, units=US)
    box = gsph.Box([0.0] * 3 * u.pc, [L] * 3 * u.pc, periodic=True)
    assert parts.mu is None and gsph.Scene(parts, box, mu=2.33).mu == 2.33
    with pytest.raises(ValueError, match="the particles have mu = 1.27"):
        gsph.Scene(sim.scene.particles, box, mu=2.33)
    for bad, err in ((-1.0, ValueError), (np.nan, ValueError), (True, TypeError),
                     ("1.27", TypeError), (1.27 * u.one, TypeError), ([1.27], TypeError)):
        with pytest.raises(err, match="mu must be"):
            gsph.Scene(parts, box, mu=bad)
    with pytest.raises(ValueError, match="mu needs a unit system with units"):
        gsph.Particles(pos=[0.1, 0.2], mass=1.0, u=1.0, mu=1.27)
