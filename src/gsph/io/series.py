"""The snapshots of a run as one ``xarray.Dataset`` along ``time``.

Outputs: ``Simulation.run(t_end, snapshot_every=dt)`` writes gsph-HDF5 snapshots at
t0, t0 + dt, t0 + 2 dt, ... exactly, and :func:`open_series` opens them together:

>>> import gsph, os, tempfile
>>> d = tempfile.mkdtemp()
>>> sim = gsph.Simulation(gsph.problems.sod(n=20))
>>> sim.run(0.02, snapshot_every=0.01, snapshot_path=os.path.join(d, "s_{index:03d}.h5"),
...         progress=False)
>>> ds = gsph.io.open_series(os.path.join(d, "s_*.h5"))
>>> ds["time"].values.tolist(), dict(ds["rho"].sizes)
([0.0, 0.01, 0.02], {'time': 3, 'particle': 22})
"""
import glob
import importlib.util
import json
import os

import h5py
import numpy as np

from ._atomic import read_dataset
from .snapshot import _FIELDS, _OPTIONAL, _SPECIES_PREFIX, _attributes_problem, _variable

__all__ = ["open_series"]

#: Snapshot attrs that change from one snapshot to the next: variables along ``time``
#: (where every snapshot has them), not attrs of the series.
_PER_SNAPSHOT = {"step": ("step number", None),
                 "output_index": ("snapshot index ({index} of run()'s snapshot_path)", None),
                 "output_time": ("output time t0 + k snapshot_every", "time_units"),
                 "E_radiated": ("energy radiated by cooling since the start",
                                "E_radiated_units")}


class _Field:
    """One dataset of one snapshot, read (its checksum verified) when indexed."""

    def __init__(self, path, dataset, shape, dtype):
        self.path, self.dataset = path, dataset
        self.shape, self.dtype, self.ndim = shape, dtype, len(shape)

    def __getitem__(self, key):
        with h5py.File(self.path, "r") as f:
            return read_dataset(f["PartType0"], self.dataset, self.path)[key]


def _paths(paths):
    """The snapshot files named by a glob pattern, a path or a sequence of paths."""
    if isinstance(paths, (str, bytes, os.PathLike)):
        pattern = os.fsdecode(paths)
        found = sorted(glob.glob(pattern)) if any(c in pattern for c in "*?[") else [pattern]
        if not found:
            raise FileNotFoundError(f"no snapshot matches {pattern!r}")
    else:
        found = [os.fsdecode(p) for p in paths]
        if not found:
            raise ValueError("open_series needs at least one snapshot path")
    return found


def _scan(path):
    """A snapshot's attrs, particle ids and its fields {variable: (dataset, shape, dtype,
    attrs)}, reading no particle data but the ids."""
    try:
        f = h5py.File(path, "r")
    except OSError as err:
        raise type(err)(f"cannot open {path} as a gsph snapshot: {err}") from err
    with f:
        missing = [d for d in _FIELDS if d not in f.get("PartType0", {})]
        problem = _attributes_problem(f) or (f"it lacks /PartType0/{missing[0]}" if missing
                                             else None)
        if problem:
            raise ValueError(f"{path} is not a valid gsph snapshot: {problem}")
        part = f["PartType0"]
        fields = {_variable(d): (d, part[d].shape, part[d].dtype,
                                 {k: part[d].attrs[k] for k in ("units", "long_name",
                                                                "description")})
                  for d in list(_FIELDS) + sorted(d for d in part if d in _OPTIONAL
                                                  or d.startswith(_SPECIES_PREFIX[1]))}
        ids = read_dataset(part, "ParticleIDs", path)
        attrs = json.loads(f["gsph"].attrs["attrs"])
    if len(np.unique(ids)) != len(ids):
        raise ValueError(f"{path}: its particle_ids are not unique, so its particles cannot "
                         "be matched with other snapshots'")
    return attrs, ids, fields


def _check_same_run(first, other):
    """ValueError naming both files where snapshot ``other`` has other particles, fields,
    dimension or units than ``first`` (each a (path, attrs, sorted ids, fields) tuple)."""
    (p0, a0, ids0, f0), (p1, a1, ids1, f1) = first, other
    if not np.array_equal(ids0, ids1):
        gone, new = np.setdiff1d(ids0, ids1).size, np.setdiff1d(ids1, ids0).size
        raise ValueError(f"{p1} holds other particles than {p0} ({len(ids1)} against "
                         f"{len(ids0)}; {new} particle_ids not in {p0}, {gone} of its "
                         "missing): open_series needs one particle set in every snapshot; "
                         "read snapshots whose particles change one by one with "
                         "gsph.io.read")
    for key in ("dim", "unit_system"):
        if a0.get(key) != a1.get(key):
            raise ValueError(f"{p1} has {key} {a1.get(key)!r}, {p0} {a0.get(key)!r}: "
                             "snapshots of different runs")
    shapes0 = {k: v[1][1:] for k, v in f0.items()}
    shapes1 = {k: v[1][1:] for k, v in f1.items()}
    if shapes0 != shapes1:
        raise ValueError(f"{p1} has the fields {sorted(shapes1)}, {p0} {sorted(shapes0)} "
                         "(or other shapes): snapshots of different runs")


def open_series(paths, lazy=None):
    """Open the snapshots of one run as one ``xarray.Dataset`` along ``time``.

    Parameters
    ----------
    paths : str, path-like or sequence of them
        A glob pattern (``"run/snapshot_*.h5"``), one file, or a list of files; they are
        ordered by their time.
    lazy : bool or None
        True: every field is a dask array, one chunk per snapshot, read (its checksum
        verified) only when computed, so a run larger than memory opens at once (needs
        dask: ``pip install 'gsph[dask]'``); False: every file is read now into numpy
        arrays; None (default): lazy where dask is installed, else read now.

    Returns
    -------
    xarray.Dataset
        The snapshot fields on dims ("time", "particle"[, "xyz"]), particles sorted by
        ``particle_id`` (a coordinate with an index: ``ds.sel(particle_id=7)``);
        ``time`` in the run's time units; ``file`` (the path), ``step`` and, where every
        snapshot has them, ``output_index``, ``output_time`` and ``E_radiated`` along
        ``time``; the first snapshot's other attrs.

    Raises
    ------
    ValueError
        A file that is not a valid gsph snapshot, snapshots with different particles
        (matched by ``particle_id``), fields, dimension or unit system, or two at one time.
    """
    import xarray as xr

    if lazy is None:
        lazy = importlib.util.find_spec("dask") is not None
    if lazy:
        try:
            import dask.array as da
            from dask.base import tokenize
        except ImportError as err:
            raise ImportError("open_series(lazy=True) needs dask: pip install 'gsph[dask]' "
                              "(or pass lazy=False to read every snapshot now)") from err
    snaps = sorted(((path, *_scan(path)) for path in _paths(paths)),
                   key=lambda snap: snap[1]["time"])
    ordered = [(p, a, np.sort(ids), f) for p, a, ids, f in snaps]
    for prev, snap in zip(ordered, ordered[1:]):
        _check_same_run(ordered[0], snap)
        if snap[1]["time"] == prev[1]["time"]:
            raise ValueError(f"{prev[0]} and {snap[0]} are both at time {snap[1]['time']!r}: "
                             "snapshots of one run have one time each")
    orders = [np.argsort(ids) for _, _, ids, _ in snaps]
    orders = [None if np.array_equal(o, np.arange(len(o))) else o for o in orders]
    data = {}
    for var, (_, shape0, _, var_attrs) in snaps[0][3].items():
        arrays = []
        for (path, _, _, fields), order in zip(snaps, orders):
            dataset, shape, dtype, _ = fields[var]
            field = _Field(path, dataset, shape, dtype)
            if lazy:
                name = "gsph-" + tokenize(path, os.stat(path).st_mtime_ns, dataset)
                arr = da.from_array(field, chunks=shape, name=name,
                                    meta=np.empty((0,) * len(shape), dtype))
            else:
                arr = field[()]
            arrays.append(arr if order is None else arr[order])
        dims = ("time", "particle", "xyz")[:len(shape0) + 1]
        data[var] = (dims, (da.stack if lazy else np.stack)(arrays), var_attrs)
    first = snaps[0][1]
    for key, (long_name, units_key) in _PER_SNAPSHOT.items():
        if all(key in a for _, a, _, _ in snaps):
            extra = {"units": first[units_key]} if units_key in first else {}
            data[key] = ("time", np.array([a[key] for _, a, _, _ in snaps]),
                         {"long_name": long_name, **extra})
    ds = xr.Dataset(data, coords={"time": ("time", [a["time"] for _, a, _, _ in snaps],
                                           {"long_name": "time",
                                            "units": first.get("time_units", "")}),
                                  "file": ("time", [p for p, _, _, _ in snaps]),
                                  "particle_id": ("particle", ordered[0][2]),
                                  "xyz": ["x", "y", "z"]},
                    attrs={k: v for k, v in first.items()
                           if k != "time" and k not in _PER_SNAPSHOT})
    return ds.set_xindex("particle_id")
