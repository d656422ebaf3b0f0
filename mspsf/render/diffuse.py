"""The diffuse light field: flux-limited diffusion of the energy that the forward part loses (numpy/scipy).

The similarity transport (:mod:`mspsf.render.weights`) carries the scattered light ``D`` forward with
``kappa = a + b (1 - g)``: of its decay rate, ``a`` is absorption and ``b (1 - g)`` the rate at which the
light leaves the forward direction (HG moments multiply: the energy after a path ``s`` is down by
``e^{-a s}``, the forward flux by ``e^{-kappa s}``). That energy is not lost; it is the source of a
diffuse field. Per unit volume ``Q = b (1 - g) D`` (irradiance units per mm; the renderer's split
reading adds the first event's share, ``b (1 - g) (U + g D)``), and its fluence ``phi``
solves the diffusion equation (P1: radiance ``(phi + 3 F . w) / (4 pi)``, flux ``F = -D_c grad phi``)

    -div(D_c grad phi) + a phi = Q,     D_c = 1 / (3 kappa + |grad phi| / phi)

with Wilson's sum flux limiter (Levermore and Pomraning, ApJ 248 (1981) 321; used for rendering by
Koerner et al., CGF 33 (2014)): where the medium is thin the limiter caps the flux at ``|F| <= phi``, the
free-streaming limit (a point source in vacuum: ``phi = |F| = P / (4 pi r^2)``), so empty parts of the
box carry the light away instead of diffusing it. Outside the box and inside occluders there is no
medium and nothing comes back: Marshak's condition, the outgoing flux through such a face is
``phi_face / 2``. Discretised on the light grid with cell-centred finite volumes (face coefficients the
harmonic mean of the two cells' ``D_c``), solved by conjugate gradients with a Jacobi preconditioner;
the limiter is updated from the previous solution (Picard iterations, at most :data:`MAX_ITERATIONS`,
until ``kappa phi`` changes by less than :data:`TOLERANCE` relative in its sum of squares: the
camera scores ``b phi``, and ``b`` is proportional to ``kappa``; in empty voxels the fluence is not seen;
without any medium, uniformly).

Flux-limited diffusion has the light streaming down the gradient of ``phi``; where the medium is thin
in transport terms every point sees sources in many directions and that underestimates the fluence (a
uniform source in a thin sphere: 0.32 of the exact ``q R`` at the centre). :func:`first_collision_field`
therefore splits the field at its first collision: the uncollided light of ``Q``
(:func:`first_flight`, a convolution with ``e^{-c r} / (4 pi r^2)`` by FFT, the attenuation that of the
receiving voxel) plus the flux-limited diffusion of what that light scatters, ``b phi_u``.

The camera scores the in-scattering of this field with the HG phase toward direction ``w``
(:func:`mspsf.render.marching.march_diffuse`): read as P1, ``b (phi + 3 g F . w) / (4 pi)``; read as an
HG lobe about ``F`` (the renderer's default), ``b phi HG_{g |F| / phi}(F / |F| . w)``. Nothing is fitted.
Lengths in mm, coefficients in 1/mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import fft, sparse
from scipy.sparse import linalg

from mspsf.scene import check_positive

__all__ = [
    "FREE_OPTICAL_DEPTH", "MAX_ITERATIONS", "RTOL", "TOLERANCE", "DiffuseField", "diffuse_field",
    "extinction_nodes", "first_collision_field", "first_flight",
]  # fmt: skip

MAX_ITERATIONS = 16
TOLERANCE = 1e-2
RTOL = 1e-4
"""The conjugate gradients' relative residual per solve."""
FREE_OPTICAL_DEPTH = 0.05
"""The first flight's smallest nonzero extinction node: this optical depth across the grid's diagonal
(below it the convolution is interpolated between that node and none)."""


@dataclass(frozen=True)
class DiffuseField:
    """The fluence ``phi`` (irradiance units) and flux ``F`` (3 x grid) on the light grid, and how the
    solve went."""

    fluence: np.ndarray
    flux: np.ndarray
    iterations: int
    change: float


def _coefficient(kappa: np.ndarray, phi: np.ndarray | None, h: float) -> np.ndarray:
    """``D_c = 1 / (3 kappa + |grad phi| / phi)`` (mm); before the first solve the limiter is ``1 / h``."""
    if phi is None:
        return 1.0 / (3.0 * kappa + 1.0 / h)
    grad = np.stack(np.gradient(phi, h), axis=0) if min(phi.shape) > 1 else np.zeros((3, *phi.shape))
    ratio = np.linalg.norm(grad, axis=0) / np.maximum(phi, 1e-30 * max(float(phi.max()), 1e-300))
    return 1.0 / (3.0 * kappa + np.minimum(ratio, 2.0 / h))


def _system(coef: np.ndarray, absorption: np.ndarray, medium: np.ndarray, h: float) -> sparse.csr_matrix:
    """The finite-volume matrix (1/mm^2) over all voxels; voxels outside ``medium`` are held at 0."""
    dims = coef.shape
    n = coef.size
    index = np.arange(n).reshape(dims)
    diag = absorption.astype(np.float64).ravel().copy()
    rows, cols, vals = [], [], []
    boundary = 1.0 / (h * (2.0 + 0.5 * h / coef))  # Marshak: flux phi / (2 + h / (2 D_c)), per h
    for axis in range(3):
        for side in (0, -1):  # the box's faces on this axis
            face = [slice(None)] * 3
            face[axis] = side
            np.add.at(diag, index[tuple(face)].ravel(), boundary[tuple(face)].ravel())
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        a, b = coef[tuple(lo)], coef[tuple(hi)]
        ma, mb = medium[tuple(lo)], medium[tuple(hi)]
        inner = ma & mb
        g_inner = 2.0 * a * b / (a + b) / (h * h)
        ia, ib = index[tuple(lo)], index[tuple(hi)]
        for src, dst, c_src, own, other in ((ia, ib, a, ma, mb), (ib, ia, b, mb, ma)):
            np.add.at(diag, src[inner], g_inner[inner])
            to_void = own & ~other  # the neighbour is an occluder: Marshak from this side
            np.add.at(diag, src[to_void], (1.0 / (h * (2.0 + 0.5 * h / c_src)))[to_void])
            rows.append(src[inner])
            cols.append(dst[inner])
            vals.append(-g_inner[inner])
    off = ~medium.ravel()
    diag[off] = 1.0
    matrix = sparse.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    ).tocsr()
    return (matrix + sparse.diags(diag)).tocsr()


def diffuse_field(
    source: np.ndarray, kappa: np.ndarray, absorption: np.ndarray, h: float, medium: np.ndarray | None = None
) -> DiffuseField:
    """Solve for the diffuse field of ``source`` (``Q``, irradiance units per mm) on cubic voxels of
    ``h`` mm with per-voxel ``kappa`` and ``absorption`` (1/mm); ``medium`` marks the voxels that are not
    inside an occluder (default all)."""
    h = check_positive("h", h, "mm")
    q = np.asarray(source, dtype=np.float64)
    if q.shape != np.shape(kappa) or q.shape != np.shape(absorption):
        shapes = f"{q.shape}, {np.shape(kappa)}, {np.shape(absorption)}"
        raise ValueError(f"source, kappa, absorption shapes = {shapes}; valid: all the same")
    inside = np.ones(q.shape, bool) if medium is None else np.asarray(medium, bool)
    rhs = np.where(inside, q, 0.0).ravel()
    phi, change, done = None, np.inf, 0
    kap = np.asarray(kappa, np.float64)
    kap = kap if np.any(kap > 0) else np.ones_like(kap)  # no medium at all: every voxel counts
    if not np.any(rhs > 0):
        zero = np.zeros(q.shape)
        return DiffuseField(zero, np.zeros((3, *q.shape)), 0, 0.0)
    while done < MAX_ITERATIONS and change >= TOLERANCE:
        done += 1
        coef = _coefficient(np.asarray(kappa, np.float64), phi, h)
        matrix = _system(coef, np.asarray(absorption, np.float64), inside, h)
        jacobi = sparse.diags(1.0 / matrix.diagonal())
        x0 = None if phi is None else phi.ravel()
        sol, info = linalg.cg(matrix, rhs, x0=x0, rtol=RTOL, maxiter=2000, M=jacobi)
        if info < 0:
            raise RuntimeError(f"diffusion solve failed (cg info {info})")
        new = np.maximum(sol, 0.0).reshape(q.shape)
        if phi is not None:  # where the camera sees it: weighted by kappa (proportional to b)
            change = float(np.sqrt(np.sum((kap * (new - phi)) ** 2) / max(np.sum((kap * new) ** 2), 1e-300)))
        phi = new
    coef = _coefficient(np.asarray(kappa, np.float64), phi, h)
    grad = np.stack(np.gradient(phi, h), axis=0) if min(q.shape) > 1 else np.zeros((3, *q.shape))
    return DiffuseField(phi, -coef * grad, done, change)


def extinction_nodes(extinction: np.ndarray, h: float) -> np.ndarray:
    """The extinctions (1/mm) at which :func:`first_flight` convolves: 0 and ``c_max 2^-k`` down to an
    optical depth of :data:`FREE_OPTICAL_DEPTH` across the grid's diagonal (factor-2 steps)."""
    c_max = float(np.max(extinction))
    diagonal = h * float(np.sqrt(np.sum(np.square(np.shape(extinction)))))
    if c_max <= 0:
        return np.zeros(1)
    halvings = int(np.ceil(np.log2(max(c_max * diagonal / FREE_OPTICAL_DEPTH, 1.0))))
    return np.concatenate([[0.0], c_max * 2.0 ** -np.arange(halvings, -1, -1)])


def _offsets(shape: tuple[int, ...], h: float) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """The signed offsets (mm) of the zero-padded grid, their length ``r`` (1 at the origin) and the
    origin's mask."""
    axes = [fft.fftfreq(2 * n, 1.0 / (2 * n)) * h for n in shape]
    offsets = np.meshgrid(*axes, indexing="ij")
    r = np.sqrt(sum(x * x for x in offsets))
    centre = r == 0
    r[centre] = 1.0
    return offsets, r, centre


def _kernels(
    geometry: tuple[list[np.ndarray], np.ndarray, np.ndarray], h: float, c: float
) -> tuple[np.ndarray, list[np.ndarray]]:
    """The first-flight kernel ``e^{-c r} / (4 pi r^2) h^3`` and its flux ``times r / |r|`` on the
    zero-padded grid (:func:`_offsets`), in Fourier space. The voxel itself: the kernel integrated over
    the sphere of the voxel's volume (radius ``R``), ``(1 - e^{-c R}) / c`` per ``4 pi R^3 / 3``."""
    offsets, r, centre = geometry
    radius = h * (3.0 / (4.0 * np.pi)) ** (1.0 / 3.0)
    kernel = np.exp(-c * r) / (4.0 * np.pi * r * r) * h**3
    flux = [kernel * x / r for x in offsets]
    reach = (-np.expm1(-c * radius) / c) if c > 0 else radius
    kernel[centre] = reach * h**3 / (4.0 * np.pi * radius**3 / 3.0)
    padded = r.shape
    return fft.rfftn(kernel, padded), [fft.rfftn(f, padded) for f in flux]


def _node_weights(c: np.ndarray, nodes: np.ndarray) -> list[np.ndarray]:
    """Per node, its weight at every voxel of extinction ``c``: hat functions on the nodes, linear in
    ``1 / c`` between two nonzero nodes (exact for ``phi`` of an unbounded homogeneous medium, which goes
    as ``1 / c``) and linear in ``c`` between 0 and the first; they sum to 1."""
    if len(nodes) == 1:
        return [np.ones(c.shape)]
    upper = np.clip(np.searchsorted(nodes, c, side="right"), 1, len(nodes) - 1)
    lo, hi = nodes[upper - 1], nodes[upper]
    with np.errstate(divide="ignore", invalid="ignore"):
        reciprocal = (1.0 / lo - 1.0 / np.maximum(c, lo)) / (1.0 / lo - 1.0 / hi)
    t = np.clip(np.where(lo > 0, reciprocal, (c - lo) / (hi - lo)), 0.0, 1.0)
    return [np.where(upper == k, t, 0.0) + np.where(upper - 1 == k, 1.0 - t, 0.0) for k in range(len(nodes))]


def _check_grid(name: str, value: np.ndarray, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """``value`` as float64, a 3-D array of finite values >= 0 (of ``shape`` when given)."""
    array = np.asarray(value, dtype=np.float64)
    if array.ndim != 3 or (shape is not None and array.shape != shape):
        want = "a 3-D array" if shape is None else f"shape {shape}"
        raise ValueError(f"{name} shape = {array.shape}; valid: {want}")
    if not np.all(np.isfinite(array)) or np.any(array < 0):
        raise ValueError(f"{name} has values that are negative or not finite; valid: finite, >= 0")
    return array


def first_flight(source: np.ndarray, extinction: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """The uncollided fluence (irradiance units) and flux (3 x grid) of the isotropic volume source
    ``source`` (per mm) on cubic voxels of ``h`` mm: ``phi(x) = int Q(x') e^{-c |x - x'|} /
    (4 pi |x - x'|^2) dV'``, exact where the medium is homogeneous. In a heterogeneous medium the
    attenuation is that of the receiving voxel's extinction ``c(x)`` (1/mm): the convolution is done by
    FFT at each of :func:`extinction_nodes` and interpolated per voxel (:func:`_node_weights`). A thin
    voxel next to a dense region therefore sees that region's light unattenuated by it (too bright there;
    its own ``b`` is small, so the camera sees little of it). Nothing beyond the grid comes back."""
    q = _check_grid("source", source)
    c = _check_grid("extinction", extinction, q.shape)
    h = check_positive("h", h, "mm")
    nodes = extinction_nodes(c, h)
    geometry = _offsets(q.shape, h)
    padded = geometry[1].shape
    q_hat = fft.rfftn(q, padded)
    inner = tuple(slice(0, n) for n in q.shape)
    fluence, flux = np.zeros(q.shape), np.zeros((3, *q.shape))
    for node, weight in zip(nodes, _node_weights(c, nodes), strict=True):
        if not np.any(weight > 0):
            continue
        kernel, kernel_flux = _kernels(geometry, h, float(node))
        fluence += weight * fft.irfftn(q_hat * kernel, padded)[inner]
        for axis in range(3):
            flux[axis] += weight * fft.irfftn(q_hat * kernel_flux[axis], padded)[inner]
    return np.maximum(fluence, 0.0), flux


def first_collision_field(
    source: np.ndarray,
    extinction: np.ndarray,
    scattering: np.ndarray,
    kappa: np.ndarray,
    absorption: np.ndarray,
    h: float,
    medium: np.ndarray | None = None,
) -> DiffuseField:
    """The diffuse field of ``source`` split at its first collision: the uncollided light
    (:func:`first_flight` with the full ``extinction``) plus the flux-limited diffusion
    (:func:`diffuse_field`) of what it scatters, ``scattering * phi_u``. Flux-limited diffusion alone
    assumes the light streams away from where it is brightest, which in transport-thin media (where every
    point sees sources in many directions) underestimates the fluence; the first flight is exact there
    where the medium is homogeneous (:func:`first_flight`). Coefficients in 1/mm; ``medium`` as for
    :func:`diffuse_field` (no source and no uncollided light inside occluders; the uncollided light is
    not shadowed by them)."""
    q = _check_grid("source", source)
    _check_grid("scattering", scattering, q.shape)
    inside = np.ones(q.shape, bool) if medium is None else np.asarray(medium, bool)
    if inside.shape != q.shape:
        raise ValueError(f"medium shape = {inside.shape}; valid: {q.shape}")
    fluence, flux = first_flight(np.where(inside, q, 0.0), extinction, h)
    fluence = np.where(inside, fluence, 0.0)
    collided = diffuse_field(np.asarray(scattering) * fluence, kappa, absorption, h, inside)
    total, total_flux = fluence + collided.fluence, np.where(inside[None], flux + collided.flux, 0.0)
    return DiffuseField(total, total_flux, collided.iterations, collided.change)
