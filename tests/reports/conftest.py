"""A made-up analysis dataset with the variables and dimensions of the one :mod:`mspsf.runs.validation`
stores (no simulation): smooth shapes with the measured scales of a quick-default run (c_eff / c 0.90,
0.51, 0.33, 0.30 at b = 0.05, 0.1, 0.2, 0.4611 /mm) and images with known standard errors."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

B = np.array([0.05, 0.1, 0.2, 0.4611])
C_EFF_OVER_C = np.array([0.90, 0.51, 0.33, 0.30])
FIG1_B = np.array([0.01, 0.05, 0.1, 0.2, 0.4611])


def _image(rng, shape, spread):
    """A beam-like image (peak 1 on the axis row) and its standard error: relative error 0.1 where the
    image is above 1e-2 of its peak, 0.6 below (those pixels are not resolved)."""
    z = np.linspace(-1, 1, shape[0])[:, None]
    x = np.linspace(0.05, 1, shape[1])[None, :]
    image = np.exp(-0.5 * (z / (spread * x)) ** 2) * (1 + 0.01 * rng.standard_normal(shape))
    return image, np.where(image > 1e-2, 0.1, 0.6) * image


@pytest.fixture(scope="module")
def analysis() -> xr.Dataset:
    rng = np.random.default_rng(7)
    x = np.linspace(6.0, 174.0, 15)
    z = np.arange(-150.0, 151.0, 1.0)
    axis_x = np.arange(2.0, 184.0, 4.0)
    c = B + 0.0003
    width = 0.3 * np.outer(B, x) ** 1.5 * 10  # FWHM-like curves, mm
    data = {}
    for name in ("fwhm", "fwhm_scattered", "fwhm_radial_slice", "fwhm_radial_fluence"):
        data[name] = (("b", "x"), width)
        data[f"{name}_low"] = (("b", "x"), width - 0.5 * width - 2.0)  # reaches below 0 at small x
        data[f"{name}_high"] = (("b", "x"), width + 0.5 * width + 2.0)
    data["model_fwhm_shifted"] = (("b", "x"), 0.8 * width)
    data["model_fwhm_unshifted"] = (("b", "x"), 1.2 * width)
    sigma = np.array([5.0, 20.0, 40.0, 60.0])
    data["profile"] = (("b", "z"), np.exp(-0.5 * (z[None, :] / sigma[:, None]) ** 2))
    data["profile_distance"] = ("b", np.full(B.size, 120.0))
    data["profile_model_sigma"] = ("b", 0.8 * sigma)
    data["axis"] = (("b", "axis_x"), np.exp(-np.outer(C_EFF_OVER_C * c, axis_x - axis_x[0])))
    data["extinction"] = ("b", c)
    data["c_eff"] = ("b", C_EFF_OVER_C * c)
    photons = np.array([1.25e6, 2.5e6, 5e6])
    error = 0.1 * np.sqrt(photons[0] / photons) * np.ones((B.size, 4, 3, 3))
    data["convergence_rel_error"] = (("b", "statistic", "distance", "photons"), error)
    reference = np.stack([width, 1.02 * width])
    data["reference_fwhm"] = (("engine", "b", "x"), reference)
    data["reference_fwhm_low"] = (("engine", "b", "x"), reference - 30.0)  # below 0 mm near the entry
    data["reference_fwhm_high"] = (("engine", "b", "x"), reference + 30.0)
    slices = [_image(rng, (201, 46), s) for s in (0.05, 0.1, 0.2, 0.3)]
    data["slice_image"] = (("b", "z_image", "x_image"), np.array([s[0] for s in slices]) * 1e-2)
    data["slice_image_stderr"] = (("b", "z_image", "x_image"), np.array([s[1] for s in slices]) * 1e-2)
    views = 1e-5 * np.array([_image(rng, (100, 92), s)[0] for s in (0.02, 0.3, 0.5, 0.7, 0.9)])
    batches = views[:, None] * (1 + 0.1 * rng.standard_normal((views.shape[0], 8, *views.shape[1:])))
    batches[0] = 0.0
    batches[0, 0] = 8 * views[0]  # b = 0.01: all light in one batch, unresolved in any block
    data["fig1_side_view"] = (("fig1_b", "view_z", "view_x"), batches.mean(axis=1))
    view_dims = ("fig1_b", "view_batch", "view_z", "view_x")
    data["fig1_side_view_batches"] = (view_dims, batches.astype(np.float32))
    data["volpath_strip_renders"] = (
        ("volpath_render", "strip_z", "strip_x"),
        5e-6 * (1 + 0.3 * rng.standard_normal((16, 3, 10))),
    )
    data["tracer_strip_batches"] = (
        ("tracer_batch", "strip_z", "strip_x"),
        5e-6 * (1 + 0.05 * rng.standard_normal((8, 3, 10))),
    )
    data["volpath_total_ratio"], data["volpath_total_ratio_low"], data["volpath_total_ratio_high"] = (
        0.97,
        0.9,
        1.04,
    )
    for name, replicates in (
        ("volpath_strip", "volpath_strip_renders"),
        ("tracer_strip", "tracer_strip_batches"),
    ):
        data[name] = (("strip_z", "strip_x"), data[replicates][1].mean(axis=0))
    ds = xr.Dataset(
        data,
        coords={
            "b": B, "x": x, "z": z, "axis_x": axis_x, "fig1_b": FIG1_B,
            "view_x": np.arange(1.0, 184.0, 2.0), "view_z": np.arange(-99.0, 100.0, 2.0),
            "x_image": axis_x, "z_image": np.arange(-100.0, 101.0, 1.0), "strip_x": 4.0 * np.arange(10) + 2.0,
            "distance": [60.0, 120.0, 180.0], "statistic": ["fwhm_core", "rms_radius", "r50", "r90"],
            "photons": photons, "engine": ["custom", "mitsuba"],
        },
        attrs={"max_angle_deg": 5.0},
    )  # fmt: skip
    ds["slice_image"].attrs["units"] = "1/mm^3 per photon"
    ds["fig1_side_view"].attrs["units"] = "1/(mm^2 sr)"
    return ds
