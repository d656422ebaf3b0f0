"""Deliberately wrong physics and a deliberate bug, to measure what the validation job can detect.

Each perturbation is a context manager that changes the code for as long as it is active:

* ``"g=0.89"``: the custom engine samples Henyey-Greenstein with g = 0.89 where the scene says 0.9;
* ``"b+3%"``: its free flights and albedo are those of a scattering coefficient 3 % above the scene's;
* ``"a*10"``: its absorption is ten times the scene's;
* ``"x+quarter-bin"``: the x coordinates of every tally (the bin centres in
  :class:`mspsf.mc.tallies.ResolvedGrid`, which both engines' results and the analysis share) are a
  quarter bin downstream of where the events were scored. The engine comparison cannot see it.

The physics perturbations act on the engine only (:class:`mspsf.mc.engine._Kernel`), not on the scene
the analysis reads, just as a bug in the engine would. Run them with a fresh store: the results carry
the unperturbed scene's content key. ``studies/detection_power.py`` runs each through
``mspsf validate`` (:mod:`mspsf.runs.verdict_studies`); ``tests/runs/test_detection_power.py`` checks
that each fails the job.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from mspsf.scene import HenyeyGreenstein

__all__ = ["PERTURBATIONS", "perturbed"]


def _kernel_medium(change: Callable[[Any], None]) -> contextlib.AbstractContextManager:
    """Patch the custom engine's kernel so that ``change(kernel)`` runs after its constructor."""
    from mspsf.mc import engine

    @contextlib.contextmanager
    def patched() -> Iterator[None]:
        original = engine._Kernel.__init__

        def init(self: Any, tank: Any, config: Any) -> None:
            original(self, tank, config)
            change(self)

        engine._Kernel.__init__ = init
        try:
            yield
        finally:
            engine._Kernel.__init__ = original

    return patched()


def _coefficients(kernel: Any, absorption_factor: float = 1.0, scattering_factor: float = 1.0) -> None:
    medium = kernel.tank.medium
    a, b = medium.absorption * absorption_factor, medium.scattering * scattering_factor
    kernel.c_major = a + b
    kernel.albedo = b / (a + b)


def _phase(kernel: Any) -> None:
    kernel.phase = HenyeyGreenstein(0.89)


@contextlib.contextmanager
def _x_shifted() -> Iterator[None]:
    from mspsf.mc.tallies import ResolvedGrid

    original = ResolvedGrid.x
    ResolvedGrid.x = property(lambda grid: (np.arange(grid.nx) + 0.75) * grid.dx)
    try:
        yield
    finally:
        ResolvedGrid.x = original


PERTURBATIONS: dict[str, Callable[[], contextlib.AbstractContextManager]] = {
    "g=0.89": lambda: _kernel_medium(_phase),
    "b+3%": lambda: _kernel_medium(lambda k: _coefficients(k, scattering_factor=1.03)),
    "a*10": lambda: _kernel_medium(lambda k: _coefficients(k, absorption_factor=10.0)),
    "x+quarter-bin": _x_shifted,
}
"""Name -> a new context manager that applies the perturbation."""


def perturbed(name: str) -> contextlib.AbstractContextManager:
    """The context manager of perturbation ``name`` (one of :data:`PERTURBATIONS`)."""
    if name not in PERTURBATIONS:
        raise ValueError(f"perturbation = {name!r} is unknown; valid: {', '.join(PERTURBATIONS)}")
    return PERTURBATIONS[name]()
