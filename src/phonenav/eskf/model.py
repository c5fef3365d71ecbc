"""The continuous error model and its discretisation: the numpy reference the kernels follow.

Errors are *true minus estimate*: ``dp = p - p~``, ``dv = v - v~``, ``db = b - b^``; with
``f^ = f~ - b_a^``, ``w^ = w~ - b_g^`` the sensor errors are ``df = -db_a - n_a``,
``dw = -db_g - n_g``. Attitude error referred to n (``R = (I + S(eps)) R~``)::

    d dp/dt = dv
    d dv/dt = -S(R~ f^) eps - R~ db_a - R~ n_a
    d eps/dt = -R~ db_g - R~ n_g

referred to the body (``R = R~ (I + S(eps))``)::

    d dv/dt = -R~ S(f^) eps - R~ db_a - R~ n_a
    d eps/dt = -S(w^) eps - db_g - n_g

Biases ``d db/dt = -db/tau + w_b`` (Gauss-Markov) or ``w_b`` (random walk). Continuous
covariance ``dP/dt = F P + P F' + G Q G'``; discrete ``Phi = expm(F T)``,
``Qd = int_0^T Phi(s) G Q G' Phi(s)' ds`` (Van Loan).
"""

from __future__ import annotations

import numpy as np

from ..frames import skew
from .noise import bias_driving_density, profile_value, white_density
from .state import IBA, IBG, IE, IP, IV, NW, NX, WA, WBA, WBG, WG

ATTITUDE_FRAMES = ("n", "b")
DISCRETIZATIONS = ("van_loan", "first_order")
BIAS_MODELS = ("random_walk", "gauss_markov")


def error_model(R, f_b, w_b, profile, attitude: str = "n", bias_model: str = "random_walk"):
    """Continuous error model at ``R_nb`` ``R``, corrected specific force ``f_b`` and rate ``w_b``.

    Args:
        R: (3,3) ``R_nb`` of the estimate.
        f_b: (3,) corrected specific force ``f^``, body, m/s^2.
        w_b: (3,) corrected body rate ``w^``, rad/s.
        profile: sensor profile (noise densities, bias model numbers).
        attitude: attitude error referred to ``"n"`` or ``"b"``.
        bias_model: ``"random_walk"`` or ``"gauss_markov"``.

    Returns:
        ``(F (15,15), G (15,12), Q (12,12))`` for ``d dx/dt = F dx + G w``,
        ``w = [n_a, n_g, w_ba, w_bg]`` with ``E[w w'] = Q delta(t - s)`` (densities squared).
    """
    if attitude not in ATTITUDE_FRAMES:
        raise ValueError(f"attitude must be one of {ATTITUDE_FRAMES}, got {attitude!r}")
    R = np.asarray(R, float)
    f_b = np.asarray(f_b, float)
    w_b = np.asarray(w_b, float)
    F = np.zeros((NX, NX))
    G = np.zeros((NX, NW))
    F[IP:IP + 3, IV:IV + 3] = np.eye(3)
    F[IV:IV + 3, IBA:IBA + 3] = -R
    G[IV:IV + 3, WA:WA + 3] = -R
    G[IBA:IBA + 3, WBA:WBA + 3] = np.eye(3)
    G[IBG:IBG + 3, WBG:WBG + 3] = np.eye(3)
    if attitude == "n":
        F[IV:IV + 3, IE:IE + 3] = -skew(R @ f_b)
        F[IE:IE + 3, IBG:IBG + 3] = -R
        G[IE:IE + 3, WG:WG + 3] = -R
    else:
        F[IV:IV + 3, IE:IE + 3] = -R @ skew(f_b)
        F[IE:IE + 3, IE:IE + 3] = -skew(w_b)
        F[IE:IE + 3, IBG:IBG + 3] = -np.eye(3)
        G[IE:IE + 3, WG:WG + 3] = -np.eye(3)
    if bias_model == "gauss_markov":
        F[IBA:IBA + 3, IBA:IBA + 3] = -np.eye(3) / float(profile_value(profile, "accel_bias_tau", 100.0))
        F[IBG:IBG + 3, IBG:IBG + 3] = -np.eye(3) / float(profile_value(profile, "gyro_bias_tau", 100.0))
    q = np.array([white_density(profile, "accel"), white_density(profile, "gyro"),
                  bias_driving_density(profile, "accel"), bias_driving_density(profile, "gyro")])
    Q = np.diag(np.repeat(q**2, 3))
    return F, G, Q


def discretize(F, G, Q, dt: float, method: str = "van_loan"):
    """Discretise ``d dx/dt = F dx + G w``, ``E[w w'] = Q delta``, over ``dt`` -> ``(Phi, Qd)``.

    ``van_loan``: ``expm([[-F, G Q G'], [0, F']] dt) = [[., M12], [0, M22]]``, ``Phi = M22'``,
    ``Qd = Phi M12`` (exact). ``first_order``: ``Phi = I + F dt``, ``Qd = G Q G' dt``.

    Args:
        F: (n,n) system matrix.
        G: (n,m) noise input matrix.
        Q: (m,m) noise spectral density.
        dt: interval, s.
        method: ``"van_loan"`` or ``"first_order"``.
    """
    F = np.asarray(F, float)
    n = F.shape[0]
    GQG = np.asarray(G, float) @ np.asarray(Q, float) @ np.asarray(G, float).T
    if method == "first_order":
        return np.eye(n) + F * dt, GQG * dt
    if method != "van_loan":
        raise ValueError(f"method must be one of {DISCRETIZATIONS}, got {method!r}")
    A = np.zeros((2 * n, 2 * n))
    A[:n, :n] = -F
    A[:n, n:] = GQG
    A[n:, n:] = F.T
    from scipy.linalg import expm  # the numpy reference only: the kernels need no scipy

    M = expm(A * dt)
    Phi = M[n:, n:].T
    Qd = Phi @ M[:n, n:]
    return Phi, 0.5 * (Qd + Qd.T)
