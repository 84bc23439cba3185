"""Safe files: atomic replacement (a temporary file beside the target, then a rename) and
integrity checks (HDF5 fletcher32 checksums on datasets, SHA-256 digests of attributes).

The temporary file is ``<name>.<host>-<pid>.<random>.tmp`` in the target's folder, where
``<host>`` is a short hash of this machine's name and ``<pid>`` the writer's process id.
Such a file left by a killed writer is *stale*, and removed by the next write to the same
target, when its writer ran on this machine and is no longer alive, or when it has not been
modified for :data:`STALE_AGE` seconds (a writer on another machine of a shared file
system). Files not matching this pattern are never touched.
"""
import contextlib
import hashlib
import os
import posixpath
import re
import secrets
import socket
import stat
import time

import numpy as np

#: Seconds after which a temporary file of a writer on another machine counts as stale.
STALE_AGE = 86400.0

_HOST = hashlib.sha256(socket.gethostname().encode()).hexdigest()[:8]


def _target(path):
    """The real file (symlinks resolved) that a write to ``path`` replaces."""
    path = os.fsdecode(path)
    if not path:
        raise ValueError("empty file name: give the path of the file to write")
    real = os.path.realpath(path)
    if path.endswith(os.sep) or os.path.isdir(real):
        raise ValueError(f"{path!r} is a directory: give the path of a file inside it")
    if not os.path.isdir(os.path.dirname(real)):
        raise FileNotFoundError(f"cannot write {path!r}: its folder {os.path.dirname(real)!r} "
                                "does not exist (create it first)")
    return real


def _alive(pid):
    """Whether process ``pid`` exists on this machine."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def _remove_stale(real):
    """Remove the stale temporary files of earlier writes to ``real`` (module docstring)."""
    folder, name = os.path.split(real)
    pattern = re.compile(re.escape(name) + r"\.([0-9a-f]{8})-([0-9]+)\.[0-9a-f]{16}\.tmp")
    now = time.time()
    for entry in os.scandir(folder):
        m = pattern.fullmatch(entry.name)
        if m is None:
            continue
        try:
            age = now - entry.stat(follow_symlinks=False).st_mtime
            dead = m[1] == _HOST and int(m[2]) > 0 and not _alive(int(m[2]))
            if dead or age > STALE_AGE:
                os.remove(entry.path)
        except OSError:  # already gone, or not ours to remove
            continue


def _create_temp(real):
    """Create an empty temporary file beside ``real`` with the umask's mode; its path."""
    while True:
        tmp = f"{real}.{_HOST}-{os.getpid()}.{secrets.token_hex(8)}.tmp"
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            return tmp
        except FileExistsError:
            continue
        except PermissionError as err:
            raise PermissionError(f"cannot write {real!r}: no permission to create a file in "
                                  f"{os.path.dirname(real)!r} ({err.strerror})") from err


def check_writable(path, overwrite=False):
    """``(real path, mode or None)`` of a file that :func:`atomic_path` may write; the
    errors of :func:`atomic_path` for one it may not, raised before any work is done."""
    real = _target(path)
    if not os.path.exists(real):
        return real, None
    st = os.stat(real)
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{os.fsdecode(path)!r} is not a regular file: give the path of "
                         "a file to write")
    mode = stat.S_IMODE(st.st_mode)
    if not overwrite and (not os.access(real, os.W_OK) or not mode & 0o222):
        raise PermissionError(f"{os.fsdecode(path)!r} is write-protected (mode "
                              f"{mode:o}); pass overwrite=True to replace it")
    return real, mode


@contextlib.contextmanager
def atomic_path(path, overwrite=False):
    """Yield a temporary path; on success it replaces ``path``, on error it is removed,
    so a crash during a write never leaves a truncated file at ``path``.

    A symlink ``path`` stays a symlink: its target is replaced. A new file gets the mode the
    umask gives (``0o666 & ~umask``), a replaced one keeps its mode. A write-protected
    target (no write permission for this user, or no write bit at all) is refused with a
    PermissionError unless ``overwrite`` is true.
    """
    real, mode = check_writable(path, overwrite)
    _remove_stale(real)
    tmp = _create_temp(real)
    try:
        yield tmp
        if mode is not None:
            os.chmod(tmp, mode)
        os.replace(tmp, real)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def digest(text):
    """SHA-256 hex digest of the string ``text``."""
    return hashlib.sha256(text.encode()).hexdigest()


def attributes_digest(f, skip):
    """SHA-256 hex digest of every attribute (object, name, type, value) in open HDF5 file
    ``f`` but the one at ``skip`` = (object name, attribute name)."""
    sha = hashlib.sha256()
    names = []
    f.visit(names.append)  # a callback that returns None: every object is visited
    for name in ["/"] + sorted("/" + n for n in names):
        obj = f[name]
        for key in sorted(obj.attrs):
            if (name, key) == skip:
                continue
            val = np.asarray(obj.attrs[key])
            sha.update(f"{name}\0{key}\0{val.dtype.str}\0{val.shape}\0".encode())
            sha.update(str(val.tolist()).encode() if val.dtype.kind == "O" else val.tobytes())
    return sha.hexdigest()


def create_dataset(group, name, data):
    """Dataset ``name`` of ``data`` in ``group`` with an HDF5 fletcher32 checksum, which
    HDF5 verifies on every read."""
    return group.create_dataset(name, data=np.asarray(data), fletcher32=True)


def read_dataset(group, name, path):
    """The array in dataset ``name`` of ``group``, its checksum verified; a ValueError that
    names ``path`` and the dataset when it is missing or corrupted."""
    full = posixpath.join(group.name, name)
    if name not in group:
        raise ValueError(f"{path}: dataset {full!r} is missing (the file is truncated or was "
                         "not written by gsph)")
    try:
        return group[name][()]
    except OSError as err:
        raise ValueError(f"{path}: dataset {full!r} is corrupted (its data fail the HDF5 "
                         f"checksum: {err}); use an earlier copy of the file") from err
