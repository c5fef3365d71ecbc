"""Per-sample noise sigmas of the rest tests: from a sensor profile, or from the quietest data windows."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..data import ImuData, Notice
from ..quantiles import chi2_ppf
from ..units import UG
from ._windows import _samples
from .config import RestConfig

#: Plausibility caps for noise estimated from the data (per sqrt(Hz)): above these the quiet
#: windows are not at rest (a phone that never rests), and the caps are used instead.
MAX_ACCEL_DENSITY = 2e-3 * 9.81  # 2 mg/sqrt(Hz)
MAX_GYRO_DENSITY = np.deg2rad(0.1)  # 0.1 deg/s/sqrt(Hz)


@dataclass(frozen=True)
class NoiseLevels:
    """Per-sample noise sigmas of the rest tests, the gyro bias, and where they came from.

    Attributes:
        sigma_accel: accelerometer white-equivalent per-sample sigma, m/s^2.
        sigma_gyro: gyroscope white-equivalent per-sample sigma, rad/s.
        gyro_bias: (3,) gyro bias, rad/s (median of the quiet windows' means, or the mean gyro
            over the rest candidates once the detector has run).
        source: ``'profile'`` or ``'data'``.
        warnings: human-readable problems of a data estimate (e.g. implausibly high noise).
    """

    sigma_accel: float
    sigma_gyro: float
    gyro_bias: np.ndarray
    source: str
    warnings: tuple = ()


def _window_var(x: np.ndarray, w: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-window (non-overlapping, ``w`` samples) pooled variance over the 3 axes, window means,
    and lag-1 autocorrelation."""
    m = x.shape[0] // w
    xb = x[: m * w].reshape(m, w, 3)
    mean = xb.mean(axis=1)
    d = xb - mean[:, None, :]
    ss = (d**2).sum(axis=(1, 2))
    var = ss / (3 * (w - 1))
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = (d[:, 1:] * d[:, :-1]).sum(axis=(1, 2)) / ss
    return var, mean, rho


def _median_or_zero(x: np.ndarray) -> float:
    """Median of the finite values (a lag correlation of noise-free windows is undefined), else 0."""
    x = x[np.isfinite(x)]
    return float(np.median(x)) if x.size else 0.0


def _quiet_windows(imu: ImuData, cfg: RestConfig):
    """Window variances, lag-1 correlations, window length and the quiet-window gyro bias."""
    fs = imu.rate_hz
    w = min(_samples(cfg.quiet_window_s, fs, 3), max(len(imu) // 4, 3))
    if len(imu) < 2 * w:
        w = max(2, len(imu) // 2)
    va, _, ra = _window_var(imu.accel, w)
    vg, mg, rg = _window_var(imu.gyro, w)
    q = cfg.quiet_quantile
    quiet = (va <= np.quantile(va, min(1.0, 2 * q))) & (vg <= np.quantile(vg, min(1.0, 2 * q)))
    if not quiet.any():
        quiet = vg <= np.quantile(vg, min(1.0, 2 * q))
    bias = np.median(mg[quiet], axis=0)
    return va, ra, vg, rg, w, quiet, bias


def noise_from_data(imu: ImuData, config: RestConfig | None = None) -> NoiseLevels:
    """White-equivalent per-sample sigmas from the quietest windows of ``imu`` (``noise_scale`` not applied).

    ``s^2 = Q_q(var_win) / (chi2.ppf(q, nu)/nu)``, ``nu = 3(w-1)``, over non-overlapping windows
    of ``quiet_window_s``, times ``1 + 2 rho_1`` (lag-1 autocorrelation of the quiet windows:
    resampled streams are low-passed, their window means vary like white noise of that level).
    Above :data:`MAX_ACCEL_DENSITY` / :data:`MAX_GYRO_DENSITY` the caps are used and a warning added.

    Args:
        imu: the recording.
        config: rest configuration (``quiet_window_s``, ``quiet_quantile``); defaults if None.
    """
    cfg = config or RestConfig()
    fs = imu.rate_hz
    va, ra, vg, rg, w, quiet, bias = _quiet_windows(imu, cfg)
    nu = 3 * (w - 1)
    q = cfg.quiet_quantile
    corr = chi2_ppf(q, nu) / nu
    warnings: list[str] = []
    # resampled (interpolated) streams are low-passed: lower per-sample variance, correlated
    # neighbours, same low-frequency density; (1 + 2 rho_1) restores the white-equivalent level
    ka = 1.0 + 2.0 * max(0.0, _median_or_zero(ra[quiet]) + 1.0 / w)
    kg = 1.0 + 2.0 * max(0.0, _median_or_zero(rg[quiet]) + 1.0 / w)
    sa2 = np.quantile(va, q) / corr * ka
    sg2 = np.quantile(vg, q) / corr * kg
    cap_a, cap_g = MAX_ACCEL_DENSITY**2 * fs, MAX_GYRO_DENSITY**2 * fs
    if sa2 > cap_a or sg2 > cap_g:
        warnings.append(
            "noise estimated from the quietest windows is implausibly high for a resting sensor "
            f"(accel {np.sqrt(sa2 / fs) / UG:.0f} ug/sqrt(Hz), gyro "
            f"{np.rad2deg(np.sqrt(sg2 / fs)):.3f} deg/s/sqrt(Hz)): the sensor may never rest"
        )
        sa2, sg2 = min(sa2, cap_a), min(sg2, cap_g)
    tiny = 1e-12
    sa2, sg2 = max(sa2, tiny), max(sg2, tiny)
    return NoiseLevels(float(np.sqrt(sa2)), float(np.sqrt(sg2)), bias, "data", tuple(warnings))


def noise_from_profile(profile, rate_hz: float, gyro_bias: np.ndarray) -> NoiseLevels:
    """Per-sample sigmas a :class:`~phonenav.imu.SensorProfile` implies: ``s^2 = N^2 fs + LSB^2/12``.

    Args:
        profile: the sensor profile (white-noise densities and resolutions, SI).
        rate_hz: sample rate ``fs``, Hz.
        gyro_bias: (3,) gyro bias to carry, rad/s.
    """
    sa2 = profile.accel_noise_density**2 * rate_hz + profile.accel_resolution**2 / 12.0
    sg2 = profile.gyro_noise_density**2 * rate_hz + profile.gyro_resolution**2 / 12.0
    return NoiseLevels(float(np.sqrt(sa2)), float(np.sqrt(sg2)), np.asarray(gyro_bias, float), "profile")


def scaled(noise: NoiseLevels, factor: float) -> NoiseLevels:
    """``noise`` with both sigmas multiplied by ``factor`` (RestConfig.noise_scale).

    Args:
        noise: the levels to scale.
        factor: dimensionless multiplier.
    """
    if factor == 1.0:
        return noise
    return replace(noise, sigma_accel=noise.sigma_accel * factor, sigma_gyro=noise.sigma_gyro * factor)


def estimate_noise(imu: ImuData, config: RestConfig | None = None, profile=None) -> NoiseLevels:
    """Per-sample noise sigmas (from ``profile`` if given, else from the quietest data windows) and gyro bias.

    See :func:`noise_from_data` and :func:`noise_from_profile`. The gyro bias is the median of
    the gyro window means over the windows quiet in both sensors (both variances below their
    ``2q`` quantile). Both sigmas are multiplied by ``config.noise_scale``.

    Args:
        imu: the recording.
        config: rest configuration; defaults if None.
        profile: a :class:`~phonenav.imu.SensorProfile`, or None to estimate from the data.
    """
    cfg = config or RestConfig()
    if profile is not None:
        bias = _quiet_windows(imu, cfg)[-1]
        noise = noise_from_profile(profile, imu.rate_hz, bias)
    else:
        noise = noise_from_data(imu, cfg)
    return scaled(noise, cfg.noise_scale)


def adapt_profile(profile, data: NoiseLevels, rate_hz: float, tolerance: float = RestConfig.noise_tolerance):
    """The profile, with its white-noise densities raised to the recording's where it is noisier.

    A profile that claims less noise than the phone has would make the rest detector find no rest
    and the filter report sigmas that are too small. Per sensor, the per-sample sigma ``s`` of the
    quietest windows (``data``, white-equivalent) is compared with the profile's
    ``sqrt(N^2 fs + LSB^2/12)``; above ``tolerance`` times it, the density becomes
    ``N = sqrt((s^2 - LSB^2/12) / fs)``.

    Args:
        profile: the sensor profile.
        data: :func:`noise_from_data` of the recording.
        rate_hz: sample rate ``fs``, Hz.
        tolerance: ratio of data to profile sigma tolerated before adapting.

    Returns:
        ``(profile, notices)``: the (possibly) adapted profile and one Notice ``noise-above-profile``
        per adapted sensor.
    """
    model = noise_from_profile(profile, rate_hz, data.gyro_bias)
    changes, notices = {}, []
    for which, s_data, s_model in (("accel", data.sigma_accel, model.sigma_accel),
                                   ("gyro", data.sigma_gyro, model.sigma_gyro)):
        if s_model <= 0.0:  # a noise-free profile is taken at its word
            continue
        ratio = s_data / s_model
        if ratio > tolerance:
            lsb = getattr(profile, f"{which}_resolution")
            changes[f"{which}_noise_density"] = float(np.sqrt(max(s_data**2 - lsb**2 / 12.0, 0.0) / rate_hz))
            label = "accelerometer" if which == "accel" else "gyroscope"
            notices.append(Notice(
                "noise-above-profile",
                f"the {label} is {ratio:.1f} times noisier than the profile '{profile.name}' says: "
                "its noise density is taken from the recording's rests (characterise the phone "
                "and pass --profile for the rest of its error model)"))
    if not changes:
        return profile, notices
    sources = dict(getattr(profile, "sources", {}) or {})
    sources.update({k: "measured in the recording's rests" for k in changes})
    return replace(profile, sources=sources, **changes), notices
