"""Self-gravity inside a Simulation: plan, kick-drift-kick, diagnostics, outputs."""
import numpy as np
import pytest

import gsph
from gsph.gravity import Direct, Tree


def _run(scene, t_end, **kw):
    sim = gsph.Simulation(scene, **kw)
    sim.run(t_end, progress=False)
    return sim


def test_sedov_with_gravity_at_G_zero_is_bitwise_the_hydro_run():
    scene = gsph.problems.sedov(n=10, dim=3, periodic=False, t_end=0.02)
    plain = _run(scene, 0.02)
    grav = _run(scene, 0.02, gravity=Tree(G=0.0))
    assert "gravity" not in plain.plan and "gravity" in grav.plan
    assert grav.step_count == plain.step_count > 3
    for name in ("pos", "vel", "u", "h"):
        assert np.array_equal(getattr(plain, name), getattr(grav, name)), name
    assert "phi" not in plain.snapshot() and "E_pot" not in plain.diagnostics()


def test_evrard_collapse_energy_and_momentum():
    """Evrard (1988) collapse, N ~ 1000 to t = 0.6 (before the core bounce), direct sum.

    With a fixed softening the total energy is kept to 2e-3 (measured 3.5e-4: the
    kick-drift-kick error) while 20% of |E_pot| turns into kinetic energy. With the
    softening following h (the default, formulation §6) the energy also changes as h
    shrinks: measured 2.0%, bounded here by 4%. The dh/dx terms of gsph.gravity.softening
    (``dh_terms=True``) keep it to 2.5e-3 (measured 1.9e-3 at most, -8e-5 at the end, in
    20 steps). Momentum is conserved to round-off by the pairwise forces."""
    scene = gsph.problems.evrard(n=1000)
    fixed = _run(scene, 0.6, gravity=Direct(softening=0.05))
    adaptive = _run(scene, 0.6, gravity=Direct())
    conserving = _run(scene, 0.6, gravity=Direct(dh_terms=True))
    for sim, tol in ((fixed, 2e-3), (adaptive, 0.04), (conserving, 2.5e-3)):
        d = sim.diagnostics()
        e = d["E_tot"].values
        assert -0.67 < float(d["E_pot"][0]) < -0.6
        assert np.max(np.abs(e / e[0] - 1)) < tol
        assert float(d["E_kin"][-1]) > 0.15 * abs(float(d["E_pot"][0]))
        p = d["momentum"].values
        assert np.max(np.abs(p - p[0])) < 1e-12
    ds = adaptive.snapshot()
    assert ds["phi"].attrs["long_name"] == "gravitational potential"
    assert np.all(ds["phi"].values < 0)
    assert set(adaptive.timestep_constraints()) == {"hydro", "gravity"}


def test_evrard_at_ten_thousand_particles_second_order():
    """Evrard collapse at N ~ 1e4 (9952) with second-order Godunov SPH and the tree (fixed
    softening 0.05) through the infall, t = 0 ... 0.6 (41 steps, ~30 s on two threads):
    every u stays positive, energy is kept to the kick-drift-kick error (measured 4.0e-5)
    and a quarter of |E_pot| has turned into kinetic energy (measured 0.26). The whole
    collapse to t = 3 is benchmarks/evrard.py (the figure on the gravity page)."""
    scene = gsph.problems.evrard(n=10000)
    sim = _run(scene, 0.6, hydro=gsph.hydro.Godunov(order=2), gravity=Tree(softening=0.05))
    d = sim.diagnostics()
    e = d["E_tot"].values
    assert np.all(sim.u > 0) and np.all(np.isfinite(sim.pos))
    assert np.max(np.abs(e / e[0] - 1)) < 4e-4
    assert float(d["E_kin"][-1]) > 0.2 * abs(float(d["E_pot"][0]))


def test_collisionless_plummer_sphere_stays_in_equilibrium(tmp_path):
    """Gravity alone (hydro=False) on a Plummer sphere in virial equilibrium: the plan
    holds no hydro step, and after one crossing time the virial ratio and the energy are
    kept (leapfrog)."""
    scene = gsph.problems.plummer(n=2000, seed=3)
    sim = gsph.Simulation(scene, hydro=False, gravity=Tree())
    assert sim.plan == ["gravity", "update"]
    sim.run(1.0, progress=False)
    d = sim.diagnostics()
    e = d["E_kin"].values + d["E_pot"].values
    assert np.max(np.abs(e / e[0] - 1)) < 5e-3
    virial = 2 * d["E_kin"].values[-1] / abs(d["E_pot"].values[-1])
    assert 0.85 < virial < 1.15
    path = tmp_path / "plummer.h5"
    sim.write(path)
    assert "phi" in gsph.io.read(path)
    chk = tmp_path / "plummer.chk"
    sim.checkpoint(chk)
    again = gsph.Simulation.restart(chk)
    assert again.plan == sim.plan and repr(again.gravity) == repr(sim.gravity)
    sim.run(1.2, progress=False)
    again.run(1.2, progress=False)
    assert np.array_equal(sim.pos, again.pos) and np.array_equal(sim.vel, again.vel)


def test_gravity_needs_3d_and_open_boundaries():
    with pytest.raises(ValueError, match="3D"):
        gsph.Simulation(gsph.problems.sedov(n=8, dim=2, periodic=False), gravity=Tree())
    with pytest.raises(ValueError, match="open boundaries"):
        gsph.Simulation(gsph.problems.sedov(n=8, dim=3), gravity=Tree())
    with pytest.raises(ValueError, match="needs gravity"):
        gsph.Simulation(gsph.problems.sod(n=20), hydro=False)
