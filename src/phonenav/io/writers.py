"""Writers: phonenav's own CSV (an exact round trip) and exports in the layout of phyphox and
Sensor Logger (for tests, simulations and demos)."""

from __future__ import annotations

import contextlib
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
    """Write named text files into a folder or a zip, appearing under ``path`` only when complete
    (a zip through :func:`~phonenav.io.outputs.atomic_file`, a folder through
    :func:`~phonenav.io.outputs.staged_folder`)."""

    def __init__(self, path: str):
        import zipfile

        from .outputs import atomic_file, staged_folder

        self.path = path
        self._stack = contextlib.ExitStack()
        if path.lower().endswith(".zip"):
            fh = self._stack.enter_context(atomic_file(path, "wb"))
            self.zip = zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED)
            self.root = None
        else:
            self.zip = None
            self.root = self._stack.enter_context(staged_folder(path))

    def write(self, name: str, text: str) -> None:
        if self.zip is not None:
            self.zip.writestr(name, text)
        else:
            full = os.path.join(self.root, name)
            os.makedirs(os.path.dirname(full), exist_ok=True)
            with open(full, "w", newline="") as fh:
                fh.write(text)

    def close(self) -> None:
        if self.zip is not None:
            self.zip.close()
        self._stack.close()

    def abort(self, exc) -> None:
        """Drop what was written (the final path stays as it was)."""
        if self.zip is not None:
            try:
                self.zip.close()  # before its file goes, or the ZipFile complains when collected
            except Exception:  # noqa: BLE001 - a member cut in half: the temporary file is dropped anyway
                self.zip.fp = None
        self._stack.__exit__(type(exc), exc, exc.__traceback__)


def _fmt_rows(cols: list[np.ndarray], fmt: str, delim: str = ",") -> str:
    """Rows of ``fmt``-formatted numbers (one C-level % over the whole array)."""
    arr = np.column_stack(cols)
    row = delim.join([fmt] * arr.shape[1]) + "\n"
    return (row * arr.shape[0]) % tuple(arr.ravel().tolist())


def _java_sci(text: str) -> str:
    """'1.531604165E-02' -> '1.531604165E-2' (Java DecimalFormat 0.000000000E0)."""
    return text.replace("E+0", "E").replace("E-0", "E-").replace("E+", "E")


#: meta/device.csv of a simulated phyphox export (a recording from the app carries the phone's own).
SIMULATED_DEVICE = {"android": {"version": "1.1.16", "build": "11183", "fileFormat": "1.17", "deviceModel": "Pixel 7",
                                "deviceBrand": "Google", "deviceRelease": "14"},
                    "ios": {"version": "1.1.16", "build": "11183", "fileFormat": "1.17", "deviceModel": "iPhone13,4",
                            "deviceBrand": "Apple", "deviceRelease": "17.4"}}

#: Longest metadata value written into meta/device.csv, characters.
_META_MAX_CHARS = 200


def _csv_cell(value) -> str:
    text = str(value).replace("\r", " ").replace("\n", " ")[:_META_MAX_CHARS]
    return '"' + text.replace('"', '""') + '"'


def phyphox_device_csv(device: dict) -> str:
    """meta/device.csv of a phyphox export: one ``"property","value"`` row per key of ``device``
    (what the phone's ``/meta`` answered; values flattened to one line of at most 200 characters).

    Args:
        device: property -> value.
    """
    rows = "".join(f"{_csv_cell(k)},{_csv_cell(v)}\n" for k, v in device.items()
                   if isinstance(v, (str, int, float, bool)) and not isinstance(k, bool))
    return '"property","value"\n' + rows


def phyphox_time_csv(start_time_unix: float) -> str:
    """meta/time.csv of a phyphox export: the START event at experiment time 0.

    Args:
        start_time_unix: the experiment's start, Unix s.
    """
    import time as _time_mod

    text = _time_mod.strftime("%Y-%m-%d %H:%M:%S", _time_mod.gmtime(start_time_unix)) + ".000 UTC+00:00"
    return ('"event","experiment time","system time","system time text"\n'
            f'"START",0.000000000000000E0,{_java_sci(f"{start_time_unix:.15E}")},"{text}"\n')


#: phyphox's CSV file, column label and unit of each stream.
PHYPHOX_STREAMS = {"accel": ("Accelerometer", "Acceleration", "m/s^2"), "gyro": ("Gyroscope", "Gyroscope", "rad/s")}


def phyphox_header(role: str, ios: bool) -> str:
    """The header line of phyphox's Accelerometer.csv / Gyroscope.csv (Android or iOS style).

    Args:
        role: ``"accel"`` or ``"gyro"``.
        ios: the iOS app's labels (``X (m/s^2)``) instead of Android's (``Acceleration x (m/s^2)``).
    """
    _, label, unit = PHYPHOX_STREAMS[role]
    axes = [f"{ax.upper()} ({unit})" if ios else f"{label} {ax} ({unit})" for ax in "xyz"]
    return ",".join(f'"{h}"' for h in ["Time (s)"] + axes) + "\n"


def phyphox_rows(t: np.ndarray, xyz: np.ndarray) -> str:
    """Data rows as phyphox writes them (Java ``0.000000000E0``: 10 significant digits).

    Args:
        t: (N,) times, s.
        xyz: (N, 3) values.
    """
    return _java_sci(_fmt_rows([np.asarray(t, float), np.asarray(xyz, float)], "%.9E"))


def write_recording(path, imu: ImuData, fmt: str = "phonenav", *, streams: dict | None = None,
                    start_time_unix: float = 1.7e9, device: str | None = None, platform: str = "android",
                    device_meta: dict | None = None) -> None:
    """Write ``imu`` as ``fmt``: 'phonenav' (a .csv file, or a folder holding imu.csv; exact round trip),
    'phyphox' (zip or folder: Accelerometer.csv + Gyroscope.csv + meta/, as the app exports a simple
    experiment) or 'sensorlogger' (zip or folder: TotalAcceleration.csv, Gyroscope.csv, Metadata.csv;
    Android layout). ``streams={"accel": (t, xyz), "gyro": (t, xyz)}`` gives separately clocked streams
    for the app formats (default: ``imu.t`` for both).

    The output appears under ``path`` only when complete (:mod:`phonenav.io.outputs`): an
    interrupted write leaves no half-written file or folder there.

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
        device_meta: phyphox: the phone's own ``/meta`` (property -> value) for meta/device.csv
            (default: a simulated phone's, :data:`SIMULATED_DEVICE`).
    """
    from .outputs import as_path, atomic_file

    path = as_path(path)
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
            path = os.path.join(path, "imu.csv")
        with atomic_file(path, "w", newline="") as fh:
            fh.write(header + names + "\n" + body)
        return
    if fmt not in ("phyphox", "sensorlogger"):
        raise RecordingError(path, f"cannot write format {fmt!r} (phonenav, phyphox, sensorlogger)")
    ta, a, tg, w = _streams_of(imu, streams)
    out = _Out(path)
    try:
        if fmt == "phyphox":
            ios = platform == "ios"
            for role, t, xyz in (("accel", ta, a), ("gyro", tg, w)):
                out.write(f"{PHYPHOX_STREAMS[role][0]}.csv", phyphox_header(role, ios) + phyphox_rows(t, xyz))
            dev = dict(device_meta) if device_meta else dict(SIMULATED_DEVICE["ios" if ios else "android"])
            if device:
                dev["deviceModel"] = device
            out.write("meta/device.csv", phyphox_device_csv(dev))
            out.write("meta/time.csv", phyphox_time_csv(start_time_unix))
        else:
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
    except BaseException as exc:
        out.abort(exc)
        raise
    out.close()


class PhyphoxJournal:
    """A phyphox export folder written as the samples arrive, finished into the phyphox zip.

    Live recording journals what it receives here (Accelerometer.csv and Gyroscope.csv appended
    row by row, meta/device.csv and meta/time.csv at the start), so that the data are on disk
    as they come: if the process is killed, the folder is a phyphox export that ``phonenav
    measure`` reads (a last row cut short is warned and skipped). :meth:`finish` writes the zip
    atomically and removes the folder.

    Args:
        folder: the journal folder (must not exist).
        device_meta: the phone's ``/meta`` (property -> value) for meta/device.csv.
        start_time_unix: the experiment's start, Unix s (meta/time.csv; :meth:`set_start` updates it).
        ios: write the iOS app's column labels.
        sync_s: fsync the data files at most this often, s.
    """

    def __init__(self, folder: str, device_meta: dict | None, start_time_unix: float, ios: bool = False,
                 sync_s: float = 1.0):
        import time as _time_mod

        from .outputs import write_text

        self.folder = folder
        self.ios = ios
        self.sync_s = sync_s
        self.counts = {"accel": 0, "gyro": 0}
        self.device_meta = dict(device_meta or {})
        self._clock = _time_mod.monotonic
        try:
            os.makedirs(os.path.join(folder, "meta"))
            write_text(os.path.join(folder, "meta", "device.csv"), phyphox_device_csv(self.device_meta), newline="")
            write_text(os.path.join(folder, "meta", "time.csv"), phyphox_time_csv(start_time_unix), newline="")
            self.files = {}
            for role in ("accel", "gyro"):
                fh = open(os.path.join(folder, PHYPHOX_STREAMS[role][0] + ".csv"), "w", newline="", encoding="utf-8")
                fh.write(phyphox_header(role, ios))
                self.files[role] = fh
        except OSError as exc:
            raise RecordingError(folder, f"cannot write the journal ({exc.strerror or exc})") from None
        self._synced = self._clock()

    def append(self, role: str, t: np.ndarray, xyz: np.ndarray) -> None:
        """Append samples of ``role`` (``"accel"`` or ``"gyro"``): rows written and flushed at once.

        Args:
            role: the stream.
            t: (n,) times, s.
            xyz: (n, 3) values.
        """
        if not len(t):
            return
        fh = self.files[role]
        fh.write(phyphox_rows(t, xyz))
        fh.flush()
        self.counts[role] += len(t)
        if self._clock() - self._synced > self.sync_s:
            self.sync()

    def sync(self) -> None:
        """Flush the data files to disk (fsync)."""
        for fh in self.files.values():
            if not fh.closed:
                fh.flush()
                os.fsync(fh.fileno())
        self._synced = self._clock()

    def set_start(self, start_time_unix: float) -> None:
        """Rewrite meta/time.csv with the experiment's start, Unix s.

        Args:
            start_time_unix: when the experiment started, Unix s.
        """
        from .outputs import write_text

        write_text(os.path.join(self.folder, "meta", "time.csv"), phyphox_time_csv(start_time_unix), newline="")

    def close(self) -> None:
        """Flush, fsync and close the data files."""
        for fh in self.files.values():
            if not fh.closed:
                fh.flush()
                os.fsync(fh.fileno())
                fh.close()

    def finish(self, path: str) -> None:
        """Write the journal as the phyphox zip ``path`` (atomically) and remove the folder.

        Args:
            path: the zip to write (a name without ``.zip``: the folder is renamed there instead).
        """
        import shutil
        import zipfile

        from .outputs import atomic_file

        self.close()
        if not path.lower().endswith(".zip"):
            os.rename(self.folder, path)
            return
        with atomic_file(path, "wb") as fh, zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as z:
            for name in ("Accelerometer.csv", "Gyroscope.csv", "meta/device.csv", "meta/time.csv"):
                z.write(os.path.join(self.folder, *name.split("/")), name)
        shutil.rmtree(self.folder, ignore_errors=True)
