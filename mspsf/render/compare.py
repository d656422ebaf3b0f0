"""Image metrics against a noisy reference, with the reference's own noise taken out.

All functions take linear images (H x W) and an optional mask of pixels to use (e.g. excluding the
pixels that see a light directly). Definitions, with ``r`` the reference mean, ``e`` its per-pixel
standard error and the sums over the used pixels:

- relative RMSE: ``sqrt(max(sum (x - r)^2 - sum e^2, 0) / sum r^2)``: the reference noise is subtracted
  in quadrature (``E (x - r)^2 = (x - r_true)^2 + e^2``), the raw value is also returned; where the
  difference is not larger than the reference noise the error is unresolved: ``rel_rmse`` is NaN (not 0,
  which any bound would read as perfect), ``rel_rmse_resolved`` False and ``rel_rmse_bound`` the
  reference noise it is below (:func:`rmse_text` then says "unresolved (< bound)"; a check that needs the
  number must fail or ask for a less noisy reference: :func:`resolved_rmse`);
- mean relative bias: ``sum (x - r) / sum r`` with its standard error ``sqrt(sum e^2) / sum r``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["image_metrics", "resolved_rmse", "rmse_text"]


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
        return {"rel_rmse": nan, "rel_rmse_raw": nan, "rel_rmse_resolved": False, "rel_rmse_bound": nan,
                "rel_bias": nan, "rel_bias_err": nan, "ref_noise_rmse": nan}  # fmt: skip
    resolved = sq > noise
    return {
        "rel_rmse": float(np.sqrt((sq - noise) / norm)) if resolved else float("nan"),
        "rel_rmse_resolved": resolved,
        "rel_rmse_bound": float("nan") if resolved else float(np.sqrt(noise / norm)),
        "rel_rmse_raw": float(np.sqrt(sq / norm)),
        "rel_bias": float(np.sum(x - r) / total),
        "rel_bias_err": float(np.sqrt(noise) / abs(total)),
        "ref_noise_rmse": float(np.sqrt(noise / norm)),
    }


def rmse_text(metrics: dict, digits: int = 3) -> str:
    """The noise-corrected relative RMSE of :func:`image_metrics` as text; "unresolved (< noise)" where
    the difference is not larger than the reference's own noise (no value: it is no match)."""
    if metrics.get("rel_rmse_resolved", True):
        return f"{metrics['rel_rmse']:.{digits}f}"
    return f"unresolved (< {metrics['ref_noise_rmse']:.{digits}f}, the reference noise)"


def resolved_rmse(metrics: dict, what: str = "image") -> float:
    """The noise-corrected relative RMSE of :func:`image_metrics`, for a check that needs the number; a
    ValueError where it is unresolved (below the reference noise: a less noisy reference is needed)."""
    if not metrics.get("rel_rmse_resolved", True) or not np.isfinite(metrics["rel_rmse"]):
        raise ValueError(
            f"{what}: relative RMSE {rmse_text(metrics)}; valid: a resolved value (render the reference with "
            "more samples)"
        )
    return float(metrics["rel_rmse"])
