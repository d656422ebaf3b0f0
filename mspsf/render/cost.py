"""What ``mspsf render`` will cost, estimated from its options before any work (see :mod:`mspsf.job_budget`).

The model was measured on the project's 2-core machine (LLVM backend, ``mspsf render cloud`` at 64^2 to
4096^2 pixels, 1-16 spp, light volumes of 64^3-256^3 voxels, while two other jobs ran), to within a
factor of about 2:

- wall time: :data:`STARTUP_S` + :data:`SECONDS_PER_GRID_VOXEL` per density voxel +
  :data:`SECONDS_PER_LIGHT_VOXEL` per light-volume voxel + :data:`DIFFUSE_SOLVE_S` (the multiple
  scattering's diffuse field) + :data:`SECONDS_PER_SAMPLE` per camera sample + :data:`SECONDS_PER_PIXEL`
  for writing the images (:func:`render_estimate`); with ``--compare`` the two volpath references (full
  and two events) at their scene's cost per sample (:data:`VOLPATH_SECONDS_PER_SAMPLE`), unless cached
  (:func:`volpath_estimate`);
- peak memory: :data:`BASE_BYTES` + per light voxel, density voxel, pixel and camera sample
  (:data:`BYTES_PER`); volpath renders in passes and adds little.
"""

from __future__ import annotations

from mspsf.job_budget import JobEstimate

__all__ = ["VOLPATH_SECONDS_PER_SAMPLE", "render_estimate", "volpath_estimate"]

STARTUP_S = 5.0
"""Imports and kernel compilation, s (4-6 s measured at 64x64)."""
SECONDS_PER_GRID_VOXEL = 1.0e-6
"""Building the scene's density grid, s per voxel (18 s more at 256^3 than at 64^3)."""
SECONDS_PER_LIGHT_VOXEL = 2.0e-7
"""Algorithm 1's light volume, s per voxel (3.2 s at 256^3)."""
DIFFUSE_SOLVE_S = {"room": 2.5, "haze": 1.5, "spot": 4.0, "cloud": 9.0, "plume": 1.0, "enclosure": 3.0}
"""The diffuse light's discrete-ordinates solve on its 32^3 grid at the default 128 directions and split
order, per scene, s (measured with the machine loaded: 2.1, 1.3, 3.6, 8.7, 0.85, 2.4 s; at 64
directions and order 2 the largest was 2.5 s); unknown scenes take the largest."""
SECONDS_PER_SAMPLE = 5.0e-6
"""A camera sample through single and multiple scattering, s (4.9-5.2 us, cloud at 2048^2 x 4 and x 16)."""
SECONDS_PER_PIXEL = 2.0e-6
"""Writing the EXR and PNG images, s per pixel (35 s at 4096^2)."""
BASE_BYTES = 0.45e9
"""Peak memory of a small render (0.45-0.47 GB at 64^2-512^2)."""
BYTES_PER = {"light voxel": 80.0, "grid voxel": 12.0, "pixel": 76.0, "sample": 15.0}
"""Peak memory per light-volume voxel (1.77 GB at 256^3), density voxel, pixel and camera sample (1.52
GB at 2048^2 x 16, 1.73 GB at 4096^2 x 1, 0.77 GB at 2048^2 x 4), bytes."""
VOLPATH_SECONDS_PER_SAMPLE = {
    "room": 2.1e-7, "haze": 2.3e-7, "spot": 7.1e-7, "cloud": 6.4e-6, "plume": 5.4e-7, "enclosure": 1.2e-6,
}  # fmt: skip
"""A volpath sample per pixel and pixel in each scene, s (``mspsf render-report --width 64 --ref-spp
512``: both references, full and ``max_depth = 2``, 4 x 512 spp each at 64x64, load average 2.5-3.4:
room 3.5 s, haze 3.9, spot 11.9, cloud 107, plume 9.0, enclosure 20.3; the earlier values, from
32x32 x 64 spp x 2 batches, were 3-30x higher: fixed costs per render dominated them)."""


def render_estimate(
    scene: str, pixels: int, spp: int, *, light_voxels: int, grid_voxels: int, multiple: bool = True
) -> JobEstimate:
    """The estimated wall time and peak memory of rendering ``scene`` at ``pixels`` pixels and ``spp``
    camera samples each, on a light volume of ``light_voxels`` and a density grid of ``grid_voxels``
    voxels (the multiple scattering's diffuse solve where ``multiple``)."""
    samples = pixels * spp
    seconds = (
        STARTUP_S
        + SECONDS_PER_GRID_VOXEL * grid_voxels
        + SECONDS_PER_LIGHT_VOXEL * light_voxels
        + (DIFFUSE_SOLVE_S.get(scene, max(DIFFUSE_SOLVE_S.values())) if multiple else 0.0)
        + SECONDS_PER_SAMPLE * samples
        + SECONDS_PER_PIXEL * pixels
    )
    memory = BASE_BYTES + sum(
        BYTES_PER[kind] * count
        for kind, count in (("light voxel", light_voxels), ("grid voxel", grid_voxels), ("pixel", pixels),
                            ("sample", samples))
    )  # fmt: skip
    return JobEstimate(f"render {scene}: {pixels:,} pixels x {spp} spp", seconds, memory)


def volpath_estimate(scene: str, pixels: int, spp: int) -> JobEstimate:
    """The estimated wall time of ``spp`` volpath samples per pixel at ``pixels`` pixels of ``scene``
    (memory: volpath renders in passes)."""
    per_sample = VOLPATH_SECONDS_PER_SAMPLE.get(scene, max(VOLPATH_SECONDS_PER_SAMPLE.values()))
    return JobEstimate(f"volpath references of {scene}: {spp} spp to render", per_sample * spp * pixels)
