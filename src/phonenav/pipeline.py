"""The measuring chain, as one function: ImuData -> rests -> filter + smoother -> geometry.

Used by ``phonenav measure``, ``phonenav demo`` and the accuracy studies; no file IO here.
"""

from __future__ import annotations

import numpy as np

from .frames import quat_to_dcm
from .geometry import (SHAPES, Measurement, ShapeError, check_rest_count, measure_corners,
                       sensor_error_covariance, sensor_error_note)
from .recording import ImuData

#: Rests whose detector confidence is below this get a warning.
LOW_CONFIDENCE = 0.5

#: Zero-velocity updates are applied only this far (s) inside each detected rest (see :func:`trim_rests`).
REST_MARGIN_S = 0.1


def trim_rests(rests, t: np.ndarray, margin_s: float = REST_MARGIN_S) -> list:
    """Rests shortened by ``margin_s`` at every edge that touches a move (not the recording's ends).

    A detector's window reaches a few tens of ms into the slow ends of a move; a zero-velocity
    update there pins a phone that still creeps (a minimum-jerk move covers ``~10 eps^3`` of its
    length in the last fraction ``eps`` of its time) and shortens every side. Each rest keeps at
    least its middle half.
    """
    from dataclasses import replace

    out = []
    n = len(t)
    ns = int(round(margin_s / np.median(np.diff(t)))) if n > 1 else 0
    for k, r in enumerate(rests):
        a, b = int(r.i_start), int(r.i_end)
        keep = max((b - a) // 4, 1)
        if k > 0:
            a += min(ns, keep)
        if k < len(rests) - 1:
            b -= min(ns, keep)
        a, b = min(a, n - 1), max(b, a + 1)
        out.append(replace(r, i_start=a, i_end=b, t_start=float(t[a]), t_end=float(t[b - 1])))
    return out


def _attitude(sol, n: int) -> np.ndarray:
    """(N, 3, 3) smoothed ``R_nb`` of a Solution (from ``R`` or quaternions ``q``)."""
    R = getattr(sol, "R", None)
    if R is not None and np.shape(R) == (n, 3, 3):
        return np.asarray(R, float)
    return quat_to_dcm(np.asarray(sol.q, float))


def measure_imu(imu: ImuData, shape: str = "rectangle", profile=None, progress=None, *,
                rest_config=None, filter_config=None, rests=None, unobservable: bool = True,
                rest_margin_s: float = REST_MARGIN_S) -> Measurement:
    """Measure ``shape`` from one recording.

    Steps: :func:`phonenav.rests.detect_rests` (with the profile's noise levels), a rest count
    check (:class:`~phonenav.geometry.ShapeError` saying found vs needed, before any filtering),
    :func:`phonenav.eskf.run_filter` with the RTS smoother (``progress`` is passed on), then
    :func:`~phonenav.geometry.measure_corners` on the smoothed corners and their joint covariance
    (zero-velocity updates only ``rest_margin_s`` inside each rest, :func:`trim_rests`)
    plus (``unobservable=True``) the scale-factor/misalignment covariance ZUPTs cannot observe
    (:func:`~phonenav.geometry.sensor_error_covariance`).

    ``rests``: use these instead of detecting them (e.g. the true rests in a study).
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
        rests = detect_rests(imu, config=rest_config, profile=profile)
    rests = list(rests)
    try:
        check_rest_count(len(rests), shape)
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
    zupt_rests = trim_rests(rests, imu.t, rest_margin_s) if rest_margin_s > 0 else rests
    sol = run_filter(imu, zupt_rests, profile, config=filter_config, smooth=True, progress=progress)
    corners = np.asarray(sol.corners, float)
    C = np.asarray(sol.corner_cov, float)
    extra = None
    if unobservable:
        idx = np.array([[r.i_start, r.i_end - 1] for r in zupt_rests])
        t = np.asarray(getattr(sol, "t", imu.t), float)
        n = t.shape[0]
        if n == len(imu.t):
            accel, gyro = imu.accel, imu.gyro
        else:  # solution on another time base: nearest input samples
            j = np.clip(np.searchsorted(imu.t, t), 0, len(imu.t) - 1)
            accel, gyro = imu.accel[j], imu.gyro[j]
            idx = np.clip(np.searchsorted(t, imu.t[np.clip(idx, 0, len(imu.t) - 1)]), 0, n - 1)
        extra = sensor_error_covariance(t, _attitude(sol, n), accel, gyro, idx, profile)
    t0 = float(imu.t[0])
    m = measure_corners(corners, C, shape, extra_cov=extra,
                        rests=[[r.t_start - t0, r.t_end - t0] for r in rests])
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
