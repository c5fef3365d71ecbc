"""Figures 5.1-5.10 of the seed thesis (Kyllo 2012, ch. 5), redrawn with its bugs fixed.

Each function takes data (:class:`~phonenav.motion.Truth`, :class:`~phonenav.data.ImuData`,
:class:`~phonenav.strapdown.NavSolution`), returns the figure (the command writes them).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .common import shade_rests

AXES = ("x", "y", "z (up)")
COLORS = ("tab:red", "tab:green", "tab:blue")
METHOD_STYLE = {"euler": ("tab:orange", "--", "forward Euler (seed)"),
                "high": ("tab:purple", "-", "RK4, cubic inputs (order 4)")}


def fig_5_1_path(truth):
    """Fig. 5.1: the square in the x-y plane of n, corners marked in the order visited.

    Args:
        truth: the seed square's :class:`~phonenav.motion.Truth` (``p``, ``v`` in n, m and m/s; ``corners`` (K, 3), m).

    Returns:
        The matplotlib Figure.
    """
    fig, ax = plt.subplots(dpi=110, figsize=(5.5, 5.5))
    ax.plot(truth.p[:, 0], truth.p[:, 1], "-", color="tab:blue", lw=2, label="path")
    ax.plot(truth.p[0, 0], truth.p[0, 1], "ko", label="start t = 0 s")
    for k, c in enumerate(truth.corners):
        ax.annotate(f"rest {k + 1}", c[:2], textcoords="offset points", xytext=(6, 6 - 14 * (k % 2)), fontsize=8)
        ax.plot(c[0], c[1], "s", color="tab:red", ms=6, label="corners (rests)" if k == 0 else None)
    for i in np.linspace(0, len(truth.t) - 1, 9)[:-1].astype(int) + len(truth.t) // 16:
        i = min(i, len(truth.t) - 2)
        d = truth.v[i, :2]
        if np.linalg.norm(d) > 1e-3:
            ax.annotate("", truth.p[i, :2] + 0.02 * d / np.linalg.norm(d), truth.p[i, :2],
                        arrowprops=dict(arrowstyle="->", color="tab:blue"))
    ax.set_xlabel("$p_x$ (m)")
    ax.set_ylabel("$p_y$ (m)")
    ax.set_title("Fig. 5.1  Trajectory generator: one loop of the 0.3 m square")
    ax.set_aspect("equal")
    ax.margins(0.15)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="center")
    return fig


def _x_axis(truth, y, ylabel, title):
    fig, ax = plt.subplots(dpi=110, figsize=(8, 3.8))
    shade_rests(ax, truth.rests, color="0.9")
    ax.plot(truth.t, y, color="tab:red", lw=1.5, label="x")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.set_xlim(truth.t[0], truth.t[-1])
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def fig_5_2_position_x(truth):
    """Fig. 5.2: x position, ``p = (f/w)(t - sin(w t)/w)`` along the sides.

    Args:
        truth: the seed square's :class:`~phonenav.motion.Truth` (``t`` s, ``p`` (N, 3) in n, m; ``rests`` shaded).

    Returns:
        The matplotlib Figure.
    """
    return _x_axis(truth, truth.p[:, 0], "$p_x$ (m)", "Fig. 5.2  Simulated x position")


def fig_5_3_velocity_x(truth):
    """Fig. 5.3: x velocity, ``v = (f/w)(1 - cos w t)``: bell-shaped, zero at the corners.

    Args:
        truth: the seed square's :class:`~phonenav.motion.Truth` (``t`` s, ``v`` (N, 3) in n, m/s; ``rests`` shaded).

    Returns:
        The matplotlib Figure.
    """
    return _x_axis(truth, truth.v[:, 0], "$v_x$ (m/s)", "Fig. 5.3  Simulated x velocity")


def fig_5_4_acceleration_x(truth):
    """Fig. 5.4: x acceleration, ``a = f sin(w t)``, ``f = 0.3 pi / 2 m/s^2``, ``w = pi rad/s``.

    Args:
        truth: the seed square's :class:`~phonenav.motion.Truth` (``t`` s, kinematic ``a`` (N, 3) in n,
            m/s^2; ``rests`` shaded).

    Returns:
        The matplotlib Figure.
    """
    return _x_axis(truth, truth.a[:, 0], "$a_x$ (m/s$^2$)", "Fig. 5.4  Simulated x acceleration (kinematic)")


def fig_5_5_specific_force(truth, imu, g, zoom=(4.0, 5.0)):
    """Fig. 5.5: noisy accelerometer output ``f = a - g`` (z reads +g), full run and a zoom.

    Args:
        truth: the seed square's :class:`~phonenav.motion.Truth`; its true specific force in b is drawn dotted.
        imu: the noisy :class:`~phonenav.data.ImuData` (``accel`` (N, 3) in b, m/s^2).
        g: local gravity used for the true specific force, m/s^2.
        zoom: ``(t_start, t_end)`` of the right-hand zoom panels, s.

    Returns:
        The matplotlib Figure.
    """
    fig, axs = plt.subplots(2, 2, dpi=110, figsize=(11, 6), gridspec_kw={"width_ratios": [2.2, 1]}, sharex="col")
    f_true = truth.specific_force(g)
    sel = (imu.t >= zoom[0]) & (imu.t <= zoom[1])
    for row, idx, lab in ((0, [0, 1], "horizontal x, y"), (1, [2], "vertical z")):
        for col, mask in ((0, slice(None)), (1, sel)):
            ax = axs[row, col]
            for i in idx:
                ax.plot(imu.t[mask], imu.accel[mask, i], color=COLORS[i], lw=0.6, alpha=0.8, label=f"{AXES[i]} measured")
                ax.plot(truth.t[mask if col else slice(None)], f_true[mask if col else slice(None), i],
                        color="k", lw=0.8, ls=":", label="true" if i == idx[-1] else None)
            ax.grid(True, alpha=0.3)
            ax.set_ylabel(f"$\\tilde f$ {lab} (m/s$^2$)")
        axs[row, 0].legend(fontsize=7, ncol=3, loc="upper right")
    axs[1, 0].set_xlabel("time t (s)")
    axs[1, 1].set_xlabel(f"time t (s), zoom {zoom[0]:g}-{zoom[1]:g} s")
    fig.suptitle(f"Fig. 5.5  Simulated specific force with noise ({imu.meta.get('profile', 'noisy')}), f = a - g")
    fig.tight_layout()
    return fig


def fig_5_6_angular_rate(truth, imu):
    """Fig. 5.6: angular rate (a) without noise (identically 0) and (b) with noise and bias, deg/s.

    Args:
        truth: the seed square's :class:`~phonenav.motion.Truth` (true body rate ``w_b`` (N, 3), rad/s).
        imu: the noisy :class:`~phonenav.data.ImuData` (``gyro`` (N, 3) in b, rad/s).

    Returns:
        The matplotlib Figure.
    """
    fig, axs = plt.subplots(1, 2, dpi=110, figsize=(11, 3.8), sharey=False)
    for i in range(3):
        axs[0].plot(truth.t, np.degrees(truth.w_b[:, i]), color=COLORS[i], lw=1, label=AXES[i])
        axs[1].plot(imu.t, np.degrees(imu.gyro[:, i]), color=COLORS[i], lw=0.5, alpha=0.8, label=AXES[i])
    axs[0].set_title("(a) without noise")
    axs[1].set_title(f"(b) with noise and bias ({imu.meta.get('profile', 'noisy')})")
    for ax in axs:
        ax.set_xlabel("time t (s)")
        ax.set_ylabel(r"$\tilde\omega$ (deg/s)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Fig. 5.6  Angular rate without and with noise")
    fig.tight_layout()
    return fig


def fig_5_7_euler_method(truth, coarse_step):
    """Fig. 5.7: forward Euler ``x_{k+1} = x_k + Ts f(x_k)`` on ``dv/dt = a`` at coarse steps:
    the rate is frozen over each step, and the error shrinks with the step.

    Args:
        truth: the seed square's :class:`~phonenav.motion.Truth` (``t`` s, ``a`` and ``v`` along x; the
            first 2 s are drawn).
        coarse_step: up to three Euler step sizes ``Ts``, s (e.g. ``(0.4, 0.2, 0.1)``).

    Returns:
        The matplotlib Figure.
    """
    fig, ax = plt.subplots(dpi=110, figsize=(8, 4))
    t, a, v = truth.t, truth.a[:, 0], truth.v[:, 0]
    span = t <= 2.0 + 1e-9
    ax.plot(t[span], v[span], "k-", lw=1.5, label="exact $v_x(t)$")
    for Ts, c in zip(coarse_step, ("tab:orange", "tab:green", "tab:purple")):
        tk = np.arange(0.0, 2.0 + 1e-9, Ts)
        ak = np.interp(tk, t, a)
        vk = np.concatenate([[0.0], Ts * np.cumsum(ak[:-1])])
        ax.plot(tk, vk, "o--", color=c, ms=4, lw=0.8, label=f"Euler, Ts = {Ts:g} s")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("$v_x$ (m/s)")
    ax.set_title("Fig. 5.7  Forward Euler: constant rate over each step, first-order error")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def fig_nav_run(k, truth, sols, noise_free=None, profile="seed2012"):
    """Figs. 5.8-5.10: one noisy run of the navigation equations, Euler vs high order.

    ``sols`` maps method -> NavSolution of the noisy data; ``noise_free`` (optional) maps
    method -> NavSolution of the noise-free data (their error is the integrator's own).

    Args:
        k: the run's number, 1-based (figure 5.(7 + k)).
        truth: the seed square's :class:`~phonenav.motion.Truth` (``t`` s, ``p`` (N, 3) in n, m).
        sols: {method: :class:`~phonenav.strapdown.NavSolution`} of the noisy data, methods
            ``"euler"`` and/or ``"high"``.
        noise_free: the same for the noise-free data, or None.
        profile: sensor-profile name shown in the title.

    Returns:
        The matplotlib Figure.
    """
    fig, axs = plt.subplots(1, 3, dpi=110, figsize=(15, 4.6))
    ax = axs[0]
    ax.plot(truth.p[:, 0], truth.p[:, 1], "k-", lw=2, label="truth")
    for m, s in sols.items():
        c, ls, lab = METHOD_STYLE[m]
        ax.plot(s.p[:, 0], s.p[:, 1], color=c, ls=ls, lw=1.2, label=lab)
    ax.set_xlabel("$p_x$ (m)")
    ax.set_ylabel("$p_y$ (m)")
    ax.set_title("(a) horizontal path")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    ax = axs[1]
    for i in range(3):
        ax.plot(truth.t, truth.p[:, i], color=COLORS[i], lw=2, alpha=0.35)
        for m, s in sols.items():
            c, ls, _ = METHOD_STYLE[m]
            ax.plot(s.t, s.p[:, i], color=COLORS[i], ls=ls, lw=1, label=f"{AXES[i][0]} {m}")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("position (m)")
    ax.set_title("(b) position per axis (thick: truth)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=6, ncol=3)
    ax = axs[2]
    for m, s in sols.items():
        c, ls, lab = METHOD_STYLE[m]
        ax.semilogy(s.t[1:], np.linalg.norm(s.p - truth.p, axis=1)[1:], color=c, ls=ls, label=f"{lab}, noisy")
    if noise_free:
        for m, s in noise_free.items():
            c, ls, lab = METHOD_STYLE[m]
            err = np.linalg.norm(s.p - truth.p, axis=1)[1:]
            ax.semilogy(s.t[1:], np.maximum(err, 1e-12), color=c, ls=":", lw=1, label=f"{lab}, noise-free")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("position error |p - p_true| (m)")
    ax.set_title("(c) position error")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.suptitle(f"Fig. 5.{7 + k}  Navigation equations, simulation example {k} ({profile} noise), fixed")
    fig.tight_layout()
    return fig
