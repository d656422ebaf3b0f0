"""Writing images: linear float EXR through Mitsuba's Bitmap, tone-mapped PNG previews."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["tonemap", "write_exr", "write_png"]


def write_exr(path: str | Path, image: np.ndarray) -> Path:
    """Write a linear float image (H x W) as a single-channel EXR with ``mitsuba.Bitmap``."""
    from mspsf.render.mitsuba_ref import _mi

    mi = _mi()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = np.ascontiguousarray(np.asarray(image, dtype=np.float32)[..., None])
    mi.Bitmap(data, mi.Bitmap.PixelFormat.Y).write(str(path))
    return path


def tonemap(image: np.ndarray, exposure: float | None = None) -> np.ndarray:
    """8-bit sRGB-like preview: ``x / (1 + x)`` after scaling the 99th percentile to 1, gamma 2.2.

    ``exposure`` (a factor) overrides the percentile scaling, so several images can share one.
    """
    image = np.nan_to_num(np.asarray(image, dtype=np.float64), nan=0.0, posinf=0.0, neginf=0.0)
    if exposure is None:
        top = np.percentile(image, 99.0)
        exposure = 1.0 / top if top > 0 else 1.0
    x = np.clip(image * exposure, 0.0, None)
    y = (x / (1.0 + x)) * 2.0  # 1 -> 1
    return (np.clip(y, 0.0, 1.0) ** (1 / 2.2) * 255.0 + 0.5).astype(np.uint8)


def write_png(path: str | Path, image: np.ndarray, exposure: float | None = None) -> Path:
    """Write the :func:`tonemap` preview of a linear image (H x W) as a grey PNG (matplotlib)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    plt.imsave(path, tonemap(image, exposure), cmap="gray", vmin=0, vmax=255)
    return path
