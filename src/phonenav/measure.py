"""Measure an object in one call: ``measure(recording, shape, config) -> MeasureResult``.

The chain: read (:func:`phonenav.io.read_recording`, unless an :class:`~phonenav.data.ImuData` is
given) -> rests (:func:`phonenav.rests.find_rests`: detection, refinement, jolts, the noise estimate,
one corner per jolt group) -> error-state filter + RTS smoother with zero-velocity
updates (:func:`phonenav.eskf.run_filter`) -> corners and their joint covariance, the lever arm
from the phone's touching point to its IMU (:func:`contact_points`), the scale/misalignment
covariance ZUPTs cannot observe (:func:`phonenav.geometry.sensor_error_covariance`), the user's
placement sigma -> the shape's fit (:func:`phonenav.geometry.measure_corners`).

All policy numbers live in a frozen :class:`MeasureConfig`; every warning is a
:class:`~phonenav.data.Notice` with a stable code. The level frame n (:mod:`phonenav.frames`): x = the phone's right
(levelled) at the first rest, z up, y = z x x (there is no magnetometer, so no east or north).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .data import ImuData, Notice, RecordingError, unique_notices
from .frames import GRAVITY
from .geometry import FitField, ShapeFit, measure_corners, sensor_error_note
from .jsonout import JsonOutput
from .uncertainty import (TERM_WORDS, TERMS, calibration_gain_notice, corners_fit, lever_arm_notice, lever_arm_prior,
                          offset_before_filter)
from .gates import plausibility
from .sensors import DEFAULT_PROFILE
from .shapes import NAMES, Shape, ShapeError, get_shape

if TYPE_CHECKING:
    from .eskf import FilterConfig, Solution
    from .io import ReadOptions
    from .rests import RestConfig, RestResult
    from .sensors import SensorProfile
    from .uncertainty import CornerErrors, OffsetPosterior

#: The level frame n (:mod:`phonenav.frames`) as the chain fixes its heading, in words, for JSON,
#: tables and plots.
FRAME = "x = the phone's right at the first rest (levelled), z up, y = z cross x (no magnetometer: not east/north)"


class NotAMeasurement(ValueError):
    """The recording is readable but fails a plausibility gate: no number is a measurement (exit 3).

    Args:
        source: the recording.
        notices: the refusing :class:`~phonenav.data.Notice` objects (severity ``"unreliable"``).
    """

    def __init__(self, source: str, notices):
        self.source = source
        self.notices = list(notices)
        super().__init__(f"{source}: not a hand-held measurement: " + "; ".join(n.message for n in self.notices))

    @property
    def codes(self) -> list[str]:
        """The refusing notices' codes."""
        return [n.code for n in self.notices]


@dataclass(frozen=True)
class MeasureConfig:
    """Everything :func:`measure` decides with, in one frozen value.

    Args:
        shape: a name from :data:`phonenav.shapes.NAMES`.
        profile: a :class:`~phonenav.imu.SensorProfile`, a preset name or a profile JSON path.
        rest: :class:`phonenav.rests.RestConfig` for the rest detector (None: its default).
        filter: :class:`phonenav.eskf.FilterConfig` (None: the default, without the filter's
            white-noise stand-in for scale errors when ``unobservable`` adds them exactly).
        read: reader options for a path (:class:`phonenav.io.ReadOptions`, or a dict of its fields).
        lever_arm: (3,) m, phone axes, from the phone's point touching the corners to its IMU;
            None when unknown.
        placement_sigma: 1-sigma (m, per axis, independent per corner) of putting the phone on
            each corner by hand.
        unobservable: add the scale/misalignment covariance that zero-velocity updates cannot see.
        noise_from_data: raise the profile's noise densities to the recording's where it is noisier.
        jolt_max_shift_m: a jolt on a corner that moved the phone by more than this (m) gets a notice.
        typical_lever_arm_m: how far (m) a phone's IMU typically sits from its corner, for the
            notice when the lever arm is unknown.
        lever_arm_warn_m: warn when an unknown lever arm could move a corner by more than this, m.
        min_protocol_rest_s: shortest rest (s) the protocol can count on (a recording shorter than
            this times the shape's rests is refused before any filtering).
        max_move_s: a hand-held move between corners longer than this (s) is not reliable.
        refuse_move_s: a move longer than this (s) is refused (a phone carried around, a vehicle).
        max_speed_m_s: a smoothed speed above this (m/s) between the first and last rest is refused.
        max_edge_motion_s: motion longer than this (s) before the first or after the last rest:
            unreliable for open shapes (part of the path is not measured), a warning otherwise.
        closure_min_m: a polygon whose last rest is further than this (m) from its first, and
            further than its uncertainty allows (chi2(3), 99.9 %), does not close: unreliable.
        max_noise_ratio: rests noisier than this many times the profile: unreliable.
        max_heading_turn_deg: a heading change above this (deg) between consecutive corners: unreliable.
        path_bend_m: a path leg whose track goes further than this (m) from the straight segment
            between its rests (sideways, or out beyond an end and back) gets a notice.
        fit_refuse_p: a shape fit whose chi-square has an upper tail probability below this under
            its own model (chi2(dof)) is no measurement of the shape: unreliable (5.7e-7: a
            5-sigma event).
        time_align: estimate the accelerometer-gyro time offset from the recording (the moves'
            tilts, :mod:`phonenav.timealign`, and the shape's redundancy, :mod:`phonenav.uncertainty`).
            Either way the profile's prior on it is used: the gyro is shifted by the posterior mean
            before anything else and the corners carry its sigma.
        offset_warn_s: a measured time offset above this magnitude (s) gets the ``time-offset`` notice.
        offset_measured_sigma_s: an offset known to this 1-sigma (s) or better counts as measured;
            above it the notice ``time-offset-marginalised`` says what the prior costs.
        calibration_gain_ratio: an uncalibrated profile whose sides' sigma a calibration would bring
            below this fraction of today's gets the ``calibration-gain`` notice (0..1).
        sensor_refine_share: a gyro scale/misalignment element whose analytic share of a side's
            variance exceeds this (0..1) has its sensitivity recomputed through the filter
            (:func:`phonenav.corner_errors.refine_gyro_columns`; 1: never).
        lever_arm_dominates: when the lever arm is unknown (the profile's ``lever_arm_sigma``) and its
            term is more than this fraction of a quantity's variance, ``lever-arm-dominates`` says so.
        gravity: local gravity, m/s^2 (e.g. :func:`phonenav.frames.local_gravity` of the site's
            latitude and height). None: for a calibrated profile the rests' own specific force,
            ``|mean f|`` over each rest averaged over the rests (the corrected data's; a tremor
            averages out of the mean); for an uncalibrated one :data:`phonenav.frames.GRAVITY`,
            because its ``|f|`` carries the accelerometer's bias and scale (tens of mg, 100 times
            the spread of gravity over the Earth) and the filter's bias state must take those,
            not gravity. A given ``filter`` keeps its own ``g`` unless this is set.
    """

    shape: str = "box"
    profile: SensorProfile | str = DEFAULT_PROFILE
    rest: RestConfig | None = None
    filter: FilterConfig | None = None
    read: ReadOptions | dict[str, Any] | None = None
    lever_arm: tuple[float, float, float] | None = None
    placement_sigma: float = 0.0
    unobservable: bool = True
    noise_from_data: bool = True
    jolt_max_shift_m: float = 0.005
    typical_lever_arm_m: float = 0.07
    lever_arm_warn_m: float = 0.001
    min_protocol_rest_s: float = 0.5
    max_move_s: float = 10.0
    refuse_move_s: float = 60.0
    max_speed_m_s: float = 3.0
    max_edge_motion_s: float = 5.0
    closure_min_m: float = 0.01
    max_noise_ratio: float = 5.0
    max_heading_turn_deg: float = 90.0
    path_bend_m: float = 0.05
    fit_refuse_p: float = 5.7e-7
    time_align: bool = True
    gravity: float | None = None
    offset_warn_s: float = 0.003
    offset_measured_sigma_s: float = 0.0015
    lever_arm_dominates: float = 0.5
    sensor_refine_share: float = 0.02
    calibration_gain_ratio: float = 0.8

    def __post_init__(self):
        get_shape(self.shape)
        for name in ("min_protocol_rest_s", "max_move_s", "refuse_move_s", "max_speed_m_s", "max_edge_motion_s",
                     "closure_min_m", "max_noise_ratio", "max_heading_turn_deg", "path_bend_m",
                     "jolt_max_shift_m", "typical_lever_arm_m", "lever_arm_warn_m", "offset_warn_s",
                     "offset_measured_sigma_s", "lever_arm_dominates", "sensor_refine_share",
                     "calibration_gain_ratio"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} {value!r}: give a finite number >= 0")
        if not (isinstance(self.fit_refuse_p, float) and 0.0 < self.fit_refuse_p < 1.0):
            raise ValueError(f"fit_refuse_p {self.fit_refuse_p!r}: give a probability in (0, 1)")
        if self.lever_arm is not None:
            arm = tuple(float(x) for x in np.asarray(self.lever_arm, float).reshape(-1))
            if len(arm) != 3 or not all(math.isfinite(x) for x in arm):
                raise ValueError(f"lever arm {self.lever_arm}: give 3 finite numbers, m")
            if math.hypot(*arm) > 0.5:
                raise ValueError(f"lever arm {' '.join(f'{x:g}' for x in arm)} m (length {math.hypot(*arm):.3g} m): "
                                 "a phone's IMU is within 0.5 m of its corner (give metres, not mm)")
            object.__setattr__(self, "lever_arm", arm)
        if not (math.isfinite(self.placement_sigma) and 0.0 <= self.placement_sigma < 0.1):
            raise ValueError(f"placement sigma {self.placement_sigma:g}: give metres, from 0 to 0.1")
        for name in ("lever_arm_dominates", "sensor_refine_share", "calibration_gain_ratio"):
            if getattr(self, name) > 1.0:
                raise ValueError(f"{name} {getattr(self, name)!r}: a fraction of the variance, 0..1")
        if self.gravity is not None and not (math.isfinite(self.gravity) and 9.7 <= self.gravity <= 9.9):
            raise ValueError(f"gravity {self.gravity:g} m/s^2: local gravity on Earth is 9.7-9.9 m/s^2")


@dataclass(repr=False)
class MeasureResult(JsonOutput):
    """The result of :func:`measure`: the numbers, and everything they came from.

    Quantities (``length``, ``width``, ``height``, ``area``, ``volume``, each with ``_sigma``;
    ``corners``, ``sides``, ``sides_sigma``, ``chi2``, ``dof``, ``n_rests``) read through to ``fit``.

    Args:
        source: the file measured (or the recording's ``meta["source"]``).
        config: the :class:`MeasureConfig` used.
        shape: the :class:`~phonenav.shapes.Shape` measured.
        fit: the :class:`~phonenav.geometry.ShapeFit` of the corners.
        rests_s: (K, 2) each corner's rest, [start, end] s from the recording start.
        recording: the :class:`~phonenav.data.ImuData` measured (None when built from corners).
        rests: the :class:`phonenav.rests.RestResult` (every rest, jolt groups, ZUPT windows, noise).
        solution: the filter/smoother :class:`phonenav.eskf.Solution` (None when built from corners).
        profile: the sensor profile used (after noise adaptation).
        filter_cov: (3K, 3K) the corners' covariance from the smoother, m^2.
        sensor_cov: (3K, 3K) the unobservable scale/misalignment covariance added, m^2, or None.
        time_offset: the :class:`phonenav.uncertainty.OffsetPosterior` of the accelerometer-gyro time
            offset (prior, the moves' estimate, the shape fit's, what was applied).
        errors: the corners' covariance as named terms (:class:`phonenav.uncertainty.CornerErrors`).
        budget: per quantity (and side ``"A->B"``), each term's share of its sigma, m (or m^2, m^3),
            from :meth:`~phonenav.uncertainty.CornerErrors.budget`.
        warnings: :class:`~phonenav.data.Notice` objects; severity ``"unreliable"`` marks a number
            that is not a measurement.
    """

    source: str
    config: MeasureConfig
    shape: Shape
    fit: ShapeFit
    rests_s: np.ndarray
    recording: ImuData | None = None
    rests: RestResult | None = None
    solution: Solution | None = None
    profile: SensorProfile | None = None
    filter_cov: np.ndarray | None = None
    sensor_cov: np.ndarray | None = None
    warnings: list[Notice] = field(default_factory=list)
    time_offset: OffsetPosterior | None = None
    errors: CornerErrors | None = None
    budget: dict[str, dict[str, float]] | None = None

    corners: ClassVar[FitField[np.ndarray]] = FitField()
    corner_cov: ClassVar[FitField[np.ndarray]] = FitField()
    sides: ClassVar[FitField[np.ndarray]] = FitField()
    sides_sigma: ClassVar[FitField[np.ndarray]] = FitField()
    length: ClassVar[FitField[float | None]] = FitField()
    length_sigma: ClassVar[FitField[float | None]] = FitField()
    width: ClassVar[FitField[float | None]] = FitField()
    width_sigma: ClassVar[FitField[float | None]] = FitField()
    height: ClassVar[FitField[float | None]] = FitField()
    height_sigma: ClassVar[FitField[float | None]] = FitField()
    area: ClassVar[FitField[float | None]] = FitField()
    area_sigma: ClassVar[FitField[float | None]] = FitField()
    volume: ClassVar[FitField[float | None]] = FitField()
    volume_sigma: ClassVar[FitField[float | None]] = FitField()
    fitted_corners: ClassVar[FitField[np.ndarray | None]] = FitField()
    chi2: ClassVar[FitField[float | None]] = FitField()
    dof: ClassVar[FitField[int | None]] = FitField()
    n_rests: ClassVar[FitField[int]] = FitField()
    closure_m: ClassVar[FitField[float | None]] = FitField()

    @classmethod
    def from_corners(cls, corners, corner_cov, shape: str = "box", rests_s=None) -> "MeasureResult":
        """A result from corners alone (no recording, no filter): for studies and the report's tests.

        Args:
            corners: (K, 3) corners, m.
            corner_cov: (3K, 3K) their joint covariance, m^2.
            shape: shape name.
            rests_s: (K, 2) rest intervals, s, or None.
        """
        fit = measure_corners(corners, corner_cov, shape)
        K = fit.n_rests
        spans = np.full((K, 2), np.nan) if rests_s is None else np.asarray(rests_s, float).reshape(K, 2)
        return cls("<corners>", MeasureConfig(shape=fit.shape.name), fit.shape, fit, spans,
                   filter_cov=fit.corner_cov, warnings=list(fit.notices))

    @property
    def reliable(self) -> bool:
        """False when any notice says the number is not a measurement (severity ``"unreliable"``)."""
        return not any(n.severity == "unreliable" for n in self.warnings)

    @property
    def codes(self) -> list[str]:
        """The notices' codes, in order."""
        return [n.code for n in self.warnings]

    @property
    def labels(self) -> list[str]:
        """Corner labels (A, B, ..., A')."""
        return self.shape.corner_labels(self.fit.n_rests)

    def to_dict(self) -> dict:
        """The ``measure`` JSON as a dict: quantities in SI with ``_sigma``, ``corner_cov_m2`` (the
        corners' (3K, 3K) joint covariance, m^2, rows ``A_x, A_y, A_z, B_x, ...`` in ``frame``),
        ``rests_s``, ``frame``, ``reliable`` with its ``reasons``, ``warnings`` as ``{code, severity,
        message}``, the time offset and the sigma budget (schema: ``data_files/schema/measure.json``)."""
        d = self.fit.quantities_json()
        d["corner_cov_m2"] = np.asarray(self.fit.corner_cov, float).tolist()
        d["corner_labels"] = list(self.labels)
        d["rests_s"] = [[None if not np.isfinite(x) else float(x) for x in row] for row in self.rests_s]
        d["frame"] = FRAME
        d["reliable"] = self.reliable
        d["reasons"] = [n.message for n in self.warnings if n.severity == "unreliable"]
        d["warnings"] = [n.to_dict() for n in self.warnings]
        if self.time_offset is not None:
            d.update(self.time_offset.to_json_dict())
        if self.errors is not None and self.errors.if_calibrated:
            d["if_calibrated"] = dict(self.errors.if_calibrated)
        if self.budget is not None:
            d["sigma_budget"] = {"terms": {t: TERM_WORDS[t] for t in TERMS},
                                 "quantities": {k: {t: v for t, v in e.items()} for k, e in self.budget.items()}}
        return d

    def summary(self, truth: dict | None = None) -> str:
        """The human summary: dimensions +- 1 sigma (mm, cm^2, litres), sides, rests, warnings.

        Args:
            truth: optional true values under the JSON names (``length_m``, ...) to show the error.
        """
        from .summary import summary_lines

        return "\n".join(summary_lines(self, truth))

    def _repr_html_(self) -> str:
        from .summary import summary_html

        return summary_html(self)

    def __repr__(self) -> str:
        return f"<MeasureResult {self.shape.name}, {self.fit.n_rests} corners, {self.numbers_line()}, source {self.source!r}>"

    def numbers_line(self) -> str:
        """The measured quantities in one line, mm (cm^2, litres) +- 1 sigma, e.g. ``length 399.0 +- 1.4 mm``."""
        f = self.fit
        parts = []
        for name in ("length", "width", "height"):
            v = getattr(f, name, None)
            if v is not None:
                parts.append(f"{name} {v * 1e3:.1f} +- {getattr(f, name + '_sigma') * 1e3:.1f} mm")
        if f.volume is not None and f.volume_sigma is not None:
            parts.append(f"volume {f.volume * 1e3:.3g} +- {f.volume_sigma * 1e3:.2g} l")
        elif f.area is not None and f.area_sigma is not None:
            parts.append(f"area {f.area * 1e4:.4g} +- {f.area_sigma * 1e4:.2g} cm^2")
        if not parts and len(f.sides):
            parts.append("sides " + ", ".join(f"{s * 1e3:.1f}" for s in f.sides) + " mm")
        return ", ".join(parts) + ("" if self.reliable else " (NOT RELIABLE)")


# ---------------------------------------------------------------------------------------------
# pieces of the chain


def contact_points(corners: np.ndarray, R_nb: np.ndarray, lever_arm) -> np.ndarray:
    """Corners of the object from the IMU's rest positions: ``c_k = p_k - R_nb,k @ r_b``.

    The attitude error (~1 mrad in yaw over a run) moves ``R r_b`` by ~0.1 mm for a 7 cm lever
    arm, well below the corners' own sigma, so the covariance is left as it is.

    Args:
        corners: (K, 3) IMU positions at the rests, m, n frame.
        R_nb: (K, 3, 3) attitude at the rests.
        lever_arm: (3,) ``r_b``, m, body frame, from the phone's touching point to the IMU.
    """
    r_b = np.asarray(lever_arm, float).reshape(3)
    return np.asarray(corners, float) - np.einsum("kij,j->ki", np.asarray(R_nb, float), r_b)


def heading_spread(R_nb: np.ndarray) -> float:
    """Largest rotation (rad) about the vertical between any rest attitude and the first one.

    Args:
        R_nb: (K, 3, 3) attitudes.
    """
    x = np.asarray(R_nb, float)[:, :2, 0]
    yaw = np.unwrap(np.arctan2(x[:, 1], x[:, 0]))
    return float(np.max(np.abs(yaw - yaw[0]))) if len(yaw) else 0.0


def rests_gravity(imu: ImuData, rests) -> float:
    """Local gravity (m/s^2) from the recording itself: ``|mean f|`` over each rest, averaged
    over the rests with their durations as weights.

    At rest ``f = -R_bn g_n``, so ``|f| = g`` up to the accelerometer's residual bias and scale
    along the vertical, which the filter's bias state takes up as long as the phone keeps its
    attitude; a hand's tremor averages out of the mean vector.

    Args:
        imu: the (calibrated) recording.
        rests: rests with ``i_start``/``i_end`` sample indices.
    """
    g = [(np.linalg.norm(imu.accel[r.i_start:r.i_end].mean(axis=0)), r.i_end - r.i_start)
         for r in rests if r.i_end > r.i_start]
    if not g:
        return GRAVITY
    values, weights = np.array(g).T
    return float(np.average(values, weights=weights))


def _profile(spec: SensorProfile | str) -> SensorProfile:
    from .io import resolve_profile

    return resolve_profile(spec)


def _read(source, options) -> ImuData:
    from .io import ReadOptions, read_recording

    if isinstance(options, dict):
        options = ReadOptions(**options)
    return read_recording(source, options)


def _check_long_enough(imu: ImuData, shape: Shape, min_rest_s: float) -> None:
    need = shape.n_rests
    if imu.duration < need * min_rest_s:
        raise ShapeError(f"the recording is only {imu.duration:.2f} s long: the {shape.name} needs {need} rests "
                         "of ~2 s and the moves between them (truncated export?)")


def _jolt_notices(rests, groups, positions, t0: float, max_shift_m: float) -> list[Notice]:
    out = []
    for g in groups:
        if len(g) > 1:
            shift = max(float(np.linalg.norm(positions[k] - positions[g[0]])) for k in g)
            gaps = ", ".join(f"{rests[k].t_end - t0:.2f}-{rests[k + 1].t_start - t0:.2f} s" for k in g[:-1])
            out.append(Notice("jolt-on-corner", f"a jolt while the phone lay on a corner ({gaps}; e.g. a tap on the "
                              f"screen) split its rest; used as one corner (the phone shifted {shift * 1e3:.1f} mm)",
                              "info"))
            if shift > max_shift_m:
                out.append(Notice("jolt-moved-phone", f"the jolt at {gaps} moved the phone by {shift * 1e3:.1f} mm: "
                                  "check that it stayed on its corner"))
    return out


# ---------------------------------------------------------------------------------------------
# the one call


def measure(source, shape: str | None = None, config: MeasureConfig | None = None, *,
            rests=None, progress=None) -> MeasureResult:
    """Measure an object from a phone recording: rests -> filter + smoother -> the shape's fit.

    Args:
        source: a recording path (folder, .zip, CSV/JSON; format detected) or an :class:`ImuData`.
        shape: a shape name (:data:`phonenav.shapes.NAMES`); None takes ``config.shape``.
        config: a :class:`MeasureConfig` (default: ``MeasureConfig()``, the ``uncalibrated-phone`` profile).
        rests: use these rests (:class:`phonenav.rests.Rest`, in order) instead of detecting them,
            e.g. the true rests in a study.
        progress: optional ``progress(stage, fraction)`` callable for the filter.

    Returns:
        A :class:`MeasureResult`.

    Raises:
        RecordingError: the file cannot be read, or its rests do not fit the shape (a path source;
            the message names the file).
        ShapeError: the rests do not fit the shape (an ImuData source).
    """
    config = config or MeasureConfig()
    if shape is not None and shape != config.shape:
        config = replace(config, shape=shape)
    sh = get_shape(config.shape)
    if isinstance(source, ImuData):
        return _measure_imu(source, sh, config, rests, progress)
    from .io.outputs import as_path

    source = as_path(source)  # str, bytes or os.PathLike
    imu = _read(source, config.read)
    try:
        return _measure_imu(imu, sh, config, rests, progress, name=str(source))
    except ShapeError as exc:
        raise RecordingError(str(source), str(exc)) from None


def _measure_imu(imu: ImuData, sh: Shape, config: MeasureConfig, rests, progress, name: str | None = None):
    from .eskf import FilterConfig, run_filter

    from .rests import find_rests

    from .sensors import apply_calibration
    from .timealign import estimate_time_offset, apply_time_offset

    profile = original_profile = _profile(config.profile)
    imu = apply_calibration(imu, profile)  # a calibrated profile corrects the data; its sigmas are the residuals
    offset = offset_before_filter(imu, profile, config.time_align, estimate_time_offset)
    if offset.applied_s != 0.0:
        imu = apply_time_offset(imu, offset.applied_s)
    if rests is None:
        _check_long_enough(imu, sh, config.min_protocol_rest_s)
    found = find_rests(imu, config.rest, profile=profile, n_expected=sh.n_rests, exact=sh.exact, rests=rests,
                       adapt_noise=config.noise_from_data)
    if found.profile is not None:  # the profile with its noise raised to the recording's
        profile = found.profile
    rest_list = list(found.rests)
    groups = [list(g) for g in found.groups]
    t0 = float(imu.t[0])
    try:
        sh.check_count(len(groups))
    except ShapeError as exc:
        if rest_list:
            when = ", ".join(f"{r.t_start - t0:.1f}-{r.t_end - t0:.1f} s" for r in rest_list[:12])
            raise ShapeError(f"{exc} [rests at {when}{', ...' if len(rest_list) > 12 else ''}]") from None
        raise
    # the scale/misalignment errors are added after the filter as one correlated draw per
    # recording; the filter's white-noise stand-in for them would count them twice
    zupt = list(found.zupt_rests)
    gravity = config.gravity
    if gravity is None:
        gravity = rests_gravity(imu, zupt) if original_profile.calibration else GRAVITY
    filter_config = config.filter or FilterConfig(unmodelled=not config.unobservable, g=gravity)
    if config.filter is not None and config.gravity is not None:
        filter_config = replace(filter_config, g=config.gravity)
    windows = found.windows
    sol = run_filter(imu, windows, profile, config=filter_config, smooth=True, progress=progress,
                     impacts=found.impacts)
    R_nb = sol.R  # computed once: (N, 3, 3)
    pick = np.asarray(found.corners, int)
    R_corner = R_nb[np.asarray(sol.corner_index)[pick]]
    def rerun(gyro):
        again = run_filter(dataclasses.replace(imu, gyro=gyro), windows, profile, config=filter_config, smooth=True,
                           impacts=found.impacts)
        return np.asarray(again.corners, float)[pick]

    fit, errors = corners_fit(imu, sh, config, found, sol, pick, R_corner, profile, original_profile, offset, rerun)
    filter_cov = errors.terms["filter"]
    sensor_cov = errors.terms.get("scale_misalignment")
    refuse, gates = plausibility(imu, sh, config, found, sol, R_corner, fit, original_profile)
    if refuse:
        raise NotAMeasurement(name or imu.source, refuse)
    notices = gates + list(fit.notices)
    notices += _jolt_notices(rest_list, groups, np.asarray(sol.corners, float), t0, config.jolt_max_shift_m)
    notices += [n for n in found.notices if n.code != "rest-doubtful"]
    turn = heading_spread(R_corner)
    budget = errors.budget(fit.gradients, sh.corner_labels(fit.n_rests))
    lever_sigma = lever_arm_prior(original_profile)[1]
    if config.lever_arm is None and lever_sigma > 0:
        note = lever_arm_notice(budget, lever_sigma, float(np.degrees(turn)), config.lever_arm_dominates)
        if note:
            notices.append(note)
    elif config.lever_arm is None:
        worst = 2.0 * np.sin(turn / 2.0) * config.typical_lever_arm_m
        if worst > config.lever_arm_warn_m:
            notices.append(Notice(
                "lever-arm-unknown",
                f"the phone's heading changed by up to {np.degrees(turn):.1f} deg between corners: unless the IMU "
                f"sits at the phone's point that touches the corners, corners may be off by up to {worst * 1e3:.1f} mm "
                f"(IMU {config.typical_lever_arm_m * 100:.0f} cm away); keep the phone pointing the same way, "
                "or pass --lever-arm"))
    note = sensor_error_note(profile) if config.unobservable else None
    if note:
        notices.append(note)
    notices += [n for n in found.notices if n.code == "rest-doubtful"]
    notices += imu.notices
    notices += offset.notices(config.offset_warn_s, original_profile.name)
    gain = calibration_gain_notice(fit, errors.if_calibrated, config.calibration_gain_ratio)
    if gain:
        notices.append(gain)
    return MeasureResult(source=name or imu.source, config=config, shape=sh, fit=fit,
                         rests_s=np.array(found.spans(t0), float), recording=imu, rests=found, solution=sol,
                         profile=profile, filter_cov=filter_cov, sensor_cov=sensor_cov, warnings=unique_notices(notices),
                         time_offset=offset, errors=errors, budget=budget)


__all__ = ["FRAME", "NotAMeasurement", "plausibility", "MeasureConfig", "MeasureResult", "measure", "contact_points", "heading_spread",
           "NAMES"]
