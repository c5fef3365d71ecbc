"""Start-up: ``phonenav --help`` imports no command module (nor numpy, scipy, numba, matplotlib);
a command imports only its own module; the one-line help of the list is each command's own."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from phonenav.cli.main import COMMANDS, build_parser

HEAVY = ("numpy", "scipy", "numba", "matplotlib", "pandas", "allantools")


def _modules_after(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys, json; print(json.dumps(sorted(sys.modules)))"],
                         capture_output=True, text=True, check=True)
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize("argv", [["--help"], [], ["--version"]])
def test_help_imports_nothing_heavy(argv):
    mods = _modules_after(f"from phonenav.cli.main import main\ntry:\n    main({argv!r})\nexcept SystemExit:\n    pass")
    assert not [m for m in mods if m.split(".")[0] in HEAVY]
    assert not [m for m in mods if m.startswith("phonenav.cli.") and m not in ("phonenav.cli.main",)]


def test_a_command_imports_only_its_module():
    mods = _modules_after("from phonenav.cli.main import main\ntry:\n    main(['demo', '--help'])\nexcept SystemExit:\n    pass")
    cli = {m for m in mods if m.startswith("phonenav.cli.")}
    assert "phonenav.cli.demo" in cli
    assert not cli & {f"phonenav.cli.{mod}" for name, (mod, _) in COMMANDS.items() if name != "demo"} - {"phonenav.cli.main"}


def test_the_list_shows_each_commands_own_help():
    full = build_parser()
    sub = next(a for a in full._actions if a.__class__.__name__ == "_SubParsersAction")
    own = {a.dest: a.help for a in sub._choices_actions}
    assert own == {name: summary for name, (_, summary) in COMMANDS.items()}


def test_every_command_parses_its_help_lazily(capsys):
    for name in COMMANDS:
        with pytest.raises(SystemExit) as exc:
            build_parser([name, "--help"]).parse_args([name, "--help"])
        assert exc.value.code == 0
        assert f"usage: phonenav {name}" in capsys.readouterr().out
