"""A Monte Carlo accuracy study through the Python API (what ``phonenav accuracy`` runs).

N seeded hand-held boxes with sides drawn U(0.1, 0.6) m, the smartphone sensor model, rests
detected, measured; the table of errors and sigma coverage, then the error budget of a few sources.
Run ``i`` depends only on (seed, i), so the numbers are the same whatever the worker count.
"""

from __future__ import annotations

import os

from phonenav.accuracy import StudyConfig, run_budget, run_study


def main(fast: bool = False, seed: int = 0) -> dict:
    n = 8 if fast else 100
    cfg = StudyConfig(shape="box", size_range=(0.1, 0.6), n_runs=n, seed=seed)
    result = run_study(cfg, workers=None if not fast else 1)  # None: all cores
    print(result.format_table(f"{n} simulated boxes, smartphone profile"))
    budget = run_budget(StudyConfig(n_runs=4 if fast else 40, seed=seed), workers=None if not fast else 1,
                        sources=["white_noise", "bias", "scale_misalignment"])
    print()
    print(budget.format())
    return {"summary": result.summary(), "dominant": budget.dominant()}


if __name__ == "__main__":
    main(fast=os.environ.get("PHONENAV_FAST") == "1")
