"""Trajectory-frame inertia (Eqs. 1-6) against an exact Newton-Euler residual in absolute terms.

The independent computation: a rigid body whose trajectory frame runs at speed v along a
right-hand circle (centre at (0, 0, R)), canted about the tangent; absolute position = track
point + frame rotation applied to (0, H + y, z); absolute orientation = plan rotation o cant o
relative rotation (rotation vector (phi, psi, theta)), all composed with scipy's Rotation,
independently of the module under test.  Absolute accelerations come from 8th-order central
differences in time of these exact absolute quantities; the Newton-Euler residual is

    r_trans = [n . (m a + m g e_Y), t . (m a + m g e_Y)],   r_rot = I w' + w x (I w)   (body axes)

and must equal M q'' + G q' + K q - F to first order at q = 0.

Tolerances:
* TIME_STEP h = 0.05 s: truncation ~ (Omega h)^8 < 1e-16; round-off ~ eps |x| / h^2 with |x| <=
  v * 4h = 17 m gives <= 1e-12 m/s^2 (rotation matrices: <= 1e-13 rad/s^2).
* JAC_STEP = 1e-3 (m, rad, per s, per s^2): the translational residual is linear and the
  rotational one polynomial of degree <= 2 in the rates at q = 0, so central differences are
  exact up to O(JAC_STEP^2) in the angles (relative 1e-6 of the Omega^2 terms); round-off
  1e-12 / 1e-3 = 1e-9 per unit mass/inertia.
* hence JAC_ATOL = 1e-7 per unit mass or inertia (100x margin), JAC_RTOL = 1e-5.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vbi_exudyn.assembly.trajectory import (
    body_inertia_terms,
    rotational_terms,
    wheelset_inertia_terms,
)

G = 9.81
TIME_STEP = 0.05
JAC_STEP = 1e-3
JAC_ATOL = 1e-7  # per unit of mass [kg] or inertia [kg m^2]
JAC_RTOL = 1e-5
VALUE_RTOL = 1e-9  # F: residual value at q = 0, round-off only (same FD error as above)

_D1 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
_D2 = np.array([-1 / 560, 8 / 315, -1 / 5, 8 / 5, -205 / 72, 8 / 5, -1 / 5, 8 / 315, -1 / 560])
_TS = TIME_STEP * np.arange(-4, 5)

CAR = dict(mass=34_000.0, inertia=(7.506e4, 2.086e6, 2.277e6), height=2.0)
CASES = [  # (speed, radius, cant): the paper's tightest case, a balanced cant, an exaggerated one
    (300 / 3.6, 2500.0, 0.0),
    (300 / 3.6, 2500.0, math.atan((300 / 3.6) ** 2 / (2500.0 * G))),
    (60.0, 150.0, 0.3),
]


def _absolute(t, q0, q1, q2, *, speed, radius, cant, height):
    """Exact absolute CG position (3,) and orientation matrix (3, 3) at time t."""
    q = q0 + q1 * t + 0.5 * q2 * t * t
    y, z, psi, phi, theta = q
    s = speed * t
    if math.isinf(radius):
        P, plan = np.array([s, 0.0, 0.0]), Rotation.identity()
    else:
        b = s / radius
        P = np.array([radius * math.sin(b), 0.0, radius * (1.0 - math.cos(b))])
        plan = Rotation.from_rotvec([0.0, -b, 0.0])  # turning right: about -Y
    frame = plan * Rotation.from_rotvec([cant, 0.0, 0.0])
    pos = P + frame.apply([0.0, height + y, z])
    orient = (frame * Rotation.from_rotvec([phi, psi, theta])).as_matrix()
    return pos, orient


def _vee(S):
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2.0


def residual(q0, q1, q2, *, mass, inertia, speed, radius, cant, height):
    """Newton-Euler residual in the DOF order [y, z, psi, phi, theta] at t = 0."""
    states = [_absolute(t, q0, q1, q2, speed=speed, radius=radius, cant=cant, height=height)
              for t in _TS]
    pos = np.array([p for p, _ in states])
    A = np.array([a for _, a in states])
    acc = np.tensordot(_D2, pos, axes=1) / TIME_STEP**2
    A0, Ad = A[4], np.tensordot(_D1, A, axes=1) / TIME_STEP
    Add = np.tensordot(_D2, A, axes=1) / TIME_STEP**2
    frame0 = Rotation.from_rotvec([cant, 0.0, 0.0])  # at t = 0 the plan rotation is identity
    n, tl = frame0.apply([0.0, 1.0, 0.0]), frame0.apply([0.0, 0.0, 1.0])
    f = mass * acc + mass * G * np.array([0.0, 1.0, 0.0])  # m a - F_gravity
    w = _vee(A0.T @ Ad)
    wd = _vee(Ad.T @ Ad + A0.T @ Add)
    Ib = np.diag(inertia)
    r_rot = Ib @ wd + np.cross(w, Ib @ w)  # (phi, psi, theta) components
    return np.array([n @ f, tl @ f, r_rot[1], r_rot[0], r_rot[2]])


def _jacobians(**kw):
    zero = np.zeros(5)
    jac = []
    for which in range(3):
        J = np.zeros((5, 5))
        for k in range(5):
            e = np.zeros(5)
            e[k] = JAC_STEP
            args_p = [zero.copy(), zero.copy(), zero.copy()]
            args_m = [zero.copy(), zero.copy(), zero.copy()]
            args_p[which] += e
            args_m[which] -= e
            J[:, k] = (residual(*args_p, **kw) - residual(*args_m, **kw)) / (2 * JAC_STEP)
        jac.append(J)
    return residual(zero, zero, zero, **kw), jac  # value, [d/dq, d/dq', d/dq'']


@pytest.mark.parametrize("speed, radius, cant", CASES)
def test_body_terms_match_newton_euler_jacobians(speed, radius, cant):
    kw = dict(mass=CAR["mass"], inertia=CAR["inertia"], speed=speed, radius=radius, cant=cant,
              height=CAR["height"])
    M5, G5, K5, F5 = body_inertia_terms(CAR["mass"], CAR["inertia"], speed=speed,
                                        radius=radius, cant=cant, height=CAR["height"], g=G)
    r0, (Jq, Jqd, Jqdd) = _jacobians(**kw)
    roll, yaw, pitch = CAR["inertia"]
    atol = JAC_ATOL * np.array([CAR["mass"], CAR["mass"], yaw, roll, pitch])[:, None]  # per row
    for J, ref in ((Jqdd, M5), (Jqd, G5), (Jq, K5)):
        assert np.all(np.abs(J - ref) <= JAC_RTOL * np.abs(ref) + atol), (J - ref)
    assert np.all(np.abs(r0 + F5) <= VALUE_RTOL * np.abs(F5) + atol[:, 0]), r0 + F5
    # the frame terms are really exercised: the Omega^2 translation terms and the gyroscopic
    # roll-pitch coupling exceed the tolerance by orders of magnitude
    assert abs(K5[1, 1]) > 1e3 * atol[1, 0]
    assert abs(G5[3, 4]) > 1e3 * atol[3, 0]


def test_straight_track_is_plain_rigid_body():
    M5, G5, K5, F5 = body_inertia_terms(CAR["mass"], CAR["inertia"], speed=83.0,
                                        radius=math.inf, cant=0.0, height=2.0, g=G)
    np.testing.assert_array_equal(M5, np.diag(M5.diagonal()))
    np.testing.assert_array_equal(G5, 0.0)
    np.testing.assert_array_equal(K5, 0.0)
    np.testing.assert_allclose(F5, [-CAR["mass"] * G, 0, 0, 0, 0])
    # diagonal is (m, m, I_yaw, I_roll, I_pitch) in the DOF order (y, z, psi, phi, theta)
    roll, yaw, pitch = CAR["inertia"]
    np.testing.assert_array_equal(M5.diagonal(), [CAR["mass"], CAR["mass"], yaw, roll, pitch])


@pytest.mark.parametrize("radius", [2500.0, 300.0])
def test_balanced_cant_cancels_lateral_load(radius):
    v = 300 / 3.6
    cant = math.atan(v**2 / (radius * G))
    m, h = CAR["mass"], CAR["height"]
    _, _, _, F5 = body_inertia_terms(m, CAR["inertia"], speed=v, radius=radius, cant=cant,
                                     height=0.0, g=G)
    assert abs(F5[1]) < 1e-12 * m * G
    # at height H the CG runs on radius R - H sin(cant): residual m Omega^2 H s c
    _, _, _, F5 = body_inertia_terms(m, CAR["inertia"], speed=v, radius=radius, cant=cant,
                                     height=h, g=G)
    om2 = (v / radius) ** 2
    assert F5[1] == pytest.approx(m * om2 * h * math.sin(cant) * math.cos(cant), rel=1e-12)
    # normal load: m sqrt(g^2 + a^2) less the same height correction
    a = v**2 / radius
    assert -F5[0] == pytest.approx(m * math.hypot(G, a) - m * om2 * h * math.sin(cant) ** 2,
                                   rel=1e-12)


def test_uncanted_rotational_closed_forms():
    """Uncanted: K_roll = (I_y - I_p) Omega^2, K_pitch = (I_y - I_r) Omega^2, K_yaw = 0."""
    roll, yaw, pitch = CAR["inertia"]
    om = 83.0 / 2500.0
    I3, G3, K3, F3 = rotational_terms(CAR["inertia"], speed=83.0, radius=2500.0, cant=0.0)
    np.testing.assert_allclose(np.diag(K3), [(yaw - pitch) * om**2, 0.0,
                                             (yaw - roll) * om**2], rtol=1e-12)
    np.testing.assert_allclose(G3, -G3.T, atol=1e-12)
    # gyroscopic roll-pitch coupling, w0 = (0, -Omega, 0): G[phi, theta] = -Omega (I_r + I_p - I_y)
    assert G3[0, 2] == pytest.approx(-om * (roll + pitch - yaw), rel=1e-12)
    np.testing.assert_allclose(F3, 0.0, atol=1e-12)


def test_wheelset_terms_are_the_roll_subset():
    kw = dict(speed=83.0, radius=1000.0, cant=0.12, height=0.46, g=G)
    inertia = (915.0, 915.0, 140.0)
    M5, G5, K5, F5 = body_inertia_terms(1400.0, inertia, **kw)
    M3, G3, K3, F3 = wheelset_inertia_terms(1400.0, 915.0, yaw_inertia=915.0,
                                            pitch_inertia=140.0, **kw)
    rows = [0, 1, 3]
    for a, b in ((M3, M5), (G3, G5), (K3, K5)):
        np.testing.assert_allclose(a, b[np.ix_(rows, rows)], rtol=1e-14)
    np.testing.assert_allclose(F3, F5[rows], rtol=1e-14)
    # the default omits the yaw/pitch-inertia roll terms: bounded by Omega^2 |I_yaw - I_pitch|
    _, _, K3d, _ = wheelset_inertia_terms(1400.0, 915.0, **kw)
    assert abs(K3d[2, 2] - K3[2, 2]) <= (83.0 / 1000.0) ** 2 * (915.0 - 140.0)
