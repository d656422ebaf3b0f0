"""Widths (mm) of one radial profile: rms and encircled-power radii, smooth and naive FWHM, conditioning.

Input: ``r_edges`` (mm, ``(nr + 1,)``, from 0, strictly increasing) and ``density`` (``(nr,)``), the
bin-average density per unit volume (any unit), read as constant within each bin; the laser-plane profile
at offset ``z`` is ``density(r = |z|)``, its FWHM ``2 r_half``. A width is an
:class:`~mspsf.validate.estimate.Estimate`, NaN with a reason when it cannot be measured (never raised);
bad shapes or arguments raise ValueError. Methods, bias and coverage: docs/radial_widths.md.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial
from numpy.typing import ArrayLike, NDArray
from scipy import optimize

from mspsf.validate.estimate import Estimate
from mspsf.validate.jackknife import jackknife_table

__all__ = [
    "RADIAL_STATISTICS",
    "FwhmConditioning",
    "SmoothCoreFit",
    "encircled_radius",
    "fit_smooth_core",
    "fwhm_conditioning",
    "fwhm_naive",
    "fwhm_smooth",
    "laser_plane_profile",
    "radial_estimators",
    "radial_width_table",
    "second_moment_radius",
]

DEFAULT_FLOOR = 0.15
"""Outer end of the smooth fit's window: where the fitted core falls to this fraction of its peak."""
DEFAULT_DEGREE = 2
"""Degree of the polynomial in r^2 fitted to log density (1 is a Gaussian)."""
INNER_FRACTION = 0.5
"""Default inner end of the smooth fit's window, as a fraction of the fitted half-maximum radius."""
PEAK_CHANGE = 0.01
"""Relative peak change of the conditioning check (1 %)."""
_NODES, _NODE_WEIGHTS = np.polynomial.legendre.leggauss(4)
_MAX_WINDOW_ITERATIONS = 50
"""Refits with :func:`_relaxed`'s accelerated steps ..."""
_MAX_PLAIN_ITERATIONS = 400
"""... then refits with plain steps (the new window as it comes), where the accelerated ones went round
in a cycle (seen: a transport profile's fluence at b 0.01, g 0.53, 60 mm, nine steps long)."""
_WINDOW_TOLERANCE = 1e-5
"""The window's ends have settled when neither moves by more than this fraction of its outer radius."""

Statistic = Callable[[NDArray[np.float64], NDArray[np.float64]], Estimate]


def _check_edges(r_edges: ArrayLike) -> NDArray[np.float64]:
    edges = np.asarray(r_edges, dtype=np.float64)
    if edges.ndim != 1 or edges.size < 3:
        raise ValueError(f"r_edges has shape {edges.shape}; expected a 1-D array of at least 3 edges (mm)")
    if not np.all(np.isfinite(edges)):
        raise ValueError("r_edges holds non-finite values; expected finite radii in mm")
    if edges[0] != 0.0:
        raise ValueError(f"r_edges[0] = {edges[0]!r}; radial bins must start on the axis, r_edges[0] = 0")
    if np.any(np.diff(edges) <= 0):
        raise ValueError("r_edges is not strictly increasing; expected increasing radii in mm")
    return edges


def _check_profile(r_edges: ArrayLike, density: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    edges = _check_edges(r_edges)
    rho = np.asarray(density, dtype=np.float64)
    if rho.shape != (edges.size - 1,):
        raise ValueError(
            f"density has shape {rho.shape}; expected one profile of shape ({edges.size - 1},) for "
            f"{edges.size} r_edges (batches of profiles go to radial_width_table)"
        )
    return edges, rho


def _signal_problem(rho: NDArray[np.float64]) -> str:
    if not np.all(np.isfinite(rho)):
        return f"density holds {int((~np.isfinite(rho)).sum())} non-finite values of {rho.size}"
    if not np.any(rho > 0):
        return "density has no signal (all values <= 0)"
    return ""


def _bin_power(edges: NDArray[np.float64], rho: NDArray[np.float64]) -> NDArray[np.float64]:
    """Power per bin per mm along the beam: density x annulus area (density unit x mm^2)."""
    return rho * np.pi * np.diff(edges**2)


def second_moment_radius(r_edges: ArrayLike, density: ArrayLike, *, r_max: float | None = None) -> Estimate:
    """The rms radius sqrt(<r^2>) (mm) of the power within ``r_max`` (mm, in (0, last edge]; default all).

    >>> round(second_moment_radius(np.linspace(0.0, 10.0, 11), np.ones(10)).value, 4)  # disc: R / sqrt(2)
    7.0711
    """
    edges, rho = _check_profile(r_edges, density)
    if r_max is not None and not 0.0 < r_max <= edges[-1]:
        raise ValueError(f"r_max = {r_max!r} is outside the valid range 0 < r_max <= {edges[-1]:g} mm")
    problem = _signal_problem(rho)
    if problem:
        return Estimate.failed(problem)
    clipped = np.minimum(edges, edges[-1] if r_max is None else r_max)
    power = np.sum(rho * np.diff(clipped**2))
    if not power > 0:
        return Estimate.failed(f"total power within r_max is not positive ({power:g})")
    moment = 0.5 * np.sum(rho * np.diff(clipped**4)) / power
    if not moment > 0:
        return Estimate.failed(f"<r^2> is not positive ({moment:g}); negative densities dominate")
    return Estimate(math.sqrt(moment))


def encircled_radius(r_edges: ArrayLike, density: ArrayLike, fraction: float) -> Estimate:
    """The radius (mm) holding ``fraction`` (0-1) of the power within the range ``r_edges[-1]``.

    >>> round(encircled_radius(np.linspace(0.0, 10.0, 11), np.ones(10), 0.25).value, 4)  # disc: R sqrt(f)
    5.0
    """
    edges, rho = _check_profile(r_edges, density)
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"fraction = {fraction!r} is outside the valid range 0 < fraction < 1")
    problem = _signal_problem(rho)
    if problem:
        return Estimate.failed(problem)
    power = _bin_power(edges, rho)
    cumulative = np.concatenate([[0.0], np.cumsum(power)])
    total = cumulative[-1]
    if not total > 0:
        return Estimate.failed(f"total power within r = {edges[-1]:g} mm is not positive ({total:g})")
    target = fraction * total
    k = int(np.argmax(cumulative[1:] >= target))  # the first bin whose upper edge holds the target
    if not rho[k] > 0:
        return Estimate.failed(f"cumulative power reaches {fraction:g} in a bin of density <= 0 (bin {k})")
    r = math.sqrt(edges[k] ** 2 + (target - cumulative[k]) / (np.pi * rho[k]))
    return Estimate(min(r, float(edges[k + 1])))


@dataclass(frozen=True)
class SmoothCoreFit:
    """A smooth core ``peak * exp(c1 u + c2 u^2 + ...)``, ``u = r^2``, fitted to a radial profile.

    ``peak`` (density unit) the model at r = 0; ``r_half`` (mm) where it falls to ``peak / 2``;
    ``coefficients`` in mm^-2, mm^-4, ...; ``window`` (mm) the radii fitted, over ``n_bins`` bins;
    ``reason`` why the fit failed (``peak``, ``r_half`` NaN), else empty. Callable on radii (mm).
    """

    peak: float
    r_half: float
    coefficients: tuple[float, ...] = ()
    window: tuple[float, float] = (math.nan, math.nan)
    n_bins: int = 0
    reason: str = ""

    @property
    def ok(self) -> bool:
        return math.isfinite(self.r_half)

    def __call__(self, r: ArrayLike) -> NDArray[np.float64]:
        """The fitted core at radii ``r`` (mm), in the density's unit."""
        u = np.asarray(r, dtype=np.float64) ** 2
        log_ratio = sum(c * u ** (j + 1) for j, c in enumerate(self.coefficients))
        return self.peak * np.exp(log_ratio)


def _core_nll(
    theta: NDArray[np.float64],
    design: NDArray[np.float64],
    weights: NDArray[np.float64],
    counts: NDArray[np.float64],
    share: NDArray[np.float64],
) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
    """Share-weighted Poisson quasi-likelihood of ``counts`` under the bin-integrated model, and derivatives.

    ``design`` (bins, nodes, params): ``u^j`` at the quadrature nodes; ``weights`` (bins, nodes): theirs in u.
    """
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        terms = weights * np.exp(np.clip(design @ theta, -700.0, 700.0))
        mu = terms.sum(axis=1)
        d_mu = np.einsum("kq,kqj->kj", terms, design)
        ratio = counts / mu
        value = float(np.sum(share * (mu - counts * np.log(mu))))
        gradient = (share * (1.0 - ratio)) @ d_mu
        hessian = np.einsum("k,kq,kqi,kqj->ij", share * (1.0 - ratio), terms, design, design) + np.einsum(
            "k,ki,kj->ij", share * ratio / mu, d_mu, d_mu
        )
    if not (math.isfinite(value) and np.all(np.isfinite(gradient)) and np.all(np.isfinite(hessian))):
        # a trial step into a model that vanishes (or explodes) on some bin: rejected by its value
        return math.inf, np.zeros_like(theta), np.eye(theta.size)
    return value, gradient, hessian


def _fit_core_window(
    edges: NDArray[np.float64],
    rho: NDArray[np.float64],
    share: NDArray[np.float64],
    degree: int,
    start: NDArray[np.float64] | None = None,
) -> NDArray[np.float64] | str:
    """Log-model coefficients (u = r^2, mm^-2j) over the bins inside ``share``, from ``start``; or why not."""
    bins = np.flatnonzero(share > 0)
    share = share[bins]
    u_scale = edges[bins[-1] + 1] ** 2
    u_lo, u_hi = edges[bins] ** 2 / u_scale, edges[bins + 1] ** 2 / u_scale
    width = u_hi - u_lo
    nodes = 0.5 * (u_lo + u_hi)[:, None] + 0.5 * width[:, None] * _NODES[None, :]
    weights = 0.5 * width[:, None] * _NODE_WEIGHTS[None, :]
    design = nodes[:, :, None] ** np.arange(degree + 1)
    counts = rho[bins] * width
    if np.any(counts < 0):
        return f"{int((counts < 0).sum())} bins of the fit window hold a negative density"
    total = float(np.sum(share * counts))
    if not total > 0:
        return "no positive power in the fit window"
    counts = counts / total
    positive = counts > 0
    if positive.sum() < degree + 2:
        return f"fewer than {degree + 2} bins with positive density in the fit window"
    scale = u_scale ** np.arange(degree + 1)
    mid = 0.5 * (u_lo + u_hi)

    def log_polynomial_start() -> NDArray[np.float64]:
        return polynomial.polyfit(
            mid[positive],
            np.log(counts[positive] / width[positive]),
            degree,
            w=np.sqrt(share[positive] * counts[positive]),
        )

    def warm_start() -> NDArray[np.float64]:
        warm = start * scale
        warm[0] = start[0] - math.log(total)
        return warm

    # the last window's fit first, then the log-polynomial fit if that fails (made only then)
    starts = [log_polynomial_start] if start is None else [warm_start, log_polynomial_start]
    message = ""
    nll = functools.lru_cache(maxsize=1)(
        lambda key: _core_nll(np.frombuffer(key), design, weights, counts, share)
    )  # the value, gradient and Hessian of one point are asked for in two calls: computed once
    for make_start in starts:
        theta0 = make_start()
        # a trial step may overflow the model on some bin: rejected by its value, or (a start far from
        # the data) ending the try, when the next start is taken
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                result = optimize.minimize(
                    lambda t: nll(t.tobytes())[:2],
                    theta0,
                    jac=True,
                    hess=lambda t: nll(t.tobytes())[2],
                    method="trust-exact",
                    options={"gtol": 1e-9},
                )
        except (ValueError, np.linalg.LinAlgError) as error:
            message = str(error)
            continue
        # trust-exact stops with "bad approximation" once rounding limits the step: converged all the same.
        if np.all(np.isfinite(result.x)) and (result.success or np.abs(result.jac).max() < 1e-7):
            theta = result.x / scale
            theta[0] += math.log(total)
            return theta
        message = result.message
    return f"core fit did not converge ({message})"


def _window_share(edges: NDArray[np.float64], r_min: float, r_max: float) -> NDArray[np.float64]:
    """The share (0-1, in u = r^2) of each bin inside the window ``r_min <= r <= r_max`` (mm)."""
    u_lo, u_hi = edges[:-1] ** 2, edges[1:] ** 2
    inside = np.minimum(u_hi, r_max**2) - np.maximum(u_lo, r_min**2)
    return np.clip(inside / (u_hi - u_lo), 0.0, 1.0)


def _half_radius(coefficients: Sequence[float], level: float) -> float:
    """Smallest r > 0 where ``sum_j c_j r^(2j) = ln(level)``, the model decreasing up to it; else NaN."""
    coef = np.array([-math.log(level), *coefficients], dtype=np.float64)
    roots = polynomial.polyroots(coef)
    real = np.sort(roots.real[(np.abs(roots.imag) < 1e-12 * np.abs(roots).max()) & (roots.real > 0)])
    if real.size == 0:
        return math.nan
    u = float(real[0])
    if polynomial.polyval(np.linspace(0.0, u, 33)[1:], polynomial.polyder(coef)).max() >= 0:
        return math.nan
    return math.sqrt(u)


def _monotone_profile(
    edges: NDArray[np.float64], rho: NDArray[np.float64], first: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The bins from ``first`` on: centres (mm) and the area-weighted non-increasing (isotonic) fit."""
    centres = 0.5 * (edges[first:-1] + edges[first + 1 :])
    monotone = optimize.isotonic_regression(
        rho[first:], weights=np.diff(edges[first:] ** 2), increasing=False
    )
    return centres, monotone.x


def _blocks(centres: NDArray[np.float64], monotone: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """The isotonic fit as a strictly decreasing curve: one point per block, at its bins' mean radius (mm)."""
    starts = np.flatnonzero(np.r_[True, np.diff(monotone) != 0])
    ends = np.r_[starts[1:], monotone.size]
    radii = np.array([centres[a:b].mean() for a, b in zip(starts, ends, strict=True)])
    return radii, monotone[starts]


def _falls_below(curve: tuple[NDArray, NDArray], inner: float, level: float) -> float:
    """Radius (mm, >= ``inner``) where ``curve`` (:func:`_blocks`) falls to ``level``; else its last point."""
    radii, values = curve
    if level <= values[-1]:
        return float(radii[-1])
    return max(inner, float(np.interp(-level, -values, radii)))


def _relaxed(step: float, last: float) -> float:
    """A step of the window's iteration: halved on reversal, Aitken-extrapolated (<= 10x) when slow."""
    if step * last < 0:
        return 0.5 * step
    ratio = step / last if last else 0.0
    if 0.9 < ratio < 1.0:
        return step / max(1.0 - ratio, 0.1)
    return step


def _fit_core(
    edges: NDArray[np.float64], rho: NDArray[np.float64], r_min: float | None, floor: float, degree: int
) -> SmoothCoreFit:
    """The core fit of :func:`fit_smooth_core`: the window's ends refitted until they stop moving."""
    inner = edges[1] if r_min is None else r_min
    centres, monotone = _monotone_profile(edges, rho, _first_bin(edges, inner))
    curve = _blocks(centres, monotone)
    outer = _falls_below(curve, inner, floor * monotone.max())
    need = degree + 3
    theta = None
    last_step = None
    for iteration in range(_MAX_WINDOW_ITERATIONS + _MAX_PLAIN_ITERATIONS):
        share = _window_share(edges, inner, outer)
        if np.count_nonzero(share) < need:
            return SmoothCoreFit(
                math.nan,
                math.nan,
                reason=f"core window r = {inner:g}-{outer:g} mm touches {np.count_nonzero(share)} bins; "
                f"a degree-{degree} fit needs at least {need}",
            )
        fitted = _fit_core_window(edges, rho, share, degree, theta)
        if isinstance(fitted, str):
            return SmoothCoreFit(math.nan, math.nan, reason=fitted)
        theta = fitted
        r_half = _half_radius(theta[1:], 0.5)
        new_outer = _falls_below(curve, inner, floor * math.exp(theta[0]))
        new_inner = (
            inner
            if r_min is not None or not math.isfinite(r_half)
            else max(edges[1], INNER_FRACTION * r_half)
        )
        step = (new_inner - inner, new_outer - outer)
        moved = max(abs(step[0]), abs(step[1]))
        if moved <= _WINDOW_TOLERANCE * outer:
            inner, outer = new_inner, new_outer
            break
        raw = step
        if last_step is not None and iteration < _MAX_WINDOW_ITERATIONS:
            step = tuple(_relaxed(now, before) for now, before in zip(step, last_step, strict=True))
        inner, outer = inner + step[0], outer + step[1]
        last_step = raw
    else:
        return SmoothCoreFit(
            math.nan,
            math.nan,
            reason=f"core window did not settle in {_MAX_WINDOW_ITERATIONS + _MAX_PLAIN_ITERATIONS} refits",
        )
    window = (float(inner), float(outer))
    coefficients = tuple(float(c) for c in theta[1:])
    peak = float(math.exp(theta[0]))
    r_half = _half_radius(coefficients, 0.5)
    if not math.isfinite(r_half):
        reason = "fitted core does not fall monotonically to half its peak"
    elif r_half > window[1]:
        reason = f"fitted half maximum ({r_half:g} mm) lies beyond the fit window ({window[1]:g} mm)"
    else:
        reason = ""
    n_bins = int(np.count_nonzero(_window_share(edges, inner, outer)))
    return SmoothCoreFit(peak, r_half if not reason else math.nan, coefficients, window, n_bins, reason)


def _first_bin(edges: NDArray[np.float64], r_min: float) -> int:
    """Index of the first bin whose inner edge is at or beyond ``r_min`` (mm)."""
    return int(np.searchsorted(edges[:-1], r_min - 1e-12 * edges[-1]))


def fit_smooth_core(
    r_edges: ArrayLike,
    density: ArrayLike,
    *,
    r_min: float | None = None,
    floor: float = DEFAULT_FLOOR,
    degree: int = DEFAULT_DEGREE,
) -> SmoothCoreFit:
    """Fit ``log density = ln(peak) + c1 r^2 + ... + c_degree r^(2 degree)`` over the core of a profile.

    ``r_min`` (mm): inner end of the window, default ``max(r_edges[1], 0.5 r_half)`` (leaves out first
    collisions and a cusp at the axis; ``r_edges[1]`` keeps more bins where neither exists). ``floor``
    (0-0.5): the window ends where the profile falls to this fraction of the peak; ``degree`` 1-3 (1 a
    Gaussian). A failed fit has NaN ``peak`` and ``r_half`` and a reason; ValueError for bad arguments.
    """
    edges, rho = _check_profile(r_edges, density)
    if not 0.0 < floor < 0.5:
        raise ValueError(f"floor = {floor!r} is outside the valid range 0 < floor < 0.5")
    if degree not in (1, 2, 3):
        raise ValueError(f"degree = {degree!r} is not supported; valid: 1, 2, 3")
    if r_min is not None and not 0.0 <= r_min < edges[-2]:
        raise ValueError(f"r_min = {r_min!r} is outside the valid range 0 <= r_min < {edges[-2]:g} mm")
    problem = _signal_problem(rho)
    if problem:
        return SmoothCoreFit(math.nan, math.nan, reason=problem)
    return _fit_core(edges, rho, r_min, floor, degree)


def fwhm_smooth(
    r_edges: ArrayLike,
    density: ArrayLike,
    *,
    r_min: float | None = None,
    floor: float = DEFAULT_FLOOR,
    degree: int = DEFAULT_DEGREE,
) -> Estimate:
    """Laser-plane FWHM ``2 r_half`` (mm) of the core fitted by :func:`fit_smooth_core` (same arguments).

    Needs ``degree + 3`` bins in the window (sigma >= 3 bins at the defaults); NaN with a reason on a profile
    without a monotone core (a small core on a flat halo). Window and peak in ``note``; no interval.
    """
    fit = fit_smooth_core(r_edges, density, r_min=r_min, floor=floor, degree=degree)
    if not fit.ok:
        return Estimate.failed(fit.reason)
    note = (
        f"degree-{degree} core fit over r = {fit.window[0]:g}-{fit.window[1]:g} mm ({fit.n_bins} bins), "
        f"peak {fit.peak:.6g}"
    )
    return Estimate(2.0 * fit.r_half, note=note)


def fwhm_naive(r_edges: ArrayLike, density: ArrayLike) -> Estimate:
    """The naive laser-plane FWHM (mm): twice the first half-maximum crossing of the raw bins.

    Peak the largest bin, crossing interpolated between mid-radii; biased, kept for comparison.

    >>> fwhm_naive(np.linspace(0.0, 4.0, 5), np.array([4.0, 3.0, 1.0, 0.5])).value  # crossing at r = 2.0
    4.0
    """
    edges, rho = _check_profile(r_edges, density)
    problem = _signal_problem(rho)
    if problem:
        return Estimate.failed(problem)
    top = int(np.argmax(rho))
    half = rho[top] / 2.0
    below = np.flatnonzero(rho[top:] < half)
    if below.size == 0:
        return Estimate.failed(f"density does not fall below half its maximum within r = {edges[-1]:g} mm")
    j = top + int(below[0])
    mids = 0.5 * (edges[:-1] + edges[1:])
    r = mids[j - 1] + (rho[j - 1] - half) * (mids[j] - mids[j - 1]) / (rho[j - 1] - rho[j])
    return Estimate(2.0 * float(r))


@dataclass(frozen=True)
class FwhmConditioning:
    """How far the half-maximum radius moves when the peak estimate moves by ``peak_change``.

    ``shift`` (mm) the larger move for peak x (1 -+ change), inf off the range; ``shift_bins`` in widths of
    the half maximum's bin; ``r_half`` (mm), ``peak`` (density unit) as used; ``ill_conditioned`` is
    ``shift_bins > 1``; ``reason`` the report's line.
    """

    shift: float
    shift_bins: float
    r_half: float
    peak: float
    ill_conditioned: bool
    reason: str


def _monotone_crossing(mids: NDArray[np.float64], values: NDArray[np.float64], level: float) -> float:
    """Radius where a non-increasing piecewise-linear curve through (mids, values) falls to level."""
    if level > values[0] or level < values[-1]:
        return math.nan
    return float(np.interp(-level, -values, mids))


def fwhm_conditioning(
    r_edges: ArrayLike,
    density: ArrayLike,
    *,
    peak: float | None = None,
    peak_change: float = PEAK_CHANGE,
    r_min: float | None = None,
) -> FwhmConditioning:
    """Whether a FWHM of this profile is well conditioned: the half-maximum move per ``peak_change``.

    Measured on the profile's best non-increasing fit from ``r_min`` (mm, default ``r_edges[1]``).
    ``peak`` (density unit) defaults to the smooth core fit's, else the monotone fit's first value: pass
    the peak your FWHM used. Not measurable: NaNs and the reason; ValueError for bad arguments.
    """
    edges, rho = _check_profile(r_edges, density)
    if not 0.0 < peak_change < 0.5:
        raise ValueError(f"peak_change = {peak_change!r} is outside the valid range 0 < peak_change < 0.5")
    if peak is not None and not (math.isfinite(peak) and peak > 0):
        raise ValueError(f"peak = {peak!r} is not a positive finite density")
    inner = edges[1] if r_min is None else r_min
    if not 0.0 <= inner < edges[-2]:
        raise ValueError(f"r_min = {r_min!r} is outside the valid range 0 <= r_min < {edges[-2]:g} mm")
    problem = _signal_problem(rho)
    nan = math.nan
    if problem:
        return FwhmConditioning(nan, nan, nan, nan, False, f"conditioning not measured: {problem}")
    mids, monotone = _monotone_profile(edges, rho, _first_bin(edges, inner))
    if peak is None:
        core = fit_smooth_core(edges, rho)
        peak = core.peak if core.ok else float(monotone[0])
    r_half = _monotone_crossing(mids, monotone, peak / 2.0)
    if not math.isfinite(r_half):
        return FwhmConditioning(
            nan, nan, nan, peak, False, f"conditioning not measured: half of peak {peak:.4g} is not crossed"
        )
    moved = [_monotone_crossing(mids, monotone, peak * (1.0 + s * peak_change) / 2.0) for s in (-1, 1)]
    shift = max(abs(m - r_half) if math.isfinite(m) else math.inf for m in moved)
    k = min(int(np.searchsorted(edges, r_half, side="right")) - 1, rho.size - 1)
    shift_bins = shift / float(edges[k + 1] - edges[k])
    ill = shift_bins > 1.0
    verdict = (
        "ill-conditioned: the half maximum lies on a flat part of the profile" if ill else "well conditioned"
    )
    reason = (
        f"half-maximum radius {r_half:.4g} mm moves by {shift:.3g} mm ({shift_bins:.3g} bins, "
        f"{100 * shift / r_half:.3g} %) when the peak moves by {100 * peak_change:g} %: {verdict}"
    )
    return FwhmConditioning(shift, shift_bins, r_half, float(peak), ill, reason)


def laser_plane_profile(r_edges: ArrayLike, density: ArrayLike, z_centres: ArrayLike) -> NDArray[np.float64]:
    """The laser-plane profile at lateral offsets ``z_centres`` (mm): ``density`` of the bin holding |z|.

    ``density`` (..., nr) gives (..., nz); NaN where ``|z| >= r_edges[-1]``.

    >>> laser_plane_profile([0.0, 1.0, 2.0], [5.0, 3.0], [-1.5, -0.5, 0.5, 1.5, 2.5])
    array([ 3.,  5.,  5.,  3., nan])
    """
    edges = _check_edges(r_edges)
    rho = np.asarray(density, dtype=np.float64)
    if rho.ndim < 1 or rho.shape[-1] != edges.size - 1:
        raise ValueError(
            f"density has shape {rho.shape}; expected (..., {edges.size - 1}) for {edges.size} r_edges"
        )
    z = np.asarray(z_centres, dtype=np.float64)
    if z.ndim != 1 or not np.all(np.isfinite(z)):
        raise ValueError(f"z_centres has shape {z.shape}; expected a 1-D array of finite offsets in mm")
    r = np.abs(z)
    index = np.searchsorted(edges, r, side="right") - 1
    inside = r < edges[-1]
    out = rho[..., np.minimum(index, rho.shape[-1] - 1)]
    return np.where(inside, out, np.nan)


RADIAL_STATISTICS: dict[str, Statistic] = {
    "rms_radius": second_moment_radius,
    "r50": functools.partial(encircled_radius, fraction=0.5),
    "r90": functools.partial(encircled_radius, fraction=0.9),
    "fwhm_smooth": fwhm_smooth,
    "fwhm_naive": fwhm_naive,
}
"""The statistics of :func:`radial_width_table` by name, each ``f(r_edges, density) -> Estimate`` (mm)."""


def radial_estimators(
    r_edges: NDArray[np.float64], statistics: Sequence[str] | Mapping[str, Statistic]
) -> dict[str, Callable[[NDArray[np.float64]], Estimate]]:
    """The ``statistics`` (names in :data:`RADIAL_STATISTICS` or a mapping) bound to ``r_edges`` (mm)."""
    if isinstance(statistics, Mapping):
        chosen = dict(statistics)
    else:
        unknown = [name for name in statistics if name not in RADIAL_STATISTICS]
        if unknown:
            raise ValueError(f"statistics {unknown!r} are unknown; valid: {sorted(RADIAL_STATISTICS)}")
        chosen = {name: RADIAL_STATISTICS[name] for name in statistics}
    return {name: functools.partial(stat, r_edges) for name, stat in chosen.items()}


def radial_width_table(
    r_edges: ArrayLike,
    density_batches: ArrayLike,
    *,
    statistics: Sequence[str] | Mapping[str, Statistic] = tuple(RADIAL_STATISTICS),
    level: float = 0.95,
) -> dict[str, Estimate]:
    """Each statistic of the batch-mean profile with its delete-one jackknife interval over the batches.

    ``density_batches`` (B, nr): one profile per seed batch; ``statistics`` as for :func:`radial_estimators`.
    """
    edges = _check_edges(r_edges)
    batches = np.asarray(density_batches, dtype=np.float64)
    if batches.ndim != 2 or batches.shape[1] != edges.size - 1:
        raise ValueError(
            f"density_batches has shape {batches.shape}; expected (batches, {edges.size - 1}) "
            f"for {edges.size} r_edges"
        )
    if not 0.0 < level < 1.0:
        raise ValueError(f"level = {level!r} is outside the valid range 0 < level < 1")
    table = jackknife_table(batches[:, np.newaxis], radial_estimators(edges, statistics), level=level)
    return {name: column.estimates[0] for name, column in table.items()}
