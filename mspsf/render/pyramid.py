"""Algorithm 1's light pyramid: blur, then 2x tent downsample, the cumulative width per level.

Level 0 is the attenuated light volume itself (cumulative width 0). Level k is level k-1 blurred
with a Gaussian of standard deviation ``sigma_k`` (scipy, sampled kernel truncated at 4 sigma) and
then downsampled by 2 with the cell-centred tent filter ``[1, 3, 3, 1] / 8`` per axis (the linear
B-spline of a 2x coarser grid; its variance is 0.75 fine voxels^2). Widths add in quadrature, so

    W_k^2 = W_{k-1}^2 + (sigma_k^2 + 0.75) h_{k-1}^2,    h_k = 2^k h_0,

and ``sigma_k = 1.5`` voxels (``sigma^2 + 0.75 = 3``) gives ``W_k = h_0 sqrt(4^k - 1)``, within 13 % of the
level's voxel size ``h_k`` (exactly so for k = 1: sqrt(3) h_0) and closer above. The widths are stored per
level in ``widths`` and are what the lookup uses; a test blurs a delta and measures the second moment.
Levels stop at the first one whose width reaches ``max_width`` (the largest width the scene can
produce) or when the grid is one voxel on every axis. Odd axes are padded by replicating the edge.
Edges are treated as extended ("nearest") by both filters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

__all__ = ["BLUR_SIGMA", "TENT", "TENT_VARIANCE", "LightPyramid", "build_pyramid"]

BLUR_SIGMA = 1.5
"""Gaussian std per level in voxels of the finer level: with the tent's 0.75 it doubles the width."""
TENT = np.array([1.0, 3.0, 3.0, 1.0]) / 8.0
TENT_VARIANCE = 0.75  # sum w (x - 0)^2 over x = -1.5, -0.5, 0.5, 1.5


@dataclass(frozen=True)
class LightPyramid:
    """The levels (float32, cell-centred over the same origin), their voxel sizes and Gaussian widths (mm)."""

    levels: tuple[np.ndarray, ...]
    h: tuple[float, ...]
    widths: tuple[float, ...]

    @property
    def nbytes(self) -> int:
        return sum(level.nbytes for level in self.levels)


def _downsample(volume: np.ndarray) -> np.ndarray:
    out = volume
    for axis in range(3):
        if out.shape[axis] % 2:
            edge = np.take(out, [-1], axis=axis)
            out = np.concatenate([out, edge], axis=axis)
        if out.shape[axis] == 1:
            continue
        # correlate1d with a 4-tap kernel reads in[i-2..i+1]; output i = 2j + 1 reads 2j-1..2j+2
        out = ndimage.correlate1d(out, TENT, axis=axis, mode="nearest")
        out = np.take(out, np.arange(1, out.shape[axis], 2), axis=axis)
    return out


def build_pyramid(volume: np.ndarray, h0: float, max_width: float, max_levels: int = 16) -> LightPyramid:
    """Build the pyramid of ``volume`` (voxel size ``h0`` mm) up to width ``max_width`` (mm).

    Examples
    --------
    >>> p = build_pyramid(np.ones((8, 8, 8)), 1.0, 3.0)
    >>> [round(w, 3) for w in p.widths], [lv.shape for lv in p.levels]  # h0 sqrt(4^k - 1)
    ([0.0, 1.732, 3.873], [(8, 8, 8), (4, 4, 4), (2, 2, 2)])
    """
    levels = [np.asarray(volume, dtype=np.float32)]
    hs, widths = [float(h0)], [0.0]
    while widths[-1] < max_width and max(levels[-1].shape) > 1 and len(levels) < max_levels:
        prev = levels[-1].astype(np.float64)
        sigma = [BLUR_SIGMA if n > 1 else 0.0 for n in prev.shape]
        blurred = ndimage.gaussian_filter(prev, sigma, mode="nearest", truncate=4.0)
        levels.append(_downsample(blurred).astype(np.float32))
        hprev = hs[-1]
        widths.append(float(np.sqrt(widths[-1] ** 2 + (BLUR_SIGMA**2 + TENT_VARIANCE) * hprev**2)))
        hs.append(2.0 * hprev)
    return LightPyramid(tuple(levels), tuple(hs), tuple(widths))
