"""Realised sensor errors of one simulated run and the random processes they are drawn from.

Static errors (:class:`TrueErrors`, drawn by :func:`draw_errors`) and the two coloured processes
of the bias: a first-order Gauss-Markov process (:func:`gauss_markov`) and a random walk
(:func:`random_walk`). All SI, body axes.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from ..sensors import SensorProfile


# --------------------------------------------------------------------------- realised errors


@dataclass
class TrueErrors:
    """The errors realised in one simulated run (SI units, body axes).

    Static: ``*_bias`` (3,) constant bias (fixed + turn-on draw), ``*_scale`` (3,) scale-factor
    errors ``s``, ``*_misalignment`` (3, 3) ``M`` with zero diagonal, ``*_bias_temp_coeff`` (3,)
    per K, ``*_scale_temp_coeff`` (3,) per K, ``temperature_ref`` degC.
    Dynamic (filled by :func:`simulate_imu`): Gauss-Markov start/end values (3,), the random
    walk's end value (3,) (it starts at 0), stream time stamps, and ``*_bias_series`` (N, 3): the
    total additive bias ``b + k_b dT + b_gm + b_rrw`` interpolated onto the output time base.

    Attributes:
        accel_bias, gyro_bias: (3,) constant bias, fixed part + turn-on draw; m/s^2 and rad/s.
        accel_scale, gyro_scale: (3,) scale-factor errors ``s``, dimensionless (0.01 = 1 %).
        accel_misalignment, gyro_misalignment: (3, 3) misalignment ``M``, zero diagonal, rad.
        accel_bias_temp_coeff, gyro_bias_temp_coeff: (3,) bias change per kelvin, m/s^2/K and
            rad/s/K.
        accel_scale_temp_coeff, gyro_scale_temp_coeff: (3,) scale-factor change per kelvin, 1/K.
        temperature_ref: temperature at which the static errors hold, degC.
        accel_gm_start, accel_gm_end, gyro_gm_start, gyro_gm_end: (3,) Gauss-Markov bias at the
            first and last sample, m/s^2 and rad/s; None until simulated.
        accel_rrw_end, gyro_rrw_end: (3,) rate-random-walk bias at the last sample (it starts at
            0), m/s^2 and rad/s; None until simulated.
        t_accel, t_gyro: (N,) sample times of each sensor stream, s; None until simulated.
        accel_bias_series, gyro_bias_series: (N, 3) total additive bias on the output time base,
            m/s^2 and rad/s; None until simulated.
    """

    accel_bias: np.ndarray
    gyro_bias: np.ndarray
    accel_scale: np.ndarray
    gyro_scale: np.ndarray
    accel_misalignment: np.ndarray
    gyro_misalignment: np.ndarray
    accel_bias_temp_coeff: np.ndarray
    gyro_bias_temp_coeff: np.ndarray
    accel_scale_temp_coeff: np.ndarray
    gyro_scale_temp_coeff: np.ndarray
    temperature_ref: float = 25.0
    accel_gm_start: np.ndarray | None = None
    accel_gm_end: np.ndarray | None = None
    gyro_gm_start: np.ndarray | None = None
    gyro_gm_end: np.ndarray | None = None
    accel_rrw_end: np.ndarray | None = None
    gyro_rrw_end: np.ndarray | None = None
    t_accel: np.ndarray | None = None
    t_gyro: np.ndarray | None = None
    accel_bias_series: np.ndarray | None = None
    gyro_bias_series: np.ndarray | None = None

    def accel_matrix(self, dT: float = 0.0) -> np.ndarray:
        """``I + diag(s + k_s dT) + M`` for the accelerometer at temperature offset ``dT`` (K)."""
        return np.eye(3) + np.diag(self.accel_scale + self.accel_scale_temp_coeff * dT) + self.accel_misalignment

    def gyro_matrix(self, dT: float = 0.0) -> np.ndarray:
        """``I + diag(s + k_s dT) + M`` for the gyro at temperature offset ``dT`` (K)."""
        return np.eye(3) + np.diag(self.gyro_scale + self.gyro_scale_temp_coeff * dT) + self.gyro_misalignment

    def static(self) -> "TrueErrors":
        """Copy holding only the static errors (to simulate the same sensor again via ``errors=``)."""
        keep = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for name in ("accel_gm_start", "accel_gm_end", "gyro_gm_start", "gyro_gm_end", "accel_rrw_end",
                     "gyro_rrw_end", "t_accel", "t_gyro", "accel_bias_series", "gyro_bias_series"):
            keep[name] = None
        return TrueErrors(**keep)

    def to_dict(self) -> dict:
        """JSON-able dict of the static errors and the (3,) end values (not the series or time stamps)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            if f.name in ("t_accel", "t_gyro", "accel_bias_series", "gyro_bias_series"):
                continue
            v = getattr(self, f.name)
            out[f.name] = None if v is None else np.asarray(v, float).tolist()
        return out


def draw_errors(profile: SensorProfile, rng: np.random.Generator) -> TrueErrors:
    """Draw the static errors of one run: turn-on biases ``N(0, sigma^2)`` (+ the fixed bias), scale
    factors, misalignment (6 off-diagonal elements), temperature coefficients, all per axis.

    Unit normals are drawn for every quantity whatever its sigma, so switching a source off does
    not change the others' realisation.

    Args:
        profile: sensor profile giving the per-axis sigmas and the fixed biases (SI).
        rng: random generator; 36 standard normals are drawn from it.

    Returns:
        The static errors; the dynamic fields are None.
    """
    p = profile

    def draw(prefix):
        z = rng.standard_normal(18)
        bias = np.asarray(getattr(p, f"{prefix}_bias_fixed"), float) + getattr(p, f"{prefix}_bias_sigma") * z[0:3]
        scale = getattr(p, f"{prefix}_scale_sigma") * z[3:6]
        M = np.zeros((3, 3))
        M[~np.eye(3, dtype=bool)] = getattr(p, f"{prefix}_misalignment_sigma") * z[6:12]
        kb = getattr(p, f"{prefix}_bias_temp_coeff") * z[12:15]
        ks = getattr(p, f"{prefix}_scale_temp_coeff") * z[15:18]
        return bias, scale, M, kb, ks

    ba, sa, Ma, kba, ksa = draw("accel")
    bg, sg, Mg, kbg, ksg = draw("gyro")
    return TrueErrors(ba, bg, sa, sg, Ma, Mg, kba, kbg, ksa, ksg, float(p.temperature_ref))


# --------------------------------------------------------------------------- processes


@numba.njit(cache=True)
def _ar1(phi, drive, x0):
    n = drive.shape[0] + 1
    m = x0.shape[0]
    out = np.empty((n, m))
    for j in range(m):
        out[0, j] = x0[j]
    for k in range(n - 1):
        for j in range(m):
            out[k + 1, j] = phi[k] * out[k, j] + drive[k, j]
    return out


def gauss_markov(t: np.ndarray, sigma: float, tau: float, rng: np.random.Generator,
                 x0: np.ndarray | None = None, dim: int = 3) -> np.ndarray:
    """First-order Gauss-Markov process ``dx/dt = -x/tau + w`` with stationary sigma ``sigma``, at
    the increasing times ``t`` (s), by exact discretisation:
    ``x_{k+1} = phi_k x_k + sigma sqrt(1 - phi_k^2) w_k``, ``phi_k = exp(-(t_{k+1} - t_k)/tau)``.

    Args:
        t: (N,) increasing sample times, s.
        sigma: stationary standard deviation, in the unit of the process (m/s^2 or rad/s).
        tau: correlation time, s.
        rng: random generator for the driving noise (and ``x0``).
        x0: (dim,) value at ``t[0]``; None draws it from the stationary ``N(0, sigma^2)``.
        dim: number of independent components (axes).

    Returns:
        (N, dim) process values at ``t``.
    """
    t = np.asarray(t, float)
    if x0 is None:
        x0 = sigma * rng.standard_normal(dim)
    x0 = np.asarray(x0, float).reshape(dim)
    phi = np.exp(-np.diff(t) / tau)
    drive = (sigma * np.sqrt(1.0 - phi**2))[:, None] * rng.standard_normal((t.size - 1, dim))
    return _ar1(phi, drive, x0)


def random_walk(t: np.ndarray, k: float, rng: np.random.Generator, dim: int = 3) -> np.ndarray:
    """Random walk ``dx/dt = k w`` (``k`` the rate-random-walk density) starting at 0 at ``t[0]``:
    increments ``k sqrt(dt) w_k``, so ``var x(t) = k^2 (t - t0)``.

    Args:
        t: (N,) increasing sample times, s.
        k: random-walk density, unit of the process per sqrt(s) (m/s^2/sqrt(s) or rad/s/sqrt(s)).
        rng: random generator for the increments.
        dim: number of independent components (axes).

    Returns:
        (N, dim) process values at ``t``, zero at ``t[0]``.
    """
    t = np.asarray(t, float)
    inc = (k * np.sqrt(np.diff(t)))[:, None] * rng.standard_normal((t.size - 1, dim))
    out = np.zeros((t.size, dim))
    np.cumsum(inc, axis=0, out=out[1:])
    return out
