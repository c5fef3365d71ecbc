"""Live guidance lag behind the phone at 100 Hz, and the cost of one tracker update.

A fake phyphox phone (``tests/phyphox_fakeserver.py``, 127.0.0.1) replays a simulated box
(smartphone preset, seed 4, 25.7 s, 100 Hz) in REAL time; ``phonenav record``'s Recorder polls it
every 0.1 s over HTTP exactly as it polls a phone. Reported:

- data lag: after each tracker update, the age of the newest sample it has processed
  (wall clock now - the moment the phone measured it), s: median, 95th percentile, max;
- "move on" lag: from the moment the phone has been still 2.0 s on a corner to the line telling the
  user to move on, s (max over the corners);
- "rest found" lag: from the end of a rest (the phone leaves the corner) to the line counting it, s
  (includes the deliberate wait of RestConfig.jolt_max_s + LiveConfig.settle_margin_s = 0.45 s that tells a move from a jolt);
- tracker update time (trailing window) vs the detector on the whole recording, ms, for the box and
  for a 10-minute recording (the box repeated).

Target (issue 13): guidance lags the phone by under 0.5 s at 100 Hz.
Run: ``python benchmarks/run.py live``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))


def _live_run():
    from phyphox_fakeserver import FakePhone, FakePhyphoxServer, simulated_box

    from phonenav.cli.record import Recorder
    from phonenav.imu import preset
    from phonenav.io.phyphox_remote import PhyphoxClient

    streams, _ = simulated_box(seed=4)
    phone = FakePhone(streams, step_s=None, speed=1.0)
    lags, events, update_s = [], [], []
    with FakePhyphoxServer(phone) as srv:
        rec = Recorder(PhyphoxClient("127.0.0.1", srv.port, 2.0), "box", preset("smartphone"), poll_s=0.1,
                       say=lambda text, t=None: None)
        rec.connect()
        update = rec.tracker.update

        def timed(ta, a, tg, w):
            t0 = time.perf_counter()
            out = update(ta, a, tg, w)
            now = time.perf_counter()
            if len(ta) < 10 or len(tg) < 10:
                return out
            update_s.append(now - t0)
            lags.append(now - (phone.started_wall + max(ta[-1], tg[-1])))
            events.extend((now, e) for e in out)
            return out

        rec.tracker.update = timed
        rec.record()
        start = phone.started_wall
        requests = rec.client.requests
    move = [now - (start + e.t - e.duration + rec.tracker.target_rest_s) for now, e in events
            if e.kind == "rest-long-enough"]
    found = [now - (start + e.t) for now, e in events if e.kind == "rest-found"]
    return np.array(lags), np.array(move), np.array(found), np.array(update_s), requests, len(events)


def _update_cost():
    from phyphox_fakeserver import simulated_box

    from phonenav.live import RestTracker
    from phonenav.rests import find_rests

    streams, imu = simulated_box(seed=4)
    out = {}
    for minutes in (None, 10):
        reps = 1 if minutes is None else int(np.ceil(minutes * 60 / imu.duration))
        span = imu.duration + 0.01
        t = np.concatenate([imu.t + k * span for k in range(reps)])
        a, w = np.tile(imu.accel, (reps, 1)), np.tile(imu.gyro, (reps, 1))
        from phonenav.data import ImuData

        whole = ImuData(t, a, w, meta={"source": "bench"})
        tracker = RestTracker("path")  # open-ended: counts every rest
        tracker.warm_up()
        k_end = len(t)
        steps = range(k_end - 3000, k_end, 10) if reps > 1 else range(300, k_end, 10)
        cost = []
        for k in steps:
            t0 = time.perf_counter()
            tracker.update(t[:k], a[:k], t[:k], w[:k])
            cost.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _ in range(3):
            find_rests(whole, profile=tracker.profile, margin_s=0.0)
        full = (time.perf_counter() - t0) / 3
        label = f"{whole.duration:.0f}s"
        out[label] = (float(np.median(cost)), float(full))
    return out


def run() -> dict:
    lags, move, found, upd, requests, n_events = _live_run()
    print(f"live box at 100 Hz, real time, poll 0.1 s: {len(lags)} updates, {requests} requests, {n_events} events")
    print(f"  data lag (newest sample processed): median {np.median(lags):.3f} s, 95% {np.percentile(lags, 95):.3f} s, "
          f"max {lags.max():.3f} s")
    print(f"  'move on' lag after 2.0 s still: median {np.median(move):.3f} s, max {move.max():.3f} s ({len(move)} corners)")
    print(f"  'rest found' lag after the rest ends: median {np.median(found):.3f} s, max {found.max():.3f} s "
          f"(includes the 0.45 s jolt wait)")
    print(f"  tracker update: median {np.median(upd) * 1e3:.1f} ms, max {upd.max() * 1e3:.1f} ms")
    cost = _update_cost()
    for label, (window, full) in cost.items():
        print(f"  recording {label}: tracker update {window * 1e3:.1f} ms, detector on the whole recording "
              f"{full * 1e3:.1f} ms")
    return {"live_data_lag_s": {"median": float(np.median(lags)), "p95": float(np.percentile(lags, 95)),
                                "max": float(lags.max())},
            "live_move_on_lag_s": {"median": float(np.median(move)), "max": float(move.max())},
            "live_rest_found_lag_s": {"median": float(np.median(found)), "max": float(found.max())},
            "live_update_ms": {label: window * 1e3 for label, (window, _) in cost.items()},
            "live_full_detector_ms": {label: full * 1e3 for label, (_, full) in cost.items()}}


if __name__ == "__main__":
    run()
