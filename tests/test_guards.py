"""Run guards (Simulation._check_guards): the energy-drift and h-collapse guards stop a run
that goes wrong with a SimulationError naming the cause, the checkpoint keeps the last
state that passed them, and healthy runs (hydro, cooling) are not stopped."""
import numpy as np
import pytest

import gsph
from conftest import periodic_box


def _evrard(**kw):
    """Evrard, N ~ 300, direct sum, adaptive softening without the dh/dx terms: the
    energy drifts (1e-3 within a few steps) and h shrinks as the centre collapses."""
    return gsph.Simulation(gsph.problems.evrard(n=300), gravity=gsph.gravity.Direct(), **kw)


def _drift(sim):
    """Largest |E_tot + E_radiated - E_0| / (E_kin + E_th + |E_pot|)_0 of the history."""
    d = sim.diagnostics()
    e = d["E_tot"].values + (d["E_radiated"].values if "E_radiated" in d else 0.0)
    scale = float(d["E_kin"][0] + d["E_th"][0] + abs(d["E_pot"][0] if "E_pot" in d else 0))
    return np.abs(e - e[0]) / scale


def test_energy_guard_stops_at_the_first_bad_step_and_keeps_the_one_before(tmp_path):
    path = tmp_path / "run.chk"
    sim = _evrard()
    with pytest.raises(gsph.SimulationError, match=r"total energy drifted by \d\.\d+e-03 .*"
                                                    r"above energy_tol = 0\.001.*particle "
                                                    r"\d+ \(id \d+.*last good state"):
        sim.run(1.0, progress=False, energy_tol=1e-3, checkpoint_path=path)
    good = gsph.Simulation.restart(path)
    assert good.step_count == sim.step_count > 0 and np.array_equal(good.pos, sim.pos)
    assert _drift(good).max() <= 1e-3
    good.step()  # the step the guard refused, without the guard's tolerance:
    assert _drift(good)[-1] > 1e-3  # the default tolerance (0.1) lets it pass


def test_energy_guard_off_and_default():
    sim = _evrard()
    sim.run(0.3, progress=False, energy_tol=None)
    assert _drift(sim).max() > 1e-3 and sim.time == pytest.approx(0.3)


def test_h_min_guard_names_the_particle_and_keeps_the_state_before(tmp_path):
    path = tmp_path / "run.chk"
    sim = _evrard()
    h_min = 0.9 * sim.h.min()
    with pytest.raises(gsph.SimulationError, match=r"smoothing length of particle \d+ \(id "
                                                    r"\d+, at \[.*\], h = .*collapsed below "
                                                    r".*\(h_min\)"):
        sim.run(1.0, progress=False, h_min=h_min, checkpoint_path=path)
    good = gsph.Simulation.restart(path)
    assert good.step_count == sim.step_count and good.h.min() >= h_min
    good.step()
    assert good.h.min() < h_min


def test_default_collapse_floor_follows_the_median_h():
    """The default floor is median(h) / COLLAPSE_CONTRAST^(1/3): a contrast just above the
    start's stops the collapse within a few steps, from step() alone too, which restores
    the state it started from."""
    sim = _evrard()
    sim.COLLAPSE_CONTRAST = 1.02 * (np.median(sim.h) / sim.h.min()) ** 3
    with pytest.raises(gsph.SimulationError, match=r"collapsed below .*\(the median h / "):
        for _ in range(20):
            before = sim.pos.copy(), sim.h.copy()
            sim.step()
    assert np.array_equal(sim.pos, before[0]) and np.array_equal(sim.h, before[1])


def test_healthy_runs_pass_tight_guards():
    """Hydro alone conserves energy to round-off (drift measured 1e-16 - 1e-15), and with
    cooling E_tot + E_radiated does: a tolerance of 1e-10 stops neither."""
    sim = gsph.Simulation(periodic_box(8, dim=3))
    sim.run(10.0, max_steps=3, progress=False, energy_tol=1e-10)
    assert sim.step_count == 3
    cool = gsph.Simulation(periodic_box(12, dim=2),
                           cooling=gsph.thermo.ConstantCoolingTime(tau=0.05))
    cool.run(0.05, progress=False, energy_tol=1e-10)
    d = cool.diagnostics()
    assert float(d["E_radiated"][-1]) > 0.3 * float(d["E_th"][0])  # it did cool
    assert _drift(cool).max() < 1e-10


@pytest.mark.parametrize("options, match", [
    (dict(energy_tol=0.0), "energy_tol must be a positive number or None"),
    (dict(energy_tol=float("nan")), "energy_tol must be a positive number or None"),
    (dict(energy_tol="1e-3"), "energy_tol must be a positive number or None"),
    (dict(h_min=-1.0), "h_min must be a length >= 0 or None"),
])
def test_bad_guard_options(options, match):
    sim = gsph.Simulation(gsph.problems.sod(n=20))
    with pytest.raises(ValueError, match=match):
        sim.run(0.01, progress=False, **options)
