"""Bad input fails early with a message that says what is wrong."""
import numpy as np
import pytest

import gsph


def test_non_positive_state_values():
    with pytest.raises(ValueError, match="left state: rho"):
        gsph.problems.shock_tube(dict(rho=0.0, p=1.0), dict(rho=1.0, p=1.0))
    with pytest.raises(ValueError, match="right state: p"):
        gsph.problems.shock_tube(dict(rho=1.0, p=1.0), dict(rho=1.0, p=-0.1))
    with pytest.raises(ValueError, match="unknown keys"):
        gsph.problems.shock_tube(dict(rho=1.0, p=1.0, P=2.0), dict(rho=1.0, p=1.0))


def test_nan_positions_and_zero_particles():
    with pytest.raises(ValueError, match=r"pos contains NaN or inf \(first bad index 1\)"):
        gsph.Particles(pos=[0.1, np.nan, 0.3], mass=1.0, u=1.0)
    with pytest.raises(ValueError, match="at least one particle"):
        gsph.Particles(pos=np.empty((0, 3)), mass=1.0, u=1.0)


def test_non_positive_mass_and_energy_name_the_index():
    with pytest.raises(ValueError, match=r"mass\[2\]"):
        gsph.Particles(pos=[0.1, 0.2, 0.3], mass=[1.0, 1.0, 0.0], u=1.0)
    with pytest.raises(ValueError, match=r"u\[0\]"):
        gsph.Particles(pos=[0.1, 0.2, 0.3], mass=1.0, u=[-1.0, 1.0, 1.0])


def test_particles_outside_the_box():
    parts = gsph.Particles(pos=[0.1, 0.2, 1.3], mass=1.0, u=1.0)
    with pytest.raises(ValueError, match="particle 2"):
        gsph.Scene(parts, gsph.Box([0.0], [1.0], periodic=True))


def test_unknown_scheme_names():
    with pytest.raises(ValueError, match="unknown Riemann solver 'roe'"):
        gsph.hydro.Godunov(riemann="roe")
    with pytest.raises(ValueError, match="unknown interpolation 'quadratic'"):
        gsph.hydro.Godunov(interpolation="quadratic")
    with pytest.raises(ValueError, match="order must be 1 or 2"):
        gsph.hydro.Godunov(order=3)
    with pytest.raises(ValueError, match="unknown limiter"):
        gsph.hydro.Godunov(limiter="superbee")
    from gsph.cli import make_scheme
    with pytest.raises(ValueError, match="unknown scheme 'gsph3'"):
        make_scheme("gsph3")


def test_box_smaller_than_the_kernel_uses_periodic_images():
    """Six particles in a periodic box (reach 3 sqrt2 h = 0.71 box lengths): the density
    sums over the images (a Gaussian of width h = spacing sums to 1 on the lattice, to
    2 exp(-pi^2) = 1e-4) and the uniform state stays at rest."""
    x = (np.arange(6) + 0.5) / 6
    parts = gsph.Particles(pos=x, mass=1 / 6, u=1.0)
    sim = gsph.Simulation(gsph.Scene(parts, gsph.Box([0.0], [1.0], periodic=True)))
    np.testing.assert_allclose(sim.snapshot()["rho"].values, 1.0, rtol=2e-4)
    sim.run(t_end=0.1, progress=False)
    assert np.max(np.abs(sim.vel)) < 1e-12


def test_bad_run_time():
    sim = gsph.Simulation(gsph.problems.sod(n=20))
    with pytest.raises(ValueError, match="t_end"):
        sim.run(float("nan"))
