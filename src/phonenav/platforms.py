"""Hallingstad's worked INS error models (seed appendix A): one- and two-axis platforms.

Small models to learn the error-state idea on before the three-axis model of
:mod:`phonenav.eskf`. Each has the physical system, the mechanised system (the same equations
driven by the measured, erroneous inputs ``f~``, ``w~``) and the linearised error equations for
the errors defined as *true minus mechanised*: ``dx = x - x~``, ``dv = v - v~``,
``dth = th - th~``, ``df = f - f~``, ``dw = w - w~``.

One-axis platform (an accelerometer along a single axis, tilted by ``th`` about an axis
perpendicular to the motion; a gyro measures the tilt rate)::

    x' = v          v' = (f - g sin th) / cos th          th' = w
    dx' = dv        dv' = (f~ sin th~ - g) / cos^2 th~ * dth + df / cos th~        dth' = dw

Two-axis platform (a planar vehicle; ``R(th)`` the 2x2 rotation from platform to n; n has its
second axis up, ``g_n = [0, -g]`` so ``f = a - g`` as everywhere in phonenav)::

    x' = v          v' = R(th) f + g_n          th' = w
    dx' = dv        dv' = R(th~) [-f~_y, f~_x] dth + R(th~) df                   dth' = dw

The three-axis versions (attitude error referred to n or to the body frame) are in
:func:`phonenav.eskf.error_model`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from .frames import GRAVITY

Signal = Callable[[float], np.ndarray]


@dataclass
class PlatformRun:
    """A sampled run of a platform model.

    Attributes:
        t: (N,) sample times, s.
        x: (N, n) state at ``t`` in the model's state order (m, m/s, rad).
    """

    t: np.ndarray
    x: np.ndarray


def _integrate(rhs, x0, t_eval) -> PlatformRun:
    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), np.asarray(x0, float), t_eval=t_eval,
                    method="DOP853", rtol=1e-11, atol=1e-13)
    if not sol.success:
        raise RuntimeError(f"platform model integration failed: {sol.message}")
    return PlatformRun(sol.t, sol.y.T)


def one_axis_rhs(t, x, f: Signal, w: Signal, g: float = GRAVITY) -> np.ndarray:
    """One-axis platform, state ``[x, v, th]``: ``v' = (f - g sin th)/cos th``, ``th' = w``.

    Args:
        t: time, s.
        x: (3,) state ``[x (m), v (m/s), th (rad)]``.
        f: specific force along the accelerometer axis, ``f(t)`` in m/s^2.
        w: tilt rate, ``w(t)`` in rad/s.
        g: local gravity, m/s^2.

    Returns:
        (3,) state derivative ``[x', v', th']``.
    """
    _, v, th = x
    return np.array([v, (f(t) - g * np.sin(th)) / np.cos(th), w(t)])


def one_axis_error_rhs(t, dx, th_mech: Signal, f_mech: Signal, g: float = GRAVITY) -> np.ndarray:
    """One-axis error model, state ``[dx, dv, dth]``, input ``df, dw`` as extra state-free terms.

    Returns only the homogeneous part; the input terms are added by :func:`one_axis_error`.

    Args:
        t: time, s.
        dx: (3,) error state ``[dx (m), dv (m/s), dth (rad)]``, true minus mechanised.
        th_mech: mechanised tilt ``th~(t)``, rad.
        f_mech: measured specific force ``f~(t)``, m/s^2.
        g: local gravity, m/s^2.

    Returns:
        (3,) ``[dv, (f~ sin th~ - g) / cos^2 th~ * dth, 0]``.
    """
    _, dv, dth = dx
    th, f = th_mech(t), f_mech(t)
    c = np.cos(th)
    return np.array([dv, (f * np.sin(th) - g) / c**2 * dth, 0.0])


def one_axis(f: Signal, w: Signal, x0, t_eval, g: float = GRAVITY) -> PlatformRun:
    """Mechanise (or simulate) the one-axis platform driven by ``f(t)`` (m/s^2) and ``w(t)`` (rad/s).

    Args:
        f: specific force along the accelerometer axis, ``f(t)`` in m/s^2 (true or measured).
        w: tilt rate, ``w(t)`` in rad/s (true or measured).
        x0: (3,) initial ``[x (m), v (m/s), th (rad)]``.
        t_eval: (N,) increasing output times, s; the run spans ``t_eval[0]`` .. ``t_eval[-1]``.
        g: local gravity, m/s^2.
    """
    return _integrate(lambda t, x: one_axis_rhs(t, x, f, w, g), x0, t_eval)


def one_axis_error(mech: PlatformRun, f_mech: Signal, df: Signal, dw: Signal, dx0, g: float = GRAVITY) -> PlatformRun:
    """Propagate the linearised error ``[dx, dv, dth]`` along the mechanised run ``mech``.

    Args:
        mech: the mechanised run (from :func:`one_axis` with the measured inputs); its tilt is
            interpolated linearly between samples and its times are the output times.
        f_mech: measured specific force ``f~(t)``, m/s^2.
        df: accelerometer error ``df(t) = f - f~``, m/s^2.
        dw: gyro error ``dw(t) = w - w~``, rad/s.
        dx0: (3,) initial error ``[dx (m), dv (m/s), dth (rad)]``.
        g: local gravity, m/s^2.
    """
    th = lambda t: np.interp(t, mech.t, mech.x[:, 2])  # noqa: E731

    def rhs(t, e):
        out = one_axis_error_rhs(t, e, th, f_mech, g)
        out[1] += df(t) / np.cos(th(t))
        out[2] += dw(t)
        return out

    return _integrate(rhs, dx0, mech.t)


def rot2(th) -> np.ndarray:
    """2x2 rotation ``[[c, -s], [s, c]]`` from platform to n.

    Args:
        th: platform angle, rad (scalar).
    """
    c, s = np.cos(th), np.sin(th)
    return np.array([[c, -s], [s, c]])


def two_axis_rhs(t, x, f: Signal, w: Signal, g: float = GRAVITY) -> np.ndarray:
    """Two-axis platform, state ``[x1, x2, v1, v2, th]``: ``v' = R(th) f + [0, -g]``, ``th' = w``.

    Args:
        t: time, s.
        x: (5,) state: position in n (m), velocity in n (m/s), angle (rad).
        f: specific force in the platform frame, ``f(t)`` (2,) in m/s^2.
        w: turn rate, ``w(t)`` in rad/s.
        g: local gravity, m/s^2.

    Returns:
        (5,) state derivative.
    """
    v, th = x[2:4], x[4]
    acc = rot2(th) @ f(t) + np.array([0.0, -g])
    return np.concatenate([v, acc, [w(t)]])


def two_axis(f: Signal, w: Signal, x0, t_eval, g: float = GRAVITY) -> PlatformRun:
    """Mechanise (or simulate) the two-axis platform driven by ``f(t)`` (2,) and ``w(t)``.

    Args:
        f: specific force in the platform frame, ``f(t)`` (2,) in m/s^2 (true or measured).
        w: turn rate, ``w(t)`` in rad/s (true or measured).
        x0: (5,) initial ``[x1, x2 (m), v1, v2 (m/s), th (rad)]``, n frame.
        t_eval: (N,) increasing output times, s; the run spans ``t_eval[0]`` .. ``t_eval[-1]``.
        g: local gravity, m/s^2.
    """
    return _integrate(lambda t, x: two_axis_rhs(t, x, f, w, g), x0, t_eval)


def two_axis_error(mech: PlatformRun, f_mech: Signal, df: Signal, dw: Signal, dx0) -> PlatformRun:
    """Propagate ``[dx1, dx2, dv1, dv2, dth]``: ``dv' = R(th~)[-f~_y, f~_x] dth + R(th~) df``.

    Gravity does not enter: it is the same in the true and the mechanised system.

    Args:
        mech: the mechanised run (from :func:`two_axis` with the measured inputs); its angle is
            interpolated linearly between samples and its times are the output times.
        f_mech: measured specific force ``f~(t)`` (2,) in the platform frame, m/s^2.
        df: accelerometer error ``df(t) = f - f~`` (2,), m/s^2.
        dw: gyro error ``dw(t) = w - w~``, rad/s.
        dx0: (5,) initial error: position (m), velocity (m/s) in n, angle (rad).
    """
    th = lambda t: np.interp(t, mech.t, mech.x[:, 4])  # noqa: E731

    def rhs(t, e):
        R = rot2(th(t))
        fm = f_mech(t)
        dv = R @ np.array([-fm[1], fm[0]]) * e[4] + R @ df(t)
        return np.concatenate([e[2:4], dv, [dw(t)]])

    return _integrate(rhs, dx0, mech.t)
