"""Impacts, bridged drop-outs, sampling error: where the data say less than the white-noise model assumes.

**Sampling error** (always on, ``FilterConfig.sampling_error``; the kernel is
:func:`phonenav.eskf.forward._sampling_error`). The mechanisation integrates the inputs as
straight lines between samples. Where an input ``x`` is resolved (many samples per wiggle) the
error that leaves is the trapezoidal rule's ``-(dt^2/12) (x'(t) - x'(t_0))``: bounded,
deterministic, back to ~0 when the input settles (it telescopes over a move from rest to rest),
so it is not white noise. Where ``x`` changes within a few samples - a heel strike at 100 Hz
(1.5-3 g ringing at 15-25 Hz, 8 ms decay: ~0.12 m/s of vertical velocity lost per strike), a
clipped clack - the samples do not say what happened between them and the error is a random
draw per interval, of about the trapezoid's ``(dt/12) |d|`` with the second difference
``d_k = x_{k+1} - 2 x_k + x_{k-1}`` (for a sinusoid at a quarter of the sample rate the
interval's RMS error is ``0.097 dt |d|_rms``, at Nyquist ``0.16``). To leave resolved input out,
the curvature used is the smaller of ``d_k`` and its part the neighbours do not share,
``u_k = d_k - (d_{k-1} + d_{k+1})/2`` (a sinusoid of ``theta = omega dt`` has
``u = (1 - cos theta) d``: ~0 for slow content such as a hand's 5-10 Hz tremor, ``>= d`` from a
quarter of the sample rate up): ``m_k``, and ``Var = (dt/12)^2 m_k^2`` per n axis (``R~ m`` of the
specific force: a velocity variance, (m/s)^2; ``R~ m`` or ``m`` of the rate for the attitude,
rad^2), less the white noise's own share (``E m^2 = 5.93 q^2/dt`` per axis, which the process
noise already has; ``NOISE_SHARE``), floored at 0 (what the floor leaves of pure noise is ~2 % of
the white noise's velocity variance). It is added at the epoch ending after the sample as a
velocity jump there: ``Var(dv) += s``, ``Cov(dp, dv) += s D``, ``Var(dp) += s D^2`` (``D`` the
time from the sample to the epoch; its coupling into the velocity through the tilt within the
epoch is left out: ``< 1e-4`` rad per interval), so the velocity the ZUPTs after an impact find
is put at the impact instead of being spread over the move. Measured against the simulated
walks' true integration error (``benchmarks/study_track.py strikes``, 32 strikes per rate, the
vertical): the modelled sigma is 0.83x the true RMS over a heel strike at 100 Hz, 1.16x at
200 Hz, 1.3x at 400 Hz, and 0.85-1.0x over a swing without impact (1.1 vs 1.3 mm/s at 100 Hz).
Both bounds are needed: ``d`` alone counts a hand's tremor, which the samples resolve, as white
noise (the hand-held box's sides come out worse); ``u`` alone exceeds ``d`` from a quarter of the
sample rate up and overstates the error there.

**Impacts** (the phone set down with a clack). A ~5 ms impact of ~10-20 g is clipped at the
accelerometer's range and, at 100-400 Hz, barely sampled: the velocity change it causes is
not in the data. Model: a velocity step of unknown size ``delta ~ N(0, sigma^2 I)`` (n frame)
at the impact time ``t_i``, acquired as a ramp over the impact duration ``tau``:
``dv(t) = delta min(1, (t - t_i + tau/2) / tau)``. At the epoch ``t_e`` just after the impact
(epochs are placed at the last sample before and the first after the samples that may carry
it) this adds to the covariance::

    Var(dv) = sigma^2 I,  Cov(dp, dv) = sigma^2 D I,  Var(dp) = sigma^2 (D^2 + tau^2/12) I,
    D = t_e - t_i

Epochs strictly between ``before`` and ``after`` (the samples that may carry the impact,
:func:`impact_epochs`) make no rest updates: the phone is not at rest there. The position
stays continuous through the impact (its own uncertainty ``sigma tau/sqrt(12)``,
the rest is the ``D``-lever of the velocity step) while the velocity after the impact is
decoupled from the move before it: the RTS smoother does not spread the lost velocity over
the move (with ZUPTs after the impact, the step is estimated there).
The step's covariance (``sigma^2 I`` above) is the impact's own ``velocity_cov`` ((3, 3), n
frame) when it has one (:class:`phonenav.rests.Impact`: along the impulse, which a set-down gives
along the surface's normal; the other directions keep the velocity the samples carry through),
else ``sigma^2 I`` with its ``velocity_sigma`` (m/s) or ``FilterConfig.impact_velocity_sigma``.

**Bridged drop-outs** (the reader interpolated across ``(t0, t1)``: ``ImuData.bridged``).
The mechanisation integrates across with the samples' own dt; the interpolated samples carry
no information, so the true input may deviate from the straight line by an unknown amount.
Model: an unknown *constant* deviation ``df ~ N(0, sigma_a^2 I)`` of the specific force and
``dw ~ N(0, sigma_w^2 I)`` of the rate over the interval ``T`` (a hand move's acceleration
is band-limited to a few Hz, so over <= 0.2 s it is nearly constant): the covariance at the
interval's end gains ``Gamma diag(sigma_a^2 I, sigma_w^2 I) Gamma'`` with
``Gamma = int_0^T expm(F s) ds G_s`` (:func:`phonenav.eskf.discrete.add_sensor_step_cov`),
e.g. ``Var(dv) = sigma_a^2 T^2``, ``Var(dp) = sigma_a^2 T^4/4`` (plus the tilt terms).
``sigma_a``, ``sigma_w``: ``FilterConfig.bridge_accel_sigma``/``bridge_gyro_sigma`` when set,
else measured from the data next to the gap: the RMS residual of a straight-line fit (per
axis, the largest axis) to the samples within ``bridge_context_s`` on both sides (what a
straight line through the gap misses, if the gap's input is like its neighbours'), with the
floors ``bridge_accel_floor``/``bridge_gyro_floor``.
"""

from __future__ import annotations

import numba
import numpy as np

from ..quat import normalized, quat_mul, quat_to_dcm_into, rotvec_to_quat
from .state import IP, IV, NX


def unresolved_curvature(x) -> np.ndarray:
    """The unresolved curvature ``m_k`` of every sample (the numpy reference of the kernel's
    ``forward._unresolved``): of ``d_k = x_{k+1} - 2 x_k + x_{k-1}`` and
    ``u_k = d_k - (d_{k-1} + d_{k+1})/2`` the smaller in magnitude, in the units of ``x``.

    Args:
        x: (N, k) samples (specific force, m/s^2, or rate, rad/s), one row per sample.

    Returns:
        (N, k); rows 0, 1, N-2 and N-1 (no neighbours for ``u``) are 0.
    """
    x = np.asarray(x, float)
    m = np.zeros_like(x)
    d = x[2:] - 2.0 * x[1:-1] + x[:-2]
    d0 = d[1:-1]
    u = d0 - 0.5 * (d[:-2] + d[2:])
    m[2:-2] = np.where(np.abs(d0) < np.abs(u), d0, u)
    return m


def impact_list(impacts, default_sigma: float):
    """``[(t, S, body)]`` from times, ``(t, sigma)`` pairs or objects with ``t`` and optionally
    ``velocity_sigma`` (m/s) and ``direction`` (a body-frame unit vector), e.g.
    :class:`phonenav.rests.Impact`. ``S`` is the step's (3, 3) covariance: ``sigma^2 d d'`` in the
    body frame (``body`` True) along a direction ``d``, else ``sigma^2 I`` (n frame).

    Args:
        impacts: the impacts, or None.
        default_sigma: velocity-step 1-sigma when an impact gives none, m/s.
    """
    out = []
    for item in impacts or ():
        d = None
        if hasattr(item, "t"):
            t, s = float(item.t), getattr(item, "velocity_sigma", None)
            d = getattr(item, "direction", None)
        elif np.ndim(item) == 0:
            t, s = float(item), None
        else:
            t, s = float(item[0]), float(item[1])
        s = float(default_sigma if s is None else s)
        if d is None:
            out.append((t, s * s * np.eye(3), False))
            continue
        d = np.asarray(d, float)
        norm = float(np.linalg.norm(d)) if d.shape == (3,) else 0.0
        if not (np.isfinite(norm) and norm > 0):
            raise ValueError(f"impact at {t!r} s: its direction must be a non-zero finite 3-vector, got {d!r}")
        d = d / norm
        out.append((t, s * s * np.outer(d, d), True))
    return out


def attitudes_at(gyro: np.ndarray, t: np.ndarray, bias: np.ndarray, R0: np.ndarray, idx) -> np.ndarray:
    """(M, 3, 3) ``R_nb`` at samples ``idx``: ``R0`` turned by the bias-corrected gyro from sample
    0 (the nominal attitude the filter will have there, before its corrections; to ~1e-3 rad over
    a minute for a calibrated gyro).

    Args:
        gyro: (N, 3) rate, rad/s.
        t: (N,) time, s.
        bias: (3,) gyro bias, rad/s.
        R0: (3, 3) ``R_nb`` at sample 0.
        idx: (M,) sample indices.
    """
    idx = np.asarray(idx, dtype=np.int64)
    if idx.size == 0:
        return np.zeros((0, 3, 3))
    order = np.argsort(idx)
    q = _body_turns(np.ascontiguousarray(gyro, dtype=float), np.asarray(t, float),
                    np.asarray(bias, float), idx[order])
    C = np.empty((idx.size, 3, 3))
    for m in range(idx.size):  # per impact, not per sample
        quat_to_dcm_into(q[m], C[m])
    out = np.empty_like(C)
    out[order] = np.asarray(R0, float) @ C
    return out


@numba.njit(cache=True)
def _body_turns(gyro, t, bias, idx):
    """(M, 4) quaternions of the body's turn from sample 0 to each of the sorted samples ``idx``."""
    out = np.empty((idx.size, 4))
    qx, qy, qz, qw = 0.0, 0.0, 0.0, 1.0
    k = 0
    for m in range(idx.size):
        while k < idx[m]:
            dt = t[k + 1] - t[k]
            dx, dy, dz, dw = rotvec_to_quat(0.5 * (gyro[k, 0] + gyro[k + 1, 0]) * dt - bias[0] * dt,
                                            0.5 * (gyro[k, 1] + gyro[k + 1, 1]) * dt - bias[1] * dt,
                                            0.5 * (gyro[k, 2] + gyro[k + 1, 2]) * dt - bias[2] * dt, True)
            qx, qy, qz, qw = quat_mul(qx, qy, qz, qw, dx, dy, dz, dw)
            qx, qy, qz, qw = normalized(qx, qy, qz, qw)
            k += 1
        out[m, 0], out[m, 1], out[m, 2], out[m, 3] = qx, qy, qz, qw
    return out


def impact_epochs(t: np.ndarray, impacts, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices ``(before, after)`` bracketing each impact ``(t_i, sigma)``.

    Every sample within ``duration/2`` plus one sample interval of ``t_i`` may carry part of
    the impact (a sample stands for its interval; an anti-aliased or averaging sensor spreads
    the pulse over it): ``before`` is the last sample before that span, ``after`` the first
    after it (clipped to the record), so the velocity step falls inside one epoch interval.

    Args:
        t: (N,) sample times, s.
        impacts: ``[(t_i, sigma)]`` (:func:`impact_list`).
        duration: impact duration ``tau``, s.
    """
    ti = np.array([a for a, _ in impacts], float)
    n = t.size
    reach = 0.5 * duration + (float(np.median(np.diff(t))) if n > 1 else 0.0)
    after = np.clip(np.searchsorted(t, ti + reach, side="left"), 1, n - 1)
    before = np.clip(np.searchsorted(t, ti - reach, side="right") - 1, 0, n - 2)
    after = np.maximum(after, before + 1)
    return before.astype(np.int64), after.astype(np.int64)


def impact_noise(t_epoch: float, t_impact: float, sigma, duration: float) -> np.ndarray:
    """(15,15) covariance an impact adds at the epoch ``t_epoch`` after it (module docstring).

    Args:
        t_epoch: time of the epoch just after the impact, s.
        t_impact: impact time, s.
        sigma: velocity-step 1-sigma per axis (m/s), or the step's (3, 3) covariance ``S``
            (n frame, (m/s)^2).
        duration: impact duration ``tau``, s.
    """
    D = max(t_epoch - t_impact, 0.0)
    S = np.asarray(sigma, float)
    S = S * S * np.eye(3) if S.ndim == 0 else S
    Q = np.zeros((NX, NX))
    Q[IV:IV + 3, IV:IV + 3] = S
    Q[IP:IP + 3, IV:IV + 3] = Q[IV:IV + 3, IP:IP + 3] = S * D
    Q[IP:IP + 3, IP:IP + 3] = S * (D * D + duration * duration / 12.0)
    return Q


def bridged_epochs(t: np.ndarray, bridged) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices ``(start, end)`` of each bridged ``(t0, t1)``: the last sample at or
    before ``t0`` and the first at or after ``t1``.

    Args:
        t: (N,) sample times, s.
        bridged: ``(t0, t1)`` intervals, s.
    """
    b = np.asarray(list(bridged or ()), float).reshape(-1, 2)
    n = t.size
    start = np.clip(np.searchsorted(t, b[:, 0], side="right") - 1, 0, n - 2)
    end = np.clip(np.searchsorted(t, b[:, 1], side="left"), 1, n - 1)
    end = np.maximum(end, start + 1)
    return start.astype(np.int64), end.astype(np.int64)


def straight_line_residual(t: np.ndarray, x: np.ndarray) -> float:
    """RMS residual of a least-squares straight line through ``x`` (M,3) over ``t``, largest axis.

    Args:
        t: (M,) times, s.
        x: (M,3) samples.
    """
    if t.size < 3:
        return 0.0
    A = np.column_stack([np.ones_like(t), t - t.mean()])
    coef, *_ = np.linalg.lstsq(A, x, rcond=None)
    r = x - A @ coef
    return float(np.sqrt(np.max(np.mean(r * r, axis=0))))


def bridge_sigmas(t, accel, gyro, start: int, end: int, context_s: float, bridged_mask: np.ndarray):
    """``(sigma_a, sigma_w)`` measured next to the bridged samples ``start..end``.

    Args:
        t: (N,) sample times, s.
        accel: (N,3) specific force, m/s^2.
        gyro: (N,3) rate, rad/s.
        start: last real sample before the gap.
        end: first real sample after it.
        context_s: span on each side, s.
        bridged_mask: (N,) True for interpolated samples (excluded from the fit).
    """
    sel = ((t >= t[start] - context_s) & (t <= t[start])) | ((t >= t[end]) & (t <= t[end] + context_s))
    sel &= ~bridged_mask
    return straight_line_residual(t[sel], accel[sel]), straight_line_residual(t[sel], gyro[sel])
