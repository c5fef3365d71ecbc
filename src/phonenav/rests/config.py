"""Rest detector parameters and the detected rest interval (shared by every part of :mod:`phonenav.rests`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RestConfig:
    """Parameters of :func:`detect_rests`. Defaults suit a phone resting ~1-3 s on corners.

    Attributes:
        window_s: length of the window test's centred window, s.
        p_false: per-window false-alarm probability under rest of the window test (its threshold).
        p_seed: stricter probability: a candidate must reach ``T < chi2.isf(p_seed)`` somewhere.
        ref_window_s: window of the reference test's mean ``Fbar2``, s (0 disables the test).
        p_ref: false-alarm probability of the reference test per sample.
        ref_span_s: span of the local reference ``F_ref`` (rest samples around the short window), s.
        ref_passes: re-estimate passes of the reference test (after its first, median pass).
        p_confirm: a motion between rests must reach ``chi2.isf(p_confirm)`` (window or reference
            test) somewhere, else it is a false alarm and turned back to rest.
        p_velocity: false-alarm probability of the velocity check between rests (0 disables).
        attitude_sigma: gyro-integration attitude error over one move assumed by that check, rad.
        accel_bias_max: largest accelerometer bias that may turn with the phone, m/s^2.
        ref_samples: samples at each end of a rest used as its reference in the velocity check.
        refine_s: change-point search reaches this far into the rest, s (0: no refinement).
        refine_out_s: ... and this far into the motion, s.
        refine_ref_s: span of rest beyond the search giving the change-point fit's reference, s.
        refine_max_shift_s: a refined boundary moving farther than this is not trusted (kept), s.
        refine_passes: refinement passes (each re-centred on the previous result).
        refine_hold_s: the fitted ramp rises for this long, then holds (0: pure ramp), s.
        onset_reach_s: the change-point search of a move's onset (:mod:`.onset`; it replaces the
            ramp refinement when > 0) tries this far on each side of a boundary, s.
        onset_tail_s: ... with this much of the move after its last candidate, s.
        onset_core_s: rest samples next to the window giving its reference (and the tremor's
            whitening filter), at most, s.
        onset_degree: degree ``M`` of the onset polynomial.
        onset_p: false-alarm probability of the onset test at one candidate (its threshold).
        onset_max_shift_s: a refined boundary moves at most this far, s.
        onset_move_p: ... and only where it fits better than where it was at this probability.
        onset_walk_s: a boundary found on the low-passed data moves at most this far, s.
        onset_walk_p: ... to an onset significant at this false-alarm probability.
        onset_walk_back_s: ... starting this far inside the rest (a coarse boundary may be late), s.
        onset_walk_tail_s: ... looking with this much of the move after the last candidate, s.
        onset_ar_order: order of the tremor's AR model (the whitening of a trembling rest).
        min_rest_s: shorter rests are dropped, s.
        noise_scale: multiplies both noise sigmas (>1 tolerates micro-motion of real rests).
        quiet_window_s: window of the noise estimate from data, s.
        quiet_quantile: quantile of window variances taken as the rest noise.
        tremor_smooth_s: sigma of the Gaussian smoothing under which a hand-held phone is still
            (its tremor is at 5-10 Hz), s; rests are also sought there (:mod:`.handheld`); 0: not.
        gyro_bias_wander: how far (1-sigma, rad/s) the gyro bias wanders between the rests of one
            recording (bias instability, temperature; ~0.01 deg/s for a calibrated phone): the
            low-passed stream's window test allows it on top of its noise (:mod:`.handheld`).
        hand_drift_m: how far (1-sigma per axis, m) a hand holding the phone on a corner wanders
            slowly, below the tremor band, during one rest: motion the accelerometer cannot tell
            from a bias, so a prior (a steadied hand: ~1 mm); it sets how well a hand-held
            rest's mean velocity is known (:meth:`.handheld.Tremor.velocity_reference`).
        hand_drift_s: the time scale of that wander, s: the low-passed stream's rests allow an
            acceleration of ``hand_drift_m (2 pi / hand_drift_s)^2`` (:mod:`.handheld`).
        margin_s: zero-velocity updates are applied only this far (s) inside each rest
            (:func:`.post.trim_rests`; 0: the detector's boundaries, no refinement).
        jolt_max_s: two rests closer than this (s) are one corner with a jolt between them (a
            tap on the screen, a knock on the table): no hand moves a phone between corners so fast.
        refine_edge_s: :func:`.post.refine_rests` cuts at most this much (s) of a rest's edge;
            each edge is compared with the next ``2 refine_edge_s`` of the rest.
        still_evidence_s: a still period this long (s) is a rest even when the velocity check
            drops it, where no rest count can decide (path, polygon).
        slow_move_s: a move between corners longer than this (s) is slow (notice ``slow-move``:
            its error grows as T^1.5).
        low_confidence: rests whose detector confidence is below this get a notice.
        impact_g: a specific force this far (g0) above 1 g0 is an impact, not a hand's move or tremor.
        free_fall_g: a specific force below this (g0) for ``free_fall_s`` is the phone falling.
        free_fall_s: shortest free fall taken for a drop, s (a 10 mm drop falls 45 ms).
        impact_gap_s: impact samples closer than this (s) are one impact.
        clip_min_g: an axis is only called clipped when its largest ``|f|`` is at least this (g0):
            phones' ranges are 2-16 g.
        impact_merge_s: two rests of one corner may be this far apart (s) when an impact lies
            between them (lifted and dropped, or bounced).
        settle_g: after an impact the phone has settled at the first of ``settle_samples``
            samples in a row whose ``|f|`` is within this (g0) of 1 g0.
        settle_samples: consecutive settled samples that end an impact.
        impact_reach_s: a rest whose start is within this (s) of where an impact settled starts
            there (the detector's windows see the impact for half their length).
        settle_ref_s: the rest after an impact gives its specific force over this long (s): the
            impulse's reference (:func:`.impacts.impulse_direction`).
        tremor_variance_ratio: high-passed accelerometer variance above this many times the
            sensor's noise: the phone trembles (a hand-held rest).
        tremor_present_ratio: ... above this many times: something moves the phone above the
            tremor band's edge, so a rest of the low-passed data the full-rate detector missed is
            taken (a gentle hand).
        tremor_band_hz: (lo, hi) the band a hand's tremor lies in, Hz (physiological 4-12 Hz,
            with margin).
        tremor_band_contrast: a rest's high band shows tremor when its power per hertz in the
            band is this many times that above it (white noise: ~1).
        tremor_band_ratio: a data noise estimate over this many times its low-passed band's is
            tremor, not sensor noise.
        tremor_edge_s: inner edges of a rest found on the low-passed data are pulled in by this, s.
        tremor_p_seed: a rest of the low-passed stream must somewhere reach
            ``T < chi2.isf(tremor_p_seed)`` (its windows have few degrees of freedom).
        tremor_step_s: the low-passed stream is decimated to this step, s.
        noise_tolerance: a profile's noise density is raised to the data's only where the data's
            is more than this many times higher (:func:`.noise.adapt_profile`).
        onset_null_factor: a walked boundary's onset must beat this many times the largest
            statistic of windows further inside the same rest.
    """

    window_s: float = 0.1
    p_false: float = 1e-4
    p_seed: float = 0.5
    ref_window_s: float = 0.25
    p_ref: float = 1e-4
    ref_span_s: float = 2.0
    ref_passes: int = 4
    p_confirm: float = 1e-9
    p_velocity: float = 1e-6
    attitude_sigma: float = 3e-4
    accel_bias_max: float = 0.3
    ref_samples: int = 50
    refine_s: float = 0.15
    refine_out_s: float = 0.15
    refine_ref_s: float = 0.5
    refine_max_shift_s: float = 0.08
    refine_passes: int = 1
    refine_hold_s: float = 0.1
    onset_reach_s: float = 0.15
    onset_tail_s: float = 0.05
    onset_core_s: float = 1.5
    onset_degree: int = 2
    onset_p: float = 1e-4
    onset_max_shift_s: float = 0.1
    onset_move_p: float = 0.999
    onset_walk_s: float = 1.0
    onset_walk_p: float = 1e-15
    onset_walk_back_s: float = 0.0
    onset_walk_tail_s: float = 0.05
    onset_ar_order: int = 20
    min_rest_s: float = 0.4
    noise_scale: float = 1.0
    quiet_window_s: float = 0.5
    quiet_quantile: float = 0.1
    tremor_smooth_s: float = 0.12
    gyro_bias_wander: float = 3.0e-4
    hand_drift_m: float = 1.0e-3
    hand_drift_s: float = 2.0
    margin_s: float = 0.1
    jolt_max_s: float = 0.35
    refine_edge_s: float = 1.0
    still_evidence_s: float = 1.0
    slow_move_s: float = 3.0
    low_confidence: float = 0.5
    impact_g: float = 2.0
    free_fall_g: float = 0.3
    free_fall_s: float = 0.02
    impact_gap_s: float = 0.05
    clip_min_g: float = 1.5
    impact_merge_s: float = 1.0
    settle_g: float = 0.3
    settle_samples: int = 3
    impact_reach_s: float = 0.4
    settle_ref_s: float = 0.2
    tremor_variance_ratio: float = 4.0
    tremor_present_ratio: float = 1.3
    tremor_band_hz: tuple = (2.0, 15.0)
    tremor_band_contrast: float = 3.0
    tremor_band_ratio: float = 3.0
    tremor_edge_s: float = 0.0
    tremor_p_seed: float = 0.5
    tremor_step_s: float = 0.25
    noise_tolerance: float = 1.3
    onset_null_factor: float = 3.0

    def __post_init__(self):
        if not (np.isfinite(self.gyro_bias_wander) and self.gyro_bias_wander >= 0):
            raise ValueError(f"RestConfig.gyro_bias_wander: a rate >= 0 rad/s, got {self.gyro_bias_wander!r}")
        if not (np.isfinite(self.hand_drift_s) and self.hand_drift_s > 0):
            raise ValueError(f"RestConfig.hand_drift_s: a duration > 0 s, got {self.hand_drift_s!r}")
        for name in ("onset_reach_s", "onset_tail_s", "onset_core_s", "onset_max_shift_s", "onset_walk_s",
                     "onset_walk_back_s", "onset_walk_tail_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"RestConfig.{name}: a duration >= 0 s, got {v!r}")
        if self.onset_reach_s > 0 and not (self.onset_tail_s > 0 and self.onset_core_s > 0):
            raise ValueError("RestConfig: onset_tail_s and onset_core_s must be > 0 s when onset_reach_s is")
        if int(self.onset_degree) < 1 or int(self.onset_ar_order) < 0:
            raise ValueError(f"RestConfig: onset_degree >= 1 and onset_ar_order >= 0, got "
                             f"{self.onset_degree!r}, {self.onset_ar_order!r}")
        for name in ("margin_s", "refine_edge_s", "still_evidence_s", "slow_move_s", "free_fall_s", "impact_gap_s",
                     "impact_merge_s", "impact_reach_s", "settle_ref_s", "tremor_edge_s", "jolt_max_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0) and not (name == "still_evidence_s" and v == np.inf):
                raise ValueError(f"RestConfig.{name}: a duration >= 0 s, got {v!r}")
        for name in ("impact_g", "free_fall_g", "clip_min_g", "settle_g", "tremor_variance_ratio",
                     "tremor_present_ratio", "tremor_band_contrast", "tremor_band_ratio", "noise_tolerance",
                     "onset_null_factor", "tremor_step_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"RestConfig.{name}: a number > 0, got {v!r}")
        if int(self.settle_samples) < 1:
            raise ValueError(f"RestConfig.settle_samples: >= 1, got {self.settle_samples!r}")
        lo, hi = self.tremor_band_hz
        if not 0 < lo < hi:
            raise ValueError(f"RestConfig.tremor_band_hz: (lo, hi) Hz with 0 < lo < hi, got {self.tremor_band_hz!r}")
        if not 0 <= self.low_confidence <= 1 or not 0 < self.tremor_p_seed < 1:
            raise ValueError(f"RestConfig: low_confidence in [0, 1] and tremor_p_seed in (0, 1), got "
                             f"{self.low_confidence!r}, {self.tremor_p_seed!r}")
        for name in ("onset_p", "onset_walk_p", "onset_move_p"):
            if not 0 < getattr(self, name) < 1:
                raise ValueError(f"RestConfig.{name}: a probability in (0, 1), got {getattr(self, name)!r}")

    @classmethod
    def phone(cls, **kw) -> "RestConfig":
        """Defaults for a hand-held phone resting on the corners of an object.

        Args:
            **kw: fields to override.
        """
        return cls(**kw)

    @classmethod
    def foot(cls, **kw) -> "RestConfig":
        """Short stance phases (0.1-0.5 s) of a foot-mounted IMU while walking.

        Args:
            **kw: fields to override.
        """
        base = dict(window_s=0.03, p_false=1e-3, p_seed=0.5, ref_window_s=0.0, p_velocity=0.0,
                    min_rest_s=0.04, refine_s=0.03, refine_out_s=0.03, refine_ref_s=0.02,
                    refine_max_shift_s=0.03, quiet_window_s=0.1, quiet_quantile=0.1, tremor_smooth_s=0.0,
                    onset_reach_s=0.0)
        base.update(kw)
        return cls(**base)


@dataclass(frozen=True)
class Rest:
    """One detected rest: samples ``imu.t[i_start:i_end]`` (``i_end`` exclusive).

    ``confidence`` in [0, 1] is ``Phi(z_thr - zbar)``: ``zbar`` is the mean over the rest of the
    Wilson-Hilferty normal scores ``z_k`` of the window statistic ``T_k`` (``z_k ~ N(0, 1)`` under
    rest) and ``z_thr`` the normal score of ``p_false``. A clean rest scores ~1 (``zbar ~ 0`` vs
    ``z_thr = 3.7``), a rest whose windows sit at the detection threshold 0.5.

    Attributes:
        t_start: time of the rest's first sample, s (the recording's clock).
        t_end: time of the rest's last sample, s.
        i_start: index of the first sample.
        i_end: index one past the last sample.
        confidence: in [0, 1], as above.
    """

    t_start: float
    t_end: float
    i_start: int
    i_end: int
    confidence: float

    @property
    def duration(self) -> float:
        return self.t_end - self.t_start
