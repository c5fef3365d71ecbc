"""A measurement report: PNG figures and an ``index.html`` that shows them with the numbers.

The page is self-contained (inline CSS, images by relative path), so the folder can be zipped,
moved or opened from disk.
"""

from __future__ import annotations

import html
import os

import numpy as np

from .measure import FRAME, MeasureResult
from .summary import quantity_rows, summary_html  # noqa: F401 - summary_html: the page's fragment, re-exported


def figures(m: MeasureResult) -> list[tuple[str, str, object]]:
    """The measurement's figures: ``[(file name, caption, Figure)]``.

    Args:
        m: the measurement; without a solution (built from corners) only the corners are drawn.
    """
    from .plots import measure as pm

    sol, imu = m.solution, m.recording
    rests = m.rests_s if np.isfinite(m.rests_s).all() else None
    figs: list[tuple[str, str, object]] = []

    def save(fig, name, caption):
        figs.append((name, caption, fig))

    t0 = float(imu.t[0]) if imu is not None else 0.0
    if sol is not None:
        t = np.asarray(sol.t, float) - t0
        save(pm.plot_path(sol.p, m.corners, m.sides, m.sides_sigma, m.shape.name, m.fitted_corners),
             "path.png", "Smoothed path seen from above and in 3-D, with the corners (rests) and each side ± 1σ.")
        save(pm.plot_velocity(t, sol.v, rests, sol.std_v),
             "velocity.png", "Smoothed velocity with ± 1σ; rests shaded.")
        save(pm.plot_biases(t, sol.ba, sol.bg, sol.std_ba, sol.std_bg),
             "biases.png", "Accelerometer and gyro bias estimates (smoothed) with ± 1σ.")
        if np.size(sol.zupt_innovations):
            save(pm.plot_zupt(np.asarray(sol.zupt_t, float) - t0, sol.zupt_innovations, sol.zupt_std),
                 "zupt.png", "Zero-velocity innovations and their predicted ± 2σ: most points inside means a consistent filter.")
    else:
        save(pm.plot_path(m.corners, m.corners, m.sides, m.sides_sigma, m.shape.name, m.fitted_corners),
             "path.png", "Corners and sides ± 1σ.")
    if imu is not None:
        save(pm.plot_raw(imu.t - t0, imu.accel, imu.gyro, rests), "raw.png",
             "Raw accelerometer and gyroscope readings (body axes); rests shaded.")
    return figs


def render_html(m: MeasureResult, figures: list[tuple[str, str]], title: str = "phonenav measurement",
                truth: dict | None = None) -> str:
    """The index page: numbers (and truth, if given), sides, rests, warnings, figures.

    Args:
        m: the measurement.
        figures: ``[(file name, caption)]`` relative to the page.
        title: the page title.
        truth: optional true values under the JSON names.
    """

    def e(x):
        return html.escape(str(x), quote=False)

    ea = html.escape
    rows = quantity_rows(m, truth)
    head = "<tr><th>quantity</th><th>measured ± 1σ</th>" + ("<th>true</th><th>error</th>" if truth else "") + "</tr>"
    body = "".join("<tr>" + "".join(f"<td>{e(c)}</td>" for c in (r if truth else r[:2])) + "</tr>" for r in rows)
    names = m.labels
    sides = "".join(f"<tr><td>{e(names[k])} → {e(names[k + 1])}</td><td>{s * 1e3:.1f} ± {sg * 1e3:.1f} mm</td></tr>"
                    for k, (s, sg) in enumerate(zip(m.sides, m.sides_sigma)))
    rests = "".join(f"<tr><td>{e(names[k])}</td><td>{a:.2f} – {b:.2f} s</td>"
                    f"<td>{', '.join(f'{c * 100 + 0.0:.1f}'.replace('-0.0', '0.0') for c in m.corners[k])}</td></tr>"
                    for k, (a, b) in enumerate(m.rests_s))
    warn = "".join(f"<li>{e(w.message)} <code>{e(w.code)}</code></li>" for w in m.warnings) or "<li>none</li>"
    state = "" if m.reliable else "<p class=\"bad\"><b>Not a reliable measurement:</b> " + e("; ".join(
        n.message for n in m.warnings if n.severity == "unreliable")) + "</p>"
    figs = "".join(f'<figure><img src="{ea(name)}" alt="{ea(cap)}"><figcaption>{e(cap)}</figcaption></figure>'
                   for name, cap in figures)
    fit = ""
    if m.chi2 is not None:
        fit = f"<p>Shape fit: χ² = {m.chi2:.1f} for {m.dof} degrees of freedom.</p>"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{e(title)}</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1150px; color: #222; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1.5em; }}
td, th {{ border: 1px solid #ccc; padding: 0.3em 0.8em; text-align: left; }}
th {{ background: #eef3f8; }}
.big td:nth-child(2) {{ font-weight: bold; font-size: 1.15em; }}
figure {{ margin: 1.5em 0; }} img {{ max-width: 100%; border: 1px solid #ddd; }}
figcaption {{ color: #555; font-size: 0.9em; }}
.warn li {{ color: #8a5300; }}
.bad {{ color: #a00; }}
</style></head><body>
<h1>{e(title)}</h1>
{state}<p>Shape <b>{e(m.shape.name)}</b>, {m.n_rests} rests. Uncertainties are 1σ from the joint covariance of the corners.
Axes: {e(FRAME)}.</p>
<table class="big">{head}{body}</table>
{fit}
<h2>Sides</h2><table><tr><th>side</th><th>length ± 1σ</th></tr>{sides}</table>
<h2>Rests</h2><table><tr><th>corner</th><th>time</th><th>position x, y, z [cm]</th></tr>{rests}</table>
<h2>Warnings</h2><ul class="warn">{warn}</ul>
<h2>Figures</h2>{figs}
</body></html>
"""


def write_report(out_dir: str, m: MeasureResult, title: str = "phonenav measurement", truth: dict | None = None) -> str:
    """Write the figures and ``index.html`` into ``out_dir``; returns the index path.

    Args:
        out_dir: the folder (made if missing).
        m: the measurement.
        title: the page title.
        truth: optional true values under the JSON names (``length_m``, ...).
    """
    from .io.figures import save_figure
    from .io.outputs import write_text

    shown = []
    for name, caption, fig in figures(m):
        save_figure(fig, os.path.join(out_dir, name), dpi=90)
        shown.append((name, caption))
    index = os.path.join(out_dir, "index.html")
    write_text(index, render_html(m, shown, title, truth))
    return index
