"""Bit-exact checkpoints: the full state of a Simulation in one HDF5 file.

Particles are stored at full float64 precision together with time, step, the last step,
the diagnostics history, the scene (box, equation of state, mean molecular weight,
reference solution), the scheme's and physics modules' options, species abundances and the
unit system, so that ``Simulation.restart`` continues exactly
where the run stopped: N steps + restart + N steps end bitwise identical to 2N steps.
The metadata also hold the output schedule of ``run(snapshot_every=...)`` (``outputs``:
next snapshot index, time of the last snapshot, t0, every and the next k) and, for
cooling runs, the energy radiated (``E_radiated``, also ``history/E_radiated``); files
without them restart with no schedule and E_radiated counted from the restart.
Writes are atomic (temporary file, then rename) and refuse a write-protected file unless
``overwrite=True``.

Integrity (format ``gsph-checkpoint-3``): every dataset carries an HDF5 fletcher32
checksum and the ``meta`` attribute (JSON) its SHA-256 in ``meta_sha256``; reading
verifies both, then checks the contents (finite, non-negative time and last step, a
non-negative integer step count, finite particle arrays of one length). Files of format
``gsph-checkpoint-2`` (no checksums) are read with a warning and the same content checks.
Reading imports nothing: the hooks that the metadata name are the caller's to resolve.
"""
import json
import numbers
import os
import warnings

import h5py
import numpy as np

from ._atomic import atomic_path, create_dataset, digest, read_dataset

__all__ = ["write_checkpoint", "read_checkpoint", "FORMAT"]

FORMAT = "gsph-checkpoint-3"
_UNVERIFIED = "gsph-checkpoint-2"  # same layout, written before checksums
_ARRAYS = ("pos", "vel", "mass", "u", "h", "ids")
_META_KEYS = ("time", "step_count", "last_dt", "scene", "hydro", "units")


def write_checkpoint(sim, path, overwrite=False):
    """Write the full state of ``sim`` to ``path`` (atomically); ``overwrite=True`` replaces
    a write-protected file."""
    from .. import __version__

    meta = {"format": FORMAT, "gsph_version": __version__, "time": sim.time,
            "step_count": sim.step_count, "last_dt": sim.last_dt,
            "scene": {"name": sim.scene.name, "gamma": sim.gamma, "mu": sim.scene.mu,
                      "dim": sim.dim,
                      "box": sim.box.config(), "reference": sim.scene.reference,
                      "t_end": sim.scene.t_end},
            "hydro": None if sim.hydro is None else sim.hydro.config(),
            "units": sim.units.config(), "outputs": dict(sim._outputs),
            "timesteps": sim.timesteps, "particle_updates": sim.particle_updates}
    if sim.cooling is not None:
        meta["E_radiated"] = sim.E_radiated
    for name in ("gravity", "cooling", "chemistry"):
        module = getattr(sim, name)
        meta[name] = None if module is None else module.config()
    text = json.dumps(meta)
    with atomic_path(path, overwrite=overwrite) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["meta"] = text
        f.attrs["meta_sha256"] = digest(text)
        g = f.create_group("state")
        for name in _ARRAYS:
            create_dataset(g, name, getattr(sim, name))
        if sim.abundances is not None:
            create_dataset(g, "abundances", sim.abundances)
        hist = f.create_group("history")
        rows = sim._history
        create_dataset(hist, "scalars", [[r[0], r[1], r[2], r[3], r[5], r[6], r[7], r[8]]
                                         for r in rows])
        create_dataset(hist, "momentum", [r[4] for r in rows])
        if sim.cooling is not None:
            create_dataset(hist, "E_radiated", [r[9] for r in rows])


def read_checkpoint(path):
    """Read a checkpoint: ``(meta, state, history)`` with plain dicts and arrays.

    Raises a ValueError naming the file and the field when a checksum fails or the contents
    are invalid (module docstring).
    """
    path = os.fsdecode(path)
    try:
        f = h5py.File(path, "r")
    except OSError as err:
        raise type(err)(f"cannot open {path} as an HDF5 checkpoint: {err}") from err
    with f:
        meta = _meta(f, path)
        names = _ARRAYS + (("abundances",) if "abundances" in f["state"] else ())
        state = {name: read_dataset(f["state"], name, path) for name in names}
        scal = read_dataset(f, "history/scalars", path)
        mom = read_dataset(f, "history/momentum", path)
        rad = read_dataset(f, "history/E_radiated", path) if "E_radiated" in f["history"] \
            else np.zeros(len(scal))
    _check_state(state, path)
    if len(scal) and (scal.shape[1:] != (8,) or mom.shape != (len(scal), 3)
                      or rad.shape != (len(scal),) or not np.all(np.isfinite(scal[:, 1]))):
        raise ValueError(f"{path}: the history datasets are invalid (shapes {scal.shape}, "
                         f"{mom.shape} and {rad.shape}, or a non-finite step number)")
    history = [(r[0], int(r[1]), r[2], r[3], m, r[4], r[5], r[6], r[7], e)
               for r, m, e in zip(scal, mom, rad)]
    return meta, state, history


def _meta(f, path):
    """The verified and checked ``meta`` dict of open checkpoint ``f``."""
    if "meta" not in f.attrs or "state" not in f:
        raise ValueError(f"{path} is not a gsph checkpoint (no 'meta' attribute or 'state' "
                         "group)")
    text = f.attrs["meta"]
    text = text.decode() if isinstance(text, bytes) else str(text)
    try:
        meta = json.loads(text)
    except ValueError as err:
        raise ValueError(f"{path}: the 'meta' attribute is not valid JSON ({err}); the file "
                         "is corrupted") from err
    fmt = meta.get("format") if isinstance(meta, dict) else None
    if fmt == FORMAT:
        stored = f.attrs.get("meta_sha256")
        stored = stored.decode() if isinstance(stored, bytes) else stored
        if stored != digest(text):
            raise ValueError(f"{path}: the 'meta' attribute does not match its SHA-256 "
                             "('meta_sha256'): the file was altered or is corrupted; use an "
                             "earlier copy")
    elif fmt == _UNVERIFIED:
        warnings.warn(f"{path} is a {_UNVERIFIED} file, written without checksums: read "
                      "unverified; write a new checkpoint to get them", stacklevel=3)
    else:
        raise ValueError(f"{path}: unknown checkpoint format {fmt!r} (this gsph reads "
                         f"{FORMAT!r} and {_UNVERIFIED!r})")
    missing = [k for k in _META_KEYS if k not in meta]
    if missing:
        raise ValueError(f"{path}: the checkpoint metadata lack {missing}")
    for key in ("time", "last_dt"):
        val = meta[key]
        if (not isinstance(val, numbers.Real) or isinstance(val, bool)
                or not np.isfinite(val) or val < 0):
            raise ValueError(f"{path}: checkpoint {key} = {val!r}; it must be a finite "
                             "number >= 0")
    n = meta["step_count"]
    if not _is_count(n):
        raise ValueError(f"{path}: checkpoint step_count = {n!r}; it must be an integer >= 0")
    _check_outputs(meta, path)
    return meta


def _is_number(val):
    """A finite real number, not a bool."""
    return isinstance(val, numbers.Real) and not isinstance(val, bool) and np.isfinite(val)


def _is_count(val):
    """An integer >= 0, not a bool."""
    return isinstance(val, numbers.Integral) and not isinstance(val, bool) and val >= 0


def _check_outputs(meta, path):
    """Refuse an invalid ``E_radiated`` or output schedule (see the module docstring)."""
    if "E_radiated" in meta and not _is_number(meta["E_radiated"]):
        raise ValueError(f"{path}: checkpoint E_radiated = {meta['E_radiated']!r}; it must "
                         "be a finite number")
    if meta.get("timesteps", "global") not in ("global", "individual"):
        raise ValueError(f"{path}: checkpoint timesteps = {meta['timesteps']!r}; expected "
                         "'global' or 'individual'")
    if not _is_count(meta.get("particle_updates", 0)):
        raise ValueError(f"{path}: checkpoint particle_updates = "
                         f"{meta['particle_updates']!r}; it must be an integer >= 0")
    out = meta.get("outputs", {})
    if not (isinstance(out, dict) and _valid_schedule(out)):
        raise ValueError(f"{path}: checkpoint outputs = {out!r}; expected non-negative "
                         "integers index and next, and finite last_time, t0 and every (or "
                         "null; every > 0)")


def _valid_schedule(out):
    """Whether ``out`` holds only valid output-schedule entries."""
    counts = [out.get(k, 0) for k in ("index", "next")]
    last, t0, every = (out.get(k) for k in ("last_time", "t0", "every"))
    return (set(out) <= {"index", "last_time", "t0", "every", "next"}
            and all(_is_count(c) for c in counts)
            and all(t is None or _is_number(t) for t in (last, t0, every))
            and (t0 is None) == (every is None) and (every is None or every > 0))


def _check_state(state, path):
    """Refuse particle arrays of inconsistent shapes, of the wrong type, or with NaN or inf."""
    mass = state["mass"]
    if mass.ndim != 1:
        raise ValueError(f"{path}: state/mass has shape {mass.shape}, expected (N,)")
    n = len(mass)
    shapes = {"pos": (n, 3), "vel": (n, 3), "mass": (n,), "u": (n,), "h": (n,), "ids": (n,)}
    for name, arr in state.items():
        want = shapes.get(name, (n, arr.shape[-1] if arr.ndim == 2 else "n_species"))
        if arr.shape != want:
            raise ValueError(f"{path}: state/{name} has shape {arr.shape}, expected {want} "
                             f"({n} particles in state/mass)")
        kinds = "iu" if name == "ids" else "f"
        if arr.dtype.kind not in kinds:
            raise ValueError(f"{path}: state/{name} has dtype {arr.dtype}, expected "
                             f"{'integers' if name == 'ids' else 'floating point'}")
        if kinds == "f" and not np.all(np.isfinite(arr)):
            bad = ~np.isfinite(arr.reshape(n, -1)).all(axis=1)
            raise ValueError(f"{path}: state/{name} holds NaN or inf (first bad particle "
                             f"{int(np.argmax(bad))})")
