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


def _claim(claim: str, b: float, paper: float, estimate, definition: str, **where) -> dict:
    """A claim row as :func:`mspsf.runs.claims.claims_rows` makes it (its keys and verdict)."""
    from mspsf.runs.claims import verdict

    return {
        "claim": claim, "b [1/mm]": b, **where, "paper": paper, "measured": estimate.value,
        "low": estimate.low, "high": estimate.high, "verdict": verdict(estimate, paper),
        "definition": definition,
    }  # fmt: skip


@pytest.fixture(scope="module")
def claim_rows() -> list[dict]:
    """Claim rows shaped like a quick-default run's (values typed from one, the 18:22 run of 2026-12-21):
    b = 0.05 without s0/k (its fit range is empty), a default and an alternative row per claim and b,
    c_eff / c of the densest medium over two fit ranges, the model FWHM at two distances with one NaN."""
    from mspsf.validate import Estimate

    empty = Estimate.failed("fit range [200, 174] mm is empty (distances end before 10 mfp)")
    default, slab = "radial estimator, core FWHM (default)", "slab |y| < 2 mm, naive FWHM"
    fits = {  # b: (s0, k) of the default estimator
        0.05: (empty, empty),
        0.1: (Estimate(6.234, 6.151, 6.317), Estimate(0.431, 0.403, 0.459)),
        0.2: (Estimate(7.121, 7.029, 7.212), Estimate(0.7075, 0.6871, 0.7279)),
        0.4611: (Estimate(6.170, 6.048, 6.292), Estimate(0.438, 0.4289, 0.447)),
    }
    rows = []
    for b, (s0, k) in fits.items():
        rows.append(_claim("s0 = 8 mean free paths", b, 8.0, s0, default))
        rows.append(_claim("s0 = 8 mean free paths", b, 8.0, Estimate(8.59, -2.23, 19.41), slab))
        rows.append(_claim("k = 2/3", b, 2 / 3, k, default))
        rows.append(_claim("k = 2/3", b, 2 / 3, Estimate(0.0003, -183.6, 183.6), slab))
    ceff = "c_eff / c about 0.45 (densest medium)"
    rows.append(_claim(ceff, 0.4611, 0.45, Estimate(0.3009, 0.3003, 0.3014), "3 to 23 mfp (default)",
                       **{"fit from [mm]": 6.5, "fit to [mm]": 49.8}))  # fmt: skip
    rows.append(_claim(ceff, 0.4611, 0.45, Estimate(0.4373, 0.4368, 0.4379), "first decade, 2-10 mm",
                       **{"fit from [mm]": 2.0, "fit to [mm]": 10.0}))  # fmt: skip
    fwhm = "model FWHM (eq. 1 x 2/3, shifted 8/b)"
    for b in fits:
        no_fwhm = Estimate.failed("core window holds 3 bins")
        rows.append(_claim(fwhm, b, 0.0, no_fwhm, default, **{"x [mm]": 60.0}))
        rows.append(_claim(fwhm, b, 75.58, Estimate(90.56, 89.23, 91.90), default, **{"x [mm]": 120.0}))
        rows.append(_claim(fwhm, b, 75.58, Estimate(68.9, 15.2, 122.6), slab, **{"x [mm]": 120.0}))
    return rows


@pytest.fixture(scope="module")
def report_summary(claim_rows) -> dict:
    """A summary as :mod:`mspsf.runs.validate_job` writes it, with the claim rows above and one section
    of details."""
    from mspsf.runs.validate_job import claims_sections

    details = {"title": "Details table", "text": "more", "columns": ["a"], "rows": [{"a": 1.0}]}
    return {
        "run_id": "test-run",
        "code_version": "0",
        "created": "2026-12-21T12:00:00",
        "config": {"absorption": 0.0003, "g": 0.9, "batches": 8},
        "passed": True,
        "verdict": "PASS: 123 of 123 checked quantities as the reference run",
        "pass_meaning": "A pass means ...",
        "failures": [],
        "claims": claim_rows,
        "sections": [*claims_sections(claim_rows), details],
    }
