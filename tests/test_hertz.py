"""The Hertz contact law (spec, closed forms) and its refusal by the solver
that does not implement it (dense).

Against closed forms: Zhai's G fits at hand-computed values, (H1)-(H4) of specs/contact.py and
their inverse relations, the contact-mode frequency of a mass on two springs.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from vbi_exudyn import Scenario, SprungMass, Train, default_car3d, kmh, solve, table1_bridge
from vbi_exudyn.assembly import hertz
from vbi_exudyn.specs.contact import HertzContact, hertz_coefficient, zhai_contact_constant

#: [-] closed forms evaluated in floating point: a few ulps of products and powers
ROUND_OFF = 1e-12


def test_zhai_constant_by_hand():
    # G = 4.57 R^-0.149 1e-8 and 3.86 R^-0.115 1e-8 at R = 0.46 m, evaluated by hand (logs)
    assert zhai_contact_constant(0.46, "worn") == pytest.approx(4.57e-8 * math.exp(0.149 * 0.776529),
                                                               rel=1e-6)
    assert zhai_contact_constant(0.46, "conical") == pytest.approx(
        3.86e-8 * math.exp(0.115 * 0.776529), rel=1e-6)
    # C_H = G^-3/2: Zhai's P = (delta / G)^(3/2) at delta = G gives 1 N
    c = hertz_coefficient(0.46)
    assert c * zhai_contact_constant(0.46) ** 1.5 == pytest.approx(1.0, rel=ROUND_OFF)
    assert 8.5e10 < c < 8.7e10  # the size quoted in the module docstring


def test_law_closed_forms():
    c, p0 = 8.6e10, 8.0e4
    d0 = hertz.static_deflection(p0, c)
    # the static deflection carries the load, and the law is zero off contact
    assert hertz.hertz_force(d0, c) == pytest.approx(p0, rel=ROUND_OFF)
    assert hertz.hertz_force(-1e-4, c) == 0.0 and hertz.hertz_stiffness(-1e-4, c) == 0.0
    # stiffness is the derivative of the force (central difference, O(h^2) ~ 1e-9 relative)
    h = 1e-9
    fd = (hertz.hertz_force(d0 + h, c) - hertz.hertz_force(d0 - h, c)) / (2 * h)
    assert hertz.hertz_stiffness(d0, c) == pytest.approx(fd, rel=1e-6)
    # k_H = (3/2) P0 / delta_0 = k(delta_0)
    k = hertz.linearised_stiffness(p0, c)
    assert k == pytest.approx(1.5 * p0 / d0, rel=ROUND_OFF)
    assert k == pytest.approx(hertz.hertz_stiffness(d0, c), rel=ROUND_OFF)
    # the tangent: P0 at delta_0, zero from delta_0 / 3 down, slope k_H
    assert hertz.linearised_force(d0, c, p0) == pytest.approx(p0, rel=ROUND_OFF)
    assert hertz.linearised_force(d0 / 3 * (1 - 1e-9), c, p0) == 0.0
    assert hertz.linearised_force(d0 / 3 * (1 + 1e-6), c, p0) > 0.0
    assert hertz.linearised_force(2 * d0, c, p0) == pytest.approx(p0 + k * d0, rel=ROUND_OFF)
    # the tangent lies below the convex law everywhere (tangent of a convex function)
    d = np.linspace(0.0, 3 * d0, 50)
    assert np.all(hertz.linearised_force(d, c, p0) <= hertz.hertz_force(d, c) * (1 + ROUND_OFF))


def test_contact_frequency_is_mass_on_two_springs():
    # m x'' + 2 k x = 0: omega^2 = 2 k / m; 2400 kg, 1.2e9 N/m -> 159.2 Hz
    f = hertz.contact_frequency(2400.0, 1.2e9)
    assert f == pytest.approx(math.sqrt(2 * 1.2e9 / 2400.0) / (2 * math.pi), rel=ROUND_OFF)
    assert f == pytest.approx(159.15, abs=0.01)
    assert hertz.contact_frequency(2400.0, 1.2e9, contacts=1) == pytest.approx(f / math.sqrt(2))


def test_spec_collects_every_problem():
    with pytest.raises(ValueError) as err:
        HertzContact(tread="flat", coefficient=5e-8, linearised="yes")
    msg = str(err.value)
    assert "3 problems" in msg
    for field in ("tread", "coefficient", "linearised"):
        assert f"`HertzContact.{field}`" in msg
    assert "G**-1.5" in msg  # the likely slip (Zhai's G given as C_H) is named
    with pytest.raises(ValueError, match="HertzContact.coefficient"):
        HertzContact(coefficient=-1.0)
    assert HertzContact(coefficient=1e11).coefficient_for(None) == 1e11
    assert HertzContact().coefficient_for(0.46) == hertz_coefficient(0.46)


def _scenario(bridge=None, **kw):
    kw.setdefault("train", Train.uniform(default_car3d(), 1))
    bridge = table1_bridge(radius=math.inf, elements_per_span=4) if bridge is None else bridge
    return Scenario(bridge=bridge, speed=kmh(300), **kw)


def test_scenario_contact_field():
    assert _scenario().contact == "rigid"
    with pytest.raises(ValueError, match="`Scenario.contact` = 'hertz'"):
        _scenario(contact="hertz")
    # a planar vehicle has no wheel radius: Zhai's fit cannot be used
    with pytest.raises(ValueError, match=r"`Scenario.contact.coefficient`.*coefficient="):
        Scenario(bridge=table1_bridge(), train=SprungMass(body_mass=1e4, stiffness=1e6,
                 damping=1e4, wheel_mass=500.0), speed=kmh(100), contact=HertzContact())
    Scenario(bridge=table1_bridge(), train=SprungMass(body_mass=1e4, stiffness=1e6, damping=1e4,
             wheel_mass=500.0), speed=kmh(100), contact=HertzContact(coefficient=1e11))
    with pytest.raises(ValueError, match="wheel_radius"):
        _scenario(train=Train.uniform(dataclasses.replace(default_car3d(), wheel_radius=1.5), 1),
                  contact=HertzContact())


@pytest.mark.parametrize("solver", ["dense"])
def test_solvers_refuse_elastic_contact(solver):
    # these formulations do not implement the elastic law yet: refused before any work, never
    # run as rigid
    sc = _scenario(contact=HertzContact(), duration=0.01)
    with pytest.raises(ValueError) as err:
        solve(sc, solver=solver, dt=1e-3)
    msg = str(err.value)
    assert "`Scenario.contact`" in msg and "HertzContact" in msg and "contact='rigid'" in msg


@pytest.mark.parametrize("solver", ["exudyn", "condensation"])
def test_elastic_contact_refuses_a_sudden_entry(solver):
    with pytest.raises(ValueError, match="`Scenario.entry` = 'sudden'"):
        solve(_scenario(bridge=table1_bridge(radius=5000.0, elements_per_span=4),
                        contact=HertzContact(), entry="sudden", duration=0.01), solver, dt=1e-3)


def test_condensation_refuses_a_car_beyond_its_overturning_limit():
    # R = 2500 m uncanted at 300 km/h: the linearised car's inner wheels carry -219 N on the
    # rigid rail; unilateral, it has no static equilibrium (it tips over the outer rail)
    from vbi_exudyn.validation import cross

    sc = dataclasses.replace(cross.scenario(cross.case_named("R2500-1car-300kmh-nocant"),
                                            fast=True), contact=HertzContact(), duration=0.01)
    with pytest.raises(ValueError, match=r"`Scenario.contact`.*-219.*tip over"):
        solve(sc, "condensation", dt=1e-3)


def test_condensation_runs_elastic_contact_on_its_large_path():
    # a bridge of more than DENSE_PROPAGATION_MAX_DOF DOFs (the large path) runs elastic contact
    # the recorded residual at t = 0 is the static Hertz
    # deflection of the heaviest wheel, and no wheel lifts on the smooth straight deck
    from vbi_exudyn import build_bridge
    from vbi_exudyn.solvers import condensation

    sc = _scenario(bridge=table1_bridge(radius=math.inf, elements_per_span=80),  # 479 DOFs
                   contact=HertzContact(), duration=0.01)
    assert build_bridge(sc.bridge).n_dof > condensation.DENSE_PROPAGATION_MAX_DOF
    r = solve(sc, "condensation", dt=1e-4)
    c_h = HertzContact().coefficient_for(default_car3d().wheel_radius)
    assert r.constraint_residual[0] == pytest.approx(
        float(hertz.static_deflection(r.normal_forces[0].max(), c_h)), rel=ROUND_OFF)
    assert r.contact_state.all()


#: [-] static Hertz deflection against the closed form: the pre-run's equilibrium holds the
#: wheel loads to ~1e-10 relative on rigid track (measured: 8 gaps equal to the closed form to
#: 1e-12), so the deflection, (P / C_H)^(2/3), to 2/3 of that
STATIC_DEFLECTION_TOLERANCE = 1e-8


def _exudyn_static_gaps(sc):
    """Exudyn: every gap and normal force after the pre-run."""
    from vbi_exudyn import OutputRequest
    from vbi_exudyn.solvers.exudyn_solver import ExudynModel, ExudynOptions

    model = ExudynModel(sc, ExudynOptions(dt=1e-4), OutputRequest())
    model.relax()
    lam = np.asarray(model.system.mbs.systemData.GetAECoordinates())
    normal = np.concatenate([ax.multipliers(lam)[:2] for ax in model.system.axles])
    return model.system.gaps.values(), normal


def _condensation_static_gaps(sc):
    """Condensation: every normal row's gap W_V^T q_V - r (approach track: no bridge part) and
    normal force, at the end of a short run from the initial state (at rest: unchanged)."""
    from vbi_exudyn.assembly.coupled import CoupledModel

    r = solve(sc, "condensation", dt=1e-4)
    cm = CoupledModel(sc)
    q = r.vehicle_displacement[-1] + r.vehicle_equilibrium
    normal = np.zeros(cm.n_lambda, dtype=bool)
    for a in cm.ws_axles:
        normal[a.lam.start:a.lam.start + 2] = True
    return (cm.W_V.T @ q)[normal], r.normal_forces[-1].ravel()


@pytest.mark.parametrize("gaps_of", [_exudyn_static_gaps, _condensation_static_gaps],
                         ids=["exudyn", "condensation"])
def test_static_hertz_deflection_is_the_closed_form(gaps_of):
    """A Car3D at rest on the rigid approach track (straight, symmetric: every wheel carries
    M g / 8): in each formulation's static state every wheel's gap is -(P / C_H)^(2/3) and its
    normal force P, with C_H from Zhai's worn-tread fit at the car's wheel radius."""
    car = default_car3d()
    law = HertzContact()
    sc = _scenario(bridge=None, train=car, contact=law, front_start=-30.0, duration=0.01)
    load = car.total_mass * sc.g / 8.0
    c_h = law.coefficient_for(car.wheel_radius)
    gaps, normal = gaps_of(sc)
    assert len(gaps) == 8
    np.testing.assert_allclose(gaps, -hertz.static_deflection(load, c_h),
                               rtol=STATIC_DEFLECTION_TOLERANCE)
    np.testing.assert_allclose(normal, load, rtol=STATIC_DEFLECTION_TOLERANCE)


def test_exudyn_linearised_law_is_the_tangent_at_the_static_load():
    """HertzContact(linearised=True): the pre-run's equilibrium (the same for both laws), then
    each wheel's spring is the tangent (H4) at its load: at the end of a run the recorded
    normal force of every wheel equals linearised_force(penetration) at the load M g / 8."""
    from vbi_exudyn import OutputRequest
    from vbi_exudyn.solvers.exudyn_solver import ExudynModel, ExudynOptions

    car = default_car3d()
    law = HertzContact(linearised=True)
    sc = _scenario(train=car, contact=law, front_start=-2.0, duration=0.05)
    model = ExudynModel(sc, ExudynOptions(dt=1e-4), OutputRequest())
    res = model.run()
    load = car.total_mass * sc.g / 8.0
    c_h = law.coefficient_for(car.wheel_radius)
    np.testing.assert_allclose(model.system.gaps.loads, load, rtol=STATIC_DEFLECTION_TOLERANCE)
    normal = res.normal_forces[-1].ravel()  # axle by axle, [right, left]
    expected = hertz.linearised_force(-model.system.gaps.values(), c_h, load)
    assert np.ptp(normal) > 1.0  # the wheels moved off the static load (the bridge's entry)
    np.testing.assert_allclose(normal, expected, rtol=1e-9)
