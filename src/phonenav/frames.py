"""Frames, rotations and the conventions used everywhere in phonenav.

Conventions (the one place they are written down):

- SI units inside: m, s, m/s^2, rad, rad/s. Other units are converted at the edges
  (readers, presets, the CLI).
- The navigation frame n is **the level frame**: z up (against gravity), x and y horizontal
  with an arbitrary heading. There is no magnetometer, so x and y are not east and north: the
  measuring chain fixes x along the phone's right at the first rest, levelled, and y = z cross x
  (:data:`phonenav.measure.FRAME`); a simulation puts its truth in a level frame of its own.
  Flat, non-rotating earth (i = e = n) unless earth rate is asked for explicitly in
  :mod:`phonenav.strapdown`, which then needs the heading (x east, y north: a simulation's).
- The body frame b (the seed's platform frame p) is the phone's sensor frame as Android
  defines it: x right, y up along the screen, z out of the screen.
- Specific force ``f = a - g`` with ``g_n = [0, 0, -g]`` and ``g = 9.81 m/s^2`` by default:
  a phone lying still, screen up, reads ``f_b = [0, 0, +9.81]``.
- ``R_nb`` maps body vectors to n: ``v_n = R_nb @ v_b`` (the seed's ``R_p^n``).
  Attitude kinematics: ``dR_nb/dt = R_nb S(w_nb^b)`` with ``w`` the body rate in b.
- 321 Euler angles (roll phi about x, pitch theta about y, yaw psi about z):
  ``R_nb = R_z(psi) R_y(theta) R_x(phi)``. Elementary rotations are right-handed and
  active: ``R_z(psi) @ [1, 0, 0] = [cos psi, sin psi, 0]``.
- Arrays are time-major: ``(N, 3)`` vectors, ``(N, 3, 3)`` matrices; every function here
  accepts a single item or a stack.
- Quaternions are scalar-last ``[x, y, z, w]`` (scipy's order) and represent ``R_nb``.
- Random numbers only from a ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

import numpy as np

GRAVITY = 9.81
"""Default local gravity magnitude, m/s^2."""

#: WGS-84 normal gravity (Somigliana) and free-air constants (NIMA TR8350.2, 3rd ed., ch. 4).
WGS84_GAMMA_E = 9.7803253359  # m/s^2, normal gravity at the equator
WGS84_K = 0.00193185265241  # (b gamma_p) / (a gamma_e) - 1
WGS84_E2 = 0.00669437999013  # first eccentricity squared
WGS84_A = 6378137.0  # m, semi-major axis
WGS84_F = 1.0 / 298.257223563  # flattening
WGS84_M = 0.00344978650684  # omega^2 a^2 b / GM
#: Normal gravity spans 9.7803 (equator) .. 9.8322 m/s^2 (poles) at sea level: with the latitude
#: unknown, the mid value and half the span as a 1-sigma-like bound.
GRAVITY_UNKNOWN_LATITUDE = (9.8062, 0.026)



def _rotation():
    """scipy's ``Rotation`` (imported on first use: scipy.spatial takes a second to import)."""
    from scipy.spatial.transform import Rotation

    return Rotation

def local_gravity(latitude_deg: float, height_m: float = 0.0) -> float:
    """Magnitude of normal gravity (m/s^2) at geodetic latitude and ellipsoidal height.

    WGS-84 closed form (Somigliana): ``gamma_0 = gamma_e (1 + k sin^2 phi) / sqrt(1 - e^2 sin^2 phi)``,
    then the free-air correction ``gamma_h = gamma_0 (1 - 2 h (1 + f + m - 2 f sin^2 phi) / a + 3 h^2 / a^2)``
    (about -3.086e-6 m/s^2 per m). Local anomalies (1e-4 m/s^2 order) are not modelled. This is
    the physics parameter "local gravity", not the unit g0 (:data:`phonenav.units.G0`).

    Args:
        latitude_deg: geodetic latitude, deg, in [-90, 90].
        height_m: height above the ellipsoid, m, in [-1000, 20000] (close enough to height above sea level).
    """
    lat, h = float(latitude_deg), float(height_m)
    if not (np.isfinite(lat) and -90.0 <= lat <= 90.0):
        raise ValueError(f"latitude must be in [-90, 90] deg, got {latitude_deg!r}")
    if not (np.isfinite(h) and -1000.0 <= h <= 20000.0):
        raise ValueError(f"height must be in [-1000, 20000] m, got {height_m!r}")
    s2 = np.sin(np.radians(lat)) ** 2
    g0 = WGS84_GAMMA_E * (1.0 + WGS84_K * s2) / np.sqrt(1.0 - WGS84_E2 * s2)
    return float(g0 * (1.0 - 2.0 * h * (1.0 + WGS84_F + WGS84_M - 2.0 * WGS84_F * s2) / WGS84_A + 3.0 * h * h / WGS84_A**2))

#: Pitch within this distance of +-90 deg (rad) is treated as gimbal lock.
GIMBAL_LOCK_TOL = 1e-9
#: The Euler-rate matrix T refuses |cos(theta)| below this.
EULER_RATE_MIN_COS = 1e-3


def gravity_n(g: float = GRAVITY) -> np.ndarray:
    """Gravity vector in the level frame n, ``[0, 0, -g]`` (m/s^2).

    Args:
        g: local gravity magnitude, m/s^2 (the physics parameter, not the unit g0).

    Returns:
        (3,) gravity ``g_n`` in n, m/s^2.
    """
    return np.array([0.0, 0.0, -float(g)])


def skew(w: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix ``S(w)`` with ``S(w) @ u = w x u``; ``(3,) -> (3,3)``, ``(N,3) -> (N,3,3)``.

    Args:
        w: (3,) or (N, 3) vectors (any frame and unit; ``S(w)`` keeps both).
    """
    w = np.asarray(w, dtype=float)
    out = np.zeros(w.shape[:-1] + (3, 3))
    x, y, z = w[..., 0], w[..., 1], w[..., 2]
    out[..., 0, 1] = -z
    out[..., 0, 2] = y
    out[..., 1, 0] = z
    out[..., 1, 2] = -x
    out[..., 2, 0] = -y
    out[..., 2, 1] = x
    return out


def unskew(S: np.ndarray) -> np.ndarray:
    """Inverse of :func:`skew`: the vector of the skew-symmetric part of ``S``.

    Args:
        S: (3, 3) or (N, 3, 3) matrices; only ``(S - S^T) / 2`` is used.

    Returns:
        (3,) or (N, 3) vectors ``w`` with ``skew(w) = (S - S^T) / 2``.
    """
    S = np.asarray(S, dtype=float)
    return 0.5 * np.stack(
        [S[..., 2, 1] - S[..., 1, 2], S[..., 0, 2] - S[..., 2, 0], S[..., 1, 0] - S[..., 0, 1]],
        axis=-1,
    )


def _elementary(angle, i: int, j: int) -> np.ndarray:
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros(a.shape + (3, 3))
    k = 3 - i - j
    out[..., k, k] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def rot_x(phi) -> np.ndarray:
    """Right-handed rotation by ``phi`` (rad) about x: ``[[1,0,0],[0,c,-s],[0,s,c]]``.

    Args:
        phi: scalar or (N,) roll angles, rad.

    Returns:
        (3, 3) or (N, 3, 3) active rotation matrices ``R_x(phi)``.
    """
    return _elementary(phi, 1, 2)


def rot_y(theta) -> np.ndarray:
    """Right-handed rotation by ``theta`` (rad) about y: ``[[c,0,s],[0,1,0],[-s,0,c]]``.

    Args:
        theta: scalar or (N,) pitch angles, rad.

    Returns:
        (3, 3) or (N, 3, 3) active rotation matrices ``R_y(theta)``.
    """
    return _elementary(theta, 2, 0)


def rot_z(psi) -> np.ndarray:
    """Right-handed rotation by ``psi`` (rad) about z: ``[[c,-s,0],[s,c,0],[0,0,1]]``.

    Args:
        psi: scalar or (N,) yaw angles, rad.

    Returns:
        (3, 3) or (N, 3, 3) active rotation matrices ``R_z(psi)``.
    """
    return _elementary(psi, 0, 1)


def euler_to_dcm(euler: np.ndarray) -> np.ndarray:
    """321 Euler angles ``[roll, pitch, yaw]`` (rad) to ``R_nb = R_z(yaw) R_y(pitch) R_x(roll)``.

    Args:
        euler: (3,) or (N, 3) angles ``[phi, theta, psi]`` (roll, pitch, yaw), rad.

    Returns:
        (3, 3) or (N, 3, 3) rotation matrices ``R_nb``, body to n.
    """
    e = np.asarray(euler, dtype=float)
    return rot_z(e[..., 2]) @ rot_y(e[..., 1]) @ rot_x(e[..., 0])


def dcm_to_euler(R: np.ndarray) -> np.ndarray:
    """``R_nb`` to 321 Euler angles ``[roll, pitch, yaw]`` (rad).

    Roll and yaw lie in (-pi, pi], pitch in [-pi/2, pi/2]. At pitch = +-90 deg (gimbal lock)
    only ``yaw - roll`` (pitch +90) or ``yaw + roll`` (pitch -90) is defined; roll is then set
    to 0 and the whole rotation about the vertical is put into yaw, so that
    ``euler_to_dcm(dcm_to_euler(R)) == R`` still holds.

    Args:
        R: (3, 3) or (N, 3, 3) rotation matrices ``R_nb``, body to n.

    Returns:
        (3,) or (N, 3) angles ``[phi, theta, psi]`` (roll, pitch, yaw), rad.
    """
    R = np.asarray(R, dtype=float)
    s_theta = -R[..., 2, 0]
    c_theta = np.hypot(R[..., 0, 0], R[..., 1, 0])
    theta = np.arctan2(s_theta, c_theta)
    locked = c_theta < GIMBAL_LOCK_TOL
    phi = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    psi = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    # Gimbal lock: R = Rz(psi) Ry(+-pi/2) Rx(phi); with phi = 0, R[0,1] = -sin(psi), R[1,1] = cos(psi).
    psi_locked = np.arctan2(-R[..., 0, 1], R[..., 1, 1])
    phi = np.where(locked, 0.0, phi)
    psi = np.where(locked, psi_locked, psi)
    theta = np.where(locked, np.sign(s_theta) * np.pi / 2, theta)
    return np.stack([phi, theta, psi], axis=-1)


def euler_rate_matrix(phi, theta) -> np.ndarray:
    """Seed eq. 3.2.3: ``d[phi, theta, psi]/dt = T(phi, theta) @ w_nb^b``.

    ``T = [[1, s_phi t_theta, c_phi t_theta], [0, c_phi, -s_phi], [0, s_phi/c_theta, c_phi/c_theta]]``.
    Raises ``ValueError`` when ``|cos(theta)| < EULER_RATE_MIN_COS`` (pitch near +-90 deg, where
    the 321 Euler angles are singular and their rates unbounded).

    Args:
        phi: scalar or (N,) roll angles, rad.
        theta: scalar or (N,) pitch angles, rad (broadcast against ``phi``).

    Returns:
        (3, 3) or (N, 3, 3) matrices ``T``, mapping body rate (rad/s) to Euler-angle rates (rad/s).
    """
    phi = np.asarray(phi, dtype=float)
    theta = np.asarray(theta, dtype=float)
    c_t = np.cos(theta)
    if np.any(np.abs(c_t) < EULER_RATE_MIN_COS):
        raise ValueError(
            "Euler-rate matrix T is singular: pitch is within "
            f"{np.degrees(np.arccos(EULER_RATE_MIN_COS)) - 90:+.3f} deg of +-90 deg; "
            "use the DCM or quaternion kinematics instead"
        )
    s_p, c_p = np.sin(phi), np.cos(phi)
    t_t = np.tan(theta)
    shape = np.broadcast(phi, theta).shape
    out = np.zeros(shape + (3, 3))
    out[..., 0, 0] = 1.0
    out[..., 0, 1] = s_p * t_t
    out[..., 0, 2] = c_p * t_t
    out[..., 1, 1] = c_p
    out[..., 1, 2] = -s_p
    out[..., 2, 1] = s_p / c_t
    out[..., 2, 2] = c_p / c_t
    return out


def so3_exp(phi: np.ndarray) -> np.ndarray:
    """Exponential map: rotation vector ``phi`` (rad) to ``exp(S(phi))`` (Rodrigues).

    Args:
        phi: (3,) or (N, 3) rotation vectors (axis times angle), rad.

    Returns:
        (3, 3) or (N, 3, 3) rotation matrices.
    """
    phi = np.asarray(phi, dtype=float)
    return _rotation().from_rotvec(phi.reshape(-1, 3)).as_matrix().reshape(phi.shape[:-1] + (3, 3))


def so3_log(R: np.ndarray) -> np.ndarray:
    """Logarithm map: rotation matrix to rotation vector (rad), angle in [0, pi].

    Args:
        R: (3, 3) or (N, 3, 3) rotation matrices.

    Returns:
        (3,) or (N, 3) rotation vectors ``phi`` with ``exp(S(phi)) = R``, rad.
    """
    R = np.asarray(R, dtype=float)
    return _rotation().from_matrix(R.reshape(-1, 3, 3)).as_rotvec().reshape(R.shape[:-2] + (3,))


def quat_to_dcm(q: np.ndarray) -> np.ndarray:
    """Unit quaternion ``[x, y, z, w]`` (normalised here) to the rotation matrix it represents.

    Args:
        q: (4,) or (N, 4) quaternions, scalar-last ``[x, y, z, w]``, representing ``R_nb``.

    Returns:
        (3, 3) or (N, 3, 3) rotation matrices ``R_nb``, body to n.
    """
    q = np.asarray(q, dtype=float)
    return _rotation().from_quat(q.reshape(-1, 4)).as_matrix().reshape(q.shape[:-1] + (3, 3))


def dcm_to_quat(R: np.ndarray) -> np.ndarray:
    """Rotation matrix to unit quaternion ``[x, y, z, w]`` with ``w >= 0``.

    Args:
        R: (3, 3) or (N, 3, 3) rotation matrices ``R_nb``, body to n.

    Returns:
        (4,) or (N, 4) unit quaternions, scalar-last, ``w >= 0``.
    """
    R = np.asarray(R, dtype=float)
    q = _rotation().from_matrix(R.reshape(-1, 3, 3)).as_quat(canonical=True)
    return q.reshape(R.shape[:-2] + (4,))


def orthonormalize(R: np.ndarray) -> np.ndarray:
    """Nearest rotation matrix (in the Frobenius sense) to ``R``, via the SVD.

    ``R = U S V^T`` gives ``U D V^T`` with ``D = diag(1, 1, det(U V^T))``, so the result has det +1.

    Args:
        R: (3, 3) or (N, 3, 3) near-rotation matrices (e.g. drifted by integration).

    Returns:
        (3, 3) or (N, 3, 3) proper rotation matrices.
    """
    U, _, Vt = np.linalg.svd(np.asarray(R, dtype=float))
    D = np.ones(U.shape[:-1])
    D[..., -1] = np.sign(np.linalg.det(U @ Vt))
    return (U * D[..., None, :]) @ Vt


def attitude_error(R_est: np.ndarray, R_true: np.ndarray) -> np.ndarray:
    """Small-angle attitude error referred to n: ``eps`` with ``R_true = exp(S(eps)) R_est`` (rad).

    Args:
        R_est: (3, 3) or (N, 3, 3) estimated ``R_nb``, body to n.
        R_true: (3, 3) or (N, 3, 3) true ``R_nb``, body to n.

    Returns:
        (3,) or (N, 3) error rotation vectors ``eps`` in n, rad.
    """
    return so3_log(np.asarray(R_true) @ np.swapaxes(np.asarray(R_est), -1, -2))
