"""Bit-exact checkpoints and restarts, interrupted runs, failing steps, periodic outputs."""
import numpy as np
import pytest

import gsph
import gsph.timeline as timeline
from conftest import periodic_box

STATE = ("pos", "vel", "u", "h", "mass", "ids")


def _same_state(a, b):
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in STATE) and \
        a.time == b.time and a.step_count == b.step_count


@pytest.fixture(scope="module")
def reference():
    sim = gsph.Simulation(periodic_box(10, dim=3))
    sim.run(10.0, max_steps=8, progress=False)
    return sim


def test_restart_is_bit_exact_in_3d(tmp_path, reference):
    sim = gsph.Simulation(periodic_box(10, dim=3))
    sim.run(10.0, max_steps=4, progress=False)
    sim.checkpoint(tmp_path / "run.chk")
    again = gsph.Simulation.restart(tmp_path / "run.chk")
    assert repr(again.hydro) == repr(sim.hydro) and again.units == sim.units
    again.run(10.0, max_steps=4, progress=False)
    assert _same_state(again, reference)
    assert again.diagnostics().equals(reference.diagnostics())


def test_restart_of_a_walled_tube_in_physical_units(tmp_path):
    import astropy.units as u
    us = gsph.UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)
    x = (np.arange(40) + 0.5) / 40
    parts = gsph.Particles(pos=x * u.pc, mass=np.full(40, 0.025) * u.Msun,
                           u=np.where(x < 0.5, 1.0, 0.5) * u.pc**2 / u.Myr**2, units=us)
    scene = gsph.Scene(parts, gsph.Box([0.0] * u.pc, [1.0] * u.pc, walls=True), gamma=1.4)
    full = gsph.Simulation(scene)
    full.run(10.0, max_steps=10, progress=False)
    half = gsph.Simulation(scene)
    half.run(10.0, max_steps=5, progress=False)
    half.checkpoint(tmp_path / "t.chk")
    rest = gsph.Simulation.restart(tmp_path / "t.chk")
    assert rest.units == us
    rest.run(10.0, max_steps=5, progress=False)
    assert _same_state(rest, full)


def test_crash_during_a_write_leaves_the_previous_files(tmp_path, monkeypatch):
    sim = gsph.Simulation(periodic_box(10, dim=3))
    sim.run(10.0, max_steps=4, progress=False)
    chk, snap = tmp_path / "run.chk", tmp_path / "snap.h5"
    sim.checkpoint(chk)
    sim.write(snap)
    sim.run(10.0, max_steps=1, progress=False)
    import h5py
    calls = {"n": 0}
    original = h5py.Group.create_dataset

    def crashing(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise OSError("simulated crash mid-write")
        return original(self, *args, **kwargs)

    monkeypatch.setattr(h5py.Group, "create_dataset", crashing)
    with pytest.raises(OSError, match="simulated"):
        sim.checkpoint(chk)
    calls["n"] = 0
    with pytest.raises(OSError, match="simulated"):
        sim.write(snap)
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.chk", "snap.h5"]  # no temp files
    back = gsph.Simulation.restart(chk)
    assert back.step_count == 4
    assert gsph.io.read(snap).attrs["step"] == 4


def _fail_on_call(monkeypatch, k, action):
    original = timeline.time_centred_update
    calls = {"n": 0}

    def patched(*args):
        calls["n"] += 1
        original(*args)
        if calls["n"] == k:
            action(args)

    monkeypatch.setattr(timeline, "time_centred_update", patched)


def test_ctrl_c_writes_a_checkpoint_and_stops_cleanly(tmp_path, monkeypatch, reference):
    def interrupt(args):
        raise KeyboardInterrupt

    _fail_on_call(monkeypatch, 3, interrupt)
    sim = gsph.Simulation(periodic_box(10, dim=3))
    sim.run(10.0, max_steps=8, progress=False, checkpoint_path=tmp_path / "c.chk")
    assert sim.interrupted and sim.step_count == 2
    monkeypatch.undo()
    rest = gsph.Simulation.restart(tmp_path / "c.chk")
    rest.run(10.0, max_steps=6, progress=False)
    assert _same_state(rest, reference)


def test_failing_step_names_step_time_particle_and_keeps_last_good_state(tmp_path,
                                                                         monkeypatch):
    def poison(args):
        args[3][7] = np.nan  # u of particle 7

    _fail_on_call(monkeypatch, 3, poison)
    sim = gsph.Simulation(periodic_box(10, dim=3))
    with pytest.raises(gsph.SimulationError, match=r"particle 7 .*step 3, t = .*last good"):
        sim.run(10.0, max_steps=8, progress=False, checkpoint_path=tmp_path / "f.chk")
    assert sim.step_count == 2 and np.all(np.isfinite(sim.u))
    assert gsph.Simulation.restart(tmp_path / "f.chk").step_count == 2


def test_stalled_run_raises_and_keeps_last_good_state(tmp_path):
    """A step limit below MIN_DT_FRACTION of the run length (here forced to 1e-14) stops
    the run with an error naming the limiting module, instead of spinning for ever."""
    sim = gsph.Simulation(gsph.problems.sod(n=40))
    sim.run(0.1, max_steps=2, progress=False)
    sim.timestep_constraints = lambda: {"hydro": 1e-14}
    with pytest.raises(gsph.SimulationError,
                       match=r"collapsed to 1\.000e-14 \(limited by 'hydro'\).*stalled.*"
                             r"last good state \(step 2, t = "):
        sim.run(0.1, progress=False, checkpoint_path=tmp_path / "s.chk")
    assert sim.step_count == 2
    assert gsph.Simulation.restart(tmp_path / "s.chk").step_count == 2


def test_periodic_snapshots_and_checkpoints(tmp_path):
    sim = gsph.Simulation(gsph.problems.sod(n=40))
    sim.run(0.05, progress=False, snapshot_every=0.02,
            snapshot_path=str(tmp_path / "s_{index:03d}.h5"), snapshot_steps=None,
            checkpoint_path=tmp_path / "c.chk", checkpoint_steps=5)
    snaps = sorted(tmp_path.glob("s_*.h5"))
    assert [p.name for p in snaps] == ["s_000.h5", "s_001.h5", "s_002.h5"]
    times = [gsph.io.read(p).attrs["time"] for p in snaps]
    assert times == [0.0, 0.02, 0.04]  # t = 0 and exactly every 0.02 (tests/test_outputs.py)
    assert gsph.Simulation.restart(tmp_path / "c.chk").step_count % 5 == 0
    with pytest.raises(ValueError, match="checkpoint_path"):
        sim.run(0.06, checkpoint_steps=2)


def test_checkpoint_from_before_quantity_options_restarts(tmp_path):
    """Checkpoints written before module options took Quantities hold a run with units'
    softening and tau as bare code-unit numbers: they restart as the run they were."""
    import hashlib
    import json

    import astropy.units as u
    import h5py

    units = gsph.UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)
    rng = np.random.default_rng(0)
    parts = gsph.Particles(pos=rng.uniform(-1, 1, (200, 3)) * u.pc,
                           mass=np.full(200, 0.01) * u.Msun,
                           u=np.full(200, 1.0) * u.km**2 / u.s**2, units=units)
    scene = gsph.Scene(parts, gsph.Box([-5.0] * 3 * u.pc, [5.0] * 3 * u.pc))
    sim = gsph.Simulation(scene, gravity=gsph.gravity.Direct(softening=0.1 * u.pc),
                          cooling=gsph.thermo.ConstantCoolingTime(tau=2 * u.Myr))
    sim.step()
    path = tmp_path / "old.chk"
    sim.checkpoint(path)
    with h5py.File(path, "r+") as f:  # the options as the older format stored them
        meta = json.loads(f.attrs["meta"])
        meta["gravity"]["softening"] = 0.1
        meta["cooling"]["tau"] = 2.0
        text = json.dumps(meta)
        f.attrs["meta"] = text
        f.attrs["meta_sha256"] = hashlib.sha256(text.encode()).hexdigest()
    again = gsph.Simulation.restart(path)
    sim.step()
    again.step()
    assert np.array_equal(again.pos, sim.pos) and np.array_equal(again.u, sim.u)
