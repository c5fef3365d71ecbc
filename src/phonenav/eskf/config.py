"""Filter settings (:class:`FilterConfig`) and output (:class:`Solution`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..frames import GRAVITY, quat_to_dcm
from .model import ATTITUDE_FRAMES, BIAS_MODELS, DISCRETIZATIONS
from .state import NX

MODES = ("feedback", "linearized", "extended")
REST_UPDATES = ("all", "start")


@dataclass
class FilterConfig:
    """Filter settings.

    Attributes:
        attitude: attitude error referred to ``"n"`` or ``"b"`` (appendix A).
        mode: ``"feedback"`` (TKF), ``"linearized"`` (LKF) or ``"extended"`` (EKF).
        discretization: ``"van_loan"`` (third-order exact series of the Van Loan integral; exact
            ``Phi`` for the n-frame model with random-walk biases) or ``"first_order"``.
        bias_model: ``"random_walk"`` or ``"gauss_markov"``.
        cov_step: covariance propagation every this many samples (plus all rest/aiding epochs).
        rest_step: measurement updates every this many samples inside a rest (decimation).
        rest_update: ``"all"`` epochs of a rest, or only its ``"start"`` (the seed's pseudocode).
        zupt, zaru, heading_hold: measurement switches.
        rest_velocity_sigma: 1-sigma of the true velocity of a "resting" phone, m/s (table or
            hand micro-motion; 0 for a perfectly still phone, e.g. simulated true rests).
        heading_floor_sigma: rad, floor of the heading-hold sigma.
        unmodelled: cover accelerometer scale/misalignment by acceleration-proportional white
            noise in the filter. Off by default: :func:`phonenav.geometry.sensor_error_covariance`
            adds their (unobservable, common to all sides) covariance to the corners exactly;
            both together would count them twice.
        unmodelled_density: the relative density of that noise, 1/sqrt(Hz) (None: from the
            profile's accelerometer scale and misalignment sigmas,
            :func:`phonenav.eskf.noise.unmodelled_density`).
        sampling_error: add the mechanisation's sampling error to the covariance: where an
            input changes within a few samples (a heel strike at 100 Hz, a clipped clack) its
            integral between the samples is known only to ``(dt/12) |m|`` per sample, ``m``
            its unresolved curvature (:mod:`phonenav.eskf.events`).
        interval_means: the samples are means over the interval that ends at each (a device's
            strapdown increments converted back to rates, e.g. Xsens ``Acc``/``Gyr``): each is
            held over its interval (exact for the rotation). The sampling-error covariance
            still applies: what happens inside an interval (the velocity's path through a heel
            strike) is no better known from its mean.
        dv_frame: with ``interval_means``, the body frame the velocity increment refers to:
            ``-0.5`` the start of its interval, ``0`` the middle, ``+0.5`` the end.
        init_gyro_bias_from_rest: start ``b_g^`` at the first rest's mean rate.
        sigma_p0, sigma_yaw0: initial position (m) and yaw (rad) 1-sigma (both 0 by definition
            of the n frame; tiny, to keep P positive definite).
        sigma_v0: initial velocity 1-sigma, m/s (None: the ZUPT sigma).
        sigma_att0: initial attitude 1-sigma per axis, rad, uncorrelated (None: from leveling,
            correlated with the accelerometer bias, yaw ``sigma_yaw0``; with ``R0``: 1 deg tilt).
        R0: initial ``R_nb`` (3,3) instead of leveling at the first rest.
        g: gravity, m/s^2.
        max_joint_corners: the joint corner covariance is computed eagerly up to this many rests.
        impact_velocity_sigma: 1-sigma per axis of the unknown velocity step at an impact that
            gives no ``velocity_sigma`` of its own, m/s (:mod:`phonenav.eskf.events`; a 10 mm
            drop lands at 0.44 m/s, a clipped clack loses a fraction of that).
        impact_duration_s: duration ``tau`` of an impact, s (the position's own uncertainty
            through it is ``sigma tau / sqrt(12)``).
        bridge_accel_sigma: 1-sigma of the unknown constant specific-force deviation over a
            bridged drop-out, m/s^2 (None: measured next to the gap, see
            :mod:`phonenav.eskf.events`).
        bridge_gyro_sigma: the same for the rate, rad/s (None: measured).
        bridge_context_s: span on each side of a gap the deviation is measured over, s.
        bridge_accel_floor: floor of the measured accel deviation, m/s^2.
        bridge_gyro_floor: floor of the measured rate deviation, rad/s.
    """

    attitude: str = "n"
    mode: str = "feedback"
    discretization: str = "van_loan"
    bias_model: str = "random_walk"
    cov_step: int = 20
    rest_step: int = 10
    rest_update: str = "all"
    zupt: bool = True
    zaru: bool = True
    heading_hold: bool = False
    rest_velocity_sigma: float = 0.0
    heading_floor_sigma: float = 1e-5
    unmodelled: bool = False
    unmodelled_density: float | None = None
    sampling_error: bool = True
    interval_means: bool = False
    dv_frame: float = 0.0
    init_gyro_bias_from_rest: bool = False
    sigma_p0: float = 1e-6
    sigma_yaw0: float = 1e-6
    sigma_v0: float | None = None
    sigma_att0: float | None = None
    R0: np.ndarray | None = None
    g: float = GRAVITY
    max_joint_corners: int = 1000
    impact_velocity_sigma: float = 0.5
    impact_duration_s: float = 0.005
    bridge_accel_sigma: float | None = None
    bridge_gyro_sigma: float | None = None
    bridge_context_s: float = 0.25
    bridge_accel_floor: float = 1e-3
    bridge_gyro_floor: float = 1e-4

    def validate(self):
        """Raise ValueError naming the first field outside its allowed values."""
        for name, allowed in (("attitude", ATTITUDE_FRAMES), ("mode", MODES),
                              ("discretization", DISCRETIZATIONS), ("bias_model", BIAS_MODELS),
                              ("rest_update", REST_UPDATES)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"FilterConfig.{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if int(self.cov_step) < 1 or int(self.rest_step) < 1:
            raise ValueError("FilterConfig.cov_step and rest_step must be >= 1")
        if not (np.isfinite(self.dv_frame) and -0.5 <= self.dv_frame <= 0.5):
            raise ValueError(f"FilterConfig.dv_frame must be in [-0.5, 0.5], got {self.dv_frame!r}")
        for name in ("rest_velocity_sigma", "unmodelled_density", "impact_velocity_sigma", "impact_duration_s", "bridge_accel_sigma",
                     "bridge_gyro_sigma", "bridge_context_s", "bridge_accel_floor", "bridge_gyro_floor"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v >= 0):
                raise ValueError(f"FilterConfig.{name} must be a finite number >= 0, got {v!r}")


@dataclass
class Solution:
    """Filter + smoother output. Arrays are per sample (N) unless said otherwise.

    ``p, v, q, ba, bg`` are smoothed (the forward filter's when ``smooth=False``).

    Attributes:
        t: (N,) time, s.
        p: (N,3) position in n, m.
        v: (N,3) velocity in n, m/s.
        q: (N,4) ``R_nb`` quaternions ``[x, y, z, w]``.
        ba: (N,3) accelerometer bias estimate, m/s^2.
        bg: (N,3) gyro bias estimate, rad/s.
        std_p, std_v, std_att, std_ba, std_bg: (N,3) their 1-sigma (float32; attitude in the
            filter's attitude frame, rad).
        p_filter, v_filter: (N,3) forward filter's position and velocity.
        rests: (K,2) the rests used, ``[i_start, i_end)``, sorted.
        corner_index: (K,) middle sample of each rest.
        corners: (K,3) positions there, m.
        corner_cov: (3K,3K) their joint covariance, m^2 (None if K > ``max_joint_corners``).
        corner_state_cov: (K,15,15) the full smoothed covariance at the corner epochs (the
            forward filter's when not smoothed).
        corners_filter: (K,3) the forward filter's corners, m.
        corner_cov_filter: (K,3,3) their marginal covariances, m^2.
        zupt_t: (M,) time of each ZUPT epoch, s.
        zupt_innovations: (M,3) ZUPT innovations, m/s.
        zupt_std: (M,3) their predicted 1-sigma, m/s.
        epoch_index: (E,) sample index of each covariance epoch.
        epoch_std_filter: (E,15) forward filter's error-state 1-sigma per epoch.
        epoch_std_smoothed: (E,15) smoothed 1-sigma per epoch (None when not smoothed).
        chain: (K,15,15) smoother gain products between consecutive corners (None when not
            smoothed), see :meth:`rest_cross_cov`.
        meta: config, noise numbers, per-rest ZUPT sigma, counts of impacts and bridged spans,
            timings, ``P0``, ``R0``, ``P_final`` (and ``epoch_P_filter`` when asked for).
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    q: np.ndarray
    ba: np.ndarray
    bg: np.ndarray
    std_p: np.ndarray
    std_v: np.ndarray
    std_att: np.ndarray
    std_ba: np.ndarray
    std_bg: np.ndarray
    p_filter: np.ndarray
    v_filter: np.ndarray
    rests: np.ndarray
    corner_index: np.ndarray
    corners: np.ndarray
    corner_cov: np.ndarray | None
    corner_state_cov: np.ndarray
    corners_filter: np.ndarray
    corner_cov_filter: np.ndarray  # (K, 3, 3)
    zupt_t: np.ndarray
    zupt_innovations: np.ndarray
    zupt_std: np.ndarray
    epoch_index: np.ndarray
    epoch_std_filter: np.ndarray
    epoch_std_smoothed: np.ndarray | None
    chain: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    @property
    def R(self) -> np.ndarray:
        """(N,3,3) ``R_nb``."""
        return quat_to_dcm(self.q)

    def rest_cross_cov(self, i: int, j: int) -> np.ndarray:
        """Smoothed 15x15 ``Cov(dx at rest i, dx at rest j)`` (middle samples), ``Cov(x_i, x_j)``.

        Args:
            i: first rest (index into ``corner_index``).
            j: second rest.
        """
        if self.chain is None:
            raise ValueError("cross-covariances need the smoother (smooth=True)")
        if i == j:
            return self.corner_state_cov[i].copy()
        lo, hi = min(i, j), max(i, j)
        A = np.eye(NX)
        for m in range(lo, hi):
            A = A @ self.chain[m]
        C = A @ self.corner_state_cov[hi]
        return C if i < j else C.T
