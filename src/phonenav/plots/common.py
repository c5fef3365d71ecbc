"""What every figure module shares: saving a figure and shading rest intervals."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

REST_COLOR = "#cfe8cf"


def save(fig, path, dpi: int = 120):
    """Save ``fig`` to ``path`` (folders made) when ``path`` is given; return ``fig``."""
    if path is not None:
        os.makedirs(os.path.dirname(os.fspath(path)) or ".", exist_ok=True)
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return fig


def shade_rests(ax, intervals, color: str = REST_COLOR, label: str | None = "rest"):
    """Shade ``[t_start, t_end]`` intervals (s) on a time axis; the first one is labelled."""
    for k, (a, b) in enumerate(np.asarray(intervals if intervals is not None else [], float).reshape(-1, 2)):
        ax.axvspan(a, b, color=color, lw=0, zorder=0, label=label if k == 0 else None)
