"""Error budget (:func:`budget_studies`): the same runs (same seeds, so the same sizes, timings and
path) with exactly one error source on: a sensor source (``SensorProfile.only(name)``) on a calm
hand (no wobble, level table), or a motion source (hand wobble, a tilted table) with a perfect
sensor. The filter is always told the full profile, as it is in use, and gets the true rests.
Sources interact (a gyro error matters only when the phone turns): the "all sources" row with and
without the hand wobble shows how much.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .stats import DISPLAY, QUANTITIES, _fmt, _jsonable
from .study import StudyConfig, run_studies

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

    Args:
        config: the study to break down.
        sources: names from :data:`BUDGET_SENSOR_SOURCES` and :data:`BUDGET_MOTION_SOURCES`
            (None: the sensor sources active in ``config.profile`` plus every motion source).
        true_rests: give the filter the true rests.

    Raises:
        ValueError: an unknown source name.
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
    """Per source (``"none"``, each source, ``"all"``) the :class:`StudyResult` of its runs.

    Attributes:
        results: source name -> :class:`StudyResult`, in :func:`budget_studies` order.
    """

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
    """Run :func:`budget_studies` in one pool.

    Args:
        config: the study to break down.
        workers: number of worker processes (None: all cores).
        progress: show a progress bar on stderr.
        sources: the sources to run (None: see :func:`budget_studies`).
        true_rests: give the filter the true rests.
    """
    pairs = budget_studies(config, sources, true_rests)
    res = run_studies([c for _, c in pairs], workers, progress, desc="budget runs")
    return BudgetResult({name: r for (name, _), r in zip(pairs, res)})


def format_budget(b: BudgetResult) -> str:
    """The printed budget: RMS error per source and quantity, the dominant source, and what ZUPTs observe.

    Args:
        b: the budget's results.
    """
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
