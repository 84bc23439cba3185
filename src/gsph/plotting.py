"""Profiles against exact solutions (needs matplotlib: ``pip install gsph[plot]``)."""
import numpy as np

from .compare import exact_profiles

__all__ = ["plot_tube", "plot_radial"]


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
    ex = exact_profiles(scene, xf, t)
    sim = {"rho": ds["rho"].values, "v": ds["v"].values[:, 0], "p": ds["p"].values,
           "u": ds["u"].values}
    labels = {"rho": r"$\rho$", "v": r"$v_x$", "p": r"$P$", "u": r"$u$"}
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for ax, key in zip(axes.ravel(), ("rho", "v", "p", "u")):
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
