"""The ``gsph`` command: ``gsph run PROBLEM [options]``."""
import argparse
import sys
import time

from . import problems
from .hydro import Godunov

SCHEMES = {
    "gsph1": dict(order=1, interpolation="linear"),
    "gsph2": dict(order=2, interpolation="cubic"),
    "gsph2-linear": dict(order=2, interpolation="linear"),
}
PROBLEMS = {"sod": problems.sod}


def make_scheme(name, riemann="exact", cfl=None):
    """A hydro scheme from its command-line name."""
    if name not in SCHEMES:
        raise ValueError(f"unknown scheme {name!r}; choose one of {', '.join(SCHEMES)}")
    opts = dict(SCHEMES[name], riemann=riemann)
    if cfl is not None:
        opts["cfl"] = cfl
    return Godunov(**opts)


def _run(args):
    from .compare import l1_errors
    from .simulation import Simulation

    scene = PROBLEMS[args.problem](n=args.n, dim=args.dim)
    hydro = make_scheme(args.scheme, riemann=args.riemann, cfl=args.cfl)
    t_end = args.t_end if args.t_end is not None else scene.t_end
    start = time.perf_counter()
    sim = Simulation(scene, hydro=hydro)
    sim.run(t_end, progress=None if not args.quiet else False)
    wall = time.perf_counter() - start
    ds = sim.snapshot()
    n = scene.particles.n
    print(f"{scene.name}: N = {n}, dim = {scene.dim}, scheme = {hydro!r}")
    print(f"t = {sim.time:.6g} after {sim.step_count} steps, wall time {wall:.2f} s "
          f"({1e6 * sim.wall_time / max(1, sim.step_count * n):.2f} us per particle-step)")
    if scene.reference:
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
        from .plotting import plot_tube
        plot_tube(ds, scene, args.plot)
        print(f"wrote {args.plot}")
    return 0


def main(argv=None):
    """Entry point of the ``gsph`` console script."""
    parser = argparse.ArgumentParser(prog="gsph", description="Godunov SPH (Inutsuka 2002)")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a ready-made problem")
    run.add_argument("problem", choices=sorted(PROBLEMS))
    run.add_argument("--n", type=int, default=640, help="particles along x in the left state")
    run.add_argument("--dim", type=int, default=1, choices=(1, 2, 3))
    run.add_argument("--scheme", default="gsph2", choices=sorted(SCHEMES))
    run.add_argument("--riemann", default="exact", choices=("exact", "hllc", "two_shock"))
    run.add_argument("--cfl", type=float, default=None)
    run.add_argument("--t-end", type=float, default=None, dest="t_end")
    run.add_argument("-o", "--output", default=None, help="write a gsph-HDF5 snapshot")
    run.add_argument("--plot", default=None, help="draw rho, v, p, u against the exact solution")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    try:
        return _run(args)
    except (ValueError, TypeError) as err:
        print(f"gsph: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
