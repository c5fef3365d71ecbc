"""Accuracy of the whole measuring chain on seeded realistic boxes (smartphone preset).

Each case: a box with sides U(0.1, 0.6) m, :func:`phonenav.motion.realistic` hand motion,
:func:`phonenav.imu.simulate_imu` with the ``smartphone`` preset, rests detected automatically,
:func:`phonenav.measure.measure`. Reported: rests found, median / 95th percentile
|dimension error| (length, width, height, mm), |raw side error| (mm), median |area| and |volume|
error (%), the 2-sigma coverage of every reported quantity (honest sigmas: 90-99 %), and the
chi-square of the box fit against chi2(dof) (tests the joint corner covariance as a whole).

Goals: every rest found; median |side error| <= 1.5 mm, p95 <= 5 mm; median |area| <= 0.7 %;
median |volume| <= 0.9 %. Usage: ``python benchmarks/bench_accuracy.py [N]`` (default 200).
"""

from __future__ import annotations

import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from scipy import stats

QUANTITIES = ("length", "width", "height", "area", "volume")


def one_case(seed: int) -> dict:
    """Simulate and measure box number ``seed``; errors against the truth."""
    from phonenav.imu import preset
    from phonenav.imu import simulate_imu
    from phonenav.measure import MeasureConfig, measure
    from phonenav.motion import realistic
    from phonenav.shapes import ShapeError

    profile = preset("smartphone")
    size = np.random.default_rng([seed, 7]).uniform(0.1, 0.6, 3)
    rng = np.random.default_rng(seed)
    motion = realistic("box", size, rng)
    imu = simulate_imu(motion, profile, rng)
    true_rests = np.asarray(motion.rests)
    out = {"seed": seed, "size": size.tolist(), "ok": False}
    t0 = time.perf_counter()
    try:
        m = measure(imu, "box", MeasureConfig(profile=profile))
    except ShapeError as exc:
        out["error"] = str(exc)
        return out
    out["seconds"] = time.perf_counter() - t0
    mids = np.array([(r.t_start + r.t_end) / 2 for r in m.rests.rests]) - imu.t[0]
    out["rests_ok"] = bool(len(mids) == len(true_rests) and np.all(
        (mids >= true_rests[:, 0]) & (mids <= true_rests[:, 1])))
    L, W, H = size
    truth = {"length": L, "width": W, "height": H, "area": L * W, "volume": L * W * H}
    for q in QUANTITIES:
        out[q] = getattr(m, q) - truth[q]
        out[q + "_sigma"] = getattr(m, q + "_sigma")
        out[q + "_true"] = truth[q]
    ts = np.linalg.norm(np.diff(motion.corners, axis=0), axis=1)
    out["side_err"] = (m.sides - ts).tolist()
    out["side_sigma"] = m.sides_sigma.tolist()
    out["chi2"], out["dof"] = m.chi2, m.dof
    out["fit_warning"] = "fit-chi2" in m.codes
    out["ok"] = True
    return out


def run(n: int = 200, workers: int | None = None) -> dict:
    workers = workers or min(4, os.cpu_count() or 1)
    t0 = time.perf_counter()
    if workers > 1:
        with ProcessPoolExecutor(workers) as ex:
            cases = list(ex.map(one_case, range(n)))
    else:
        cases = [one_case(s) for s in range(n)]
    wall = time.perf_counter() - t0
    ok = [c for c in cases if c["ok"]]
    failed = [c for c in cases if not c["ok"]]
    rests_ok = sum(c["ok"] and c["rests_ok"] for c in cases)
    dims = np.abs(np.array([[c[q] for q in ("length", "width", "height")] for c in ok])) * 1e3
    raw = np.abs(np.array([c["side_err"] for c in ok])) * 1e3
    area = np.abs(np.array([c["area"] / c["area_true"] for c in ok])) * 100
    vol = np.abs(np.array([c["volume"] / c["volume_true"] for c in ok])) * 100
    cover = {q: float(np.mean([abs(c[q]) <= 2 * c[q + "_sigma"] for c in ok])) for q in QUANTITIES}
    cover["sides"] = float(np.mean(np.abs(np.array([c["side_err"] for c in ok]))
                                   <= 2 * np.array([c["side_sigma"] for c in ok])))
    res = {
        "accuracy_cases": n,
        "accuracy_rests_all_found": rests_ok,
        "accuracy_side_err_median_mm": float(np.median(dims)),
        "accuracy_side_err_p95_mm": float(np.percentile(dims, 95)),
        "accuracy_raw_side_err_median_mm": float(np.median(raw)),
        "accuracy_raw_side_err_p95_mm": float(np.percentile(raw, 95)),
        "accuracy_area_err_median_pct": float(np.median(area)),
        "accuracy_volume_err_median_pct": float(np.median(vol)),
        "accuracy_seconds_per_case": float(np.median([c["seconds"] for c in ok])),
        "accuracy_fit_chi2_mean_over_dof": float(np.mean([c["chi2"] for c in ok]) / ok[0]["dof"]),
        "accuracy_fit_chi2_ks_p": float(stats.kstest([c["chi2"] for c in ok], stats.chi2(ok[0]["dof"]).cdf).pvalue),
        "accuracy_fit_warnings": int(sum(c["fit_warning"] for c in ok)),
        **{f"accuracy_coverage_2sigma_{q}": v for q, v in cover.items()},
    }
    print(f"{n} seeded realistic boxes (0.1-0.6 m, smartphone preset), {wall:.0f} s wall on {workers} worker(s)")
    print(f"  rests found correctly in      {rests_ok}/{n} runs" + (f"  (failed: {[(c['seed'], c.get('error')) for c in failed][:5]})" if failed else ""))
    print(f"  |L, W, H error|   median {res['accuracy_side_err_median_mm']:.2f} mm   p95 {res['accuracy_side_err_p95_mm']:.2f} mm   (goal 1.5 / 5)")
    print(f"  |raw side error|  median {res['accuracy_raw_side_err_median_mm']:.2f} mm   p95 {res['accuracy_raw_side_err_p95_mm']:.2f} mm")
    print(f"  |area error|      median {res['accuracy_area_err_median_pct']:.3f} %   (goal 0.7)")
    print(f"  |volume error|    median {res['accuracy_volume_err_median_pct']:.3f} %   (goal 0.9)")
    print("  2-sigma coverage  " + "  ".join(f"{q} {v * 100:.0f} %" for q, v in cover.items()) + "   (honest: 90-99 %)")
    print(f"  box fit chi2/dof  {res['accuracy_fit_chi2_mean_over_dof']:.2f}   KS p vs chi2({ok[0]['dof']}) "
          f"{res['accuracy_fit_chi2_ks_p']:.2f}   'does not fit' warnings {res['accuracy_fit_warnings']}   (consistent joint covariance: ~1, p not small, ~0)")
    print(f"  median measuring time per case {res['accuracy_seconds_per_case']:.2f} s")
    return res


if __name__ == "__main__":
    run(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
