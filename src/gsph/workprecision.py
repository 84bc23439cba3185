"""What accuracy costs: error against wall-clock time for every scheme and resolution.

:func:`study` runs each problem of :data:`PROBLEMS` with each scheme of :data:`SCHEMES`
over a ladder of resolutions through :func:`gsph.ensemble.run` (repeats and thread counts
as separate members), and returns one ``xarray.Dataset`` on dimension ``run`` with the
median wall time, steps, particle-steps per second and the problem's error measure.
:func:`plot` draws the two diagrams per problem (error against wall time; error against N
with the fitted order) and :func:`time_to_reach` reads off the time a scheme needs for a
given error. ``gsph bench work-precision`` and ``benchmarks/work_precision.py`` drive it.
"""
import math

from pathlib import Path

import numpy as np

from .compare import l1_errors
from .hydro import Godunov, StandardSPH
from .kernels import Gaussian, WendlandC4, WendlandC6

__all__ = ["PROBLEMS", "PROBLEMS_3D", "DEFAULT_PROBLEMS", "SCHEMES", "SCHEMES_3D",
           "DEFAULT_SCHEMES", "study", "merge_saved", "plot", "fitted_order", "resolution_dim",
           "time_to_reach",
           "sod_error", "tube_error", "wave_error", "sedov_error", "noh_error"]


def sod_error(sim):
    """L1(rho) = mean_i |rho_i - rho_exact(x_i)| over the particles with |x| < 0.4 (away
    from the walls), in code density units (:func:`gsph.compare.l1_errors`)."""
    return {"measure": l1_errors(sim.snapshot(), sim.scene, x_range=(-0.4, 0.4))["rho"]}


def tube_error(sim):
    """L1(rho) = mean_i |rho_i - rho_exact(x_i)| over the central 80% of the tube."""
    lo, hi = sim.box.lo[0], sim.box.hi[0]
    x_range = (lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
    return {"measure": l1_errors(sim.snapshot(), sim.scene, x_range=x_range)["rho"]}


def wave_error(sim):
    """mean_i |v_i - v_exact(x_i)| / A: L1(v) of the simple wave relative to its amplitude."""
    amp = sim.scene.reference["amplitude"]
    return {"measure": l1_errors(sim.snapshot(), sim.scene)["v"] / amp}


def sedov_error(sim):
    """mean_i |rho_i - rho_Sedov(r_i)| over the particles with r < 1.2 R_shock (code
    density units), against :func:`gsph.analytic.sedov`; and ``shock_radius``: the radius
    where the binned v_r falls through half its peak (:func:`gsph.compare.front_radius`,
    30 bins to 1.5 R_shock) over the exact R_shock, minus 1."""
    from .analytic import sedov

    ds = sim.snapshot()
    ref = sim.scene.reference
    dim = ref["dim"]
    r = np.linalg.norm(ds["x"].values[:, :dim], axis=1)
    ex = sedov(r, sim.time, ref["energy"], ref["rho0"], ref["gamma"], dim)
    inside = r < 1.2 * ex["r_shock"]
    return {"measure": float(np.mean(np.abs(ds["rho"].values[inside] - ex["rho"][inside]))),
            "shock_radius": _front_error(ds, dim, ex["r_shock"], None)}


def noh_error(sim):
    """mean_i |rho_i - rho_Noh(r_i)| / rho_post over the particles with r < 3 R_shock
    (clear of the open outer edge of the octant), against :func:`gsph.analytic.noh`
    (rho_post = ((gamma + 1)/(gamma - 1))^d, 64 in 3D); and ``shock_radius``: where the
    binned v_r rises through -v0/2, over the exact R_shock, minus 1."""
    from .analytic import noh

    ds = sim.snapshot()
    ref = sim.scene.reference
    dim, gamma = ref["dim"], ref["gamma"]
    r = np.linalg.norm(ds["x"].values[:, :dim], axis=1)
    ex = noh(r, sim.time, dim, gamma, ref["rho0"], ref["v0"])
    inside = r < 3.0 * ex["r_shock"]
    post = ref["rho0"] * ((gamma + 1.0) / (gamma - 1.0)) ** dim
    return {"measure": float(np.mean(np.abs(ds["rho"].values[inside] - ex["rho"][inside])))
            / post, "shock_radius": _front_error(ds, dim, ex["r_shock"], -0.5 * ref["v0"])}


def _front_error(ds, dim, r_shock, level):
    """Shock radius from the binned v_r (30 bins to 1.5 r_shock) where it crosses
    ``level`` (None: half its peak) over ``r_shock``, minus 1."""
    from .compare import front_radius, radial_profile

    c, prof = radial_profile(ds, dim, np.linspace(0.0, 1.5 * r_shock, 31))
    level = 0.5 * np.nanmax(prof["v_r"]) if level is None else level
    return front_radius(c, prof["v_r"], level) / r_shock - 1.0


#: Problems: scene function, its fixed arguments, the resolution ladder (its ``n``), the
#: end time, the error measure (a name in this module), and a kernel truncation override;
#: further ``measures`` (keys of the measure's dict, stored as ``error_<m>``) and the
#: ``resolution_dim`` of a slab (see :func:`resolution_dim`).
#: The simple wave uses q_max = 4: with q_max = 3 the cut-off jump leaves an error floor
#: of ~0.6% of the amplitude (see tests/test_convergence.py) that would hide the order.
PROBLEMS = {
    "sod": dict(problem="sod", kwargs={}, sizes=(80, 160, 320, 640, 1280, 2560), t_end=0.15,
                error="sod_error", label=r"Sod, L1($\rho$), |x| < 0.4"),
    "simple_wave": dict(problem="simple_wave", kwargs={}, sizes=(32, 64, 128, 256, 512),
                        t_end=1.0, error="wave_error", q_max=4.0,
                        label="simple wave, L1(v)/A, t = 1"),
    "pressure_ratio": dict(problem="pressure_ratio", kwargs={}, sizes=(100, 200, 400),
                           t_end=0.012, error="tube_error",
                           label=r"p-ratio $10^{10}$ tube, L1($\rho$)"),
    "sedov_2d": dict(problem="sedov", kwargs={"dim": 2}, sizes=(24, 32, 48), t_end=0.1,
                     error="sedov_error", label=r"Sedov 2D, L1($\rho$), r < 1.2 R"),
    "sedov_3d": dict(problem="sedov", kwargs={"dim": 3}, sizes=(16, 24, 32), t_end=0.05,
                     error="sedov_error", label=r"Sedov 3D, L1($\rho$), r < 1.2 R",
                     measures=("shock_radius",)),
    "noh_3d": dict(problem="noh", kwargs={"dim": 3, "octant": True, "radius": 0.9},
                   sizes=(24, 32, 40), t_end=0.6, error="noh_error",
                   label=r"Noh 3D octant, L1($\rho$)/$\rho_{post}$, r < 3 R",
                   measures=("shock_radius",)),
    "sod_3d": dict(problem="sod", kwargs={"dim": 3}, sizes=(16, 24, 32), t_end=0.2,
                   error="sod_error", label=r"Sod 3D slab, L1($\rho$), |x| < 0.4",
                   resolution_dim=1),

    "simple_wave_3d": dict(problem="simple_wave", kwargs={"dim": 3}, sizes=(12, 16, 24),
                           t_end=0.5, error="wave_error",
                           label="plane simple wave in 3D, L1(v)/A, t = 0.5"),
}

#: The problems of the 3D study (``gsph bench work-precision --dim 3``); the others make
#: the default study.
PROBLEMS_3D = ("sedov_3d", "simple_wave_3d", "noh_3d", "sod_3d")
DEFAULT_PROBLEMS = tuple(p for p in PROBLEMS if p not in PROBLEMS_3D)

#: Schemes compared: standard SPH, and Godunov SPH over order, interpolation and solver,
#: all with the Gaussian kernel given explicitly (``gsph2_cubic`` is the default in 1D and
#: 2D), and with the Wendland kernels (``gsph2_cubic_wendland4`` is the default in 3D).
SCHEMES = {
    "sph": StandardSPH(),
    "sph_balsara": StandardSPH(switch="balsara"),
    "gsph1": Godunov(order=1, interpolation="none", kernel=Gaussian()),
    "gsph2_none": Godunov(order=2, interpolation="none", kernel=Gaussian()),
    "gsph2_linear": Godunov(order=2, interpolation="linear", kernel=Gaussian()),
    "gsph2_cubic": Godunov(order=2, interpolation="cubic", kernel=Gaussian()),
    "gsph2_cubic_hllc": Godunov(order=2, interpolation="cubic", riemann="hllc",
                                kernel=Gaussian()),
    "gsph2_cubic_two_shock": Godunov(order=2, interpolation="cubic", riemann="two_shock",
                                     kernel=Gaussian()),
    "gsph2_cubic_q2.5": Godunov(kernel=Gaussian(q_max=2.5)),
    "gsph2_cubic_q2": Godunov(kernel=Gaussian(q_max=2.0)),
    "gsph2_cubic_eta0.8": Godunov(eta=0.8, kernel=Gaussian()),
    "gsph2_cubic_eta0.8_q2.5": Godunov(eta=0.8, kernel=Gaussian(q_max=2.5)),
    "gsph2_cubic_smooth": Godunov(kernel=Gaussian(cut="smooth")),
    "gsph2_cubic_smooth_q2.5": Godunov(kernel=Gaussian(q_max=2.5, cut="smooth")),
    "gsph2_cubic_smooth_eta0.8": Godunov(eta=0.8, kernel=Gaussian(cut="smooth")),
    "gsph2_cubic_wendland4": Godunov(kernel=WendlandC4()),
    "gsph2_cubic_wendland6": Godunov(kernel=WendlandC6()),
}

#: The schemes of the 3D study: the Gaussian (``gsph2_cubic``, I02's kernel), shorter
#: kernel reach (the truncation q_max) and fewer neighbours (eta), with the sharp or the
#: smooth cut-off (``Gaussian(cut="smooth")``), the HLLC solver, first order and the
#: Wendland C4 (the 3D default) and C6 kernels; the neighbour count within the reach q_max
#: sqrt2 eta (m/rho)^(1/3) is (4 pi/3) (sqrt2 q_max eta)^3: 320 for the Gaussian, 185 (q_max
#: 2.5), 95 (q_max 2), 164 (eta 0.8), 95 (both); within the Wendland support q_max eta
#: (m/rho)^(1/3): 128 (C4), 174 (C6).
SCHEMES_3D = ("gsph2_cubic", "gsph2_cubic_q2.5", "gsph2_cubic_q2", "gsph2_cubic_eta0.8",
              "gsph2_cubic_eta0.8_q2.5", "gsph2_cubic_hllc", "gsph1", "gsph2_cubic_smooth",
              "gsph2_cubic_smooth_q2.5", "gsph2_cubic_smooth_eta0.8", "gsph2_cubic_wendland4",
              "gsph2_cubic_wendland6")
#: The schemes of the default study: all but the kernel variants of the 3D study.
DEFAULT_SCHEMES = ("sph", "sph_balsara", "gsph1", "gsph2_none", "gsph2_linear", "gsph2_cubic",
                   "gsph2_cubic_hllc", "gsph2_cubic_two_shock")


def _scheme_config(scheme, q_max):
    cfg = SCHEMES[scheme].config()
    if q_max is not None:
        cfg["q_max"] = q_max
    return cfg


def study(problems=None, schemes=None, sizes=None, threads=(1,), repeats=3, executor=None,
          output_dir="work-precision", progress=True):
    """Run the work-precision study.

    Parameters
    ----------
    problems, schemes : list of str, optional
        Keys of :data:`PROBLEMS` and :data:`SCHEMES` (default: :data:`DEFAULT_PROBLEMS`
        and :data:`DEFAULT_SCHEMES`; the 3D study is :data:`PROBLEMS_3D` with
        :data:`SCHEMES_3D`).
    sizes : dict, optional
        Resolution ladder per problem, overriding :data:`PROBLEMS`.
    threads : tuple of int
        Numba thread counts to time (each a separate set of members).
    repeats : int
        Runs per point; the wall time is their median (the error is the same each time).
    executor : concurrent.futures.Executor, optional
        Passed to :func:`gsph.ensemble.run`. For timings keep None (serial): members
        running side by side share the cores and slow each other down.
    output_dir : str
        Ensemble output folder.

    Returns
    -------
    xarray.Dataset
        On dimension ``run`` with coordinates ``problem``, ``scheme``, ``n``, ``threads``
        and variables ``wall_time`` (median, s), ``wall_time_spread`` (max - min, s),
        ``steps``, ``n_particles``, ``particle_steps_per_s``, ``error``, ``status``,
        ``message``, and ``error_<m>`` for each further measure m a problem names in
        ``measures`` (NaN for the others).

    Examples
    --------
    >>> import tempfile
    >>> ds = study(["sod"], ["gsph2_cubic"], sizes={"sod": [40]}, repeats=1,
    ...            output_dir=tempfile.mkdtemp(), progress=False)
    >>> ds["status"].values.tolist(), int(ds["n"][0])
    (['ok'], 40)
    """
    import xarray as xr

    from . import ensemble, workprecision

    problems = list(DEFAULT_PROBLEMS if problems is None else problems)
    schemes = list(DEFAULT_SCHEMES if schemes is None else schemes)
    for key, table in (("problem", PROBLEMS), ("scheme", SCHEMES)):
        for name in problems if key == "problem" else schemes:
            if name not in table:
                raise ValueError(f"unknown {key} {name!r}; choose from {sorted(table)}")
    if int(repeats) < 1:
        raise ValueError(f"repeats must be at least 1, got {repeats!r}")
    points, members = [], []
    for prob in problems:
        spec = PROBLEMS[prob]
        analysis = getattr(workprecision, spec["error"])
        for scheme in schemes:
            cfg = _scheme_config(scheme, spec.get("q_max"))
            for n in (sizes or {}).get(prob, spec["sizes"]):
                for nt in threads:
                    names = [f"{prob}_{scheme}_n={n}_t={nt}_r{k}" for k in range(repeats)]
                    points.append((prob, scheme, int(n), int(nt), names))
                    members += [ensemble.Member(spec["problem"], dict(spec["kwargs"], n=int(n)),
                                                hydro=cfg, t_end=spec["t_end"], name=name,
                                                threads=int(nt), analysis=analysis,
                                                snapshot=False) for name in names]
    res = ensemble.run(members, executor=executor, output_dir=output_dir, progress=progress,
                       diagnostics=False)
    extra = sorted({m for prob in problems for m in PROBLEMS[prob].get("measures", ())})
    rows = {k: [] for k in ("wall_time", "wall_time_spread", "steps", "n_particles",
                            "particle_steps_per_s", "error", "status", "message")}
    rows.update({f"error_{m}": [] for m in extra})
    for prob, scheme, n, nt, names in points:
        sel = res.sel(ensemble=names)
        ok = sel["status"].values == "ok"
        walls = sel["wall_time"].values[ok]
        rows["status"].append("ok" if ok.all() else "failed")
        rows["message"].append("" if ok.all() else str(sel["error"].values[~ok][0]))
        first = sel.isel(ensemble=0)
        for m in extra:
            rows[f"error_{m}"].append(float(first[m]) if ok.all() and m in
                                      PROBLEMS[prob].get("measures", ()) else math.nan)
        if not ok.all():
            for key in ("wall_time", "wall_time_spread", "steps", "n_particles",
                        "particle_steps_per_s", "error"):
                rows[key].append(math.nan)
            continue
        wall = float(np.median(walls))
        rows["wall_time"].append(wall)
        rows["wall_time_spread"].append(float(np.ptp(walls)))
        rows["steps"].append(float(first["steps"]))
        rows["n_particles"].append(float(first["n_particles"]))
        rows["particle_steps_per_s"].append(float(first["steps"] * first["n_particles"]) / wall)
        rows["error"].append(float(first["measure"]))
    coords = {"problem": ("run", [p[0] for p in points]), "scheme": ("run", [p[1] for p in points]),
              "n": ("run", [p[2] for p in points]), "threads": ("run", [p[3] for p in points])}
    ds = xr.Dataset({k: ("run", np.array(v)) for k, v in rows.items()}, coords=coords)
    ds["wall_time"].attrs.update(units="s", long_name="median wall-clock time of Simulation.run")
    ds["wall_time_spread"].attrs.update(units="s", long_name="max - min wall time of the repeats")
    ds["particle_steps_per_s"].attrs.update(units="1/s")
    ds["error"].attrs["long_name"] = "error measure of the problem (see PROBLEMS)"
    for m in extra:
        ds[f"error_{m}"].attrs["long_name"] = f"the problem's {m} error (see PROBLEMS)"
    ds.attrs.update(repeats=int(repeats), problems=str({p: PROBLEMS[p]["label"] for p in problems}))
    return ds


def merge_saved(ds, path, by=("problem", "scheme")):
    """``ds`` (a partial rerun of :func:`study`) with the runs saved in the NetCDF file
    ``path`` that it did not rerun: a saved run is replaced where its coordinates ``by``
    (names of coordinates, e.g. ("problem",)) equal those of a run of ``ds``, and kept
    otherwise (a measure that only one of them has is NaN in the other's rows). Without a
    saved file, ``ds`` itself."""
    import xarray as xr

    path = Path(path)
    if not path.exists():
        return ds
    with xr.open_dataset(path) as old:
        old = old.load()
    by = (by,) if isinstance(by, str) else tuple(by)
    rerun = set(zip(*(ds[c].values.tolist() for c in by)))
    hit = np.array([key in rerun for key in zip(*(old[c].values.tolist() for c in by))],
                   bool)
    keep = old.isel(run=np.flatnonzero(~hit))
    if not keep.sizes["run"]:
        return ds
    for var in keep.variables.values():  # the file's string widths would cut longer names
        var.encoding = {}
    for a, b in ((keep, ds), (ds, keep)):  # a measure one of them lacks: NaN there
        for name in set(b.data_vars) - set(a.data_vars):
            a[name] = ("run", np.full(a.sizes["run"], np.nan))
    return xr.concat([keep, ds], dim="run")


def _curve(ds, problem, scheme, threads, measure="error"):
    sel = ds.where((ds.problem == problem) & (ds.scheme == scheme) & (ds.threads == threads)
                   & (ds.status == "ok"), drop=True)
    order = np.argsort(sel["n"].values)
    return (sel["n"].values[order], sel["n_particles"].values[order],
            sel["wall_time"].values[order], sel[measure].values[order])


def resolution_dim(problem):
    """The d of a problem's resolution N^(1/d): its dimension, but 1 for a slab whose
    cross-section keeps its particle count (``resolution_dim`` in :data:`PROBLEMS`)."""
    spec = PROBLEMS[problem]
    return spec.get("resolution_dim", spec["kwargs"].get("dim", 1))


def fitted_order(n_particles, error, dim=1):
    """Convergence order p of error ~ (N^(1/dim))^(-p), least squares in log-log."""
    x = np.log(np.asarray(n_particles, float) ** (1.0 / dim))
    y = np.log(np.asarray(error, float))
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 2:
        return math.nan
    return float(-np.polyfit(x[ok], y[ok], 1)[0])


def time_to_reach(ds, problem, scheme, target, threads=1):
    """Wall time at which ``scheme`` reaches ``error = target`` on ``problem``, by log-log
    interpolation between the two resolutions that bracket it (NaN if none does)."""
    _, _, wall, err = _curve(ds, problem, scheme, threads)
    for k in range(len(err) - 1):
        e0, e1 = err[k], err[k + 1]
        if (e0 - target) * (e1 - target) <= 0 and e0 != e1:
            f = math.log(target / e0) / math.log(e1 / e0)
            return float(math.exp(math.log(wall[k]) + f * math.log(wall[k + 1] / wall[k])))
    return math.nan


def plot(ds, problem, path, threads=1, target=None, extra=None, measure=None):
    """Error against wall time and against N (with fitted orders) for one problem.

    Parameters
    ----------
    ds : xarray.Dataset
        The result of :func:`study`.
    problem : str
        A key of :data:`PROBLEMS`.
    path : str or None
        PNG to write; None returns the open figure (notebooks).
    threads : int
        Which timings to draw.
    target : float, optional
        An error level drawn as a dotted line (e.g. 1e-3 on Sod).
    extra : dict, optional
        Label -> (n_particles, wall_time [s], error) arrays of another code (e.g. PySPH),
        drawn on the same axes.
    measure : str, optional
        One of the problem's further ``measures`` (e.g. "shock_radius"): its absolute
        value is drawn instead of the main error.
    """
    from .plotting import _finish, _pyplot

    plt = _pyplot(path)
    dim = resolution_dim(problem)
    fig, (ax_t, ax_n) = plt.subplots(1, 2, figsize=(12, 4.6))
    shown = [s for s in SCHEMES if s in set(ds.scheme.values.tolist())]
    colours = plt.get_cmap("tab10" if len(shown) <= 10 else "tab20")
    for k, scheme in enumerate(shown):
        _, npart, wall, err = _curve(ds, problem, scheme, threads,
                                     "error" if measure is None else f"error_{measure}")
        err = np.abs(err)
        if len(err) == 0:
            continue
        style = dict(color=colours(k % colours.N), marker="o", ms=4,
                     ls="--" if scheme.startswith("sph") else "-")
        ax_t.loglog(wall, err, label=scheme, **style)
        ax_n.loglog(npart, err, label=f"{scheme} (order {fitted_order(npart, err, dim):.2f})",
                    **style)
    for label, (npart, wall, err) in (extra or {}).items():
        ax_t.loglog(wall, err, "k*-", ms=8, label=label)
        ax_n.loglog(npart, err, "k*-", ms=8,
                    label=f"{label} (order {fitted_order(npart, err, dim):.2f})")
    if target is not None:
        for ax in (ax_t, ax_n):
            ax.axhline(target, color="0.5", lw=0.8, ls=":")
    title = PROBLEMS[problem]["label"] if measure is None else \
        f"{PROBLEMS[problem]['label'].split(',')[0]}, |{measure.replace('_', ' ')} error|"
    ax_t.set(xlabel=f"wall-clock time [s] ({threads} thread{'s' if threads > 1 else ''})",
             ylabel="error", title=title)
    ax_n.set(xlabel="number of particles N", ylabel="error", title="convergence")
    for ax in (ax_t, ax_n):
        ax.grid(alpha=0.3, which="both")
    ax_t.legend(fontsize=7)
    ax_n.legend(fontsize=7)
    return _finish(fig, plt, path)

