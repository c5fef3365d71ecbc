"""Bias against temperature: least squares per axis on window means, autocorrelation-corrected sigma."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..data import ImuData, RecordingError

# ------------------------------------------------------------------------------ temperature


@dataclass
class TemperatureFit:
    """Bias against temperature, per axis: ``y = c0 + c1 (T - T_mean)``, from window means.
    ``coeff``/``sigma`` are (3,) for accel [(m/s^2)/K] and gyro [(rad/s)/K]; the sigma is inflated
    for residual autocorrelation (effective ``n = n (1 - rho)/(1 + rho)``); significant = |t| > 3.

    Attributes:
        window_s: window of the means, s.
        t_range_c: (min, max) temperature, degC.
        accel_coeff, accel_sigma: (3,) slope and 1-sigma, (m/s^2)/K.
        gyro_coeff, gyro_sigma: (3,) slope and 1-sigma, (rad/s)/K.
        messages: plain-language notes.
    """

    window_s: float
    t_range_c: tuple
    accel_coeff: np.ndarray
    accel_sigma: np.ndarray
    gyro_coeff: np.ndarray
    gyro_sigma: np.ndarray
    messages: list = field(default_factory=list)

    @property
    def accel_significant(self) -> np.ndarray:
        return np.abs(self.accel_coeff) > 3 * self.accel_sigma

    @property
    def gyro_significant(self) -> np.ndarray:
        return np.abs(self.gyro_coeff) > 3 * self.gyro_sigma

    def to_json_dict(self) -> dict:
        return {
            "window_s": self.window_s,
            "range_c": list(self.t_range_c),
            "accel_coeff_mps2_per_k": self.accel_coeff.tolist(),
            "accel_coeff_sigma_mps2_per_k": self.accel_sigma.tolist(),
            "accel_significant": self.accel_significant.tolist(),
            "gyro_coeff_radps_per_k": self.gyro_coeff.tolist(),
            "gyro_coeff_sigma_radps_per_k": self.gyro_sigma.tolist(),
            "gyro_significant": self.gyro_significant.tolist(),
            "messages": list(self.messages),
        }


def _regress(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """OLS slope of y on x with its sigma corrected for lag-1 autocorrelation of the residuals."""
    xc = x - x.mean()
    sxx = float(xc @ xc)
    b = float(xc @ (y - y.mean()) / sxx)
    r = y - y.mean() - b * xc
    n = len(x)
    s2 = float(r @ r) / max(n - 2, 1)
    rho = float(np.clip((r[1:] @ r[:-1]) / max(r @ r, 1e-300), 0.0, 0.95)) if n > 3 else 0.0
    infl = (1 + rho) / (1 - rho)
    return b, math.sqrt(s2 / sxx * infl)


def temperature_regression(imu: ImuData, window_s: float | None = None) -> TemperatureFit | None:
    """Regress the window-mean bias of each axis on the window-mean temperature (None without a
    temperature channel). Window: ``max(10 s, T/100)``. A temperature that moves with time cannot
    be told apart from a slow drift; a message says so when |corr(T, t)| > 0.9.

    Args:
        imu: the record (with a temperature channel).
        window_s: window of the means, s (default max(10 s, T/100)).
    """
    if imu.temperature is None:
        return None
    if window_s is None:
        window_s = max(10.0, imu.duration / 100.0)
    L = max(2, int(round(window_s * imu.rate_hz)))
    W = len(imu) // L
    msgs: list[str] = []
    if W < 5:
        raise RecordingError(imu.source, f"record too short for a temperature regression ({W} windows of {window_s:.0f} s, need 5)")
    sl = slice(0, W * L)
    temp = imu.temperature[sl].reshape(W, L).mean(axis=1)
    tt = imu.t[sl].reshape(W, L).mean(axis=1)
    a = imu.accel[sl].reshape(W, L, 3).mean(axis=1)
    w = imu.gyro[sl].reshape(W, L, 3).mean(axis=1)
    span = float(temp.max() - temp.min())
    rng = (float(imu.temperature.min()), float(imu.temperature.max()))
    if span < 0.5:
        msgs.append(f"temperature barely changed ({span:.2f} K): coefficients are not determined")
        nan = np.full(3, np.nan)
        return TemperatureFit(window_s, rng, nan, nan, nan.copy(), nan.copy(), msgs)
    if abs(np.corrcoef(temp, tt)[0, 1]) > 0.9:
        msgs.append("temperature changed steadily with time: a temperature effect cannot be told apart from a slow drift")
    ac, asg = np.array([_regress(temp, a[:, k]) for k in range(3)]).T
    gc, gsg = np.array([_regress(temp, w[:, k]) for k in range(3)]).T
    return TemperatureFit(window_s, rng, ac, asg, gc, gsg, msgs)
