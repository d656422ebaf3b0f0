"""Photon Monte Carlo of the laser-in-tank experiment: the custom Dr.Jit engine.

>>> from mspsf.mc import simulate, TankResult, TallyGrid  # doctest: +SKIP

``simulate(tank, photons, seed, tallies=..., max_angle=..., backend=None, progress=True)`` runs the
walk (see :mod:`mspsf.mc.engine`) and returns a :class:`TankResult`; tallies are named in
:data:`TALLY_NAMES`, binned by a :class:`TallyGrid`. Importing this package does not import Dr.Jit;
:func:`simulate` does, after :mod:`mspsf` has pointed it at a usable libLLVM.

``simulate(..., engine="mitsuba")`` runs the independent reference instead: a light tracer on
Mitsuba 3's scene objects (:mod:`mspsf.mc.mitsuba_ref`), with the same tallies and result type.
"""

from mspsf.mc.engine import DEFAULT_MAX_EVENTS, DEFAULT_ROULETTE, TruncationWarning, simulate
from mspsf.mc.result import Fluence, TallyNotComputed, TankResult
from mspsf.mc.tallies import DEFAULT_TALLIES, FACES, TALLY_NAMES, TallyGrid

__all__ = [
    "DEFAULT_MAX_EVENTS",
    "DEFAULT_ROULETTE",
    "DEFAULT_TALLIES",
    "FACES",
    "TALLY_NAMES",
    "Fluence",
    "TallyGrid",
    "TallyNotComputed",
    "TankResult",
    "TruncationWarning",
    "simulate",
]
