"""JSON I/O: one :func:`jsonable` / :func:`write_json` for every result, sensor profiles (checked for
plausible values at load) and simulation truth (``.npz`` exact, or JSON)."""

from __future__ import annotations

import dataclasses
import json
import math
import os

import numpy as np

from ..data import RecordingError
from ..sensors import UNITS, SensorProfile

MAX_JSON_BYTES = 64 << 20
"""Largest JSON file read, bytes."""
MAX_JSON_DEPTH = 64
"""Deepest nesting of arrays/objects accepted in a JSON file (deeper ones are refused, not recursed)."""


def jsonable(obj):
    """``obj`` with numpy arrays/scalars, tuples, sets, dataclasses and Notices turned into JSON types.

    Non-finite floats become None (JSON has no NaN).

    Args:
        obj: any nesting of dicts, lists, numpy values and dataclasses.
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return jsonable(obj.item())
    if isinstance(obj, (set, frozenset)):
        return sorted(jsonable(v) for v in obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if hasattr(obj, "to_dict") and hasattr(obj, "code") and hasattr(obj, "severity"):
        return obj.to_dict()
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return jsonable(dataclasses.asdict(obj))
    return obj


def write_json(path, obj) -> None:
    """Write ``obj`` as indented JSON (see :func:`jsonable`), atomically (:func:`phonenav.io.outputs.atomic_file`);
    RecordingError naming the file on failure.

    Args:
        path: the output file.
        obj: what to write.
    """
    from .outputs import as_path, write_text

    path = as_path(path)
    text = json.dumps(jsonable(obj), indent=2) + "\n"
    try:
        write_text(path, text)
    except OSError as exc:
        raise RecordingError(path, f"cannot write ({exc.strerror or exc})") from None


def _depth(text: str) -> int:
    """Deepest bracket nesting of JSON text (brackets inside strings ignored)."""
    depth = best = 0
    in_str = esc = False
    for ch in text:
        if in_str:
            if esc:
                esc = False
            elif ch == "\\":
                esc = True
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
        elif ch in "[{":
            depth += 1
            if depth > best:
                best = depth
                if best > MAX_JSON_DEPTH:
                    return best
        elif ch in "]}":
            depth -= 1
    return best


def check_json_depth(text: str, where: str) -> None:
    """Refuse JSON nested deeper than :data:`MAX_JSON_DEPTH` (Python's parser would recurse).

    Args:
        text: the JSON text.
        where: the file named in the message.
    """
    quick = max(text.count("["), text.count("{"))
    if quick > MAX_JSON_DEPTH and _depth(text) > MAX_JSON_DEPTH:
        raise RecordingError(where, f"JSON nested more than {MAX_JSON_DEPTH} levels deep: not a phonenav/app file")


def read_json(path):
    """Parse a JSON file; RecordingError (one line, naming the file) for anything that is not sane JSON.

    Args:
        path: the file.
    """
    path = os.fspath(path)
    from .files import Files, decode  # noqa: PLC0415 - special-file and size checks live there

    files = Files(path)
    try:
        if files.kind != "file":
            raise RecordingError(path, "is not a JSON file")
        text = decode(files.raw(files.names[0]))
    finally:
        files.close()
    check_json_depth(text, path)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise RecordingError(path, f"not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except (RecursionError, ValueError) as exc:
        raise RecordingError(path, f"not valid JSON ({type(exc).__name__})") from None


def resolve_profile(spec) -> SensorProfile:
    """The one profile lookup: a :class:`~phonenav.sensors.SensorProfile` as given, a profile JSON
    (an existing path, or a name ending in ``.json``: :func:`read_profile`), or a preset name.

    Args:
        spec: a :class:`~phonenav.sensors.SensorProfile`, a path, or a preset name.

    Raises:
        ValueError: ``spec`` is none of these (the message names the presets).
    """
    from ..sensors import PRESETS, preset

    if isinstance(spec, SensorProfile):
        return spec
    if isinstance(spec, (str, os.PathLike)):
        path = os.fspath(spec)
        if os.path.exists(path) or path.endswith(".json"):
            return read_profile(path)
        if path in PRESETS:
            return preset(path)
    raise ValueError(f"profile {spec!r}: no such file, and not a preset ({', '.join(PRESETS)})")


def read_profile(path):
    """A :class:`phonenav.imu.SensorProfile` from a JSON file (written by :func:`write_profile`).

    Implausible values (see :func:`check_profile_values`) are refused with one line naming them.

    Args:
        path: the profile JSON.
    """
    path = os.fspath(path)
    d = read_json(path)
    if not isinstance(d, dict):
        raise RecordingError(path, "a sensor profile must be a JSON object")
    try:
        prof = SensorProfile.from_dict(d)
    except (TypeError, ValueError, KeyError, OverflowError) as exc:
        raise RecordingError(path, f"bad sensor profile ({exc})") from None
    check_profile_values(prof, path)
    return prof


def write_profile(path, profile) -> None:
    """Write a :class:`phonenav.imu.SensorProfile` as JSON.

    Args:
        path: the output file.
        profile: the profile.
    """
    write_json(path, profile.to_dict() if hasattr(profile, "to_dict") else profile)


def write_truth(path, truth) -> None:
    """Write a :class:`phonenav.motion.Truth` (or a dict of arrays): ``.npz`` (exact) or ``.json``.

    Args:
        path: the output file.
        truth: the truth object or dict.
    """
    path = os.fspath(path)
    if hasattr(truth, "__dataclass_fields__"):
        d = {k: getattr(truth, k) for k in truth.__dataclass_fields__}
    else:
        d = dict(truth)
    if path.lower().endswith(".npz"):
        from .outputs import atomic_file

        arrays = {k: np.asarray(v) for k, v in d.items() if k != "meta"}
        with atomic_file(path, "wb") as fh:
            np.savez(fh, meta=np.array(json.dumps(jsonable(d.get("meta", {})))), **arrays)
    else:
        write_json(path, d)


def read_truth(path) -> dict:
    """A dict of the arrays (and ``meta``) written by :func:`write_truth`.

    Args:
        path: the ``.npz`` or ``.json`` file.
    """
    path = os.fspath(path)
    if path.lower().endswith(".npz"):
        with np.load(path) as z:
            d = {k: z[k] for k in z.files if k != "meta"}
            text = str(z["meta"]) if "meta" in z.files else "{}"
            check_json_depth(text, path)
            d["meta"] = json.loads(text)
        return d
    d = read_json(path)
    if not isinstance(d, dict):
        raise RecordingError(path, "a truth file must be a JSON object")
    return {k: (v if k == "meta" else np.asarray(v, float)) for k, v in d.items()}


PLAUSIBLE: dict[str, tuple[float, float]] = {
    "accel_noise_density": (0.0, 0.1),  # (m/s^2)/sqrt(Hz); phones ~0.002 (200 ug/sqrt(Hz))
    "gyro_noise_density": (0.0, 0.01),  # (rad/s)/sqrt(Hz); phones ~1e-4 (0.006 deg/s/sqrt(Hz))
    "accel_bias_sigma": (0.0, 2.0),  # m/s^2 (~0.2 g)
    "gyro_bias_sigma": (0.0, 0.5),  # rad/s (~30 deg/s)
    "accel_bias_instability": (0.0, 1.0),  # m/s^2
    "gyro_bias_instability": (0.0, 0.1),  # rad/s
    "accel_bias_tau": (0.1, 1e7),  # s
    "gyro_bias_tau": (0.1, 1e7),  # s
    "accel_rate_random_walk": (0.0, 1.0),  # (m/s^3)/sqrt(Hz)
    "gyro_rate_random_walk": (0.0, 0.1),  # (rad/s^2)/sqrt(Hz)
    "accel_scale_sigma": (0.0, 0.2),
    "gyro_scale_sigma": (0.0, 0.2),
    "accel_misalignment_sigma": (0.0, 0.2),  # rad
    "gyro_misalignment_sigma": (0.0, 0.2),  # rad
    "accel_resolution": (0.0, 1.0),  # m/s^2 per LSB
    "gyro_resolution": (0.0, 0.1),  # rad/s per LSB
    "accel_rate_hz": (1.0, 10_000.0),
    "gyro_rate_hz": (1.0, 10_000.0),
    "output_rate_hz": (0.0, 10_000.0),
    "accel_bias_temp_coeff": (0.0, 0.1),  # (m/s^2)/K
    "gyro_bias_temp_coeff": (0.0, 0.01),  # (rad/s)/K
    "accel_scale_temp_coeff": (0.0, 0.01),  # 1/K
    "gyro_scale_temp_coeff": (0.0, 0.01),  # 1/K
    "accel_full_scale": (0.0, 5000.0),  # m/s^2
    "gyro_full_scale": (0.0, 200.0),  # rad/s
    "gyro_time_offset": (-1.0, 1.0),  # s
    "accel_gyro_offset": (-0.5, 0.5),  # s; phones: within +-0.1 s
    "accel_gyro_offset_sigma": (0.0, 0.5),  # s
    "lever_arm_sigma": (0.0, 0.5),  # m; phones: a few cm
    "temperature_ref": (-60.0, 150.0),  # degC
}
"""Plausible range of each numeric profile field for a MEMS IMU, in the profile's SI units.

Far wider than any phone or consumer IMU datasheet (phones: accelerometer noise 100-400
ug/sqrt(Hz), gyro 0.004-0.01 deg/s/sqrt(Hz), turn-on bias <= 50 mg / 1 deg/s); a value outside is a
typo or a unit slip (deg for rad, a failed fit), and would make the filter diverge."""
PLAUSIBLE_VECTOR = {"accel_bias_fixed": 20.0, "gyro_bias_fixed": 5.0, "lever_arm": 0.5}


def check_profile_values(profile, where: str) -> None:
    """Refuse a profile value outside :data:`PLAUSIBLE` with one line naming the field, value and range.

    Args:
        profile: a :class:`phonenav.imu.SensorProfile`.
        where: the file named in the message.
    """
    for name, (lo, hi) in PLAUSIBLE.items():
        v = getattr(profile, name, None)
        if v is None:
            continue
        v = float(v)
        if not (math.isfinite(v) and lo <= v <= hi):
            unit = _unit_of(name)
            raise RecordingError(where, f"implausible sensor profile value {name} = {v:g} {unit} "
                                        f"(want {lo:g} .. {hi:g} {unit})")
    for name, hi in PLAUSIBLE_VECTOR.items():
        v = getattr(profile, name, None)
        if v is not None and not all(math.isfinite(float(x)) and abs(float(x)) <= hi for x in v):
            raise RecordingError(where, f"implausible sensor profile value {name} = {list(v)} "
                                        f"(want |each| <= {hi:g} {_unit_of(name)})")


def _unit_of(name: str) -> str:
    unit = UNITS.get(name, "")
    return "" if unit == "1" else unit
