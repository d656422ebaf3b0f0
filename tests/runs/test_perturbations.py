"""The deliberate perturbations change what they claim to change, and nothing once they end."""

import numpy as np
import pytest

from mspsf.mc import TallyGrid, simulate
from mspsf.runs.perturbations import PERTURBATIONS, perturbed
from mspsf.scene import HenyeyGreenstein, Medium, Tank

TANK = Tank(Medium(0.0003, 0.2, HenyeyGreenstein(0.9)), length=60.0, width=100.0, height=100.0)


def _run():
    result = simulate(TANK, 20000, seed=3, tallies=("escape",), grid=TallyGrid(), progress=False)
    return result.absorbed, result.escaped["x+"]


def test_physics_perturbations_move_the_engine_and_are_undone():
    """Same seed, same photons: the unperturbed run is reproduced exactly after each perturbation.
    a x10 raises the absorbed fraction ~10x (a x 60 mm is small); g 0.89 and b +3 % lower the forward
    escape through x+ (more, wider scattering). Measured at the test's seed and five random ones
    (267585776, 559954319, 866955157, 338550307, 224275459): absorbed x8.84-8.85; x+ escape 0.430-0.437,
    with g 0.89 lower by 0.029-0.030 and with b +3 % by 0.008-0.010."""
    base = _run()
    moved = {}
    for name in ("g=0.89", "b+3%", "a*10"):
        with perturbed(name):
            moved[name] = _run()
        assert _run() == base
    assert moved["a*10"][0] > 5 * base[0]
    assert moved["g=0.89"][1] < base[1] and moved["b+3%"][1] < base[1]


def test_shared_bin_shift_moves_every_tally_coordinate_by_a_quarter_bin():
    grid = TallyGrid(dx=4.0).resolve(TANK)
    with perturbed("x+quarter-bin"):
        shifted = grid.x
    np.testing.assert_allclose(shifted - grid.x, 1.0)


def test_unknown_perturbation_is_named():
    with pytest.raises(
        ValueError, match="valid: " + ", ".join(PERTURBATIONS).replace("+", r"\+").replace("*", r"\*")
    ):
        perturbed("g=0.5")
