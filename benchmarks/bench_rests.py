"""Rests on what hands and real phones do: seeded boxes measured by ``phonenav.measure`` with the
rests detected (``find_rests``): a phone held by hand on each corner (tremor 0.3-1 mm at 5-10 Hz
+ 1 mm drift), set down with a clack (a 10 mm lift and drop, 14 g clipped at +-8 g), and the
clean boxes of the same seeds. The artefacts are the tests' (tests/test_rests_artefacts.py) until
the simulator has its own.

Prints, per case: boxes with every rest found, median |side error|, p95, and the fraction of sides
within 2 sigma; ``run()`` returns them as ``rests_<case>_*`` keys.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

N_RUNS = 100


def _case(kind: str, seed: int):
    from test_rests_artefacts import HandHeld, LiftDrop  # noqa: E402

    from phonenav import imu as imum
    from phonenav import motion
    from phonenav.units import G0

    prof = imum.preset("smartphone")
    rng = np.random.default_rng([seed, 77])
    size = rng.uniform(0.1, 0.6, 3)
    m = motion.realistic("box", size, rng)
    if kind == "hand":
        return size, imum.simulate_imu(HandHeld(m, rng), prof, rng)
    if kind == "clack":
        ld = LiftDrop(m)
        d = imum.simulate_imu(ld, prof, rng)
        a = d.accel.copy()
        a[np.searchsorted(d.t, ld.t_hit), 2] = 14.0 * G0
        return size, type(d)(d.t, np.clip(a, -8 * G0, 8 * G0), d.gyro, None, dict(d.meta))
    return size, imum.simulate_imu(m, prof, rng)


def _measure(kind: str, n: int):
    import phonenav
    from phonenav.geometry import ShapeError

    errs, z, ok = [], [], 0
    for seed in range(n):
        size, d = _case(kind, seed)
        try:
            res = phonenav.measure(d, shape="box")
        except ShapeError:
            continue
        ok += 1
        f = res.fit
        e = np.array([f.length, f.width, f.height]) - size
        s = np.array([f.length_sigma, f.width_sigma, f.height_sigma])
        errs += list(np.abs(e))
        z += list(np.abs(e / s))
    errs, z = np.array(errs), np.array(z)
    out = {"found": ok / n, "median_mm": float(np.median(errs) * 1e3) if ok else float("nan"),
           "p95_mm": float(np.quantile(errs, 0.95) * 1e3) if ok else float("nan"),
           "within_2sigma": float(np.mean(z <= 2)) if ok else float("nan"), "runs": n}
    print(f"{kind:6s} boxes with all rests {ok}/{n}  median |e| {out['median_mm']:.2f} mm  "
          f"p95 {out['p95_mm']:.2f} mm  within 2 sigma {out['within_2sigma']:.2f}", flush=True)
    return out


def run(n: int = N_RUNS) -> dict:
    """Measure ``n`` boxes per case; ``{"rests_<case>_<metric>": value}``.

    Args:
        n: boxes per case.
    """
    res = {}
    for kind in ("clean", "hand", "clack"):
        for k, v in _measure(kind, n).items():
            res[f"rests_{kind}_{k}"] = v
    return res


if __name__ == "__main__":
    run(int(sys.argv[1]) if len(sys.argv) > 1 else N_RUNS)
