"""Trajectory generator: analytic motion of the phone -> :class:`Truth` (seed ch. 5, generalised).

The phone rests on waypoint k, moves to waypoint k+1, rests, ... Each move from ``P0`` to ``P1``
over ``T`` seconds follows ``p = P0 (1 - s(u)) + P1 s(u) + b * bump(u)``, ``u = (t - t0)/T``, with
``s`` minimum-jerk (``10u^3 - 15u^4 + 6u^5``) or the seed's sine profile
(``u - sin(2 pi u)/(2 pi)``, i.e. ``a = f sin(w t)``) and ``bump(u) = 64 u^3 (1-u)^3`` a sideways
bulge. Both start and end with zero velocity and acceleration. Attitude
``R_nb = R_tilt R_z(psi(t)) R_0 R_wobble(t)``: heading ``psi`` rotates about the table normal
during each move, the hand wobble (321 Euler angles, ``A bump(u) cos(2 pi c u + phi)``) is zero
at both ends of a move. ``v``, ``a`` and ``w_b`` are analytic derivatives, so ``dp/dt = v``,
``dv/dt = a`` and ``dR/dt = R S(w_b)`` hold to rounding. Before 0 and after ``duration`` the
phone rests at the first / last waypoint. Position perturbations (:meth:`Motion.perturb`: a
hand's tremor at the rests, a lift and drop onto each corner, see :mod:`phonenav.motion.handheld`)
add their own analytic ``dp, dv, da`` in n.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..frames import GRAVITY, dcm_to_euler, euler_to_dcm, gravity_n, rot_z


@dataclass
class Truth:
    """True motion, sampled.

    Attributes:
        t: (N,) time, s.
        p: (N, 3) position of the phone in the level frame n, m.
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


# ---------------------------------------------------------------------------------------------
# Normalised move profiles s(u), u in [0, 1]: s(0) = 0, s(1) = 1, s' = s'' = 0 at both ends.


def minjerk(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk ``s = 10u^3 - 15u^4 + 6u^5`` and its first two derivatives in u.

    Args:
        u: normalised time ``(t - t0) / T`` of the move, any shape, in [0, 1].

    Returns:
        ``(s, ds/du, d2s/du2)``, each shaped like ``u``.
    """
    u = np.asarray(u, dtype=float)
    u2 = u * u
    s = u2 * u * (10.0 + u * (-15.0 + 6.0 * u))
    ds = 30.0 * u2 * (1.0 - u) ** 2
    dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)
    return s, ds, dds


def sine_profile(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Seed ch. 5 profile ``s = u - sin(2 pi u)/(2 pi)`` (one period of ``a = f sin(w t)``).

    Args:
        u: normalised time ``(t - t0) / T`` of the move, any shape, in [0, 1].

    Returns:
        ``(s, ds/du, d2s/du2)``, each shaped like ``u``.
    """
    u = np.asarray(u, dtype=float)
    x = 2.0 * np.pi * u
    return u - np.sin(x) / (2.0 * np.pi), 1.0 - np.cos(x), 2.0 * np.pi * np.sin(x)


def bump(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``b = 64 u^3 (1-u)^3`` (peak 1 at u = 1/2; b, b', b'' zero at both ends).

    Args:
        u: normalised time ``(t - t0) / T`` of the move, any shape, in [0, 1].

    Returns:
        ``(b, db/du, d2b/du2)``, each shaped like ``u``.
    """
    u = np.asarray(u, dtype=float)
    q = u * (1.0 - u)
    b = 64.0 * q**3
    db = 192.0 * q**2 * (1.0 - 2.0 * u)
    ddb = 384.0 * q * ((1.0 - 2.0 * u) ** 2 - q)
    return b, db, ddb


PROFILES = {"minjerk": minjerk, "sine": sine_profile}


def _per_move(x, m: int, name: str) -> np.ndarray:
    """Broadcast a scalar, (3,) or (m, 3) argument to (m, 3)."""
    a = np.zeros(3) if x is None else np.asarray(x, dtype=float)
    if a.ndim == 0:
        a = np.full(3, float(a))
    try:
        return np.broadcast_to(a, (m, 3)).astype(float)
    except ValueError:
        raise ValueError(f"{name}: expected a scalar, (3,) or ({m}, 3), got shape {a.shape}") from None


def _durations(x, n: int, name: str, positive: bool) -> np.ndarray:
    d = np.asarray(x, dtype=float)
    try:
        d = np.broadcast_to(d, (n,)).astype(float)
    except ValueError:
        raise ValueError(f"{name}: expected a scalar or ({n},), got shape {d.shape}") from None
    if not np.all(np.isfinite(d)) or np.any(d <= 0 if positive else d < 0):
        raise ValueError(f"{name}: durations must be finite and {'> 0' if positive else '>= 0'} s")
    return d


class Motion:
    """Continuous-time rest-move-rest motion; evaluate with :meth:`sample` or :meth:`truth`.

    Usually built by :func:`scenario`, which maps scene-frame inputs to these n-frame ones.

    Args:
        waypoints: (K, 3) rest positions in n, m, K >= 2.
        move_durations: scalar or (K-1,) duration of each move, s, > 0.
        rest_durations: scalar or (K,) duration of each rest, s, >= 0 (0: a stop, not a rest).
        profile: "minjerk" or "sine", the move profile ``s(u)`` of position and heading.
        headings: (K,) heading ``psi`` at each waypoint, rad (default all 0).
        wobble: (3,) or (K-1, 3) roll/pitch/yaw amplitude of the hand wobble per move, rad.
        wobble_cycles: scalar, (3,) or (K-1, 3) wobble cycles per move.
        wobble_phase: scalar, (3,) or (K-1, 3) wobble phase ``phi``, rad.
        bulge: (3,) or (K-1, 3) mid-move offset of the path from the straight line, n, m.
        R_tilt: (3, 3) rotation of the table in n (default identity).
        R_0: (3, 3) phone attitude on the table at heading 0 (default identity).
        rate_hz: default sample rate of :meth:`truth`, Hz.
        meta: extra metadata copied into :attr:`meta`.
        style: a :class:`~phonenav.motion.styles.MoveStyle` for the progress, heading and wobble
            of every move (None: ``profile``, ``bump(u)``, the heading along ``s`` and the
            ``wobble`` arguments above).

    Attributes:
        duration: end of the last rest, s (the motion starts at t = 0).
        rests: (K, 2) rest intervals ``[t_start, t_end]``, s (rests of zero length left out).
        corners: (K, 3) phone position in n during each of those rests, m.
        waypoints: (K_all, 3) all waypoints in n, m; ``rest_intervals``: (K_all, 2) incl. zero-length.
        moves: (K_all - 1, 2) move intervals, s.
        headings: (K_all,) heading ``psi`` at each waypoint, rad (about the table normal).
        rest_attitudes: (K_all, 3, 3) ``R_nb`` at each waypoint.
        rate_hz: default rate of :meth:`truth`.
        meta: shape name, sizes, profile, the drawn parameters.
    """

    def __init__(self, waypoints, move_durations, rest_durations, *, profile="minjerk",
                 headings=None, wobble=None, wobble_cycles=0.0, wobble_phase=0.0, bulge=None,
                 R_tilt=None, R_0=None, rate_hz=100.0, meta=None, style=None):
        W = np.asarray(waypoints, dtype=float)
        if W.ndim != 2 or W.shape[1] != 3 or W.shape[0] < 2 or not np.all(np.isfinite(W)):
            raise ValueError(f"waypoints: expected finite (K, 3) with K >= 2, got shape {W.shape}")
        if profile not in PROFILES:
            raise ValueError(f"profile: expected one of {sorted(PROFILES)}, got {profile!r}")
        K = W.shape[0]
        M = K - 1
        self.profile = profile
        self._s = PROFILES[profile]
        self.waypoints = W
        self.move_durations = _durations(move_durations, M, "move_durations", positive=True)
        self.rest_durations = _durations(rest_durations, K, "rest_durations", positive=False)
        starts = np.zeros(K)
        starts[1:] = np.cumsum(self.rest_durations[:-1] + self.move_durations)
        self.rest_intervals = np.stack([starts, starts + self.rest_durations], axis=1)
        self.moves = np.stack([self.rest_intervals[:-1, 1], self.rest_intervals[1:, 0]], axis=1)
        self.duration = float(self.rest_intervals[-1, 1])
        keep = self.rest_durations > 0
        self.rests = self.rest_intervals[keep].copy()
        self.corners = W[keep].copy()
        self.headings = np.zeros(K) if headings is None else np.asarray(headings, dtype=float)
        if self.headings.shape != (K,):
            raise ValueError(f"headings: expected ({K},), got {self.headings.shape}")
        self.wobble = _per_move(wobble, M, "wobble")
        self.wobble_cycles = _per_move(wobble_cycles, M, "wobble_cycles")
        self.wobble_phase = _per_move(wobble_phase, M, "wobble_phase")
        self.bulge = _per_move(bulge, M, "bulge")
        self.R_tilt = np.eye(3) if R_tilt is None else np.asarray(R_tilt, dtype=float)
        self.R_0 = np.eye(3) if R_0 is None else np.asarray(R_0, dtype=float)
        self.rest_attitudes = self.R_tilt @ rot_z(self.headings) @ self.R_0
        self.rate_hz = float(rate_hz)
        self.meta = dict(meta or {})
        self.meta.setdefault("profile", profile)
        self.style = style
        self.perturbations: list = []
        self.impact_windows = np.zeros((0, 2))

    def perturb(self, perturbation) -> None:
        """Add a position perturbation to the motion.

        Args:
            perturbation: an object with ``displacement(t) -> (dp, dv, da)`` ((N, 3) each, n frame,
                m, m/s, m/s^2, analytic derivatives of each other) and, optionally,
                ``rest_delay`` ((K,) s: how much later each rest of :attr:`rests` begins) and
                ``impact_windows`` ((I, 2) s: intervals of impact pulses, which the IMU model
                samples with its interval average).
        """
        self.perturbations.append(perturbation)
        delay = getattr(perturbation, "rest_delay", None)
        if delay is not None:
            self.rests = self.rests.copy()
            self.rests[:, 0] += np.asarray(delay, float)
        windows = getattr(perturbation, "impact_windows", None)
        if windows is not None:
            self.impact_windows = np.vstack([self.impact_windows, np.asarray(windows, float).reshape(-1, 2)])

    def breakpoints(self) -> np.ndarray:
        """Sorted times (s) where the acceleration or one of its derivatives may jump: the ends of
        every move, of every sub-movement or turn of the style, of the impacts and of what the
        perturbations add. Between two of them the motion is smooth (for quadrature)."""
        pts = [self.moves.reshape(-1), self.impact_windows.reshape(-1)]
        if self.style is not None:
            pts.append(self.style.breakpoints(self.moves))
        for pert in self.perturbations:
            f = getattr(pert, "breakpoints", None)
            if f is not None:
                pts.append(np.asarray(f(), float).reshape(-1))
        return np.unique(np.concatenate(pts))

    def at_rest(self, t) -> np.ndarray:
        """(N,) bool: True where the phone is still: in a closed rest interval, before 0, after the end."""
        return ~self._locate(np.atleast_1d(np.asarray(t, dtype=float)))[1]

    def _locate(self, t):
        m = np.searchsorted(self.moves[:, 0], t, side="right") - 1
        mc = np.clip(m, 0, len(self.moves) - 1)
        u = (t - self.moves[mc, 0]) / self.move_durations[mc]
        in_move = (m >= 0) & (u > 0.0) & (u < 1.0)
        rest_k = np.where(m < 0, 0, np.where(u <= 0.0, mc, mc + 1))
        return mc, in_move, rest_k, np.clip(u, 0.0, 1.0)

    def sample(self, t) -> Truth:
        """Evaluate the analytic p, v, a, R_nb, w_b at arbitrary times ``t`` (s), shape (N,)."""
        t = np.array(t, dtype=float, ndmin=1)
        if t.ndim != 1:
            raise ValueError(f"t: expected shape (N,), got {t.shape}")
        mc, mv, rk, u = self._locate(t)
        col = mv[:, None]
        T = self.move_durations[mc][:, None]

        if self.style is None:
            s, ds, dds = self._s(u)
            b, db, ddb = bump(u)
        else:  # the bulge follows the progress: p = P0 + D s + B bump(s)
            s, ds, dds = self.style.progress(mc, u)
            b, bs, bss = bump(s)
            db, ddb = bs * ds, bss * ds * ds + bs * dds
        P0, P1, B = self.waypoints[mc], self.waypoints[mc + 1], self.bulge[mc]
        D = P1 - P0
        p_move = P0 * (1.0 - s)[:, None] + P1 * s[:, None] + B * b[:, None]
        p = np.where(col, p_move, self.waypoints[rk])
        v = np.where(col, (D * ds[:, None] + B * db[:, None]) / T, 0.0)
        a = np.where(col, (D * dds[:, None] + B * ddb[:, None]) / T**2, 0.0)

        # Attitude: rest samples hold the rest attitude with w_b = 0; evaluate the moving ones.
        R = self.rest_attitudes[rk]
        w_b = np.zeros_like(p)
        i = np.flatnonzero(mv)
        k, ui, si, dsi, Ti = mc[i], u[i, None], s[i], ds[i], T[i]
        if self.style is None:
            psi = self.headings[k] * (1.0 - si) + self.headings[k + 1] * si
            dpsi = (self.headings[k + 1] - self.headings[k]) * dsi / Ti[:, 0]
            A, c, ph = self.wobble[k], self.wobble_cycles[k], self.wobble_phase[k]
            x = 2.0 * np.pi * c * ui + ph
            g, dg = np.cos(x), -2.0 * np.pi * c * np.sin(x)
            e = A * b[i, None] * g
            de = A * (db[i, None] * g + b[i, None] * dg) / Ti
        else:
            psi, dpsi, e, de = self.style.attitude(k, ui[:, 0], Ti[:, 0], self.headings[k],
                                                   self.headings[k + 1], si, dsi)
        Re = euler_to_dcm(e)
        # R = C1 Rz(psi) C2 Re, built as R^T (stack @ constant is the fast matmul order).
        X = np.swapaxes(Re, 1, 2) @ self.R_0.T
        R[i] = np.swapaxes(X @ np.swapaxes(rot_z(psi), 1, 2) @ self.R_tilt.T, 1, 2)
        # w_b = (C2 Re)^T z psi_dot + T(e)^-1 e_dot, T^-1 = [[1,0,-s_th],[0,c_ph,s_ph c_th],[0,-s_ph,c_ph c_th]].
        sp, cp = np.sin(e[:, 0]), np.cos(e[:, 0])
        st, ct = np.sin(e[:, 1]), np.cos(e[:, 1])
        w_b[i, 0] = de[:, 0] - st * de[:, 2]
        w_b[i, 1] = cp * de[:, 1] + sp * ct * de[:, 2]
        w_b[i, 2] = -sp * de[:, 1] + cp * ct * de[:, 2]
        w_b[i] += X[:, :, 2] * dpsi[:, None]
        for pert in self.perturbations:
            dp, dv, da = pert.displacement(t)
            p, v, a = p + dp, v + dv, a + da
        return Truth(t=t, p=p, v=v, a=a, R=R, w_b=w_b, rests=self.rests.copy(),
                     corners=self.corners.copy(), meta=dict(self.meta))

    def times(self, rate_hz: float | None = None) -> np.ndarray:
        """Uniform grid ``k / rate_hz`` over ``[0, duration]`` (end included when on the grid)."""
        r = self.rate_hz if rate_hz is None else float(rate_hz)
        if not r > 0:
            raise ValueError(f"rate_hz must be > 0, got {r}")
        n = int(np.floor(self.duration * r + 1e-9)) + 1
        return np.arange(n) / r

    def truth(self, rate_hz: float | None = None) -> Truth:
        """:meth:`sample` on the uniform grid :meth:`times` (default ``self.rate_hz``, 100 Hz)."""
        return self.sample(self.times(rate_hz))


# ---------------------------------------------------------------------------------------------


def scenario(waypoints, move_durations=2.0, rest_durations=2.0, profile="minjerk",
             heading_changes=None, wobble=None, bulge=None, tilt=None, initial_attitude=None, *,
             wobble_cycles=0.0, wobble_phase=0.0, lever_arm=None, rate_hz=100.0, meta=None,
             style=None) -> Motion:
    """Rest at waypoint 0, move, rest at waypoint 1, ..., rest at waypoint K-1.

    Args:
        waypoints: (K, 3) rest positions in the scene (table) frame, m.
        move_durations: scalar or (K-1,) duration of each move, s, > 0.
        rest_durations: scalar or (K,) duration of each rest, s, >= 0 (a zero-length rest is a
            stop, not a rest: it is left out of ``rests``/``corners``).
        profile: "minjerk" or "sine" (seed ch. 5), for position and heading.
        heading_changes: scalar or (K-1,) rad; yaw about the table normal gained during each move.
        wobble: (3,) or (K-1, 3) rad; roll/pitch/yaw amplitude ``A`` of the hand wobble
            ``A bump(u) cos(2 pi wobble_cycles u + wobble_phase)`` during each move, zero at rests.
        bulge: (3,) or (K-1, 3) m; mid-move offset of the path from the straight line, scene frame.
        tilt: (roll, pitch) rad of the table: the scene (waypoints, bulges, phone) is rotated by
            ``R_tilt = euler_to_dcm([roll, pitch, 0])`` about waypoint 0; n stays the level frame.
        initial_attitude: 321 Euler angles (rad) of the phone on the table at waypoint 0
            (default screen up, body axes = table axes).
        lever_arm: (3,) m, body frame: from the phone's point that touches each waypoint (say a
            corner of the phone) to the IMU. The IMU then rests at ``w_k + R_nb,k @ lever_arm``, so a
            heading change between rests moves it off the waypoint; ``meta["contact_points"]``
            keeps the waypoints in n and ``corners`` are the IMU's positions.
        wobble_cycles: scalar, (3,) or (K-1, 3): cycles ``c`` of the wobble per move.
        wobble_phase: scalar, (3,) or (K-1, 3) rad: wobble phase ``phi``.
        rate_hz: default sample rate of :meth:`Motion.truth`, Hz.
        meta: extra metadata merged into :attr:`Motion.meta`.
        style: a :class:`~phonenav.motion.styles.MoveStyle` (None: the default move, see :class:`Motion`).

    Returns:
        The motion, in the level frame n.
    """
    W = np.asarray(waypoints, dtype=float)
    if W.ndim != 2 or W.shape[1] != 3 or W.shape[0] < 2:
        raise ValueError(f"waypoints: expected (K, 3) with K >= 2, got shape {W.shape}")
    K = W.shape[0]
    dpsi = np.zeros(K - 1) if heading_changes is None else np.asarray(heading_changes, dtype=float)
    try:
        dpsi = np.broadcast_to(dpsi, (K - 1,))
    except ValueError:
        raise ValueError(f"heading_changes: expected a scalar or ({K - 1},), got {dpsi.shape}") from None
    headings = np.concatenate([[0.0], np.cumsum(dpsi)])
    tilt_rp = np.zeros(2) if tilt is None else np.asarray(tilt, dtype=float).reshape(-1)
    if tilt_rp.shape != (2,):
        raise ValueError(f"tilt: expected (roll, pitch) in rad, got shape {tilt_rp.shape}")
    R_tilt = euler_to_dcm(np.array([tilt_rp[0], tilt_rp[1], 0.0]))
    W_n = W[0] + (W - W[0]) @ R_tilt.T
    B_n = _per_move(bulge, K - 1, "bulge") @ R_tilt.T
    R_0 = None if initial_attitude is None else euler_to_dcm(np.asarray(initial_attitude, dtype=float))
    info = {"profile": profile, "waypoints_scene": W.tolist(), "tilt": tilt_rp.tolist(),
            "heading_changes": dpsi.tolist()}
    if lever_arm is not None:
        r_b = np.asarray(lever_arm, dtype=float).reshape(3)
        R_rest = R_tilt @ rot_z(headings) @ (np.eye(3) if R_0 is None else R_0)
        info.update(contact_points=W_n.tolist(), lever_arm_b=r_b.tolist())
        W_n = W_n + R_rest @ r_b
    info.update(meta or {})
    return Motion(W_n, move_durations, rest_durations, profile=profile, headings=headings,
                  wobble=wobble, wobble_cycles=wobble_cycles, wobble_phase=wobble_phase,
                  bulge=B_n, R_tilt=R_tilt, R_0=R_0, rate_hz=rate_hz, meta=info, style=style)
