"""Figures of an accuracy study: error histograms, error vs side length, reported sigma vs actual error.

Each function takes a :class:`phonenav.accuracy.StudyResult` (or plain arrays) and returns a
matplotlib Figure; :func:`figures` gives all of them by file name.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..accuracy import DISPLAY, SIDES


def plot_error_histograms(result, title: str | None = None):
    """One histogram per quantity of ``e = measured - true`` (display units), with +-RMS marked.

    Args:
        result: the study's :class:`phonenav.accuracy.StudyResult`.
        title: figure title (None: a default naming the plot).

    Returns:
        The matplotlib figure.
    """
    qs = list(result.quantities)
    fig, axes = plt.subplots(1, len(qs), figsize=(3.6 * len(qs), 3.4), squeeze=False)
    for ax, q in zip(axes[0], qs):
        unit, k = DISPLAY[q]
        e = result.errors(q) * k
        e = e[np.isfinite(e)]
        if e.size:
            ax.hist(e, bins=max(8, min(40, e.size // 5)), color="#4c78a8", alpha=0.85)
            rms = float(np.sqrt(np.mean(e**2)))
            for x in (-rms, rms):
                ax.axvline(x, color="k", ls="--", lw=1)
        ax.axvline(0, color="0.4", lw=0.8)
        ax.set_xlabel(f"{q} error ({unit})")
        ax.set_ylabel("runs")
        ax.set_title(f"{q} (dashed: +-RMS)", fontsize=10)
    fig.suptitle(title or f"Measurement errors, {len(result.runs)} runs")
    fig.tight_layout()
    return fig


def plot_error_vs_size(result, title: str | None = None, bins: int = 8):
    """Side error (mm) against true side length (m), all sides pooled; per length bin the RMS error
    and the RMS reported sigma, both as +-2 bands.

    Args:
        result: the study's :class:`phonenav.accuracy.StudyResult`.
        title: figure title (None: a default naming the plot).
        bins: number of true-length bins.

    Returns:
        The matplotlib figure.
    """
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for q, mk in zip(SIDES, "o^s"):
        if q not in result.quantities:
            continue
        x, e = result.truth(q), result.errors(q) * 1e3
        ok = np.isfinite(e)
        ax.scatter(x[ok], e[ok], s=14, marker=mk, alpha=0.6, label=q)
    x, e, s = result.truth("sides"), result.errors("sides") * 1e3, result.sigma("sides") * 1e3
    ok = np.isfinite(e) & np.isfinite(s)
    if ok.sum() >= 2 * bins and np.ptp(x[ok]) > 0:
        edges = np.linspace(x[ok].min(), x[ok].max(), bins + 1)
        k = np.clip(np.digitize(x[ok], edges) - 1, 0, bins - 1)
        mid = 0.5 * (edges[1:] + edges[:-1])
        rms_e = np.array([np.sqrt(np.mean(e[ok][k == b] ** 2)) if (k == b).any() else np.nan for b in range(bins)])
        rms_s = np.array([np.sqrt(np.mean(s[ok][k == b] ** 2)) if (k == b).any() else np.nan for b in range(bins)])
        for sign in (1, -1):
            ax.plot(mid, sign * 2 * rms_e, "k-", lw=1.2, label="+-2 RMS error" if sign > 0 else None)
            ax.plot(mid, sign * 2 * rms_s, "r--", lw=1.2, label="+-2 RMS reported sigma" if sign > 0 else None)
    ax.axhline(0, color="0.4", lw=0.8)
    ax.set_xlabel("true side length (m)")
    ax.set_ylabel("side error, measured - true (mm)")
    ax.set_title(title or "Side error vs side length")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_sigma_vs_error(result, title: str | None = None):
    """Reported 1-sigma against actual |error| per quantity, log-log, with |e| = sigma and 2 sigma lines.

    Args:
        result: the study's :class:`phonenav.accuracy.StudyResult`.
        title: figure title (None: a default naming the plot).

    Returns:
        The matplotlib figure.
    """
    qs = list(result.quantities)
    fig, axes = plt.subplots(1, len(qs), figsize=(3.6 * len(qs), 3.6), squeeze=False)
    for ax, q in zip(axes[0], qs):
        unit, k = DISPLAY[q]
        e, s = np.abs(result.errors(q)) * k, result.sigma(q) * k
        ok = np.isfinite(e) & np.isfinite(s) & (s > 0)
        if ok.any():
            e = np.maximum(e[ok], 1e-6 * s[ok].max())
            ax.scatter(s[ok], e, s=12, alpha=0.7)
            lo, hi = min(s[ok].min(), e.min()), max(s[ok].max(), e.max())
            xs = np.array([lo, hi])
            ax.plot(xs, xs, "k-", lw=0.8, label="|e| = sigma")
            ax.plot(xs, 2 * xs, "k--", lw=0.8, label="|e| = 2 sigma")
            ax.set_xscale("log")
            ax.set_yscale("log")
            cov = np.mean(np.abs(result.errors(q)[ok]) <= result.sigma(q)[ok])
            ax.set_title(f"{q}: {100 * cov:.0f} % within 1 sigma", fontsize=10)
        ax.set_xlabel(f"reported sigma ({unit})")
        ax.set_ylabel(f"|error| ({unit})")
        ax.legend(fontsize=8)
    fig.suptitle(title or "Reported sigma vs actual error")
    fig.tight_layout()
    return fig


def plot_budget(budget, title: str | None = None):
    """Bar chart: RMS error of each dimension with one error source on (log scale).

    Args:
        budget: the :class:`phonenav.accuracy.BudgetResult`.
        title: figure title (None: a default naming the plot).

    Returns:
        The matplotlib figure.
    """
    qs = [q for q in budget.results[next(iter(budget.results))].quantities]
    rms = budget.rms()
    names = list(budget.results)
    fig, axes = plt.subplots(1, len(qs), figsize=(3.2 * len(qs), 4.0), squeeze=False, sharey=True)
    for ax, q in zip(axes[0], qs):
        unit, k = DISPLAY[q]
        vals = np.array([rms[s][q] * k for s in names])
        ax.barh(range(len(names)), np.where(np.isfinite(vals) & (vals > 0), vals, np.nan), color="#f58518")
        ax.set_xscale("log")
        ax.set_yticks(range(len(names)), names)
        ax.set_xlabel(f"RMS {q} error ({unit})")
        ax.invert_yaxis()
    fig.suptitle(title or "Error budget: one source at a time")
    fig.tight_layout()
    return fig


def figures(result, budget=None, title: str | None = None) -> dict:
    """The study's figures (and the budget's, if given) by file name.

    Args:
        result: the study's :class:`phonenav.accuracy.StudyResult`.
        budget: a :class:`phonenav.accuracy.BudgetResult` to plot too (None: none).
        title: title of the error histograms (None: a default).
    """
    figs = {"errors_histogram.png": plot_error_histograms(result, title),
            "error_vs_side.png": plot_error_vs_size(result),
            "sigma_vs_error.png": plot_sigma_vs_error(result)}
    if budget is not None:
        figs["budget.png"] = plot_budget(budget)
    return figs
