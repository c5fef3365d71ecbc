"""Writers: phonenav's own CSV (an exact round trip) and exports in the layout of phyphox and
Sensor Logger (for tests, simulations and demos)."""

from __future__ import annotations

import json
import os

import numpy as np

from ..data import ImuData, RecordingError
from .native import _MAGIC
from .profile import jsonable

_HEADER_DROP = ("streams", "true_errors")
_HEADER_MAX_CHARS = 4096


def _header_meta(meta: dict) -> dict:
    """The JSON-able metadata worth a header line: big values (raw streams, true errors) dropped."""
    out = {}
    for k, v in meta.items():
        if k in _HEADER_DROP:
            continue
        j = jsonable(v)
        if k not in ("notes", "warnings", "notices") and len(json.dumps(j, separators=(",", ":"))) > _HEADER_MAX_CHARS:
            continue
        out[str(k)] = j
    return out


def _rate(t: np.ndarray) -> float:
    return float(1.0 / np.median(np.diff(t)))


def _streams_of(imu: ImuData, streams: dict | None):
    s = streams or {}
    ta, a = s.get("accel", (imu.t, imu.accel))
    tg, w = s.get("gyro", (imu.t, imu.gyro))
    return np.asarray(ta, float), np.asarray(a, float), np.asarray(tg, float), np.asarray(w, float)


class _Out:
    """Write named text files into a folder or a zip."""

    def __init__(self, path: str):
        import zipfile

        self.path = path
        self.zip = zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) if path.lower().endswith(".zip") else None
        if self.zip is None:
            os.makedirs(path, exist_ok=True)

    def write(self, name: str, text: str) -> None:
        if self.zip is not None:
            self.zip.writestr(name, text)
        else:
            full = os.path.join(self.path, name)
            os.makedirs(os.path.dirname(full), exist_ok=True)
            with open(full, "w", newline="") as fh:
                fh.write(text)

    def close(self) -> None:
        if self.zip is not None:
            self.zip.close()


def _fmt_rows(cols: list[np.ndarray], fmt: str, delim: str = ",") -> str:
    """Rows of ``fmt``-formatted numbers (one C-level % over the whole array)."""
    arr = np.column_stack(cols)
    row = delim.join([fmt] * arr.shape[1]) + "\n"
    return (row * arr.shape[0]) % tuple(arr.ravel().tolist())


def _java_sci(text: str) -> str:
    """'1.531604165E-02' -> '1.531604165E-2' (Java DecimalFormat 0.000000000E0)."""
    return text.replace("E+0", "E").replace("E-0", "E-").replace("E+", "E")


def write_recording(path, imu: ImuData, fmt: str = "phonenav", *, streams: dict | None = None,
                    start_time_unix: float = 1.7e9, device: str | None = None, platform: str = "android") -> None:
    """Write ``imu`` as ``fmt``: 'phonenav' (a .csv file, or a folder holding imu.csv; exact round trip),
    'phyphox' (zip or folder: Accelerometer.csv + Gyroscope.csv + meta/, as the app exports a simple
    experiment) or 'sensorlogger' (zip or folder: TotalAcceleration.csv, Gyroscope.csv, Metadata.csv;
    Android layout). ``streams={"accel": (t, xyz), "gyro": (t, xyz)}`` gives separately clocked streams
    for the app formats (default: ``imu.t`` for both).

    The phonenav header carries the small metadata only (source, device, rates, units, notes,
    warnings, notices, profile name...): simulation internals (``streams``, ``true_errors``, any
    value over 4 kB as JSON) are left out, so the header stays a few kB whatever the duration.

    Args:
        path: the file (``.csv``), folder or ``.zip`` to write.
        imu: the recording.
        fmt: 'phonenav', 'phyphox' or 'sensorlogger'.
        streams: separately clocked ``{"accel": (t, xyz), "gyro": (t, xyz)}`` for the app formats.
        start_time_unix: the recording's start, Unix s (app formats).
        device: device name written into the app's metadata.
        platform: 'android' or 'ios' (phyphox header style).
    """
    path = os.fspath(path)
    if fmt == "phonenav":
        meta = dict(imu.meta)
        if imu.notices:
            meta["notices"] = [n.to_dict() for n in imu.notices]
        if imu.bridged:
            meta["bridged"] = [list(b) for b in imu.bridged]
        meta["units"] = {"t": "s", "accel": "m/s^2", "gyro": "rad/s", "temperature": "degC"}
        meta.setdefault("rate_hz", imu.rate_hz)
        header = _MAGIC + " " + json.dumps(_header_meta(meta), separators=(",", ":")) + "\n"
        names = "t,ax,ay,az,gx,gy,gz" + (",temperature" if imu.temperature is not None else "")
        cols = [imu.t, imu.accel, imu.gyro] + ([imu.temperature] if imu.temperature is not None else [])
        body = _fmt_rows(cols, "%.17g")
        if not path.lower().endswith(".csv"):
            os.makedirs(path, exist_ok=True)
            path = os.path.join(path, "imu.csv")
        else:
            os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
        with open(path, "w", newline="") as fh:
            fh.write(header + names + "\n" + body)
        return
    ta, a, tg, w = _streams_of(imu, streams)
    if fmt == "phyphox":
        out = _Out(path)
        ios = platform == "ios"
        for name, t, xyz, label, unit in (("Accelerometer", ta, a, "Acceleration", "m/s^2"),
                                          ("Gyroscope", tg, w, "Gyroscope", "rad/s")):
            axes = [f"{ax.upper()} ({unit})" if ios else f"{label} {ax} ({unit})" for ax in "xyz"]
            head = ",".join(f'"{h}"' for h in ["Time (s)"] + axes) + "\n"
            out.write(f"{name}.csv", head + _java_sci(_fmt_rows([t, xyz], "%.9E")))
        model, brand = (device or ("iPhone13,4" if ios else "Pixel 7")), ("Apple" if ios else "Google")
        rows = [("version", "1.1.16"), ("build", "11183"), ("fileFormat", "1.17"), ("deviceModel", model),
                ("deviceBrand", brand), ("deviceRelease", "17.4" if ios else "14")]
        out.write("meta/device.csv", '"property","value"\n' + "".join(f'"{k}","{v}"\n' for k, v in rows))
        import time as _time_mod

        text = _time_mod.strftime("%Y-%m-%d %H:%M:%S", _time_mod.gmtime(start_time_unix)) + ".000 UTC+00:00"
        out.write("meta/time.csv", '"event","experiment time","system time","system time text"\n'
                  f'"START",0.000000000000000E0,{_java_sci(f"{start_time_unix:.15E}")},"{text}"\n')
        out.close()
        return
    if fmt == "sensorlogger":
        out = _Out(path)
        t0 = min(ta[0], tg[0])
        epoch_ns = int(round(start_time_unix * 1e9))
        for name, t, xyz in (("TotalAcceleration", ta, a), ("Gyroscope", tg, w)):
            ns = epoch_ns + np.round((t - t0) * 1e9).astype(np.int64)
            vals = np.column_stack([(ns - epoch_ns) * 1e-9 + 0.011, xyz[:, ::-1]]).tolist()
            body = ("%d,%r,%r,%r,%r\n" * len(ns)) % tuple(v for k, r in zip(ns.tolist(), vals) for v in (k, *r))
            out.write(f"{name}.csv", "time,seconds_elapsed,z,y,x\n" + body)
        rate_ms = 1000.0 / _rate(ta)
        out.write("Metadata.csv", "version,device name,recording epoch time,recording time,recording timezone,"
                  "platform,appVersion,device id,sensors,sampleRateMs,standardisation\n"
                  f"3,{device or 'SM-S926U1'},{epoch_ns // 1_000_000},2024-02-11_15-02-01,UTC,android,1.28,"
                  f"phonenav,TotalAcceleration|Gyroscope,{rate_ms:.0f},false\n")
        out.close()
        return
    raise RecordingError(path, f"cannot write format {fmt!r} (phonenav, phyphox, sensorlogger)")
