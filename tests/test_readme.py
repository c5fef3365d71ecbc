"""Every command and Python snippet in README.md runs as written (on simulated recordings).

The commands are taken from the README itself: inline code and code blocks that start with
``phonenav``. A synopsis (``[--json OUT]``, ``L W H``) has its options checked against the
parser; a bare command name must be a sub-command; what needs a phone or a network (``record
--phyphox``, ``phyphox-experiment --serve``), the data beside the repository (``../shared``) or
minutes of Monte Carlo (``accuracy --runs``) is parsed, not run. Everything else runs in one
folder, ``simulate`` commands first, then the others in README order; an input the README never
writes is simulated (``box.zip``, ``rec1.zip`` ...: boxes of 40 x 30 x 20 cm). The Python
blocks run after that in a folder with ``box.zip``.
"""

from __future__ import annotations

import contextlib
import re
import shlex
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"

#: Words that stand for a value in a synopsis.
_PLACEHOLDER = re.compile(r"^(?:[A-Z][A-Z_]*|[A-Z]+\[:[A-Z]+\]|[A-Z]+\.[a-z]+|[A-Z]+=[A-Z]+|\.\.\.)$")


def readme_commands() -> list[tuple[int, str]]:
    """``(line, command)`` for every ``phonenav ...`` in the README's inline code and code blocks."""
    out = []
    fence = None
    for lineno, line in enumerate(README.read_text().splitlines(), 1):
        if line.startswith("```"):
            fence = None if fence is not None else line[3:].strip()
            continue
        s = line.strip()
        if fence is not None:
            if fence in ("", "console", "sh", "bash") and s.startswith(("$ phonenav ", "phonenav ")):
                out.append((lineno, s.removeprefix("$ ")))
            continue
        if line.startswith("    ") and s.startswith("phonenav "):
            out.append((lineno, s.split("  #")[0].strip()))
            continue
        out.extend((lineno, m.group(1)) for m in re.finditer(r"`(phonenav [^`]+)`", line))
    return out


def readme_python() -> list[tuple[int, str]]:
    """``(line, code)`` of every fenced ``python`` block."""
    blocks, code, start = [], None, 0
    for lineno, line in enumerate(README.read_text().splitlines(), 1):
        if code is None and line.strip() == "```python":
            code, start = [], lineno
        elif code is not None and line.startswith("```"):
            blocks.append((start, "\n".join(code)))
            code = None
        elif code is not None:
            code.append(line)
    return blocks


def _argv(command: str) -> list[str]:
    return shlex.split(command.replace("\\|", "|"))[1:]


def kind(command: str) -> str:
    """``synopsis``, ``name``, ``parse`` (phone, network, shared data, long runs) or ``run``."""
    argv = _argv(command)
    if "[" in command or any(_PLACEHOLDER.match(a) for a in argv) or "|" in command:
        return "synopsis"
    if len(argv) == 1:
        return "name"
    if (argv[0] == "record" or "--serve" in argv or any("../shared" in a for a in argv)
            or (argv[0] == "accuracy" and "--runs" in argv) or argv[0] == "seed"):
        return "parse"
    return "run"


def _subparser(name: str):
    from phonenav.cli.main import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    assert name in sub.choices, f"{name!r} is not a phonenav command"
    return sub.choices[name]


COMMANDS = readme_commands()


def test_the_readme_has_commands_of_every_kind():
    kinds = {kind(c) for _, c in COMMANDS}
    assert {"synopsis", "name", "parse", "run"} <= kinds
    assert len(readme_python()) >= 2


@pytest.mark.parametrize("line, command", [(n, c) for n, c in COMMANDS if kind(c) in ("synopsis", "name")])
def test_synopsis_options_exist(line, command):
    argv = _argv(command)
    p = _subparser(argv[0])
    known = {s for a in p._actions for s in a.option_strings}
    for opt in re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", command):
        assert opt in known, f"README line {line}: {argv[0]} has no option {opt}"


@pytest.mark.parametrize("line, command", [(n, c) for n, c in COMMANDS if kind(c) == "parse"])
def test_commands_not_run_here_parse(line, command):
    from phonenav.cli.main import build_parser

    args = build_parser().parse_args(_argv(command))
    assert getattr(args, "func", None), f"README line {line}: {command}"


def _provide(path: Path, seed: int) -> None:
    """Simulate an input the README reads but never writes."""
    from phonenav.cli.main import main

    assert path.suffix == ".zip", f"no recipe for the README's input {path.name}"
    assert main(["simulate", "--shape", "box", "--size", "0.4", "0.3", "0.2", "--seed", str(seed), str(path)]) == 0


@pytest.mark.slow
def test_readme_commands_and_python_run(tmp_path, monkeypatch, capsys):
    from phonenav.cli.main import main

    monkeypatch.chdir(tmp_path)
    runs = [(n, c) for n, c in COMMANDS if kind(c) == "run"]
    runs.sort(key=lambda nc: (_argv(nc[1])[0] != "simulate", nc[0]))
    assert any(_argv(c)[0] == "measure" for _, c in runs)
    for seed, (line, command) in enumerate(runs, start=1):
        argv = _argv(command)
        if argv[0] != "simulate":
            for a in argv[1:]:
                if re.fullmatch(r"[\w.-]+\.zip", a) and not (tmp_path / a).exists() and "--out" not in argv:
                    _provide(tmp_path / a, seed)
        rc = main(argv)
        err = capsys.readouterr().err
        assert rc == 0, f"README line {line}: `{command}` exited {rc}: {err[-800:]}"
    py = tmp_path / "python"
    py.mkdir()
    monkeypatch.chdir(py)
    _provide(py / "box.zip", 99)
    for line, code in readme_python():
        exec(compile(code, f"README.md:{line}", "exec"), {"__name__": "__readme__"})
    capsys.readouterr()


@pytest.mark.parametrize("argv, out, size", [
    ("simulate --shape box --size 0.4 0.3 0.2 box.zip", "box.zip", [0.4, 0.3, 0.2]),
    ("simulate box.zip --shape rectangle --size 0.4 0.3", "box.zip", [0.4, 0.3]),
    ("simulate --size 0.4 0.3 0.2 --seed 3 box.zip", "box.zip", [0.4, 0.3, 0.2]),
])
def test_size_may_be_followed_by_out(argv, out, size):
    from phonenav.cli.main import build_parser

    args = build_parser().parse_args(argv.split())
    assert (args.out or args.out_after_size) == out and args.size == size


@pytest.mark.parametrize("argv, message", [
    ("simulate --size 0.4 0.3 0.2", "OUT is missing"),
    ("simulate a.zip --size 0.4 0.3 0.2 b.zip", "two recordings to write"),
    ("simulate --size 0.4 x 0.2 b.zip", "invalid number: 'x'"),
])
def test_size_and_out_errors(argv, message, tmp_path, monkeypatch, capsys):
    from phonenav.cli.main import main

    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) if "invalid" in message else contextlib.nullcontext():
        assert main(argv.split()) == 2
    assert message in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
