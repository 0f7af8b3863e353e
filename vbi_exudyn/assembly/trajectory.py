r"""Linearised inertia of a rigid body in a trajectory frame on a curve (paper Eqs. 1-6; Shabana).

The trajectory frame of a body follows the track centreline at constant speed ``v`` along a
circle of radius ``R`` turning right (centre on the +Z^t side) and is canted by ``phi_t`` about
the tangent.  In the uncanted frame (x tangent, Y up, Z^t toward the centre) the canted axes are

    n = (0, cos phi_t, sin phi_t)    (track normal, the body's y)
    t = (0, -sin phi_t, cos phi_t)   (in-plane lateral, the body's z)

and the frame turns at ``omega_t = -Omega e_Y``, ``Omega = v / R``.  Full derivation:
``docs/trajectory_inertia.md``.  Results (c = cos phi_t, s = sin phi_t):

Translation, CG at p = (H + y) n + z t from the track point (H = reference height):
absolute acceleration a = (v^2/R) e_Z + omega x (omega x p) + 2 omega x p' + p''.  The Coriolis
term is along x (not a DOF) and drops out; projecting m a = F on n and t gives

    m [y'', z''] + K_O [y, z] = F_t,     K_O = -m Omega^2 [[s^2, s c], [s c, c^2]]
    F_t = [-m g c - m (v^2/R) s + m Omega^2 H s^2,   m g s - m (v^2/R) c + m Omega^2 H s c]

Rotation, small relative rotation alpha = (phi, psi, theta) about (x, n, t), principal inertia
I = diag(I_roll, I_yaw, I_pitch), w0 = omega_t in body axes = -Omega (0, c, -s):
omega = w0 + alpha' + [w0 x] alpha, and Euler's equations linearise to

    I alpha'' + G alpha' + K_r alpha = M_ext - w0 x I w0
    G   = I [w0x] + [w0x] I - [(I w0)x]                  (skew: gyroscopic)
    K_r = ([w0x] I - [(I w0)x]) [w0x]                     (not symmetric in general)

Everything is mapped into the DOF order of the paper, ``[y, z, psi, phi, theta]``.  Wheelsets
have the DOFs ``[y, z, phi]``: their yaw and pitch follow the track frame and they do NOT spin
(no rotation about the axle in this model), so only the roll row of the rotational terms is
kept; it involves the yaw and pitch inertia only through ``Omega^2 (I_yaw - I_pitch)``, which we
omit unless given (for a 1400 kg wheelset at 300 km/h on R = 2500 m: < 1 N m/rad).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vbi_exudyn.units import STANDARD_GRAVITY

#: Positions of the rotation components (phi, psi, theta) in the 5-DOF order [y, z, psi, phi, theta]
_ROT_IN_DOF5 = (3, 2, 4)


def frame_rate(*, speed: float, radius: float) -> float:
    """[rad/s] turning rate ``Omega = v / R`` of the trajectory frame (0 on straight track)."""
    return 0.0 if math.isinf(radius) else speed / radius


def canted_axes(cant: float) -> tuple[NDArray, NDArray]:
    """Track normal ``n`` and in-plane lateral ``t`` in the uncanted (x, Y, Z^t) frame, (3,)."""
    c, s = math.cos(cant), math.sin(cant)
    return np.array([0.0, c, s]), np.array([0.0, -s, c])


def frame_rate_body(*, speed: float, radius: float, cant: float) -> NDArray:
    """Angular velocity of the trajectory frame in canted body axes, ``w0 = -Omega (0, c, -s)``."""
    om = frame_rate(speed=speed, radius=radius)
    return -om * np.array([0.0, math.cos(cant), -math.sin(cant)])


def skew(w: NDArray) -> NDArray:
    """Cross-product matrix ``[w x]`` (3, 3): ``skew(w) @ a == cross(w, a)``."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def translational_terms(mass: float, *, speed: float, radius: float, cant: float, height: float,
                        g: float = STANDARD_GRAVITY, gravity: bool = True
                        ) -> tuple[NDArray, NDArray, NDArray]:
    """Mass, stiffness and load of the CG translations ``[y, z]`` (see module docstring).

    Parameters
    ----------
    mass
        [kg] body mass.
    speed, radius, cant
        [m/s], [m] (``math.inf`` = straight), [rad] frame motion.
    height
        [m] reference height H of the CG above the track centreline along n.
    g, gravity
        [m/s^2] gravity and whether to include it.

    Returns
    -------
    M2, K2 : (2, 2) arrays
        [kg], [N/m]; ``K2 = -m Omega^2 [[s^2, s c], [s c, c^2]]``.
    F2 : (2,) array
        [N] gravity + centrifugal (+ height correction) along (n, t).
    """
    om = frame_rate(speed=speed, radius=radius)
    c, s = math.cos(cant), math.sin(cant)
    a_c = om * speed  # [m/s^2] centripetal acceleration v^2/R of the centreline point
    gg = g if gravity else 0.0
    M2 = mass * np.eye(2)
    K2 = -mass * om**2 * np.array([[s * s, s * c], [s * c, c * c]])
    F2 = mass * np.array([-gg * c - a_c * s + om**2 * height * s * s,
                          gg * s - a_c * c + om**2 * height * s * c])
    return M2, K2, F2


def rotational_terms(inertia_rpy: tuple[float, float, float], *, speed: float, radius: float,
                     cant: float) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Inertia, gyroscopic, stiffness and load of the rotations ``alpha = (phi, psi, theta)``.

    Parameters
    ----------
    inertia_rpy
        [kg m^2] principal inertia (roll about x, yaw about y, pitch about z).
    speed, radius, cant
        Frame motion as in :func:`translational_terms`.

    Returns
    -------
    I3, G3, K3 : (3, 3) arrays
        In the order (phi, psi, theta): I, G (skew), K_r (see module docstring).
    F3 : (3,) array
        [N m] ``-w0 x (I w0)``.
    """
    inertia = np.diag(np.asarray(inertia_rpy, dtype=float))
    w0 = frame_rate_body(speed=speed, radius=radius, cant=cant)
    W, Iw = skew(w0), skew(inertia @ w0)
    G3 = inertia @ W + W @ inertia - Iw
    K3 = (W @ inertia - Iw) @ W
    F3 = -np.cross(w0, inertia @ w0)
    return inertia, G3, K3, F3


def body_inertia_terms(mass: float, inertia_rpy: tuple[float, float, float], *, speed: float,
                       radius: float, cant: float, height: float, g: float = STANDARD_GRAVITY,
                       gravity: bool = True) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """5-DOF terms of a car body or bogie, DOFs ``[y, z, psi, phi, theta]`` (Eqs. 2-3).

    The equation of motion of the free body is ``M5 q'' + G5 q' + K5 q = F5 + (applied forces)``.

    Parameters
    ----------
    mass, inertia_rpy
        [kg], [kg m^2] (roll, yaw, pitch).
    speed, radius, cant, height, g, gravity
        As in :func:`translational_terms`.

    Returns
    -------
    M5, G5, K5 : (5, 5) arrays
    F5 : (5,) array
    """
    M2, K2, F2 = translational_terms(mass, speed=speed, radius=radius, cant=cant, height=height,
                                     g=g, gravity=gravity)
    I3, G3, K3, F3 = rotational_terms(inertia_rpy, speed=speed, radius=radius, cant=cant)
    M5, G5, K5, F5 = np.zeros((5, 5)), np.zeros((5, 5)), np.zeros((5, 5)), np.zeros(5)
    M5[:2, :2], K5[:2, :2], F5[:2] = M2, K2, F2
    r = list(_ROT_IN_DOF5)
    M5[np.ix_(r, r)], G5[np.ix_(r, r)], K5[np.ix_(r, r)], F5[r] = I3, G3, K3, F3
    return M5, G5, K5, F5


def wheelset_inertia_terms(mass: float, roll_inertia: float, *, speed: float, radius: float,
                           cant: float, height: float, g: float = STANDARD_GRAVITY,
                           gravity: bool = True, yaw_inertia: float = 0.0,
                           pitch_inertia: float = 0.0
                           ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """3-DOF terms of a non-spinning wheelset, DOFs ``[y, z, phi]`` (Eq. 2).

    Yaw and pitch of the wheelset are tied to the track frame, so only the roll row and column
    of the rotational terms remain (G vanishes: a 1x1 skew matrix).  ``yaw_inertia`` and
    ``pitch_inertia`` enter only the tiny roll terms ``Omega^2 (I_yaw - I_pitch) (c^2 - s^2)``
    and ``Omega^2 (I_yaw - I_pitch) s c``; the default 0 omits them (see module docstring).

    Returns
    -------
    M3, G3, K3 : (3, 3) arrays
    F3 : (3,) array
    """
    M2, K2, F2 = translational_terms(mass, speed=speed, radius=radius, cant=cant, height=height,
                                     g=g, gravity=gravity)
    I3, G3r, K3r, F3r = rotational_terms((roll_inertia, yaw_inertia, pitch_inertia), speed=speed,
                                         radius=radius, cant=cant)
    M3, G3, K3, F3 = np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3)
    M3[:2, :2], K3[:2, :2], F3[:2] = M2, K2, F2
    M3[2, 2], G3[2, 2], K3[2, 2], F3[2] = I3[0, 0], G3r[0, 0], K3r[0, 0], F3r[0]
    return M3, G3, K3, F3


def vertical_inertia_terms(mass: float, *, speed: float, radius: float, cant: float,
                           height: float, g: float = STANDARD_GRAVITY, gravity: bool = True
                           ) -> tuple[float, float, float]:
    """1-DOF terms ``(m, k, f)`` of a lumped mass moving only along the track normal ``y``.

    The ``y`` row of :func:`translational_terms`: the in-plane lateral force (``z`` row) has no
    DOF in a 2D vehicle and is carried by whatever keeps it on the curve.
    """
    M2, K2, F2 = translational_terms(mass, speed=speed, radius=radius, cant=cant, height=height,
                                     g=g, gravity=gravity)
    return float(M2[0, 0]), float(K2[0, 0]), float(F2[0])


__all__ = ["body_inertia_terms", "canted_axes", "frame_rate", "frame_rate_body", "rotational_terms",
           "skew", "translational_terms", "vertical_inertia_terms", "wheelset_inertia_terms"]
