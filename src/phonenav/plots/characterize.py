"""Figures for sensor characterisation: Allan deviation with fitted asymptotes and confidence
bands, spectral density, histograms, integrated spread against the random-walk law, bias vs
temperature. Each function takes data (and a :class:`~phonenav.characterize.Characterization`),
returns the figure (:func:`phonenav.io.figures.save_figures` writes them)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from scipy import signal

from ..characterize import AXES, BI_FACTOR, Characterization, model_adev, predicted_spread

COLORS = ("tab:red", "tab:green", "tab:blue")
_SENSORS = (("accel", "accelerometer", "m/s$^2$"), ("gyro", "gyroscope", "rad/s"))


def plot_allan(char: Characterization):
    """Overlapping Allan deviation per axis with 68 % bands, the -1/2 white line (N at 1 s),
    the bias-instability floor 0.664 B, the +1/2 rate-random-walk line and the white + GM fit;
    where spikes, steps or bumps were left out, the curves of the record as it is (thin, dashed).

    Args:
        char: its :class:`phonenav.characterize.Characterization` (the fitted noise model).

    Returns:
        The matplotlib figure.
    """
    fig, axs = plt.subplots(1, 2, figsize=(13, 5))
    for ax, (key, title, unit) in zip(axs, _SENSORS):
        s = getattr(char, key)
        for k, (al, f) in enumerate(zip(s.allan, s.fits)):
            c = COLORS[k]
            ax.loglog(al.tau, al.adev, "o-", color=c, ms=3, label=f"{AXES[k]}")
            ax.fill_between(al.tau, al.lo, al.hi, color=c, alpha=0.15)
            tt = np.geomspace(al.tau[0], al.tau[-1], 200)
            tw = tt[tt <= 30 * f.white_taus[1]]
            ax.loglog(tw, f.white / np.sqrt(tw), ":", color=c, lw=1)
            ax.axhline(BI_FACTOR * f.bias_instability, color=c, ls="--", lw=0.8)
            if f.rrw is not None:
                tr = tt[tt >= f.rrw_taus[0] / 10]
                ax.loglog(tr, f.rrw * np.sqrt(tr / 3), "-.", color=c, lw=1)
            if f.gm_sigma is not None:
                ax.loglog(tt, model_adev(tt, f.white, f.gm_sigma, f.gm_tau), "-", color=c, lw=0.6, alpha=0.6)
            if char.before_cleaning is not None:
                raw = char.before_cleaning[key].allan[k]
                ax.loglog(raw.tau, raw.adev, "--", color=c, lw=0.7, alpha=0.7,
                          label=f"{AXES[k]} as recorded (spikes, steps left in)")
        ax.set_xlabel(r"averaging time $\tau$ (s)")
        ax.set_ylabel(f"Allan deviation ({unit})")
        ax.set_title(f"{title}: Allan deviation\n(dotted N/$\\sqrt{{\\tau}}$, dashed 0.664 B, dash-dot K$\\sqrt{{\\tau/3}}$, thin: white+GM fit)", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.suptitle(f"Static record, {char.duration_s:.0f} s at {char.rate_hz:.0f} Hz")
    return fig


def plot_psd(imu, char: Characterization):
    """Amplitude spectral density per axis (Welch, two-sided level so white noise reads N),
    with the fitted white-noise density as a horizontal line.

    Args:
        imu: the resting recording (:class:`phonenav.data.ImuData`, SI: m/s^2, rad/s).
        char: its :class:`phonenav.characterize.Characterization` (the fitted noise model).

    Returns:
        The matplotlib figure.
    """
    fs = imu.rate_hz
    nper = int(min(len(imu), max(256, 2 ** int(np.log2(fs * 100)))))
    fig, axs = plt.subplots(1, 2, figsize=(13, 5))
    for ax, (key, title, unit) in zip(axs, _SENSORS):
        y = getattr(imu, key)
        fits = getattr(char, key).fits
        f, P = signal.welch(y - y.mean(axis=0), fs=fs, nperseg=nper, axis=0)
        for k in range(3):
            ax.loglog(f[1:], np.sqrt(P[1:, k] / 2), color=COLORS[k], lw=0.7, label=AXES[k])
            ax.axhline(fits[k].white, color=COLORS[k], ls="--", lw=0.8)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel(f"amplitude spectral density ({unit}/$\\sqrt{{Hz}}$)")
        ax.set_title(f"{title}: spectral density (dashed: fitted white noise N)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    return fig


def _bins(x: np.ndarray, mean: float, n: int = 80):
    """80 bins, or one bin per level when the data are quantised (so the histogram does not alias)."""
    levels = np.unique(x[:: max(1, len(x) // 100000)])
    if 2 < len(levels) <= 200:
        q = np.min(np.diff(levels))
        edges = np.arange(levels[0] - q / 2, levels[-1] + q, q)
        return edges - mean
    return n


def plot_histograms(imu, char: Characterization):
    """Histograms of each axis about its mean, with the Gaussian of the same std.

    Args:
        imu: the resting recording (:class:`phonenav.data.ImuData`, SI: m/s^2, rad/s).
        char: its :class:`phonenav.characterize.Characterization` (the fitted noise model).

    Returns:
        The matplotlib figure.
    """
    fig, axs = plt.subplots(2, 3, figsize=(13, 6.5))
    for row, (key, title, unit) in enumerate(_SENSORS):
        y = getattr(imu, key)
        s = getattr(char, key)
        for k in range(3):
            ax = axs[row, k]
            d = y[:, k] - s.mean[k]
            ax.hist(d, bins=_bins(y[:, k], s.mean[k]), density=True, color=COLORS[k], alpha=0.6)
            ax.locator_params(axis="x", nbins=5)
            xx = np.linspace(d.min(), d.max(), 200)
            sd = s.std[k]
            ax.plot(xx, np.exp(-0.5 * (xx / sd) ** 2) / (sd * np.sqrt(2 * np.pi)), "k-", lw=1)
            ax.set_title(f"{title} {AXES[k]}: std {sd:.3g} {unit.replace('$', '')}", fontsize=9)
            ax.set_xlabel(f"deviation from mean ({unit})")
            ax.set_ylabel("density (1/unit)")
    fig.tight_layout()
    return fig


def plot_integrated_spread(spread: dict, char: Characterization):
    """The seed's experiment: spread (std over windows) of the integrated resting signal, velocity
    from the accelerometer and angle from the gyro, against the random-walk law N sqrt(t) (dotted)
    and the full fitted model with the bias instability (solid).

    Args:
        spread: :func:`phonenav.characterize.integrated_spread` output: ``t`` (M,) s and the
            (M, 3) velocity (m/s) and angle (rad) spreads.
        char: its :class:`phonenav.characterize.Characterization` (the fitted noise model).

    Returns:
        The matplotlib figure.
    """
    t = spread["t"]
    fig, axs = plt.subplots(1, 2, figsize=(13, 5))
    for ax, key, s, lab, unit in (
        (axs[0], "vel_spread", char.accel, "velocity", "m/s"),
        (axs[1], "ang_spread", char.gyro, "angle", "rad"),
    ):
        for k in range(3):
            ax.loglog(t, spread[key][:, k], "o", ms=3, color=COLORS[k], label=f"{AXES[k]} measured")
            f = s.fits[k]
            ax.loglog(t, f.white * np.sqrt(t), ":", color=COLORS[k], lw=1, label=f"{AXES[k]} N$\\sqrt{{t}}$ (white)")
            if f.gm_sigma is not None:
                full = predicted_spread(t, f.white, f.gm_sigma, f.gm_tau, f.rrw_model or 0.0)
                ax.loglog(t, full, "-", color=COLORS[k], lw=1, label=f"{AXES[k]} white + bias model")
        ax.set_xlabel("integration time t (s)")
        ax.set_ylabel(f"spread of integrated {lab} ({unit})")
        ax.set_title(f"{lab} from the resting signal: {spread['n_windows']} windows of {spread['window_s']:g} s")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    return fig


def plot_temperature(imu, char: Characterization):
    """Window-mean bias against temperature per axis with the fitted line (None without a
    temperature channel).

    Args:
        imu: the resting recording (:class:`phonenav.data.ImuData`, SI: m/s^2, rad/s).
        char: its :class:`phonenav.characterize.Characterization` (the fitted noise model).

    Returns:
        The matplotlib figure, or None when ``imu`` has no temperature.
    """
    tf = char.temperature
    if tf is None or imu.temperature is None:
        return None
    L = max(2, int(round(tf.window_s * imu.rate_hz)))
    W = len(imu) // L
    temp = imu.temperature[: W * L].reshape(W, L).mean(axis=1)
    fig, axs = plt.subplots(2, 3, figsize=(13, 6.5))
    for row, (key, title, unit) in enumerate(_SENSORS):
        y = getattr(imu, key)[: W * L].reshape(W, L, 3).mean(axis=1)
        coef, sig = getattr(tf, f"{key}_coeff"), getattr(tf, f"{key}_sigma")
        for k in range(3):
            ax = axs[row, k]
            ax.plot(temp, y[:, k], ".", color=COLORS[k], ms=3)
            if np.isfinite(coef[k]):
                tt = np.linspace(temp.min(), temp.max(), 2)
                ax.plot(tt, y[:, k].mean() + coef[k] * (tt - temp.mean()), "k-", lw=1)
            ax.set_title(f"{title} {AXES[k]}: {coef[k]:.3g} $\\pm$ {sig[k]:.2g} ({unit})/K", fontsize=9)
            ax.set_xlabel("temperature (deg C)")
            ax.set_ylabel(f"mean over {tf.window_s:.0f} s ({unit})")
    fig.tight_layout()
    return fig


def figures(imu, char: Characterization, spread: dict | None) -> dict:
    """Every figure by its file name (``allan.png``, ``psd.png``, ``histograms.png``,
    ``integrated_spread.png`` when ``spread`` is given, ``temperature.png``).

    Args:
        imu: the resting recording (:class:`phonenav.data.ImuData`, SI: m/s^2, rad/s); best the
            record analysed, ``char.analysed`` (ends trimmed, spikes replaced).
        char: its :class:`phonenav.characterize.Characterization` (the fitted noise model).
        spread: :func:`phonenav.characterize.integrated_spread` output (None: that figure is skipped).
    """
    out = {"allan.png": plot_allan(char), "psd.png": plot_psd(imu, char),
           "histograms.png": plot_histograms(imu, char)}
    if spread:
        out["integrated_spread.png"] = plot_integrated_spread(spread, char)
    out["temperature.png"] = plot_temperature(imu, char)
    return {k: v for k, v in out.items() if v is not None}
