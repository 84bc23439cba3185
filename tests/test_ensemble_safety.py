"""gsph.ensemble under hostile conditions (issue 17, items 9 and 10): a worker killed by
SIGKILL takes no innocent member with it, a stale failed.chk does not outlive a good
rerun, a bad hydro dict names its member and the keys a config holds."""
import concurrent.futures
import functools
import json
import os
import signal

import pytest

import gsph
from gsph.ensemble import Member, run

T_END = 0.01


def kill_worker(sim):
    """An analysis that SIGKILLs its worker process (as the OOM killer would)."""
    os.kill(os.getpid(), signal.SIGKILL)


def kill_once(marker, sim):
    """An analysis that SIGKILLs its worker the first time (no ``marker`` file yet)."""
    if not os.path.exists(marker):
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    return {"survived": 1.0}


def _innocents(k):
    return [Member("sod", {"n": 20 + 2 * i}, t_end=T_END) for i in range(k)]


def test_killed_worker_takes_no_innocent_member_with_it(tmp_path):
    members = [Member("sod", {"n": 20}, t_end=T_END, name="killer", analysis=kill_worker)]
    members += _innocents(5)
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        ds = run(members, executor=pool, output_dir=tmp_path)
    assert ds["status"].values.tolist() == ["failed"] + ["ok"] * 5
    error = ds["error"].values[0]
    assert error.startswith("worker: BrokenProcessPool") and "died again" in error
    assert json.load(open(tmp_path / "killer" / "member.json"))["failed_during"] == "worker"
    notes = [json.load(open(tmp_path / m.name / "member.json"))["notes"] for m in members[1:]]
    assert any("after a worker of the pool died" in " ".join(n) for n in notes)


def test_member_whose_worker_died_once_succeeds_on_its_retry(tmp_path):
    marker = str(tmp_path / "killed_once")
    members = [Member("sod", {"n": 20}, t_end=T_END, name="unlucky",
                      analysis=functools.partial(kill_once, marker))] + _innocents(2)
    with concurrent.futures.ProcessPoolExecutor(max_workers=1) as pool:
        ds = run(members, executor=pool, output_dir=tmp_path / "out")
    assert os.path.exists(marker)
    assert ds["status"].values.tolist() == ["ok"] * 3
    assert ds["survived"].values[0] == 1.0
    meta = json.load(open(tmp_path / "out" / "unlucky" / "member.json"))
    assert meta["notes"] == ["run again, alone on a fresh worker, after a worker of the pool died"]


def test_good_rerun_removes_the_stale_failed_checkpoint(tmp_path):
    unstable = Member("i02_extreme", {"n": 30}, name="same",
                      hydro=gsph.hydro.StandardSPH(alpha=0.0, beta=0.0, cfl=1.0, eta=0.5))
    assert run([unstable], output_dir=tmp_path)["status"].values.tolist() == ["failed"]
    assert (tmp_path / "same" / "failed.chk").exists()
    bad_setup = Member("sod", {"n": 20, "gamma": 0.5}, name="same")
    run([bad_setup], output_dir=tmp_path)
    meta = json.load(open(tmp_path / "same" / "member.json"))
    assert meta["notes"] == ["failed.chk is from an earlier run, not this one"]
    ds = run([Member("sod", {"n": 20}, t_end=T_END, name="same")], output_dir=tmp_path)
    assert ds["status"].values.tolist() == ["ok"]
    assert not (tmp_path / "same" / "failed.chk").exists()
    meta = json.load(open(tmp_path / "same" / "member.json"))
    assert meta["notes"] == ["removed the failed.chk of an earlier failed run"]
    assert "failed.chk" not in meta["files"]


@pytest.mark.parametrize("hydro, message", [
    ({"scheme": "godunov", "order": 1},
     r"member 0 \('m'\): bad hydro config of member 'm': bad 'godunov' scheme config "
     r"\(missing \['interpolation', .*'q_max'\]\): it holds the keys \['scheme', 'order'"),
    (dict(gsph.hydro.Godunov().config(), q_mx=3.0), r"unknown \['q_mx'\].*'q_max'"),
    (dict(gsph.hydro.StandardSPH().config(), alpha=True), "alpha must be a finite number"),
])
def test_bad_hydro_dict_names_the_member_and_the_keys(tmp_path, hydro, message):
    with pytest.raises(ValueError, match=message):
        run([dict(problem="sod", name="m", hydro=hydro)], output_dir=tmp_path)


def test_bad_hydro_dict_of_a_member_object():
    with pytest.raises(ValueError, match=r"bad hydro config of member 'sod': .*'q_max'"):
        Member("sod", hydro={"scheme": "godunov", "order": 1})
