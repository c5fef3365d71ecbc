"""`phonenav track` on real foot walks (IPOL gait data set, the x-io long walk) and simulated walks.

Real walks are read in place from ``../shared/data`` (relative to the repository, or
``$PHONENAV_SHARED_DATA``) when present, and skipped with a message when not; never copied.

The split: the IPOL subjects 1 and 2 (20 walks) and the x-io long walk are the DEVELOPMENT set
(every setting of ``track`` was chosen on them); subject 3 (12 walks) is HELD OUT (run only to
report). Each is shown separately and together.

Per IPOL walk (default settings, the reader's own time base from ``PacketCounter``, no ``--rate``):
the closure (end minus start, horizontal) in % of the distance walked and against its RMS sigma
(``closure_sigma_m``), the farthest point from the start (10 m out and back: ~10 m), the stance
agreement with the data set's reference footsteps (F1 of the stance samples, heel-strike and
toe-off errors in ms), reliability and refusals. The walker stops "near" the start, not on it
(the data set gives no tolerance): the closure is measured against zero, so its numbers include
where the walker stopped. ``closure_at_stop``: the same at the trial's end (``TrialBoundaries``),
before the steps some walkers took after it. ``left_minus_right``: the two feet of one walk ended
where the walker stopped, so ``e_L - e_R`` against ``sqrt(sigma_L^2 + sigma_R^2)`` checks the sigma
without the stop. The statistic is ``|e| / sqrt(trace)`` of a 2-D error: for an honest Gaussian its
median is 0.67 (one dominant axis) to 0.83 (round), and 95-98 % are within 2. ``stance_nis_per_dof``:
each walk's median over its stances of the ZUPT innovations' NIS per degree of freedom (1 when the
stance model holds).

The x-io long walk (~60 m loop, ends where it started): final displacement (3-D and horizontal)
against its sigma. Simulated walks: two-sided coverage per scenario (level, 5 % ramp, 20 s pause,
5 % lost packets, shuffles) and the largest true speed under a ZUPT.
"""

from __future__ import annotations

import glob
import json
import os
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
SHARED = Path(os.environ.get("PHONENAV_SHARED_DATA", HERE.parent.parent.parent / "shared" / "data"))
IPOL_DEV, IPOL_HELDOUT = (1, 2), (3,)


def _data_root() -> Path | None:
    for p in (SHARED, Path("/work/shared/data")):
        if p.exists():
            return p
    return None


def _xio_path() -> Path | None:
    """The x-io long walk's CSV, or None (``study_track.py`` uses it too)."""
    root = _data_root()
    p = root / "xio-long-walk" / "long_walk.csv" if root else None
    return p if p is not None and p.exists() else None


def ipol_walks(root: Path, subjects) -> list[tuple[str, Path, dict]]:
    """``(name, recording, metadata)`` of the IPOL walks of ``subjects``, in name order."""
    out = []
    for f in sorted(glob.glob(str(root / "ipol-gait-s1-3" / "*_?f.txt"))):
        name = Path(f).stem
        if int(name.split("-")[0]) in subjects:
            out.append((name, Path(f), json.loads(Path(f[:-7] + ".json").read_text())))
    return out


def _read(path: Path):
    from phonenav.cli.track import TRACK_MAX_GAP_S
    from phonenav.io import ReadOptions, read_recording

    return read_recording(str(path), ReadOptions(max_gap=TRACK_MAX_GAP_S))


def ipol_row(name: str, path: Path, meta: dict, config=None) -> dict:
    """One IPOL walk tracked with default settings: the numbers of the module docstring."""
    from phonenav.data import RecordingError
    from phonenav.stance import stance_agreement
    from phonenav.track import track

    imu = _read(path)
    try:
        res = track(imu, "foot", config=config)
    except RecordingError as exc:
        return {"name": name, "refused": str(exc)}
    d = res.final_displacement
    close = float(np.hypot(d[0], d[1]))
    ev = np.array(meta["LeftFootEvents" if name.endswith("lf") else "RightFootEvents"])
    ag = stance_agreement(imu.t, res.rests, ev, 100.0)
    stop = np.searchsorted(np.rint(imu.t * 100.0), meta["TrialBoundaries"][1])
    stop = min(stop, len(imu) - 1)
    ds = res.p[stop, :2] - res.p[0, :2]
    return {"name": name, "refused": None, "reliable": res.reliable, "distance_m": res.distance_m,
            "closure_m": close, "closure_pct": 100 * close / res.distance_m, "closure_sigma_m": res.closure_sigma,
            "closure_z": close / res.closure_sigma, "closure_at_stop_pct": 100 * float(np.hypot(*ds)) / res.distance_m,
            "farthest_m": res.farthest[1], "f1": ag.f1, "tp_fp_fn": ag.counts,
            "start_ms": ag.start_ms.tolist(), "end_ms": ag.end_ms.tolist(), "missed": ag.missed,
            "codes": sorted({w.code for w in res.warnings}), "closure_xy_m": [float(d[0]), float(d[1])],
            "stance_nis_per_dof": (res.monitor.to_json_dict()["stance_nis_per_dof_median"]
                                   if res.monitor is not None else None)}


def summarise(rows: list[dict], label: str) -> dict:
    """Medians, p90, coverage and stance agreement over ``rows`` (one line printed)."""
    ok = [r for r in rows if not r["refused"]]
    if not ok:
        print(f"  {label}: no walk tracked")
        return {}
    c = np.array([r["closure_pct"] for r in ok])
    z = np.array([r["closure_z"] for r in ok])
    far = np.array([r["farthest_m"] for r in ok])
    tp, fp, fn = np.sum([r["tp_fp_fn"] for r in ok], axis=0)
    f1_pooled = 2 * tp / (2 * tp + fp + fn)
    st = np.abs(np.concatenate([r["start_ms"] for r in ok]))
    en = np.abs(np.concatenate([r["end_ms"] for r in ok]))
    out = {"walks": len(rows), "refused": len(rows) - len(ok), "unreliable": sum(not r["reliable"] for r in ok),
           "closure_median_pct": float(np.median(c)), "closure_p90_pct": float(np.percentile(c, 90)),
           "closure_at_stop_median_pct": float(np.median([r["closure_at_stop_pct"] for r in ok])),
           "closure_at_stop_p90_pct": float(np.percentile([r["closure_at_stop_pct"] for r in ok], 90)),
           "within_2sigma": float(np.mean(z <= 2.0)), "median_abs_err_over_sigma": float(np.median(z)),
           "farthest_minus_10m_median_m": float(np.median(np.abs(far - 10.0))),
           "f1_pooled": float(f1_pooled), "f1_min": float(min(r["f1"] for r in ok)),
           "heel_strike_error_median_ms": float(np.median(st)), "toe_off_error_median_ms": float(np.median(en)),
           "missed_stances": int(sum(r["missed"] for r in ok)),
           "stance_nis_per_dof_median": float(np.median([r["stance_nis_per_dof"] for r in ok
                                                          if r["stance_nis_per_dof"] is not None] or [np.nan]))}
    lr = left_minus_right(ok)
    if lr.size:
        out.update({"left_minus_right_within_2sigma": float(np.mean(lr <= 2.0)),
                    "left_minus_right_median_z": float(np.median(lr)), "left_minus_right_pairs": int(lr.size)})
    print(f"  {label:22s} {out['walks']:2d} walks, {out['refused']} refused, {out['unreliable']} unreliable | closure "
          f"median {out['closure_median_pct']:.2f} %, p90 {out['closure_p90_pct']:.2f} % (at the stop "
          f"{out['closure_at_stop_median_pct']:.2f} / {out['closure_at_stop_p90_pct']:.2f} %) | within 2 sigma "
          f"{100 * out['within_2sigma']:.0f} %, median |e|/sigma {out['median_abs_err_over_sigma']:.2f} | farthest "
          f"|d - 10 m| median {out['farthest_minus_10m_median_m']:.2f} m | stance F1 {out['f1_pooled']:.3f} (min "
          f"{out['f1_min']:.3f}), heel strike {out['heel_strike_error_median_ms']:.0f} ms, toe-off "
          f"{out['toe_off_error_median_ms']:.0f} ms (median |error|), {out['missed_stances']} missed | stance NIS/dof "
          f"median {out['stance_nis_per_dof_median']:.2f}"
          + (f" | left minus right foot: {100 * out['left_minus_right_within_2sigma']:.0f} % within 2 sigma (median "
             f"{out['left_minus_right_median_z']:.2f}, {out['left_minus_right_pairs']} walks)" if lr.size else ""),
          flush=True)
    return out


def left_minus_right(rows: list[dict]) -> np.ndarray:
    """``|e_L - e_R| / sqrt(sigma_L^2 + sigma_R^2)`` per walk tracked on both feet: the walker's own
    stop (where the walk really ended) is common to both feet and cancels; what is left is the two
    IMUs' navigation errors, independent where the model says so (their gyros, their swings)."""
    by = {r["name"]: r for r in rows}
    z = []
    for name, a in by.items():
        b = by.get(name[:-2] + "rf")
        if name.endswith("lf") and b is not None:
            e = np.subtract(a["closure_xy_m"], b["closure_xy_m"])
            z.append(float(np.hypot(*e)) / float(np.hypot(a["closure_sigma_m"], b["closure_sigma_m"])))
    return np.array(z)


def _ipol(root: Path, out: dict) -> None:
    t0 = time.perf_counter()
    rows = {}
    for label, subjects in (("dev", IPOL_DEV), ("heldout", IPOL_HELDOUT)):
        rows[label] = [ipol_row(*w) for w in ipol_walks(root, subjects)]
    dt = time.perf_counter() - t0
    print(f"IPOL gait walks, default settings ({dt:.1f} s on a shared machine):")
    per_subject = {}
    for s in (1, 2, 3):
        sel = [r for r in rows["dev"] + rows["heldout"] if r["name"].startswith(f"{s}-")]
        per_subject[s] = summarise(sel, f"subject {s}{' (held out)' if s == 3 else ''}")
    for label, sel in (("DEVELOPMENT (1-2)", rows["dev"]), ("HELD OUT (3)", rows["heldout"]),
                       ("ALL", rows["dev"] + rows["heldout"])):
        s = summarise(sel, label)
        key = {"DEVELOPMENT (1-2)": "dev", "HELD OUT (3)": "heldout", "ALL": "all"}[label]
        for k, v in s.items():
            out[f"track_ipol_{key}_{k}"] = v
    for s, d in per_subject.items():
        for k in ("f1_pooled", "heel_strike_error_median_ms", "toe_off_error_median_ms"):
            if k in d:
                out[f"track_ipol_subject{s}_{k}"] = d[k]
    bad = [r["name"] for r in rows["dev"] + rows["heldout"] if r["refused"]]
    if bad:
        print("  refused:", ", ".join(bad))


def _xio(root: Path, out: dict) -> None:
    from phonenav.track import TrackConfig, track
    from phonenav.walk import simulate_walk

    path = root / "xio-long-walk" / "long_walk.csv"
    if not path.exists():
        print(f"x-io long walk not found at {path}: skipped")
        return
    imu = _read(path)
    track(simulate_walk(0, n_strides=3)[1], "foot")  # JIT warm-up
    t0 = time.perf_counter()
    res = track(imu, "foot")
    dt = time.perf_counter() - t0
    d = res.final_displacement
    h = float(np.hypot(d[0], d[1]))
    print(f"x-io long walk (development): {len(res.rests)} stances, {len(res.zupts)} ZUPT windows, distance "
          f"{res.distance_m:.1f} m, end minus start {np.linalg.norm(d):.3f} m (horizontal {h:.3f} m +- "
          f"{res.closure_sigma:.3f} m RMS, height {d[2]:+.3f} m +- {np.sqrt(res.final_cov[2, 2]):.3f} m), farthest "
          f"{res.farthest[1]:.2f} m, reliable {res.reliable}, notices {sorted({w.code for w in res.warnings})}; "
          f"{dt:.2f} s")
    lf = track(imu, "foot", config=TrackConfig(level_floor="on"))
    dl = lf.final_displacement
    print(f"  with --level-floor on: {np.linalg.norm(dl):.3f} m (horizontal {np.hypot(dl[0], dl[1]):.3f} m; the height "
          "is then the assumption)")
    out.update({"track_xio_final_displacement_m": float(np.linalg.norm(d)), "track_xio_final_horizontal_m": h,
                "track_xio_closure_sigma_m": res.closure_sigma, "track_xio_height_m": float(d[2]),
                "track_xio_height_sigma_m": float(np.sqrt(res.final_cov[2, 2])),
                "track_xio_within_2sigma": bool(h <= 2 * res.closure_sigma),
                "track_xio_level_floor_on_final_m": float(np.linalg.norm(dl)),
                "track_xio_distance_m": res.distance_m, "track_xio_stances": len(res.rests), "track_xio_run_s": dt})


SCENARIOS = {"level": dict(rate_hz=100.0), "ramp5pct": dict(rate_hz=200.0, slope=0.05),
             "pause20s": dict(rate_hz=100.0, pause_s=20.0), "lost5pct": dict(rate_hz=100.0, lost=0.05),
             "shuffles": dict(rate_hz=100.0, n_strides=8, shuffles=3)}


def _sim(out: dict, n: int = 24) -> None:
    from phonenav.track import track
    from phonenav.walk import simulate_walk

    print(f"simulated walks ({n} per scenario, 6 strides unless said, default settings; two-sided coverage):")
    for name, kw in SCENARIOS.items():
        kw = {"n_strides": 6, **kw}
        zh, zz, vmax = [], [], 0.0
        for seed in range(n):
            truth, imu = simulate_walk(5000 + seed, **kw)
            r = track(imu, "foot")
            e = r.final_displacement - (truth.p[-1] - truth.p[0])
            zh.append(np.hypot(e[0], e[1]) / r.closure_sigma)
            zz.append(abs(e[2]) / np.sqrt(r.final_cov[2, 2]))
            sp = np.linalg.norm(np.column_stack([np.interp(imu.t, truth.t, truth.v[:, j]) for j in range(3)]), axis=1)
            vmax = max(vmax, max(sp[z.i_start:z.i_end].max() for z in r.zupts))
        zh, zz = np.array(zh), np.array(zz)
        print(f"  {name:9s} horizontal within 2 sigma {100 * np.mean(zh <= 2):.0f} % (median |e|/sigma "
              f"{np.median(zh):.2f}), height {100 * np.mean(zz <= 2):.0f} % ({np.median(zz):.2f}); largest true "
              f"speed under a ZUPT {vmax:.3f} m/s", flush=True)
        out[f"track_sim_{name}_within_2sigma"] = float(np.mean(zh <= 2))
        out[f"track_sim_{name}_median_z"] = float(np.median(zh))
        out[f"track_sim_{name}_height_within_2sigma"] = float(np.mean(zz <= 2))
        out[f"track_sim_{name}_max_zupt_speed_mps"] = vmax


def run() -> dict:
    out: dict = {}
    root = _data_root()
    if root is None:
        print(f"shared data not found at {SHARED}: real walks skipped (set PHONENAV_SHARED_DATA)")
    else:
        _xio(root, out)
        _ipol(root, out)
    _sim(out)
    return out


if __name__ == "__main__":
    run()
