"""A scenario: bridge, train, speed, start and duration -- everything a run needs."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from vbi_exudyn.specs._validate import Problems, Spec, warn_user
from vbi_exudyn.specs.contact import RIGID, check_contact
from vbi_exudyn.specs.creep import CreepContact
from vbi_exudyn.specs.excitation import Hunting, Irregularities, RailDefect, TrackProfiles
from vbi_exudyn.specs.train import Train, as_train
from vbi_exudyn.units import STANDARD_GRAVITY

#: [rad] largest balanced cant accepted.  Eq. (32) at 300 km/h and R = 2500 m gives 0.28 rad,
#: which the paper studies although no real track is canted that much (about 0.12 rad is the
#: practical maximum); beyond ~0.35 rad (20 deg) the small-rotation vehicle model loses meaning.
MAX_BALANCED_CANT = 0.35

#: [m/s] fastest speed accepted: 1000 m/s (3600 km/h, about Mach 3) is beyond any vehicle on
#: rails (rocket sleds aside); a larger number is a slip of units or a typo
MAX_PLAUSIBLE_SPEED = 1000.0
#: [m/s] above this a train (a vehicle with DOFs; moving forces are test loads) is warned about:
#: 160 m/s = 576 km/h, the wheel-rail speed record (574.8 km/h, TGV 2007); km/h given as m/s
#: lands here (300 km/h read as 300 m/s)
MAX_TRAIN_SPEED = 160.0
#: [rad] largest turn of a vehicle's outer bodies relative to its centre body on the curve,
#: (half the front-to-rear axle distance) / track radius: the car body, bogies and wheelsets
#: are linearised about their own trajectory frames, whose relative yaw is that angle; 0.1 rad
#: keeps the small-angle error of the suspension geometry below 0.5 % (1 - cos) and admits
#: the 150 m minimum radius of main-line coaches (a 20 m car: 0.067 rad)
MAX_VEHICLE_TURN = 0.1

#: [m/s^2] gravitational accelerations accepted: Earth's 9.78 (equator) - 9.83 (poles) within
#: 10 %, room for a rounded or a test value (9.0, 10.0) that still catches a slip by 10 (98.1)
PLAUSIBLE_G = (8.8, 10.8)

#: the paper's two limit cases of the entry spiral (Sec. 4.1)
ENTRY_CONDITIONS = ("spiral", "sudden")

#: [m] allowed mismatch between the track's half rail spacing (e2 - e1) / 2 and a 3D vehicle's
#: half gauge: the wheel contact points must lie on the rails the bridge model loads.
GAUGE_MISMATCH_TOLERANCE = 0.01


@dataclass(frozen=True, kw_only=True)
class Scenario(Spec):
    """One run: a train crossing a bridge at constant speed.

    Parameters
    ----------
    bridge
        The :class:`~vbi_exudyn.specs.bridge.Bridge`.
    train
        A :class:`~vbi_exudyn.specs.train.Train` or a single vehicle spec.
    speed
        [m/s] constant speed along the track centreline (use :func:`vbi_exudyn.kmh` for km/h;
        above ``MAX_PLAUSIBLE_SPEED`` refused, above ``MAX_TRAIN_SPEED`` warned about).
    front_start
        [m] arc position of the train's front axle at t = 0 (s = 0 is the first support).
        The default 0 starts the front axle on the first support; a negative value starts the
        train on the rigid approach track; a positive value puts the vehicle's weight suddenly
        on the undeformed bridge.
    duration
        [s] end time; ``None`` runs until the last axle has left the bridge, plus ``tail``.
    tail
        [s] free vibration after the last axle has left (only when ``duration`` is None).
    gravity
        True or False: whether the vehicles' weight acts (the bridge's dead load never does:
        displacements are measured from its static equilibrium).
    g
        [m/s^2] gravitational acceleration.
    name
        Label used in reports.
    irregularities
        The random rail profiles (:class:`~vbi_exudyn.specs.excitation.Irregularities`,
        Sec. 2.4, Eq. 25: elevation and alignment sampled from a named spectrum and a seed,
        the same in every formulation); None (default) = smooth rails.
    hunting
        Kinematic hunting of every 3D wheelset
        (:class:`~vbi_exudyn.specs.excitation.Hunting`, Sec. 2.5, Eqs. 27-29: amplitude,
        conicity and the seed of the phases); None (default) = no hunting.
    entry
        The entry condition (Sec. 4.1, Fig. 12): "spiral" (default) starts every vehicle in
        equilibrium on the rigid curve (a long entry spiral); "sudden" starts it from straight
        track, undeformed, the curve's centrifugal and cant forces acting at t = 0.
    contact
        The wheel-rail contact law: "rigid" (the paper's bilateral contact, default) or a
        :class:`~vbi_exudyn.specs.contact.HertzContact` (elastic, can separate).
    defects
        Local rail defects (:class:`~vbi_exudyn.specs.excitation.RailDefect`) beside the
        random ``irregularities``: a cosine dip or bump on one rail or both; each must lie
        under some axle during the run, and a defect listed twice is refused (they add up).
    creep
        The lateral wheel-rail contact: None (default) = the paper's bilateral tangential
        constraint; a :class:`~vbi_exudyn.specs.creep.CreepContact` = creep forces (Kalker,
        saturation, gravitational stiffness, flange spring) with the wheelset yaw as a DOF
        (docs/creep.md).  With creep, ``hunting`` must be None (the hunting emerges), every
        vehicle must be a Car3D with ``wheelset_yaw_inertia``; ``contact`` stays the normal law.
    """

    bridge: object  #: [-] Bridge spec
    train: object  #: [-] Train or a single vehicle spec
    speed: float  #: [m/s] constant train speed along the track centreline
    front_start: float = 0.0  #: [m] arc position of the front axle at t = 0
    duration: float | None = None  #: [s] end time; None = last axle off the bridge + tail
    tail: float = 0.0  #: [s] free-vibration time after the last axle leaves
    gravity: bool = True  #: [-] vehicle weight on/off
    g: float = STANDARD_GRAVITY  #: [m/s^2]
    name: str = ""  #: [-] label
    #: [-] rail irregularities (Sec. 2.4), sampled once from their seed; None = smooth rails
    irregularities: Irregularities | None = None
    #: [-] wheelset hunting (Sec. 2.5) of every 3D wheelset; None = no hunting
    hunting: Hunting | None = None
    #: [-] entry condition (Sec. 4.1, Fig. 12): "spiral" = in equilibrium on the rigid curve (a
    #: long entry spiral), "sudden" = from straight track, undeformed, the curve's centrifugal
    #: and cant forces acting at t = 0
    entry: str = "spiral"
    #: [-] wheel-rail contact law: "rigid" (the paper's) or a HertzContact spec
    contact: object = RIGID
    #: [-] local rail defects (RailDefect entries) beside the random irregularities; they act
    #: on wheels (constrained contacts), not on moving forces
    defects: tuple = ()
    #: [-] lateral contact: None = the paper's tangential constraint, or a CreepContact spec
    creep: CreepContact | None = None

    def __post_init__(self) -> None:
        from vbi_exudyn.specs.bridge import Bridge

        if not isinstance(self.bridge, Bridge):
            raise ValueError(f"`Scenario.bridge` = {self.bridge!r}: give a Bridge spec")
        object.__setattr__(self, "train", as_train(self.train))
        p = Problems("Scenario")
        p.positive("speed", self.speed)
        if isinstance(self.speed, int | float) and self.speed > MAX_PLAUSIBLE_SPEED:
            p.add("speed", self.speed, f"must be <= {MAX_PLAUSIBLE_SPEED:g} m/s (3600 km/h): no "
                  "vehicle runs that fast on rails; the speed is in m/s, use kmh(...) for km/h")
        p.finite("front_start", self.front_start)
        if self.duration is not None:
            p.positive("duration", self.duration)
        p.non_negative("tail", self.tail)
        p.positive("g", self.g)
        p.plausible("g", self.g, *PLAUSIBLE_G, "Earth's gravity is 9.78-9.83 m/s^2 (turn "
                    "the vehicles' weight off with gravity=False)")
        if self.irregularities is not None and not isinstance(self.irregularities, Irregularities):
            p.add("irregularities", self.irregularities, "give an Irregularities spec or None")
        if self.entry not in ENTRY_CONDITIONS:
            p.add("entry", self.entry, f"must be one of {ENTRY_CONDITIONS}")
        if isinstance(self.defects, list):
            object.__setattr__(self, "defects", tuple(self.defects))
        if not isinstance(self.defects, tuple):
            p.add("defects", self.defects, "give a tuple of RailDefect specs (or () for none)")
        else:
            for i, d in enumerate(self.defects):
                if not isinstance(d, RailDefect):
                    p.add(f"defects[{i}]", d, "give a RailDefect(position=..., length=..., "
                          "depth=...) spec")
        if self.hunting is not None and not isinstance(self.hunting, Hunting):
            p.add("hunting", self.hunting, "give a Hunting spec or None")
        if not isinstance(self.train, Train):
            p.add("train", self.train, "give a Train or a vehicle spec")
        else:
            check_contact(p, self.contact, self.train.vehicles)
        if isinstance(self.train, Train):
            _check_creep(p, self)
        if not p.items and not self.track_radius > 0.0:
            p.add("bridge.radius", self.bridge.radius, f"the track centreline's radius "
                  f"{self.track_radius:.3f} m is not positive: the track offset "
                  f"{self.bridge.track.centre_offset} m lies beyond the centre of curvature")
        if not p.items and not self.end_time > 0.0:
            p.add("front_start", self.front_start, f"the whole train has left the "
                  f"{self.bridge.length} m bridge before t = 0; start it further back")
        if not p.items:
            _check_on_the_bridge(p, self)
        cant = self.bridge.cant
        if isinstance(cant, str) and cant == "balanced" and p.items == []:
            phi = self.cant_angle
            if abs(phi) > MAX_BALANCED_CANT:
                p.add("bridge.cant", f"balanced = {phi:.3f} rad", f"exceeds {MAX_BALANCED_CANT} rad "
                      "at this speed and radius; lower the speed or give a cant value")
        if not p.items:
            _check_vehicle_turn(p, self)
        gauge_half = 0.5 * self.bridge.track.gauge
        for i, veh in enumerate(self.train.vehicles):
            la = getattr(veh, "half_gauge", None)
            if la is not None and abs(la - gauge_half) > GAUGE_MISMATCH_TOLERANCE:
                p.add(f"train.vehicles[{i}].half_gauge", la, f"must match the track's half rail "
                      f"spacing (e2 - e1)/2 = {gauge_half:.4f} m within {GAUGE_MISMATCH_TOLERANCE} m")
        p.raise_if_any()
        has_dofs = any(not hasattr(v, "axle_loads") for v in self.train.vehicles)
        if has_dofs and self.speed > MAX_TRAIN_SPEED:
            warn_user(f"Scenario.speed = {self.speed:g} m/s ({self.speed * 3.6:.0f} km/h) is "
                      f"faster than any train has run (574.8 km/h); the speed is in m/s: "
                      "was km/h meant? use kmh(...)")

    @property
    def profiles(self) -> TrackProfiles | None:
        """The sampled rail profiles and the rail defects (the same for every formulation),
        or None on smooth rails."""
        if self.irregularities is None:
            return TrackProfiles.smooth(self.defects) if self.defects else None
        sampled = self.irregularities.sample()
        return dataclasses.replace(sampled, defects=self.defects) if self.defects else sampled

    @property
    def track_radius(self) -> float:
        """[m] plan radius of the track centreline (the deck axis radius minus its lateral offset)."""
        if not math.isfinite(self.bridge.radius):
            return math.inf
        return self.bridge.radius - self.bridge.track.centre_offset

    @property
    def deck_arc_ratio(self) -> float:
        """[-] d(deck arc)/d(track arc) = R / R_t: ``speed`` is the train's speed along the track
        centreline; contact points advance along the deck axis at speed * this ratio."""
        radius = self.bridge.radius
        return 1.0 if not math.isfinite(radius) else radius / self.track_radius

    @property
    def cant_angle(self) -> float:
        """[rad] the resolved cant; "balanced" gives atan(v^2 / (R g)) on the track radius.

        Eq. (32) is the small-angle form v^2/(R g); the arctangent is the exact balance of the
        canted-frame lateral forces m (g sin phi - v^2/R cos phi) = 0 that both formulations use.
        """
        cant = self.bridge.cant
        if isinstance(cant, str):
            radius = self.track_radius
            return 0.0 if math.isinf(radius) else math.atan(self.speed**2 / (radius * self.g))
        return float(cant)

    @property
    def end_time(self) -> float:
        """[s] the time the run ends."""
        if self.duration is not None:
            return float(self.duration)
        last_axle = self.front_start - self.train.length
        return (self.bridge.length - last_axle) / (self.speed * self.deck_arc_ratio) + self.tail


def _check_creep(p: Problems, sc: Scenario) -> None:
    """The refusals of ``Scenario.creep``: a CreepContact or None; with creep no prescribed
    hunting and only Car3D vehicles that give their wheelset yaw inertia."""
    from vbi_exudyn.specs.vehicle import Car3D

    if sc.creep is None:
        return
    if not isinstance(sc.creep, CreepContact):
        p.add("creep", sc.creep, "give a CreepContact(...) spec or None (the paper's "
              "tangential constraint)")
        return
    if sc.hunting is not None:
        p.add("hunting", sc.hunting, "with creep the hunting emerges from the creep forces: "
              "give hunting=None, or creep=None for the paper's prescribed hunting")
    for i, veh in enumerate(sc.train.vehicles):
        if not isinstance(veh, Car3D):
            p.add(f"train.vehicles[{i}]", type(veh).__name__, "creep acts on the wheelsets "
                  "of 3D cars only: use Car3D vehicles, or creep=None")
        elif veh.wheelset_yaw_inertia is None:
            p.add(f"train.vehicles[{i}].wheelset_yaw_inertia", None, "creep makes the "
                  "wheelset yaw a DOF: give the wheelset's yaw inertia in kg m^2 "
                  "(dataclasses.replace(car, wheelset_yaw_inertia=...))")


def _axle_reach(sc: Scenario) -> tuple[float, float]:
    """[m] the deck arcs (lowest, highest) any axle occupies during the run."""
    travel = sc.speed * sc.deck_arc_ratio * sc.end_time
    return sc.front_start - sc.train.length, sc.front_start + travel


def _check_on_the_bridge(p: Problems, sc: Scenario) -> None:
    """Every defect must lie under some axle during the run, and identical defects (which add
    up) are refused; a train that is never on the bridge is warned about (a run on the
    approach track alone is a legitimate check of the vehicle, the bridge stays at rest)."""
    low, high = _axle_reach(sc)
    length = sc.bridge.length
    if high < 0.0 or low > length:
        where = "reaches the bridge" if high < 0.0 else "is on the bridge"
        warn_user(f"Scenario.front_start = {sc.front_start:g} m: no axle {where} during the "
                  f"{sc.end_time:g} s run (the axles cover s = {low:.4g} .. {high:.4g} m, the deck "
                  f"0 .. {length:g} m): the bridge stays at rest; start the train nearer or run "
                  "longer (duration) if the bridge was meant")
    for i, d in enumerate(sc.defects):
        if not isinstance(d, RailDefect):
            continue
        if d.position + 0.5 * d.length < low or d.position - 0.5 * d.length > high:
            p.add(f"defects[{i}].position", d.position, f"no axle passes it during the run (the "
                  f"axles cover s = {low:.4g} .. {high:.4g} m on the {length:g} m deck): a "
                  "defect there has no effect; move it or run longer")
        if d in sc.defects[:i]:
            p.add(f"defects[{i}]", d, f"repeats defects[{sc.defects.index(d)}]: identical "
                  "defects add up (twice the depth); give one defect of the depth meant")


def _check_vehicle_turn(p: Problems, sc: Scenario) -> None:
    """Each vehicle's half axle spread over the track radius against ``MAX_VEHICLE_TURN``."""
    radius = sc.track_radius
    if not math.isfinite(radius):
        return
    for i, veh in enumerate(sc.train.vehicles):
        half = 0.5 * float(getattr(veh, "length", 0.0))
        if not hasattr(veh, "axle_loads") and half / radius > MAX_VEHICLE_TURN:
            p.add("bridge.radius", sc.bridge.radius, f"too tight for train.vehicles[{i}]: its "
                  f"outer axles lie {half:g} m from its centre, turning its bodies "
                  f"{half / radius:.2f} rad against each other on the {radius:.4g} m track "
                  f"radius; the vehicle model holds up to {MAX_VEHICLE_TURN} rad, a radius "
                  f">= {half / MAX_VEHICLE_TURN:.0f} m")
            return


__all__ = ["GAUGE_MISMATCH_TOLERANCE", "MAX_BALANCED_CANT", "MAX_PLAUSIBLE_SPEED",
           "MAX_TRAIN_SPEED", "MAX_VEHICLE_TURN", "Scenario"]
