"""Sensor profiles (the error model's parameters, SI) and the named presets.

All :class:`SensorProfile` fields are SI, continuous-time where that applies.

White noise: a density ``N`` (accelerometer (m/s^2)/sqrt(Hz), gyro (rad/s)/sqrt(Hz)) such that a
white sequence sampled at ``fs`` has per-sample sigma ``N * sqrt(fs)`` and Allan deviation
``N / sqrt(tau)``. ``N`` is the velocity / angular random-walk coefficient (m/s/sqrt(s),
rad/sqrt(s)); ``N^2`` is the two-sided PSD level. A datasheet "noise density" is taken as ``N``
(the common practice). The measurement model these parameters feed is in
:mod:`phonenav.imu.model` (the simulator, a layer above).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..frames import GRAVITY
from .datasheet import ug, mg, ug_per_rthz, dps, dps_per_rthz, percent, mrad, lsb

# --------------------------------------------------------------------------- unit helpers

# --------------------------------------------------------------------------- profile

#: Unit of every numeric :class:`SensorProfile` field (the "units" block of :meth:`SensorProfile.to_dict`).
UNITS: dict[str, str] = {
    "accel_noise_density": "(m/s^2)/sqrt(Hz)",
    "gyro_noise_density": "(rad/s)/sqrt(Hz)",
    "accel_bias_sigma": "m/s^2",
    "gyro_bias_sigma": "rad/s",
    "accel_bias_instability": "m/s^2",
    "gyro_bias_instability": "rad/s",
    "accel_bias_tau": "s",
    "gyro_bias_tau": "s",
    "accel_rate_random_walk": "(m/s^3)/sqrt(Hz)",
    "gyro_rate_random_walk": "(rad/s^2)/sqrt(Hz)",
    "accel_scale_sigma": "1",
    "gyro_scale_sigma": "1",
    "accel_misalignment_sigma": "rad",
    "gyro_misalignment_sigma": "rad",
    "accel_resolution": "m/s^2",
    "gyro_resolution": "rad/s",
    "accel_rate_hz": "Hz",
    "gyro_rate_hz": "Hz",
    "timing_jitter": "1",
    "accel_bias_temp_coeff": "(m/s^2)/K",
    "gyro_bias_temp_coeff": "(rad/s)/K",
    "accel_scale_temp_coeff": "1/K",
    "gyro_scale_temp_coeff": "1/K",
    "accel_full_scale": "m/s^2",
    "gyro_full_scale": "rad/s",
    "accel_bias_fixed": "m/s^2",
    "gyro_bias_fixed": "rad/s",
    "gyro_time_offset": "s",
    "output_rate_hz": "Hz",
    "temperature_ref": "degC",
    "accel_gyro_offset": "s",
    "accel_gyro_offset_sigma": "s",
    "lever_arm": "m",
    "lever_arm_sigma": "m",
}

#: Error sources that :meth:`SensorProfile.with_sources` can switch off, and the fields each zeroes.
SOURCES: dict[str, tuple[str, ...]] = {
    "white_noise": ("accel_noise_density", "gyro_noise_density"),
    "bias": ("accel_bias_sigma", "gyro_bias_sigma", "accel_bias_fixed", "gyro_bias_fixed"),
    "bias_instability": ("accel_bias_instability", "gyro_bias_instability"),
    "rate_random_walk": ("accel_rate_random_walk", "gyro_rate_random_walk"),
    "scale_misalignment": (
        "accel_scale_sigma", "gyro_scale_sigma", "accel_misalignment_sigma", "gyro_misalignment_sigma",
    ),
    "temperature": (
        "accel_bias_temp_coeff", "gyro_bias_temp_coeff", "accel_scale_temp_coeff", "gyro_scale_temp_coeff",
    ),
    "quantisation": ("accel_resolution", "gyro_resolution"),
    "saturation": ("accel_full_scale", "gyro_full_scale"),
    "jitter": ("timing_jitter", "gyro_time_offset"),
}

_VECTOR_FIELDS = ("accel_bias_fixed", "gyro_bias_fixed", "lever_arm")
_POSITIVE_FIELDS = ("accel_bias_tau", "gyro_bias_tau", "accel_rate_hz", "gyro_rate_hz")
_SIGNED_FIELDS = ("temperature_ref", "accel_gyro_offset")
#: Largest accepted ``|accel_gyro_offset|`` and ``accel_gyro_offset_sigma``, s.
MAX_OFFSET_PRIOR_S = 0.5
#: Largest accepted ``|lever_arm|`` per axis and ``lever_arm_sigma``, m.
MAX_LEVER_ARM_M = 0.5
#: Largest accepted ``timing_jitter`` (fraction of the sample interval).
MAX_TIMING_JITTER = 0.5


@dataclass
class SensorProfile:
    """A sensor's error model in SI units (see the module docstring for the model).

    ``sources`` tells, per field, where the number came from ('datasheet', 'measured', 'default',
    'seed', possibly followed by detail); ``notes`` are free text. Zero switches an error off.
    Construction validates (``ValueError`` naming the field). Units of every number are in
    :data:`UNITS`; accel/gyro pairs are one entry.

    Attributes:
        name: profile name (a preset's name or "custom").
        accel_noise_density, gyro_noise_density: white noise density, (m/s^2)/sqrt(Hz) and
            (rad/s)/sqrt(Hz); the per-sample sigma is density * sqrt(rate).
        accel_bias_sigma, gyro_bias_sigma: turn-on bias 1-sigma per axis, m/s^2 and rad/s.
        accel_bias_instability, gyro_bias_instability: Gauss-Markov bias 1-sigma, m/s^2 and rad/s.
        accel_bias_tau, gyro_bias_tau: Gauss-Markov correlation time, s (> 0).
        accel_rate_random_walk, gyro_rate_random_walk: bias random-walk density, (m/s^3)/sqrt(Hz)
            and (rad/s^2)/sqrt(Hz).
        accel_scale_sigma, gyro_scale_sigma: scale-factor error 1-sigma per axis, dimensionless.
        accel_misalignment_sigma, gyro_misalignment_sigma: 1-sigma per off-diagonal element, rad.
        accel_resolution, gyro_resolution: one LSB, m/s^2 and rad/s (0: no quantisation).
        accel_rate_hz, gyro_rate_hz: sample rate of each stream, Hz (> 0).
        timing_jitter: 1-sigma of each sample interval as a fraction of it (<= 0.5).
        accel_bias_temp_coeff, gyro_bias_temp_coeff: bias change 1-sigma per axis, (m/s^2)/K and
            (rad/s)/K.
        accel_scale_temp_coeff, gyro_scale_temp_coeff: scale-factor change 1-sigma per axis, 1/K.
        sources: field name -> where its number came from.
        notes: free-text remarks.
        accel_full_scale, gyro_full_scale: each axis is clipped to +-this, m/s^2 and rad/s
            (0: no saturation).
        accel_bias_fixed, gyro_bias_fixed: (3,) deterministic bias added to the drawn one, m/s^2
            and rad/s.
        gyro_time_offset: gyro clock's first sample after the accelerometer's (at t = 0), s.
        output_rate_hz: common output time base, Hz (0: the faster stream's rate).
        temperature_ref: temperature at which dT = 0, degC.
        calibration: the correction ``measure`` applies to the data before use
            (:func:`phonenav.characterize.apply_calibration`); None for an uncalibrated phone.
        accel_gyro_offset, accel_gyro_offset_sigma: prior mean and 1-sigma of the effective
            accelerometer-gyro time offset, s: gyro stamp minus accelerometer stamp of one
            physical instant, including the streams' digital filters (a low-pass of group delay
            ``tau`` on the accelerometer counts as ``-tau``, on the gyro as ``+tau``). What
            ``measure`` assumes before the recording is looked at (:mod:`phonenav.timealign`);
            the simulator does not draw it (its stamp artefacts are
            :class:`~phonenav.imu.StreamArtefacts`).
        lever_arm, lever_arm_sigma: prior mean (3,) and 1-sigma per axis of the vector from the
            phone's point that touches the corners to its IMU, phone axes, m: what ``measure``
            assumes when it is not given (``--lever-arm``). It matters only where the phone's
            heading changes between corners (``c_k = p_k - R_k r``).
    """

    name: str = "custom"
    accel_noise_density: float = 0.0  # (m/s^2)/sqrt(Hz)
    gyro_noise_density: float = 0.0  # (rad/s)/sqrt(Hz)
    accel_bias_sigma: float = 0.0  # m/s^2, turn-on bias 1-sigma per axis
    gyro_bias_sigma: float = 0.0  # rad/s
    accel_bias_instability: float = 0.0  # m/s^2, Gauss-Markov 1-sigma
    gyro_bias_instability: float = 0.0  # rad/s
    accel_bias_tau: float = 100.0  # s, Gauss-Markov correlation time
    gyro_bias_tau: float = 100.0  # s
    accel_rate_random_walk: float = 0.0  # (m/s^3)/sqrt(Hz)
    gyro_rate_random_walk: float = 0.0  # (rad/s^2)/sqrt(Hz)
    accel_scale_sigma: float = 0.0  # dimensionless, 1-sigma per axis
    gyro_scale_sigma: float = 0.0
    accel_misalignment_sigma: float = 0.0  # rad, 1-sigma per off-diagonal element
    gyro_misalignment_sigma: float = 0.0
    accel_resolution: float = 0.0  # m/s^2 per LSB (0: no quantisation)
    gyro_resolution: float = 0.0  # rad/s per LSB
    accel_rate_hz: float = 100.0
    gyro_rate_hz: float = 100.0
    timing_jitter: float = 0.0  # 1-sigma of the sample interval, as a fraction of it
    accel_bias_temp_coeff: float = 0.0  # (m/s^2)/K, 1-sigma per axis
    gyro_bias_temp_coeff: float = 0.0  # (rad/s)/K
    accel_scale_temp_coeff: float = 0.0  # 1/K
    gyro_scale_temp_coeff: float = 0.0
    sources: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    # Added with the simulator:
    accel_full_scale: float = 0.0  # m/s^2, each axis clipped to +-this (0: no saturation)
    gyro_full_scale: float = 0.0  # rad/s
    accel_bias_fixed: tuple = (0.0, 0.0, 0.0)  # m/s^2, deterministic bias, added to the drawn one
    gyro_bias_fixed: tuple = (0.0, 0.0, 0.0)  # rad/s
    gyro_time_offset: float = 0.0  # s, gyro clock's first sample after the accelerometer's (t = 0)
    output_rate_hz: float = 0.0  # Hz, common output time base (0: the faster stream's rate)
    temperature_ref: float = 25.0  # degC, temperature at which dT = 0
    # Added with calibration: the correction measure applies to the data before use
    # (phonenav.characterize.apply_calibration); None for an uncalibrated phone.
    calibration: dict | None = None
    # Added with the time-offset and lever-arm priors of measure (not drawn by the simulator):
    accel_gyro_offset: float = 0.0  # s, gyro stamp minus accel stamp of one instant (filter delays included)
    accel_gyro_offset_sigma: float = 0.0  # s, 1-sigma of that offset before the recording is seen
    lever_arm: tuple = (0.0, 0.0, 0.0)  # m, phone axes, touching point -> IMU
    lever_arm_sigma: float = 0.0  # m, 1-sigma per axis of lever_arm

    def __post_init__(self):
        for name in _VECTOR_FIELDS:
            v = getattr(self, name)
            try:
                vec = tuple(float(x) for x in np.asarray(v, float).reshape(-1))
            except (TypeError, ValueError):
                raise ValueError(f"SensorProfile.{name}: expected 3 numbers, got {v!r}") from None
            setattr(self, name, vec)
        self.sources = dict(self.sources)
        self.notes = list(self.notes)
        if self.calibration is not None:
            self.calibration = _checked_calibration(self.calibration)
        self.validate()

    def validate(self) -> None:
        """Raise ``ValueError`` naming the field if a value is of the wrong type, non-finite or out of range."""
        if not isinstance(self.name, str):
            raise ValueError(f"SensorProfile.name: expected a string, got {self.name!r}")
        for f in dataclasses.fields(self):
            name = f.name
            if name not in UNITS:
                continue
            v = getattr(self, name)
            if name in _VECTOR_FIELDS:
                if len(v) != 3 or not all(math.isfinite(x) for x in v):
                    raise ValueError(f"SensorProfile.{name}: expected 3 finite numbers ({UNITS[name]}), got {v!r}")
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ValueError(f"SensorProfile.{name}: expected a number ({UNITS[name]}), got {v!r}")
            if not math.isfinite(v):
                raise ValueError(f"SensorProfile.{name}: must be finite, got {v!r}")
            if name in _SIGNED_FIELDS:
                continue
            if name in _POSITIVE_FIELDS and not v > 0:
                raise ValueError(f"SensorProfile.{name}: must be > 0 {UNITS[name]}, got {v!r}")
            if v < 0:
                raise ValueError(f"SensorProfile.{name}: must be >= 0 {UNITS[name]}, got {v!r}")
        if self.timing_jitter > MAX_TIMING_JITTER:
            raise ValueError(
                f"SensorProfile.timing_jitter: must be <= {MAX_TIMING_JITTER} (a fraction of the "
                f"sample interval), got {self.timing_jitter!r}"
            )
        if abs(self.accel_gyro_offset) > MAX_OFFSET_PRIOR_S or self.accel_gyro_offset_sigma > MAX_OFFSET_PRIOR_S:
            raise ValueError(
                f"SensorProfile.accel_gyro_offset {self.accel_gyro_offset!r} +- {self.accel_gyro_offset_sigma!r} s: "
                f"must be within +-{MAX_OFFSET_PRIOR_S} s (give seconds, not ms)")
        if max(abs(x) for x in self.lever_arm) > MAX_LEVER_ARM_M or self.lever_arm_sigma > MAX_LEVER_ARM_M:
            raise ValueError(
                f"SensorProfile.lever_arm {list(self.lever_arm)!r} +- {self.lever_arm_sigma!r} m: a phone's IMU is "
                f"within {MAX_LEVER_ARM_M} m of its corner (give metres, not mm)")
        if not isinstance(self.sources, dict) or not all(isinstance(k, str) for k in self.sources):
            raise ValueError("SensorProfile.sources: expected a dict of field name -> string")
        if not all(isinstance(n, str) for n in self.notes):
            raise ValueError("SensorProfile.notes: expected a list of strings")

    # ----------------------------------------------------------- switching sources

    def with_sources(self, **flags: bool) -> "SensorProfile":
        """Copy with the named error sources switched off (``name=False``); ``True`` keeps one.

        Names are the keys of :data:`SOURCES` (``white_noise``, ``bias``, ``bias_instability``,
        ``rate_random_walk``, ``scale_misalignment``, ``temperature``, ``quantisation``,
        ``saturation``, ``jitter`` - jitter covers the timing errors: interval jitter and the gyro
        clock offset). Switching off sets the source's fields to zero.
        """
        unknown = sorted(set(flags) - set(SOURCES))
        if unknown:
            raise ValueError(f"unknown error source(s) {unknown}; known: {list(SOURCES)}")
        changes: dict[str, Any] = {}
        off = [k for k, on in flags.items() if not on]
        for src in off:
            for name in SOURCES[src]:
                changes[name] = (0.0, 0.0, 0.0) if name in _VECTOR_FIELDS else 0.0
        out = dataclasses.replace(self, **changes)
        out.sources = dict(self.sources)
        out.notes = list(self.notes)
        if off:
            out.notes.append("error sources switched off: " + ", ".join(off))
        return out

    def only(self, *names: str) -> "SensorProfile":
        """Copy with every error source except ``names`` switched off (e.g. ``only("white_noise")``)."""
        unknown = sorted(set(names) - set(SOURCES))
        if unknown:
            raise ValueError(f"unknown error source(s) {unknown}; known: {list(SOURCES)}")
        return self.with_sources(**{k: (k in names) for k in SOURCES})

    def without(self, *names: str) -> "SensorProfile":
        """Copy with the error sources ``names`` switched off."""
        return self.with_sources(**{k: False for k in names})

    def active_sources(self) -> tuple[str, ...]:
        """Names of the error sources with at least one non-zero field."""
        def on(name):
            v = getattr(self, name)
            return any(x != 0 for x in v) if name in _VECTOR_FIELDS else v != 0
        return tuple(k for k, names in SOURCES.items() if any(on(n) for n in names))

    # ----------------------------------------------------------- serialisation

    def to_dict(self) -> dict:
        """JSON-able dict: every field, plus a ``units`` block (field -> unit), ``sources`` and ``notes``."""
        d: dict[str, Any] = {"name": self.name}
        for name in UNITS:
            v = getattr(self, name)
            d[name] = [float(x) for x in v] if name in _VECTOR_FIELDS else float(v)
        d["units"] = dict(UNITS)
        d["sources"] = {str(k): str(v) for k, v in self.sources.items()}
        d["notes"] = [str(n) for n in self.notes]
        if self.calibration is not None:
            d["calibration"] = dict(self.calibration)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "SensorProfile":
        """Inverse of :meth:`to_dict`. Missing fields take their defaults; unknown keys, a unit
        other than the SI unit of :data:`UNITS`, wrong types or negative values raise
        ``ValueError`` naming the field."""
        if not isinstance(d, dict):
            raise ValueError(f"sensor profile: expected a JSON object, got {type(d).__name__}")
        d = dict(d)
        units = d.pop("units", None)
        if units is not None:
            if not isinstance(units, dict):
                raise ValueError("sensor profile 'units': expected an object of field -> unit")
            for k, u in units.items():
                if k not in UNITS:
                    raise ValueError(f"sensor profile 'units': unknown field {k!r}")
                if u != UNITS[k]:
                    raise ValueError(
                        f"sensor profile field {k!r}: unit {u!r} given, expected {UNITS[k]!r} "
                        "(convert to SI before loading)"
                    )
        allowed = set(UNITS) | {"name", "sources", "notes", "calibration"}
        unknown = sorted(set(d) - allowed)
        if unknown:
            raise ValueError(f"sensor profile: unknown field(s) {unknown}")
        if "sources" in d and not isinstance(d["sources"], dict):
            raise ValueError("SensorProfile.sources: expected an object of field name -> string")
        if "notes" in d and not isinstance(d["notes"], list):
            raise ValueError("SensorProfile.notes: expected a list of strings")
        return cls(**d)

    def describe(self) -> str:
        """Multi-line human summary in datasheet units."""
        a = gy = self
        lines = [
            f"sensor profile '{self.name}'",
            f"  accel: noise {a.accel_noise_density / ug(1):.1f} ug/sqrt(Hz), bias {a.accel_bias_sigma / mg(1):.3g} mg,"
            f" instability {a.accel_bias_instability / mg(1):.3g} mg (tau {a.accel_bias_tau:g} s),"
            f" scale {a.accel_scale_sigma * 100:.3g} %, misalignment {a.accel_misalignment_sigma * 1e3:.3g} mrad,"
            f" {a.accel_rate_hz:g} Hz",
            f"  gyro:  noise {gy.gyro_noise_density / dps(1):.4g} deg/s/sqrt(Hz), bias {gy.gyro_bias_sigma / dps(1):.3g} deg/s,"
            f" instability {gy.gyro_bias_instability / dps(1):.3g} deg/s (tau {gy.gyro_bias_tau:g} s),"
            f" scale {gy.gyro_scale_sigma * 100:.3g} %, misalignment {gy.gyro_misalignment_sigma * 1e3:.3g} mrad,"
            f" {gy.gyro_rate_hz:g} Hz",
            f"  fixed bias accel {[round(x, 6) for x in self.accel_bias_fixed]} m/s^2,"
            f" gyro {[round(x, 7) for x in self.gyro_bias_fixed]} rad/s",
            f"  timing jitter {self.timing_jitter * 100:.3g} %, active sources: {', '.join(self.active_sources()) or 'none'}",
        ]
        return "\n".join(lines)


#: Keys of ``SensorProfile.calibration``: name -> (shape, unit). ``f = accel_matrix (f_meas - accel_bias)``,
#: ``w = w_meas - gyro_bias``; the ``*_sigma`` entries are the estimation 1-sigmas.
CALIBRATION_KEYS: dict[str, tuple[tuple[int, ...], str]] = {
    "accel_bias": ((3,), "m/s^2"),
    "accel_matrix": ((3, 3), "1"),
    "gyro_bias": ((3,), "rad/s"),
    "accel_bias_sigma": ((3,), "m/s^2"),
    "accel_matrix_sigma": ((3, 3), "1"),
    "gyro_bias_sigma": ((3,), "rad/s"),
    "g": ((), "m/s^2"),
}


def _checked_calibration(c) -> dict:
    """``c`` as a JSON-able dict of lists, or ``ValueError`` naming the entry (missing, wrong shape, not finite)."""
    if not isinstance(c, dict):
        raise ValueError(f"SensorProfile.calibration: expected an object, got {type(c).__name__}")
    out = {k: v for k, v in c.items() if k not in CALIBRATION_KEYS}
    for key, (shape, unit) in CALIBRATION_KEYS.items():
        if key not in c:
            raise ValueError(f"SensorProfile.calibration: missing {key!r} ({unit})")
        try:
            arr = np.asarray(c[key], dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"SensorProfile.calibration.{key}: expected numbers ({unit}), got {c[key]!r}") from None
        if arr.shape != shape or not np.isfinite(arr).all():
            raise ValueError(f"SensorProfile.calibration.{key}: expected {shape or 'one'} finite number(s) ({unit}), got {c[key]!r}")
        out[key] = arr.tolist()
    det = float(np.linalg.det(np.asarray(out["accel_matrix"])))
    if not 0.5 < det < 2.0 or not 5.0 < out["g"] < 15.0:
        raise ValueError("SensorProfile.calibration: implausible accel_matrix (determinant "
                         f"{det:.3g}, expected ~1) or g ({out['g']!r} m/s^2)")
    return out


# --------------------------------------------------------------------------- presets


def _ideal() -> SensorProfile:
    """No errors: 100 Hz, one clock."""
    return SensorProfile(
        name="ideal",
        output_rate_hz=100.0,
        sources={k: "default" for k in UNITS},
        notes=["error-free sensor, accelerometer and gyro on one 100 Hz clock"],
    )


def _seed2012() -> SensorProfile:
    """The seed thesis's simulation numbers (Kyllo 2012, ch. 5.3), used as the seed used them."""
    vrw_sample = 0.0033  # m/s^2 per sample at 100 Hz (reading: m/s^2)
    arw_sample = 0.0187  # deg/s per sample at 100 Hz (reading: deg/s)
    fs = 100.0
    b_a = 0.001962  # m/s^2 = 0.2 mg
    b_g = dps(0.01443)  # rad/s
    return SensorProfile(
        name="seed2012",
        accel_noise_density=vrw_sample / math.sqrt(fs),
        gyro_noise_density=dps(arw_sample) / math.sqrt(fs),
        accel_bias_fixed=(b_a, b_a, b_a),
        gyro_bias_fixed=(b_g, b_g, b_g),
        accel_rate_hz=fs,
        gyro_rate_hz=fs,
        output_rate_hz=fs,
        sources={
            "accel_noise_density": "seed: VRW = 0.0033 per-sample sigma at 100 Hz, read as m/s^2",
            "gyro_noise_density": "seed: ARW = 0.0187 per-sample sigma at 100 Hz, read as deg/s",
            "accel_bias_fixed": "seed: beta_a = 0.001962 m/s^2 on every axis",
            "gyro_bias_fixed": "seed: beta_g = 0.01443 deg/s on every axis",
            **{k: "default" for k in UNITS if k not in (
                "accel_noise_density", "gyro_noise_density", "accel_bias_fixed", "gyro_bias_fixed")},
        },
        notes=[
            "VRW = 0.0033 and ARW = 0.0187 are the seed's per-sample standard deviations at 100 Hz "
            "(units not stated there); read as m/s^2 and deg/s. Densities = sigma / sqrt(100 Hz): "
            "accel 3.3e-4 (m/s^2)/sqrt(Hz) = 33.6 ug/sqrt(Hz) = 0.0198 m/s/sqrt(h); "
            "gyro 1.87e-3 deg/s/sqrt(Hz) = 3.264e-5 (rad/s)/sqrt(Hz) = 0.112 deg/sqrt(h).",
            "Biases are deterministic and equal on all three axes, as in the seed's code: "
            "beta_a = 0.001962 m/s^2 = 0.2 mg; beta_g = 0.01443 deg/s = 2.519e-4 rad/s = 51.9 deg/h "
            "(the seed's code added 0.01443 as rad/s, 57 times too large; its pseudocode swaps the two).",
        ],
    )


def _smartphone() -> SensorProfile:
    """A calibrated consumer MEMS IMU of the BMI160 / LSM6DS class."""
    fs_a = 8 * GRAVITY
    fs_g = dps(2000.0)
    ds = "datasheet: BMI160/LSM6DS class, calibrated (issue numbers)"
    return SensorProfile(
        name="smartphone",
        accel_noise_density=ug_per_rthz(150.0),
        accel_bias_sigma=mg(5.0),
        accel_bias_instability=mg(0.5),
        accel_bias_tau=100.0,
        accel_scale_sigma=percent(0.2),
        accel_misalignment_sigma=mrad(1.0),
        accel_full_scale=fs_a,
        accel_resolution=lsb(fs_a, 16),
        gyro_noise_density=dps_per_rthz(0.007),
        gyro_bias_sigma=dps(0.05),
        gyro_bias_instability=dps(0.01),
        gyro_bias_tau=100.0,
        gyro_scale_sigma=percent(0.2),
        gyro_misalignment_sigma=mrad(1.0),
        gyro_full_scale=fs_g,
        gyro_resolution=lsb(fs_g, 16),
        accel_bias_temp_coeff=mg(0.1),
        gyro_bias_temp_coeff=dps(0.01),
        accel_scale_temp_coeff=percent(0.01),
        gyro_scale_temp_coeff=percent(0.01),
        accel_rate_hz=100.0,
        gyro_rate_hz=100.0,
        gyro_time_offset=0.0043,
        timing_jitter=0.05,
        output_rate_hz=100.0,
        sources={
            **{k: ds for k in UNITS},
            "accel_bias_tau": "default: 100 s (not given)",
            "gyro_bias_tau": "default: 100 s (not given)",
            "accel_rate_random_walk": "default: 0 (not given)",
            "gyro_rate_random_walk": "default: 0 (not given)",
            "accel_bias_temp_coeff": "default: 0.1 mg/K, order of consumer datasheets",
            "gyro_bias_temp_coeff": "default: 0.01 deg/s/K, order of consumer datasheets",
            "accel_scale_temp_coeff": "default: 0.01 %/K, order of consumer datasheets",
            "gyro_scale_temp_coeff": "default: 0.01 %/K, order of consumer datasheets",
            "gyro_time_offset": "default: gyro clock starts 4.3 ms after the accelerometer's",
            "accel_gyro_offset": "default: 0 (accelerometer and gyro of one IMU package, one clock)",
            "accel_gyro_offset_sigma": "default: 2 ms, a phone whose offset is known (calibrated class)",
            "lever_arm": "default: 0 (the simulated phone's IMU sits at its touching point)",
            "lever_arm_sigma": "default: 0 (known)",
            "accel_bias_fixed": "default: 0",
            "gyro_bias_fixed": "default: 0",
            "temperature_ref": "default: 25 degC",
        },
        notes=[
            "accelerometer: 150 ug/sqrt(Hz), residual bias 5 mg (1 sigma), bias instability 0.5 mg, "
            "scale 0.2 %, misalignment 1 mrad, 16 bit at +-8 g (LSB 2.39e-3 m/s^2)",
            "gyro: 0.007 deg/s/sqrt(Hz), residual bias 0.05 deg/s, bias instability 0.01 deg/s, "
            "scale 0.2 %, misalignment 1 mrad, 16 bit at +-2000 deg/s (LSB 0.061 deg/s)",
            "accelerometer and gyro at 100 Hz on separate clocks (gyro offset 4.3 ms), 5 % interval "
            "jitter, output resampled to 100 Hz",
            "temperature coefficients are order-of-magnitude choices (not from the issue), as 1 sigma",
            "accelerometer-gyro time offset known to 2 ms (prior 0 +- 2 ms); IMU at the touching point",
        ],
        accel_gyro_offset=0.0,
        accel_gyro_offset_sigma=0.002,
    )


def _uncalibrated_phone() -> SensorProfile:
    """The ``smartphone`` noise model with the turn-on bias, scale and misalignment sigmas of an
    uncalibrated phone: the typical ("typ") values of common phone IMU datasheets taken as 1 sigma.

    - accelerometer zero-g offset 40 mg: Bosch BMI160 (BST-BMI160-DS000) +-40 mg typ; BMI260 and
      TDK ICM-42605 / ICM-42688-P (DS-000292, DS-000347) +-20 mg typ - the larger is used;
    - accelerometer sensitivity tolerance 1 % (BMI160 +-1 % typ, ICM-42688-P +-0.5 %);
    - accelerometer cross-axis sensitivity 1 % = 10 mrad per element (both vendors, +-1 % typ;
      it includes the package-to-board misalignment only partly, so it is not pessimistic);
    - gyro zero-rate offset 3 deg/s (BMI160 +-3 deg/s typ, +-10 max; ICM-42688-P +-0.5 deg/s typ);
      Android's drift compensation and the filter's zero-rate updates shrink it at the first rest;
    - gyro sensitivity tolerance 1 % and cross-axis 10 mrad (same tables);
    - accelerometer-gyro time offset 0 +- 30 ms (1 sigma): the Android CDD (section 7.3) only asks
      that event stamps be synchronised to ``elapsedRealtimeNanos`` within 100 ms, and its latency
      limits exclude filtering delays; apps report accelerometer and gyro stamps that disagree
      when the two arrive as separate events (pilotguru issue 40: Xiaomi Mi 8 at 400 Hz) or share
      one interrupt (openpilot issue 35396); a digital low-pass of order 1-4 at 5-50 Hz delays its
      stream by 3-83 ms (``Butterworth`` group delay at DC). 30 ms puts the +-60 ms seen on phones
      at 2 sigma and the CDD's 100 ms at 3.3 sigma. No published survey of phones' accelerometer-
      gyro offsets was found; the number is a judgement from these bounds;
    - lever arm 0 +- 4 cm per axis: the IMU of a 15 x 7 cm phone sits a few cm from any of its
      corners (a typical distance of 7 cm is ~4 cm per axis in 3 axes).
    Noise, instability, rates and ranges stay those of ``smartphone``.

    Why "typ" is 1 sigma: Bosch Sensortec states that its typical values are 1-sigma deviations
    from the mean and its min/max values 3 sigma (community.bosch-sensortec.com, thread "BMI270
    gyroscope x axis zero-rate offset out of spec", which also quotes BMI160 +-3 deg/s and BMI270
    +-0.5 deg/s zero-rate offset). Checked against a source in this project: the BMI160 +-40 mg
    zero-g offset and +-3 deg/s zero-rate offset, the ICM-42688-P +-0.5 deg/s. The sensitivity and
    cross-axis figures are as remembered from the vendors' tables, not re-checked.
    """
    base = _smartphone()
    ds = "datasheet typ as 1 sigma (BMI160/BMI260, ICM-42605/ICM-42688-P), uncalibrated"
    wide = {
        "accel_bias_sigma": mg(40.0),
        "accel_scale_sigma": percent(1.0),
        "accel_misalignment_sigma": mrad(10.0),
        "gyro_bias_sigma": dps(3.0),
        "gyro_scale_sigma": percent(1.0),
        "gyro_misalignment_sigma": mrad(10.0),
        "accel_gyro_offset_sigma": 0.030,
        "lever_arm_sigma": 0.04,
    }
    ds_offset = "default: 0 +- 30 ms, unknown phone (Android CDD 7.3 stamp bound 100 ms, filter delays 3-83 ms)"
    ds_arm = "default: 0 +- 4 cm per axis, unknown phone (IMU a few cm from the phone's corner)"
    return dataclasses.replace(
        base, name="uncalibrated-phone", sources={**base.sources, **{k: ds for k in wide},
                                                  "accel_gyro_offset_sigma": ds_offset, "lever_arm_sigma": ds_arm},
        notes=list(base.notes) + [
            "uncalibrated: accelerometer bias 40 mg, scale 1 %, misalignment 10 mrad; gyro bias 3 deg/s, "
            "scale 1 %, misalignment 10 mrad (1 sigma, datasheet typ values); run `phonenav calibrate` to shrink them",
            "unknown accelerometer-gyro time offset (0 +- 30 ms) and lever arm (0 +- 4 cm per axis)"],
        **wide)


_PRESET_BUILDERS: dict[str, Callable[[], SensorProfile]] = {
    "ideal": _ideal,
    "seed2012": _seed2012,
    "smartphone": _smartphone,
    "uncalibrated-phone": _uncalibrated_phone,
}

#: Names accepted by :func:`preset`.
PRESETS: tuple[str, ...] = tuple(_PRESET_BUILDERS)

#: The profile every command measures with unless told otherwise: the honest one for a phone nobody
#: calibrated (datasheet-typical errors). Simulations draw their sensor from ``smartphone``.
DEFAULT_PROFILE = "uncalibrated-phone"


def preset(name: str) -> SensorProfile:
    """A fresh copy of a named profile.

    - ``ideal``: no errors, 100 Hz.
    - ``seed2012``: the seed's numbers: per-sample sigma 0.0033 m/s^2 and 0.0187 deg/s at 100 Hz
      (densities 3.3e-4 (m/s^2)/sqrt(Hz) and 3.264e-5 (rad/s)/sqrt(Hz)), fixed biases
      0.001962 m/s^2 and 0.01443 deg/s on every axis, one 100 Hz clock.
    - ``smartphone``: calibrated BMI160/LSM6DS-class IMU: accel 150 ug/sqrt(Hz), bias 5 mg,
      instability 0.5 mg, scale 0.2 %, misalignment 1 mrad, 16 bit +-8 g; gyro 0.007
      deg/s/sqrt(Hz), bias 0.05 deg/s, instability 0.01 deg/s, scale 0.2 %, misalignment 1 mrad,
      16 bit +-2000 deg/s; both 100 Hz on own clocks with 5 % jitter, output 100 Hz; the
      accelerometer-gyro time offset known to 2 ms (prior 0 +- 2 ms), the IMU at the touching point.
    - ``uncalibrated-phone``: ``smartphone`` with datasheet-typical turn-on errors as 1 sigma:
      accel bias 40 mg, scale 1 %, misalignment 10 mrad; gyro bias 3 deg/s, scale 1 %,
      misalignment 10 mrad; accelerometer-gyro time offset 0 +- 30 ms, lever arm 0 +- 4 cm per
      axis (sources in :func:`_uncalibrated_phone`). What ``measure`` assumes of a phone that
      has not been calibrated.

    Args:
        name: one of :data:`PRESETS`.

    Raises:
        ValueError: unknown name.
    """
    try:
        return _PRESET_BUILDERS[name]()
    except KeyError:
        raise ValueError(f"unknown sensor preset {name!r}; known: {', '.join(PRESETS)}") from None
