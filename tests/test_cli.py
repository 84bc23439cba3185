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


def test_cli_rejects_unknown_scheme(capsys):
    with pytest.raises(SystemExit):
        main(["run", "sod", "--scheme", "gsph7"])
    assert "invalid choice" in capsys.readouterr().err


def test_cli_reports_bad_values(capsys):
    assert main(["run", "sod", "--n", "2", "-q"]) == 2
    assert "at least 4" in capsys.readouterr().err
