"""Monte Carlo accuracy studies: configuration, seeded runs, the process pool, known geometry.

One simulated run ``i`` of a study: sizes (fixed or drawn), a hand-held motion
(:func:`phonenav.motion.realistic`) and the sensor's output (:func:`phonenav.imu.simulate`),
then rests (:func:`phonenav.rests.find_rests`) and :func:`phonenav.measure.measure`.
With artefacts (:class:`phonenav.artefacts.Artefacts`: what real phones do) the simulated
streams are written as a phone export and read back (:func:`through_reader`), so the run goes
through exactly the cleaning, re-timing and alignment a real recording gets; with
``calibrate=6|12`` the same phone is first calibrated on a pose recording (same realised
errors) and measured with the profile :func:`phonenav.characterize.calibrate_multiposition` gives.
Its random numbers come from ``SeedSequence(seed, spawn_key=(i,))`` (the i-th child of
``SeedSequence(seed).spawn``), split into one stream for the sizes, one for the motion and one for
the sensor: a run depends on ``(seed, i)`` only, never on the worker count or on the order in
which the runs finish.

Rests: a true rest and a detected rest are paired when they overlap by more than half of the
shorter one (greedily, largest overlap first); unpaired true rests are *missed*, unpaired detected
ones *invented*. A run with a wrong rest count cannot be measured (:class:`~phonenav.geometry.ShapeError`)
and is counted as failed, not dropped silently.

Statistics live in :mod:`phonenav.accuracy.stats`, the error budget in
:mod:`phonenav.accuracy.budget`.
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing as mp
import os
import tempfile
from dataclasses import dataclass, field

import numpy as np

from ..artefacts import Artefacts
from ..imu import DEFAULT_PROFILE, SensorProfile, preset, simulate
from .stats import QUANTITIES, StudyResult

#: Motion settings of :func:`phonenav.motion.realistic` a study may set.
MOTION_KEYS = ("move_range", "rest_range", "wobble_deg", "wobble_cycles", "heading_deg",
               "bulge_side_m", "bulge_up_m", "tilt_deg", "tremor_m", "tremor_hz", "drift_m",
               "clack_lift_m", "clack_peak_g", "clack_contact_s", "style")
#: Phone export format the artefact path writes and reads back.
READER_FORMAT = "phyphox"


# ---------------------------------------------------------------------------------------------
# configuration


@dataclass(frozen=True)
class StudyConfig:
    """One Monte Carlo study.

    ``size``: (L, W, H) m (rectangle: (L, W)); with ``size_range = (lo, hi)`` each side is drawn
    U(lo, hi) per run instead. ``profile``: the simulated sensor; ``filter_profile``: what the
    filter and rest detector are told (default: ``profile``). ``motion``: keyword arguments of
    :func:`phonenav.motion.realistic` (:data:`MOTION_KEYS`). ``true_rests``: give the filter the
    true rests instead of detecting them (isolates the navigation errors). ``artefacts``: what a
    real phone does (:class:`phonenav.artefacts.Artefacts`; motion artefacts override ``motion``;
    the simulated sensor gets the uncalibrated sigmas, the filter is not told; the runs go through
    the reader, :func:`through_reader`). ``family``: a randomised artefact family
    (:data:`phonenav.accuracy.families.FAMILIES`): each run draws its own artefacts from it (the
    run's "family" generator), ``artefacts`` given as well override the drawn ones.
    ``filter_profiles``: measure every recording with each of these too ("matching": the
    simulated phone's own profile, calibrated first when the run calibrates; "default": what
    ``measure`` uses without ``--profile``; or a :class:`SensorProfile`); the run's record keeps
    each under ``by_profile``.

    Args:
        shape: "box" or "rectangle".
        size: true (L, W[, H]), m.
        size_range: (lo, hi) m: each side drawn U(lo, hi) per run instead of ``size``.
        profile: the simulated sensor (default the ``smartphone`` preset).
        filter_profile: what the filter and the rest detector are told (default ``profile``).
        motion: keywords of :func:`phonenav.motion.realistic`.
        n_runs: number of runs.
        seed: the study's seed.
        rate_hz: rate of the motion's default grid, Hz.
        true_rests: give the filter the true rests.
        label: a name for tables.
        artefacts: real-phone artefacts (None: none, the plain simulation).
        family: name of a randomised artefact family (None: none).
        filter_profiles: further profiles each recording is measured with ("matching", "default"
            or SensorProfile objects).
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
    artefacts: Artefacts | None = None
    family: str | None = None
    filter_profiles: tuple = ()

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
        style = self.motion.get("style", "cycles")
        names = (style,) if isinstance(style, str) else tuple(style)
        from ..motion import STYLES

        if not names or any(x not in STYLES for x in names):
            raise ValueError(f"motion style {style!r}: expected one or more of {', '.join(STYLES)}")
        if self.family is not None:
            from .families import FAMILIES

            if self.family not in FAMILIES:
                raise ValueError(f"unknown family {self.family!r}; known: {', '.join(FAMILIES)}")
        object.__setattr__(self, "filter_profiles", tuple(self.filter_profiles))
        for p in self.filter_profiles:
            if not (p in ("matching", "default") or isinstance(p, SensorProfile)):
                raise ValueError(f"filter_profiles: 'matching', 'default' or a SensorProfile, got {p!r}")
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
                "true_rests": bool(self.true_rests), "label": self.label,
                "artefacts": self.artefacts.to_json_dict() if self.artefacts else None,
                "family": self.family,
                "filter_profiles": [p if isinstance(p, str) else p.name for p in self.filter_profiles]}


def run_rngs(seed: int, index: int) -> dict:
    """The generators of run ``index``: child ``index`` of ``SeedSequence(seed)``, split five ways.

    Args:
        seed: the study's seed.
        index: the run number.

    Returns:
        Independent generators under "size", "motion", "sensor", "calibration" and "family"
        (the family's per-run draws; spawned last, so the other four do not depend on it).
    """
    ss = np.random.SeedSequence(int(seed), spawn_key=(int(index),))
    size, motion, sensor, calibration, family = ss.spawn(5)
    return {"size": np.random.default_rng(size), "motion": np.random.default_rng(motion),
            "sensor": np.random.default_rng(sensor), "calibration": np.random.default_rng(calibration),
            "family": np.random.default_rng(family)}


def run_size(config: StudyConfig, rng: np.random.Generator) -> tuple:
    """The true (L, W[, H]) of a run, m: ``config.size`` or U(size_range) per side.

    Args:
        config: the study (its ``shape``, ``size`` and ``size_range``).
        rng: the run's "size" generator (unused without ``size_range``).
    """
    n = 3 if config.shape == "box" else 2
    if config.size_range is None:
        return tuple(float(s) for s in config.size[:n])
    return tuple(float(s) for s in rng.uniform(*config.size_range, size=n))


def run_artefacts(config: StudyConfig, index: int) -> Artefacts | None:
    """The artefacts of run ``index``: its family's draw (if any) overridden by ``config.artefacts``.

    Args:
        config: the study.
        index: the run number.
    """
    if config.family is None:
        return config.artefacts
    from .families import draw_family

    drawn = draw_family(config.family, run_rngs(config.seed, index)["family"])
    values = dict(drawn.values)
    if config.artefacts:
        values.update(config.artefacts.values)
    return Artefacts(tuple(values.items())) if values else None


def build_run(config: StudyConfig, index: int):
    """``(size, motion, sensor_rng)`` of run ``index`` (deterministic in ``(config.seed, index)``).

    Args:
        config: the study.
        index: the run number.
    """
    from ..motion import realistic

    rngs = run_rngs(config.seed, index)
    size = run_size(config, rngs["size"])
    kw = dict(config.motion)
    art = run_artefacts(config, index)
    if art:
        kw.update(art.motion_kwargs())
    mot = realistic(config.shape, size, rngs["motion"], rate_hz=config.rate_hz, **kw)
    return size, mot, rngs["sensor"]


def true_values(shape: str, size) -> dict:
    """True length, width, (height), area, (volume) of a cuboid of ``size`` (m, m^2, m^3).

    Args:
        shape: "box" (adds height and volume) or "rectangle".
        size: (L, W[, H]) sides, m.
    """
    L, W = float(size[0]), float(size[1])
    out = {"length": L, "width": W, "area": L * W}
    if shape == "box":
        H = float(size[2])
        out.update(height=H, volume=L * W * H)
    return out


# ---------------------------------------------------------------------------------------------
# one run


def pair_rests(true_rests, detected_rests) -> list:
    """``[(i, j), ...]``: true rest i paired with detected rest j when they overlap by more than
    half the shorter; greedily, largest overlap first, each interval used once; sorted by i.

    Args:
        true_rests: (K, 2) true rest intervals ``[t_start, t_end]``, s.
        detected_rests: (J, 2) detected rest intervals, s.
    """
    T = np.asarray(true_rests, float).reshape(-1, 2)
    D = np.asarray(detected_rests, float).reshape(-1, 2)
    if len(T) == 0 or len(D) == 0:
        return []
    ov = np.minimum(T[:, None, 1], D[None, :, 1]) - np.maximum(T[:, None, 0], D[None, :, 0])
    shorter = np.minimum((T[:, 1] - T[:, 0])[:, None], (D[:, 1] - D[:, 0])[None, :])
    ok = ov > 0.5 * shorter
    score = np.where(ok, ov, -np.inf)
    pairs = []
    while np.isfinite(score).any():
        i, j = np.unravel_index(np.argmax(score), score.shape)
        pairs.append((int(i), int(j)))
        score[i, :] = -np.inf
        score[:, j] = -np.inf
    return sorted(pairs)


def match_rests(true_rests, detected_rests) -> tuple[int, int, int]:
    """``(paired, missed, invented)`` of :func:`pair_rests`.

    Args:
        true_rests: (K, 2) true rest intervals ``[t_start, t_end]``, s.
        detected_rests: (J, 2) detected rest intervals, s.
    """
    n_t = len(np.asarray(true_rests, float).reshape(-1, 2))
    n_d = len(np.asarray(detected_rests, float).reshape(-1, 2))
    paired = len(pair_rests(true_rests, detected_rests))
    return paired, n_t - paired, n_d - paired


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

    Rests are found by :func:`phonenav.measure.measure` itself (all of its rest logic, as for a
    user's file), or are the true rests with ``use_true_rests``. Keys: ``truth``, ``value``,
    ``sigma`` (per quantity, SI), ``n_detected``, ``n_true``, ``missed``, ``invented``, ``ok``,
    ``error`` (why a run failed), ``chi2``, ``dof``, ``codes`` (the notices' codes), ``reliable``
    (no notice says the number is not a measurement), ``rest_errors_s`` (per paired rest:
    detected minus true start and end, s) and ``time_offset`` (the accelerometer-gyro offset:
    ``estimated_s`` where the recording pinned it down, else None; ``posterior_s`` and
    ``sigma_s``, what the corners used; ``marginalised``).

    Args:
        imu: the recording.
        shape: "box" or "rectangle".
        profile: what the filter and the rest detector are told.
        truth: true values (:func:`true_values`).
        true_rests: (K, 2) true rest intervals, s, to score the detected ones (None: from the count).
        use_true_rests: give the filter the true rests.
    """
    from ..measure import MeasureConfig, measure
    from ..rests import Rest, find_rests
    from ..shapes import SHAPES, ShapeError

    rec = {"truth": dict(truth), "ok": False, "error": None}
    rests = None
    if use_true_rests:
        t = imu.t
        rests = []
        for a, b in np.asarray(true_rests, float):
            i0, i1 = int(np.searchsorted(t, a)), int(np.searchsorted(t, b, side="right"))
            rests.append(Rest(float(t[i0]), float(t[i1 - 1]), i0, i1, 1.0))
    m, error = None, None
    try:
        m = measure(imu, shape, MeasureConfig(profile=profile), rests=rests)
        found = list(m.rests.rests)
    except (ShapeError, ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
        error = f"{type(exc).__name__}: {exc}"
        found = rests if rests is not None else list(find_rests(
            imu, profile=profile, n_expected=SHAPES[shape].n_rests, exact=SHAPES[shape].exact).rests)
    rec["n_detected"] = len(found)
    if true_rests is not None:
        T = np.asarray(true_rests, float).reshape(-1, 2)
        D = np.array([[r.t_start, r.t_end] for r in found], float).reshape(-1, 2)
        pairs = pair_rests(T, D)
        rec["missed"], rec["invented"] = len(T) - len(pairs), len(D) - len(pairs)
        rec["rest_errors_s"] = [[float(D[j, 0] - T[i, 0]), float(D[j, 1] - T[i, 1])] for i, j in pairs]
        rec["n_true"] = len(T)
    else:
        need = SHAPES[shape].n_rests
        rec["n_true"] = need
        rec["missed"], rec["invented"] = max(need - len(found), 0), max(len(found) - need, 0)
    if m is None:
        rec.update(_empty_record(shape))
        rec["error"] = error
        return rec
    rec.update(_measurement_record(m, shape, truth))
    rec["codes"] = sorted({n.code for n in m.warnings})
    rec["reliable"] = bool(m.reliable)
    to = m.time_offset
    if to is not None:
        # an estimate that is not pinned down is marginalised over the profile's prior (when the
        # result says it was measured or not; an older estimate without a prior was just left out)
        rec["time_offset"] = {"estimated_s": float(to.offset_s) if to.observable else None,
                              "sigma_s": None if to.sigma_s is None else float(to.sigma_s),
                              "marginalised": bool(hasattr(to, "measured") and not to.measured),
                              "posterior_s": float(to.offset_s)}
    rec["ok"] = all(math.isfinite(v) for v in rec["value"].values())
    if not rec["ok"]:
        rec["error"] = "non-finite measurement"
    return rec


def through_reader(sim, fmt: str = READER_FORMAT):
    """The simulated streams as a real recording would reach ``measure``: written as a ``fmt``
    phone export (each stream with its own, possibly clumped or gappy, time stamps) into a
    temporary folder and read back with :func:`phonenav.io.read_recording`, so that the
    reader's cleaning (duplicates, clumps, gaps, units) and alignment act on them.

    Args:
        sim: a :class:`phonenav.imu.Simulation`.
        fmt: the export format written ("phyphox" or "sensorlogger").

    Raises:
        phonenav.data.RecordingError: when the reader refuses the recording.
    """
    from ..io import read_recording, write_recording

    with tempfile.TemporaryDirectory(prefix="phonenav-artefacts-") as folder:
        path = os.path.join(folder, "recording")
        write_recording(path, sim.imu, fmt, streams=sim.truth.streams.as_dict())
        return read_recording(path)


def calibrated_profile(sim, profile: SensorProfile, filter_profile: SensorProfile, n_poses: int,
                       rng: np.random.Generator, artefacts: Artefacts | None = None) -> SensorProfile:
    """What the user gets from ``phonenav calibrate`` on an ``n_poses`` recording of the same phone.

    The pose recording (:func:`phonenav.motion.poses`) is simulated with the realised errors of
    ``sim`` (``errors=sim.truth.errors.static()``) and the same stream artefacts, read through
    the reader like the measuring run, calibrated by
    :func:`phonenav.characterize.calibrate_multiposition`, and turned into a profile on top of
    ``filter_profile`` (``Calibration.to_profile``).

    Args:
        sim: the measuring run's :class:`phonenav.imu.Simulation`.
        profile: the simulated sensor.
        filter_profile: the profile the user would otherwise give.
        n_poses: 6 or 12.
        rng: generator of the pose recording's noise.
        artefacts: the study's artefacts (their stream part acts on the pose recording too).
    """
    from ..characterize import calibrate_multiposition
    from ..motion import poses

    stream = artefacts.stream() if artefacts else None
    cal_sim = simulate(poses(n_poses), profile, rng, errors=sim.truth.errors.static(), artefacts=stream)
    imu = through_reader(cal_sim) if artefacts else cal_sim.imu
    return calibrate_multiposition(imu).to_profile(filter_profile)


def simulate_run(config: StudyConfig, index: int) -> dict:
    """Simulate and measure run ``index`` of ``config``: a :func:`measure_run` record plus ``index``,
    ``size``, ``duration_s``, ``style``, ``refused`` (the reader refused the recording: not
    measured), ``true_offset_s`` (the simulated accelerometer-gyro offset, s), ``artefacts`` (the
    run's artefacts, as written) and, with ``config.filter_profiles``, ``by_profile``: the same
    recording measured with each of them (name -> record; the run's own record is then the first
    one's, and ``config.filter_profile`` is not used).

    Args:
        config: the study.
        index: the run number.
    """
    from ..data import RecordingError
    from .families import filter_profile_for

    size, mot, sensor_rng = build_run(config, index)
    art = run_artefacts(config, index)
    sensor = art.sensor(config.profile) if art else config.profile
    sim = simulate(mot, sensor, sensor_rng, artefacts=art.stream() if art else None)
    truth = true_values(config.shape, size)
    extra = {"index": int(index), "size": [float(s) for s in size], "duration_s": float(mot.duration),
             "refused": False, "style": mot.meta.get("style", "cycles"),
             "true_offset_s": float(sim.truth.accel_gyro_offset), "artefacts": art.describe() if art else []}
    names = list(config.filter_profiles)
    profiles = {}
    try:
        imu = through_reader(sim) if art else sim.imu
        filter_profile = config.sensor_for_filter
        if art and art.calibrate_poses and not names:
            filter_profile = calibrated_profile(sim, sensor, filter_profile, art.calibrate_poses,
                                                run_rngs(config.seed, index)["calibration"], art)
        for spec in names:
            profiles[spec if isinstance(spec, str) else spec.name] = filter_profile_for(spec, sim, art, config, index)
    except (RecordingError, ValueError, np.linalg.LinAlgError) as exc:
        rec = {"truth": dict(truth), "ok": False, "error": f"{type(exc).__name__}: {exc}",
               "n_detected": 0, "n_true": len(sim.truth.rests), "missed": len(sim.truth.rests), "invented": 0}
        rec.update(_empty_record(config.shape))
        rec.update(extra, refused=True)
        if names:
            rec["by_profile"] = {(n if isinstance(n, str) else n.name): dict(rec) for n in names}
        return rec
    if not names:
        rec = measure_run(imu, config.shape, filter_profile, truth,
                          true_rests=sim.truth.rests, use_true_rests=config.true_rests)
        rec.update(extra)
        return rec
    by = {}
    for name, prof in profiles.items():
        r = measure_run(imu, config.shape, prof, truth, true_rests=sim.truth.rests, use_true_rests=config.true_rests)
        r.update(extra, profile=prof.name)
        by[name] = r
    rec = dict(next(iter(by.values())))
    rec["by_profile"] = by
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

    Args:
        configs: iterable of :class:`StudyConfig`.
        workers: number of worker processes (None: :func:`default_workers`; capped at the
            number of runs).
        progress: show a tqdm progress bar on stderr.
        desc: label of the progress bar.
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
    """Run one Monte Carlo study (see :func:`run_studies`).

    Args:
        config: the study.
        workers: number of worker processes (None: :func:`default_workers`; capped at the
            number of runs).
        progress: show a tqdm progress bar on stderr.
    """
    return run_studies([config], workers, progress)[0]


# ---------------------------------------------------------------------------------------------
# known geometry (real recordings of an object of known size)


def measure_known(imus, size, shape: str | None = None, profile=None, names=None) -> StudyResult:
    """Measure recordings of one object of known ``size`` (L, W[, H], m); the same table as a study.

    ``shape`` defaults to "box" for three sizes, "rectangle" for two. ``profile`` is what the filter
    is told (default :data:`phonenav.imu.DEFAULT_PROFILE`, as ``phonenav measure``). Rests missed/invented come from the rest count only.

    Args:
        imus: iterable of :class:`phonenav.data.ImuData` recordings of the object.
        size: true (L, W[, H]), m.
        shape: "box" or "rectangle" (None: from the number of sides).
        profile: the sensor profile the filter and rest detector are told.
        names: recording names for the table (None: numbered).

    Raises:
        ValueError: unsupported shape or too few sides.
    """
    size = tuple(float(s) for s in size)
    shape = shape or ("box" if len(size) >= 3 else "rectangle")
    if shape not in QUANTITIES:
        raise ValueError(f"known-geometry mode supports {list(QUANTITIES)}, got {shape!r}")
    if len(size) < (3 if shape == "box" else 2):
        raise ValueError(f"the {shape} needs {3 if shape == 'box' else 2} true lengths, got {len(size)}")
    profile = profile if profile is not None else preset(DEFAULT_PROFILE)
    truth = true_values(shape, size)
    runs = []
    for k, imu in enumerate(imus):
        rec = measure_run(imu, shape, profile, truth)
        rec.update(index=k, size=list(size), duration_s=float(imu.t[-1] - imu.t[0]))
        runs.append(rec)
    return StudyResult(None, runs, shape=shape, mode="known_geometry", names=list(names) if names else None)
