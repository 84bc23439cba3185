"""The work-precision study: its table, read-offs and diagrams."""
import math

import numpy as np
import pytest
import xarray as xr

from gsph import cli
from gsph import workprecision as wp


def _synthetic():
    """Two schemes with error = 1/N (order 1) and wall = N/1000 s."""
    n = np.array([100, 200, 400, 100, 200, 400])
    err = np.concatenate([1.0 / n[:3], 4.0 / n[3:] ** 2])
    return xr.Dataset(
        {"wall_time": ("run", n / 1000.0), "error": ("run", err),
         "n_particles": ("run", n.astype(float)), "status": ("run", ["ok"] * 6)},
        coords={"problem": ("run", ["sod"] * 6), "scheme": ("run", ["a"] * 3 + ["b"] * 3),
                "n": ("run", n), "threads": ("run", [1] * 6)})


def test_time_to_reach_and_fitted_order_on_known_curves():
    ds = _synthetic()
    # scheme a: error 1/N reaches 1/300 at N = 300 -> wall 0.3 s (exact in log-log)
    assert wp.time_to_reach(ds, "sod", "a", 1.0 / 300) == pytest.approx(0.3, rel=1e-12)
    assert math.isnan(wp.time_to_reach(ds, "sod", "a", 1e-6))  # never reached
    assert wp.fitted_order([100, 200, 400], [1e-2, 5e-3, 2.5e-3]) == pytest.approx(1.0)
    assert wp.fitted_order([100, 400, 1600], [1e-2, 2.5e-3, 6.25e-4], dim=2) == pytest.approx(2.0)


def test_study_runs_schemes_and_sizes(tmp_path):
    ds = wp.study(["sod"], ["sph", "gsph2_cubic"], sizes={"sod": [40, 80]}, repeats=2,
                  output_dir=tmp_path, progress=False)
    assert ds.sizes["run"] == 4
    assert (ds["status"].values == "ok").all()
    assert sorted(set(ds["scheme"].values.tolist())) == ["gsph2_cubic", "sph"]
    assert np.all(ds["wall_time"].values > 0) and np.all(ds["error"].values > 0)
    # the error measure is the Sod L1(rho): it falls with resolution for both schemes
    for scheme in ("sph", "gsph2_cubic"):
        e = ds.where(ds.scheme == scheme, drop=True)["error"].values
        assert e[1] < e[0]
    png = tmp_path / "wp.png"
    wp.plot(ds, "sod", png, target=1e-2, extra={"peer": ([45, 90], [0.1, 0.2], [3e-2, 2e-2])})
    assert png.stat().st_size > 10_000
    with pytest.raises(ValueError, match="unknown scheme"):
        wp.study(["sod"], ["magic"])


def test_cli_bench_work_precision(tmp_path, capsys):
    rc = cli.main(["bench", "work-precision", "--problems", "simple_wave", "--schemes", "gsph1",
                   "--sizes", "32", "--repeats", "1", "-o", str(tmp_path)])
    assert rc == 0
    ds = xr.open_dataset(tmp_path / "work_precision.nc")
    assert ds["scheme"].values.tolist() == ["gsph1"] and float(ds["error"][0]) > 0
    assert (tmp_path / "work_precision_simple_wave.png").exists()
    assert "simple_wave" in capsys.readouterr().out


def test_merge_saved_replaces_only_the_rerun_rows(tmp_path):
    def runs(problems, value):
        return xr.Dataset({"error": ("run", [value] * len(problems))},
                          coords={"problem": ("run", problems)})

    path = tmp_path / "study.nc"
    runs(["sod", "sod", "sedov_2d"], 1.0).to_netcdf(path)
    merged = wp.merge_saved(runs(["sod"], 2.0), path, "problem")
    assert sorted(zip(merged.problem.values, merged.error.values)) == [("sedov_2d", 1.0),
                                                                        ("sod", 2.0)]
    new = runs(["sod"], 3.0)
    assert wp.merge_saved(new, tmp_path / "missing.nc", "problem") is new
    # a rerun with a further measure: the kept rows get NaN for it
    extra = runs(["sod"], 4.0).assign(error_shock_radius=("run", [0.01]))
    merged = wp.merge_saved(extra, path, "problem")
    radius = dict(zip(merged.problem.values, merged.error_shock_radius.values))
    assert radius["sod"] == 0.01 and np.isnan(radius["sedov_2d"])
    # matched on several coordinates: only the rerun (problem, n) points are replaced
    two = xr.Dataset({"error": ("run", [1.0, 1.0, 1.0])},
                     coords={"problem": ("run", ["sod", "sod", "wave"]),
                             "n": ("run", [40, 80, 40])})
    two.to_netcdf(path)
    point = xr.Dataset({"error": ("run", [5.0])},
                       coords={"problem": ("run", ["sod"]), "n": ("run", [80])})
    merged = wp.merge_saved(point, path, ("problem", "n"))
    assert sorted(zip(merged.problem.values, merged.n.values.tolist(), merged.error.values)) \
        == [("sod", 40, 1.0), ("sod", 80, 5.0), ("wave", 40, 1.0)]
    # a longer name than the file's strings survives the next write and read
    longer = xr.Dataset({"error": ("run", [6.0])},
                        coords={"problem": ("run", ["pressure_ratio"]), "n": ("run", [80])})
    wp.merge_saved(longer, path, ("problem", "n")).to_netcdf(tmp_path / "again.nc")
    with xr.open_dataset(tmp_path / "again.nc") as again:
        assert "pressure_ratio" in again.problem.values.tolist()


class _ExactState:
    """A stand-in for a finished run whose particles carry the exact solution."""

    def __init__(self, scene, t, exact):
        import gsph

        self.scene, self.time = scene, t
        self._ds = gsph.Simulation(scene).snapshot()
        ref = scene.reference
        x = self._ds["x"].values[:, :ref["dim"]]
        r = np.linalg.norm(x, axis=1)
        ex = exact(r)
        v = np.zeros_like(self._ds["v"].values)
        v[:, :ref["dim"]] = ex["v"][:, None] * x / r[:, None]
        self._ds["rho"].values[:] = ex["rho"]
        self._ds["v"].values[:] = v

    def snapshot(self):
        return self._ds


@pytest.mark.parametrize("kind", ["noh", "sedov"])
def test_blast_measures_vanish_on_the_exact_solution(kind):
    """noh_error and sedov_error of a state set to the exact profile: L1 = 0 and the shock
    radius read from 30 bins to 1.5 R within one bin width (5%) of the exact one; a state
    whose shock sits 10% further out reads +10% within that width."""
    import gsph

    if kind == "noh":
        scene = gsph.problems.noh(n=48, dim=3, octant=True, radius=0.9)
        t = 0.6
        exact = lambda r, s=1.0: gsph.analytic.noh(r / s, t, 3)  # noqa: E731
        measure = wp.noh_error
    else:
        scene = gsph.problems.sedov(n=24, dim=3)
        t = 0.05
        ref = scene.reference
        exact = lambda r, s=1.0: gsph.analytic.sedov(r / s, t, ref["energy"], ref["rho0"],  # noqa: E731
                                                     ref["gamma"], 3)
        measure = wp.sedov_error
    got = measure(_ExactState(scene, t, exact))
    assert got["measure"] == pytest.approx(0.0, abs=1e-12)
    assert abs(got["shock_radius"]) < 0.05
    wide = measure(_ExactState(scene, t, lambda r: exact(r, 1.1)))
    assert abs(wide["shock_radius"] - 0.1) < 0.05 * 1.1
