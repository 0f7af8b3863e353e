"""Every formulation fills every :class:`Result` field with the same meaning.

Each formulation (condensation, the dense reference, Exudyn with the full FE and with the
modal bridge) runs each vehicle kind (moving force, sprung mass, half car, 27-DOF car) over a
short window on a curve, and the results are compared field by field: the same fields filled,
of the same shapes; the same definitions equal (axle masses exactly, so that
``dimensionless_contact_forces`` divides every formulation by the same reference; names,
positions and time grids, bridge frequencies and pseudo-static responses to round-off); the
same physical quantities in the same units and signs (static contact forces and the bridge's
peak responses within the stated physics differences).  Accuracy is tested elsewhere
(test_exudyn_solver.py, test_cross_validation.py); these are formulation-against-formulation
checks of the Result contract.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vbi_exudyn import (
    HalfCar,
    MovingForce,
    Result,
    Scenario,
    SolverOptions,
    SprungMass,
    default_car3d,
    kmh,
    solve,
    table1_bridge,
)

pytest.importorskip("exudyn")
from vbi_exudyn.solvers.exudyn_solver import ExudynOptions  # noqa: E402  (registers "exudyn")

#: [s] time step: 50 steps over the window (the Result contract, not accuracy, is tested)
DT = 1e-3
#: [s] window: the front axle enters the deck (1.4 m at 100 km/h), so the bridge responds
DURATION = 0.05
#: [-] modes of the modal bridges, condensation and Exudyn (of the 4-element span's ~25 DOFs)
MODES = 12
#: [m] radius of the curve: the tangential forces and the radial response are not zero
RADIUS = 2500.0

#: formulation -> (solver name, options)
FORMULATIONS = {
    "condensation": ("condensation", SolverOptions(dt=DT)),
    "condensation modal": ("condensation", SolverOptions(dt=DT, bridge="modal", modes=MODES)),
    "dense": ("dense", SolverOptions(dt=DT)),
    "exudyn fe": ("exudyn", ExudynOptions(dt=DT, bridge="fe")),
    "exudyn modal": ("exudyn", ExudynOptions(dt=DT, bridge="modal", modes=MODES)),
}
#: vehicle kind -> spec
VEHICLES = {
    "moving force": MovingForce(axle_loads=(1.2e5, 1.2e5), axle_spacings=(2.5,)),
    "sprung mass": SprungMass(body_mass=20e3, stiffness=2e6, damping=2e4, wheel_mass=1.5e3),
    "half car": HalfCar(body_mass=30e3, body_pitch_inertia=1.5e6, wheel_mass=2e3,
                        stiffness=2e6, damping=3e4, half_wheelbase=8.0),
    "27-DOF car": default_car3d(),
}
#: fields a vehicle kind leaves empty in every formulation: a moving force has no DOFs
EMPTY = {"moving force": {"vehicle_dofs", "vehicle_equilibrium", "vehicle_displacement",
                          "vehicle_acceleration"}}
#: fields only a run with creep (``Scenario.creep``) fills: empty in these runs, which have none
CREEP_ONLY = {"wheel_lateral_forces"}
#: the formulation every other is compared with
REFERENCE = "condensation"

#: [s] time grids: Exudyn's clock runs from the pre-run's start (t + 10 s) and its times are
#: shifted back, a few ulps of 10 s (measured 2.8e-14 s)
TIME_TOLERANCE = 1e-12
#: [-] bridge frequencies, relative: the same FE eigenproblem; the modal bridge asks the
#: eigensolver for more modes first (measured 6.8e-12 Hz on 5 Hz)
FREQUENCY_TOLERANCE = 1e-9
#: [-] pseudo-static responses relative to their peak: one definition on the shared FE model,
#: at axle positions of the (round-off) different time grids (measured 5.5e-13)
PSEUDO_STATIC_TOLERANCE = 1e-10
#: [-] static contact forces relative to the peak static force: on a curve with gravity the
#: absolute (Exudyn) model has the weight's geometric (P-delta) stiffness over the suspension
#: heights that the linearised condensation model lacks (test_exudyn_solver.py); measured
#: 9.1e-4 for the 27-DOF car at R = 2500 m, 5e-9 for the planar vehicles, 0 for moving forces
STATIC_FORCE_TOLERANCE = 2e-3
#: [-] a reference recovered as force / (force / reference): two divisions' round-off
DIVISION_ROUND_OFF = 1e-12
#: [-] peak bridge responses (vertical, radial, torsion) relative to the condensation's: the
#: same response in the same unit and sign, not an accuracy test; the 12-mode bridge is up to
#: 2.7 % off the FE over this 50 ms entry (measured), the full FE 4.3e-3 (27-DOF car, radial)
BRIDGE_PEAK_TOLERANCE = 5e-2


def _reference(r: Result) -> np.ndarray:
    """(n_w, 3) [N] what ``dimensionless_contact_forces`` divides the contact forces by."""
    return r.contact_forces[0] / r.dimensionless_contact_forces()[0]


def _peak(history: np.ndarray) -> float:
    """The value of largest magnitude, with its sign."""
    return float(history[np.argmax(np.abs(history))])


def _filled(value) -> bool:
    """A field holds data: a non-empty array, dict or tuple."""
    if isinstance(value, np.ndarray):
        return value.size > 0
    return len(value) > 0


def _fields() -> list[str]:
    return [f.name for f in dataclasses.fields(Result) if f.name not in ("scenario", "stats")]


@pytest.fixture(scope="module", params=list(VEHICLES))
def runs(request) -> tuple[str, dict[str, Result]]:
    kind = request.param
    sc = Scenario(bridge=table1_bridge(radius=RADIUS, elements_per_span=4),
                  train=VEHICLES[kind], speed=kmh(100), duration=DURATION)
    out = {}
    for name, (solver, options) in FORMULATIONS.items():
        out[name] = solve(sc, solver, options=options)
    return kind, out


def test_every_formulation_fills_the_same_fields(runs):
    kind, results = runs
    expected = set(_fields()) - EMPTY.get(kind, set()) - CREEP_ONLY
    for name, r in results.items():
        filled = {f for f in _fields() if _filled(getattr(r, f))}
        assert filled == expected, (f"{name}, {kind}: empty {sorted(expected - filled)}, "
                                    f"filled beyond the contract {sorted(filled - expected)}")


def test_every_field_has_the_same_shape(runs):
    kind, results = runs
    ref = results[REFERENCE]
    for name, r in results.items():
        for f in _fields():
            a, b = getattr(ref, f), getattr(r, f)
            if isinstance(a, dict):
                assert a.keys() == b.keys(), (name, kind, f)
                for q in a:
                    assert np.shape(a[q]) == np.shape(b[q]), (name, kind, f, q)
            else:
                assert np.shape(a) == np.shape(b), (name, kind, f)
        assert (r.stats.steps, r.stats.dt) == (ref.stats.steps, ref.stats.dt), (name, kind)


def test_the_same_definitions_give_the_same_numbers(runs):
    kind, results = runs
    ref = results[REFERENCE]
    for name, r in results.items():
        msg = f"{name}, {kind}"
        np.testing.assert_array_equal(r.axle_mass, ref.axle_mass, err_msg=msg)
        np.testing.assert_array_equal(r.axle_vehicle, ref.axle_vehicle, err_msg=msg)
        np.testing.assert_array_equal(r.axle_offset, ref.axle_offset, err_msg=msg)
        np.testing.assert_array_equal(r.bridge_points, ref.bridge_points, err_msg=msg)
        np.testing.assert_array_equal(r.envelope_s, ref.envelope_s, err_msg=msg)
        assert r.vehicle_dofs == ref.vehicle_dofs, msg
        np.testing.assert_allclose(r.t, ref.t, rtol=0, atol=TIME_TOLERANCE, err_msg=msg)
        np.testing.assert_allclose(r.bridge_frequencies, ref.bridge_frequencies,
                                   rtol=FREQUENCY_TOLERANCE, err_msg=msg)
        for q, ps in ref.pseudo_static.items():
            np.testing.assert_allclose(r.pseudo_static[q], ps, rtol=0,
                                       atol=PSEUDO_STATIC_TOLERANCE * np.abs(ps).max(),
                                       err_msg=f"{msg}: pseudo_static.{q}")
        # a vehicle without a body has nan car-body accelerations in every formulation
        np.testing.assert_array_equal(np.isnan(r.carbody_acceleration),
                                      np.isnan(ref.carbody_acceleration), err_msg=msg)


def test_the_same_quantities_in_the_same_units_and_signs(runs):
    kind, results = runs
    ref = results[REFERENCE]
    scale = np.abs(ref.static_contact_forces).max()
    peaks = {q: _peak(h[:, 0]) for q, h in ref.bridge.items()}
    assert peaks["vertical"] < 0.0, f"{kind}: the reference deflection must be downward"
    for name, r in results.items():
        msg = f"{name}, {kind}"
        np.testing.assert_allclose(r.static_contact_forces, ref.static_contact_forces, rtol=0,
                                   atol=STATIC_FORCE_TOLERANCE * scale, err_msg=msg)
        # the dimensionless forms divide by the same reference (the axle masses' shares)
        np.testing.assert_allclose(_reference(r), _reference(ref), rtol=DIVISION_ROUND_OFF,
                                   err_msg=msg)
        for q, peak in peaks.items():
            got = _peak(r.bridge[q][:, 0])
            assert abs(got - peak) <= BRIDGE_PEAK_TOLERANCE * abs(peak), (msg, q, got, peak)
