"""gsph.ensemble: the same members give the same physics serially, in a process pool and on
a dask cluster; failures are reported per member; bad members are refused up front."""
import concurrent.futures
import json
import os

import numpy as np
import pytest
import xarray as xr

import gsph
from gsph.ensemble import Member, exact_l1, run

T_END = 0.03


def divide_by_zero(sim):
    """An analysis that raises in the worker."""
    return {"x": 1.0 / 0}


def exit_worker(sim):
    """An analysis that kills its worker process."""
    os._exit(3)


MEMBERS = [
    Member("sod", {"n": 20}, t_end=T_END, analysis=exact_l1),
    Member("sod", {"n": 30}, hydro=gsph.hydro.Godunov(order=1, riemann="hllc"), t_end=T_END,
           analysis=exact_l1),
    dict(problem="sod", problem_kwargs={"n": 20}, t_end=T_END, name="bad_analysis",
         analysis=divide_by_zero),
    Member("sod", {"n": 20, "gamma": 0.5}, t_end=T_END, name="bad_gamma"),
]
NAMES = ["sod_n=20", "sod_n=30_order=1_riemann=hllc", "bad_analysis", "bad_gamma"]


def final_rho(ds, name):
    return gsph.io.read(os.path.join(ds.attrs["output_dir"], name, "final.h5"))["rho"].values


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return run(MEMBERS, output_dir=tmp_path_factory.mktemp("serial"))


def test_merged_dataset(serial):
    ds = serial
    assert ds["ensemble"].values.tolist() == NAMES
    assert ds["status"].values.tolist() == ["ok", "ok", "failed", "failed"]
    assert ds["n"].values.tolist() == [20, 30, 20, 20]
    assert ds["order"].values.tolist() == [2, 1, 2, 2]
    assert ds["riemann"].values.tolist() == ["exact", "hllc", "exact", "exact"]
    assert ds["problem"].values.tolist() == ["sod"] * 4
    assert np.allclose(ds["t_end"], T_END) and ds["t_end"].attrs["units"] == ""
    assert ds["wall_time"].attrs["units"] == "s"
    ok = ds.isel(ensemble=[0, 1])
    assert np.allclose(ok["time"], T_END)
    assert (ok["wall_time"] > 0).all() and (ok["steps"] > 0).all()
    assert ok["n_particles"].values.tolist() == [22, 34]  # the right side is 8x sparser
    assert np.allclose(ok["particle_steps_per_s"],
                       ok["n_particles"] * ok["steps"] / ok["wall_time"])
    assert (abs(ok["E_tot_drift"]) < 1e-12).all()
    assert ((ok["L1_rho"] > 0) & (ok["L1_rho"] < 0.1)).all()  # a coarse but sane Sod tube
    assert set(ds.attrs) >= {"output_dir", "gsph_version", "created"}
    assert ds.attrs["executor"] == "serial"


def test_failed_members_are_reported(serial):
    ds = serial
    assert ds["error"].values[:2].tolist() == ["", ""]
    assert ds["error"].values[2] == "analysis: ZeroDivisionError: float division by zero"
    assert ds["error"].values[3].startswith("setup: ValueError: gamma must be")
    # the run of the member whose analysis failed is still reported, its L1 is not
    assert ds["steps"].values[2] == ds["steps"].values[0]
    assert np.isnan(ds["L1_rho"].values[2:]).all()
    assert np.isnan(ds["wall_time"].values[3]) and np.isnan(ds["steps"].values[3])


def test_unphysical_run_is_a_failed_member_with_its_last_good_state(tmp_path):
    # inviscid standard SPH with too narrow a kernel and cfl = 1 cannot hold a 3e10:1
    # pressure jump: its step limit collapses (9e-12 at step 239, below 1e-9 of the run
    # length; without that guard a particle's u went negative at step 3749)
    unstable = Member("i02_extreme", {"n": 30}, name="inviscid",
                      hydro=gsph.hydro.StandardSPH(alpha=0.0, beta=0.0, cfl=1.0, eta=0.5))
    ds = run([unstable, Member("sod", {"n": 20}, t_end=0.01)], output_dir=tmp_path)
    assert ds["status"].values.tolist() == ["failed", "ok"]
    assert ds["error"].values[0].startswith("run: SimulationError: the time step collapsed")
    meta = json.load(open(tmp_path / "inviscid" / "member.json"))
    assert meta["files"] == ["failed.chk", "member.json"]
    last_good = gsph.Simulation.restart(tmp_path / "inviscid" / "failed.chk")
    assert 0 < last_good.step_count < 10000 and last_good.time < 0.01


def test_diagnostics_merged_and_padded(serial):
    ds = serial
    for i, name in enumerate(NAMES[:2]):
        own = xr.load_dataset(os.path.join(ds.attrs["output_dir"], name, "diagnostics.nc"))
        k = own.sizes["time"]
        assert k == ds["steps"].values[i] + 1
        assert np.array_equal(ds["diag_E_tot"].values[i, :k], own["E_tot"].values)
        assert np.array_equal(ds["diag_time"].values[i, :k], own["time"].values)
        assert np.isnan(ds["diag_E_tot"].values[i, k:]).all()
    assert ds["diag_momentum"].dims == ("ensemble", "record", "xyz")
    assert np.isnan(ds["diag_E_tot"].values[3]).all()  # no run, no diagnostics


def test_one_folder_per_member(serial):
    out = serial.attrs["output_dir"]
    assert sorted(os.listdir(out)) == sorted(NAMES)
    for name in NAMES[:3]:
        assert {"member.json", "final.h5", "diagnostics.nc"} <= set(os.listdir(f"{out}/{name}"))
    assert os.listdir(f"{out}/bad_gamma") == ["member.json"]
    meta = json.load(open(f"{out}/sod_n=30_order=1_riemann=hllc/member.json"))
    assert meta["status"] == "ok" and meta["config"]["hydro"]["riemann"] == "hllc"
    assert meta["config"]["analysis"] == "gsph.ensemble:exact_l1"
    assert meta["files"] == ["final.h5", "diagnostics.nc", "member.json"]
    assert meta["wall_time"] == serial["wall_time"].values[1]
    assert set(meta["timings"]) == {"setup_s", "output_s", "analysis_s", "total_s"}
    bad = json.load(open(f"{out}/bad_analysis/member.json"))
    assert bad["status"] == "failed" and "ZeroDivisionError" in bad["traceback"]
    assert gsph.io.read(f"{out}/sod_n=20/final.h5").attrs["time"] == pytest.approx(T_END)


def _same_physics(ds, serial):
    for var in ("status", "error", "steps", "time", "E_tot_drift", "L1_rho", "L1_p"):
        assert ds[var].identical(serial[var]), var
    for name in NAMES[:3]:
        assert np.array_equal(final_rho(ds, name), final_rho(serial, name)), name


def test_process_pool_gives_identical_results(serial, tmp_path):
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        ds = run(MEMBERS, executor=pool, output_dir=tmp_path)
    _same_physics(ds, serial)
    assert ds.attrs["executor"] == "ProcessPoolExecutor"


def test_dask_cluster_gives_identical_results(serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        ds = run(MEMBERS, executor=client.get_executor(), output_dir=tmp_path)
    _same_physics(ds, serial)


def test_dying_worker_fails_only_its_member(tmp_path):
    members = [Member("sod", {"n": 20}, t_end=T_END),
               Member("sod", {"n": 20}, t_end=T_END, name="dies", analysis=exit_worker)]
    with concurrent.futures.ProcessPoolExecutor(max_workers=1) as pool:
        ds = run(members, executor=pool, output_dir=tmp_path)
    assert ds["status"].values.tolist() == ["ok", "failed"]
    assert ds["error"].values[1].startswith("worker: BrokenProcessPool")
    meta = json.load(open(tmp_path / "dies" / "member.json"))
    assert meta["failed_during"] == "worker"


@pytest.mark.parametrize("bad, message", [
    (dict(problem="sodd"), "unknown problem 'sodd'"),
    (dict(problem="sod", problem_kwargs={"nn": 20}),
     "member 1: problem 'sod' has no argument 'nn'"),
    (dict(problem="sod", problem_kwargs={"walls": 1}), "'walls'.*must be a bool"),
    (dict(problem="shock_tube", problem_kwargs={"n": 20}),
     r"needs problem_kwargs \['left', 'right'\]"),
    (dict(problem="woodward_colella", problem_kwargs={"n": 20.5}), "'n'.*must be an integer"),
    (dict(problem="sod", problem_kwargs={"n": "20"}), "must be an integer"),
    (dict(problem="sod", problem_kwargs={"dim": np.ones(2)}), "plain value"),
    (dict(problem="sod", hydro={"scheme": "sph"}), "bad hydro config"),
    (dict(problem="sod", t_end=-1.0), "t_end must be a positive number"),
    (dict(problem="sod", threads=0), "threads must be"),
    (dict(problem="sod", name="a/b"), "folder name"),
    (dict(problem="sod", colour="red"), r"member 1: unknown keys \['colour'\]"),
    (dict(problem="sod", problem_kwargs={"n": 20}), "members 0 and 1 have the same name"),
    (dict(problem="sod", problem_kwargs={"n": 20}, name="x", hydro=gsph.hydro.Godunov(),
          analysis=lambda sim: {}), "member 1 .*cannot be pickled"),
])
def test_bad_members_are_refused_before_any_run(tmp_path, bad, message):
    out = tmp_path / "out"
    with concurrent.futures.ThreadPoolExecutor(1) as pool, pytest.raises(ValueError,
                                                                         match=message):
        run([Member("sod", {"n": 20}), bad], executor=pool, output_dir=out)
    assert not out.exists()


def test_scheme_object_none_and_config_are_the_same_member_and_names():
    a = Member("sod")
    assert a.name == "sod" and a.hydro == gsph.hydro.Godunov().config()
    assert Member("sod", hydro=gsph.hydro.Godunov()) == a
    assert Member("sod", hydro=gsph.hydro.Godunov().config()) == a
    assert Member("sod", hydro=gsph.hydro.StandardSPH(alpha=0.5)).name == "sod_scheme=sph_alpha=0.5"
    with pytest.raises(ValueError, match="same name 'sod'"):
        run([a, {"problem": "sod", "hydro": gsph.hydro.Godunov()}])


def test_missing_netcdf_engine_is_a_note(tmp_path, monkeypatch):
    def no_engine(*args, **kwargs):
        raise ValueError("cannot find a netCDF engine")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", no_engine)
    ds = run([Member("sod", {"n": 20}, t_end=0.01, snapshot=False)], output_dir=tmp_path)
    assert ds["status"].values.tolist() == ["ok"]
    assert os.listdir(tmp_path / "sod_n=20") == ["member.json"]
    meta = json.load(open(tmp_path / "sod_n=20" / "member.json"))
    assert meta["notes"] == ["diagnostics.nc not written (no netCDF engine: cannot find a "
                             "netCDF engine)"]


def test_progress_lines(tmp_path, capsys):
    members = [Member("sod", {"n": 20}, t_end=0.01), Member("sod", {"n": 20, "gamma": 0.5},
                                                             t_end=0.01, name="bad")]
    run(members, output_dir=tmp_path, progress=True)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("gsph.ensemble: 1/2 sod_n=20: ok ")
    assert lines[1].startswith("gsph.ensemble: 2/2 bad: failed (setup: ValueError")
    run(members, output_dir=tmp_path, progress=False)
    assert capsys.readouterr().err == ""
