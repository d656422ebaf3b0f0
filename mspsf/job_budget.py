"""A job's cost estimated from its inputs before it starts, said in one line, refused beyond a limit.

Every subcommand that can run long (``mc``, ``validate``, ``sweep``, ``render``) builds a
:class:`JobEstimate` from its options and calls :func:`announce` before any work: the estimate is
printed on one line (standard error) and a job beyond :data:`TIME_LIMIT_S` or beyond
:data:`MEMORY_FRACTION` of the machine's physical memory is refused (:class:`JobTooLarge`, a
``ValueError``: one line, exit status 2) unless the user gave ``--yes``.

The Monte Carlo's cost model (:func:`mc_seconds`) was measured on the project's 2-core machine (LLVM
backend); it is an estimate to within a factor of about 2-3, enough to tell seconds from days.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass

from mspsf.scene import Tank

__all__ = [
    "MEMORY_FRACTION",
    "TIME_LIMIT_S",
    "JobEstimate",
    "JobTooLarge",
    "add_yes_argument",
    "announce",
    "duration_text",
    "mc_seconds",
    "physical_memory_bytes",
    "refuse_if_too_large",
]

TIME_LIMIT_S = 900.0
"""The longest estimated wall time, s, a job starts without ``--yes``: 15 min, so that with estimates good
to a factor of 2-3 nothing longer than about 45 min starts unconfirmed (the main job is estimated at
about 2.5 min on the 2-core machine and takes 1.5 min unloaded)."""
SILENT_BELOW_S = 10.0
"""A job estimated shorter than this, s, starts without a word."""
MEMORY_FRACTION = 0.8
"""The largest estimated peak memory, as a fraction of physical memory, a job starts without ``--yes``."""

MC_STARTUP_S = 0.5
"""Seconds a Monte Carlo run costs beside its photons (the kernel compiled once per shape, the store
writes): 17 s over the quick default's 34 runs measured (it has 22 since the filters share the main run)."""
SECONDS_PER_PHOTON = {"custom": 1.0e-7, "mitsuba": 2.0e-6}
"""Fixed cost per photon, s (launch, tallies of the uncollided light), per engine; measured with
``mspsf mc -n 4e6`` at b = 0.05 / 0.4611 / 2 /mm (custom) and ``-n 4e5`` at b = 0.2 (mitsuba)."""
SECONDS_PER_EVENT = {"custom": 5.0e-9, "mitsuba": 6.0e-8}
"""Cost per scattering event, s, per engine: custom 200 M events/s (the quick default's main runs with
every tally; its runs of the slice alone 350-420 M/s), mitsuba about 20 M/s; measured 2026-12-24 at
load 1.5 on this 2-core machine (the earlier 50 M and 3.5 M/s were measured under load and made the
quick default's estimate 9 min against 1.5 min)."""
EVENTS_PER_OPTICAL_DEPTH = 2.5
"""Scattering events per photon per unit of the tank's optical depth b L: 1.8 at b L = 9, 2.3 at 37,
2.45 at 85 and 2.5 at 368 measured (HG g = 0.9, the 1000 mm tank); photons wander laterally."""


class JobTooLarge(ValueError):
    """A job estimated beyond the time or memory limit, started without ``--yes``."""


@dataclass(frozen=True)
class JobEstimate:
    """What a job will cost: ``seconds`` of wall time and ``memory_bytes`` of peak memory (0: not
    estimated), for the work named by ``what`` (e.g. ``"mc: 1e+06 photons at b = 0.2 /mm"``)."""

    what: str
    seconds: float
    memory_bytes: float = 0.0

    def __add__(self, other: JobEstimate) -> JobEstimate:
        return JobEstimate(
            f"{self.what}; {other.what}",
            self.seconds + other.seconds,
            max(self.memory_bytes, other.memory_bytes),
        )

    def text(self) -> str:
        """``"about 3 min, 1.2 GB"`` (the memory only where estimated)."""
        memory = f", {self.memory_bytes / 1e9:.3g} GB of memory" if self.memory_bytes > 0 else ""
        return f"about {duration_text(self.seconds)}{memory}"


def duration_text(seconds: float) -> str:
    """A duration in the largest unit that keeps it readable: ``"40 s"``, ``"12 min"``, ``"3.2 h"``,
    ``"21 days"``."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.0f} days"


def physical_memory_bytes() -> float:
    """The machine's physical memory, bytes."""
    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def mc_seconds(tank: Tank, photons: float, engine: str = "custom") -> float:
    """Estimated wall time, s, of ``photons`` photons through ``tank`` on ``engine`` (this 2-core
    machine, LLVM backend): :data:`MC_STARTUP_S`, a fixed cost per photon and one per event, the
    events per photon :data:`EVENTS_PER_OPTICAL_DEPTH` times the tank's optical depth b L (the density
    grid's mean where there is one)."""
    if engine not in SECONDS_PER_EVENT:
        raise ValueError(f"engine = {engine!r} is not valid; valid: {', '.join(SECONDS_PER_EVENT)}")
    depth = tank.medium.scattering * tank.length
    if tank.density is not None:
        depth *= float(tank.density.values.mean())
    events = 1.0 + EVENTS_PER_OPTICAL_DEPTH * depth
    return MC_STARTUP_S + photons * (SECONDS_PER_PHOTON[engine] + events * SECONDS_PER_EVENT[engine])


def add_yes_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--yes``: start the job even when its estimate is beyond the time or memory limit."""
    parser.add_argument(
        "--yes",
        action="store_true",
        help=f"start even when the estimated time exceeds {duration_text(TIME_LIMIT_S)} or the memory "
        f"{MEMORY_FRACTION * 100:.0f}%% of this machine's",  # %% : argparse formats help with %
    )


def refuse_if_too_large(estimate: JobEstimate, *, go_on: bool) -> None:
    """Raise :class:`JobTooLarge` (its message the estimate's line) when ``estimate`` exceeds
    :data:`TIME_LIMIT_S` or :data:`MEMORY_FRACTION` of physical memory and ``go_on`` is false; print
    nothing (for a part of a job that must be refused before the work that completes its estimate)."""
    memory_limit = MEMORY_FRACTION * physical_memory_bytes()
    over = []
    if estimate.seconds > TIME_LIMIT_S:
        over.append(f"the {duration_text(TIME_LIMIT_S)} time limit")
    if estimate.memory_bytes > memory_limit:
        over.append(f"{memory_limit / 1e9:.3g} GB ({MEMORY_FRACTION:.0%} of this machine's memory)")
    if over and not go_on:
        raise JobTooLarge(
            f"{_line(estimate)} is beyond {' and '.join(over)}; nothing has run. Give --yes to start it"
        )


def announce(estimate: JobEstimate, *, go_on: bool) -> None:
    """Print the estimate on one line (standard error; silent under :data:`SILENT_BELOW_S`); raise
    :class:`JobTooLarge` when it exceeds :data:`TIME_LIMIT_S` or :data:`MEMORY_FRACTION` of physical
    memory and ``go_on`` is false (:func:`refuse_if_too_large`)."""
    refuse_if_too_large(estimate, go_on=go_on)
    if estimate.seconds >= SILENT_BELOW_S:
        print(f"mspsf: {_line(estimate)}", file=sys.stderr, flush=True)


def _line(estimate: JobEstimate) -> str:
    return f"estimate: {estimate.text()} ({estimate.what})"
