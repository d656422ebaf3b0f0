"""Diffusion theory of a pencil beam in a slab (mspsf.model.diffusion) against its closed-form limits.

Without absorption, far from the back face and deep below the source (S >> z0 + z_b), the source and
its image form a dipole whose field on the plane at depth S falls as (S / R)^3, so the fluence halves
where R = 2^(1/3) S: FWHM = 2 S sqrt(2^(2/3) - 1) = 1.5326 S. With absorption the profile narrows.
"""

from __future__ import annotations

import math

import pytest

from mspsf.model.diffusion import diffusion_fluence, diffusion_fwhm, transport_depth
from mspsf.scene import HenyeyGreenstein, Isotropic, Medium


def test_dipole_limit_without_absorption():
    medium = Medium(0.0, 20.0, Isotropic())  # z0 = 0.05 mm, z_b = 0.033 mm
    depth = 50.0
    got = float(diffusion_fwhm(medium, depth, 1e6))
    assert got == pytest.approx(2 * depth * math.sqrt(2 ** (2 / 3) - 1), rel=1e-3)
    # a wrong dipole distance (z0 twice as large: b = 10 /mm) changes it by more than the tolerance
    assert float(diffusion_fwhm(Medium(0.0, 0.5, Isotropic()), depth, 1e6)) != pytest.approx(got, rel=1e-3)


def test_absorption_and_the_back_face_narrow_the_profile():
    thick = float(diffusion_fwhm(Medium(0.0, 1.0, HenyeyGreenstein(0.9)), 60.0, 1e5))
    absorbing = float(diffusion_fwhm(Medium(0.001, 1.0, HenyeyGreenstein(0.9)), 60.0, 1e5))
    near_exit = float(diffusion_fwhm(Medium(0.0, 1.0, HenyeyGreenstein(0.9)), 60.0, 65.0))
    assert absorbing < thick and near_exit < thick


def test_transport_depth_shapes_and_bad_depth():
    medium = Medium(0.0003, 0.3, HenyeyGreenstein(0.9))
    assert float(transport_depth(medium, 100.0)) == pytest.approx(3.03)
    assert diffusion_fwhm(medium, [120.0, 180.0], 184.0).shape == (2,)
    with pytest.raises(ValueError, match="beyond the slab"):
        diffusion_fluence(medium, 0.0, 200.0, 184.0)


def test_axis_reading_is_uncollided_plus_normalised_diffuse_fluence():
    """Deep in a thick non-absorbing slab the dipole's axis fluence per unit power is, from the
    closed form of the two sources alone, (1/(4 pi D)) (1/(S - z0) - 1/(S + z0 + 2 z_b))."""
    from mspsf.model.diffusion import diffusion_axis

    medium = Medium(0.0, 1.0, HenyeyGreenstein(0.5))  # mu_t' = 0.5 /mm
    d, z0, zb, depth = 1 / 1.5, 2.0, 4 / 3, 40.0
    expected = (1 / (depth - z0) - 1 / (depth + z0 + 2 * zb)) / (4 * math.pi * d)
    got = float(diffusion_axis(medium, depth, 1e6, 1.0)) - math.exp(-depth) / math.pi
    assert got == pytest.approx(expected, rel=1e-6)
