"""Multi-position calibration of the accelerometer (bias, scale, misalignment), the gyro bias and the
accelerometer-gyro time offset."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..data import ImuData, RecordingError
from ..jsonout import JsonOutput
from ..frames import GRAVITY, GRAVITY_UNKNOWN_LATITUDE
from ..sensors import SensorProfile, preset
from ..sensors.calibration import OFFSET_SESSION_SIGMA_S, RESIDUAL_FLOORS
from .result import AXES
from .stillness import standard_error_of_mean, window_stats

# ----------------------------------------------------------------------------- calibration


@dataclass
class StaticSegment:
    """A rest found in a recording: sample range ``[i0, i1)``, mean accel/gyro (3,), and the
    standard error of the accel mean (3,).

    Attributes:
        i0, i1: sample range ``[i0, i1)``.
        accel: (3,) mean specific force, m/s^2.
        gyro: (3,) mean rate, rad/s.
        accel_se: (3,) standard error of the accel mean, m/s^2.
    """

    i0: int
    i1: int
    accel: np.ndarray
    gyro: np.ndarray
    accel_se: np.ndarray


def find_static_segments(imu: ImuData, window_s: float = 0.5, min_s: float = 2.0) -> list[StaticSegment]:
    """Static segments by a variance test: windows whose accel and gyro std are below 3x the 10th
    percentile over the record (+ floors 0.01 m/s^2, 0.003 rad/s), runs of >= ``min_s``; one window
    trimmed at each end. Self-contained (does not depend on :mod:`phonenav.rests`).

    Args:
        imu: the recording.
        window_s: window of the variance test, s.
        min_s: shortest segment, s.
    """
    i0, am, asd, wm, wsd = window_stats(imu, window_s)
    ok = (asd < 3 * np.percentile(asd, 10) + 0.01) & (wsd < 3 * np.percentile(wsd, 10) + 0.003)
    segs = []
    k = 0
    W = len(ok)
    need = max(1, int(math.ceil(min_s / window_s)))
    while k < W:
        if not ok[k]:
            k += 1
            continue
        j = k
        while j < W and ok[j]:
            j += 1
        if j - k >= need + 2:
            a0, a1 = i0[k + 1], i0[j - 1]
            a = imu.accel[a0:a1]
            se = np.array([standard_error_of_mean(a[:, k], imu.rate_hz)[0] for k in range(3)])
            segs.append(StaticSegment(int(a0), int(a1), a.mean(axis=0), imu.gyro[a0:a1].mean(axis=0), se))
        k = j
    return segs


def group_poses(segs: list[StaticSegment], max_angle_deg: float = 10.0) -> list[list[StaticSegment]]:
    """Group rests by gravity direction: rests within ``max_angle_deg`` are one pose.

    Args:
        segs: the static segments.
        max_angle_deg: largest angle between gravity directions of one pose, deg.
    """
    poses: list[list[StaticSegment]] = []
    dirs: list[np.ndarray] = []
    for s in segs:
        u = s.accel / np.linalg.norm(s.accel)
        for p, d in zip(poses, dirs):
            if math.degrees(math.acos(np.clip(u @ d, -1, 1))) < max_angle_deg:
                p.append(s)
                break
        else:
            poses.append([s])
            dirs.append(u)
    return poses


@dataclass(repr=False)
class Calibration(JsonOutput):
    """Correction ``f = T (f_meas - b_a)``, ``w = w_meas - b_g`` (SI).

    ``accel_T`` is upper triangular: diagonal = 1/(1 + scale error), off-diagonal = misalignment
    (rad, small-angle; the rotation part of a misalignment is not observable from ``|f| = g`` and
    harmless - the accelerometer's frame is the one the filter levels at every rest); ``*_sigma``
    are 1-sigma of ``b_a`` (3,), of the T entries (3, 3), of ``b_g`` (3,). ``g`` (m/s^2) is the
    gravity the fit was made against and ``g_sigma`` its uncertainty (it scales every axis alike).

    Attributes:
        accel_bias: (3,) m/s^2.
        accel_T: (3, 3) correction matrix.
        gyro_bias: (3,) rad/s.
        accel_bias_sigma: (3,) m/s^2.
        accel_T_sigma: (3, 3).
        gyro_bias_sigma: (3,) rad/s.
        g: gravity used, m/s^2.
        n_poses: distinct orientations found.
        residual_rms: rms of ``|f| - g`` after correction, m/s^2.
        model: "diag" (bias + scale) or "full" (+ misalignment).
        notes: what was not observable, assumptions.
        g_sigma: 1-sigma of ``g``, m/s^2.
        accel_gyro_offset, accel_gyro_offset_sigma: the accelerometer-gyro time offset the pose
            changes show (gyro stamp minus accelerometer stamp, filter delays included) and its
            1-sigma, s (sigma infinite when the turns carry no information).
    """

    accel_bias: np.ndarray
    accel_T: np.ndarray
    gyro_bias: np.ndarray
    accel_bias_sigma: np.ndarray
    accel_T_sigma: np.ndarray
    gyro_bias_sigma: np.ndarray
    g: float = GRAVITY
    n_poses: int = 0
    residual_rms: float = 0.0
    model: str = "full"
    notes: list = field(default_factory=list)
    g_sigma: float = 0.0
    accel_gyro_offset: float = 0.0
    accel_gyro_offset_sigma: float = math.inf

    def apply(self, imu: ImuData) -> ImuData:
        """Corrected copy of ``imu``.

        Args:
            imu: a recording of the calibrated phone (same units and axes as the calibration's).
        """
        f = (imu.accel - self.accel_bias) @ self.accel_T.T
        w = imu.gyro - self.gyro_bias
        meta = {k: v for k, v in imu.meta.items() if k not in ("streams", "true_errors")}
        meta["notes"] = list(meta.get("notes", [])) + [f"calibrated ({self.model} accelerometer model, {self.n_poses} poses)"]
        return dataclasses.replace(imu, accel=f, gyro=w, meta=meta)

    def to_dict(self) -> dict:
        """JSON-able dict with a ``units`` block."""
        d = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            d[f.name] = v.tolist() if isinstance(v, np.ndarray) else v
        if not math.isfinite(self.accel_gyro_offset_sigma):
            d["accel_gyro_offset_sigma"] = None
        d["units"] = {"accel_bias": "m/s^2", "accel_T": "1", "gyro_bias": "rad/s", "g": "m/s^2", "g_sigma": "m/s^2",
                      "residual_rms": "m/s^2", "accel_gyro_offset": "s", "accel_gyro_offset_sigma": "s"}
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Calibration":
        """Inverse of :meth:`to_dict`.

        Args:
            d: as written by :meth:`to_dict` (``units`` ignored).
        """
        kw = {}
        for f in dataclasses.fields(cls):
            if f.name in d:
                v = d[f.name]
                kw[f.name] = np.asarray(v, float) if f.name in ("accel_bias", "accel_T", "gyro_bias", "accel_bias_sigma", "accel_T_sigma", "gyro_bias_sigma") else v
        if kw.get("accel_gyro_offset_sigma", 0.0) is None:
            kw["accel_gyro_offset_sigma"] = math.inf
        return cls(**kw)

    def to_profile_calibration(self) -> dict:
        """The ``SensorProfile.calibration`` entry (see :data:`phonenav.imu.CALIBRATION_KEYS`)."""
        return {
            "accel_bias": self.accel_bias.tolist(),
            "accel_matrix": self.accel_T.tolist(),
            "gyro_bias": self.gyro_bias.tolist(),
            "accel_bias_sigma": self.accel_bias_sigma.tolist(),
            "accel_matrix_sigma": self.accel_T_sigma.tolist(),
            "gyro_bias_sigma": self.gyro_bias_sigma.tolist(),
            "g": float(self.g),
            "g_sigma": float(self.g_sigma),
            "model": self.model,
            "n_poses": int(self.n_poses),
        }

    def to_profile(self, base: SensorProfile | None = None) -> SensorProfile:
        """The calibrated profile: ``base`` (default ``uncalibrated-phone``) carrying this correction
        in ``calibration`` (``measure --profile`` applies it to the data) and, as its sigmas, the
        uncertainty left after the correction: the fit's sigma, the gravity's ``g_sigma / g`` on the
        scale, floored at :data:`RESIDUAL_FLOORS`. What the poses could not observe keeps the base's
        sigma (misalignment with the 'diag' model). The gyro bias is subtracted, but its sigma stays
        the base's: it changes between sessions and the filter re-estimates it at every rest. The
        time offset becomes the profile's prior: the base's prior times the poses' estimate, with
        :data:`OFFSET_SESSION_SIGMA_S` added in quadrature (another session may move it).

        Args:
            base: profile whose noise model and other fields are kept.
        """
        if base is None:
            base = preset("uncalibrated-phone")
        src = dict(base.sources)
        scale = float(np.max(np.diag(self.accel_T_sigma)))
        upd = {
            "accel_bias_sigma": max(float(np.max(self.accel_bias_sigma)), RESIDUAL_FLOORS["accel_bias_sigma"]),
            "accel_scale_sigma": max(math.hypot(scale, self.g_sigma / self.g), RESIDUAL_FLOORS["accel_scale_sigma"]),
        }
        if self.model == "full":
            upd["accel_misalignment_sigma"] = max(float(np.max(self.accel_T_sigma[np.triu_indices(3, 1)])),
                                                  RESIDUAL_FLOORS["accel_misalignment_sigma"])
        for k in upd:
            src[k] = "measured (calibration residual, floored)"
        if math.isfinite(self.accel_gyro_offset_sigma):
            from ..uncertainty import combine  # noqa: PLC0415 - the Gaussian product, one definition

            mean, sd = combine(base.accel_gyro_offset, base.accel_gyro_offset_sigma,
                               self.accel_gyro_offset, self.accel_gyro_offset_sigma)
            upd["accel_gyro_offset"] = mean
            upd["accel_gyro_offset_sigma"] = math.hypot(sd, OFFSET_SESSION_SIGMA_S)
            src["accel_gyro_offset"] = src["accel_gyro_offset_sigma"] = (
                f"measured from the {self.n_poses} poses' turns ({self.accel_gyro_offset * 1e3:+.1f} +- "
                f"{self.accel_gyro_offset_sigma * 1e3:.1f} ms), with the prior and {OFFSET_SESSION_SIGMA_S * 1e3:g} ms "
                "between sessions")
        src["calibration"] = f"multi-position calibration, {self.n_poses} poses"
        notes = list(base.notes) + [f"multi-position calibration, {self.n_poses} poses, residual {self.residual_rms:.2g} m/s^2"] + list(self.notes)
        return dataclasses.replace(base, name=f"{base.name}-calibrated", sources=src, notes=notes,
                                   calibration=self.to_profile_calibration(), **upd)


_TRI = np.triu_indices(3, 1)


def _unpack(p: np.ndarray, full: bool) -> tuple[np.ndarray, np.ndarray]:
    T = np.diag(p[3:6])
    if full:
        T[_TRI] = p[6:9]
    return p[:3], T


def calibrate_multiposition(imu: ImuData, g: float | None = None, min_rest_s: float = 2.0, model: str = "auto",
                            g_sigma: float = 0.0, time_offset: bool = True) -> Calibration:
    """Multi-position calibration from a recording with rests in >= 6 orientations.

    Least squares ``|T (f_k - b)| = g`` over the rest means ``f_k`` (weighted by their standard
    errors; a pose visited twice gives two rests), ``T`` upper triangular (rotation about gravity
    is unobservable and removed that way). Gyro: bias = mean over the rests; its scale and
    misalignment need rotation and are not observable here.

    Gravity sets the scale: an error ``dg`` in ``g`` is a common scale error ``dg / g`` on every
    axis. Pass it from the site (:func:`phonenav.frames.local_gravity` of latitude and height,
    ~1e-5 relative); without it, the mid value of normal gravity, 9.8062 +- 0.026 m/s^2
    (equator..poles, :data:`phonenav.frames.GRAVITY_UNKNOWN_LATITUDE`), is used and its 0.27 %
    goes into the scale sigma. The rests' own ``|f|`` cannot serve here: it would absorb the
    common scale error the calibration is meant to find.

    Args:
        imu: the recording (SI units, the phone's axes), or its path (str, bytes or PathLike).
        g: local gravity, m/s^2, or None (latitude unknown, see above).
        min_rest_s: shortest rest counted, s (> 0).
        model: 'diag' (bias + scale, 6 unknowns, needs >= 6 poses covering +- each axis), 'full'
            (+ 3 misalignments, needs >= 10 poses including tilted ones), 'auto' (full when it
            is well conditioned).
        g_sigma: 1-sigma of ``g``, m/s^2 (ignored when ``g`` is None).
        time_offset: also estimate the accelerometer-gyro time offset from the turns between the
            poses (:func:`phonenav.timealign.estimate_time_offset` on the corrected data, the level of
            ``a_n`` free before and after each turn, as the residual bias points elsewhere after it).

    Raises:
        RecordingError: fewer than 6 orientations, or an axis never pointed both up and down.
        ValueError: a parameter out of range.
    """
    if not isinstance(imu, ImuData):
        from ..io import read_recording

        imu = read_recording(imu)
    if not (isinstance(min_rest_s, (int, float)) and math.isfinite(min_rest_s) and 0.0 < min_rest_s <= 600.0):
        raise ValueError(f"min_rest_s must be a number of seconds in (0, 600], got {min_rest_s!r}")
    if model not in ("auto", "diag", "full"):
        raise ValueError(f"model must be 'auto', 'diag' or 'full', got {model!r}")
    extra_notes = []
    if g is None:
        g, g_sigma = GRAVITY_UNKNOWN_LATITUDE
        extra_notes.append(f"local gravity not given: {g} +- {g_sigma} m/s^2 assumed (latitude unknown), "
                           f"a {100 * g_sigma / g:.2g} % common scale uncertainty; pass the latitude and height to remove it")
    if not (math.isfinite(g) and 9.7 <= g <= 9.9) or not (math.isfinite(g_sigma) and 0.0 <= g_sigma < 0.1):
        raise ValueError(f"gravity must be in [9.7, 9.9] m/s^2 with a sigma in [0, 0.1), got {g!r} +- {g_sigma!r}")
    src = imu.source
    segs = find_static_segments(imu, min_s=min_rest_s)
    poses = group_poses(segs)
    P = len(poses)
    if P < 6:
        raise RecordingError(src, f"found {P} orientation{'' if P == 1 else 's'} (rests of >= {min_rest_s:g} s), need >= 6: "
                                  "rest the phone still on each of its 6 faces in turn")
    # each rest is one observation |T (f_k - b)| = g; the pose count (rests grouped by gravity
    # direction) decides what is observable
    F = np.array([s.accel for s in segs])
    SE = np.array([s.accel_se for s in segs])
    u = F / np.linalg.norm(F, axis=1, keepdims=True)
    sig_r = np.maximum(np.sqrt(np.sum((u * SE) ** 2, axis=1)), 1e-6)

    def fit(full: bool):
        n = 9 if full else 6
        p0 = np.zeros(n)
        p0[3:6] = 1.0

        def res(p):
            b, T = _unpack(p, full)
            return (np.linalg.norm((F - b) @ T.T, axis=1) - g) / sig_r

        from scipy import optimize

        sol = optimize.least_squares(res, p0, method="lm" if len(F) >= n else "trf", x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14)
        return sol

    notes = extra_notes + ["gyro scale factor and misalignment are not observable from rests (need known rotations, e.g. a turntable)"]
    sol_d = fit(False)
    J = sol_d.jac
    sv = np.linalg.svd(J, compute_uv=False)
    if sv[-1] < 1e-8 * sv[0] or not sol_d.success:
        _, _, Vt = np.linalg.svd(J)
        bad = np.abs(Vt[-1]).reshape(2, 3).max(axis=0)
        ax = ", ".join(AXES[k] for k in range(3) if bad[k] > 0.3)
        raise RecordingError(src, f"bias and scale of axis {ax} not observable from these {P} poses: point that axis both up and down")
    use_full = False
    if model in ("auto", "full") and P >= 10:
        sol_f = fit(True)
        svf = np.linalg.svd(sol_f.jac, compute_uv=False)
        use_full = sol_f.success and svf[-1] > 1e-3 * svf[0]
        if model == "full" and not use_full:
            raise RecordingError(src, f"misalignment not observable from these {P} poses: add tilted poses (e.g. on edges)")
    elif model == "full":
        raise RecordingError(src, f"the full model (bias, scale, misalignment) needs >= 10 poses, found {P}")
    sol = sol_f if use_full else sol_d
    if not use_full:
        notes.append(f"accelerometer misalignment not observable from these {P} poses (add >= 4 tilted poses, e.g. on edges); kept 0")
    dof = len(F) - len(sol.x)
    chi2 = float(sol.fun @ sol.fun)
    infl = max(1.0, chi2 / dof) if dof > 0 else 1.0
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * infl
    except np.linalg.LinAlgError:
        cov = np.full((len(sol.x), len(sol.x)), np.nan)
    sd = np.sqrt(np.abs(np.diag(cov)))
    b, T = _unpack(sol.x, use_full)
    _, Ts = _unpack(sd, use_full)
    resid = np.linalg.norm((F - b) @ T.T, axis=1) - g
    if dof <= 0:
        notes.append("as many poses as unknowns: no redundancy, the sigmas come from the rests' noise only")
    # gyro bias: weighted mean over all rests; SE from the spread of rest means and their count
    wts = np.array([s.i1 - s.i0 for s in segs], float)
    G = np.array([s.gyro for s in segs])
    gb = np.average(G, axis=0, weights=wts)
    gse = np.sqrt(np.average((G - gb) ** 2, axis=0, weights=wts) / max(len(segs) - 1, 1))
    notes.append("gyro bias includes the earth-rate component (up to 7.3e-5 rad/s)")
    cal = Calibration(b, T, gb, sd[:3], Ts, gse, float(g), P, float(np.sqrt(np.mean(resid**2))), "full" if use_full else "diag",
                      notes, float(g_sigma))
    if time_offset:
        from ..timealign import estimate_time_offset  # noqa: PLC0415 - the moves' estimator, one definition

        est = estimate_time_offset(cal.apply(imu), g=float(g), levels=True)
        cal.accel_gyro_offset, cal.accel_gyro_offset_sigma = float(est.offset_s), float(est.sigma_s)
        if math.isfinite(est.sigma_s):
            notes.append(f"accelerometer-gyro time offset from the turns between poses: {est.offset_s * 1e3:+.1f} +- "
                         f"{est.sigma_s * 1e3:.1f} ms ({est.n_moves} turns)")
        else:
            notes.append("accelerometer-gyro time offset: the turns between poses carry no information about it")
    return cal
