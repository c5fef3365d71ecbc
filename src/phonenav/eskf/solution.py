"""What :func:`~phonenav.eskf.run_filter` returns: the :class:`Solution` (trajectory, biases, their
sigmas, the corners with their joint covariance, the ZUPT innovations) and its
:class:`FilterDiagnostics` (the run's set-up and noise numbers, its covariances, its timing)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from ..frames import quat_to_dcm
from .state import NX

if TYPE_CHECKING:
    from .config import FilterConfig


@dataclass(frozen=True)
class FilterTiming:
    """Wall-clock and CPU seconds of the forward filter and of the smoother.

    Attributes:
        filter_s: the forward filter's wall-clock time, s.
        smoother_s: the smoother's (and the output's) wall-clock time, s.
        filter_cpu_s: the forward filter's CPU time, s.
        smoother_cpu_s: the smoother's CPU time, s.
    """

    filter_s: float
    smoother_s: float
    filter_cpu_s: float
    smoother_cpu_s: float


@dataclass(frozen=True)
class FilterDiagnostics:
    """How a :func:`~phonenav.eskf.run_filter` run was set up and how it went.

    Attributes:
        config: the :class:`~phonenav.eskf.FilterConfig` used.
        n_epochs: covariance epochs (predictions between updates).
        smoothed: whether the RTS smoother ran.
        sigma_zupt: 1-sigma of a ZUPT on a phone lying still (the configured rest velocity and
            the floor), m/s.
        zupt_sigma_per_rest: (K,) the 1-sigma each rest's ZUPTs used (a hand-held rest's tremor), m/s.
        n_impacts: impacts given a velocity step in the process noise.
        n_bridged: epochs over bridged drop-outs.
        sigma_zaru: 1-sigma of a ZARU (one gyro sample), rad/s.
        q_accel: accelerometer white-noise density, (m/s^2)/sqrt(Hz).
        q_gyro: gyro white-noise density, (rad/s)/sqrt(Hz).
        q_bias_accel: accelerometer bias driving density, m/s^3/sqrt(Hz).
        q_bias_gyro: gyro bias driving density, rad/s^2/sqrt(Hz).
        k_unmodelled: the unmodelled-error density factor (the square root of its variance share).
        P0: (15, 15) initial error-state covariance.
        R0: (3, 3) initial ``R_nb``.
        P_final: (15, 15) the forward filter's covariance at the last epoch.
        attitude_std_frame: the frame of ``std_att`` (``"n"`` or ``"b"``).
        timing: the run's seconds.
        initialised_at_rest: the record starts inside the first rest.
        epoch_P_filter: (E, 15, 15) the forward filter's covariance per epoch, when asked for.
    """

    config: FilterConfig
    n_epochs: int
    smoothed: bool
    sigma_zupt: float
    zupt_sigma_per_rest: np.ndarray
    n_impacts: int
    n_bridged: int
    sigma_zaru: float
    q_accel: float
    q_gyro: float
    q_bias_accel: float
    q_bias_gyro: float
    k_unmodelled: float
    P0: np.ndarray
    R0: np.ndarray
    P_final: np.ndarray
    attitude_std_frame: str
    timing: FilterTiming
    initialised_at_rest: bool
    epoch_P_filter: np.ndarray | None = None

    def as_dict(self) -> dict[str, Any]:
        """The fields by name (``timing`` as a dict; ``epoch_P_filter`` only when stored)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["timing"] = dataclasses.asdict(self.timing)
        if self.epoch_P_filter is None:
            del d["epoch_P_filter"]
        return d


@dataclass
class Solution:
    """Filter + smoother output. Arrays are per sample (N) unless said otherwise.

    ``p, v, q, ba, bg`` are smoothed (the forward filter's when ``smooth=False``).

    Attributes:
        t: (N,) time, s.
        p: (N,3) position in n, m.
        v: (N,3) velocity in n, m/s.
        q: (N,4) ``R_nb`` quaternions ``[x, y, z, w]``.
        ba: (N,3) accelerometer bias estimate, m/s^2.
        bg: (N,3) gyro bias estimate, rad/s.
        std_p, std_v, std_att, std_ba, std_bg: (N,3) their 1-sigma (float32; attitude in the
            filter's attitude frame, rad).
        p_filter, v_filter: (N,3) forward filter's position and velocity.
        rests: (K,2) the rests used, ``[i_start, i_end)``, sorted.
        corner_index: (K,) middle sample of each rest.
        corners: (K,3) positions there, m.
        corner_cov: (3K,3K) their joint covariance, m^2 (None if K > ``max_joint_corners``).
        corner_state_cov: (K,15,15) the full smoothed covariance at the corner epochs (the
            forward filter's when not smoothed).
        corners_filter: (K,3) the forward filter's corners, m.
        corner_cov_filter: (K,3,3) their marginal covariances, m^2.
        zupt_t: (M,) time of each ZUPT epoch, s.
        zupt_innovations: (M,3) ZUPT innovations, m/s.
        zupt_std: (M,3) their predicted 1-sigma, m/s.
        epoch_index: (E,) sample index of each covariance epoch.
        epoch_std_filter: (E,15) forward filter's error-state 1-sigma per epoch.
        epoch_std_smoothed: (E,15) smoothed 1-sigma per epoch (None when not smoothed).
        chain: (K,15,15) smoother gain products between consecutive corners (None when not
            smoothed), see :meth:`rest_cross_cov`.
        diagnostics: how the run was set up and went (:class:`FilterDiagnostics`).
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    q: np.ndarray
    ba: np.ndarray
    bg: np.ndarray
    std_p: np.ndarray
    std_v: np.ndarray
    std_att: np.ndarray
    std_ba: np.ndarray
    std_bg: np.ndarray
    p_filter: np.ndarray
    v_filter: np.ndarray
    rests: np.ndarray
    corner_index: np.ndarray
    corners: np.ndarray
    corner_cov: np.ndarray | None
    corner_state_cov: np.ndarray
    corners_filter: np.ndarray
    corner_cov_filter: np.ndarray  # (K, 3, 3)
    zupt_t: np.ndarray
    zupt_innovations: np.ndarray
    zupt_std: np.ndarray
    epoch_index: np.ndarray
    epoch_std_filter: np.ndarray
    epoch_std_smoothed: np.ndarray | None
    chain: np.ndarray | None = None
    diagnostics: FilterDiagnostics | None = None

    @property
    def meta(self) -> dict[str, Any]:
        """The diagnostics as the dict earlier releases gave (read only; use :attr:`diagnostics`)."""
        return {} if self.diagnostics is None else self.diagnostics.as_dict()

    @property
    def R(self) -> np.ndarray:
        """(N,3,3) ``R_nb``."""
        return quat_to_dcm(self.q)

    def rest_cross_cov(self, i: int, j: int) -> np.ndarray:
        """Smoothed 15x15 ``Cov(dx at rest i, dx at rest j)`` (middle samples), ``Cov(x_i, x_j)``.

        Args:
            i: first rest (index into ``corner_index``).
            j: second rest.
        """
        if self.chain is None:
            raise ValueError("cross-covariances need the smoother (smooth=True)")
        if i == j:
            return self.corner_state_cov[i].copy()
        lo, hi = min(i, j), max(i, j)
        A = np.eye(NX)
        for m in range(lo, hi):
            A = A @ self.chain[m]
        C = A @ self.corner_state_cov[hi]
        return C if i < j else C.T
