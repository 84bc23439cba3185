"""gsph-HDF5 v1 snapshots: a Gadget/SWIFT-flavoured layout (design notes §4).

``/Header`` (Gadget keys), ``/Units`` (the five SWIFT cgs keys), ``/PartType0`` (gas
fields, each with its unit exponents and a readable ``units`` string) and ``/gsph``
(provenance). Writes go to a temporary file that is renamed into place, so a crash during
a write never leaves a truncated snapshot behind; a write-protected file is replaced only
with ``overwrite=True``.

Every dataset carries an HDF5 fletcher32 checksum, and ``/gsph`` the SHA-256 of all the
file's attributes (header, units, field units, provenance) in ``attributes_sha256``:
:func:`read` refuses, and :func:`check` reports, a corrupted dataset or attribute. Snapshots
written before the checksums (no ``attributes_sha256``) are read unverified.
"""
import json
import os

import h5py
import numpy as np

from ._atomic import atomic_path, attributes_digest, create_dataset, read_dataset
from ..units import QUANTITY_EXPONENTS, UnitSystem

__all__ = ["write", "read", "check", "yt_load"]

# dataset name -> (snapshot variable, quantity kind)
_FIELDS = {
    "Coordinates": ("x", "length"),
    "Velocities": ("v", "velocity"),
    "Masses": ("m", "mass"),
    "InternalEnergy": ("u", "specific_energy"),
    "Density": ("rho", "density"),
    "Pressure": ("p", "pressure"),
    "GaussianWidth": ("h", "length"),
}

#: Fields present only in runs that call for them: self-gravity's potential, the
#: temperature (when the mean molecular weight is known), and one dataset per chemical
#: species (snapshot variable ``x_<name>`` <-> ``Abundance_<name>``).
_OPTIONAL = {"Potential": ("phi", "specific_energy"),
             "Temperature": ("temperature", "temperature")}
_SPECIES_PREFIX = ("x_", "Abundance_")

#: Where the SHA-256 of all the file's other attributes is stored (object, attribute).
_DIGEST = ("/gsph", "attributes_sha256")


def _optional_fields(names):
    """(dataset, variable, kind) of the optional fields among snapshot variables ``names``."""
    out = [(d, var, kind) for d, (var, kind) in _OPTIONAL.items() if var in names]
    out += [(_SPECIES_PREFIX[1] + v[len(_SPECIES_PREFIX[0]):], v, "dimensionless")
            for v in names if v.startswith(_SPECIES_PREFIX[0])]
    return out


def _exponents(kind, dim):
    """The SWIFT unit exponents (U_L, U_M, U_t, U_I, U_T) of quantity ``kind``."""
    if kind == "temperature":
        return 0.0, 0.0, 0.0, 0.0, 1.0
    return tuple(float(e) for e in QUANTITY_EXPONENTS(kind, dim)) + (0.0, 0.0)


def _code(f):
    """The ``/Header`` ``Code`` of open HDF5 file ``f`` as text ('' when there is none)."""
    code = f["Header"].attrs.get("Code", b"") if "Header" in f else b""
    return code.decode() if isinstance(code, bytes) else str(code)


def _variable(dataset):
    """The snapshot variable stored in PartType0 dataset ``dataset``."""
    if dataset.startswith(_SPECIES_PREFIX[1]):
        return _SPECIES_PREFIX[0] + dataset[len(_SPECIES_PREFIX[1]):]
    return {**_FIELDS, **_OPTIONAL}[dataset][0]


#: Compact-support radius of yt's cubic spline with the second moment of the Gaussian of
#: width h (3D: <r^2> = 3h^2/2 against 9H^2/40): H = sqrt(20/3) h.
CUBIC_EQUIVALENT = (20.0 / 3.0) ** 0.5


def write(ds, path, overwrite=False):
    """Write a snapshot Dataset (from ``Simulation.snapshot()``) to ``path`` atomically;
    ``overwrite=True`` replaces a write-protected file."""
    with atomic_path(path, overwrite=overwrite) as tmp:
        with h5py.File(tmp, "w") as f:
            n = ds.sizes["particle"]
            hdr = f.create_group("Header")
            hdr.attrs["Code"] = np.bytes_("gsph")  # fixed-length ASCII, as yt expects
            hdr.attrs["gsph_version"] = ds.attrs.get("gsph_version", "")
            npart = np.array([n, 0, 0, 0, 0, 0], dtype=np.uint32)
            hdr.attrs["NumPart_ThisFile"] = npart
            hdr.attrs["NumPart_Total"] = npart
            hdr.attrs["NumPart_Total_HighWord"] = np.zeros(6, dtype=np.uint32)
            hdr.attrs["MassTable"] = np.zeros(6)
            hdr.attrs["NumFilesPerSnapshot"] = 1
            hdr.attrs["Flag_Entropy_ICs"] = 0
            hdr.attrs["Time"] = float(ds.attrs["time"])
            hdr.attrs["Redshift"] = 0.0
            hdr.attrs["Scale-factor"] = 1.0
            hdr.attrs["Dimension"] = int(ds.attrs["dim"])
            hdr.attrs["BoxSize"] = float(ds.attrs["box_size"])
            us = UnitSystem.from_config(json.loads(ds.attrs["unit_system"]))
            ul, um, ut = us.cgs_factors()
            units = f.create_group("Units")
            for key, val in (("Unit length in cgs (U_L)", ul), ("Unit mass in cgs (U_M)", um),
                             ("Unit time in cgs (U_t)", ut), ("Unit current in cgs (U_I)", 1.0),
                             ("Unit temperature in cgs (U_T)", 1.0)):
                units.attrs[key] = np.array([float(val)])  # shape (1,), as SWIFT writes
            dim = int(ds.attrs["dim"])
            part = f.create_group("PartType0")
            fields = [(d, var, kind) for d, (var, kind) in _FIELDS.items()]
            for name, var, kind in fields + _optional_fields(list(ds.data_vars)):
                d = create_dataset(part, name, ds[var].values)
                for key, e in zip(("U_L", "U_M", "U_t", "U_I", "U_T"), _exponents(kind, dim)):
                    d.attrs[f"{key} exponent"] = e
                for key in ("units", "long_name", "description"):
                    d.attrs[key] = ds[var].attrs[key]
            d = create_dataset(part, "SmoothingLength", CUBIC_EQUIVALENT * ds["h"].values)
            d.attrs.update({k: v for k, v in part["GaussianWidth"].attrs.items()
                            if k != "description"})
            d.attrs["kernel"] = "cubic"
            d.attrs["gsph_kernel"] = str(ds.attrs.get("kernel", ""))
            d.attrs["description"] = ("compact-support radius H of the cubic spline with the "
                                      "second moment of gsph's Gaussian: H = sqrt(20/3) h; "
                                      "the Gaussian width h is GaussianWidth; the run's "
                                      "kernel (gsph_kernel) has that second moment in 3D")
            create_dataset(part, "ParticleIDs", ds["particle_id"].values)
            prov = f.create_group("gsph")
            prov.attrs["attrs"] = json.dumps({k: (v.item() if hasattr(v, "item") else v)
                                              for k, v in ds.attrs.items()})
            prov.attrs[_DIGEST[1]] = attributes_digest(f, _DIGEST)


def read(path):
    """Read a gsph-HDF5 snapshot back into an ``xarray.Dataset``; a ValueError naming the
    file and the dataset when a checksum fails."""
    import xarray as xr

    path = os.fsdecode(path)
    with h5py.File(path, "r") as f:
        if _code(f) != "gsph":
            raise ValueError(f"{path} is not a gsph snapshot (Header/Code is not 'gsph')")
        part = f["PartType0"]
        data = {}
        optional = [d for d in part if d in _OPTIONAL or d.startswith(_SPECIES_PREFIX[1])]
        for name in list(_FIELDS) + optional:
            var = _variable(name)
            arr = read_dataset(part, name, path)
            dims = ("particle", "xyz") if arr.ndim == 2 else ("particle",)
            data[var] = (dims, arr, {k: part[name].attrs[k]
                                     for k in ("units", "long_name", "description")})
        problem = _attributes_problem(f)
        if problem:
            raise ValueError(f"{path}: {problem}")
        attrs = json.loads(f["gsph"].attrs["attrs"])
        ids = read_dataset(part, "ParticleIDs", path)
    return xr.Dataset(data, coords={"particle_id": ("particle", ids), "xyz": ["x", "y", "z"]},
                      attrs=attrs)


_HEADER_KEYS = ("Code", "NumPart_ThisFile", "NumPart_Total", "NumPart_Total_HighWord",
                "MassTable", "NumFilesPerSnapshot", "Flag_Entropy_ICs", "BoxSize", "Time",
                "Redshift", "Scale-factor", "Dimension")
_UNIT_KEYS = ("Unit length in cgs (U_L)", "Unit mass in cgs (U_M)", "Unit time in cgs (U_t)",
              "Unit current in cgs (U_I)", "Unit temperature in cgs (U_T)")
_FORBIDDEN = ("Config", "Constants", "FOF", "Group", "Subhalo", "Policy")


def _attributes_problem(f):
    """What is wrong with the provenance and attributes of open snapshot ``f``, or None."""
    if "gsph" not in f or "attrs" not in f["gsph"].attrs:
        return "missing /gsph provenance group or its 'attrs'"
    stored = f["gsph"].attrs.get(_DIGEST[1])
    stored = stored.decode() if isinstance(stored, bytes) else stored
    if stored is not None and stored != attributes_digest(f, _DIGEST):
        return (f"the attributes do not match their SHA-256 (/gsph {_DIGEST[1]}): the file "
                "was altered or is corrupted")
    return None


def check(path):
    """Validate the gsph-HDF5 v1 layout of ``path``; returns the list of problems found
    (empty when the file is valid)."""
    problems = []
    try:
        f = h5py.File(path, "r")
    except OSError as err:
        return [f"cannot open {path} as HDF5: {err}"]
    with f:
        for name in _FORBIDDEN:
            if name in f:
                problems.append(f"top-level group {name!r} must not exist (other readers "
                                "would take the file for another code's)")
        if "Header" not in f:
            return problems + ["missing /Header"]
        hdr = f["Header"].attrs
        problems += [f"/Header lacks {k!r}" for k in _HEADER_KEYS if k not in hdr]
        if _code(f) != "gsph":
            problems.append(f"/Header Code is {_code(f)!r}, expected 'gsph'")
        if "BoxSize" in hdr and np.ndim(hdr["BoxSize"]) != 0:
            problems.append("/Header BoxSize must be one value, not a vector")
        if "Units" not in f:
            problems.append("missing /Units")
        else:
            keys = set(f["Units"].attrs)
            if keys != set(_UNIT_KEYS):
                problems.append(f"/Units must hold exactly the five SWIFT keys, has {sorted(keys)}")
        if "PartType0" not in f:
            return problems + ["missing /PartType0"]
        part = f["PartType0"]
        n = int(hdr["NumPart_ThisFile"][0]) if "NumPart_ThisFile" in hdr else -1
        fields = list(_FIELDS) + ["SmoothingLength", "ParticleIDs"]
        problems += [f"/PartType0 lacks {name!r}" for name in fields if name not in part]
        fields += [d for d in part if d in _OPTIONAL or d.startswith(_SPECIES_PREFIX[1])]
        for name, d in part.items():
            if not isinstance(d, h5py.Dataset):
                continue
            try:
                arr = d[()]
            except OSError as err:
                problems.append(f"/PartType0/{name} is corrupted (its data fail the HDF5 "
                                f"checksum: {err})")
                continue
            if name not in fields:
                continue
            if d.shape[0] != n:
                problems.append(f"/PartType0/{name} has {d.shape[0]} rows, Header says {n}")
            if name != "ParticleIDs":
                for key in ("U_L exponent", "U_M exponent", "U_t exponent", "units"):
                    if key not in d.attrs:
                        problems.append(f"/PartType0/{name} lacks the attribute {key!r}")
                if not np.all(np.isfinite(arr)):
                    problems.append(f"/PartType0/{name} holds NaN or inf")
        for name in ("Coordinates", "Velocities"):
            if name in part and part[name].shape[1:] != (3,):
                problems.append(f"/PartType0/{name} must have shape (N, 3)")
        if "Metallicity" in part and part["Metallicity"].ndim == 1:
            problems.append("a 1-D /PartType0/Metallicity makes readers take the file for "
                            "another code's")
        problem = _attributes_problem(f)
        if problem:
            problems.append(problem)
    return problems


def yt_load(path, **kwargs):
    """Open a 3D gsph-HDF5 snapshot in yt: ``yt.load(path, **kwargs)`` with gsph's own
    frontend (:mod:`gsph.io.yt_frontend`), which takes the box, its periodicity, the
    units, gamma, mu and the kernel from the file.

    Needs ``pip install 'gsph[yt]'``; a ValueError for an invalid file or a snapshot that
    is not 3D.
    """
    try:
        import yt
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError("yt_load needs yt: pip install 'gsph[yt]'") from err
    from .yt_frontend import GsphHDF5Dataset  # registered also without the entry point

    path = os.fspath(path)
    if not GsphHDF5Dataset._is_valid(path):
        raise ValueError(f"{path} is not a gsph snapshot: " + "; ".join(check(path)))
    return yt.load(path, **kwargs)
