"""Monte Carlo accuracy studies, known-geometry checks and the error budget of the measuring chain.

One simulated run ``i`` of a study: sizes (fixed or drawn), a hand-held motion
(:func:`phonenav.motion.realistic`) and the sensor's output (:func:`phonenav.imu.simulate_imu`),
then rests (:func:`phonenav.rests.detect_rests`) and :func:`phonenav.measure.measure`.
Its random numbers come from ``SeedSequence(seed, spawn_key=(i,))`` (the i-th child of
``SeedSequence(seed).spawn``), split into one stream for the sizes, one for the motion and one for
the sensor: a run depends on ``(seed, i)`` only, never on the worker count or on the order in
which the runs finish.

Errors are measured minus true: ``e = m - x`` (length, width, height in m, area m^2, volume m^3;
relative errors ``e / x``). Statistics per quantity (:func:`error_stats`): median and 95th
percentile of ``|e|``, RMS ``sqrt(mean(e^2))``, mean (bias), and the sigma coverage
``mean(|e| <= k sigma)`` for k = 1, 2 (0.683 and 0.954 for honest Gaussian sigmas).

Rests: a true rest and a detected rest are paired when they overlap by more than half of the
shorter one (greedily, largest overlap first); unpaired true rests are *missed*, unpaired detected
ones *invented*. A run with a wrong rest count cannot be measured (:class:`~phonenav.geometry.ShapeError`)
and is counted as failed, not dropped silently.

Error budget (:func:`budget_studies`): the same runs (same seeds, so the same sizes, timings and
path) with exactly one error source on: a sensor source (``SensorProfile.only(name)``) on a calm
hand (no wobble, level table), or a motion source (hand wobble, a tilted table) with a perfect
sensor. The filter is always told the full profile, as it is in use, and gets the true rests.
Sources interact (a gyro error matters only when the phone turns): the "all sources" row with and
without the hand wobble shows how much.
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing as mp
import os
from dataclasses import dataclass, field

import numpy as np

from .imu import SensorProfile, preset, simulate_imu
from .io.profile import jsonable as _jsonable
from .shapes import SHAPES

#: Measured quantities per shape (attributes of :class:`~phonenav.measure.MeasureResult`).
QUANTITIES = {name: shape.quantities for name, shape in SHAPES.items() if shape.is_cuboid}
#: Display unit and factor from SI for each quantity.
DISPLAY = {"length": ("mm", 1e3), "width": ("mm", 1e3), "height": ("mm", 1e3), "sides": ("mm", 1e3),
           "area": ("cm2", 1e4), "volume": ("cm3", 1e6)}
SIDES = ("length", "width", "height")

#: Motion settings of :func:`phonenav.motion.realistic` a study may set.
MOTION_KEYS = ("move_range", "rest_range", "wobble_deg", "wobble_cycles", "heading_deg",
               "bulge_side_m", "bulge_up_m", "tilt_deg")

#: Sensor error sources of the budget (keys of :data:`phonenav.imu.SOURCES`), in print order.
BUDGET_SENSOR_SOURCES = ("white_noise", "bias", "bias_instability", "rate_random_walk",
                         "scale_misalignment", "quantisation", "jitter")
#: Motion error sources of the budget.
BUDGET_MOTION_SOURCES = ("hand_wobble", "tilt")
#: Table tilt (deg, roll and pitch each U(-x, x)) used by the budget when the study has none.
BUDGET_TILT_DEG = 2.0
#: Hand wobble (deg) used by the budget when the study has none.
BUDGET_WOBBLE_DEG = (1.0, 5.0)

#: What the zero-velocity (and zero-angular-rate) updates do with each source, and what helps.
OBSERVABILITY = {
    "white_noise": (
        "partly: ZUPTs at both ends of a move bound the velocity random walk, but inside a move of T s "
        "the position error still grows, like a Brownian bridge (sigma ~ N T^1.5 / sqrt(12) for one "
        "move, N the accelerometer noise density)",
        "move faster: halving the move time about halves this share in the simulations; a quieter phone"),
    "bias": (
        "yes: the accelerometer bias along gravity and the gyro bias (zero-rate updates) are observed "
        "at every rest; the horizontal accelerometer bias only together with the tilt, but their sum "
        "is what matters and it is observed",
        "rest 1-2 s on every corner and start with a rest; longer rests do not help further (the "
        "bias is already known to far below the white-noise share after 1 s)"),
    "bias_instability": (
        "partly: the filter re-estimates the drifting bias at every rest, but inside a move a "
        "Gauss-Markov bias (sigma B, time constant tau) wanders like a random walk of density "
        "B sqrt(2 / tau), which the ZUPTs at the ends of the move see only in part; its share grows "
        "with the move time T",
        "move faster (short moves); rest on every corner"),
    "rate_random_walk": (
        "yes, at each rest (as the bias instability)",
        "rest on every corner; keep the whole run short"),
    "scale_misalignment": (
        "NO: a constant scale-factor or misalignment error leaves the velocity zero at both ends of a "
        "move, so ZUPTs cannot see it; every side is scaled by about (1 + s), the same in both "
        "measurements of a side, so the redundancy of the shape does not average it out (the reported "
        "sigma includes it)",
        "calibrate the accelerometer (phonenav calibrate: rest the phone in six orientations) and pass "
        "the calibrated profile; turn the phone as little as possible (gyro scale)"),
    "quantisation": (
        "acts as a small white noise, bounded by the ZUPTs like the white noise",
        "nothing needed at 16 bit"),
    "jitter": (
        "NO: time-stamp jitter and the offset between the accelerometer and gyro clocks are not filter "
        "states; their effect grows with the angular rate and jerk of the moves",
        "move and turn smoothly; a logger with hardware time stamps"),
    "hand_wobble": (
        "not an error in itself (a perfect sensor follows it): it only turns gyro and clock errors into "
        "attitude errors during a move, which the ZUPT at its end then sees",
        "keep the phone flat and steady while moving"),
    "tilt": (
        "yes: the fit estimates the plane of the top face and the direction of the vertical edge, so a "
        "tilted table costs (almost) nothing",
        "nothing needed; the table need not be level"),
}


# ---------------------------------------------------------------------------------------------
# configuration


@dataclass(frozen=True)
class StudyConfig:
    """One Monte Carlo study.

    ``size``: (L, W, H) m (rectangle: (L, W)); with ``size_range = (lo, hi)`` each side is drawn
    U(lo, hi) per run instead. ``profile``: the simulated sensor; ``filter_profile``: what the
    filter and rest detector are told (default: ``profile``). ``motion``: keyword arguments of
    :func:`phonenav.motion.realistic` (:data:`MOTION_KEYS`). ``true_rests``: give the filter the
    true rests instead of detecting them (isolates the navigation errors).
    """

    shape: str = "box"
    size: tuple = (0.40, 0.30, 0.20)
    size_range: tuple | None = None
    profile: SensorProfile | None = None
    filter_profile: SensorProfile | None = None
    motion: dict = field(default_factory=dict)
    n_runs: int = 100
    seed: int = 0
    rate_hz: float = 100.0
    true_rests: bool = False
    label: str = ""

    def __post_init__(self):
        if self.shape not in QUANTITIES:
            raise ValueError(f"accuracy studies support shapes {list(QUANTITIES)}, got {self.shape!r}")
        need = 3 if self.shape == "box" else 2
        if self.size_range is None:
            if len(self.size) < need or any(not (float(s) > 0) for s in self.size[:need]):
                raise ValueError(f"size: the {self.shape} needs {need} positive lengths (m), got {self.size!r}")
        else:
            lo, hi = (float(x) for x in self.size_range)
            if not 0 < lo <= hi:
                raise ValueError(f"size_range: expected 0 < lo <= hi (m), got {self.size_range!r}")
        unknown = sorted(set(self.motion) - set(MOTION_KEYS))
        if unknown:
            raise ValueError(f"unknown motion setting(s) {unknown}; known: {list(MOTION_KEYS)}")
        if int(self.n_runs) < 1:
            raise ValueError(f"n_runs must be >= 1, got {self.n_runs!r}")
        if self.profile is None:
            object.__setattr__(self, "profile", preset("smartphone"))

    @property
    def sensor_for_filter(self) -> SensorProfile:
        return self.filter_profile if self.filter_profile is not None else self.profile

    def to_json_dict(self) -> dict:
        return {"shape": self.shape, "size_m": [float(s) for s in self.size],
                "size_range_m": None if self.size_range is None else [float(s) for s in self.size_range],
                "profile": self.profile.name, "filter_profile": self.sensor_for_filter.name,
                "active_sources": list(self.profile.active_sources()),
                "motion": {k: (list(v) if isinstance(v, (tuple, list)) else v) for k, v in self.motion.items()},
                "n_runs": int(self.n_runs), "seed": int(self.seed), "rate_hz": float(self.rate_hz),
                "true_rests": bool(self.true_rests), "label": self.label}


def run_rngs(seed: int, index: int) -> dict:
    """The generators of run ``index``: child ``index`` of ``SeedSequence(seed)``, split three ways."""
    ss = np.random.SeedSequence(int(seed), spawn_key=(int(index),))
    size, motion, sensor = ss.spawn(3)
    return {"size": np.random.default_rng(size), "motion": np.random.default_rng(motion),
            "sensor": np.random.default_rng(sensor)}


def run_size(config: StudyConfig, rng: np.random.Generator) -> tuple:
    """The true (L, W[, H]) of a run, m: ``config.size`` or U(size_range) per side."""
    n = 3 if config.shape == "box" else 2
    if config.size_range is None:
        return tuple(float(s) for s in config.size[:n])
    return tuple(float(s) for s in rng.uniform(*config.size_range, size=n))


def build_run(config: StudyConfig, index: int):
    """``(size, motion, sensor_rng)`` of run ``index`` (deterministic in ``(config.seed, index)``)."""
    from .motion import realistic

    rngs = run_rngs(config.seed, index)
    size = run_size(config, rngs["size"])
    mot = realistic(config.shape, size, rngs["motion"], rate_hz=config.rate_hz, **config.motion)
    return size, mot, rngs["sensor"]


def true_values(shape: str, size) -> dict:
    """True length, width, (height), area, (volume) of a cuboid of ``size`` (m, m^2, m^3)."""
    L, W = float(size[0]), float(size[1])
    out = {"length": L, "width": W, "area": L * W}
    if shape == "box":
        H = float(size[2])
        out.update(height=H, volume=L * W * H)
    return out


# ---------------------------------------------------------------------------------------------
# one run


def match_rests(true_rests, detected_rests) -> tuple[int, int, int]:
    """``(paired, missed, invented)``: intervals (K, 2) s paired when they overlap by > half the shorter."""
    T = np.asarray(true_rests, float).reshape(-1, 2)
    D = np.asarray(detected_rests, float).reshape(-1, 2)
    if len(T) == 0 or len(D) == 0:
        return 0, len(T), len(D)
    ov = np.minimum(T[:, None, 1], D[None, :, 1]) - np.maximum(T[:, None, 0], D[None, :, 0])
    shorter = np.minimum((T[:, 1] - T[:, 0])[:, None], (D[:, 1] - D[:, 0])[None, :])
    ok = ov > 0.5 * shorter
    score = np.where(ok, ov, -np.inf)
    paired = 0
    while np.isfinite(score).any():
        i, j = np.unravel_index(np.argmax(score), score.shape)
        paired += 1
        score[i, :] = -np.inf
        score[:, j] = -np.inf
    return paired, len(T) - paired, len(D) - paired


def _measurement_record(m, shape: str, truth: dict) -> dict:
    rec = {"value": {}, "sigma": {}}
    for q in QUANTITIES[shape]:
        rec["value"][q] = float(getattr(m, q))
        s = getattr(m, f"{q}_sigma")
        rec["sigma"][q] = float("nan") if s is None else float(s)
    rec["chi2"] = None if m.chi2 is None else float(m.chi2)
    rec["dof"] = None if m.dof is None else int(m.dof)
    return rec


def _empty_record(shape: str) -> dict:
    nan = float("nan")
    return {"value": {q: nan for q in QUANTITIES[shape]}, "sigma": {q: nan for q in QUANTITIES[shape]},
            "chi2": None, "dof": None}


def measure_run(imu, shape: str, profile, truth: dict, true_rests=None, use_true_rests: bool = False) -> dict:
    """Measure one recording against known ``truth`` (see :func:`true_values`); a JSON-able record.

    Keys: ``truth``, ``value``, ``sigma`` (per quantity, SI), ``n_detected``, ``n_true``, ``missed``,
    ``invented`` (None without ``true_rests``), ``ok``, ``error`` (why a run failed), ``chi2``, ``dof``.
    """
    from .measure import MeasureConfig, measure
    from .rests import Rest, detect_rests
    from .shapes import ShapeError

    rec = {"truth": dict(truth), "ok": False, "error": None}
    if use_true_rests:
        t = imu.t
        rests = []
        for a, b in np.asarray(true_rests, float):
            i0, i1 = int(np.searchsorted(t, a)), int(np.searchsorted(t, b, side="right"))
            rests.append(Rest(float(t[i0]), float(t[i1 - 1]), i0, i1, 1.0))
    else:
        rests = detect_rests(imu, profile=profile)
    rec["n_detected"] = len(rests)
    if true_rests is not None:
        T = np.asarray(true_rests, float)
        _, rec["missed"], rec["invented"] = match_rests(T, [[r.t_start, r.t_end] for r in rests])
        rec["n_true"] = len(T)
    else:
        need = SHAPES[shape].n_rests
        rec["n_true"] = need
        rec["missed"], rec["invented"] = max(need - len(rests), 0), max(len(rests) - need, 0)
    try:
        m = measure(imu, shape, MeasureConfig(profile=profile), rests=rests)
    except (ShapeError, ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
        rec.update(_empty_record(shape))
        rec["error"] = f"{type(exc).__name__}: {exc}"
        return rec
    rec.update(_measurement_record(m, shape, truth))
    rec["ok"] = all(math.isfinite(v) for v in rec["value"].values())
    if not rec["ok"]:
        rec["error"] = "non-finite measurement"
    return rec


def simulate_run(config: StudyConfig, index: int) -> dict:
    """Simulate and measure run ``index`` of ``config``: a :func:`measure_run` record plus ``index``, ``size``."""
    size, mot, sensor_rng = build_run(config, index)
    imu = simulate_imu(mot, config.profile, sensor_rng)
    rec = measure_run(imu, config.shape, config.sensor_for_filter, true_values(config.shape, size),
                      true_rests=imu.meta.get("true_rests"), use_true_rests=config.true_rests)
    rec.update(index=int(index), size=[float(s) for s in size], duration_s=float(mot.duration))
    return rec


# ---------------------------------------------------------------------------------------------
# running many (a process pool initialised once; numba code stays compiled in its workers)

_WORKER_CONFIGS: list = []


def _init_worker(configs):
    global _WORKER_CONFIGS
    _WORKER_CONFIGS = list(configs)


def _task(job):
    ci, i = job
    return ci, i, simulate_run(_WORKER_CONFIGS[ci], i)


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not Linux
        return max(os.cpu_count() or 1, 1)


def run_studies(configs, workers: int | None = None, progress: bool = False, desc: str = "runs") -> list:
    """Run every study of ``configs`` (one shared pool of ``workers`` processes); a list of :class:`StudyResult`.

    Results are ordered by run index whatever the worker count or finishing order.
    """
    configs = list(configs)
    jobs = [(ci, i) for ci, c in enumerate(configs) for i in range(int(c.n_runs))]
    workers = default_workers() if workers is None else int(workers)
    workers = max(1, min(workers, len(jobs)))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), desc=desc, unit="run", dynamic_ncols=True)
    out = [dict() for _ in configs]
    try:
        if workers == 1:
            _init_worker(configs)
            for job in jobs:
                ci, i, rec = _task(job)
                out[ci][i] = rec
                if bar is not None:
                    bar.update()
        else:
            methods = mp.get_all_start_methods()
            ctx = mp.get_context("fork" if "fork" in methods else None)
            chunk = max(1, min(8, len(jobs) // (4 * workers)))
            with ctx.Pool(workers, initializer=_init_worker, initargs=(configs,)) as pool:
                for ci, i, rec in pool.imap_unordered(_task, jobs, chunksize=chunk):
                    out[ci][i] = rec
                    if bar is not None:
                        bar.update()
    finally:
        if bar is not None:
            bar.close()
    return [StudyResult(c, [runs[i] for i in range(int(c.n_runs))]) for c, runs in zip(configs, out)]


def run_study(config: StudyConfig, workers: int | None = None, progress: bool = False) -> "StudyResult":
    """Run one Monte Carlo study (see :func:`run_studies`)."""
    return run_studies([config], workers, progress)[0]


# ---------------------------------------------------------------------------------------------
# statistics


def error_stats(errors, sigmas=None) -> dict:
    """Statistics of an error sample (NaNs dropped): ``n``, ``median_abs``, ``p95_abs``, ``rms``,
    ``mean``, ``max_abs`` and, with ``sigmas``, ``coverage_1sigma`` = mean(|e| <= sigma) and
    ``coverage_2sigma`` = mean(|e| <= 2 sigma)."""
    e = np.asarray(errors, float).reshape(-1)
    s = None if sigmas is None else np.asarray(sigmas, float).reshape(-1)
    keep = np.isfinite(e) if s is None else np.isfinite(e) & np.isfinite(s)
    e = e[keep]
    out = {"n": int(e.size)}
    if e.size == 0:
        nan = float("nan")
        out.update(median_abs=nan, p95_abs=nan, rms=nan, mean=nan, max_abs=nan)
        if s is not None:
            out.update(coverage_1sigma=nan, coverage_2sigma=nan)
        return out
    a = np.abs(e)
    out.update(median_abs=float(np.median(a)), p95_abs=float(np.percentile(a, 95)),
               rms=float(np.sqrt(np.mean(e**2))), mean=float(np.mean(e)), max_abs=float(a.max()))
    if s is not None:
        s = s[keep]
        out.update(coverage_1sigma=float(np.mean(a <= s)), coverage_2sigma=float(np.mean(a <= 2 * s)))
    return out


@dataclass
class StudyResult:
    """The runs of one study (records of :func:`simulate_run` / :func:`measure_run`, in index order)."""

    config: StudyConfig | None
    runs: list
    shape: str = ""
    mode: str = "simulation"
    names: list | None = None  # recording names (known-geometry mode)

    def __post_init__(self):
        if not self.shape:
            self.shape = self.config.shape if self.config is not None else "box"

    @property
    def quantities(self) -> tuple:
        return QUANTITIES[self.shape]

    @property
    def ok(self) -> np.ndarray:
        return np.array([bool(r["ok"]) for r in self.runs])

    def _col(self, key: str, q: str) -> np.ndarray:
        return np.array([r[key][q] for r in self.runs], float)

    def truth(self, q: str) -> np.ndarray:
        if q == "sides":
            return np.concatenate([self.truth(s) for s in SIDES if s in self.quantities])
        return self._col("truth", q)

    def value(self, q: str) -> np.ndarray:
        if q == "sides":
            return np.concatenate([self.value(s) for s in SIDES if s in self.quantities])
        return np.where(self.ok, self._col("value", q), np.nan)

    def sigma(self, q: str) -> np.ndarray:
        if q == "sides":
            return np.concatenate([self.sigma(s) for s in SIDES if s in self.quantities])
        return np.where(self.ok, self._col("sigma", q), np.nan)

    def errors(self, q: str, relative: bool = False) -> np.ndarray:
        """Measured minus true of quantity ``q`` (``"sides"``: all sides pooled); NaN for failed runs."""
        e = self.value(q) - self.truth(q)
        return e / self.truth(q) if relative else e

    def stats(self, q: str, relative: bool = False) -> dict:
        s = self.sigma(q)
        return error_stats(self.errors(q, relative), s / self.truth(q) if relative else s)

    def rest_counts(self) -> dict:
        r = self.runs
        return {"true": int(sum(x["n_true"] for x in r)), "detected": int(sum(x["n_detected"] for x in r)),
                "missed": int(sum(x["missed"] for x in r)), "invented": int(sum(x["invented"] for x in r)),
                "runs_with_wrong_count": int(sum(x["n_detected"] != x["n_true"] for x in r)),
                "from_count_only": self.mode != "simulation"}

    def table_rows(self) -> list:
        """``(name, unit, factor, stats)`` rows of the accuracy table."""
        rows = []
        qs = [q for q in self.quantities if q in SIDES] + ["sides"] + [q for q in self.quantities if q not in SIDES]
        for q in qs:
            unit, k = DISPLAY[q]
            rows.append((q if q != "sides" else "all sides", unit, k, self.stats(q)))
        for q in ("area", "volume"):
            if q in self.quantities:
                rows.append((q, "%", 100.0, self.stats(q, relative=True)))
        return rows

    def summary(self) -> dict:
        st = {q: self.stats(q) for q in self.quantities + ("sides",)}
        rel = {q: self.stats(q, relative=True) for q in self.quantities}
        fails = [{"index": r.get("index", k), "name": (self.names[k] if self.names else None), "error": r["error"]}
                 for k, r in enumerate(self.runs) if not r["ok"]]
        return {"mode": self.mode, "shape": self.shape, "n_runs": len(self.runs),
                "n_measured": int(self.ok.sum()), "n_failed": len(fails), "failures": fails,
                "rests": self.rest_counts(), "stats": st, "relative_stats": rel,
                "units": {"length": "m", "width": "m", "height": "m", "sides": "m", "area": "m^2",
                          "volume": "m^3", "relative": "1"}}

    def to_json_dict(self, with_runs: bool = True) -> dict:
        d = self.summary()
        d["config"] = None if self.config is None else self.config.to_json_dict()
        if self.names is not None:
            d["recordings"] = list(self.names)
        if with_runs:
            d["runs"] = self.runs
        return _jsonable(d)

    def format_table(self, title: str | None = None) -> str:
        return format_table(self, title)


def _fmt(x, k=1.0, digits=3):
    if x is None or not math.isfinite(x):
        return "-"
    return f"{x * k:.{digits}g}"


def format_table(result: StudyResult, title: str | None = None) -> str:
    """The accuracy table: per quantity median |e|, p95 |e|, RMS, mean and sigma coverage."""
    lines = []
    if title:
        lines.append(title)
    s = result.summary()
    lines.append(f"{s['n_runs']} runs, {s['n_measured']} measured, {s['n_failed']} failed")
    hdr = f"{'quantity':<10} {'unit':<4} {'median|e|':>9} {'p95|e|':>8} {'RMS':>8} {'mean':>8} {'|e|<=1s':>8} {'|e|<=2s':>8}"
    lines.append(hdr)
    lines.append("-" * len(hdr))
    for name, unit, k, st in result.table_rows():
        lines.append(f"{name:<10} {unit:<4} {_fmt(st['median_abs'], k):>9} {_fmt(st['p95_abs'], k):>8} "
                     f"{_fmt(st['rms'], k):>8} {_fmt(st['mean'], k):>8} "
                     f"{_fmt(st.get('coverage_1sigma'), 1, 2):>8} {_fmt(st.get('coverage_2sigma'), 1, 2):>8}")
    r = s["rests"]
    how = " (from the rest count)" if r["from_count_only"] else ""
    lines.append(f"rests: {r['true']} true, {r['detected']} detected, {r['missed']} missed, "
                 f"{r['invented']} invented{how}; {r['runs_with_wrong_count']} run(s) with a wrong rest count")
    lines.append("e = measured - true; coverage = fraction of runs with |e| <= 1 (2) reported sigma "
                 "(0.68 and 0.95 for honest sigmas)")
    if s["failures"]:
        for f in s["failures"][:5]:
            who = f["name"] or f"run {f['index']}"
            lines.append(f"  failed: {who}: {f['error']}")
        if len(s["failures"]) > 5:
            lines.append(f"  ... and {len(s['failures']) - 5} more")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# known geometry (real recordings of an object of known size)


def measure_known(imus, size, shape: str | None = None, profile=None, names=None) -> StudyResult:
    """Measure recordings of one object of known ``size`` (L, W[, H], m); the same table as a study.

    ``shape`` defaults to "box" for three sizes, "rectangle" for two. ``profile`` is what the filter
    is told (default the ``smartphone`` preset). Rests missed/invented come from the rest count only.
    """
    size = tuple(float(s) for s in size)
    shape = shape or ("box" if len(size) >= 3 else "rectangle")
    if shape not in QUANTITIES:
        raise ValueError(f"known-geometry mode supports {list(QUANTITIES)}, got {shape!r}")
    if len(size) < (3 if shape == "box" else 2):
        raise ValueError(f"the {shape} needs {3 if shape == 'box' else 2} true lengths, got {len(size)}")
    profile = profile if profile is not None else preset("smartphone")
    truth = true_values(shape, size)
    runs = []
    for k, imu in enumerate(imus):
        rec = measure_run(imu, shape, profile, truth)
        rec.update(index=k, size=list(size), duration_s=float(imu.t[-1] - imu.t[0]))
        runs.append(rec)
    return StudyResult(None, runs, shape=shape, mode="known_geometry", names=list(names) if names else None)


# ---------------------------------------------------------------------------------------------
# error budget


def _calm(motion: dict) -> dict:
    """Motion settings with the hand wobble and the table tilt off (timings, path and heading kept)."""
    m = dict(motion)
    m["wobble_deg"] = (0.0, 0.0)
    m["tilt_deg"] = 0.0
    return m


def budget_studies(config: StudyConfig, sources=None, true_rests: bool = True) -> list:
    """``[(source, StudyConfig)]``: ``"none"`` (perfect sensor, calm hand: the chain's floor), one per
    source with only that source on, ``"all_calm"`` (every sensor source, calm hand) and ``"all"``
    (the study as given, with the budget's wobble and tilt).

    Sensor sources (:data:`BUDGET_SENSOR_SOURCES` active in ``config.profile``) run with
    ``profile.only(source)`` on a calm motion; ``hand_wobble`` and ``tilt`` with a perfect sensor
    (``profile.only()``) and the study's wobble / tilt (:data:`BUDGET_WOBBLE_DEG`,
    :data:`BUDGET_TILT_DEG` if the study has none). The filter is told ``config.sensor_for_filter``.
    ``true_rests`` (default): the filter gets the true rests, so the budget shows how each source
    propagates into the dimensions, not the rest detector (which is degenerate on noise-free data).
    """
    p = config.profile
    active = set(p.active_sources())
    if sources is None:
        sources = [s for s in BUDGET_SENSOR_SOURCES if s in active] + list(BUDGET_MOTION_SOURCES)
    unknown = sorted(set(sources) - set(BUDGET_SENSOR_SOURCES) - set(BUDGET_MOTION_SOURCES))
    if unknown:
        raise ValueError(f"unknown budget source(s) {unknown}; known: "
                         f"{list(BUDGET_SENSOR_SOURCES) + list(BUDGET_MOTION_SOURCES)}")
    fp = config.sensor_for_filter
    wobble = tuple(config.motion.get("wobble_deg", BUDGET_WOBBLE_DEG))
    if max(wobble) <= 0:
        wobble = BUDGET_WOBBLE_DEG
    tilt = float(config.motion.get("tilt_deg", 0.0)) or BUDGET_TILT_DEG
    calm = _calm(config.motion)
    perfect = p.only()

    def make(label, profile, motion):
        return dataclasses.replace(config, profile=profile, filter_profile=fp, motion=motion, label=label,
                                   true_rests=true_rests)

    out = [("none", make("none", perfect, calm))]
    for s in sources:
        if s == "hand_wobble":
            out.append((s, make(s, perfect, {**calm, "wobble_deg": wobble})))
        elif s == "tilt":
            out.append((s, make(s, perfect, {**calm, "tilt_deg": tilt})))
        else:
            out.append((s, make(s, p.only(s), calm)))
    out.append(("all_calm", make("all_calm", p, calm)))
    out.append(("all", make("all", p, {**config.motion, "wobble_deg": wobble, "tilt_deg": tilt})))
    return out


@dataclass
class BudgetResult:
    """Per source (``"none"``, each source, ``"all"``) the :class:`StudyResult` of its runs."""

    results: dict

    @property
    def shape(self) -> str:
        return next(iter(self.results.values())).shape

    @property
    def sources(self) -> list:
        return [k for k in self.results if k not in ("none", "all", "all_calm")]

    def rms(self) -> dict:
        """source -> quantity -> RMS error (SI)."""
        qs = QUANTITIES[self.shape]
        return {s: {q: r.stats(q)["rms"] for q in qs} for s, r in self.results.items()}

    def dominant(self) -> dict:
        """quantity -> the single source with the largest RMS error."""
        rms = self.rms()
        out = {}
        for q in QUANTITIES[self.shape]:
            vals = {s: rms[s][q] for s in self.sources if math.isfinite(rms[s][q])}
            out[q] = max(vals, key=vals.get) if vals else None
        return out

    def to_json_dict(self) -> dict:
        rms = self.rms()
        return _jsonable({
            "shape": self.shape, "rms_error": rms, "dominant": self.dominant(),
            "rss_of_sources": {q: math.sqrt(sum(rms[s][q] ** 2 for s in self.sources if math.isfinite(rms[s][q])))
                               for q in QUANTITIES[self.shape]},
            "failed_runs": {s: int((~r.ok).sum()) for s, r in self.results.items()},
            "observability": {s: {"observed_by_zupt": OBSERVABILITY[s][0], "what_helps": OBSERVABILITY[s][1]}
                              for s in self.sources},
            "configs": {s: r.config.to_json_dict() for s, r in self.results.items()},
        })

    def format(self) -> str:
        return format_budget(self)


def run_budget(config: StudyConfig, workers: int | None = None, progress: bool = False,
               sources=None, true_rests: bool = True) -> BudgetResult:
    """Run :func:`budget_studies` in one pool."""
    pairs = budget_studies(config, sources, true_rests)
    res = run_studies([c for _, c in pairs], workers, progress, desc="budget runs")
    return BudgetResult({name: r for (name, _), r in zip(pairs, res)})


def format_budget(b: BudgetResult) -> str:
    """The printed budget: RMS error per source and quantity, the dominant source, and what ZUPTs observe."""
    qs = QUANTITIES[b.shape]
    rms = b.rms()
    n = len(next(iter(b.results.values())).runs)
    lines = [f"error budget: RMS error with one source on ({n} runs each, same seeds; the filter "
             "always assumes the full profile)"]
    w = 13
    head = f"{'source':<19}" + "".join(f"{q + ' ' + DISPLAY[q][0]:>{w}}" for q in qs) + f"{'failed':>8}"
    lines += [head, "-" * len(head)]
    labels = {"none": "none (chain floor)", "all": "all sources", "all_calm": "all, calm hand"}
    for s, r in b.results.items():
        if s == "all_calm":
            rss = {q: math.sqrt(sum(rms[x][q] ** 2 for x in b.sources if math.isfinite(rms[x][q]))) for q in qs}
            lines.append(f"{'sum of squares':<19}" + "".join(f"{_fmt(rss[q], DISPLAY[q][1]):>{w}}" for q in qs))
        lines.append(f"{labels.get(s, s):<19}" + "".join(f"{_fmt(rms[s][q], DISPLAY[q][1]):>{w}}" for q in qs)
                     + f"{int((~r.ok).sum()):>8}")
    dom = b.dominant()
    lines.append("dominant source per dimension (its RMS error alone, of all sources together):")
    for q in qs:
        unit, k = DISPLAY[q]
        if dom[q] is not None:
            lines.append(f"  {q:<7} {dom[q]:<19} {_fmt(rms[dom[q]][q], k)} of {_fmt(rms['all'][q], k)} {unit}"
                         if "all" in rms else f"  {q:<7} {dom[q]}")
    lines.append("")
    lines.append("what the zero-velocity updates observe, and what helps:")
    for s in b.sources:
        seen, helps = OBSERVABILITY[s]
        lines.append(f"- {s}: do the ZUPTs observe it? {seen}.")
        lines.append(f"    what helps: {helps}.")
    return "\n".join(lines)
