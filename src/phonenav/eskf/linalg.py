"""numba linear algebra of the filter: scalar Joseph update, packed covariances, SPD solve."""

from __future__ import annotations

import math

import numba
import numpy as np

#: Cholesky pivots below this are replaced by it (a singular prior in the smoother).
PIVOT_FLOOR = 1e-300


@numba.njit(cache=True)
def joseph_update(P, dx, h, innov, r):
    """Scalar update ``P <- (I - K h') P (I - K h')' + r K K'``, ``dx += K (innov - h' dx)``.

    ``O(n^2)``: ``I - K h'`` is a rank-one update. Returns the predicted innovation variance
    ``h' P h + r`` and the innovation ``innov - h' dx`` (before the update).
    """
    n = P.shape[0]
    u = np.dot(P, h)
    s = 0.0
    for i in range(n):
        s += h[i] * u[i]
    s += r
    K = u / s
    dz = innov
    for i in range(n):
        dz -= h[i] * dx[i]
    for i in range(n):
        dx[i] += K[i] * dz
    B = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            B[i, j] = P[i, j] - K[i] * u[j]
    c = np.dot(B, h)
    for i in range(n):
        for j in range(n):
            P[i, j] = B[i, j] - c[i] * K[j] + r * K[i] * K[j]
    for i in range(n):
        for j in range(i + 1, n):
            a = 0.5 * (P[i, j] + P[j, i])
            P[i, j] = a
            P[j, i] = a
    return s, dz


@numba.njit(cache=True)
def pack(P, out):
    """Upper triangle of ``P`` (n,n) row by row into ``out`` (n(n+1)/2,)."""
    n = P.shape[0]
    k = 0
    for i in range(n):
        for j in range(i, n):
            out[k] = P[i, j]
            k += 1


@numba.njit(cache=True)
def unpack(v, P):
    """Inverse of :func:`pack` into the symmetric ``P``."""
    n = P.shape[0]
    k = 0
    for i in range(n):
        for j in range(i, n):
            P[i, j] = v[k]
            P[j, i] = v[k]
            k += 1


def packed_diagonal(Pk: np.ndarray, n: int) -> np.ndarray:
    """Diagonal (E, n) of packed upper-triangular (E, n(n+1)/2) covariances.

    Args:
        Pk: packed covariances, one per row.
        n: matrix dimension.
    """
    idx = []
    k = 0
    for i in range(n):
        idx.append(k)
        k += n - i
    return Pk[:, idx]


@numba.njit(cache=True)
def chol_solve(A, B):
    """Solve ``A X = B`` for SPD ``A`` (n,n) by Cholesky; B (n,m). Returns X."""
    n = A.shape[0]
    m = B.shape[1]
    L = np.zeros((n, n))
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if s <= 0.0:
            s = PIVOT_FLOOR
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    X = B.copy()
    for c in range(m):
        for i in range(n):
            s = X[i, c]
            for k in range(i):
                s -= L[i, k] * X[k, c]
            X[i, c] = s / L[i, i]
        for i in range(n - 1, -1, -1):
            s = X[i, c]
            for k in range(i + 1, n):
                s -= L[k, i] * X[k, c]
            X[i, c] = s / L[i, i]
    return X
