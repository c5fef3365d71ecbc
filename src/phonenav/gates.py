"""Plausibility gates of a hand-held measurement: is this recording a measurement at all?

Each gate compares a physical quantity of the solved recording with a limit in
:class:`phonenav.measure.MeasureConfig` (move length in s, speed in m/s, motion outside the rests
in s, polygon closure in m, noise against the profile, heading turn in deg) and returns a
:class:`~phonenav.data.Notice`: severity ``"unreliable"`` (the number is kept, JSON
``"reliable": false``) or a refusal (:class:`phonenav.measure.NotAMeasurement`, exit code 3).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .data import ImuData, Notice
from .shapes import Shape

if TYPE_CHECKING:
    from .measure import MeasureConfig


def _yaw(R_nb: np.ndarray) -> np.ndarray:
    x = np.asarray(R_nb, float)[:, :2, 0]
    return np.unwrap(np.arctan2(x[:, 1], x[:, 0]))


def plausibility(imu: ImuData, sh: Shape, config: MeasureConfig, found, sol, R_corner, fit, original_profile):
    """The plausibility gates of a hand-held measurement: ``(refusals, notices)``.

    Refused (:class:`NotAMeasurement`): a move longer than ``refuse_move_s``, a smoothed speed
    above ``max_speed_m_s`` between the first and last rest (a vehicle). Unreliable (the number is
    kept, JSON ``"reliable": false``): a move longer than ``max_move_s``; motion longer than
    ``max_edge_motion_s`` before the first or after the last rest (open shapes); a polygon that
    does not close; rests ``max_noise_ratio`` times noisier than the profile; a heading change
    above ``max_heading_turn_deg`` between consecutive corners. A warning: a path leg that bends
    more than ``path_bend_m`` from straight.

    Args:
        imu: the recording.
        sh: the shape.
        config: the limits.
        found: the :class:`phonenav.rests.RestResult`.
        sol: the filter's Solution.
        R_corner: (K, 3, 3) attitude at the corners.
        fit: the :class:`~phonenav.geometry.ShapeFit`.
        original_profile: the profile before noise adaptation.
    """
    refuse, out = [], []
    t0, t_end = float(imu.t[0]), float(imu.t[-1])
    rests = found.rests
    corners = [rests[k] for k in found.corners]
    groups = found.groups
    moves = [(rests[groups[k][-1]].t_end, rests[groups[k + 1][0]].t_start) for k in range(len(groups) - 1)]
    longest = max((b - a for a, b in moves), default=0.0)
    if longest > config.refuse_move_s:
        refuse.append(Notice("move-far-too-long", f"a move between rests lasts {longest:.0f} s (a hand moves the phone "
                             f"between corners in 1-3 s; over {config.refuse_move_s:.0f} s the phone was carried or "
                             "in a vehicle)", "unreliable"))
    elif longest > config.max_move_s:
        out.append(Notice("move-too-long", f"a move between rests lasts {longest:.1f} s: errors grow as T^1.5 "
                          f"(and faster), keep moves under {config.max_move_s:.0f} s (rest on every corner)", "unreliable"))
    i0, i1 = corners[0].i_start, corners[-1].i_end
    speed = np.linalg.norm(np.asarray(sol.v, float)[i0:i1], axis=1)
    top = float(speed.max()) if speed.size else 0.0
    if top > config.max_speed_m_s:
        refuse.append(Notice("too-fast", f"the phone moved at up to {top:.1f} m/s (a hand-held measurement stays "
                             f"below {config.max_speed_m_s:g} m/s: in a vehicle?)", "unreliable"))
    head = rests[0].t_start - t0
    tail = t_end - rests[-1].t_end
    severity = "warning" if sh.exact else "unreliable"
    if head > config.max_edge_motion_s:
        out.append(Notice("motion-before-first-rest", f"the phone moved for {head:.1f} s before the first rest: "
                          "that part is not measured (start the recording with the phone still on A)", severity))
    if tail > config.max_edge_motion_s:
        out.append(Notice("motion-after-last-rest", f"the phone moved for {tail:.1f} s after the last rest "
                          f"(recording {imu.duration:.1f} s): that part is not measured; end with a rest", severity))
    if sh.name == "polygon":
        K = fit.n_rests
        d = fit.corners[-1] - fit.corners[0]
        rows = np.r_[np.arange(3 * K - 3, 3 * K), np.arange(3)]
        Cd = fit.corner_cov[np.ix_(rows, rows)]
        A = np.hstack([np.eye(3), -np.eye(3)])
        m2 = float(d @ np.linalg.solve(A @ Cd @ A.T + 1e-12 * np.eye(3), d))
        if np.linalg.norm(d) > config.closure_min_m and m2 > 16.27:  # chi2(3) 99.9 %
            out.append(Notice("polygon-not-closed", f"the last rest is {np.linalg.norm(d) * 1e3:.0f} mm from the first: "
                              "a polygon ends back on its first corner (the area is of a polygon that does not "
                              "close; --shape path measures an open path)", "unreliable"))
    if found.noise_data is not None and original_profile is not None:
        from .rests import noise_from_profile

        model = noise_from_profile(original_profile, imu.rate_hz, found.noise_data.gyro_bias)
        for which, label in (("accel", "accelerometer"), ("gyro", "gyroscope")):
            s_data, s_model = getattr(found.noise_data, f"sigma_{which}"), getattr(model, f"sigma_{which}")
            if s_model > 0 and s_data / s_model > config.max_noise_ratio:
                out.append(Notice("noise-far-above-profile", f"the {label} is {s_data / s_model:.0f} times noisier "
                                  f"than the profile '{original_profile.name}' says (limit {config.max_noise_ratio:g}): "
                                  "not a phone lying still at its rests, or the wrong profile", "unreliable"))
    turns = np.degrees(np.abs(np.diff(_yaw(R_corner))))
    if turns.size and turns.max() > config.max_heading_turn_deg:
        k = int(np.argmax(turns))
        names = sh.corner_labels(fit.n_rests)
        out.append(Notice("heading-turn", f"the phone turned {turns[k]:.0f} deg between {names[k]} and {names[k + 1]} "
                          f"(over {config.max_heading_turn_deg:g} deg: keep it pointing the same way)", "unreliable"))
    out += fit_gate(sh, config, fit)
    if sh.name == "path":
        out += path_leg_gates(sh, config, found, sol, fit)
    return refuse, out


def fit_gate(sh: Shape, config: MeasureConfig, fit) -> list[Notice]:
    """A shape fit far outside its own model: the corners are not of this shape (unreliable).

    Under the fit's model (corners = the shape + Gaussian errors of the joint covariance) its
    chi-square follows chi2(dof). A chi-square whose upper tail probability is below
    ``config.fit_refuse_p`` (5.7e-7: as rare as a 5-sigma Gaussian deviation, either side) is
    not a measurement with large errors but no measurement of the shape at all: a missed or
    extra corner, corners out of order, an object that is not the shape, or a recording that
    is no measuring run. The limit comes from the distribution, so it holds for any shape and
    degrees of freedom.

    Args:
        sh: the shape.
        config: holds ``fit_refuse_p``.
        fit: the :class:`~phonenav.geometry.ShapeFit` (shapes without a fit model have ``chi2`` None).
    """
    if fit.chi2 is None or not fit.dof or not np.isfinite(fit.chi2):
        return []
    from .quantiles import chi2_isf

    limit = float(chi2_isf(config.fit_refuse_p, fit.dof))
    if fit.chi2 <= limit:
        return []
    return [Notice("fit-far-outside-model", f"the corners are not those of a {sh.name}: the fit's chi2 = "
                   f"{fit.chi2:.0f} for {fit.dof} degrees of freedom is beyond the fit's 5-sigma limit {limit:.1f}: "
                   f"a corner missed, added or out of order ({sh.order}), "
                   f"or the object is not a {sh.name}", "unreliable")]


def path_leg_gates(sh: Shape, config: MeasureConfig, found, sol, fit) -> list[Notice]:
    """Path legs whose smoothed track strays from the straight segment between their rests.

    The path's leg is the straight distance between two rests; where the track between them goes
    further than ``config.path_bend_m`` from that segment - sideways (a bend) or along it (beyond
    an end: out and back) - the leg is not the way the phone went (a warning).

    Args:
        sh: the shape (a path).
        config: holds ``path_bend_m``.
        found: the :class:`phonenav.rests.RestResult`.
        sol: the filter's Solution.
        fit: the :class:`~phonenav.geometry.ShapeFit`.
    """
    out = []
    names = sh.corner_labels(fit.n_rests)
    rests = found.rests
    corners = [rests[k] for k in found.corners]
    P = np.asarray(sol.p, float)
    ends = np.asarray(sol.corners, float)[list(found.corners)]
    for k in range(len(corners) - 1):
        a, b = corners[k].i_end, corners[k + 1].i_start
        if b <= a:
            continue
        u = ends[k + 1] - ends[k]
        n = float(np.linalg.norm(u))
        rel = P[a:b] - ends[k]
        along = np.clip(rel @ (u / n), 0.0, n) if n > 1e-9 else np.zeros(len(rel))
        near = np.outer(along, u / n) if n > 1e-9 else np.zeros_like(rel)
        dist = np.linalg.norm(rel - near, axis=1)
        j = int(np.argmax(dist))
        if dist[j] > config.path_bend_m:
            leg = f"{names[k]}->{names[k + 1]}"
            past = n > 1e-9 and (along[j] <= 0.0 or along[j] >= n)
            how = "beyond an end of" if past else "away from"
            out.append(Notice("path-bends", f"the path from {names[k]} to {names[k + 1]} goes {dist[j] * 100:.0f} cm "
                              f"{how} the straight line between them: {leg} ({n * 1e3:.0f} mm) is the straight "
                              "distance between the rests, not the way the phone went; rest at the corner to "
                              "measure each leg"))
    return out
