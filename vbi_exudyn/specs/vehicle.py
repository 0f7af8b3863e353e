r"""Vehicle specs: moving forces, sprung mass, half car and the 27-DOF 3D car (paper Eq. 2).

Axes (docs/conventions.md): every body's coordinates live in its own trajectory frame, x along the track
(direction of travel), y normal to the (canted) track plane, up, z lateral in the track plane,
positive to the right of travel, i.e. toward the centre of a (right-hand) curve.  Rotations:
yaw ``psi`` about y, roll ``phi`` about x, pitch ``theta`` about z, right-hand rule.

Sources name their axes differently.  Zhai (*Vehicle-track coupled dynamics*) uses x along,
y lateral, z vertical, so his ``J_x, J_y, J_z`` are our roll, pitch, yaw inertia and his
``K_y, K_z`` are our lateral (z) and vertical (y) stiffness.  The named sets in
:mod:`vbi_exudyn.library.vehicles` map them explicitly.

The suspension of a :class:`Car3D` is described by a list of :class:`SpringDamper` entries
(``Car3D.suspension()``).  That list is THE description: the vehicle matrices are assembled from
it, and the Exudyn formulation builds one spring-damper per entry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vbi_exudyn.specs._validate import Problems, Spec, as_float_tuple
from vbi_exudyn.units import STANDARD_GRAVITY

#: [m] default half gauge (half the distance between the two wheel-rail contact points) of
#: standard-gauge track, 1.435 m + rail-head width, as used by the paper's hunting data (Eq. 29)
STANDARD_HALF_GAUGE = 0.75

#: [m] two attachment points of a zero-length spring count as coincident below this distance;
#: far below any suspension dimension (0.1-10 m) and far above round-off of sums of such lengths
COINCIDENCE_TOLERANCE = 1e-9

#: Names of the seven rigid bodies of a :class:`Car3D`, in the DOF order of Eq. (2).
CAR3D_BODIES = ("car", "bogie1", "bogie2", "wheelset1", "wheelset2", "wheelset3", "wheelset4")


#: [m] wheel radii accepted: 0.2 m (below any rail vehicle's wheel, ~0.3 m worn minimum of
#: small freight wheels) to 0.8 m (above the 0.625 m of new locomotive wheels)
PLAUSIBLE_WHEEL_RADIUS = (0.2, 0.8)

def _triple(p: Problems, field: str, values: object, check: str) -> None:
    """Require a 3-tuple of numbers checked with ``Problems.<check>`` element by element."""
    vals = tuple(values) if isinstance(values, (tuple, list)) else None
    if vals is None or len(vals) != 3:
        p.add(field, values, "must be a tuple of 3 numbers (x, y, z) in our axes")
        return
    for i, v in enumerate(vals):
        getattr(p, check)(f"{field}[{i}]", v)


@dataclass(frozen=True, kw_only=True)
class MovingForce(Spec):
    """Constant vertical axle loads moving along the track; no DOFs (paper ref. [6-10]).

    Parameters
    ----------
    axle_loads
        [N] weight carried by each axle, front first (positive = pushes down on the rail).
    axle_spacings
        [m] distance from each axle to the next, ``len(axle_spacings) == len(axle_loads) - 1``.
    name
        Label used in reports.
    """

    axle_loads: tuple[float, ...]  #: [N] weight carried by each axle, front first
    axle_spacings: tuple[float, ...] = ()  #: [m] distance from each axle to the next
    name: str = "moving force"  #: [-] label

    def __post_init__(self) -> None:
        object.__setattr__(self, "axle_loads", as_float_tuple(self.axle_loads))
        object.__setattr__(self, "axle_spacings", as_float_tuple(self.axle_spacings))
        p = Problems("MovingForce")
        p.all_positive("axle_loads", self.axle_loads)
        if len(self.axle_spacings) != max(len(self.axle_loads) - 1, 0):
            p.add("axle_spacings", self.axle_spacings,
                  f"give len(axle_loads) - 1 = {max(len(self.axle_loads) - 1, 0)} spacings")
        for i, d in enumerate(self.axle_spacings):
            p.positive(f"axle_spacings[{i}]", d)
        p.raise_if_any()

    @property
    def axle_offsets(self) -> tuple[float, ...]:
        """[m] arc offset of each axle relative to the front axle (0, then negative)."""
        offs = [0.0]
        for d in self.axle_spacings:
            offs.append(offs[-1] - d)
        return tuple(offs)

    @property
    def total_load(self) -> float:
        """[N] sum of the axle loads."""
        return math.fsum(self.axle_loads)

    @property
    def total_mass(self) -> float:
        """[kg] mass equivalent of the loads, ``total_load / g`` with g = 9.81 m/s^2."""
        return self.total_load / STANDARD_GRAVITY

    @property
    def length(self) -> float:
        """[m] front to rear axle."""
        return math.fsum(self.axle_spacings)


@dataclass(frozen=True, kw_only=True)
class SprungMass(Spec):
    """A body on one spring-dashpot over one wheel; DOFs ``[y_body, y_wheel]``, one contact.

    Parameters
    ----------
    body_mass
        [kg] sprung mass.
    stiffness, damping
        [N/m], [N s/m] suspension between body and wheel.
    wheel_mass
        [kg] unsprung mass; 0 = massless wheel (the DOF still exists with zero mass; the contact
        constraint fixes it).
    name
        Label used in reports.
    """

    body_mass: float  #: [kg] sprung (body) mass
    stiffness: float  #: [N/m] suspension stiffness
    damping: float  #: [N s/m] suspension damping
    wheel_mass: float = 0.0  #: [kg] unsprung (wheel) mass, 0 allowed
    name: str = "sprung mass"  #: [-] label

    def __post_init__(self) -> None:
        p = Problems("SprungMass")
        p.positive("body_mass", self.body_mass)
        p.positive("stiffness", self.stiffness)
        p.non_negative("damping", self.damping)
        p.non_negative("wheel_mass", self.wheel_mass)
        p.raise_if_any()

    @property
    def total_mass(self) -> float:
        """[kg] body + wheel."""
        return self.body_mass + self.wheel_mass

    @property
    def length(self) -> float:
        """[m] front to rear axle (one axle: 0)."""
        return 0.0


@dataclass(frozen=True, kw_only=True)
class HalfCar(Spec):
    """A pitching body on two suspensions over two wheels (vertical plane), 4 DOFs.

    DOFs ``[y_body, theta_body, y_wheel1 (front), y_wheel2 (rear)]``; the front wheel sits at
    ``x = +half_wheelbase`` from the body CG, so ``theta > 0`` (about z, nose up) lifts it.

    Parameters
    ----------
    body_mass, body_pitch_inertia
        [kg], [kg m^2] body.
    wheel_mass
        [kg] each wheel (unsprung) mass, 0 allowed.
    stiffness, damping
        [N/m], [N s/m] each wheel's suspension.
    half_wheelbase
        [m] body CG to each wheel.
    name
        Label used in reports.
    """

    body_mass: float  #: [kg] body mass
    body_pitch_inertia: float  #: [kg m^2] body pitch inertia about its CG (about z)
    wheel_mass: float  #: [kg] each wheel's (unsprung) mass, 0 allowed
    stiffness: float  #: [N/m] each wheel's suspension stiffness
    damping: float  #: [N s/m] each wheel's suspension damping
    half_wheelbase: float  #: [m] body CG to each wheel
    name: str = "half car"  #: [-] label

    def __post_init__(self) -> None:
        p = Problems("HalfCar")
        p.positive("body_mass", self.body_mass)
        p.positive("body_pitch_inertia", self.body_pitch_inertia)
        p.non_negative("wheel_mass", self.wheel_mass)
        p.positive("stiffness", self.stiffness)
        p.non_negative("damping", self.damping)
        p.positive("half_wheelbase", self.half_wheelbase)
        p.raise_if_any()

    @property
    def total_mass(self) -> float:
        """[kg] body + two wheels."""
        return self.body_mass + 2.0 * self.wheel_mass

    @property
    def length(self) -> float:
        """[m] front to rear axle."""
        return 2.0 * self.half_wheelbase


@dataclass(frozen=True, kw_only=True)
class SpringDamper(Spec):
    """One zero-length spring-damper between two bodies of a :class:`Car3D`.

    The force acts between ``point_a`` on ``body_a`` and ``point_b`` on ``body_b``; the two points
    coincide in the reference configuration (straight track, all q = 0), so the spring is
    unstressed there.  Stiffness and damping act along the track-frame axes of ``body_a``.

    Parameters
    ----------
    name
        Label, unique within the suspension (e.g. ``"primary 1 right"``).
    body_a, point_a
        Body name and attachment point [m] in its frame relative to its CG (x forward, y up,
        z right).
    body_b, point_b
        Same for the other body.
    stiffness
        [N/m] along x (longitudinal), y (vertical), z (lateral).
    damping
        [N s/m] along x, y, z.
    """

    name: str  #: [-] label, unique within a suspension
    body_a: str  #: [-] first body (the upper one in the generated suspension)
    point_a: tuple[float, float, float]  #: [m] attachment on body_a, relative to its CG
    body_b: str  #: [-] second body
    point_b: tuple[float, float, float]  #: [m] attachment on body_b, relative to its CG
    stiffness: tuple[float, float, float]  #: [N/m] along track-frame x, y, z
    damping: tuple[float, float, float]  #: [N s/m] along track-frame x, y, z

    def __post_init__(self) -> None:
        for f in ("point_a", "point_b", "stiffness", "damping"):
            val = getattr(self, f)
            if isinstance(val, (tuple, list)):
                object.__setattr__(self, f, tuple(float(v) for v in val))
        p = Problems("SpringDamper")
        if not self.name:
            p.add("name", self.name, "give a non-empty label")
        if self.body_a == self.body_b:
            p.add("body_b", self.body_b, "must differ from `body_a`")
        _triple(p, "point_a", self.point_a, "finite")
        _triple(p, "point_b", self.point_b, "finite")
        _triple(p, "stiffness", self.stiffness, "non_negative")
        _triple(p, "damping", self.damping, "non_negative")
        p.raise_if_any()


@dataclass(frozen=True, kw_only=True)
class Car3D(Spec):
    """The 27-DOF railway car of the paper (Eq. 2): car body, two bogies, four wheelsets.

    All values in OUR axes (module docstring).  Primary values are per axle box (each wheelset
    has two, at z = +-``primary_half_spacing``); secondary values per side of a bogie (two per
    bogie, at z = +-``secondary_half_spacing``).

    Reference heights above the rail plane: wheelset CG ``r_w``, bogie CG ``r_w + h_ba``,
    secondary suspension ``r_w + h_ba + h_sb``, car CG ``r_w + h_ba + h_sb + h_cs``.  Primary
    springs act at axle height, secondary springs at the secondary-suspension height.

    Parameters
    ----------
    name, source
        Label and bibliographic source of the values.
    car_mass, car_inertia
        [kg], [kg m^2] car body; inertia (roll I_xx, yaw I_yy, pitch I_zz) in our axes.
    bogie_mass, bogie_inertia
        [kg], [kg m^2] each bogie; (roll, yaw, pitch).
    wheelset_mass, wheelset_roll_inertia
        [kg], [kg m^2] each wheelset (its yaw and pitch follow the track: no DOF).
    wheelset_yaw_inertia
        [kg m^2] each wheelset about its vertical axis; used only with creep
        (``Scenario.creep``), where the wheelset's yaw becomes a DOF; None = not given.
    primary_stiffness, primary_damping
        [N/m], [N s/m] (x, y, z) per axle box.
    secondary_stiffness, secondary_damping
        [N/m], [N s/m] (x, y, z) per bogie side.
    half_bogie_spacing
        [m] l_c, car CG to each bogie centre (longitudinal).
    half_wheelbase
        [m] l_t, bogie centre to each wheelset.
    primary_half_spacing, secondary_half_spacing
        [m] b_p, b_s, lateral half spacing of the axle-box and of the secondary springs.
    car_cg_above_secondary, secondary_above_bogie_cg, bogie_cg_above_axle
        [m] h_cs, h_sb, h_ba (the latter two may be negative).
    wheel_radius
        [m] r_w.
    half_gauge
        [m] l_a, half the lateral distance between the two contact points.
    springs
        Explicit suspension; ``None`` -> generated by :meth:`suspension` from the values above.
    """

    name: str  #: [-] label
    source: str  #: [-] where the values come from
    car_mass: float  #: [kg] car body mass
    car_inertia: tuple[float, float, float]  #: [kg m^2] car body (roll, yaw, pitch)
    bogie_mass: float  #: [kg] each bogie
    bogie_inertia: tuple[float, float, float]  #: [kg m^2] each bogie (roll, yaw, pitch)
    wheelset_mass: float  #: [kg] each wheelset
    wheelset_roll_inertia: float  #: [kg m^2] each wheelset about x
    primary_stiffness: tuple[float, float, float]  #: [N/m] (x, y, z) per axle box
    primary_damping: tuple[float, float, float]  #: [N s/m] (x, y, z) per axle box
    secondary_stiffness: tuple[float, float, float]  #: [N/m] (x, y, z) per bogie side
    secondary_damping: tuple[float, float, float]  #: [N s/m] (x, y, z) per bogie side
    half_bogie_spacing: float  #: [m] l_c
    half_wheelbase: float  #: [m] l_t
    primary_half_spacing: float  #: [m] b_p
    secondary_half_spacing: float  #: [m] b_s
    car_cg_above_secondary: float  #: [m] h_cs
    secondary_above_bogie_cg: float  #: [m] h_sb (may be < 0)
    bogie_cg_above_axle: float  #: [m] h_ba (may be < 0)
    wheel_radius: float  #: [m] r_w
    half_gauge: float = STANDARD_HALF_GAUGE  #: [m] l_a
    springs: tuple[SpringDamper, ...] | None = None  #: [-] explicit suspension, None = generated
    #: [kg m^2] each wheelset about y (yaw); a DOF only with creep; None = not given
    wheelset_yaw_inertia: float | None = None

    def __post_init__(self) -> None:
        for f in ("car_inertia", "bogie_inertia", "primary_stiffness", "primary_damping",
                  "secondary_stiffness", "secondary_damping"):
            val = getattr(self, f)
            if isinstance(val, (tuple, list)):
                object.__setattr__(self, f, tuple(float(v) for v in val))
        if self.springs is not None:
            object.__setattr__(self, "springs", tuple(self.springs))
        p = Problems("Car3D")
        for f in ("car_mass", "bogie_mass", "wheelset_mass", "wheelset_roll_inertia",
                  "half_bogie_spacing", "half_wheelbase", "primary_half_spacing",
                  "secondary_half_spacing", "car_cg_above_secondary", "wheel_radius",
                  "half_gauge"):
            p.positive(f, getattr(self, f))
        p.plausible("wheel_radius", self.wheel_radius, *PLAUSIBLE_WHEEL_RADIUS, "railway wheels "
                    "are 0.3-0.625 m in radius (the largest, new 1,250 mm locomotive wheels); was "
                    "it given in mm or as the diameter?")
        if self.wheelset_yaw_inertia is not None:
            p.positive("wheelset_yaw_inertia", self.wheelset_yaw_inertia)
        p.finite("secondary_above_bogie_cg", self.secondary_above_bogie_cg)
        p.finite("bogie_cg_above_axle", self.bogie_cg_above_axle)
        _triple(p, "car_inertia", self.car_inertia, "positive")
        _triple(p, "bogie_inertia", self.bogie_inertia, "positive")
        for f in ("primary_stiffness", "primary_damping", "secondary_stiffness",
                  "secondary_damping"):
            _triple(p, f, getattr(self, f), "positive" if f.endswith("stiffness")
                    and self.springs is None else "non_negative")
        if not p.items:
            if not self.half_bogie_spacing > self.half_wheelbase:
                p.add("half_bogie_spacing", self.half_bogie_spacing,
                      f"must exceed `half_wheelbase` = {self.half_wheelbase} (bogies may not "
                      "overlap)")
            if not self.wheel_radius + self.bogie_cg_above_axle > 0.0:
                p.add("bogie_cg_above_axle", self.bogie_cg_above_axle,
                      f"must be > -wheel_radius = {-self.wheel_radius} (bogie CG above the rail)")
            if not self.wheel_radius + self.bogie_cg_above_axle + self.secondary_above_bogie_cg > 0:
                p.add("secondary_above_bogie_cg", self.secondary_above_bogie_cg,
                      "the secondary suspension must lie above the rail plane")
        if self.springs is not None and not p.items:
            self._check_springs(p, self.springs)
        p.raise_if_any()

    # -- geometry -------------------------------------------------------------------------
    def body_layout(self) -> dict[str, tuple[float, float]]:
        """Reference position of every body's CG: ``name -> (arc offset, height)`` [m].

        The arc offset is measured from the front axle (0 for wheelset1, negative behind);
        the height is measured from the rail plane along the track normal.
        """
        lc, lt, rw = self.half_bogie_spacing, self.half_wheelbase, self.wheel_radius
        h_b = rw + self.bogie_cg_above_axle
        h_c = h_b + self.secondary_above_bogie_cg + self.car_cg_above_secondary
        return {
            "car": (-(lt + lc), h_c),
            "bogie1": (-lt, h_b),
            "bogie2": (-(lt + 2 * lc), h_b),
            "wheelset1": (0.0, rw),
            "wheelset2": (-2 * lt, rw),
            "wheelset3": (-2 * lc, rw),
            "wheelset4": (-2 * lc - 2 * lt, rw),
        }

    def suspension(self) -> tuple[SpringDamper, ...]:
        """The springs: ``springs`` if given, else 8 primary + 4 secondary generated ones.

        Primary ``"primary <i> right|left"``: ``body_a`` = bogie over wheelset i, point at axle
        height (x = +-l_t, y = -h_ba, z = +-b_p); ``body_b`` = wheelset i, point (0, 0, +-b_p).
        Secondary ``"secondary <j> right|left"``: ``body_a`` = car, point (+-l_c, -h_cs, +-b_s);
        ``body_b`` = bogie j, point (0, h_sb, +-b_s).  Right = +z.
        """
        if self.springs is not None:
            return self.springs
        lt, lc = self.half_wheelbase, self.half_bogie_spacing
        out: list[SpringDamper] = []
        for i in range(4):
            bogie = "bogie1" if i < 2 else "bogie2"
            x_on_bogie = lt if i % 2 == 0 else -lt
            for side, sz in (("right", 1.0), ("left", -1.0)):
                z = sz * self.primary_half_spacing
                out.append(SpringDamper(
                    name=f"primary {i + 1} {side}", body_a=bogie,
                    point_a=(x_on_bogie, -self.bogie_cg_above_axle, z),
                    body_b=f"wheelset{i + 1}", point_b=(0.0, 0.0, z),
                    stiffness=self.primary_stiffness, damping=self.primary_damping))
        for j, x_on_car in ((1, lc), (2, -lc)):
            for side, sz in (("right", 1.0), ("left", -1.0)):
                z = sz * self.secondary_half_spacing
                out.append(SpringDamper(
                    name=f"secondary {j} {side}", body_a="car",
                    point_a=(x_on_car, -self.car_cg_above_secondary, z),
                    body_b=f"bogie{j}", point_b=(0.0, self.secondary_above_bogie_cg, z),
                    stiffness=self.secondary_stiffness, damping=self.secondary_damping))
        return tuple(out)

    def _check_springs(self, p: Problems, springs: tuple[SpringDamper, ...]) -> None:
        layout = self.body_layout()
        names = set()
        for i, s in enumerate(springs):
            if not isinstance(s, SpringDamper):
                p.add(f"springs[{i}]", s, "must be a SpringDamper")
                continue
            if s.name in names:
                p.add(f"springs[{i}].name", s.name, "must be unique within the suspension")
            names.add(s.name)
            bad = [b for b in (s.body_a, s.body_b) if b not in layout]
            if bad:
                p.add(f"springs[{i}]", bad, f"unknown body; use one of {CAR3D_BODIES}")
                continue
            xa, ha = layout[s.body_a]
            xb, hb = layout[s.body_b]
            pa = (xa + s.point_a[0], ha + s.point_a[1], s.point_a[2])
            pb = (xb + s.point_b[0], hb + s.point_b[1], s.point_b[2])
            gap = math.dist(pa, pb)
            if gap > COINCIDENCE_TOLERANCE:
                p.add(f"springs[{i}] ({s.name})", (s.point_a, s.point_b),
                      f"the points are {gap:.6g} m apart on straight track; a zero-length "
                      "spring needs coinciding points (see Car3D.body_layout())")

    @property
    def total_mass(self) -> float:
        """[kg] car body + 2 bogies + 4 wheelsets."""
        return self.car_mass + 2.0 * self.bogie_mass + 4.0 * self.wheelset_mass

    @property
    def length(self) -> float:
        """[m] front to rear axle, 2 l_c + 2 l_t."""
        return 2.0 * self.half_bogie_spacing + 2.0 * self.half_wheelbase


VehicleSpec = MovingForce | SprungMass | HalfCar | Car3D

__all__ = ["CAR3D_BODIES", "COINCIDENCE_TOLERANCE", "STANDARD_HALF_GAUGE", "Car3D", "HalfCar",
           "MovingForce", "SpringDamper", "SprungMass", "VehicleSpec"]
