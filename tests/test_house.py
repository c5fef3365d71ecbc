"""Rules of the house checked over ``src/``: function length."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "phonenav"

#: Longest function body, lines (decorators included): a numba kernel may run longer (one
#: compiled loop; splitting it costs the inlined helpers' signatures).
MAX_LINES = 100
MAX_KERNEL_LINES = 150

#: Functions allowed over the limit, ``module path: {name: reason}``; none may grow past its entry.
LONG_FUNCTIONS = {
    "walk.py": {"foot_walk": (164, "the walk simulator; owned by the tracking work this round, split pending")},
    "track.py": {"track": (115, "the walk's passes (stances, noise, monitor); owned by the tracking work this "
                                "round, split pending")},
    "imu/simulate.py": {"simulate": (144, "the sensor model applied in its physical order (truth, lever arm, "
                                          "misalignment, scale, bias, noise, quantisation); split pending")},
    "characterize/allan.py": {"allan_fit": (142, "one least-squares fit of the Allan terms with its "
                                                  "diagnostics; split pending")},
    "characterize/static.py": {"characterize": (133, "the static characterisation's sequence; split pending")},
    "characterize/calibration.py": {"calibrate_multiposition": (128, "one multi-position calibration "
                                                                      "solve; split pending")},
    "io/align.py": {"_finish": (115, "the reader's last step (time base, gaps, notices); split pending")},
}


def _functions():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                start = min([node.lineno] + [d.lineno for d in node.decorator_list])
                kernel = any("jit" in ast.unparse(d) for d in node.decorator_list)
                yield rel, node.name, node.end_lineno - start + 1, kernel


def test_no_function_is_too_long():
    over = []
    for rel, name, n, kernel in _functions():
        limit = MAX_KERNEL_LINES if kernel else MAX_LINES
        allowed = LONG_FUNCTIONS.get(rel, {}).get(name)
        if n > (max(limit, allowed[0]) if allowed else limit):
            over.append(f"{rel}:{name} {n} lines (limit {limit}{'' if not allowed else f', allowed {allowed[0]}'})")
    assert not over, "functions over the length limit (split them into named steps):\n" + "\n".join(over)

