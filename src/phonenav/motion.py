"""Trajectory generator: analytic motion of the phone -> :class:`Truth` (seed ch. 5, generalised).

(Interface stub: the generator functions are being written; `Truth` is final.)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .frames import GRAVITY, dcm_to_euler, gravity_n


@dataclass
class Truth:
    """True motion, sampled.

    Attributes:
        t: (N,) time, s.
        p: (N, 3) position of the phone in n (ENU), m.
        v: (N, 3) velocity in n, m/s.
        a: (N, 3) acceleration in n, m/s^2 (kinematic, gravity not included).
        R: (N, 3, 3) attitude ``R_nb``.
        w_b: (N, 3) body angular rate ``w_nb^b``, rad/s, consistent with ``dR/dt = R S(w_b)``.
        rests: (K, 2) true rest intervals ``[t_start, t_end]``, s, in order.
        corners: (K, 3) the phone's position during each rest, m.
        meta: shape name, sizes, profile of the moves, etc.
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    R: np.ndarray
    w_b: np.ndarray
    rests: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    corners: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    meta: dict = field(default_factory=dict)

    def euler(self) -> np.ndarray:
        """(N, 3) 321 Euler angles ``[roll, pitch, yaw]``, rad."""
        return dcm_to_euler(self.R)

    def specific_force(self, g: float = GRAVITY) -> np.ndarray:
        """(N, 3) ideal accelerometer output ``f_b = R_nb^T (a_n - g_n)``, m/s^2."""
        return np.einsum("nji,nj->ni", self.R, self.a - gravity_n(g))
