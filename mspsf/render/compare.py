"""Image metrics against a noisy reference, with the reference's own noise taken out.

All functions take linear images (H x W) and an optional mask of pixels to use (e.g. excluding the
pixels that see a light directly). Definitions, with ``r`` the reference mean, ``e`` its per-pixel
standard error and the sums over the used pixels:

- relative RMSE: ``sqrt(max(sum (x - r)^2 - sum e^2, 0) / sum r^2)``: the reference noise is subtracted
  in quadrature (``E (x - r)^2 = (x - r_true)^2 + e^2``), the raw value is also returned; where the
  difference is not larger than the reference noise the corrected value is 0 and ``rel_rmse_resolved``
  False (:func:`rmse_text` then says "unresolved", not 0);
- mean relative bias: ``sum (x - r) / sum r`` with its standard error ``sqrt(sum e^2) / sum r``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["image_metrics", "rmse_text"]


def image_metrics(
    image: np.ndarray, reference: np.ndarray, stderr: np.ndarray | None = None, mask: np.ndarray | None = None
) -> dict[str, float]:
    """Relative RMSE (raw and noise-corrected) and mean relative bias (with its error) of ``image``."""
    x = np.asarray(image, dtype=np.float64)
    r = np.asarray(reference, dtype=np.float64)
    e = np.zeros_like(r) if stderr is None else np.asarray(stderr, dtype=np.float64)
    m = np.ones(r.shape, bool) if mask is None else np.asarray(mask, bool)
    x, r, e = x[m], r[m], e[m]
    norm = float(np.sum(r * r))
    total = float(np.sum(r))
    sq = float(np.sum((x - r) ** 2))
    noise = float(np.sum(e * e))
    if norm <= 0 or total == 0:
        nan = float("nan")
        return {"rel_rmse": nan, "rel_rmse_raw": nan, "rel_rmse_resolved": False, "rel_bias": nan,
                "rel_bias_err": nan, "ref_noise_rmse": nan}  # fmt: skip
    return {
        "rel_rmse": float(np.sqrt(max(sq - noise, 0.0) / norm)),
        "rel_rmse_resolved": sq > noise,
        "rel_rmse_raw": float(np.sqrt(sq / norm)),
        "rel_bias": float(np.sum(x - r) / total),
        "rel_bias_err": float(np.sqrt(noise) / abs(total)),
        "ref_noise_rmse": float(np.sqrt(noise / norm)),
    }


def rmse_text(metrics: dict, digits: int = 3) -> str:
    """The noise-corrected relative RMSE of :func:`image_metrics` as text; "unresolved (< noise)" where
    the difference is not larger than the reference's own noise (the clipped 0 is no match)."""
    if metrics.get("rel_rmse_resolved", True):
        return f"{metrics['rel_rmse']:.{digits}f}"
    return f"unresolved (< {metrics['ref_noise_rmse']:.{digits}f}, the reference noise)"
