"""The measuring chain, as one function: ImuData -> rests -> filter + smoother -> geometry.

Used by ``phonenav measure``, ``phonenav demo`` and the accuracy studies; no file IO here.
"""

from __future__ import annotations

import numpy as np

from .frames import quat_to_dcm
from .geometry import (SHAPES, Measurement, ShapeError, check_rest_count, measure_corners,
                       sensor_error_covariance, sensor_error_note)
from .data import ImuData
from .rests import (JOLT_MAX_S, LOW_CONFIDENCE, REST_MARGIN_S, find_rests, group_jolts,  # noqa: F401
                    refine_rests, trim_rests)

#: A merged jolt that moved the phone by more than this (m) gets a warning.
JOLT_MAX_SHIFT_M = 0.005


def adapt_noise(imu: ImuData, profile):
    """The profile, with its white-noise densities raised to this recording's where it is noisier.

    See :func:`phonenav.rests.adapt_profile`. Returns ``(profile, warnings)`` (message strings).
    """
    from .rests import adapt_profile, noise_from_data

    profile, notices = adapt_profile(profile, noise_from_data(imu), imu.rate_hz)
    return profile, [n.message for n in notices]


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
    from .geometry import REQUIRED_RESTS

    if profile is None:
        from .imu import preset

        profile = preset("smartphone")
    if shape not in SHAPES:
        raise ShapeError(f"unknown shape {shape!r} (choose from {', '.join(SHAPES)})")
    if rests is None:
        _check_long_enough(imu, shape)
    found = find_rests(imu, rest_config, profile=profile, n_expected=REQUIRED_RESTS[shape],
                       exact=shape in ("rectangle", "box"), rests=rests, adapt_noise=noise_from_data,
                       margin_s=rest_margin_s)
    profile = found.profile
    rests = list(found.rests)
    groups = [list(g) for g in found.groups]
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
    zupt_rests = list(found.zupt_rests)
    sol = run_filter(imu, zupt_rests, profile, config=filter_config, smooth=True, progress=progress)
    # one corner per group: its longest rest
    pick = np.array(found.corners)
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
    spans = found.spans(t0)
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
    m.warnings.extend(n.message for n in found.notices if n.code not in ("rest-doubtful", "jolt-merged"))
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
    m.warnings.extend(n.message for n in found.notices if n.code == "rest-doubtful")
    for w in imu.meta.get("warnings", []):
        m.warnings.append(str(w))
    m.details.update(solution=sol, rest_list=rests, imu=imu, filter_cov=C, sensor_cov=extra, profile=profile,
                     rest_result=found)
    return m
