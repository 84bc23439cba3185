"""SPH images of snapshots: projections and slices onto a pixel grid, with the scheme's kernel.

A particle field A is the SPH interpolant A(r) = sum_j (m_j / rho_j) A_j W(r - r_j, h_j)
(Monaghan 1992, ARA&A 30, 543; Price 2007, PASA 24, 159, the SPLASH paper). An image samples
it at pixel centres:

* a **projection** (:func:`project`) integrates it along the line of sight,
  int A dz = sum_j (m_j / rho_j) A_j F(R), with F the line-of-sight integral of the
  kernel (Price 2007). For the truncated Gaussian of the scheme
  (:class:`gsph.kernels.Gaussian`, W = c_3 h^-3 exp(-r^2/h^2) for r < q_max h) it is
  analytic: F(R) = c_3 sqrt(pi) h^-2 exp(-R^2/h^2) erf(sqrt(q_max^2 - R^2/h^2)) for
  R < q_max h, which integrates over the plane to one exactly, truncation included. The
  projection of rho is the surface density sum_j m_j F(R);
* a **slice** (:func:`section`) takes the kernel in the plane at distance dz from the
  particle, F(R) = W(sqrt(R^2 + dz^2)), whose in-plane integral is
  c_3 pi h^-1 [exp(-dz^2/h^2) - exp(-q_max^2)] for the Gaussian;
* a **2D snapshot** has one image, the field map, with F = W (2D kernel).

Each particle's samples are renormalised so that they sum, times the pixel area, to the
exact integral of its F (one for projections and maps): a particle much smaller than a
pixel still deposits its whole mass (into the pixel that holds it when no pixel centre
lies within its support), and the pixel values of a projection times the pixel area add
up to the mass of the particles in the image to round-off. Particles whose support spans
more than 2^18 pixels are sampled without renormalisation (their sampling error,
measured, is below 2e-7). For the Wendland C4 and C6 kernels (Dehnen & Aly 2012, MNRAS 425,
1068; support radius H = q_max h, :mod:`gsph.kernels`) the line-of-sight integral is
computed by 24-point Gauss-Legendre quadrature.

The boundaries are those of the run (``ds.attrs["box_kinds"]``). Along a periodic axis
an image as wide as the box wraps its pixels around it, and a narrower or wider one
receives the periodic images of the particles. At a mirror wall the particles' mirror
images (normal velocity reversed) stand for the ghosts the scheme puts there
(:mod:`gsph.boundaries`), so that the field stays right up to the wall and the mass
inside the box stays inside; a projection along a walled axis needs none, as the mirror
images' column inside the box is the particles' column beyond the wall. The deposit is
serial, so images do not depend on the number of threads.
"""
import json
import math
import re
from typing import NamedTuple

import astropy.units as u
import numba
import numpy as np

from .kernels import GAUSSIAN_SHARP, Gaussian, WendlandC4, WendlandC6, wendland_shape
from .units import UnitSystem

__all__ = ["Image", "project", "section"]

#: Image axes (horizontal, vertical) for each line-of-sight axis, as yt draws them.
_PLANE = {0: (1, 2), 1: (2, 0), 2: (0, 1)}
_AXIS_NAMES = "xyz"

_GAUSSIAN = GAUSSIAN_SHARP  # kernel codes: a Wendland kernel's own (gsph.kernels)
_PROJECTION, _SLICE, _MAP = 0, 1, 2
#: Largest footprint (pixels) whose samples are renormalised; scratch size of the deposit.
_NORMALISE_MAX = 2 ** 18
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(24)


class Image(NamedTuple):
    """An SPH image: ``values[iy, ix]`` (row = vertical axis, as ``imshow(origin="lower")``
    draws it) and the pixel edges along the horizontal and vertical axes, all Quantities."""

    values: u.Quantity
    x_edges: u.Quantity
    y_edges: u.Quantity

    @property
    def extent(self):
        """(left, right, bottom, top) in the edges' unit, for matplotlib's ``imshow``."""
        return (float(self.x_edges[0].value), float(self.x_edges[-1].value),
                float(self.y_edges[0].value), float(self.y_edges[-1].value))


# ----------------------------------------------------------------------------- kernels
@numba.njit(cache=True)
def _wendland_f(q, kern):
    """Shape f(q) of the Wendland kernel with code ``kern`` for q < 1, else 0 (2D and 3D,
    :func:`gsph.kernels.wendland_shape`)."""
    return wendland_shape(q, kern, 3)[0]


@numba.njit(cache=True)
def _footprint(r2, h, dz2, kern, mode, norm, q_max2, nodes, weights):
    """Kernel footprint F at squared in-plane distance ``r2`` (see the module docstring);
    for a Wendland kernel (``kern`` its code) ``h`` is its support radius H."""
    h2 = h * h
    if kern == _GAUSSIAN:
        if mode == _PROJECTION:
            s = q_max2 - r2 / h2
            if s <= 0.0:
                return 0.0
            return norm * math.sqrt(math.pi) / h2 * math.exp(-r2 / h2) * math.erf(math.sqrt(s))
        q2 = (r2 + dz2) / h2
        if q2 >= q_max2:
            return 0.0
        scale = norm / (h2 * h) if mode == _SLICE else norm / h2
        return scale * math.exp(-q2)
    if mode == _PROJECTION:  # 2 int_0^zmax W dz: in z near the axis, else z = R sinh t
        if r2 >= h2:
            return 0.0
        rr = math.sqrt(r2)
        total = 0.0
        if rr < 3e-3 * h:  # W(z) is nearly a polynomial in z: quadrature error < 1e-13
            z_max = math.sqrt(h2 - r2)
            for k in range(nodes.size):
                z = 0.5 * z_max * (nodes[k] + 1.0)
                total += weights[k] * _wendland_f(math.sqrt(r2 + z * z) / h, kern)
            return norm / (h2 * h) * z_max * total
        t_max = math.acosh(h / rr)  # an entire integrand in t
        for k in range(nodes.size):
            c = math.cosh(0.5 * t_max * (nodes[k] + 1.0))
            total += weights[k] * _wendland_f(rr * c / h, kern) * rr * c
        return norm / (h2 * h) * t_max * total
    if mode == _SLICE:
        return norm / (h2 * h) * _wendland_f(math.sqrt(r2 + dz2) / h, kern)
    return norm / h2 * _wendland_f(math.sqrt(r2) / h, kern)


@numba.njit(cache=True)
def _integral(h, dz2, kern, mode, norm, q_max2, nodes, weights):
    """Exact integral of the footprint over the plane: one, or the slice's in-plane weight."""
    if mode != _SLICE:
        return 1.0
    if kern == _GAUSSIAN:
        return norm * math.pi / h * (math.exp(-dz2 / (h * h)) - math.exp(-q_max2))
    a = math.sqrt(dz2) / h  # 2 pi norm / h int_a^1 q f(q) dq (a polynomial: exact)
    total = 0.0
    for k in range(nodes.size):
        q = a + 0.5 * (1.0 - a) * (nodes[k] + 1.0)
        total += weights[k] * q * _wendland_f(q, kern)
    return math.pi * norm / h * (1.0 - a) * total


@numba.njit(cache=True)
def _pixel(i, n, wrap):
    """Pixel index of virtual index ``i``: wrapped, or -1 outside the image."""
    if wrap:
        return i % n
    return i if 0 <= i < n else -1


@numba.njit(cache=True)
def _deposit(px, py, dz, h, q, x0, dx, nx, wrap_x, y0, dy, ny, wrap_y, kern, mode, norm,
             q_max, nodes, weights):
    """Deposit particles onto an (nq, ny, nx) image, serially (thread-independent).

    ``px, py``: in-plane positions; ``dz``: distance to the slice plane (0 otherwise);
    ``q``: (n, nq) quantities (m, or m A / rho) multiplied by the footprint.
    """
    nq = q.shape[1]
    out = np.zeros((nq, ny, nx))
    scratch = np.empty(_NORMALISE_MAX)
    area = dx * dy
    q_max2 = q_max * q_max
    for j in range(px.shape[0]):
        hj = h[j]
        supp = q_max * hj
        dz2 = dz[j] * dz[j]
        target = _integral(hj, dz2, kern, mode, norm, q_max2, nodes, weights)
        u0 = (px[j] - x0) / dx - 0.5
        v0 = (py[j] - y0) / dy - 0.5
        i_lo, i_hi = math.ceil(u0 - supp / dx), math.floor(u0 + supp / dx)
        j_lo, j_hi = math.ceil(v0 - supp / dy), math.floor(v0 + supp / dy)
        nfoot = (i_hi - i_lo + 1) * (j_hi - j_lo + 1)
        if nfoot > _NORMALISE_MAX:  # huge particle: sample it, no renormalisation
            if not wrap_x:
                i_lo, i_hi = max(i_lo, 0), min(i_hi, nx - 1)
            if not wrap_y:
                j_lo, j_hi = max(j_lo, 0), min(j_hi, ny - 1)
            for jj in range(j_lo, j_hi + 1):
                ry = y0 + (jj + 0.5) * dy - py[j]
                row = _pixel(jj, ny, wrap_y)
                for ii in range(i_lo, i_hi + 1):
                    rx = x0 + (ii + 0.5) * dx - px[j]
                    f = _footprint(rx * rx + ry * ry, hj, dz2, kern, mode, norm, q_max2,
                                   nodes, weights)
                    col = _pixel(ii, nx, wrap_x)
                    for c in range(nq):
                        out[c, row, col] += q[j, c] * f
            continue
        total = 0.0
        k = 0
        for jj in range(j_lo, j_hi + 1):
            ry = y0 + (jj + 0.5) * dy - py[j]
            for ii in range(i_lo, i_hi + 1):
                rx = x0 + (ii + 0.5) * dx - px[j]
                f = _footprint(rx * rx + ry * ry, hj, dz2, kern, mode, norm, q_max2,
                               nodes, weights)
                scratch[k] = f
                total += f
                k += 1
        if total == 0.0:  # no pixel centre within the support: the pixel that holds it
            row = _pixel(math.floor((py[j] - y0) / dy), ny, wrap_y)
            col = _pixel(math.floor((px[j] - x0) / dx), nx, wrap_x)
            if row >= 0 and col >= 0:
                for c in range(nq):
                    out[c, row, col] += q[j, c] * target / area
            continue
        scale = target / (total * area)
        k = 0
        for jj in range(j_lo, j_hi + 1):
            row = _pixel(jj, ny, wrap_y)
            for ii in range(i_lo, i_hi + 1):
                col = _pixel(ii, nx, wrap_x)
                if row >= 0 and col >= 0 and scratch[k] > 0.0:
                    for c in range(nq):
                        out[c, row, col] += q[j, c] * scratch[k] * scale
                k += 1
    return out


# ------------------------------------------------------------------------- validation
def _kernel(ds):
    """The snapshot's kernel from ``ds.attrs["kernel"]`` ('Gaussian(q_max=3.0)',
    'WendlandC4()', 'WendlandC6()': the repr of the scheme's kernel)."""
    text = str(ds.attrs.get("kernel", ""))
    # a smooth cut-off differs from the truncation by exp(-q_max^2) of the peak: images
    # draw both with the truncated Gaussian's projection
    match = re.fullmatch(r"Gaussian\(q_max=([0-9.eE+-]+)(, cut='smooth')?\)", text)
    if match:
        return Gaussian(float(match.group(1)))
    for cls in (WendlandC4, WendlandC6):
        if text == f"{cls.__name__}()":
            return cls()
    raise ValueError(f"unknown kernel {text!r} in the snapshot's attrs['kernel']; images know "
                     "'Gaussian(q_max=...)', 'WendlandC4()' and 'WendlandC6()'")


def _axis(axis, dim):
    """Line-of-sight axis index from 'x', 'y', 'z' or 0, 1, 2 ('z' only in 2D)."""
    index = _AXIS_NAMES.find(axis) if isinstance(axis, str) and len(axis) == 1 else \
        (int(axis) if isinstance(axis, (int, np.integer)) and not isinstance(axis, bool) else -1)
    if not 0 <= index <= 2:
        raise ValueError(f"axis must be 'x', 'y' or 'z' (or 0, 1, 2), got {axis!r}")
    if dim == 2 and index != 2:
        raise ValueError(f"a 2D snapshot lies in the x-y plane: its image has axis='z', "
                         f"got {axis!r}")
    return index


def _npix(npix):
    """(nx, ny) from an int or a pair of ints, each at least 1."""
    pair = (npix, npix) if np.ndim(npix) == 0 else tuple(npix)
    ok = len(pair) == 2 and all(isinstance(n, (int, np.integer)) and not isinstance(n, bool)
                                and n >= 1 for n in pair)
    if not ok:
        raise ValueError(f"npix must be a positive int or a pair (nx, ny) of them, got {npix!r}")
    return int(pair[0]), int(pair[1])


def _finite(values, name, positive=False):
    """ValueError naming the first particle whose ``values`` are not finite (or > 0)."""
    bad = ~np.isfinite(values) if not positive else ~(np.isfinite(values) & (values > 0))
    if bad.any():
        i = int(np.argwhere(bad)[0][0])
        need = "positive and finite" if positive else "finite"
        raise ValueError(f"{name} must be {need}; particle {i} has {values[i]!r}")


def _fields(ds, dim):
    """Image-able fields: per-particle variables, and components 'v_x' ... of vectors."""
    names = [k for k, v in ds.data_vars.items() if v.dims == ("particle",)]
    names += [f"{k}_{c}" for k, v in ds.data_vars.items() if v.dims == ("particle", "xyz")
              for c in _AXIS_NAMES[:dim]]
    return names


def _field(ds, name, dim):
    """(values, unit, component axis or None) of field ``name`` of the snapshot."""
    known = _fields(ds, dim)
    if not isinstance(name, str) or name not in known:
        hint = (" (a temperature needs the mean molecular weight mu in the snapshot)"
                if name == "temperature" else "")
        raise ValueError(f"unknown field {name!r}{hint}; this snapshot has {sorted(known)}")
    var, comp = (name, None) if name in ds.data_vars else (name[:-2], _AXIS_NAMES.index(name[-1]))
    da = ds[var]
    if "units" not in da.attrs:
        raise ValueError(f"snapshot variable {var!r} has no 'units' attribute")
    values = np.asarray(da.values if comp is None else da.values[:, comp], dtype=float)
    _finite(values, name)
    return values, u.Unit(da.attrs["units"]), comp


def _boundaries(ds, periodic, dim):
    """Boundary kind of each dimension ('periodic', 'wall', 'open'): the snapshot's
    ``attrs["box_kinds"]``, with periodicity from ``periodic`` when given."""
    kinds = ds.attrs.get("box_kinds")
    if kinds is None:
        kinds = ["open"] * dim
        if periodic is None and "boundaries" in json.loads(ds.attrs.get("physics", "[]")):
            raise ValueError("this snapshot does not record its boundaries (no "
                             "attrs['box_kinds']); pass periodic=True, False or one flag "
                             "per dimension")
    kinds = [str(k) for k in np.atleast_1d(kinds)]
    if len(kinds) != dim or not set(kinds) <= {"periodic", "wall", "open"}:
        raise ValueError(f"attrs['box_kinds'] must give 'periodic', 'wall' or 'open' for "
                         f"each of the {dim} dimensions, got {kinds!r}")
    if periodic is not None:
        flags = np.atleast_1d(np.asarray(periodic))
        if flags.dtype != bool or flags.size not in (1, dim):
            raise ValueError(f"periodic must be a bool or {dim} bools, got {periodic!r}")
        flags = np.broadcast_to(flags, (dim,))
        kinds = ["periodic" if f else ("open" if k == "periodic" else k)
                 for f, k in zip(flags, kinds)]
    return kinds


def _length(us, value, name, dim, size):
    """``size`` lengths in code units from a Quantity (or numbers, without units)."""
    if isinstance(value, (list, tuple)) and any(isinstance(v, u.Quantity) for v in value):
        value = u.Quantity(value)
    code = np.atleast_1d(us.to_code(value, "length", dim, name=name)).astype(float)
    if code.shape != (size,) or not np.all(np.isfinite(code)):
        raise ValueError(f"{name} must be {size} finite length(s), got {value!r}")
    return code


# ----------------------------------------------------------------------------- images
def _copies(kind, lo, hi, span):
    """Images (sign, offset) x -> sign x + offset of particles along one axis: mirror
    images at walls, periodic images that can reach ``span`` (None: the pixels wrap)."""
    if kind == "wall":
        return [(1.0, 0.0), (-1.0, 2.0 * lo), (-1.0, 2.0 * hi)]
    if kind == "periodic" and span is not None:
        n_lo = math.floor((span[0] - hi) / (hi - lo))
        n_hi = math.ceil((span[1] - lo) / (hi - lo))
        return [(1.0, k * (hi - lo)) for k in range(n_lo, n_hi + 1)]
    return [(1.0, 0.0)]


def _render(ds, field, axis, npix, extent, periodic, weight, mode, coord):
    """Shared body of :func:`project` and :func:`section`."""
    dim = int(ds.attrs["dim"])
    if dim not in (2, 3):
        raise ValueError(f"images need a 2D or 3D snapshot, got a {dim}D one")
    los = _axis(axis, dim)
    nx, ny = _npix(npix)
    kernel = _kernel(ds)
    us = UnitSystem.from_config(json.loads(ds.attrs["unit_system"]))
    kinds = _boundaries(ds, periodic, dim)
    values, unit, comp = _field(ds, field, dim)
    mass = np.asarray(ds["m"].values, dtype=float)
    h = np.asarray(ds["h"].values, dtype=float)
    _finite(mass, "m", positive=True)
    _finite(h, "h", positive=True)
    rho = None
    if field != "rho" or (weight is not None and weight != "rho"):
        rho = np.asarray(ds["rho"].values, dtype=float)
        _finite(rho, "rho", positive=True)

    def volume_weighted(name, vals):  # m A / rho, exactly m for A = rho
        return mass if name == "rho" else mass / rho * vals

    # deposited quantities, with the axes whose mirror images flip their sign
    if weight is None:
        deposits = [(volume_weighted(field, values), {comp})]
    else:
        w_vals, _, w_comp = _field(ds, weight, dim)
        den = volume_weighted(weight, w_vals)
        deposits = [(den * values, {comp, w_comp}), (den, {w_comp})]

    pos = np.asarray(ds["x"].values[:, :dim], dtype=float)
    _finite(pos, "x")
    lo = np.asarray(ds.attrs["box_lo"], dtype=float)
    hi = np.asarray(ds.attrs["box_hi"], dtype=float)
    periodic_axes = np.array([k == "periodic" for k in kinds])
    pos = np.where(periodic_axes, lo + np.mod(pos - lo, hi - lo), pos)
    supp = np.asarray(kernel.support(h), dtype=float)
    if dim == 2:
        mode = _MAP
        if coord is not None:
            raise ValueError("a 2D snapshot has one image, its field map: give no coord")
    ax, ay = _PLANE[los] if dim == 3 else (0, 1)
    if extent is None:
        bounds = []
        for a in (ax, ay):
            bounds += [lo[a], hi[a]] if kinds[a] != "open" else [np.min(pos[:, a] - supp),
                                                                 np.max(pos[:, a] + supp)]
        bounds = np.array(bounds)
    else:
        bounds = _length(us, extent, "extent", dim, 4)
        if not (bounds[1] > bounds[0] and bounds[3] > bounds[2]):
            raise ValueError(f"extent must be (left, right, bottom, top) with left < right "
                             f"and bottom < top, got {extent!r}")
    plane = 0.0
    if mode == _SLICE:
        plane = 0.5 * (lo[los] + hi[los]) if coord is None else \
            float(_length(us, coord, "coord", dim, 1)[0])

    # an image axis that spans a periodic box wraps its pixels; the others get images
    wrap = [kinds[a] == "periodic" and math.isclose(bounds[2 * k + 1] - bounds[2 * k],
                                                    hi[a] - lo[a], rel_tol=1e-12)
            for k, a in enumerate((ax, ay))]
    reach = supp.max()
    axes = (ax, ay, los)
    copies = [_copies(kinds[a], lo[a], hi[a], None if wrap[k] else
                      (bounds[2 * k] - reach, bounds[2 * k + 1] + reach))
              for k, a in enumerate((ax, ay))]
    copies.append(_copies(kinds[los], lo[los], hi[los], None) if mode == _SLICE and dim == 3
                  else [(1.0, 0.0)])
    columns = {k: [] for k in ("x", "y", "dz", "h", "q")}
    for cx in copies[0]:
        for cy in copies[1]:
            for cz in copies[2]:
                x, y = cx[0] * pos[:, ax] + cx[1], cy[0] * pos[:, ay] + cy[1]
                dz = np.zeros(len(mass))
                if mode == _SLICE:
                    dz = cz[0] * pos[:, los] + cz[1] - plane
                    if kinds[los] == "periodic":
                        dz -= (hi[los] - lo[los]) * np.round(dz / (hi[los] - lo[los]))
                sel = np.abs(dz) < supp
                if not wrap[0]:
                    sel &= (x + supp > bounds[0]) & (x - supp < bounds[1])
                if not wrap[1]:
                    sel &= (y + supp > bounds[2]) & (y - supp < bounds[3])
                signs = dict(zip(axes, (cx[0], cy[0], cz[0])))
                columns["x"].append(x[sel])
                columns["y"].append(y[sel])
                columns["dz"].append(dz[sel])
                columns["h"].append(h[sel])
                columns["q"].append(np.stack(
                    [vals[sel] * math.prod(signs.get(c, 1.0) for c in flip)
                     for vals, flip in deposits], axis=1))
    cols = {k: np.ascontiguousarray(np.concatenate(v)) for k, v in columns.items()}
    dx, dy = (bounds[1] - bounds[0]) / nx, (bounds[3] - bounds[2]) / ny
    norm = kernel.norm(2 if mode == _MAP else 3)
    if isinstance(kernel, Gaussian):
        kern, q_max, widths = _GAUSSIAN, float(kernel.q_max), cols["h"]
    else:  # the Wendland footprints take the support radius H = q_max h
        kern, q_max, widths = kernel.code, 1.0, kernel.support(cols["h"])
    out = _deposit(cols["x"], cols["y"], cols["dz"], widths, cols["q"], bounds[0], dx, nx,
                   wrap[0], bounds[2], dy, ny, wrap[1], kern, mode, norm, q_max, _GL_NODES,
                   _GL_WEIGHTS)

    length_unit = u.Unit(ds["x"].attrs["units"]) if "units" in ds["x"].attrs else \
        us.unit("length", dim)  # the snapshot's own name of the code unit (pc, not cm)
    if weight is not None:
        with np.errstate(invalid="ignore", divide="ignore"):
            image = np.where(out[1] != 0, out[0] / out[1], np.nan) * unit
    elif mode == _PROJECTION:
        image = out[0] * (unit * length_unit)
    else:
        image = out[0] * unit
    x_edges = (bounds[0] + dx * np.arange(nx + 1)) * length_unit
    y_edges = (bounds[2] + dy * np.arange(ny + 1)) * length_unit
    return Image(image, x_edges, y_edges)


def project(ds, field="rho", axis="z", npix=256, extent=None, weight=None, periodic=None):
    """Projection of a particle field along an axis onto a pixel grid.

    With ``weight=None`` the column integral int A dz = sum_j (m_j / rho_j) A_j F(R)
    (Price 2007, PASA 24, 159; F the line-of-sight integral of the kernel, see
    :mod:`gsph.imaging`): the surface density for ``field="rho"``, in the field's units
    times length. With ``weight="rho"`` the density-weighted mean along the line of
    sight, int rho A dz / int rho dz, in the field's units (any field can weight); pixels
    that no particle reaches are NaN. The pixel values of a projection of rho times the
    pixel area add up to the mass in the image to round-off. A 2D snapshot's image is its
    field map, sum_j (m_j / rho_j) A_j W(R) (``axis="z"``).

    Parameters
    ----------
    ds : xarray.Dataset
        A 2D or 3D snapshot (:meth:`gsph.Simulation.snapshot`, :func:`gsph.io.read`).
    field : str
        A per-particle variable (``"rho"``, ``"u"``, ``"p"``, ``"temperature"`` when the
        snapshot has it ...) or a vector component (``"v_x"``, ``"v_y"``, ``"v_z"``).
    axis : {"x", "y", "z"}
        Line of sight; the image axes are (y, z), (z, x) and (x, y) as in yt.
    npix : int or (int, int)
        Pixels along the horizontal and vertical image axes.
    extent : Quantity, optional
        (left, right, bottom, top) of the image, lengths (numbers in a dimensionless
        system). Default: the box along periodic and walled axes, the particles' kernels
        along open ones.
    weight : str, optional
        Field that weights a line-of-sight mean (``"rho"``: density-weighted).
    periodic : bool or sequence of bool, optional
        Periodic dimensions, overriding the snapshot's ``attrs["box_kinds"]`` (needed
        only for snapshots that do not record their boundaries).

    Returns
    -------
    Image
        ``values[iy, ix]`` (Quantity), ``x_edges`` and ``y_edges`` (Quantity).

    Examples
    --------
    >>> import gsph, astropy.units as u
    >>> sim = gsph.Simulation(gsph.problems.sedov(n=12, dim=3))
    >>> img = project(sim.snapshot(), "rho", npix=16)
    >>> img.values.shape, round(float(img.values.mean()), 6)  # rho L = 1
    ((16, 16), 1.0)
    """
    return _render(ds, field, axis, npix, extent, periodic, weight, _PROJECTION, None)


def section(ds, field="rho", axis="z", coord=None, npix=256, extent=None, periodic=None):
    """Slice of a particle field through a plane normal to an axis, onto a pixel grid.

    The SPH interpolant A(r) = sum_j (m_j / rho_j) A_j W(r - r_j, h_j) (Monaghan 1992,
    ARA&A 30, 543), averaged over each pixel: each particle's kernel is sampled
    in the plane and renormalised to its exact in-plane integral, so particles smaller
    than a pixel are not lost. For ``field="rho"`` it is the density sum_j m_j W. Units:
    the field's. A 2D snapshot's image is its field map (``axis="z"``, no ``coord``).

    Parameters
    ----------
    ds : xarray.Dataset
        A 2D or 3D snapshot.
    field, axis, npix, extent, periodic
        As in :func:`project`.
    coord : Quantity, optional
        Position of the plane along ``axis`` (default: the middle of the box).

    Returns
    -------
    Image
        ``values[iy, ix]`` (Quantity), ``x_edges`` and ``y_edges`` (Quantity).
    """
    return _render(ds, field, axis, npix, extent, periodic, None, _SLICE, coord)
