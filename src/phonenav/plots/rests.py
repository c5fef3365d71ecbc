"""Rest-detection diagnostic: the window statistic against time with its threshold, detected and true rests."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np


def plot_rest_statistic(stat, rests=None, true_rests=None, path=None, title="Rest detection"):
    """Figure of ``T_k/dof_k`` (log scale, ~1 at rest) with the threshold, and ``D_k`` (chi2(3)).

    Args:
        stat: a :class:`phonenav.rests.RestStatistic` (from :func:`phonenav.rests.rest_statistic`).
        rests: detected :class:`phonenav.rests.Rest` list (green bands), optional.
        true_rests: (K, 2) true rest intervals, s (grey bands), optional.
        path: save the figure there if given.
        title: start of the top axes' title (the noise sigmas are appended).

    Returns:
        The matplotlib Figure.
    """
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(10, 6), constrained_layout=True)
    t = stat.t
    for ax in (ax1, ax2):
        for a, b in (np.zeros((0, 2)) if true_rests is None else np.asarray(true_rests)):
            ax.axvspan(a, b, color="0.85", lw=0, label="true rest" if a == true_rests[0][0] else None)
        for i, r in enumerate(rests or []):
            ax.axvspan(r.t_start, r.t_end, ymin=0.0, ymax=0.06, color="tab:green", lw=0,
                       label="detected rest" if i == 0 else None)
    ax1.semilogy(t, np.maximum(stat.T / stat.dof, 1e-3), lw=0.8, label="T / dof")
    ax1.semilogy(t, stat.threshold / stat.dof, "r--", lw=0.8, label="threshold")
    ax1.set_ylabel("window statistic T/dof (-)")
    ax1.set_title(f"{title}: sigma_a = {stat.noise.sigma_accel:.2e} m/s^2, "
                  f"sigma_w = {stat.noise.sigma_gyro:.2e} rad/s ({stat.noise.source})")
    ax1.legend(loc="upper right", fontsize=8)
    D = np.where(np.isnan(stat.D), np.nan, np.minimum(stat.D, 1e4))
    ax2.semilogy(t, np.maximum(D, 1e-3), lw=0.8, color="tab:purple", label="D (chi2(3) at rest)")
    ax2.axhline(stat.D_threshold, color="r", ls="--", lw=0.8, label="threshold")
    ax2.set_ylabel("reference statistic D (-)")
    ax2.set_xlabel("time (s)")
    ax2.legend(loc="upper right", fontsize=8)
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
