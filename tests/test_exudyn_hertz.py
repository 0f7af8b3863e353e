"""The elastic (Hertz) contact of the Exudyn formulation on the main job.

Against closed forms: the contact mode's frequency in the contact-force spectrum against
sqrt(2 k_H / m_w) / (2 pi) (assembly/hertz.py); the rigid limit: as C_H grows the elastic
solution approaches the rigid one at the rate the Hertz deflection shrinks, C_H^(-2/3).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import contact_mode_closed_form

from vbi_exudyn import solve, table1_bridge
from vbi_exudyn.compare import compare
from vbi_exudyn.post.contact import contact_mode_frequency
from vbi_exudyn.specs.contact import HertzContact, hertz_coefficient

#: [s] the window: the main job's car from its start (front axle on the first support, the
#: rest on the approach track) until its front axle is 25 m onto the 30 m span; 0.3 s gives a
#: spectral resolution of 3.6 Hz
DURATION = 0.3
#: [-] elements per span (the cross-validation grid's fast mesh)
ELEMENTS = 10
#: [s] the paper's step: 200 Hz is resolved by 50 steps per period
DT = 1e-4
#: [s] the spectrum is taken from here on (the entry onto the deck)
SPECTRUM_FROM = 0.02
#: [Hz] frequencies below this are the vehicle's and the bridge's, not the contact mode
SPECTRUM_ABOVE = 60.0
#: [-] contact-mode frequency against the closed form: the closed form neglects the primary
#: suspension (0.55e6 N/m per axle box against 2 x 1.1e9 N/m) and the deck's participation;
#: measured: 203.6 Hz against 201.1 Hz (1.2 %, one bin of 3.6 Hz)
FREQUENCY_TOLERANCE = 3e-2
#: [-] observed order of the rigid limit per decade of C_H: the Hertz deflection, which is
#: what separates the two, scales as C_H^(-2/3); measured (bridge vertical, car
#: body vertical; C_H x 1 -> 10 -> 100): 0.79 / 0.67 and 0.77 / 0.68
LIMIT_ORDER = (0.5, 0.9)


@pytest.fixture(scope="module")
def runs():
    from models.main_job import SCENARIO
    from vbi_exudyn.solvers.exudyn_solver import ExudynOptions

    sc = dataclasses.replace(SCENARIO, bridge=table1_bridge(radius=5000.0,
                             elements_per_span=ELEMENTS), duration=DURATION)
    c0 = hertz_coefficient(sc.train.vehicles[0].wheel_radius)
    opt = ExudynOptions(dt=DT)
    out = {"rigid": solve(sc, "exudyn", options=opt)}
    for k in (1.0, 10.0):
        out[k] = solve(dataclasses.replace(sc, contact=HertzContact(coefficient=k * c0)),
                       "exudyn", options=opt)
    return sc, c0, out


def test_contact_mode_frequency(runs):
    """The wheelset bouncing on its two linearised Hertz springs: the largest peak of the
    front wheelset's total normal force above 60 Hz lies at sqrt(2 k_H / m_w) / (2 pi), k_H at
    the static wheel load M g / 8 (201 Hz for the Zhai car)."""
    sc, c0, out = runs
    expected = contact_mode_closed_form(sc, c0)
    r = out[1.0]
    peak = contact_mode_frequency(r, start=SPECTRUM_FROM, above=SPECTRUM_ABOVE)
    print(f"contact mode {peak:.1f} Hz, closed form {expected:.1f} Hz")
    assert peak == pytest.approx(expected, rel=FREQUENCY_TOLERANCE)
    assert not (~r.contact_state).any()  # no wheel lifts on the smooth main job


def test_elastic_approaches_rigid_as_the_hertz_constant_grows(runs):
    """Bridge and car-body histories of C_H and 10 C_H against the rigid run: the difference
    shrinks by 10^p with p near the deflection's 2/3 (LIMIT_ORDER)."""
    _sc, _c0, out = runs
    rigid = out["rigid"]
    for q in ("bridge.vertical", "carbody.vertical"):
        d = [compare(rigid, out[k], quantities=[q]).diffs[q] for k in (1.0, 10.0)]
        ratios = [x.max_abs / x.reference_peak for x in d]
        order = math.log10(ratios[0] / ratios[1])
        print(q, [f"{r:.2e}" for r in ratios], f"order {order:.2f}")
        assert ratios[0] < 5e-3  # the elastic solution is already close to the rigid one
        assert LIMIT_ORDER[0] < order < LIMIT_ORDER[1], (q, ratios, order)


#: [-] momentum balance of the vehicle, relative to its weight: Exudyn's generalized-alpha
#: satisfies the equations of motion at every step to its Newton tolerance (1e-10 of the
#: weight); measured: 1.8e-10 in flight, 2.3e-9 in contact (condensation: Newmark's
#: linear step, to round-off)
MOMENTUM_TOLERANCE = 1e-8


@pytest.mark.parametrize("solver", ["exudyn", "condensation"])
def test_flight_phases_are_free_flight_of_the_centre_of_mass(solver):
    """A sprung mass (10 t on 1 t, single contact, C = 1e11 N/m^1.5) hits a 2 mm, 1 m cosine
    bump at 300 km/h and hops: while its wheel is off the rail no external force but gravity
    acts, so its centre of mass falls freely, sum m_i a_i = -M g (the free-flight closed form);
    in contact sum m_i a_i = -M g + lambda_N.  The hops are read with post/contact.py."""
    from vbi_exudyn import Scenario, SprungMass, kmh
    from vbi_exudyn.post.contact import result_lift_intervals
    from vbi_exudyn.solvers.exudyn_solver import ExudynOptions
    from vbi_exudyn.specs.excitation import RailDefect

    body, wheel = 10e3, 1e3
    veh = SprungMass(body_mass=body, stiffness=1e6, damping=1e4, wheel_mass=wheel)
    bump = RailDefect(position=10.0, length=1.0, depth=2e-3, kind="bump")
    sc = Scenario(bridge=table1_bridge(radius=math.inf, elements_per_span=ELEMENTS), train=veh,
                  speed=kmh(300), front_start=2.0, duration=0.2, defects=(bump,),
                  contact=HertzContact(coefficient=1e11))
    # Newmark (condensation) satisfies the equations of motion at every step to round-off
    r = solve(sc, "exudyn", options=ExudynOptions(dt=DT)) if solver == "exudyn" else solve(
        sc, "condensation", dt=DT)
    hops = [i for i in result_lift_intervals(r) if i.wheel == 0 and math.isfinite(i.end)]
    assert len(hops) >= 3 and all(i.duration > 5e-3 for i in hops)  # real hops, no flicker
    assert all(i.recontact_peak > 10 * r.static_contact_forces[0, 0] for i in hops[:3])
    weight = (body + wheel) * sc.g
    momentum = r.vehicle_acceleration @ np.array([body, wheel])  # [N] sum m_i a_i
    lifted = ~r.contact_state[:, 0, 0]
    assert lifted.sum() > 100
    np.testing.assert_allclose(momentum[lifted], -weight, rtol=0.0,
                               atol=MOMENTUM_TOLERANCE * weight)
    touching = ~lifted
    np.testing.assert_allclose(momentum[touching], -weight + r.normal_forces[touching, 0].sum(-1),
                               rtol=0.0, atol=MOMENTUM_TOLERANCE * weight)



#: [-] static wheel loads of the Exudyn pre-run's equilibrium against the closed form at
#: balanced cant, relative: the Hertz deflections (75 um) and the suspension's static
#: deformation move the bodies by microns against metres of lever arm
STATIC_LOAD_TOLERANCE = 2e-3
#: [-] the largest normal force of a short smooth run from that equilibrium, relative to the
#: largest static load: the deck deflects under the car from its unloaded state (the bridge's
#: dynamic amplification on smooth track, a few per cent)
START_OVERSHOOT = 1.1
#: [m] the largest |gap| recorded in that run (Exudyn's residual under elastic contact): the
#: static penetration (P0 / C_H)^(2/3) = 75 um with room for the deck's dynamics; a lifted
#: wheel is millimetres
GAP_BOUND = 2e-4


@pytest.mark.parametrize("cant", [0.07, "balanced"])
def test_canted_curve_starts_every_wheel_on_its_rail(cant):
    """Near balanced cant the unilateral Hertz law let the pre-run's wheelsets hop off their
    rails (0.05 s pre-run steps against the 5 ms contact mode): the crossing started with a
    wheel 47 mm up and landed it at 3.6 MN.  From the pre-run's bilateral law every wheel starts
    on its rail: at balanced cant each carries the closed-form load M sqrt(g^2 + a_c^2) / 8
    (weight and centrifugal force resolved along the track normal, a_c = v^2 / R, four
    identical wheelsets), and at 0.07 rad the loads of the condensation solver's equilibrium;
    the run stays near the static loads with every wheel touching."""
    from vbi_exudyn import Scenario, default_car3d, kmh
    from vbi_exudyn.solvers.exudyn_solver import ExudynOptions

    radius, speed = 5000.0, kmh(250)
    car = default_car3d()
    sc = Scenario(bridge=table1_bridge(radius=radius, cant=cant, elements_per_span=ELEMENTS),
                  train=car, speed=speed, contact=HertzContact(), duration=0.01)
    r = solve(sc, "exudyn", options=ExudynOptions(dt=DT))
    n0 = r.normal_forces[0]
    if cant == "balanced":
        expected = np.full_like(n0, car.total_mass * math.hypot(sc.g, speed**2 / radius) / 8.0)
    else:
        expected = solve(sc, "condensation", dt=DT).static_contact_forces[:, :2]
    print("t = 0 normal forces [kN]", np.round(n0 / 1e3, 2))
    np.testing.assert_allclose(n0, expected, rtol=STATIC_LOAD_TOLERANCE)
    assert r.contact_state.all()
    assert r.normal_forces.max() < START_OVERSHOOT * expected.max()
    assert r.constraint_residual.max() < GAP_BOUND
