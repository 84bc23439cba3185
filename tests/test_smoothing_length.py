"""Self-consistent smoothing lengths (Simulation._consistent_h): every h_i solves
h_i rho*_i(h_i)^(1/d) = eta m_i^(1/d) after each step, for all particles or a subset of
rows, also where h must grow far; the "lagged" rule of old configs; energy with the
adaptive softening; thread independence."""
import numpy as np
import pytest

import gsph
import gsph.simulation as simmod
import gsph.smoothing as smoothing
from conftest import assert_thread_independent, periodic_box

TOL = gsph.Simulation.H_TOL


def _residual(sim):
    """|h rho*(h)^(1/d) / (eta m^(1/d)) - 1| of every particle, from a fresh neighbour
    search and density pass (the next step finds the same ones: the run is unchanged)."""
    sim._fields = sim._next_density = None
    f = sim._prepare(gradients=False)
    return np.abs(sim.h / f.h_next - 1.0)


def _lagged(**options):
    scheme = gsph.hydro.Godunov(**options)
    scheme.smoothing = "lagged"
    return scheme


SCENES = {1: lambda: gsph.problems.sod(n=200),
          2: lambda: periodic_box(16, dim=2),
          3: lambda: periodic_box(8, dim=3)}


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_every_step_ends_on_the_self_consistent_h(dim):
    """After each step every h solves the rule to H_TOL (measured residuals 1e-7 - 9e-7);
    the lagged rule of the same run leaves 1e-4 - 1e-2 (one iteration per step)."""
    sim = gsph.Simulation(SCENES[dim]())
    lagged = gsph.Simulation(SCENES[dim](), hydro=_lagged())
    assert sim.hydro.smoothing == "consistent" and lagged.hydro.smoothing == "lagged"
    for _ in range(3):
        sim.step()
        assert _residual(sim).max() < TOL * (1 + 1e-9)
        lagged.step()
    assert _residual(lagged).max() > 100 * TOL


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_rows_iterate_only_their_particles(dim, monkeypatch):
    """_consistent_h(rows) solves for the rows alone: the other particles keep their h
    bitwise, and the Newton passes sum only over the rows' pairs (a twentieth of the
    particles: measured 9-11% of the pair terms of all rows, asserted < 20%)."""
    sim = gsph.Simulation(SCENES[dim]())
    sim.step()
    sim.pos[:, :dim] += 0.2 * sim.h[:, None] * np.random.default_rng(2).uniform(
        -1, 1, (len(sim.pos), dim))  # every h is off now
    if "boundaries" in sim.plan:
        sim.box.wrap(sim.pos, sim.vel)
    sim._fields = sim._next_density = None
    work = []
    kernel = smoothing.smoothed_density_rows
    monkeypatch.setattr(smoothing, "smoothed_density_rows",
                        lambda w, *a: work.append(w) or kernel(w, *a))
    rows = np.arange(0, len(sim.pos), 20)
    before = sim.h.copy()
    sim.h = sim._consistent_h(rows)
    others = np.setdiff1d(np.arange(len(sim.pos)), rows)
    assert np.array_equal(sim.h[others], before[others])
    res = _residual(sim)
    assert res[rows].max() < TOL * (1 + 1e-9) and res[others].max() > 100 * TOL
    sub = sum(work)
    work.clear()
    sim._consistent_h()
    assert sub < 0.2 * sum(work)


def test_h_grows_into_a_void_and_the_search_follows(monkeypatch):
    """A particle moved into the middle of a hole (radius 0.35, spacing 1/24) grows its h
    nearly threefold (measured 0.051 -> 0.149), past the reach of the first search (5% beyond h):
    it is searched again, and converges."""
    g = (np.arange(24) + 0.5) / 24
    pos = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    pos = pos[np.linalg.norm(pos - 0.5, axis=1) > 0.35]
    scene = gsph.Scene(gsph.Particles(pos=pos, mass=1.0 / 576, u=1.0),
                       gsph.Box([0, 0], [1, 1], periodic=True))
    sim = gsph.Simulation(scene)
    k = int(np.argmin(np.linalg.norm(sim.pos[:, :2] - 0.5, axis=1)))
    h_edge = sim.h[k]
    sim.pos[k, :2] = 0.5
    sim._fields = sim._next_density = None
    searches = []
    find = simmod.Simulation._find_pairs
    monkeypatch.setattr(simmod.Simulation, "_find_pairs",
                        lambda self, *a: searches.append(1) or find(self, *a))
    sim.h = sim._consistent_h()
    assert sim.h[k] > 2.5 * h_edge and len(searches) > 2  # the first, again, the final pass
    assert _residual(sim).max() < TOL * (1 + 1e-9)


def test_no_solution_is_a_clear_error():
    """Four particles in open space: even with all in reach, rho* is too small."""
    pos = np.array([[0.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    scene = gsph.Scene(gsph.Particles(pos=pos, mass=1.0, u=1.0),
                       gsph.Box([-5.0] * 3, [5.0] * 3))
    with pytest.raises(gsph.SimulationError, match=r"particle \d \(id \d, at .*has no "
                                                    r"solution.*residual"):
        gsph.Simulation(scene)


def test_scheme_option_and_old_configs():
    scheme = gsph.hydro.Godunov()
    assert scheme.config()["smoothing"] == "consistent"
    assert gsph.hydro.from_config(scheme.config()).smoothing == "consistent"
    old = {k: v for k, v in _lagged().config().items() if k != "smoothing"}
    assert gsph.hydro.from_config(old).smoothing == "lagged"  # checkpoints before the rule
    assert gsph.hydro.from_config(gsph.hydro.StandardSPH().config()).smoothing == \
        "consistent"
    with pytest.raises(ValueError, match="unknown smoothing 'iterated'"):
        scheme.smoothing = "iterated"


def test_lagged_rule_is_one_iteration_per_step():
    """"lagged": h of step n + 1 = eta (m / rho*_n)^(1/d), rho* at step n's positions."""
    sim = gsph.Simulation(SCENES[2](), hydro=_lagged())
    h_next = sim._prepare().h_next.copy()
    sim.step()
    assert np.array_equal(sim.h, h_next)


def test_adaptive_softening_conserves_energy_better_with_consistent_h():
    """Evrard, N ~ 300, direct sum with the dh/dx terms, t = 0 ... 0.5 (before the centre
    clumps), 6 steps: the terms assume the self-consistent h. The largest energy error is
    measured 7.8e-3 with the lagged h and 1.2e-3 with the consistent one (asserted < 2e-3
    and 4x better; what is left is the kick-drift-kick error of steps this long)."""
    def drift(hydro):
        sim = gsph.Simulation(gsph.problems.evrard(n=300), hydro=hydro,
                              gravity=gsph.gravity.Direct(dh_terms=True))
        sim.run(0.5, progress=False, energy_tol=None)
        e = sim.diagnostics()["E_tot"].values
        return np.max(np.abs(e / e[0] - 1))

    consistent, lagged = drift(gsph.hydro.Godunov()), drift(_lagged())
    assert consistent < 2e-3 and consistent < lagged / 4


THREAD_SCRIPT = r"""
import sys, numpy as np, gsph
sys.path.insert(0, sys.argv[2])
from conftest import periodic_box
sim = gsph.Simulation(periodic_box(10, dim=3))
sim.step()
rows = np.arange(0, len(sim.pos), 3)
sim.pos[:, :3] = (sim.pos[:, :3] + 0.1 * sim.h[:, None]) % 1.0
sim._fields = sim._next_density = None
h_rows = sim._consistent_h(rows)
np.savez(sys.argv[1], h=sim.h, pos=sim.pos, h_rows=h_rows)
"""


def test_bitwise_identical_for_1_and_2_threads(tmp_path):
    """A step and a rows subset, 1000 particles (1.6e5 pairs: the parallel loops run)."""
    import pathlib
    script = THREAD_SCRIPT.replace("sys.argv[2]", repr(str(pathlib.Path(__file__).parent)))
    assert_thread_independent(script, tmp_path, ["h", "pos", "h_rows"])
