"""The track job: ImuData -> stances or rests -> error-state filter + RTS smoother -> trajectory.

``track(imu, mount)`` navigates a whole walk or path and returns a :class:`TrackResult`: the
smoothed trajectory with its 1-sigma, the horizontal distance, the final displacement (the
loop-closure error when the walk returns to its start) with its covariance, the farthest point
from the start, the stances and notices.

Mounts:

- ``"foot"``: an IMU on a shoe (:mod:`phonenav.stance`). ZUPTs only where the foot's speed bound
  ``s_k`` (``|w| L`` and the deviation of ``|f|`` from gravity, less the white noise measured on
  the recording's own still parts) is below ``StanceConfig.zupt_speed``; each with the 1-sigma
  ``sqrt(sigma_0^2 + s_k^2/3)`` per axis (the stance-motion model), ``sigma_0`` (the sole's
  give) from the ZUPT innovations of a first pass (``E[nu^2] = H P H' + r``); no ZARU (the foot
  rolls on the ground); gyro bias from the first stand-still. The stances reported (heel strike to
  toe-off) are the runs where the smoothed speed stays below ``StanceConfig.contact_speed``.
  The swing's velocity error is white noise proportional to the dynamic specific force: the
  accelerometer's scale and misalignment (the profile's sigmas) and, in quadrature, what a real
  foot adds per stride beyond white noise (the sole's flex, dynamics the samples do not resolve,
  a still point that is not the IMU: ``TrackConfig.swing_noise``, fitted on development walks;
  the simulated walks of :mod:`phonenav.walk` draw the same error).
  Innovation monitoring (:mod:`phonenav.trackcheck`): per stance the NIS of its ZUPTs against
  chi-square, and the velocity the ZUPTs of a window remove in sum (a foot that moves while
  "still"): an inconsistent stance is inflated by its NIS and re-run, a window whose foot moves
  faster than the bound is cut there, both with a notice. Plausibility gates make the result
  ``reliable: false`` (sustained speed above a runner's, metres of height on a level walk,
  velocity errors per swing no foot makes: a gyro in other units, a sensor flipped).
- ``"table"``: a phone slid along a surface with stops (the ``measure --shape path`` case): the
  phone rest detector (:func:`phonenav.rests.find_rests`), ZUPT + ZARU, rest sigma 0.
- ``"hand"``: a phone carried with stops held in the hand: the phone rest detector with its noise
  scaled up (hand tremor), ZUPT with a sigma from the data, no ZARU.

What the zero-velocity updates observe, and what they do not: velocity (directly), roll and
pitch (through the horizontal velocity error that a tilt builds in ``dv/dt = -S(R f) eps``), the
vertical accelerometer bias and, with turns of the foot, the horizontal ones; the gyro biases'
horizontal parts. Yaw and the vertical gyro bias are *not* observable: the heading (``x`` = the
sensor's right - its x axis projected on the level plane - at the first rest, ``z`` up; no
magnetometer, never east/north) drifts as the vertical gyro bias integrates, and its sigma grows
as the model says. Height is not observable either: ``level_floor="on"`` adds a pseudo-measurement
``z = z_first`` (sigma ``level_floor_sigma``) at the middle of each stance; ``"auto"`` does so when
the unaided stance heights show a level walk (no stance-to-stance step above ``LEVEL_STEP_M``);
``"off"`` (the default) never: a gentle ramp looks level, and the aid would then give a
confidently wrong height (``tests/test_track.py`` measures it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from .data import ImuData, Notice, RecordingError, unique_notices
from .jsonout import JsonOutput
from .frames import dcm_to_euler
from .stance import Stance, StanceConfig, StanceStatistic, contact_phases, detect_stances, standstill_noise
from .walk import FOOT_SWING_NOISE

MOUNTS = ("foot", "hand", "table")
#: How a sample relates to the input between samples (:attr:`TrackConfig.inputs`).
INPUTS = ("auto", "point", "interval-mean")

#: Stance velocity sigma of the first pass, and the bounds of the one estimated from the data (m/s).
FIRST_PASS_SIGMA = 0.01
SIGMA_BOUNDS = (0.002, 0.1)
#: Bounds of the foot's still-sole sigma ``sigma_0`` fitted to a walk's stance innovations, m/s: the
#: lower one about the accelerometer's own velocity noise over one 100 Hz sample (a foot standing
#: still gives nothing more to fit below it).
STANCE_SIGMA_BOUNDS = (0.0005, 0.1)
#: ZUPT spacing inside a stance, s.
ZUPT_SPACING_S = 0.02
#: A stance-to-stance height change above this (m) is a step (stairs, kerb): no level-floor aid.
LEVEL_STEP_M = 0.08
#: Fewer stances than this, or a SHOE statistic whose two modes are closer than this (decades): not a walk.
MIN_STANCES = 3
MIN_SEPARATION = 1.0
#: Longest walk or path time without a stance before the result is called unreliable, s.
MAX_SWING_S = 3.0
#: 1-sigma per axis of the offset of the foot's still point (sole, heel or toe) from its IMU, m.
STILL_POINT_SIGMA_M = 0.03
#: Passes that estimate the stance and swing noise from their innovations.
NOISE_PASSES = 2
#: Innovation-monitoring passes at most (each may cut, drop or inflate ZUPT windows and re-run).
MONITOR_PASSES = 3
#: How the closure sigma is defined (the JSON says it).
CLOSURE_SIGMA = ("sqrt of the trace of the 2x2 horizontal covariance of the end position minus the start "
                 "position (the start is the origin: its error is 0 by definition); the RMS of the horizontal "
                 "closure error of a loop that returns exactly to its start. |error| <= 2 sigma holds for "
                 "95-98 % of such loops when the model is right; it does not include how far from its start "
                 "the walker actually stopped")


@dataclass
class TrackConfig:
    """Settings of :func:`track`; the defaults are the ones the README's numbers use.

    Attributes:
        stance: :class:`~phonenav.stance.StanceConfig` for the foot.
        zupt_sigma: the sole's residual velocity sigma ``sigma_0``, m/s, or None: from the data
            (foot, hand).
        swing_noise: relative density of the velocity noise a real foot's swing adds per unit of
            dynamic specific force, 1/sqrt(Hz) (foot), added in quadrature to the profile's
            accelerometer scale and misalignment; None: from the walk's own swing-end
            innovations (:func:`phonenav.tracknoise.swing_density`).
        level_floor: ``"auto"``, ``"on"`` or ``"off"`` (module docstring).
        level_floor_sigma: sigma of the level-floor pseudo-measurement, m.
        heading_hold: pin the yaw within each stance (off by default).
        gyro_bias_from_rest: start the gyro bias at the first rest's mean rate.
        sampling_error: the filter's sampling-error model (``FilterConfig.sampling_error``).
        monitor: innovation monitoring (inflate inconsistent stances, cut moving windows).
        nis_p: a stance is inconsistent when its NIS exceeds the chi-square quantile ``1 - nis_p``.
        max_speed: a sustained speed (over ``speed_window_s``) above this is not a walk, m/s.
        speed_window_s: the window of ``max_speed``, s.
        max_height_m: an unaided height range above this on a walk with no steps is a drift, m.
        inputs: ``"point"`` (each sample the input at its instant), ``"interval-mean"`` (each the
            mean over the interval it ends: a device's own strapdown increments, e.g. Xsens) or
            ``"auto"`` (the reader's ``imu.meta["sample_kind"]``, else point).
        still_point_sigma: 1-sigma per axis of the offset between the IMU and the point of the
            foot the ZUPTs hold still, m (foot; 0: the IMU itself, no such term).
    """

    stance: StanceConfig = field(default_factory=StanceConfig)
    zupt_sigma: float | None = None
    swing_noise: float | None = None
    level_floor: str = "off"
    level_floor_sigma: float = 0.01
    heading_hold: bool = False
    gyro_bias_from_rest: bool = True
    sampling_error: bool = True
    monitor: bool = True
    nis_p: float = 1e-3
    max_speed: float = 7.0
    speed_window_s: float = 3.0
    max_height_m: float = 1.5
    inputs: str = "auto"
    still_point_sigma: float = STILL_POINT_SIGMA_M

    def validate(self) -> None:
        """Raise ``ValueError`` naming a field out of range."""
        if self.inputs not in INPUTS:
            raise ValueError(f"TrackConfig.inputs must be one of {INPUTS}, got {self.inputs!r}")
        if self.level_floor not in ("auto", "on", "off"):
            raise ValueError(f"TrackConfig.level_floor must be auto, on or off, got {self.level_floor!r}")
        if self.zupt_sigma is not None and not self.zupt_sigma >= 0:
            raise ValueError("TrackConfig.zupt_sigma must be >= 0 m/s")
        if self.swing_noise is not None and not (math.isfinite(self.swing_noise) and self.swing_noise >= 0):
            raise ValueError("TrackConfig.swing_noise must be >= 0 (1/sqrt(Hz))")
        if not 0.0 < self.nis_p < 0.5:
            raise ValueError("TrackConfig.nis_p must be in (0, 0.5)")
        if not (math.isfinite(self.still_point_sigma) and 0 <= self.still_point_sigma <= 0.3):
            raise ValueError("TrackConfig.still_point_sigma must be in [0, 0.3] m")
        for name in ("max_speed", "speed_window_s", "max_height_m", "level_floor_sigma"):
            if not getattr(self, name) > 0:
                raise ValueError(f"TrackConfig.{name} must be > 0")
        self.stance.validate()


@dataclass
class FootNoise:
    """The foot's noise model of one walk (:mod:`phonenav.tracknoise`).

    Attributes:
        sigma0: the sole's give, m/s (per axis).
        share: ``c``, the share of the squared speed bound a still foot uses.
        swing_density: the swing's relative noise density ``d``, 1/sqrt(Hz).
        swing_nis: (K-1,) each swing's first-innovation NIS at ``d`` (3 degrees of freedom).
        from_data: which of them were estimated from the walk's innovations.
    """

    sigma0: float
    share: float
    swing_density: float
    swing_nis: np.ndarray = field(default_factory=lambda: np.zeros(0))
    from_data: tuple = ()


@dataclass(repr=False)
class TrackResult(JsonOutput):
    """A tracked walk or path.

    Attributes:
        mount: ``"foot"``, ``"hand"`` or ``"table"``.
        t: (N,) time from the recording's start, s.
        p, v: (N, 3) smoothed position (m) and velocity (m/s) in n (x = the sensor's right at
            the first rest, z up).
        euler: (N, 3) roll, pitch, yaw (rad, 321).
        std_p, std_v, std_euler: their 1-sigma (roll/pitch sigma: the filter's n-frame tilt
            sigma ``sqrt((s_x^2 + s_y^2)/2)``, yaw: ``s_z``).
        rests: stances (foot on the ground) or rests (each with ``t_start``, ``t_end``,
            ``i_start``, ``i_end``).
        statistic: the foot's :class:`~phonenav.stance.StanceStatistic` (None for hand/table).
        final_displacement: (3,) end minus start position, m.
        final_cov: (3, 3) its covariance, m^2.
        final_unaided: (3,) the same without the level-floor aid (equal when not applied).
        distance_m: distance walked (foot: :func:`stance_distance` over the ZUPT windows) or the
            horizontal path length, m.
        zupt_sigma: the stance/rest residual velocity sigma used, m/s.
        level_floor: whether the level-floor aid was applied.
        warnings: :class:`~phonenav.data.Notice` list.
        solution: the filter's :class:`~phonenav.eskf.Solution`.
        zupts: the ZUPT windows (foot; the rests for hand/table).
        monitor: the innovation monitoring (:class:`~phonenav.trackcheck.Monitor`) or None.
        t0_abs: the recording's first sample time on the reader's clock, s.
        profile: the :class:`~phonenav.imu.SensorProfile` the filter used (white-noise densities
            raised to the recording's where it is noisier).
        noise: the foot's noise model (:class:`FootNoise`; None for hand/table).
        heading_cov_m2: (2, 2) the part of the end's horizontal covariance from the gyro's
            scale and misalignment (:func:`phonenav.tracknoise.gyro_heading_cov`), m^2.
        still_point_cov_m2: (3, 3) the part from the unknown still point of the foot
            (:func:`phonenav.tracknoise.stance_point_cov`; None for hand/table), m^2.
    """

    mount: str
    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    euler: np.ndarray
    std_p: np.ndarray
    std_v: np.ndarray
    std_euler: np.ndarray
    rests: list
    statistic: StanceStatistic | None
    final_displacement: np.ndarray
    final_cov: np.ndarray
    final_unaided: np.ndarray
    distance_m: float
    zupt_sigma: float
    level_floor: bool
    warnings: list
    solution: object = None
    zupts: list = field(default_factory=list)
    monitor: object = None
    t0_abs: float = 0.0
    profile: object = None
    noise: FootNoise | None = None
    heading_cov_m2: np.ndarray | None = None
    still_point_cov_m2: np.ndarray | None = None

    @property
    def duration_s(self) -> float:
        """Recording length, s."""
        return float(self.t[-1] - self.t[0])

    @property
    def final_sigma(self) -> float:
        """1-sigma of the final displacement's length error, ``sqrt(trace(final_cov))``, m."""
        return float(math.sqrt(max(np.trace(self.final_cov), 0.0)))

    @property
    def closure_sigma(self) -> float:
        """Horizontal closure sigma, ``sqrt(trace)`` of the 2x2 horizontal covariance, m (:data:`CLOSURE_SIGMA`)."""
        return float(math.sqrt(max(np.trace(self.final_cov[:2, :2]), 0.0)))

    @property
    def farthest(self) -> tuple[int, float]:
        """``(sample, distance)`` of the point farthest from the start, horizontally, m."""
        h = np.hypot(self.p[:, 0] - self.p[0, 0], self.p[:, 1] - self.p[0, 1])
        k = int(np.argmax(h))
        return k, float(h[k])

    @property
    def reliable(self) -> bool:
        """False when a notice says the result is not to be trusted."""
        return not any(w.severity == "unreliable" for w in self.warnings)

    def to_json_dict(self) -> dict:
        """The ``track`` JSON: mount, duration, stances, distance, final displacement, farthest point, warnings."""
        d = self.final_displacement
        k, far = self.farthest
        out = {
            "mount": self.mount,
            "duration_s": self.duration_s,
            "n_rests": len(self.rests),
            "rests_s": [[float(r.t_start - self.t0_abs), float(r.t_end - self.t0_abs)] for r in self.rests],
            "n_zupt_windows": len(self.zupts),
            "distance_m": self.distance_m,
            "final_displacement_m": float(np.linalg.norm(d)),
            "final_displacement_sigma_m": self.final_sigma,
            "final_displacement_xyz_m": [float(x) for x in d],
            "final_displacement_horizontal_m": float(np.hypot(d[0], d[1])),
            "closure_sigma_m": self.closure_sigma,
            "closure_sigma_definition": CLOSURE_SIGMA,
            "final_displacement_cov_m2": np.asarray(self.final_cov, float).tolist(),
            "final_displacement_unaided_m": float(np.linalg.norm(self.final_unaided)),
            "farthest_point_m": far,
            "farthest_point_xyz_m": [float(x) for x in self.p[k] - self.p[0]],
            "farthest_point_s": float(self.t[k]),
            "zupt_sigma_mps": self.zupt_sigma,
            "level_floor": self.level_floor,
            "axes": "x = the sensor's right at the first rest, z up (no magnetometer: not east/north)",
            "reliable": self.reliable,
            "warnings": [w.to_dict() for w in self.warnings],
        }
        if self.profile is not None:
            out["profile"] = getattr(self.profile, "name", str(self.profile))
        if self.monitor is not None:
            out["innovations"] = self.monitor.to_json_dict()
        if self.noise is not None:
            out["error_model"] = self.error_budget()
        return out

    def error_budget(self) -> dict:
        """The foot's noise model and the closure sigma's parts (added in quadrature), m."""
        nz = self.noise
        hc = np.zeros((2, 2)) if self.heading_cov_m2 is None else np.asarray(self.heading_cov_m2, float)
        pc = np.zeros((3, 3)) if self.still_point_cov_m2 is None else np.asarray(self.still_point_cov_m2, float)
        filt = np.trace(self.final_cov[:2, :2]) - np.trace(hc) - np.trace(pc[:2, :2])
        return {"still_sole_sigma_mps": nz.sigma0, "speed_bound_share": nz.share,
                "swing_noise_density_per_sqrt_hz": nz.swing_density, "estimated_from_the_walk": list(nz.from_data),
                "closure_sigma_filter_m": float(math.sqrt(max(filt, 0.0))),
                "closure_sigma_gyro_scale_misalignment_m": float(math.sqrt(max(np.trace(hc), 0.0))),
                "closure_sigma_still_point_m": float(math.sqrt(max(np.trace(pc[:2, :2]), 0.0)))}


def zupt_sigma_from_innovations(solution, sigma0: float, bounds=SIGMA_BOUNDS) -> float:
    """Stance velocity sigma (m/s) from a pass's ZUPT innovations: ``r = mean(nu^2 - (S - r0))``.

    Each innovation ``nu = -v~`` has variance ``S = H P H' + r`` (``zupt_std^2``); the pass used
    ``r0 = sigma0^2 (+ a tiny floor)``. The mean over all epochs and axes of ``nu^2 - (S - r0)``
    estimates the true ``r`` (innovation-based adaptive estimation); clipped to ``bounds``.

    Args:
        solution: :class:`~phonenav.eskf.Solution` of the first pass.
        sigma0: the ZUPT sigma that pass used, m/s.
        bounds: (low, high) m/s.
    """
    nu = np.asarray(solution.zupt_innovations, float)
    if nu.size == 0:
        return float(sigma0)
    S = np.asarray(solution.zupt_std, float) ** 2
    r0 = float(solution.meta.get("sigma_zupt", sigma0)) ** 2
    r = float(np.mean(nu**2 - (S - r0)))
    return float(np.clip(math.sqrt(max(r, 0.0)), *bounds))


def horizontal_distance(p: np.ndarray, t: np.ndarray, step_s: float = 0.05) -> float:
    """Length of the horizontal path (m), from positions resampled every ``step_s`` s.

    Args:
        p: (N, 3) positions, m.
        t: (N,) time, s.
        step_s: resampling step (suppresses the sub-mm jitter of a stance), s.
    """
    tt = np.arange(t[0], t[-1], step_s)
    tt = np.append(tt, t[-1])
    xy = np.column_stack([np.interp(tt, t, p[:, k]) for k in range(2)])
    return float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())


def stance_distance(p: np.ndarray, stances) -> float:
    """Distance walked (m): the horizontal steps between consecutive ZUPT windows (their middle
    samples), from the start to the first and from the last to the end (the smoothed swing's own
    wiggles, which integration noise adds, do not count).

    Args:
        p: (N, 3) positions, m.
        stances: the ZUPT windows (or stances), in time order.
    """
    k = [0] + [(s.i_start + s.i_end - 1) // 2 for s in stances] + [len(p) - 1]
    return float(np.linalg.norm(np.diff(p[k, :2], axis=0), axis=1).sum())


def _final_cov(sol) -> np.ndarray:
    """(3, 3) covariance of the last sample's position (the first is 0 by definition of n)."""
    K = len(sol.corner_index)
    if K and sol.corner_index[-1] >= len(sol.t) - 1 - 0.5 * (sol.rests[-1, 1] - sol.rests[-1, 0]):
        C = np.asarray(sol.corner_state_cov[-1][:3, :3], float)
        s_end = np.asarray(sol.std_p[-1], float) ** 2
        return C + np.diag(np.maximum(s_end - np.diag(C), 0.0))
    return np.diag(np.asarray(sol.std_p[-1], float) ** 2)


def _euler_std(sol) -> np.ndarray:
    s = np.asarray(sol.std_att, float)
    tilt = np.sqrt(0.5 * (s[:, 0] ** 2 + s[:, 1] ** 2))
    return np.column_stack([tilt, tilt, s[:, 2]])


def _refuse(imu: ImuData, problem: str):
    raise RecordingError(imu.source, f"not a walk or a path: {problem}")


def _foot_windows(imu: ImuData, cfg: TrackConfig):
    noise = standstill_noise(imu)
    zupts, st = detect_stances(imu, cfg.stance, noise=noise)
    fs = imu.rate_hz
    if st.separation < MIN_SEPARATION:
        _refuse(imu, f"the detector statistic has no separate stance and swing modes "
                     f"({st.separation:.2f} decades apart, a walk has > {MIN_SEPARATION:g}): "
                     "the sensor was never still, or never moved")
    moving = float((~st.mask).sum() / fs)
    if moving < 1.0:
        _refuse(imu, f"it moves for only {moving:.2f} s of {imu.duration:.1f} s")
    if len(zupts) < MIN_STANCES:
        _refuse(imu, f"{len(zupts)} still foot phase(s) found in {imu.duration:.1f} s (a walk has one per stride; "
                     f"bound {cfg.stance.zupt_speed:g} m/s)")
    return zupts, st


def _phone_rests(imu: ImuData, mount: str, profile):
    from .rests import RestConfig, find_rests

    rcfg = RestConfig.phone() if mount == "table" else RestConfig.phone(noise_scale=3.0)
    res = find_rests(imu, rcfg, profile=profile, n_expected=None)
    rests = list(res.zupt_rests) if res.zupt_rests else list(res.rests)
    if len(res.rests) < 2:
        _refuse(imu, f"{len(res.rests)} rest(s) found: a path needs a stop at its start and at its end")
    return list(res.rests), rests, res.profile or profile, list(res.notices)


def _run(imu, pairs, profile, sigma, zaru, cfg: TrackConfig, aiding=None, per_sample=None, swing=None):
    from .eskf import FilterConfig, run_filter

    step = max(1, int(round(ZUPT_SPACING_S * imu.rate_hz)))
    fc = FilterConfig(zaru=zaru, rest_velocity_sigma=sigma, init_gyro_bias_from_rest=cfg.gyro_bias_from_rest,
                      heading_hold=cfg.heading_hold, rest_step=step, unmodelled=True, unmodelled_density=swing,
                      sampling_error=cfg.sampling_error, interval_means=cfg.inputs == "interval-mean")
    return run_filter(imu, pairs, profile, config=fc, smooth=True, aiding=aiding, zupt_sigma=per_sample)


def _hold_bridged(imu: ImuData) -> tuple[ImuData, list]:
    """Interval-mean samples: the samples a reader put into each drop-out are replaced by the first
    sample after it, which holds the mean over the whole drop-out (the device carries the lost
    increment into its next packet); the drop-out is then no longer bridged (nothing unknown)."""
    if not imu.bridged:
        return imu, []
    acc, gyr, t = imu.accel.copy(), imu.gyro.copy(), imu.t
    for t0, t1 in imu.bridged:
        a, b = int(np.searchsorted(t, t0, "right")), int(np.searchsorted(t, t1, "left"))
        if b < len(t):
            acc[a:b], gyr[a:b] = acc[b], gyr[b]
    note = Notice("gap-held", f"{len(imu.bridged)} drop-out(s) filled with the sample after each (its samples are "
                              "interval means: the next one holds the increment over the whole drop-out), not "
                              "interpolated", "info")
    return ImuData(t, acc, gyr, imu.temperature, imu.meta, imu.notices, []), [note]


def _level_aiding(anchors, sigma: float, n: int):
    """Height pseudo-measurements ``z = z_first`` at the given samples (the first is the origin)."""
    H = np.zeros((1, 15))
    H[0, 2] = 1.0
    return [(int(k), H, np.zeros(1), np.array([[sigma**2]])) for k in anchors if 0 < k < n]


def _stance_sigmas(pairs, T, sigma0: float, inflate=None, share: float = 1.0) -> list:
    """Per ZUPT window the per-sample sigmas ``sqrt(sigma0^2 + c s_k^2 / 3)`` (times its inflation)."""
    out = []
    for j, (a, b) in enumerate(pairs):
        s = np.sqrt(sigma0**2 + share * T[a:b] ** 2 / 3.0)
        if inflate is not None:
            s = s * inflate[j]
        out.append(s)
    return out


def _foot_noise(imu, profile, pairs, T, cfg: TrackConfig) -> FootNoise:
    """The stance and swing noise from two passes' innovations (fixed where ``cfg`` gives them)."""
    from .eskf.noise import unmodelled_density
    from .tracknoise import stance_noise, swing_density

    floor = unmodelled_density(profile, "accel")
    fixed_d = cfg.swing_noise is not None
    d = math.hypot(floor, cfg.swing_noise) if fixed_d else floor
    s0, c = (float(cfg.zupt_sigma), 1.0) if cfg.zupt_sigma is not None else (FIRST_PASS_SIGMA, 1.0)
    nis = np.zeros(0)
    if cfg.zupt_sigma is not None and fixed_d:
        return FootNoise(s0, c, d)
    for _ in range(NOISE_PASSES):
        per = _stance_sigmas(pairs, T, s0, share=c)
        sol = _run(imu, pairs, profile, s0, False, cfg, per_sample=per, swing=d)
        if cfg.zupt_sigma is None:
            r_used = _epoch_variances(sol, imu.t, pairs, per)
            s0, c = stance_noise(sol, imu.t, pairs, T, r_used, STANCE_SIGMA_BOUNDS)
        if not fixed_d:
            d, nis = swing_density(imu, sol, pairs, d, cfg.stance.contact_speed)
            d = max(d, floor)
    src = tuple(k for k, on in (("sigma0", cfg.zupt_sigma is None), ("share", cfg.zupt_sigma is None),
                                ("swing_density", not fixed_d)) if on)
    return FootNoise(s0, c, d, nis, src)


def _epoch_variances(sol, t, pairs, per) -> np.ndarray:
    """(M,) the ZUPT variance each epoch of a pass used (its window's per-sample sigma squared)."""
    k = np.searchsorted(t, np.asarray(sol.zupt_t, float))
    out = np.zeros(k.size)
    starts = np.array([a for a, _ in pairs])
    w = np.clip(np.searchsorted(starts, k, side="right") - 1, 0, len(pairs) - 1)
    for e in range(k.size):
        a, b = pairs[w[e]]
        if a <= k[e] < b:
            out[e] = per[w[e]][k[e] - a] ** 2
    return out


def _foot(imu, profile, cfg: TrackConfig, notices: list):
    from .trackcheck import monitor_innovations

    zupts, st = _foot_windows(imu, cfg)
    pairs = [(s.i_start, s.i_end) for s in zupts]
    nz = _foot_noise(imu, profile, pairs, st.T, cfg)
    sigma, swing, share = nz.sigma0, nz.swing_density, nz.share
    sol = _run(imu, pairs, profile, sigma, False, cfg, per_sample=_stance_sigmas(pairs, st.T, sigma, share=share),
               swing=swing)
    mon = first = None
    inflate = None
    found: dict = {}
    for _ in range(MONITOR_PASSES if cfg.monitor else 0):
        mon = monitor_innovations(imu, sol, pairs, st.T, cfg, share=share)
        first = first or mon
        for n in mon.notices:
            found.setdefault(n.code, n)  # the first pass's finding names the worst case
        if not mon.changed:
            break
        old = dict(zip(pairs, inflate if inflate is not None else np.ones(len(pairs))))
        pairs = mon.pairs
        inflate = np.array([old.get(p, 1.0) for p in pairs]) * mon.inflation
        zupts = [Stance(float(imu.t[a]), float(imu.t[b - 1]), a, b) for a, b in pairs]
        sol = _run(imu, pairs, profile, sigma, False, cfg, per_sample=_stance_sigmas(pairs, st.T, sigma, inflate, share),
                   swing=swing)
    notices += list(found.values())
    stances = contact_phases(imu.t, sol.v, zupts, cfg.stance.contact_speed, cfg.stance.merge_gap_s)
    if first is not None:
        mon.swing_error_first = first.swing_error
    return zupts, stances, st, pairs, nz, sol, mon, (lambda aid, data=imu: _run(
        data, pairs, profile, sigma, False, cfg, aiding=aid, per_sample=_stance_sigmas(pairs, st.T, sigma, inflate, share),
        swing=swing))


def _anchors(stances, zupt_pairs):
    """One sample per stance for the level-floor aid: the middle of its longest ZUPT window."""
    out = []
    for s in stances[1:]:
        inside = [(b - a, (a + b - 1) // 2) for a, b in zupt_pairs if s.i_start <= a and b <= s.i_end]
        if inside:
            out.append(max(inside)[1])
    return out


def track(imu: ImuData, mount: str = "foot", profile=None, config: TrackConfig | None = None) -> TrackResult:
    """Track a walk (``mount="foot"``) or a path with stops (``"hand"``, ``"table"``).

    Args:
        imu: the recording (SI units, one time base; duplicated rows and short drop-outs
            already handled by the reader).
        mount: one of :data:`MOUNTS`.
        profile: :class:`~phonenav.imu.SensorProfile` (default: :func:`phonenav.walk.foot_profile`
            for the foot, ``smartphone`` otherwise); its white-noise densities are raised to the
            recording's where that is noisier.
        config: :class:`TrackConfig`.

    Raises:
        RecordingError: (one line) when the recording is not a walk or a path with stops.
    """
    from .rests import adapt_profile, noise_from_data
    from .trackcheck import plausibility

    cfg = config or TrackConfig()
    cfg.validate()
    if mount not in MOUNTS:
        raise ValueError(f"mount must be one of {MOUNTS}, got {mount!r}")
    if cfg.inputs == "auto":
        cfg = replace(cfg, inputs="interval-mean" if imu.meta.get("sample_kind") == "interval-mean" else "point")
    held: list[Notice] = []
    if cfg.inputs == "interval-mean":
        imu, held = _hold_bridged(imu)
    if profile is None and mount == "foot":
        from .walk import foot_profile

        profile = foot_profile(imu.rate_hz)
    elif profile is None:
        from .imu import preset

        profile = preset("smartphone")
    notices: list[Notice] = list(getattr(imu, "notices", []) or []) + held
    st = mon = None
    if mount == "foot":
        profile, adapted = adapt_profile(profile, noise_from_data(imu), imu.rate_hz)
        notices += list(adapted)
        zupts, used, st, pairs, noise, sol, mon, rerun = _foot(imu, profile, cfg, notices)
        sigma = noise.sigma0
        anchors = _anchors(used, pairs)
    else:
        noise = None
        used, zr, profile, rn = _phone_rests(imu, mount, profile)
        notices += rn
        pairs = [(r.i_start, r.i_end) for r in zr]
        zupts = zr
        zaru = mount == "table"
        if cfg.zupt_sigma is not None:
            sigma = float(cfg.zupt_sigma)
        elif mount == "table":
            sigma = 0.0
        else:
            sigma = zupt_sigma_from_innovations(_run(imu, pairs, profile, 0.03, zaru, cfg), 0.03)
        sol = _run(imu, pairs, profile, sigma, zaru, cfg)
        anchors = [(a + b - 1) // 2 for a, b in pairs[1:]]

        def rerun(aid, data=imu):
            return _run(data, pairs, profile, sigma, zaru, cfg, aiding=aid)
    first = pairs[0]
    if (first[1] - first[0]) / imu.rate_hz < 1.0 or first[0] > 0.5 * imu.rate_hz:
        notices.append(Notice("no-initial-stand-still",
                              f"the recording does not start with a stand-still of >= 1 s (first rest "
                              f"{(first[1] - first[0]) / imu.rate_hz:.2f} s long at "
                              f"{(first[0]) / imu.rate_hz:.2f} s): the gyro bias starts less well known"))
    unaided = sol.p[-1] - sol.p[0]
    sol_unaided = sol
    level = cfg.level_floor == "on"
    if cfg.level_floor == "auto" and mount == "foot" and anchors:
        z = sol.p[[pairs[0][0]] + anchors, 2]
        level = bool(len(z) >= MIN_STANCES and np.abs(np.diff(z)).max() < LEVEL_STEP_M)
    aid = None
    if level:
        aid = _level_aiding(anchors, cfg.level_floor_sigma, len(imu))
        sol = rerun(aid)
        notices.append(Notice("level-floor",
                              f"assumed a level walk: every stance held at the first one's height (sigma "
                              f"{cfg.level_floor_sigma * 100:.0f} cm), so the height is this assumption, not a "
                              f"measurement (a gentle ramp looks level); without it the end is "
                              f"{np.linalg.norm(unaided):.2f} m from the start ({unaided[2]:+.2f} m in height)",
                              "warning"))
    spans = [(imu.t[r.i_start], imu.t[r.i_end - 1]) for r in used]
    gaps = np.diff(np.r_[[imu.t[0]], [x for a, b in spans for x in (a, b)], [imu.t[-1]]])[::2]
    if gaps.size and gaps.max() > MAX_SWING_S and mount == "foot":
        notices.append(Notice("long-swing", f"{gaps.max():.1f} s without a stance: the position drifts "
                                            "freely there (cubically in time)", "warning"))
    if mount == "foot":
        notices += plausibility(imu, sol, sol_unaided, used, zupts, cfg,
                                getattr(mon, "swing_error_first", None) if mon is not None else None)
    t = imu.t - imu.t[0]
    std_p, std_e, final_cov = np.asarray(sol.std_p, float).copy(), _euler_std(sol), _final_cov(sol)
    from .tracknoise import gyro_heading_cov

    hv, hc = gyro_heading_cov(imu, sol, profile)  # what no ZUPT observes: the gyro's scale and misalignment
    std_p[:, :2] = np.sqrt(std_p[:, :2] ** 2 + np.diagonal(hc, axis1=1, axis2=2))
    std_e[:, 2] = np.sqrt(std_e[:, 2] ** 2 + hv)
    final_cov[:2, :2] += hc[-1]
    pc = None
    if mount == "foot" and cfg.still_point_sigma > 0:
        from .tracknoise import stance_point_cov

        pc = stance_point_cov(imu, sol, lambda data: rerun(aid, data), cfg.still_point_sigma)
        std_p = np.sqrt(std_p**2 + np.diagonal(pc, axis1=1, axis2=2))
        final_cov = final_cov + pc[-1]
    res = TrackResult(
        mount=mount, t=t, p=sol.p, v=sol.v, euler=dcm_to_euler(sol.R), std_p=std_p,
        std_v=np.asarray(sol.std_v, float), std_euler=std_e, rests=used, statistic=st,
        final_displacement=sol.p[-1] - sol.p[0], final_cov=final_cov, final_unaided=unaided,
        distance_m=(stance_distance(sol.p, zupts) if mount == "foot" else horizontal_distance(sol.p, imu.t)),
        zupt_sigma=sigma, level_floor=level,
        warnings=unique_notices(notices), solution=sol, zupts=list(zupts), monitor=mon, t0_abs=float(imu.t[0]),
        profile=profile, noise=noise, heading_cov_m2=hc[-1], still_point_cov_m2=None if pc is None else pc[-1])
    return res


__all__ = ["MOUNTS", "TrackConfig", "TrackResult", "track", "zupt_sigma_from_innovations",
           "horizontal_distance", "stance_distance", "CLOSURE_SIGMA"]
