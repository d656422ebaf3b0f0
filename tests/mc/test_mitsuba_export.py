"""The exported Mitsuba XML scene (`mspsf export-scene`): the tank where it belongs, and a side view
rendered by the `mitsuba` command that agrees with the light tracer.

Lengths in mm, coefficients in 1/mm.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.cli import main
from mspsf.mc import simulate
from mspsf.mc.mitsuba_compare import compare_batches
from mspsf.mc.mitsuba_export import export_grid, write_scene_xml
from mspsf.scene import Beam, DensityGrid, HenyeyGreenstein, Medium, Tank

mi = pytest.importorskip("mitsuba")

K = 8
RESOLUTION = 10  # 2 mm pixels along the 20 mm tank
MEDIUM = ("-a", "0.05", "-b", "0.2", "--g", "0.8")
SIZE = ("--length", "20", "--width", "16", "--height", "12", "--beam-radius", "2")


def _tank(scattering: float = 0.2, density=None) -> Tank:
    """The tank of the volpath spot check (tests/mc/test_mitsuba_volpath.py)."""
    return Tank(
        Medium(0.05, scattering, HenyeyGreenstein(0.8)),
        length=20.0,
        width=16.0,
        height=12.0,
        beam=Beam(2.0),
        density=density,
    )


def _medium_sigma_t(scene, point) -> float:
    import drjit as dr

    medium = next(s for s in scene.shapes() if s.interior_medium() is not None).interior_medium()
    mei = dr.zeros(mi.MediumInteraction3f, 1)
    mei.p = mi.Point3f(*point)
    return float(medium.get_scattering_coefficients(mei, mi.Bool(True))[2].numpy().ravel()[0])


@pytest.mark.parametrize("hetero", [False, True])
def test_exported_tank_has_the_scene_size_and_renders_light(tmp_path, capsys, hetero):
    """The cube spans x 0..L, |y| <= W/2, |z| <= H/2 (the writer's own transforms did not); the medium
    has the tank's coefficients; a short render of the file is non-zero, one pixel per tally pixel."""
    rng = np.random.default_rng(3)
    tank = _tank(density=DensityGrid(0.5 + rng.random((4, 3, 3))) if hetero else None)
    args = ["export-scene", *MEDIUM, *SIZE, "--resolution", str(RESOLUTION), "--spp", "64"]
    if hetero:
        np.save(tmp_path / "rho.npy", tank.density.values)
        args += ["--density", str(tmp_path / "rho.npy")]
    assert main([*args, "-o", str(tmp_path / "tank.xml")]) == 0
    assert "volpath" in capsys.readouterr().out
    scene = mi.load_file(str(tmp_path / "tank.xml"))
    (cube,) = [s for s in scene.shapes() if s.interior_medium() is not None]
    box = cube.bbox()
    assert np.allclose(np.array(box.min), [0.0, -8.0, -6.0], atol=1e-5)
    assert np.allclose(np.array(box.max), [20.0, 8.0, 6.0], atol=1e-5)
    rho = tank.density.values[1, 2, 0] if hetero else 1.0  # voxel of (6.5, 3.0, -5.0) mm
    assert _medium_sigma_t(scene, (6.5, 3.0, -5.0)) == pytest.approx(tank.medium.extinction * rho, rel=1e-5)
    image = np.array(mi.render(scene), dtype=np.float64)[..., 0]
    grid = export_grid(tank, RESOLUTION).resolve(tank)
    assert image.shape == (grid.nvz, grid.nvx)
    assert np.all(np.isfinite(image)) and image.sum() > 0


def _mitsuba_command() -> str:
    beside = Path(sys.executable).with_name("mitsuba")
    found = str(beside) if beside.exists() else shutil.which("mitsuba")
    if found is None:
        pytest.skip("no mitsuba command")
    return found


def _tracer_batches(tank: Tank, seed0: int) -> np.ndarray:
    grid = export_grid(tank, RESOLUTION)
    return np.array(
        [
            simulate(
                tank, 100_000, seed=seed0 + i, tallies=["side_view"], grid=grid, progress=False
            ).side_view
            for i in range(K)
        ]
    ).reshape(K, -1)


@pytest.mark.slow
def test_mitsuba_command_renders_the_tracers_side_view(tmp_path):
    """`mitsuba -D seed=k tank.xml`, k = 0..7 (16384 spp each), against 8 batches of 1e5 photons of the
    custom engine: the whole side view agrees at 99.9 % (Bonferroni max |z| and permutation chi-square,
    :func:`compare_batches`); the same renders against a tank with b 20 % higher do not."""
    path = write_scene_xml(_tank(), tmp_path / "tank.xml", resolution=RESOLUTION, spp=16384)
    command = _mitsuba_command()
    renders = []
    for seed in range(K):
        out = tmp_path / f"render{seed}.exr"
        subprocess.run(
            [command, "-D", f"seed={seed}", "-o", str(out), str(path)], check=True, capture_output=True
        )
        image = np.array(mi.Bitmap(str(out)), dtype=np.float64)  # (rows, columns) of luminance
        renders.append(image.reshape(image.shape[0], image.shape[1], -1)[..., 0].ravel())
    renders = np.array(renders)
    assert renders.sum() > 0
    assert not np.allclose(renders[0], renders[1]), "the seed default must give independent renders"
    same = compare_batches(renders, _tracer_batches(_tank(), 0))
    print("mitsuba tank.xml vs custom tracer", {k: v for k, v in same.items() if not k.startswith("mean")})
    assert same["bins"] >= 20 and same["agree"], same
    wrong = compare_batches(renders, _tracer_batches(_tank(scattering=0.24), 100))
    print("vs b + 20 %", {k: v for k, v in wrong.items() if not k.startswith("mean")})
    assert not wrong["agree"], wrong


def test_pencil_beam_is_refused_with_the_option_named(tmp_path, capsys):
    assert main(["export-scene", "-b", "0.2", "--beam-radius", "0", "-o", str(tmp_path / "t.xml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--beam-radius = 0.0" in err and "Traceback" not in err
    assert not (tmp_path / "t.xml").exists()
