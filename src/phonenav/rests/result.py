"""One call for everything about rests: :func:`find_rests` -> :class:`RestResult`.

Detection (:mod:`.detector`), the noise estimate it rests on (:mod:`.noise`, done once), the
retry without the velocity check when the rests do not fit the protocol, jolt grouping and the
ZUPT intervals (:mod:`.post`), and every notice about them. A stance detector (foot-mounted IMU)
can return the same :class:`RestResult`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ..data import ImuData, Notice
from .config import Rest, RestConfig
from .detector import _confidence, rest_statistic, rests_of
from ..units import G0
from .handheld import Tremor
from .noise import NoiseLevels, adapt_profile, noise_from_data, noise_from_profile, scaled
from .impacts import clipped_samples, find_impacts
from .post import group_jolts, refine_rests, trim_rests

if TYPE_CHECKING:
    from ..sensors import SensorProfile


@dataclass(frozen=True)
class RejectedRest:
    """A still period the detector found but did not accept as a rest.

    Attributes:
        t_start: first sample's time, s (recording clock).
        t_end: last sample's time, s.
        i_start: first sample index.
        i_end: end sample index (exclusive).
        reason: ``'velocity'`` (reached with a velocity: a pause of a slow move) or ``'jump'``
            (the gravity direction jumped more than a turning accelerometer bias explains).
    """

    t_start: float
    t_end: float
    i_start: int
    i_end: int
    reason: str


@dataclass(frozen=True)
class Jolt:
    """A short motion (tap, knock) that split the rest on one corner; its two sides are one corner.

    Attributes:
        t_start: end of the rest before it, s.
        t_end: start of the rest after it, s.
        group: index of the corner (into :attr:`RestResult.groups`).
    """

    t_start: float
    t_end: float
    group: int


@dataclass(frozen=True)
class Impact:
    """A short violent acceleration (the phone set down with a clack), possibly clipped.

    Attributes:
        t: time of the peak, s.
        peak_g: largest ``|f|`` seen, in units of g0 (a lower bound when clipped).
        clipped: whether the accelerometer hit its range during the impact.
        i: sample index of the peak.
        i_settled: first sample with the phone settled again (:func:`.impacts.settled`).
        direction: (3,) body-frame unit vector of the impulse (:func:`.impacts.impulse_direction`):
            the velocity step the samples may not carry lies along it (``run_filter`` lets the
            velocity jump along it only).
    """

    t: float
    peak_g: float
    clipped: bool
    i: int
    i_settled: int = -1
    direction: tuple | None = None


@dataclass(frozen=True)
class ZuptWindow:
    """One rest as the filter and the measurement use it (one record instead of the parallel
    per-rest tuples of :class:`RestResult`).

    Attributes:
        rest: the detected rest (:class:`Rest`).
        zupt: its ZUPT interval (refined and trimmed next to moves).
        sigma: the tremor velocity sigma its ZUPTs allow, m/s per axis (None: still, the filter's
            default applies).
        velocity: None (still) or ``(u, s)``: the tremor velocity ``u`` ((m, 3), body frame, m/s)
            on the ZUPT interval's samples and the 1-sigma ``s`` of its mean velocity, m/s.
        hold_sigma: rms displacement of the tremor in the ZUPT interval, m per axis (0.0 still).
        hold_variance: variance of the corner taken from the rest about the one held, m^2 per axis.
        hold_offset: None or the tremor's displacement (3,) at the interval's middle sample, m.
    """

    rest: Rest
    zupt: Rest
    sigma: float | None = None
    velocity: tuple | None = None
    hold_sigma: float = 0.0
    hold_variance: float = 0.0
    hold_offset: tuple | None = None


@dataclass(frozen=True)
class RestResult:
    """Rests of one recording and everything known about them.

    Attributes:
        rests: the rests in time order (detector boundaries), each a :class:`Rest`.
        zupt_rests: the same rests (same order and length) cut back to the samples on which a
            zero-velocity update is safe (refined and trimmed next to moves).
        zupt_sigma: per rest (aligned with ``rests``), the velocity sigma (m/s, per axis) a ZUPT
            there should allow: the tremor velocity measured in its ZUPT interval for a hand-held
            rest, None for a still one (the filter's own default applies).
        zupt_velocity: per rest, None (still) or ``(u, s)`` for a hand-held rest: its tremor
            velocity ``u`` ((m, 3) on its ZUPT interval's samples, body frame, m/s) and the
            1-sigma ``s`` of its mean velocity about that (m/s): what ``run_filter``'s
            ``zupt_velocity`` takes.
        hold_variance: per rest, the variance (m^2, per axis) of the corner a measurement takes
            from the rest (its position at the middle sample moved back by ``hold_offset``) about
            the corner it was held on: the hand's slow wander (``RestConfig.hand_drift_m``)
            squared for a hand-held rest (the accelerometer cannot tell it from a bias), 0.0 for a
            still one.
        hold_sigma: per rest, the rms displacement (m, per axis) of the hand's tremor in its ZUPT
            interval: the phone held its corner to within this (0.0 for a still rest).
        hold_offset: per rest, None (still) or the tremor's displacement (3,) (m, body frame of
            that sample) at the middle sample ``(i_start + i_end - 1) // 2`` of its ZUPT interval
            (the sample a corner is taken at): the phone's position there minus its mean over the
            interval, measured from the accelerometer (:meth:`.handheld.Tremor.corner_offset`).
        groups: indices into ``rests``, one tuple per corner (more than one: a jolt split it).
        corners: per group, the index of its longest rest (the one that gives the corner).
        jolts: the jolts merged into corners.
        rejected: still periods not accepted as rests (:class:`RejectedRest`).
        impacts: impacts (and clipping) found (:class:`Impact`).
        noise: the noise levels the detector used (gyro bias refined over the rests).
        noise_data: the white-equivalent noise estimated from the data alone.
        profile: the sensor profile used (its noise raised to the data's, if it was quieter),
            or None when none was given.
        velocity_check: False when the rests were found only with the velocity check off.
        notices: warnings about the rests, each a :class:`~phonenav.data.Notice`.
    """

    rests: tuple
    zupt_rests: tuple
    zupt_sigma: tuple
    groups: tuple
    corners: tuple
    hold_sigma: tuple = ()
    zupt_velocity: tuple | None = None
    hold_variance: tuple = ()
    hold_offset: tuple = ()
    jolts: tuple = ()
    rejected: tuple = ()
    impacts: tuple = ()
    noise: NoiseLevels | None = None
    noise_data: NoiseLevels | None = None
    profile: SensorProfile | None = None
    velocity_check: bool = True
    notices: tuple = ()

    @property
    def windows(self) -> tuple:
        """One :class:`ZuptWindow` per rest, in the order of ``rests``."""
        n = len(self.rests)

        def col(x, fill):
            return tuple(x) if x else (fill,) * n

        return tuple(ZuptWindow(r, z, sg, u, hs, hv, ho) for r, z, sg, u, hs, hv, ho in zip(
            self.rests, self.zupt_rests, col(self.zupt_sigma, None), col(self.zupt_velocity, None),
            col(self.hold_sigma, 0.0), col(self.hold_variance, 0.0), col(self.hold_offset, None)))

    @property
    def n_corners(self) -> int:
        """Number of corners (jolt groups)."""
        return len(self.groups)

    def spans(self, t0: float = 0.0) -> list[list[float]]:
        """``[start, end]`` (s from ``t0``) of each corner: first rest's start to last rest's end.

        Args:
            t0: time origin, s (the recording's first sample for ``rests_s``).
        """
        return [[self.rests[g[0]].t_start - t0, self.rests[g[-1]].t_end - t0] for g in self.groups]


def _without_tremor(data: NoiseLevels, band: NoiseLevels | None, ratio: float):
    """``(data, for_adapting)``: ``data`` with each sigma replaced by its low-passed band's where
    it exceeds that ``ratio`` (``RestConfig.tremor_band_ratio``) times (the excess is a hand's tremor, not
    sensor noise), and the same with those sigmas 0 (such rests cannot show the sensor's noise, so
    the profile is not adapted to them)."""
    if band is None:
        return data, data
    out, adapt = data, data
    for name in ("sigma_accel", "sigma_gyro"):
        if getattr(data, name) > ratio * getattr(band, name):
            out = replace(out, **{name: getattr(band, name)}, warnings=())
            adapt = replace(adapt, **{name: 0.0}, warnings=())
    return out, adapt


def _impact_text(x: Impact, impact_g: float) -> str:
    if x.clipped:
        return f">= {x.peak_g:.1f} g, clipped"
    if x.peak_g >= 1.0 + impact_g:
        return f"{x.peak_g:.1f} g"
    return "a free fall; the impact fell between samples"


def _overlaps(rest, spans) -> bool:
    """Whether ``rest`` shares a sample with any ``(i_start, i_end)`` of ``spans``."""
    return any(rest.i_start < b and rest.i_end > a for a, b in spans)


def _after_impacts(rests, impacts, st, cfg: RestConfig, fs: float) -> list:
    """Rests that begin just after an impact begin where the phone settled (the impact's
    ``i_settled``): the velocity after the impact is zero from there on, and the ZUPTs reach the
    impact (the filter bridges it). An impact within ``cfg.impact_reach_s`` before a rest's start
    (or inside its first ``impact_reach_s``) moves that start; the rest's confidence leaves out
    the windows that still see the impact.

    Args:
        rests: rests in time order.
        impacts: :class:`Impact` s.
        st: the full-rate :class:`~.detector.RestStatistic` (for the confidence).
        cfg: detector parameters.
        fs: sample rate, Hz.
    """
    if not impacts:
        return list(rests)
    reach = int(round(cfg.impact_reach_s * fs))
    half = max(1, int(round(0.5 * cfg.window_s * fs)))
    out = []
    for k, r in enumerate(rests):
        prev_end = out[-1].i_end if out else 0
        hit = [x for x in impacts if r.i_start - reach <= x.i_settled <= r.i_start + reach
               and prev_end <= x.i <= x.i_settled < r.i_end - 2 * half]
        if hit and k > 0:
            a = max(x.i_settled for x in hit)
            seg = np.array([[min(a + half, r.i_end - 1), r.i_end]])
            conf = float(_confidence(st, seg, cfg.p_false)[0]) if len(st.T) == st.rest_mask.size else r.confidence
            r = Rest(float(st.t[a]), r.t_end, int(a), r.i_end, conf)
        out.append(r)
    return out


def count_fits(n_corners: int, n_expected: int | None, exact: bool) -> bool:
    """Whether ``n_corners`` suits a protocol of ``n_expected`` rests (exactly, or at least).

    Args:
        n_corners: corners found.
        n_expected: rests the protocol needs, or None (anything fits).
        exact: the protocol needs exactly ``n_expected`` (else at least).
    """
    if n_expected is None:
        return True
    return n_corners == n_expected if exact else n_corners >= n_expected


def find_rests(imu: ImuData, config: RestConfig | None = None, *, profile=None,
               n_expected: int | None = None, exact: bool = False, rests=None,
               adapt_noise: bool = True, margin_s: float | None = None,
               jolt_max_s: float | None = None, still_s: float | None = None) -> RestResult:
    """Find the rests of ``imu`` and everything a measurement needs to know about them.

    Steps: the noise from the data (once, :func:`~.noise.noise_from_data`); with a ``profile``
    and ``adapt_noise``, its densities raised to the data's where the data are noisier
    (:func:`~.noise.adapt_profile`); detection (:func:`~.detector.rest_statistic`). When the
    velocity check dropped still periods: with an exact count (``exact``) that the corners do not
    fit, a retry without the check, kept if it fits and finds more; without one, each dropped
    period lasting ``still_s`` or more is used as a rest (notice ``rest-restored``). Still periods
    dropped in the end are reported (``rejected``, notice ``rest-rejected``). Rests of a phone
    held by hand are sought on the low-passed data (:mod:`.handheld`) where the full-rate detector
    found none, and each rest's tremor velocity is measured (``zupt_sigma``, notice
    ``hand-held``). Then jolt grouping (:func:`~.post.group_jolts`, gaps below ``jolt_max_s``); the ZUPT
    intervals (:func:`~.post.refine_rests` then :func:`~.post.trim_rests` by ``margin_s``; none
    when ``margin_s <= 0``).

    Args:
        imu: the recording.
        config: detector parameters; defaults if None.
        profile: a :class:`~phonenav.imu.SensorProfile` giving the noise levels, or None to
            estimate them from the data.
        n_expected: rests (corners) the protocol needs, or None when any number will do.
        exact: the protocol needs exactly ``n_expected`` (rectangle, box), else at least.
        rests: use these rests instead of detecting them (e.g. the true ones in a study).
        adapt_noise: raise the profile's noise densities to the recording's.
        margin_s: ZUPT intervals keep this far (s) from every move (None: ``config.margin_s``).
        jolt_max_s: rests closer than this (s) are one corner (None: ``config.jolt_max_s``).
        still_s: without an exact count, a still period the velocity check dropped is used as a
            rest when it lasts at least this long, s (None: ``config.still_evidence_s``).

    Returns:
        A :class:`RestResult`.
    """
    cfg = config or RestConfig()
    given = {k: v for k, v in (("margin_s", margin_s), ("jolt_max_s", jolt_max_s), ("still_evidence_s", still_s))
             if v is not None}
    if given:
        cfg = replace(cfg, **given)
    margin_s, jolt_max_s, still_s = cfg.margin_s, cfg.jolt_max_s, cfg.still_evidence_s
    notices: list[Notice] = []
    data, noise, profile, tremor = _noise_levels(imu, cfg, profile, adapt_noise, notices)
    t = imu.t
    clip = clipped_samples(imu, cfg)
    hits = find_impacts(imu, clip, cfg)
    impacts = tuple(Impact(float(t[i]), peak, c, i, end, d) for i, peak, c, end, d in hits)

    def grouped(rs):
        return group_jolts(list(rs), jolt_max_s, [x.t for x in impacts], cfg.impact_merge_s)

    rejected: tuple = ()
    velocity_check = True
    built = None
    if rests is None:
        rests, noise, rejected, velocity_check, built = _detect(imu, cfg, noise, impacts, tremor, profile,
                                                                n_expected, exact, still_s, grouped, notices)
    rests = tuple(rests)
    groups = tuple(tuple(g) for g in grouped(rests))
    corners = tuple(max(g, key=lambda k: rests[k].t_end - rests[k].t_start) for g in groups)
    jolts = tuple(Jolt(rests[k].t_end, rests[k + 1].t_start, gi)
                  for gi, g in enumerate(groups) for k in g[:-1])
    struck = {k for k, r in enumerate(rests) if any(x.i_settled == r.i_start for x in impacts)}
    still = tuple(refine_rests(imu, rests)) if margin_s > 0 else rests  # the parts that agree with their core
    zupt = tuple(trim_rests(still, imu.t, margin_s, keep_start=struck)) if margin_s > 0 else rests
    windows = _hand_held(imu, cfg, tremor, rests, still, zupt, built, noise, notices)
    _rest_notices(imu, cfg, rests, groups, impacts, clip, notices)
    sigma, hold, reference, held_var, offset = windows
    return RestResult(rests=rests, zupt_rests=zupt, zupt_sigma=sigma, hold_sigma=hold, zupt_velocity=reference,
                      hold_variance=held_var, hold_offset=offset, groups=groups,
                      corners=corners, jolts=jolts, rejected=rejected, impacts=impacts, noise=noise, noise_data=data,
                      profile=profile, velocity_check=velocity_check, notices=tuple(notices))


def _noise_levels(imu: ImuData, cfg: RestConfig, profile, adapt_noise: bool, notices: list):
    """``(data, noise, profile, tremor)``: the noise estimated from the data (the tremor's
    excess removed, :func:`_without_tremor`), the noise the detector uses (the profile's, adapted
    to the data's, or the data's), the profile (adapted) and the :class:`~.handheld.Tremor`
    model (None when not sought). Appends the noise notices to ``notices``."""
    fs = imu.rate_hz
    data = noise_from_data(imu, cfg)
    tremor = None
    if cfg.tremor_smooth_s > 0 and len(imu) > 16:
        tremor = Tremor(imu, data.gyro_bias, cfg.tremor_smooth_s, cfg)
        data, for_adapting = _without_tremor(data, tremor.band_noise(cfg), cfg.tremor_band_ratio)
    else:
        for_adapting = data
    if profile is not None and adapt_noise:
        profile, adapted = adapt_profile(profile, for_adapting, fs, cfg.noise_tolerance)
        notices += adapted
    if profile is not None:
        noise = scaled(noise_from_profile(profile, fs, data.gyro_bias), cfg.noise_scale)
    else:
        noise = scaled(data, cfg.noise_scale)
        notices += [Notice("noise-implausible", w) for w in data.warnings]
    return data, noise, profile, tremor


def _detect(imu: ImuData, cfg: RestConfig, noise, impacts, tremor, profile, n_expected, exact: bool,
            still_s: float, grouped, notices: list):
    """Detect the rests: ``(rests, noise, rejected, velocity_check, built)``.

    The full-rate detector; where its velocity check dropped still periods, the retry without it
    (:func:`_retry_unchecked`); the hand-held rests of the low-passed stream (``built``: per rest,
    whether it was found there); rests after an impact start where the phone settled. Appends the
    detection's notices to ``notices``.
    """
    t = imu.t
    t0 = float(t[0])
    hit_idx = [x.i for x in impacts]
    st = rest_statistic(imu, cfg, noise=noise, impacts=hit_idx)
    found = rests_of(imu, st, cfg)
    flagged = st.rejected
    dropped = [(a, b, why) for a, b, why, gone in flagged if gone]
    velocity_check = True
    if dropped and (not count_fits(len(grouped(found)), n_expected, exact) or not exact):
        st, found, dropped, velocity_check = _retry_unchecked(imu, cfg, noise, hit_idx, st, found, dropped,
                                                              n_expected, exact, still_s, grouped, notices)
    built = None
    if tremor is not None:
        found, built = tremor.combine(list(found), [(a, b) for a, b, _ in dropped], cfg, profile, impacts,
                                      st.noise)
    rests = _after_impacts(found, impacts, st, cfg, imu.rate_hz)
    rejected = tuple(RejectedRest(float(t[a]), float(t[b - 1]), a, b, why) for a, b, why in dropped)
    if rejected:
        when = ", ".join(f"{r.t_start - t0:.1f}-{r.t_end - t0:.1f} s ({r.reason})" for r in rejected[:12])
        notices.append(Notice(
            "rest-rejected",
            f"{len(rejected)} still period(s) were not used as rests because the phone was still moving "
            f"by the velocity check: {when}{', ...' if len(rejected) > 12 else ''}"))
    doubt = [(a, b, why) for a, b, why, gone in flagged if not gone]
    if doubt and velocity_check:
        when = ", ".join(f"{t[a] - t0:.1f}-{t[b - 1] - t0:.1f} s" for a, b, _ in doubt[:12])
        notices.append(Notice(
            "velocity-check-inconclusive",
            f"the detector's velocity check could not decide whether {len(doubt)} rest(s) were still "
            f"({when}; a large accelerometer bias turning with the phone?): used as rests"))
    return rests, st.noise, rejected, velocity_check, built


def _retry_unchecked(imu: ImuData, cfg: RestConfig, noise, hit_idx, st, found, dropped, n_expected, exact: bool,
                     still_s: float, grouped, notices: list):
    """The detector again without its velocity check: ``(statistic, rests, dropped, velocity_check)``.

    With an exact count, its rests replace the checked ones when they fit the count and are more
    (notice ``velocity-check-off``); without one, each dropped still period lasting ``still_s``
    or more comes back on its own evidence (notice ``rest-restored``).
    """
    t = imu.t
    t0 = float(t[0])
    cfg_off = replace(cfg, p_velocity=0.0)
    st_off = rest_statistic(imu, cfg_off, noise=noise, impacts=hit_idx)
    retry = rests_of(imu, st_off, cfg_off)
    if exact:
        if count_fits(len(grouped(retry)), n_expected, exact) and len(retry) > len(found):
            notices.append(Notice(
                "velocity-check-off",
                f"{len(retry) - len(found)} rest(s) were found only without the detector's velocity "
                "check (a large accelerometer bias turning with the phone, or a very slow move): "
                "check the rest times"))
            return st_off, retry, [], False
        return st, found, dropped, True
    # no count to check: a dropped still period comes back on its own evidence
    still = [(a, b, why) for a, b, why in dropped if t[b - 1] - t[a] >= still_s]
    back = [r for r in retry if _overlaps(r, [(a, b) for a, b, _ in still])]
    if back:
        when = ", ".join(f"{r.t_start - t0:.1f}-{r.t_end - t0:.1f} s" for r in back)
        notices.append(Notice(
            "rest-restored",
            f"{len(back)} rest(s) failed the detector's velocity check but the phone was clearly "
            f"still there for >= {still_s:.1f} s ({when}): used as rests; check the rest times"))
        found = sorted([r for r in retry if _overlaps(r, [(x.i_start, x.i_end) for x in found])] + back,
                       key=lambda r: r.i_start)
        dropped = [d for d in dropped if d not in still]
    return st, found, dropped, True


def _hand_held(imu: ImuData, cfg: RestConfig, tremor, rests, still, zupt, built, noise, notices: list):
    """Per rest, what its hand's tremor allows: ``(zupt_sigma, hold_sigma, zupt_velocity,
    hold_variance, hold_offset)`` as in :class:`RestResult` (a still rest: None, 0.0, the sensor
    noise's own velocity, 0.0, its offset; all None/0.0 without a tremor model). Appends the
    ``hand-held`` notice to ``notices``."""
    n = len(rests)
    if tremor is None or not rests:
        return (None,) * n, (0.0,) * n, (None,) * n, (0.0,) * n, (None,) * n
    t0 = float(imu.t[0])
    sa = noise.sigma_accel
    held = [bool(built and built[k]) or tremor.trembles(z, sa) for k, z in enumerate(zupt)]
    sigma = tuple(tremor.velocity_sigma(z, r) if h else None for z, r, h in zip(zupt, still, held))
    hold = tuple(tremor.displacement_sigma(z, r) if h else 0.0 for z, r, h in zip(zupt, still, held))
    # every rest's ZUPT measures the velocity its accelerometer shows above f_c: for a still
    # phone that is the sensor noise's own (the filter integrates the same), for a held one the
    # tremor; only a held rest's mean velocity is uncertain (the hand's slow wander)
    reference = tuple(tremor.velocity_reference(z, cfg.hand_drift_m if h else 0.0, r)
                      for z, r, h in zip(zupt, still, held))
    offset = tuple(tremor.corner_offset(z, (z.i_start + z.i_end - 1) // 2, r) for z, r in zip(zupt, still))
    held_var = tuple(cfg.hand_drift_m**2 if h else 0.0 for h in held)
    shaky = [k for k, s in enumerate(sigma) if s is not None]
    if shaky:
        when = ", ".join(f"{rests[k].t_start - t0:.1f}-{rests[k].t_end - t0:.1f} s" for k in shaky[:12])
        notices.append(Notice(
            "hand-held",
            f"{len(shaky)} rest(s) were held by hand ({when}{', ...' if len(shaky) > 12 else ''}; tremor "
            f"velocity {min(sigma[k] for k in shaky) * 1e3:.1f}-{max(sigma[k] for k in shaky) * 1e3:.1f} mm/s "
            "rms): their zero-velocity updates allow that velocity", "info"))
    return sigma, hold, reference, held_var, offset


def _rest_notices(imu: ImuData, cfg: RestConfig, rests, groups, impacts, clip, notices: list) -> None:
    """Append the notices about the rests found: doubtful rests, impacts, slow moves."""
    t0 = float(imu.t[0])
    for k, r in enumerate(rests):
        if r.confidence < cfg.low_confidence:
            notices.append(Notice(
                "rest-doubtful", f"rest {k + 1} ({r.t_start - t0:.1f}-{r.t_end - t0:.1f} s) is doubtful "
                f"(confidence {r.confidence:.2f}): the phone may not have been still"))
    if impacts:
        what = ", ".join(f"{x.t - t0:.2f} s ({_impact_text(x, cfg.impact_g)})" for x in impacts[:12])
        clipped_note = (f"; {int(clip.sum())} accelerometer sample(s) at its range "
                        f"(+-{np.abs(imu.accel[clip]).max() / G0:.1f} g)") if clip.any() else ""
        notices.append(Notice(
            "impact", f"{len(impacts)} impact(s) at {what}{', ...' if len(impacts) > 12 else ''}{clipped_note}: "
            "the phone was set down hard; the velocity across an impact is not measured (set it down gently)"))
    slow = [(rests[g[-1]].t_end, rests[h[0]].t_start) for g, h in zip(groups[:-1], groups[1:])
            if rests[h[0]].t_start - rests[g[-1]].t_end > cfg.slow_move_s]
    if slow:
        longest = max(b - a for a, b in slow)
        notices.append(Notice(
            "slow-move", f"{len(slow)} move(s) between corners took over {cfg.slow_move_s:.0f} s (longest "
            f"{longest:.1f} s, {', '.join(f'{a - t0:.1f}-{b - t0:.1f} s' for a, b in slow[:6])}): the position "
            f"error from the sensor biases and the tilt grows as T^1.5 ({(longest / 1.5) ** 1.5:.1f} times that of a "
            "1.5 s move); move briskly from corner to corner (1-2 s)"))
