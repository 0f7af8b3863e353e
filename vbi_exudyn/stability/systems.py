r"""Lateral models of wheelsets and bogies on rigid straight track, linear in creep.

Coordinates follow docs/conventions.md: a wheelset's lateral displacement ``y`` along +Z^t (to
the right of the direction of travel) and its yaw ``psi`` about +Y (up), so a positive yaw turns
the rolling direction toward -Z^t and pure rolling is ``dy/dt = -v psi``.  The wheel on the +Z^t
side rolls on r0 + gamma y, the other on r0 - gamma y (the creep spec's binding sign).

Creepages of the wheel on side s = +1 (+Z^t) or -1, linear in the small coordinates
(Garg & Dukkipati, *Dynamics of railway vehicle systems*, 1984, Ch. 5, written in our axes)::

    xi_x = s (l_a psi' / v - gamma y / r0)      longitudinal
    xi_y = y' / v + psi                         lateral (along the axle)
    phi  = psi' / v + s gamma / r0              spin (the tread's contact angle gamma)

and Kalker's linear law (our axes: Garg & Dukkipati's yaw about the downward normal is -psi)::

    F_x = -f11 xi_x,   F_y = -f22 xi_y + f23 phi,   M = -f23 xi_y - f33 phi.

The longitudinal forces give the wheelset the yaw moment sum s l_a F_x; the lateral
gravitational stiffness of a conical tread is W gamma / l_a (W = 2 Q the axle load: the
wheelset rolls by gamma y / l_a and tilts both contact normals with it).  The constant spin
s gamma / r0 gives equal and opposite lateral forces on the two wheels and drops out of the
linear law; under saturation it does not: it preloads each contact, and
:func:`saturated_tangent` linearises the saturated law there.  The roll moment of the creep
forces (the contacts lie r0 below the axle) shifts load between the wheels, whose tilted
normals then add ~r0 gamma / l_a = 3 % to the lateral force (:func:`load_transfer`, a factor
on each wheel's lateral creep force).  The yaw gravitational stiffness, zero for a cone on a
rail crown to first order, is left out.  Collected over the wheelsets, the creep terms are
``C_creep / v`` and ``K_creep``, and the equations of motion
are ``M q'' + (C_susp + C_creep / v) q' + (K_susp + K_creep) q = 0``.

Three systems (docs/lateral_stability.md):

* :func:`free_wheelset`: no suspension; at low speed its hunting is Klingel's kinematic motion,
  with inertia it is unstable at every speed (Wickens, *Fundamentals of rail vehicle dynamics*,
  2003, Sec. 4.2);
* :func:`sprung_wheelset`: Wickens' wheelset with lateral and yaw springs to a frame moving at v
  (the primary suspension of a Car3D, per wheelset);
* :func:`bogie`: a two-axle bogie frame (lateral, yaw) on its wheelsets (lateral, yaw) through the
  primary springs at the axle boxes, and to a car body moving at v without lateral motion through
  the secondary springs and dampers;
* :func:`whole_car`: the package's 27-DOF Car3D with a yaw per wheelset, the wheelsets' vertical
  and roll held by the rigid track (23 DOFs).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from vbi_exudyn.specs.creep import CreepContact, KalkerCoefficients
from vbi_exudyn.specs.vehicle import Car3D
from vbi_exudyn.units import STANDARD_GRAVITY


@dataclass(frozen=True)
class CreepScale:
    """Factors [-] on Kalker's coefficients in the linear equations: 1 = Kalker's linear law;
    :func:`saturated_tangent` gives the tangent of the saturated law at the running state."""

    longitudinal: float = 1.0  #: [-] on f11
    lateral: float = 1.0  #: [-] on f22 and f23 in the lateral force
    spin: float = 1.0  #: [-] on f23 and f33 in the spin moment


KALKER = CreepScale()


@dataclass(frozen=True)
class WheelsetDofs:
    """Where one wheelset's lateral displacement and yaw sit in the system's coordinates."""

    lateral: int  #: [-] index of y
    yaw: int  #: [-] index of psi


@dataclass(frozen=True)
class LateralSystem:
    """Mass, suspension and contact of a lateral model: ``q`` in ``dofs`` order, [m] or [rad]."""

    name: str  #: [-] label
    dofs: tuple[str, ...]  #: [-] coordinate names
    mass: np.ndarray  #: [kg, kg m^2] (n, n)
    damping: np.ndarray  #: [N s/m, N m s] (n, n) suspension damping
    stiffness: np.ndarray  #: [N/m, N m] (n, n) suspension stiffness
    wheelsets: tuple[WheelsetDofs, ...]  #: [-] the wheelsets in contact with the rails
    wheel_load: float  #: [N] static normal load Q of each wheel
    wheel_radius: float  #: [m] r0
    half_gauge: float  #: [m] l_a, half the lateral distance of the contact points
    contact: CreepContact  #: [-] conicity, friction, flange, spin
    creep: KalkerCoefficients  #: [N, N m, N m^2] Kalker's coefficients at the static wheel load
    #: [N/m] lateral gravitational stiffness of each wheelset (W gamma / l_a from the builders)
    lateral_gravity: float
    #: [-] factor on each wheel's lateral creep force for the normal loads' transfer by its
    #: roll moment (1 + r0 gamma / (l_a - r0 gamma) from the builders, :func:`load_transfer`)
    lateral_load_transfer: float
    creep_scale: CreepScale = KALKER  #: [-] factors on the coefficients (default Kalker's)

    @property
    def n(self) -> int:
        return len(self.dofs)

    def creep_damping(self) -> np.ndarray:
        """``C_creep`` [N s, N m s^2]: the creep forces' velocity terms are ``-C_creep q' / v``."""
        f, la, g = self.creep, self.half_gauge, self.creep_scale
        f23, f33 = (f.f23, f.f33) if self.contact.spin else (0.0, 0.0)
        lat = g.lateral * self.lateral_load_transfer
        c = np.zeros((self.n, self.n))
        for w in self.wheelsets:
            c[w.lateral, w.lateral] += 2 * f.f22 * lat
            c[w.lateral, w.yaw] += -2 * f23 * lat
            c[w.yaw, w.lateral] += 2 * f23 * g.spin
            c[w.yaw, w.yaw] += 2 * f.f11 * la**2 * g.longitudinal + 2 * f33 * g.spin
        return c

    def creep_stiffness(self) -> np.ndarray:
        """``K_creep`` [N/m, N m]: the creep and gravitational forces' displacement terms."""
        f, la, r0, gamma = self.creep, self.half_gauge, self.wheel_radius, self.contact.conicity
        g = self.creep_scale
        f23 = f.f23 if self.contact.spin else 0.0
        k = np.zeros((self.n, self.n))
        for w in self.wheelsets:
            k[w.lateral, w.lateral] += self.lateral_gravity
            k[w.lateral, w.yaw] += 2 * f.f22 * g.lateral * self.lateral_load_transfer
            k[w.yaw, w.lateral] += -2 * f.f11 * la * gamma / r0 * g.longitudinal
            k[w.yaw, w.yaw] += 2 * f23 * g.spin
        return k

    def matrices(self, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K) at ``speed`` [m/s]."""
        return (self.mass, self.damping + self.creep_damping() / speed,
                self.stiffness + self.creep_stiffness())

    def state_matrix(self, speed: float) -> np.ndarray:
        """A of x' = A x, x = [q, q'] (2n, 2n), at ``speed`` [m/s]."""
        m, c, k = self.matrices(speed)
        minv = np.linalg.inv(m)
        return np.block([[np.zeros((self.n, self.n)), np.eye(self.n)], [-minv @ k, -minv @ c]])

    def klingel_wavelength(self) -> float:
        """Klingel's kinematic wavelength 2 pi sqrt(r0 l_a / gamma) [m] of a free wheelset."""
        return 2 * np.pi * np.sqrt(self.wheel_radius * self.half_gauge / self.contact.conicity)


def spin_preload(system: LateralSystem) -> float:
    """u0 [-]: the share of the friction limit that the coned treads' constant spin takes on
    each wheel at rest.  The tread's contact angle gamma makes the spin creepage
    psi' / v + s gamma / r0 (module doc, before linearising); its constant part gives each wheel
    the lateral force s f23 gamma / r0, opposite on the two wheels, so u0 = f23 gamma /
    (r0 mu Q); 0 without spin or saturation."""
    c = system.contact
    if not c.spin or c.saturation == "linear":
        return 0.0
    return system.creep.f23 * c.conicity / (system.wheel_radius * c.friction * system.wheel_load)


def saturated_tangent(system: LateralSystem) -> LateralSystem:
    """The system linearised about its running state with the saturated creep law (Shen-
    Hedrick-Elkins, nonlinear.py) instead of Kalker's: at rest each wheel already carries the
    constant spin force (u0 = :func:`spin_preload`), so a small creepage meets the law's
    tangent there.  With F' = mu Q (u - u^2/3 + u^3/27) along the resultant and the secant
    factor s(u) = F'/F = 1 - u/3 + u^2/27 across it:

        lateral (along the preload):    dF'/dF = 1 - 2 u0/3 + u0^2/9,
        longitudinal (across it):       s(u0),
        spin moment:                    s(u0)

    (the spin moment's own constant part f33 gamma / r0, ~6 N m, times ds is left out: a yaw
    moment of 1e-4 m times the lateral force).  Kalker's law and spin-free contacts give 1."""
    u = spin_preload(system)
    secant = 1 - u / 3 + u * u / 27
    return dataclasses.replace(system, creep_scale=CreepScale(
        longitudinal=secant, lateral=1 - 2 * u / 3 + u * u / 9, spin=secant))


def load_transfer(wheel_radius: float, half_gauge: float, conicity: float) -> float:
    """Factor [-] on the lateral creep force of a wheelset held in roll by its two rails.

    The creep forces F act at the contacts, r0 below the axle: their roll moment -r0 F is
    carried by the normal loads, N_right - N_left = -r0 F / (l_a - r0 gamma) (the normals,
    tilted by the treads' slope, have the arm l_a - r0 gamma).  Tilted inward by gamma, they
    push the wheelset laterally by -gamma (N_right - N_left) = r0 gamma F / (l_a - r0 gamma):
    along F.  So the lateral force is F (1 + r0 gamma / (l_a - r0 gamma)), 3.1 % more for
    Zhai's wheelset on a 1/20 cone; a formulation whose normal forces come from the wheelset's
    roll equilibrium (both solvers) has it on its own.  The roll moments of the suspension on
    the wheelset are left out."""
    return 1 + wheel_radius * conicity / (half_gauge - wheel_radius * conicity)


def gravitational_stiffness(axle_load: float, conicity: float, half_gauge: float) -> float:
    """Lateral gravitational stiffness W gamma / l_a [N/m] of a conical tread (module doc)."""
    return axle_load * conicity / half_gauge


def static_wheel_load(car: Car3D) -> float:
    """Q [N]: the car's weight shared by its eight wheels."""
    total = car.car_mass + 2 * car.bogie_mass + 4 * car.wheelset_mass
    return total * STANDARD_GRAVITY / 8


def _contact(car: Car3D, contact: CreepContact, wheel_load: float | None) -> dict:
    q = static_wheel_load(car) if wheel_load is None else wheel_load
    return dict(wheel_load=q, wheel_radius=car.wheel_radius, half_gauge=car.half_gauge,
                contact=contact, creep=contact.coefficients(q, car.wheel_radius),
                lateral_gravity=gravitational_stiffness(2 * q, contact.conicity, car.half_gauge),
                lateral_load_transfer=load_transfer(car.wheel_radius, car.half_gauge,
                                                    contact.conicity))


def _yaw_inertia(car: Car3D, yaw_inertia: float | None) -> float:
    """The wheelset yaw inertia [kg m^2]: ``yaw_inertia`` if given, else the car's."""
    value = car.wheelset_yaw_inertia if yaw_inertia is None else yaw_inertia
    if value is None or not value > 0:
        raise ValueError(f"{car.name}: `wheelset_yaw_inertia` = {car.wheelset_yaw_inertia!r} "
                         "and no `yaw_inertia` given: a lateral model needs the wheelset's yaw "
                         "inertia [kg m^2] (dataclasses.replace(car, wheelset_yaw_inertia=...))")
    return float(value)


def free_wheelset(car: Car3D, contact: CreepContact, *, yaw_inertia: float | None = None,
                  wheel_load: float | None = None, mass_scale: float = 1.0) -> LateralSystem:
    """A wheelset on the rails alone: ``mass_scale`` scales its mass and yaw inertia (a small one
    approaches the massless limit in which it follows Klingel's motion exactly)."""
    mass = mass_scale * np.diag([car.wheelset_mass, _yaw_inertia(car, yaw_inertia)])
    zero = np.zeros((2, 2))
    return LateralSystem(name="free wheelset", dofs=("y", "psi"), mass=mass, damping=zero,
                         stiffness=zero, wheelsets=(WheelsetDofs(0, 1),),
                         **_contact(car, contact, wheel_load))


def primary_yaw_stiffness(car: Car3D) -> float:
    """k_psi = 2 k_x b_p^2 [N m/rad]: the longitudinal primary springs of a wheelset's two axle
    boxes at +-b_p."""
    return 2 * car.primary_stiffness[0] * car.primary_half_spacing**2


def sprung_wheelset(car: Car3D, contact: CreepContact, *, yaw_inertia: float | None = None,
                    wheel_load: float | None = None, lateral_stiffness: float | None = None,
                    yaw_stiffness: float | None = None) -> LateralSystem:
    """Wickens' wheelset: lateral and yaw springs to a frame moving at v (default: the car's
    primary suspension of one wheelset, 2 k_z and 2 k_x b_p^2)."""
    ky = 2 * car.primary_stiffness[2] if lateral_stiffness is None else lateral_stiffness
    kpsi = primary_yaw_stiffness(car) if yaw_stiffness is None else yaw_stiffness
    cy, cx = 2 * car.primary_damping[2], car.primary_damping[0]
    return LateralSystem(
        name="sprung wheelset", dofs=("y", "psi"),
        mass=np.diag([car.wheelset_mass, _yaw_inertia(car, yaw_inertia)]),
        damping=np.diag([cy, 2 * cx * car.primary_half_spacing**2]),
        stiffness=np.diag([ky, kpsi]), wheelsets=(WheelsetDofs(0, 1),),
        **_contact(car, contact, wheel_load))


def _spring_pair(n: int, i: int, j: int, xi: float, k_lat: float, k_yaw: float,
                 lat: tuple[int, int], yaw: tuple[int, int]) -> np.ndarray:
    """Stiffness of a lateral spring k_lat between the wheelset (lat[0]) and the bogie point at
    x = xi along the bogie (lateral y_b - xi psi_b), and a yaw spring k_yaw between their yaws:
    V = k_lat/2 (y_w - y_b + xi psi_b)^2 + k_yaw/2 (psi_w - psi_b)^2."""
    k = np.zeros((n, n))
    d = np.zeros(n)
    d[lat[0]], d[lat[1]], d[yaw[1]] = 1.0, -1.0, xi
    k += k_lat * np.outer(d, d)
    e = np.zeros(n)
    e[yaw[0]], e[yaw[1]] = 1.0, -1.0
    k += k_yaw * np.outer(e, e)
    return k


def bogie(car: Car3D, contact: CreepContact, *, yaw_inertia: float | None = None,
          wheel_load: float | None = None) -> LateralSystem:
    """A two-axle bogie of the car (frame lateral + yaw, wheelsets 1 (front, x = +l_t) and 2
    lateral + yaw) under a car body that moves at v without lateral motion: primary lateral
    springs 2 k_z and yaw springs 2 k_x b_p^2 per wheelset, secondary lateral 2 k_z and yaw
    2 k_x b_s^2 to the body (per bogie), with the dampers of the same stages."""
    dofs = ("y_b", "psi_b", "y_1", "psi_1", "y_2", "psi_2")
    n, lt, bp, bs = 6, car.half_wheelbase, car.primary_half_spacing, car.secondary_half_spacing
    kp, cp, ks, cs = (car.primary_stiffness, car.primary_damping, car.secondary_stiffness,
                      car.secondary_damping)
    k, c = np.zeros((n, n)), np.zeros((n, n))
    for w, xi in ((2, lt), (4, -lt)):
        k += _spring_pair(n, w, 0, xi, 2 * kp[2], 2 * kp[0] * bp**2, (w, 0), (w + 1, 1))
        c += _spring_pair(n, w, 0, xi, 2 * cp[2], 2 * cp[0] * bp**2, (w, 0), (w + 1, 1))
    k[0, 0] += 2 * ks[2]
    k[1, 1] += 2 * ks[0] * bs**2
    c[0, 0] += 2 * cs[2]
    c[1, 1] += 2 * cs[0] * bs**2
    iw = _yaw_inertia(car, yaw_inertia)
    mass = np.diag([car.bogie_mass, car.bogie_inertia[1], car.wheelset_mass, iw,
                    car.wheelset_mass, iw])
    return LateralSystem(name="bogie", dofs=dofs, mass=mass, damping=c, stiffness=k,
                         wheelsets=(WheelsetDofs(2, 3), WheelsetDofs(4, 5)),
                         **_contact(car, contact, wheel_load))


def rigid_bogie_wavelength(system: LateralSystem, half_wheelbase: float) -> float:
    """Kinematic wavelength [m] of a rigid, massless two-axle bogie on ``system``'s contact:

        L_b = L_w sqrt(1 + (f22' / f11') (l_t / l_a)^2),

    L_w Klingel's, f22' and f11' the lateral and longitudinal coefficients as the equations
    use them (times ``creep_scale`` and, laterally, ``lateral_load_transfer``).  Derivation:
    the lateral forces balance when y' = -v psi, so wheelset i at x_i = +-l_t slides laterally
    by -x_i psi' / v; the yaw balance of the longitudinal creep (4 f11' l_a (gamma y / r0 -
    l_a psi' / v)) against the moment of that lateral creep (4 f22' l_t^2 psi' / v) gives psi';
    with f11' = f22' it is Wickens' (2003, Sec. 4.3) L_w sqrt(1 + (l_t / l_a)^2)."""
    g = system.creep_scale
    ratio = (system.creep.f22 * g.lateral * system.lateral_load_transfer
             / (system.creep.f11 * g.longitudinal))
    return system.klingel_wavelength() * np.sqrt(
        1 + ratio * (half_wheelbase / system.half_gauge) ** 2)


def whole_car(car: Car3D, contact: CreepContact, *, yaw_inertia: float | None = None,
              wheel_load: float | None = None) -> LateralSystem:
    """The whole Car3D on rigid straight track: the package's 27-DOF model
    (assembly.vehicle.assemble_vehicle, with its spring-preload stiffness) with a yaw DOF psi
    per wheelset, whose primary springs act on it through their attachment points (x, z):
    dx = psi a_z, dz = -psi a_x, as the bodies' yaw; each wheelset's vertical y and roll phi
    are held by the rigid track (its roll gamma y / l_a from the cones' radii is left out of the
    primary vertical springs, a second-order coupling), so the system keeps the bodies' 15
    DOFs and each wheelset's lateral z (the creep's y) and yaw psi: 23 DOFs."""
    from vbi_exudyn.assembly.vehicle import assemble_vehicle, point_matrix

    model = assemble_vehicle(car, speed=0.0, radius=np.inf, cant=0.0)
    n27, slices = model.n_dof, model.body_slices
    wheelsets = [b for b in slices if b.startswith("wheelset")]
    n = n27 + len(wheelsets)
    yaw = {b: n27 + i for i, b in enumerate(wheelsets)}
    m, c, k = (np.zeros((n, n)) for _ in range(3))
    m[:n27, :n27], c[:n27, :n27], k[:n27, :n27] = model.M, model.C, model.K
    iw = _yaw_inertia(car, yaw_inertia)
    for b in wheelsets:
        m[yaw[b], yaw[b]] = iw
    for spring in car.suspension():
        if spring.body_b not in yaw:
            continue
        big = np.zeros((3, n))  # the spring's deflection per coordinate, now with psi_w
        big[:, slices[spring.body_b]] += point_matrix(spring.point_b, wheelset=True)
        big[:, slices[spring.body_a]] -= point_matrix(spring.point_a,
                                                      wheelset=spring.body_a in yaw)
        ax, _, az = spring.point_b
        big[:, yaw[spring.body_b]] = (az, 0.0, -ax)
        for target, values in ((k, spring.stiffness), (c, spring.damping)):
            full = big.T @ (np.asarray(values)[:, None] * big)
            target[n27:, :] += full[n27:, :]
            target[:n27, n27:] += full[:n27, n27:]
    names = list(model.dof_names) + [f"{b}.psi" for b in wheelsets]
    held = [names.index(f"{b}.{d}") for b in wheelsets for d in ("y", "phi")]
    keep = [i for i in range(n) if i not in held]
    names = [names[i] for i in keep]
    sub = np.ix_(keep, keep)
    return LateralSystem(
        name=f"{car.name} (whole car)", dofs=tuple(names), mass=m[sub], damping=c[sub],
        stiffness=k[sub],
        wheelsets=tuple(WheelsetDofs(names.index(f"{b}.z"), names.index(f"{b}.psi"))
                        for b in wheelsets),
        **_contact(car, contact, wheel_load))
