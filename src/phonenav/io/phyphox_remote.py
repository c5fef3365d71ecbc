"""Client of phyphox's remote-access REST interface (phyphox wiki "Remote-interface communication").

With remote access on, the phone runs a web server (Android: port 8080 by default; iOS: 80)
answering JSON:

- ``/config``: the running experiment: ``title``, ``buffers`` ``[{"name", "size"}]``, ``inputs``
  ``[{"source": "accelerometer", "outputs": [{"x": "accX"}, ..., {"t": "acc_time"}]}]``, ``export``.
- ``/meta``: the device (``deviceModel``, ``deviceBrand``, ``version``, ...).
- ``/time``: ``[{"event": "START"|"PAUSE", "experimentTime": s, "systemTime": unix s}, ...]``.
- ``/control?cmd=start|stop|clear``: ``{"result": true|false}``.
- ``/get?T=full&X=full|T`` or ``/get?T=12.34&X=12.34|T``: ``{"buffer": {name: {"size", "updateMode":
  "single"|"full"|"partial", "buffer": [values]}}, "status": {"session", "measuring", "timedRun",
  "countDown"}}``. ``T=12.34`` returns the values of buffer T above 12.34; ``X=12.34|T`` the values
  of X where T is above 12.34. The phone formats values with 8 significant digits (``0.#######E0``)
  and raises each threshold by one unit of that precision, so asking from the last time received
  never repeats nor skips a sample. After a clear it answers ``full`` once.

:class:`StreamReader` reads sensor streams incrementally with that syntax: each poll downloads only
the samples newer than the last one it holds. A new ``session`` id (the experiment was reloaded) or a
``full`` answer that does not continue what it holds (the data were cleared) is a restart: what was
received is kept as a finished segment, never dropped. Network errors surface as
:class:`PhoneUnreachable` and leave the received data as they were, so a retry loses nothing.
"""

from __future__ import annotations

import http.client
import json
import socket
import urllib.error
import urllib.parse
import urllib.request
from dataclasses import dataclass, field

import numpy as np

from ..data import RecordingError

#: phyphox's default remote-access port on Android (iOS serves on 80).
DEFAULT_PORT = 8080


class PhoneUnreachable(Exception):
    """The phone did not answer (timeout, refused, dropped connection, truncated or non-JSON answer)."""


def parse_address(spec: str) -> tuple[str, int]:
    """``HOST[:PORT]`` or a URL as phyphox shows it (``http://192.168.0.42:8080``) -> ``(host, port)``.

    Args:
        spec: the address typed by the user.

    Returns:
        Host name or IP and port (default :data:`DEFAULT_PORT`).

    Raises:
        ValueError: for an empty address or a port that is not a number in 1-65535.
    """
    text = spec.strip()
    if not text:
        raise ValueError("empty phone address")
    parsed = urllib.parse.urlsplit(text if "://" in text else "//" + text)
    try:
        port = parsed.port
    except ValueError:
        raise ValueError(f"{spec!r}: the port must be a number from 1 to 65535") from None
    if not parsed.hostname:
        raise ValueError(f"{spec!r}: no host name or IP address")
    return parsed.hostname, port or DEFAULT_PORT


class PhyphoxClient:
    """HTTP requests to one phone; every answer is decoded JSON.

    Args:
        host: the phone's IP or host name.
        port: remote-access port.
        timeout: seconds to wait for each answer.
    """

    def __init__(self, host: str, port: int = DEFAULT_PORT, timeout: float = 2.0):
        self.host, self.port, self.timeout = host, int(port), float(timeout)
        self.base = f"http://{host}:{self.port}"
        self.requests = 0
        self.bytes_received = 0

    @property
    def label(self) -> str:
        """``phyphox at HOST:PORT``, the source named in error messages."""
        return f"phyphox at {self.host}:{self.port}"

    def request(self, path: str, params: list[tuple[str, str]] | None = None):
        """GET ``path`` with query ``params``; the decoded JSON answer.

        Args:
            path: document path, e.g. ``"/get"``.
            params: query parameters in order (values are percent-encoded).

        Raises:
            PhoneUnreachable: on any network failure or an answer that is not complete JSON.
        """
        query = urllib.parse.urlencode(params or [], quote_via=urllib.parse.quote)
        url = self.base + path + ("?" + query if query else "")
        self.requests += 1
        try:
            # urllib closes the connection after each request: phyphox's server does not like keep-alive
            with urllib.request.urlopen(url, timeout=self.timeout) as answer:
                body = answer.read()
        except urllib.error.HTTPError as exc:
            raise PhoneUnreachable(f"{path}: HTTP {exc.code} {exc.reason}") from None
        except (urllib.error.URLError, socket.timeout, TimeoutError, ConnectionError,
                http.client.HTTPException, OSError) as exc:
            reason = getattr(exc, "reason", exc)
            if isinstance(reason, (socket.timeout, TimeoutError)):
                raise PhoneUnreachable(f"no answer within {self.timeout:g} s") from None
            raise PhoneUnreachable(f"{type(reason).__name__}: {reason}".rstrip(": ")) from None
        self.bytes_received += len(body)
        try:
            return json.loads(body.decode("utf-8"))
        except (UnicodeDecodeError, ValueError):
            raise PhoneUnreachable(f"{path}: incomplete answer ({len(body)} bytes, not JSON)") from None

    def config(self) -> dict:
        """The running experiment's configuration (``/config``)."""
        return self.request("/config")

    def meta(self) -> dict:
        """The device's metadata (``/meta``)."""
        return self.request("/meta")

    def time(self) -> list:
        """Start/pause events with experiment and system (unix) time (``/time``)."""
        return self.request("/time")

    def control(self, cmd: str) -> bool:
        """``/control?cmd=start|stop|clear``; True when the phone accepted it.

        Args:
            cmd: ``"start"``, ``"stop"`` or ``"clear"``.
        """
        answer = self.request("/control", [("cmd", cmd)])
        return bool(isinstance(answer, dict) and answer.get("result"))


@dataclass(frozen=True)
class StreamSpec:
    """A 3-axis sensor stream in the experiment: its role and its buffers.

    Attributes:
        role: ``"accel"`` or ``"gyro"``.
        sensor: phyphox sensor name (``"accelerometer"``, ``"gyroscope"``).
        t: time buffer (experiment time, s).
        xyz: x, y, z buffers.
    """

    role: str
    sensor: str
    t: str
    xyz: tuple[str, str, str]


#: Buffer names (t, x, y, z) of phonenav's experiment and of phyphox's own Android simple experiment:
#: used when the phone's ``/config`` does not list its inputs.
DEFAULT_BUFFERS = {"accel": ("acc_time", "accX", "accY", "accZ"), "gyro": ("gyr_time", "gyrX", "gyrY", "gyrZ")}

#: The sensors the measurement needs, by role, with what they are called to the user.
NEEDED = {"accel": ("accelerometer", "accelerometer WITH gravity"), "gyro": ("gyroscope", "gyroscope")}


def find_streams(config: dict, source: str) -> dict[str, StreamSpec]:
    """The accelerometer and gyroscope buffers of the running experiment, from its ``/config``.

    Args:
        config: the decoded ``/config`` answer.
        source: names the phone in errors (``PhyphoxClient.label``).

    Returns:
        ``{"accel": StreamSpec, "gyro": StreamSpec}``.

    Raises:
        RecordingError: naming every sensor or buffer (x, y, z, t) that is missing, and what to do.
    """
    title = config.get("localTitle") or config.get("title") or "?"
    known = {b.get("name") for b in config.get("buffers", []) if isinstance(b, dict)}
    found: dict[str, StreamSpec] = {}
    problems = []
    if "inputs" not in config:  # a phyphox that does not describe its inputs: go by buffer names
        for role, (sensor, label) in NEEDED.items():
            names = DEFAULT_BUFFERS[role]
            missing = [n for n in names if n not in known]
            if missing:
                problems.append(f"no buffers {', '.join(missing)} ({label})")
            else:
                found[role] = StreamSpec(role, sensor, names[0], names[1:])
    for role, (sensor, label) in NEEDED.items():
        if "inputs" not in config:
            break
        outputs = {}
        present = False
        for inp in config.get("inputs", []) or []:
            if isinstance(inp, dict) and str(inp.get("source", "")).lower() == sensor:
                present = True
                for out in inp.get("outputs", []) or []:
                    if isinstance(out, dict):
                        outputs.update(out)
        if not present:
            problems.append(f"no {label} sensor")
            continue
        missing = [c for c in ("x", "y", "z", "t") if not outputs.get(c) or outputs[c] not in known]
        if missing:
            problems.append(f"{label} without buffers for {', '.join(missing)}")
            continue
        found[role] = StreamSpec(role, sensor, outputs["t"], (outputs["x"], outputs["y"], outputs["z"]))
    if problems:
        lin = any(str(i.get("source", "")).lower() == "linear_acceleration" for i in config.get("inputs", []) or []
                  if isinstance(i, dict))
        hint = (" (it has linear acceleration, which has gravity removed: it cannot be used)" if lin and "accel"
                not in found else "")
        raise RecordingError(source, f"the running experiment '{title}' has {'; '.join(problems)}{hint}: load "
                                     "phonenav's experiment on the phone (phonenav phyphox-experiment OUT.phyphox "
                                     "prints its QR code)")
    return found


@dataclass
class StreamData:
    """Samples received of one stream, kept as chunks (appending is O(new samples)).

    Attributes:
        spec: the stream's buffers.
        chunks: ``(t (n,), xyz (n, 3))`` pieces in time order.
        last_text: the last time value as received (the next request's threshold), or None.
        count: samples held.
    """

    spec: StreamSpec
    chunks: list = field(default_factory=list)
    last_text: str | None = None
    count: int = 0

    def append(self, t: np.ndarray, xyz: np.ndarray, last_text: str) -> None:
        """Add ``t`` (n,) and ``xyz`` (n, 3) after what is held.

        Args:
            t: new times, s, all later than what is held.
            xyz: new values.
            last_text: ``t[-1]`` exactly as the phone wrote it.
        """
        if len(t):
            self.chunks.append((t, xyz))
            self.count += len(t)
            self.last_text = last_text

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """All samples: ``(t (N,), xyz (N, 3))``; the chunks are merged into one."""
        if not self.chunks:
            return np.zeros(0), np.zeros((0, 3))
        if len(self.chunks) > 1:
            self.chunks = [(np.concatenate([c[0] for c in self.chunks]), np.concatenate([c[1] for c in self.chunks]))]
        return self.chunks[0]

    @property
    def last_time(self) -> float | None:
        """Time of the newest sample, s (None when empty)."""
        return float(self.chunks[-1][0][-1]) if self.chunks else None


@dataclass
class Segment:
    """The data of one run of the experiment (from a start or clear to the next restart).

    Attributes:
        streams: ``{"accel": StreamData, "gyro": StreamData}``.
        session: the phone's session id for this run (None until the first answer).
    """

    streams: dict
    session: str | None = None

    @property
    def duration(self) -> float:
        """Seconds covered by the accelerometer stream (0 when it holds < 2 samples)."""
        t, _ = self.streams["accel"].arrays()
        return float(t[-1] - t[0]) if len(t) > 1 else 0.0


@dataclass
class Poll:
    """What one poll brought.

    Attributes:
        new: new samples per role.
        measuring: the phone's ``status.measuring``.
        restarted: the experiment was cleared or reloaded: the data so far became a finished segment.
    """

    new: dict
    measuring: bool
    restarted: bool = False


def _values(entry, n_name: str) -> list:
    if not isinstance(entry, dict) or not isinstance(entry.get("buffer"), list):
        raise PhoneUnreachable(f"/get: no data for buffer {n_name!r} in the answer")
    return entry["buffer"]


def _raw_numbers(body_entry: list) -> np.ndarray:
    return np.array(body_entry, dtype=float)  # JSON null (phyphox's NaN) becomes nan


class StreamReader:
    """Incremental reads of the experiment's accelerometer and gyroscope buffers.

    Args:
        client: the phone.
        specs: ``find_streams`` result.
    """

    def __init__(self, client: PhyphoxClient, specs: dict[str, StreamSpec]):
        self.client = client
        self.specs = specs
        self.current = Segment({r: StreamData(s) for r, s in specs.items()})
        self.finished: list[Segment] = []

    def _params(self) -> list[tuple[str, str]]:
        params = []
        for role, spec in self.specs.items():
            last = self.current.streams[role].last_text
            t_req = "full" if last is None else last
            params.append((spec.t, t_req))
            params += [(b, "full" if last is None else f"{last}|{spec.t}") for b in spec.xyz]
        return params

    def _restart(self, session: str | None) -> None:
        if any(s.count for s in self.current.streams.values()):
            self.finished.append(self.current)
        self.current = Segment({r: StreamData(s) for r, s in self.specs.items()}, session)

    def poll(self) -> Poll:
        """Fetch the samples newer than those held (all of them on the first call).

        Raises:
            PhoneUnreachable: nothing was changed; call again.
        """
        answer = self.client.request("/get", self._params())
        if not isinstance(answer, dict) or not isinstance(answer.get("buffer"), dict):
            raise PhoneUnreachable("/get: answer without 'buffer'")
        status = answer.get("status") or {}
        session = status.get("session")
        restarted = False
        if self.current.session is None:
            self.current.session = session
        elif session is not None and session != self.current.session:
            self._restart(session)
            restarted = True
            return Poll({r: 0 for r in self.specs}, bool(status.get("measuring")), True)
        parsed = {}
        for role, spec in self.specs.items():
            entries = [answer["buffer"].get(name) for name in (spec.t,) + spec.xyz]
            cols = [_values(e, name) for e, name in zip(entries, (spec.t,) + spec.xyz)]
            modes = {e.get("updateMode") for e in entries}
            n = min(len(c) for c in cols)
            t = _raw_numbers(cols[0][:n])
            xyz = np.column_stack([_raw_numbers(c[:n]) for c in cols[1:]]) if n else np.zeros((0, 3))
            parsed[role] = (t, xyz, cols[0][:n], "full" in modes)
        held = {r: self.current.streams[r] for r in self.specs}
        if any(full and held[r].count and (len(t) < held[r].count or not _continues(held[r], t))
               for r, (t, _, _, full) in parsed.items()):
            self._restart(session)
            restarted = True
            held = self.current.streams
        new = {}
        for role, (t, xyz, texts, full) in parsed.items():
            data = held[role]
            keep = np.isfinite(t) & np.isfinite(xyz).all(axis=1)
            if full and data.count:
                keep &= np.arange(len(t)) >= data.count  # a full answer that continues: only the tail is new
            if data.last_time is not None:
                keep &= t > data.last_time
            idx = np.flatnonzero(keep)
            if idx.size:
                data.append(t[idx], xyz[idx], _text(texts[idx[-1]]))
            new[role] = int(idx.size)
        return Poll(new, bool(status.get("measuring")), restarted)


def _continues(held: StreamData, t: np.ndarray) -> bool:
    """A full answer continues what is held when its first ``held.count`` times are those held."""
    mine, _ = held.arrays()
    return len(t) >= len(mine) and np.array_equal(t[: len(mine)], mine)


def _text(value) -> str:
    """A received number as the threshold text of the next request (repr keeps every digit received)."""
    return repr(float(value))




def lan_address() -> str:
    """This computer's IPv4 address on the local network (the one a phone on the same Wi-Fi reaches).

    Opens a UDP socket towards a private address (no packet is sent) and reads the address the
    system chose for it; ``127.0.0.1`` when there is no network.
    """
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.connect(("10.255.255.255", 1))
        return s.getsockname()[0]
    except OSError:
        return "127.0.0.1"
    finally:
        s.close()


def serve_files(files: dict[str, bytes], port: int, host: str = "", stop=None) -> None:
    """Serve ``files`` (URL path -> content) over HTTP until Ctrl-C (or ``stop`` is set); for the
    phone to download the experiment that the QR code points at.

    Args:
        files: e.g. ``{"/phonenav.phyphox": xml_bytes}``.
        port: TCP port.
        host: interface to listen on ("" = all).
        stop: optional ``threading.Event``; serving ends when it is set.
    """
    from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, fmt, *args):
            print(f"  {self.client_address[0]} fetched {self.path}", flush=True)

        def do_GET(self):  # noqa: N802
            body = files.get(urllib.parse.urlsplit(self.path).path)
            if body is None:
                self.send_error(404)
                return
            self.send_response(200)
            self.send_header("Content-Type", "application/octet-stream")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

    with ThreadingHTTPServer((host, port), Handler) as httpd:
        if stop is None:
            httpd.serve_forever(poll_interval=0.2)
            return
        httpd.timeout = 0.1
        while not stop.is_set():
            httpd.handle_request()


__all__ = ["DEFAULT_PORT", "PhoneUnreachable", "parse_address", "PhyphoxClient", "StreamSpec", "DEFAULT_BUFFERS", "find_streams",
           "StreamData", "Segment", "Poll", "StreamReader", "lan_address", "serve_files"]
