"""The report of a characterisation: an ``index.html`` over the figures of
:mod:`phonenav.plots.characterize`, with the numbers in datasheet units, the printed summary and
the notices.

The page is self-contained (inline CSS, images by relative path), like the measurement report.
The caller writes the figures and the page (:func:`render_html` returns its text; no file I/O here).
"""

from __future__ import annotations

import html

#: The figures' captions, by file name.
CAPTIONS = {
    "allan.png": "Allan deviation per axis with its confidence band and the fitted noise terms "
                 "(dashed: the record as it is, where cleaning changed it)",
    "psd.png": "power spectral density per axis, with the white-noise level of the fit",
    "histograms.png": "distribution of the samples about their mean, against a Gaussian of the same std",
    "integrated_spread.png": "spread of velocity and angle integrated over windows, against the noise model's prediction",
    "temperature.png": "bias against temperature",
}

#: Rows of the numbers table: datasheet key -> label with its unit.
ROWS = (
    ("accel_bias_mg", "accelerometer bias (mg)"),
    ("accel_bias_se_mg", "  its standard error (mg)"),
    ("accel_noise_density_ug_rthz", "accelerometer noise density (µg/√Hz)"),
    ("accel_vrw_mps_rth", "  velocity random walk (m/s/√h)"),
    ("accel_bias_instability_ug", "accelerometer bias instability (µg)"),
    ("accel_rrw_mps2_rth", "accelerometer rate random walk (m/s²/√h)"),
    ("gyro_bias_dph", "gyro bias (deg/h)"),
    ("gyro_bias_se_dph", "  its standard error (deg/h)"),
    ("gyro_noise_density_dps_rthz", "gyro noise density (deg/s/√Hz)"),
    ("gyro_arw_deg_rth", "  angle random walk (deg/√h)"),
    ("gyro_bias_instability_dph", "gyro bias instability (deg/h)"),
    ("gyro_rrw_dph_rth", "gyro rate random walk (deg/h/√h)"),
)


def _e(x) -> str:
    return html.escape(str(x), quote=False)


def _cell(v) -> str:
    return "not seen" if v is None else f"{v:.4g}"


def render_html(char, figures: list[str], summary: str, title: str = "phonenav characterize") -> str:
    """The index page of a :class:`~phonenav.characterize.Characterization`.

    Args:
        char: the result.
        figures: the figure file names, relative to the page.
        summary: the printed summary (shown as it is).
        title: the page title.
    """
    ds = char.datasheet()
    rows = "".join(f"<tr><td>{_e(label)}</td>"
                   + ("".join(f"<td>{_cell(v)}</td>" for v in ds[key]) if ds.get(key) is not None
                      else "<td colspan=3>not measured</td>") + "</tr>"
                   for key, label in ROWS)
    warn = "".join(f"<li>{_e(getattr(n, 'message', n))} <code>{_e(getattr(n, 'code', ''))}</code></li>"
                   for n in char.warnings) or "<li>none</li>"
    notes = "".join(f"<li>{_e(n)}</li>" for n in char.notes)
    figs = "".join(f'<figure><img src="{html.escape(n)}" alt="{html.escape(CAPTIONS.get(n, n))}">'
                   f"<figcaption>{_e(CAPTIONS.get(n, n))}</figcaption></figure>" for n in figures)
    gyro = f", gyro read from {_e(char.gyro_file)} ({_e(char.gyro_kind)})" if char.gyro_file else ""
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{_e(title)}</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1150px; color: #222; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1.5em; }}
td, th {{ border: 1px solid #ccc; padding: 0.3em 0.8em; text-align: left; }}
td + td {{ text-align: right; font-variant-numeric: tabular-nums; }}
th {{ background: #eef3f8; }}
figure {{ margin: 1.5em 0; }} img {{ max-width: 100%; border: 1px solid #ddd; }}
figcaption {{ color: #555; font-size: 0.9em; }}
pre {{ background: #f6f6f6; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }}
.warn li {{ color: #8a5300; }}
</style></head><body>
<h1>{_e(title)}</h1>
<p>{char.duration_s:.0f} s at {char.rate_hz:.1f} Hz, {char.n_samples} samples, gravity on {_e(char.gravity_axis)}{gyro}.
Spikes, bias steps and bumps found were left out of the estimates (the summary's rows "as recorded" keep them).</p>
<h2>Numbers (datasheet units)</h2>
<table><tr><th></th><th>x</th><th>y</th><th>z</th></tr>{rows}</table>
<h2>Notices</h2><ul class="warn">{warn}</ul>
{f"<h2>Notes</h2><ul>{notes}</ul>" if notes else ""}
<h2>Figures</h2>{figs}
<h2>Summary as printed</h2><pre>{_e(summary)}</pre>
</body></html>
"""


__all__ = ["render_html", "CAPTIONS", "ROWS"]
