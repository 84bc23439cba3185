"""gsph-HDF5 v1 snapshots: a Gadget/SWIFT-flavoured layout (design notes §4).

``/Header`` (Gadget keys), ``/Units`` (the five SWIFT cgs keys), ``/PartType0`` (gas
fields, each with its unit exponents and a readable ``units`` string) and ``/gsph``
(provenance). Writes go to a temporary file that is renamed into place, so a crash during
a write never leaves a truncated snapshot behind.
"""
import json

import h5py
import numpy as np

from ._atomic import atomic_path
from ..units import QUANTITY_EXPONENTS, UnitSystem

__all__ = ["write", "read"]

# dataset name -> (snapshot variable, quantity kind)
_FIELDS = {
    "Coordinates": ("x", "length"),
    "Velocities": ("v", "velocity"),
    "Masses": ("m", "mass"),
    "InternalEnergy": ("u", "specific_energy"),
    "Density": ("rho", "density"),
    "Pressure": ("p", "pressure"),
    "SmoothingLength": ("h", "length"),
}


def write(ds, path):
    """Write a snapshot Dataset (from ``Simulation.snapshot()``) to ``path`` atomically."""
    with atomic_path(path) as tmp:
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
            us = UnitSystem.from_config(json.loads(ds.attrs["unit_system"]))
            ul, um, ut = us.cgs_factors()
            units = f.create_group("Units")
            for key, val in (("Unit length in cgs (U_L)", ul), ("Unit mass in cgs (U_M)", um),
                             ("Unit time in cgs (U_t)", ut), ("Unit current in cgs (U_I)", 1.0),
                             ("Unit temperature in cgs (U_T)", 1.0)):
                units.attrs[key] = float(val)
            dim = int(ds.attrs["dim"])
            part = f.create_group("PartType0")
            for name, (var, kind) in _FIELDS.items():
                el, em, et = QUANTITY_EXPONENTS(kind, dim)
                d = part.create_dataset(name, data=ds[var].values)
                d.attrs["U_L exponent"] = float(el)
                d.attrs["U_M exponent"] = float(em)
                d.attrs["U_t exponent"] = float(et)
                d.attrs["U_I exponent"] = 0.0
                d.attrs["U_T exponent"] = 0.0
                for key in ("units", "long_name", "description"):
                    d.attrs[key] = ds[var].attrs[key]
            part.create_dataset("ParticleIDs", data=ds["particle_id"].values)
            prov = f.create_group("gsph")
            prov.attrs["attrs"] = json.dumps({k: (v.item() if hasattr(v, "item") else v)
                                              for k, v in ds.attrs.items()})


def read(path):
    """Read a gsph-HDF5 snapshot back into an ``xarray.Dataset``."""
    import xarray as xr

    with h5py.File(path, "r") as f:
        if f["Header"].attrs.get("Code") != "gsph":
            raise ValueError(f"{path} is not a gsph snapshot (Header/Code is not 'gsph')")
        part = f["PartType0"]
        data = {}
        for name, (var, _) in _FIELDS.items():
            arr = part[name][()]
            dims = ("particle", "xyz") if arr.ndim == 2 else ("particle",)
            data[var] = (dims, arr, {k: part[name].attrs[k]
                                     for k in ("units", "long_name", "description")})
        attrs = json.loads(f["gsph"].attrs["attrs"])
        ids = part["ParticleIDs"][()]
    return xr.Dataset(data, coords={"particle_id": ("particle", ids), "xyz": ["x", "y", "z"]},
                      attrs=attrs)
