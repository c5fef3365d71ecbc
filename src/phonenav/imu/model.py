"""Sensor simulation: motion (or a sampled :class:`~phonenav.motion.Truth`) -> :class:`Simulation`.

Measurement model, per stream (accelerometer: ``x = f_b``; gyro: ``x = w_nb^b``)::

    y = Q(sat(LP((I + diag(s + k_s dT) + M) x + b + b_fixed + k_b dT + b_gm(t) + b_rrw(t) + N sqrt(fs) w)))

with ``s`` scale-factor errors, ``M`` misalignment / cross-coupling (zero diagonal, six
independent elements), ``b`` the turn-on bias drawn per run, ``dT = T(t) - temperature_ref``,
``b_gm`` a first-order Gauss-Markov process (exact discretisation ``phi = exp(-dt/tau)``,
driving sigma ``sigma sqrt(1 - phi^2)``, started stationary), ``b_rrw`` a random walk
(variance ``K^2 t``, starting at 0), ``w ~ N(0, I)``, ``LP`` the phone's optional digital low-pass
(:mod:`phonenav.imu.stream`), ``sat`` clipping at +-full scale and ``Q`` rounding to the LSB.

Accelerometer and gyro run on their own clocks (rates, gyro clock offset, interval jitter); each
is sampled from ``motion.sample(t_stream)``. A motion with impacts (``motion.impact_windows``)
is sampled, for accelerometer samples whose interval touches an impact, as the mean over the
sample interval (centred) of the specific force clipped at the accelerometer's range at the
sensor's internal rate - an integrating, anti-aliased output, so a ~5 ms impact always shows
and loses what the clipping cut off (``accel_frontend="impact-mean"``, the default). With
``accel_frontend="point"`` every sample is the value at its instant (a 2 ms impact may fall
between two samples); with ``"mean"`` every sample is the interval mean (:func:`interval_mean`):
Gauss-Legendre (4 nodes, exact for polynomials of degree 7) on each piece between the motion's
breakpoints (:meth:`~phonenav.motion.Motion.breakpoints`: where its acceleration or a
derivative jumps), each piece touching an impact cut into :data:`MEAN_SUBPIECES` (the clipping's
kinks). Stream artefacts (time offset, low-pass, clumped stamps, drop-outs) then act on the streams as delivered. Both streams are linearly interpolated onto
one uniform time base by :func:`phonenav.data.align_streams`; where the output instants fall
between stream samples, interpolation lowers the white-noise variance by ``(1-u)^2 + u^2``
(``u`` the fraction of the interval), just as it does for a resampled phone log; statistics
that need the raw streams find them in ``Simulation.truth.streams``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..data import ImuData, align_streams
from ..frames import GRAVITY
from .stream import StreamArtefacts, clump_stamps, dropout_windows, keep_outside, lowpass, lowpass_group_delay
from .errors import TrueErrors, draw_errors, gauss_markov, random_walk
from ..sensors import SensorProfile

#: Smallest jittered sample interval, as a fraction of the nominal one (keeps clocks increasing).
MIN_INTERVAL_FRACTION = 0.1


def sample_times(duration: float, rate_hz: float, jitter: float, rng: np.random.Generator,
                 offset: float = 0.0) -> np.ndarray:
    """Sample instants of one sensor clock on ``[offset, duration]`` (s).

    Without jitter ``offset + k / rate_hz``. With jitter each interval is
    ``(1 + jitter z_k) / rate_hz``, ``z_k ~ N(0, 1)`` iid, floored at
    ``MIN_INTERVAL_FRACTION / rate_hz`` so the clock never goes backwards.

    Args:
        duration: end of the recording, s (the last sample is at or before it).
        rate_hz: nominal sample rate, Hz.
        jitter: relative standard deviation of each interval (0.01 = 1 %); 0 gives a regular clock.
        rng: random generator for the jitter (unused when ``jitter`` is 0).
        offset: time of the first sample, s; must be below ``duration``.

    Returns:
        (N,) increasing sample times, s.

    Raises:
        ValueError: ``offset`` is not below ``duration``.
    """
    span = float(duration) - float(offset)
    if span <= 0:
        raise ValueError(f"clock offset {offset} s is not inside the duration {duration} s")
    if jitter == 0:
        n = int(math.floor(span * rate_hz + 1e-9)) + 1
        return offset + np.arange(n) / rate_hz
    chunks = []
    total = 0.0
    n_est = int(span * rate_hz * 1.05) + 16
    while total <= span:
        dt = (1.0 + jitter * rng.standard_normal(n_est)) / rate_hz
        np.maximum(dt, MIN_INTERVAL_FRACTION / rate_hz, out=dt)
        chunks.append(dt)
        total += dt.sum()
        n_est = max(16, n_est // 10)
    t = offset + np.concatenate([[0.0], np.cumsum(np.concatenate(chunks))])
    return t[t <= duration]


# --------------------------------------------------------------------------- simulation


def _temperature_function(temperature, duration: float, truth_t: np.ndarray | None):
    """Normalise the ``temperature`` argument of :func:`simulate_imu` to ``T(t)`` (degC) or None."""
    if temperature is None:
        return None
    if callable(temperature):
        return lambda t: np.broadcast_to(np.asarray(temperature(t), float), np.shape(t)).astype(float)
    if np.isscalar(temperature):
        value = float(temperature)
        return lambda t: np.full(np.shape(t), value)
    if isinstance(temperature, (tuple, list)) and len(temperature) == 2 and np.ndim(temperature[0]) == 1:
        tt = np.asarray(temperature[0], float)
        vv = np.asarray(temperature[1], float)
        if tt.shape != vv.shape or tt.size < 2 or (np.diff(tt) <= 0).any():
            raise ValueError("temperature (t, values): need two equal-length arrays with t strictly increasing")
        return lambda t: np.interp(t, tt, vv)
    arr = np.asarray(temperature, float)
    if arr.ndim == 2 and arr.shape[0] == 2:
        return _temperature_function((arr[0], arr[1]), duration, truth_t)
    if arr.ndim != 1 or arr.size < 2:
        raise ValueError(f"temperature: expected None, a number, a callable T(t), a (t, values) pair or a 1-D array, got shape {arr.shape}")
    if truth_t is not None:
        if arr.size != truth_t.size:
            raise ValueError(f"temperature array has {arr.size} values, the truth has {truth_t.size} samples")
        grid = truth_t
    else:
        grid = np.linspace(0.0, duration, arr.size)
    return lambda t: np.interp(t, grid, arr)


def _corrupt(t, x, fs, prefix, p: SensorProfile, e: TrueErrors, temp_fn, rngs, lowpass_hz: float = 0.0,
             lowpass_order: int = 2):
    """Apply one stream's errors (and its low-pass, before clipping and quantisation); returns
    (y, additive bias series, gm start, gm end, rrw end)."""
    n = t.size
    dT = np.zeros(n) if temp_fn is None else temp_fn(t) - e.temperature_ref
    s = getattr(e, f"{prefix}_scale")
    ks = getattr(e, f"{prefix}_scale_temp_coeff")
    M = getattr(e, f"{prefix}_misalignment")
    y = x * (1.0 + s + ks * dT[:, None]) + x @ M.T
    bias = getattr(e, f"{prefix}_bias") + getattr(e, f"{prefix}_bias_temp_coeff") * dT[:, None]
    sigma_gm = getattr(p, f"{prefix}_bias_instability")
    if sigma_gm > 0:
        gm = gauss_markov(t, sigma_gm, getattr(p, f"{prefix}_bias_tau"), rngs["gm"])
        bias = bias + gm
        gm0, gm1 = gm[0].copy(), gm[-1].copy()
    else:
        gm0 = gm1 = np.zeros(3)
    k_rrw = getattr(p, f"{prefix}_rate_random_walk")
    if k_rrw > 0:
        rw = random_walk(t, k_rrw, rngs["rrw"])
        bias = bias + rw
        rw1 = rw[-1].copy()
    else:
        rw1 = np.zeros(3)
    bias = np.broadcast_to(bias, (n, 3))
    y = y + bias
    density = getattr(p, f"{prefix}_noise_density")
    if density > 0:
        y = y + density * math.sqrt(fs) * rngs["white"].standard_normal((n, 3))
    if lowpass_hz > 0:
        y = lowpass(y, lowpass_hz, fs, lowpass_order)
    fsc = getattr(p, f"{prefix}_full_scale")
    if fsc > 0:
        y = np.clip(y, -fsc, fsc)
    q = getattr(p, f"{prefix}_resolution")
    if q > 0:
        y = np.round(y / q) * q
    return y, np.array(bias), gm0, gm1, rw1


def _child_rngs(rng: np.random.Generator) -> dict:
    seeds = rng.integers(0, 2**63 - 1, size=9)
    names = ("static", "clock_accel", "clock_gyro", "accel_white", "gyro_white",
             "accel_gm", "gyro_gm", "accel_rrw", "gyro_rrw")
    out = {k: np.random.default_rng(int(s)) for k, s in zip(names, seeds)}
    out["artefacts"] = np.random.default_rng([int(s) for s in seeds] + [1])  # drawn without consuming rng
    return out




@dataclass
class RawStreams:
    """The two sensor streams as the phone delivers them (time stamps as logged), SI units.

    Attributes:
        t_accel: (Na,) accelerometer time stamps, s.
        accel: (Na, 3) specific force, m/s^2.
        t_gyro: (Ng,) gyro time stamps, s.
        gyro: (Ng, 3) angular rate, rad/s.
    """

    t_accel: np.ndarray
    accel: np.ndarray
    t_gyro: np.ndarray
    gyro: np.ndarray

    def as_dict(self) -> dict:
        """``{"accel": (t, xyz), "gyro": (t, xyz)}``, the ``streams=`` argument of the writers."""
        return {"accel": (self.t_accel, self.accel), "gyro": (self.t_gyro, self.gyro)}


@dataclass
class SimTruth:
    """What the simulator knows and a recording does not: kept next to the :class:`ImuData`.

    Attributes:
        errors: the realised sensor errors (:class:`~phonenav.imu.errors.TrueErrors`).
        streams: the delivered streams (:class:`RawStreams`), before alignment.
        t_accel_true: (Na,) true instants of the delivered accelerometer samples, s.
        t_gyro_true: (Ng,) true instants of the delivered gyro samples, s (stamp minus ``gyro_delay``).
        rests: (K, 2) true rest intervals, s (None when the motion has none).
        corners: (K, 3) the IMU's position during each rest, m, n frame.
        contact_points: (K, 3) the phone's touching point at each rest, m (= corners without a lever arm).
        artefacts: the :class:`~phonenav.imu.stream.StreamArtefacts` applied.
        dropouts: (D, 2) windows of lost samples, s.
        impacts: (I, 2) impact pulses of the motion, s.
        accel_group_delay: the accelerometer low-pass's group delay, s (0 without one).
        gyro_group_delay: the gyro low-pass's group delay, s.
        profile: the simulated profile.
        notes: what the simulation simplified.
    """

    errors: TrueErrors
    streams: RawStreams
    t_accel_true: np.ndarray
    t_gyro_true: np.ndarray
    rests: np.ndarray | None = None
    corners: np.ndarray | None = None
    contact_points: np.ndarray | None = None
    artefacts: StreamArtefacts = field(default_factory=StreamArtefacts)
    dropouts: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    impacts: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    accel_group_delay: float = 0.0
    gyro_group_delay: float = 0.0
    profile: SensorProfile | None = None
    notes: list = field(default_factory=list)

    @property
    def accel_gyro_offset(self) -> float:
        """True lag of the gyro stream behind the accelerometer's as stamped, s: a feature at time
        ``tau`` appears at ``tau + gyro_delay + gyro_group_delay`` in the gyro stream and at
        ``tau + accel_group_delay`` in the accelerometer's."""
        return float(self.artefacts.gyro_delay + self.gyro_group_delay - self.accel_group_delay)


@dataclass
class Simulation:
    """A simulated recording (:attr:`imu`, exactly what a reader returns) and its :attr:`truth`.

    Attributes:
        imu: the recording on one time base.
        truth: the simulator's truth (:class:`SimTruth`).
    """

    imu: ImuData
    truth: SimTruth


#: Sub-samples per accelerometer interval when averaging over an impact.
IMPACT_SUBSAMPLES = 64
#: Gauss-Legendre nodes per smooth piece of the integrating (``mean``) front end.
MEAN_NODES = 4
#: Pieces per interval piece that touches an impact (``mean`` front end): the clipping's kinks
#: fall inside them, where the error of the Gauss-Legendre rule is a few 1e-4 m/s^2 of the mean.
MEAN_SUBPIECES = 256


def _interval_mean_clipped(motion, t, dt, g, full_scale):
    """Specific force at the instants ``t`` as the mean over ``[t - dt/2, t + dt/2]`` of the
    internally clipped signal (IMPACT_SUBSAMPLES points per interval)."""
    u = (np.arange(IMPACT_SUBSAMPLES) + 0.5) / IMPACT_SUBSAMPLES - 0.5
    tt = (t[:, None] + u[None, :] * dt).reshape(-1)
    f = motion.sample(tt).specific_force(g)
    if full_scale > 0:
        f = np.clip(f, -full_scale, full_scale)
    return f.reshape(t.size, IMPACT_SUBSAMPLES, 3).mean(axis=1)


def interval_mean(motion, t, dt, g: float = GRAVITY, full_scale: float = 0.0) -> np.ndarray:
    """Specific force of an integrating accelerometer: at each stamp ``t`` the mean of
    ``clip(f_b)`` over ``[t - dt/2, t + dt/2]`` (module docstring), (N, 3) m/s^2.

    Args:
        motion: a :class:`~phonenav.motion.Motion` (``sample``, ``breakpoints``, ``impact_windows``).
        t: (N,) sample stamps, s.
        dt: interval length, s.
        g: local gravity, m/s^2.
        full_scale: clip ``|f|`` per axis at this, m/s^2 (0: no clipping).
    """
    t = np.asarray(t, float)
    x, w = np.polynomial.legendre.leggauss(MEAN_NODES)
    lo, hi = t - dt / 2.0, t + dt / 2.0
    br = np.asarray(motion.breakpoints(), float) if hasattr(motion, "breakpoints") else np.zeros(0)
    imp = np.asarray(getattr(motion, "impact_windows", np.zeros((0, 2))), float).reshape(-1, 2)
    n_in = np.searchsorted(br, hi, side="left") - np.searchsorted(br, lo, side="right")
    hard = (n_in > 0) | ~keep_outside(t, imp + np.array([-0.5, 0.5]) * dt)
    # smooth intervals: one Gauss-Legendre rule each
    easy = np.flatnonzero(~hard)
    nodes = [(t[easy, None] + 0.5 * dt * x[None, :]).reshape(-1)]
    weights = [np.tile(0.5 * w, easy.size)]
    owner = [np.repeat(easy, MEAN_NODES)]
    for i in np.flatnonzero(hard):
        edges = np.concatenate([[lo[i]], br[(br > lo[i]) & (br < hi[i])], [hi[i]]])
        for a, b in zip(edges[:-1], edges[1:]):
            touch = ((imp[:, 0] < b) & (imp[:, 1] > a)).any()
            cuts = np.linspace(a, b, MEAN_SUBPIECES + 1) if touch else np.array([a, b])
            c0, c1 = cuts[:-1, None], cuts[1:, None]
            nodes.append((0.5 * (c0 + c1) + 0.5 * (c1 - c0) * x[None, :]).reshape(-1))
            weights.append((0.5 * (c1 - c0) * w[None, :] / dt).reshape(-1))
            owner.append(np.full(nodes[-1].size, i))
    nodes, weights, owner = (np.concatenate(v) for v in (nodes, weights, owner))
    f = motion.sample(nodes).specific_force(g)
    if full_scale > 0:
        f = np.clip(f, -full_scale, full_scale)
    out = np.zeros((t.size, 3))
    np.add.at(out, owner, f * weights[:, None])
    return out


def _with_rates(p: SensorProfile, art: StreamArtefacts) -> SensorProfile:
    if art.accel_rate_hz is None and art.gyro_rate_hz is None:
        return p
    fa = art.accel_rate_hz or p.accel_rate_hz
    fg = art.gyro_rate_hz or p.gyro_rate_hz
    out = dataclasses.replace(p, accel_rate_hz=float(fa), gyro_rate_hz=float(fg), output_rate_hz=float(max(fa, fg)))
    out.notes = list(p.notes) + [f"stream rates set by the artefacts: accelerometer {fa:g} Hz, gyro {fg:g} Hz"]
    return out


def simulate(motion, profile: SensorProfile, rng, g: float = GRAVITY, temperature=None,
             errors: TrueErrors | None = None, artefacts: StreamArtefacts | None = None) -> Simulation:
    """Simulate the phone's IMU output for a motion: the recording and, next to it, its truth.

    Args:
        motion: an object with ``sample(t) -> Truth`` and ``duration`` (s; the run is
            ``[0, duration]``), sampled at each stream's own clock; or a :class:`Truth`, used at
            ``truth.t`` for both streams (no separate clocks, no jitter, rate from ``truth.t``,
            no stream artefacts).
        profile: the error model; ``profile.only(...)`` / ``without(...)`` isolate sources.
        rng: ``numpy.random.Generator`` or an int seed. Each error source draws from its own
            child generator, so switching one source off leaves the others' realisation unchanged.
        g: local gravity, m/s^2 (``f_b = R_nb^T (a_n - [0, 0, -g])``).
        temperature: sensor temperature, degC: None (at ``temperature_ref``, not recorded), a
            number, a callable ``T(t)``, a ``(t, values)`` pair, or a 1-D array (at ``truth.t`` for
            a Truth, else evenly spread over ``[0, duration]``). Recorded as ``ImuData.temperature``.
        errors: static errors to use instead of drawing them (e.g. ``sim.truth.errors.static()``
            to simulate the same sensor again); used as given, whatever the profile's sigmas.
        artefacts: stream artefacts (:class:`~phonenav.imu.stream.StreamArtefacts`); None: none.

    Returns:
        :class:`Simulation`: ``imu`` on one uniform time base (``profile.output_rate_hz`` or the
        faster stream's rate; ``meta``: ``source='simulation'``, ``device``, ``profile``,
        ``profile_params``, ``accel_rate_hz``, ``gyro_rate_hz``, ``rate_hz``, ``g``, ``units``,
        ``notes``) and ``truth`` (:class:`SimTruth`). With clumped stamps or drop-outs ``imu`` is
        the delivered streams aligned as they are (what a reader that does not clean them would
        give); pass ``truth.streams`` through the reader's cleaning for the real path.
    """
    if not isinstance(rng, np.random.Generator):
        rng = np.random.default_rng(rng)
    art = artefacts if artefacts is not None else StreamArtefacts()
    profile.validate()
    p = _with_rates(profile, art)
    rngs = _child_rngs(rng)
    e = draw_errors(p, rngs["static"])
    if errors is not None:
        e = dataclasses.replace(errors.static())
    notes: list[str] = []
    impacts = np.zeros((0, 2))

    truth_a = motion
    if not hasattr(motion, "sample"):  # a sampled Truth
        if art != StreamArtefacts():
            raise ValueError("stream artefacts need a continuous motion (with sample(t)), not a sampled Truth")
        t_a = t_g = np.asarray(motion.t, float)
        if t_a.size < 2 or (np.diff(t_a) <= 0).any():
            raise ValueError("truth.t must be strictly increasing with at least 2 samples")
        fs_a = fs_g = float(1.0 / np.median(np.diff(t_a)))
        f_true = motion.specific_force(g)
        w_true = np.asarray(motion.w_b, float)
        temp_fn = _temperature_function(temperature, float(t_a[-1] - t_a[0]), t_a)
        tg_true = t_g
        if p.timing_jitter or p.gyro_time_offset or p.accel_rate_hz != p.gyro_rate_hz:
            notes.append("simulated from a sampled Truth: one clock at truth.t; the profile's rates, "
                         "clock offset and jitter are not used")
    else:
        duration = float(motion.duration)
        fs_a, fs_g = float(p.accel_rate_hz), float(p.gyro_rate_hz)
        t_a = sample_times(duration, fs_a, p.timing_jitter, rngs["clock_accel"])
        t_g = sample_times(duration, fs_g, p.timing_jitter, rngs["clock_gyro"], offset=p.gyro_time_offset)
        truth_a = motion.sample(t_a)
        f_true = truth_a.specific_force(g)
        impacts = np.asarray(getattr(motion, "impact_windows", np.zeros((0, 2))), float).reshape(-1, 2)
        if art.accel_frontend == "mean":
            f_true = interval_mean(motion, t_a, 1.0 / fs_a, g, p.accel_full_scale)
        elif len(impacts) and art.accel_frontend == "impact-mean":
            near = ~keep_outside(t_a, impacts + np.array([-0.5, 0.5]) / fs_a)
            if near.any():
                f_true[near] = _interval_mean_clipped(motion, t_a[near], 1.0 / fs_a, g, p.accel_full_scale)
        tg_true = t_g - art.gyro_delay
        w_true = np.asarray(motion.sample(tg_true).w_b, float)
        temp_fn = _temperature_function(temperature, duration, None)

    acc, bias_a, gma0, gma1, rwa1 = _corrupt(
        t_a, f_true, fs_a, "accel", p, e, temp_fn,
        {"white": rngs["accel_white"], "gm": rngs["accel_gm"], "rrw": rngs["accel_rrw"]},
        lowpass_hz=art.accel_lowpass_hz, lowpass_order=art.accel_lowpass_order)
    gyr, bias_g, gmg0, gmg1, rwg1 = _corrupt(
        tg_true, w_true, fs_g, "gyro", p, e, temp_fn,
        {"white": rngs["gyro_white"], "gm": rngs["gyro_gm"], "rrw": rngs["gyro_rrw"]},
        lowpass_hz=art.gyro_lowpass_hz, lowpass_order=art.gyro_lowpass_order)
    e.accel_gm_start, e.accel_gm_end, e.accel_rrw_end = gma0, gma1, rwa1
    e.gyro_gm_start, e.gyro_gm_end, e.gyro_rrw_end = gmg0, gmg1, rwg1
    e.t_accel, e.t_gyro = t_a, tg_true

    # delivered streams: drop-outs, then clumped stamps
    ta_true = t_a
    windows = np.zeros((0, 2))
    if art.dropout > 0 and art.dropout_count > 0:
        windows = dropout_windows(float(t_a[-1]), art.dropout_count, art.dropout / max(fs_a, fs_g),
                                  rngs["artefacts"])
        ka, kg = keep_outside(t_a, windows), keep_outside(t_g, windows)
        ta_true, acc, t_g, gyr, tg_true = t_a[ka], acc[ka], t_g[kg], gyr[kg], tg_true[kg]
        t_a = ta_true
    if art.clump > 1:
        t_a = clump_stamps(t_a, art.clump, art.clump_spacing)
        t_g = clump_stamps(t_g, art.clump, art.clump_spacing)

    meta = {
        "source": "simulation",
        "device": f"simulated IMU ({p.name})",
        "profile": p.name,
        "profile_params": p.to_dict(),
        "accel_rate_hz": fs_a,
        "gyro_rate_hz": fs_g,
        "g": float(g),
        "units": {"t": "s", "accel": "m/s^2", "gyro": "rad/s", "temperature": "degC"},
        "notes": notes,
    }
    if t_a is t_g:
        temp = None if temp_fn is None else temp_fn(t_a)
        meta["rate_hz"] = fs_a
        imu = ImuData(t_a, acc, gyr, temp, meta)
    else:
        rate = p.output_rate_hz or max(fs_a, fs_g)
        if not (np.array_equal(t_a, t_g) and rate == fs_a):
            notes.append(f"accelerometer and gyro streams linearly interpolated onto {rate:g} Hz: between "
                         "stream samples this lowers the white-noise variance and blurs quantisation "
                         "steps; the raw streams are in the simulation's truth")
        tpair = None if temp_fn is None else (t_a, temp_fn(ta_true))
        imu = align_streams(t_a, acc, t_g, gyr, rate_hz=rate, temperature=tpair, meta=meta)
    e.accel_bias_series = np.column_stack([np.interp(imu.t, e.t_accel, bias_a[:, k]) for k in range(3)])
    e.gyro_bias_series = np.column_stack([np.interp(imu.t, e.t_gyro + art.gyro_delay, bias_g[:, k]) for k in range(3)])

    def motion_attr(name):
        v = getattr(truth_a, name, None)
        return None if v is None else np.asarray(v, float).copy()

    contact = None
    mmeta = getattr(motion, "meta", None) or {}
    if "contact_points" in mmeta and motion_attr("corners") is not None:
        cp = np.asarray(mmeta["contact_points"], float)
        contact = cp if len(cp) == len(motion_attr("corners")) else motion_attr("corners")
    truth = SimTruth(
        errors=e, streams=RawStreams(t_a, acc, t_g, gyr), t_accel_true=ta_true, t_gyro_true=tg_true,
        rests=motion_attr("rests"), corners=motion_attr("corners"),
        contact_points=contact if contact is not None else motion_attr("corners"),
        artefacts=art, dropouts=windows, impacts=impacts,
        accel_group_delay=(lowpass_group_delay(art.accel_lowpass_hz, art.accel_lowpass_order)
                           if art.accel_lowpass_hz else 0.0),
        gyro_group_delay=(lowpass_group_delay(art.gyro_lowpass_hz, art.gyro_lowpass_order)
                          if art.gyro_lowpass_hz else 0.0),
        profile=p, notes=list(notes))
    return Simulation(imu, truth)


def simulate_imu(motion, profile: SensorProfile, rng, g: float = GRAVITY, temperature=None,
                 errors: TrueErrors | None = None, artefacts: StreamArtefacts | None = None) -> ImuData:
    """The recording of :func:`simulate` alone (its truth is dropped; use :func:`simulate` for it).

    Args:
        motion: see :func:`simulate`.
        profile: see :func:`simulate`.
        rng: see :func:`simulate`.
        g: local gravity, m/s^2.
        temperature: see :func:`simulate`.
        errors: see :func:`simulate`.
        artefacts: see :func:`simulate`.
    """
    return simulate(motion, profile, rng, g, temperature, errors, artefacts).imu
