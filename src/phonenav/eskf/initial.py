"""Initialisation at the first rest: attitude by leveling, biases, the initial covariance.

Roll/pitch from the rest's mean specific force, yaw 0 (the n frame's heading is the phone's
initial heading), ``p = v = 0``. Leveling with an accelerometer bias tilts the estimate by
``eps_h = (1/g) e_z x (R~ b_a)``: ``P0`` carries exactly this correlation
(``P_eps,ba = J P_ba``, ``J = S(e_z) R~ / g`` on the horizontal rows) plus the mean's noise
``q_a^2 fs / n / g^2``: the unobservable tilt/bias combination is honest from the start.
"""

from __future__ import annotations

import math

import numpy as np

from ..frames import dcm_to_quat, euler_to_dcm
from .bundles import InitialState
from .noise import NoiseModel
from .state import IBA, IBG, IE, IP, IV, NX

#: Tilt 1-sigma assumed when the caller gives ``R0`` (no leveling), rad.
GIVEN_R0_TILT_SIGMA = math.radians(1.0)
#: Floor of the initial velocity sigma, m/s.
VELOCITY_SIGMA_FLOOR = 1e-9


def level(f_mean: np.ndarray) -> np.ndarray:
    """``R_nb`` with yaw 0 whose z row aligns ``f_mean`` with up.

    roll = atan2(fy, fz), pitch = atan2(-fx, sqrt(fy^2 + fz^2)).

    Args:
        f_mean: (3,) mean specific force of a rest, body, m/s^2.
    """
    fx, fy, fz = f_mean
    return euler_to_dcm(np.array([math.atan2(fy, fz), math.atan2(-fx, math.hypot(fy, fz)), 0.0]))


def initial_state(accel, gyro, rests, fs: float, cfg, noise: NoiseModel, zupt_sigma: float, motion=None):
    """The nominal state and covariance at sample 0.

    Args:
        accel: (N,3) specific force, m/s^2.
        gyro: (N,3) rate, rad/s.
        rests: (K,2) rest ranges; the first one levels.
        fs: sample rate, Hz.
        cfg: :class:`phonenav.eskf.FilterConfig`.
        noise: :class:`~phonenav.eskf.noise.NoiseModel`.
        zupt_sigma: the ZUPT sigma, m/s (initial velocity sigma unless ``cfg.sigma_v0``).
        motion: None (the first rest is still) or ``(u, sigma)``: the phone's velocity on the
            first rest's samples (body frame, m/s, a hand's tremor) and its 1-sigma per sample,
            m/s. Its mean acceleration ``(u_last - u_first) / D`` is taken out of the mean specific
            force before leveling (a 1 mm tremor's mean over a second is ~0.1 m/s^2: ~10 mrad of
            tilt otherwise), its variance ``2 sigma^2 / D^2`` added to the leveling's; a rest
            starting at sample 0 starts with ``v = R0 u_first``.

    Returns:
        ``(InitialState, R0 (3,3))``.
    """
    qa, qg, qbg = noise.accel_white, noise.gyro_white, noise.gyro_bias_drive
    ba0 = np.zeros(3)
    bg0 = np.zeros(3)
    sa0 = noise.accel_bias_sigma
    sg0 = noise.gyro_bias_sigma
    g = float(cfg.g)
    if len(rests):
        a, b = rests[0]
        f_mean = accel[a:b].mean(axis=0)
        n0 = b - a
        if motion is not None and n0 >= 2:
            f_mean = f_mean - (motion[0][-1] - motion[0][0]) * fs / (n0 - 1)
    else:
        f_mean = np.array([0.0, 0.0, g])
        n0 = 1
    R0 = np.asarray(cfg.R0, float) if cfg.R0 is not None else level(f_mean)
    if cfg.init_gyro_bias_from_rest and len(rests):
        bg0 = gyro[rests[0, 0]:rests[0, 1]].mean(axis=0)
        sg0 = math.sqrt(qg * qg * fs / n0 + qbg * qbg * n0 / fs)
    P0 = np.zeros((NX, NX))
    P0[IP:IP + 3, IP:IP + 3] = np.eye(3) * cfg.sigma_p0**2
    sv0 = zupt_sigma if cfg.sigma_v0 is None else cfg.sigma_v0
    P0[IV:IV + 3, IV:IV + 3] = np.eye(3) * max(sv0, VELOCITY_SIGMA_FLOOR) ** 2
    P0[IBA:IBA + 3, IBA:IBA + 3] = np.eye(3) * sa0**2
    P0[IBG:IBG + 3, IBG:IBG + 3] = np.eye(3) * sg0**2
    # leveling: eps_h = (1/g) e_z x (R0 (b_a + mean noise)); yaw known by definition (n frame)
    horizontal = np.diag([1.0, 1.0, 0.0])
    if cfg.R0 is None:
        J = np.zeros((3, 3))
        J[0, 1], J[1, 0] = -1.0 / g, 1.0 / g
        Ja = J @ R0
        noise_var = qa * qa * fs / n0
        if motion is not None and n0 >= 2:
            noise_var += 2.0 * (float(motion[1]) * fs / (n0 - 1)) ** 2
        Pee = Ja @ P0[IBA:IBA + 3, IBA:IBA + 3] @ Ja.T + noise_var / g**2 * horizontal
        Pea = Ja @ P0[IBA:IBA + 3, IBA:IBA + 3]
    else:
        Pee = horizontal * GIVEN_R0_TILT_SIGMA**2
        Pea = np.zeros((3, 3))
    Pee[2, 2] += cfg.sigma_yaw0**2
    if cfg.sigma_att0 is not None:
        Pee = np.eye(3) * cfg.sigma_att0**2
        Pea = np.zeros((3, 3))
    if cfg.attitude == "b":  # eps_b = R0' eps_n
        Pee = R0.T @ Pee @ R0
        Pea = R0.T @ Pea
    P0[IE:IE + 3, IE:IE + 3] = Pee
    P0[IE:IE + 3, IBA:IBA + 3] = Pea
    P0[IBA:IBA + 3, IE:IE + 3] = Pea.T
    v0 = np.zeros(3)
    if motion is not None and len(rests) and rests[0, 0] == 0:
        v0 = R0 @ np.asarray(motion[0][0], float)
    return InitialState(dcm_to_quat(R0), v0, np.zeros(3), ba0, bg0, P0), R0
