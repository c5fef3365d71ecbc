"""The measuring chain, as one function: ImuData -> rests -> filter + smoother -> geometry.

Used by ``phonenav measure``, ``phonenav demo`` and the accuracy studies; no file IO here.
"""

from __future__ import annotations

import numpy as np

from .frames import quat_to_dcm
from .geometry import (SHAPES, Measurement, ShapeError, check_rest_count, measure_corners,
                       sensor_error_covariance, sensor_error_note)
from .data import ImuData

#: Rests whose detector confidence is below this get a warning.
LOW_CONFIDENCE = 0.5

#: Zero-velocity updates are applied only this far (s) inside each detected rest (see :func:`trim_rests`).
REST_MARGIN_S = 0.1

#: Two rests closer than this (s) are one corner with a jolt between them (a tap on the screen to
#: start or stop the logger, a knock on the table): no hand moves a phone between corners so fast.
JOLT_MAX_S = 0.35

#: A merged jolt that moved the phone by more than this (m) gets a warning.
JOLT_MAX_SHIFT_M = 0.005


#: The recording's own noise may exceed the profile's by this factor before the profile is adapted.
NOISE_TOLERANCE = 1.3


def adapt_noise(imu: ImuData, profile):
    """The profile, with its white-noise densities raised to this recording's where it is noisier.

    A profile that claims less noise than the phone has would make the rest detector find no rest
    and the filter report sigmas that are too small. Per sensor, the per-sample sigma ``s`` of the
    quietest windows (:func:`phonenav.rests.estimate_noise`, white-equivalent) is compared with
    the profile's ``sqrt(N^2 fs + LSB^2/12)``; above ``NOISE_TOLERANCE`` times it, the density
    becomes ``N = sqrt((s^2 - LSB^2/12) / fs)``. Returns ``(profile, warnings)``.
    """
    from dataclasses import replace

    from .rests import estimate_noise

    data = estimate_noise(imu)
    model = estimate_noise(imu, profile=profile)
    fs = imu.rate_hz
    changes, warnings = {}, []
    for which, s_data, s_model in (("accel", data.sigma_accel, model.sigma_accel),
                                   ("gyro", data.sigma_gyro, model.sigma_gyro)):
        if s_model <= 0.0:  # a noise-free profile is taken at its word
            continue
        ratio = s_data / s_model
        if ratio > NOISE_TOLERANCE:
            lsb = getattr(profile, f"{which}_resolution")
            changes[f"{which}_noise_density"] = float(np.sqrt(max(s_data**2 - lsb**2 / 12.0, 0.0) / fs))
            label = "accelerometer" if which == "accel" else "gyroscope"
            warnings.append(f"the {label} is {ratio:.1f} times noisier than the profile '{profile.name}' says: "
                            "its noise density is taken from the recording's rests (characterise the phone "
                            "and pass --profile for the rest of its error model)")
    if not changes:
        return profile, warnings
    sources = dict(getattr(profile, "sources", {}) or {})
    sources.update({k: "measured in the recording's rests" for k in changes})
    return replace(profile, sources=sources, **changes), warnings


#: A phone's IMU is typically this far (m) from a corner of the phone (half a diagonal).
TYPICAL_LEVER_ARM_M = 0.07

#: Warn when an unknown lever arm could move a corner by more than this (m).
LEVER_ARM_WARN_M = 0.001


def contact_points(corners: np.ndarray, R_nb: np.ndarray, lever_arm) -> np.ndarray:
    """Corners of the object from the IMU's rest positions: ``c_k = p_k - R_nb,k @ r_b``.

    ``r_b`` (body frame, m) points from the phone's point that touches the corners to the IMU.
    The attitude error (~1 mrad in yaw over a run) moves ``R r_b`` by ~0.1 mm for a 7 cm lever
    arm, well below the corners' own sigma, so the covariance is left as it is.
    """
    r_b = np.asarray(lever_arm, float).reshape(3)
    return np.asarray(corners, float) - np.einsum("kij,j->ki", np.asarray(R_nb, float), r_b)


def heading_spread(R_nb: np.ndarray) -> float:
    """Largest rotation (rad) about the vertical between any rest attitude and the first one."""
    x = np.asarray(R_nb, float)[:, :2, 0]
    yaw = np.unwrap(np.arctan2(x[:, 1], x[:, 0]))
    return float(np.max(np.abs(yaw - yaw[0]))) if len(yaw) else 0.0


#: Shortest rest (s) the protocol can count on; the detector's own minimum is shorter.
MIN_PROTOCOL_REST_S = 0.5


def _check_long_enough(imu: ImuData, shape: str) -> None:
    """ShapeError when the recording cannot hold the shape's rests at all (a truncated export)."""
    from .geometry import REQUIRED_RESTS

    need = REQUIRED_RESTS[shape]
    if imu.duration < need * MIN_PROTOCOL_REST_S:
        raise ShapeError(f"the recording is only {imu.duration:.2f} s long: the {shape} needs {need} rests "
                         "of ~2 s and the moves between them (truncated export?)")


def _count_fits(rests, shape: str) -> bool:
    try:
        check_rest_count(len(group_jolts(list(rests))), shape)
    except ShapeError:
        return False
    return True


def _detect_without_velocity_check(imu: ImuData, rest_config, profile):
    """Rest detection with the velocity/jump check between rests switched off (a fallback)."""
    from dataclasses import replace

    from .rests import RestConfig, detect_rests

    return detect_rests(imu, config=replace(rest_config or RestConfig(), p_velocity=0.0), profile=profile)


def group_jolts(rests, max_gap_s: float = JOLT_MAX_S) -> list[list[int]]:
    """Consecutive rests separated by less than ``max_gap_s`` of motion, as groups of indices.

    Each group is one corner of the protocol; a group of two or more means the phone was jolted
    while it lay there (it is still filtered as separate rests, with no ZUPT during the jolt).
    """
    groups: list[list[int]] = []
    for k, r in enumerate(rests):
        if groups and r.t_start - rests[groups[-1][-1]].t_end < max_gap_s:
            groups[-1].append(k)
        else:
            groups.append([k])
    return groups


def trim_rests(rests, t: np.ndarray, margin_s: float = REST_MARGIN_S) -> list:
    """Rests shortened by ``margin_s`` at every edge that touches a move (not the recording's ends).

    A detector's window reaches a few tens of ms into the slow ends of a move; a zero-velocity
    update there pins a phone that still creeps (a minimum-jerk move covers ``~10 eps^3`` of its
    length in the last fraction ``eps`` of its time) and shortens every side. Each rest keeps at
    least its middle half.
    """
    n = len(t)
    ns = int(round(margin_s / np.median(np.diff(t)))) if n > 1 else 0
    out = []
    for k, r in enumerate(rests):
        a, b = int(r.i_start), int(r.i_end)
        keep = max((b - a) // 4, 1)
        if k > 0:
            a += min(ns, keep)
        if k < len(rests) - 1:
            b -= min(ns, keep)
        out.append(_with_bounds(r, a, b, t))
    return out


def _with_bounds(r, a: int, b: int, t: np.ndarray):
    from dataclasses import replace

    n = len(t)
    a = min(max(a, 0), n - 1)
    b = min(max(b, a + 1), n)
    return replace(r, i_start=a, i_end=b, t_start=float(t[a]), t_end=float(t[b - 1]))


def refine_rests(imu: ImuData, rests, window_s: float = 0.05, p_false: float = 1e-3) -> list:
    """Rests cut back to where the data agree with the still core (middle half) of each rest.

    Per sample ``d_j = |f_j - f_core|^2 / s_f^2 + |w_j - w_core|^2 / s_w^2`` (core means, per-axis
    noise variances from the core), averaged over ``window_s``: chi2(6 m)/m for a still phone.
    Each edge moves inward past the last window above the ``1 - p_false`` quantile, so a rest that
    a detector let run into the slow end or start of a move is not used for zero-velocity updates
    there. The core itself is always kept.
    """
    from scipy import stats

    t, f, w = imu.t, imu.accel, imu.gyro
    m = max(int(round(window_s * imu.rate_hz)), 1)
    thr = stats.chi2.ppf(1.0 - p_false, 6 * m) / m
    out = []
    for r in rests:
        a, b = int(r.i_start), int(r.i_end)
        q = (b - a) // 4
        c0, c1 = a + q, b - q
        if c1 - c0 < 8:
            out.append(r)
            continue
        sf = np.maximum(f[c0:c1].var(axis=0).mean(), 1e-12)
        sw = np.maximum(w[c0:c1].var(axis=0).mean(), 1e-16)
        d = (((f[a:b] - f[c0:c1].mean(axis=0)) ** 2).sum(1) / sf
             + ((w[a:b] - w[c0:c1].mean(axis=0)) ** 2).sum(1) / sw)
        cs = np.concatenate([[0.0], np.cumsum(d)])
        win = (cs[m:] - cs[:-m]) / m  # window starting at each sample of the rest
        bad = win > thr
        head = np.flatnonzero(bad[: c0 - a])
        tail = np.flatnonzero(bad[max(c1 - a - m + 1, 0):]) + max(c1 - a - m + 1, 0)
        a2 = a + (int(head[-1]) + m if head.size else 0)
        b2 = a + (int(tail[0]) if tail.size else b - a)
        out.append(_with_bounds(r, min(a2, c0), max(b2, c1), t))
    return out


def _attitude(sol, n: int) -> np.ndarray:
    """(N, 3, 3) smoothed ``R_nb`` of a Solution (from ``R`` or quaternions ``q``)."""
    R = getattr(sol, "R", None)
    if R is not None and np.shape(R) == (n, 3, 3):
        return np.asarray(R, float)
    return quat_to_dcm(np.asarray(sol.q, float))


def measure_imu(imu: ImuData, shape: str = "rectangle", profile=None, progress=None, *,
                rest_config=None, filter_config=None, rests=None, unobservable: bool = True,
                rest_margin_s: float = REST_MARGIN_S, noise_from_data: bool = True,
                lever_arm=None, placement_sigma: float = 0.0) -> Measurement:
    """Measure ``shape`` from one recording.

    Steps: :func:`phonenav.rests.detect_rests` (with the profile's noise levels), a rest count
    check (:class:`~phonenav.geometry.ShapeError` saying found vs needed, before any filtering),
    :func:`phonenav.eskf.run_filter` with the RTS smoother (``progress`` is passed on), then
    :func:`~phonenav.geometry.measure_corners` on the smoothed corners and their joint covariance
    (zero-velocity updates only where the data agree with the rest's still core,
    :func:`refine_rests`, and ``rest_margin_s`` inside that, :func:`trim_rests`)
    plus (``unobservable=True``) the scale-factor/misalignment covariance ZUPTs cannot observe
    (:func:`~phonenav.geometry.sensor_error_covariance`).

    ``rests``: use these instead of detecting them (e.g. the true rests in a study).
    ``noise_from_data``: raise the profile's noise densities to the recording's (:func:`adapt_noise`).
    ``lever_arm``: (3,) m, body frame, from the phone's point that touches the corners to the IMU;
    each corner becomes ``p_k - R_nb,k @ lever_arm`` (see :func:`contact_points`).
    ``placement_sigma``: 1-sigma (m, per axis) of putting the phone's point on each corner by
    hand, independent from corner to corner; added to the corners' covariance.
    The returned Measurement carries ``details``: ``solution``, ``rest_list``, ``imu``,
    ``filter_cov``, ``sensor_cov``, ``profile``.
    """
    from .eskf import run_filter
    from .rests import detect_rests

    if profile is None:
        from .imu import preset

        profile = preset("smartphone")
    if shape not in SHAPES:
        raise ShapeError(f"unknown shape {shape!r} (choose from {', '.join(SHAPES)})")
    if rests is None:
        _check_long_enough(imu, shape)
    noise_warnings = []
    if noise_from_data:
        profile, noise_warnings = adapt_noise(imu, profile)
    rest_warnings = []
    if rests is None:
        rests = detect_rests(imu, config=rest_config, profile=profile)
        if not _count_fits(rests, shape):
            retry = _detect_without_velocity_check(imu, rest_config, profile)
            if _count_fits(retry, shape) and len(retry) > len(rests):
                rest_warnings.append(
                    f"{len(retry) - len(rests)} rest(s) were found only without the detector's velocity "
                    "check (a large accelerometer bias turning with the phone, or a very slow move): "
                    "check the rest times")
                rests = retry
    rests = list(rests)
    groups = group_jolts(rests)
    try:
        check_rest_count(len(groups), shape)
    except ShapeError as exc:
        if rests:
            when = ", ".join(f"{r.t_start - imu.t[0]:.1f}-{r.t_end - imu.t[0]:.1f} s" for r in rests[:12])
            raise ShapeError(f"{exc} [rests at {when}{', ...' if len(rests) > 12 else ''}]") from None
        raise
    if filter_config is None:
        from .eskf import FilterConfig

        # the scale/misalignment errors are added below as one correlated draw per recording;
        # the filter's white-noise stand-in for them would count them twice
        filter_config = FilterConfig(unmodelled=not unobservable)
    zupt_rests = trim_rests(refine_rests(imu, rests), imu.t, rest_margin_s) if rest_margin_s > 0 else rests
    sol = run_filter(imu, zupt_rests, profile, config=filter_config, smooth=True, progress=progress)
    # one corner per group: its longest rest
    pick = np.array([max(g, key=lambda k: rests[k].t_end - rests[k].t_start) for g in groups])
    sel = (3 * pick[:, None] + np.arange(3)).ravel()
    corners = np.asarray(sol.corners, float)[pick]
    C = np.asarray(sol.corner_cov, float)[np.ix_(sel, sel)]
    extra = None
    if unobservable:
        idx = np.array([[zupt_rests[k].i_start, zupt_rests[k].i_end - 1] for k in pick])
        t = np.asarray(getattr(sol, "t", imu.t), float)
        n = t.shape[0]
        if n == len(imu.t):
            accel, gyro = imu.accel, imu.gyro
        else:  # solution on another time base: nearest input samples
            j = np.clip(np.searchsorted(imu.t, t), 0, len(imu.t) - 1)
            accel, gyro = imu.accel[j], imu.gyro[j]
            idx = np.clip(np.searchsorted(t, imu.t[np.clip(idx, 0, len(imu.t) - 1)]), 0, n - 1)
        extra = sensor_error_covariance(t, _attitude(sol, n), accel, gyro, idx, profile)
    R_corner = _attitude(sol, len(sol.t))[np.asarray(sol.corner_index)[pick]]
    if lever_arm is not None:
        corners = contact_points(corners, R_corner, lever_arm)
    turn = heading_spread(R_corner)
    if placement_sigma > 0:
        C = C + placement_sigma**2 * np.eye(C.shape[0])
    t0 = float(imu.t[0])
    spans = [[rests[g[0]].t_start - t0, rests[g[-1]].t_end - t0] for g in groups]
    m = measure_corners(corners, C, shape, extra_cov=extra, rests=spans)
    all_corners = np.asarray(sol.corners, float)
    for g in groups:
        if len(g) > 1:
            shift = max(float(np.linalg.norm(all_corners[k] - all_corners[g[0]])) for k in g)
            gaps = ", ".join(f"{rests[k].t_end - t0:.2f}-{rests[k + 1].t_start - t0:.2f} s" for k in g[:-1])
            m.warnings.append(f"a jolt while the phone lay on a corner ({gaps}; e.g. a tap on the screen) split "
                              f"its rest; used as one corner (the phone shifted {shift * 1e3:.1f} mm)")
            if shift > JOLT_MAX_SHIFT_M:
                m.warnings.append(f"the jolt at {gaps} moved the phone by {shift * 1e3:.1f} mm: "
                                  "check that it stayed on its corner")
    m.warnings.extend(noise_warnings + rest_warnings)
    if lever_arm is None:
        worst = 2.0 * np.sin(turn / 2.0) * TYPICAL_LEVER_ARM_M
        if worst > LEVER_ARM_WARN_M:
            m.warnings.append(
                f"the phone's heading changed by up to {np.degrees(turn):.1f} deg between corners: unless the "
                f"IMU sits at the phone's point that touches the corners, corners may be off by up to "
                f"{worst * 1e3:.1f} mm (IMU {TYPICAL_LEVER_ARM_M * 100:.0f} cm away); keep the phone pointing "
                "the same way, or pass --lever-arm")
    note = sensor_error_note(profile) if unobservable else None
    if note:
        m.warnings.append(note)
    for k, r in enumerate(rests):
        if r.confidence < LOW_CONFIDENCE:
            m.warnings.append(f"rest {k + 1} ({r.t_start - t0:.1f}-{r.t_end - t0:.1f} s) is doubtful "
                              f"(confidence {r.confidence:.2f}): the phone may not have been still")
    for w in imu.meta.get("warnings", []):
        m.warnings.append(str(w))
    m.details.update(solution=sol, rest_list=rests, imu=imu, filter_cov=C, sensor_cov=extra, profile=profile)
    return m
