"""A fake phone running phyphox's remote interface, for tests and the live benchmark.

It serves ``/config``, ``/meta``, ``/time``, ``/control`` and ``/get`` with the JSON the phyphox app
writes (phyphox-android RemoteServer: values formatted ``0.#######E0``, thresholds raised by one unit
of the 8th digit, ``updateMode`` single/full/partial, ``full`` once after a clear) on 127.0.0.1,
replaying recorded streams. The phone's clock is either real time (``speed`` x wall clock since
``start``) or stepped: each ``/get`` reveals ``step_s`` more seconds of data (deterministic tests).

Faults: ``drop`` (set of /get request numbers answered by closing the connection), ``stall`` (/get
numbers answered after ``stall_s``, past the client's timeout), ``restart_at`` (the /get number at
which the experiment is reloaded: new session id, data cleared, time restarts at 0, the streams
switch to ``after_restart``).
"""

from __future__ import annotations

import json
import math
import threading
import time
import urllib.parse
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np


def java_format(v: float) -> str:
    """Java DecimalFormat('0.#######E0') of ``v``, as phyphox writes numbers: '1.2345678E1', '0E0'."""
    if not math.isfinite(v):
        return "null"  # phyphox writes NaN and infinities as JSON null
    if v == 0:
        return "0E0"
    mant, exp = f"{v:.7E}".split("E")
    mant = mant.rstrip("0").rstrip(".")
    return f"{mant}E{int(exp)}"


def nudge(threshold: float) -> float:
    """phyphox's threshold raise: ``+10^floor(log10(|thr| / 1e7))`` (8-digit precision)."""
    if threshold == 0 or not math.isfinite(threshold):
        return threshold
    return threshold + 10 ** math.floor(math.log10(abs(threshold) / 1e7))


class FakePhone:
    """The phone's state: experiment buffers, clock, faults.

    Args:
        streams: ``{"accel": (t, xyz), "gyro": (t, xyz)}``, experiment time from 0.
        step_s: seconds of data revealed per /get (None: real time).
        speed: real-time factor (real-time mode).
        drop: /get numbers (1-based) answered by a dropped connection.
        stall: /get numbers answered late (after ``stall_s``).
        stall_s: how late, s.
        restart_at: /get number at which the experiment restarts.
        after_restart: the streams after the restart.
        sensors: phyphox sensor names of the accel and gyro inputs.
    """

    BUFFERS = {"accel": ("acc_time", "accX", "accY", "accZ"), "gyro": ("gyr_time", "gyrX", "gyrY", "gyrZ")}

    def __init__(self, streams, step_s=None, speed=1.0, drop=(), stall=(), stall_s=3.0, restart_at=None,
                 after_restart=None, sensors=("accelerometer", "gyroscope")):
        self.streams = streams
        self.step_s, self.speed = step_s, speed
        self.drop, self.stall, self.stall_s = set(drop), set(stall), stall_s
        self.restart_at, self.after_restart = restart_at, after_restart
        self.sensors = sensors
        self.session = "a1b2c3"
        self.measuring = False
        self.gets = 0
        self.phone_time = 0.0
        self.started_wall = None
        self.force_full = False
        self.lock = threading.Lock()
        self.log: list[str] = []

    def now(self) -> float:
        """The phone's experiment time, s."""
        if self.step_s is not None or self.started_wall is None:
            return self.phone_time
        return (time.perf_counter() - self.started_wall) * self.speed

    def buffers(self) -> dict[str, np.ndarray]:
        """Every buffer's values measured up to now."""
        out = {}
        tn = self.now() if self.measuring else self.phone_time
        for role, (t, xyz) in self.streams.items():
            k = int(np.searchsorted(t, tn, side="right")) if tn > 0 else 0
            names = self.BUFFERS[role]
            out[names[0]] = t[:k]
            for j in range(3):
                out[names[j + 1]] = xyz[:k, j]
        return out

    def config(self) -> dict:
        inputs = []
        for role, sensor in zip(("accel", "gyro"), self.sensors):
            t, x, y, z = self.BUFFERS[role]
            inputs.append({"source": sensor, "outputs": [{"x": x}, {"y": y}, {"z": z}, {"t": t}]})
        bufs = [{"name": n, "size": 0} for role in ("accel", "gyro") for n in self.BUFFERS[role]]
        return {"crc32": "1234abcd", "title": "phonenav: measure an object", "localTitle": "phonenav: measure an object",
                "category": "phonenav", "localCategory": "phonenav", "buffers": bufs, "inputs": inputs,
                "export": []}

    def get(self, params: list[tuple[str, str]]) -> str:
        bufs = self.buffers()
        parts = []
        full = self.force_full
        self.force_full = False
        for name, value in params:
            if name not in bufs:
                continue
            data = bufs[name]
            if value == "":
                vals, mode = ([java_format(float(data[-1]))] if len(data) else ["null"]), "single"
            elif value == "full" or full:
                vals, mode = [java_format(float(v)) for v in data], "full"
            else:
                thr, _, ref = value.partition("|")
                ref_data = bufs[ref] if ref else data
                n = min(len(data), len(ref_data))
                limit = nudge(float(thr))
                sel = np.flatnonzero(ref_data[:n] > limit)
                vals, mode = [java_format(float(data[i])) for i in sel], "partial"
            parts.append(f'"{name}":{{"size":0,"updateMode":"{mode}", "buffer":[{",".join(vals)}]}}')
        status = (f'"session":"{self.session}", "measuring":{str(self.measuring).lower()}, "timedRun":false, '
                  '"countDown":0')
        return '{"buffer":{\n' + ",\n".join(parts) + "\n},\n\"status\":{\n" + status + "\n}\n}\n"

    def restart(self) -> None:
        self.session = "d4e5f6"
        self.streams = self.after_restart
        self.phone_time = 0.0
        self.started_wall = time.perf_counter()
        self.force_full = True


class _Handler(BaseHTTPRequestHandler):
    phone: FakePhone

    def log_message(self, *args):  # quiet
        pass

    def _send(self, text: str, code: int = 200) -> None:
        body = text.encode()
        self.send_response(code)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def do_GET(self):  # noqa: N802 (http.server's name)
        url = urllib.parse.urlsplit(self.path)
        params = urllib.parse.parse_qsl(url.query, keep_blank_values=True)
        ph = self.server.phone
        with ph.lock:
            ph.log.append(self.path)
            if url.path == "/config":
                return self._send(json.dumps(ph.config()))
            if url.path == "/meta":
                return self._send(json.dumps({"deviceModel": "Pixel 7", "deviceBrand": "Google", "version": "1.2.0",
                                              "build": "1020009", "fileFormat": "1.19", "deviceRelease": "14"}))
            if url.path == "/time":
                return self._send(json.dumps([{"event": "START", "experimentTime": 0.0, "systemTime": 1.7e9}]
                                             if ph.started_wall or ph.measuring else []))
            if url.path == "/control":
                cmd = dict(params).get("cmd")
                if cmd == "start":
                    ph.measuring = True
                    ph.started_wall = ph.started_wall or time.perf_counter()
                elif cmd == "stop":
                    ph.phone_time = ph.now()
                    ph.measuring = False
                elif cmd == "clear":
                    ph.phone_time, ph.started_wall, ph.force_full = 0.0, None, True
                return self._send('{"result": true}' if cmd in ("start", "stop", "clear") else '{"result": false}')
            if url.path != "/get":
                return self._send('{"error": "not found"}', 404)
            ph.gets += 1
            n = ph.gets
            if ph.restart_at == n:
                ph.restart()
            if ph.step_s is not None and ph.measuring:
                ph.phone_time += ph.step_s
            if n in ph.drop:
                self.close_connection = True
                self.connection.shutdown(2)
                return None
            stall = n in ph.stall
            text = ph.get(params)
        if stall:
            time.sleep(ph.stall_s)
        try:
            self._send(text)
        except OSError:
            pass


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


def as_received(streams):
    """The streams rounded as phyphox sends them (8 significant digits)."""
    def r(x):
        return np.array([float(java_format(float(v)).replace("null", "nan")) for v in np.ravel(x)]).reshape(np.shape(x))
    return {k: (r(t), r(xyz)) for k, (t, xyz) in streams.items()}
