"""Scene objects are frozen and reject bad values with a message naming the parameter and range."""

import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate

from mspsf.scene import Beam, DensityGrid, HenyeyGreenstein, Isotropic, Medium, Tank


@pytest.mark.parametrize("g", [-0.9, 0.0, 0.5, 0.9])
def test_hg_pdf_is_normalised_with_mean_cosine_g(g):
    phase = HenyeyGreenstein(g)
    norm = integrate.quad(lambda mu: 2 * math.pi * phase.pdf(mu), -1, 1, points=[1 - 1e-3], limit=200)[0]
    mean = integrate.quad(lambda mu: 2 * math.pi * mu * phase.pdf(mu), -1, 1, points=[1 - 1e-3], limit=200)[0]
    assert norm == pytest.approx(1.0, rel=1e-8)
    assert mean == pytest.approx(g, abs=1e-8)


def test_isotropic_pdf():
    assert Isotropic().pdf(np.array([0.3]))[0] == pytest.approx(1 / (4 * math.pi))


@pytest.mark.parametrize("g", [1.0, -1.0, 1.5, float("nan"), "x"])
def test_hg_rejects_g_outside_open_interval(g):
    with pytest.raises(ValueError, match=r"g = .*-1 < g < 1"):
        HenyeyGreenstein(g)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"absorption": -1e-3, "scattering": 0.1}, "absorption"),
        ({"absorption": 0.0, "scattering": float("inf")}, "scattering"),
        ({"absorption": float("nan"), "scattering": 0.1}, "absorption"),
    ],
)
def test_medium_rejects_bad_coefficients(kwargs, name):
    with pytest.raises(ValueError, match=rf"{name} = .*valid range: finite and >= 0 1/mm"):
        Medium(**kwargs)


def test_medium_is_frozen_and_derives_extinction_and_albedo():
    medium = Medium(0.0003, 0.4611, HenyeyGreenstein(0.9))
    assert medium.extinction == pytest.approx(0.4614)
    assert medium.albedo == pytest.approx(0.4611 / 0.4614)
    assert Medium(0.0, 0.0).albedo == 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        medium.absorption = 1.0  # type: ignore[misc]
    assert Medium.from_dict(medium.to_dict()) == medium


@pytest.mark.parametrize("name", ["length", "width", "height"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan")])
def test_tank_rejects_bad_dimensions(name, value):
    with pytest.raises(ValueError, match=rf"tank {name} = "):
        Tank(Medium(0.0, 0.1), **{name: value})


def test_tank_rejects_beam_wider_than_entry_face():
    with pytest.raises(ValueError, match="beam radius"):
        Tank(Medium(0.0, 0.1), width=10.0, height=10.0, beam=Beam(radius=6.0))


def test_density_grid_validation_and_digest():
    with pytest.raises(ValueError, match="negative"):
        DensityGrid(np.array([[[1.0, -0.1]]]))
    with pytest.raises(ValueError, match="non-finite"):
        DensityGrid(np.array([[[np.nan]]]))
    with pytest.raises(ValueError, match="shape"):
        DensityGrid(np.ones((3, 3)))
    source = np.ones((2, 2, 2))
    grid = DensityGrid(source)
    source[0, 0, 0] = 5.0
    assert grid.values[0, 0, 0] == 1.0, "the grid keeps its own copy"
    assert not grid.values.flags.writeable
    assert grid == DensityGrid(np.ones((2, 2, 2)))
    assert grid.digest() != DensityGrid(np.full((2, 2, 2), 2.0)).digest()


def test_tank_digest_changes_with_every_parameter():
    base = Tank(Medium(0.0003, 0.1))
    variants = [
        Tank(Medium(0.0003, 0.2)),
        Tank(Medium(0.0003, 0.1, Isotropic())),
        Tank(Medium(0.0003, 0.1), length=100.0),
        Tank(Medium(0.0003, 0.1), beam=Beam(1.0)),
        Tank(Medium(0.0003, 0.1), density=np.ones((2, 2, 2))),
    ]
    assert base == Tank(Medium(0.0003, 0.1))
    assert len({base.digest(), *(v.digest() for v in variants)}) == len(variants) + 1
