import os
import subprocess
import sys

import numpy as np
import pytest

import gsph


def periodic_box(n, dim=3, order=2, seed=1, amp_v=0.1, amp_p=0.2, jitter=0.1, gamma=5 / 3):
    """A periodic unit box of n**dim particles with random velocity and pressure
    perturbations (uniform density)."""
    rng = np.random.default_rng(seed)
    g = (np.arange(n) + 0.5) / n
    pos = np.stack(np.meshgrid(*([g] * dim), indexing="ij"), -1).reshape(-1, dim)
    pos = (pos + rng.uniform(-jitter, jitter, pos.shape) / n) % 1.0
    vel = rng.normal(0.0, amp_v, pos.shape)
    p = 1.0 + amp_p * rng.uniform(-1, 1, len(pos))
    parts = gsph.Particles(pos=pos, vel=vel, mass=1.0 / len(pos), u=p / (gamma - 1.0))
    return gsph.Scene(parts, gsph.Box([0.0] * dim, [1.0] * dim, periodic=True), gamma=gamma)


def run_checked(scene, hydro=None, t_end=None):
    """Run ``scene`` to ``t_end`` (default: its own) step by step and check what every run
    must keep: after every step u > 0 and all of x, v, u finite, and in 1D every particle
    still in its place along x (none passed another); at the end rho, p, u positive and
    finite, and total energy conserved to round-off (no source acts in these scenes;
    mirror walls do no work). Returns (sim, snapshot)."""
    sim = gsph.Simulation(scene, hydro=hydro)
    t_end = scene.t_end if t_end is None else t_end
    keep_order = sim.dim == 1

    def x_by_id():
        return sim.pos[np.argsort(sim.ids), 0]

    order = np.argsort(x_by_id(), kind="stable")
    while sim.time < t_end * (1 - 1e-14):
        sim.step(min(sim.timestep(), t_end - sim.time))
        assert np.all(np.isfinite(sim.pos)) and np.all(np.isfinite(sim.vel)), sim.step_count
        assert np.all(np.isfinite(sim.u)) and np.all(sim.u > 0), sim.step_count
        if keep_order:
            x = x_by_id()[order]
            assert np.all(np.diff(x) > 0), (
                f"particles passed each other at step {sim.step_count}, t = {sim.time:.4g}")
    ds = sim.snapshot()
    for name in ("rho", "p", "u"):
        assert np.all(np.isfinite(ds[name].values)) and np.all(ds[name].values > 0), name
    e = sim.diagnostics()["E_tot"].values
    assert np.max(np.abs(e / e[0] - 1)) < 1e-12
    return sim, ds


def assert_thread_independent(script, tmp_path, keys):
    """Run ``script`` (Python source that saves arrays with ``np.savez(sys.argv[1], ...)``)
    in subprocesses with 1 and 2 Numba threads and assert the arrays ``keys`` are bitwise
    equal (Numba's thread count is fixed when a process starts)."""
    out = []
    for threads in (1, 2):
        path = tmp_path / f"threads{threads}.npz"
        env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
        subprocess.run([sys.executable, "-c", script, str(path)], env=env, check=True)
        out.append(np.load(path))
    for key in keys:
        assert np.array_equal(out[0][key], out[1][key]), key
