"""Property tests of the rotation toolkit against independent computations."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from phonenav import frames

finite = st.floats(-10.0, 10.0, allow_nan=False)
vec3 = arrays(np.float64, 3, elements=finite)
angle = st.floats(-np.pi, np.pi, allow_nan=False)
pitch = st.floats(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, allow_nan=False)
rotvec = arrays(np.float64, 3, elements=st.floats(-3.0, 3.0, allow_nan=False))


def is_rotation(R, tol=1e-12):
    return np.allclose(R @ R.T, np.eye(3), atol=tol) and abs(np.linalg.det(R) - 1.0) < tol


@given(vec3, vec3)
def test_skew_is_cross_product_and_unskew_inverts(a, b):
    np.testing.assert_allclose(frames.skew(a) @ b, np.cross(a, b), atol=1e-12)
    np.testing.assert_allclose(frames.unskew(frames.skew(a)), a, atol=0)
    S = frames.skew(a)
    np.testing.assert_array_equal(S, -S.T)


def test_skew_stacks():
    w = np.arange(12.0).reshape(4, 3)
    S = frames.skew(w)
    assert S.shape == (4, 3, 3)
    for k in range(4):
        np.testing.assert_array_equal(S[k], frames.skew(w[k]))


@given(angle)
def test_elementary_rotations_are_right_handed(a):
    c, s = np.cos(a), np.sin(a)
    np.testing.assert_allclose(frames.rot_z(a) @ [1, 0, 0], [c, s, 0], atol=1e-15)
    np.testing.assert_allclose(frames.rot_x(a) @ [0, 1, 0], [0, c, s], atol=1e-15)
    np.testing.assert_allclose(frames.rot_y(a) @ [0, 0, 1], [s, 0, c], atol=1e-15)
    for R in (frames.rot_x(a), frames.rot_y(a), frames.rot_z(a)):
        assert is_rotation(R)


@given(angle, pitch, angle)
def test_euler_round_trip_and_orthonormal(phi, theta, psi):
    R = frames.euler_to_dcm([phi, theta, psi])
    assert is_rotation(R)
    np.testing.assert_allclose(frames.dcm_to_euler(R), [phi, theta, psi], atol=1e-9)


@given(angle, pitch, angle)
def test_euler_matches_scipy_intrinsic_zyx(phi, theta, psi):
    from scipy.spatial.transform import Rotation

    ref = Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()
    np.testing.assert_allclose(frames.euler_to_dcm([phi, theta, psi]), ref, atol=1e-12)


@pytest.mark.parametrize("theta", [np.pi / 2, -np.pi / 2])
@pytest.mark.parametrize("phi,psi", [(0.3, -1.2), (-2.0, 0.7), (0.0, 3.0)])
def test_gimbal_lock_returns_equivalent_angles(theta, phi, psi):
    R = frames.euler_to_dcm([phi, theta, psi])
    e = frames.dcm_to_euler(R)
    assert e[0] == 0.0
    assert e[1] == pytest.approx(theta)
    np.testing.assert_allclose(frames.euler_to_dcm(e), R, atol=1e-12)


@given(angle, st.floats(-1.4, 1.4), angle, vec3)
@settings(max_examples=60)
def test_euler_rate_matrix_agrees_with_dcm_kinematics(phi, theta, psi, w):
    """d(euler)/dt = T w must reproduce dR/dt = R S(w) to first order in dt."""
    e = np.array([phi, theta, psi])
    R = frames.euler_to_dcm(e)
    dt = 1e-6
    R_next = R @ frames.so3_exp(w * dt)
    e_dot_numeric = (frames.dcm_to_euler(R_next) - e)
    e_dot_numeric = (e_dot_numeric + np.pi) % (2 * np.pi) - np.pi
    e_dot = frames.euler_rate_matrix(phi, theta) @ w
    np.testing.assert_allclose(e_dot_numeric / dt, e_dot, atol=1e-4 * (1 + np.abs(e_dot).max()))


def test_euler_rate_matrix_refuses_singularity():
    with pytest.raises(ValueError, match="singular"):
        frames.euler_rate_matrix(0.1, np.pi / 2 - 1e-5)


@given(rotvec)
def test_exp_log_round_trip(phi):
    R = frames.so3_exp(phi)
    assert is_rotation(R, 1e-12)
    n = np.linalg.norm(phi)
    if n < np.pi - 1e-6:
        np.testing.assert_allclose(frames.so3_log(R), phi, atol=1e-9)


@given(rotvec)
def test_exp_is_matrix_exponential_of_skew(phi):
    from scipy.linalg import expm

    np.testing.assert_allclose(frames.so3_exp(phi), expm(frames.skew(phi)), atol=1e-10)


@given(rotvec)
def test_quaternion_round_trip(phi):
    R = frames.so3_exp(phi)
    q = frames.dcm_to_quat(R)
    assert q[3] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-12
    np.testing.assert_allclose(frames.quat_to_dcm(q), R, atol=1e-12)


def test_quaternion_convention_is_scalar_last():
    half = np.pi / 4
    q = np.array([0, 0, np.sin(half), np.cos(half)])
    np.testing.assert_allclose(frames.quat_to_dcm(q), frames.rot_z(np.pi / 2), atol=1e-15)


def test_orthonormalize_recovers_rotation():
    rng = np.random.default_rng(1)
    R = frames.so3_exp(rng.normal(size=(20, 3)))
    noisy = R + 1e-4 * rng.normal(size=R.shape)
    fixed = frames.orthonormalize(noisy)
    for k in range(20):
        assert is_rotation(fixed[k])
    assert np.abs(fixed - R).max() < 5e-4


def test_attitude_error_small_angle():
    R = frames.euler_to_dcm([0.2, -0.1, 1.0])
    eps = np.array([1e-3, -2e-3, 5e-4])
    R_true = frames.so3_exp(eps) @ R
    np.testing.assert_allclose(frames.attitude_error(R, R_true), eps, atol=1e-12)


def test_gravity_sign_phone_at_rest_reads_plus_g():
    """f = a - g: a resting, level phone (R = I, a = 0) reads +g on z."""
    f = -frames.gravity_n()
    np.testing.assert_array_equal(f, [0, 0, 9.81])
