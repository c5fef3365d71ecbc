"""``phonenav phyphox-experiment [--rate 100] OUT.phyphox``: phonenav's phyphox experiment and its QR code.

Writes the experiment (:func:`phonenav.phyphox_experiment.experiment_xml`: accelerometer WITH
gravity + gyroscope at ``--rate``), prints a QR code of the URL the phone loads it from in the
terminal and writes an HTML page with the same QR code and the steps on the phone. With
``--serve`` it serves the file on this computer's local address until Ctrl-C, so scanning the QR
code in phyphox (+ > "Add experiment from QR code") loads it; ``--url`` points the QR code at a copy
hosted elsewhere instead.
"""

from __future__ import annotations

import html
import os
import sys

#: Port of ``--serve`` (the QR code's URL).
SERVE_PORT = 8765


def register(sub) -> None:
    """Add the ``phyphox-experiment`` sub-command to the CLI.

    Args:
        sub: the ``argparse`` sub-parsers object of ``phonenav``.
    """
    p = sub.add_parser("phyphox-experiment", help="write phonenav's phyphox experiment + its QR code (terminal, HTML)",
                       description="Write a phyphox experiment that records the accelerometer WITH gravity and the "
                                   "gyroscope for phonenav, with a QR code to load it on the phone.")
    p.add_argument("out", metavar="OUT.phyphox", help="the experiment file to write")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ", help="sensor rate, Hz (default 100)")
    p.add_argument("--html", metavar="PAGE.html", help="the QR code page (default: OUT.html beside OUT.phyphox)")
    p.add_argument("--url", help="the URL the QR code points at (where you host OUT.phyphox); default: this "
                                 "computer's local address, served with --serve")
    p.add_argument("--serve", action="store_true", help="serve OUT.phyphox for the phone until Ctrl-C")
    p.add_argument("--port", type=int, default=SERVE_PORT, help=f"port for --serve (default {SERVE_PORT})")
    p.set_defaults(func=run)


def qr_page(url: str, svg: str, rate_hz: float, name: str) -> str:
    """The HTML page: the QR code (inline SVG), the URL and the steps on the phone.

    Args:
        url: what the QR code holds.
        svg: the QR code as an inline ``<svg>`` element.
        rate_hz: the experiment's sensor rate, Hz.
        name: the experiment file's name.
    """
    from ..phyphox_experiment import INSTRUCTIONS, TITLE

    steps = "".join(f"<li>{html.escape(s)}</li>" for s in INSTRUCTIONS)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(TITLE)}</title>
<style>body{{font-family:sans-serif;max-width:40em;margin:2em auto}} code{{background:#eee}}</style></head>
<body><h1>{html.escape(TITLE)}</h1>
<p>phyphox experiment <code>{html.escape(name)}</code>: accelerometer WITH gravity and gyroscope at {rate_hz:g} Hz.</p>
<p>{svg}</p>
<p>In phyphox tap <b>+</b> and <b>Add experiment from QR code</b>, and scan this code. It points at
<code>{html.escape(url)}</code> (serve it with <code>phonenav phyphox-experiment --serve</code>).</p>
<ol>{steps}</ol>
</body></html>
"""


def run(args) -> int:
    """Run ``phonenav phyphox-experiment``; 0 on success (bad input raises UsageError/RecordingError: exit 2).

    Args:
        args: the parsed command line.
    """
    import segno

    from ..phyphox_experiment import experiment_xml
    from ..io.phyphox_remote import lan_address, serve_files
    from .main import UsageError

    try:
        xml = experiment_xml(args.rate)
    except ValueError as exc:
        raise UsageError(f"--rate: {exc}") from None
    if not args.out.lower().endswith(".phyphox"):
        raise UsageError(f"{args.out}: the experiment file must end in .phyphox")
    if not 0 < args.port < 65536:
        raise UsageError(f"--port {args.port}: give 1 to 65535")
    from ..io.outputs import write_text
    from .common import protect_outputs

    name = os.path.basename(args.out)
    args.page = args.html or os.path.splitext(args.out)[0] + ".html"
    protect_outputs(args, (), ("out", "page"), folders=(), labels={"out": "OUT.phyphox", "page": "--html"},
                    kinds={"out": ".phyphox"})
    url = args.url or f"http://{lan_address()}:{args.port}/{name}"
    try:
        qr = segno.make(url, error="m")
    except (segno.DataOverflowError, ValueError) as exc:
        raise UsageError(f"--url: {len(url)} characters do not fit a QR code ({exc})") from None
    page = args.page
    write_text(args.out, xml, newline="\n")
    write_text(page, qr_page(url, qr.svg_inline(scale=6), args.rate, name))
    print(f"wrote {args.out} (accelerometer with g + gyroscope at {args.rate:g} Hz) and {page}")
    print(f"QR code of {url}  (phyphox: + > Add experiment from QR code)")
    qr.terminal(out=sys.stdout, compact=True)
    if args.serve:
        print(f"serving {name} at {url} - scan the QR code with phyphox; Ctrl-C when it is loaded", flush=True)
        try:
            serve_files({"/" + name: xml.encode("utf-8")}, args.port)
        except KeyboardInterrupt:
            print("stopped serving")
    elif not args.url:
        print(f"(the phone fetches it from this computer: run with --serve, or host {name} and pass --url)")
    return 0


__all__ = ["register", "run", "qr_page"]
