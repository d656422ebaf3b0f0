"""The sweep file: which media, tanks and photon counts a parameter sweep runs, read from TOML.

A sweep file names the parameters that stay fixed, and either a ``[grid]`` (every combination of the
listed values; one result dimension per swept parameter) or a list of ``[[points]]`` (one result
dimension ``point``). Lengths in mm, coefficients in 1/mm, angles in degrees::

    name = "b_g"              # label of the output folder (default: the file name)
    seed = 1                  # base seed; batch i of every point uses seed * 1000003 + i
    batches = 4               # seed batches per point (>= 2, for the jackknife intervals); one task each
    max_angle = 5.0           # slice direction filter in degrees; 0 for none
    engine = "custom"         # Monte Carlo engine: "custom" (Dr.Jit) or "mitsuba" (the light tracer)
    distances = [60.0, 120.0, 180.0]   # mm: where the model's FWHM error is reported

    [fixed]                   # every parameter not swept (these are the defaults)
    a = 0.0003                # absorption, 1/mm
    b = 0.2                   # scattering, 1/mm
    g = 0.9                   # Henyey-Greenstein mean cosine
    phase = "hg"              # "hg" or "isotropic" (g is then ignored)
    length = 184.0            # tank, mm
    width = 1000.0
    height = 1000.0
    photons = 1e6             # per point, split evenly over the batches

    [grid]                    # or [[points]] tables, e.g. {b = 0.1, g = 0.9}
    b = [0.01, 0.1, 1.0]
    g = [0.5, 0.9]

    [tally]                   # bins (mm), as in the validation run
    dx = 4.0
    dz = 1.0
    dy = 4.0

    [analysis]
    fwhm_error_floor = 0.03   # model error added to each FWHM's error in the s0/k fit
    transport = false         # also solve the transport equation per point (about 10-15 s each)

:func:`load_sweep` checks the file's structure and types (an unknown key, a value of the wrong type,
a repeated axis value raise ``ValueError`` naming the key, its value and what is valid). Whether a
*point* is physically valid (``g`` in (-1, 1), ``b > 0``, photons >= batches, bins that fit the tank)
is checked per point by the scene's own constructors: an invalid point is reported with its error and
the rest of the sweep runs.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import numbers
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mspsf import cli_checks
from mspsf.runs.mc_batches import RunSpec

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["PARAMETERS", "SweepPoint", "SweepSpec", "load_sweep", "parse_sweep"]

PARAMETERS: dict[str, tuple[Any, str, str]] = {
    "b": (0.2, "1/mm", "scattering coefficient"),
    "g": (0.9, "1", "Henyey-Greenstein mean cosine"),
    "a": (0.0003, "1/mm", "absorption coefficient"),
    "phase": ("hg", "", "phase function ('hg' or 'isotropic')"),
    "length": (184.0, "mm", "tank length along the beam"),
    "width": (1000.0, "mm", "tank width (y)"),
    "height": (1000.0, "mm", "tank height (z)"),
    "photons": (1_000_000, "1", "photons per point"),
}
"""Sweepable parameters in result-dimension order: name -> (default, unit, description)."""

PHASES = ("hg", "isotropic")
TALLY_TALLIES = ("slice", "fluence", "axis", "escape")
ENGINES = ("custom", "mitsuba")
TOP_KEYS = (
    "name",
    "engine",
    "seed",
    "batches",
    "max_angle",
    "distances",
    "fixed",
    "grid",
    "points",
    "tally",
    "analysis",
)
TALLY_KEYS = {"dx": 4.0, "dz": 1.0, "dy": 4.0, "axis_radius": 1.0}
ANALYSIS_KEYS = {"fwhm_error_floor": 0.03, "transport": False}
RETIRED_KEYS = {
    ("analysis", "n_resamples"): "the intervals are the delete-one jackknife over the seed batches, which "
    "draws no resamples"
}
"""Keys earlier sweep files had, with why they went: such a file fails with this, not as a typo."""


def _where(context: str, key: str) -> str:
    return f"{context}.{key}" if context else key


def _number(context: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(float(value)):
        raise ValueError(f"{_where(context, key)} = {value!r} is not valid; expected a finite number")
    return float(value)


def _integer(context: str, key: str, value: Any, low: int) -> int:
    valid = f"an integer >= {low} (an integral float such as 1e6 is accepted)"
    number = _number(context, key, value) if not isinstance(value, bool) else math.nan
    if not math.isfinite(number) or number != math.floor(number) or number < low:
        raise ValueError(f"{_where(context, key)} = {value!r} is not valid; expected {valid}")
    return int(number)


def _parameter(context: str, key: str, value: Any) -> Any:
    """Type check of one parameter value; ranges are checked per point (see the module docstring)."""
    if key == "phase":
        if value not in PHASES:
            raise ValueError(f"{_where(context, key)} = {value!r} is not valid; valid: {', '.join(PHASES)}")
        return str(value)
    if key == "photons":
        return _integer(context, key, value, 1)
    return _number(context, key, value)


def _check_keys(context: str, table: Any, valid: tuple[str, ...] | dict[str, Any]) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise ValueError(f"{context} = {table!r} is not valid; expected a table")
    unknown = sorted(set(table) - set(valid))
    for key in unknown:
        if (context, key) in RETIRED_KEYS:
            why = RETIRED_KEYS[context, key]
            raise ValueError(f"{context}.{key} is no longer an option: {why}; remove it")
    if unknown:
        where = f" of [{context}]" if context else ""
        raise ValueError(
            f"{_where(context, unknown[0])} is not a known key; valid keys{where}: {', '.join(valid)}"
        )
    return table


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep: its position (``index`` into the result's dimensions) and parameters."""

    index: tuple[int, ...]
    params: dict[str, Any]

    def label(self) -> str:
        return ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in self.params.items())


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """A validated sweep file (see the module docstring). Build it with :func:`load_sweep`."""

    name: str
    seed: int
    batches: int
    max_angle: float | None
    distances: tuple[float, ...]
    fixed: dict[str, Any]
    grid: dict[str, tuple[Any, ...]] | None = None
    points_list: tuple[dict[str, Any], ...] | None = None
    tally: dict[str, float] = field(default_factory=lambda: dict(TALLY_KEYS))
    analysis: dict[str, Any] = field(default_factory=lambda: dict(ANALYSIS_KEYS))
    engine: str = "custom"
    text: str = ""

    @property
    def dims(self) -> tuple[str, ...]:
        """The result's point dimensions: the swept parameters (grid) or ``("point",)`` (list)."""
        return tuple(self.grid) if self.grid is not None else ("point",)

    @property
    def shape(self) -> tuple[int, ...]:
        if self.grid is not None:
            return tuple(len(v) for v in self.grid.values())
        return (len(self.points_list or ()),)

    @property
    def swept(self) -> tuple[str, ...]:
        """The parameters that vary between points."""
        if self.grid is not None:
            return tuple(self.grid)
        names = {k for p in self.points_list or () for k in p}
        return tuple(k for k in PARAMETERS if k in names)

    def points(self) -> list[SweepPoint]:
        """Every point, in C order of the result's dimensions."""
        if self.grid is not None:
            out = []
            for index in itertools.product(*(range(len(v)) for v in self.grid.values())):
                params = dict(self.fixed)
                params.update({k: v[i] for (k, v), i in zip(self.grid.items(), index, strict=True)})
                out.append(SweepPoint(index, _ordered(params)))
            return out
        return [SweepPoint((i,), _ordered({**self.fixed, **p})) for i, p in enumerate(self.points_list or ())]

    def run_spec(self, point: SweepPoint) -> RunSpec:
        """The Monte Carlo run of ``point``; raises ValueError (naming the parameter) if it is invalid."""
        from mspsf.mc import TallyGrid
        from mspsf.scene import HenyeyGreenstein, Isotropic, Medium, Tank

        p = point.params
        cli_checks.count(p["photons"], "photons")
        if not p["b"] > 0:
            raise ValueError(f"b = {p['b']!r} is not valid; the sweep's fits need b > 0 1/mm")
        phase = Isotropic() if p["phase"] == "isotropic" else HenyeyGreenstein(p["g"])
        tank = Tank(Medium(p["a"], p["b"], phase), length=p["length"], width=p["width"], height=p["height"])
        grid = TallyGrid(**self.tally)
        grid.resolve(tank)  # a bin that does not fit this tank is this point's error
        return RunSpec(
            tank, p["photons"], self.batches, self.seed, TALLY_TALLIES, self.max_angle, grid, self.engine
        )

    def invalid_points(self) -> list[tuple[SweepPoint, str]]:
        """The points whose parameters are invalid, with the error message each one gets."""
        out = []
        for point in self.points():
            try:
                self.run_spec(point)
            except ValueError as error:
                out.append((point, str(error)))
        return out

    def to_dict(self) -> dict[str, Any]:
        """Everything that determines the sweep's results (not its name or source text)."""
        data = dataclasses.asdict(self)
        data.pop("text")
        data.pop("name")
        return data


def _ordered(params: dict[str, Any]) -> dict[str, Any]:
    return {k: params[k] for k in PARAMETERS}


def parse_sweep(text: str, name: str = "sweep") -> SweepSpec:
    """A :class:`SweepSpec` from the TOML ``text`` of a sweep file (``name``: default label)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"sweep file is not valid TOML: {error}") from None
    _check_keys("", data, TOP_KEYS)
    label = data.get("name", name)
    if not isinstance(label, str) or not label or any(c in label for c in "/\\"):
        raise ValueError(f"name = {label!r} is not valid; expected a non-empty string without slashes")
    engine = data.get("engine", "custom")
    if engine not in ENGINES:
        raise ValueError(f"engine = {engine!r} is not valid; valid: {', '.join(ENGINES)}")
    seed = _integer("", "seed", data.get("seed", 1), 0)
    batches = _integer("", "batches", data.get("batches", 4), 2)
    angle = _number("", "max_angle", data.get("max_angle", 5.0))
    if not 0 <= angle <= 180:
        raise ValueError(f"max_angle = {angle!r} is not valid; valid range: 0 (no filter) to 180 degrees")
    distances_raw = data.get("distances", [60.0, 120.0, 180.0])
    if not isinstance(distances_raw, list) or not distances_raw:
        raise ValueError(f"distances = {distances_raw!r} is not valid; expected a non-empty list of mm")
    distances = tuple(_number("", "distances", d) for d in distances_raw)
    if any(d <= 0 for d in distances) or len(set(distances)) != len(distances):
        raise ValueError(f"distances = {distances_raw!r} is not valid; expected distinct values > 0 mm")

    fixed = {k: v[0] for k, v in PARAMETERS.items()}
    for key, value in _check_keys("fixed", data.get("fixed", {}), tuple(PARAMETERS)).items():
        fixed[key] = _parameter("fixed", key, value)

    if ("grid" in data) == ("points" in data):
        raise ValueError("the sweep file needs exactly one of [grid] (a table of value lists) or [[points]]")
    grid = None
    points_list = None
    if "grid" in data:
        table = _check_keys("grid", data["grid"], tuple(PARAMETERS))
        if not table:
            raise ValueError("grid is empty; list the values of at least one of: " + ", ".join(PARAMETERS))
        grid = {}
        for key in PARAMETERS:  # canonical dimension order
            if key not in table:
                continue
            values = table[key]
            if not isinstance(values, list) or not values:
                raise ValueError(f"grid.{key} = {values!r} is not valid; expected a non-empty list of values")
            checked = tuple(_parameter("grid", key, v) for v in values)
            if len(set(checked)) != len(checked):
                raise ValueError(f"grid.{key} = {values!r} repeats a value; expected distinct values")
            grid[key] = checked
    else:
        raw = data["points"]
        if not isinstance(raw, list) or not raw:
            raise ValueError(f"points = {raw!r} is not valid; expected a non-empty array of tables")
        points_list = tuple(
            {
                k: _parameter(f"points[{i}]", k, v)
                for k, v in _check_keys(f"points[{i}]", p, tuple(PARAMETERS)).items()
            }
            for i, p in enumerate(raw)
        )

    tally = dict(TALLY_KEYS)
    for key, value in _check_keys("tally", data.get("tally", {}), TALLY_KEYS).items():
        tally[key] = _number("tally", key, value)
        if tally[key] <= 0:
            raise ValueError(f"tally.{key} = {value!r} is not valid; expected > 0 mm")
    analysis = dict(ANALYSIS_KEYS)
    table = _check_keys("analysis", data.get("analysis", {}), ANALYSIS_KEYS)
    if "fwhm_error_floor" in table:
        floor = _number("analysis", "fwhm_error_floor", table["fwhm_error_floor"])
        if not 0 <= floor < 1:
            raise ValueError(
                f"analysis.fwhm_error_floor = {floor!r} is not valid; valid range: 0 <= floor < 1"
            )
        analysis["fwhm_error_floor"] = floor
    if "transport" in table:
        if not isinstance(table["transport"], bool):
            raise ValueError(
                f"analysis.transport = {table['transport']!r} is not valid; expected true or false"
            )
        analysis["transport"] = table["transport"]
    return SweepSpec(
        name=label,
        seed=seed,
        batches=batches,
        max_angle=None if angle == 0 else angle,
        distances=distances,
        fixed=fixed,
        grid=grid,
        points_list=points_list,
        tally=tally,
        analysis=analysis,
        engine=engine,
        text=text,
    )


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and check the sweep file at ``path`` (TOML; see the module docstring for its keys).

    >>> spec = parse_sweep('batches = 2\\n[grid]\\nb = [0.1, 0.2]\\ng = [0.5, 0.9]')
    >>> spec.dims, spec.shape, spec.points()[1].params["g"]
    (('b', 'g'), (2, 2), 0.9)
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise ValueError(f"sweep file {str(path)!r} cannot be read: {error.strerror}") from None
    return parse_sweep(text, name=path.stem)
