"""Studies behind the README's track section that `benchmarks/run.py track` does not print.

Usage: ``python benchmarks/study_track.py [impacts|height|unmodelled ...]`` (default all; a few
minutes). Reads the x-io long walk in place (``bench_track._xio_path``) and says so when absent.

- ``impacts``: heel strikes passed to the filter as impacts (``rests.find_impacts``, velocity
  step 0.5 m/s or 0.1 m/s) against none, on 50 four-stride simulated walks at 100/200/400 Hz
  (level floor off and auto) and on x-io.
- ``height``: the x-io unaided height (+0.4 m) against the noise model (sampling error and
  scale/misalignment noise on/off), against 1 % accelerometer and gyro scale errors, the ZUPT
  innovations against a gyro time shift (x-io, and a simulated walk with a 4 ms gyro delay),
  and the smartphone profile's scale/misalignment sigmas propagated to the end
  (``geometry.sensor_error_jacobian``).
- ``unmodelled``: the acceleration-proportional noise off/on, 20 ten-stride walks at 200 Hz.
- ``topview``: the x-io loop as a text plot (the README's figure): path ``.``, stances ``o``,
  start ``S``, end ``E`` (under ``S`` when they share a cell), equal scale on both axes.
- ``strikes``: the mechanisation's own integration error (one ``nav_step`` per interval from
  the true state, noise-free walks) summed over each heel strike (heel strike to stance) and
  over each swing of walks without impacts, against the sampling-error sigma the filter models.
"""

from __future__ import annotations

import contextlib
import sys

import numpy as np

from bench_track import _xio_path

N_SIM = 50


@contextlib.contextmanager
def _filter_override(**fields):
    """Force FilterConfig fields inside ``track`` (which builds its own FilterConfig)."""
    import phonenav.eskf as eskf

    orig = eskf.FilterConfig
    eskf.FilterConfig = lambda **kw: orig(**{**kw, **fields})
    try:
        yield
    finally:
        eskf.FilterConfig = orig


@contextlib.contextmanager
def _with_impacts(sigma):
    """Pass ``rests.find_impacts`` to every ``run_filter`` call inside ``track``; yields a counter."""
    import phonenav.eskf as eskf
    from phonenav.rests.impacts import find_impacts

    orig = eskf.run_filter
    count = [0]

    def run(imu, pairs, profile, **kw):
        ts = [float(imu.t[i]) for i, _, _ in find_impacts(imu)]
        count[0] = len(ts)
        return orig(imu, pairs, profile, impacts=[(t, sigma) for t in ts], **kw)

    eskf.run_filter = run
    try:
        yield count
    finally:
        eskf.run_filter = orig


def _xio():
    from phonenav.cli.track import TRACK_MAX_GAP_S
    from phonenav.io import ReadOptions, read_recording

    path = _xio_path()
    if path is None:
        print("x-io long walk not found: its part skipped")
        return None
    return read_recording(str(path), ReadOptions(max_gap=TRACK_MAX_GAP_S))


def impacts() -> None:
    from phonenav.track import TrackConfig, track
    from phonenav.walk import simulate_walk

    imu_x = _xio()
    for sigma in (None, 0.5, 0.1):
        ctx = _with_impacts(sigma) if sigma else contextlib.nullcontext([0])
        with ctx as count:
            for rate in (100.0, 200.0, 400.0):
                for lf in ("off", "auto"):
                    z, e, n = [], [], []
                    for seed in range(N_SIM):
                        truth, imu = simulate_walk(1000 + seed, n_strides=4, rate_hz=rate, stand_s=1.5)
                        r = track(imu, "foot", config=TrackConfig(level_floor=lf))
                        err = np.linalg.norm(r.final_displacement - (truth.p[-1] - truth.p[0]))
                        z.append(err / r.final_sigma)
                        e.append(err)
                        n.append(count[0])
                    z = np.array(z)
                    print(f"impacts {sigma} m/s, {rate:.0f} Hz, level floor {lf}: within 2 sigma {int(np.sum(z <= 2))}/{N_SIM}, "
                          f"median |e|/sigma {np.median(z):.2f}, median |e| {np.median(e) * 100:.2f} cm, impacts per walk {np.mean(n):.1f}")
            if imu_x is not None:
                for lf in ("auto", "off"):
                    r = track(imu_x, "foot", config=TrackConfig(level_floor=lf))
                    print(f"impacts {sigma} m/s, x-io, level floor {lf}: {np.linalg.norm(r.final_displacement):.3f} m "
                          f"+- {r.final_sigma:.3f} m, {count[0]} impacts")


def height() -> None:
    from phonenav.data import ImuData
    from phonenav.geometry import _sensor_sigma_vector, sensor_error_jacobian
    from phonenav.imu import preset
    from phonenav.timealign import apply_time_offset
    from phonenav.track import TrackConfig, track
    from phonenav.walk import simulate_walk

    off = TrackConfig(level_floor="off")
    imu = _xio()
    if imu is not None:
        for fields in ({}, {"unmodelled": False}, {"sampling_error": False}, {"unmodelled": False, "sampling_error": False}):
            with _filter_override(**fields):
                r = track(imu, "foot", config=off)
            print(f"x-io unaided, filter {fields or 'as is'}: height {r.final_displacement[2]:+.3f} m +- {np.sqrt(r.final_cov[2, 2]):.3f} m")
        for label, im in (("accel x0.99", ImuData(imu.t, imu.accel * 0.99, imu.gyro, meta=imu.meta)),
                          ("accel x1.01", ImuData(imu.t, imu.accel * 1.01, imu.gyro, meta=imu.meta)),
                          ("gyro x0.99", ImuData(imu.t, imu.accel, imu.gyro * 0.99, meta=imu.meta)),
                          ("gyro x1.01", ImuData(imu.t, imu.accel, imu.gyro * 1.01, meta=imu.meta))):
            r = track(im, "foot", config=off)
            print(f"x-io unaided, {label}: height {r.final_displacement[2]:+.3f} m")
        r = track(imu, "foot", config=off)
        sol = r.solution
        idx = np.array([[s.i_start, s.i_end - 1] for s in r.rests])
        B = sensor_error_jacobian(sol.t, sol.R, imu.accel, imu.gyro, idx)[-3:]
        C = (B * _sensor_sigma_vector(preset("smartphone")) ** 2) @ B.T
        print(f"x-io: smartphone scale/misalignment sigmas at the end: {np.round(np.sqrt(np.diag(C)), 3)} m (x, y, z)")
    tr, sim = simulate_walk(3, n_strides=20, rate_hz=400.0)
    for label, base in (("x-io", imu), ("simulated walk, gyro 4 ms late", apply_time_offset(sim, -0.004))):
        if base is None:
            continue
        for d_ms in (-4.0, -2.0, 0.0, 2.0, 4.0):
            im = apply_time_offset(base, d_ms * 1e-3) if d_ms else base
            r = track(im, "foot", config=TrackConfig(level_floor="off", zupt_sigma=0.02))
            nu = np.asarray(r.solution.zupt_innovations)
            print(f"{label}, gyro moved {d_ms:+.0f} ms earlier: ZUPT innovations sum of squares {np.sum(nu ** 2):.4f} "
                  f"(m/s)^2, height {r.final_displacement[2]:+.3f} m")


def unmodelled() -> None:
    from phonenav.track import track
    from phonenav.walk import simulate_walk

    for flag in (False, True):
        z = []
        with _filter_override(unmodelled=flag):
            for seed in range(20):
                truth, imu = simulate_walk(seed, n_strides=10, rate_hz=200.0)
                r = track(imu, "foot")
                z.append(np.linalg.norm(r.final_displacement - (truth.p[-1] - truth.p[0])) / r.final_sigma)
        z = np.array(z)
        print(f"unmodelled noise {'on' if flag else 'off'}: 20 x 10 strides at 200 Hz, median |e|/sigma {np.median(z):.2f}, "
              f"within 2 sigma {int(np.sum(z <= 2))}/20")


def strikes() -> None:
    from phonenav.frames import dcm_to_quat, gravity_n
    from phonenav.strapdown import nav_step
    from phonenav.walk import foot_walk

    g_n = gravity_n(9.81)
    for rate in (100.0, 200.0, 400.0):
        for part in ("heel strike", "swing"):
            err, model = [], []
            for s in range(8):
                kw = {} if part == "heel strike" else {"impact_g": (1e-9, 2e-9)}
                tr = foot_walk(np.random.default_rng(s), n_strides=4, rate_hz=rate, **kw)
                f, w, q, dt = tr.specific_force(9.81), tr.w_b, dcm_to_quat(tr.R), 1.0 / rate
                spans = (zip(tr.meta["heel_strike_s"], tr.rests[1:, 0]) if part == "heel strike"
                         else zip(tr.meta["toe_off_s"], tr.meta["heel_strike_s"]))
                for a, b in spans:
                    e, var = np.zeros(3), np.zeros(3)
                    for i in range(int(np.floor(a * rate)), int(np.ceil(b * rate))):
                        qq, vv, pp = q[i].copy(), tr.v[i].copy(), tr.p[i].copy()
                        nav_step(qq, vv, pp, w[i], w[i + 1], f[i], f[i + 1], dt, g_n)
                        e += vv - tr.v[i + 1]
                        dm, d0, dp = (f[i + k + 1] - 2 * f[i + k] + f[i + k - 1] for k in (0, 1, 2))
                        u = d0 - 0.5 * (dm + dp)
                        var += (dt / 12 * tr.R[i] @ np.where(np.abs(d0) < np.abs(u), d0, u)) ** 2
                    err.append(e)
                    model.append(np.sqrt(var))
            err, model = np.array(err), np.array(model)
            rms = np.sqrt(np.mean(err**2, axis=0))
            print(f"{rate:.0f} Hz, {len(err)} x {part}: velocity integration error RMS {np.round(rms * 1e3, 1)} mm/s (x, y, z), "
                  f"modelled sigma RMS {np.round(np.sqrt(np.mean(model**2, axis=0)) * 1e3, 1)} mm/s")


def text_plot(x, y, marks=(), width=72) -> str:
    """A top view as text: cells of equal size in x and y (a character is ~2x as tall as wide).

    Args:
        x, y: the path, m.
        marks: ``(x, y, char)`` drawn over the path in order.
        width: columns.
    """
    x0, x1, y0, y1 = x.min(), x.max(), y.min(), y.max()
    cell = (x1 - x0) / (width - 1)
    rows = int(np.ceil((y1 - y0) / (2 * cell))) + 1
    grid = [[" "] * width for _ in range(rows)]

    def put(px, py, ch):
        grid[rows - 1 - int(round((py - y0) / (2 * cell)))][int(round((px - x0) / cell))] = ch

    for px, py in zip(x, y):
        put(px, py, ".")
    for px, py, ch in marks:
        put(px, py, ch)
    return "\n".join("".join(r).rstrip() for r in grid) + f"\n(one column = {cell:.2f} m, one row = {2 * cell:.2f} m)"


def topview() -> None:
    from phonenav.track import track

    imu = _xio()
    if imu is None:
        return
    res = track(imu, "foot")
    p = res.p - res.p[0]
    marks = [(*p[(r.i_start + r.i_end) // 2, :2], "o") for r in res.rests]
    marks += [(*p[-1, :2], "E"), (*p[0, :2], "S")]
    print(text_plot(p[:, 0], p[:, 1], marks))
    print("S = start; E = end, hidden under S when both fall in one cell")
    print(f"final displacement {np.linalg.norm(res.final_displacement):.3f} m, distance {res.distance_m:.1f} m")


if __name__ == "__main__":
    studies = {"impacts": impacts, "height": height, "unmodelled": unmodelled, "strikes": strikes,
               "topview": topview}
    for name in sys.argv[1:] or list(studies):
        print(f"== {name}", flush=True)
        studies[name]()
