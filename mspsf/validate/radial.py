"""Widths of a radial profile: rms and encircled-power radii, smooth and naive FWHM, their conditioning.

For a homogeneous tank with the beam on its axis a tally in (x, r = sqrt(y^2 + z^2)) bins sees every
event, where the laser-plane slab |y| < dy/2 sees only a sliver of those far from the axis. Every
function here takes one cross-section of such a tally:

* ``r_edges`` (mm, shape ``(nr + 1,)``): radial bin edges, starting at 0, strictly increasing;
* ``density`` (shape ``(nr,)``, or ``(batches, nr)`` for :func:`radial_width_table` and any leading
  axes for :func:`laser_plane_profile`): the bin-average density per unit volume, i.e. the tally of
  each annulus divided by its volume ``pi (r_hi^2 - r_lo^2) dx``. Any unit; widths are in mm.

By symmetry the laser-plane profile at lateral offset ``z`` is ``density(r = |z|)``
(:func:`laser_plane_profile`), so its FWHM is ``2 r_half`` with ``density(r_half) = density(0) / 2``.
The density is taken as constant within each bin (as a bin average is): the power of bin k is
``density_k pi (r_hi^2 - r_lo^2)`` per mm along the beam, which is exact for the tally. In the
variable ``u = r^2`` an annulus average is a plain average over ``[r_lo^2, r_hi^2]``; the smooth fit
uses that.

Width functions return an :class:`~mspsf.validate.estimate.Estimate`: NaN with a reason for data that
cannot be measured (no signal, no half-maximum crossing, a failed fit), never an exception; wrong
shapes or arguments raise ValueError. :func:`radial_width_table` adds delete-one jackknife intervals
over seed batches (Student t at ``B - 1`` degrees of freedom, method ``"jackknife-t"``); the coverage
of those intervals was measured on synthetic runs, see ``docs/radial_widths.md``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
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
    """The rms radius sqrt(<r^2>) of the power within ``r_max`` (default: the last edge), mm.

    Each bin contributes ``density_k * int r^2 2 pi r dr = density_k pi (r_hi^4 - r_lo^4) / 2`` over
    its (clipped) range: exact for a density constant within each bin; for a smooth profile the
    within-bin variation makes an error of second order in the bin width (+0.08 % for a Gaussian of
    sigma = 10 bins). For a rotationally symmetric Gaussian with per-coordinate standard deviation
    sigma (the laser-plane profile's sigma), ``<r^2> = 2 sigma^2``, so the result is ``sqrt(2) sigma``;
    truncated at ``R`` it is ``sqrt(2) sigma sqrt(1 - t e^-t / (1 - e^-t))`` with ``t = R^2 / (2 sigma^2)``
    (-1.0 % at R = 3.5 sigma). It weights the halo strongly.

    >>> edges = np.linspace(0.0, 10.0, 11)
    >>> round(second_moment_radius(edges, np.ones(10)).value, 4)  # uniform disc: R / sqrt(2)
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
    """The radius (mm) holding ``fraction`` of the power within the last edge ``R = r_edges[-1]``.

    The cumulative power is exact at the edges and, for a density constant within each bin,
    ``C(r) = C(r_lo) + density_k pi (r^2 - r_lo^2)`` inside bin k, solved for ``r`` exactly. For a
    bin-averaged Gaussian this differs from the continuous answer only by the within-bin curvature of
    ``C`` against ``r^2``: +0.08 % (f = 0.5) and +0.13 % (f = 0.9) at sigma = 10 bins, falling as the
    bin width squared.

    The result depends on the radial range: it is a fraction of the power *within R*. A Gaussian of
    per-coordinate sigma holds ``1 - exp(-R^2 / (2 sigma^2))`` of its power within R (it loses 1.1 %
    at R = 3 sigma, 0.034 % at R = 4 sigma) and its untruncated radius is
    ``sigma sqrt(-2 ln(1 - f))`` (1.1774 sigma for f = 0.5, 2.1460 sigma for f = 0.9); truncated, ``f``
    is effectively ``f (1 - exp(-R^2 / (2 sigma^2)))``. A wide halo that the range cuts off shrinks the
    90 % radius much more than the 50 % one.

    >>> edges = np.linspace(0.0, 10.0, 11)
    >>> round(encircled_radius(edges, np.ones(10), 0.25).value, 4)  # uniform disc: R sqrt(f)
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

    Attributes
    ----------
    peak : float
        The model at r = 0 (the density's unit): the core's peak, extrapolated over the left-out bins.
    r_half : float
        Radius where the model falls to ``peak / 2``, mm (the laser-plane FWHM is ``2 r_half``).
    coefficients : tuple of float
        ``(c1, c2, ...)`` in units of mm^-2, mm^-4, ...
    window : tuple of float
        Inner and outer radii of the bins fitted, mm.
    n_bins : int
        Number of bins fitted.
    reason : str
        Why the fit failed (``peak`` and ``r_half`` NaN); empty when it worked.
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
    """Poisson (quasi-)likelihood of bin powers ``counts`` under the bin-integrated model, each bin's
    term weighted by the ``share`` of it inside the fit window.

    ``design`` (bins, nodes, params) holds ``u^j`` at quadrature nodes, ``weights`` (bins, nodes) the
    quadrature weights in u; the model power of bin k is ``sum_q weights_kq exp(design_kq . theta)``.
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
    """Coefficients of the log model (in u = r^2, mm^-2j) over the bins with a positive ``share`` in
    the window, started from ``start`` (same units) when given; or why it failed."""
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
    starts = [
        np.polynomial.polynomial.polyfit(
            mid[positive],
            np.log(counts[positive] / width[positive]),
            degree,
            w=np.sqrt(share[positive] * counts[positive]),
        )
    ]
    if start is not None:  # the last window's fit first, then the log-polynomial fit if that fails
        warm = start * scale
        warm[0] = start[0] - math.log(total)
        starts.insert(0, warm)
    message = ""
    nll = functools.lru_cache(maxsize=1)(
        lambda key: _core_nll(np.frombuffer(key), design, weights, counts, share)
    )  # the value, gradient and Hessian of one point are asked for in two calls: computed once
    for theta0 in starts:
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
    poly = np.polynomial.Polynomial([-math.log(level), *coefficients])
    roots = poly.roots()
    real = np.sort(roots.real[(np.abs(roots.imag) < 1e-12 * np.abs(roots).max()) & (roots.real > 0)])
    if real.size == 0:
        return math.nan
    u = float(real[0])
    if poly.deriv()(np.linspace(0.0, u, 33)[1:]).max() >= 0:
        return math.nan
    return math.sqrt(u)


def _monotone_profile(
    edges: NDArray[np.float64], rho: NDArray[np.float64], first: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The bins from ``first`` on: their centres (mm) and the profile's best non-increasing fit
    (weighted least squares, ``scipy.optimize.isotonic_regression``, weights = annulus areas)."""
    centres = 0.5 * (edges[first:-1] + edges[first + 1 :])
    monotone = optimize.isotonic_regression(
        rho[first:], weights=np.diff(edges[first:] ** 2), increasing=False
    )
    return centres, monotone.x


def _blocks(centres: NDArray[np.float64], monotone: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """A non-increasing step profile as a strictly decreasing curve: each run of equal values (a block
    of the isotonic fit) becomes one point at its bins' mean radius (mm)."""
    starts = np.flatnonzero(np.r_[True, np.diff(monotone) != 0])
    ends = np.r_[starts[1:], monotone.size]
    radii = np.array([centres[a:b].mean() for a, b in zip(starts, ends, strict=True)])
    return radii, monotone[starts]


def _falls_below(curve: tuple[NDArray, NDArray], inner: float, level: float) -> float:
    """The radius (mm, at least ``inner``) where the decreasing ``curve`` (:func:`_blocks`), linear
    between its points, falls to ``level``; its last point if it never does."""
    radii, values = curve
    if level <= values[-1]:
        return float(radii[-1])
    return max(inner, float(np.interp(-level, -values, radii)))


def _relaxed(step: float, last: float) -> float:
    """A step of the window's fixed-point iteration, given the last raw one: halved when it reverses it
    (an overshoot, which undamped cycles between two windows), extrapolated geometrically (Aitken, at
    most 10x) when it shrinks by less than 10 % in the same direction (a contraction near 1, which
    would take hundreds of refits), else as it is."""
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
    for _ in range(_MAX_WINDOW_ITERATIONS):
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
        if last_step is not None:
            step = tuple(_relaxed(now, before) for now, before in zip(step, last_step, strict=True))
        inner, outer = inner + step[0], outer + step[1]
        last_step = raw
    else:
        return SmoothCoreFit(
            math.nan, math.nan, reason=f"core window did not settle in {_MAX_WINDOW_ITERATIONS} refits"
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

    The model is smooth and even in ``z`` on the axis, so it bridges the singular parts there (every
    first collision in the first bin; a ~1/r cusp of once-scattered light around the axis): the part of
    the profile inside ``r_min`` is left out and the peak is the model's value at r = 0. By default
    ``r_min = max(second edge, INNER_FRACTION r_half)``, so in u = r^2 the window spans about
    ``[0.25, 2.7] u_half`` (floor 0.15): the extrapolation to the axis is short, and a cusp confined to
    r < r_half / 2 does not enter. The window runs out to where the profile's best non-increasing fit
    (``scipy.optimize.isotonic_regression``, weights = annulus areas; each of its flat blocks one
    point at the block's mean radius, linear between them) falls to ``floor`` of the fitted peak: a
    noisy tail crosses that level once and without a jump, so the end moves continuously with the
    data and the refits settle (crossing the raw bins' steps made some refits cycle between two
    windows). Both ends are refitted until
    they move by less than 1e-5 of the outer radius, each fit started from the last; a step that
    reverses the last one is halved and one that shrinks slowly is extrapolated (:func:`_relaxed`:
    undamped, the ends cycled between two windows in some replicates, or crept for hundreds of
    refits).

    The window's ends are continuous radii, not whole bins: a bin the window cuts counts with the share
    of it inside (in u) in the likelihood, so the estimate moves continuously with the data. (A window
    of whole bins jumped when a bin entered or left it, and between self-consistent windows: on the
    scattered fluence near the entry its jackknife replicates chose different windows, which made its
    standard error, and its value between seeds, jump; see ``docs/validation.md``.) The fit maximises
    the Poisson likelihood of the bin powers (density x annulus area) under the model *integrated over
    each annulus* (4-point Gauss-Legendre in u), so bin size does not bias it and the noisier inner
    bins (small areas) get their proper low weight; only its score equations matter, so the density's
    unit does not (quasi-Poisson).

    Parameters
    ----------
    r_edges, density
        One radial profile (see the module docstring).
    r_min : float, optional
        Inner radius of the fit window, mm (a bin it cuts counts with its share outside); default as
        above.
        ``r_min = r_edges[1]`` keeps more bins (about 2.5x less noise, see ``docs/radial_widths.md``)
        when the singular parts are known to be absent.
    floor : float
        Outer end of the window as a fraction of the peak (0 < floor < 0.5; default 0.15).
    degree : int
        Degree of the polynomial in r^2 (1: Gaussian; default 2, which follows a halo's curvature).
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
    """Laser-plane FWHM ``2 r_half`` (mm) of the smooth core fitted by :func:`fit_smooth_core`.

    Bias measured with the defaults on bin-averaged synthetic profiles (``docs/radial_widths.md``; the
    tests check the bounds): noise-free, under 2e-5 for a Gaussian of sigma = 3-100 bins (the model
    holds it), -0.79 % of the exact FWHM for a Gaussian on a 5 %, 4x wider halo, -0.64 % of the core's
    FWHM with a 1/r cusp and every first collision on the axis; with Poisson noise of 1.3-5 % per bin
    at half maximum the mean error stays within 1 % and one profile's scatter is about that noise
    (1.3 % at 1.3 %). Needs ``degree + 3`` bins in the window (sigma >= 3 bins at the defaults);
    fails with a reason on a profile without a monotone core, e.g. a small core on a flat halo.
    The value carries the window and peak in ``note``; no interval (see :func:`radial_width_table`).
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

    Peak = the largest bin; the crossing is linearly interpolated between the mid-radii of the last bin
    at or above half the peak (counting outwards from the peak bin) and the next one. Biased upwards in
    the peak by noise (the maximum of noisy bins) and at the mercy of first collisions in the first bin;
    kept for comparison with :func:`fwhm_smooth`.

    >>> edges = np.linspace(0.0, 4.0, 5)
    >>> fwhm_naive(edges, np.array([4.0, 3.0, 1.0, 0.5])).value  # crossing at r = 2.0 (1.5 + 0.5)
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

    Attributes
    ----------
    shift : float
        The larger of the moves for peak x (1 - change) and x (1 + change), mm (inf when a crossing
        leaves the radial range).
    shift_bins : float
        ``shift`` in units of the width of the bin holding the half maximum.
    r_half : float
        The half-maximum radius at the given peak, mm.
    peak : float
        The peak estimate used (density unit).
    ill_conditioned : bool
        ``shift_bins > 1``: where the half maximum falls hardly depends on the data.
    reason : str
        One line for the report: the numbers and the verdict (or why it could not be measured).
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
    """Whether a FWHM of this profile is well conditioned: the half-maximum move per 1 % of peak.

    The profile is represented without a model by its best non-increasing fit (weighted least squares,
    ``scipy.optimize.isotonic_regression``, weights = annulus areas, bins from ``r_min``, default the
    second edge), a piecewise-linear curve through the mid-radii of its blocks; the half-maximum radius
    is where that curve crosses ``peak / 2``. ``peak`` defaults to the smooth core fit's peak
    (:func:`fit_smooth_core`), else the monotone fit's first value. The check moves the peak by
    ``-+ peak_change`` and reports the larger move of the crossing. A flat stretch of the profile near
    half maximum (a broad, flat halo whose level is close to half of a small core's peak) makes the
    crossing jump: a stretch of ``n`` bins over which the profile changes by ``2 peak_change`` of half
    the peak is flagged once ``n > 2``. A Gaussian moves by about ``peak_change sigma^2 / r_half``, i.e.
    ``peak_change / (2 ln 2)`` = 0.72 % of ``r_half`` per 1 %, so it is flagged only beyond about 120
    bins per sigma.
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

    ``density`` may carry leading axes (shape ``(..., nr)``; the result has shape ``(..., nz)``). The
    value is the radial bin's average (the same piecewise-constant reading as every width here); NaN
    where ``|z| >= r_edges[-1]``. A slab tally's bin at z averages the density over its own (z, y)
    rectangle instead, which differs where the profile curves over a bin (near the axis above all).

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
    """The radial estimators by name (from :data:`RADIAL_STATISTICS`, or a mapping of names to
    ``f(r_edges, density)``), each bound to ``r_edges`` (mm) for
    :func:`mspsf.validate.jackknife.jackknife_table`."""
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

    ``density_batches`` has shape ``(B, nr)``: one profile per independent seed batch. For each
    statistic ``value = stat(mean of all batches)``, ``theta_i = stat(mean of all batches but i)``,
    ``stderr = sqrt((B - 1) / B sum_i (theta_i - mean theta)^2)``, interval ``value -+ t_{B-1} stderr``
    (:func:`mspsf.validate.jackknife.jackknife_table`). Coverage measured on synthetic runs:
    ``docs/radial_widths.md`` (the naive FWHM, a non-smooth statistic, is not covered reliably).

    Parameters
    ----------
    statistics
        Names from :data:`RADIAL_STATISTICS`, or a mapping of names to ``f(r_edges, density)``.
    level
        Probability content of the intervals.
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
