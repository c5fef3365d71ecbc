"""numba kernels of the error model: ``F`` from the segment means, ``Phi`` and ``Qd`` from ``F``.

``F`` is :func:`phonenav.eskf.model.error_model`'s, built from the interval means the forward
pass accumulates (mean ``R~``, mean ``-S(R~ f^)`` or ``-R~ S(f^)``, mean ``w^``). ``Phi`` and
``Qd`` are the Van Loan integrals to third order in ``T`` (exact ``Phi`` when ``F`` is
nilpotent: n-frame attitude error with random-walk biases) or first order.
"""

from __future__ import annotations

import numba
import numpy as np

from .state import IBA, IBG, IE, IP, IV, SEG_A, SEG_R, SEG_W


@numba.njit(cache=True)
def build_F(seg, attitude_body, accel_bias_decay, gyro_bias_decay, F):
    """Fill ``F`` (15,15) from the segment means ``seg`` (layout :data:`~phonenav.eskf.state.NSEG`)."""
    F[:, :] = 0.0
    for i in range(3):
        F[IP + i, IV + i] = 1.0
        F[IBA + i, IBA + i] = -accel_bias_decay
        F[IBG + i, IBG + i] = -gyro_bias_decay
        for j in range(3):
            F[IV + i, IE + j] = seg[SEG_A + 3 * i + j]
            F[IV + i, IBA + j] = -seg[SEG_R + 3 * i + j]
    if attitude_body:
        wx, wy, wz = seg[SEG_W], seg[SEG_W + 1], seg[SEG_W + 2]
        # -S(w^)
        F[IE, IE + 1] = wz
        F[IE, IE + 2] = -wy
        F[IE + 1, IE] = -wz
        F[IE + 1, IE + 2] = wx
        F[IE + 2, IE] = wy
        F[IE + 2, IE + 1] = -wx
        for i in range(3):
            F[IE + i, IBG + i] = -1.0
    else:
        for i in range(3):
            for j in range(3):
                F[IE + i, IBG + j] = -seg[SEG_R + 3 * i + j]


@numba.njit(cache=True)
def discrete(F, qc, T, order, Phi, Qd):
    """``Phi = sum_{k<=3} (F T)^k / k!`` and ``Qd`` = Van Loan integral to third order in ``T``
    (order 3), or ``Phi = I + F T``, ``Qd = Qc T`` (order 1). ``qc`` (15,) is the diagonal of
    ``G Q G'``."""
    n = F.shape[0]
    if order == 1:
        for i in range(n):
            for j in range(n):
                Phi[i, j] = F[i, j] * T
                Qd[i, j] = 0.0
            Phi[i, i] += 1.0
            Qd[i, i] = qc[i] * T
        return
    F2 = np.empty((n, n))
    F3 = np.empty((n, n))
    FQ = np.empty((n, n))
    FQF = np.empty((n, n))
    np.dot(F, F, F2)
    np.dot(F2, F, F3)
    for i in range(n):
        for j in range(n):
            FQ[i, j] = F[i, j] * qc[j]
    np.dot(FQ, F.T, FQF)
    T2 = T * T / 2.0
    T3 = T * T * T / 6.0
    for i in range(n):
        for j in range(n):
            Phi[i, j] = F[i, j] * T + F2[i, j] * T2 + F3[i, j] * T3
            Qd[i, j] = ((FQ[i, j] + FQ[j, i]) * T2
                        + (F2[i, j] * qc[j] + F2[j, i] * qc[i] + 2.0 * FQF[i, j]) * T3)
        Phi[i, i] += 1.0
        Qd[i, i] += qc[i] * T


@numba.njit(cache=True)
def transition(F, T, order, Phi):
    """``Phi`` as in :func:`discrete` without ``Qd`` (the smoother needs only ``Phi``)."""
    n = F.shape[0]
    if order == 1:
        for i in range(n):
            for j in range(n):
                Phi[i, j] = F[i, j] * T
            Phi[i, i] += 1.0
        return
    F2 = np.empty((n, n))
    F3 = np.empty((n, n))
    np.dot(F, F, F2)
    np.dot(F2, F, F3)
    T2 = T * T / 2.0
    T3 = T * T * T / 6.0
    for i in range(n):
        for j in range(n):
            Phi[i, j] = F[i, j] * T + F2[i, j] * T2 + F3[i, j] * T3
        Phi[i, i] += 1.0


@numba.njit(cache=True)
def add_sensor_step_cov(F, seg, attitude_body, T, var_a, var_w, P):
    """``P += Gamma diag(var_a I, var_w I) Gamma'``: a constant unknown sensor deviation over ``T``.

    An accelerometer deviation ``df`` and gyro deviation ``dw``, constant over the interval,
    enter as ``d dx/dt = F dx + G_s [df; dw]`` (``G_s``: ``-R~`` into dv, ``-R~`` (n) or ``-I``
    (b) into eps), so ``dx(T) = Gamma [df; dw]`` with
    ``Gamma = int_0^T expm(F s) ds G_s = (T I + F T^2/2 + F^2 T^3/6 + F^3 T^4/24) G_s``
    (the series to the order of :func:`discrete`). ``R~`` is the segment mean in ``seg``.
    """
    n = F.shape[0]
    F2 = np.dot(F, F)
    F3 = np.dot(F2, F)
    M = F * (T * T / 2.0) + F2 * (T * T * T / 6.0) + F3 * (T * T * T * T / 24.0)
    for i in range(n):
        M[i, i] += T
    Gs = np.zeros((n, 6))
    for i in range(3):
        for j in range(3):
            Gs[IV + i, j] = -seg[SEG_R + 3 * i + j]
            if attitude_body:
                Gs[IE + i, 3 + j] = -1.0 if i == j else 0.0
            else:
                Gs[IE + i, 3 + j] = -seg[SEG_R + 3 * i + j]
    Gam = np.dot(M, Gs)
    for i in range(n):
        for j in range(n):
            s = 0.0
            for c in range(3):
                s += Gam[i, c] * Gam[j, c] * var_a + Gam[i, 3 + c] * Gam[j, 3 + c] * var_w
            P[i, j] += s
