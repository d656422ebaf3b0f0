"""A small synthetic dataset in the Monte Carlo engine's schema, for docstring examples and downstream tests.

Its parameters are known, so analyses of it have known answers: the ``slice`` and
``fluence_scattered`` columns are unit-area Gaussians (bin-averaged) with variance
``k * w1^2(x - s0 / b)``, ``w1^2`` the raw eq. 1 ``b <theta^2> S^3 / (16 (1 + S^2 a b <theta^2> / 12))``
in mm^2 (a width of ``min_sigma`` before the shift); ``fluence_uncollided`` is ``exp(-c x)`` in the
central z bin; ``axis`` decays as ``exp(-c_eff x)``. Each batch adds independent Gaussian noise of
relative size ``noise``.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr
from scipy import special

from mspsf.scene import HenyeyGreenstein, Medium, Tank

__all__ = ["example_dataset"]


def example_dataset(
    *,
    s0: float = 8.0,
    k: float = 2.0 / 3.0,
    absorption: float = 0.0003,
    scattering: float = 0.4611,
    g: float = 0.9,
    theta2: float = 0.2433,
    c_eff: float = 0.2,
    n_batches: int = 4,
    noise: float = 0.01,
    length: float = 60.0,
    dx: float = 1.0,
    z_half: float = 60.0,
    dz: float = 0.25,
    min_sigma: float = 0.05,
    seed: int = 0,
) -> xr.Dataset:
    """A synthetic (batch, z, x) dataset with known s0 (mean free paths), k and c_eff (1/mm).

    Lengths in mm, coefficients in 1/mm; ``theta2`` = <theta^2> (0.2433 for HG g = 0.9).

    Examples
    --------
    >>> ds = example_dataset()
    >>> dict(ds.sizes), sorted(ds.data_vars)
    ({'batch': 4, 'z': 481, 'x': 60}, ['axis', 'fluence_scattered', 'fluence_uncollided', 'slice'])
    """
    tank = Tank(Medium(absorption, scattering, HenyeyGreenstein(g)), length=length)
    x = np.arange(dx / 2, length, dx)
    n = round(z_half / dz)
    z = dz * np.arange(-n, n + 1, dtype=np.float64)
    shifted = x - s0 / scattering
    sigma = np.full(x.shape, float(min_sigma))
    pos = shifted > 0
    s = shifted[pos]
    w1sq = scattering * theta2 * s**3 / (16.0 * (1.0 + s**2 * absorption * scattering * theta2 / 12.0))
    sigma[pos] = np.maximum(np.sqrt(k * w1sq), min_sigma)
    edges = np.concatenate([z - dz / 2, [z[-1] + dz / 2]])
    cdf = 0.5 * (1 + special.erf(edges[:, np.newaxis] / (np.sqrt(2.0) * sigma[np.newaxis, :])))
    clean = np.diff(cdf, axis=0) / dz  # (z, x), unit area per column
    rng = np.random.default_rng(seed)
    scattered = clean * (1 + noise * rng.normal(size=(n_batches, *clean.shape)))
    c = absorption + scattering
    uncollided = np.zeros_like(scattered)
    uncollided[:, n, :] = np.exp(-c * x) / dz
    axis = np.exp(-c_eff * x) * (1 + noise * rng.normal(size=(n_batches, x.size)))
    return xr.Dataset(
        {
            "slice": (("batch", "z", "x"), scattered, {"units": "1/mm^3"}),
            "fluence_scattered": (("batch", "z", "x"), scattered, {"units": "1/mm^2"}),
            "fluence_uncollided": (("batch", "z", "x"), uncollided, {"units": "1/mm^2"}),
            "axis": (("batch", "x"), axis, {"units": "1/mm^2"}),
        },
        coords={"x": ("x", x, {"units": "mm"}), "z": ("z", z, {"units": "mm"})},
        attrs={
            "tank": json.dumps(tank.to_dict()),
            "photons": 0,
            "seed": seed,
            "max_angle_deg": 5.0,
            "dx_mm": dx,
            "dz_mm": dz,
            "synthetic": f"s0={s0}, k={k}, c_eff={c_eff}, theta2={theta2}, noise={noise}",
        },
    )
