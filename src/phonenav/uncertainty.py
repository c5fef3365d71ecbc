"""The corners' uncertainty as a sum of named terms, what the shape's redundancy says about the
nuisance ones, and the time offset's posterior.

The corners ``P`` (3K stacked, m, n frame) of a measurement carry independent error terms, each a
(3K, 3K) covariance (:data:`TERMS`):

- ``filter``: the smoother's joint corner covariance (white noise, bias instability, the rests'
  velocity, the sampling error);
- ``placement``: the user's placement sigma and the hand's hold at hand-held rests;
- ``scale_misalignment``: scale factor and misalignment, which zero-velocity updates cannot see
  (:func:`phonenav.corner_errors.sensor_error_covariance`);
- ``time_offset``: the accelerometer-gyro time offset known to ``sigma_d``: ``J sigma_d^2 J^T``
  (:func:`phonenav.corner_errors.offset_corner_jacobian`);
- ``lever_arm``: the vector from the phone's touching point to its IMU when it is not given, known
  to the profile's ``lever_arm_sigma`` per axis (:func:`phonenav.corner_errors.lever_arm_jacobian`).

The time offset and the lever arm are *nuisance parameters* ``nu`` with a Gaussian prior:
``P = model(theta) + B nu + e``. A shape with redundancy (a box measures each side twice and
closes; a rectangle closes; a polygon closes) sees the part of ``B nu`` its model cannot absorb,
so its fit residual ``r`` informs ``nu`` (:func:`nuisance_update`): with ``W = C^-1`` (C the
other terms), ``Q = W - W A (A^T W A)^-1 A^T W`` (A the model's Jacobian),
``Sigma_post = (B^T Q B + Sigma_prior^-1)^-1`` and ``nu_post = Sigma_post B^T Q r``. The corners are
then corrected by ``-B nu_post`` and carry ``B Sigma_post B^T``. This is the same as a GLS fit with
``nu`` as extra parameters under their prior, i.e. a fit weighted by ``C + B Sigma_prior B^T``.

The time offset's chain (:class:`OffsetPosterior`): the profile's prior ``N(mu_0, sigma_0^2)``
times the moves' own estimate (:func:`phonenav.timealign.estimate_time_offset`) gives the shift
applied to the gyro before the filter; the shape fit refines it. It is always applied and always
in the covariance; a notice says when the recording did not pin it down (marginalised over the
prior) and what that costs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .data import Notice

#: The error terms of the corners, in the order the budget lists them.
TERMS = ("filter", "placement", "scale_misalignment", "time_offset", "lever_arm")

#: What each term is, for the printed budget.
TERM_WORDS = {
    "filter": "white noise and the filter (bias wander, rests)",
    "placement": "placement on the corners",
    "scale_misalignment": "scale factor and misalignment",
    "time_offset": "accelerometer-gyro time offset",
    "lever_arm": "lever arm (touching point to IMU)",
}


def combine(mean_a: float, sigma_a: float, mean_b: float | None, sigma_b: float | None) -> tuple[float, float]:
    """Product of two Gaussians ``N(mean_a, sigma_a^2) N(mean_b, sigma_b^2)``: (mean, sigma).

    A missing or infinite ``sigma_b`` returns ``a``; ``sigma_a = 0`` returns ``a`` (a known value).

    Args:
        mean_a, sigma_a: the prior, any unit.
        mean_b, sigma_b: the measurement (None: none).
    """
    if mean_b is None or sigma_b is None or not math.isfinite(sigma_b) or not math.isfinite(mean_b) or sigma_a == 0.0:
        return float(mean_a), float(sigma_a)
    if sigma_b == 0.0:
        return float(mean_b), 0.0
    wa, wb = 1.0 / sigma_a**2, 1.0 / sigma_b**2
    return float((wa * mean_a + wb * mean_b) / (wa + wb)), float(1.0 / math.sqrt(wa + wb))


def _whiten(C: np.ndarray) -> np.ndarray:
    """``W`` with ``W C W^T = I`` after a jitter of 1e-10 of the mean variance (plus (1 um)^2)."""
    C = 0.5 * (C + C.T)
    n = C.shape[0]
    jitter = 1e-10 * np.trace(C) / n + 1e-12
    return np.linalg.solve(np.linalg.cholesky(C + jitter * np.eye(n)), np.eye(n))


def nuisance_update(residual, design, cov, B, prior_sigma) -> tuple[np.ndarray, np.ndarray]:
    """Posterior of zero-mean nuisance parameters from a fit's residual (module docstring).

    Args:
        residual: (3K,) corners minus the fitted model, m.
        design: (3K, n) the model's Jacobian at the fit (None: no redundancy, the prior returns).
        cov: (3K, 3K) covariance of the corners' other errors, m^2.
        B: (3K, q) the corners' sensitivity to the nuisance parameters.
        prior_sigma: (q,) their prior 1-sigma (0: known, kept at 0).

    Returns:
        ``(mean (q,), covariance (q, q))``.
    """
    s = np.asarray(prior_sigma, float)
    q = s.size
    if design is None or q == 0 or not np.any(s > 0):
        return np.zeros(q), np.diag(s**2)
    Wm = _whiten(np.asarray(cov, float))
    Aw = Wm @ np.asarray(design, float)
    Bw = Wm @ np.asarray(B, float).reshape(-1, q)
    rw = Wm @ np.asarray(residual, float).reshape(-1)
    U, sv, _ = np.linalg.svd(Aw, full_matrices=False)
    U = U[:, sv > 1e-10 * sv[0]]
    Bp = Bw - U @ (U.T @ Bw)
    rp = rw - U @ (U.T @ rw)
    S = np.diag(s)
    M = np.eye(q) + S @ (Bp.T @ Bp) @ S
    Minv = np.linalg.inv(M)
    post = S @ Minv @ S
    mean = post @ (Bp.T @ rp)
    return mean, 0.5 * (post + post.T)


@dataclass
class OffsetPosterior:
    """The accelerometer-gyro time offset of a measurement: prior, what the moves and the shape fit
    said, what was applied. Seconds; the offset is the gyro stamp minus the accelerometer stamp of
    one instant (a low-pass delay on the accelerometer counts negative).

    Attributes:
        prior_s, prior_sigma_s: the profile's prior.
        moves_s, moves_sigma_s: the moves' estimate (:func:`phonenav.timealign.estimate_time_offset`;
            None when not estimated, ``moves_sigma_s`` infinite when the moves carry no information).
        n_moves: moves used.
        applied_s, applied_sigma_s: prior x moves: the gyro was shifted by ``applied_s`` before the filter.
        offset_s, sigma_s: the final posterior (after the shape fit), used for the corners.
        fit_used: whether the shape fit's redundancy refined it.
        measured: whether the recording pinned it down (``sigma_s`` at most the config's
            ``offset_measured_sigma_s``); otherwise it was marginalised over the prior.
        side_cost_m: the largest share of a side's sigma the remaining offset uncertainty makes, m.
        moves_rejected: the shape fit disagreed with the moves' estimate (beyond the chi2 quantile),
            which was then set aside for the profile's prior.
    """

    prior_s: float
    prior_sigma_s: float
    moves_s: float | None = None
    moves_sigma_s: float | None = None
    n_moves: int = 0
    applied_s: float = 0.0
    applied_sigma_s: float = 0.0
    offset_s: float = 0.0
    sigma_s: float = 0.0
    fit_used: bool = False
    measured: bool = False
    side_cost_m: float = 0.0
    moves_rejected: bool = False

    @property
    def observable(self) -> bool:
        """Alias of :attr:`measured`."""
        return self.measured

    def to_json_dict(self) -> dict:
        """The measure JSON's time-offset keys (seconds)."""
        def f(x):
            return None if x is None or not math.isfinite(x) else float(x)

        return {
            "accel_gyro_offset_s": float(self.offset_s),
            "accel_gyro_offset_sigma_s": float(self.sigma_s),
            "accel_gyro_offset_moves": int(self.n_moves),
            "time_offset": {
                "offset_s": float(self.offset_s), "sigma_s": float(self.sigma_s), "measured": bool(self.measured),
                "prior_s": float(self.prior_s), "prior_sigma_s": float(self.prior_sigma_s),
                "moves_s": f(self.moves_s), "moves_sigma_s": f(self.moves_sigma_s), "n_moves": int(self.n_moves),
                "applied_before_filter_s": float(self.applied_s), "fit_used": bool(self.fit_used),
                "moves_rejected": bool(self.moves_rejected),
                "max_side_sigma_m": float(self.side_cost_m),
            },
        }

    def notices(self, warn_s: float, profile_name: str) -> list[Notice]:
        """``time-offset`` (a measured offset above ``warn_s``) or ``time-offset-marginalised``.

        Args:
            warn_s: measured offsets above this magnitude (s) are reported.
            profile_name: the profile the prior came from (for the message).
        """
        d, s = self.offset_s * 1e3, self.sigma_s * 1e3
        what = "gyro stamped late" if d > 0 else "accelerometer delayed (late stamps or its low-pass filter's group delay)"
        sources = []
        if self.moves_s is not None and self.moves_sigma_s is not None and math.isfinite(self.moves_sigma_s):
            moves = f"the moves' tilts {self.moves_s * 1e3:+.1f} +- {self.moves_sigma_s * 1e3:.1f} ms"
            sources.append(f"not {moves}, which the shape contradicts" if self.moves_rejected else moves)
        if self.fit_used:
            sources.append("the shape's redundancy")
        sources.append(f"the prior of profile '{profile_name}' {self.prior_s * 1e3:+.1f} +- {self.prior_sigma_s * 1e3:.1f} ms")
        if self.measured:
            if abs(self.offset_s) <= warn_s:
                return []
            return [Notice("time-offset", f"accelerometer and gyro time stamps differ by {d:+.1f} +- {s:.1f} ms ({what}; "
                           f"from {', '.join(sources)}); corrected by shifting the gyro stream", "warning")]
        if self.prior_sigma_s <= 0.0:
            return []
        return [Notice("time-offset-marginalised", f"the recording pins the accelerometer-gyro time offset only to "
                       f"+-{s:.1f} ms (from {', '.join(sources)}): corrected by {d:+.1f} ms and marginalised over the "
                       f"rest, which adds up to {self.side_cost_m * 1e3:.1f} mm (1 sigma) to a side; tilting the phone a "
                       "little back and forth during the moves lets it be measured", "info")]


def offset_prior(profile) -> tuple[float, float]:
    """The profile's prior on the accelerometer-gyro time offset: (mean, sigma), s.

    Args:
        profile: a :class:`~phonenav.imu.SensorProfile`.
    """
    return float(getattr(profile, "accel_gyro_offset", 0.0)), float(getattr(profile, "accel_gyro_offset_sigma", 0.0))


def lever_arm_prior(profile) -> tuple[np.ndarray, float]:
    """The profile's prior on the lever arm: (mean (3,), sigma per axis), m.

    Args:
        profile: a :class:`~phonenav.imu.SensorProfile`.
    """
    return (np.asarray(getattr(profile, "lever_arm", (0.0, 0.0, 0.0)), float).reshape(3),
            float(getattr(profile, "lever_arm_sigma", 0.0)))


@dataclass
class CornerErrors:
    """The corners' covariance as named terms (:data:`TERMS`), each (3K, 3K), m^2.

    Attributes:
        terms: term name -> covariance (missing terms are zero).
        sensitivity: term name -> (3K, q) the corners' sensitivity to that term's parameters
            (``scale_misalignment``: vec(E_a), vec(E_g); ``time_offset``: s; ``lever_arm``: m).
        refined: the ``scale_misalignment`` columns recomputed through the filter.
        if_calibrated: for an uncalibrated profile, the sigmas the same fit gives with what a
            calibration typically leaves (``sides_sigma_m``, ``length_sigma_m``, ...), else None.
    """

    terms: dict = field(default_factory=dict)
    sensitivity: dict = field(default_factory=dict)
    refined: list = field(default_factory=list)
    if_calibrated: dict | None = None

    def total(self, names=None) -> np.ndarray:
        """The sum of the named terms (default: all)."""
        names = list(self.terms) if names is None else [n for n in names if n in self.terms]
        return sum(self.terms[n] for n in names)

    def budget(self, gradients: dict, labels=None) -> dict:
        """Per quantity, each term's share of its sigma: ``{quantity: {term: sigma, ..., "total": sigma}}``.

        The squares of the terms add up to the square of ``total`` (the terms are independent).
        Sides are keyed ``"A->B"`` etc. with ``labels``; other quantities by their name.

        Args:
            gradients: :attr:`phonenav.geometry.ShapeFit.gradients`.
            labels: the corner labels (for the sides' keys).
        """
        out = {}
        for name, g in gradients.items():
            rows = np.atleast_2d(g)
            keys = ([f"{labels[k]}->{labels[k + 1]}" for k in range(len(rows))] if name == "sides" and labels
                    else [name] if rows.shape[0] == 1 else [f"{name}[{k}]" for k in range(len(rows))])
            for key, row in zip(keys, rows):
                entry = {t: float(math.sqrt(max(float(row @ C @ row), 0.0))) for t, C in self.terms.items()}
                entry["total"] = float(math.sqrt(sum(v**2 for v in entry.values())))
                out[key] = entry
        return out


def dominant(entry: dict) -> tuple[str, float]:
    """The term with the largest share of one budget entry, and its fraction of the variance.

    Args:
        entry: one quantity's ``{term: sigma, ..., "total": sigma}`` (:meth:`CornerErrors.budget`).
    """
    parts = {k: v for k, v in entry.items() if k != "total"}
    if not parts or entry.get("total", 0.0) <= 0:
        return "", 0.0
    k = max(parts, key=lambda name: parts[name])
    return k, parts[k] ** 2 / entry["total"] ** 2


def lever_arm_notice(budget: dict, sigma_m: float, turn_deg: float, threshold: float) -> Notice | None:
    """``lever-arm-dominates`` when the lever arm's term is more than ``threshold`` of some quantity's variance.

    Args:
        budget: :meth:`CornerErrors.budget`.
        sigma_m: the lever arm's prior sigma per axis, m.
        turn_deg: the largest heading change between corners, deg.
        threshold: fraction of the variance (0..1).
    """
    worst = [(k, e) for k, e in budget.items()
             if "lever_arm" in e and e["total"] > 0 and e["lever_arm"] ** 2 > threshold * e["total"] ** 2]
    if not worst:
        return None
    names = ", ".join(f"{k} ({e['lever_arm'] * 1e3:.1f} of {e['total'] * 1e3:.1f} mm)" for k, e in worst[:4])
    return Notice("lever-arm-dominates", f"the unknown lever arm (IMU 0 +- {sigma_m * 100:.0f} cm per axis from the "
                  f"phone's touching point) limits {names}: the phone's heading changed by up to {turn_deg:.0f} deg "
                  "between corners; pass --lever-arm X Y Z (m, phone axes, touching point to IMU) or keep the phone "
                  "pointing the same way", "warning")



def split_nuisance(B_blocks: list, cov: np.ndarray) -> list:
    """Each nuisance block's corner covariance ``B_i S_ii B_i^T`` plus half of its cross terms with the
    others, so that the blocks add up to ``B S B^T`` exactly.

    Args:
        B_blocks: list of (3K, q_i) sensitivities, in the order of ``cov``'s blocks.
        cov: (sum q_i, sum q_i) their joint covariance.
    """
    edges = np.cumsum([0] + [b.shape[1] for b in B_blocks])
    out = []
    for i, Bi in enumerate(B_blocks):
        si = slice(edges[i], edges[i + 1])
        T = Bi @ cov[si, si] @ Bi.T
        for j, Bj in enumerate(B_blocks):
            if j != i:
                X = Bi @ cov[si, slice(edges[j], edges[j + 1])] @ Bj.T
                T = T + 0.5 * (X + X.T)
        out.append(T)
    return out


def fit_with_nuisances(corners, fixed: dict, nuisances: list, shape, use_redundancy: bool = True,
                       quantile: float = 0.999):
    """Fit ``shape`` to the corners with the named error terms, estimating the nuisance parameters
    from the fit's redundancy where the first fit is plausible.

    Args:
        corners: (K, 3) corners, m (already corrected by the nuisances' prior means).
        fixed: term name -> (3K, 3K) covariance: ``filter`` and ``placement`` weight the fit, the
            others (``scale_misalignment``) only widen its uncertainty.
        nuisances: ``[(name, B (3K, q), prior_sigma (q,)[, prior_mean (q,)]), ...]``: deviations from
            the values the corners were computed with (prior mean 0 unless given).
        shape: the shape name or :class:`~phonenav.shapes.Shape`.
        use_redundancy: estimate the nuisances from the fit (False: their priors are used as they are).
        quantile: the first fit's chi2 must be below this quantile of chi2(dof) for its residual
            to be trusted (a missed corner would otherwise be read as a time offset).

    Returns:
        ``(fit, CornerErrors, mean (q,), cov (q, q), state)``: the final
        :class:`~phonenav.geometry.ShapeFit` on the corrected corners, its terms, the nuisances'
        posterior and ``"used"`` (the fit refined them), ``"implausible"`` (the first fit's chi2 was
        beyond ``quantile``: the priors kept) or ``"prior"`` (no redundancy, or not asked).
    """
    from .geometry import measure_corners
    from .quantiles import chi2_ppf

    P = np.asarray(corners, float)
    weight = sum(fixed[n] for n in ("filter", "placement") if n in fixed)
    other = weight + sum(v for n, v in fixed.items() if n not in ("filter", "placement"))
    nuisances = [tuple(n) + (None,) * (4 - len(n)) for n in nuisances]
    blocks = [np.asarray(B, float).reshape(3 * P.shape[0], -1) for _, B, _, _ in nuisances]
    sig = np.concatenate([np.broadcast_to(np.asarray(n[2], float), (b.shape[1],)) for n, b in zip(nuisances, blocks)]) \
        if nuisances else np.zeros(0)
    m0 = np.concatenate([np.broadcast_to(np.asarray(0.0 if n[3] is None else n[3], float), (b.shape[1],))
                         for n, b in zip(nuisances, blocks)]) if nuisances else np.zeros(0)
    Ball = np.hstack(blocks) if blocks else np.zeros((3 * P.shape[0], 0))

    def moved(nu):
        shift = (Ball @ nu).reshape(P.shape) if blocks else np.zeros_like(P)
        return P - (shift - shift[0])  # relative to the first corner, the n frame's origin

    prior = (Ball * sig**2) @ Ball.T if blocks else 0.0
    P0 = moved(m0)
    fit0 = measure_corners(P0, weight, shape, extra_cov=other - weight + prior)
    mean, cov, state = m0, np.diag(sig**2), "prior"
    plausible = fit0.chi2 is None or fit0.dof is None or fit0.dof <= 0 or fit0.chi2 <= chi2_ppf(quantile, fit0.dof)
    if not use_redundancy or fit0.design is None or fit0.fitted_corners is None or not np.any(sig > 0):
        state = "prior"
    elif not plausible:
        state = "implausible"
    else:
        r = (P0 - fit0.fitted_corners).reshape(-1)
        dm, cov = nuisance_update(r, fit0.design, other, Ball, sig)
        mean, state = m0 + dm, "used"
    terms = dict(fixed)
    for n, T in zip(nuisances, split_nuisance(blocks, cov)):
        terms[n[0]] = T
    sens = {n[0]: b for n, b in zip(nuisances, blocks)}
    extra = sum(v for n, v in terms.items() if n not in ("filter", "placement"))
    fit = measure_corners(moved(mean), weight, shape, extra_cov=None if isinstance(extra, int) else extra)
    return fit, CornerErrors(terms, sens), mean, cov, state


def offset_before_filter(imu, profile, estimate: bool, estimator) -> OffsetPosterior:
    """The profile's prior on the time offset times the moves' estimate: what to shift the gyro by.

    Args:
        imu: the recording (calibrated, not yet shifted).
        profile: the sensor profile (its ``accel_gyro_offset`` prior).
        estimate: estimate from the moves (False: the prior alone).
        estimator: ``estimator(imu) -> TimeOffset`` (:func:`phonenav.timealign.estimate_time_offset`).
    """
    mu0, s0 = offset_prior(profile)
    post = OffsetPosterior(prior_s=mu0, prior_sigma_s=s0)
    if estimate:
        est = estimator(imu)
        post.moves_s, post.moves_sigma_s, post.n_moves = est.offset_s, est.sigma_s, est.n_moves
    post.applied_s, post.applied_sigma_s = combine(mu0, s0, post.moves_s, post.moves_sigma_s)
    post.offset_s, post.sigma_s = post.applied_s, post.applied_sigma_s
    return post


def calibration_gain_notice(fit, if_calibrated: dict | None, ratio: float) -> Notice | None:
    """``calibration-gain``: what a calibration would bring the sides' sigma to, when it is below ``ratio`` of today's.

    The sides are the fitted length, width (height) of a rectangle or box, else the corner-to-corner sides.

    Args:
        fit: the :class:`~phonenav.geometry.ShapeFit` measured.
        if_calibrated: :attr:`CornerErrors.if_calibrated` (None: no line).
        ratio: the fraction below which it is worth saying (0..1).
    """
    if not if_calibrated:
        return None
    names = [q for q in ("length", "width", "height") if getattr(fit, f"{q}_sigma") is not None and fit.shape.is_cuboid]
    now = [getattr(fit, f"{q}_sigma") for q in names] or list(fit.sides_sigma)
    then = [if_calibrated[f"{q}_sigma_m"] for q in names] or list(if_calibrated["sides_sigma_m"])
    a, b = float(np.median(now)), float(np.median(then))
    if not (a > 0 and b < ratio * a):
        return None
    return Notice("calibration-gain", f"calibrating this phone (`phonenav calibrate` on a 12-pose recording, then "
                  f"--profile) would bring the sides' sigma from ~{a * 1e3:.1f} mm to ~{b * 1e3:.1f} mm (median): the "
                  "accelerometer's scale and misalignment and the time offset would then be known", "info")


def _if_calibrated(corners, fixed, nuisances, sh, config, B, profile, offset) -> dict:
    """The same fit with the sigmas a calibration typically leaves (:func:`phonenav.characterize.calibrated_counterpart`)."""
    from .sensors import calibrated_counterpart
    from .corner_errors import sensor_sigma_vector

    cal = calibrated_counterpart(profile)
    fixed = dict(fixed, scale_misalignment=(B * sensor_sigma_vector(cal) ** 2) @ B.T)
    sd = cal.accel_gyro_offset_sigma if offset.moves_rejected else \
        combine(0.0, cal.accel_gyro_offset_sigma, offset.moves_s, offset.moves_sigma_s)[1]
    nuisances = [(n[0], n[1], [sd] if n[0] == "time_offset" else n[2]) + tuple(n[3:]) for n in nuisances]
    fit, *_ = fit_with_nuisances(corners, fixed, nuisances, sh, use_redundancy=config.time_align)
    out: dict[str, object] = {"profile": cal.name, "sides_sigma_m": [float(x) for x in fit.sides_sigma]}
    for q in ("length", "width", "height", "area", "volume"):
        v = getattr(fit, f"{q}_sigma")
        if v is not None:
            out[f"{q}_sigma" + ("_m2" if q == "area" else "_m3" if q == "volume" else "_m")] = float(v)
    return out


def corners_fit(imu, sh, config, found, sol, pick, R_corner, profile, original_profile, offset, rerun=None):
    """The corners of a measurement, their error terms and the shape's fit; completes ``offset``.

    Args:
        imu: the recording the filter ran on.
        sh: the :class:`~phonenav.shapes.Shape`.
        config: the :class:`~phonenav.measure.MeasureConfig`.
        found: the :class:`~phonenav.rests.RestResult`.
        sol: the filter's :class:`~phonenav.eskf.Solution`.
        pick: (K,) the rests used as corners.
        R_corner: (K, 3, 3) the attitude at the corners.
        profile: the profile the filter used (after noise adaptation).
        original_profile: the profile as given (its priors, its calibration).
        offset: the :class:`OffsetPosterior` of :func:`offset_before_filter`, completed here.
        rerun: ``rerun(gyro) -> (K, 3)`` corners of the filter run again on a perturbed gyro.

    Returns:
        ``(fit, CornerErrors)``.
    """
    from .corner_errors import (lever_arm_jacobian, offset_corner_jacobian, refine_gyro_columns, sensor_error_jacobian,
                                sensor_sigma_vector)

    zupt = list(found.zupt_rests)
    rows = (3 * pick[:, None] + np.arange(3)).ravel()  # the picked rests' rows of the joint covariance
    corners = np.asarray(sol.corners, float)[pick]
    fixed = {"filter": np.asarray(sol.corner_cov, float)[np.ix_(rows, rows)]}
    K3 = len(rows)
    place = np.zeros((K3, K3))
    if config.placement_sigma > 0:
        place = place + config.placement_sigma**2 * np.eye(K3)
    if found.hold_variance:  # a hand-held corner: the phone at mid-rest is off its corner by the hand's hold
        place = place + np.kron(np.diag([found.hold_variance[k] for k in pick]), np.eye(3))
    fixed["placement"] = place
    idx = np.array([[zupt[k].i_start, zupt[k].i_end - 1] for k in pick])
    B, refined = None, []
    if config.unobservable:
        B = sensor_error_jacobian(sol.t, sol.R, imu.accel, imu.gyro, idx)
        sig = sensor_sigma_vector(profile)
        if rerun is not None and config.sensor_refine_share < 1.0:
            w_ref = np.mean(np.vstack([imu.gyro[r.i_start:r.i_end] for r in zupt]), axis=0)
            refined = refine_gyro_columns(B, sig, fixed["filter"], corners, imu.gyro, w_ref, rerun,
                                          config.sensor_refine_share)
        fixed["scale_misalignment"] = (B * sig**2) @ B.T
    J = offset_corner_jacobian(sol.t, sol.R, imu.accel, imu.gyro, idx)
    nuisances = [("time_offset", J[:, None], [offset.applied_sigma_s])]
    for j, k in enumerate(pick):  # a hand-held corner: where the tremor had the phone at that sample, undone
        off = found.hold_offset[k] if found.hold_offset else None
        if off is not None:
            corners[j] = corners[j] - R_corner[j] @ off
    if config.lever_arm is not None:
        corners = corners - np.einsum("kij,j->ki", R_corner, np.asarray(config.lever_arm, float))
    else:
        arm, arm_sigma = lever_arm_prior(original_profile)
        if np.any(arm != 0):
            corners = corners - np.einsum("kij,j->ki", R_corner, arm)
        nuisances.append(("lever_arm", lever_arm_jacobian(R_corner), [arm_sigma] * 3))
    fit, errors, mean, cov, state = fit_with_nuisances(corners, fixed, nuisances, sh, use_redundancy=config.time_align)
    if state == "implausible" and offset.applied_sigma_s < offset.prior_sigma_s:
        # the shape disagrees with the moves' estimate (a hand whose translation the moves' polynomial
        # does not follow biases it): set it aside and let the shape speak under the profile's prior
        alt = [("time_offset", J[:, None], [offset.prior_sigma_s], [offset.prior_s - offset.applied_s])] + nuisances[1:]
        again = fit_with_nuisances(corners, fixed, alt, sh, use_redundancy=config.time_align)
        if again[4] == "used":
            fit, errors, mean, cov, state = again
            nuisances, offset.moves_rejected = alt, True
    if B is not None:
        errors.sensitivity["scale_misalignment"], errors.refined = B, refined
        if not original_profile.calibration:
            errors.if_calibrated = _if_calibrated(corners, fixed, nuisances, sh, config, B, profile, offset)
    offset.fit_used = state == "used" and offset.applied_sigma_s > 0
    offset.offset_s = offset.applied_s + float(mean[0])
    offset.sigma_s = float(np.sqrt(max(cov[0, 0], 0.0)))
    offset.measured = offset.sigma_s <= config.offset_measured_sigma_s
    G = np.atleast_2d(fit.gradients["sides"])
    T = errors.terms["time_offset"]
    offset.side_cost_m = float(np.sqrt(max(np.max(np.einsum("ki,ij,kj->k", G, T, G)), 0.0)))
    return fit, errors


__all__ = ["TERMS", "TERM_WORDS", "combine", "nuisance_update", "OffsetPosterior", "offset_prior", "lever_arm_prior",
           "CornerErrors", "dominant", "lever_arm_notice", "split_nuisance", "fit_with_nuisances", "offset_before_filter",
           "corners_fit", "calibration_gain_notice"]
