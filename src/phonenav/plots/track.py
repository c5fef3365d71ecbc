"""Figures of a tracked walk or path (:class:`phonenav.track.TrackResult`).

Top view with the stance points and the 2-sigma ellipse of the end point, height profile,
speed with the stances shaded, the stance detector's statistic with its threshold, and the ZUPT
innovations with their 1-sigma. Axes: x = the sensor's right at the first rest, z up (no
magnetometer: never east/north).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .common import shade_rests  # noqa: E402

AXES_NOTE = "x = sensor's right at the first rest"


def _spans(res) -> np.ndarray:
    t0 = res.t0_abs
    return np.array([[r.t_start - t0, r.t_end - t0] for r in res.rests], float).reshape(-1, 2)


def _mids(res) -> np.ndarray:
    return np.array([(r.i_start + r.i_end - 1) // 2 for r in res.rests], int)


def plot_top_view(res):
    """x-y path, the stance points, the farthest point and the 2-sigma ellipse of the end position
    (95 % of a 2-D Gaussian lies inside ``2.45`` sigma; this is the ``2 sigma`` contour).

    Args:
        res: a :class:`~phonenav.track.TrackResult`.
    """
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.plot(res.p[:, 0], res.p[:, 1], "-", lw=1, color="C0", label="smoothed path")
    k = _mids(res)
    ax.plot(res.p[k, 0], res.p[k, 1], "o", ms=3, color="C1", label="stances / rests")
    ax.plot(res.p[0, 0], res.p[0, 1], "k^", ms=8, label="start")
    C = np.asarray(res.final_cov, float)[:2, :2]
    w, V = np.linalg.eigh(C)
    a = np.linspace(0, 2 * np.pi, 100)
    e = (V @ (2.0 * np.sqrt(np.maximum(w, 0.0))[:, None] * np.vstack([np.cos(a), np.sin(a)]))).T + res.p[-1, :2]
    ax.plot(e[:, 0], e[:, 1], "r-", lw=1.5, label="end, 2-sigma")
    ax.plot(res.p[-1, 0], res.p[-1, 1], "rx", ms=8)
    kf, far = res.farthest
    ax.plot(res.p[kf, 0], res.p[kf, 1], "s", mfc="none", color="C2", ms=8, label=f"farthest: {far:.2f} m")
    d = np.hypot(*res.final_displacement[:2])
    ax.set_title(f"top view: {res.distance_m:.1f} m walked, end {d:.3f} m from start horizontally "
                 f"(RMS sigma {res.closure_sigma:.3f} m)", fontsize=10)
    ax.set_xlabel(f"x (m), {AXES_NOTE}")
    ax.set_ylabel("y (m), z up")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return fig


def plot_height(res):
    """Height z(t) with its 1-sigma band, stances shaded.

    Args:
        res: a :class:`~phonenav.track.TrackResult`.
    """
    fig, ax = plt.subplots(figsize=(9, 3.5))
    shade_rests(ax, _spans(res), label="stance / rest")
    ax.plot(res.t, res.p[:, 2], lw=1, label="z")
    ax.fill_between(res.t, res.p[:, 2] - res.std_p[:, 2], res.p[:, 2] + res.std_p[:, 2], alpha=0.3, label="1-sigma")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("z up (m)")
    ax.set_title("height profile" + (" (level-floor aid on)" if res.level_floor else ""))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def plot_speed(res):
    """Speed |v| with the stances shaded.

    Args:
        res: a :class:`~phonenav.track.TrackResult`.
    """
    fig, ax = plt.subplots(figsize=(9, 3.5))
    shade_rests(ax, _spans(res), label="stance / rest")
    ax.plot(res.t, np.linalg.norm(res.v, axis=1), lw=0.8, label="|v|")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("speed (m/s)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def plot_statistic(res):
    """The stance detector's statistic (log scale) with its threshold (foot only).

    Args:
        res: a :class:`~phonenav.track.TrackResult` with a ``statistic``.
    """
    st = res.statistic
    fig, ax = plt.subplots(figsize=(9, 3.5))
    if st is None:
        ax.text(0.5, 0.5, "no stance statistic (hand/table: phone rest detector)", ha="center",
                transform=ax.transAxes)
        return fig
    shade_rests(ax, _spans(res), label="stance")
    if st.detector == "speed":
        ax.semilogy(res.t, np.maximum(st.T, 1e-5), lw=0.6, label="speed bound of the foot")
        ax.axhline(st.threshold, color="r", lw=1, label=f"ZUPT bound {st.threshold:g} m/s")
        for z in res.zupts:
            ax.axvspan(z.t_start - res.t0_abs, z.t_end - res.t0_abs, ymax=0.05, color="g", lw=0)
        ax.set_ylabel("speed bound (m/s); green: ZUPTs")
    else:
        ax.semilogy(res.t, np.maximum(st.T, 1e-12), lw=0.6, label=f"{st.detector} statistic")
        ax.axhline(st.threshold, color="r", lw=1, label=f"threshold (from the walk: {np.log10(st.threshold):.2f} decades)")
        ax.set_ylabel("T")
    ax.set_xlabel("t (s)")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return fig


def plot_innovations(res):
    """ZUPT innovations per axis (m/s) with their +-1-sigma.

    Args:
        res: a :class:`~phonenav.track.TrackResult` (its ``solution``).
    """
    sol = res.solution
    fig, axs = plt.subplots(3, 1, figsize=(9, 6), sharex=True)
    t = np.asarray(sol.zupt_t) - res.t0_abs
    for k, ax in enumerate(axs):
        ax.plot(t, sol.zupt_innovations[:, k], ".", ms=2)
        ax.plot(t, sol.zupt_std[:, k], "k-", lw=0.5)
        ax.plot(t, -sol.zupt_std[:, k], "k-", lw=0.5)
        ax.set_ylabel(f"{'xyz'[k]} (m/s)")
        ax.grid(True, alpha=0.3)
    axs[0].set_title("ZUPT innovations and 1-sigma")
    axs[-1].set_xlabel("t (s)")
    return fig


CAPTIONS = {
    "top_view": "Top view: the smoothed path, the stances, the farthest point and the 2-sigma ellipse of the end "
                "(x = the sensor's right at the first rest; no magnetometer, so not east/north).",
    "height": "Height with its 1-sigma band; stances shaded.",
    "speed": "Speed of the IMU; stances (foot on the ground) shaded.",
    "statistic": "The stance detector: the foot's speed bound against the ZUPT bound (ZUPT windows in green).",
    "innovations": "ZUPT innovations per axis with their predicted 1-sigma (the monitor's NIS tests use them).",
}


def figures(res) -> dict:
    """The five figures by file name (``top_view.png``, ...; captions: :data:`CAPTIONS` by stem).

    Args:
        res: a :class:`~phonenav.track.TrackResult`.
    """
    return {f"{name}.png": fn(res) for name, fn in (
        ("top_view", plot_top_view), ("height", plot_height), ("speed", plot_speed),
        ("statistic", plot_statistic), ("innovations", plot_innovations))}
