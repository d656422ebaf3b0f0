"""The `mspsf` command: help, the model table, and one-line errors for bad input."""

import math

import pytest

from mspsf.cli import main


def test_help_lists_the_commands(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    for command in ("model", "mc", "validate"):
        assert command in out


def test_model_table_follows_the_formulas(capsys):
    assert main(["model", "-a", "0.0003", "-b", "0.2", "--g", "0.9", "-S", "10", "40", "184"]) == 0
    lines = capsys.readouterr().out.splitlines()
    rows = [[float(v) for v in line.split()] for line in lines[2:5]]
    for S, w_raw, w_corrected, fwhm, _short, _long in rows:
        assert w_corrected == pytest.approx(math.sqrt(2 / 3) * w_raw, rel=1e-4)
        if S <= 8 / 0.2:
            assert fwhm == 0.0, "no spread before the 8/b onset"
        else:
            assert fwhm > 0


def test_bad_medium_is_one_line_error(capsys):
    assert main(["model", "-b", "0.2", "--g", "1.5"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "g = 1.5" in err


def test_mc_writes_a_dataset_that_reloads(tmp_path, capsys):
    import numpy as np
    import xarray as xr

    density = tmp_path / "rho.npy"
    np.save(density, np.ones((4, 2, 2)))
    out = tmp_path / "tank.nc"
    args = ["mc", "-b", "0.1", "-n", "2000", "--length", "20", "--width", "20", "--height", "20", "-q"]
    assert main([*args, "--density", str(density), "--out", str(out)]) == 0
    assert "saved" in capsys.readouterr().out
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert int(ds.attrs["photons"]) == 2000
        assert {"slice", "fluence_scattered", "axis", "escaped"} <= set(ds.data_vars)
        assert ds["density"].shape == (4, 2, 2)


def test_export_scene_writes_xml_that_mitsuba_loads(tmp_path, capsys):
    import mitsuba as mi
    import numpy as np

    density = tmp_path / "rho.npy"
    np.save(density, np.linspace(0.5, 1.5, 8).reshape(2, 2, 2))
    out = tmp_path / "tank.xml"
    args = ["export-scene", "-b", "0.1", "--length", "20", "--width", "10", "--height", "10"]
    assert main([*args, "--density", str(density), "--out", str(out), "--resolution", "16"]) == 0
    assert "wrote" in capsys.readouterr().out
    scene = mi.load_file(str(out))
    assert len(scene.shapes()) >= 1 and len(scene.emitters()) >= 1
