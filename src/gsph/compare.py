"""Errors of a snapshot against a scene's exact solution."""
import numpy as np

__all__ = ["exact_profiles", "l1_errors", "binned_profile", "radial_profile", "front_radius"]


def exact_profiles(scene, x, t):
    """Exact rho, v, p, u at positions ``x`` and time ``t`` for a scene with a reference.

    Parameters
    ----------
    scene : gsph.Scene
        A scene whose ``reference`` describes its exact solution (shock tubes, the
        simple wave).
    x : array_like
        Positions along the tube axis.
    t : float
        Time (code units).
    """
    from . import analytic

    ref = scene.reference or {}
    if ref.get("kind") == "riemann":
        return analytic.riemann(ref["left"], ref["right"], ref["gamma"], x, t,
                                x_interface=ref["x_interface"])
    if ref.get("kind") == "simple_wave":
        x = np.asarray(x, dtype=float)
        return analytic.simple_wave(x, t, ref["amplitude"], ref["gamma"], ref["rho0"])
    raise ValueError(f"scene {scene.name!r} has no exact 1D solution to compare with")


def l1_errors(ds, scene, x_range=None):
    """Mean absolute error ``|f - f_exact|`` of a snapshot against the exact solution.

    Parameters
    ----------
    ds : xarray.Dataset
        A snapshot (:meth:`gsph.Simulation.snapshot` or :func:`gsph.io.read`).
    scene : gsph.Scene
        The scene that was run; it needs an exact solution (``scene.reference``).
    x_range : (float, float), optional
        Only particles with ``x_range[0] < x < x_range[1]`` count (default: all).

    Returns
    -------
    dict
        Keys ``"rho"``, ``"v"`` (x component), ``"p"`` and ``"u"``.
    """
    x = ds["x"].values[:, 0]
    sel = np.ones(len(x), bool) if x_range is None else (x > x_range[0]) & (x < x_range[1])
    ex = exact_profiles(scene, x[sel], float(ds.attrs["time"]))
    sim = {"rho": ds["rho"].values, "v": ds["v"].values[:, 0], "p": ds["p"].values,
           "u": ds["u"].values}
    return {k: float(np.mean(np.abs(sim[k][sel] - ex[k]))) for k in ("rho", "v", "p", "u")}


def binned_profile(ds, field, edges):
    """Mean of ``field`` in bins of x (for 2D/3D slabs).

    Parameters
    ----------
    ds : xarray.Dataset
        A snapshot.
    field : str
        Variable name; for vectors the x component is used.
    edges : ndarray
        Bin edges along x.

    Returns
    -------
    centres, means : ndarray
        Bin centres and the mean in each bin (NaN for empty bins).
    """
    x = ds["x"].values[:, 0]
    vals = ds[field].values
    vals = vals[:, 0] if vals.ndim == 2 else vals
    idx = np.digitize(x, edges) - 1
    ok = (idx >= 0) & (idx < len(edges) - 1)
    sums = np.bincount(idx[ok], weights=vals[ok], minlength=len(edges) - 1)
    counts = np.bincount(idx[ok], minlength=len(edges) - 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    with np.errstate(invalid="ignore"):
        return centres, sums / counts


def radial_profile(ds, dim, edges):
    """Bin means of rho, p and the radial velocity v_r against r = |x| (blasts, Noh).

    Returns
    -------
    centres : ndarray
        Bin centres.
    profile : dict
        ``"rho"``, ``"p"`` and ``"v_r"``: the mean in each bin (NaN for empty bins).
    """
    x = ds["x"].values[:, :dim]
    r = np.linalg.norm(x, axis=1)
    v_r = np.einsum("ij,ij->i", ds["v"].values[:, :dim], x) / np.maximum(r, 1e-300)
    idx = np.digitize(r, edges) - 1
    ok = (idx >= 0) & (idx < len(edges) - 1)
    counts = np.bincount(idx[ok], minlength=len(edges) - 1)
    out = {}
    for name, vals in (("rho", ds["rho"].values), ("p", ds["p"].values), ("v_r", v_r)):
        sums = np.bincount(idx[ok], weights=vals[ok], minlength=len(edges) - 1)
        with np.errstate(invalid="ignore"):
            out[name] = sums / counts
    return 0.5 * (edges[1:] + edges[:-1]), out


def front_radius(centres, values, level):
    """The outermost position where a profile crosses ``level`` (linear interpolation
    between neighbouring points), for bin centres or particle positions sorted in x: the
    shock of a blast where v_r falls through half its peak, that of the Noh problem where
    v_r rises through -v0/2, that of a tube where v falls through v*/2. NaN if it never
    crosses.

    Examples
    --------
    >>> front_radius(np.array([0.1, 0.2, 0.3, 0.4]), np.array([1.0, 2.0, 1.0, 0.0]), 0.5)
    0.35
    """
    q = np.asarray(values, dtype=float) - level
    ok = np.isfinite(q)
    c, q = np.asarray(centres, dtype=float)[ok], q[ok]
    k = np.flatnonzero(np.sign(q[1:]) != np.sign(q[:-1]))
    if len(k) == 0:
        return float("nan")
    k = k[-1]
    return float(c[k] + q[k] / (q[k] - q[k + 1]) * (c[k + 1] - c[k]))
