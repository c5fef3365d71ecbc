"""Figures to files: the figure modules (:mod:`phonenav.plots`) return matplotlib Figures and never
write; this saves them, each atomically (:func:`~phonenav.io.outputs.atomic_file`), and closes them
(pyplot keeps every figure it made until it is closed)."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from typing import Any

from .outputs import atomic_file


def save_figure(fig: Any, path: str | os.PathLike, dpi: int | None = 120, tight: bool = False, close: bool = True) -> str:
    """Write ``fig`` to ``path`` (its folder made; the format from the extension); returns the path.

    Args:
        fig: a matplotlib Figure.
        path: the image file (``.png``, ``.svg``, ``.pdf``).
        dpi: resolution, dots per inch (None: the figure's own, as its module made it).
        tight: crop to the drawn area (``bbox_inches="tight"``).
        close: close the figure once written.
    """
    path = os.fspath(path)
    fmt = os.path.splitext(path)[1].lstrip(".").lower() or "png"
    with atomic_file(path, "wb") as fh:
        fig.savefig(fh, format=fmt, dpi="figure" if dpi is None else dpi, **({"bbox_inches": "tight"} if tight else {}))
    if close:
        import matplotlib.pyplot as plt  # noqa: PLC0415 - only to release the figure pyplot holds

        plt.close(fig)
    return path


def save_figures(folder: str | os.PathLike, figures: Mapping[str, Any] | Iterable[tuple[str, Any]],
                 dpi: int | None = 120, tight: bool = False) -> list[str]:
    """Write each ``(file name, Figure)`` into ``folder`` (made if missing); returns the paths in order.
    A ``None`` figure (one that had nothing to draw) is skipped.

    Args:
        folder: the output folder.
        figures: file name -> Figure, or ``(file name, Figure)`` pairs.
        dpi: resolution, dots per inch (None: each figure's own).
        tight: crop each to its drawn area.
    """
    items = figures.items() if isinstance(figures, Mapping) else figures
    return [save_figure(fig, os.path.join(os.fspath(folder), name), dpi=dpi, tight=tight)
            for name, fig in items if fig is not None]
