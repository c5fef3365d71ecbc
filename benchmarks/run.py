"""Run every ``benchmarks/bench_*.py`` and merge what they return into ``benchmarks/results.json``.

Each bench module defines ``run() -> dict`` whose keys are metric names and whose values are
``{str(N): number}`` tables (or plain numbers); each prints its own table as it goes.
Usage: ``python benchmarks/run.py [NAME ...]`` (NAME = strapdown, filter, ...; default all).
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(names: list[str]) -> int:
    out_path = HERE / "results.json"
    results = json.loads(out_path.read_text()) if out_path.exists() else {}
    files = sorted(HERE.glob("bench_*.py"))
    if names:
        files = [f for f in files if f.stem.removeprefix("bench_") in names]
    for path in files:
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[path.stem] = module  # so spawned benchmark children can unpickle its functions
        spec.loader.exec_module(module)
        print(f"== {path.stem}", flush=True)
        results.update(module.run())
        out_path.write_text(json.dumps(results, indent=2, sort_keys=True) + "\n")
    print(f"wrote {out_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
