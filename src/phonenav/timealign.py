"""Time offset between the accelerometer and gyroscope streams, estimated from the recording itself.

Why it matters: a phone's two sensors run in separate pipelines, so their time stamps can disagree by
tens of ms (Android often stamps the gyro late; a digital low-pass on the accelerometer delays it by
its group delay, ~``sqrt(2) / (2 pi f_c)`` = 11 ms for a 2nd-order 20 Hz Butterworth). An attitude
that runs ``d`` seconds late is wrong by ``delta_theta = d w`` during every rotation, and that tilt puts
``g d w`` of gravity into the horizontal acceleration: ``g d int(theta - theta_0) dt`` of position per
move - 5-10 mm for 20 ms and a few degrees of hand wobble.

What is observable. Gravity is the only direction the accelerometer and the gyro both see, so the
offset shows only through *tilt* rotations (about a horizontal axis). Across a whole move from rest
to rest the two sensors agree whatever the offset (the integrated rotation does not depend on when it
is stamped, and the ZUPT velocity error ``g d (theta_end - theta_start)`` vanishes for a move that ends
as level as it began), so a zero-velocity filter cannot see it. What differs is the *shape in time*:
with the gyro shifted by a trial offset ``d`` the strapdown acceleration in the level frame is

    a_n(t; d) = R_d(t) f_b(t) - [0, 0, g],   da_n/dd = R_d(t) (w(t + d) x f_b(t))   (~ g e_z x w_n)

which is the true translational acceleration plus ``(d - d_true)`` times the tilt-rate signal
``g e_z x w_n``. The translational part of a hand move is smooth: point-to-point reaching moves follow
the minimum-jerk profile (Flash & Hogan 1985, J. Neurosci. 5:1688), whose acceleration is a cubic in
normalised time ``u`` (a sideways bulge adds a quartic). So per move we project out polynomials of
degree :data:`POLY_DEGREE` in ``u`` (zero outside the move, where the phone rests) and fit ``d`` to what
is left - the wobble of the hand, which such a polynomial cannot follow. Gauss-Newton on ``d``
(re-propagating the attitude each step) after a coarse grid over +-:data:`SEARCH_S`.

Sigma: the spread of the per-move estimates (weighted by their information), ``/ sqrt(M)``, scaled by
``t_{0.975, M-1} / z_{0.975}`` (the spread of a few moves is itself uncertain), with the formal
white-noise sigma as a floor. A hand whose translation the polynomial does not follow (a turn of the
phone during the move, a hand that pivots) biases the per-move values; their spread is what says so. It is returned whatever its size: little tilt rotation (moves
without wobble, one smooth hump that the polynomial mostly absorbs, pure heading turns) gives a
large sigma, none an infinite one. :func:`phonenav.measure.measure` multiplies this likelihood by the
profile's prior and refines it with the shape's redundancy (:mod:`phonenav.uncertainty`), so the
offset is always applied and always in the covariance.

Where the delay picture holds: a low-pass of group delay ``tau`` acts on a signal at frequency ``f``
as a delay ``tau(f)`` times a gain ``|H(f)|``. For a first-order filter ``tau(f) = tau_0 / (1 + (f/f_c)^2)``
and ``|H| = (1 + (f/f_c)^2)^-1/2``: up to ``f = f_c / 5`` the delay is within 4 % of its DC value and
the gain within 2 % of 1 (Butterworth filters of higher order are flatter). The hand's tilts
(0.3-2 Hz) are below a fifth of a phone's cut-off (5-50 Hz) except for a 5 Hz filter and brisk
wobble, where the offset estimated is the delay at the wobble's frequency, a few ms short of the DC
value. It fails near and above the cut-off: a 5 Hz low-pass on 8-12 Hz tremor or on a clack's
impact attenuates and delays them by a frequency-dependent amount no single offset removes.

Applying it: :func:`apply_time_offset` shifts the gyro stream, ``w_corrected(t) = w(t + offset)``,
before anything else runs (rests, filter), on the same time base: from the raw stream when the
recording keeps it, otherwise by re-interpolating (a shift is just re-interpolation). The offset
is estimated on the data as read, where both streams are still meaningful.

Sign: ``offset_s`` = gyro time stamp minus accelerometer time stamp of the same physical instant;
positive = gyro stamped late (or the accelerometer delayed by a filter: negative).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numba
import numpy as np
from .data import ImuData, RecordingError
from .quantiles import norm_ppf, t_ppf

POLY_DEGREE = 4
"""Degree of the per-move polynomial that absorbs the translational acceleration (minimum jerk: 3)."""
SEARCH_S = 0.15
"""Half-width of the coarse grid of trial offsets, s."""
GRID_STEP_S = 0.01
"""Step of the coarse grid, s."""
MAX_SIGMA_S = 0.005
"""An estimate whose sigma exceeds this (s) counts as not observable from the moves alone."""
MAX_MOVES = 200
"""At most this many moves (those with the most tilt rotation) enter the estimate."""


@dataclass
class TimeOffset:
    """The accelerometer-gyro time offset as the moves of one recording tell it.

    Attributes:
        offset_s: gyro stamp minus accelerometer stamp of the same instant, s (0 without information).
        sigma_s: 1-sigma of ``offset_s``, s (infinite when the moves carry no information).
        n_moves: moves used.
        per_move_s: the per-move estimates, s (what the spread part of the sigma comes from).
    """

    offset_s: float
    sigma_s: float
    n_moves: int
    per_move_s: list = field(default_factory=list)

    @property
    def observable(self) -> bool:
        """Whether the moves alone pin the offset to :data:`MAX_SIGMA_S` or better."""
        return bool(math.isfinite(self.sigma_s) and self.sigma_s <= MAX_SIGMA_S)

    def to_json_dict(self) -> dict:
        """``{"moves_s", "moves_sigma_s", "n_moves"}`` (None for a sigma without information)."""
        return {"moves_s": float(self.offset_s),
                "moves_sigma_s": float(self.sigma_s) if math.isfinite(self.sigma_s) else None,
                "n_moves": int(self.n_moves)}


# ----------------------------------------------------------------------------- kernels


@numba.njit(cache=True)
def _propagate(w, dt, R0):
    """Attitude ``R_nb`` at each sample from ``R0`` by ``R_{k+1} = R_k exp(S(wbar_k dt_k))``,
    ``wbar_k`` the interval's mean rate (midpoint rule, no half-sample lag). (N,3),(N-1,),(3,3) -> (N,3,3)."""
    n = w.shape[0]
    R = np.empty((n, 3, 3))
    for i in range(3):
        for j in range(3):
            R[0, i, j] = R0[i, j]
    E = np.empty((3, 3))
    for k in range(n - 1):
        x = 0.5 * (w[k, 0] + w[k + 1, 0]) * dt[k]
        y = 0.5 * (w[k, 1] + w[k + 1, 1]) * dt[k]
        z = 0.5 * (w[k, 2] + w[k + 1, 2]) * dt[k]
        th2 = x * x + y * y + z * z
        if th2 < 1e-12:
            a, b = 1.0 - th2 / 6.0, 0.5 - th2 / 24.0
        else:
            th = math.sqrt(th2)
            a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th2
        E[0, 0] = 1.0 - b * (y * y + z * z)
        E[1, 1] = 1.0 - b * (x * x + z * z)
        E[2, 2] = 1.0 - b * (x * x + y * y)
        E[0, 1] = -a * z + b * x * y
        E[1, 0] = a * z + b * x * y
        E[0, 2] = a * y + b * x * z
        E[2, 0] = -a * y + b * x * z
        E[1, 2] = -a * x + b * y * z
        E[2, 1] = a * x + b * y * z
        for i in range(3):
            for j in range(3):
                R[k + 1, i, j] = R[k, i, 0] * E[0, j] + R[k, i, 1] * E[1, j] + R[k, i, 2] * E[2, j]
    return R


# ----------------------------------------------------------------------------- moves


def _rolling_std(x: np.ndarray, L: int) -> np.ndarray:
    """Sum over axes of the centred rolling std of ``x`` (N, 3) over ``L`` samples."""
    n = len(x)
    c1 = np.vstack([np.zeros((1, 3)), np.cumsum(x, axis=0)])
    c2 = np.vstack([np.zeros((1, 3)), np.cumsum(x * x, axis=0)])
    h = L // 2
    i0 = np.clip(np.arange(n) - h, 0, n)
    i1 = np.clip(np.arange(n) + h + 1, 0, n)
    cnt = (i1 - i0)[:, None]
    m = (c1[i1] - c1[i0]) / cnt
    v = (c2[i1] - c2[i0]) / cnt - m * m
    return np.sqrt(np.maximum(v, 0.0)).sum(axis=1)


def find_moves(imu: ImuData, k_sigma: float = 5.0, min_rest_s: float = 0.5) -> list[tuple[int, int]]:
    """Sample ranges ``[i0, i1)`` of the moves between still periods.

    Still: 0.25-s rolling std of accel and gyro both below 3x their 10th percentile, for at least
    ``min_rest_s``. A move between two still periods starts at the first sample after the middle of
    the first one whose 5-sample mean of the accelerometer leaves that rest's mean by more than
    ``k_sigma`` of its std (and ends symmetrically before the next rest), so its edges are found to
    a few samples - minimum-jerk acceleration grows linearly from zero. The edges come from the
    accelerometer alone, so a late or early gyro does not move them.

    Args:
        imu: the recording.
        k_sigma: threshold in rest standard deviations.
        min_rest_s: shortest still period, s.
    """
    rate = imu.rate_hz
    L = max(3, int(0.25 * rate))
    sa, sw = _rolling_std(imu.accel, L), _rolling_std(imu.gyro, L)
    quiet = (sa < 3 * np.percentile(sa, 10) + 1e-12) & (sw < 3 * np.percentile(sw, 10) + 1e-15)
    d = np.diff(np.concatenate([[0], quiet.astype(int), [0]]))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    rests = [(a, b) for a, b in zip(starts, ends) if b - a >= min_rest_s * rate]
    ker = np.ones(5) / 5.0
    fa = np.column_stack([np.convolve(imu.accel[:, i], ker, "same") for i in range(3)])
    moves = []
    for (a0, b0), (a1, b1) in zip(rests[:-1], rests[1:]):
        def reference(a, b):
            core = slice(a + (b - a) // 4, b - (b - a) // 4)
            return fa[core].mean(0), fa[core].std(0) + 1e-9

        ma, sa_ = reference(a0, b0)
        na, sna = reference(a1, b1)
        m0, m1 = (a0 + b0) // 2, (a1 + b1) // 2
        off0 = (np.abs(fa[m0:m1] - ma) > k_sigma * sa_).any(1)
        off1 = (np.abs(fa[m0:m1] - na) > k_sigma * sna).any(1)
        if not off0.any() or not off1.any():
            continue
        s = m0 + int(np.argmax(off0)) - 2
        e = m0 + len(off1) - int(np.argmax(off1[::-1])) + 2
        if e - s > 0.2 * rate:
            moves.append((max(int(s), 0), min(int(e), len(imu))))
    return moves


# ----------------------------------------------------------------------------- estimate


def _level_attitude(f: np.ndarray) -> np.ndarray:
    """``R_nb`` with z along the measured specific force (up) and zero heading."""
    z = f / np.linalg.norm(f)
    ref = np.array([0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    return np.vstack([x, np.cross(z, x), z])


def _shifted(t: np.ndarray, y: np.ndarray, d: float, ts: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(ts + d, t, y[:, k]) for k in range(3)])


class _MoveFit:
    """One move's data and its polynomial projector (precomputed once)."""

    def __init__(self, imu: ImuData, i0: int, i1: int, pad: int, g: float, levels: bool = False):
        n = len(imu)
        self.a, self.b = max(0, i0 - pad), min(n, i1 + pad)
        self.ts = imu.t[self.a:self.b]
        self.dt = np.diff(self.ts)
        self.f = imu.accel[self.a:self.b]
        pre = imu.accel[max(0, self.a - pad):self.a + 1]
        self.R0 = _level_attitude(pre.mean(axis=0))
        u = (self.ts - imu.t[i0]) / max(imu.t[i1 - 1] - imu.t[i0], 1e-9)
        B = np.vander(np.clip(u, 0, 1), POLY_DEGREE + 1)
        if not levels:
            B = B * ((u >= 0) & (u <= 1))[:, None]
        self.Q = np.linalg.qr(B)[0]
        self.g = g

    def residuals(self, t: np.ndarray, gyro: np.ndarray, d: float):
        """(projected a_n, projected d a_n / d d), each (n, 3)."""
        w = _shifted(t, gyro, d, self.ts)
        R = _propagate(w, self.dt, self.R0)
        an = np.einsum("nij,nj->ni", R, self.f)
        an[:, 2] -= self.g
        s = np.einsum("nij,nj->ni", R, np.cross(w, self.f))
        Q = self.Q
        return an - Q @ (Q.T @ an), s - Q @ (Q.T @ s)


def estimate_time_offset(imu: ImuData, moves: list[tuple[int, int]] | None = None, g: float | None = None,
                         iterations: int = 4, levels: bool = False) -> TimeOffset:
    """Estimate the accelerometer-gyro time offset from the tilt rotations of the moves.

    See the module docstring for the method and what is observable.

    Args:
        imu: the recording, both streams on one time base, before any correction.
        moves: sample ranges ``[i0, i1)`` of the moves (default :func:`find_moves`).
        g: local gravity, m/s^2 (default: the median ``|f|`` of the recording).
        iterations: Gauss-Newton steps after the coarse grid.
        levels: let the level of ``a_n`` differ before and after each move (a phone turned between
            poses, whose residual accelerometer bias then points elsewhere in n; calibration
            recordings). False for hand-held moves between level rests.

    Returns:
        :class:`TimeOffset`.
    """
    if moves is None:
        moves = find_moves(imu)
    if g is None:
        g = float(np.median(np.linalg.norm(imu.accel, axis=1)))
    rate = imu.rate_hz
    pad = max(2, int(round(0.1 * rate)))
    fits = [_MoveFit(imu, a, b, pad, g, levels) for a, b in moves if b - a > 3 * (POLY_DEGREE + 1)]
    none = TimeOffset(0.0, math.inf, len(fits), [])
    if not fits:
        return none
    t, gyro = imu.t, imu.gyro
    if len(fits) > MAX_MOVES:
        info = [float(np.sum(f.residuals(t, gyro, 0.0)[1] ** 2)) for f in fits]
        keep = np.argsort(info)[::-1][:MAX_MOVES]
        fits = [fits[k] for k in sorted(keep)]

    def cost(d):
        return sum(float(np.sum(f.residuals(t, gyro, d)[0] ** 2)) for f in fits)

    grid = np.arange(-SEARCH_S, SEARCH_S + 1e-12, GRID_STEP_S)
    d = float(grid[int(np.argmin([cost(x) for x in grid]))])
    for _ in range(iterations):
        parts = [f.residuals(t, gyro, d) for f in fits]
        num = np.array([-np.sum(r * s) for r, s in parts])
        den = np.array([np.sum(s * s) for _, s in parts])
        if den.sum() <= 0:
            return none
        step = float(num.sum() / den.sum())
        d = float(np.clip(d + step, -2 * SEARCH_S, 2 * SEARCH_S))
        if abs(step) < 1e-6:
            break
    parts = [f.residuals(t, gyro, d) for f in fits]
    num = np.array([-np.sum(r * s) for r, s in parts])
    den = np.array([np.sum(s * s) for _, s in parts])
    res2 = np.array([np.sum(r * r) for r, _ in parts])
    M = len(fits)
    D = den.sum()
    per = d + num / np.maximum(den, 1e-300)
    # residual variance per sample, inflated for its correlation (~ one independent value per 0.1 s)
    n_samp = sum(len(f.ts) * 3 for f in fits)
    corr = max(1.0, 0.1 * rate)
    formal = math.sqrt(res2.sum() / max(n_samp - M * (POLY_DEGREE + 2), 1) * corr / D) if D > 0 else math.inf
    if M >= 3:
        d_hat = d + num.sum() / D
        # the spread of M per-move values is known to M - 1 degrees of freedom: scaled by the ratio of
        # Student's t to the normal quantile (97.5 %), so that a few moves do not give a sigma too small
        t_ratio = float(t_ppf(0.975, M - 1) / norm_ppf(0.975))
        spread = t_ratio * math.sqrt(M / (M - 1) * np.sum(den**2 * (per - d_hat) ** 2)) / D
    else:
        spread = 0.0
    sigma = max(formal, spread)
    if not math.isfinite(sigma):
        return none
    return TimeOffset(d, sigma, M, per.tolist())


def apply_time_offset(imu: ImuData, offset_s: float) -> ImuData:
    """The recording with the gyro moved back by ``offset_s``: ``w_corrected(t) = w(t + offset_s)``.

    On the same time base (same samples, so rest indices stay valid): from the raw gyro stream in
    ``imu.meta["streams"]`` when present (one interpolation, exact), otherwise by re-interpolating
    the gyro channel. Where ``t + offset_s`` falls outside the stream (the first or last
    ``|offset_s|``, inside the first or last rest), the edge sample is held.

    Args:
        imu: the recording.
        offset_s: gyro stamp minus accelerometer stamp, s (as :func:`estimate_time_offset` returns).
    """
    if not math.isfinite(offset_s) or abs(offset_s) > 1.0:
        raise RecordingError(imu.source, f"time offset must be finite and below 1 s, got {offset_s!r} s")
    if offset_s == 0.0:
        return imu
    meta = dict(imu.meta)
    meta["notes"] = list(meta.get("notes", [])) + [f"gyro stream shifted by {-offset_s * 1e3:+.1f} ms (accelerometer-gyro time offset)"]
    streams = imu.meta.get("streams")
    if isinstance(streams, dict) and "t_gyro" in streams and "gyro" in streams:
        w = _shifted(np.asarray(streams["t_gyro"], float), np.asarray(streams["gyro"], float), offset_s, imu.t)
        meta["streams"] = dict(streams, t_gyro=np.asarray(streams["t_gyro"], float) - offset_s)
    else:
        w = _shifted(imu.t, imu.gyro, offset_s, imu.t)
    return dataclasses.replace(imu, gyro=w, meta=meta)
