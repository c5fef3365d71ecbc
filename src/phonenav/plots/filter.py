"""Figures of the filter/smoother: path, velocity with rests shaded, bias estimates with 1-sigma bands.

Each function takes data (a :class:`phonenav.eskf.Solution`, optional truth) and returns the
matplotlib Figure (the caller writes it: :func:`phonenav.io.figures.save_figure`).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .common import shade_rests


def _rest_times(sol) -> np.ndarray:
    """(K, 2) start and end times (s) of a Solution's rests (index pairs, end exclusive)."""
    r = np.asarray(sol.rests, int).reshape(-1, 2)
    return np.column_stack([sol.t[r[:, 0]], sol.t[np.maximum(r[:, 1] - 1, r[:, 0])]])


def plot_path(solutions: dict, truth=None, title="Estimated vs true path (top view)"):
    """x-y path of each Solution in ``solutions`` ({label: Solution}) with its corners, and truth.

    Args:
        solutions: {legend label: :class:`~phonenav.eskf.Solution`}; positions ``p`` (N, 3) and
            ``corners`` (K, 3) in n, m.
        truth: the true trajectory (``p`` (N, 3) in n, m), drawn grey, or None.
        title: axes title.

    Returns:
        The matplotlib Figure.
    """
    fig, ax = plt.subplots(dpi=120, figsize=(6, 6))
    if truth is not None:
        ax.plot(truth.p[:, 0], truth.p[:, 1], "k-", lw=2, alpha=0.4, label="true")
    for label, sol in solutions.items():
        (ln,) = ax.plot(sol.p[:, 0], sol.p[:, 1], lw=1, label=label)
        ax.plot(sol.corners[:, 0], sol.corners[:, 1], "o", color=ln.get_color(), ms=4)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(title)
    return fig


def plot_velocity(sol, truth=None, title="Velocity (rests shaded)"):
    """Velocity components vs time: smoothed, forward filter, truth; rests shaded.

    Args:
        sol: a :class:`~phonenav.eskf.Solution` (``v`` smoothed and ``v_filter`` forward, (N, 3)
            in n, m/s; ``rests`` as index pairs).
        truth: the true trajectory (``t`` s, ``v`` (N, 3) in n, m/s), drawn grey, or None.
        title: title of the top axes.

    Returns:
        The matplotlib Figure.
    """
    fig, axes = plt.subplots(3, 1, dpi=120, figsize=(9, 7), sharex=True)
    for k, ax in enumerate(axes):
        shade_rests(ax, _rest_times(sol), color="0.9", label=None)
        if truth is not None:
            ax.plot(truth.t, truth.v[:, k], "k-", lw=2, alpha=0.4, label="true")
        ax.plot(sol.t, sol.v_filter[:, k], lw=0.8, label="forward filter")
        ax.plot(sol.t, sol.v[:, k], lw=1.0, label="smoothed")
        ax.set_ylabel(f"v_{'xyz'[k]} (m/s)")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(title)
    return fig


def plot_biases(sol, true_ba=None, true_bg=None, title="Bias estimates, 1-sigma bands"):
    """Accelerometer (mg) and gyro (deg/s) bias estimates with +-1 sigma; true biases (N,3) dashed.

    Args:
        sol: a :class:`~phonenav.eskf.Solution` (``ba``, ``std_ba`` in m/s^2 and ``bg``,
            ``std_bg`` in rad/s, (N, 3) in b).
        true_ba: true accelerometer bias, m/s^2: (N, 3) on ``sol.t`` or constant (3,), or None.
        true_bg: true gyro bias, rad/s: (N, 3) on ``sol.t`` or constant (3,), or None.
        title: title of the top axes.

    Returns:
        The matplotlib Figure.
    """
    fig, axes = plt.subplots(2, 1, dpi=120, figsize=(9, 6), sharex=True)
    specs = ((sol.ba, sol.std_ba, true_ba, 1e3 / 9.81, "accel bias (mg)"),
             (sol.bg, sol.std_bg, true_bg, 180 / np.pi, "gyro bias (deg/s)"))
    for ax, (b, s, tb, k, lab) in zip(axes, specs):
        shade_rests(ax, _rest_times(sol), color="0.9", label=None)
        for j in range(3):
            (ln,) = ax.plot(sol.t, b[:, j] * k, lw=1, label="xyz"[j])
            ax.fill_between(sol.t, (b[:, j] - s[:, j]) * k, (b[:, j] + s[:, j]) * k,
                            color=ln.get_color(), alpha=0.2, lw=0)
            if tb is not None:
                tb = np.asarray(tb, float)
                tbj = tb[:, j] if tb.ndim == 2 else np.full(sol.t.size, tb[j])
                ax.plot(sol.t, tbj * k, "--", color=ln.get_color(), lw=1)
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=3)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(title)
    return fig
