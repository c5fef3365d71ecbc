"""Checks that the accelerometer and the gyroscope describe the same motion (no file reading here).

**Axes.** At rest the accelerometer reads ``f = -g``: its direction ``u = f / |f|`` is gravity's,
fixed in the navigation frame. Between two rests A and B the body turned by ``R_AB``, the gyro's
rates integrated (``dR/dt = R [w]x``), so

    u_B = R_AB^T u_A        (body frame)

whatever happened in between (the linear acceleration of the move does not enter: both ends are
rests). A swapped or relabelled axis, a sign flip or a handedness flip in one stream breaks this:
the accelerometer then agrees with the gyro turned by a signed permutation ``P`` (the body rate is
``P w``). :func:`axis_fit` finds the rests (still blocks: small rate, ``|f|`` near its median),
predicts each rest's ``u`` from the one before under each of the 48 signed permutations (with the
gyro as read) and each gyro unit (rad/s, deg/s read as rad/s, rad/s read as deg/s: with the axes as
labelled), and compares the angles. The labelled axes and unit are refused only when they miss by
more than :data:`MIN_WRONG_RAD` (rms, and on :data:`MIN_PAIRS` pairs or more) and another
hypothesis predicts the same pairs within :data:`MAX_BEST_RAD`: when the motion between rests
returns to the same attitude (a foot's stance after stance), every hypothesis predicts the rests
well and none is refused.

For a proper ``P`` (det +1) the rates ``P w`` integrate to ``P R P^T``, so two integrations (``w``
and ``-w``) serve all 48. A turn about gravity (yaw) leaves ``u`` unchanged under the right axes but
tilts it under a wrong one, so the heading turns between rests (a turn of the phone between
corners, a walk's U-turn) are what tells the axes apart; a phone that only slides flat, keeping
its heading, leaves a swapped axis unseen. Relabelling both streams alike (the same swap in the
accelerometer and the gyro) flips the handedness (``P = -I``), which a turn about gravity does not
show either: only tilting between rests does.

**Time units.** Two streams of one recording cover the same time span. When their spans differ by
a factor near 1e3, 1e6 or 1e9, one time column is in ms, us or ns but was read as s (or the
reverse); :func:`time_unit_factor` tells which, when exactly one stream's rate is implausible for
an IMU and the rescaled spans agree.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

BLOCK_S = 0.01
"""Block length of the block means the check runs on, s."""
STILL_RATE = 0.3
"""Largest |w| of a still block, rad/s (in the units as read, or a deg/s gyro's rad/s)."""
STILL_DEVIATION = 0.05
"""Largest ||f| - median |f|| / median |f| of a still block."""
MIN_REST_S = 0.1
STILL_BLOCKS = 1
"""Blocks averaged once more for telling still from moving (1: the blocks themselves; coarser
blocks take slow parts of moves for rests)."""
"""Shortest run of still blocks taken as a rest, s."""
MIN_PAIRS = 1
"""Fewest rest pairs that the labelled hypothesis misses and the best one predicts, for a decision
(a walk's U-turn is one pair)."""
MAX_BEST_RAD = 0.08
"""Largest rms angle error of the best hypothesis for a decision (gyro drift and rest motion), rad."""
MIN_WRONG_RAD = 0.15
"""Least rms miss of the labelled axes for a refusal, rad."""
MIN_WRONG_UNIT_RAD = 0.5
"""Least rms miss of the gyro unit as read for a unit correction, rad (see :func:`axis_fit`)."""
MIN_RATIO = 4.0
"""Least ratio of the labelled hypothesis' rms error to the best's for a refusal."""
MAX_SEGMENT_S = 30.0
"""Longest span between two rests compared, s (a box's slow moves take 3-5 s, a walk's U-turn a
few; a 0.01 rad/s gyro bias turns 0.1 rad in it)."""
BATCH_VALUES = 1_000_000
"""Numbers held at once while the segments are integrated (8 MB)."""
MAX_RESTS = 1000
"""Most rests compared (the longest), so a long recording's check stays small."""
RATE_RANGE_HZ = (1.0, 20_000.0)
"""Sample rates an IMU stream can have, Hz."""
SPAN_TOLERANCE = 0.1
"""Largest relative mismatch of the two spans after a unit factor is applied."""

_PERMS = [(p, s) for p in itertools.permutations(range(3)) for s in itertools.product((1.0, -1.0), repeat=3)]
SCALES = {"as read": 1.0, "deg/s read as rad/s": np.pi / 180.0, "rad/s read as deg/s": 180.0 / np.pi}
"""Gyro unit hypotheses: the factor the rates as read are multiplied by."""


@dataclass(frozen=True)
class AxisFit:
    """How well the axis and gyro unit hypotheses predict the gravity direction at each rest from the
    one before (angles between predicted and seen directions, rms over the pairs of consecutive
    rests).

    Attributes:
        axes: the best signed permutation other than the labelled one, with the gyro as read, as
            gyro columns with signs, e.g. ``("+z", "+y", "+x")``: the accelerometer's x turns with
            the gyro's z, ...
        rms_axes: its rms angle error, rad.
        labelled_axes: the labelled axes' rms angle error, rad.
        wrong_axes: pairs the labelled axes miss by more than :data:`MIN_WRONG_RAD` and the best
            axes predict within :data:`MAX_BEST_RAD`.
        unit: the best gyro unit other than "as read" for the axes as labelled (a key of :data:`SCALES`).
        rms_unit, labelled_unit, wrong_unit: the same for the unit (misses by more than
            :data:`MIN_WRONG_UNIT_RAD`).
        pairs: pairs of consecutive rests compared.
    """

    axes: tuple
    rms_axes: float
    labelled_axes: float
    wrong_axes: int
    unit: str
    rms_unit: float
    labelled_unit: float
    wrong_unit: int
    pairs: int

    @staticmethod
    def _beats(rms: float, labelled: float, wrong: int, miss: float) -> bool:
        return wrong >= MIN_PAIRS and rms <= MAX_BEST_RAD and labelled >= max(miss, MIN_RATIO * rms)

    @property
    def axes_inconsistent(self) -> bool:
        """The axes as labelled do not describe the accelerometer's motion; another signed
        permutation of the gyro axes does."""
        return self._beats(self.rms_axes, self.labelled_axes, self.wrong_axes, MIN_WRONG_RAD)

    @property
    def unit_inconsistent(self) -> bool:
        """The gyro unit as read does not describe the accelerometer's motion (by more than
        :data:`MIN_WRONG_UNIT_RAD`); another unit does, and no permutation of the axes does."""
        return (self._beats(self.rms_unit, self.labelled_unit, self.wrong_unit, MIN_WRONG_UNIT_RAD)
                and not self.axes_inconsistent)

    @property
    def inconsistent(self) -> bool:
        """The axes or the gyro unit as labelled contradict the accelerometer's rests."""
        return self.axes_inconsistent or self.unit_inconsistent

    def describe(self) -> str:
        """One phrase for a message: what the rests agree with, and how far the labelled axes are off."""
        if self.axes_inconsistent:
            what, rms, lab = f"the gyro read as ({', '.join(self.axes)})", self.rms_axes, self.labelled_axes
        else:
            what, rms, lab = f"the gyro with {self.unit}", self.rms_unit, self.labelled_unit
        return (f"between {self.pairs + 1} rests the gravity direction turns as {what} says "
                f"({np.degrees(rms):.1f} deg rms); as labelled it is off by {np.degrees(lab):.0f} deg rms")


def _name(p: tuple, s: tuple) -> tuple:
    return tuple(("+" if sj > 0 else "-") + "xyz"[pj] for pj, sj in zip(p, s))


def _block_means(t: np.ndarray | None, x: np.ndarray, k: int) -> tuple[np.ndarray | None, np.ndarray]:
    """Means of ``k`` consecutive samples of ``t`` (None: not needed) and ``x``."""
    m = x.shape[0] // k
    if k == 1:
        return (None if t is None else t[:m].copy()), x[:m].copy()
    at = np.arange(0, m * k, k)
    return (None if t is None else np.add.reduceat(t[: m * k], at) / k), np.add.reduceat(x[: m * k], at, axis=0) / k


def _still(tb: np.ndarray, fb: np.ndarray) -> np.ndarray:
    """Blocks where ``|f|`` is within :data:`STILL_DEVIATION` of its median and its direction turns
    slower than :data:`STILL_RATE` (central differences; one-sided at the ends)."""
    norm = np.sqrt(np.einsum("ij,ij->i", fb, fb))
    med = float(np.median(norm))
    turn = np.zeros(norm.size)
    if norm.size > 2:  # |u_(i+1) - u_(i-1)|^2 = 2 - 2 cos(angle), from the dot product (no (N, 3) temporaries)
        cos = np.einsum("ij,ij->i", fb[2:], fb[:-2]) / np.maximum(norm[2:] * norm[:-2], 1e-300)
        turn[1:-1] = np.sqrt(np.maximum(2.0 - 2.0 * cos, 0.0)) / np.maximum(tb[2:] - tb[:-2], 1e-12)
        turn[0], turn[-1] = turn[1], turn[-2]
    return (turn < STILL_RATE) & (np.abs(norm - med) < STILL_DEVIATION * med)


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products ``a b`` of quaternion arrays (..., 4), scalar first."""
    return np.stack([
        a[..., 0] * b[..., 0] - a[..., 1] * b[..., 1] - a[..., 2] * b[..., 2] - a[..., 3] * b[..., 3],
        a[..., 0] * b[..., 1] + a[..., 1] * b[..., 0] + a[..., 2] * b[..., 3] - a[..., 3] * b[..., 2],
        a[..., 0] * b[..., 2] - a[..., 1] * b[..., 3] + a[..., 2] * b[..., 0] + a[..., 3] * b[..., 1],
        a[..., 0] * b[..., 3] + a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1] + a[..., 3] * b[..., 0]], axis=-1)


def _segment_rotations(tb: np.ndarray, wb: np.ndarray, starts: np.ndarray, ends: np.ndarray,
                       scales: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``R_AB`` (body B in body A) of each segment ``[starts[i], ends[i]]`` of blocks, for each rate
    scale: the rates ``scale * w`` integrated with each step's mean rate (quaternion exponential).

    Each segment's steps are laid side by side (padded with identity steps) and multiplied in a
    tree, adjacent pairs first, keeping their order: log2(steps) vectorised passes instead of one
    per step; segments go in batches of about :data:`BATCH_VALUES` numbers.

    Returns:
        (the angle turned along the way (scales, segments), rad; rotations (scales, segments, 3, 3)).
    """
    length = ends - starts
    n_seg, top = starts.size, max(int(length.max()) if length.size else 1, 1)
    turned = np.zeros((scales.size, n_seg))
    q_all = np.zeros((scales.size, n_seg, 4))
    batch = max(int(BATCH_VALUES // (scales.size * top * 4)), 1)
    for lo in range(0, n_seg, batch):
        sl = slice(lo, min(lo + batch, n_seg))
        k = starts[sl, None] + np.arange(top)[None]  # (batch, top) step indices
        live = np.arange(top)[None] < length[sl, None]
        k = np.where(live, k, 0)
        step = 0.5 * (wb[k] + wb[k + 1]) * (tb[k + 1] - tb[k])[..., None]  # rotation vectors, rad
        step[~live] = 0.0
        ang1 = np.linalg.norm(step, axis=2)
        turned[:, sl] = np.abs(scales)[:, None] * ang1.sum(axis=1)[None]
        ang = np.abs(scales)[:, None, None] * ang1[None]  # (scales, batch, top)
        half = 0.5 * ang
        sinc = np.where(ang1[None] > 1e-12, np.sin(half) / np.maximum(ang, 1e-300), 0.5) * scales[:, None, None]
        q = np.concatenate([np.cos(half)[..., None], step[None] * sinc[..., None]], axis=3)
        while q.shape[2] > 1:  # pairwise products, order kept
            if q.shape[2] % 2:
                q = np.concatenate([q, np.broadcast_to(np.array([1.0, 0.0, 0.0, 0.0]), q.shape[:2] + (1, 4))], axis=2)
            q = _qmul(q[:, :, 0::2], q[:, :, 1::2])
        q_all[:, sl] = q[:, :, 0]
    q = q_all / np.linalg.norm(q_all, axis=2, keepdims=True)
    w0, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return turned, np.stack([
        np.stack([w0 * w0 + x * x - y * y - z * z, 2 * (x * y - w0 * z), 2 * (x * z + w0 * y)], axis=-1),
        np.stack([2 * (x * y + w0 * z), w0 * w0 - x * x + y * y - z * z, 2 * (y * z - w0 * x)], axis=-1),
        np.stack([2 * (x * z - w0 * y), 2 * (y * z + w0 * x), w0 * w0 - x * x - y * y + z * z], axis=-1)], axis=-2)


def _rests(tb: np.ndarray, fb: np.ndarray) -> list[tuple[int, int]]:
    """Runs ``[i0, i1)`` of still blocks (:func:`_still`, judged on blocks of :data:`STILL_BLOCKS`)
    at least :data:`MIN_REST_S` long, told by the accelerometer alone (so that every hypothesis
    about the gyro is tested on the same rests)."""
    c = STILL_BLOCKS if tb.size >= 4 * STILL_BLOCKS else 1
    tc, fc = _block_means(tb, fb, c)
    still = _still(tc, fc)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], still.astype(np.int8), [0]])))
    # the coarse blocks at a run's ends may hold the start or end of a move: left out
    runs = [(int(a + (c > 1)) * c, int(b - (c > 1)) * c) for a, b in zip(edges[::2], edges[1::2]) if b - a > 2 * (c > 1)]
    return [(a, b) for a, b in runs if tb[b - 1] - tb[a] >= MIN_REST_S]


def axis_fit(t: np.ndarray, accel: np.ndarray, t_gyro: np.ndarray, gyro: np.ndarray) -> AxisFit | None:
    """Test the axis and gyro unit hypotheses on the recording's rests (module docstring).

    Args:
        t: (N,) accelerometer time, s.
        accel: (N, 3) specific force (any unit: only its direction is used).
        t_gyro: (M,) gyro time, s.
        gyro: (M, 3) angular rate as read, rad/s.

    Returns:
        The fit, or None when the recording has fewer than two rests.
    """
    if t.size < 20 or t_gyro.size < 20:
        return None
    t, t_gyro = np.asarray(t, float), np.asarray(t_gyro, float)
    k = max(int(round(BLOCK_S * (t.size - 1) / (t[-1] - t[0]))), 1)
    tb, fb = _block_means(t, np.ascontiguousarray(accel, float), k)
    if tb.size < 5:
        return None
    rests = _rests(tb, fb)
    if len(rests) > MAX_RESTS:  # the longest ones, in time order
        rests = sorted(sorted(rests, key=lambda r: r[0] - r[1])[:MAX_RESTS])
    if len(rests) < 2:
        return None
    if t_gyro is t or (t_gyro.shape == t.shape and np.array_equal(t_gyro, t)):
        wb = _block_means(None, np.ascontiguousarray(gyro, float), k)[1]
    else:
        kg = max(int(round(BLOCK_S * (t_gyro.size - 1) / (t_gyro[-1] - t_gyro[0]))), 1)
        tgb, wgb = _block_means(t_gyro, np.ascontiguousarray(gyro, float), kg)
        if tgb.size < 2:
            return None
        wb = np.column_stack([np.interp(tb, tgb, wgb[:, j]) for j in range(3)])
    centre = np.array([(a + b - 1) // 2 for a, b in rests], dtype=np.int64)
    u = np.array([fb[a:b].mean(axis=0) for a, b in rests])
    u /= np.linalg.norm(u, axis=1)[:, None]
    short = np.flatnonzero(tb[centre[1:]] - tb[centre[:-1]] <= MAX_SEGMENT_S)  # pairs the gyro drift allows
    if short.size == 0:
        return None
    u_a, u_b = u[short], u[short + 1]
    passes = [(unit, sign) for unit in SCALES for sign in (1.0, -1.0)]
    turned, rel_all = _segment_rotations(tb, wb, centre[short], centre[short + 1],
                                         np.array([sign * SCALES[unit] for unit, sign in passes]))
    keys, preds = [], []
    for (unit, sign), rel in zip(passes, rel_all):
        for p, s in _PERMS:
            Q = np.zeros((3, 3))
            Q[np.arange(3), list(p)] = np.asarray(s)  # (P w)_i = s_i w_{p_i}
            if np.linalg.det(Q) * sign < 0:
                continue  # P = sign * Q' with Q' proper: the other pass integrates it
            Qp = sign * Q  # proper: the rates Qp w integrate to Qp R Qp^T
            RP = np.einsum("ij,kjl,ml->kim", Qp, rel, Qp)
            keys.append((unit, p, s))
            preds.append(np.einsum("kji,kj->ki", RP, u_a))  # R_AB^T u_A
    pred = np.array(preds)  # (hypotheses, pairs, 3)
    err = np.arccos(np.clip(np.sum(pred * u_b[None], axis=2), -1.0, 1.0))
    rms = np.sqrt(np.mean(err ** 2, axis=1))
    labelled = keys.index(("as read", (0, 1, 2), (1.0, 1.0, 1.0)))
    # the axes: the 48 signed permutations with the gyro as read; the unit: the other scales with the
    # axes as labelled (a scale of 1/57 predicts almost no turning, which fits any recording whose
    # rests all face the same way, so a unit needs the larger miss MIN_WRONG_UNIT_RAD)
    as_read = [j for j, key in enumerate(keys) if key[0] == "as read" and j != labelled]
    ja = as_read[int(np.argmin(rms[as_read]))]
    other = [j for j, key in enumerate(keys) if key[0] != "as read" and key[1:] == keys[labelled][1:]]
    ju = other[int(np.argmin(rms[other]))]

    def compare(j, miss):
        """(rms of j, rms of the labelled, pairs the labelled misses by ``miss`` and j predicts)."""
        return (float(rms[j]), float(rms[labelled]),
                int(np.sum((err[labelled] > miss) & (err[j] < MAX_BEST_RAD))))

    return AxisFit(_name(*keys[ja][1:]), *compare(ja, MIN_WRONG_RAD), keys[ju][0], *compare(ju, MIN_WRONG_UNIT_RAD),
                   int(err.shape[1]))


def time_unit_factor(span_a: float, rate_a: float, span_g: float, rate_g: float) -> tuple[str, float] | None:
    """The stream whose time is in another unit, and the factor that corrects it, or None.

    Args:
        span_a: the accelerometer's time span as read, s.
        rate_a: its sample rate as read, Hz.
        span_g: the gyroscope's time span as read, s.
        rate_g: its sample rate as read, Hz.

    Returns:
        (``"accelerometer"`` or ``"gyroscope"``, the factor its times are multiplied by), when the
        spans differ by ~1e3, 1e6 or 1e9 and exactly one stream's rate is outside
        :data:`RATE_RANGE_HZ` and inside it once corrected; else None.
    """
    if not (span_a > 0 and span_g > 0 and rate_a > 0 and rate_g > 0):
        return None
    lo, hi = RATE_RANGE_HZ

    def ok(rate):
        return lo <= rate <= hi

    ratio = span_a / span_g
    for f in (1e3, 1e6, 1e9):
        for factor in (f, 1.0 / f):
            if abs(ratio / factor - 1.0) > SPAN_TOLERANCE:
                continue
            # the accelerometer's times are factor x the gyro's: one of them is in the wrong unit
            if not ok(rate_a) and ok(rate_g) and ok(rate_a * factor):
                return "accelerometer", 1.0 / factor
            if not ok(rate_g) and ok(rate_a) and ok(rate_g / factor):
                return "gyroscope", factor
    return None
