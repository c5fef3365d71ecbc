"""Statistics of a study's runs: error statistics, the :class:`StudyResult` and its printed table.

Errors are measured minus true: ``e = m - x`` (length, width, height in m, area m^2, volume m^3;
relative errors ``e / x``). Statistics per quantity (:func:`error_stats`): median and 95th
percentile of ``|e|``, RMS ``sqrt(mean(e^2))``, mean (bias), and the sigma coverage
``mean(|e| <= k sigma)`` for k = 1, 2 (0.683 and 0.954 for honest Gaussian sigmas).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..io.profile import jsonable as _jsonable
from ..shapes import SHAPES

#: Measured quantities per shape (attributes of :class:`~phonenav.measure.MeasureResult`).
QUANTITIES = {name: shape.quantities for name, shape in SHAPES.items() if shape.is_cuboid}
#: Display unit and factor from SI for each quantity.
DISPLAY = {"length": ("mm", 1e3), "width": ("mm", 1e3), "height": ("mm", 1e3), "sides": ("mm", 1e3),
           "area": ("cm2", 1e4), "volume": ("cm3", 1e6)}
SIDES = ("length", "width", "height")


# ---------------------------------------------------------------------------------------------
# statistics


def error_stats(errors, sigmas=None) -> dict:
    """Statistics of an error sample (NaNs dropped): ``n``, ``median_abs``, ``p95_abs``, ``rms``,
    ``mean``, ``max_abs`` and, with ``sigmas``, ``coverage_1sigma`` = mean(|e| <= sigma) and
    ``coverage_2sigma`` = mean(|e| <= 2 sigma).

    Args:
        errors: (N,) estimate minus truth, SI (m, m^2 or m^3).
        sigmas: (N,) the estimates' 1-sigma, same unit (None: no coverage).
    """
    e = np.asarray(errors, float).reshape(-1)
    s = None if sigmas is None else np.asarray(sigmas, float).reshape(-1)
    keep = np.isfinite(e) if s is None else np.isfinite(e) & np.isfinite(s)
    e = e[keep]
    out = {"n": int(e.size)}
    if e.size == 0:
        nan = float("nan")
        out.update(median_abs=nan, p95_abs=nan, rms=nan, mean=nan, max_abs=nan)
        if s is not None:
            out.update(coverage_1sigma=nan, coverage_2sigma=nan)
        return out
    a = np.abs(e)
    out.update(median_abs=float(np.median(a)), p95_abs=float(np.percentile(a, 95)),
               rms=float(np.sqrt(np.mean(e**2))), mean=float(np.mean(e)), max_abs=float(a.max()))
    if s is not None:
        s = s[keep]
        out.update(coverage_1sigma=float(np.mean(a <= s)), coverage_2sigma=float(np.mean(a <= 2 * s)))
    return out


@dataclass
class StudyResult:
    """The runs of one study (records of :func:`simulate_run` / :func:`measure_run`, in index order).

    Attributes:
        config: the study (None in known-geometry mode).
        runs: the per-run records, in index order.
        shape: "box" or "rectangle" (default ``config.shape``, else "box").
        mode: "simulation" or "known_geometry".
        names: recording names (known-geometry mode), else None.
    """

    config: StudyConfig | None
    runs: list
    shape: str = ""
    mode: str = "simulation"
    names: list | None = None  # recording names (known-geometry mode)

    def __post_init__(self):
        if not self.shape:
            self.shape = self.config.shape if self.config is not None else "box"

    @property
    def quantities(self) -> tuple:
        return QUANTITIES[self.shape]

    @property
    def ok(self) -> np.ndarray:
        return np.array([bool(r["ok"]) for r in self.runs])

    def _col(self, key: str, q: str) -> np.ndarray:
        return np.array([r[key][q] for r in self.runs], float)

    def truth(self, q: str) -> np.ndarray:
        if q == "sides":
            return np.concatenate([self.truth(s) for s in SIDES if s in self.quantities])
        return self._col("truth", q)

    def value(self, q: str) -> np.ndarray:
        if q == "sides":
            return np.concatenate([self.value(s) for s in SIDES if s in self.quantities])
        return np.where(self.ok, self._col("value", q), np.nan)

    def sigma(self, q: str) -> np.ndarray:
        if q == "sides":
            return np.concatenate([self.sigma(s) for s in SIDES if s in self.quantities])
        return np.where(self.ok, self._col("sigma", q), np.nan)

    def errors(self, q: str, relative: bool = False) -> np.ndarray:
        """Measured minus true of quantity ``q`` (``"sides"``: all sides pooled); NaN for failed runs."""
        e = self.value(q) - self.truth(q)
        return e / self.truth(q) if relative else e

    def stats(self, q: str, relative: bool = False) -> dict:
        s = self.sigma(q)
        return error_stats(self.errors(q, relative), s / self.truth(q) if relative else s)

    def rest_counts(self) -> dict:
        r = self.runs
        return {"true": int(sum(x["n_true"] for x in r)), "detected": int(sum(x["n_detected"] for x in r)),
                "missed": int(sum(x["missed"] for x in r)), "invented": int(sum(x["invented"] for x in r)),
                "runs_with_wrong_count": int(sum(x["n_detected"] != x["n_true"] for x in r)),
                "from_count_only": self.mode != "simulation"}

    def table_rows(self) -> list:
        """``(name, unit, factor, stats)`` rows of the accuracy table."""
        rows = []
        qs = [q for q in self.quantities if q in SIDES] + ["sides"] + [q for q in self.quantities if q not in SIDES]
        for q in qs:
            unit, k = DISPLAY[q]
            rows.append((q if q != "sides" else "all sides", unit, k, self.stats(q)))
        for q in ("area", "volume"):
            if q in self.quantities:
                rows.append((q, "%", 100.0, self.stats(q, relative=True)))
        return rows

    def summary(self) -> dict:
        st = {q: self.stats(q) for q in self.quantities + ("sides",)}
        rel = {q: self.stats(q, relative=True) for q in self.quantities}
        fails = [{"index": r.get("index", k), "name": (self.names[k] if self.names else None), "error": r["error"]}
                 for k, r in enumerate(self.runs) if not r["ok"]]
        return {"mode": self.mode, "shape": self.shape, "n_runs": len(self.runs),
                "n_measured": int(self.ok.sum()), "n_failed": len(fails), "failures": fails,
                "n_refused": int(sum(bool(r.get("refused", False)) for r in self.runs)),
                "rests": self.rest_counts(), "stats": st, "relative_stats": rel,
                "units": {"length": "m", "width": "m", "height": "m", "sides": "m", "area": "m^2",
                          "volume": "m^3", "relative": "1"}}

    def to_json_dict(self, with_runs: bool = True) -> dict:
        d = self.summary()
        d["config"] = None if self.config is None else self.config.to_json_dict()
        if self.names is not None:
            d["recordings"] = list(self.names)
        if with_runs:
            d["runs"] = self.runs
        return _jsonable(d)

    def format_table(self, title: str | None = None) -> str:
        return format_table(self, title)


def _fmt(x, k=1.0, digits=3):
    if x is None or not math.isfinite(x):
        return "-"
    return f"{x * k:.{digits}g}"


def format_table(result: StudyResult, title: str | None = None) -> str:
    """The accuracy table: per quantity median |e|, p95 |e|, RMS, mean and sigma coverage.

    Args:
        result: the study's runs.
        title: first line of the table (None or empty: no title line).
    """
    lines = []
    if title:
        lines.append(title)
    s = result.summary()
    refused = f" ({s['n_refused']} refused by the reader)" if s["n_refused"] else ""
    lines.append(f"{s['n_runs']} runs, {s['n_measured']} measured, {s['n_failed']} failed{refused}")
    hdr = f"{'quantity':<10} {'unit':<4} {'median|e|':>9} {'p95|e|':>8} {'RMS':>8} {'mean':>8} {'|e|<=1s':>8} {'|e|<=2s':>8}"
    lines.append(hdr)
    lines.append("-" * len(hdr))
    for name, unit, k, st in result.table_rows():
        lines.append(f"{name:<10} {unit:<4} {_fmt(st['median_abs'], k):>9} {_fmt(st['p95_abs'], k):>8} "
                     f"{_fmt(st['rms'], k):>8} {_fmt(st['mean'], k):>8} "
                     f"{_fmt(st.get('coverage_1sigma'), 1, 2):>8} {_fmt(st.get('coverage_2sigma'), 1, 2):>8}")
    r = s["rests"]
    how = " (from the rest count)" if r["from_count_only"] else ""
    lines.append(f"rests: {r['true']} true, {r['detected']} detected, {r['missed']} missed, "
                 f"{r['invented']} invented{how}; {r['runs_with_wrong_count']} run(s) with a wrong rest count")
    lines.append("e = measured - true; coverage = fraction of runs with |e| <= 1 (2) reported sigma "
                 "(0.68 and 0.95 for honest sigmas)")
    if s["failures"]:
        for f in s["failures"][:5]:
            who = f["name"] or f"run {f['index']}"
            lines.append(f"  failed: {who}: {f['error']}")
        if len(s["failures"]) > 5:
            lines.append(f"  ... and {len(s['failures']) - 5} more")
    return "\n".join(lines)
