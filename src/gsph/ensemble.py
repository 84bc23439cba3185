"""Ensembles: many simulations (parameter sweeps, resolution studies) through any
:class:`concurrent.futures.Executor`.

A member is a plain, picklable description of one run (:class:`Member`); :func:`run`
submits one task per member, each task builds its scene and scheme in the worker, runs,
writes its own folder ``output_dir/<name>/`` and returns a small record, and the records
are merged into one ``xarray.Dataset`` along dimension ``ensemble``.

Executors: ``None`` (serial, in this process), ``ProcessPoolExecutor``,
``dask.distributed.Client(...).get_executor()``, ``mpi4py.futures.MPIPoolExecutor``. With
an executor, members are sent with the standard :mod:`pickle` (an ``analysis`` must be a
module-level function or a ``functools.partial`` of one) and ``output_dir`` must be on a
file system the workers share.
"""
import concurrent.futures
import dataclasses
import datetime
import importlib.util
import inspect
import json
import math
import numbers
import os
import pickle
import re
import socket
import sys
import time as _time
import traceback
from concurrent.futures.process import BrokenProcessPool

import numpy as np

__all__ = ["Member", "exact_l1", "run"]

_NAME_OK = re.compile(r"[\w.,=+-]+")
#: Result variables; parameter coordinates and analysis values with these names get a prefix.
_RESERVED = {"ensemble", "record", "xyz", "status", "error", "wall_time", "steps", "n_particles",
             "particle_steps_per_s", "time", "t_end", "threads", "E_tot_drift",
             "momentum_drift", "problem"}


def _is_plain(value):
    """Whether ``value`` is built only of None, bool, numbers, str, lists/tuples and dicts."""
    if value is None or isinstance(value, (bool, numbers.Real, str)):
        return True
    if isinstance(value, (list, tuple)):
        return all(_is_plain(v) for v in value)
    if isinstance(value, dict):
        return all(isinstance(k, str) and _is_plain(v) for k, v in value.items())
    return False


def _check_kwarg(problem, key, value, default):
    """ValueError when ``value`` is not of the kind that the problem's default has."""
    if not _is_plain(value):
        raise ValueError(f"problem_kwargs[{key!r}] of {problem!r} must be a plain value "
                         f"(number, str, bool, list, dict), got {type(value).__name__}")
    if default is None or default is inspect.Parameter.empty or value is None:
        return
    if isinstance(default, bool):
        ok, kind = isinstance(value, bool), "a bool"
    elif isinstance(default, numbers.Integral):
        ok, kind = isinstance(value, numbers.Integral) and not isinstance(value, bool), "an integer"
    elif isinstance(default, numbers.Real):
        ok, kind = isinstance(value, numbers.Real) and not isinstance(value, bool), "a number"
    elif isinstance(default, str):
        ok, kind = isinstance(value, str), "a str"
    elif isinstance(default, (tuple, list)):
        ok, kind = isinstance(value, (tuple, list)), "a sequence"
    else:
        ok, kind = True, ""
    if not ok:
        raise ValueError(f"problem_kwargs[{key!r}] of {problem!r} must be {kind} "
                         f"(default {default!r}), got {value!r}")


def _keywords(fn):
    """The keyword parameters of problem ``fn``; for the wrappers of
    :func:`gsph.problems.shock_tube` (``sod(n, dim, **kwargs)``, ...) also the ones they pass
    on to it (all but ``name`` and ``t_end``, which they set)."""
    from .problems import shock_tube

    sig = inspect.signature(fn)
    params = {k: p for k, p in sig.parameters.items()
              if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    if len(params) < len(sig.parameters) and fn.__module__ == shock_tube.__module__:
        params.update({k: p for k, p in inspect.signature(shock_tube).parameters.items()
                       if k not in params and k not in ("name", "t_end")
                       and p.default is not p.empty})
    return params


def _fmt(value):
    return repr(value) if isinstance(value, float) else str(value)


@dataclasses.dataclass(frozen=True)
class Member:
    """One simulation of an ensemble: a plain, picklable description.

    Parameters
    ----------
    problem : str
        Name of a scene function in :mod:`gsph.problems`, e.g. ``"sod"``.
    problem_kwargs : dict, optional
        Its keyword arguments, e.g. ``{"n": 160}`` (plain values; checked against the
        function's signature and the kinds of its defaults).
    hydro : dict or scheme, optional
        A scheme config (``gsph.hydro.Godunov(...).config()``) or a scheme object (stored
        as its config); None is the default scheme ``gsph.hydro.Godunov()``. Rebuilt in
        the worker with :func:`gsph.hydro.from_config`.
    t_end : float, optional
        End time in code units (default: the scene's own ``t_end``).
    name : str, optional
        Unique name, also the member's folder (letters, digits and ``_.,=+-``); default
        derived from the problem, its keyword arguments, the scheme (if not Godunov) and
        the scheme options that differ from their defaults, e.g. ``"sod_n=160_order=1"``.
    threads : int
        Numba threads for this run in the worker (capped at ``NUMBA_NUM_THREADS`` there).
    analysis : callable, optional
        ``f(sim) -> dict[str, float]`` run in the worker after the run and the outputs,
        e.g. :func:`exact_l1`; its values become variables of the merged result.
    snapshot : bool
        Write the final state to ``final.h5`` (:meth:`gsph.Simulation.write`).

    Examples
    --------
    >>> import gsph
    >>> m = Member("sod", {"n": 160}, hydro=gsph.hydro.Godunov(order=1))
    >>> m.name
    'sod_n=160_order=1'
    >>> m.hydro["order"]
    1
    """

    problem: str
    problem_kwargs: dict = dataclasses.field(default_factory=dict)
    hydro: dict = None
    t_end: float = None
    name: str = None
    threads: int = 1
    analysis: object = None
    snapshot: bool = True

    def __post_init__(self):
        from . import problems
        from .hydro import Godunov, from_config

        if not isinstance(self.problem, str) or self.problem not in problems.__all__:
            raise ValueError(f"unknown problem {self.problem!r}; choose one of "
                             f"{sorted(problems.__all__)}")
        kwargs = self.problem_kwargs
        if not isinstance(kwargs, dict) or not all(isinstance(k, str) for k in kwargs):
            raise ValueError(f"problem_kwargs must be a dict with str keys, got {kwargs!r}")
        params = _keywords(getattr(problems, self.problem))
        for key, value in kwargs.items():
            if key not in params:
                raise ValueError(f"problem {self.problem!r} has no argument {key!r}; "
                                 f"choose from {sorted(params)}")
            _check_kwarg(self.problem, key, value, params[key].default)
        missing = [k for k, p in params.items() if p.default is p.empty and k not in kwargs]
        if missing:
            raise ValueError(f"problem {self.problem!r} needs problem_kwargs {missing}")
        hydro = self.hydro
        if hydro is not None and not isinstance(hydro, dict):
            if not callable(getattr(hydro, "config", None)):
                raise ValueError(f"hydro must be a scheme config dict, a scheme or None, "
                                 f"got {type(hydro).__name__}")
            hydro = hydro.config()
        try:
            scheme = Godunov() if hydro is None else from_config(dict(hydro))
        except (KeyError, TypeError, ValueError) as err:
            who = self.problem if self.name is None else self.name
            raise ValueError(f"bad hydro config of member {who!r}: {err}") from None
        hydro = scheme.config()
        own_default = type(scheme)().config()
        if self.t_end is not None and (isinstance(self.t_end, bool)
                                       or not isinstance(self.t_end, numbers.Real)
                                       or not math.isfinite(self.t_end) or self.t_end <= 0):
            raise ValueError(f"t_end must be a positive number or None, got {self.t_end!r}")
        if (isinstance(self.threads, bool) or not isinstance(self.threads, numbers.Integral)
                or self.threads < 1):
            raise ValueError(f"threads must be a positive integer, got {self.threads!r}")
        if self.analysis is not None and not callable(self.analysis):
            raise ValueError(f"analysis must be callable f(sim) -> dict, got {self.analysis!r}")
        if not isinstance(self.snapshot, bool):
            raise ValueError(f"snapshot must be True or False, got {self.snapshot!r}")
        name = self.name
        if name is None:
            parts = [self.problem] + [f"{k}={_fmt(v)}" for k, v in kwargs.items()]
            parts += [f"scheme={hydro['scheme']}"] if type(scheme) is not Godunov else []
            parts += [f"{k}={_fmt(v)}" for k, v in hydro.items() if own_default.get(k) != v]
            name = "_".join(re.sub(r"[^\w.,=+-]+", "", p) for p in parts)
        if not isinstance(name, str) or not _NAME_OK.fullmatch(name) or set(name) == {"."}:
            raise ValueError(f"member name must be a non-empty folder name of letters, digits "
                             f"and _.,=+-, got {name!r}")
        object.__setattr__(self, "hydro", hydro)
        object.__setattr__(self, "name", name)

    def _parameters(self):
        """Scalar parameters for coordinates: problem, its arguments (defaults filled in),
        the scheme options, threads."""
        from . import problems

        sig = inspect.signature(getattr(problems, self.problem))
        bound = sig.bind(**self.problem_kwargs)
        bound.apply_defaults()
        args = dict(bound.arguments)
        for k, par in sig.parameters.items():
            if par.kind is par.VAR_KEYWORD:
                args.update(args.pop(k))
        out = {"problem": self.problem}
        for prefix, items in (("problem", args), ("hydro", self.hydro)):
            for k, v in items.items():
                out[f"{prefix}_{k}" if k in _RESERVED or k in out else k] = v
        out["threads"] = self.threads
        return out

    def _json(self):
        cfg = dataclasses.asdict(self)
        f = self.analysis
        if f is not None:
            cfg["analysis"] = getattr(f, "__module__", "") + ":" + getattr(f, "__qualname__",
                                                                           repr(f))
        return cfg


def exact_l1(sim):
    """Mean absolute errors against the exact solution, for :attr:`Member.analysis`.

    Parameters
    ----------
    sim : gsph.Simulation
        A finished run of a scene with an exact solution (shock tubes).

    Returns
    -------
    dict
        ``L1_rho``, ``L1_v``, ``L1_p``, ``L1_u`` (see :func:`gsph.compare.l1_errors`).

    Examples
    --------
    >>> import gsph
    >>> sim = gsph.Simulation(gsph.problems.sod(n=20))
    >>> sim.run(0.02, progress=False)
    >>> sorted(exact_l1(sim))
    ['L1_p', 'L1_rho', 'L1_u', 'L1_v']
    """
    from .compare import l1_errors

    return {f"L1_{k}": v for k, v in l1_errors(sim.snapshot(), sim.scene).items()}


# ------------------------------------------------------------------------ worker side
def _record(member, folder):
    return dict(name=member.name, config=member._json(), status="ok", error="",
                traceback="", failed_during="", wall_time=None, steps=None,
                n_particles=None, time=None, t_end=member.t_end, E_tot_drift=None,
                momentum_drift=None, analysis={}, files=[], notes=[],
                timings={}, host=socket.gethostname(), pid=os.getpid(), folder=folder)


def _write_json(rec, diagnostics):
    from . import __version__

    out = {k: v for k, v in rec.items() if k != "folder"}
    out["gsph_version"] = __version__
    out["finished"] = datetime.datetime.now(datetime.timezone.utc).isoformat()
    path = os.path.join(rec["folder"], "member.json")
    with open(path, "w") as fh:
        json.dump(out, fh, indent=1, default=lambda v: v.item() if hasattr(v, "item") else str(v))
    rec["diagnostics"] = diagnostics
    return rec


def _run_member(member, folder, notes=()):
    """Run one member in this process and write its folder; a failing run is returned as a
    record with status "failed", never raised. A success removes the ``failed.chk`` of an
    earlier failed run of the same name; ``notes`` go into the record."""
    import numba

    from . import problems
    from .hydro import from_config
    from .simulation import Simulation, SimulationError

    rec = _record(member, folder)
    rec["notes"].extend(notes)
    start = _time.perf_counter()
    threads_before = numba.get_num_threads()
    stage, diag, sim = "setup", None, None
    try:
        os.makedirs(folder, exist_ok=True)
        threads = min(member.threads, numba.config.NUMBA_NUM_THREADS)
        if threads < member.threads:
            rec["notes"].append(f"threads capped at NUMBA_NUM_THREADS = {threads}")
        numba.set_num_threads(threads)
        scene = getattr(problems, member.problem)(**member.problem_kwargs)
        t_end = scene.t_end if member.t_end is None else member.t_end
        if t_end is None:
            raise ValueError(f"scene {scene.name!r} has no t_end of its own; give the member one")
        rec["t_end"], rec["n_particles"] = float(t_end), int(scene.particles.n)
        sim = Simulation(scene, hydro=from_config(member.hydro))
        rec["timings"]["setup_s"] = _time.perf_counter() - start
        stage = "run"
        try:
            sim.run(t_end, progress=False, checkpoint_path=os.path.join(folder, "failed.chk"))
        except SimulationError:
            rec["files"].append("failed.chk")
            raise
        finally:
            diag = sim.diagnostics()
            e, p = diag["E_tot"].values, diag["momentum"].values
            rec.update(wall_time=float(sim.wall_time), steps=int(sim.steps_taken),
                       time=float(sim.time), E_tot_drift=float((e[-1] - e[0]) / abs(e[0])),
                       momentum_drift=float(np.linalg.norm(p[-1] - p[0])))
        if sim.interrupted:
            rec["files"].append("failed.chk")
            raise RuntimeError(f"run interrupted (Ctrl-C) at t = {sim.time:.6g}")
        stage = "output"
        t0 = _time.perf_counter()
        if member.snapshot:
            sim.write(os.path.join(folder, "final.h5"))
            rec["files"].append("final.h5")
        _write_diagnostics(diag, folder, rec)
        rec["timings"]["output_s"] = _time.perf_counter() - t0
        if member.analysis is not None:
            stage = "analysis"
            t0 = _time.perf_counter()
            values = member.analysis(sim)
            if not isinstance(values, dict):
                raise TypeError(f"analysis must return a dict of numbers, got "
                                f"{type(values).__name__}")
            rec["analysis"] = {str(k): float(v) for k, v in values.items()}
            rec["timings"]["analysis_s"] = _time.perf_counter() - t0
    except Exception as err:
        rec.update(status="failed", error=f"{stage}: {type(err).__name__}: {err}",
                   traceback=traceback.format_exc(), failed_during=stage)
    finally:
        numba.set_num_threads(threads_before)
    stale = os.path.join(folder, "failed.chk")
    if "failed.chk" not in rec["files"] and os.path.exists(stale):
        if rec["status"] == "ok":
            os.remove(stale)
            rec["notes"].append("removed the failed.chk of an earlier failed run")
        else:
            rec["notes"].append("failed.chk is from an earlier run, not this one")
    rec["timings"]["total_s"] = _time.perf_counter() - start
    rec["files"].append("member.json")
    return _write_json(rec, diag)


def _write_diagnostics(diag, folder, rec):
    """``diagnostics.nc`` (h5netcdf if installed, else any netCDF engine xarray has);
    without one, a note in the record."""
    engine = "h5netcdf" if importlib.util.find_spec("h5netcdf") else None
    try:
        diag.to_netcdf(os.path.join(folder, "diagnostics.nc"), engine=engine)
    except (ImportError, ValueError) as err:
        rec["notes"].append(f"diagnostics.nc not written (no netCDF engine: {err})")
    else:
        rec["files"].append("diagnostics.nc")


def _lost(member, folder, err, reason=""):
    """Record of a member whose task died with the worker (or never reached one)."""
    rec = _record(member, folder)
    rec.update(status="failed", error=f"worker: {type(err).__name__}: {err}{reason}",
               failed_during="worker", traceback="".join(traceback.format_exception(err)))
    try:
        os.makedirs(folder, exist_ok=True)
        rec["files"].append("member.json")
        return _write_json(rec, None)
    except OSError:
        rec["diagnostics"] = None
        return rec


# ------------------------------------------------------------------------ parent side
_RETRY_NOTE = "run again, alone on a fresh worker, after a worker of the pool died"
_DIED_AGAIN = " (its worker died again when it ran alone on a fresh one)"


def _worker_died(executor, err):
    """Whether ``err`` is a process pool's dead worker, which :func:`_retry` handles."""
    return (isinstance(executor, concurrent.futures.ProcessPoolExecutor)
            and isinstance(err, BrokenProcessPool))


def _fresh_pool(executor):
    """A one-worker ProcessPoolExecutor started like ``executor``."""
    return concurrent.futures.ProcessPoolExecutor(
        1, mp_context=getattr(executor, "_mp_context", None),
        initializer=getattr(executor, "_initializer", None),
        initargs=getattr(executor, "_initargs", ()))


def _retry(indices, members, folders, executor, records, report):
    """Run once more the members whose process pool broke, each alone in a fresh one-worker
    pool (as many at once as ``executor`` has workers): a member whose worker dies again
    is recorded as lost and takes no other member with it."""
    queue, running, idle = list(indices), {}, []
    width = min(len(queue), max(1, getattr(executor, "_max_workers", 1)))
    try:
        while queue or running:
            while queue and len(running) < width:
                i = queue.pop(0)
                try:
                    pool = idle.pop() if idle else _fresh_pool(executor)
                    running[pool.submit(_run_member, members[i], folders[i],
                                        [_RETRY_NOTE])] = i, pool
                except Exception as err:
                    records[i] = _lost(members[i], folders[i], err)
                    report(i)
            done, _ = concurrent.futures.wait(running,
                                              return_when=concurrent.futures.FIRST_COMPLETED)
            for fut in done:
                i, pool = running.pop(fut)
                try:
                    records[i] = fut.result()
                    idle.append(pool)
                except BrokenProcessPool as err:
                    records[i] = _lost(members[i], folders[i], err, _DIED_AGAIN)
                    pool.shutdown(wait=False)
                except Exception as err:
                    records[i] = _lost(members[i], folders[i], err)
                    idle.append(pool)
                report(i)
    finally:
        for pool in idle:
            pool.shutdown()
        for _, pool in running.values():
            pool.shutdown(wait=False, cancel_futures=True)


def _members(configs):
    if isinstance(configs, (Member, dict)):
        configs = [configs]
    members = []
    for i, cfg in enumerate(configs):
        label = f"member {i}" + (f" ({cfg.get('name')!r})" if isinstance(cfg, dict)
                                 and cfg.get("name") else "")
        if isinstance(cfg, dict):
            unknown = set(cfg) - {f.name for f in dataclasses.fields(Member)}
            if unknown:
                raise ValueError(f"{label}: unknown keys {sorted(unknown)}")
            try:
                cfg = Member(**cfg)
            except (TypeError, ValueError) as err:
                raise ValueError(f"{label}: {err}") from None
        elif not isinstance(cfg, Member):
            raise TypeError(f"{label} must be a gsph.ensemble.Member or a dict, got "
                            f"{type(cfg).__name__}")
        members.append(cfg)
    if not members:
        raise ValueError("the ensemble has no members")
    seen = {}
    for i, m in enumerate(members):
        if m.name in seen:
            raise ValueError(f"members {seen[m.name]} and {i} have the same name {m.name!r}; "
                             "give them distinct names")
        seen[m.name] = i
    return members


def _column(values):
    """Values over members as one array: ints, floats (None -> NaN), str (None -> "") or
    bools; None when they are not scalars of one kind."""
    present = [v for v in values if v is not None]
    if all(isinstance(v, bool) for v in present) and len(present) == len(values) > 0:
        return np.array(values, dtype=bool)
    if all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in present):
        if present and len(present) == len(values) and all(isinstance(v, numbers.Integral)
                                                           for v in present):
            return np.array(values, dtype=np.int64)
        return np.array([np.nan if v is None else v for v in values], dtype=float)
    if all(isinstance(v, str) for v in present):
        return np.array(["" if v is None else v for v in values], dtype=str)
    return None


def _merge(members, records, out, executor, diagnostics):
    import xarray as xr

    from . import __version__

    diags = [r["diagnostics"] for r in records]
    ref = next((d for d in diags if d is not None), None)
    units = (lambda name: ref[name].attrs.get("units", "")) if ref is not None else (lambda n: "")
    n_ps = [r["n_particles"] * r["steps"] / r["wall_time"] if r["steps"] and r["wall_time"]
            else None for r in records]
    variables = {
        "status": ([r["status"] for r in records], "", "ok or failed"),
        "error": ([r["error"] for r in records], "", "stage: exception type: message"),
        "wall_time": ([r["wall_time"] for r in records], "s", "wall-clock time of sim.run"),
        "steps": ([r["steps"] for r in records], "", "time steps taken"),
        "n_particles": ([r["n_particles"] for r in records], "", "number of particles"),
        "particle_steps_per_s": (n_ps, "1/s", "n_particles * steps / wall_time"),
        "time": ([r["time"] for r in records], units("time"), "final time"),
        "E_tot_drift": ([r["E_tot_drift"] for r in records], "",
                        "relative total energy drift (E_tot(end) - E_tot(0)) / |E_tot(0)|"),
        "momentum_drift": ([r["momentum_drift"] for r in records], units("momentum"),
                           "|P(end) - P(0)| of the total momentum (walls exert forces)"),
    }
    ds = xr.Dataset(coords={"ensemble": [m.name for m in members]})
    for name, (values, unit, long_name) in variables.items():
        ds[name] = ("ensemble", _column(values), {"units": unit, "long_name": long_name})
    keys = list(dict.fromkeys(k for r in records for k in r["analysis"]))
    for k in keys:
        name = f"analysis_{k}" if k in _RESERVED or k in ds else k
        ds[name] = ("ensemble", np.array([r["analysis"].get(k, np.nan) for r in records]),
                    {"long_name": f"analysis value {k}"})
    params = [m._parameters() for m in members]
    params = [dict(p, t_end=r["t_end"]) for p, r in zip(params, records)]
    for k in dict.fromkeys(k for p in params for k in p):
        col = _column([p.get(k) for p in params])
        if col is not None and k not in ds and (col.dtype.kind != "f" or not np.isnan(col).all()):
            ds.coords[k] = ("ensemble", col)
    if "t_end" in ds.coords:
        ds["t_end"].attrs["units"] = units("time")
    if diagnostics and ref is not None:
        _merge_diagnostics(ds, diags, ref)
    ds.attrs.update(output_dir=out, gsph_version=__version__,
                    executor="serial" if executor is None else type(executor).__name__,
                    created=datetime.datetime.now(datetime.timezone.utc).isoformat())
    return ds


def _merge_diagnostics(ds, diags, ref):
    """``diag_<var>`` on ("ensemble", "record"[, "xyz"]): each member's diagnostics over its
    records (one per step, from t = 0), padded with NaN."""
    n_rec = max(d.sizes["time"] for d in diags if d is not None)
    for var in ["time"] + list(ref.data_vars):
        shape = (len(diags), n_rec) + ref[var].shape[1:]
        arr = np.full(shape, np.nan)
        for i, d in enumerate(diags):
            if d is not None:
                arr[i, :d.sizes["time"]] = d[var].values
        ds[f"diag_{var}"] = (("ensemble", "record") + ref[var].dims[1:], arr,
                             dict(ref[var].attrs))
    ds.coords["xyz"] = ref["xyz"].values


def run(configs, executor=None, output_dir="ensemble", progress=None, diagnostics=True):
    """Run many simulations, one task per member, and merge their results.

    Parameters
    ----------
    configs : iterable of Member or dict
        The members (a dict holds :class:`Member`'s arguments). All are checked here
        before any is submitted: an unknown problem, a bad keyword argument, a bad scheme
        config or a duplicate name raises ValueError naming the member.
    executor : concurrent.futures.Executor, optional
        Where the members run (``executor.submit``); None runs them one after another in
        this process. The executor is not shut down.
    output_dir : str or path
        Each member writes ``output_dir/<name>/``: ``member.json`` (config, status, error
        and traceback, timings, files, notes), ``diagnostics.nc``, ``final.h5`` (if
        ``snapshot``) and ``failed.chk`` (the last good state of a failed run; a later
        successful run of the same name removes it).
    progress : bool, optional
        A line to stderr per finished member; None prints them once the ensemble has
        taken more than 5 s.
    diagnostics : bool
        Merge every member's diagnostics over time into the result (``diag_<var>``).

    Returns
    -------
    xarray.Dataset
        Along dimension ``ensemble`` (coordinate: member names, in the order given):
        ``status`` ("ok"/"failed"), ``error`` ("" if ok), ``wall_time`` (s, of
        ``sim.run``), ``steps``, ``n_particles``, ``particle_steps_per_s``, final
        ``time``, ``E_tot_drift`` (relative), ``momentum_drift``, one variable per
        analysis value (NaN where missing); coordinates ``problem``, the problem's scalar
        arguments (defaults filled in), the scheme's options (``scheme``, ``order``,
        ``interpolation``, ``riemann``, ...), ``threads`` and ``t_end``; with
        ``diagnostics``, ``diag_time``, ``diag_E_tot``, ... on ("ensemble", "record"),
        padded with NaN. Integer columns turn float (NaN) where a member has no value.
        A failed member (an exception in its run or analysis, or its worker dying) is
        reported, never raised. With a ``ProcessPoolExecutor``, the members that a dying
        worker took down (the one that killed it and the innocent ones running or
        pending) run once more, each alone in a fresh one-worker pool; one whose worker
        dies again is reported as failed during "worker".

    Notes
    -----
    Results are bitwise identical whichever executor runs them (the kernels do not
    depend on the thread count). ``wall_time`` of the first run in a fresh worker
    includes loading the compiled kernels from Numba's cache (milliseconds).

    Examples
    --------
    >>> import tempfile
    >>> from gsph.ensemble import Member, run
    >>> members = [Member("sod", {"n": n}, t_end=0.02) for n in (20, 40)]
    >>> ds = run(members, output_dir=tempfile.mkdtemp())
    >>> ds["status"].values.tolist(), ds["n"].values.tolist()
    (['ok', 'ok'], [20, 40])
    >>> ds["ensemble"].values.tolist()
    ['sod_n=20', 'sod_n=40']
    """
    members = _members(configs)
    if executor is not None:
        for i, m in enumerate(members):
            try:
                pickle.dumps(m)
            except Exception as err:
                raise ValueError(f"member {i} ({m.name!r}) cannot be pickled for the executor "
                                 f"({type(err).__name__}: {err}); use a module-level "
                                 "analysis function") from None
    out = os.path.abspath(os.fspath(output_dir))
    os.makedirs(out, exist_ok=True)
    folders = [os.path.join(out, m.name) for m in members]
    start = _time.perf_counter()
    records = [None] * len(members)

    def report(i):
        done = sum(r is not None for r in records)
        if progress if progress is not None else _time.perf_counter() - start > 5.0:
            r = records[i]
            wall = "" if r["wall_time"] is None else f" {r['wall_time']:.3g} s"
            err = f" ({r['error']})" if r["error"] else ""
            print(f"gsph.ensemble: {done}/{len(members)} {r['name']}: {r['status']}"
                  f"{wall}{err}", file=sys.stderr, flush=True)

    if executor is None:
        for i, m in enumerate(members):
            records[i] = _run_member(m, folders[i])
            report(i)
    else:
        futures, died = {}, []
        for i, m in enumerate(members):
            try:
                futures[executor.submit(_run_member, m, folders[i])] = i
            except Exception as err:
                if _worker_died(executor, err):
                    died.append(i)
                else:
                    records[i] = _lost(m, folders[i], err)
                    report(i)
        for fut in concurrent.futures.as_completed(futures):
            i = futures[fut]
            try:
                records[i] = fut.result()
            except (Exception, concurrent.futures.CancelledError) as err:
                if _worker_died(executor, err):
                    died.append(i)
                    continue
                records[i] = _lost(members[i], folders[i], err)
            report(i)
        if died:
            _retry(sorted(died), members, folders, executor, records, report)
    return _merge(members, records, out, executor, diagnostics)
