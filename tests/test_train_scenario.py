"""Train geometry and scenario timing, against values computed by hand.

Default 3D car (Zhai passenger car): half bogie spacing l_c = 9.0 m, half wheelbase l_t = 1.2 m,
so its axles lie at 0, -2 l_t, -2 l_c, -2 l_c - 2 l_t = 0, -2.4, -18.0, -20.4 m behind its front
axle and it is 20.4 m long.  Conventions: arc offsets are <= 0 behind the train's front axle;
s = 0 is the first support; the run ends when the last axle leaves the deck plus the tail.
"""

from __future__ import annotations

import math

import pytest

from vbi_exudyn import (
    STANDARD_GRAVITY,
    HalfCar,
    MovingForce,
    Scenario,
    SprungMass,
    TrackPosition,
    Train,
    default_car3d,
    kmh,
    table1_bridge,
    to_kmh,
)
from vbi_exudyn.specs.train import DEFAULT_AXLE_GAP

#: [-] relative tolerance for sums of a few decimal lengths (round-off only)
REL = 1e-12
#: [m] l_c, l_t of the default car, the premise of every hand-computed number below
L_C, L_T = 9.0, 1.2
#: [m] hand-computed axle offsets and length of one default car
CAR_AXLES = (0.0, -2.4, -18.0, -20.4)
CAR_LENGTH = 20.4
#: [m] Table 1 rails e1 = 1.88, e2 = 3.38: the track centreline is 2.63 m off the deck axis
TRACK_OFFSET = 2.63


@pytest.fixture(scope="module")
def car():
    c = default_car3d()
    assert (c.half_bogie_spacing, c.half_wheelbase) == (L_C, L_T)
    return c


def approx(x):
    return pytest.approx(x, rel=REL, abs=1e-12)


# ----------------------------------------------------------------------------- kmh
def test_kmh_converts_to_metres_per_second():
    assert kmh(3.6) == approx(1.0)
    assert kmh(300) == approx(300 / 3.6)
    assert kmh(300) == approx(83.33333333333333)
    assert to_kmh(kmh(350.0)) == approx(350.0)
    assert isinstance(kmh(300), float)


# ----------------------------------------------------------------------------- Train
def test_single_car_axles_and_length(car):
    train = Train.uniform(car, 1)
    assert train.gaps == ()
    assert train.front_offsets == (0.0,)
    assert train.axle_offsets == approx(CAR_AXLES)
    assert train.length == approx(CAR_LENGTH)
    assert car.length == approx(CAR_LENGTH)


def test_uniform_train_of_three(car):
    train = Train.uniform(car, 3)
    assert train.vehicles == (car, car, car)
    assert train.gaps == (DEFAULT_AXLE_GAP,) * 2
    # each car: 20.4 m of axles + 5 m gap = 25.4 m pitch
    assert train.front_offsets == approx((0.0, -25.4, -50.8))
    assert train.axle_offsets == approx((0.0, -2.4, -18.0, -20.4,
                                         -25.4, -27.8, -43.4, -45.8,
                                         -50.8, -53.2, -68.8, -71.2))
    assert train.length == approx(71.2)


def test_uniform_train_with_custom_gap(car):
    train = Train.uniform(car, 2, gap=3.0)
    assert train.front_offsets == approx((0.0, -23.4))
    assert train.length == approx(43.8)


def test_ten_car_train_length(car):
    # 10 x 20.4 m + 9 x 5 m
    assert Train.uniform(car, 10).length == approx(249.0)


def test_mixed_train_offsets():
    force = MovingForce(axle_loads=(1e5, 1e5, 1e5), axle_spacings=(2.0, 3.0))  # 0, -2, -5
    half = HalfCar(body_mass=4e4, body_pitch_inertia=2e6, wheel_mass=6e3, stiffness=5e5,
                   damping=9e4, half_wheelbase=8.75)  # 0, -17.5
    sprung = SprungMass(body_mass=1e4, stiffness=1e6, damping=1e4)  # 0
    train = Train(vehicles=(force, half, sprung), gaps=(4.0, 6.0))
    assert train.front_offsets == approx((0.0, -9.0, -32.5))
    assert train.axle_offsets == approx((0.0, -2.0, -5.0, -9.0, -26.5, -32.5))
    assert train.length == approx(32.5)


def test_single_vehicle_is_wrapped_into_a_train(car):
    sc = Scenario(bridge=table1_bridge(), train=car, speed=kmh(300))
    assert isinstance(sc.train, Train)
    assert sc.train.vehicles == (car,)


# ----------------------------------------------------------------------------- end time
def test_end_time_whole_crossing(car):
    v = kmh(300)
    sc = Scenario(bridge=table1_bridge(), train=car, speed=v)
    # front axle at s = 0 at t = 0; last axle at -20.4 m must travel to s = 30 m along the deck
    # axis, which it does at v R / R_t (the track lies 2.63 m outside the axis, R_t = R + 2.63)
    ratio = 5000.0 / (5000.0 + 2.63)
    assert sc.deck_arc_ratio == approx(ratio)
    assert sc.end_time == approx((30.0 + 20.4) / (v * ratio))
    assert sc.end_time == approx(0.6048 / ratio)


def test_end_time_with_start_offset_and_tail(car):
    v = kmh(200)
    sc = Scenario(bridge=table1_bridge(), train=Train.uniform(car, 2), speed=v,
                  front_start=-10.0, tail=0.5)
    # last axle at -10 - 45.8 = -55.8 m; it leaves at s = 30 m, then 0.5 s of free vibration
    assert sc.end_time == approx((30.0 + 55.8) / (v * sc.deck_arc_ratio) + 0.5)


def test_duration_overrides_crossing_and_tail(car):
    sc = Scenario(bridge=table1_bridge(), train=car, speed=kmh(300), duration=0.25, tail=1.0)
    assert sc.end_time == 0.25


# ----------------------------------------------------------------------------- curve and cant
@pytest.mark.parametrize(("side", "track_radius"), [("outer", 5000.0 + TRACK_OFFSET),
                                                    ("inner", 5000.0 - TRACK_OFFSET)])
def test_track_radius_and_balanced_cant(car, side, track_radius):
    v = kmh(300)
    bridge = table1_bridge(radius=5000.0, cant="balanced", track=TrackPosition(side=side))
    sc = Scenario(bridge=bridge, train=car, speed=v)
    assert sc.track_radius == approx(track_radius)
    assert sc.cant_angle == approx(math.atan(v**2 / (track_radius * STANDARD_GRAVITY)))
    # Eq. (32)'s small-angle form differs by O(phi^3): about 0.14 rad here
    assert sc.cant_angle == pytest.approx(v**2 / (track_radius * STANDARD_GRAVITY), rel=1e-2)


def test_balanced_cant_uses_the_scenario_gravity(car):
    v, g = kmh(250), 9.0
    sc = Scenario(bridge=table1_bridge(radius=4000.0, cant="balanced"), train=car, speed=v, g=g)
    assert sc.cant_angle == approx(math.atan(v**2 / ((4000.0 + TRACK_OFFSET) * g)))


def test_given_cant_is_returned_unchanged(car):
    sc = Scenario(bridge=table1_bridge(radius=5000.0, cant=0.1), train=car, speed=kmh(300))
    assert sc.cant_angle == 0.1


def test_straight_bridge_has_infinite_track_radius_and_no_balanced_cant(car):
    sc = Scenario(bridge=table1_bridge(radius=math.inf, cant="balanced"), train=car,
                  speed=kmh(300))
    assert sc.track_radius == math.inf
    assert sc.cant_angle == 0.0
