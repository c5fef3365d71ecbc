"""Figures are drawn by plots/ and written by io.figures: the written file is the figure's image."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from phonenav.io.figures import save_figure, save_figures  # noqa: E402


def _figure(dpi=None):
    fig, ax = plt.subplots(figsize=(2, 1), **({} if dpi is None else {"dpi": dpi}))
    ax.plot([0, 1], [0, 1])
    return fig


def _png_size(path):
    head = open(path, "rb").read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def test_save_figure_writes_at_the_dpi_asked_or_the_figures_own_and_closes_it(tmp_path):
    fig = _figure()
    path = save_figure(fig, tmp_path / "sub" / "a.png", dpi=50)
    assert _png_size(path) == (100, 50)  # 2 x 1 inch at 50 dpi
    assert not plt.fignum_exists(fig.number)
    assert _png_size(save_figure(_figure(dpi=30), tmp_path / "b.png", dpi=None)) == (60, 30)


def test_save_figures_skips_nothing_drawn_and_leaves_no_temporary_file(tmp_path):
    paths = save_figures(tmp_path, {"one.png": _figure(), "none.png": None, "two.png": _figure()}, dpi=20)
    assert [p.rsplit("/", 1)[1] for p in paths] == ["one.png", "two.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["one.png", "two.png"]
