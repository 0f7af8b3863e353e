"""The Exudyn formulation against closed forms and independent modal solutions (validation).

The same cases and the same physics tolerances as the condensation solver's validation
(tests/test_condensation_solver.py, tests/test_results_and_vehicles2d.py): Fryba's moving force
on a simply supported beam (0.5 % of the peak), the sprung mass with a wheel mass and the 4-DOF
half car against their modal references (1 %).  Nothing here compares the two formulations.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SPAN, beam_constants, straight_bridge

from vbi_exudyn import (
    HalfCar,
    MovingForce,
    OutputRequest,
    Scenario,
    SprungMass,
    TrackPosition,
    build_bridge,
    solve,
)
from vbi_exudyn.validation.references import (
    fryba_moving_force,
    half_car_modal,
    natural_frequencies,
    sprung_mass_modal,
)

pytest.importorskip("exudyn")
from vbi_exudyn.solvers.exudyn_solver import ExudynOptions  # noqa: E402  (registers "exudyn")

#: [-] moving force vs Fryba's series, relative to the peak (0.5 %)
FRYBA_TOLERANCE = 5e-3
#: [-] sprung mass and half car vs their modal references, relative to the peak (1 %)
MODAL_REFERENCE_TOLERANCE = 1e-2
#: [-] modes of the continuous references: truncation error at midspan ~1/n^4 of the deflection
REFERENCE_MODES = 30
#: rails symmetric about the shear centre: the 2D references have no torsion
CENTRED_TRACK = TrackPosition(e1=-0.75, e2=0.75, h=0.0)
#: [s] samples skipped after a wheel enters or leaves the span.  There the wheel velocity jumps
#: (v times the slope of the deflected beam at the support) and the support takes an impulse:
#: a delta in the references, which they leave out of their samples.  Rigid contact at index 3
#: under generalized-alpha (rho_inf 0.6) spreads it over a few steps; measured (half car,
#: dt = 2e-4): a contact-force spike of 40 % of the peak lasting 3 ms, decayed below 1e-3 of the
#: peak after 4 ms.  The condensation solver's projection absorbs it within its step.
JUMP_WINDOW = 5e-3


def _rel(a, b, keep=slice(None)):
    return float(np.max(np.abs(a - b)[keep]) / np.max(np.abs(b)))


def _keep_away_from(t, instants):
    """Samples outside [t_j - dt/2, t_j + JUMP_WINDOW] of every wheel entry/exit instant t_j (the
    sample at t_j itself is ambiguous: the reference reports the phase after the jump)."""
    d = t[:, None] - np.asarray(instants)[None, :]
    half = 0.5 * (t[1] - t[0])
    return ~np.any((d > -half) & (d < JUMP_WINDOW), axis=1)


@pytest.mark.parametrize("bridge_model", ["fe", "modal"])
@pytest.mark.parametrize("alpha", [0.3, 1.0])
@pytest.mark.parametrize("damped", [False, True])
def test_moving_force_matches_fryba(section, alpha, damped, bridge_model):
    EI, mu, f1 = beam_constants(section)
    bridge = straight_bridge(section, ratio=0.02 if damped else 0.0)
    v = alpha * 2 * f1 * SPAN  # Fryba's speed parameter alpha = v / (2 f1 L)
    P = 150e3
    sc = Scenario(bridge=bridge, train=MovingForce(axle_loads=(P,)), speed=v, tail=0.4)
    opt = ExudynOptions(dt=2e-4, bridge=bridge_model)
    res = solve(sc, "exudyn", options=opt)
    zeta, n_modes = 0.0, REFERENCE_MODES
    if damped:  # the FE bridge's Rayleigh damping evaluated at the continuum's vertical modes
        a, b = build_bridge(bridge).rayleigh
        w = natural_frequencies(REFERENCE_MODES, L=SPAN, EI=EI, mu=mu)
        zeta = a / (2 * w) + b * w / 2
        n_modes = int(np.argmax(zeta >= 1.0))  # overdamped high modes: < 1e-4 of the deflection
        zeta = zeta[:n_modes]
    ref = fryba_moving_force(res.t, P=P, v=v, L=SPAN, EI=EI, mu=mu, zeta=zeta, n_modes=n_modes)
    err = _rel(res.bridge_displacement(SPAN / 2, "vertical"), ref)
    assert err < FRYBA_TOLERANCE, f"alpha={alpha} damped={damped}: error {err:.2e} of the peak"


@pytest.mark.parametrize("bridge_model", ["fe", "modal"])
def test_sprung_mass_matches_independent_modal_solution(section, bridge_model):
    EI, mu, _ = beam_constants(section)
    bridge = straight_bridge(section, ratio=0.0, track=CENTRED_TRACK)
    body, k, c, mw = 30e3, 1.5e6, 3e4, 3e3
    v = 40.0
    sc = Scenario(bridge=bridge, train=SprungMass(body_mass=body, stiffness=k, damping=c,
                                                   wheel_mass=mw), speed=v)
    opt = ExudynOptions(dt=1e-4, bridge=bridge_model)
    res = solve(sc, "exudyn", options=opt, output=OutputRequest(every=10))
    ref = sprung_mass_modal(res.t, body_mass=body, stiffness=k, damping=c, wheel_mass=mw, v=v,
                            L=SPAN, EI=EI, mu=mu, zeta=0.0, n_modes=REFERENCE_MODES)
    keep = _keep_away_from(res.t, [0.0, SPAN / v])
    err_w = _rel(res.bridge_displacement(SPAN / 2), ref["bridge_deflection"], keep)
    err_a = _rel(res.vehicle_acceleration[:, 0], ref["body_acceleration"], keep)
    err_f = _rel(res.contact_forces[:, 0, 0] * 2, ref["contact_force"], keep)
    assert err_w < MODAL_REFERENCE_TOLERANCE, f"midspan deflection error {err_w:.2e}"
    assert err_a < MODAL_REFERENCE_TOLERANCE, f"body acceleration error {err_a:.2e}"
    assert err_f < MODAL_REFERENCE_TOLERANCE, f"contact force error {err_f:.2e}"


@pytest.mark.slow  # ~50 s; the condensation solver's half-car test stays in the default suite
def test_half_car_matches_independent_modal_solution(section):
    EI, mu, _ = beam_constants(section)
    bridge = straight_bridge(section, ratio=0.0, track=CENTRED_TRACK)
    car = HalfCar(body_mass=30e3, body_pitch_inertia=1.2e6, wheel_mass=2e3, stiffness=1.2e6,
                  damping=4e4, half_wheelbase=4.0)
    v = 25.0  # the paper's Sec. 3 speed for the 4-DOF vehicle
    sc = Scenario(bridge=bridge, train=car, speed=v, front_start=0.0)
    opt = ExudynOptions(dt=2e-4)
    res = solve(sc, "exudyn", options=opt, output=OutputRequest(every=5))
    ref = half_car_modal(res.t, body_mass=30e3, pitch_inertia=1.2e6, half_wheelbase=4.0,
                         stiffness=1.2e6, damping=4e4, wheel_mass=2e3, v=v, L=SPAN, EI=EI, mu=mu,
                         zeta=0.0, n_modes=REFERENCE_MODES)
    a2 = 2 * car.half_wheelbase
    keep = _keep_away_from(res.t, [0.0, a2 / v, SPAN / v, (SPAN + a2) / v])
    assert _rel(res.bridge_displacement(SPAN / 2), ref["bridge_deflection"], keep) \
        < MODAL_REFERENCE_TOLERANCE
    assert _rel(res.vehicle_acceleration[:, 0], ref["body_acceleration"], keep) \
        < MODAL_REFERENCE_TOLERANCE
    normal = 2 * res.contact_forces[:, :, 0]  # single contact: half reported per side
    assert _rel(normal, ref["contact_force"], keep) < MODAL_REFERENCE_TOLERANCE
