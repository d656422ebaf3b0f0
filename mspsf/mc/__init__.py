"""Photon Monte Carlo of the laser-in-tank experiment: two independent engines behind one call.

>>> from mspsf.mc import simulate, TankResult, TallyGrid  # doctest: +SKIP

``simulate(tank, photons, seed, tallies=..., max_angle=..., backend=None, progress=True,
engine="custom")`` returns a :class:`TankResult`; tallies are named in :data:`TALLY_NAMES`, binned by
a :class:`TallyGrid`. ``engine="custom"`` runs the Dr.Jit walk of :mod:`mspsf.mc.engine`,
``engine="mitsuba"`` the independent light tracer on Mitsuba 3's scene objects
(:mod:`mspsf.mc.mitsuba_ref`); both check their arguments with :mod:`mspsf.mc.run_args` and fill the
same result container. Importing this package does not import Dr.Jit or Mitsuba; :func:`simulate`
does, after :mod:`mspsf` has pointed Dr.Jit at a usable libLLVM.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

from mspsf.mc.result import Fluence, TallyNotComputed, TankResult
from mspsf.mc.run_args import (
    DEFAULT_MAX_EVENTS,
    DEFAULT_ROULETTE,
    TruncationWarning,
    check_filter_angles,
    check_run_arguments,
)
from mspsf.mc.tallies import DEFAULT_TALLIES, FACES, TALLY_NAMES, TallyGrid
from mspsf.scene import Tank

__all__ = [
    "DEFAULT_MAX_EVENTS",
    "DEFAULT_ROULETTE",
    "DEFAULT_TALLIES",
    "ENGINES",
    "FACES",
    "TALLY_NAMES",
    "Fluence",
    "TallyGrid",
    "TallyNotComputed",
    "TankResult",
    "TruncationWarning",
    "simulate",
]

ENGINES = ("custom", "mitsuba")
"""The engines :func:`simulate` can run."""


def simulate(
    tank: Tank,
    photons: int | float,
    seed: int,
    tallies: Iterable[str] | None = None,
    max_angle: float | None = 5.0,
    backend: str | None = None,
    progress: bool = True,
    *,
    grid: TallyGrid | None = None,
    max_events: int = DEFAULT_MAX_EVENTS,
    roulette: float = DEFAULT_ROULETTE,
    batch_size: int | None = None,
    lanes: int | None = None,
    engine: str = "custom",
    filter_angles: Iterable[float | None] = (),
) -> TankResult:
    """Shine ``photons`` photons into ``tank`` and return the requested tallies as a TankResult.

    Parameters
    ----------
    tank : Tank
        The scene (lengths in mm, coefficients in 1/mm); with a density grid the medium is
        simulated exactly by delta tracking.
    photons : int
        Number of photons launched (>= 1; an integral float such as ``1e6`` is accepted).
    seed : int
        Non-negative integer; the same seed on the same backend and engine gives bit-identical
        tallies. Batch ``i`` uses keys hashed from ``(seed, i)``.
    tallies : collection of str, optional
        Names from :data:`TALLY_NAMES` (see :class:`TankResult`); default :data:`DEFAULT_TALLIES`. A
        run computes only these. The radial tallies need a homogeneous tank and the custom engine.
        Event and truncation counts are always recorded.
    max_angle : float or None
        The ``slice`` and radial event tallies keep a scattering event only when the photon arrived
        with a direction within this angle (degrees, 0 < max_angle <= 180) of +x; None keeps every event.
    filter_angles : collection of float or None
        The ``slice_filters`` tally's half-angles (degrees, as ``max_angle``): the ``slice`` tally
        once per angle, from the same photons (custom engine only). Given exactly when that tally is.
    backend : {"llvm", "cuda"} or None
        Dr.Jit backend; None: ``$MSPSF_BACKEND``, else ``"llvm"``.
    progress : bool
        Show a tqdm bar over batches.
    grid : TallyGrid, optional
        Bin sizes and extents (mm); default ``TallyGrid()``.
    max_events : int
        Guard: a photon is stopped after this many scattering events and counted as truncated.
    roulette : float
        Russian-roulette weight (0 <= roulette < 1; 0 disables roulette).
    batch_size : int, optional
        Photons per kernel launch (custom engine: at most 2**24, default 2**22; Mitsuba: at most
        2**24, default 2**20).
    lanes : int, optional
        Custom engine only: photons walked concurrently.
    engine : {"custom", "mitsuba"}
        Which engine walks the photons.

    Raises
    ------
    ValueError
        For any invalid argument, before any kernel runs.
    mspsf.backend.BackendUnavailable
        When the requested Dr.Jit backend cannot run here.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine = {engine!r} is not valid; valid: {', '.join(map(repr, ENGINES))}")
    if engine == "mitsuba" and lanes is not None:
        raise ValueError(f"lanes = {lanes!r} does not apply to engine='mitsuba' (one photon per lane)")
    from mspsf.mc.engine import DEFAULT_BATCH, MAX_BATCH
    from mspsf.mc.mitsuba_ref import DEFAULT_MITSUBA_BATCH

    default_batch = DEFAULT_BATCH if engine == "custom" else DEFAULT_MITSUBA_BATCH
    args = check_run_arguments(
        tank,
        photons,
        seed,
        tallies,
        max_angle,
        grid,
        max_events,
        roulette,
        default_batch if batch_size is None else batch_size,
        max_batch=MAX_BATCH,
    )
    args = dataclasses.replace(args, filter_angles=check_filter_angles(args.tallies, filter_angles))
    if engine == "custom":
        from mspsf.mc.engine import run_custom

        return run_custom(args, backend, progress, lanes)
    from mspsf.mc.mitsuba_ref import run_mitsuba

    return run_mitsuba(args, backend, progress)
