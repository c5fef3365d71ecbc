"""`phonenav track` on the x-io long walk (real foot-mounted NGIMU) and on simulated walks.

Reads ``../shared/data/xio-long-walk/long_walk.csv`` (relative to the repository, or
``$PHONENAV_XIO_WALK``) when present and says so when not; never copies it. Prints and returns:

- x-io, default foot settings: final displacement (m), its sigma, the horizontal part, the
  unaided one (no level-floor aid), distance (m), stance count, run time (s);
- the detector comparison on x-io (SHOE, angular-rate energy, acceleration moving variance,
  acceleration magnitude; threshold shifts 0, -0.5, -1 decades), same filter;
- the same settings on 50 simulated 10-stride walks at 200 Hz: stances found, worst boundary
  error, closure within 2 sigma, median |error|/sigma;
- the effect of the options: heading hold on, level floor off, on x-io and the simulations;
- the unaided closure (level floor off) on 50 four-stride walks at 100, 200 and 400 Hz with the
  filter's sampling-error model on and off (within 2 sigma, median |e|/sigma, RMS height error);
- x-io, unaided: the height gained per swing and per stance (median), and the unaided height
  with the gyro stream moved by -5 .. +5 ms against the accelerometer.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
XIO = Path(os.environ.get("PHONENAV_XIO_WALK", HERE.parent.parent.parent / "shared" / "data" / "xio-long-walk" / "long_walk.csv"))
XIO_OWN_M = 0.421
N_SIM = 50


def _xio_path() -> Path | None:
    for p in (XIO, Path("/work/shared/data/xio-long-walk/long_walk.csv")):
        if p.exists():
            return p
    return None


def _xio(out: dict) -> None:
    from phonenav.cli.track import TRACK_MAX_GAP_S
    from phonenav.io import ReadOptions, read_recording
    from phonenav.stance import StanceConfig
    from phonenav.track import TrackConfig, track

    path = _xio_path()
    if path is None:
        print(f"x-io long walk not found at {XIO}: skipped (set PHONENAV_XIO_WALK)")
        return
    imu = read_recording(str(path), ReadOptions(max_gap=TRACK_MAX_GAP_S))
    from phonenav.walk import simulate_walk

    track(simulate_walk(0, n_strides=3)[1], "foot")  # JIT warm-up
    t0 = time.perf_counter()
    res = track(imu, "foot")
    dt = time.perf_counter() - t0
    d = res.to_json_dict()
    print(f"x-io long walk ({path}): {d['n_rests']} stances, distance {d['distance_m']:.2f} m, final displacement "
          f"{d['final_displacement_m']:.3f} m +- {d['final_displacement_sigma_m']:.3f} m (horizontal "
          f"{d['final_displacement_horizontal_m']:.3f} m; without the level-floor aid "
          f"{d['final_displacement_unaided_m']:.3f} m); x-io's own {XIO_OWN_M} m; {dt:.2f} s")
    out.update({"track_xio_final_displacement_m": d["final_displacement_m"],
                "track_xio_final_sigma_m": d["final_displacement_sigma_m"],
                "track_xio_final_horizontal_m": d["final_displacement_horizontal_m"],
                "track_xio_final_unaided_m": d["final_displacement_unaided_m"],
                "track_xio_distance_m": d["distance_m"], "track_xio_stances": d["n_rests"],
                "track_xio_run_s": dt})
    print("detector comparison on x-io (final displacement m / horizontal m / stances):")
    table = {}
    for det in ("shoe", "are", "amv", "mag"):
        row = []
        for shift in (0.0, -0.5, -1.0):
            try:
                r = track(imu, "foot", config=TrackConfig(stance=StanceConfig(detector=det, threshold_shift=shift)))
                f = float(np.linalg.norm(r.final_displacement))
                row.append(f"{f:6.3f} / {np.hypot(*r.final_displacement[:2]):6.3f} / {len(r.rests):3d}")
                table[f"{det}{shift:+.1f}"] = f
            except Exception as exc:  # a detector that finds no walk
                row.append(f"refused ({str(exc)[:30]})")
        print(f"  {det:5s} shift  0: {row[0]}   -0.5: {row[1]}   -1: {row[2]}")
    out["track_xio_detectors_final_m"] = table
    for label, cfg in (("heading hold on", TrackConfig(heading_hold=True)), ("level floor off", TrackConfig(level_floor="off"))):
        r = track(imu, "foot", config=cfg)
        print(f"  option {label}: final displacement {np.linalg.norm(r.final_displacement):.3f} m "
              f"(horizontal {np.hypot(*r.final_displacement[:2]):.3f} m)")
        out[f"track_xio_{label.replace(' ', '_')}_final_m"] = float(np.linalg.norm(r.final_displacement))
    from phonenav.timealign import apply_time_offset

    r = track(imu, "foot", config=TrackConfig(level_floor="off"))
    pr = [(st.i_start, st.i_end - 1) for st in r.rests]
    swing = [r.p[pr[k + 1][0], 2] - r.p[pr[k][1], 2] for k in range(len(pr) - 1)]
    stance = [r.p[b, 2] - r.p[a, 2] for a, b in pr[1:-1]]
    print(f"  unaided height: {np.median(swing) * 1e3:.1f} mm gained per swing, {np.median(stance) * 1e3:.1f} mm per "
          f"stance (medians); its sigma at the end {np.sqrt(r.final_cov[2, 2]):.3f} m")
    row = []
    for shift_ms in (-5.0, -2.5, 0.0, 2.5, 5.0):  # gyro moved later (+) / earlier (-) against the accelerometer
        im = apply_time_offset(imu, -shift_ms * 1e-3) if shift_ms else imu
        rr = track(im, "foot", config=TrackConfig(level_floor="off"))
        row.append(f"{shift_ms:+.1f} ms: {rr.final_displacement[2]:+.3f} m")
    print("  unaided height with the gyro moved later by " + ", ".join(row))
    out["track_xio_unaided_height_per_swing_m"] = float(np.median(swing))


def _sim(out: dict) -> None:
    from phonenav.track import TrackConfig, track
    from phonenav.walk import simulate_walk

    for label, cfg in (("default", TrackConfig()), ("heading hold on", TrackConfig(heading_hold=True)),
                       ("level floor off", TrackConfig(level_floor="off"))):
        t0 = time.perf_counter()
        z, err, worst, found, total = [], [], 0.0, 0, 0
        for seed in range(N_SIM):
            truth, imu = simulate_walk(seed, n_strides=10, rate_hz=200.0)
            r = track(imu, "foot", config=cfg)
            e = np.linalg.norm(r.final_displacement - (truth.p[-1] - truth.p[0]))
            z.append(e / r.final_sigma)
            err.append(e)
            got = np.array([[s.t_start, s.t_end] for s in r.rests])
            total += len(truth.rests)
            if len(got) == len(truth.rests):
                found += len(got)
                b = np.abs(got - truth.rests)
                b[0, 0] = 0.0
                worst = max(worst, float(b.max()))
        z = np.array(z)
        dt = time.perf_counter() - t0
        print(f"simulated walks ({label}; {N_SIM} x 10 strides, 200 Hz): stances {found}/{total}, worst boundary "
              f"{worst * 1e3:.0f} ms, closure within 2 sigma {np.mean(z <= 2) * 100:.0f} %, median |e|/sigma "
              f"{np.median(z):.2f}, median |e| {np.median(err) * 100:.1f} cm; {dt:.1f} s")
        key = label.replace(" ", "_")
        out[f"track_sim_{key}_within_2sigma"] = float(np.mean(z <= 2))
        out[f"track_sim_{key}_median_error_m"] = float(np.median(err))
        if label == "default":
            out["track_sim_stances_found"] = found / total
            out["track_sim_worst_boundary_s"] = worst


def _sim_unaided(out: dict) -> None:
    from phonenav.track import TrackConfig, track
    from phonenav.walk import simulate_walk

    for rate in (100.0, 200.0, 400.0):
        for model in (True, False):
            z, ez = [], []
            for seed in range(N_SIM):
                truth, imu = simulate_walk(1000 + seed, n_strides=4, rate_hz=rate, stand_s=1.5)
                r = track(imu, "foot", config=TrackConfig(level_floor="off", sampling_error=model))
                e = r.final_displacement - (truth.p[-1] - truth.p[0])
                z.append(np.linalg.norm(e) / r.final_sigma)
                ez.append(e[2])
            z = np.array(z)
            print(f"unaided closure, {N_SIM} x 4 strides at {rate:.0f} Hz, sampling-error model {'on ' if model else 'off'}: "
                  f"within 2 sigma {int(np.sum(z <= 2))}/{N_SIM}, median |e|/sigma {np.median(z):.2f}, "
                  f"RMS height error {np.sqrt(np.mean(np.square(ez))) * 100:.1f} cm")
            if model:
                out[f"track_sim_unaided_{rate:.0f}hz_within_2sigma"] = float(np.mean(z <= 2))


def run() -> dict:
    out: dict = {}
    _xio(out)
    _sim(out)
    _sim_unaided(out)
    return out


if __name__ == "__main__":
    run()
