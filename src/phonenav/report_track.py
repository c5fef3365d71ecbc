"""The report of a tracked walk or path: the figures of :mod:`phonenav.plots.track` and an
``index.html`` with the numbers, the stances, the innovation monitoring and the notices.

The page is self-contained (inline CSS, images by relative path), like the measurement report.
"""

from __future__ import annotations

import html
import os

import numpy as np

from .track import CLOSURE_SIGMA


def _e(x) -> str:
    return html.escape(str(x), quote=False)


def render_html(res, figures: list[tuple[str, str]], title: str = "phonenav track") -> str:
    """The index page of a :class:`~phonenav.track.TrackResult`.

    Args:
        res: the result.
        figures: ``[(file name, caption)]`` relative to the page.
        title: the page title.
    """
    d = res.final_displacement
    k, far = res.farthest
    rows = [("distance walked", f"{res.distance_m:.2f} m"),
            ("end minus start, horizontal", f"{np.hypot(d[0], d[1]):.3f} m ± {res.closure_sigma:.3f} m (RMS σ)"),
            ("end minus start, x y z", f"{d[0]:+.3f}, {d[1]:+.3f}, {d[2]:+.3f} m ± "
                                       + ", ".join(f"{s:.3f}" for s in np.sqrt(np.diag(res.final_cov))) + " m"),
            ("farthest point from the start", f"{far:.2f} m at {res.t[k]:.1f} s"),
            ("duration", f"{res.duration_s:.1f} s"),
            ("stances / ZUPT windows", f"{len(res.rests)} / {len(res.zupts)}"),
            ("stance velocity σ₀", f"{res.zupt_sigma * 100:.2f} cm/s"),
            ("level-floor aid", "on (the height is an assumption)" if res.level_floor else "off (height measured)")]
    table = "".join(f"<tr><td>{_e(a)}</td><td>{_e(b)}</td></tr>" for a, b in rows)
    mon = ""
    if res.monitor is not None:
        m = res.monitor.to_json_dict()
        mon = "<h2>Innovation monitoring</h2><table>" + "".join(
            f"<tr><td>{_e(a)}</td><td>{_e(b)}</td></tr>" for a, b in m.items()) + "</table>"
    t0 = res.t0_abs
    stances = "".join(f"<tr><td>{j}</td><td>{s.t_start - t0:.2f} – {s.t_end - t0:.2f} s</td>"
                      f"<td>{', '.join(f'{c:+.2f}' for c in res.p[(s.i_start + s.i_end - 1) // 2])}</td></tr>"
                      for j, s in enumerate(res.rests))
    warn = "".join(f"<li>{_e(w.message)} <code>{_e(w.code)}</code></li>" for w in res.warnings) or "<li>none</li>"
    state = "" if res.reliable else "<p class=\"bad\"><b>Not reliable:</b> " + _e("; ".join(
        n.message for n in res.warnings if n.severity == "unreliable")) + "</p>"
    figs = "".join(f'<figure><img src="{html.escape(n)}" alt="{html.escape(c)}"><figcaption>{_e(c)}</figcaption></figure>'
                   for n, c in figures)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{_e(title)}</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1150px; color: #222; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1.5em; }}
td, th {{ border: 1px solid #ccc; padding: 0.3em 0.8em; text-align: left; }}
th {{ background: #eef3f8; }}
figure {{ margin: 1.5em 0; }} img {{ max-width: 100%; border: 1px solid #ddd; }}
figcaption {{ color: #555; font-size: 0.9em; }}
.warn li {{ color: #8a5300; }}
.bad {{ color: #a00; }}
</style></head><body>
<h1>{_e(title)}</h1>
{state}<p>Mount <b>{_e(res.mount)}</b>. Axes: x = the sensor's right at the first rest, z up (no magnetometer:
not east/north). The horizontal σ: {_e(CLOSURE_SIGMA)}.</p>
<table>{table}</table>
{mon}
<h2>Notices</h2><ul class="warn">{warn}</ul>
<h2>Figures</h2>{figs}
<h2>Stances</h2><table><tr><th>#</th><th>time</th><th>position x, y, z [m]</th></tr>{stances}</table>
</body></html>
"""


def write_report(out_dir: str, res, title: str = "phonenav track") -> str:
    """Write the figures and ``index.html`` into ``out_dir``; returns the index path.

    Args:
        out_dir: the folder (made if missing).
        res: a :class:`~phonenav.track.TrackResult`.
        title: the page title.
    """
    from .io.figures import save_figures
    from .io.outputs import write_text
    from .plots.track import CAPTIONS, figures as track_figures

    paths = save_figures(out_dir, track_figures(res), tight=True)
    figures = [(os.path.basename(p), CAPTIONS.get(os.path.splitext(os.path.basename(p))[0], "")) for p in paths]
    index = os.path.join(out_dir, "index.html")
    write_text(index, render_html(res, figures, title))
    return index


__all__ = ["render_html", "write_report"]
