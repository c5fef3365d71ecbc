"""Figures of one measurement: path with corners and sides, velocity, raw sensors, biases, ZUPTs.

Every function takes plain arrays (SI, n frame, time in s) and returns a matplotlib Figure.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..shapes import get_shape
from ..units import MG
from .common import shade_rests

#: Axis names of the n frame: x = the phone's right at the first rest (levelled), z up.
AXES = ("x", "y", "z")


def plot_path(p, corners, sides, sides_sigma, shape: str = "rectangle", fitted=None, title=None):
    """Top view (x-y) and 3-D view of the path, corners and sides ``+- 1 sigma`` (mm).

    Args:
        p: (N, 3) smoothed positions, m, n frame (x = the phone's right at the first rest, z up).
        corners: (K, 3) corners, m.
        sides: (K-1,) side lengths, m; ``sides_sigma`` their 1-sigma.
        sides_sigma: (K-1,) m.
        shape: the shape name (corner labels).
        fitted: (K, 3) corners of the fitted shape, or None.
        title: figure title.
    """
    p = np.asarray(p, float)
    C = np.asarray(corners, float)
    names = get_shape(shape).corner_labels(len(C))
    fig = plt.figure(figsize=(12, 5.5))
    ax = fig.add_subplot(1, 2, 1)
    ax.plot(p[:, 0] * 100, p[:, 1] * 100, color="0.55", lw=1, label="smoothed path")
    ax.plot(C[:, 0] * 100, C[:, 1] * 100, "o", color="C3", label="corners (rests)")
    if fitted is not None:
        F = np.asarray(fitted, float)
        ax.plot(F[:, 0] * 100, F[:, 1] * 100, "--", color="C0", lw=1, label=f"fitted {shape}")
    seen: dict[tuple[float, float], int] = {}
    for k, (x, y) in enumerate(C[:, :2] * 100):
        key = (round(x, 1), round(y, 1))
        off = seen.get(key, 0)
        seen[key] = off + 1
        ax.annotate(names[k], (x, y), xytext=(6, 6 - 12 * off), textcoords="offset points", color="C3")
    for k, (s, sg) in enumerate(zip(sides, sides_sigma)):
        mid = 0.5 * (C[k] + C[k + 1]) * 100
        if np.linalg.norm(C[k + 1, :2] - C[k, :2]) < 0.3 * np.linalg.norm(C[k + 1] - C[k]):
            mid = mid + np.array([2.0, -3.0, 0.0])  # a vertical side: label beside the corner
        ax.annotate(f"{s * 1e3:.1f} +- {sg * 1e3:.1f} mm", mid[:2], ha="center", fontsize=8,
                    bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="0.7", alpha=0.9))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x: phone's right at the first rest [cm]")
    ax.set_ylabel("y [cm]")
    ax.set_title("top view (z up)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    ax3.plot(p[:, 0] * 100, p[:, 1] * 100, p[:, 2] * 100, color="0.55", lw=1)
    ax3.scatter(C[:, 0] * 100, C[:, 1] * 100, C[:, 2] * 100, color="C3", s=25)
    for k in range(len(C)):
        ax3.text(C[k, 0] * 100, C[k, 1] * 100, C[k, 2] * 100, " " + names[k], color="C3")
    ax3.set_xlabel("x [cm]")
    ax3.set_ylabel("y [cm]")
    ax3.set_zlabel("z up [cm]")
    ax3.set_title("3-D path")
    span = np.ptp(p, axis=0).max() * 100 / 2 + 1
    mid = (p.max(0) + p.min(0)) * 50
    for setlim, c in zip((ax3.set_xlim, ax3.set_ylim, ax3.set_zlim), mid):
        setlim(c - span, c + span)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_velocity(t, v, rests=None, v_std=None):
    """Smoothed velocity (x, y, z of the n frame) in m/s with the rests shaded and +-1 sigma bands.

    Args:
        t: (N,) time, s.
        v: (N, 3) velocity, m/s.
        rests: (K, 2) rest intervals, s, or None.
        v_std: (N, 3) 1-sigma, m/s, or None.
    """
    t = np.asarray(t, float)
    v = np.asarray(v, float)
    fig, ax = plt.subplots(figsize=(12, 3.8))
    shade_rests(ax, rests, label=None)
    for k, lab in enumerate(AXES):
        ax.plot(t, v[:, k], lw=1, label=lab, color=f"C{k}")
        if v_std is not None:
            s = np.asarray(v_std, float)[:, k]
            ax.fill_between(t, v[:, k] - s, v[:, k] + s, color=f"C{k}", alpha=0.2, lw=0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("velocity [m/s]")
    ax.set_title("smoothed velocity (rests shaded green)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def plot_raw(t, accel, gyro, rests=None):
    """Raw specific force (m/s^2) and angular rate (deg/s), body axes, rests shaded.

    Args:
        t: (N,) time, s.
        accel: (N, 3) specific force, m/s^2.
        gyro: (N, 3) angular rate, rad/s.
        rests: (K, 2) rest intervals, s, or None.
    """
    t = np.asarray(t, float)
    fig, axs = plt.subplots(2, 1, figsize=(12, 6), sharex=True)
    for ax, x, unit, name in ((axs[0], np.asarray(accel, float), "m/s^2", "accelerometer"),
                              (axs[1], np.degrees(np.asarray(gyro, float)), "deg/s", "gyroscope")):
        shade_rests(ax, rests, label=None)
        for k, lab in enumerate("xyz"):
            ax.plot(t, x[:, k], lw=0.8, label=lab, color=f"C{k}")
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axs[0].set_title("raw sensor data, body axes (rests shaded green)")
    axs[1].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def plot_biases(t, ba, bg, ba_std=None, bg_std=None):
    """Estimated accelerometer (mg) and gyro (deg/h) biases with +-1 sigma bands.

    Args:
        t: (N,) time, s.
        ba: (N, 3) accelerometer bias, m/s^2; ``ba_std`` its 1-sigma or None.
        bg: (N, 3) gyro bias, rad/s; ``bg_std`` its 1-sigma or None.
        ba_std: (N, 3) m/s^2 or None.
        bg_std: (N, 3) rad/s or None.
    """
    t = np.asarray(t, float)
    fig, axs = plt.subplots(2, 1, figsize=(12, 6), sharex=True)
    for ax, b, s, scale, unit, name in (
            (axs[0], ba, ba_std, 1.0 / MG, "mg", "accelerometer bias"),
            (axs[1], bg, bg_std, np.degrees(1.0) * 3600, "deg/h", "gyro bias")):
        b = np.asarray(b, float) * scale
        for k, lab in enumerate("xyz"):
            ax.plot(t, b[:, k], lw=1, label=lab, color=f"C{k}")
            if s is not None:
                sk = np.asarray(s, float)[:, k] * scale
                ax.fill_between(t, b[:, k] - sk, b[:, k] + sk, color=f"C{k}", alpha=0.2, lw=0)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axs[0].set_title("smoothed bias estimates (+-1 sigma)")
    axs[1].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def plot_zupt(t, innovations, innovation_std=None):
    """Zero-velocity innovations (mm/s) at the update epochs, with their predicted +-2 sigma.

    Args:
        t: (M,) update times, s.
        innovations: (M, 3) velocity innovations, m/s.
        innovation_std: (M, 3) their predicted 1-sigma, m/s, or None.
    """
    t = np.asarray(t, float)
    r = np.atleast_2d(np.asarray(innovations, float))
    if r.shape[0] != t.shape[0]:
        r = r.T
    fig, ax = plt.subplots(figsize=(12, 3.8))
    s = None
    if innovation_std is not None:
        s = np.atleast_2d(np.asarray(innovation_std, float))
        s = s if s.shape[0] == t.shape[0] else s.T
        # break the sigma lines between rests (no updates there)
        dt = np.diff(t)
        gap = np.flatnonzero(dt > 5 * np.median(dt)) + 1 if len(t) > 2 else np.zeros(0, int)
        ts = np.insert(t, gap, np.nan)
        s = np.insert(s, gap, np.nan, axis=0)
    for k in range(r.shape[1]):
        lab = AXES[k] if r.shape[1] == 3 else f"{k}"
        ax.plot(t, r[:, k] * 1e3, ".", ms=2, color=f"C{k}", label=lab)
        if s is not None:
            sk = s[:, min(k, s.shape[1] - 1)]
            ax.plot(ts, 2e3 * sk, "-", lw=0.6, color=f"C{k}", alpha=0.6)
            ax.plot(ts, -2e3 * sk, "-", lw=0.6, color=f"C{k}", alpha=0.6)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("innovation [mm/s]")
    ax.set_title("zero-velocity update innovations (lines: predicted +-2 sigma)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig
