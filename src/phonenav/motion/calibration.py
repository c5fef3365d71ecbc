"""Motions for characterisation and calibration: a still phone, and a phone rested in several poses.

:class:`Poses`: the phone stays at one point (the IMU does not translate) and is held still in
attitude ``R_k`` for ``rest_s``, then turned to ``R_{k+1}`` about the fixed body axis of
``R_k^T R_{k+1} = exp(S(phi))`` with a minimum-jerk angle profile over ``move_s``:
``R(t) = R_k exp(S(phi s(u)))``, ``w_b = phi s'(u) / move_s`` (exact: ``dR/dt = R S(w_b)``).
:func:`still` is one pose; :func:`poses` the 6 (each body axis up and down) or 12 (plus six
tilted by 45 deg) orientations of a multi-position calibration.
"""

from __future__ import annotations

import numpy as np

from ..frames import euler_to_dcm, so3_exp, so3_log
from .core import Truth, minjerk


def _rx(a):
    return euler_to_dcm(np.array([a, 0.0, 0.0]))


def _ry(a):
    return euler_to_dcm(np.array([0.0, a, 0.0]))


def attitude_with_up(up_b) -> np.ndarray:
    """The ``R_nb`` that turns the body vector ``up_b`` to the n frame's z (up) by the smallest rotation.

    Args:
        up_b: (3,) body-frame direction that points up (any length > 0).
    """
    u = np.asarray(up_b, float)
    u = u / np.linalg.norm(u)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(u, z)
    s, c = np.linalg.norm(axis), float(u @ z)
    if s < 1e-12:
        return np.eye(3) if c > 0 else _rx(np.pi)
    return so3_exp(axis / s * np.arctan2(s, c))


#: Body directions pointing up in the six extra poses of a 12-pose calibration (on the phone's edges).
EDGE_POSES = ((1, 1, 0), (1, 0, 1), (0, 1, 1), (-1, 1, 0), (1, 0, -1), (0, -1, 1))


def pose_attitudes(n: int) -> np.ndarray:
    """(n, 3, 3) ``R_nb`` of a 6- or 12-pose calibration.

    6: screen up, screen down, x up, x down, y up, y down (each body axis along +-gravity);
    12: those and six resting on an edge (:data:`EDGE_POSES`: two body axes at 45 deg to
    gravity), which make the accelerometer's misalignment observable.

    Args:
        n: 6 or 12.
    """
    h = np.pi / 2
    six = [np.eye(3), _rx(np.pi), _ry(-h), _ry(h), _rx(h), _rx(-h)]
    if n == 6:
        return np.array(six)
    if n == 12:
        return np.array(six + [attitude_with_up(u) for u in EDGE_POSES])
    raise ValueError(f"poses: 6 or 12, got {n!r}")


class Poses:
    """A phone held still in a sequence of attitudes, turned between them (module docstring).

    Attributes:
        attitudes: (K, 3, 3) ``R_nb`` of the poses.
        rest_s: time held still in each pose, s.
        move_s: time of each turn, s.
        duration: total, s.
        rests: (K, 2) still intervals, s.
        corners: (K, 3) the (fixed) position at each rest, m.
        meta: what the motion is.
    """

    def __init__(self, attitudes, rest_s: float = 4.0, move_s: float = 2.0):
        self.attitudes = np.asarray(attitudes, float).reshape(-1, 3, 3)
        if not (rest_s > 0 and move_s > 0):
            raise ValueError(f"poses: rest ({rest_s!r} s) and move ({move_s!r} s) must be > 0")
        self.rest_s, self.move_s = float(rest_s), float(move_s)
        K = len(self.attitudes)
        starts = np.arange(K) * (self.rest_s + self.move_s)
        self.rests = np.column_stack([starts, starts + self.rest_s])
        self.corners = np.zeros((K, 3))
        self.duration = float(self.rests[-1, 1])
        self._phi = np.array([so3_log(self.attitudes[k].T @ self.attitudes[k + 1]) for k in range(K - 1)]).reshape(-1, 3)
        self.meta = {"shape": "poses", "n_poses": K, "rest_s": self.rest_s, "move_s": self.move_s}

    def sample(self, t) -> Truth:
        """Evaluate the motion at the times ``t`` (s), shape (N,).

        Args:
            t: (N,) times, s.
        """
        t = np.array(t, dtype=float, ndmin=1)
        period = self.rest_s + self.move_s
        K = len(self.attitudes)
        k = np.clip(np.floor(t / period).astype(int), 0, K - 1)
        u = (t - k * period - self.rest_s) / self.move_s
        turning = (u > 0) & (u < 1) & (k < K - 1)
        R = self.attitudes[k].copy()
        w = np.zeros((t.size, 3))
        if turning.any():
            i = np.flatnonzero(turning)
            s, ds, _ = minjerk(u[i])
            phi = self._phi[k[i]]
            R[i] = self.attitudes[k[i]] @ so3_exp(phi * s[:, None])
            w[i] = phi * (ds / self.move_s)[:, None]
        z = np.zeros((t.size, 3))
        return Truth(t=t, p=z, v=z.copy(), a=z.copy(), R=R, w_b=w, rests=self.rests.copy(),
                     corners=self.corners.copy(), meta=dict(self.meta))


def still(minutes: float, attitude=None) -> Poses:
    """A phone lying still for ``minutes`` (one pose, screen up unless ``attitude`` is given).

    Args:
        minutes: duration, min (> 0).
        attitude: (3, 3) ``R_nb`` (default identity: screen up).
    """
    if not minutes > 0:
        raise ValueError(f"still: minutes must be > 0, got {minutes!r}")
    R = np.eye(3) if attitude is None else np.asarray(attitude, float)
    m = Poses(R[None], rest_s=60.0 * float(minutes), move_s=1.0)
    m.meta.update(shape="still", minutes=float(minutes))
    return m


def poses(n: int = 6, rest_s: float = 4.0, move_s: float = 2.0) -> Poses:
    """A multi-position calibration: :func:`pose_attitudes` ``(n)`` held ``rest_s`` each, ``move_s`` turns.

    Args:
        n: 6 or 12 poses.
        rest_s: time still in each pose, s.
        move_s: time of each turn, s.
    """
    return Poses(pose_attitudes(n), rest_s, move_s)
