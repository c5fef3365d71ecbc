"""What every figure module shares: shading rest intervals."""

from __future__ import annotations

import numpy as np

REST_COLOR = "#cfe8cf"


def shade_rests(ax, intervals, color: str = REST_COLOR, label: str | None = "rest"):
    """Shade ``[t_start, t_end]`` intervals (s) on a time axis; the first one is labelled.

    Args:
        ax: matplotlib Axes.
        intervals: (K, 2) intervals, s, or None.
        color: fill colour.
        label: legend label of the first interval, or None.
    """
    for k, (a, b) in enumerate(np.asarray(intervals if intervals is not None else [], float).reshape(-1, 2)):
        ax.axvspan(a, b, color=color, lw=0, zorder=0, label=label if k == 0 else None)
