"""Corners -> sides, length, width, height, area, volume, each with an honest 1-sigma.

Input: the smoothed phone positions at the middle of each rest (the *corners*, n frame, m) and
their JOINT covariance ``C`` (3K x 3K, from the smoother's cross-covariances). Corners of one
recording are strongly correlated (they share the drift of everything before them), so every
sigma here is propagated through the full ``C``, never through the diagonal blocks alone.

Shapes (the measuring protocol; the registry is :mod:`phonenav.shapes`):

- ``rectangle``: 5 rests A, B, C, D, A. A generalised-least-squares (GLS) fit of a rectangle
  ``P_i = O + R_nr [L u_i, W v_i, 0]`` (origin O, orientation R_nr in SO(3), so the plane is
  estimated too; ``(u, v) = (0,0), (1,0), (1,1), (0,1), (0,0)``) to all 5 corners, weighted by
  ``C^-1`` (Gauss-Newton, right-perturbation ``R exp(S(d))``). The two estimates of each side,
  the right angles, the common plane and the closure at A are all used, each with its correct
  weight (drift between correlated corners cancels in the differences, the closure pulls the
  accumulated drift out of the far corners). ``cov(theta) = (J^T C^-1 J)^-1``; length = |AB|
  side (L), width = |BC| side (W), area = L W with ``sigma^2 = g^T cov g``, ``g = [W, L]``.
- ``box``: 6 rests A, B, C, D, A, A' (A' on the floor below A). The same fit with one more
  parameter H: ``P_A' = O + H R_nr e_3`` (the vertical edge is normal to the top face);
  height = |H|, volume = L W |H|.
- ``polygon``: K rests, the last back on the first corner; K-1 vertices estimated by linear GLS
  (the closure is used as a second observation of vertex 1). Area = ``|a|`` with the vector area
  ``a = 1/2 sum x_i x x_{i+1}``: the area of the projection onto the plane that maximises it,
  which for a (near-)planar polygon is its best-fit plane. ``d|a|/dx_i = 1/2 n x (x_{i-1} - x_{i+1})``.
- ``path``: the rests in order; ``sides`` are the distances between consecutive rests and
  ``length`` is their sum (a measuring tape).

For every shape ``sides`` are the distances between consecutive measured corners, with sigma
``u^T (C_kk + C_jj - C_kj - C_jk) u`` (u the unit vector of the side).

What zero-velocity updates cannot observe (scale factor and misalignment, the time offset, the
lever arm) is in :mod:`phonenav.corner_errors`; ``sensor_error_*`` are re-exported here.

Too many or too few rests for ``rectangle`` / ``box`` is an error (:class:`ShapeError`, a
ValueError): using "the first N" could silently measure the wrong corners.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Generic, NamedTuple, TypeVar, overload

import numpy as np

from .corner_errors import sensor_error_covariance, sensor_error_jacobian, sensor_error_note, side_gradients
from .data import Notice
from .frames import skew, so3_exp
from .shapes import SHAPES, Shape, ShapeError, check_rest_count, get_shape

__all__ = ["SHAPES", "Shape", "ShapeError", "check_rest_count", "CuboidFit", "ShapeFit", "side_lengths",
           "fit_cuboid", "cuboid_dimensions", "polygon_vertices", "vector_area", "polygon_area",
           "sensor_error_jacobian", "sensor_error_covariance", "sensor_error_note", "measure_corners"]

#: A fit whose chi-square exceeds this quantile of chi2(dof) gets a notice.
FIT_WARN_QUANTILE = 0.999

#: A fitted side shorter than this (m) gets a notice (corners visited out of order?).
MIN_SIDE_M = 0.02


class CuboidFit(NamedTuple):
    """The GLS rectangle/box fit of :func:`fit_cuboid` (arrays stacked over M corner sets, or single).

    Attributes:
        O: (M, 3) origin (corner A), m.
        R: (M, 3, 3) orientation of the fitted shape in n.
        dims: (M, p) [L, W(, H)], m; H signed along ``R e3``.
        cov_dims: (M, p, p) covariance of ``dims``, m^2.
        chi2: (M,) chi-square of the residuals.
        dof: degrees of freedom, ``3K - (6 + p)``.
        fitted: (M, K, 3) corners of the fitted shape, m.
        design: (M, 3K, 6 + p) the model's Jacobian at the fit (origin, rotation, dims), m per unit.
        gain: (M, 6 + p, 3K) the fit's linear gain from the corners to the parameters
            (``(J^T W J)^-1 J^T W``): row ``6 + j`` is the gradient of dims[j] w.r.t. the corners.
    """

    O: np.ndarray
    R: np.ndarray
    dims: np.ndarray
    cov_dims: np.ndarray
    chi2: np.ndarray
    dof: int
    fitted: np.ndarray
    design: np.ndarray | None = None
    gain: np.ndarray | None = None


@dataclass
class ShapeFit:
    """Corners -> the shape's quantities. Lengths in m, areas in m^2, volumes in m^3; n frame.

    Attributes:
        shape: the :class:`~phonenav.shapes.Shape` measured.
        corners: (K, 3) measured corners (smoothed positions mid-rest), m.
        corner_cov: (3K, 3K) joint covariance used (filter + unobservable sensor errors), m^2.
        sides: (K-1,) distances between consecutive corners, m.
        sides_sigma: (K-1,) their 1-sigma, m.
        length, width, height, area, volume: the shape's quantities, m, m^2, m^3 (None where it
            has none).
        length_sigma, width_sigma, height_sigma, area_sigma, volume_sigma: their 1-sigma.
        fitted_corners: (K, 3) corners of the fitted shape (cuboids, polygons), m.
        chi2, dof: chi-square of a cuboid fit and its degrees of freedom.
        closure_m: distance from the last rest back to the first of a closed shape, m.
        cuboid: the :class:`CuboidFit` (rectangle/box).
        vertices, vertices_cov: polygon vertices (V, 3) m and their (3V, 3V) covariance.
        notices: what the fit found doubtful (:class:`~phonenav.data.Notice`).
        design: (3K, n) Jacobian of the fitted model w.r.t. its n parameters at the fit, in corner
            units (cuboids, polygons; None for a path: no redundancy).
        gradients: quantity name -> gradient w.r.t. the 3K stacked corners of that quantity's
            linearised estimate (``"sides"``: (K-1, 3K); others (3K,)): ``var = g C g^T`` for any
            corner covariance ``C`` with the fit's weights.
    """

    shape: Shape
    corners: np.ndarray
    corner_cov: np.ndarray
    sides: np.ndarray
    sides_sigma: np.ndarray
    length: float | None = None
    length_sigma: float | None = None
    width: float | None = None
    width_sigma: float | None = None
    height: float | None = None
    height_sigma: float | None = None
    area: float | None = None
    area_sigma: float | None = None
    volume: float | None = None
    volume_sigma: float | None = None
    fitted_corners: np.ndarray | None = None
    chi2: float | None = None
    dof: int | None = None
    closure_m: float | None = None
    cuboid: CuboidFit | None = None
    vertices: np.ndarray | None = None
    vertices_cov: np.ndarray | None = None
    notices: list = field(default_factory=list)
    design: np.ndarray | None = None
    gradients: dict = field(default_factory=dict)

    @property
    def n_rests(self) -> int:
        """Number of corners K."""
        return int(self.corners.shape[0])

    def quantities_json(self) -> dict:
        """The measured quantities under the ``measure`` JSON names (m, m^2, m^3; None where absent)."""
        def f(x):
            return None if x is None else float(x)

        return {
            "shape": self.shape.name,
            "n_rests": self.n_rests,
            "corners_m": [[float(c) for c in row] for row in self.corners],
            "sides_m": [float(s) for s in self.sides],
            "sides_sigma_m": [float(s) for s in self.sides_sigma],
            "length_m": f(self.length),
            "length_sigma_m": f(self.length_sigma),
            "width_m": f(self.width),
            "width_sigma_m": f(self.width_sigma),
            "height_m": f(self.height),
            "height_sigma_m": f(self.height_sigma),
            "area_m2": f(self.area),
            "area_sigma_m2": f(self.area_sigma),
            "volume_m3": f(self.volume),
            "volume_sigma_m3": f(self.volume_sigma),
        }


T = TypeVar("T")


class FitField(Generic[T]):
    """A read-only attribute of an object holding a :class:`ShapeFit` as ``fit``, read through to
    the fit's attribute of the same name (``result.length`` is ``result.fit.length``).

    Declared as ``length: ClassVar[FitField[float | None]] = FitField()``: a dataclass does not
    make it a field, and a type checker gives ``result.length`` the type ``float | None``.
    """

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name
        self.__doc__ = f"``fit.{name}``"

    @overload
    def __get__(self, obj: None, owner: type | None = None) -> FitField[T]: ...

    @overload
    def __get__(self, obj: object, owner: type | None = None) -> T: ...

    def __get__(self, obj: object | None, owner: type | None = None) -> T | FitField[T]:
        if obj is None:
            return self
        return getattr(getattr(obj, "fit"), self.name)


# ----------------------------------------------------------------------------------------------
# covariance helpers


def _whitener(C: np.ndarray) -> np.ndarray:
    """``W`` with ``W C W^T = I`` (inverse Cholesky factor), after a tiny relative jitter.

    The first corner of a recording can have an almost singular covariance (the filter starts
    there); a jitter of 1e-10 of the mean variance (plus (1 um)^2) keeps the factorisation
    well-posed without changing any sigma noticeably.
    """
    C = 0.5 * (C + C.T)
    n = C.shape[0]
    jitter = 1e-10 * np.trace(C) / n + 1e-12
    Lc = np.linalg.cholesky(C + jitter * np.eye(n))
    return np.linalg.solve(Lc, np.eye(n))


def side_lengths(corners: np.ndarray, cov: np.ndarray | None = None):
    """Distances between consecutive corners ``|P_k - P_{k-1}|`` and (with ``cov``) their 1-sigma.

    Args:
        corners: (K, 3) corners, m, or a stack (..., K, 3) when ``cov`` is None.
        cov: (3K, 3K) joint covariance of one (K, 3) set, m^2, or None for the lengths alone.
    """
    P = np.asarray(corners, float)
    d = np.diff(P, axis=-2)
    s = np.linalg.norm(d, axis=-1)
    if cov is None:
        return s
    G = side_gradients(P)
    return s, np.sqrt(np.maximum(np.einsum("ki,ij,kj->k", G, cov, G), 0.0))


# ----------------------------------------------------------------------------------------------
# rectangle / box: GLS fit, batched over a stack of corner sets


def fit_cuboid(corners: np.ndarray, cov: np.ndarray, shape: str | Shape = "rectangle",
               iterations: int = 8, cov_total: np.ndarray | None = None) -> CuboidFit:
    """GLS fit of a rectangle (5 corners) or box (6 corners) to corners with joint covariance.

    Model ``P_i = O + R [L T_i0, W T_i1, H T_i2]`` with ``T`` the shape's template
    (:attr:`phonenav.shapes.Shape.template`), weighted by ``cov^-1``. The parameters'
    covariance is ``A C_total A^T`` with the fit's linear gain ``A = (J^T W J)^-1 J^T W``,
    ``W = cov^-1``, and ``chi2 = r^T pinv(cov(r)) r`` with ``cov(r) = (I - J A) C_total (I - J A)^T``
    (``r^T W r`` when ``C_total = cov``).

    Args:
        corners: (K, 3) or a stack (M, K, 3) of corner sets sharing one ``cov``, m.
        cov: (3K, 3K) joint covariance that weights the fit, m^2.
        shape: ``"rectangle"`` or ``"box"`` (or its Shape).
        iterations: Gauss-Newton iterations at most.
        cov_total: (3K, 3K) covariance of the corners' errors, propagated through the fit (default
            ``cov``); a common error the fit cannot separate (a scale factor) belongs here only,
            not in the weights.

    Returns:
        A :class:`CuboidFit` (arrays without the M axis for a single corner set).
    """
    P = np.asarray(corners, float)
    single = P.ndim == 2
    if single:
        P = P[None]
    M, K, _ = P.shape
    sh = get_shape(shape)
    if not sh.is_cuboid:
        raise ShapeError(f"the {sh.name} is not fitted as a rectangle or box")
    shape = sh.name
    T = sh.template
    if K != T.shape[0]:
        raise ShapeError(f"the {shape} fit needs {T.shape[0]} corners, got {K}")
    nd = len(sh.size_names)
    Wm = _whitener(np.asarray(cov, float))

    # initial guess from A, B, D (and A')
    O = 0.5 * (P[:, 0] + P[:, 4])
    e1 = P[:, 1] - O
    L = np.linalg.norm(e1, axis=1)
    e1 = e1 / L[:, None]
    e2 = P[:, 3] - O
    e2 = e2 - np.sum(e2 * e1, axis=1)[:, None] * e1
    Wd = np.linalg.norm(e2, axis=1)
    if np.any(L < 1e-6) or np.any(Wd < 1e-6):
        raise ShapeError(f"degenerate {shape}: corners A, B, D do not span a rectangle")
    e2 = e2 / Wd[:, None]
    R = np.stack([e1, e2, np.cross(e1, e2)], axis=2)
    dims = np.zeros((M, nd))
    dims[:, 0], dims[:, 1] = L, Wd
    if nd == 3:
        dims[:, 2] = np.sum((P[:, 5] - O) * R[:, :, 2], axis=1)

    npar = 6 + nd
    Tn = T[:, :nd]
    for _ in range(iterations):
        a = Tn[None] * dims[:, None, :]  # (M, K, nd)
        a3 = np.zeros((M, K, 3))
        a3[..., :nd] = a
        pred = O[:, None, :] + np.einsum("mij,mkj->mki", R, a3)
        r = (P - pred).reshape(M, 3 * K)
        J = np.zeros((M, K, 3, npar))
        J[:, :, :, 0:3] = np.eye(3)
        J[:, :, :, 3:6] = -np.einsum("mij,mkjl->mkil", R, skew(a3))
        for j in range(nd):
            J[:, :, :, 6 + j] = R[:, None, :, j] * Tn[None, :, j, None]
        J = J.reshape(M, 3 * K, npar)
        Jw = np.einsum("ij,mjp->mip", Wm, J)
        rw = r @ Wm.T
        N = np.einsum("mip,miq->mpq", Jw, Jw)
        g = np.einsum("mip,mi->mp", Jw, rw)
        step = np.linalg.solve(N, g[..., None])[..., 0]
        O = O + step[:, 0:3]
        R = R @ so3_exp(step[:, 3:6])
        dims = dims + step[:, 6:]
        if np.max(np.abs(step)) < 1e-12:
            break
    a3 = np.zeros((M, K, 3))
    a3[..., :nd] = Tn[None] * dims[:, None, :]
    pred = O[:, None, :] + np.einsum("mij,mkj->mki", R, a3)
    rw = (P - pred).reshape(M, 3 * K) @ Wm.T
    cov_theta = np.linalg.inv(N)
    corner_gain = np.einsum("mpq,miq->mpi", cov_theta, Jw) @ Wm  # (M, p, 3K): corners -> parameters
    if cov_total is None:
        chi2 = np.sum(rw ** 2, axis=1)
    else:
        Cw = Wm @ np.asarray(cov_total, float) @ Wm.T  # the total covariance in the whitened frame
        gain = np.einsum("mpq,miq->mpi", cov_theta, Jw)  # (M, p, 3K): whitened residual -> parameters
        cov_theta = np.einsum("mpi,ij,mqj->mpq", gain, Cw, gain)
        proj = np.eye(3 * K)[None] - np.einsum("mip,mpj->mij", Jw, gain)
        cov_r = np.einsum("mij,jk,mlk->mil", proj, Cw, proj)
        chi2 = np.einsum("mi,mij,mj->m", rw, np.linalg.pinv(cov_r, rcond=1e-9, hermitian=True), rw)
    out = CuboidFit(O, R, dims, cov_theta[:, 6:, 6:], chi2, 3 * K - npar, pred, J, corner_gain)
    if single:
        out = CuboidFit(*(v[0] if isinstance(v, np.ndarray) else v for v in out))
    return out


def cuboid_dimensions(dims: np.ndarray, cov_dims: np.ndarray) -> dict:
    """Length, width (height), area, volume and 1-sigma from fitted ``[L, W(, H)]`` and their covariance.

    Linear propagation: ``var(LW) = g^T C g`` with ``g = [W, L]``; ``var(LW|H|) `` with
    ``g = [W|H|, L|H|, LW sign H]``.

    Args:
        dims: (p,) or a stack (M, p) of [L, W(, H)], m.
        cov_dims: (p, p) or (M, p, p) their covariance, m^2.
    """
    dims = np.asarray(dims, float)
    C = np.asarray(cov_dims, float)
    L, W = dims[..., 0], dims[..., 1]
    out = {
        "length": np.abs(L), "length_sigma": np.sqrt(C[..., 0, 0]),
        "width": np.abs(W), "width_sigma": np.sqrt(C[..., 1, 1]),
        "area": np.abs(L * W),
    }
    g = np.stack([W, L], axis=-1)
    out["area_sigma"] = np.sqrt(np.einsum("...i,...ij,...j->...", g, C[..., :2, :2], g))
    if dims.shape[-1] == 3:
        H = dims[..., 2]
        out["height"] = np.abs(H)
        out["height_sigma"] = np.sqrt(C[..., 2, 2])
        out["volume"] = np.abs(L * W * H)
        g = np.stack([W * np.abs(H), L * np.abs(H), L * W * np.sign(H)], axis=-1)
        out["volume_sigma"] = np.sqrt(np.einsum("...i,...ij,...j->...", g, C, g))
    return out


# ----------------------------------------------------------------------------------------------
# polygon


def _polygon_design(K: int) -> np.ndarray:
    """(3K, 3(K-1)): rests 1..K-1 observe vertices 1..K-1, rest K observes vertex 1 again."""
    V = K - 1
    H = np.zeros((3 * K, 3 * V))
    H[: 3 * V, : 3 * V] = np.eye(3 * V)
    H[3 * V:, :3] = np.eye(3)
    return H


def _polygon_gain(H: np.ndarray, cov: np.ndarray):
    """GLS gain ``(H^T C^-1 H)^-1 H^T C^-1`` (3V, 3K) and ``(H^T C^-1 H)^-1``."""
    Wm = _whitener(np.asarray(cov, float))
    Hw = Wm @ H
    cov_X = np.linalg.inv(Hw.T @ Hw)
    return cov_X @ Hw.T @ Wm, cov_X


def polygon_vertices(corners: np.ndarray, cov: np.ndarray, cov_total: np.ndarray | None = None):
    """Linear GLS estimate of the K-1 vertices of a closed polygon from K rests (last = first).

    ``P = H X + e``, ``X = G P`` with ``G = (H^T C^-1 H)^-1 H^T C^-1``; ``cov_X = G C_total G^T``.
    Returns ``(X (..., K-1, 3), cov_X)``.

    Args:
        corners: (K, 3) or (..., K, 3) rests, m, the last on the first vertex.
        cov: (3K, 3K) joint covariance that weights the fit, m^2.
        cov_total: (3K, 3K) covariance of the corners' errors (default ``cov``), m^2.
    """
    P = np.asarray(corners, float)
    K = P.shape[-2]
    V = K - 1
    H = _polygon_design(K)
    gain, cov_X = _polygon_gain(H, cov)
    if cov_total is not None:
        cov_X = gain @ np.asarray(cov_total, float) @ gain.T
    X = (P.reshape(P.shape[:-2] + (3 * K,)) @ gain.T).reshape(P.shape[:-2] + (V, 3))
    return X, cov_X


def vector_area(X: np.ndarray) -> np.ndarray:
    """Vector area ``1/2 sum_i x_i x x_{i+1}`` of closed polygons ``(..., V, 3)`` -> ``(..., 3)`` (m^2).

    Args:
        X: (..., V, 3) vertices, m.
    """
    X = np.asarray(X, float)
    return 0.5 * np.sum(np.cross(X, np.roll(X, -1, axis=-2)), axis=-2)


def polygon_area(X: np.ndarray, cov_X: np.ndarray | None = None):
    """Area ``|a|`` of closed polygon(s) and (with ``cov_X``) its 1-sigma, m^2.

    Args:
        X: (..., V, 3) vertices, m.
        cov_X: (3V, 3V) their covariance, m^2, or None for the area alone.
    """
    a = vector_area(X)
    A = np.linalg.norm(a, axis=-1)
    if cov_X is None:
        return A
    n = a / np.maximum(A, 1e-300)[..., None]
    grad = 0.5 * np.cross(n[..., None, :], np.roll(X, 1, axis=-2) - np.roll(X, -1, axis=-2))
    g = grad.reshape(grad.shape[:-2] + (-1,))
    return A, np.sqrt(np.einsum("...i,ij,...j->...", g, cov_X, g))


# ----------------------------------------------------------------------------------------------
# the one entry point


def measure_corners(corners, corner_cov, shape: str | Shape = "rectangle", extra_cov=None) -> ShapeFit:
    """Measure ``shape`` from corners with their joint covariance.

    Args:
        corners: (K, 3) corners, m, n frame, in the order of the protocol.
        corner_cov: (3K, 3K) joint covariance of the corners from the filter/smoother (and the
            placement), m^2; it weights the fits.
        shape: a shape name or :class:`~phonenav.shapes.Shape`.
        extra_cov: (3K, 3K) covariance of errors common to the corners that the fit cannot separate
            from the shape (:func:`sensor_error_covariance`), m^2: added to the uncertainty after the
            fit, never used as a weight (weighting by it would let a large scale sigma move the
            estimate instead of widening its sigma).

    Returns:
        A :class:`ShapeFit`.

    Raises:
        ShapeError: K does not suit the shape, or the corners are degenerate.
    """
    sh = get_shape(shape)
    P = np.asarray(corners, float)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ShapeError(f"corners must have shape (K, 3), got {P.shape}")
    K = P.shape[0]
    sh.check_count(K)
    C = np.asarray(corner_cov, float)
    if C.shape != (3 * K, 3 * K):
        raise ShapeError(f"corner covariance must be ({3 * K}, {3 * K}), got {C.shape}")
    C_fit = 0.5 * (C + C.T)
    C = C_fit if extra_cov is None else C_fit + 0.5 * (np.asarray(extra_cov, float) + np.asarray(extra_cov, float).T)
    sides, sides_sigma = side_lengths(P, C)
    m = ShapeFit(shape=sh, corners=P, corner_cov=C, sides=sides, sides_sigma=sides_sigma)
    m.gradients["sides"] = side_gradients(P)
    if sh.closed:
        back = len(sh.labels) - 1 - sh.labels[::-1].index("A") if sh.exact else K - 1
        m.closure_m = float(np.linalg.norm(P[back] - P[0]))
    if sh.is_cuboid:
        fit = fit_cuboid(P, C_fit, sh, cov_total=None if extra_cov is None else C)
        for k, v in cuboid_dimensions(fit.dims, fit.cov_dims).items():
            setattr(m, k, float(v))
        m.cuboid, m.fitted_corners, m.chi2, m.dof = fit, fit.fitted, float(fit.chi2), int(fit.dof)
        m.design = fit.design
        m.gradients.update(_cuboid_gradients(fit.dims, fit.gain[6:]))
        from .quantiles import chi2_ppf

        limit = chi2_ppf(FIT_WARN_QUANTILE, m.dof)
        if m.chi2 > limit:
            m.notices.append(Notice(
                "fit-chi2", f"the corners do not fit a {sh.name} within their uncertainty (chi2 = {m.chi2:.1f} "
                f"for {m.dof} degrees of freedom, 99.9 % limit {limit:.1f}): a corner may have been missed or "
                "the object is not rectangular; the sigmas may be too small"))
        if min(m.length, m.width) < MIN_SIDE_M:
            m.notices.append(Notice(
                "side-too-short", f"a side is shorter than {MIN_SIDE_M * 100:.0f} cm "
                f"({min(m.length, m.width) * 1e3:.1f} mm): were the corners visited in order {sh.order}?"))
    elif sh.name == "polygon":
        X, cov_X = polygon_vertices(P, C_fit, cov_total=None if extra_cov is None else C)
        A, sA = polygon_area(X, cov_X)
        m.area, m.area_sigma = float(A), float(sA)
        m.fitted_corners = np.vstack([X, X[:1]])
        m.vertices, m.vertices_cov = X, cov_X
        m.design = _polygon_design(K)
        gain, _ = _polygon_gain(m.design, C_fit)
        m.gradients["area"] = _polygon_area_gradient(X) @ gain
    else:  # path
        m.length = float(sides.sum())
        g = side_gradients(P).sum(axis=0)
        m.length_sigma = float(np.sqrt(max(g @ C @ g, 0.0)))
        m.gradients["length"] = g
    return m


def _cuboid_gradients(dims: np.ndarray, gain_dims: np.ndarray) -> dict:
    """Gradients w.r.t. the corners of |L|, |W| (|H|), area, volume from the fit's gain rows of the dims."""
    sgn = np.sign(dims) + (dims == 0)
    g = gain_dims * sgn[:, None]
    a = np.abs(dims)
    out = {"length": g[0], "width": g[1], "area": a[1] * g[0] + a[0] * g[1]}
    if len(dims) == 3:
        out["height"] = g[2]
        out["volume"] = a[1] * a[2] * g[0] + a[0] * a[2] * g[1] + a[0] * a[1] * g[2]
    return out


def _polygon_area_gradient(X: np.ndarray) -> np.ndarray:
    """(3V,) gradient of the area ``|a|`` w.r.t. the vertices (see :func:`polygon_area`)."""
    a = vector_area(X)
    n = a / max(float(np.linalg.norm(a)), 1e-300)
    return (0.5 * np.cross(n[None, :], np.roll(X, 1, axis=0) - np.roll(X, -1, axis=0))).ravel()
