"""The seed's worked INS error models (appendix A): one-axis, two-axis and three-axis platforms.

The same experiment in each model: a platform at rest, mechanised with a 1 mrad tilt error. Each
model's linearised error equations (errors = true minus mechanised) predict the velocity and
position errors; the nonlinear mechanisation gives the actual ones. In all three, gravity leaks
through the tilt: ``d dv/dt = -g dth``, so ``dv = -g dth t`` and ``dp = -g dth t^2 / 2``
(19.6 mm/s and 19.6 mm after 2 s per mrad) - the reason a phone must rest often.

- one-axis (``phonenav.platforms.one_axis``): ``dv' = (f~ sin th~ - g)/cos^2 th~ dth + df/cos th~``
- two-axis (``phonenav.platforms.two_axis``): ``dv' = R(th~) [-f~_y, f~_x] dth + R(th~) df``
- three-axis (``phonenav.eskf.error_model``, the filter's): ``d dv/dt = -S(R~ f~) eps + ...``
"""

from __future__ import annotations

import os

import numpy as np
from scipy.linalg import expm

from phonenav import platforms
from phonenav.eskf import IE, IP, IV, error_model
from phonenav.frames import GRAVITY, so3_exp
from phonenav.imu import preset, simulate_imu
from phonenav.motion import Truth
from phonenav.strapdown import mechanise

TILT = 1e-3  # rad
T_END = 2.0  # s


def one_axis() -> tuple[np.ndarray, np.ndarray]:
    """(actual, predicted) ``[dx, dv]`` at T_END: accelerometer along x, tilted by th about y."""
    t = np.linspace(0.0, T_END, 201)
    zero = lambda t: 0.0  # noqa: E731  the level platform at rest measures f = g sin(0) = 0, w = 0
    truth = platforms.one_axis(zero, zero, [0.0, 0.0, 0.0], t)
    mech = platforms.one_axis(zero, zero, [0.0, 0.0, -TILT], t)  # believes it is tilted by -1 mrad
    pred = platforms.one_axis_error(mech, zero, zero, zero, [0.0, 0.0, TILT])
    return (truth.x - mech.x)[-1, :2], pred.x[-1, :2]


def two_axis() -> tuple[np.ndarray, np.ndarray]:
    """(actual, predicted) ``[dx1, dv1]`` at T_END: a planar platform at rest, second axis up."""
    t = np.linspace(0.0, T_END, 201)
    f = lambda t: np.array([0.0, GRAVITY])  # noqa: E731
    zero = lambda t: np.zeros(2)  # noqa: E731
    w0 = lambda t: 0.0  # noqa: E731
    truth = platforms.two_axis(f, w0, [0, 0, 0, 0, 0.0], t)
    mech = platforms.two_axis(f, w0, [0, 0, 0, 0, -TILT], t)
    pred = platforms.two_axis_error(mech, f, zero, w0, [0, 0, 0, 0, TILT])
    d = truth.x - mech.x
    return np.array([d[-1, 0], d[-1, 2]]), np.array([pred.x[-1, 0], pred.x[-1, 2]])


def three_axis() -> tuple[np.ndarray, np.ndarray]:
    """(actual, predicted) ``[dp_y, dv_y]`` at T_END: a phone flat at rest, roll error 1 mrad (n frame)."""
    n = int(T_END * 100) + 1
    t = np.arange(n) / 100.0
    z = np.zeros((n, 3))
    truth = Truth(t, z, z.copy(), z.copy(), np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), z.copy())
    imu = simulate_imu(truth, preset("ideal"), np.random.default_rng(0))
    eps = np.array([TILT, 0.0, 0.0])
    sol = mechanise(imu, R0=so3_exp(-eps))  # R_true = (I + S(eps)) R~  =>  R~ = exp(-S(eps)) R_true
    F, _, _ = error_model(np.eye(3), np.array([0.0, 0.0, GRAVITY]), np.zeros(3), preset("ideal"))
    dx0 = np.zeros(15)
    dx0[IE:IE + 3] = eps
    dx = expm(F * T_END) @ dx0
    actual = -np.array([sol.p[-1, 1], sol.v[-1, 1]])  # truth is 0: error = 0 - mechanised
    return actual, np.array([dx[IP + 1], dx[IV + 1]])


def main(fast: bool = False) -> dict:
    out = {"one_axis": one_axis(), "two_axis": two_axis(), "three_axis": three_axis()}
    want = np.array([-GRAVITY * TILT * T_END**2 / 2, -GRAVITY * TILT * T_END])
    print(f"tilt error {TILT * 1e3:g} mrad, at rest for {T_END:g} s: position / velocity error "
          f"(true - mechanised); -g dth t^2/2 = {want[0] * 1e3:.3f} mm, -g dth t = {want[1] * 1e3:.3f} mm/s")
    for name, (act, pred) in out.items():
        print(f"  {name:<10} actual {act[0] * 1e3:8.4f} mm {act[1] * 1e3:8.4f} mm/s   "
              f"linear model {pred[0] * 1e3:8.4f} mm {pred[1] * 1e3:8.4f} mm/s")
    out["analytic"] = want
    return out


if __name__ == "__main__":
    main(fast=os.environ.get("PHONENAV_FAST") == "1")
