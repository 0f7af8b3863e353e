r"""Vehicle matrices in trajectory coordinates: Eq. (5) ``M q'' + C q' + K q = F + W lambda``.

Every body's coordinates are measured in its own trajectory frame, which sits on the track
centreline at the body's arc position ``s_front + offset`` and is canted by the cant angle
(y normal to the track plane, z lateral in it, toward the centre of curvature).  ``q = 0`` is
the undeformed reference configuration: all springs unstressed, the zero-length springs'
points coinciding *on straight track*.  Gravity is therefore a load in ``F`` and the static
sag is part of ``q``.

Contents of the matrices (derivation: ``docs/trajectory_inertia.md``):

* ``M``: body masses and principal inertias (constant on a constant curve);
* ``C``: suspension damping + the gyroscopic matrices ``G`` of the turning frame;
* ``K``: suspension stiffness + the frame's ``Omega^2`` terms (translation and rotation);
* ``F``: gravity, centrifugal force, the constant gyroscopic moments ``-w0 x I w0`` and the
  *curve-geometry preload* ``-sum_j k_j e0_j B_j^T``.

Springs (``Car3D.suspension()``): a point ``a = (a_x, a_y, a_z)`` of a body with DOFs
``(y, z, psi, phi, theta)`` moves by ``delta = (0, y, z) + alpha x a`` with
``alpha = (phi, psi, theta)``, i.e. ``B(a) q``; the deflection along axis j of ``body_a``'s frame
is ``e_j = dir_j . (B_b(point_b) q_b - B_a(point_a) q_a) + e0_j``.  Both displacements are taken
in their own body's frame without the relative frame rotation ``Delta s / R`` (<= 4e-3 rad for
a 20 m car on R = 5000 m): the straight-track suspension matrices of the paper (its ref. [45]),
which make the internal spring forces exactly self-equilibrated in the summed lateral rows.

Curve-geometry preload ``e0``: at ``q = 0`` on a curve the two points of a spring no longer
coincide (a straight car body's pivots lie outside the arc through the bogie centres by the
sagitta ``l_c^2 / (2R)``; the bogies are yawed by ``+-l_c/R`` relative to the body; likewise
wheelsets vs bogie).  ``e0`` is computed exactly from the plan geometry: both points placed on
the circle of the track radius with their bodies' frames, their difference expressed in
``body_a``'s frame.  Switch it off with ``curve_geometry=False`` (then the matrices are those of
a model that ignores it, as a linear trajectory model with constant spring matrices may).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from vbi_exudyn.assembly.trajectory import (
    body_inertia_terms,
    canted_axes,
    skew,
    vertical_inertia_terms,
    wheelset_inertia_terms,
)
from vbi_exudyn.specs._validate import Problems
from vbi_exudyn.specs.vehicle import CAR3D_BODIES, Car3D, HalfCar, MovingForce, SprungMass
from vbi_exudyn.units import STANDARD_GRAVITY

#: Contact kinds (same strings as :mod:`vbi_exudyn.assembly.contact`)
KIND_3D = "3d"
KIND_VERTICAL = "vertical"

#: [m] reference height of the lumped masses of SprungMass / HalfCar above the rail plane:
#: these models have no geometry, so their masses sit on the track centreline (the height only
#: enters the tiny m Omega^2 H sin^2(cant) term of the vertical load, < 1e-5 g at 300 km/h)
LUMPED_HEIGHT = 0.0

#: [rad] largest cant accepted: railway cants are below 0.15 rad (180 mm over 1.5 m); beyond
#: pi/4 the small-angle reading of "vertical" and "lateral" DOFs stops making sense
MAX_CANT = math.pi / 4

#: DOF names of the rigid bodies of a Car3D
_BODY_DOFS = ("y", "z", "psi", "phi", "theta")
_WHEELSET_DOFS = ("y", "z", "phi")
#: a wheelset's DOFs with creep (``Scenario.creep``): its yaw about y becomes a DOF, appended
_WHEELSET_DOFS_YAW = ("y", "z", "phi", "psi")


@dataclass(frozen=True)
class WheelsetContact:
    """Contacts of one wheelset (or wheel) with the rail, vehicle side (Eqs. 7-8).

    Attributes
    ----------
    offset
        [m] arc position relative to the vehicle's FRONT axle (0 for the front one, < 0 behind).
    kind
        ``"3d"``: columns [N_right (+Z^t wheel), N_left, T]; ``"vertical"``: one normal at the
        track centreline.
    W
        (n_dof, n_c) vehicle-side direction matrix; for ``"3d"`` the wheelset's [y, z, phi]
        rows are ``[[1, 1, 0], [0, 0, 1], [-l_a, l_a, -r_w]]``.
    half_gauge, wheel_radius
        [m] l_a and r_w (0 for ``"vertical"`` contacts).
    """

    offset: float
    kind: str
    W: NDArray
    half_gauge: float
    wheel_radius: float


@dataclass(frozen=True)
class VehicleModel:
    """Linear vehicle model on a constant curve: ``M q'' + C q' + K q = F + sum W lambda``.

    Attributes
    ----------
    spec
        The vehicle spec it was built from.
    n_dof, dof_names
        Number and names (``"car.y"`` ... ``"wheelset4.phi"``) of the DOFs.
    M, C, K : (n_dof, n_dof) arrays
        [kg | kg m^2], [N s/m ...], [N/m ...]; C includes the gyroscopic terms, K the frame's
        Omega^2 terms (K is not exactly symmetric on a curve).
    F : (n_dof,) array
        [N | N m] gravity + centrifugal + constant gyroscopic moments + curve-geometry preload
        + (Car3D, turned axes) ``extras["turned_axes_force"]`` K_T q0, which keeps the static
        state q0 the equilibrium of the model with the turned-axes tangent K_T in K.
    wheelsets
        Contacts, front first.
    point_loads
        MovingForce only: ``(offset [m], axle load [N])`` per axle; empty otherwise.
    body_slices
        Body name -> slice of its DOFs.
    total_mass
        [kg] (MovingForce: total load / g).
    speed, radius, cant
        [m/s], [m], [rad] the conditions the matrices hold for.
    extras
        Diagnostics; Car3D: ``"spring_preloads"``, spring name -> e0 (3,) [m] in body_a axes;
        ``"preload_stiffness"``, ``"turned_axes_stiffness"`` (n, n) and ``"turned_axes_force"``
        (n,) when included.
    """

    spec: object
    n_dof: int
    dof_names: tuple[str, ...]
    M: NDArray
    C: NDArray
    K: NDArray
    F: NDArray
    wheelsets: tuple[WheelsetContact, ...]
    point_loads: tuple[tuple[float, float], ...]
    body_slices: dict[str, slice]
    total_mass: float
    speed: float = 0.0
    radius: float = math.inf
    cant: float = 0.0
    extras: dict = field(default_factory=dict)

    @property
    def W(self) -> NDArray:
        """(n_dof, n_c) all contact columns, wheelsets in order (the lambda ordering)."""
        if not self.wheelsets:
            return np.zeros((self.n_dof, 0))
        return np.hstack([w.W for w in self.wheelsets])


# ---------------------------------------------------------------------------------------------
# plan geometry


def track_frame(s: float, *, radius: float, cant: float) -> tuple[NDArray, NDArray]:
    """Track point and canted trajectory axes at arc length ``s`` of a right-hand circle.

    The circle starts at the origin heading +X, centre at (0, 0, R).

    Returns
    -------
    P : (3,) array
        [m] centreline point in inertial X, Y, Z.
    A : (3, 3) array
        columns = body axes (x tangent, y = n normal, z = t lateral) in inertial coordinates.
    """
    n, t = canted_axes(cant)
    A_cant = np.column_stack([[1.0, 0.0, 0.0], n, t])
    if math.isinf(radius):
        return np.array([s, 0.0, 0.0]), A_cant
    b = s / radius
    P = np.array([radius * math.sin(b), 0.0, 2.0 * radius * math.sin(0.5 * b) ** 2])
    R_plan = np.array([[math.cos(b), 0.0, -math.sin(b)], [0.0, 1.0, 0.0],
                       [math.sin(b), 0.0, math.cos(b)]])
    return P, R_plan @ A_cant


def reference_point(offset: float, height: float, point: tuple[float, float, float], *,
                    radius: float, cant: float) -> NDArray:
    """[m] inertial position at q = 0 of ``point`` on a body whose frame sits at ``offset``."""
    P, A = track_frame(offset, radius=radius, cant=cant)
    return P + A @ (np.asarray(point, dtype=float) + np.array([0.0, height, 0.0]))


def spring_preload(spec: Car3D, spring, *, radius: float, cant: float) -> NDArray:
    """Curve-geometry deflection ``e0`` (3,) [m] of one spring at q = 0, in body_a's frame axes.

    Zero on straight track; on a curve of radius R it is of order ``l^2 / (2R)`` laterally and
    ``b l / R`` longitudinally (module docstring).
    """
    layout = spec.body_layout()
    (xa, ha), (xb, hb) = layout[spring.body_a], layout[spring.body_b]
    ra = reference_point(xa, ha, spring.point_a, radius=radius, cant=cant)
    rb = reference_point(xb, hb, spring.point_b, radius=radius, cant=cant)
    _, A_a = track_frame(xa, radius=radius, cant=cant)
    return A_a.T @ (rb - ra)


def point_matrix(point: tuple[float, float, float], *, wheelset: bool = False,
                 yaw: bool = False) -> NDArray:
    """Displacement of a body point per body DOF, ``delta = B q_body``: (3, 5), (3, 3) or
    (3, 4).

    DOFs ``(y, z, psi, phi, theta)`` (``(y, z, phi)`` for a wheelset, ``(y, z, phi, psi)`` for
    a wheelset with yaw, ``yaw=True``, creep); ``delta = (0, y, z) + alpha x a`` with
    ``alpha = (phi, psi, theta)``: ``dx = psi a_z - theta a_y``,
    ``dy = y + theta a_x - phi a_z``, ``dz = z + phi a_y - psi a_x`` (Eq. 8 at the contact).
    """
    ax, ay, az = (float(v) for v in point)
    if wheelset and yaw:
        return np.array([[0.0, 0.0, 0.0, az], [1.0, 0.0, -az, 0.0], [0.0, 1.0, ay, -ax]])
    if wheelset:
        return np.array([[0.0, 0.0, 0.0], [1.0, 0.0, -az], [0.0, 1.0, ay]])
    return np.array([[0.0, 0.0, az, 0.0, -ay],
                     [1.0, 0.0, 0.0, -az, ax],
                     [0.0, 1.0, -ax, ay, 0.0]])


def wheelset_direction_block(half_gauge: float, wheel_radius: float, *,
                             yaw: bool = False) -> NDArray:
    """Eq. (8): (3, 3) rows [y, z, phi], columns [N_right, N_left, T]; with ``yaw`` (creep)
    the (4, 3) block with the yaw row [psi] = 0 (no contact force turns the wheelset about y
    through these columns: the creep's yaw moment is a force of its own)."""
    block = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0],
                      [-half_gauge, half_gauge, -wheel_radius]])
    return np.vstack([block, np.zeros((1, 3))]) if yaw else block


# ---------------------------------------------------------------------------------------------
# assembly


def _check_conditions(speed: float, radius: float, cant: float, g: float) -> None:
    p = Problems("assemble_vehicle")
    p.non_negative("speed", speed)
    if not (isinstance(radius, (int, float)) and radius > 0.0 and not math.isnan(radius)):
        p.add("radius", radius, "must be > 0 [m]; use math.inf for straight track")
    p.in_range("cant", cant, -MAX_CANT, MAX_CANT, "railway cants are small angles [rad]")
    p.positive("g", g)
    p.raise_if_any()


def assemble_vehicle(spec: object, *, speed: float, radius: float, cant: float,
                     gravity: bool = True, g: float = STANDARD_GRAVITY,
                     curve_geometry: bool = True, preload_stiffness: bool = True,
                     turned_axes: bool = True, wheelset_yaw: bool = False) -> VehicleModel:
    """Build the linear vehicle model of Eq. (5) on a curve of constant radius and cant.

    Parameters
    ----------
    spec
        ``MovingForce``, ``SprungMass``, ``HalfCar`` or ``Car3D``.
    speed
        [m/s] constant forward speed.
    radius
        [m] radius of the TRACK centreline, ``math.inf`` for straight track.
    cant
        [rad] cant angle (positive = outer rail higher).
    gravity, g
        Include gravity in F; [m/s^2] its value.
    curve_geometry
        Car3D only: include the exact curve-geometry preload of the springs in F.
    preload_stiffness
        Car3D only: add the geometric stiffness of the static spring forces
        (:func:`preload_stiffness`), linearising about the loaded equilibrium; False gives the
        paper's unloaded-spring K^V.
    turned_axes
        Car3D with ``preload_stiffness``: the spring axes are turned by body_a's static rotation
        at the equilibrium the model is linearised about (:func:`turned_axes_stiffness`).  False
        linearises about an unrotated state (the sudden entry from straight track starts with
        no roll: there its axes are not turned).
    wheelset_yaw
        Car3D only: each wheelset gets its yaw ``psi`` as a fourth DOF (creep,
        ``Scenario.creep``): the 31-DOF car, the primary springs acting on the yaw through
        the axle boxes at +-``primary_half_spacing``, the yaw inertia
        ``Car3D.wheelset_yaw_inertia``.  False (default): the paper's 27 DOFs, unchanged.

    Returns
    -------
    VehicleModel
    """
    _check_conditions(speed, radius, cant, g)
    cond = dict(speed=float(speed), radius=float(radius), cant=float(cant), g=float(g),
                gravity=bool(gravity))
    if isinstance(spec, Car3D):
        return _assemble_car3d(spec, curve_geometry=curve_geometry,
                               preload_stiffness=preload_stiffness, turned_axes=turned_axes,
                               wheelset_yaw=wheelset_yaw, **cond)
    if wheelset_yaw:
        raise ValueError(f"assemble_vehicle: `wheelset_yaw` needs a Car3D, not a "
                         f"{type(spec).__name__}")
    if isinstance(spec, SprungMass):
        return _assemble_sprung_mass(spec, **cond)
    if isinstance(spec, HalfCar):
        return _assemble_half_car(spec, **cond)
    if isinstance(spec, MovingForce):
        return _assemble_moving_force(spec, **cond)
    raise TypeError(f"assemble_vehicle: `spec` of type {type(spec).__name__} is not a vehicle "
                    "spec; give a MovingForce, SprungMass, HalfCar or Car3D")


def _assemble_car3d(spec: Car3D, *, speed, radius, cant, g, gravity, curve_geometry,
                    preload_stiffness=True, turned_axes=True,
                    wheelset_yaw=False) -> VehicleModel:
    if wheelset_yaw and spec.wheelset_yaw_inertia is None:
        raise ValueError("`Car3D.wheelset_yaw_inertia` = None: the wheelset yaw DOF (creep) "
                         "needs it; give it in kg m^2")
    layout = spec.body_layout()
    slices, names, start = {}, [], 0
    ws_dofs = _WHEELSET_DOFS_YAW if wheelset_yaw else _WHEELSET_DOFS
    for body in CAR3D_BODIES:
        dofs = ws_dofs if body.startswith("wheelset") else _BODY_DOFS
        slices[body] = slice(start, start + len(dofs))
        names.extend(f"{body}.{d}" for d in dofs)
        start += len(dofs)
    n = start
    M, C, K, F = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros(n)
    frame = dict(speed=speed, radius=radius, cant=cant, g=g, gravity=gravity)
    for body in CAR3D_BODIES:  # Eqs. (1)-(4): inertia in the trajectory frame
        sl, height = slices[body], layout[body][1]
        if body == "car":
            Mb, Gb, Kb, Fb = body_inertia_terms(spec.car_mass, spec.car_inertia, height=height,
                                                **frame)
        elif body.startswith("bogie"):
            Mb, Gb, Kb, Fb = body_inertia_terms(spec.bogie_mass, spec.bogie_inertia,
                                                height=height, **frame)
        else:
            Mb, Gb, Kb, Fb = wheelset_inertia_terms(spec.wheelset_mass,
                                                    spec.wheelset_roll_inertia, height=height,
                                                    **frame)
            if wheelset_yaw:  # the yaw row: its inertia; the turning frame's O(Omega^2 I)
                # terms (< 1 N m/rad, as those the roll row omits) are left out
                sl = slice(sl.start, sl.start + 3)
                M[sl.stop, sl.stop] += spec.wheelset_yaw_inertia
        M[sl, sl] += Mb
        C[sl, sl] += Gb
        K[sl, sl] += Kb
        F[sl] += Fb
    preloads, springs = {}, []
    for spring in spec.suspension():  # suspension: K, C and the curve-geometry preload
        B = np.zeros((3, n))
        # body_b's coordinates live in its own trajectory frame; like the paper's K^V we take
        # them as if in body_a's axes (the frames differ by the yaw (s_b - s_a)/R <= 4e-3)
        B[:, slices[spring.body_b]] += point_matrix(
            spring.point_b, wheelset=spring.body_b.startswith("wheelset"), yaw=wheelset_yaw)
        B[:, slices[spring.body_a]] -= point_matrix(
            spring.point_a, wheelset=spring.body_a.startswith("wheelset"), yaw=wheelset_yaw)
        k, c = np.asarray(spring.stiffness), np.asarray(spring.damping)
        K += B.T @ (k[:, None] * B)
        C += B.T @ (c[:, None] * B)
        e0 = np.zeros(3)
        if curve_geometry:
            e0 = spring_preload(spec, spring, radius=radius, cant=cant)
            preloads[spring.name] = e0
            F -= B.T @ (k * e0)
        springs.append((spring, B, k, e0))
    wheelsets = []
    for i in range(4):
        body = f"wheelset{i + 1}"
        W = np.zeros((n, 3))
        W[slices[body], :] = wheelset_direction_block(spec.half_gauge, spec.wheel_radius,
                                                      yaw=wheelset_yaw)
        wheelsets.append(WheelsetContact(offset=layout[body][0], kind=KIND_3D, W=W,
                                         half_gauge=spec.half_gauge,
                                         wheel_radius=spec.wheel_radius))
    extras = {"spring_preloads": preloads}
    if preload_stiffness:
        W_all = np.hstack([w.W for w in wheelsets])
        K_G = _preload_stiffness_fixed_point(K, F, W_all, springs, slices, n)
        K = K + K_G
        extras["preload_stiffness"] = K_G
        if turned_axes:  # linearised about q0: the tangent term plus the force that keeps q0
            q0 = _constrained_static(K, F, W_all)
            K_T = turned_axes_stiffness(springs, slices, q0, n)
            K, F = K + K_T, F + K_T @ q0
            extras["turned_axes_stiffness"], extras["turned_axes_force"] = K_T, K_T @ q0
    return VehicleModel(spec=spec, n_dof=n, dof_names=tuple(names), M=M, C=C, K=K, F=F,
                        wheelsets=tuple(wheelsets), point_loads=(), body_slices=slices,
                        total_mass=spec.total_mass, speed=speed, radius=radius, cant=cant,
                        extras=extras)


#: [-] relative change of the static equilibrium at which the preload-stiffness iteration stops
PRELOAD_ITERATION_TOLERANCE = 1e-12
#: [-] most Newton iterations (it converges quadratically: 4-5 reach 1e-12 for the default car)
PRELOAD_ITERATION_MAX = 60


def rotation_map(body: str, sl: slice, n: int) -> NDArray:
    """(3, n): the small rotation vector alpha = (phi, psi, theta) of ``body`` from its DOFs."""
    H = np.zeros((3, n))
    if body.startswith("wheelset"):  # [y, z, phi]: roll only, yaw and pitch tied to the track
        H[0, sl.start + 2] = 1.0
        if sl.stop - sl.start == len(_WHEELSET_DOFS_YAW):  # [y, z, phi, psi]: and yaw (creep)
            H[1, sl.start + 3] = 1.0
    else:  # [y, z, psi, phi, theta]
        H[0, sl.start + 3], H[1, sl.start + 2], H[2, sl.start + 4] = 1.0, 1.0, 1.0
    return H


def preload_stiffness(springs, slices: dict, q0: NDArray, n: int) -> NDArray:
    r"""Geometric stiffness of the spring preloads about the static state ``q0``, (n, n).

    The paper's K^V is the stiffness of unloaded linear springs.  About the loaded static
    equilibrium, the same multibody model (a zero-length spring with stiffness along body_a's
    axes, force f_B = -R_A K R_A^T (p_b - p_a) on body_b at its point b, opposite on body_a at a,
    which is what Exudyn's rigid-body spring-damper computes) has two more first-order terms:

    * the lever arms of the preload rotate with the bodies: dM_B = [f0 x][b x] alpha_B,
      dM_A = -[f0 x][a x] alpha_A (the car body's weight acting above its secondary springs
      gives the familiar destabilising roll moment m g h_cs phi);
    * the spring axes rotate with body_a: df_B = -([f0 x] + K [Delta0 x]) alpha_A, zero for an
      isotropic spring.

    Both are bilinear in (static force or deflection) x rotation, so the same matrix also gives
    the equilibrium exactly to that order (:func:`_preload_stiffness_fixed_point`).  The third
    tangent term, the axes already turned by the static rotation, is
    :func:`turned_axes_stiffness`.

    f0 = -K Delta0 is each spring's static force on body_b, Delta0 = B q0 + e0 its static
    deflection.  The generalised forces Q give K_G = -dQ/dq; K_G is not symmetric.
    """
    K_G = np.zeros((n, n))
    for spring, B, k, e0 in springs:  # every vector in body_a's axes
        K_G += _spring_preload_stiffness(spring, slices, n, B, k, B @ q0 + e0)
    return K_G


def _spring_preload_stiffness(spring, slices: dict, n: int, B: NDArray, k: NDArray,
                              delta0: NDArray) -> NDArray:
    """One spring's term of :func:`preload_stiffness` for its static deflection ``delta0`` (3,)
    in body_a's axes, (n, n); linear in ``delta0`` (f0 = -k delta0)."""
    f0 = -k * delta0
    Ha = rotation_map(spring.body_a, slices[spring.body_a], n)
    Hb = rotation_map(spring.body_b, slices[spring.body_b], n)
    a, b = np.asarray(spring.point_a, float), np.asarray(spring.point_b, float)
    T = -(skew(f0) + k[:, None] * skew(delta0))
    return (Ha.T @ skew(f0) @ skew(a) @ Ha - Hb.T @ skew(f0) @ skew(b) @ Hb
            - B.T @ T @ Ha)


class _PreloadStiffnessMap:
    """:func:`preload_stiffness` as the linear map it is: K_G(q0) = sum_j delta0_j D_j with
    delta0 = B q0 + e0 the stacked static deflections (3 per spring) and D_j the term of a unit
    deflection (f0 = -k_c e_c, delta0 = e_c in ``_spring_preload_stiffness``), tabulated once
    for every spring in one batched pass; each evaluation is then one product, and the fixed
    point of :func:`_preload_stiffness_fixed_point` costs a solve per iteration."""

    def __init__(self, springs, slices: dict, n: int) -> None:
        S = len(springs)
        self.n = n
        self.B = np.vstack([B for _, B, _, _ in springs])  # (3 S, n)
        self.e0 = np.concatenate([e0 for _, _, _, e0 in springs])  # (3 S,)
        B = self.B.reshape(S, 3, n)
        k = np.array([kk for _, _, kk, _ in springs], dtype=float).reshape(S, 3)
        Ha = np.array([rotation_map(sp.body_a, slices[sp.body_a], n) for sp, *_ in springs])
        Hb = np.array([rotation_map(sp.body_b, slices[sp.body_b], n) for sp, *_ in springs])
        Sa = _skew_batch(np.array([sp.point_a for sp, *_ in springs], dtype=float))  # (S, 3, 3)
        Sb = _skew_batch(np.array([sp.point_b for sp, *_ in springs], dtype=float))
        E = _skew_batch(np.eye(3))  # [e_c x], (c, 3, 3)
        f0 = -k[:, :, None, None] * E[None]  # [f0 x] of a unit deflection e_c, (S, c, 3, 3)
        lever = (np.swapaxes(Ha, 1, 2)[:, None] @ (f0 @ Sa[:, None]) @ Ha[:, None]
                 - np.swapaxes(Hb, 1, 2)[:, None] @ (f0 @ Sb[:, None]) @ Hb[:, None])
        T = f0 + k[:, None, :, None] * E[None]  # -T of ``_spring_preload_stiffness``
        axes = np.swapaxes(B, 1, 2)[:, None] @ T @ Ha[:, None]
        self.D = (lever + axes).reshape(3 * S, n * n)

    def __call__(self, q0: NDArray) -> NDArray:
        """K_G (n, n) about the static state ``q0`` (n,)."""
        return ((self.B @ q0 + self.e0) @ self.D).reshape(self.n, self.n)


def _skew_batch(w: NDArray) -> NDArray:
    """``skew`` of each row of ``w`` (m, 3): (m, 3, 3)."""
    out = np.zeros(w.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = w[..., 2], -w[..., 1], w[..., 0]
    return out


def turned_axes_stiffness(springs, slices: dict, q0: NDArray, n: int) -> NDArray:
    r"""Tangent stiffness of the spring axes turned by body_a's static rotation alpha_A0, (n, n).

    About the static state q0 (the car body rolls 0.05-0.2 rad on an uncanted curve) a further
    deflection d Delta meets the stiffness R0 K R0^T = K + [alpha_A0 x] K - K [alpha_A0 x]
    + O(alpha^2): an anisotropic spring couples its directions,
    df_B = -([alpha_A0 x] K - K [alpha_A0 x]) d Delta.  It is the tangent of the same bilinear
    term (rotation x deflection) whose secant the preload stiffness already puts into the
    equilibrium, so it may only act on the motion ABOUT q0: the model adds it with the force
    K_T q0 that keeps q0 its equilibrium (``_assemble_car3d``).
    """
    K_T = np.zeros((n, n))
    for spring, B, k, _e0 in springs:
        S0 = skew(rotation_map(spring.body_a, slices[spring.body_a], n) @ q0)
        K_T += B.T @ (S0 @ np.diag(k) - np.diag(k) @ S0) @ B
    return K_T


def _preload_stiffness_fixed_point(K, F, W, springs, slices, n) -> NDArray:
    """K_G consistent with the equilibrium it is linearised about: the fixed point
    (K + K_G(q0)) q0 - W lam = F, W^T q0 = 0, solved by Newton's method from the unloaded-spring
    equilibrium.  K_G(q) is affine in q (``_PreloadStiffnessMap``), so the tangent of K_G(q) q is
    K + K_G(q) + J(q) with J[:, l] = sum_j (D_j q) B_jl: a few iterations reach the tolerance
    that the plain iteration q_{i+1} = (K + K_G(q_i))^-1 ... reached in ~45 (it contracts by
    ~0.55 per iteration for the default car)."""
    preload = _PreloadStiffnessMap(springs, slices, n)
    A, rhs = _constrained_system(K, F, W)
    x = np.linalg.solve(A, rhs)  # [q; lam] with K_G = 0
    D = preload.D.reshape(-1, n, n)
    for _ in range(PRELOAD_ITERATION_MAX):
        q = x[:n]
        K_G = preload(q)
        A[:n, :n] = K + K_G
        residual = A @ x - rhs
        A[:n, :n] += (D @ q).T @ preload.B  # + J(q), the tangent of K_G(q) q
        dx = np.linalg.solve(A, residual)
        x -= dx
        if np.max(np.abs(dx[:n])) <= PRELOAD_ITERATION_TOLERANCE * max(np.max(np.abs(x[:n])), 1.0):
            return preload(x[:n])
    raise RuntimeError(f"preload stiffness: Newton did not reach {PRELOAD_ITERATION_TOLERANCE:g} "
                       f"in {PRELOAD_ITERATION_MAX} iterations (a vehicle this soft under its "
                       "static load has no nearby equilibrium)")


def _constrained_system(K: NDArray, F: NDArray, W: NDArray) -> tuple[NDArray, NDArray]:
    """[[K, -W], [W^T, 0]] and [F; 0] of the static equilibrium on rigid track."""
    n, m = W.shape
    return np.block([[K, -W], [W.T, np.zeros((m, m))]]), np.concatenate([F, np.zeros(m)])


def _constrained_static(K: NDArray, F: NDArray, W: NDArray) -> NDArray:
    """q of [[K, -W], [W^T, 0]] [q; lam] = [F; 0] (rigid track)."""
    A, rhs = _constrained_system(K, F, W)
    return np.linalg.solve(A, rhs)[:K.shape[0]]


def _vertical_model(spec, masses, K_susp, C_susp, contacts, names, slices, *,
                    speed, radius, cant, g, gravity, rot_inertia=None) -> VehicleModel:
    """Shared assembly of the vertical-only vehicles (sprung mass, half car)."""
    n = len(names)
    M, K, F = np.zeros((n, n)), np.array(K_susp, dtype=float), np.zeros(n)
    for i, m in masses.items():
        mi, ki, fi = vertical_inertia_terms(m, speed=speed, radius=radius, cant=cant,
                                            height=LUMPED_HEIGHT, g=g, gravity=gravity)
        M[i, i], F[i] = mi, fi
        K[i, i] += ki
    if rot_inertia is not None:  # pitch: no frame terms (see _assemble_half_car)
        i, inertia = rot_inertia
        M[i, i] = inertia
    wheelsets = []
    for offset, row in contacts:
        W = np.zeros((n, 1))
        W[row, 0] = 1.0
        wheelsets.append(WheelsetContact(offset=offset, kind=KIND_VERTICAL, W=W, half_gauge=0.0,
                                         wheel_radius=0.0))
    return VehicleModel(spec=spec, n_dof=n, dof_names=tuple(names), M=M,
                        C=np.array(C_susp, dtype=float), K=K, F=F, wheelsets=tuple(wheelsets),
                        point_loads=(), body_slices=slices, total_mass=spec.total_mass,
                        speed=speed, radius=radius, cant=cant)


def _assemble_sprung_mass(spec: SprungMass, **cond) -> VehicleModel:
    """DOFs [y_body, y_wheel]; spring deflection y_wheel - y_body; contact at the wheel."""
    k, c = spec.stiffness, spec.damping
    K_s = np.array([[k, -k], [-k, k]])
    C_s = np.array([[c, -c], [-c, c]])
    return _vertical_model(spec, {0: spec.body_mass, 1: spec.wheel_mass}, K_s, C_s,
                           [(0.0, 1)], ("body.y", "wheel.y"),
                           {"body": slice(0, 1), "wheel": slice(1, 2)}, **cond)


def _assemble_half_car(spec: HalfCar, **cond) -> VehicleModel:
    """DOFs [y_body, theta_body, y_wheel1, y_wheel2].

    Spring i deflection ``y_wi - (y_b + theta x_i)`` with x_1 = +L, x_2 = -L.  The frame's
    rotational terms of the pitch DOF need the roll and yaw inertia, which a half car lacks:
    with only I_pitch they vanish (``K_r[theta, theta] = (I_yaw - I_roll) Omega^2 cos^2``), so
    the pitch row has no frame terms; the translations get the vertical curve terms.
    """
    L = spec.half_wheelbase
    K, C = np.zeros((4, 4)), np.zeros((4, 4))
    for x, wheel in ((L, 2), (-L, 3)):
        b = np.zeros(4)
        b[0], b[1], b[wheel] = -1.0, -x, 1.0
        K += spec.stiffness * np.outer(b, b)
        C += spec.damping * np.outer(b, b)
    return _vertical_model(spec, {0: spec.body_mass, 2: spec.wheel_mass, 3: spec.wheel_mass},
                           K, C, [(0.0, 2), (-2.0 * L, 3)],
                           ("body.y", "body.theta", "wheel1.y", "wheel2.y"),
                           {"body": slice(0, 2), "wheel1": slice(2, 3), "wheel2": slice(3, 4)},
                           rot_inertia=(1, spec.body_pitch_inertia), **cond)


def _assemble_moving_force(spec: MovingForce, *, speed, radius, cant, g, gravity
                           ) -> VehicleModel:
    """No DOFs; the axle loads are carried in ``point_loads`` (``gravity`` does not apply)."""
    empty = np.zeros((0, 0))
    loads = tuple(zip(spec.axle_offsets, spec.axle_loads, strict=True))
    return VehicleModel(spec=spec, n_dof=0, dof_names=(), M=empty, C=empty.copy(),
                        K=empty.copy(), F=np.zeros(0), wheelsets=(), point_loads=loads,
                        body_slices={}, total_mass=spec.total_load / g, speed=speed,
                        radius=radius, cant=cant)


# ---------------------------------------------------------------------------------------------
# rigid-track analyses


def static_equilibrium(model: VehicleModel) -> tuple[NDArray, NDArray]:
    """Static equilibrium on RIGID track of the model's curvature.

    Solves ``[[K, -W], [W^T, 0]] [q; lam] = [F; 0]`` (Eq. 5 with q'' = q' = 0 and the contact
    constraints W^T q = 0 of rigid, smooth rails).

    Returns
    -------
    q0 : (n_dof,) array
        Static displacements from the reference configuration.
    lambda0 : (n_c,) array
        [N] contact forces, wheelsets in order, each its columns (3d: [N_right, N_left, T]);
        normal forces positive in compression.  Empty for MovingForce.
    """
    W = model.W
    n, nc = W.shape
    if n == 0:
        return np.zeros(0), np.zeros(0)
    A = np.block([[model.K, -W], [W.T, np.zeros((nc, nc))]])
    sol = np.linalg.solve(A, np.concatenate([model.F, np.zeros(nc)]))
    return sol[:n], sol[n:]


def rigid_track_modes(model: VehicleModel) -> tuple[NDArray, NDArray]:
    """Undamped natural frequencies and mode shapes on rigid track (constraints W^T q = 0).

    The constrained DOFs are eliminated with a basis N of the null space of W^T
    (q = N r); the eigenproblem ``N^T K N r = omega^2 N^T M N r`` is solved (gyroscopic and
    damping terms ignored).

    Returns
    -------
    freqs : (n_free,) array
        [Hz] ascending.
    shapes : (n_dof, n_free) array
        Mode shapes in the vehicle DOFs, each normalised to max |q| = 1.
    """
    W = model.W
    N = scipy.linalg.null_space(W.T) if W.shape[1] else np.eye(model.n_dof)
    Kr, Mr = N.T @ model.K @ N, N.T @ model.M @ N
    w2, vec = scipy.linalg.eig(Kr, Mr)
    w2 = np.real(w2)
    order = np.argsort(w2)
    shapes = np.real(N @ vec[:, order])
    shapes /= np.abs(shapes).max(axis=0)
    return np.sqrt(np.clip(w2[order], 0.0, None)) / (2.0 * math.pi), shapes


__all__ = ["KIND_3D", "KIND_VERTICAL", "LUMPED_HEIGHT", "MAX_CANT", "VehicleModel",
           "WheelsetContact", "assemble_vehicle", "point_matrix", "reference_point",
           "rigid_track_modes", "spring_preload", "static_equilibrium", "track_frame",
           "wheelset_direction_block"]
