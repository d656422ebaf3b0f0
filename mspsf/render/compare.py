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
- mean relative bias: ``sum (x - r) / sum r`` with its standard error ``sqrt(sum e^2) / sum r``;
- the noise-corrected relative RMSE's own standard error (:func:`rmse_standard_error`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["image_metrics", "resolved_rmse", "rmse_standard_error", "rmse_text"]


def _used_pixels(
    image: np.ndarray, reference: np.ndarray, stderr: np.ndarray | None, mask: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The image, reference and reference error (zero if None) at the pixels ``mask`` keeps (all if None)."""
    r = np.asarray(reference, dtype=np.float64)
    e = np.zeros_like(r) if stderr is None else np.asarray(stderr, dtype=np.float64)
    m = np.ones(r.shape, bool) if mask is None else np.asarray(mask, bool)
    return np.asarray(image, dtype=np.float64)[m], r[m], e[m]


def image_metrics(
    image: np.ndarray, reference: np.ndarray, stderr: np.ndarray | None = None, mask: np.ndarray | None = None
) -> dict[str, float]:
    """Relative RMSE (raw and noise-corrected) and mean relative bias (with its error) of ``image``."""
    x, r, e = _used_pixels(image, reference, stderr, mask)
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


def rmse_standard_error(
    image: np.ndarray, reference: np.ndarray, stderr: np.ndarray, batches: int, mask: np.ndarray | None = None
) -> float:
    """One standard error (dimensionless) of :func:`image_metrics`'s noise-corrected relative RMSE when
    ``stderr`` is the standard error of a mean of ``batches`` Gaussian batches per pixel. With ``d`` the
    image's true difference and ``e`` the reference's error, ``S = sum (x - r)^2`` has variance
    ``sum 4 d^2 e^2 + 2 e^4`` and the noise ``sum e^2`` estimated from the batches ``sum 2 e^4 /
    (batches - 1)``; ``e^4`` is estimated by ``stderr^4 (B - 1) / (B + 1)`` and ``d^2 e^2`` by
    ``(x - r)^2 stderr^2 - e^4`` (both unbiased), and the sum propagated through ``sqrt((S - sum e^2) /
    sum r^2)``. NaN where the RMSE is unresolved."""
    if batches < 2:
        raise ValueError(f"batches = {batches}; valid: >= 2")
    x, r, e = _used_pixels(image, reference, stderr, mask)
    e2 = e * e
    d2 = (x - r) ** 2
    corrected = float(np.sum(d2 - e2))
    if corrected <= 0:
        return float("nan")
    e4 = e2 * e2 * (batches - 1) / (batches + 1)
    var = float(np.sum(4 * (d2 * e2 - e4) + 2 * e4 * (1 + 1 / (batches - 1))))
    return float(np.sqrt(max(var, 0.0)) / (2 * np.sqrt(corrected * np.sum(r * r))))
