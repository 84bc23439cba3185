"""Runs that lose nothing: Ctrl-C at any moment, any failure inside a step, bad run
arguments, modules of the wrong kind and runs too large for the machine (issue 17)."""
import os
import signal
import threading

import astropy.units as u
import numpy as np
import pytest

import gsph
import gsph.simulation as simmod
from gsph._interrupt import caused_by_interrupt
from conftest import periodic_box

STATE = ("pos", "vel", "u", "h", "mass", "ids")


def _same_state(a, b):
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in STATE) and \
        a.time == b.time and a.step_count == b.step_count


def _send_sigint(delay):
    """Send SIGINT to this process after ``delay`` seconds (from another thread)."""
    def fire():
        threading.Event().wait(delay)
        os.kill(os.getpid(), signal.SIGINT)
    t = threading.Thread(target=fire, daemon=True)
    t.start()
    return t


@pytest.fixture(scope="module")
def scene():
    return periodic_box(12, dim=2, seed=3)


@pytest.mark.parametrize("presses", [1, 2])
def test_ctrl_c_at_random_times_always_checkpoints_the_last_good_state(tmp_path, scene,
                                                                     presses):
    """20 interrupts at random moments (one press: the step finishes; a second press
    while the next pair forces are computed: that step is abandoned): every run returns
    interrupted, with a checkpoint that restarts into exactly the state in memory, and a
    consistent history."""
    rng = np.random.default_rng(presses)
    for trial in range(20):
        sim = gsph.Simulation(scene)
        if presses == 2:
            forces = sim.hydro.accelerations

            def press_again(*args, **kwargs):
                if sim._interrupt.requested:
                    os.kill(os.getpid(), signal.SIGINT)
                return forces(*args, **kwargs)

            sim.hydro.accelerations = press_again
        path = tmp_path / f"c{trial}.chk"
        thread = _send_sigint(rng.uniform(0.03, 0.3))
        sim.run(1e4, max_steps=10**6, progress=False, checkpoint_path=path)
        thread.join()
        assert sim.interrupted, trial
        assert len(sim._history) == sim.step_count + 1
        if presses == 2:
            sim.hydro.accelerations = forces
        rest = gsph.Simulation.restart(path)
        assert _same_state(rest, sim), trial
        sim.step()
        rest.step()
        assert _same_state(rest, sim), trial
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_interrupt_surfacing_as_system_error_still_checkpoints(tmp_path, monkeypatch):
    """An interrupt inside a Numba callback arrives as SystemError chained to the
    KeyboardInterrupt: it is an interrupt, not a failure."""
    sim = gsph.Simulation(gsph.problems.sod(n=40))
    sim.run(1.0, max_steps=2, progress=False)
    good = (sim.pos.copy(), sim.u.copy())

    def broken(*args, **kwargs):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as err:
            raise SystemError("CPUDispatcher(density_sums) returned a result with an "
                              "exception set") from err

    monkeypatch.setattr(sim.hydro, "accelerations", broken)
    sim.run(1.0, progress=False, checkpoint_path=tmp_path / "i.chk")
    assert sim.interrupted and sim.step_count == 2
    assert np.array_equal(sim.pos, good[0]) and np.array_equal(sim.u, good[1])
    assert gsph.Simulation.restart(tmp_path / "i.chk").step_count == 2
    assert caused_by_interrupt(SystemError("x")) is False


@pytest.mark.parametrize("error", [ZeroDivisionError("float division by zero"),
                                   RuntimeError("cooling rate raised"),
                                   ValueError("gravity: h must be positive")])
def test_any_failure_in_a_step_restores_and_writes_the_last_good_state(tmp_path, error):
    class Failing(gsph.thermo.ConstantCoolingTime):
        calls = 0

        def apply(self, rho, u, abundances, t, dt):
            Failing.calls += 1
            super().apply(rho, u, abundances, t, dt)
            if Failing.calls == 3:
                raise error

    sim = gsph.Simulation(gsph.problems.sod(n=40), cooling=Failing(tau=10.0))
    before = None
    with pytest.raises(gsph.SimulationError,
                       match=rf"{type(error).__name__} after step 2: .*last good state "
                             r"\(step 2, t = ") as info:
        for _ in range(5):
            if sim.step_count == 2:
                before = (sim.pos.copy(), sim.vel.copy(), sim.u.copy(), sim.h.copy())
            sim.run(1.0, max_steps=1, progress=False, checkpoint_path=tmp_path / "f.chk")
    assert info.value.__cause__ is error
    assert sim.step_count == 2
    for a, b in zip((sim.pos, sim.vel, sim.u, sim.h), before):
        assert np.array_equal(a, b)
    rest = gsph.Simulation.restart(tmp_path / "f.chk", cooling=gsph.thermo.ConstantCoolingTime(
        tau=10.0))
    assert _same_state(rest, sim)


def test_state_is_checked_after_cooling_and_the_checkpoint_restarts(tmp_path):
    """A power law with beta < 1 radiates a particle's whole energy within one step:
    u = 0 must never be stored; the step is undone, the checkpoint restarts."""
    cool = gsph.thermo.PowerLaw(A=50.0, beta=0.5)
    sim = gsph.Simulation(gsph.problems.sod(n=40), cooling=cool)
    with pytest.raises(gsph.SimulationError, match=r"cooling radiated all the energy of "
                                                   r"particle \d+.*last good state \(step \d"):
        sim.run(1.0, progress=False, checkpoint_path=tmp_path / "c.chk")
    assert sim.step_count > 0 and np.all(sim.u > 0)
    rest = gsph.Simulation.restart(tmp_path / "c.chk")
    assert np.all(rest.u > 0) and _same_state(rest, sim)


@pytest.mark.parametrize("dt", [-0.1, 0.0, np.nan, np.inf])
def test_step_refuses_a_non_positive_or_non_finite_dt(dt):
    sim = gsph.Simulation(gsph.problems.sod(n=20))
    with pytest.raises(ValueError, match="dt must be a positive finite time step"):
        sim.step(dt)
    assert sim.step_count == 0 and sim.time == 0.0


@pytest.mark.parametrize("kwargs, match", [
    (dict(max_steps=0), "max_steps must be a positive integer"),
    (dict(max_steps=-3), "max_steps must be a positive integer"),
    (dict(max_steps=2.5), "max_steps must be a positive integer"),
    (dict(max_steps=True), "max_steps must be a positive integer"),
    (dict(checkpoint_wall=0.0, checkpoint_path="x.chk"), "checkpoint_wall must be positive"),
    (dict(checkpoint_wall=np.nan, checkpoint_path="x.chk"), "checkpoint_wall must be"),
    (dict(checkpoint_wall=-5, checkpoint_path="x.chk"), "checkpoint_wall must be"),
    (dict(checkpoint_steps=True, checkpoint_path="x.chk"), "checkpoint_steps must be"),
    (dict(snapshot_steps=1, snapshot_path="s_{idx}.h5"), r"not a valid pattern.*\{index\}"),
    (dict(snapshot_steps=1, snapshot_path="s_{0}.h5"), "not a valid pattern"),
    (dict(snapshot_every=0.01, snapshot_path="s.h5"), "the same name"),
])
def test_run_refuses_bad_arguments_before_doing_anything(kwargs, match, tmp_path,
                                                         monkeypatch):
    monkeypatch.chdir(tmp_path)
    sim = gsph.Simulation(gsph.problems.sod(n=20))
    with pytest.raises(ValueError, match=match.replace("must be positive",
                                                       "must be a positive")):
        sim.run(0.1, progress=False, **kwargs)
    assert sim.step_count == 0 and not list(tmp_path.iterdir())


@pytest.mark.parametrize("name, value, example", [
    ("gravity", "tree", r"gsph\.gravity\.Tree\(\)"),
    ("cooling", "fast", r"gsph\.thermo\.ConstantCoolingTime\(tau=1\.0\)"),
    ("chemistry", "hydrogen", r"gsph\.thermo\.HydrogenIonisation\(\)"),
    ("cooling", 1.0, r"gsph\.thermo\.ConstantCoolingTime\(tau=1\.0\)"),
])
def test_modules_of_the_wrong_kind_say_what_to_give(name, value, example):
    scene = gsph.problems.evrard(n=200) if name == "gravity" else gsph.problems.sod(n=20)
    with pytest.raises(TypeError, match=rf"{name} must be a gsph module object such as "
                                        rf"{example}, got {value!r}"):
        gsph.Simulation(scene, **{name: value})


def test_gravity_softening_as_a_quantity_is_converted_to_code_units():
    us = gsph.UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(300, 3))
    parts = gsph.Particles(pos=pos * u.pc, mass=np.full(300, 1.0) * u.Msun,
                           u=np.full(300, 1.0) * u.pc**2 / u.Myr**2, units=us)
    scene = gsph.Scene(parts, gsph.Box([-10.0] * 3 * u.pc, [10.0] * 3 * u.pc), gamma=5 / 3)
    a = gsph.Simulation(scene, gravity=gsph.gravity.Direct(softening=0.1 * u.pc))
    b = gsph.Simulation(scene, gravity=gsph.gravity.Direct(softening=(0.1 * u.pc).to(u.AU)))
    assert a.gravity.softening == 0.1 and b.gravity.softening == pytest.approx(0.1, rel=1e-12)
    np.testing.assert_allclose(a._g_acc, b._g_acc, rtol=1e-12)
    with pytest.raises(ValueError, match="softening is a bare number but the particles have units"):
        gsph.Simulation(scene, gravity=gsph.gravity.Direct(softening=0.1))
    with pytest.raises(ValueError, match="softening must be a length"):
        gsph.Simulation(scene, gravity=gsph.gravity.Direct(softening=0.1 * u.Myr))
    with pytest.raises(ValueError, match="softening must be a positive length"):
        gsph.gravity.Tree(softening=-1 * u.pc)


def test_a_run_too_large_for_the_memory_is_refused_with_the_estimate(monkeypatch):
    monkeypatch.setattr(simmod, "available_memory", lambda: 2**20)
    with pytest.raises(MemoryError, match=r"1000 particles need about .* GiB per step "
                                          r"\(.* kB per particle\), but only 0\.0 GiB"):
        gsph.Simulation(periodic_box(10, dim=3))
    monkeypatch.setattr(simmod, "available_memory", lambda: None)
    sim = gsph.Simulation(periodic_box(10, dim=3))
    per_particle = sim.memory_estimate() / len(sim.pos)
    # ~320 neighbours in 3D at the default kernel: 160 pairs of 8 bytes, and the particle's
    assert 1.5e3 < per_particle < 5e3  # own arrays (benchmarks/memory.py: 1.7 kB measured)


def test_a_single_particle_in_an_open_box_says_why_it_cannot_run():
    parts = gsph.Particles(pos=[0.5], mass=1.0, u=1.0)
    with pytest.raises(ValueError, match="same coordinate 0.5 along open dimension 0"):
        gsph.Simulation(gsph.Scene(parts, gsph.Box([0.0], [1.0])))


def test_periodic_images_at_one_point_name_both_particles():
    x = np.append((np.arange(40) + 0.5) / 40, 1.0)
    x[0] = 0.0
    parts = gsph.Particles(pos=x, mass=1.0 / 41, u=1.0)
    with pytest.raises(ValueError, match="particles 0 and 40 are at one point"):
        gsph.Simulation(gsph.Scene(parts, gsph.Box([0.0], [1.0], periodic=True)))


def test_a_contact_of_unequal_masses_gets_the_self_consistent_h():
    """Equal spacing, masses 1 : 0.1: the fixed-point iteration h <- eta (m/rho*)^(1/d)
    does not settle at the contact (the "lagged" rule, one iteration a step, leaves h of
    particle 50 jumping 0.0050, 0.0061, 0.0056, 0.0074: residual 0.32 after 4 steps); the
    Newton iteration solves it to H_TOL at start-up and after every step (measured 4.6e-7)."""
    n = 100
    x = (np.arange(n) + 0.5) / n
    mass = np.where(x < 0.5, 1.0, 0.1) / n
    scene = gsph.Scene(gsph.Particles(pos=x, mass=mass, u=1.0),
                       gsph.Box([0.0], [1.0], walls=True))
    lagged = gsph.hydro.Godunov()
    lagged.smoothing = "lagged"
    for hydro, steps in ((None, 0), (None, 3), (lagged, 4)):
        sim = gsph.Simulation(scene, hydro=hydro)
        for _ in range(steps):
            sim.step()
        sim._fields = sim._next_density = None
        res = np.abs(sim.h / sim._prepare(gradients=False).h_next - 1).max()
        assert res > 0.05 if hydro is lagged else res < sim.H_TOL * (1 + 1e-9)


def test_run_refuses_a_write_protected_checkpoint_path_before_the_first_step(tmp_path):
    path = tmp_path / "keep.chk"
    path.write_bytes(b"results of last week")
    path.chmod(0o444)
    sim = gsph.Simulation(gsph.problems.sod(n=20))
    with pytest.raises(PermissionError, match=r"keep\.chk.*write-protected: give run\(\) a "
                                              r"writable path"):
        sim.run(0.1, progress=False, checkpoint_path=path)
    assert sim.step_count == 0 and path.read_bytes() == b"results of last week"
