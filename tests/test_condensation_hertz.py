"""The elastic (Hertz) contact of the condensation solver.

Against closed forms: the rigid limit (the difference to rigid contact shrinks as the Hertz
deflection, C_H^(-2/3)) and the contact mode's frequency, sqrt(2 k_H / m_w) / (2 pi).
Formulation against formulation (the Exudyn formulation's own elastic contact, which shares
no contact-force code): raw histories on the main job and the three-car straight case with
the cross-validation grid's tolerances, the lift intervals and re-contact peaks of a wheel
hopping off a rail dip at 300 km/h, and a four-span viaduct under two cars (the large path).
Path against path: the large path (banded S_B, column cache, pair polynomials, chord Newton)
forced on bridges the compact path (dense S_B^-1, exact Newton) also solves: the same root of
the same contact-space system, equal to round-off.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import contact_mode_closed_form, static_wheel_load

from vbi_exudyn import (
    Bridge,
    Hunting,
    Irregularities,
    Scenario,
    SprungMass,
    Train,
    default_car3d,
    kmh,
    solve,
    table1_bridge,
    table1_section,
)
from vbi_exudyn.assembly import hertz
from vbi_exudyn.compare import compare
from vbi_exudyn.post.contact import contact_mode_frequency
from vbi_exudyn.specs.contact import HertzContact, hertz_coefficient

#: [s] the main job's car from its start (front axle on the first support, the rest on the
#: approach track: the weight is not put suddenly on the deck, whose contact-mode ringing
#: would not die out without contact damping) until its front axle is 25 m onto the span
DURATION = 0.3
#: [-] elements per span (the cross-validation grid's fast mesh)
ELEMENTS = 10
#: [s] the paper's step: the 200 Hz contact mode is resolved by 50 steps per period
DT = 1e-4
#: [s] the spectrum is taken from here on (the entry onto the deck); frequencies below
#: SPECTRUM_ABOVE [Hz] are the vehicle's and the bridge's
SPECTRUM_FROM, SPECTRUM_ABOVE = 0.02, 60.0
#: [-] contact-mode frequency against the closed form, which neglects the primary suspension
#: and the deck's participation; measured: 203.5 Hz against 201.1 Hz (one bin of
#: 3.6 Hz), 10 C_H 442.7 vs 433.2 Hz, 100 C_H 917.5 vs 933.2 Hz (the Exudyn formulation's too)
FREQUENCY_TOLERANCE = 3e-2
#: [-] observed order of the rigid limit per decade of C_H, near the Hertz deflection's 2/3;
#: measured (C_H x 1 -> 10 -> 100): bridge vertical 3.2e-6 -> 6.6e-7 -> 3.9e-7
#: (0.68, then 0.23: a floor of the position-level limit against the paper's acceleration-level
#: rigid scheme, both Newmark), car body vertical 1.3e-3 -> 2.2e-4 -> 4.7e-5 (0.77, 0.67)
LIMIT_ORDER = (0.5, 0.9)


def _main_job(contact):
    from models.main_job import SCENARIO

    return dataclasses.replace(SCENARIO, bridge=table1_bridge(radius=5000.0,
                               elements_per_span=ELEMENTS), duration=DURATION, contact=contact)


@pytest.fixture(scope="module")
def runs():
    sc = _main_job("rigid")
    c0 = hertz_coefficient(sc.train.vehicles[0].wheel_radius)
    out = {"rigid": solve(sc, "condensation", dt=DT)}
    for k in (1.0, 10.0, 100.0):
        out[k] = solve(dataclasses.replace(sc, contact=HertzContact(coefficient=k * c0)),
                       "condensation", dt=DT)
    return sc, c0, out


def test_contact_mode_frequency(runs):
    """The front wheelset bouncing on its two linearised Hertz springs: the largest peak of its
    total normal force above 60 Hz lies at sqrt(2 k_H / m_w) / (2 pi), k_H at M g / 8."""
    sc, c0, out = runs
    expected = contact_mode_closed_form(sc, c0)
    r = out[1.0]
    peak = contact_mode_frequency(r, start=SPECTRUM_FROM, above=SPECTRUM_ABOVE)
    print(f"contact mode {peak:.1f} Hz, closed form {expected:.1f} Hz")
    assert peak == pytest.approx(expected, rel=FREQUENCY_TOLERANCE)
    assert r.contact_state.all()  # no wheel lifts on the smooth main job


def test_elastic_approaches_rigid_as_the_hertz_constant_grows(runs):
    """Bridge and car-body histories of C_H, 10 C_H (and 100 C_H for the car body) against the
    rigid run: the difference shrinks by 10^p per decade with p near 2/3 (LIMIT_ORDER)."""
    _sc, _c0, out = runs
    rigid = out["rigid"]
    for q, factors in (("bridge.vertical", (1.0, 10.0)),
                       ("carbody.vertical", (1.0, 10.0, 100.0))):
        ratios = []
        for k in factors:
            d = compare(rigid, out[k], quantities=[q]).diffs[q]
            ratios.append(d.max_abs / d.reference_peak)
        orders = [math.log10(a / b) for a, b in zip(ratios[:-1], ratios[1:], strict=True)]
        print(q, [f"{r:.2e}" for r in ratios], "orders", [f"{o:.2f}" for o in orders])
        assert ratios[0] < 5e-3  # the elastic solution is already close to the rigid one
        assert all(LIMIT_ORDER[0] < o < LIMIT_ORDER[1] for o in orders), (q, ratios, orders)


def test_gap_is_the_residual_and_the_law_holds(runs):
    """The recorded residual is the largest gap: at rest on the approach track the static
    deflection of the heaviest wheel; afterwards it never exceeds the deflection of the
    largest recorded normal force under (H1)."""
    _sc, c0, out = runs
    r = out[1.0]
    assert r.constraint_residual[0] == pytest.approx(
        float(hertz.static_deflection(r.normal_forces[0].max(), c0)), rel=1e-12)
    bound = float(hertz.static_deflection(r.normal_forces.max(), c0))
    assert r.constraint_residual.max() <= bound * (1 + 1e-9)
    # the static forces reported are those of the Hertz equilibrium the run starts from
    np.testing.assert_array_equal(r.static_contact_forces, r.contact_forces[0])


# ---- formulation against formulation (raw histories, same dt)


def _three_cars(contact):
    """Three cars on the straight bridge from the start (front axle on the first support), the
    first car crossing and the second entering (0.5 s)."""
    return Scenario(bridge=table1_bridge(radius=math.inf, elements_per_span=ELEMENTS),
                    train=Train.uniform(default_car3d(), 3), speed=kmh(300), duration=0.5,
                    contact=contact)


#: (scenario, law) pairs: both laws on the main job; the three cars (20 s) with the Hertz law only
CROSS_CASES = [(_main_job, HertzContact()), (_main_job, HertzContact(linearised=True)),
               (_three_cars, HertzContact())]


@pytest.mark.parametrize("build, law", CROSS_CASES,
                         ids=["main-job-hertz", "main-job-linearised", "straight-3car-hertz"])
def test_cross_validation_with_elastic_contact_raw(build, law):
    """Condensation against Exudyn with elastic contact, dt = 1e-4, the grid's tolerances
    (validation/cross.py: bridge 0.5 %, contact forces and car body 2 %) on raw contact forces.
    Measured (Hertz): main job bridge <= 2.7e-3 (torsion), normal 8.8e-3,
    tangential 6.1e-4, car body vertical 1.1e-2, lateral 7.9e-3 of its scale; three cars
    straight all <= 3.6e-4."""
    from vbi_exudyn.solvers.exudyn_solver import ExudynOptions
    from vbi_exudyn.validation import cross

    sc = build(law)
    c = solve(sc, "condensation", dt=DT)
    e = solve(sc, "exudyn", options=ExudynOptions(dt=DT))
    d = cross.differences(c, e, contact_cutoff_hz=None)  # raw contact forces
    bad = {k: f"{a / s:.2e}" for k, (a, s) in d.items() if a / s > cross.TOLERANCES[k]}
    print({k: f"{a / s:.2e}" for k, (a, s) in d.items()})
    assert not bad, bad
    assert c.contact_state.all() and e.contact_state.all()


#: [s] the hopping run, and the lifts compared: those starting before HOP_CUT [s].  The front
#: bogie's wheels hop every ~6 ms from 110 ms on; measured, both formulations: no lift starts
#: in 176.3-181.3 ms and every hop started before lands by 179 ms, so HOP_CUT cuts no interval
#: and each compared re-contact peak's window (10 ms or until the next lift) ends in the run
HOP_DURATION, HOP_CUT = 0.2, 0.18
#: [-] steps within which each lift interval's start and end must agree
HOP_STEPS = 2
#: [-] re-contact peaks; measured: <= 0.84 %, every start and end within
#: two steps, without contact damping (later hops drift apart: the bouncing is sensitive)
PEAK_TOLERANCE = 5e-2


def test_lift_intervals_and_recontact_peaks_agree_with_exudyn():
    """A 2 mm, 2 m (D2) dip on both rails at 300 km/h on the straight bridge: the front bogie's
    wheels hop (undamped contact: several hops each).  Both formulations find the same lift
    intervals (start and end within HOP_STEPS steps) and re-contact peaks (PEAK_TOLERANCE)."""
    from vbi_exudyn.post.contact import result_lift_intervals
    from vbi_exudyn.solvers.exudyn_solver import ExudynOptions
    from vbi_exudyn.specs.excitation import RailDefect

    dip = RailDefect(position=10.0, length=2.0, depth=2e-3, shape="cosine_squared")
    sc = Scenario(bridge=table1_bridge(radius=math.inf, elements_per_span=ELEMENTS),
                  train=default_car3d(), speed=kmh(300), duration=HOP_DURATION, defects=(dip,),
                  contact=HertzContact())
    c = result_lift_intervals(solve(sc, "condensation", dt=DT))
    e = result_lift_intervals(solve(sc, "exudyn", options=ExudynOptions(dt=DT)))
    def compared(intervals):
        return sorted((i for i in intervals if i.start < HOP_CUT),
                      key=lambda i: (i.axle, i.wheel, i.start))

    c, e = compared(c), compared(e)
    load = static_wheel_load(sc)  # [N]
    assert len(c) >= 25 and [(i.axle, i.wheel) for i in c] == [(i.axle, i.wheel) for i in e]
    for a, b in zip(c, e, strict=True):
        assert math.isfinite(a.end) and math.isfinite(b.end)  # every hop lands in the run
        assert abs(a.start_index - b.start_index) <= HOP_STEPS, (a, b)
        assert abs(a.end_index - b.end_index) <= HOP_STEPS, (a, b)
        assert a.recontact_peak == pytest.approx(b.recontact_peak, rel=PEAK_TOLERANCE)
        assert a.recontact_peak > 2 * load  # real impacts (measured 200-270 kN)


# ---- path against path: the large path forced where the compact one runs too

#: [-] large path against compact path with elastic contact, relative to each quantity's peak:
#: the same contact-space system each step, its root found to NEWTON_TOLERANCE (1e-12) of the
#: static load by both (exact Newton / chord Newton), so only round-off may separate them (the
#: rigid paths' IDENTITY_TOLERANCE, test_condensation_solver.py).  Measured: <= 1.2e-12
#: (vehicle accelerations), bridge <= 3e-14, contact forces <= 2.6e-13, on every case below
PATH_TOLERANCE = 1e-8


def _two_spans(train, **kw):
    """Two 30 m spans of 4 elements (76 bridge DOFs: the compact path's size), R = 5000 m,
    300 km/h from front_start = 40 m for 0.3 s: wheelsets leave the far end and enter from the
    approach track during the run."""
    bridge = Bridge(spans=(30.0, 30.0), section=table1_section(), elements_per_span=4,
                    radius=5000.0)
    return Scenario(bridge=bridge, train=train, speed=kmh(300), front_start=40.0, duration=0.3,
                    **kw)


def _mixed_train():
    """A power car, a sprung mass (a planar wheel: one normal contact) and three Zhai cars:
    vehicle blocks of unequal shape and fewer contacts than the padded three."""
    from vbi_exudyn.library.vehicles import zhai_power

    car = default_car3d()
    return Train(vehicles=(zhai_power(), SprungMass(body_mass=20e3, stiffness=2e6, damping=2e4,
                                                    wheel_mass=1.5e3), car, car, car),
                 gaps=(5.0,) * 4)


#: id -> scenario: five cars (60 multipliers) smooth; with irregularities; with irregularities
#: and hunting (G from two congruences); the mixed train under the linearised law (the planar
#: wheel needs a given C_H)
PATH_CASES = {
    "5car-smooth": lambda: _two_spans(Train.uniform(default_car3d(), 5), contact=HertzContact()),
    "5car-excited": lambda: _two_spans(Train.uniform(default_car3d(), 5), contact=HertzContact(),
                                       irregularities=Irregularities()),
    "5car-excited-hunting": lambda: _two_spans(Train.uniform(default_car3d(), 5),
                                               contact=HertzContact(),
                                               irregularities=Irregularities(),
                                               hunting=Hunting()),
    "mixed-linearised": lambda: _two_spans(_mixed_train(), contact=HertzContact(
        coefficient=hertz_coefficient(default_car3d().wheel_radius), linearised=True)),
}


def _forced_large(sc, monkeypatch, dt):
    """``sc`` solved on the condensation solver's large path (the compact one's size limit set
    to zero), checked to have taken it."""
    from vbi_exudyn.solvers.condensation import elastic, solver

    built = []
    init = elastic.ElasticLargeOperators.__init__

    def spy(self, *args, **kw):
        built.append(self)
        init(self, *args, **kw)

    with monkeypatch.context() as mp:
        mp.setattr(solver, "DENSE_PROPAGATION_MAX_DOF", 0)
        mp.setattr(elastic.ElasticLargeOperators, "__init__", spy)
        r = solve(sc, "condensation", dt=dt)
    assert len(built) == 1
    return r


def _path_differences(large, compact) -> dict[str, float]:
    def rel(a, b):
        return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))

    d = {f"bridge.{q}": rel(large.bridge[q], compact.bridge[q])
         for q in ("vertical", "radial", "torsion")}
    d["contact_forces"] = rel(large.contact_forces, compact.contact_forces)
    d["vehicle_acceleration"] = rel(large.vehicle_acceleration, compact.vehicle_acceleration)
    d["residual (gap)"] = rel(large.constraint_residual, compact.constraint_residual)
    return d


@pytest.mark.parametrize("case", list(PATH_CASES))
def test_large_path_equals_compact_path_with_elastic_contact(case, monkeypatch):
    """Every history of the large path equals the compact path's to round-off (PATH_TOLERANCE),
    and so does every wheel's contact state; dt = 5e-4 s (ten steps per contact-mode period:
    a larger beta h^2 k G, so a slower chord Newton, than at the paper's step)."""
    sc = PATH_CASES[case]()
    dt = 5e-4
    compact = solve(sc, "condensation", dt=dt)
    large = _forced_large(sc, monkeypatch, dt)
    d = _path_differences(large, compact)
    print(case, {k: f"{v:.1e}" for k, v in d.items()})
    assert all(v < PATH_TOLERANCE for v in d.values()), d
    np.testing.assert_array_equal(large.contact_state, compact.contact_state)
    np.testing.assert_array_equal(large.static_contact_forces, large.contact_forces[0])


def test_loss_of_contact_on_the_large_path():
    """The hopping run of test_lift_intervals_and_recontact_peaks_agree_with_exudyn (2 mm, 2 m
    (D2) dip, 300 km/h, straight) on the large path: the same lift intervals as the compact
    path, step for step, and the same forces to round-off (PATH_TOLERANCE) while the front
    bogie's wheels hop."""
    import _pytest.monkeypatch

    from vbi_exudyn.post.contact import result_lift_intervals
    from vbi_exudyn.specs.excitation import RailDefect

    dip = RailDefect(position=10.0, length=2.0, depth=2e-3, shape="cosine_squared")
    sc = Scenario(bridge=table1_bridge(radius=math.inf, elements_per_span=ELEMENTS),
                  train=default_car3d(), speed=kmh(300), duration=HOP_DURATION, defects=(dip,),
                  contact=HertzContact())
    compact = solve(sc, "condensation", dt=DT)
    with _pytest.monkeypatch.MonkeyPatch.context() as mp:
        large = _forced_large(sc, mp, DT)
    c, la = result_lift_intervals(compact), result_lift_intervals(large)
    assert len(c) >= 25  # the front bogie hops (measured: 28 intervals before 0.18 s)
    key = [(i.axle, i.wheel, i.start_index, i.end_index) for i in c]
    assert key == [(i.axle, i.wheel, i.start_index, i.end_index) for i in la]
    d = _path_differences(large, compact)
    print({k: f"{v:.1e}" for k, v in d.items()})
    assert all(v < PATH_TOLERANCE for v in d.values()), d


# ---- formulation against formulation on a viaduct (the large path)


def _viaduct_window(hunting: bool, contact):
    """models/viaduct.py's viaduct cut to 4 x 32 m (20 elements per span: 489 bridge DOFs, the
    large path) under two cars at 350 km/h, uncanted R = 7000 m, its German-low irregularities
    (and hunting), its cross-check window (0.2 s from the front at 70 % of the deck)."""
    from models import viaduct

    case = viaduct.Viaduct(spans=4, cars=2, cant=0.0)
    sc = case.scenario(front_start=viaduct.CROSS_FRONT_FRACTION * case.spans * viaduct.SPAN,
                       duration=viaduct.CROSS_WINDOW)
    return viaduct, case, dataclasses.replace(sc, contact=contact,
                                              hunting=sc.hunting if hunting else None)


@pytest.mark.parametrize("hunting", [False, pytest.param(True, marks=pytest.mark.slow)],
                         ids=["irregularities", "irregularities-hunting"])
def test_viaduct_cross_validation_with_elastic_contact(hunting):
    """The condensation solver's large path with Hertz contact (full FE and modal bridge)
    against the Exudyn formulation's Hertz contact on its modal bridge (the same basis, 120/7
    modes per span) on the viaduct window: the grid's ten-car quantities within its
    tolerances (validation/cross.py: bridge 1 % with the modal bridge, contact forces 3 %
    after its 50 Hz low-pass), compared from EXCITED_START_SKIP on, dt = 1e-4 s.  Measured
    (condensation FE vs Exudyn; irregularities / with hunting): bridge vertical
    1.7e-3 / 2.3e-3, radial 6.3e-4 / 6.7e-4, torsion 8.6e-3 / 9.1e-3 (the modal truncation:
    condensation FE vs modal 7.3e-3 / 7.9e-3, rigid contact 9.1e-3), contact normal 1.5e-2 /
    1.4e-2, tangential 6.1e-3 / 5.1e-3.  Unfiltered the normal forces differ by 5.1e-2 / 6.3e-2
    of the peak, in the 150-300 Hz band of the undamped contact mode (rigid: 1.1e-2)."""
    from vbi_exudyn import SolverOptions
    from vbi_exudyn.solvers.exudyn_solver import ExudynOptions
    from vbi_exudyn.validation import cross

    viaduct, case, sc = _viaduct_window(hunting, HertzContact())
    modes = int(math.ceil(viaduct.MODES_PER_SPAN * case.spans))
    dt = viaduct.CROSS_DT
    runs = {"condensation fe": solve(sc, "condensation", options=SolverOptions(dt=dt)),
            "condensation modal": solve(sc, "condensation", options=SolverOptions(
                dt=dt, bridge="modal", modes=modes)),
            "exudyn modal": solve(sc, "exudyn", options=ExudynOptions(dt=dt, bridge="modal",
                                                                      modes=modes))}
    runs = {k: cross.window(r, cross.EXCITED_START_SKIP) for k, r in runs.items()}
    grid_case = cross.Case(radius=case.radius, vehicles=case.cars, speed_kmh=case.speed * 3.6,
                           cant=case.cant, excited=True, spans=cross.MULTISPAN_SPANS)
    bad = []
    for a in ("condensation fe", "condensation modal"):
        d = cross.differences(runs[a], runs["exudyn modal"], lateral_scale=None)
        ratios = {q: d[q][0] / d[q][1] for q in grid_case.tolerances}
        print(a, {q: f"{r:.2e}" for q, r in ratios.items()})
        bad += [f"{a}: {q} {r:.2e} > {grid_case.tolerances[q]:.0e}" for q, r in ratios.items()
                if not r <= grid_case.tolerances[q]]
    assert not bad, bad
    if not hunting:  # with hunting a wheel of axle 3 grazes (condensation 0 N, Exudyn 32 N)
        assert all(r.contact_state.all() for r in runs.values())
