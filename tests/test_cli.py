import pytest

import gsph
from gsph.cli import main


def test_cli_runs_sod_writes_snapshot_and_plot(tmp_path, capsys):
    out = tmp_path / "sod.h5"
    png = tmp_path / "sod.png"
    rc = main(["run", "sod", "--n", "64", "--t-end", "0.1", "-o", str(out), "--plot", str(png), "-q"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "N = 72" in text and "L1 errors" in text and "steps" in text
    assert png.stat().st_size > 10000
    ds = gsph.io.read(out)
    assert ds.sizes["particle"] == 72
    assert abs(ds.attrs["time"] - 0.1) < 1e-12
    assert (ds["rho"].values > 0).all()


def test_cli_individual_time_steps(tmp_path, capsys):
    out = tmp_path / "sedov.h5"
    assert main(["run", "sedov", "--dim", "2", "--n", "16", "--t-end", "0.02",
                 "--timesteps", "individual", "-o", str(out), "-q"]) == 0
    assert abs(gsph.io.read(out).attrs["time"] - 0.02) < 1e-12
    assert main(["run", "sod", "--n", "40", "--scheme", "sph", "--timesteps", "individual",
                 "-q"]) == 2
    assert "Godunov" in capsys.readouterr().err


def test_cli_rejects_unknown_scheme(capsys):
    with pytest.raises(SystemExit):
        main(["run", "sod", "--scheme", "gsph7"])
    assert "invalid choice" in capsys.readouterr().err


def test_cli_reports_bad_values(capsys):
    assert main(["run", "sod", "--n", "2", "-q"]) == 2
    assert "at least 4" in capsys.readouterr().err


def test_cli_info_and_restart(tmp_path, capsys):
    chk, snap = tmp_path / "s.chk", tmp_path / "s.h5"
    assert main(["run", "sod", "--n", "40", "--t-end", "0.03", "-q", "--checkpoint", str(chk),
                 "-o", str(snap)]) == 0
    assert main(["info", str(snap)]) == 0
    out = capsys.readouterr().out
    assert "gsph-HDF5 v1 snapshot" in out and "45 particles" in out
    assert main(["info", str(chk)]) == 0
    assert "step" in capsys.readouterr().out
    assert main(["run", "--restart", str(chk), "--t-end", "0.06", "-q"]) == 0
    assert "restarted from" in capsys.readouterr().out
    assert main(["info", str(tmp_path / "missing.h5")]) == 2
    assert "no such file" in capsys.readouterr().err


# tiny versions of every problem of `gsph run` (a couple of steps each)
TINY = {
    "sod": ["--n", "16"], "lax": ["--n", "16"], "toro123": ["--n", "16"],
    "i02_extreme": ["--n", "16"], "pressure_ratio": ["--n", "16"],
    "cold_collision": ["--n", "16", "--dim", "2"],
    "shock_tube": ["--n", "16", "-p", "left={'rho': 1, 'p': 1}",
                   "-p", "right={'rho': 0.125, 'p': 0.1}", "--t-end", "0.2"],
    "leblanc": ["--n", "100"], "woodward_colella": ["--n", "20"], "simple_wave": ["--n", "16"],
    "sedov": ["--n", "12"], "noh": ["--n", "8", "--dim", "3"], "gresho": ["--n", "12"],
    "kelvin_helmholtz": ["--n", "16"], "riemann_2d": ["--n", "8", "-p", "config=4"],
    "evrard": ["--n", "100", "--gravity", "direct"], "cloud": ["--n", "100", "-p", "start=lattice"],
    "plummer": ["--n", "100"],
}
SCENE_NAMES = {"riemann_2d": "lax_liu_4"}
DIMS = {"cold_collision": 2, "sedov": 3, "noh": 3, "gresho": 2, "kelvin_helmholtz": 2,
        "riemann_2d": 2, "evrard": 3, "cloud": 3, "plummer": 3}


def test_cli_has_every_problem():
    from gsph.cli import PROBLEMS

    helpers = {"glass", "glass_quality", "glass_sphere", "cut_sphere", "stretch"}
    assert set(PROBLEMS) == set(gsph.problems.__all__) - helpers == set(TINY)


@pytest.mark.parametrize("name", sorted(TINY))
def test_cli_runs_every_problem(name, capsys):
    assert main(["run", name, *TINY[name], "--max-steps", "2", "-q"]) == 0
    out = capsys.readouterr().out
    scene = SCENE_NAMES.get(name, name)
    assert f"{scene}: N = " in out and f"dim = {DIMS.get(name, 1)}" in out
    assert "after 2 steps" in out and "E_tot" in out
    assert ("L1 errors" in out) == (name in ("sod", "lax", "toro123", "i02_extreme",
                                             "pressure_ratio", "cold_collision", "shock_tube",
                                             "leblanc", "simple_wave"))


def _is_png(path):
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10000


def test_cli_plots_a_tube_and_a_blast(tmp_path, capsys):
    tube, blast = tmp_path / "lax.png", tmp_path / "sedov.png"
    assert main(["run", "lax", "--n", "32", "--max-steps", "5", "-q", "--plot", str(tube)]) == 0
    assert main(["run", "sedov", "--n", "16", "--dim", "2", "--max-steps", "5", "-q",
                 "--plot", str(blast)]) == 0
    assert _is_png(tube) and _is_png(blast)
    wc = tmp_path / "wc.png"  # a tube without an exact solution: its profiles alone
    assert main(["run", "woodward_colella", "--n", "20", "--max-steps", "3", "-q",
                 "--plot", str(wc)]) == 0
    assert _is_png(wc)


def test_cli_plots_an_image_in_2d(tmp_path):
    import gsph.plotting

    if not hasattr(gsph.plotting, "plot_image"):
        pytest.skip("gsph.plotting.plot_image is not there yet")
    png = tmp_path / "kh.png"
    assert main(["run", "kelvin_helmholtz", "--n", "16", "--max-steps", "2", "-q",
                 "--plot", str(png)]) == 0
    assert _is_png(png)


def test_cli_time_with_units(capsys):
    assert main(["run", "cloud", "--n", "100", "-p", "start=lattice", "-p", "radius=2 pc",
                 "--t-end", "0.1 Myr", "-q"]) == 0
    assert "t = 0.1 Myr after" in capsys.readouterr().out


def test_cli_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"gsph {gsph.__version__}"


def test_cli_help_lists_problems_and_bench_options(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    out = capsys.readouterr().out
    assert all(name in out for name in TINY) and "--max-steps" in out
    with pytest.raises(SystemExit) as exit_:
        main(["bench", "work-precision", "--help"])
    out = capsys.readouterr().out
    assert exit_.value.code == 0 and "usage: gsph bench work-precision" in out
    for option in ("--problems", "--schemes", "--dim", "--sizes", "--threads", "--repeats",
                   "--output"):
        assert option in out


@pytest.mark.parametrize("argv, message", [
    (["kelvin_helmholtz", "--dim", "3"], "2D only"),
    (["sedov", "--dim", "2", "--gravity", "tree"], "no self-gravity"),
    (["plummer", "--scheme", "sph"], "collisionless"),
    (["sod", "--scheme", "sph", "--riemann", "hllc"], "Godunov schemes"),
    (["sod", "-p", "width"], "NAME=VALUE"),
    (["sod", "-p", "colour=1"], "no parameter 'colour'"),
    (["sod", "-p", "n=3"], "--n"),
    (["shock_tube", "--n", "16"], "needs -p left=... and -p right=..."),
    (["--restart", "run.chk", "--n", "64"], "takes no problem"),
])
def test_cli_refuses_bad_combinations(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", *argv, "-q"]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "wc.png").exists()


def test_cli_warmup(capsys):
    assert main(["warmup"]) == 0
    out = capsys.readouterr().out
    assert "tree gravity" in out and "total" in out


def test_cli_refuses_a_time_it_cannot_read(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["run", "sod", "--t-end", "soon"])
    assert exit_.value.code == 2 and "expected a time" in capsys.readouterr().err
