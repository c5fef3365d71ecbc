"""Counts and human-readable problems of a list of rests, for messages."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..data import ImuData
from .config import Rest
from .noise import NoiseLevels


@dataclass
class RestSummary:
    """Counts for messages: number of rests, total rest time, longest motion, start/end at rest.

    Attributes:
        n_rests: number of rests found.
        rest_time_s: their total duration, s.
        duration_s: the recording's duration, s.
        starts_at_rest: whether the recording starts inside a rest.
        ends_at_rest: whether it ends inside a rest.
        longest_motion_s: the longest stretch between rests (or before the first / after the last), s.
        min_confidence: the lowest rest confidence in [0, 1].
    """

    n_rests: int
    rest_time_s: float
    duration_s: float
    starts_at_rest: bool
    ends_at_rest: bool
    longest_motion_s: float
    min_confidence: float

    @property
    def rest_fraction(self) -> float:
        return self.rest_time_s / self.duration_s if self.duration_s > 0 else 0.0


def summarize(imu: ImuData, rests: list[Rest], edge_s: float = 0.5) -> RestSummary:
    """Counts of ``rests`` in ``imu``; a rest within ``edge_s`` of an end counts as starting/ending there.

    Args:
        imu: the recording.
        rests: its rests in time order.
        edge_s: tolerance at the recording's ends, s.
    """
    t0, t1 = float(imu.t[0]), float(imu.t[-1])
    bounds = [t0] + [x for r in rests for x in (r.t_start, r.t_end)] + [t1]
    motions = np.diff(bounds)[::2]
    return RestSummary(
        n_rests=len(rests),
        rest_time_s=float(sum(r.duration for r in rests)),
        duration_s=t1 - t0,
        starts_at_rest=bool(rests) and rests[0].t_start - t0 <= edge_s,
        ends_at_rest=bool(rests) and t1 - rests[-1].t_end <= edge_s,
        longest_motion_s=float(motions.max()) if len(motions) else t1 - t0,
        min_confidence=float(min((r.confidence for r in rests), default=0.0)),
    )


def rest_problems(imu: ImuData, rests: list[Rest], expected: int | None = None,
                  require_ends: bool = False, noise: NoiseLevels | None = None) -> list[str]:
    """Human-readable problems with the rests found (empty list: none). The CLI raises on them.

    Args:
        imu: the recording.
        rests: its rests in time order.
        expected: number of rests the protocol needs (e.g. 5 for a rectangle, 6 for a box).
        require_ends: the recording must start and end at rest.
        noise: the :class:`NoiseLevels` used (``rest_statistic(...).noise``): its warnings are added.
    """
    s = summarize(imu, rests)
    out = list(noise.warnings) if noise is not None else []
    if s.n_rests == 0:
        out.insert(0, f"the phone never rests ({s.duration_s:.1f} s of data, 0 rests found)")
        return out
    if expected is not None and s.n_rests != expected:
        out.append(f"found {s.n_rests} rests, the protocol needs {expected}"
                   f" (rest time {s.rest_time_s:.1f} s of {s.duration_s:.1f} s)")
    if require_ends and not s.starts_at_rest:
        out.append(f"the recording does not start at rest (first rest at {rests[0].t_start - imu.t[0]:.1f} s)")
    if require_ends and not s.ends_at_rest:
        out.append(f"the recording does not end at rest (last rest ends {imu.t[-1] - rests[-1].t_end:.1f} s before the end)")
    return out