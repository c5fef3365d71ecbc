"""HTTP to a phone running phyphox's remote access: every request bounded in time and size.

A request is one GET over its own connection (``Connection: close``: phyphox's servers answer one
request per connection best). Unlike ``urllib``, whose timeout applies to each read (a server
sending a byte a second would never time out), the whole answer - connecting, headers and body -
must arrive within ``timeout`` seconds, and the answer may not exceed ``max_answer_bytes``
(refused from its ``Content-Length`` before reading, or as soon as the bytes read pass it).
Decoded JSON nested deeper than Python can parse is an invalid answer, not a crash. What is
quoted from an answer in a message is cut to a few dozen characters.
"""

from __future__ import annotations

import json
import math
import socket
import time
import urllib.parse

#: phyphox's default remote-access port on Android (iOS serves on 80).
DEFAULT_PORT = 8080

#: Largest answer accepted from the phone, bytes (a full read of 20 min at 400 Hz is ~60 MB).
MAX_ANSWER_BYTES = 64_000_000

#: Largest header block of an answer, bytes.
MAX_HEADER_BYTES = 64 << 10

#: Characters of an answer or reason quoted in a message.
QUOTE_CHARS = 60


class PhoneUnreachable(Exception):
    """The phone did not answer (timeout, refused, dropped connection, truncated or non-JSON answer).

    Attributes:
        refused: the connection itself was refused or could not be made (nothing answered).
    """

    def __init__(self, message: str, refused: bool = False):
        super().__init__(message)
        self.refused = refused


class PhoneAnswerInvalid(PhoneUnreachable):
    """The phone answered, but not with phyphox's JSON (an HTTP error, not JSON, nested too deep,
    the wrong type)."""


class AnswerTooLarge(Exception):
    """An answer larger than the client accepts (retrying would not make it smaller)."""


def short(text, n: int = QUOTE_CHARS) -> str:
    """``text`` cut to ``n`` characters (with an ellipsis), on one line, for a message.

    Args:
        text: anything printable.
        n: most characters kept.
    """
    s = " ".join(str(text).split())
    return s if len(s) <= n else s[: n - 3] + "..."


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
        raise ValueError(f"{short(spec)!r}: the port must be a number from 1 to 65535") from None
    if not parsed.hostname:
        raise ValueError(f"{short(spec)!r}: no host name or IP address")
    return parsed.hostname, port or DEFAULT_PORT


def _dechunk(body: bytes) -> bytes:
    out, k = bytearray(), 0
    while True:
        end = body.find(b"\r\n", k)
        if end < 0:
            raise ValueError("truncated chunk")
        size = int(body[k:end].split(b";")[0].strip() or b"0", 16)
        k = end + 2
        if size == 0:
            return bytes(out)
        if k + size > len(body):
            raise ValueError("truncated chunk")
        out += body[k:k + size]
        k += size + 2


def http_get(host: str, port: int, target: str, timeout: float, max_bytes: int = MAX_ANSWER_BYTES) -> tuple[int, str, bytes]:
    """One GET of ``target``; ``(status, reason, body)``, the whole answer within ``timeout`` s.

    Args:
        host: host name or IP.
        port: TCP port.
        target: path and query, e.g. ``/get?acc_time=full``.
        timeout: seconds for the whole exchange (connect, send, headers, body).
        max_bytes: largest body accepted, bytes.

    Raises:
        PhoneUnreachable: no connection, no complete answer in time, a dropped connection.
        AnswerTooLarge: a body (declared or read) over ``max_bytes``.
    """
    deadline = time.monotonic() + timeout
    hostport = f"[{host}]:{port}" if ":" in host else f"{host}:{port}"
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except (socket.timeout, TimeoutError):
        raise PhoneUnreachable(f"no answer within {timeout:g} s", refused=True) from None
    except OSError as exc:
        raise PhoneUnreachable(f"{type(exc).__name__}: {short(exc.strerror or exc)}", refused=True) from None
    buf = bytearray()
    head_end, length, chunked = -1, None, False
    status, reason = 0, ""
    try:
        sock.sendall(f"GET {target} HTTP/1.1\r\nHost: {hostport}\r\nConnection: close\r\n"
                     "Accept: application/json\r\n\r\n".encode("ascii", "replace"))
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise PhoneUnreachable(f"no complete answer within {timeout:g} s ({len(buf)} bytes came)")
            sock.settimeout(left)
            chunk = sock.recv(1 << 16)
            if not chunk:
                break
            buf += chunk
            if head_end < 0:
                head_end = buf.find(b"\r\n\r\n")
                if head_end < 0:
                    if len(buf) > MAX_HEADER_BYTES:
                        raise PhoneUnreachable(f"answer headers over {MAX_HEADER_BYTES >> 10} kB")
                    continue
                lines = bytes(buf[:head_end]).decode("latin-1").split("\r\n")
                parts = lines[0].split(" ", 2)
                if len(parts) < 2 or not parts[0].startswith("HTTP/") or not parts[1].isdigit():
                    raise PhoneAnswerInvalid(f"not an HTTP answer ({short(lines[0], 40)!r})")
                status, reason = int(parts[1]), (parts[2] if len(parts) > 2 else "")
                for line in lines[1:]:
                    name, _, value = line.partition(":")
                    name, value = name.strip().lower(), value.strip()
                    if name == "content-length" and value.isdigit():
                        length = int(value)
                    elif name == "transfer-encoding" and "chunked" in value.lower():
                        chunked = True
                head_end += 4
                if length is not None and length > max_bytes:
                    raise AnswerTooLarge(f"{target.split('?')[0]}: the phone announced an answer of "
                                         f"{length / 1e6:.0f} MB (over {max_bytes / 1e6:.0f} MB)")
            if len(buf) - head_end > max_bytes + (1 << 16 if chunked else 0):
                raise AnswerTooLarge(f"{target.split('?')[0]}: the phone's answer passed {max_bytes / 1e6:.0f} MB")
            if length is not None and not chunked and len(buf) - head_end >= length:
                break
    except (socket.timeout, TimeoutError):
        raise PhoneUnreachable(f"no complete answer within {timeout:g} s ({len(buf)} bytes came)") from None
    except OSError as exc:
        raise PhoneUnreachable(f"{type(exc).__name__}: {short(exc.strerror or exc)}") from None
    finally:
        sock.close()
    if head_end < 0:
        raise PhoneUnreachable("the connection closed without an answer" if not buf else
                               f"the connection closed inside the answer's headers ({len(buf)} bytes)")
    body = bytes(buf[head_end:])
    if chunked:
        try:
            body = _dechunk(body)
        except ValueError:
            raise PhoneUnreachable(f"incomplete answer ({len(body)} bytes)") from None
    elif length is not None:
        if len(body) < length:
            raise PhoneUnreachable(f"incomplete answer ({len(body)} of {length} bytes)")
        body = body[:length]
    return status, reason, body


def decode_json(body: bytes, path: str):
    """The JSON value of an answer; PhoneAnswerInvalid (quoting its start) when it is not JSON.

    Args:
        body: the answer's bytes.
        path: the document asked for, for the message.
    """
    try:
        return json.loads(body.decode("utf-8"))
    except RecursionError:
        raise PhoneAnswerInvalid(f"{path}: JSON nested too deep ({len(body)} bytes)") from None
    except (UnicodeDecodeError, ValueError):
        raise PhoneAnswerInvalid(f"{path}: not JSON ({len(body)} bytes: {short(body[:200].decode('utf-8', 'replace'), 40)!r})") from None


class PhyphoxClient:
    """HTTP requests to one phone; every answer is decoded JSON, within ``timeout`` s and
    ``max_answer_bytes``.

    Args:
        host: the phone's IP or host name.
        port: remote-access port.
        timeout: seconds for each whole answer (finite, > 0).
        max_answer_bytes: largest answer accepted, bytes.

    Raises:
        ValueError: a timeout that is not a finite positive number of seconds.
    """

    def __init__(self, host: str, port: int = DEFAULT_PORT, timeout: float = 2.0,
                 max_answer_bytes: int = MAX_ANSWER_BYTES):
        if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and 0 < timeout <= 3600):
            raise ValueError(f"timeout {timeout!r}: give a finite number of seconds in (0, 3600]")
        self.host, self.port, self.timeout = host, int(port), float(timeout)
        self.max_answer_bytes = int(max_answer_bytes)
        self.requests = 0
        self.answers = 0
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
            PhoneUnreachable: on any network failure (PhoneAnswerInvalid: an answer that is not
                phyphox's JSON).
            AnswerTooLarge: an answer over ``max_answer_bytes``.
        """
        query = urllib.parse.urlencode(params or [], quote_via=urllib.parse.quote)
        self.requests += 1
        status, reason, body = http_get(self.host, self.port, path + ("?" + query if query else ""), self.timeout,
                                        self.max_answer_bytes)
        self.bytes_received += len(body)
        if status != 200:
            raise PhoneAnswerInvalid(f"{path}: HTTP {status} {short(reason, 40)}".rstrip())
        out = decode_json(body, path)
        self.answers += 1
        return out

    def small(self, path: str, params: list[tuple[str, str]] | None = None):
        """:meth:`request` of a document that is never large (``/config``, ``/meta``, ``/time``,
        ``/control``): an answer over the limit is an invalid answer (PhoneAnswerInvalid).

        Args:
            path: document path.
            params: query parameters.
        """
        try:
            return self.request(path, params)
        except AnswerTooLarge as exc:
            raise PhoneAnswerInvalid(str(exc)) from None

    def config(self) -> dict:
        """The running experiment's configuration (``/config``); PhoneAnswerInvalid if not an object."""
        out = self.small("/config")
        if not isinstance(out, dict):
            raise PhoneAnswerInvalid(f"/config: a JSON {type(out).__name__}, not phyphox's configuration object")
        return out

    def meta(self) -> dict:
        """The device's metadata (``/meta``): its string, number and boolean entries (at most 64, keys
        and values cut to 200 characters); PhoneAnswerInvalid if the answer is not an object."""
        out = self.small("/meta")
        if not isinstance(out, dict):
            raise PhoneAnswerInvalid(f"/meta: a JSON {type(out).__name__}, not phyphox's device object")
        keep = {}
        for k, v in out.items():
            if isinstance(v, (str, int, float, bool)) and not (isinstance(v, float) and not math.isfinite(v)):
                keep[str(k)[:200]] = v[:200] if isinstance(v, str) else v
            if len(keep) >= 64:
                break
        return keep

    def time(self) -> list:
        """Start/pause events with experiment and system (unix) time (``/time``); [] when not a list."""
        out = self.small("/time")
        return out if isinstance(out, list) else []

    def control(self, cmd: str) -> bool:
        """``/control?cmd=start|stop|clear``; True when the phone accepted it.

        Args:
            cmd: ``"start"``, ``"stop"`` or ``"clear"``.
        """
        answer = self.small("/control", [("cmd", cmd)])
        return bool(isinstance(answer, dict) and answer.get("result") is True)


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
            print(f"  {self.client_address[0]} fetched {short(self.path)}", flush=True)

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


__all__ = ["DEFAULT_PORT", "MAX_ANSWER_BYTES", "PhoneUnreachable", "PhoneAnswerInvalid", "AnswerTooLarge", "short",
           "parse_address", "http_get", "decode_json", "PhyphoxClient", "lan_address", "serve_files"]
