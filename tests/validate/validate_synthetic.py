"""Synthetic data with known parameters for the validate tests (written from the formulas, not the code).

Profiles are bin averages (as Monte Carlo tallies are): the exact integral of the density over each
bin divided by the bin width, from the normal CDF.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

GAUSS_FWHM = 2.0 * np.sqrt(2.0 * np.log(2.0))  # 2.35482


def centres(half_span: float, dz: float) -> np.ndarray:
    """Bin centres covering [-half_span, half_span] with width dz (an odd count, one centred on 0)."""
    n = round(half_span / dz)
    return dz * np.arange(-n, n + 1, dtype=np.float64)


def binned_normal(z: np.ndarray, sigma: float, center: float = 0.0) -> np.ndarray:
    """Bin averages of the unit-area normal density N(center, sigma) on bins centred at z (uniform)."""
    dz = z[1] - z[0]
    cdf = stats.norm.cdf(np.concatenate([z - dz / 2, [z[-1] + dz / 2]]), loc=center, scale=sigma)
    return np.diff(cdf) / dz


def mixture(z: np.ndarray, sigma_core: float, sigma_wide: float, wide_fraction: float) -> np.ndarray:
    """Bin averages of (1 - f) N(0, sigma_core) + f N(0, sigma_wide), unit area."""
    return (1 - wide_fraction) * binned_normal(z, sigma_core) + wide_fraction * binned_normal(z, sigma_wide)


def poisson_profile(density: np.ndarray, dz: float, photons: float, rng: np.random.Generator) -> np.ndarray:
    """A tally estimate of a unit-area bin-averaged density from `photons` Poisson-distributed counts."""
    counts = rng.poisson(photons * density * dz)
    return counts / (photons * dz)


def w1_squared_raw(s, absorption: float, scattering: float, theta2: float):
    """Raw eq. 1 (the paper's section 3.2): b <theta^2> S^3 / (16 (1 + S^2 a b <theta^2> / 12)), mm^2."""
    s = np.asarray(s, dtype=np.float64)
    return scattering * theta2 * s**3 / (16.0 * (1.0 + s**2 * absorption * scattering * theta2 / 12.0))


def fwhm_curve(s, s0: float, k: float, absorption: float, scattering: float, theta2: float):
    """2.35482 sqrt(k w1^2(S - s0/b)), zero before the shift."""
    shifted = np.asarray(s, dtype=np.float64) - s0 / scattering
    out = np.zeros_like(shifted)
    pos = shifted > 0
    out[pos] = GAUSS_FWHM * np.sqrt(k * w1_squared_raw(shifted[pos], absorption, scattering, theta2))
    return out


def beam_tally(
    x: np.ndarray,
    z: np.ndarray,
    *,
    s0: float,
    k: float,
    absorption: float,
    scattering: float,
    theta2: float,
    photons_per_column: float,
    n_batches: int,
    seed: int,
    min_sigma: float = 0.05,
) -> np.ndarray:
    """Batches of a (z, x) tally whose column at x is a unit-area Gaussian of sigma^2 = k w1^2(x - s0/b).

    Before the shift the width is ``min_sigma`` (mm). Each batch is an independent Poisson estimate
    with ``photons_per_column`` counts per column. Shape (n_batches, nz, nx).
    """
    rng = np.random.default_rng(seed)
    dz = z[1] - z[0]
    shifted = x - s0 / scattering
    sigma = np.full(x.shape, min_sigma)
    pos = shifted > 0
    sigma[pos] = np.maximum(
        np.sqrt(k * w1_squared_raw(shifted[pos], absorption, scattering, theta2)), min_sigma
    )
    density = np.stack([binned_normal(z, s) for s in sigma], axis=1)
    return np.stack([poisson_profile(density, dz, photons_per_column, rng) for _ in range(n_batches)])


def beam_dataset(
    *,
    s0: float = 8.0,
    k: float = 2.0 / 3.0,
    absorption: float = 0.0003,
    scattering: float = 0.4611,
    g: float = 0.9,
    theta2: float = 0.2433,
    c_eff: float = 0.2,
    n_batches: int = 8,
    photons_per_column: float = 2e5,
    seed: int = 0,
    x_max: float = 60.0,
    dx: float = 1.0,
    z_half: float = 60.0,
    dz: float = 0.1,
    batch_dim: bool = True,
):
    """An xarray Dataset shaped like the Monte Carlo engine's output, with known parameters.

    ``slice`` and ``fluence_scattered`` hold the Gaussian beam of :func:`beam_tally`; ``fluence_uncollided``
    puts exp(-c x) into the central z bin (a pencil beam); ``axis`` decays as exp(-c_eff x) with 2 %
    multiplicative Gaussian noise per batch.
    """
    import json

    import xarray as xr

    from mspsf.scene import HenyeyGreenstein, Medium, Tank

    tank = Tank(Medium(absorption, scattering, HenyeyGreenstein(g)), length=x_max)
    x = np.arange(dx / 2, x_max, dx)
    z = centres(z_half, dz)
    params = dict(s0=s0, k=k, absorption=absorption, scattering=scattering, theta2=theta2)
    scattered = beam_tally(
        x, z, **params, photons_per_column=photons_per_column, n_batches=n_batches, seed=seed
    )
    c = absorption + scattering
    uncollided = np.zeros_like(scattered)
    uncollided[:, z.size // 2, :] = np.exp(-c * x) / dz
    rng = np.random.default_rng(seed + 1000)
    axis = np.exp(-c_eff * x) * rng.normal(1.0, 0.02, size=(n_batches, x.size))
    dims3, dims1 = ("batch", "z", "x"), ("batch", "x")
    ds = xr.Dataset(
        {
            "slice": (dims3, scattered),
            "fluence_scattered": (dims3, scattered),
            "fluence_uncollided": (dims3, uncollided),
            "axis": (dims1, axis),
        },
        coords={"x": x, "z": z},
        attrs={
            "tank": json.dumps(tank.to_dict()),
            "photons": int(photons_per_column * x.size),
            "seed": seed,
            "max_angle_deg": 5.0,
            "dx_mm": dx,
            "dz_mm": dz,
        },
    )
    return ds if batch_dim else ds.isel(batch=0)
