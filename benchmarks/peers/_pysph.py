"""What the PySPH peers share: set up a PySPH Application and time its solve."""
import tempfile
import time


def timed_solve(app, argv, prefix, openmp=False):
    """``app.setup`` (PySPH compiles its kernels here, untimed) with ``argv`` plus a fresh
    output folder (``prefix``), quiet and without output files, then ``app.solve()``;
    returns (output folder, solve wall time in s)."""
    out = tempfile.mkdtemp(prefix=prefix)
    argv = list(argv) + ["-d", out, "-q", "--disable-output"] + (["--openmp"] if openmp else [])
    app.setup(argv)
    start = time.perf_counter()
    app.solve()
    return out, time.perf_counter() - start
