"""What both Monte Carlo engines check before any kernel runs: the run's arguments, validated.

Pure Python (no Dr.Jit, no Mitsuba). :func:`check_run_arguments` turns the user's arguments into a
:class:`RunArguments` or raises ValueError naming the parameter, its value and the valid range; each
engine adds only what is its own (lanes for the custom engine, the Mitsuba variant). Lengths in mm.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from mspsf.mc.tallies import ResolvedGrid, TallyGrid, parse_tallies
from mspsf.scene import Tank, check_finite_nonnegative

__all__ = [
    "DEFAULT_MAX_EVENTS",
    "DEFAULT_ROULETTE",
    "RunArguments",
    "TruncationWarning",
    "check_filter_angles",
    "check_int",
    "check_run_arguments",
]

DEFAULT_MAX_EVENTS = 100_000
"""Scattering events after which a photon is stopped and counted as truncated. The densest
validation medium (b = 0.4611 /mm, HG g = 0.9, 184 mm tank) needs about 210 events per photon on
average and under 5000 for the longest of 10^6 photons."""

DEFAULT_ROULETTE = 1e-2
"""Weight below which Russian roulette is played (0 disables roulette)."""


class TruncationWarning(UserWarning):
    """Some photons hit the ``max_events`` guard; the result reports how many and their weight."""


@dataclass(frozen=True)
class RunArguments:
    """The validated arguments of one run: the tank, counts, seed, tallies, filter and guards."""

    tank: Tank
    photons: int
    seed: int
    tallies: frozenset[str]
    max_angle: float | None
    grid: ResolvedGrid
    max_events: int
    roulette: float
    batch_size: int
    filter_angles: tuple[float | None, ...] = ()

    @property
    def cos_max(self) -> float | None:
        """Cosine of the direction filter's half-angle (None: no filter)."""
        return _cosine(self.max_angle)

    @property
    def filter_cosines(self) -> tuple[float | None, ...]:
        """Cosines of the ``slice_filters`` tally's half-angles (None: no filter)."""
        return tuple(_cosine(angle) for angle in self.filter_angles)


def _cosine(angle: float | None) -> float | None:
    return None if angle is None else math.cos(math.radians(angle))


def check_int(name: str, value: Any, low: int, high: int) -> int:
    """``value`` as an int, or ValueError unless it is an integer in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not low <= int(value) <= high:
        raise ValueError(f"{name} = {value!r} is not valid; valid range: an integer {low} to {high}")
    return int(value)


def _check_photons(photons: Any) -> int:
    valid = "a positive integer (an integral float such as 1e6 is accepted)"
    if isinstance(photons, bool) or not isinstance(photons, numbers.Real):
        raise ValueError(f"photons = {photons!r} is not a number; valid: {valid}")
    value = float(photons)
    if not math.isfinite(value) or value != math.floor(value):
        raise ValueError(f"photons = {photons!r} is not an integer; valid: {valid}")
    if value <= 0:
        raise ValueError(f"photons = {photons!r} is not positive; valid: {valid}")
    return int(photons)


def _check_seed(seed: Any) -> int:
    valid = "an integer with 0 <= seed < 2**63"
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
        raise ValueError(f"seed = {seed!r} is not an integer; valid: {valid}")
    if not 0 <= int(seed) < 2**63:
        raise ValueError(f"seed = {seed!r} is out of range; valid: {valid}")
    return int(seed)


def _check_max_angle(max_angle: Any, name: str = "max_angle") -> float | None:
    if max_angle is None:
        return None
    valid = f"0 < {name} <= 180 degrees, or None for no direction filter"
    try:
        value = float(max_angle)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {max_angle!r} is not a number; valid: {valid}") from None
    if not (math.isfinite(value) and 0 < value <= 180):
        raise ValueError(f"{name} = {max_angle!r} degrees is out of range; valid: {valid}")
    return value


def check_filter_angles(tallies: frozenset[str], filter_angles: Any) -> tuple[float | None, ...]:
    """The ``slice_filters`` tally's half-angles (degrees; None: no filter), each checked as
    ``max_angle``; ValueError unless they are given exactly when that tally is requested."""
    if isinstance(filter_angles, (str, bytes)) or not isinstance(filter_angles, Iterable):
        raise ValueError(f"filter_angles = {filter_angles!r} is not a collection of angles (degrees)")
    checked = (_check_max_angle(angle, "filter_angles entry") for angle in filter_angles)
    angles = tuple(None if angle == 180 else angle for angle in checked)  # 180 degrees keeps every event
    if ("slice_filters" in tallies) != bool(angles):
        raise ValueError(
            f"filter_angles = {filter_angles!r} with tallies {sorted(tallies)}: the 'slice_filters' tally "
            "needs at least one filter angle, and filter angles need that tally"
        )
    if len(set(angles)) != len(angles):
        raise ValueError(f"filter_angles = {filter_angles!r} repeats an angle")
    return angles


def check_run_arguments(
    tank: Any,
    photons: Any,
    seed: Any,
    tallies: Iterable[str] | str | None,
    max_angle: Any,
    grid: Any,
    max_events: Any,
    roulette: Any,
    batch_size: Any,
    *,
    max_batch: int,
) -> RunArguments:
    """Validate a run's arguments (see :func:`mspsf.mc.simulate`); ValueError names what is wrong."""
    if not isinstance(tank, Tank):
        raise ValueError(f"tank = {tank!r} is not a mspsf.scene.Tank")
    grid = TallyGrid() if grid is None else grid
    if not isinstance(grid, TallyGrid):
        raise ValueError(f"grid = {grid!r} is not a mspsf.mc.TallyGrid")
    roulette = check_finite_nonnegative("roulette", roulette)
    if roulette >= 1:
        raise ValueError(f"roulette = {roulette!r} is not valid; valid range: 0 <= roulette < 1 (0: off)")
    return RunArguments(
        tank=tank,
        photons=_check_photons(photons),
        seed=_check_seed(seed),
        tallies=parse_tallies(tallies),
        max_angle=_check_max_angle(max_angle),
        grid=grid.resolve(tank),
        max_events=check_int("max_events", max_events, 1, 2**31 - 1),
        roulette=roulette,
        batch_size=check_int("batch_size", batch_size, 1, max_batch),
    )
