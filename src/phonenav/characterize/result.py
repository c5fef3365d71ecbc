"""The result of a static characterisation: per-sensor statistics, what was left out, the JSON
(keys carry their units: ``_mps2`` m/s^2, ``_radps`` rad/s, ``_s``, ``_rthz`` per sqrt(Hz)),
datasheet units, and the sensor profile."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..data import ImuData, Notice
from ..jsonout import JsonOutput
from ..sensors import SensorProfile
from ..units import G0
from .temperature import TemperatureFit

DEG = 180.0 / math.pi
"""deg per rad (display factor)."""
AXES = "xyz"
UNIT_KEY = {"accel": "mps2", "gyro": "radps"}
"""JSON unit suffix of each sensor's signal (m/s^2, rad/s)."""
RRW_KEY = {"accel": "mps3", "gyro": "radps2"}
"""JSON unit suffix of each sensor's rate random walk density, before ``_rthz``."""


@dataclass
class Piece:
    """One stretch of constant level between bias steps (disturbances cut out of it).

    Attributes:
        t_start_s, t_end_s: its first and last sample, s from the start of the analysed record.
        n_samples: samples used.
        mean: (3,) mean, units of the signal.
        mean_se: (3,) its standard error.
    """

    t_start_s: float
    t_end_s: float
    n_samples: int
    mean: np.ndarray
    mean_se: np.ndarray


@dataclass
class SensorStats:
    """Per-axis results for one sensor (SI): mean, bias (mean minus nominal gravity for the accel),
    its standard error, std, Allan deviation and fitted noise terms, pooled over the pieces.

    Attributes:
        mean: (3,) mean (sample-weighted over the pieces).
        bias: (3,) bias (accel: mean minus nominal gravity).
        bias_se: (3,) its standard error.
        std: (3,) sample std (pooled within the pieces).
        allan: per axis :class:`AllanResult`.
        fits: per axis :class:`NoiseFit`.
        pieces: the :class:`Piece` s (one when nothing was split).
    """

    mean: np.ndarray
    bias: np.ndarray
    bias_se: np.ndarray
    std: np.ndarray
    allan: list
    fits: list
    pieces: list = field(default_factory=list)

    def arr(self, attr: str) -> list:
        return [getattr(f, attr) for f in self.fits]

    def rrw(self):
        """(3,) rate random walk K per axis, or None where any axis shows none."""
        k = self.arr("rrw")
        return None if any(v is None for v in k) else [float(v) for v in k]


@dataclass
class CleaningSummary:
    """What was replaced or left out of one sensor's record.

    Attributes:
        spike_samples: spike samples replaced by the running median.
        steps: ``[(t_s, (3,) size)]`` located bias steps: time from the start of the analysed
            record, s, and size in the signal's units.
        left_out_s: time left out (step guards, disturbances, pieces too short), s.
        labels: (N,) piece of each sample of the analysed record, -1 left out.
    """

    spike_samples: int
    steps: list
    left_out_s: float
    labels: np.ndarray = field(repr=False)

    @property
    def changed(self) -> bool:
        return bool(self.spike_samples or self.steps or self.left_out_s > 0)

    def describe(self) -> str:
        """In words, e.g. '3 spike samples replaced, split at 1 bias step, 2 s left out' ('' if nothing)."""
        out = []
        if self.spike_samples:
            out.append(f"{self.spike_samples} spike sample(s) replaced")
        if self.steps:
            out.append(f"split at {len(self.steps)} bias step(s)")
        if self.left_out_s > 0:
            out.append(f"{self.left_out_s:.1f} s left out")
        return ", ".join(out)


def _fit_dict(f, sensor: str) -> dict:
    u, k = UNIT_KEY[sensor], RRW_KEY[sensor]
    return {
        f"noise_density_{u}_rthz": f.white, f"noise_density_sigma_{u}_rthz": f.white_sigma,
        "white_taus_s": list(f.white_taus), f"bias_instability_{u}": f.bias_instability,
        "bias_instability_tau_s": f.bi_tau, "bias_instability_upper_bound": f.bi_upper_bound,
        f"rate_random_walk_{k}_rthz": f.rrw, "rate_random_walk_taus_s": None if f.rrw_taus is None else list(f.rrw_taus),
        f"gauss_markov_sigma_{u}": f.gm_sigma, "gauss_markov_tau_s": f.gm_tau,
        f"gauss_markov_rate_random_walk_{k}_rthz": f.rrw_model,
        "messages": [m.to_dict() if isinstance(m, Notice) else m for m in f.messages],
    }


def _allan_dict(al, sensor: str) -> dict:
    u = UNIT_KEY[sensor]
    return {"tau_s": al.tau.tolist(), f"adev_{u}": al.adev.tolist(), f"lo_{u}": al.lo.tolist(),
            f"hi_{u}": al.hi.tolist(), "n": al.n.tolist(), "edf": al.edf.tolist()}


def _headline(s: SensorStats, sensor: str) -> dict:
    u, k = UNIT_KEY[sensor], RRW_KEY[sensor]
    return {
        f"bias_{u}": s.bias.tolist(),
        f"noise_density_{u}_rthz": [float(v) for v in s.arr("white")],
        f"bias_instability_{u}": [float(v) for v in s.arr("bias_instability")],
        f"rate_random_walk_{k}_rthz": s.rrw(),
    }


@dataclass(repr=False)
class Characterization(JsonOutput):
    """Result of :func:`~phonenav.characterize.characterize`.

    Attributes:
        duration_s: record length analysed, s.
        rate_hz: sample rate, Hz.
        n_samples: samples analysed.
        gravity_axis: the axis gravity lies on, e.g. '+z'.
        accel, gyro: :class:`SensorStats` (after cleaning).
        temperature: :class:`TemperatureFit` or None.
        warnings: :class:`~phonenav.data.Notice` s (what the reader did, spikes, steps, short record, fits not made).
        notes: plain-language notes.
        temperature_compensation: ``{'accel': (3,), 'gyro': (3,)}`` per-K terms removed before the Allan analysis, or None.
        cleaning: ``{'accel': CleaningSummary, 'gyro': ...}``, or None when not cleaned.
        before_cleaning: ``{'accel': SensorStats, 'gyro': ...}`` of the record as it is (spikes,
            steps and disturbances left in), or None when cleaning changed nothing.
        gyro_file, gyro_kind: the gyro file read and 'raw' / 'calibrated' (None when the format does not tell).
        show_raw_above: the figures before cleaning are shown where they differ by more than this fraction.
        analysed: the record analysed (ends trimmed, spikes replaced), for figures and the integrated spread.
    """

    duration_s: float
    rate_hz: float
    n_samples: int
    gravity_axis: str
    accel: SensorStats
    gyro: SensorStats
    temperature: TemperatureFit | None
    warnings: list
    notes: list
    temperature_compensation: dict | None = None
    cleaning: dict | None = None
    before_cleaning: dict | None = None
    gyro_file: str | None = None
    gyro_kind: str | None = None
    show_raw_above: float = 0.10
    analysed: ImuData | None = field(default=None, repr=False)

    def _rrw(self, s: SensorStats):
        return s.rrw()

    def raw_differs(self, sensor: str, attr: str) -> bool:
        """True when the figure ``attr`` (a :class:`NoiseFit` field, or 'std' / 'bias') before cleaning
        differs from the cleaned one by more than ``show_raw_above`` on some axis (bias: by more
        than 3 standard errors and that fraction)."""
        if self.before_cleaning is None:
            return False
        new, old = getattr(self, sensor), self.before_cleaning[sensor]
        if attr in ("std", "bias"):
            a, b = np.asarray(getattr(new, attr), float), np.asarray(getattr(old, attr), float)
        else:
            a, b = np.array(new.arr(attr), float), np.array(old.arr(attr), float)
        if attr == "bias":
            return bool(np.any((np.abs(a - b) > 3 * new.bias_se) & (np.abs(a - b) > self.show_raw_above * np.abs(a))))
        with np.errstate(divide="ignore", invalid="ignore"):
            return bool(np.any(np.abs(b / a - 1) > self.show_raw_above))

    def to_json_dict(self) -> dict:
        """The ``--json`` output (SI; every key carries its unit)."""
        a, w = _headline(self.accel, "accel"), _headline(self.gyro, "gyro")
        out = {"duration_s": float(self.duration_s), "rate_hz": float(self.rate_hz),
               "gyro_file": self.gyro_file, "gyro_kind": self.gyro_kind}
        for (ka, va), (kw, vw) in zip(a.items(), w.items()):  # accel and gyro side by side, term by term
            out[f"accel_{ka}"], out[f"gyro_{kw}"] = va, vw
        out["cleaning"] = None if self.cleaning is None else {s: self._cleaning_dict(s) for s in ("accel", "gyro")}
        out["before_cleaning"] = None if self.before_cleaning is None else {
            f"{s}_{k}": v for s in ("accel", "gyro") for k, v in _headline(self.before_cleaning[s], s).items()}
        out["temperature"] = None if self.temperature is None else self.temperature.to_json_dict()
        out["warnings"] = [n.to_dict() if isinstance(n, Notice) else n for n in self.warnings]
        return out

    def _cleaning_dict(self, sensor: str) -> dict:
        c, s, u = self.cleaning[sensor], getattr(self, sensor), UNIT_KEY[sensor]
        nom = s.mean - s.bias
        return {
            "spike_samples": int(c.spike_samples),
            "steps": [{"t_s": float(t), f"size_{u}": np.asarray(d).tolist()} for t, d in c.steps],
            "left_out_s": float(c.left_out_s),
            "pieces": [{"t_start_s": p.t_start_s, "t_end_s": p.t_end_s, "n_samples": p.n_samples,
                        f"bias_{u}": (p.mean - nom).tolist(), f"bias_se_{u}": p.mean_se.tolist()} for p in s.pieces],
        }

    def datasheet(self) -> dict:
        """The same numbers in datasheet units (per axis lists)."""
        a, w = self.accel, self.gyro
        ra, rw = a.rrw(), w.rrw()
        return {
            "accel_bias_mg": (a.bias / G0 * 1e3).tolist(),
            "accel_bias_se_mg": (a.bias_se / G0 * 1e3).tolist(),
            "gyro_bias_dph": (w.bias * DEG * 3600).tolist(),
            "gyro_bias_se_dph": (w.bias_se * DEG * 3600).tolist(),
            "accel_noise_density_ug_rthz": [v / G0 * 1e6 for v in a.arr("white")],
            "accel_vrw_mps_rth": [v * 60 for v in a.arr("white")],
            "gyro_noise_density_dps_rthz": [v * DEG for v in w.arr("white")],
            "gyro_arw_deg_rth": [v * DEG * 60 for v in w.arr("white")],
            "accel_bias_instability_ug": [v / G0 * 1e6 for v in a.arr("bias_instability")],
            "gyro_bias_instability_dph": [v * DEG * 3600 for v in w.arr("bias_instability")],
            "accel_rrw_mps2_rth": None if ra is None else [v * 60 for v in ra],
            "gyro_rrw_dph_rth": None if rw is None else [v * DEG * 3600 * 60 for v in rw],
        }

    def to_detail_dict(self) -> dict:
        """Everything: JSON output plus standard errors, std, Allan curves, fits, datasheet units."""
        out = self.to_json_dict()
        for name in ("accel", "gyro"):
            s, u = getattr(self, name), UNIT_KEY[name]
            out[f"{name}_detail"] = {
                f"mean_{u}": s.mean.tolist(),
                f"bias_se_{u}": s.bias_se.tolist(),
                f"std_{u}": s.std.tolist(),
                "fits": [_fit_dict(f, name) for f in s.fits],
                "allan": [_allan_dict(al, name) for al in s.allan],
            }
        out["datasheet_units"] = self.datasheet()
        out["gravity_axis"] = self.gravity_axis
        out["notes"] = list(self.notes)
        return out

    def _how(self, sensor: str, how: str = "") -> str:
        """The profile's source text of a measured field: 'measured (<how>; after cleaning: ...)'."""
        parts = [how] if how else []
        if self.cleaning is not None and self.cleaning[sensor].changed:
            parts.append("after cleaning: " + self.cleaning[sensor].describe())
        return "measured" + (f" ({'; '.join(parts)})" if parts else "")

    def to_profile(self, base: SensorProfile | None = None, name: str | None = None) -> SensorProfile:
        """A :class:`SensorProfile` with the measured fields (source 'measured ...') on top of ``base``
        (default: the 'smartphone' preset; other fields keep its values and sources, or 'default').

        Per field the largest axis is taken, so the filter's noise model is not optimistic. The
        numbers are the cleaned ones (spikes replaced, split at steps, disturbances cut); the
        source says what was cleaned. The Gauss-Markov sigma and correlation time come from the
        fit of the whole Allan curve. Turn-on bias sigmas are not measurable from one run and are
        left alone.
        """
        if base is None:
            from ..sensors import preset

            base = preset("smartphone")
        src = {f.name: "default" for f in dataclasses.fields(SensorProfile) if f.name not in ("name", "sources", "notes")}
        src.update(dict(base.sources))
        upd: dict = {}

        def put(key, val, how):
            upd[key] = float(val)
            src[key] = how

        a, w = self.accel, self.gyro
        put("accel_noise_density", max(a.arr("white")), self._how("accel"))
        put("gyro_noise_density", max(w.arr("white")), self._how("gyro"))
        for s, pre in ((a, "accel"), (w, "gyro")):
            if all(f.gm_sigma is not None for f in s.fits):
                k = int(np.argmax(s.arr("gm_sigma")))
                how = self._how(pre, "Gauss-Markov fit to Allan deviation")
                put(f"{pre}_bias_instability", s.fits[k].gm_sigma, how)
                put(f"{pre}_bias_tau", s.fits[k].gm_tau, how)
            r = [f.rrw_model for f in s.fits if f.rrw_model is not None]
            if r:
                put(f"{pre}_rate_random_walk", max(r), self._how(pre, "fit to Allan deviation"))
        put("accel_rate_hz", self.rate_hz, "measured")
        put("gyro_rate_hz", self.rate_hz, "measured")
        if self.temperature is not None and np.isfinite(self.temperature.accel_coeff).all():
            tf = self.temperature
            if tf.accel_significant.any():
                put("accel_bias_temp_coeff", np.max(np.abs(tf.accel_coeff)), "measured (regression on temperature)")
            if tf.gyro_significant.any():
                put("gyro_bias_temp_coeff", np.max(np.abs(tf.gyro_coeff)), "measured (regression on temperature)")
        gyro = f", gyro from {self.gyro_file}" if self.gyro_file else ""
        notes = list(base.notes) + [f"characterised from a {self.duration_s:.0f} s static record at {self.rate_hz:.0f} Hz{gyro}"]
        return dataclasses.replace(base, name=name or f"{base.name}-measured", sources=src, notes=notes, **upd)
