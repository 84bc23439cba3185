"""Compact kernels (Wendland C4 and C6, Dehnen & Aly 2012) in both hydro schemes: the
kernels themselves, the pair-weight moments of Godunov SPH's V2_ij, conservation,
symmetry, accuracy against exact solutions, the h iteration, threads and configs."""
import math

import numpy as np
import pytest

import gsph
from conftest import assert_thread_independent, periodic_box
from gsph.compare import l1_errors
from gsph.hydro import Godunov, StandardSPH
from gsph.hydro.godunov import _table_moments
from gsph.kernels import Gaussian, WendlandC4, WendlandC6, wendland_gf, wendland_wd

KERNELS = [WendlandC4(), WendlandC6()]
IDS = ["C4", "C6"]
SHELL = {1: lambda r: 2.0 + 0.0 * r, 2: lambda r: 2.0 * np.pi * r, 3: lambda r: 4.0 * np.pi * r**2}


@pytest.mark.parametrize("kernel", KERNELS, ids=IDS)
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_normalised_and_numba_forms_agree(kernel, dim):
    """int W d^dr = 1 to 1e-10 (Gauss-Legendre on [0, H], exact for the polynomial), and
    the Numba scalar forms equal the numpy ones."""
    h = 0.7
    x, w = np.polynomial.legendre.leggauss(30)
    r = 0.5 * kernel.support(h) * (x + 1.0)
    total = 0.5 * kernel.support(h) * np.sum(w * kernel.w(r, h, dim) * SHELL[dim](r))
    assert abs(total - 1.0) < 1e-10
    hh = float(kernel.support(h))
    for rr in (0.0, 0.3 * hh, 0.8 * hh):
        args = (rr * rr, hh, hh ** -dim, kernel.norm(dim), kernel.code, dim)
        assert wendland_wd(*args) == pytest.approx(float(kernel.w(rr, h, dim)), rel=1e-14)
        if rr > 0:
            assert wendland_gf(*args) == pytest.approx(-float(kernel.dw_dr(rr, h, dim)) / rr,
                                                       rel=1e-13)


@pytest.mark.parametrize("kernel", KERNELS, ids=IDS)
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_gradient_is_the_derivative_and_both_vanish_at_the_support(kernel, dim):
    hh = float(kernel.support(1.0))
    r = np.linspace(0.02, 0.98, 17) * hh
    eps = 1e-6
    fd = (kernel.w(r + eps, 1.0, dim) - kernel.w(r - eps, 1.0, dim)) / (2 * eps)
    np.testing.assert_allclose(kernel.dw_dr(r, 1.0, dim), fd, rtol=1e-7, atol=1e-10)
    assert float(kernel.w(hh, 1.0, dim)) == 0.0 and float(kernel.dw_dr(hh, 1.0, dim)) == 0.0
    assert float(kernel.w(1.5 * hh, 1.0, dim)) == 0.0
    # W ~ (1 - q)^k at the support, k = 5 / 6 (C4, 1D / 2D-3D) and 7 / 8 (C6)
    k = {("wendland4", 1): 5, ("wendland4", 2): 6, ("wendland4", 3): 6, ("wendland6", 1): 7,
         ("wendland6", 2): 8, ("wendland6", 3): 8}[kernel.name, dim]
    w1, w2 = kernel.w(hh * (1 - np.array([1e-2, 1e-3])), 1.0, dim)
    assert w2 / w1 == pytest.approx(10.0 ** -k, rel=0.05)


def _panels(n):
    """Composite 10-point Gauss-Legendre nodes and weights on [-1, 1], n panels."""
    x, w = np.polynomial.legendre.leggauss(10)
    edges = np.linspace(-1.0, 1.0, n + 1)
    half = 0.5 * np.diff(edges)[:, None]
    return ((edges[:-1, None] + half * (x + 1.0)).ravel(), (half * w).ravel())


def _direct_moments(kernel, q, dim):
    """<s^2>, <s^4>, <s^6> / H^n of the pair weight W(x - x_i) W(x - x_j), x_i - x_j = q H
    along the axis, by quadrature in coordinates centred on x_i (independent of the
    lens-shaped pieces of :meth:`pair_moments`): rho in [0, H], the polar angle in 2D or
    its cosine in 3D, s = q/2 + rho cos(theta) from the midpoint (composite Gauss-Legendre;
    the other kernel's support edge cuts the domain, so it converges algebraically: 4000
    points in 1D and 300^2 in 2D and 3D reach 1e-10)."""
    x, w = _panels(400 if dim == 1 else 30)
    rho, wr = 0.5 * (x + 1.0), 0.5 * w
    if dim == 1:
        pts = np.concatenate([rho, -rho])
        s, wt = q / 2 + pts, np.concatenate([wr, wr])
    else:
        if dim == 2:
            c, wa = np.cos(0.5 * np.pi * (x + 1.0)), np.pi * w
            jac = rho
        else:
            c, wa = x, 2.0 * np.pi * w
            jac = rho ** 2
        s = (q / 2 + rho[:, None] * c[None, :]).ravel()
        wt = (wr[:, None] * jac[:, None] * wa[None, :]).ravel()
        pts = np.repeat(rho, len(x))
    other = np.sqrt((s + q / 2) ** 2 + (pts ** 2 - (s - q / 2) ** 2))  # |x - x_j| / H
    weight = wt * kernel.w(np.abs(pts), 1.0 / kernel.q_max, dim) * \
        kernel.w(other, 1.0 / kernel.q_max, dim)
    return [np.sum(weight * s ** k) / np.sum(weight) for k in (2, 4, 6)]


@pytest.mark.parametrize("kernel", KERNELS, ids=IDS)
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_pair_moments_match_direct_quadrature(kernel, dim):
    """The V2_ij moments against an independent quadrature (agreement 1e-10 and better,
    asserted 1e-8), and Godunov's interpolation in their table (measured <
    6e-9, asserted 2e-8) at q off the table nodes, up to the sqrt2 that s* needs; the
    Gaussian's moments (h^2/4, ...) are the limit the compact ones resemble at q = 0."""
    qs = np.array([0.013, 0.37, 0.81, 1.0, 1.29, 1.7])
    got = np.array(kernel.pair_moments(qs, dim))
    table = kernel.pair_moment_table(dim)
    for k, q in enumerate(qs):
        direct = _direct_moments(kernel, q, dim)
        np.testing.assert_allclose(got[:, k], direct, rtol=1e-8)
        interp = _table_moments(table, q, 1.0)
        np.testing.assert_allclose(interp, got[:, k], rtol=2e-8)
    assert _table_moments(table, 2.0, 1.0) == (0.0, 0.0, 0.0)
    # at q = 0 the weight is W^2: <s^2> in units of h^2 near the Gaussian's 1/4
    assert 0.25 < got[0, 0] * kernel.q_max ** 2 < 0.36


SCHEMES = [lambda k: Godunov(kernel=k), lambda k: StandardSPH(kernel=k)]


@pytest.mark.parametrize("kernel", KERNELS, ids=IDS)
@pytest.mark.parametrize("scheme", SCHEMES, ids=["godunov", "sph"])
@pytest.mark.parametrize("dim, n", [(2, 12), (3, 7)])
def test_energy_and_momentum_are_conserved(kernel, scheme, dim, n):
    """A random periodic box, 4 steps: total energy to 1e-12, momentum to 1e-14 of sum m|v|."""
    sim = gsph.Simulation(periodic_box(n, dim=dim), hydro=scheme(kernel))
    p0 = np.sum(sim.mass[:, None] * sim.vel, axis=0)
    scale = np.sum(sim.mass * np.linalg.norm(sim.vel, axis=1))
    for _ in range(4):
        sim.step()
    e = sim.diagnostics()["E_tot"].values
    assert np.max(np.abs(e / e[0] - 1)) < 1e-12
    assert np.max(np.abs(np.sum(sim.mass[:, None] * sim.vel, axis=0) - p0)) < 1e-14 * scale


@pytest.mark.parametrize("kernel", KERNELS, ids=IDS)
def test_sod_2d_stays_mirror_symmetric(kernel):
    """The 2D Sod tube (walls in x, periodic in y) on its lattice, which the mirror y -> -y
    maps onto itself: after 20 steps every particle and its mirror image have the same
    rho and v_x and opposite v_y to 1e-12 (measured 5e-15, as the Gaussian's 3e-15)."""
    sim = gsph.Simulation(gsph.problems.sod(n=40, dim=2), hydro=Godunov(kernel=kernel))
    length = sim.box.hi[1] - sim.box.lo[1]
    at = {tuple(np.round(x, 9)): i for i, x in zip(sim.ids, sim.pos[:, :2])}
    mirror = {i: at[tuple(np.round([x[0], (-x[1]) % length], 9))]
              for i, x in zip(sim.ids, sim.pos[:, :2])}
    for _ in range(20):
        sim.step()
    ds = sim.snapshot()
    ids = ds["particle_id"].values
    row = {i: k for k, i in enumerate(ids)}
    image = np.array([row[mirror[i]] for i in ids])
    rho, vel = ds["rho"].values, ds["v"].values
    vmax = np.max(np.abs(vel[:, 0]))
    assert vmax > 0.1 and np.any(image != np.arange(len(ids)))
    assert np.max(np.abs(rho - rho[image])) <= 1e-12 * rho.max()
    assert np.max(np.abs(vel[:, 0] - vel[image, 0])) <= 1e-12 * vmax
    assert np.max(np.abs(vel[:, 1] + vel[image, 1])) <= 1e-12 * vmax


#: L1(rho) of Sod 1D at t = 0.15 (n = 320, |x| < 0.4), Godunov(): Gaussian 3.72e-3, C4
#: 3.92e-3, C6 3.61e-3 (n = 640: 1.96e-3, 2.20e-3, 1.93e-3).
SOD_L1 = {"wendland4": 3.92e-3, "wendland6": 3.61e-3}


@pytest.mark.parametrize("kernel", KERNELS, ids=IDS)
def test_sod_1d_matches_the_exact_solution_as_the_gaussian_does(kernel):
    """L1(rho) within 5% of its measured value and within 10% of the Gaussian's (3.72e-3)
    at the same N; a first-order or broken force would double it."""
    scene = gsph.problems.sod(n=320)
    sim = gsph.Simulation(scene, hydro=Godunov(kernel=kernel))
    sim.run(t_end=0.15, progress=False)
    err = l1_errors(sim.snapshot(), scene, x_range=(-0.4, 0.4))["rho"]
    assert err == pytest.approx(SOD_L1[kernel.name], rel=0.05)
    assert err < 1.1 * 3.72e-3


#: L1(v)/A of the 2D simple wave at t = 0.5, n = 16 / 32 per side: Gaussian 0.0432 /
#: 0.0241, C4 0.0459 / 0.0275, C6 0.0437 / 0.0226.
WAVE = {"wendland4": (0.0459, 0.0275), "wendland6": (0.0437, 0.0226)}


@pytest.mark.parametrize("kernel", KERNELS, ids=IDS)
def test_simple_wave_converges(kernel):
    """The 2D plane simple wave (gsph.problems.simple_wave, exact by characteristics): the
    error falls with N (ratio 0.60 for C4, 0.52 for C6 from 16^2 to 32^2, the Gaussian's
    0.56), at the measured values to 5%."""
    errors = []
    for n in (16, 32):
        scene = gsph.problems.simple_wave(n=n, dim=2, t_end=0.5)
        sim = gsph.Simulation(scene, hydro=Godunov(kernel=kernel))
        sim.run(t_end=0.5, progress=False)
        errors.append(l1_errors(sim.snapshot(), scene)["v"] / scene.reference["amplitude"])
    np.testing.assert_allclose(errors, WAVE[kernel.name], rtol=0.05)
    assert errors[1] < 0.65 * errors[0]


H_SCENES = {1: lambda: gsph.problems.sod(n=200), 2: lambda: periodic_box(16, dim=2),
            3: lambda: periodic_box(8, dim=3)}


@pytest.mark.parametrize("kernel", KERNELS, ids=IDS)
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_h_iteration_converges(kernel, dim):
    """h rho*(h)^(1/d) = eta m^(1/d) with rho* of the compact kernel (c_smooth 1: rho* is
    rho) has a root that Newton reaches: after each of 3 steps every residual is below
    H_TOL (fresh neighbour search and density pass)."""
    sim = gsph.Simulation(H_SCENES[dim](), hydro=Godunov(kernel=kernel))
    for _ in range(3):
        sim.step()
        sim._fields = sim._next_density = None
        f = sim._prepare(gradients=False)
        assert np.max(np.abs(sim.h / f.h_next - 1.0)) < gsph.Simulation.H_TOL * (1 + 1e-9)


def test_threads_do_not_change_results(tmp_path):
    """NUMBA_NUM_THREADS 1 and 2 give bitwise equal runs (8^3 periodic box, 33000 pairs:
    the parallel loops), for both kernels and schemes."""
    script = """
import sys, numpy as np, gsph
sys.path.insert(0, %r)
from conftest import periodic_box
from gsph.kernels import WendlandC4, WendlandC6
out = {}
for name, hydro in (("c4", gsph.hydro.Godunov(kernel=WendlandC4())),
                    ("c6", gsph.hydro.StandardSPH(kernel=WendlandC6()))):
    sim = gsph.Simulation(periodic_box(8, dim=3), hydro=hydro)
    sim.step()
    sim.step()
    for key in ("pos", "vel", "u", "h"):
        out[name + key] = getattr(sim, key)
np.savez(sys.argv[1], **out)
""" % str(__import__("pathlib").Path(__file__).parent)
    assert_thread_independent(script, tmp_path, [n + k for n in ("c4", "c6")
                                                 for k in ("pos", "vel", "u", "h")])


@pytest.mark.parametrize("scheme", [Godunov, StandardSPH])
@pytest.mark.parametrize("kernel", KERNELS + [Gaussian(q_max=2.5, cut="smooth")],
                         ids=IDS + ["smooth"])
def test_config_round_trip(scheme, kernel):
    s = scheme(kernel=kernel, eta=1.1)
    cfg = s.config()
    back = gsph.hydro.from_config(cfg)
    assert back.config() == cfg and type(back.kernel) is type(kernel)
    assert back.c_smooth == (1.0 if kernel.name != "gaussian" else math.sqrt(2.0))


def test_old_configs_and_reach_unchanged():
    """A sharp Gaussian's config (and the 1D/2D default's, as a run resolves it) keeps its
    keys; a compact kernel's reach is its support (c_smooth 1) and grows with a wider
    rho*."""
    old = dict(scheme="godunov", order=2, interpolation="cubic", riemann="exact",
               limiter="monotone", predictor="characteristic", cfl=0.5, c_shock=3.0, eta=1.0,
               c_smooth=math.sqrt(2.0), kernel="gaussian", q_max=3.0, smoothing="consistent")
    assert Godunov(kernel=Gaussian()).config() == old
    assert Godunov().for_dimension(1).config() == old == Godunov().for_dimension(2).config()
    assert Godunov(kernel=Gaussian()).reach_factor == 3.0 * math.sqrt(2.0)
    assert Godunov(kernel=WendlandC4()).reach_factor == WendlandC4.q_max
    assert StandardSPH(kernel=WendlandC6(), c_smooth=1.5).reach_factor == \
        1.5 * WendlandC6.q_max


@pytest.mark.parametrize("bad, error, match", [
    (dict(kernel="wendland4"), TypeError, "kernel must be an instance"),
    (dict(kernel=WendlandC4), TypeError, "kernel must be an instance"),
    (dict(kernel=WendlandC4(), c_smooth=3.0), ValueError, "c_smooth"),
])
def test_bad_kernels_are_refused(bad, error, match):
    with pytest.raises(error, match=match):
        Godunov(**bad)


@pytest.mark.parametrize("change, match", [
    (dict(q_max=3.0), "has q_max"), (dict(cut="smooth"), "no cut"),
    (dict(kernel="wendland2"), "kernel must be 'gaussian' or 'wendland4' or 'wendland6'")])
def test_bad_compact_kernel_configs(change, match):
    with pytest.raises(ValueError, match=match):
        gsph.hydro.from_config(dict(Godunov(kernel=WendlandC6()).config(), **change))


def test_gravity_with_a_compact_kernel_runs():
    """Self-gravity keeps its Gaussian-convolved softening h (gsph.gravity.softening): a
    Wendland C4 run with tree gravity steps and conserves energy as the Gaussian's does."""
    runs = {}
    for kernel in (Gaussian(), WendlandC4()):
        sim = gsph.Simulation(gsph.problems.evrard(n=300), hydro=Godunov(kernel=kernel),
                              gravity=gsph.gravity.Tree())
        for _ in range(3):
            sim.step()
        e = sim.diagnostics()["E_tot"].values
        runs[kernel.name] = abs(e[-1] / e[0] - 1)
    assert runs["wendland4"] < max(10 * runs["gaussian"], 1e-4)


@pytest.mark.parametrize("kernel", KERNELS, ids=IDS)
def test_snapshot_names_the_kernel_and_images_use_it(kernel, tmp_path):
    """A Wendland run's snapshot names its kernel (attrs and the HDF5 SmoothingLength),
    and its projection is the kernel's line-of-sight integral (trapezoid over the support
    to 1e-4) with the particles' mass in the image to round-off."""
    from gsph import imaging
    from gsph.io import snapshot

    sim = gsph.Simulation(periodic_box(6, dim=3), hydro=Godunov(kernel=kernel))
    ds = sim.snapshot()
    assert ds.attrs["kernel"] == repr(kernel) and imaging._kernel(ds).name == kernel.name
    snapshot.write(ds, tmp_path / "s.h5")
    import h5py

    with h5py.File(tmp_path / "s.h5") as f:
        assert f["PartType0/SmoothingLength"].attrs["gsph_kernel"] == repr(kernel)
    img = imaging.project(ds, "rho", npix=32)
    area = (img.x_edges[1] - img.x_edges[0]) * (img.y_edges[1] - img.y_edges[0])
    assert float(np.sum(img.values * area)) == pytest.approx(float(sim.mass.sum()), rel=1e-12)
    one = ds.isel(particle=[0]).assign_attrs(box_kinds=["open"] * 3)
    one = one.assign(x=one["x"] * 0.0)
    h = float(one["h"].values[0])
    hh = float(kernel.support(h))
    img = imaging.project(one, "rho", npix=24, extent=[-hh, hh, -hh, hh])
    c = 0.5 * (img.x_edges.value[1:] + img.x_edges.value[:-1])
    R = np.hypot(*np.meshgrid(c, c))
    z = np.linspace(-hh, hh, 8001)
    w = kernel.w(np.sqrt(R[..., None] ** 2 + z ** 2), h, dim=3)
    exact = float(one["m"].values[0]) * np.sum(0.5 * (w[..., 1:] + w[..., :-1]), axis=-1) \
        * (z[1] - z[0])
    np.testing.assert_allclose(img.values.value, exact, rtol=1e-4, atol=1e-9 * exact.max())
