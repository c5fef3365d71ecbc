"""What real phones do to the measuring chain: one Monte Carlo study per artefact (issue 10's rows).

Each row is ``phonenav accuracy --runs N --size-range 0.1 0.6 --seed 0 --artefact ...`` (the same
:class:`phonenav.accuracy.StudyConfig` the CLI builds): N seeded hand-held boxes, sides U(0.1, 0.6)
m, the ``smartphone`` sensor, rests detected automatically; with artefacts each recording is written
as a phyphox export and read back, so the reader's cleaning acts on it. The ``clean`` row is the same
boxes without artefacts. Per row (keys ``artefact_<row>_...`` in ``benchmarks/results.json``): median
and 95th percentile of |side error| (length, width, height pooled, mm), the fraction of sides within 2
reported sigma, cases measured, refused by the reader, failed otherwise (wrong rest count, filter).
Usage: ``python benchmarks/bench_artefacts.py [N] [ROW ...]`` (default 100, every row).
"""

from __future__ import annotations

import sys
import time

#: Row name -> the ``--artefact`` values (issue 10's table; ``clean`` is the reference).
ROWS = {
    "clean": [],
    "gyro_offset": ["gyro_delay=20ms", "accel_rate=100Hz", "gyro_rate=59Hz"],
    "lowpass": ["accel_lowpass=20Hz"],
    "uncalibrated": ["accel_scale=1%", "accel_misalignment=5mrad", "accel_bias=50mg"],
    "calibrated": ["accel_scale=1%", "accel_misalignment=5mrad", "accel_bias=50mg", "calibrate=12"],
    "hand_held": ["tremor=0.3..1mm", "drift=1mm"],
    "clack": ["clack=10mm", "clack_peak=14g"],
    "clumps": ["clump=5"],
    "dropouts": ["dropout=7", "accel_rate=400Hz", "gyro_rate=400Hz"],
    "slow": ["move_time=3..5s"],
}
N_RUNS = 100
SEED = 0


def command(row: str, n: int = N_RUNS) -> str:
    """The CLI command that measures row ``row``.

    Args:
        row: a key of :data:`ROWS`.
        n: number of boxes.
    """
    arts = "".join(f" --artefact {a}" for a in ROWS[row])
    return f"phonenav accuracy --runs {n} --size-range 0.1 0.6 --seed {SEED}{arts}"


def study(row: str, n: int = N_RUNS):
    """Run row ``row``; returns its :class:`phonenav.accuracy.StudyResult`.

    Args:
        row: a key of :data:`ROWS`.
        n: number of boxes.
    """
    from phonenav import accuracy
    from phonenav.artefacts import parse_artefacts

    art = parse_artefacts(ROWS[row])
    cfg = accuracy.StudyConfig(shape="box", size_range=(0.1, 0.6), n_runs=n, seed=SEED, artefacts=art or None)
    return accuracy.run_study(cfg, workers=accuracy.default_workers())


def run(n: int = N_RUNS, rows=None) -> dict:
    """Every row of :data:`ROWS` (or ``rows``); the ``artefact_*`` metrics.

    Args:
        n: boxes per row.
        rows: row names (default all).
    """
    out = {}
    print(f"{'row':<13} {'median mm':>9} {'p95 mm':>8} {'2-sigma':>8} {'measured':>9} {'refused':>8} {'failed':>7} {'s':>6}")
    for row in rows or ROWS:
        t0 = time.perf_counter()
        res = study(row, n)
        wall = time.perf_counter() - t0
        st = res.stats("sides")
        s = res.summary()
        failed = s["n_failed"] - s["n_refused"]
        vals = {"side_median_mm": 1e3 * st["median_abs"], "side_p95_mm": 1e3 * st["p95_abs"],
                "coverage_2sigma": st.get("coverage_2sigma"), "cases": s["n_runs"], "measured": s["n_measured"],
                "refused": s["n_refused"], "failed": failed, "seconds": wall}
        out.update({f"artefact_{row}_{k}": v for k, v in vals.items()})

        def f(x, d=2):
            return "-" if x is None or x != x else f"{x:.{d}f}"

        print(f"{row:<13} {f(vals['side_median_mm']):>9} {f(vals['side_p95_mm']):>8} {f(vals['coverage_2sigma']):>8} "
              f"{s['n_measured']:>5}/{n:<3} {s['n_refused']:>8} {failed:>7} {wall:>6.0f}", flush=True)
        if s["failures"]:
            print(f"    e.g. {s['failures'][0]['error'][:150]}")
    return out


if __name__ == "__main__":
    args = sys.argv[1:]
    n = int(args.pop(0)) if args and args[0].isdigit() else N_RUNS
    run(n, args or None)
