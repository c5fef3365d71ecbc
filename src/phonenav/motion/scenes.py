"""Ready-made motions: the seed's square, rectangles, boxes, polygons, paths and a drawn hand-held run.

Each is a :func:`~phonenav.motion.core.scenario`; :func:`realistic` draws every free parameter
(timings, wobble, heading, curved paths, tilt) and optionally the hand's artefacts of
:mod:`phonenav.motion.handheld` (tremor and drift at the rests, a clack onto each corner).
"""

from __future__ import annotations

import numpy as np

from .core import Motion, Truth, scenario
from .handheld import Clack, RestTremor
from .styles import draw_style


SEED_SIDE = 0.3
"""Seed square side, m."""
SEED_OMEGA = np.pi
"""Seed ``w``, rad/s: one period of ``a = f sin(w t)`` per 2-s side."""
SEED_F = 0.3 * np.pi / 2
"""Seed ``f = 0.4712 m/s^2``, so that ``p(2 s) = (f/w)(2 - sin(2w)/w) = 0.3 m``."""


def seed_square() -> Motion:
    """The seed's run (ch. 5): 0.3 m square in x-y, ``a = f sin(pi t)`` along each 2-s side, R = I.

    t = 0..16 s: +x [0,2], rest, +y [4,6], rest, -x [8,10], rest, -y [12,14], rest. It moves first
    (t = 0 is a stop with v = a = 0, not a rest), so ``rests`` = [2,4], [6,8], [10,12], [14,16] and
    ``corners`` = (0.3,0,0), (0.3,0.3,0), (0,0.3,0), (0,0,0). 100 Hz by default.
    """
    L = SEED_SIDE
    W = [[0, 0, 0], [L, 0, 0], [L, L, 0], [0, L, 0], [0, 0, 0]]
    return scenario(W, 2.0, [0.0, 2.0, 2.0, 2.0, 2.0], profile="sine", rate_hz=100.0,
                    meta={"shape": "seed_square", "size": [L, L]})


def seed_square_truth() -> Truth:
    """:func:`seed_square` sampled at 100 Hz: 1601 samples, t = 0, 0.01, ..., 16 s."""
    return seed_square().truth(100.0)


def _shape(W, shape, kw):
    meta = dict(kw.pop("meta", None) or {})
    meta.update(shape)
    return scenario(W, meta=meta, **kw)


def rectangle(L: float, W: float, **kw) -> Motion:
    """Rests at A=(0,0,0), B=(L,0,0), C=(L,W,0), D=(0,W,0), A: 5 rests.

    Args:
        L: side along x, m.
        W: side along y, m.
        **kw: further :func:`~phonenav.motion.core.scenario` arguments (durations, profile,
            wobble, ...); ``meta`` is merged with the shape's.
    """
    pts = [[0, 0, 0], [L, 0, 0], [L, W, 0], [0, W, 0], [0, 0, 0]]
    return _shape(pts, {"shape": "rectangle", "size": [float(L), float(W)]}, kw)


def box(L: float, W: float, H: float, **kw) -> Motion:
    """Top face A, B, C, D, A as :func:`rectangle`, then down to A'=(0,0,-H): 6 rests.

    Args:
        L: side along x, m.
        W: side along y, m.
        H: height, m (the last move goes down by H along -z).
        **kw: further :func:`~phonenav.motion.core.scenario` arguments (durations, profile,
            wobble, ...); ``meta`` is merged with the shape's.
    """
    pts = [[0, 0, 0], [L, 0, 0], [L, W, 0], [0, W, 0], [0, 0, 0], [0, 0, -H]]
    return _shape(pts, {"shape": "box", "size": [float(L), float(W), float(H)]}, kw)


def _points3(points) -> np.ndarray:
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] not in (2, 3):
        raise ValueError(f"points: expected (K, 2) or (K, 3), got shape {P.shape}")
    return np.hstack([P, np.zeros((len(P), 1))]) if P.shape[1] == 2 else P


def polygon(points, **kw) -> Motion:
    """Rests on each of the (K, 2|3) points in turn and back on the first: K + 1 rests.

    Args:
        points: (K, 2) or (K, 3) corners in the scene frame, m, K >= 3 (z = 0 when 2 columns).
        **kw: further :func:`~phonenav.motion.core.scenario` arguments (durations, profile,
            wobble, ...); ``meta`` is merged with the shape's.
    """
    P = _points3(points)
    if len(P) < 3:
        raise ValueError(f"polygon: need at least 3 points, got {len(P)}")
    return _shape(np.vstack([P, P[:1]]), {"shape": "polygon", "points": P.tolist()}, kw)


def path(points, **kw) -> Motion:
    """Rests on each of the (K, 2|3) points in order (a measuring tape): K rests.

    Args:
        points: (K, 2) or (K, 3) rest positions in the scene frame, m (z = 0 when 2 columns).
        **kw: further :func:`~phonenav.motion.core.scenario` arguments (durations, profile,
            wobble, ...); ``meta`` is merged with the shape's.
    """
    P = _points3(points)
    return _shape(P, {"shape": "path", "points": P.tolist()}, kw)


def realistic(shape: str = "box", size=(0.40, 0.30, 0.20), rng=None, *, points=None,
              move_range=(1.2, 2.8), rest_range=(1.6, 3.0), wobble_deg=(1.0, 5.0),
              wobble_cycles=(0.5, 2.0), heading_deg=5.0, bulge_side_m=(0.003, 0.02),
              bulge_up_m=(0.0, 0.01), tilt_deg=0.0, lever_arm=None, rate_hz=100.0,
              tremor_m=None, tremor_hz=(5.0, 10.0), drift_m=0.0, clack_lift_m=0.0, clack_peak_g=14.0,
              clack_contact_s=None, style="cycles") -> Motion:
    """A hand-held run of ``shape`` ("rectangle", "box", "polygon", "path"), all drawn from ``rng``.

    Minimum-jerk moves of U(move_range) s, rests of U(rest_range) s; per move and axis a wobble of
    amplitude U(wobble_deg) deg (random sign, U(wobble_cycles) cycles, random phase); heading change
    U(-heading_deg, heading_deg) deg per move; bulge U(bulge_side_m) m sideways (random side,
    horizontal and perpendicular to the move) plus U(bulge_up_m) m up (sideways only, in a random
    horizontal direction, for vertical moves); table tilt roll, pitch U(-tilt_deg, tilt_deg) deg;
    ``lever_arm`` (body frame, m) puts the IMU that far from the phone's contact point (see :func:`scenario`).
    ``size`` is (L, W[, H]) for rectangle/box; ``points`` the corners for polygon/path.

    ``style`` is the hand's motion style (:mod:`phonenav.motion.styles`): "cycles" is the motion
    above, the others replace the progress, heading and wobble of each move with their own draws,
    made after the draws above (so the sizes, durations and bulges are the same for every style);
    a sequence of names draws one of them per run, uniformly, from ``rng`` after those draws.

    Hand artefacts (:mod:`phonenav.motion.handheld`; drawn after everything else, so a run without
    them is unchanged): ``tremor_m`` (lo, hi) m and ``tremor_hz`` (lo, hi) Hz, the tremor of a
    hand holding the phone on each corner, plus a drift of ``drift_m`` m per rest (None / 0: the
    phone lies still); ``clack_lift_m`` > 0: the phone is lifted that far and dropped onto each
    corner with an impact of ``clack_peak_g`` g0.

    Args:
        shape: "rectangle", "box", "polygon" or "path".
        size: (L, W) or (L, W, H) sides for rectangle/box, m.
        rng: numpy Generator or int seed (required) from which everything is drawn.
        points: (K, 2|3) corners for polygon/path, scene frame, m.
        move_range: (lo, hi) move duration, s.
        rest_range: (lo, hi) rest duration, s.
        wobble_deg: (lo, hi) wobble amplitude per move and axis, deg.
        wobble_cycles: (lo, hi) wobble cycles per move.
        heading_deg: largest heading change per move, deg.
        bulge_side_m: (lo, hi) sideways mid-move offset of the path, m.
        bulge_up_m: (lo, hi) upward mid-move offset (horizontal moves), m.
        tilt_deg: largest table roll/pitch, deg (0: level).
        lever_arm: (3,) contact point to IMU, body frame, m (None: the IMU touches the corners).
        rate_hz: default sample rate of :meth:`Motion.truth`, Hz.
        tremor_m: (lo, hi) tremor amplitude at the rests, m (None: no tremor).
        tremor_hz: (lo, hi) tremor frequency, Hz.
        drift_m: slow hand drift per rest, m (0: none).
        clack_lift_m: lift before each drop onto a corner, m (0: no clack).
        clack_peak_g: peak of each clack's impact, in g0 (9.80665 m/s^2).
        clack_contact_s: duration of each clack's impact, s (instead of ``clack_peak_g``; None: use the peak).
        style: a name of :data:`~phonenav.motion.styles.STYLES`, or a sequence of them to draw from.

    Raises:
        TypeError: no ``rng``.
        ValueError: unknown shape or style, or a size/points that do not fit it.
    """
    if rng is None:
        raise TypeError("realistic: pass a numpy Generator (or an int seed) as rng")
    if not isinstance(rng, np.random.Generator):
        rng = np.random.default_rng(rng)
    W, info = _waypoints(shape, size, points)
    moves, rests, amp, cyc, phase, dpsi, bulge, tilt = _draw_moves(
        W, rng, move_range, rest_range, wobble_deg, wobble_cycles, heading_deg, bulge_side_m, bulge_up_m, tilt_deg)
    info.update({"shape": shape, "realistic": True})
    style = _pick_style(style, rng)
    move_style = None
    if style != "cycles":
        move_style, moves, dpsi = draw_style(style, rng, moves, amp, cyc, phase, dpsi)
        info["style_params"] = move_style.params
    info["style"] = style
    motion = scenario(W, moves, rests, "minjerk", heading_changes=dpsi, wobble=amp, bulge=bulge,
                      tilt=tilt, wobble_cycles=cyc, wobble_phase=phase, lever_arm=lever_arm,
                      rate_hz=rate_hz, meta=info, style=move_style)
    if clack_lift_m > 0:
        peak = float(clack_peak_g) if clack_contact_s is None else Clack.peak_for_contact(clack_lift_m, clack_contact_s)
        clack = Clack(motion.moves, motion.rests, float(clack_lift_m), peak)
        motion.perturb(clack)
        motion.meta["clack"] = {"lift_m": float(clack_lift_m), "peak_g": peak, "contact_s": clack.pulse_s}
    if tremor_m is not None or drift_m > 0:
        tm = (0.0, 0.0) if tremor_m is None else tuple(float(x) for x in tremor_m)
        motion.perturb(RestTremor.draw(motion.rests, rng, tm, tuple(tremor_hz), float(drift_m)))
        motion.meta["hand_held"] = {"tremor_m": list(tm), "tremor_hz": list(tremor_hz), "drift_m": float(drift_m)}
    return motion


def _waypoints(shape: str, size, points):
    """``(W, info)``: the rest positions (K, 3) of ``shape`` in the scene frame, m (a polygon
    closed back to its first corner), and the metadata naming them."""
    from ..shapes import SHAPES

    spec = SHAPES.get(shape)
    if spec is not None and spec.is_cuboid:
        need = len(spec.size_names)
        if len(size) < need:
            raise ValueError(f"realistic: shape {shape!r} needs size ({', '.join(spec.size_names)}), got {size!r}")
        return spec.waypoints(size), {"size": [float(x) for x in size[:need]]}
    if shape in ("polygon", "path"):
        if points is None:
            raise ValueError(f"realistic: shape {shape!r} needs points")
        P = _points3(points)
        return (np.vstack([P, P[:1]]) if shape == "polygon" else P), {"points": P.tolist()}
    raise ValueError(f"realistic: unknown shape {shape!r} (rectangle, box, polygon, path)")


def _draw_moves(W, rng, move_range, rest_range, wobble_deg, wobble_cycles, heading_deg, bulge_side_m, bulge_up_m,
                tilt_deg):
    """The draws of :func:`realistic`, in its order: ``(moves s, rests s, wobble amplitude rad (M,3),
    cycles (M,3), phase rad (M,3), heading changes rad (M,), bulges m (M,3), tilt rad (2,))``.

    A bulge is sideways (horizontal, perpendicular to the move) plus up for a horizontal move;
    sideways in a random horizontal direction for a vertical one.
    """
    K = len(W)
    M = K - 1
    moves = rng.uniform(*move_range, size=M)
    rests = rng.uniform(*rest_range, size=K)
    amp = np.radians(rng.uniform(*wobble_deg, size=(M, 3))) * rng.choice([-1.0, 1.0], size=(M, 3))
    cyc = rng.uniform(*wobble_cycles, size=(M, 3))
    phase = rng.uniform(-np.pi, np.pi, size=(M, 3))
    dpsi = np.radians(rng.uniform(-heading_deg, heading_deg, size=M))
    side = rng.uniform(*bulge_side_m, size=M) * rng.choice([-1.0, 1.0], size=M)
    up = rng.uniform(*bulge_up_m, size=M)
    az = rng.uniform(-np.pi, np.pi, size=M)
    tilt = np.radians(rng.uniform(-tilt_deg, tilt_deg, size=2)) if tilt_deg > 0 else np.zeros(2)
    bulge = np.zeros((M, 3))
    for k in range(M):
        d = W[k + 1] - W[k]
        h = np.hypot(d[0], d[1])
        if h > 1e-9 and h > 1e-6 * abs(d[2]):
            bulge[k] = side[k] * np.array([-d[1], d[0], 0.0]) / h + [0.0, 0.0, up[k]]
        else:
            bulge[k] = side[k] * np.array([np.cos(az[k]), np.sin(az[k]), 0.0])
    return moves, rests, amp, cyc, phase, dpsi, bulge, tilt


def _pick_style(style, rng) -> str:
    """``style`` itself, or one name drawn uniformly from ``rng`` when it is a sequence of several."""
    if isinstance(style, str):
        return style
    choices = [str(x) for x in style]
    if not choices:
        raise ValueError("style: an empty set of styles")
    return choices[int(rng.integers(len(choices)))] if len(choices) > 1 else choices[0]
