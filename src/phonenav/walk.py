"""A simulated walk of an IMU on a foot -> :class:`~phonenav.motion.Truth` (for tests and studies).

The IMU sits on the top of the foot, body axes x forward, y left, z up. The walker stands still
for ``stand_s``, takes ``n_strides`` strides of the instrumented foot and stands still again.
Each gait cycle of that foot::

    heel-off / toe-off  ->  swing  ->  heel strike (impact)  ->  stance (foot flat, micro-motion)

- Swing (``T`` s, ``u = (t - t0)/T``): ``p = P_k + (P_k+1 - P_k) s(u) + e_z h b(u)`` with ``s``
  minimum-jerk and ``b(u) = 64 u^3 (1-u)^3`` (the foot clearance ``h``); heading
  ``psi = psi_k + dpsi_k s(u)``; pitch ``theta = b(u) (a (1-u) - c u) / 0.2`` (toe-down roll of
  about ``a`` rad at toe-off, toe-up about ``c`` rad before heel strike; positive pitch is nose
  down, ``R_nb = R_z(psi) R_y(theta) R_x(phi)``); a small roll ``phi = r b(u) sin(2 pi u)``.
  Position, velocity, acceleration, attitude and body rate all start and end at rest, so the
  rotation begins exactly when the foot starts to move (as heel-off does).
- Heel strike at ``t_h``: an impact transient along ``c_imp`` (mostly vertical),
  ``x(t) = B (tau'/tau)^2 exp(-tau'/tau) sin(omega tau')``, ``tau' = t - t_h``, with ``B`` from
  the peak acceleration (``impact_g``), ``omega = 2 pi impact_hz``; ``x = x' = x'' = 0`` at ``tau' = 0`` (a shoe's band-limited thud, not a step).
- Stance: micro-motion per axis ``A b(u) sin(2 pi f t + phase)`` (``A`` ~0.2 mm, ``f`` 3-8 Hz:
  a true velocity of a few mm/s, what a real "still" foot does).

Derivatives are analytic (product rule), so ``dp/dt = v``, ``dv/dt = a`` and
``dR/dt = R S(w_b)`` hold to rounding, and strapdown integration of the ideal IMU output
reproduces ``p``. ``Truth.rests`` are the stances as the filter should use them: from the end of
the impact (velocity envelope below ``settle_mps``) to the next heel-off; ``Truth.corners`` the
foot's position in them.
"""

from __future__ import annotations

import numpy as np

from .frames import GRAVITY, euler_to_dcm
from .motion import Truth, bump, minjerk


def _prod(*terms):
    """Value, first and second derivative of a product of ``(f, f', f'')`` triples."""
    f, d1, d2 = terms[0]
    for g, e1, e2 in terms[1:]:
        f, d1, d2 = f * g, d1 * g + f * e1, d2 * g + 2.0 * d1 * e1 + f * e2
    return f, d1, d2


def _euler_rate_body(phi, theta, dphi, dtheta, dpsi):
    """Body rate of ``R_z(psi) R_y(theta) R_x(phi)`` from the Euler rates (321 kinematics), rad/s."""
    sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    return np.column_stack([dphi - dpsi * st, dtheta * cp + dpsi * ct * sp, -dtheta * sp + dpsi * ct * cp])


def foot_walk(rng, n_strides: int = 10, rate_hz: float = 200.0, stand_s: float = 2.0,
              stride_m=(1.2, 1.5), swing_s=(0.55, 0.7), stance_s=(0.35, 0.6), turn_deg=(-20.0, 20.0),
              toe_deg=(35.0, 50.0), heel_deg=(15.0, 25.0), roll_deg=(1.0, 4.0),
              clearance_m=(0.08, 0.14), impact_g=(1.5, 3.0), impact_hz=(15.0, 25.0),
              impact_tau_s=0.008, micro_m=(0.1e-3, 0.3e-3), micro_hz=(3.0, 8.0),
              settle_mps: float = 0.01, rise_m: float = 0.0, slope: float = 0.0, pause_s: float = 0.0,
              shuffles: int = 0) -> Truth:
    """A foot-mounted walk, all random draws from ``rng`` (module docstring for the model).

    Args:
        rng: ``numpy.random.Generator`` or an int seed.
        n_strides: strides of the instrumented foot.
        rate_hz: sample rate of the returned Truth, Hz.
        stand_s: stand-still before the first and after the last stride, s.
        stride_m: range of the stride length (one foot's step to its next footprint), m.
        swing_s: range of the swing duration, s.
        stance_s: range of the stance duration between two swings, s.
        turn_deg: range of the heading change per stride, deg.
        toe_deg, heel_deg: ranges of the toe-off and pre-heel-strike pitch amplitudes, deg.
        roll_deg: range of the swing roll amplitude, deg.
        clearance_m: range of the foot clearance in swing, m.
        impact_g: range of the peak heel-strike acceleration, in units of 9.81 m/s^2.
        impact_hz: range of the impact ringing frequency, Hz.
        impact_tau_s: impact decay time, s.
        micro_m: range of the stance micro-motion amplitude per axis, m.
        micro_hz: range of its frequency, Hz.
        settle_mps: a stance starts when the impact's velocity envelope falls below this, m/s.
        rise_m: height gained per stride (stairs: two steps of ~0.17 m per stride), m.
        slope: a ramp along the path: height gained per metre walked (0.05: a 5 % ramp); the foot
            is pitched with it, ``atan(slope)`` nose up.
        pause_s: the middle stance lasts this long instead (a long stand-still mid-walk), s.
        shuffles: this many strides (drawn at random) are slow shuffles: 0.15-0.35 m in 1.0-1.6 s,
            clearance 3-10 mm, toe/heel pitch 2-6 deg, impact 0.1-0.3 g.
    """
    if not isinstance(rng, np.random.Generator):
        rng = np.random.default_rng(rng)
    K = int(n_strides)
    if K < 1:
        raise ValueError("foot_walk: n_strides must be >= 1")
    swing = rng.uniform(*swing_s, K)
    stance = rng.uniform(*stance_s, K - 1) if K > 1 else np.zeros(0)
    length = rng.uniform(*stride_m, K)
    dpsi = np.radians(rng.uniform(*turn_deg, K))
    toe = np.radians(rng.uniform(*toe_deg, K))
    heel = np.radians(rng.uniform(*heel_deg, K))
    roll = np.radians(rng.uniform(*roll_deg, K)) * rng.choice([-1.0, 1.0], K)
    clear = rng.uniform(*clearance_m, K)
    imp_a = rng.uniform(*impact_g, K) * 9.81
    imp_w = 2.0 * np.pi * rng.uniform(*impact_hz, K)
    if pause_s > 0 and K > 1:
        stance[(K - 1) // 2] = float(pause_s)
    sh = rng.choice(K, size=min(int(shuffles), K), replace=False) if shuffles else np.zeros(0, int)
    m = sh.size
    if m:
        length[sh] = rng.uniform(0.15, 0.35, m)
        swing[sh] = rng.uniform(1.0, 1.6, m)
        clear[sh] = rng.uniform(0.003, 0.01, m)
        toe[sh] = np.radians(rng.uniform(2.0, 6.0, m))
        heel[sh] = np.radians(rng.uniform(2.0, 6.0, m))
        roll[sh] *= 0.2
        imp_a[sh] = rng.uniform(0.1, 0.3, m) * 9.81
        dpsi[sh] *= 0.25
    # footprints: each stride goes along the mean heading of its swing
    psi = np.concatenate([[0.0], np.cumsum(dpsi)])
    P = np.zeros((K + 1, 3))
    for k in range(K):
        h = psi[k] + 0.5 * dpsi[k]
        P[k + 1] = P[k] + length[k] * np.array([np.cos(h), np.sin(h), slope]) + [0.0, 0.0, rise_m]
    t_off = np.empty(K)  # heel-off (swing start) times
    t = stand_s
    for k in range(K):
        t_off[k] = t
        t += swing[k] + (stance[k] if k < K - 1 else 0.0)
    t_hs = t_off + swing
    duration = t_hs[-1] + stand_s
    n = int(np.floor(duration * rate_hz)) + 1
    tt = np.arange(n) / rate_hz
    p = np.zeros((n, 3))
    v = np.zeros((n, 3))
    a = np.zeros((n, 3))
    eul = np.zeros((n, 3))
    deul = np.zeros((n, 3))
    p[:] = P[0]
    seg = np.searchsorted(t_off, tt, side="right") - 1  # last heel-off at or before t
    for k in range(K):
        T = swing[k]
        sel = seg == k
        u = np.clip((tt[sel] - t_off[k]) / T, 0.0, None)
        in_swing = u < 1.0
        u = np.minimum(u, 1.0)
        s, s1, s2 = minjerk(u)
        b, b1, b2 = bump(u)
        d = P[k + 1] - P[k]
        p[sel] = P[k] + np.outer(s, d)
        v[sel] = np.outer(s1 / T, d)
        a[sel] = np.outer(s2 / T**2, d)
        p[sel, 2] += clear[k] * b
        v[sel, 2] += clear[k] * b1 / T
        a[sel, 2] += clear[k] * b2 / T**2
        q = (toe[k] * (1.0 - u) - heel[k] * u) / 0.2
        q1 = np.full_like(u, -(toe[k] + heel[k]) / 0.2)
        th, th1, th2 = _prod((b, b1, b2), (q, q1, np.zeros_like(u)))
        sn = np.sin(2 * np.pi * u), 2 * np.pi * np.cos(2 * np.pi * u), -(2 * np.pi) ** 2 * np.sin(2 * np.pi * u)
        ph, ph1, _ = _prod((b, b1, b2), sn)
        eul[sel, 0] = roll[k] * ph
        deul[sel, 0] = roll[k] * ph1 / T
        eul[sel, 1] = th
        deul[sel, 1] = th1 / T
        eul[sel, 2] = psi[k] + dpsi[k] * s
        deul[sel, 2] = dpsi[k] * s1 / T
        # impact after heel strike, along mostly-down with a forward part
        tau = tt[sel] - t_hs[k]
        hit = (~in_swing) & (tau < 16 * impact_tau_s)
        if hit.any():
            x = tau[hit]
            B = imp_a[k] / (imp_w[k] ** 2 * 0.54)
            e = np.exp(-x / impact_tau_s)
            xf = ((x / impact_tau_s) ** 2, 2.0 * x / impact_tau_s**2, np.full_like(x, 2.0 / impact_tau_s**2))
            xe = (e, -e / impact_tau_s, e / impact_tau_s**2)
            xs = (np.sin(imp_w[k] * x), imp_w[k] * np.cos(imp_w[k] * x), -imp_w[k] ** 2 * np.sin(imp_w[k] * x))
            f0, f1, f2 = _prod(xf, xe, xs)
            hdir = psi[k + 1]
            c = np.array([0.3 * np.cos(hdir), 0.3 * np.sin(hdir), -1.0])
            c /= np.linalg.norm(c)
            idx = np.flatnonzero(sel)[hit]
            p[idx] += B * np.outer(f0, c)
            v[idx] += B * np.outer(f1, c)
            a[idx] += B * np.outer(f2, c)
    eul[seg < 0, 2] = 0.0
    eul[:, 1] -= np.arctan(slope)  # the foot lies on the ramp (positive pitch is nose down)
    # stance micro-motion (not in the first and last stand-still: a standing walker is stiller)
    settle = np.zeros(K)
    grid = np.linspace(0.0, 16 * impact_tau_s, 2000)
    for k in range(K):
        B = imp_a[k] / (imp_w[k] ** 2 * 0.54)
        env = B * imp_w[k] * (grid / impact_tau_s) ** 2 * np.exp(-grid / impact_tau_s)
        above = np.flatnonzero(env > settle_mps)
        settle[k] = grid[above[-1]] if above.size else 0.0
    for k in range(K - 1):
        a0, a1 = t_hs[k], t_off[k + 1]
        sel = (tt > a0) & (tt < a1)
        u = (tt[sel] - a0) / (a1 - a0)
        b = bump(u)
        for ax in range(3):
            A = rng.uniform(*micro_m)
            w = 2 * np.pi * rng.uniform(*micro_hz)
            ph = rng.uniform(-np.pi, np.pi)
            x = tt[sel]
            sn = (np.sin(w * x + ph), w * np.cos(w * x + ph), -w * w * np.sin(w * x + ph))
            du = 1.0 / (a1 - a0)  # b is in u: its derivatives rescaled to time
            m0, m1, m2 = _prod((b[0], b[1] * du, b[2] * du * du), sn)
            p[sel, ax] += A * m0
            v[sel, ax] += A * m1
            a[sel, ax] += A * m2
    R = euler_to_dcm(eul)
    w_b = _euler_rate_body(eul[:, 0], eul[:, 1], deul[:, 0], deul[:, 1], deul[:, 2])
    starts = np.concatenate([[0.0], t_hs + settle])
    ends = np.concatenate([t_off, [tt[-1]]])
    rests = np.column_stack([starts, ends])
    corners = np.vstack([P[0], P[1:]])
    meta = {"shape": "foot walk", "n_strides": K, "stride_m": length.tolist(), "shuffles": sorted(sh.tolist()),
            "footprints": P.tolist(), "heel_strike_s": t_hs.tolist(), "toe_off_s": t_off.tolist(),
            "distance_m": float(length.sum()), "mount": "foot"}
    return Truth(tt, p, v, a, R, w_b, rests=rests, corners=corners, meta=meta)


#: Relative density of the velocity error a real foot's swing adds per unit of dynamic specific
#: force, 1/sqrt(Hz): the median of what the development walks' own swing innovations give
#: (:func:`phonenav.tracknoise.swing_density`); the simulated walks draw it.
FOOT_SWING_NOISE = 0.005
#: A foot IMU's gyro scale and misalignment 1-sigma: what the heading of the development walks
#: needs (the two feet of one walk disagree on the heading after the U-turn by 2-5 deg where
#: 0.2 % and 1 mrad would allow about 1 deg; README).
FOOT_GYRO_SCALE_SIGMA = 0.005
FOOT_GYRO_MISALIGNMENT_SIGMA = 0.0025


def foot_profile(rate_hz: float = 200.0):
    """A foot-mounted consumer MEMS IMU: the ``smartphone`` preset at ``rate_hz``, +-16 g, one clock,
    gyro scale and misalignment :data:`FOOT_GYRO_SCALE_SIGMA`, :data:`FOOT_GYRO_MISALIGNMENT_SIGMA`.

    Args:
        rate_hz: sample rate, Hz.
    """
    from dataclasses import replace

    from .imu import lsb, preset

    base = preset("smartphone")
    fs_a = 16 * 9.81
    return replace(base, name="foot-imu", accel_full_scale=fs_a, accel_resolution=lsb(fs_a, 16),
                   accel_rate_hz=rate_hz, gyro_rate_hz=rate_hz, output_rate_hz=rate_hz,
                   timing_jitter=0.0, gyro_time_offset=0.0, gyro_scale_sigma=FOOT_GYRO_SCALE_SIGMA,
                   gyro_misalignment_sigma=FOOT_GYRO_MISALIGNMENT_SIGMA)


def add_swing_error(truth: Truth, imu, rng, density: float = FOOT_SWING_NOISE):
    """``imu`` with white noise of density ``d |a(t)|`` added to the specific force (per axis).

    What a real foot adds per stride beyond the sensor's white noise (the sole's flex, dynamics
    the samples do not resolve, a point held still that is not the IMU) is modelled by the filter
    as white noise of relative density ``d`` on the dynamic specific force ``a``; this draws
    exactly that: per sample ``d |a_k| / sqrt(dt) N(0, 1)`` per axis.

    Args:
        truth: the walk (:func:`foot_walk`).
        imu: its simulated recording.
        rng: ``numpy.random.Generator``.
        density: ``d``, 1/sqrt(Hz).
    """
    from .data import ImuData

    amag = np.interp(imu.t, truth.t, np.linalg.norm(truth.a, axis=1))
    dt = np.gradient(imu.t)
    acc = imu.accel + (density * amag / np.sqrt(dt))[:, None] * rng.normal(size=(len(imu), 3))
    return ImuData(imu.t, acc, imu.gyro, imu.temperature, imu.meta, imu.notices, imu.bridged)


def _lost_mask(n: int, edge: int, rng, fraction: float, longest: int) -> np.ndarray:
    """(n,) bool: the samples kept when about ``fraction`` are lost in bursts of 1-``longest``
    (the first and last ``edge`` samples kept)."""
    keep = np.ones(n, bool)
    target = int(fraction * n)
    while target > 0 and (~keep).sum() < target:
        k = int(rng.integers(edge, n - edge - longest))
        keep[k:k + int(rng.integers(1, longest + 1))] = False
    return keep


def drop_packets(imu, rng, fraction: float, longest: int = 8):
    """``imu`` with about ``fraction`` of its samples lost in bursts of 1-``longest`` (a radio link).

    Args:
        imu: the recording.
        rng: ``numpy.random.Generator``.
        fraction: share of samples to drop (the first and last second are kept).
        longest: longest burst, samples.
    """
    from .data import ImuData

    keep = _lost_mask(len(imu), int(round(imu.rate_hz)), rng, fraction, longest)
    return ImuData(imu.t[keep], imu.accel[keep], imu.gyro[keep], None if imu.temperature is None else imu.temperature[keep],
                   imu.meta, imu.notices)


def _log_so3(R: np.ndarray) -> np.ndarray:
    """(K, 3) rotation vectors of (K, 3, 3) rotations (angles below pi)."""
    c = np.clip(0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0), -1.0, 1.0)
    a = np.arccos(c)
    v = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    s = np.where(a > 1e-8, a / np.maximum(2.0 * np.sin(a), 1e-300), 0.5)
    return v * s[:, None]


def interval_means(truth_hi: Truth, keep: np.ndarray, g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """What a strapdown-integrating IMU outputs: per kept output sample the mean rate and specific
    force over the interval since the previous kept one (so a lost packet's increment arrives with
    the next), from a truth at twice the output rate (output sample ``k`` = truth sample ``2k``).

    Over ``[t_j, t_k]``: ``w = log(R_j' R_k) / T`` (body frame; the rotation increment ``dq``) and
    ``f = R_m' (v_k - v_j + g e_z T) / T``, the velocity increment ``dv`` in the body frame at
    the interval's middle ``m``. The first sample keeps its instantaneous value.

    Args:
        truth_hi: the walk at twice the output rate.
        keep: (K,) bool over the output samples (``K = (len(truth_hi) + 1) // 2``).
        g: gravity, m/s^2.

    Returns:
        ``(w, f)``: (M, 3) each, for the M kept samples, rad/s and m/s^2.
    """
    k = np.flatnonzero(keep)
    t, R, v = truth_hi.t, truth_hi.R, truth_hi.v
    f0 = truth_hi.specific_force(g)
    w = np.empty((k.size, 3))
    f = np.empty((k.size, 3))
    w[0], f[0] = truth_hi.w_b[2 * k[0]], f0[2 * k[0]]
    j, kk = 2 * k[:-1], 2 * k[1:]
    m = (j + kk) // 2
    T = (t[kk] - t[j])[:, None]
    w[1:] = _log_so3(np.einsum("kji,kjl->kil", R[j], R[kk])) / T
    dv = v[kk] - v[j] + np.array([0.0, 0.0, g]) * T
    f[1:] = np.einsum("kji,kj->ki", R[m], dv) / T
    return w, f


def simulate_walk(seed: int, n_strides: int = 10, rate_hz: float = 200.0, swing_noise: float = FOOT_SWING_NOISE,
                  lost: float = 0.0, sample_kind: str = "point", **kw):
    """``(truth, imu)``: a :func:`foot_walk`, its simulated IMU (:func:`foot_profile`) with the
    swings' error (:func:`add_swing_error`), one seed.

    Args:
        seed: seeds the walk, the sensor errors and the swing errors.
        n_strides: strides of the instrumented foot.
        rate_hz: sample rate, Hz.
        swing_noise: density of :func:`add_swing_error`, 1/sqrt(Hz) (0: none).
        lost: share of samples lost in bursts (:func:`drop_packets`).
        sample_kind: ``"point"`` (each sample the value at its instant) or ``"interval-mean"``
            (a strapdown-integrating IMU: :func:`interval_means`, a lost packet's increment in
            the next; ``imu.meta["sample_kind"]`` says so).
        **kw: passed to :func:`foot_walk`.
    """
    from .data import ImuData
    from .imu import simulate_imu

    if sample_kind not in ("point", "interval-mean"):
        raise ValueError(f"simulate_walk: sample_kind must be point or interval-mean, got {sample_kind!r}")
    rng = np.random.default_rng(seed)
    if sample_kind == "point":
        truth = foot_walk(rng, n_strides=n_strides, rate_hz=rate_hz, **kw)
        imu = simulate_imu(truth, foot_profile(rate_hz), rng)
        if swing_noise > 0:
            imu = add_swing_error(truth, imu, rng, swing_noise)
        if lost > 0:
            imu = drop_packets(imu, rng, lost)
        return truth, imu
    hi = foot_walk(rng, n_strides=n_strides, rate_hz=2.0 * rate_hz, **kw)
    sel = np.arange(0, len(hi.t), 2)
    truth = Truth(hi.t[sel], hi.p[sel], hi.v[sel], hi.a[sel], hi.R[sel], hi.w_b[sel], rests=hi.rests,
                  corners=hi.corners, meta=hi.meta)
    imu = simulate_imu(truth, foot_profile(rate_hz), rng)
    if swing_noise > 0:
        imu = add_swing_error(truth, imu, rng, swing_noise)
    keep = _lost_mask(len(imu), int(round(rate_hz)), rng, lost, 8) if lost > 0 else np.ones(len(imu), bool)
    w, f = interval_means(hi, keep)
    acc = imu.accel[keep] - truth.specific_force()[keep] + f  # the sensor's errors on the interval means
    gyr = imu.gyro[keep] - truth.w_b[keep] + w
    meta = {**imu.meta, "sample_kind": "interval-mean"}
    return truth, ImuData(imu.t[keep], acc, gyr, None, meta, imu.notices)


__all__ = ["foot_walk", "foot_profile", "simulate_walk", "add_swing_error", "drop_packets", "interval_means",
           "FOOT_SWING_NOISE"]
