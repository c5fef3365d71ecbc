"""phonenav.jit: which kernels numba's cache lacks, and the line said while they compile."""

from __future__ import annotations

import importlib
import io
import sys

from phonenav import jit


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def _kernel_module(tmp_path, name):
    (tmp_path / f"{name}.py").write_text(
        "import numba\n\n\n@numba.njit(cache=True)\ndef twice(x):\n    return 2.0 * x\n")
    sys.path.insert(0, str(tmp_path))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(tmp_path))


def test_uncompiled_until_called_then_quiet(tmp_path):
    mod = _kernel_module(tmp_path, "jit_probe_a")
    kernels = [("jit_probe_a", "twice")]
    assert jit.uncompiled(kernels) == ["jit_probe_a.twice"]
    out = _Terminal()
    with jit.compiling(kernels, stream=out) as said:
        assert said
        assert mod.twice(2.0) == 4.0
    text = out.getvalue()
    assert text.startswith("compiling the filter's numba kernels (first run after installing")
    assert "done in" in text and text.endswith(" s\n")
    assert jit.uncompiled(kernels) == []
    out = _Terminal()
    with jit.compiling(kernels, stream=out) as said:
        assert not said
    assert out.getvalue() == ""


def test_nothing_said_on_a_pipe_unless_forced(tmp_path):
    _kernel_module(tmp_path, "jit_probe_b")
    kernels = [("jit_probe_b", "twice")]
    out = io.StringIO()
    with jit.compiling(kernels, stream=out) as said:
        assert not said
    assert out.getvalue() == ""
    with jit.compiling(kernels, stream=out, force=True) as said:
        assert said
    assert out.getvalue().splitlines()[0].endswith("for the next runs) ...")
    assert out.getvalue().splitlines()[1].startswith("compiled in ")


def test_the_chains_kernels_exist():
    for module, name in jit.MEASURE + jit.TRACK:
        assert hasattr(importlib.import_module(module), name), (module, name)
