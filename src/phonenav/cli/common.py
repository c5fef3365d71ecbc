"""Options shared by the sub-commands that read a recording."""

from __future__ import annotations


def add_reader_options(p) -> None:
    """Add the reader's options (format, column map, units, platform, gaps) to parser ``p``."""
    from ..recording import FORMATS

    g = p.add_argument_group("reading the recording")
    g.add_argument("--format", dest="fmt", choices=sorted(FORMATS), help="skip format detection")
    g.add_argument("--columns", metavar="MAP",
                   help='column roles of a plain CSV, e.g. "t,ax,ay,az,gx,gy,gz" (file order, - skips) or "ax=AccX,..."')
    g.add_argument("--units", metavar="MAP", help='units where the file does not say, e.g. "accel=g,gyro=deg/s,time=ms"')
    g.add_argument("--platform", choices=["android", "ios"], help="override the Sensor Logger sign convention")
    g.add_argument("--gaps", choices=["error", "longest"], default="error",
                   help="a gap in the data: refuse (default) or keep the longest gap-free piece")


def reader_options(args) -> dict:
    """Keyword arguments for :func:`phonenav.recording.read_recording` from parsed ``args``."""
    opts = {"gaps": getattr(args, "gaps", "error")}
    for name in ("fmt", "columns", "units", "platform"):
        value = getattr(args, name, None)
        if value:
            opts[name] = value
    return opts
