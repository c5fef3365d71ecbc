"""Real-phone artefacts as ``NAME=VALUE`` options (``--artefact`` of ``simulate`` and ``accuracy``).

Each artefact is a documented physical quantity with a unit; values may carry a unit suffix
(``gyro_delay=20ms``, ``tremor=0.3..1mm``, ``accel_bias=50mg``); without one the artefact's own
unit (the "unit" column of :data:`ARTEFACTS`) is meant. Ranges are written ``LO..HI`` (or
``LO-HI``) and drawn uniformly per rest or per move. :class:`Artefacts` splits a parsed set into
what the sensor stream model takes (:class:`~phonenav.imu.stream.StreamArtefacts`), the motion
keywords of :func:`phonenav.motion.realistic`, and an uncalibrated sensor profile.

| name | unit | what it does |
|---|---|---|
| gyro_delay | s (ms) | gyro time stamps late relative to the accelerometer's |
| accel_rate, gyro_rate | Hz | per-stream output rates |
| accel_lowpass, gyro_lowpass | Hz | the phone's Butterworth low-pass at that cut-off |
| accel_lowpass_order, gyro_lowpass_order | 1 | its order, 1-8 (default 2; DC group delay ``1 / (2 pi f sin(pi / 2n))``) |
| accel_frontend | name | ``point``, ``mean`` (integrating over the sample interval) or ``impact-mean`` (default) |
| clump, clump_spacing | samples, s | stamps in batches of N samples 0.1 ms apart, then a jump |
| dropout, dropout_count | samples, 1 | drop-outs of N samples (both streams), how many |
| tremor, tremor_hz, drift | m, Hz, m | hand-held rests: tremor amplitude and frequency, slow drift |
| clack, clack_peak, clack_contact | m, g, s | lift and drop onto each corner; impact peak or contact time |
| accel_range | g | the accelerometer's full scale, where it clips (0: never) |
| accel_scale, accel_misalignment, accel_bias | 1, rad, m/s^2 | uncalibrated accelerometer (1-sigma per axis) |
| gyro_scale, gyro_misalignment, gyro_bias | 1, rad, rad/s | uncalibrated gyro (1-sigma per axis) |
| move_time | s | duration of each move (slow, careful moves: 3..5 s) |
| style | name | the hand's motion style (:mod:`phonenav.motion.styles`); a set ``style=hump,none`` is drawn per box |
| calibrate | poses | the user calibrates the same phone on a 6- or 12-pose recording first |

**Families** (:data:`phonenav.accuracy.families.FAMILIES`): each box of a study draws its own
values of one artefact over its physical range. A quantity spanning a decade or more is drawn
log-uniformly (each decade as likely as the next), a signed one uniformly. Every box also draws
its hand's motion style from its split's styles (DEV: cycles, none, hump, turn; HELD-OUT:
yawdrift, pause, wander; :mod:`phonenav.motion.styles`).

| family | drawn per box | where the range comes from |
|---|---|---|
| clean | nothing | the motion styles alone |
| time_offset | ``gyro_delay`` U(-60, +60) ms; accelerometer and gyro rates each log-U(50, 500) Hz | Android stamps each sensor's events in its own HAL path (``SensorEvent.timestamp``), so the two streams of a phone log can be tens of ms apart, either way; 50 Hz is ``SENSOR_DELAY_GAME``, 200-500 Hz the fastest rates phones deliver (BMI160 12.5-1600 Hz, LSM6DSO 12.5-6667 Hz, ICM-42688-P up to 32 kHz output data rates) |
| rates | both rates log-U(50, 500) Hz | as above |
| lowpass | on the accelerometer, the gyro or both (1/3 each): Butterworth order 1-4 (uniform) at log-U(5, 50) Hz, at most 0.4 x the stream's rate (a faster stream where the cut-off needs it) | the chips' own digital low-pass filters: BMI160 normal mode cuts at about 0.4 x ODR, its OSR2/OSR4 modes 2 and 4 times lower (5.06 Hz at 50 Hz ODR in OSR4); the ICM-42688-P user-interface filters are selectable 1st to 3rd order with bandwidths from ODR/2 down to ODR/40 and below; a HAL may filter again (order 4 covers two 2nd-order stages) |
| hand | tremor amplitude A log-U(0.01, 1) mm (per axis and rest, peak) at U(5, 12) Hz, drift U(0, 1) mm per rest | a hand pressing a phone onto a corner: physiological tremor of hundredths to tenths of a millimetre at 8-12 Hz, slower components of a loose grip down to 5 Hz; two decades, from a gentle to a shaky hand |
| clack | drop log-U(2, 20) mm, contact log-U(2, 30) ms, accelerometer clipping at 4, 8 or 16 g (1/2) or none (1/2), front end ``point`` or ``mean`` (1/2 each) | setting a phone down from a few mm to 2 cm onto wood or a soft mat (2 ms: hard, 30 ms: soft); the user-selectable ranges of phone accelerometers are +-2/4/8/16 g (BMI160, LSM6DSO, ICM-42688-P); an averaging front end is BMI160's low-power mode, which averages 2^n internal samples per output |
| clumps | time stamps in batches of 2-10 samples (uniform) | sensor FIFOs read in batches (a watermark) and apps that stamp the arrival time |
| dropouts | 1-5 drop-outs (uniform) of log-U(10, 100) ms | a busy or backgrounded app loses events; below the reader's 0.2 s bridge |
| uncalibrated | 1 sigma per axis: accelerometer scale log-U(0.2, 2) %, misalignment log-U(1, 10) mrad, bias log-U(10, 60) mg; gyro bias log-U(0.1, 1) deg/s | datasheet turn-on tolerances (BMI160 zero-g offset +-40 mg typ, sensitivity tolerance about 1 %, cross-axis about 1 %; gyro zero-rate offset +-0.5 deg/s on ICM-42688-P to +-3 deg/s on BMI160) and what soldering and the phone's case add |
| calibrated | the uncalibrated phone, calibrated first on a 6- or 12-pose recording (1/2 each) | ``phonenav calibrate`` |
| slow | moves of U(3, 5) s | careful users |
| mixture | each part with probability 1/2, drawn again until at least two are present: offset + rates, lowpass, hand, a soft clack (drop log-U(2, 8) mm, contact log-U(8, 30) ms), the uncalibrated phone calibrated first, clumps, drop-outs; each part with its family's ranges | several artefacts of one phone at once |
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass

from .imu import FRONTENDS, SensorProfile, StreamArtefacts, lsb
from .motion.styles import STYLES
from .units import G0

#: Unit suffixes accepted per dimension, with the factor to SI.
UNIT_FACTORS = {
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6},
    "frequency": {"hz": 1.0, "khz": 1e3},
    "length": {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "um": 1e-6},
    "acceleration": {"m/s^2": 1.0, "m/s2": 1.0, "g": G0, "mg": 1e-3 * G0},
    "fraction": {"": 1.0, "%": 1e-2, "ppm": 1e-6},
    "angle": {"rad": 1.0, "mrad": 1e-3, "deg": math.pi / 180.0},
    "rate": {"rad/s": 1.0, "deg/s": math.pi / 180.0, "dps": math.pi / 180.0},
    "count": {"": 1.0, "samples": 1.0, "poses": 1.0},
    "peak": {"g": 1.0},
    "choice": {},
}


@dataclass(frozen=True)
class ArtefactKind:
    """One artefact option.

    Attributes:
        name: the option name (``NAME`` in ``NAME=VALUE``).
        dimension: a key of :data:`UNIT_FACTORS`.
        unit: the unit meant without a suffix.
        target: ``stream``, ``motion``, ``sensor`` (uncalibrated sigmas), ``range`` (the
            accelerometer's full scale) or ``study``.
        field: the field or keyword it sets.
        doc: what it means, one line.
        allow_range: whether ``LO..HI`` is accepted.
        integer: whether the value is a whole number.
        example: a typical value, as written on the command line.
        choices: the names a ``choice`` artefact takes (a value is one name or a set of them).
    """

    name: str
    dimension: str
    unit: str
    target: str
    field: str
    doc: str
    allow_range: bool = False
    integer: bool = False
    example: str = ""
    choices: tuple = ()


ARTEFACTS: dict[str, ArtefactKind] = {k.name: k for k in (
    ArtefactKind("gyro_delay", "time", "s", "stream", "gyro_delay",
                 "gyro time stamps late relative to the accelerometer (negative: early)", example="20ms"),
    ArtefactKind("accel_rate", "frequency", "Hz", "stream", "accel_rate_hz", "accelerometer output rate", example="100Hz"),
    ArtefactKind("gyro_rate", "frequency", "Hz", "stream", "gyro_rate_hz", "gyro output rate", example="59Hz"),
    ArtefactKind("accel_lowpass", "frequency", "Hz", "stream", "accel_lowpass_hz",
                 "accelerometer's own Butterworth low-pass cut-off (2nd order: group delay sqrt(2)/(2 pi f))",
                 example="20Hz"),
    ArtefactKind("gyro_lowpass", "frequency", "Hz", "stream", "gyro_lowpass_hz",
                 "gyro's own Butterworth low-pass cut-off", example="20Hz"),
    ArtefactKind("accel_lowpass_order", "count", "", "stream", "accel_lowpass_order",
                 "order of the accelerometer's Butterworth low-pass, 1-8 (default 2)", integer=True, example="4"),
    ArtefactKind("gyro_lowpass_order", "count", "", "stream", "gyro_lowpass_order",
                 "order of the gyro's Butterworth low-pass, 1-8 (default 2)", integer=True, example="1"),
    ArtefactKind("accel_frontend", "choice", "", "stream", "accel_frontend",
                 "accelerometer sampling: point, mean (integrating) or impact-mean (default)", example="mean",
                 choices=FRONTENDS),
    ArtefactKind("clump", "count", "samples", "stream", "clump",
                 "time stamps delivered in batches of N samples (stamped at arrival)", integer=True, example="5"),
    ArtefactKind("clump_spacing", "time", "s", "stream", "clump_spacing",
                 "stamp spacing inside a batch (default 0.1 ms)", example="0.1ms"),
    ArtefactKind("dropout", "count", "samples", "stream", "dropout",
                 "drop-outs of N samples of the faster stream, lost from both streams", integer=True, example="7"),
    ArtefactKind("dropout_count", "count", "", "stream", "dropout_count",
                 "number of drop-outs per recording (default 3)", integer=True, example="3"),
    ArtefactKind("tremor", "length", "m", "motion", "tremor_m",
                 "hand-held rests: translational tremor amplitude (peak, per axis, drawn per rest)",
                 allow_range=True, example="0.3..1mm"),
    ArtefactKind("tremor_hz", "frequency", "Hz", "motion", "tremor_hz",
                 "tremor frequency (default 5..10 Hz)", allow_range=True, example="5..10Hz"),
    ArtefactKind("drift", "length", "m", "motion", "drift_m",
                 "hand-held rests: slow drift out and back during each rest (peak)", example="1mm"),
    ArtefactKind("clack", "length", "m", "motion", "clack_lift_m",
                 "lifted this far and dropped onto each corner", example="10mm"),
    ArtefactKind("clack_peak", "peak", "g", "motion", "clack_peak_g",
                 "peak deceleration of the impact (default 14 g)", example="14g"),
    ArtefactKind("clack_contact", "time", "s", "motion", "clack_contact_s",
                 "duration of the impact (instead of clack_peak)", example="10ms"),
    ArtefactKind("accel_range", "peak", "g", "range", "accel_full_scale",
                 "the accelerometer's full scale: it clips there (0: never clips)", example="8g"),
    ArtefactKind("accel_scale", "fraction", "", "sensor", "accel_scale_sigma",
                 "uncalibrated accelerometer: scale-factor error, 1-sigma per axis", example="1%"),
    ArtefactKind("accel_misalignment", "angle", "rad", "sensor", "accel_misalignment_sigma",
                 "uncalibrated accelerometer: misalignment, 1-sigma per element", example="5mrad"),
    ArtefactKind("accel_bias", "acceleration", "m/s^2", "sensor", "accel_bias_sigma",
                 "uncalibrated accelerometer: bias, 1-sigma per axis", example="50mg"),
    ArtefactKind("gyro_scale", "fraction", "", "sensor", "gyro_scale_sigma",
                 "uncalibrated gyro: scale-factor error, 1-sigma per axis", example="1%"),
    ArtefactKind("gyro_misalignment", "angle", "rad", "sensor", "gyro_misalignment_sigma",
                 "uncalibrated gyro: misalignment, 1-sigma per element", example="5mrad"),
    ArtefactKind("gyro_bias", "rate", "rad/s", "sensor", "gyro_bias_sigma",
                 "uncalibrated gyro: bias, 1-sigma per axis", example="0.5deg/s"),
    ArtefactKind("move_time", "time", "s", "motion", "move_range",
                 "duration of each move, drawn per move (slow, careful moves: 3..5 s)", allow_range=True,
                 example="3..5s"),
    ArtefactKind("style", "choice", "", "motion", "style",
                 "the hand's motion style, or a set of styles drawn per box (style=hump,none)",
                 example="hump", choices=STYLES),
    ArtefactKind("calibrate", "count", "poses", "study", "calibrate_poses",
                 "calibrate the same phone first on a 6- or 12-pose recording and measure with its profile",
                 integer=True, example="12"),
)}

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_VALUE = re.compile(rf"^({_NUMBER})\s*([a-zA-Z%/^0-9]*)$")
_RANGE = re.compile(rf"^({_NUMBER})\s*([a-zA-Z%/^0-9]*)\s*(?:\.\.|-)\s*({_NUMBER})\s*([a-zA-Z%/^0-9]*)$")


def _to_si(kind: ArtefactKind, number: str, unit: str, item: str) -> float:
    units = UNIT_FACTORS[kind.dimension]
    u = unit.strip().lower()
    if u == "" and kind.unit.lower() in units:
        u = kind.unit.lower()
    if u not in units:
        raise ValueError(f"--artefact {item!r}: unit {unit!r} is not one of "
                         f"{', '.join(x for x in units if x) or '(none)'} for {kind.name}")
    value = float(number) * units[u]
    if not math.isfinite(value):
        raise ValueError(f"--artefact {item!r}: the value must be finite")
    return value


def parse_value(kind: ArtefactKind, text: str, item: str | None = None):
    """The SI value of ``text`` for the artefact ``kind``: a float, an int, or a (lo, hi) pair.

    Args:
        kind: the artefact.
        text: the value as written (``20ms``, ``0.3..1mm``, ``5``).
        item: the whole ``NAME=VALUE`` for messages.
    """
    item = item or f"{kind.name}={text}"
    text = text.strip()
    if kind.dimension == "choice":
        names = tuple(dict.fromkeys(x.strip() for x in re.split(r"[,|]", text) if x.strip()))
        bad = [x for x in names if x not in kind.choices]
        if not names or bad:
            raise ValueError(f"--artefact {item!r}: {kind.name} takes one or more of {', '.join(kind.choices)}")
        return names[0] if len(names) == 1 else names
    m = _RANGE.match(text) if kind.allow_range else None
    if m and not _VALUE.match(text):
        lo_u, hi_u = m.group(2) or m.group(4), m.group(4) or m.group(2)
        lo, hi = _to_si(kind, m.group(1), lo_u, item), _to_si(kind, m.group(3), hi_u, item)
        if not 0 <= lo <= hi:
            raise ValueError(f"--artefact {item!r}: want 0 <= LO <= HI")
        return (lo, hi)
    m = _VALUE.match(text)
    if not m:
        raise ValueError(f"--artefact {item!r}: cannot read {text!r} as a number with a unit"
                         + (" or a range LO..HI" if kind.allow_range else ""))
    value = _to_si(kind, m.group(1), m.group(2), item)
    if kind.integer:
        if value != int(value) or value < 0:
            raise ValueError(f"--artefact {item!r}: {kind.name} must be a whole number >= 0")
        return int(value)
    return value


@dataclass(frozen=True)
class Artefacts:
    """A parsed set of artefacts: ``values`` maps each given :data:`ARTEFACTS` name to its SI value.

    Attributes:
        values: tuple of ``(name, value)`` pairs, in the order given (a value is a float, an int
            or a ``(lo, hi)`` pair, SI).
    """

    values: tuple = ()

    def __post_init__(self):
        d = dict(self.values)
        if "calibrate" in d and d["calibrate"] not in (6, 12):
            raise ValueError(f"--artefact calibrate={d['calibrate']}: 6 or 12 poses")
        if "move_time" in d:
            mt = d["move_time"]
            lo = mt[0] if isinstance(mt, tuple) else mt
            if not lo > 0:
                raise ValueError("--artefact move_time: moves must last > 0 s")
        for name in ("tremor_hz", "accel_rate", "gyro_rate", "accel_lowpass", "gyro_lowpass", "clack_peak",
                     "clack_contact"):
            v = d.get(name)
            if v is not None and not (min(v) if isinstance(v, tuple) else v) > 0:
                raise ValueError(f"--artefact {name}: must be > 0 {ARTEFACTS[name].unit}")
        for name in ("tremor", "drift", "clack", "accel_range", "accel_scale", "accel_misalignment", "accel_bias",
                     "gyro_scale", "gyro_misalignment", "gyro_bias", "clump_spacing"):
            v = d.get(name)
            if v is not None and (min(v) if isinstance(v, tuple) else v) < 0:
                raise ValueError(f"--artefact {name}: must be >= 0 {ARTEFACTS[name].unit}")
        self.stream()  # validates the stream part

    def __bool__(self) -> bool:
        return bool(self.values)

    def get(self, name: str, default=None):
        """The SI value of artefact ``name`` (``default`` when not given).

        Args:
            name: an :data:`ARTEFACTS` name.
            default: returned when the artefact is not set.
        """
        return dict(self.values).get(name, default)

    def _of(self, target: str) -> dict:
        return {ARTEFACTS[k].field: v for k, v in self.values if ARTEFACTS[k].target == target}

    def stream(self) -> StreamArtefacts:
        """The stream-level part, for :func:`phonenav.imu.simulate`."""
        return StreamArtefacts(**self._of("stream"))

    def motion_kwargs(self) -> dict:
        """Keywords of :func:`phonenav.motion.realistic` (a single ``move_time`` becomes ``(T, T)``;
        a single ``tremor`` a fixed amplitude)."""
        kw = self._of("motion")
        for key in ("move_range", "tremor_m", "tremor_hz"):
            if key in kw and not isinstance(kw[key], tuple):
                kw[key] = (kw[key], kw[key])
        return kw

    def sensor(self, profile: SensorProfile) -> SensorProfile:
        """``profile`` with the uncalibrated-sensor sigmas set (the simulated phone; not the filter's).

        Args:
            profile: the simulated sensor's base profile.
        """
        out = profile
        fs = self.get("accel_range")
        if fs is not None:
            fs_si = fs * G0
            res = lsb(fs_si, 16) if fs_si > 0 else out.accel_resolution
            out = dataclasses.replace(out, accel_full_scale=fs_si, accel_resolution=res)
            out.sources = {**profile.sources, "accel_full_scale": "artefact (accelerometer range)"}
            out.notes = list(profile.notes) + [f"accelerometer range {fs:g} g" if fs else "accelerometer never clips"]
        changes = self._of("sensor")
        if not changes:
            return out
        base = out
        out = dataclasses.replace(base, name=f"{base.name}-uncalibrated", **changes)
        out.sources = {**base.sources, **{k: "artefact (uncalibrated phone)" for k in changes}}
        out.notes = list(base.notes) + ["uncalibrated: " + ", ".join(self.describe(target="sensor"))]
        return out

    @property
    def calibrate_poses(self) -> int:
        """0, or the number of poses of the calibration the user runs first."""
        return int(self.get("calibrate", 0))

    def describe(self, target: str | None = None) -> list:
        """``NAME=VALUE`` strings in the artefacts' own units (e.g. ``gyro_delay=0.02 s``).

        Args:
            target: only the artefacts of this target (stream, motion, sensor, study).
        """
        out = []
        for k, v in self.values:
            kind = ARTEFACTS[k]
            if target is not None and kind.target != target:
                continue
            if kind.dimension == "choice":
                out.append(f"{k}={v if isinstance(v, str) else ','.join(v)}")
                continue
            text = f"{v[0]:g}..{v[1]:g}" if isinstance(v, tuple) else f"{v:g}"
            out.append(f"{k}={text}" + (f" {kind.unit}" if kind.unit else ""))
        return out

    def to_json_dict(self) -> dict:
        """``{name: value}`` in SI (ranges as [lo, hi]) plus a ``units`` block."""
        d = {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.values}
        d["units"] = {k: ARTEFACTS[k].unit or ("name" if ARTEFACTS[k].dimension == "choice" else "1")
                      for k, _ in self.values}
        return d


def parse_artefacts(items) -> Artefacts:
    """Parse ``["NAME=VALUE", ...]`` (each item may hold several, comma-separated) into :class:`Artefacts`.

    A comma-separated item without ``=`` after a ``choice`` artefact adds a name to its set
    (``style=hump,none``).

    Args:
        items: iterable of ``NAME=VALUE`` strings (None or empty: no artefacts).

    Raises:
        ValueError: one line naming the item and what is wrong (unknown name, unit, range).
    """
    values: dict = {}
    for raw in items or ():
        last = None
        for item in str(raw).split(","):
            item = item.strip()
            if not item:
                continue
            name, sep, text = item.partition("=")
            name = name.strip().replace("-", "_")
            if not sep and last is not None and ARTEFACTS[last].dimension == "choice":
                prev = values[last]
                names = (prev,) if isinstance(prev, str) else prev
                values[last] = parse_value(ARTEFACTS[last], ",".join(names + (item,)), f"{last}=...,{item}")
                continue
            if not sep:
                raise ValueError(f"--artefact {item!r}: want NAME=VALUE (names: {', '.join(ARTEFACTS)})")
            if name not in ARTEFACTS:
                raise ValueError(f"--artefact {item!r}: unknown artefact {name!r} (known: {', '.join(ARTEFACTS)})")
            values[name] = parse_value(ARTEFACTS[name], text, item)
            last = name
    return Artefacts(tuple(values.items()))
