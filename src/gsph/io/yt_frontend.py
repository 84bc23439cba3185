"""The yt frontend for gsph-HDF5 snapshots.

gsph registers :class:`GsphHDF5Dataset` in yt's ``yt.frontends`` entry-point group, so a
plain ``yt.load(path)`` recognises a gsph snapshot (``/Header`` ``Code`` = 'gsph' and a
``/gsph`` provenance group; other Gadget files are left to yt's own frontends). It is yt's
Gadget-HDF5 frontend (the particle reading, the SPH index) with what the file knows:

* the domain and periodicity of the run's box: periodic dimensions load periodic (a
  uniform periodic box projects uniform up to its edges), walled ones end at the walls,
  and open ones reach far enough to hold every particle with its kernel;
* the code units of ``/Units``, gamma (``ds.gamma``) and the mean molecular weight
  (``ds.mu``, None when the run did not know it);
* the cubic-spline-equivalent smoothing length ``SmoothingLength`` (see
  :data:`gsph.io.snapshot.CUBIC_EQUIVALENT`) with yt's cubic kernel;
* the temperature ``Temperature``, T = (gamma - 1) mu m_H u / k_B, written when mu is
  known; without it yt gets no temperature field (yt's Gadget frontend would assume
  mu = 0.592 and gamma = 5/3).

Snapshots written before the box kinds were recorded (no ``box_kinds``) load as open boxes.
The file is verified (:func:`gsph.io.check`) before yt reads it; only 3D snapshots are
offered to yt, whose SPH particles are 3D.
"""
import json

import h5py
import numpy as np
from yt.frontends.gadget.api import GadgetFieldInfo, GadgetHDF5Dataset

from .snapshot import _UNIT_KEYS, _code, check

__all__ = ["GsphHDF5Dataset", "GsphFieldInfo"]


class GsphFieldInfo(GadgetFieldInfo):
    """Gadget's SPH fields, gsph's Gaussian width and pressure, and the file's temperature
    only."""

    known_particle_fields = GadgetFieldInfo.known_particle_fields + (
        ("GaussianWidth", ("code_length", [], None)),
        ("Pressure", ("code_pressure", ["pressure"], None)),
    )

    def setup_gas_particle_fields(self, ptype):
        """("gas", "pressure") from the file's SPH pressure, and the temperature aliases
        of its ``Temperature`` (none without it)."""
        self.alias(("gas", "pressure"), (ptype, "Pressure"))
        if (ptype, "Temperature") in self.ds.field_list:
            super().setup_gas_particle_fields(ptype)


class GsphHDF5Dataset(GadgetHDF5Dataset):
    """A 3D gsph-HDF5 snapshot in yt (module docstring); open it with ``yt.load(path)``.

    Raises
    ------
    ValueError
        If the file fails :func:`gsph.io.check` or is not a 3D snapshot.
    """

    _field_info_class = GsphFieldInfo

    def __init__(self, filename, dataset_type="gadget_hdf5", index_order=None,
                 index_filename=None, unit_system="cgs", default_species_fields=None):
        if self._instantiated:
            return
        problems = check(filename)
        if problems:
            raise ValueError(f"{filename} is not a valid gsph snapshot: " + "; ".join(problems))
        with h5py.File(filename, "r") as f:
            self._gsph = json.loads(f["gsph"].attrs["attrs"])
            self._cgs = [float(np.ravel(f["Units"].attrs[k])[0]) for k in _UNIT_KEYS[:3]]
        if int(self._gsph["dim"]) != 3:
            raise ValueError(f"{filename} is a {self._gsph['dim']}D snapshot; yt treats SPH "
                             "particles as 3D (its density units would be wrong): use "
                             "gsph.io.read instead")
        super().__init__(filename, dataset_type, index_order=index_order,
                         index_filename=index_filename, kernel_name="cubic",
                         unit_system=unit_system,
                         default_species_fields=default_species_fields)
        self.gamma = float(self._gsph["gamma"])
        self.mu = self._gsph.get("mu")

    def _parse_parameter_file(self):
        super()._parse_parameter_file()
        lo, hi = (np.array(self._gsph[k], dtype=float) for k in ("box_lo", "box_hi"))
        kinds = np.array(self._gsph.get("box_kinds", ["open"] * 3))
        if (kinds == "open").any():
            with h5py.File(self.parameter_filename, "r") as f:
                x = f["PartType0/Coordinates"][()]
                support = f["PartType0/SmoothingLength"][()][:, None]
            lo = np.where(kinds == "open", np.minimum(lo, (x - support).min(axis=0)), lo)
            hi = np.where(kinds == "open", np.maximum(hi, (x + support).max(axis=0)), hi)
        self.domain_left_edge, self.domain_right_edge = lo, hi
        self._periodicity = tuple(bool(k == "periodic") for k in kinds)
        ul, um, ut = self._cgs
        self._unit_base = {"UnitLength_in_cm": ul, "UnitMass_in_g": um,
                           "UnitVelocity_in_cm_per_s": ul / ut,
                           "UnitEnergy_in_cgs": um * (ul / ut) ** 2}

    @classmethod
    def _is_valid(cls, filename, *args, **kwargs):
        try:
            with h5py.File(filename, "r") as f:
                return _code(f) == "gsph" and "gsph" in f
        except (OSError, TypeError, ValueError):  # not an HDF5 file, or not a file
            return False
