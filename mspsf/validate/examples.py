"""A small synthetic dataset in the Monte Carlo engine's schema, for docstring examples and downstream tests.

Its parameters are known, so analyses of it have known answers: the ``slice`` and
``fluence_scattered`` columns are unit-area Gaussians (bin-averaged) with variance
``k * w1^2(x - s0 / b)``, ``w1^2`` the raw eq. 1 ``b <theta^2> S^3 / (16 (1 + S^2 a b <theta^2> / 12))``
in mm^2 (a width of :data:`MIN_SIGMA` before the shift); ``fluence_uncollided`` is ``exp(-c x)`` in the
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


ABSORPTION, SCATTERING, G = 0.0003, 0.4611, 0.9
"""The example's medium (1/mm; HG g): the paper's densest."""
THETA2 = 0.2433
"""<theta^2> of HG g = 0.9 (the exact eq. 2 moment)."""
LENGTH, DX, Z_HALF, DZ = 60.0, 1.0, 60.0, 0.25
"""Its tank length, x bin, lateral half-range and z bin (mm)."""
MIN_SIGMA = 0.05
"""The profiles' width before the shift (mm)."""


def example_dataset(
    *,
    s0: float = 8.0,
    k: float = 2.0 / 3.0,
    c_eff: float = 0.2,
    n_batches: int = 4,
    noise: float = 0.01,
    seed: int = 0,
) -> xr.Dataset:
    """A synthetic (batch, z, x) dataset with known s0 (mean free paths), k and c_eff (1/mm), in the
    medium and on the grid of the module's constants (lengths in mm, coefficients in 1/mm).

    Examples
    --------
    >>> ds = example_dataset()
    >>> dict(ds.sizes), sorted(ds.data_vars)
    ({'batch': 4, 'z': 481, 'x': 60}, ['axis', 'fluence_scattered', 'fluence_uncollided', 'slice'])
    """
    tank = Tank(Medium(ABSORPTION, SCATTERING, HenyeyGreenstein(G)), length=LENGTH)
    x = np.arange(DX / 2, LENGTH, DX)
    n = round(Z_HALF / DZ)
    z = DZ * np.arange(-n, n + 1, dtype=np.float64)
    shifted = x - s0 / SCATTERING
    sigma = np.full(x.shape, float(MIN_SIGMA))
    pos = shifted > 0
    s = shifted[pos]
    w1sq = SCATTERING * THETA2 * s**3 / (16.0 * (1.0 + s**2 * ABSORPTION * SCATTERING * THETA2 / 12.0))
    sigma[pos] = np.maximum(np.sqrt(k * w1sq), MIN_SIGMA)
    edges = np.concatenate([z - DZ / 2, [z[-1] + DZ / 2]])
    cdf = 0.5 * (1 + special.erf(edges[:, np.newaxis] / (np.sqrt(2.0) * sigma[np.newaxis, :])))
    clean = np.diff(cdf, axis=0) / DZ  # (z, x), unit area per column
    rng = np.random.default_rng(seed)
    scattered = clean * (1 + noise * rng.normal(size=(n_batches, *clean.shape)))
    c = ABSORPTION + SCATTERING
    uncollided = np.zeros_like(scattered)
    uncollided[:, n, :] = np.exp(-c * x) / DZ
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
            "dx_mm": DX,
            "dz_mm": DZ,
            "synthetic": f"s0={s0}, k={k}, c_eff={c_eff}, theta2={THETA2}, noise={noise}",
        },
    )
