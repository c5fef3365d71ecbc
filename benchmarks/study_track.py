"""Studies behind the README's track section that `benchmarks/run.py track` does not print.

Usage: ``python benchmarks/study_track.py [turn|impacts|height|unmodelled ...]`` (default all; a few
minutes). Reads the x-io long walk in place (``bench_track._xio_path``) and says so when absent.

- ``impacts``: heel strikes passed to the filter as impacts (``rests.find_impacts``, velocity
  step 0.5 m/s or 0.1 m/s) against none, on 50 four-stride simulated walks at 100/200/400 Hz
  (level floor off and auto) and on x-io.
- ``height``: the x-io unaided height (+0.4 m) against the noise model (sampling error and
  scale/misalignment noise on/off), against 1 % accelerometer and gyro scale errors, the ZUPT
  innovations against a gyro time shift (x-io, and a simulated walk with a 4 ms gyro delay),
  and the smartphone profile's scale/misalignment sigmas propagated to the end
  (``geometry.sensor_error_jacobian``).
- ``heightcause``: candidate causes of the x-io unaided height (issue 12): the raw file's
  duplicated rows, held samples and drop-outs (and the height with the drop-outs filled or
  doubled, and on simulated walks with 1.1 % of the samples dropped), a flipped or swapped gyro
  axis, clipping, the accelerometer's |f| at the stands and its scale, gyro scale (all axes and
  per axis) against the ZUPT innovations and the horizontal closure, the foot's rotation during
  stance, and the point the ZUPTs hold still (the specific force moved to another point of the
  rigid foot; the stance pivot fitted from the stance accelerometer).
- ``unmodelled``: the acceleration-proportional noise off/on, 20 ten-stride walks at 200 Hz.
- ``topview``: the x-io loop as a text plot (the README's figure): path ``.``, stances ``o``,
  start ``S``, end ``E`` (under ``S`` when they share a cell), equal scale on both axes.
- ``strikes``: the mechanisation's own integration error (one ``nav_step`` per interval from
  the true state, noise-free walks) summed over each heel strike (heel strike to stance) and
  over each swing of walks without impacts, against the sampling-error sigma the filter models.
- ``turn``: the heading sigma checked where no stop enters (DEVELOPMENT walks only, IPOL subjects
  1-2): the out and the back leg of a 10 m out-and-back are antiparallel, so the angle between
  the straight lines through their stances is the heading error the turn left; against the
  model's sigma of it (the gyro scale/misalignment part, exact, and the filter's yaw sigma grown
  between the legs), ``|angle| / sigma`` has median 0.67 and 95 % within 2 when honest.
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
        ts = [float(imu.t[i]) for i, *_ in find_impacts(imu)]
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


@contextlib.contextmanager
def _fixed_stances(imu, cfg):
    """Keep ``track``'s stances at the ones found on ``imu`` (transformed copies keep them)."""
    import importlib

    tr = importlib.import_module("phonenav.track")  # the module (phonenav.track is the function)

    orig = tr._foot_rests
    found = orig(imu, cfg)
    tr._foot_rests = lambda im, c: found
    try:
        yield found[0]
    finally:
        tr._foot_rests = orig


def _moved_point(imu, d_body):
    """The specific force at the point ``d_body`` (m, body frame) of the rigid foot:
    ``f_P = f + dw/dt x d + w x (w x d)``; the gyro is the same everywhere."""
    import dataclasses

    wd = np.gradient(imu.gyro, imu.t, axis=0)
    return dataclasses.replace(imu, accel=imu.accel + np.cross(wd, d_body) + np.cross(imu.gyro, np.cross(imu.gyro, d_body)))


def _foot_axes(imu, res):
    """(3, 3) body-frame columns forward, left, up of the foot at stance: up from the stance
    attitude, forward from the stride's horizontal direction seen from the stance before it."""
    R, p, st = res.solution.R, res.p, res.rests
    up = np.mean([R[s.i_start].T @ [0, 0, 1.0] for s in st[1:-1]], axis=0)
    fwd = np.zeros(3)
    for a, b in zip(st[1:-1], st[2:]):
        d = p[b.i_start] - p[a.i_end - 1]
        d[2] = 0
        fwd += R[a.i_start].T @ (d / np.linalg.norm(d))
    up /= np.linalg.norm(up)
    fwd -= (fwd @ up) * up
    fwd /= np.linalg.norm(fwd)
    return np.column_stack([fwd, np.cross(up, fwd), up])


def heightcause() -> None:
    import dataclasses

    from scipy.interpolate import CubicSpline
    from scipy.signal import savgol_filter

    from phonenav.track import TrackConfig, track
    from phonenav.walk import simulate_walk

    imu = _xio()
    if imu is None:
        return
    off = TrackConfig(level_floor="off")
    raw = np.loadtxt(_xio_path(), delimiter=",", skiprows=1)
    dt_raw = np.diff(raw[:, 0])
    same = lambda a, b: np.all(raw[1:, a:b] == raw[:-1, a:b], axis=1)
    w_raw = np.radians(np.linalg.norm(raw[1:, 1:4], axis=1))
    held = same(1, 4) & (dt_raw > 0)
    print(f"raw: {len(raw)} rows, {np.sum(dt_raw == 0)} repeat the previous stamp ({np.sum((dt_raw == 0) & same(1, 7))} of them "
          f"with all values equal); with a new stamp, gyro repeated {held.sum()} times (|w| <= {np.degrees(w_raw[held].max()):.1f} deg/s), "
          f"accelerometer {np.sum(same(4, 7) & (dt_raw > 0))}; largest |w| {np.degrees(w_raw.max()):.0f} deg/s, |f| "
          f"{np.abs(raw[:, 4:7]).max():.1f} g (NGIMU ranges 2000 deg/s, 16 g)")
    dt = np.diff(imu.t)
    gap = dt > 1.5 * np.median(dt)
    n_miss = int(np.round(dt[gap] / np.median(dt)).sum() - gap.sum())
    fast = np.sum(gap & (np.linalg.norm(imu.gyro[:-1], axis=1) > np.radians(100)))
    r0 = track(imu, "foot", config=off)
    print(f"as read: {len(imu.t)} samples, {gap.sum()} drop-outs ({n_miss} samples, {fast} at |w| > 100 deg/s): "
          f"height {r0.final_displacement[2]:+.3f} m, horizontal {np.hypot(*r0.final_displacement[:2]):.3f} m")
    tu = np.arange(imu.t[0], imu.t[-1], np.median(dt))
    filled = dataclasses.replace(imu, t=tu, accel=CubicSpline(imu.t, imu.accel)(tu), gyro=CubicSpline(imu.t, imu.gyro)(tu))
    keep = np.ones(len(imu.t), bool)
    keep[np.where(gap)[0] + 1] = False
    keep[-1] = True
    doubled = dataclasses.replace(imu, t=imu.t[keep], accel=imu.accel[keep], gyro=imu.gyro[keep])
    for label, im in (("drop-outs filled (cubic spline, uniform grid)", filled), ("one more sample dropped after each drop-out", doubled)):
        r = track(im, "foot", config=off)
        print(f"{label}: height {r.final_displacement[2]:+.3f} m")
    rng = np.random.default_rng(0)
    for seed in (3, 4):
        tr, sim = simulate_walk(seed, n_strides=20, rate_hz=400.0)
        k = np.ones(len(sim.t), bool)
        k[rng.choice(np.arange(1, len(sim.t) - 1), int(0.011 * len(sim.t)), replace=False)] = False
        e = [track(im, "foot", config=off).final_displacement[2] - (tr.p[-1, 2] - tr.p[0, 2])
             for im in (sim, dataclasses.replace(sim, t=sim.t[k], accel=sim.accel[k], gyro=sim.gyro[k]))]
        print(f"simulated walk {seed} (20 strides, 400 Hz): height error {e[0]:+.3f} m, with 1.1 % of samples dropped {e[1]:+.3f} m")
    for label, g in (("gyro x negated", imu.gyro * [-1, 1, 1]), ("gyro y negated", imu.gyro * [1, -1, 1]),
                     ("gyro x and y swapped", imu.gyro[:, [1, 0, 2]])):
        r = track(dataclasses.replace(imu, gyro=g), "foot", config=off)
        print(f"{label}: end {np.round(r.final_displacement, 2)} m")
    i0, i1 = r0.rests[0].i_start, r0.rests[0].i_end
    f_stand = np.linalg.norm(imu.accel[i0:i1].mean(0))
    F = np.array([imu.accel[s.i_start:s.i_end].mean(0) for s in r0.rests])
    u = F / np.linalg.norm(F, axis=1)[:, None]
    um = u.mean(0) / np.linalg.norm(u.mean(0))
    tilt = np.degrees(np.arccos(np.clip(u @ um, -1, 1)))
    print(f"stances: |f| {np.linalg.norm(F, axis=1).mean():.3f} +- {np.linalg.norm(F, axis=1).std():.3f} m/s^2, attitude within "
          f"{np.median(tilt):.1f} deg (median; max {tilt.max():.1f}) of their mean: too few poses for a multi-pose calibration; "
          f"first stand |f| {f_stand:.3f} m/s^2; filter accelerometer bias at the end {np.round(r0.solution.ba[-1], 3)} m/s^2")
    cfg = TrackConfig(level_floor="off", zupt_sigma=0.02)
    axes = _foot_axes(imu, r0)
    with _fixed_stances(imu, cfg) as stances:

        def show(label, im):
            r = track(im, "foot", config=cfg)
            nu = np.asarray(r.solution.zupt_innovations)
            print(f"{label}: height {r.final_displacement[2]:+.3f} m, horizontal {np.hypot(*r.final_displacement[:2]):.3f} m, "
                  f"ZUPT innovations sum of squares {np.sum(nu ** 2):.3f} (m/s)^2 (stance sigma 2 cm/s, stances fixed)", flush=True)

        show(f"accelerometer x {9.81 / f_stand:.4f} (first stand |f| to 9.81)", dataclasses.replace(imu, accel=imu.accel * 9.81 / f_stand))
        for k in (0.98, 0.99, 1.0, 1.01, 1.02):
            show(f"gyro x {k}", dataclasses.replace(imu, gyro=imu.gyro * k))
        for j, name in enumerate(("forward", "left (pitch)", "up")):
            S = np.eye(3) + 0.02 * np.outer(axes[:, j], axes[:, j])
            show(f"gyro {name} axis x 1.02", dataclasses.replace(imu, gyro=imu.gyro @ S.T))
        wn = np.linalg.norm(imu.gyro, axis=1)
        quiet = [np.convolve(wn[s.i_start:s.i_end], np.ones(4) / 4, "valid").min() for s in stances[1:-1]]
        mean_w = np.array([imu.gyro[s.i_start:s.i_end].mean(0) for s in stances[1:-1]]) @ axes
        print(f"foot rotation in stance: |w| {np.degrees(np.median([wn[s.i_start:s.i_end].mean() for s in stances[1:-1]])):.1f} deg/s "
              f"(median of stance means), {np.degrees(np.median(quiet)):.1f} deg/s in each stance's quietest 10 ms; mean rate "
              f"(forward, left, up) {np.round(np.degrees(mean_w.mean(0)), 1)} deg/s")
        for a in (-0.06, -0.03, 0.03):
            show(f"ZUPT point {a * 100:+.0f} cm forward of the IMU", _moved_point(imu, axes @ [a, 0, 0]))
        for name, j in (("left", 1), ("up", 2)):
            show(f"ZUPT point 3 cm {name} of the IMU", _moved_point(imu, axes[:, j] * 0.03))
        # rigid rotation about a still pivot: f - b_a - R^T g = dw/dt x r + w x (w x r), r = IMU - pivot
        step = np.median(dt)
        wd = savgol_filter(imu.gyro, 15, 2, deriv=1, delta=step, axis=0)
        sk = lambda v: np.cross(v[:, None, :], -np.eye(3)[None])  # sk(v) @ x = v x x
        M = sk(wd) + sk(imu.gyro) @ sk(imu.gyro)
        e = imu.accel - r0.solution.ba - np.einsum("nji,j->ni", r0.solution.R, [0, 0, 9.81])
        rows = np.concatenate([np.arange(s.i_start, s.i_end) for s in stances[1:-1]])
        r_b, *_ = np.linalg.lstsq(M[rows].reshape(-1, 3), e[rows].reshape(-1), rcond=None)
        resid = e[rows].reshape(-1) - M[rows].reshape(-1, 3) @ r_b
        print(f"stance pivot fitted from the stance accelerometer: IMU minus pivot {np.round(axes.T @ r_b * 100, 1)} cm "
              f"(forward, left, up); residual {resid.std():.2f} of {e[rows].std():.2f} m/s^2 rms")
        show("ZUPT point at that pivot", _moved_point(imu, -r_b))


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
    from phonenav.eskf.events import unresolved_curvature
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
                m = unresolved_curvature(f)
                spans = (zip(tr.meta["heel_strike_s"], tr.rests[1:, 0]) if part == "heel strike"
                         else zip(tr.meta["toe_off_s"], tr.meta["heel_strike_s"]))
                for a, b in spans:
                    e, var = np.zeros(3), np.zeros(3)
                    for i in range(int(np.floor(a * rate)), int(np.ceil(b * rate))):
                        qq, vv, pp = q[i].copy(), tr.v[i].copy(), tr.p[i].copy()
                        nav_step(qq, vv, pp, w[i], w[i + 1], f[i], f[i + 1], dt, g_n)
                        e += vv - tr.v[i + 1]
                        var += (dt / 12 * tr.R[i] @ m[i + 1]) ** 2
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


def _leg_direction(P) -> np.ndarray:
    c = P - P.mean(axis=0)
    u = np.linalg.svd(c)[2][0]
    return u if u @ (P[-1] - P[0]) > 0 else -u


def turn() -> None:
    from bench_track import IPOL_DEV, _data_root, _read, ipol_walks

    from phonenav.track import track
    from phonenav.tracknoise import gyro_heading_sensitivity

    root = _data_root()
    if root is None:
        print("shared data not found: skipped")
        return
    z, ang = [], []
    for name, path, _ in ipol_walks(root, IPOL_DEV):
        imu = _read(path)
        res = track(imu, "foot")
        sol, k = res.solution, res.farthest[0]
        mids = np.array([(w.i_start + w.i_end) // 2 for w in res.zupts])
        mo, mb = mids[mids < k], mids[mids > k]
        mo, mb = mo[len(mo) // 4:], mb[:max(3, 3 * len(mb) // 4)]  # the straight parts, not the turn
        a, b = _leg_direction(res.p[mo, :2]), _leg_direction(res.p[mb, :2])
        dpsi = float(np.arctan2(a[0] * b[1] - a[1] * b[0], -(a @ b)))  # 0 when antiparallel
        A, _ = gyro_heading_sensitivity(imu.t, sol.R, imu.gyro - sol.bg, sol.v)
        dA = A[mb].mean(axis=0) - A[mo].mean(axis=0)
        pr = res.profile
        var = np.array([pr.gyro_scale_sigma**2] * 3 + [pr.gyro_misalignment_sigma**2] * 6)
        grow = max(sol.std_att[mb, 2].mean() ** 2 - sol.std_att[mo, 2].mean() ** 2, 0.0)
        sig = float(np.sqrt(dA**2 @ var + grow))
        z.append(abs(dpsi) / sig)
        ang.append(abs(np.degrees(dpsi)))
        print(f"  {name}: legs {np.degrees(dpsi):+.2f} deg off antiparallel, sigma {np.degrees(sig):.2f} deg")
    z = np.array(z)
    print(f"DEVELOPMENT ({len(z)} walks): median |angle| {np.median(ang):.2f} deg; |angle| / sigma median "
          f"{np.median(z):.2f}, {100 * np.mean(z <= 2):.0f} % within 2 (honest: 0.67, 95 %)")


if __name__ == "__main__":
    studies = {"turn": turn, "impacts": impacts, "height": height, "unmodelled": unmodelled, "strikes": strikes,
               "topview": topview, "heightcause": heightcause}
    for name in sys.argv[1:] or list(studies):
        print(f"== {name}", flush=True)
        studies[name]()
