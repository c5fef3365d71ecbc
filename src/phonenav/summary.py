"""The printed summary of a measurement: dimensions +- 1 sigma, sides, rests, the sigma's budget,
what calibrating the phone would gain, warnings; and its numbers as an HTML fragment (a notebook's
rich display, the report's table)."""

from __future__ import annotations

import html
from typing import TYPE_CHECKING

import numpy as np

from .data import notice_lines

if TYPE_CHECKING:
    from .measure import MeasureResult

#: Short column names of the sigma budget (the terms of :data:`phonenav.uncertainty.TERMS`).
BUDGET_COLUMNS = (("filter", "filter"), ("placement", "placing"), ("scale_misalignment", "scale/mis"),
                  ("time_offset", "t-offset"), ("lever_arm", "lever arm"))


def budget_lines(budget: dict, keys) -> list[str]:
    """The sigma budget of ``keys`` (quantities or sides ``"A->B"``) as a table in mm.

    Args:
        budget: :attr:`phonenav.measure.MeasureResult.budget`.
        keys: which entries to show, in order.
    """
    keys = [k for k in keys if k in budget]
    if not keys:
        return []
    head = "".join(f"{c:>10}" for _, c in BUDGET_COLUMNS)
    lines = ["  sigma budget, mm (1 sigma; the terms add in quadrature):", f"    {'':<8}{head}{'total':>9}"]
    for k in keys:
        e = budget[k]
        lines.append(f"    {k:<8}" + "".join(f"{e.get(t, 0.0) * 1e3:10.2f}" for t, _ in BUDGET_COLUMNS)
                     + f"{e['total'] * 1e3:9.2f}")
    return lines


def _fmt_len(x, s) -> str:
    return f"{x * 1e3:9.1f} mm  +- {s * 1e3:.1f} mm"


#: (JSON key, label, display factor, unit, decimals) of the summary's quantities.
SUMMARY_ROWS = (("length_m", "length", 1e3, "mm", 1), ("width_m", "width", 1e3, "mm", 1),
                ("height_m", "height", 1e3, "mm", 1), ("area_m2", "area", 1e4, "cm^2", 1),
                ("volume_m3", "volume", 1e3, "L", 3))


def _profile_name(result) -> str:
    """The name of the sensor profile the sigmas rest on."""
    prof = getattr(result, "profile", None)
    return getattr(prof, "name", None) or str(prof)


def summary_lines(result, truth: dict | None = None) -> list[str]:
    """The printed summary of ``result`` as lines (see :meth:`phonenav.measure.MeasureResult.summary`).

    Args:
        result: the measurement.
        truth: optional true values under the JSON names (``length_m``, ...).
    """
    d = result.fit.quantities_json()
    names = result.labels
    lines = []
    if not result.reliable:
        lines.append("NOT A RELIABLE MEASUREMENT: " + "; ".join(
            n.message for n in result.warnings if n.severity == "unreliable"))
    lines.append(f"{result.source}: {result.shape.name}, {result.n_rests} rests, profile {_profile_name(result)}")
    rows = []
    for key, label, scale, unit, dec in SUMMARY_ROWS:
        v, s = d[key], d[key.replace("_m", "_sigma_m")]
        if v is None:
            continue
        if result.shape.name == "path" and label == "length":
            label = "total"
        row = f"  {label:<7}{v * scale:12.{dec}f} {unit:<5}+- {s * scale:.{dec}f} {unit}"
        if truth and truth.get(key) is not None:
            tv = truth[key]
            err = v - tv
            rel = 100 * err / tv if tv else float("nan")
            row += f"   true {tv * scale:.{dec}f}  error {err * scale:+.{dec}f} {unit} ({rel:+.2f} %)"
        rows.append(row)
    lines += rows
    lines.append("  sides:")
    for k, (s, sg) in enumerate(zip(result.sides, result.sides_sigma)):
        lines.append(f"    {names[k]}->{names[k + 1]:<3}{_fmt_len(s, sg)}")
    if result.shape.name == "path":
        lines.append("  positions (x = the phone's right at the first rest, z up):")
        for k, c in enumerate(result.corners):
            lines.append(f"    {names[k]:<3}x {c[0] * 1e3:9.1f}  y {c[1] * 1e3:9.1f}  z {c[2] * 1e3:9.1f} mm")
    budget = getattr(result, "budget", None)
    if budget:
        keys = [q for q in ("length", "width", "height") if getattr(result.fit, q, None) is not None
                and result.shape.is_cuboid] or [k for k in budget if "->" in k]
        lines += budget_lines(budget, keys)
    if np.isfinite(result.rests_s).all():
        lines.append("  rests: " + ", ".join(f"{names[k]} {a:.1f}-{b:.1f} s" for k, (a, b) in enumerate(result.rests_s)))
    lines += notice_lines(result.warnings)
    return lines


__all__ = ["BUDGET_COLUMNS", "SUMMARY_ROWS", "budget_lines", "quantity_rows", "summary_html", "summary_lines"]


def quantity_rows(m: MeasureResult, truth: dict | None) -> list[tuple[str, str, str, str]]:
    """``(quantity, "value ± sigma unit", true value, error)`` per quantity the shape has (mm, cm², litres).

    Args:
        m: the measurement.
        truth: optional true values under the JSON names (``length_m``, ...).
    """
    d = m.fit.quantities_json()
    out = []
    for key, skey, label, scale, unit, dec in (
            ("length_m", "length_sigma_m", "length", 1e3, "mm", 1), ("width_m", "width_sigma_m", "width", 1e3, "mm", 1),
            ("height_m", "height_sigma_m", "height", 1e3, "mm", 1),
            ("area_m2", "area_sigma_m2", "area", 1e4, "cm²", 1), ("volume_m3", "volume_sigma_m3", "volume", 1e3, "litres", 3)):
        if d[key] is None:
            continue
        val = f"{d[key] * scale:.{dec}f} ± {d[skey] * scale:.{dec}f} {unit}"
        tv = err = ""
        if truth and truth.get(key) is not None:
            t = truth[key]
            tv = f"{t * scale:.{dec}f} {unit}"
            err = f"{(d[key] - t) * scale:+.{dec}f} {unit} ({100 * (d[key] - t) / t:+.2f} %)"
        out.append((label, val, tv, err))
    return out


def summary_html(m: MeasureResult, truth: dict | None = None) -> str:
    """The numbers as an HTML fragment (a notebook's rich display of a :class:`MeasureResult`).

    Args:
        m: the measurement.
        truth: optional true values under the JSON names.
    """
    e = lambda x: html.escape(str(x), quote=False)  # noqa: E731
    rows = quantity_rows(m, truth)
    head = "<tr><th>quantity</th><th>measured ± 1σ</th>" + ("<th>true</th><th>error</th>" if truth else "") + "</tr>"
    body = "".join("<tr>" + "".join(f"<td>{e(c)}</td>" for c in (r if truth else r[:2])) + "</tr>" for r in rows)
    state = "" if m.reliable else "<p><b>NOT RELIABLE:</b> " + e("; ".join(
        n.message for n in m.warnings if n.severity == "unreliable")) + "</p>"
    return f"<p>{e(m.source)}: shape <b>{e(m.shape.name)}</b>, {m.n_rests} rests.</p>{state}<table>{head}{body}</table>"
