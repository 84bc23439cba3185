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
