"""Filter settings (:class:`FilterConfig`) and output (:class:`Solution`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..frames import GRAVITY
from .model import ATTITUDE_FRAMES, BIAS_MODELS, DISCRETIZATIONS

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
