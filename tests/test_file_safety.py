"""File safety (issue 17): permissions, umask, symlinks, bad paths, stale temporary files,
checksums on checkpoints and snapshots, validated checkpoint contents, no imports on read."""
import hashlib
import json
import os
import stat
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

import gsph
from gsph.io import _atomic
from gsph.io.checkpoint import FORMAT, read_checkpoint, write_checkpoint


@pytest.fixture(scope="module")
def sim():
    sim = gsph.Simulation(gsph.problems.sod(n=20))
    sim.run(0.01, progress=False)
    return sim


def _temps(*folders):
    return [p for folder in folders for p in os.listdir(folder) if p.endswith(".tmp")]


def _mode(path):
    return stat.S_IMODE(os.stat(path).st_mode)


# ------------------------------------------------------------ item 3: writes
@pytest.mark.parametrize("kind", ["checkpoint", "snapshot"])
def test_write_protected_file_is_refused_unless_overwrite(sim, tmp_path, kind):
    path = tmp_path / "out.h5"

    def write(**kw):
        if kind == "checkpoint":
            write_checkpoint(sim, path, **kw)
        else:
            gsph.io.write(sim.snapshot(), path, **kw)

    write()
    before = path.read_bytes()
    path.chmod(0o444)
    with pytest.raises(PermissionError, match=r"out\.h5.*write-protected.*overwrite=True"):
        write()
    assert path.read_bytes() == before and _temps(tmp_path) == []
    write(overwrite=True)
    assert _mode(path) == 0o444 and _temps(tmp_path) == []
    assert (read_checkpoint(path)[0]["step_count"] == sim.step_count if kind == "checkpoint"
            else gsph.io.check(path) == [])


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_new_files_take_their_mode_from_the_umask(sim, tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        sim.checkpoint(tmp_path / "run.chk")
        sim.write(tmp_path / "snap.h5")
    finally:
        os.umask(old)
    assert _mode(tmp_path / "run.chk") == mode and _mode(tmp_path / "snap.h5") == mode


def test_a_replaced_file_keeps_its_mode(sim, tmp_path):
    path = tmp_path / "run.chk"
    sim.checkpoint(path)
    path.chmod(0o640)
    sim.checkpoint(path)
    assert _mode(path) == 0o640


def test_writes_go_through_a_symlink_to_its_target(sim, tmp_path):
    (tmp_path / "data").mkdir()
    real, link = tmp_path / "data" / "run.chk", tmp_path / "run.chk"
    link.symlink_to(real)  # dangling: the first write creates the target
    sim.checkpoint(link)
    assert link.is_symlink() and real.is_file()
    sim.checkpoint(link)
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert gsph.Simulation.restart(link).step_count == sim.step_count
    snap, snap_link = tmp_path / "data" / "s.h5", tmp_path / "s.h5"
    sim.write(snap)
    snap_link.symlink_to(snap)
    sim.write(snap_link)
    assert snap_link.is_symlink() and gsph.io.check(snap) == []
    assert _temps(tmp_path, tmp_path / "data") == []


@pytest.mark.parametrize("target, error, match", [
    ("", ValueError, "empty file name"),
    (".", ValueError, "is a directory"),
    ("sub", ValueError, "is a directory"),
    ("missing/", ValueError, "is a directory"),
    ("missing/run.chk", FileNotFoundError, "does not exist"),
    ("fifo", ValueError, "not a regular file"),
])
def test_bad_paths_raise_and_leave_no_temporary_file(sim, tmp_path, monkeypatch, target, error,
                                                     match):
    (tmp_path / "sub").mkdir()
    os.mkfifo(tmp_path / "fifo")  # not /dev/null, which a regressed writer run as root replaces
    monkeypatch.chdir(tmp_path)
    with pytest.raises(error, match=match):
        sim.checkpoint(target)
    with pytest.raises(error, match=match):
        sim.write(target)
    assert _temps(tmp_path, tmp_path / "sub") == []
    assert stat.S_ISFIFO(os.stat(tmp_path / "fifo").st_mode)


def test_unwritable_folder_gives_a_clear_error(sim, tmp_path, monkeypatch):
    def refuse(*args):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(_atomic.os, "open", refuse)
    with pytest.raises(PermissionError, match="no permission to create a file in"):
        sim.checkpoint(tmp_path / "run.chk")


def test_stale_temporary_files_are_removed(sim, tmp_path):
    path = tmp_path / "run.chk"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    hexes = iter(f"{i:016x}" for i in range(10))

    def temp(host, pid, name="run.chk"):
        p = tmp_path / f"{name}.{host}-{pid}.{next(hexes)}.tmp"
        p.write_text("partial")
        return p

    stale = [temp(_atomic._HOST, dead.pid), temp("0badc0de", 1)]
    old = time.time() - 2 * _atomic.STALE_AGE
    os.utime(stale[1], (old, old))
    kept = [temp(_atomic._HOST, os.getpid()),  # a live writer (this process)
            temp("0badc0de", 1),  # another machine's writer, recent
            temp(_atomic._HOST, dead.pid, name="other.chk"),  # another target
            tmp_path / "run.chk.notes.tmp"]  # not ours
    kept[-1].write_text("keep")
    sim.checkpoint(path)
    assert not any(p.exists() for p in stale) and all(p.exists() for p in kept)


def test_a_killed_writer_leaves_a_temporary_file_that_the_next_write_removes(sim, tmp_path):
    path = tmp_path / "run.chk"
    code = ("import os, signal, sys\n"
            "from gsph.io._atomic import atomic_path\n"
            "with atomic_path(sys.argv[1]) as tmp:\n"
            "    open(tmp, 'w').write('half a file')\n"
            "    os.kill(os.getpid(), signal.SIGKILL)\n")
    proc = subprocess.run([sys.executable, "-c", code, str(path)])
    assert proc.returncode == -9 and len(_temps(tmp_path)) == 1 and not path.exists()
    sim.checkpoint(path)
    assert _temps(tmp_path) == [] and path.is_file()


# ------------------------------------------------------------ item 6: integrity
def _flip(path, dataset, byte=0):
    """Flip the lowest bit of one byte of ``dataset``'s raw data in the file."""
    with h5py.File(path, "r") as f:
        d = f[dataset]
        offset = d.id.get_offset() if d.chunks is None else d.id.get_chunk_info(0).byte_offset
    with open(path, "r+b") as fh:
        fh.seek(offset + byte)
        b = fh.read(1)[0]
        fh.seek(offset + byte)
        fh.write(bytes([b ^ 1]))


def test_every_dataset_is_checksummed(sim, tmp_path):
    sim.checkpoint(tmp_path / "run.chk")
    sim.write(tmp_path / "s.h5")
    for name in ("run.chk", "s.h5"):
        with h5py.File(tmp_path / name, "r") as f:
            sets = []
            f.visititems(lambda k, v: sets.append(v) if isinstance(v, h5py.Dataset) else None)
            assert sets and all(d.fletcher32 for d in sets)


@pytest.mark.parametrize("dataset", ["state/pos", "state/u", "state/ids", "history/scalars"])
def test_a_flipped_byte_in_a_checkpoint_is_refused(sim, tmp_path, dataset):
    path = tmp_path / "run.chk"
    sim.checkpoint(path)
    _flip(path, dataset)
    with pytest.raises(ValueError, match=rf"run\.chk: dataset '/{dataset}' is corrupted"):
        read_checkpoint(path)
    with pytest.raises(ValueError, match="corrupted"):
        gsph.Simulation.restart(path)


@pytest.mark.parametrize("dataset, read", [("Coordinates", True), ("Density", True),
                                           ("ParticleIDs", True), ("SmoothingLength", False)])
def test_a_flipped_byte_in_a_snapshot_is_reported(sim, tmp_path, dataset, read):
    path = tmp_path / "s.h5"
    sim.write(path)
    _flip(path, f"PartType0/{dataset}", byte=3)
    problems = gsph.io.check(path)
    assert len(problems) == 1 and f"/PartType0/{dataset} is corrupted" in problems[0]
    if read:  # read() does not load SmoothingLength (derived from GaussianWidth)
        with pytest.raises(ValueError, match=rf"s\.h5: dataset '/PartType0/{dataset}' is "
                                             "corrupted"):
            gsph.io.read(path)


@pytest.mark.parametrize("where, key", [("gsph", "attrs"), ("Header", "Time"),
                                        ("PartType0/Density", "U_L exponent")])
def test_altered_snapshot_attributes_are_reported(sim, tmp_path, where, key):
    path = tmp_path / "s.h5"
    sim.write(path)
    with h5py.File(path, "a") as f:
        val = f[where].attrs[key]
        f[where].attrs[key] = (val.replace('"time": ', '"time": 9') if isinstance(val, str)
                               else val + 1)
    assert [p for p in gsph.io.check(path) if "SHA-256" in p]
    with pytest.raises(ValueError, match=r"s\.h5: the attributes do not match their SHA-256"):
        gsph.io.read(path)


def test_a_flipped_byte_in_snapshot_provenance_is_reported(sim, tmp_path):
    path = tmp_path / "s.h5"
    sim.write(path)
    raw = path.read_bytes()
    at = raw.index(b'"gamma": ') + len(b'"gamma": ')
    path.write_bytes(raw[:at] + bytes([raw[at] ^ 1]) + raw[at + 1:])
    assert len(gsph.io.check(path)) == 1 and "SHA-256" in gsph.io.check(path)[0]


def test_snapshots_without_checksums_still_read(sim, tmp_path):
    path = tmp_path / "s.h5"
    sim.write(path)
    with h5py.File(path, "a") as f:
        del f["gsph"].attrs["attributes_sha256"]
    assert gsph.io.check(path) == [] and gsph.io.read(path).sizes["particle"] == sim.pos.shape[0]


def _edit_meta(path, rehash=True, **changes):
    """Change (None: delete) checkpoint meta entries, with or without a new hash."""
    with h5py.File(path, "a") as f:
        meta = json.loads(f.attrs["meta"])
        meta.update(changes)
        meta = {k: v for k, v in meta.items() if v is not None or k not in changes}
        text = json.dumps(meta)
        f.attrs["meta"] = text
        if rehash:
            f.attrs["meta_sha256"] = hashlib.sha256(text.encode()).hexdigest()


def test_altered_checkpoint_meta_fails_its_hash(sim, tmp_path):
    path = tmp_path / "run.chk"
    sim.checkpoint(path)
    _edit_meta(path, rehash=False, time=5.0)
    with pytest.raises(ValueError, match=r"run\.chk: the 'meta' attribute does not match"):
        gsph.Simulation.restart(path)
    sim.checkpoint(path)  # a raw flip of one character of the stored JSON
    raw = path.read_bytes()
    at = raw.index(b'"gamma": ') + len(b'"gamma": ')
    path.write_bytes(raw[:at] + bytes([raw[at] ^ 1]) + raw[at + 1:])
    with pytest.raises(ValueError, match="does not match its SHA-256"):
        read_checkpoint(path)
    sim.checkpoint(path)
    with h5py.File(path, "a") as f:
        del f.attrs["meta_sha256"]
    with pytest.raises(ValueError, match="does not match its SHA-256"):
        read_checkpoint(path)


@pytest.mark.parametrize("field, value", [
    ("time", float("nan")), ("time", float("inf")), ("time", -1.0), ("time", "0.5"),
    ("step_count", -7), ("step_count", 2.5), ("step_count", True), ("step_count", "3"),
    ("last_dt", -0.1), ("last_dt", float("nan")), ("last_dt", None), ("scene", None),
])
def test_invalid_checkpoint_meta_is_refused(sim, tmp_path, field, value):
    path = tmp_path / "run.chk"
    sim.checkpoint(path)
    _edit_meta(path, **{field: value})
    with pytest.raises(ValueError, match=rf"run\.chk: .*{field}"):
        gsph.Simulation.restart(path)


@pytest.mark.parametrize("field, change, named", [
    ("pos", lambda a: np.where(np.arange(len(a))[:, None] == 4, np.nan, a),
     r"pos holds NaN or inf \(first bad particle 4\)"),
    ("vel", lambda a: a + np.inf, "vel holds"),
    ("u", lambda a: np.where(np.arange(len(a)) == 2, -np.inf, a), "u holds"),
    ("h", lambda a: np.full_like(a, np.nan), "h holds"),
    ("mass", lambda a: a[:-1], "pos has shape"),  # 20 positions, 19 masses
    ("h", lambda a: a[:, None], "h has shape"),
    ("ids", lambda a: a + 0.5, "ids has dtype"),
    ("u", lambda a: a.astype(str).astype(bytes), "u has dtype"),
])
def test_invalid_checkpoint_arrays_are_refused(sim, tmp_path, field, change, named):
    path = tmp_path / "run.chk"
    sim.checkpoint(path)
    with h5py.File(path, "a") as f:
        arr = change(f["state"][field][()])
        del f["state"][field]
        f["state"].create_dataset(field, data=arr)
    with pytest.raises(ValueError, match=rf"run\.chk: state/{named}"):
        gsph.Simulation.restart(path)


def test_format_2_reads_unverified_with_a_warning_and_unknown_formats_are_refused(sim,
                                                                                  tmp_path):
    path = tmp_path / "run.chk"
    sim.checkpoint(path)
    with h5py.File(path, "r") as f:
        assert json.loads(f.attrs["meta"])["format"] == FORMAT == "gsph-checkpoint-3"
    _edit_meta(path, rehash=False, format="gsph-checkpoint-2")
    with pytest.warns(UserWarning, match="without checksums"):
        assert gsph.Simulation.restart(path).step_count == sim.step_count
    _edit_meta(path, format="gsph-checkpoint-9")
    with pytest.raises(ValueError, match="unknown checkpoint format 'gsph-checkpoint-9'"):
        read_checkpoint(path)


def test_files_that_are_not_checkpoints_are_refused_by_name(sim, tmp_path):
    text, snap, chk = tmp_path / "a.txt", tmp_path / "s.h5", tmp_path / "run.chk"
    text.write_text("hello")
    sim.write(snap)
    sim.checkpoint(chk)
    chk.write_bytes(chk.read_bytes()[: chk.stat().st_size // 2])  # truncated
    with pytest.raises(OSError, match=r"a\.txt"):
        read_checkpoint(text)
    with pytest.raises(ValueError, match=r"s\.h5 is not a gsph checkpoint"):
        read_checkpoint(snap)
    with pytest.raises((OSError, ValueError), match=r"run\.chk"):
        read_checkpoint(chk)


# ------------------------------------------------------------ item 8: no imports
def test_reading_a_checkpoint_imports_nothing(sim, tmp_path, monkeypatch):
    path = tmp_path / "run.chk"
    sim.checkpoint(path)
    (tmp_path / "helper.py").write_text("open('ran', 'w').write('helper.py ran')\n"
                                        "def rate(*a):\n    return 0.0\n")
    _edit_meta(path, cooling={"kind": "Cooling", "rate": "helper:rate"},
               chemistry={"kind": "Network", "rate": "helper:rate"})
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    read_checkpoint(path)  # warm: h5py and numpy load what they load lazily
    before = set(sys.modules)
    meta, _, _ = read_checkpoint(path)
    assert meta["cooling"]["rate"] == "helper:rate"
    assert set(sys.modules) == before and not (tmp_path / "ran").exists()
