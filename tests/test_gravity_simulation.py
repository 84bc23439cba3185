"""Self-gravity inside a Simulation: plan, kick-drift-kick, diagnostics, outputs."""
import json
from pathlib import Path

import numpy as np
import pytest

import gsph
from gsph.gravity import Direct, Tree
from gsph.kernels import Gaussian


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


# The recorded Evrard benchmark (docs/gravity/evrard_n10000.json: benchmarks/evrard.py
# 10000 2 0.05, N = 9952, second order, tree, fixed softening 0.05) at t = 0.6, linearly
# interpolated between its samples at t = 0.5945 and 0.6045; the N = 19952 run
# (docs/gravity/evrard.json) has E_kin 0.18014, E_th 0.10630, E_pot -0.90029 there.
EVRARD_N10000 = json.loads((Path(__file__).resolve().parents[1] / "docs" / "gravity"
                            / "evrard_n10000.json").read_text())


# The same run at t = 0.6 with the self-consistent h (measured; 41 steps, drift 4.0e-5).
EVRARD_N10000_T06 = {"E_kin": 0.173097, "E_th": 0.109430, "E_pot": -0.895963}


def _evrard_benchmark(key, t):
    return float(np.interp(t, EVRARD_N10000["time"], EVRARD_N10000[key]))


# N ~ 1000 (968 particles), direct sum, default hydro (Godunov, order 2, self-consistent
# h, Wendland C4), t = 0.6: (max |E_tot/E_tot(0) - 1|, E_pot(0), E_kin(0.6)). E_pot(0) of
# the unsoftened sphere is -2/3; the softening takes 1.4% (fixed 0.05) and 3.4% (h) of it.
# E_kin(0.6) of the N = 9952 benchmark is 0.1726: N = 1000 lags by 10-22%. (With the
# Gaussian: drifts 3.46e-4, 2.00e-2, 5.12e-4; E_pot(0) -0.65715, -0.64314; E_kin 0.13834,
# 0.12167, 0.13510; with the lagged h of 27434b1: drifts 3.53e-4, 2.14e-2, 1.85e-3.)
EVRARD_N1000 = {"fixed": (4.50e-4, -0.65715, 0.15518),
                "adaptive": (1.90e-2, -0.64374, 0.13416),
                "conserving": (5.52e-4, -0.64374, 0.15031)}


def test_evrard_collapse_energy_and_momentum():
    """Evrard (1988) collapse, N ~ 1000 to t = 0.6 (before the core bounce), direct sum.

    With a fixed softening the total energy is kept to the kick-drift-kick error (measured
    4.5e-4, asserted < 6e-4) while 20% of |E_pot| turns into kinetic energy. With the
    softening following h (the default, formulation §6) the energy also changes as h
    shrinks: measured 1.90% (asserted 1.6-2.7%: the drift is the missing dh/dx terms, not
    round-off). The dh/dx terms of gsph.gravity.softening (``dh_terms=True``), with the
    self-consistent h they assume, keep it to 1e-3 (measured 5.5e-4, in 19 steps; 1.85e-3
    with the lagged h). E_pot(0) within
    0.1% and E_kin(0.6) within 1% of their measured values (EVRARD_N1000; the three
    softenings differ by 3-16% in E_kin). Momentum is conserved to round-off by the pairwise
    forces (measured 5e-17)."""
    scene = gsph.problems.evrard(n=1000)
    fixed = _run(scene, 0.6, gravity=Direct(softening=0.05))
    adaptive = _run(scene, 0.6, gravity=Direct())
    conserving = _run(scene, 0.6, gravity=Direct(dh_terms=True))
    for name, sim, (lo, hi) in (("fixed", fixed, (0.0, 6e-4)),
                                ("adaptive", adaptive, (1.6e-2, 2.7e-2)),
                                ("conserving", conserving, (0.0, 1e-3))):
        d = sim.diagnostics()
        e = d["E_tot"].values
        _, e_pot0, e_kin = EVRARD_N1000[name]
        assert float(d["E_pot"][0]) == pytest.approx(e_pot0, rel=1e-3), name
        assert lo <= np.max(np.abs(e / e[0] - 1)) < hi, name
        assert float(d["time"][-1]) == pytest.approx(0.6, rel=1e-12)
        assert float(d["E_kin"][-1]) == pytest.approx(e_kin, rel=0.01), name
        p = d["momentum"].values
        assert np.max(np.abs(p - p[0])) < 1e-12
    ds = adaptive.snapshot()
    assert ds["phi"].attrs["long_name"] == "gravitational potential"
    assert np.all(ds["phi"].values < 0)
    assert set(adaptive.timestep_constraints()) == {"hydro", "gravity"}


def test_evrard_at_ten_thousand_particles_second_order():
    """Evrard collapse at N ~ 1e4 (9952) with second-order Godunov SPH and the tree (fixed
    softening 0.05) through the infall, t = 0 ... 0.6 (41 steps, ~30 s on two threads):
    every u stays positive, energy is kept to the kick-drift-kick error (measured 4.0e-5,
    asserted < 8e-5), and the energies at t = 0.6 are those measured with the
    self-consistent h (EVRARD_N10000_T06, asserted within 3e-4) and within 4e-3 of the
    recorded benchmark of the same run with the lagged h (docs/gravity/evrard_n10000.json,
    made before the scheme changes of a81b594 and 27434b1, which the lagged h reproduced to
    1.2e-4): E_kin +2.8e-3 relative, E_th -1.2e-3, E_pot +4.1e-4, against a resolution
    effect of 4% (E_kin of N = 19952: 0.18014). The whole collapse to t = 3 is
    benchmarks/evrard.py (the figure on the gravity page). The kernel is the benchmark's,
    the Gaussian (the 3D default, Wendland C4, drifts by 9.8e-5 here)."""
    scene = gsph.problems.evrard(n=10000)
    sim = _run(scene, 0.6, hydro=gsph.hydro.Godunov(order=2, kernel=Gaussian()),
               gravity=Tree(softening=0.05))
    d = sim.diagnostics()
    e = d["E_tot"].values
    assert np.all(sim.u > 0) and np.all(np.isfinite(sim.pos))
    assert np.max(np.abs(e / e[0] - 1)) < 8e-5
    t = float(d["time"][-1])
    assert t == pytest.approx(0.6, rel=1e-12)
    for key in ("E_kin", "E_th", "E_pot"):
        assert float(d[key][-1]) == pytest.approx(EVRARD_N10000_T06[key], rel=3e-4), key
        assert float(d[key][-1]) == pytest.approx(_evrard_benchmark(key, t), rel=4e-3), key


def test_collisionless_plummer_sphere_stays_in_equilibrium(tmp_path):
    """Gravity alone (hydro=False) on a Plummer sphere in virial equilibrium: the plan
    holds no hydro step, and after one crossing time (7 steps) the energy is kept to the
    leapfrog error (measured 1.4e-5, asserted < 3e-5) and the virial ratio 2 E_kin/|E_pot|
    stays at 1 (measured 1.0072 at t = 0, 1.0025 at t = 1; seed 4: 1.0134, 1.0056 and
    6.8e-5; asserted within 1% of 1)."""
    scene = gsph.problems.plummer(n=2000, seed=3)
    sim = gsph.Simulation(scene, hydro=False, gravity=Tree())
    assert sim.plan == ["gravity", "update"]
    sim.run(1.0, progress=False)
    d = sim.diagnostics()
    e = d["E_kin"].values + d["E_pot"].values
    assert np.max(np.abs(e / e[0] - 1)) < 3e-5
    virial = 2 * d["E_kin"].values[-1] / abs(d["E_pot"].values[-1])
    assert abs(virial - 1) < 0.01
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
