"""gsph-HDF5 v1 snapshots: a Gadget/SWIFT-flavoured layout (design notes §4).

``/Header`` (Gadget keys), ``/Units`` (the five SWIFT cgs keys), ``/PartType0`` (gas
fields, each with its unit exponents and a readable ``units`` string) and ``/gsph``
(provenance). Writes go to a temporary file that is renamed into place, so a crash during
a write never leaves a truncated snapshot behind.
"""
import json
import os
import tempfile

import h5py
import numpy as np

__all__ = ["write", "read"]

# dataset name -> (snapshot variable, exponents of (L, M, t), long name)
_FIELDS = {
    "Coordinates": ("x", (1, 0, 0), "position"),
    "Velocities": ("v", (1, 0, -1), "velocity"),
    "Masses": ("m", (0, 1, 0), "mass"),
    "InternalEnergy": ("u", (2, 0, -2), "specific internal energy"),
    "Density": ("rho", (-3, 1, 0), "density"),
    "Pressure": ("p", (-1, 1, -2), "pressure"),
    "SmoothingLength": ("h", (1, 0, 0), "smoothing length"),
}


def write(ds, path):
    """Write a snapshot Dataset (from ``Simulation.snapshot()``) to ``path`` atomically."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(suffix=".h5.tmp", dir=folder)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            n = ds.sizes["particle"]
            hdr = f.create_group("Header")
            hdr.attrs["Code"] = "gsph"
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
            units = f.create_group("Units")
            for key in ("Unit length in cgs (U_L)", "Unit mass in cgs (U_M)",
                        "Unit time in cgs (U_t)", "Unit current in cgs (U_I)",
                        "Unit temperature in cgs (U_T)"):
                units.attrs[key] = 1.0
            part = f.create_group("PartType0")
            for name, (var, (el, em, et), long_name) in _FIELDS.items():
                d = part.create_dataset(name, data=ds[var].values)
                d.attrs["U_L exponent"] = float(el)
                d.attrs["U_M exponent"] = float(em)
                d.attrs["U_t exponent"] = float(et)
                d.attrs["U_I exponent"] = 0.0
                d.attrs["U_T exponent"] = 0.0
                d.attrs["units"] = ds[var].attrs.get("units", "")
                d.attrs["long_name"] = long_name
            part.create_dataset("ParticleIDs", data=ds["particle_id"].values)
            prov = f.create_group("gsph")
            prov.attrs["attrs"] = json.dumps({k: (v.item() if hasattr(v, "item") else v)
                                              for k, v in ds.attrs.items()})
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def read(path):
    """Read a gsph-HDF5 snapshot back into an ``xarray.Dataset``."""
    import xarray as xr

    with h5py.File(path, "r") as f:
        if f["Header"].attrs.get("Code") != "gsph":
            raise ValueError(f"{path} is not a gsph snapshot (Header/Code is not 'gsph')")
        part = f["PartType0"]
        data = {}
        for name, (var, _, long_name) in _FIELDS.items():
            arr = part[name][()]
            dims = ("particle", "xyz") if arr.ndim == 2 else ("particle",)
            data[var] = (dims, arr, {"units": part[name].attrs["units"], "long_name": long_name})
        attrs = json.loads(f["gsph"].attrs["attrs"])
        ids = part["ParticleIDs"][()]
    return xr.Dataset(data, coords={"particle_id": ("particle", ids), "xyz": ["x", "y", "z"]},
                      attrs=attrs)
