"""SPH images (gsph.imaging): projections and slices against analytic results."""
import json
import math

import astropy.units as u
import numba
import numpy as np
import pytest
import xarray as xr

import gsph
from gsph import imaging
from gsph.kernels import Gaussian, WendlandC4

L = 10.0  # pc
US = gsph.UnitSystem(length=u.pc, mass=u.Msun, time=u.Myr)


@pytest.fixture(scope="module")
def box3d():
    """A uniform periodic 10 pc box of 1 Msun/pc^3 (12^3 lattice), from Simulation.snapshot()."""
    n = 12
    g = (np.arange(n) + 0.5) / n * L
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    mass = np.full(len(pos), L**3 / len(pos))
    vel = np.tile([3.0, 0.0, 0.0], (len(pos), 1)) * u.km / u.s
    parts = gsph.Particles(pos=pos * u.pc, mass=mass * u.Msun, vel=vel,
                           u=np.ones(len(pos)) * u.km**2 / u.s**2, units=US)
    box = gsph.Box([0, 0, 0] * u.pc, [L, L, L] * u.pc, periodic=True)
    return gsph.Simulation(gsph.Scene(parts, box, gamma=5 / 3)).snapshot()


def _dataset(pos, mass, h, dim=3, kernel="Gaussian(q_max=3.0)", lo=-1.0, hi=1.0, rho=None,
             extra=None):
    """A dimensionless snapshot-like Dataset with open boundaries, built by hand."""
    n = len(mass)
    x = np.zeros((n, 3))
    x[:, :dim] = pos
    data = {"x": (("particle", "xyz"), x, {"units": ""}),
            "v": (("particle", "xyz"), np.zeros((n, 3)), {"units": ""}),
            "m": ("particle", np.asarray(mass, float), {"units": ""}),
            "h": ("particle", np.asarray(h, float), {"units": ""}),
            "rho": ("particle", np.ones(n) if rho is None else rho, {"units": ""}),
            "u": ("particle", np.ones(n), {"units": ""})}
    data.update(extra or {})
    attrs = {"dim": dim, "box_lo": [lo] * dim, "box_hi": [hi] * dim, "kernel": kernel,
             "physics": json.dumps(["neighbours", "density", "update"]), "time": 0.0,
             "unit_system": json.dumps({"dimensionless": True})}
    return xr.Dataset(data, attrs=attrs)


def _centres(edges):
    e = edges.value
    return 0.5 * (e[1:] + e[:-1])


def _area(img):
    return (img.x_edges[1] - img.x_edges[0]) * (img.y_edges[1] - img.y_edges[0])


def test_uniform_periodic_box_projects_uniform(box3d):
    """Sigma = rho L = 10 Msun/pc^2 to 1% in every pixel, edges and corners included, on
    every axis, with the full box (wrapped pixels) or a shifted/partial extent (images)."""
    for axis in "xyz":
        img = imaging.project(box3d, "rho", axis=axis, npix=40)
        sigma = img.values.to_value(u.Msun / u.pc**2)
        assert np.max(np.abs(sigma / 10.0 - 1)) < 0.01
    for extent in ([-3.0, 7.0, 2.5, 12.5] * u.pc, [-2.0, 4.0, 8.0, 13.0] * u.pc,
                   [0.005, 0.012, -0.001, 0.01] * u.kpc):
        img = imaging.project(box3d, "rho", npix=(24, 20), extent=extent)
        assert np.max(np.abs(img.values.to_value(u.Msun / u.pc**2) / 10.0 - 1)) < 0.01


def test_section_of_uniform_box_is_rho(box3d):
    for axis, coord in (("z", None), ("x", 0.3 * u.pc), ("y", 9.95 * u.pc)):
        img = imaging.section(box3d, "rho", axis=axis, coord=coord, npix=32)
        assert img.values.unit == u.Msun / u.pc**3
        assert np.max(np.abs(img.values.to_value(u.Msun / u.pc**3) - 1.0)) < 0.01


def test_units_of_images(box3d, tmp_path):
    rho = imaging.project(box3d, "rho", npix=8)
    assert rho.values.unit == u.Msun / u.pc**2
    gsph.io.write(box3d, tmp_path / "box.h5")  # a snapshot read back gives the same image
    again = imaging.project(gsph.io.read(tmp_path / "box.h5"), "rho", npix=8)
    assert again.values.unit == rho.values.unit
    np.testing.assert_array_equal(again.values.value, rho.values.value)
    col = imaging.project(box3d, "u", npix=8)
    assert col.values.unit.is_equivalent(u.km**2 / u.s**2 * u.pc)
    assert col.x_edges.unit == u.pc and col.y_edges.unit == u.pc
    np.testing.assert_allclose(col.x_edges.value, np.linspace(0, L, 9), rtol=0, atol=1e-12)
    mean = imaging.project(box3d, "u", npix=8, weight="rho")
    np.testing.assert_allclose(mean.values.to_value(u.km**2 / u.s**2), 1.0, rtol=1e-12)
    vx = imaging.project(box3d, "v_x", npix=8, weight="rho")
    np.testing.assert_allclose(vx.values.to_value(u.km / u.s), 3.0, rtol=1e-12)
    # the column of u is the density-weighted mean times the column of 1/rho ... = u L here
    np.testing.assert_allclose(col.values.to(u.km**2 / u.s**2 * u.pc).value, L, rtol=0.01)
    with pytest.raises(ValueError, match="bare number"):
        imaging.project(box3d, npix=8, extent=[0, 1, 0, 1])


def _sigma_exact(m, h, r2, q=3.0):
    """Line-of-sight integral of the truncated 3D Gaussian: m c_3 sqrt(pi) h^-2
    exp(-R^2/h^2) erf(sqrt(q^2 - R^2/h^2)) (zero beyond q h)."""
    s = np.clip(q * q - r2 / h**2, 0.0, None)
    erf = np.vectorize(math.erf)
    c = m * Gaussian(q).norm(3) * math.sqrt(math.pi) / h**2
    return c * np.exp(-r2 / h**2) * erf(np.sqrt(s))


def test_single_particle_projects_to_analytic_profile():
    m, h, x0 = 2.0, 0.1, (0.013, -0.021, 0.3)
    ds = _dataset(np.array([x0]), [m], [h])
    img = imaging.project(ds, "rho", npix=(64, 60), extent=[-0.4, 0.4, -0.35, 0.4])
    X, Y = np.meshgrid(_centres(img.x_edges), _centres(img.y_edges))
    exact = _sigma_exact(m, h, (X - x0[0]) ** 2 + (Y - x0[1]) ** 2)
    assert exact.max() > 0 and np.count_nonzero(exact) > 500
    np.testing.assert_allclose(img.values.value, exact, rtol=1e-5, atol=1e-12 * exact.max())
    # the same particle in a 2D snapshot is the 2D Gaussian m c_2 h^-2 exp(-R^2/h^2)
    ds2 = _dataset(np.array([x0[:2]]), [m], [h], dim=2)
    img2 = imaging.project(ds2, "rho", npix=(64, 60), extent=[-0.4, 0.4, -0.35, 0.4])
    r2 = (X - x0[0]) ** 2 + (Y - x0[1]) ** 2
    exact2 = np.where(r2 < 9 * h * h, m * Gaussian().norm(2) / h**2 * np.exp(-r2 / h**2), 0.0)
    np.testing.assert_allclose(img2.values.value, exact2, rtol=1e-5, atol=1e-12 * exact2.max())


def test_wendland_projection_matches_quadrature():
    m, H = 1.5, 0.3
    ds = _dataset(np.array([[0.02, 0.01, 0.0]]), [m], [H / WendlandC4.q_max], kernel="WendlandC4()")
    img = imaging.project(ds, "rho", npix=24, extent=[-0.4, 0.4, -0.4, 0.4])
    X, Y = np.meshgrid(_centres(img.x_edges), _centres(img.y_edges))
    R = np.hypot(X - 0.02, Y - 0.01)
    z = np.linspace(-H, H, 8001)  # trapezoid of W(sqrt(R^2 + z^2)) along the line of sight
    w = WendlandC4().w(np.sqrt(R[..., None] ** 2 + z**2), H / WendlandC4.q_max, dim=3)
    exact = m * np.sum(0.5 * (w[..., 1:] + w[..., :-1]), axis=-1) * (z[1] - z[0])
    np.testing.assert_allclose(img.values.value, exact, rtol=1e-4, atol=1e-9 * exact.max())
    assert float(np.sum(img.values) * _area(img)) == pytest.approx(m, rel=1e-13)


@pytest.mark.parametrize("dim, kernel", [(3, "Gaussian(q_max=3.0)"), (3, "WendlandC4()"),
                                         (2, "Gaussian(q_max=2.5)"), (2, "WendlandC4()")])
def test_projection_conserves_mass(dim, kernel):
    """Pixel values times pixel area add up to the mass in the image to round-off, for
    kernels from much smaller than a pixel to many pixels wide."""
    rng = np.random.default_rng(3)
    n = 300
    pos = rng.normal(0.0, 0.15, (n, dim))
    h = 10.0 ** rng.uniform(-3.5, -0.8, n)  # pixel: 0.02; h/pixel from 0.02 to 8
    mass = rng.uniform(0.5, 1.5, n)
    ds = _dataset(pos, mass, h, dim=dim, kernel=kernel)
    img = imaging.project(ds, "rho", npix=50)  # default extent: every kernel inside
    assert float(np.sum(img.values) * _area(img)) == pytest.approx(mass.sum(), rel=1e-12)
    # a periodic box, full width: the pixels wrap and keep every particle's mass
    ds_p = _dataset(np.mod(pos + 0.5, 1.0) - 0.5, mass, h, dim=dim, kernel=kernel, lo=-0.5,
                    hi=0.5)
    img_p = imaging.project(ds_p, "rho", npix=(40, 30), periodic=True)
    assert float(np.sum(img_p.values) * _area(img_p)) == pytest.approx(mass.sum(), rel=1e-12)


def test_sub_pixel_particle_keeps_its_mass_in_its_pixel():
    ds = _dataset(np.array([[0.031, 0.052, 0.0]]), [3.0], [1e-4])
    img = imaging.project(ds, "rho", npix=10, extent=[0, 0.1, 0, 0.1])
    assert np.count_nonzero(img.values.value) == 1
    assert img.values.value[5, 3] * float(_area(img)) == pytest.approx(3.0, rel=1e-14)


def test_2d_snapshot_map():
    """The image of a 2D Kelvin-Helmholtz scene: rho = 1 in the light layers and rho_dense
    in the band (2% near the lattice), mass conserved to round-off in the periodic box."""
    scene = gsph.problems.kelvin_helmholtz(n=32)
    ds = gsph.Simulation(scene).snapshot()
    img = imaging.project(ds, "rho", npix=(32, 40))
    assert img.values.shape == (40, 32) and img.values.unit == u.dimensionless_unscaled
    y = _centres(img.y_edges)
    vals = img.values.value
    assert np.max(np.abs(vals[(y < 0.2) | (y > 0.8)] - 1.0)) < 0.02
    assert np.max(np.abs(vals[(y > 0.3) & (y < 0.7)] / scene.reference["rho_dense"] - 1)) < 0.02
    total = float(np.sum(img.values) * _area(img))
    assert total == pytest.approx(float(ds["m"].sum()), rel=1e-12)
    sec = imaging.section(ds, "rho", npix=(32, 40))
    np.testing.assert_array_equal(sec.values.value, vals)
    vx = imaging.project(ds, "v_x", npix=(32, 40), weight="rho").values.value
    assert np.all(vx[(y > 0.35) & (y < 0.65)] > 0.45) and np.all(vx[y < 0.15] < -0.45)


def test_walled_box_maps_uniform_to_its_walls():
    """Mirror images stand for the wall ghosts: a uniform lattice in a walled 2D box maps
    to rho = 1 to 1% up to the walls and corners, with the mass in the box to round-off;
    the old-snapshot path (no box_kinds, periodic=False given) loses half at the walls."""
    n = 20
    g = (np.arange(n) + 0.5) / n
    pos = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    parts = gsph.Particles(pos=pos, mass=np.full(n * n, 1.0 / n**2), u=np.ones(n * n),
                           vel=np.tile([1.0, 0.0], (n * n, 1)))
    ds = gsph.Simulation(gsph.Scene(parts, gsph.Box([0, 0], [1, 1], walls=True))).snapshot()
    assert ds.attrs["box_kinds"] == ["wall", "wall"]
    img = imaging.project(ds, "rho", npix=25)
    assert np.max(np.abs(img.values.value - 1.0)) < 0.01
    assert float(np.sum(img.values) * _area(img)) == pytest.approx(1.0, rel=1e-12)
    vx = imaging.project(ds, "v_x", npix=25, weight="rho").values.value
    assert np.all(vx[:, 12] > 0.99) and np.all(np.abs(vx[:, [0, -1]]) < 0.7)  # v_x -> 0 at walls
    old = ds.copy()
    del old.attrs["box_kinds"]
    edge = imaging.project(old, "rho", npix=25, periodic=False, extent=[0, 1, 0, 1]).values.value
    assert edge[12, 0] < 0.8 and edge[0, 0] < 0.6


def test_images_do_not_depend_on_threads(box3d):
    before = numba.get_num_threads()
    try:
        images = []
        for threads in (1, numba.config.NUMBA_NUM_THREADS):
            numba.set_num_threads(threads)
            images.append(imaging.project(box3d, "u", npix=24, weight="rho").values.value)
            images.append(imaging.section(box3d, "rho", npix=24).values.value)
    finally:
        numba.set_num_threads(before)
    assert images[0].tobytes() == images[2].tobytes()
    assert images[1].tobytes() == images[3].tobytes()


def test_clear_errors(box3d):
    with pytest.raises(ValueError, match="unknown field 'temperature'.*mu"):
        imaging.project(box3d, "temperature")
    with pytest.raises(ValueError, match=r"unknown field 'vx'.*'v_x'"):
        imaging.project(box3d, "vx")
    with pytest.raises(ValueError, match="axis must be"):
        imaging.project(box3d, axis="w")
    with pytest.raises(ValueError, match="axis must be"):
        imaging.section(box3d, axis=True)
    for npix in (0, 2.5, True, (4, 4, 4)):
        with pytest.raises(ValueError, match="npix"):
            imaging.project(box3d, npix=npix)
    with pytest.raises(ValueError, match="left < right"):
        imaging.project(box3d, extent=[5, 1, 0, 1] * u.pc)
    with pytest.raises(ValueError, match="4 finite length"):
        imaging.project(box3d, extent=[0, 1] * u.pc)
    flat = _dataset(np.zeros((1, 2)), [1.0], [0.1], dim=2)
    with pytest.raises(ValueError, match="2D snapshot lies in the x-y plane"):
        imaging.project(flat, axis="x")
    with pytest.raises(ValueError, match="unknown kernel"):
        imaging.project(flat.assign_attrs(kernel="CubicSpline()"))
    with pytest.raises(ValueError, match="1D"):
        imaging.project(flat.assign_attrs(dim=1))
    with pytest.raises(ValueError, match="h must be positive.*particle 0"):
        imaging.project(flat.assign(h=("particle", [np.nan], {"units": ""})))
    walled = flat.assign_attrs(physics=json.dumps(["boundaries", "neighbours"]))
    with pytest.raises(ValueError, match="does not record its boundaries"):
        imaging.project(walled)
    with pytest.raises(ValueError, match="periodic must be a bool"):
        imaging.project(walled, periodic=[True, False, True])


def test_plot_image(box3d, tmp_path):
    pytest.importorskip("matplotlib")
    from gsph.plotting import plot_image

    path = tmp_path / "img.png"
    fig = plot_image(box3d, "rho", kind="slice", axis="x", npix=16, path=path)
    assert path.stat().st_size > 5000 and len(fig.axes) == 2
    assert "pc" in fig.axes[0].get_xlabel()
    with pytest.raises(ValueError, match="log=True needs positive"):
        plot_image(box3d, "v_y", weight="rho", npix=8, path=tmp_path / "v.png")
    with pytest.raises(ValueError, match="kind must be"):
        plot_image(box3d, kind="volume")
