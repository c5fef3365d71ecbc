"""A fake phone running phyphox's remote interface, for tests and the live benchmark.

It serves ``/config``, ``/meta``, ``/time``, ``/control`` and ``/get`` on 127.0.0.1 with the
semantics of either app's server (read from phyphox-android ``RemoteServer.java`` and phyphox-ios
``ExperimentWebServer.swift``), replaying recorded streams:

===========================  ======================================  ======================================
                             ``platform="android"``                  ``platform="ios"``
===========================  ======================================  ======================================
numbers                      ``0.#######E0`` (8 significant digits)  JSON doubles (every digit)
threshold ``T=12.3``         raised by ``10^floor(log10(|thr|/1e7))``  raised the same, without the ``abs``
                                                                     (a negative threshold matches nothing)
``T=`` (empty)               ``single``: the last value              ``single``: the last value
after a clear                every non-empty request ``full`` once   only the literal ``partial`` ``full``
bad threshold text           HTTP 400                                taken as -inf (everything)
a parameter twice            the first counts                        the last counts
session id                   changes when an experiment is loaded    the same (server start)
start / stop                 applied on a 400 ms loop                applied at once
===========================  ======================================  ======================================

The phone's clock is either real time (``speed`` x wall clock since the start) or stepped: each
``/get`` while measuring reveals ``step_s`` more seconds of data (deterministic tests; the 400 ms
loop then runs on the same stepped time).

Faults: ``drop`` (set of /get numbers answered by closing the connection), ``stall`` (/get numbers
answered after ``stall_s``), ``restart_at`` (the /get number at which an experiment is loaded: new
session id, data cleared, time from 0, the streams switch to ``after_restart``), ``clear_at``
(the /get number at which the data are cleared as by the trash button: same session, time from 0,
streams ``after_restart``), ``trickle`` (path -> bytes per second: the answer dribbles out),
``huge`` (path -> bytes: an answer that large), ``invalid`` (path -> the text answered instead),
``shrink`` (every n-th /get answers ``full``, lagging by a random number of samples),
``clock_back`` (``(t, jump)``: after experiment time ``t`` the stamps are ``jump`` s lower),
``meta`` (the ``/meta`` object, or any JSON value).
"""

from __future__ import annotations

import json
import math
import threading
import time
import urllib.parse
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np

ANDROID_META = {"version": "1.2.0", "build": "1020009", "fileFormat": "1.19", "deviceModel": "Pixel 7",
                "deviceBrand": "Google", "deviceBoard": "panther", "deviceManufacturer": "Google",
                "deviceBaseOS": "", "deviceCodename": "REL", "deviceRelease": "14"}
IOS_META = {"version": "1.1.15", "build": "10115", "fileFormat": "1.16", "deviceModel": "iPhone14,5",
            "deviceBrand": "Apple", "deviceRelease": "17.4.1"}


def java_format(v: float) -> str:
    """Java DecimalFormat('0.#######E0') of ``v``, as phyphox-android writes numbers: '1.2345678E1', '0E0'."""
    if not math.isfinite(v):
        return "null"  # phyphox writes NaN and infinities as JSON null
    if v == 0:
        return "0E0"
    mant, exp = f"{v:.7E}".split("E")
    mant = mant.rstrip("0").rstrip(".")
    return f"{mant}E{int(exp)}"


def swift_format(v: float) -> str:
    """A double as JSONSerialization writes it on iOS (every digit; null for NaN and infinities)."""
    return repr(float(v)) if math.isfinite(v) else "null"


def nudge(threshold: float, ios: bool = False) -> float:
    """phyphox's threshold raise: ``+10^floor(log10(|thr| / 1e7))`` (iOS: without the abs, so a
    negative threshold becomes NaN; a zero threshold stays zero)."""
    if not math.isfinite(threshold):
        return threshold
    if threshold == 0:
        return 0.0
    if ios and threshold < 0:
        return math.nan
    return threshold + 10 ** math.floor(math.log10(abs(threshold) / 1e7))


class FakePhone:
    """The phone's state: experiment buffers, clock, faults.

    Args:
        streams: ``{"accel": (t, xyz), "gyro": (t, xyz)}``, experiment time from 0.
        platform: ``"android"`` or ``"ios"`` (the server semantics above).
        step_s: seconds of data revealed per /get (None: real time).
        speed: real-time factor (real-time mode).
        drop: /get numbers (1-based) answered by a dropped connection.
        stall: /get numbers answered late (after ``stall_s``).
        stall_s: how late, s.
        restart_at: /get number at which an experiment is (re)loaded.
        clear_at: /get number at which the data are cleared.
        after_restart: the streams after ``restart_at`` or ``clear_at`` (default: the same streams).
        sensors: phyphox sensor names of the accel and gyro inputs.
        start_delay_s: how long after /control?cmd=start (or stop) the phone applies it, s
            (default: Android 0.4, iOS 0).
        trickle: path -> bytes per second.
        huge: path -> answer size, bytes.
        invalid: path -> text answered instead (HTTP 200).
        shrink: every ``shrink``-th /get answers full and lags by up to 50 samples (0: never).
        clock_back: ``(t, jump)`` s.
        meta: the /meta answer (default: the platform's).
        seed: seed of the shrink lags.
        on_clear: the streams after a ``/control?cmd=clear`` (default: the same streams).
        unannounced: paths whose ``huge`` answer has no Content-Length (its end is the closed connection).
    """

    BUFFERS = {"accel": ("acc_time", "accX", "accY", "accZ"), "gyro": ("gyr_time", "gyrX", "gyrY", "gyrZ")}

    def __init__(self, streams, platform="android", step_s=None, speed=1.0, drop=(), stall=(), stall_s=3.0,
                 restart_at=None, clear_at=None, after_restart=None, sensors=("accelerometer", "gyroscope"),
                 start_delay_s=None, trickle=None, huge=None, invalid=None, shrink=0, clock_back=None, meta=None,
                 seed=0, on_clear=None, unannounced=()):
        assert platform in ("android", "ios")
        self.platform = platform
        self.ios = platform == "ios"
        self.streams = streams
        self.step_s, self.speed = step_s, speed
        self.drop, self.stall, self.stall_s = set(drop), set(stall), stall_s
        self.restart_at, self.clear_at = restart_at, clear_at
        self.after_restart = after_restart if after_restart is not None else streams
        self.on_clear = on_clear
        self.unannounced = set(unannounced)
        self.sensors = sensors
        self.start_delay_s = (0.0 if self.ios else 0.4) if start_delay_s is None else start_delay_s
        self.trickle, self.huge, self.invalid = dict(trickle or {}), dict(huge or {}), dict(invalid or {})
        self.shrink, self.clock_back = shrink, clock_back
        self.meta = (IOS_META if self.ios else ANDROID_META) if meta is None else meta
        self.rng = np.random.default_rng(seed)
        self.session = "a1b2c3"
        self._measuring = False
        self._pending = None  # (wall time, measuring) of a start/stop not applied yet
        self.gets = 0
        self.phone_time = 0.0
        self.started_wall = None
        self.force_full = False
        self.time_events: list[dict] = []
        self.lock = threading.Lock()
        self.log: list[str] = []
        self.closing = threading.Event()

    # -- the experiment's state -------------------------------------------------------------
    def _clock(self) -> float:
        """What the 400 ms loop runs on: wall time, or in stepped mode the /get count x step_s."""
        return self.gets * self.step_s if self.step_s is not None else time.perf_counter()

    def _apply_pending(self) -> None:
        if self._pending is not None and self._clock() >= self._pending[0] - 1e-9:
            _, on = self._pending
            self._pending = None
            self._set_measuring(on)

    def _set_measuring(self, on: bool) -> None:
        if on and not self._measuring:
            self._measuring = True
            self.started_wall = time.perf_counter() - self.phone_time / self.speed
            self.time_events.append({"event": "START", "experimentTime": self.phone_time,
                                     "systemTime": 1.7e9 + self.phone_time})
        elif not on and self._measuring:
            self.phone_time = self.now()
            self._measuring = False
            self.time_events.append({"event": "PAUSE", "experimentTime": self.phone_time,
                                     "systemTime": 1.7e9 + self.phone_time})

    @property
    def measuring(self) -> bool:
        self._apply_pending()
        return self._measuring

    @measuring.setter
    def measuring(self, on: bool) -> None:
        self._set_measuring(on)

    def command(self, on: bool) -> None:
        """A remote start (True) or stop (False), applied after ``start_delay_s``."""
        if self.start_delay_s <= 0:
            self._set_measuring(on)
        else:
            self._pending = (self._clock() + self.start_delay_s, on)

    def now(self) -> float:
        """The phone's experiment time, s."""
        if self.step_s is not None or not self._measuring or self.started_wall is None:
            return self.phone_time
        return (time.perf_counter() - self.started_wall) * self.speed

    def clear(self, streams=None) -> None:
        """The trash button: data gone, time from 0, session unchanged."""
        self.streams = streams if streams is not None else self.streams
        self.phone_time = 0.0
        self.started_wall = time.perf_counter() if self._measuring else None
        self.force_full = True
        self.time_events = ([{"event": "START", "experimentTime": 0.0, "systemTime": 1.7e9}] if self._measuring else [])

    def restart(self) -> None:
        """An experiment loaded: a new session id, the data cleared."""
        self.session = "d4e5f6" if self.session != "d4e5f6" else "g7h8i9"
        self.clear(self.after_restart)

    def buffers(self) -> dict[str, np.ndarray]:
        """Every buffer's values measured up to now (with ``clock_back`` applied to the time buffers)."""
        self._apply_pending()
        out = {}
        tn = self.now()
        for role, (t, xyz) in self.streams.items():
            k = int(np.searchsorted(t, tn, side="right")) if tn > 0 else 0
            names = self.BUFFERS[role]
            tt = t[:k]
            if self.clock_back is not None:
                at, jump = self.clock_back
                tt = np.where(tt > at, tt - jump, tt)
            out[names[0]] = tt
            for j in range(3):
                out[names[j + 1]] = xyz[:k, j]
        return out

    # -- the answers ------------------------------------------------------------------------
    def config(self) -> dict:
        inputs = []
        for role, sensor in zip(("accel", "gyro"), self.sensors):
            t, x, y, z = self.BUFFERS[role]
            inputs.append({"source": sensor, "outputs": [{"x": x}, {"y": y}, {"z": z}, {"t": t}]})
        bufs = [{"name": n, "size": 0} for role in ("accel", "gyro") for n in self.BUFFERS[role]]
        return {"crc32": "1234abcd", "title": "phonenav: measure an object", "localTitle": "phonenav: measure an object",
                "category": "phonenav", "localCategory": "phonenav", "buffers": bufs, "inputs": inputs,
                "export": []}

    def _requests(self, params):
        """(name, value) pairs as the app's server sees them (Android: first wins; iOS: last wins)."""
        seen = {}
        for name, value in params:
            if self.ios or name not in seen:
                seen[name] = value
        return list(seen.items())

    def get(self, params: list[tuple[str, str]]) -> tuple[int, str]:
        """(HTTP status, body) of a /get."""
        bufs = self.buffers()
        fmt = swift_format if self.ios else java_format
        forced = self.force_full
        self.force_full = False
        shrink = self.shrink and self.gets % self.shrink == 0
        parts = []
        for name, value in self._requests(params):
            if name not in bufs:
                continue
            data = bufs[name]
            if value == "":
                if len(data):
                    v = float(data[-1])
                    vals = [fmt(v) if math.isfinite(v) or not self.ios else json.dumps(str(v))]
                else:
                    vals = ["null"]
                mode = "single"
            elif value == "full" or (forced and (not self.ios or value == "partial")) or shrink:
                lag = int(self.rng.integers(0, 50)) if shrink else 0
                vals, mode = [fmt(float(v)) for v in data[: max(len(data) - lag, 0)]], "full"
            else:
                thr_text, _, ref = value.partition("|")
                try:
                    thr = float(thr_text)
                except ValueError:
                    if not self.ios:
                        return 400, '{"error": "Invalid threshold."}'
                    thr = -math.inf
                if ref and ref not in bufs:
                    return 400, '{"error": "Unknown reference buffer."}'
                ref_data = bufs[ref] if ref else data
                n = min(len(data), len(ref_data))
                limit = nudge(thr, self.ios)
                sel = np.flatnonzero(ref_data[:n] > limit)
                if not self.ios:  # Android skips only values <= threshold: NaN references pass
                    sel = np.flatnonzero(~(ref_data[:n] <= limit))
                vals, mode = [fmt(float(data[i])) for i in sel], "partial"
            parts.append(f'"{name}":{{"size":0,"updateMode":"{mode}", "buffer":[{",".join(vals)}]}}')
        status = (f'"session":"{self.session}", "measuring":{str(self.measuring).lower()}, "timedRun":false, '
                  '"countDown":0')
        return 200, '{"buffer":{\n' + ",\n".join(parts) + "\n},\n\"status\":{\n" + status + "\n}\n}\n"


class _Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"

    def log_message(self, *args):  # quiet
        pass

    def _send(self, text, code: int = 200) -> None:
        ph = self.server.phone
        path = urllib.parse.urlsplit(self.path).path
        body = text.encode() if isinstance(text, str) else text
        self.send_response(code)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Connection", "close")
        self.end_headers()
        rate = ph.trickle.get(path)
        if rate:
            for k in range(len(body)):
                if ph.closing.wait(1.0 / rate):
                    return
                self.wfile.write(body[k:k + 1])
                self.wfile.flush()
            return
        self.wfile.write(body)

    def _send_huge(self, n: int, announce: bool = True) -> None:
        head = b'{"buffer":{"acc_time":{"size":0,"updateMode":"full","buffer":['
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        if announce:
            self.send_header("Content-Length", str(n))
        self.send_header("Connection", "close")
        self.end_headers()
        self.wfile.write(head)
        block = b"1.0," * (1 << 18)
        sent = len(head)
        while sent < n and not self.server.phone.closing.is_set():
            piece = block[: n - sent]
            self.wfile.write(piece)
            sent += len(piece)

    def do_GET(self):  # noqa: N802 (http.server's name)
        self.close_connection = True
        url = urllib.parse.urlsplit(self.path)
        params = urllib.parse.parse_qsl(url.query, keep_blank_values=True)
        ph = self.server.phone
        try:
            with ph.lock:
                ph.log.append(self.path)
                if url.path in ph.huge:
                    n = ph.huge[url.path]
                    text = None
                elif url.path in ph.invalid:
                    text, n = ph.invalid[url.path], None
                    if url.path == "/get":
                        ph.gets += 1
                else:
                    n = None
                    text = self._answer(ph, url, params)
                    if text is False:
                        self.connection.shutdown(2)
                        return None
            if n is not None:
                return self._send_huge(n, url.path not in ph.unannounced)
            code, text = text if isinstance(text, tuple) else (200, text)
            stall = url.path == "/get" and ph.gets in ph.stall
            if stall:
                time.sleep(ph.stall_s)
            self._send(text, code)
        except OSError:
            pass

    def _answer(self, ph, url, params):
        if url.path == "/config":
            return json.dumps(ph.config())
        if url.path == "/meta":
            return json.dumps(ph.meta)
        if url.path == "/time":
            return json.dumps(ph.time_events)
        if url.path == "/control":
            cmd = dict(params).get("cmd")
            if cmd == "start":
                ph.command(True)
            elif cmd == "stop":
                ph.command(False)
            elif cmd == "clear":
                ph.clear(ph.on_clear)
            return '{"result": true}' if cmd in ("start", "stop", "clear") else '{"result": false}'
        if url.path != "/get":
            return 404, '{"error": "not found"}'
        ph.gets += 1
        n = ph.gets
        if ph.restart_at == n:
            ph.restart()
        if ph.clear_at == n:
            ph.clear(ph.after_restart)
        if ph.step_s is not None and ph.measuring:
            ph.phone_time += ph.step_s
        if n in ph.drop:
            return False
        return ph.get(params)


class FakePhyphoxServer:
    """The fake phone's HTTP server on 127.0.0.1 (a free port) in a daemon thread; a context manager.

    Args:
        phone: the :class:`FakePhone` to serve.
    """

    def __init__(self, phone: FakePhone):
        self.phone = phone
        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), _Handler)
        self.httpd.daemon_threads = True
        self.httpd.phone = phone
        self.port = self.httpd.server_address[1]
        self.thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)

    @property
    def address(self) -> str:
        return f"127.0.0.1:{self.port}"

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.phone.closing.set()
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join(timeout=5)


def simulated_box(seed: int = 4, size=(0.35, 0.25, 0.15)):
    """A simulated box recording (smartphone preset) as phyphox would hold it: separately clocked
    ``{"accel": (t, xyz), "gyro": (t, xyz)}`` from t = 0, and the ImuData."""
    from phonenav.imu import preset, simulate
    from phonenav.motion import realistic

    rng = np.random.default_rng(seed)
    motion = realistic("box", size, rng)
    sim = simulate(motion, preset("smartphone"), rng)
    return sim.truth.streams.as_dict(), sim.imu


def as_received(streams, platform: str = "android"):
    """The streams as the phone sends them (Android: rounded to 8 significant digits; iOS: exact)."""
    if platform == "ios":
        return {k: (np.asarray(t, float), np.asarray(xyz, float)) for k, (t, xyz) in streams.items()}

    def r(x):
        return np.array([float(java_format(float(v)).replace("null", "nan")) for v in np.ravel(x)]).reshape(np.shape(x))
    return {k: (r(t), r(xyz)) for k, (t, xyz) in streams.items()}
