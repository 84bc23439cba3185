"""Profiles against exact solutions, and SPH images (needs matplotlib:
``pip install gsph[plot]``)."""
import astropy.units as u
import numpy as np

from .compare import exact_profiles

__all__ = ["plot_tube", "plot_radial", "plot_image"]


def _pyplot(path):
    """matplotlib.pyplot, with the file backend when the figure goes to a file."""
    try:
        import matplotlib
        if path is not None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError("plotting needs matplotlib: pip install 'gsph[plot]'") from err
    return plt


def _finish(fig, plt, path):
    """Lay out the figure; save and close it when it goes to a file."""
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def plot_tube(ds, scene, path=None, title=None, log=()):
    """Density, velocity, pressure and internal energy against x, over the exact solution.

    ``log`` names the panels (``"rho"``, ``"v"``, ``"p"``, ``"u"``) drawn on a log axis.
    Returns the matplotlib Figure; saves it to ``path`` when given.
    """
    plt = _pyplot(path)
    x = ds["x"].values[:, 0]
    t = float(ds.attrs["time"])
    lo, hi = scene.box.lo[0], scene.box.hi[0]
    xf = np.linspace(lo, hi, 2000)
    try:
        ex = exact_profiles(scene, xf, t)
    except ValueError:  # a scene without an exact solution: the particles alone
        ex = None
    sim = {"rho": ds["rho"].values, "v": ds["v"].values[:, 0], "p": ds["p"].values,
           "u": ds["u"].values}
    labels = {"rho": r"$\rho$", "v": r"$v_x$", "p": r"$P$", "u": r"$u$"}
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for ax, key in zip(axes.ravel(), ("rho", "v", "p", "u")):
        if ex is not None:
            ax.plot(xf, ex[key], "k-", lw=1.2, label="exact")
        ax.plot(x, sim[key], ".", ms=3, color="C3", label="gsph")
        ax.set_ylabel(labels[key])
        if key in log:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("x")
    axes[0, 0].legend(loc="best")
    fig.suptitle(title or f"{scene.name}: N = {len(x)}, t = {t:.4g}")
    return _finish(fig, plt, path)


def plot_radial(ds, exact, path=None, title=None):
    """Density, radial velocity and pressure against radius, over an exact solution.

    ``exact(r)`` returns a dict with ``rho``, ``v`` and ``p`` (e.g. a
    :func:`gsph.analytic.sedov` closure). Returns the Figure; saves it when ``path`` is given.
    """
    plt = _pyplot(path)
    dim = int(ds.attrs["dim"])
    x = ds["x"].values[:, :dim]
    r = np.linalg.norm(x, axis=1)
    vr = np.einsum("ij,ij->i", ds["v"].values[:, :dim], x) / np.maximum(r, 1e-300)
    rf = np.linspace(0.0, r.max(), 2000)
    ex = exact(rf)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for ax, key, vals, label in zip(axes, ("rho", "v", "p"), (ds["rho"].values, vr, ds["p"].values),
                                    (r"$\rho$", r"$v_r$", r"$P$")):
        ax.plot(r, vals, ".", ms=1.5, color="C3", alpha=0.5, label="gsph")
        ax.plot(rf, ex[key], "k-", lw=1.2, label="exact")
        ax.set_xlabel("r")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best")
    fig.suptitle(title or f"N = {len(r)}, t = {float(ds.attrs['time']):.4g}")
    return _finish(fig, plt, path)


def _tex(name):
    """A field name as mathtext: rho -> \\rho, v_x -> v_x, others upright."""
    if name in _TEX:
        return _TEX[name]
    if len(name) > 2 and name[-2] == "_" and name[-1] in "xyz" and "_" not in name[:-2]:
        return name
    return r"\mathrm{" + name.replace("_", r"\_") + "}"


_TEX = {"rho": r"\rho", "p": "P", "u": "u", "h": "h", "m": "m", "temperature": "T",
        "phi": r"\phi"}


def plot_image(ds, field="rho", kind="projection", path=None, log=True, axis="z", npix=256,
               extent=None, weight=None, coord=None, periodic=None, cmap="viridis", title=None):
    """Draw an SPH image of a snapshot with a colour bar: a projection
    (:func:`gsph.imaging.project`) or a slice (:func:`gsph.imaging.section`).

    ``kind`` is ``"projection"`` or ``"slice"`` (the same field map for a 2D snapshot);
    ``weight`` (projections only) makes it a weighted line-of-sight mean; ``log`` draws
    a logarithmic colour scale (positive values only). The other arguments are those of
    :func:`gsph.imaging.project`. Returns the matplotlib Figure; saves it when ``path``
    is given.
    """
    from .imaging import _PLANE, _axis, project, section

    if kind == "projection":
        img = project(ds, field, axis, npix, extent, weight, periodic)
    elif kind == "slice":
        if weight is not None:
            raise ValueError("a slice has no weight (it is the field itself)")
        img = section(ds, field, axis, coord, npix, extent, periodic)
    else:
        raise ValueError(f"kind must be 'projection' or 'slice', got {kind!r}")
    values = img.values.value
    norm = None
    if log:  # pixels without gas (zero) are left blank; negative values need log=False
        finite = values[np.isfinite(values)]
        positive = finite[finite > 0]
        if positive.size == 0 or finite.min() < 0:
            raise ValueError(f"log=True needs positive values, but {field!r} reaches "
                             f"{finite.min() if finite.size else 'nothing'}; pass log=False")
        from matplotlib.colors import LogNorm
        norm = LogNorm(vmin=positive.min(), vmax=positive.max())
        values = np.where(values > 0, values, np.nan)
    plt = _pyplot(path)
    dim = int(ds.attrs["dim"])
    los = _axis(axis, dim)
    names = [("x", "y", "z")[a] for a in (_PLANE[los] if dim == 3 else (0, 1))]
    fig, ax = plt.subplots(figsize=(6.2, 5))
    shown = ax.imshow(values, origin="lower", extent=img.extent, cmap=cmap, norm=norm,
                      interpolation="nearest")

    def with_unit(label, unit):
        text = unit.to_string("latex_inline")
        return f"{label} [{text}]" if unit.to_string() else label

    length = img.x_edges.unit
    ax.set_xlabel(with_unit(f"${names[0]}$", length))
    ax.set_ylabel(with_unit(f"${names[1]}$", length))
    name, wname = _tex(field), (_tex(weight) if weight else "")
    if dim == 2:
        label = rf"${name}$"
    elif kind == "slice":
        mid = 0.5 * (ds.attrs["box_lo"][los] + ds.attrs["box_hi"][los]) * length
        plane = mid if coord is None else u.Quantity(coord, length)
        label = rf"${name}$ at ${'xyz'[los]}$ = {plane.to_value(length):.3g}"
    elif weight is None:
        label = rf"$\int {name}\, d{'xyz'[los]}$"
    else:
        label = rf"$\langle {name} \rangle_{{{wname}}}$"
    fig.colorbar(shown, ax=ax, label=with_unit(label, img.values.unit))
    when = f"{float(ds.attrs['time']):.4g} {ds.attrs.get('time_units', '')}".rstrip()
    ax.set_title(title or f"{ds.attrs.get('scene', 'snapshot')}: t = {when}")
    return _finish(fig, plt, path)
