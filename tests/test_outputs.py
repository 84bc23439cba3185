"""Outputs: snapshots at exact times, restarts that keep the schedule, the series reader and
the energy radiated by cooling."""
import json
import subprocess
import sys

import h5py
import numpy as np
import pytest

import gsph
from conftest import periodic_box
from gsph.io._atomic import digest

EVERY, T_END = 0.0125, 0.05  # 4 * EVERY == T_END bitwise
STATE = ("pos", "vel", "u", "h", "mass", "ids")


def _sod():
    return gsph.Simulation(gsph.problems.sod(n=40))


def _run(sim, tmp_path, t_end=T_END, every=EVERY, **kwargs):
    sim.run(t_end, progress=False, snapshot_every=every,
            snapshot_path=str(tmp_path / "s_{index:03d}.h5"), **kwargs)
    return sim


def _snaps(tmp_path):
    return [gsph.io.read(p) for p in sorted(tmp_path.glob("s_*.h5"))]


def _lattice(n=16, dim=1):
    """A uniform gas at rest: hydro leaves it as it is for any step."""
    return periodic_box(n, dim=dim, amp_v=0.0, amp_p=0.0, jitter=0.0)


def _fixed_limit(sim, limit):
    """Make every step limit ``limit`` and record the limits run() asked for."""
    asked = []

    def constraints():
        asked.append(limit)
        return {"hydro": limit}

    sim.timestep_constraints = constraints
    return asked


def test_snapshots_land_bitwise_on_t0_plus_k_every_from_t0_to_t_end(tmp_path):
    sim = _sod()
    limits = []
    timestep = sim.timestep
    sim.timestep = lambda: limits.append(timestep()) or limits[-1]
    _run(sim, tmp_path)
    snaps = _snaps(tmp_path)
    assert len(snaps) == 5 and sim.time == T_END
    for k, ds in enumerate(snaps):
        assert ds.attrs["time"] == 0.0 + k * EVERY == ds.attrs["output_time"]  # bitwise
        assert ds.attrs["output_index"] == k and ds.attrs["snapshot_every"] == EVERY
    assert snaps[-1].attrs["time"] == T_END and snaps[0].attrs["step"] == 0
    dt = sim.diagnostics()["dt"].values[1:]
    assert len(dt) == len(limits) == sim.step_count > 8
    assert np.all(dt <= np.array(limits))  # never longer than the limit
    assert np.all(dt > 0.05 * np.array(limits))  # and no sliver


def test_no_sliver_step_before_an_output_time_or_t_end(tmp_path):
    """With a fixed limit L and outputs every 2.05 L, a full step would leave 1.05 L, then
    a sliver of 0.05 L: instead the 1.05 L are taken in two halves; so before t_end."""
    sim = gsph.Simulation(_lattice())
    L = 0.5 * sim.timestep()
    asked = _fixed_limit(sim, L)
    every = 2.05 * L
    _run(sim, tmp_path, t_end=3 * every, every=every)
    dt = sim.diagnostics()["dt"].values[1:]
    assert np.allclose(dt, [L, 0.525 * L, 0.525 * L] * 3, rtol=1e-9, atol=0)
    assert len(asked) == len(dt)
    assert [ds.attrs["time"] for ds in _snaps(tmp_path)] == [k * every for k in range(4)]
    sim.run(sim.time + 4.05 * L, progress=False)  # no outputs: t_end alone
    assert np.allclose(sim.diagnostics()["dt"].values[10:], [L, L, L, 0.525 * L, 0.525 * L],
                       rtol=1e-9, atol=0)


def test_an_output_time_rounded_past_t_end_is_written_at_t_end(tmp_path):
    """3 * 0.1 is 0.30000000000000004: the output k = 3 is written at t_end = 0.3, and
    no step of 4e-17 is taken to reach it."""
    sim = gsph.Simulation(_lattice())
    _fixed_limit(sim, 0.04)
    _run(sim, tmp_path, t_end=0.3, every=0.1)
    snaps = _snaps(tmp_path)
    assert [ds.attrs["time"] for ds in snaps] == [0.0, 0.1, 0.2, 0.3]
    assert snaps[-1].attrs["output_time"] == 3 * 0.1 != 0.3
    assert sim.time == 0.3 and sim.diagnostics()["dt"].values[1:].min() > 0.01


def test_times_are_set_to_the_output_time_where_time_plus_dt_would_round_off_it(tmp_path):
    """From t = 0.1, one step to 0.45 ends at 0.1 + (0.45 - 0.1) = 0.45000000000000007 in
    floating point: run() sets the time to 0.45 itself."""
    assert 0.1 + (0.45 - 0.1) != 0.45
    sim = gsph.Simulation(_lattice())
    _fixed_limit(sim, 1.0)
    _run(sim, tmp_path, t_end=0.0, every=0.45)  # writes t = 0 only
    sim.run(0.1, progress=False)
    _run(sim, tmp_path, t_end=0.5, every=0.45)  # the schedule of t0 = 0 goes on
    assert [ds.attrs["time"] for ds in _snaps(tmp_path)] == [0.0, 0.45]
    assert sim.diagnostics()["time"].values.tolist() == [0.0, 0.1, 0.45, 0.5]


def _same(a, b):
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in STATE) and \
        a.time == b.time and a.step_count == b.step_count and \
        a.diagnostics().equals(b.diagnostics())


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """One run to T_END with snapshots every EVERY, and its snapshot directory."""
    path = tmp_path_factory.mktemp("full")
    return _run(_sod(), path), path


def _same_outputs(a, b):
    sa, sb = _snaps(a), _snaps(b)
    assert [p.name for p in sorted(a.glob("s_*"))] == [p.name for p in sorted(b.glob("s_*"))]
    assert all(x.identical(y) for x, y in zip(sa, sb))


@pytest.mark.parametrize("first", [{"max_steps": 5}, {"t_end": 2 * EVERY}],
                         ids=["mid-step", "at-an-output-time"])
def test_a_restart_continues_the_schedule_and_indices_bit_exactly(tmp_path, full, first):
    sim = _run(_sod(), tmp_path, **first)
    sim.checkpoint(tmp_path / "run.chk")
    rest = _run(gsph.Simulation.restart(tmp_path / "run.chk"), tmp_path)
    assert _same(rest, full[0])
    _same_outputs(tmp_path, full[1])


def test_a_continued_run_continues_and_a_new_every_starts_at_the_current_time(tmp_path,
                                                                              full):
    sim = _run(_sod(), tmp_path, max_steps=4)
    _run(sim, tmp_path)  # same simulation, same every: continues
    assert _same(sim, full[0])
    _same_outputs(tmp_path, full[1])
    new = tmp_path / "new"
    new.mkdir()
    sim = _run(_sod(), new, t_end=2 * EVERY)
    _run(sim, new, every=0.01)  # t0 = 0.025 was written: not again
    snaps = _snaps(new)
    assert [ds.attrs["output_index"] for ds in snaps] == [0, 1, 2, 3, 4]
    assert [ds.attrs["time"] for ds in snaps] == [0.0, EVERY, 2 * EVERY,
                                                  2 * EVERY + 0.01, 2 * EVERY + 2 * 0.01]
    assert sim.time == T_END


def test_old_checkpoints_restart_without_a_schedule_and_bad_schedules_are_refused(tmp_path):
    sim = _run(gsph.Simulation(_lattice(), cooling=gsph.thermo.ConstantCoolingTime(0.1)),
               tmp_path, t_end=0.02, every=0.01)
    path = tmp_path / "run.chk"
    sim.checkpoint(path)

    def edit(change):
        with h5py.File(path, "r+") as f:
            meta = json.loads(f.attrs["meta"])
            change(meta)
            f.attrs["meta"] = json.dumps(meta)
            f.attrs["meta_sha256"] = digest(f.attrs["meta"])
            if "E_radiated" not in meta and "E_radiated" in f["history"]:
                del f["history/E_radiated"]

    assert gsph.Simulation.restart(path)._outputs == sim._outputs
    edit(lambda m: m["outputs"].update(next=-1))
    with pytest.raises(ValueError, match="checkpoint outputs"):
        gsph.Simulation.restart(path)
    edit(lambda m: m.update(outputs="every 0.01"))
    with pytest.raises(ValueError, match="checkpoint outputs = 'every 0.01'"):
        gsph.Simulation.restart(path)
    edit(lambda m: [m.pop("outputs"), m.pop("E_radiated")])
    old = gsph.Simulation.restart(path)
    assert old._outputs["every"] is None and old._outputs["index"] == 0
    assert old.E_radiated == 0.0 and np.all(old.diagnostics()["E_radiated"].values == 0)
    assert np.array_equal(old.u, sim.u)


# ----------------------------------------------------------------- series reader
def test_open_series_is_lazy_and_matches_every_snapshot(full):
    ds = gsph.io.open_series(str(full[1] / "s_*.h5"))
    assert dict(ds.sizes) == {"time": 5, "particle": full[0].mass.size, "xyz": 3}
    assert ds["time"].values.tolist() == [k * EVERY for k in range(5)]
    assert ds["step"].values[0] == 0 and ds["output_index"].values.tolist() == [0, 1, 2, 3, 4]
    import dask.array
    assert isinstance(ds["rho"].data, dask.array.Array)
    eager = gsph.io.open_series(sorted(full[1].glob("s_*.h5"))[::-1], lazy=False)
    assert isinstance(eager["rho"].data, np.ndarray) and eager.identical(ds.compute())
    for k, p in enumerate(sorted(full[1].glob("s_*.h5"))):
        one = gsph.io.read(p)
        for var in one.data_vars:
            assert np.array_equal(ds[var].values[k], one[var].values), var
        assert one["rho"].attrs["units"] == ds["rho"].attrs["units"]
    assert ds.sel(particle_id=3)["x"].shape == (5, 3)


def test_open_series_reads_eagerly_without_dask(full):
    script = f"""
import sys
sys.modules["dask"] = None  # as if dask were not installed
import numpy as np, pytest, gsph
ds = gsph.io.open_series({str(full[1] / "s_*.h5")!r})
assert isinstance(ds["x"].data, np.ndarray) and ds.sizes["time"] == 5
with pytest.raises(ImportError, match=r"needs dask.*lazy=False"):
    gsph.io.open_series({str(full[1] / "s_*.h5")!r}, lazy=True)
"""
    subprocess.run([sys.executable, "-c", script], check=True)


def test_open_series_matches_particles_by_id_and_refuses_other_sets(tmp_path, full):
    paths = sorted(full[1].glob("s_*.h5"))
    last = gsph.io.read(paths[-1])
    perm = np.random.default_rng(0).permutation(last.sizes["particle"])
    gsph.io.write(last.isel(particle=perm), tmp_path / "shuffled.h5")
    ds = gsph.io.open_series(paths[:-1] + [tmp_path / "shuffled.h5"])
    assert np.array_equal(ds["x"].values[-1], last["x"].values)
    assert np.array_equal(ds["particle_id"].values, last["particle_id"].values)
    gsph.io.write(last.isel(particle=slice(1, None)), tmp_path / "fewer.h5")
    with pytest.raises(ValueError, match=r"fewer\.h5 holds other particles.*one particle set"):
        gsph.io.open_series(paths[:2] + [tmp_path / "fewer.h5"])
    with pytest.raises(ValueError, match="both at time"):
        gsph.io.open_series([paths[-1], tmp_path / "shuffled.h5"])
    with pytest.raises(FileNotFoundError, match="no snapshot matches"):
        gsph.io.open_series(str(tmp_path / "nothing_*.h5"))


# ----------------------------------------------------------------- radiated energy
def test_total_plus_radiated_energy_is_conserved_with_hydro_and_cooling():
    sim = gsph.Simulation(periodic_box(10, dim=2),
                          cooling=gsph.thermo.ConstantCoolingTime(tau=0.05))
    sim.run(0.1, progress=False)
    d = sim.diagnostics()
    e, rad = d["E_tot"].values, d["E_radiated"].values
    assert rad[0] == 0 and rad[-1] > 0.5 * e[0]  # most of the energy went
    assert np.max(np.abs((e + rad) / e[0] - 1)) < 1e-12
    assert d["E_radiated"].attrs["long_name"].startswith("energy radiated")
    assert d["E_radiated"].attrs["units"] == d["E_tot"].attrs["units"]
    assert sim.snapshot().attrs["E_radiated"] == rad[-1] == sim.E_radiated
    plain = gsph.Simulation(periodic_box(10, dim=2))
    assert "E_radiated" not in plain.diagnostics() and "E_radiated" not in \
        plain.snapshot().attrs


def test_radiated_energy_of_isochoric_cooling_is_the_exponential_decay():
    tau = 0.05
    sim = gsph.Simulation(_lattice(12, dim=2), cooling=gsph.thermo.ConstantCoolingTime(tau))
    e_th = float(np.sum(sim.mass * sim.u))
    sim.run(0.1, progress=False)
    assert sim.E_radiated == pytest.approx(e_th * (1 - np.exp(-sim.time / tau)), rel=1e-10)


def test_radiated_energy_survives_a_restart_bit_exactly(tmp_path):
    def sim():
        return gsph.Simulation(periodic_box(10, dim=2),
                               cooling=gsph.thermo.ConstantCoolingTime(tau=0.05))

    straight = sim()
    straight.run(1.0, max_steps=8, progress=False)
    half = sim()
    half.run(1.0, max_steps=4, progress=False)
    half.checkpoint(tmp_path / "c.chk")
    rest = gsph.Simulation.restart(tmp_path / "c.chk")
    assert rest.E_radiated == half.E_radiated > 0
    rest.run(1.0, max_steps=4, progress=False)
    assert rest.E_radiated == straight.E_radiated and _same(rest, straight)
