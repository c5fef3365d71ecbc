"""Stillness of a static record: honest standard errors of means, window statistics, the motion
check, trimming the handling at the ends, spikes and steps, and the seed's integrated-spread experiment."""

from __future__ import annotations

import math

import numpy as np

from ..data import ImuData, RecordingError
from ..frames import GRAVITY

# ------------------------------------------------------------------------- means and stillness


def standard_error_of_mean(x: np.ndarray, rate_hz: float, n_batches: int = 10) -> tuple[float, dict]:
    """Standard error of the mean of a correlated series (N,).

    Two estimates, the larger is returned: batch means (``std(batch means) / sqrt(n_batches)``)
    and Allan-based (``adev(tau_L) sqrt(tau_L / T)``, the white extrapolation from the longest
    tau with >= 8 independent clusters; exact for white noise, ``adev(T) = SE`` there). The naive
    ``sigma / sqrt(N)`` is returned in the dict for comparison only.

    Args:
        x: (N,) samples.
        rate_hz: sample rate, Hz.
        n_batches: number of batches for the batch-means estimate.
    """
    x = np.asarray(x, float)
    N = len(x)
    T = N / rate_hz
    naive = float(np.std(x, ddof=1) / math.sqrt(N))
    nb = max(2, min(n_batches, N // 2))
    L = N // nb
    bm = x[: nb * L].reshape(nb, L).mean(axis=1)
    se_bm = float(np.std(bm, ddof=1) / math.sqrt(nb))
    m = 2 ** int(max(0, math.floor(math.log2(max(N // 8, 1)))))
    import allantools  # a second to import; measure needs the rest of this module, not this

    _, ad, _, _ = allantools.oadev(x, rate=rate_hz, data_type="freq", taus=[m / rate_hz])
    se_al = float(ad[0] * math.sqrt((m / rate_hz) / T)) if len(ad) else naive
    return max(se_bm, se_al, naive), {"batch_means": se_bm, "allan": se_al, "naive": naive}


def window_stats(imu: ImuData, window_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Non-overlapping windows: (start index (W,), accel mean (W,3), accel std (W,), gyro mean (W,3),
    gyro std (W,)); the std is that of the vector norm's deviation (root of summed axis variances).

    Args:
        imu: the recording.
        window_s: window length, s.
    """
    L = max(2, int(round(window_s * imu.rate_hz)))
    W = len(imu) // L
    if W < 1:
        raise RecordingError(imu.source, f"record too short ({imu.duration:.2f} s) for {window_s} s windows")
    a = imu.accel[: W * L].reshape(W, L, 3)
    w = imu.gyro[: W * L].reshape(W, L, 3)
    return (
        np.arange(W) * L,
        a.mean(axis=1),
        np.sqrt(a.var(axis=1).sum(axis=1)),
        w.mean(axis=1),
        np.sqrt(w.var(axis=1).sum(axis=1)),
    )


def check_static(imu: ImuData, g: float = GRAVITY, window_s: float = 1.0, max_tilt_deg: float = 2.0) -> list[str]:
    """Raise :class:`RecordingError` if the phone visibly moved; return warnings for brief bumps.

    A window is disturbed when its accel or gyro std exceeds 5x the 10th percentile of all windows
    (plus a floor of 0.02 m/s^2, 0.005 rad/s). Moving means: more than 1 % of windows disturbed, the
    gravity direction (window means) turning by more than ``max_tilt_deg``, or ``|f|`` far from g.

    Args:
        imu: the record.
        g: local gravity, m/s^2 (the mean |f| must be within 10 % of it).
        window_s: window, s.
        max_tilt_deg: largest accepted change of the gravity direction, deg.
    """
    src = imu.source
    warnings: list[str] = []
    i0, am, asd, wm, wsd = window_stats(imu, window_s)
    mag = np.linalg.norm(am.mean(axis=0))
    if abs(mag - g) > 0.1 * g:
        raise RecordingError(src, f"mean |specific force| is {mag:.3f} m/s^2, not ~{g:.2f}: not a phone at rest (or wrong units)")
    thr_a = 5 * np.percentile(asd, 10) + 0.02
    thr_w = 5 * np.percentile(wsd, 10) + 0.005
    bad = (asd > thr_a) | (wsd > thr_w)
    u = am / np.linalg.norm(am, axis=1, keepdims=True)
    u0 = np.median(u, axis=0)
    u0 /= np.linalg.norm(u0)
    tilt = np.degrees(np.arccos(np.clip(u @ u0, -1, 1)))
    moved = tilt > max_tilt_deg
    frac = bad.mean()
    if frac > 0.01 or moved.any():
        k = int(np.argmax(bad | moved))
        t_first = imu.t[i0[k]] - imu.t[0]
        why = f"gravity direction turned by up to {tilt.max():.1f} deg" if moved.any() else f"{100 * frac:.0f} % of 1-s windows show motion"
        raise RecordingError(
            src, f"the phone moved ({why}, first at t = {t_first:.1f} s); characterize needs the phone lying still - trim the record or record again"
        )
    if bad.any():
        ts = ", ".join(f"{imu.t[i0[k]] - imu.t[0]:.0f}" for k in np.flatnonzero(bad)[:5])
        warnings.append(f"brief disturbances at t = {ts} s ({int(bad.sum())} window(s)); they inflate the long-tau Allan deviation")
    return warnings


def _disturbed(imu: ImuData, window_s: float, max_tilt_deg: float):
    i0, am, asd, wm, wsd = window_stats(imu, window_s)
    bad = (asd > 5 * np.percentile(asd, 10) + 0.02) | (wsd > 5 * np.percentile(wsd, 10) + 0.005)
    u = am / np.linalg.norm(am, axis=1, keepdims=True)
    u0 = np.median(u, axis=0)
    u0 /= np.linalg.norm(u0)
    tilt = np.degrees(np.arccos(np.clip(u @ u0, -1, 1)))
    return i0, bad | (tilt > max_tilt_deg)


def disturbed_samples(imu: ImuData, window_s: float = 1.0, max_tilt_deg: float = 2.0) -> np.ndarray:
    """(N,) bool: the samples in windows that :func:`check_static` calls disturbed (a bump).

    Args:
        imu: the record.
        window_s: window, s.
        max_tilt_deg: as in :func:`check_static`.
    """
    out = np.zeros(len(imu), bool)
    if imu.duration < 2 * window_s:
        return out
    i0, bad = _disturbed(imu, window_s, max_tilt_deg)
    L = int(i0[1] - i0[0]) if len(i0) > 1 else len(imu)
    for k in np.flatnonzero(bad):
        out[i0[k]:i0[k] + L] = True
    return out


def trim_handling(imu: ImuData, window_s: float = 1.0, max_trim_fraction: float = 0.2, max_tilt_deg: float = 2.0) -> tuple[ImuData, list[str]]:
    """Cut the handling at the start and end of a static record (putting the phone down, picking
    it up): keep the longest run of undisturbed 1-s windows (criteria of :func:`check_static`)
    less 2 s margins, if it holds >= ``1 - max_trim_fraction`` of the record; else return ``imu``
    unchanged (then :func:`check_static` decides).

    Args:
        imu: the record.
        window_s: window, s.
        max_trim_fraction: most of the record that may be cut.
        max_tilt_deg: as in :func:`check_static`.
    """
    if imu.duration < 20 * window_s:
        return imu, []
    i0, bad = _disturbed(imu, window_s, max_tilt_deg)
    if not bad.any():
        return imu, []
    good = np.concatenate([[0], (~bad).astype(int), [0]])
    d = np.diff(good)
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    if starts.size == 0:
        return imu, []
    k = int(np.argmax(ends - starts))
    a, b = starts[k] + 2, ends[k] - 2
    if b <= a or (b - a) < (1 - max_trim_fraction) * len(bad) - 4 or bad[starts[k]:ends[k]].any():
        return imu, []
    L = int(i0[1] - i0[0]) if len(i0) > 1 else len(imu)
    j0, j1 = int(i0[a]), int(min(len(imu), i0[b - 1] + L))
    out = imu.slice(j0, j1)
    msg = f"trimmed handling: {imu.t[j0] - imu.t[0]:.0f} s at the start and {imu.t[-1] - imu.t[j1 - 1]:.0f} s at the end"
    return out, [msg]


# --------------------------------------------------------------------------- integrated spread


def integrated_spread(imu: ImuData, window_s: float = 10.0, n_points: int = 50, compensation: dict | None = None,
                      labels: dict | None = None) -> dict:
    """The seed's experiment: integrate the resting signal over K non-overlapping windows.

    Velocity ``v_k(t) = int_0^t (f - mean f) dt`` (gravity and bias removed by the mean) and angle
    ``theta_k(t) = int_0^t (w - mean w) dt``, trapezoidal, each window from zero. The spread across
    windows (std over k) grows as ``N sqrt(t)`` for white noise (random-walk law) and faster once
    bias instability shows. Returns ``t`` (M,), ``vel_spread``, ``ang_spread`` (M, 3),
    ``n_windows`` (the fewer of the two sensors'), ``window_s``. ``compensation``:
    ``{"accel": (3,), "gyro": (3,)}`` temperature coefficients to remove first (as
    :func:`characterize` did, ``Characterization.temperature_compensation``).

    Args:
        imu: the static record.
        window_s: window length, s.
        n_points: log-spaced times at which the spread is reported.
        compensation: temperature coefficients to remove, or None.
        labels: ``{"accel": (N,), "gyro": (N,)}`` piece of each sample, -1 left out
            (``Characterization.cleaning[...].labels``): only windows inside one piece count, and
            the mean is that piece's; None: the whole record is one piece.
    """
    L = max(2, int(round(window_s * imu.rate_hz)))
    K = len(imu) // L
    out = {"window_s": window_s}
    idx = np.unique(np.geomspace(1, max(L - 1, 1), n_points).astype(int))
    d = np.diff(imu.t[: K * L])
    d = np.concatenate([d, d[-1:]]).reshape(K, L)[:, :-1, None] if K else None
    counts = []
    for key, name, y in (("vel_spread", "accel", imu.accel), ("ang_spread", "gyro", imu.gyro)):
        if compensation is not None and imu.temperature is not None and np.any(compensation.get(name, 0)):
            y = y - np.outer(imu.temperature - imu.temperature.mean(), np.asarray(compensation[name], float))
        lab = np.zeros(len(imu), int) if labels is None or labels.get(name) is None else np.asarray(labels[name])
        lw = lab[: K * L].reshape(K, L)
        keep = (lw.min(axis=1) == lw.max(axis=1)) & (lw[:, 0] >= 0)
        counts.append(int(keep.sum()))
        if keep.sum() < 3:
            raise RecordingError(imu.source, f"record too short for integrated spread ({int(keep.sum())} clean windows of "
                                             f"{window_s:g} s, need 3)")
        z = y[: K * L].reshape(K, L, 3).copy()
        for k in np.unique(lw[keep, 0]):
            sel = keep & (lw[:, 0] == k)
            z[sel] -= z[sel].reshape(-1, 3).mean(axis=0)
        z, dk = z[keep], d[keep]
        inc = 0.5 * (z[:, 1:] + z[:, :-1]) * dk
        cum = np.concatenate([np.zeros((len(z), 1, 3)), np.cumsum(inc, axis=1)], axis=1)
        out[key] = cum[:, idx].std(axis=0, ddof=1)
    out["n_windows"] = min(counts)
    out["t"] = imu.t[idx] - imu.t[0]
    return out


def predicted_spread(t, white: float, gm_sigma: float = 0.0, gm_tau: float = 1.0, rrw: float = 0.0) -> np.ndarray:
    """Std of ``int_0^t y dt`` for the noise model: white ``N^2 t`` (random-walk law), Gauss-Markov
    ``2 s^2 T^2 (t/T - 1 + e^{-t/T})`` (-> ``s^2 t^2`` for t << T: a bias held over the window),
    rate random walk ``K^2 t^3 / 3``.

    Args:
        t: times, s.
        white: N, [y]/sqrt(Hz).
        gm_sigma, gm_tau: Gauss-Markov 1-sigma [y] and correlation time, s.
        rrw: K, [y]/s/sqrt(Hz).
    """
    t = np.asarray(t, float)
    x = t / gm_tau
    gm = 2 * gm_sigma**2 * gm_tau**2 * np.where(x < 1e-4, x**2 / 2, x - 1 + np.exp(-x))
    return np.sqrt(white**2 * t + gm + rrw**2 * t**3 / 3)


# ------------------------------------------------------------------------------- spikes and steps


def _median_width(rate_hz: float, window_s: float) -> int:
    """Odd number of samples, at least 7, of a running median over ``window_s``."""
    return max(7, int(round(window_s * rate_hz)) | 1)


def rolling_median(y: np.ndarray, rate_hz: float, window_s: float = 0.1, at: np.ndarray | None = None) -> np.ndarray:
    """Centred running median of each column of ``y`` (N,) or (N, k) over ``window_s`` (an odd
    number of samples, at least 7, so a run of up to 3 outlying samples never sets it; a step is
    followed within half the window); the ends repeat the first and last sample.

    Args:
        y: samples.
        rate_hz: sample rate, Hz.
        window_s: window, s.
        at: sample indices to evaluate it at (default all).
    """
    y = np.asarray(y, float)
    h = _median_width(rate_hz, window_s) // 2
    at = np.arange(len(y)) if at is None else np.asarray(at, int)
    out = np.empty((len(at),) + y.shape[1:])
    for c0 in range(0, len(at), 65536):  # bounded memory: (chunk, window, k)
        idx = np.clip(at[c0:c0 + 65536, None] + np.arange(-h, h + 1), 0, len(y) - 1)
        out[c0:c0 + 65536] = np.median(y[idx], axis=1)
    return out


def spikes_and_medians(y: np.ndarray, rate_hz: float, k_sigma: float = 10.0, window_s: float = 0.1,
                       sigma_window_s: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """:func:`find_spikes` and the running median at the spikes ((S,), (S, k)): the value to put in their place.

    Args:
        y: samples (any unit), (N,) or (N, k).
        rate_hz: sample rate, Hz.
        k_sigma: threshold in robust sigmas.
        window_s: window of the running median, s.
        sigma_window_s: blocks whose median residuals give the robust sigma, s.
    """
    y = np.asarray(y, float)
    y = y[:, None] if y.ndim == 1 else y
    L = max(5, int(round(sigma_window_s * rate_hz)))
    W = len(y) // L
    if W < 1 or len(y) < 7:
        return np.zeros(0, int), np.zeros((0, y.shape[1]))
    med = np.median(y[: W * L].reshape(W, L, -1), axis=1)
    ref = np.vstack([np.repeat(med, L, axis=0), np.repeat(med[-1:], len(y) - W * L, axis=0)])
    r = y - ref
    s = 1.4826 * np.median(np.abs(r), axis=0) + 1e-300
    # a sample k sigma off the running median is more than k/2 sigma off its block's median unless
    # a step of more than k/2 sigma lies in the block, and then the block's samples past it are candidates too
    cand = np.flatnonzero((np.abs(r) > 0.5 * k_sigma * s).any(axis=1))
    loc = rolling_median(y, rate_hz, window_s, at=cand)
    hit = cand[(np.abs(y[cand] - loc) > k_sigma * s).any(axis=1)]
    out = np.zeros(len(y), bool)
    out[hit] = True
    d = np.diff(np.concatenate([[0], out.astype(int), [0]]))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    keep = [np.arange(a, b) for a, b in zip(starts, ends) if b - a <= 3]
    sp = np.concatenate(keep) if keep else np.zeros(0, int)
    return sp, loc[np.searchsorted(cand, sp)] if sp.size else np.zeros((0, y.shape[1]))


def find_spikes(y: np.ndarray, rate_hz: float, k_sigma: float = 10.0, window_s: float = 0.1) -> np.ndarray:
    """Sample indices of isolated outliers in a static channel ``y`` (N,) or (N, 3).

    A spike is more than ``k_sigma`` robust sigmas (``1.4826 MAD`` of the residual from each 2-s
    block's median, per axis) off the running median (:func:`rolling_median`, ``window_s``), in a
    run of at most 3 samples (a longer run is motion, not a spike). The running median follows a
    bias step, so the samples beside one are not taken for spikes.

    Args:
        y: samples (any unit).
        rate_hz: sample rate, Hz.
        k_sigma: threshold in robust sigmas.
        window_s: window of the running median, s.
    """
    return spikes_and_medians(y, rate_hz, k_sigma, window_s)[0]


def find_steps(y: np.ndarray, rate_hz: float, window_s: float = 2.0, span: int = 3, k_sigma: float = 8.0,
               despike: bool = True) -> list[tuple[int, np.ndarray]]:
    """Abrupt changes of the mean of a static channel ``y`` (N, 3) - e.g. an OS re-calibration of the gyro bias.

    Window means ``m_j`` over ``window_s``; at each window edge the difference of the means of the
    ``span`` windows after and before it; its noise is the robust sigma of adjacent-window
    differences (``1.4826 MAD / sqrt(2)``, what the Allan deviation at ``window_s`` measures, so a
    slow drift does not count); edges beyond ``k_sigma`` of it, one per run (the largest).
    Spikes (:func:`find_spikes`) are replaced by the running median first.

    Args:
        y: (N, 3) samples (any unit).
        rate_hz: sample rate, Hz.
        window_s: window, s.
        span: windows averaged on each side.
        k_sigma: threshold.
        despike: replace the spikes first (False: ``y`` has none left).

    Returns:
        ``[(sample index of the step, (3,) size)]``.
    """
    y = np.array(y, float)
    L = max(2, int(round(window_s * rate_hz)))
    W = len(y) // L
    if W < 2 * span + 2:
        return []
    if despike:
        spikes, values = spikes_and_medians(y, rate_hz)
        y[spikes] = values
    m = y[: W * L].reshape(W, L, 3).mean(axis=1)
    s = 1.4826 * np.median(np.abs(np.diff(m, axis=0)), axis=0) / math.sqrt(2.0) + 1e-300
    c = np.vstack([np.zeros((1, 3)), np.cumsum(m, axis=0)])
    j = np.arange(span, W - span + 1)
    d = (c[j + span] - c[j]) / span - (c[j] - c[j - span]) / span
    z = np.max(np.abs(d) / s, axis=1)
    hit = z > k_sigma
    out = []
    k = 0
    while k < len(j):
        if not hit[k]:
            k += 1
            continue
        e = k
        while e < len(j) and hit[e]:
            e += 1
        best = k + int(np.argmax(z[k:e]))
        out.append((int(j[best] * L), d[best].copy()))
        k = e
    return out
