"""Individual time steps (gsph.timeline): conservation, accuracy against the exact solution
and the global steps, thread independence, restarts, and the errors they raise."""
import os
import subprocess
import sys

import numba
import numpy as np
import pytest

import gsph
from gsph.compare import front_radius, l1_errors, radial_profile


def hot_spot(n=32):
    """A blast in a periodic box whose step limits span a factor 86."""
    return gsph.problems.sedov(n=n, dim=2, p0=0.01)


def energy_momentum(sim):
    d = sim.diagnostics()
    return d["E_tot"].values, d["momentum"].values


def test_hot_spot_conserves_energy_and_momentum_to_round_off():
    sim = gsph.Simulation(hot_spot(24), timesteps="individual")
    sim.step()
    tl = sim._timeline
    assert tl.finest_level >= 6  # the steps span a factor 64 at least
    sim.step()
    sim.step()
    e, p = energy_momentum(sim)
    assert abs(e[-1] / e[0] - 1.0) < 1e-12
    assert np.abs(p).max() < 1e-14
    # fewer updates than all particles at every sync point (the finest step)
    assert sim.particle_updates < 0.7 * tl.sync_points * len(sim.pos)


def test_small_periodic_box_with_images_conserves_energy():
    """A hot particle in a periodic 6^2 box, narrower than twice the reach (the pairs need
    periodic images): the sync points take every pair there (the searches of woken
    particles would number their images differently), and energy and momentum stay
    conserved to round-off (measured 5.6e-16)."""
    g = (np.arange(6) + 0.5) / 6
    pos = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    u = np.full(len(pos), 1e-3)
    u[0] = 10.0
    parts = gsph.Particles(pos=pos, vel=np.zeros_like(pos), mass=1.0 / len(pos), u=u)
    sim = gsph.Simulation(gsph.Scene(parts, gsph.Box([0, 0], [1, 1], periodic=True),
                                     gamma=5 / 3), timesteps="individual")
    assert len(sim._prepare().pairs.image_of) > 0
    for _ in range(3):
        sim.step()
    e, p = energy_momentum(sim)
    assert abs(e[-1] / e[0] - 1.0) < 1e-12
    assert np.abs(p).max() < 1e-14


def test_sync_points_work_on_the_pairs_of_the_free_particles(monkeypatch):
    """The pairs of a sync point (restricted searches, the limiter's wake-up rounds) are
    exactly the full search's pairs with a free member, the limiter leaves none of them
    more than LEVEL_GAP levels apart, and they are a fraction of all pairs."""
    sim = gsph.Simulation(hot_spot(24), timesteps="individual")
    tl = sim._timeline
    seen = {"own": 0, "all": 0, "woken": 0}
    limit = type(tl)._limit

    def checked(self, f, pairs, queried, real_of, level, free, floor):
        before = free.copy()
        out = limit(self, f, pairs, queried, real_of, level, free, floor)
        n = f.n_real
        m = len(f.pos) - len(f.pairs.image_of)
        full = sim._find_pairs(f.pos[:m], sim._reach_factor * f.h[:m], n)
        want = full.touching(free, real_of)
        got = out.touching(free, real_of)
        assert got.n_pairs == out.n_pairs == want.n_pairs
        key = lambda pl: np.sort(pl.i.astype(np.int64) * len(f.pos) + pl.j)
        assert np.array_equal(key(got), key(want))
        a, b = real_of[out.i], real_of[out.j]
        assert np.all(np.abs(level[a] - level[b])[a != b] <= gsph.timeline.LEVEL_GAP)
        seen["own"] += out.n_pairs
        seen["all"] += full.n_pairs
        seen["woken"] += int((free & ~before).sum())
        return out

    monkeypatch.setattr(type(tl), "_limit", checked)
    sim.step()
    assert seen["woken"] > 0  # wake-ups took the limiter's search rounds
    assert seen["own"] < 0.8 * seen["all"]  # measured: 0.66 (the full search: 1)


def test_single_level_is_the_global_step():
    """Where all limits agree within a factor 2, a block is one global step."""
    scene = gsph.problems.simple_wave(n=64, amplitude=1e-3)
    runs = {}
    for ts in ("global", "individual"):
        sim = gsph.Simulation(scene, timesteps=ts)
        sim.run(0.2, progress=False)
        runs[ts] = sim
    g, i = runs["global"], runs["individual"]
    assert i.step_count == g.step_count and i._timeline.finest_level == 0
    np.testing.assert_allclose(i.pos, g.pos, rtol=0, atol=1e-13)
    np.testing.assert_allclose(i.vel, g.vel, rtol=0, atol=1e-13)
    np.testing.assert_allclose(i.u, g.u, rtol=1e-13)


def test_sod_matches_the_exact_solution():
    scene = gsph.problems.sod(n=400)
    errs, updates = {}, {}
    for ts in ("global", "individual"):
        sim = gsph.Simulation(scene, timesteps=ts)
        sim.run(0.2, progress=False)
        errs[ts] = l1_errors(sim.snapshot(), scene, x_range=(-0.4, 0.4))
        e, _ = energy_momentum(sim)
        assert abs(e[-1] / e[0] - 1.0) < 1e-13
        updates[ts] = sim.particle_updates
    assert updates["individual"] < 0.95 * updates["global"]
    # global: L1(rho) 2.9e-3; individual steps take each particle's own (longer) step
    assert errs["individual"]["rho"] < 4.5e-3
    assert errs["individual"]["rho"] < 1.4 * errs["global"]["rho"]
    assert errs["individual"]["v"] < 1.4 * errs["global"]["v"]


def test_sedov_shock_radius_matches_global_steps():
    scene = gsph.problems.sedov(n=32, dim=2)
    fronts, updates = {}, {}
    for ts in ("global", "individual"):
        sim = gsph.Simulation(scene, timesteps=ts)
        sim.run(scene.t_end, progress=False)
        c, prof = radial_profile(sim.snapshot(), 2, np.linspace(0.0, 0.5, 101))
        fronts[ts] = front_radius(c, prof["v_r"], 0.5 * np.nanmax(prof["v_r"]))
        updates[ts] = sim.particle_updates
    assert sim._timeline.wakeups > 0  # the shock wakes the cold gas ahead of it
    assert updates["individual"] < 0.7 * updates["global"]
    assert abs(fronts["individual"] / fronts["global"] - 1.0) < 5e-3


_THREADS = """
import sys, numpy as np, gsph
sim = gsph.Simulation(gsph.problems.sedov(n=32, dim=2, p0=0.01), timesteps="individual")
sim.step(); sim.step()
np.save(sys.argv[1], np.concatenate([sim.pos.ravel(), sim.vel.ravel(), sim.u, sim.h]))
"""


def test_thread_count_independent(tmp_path):
    out = []
    for threads in ("1", "2"):
        path = tmp_path / f"state{threads}.npy"
        env = dict(os.environ, NUMBA_NUM_THREADS=threads)
        subprocess.run([sys.executable, "-c", _THREADS, str(path)], env=env, check=True)
        out.append(np.load(path))
    assert np.array_equal(out[0], out[1])


def test_restart_is_bit_exact(tmp_path):
    scene = hot_spot(16)
    straight = gsph.Simulation(scene, timesteps="individual")
    for _ in range(4):
        straight.step()
    first = gsph.Simulation(scene, timesteps="individual")
    first.step()
    first.step()
    first.checkpoint(tmp_path / "run.chk")
    again = gsph.Simulation.restart(tmp_path / "run.chk")
    assert again.timesteps == "individual"
    assert again.particle_updates == first.particle_updates
    again.step()
    again.step()
    for name in ("pos", "vel", "u", "h"):
        assert np.array_equal(getattr(again, name), getattr(straight, name)), name
    assert again.particle_updates == straight.particle_updates


def test_gravity_collapse_with_individual_steps():
    """Evrard's collapse into the bounce: energy kept as well as with global steps, and
    the same thermal energy, in fewer particle updates."""
    scene = gsph.problems.evrard(n=200)
    res = {}
    for ts in ("global", "individual"):
        sim = gsph.Simulation(scene, gravity=gsph.gravity.Tree(softening=0.05),
                              timesteps=ts)
        sim.run(0.9, progress=False)
        d = sim.diagnostics()
        e = d["E_tot"].values
        res[ts] = (np.abs(e / e[0] - 1.0).max(), sim.particle_updates,
                   float(d["E_th"].values[-1]))
    # measured (individual, global), Wendland C4 (the 3D default): 1.16e-3 and 1.31e-3;
    # 5316 and 6240 updates (0.85); E_th 0.5249 and 0.5245 (the Gaussian: 8.4e-4 and
    # 9.5e-4; 7040 and 9568 (0.74); E_th 0.5733 and 0.5699)
    assert res["individual"][0] < max(1.5 * res["global"][0], 1e-3)
    assert res["individual"][1] < 0.9 * res["global"][1]
    assert abs(res["individual"][2] / res["global"][2] - 1.0) < 0.02


def test_refuses_what_it_cannot_do():
    scene = gsph.problems.sod(n=40)
    with pytest.raises(ValueError, match="timesteps must be"):
        gsph.Simulation(scene, timesteps="adaptive")
    with pytest.raises(ValueError, match="Godunov"):
        gsph.Simulation(scene, hydro=gsph.hydro.StandardSPH(), timesteps="individual")


@numba.njit
def relax_to(rho, u, abundances, t, params):
    """du/dt = -(u - u_eq) / tau: Newton cooling towards u_eq."""
    return -(u - params[1]) / params[0]


def test_cooling_energy_is_accounted_for():
    """A cooling blast: E_tot + E_radiated is kept to round-off, and the energy radiated
    agrees with the global steps'."""
    scene = hot_spot(20)
    res = {}
    for ts in ("global", "individual"):
        sim = gsph.Simulation(scene, cooling=gsph.thermo.Cooling(relax_to, params=(0.05, 0.01)),
                              timesteps=ts)
        sim.run(0.03, progress=False)
        d = sim.diagnostics()
        total = d["E_tot"].values + d["E_radiated"].values
        assert abs(total[-1] / total[0] - 1.0) < 1e-12
        res[ts] = float(d["E_radiated"].values[-1])
    assert res["global"] > 0.1 * float(d["E_tot"].values[0])  # the cooling matters
    assert abs(res["individual"] / res["global"] - 1.0) < 0.02
