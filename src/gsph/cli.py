"""The ``gsph`` command: ``gsph run PROBLEM [options]``, ``gsph info FILE``,
``gsph warmup``, ``gsph bench work-precision [options]``, ``gsph --version``."""
import argparse
import ast
import inspect
import re
import sys
import time

from . import __version__, problems
from .hydro import Godunov, StandardSPH
from .simulation import Simulation, SimulationError

SCHEMES = {
    "sph": None,
    "gsph1": dict(order=1, interpolation="linear"),
    "gsph2": dict(order=2, interpolation="cubic"),
    "gsph2-linear": dict(order=2, interpolation="linear"),
}

_TUBE_N = "particles along x in the left state"
#: The problems of ``gsph run``: each one's scene function, the dimensions it has (the
#: first is its default), what ``--n`` counts, and the self-gravity it needs ("gas":
#: hydro and gravity; "stars": gravity alone, collisionless).
PROBLEMS = {
    "sod": (problems.sod, (1, 2, 3), _TUBE_N, None),
    "lax": (problems.lax, (1, 2, 3), _TUBE_N, None),
    "toro123": (problems.toro123, (1, 2, 3), _TUBE_N, None),
    "i02_extreme": (problems.i02_extreme, (1, 2, 3), _TUBE_N, None),
    "pressure_ratio": (problems.pressure_ratio, (1, 2, 3), _TUBE_N, None),
    "cold_collision": (problems.cold_collision, (1, 2, 3), _TUBE_N, None),
    "shock_tube": (problems.shock_tube, (1, 2, 3), _TUBE_N, None),
    "leblanc": (problems.leblanc, (1,), "particles in the left state, x < 3", None),
    "woodward_colella": (problems.woodward_colella, (1,), "particles in [0, 1]", None),
    "simple_wave": (problems.simple_wave, (1, 2, 3),
                    "particles along x in the periodic [0, 1]^d (n^d in all)", None),
    "sedov": (problems.sedov, (3, 1, 2), "particles per dimension (an n^d lattice)", None),
    "noh": (problems.noh, (2, 1, 3), "particles per dimension of [-1, 1]^d", None),
    "gresho": (problems.gresho, (2,), "particles per dimension", None),
    "kelvin_helmholtz": (problems.kelvin_helmholtz, (2,),
                         "particles per unit length in the light layers (a multiple of 4)",
                         None),
    "riemann_2d": (problems.riemann_2d, (2,),
                   "particles per unit length in the densest quadrant", None),
    "evrard": (problems.evrard, (3,), "about this many particles", "gas"),
    "cloud": (problems.cloud, (3,), "about this many particles", "gas"),
    "plummer": (problems.plummer, (3,), "particles (collisionless)", "stars"),
}


def _dims(name):
    """The dimensions ``gsph run NAME`` offers: those of :data:`PROBLEMS`, or only the first
    where the scene function takes no ``dim``."""
    func, dims = PROBLEMS[name][:2]
    return dims if "dim" in inspect.signature(func).parameters else dims[:1]


def make_scheme(name, riemann="exact", cfl=None):
    """A hydro scheme from its command-line name."""
    if name not in SCHEMES:
        raise ValueError(f"unknown scheme {name!r}; choose one of {', '.join(SCHEMES)}")
    opts = {} if cfl is None else {"cfl": cfl}
    if name == "sph":
        return StandardSPH(**opts)
    return Godunov(**SCHEMES[name], riemann=riemann, **opts)


def _value(text):
    """A command-line value: a Python literal, a quantity such as '2 pc', else the text."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        pass
    if re.match(r"\s*[-+]?(\d|\.\d)", text):
        import astropy.units as u

        try:
            return u.Quantity(text)
        except (TypeError, ValueError):
            raise ValueError(f"cannot read {text!r} as a number or a quantity "
                             "(e.g. '1.5 Myr')") from None
    return text


def _params(func, name, items):
    """The keyword arguments of ``-p NAME=VALUE``, checked against ``func``'s signature
    (the named tubes pass their ``**kwargs`` on to :func:`gsph.problems.shock_tube`)."""
    params = inspect.signature(func).parameters
    named = [k for k, v in params.items() if v.kind is not inspect.Parameter.VAR_KEYWORD]
    if len(named) < len(params):
        named += [k for k in inspect.signature(problems.shock_tube).parameters
                  if k not in ("left", "right", "name", "t_end", "gamma") + tuple(named)]
    allowed = [k for k in named if k not in ("n", "dim")]
    out = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"-p takes NAME=VALUE, got {item!r}")
        if key in ("n", "dim"):
            raise ValueError(f"give {key} with --{key}, not -p")
        if key not in allowed:
            raise ValueError(f"{name} has no parameter {key!r}; its parameters are "
                             f"{', '.join(allowed) or 'none'} (see help(gsph.problems.{name}))")
        out[key] = _value(text)
    missing = [k for k, v in params.items() if v.default is inspect.Parameter.empty
               and v.kind is not inspect.Parameter.VAR_KEYWORD and k not in out]
    if missing:
        raise ValueError(f"{name} needs " + " and ".join(f"-p {k}=..." for k in missing)
                         + f" (see help(gsph.problems.{name}))")
    return out


def _scene(args):
    """The scene of ``args.problem`` with --n, --dim and -p, and the gravity it needs."""
    func, _, _, gravity = PROBLEMS[args.problem]
    dims = _dims(args.problem)
    kwargs = _params(func, args.problem, args.param)
    if args.dim is not None and args.dim not in dims:
        only = " or ".join(f"{d}D" for d in sorted(dims))
        raise ValueError(f"{args.problem} is {only} only; --dim {args.dim} does not apply")
    if len(dims) > 1:
        kwargs["dim"] = dims[0] if args.dim is None else args.dim
    if args.n is not None:
        kwargs["n"] = args.n
    if gravity is None and args.gravity is not None:
        raise ValueError(f"{args.problem} has no self-gravity: --gravity applies to "
                         f"{', '.join(k for k, v in PROBLEMS.items() if v[3])}")
    if args.riemann is not None and args.scheme == "sph":
        raise ValueError("--riemann applies to the Godunov schemes, not to --scheme sph")
    if gravity == "stars":
        given = [f"--{k}" for k in ("scheme", "riemann", "cfl") if getattr(args, k) is not None]
        if given:
            raise ValueError(f"{args.problem} is collisionless (gravity only, no gas): "
                             f"{', '.join(given)} does not apply")
    return func(**kwargs), gravity


def _time(text):
    """--t-end: a number in code units, or a quantity such as '1.5 Myr'."""
    value = _value(text)
    if isinstance(value, bool) or not (isinstance(value, (int, float)) or hasattr(value, "unit")):
        raise argparse.ArgumentTypeError(f"expected a time (a number or e.g. '1.5 Myr'), "
                                         f"got {text!r}")
    return value


def _picture(scene):
    """What ``--plot`` draws for ``scene``: "tube" (profiles over the exact solution),
    "radial" (radial profiles over it: sedov, noh) or "image" (2D and 3D); ValueError
    for a 1D scene without an exact solution."""
    kind = (scene.reference or {}).get("kind")
    if kind in ("sedov", "noh"):
        return "radial"
    if scene.dim == 1:
        return "tube"
    return "image"


def _plot(ds, scene, path):
    """Draw the picture :func:`_picture` chooses; the image is a density projection
    (along z in 3D), with linear colours in an open box (its empty pixels hold zero)."""
    from . import analytic, plotting

    ref = scene.reference or {}
    picture = _picture(scene)
    if picture == "tube":
        states = (ref["left"], ref["right"]) if ref.get("kind") == "riemann" else ()
        log = tuple(k for k in ("rho", "p") if states and
                    max(s[k] for s in states) > 100.0 * min(s[k] for s in states))
        return plotting.plot_tube(ds, scene, path, log=log)
    if picture == "image":
        return plotting.plot_image(ds, field="rho", kind="projection", path=path)
    t = float(ds.attrs["time"])
    if ref["kind"] == "sedov":
        def exact(r):
            return analytic.sedov(r, t, ref["energy"], ref["rho0"], ref["gamma"], ref["dim"])
    else:
        def exact(r):
            return analytic.noh(r, t, ref["dim"], ref["gamma"], ref["rho0"], ref["v0"])
    return plotting.plot_radial(ds, exact, path, title=f"{scene.name}: t = {t:.4g}")


def _run(args):
    from .compare import l1_errors

    start = time.perf_counter()
    if args.restart:
        fixed = ("n", "dim", "scheme", "riemann", "cfl", "gravity")
        if (args.problem is not None or args.param
                or any(getattr(args, k) is not None for k in fixed)):
            raise ValueError("--restart continues the checkpoint's own scene, scheme and "
                             "physics: it takes no problem, -p, --n, --dim, --scheme, "
                             "--riemann, --cfl or --gravity")
        sim = Simulation.restart(args.restart)
        scene, hydro = sim.scene, sim.hydro
        print(f"restarted from {args.restart} at step {sim.step_count}, t = {sim.time:.6g}")
    else:
        if args.problem is None:
            raise ValueError("give a problem to run (e.g. 'gsph run sod') or --restart FILE")
        scene, gravity = _scene(args)
        print(f"set up {scene.name} in {time.perf_counter() - start:.2f} s", flush=True)
        if args.plot:
            _picture(scene)  # refuses before the run, not after it
        hydro = False if gravity == "stars" else make_scheme(
            args.scheme or "gsph2", riemann=args.riemann or "exact", cfl=args.cfl)
        solver = None
        if gravity is not None:
            from . import gravity as grav

            solver = grav.Direct() if args.gravity == "direct" else grav.Tree()
        sim = Simulation(scene, hydro=hydro, gravity=solver, timesteps=args.timesteps)
    t_end = args.t_end if args.t_end is not None else scene.t_end
    if t_end is None:
        raise ValueError("this scene has no customary end time: give --t-end")
    sim.run(t_end, progress=None if not args.quiet else False, max_steps=args.max_steps,
            checkpoint_path=args.checkpoint, checkpoint_wall=600.0 if args.checkpoint else None)
    if sim.interrupted:
        return 130
    if args.checkpoint:
        sim.checkpoint(args.checkpoint)
        print(f"wrote checkpoint {args.checkpoint}")
    wall = time.perf_counter() - start
    ds = sim.snapshot()
    n = scene.particles.n
    units = scene.particles.units
    t_unit = "" if units.dimensionless else " " + units.unit_string("time")
    print(f"{scene.name}: N = {n}, dim = {scene.dim}, "
          + (f"scheme = {hydro!r}" if hydro else "no gas (gravity only)")
          + (f", gravity = {sim.gravity!r}" if sim.gravity is not None else ""))
    print(f"t = {sim.time:.6g}{t_unit} after {sim.step_count} steps, wall time {wall:.2f} s "
          f"({1e6 * sim.wall_time / max(1, sim.steps_taken * n):.2f} us per particle-step)")
    e_tot = sim.diagnostics()["E_tot"].values
    print(f"E_tot: {e_tot[0]:.6g} -> {e_tot[-1]:.6g} (relative change "
          f"{(e_tot[-1] - e_tot[0]) / abs(e_tot[0]):.2e})")
    if (scene.reference or {}).get("kind") in ("riemann", "simple_wave"):
        lo, hi = scene.box.lo[0], scene.box.hi[0]
        margin = 0.1 * (hi - lo)
        err = l1_errors(ds, scene, x_range=(lo + margin, hi - margin))
        print("L1 errors (mean |f - f_exact| over the central 80% of the tube): "
              + ", ".join(f"{k} {v:.3e}" for k, v in err.items()))
    if args.output:
        from .io import write

        write(ds, args.output)
        print(f"wrote {args.output}")
    if args.plot:
        _plot(ds, scene, args.plot)
        print(f"wrote {args.plot}")
    return 0


def _info(path):
    import os

    import h5py
    import numpy as np

    if not os.path.exists(path):
        raise ValueError(f"no such file: {path}")
    from .io import check, read

    with h5py.File(path, "r") as f:
        is_checkpoint = "meta" in f.attrs
    if is_checkpoint:
        from .io.checkpoint import read_checkpoint

        meta, state, _ = read_checkpoint(path)
        sc = meta["scene"]
        print(f"{path}: gsph checkpoint ({meta['format']}, gsph {meta['gsph_version']})")
        print(f"  scene {sc['name']!r}, {len(state['mass'])} particles, {sc['dim']}D, "
              f"gamma = {sc['gamma']:.6g}, box {sc['box']}")
        print(f"  step {meta['step_count']}, t = {meta['time']:.6g}, units {meta['units']}")
        print(f"  scheme {meta['hydro']}")
        return 0
    problems = check(path)
    if problems:
        print(f"{path}: not a valid gsph snapshot:")
        for p in problems:
            print(f"  - {p}")
        return 1
    ds = read(path)
    a = ds.attrs
    print(f"{path}: gsph-HDF5 v1 snapshot (gsph {a['gsph_version']})")
    print(f"  scene {a['scene']!r}, {ds.sizes['particle']} particles, {a['dim']}D, "
          f"t = {a['time']:.6g} {a['time_units']}, step {a['step']}, gamma = {a['gamma']:.6g}")
    print(f"  scheme {a['scheme']}, kernel {a['kernel']}")
    for name in ("rho", "p", "u", "h", "m"):
        v = ds[name].values
        print(f"  {name:4s} min {np.min(v):.4e}  max {np.max(v):.4e}  [{ds[name].attrs['units']}]")
    return 0


def _warmup(args):
    """Compile every Numba kernel once: a few steps of tiny runs (kernels are cached on disk,
    so later runs load them in a fraction of a second)."""
    from . import gravity

    runs = [("1D tube, Godunov", problems.sod(n=32), Godunov(), None),
            ("1D tube, standard SPH", problems.sod(n=32), StandardSPH(), None),
            ("2D slab, Godunov", problems.sod(n=16, dim=2), Godunov(), None),
            ("3D blast, Godunov (Wendland C4)", problems.noh(n=8, dim=3), Godunov(), None),
            ("3D sphere, Godunov (C4) + tree gravity", problems.evrard(n=500), Godunov(),
             gravity.Tree()),
            ("3D sphere, standard SPH + tree gravity", problems.evrard(n=500), StandardSPH(),
             gravity.Tree())]
    total = time.perf_counter()
    for label, scene, hydro, solver in runs:
        t0 = time.perf_counter()
        sim = Simulation(scene, hydro=hydro, gravity=solver)
        sim.run(scene.t_end, progress=False, max_steps=2)
        print(f"{label:40s} {time.perf_counter() - t0:7.2f} s", flush=True)
    print(f"{'total':40s} {time.perf_counter() - total:7.2f} s (compiled kernels are cached: "
          "later runs start in well under a second)")
    return 0


def _bench(args):
    import os

    from . import workprecision as wp

    os.makedirs(args.output, exist_ok=True)
    if args.dim == 3:
        args.problems = args.problems or list(wp.PROBLEMS_3D)
        args.schemes = args.schemes or list(wp.SCHEMES_3D)
    sizes = ({p: args.sizes for p in (args.problems or wp.DEFAULT_PROBLEMS)} if args.sizes
             else None)
    ds = wp.study(args.problems, args.schemes, sizes=sizes, threads=tuple(args.threads),
                  repeats=args.repeats, output_dir=os.path.join(args.output, "runs"))
    path = os.path.join(args.output, "work_precision.nc")
    ds.to_netcdf(path)
    print(f"{'problem':15s} {'scheme':22s} {'n':>6s} {'thr':>3s} {'wall [s]':>9s} "
          f"{'steps':>6s} {'error':>10s}")
    for k in range(ds.sizes["run"]):
        r = ds.isel(run=k)
        print(f"{str(r.problem.values):15s} {str(r.scheme.values):22s} {int(r.n):6d} "
              f"{int(r.threads):3d} {float(r.wall_time):9.3f} {float(r.steps):6.0f} "
              f"{float(r.error):10.3e}" + ("" if r.status == "ok" else f"  {r.message.values}"))
    for prob in sorted(set(ds.problem.values.tolist())):
        png = os.path.join(args.output, f"work_precision_{prob}.png")
        wp.plot(ds, prob, png, threads=min(args.threads),
                target=1e-3 if prob == "sod" else None)
        print(f"wrote {png}")
    print(f"wrote {path}")
    return 0


def _problem_list():
    """The epilog of ``gsph run --help``: every problem, its dimensions and its --n."""
    import textwrap

    lines = ["problems: dimensions (the first is the default), what --n counts (default)"]
    for name, (func, _, n_text, gravity) in PROBLEMS.items():
        n_default = inspect.signature(func).parameters["n"].default
        extra = {"gas": "; tree gravity", "stars": "; gravity only"}.get(gravity, "")
        dims = "/".join(map(str, _dims(name)))
        lines.append(textwrap.fill(f"{name:17s} {dims}D  --n: {n_text} "
                                   f"({n_default}){extra}", 88, initial_indent="  ",
                                   subsequent_indent=" " * 28))
    lines.append(textwrap.fill("A problem's other parameters: -p NAME=VALUE, see "
                               "help(gsph.problems.NAME); e.g. -p start=glass for evrard, "
                               "-p config=4 for riemann_2d, -p \"radius=2 pc\" for cloud. "
                               "shock_tube needs its states and an end time:", 88))
    lines.append("  gsph run shock_tube -p \"left={'rho': 1, 'p': 1}\" "
                 "-p \"right={'rho': 0.125, 'p': 0.1}\" --t-end 0.2")
    return "\n".join(lines)


def _parser():
    parser = argparse.ArgumentParser(prog="gsph", description="Godunov SPH (Inutsuka 2002)")
    parser.add_argument("--version", action="version", version=f"gsph {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a ready-made problem",
                         description="Run a problem of gsph.problems, print a summary, and "
                                     "optionally write a snapshot and a picture.",
                         epilog=_problem_list(),
                         formatter_class=argparse.RawDescriptionHelpFormatter)
    run.add_argument("problem", nargs="?", choices=list(PROBLEMS), metavar="PROBLEM",
                     help="the problem to run (listed below)")
    run.add_argument("--restart", default=None, metavar="FILE",
                     help="continue from a checkpoint instead of starting a problem")
    run.add_argument("--checkpoint", default=None, metavar="FILE",
                     help="write a checkpoint every 10 minutes, on Ctrl-C and at the end")
    run.add_argument("--n", type=int, default=None,
                     help="resolution; what it counts depends on the problem (listed below; "
                          "default: the problem's own)")
    run.add_argument("--dim", type=int, default=None, choices=(1, 2, 3),
                     help="number of dimensions, where the problem has several (default: "
                          "its first, listed below)")
    run.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE",
                     help="another parameter of the problem's function (repeatable); VALUE "
                          "is a Python literal, a quantity such as '2 pc', or a word")
    run.add_argument("--scheme", default=None, choices=list(SCHEMES),
                     help="hydro scheme: gsph2 (default; second order, cubic "
                          "interpolation), gsph2-linear, gsph1 (first order) or sph "
                          "(standard SPH with artificial viscosity)")
    run.add_argument("--riemann", default=None, choices=("exact", "hllc", "two_shock"),
                     help="Riemann solver of the Godunov schemes (default exact)")
    run.add_argument("--cfl", type=float, default=None,
                     help="Courant factor of the time step (default: the scheme's)")
    run.add_argument("--timesteps", default="global", choices=("global", "individual"),
                     help="one step for all particles (default), or each its own "
                          "(Godunov SPH; gsph.timeline)")
    run.add_argument("--gravity", default=None, choices=("tree", "direct"),
                     help="self-gravity solver of evrard, cloud and plummer (default tree)")
    run.add_argument("--t-end", type=_time, default=None, dest="t_end", metavar="T",
                     help="end time, in code units or with a unit ('1.5 Myr'; default: the "
                          "problem's own)")
    run.add_argument("--max-steps", type=int, default=None, dest="max_steps", metavar="N",
                     help="stop after N steps even before the end time")
    run.add_argument("-o", "--output", default=None, metavar="FILE",
                     help="write the final state as a gsph-HDF5 snapshot")
    run.add_argument("--plot", default=None, metavar="PNG",
                     help="draw the final state: profiles over the exact solution (tubes), "
                          "radial profiles over it (sedov, noh), else a density image "
                          "(a projection along z in 3D); needs matplotlib")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    info = sub.add_parser("info", help="summarise a gsph-HDF5 snapshot or a checkpoint",
                          description="Summarise a gsph-HDF5 snapshot or a checkpoint.")
    info.add_argument("file", help="the snapshot or checkpoint")
    sub.add_parser("warmup", help="compile the Numba kernels once and report the time",
                   description="Compile every Numba kernel (tiny 1D, 2D and 3D runs of the "
                               "Godunov scheme, standard SPH and tree gravity) and report "
                               "the time; the compiled kernels are cached for later runs.")
    bench = sub.add_parser("bench", help="benchmarks (gsph bench work-precision --help)",
                           description="Benchmarks.")
    which = bench.add_subparsers(dest="which", required=True, metavar="BENCHMARK")
    wp_run = which.add_parser("work-precision",
                              help="error against wall time, schemes x resolutions",
                              description="Error against wall-clock time for schemes x "
                                          "resolutions (docs: what accuracy costs); writes "
                                          "work_precision.nc, one PNG per problem, a table.")
    from .workprecision import PROBLEMS as WP_PROBLEMS, SCHEMES as WP_SCHEMES

    wp_run.add_argument("--problems", nargs="+", choices=sorted(WP_PROBLEMS), default=None,
                        metavar="PROBLEM",
                        help="problems to study (default: those of "
                             "gsph.workprecision.study)")
    wp_run.add_argument("--schemes", nargs="+", choices=list(WP_SCHEMES), default=None,
                        metavar="SCHEME",
                        help="schemes to compare (default: those of "
                             "gsph.workprecision.study)")
    wp_run.add_argument("--dim", type=int, choices=(3,), default=None,
                        help="3: the 3D study (gsph.workprecision.PROBLEMS_3D with "
                             "SCHEMES_3D) unless --problems/--schemes say otherwise")
    wp_run.add_argument("--sizes", nargs="+", type=int, default=None, metavar="N",
                        help="resolution ladder (the problems' n) instead of each one's own")
    wp_run.add_argument("--threads", nargs="+", type=int, default=[1], metavar="T",
                        help="Numba thread counts to time (default 1)")
    wp_run.add_argument("--repeats", type=int, default=3,
                        help="runs per point, their median wall time is kept (default 3)")
    wp_run.add_argument("-o", "--output", default="work-precision", metavar="DIR",
                        help="folder for work_precision.nc, the PNGs and the runs")
    return parser


def main(argv=None):
    """Entry point of the ``gsph`` console script."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "bench":
            return _bench(args)
        if args.command == "warmup":
            return _warmup(args)
        return _run(args) if args.command == "run" else _info(args.file)
    except (ValueError, TypeError, OSError) as err:
        print(f"gsph: error: {err}", file=sys.stderr)
        return 2
    except SimulationError as err:
        print(f"gsph: the run failed: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
