"""The default kernel by dimension (:meth:`gsph.hydro.scheme.Scheme.for_dimension`): Godunov
SPH takes Wendland C4 in 3D and the Gaussian in 1D and 2D where it is given no kernel; a
run resolves it, names it in its config and checkpoints, and runs exactly as with the
kernel given explicitly."""
import math

import numpy as np
import pytest

import gsph
from conftest import periodic_box
from gsph.hydro import Godunov, StandardSPH, from_config
from gsph.kernels import Gaussian, WendlandC4, WendlandC6


@pytest.mark.parametrize("dim, kernel, c_smooth", [(1, Gaussian, math.sqrt(2.0)),
                                                   (2, Gaussian, math.sqrt(2.0)),
                                                   (3, WendlandC4, 1.0)])
def test_a_run_takes_the_dimensions_kernel_and_leaves_the_users_scheme_alone(dim, kernel,
                                                                            c_smooth):
    scheme = Godunov(order=1)
    sim = gsph.Simulation(periodic_box(4 if dim == 3 else 8, dim=dim), hydro=scheme)
    assert type(sim.hydro.kernel) is kernel and sim.hydro.c_smooth == c_smooth
    assert sim.hydro is not scheme and not sim.hydro.default_kernel
    assert sim._reach_factor == sim.hydro.reach_factor
    # the scheme passed in still leaves the kernel to the dimension
    assert scheme.default_kernel and scheme.config()["kernel"] is None
    # the run's config names the kernel, and rebuilds the same scheme
    cfg = sim.hydro.config()
    assert cfg["kernel"] == kernel().name and from_config(cfg).config() == cfg
    assert sim.hydro.order == 1


def test_given_kernels_and_c_smooth_are_kept_and_other_schemes_keep_the_gaussian():
    box = periodic_box(4)
    given = Godunov(kernel=Gaussian())
    sim = gsph.Simulation(box, hydro=given)
    assert sim.hydro is given and type(sim.hydro.kernel) is Gaussian
    six = Godunov(kernel=WendlandC6()).for_dimension(3)
    assert type(six.kernel) is WendlandC6
    wide = Godunov(c_smooth=1.2).for_dimension(3)
    assert type(wide.kernel) is WendlandC4 and wide.c_smooth == 1.2
    assert type(StandardSPH().for_dimension(3).kernel) is Gaussian
    assert StandardSPH().for_dimension(3).c_smooth == math.sqrt(2.0)


def test_the_3d_default_runs_bitwise_as_wendland_c4_given():
    """Two steps of the default and of Godunov(kernel=WendlandC4()) agree bit for bit, and
    differ from the Gaussian's (so the resolution is really applied)."""
    out = {}
    for name, hydro in (("default", None), ("c4", Godunov(kernel=WendlandC4())),
                        ("gauss", Godunov(kernel=Gaussian()))):
        sim = gsph.Simulation(periodic_box(6), hydro=hydro)
        for _ in range(2):
            sim.step(2e-3)
        out[name] = np.concatenate([sim.pos.ravel(), sim.vel.ravel(), sim.u, sim.h])
    np.testing.assert_array_equal(out["default"], out["c4"])
    assert np.abs(out["default"] - out["gauss"]).max() > 1e-6


def test_configs_round_trip_and_checkpoints_name_the_kernel(tmp_path):
    cfg = Godunov(eta=1.1).config()
    assert (cfg["kernel"], cfg["q_max"], cfg["c_smooth"]) == (None, None, None)
    back = from_config(cfg)
    assert back.default_kernel and back.config() == cfg
    assert from_config(Godunov(c_smooth=1.2).config()).for_dimension(3).c_smooth == 1.2
    with pytest.raises(ValueError, match="kernel must be"):
        from_config(dict(cfg, q_max=3.0))
    sim = gsph.Simulation(periodic_box(4))
    sim.step(1e-3)
    path = tmp_path / "c.chk"
    sim.checkpoint(path)
    again = gsph.Simulation.restart(path)
    assert type(again.hydro.kernel) is WendlandC4 and again.hydro.config() == sim.hydro.config()


def test_gravity_alone_keeps_the_gaussian_h_rule():
    scene = gsph.problems.evrard(n=200)
    sim = gsph.Simulation(scene, hydro=False, gravity=gsph.gravity.Direct())
    assert sim.hydro is None and type(sim._h_rule.kernel) is Gaussian
