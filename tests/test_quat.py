"""The shared numba quaternion kernels (phonenav.quat) against scipy's rotations (phonenav.frames)."""

from __future__ import annotations

import numba
import numpy as np

from phonenav.frames import dcm_to_quat, quat_to_dcm, so3_exp
from phonenav.quat import apply_rotation_error, dcm_to_quat_rows, quat_mul, rotate_vector, yaw_of


@numba.njit
def _rotate(q, v):
    return np.array(rotate_vector(q[0], q[1], q[2], q[3], v[0], v[1], v[2]))


@numba.njit
def _mul(p, r):
    return np.array(quat_mul(p[0], p[1], p[2], p[3], r[0], r[1], r[2], r[3]))


@numba.njit
def _correct(q, e, left, exact):
    out = q.copy()
    apply_rotation_error(out, e, left, exact)
    return out


@numba.njit
def _yaw(q):
    return yaw_of(q)


def test_quaternion_kernels_match_the_rotation_matrices():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        r = rng.normal(size=4)
        r /= np.linalg.norm(r)
        v = rng.normal(size=3)
        R = quat_to_dcm(q)
        assert np.allclose(_rotate(q, v), R @ v, atol=1e-14)
        # Hamilton product = composition of the rotations, R(p (x) r) = R(p) R(r)
        assert np.allclose(quat_to_dcm(_mul(q, r)), R @ quat_to_dcm(r), atol=1e-14)
        e = rng.normal(0, 0.3, 3)
        assert np.allclose(quat_to_dcm(_correct(q, e, True, True)), so3_exp(e) @ R, atol=1e-14)
        assert np.allclose(quat_to_dcm(_correct(q, e, False, True)), R @ so3_exp(e), atol=1e-14)
        # first order: the error of [e/2, 1] normalised is O(|e|^3) in the angle
        small = e * 1e-3
        dR = quat_to_dcm(_correct(q, small, True, False)) @ (so3_exp(small) @ R).T
        assert np.linalg.norm(dR - np.eye(3)) < 1e-9
        assert np.isclose(_yaw(q), np.arctan2(R[1, 0], R[0, 0]), atol=1e-14)
    Rs = so3_exp(rng.normal(0, 2.0, (50, 3)))
    out = np.empty((50, 4))
    dcm_to_quat_rows(Rs, out)
    ref = dcm_to_quat(Rs)
    ref *= np.sign(ref[:, 3:4])
    assert np.allclose(out, ref, atol=1e-14)
