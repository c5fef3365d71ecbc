"""Every public function and class of phonenav documents each of its parameters (Google style).

A function's docstring has an ``Args:`` section naming every parameter (``name:`` or
``name (type):``; several names may share one entry, ``a, b: ...``); a class documents its
constructor's parameters under ``Args:`` or ``Attributes:``. Public means: defined in a phonenav
module (not imported into it), name without a leading underscore, module-level. ``KNOWN_GAPS``
lists what still misses documentation, by module; it may only shrink: an entry that exists and no
longer fails makes the test fail too, so it is removed when fixed (entries whose object was moved
or renamed are ignored; the moved object is checked under its new name).
"""

from __future__ import annotations

import enum
import importlib
import inspect
import pkgutil
import re

import phonenav

#: Public objects that do not document every parameter yet, grouped by module; the module's owner
#: empties its group (document the parameters under ``Args:``, then delete the names here).
KNOWN_GAPS: set[str] = set()

_ENTRY = re.compile(r"^\s*(\*{0,2}[A-Za-z_][\w]*(?:\s*,\s*\*{0,2}[A-Za-z_][\w]*)*)\s*(?:\([^)]*\))?\s*:")


def documented_names(doc: str, headers=("Args:",)) -> set[str]:
    """Parameter names listed under the given section headers of a Google-style docstring."""
    names: set[str] = set()
    lines = inspect.cleandoc(doc or "").splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.strip() in headers:
            head_indent = len(line) - len(line.lstrip())
            entry_indent = None
            i += 1
            while i < len(lines):
                cur = lines[i]
                if cur.strip():
                    indent = len(cur) - len(cur.lstrip())
                    if indent <= head_indent:
                        break
                    if entry_indent is None:
                        entry_indent = indent
                    if indent == entry_indent:
                        m = _ENTRY.match(cur)
                        if m:
                            names |= {n.strip().lstrip("*") for n in m.group(1).split(",")}
                i += 1
            continue
        i += 1
    return names


def _parameters(func) -> list[str]:
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return []
    return [p.name for p in sig.parameters.values() if p.name not in ("self", "cls")]


def public_objects():
    """(qualified name, object) of every public module-level function and class in phonenav."""
    for info in pkgutil.walk_packages(phonenav.__path__, "phonenav."):
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
                continue
            if inspect.isfunction(obj) or inspect.isclass(obj):
                yield f"{module.__name__}.{name}", obj


def missing(obj) -> list[str]:
    """Parameters of ``obj`` its docstring does not name (``["<no docstring>"]`` without one)."""
    doc = inspect.getdoc(obj) if inspect.isfunction(obj) else obj.__doc__
    if not doc or not doc.strip():
        return ["<no docstring>"]
    if inspect.isclass(obj):
        if issubclass(obj, BaseException) or issubclass(obj, tuple) and not hasattr(obj, "_fields"):
            return []
        if issubclass(obj, enum.Enum):  # constructed by value lookup: its members are what it documents
            names = documented_names(doc, ("Attributes:",))
            return [m for m in obj.__members__ if m not in names]
        params = _parameters(obj)
        names = documented_names(doc, ("Args:", "Attributes:"))
    else:
        params = _parameters(obj)
        names = documented_names(doc)
    return [p for p in params if p not in names]


def test_docstring_parser_reads_google_sections():
    doc = """Title.

    Args:
        a: first.
        b (int): second,
            continued.
        c, d: two at once.
        *args: more.

    Returns:
        x: not a parameter.
    """
    assert documented_names(doc) == {"a", "b", "c", "d", "args"}


def test_every_public_function_and_class_documents_its_parameters():
    failing = {name: miss for name, obj in public_objects() if (miss := missing(obj))}
    new = {k: v for k, v in failing.items() if k not in KNOWN_GAPS}
    existing = {name for name, _ in public_objects()}
    fixed = sorted((KNOWN_GAPS & existing) - set(failing))
    assert not new, "undocumented parameters (Google style, Args: section):\n" + "\n".join(
        f"  {k}: {', '.join(v)}" for k, v in sorted(new.items()))
    assert not fixed, f"documented now, remove from KNOWN_GAPS: {fixed}"
