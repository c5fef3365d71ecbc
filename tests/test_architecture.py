"""ARCHITECTURE.md against the code: every module it names exists, every module of src/phonenav is
named in its table, and its layer drawing is the import contract pyproject.toml gives the linter."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "phonenav"
DOC = (ROOT / "ARCHITECTURE.md").read_text(encoding="utf-8")


def _top_level() -> set[str]:
    mods = {p.stem for p in SRC.glob("*.py") if p.stem != "__init__"}
    pkgs = {p.parent.name for p in SRC.glob("*/__init__.py")}
    return mods | pkgs


def _table_rows() -> list[tuple[list[str], str]]:
    """(names in the first column, the row's description) of the module table."""
    rows = []
    for line in DOC.splitlines():
        cells = line.split("|")
        if len(cells) < 4 or not cells[1].strip().startswith("`"):
            continue
        names = [n.rstrip("/") for n in re.findall(r"`([^`]+)`", cells[1])]
        rows.append((names, "|".join(cells[2:])))
    return rows


def _layers_block() -> list[str]:
    part = DOC.split("## Layers", 1)[1]
    return [ln.strip() for ln in part.splitlines() if ln.startswith("    ") and ln.strip()]


def _contract() -> list[str]:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    contracts = cfg["tool"]["importlinter"]["contracts"]
    return next(c for c in contracts if c["type"] == "layers")["layers"]


def _layer_names(layer: str) -> set[str]:
    return {n.strip().strip("()") for n in re.split(r"[|:]", layer)}


def test_the_module_table_names_every_module_and_only_existing_ones():
    named = {n for names, _ in _table_rows() for n in names}
    assert named == _top_level(), (f"named but missing: {sorted(named - _top_level())}; "
                                   f"in src but not named: {sorted(_top_level() - named)}")


def test_every_submodule_the_document_names_exists():
    refs = set(re.findall(r"`(\w+)/(\w+)(?:\.py)?", DOC))
    for names, text in _table_rows():
        for pkg in names:
            if (SRC / pkg / "__init__.py").exists():
                # "`core` (Truth, ...)": a member module described in brackets
                refs |= {(pkg, m) for m in re.findall(r"`(\w+)` \(", text)}
    assert refs, "the document names no submodule"
    missing = [f"{p}/{m}" for p, m in sorted(refs)
               if (SRC / p).is_dir() and not ((SRC / p / f"{m}.py").exists() or (SRC / p / m).is_dir())]
    assert not missing, f"ARCHITECTURE.md names modules that do not exist: {missing}"


def test_the_layer_drawing_is_the_contract_and_covers_every_module():
    assert _layers_block() == _contract()
    in_layers = set().union(*(_layer_names(layer) for layer in _contract()))
    assert in_layers == _top_level(), (f"in no layer: {sorted(_top_level() - in_layers)}; "
                                       f"not a module: {sorted(in_layers - _top_level())}")


def test_the_sources_cite_nothing_outside_the_repository():
    """The package, its docs and the fixture generator stand alone: no design notes or data folders
    that a clone does not have."""
    outside = re.compile(r"DESIGN\.md|FORMATS\.md|SEED-GUIDE|\.\./shared|/work/shared")
    files = [*SRC.rglob("*.py"), ROOT / "README.md", ROOT / "ARCHITECTURE.md", ROOT / "tests" / "fixtures" / "make_fixtures.py"]
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in files
            for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if outside.search(line)]
    assert not hits, f"references outside the repository: {hits}"

