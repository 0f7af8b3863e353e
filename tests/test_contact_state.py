"""The wheels' contact state over time and the indices read from it (lift
intervals, time in the air, re-contact impact force).

Against hand-made histories (intervals by construction) and, under rigid contact, the
"would lift" state of both formulations against each other on a deep rail defect.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from vbi_exudyn import SolverOptions, solve
from vbi_exudyn.post.contact import (
    RECONTACT_WINDOW,
    lift_intervals,
    result_lift_intervals,
    state_from_normal_forces,
    time_in_air,
)
from vbi_exudyn.specs.contact import HertzContact
from vbi_exudyn.specs.excitation import RailDefect

#: [s] sample interval of the hand-made histories
DT = 1e-3
#: [-] rigid re-contact peaks, formulation against formulation: measured 1.3e-3 (
#: 436.2 vs 435.7 kN); 5 % is asked of the elastic ones
RECONTACT_PEAK_TOLERANCE = 5e-3


def _history():
    """20 samples, two axles: axle 0 left wheel off at samples 3-5 (back at 6, then an impact
    of 9e4 N at 8), axle 1 right wheel off from sample 15 to the end."""
    t = np.arange(20) * DT
    normal = np.full((20, 2, 2), 5e4)
    normal[3:6, 0, 1] = -1e3
    normal[8, 0, 1] = 9e4
    normal[15:, 1, 0] = 0.0
    return t, normal


def test_intervals_by_construction():
    t, normal = _history()
    state = state_from_normal_forces(normal)
    assert state.shape == (20, 2, 2) and state.dtype == bool
    iv = lift_intervals(t, state, normal)
    assert [(i.axle, i.wheel, i.start_index, i.end_index) for i in iv] == [(0, 1, 3, 6),
                                                                           (1, 0, 15, 20)]
    first, last = iv
    assert first.start == pytest.approx(3 * DT) and first.end == pytest.approx(6 * DT)
    assert first.duration == pytest.approx(3 * DT)
    assert first.recontact_peak == 9e4  # sample 8 lies within RECONTACT_WINDOW of sample 6
    assert math.isnan(last.end) and math.isnan(last.recontact_peak)  # still lifted at the end
    air = time_in_air(t, state)
    np.testing.assert_allclose(air, [[0.0, 3 * DT], [4 * DT, 0.0]])  # open: to the last sample
    # the impact window bounds the peak search: a peak after it is not this re-contact's
    late = normal.copy()
    late[8, 0, 1] = 5e4
    late[6 + int(round(RECONTACT_WINDOW / DT)) + 1, 0, 1] = 2e5
    assert lift_intervals(t, state, late)[0].recontact_peak == 5e4


def test_shapes_are_checked():
    t, normal = _history()
    with pytest.raises(ValueError, match="in_contact"):
        lift_intervals(t[:-1], normal > 0, normal)


def test_rigid_would_lift_agrees_between_the_formulations():
    """A 2 mm, 1 m (D2) dip on both rails of the straight bridge at 300 km/h: under rigid
    contact the rail must pull each front wheel down (normal force to -160 kN), so every wheel
    of the two front wheelsets 'would lift' twice (the dip's two edges).  Both formulations
    report the same state: the same sample indices (measured: identical; the
    issue's elastic must-show allows two steps) and re-contact peaks within
    RECONTACT_PEAK_TOLERANCE."""
    from vbi_exudyn.solvers.exudyn_solver import ExudynOptions
    from vbi_exudyn.validation import cross

    case = cross.Case(radius=math.inf, vehicles=1, speed_kmh=300.0, cant=0.0)
    defect = RailDefect(position=20.0, length=1.0, depth=2e-3, shape="cosine_squared")
    sc = dataclasses.replace(cross.scenario(case, fast=True), defects=(defect,))
    ref = solve(sc, "condensation", options=SolverOptions(dt=cross.DT))
    exu = solve(sc, "exudyn", options=ExudynOptions(dt=cross.DT))
    a, b = result_lift_intervals(ref), result_lift_intervals(exu)
    assert len(a) == 8 and {(i.axle, i.wheel) for i in a} == {(0, 0), (0, 1), (1, 0), (1, 1)}
    assert [(i.axle, i.wheel) for i in a] == [(i.axle, i.wheel) for i in b]
    for p, q in zip(a, b, strict=True):
        assert abs(p.start_index - q.start_index) <= 2 and abs(p.end_index - q.end_index) <= 2
        assert q.recontact_peak == pytest.approx(p.recontact_peak, rel=RECONTACT_PEAK_TOLERANCE)
    np.testing.assert_array_equal(ref.contact_state, ref.normal_forces > 0.0)
    assert ref.contact_state[0].all() and exu.contact_state[0].all()  # on the rails at t = 0
    # rigid: the state follows the forces whatever is given (a window, a subset of axles)
    cut = cross.window(ref, 0.1)
    np.testing.assert_array_equal(cut.contact_state, cut.normal_forces > 0.0)
    first = dataclasses.replace(ref, contact_forces=ref.contact_forces[:, :1])
    assert first.contact_state.shape == (len(ref.t), 1, 2)
    # an elastic law's result must bring its own state of the forces' shape
    elastic = dataclasses.replace(ref.scenario, contact=HertzContact())
    with pytest.raises(ValueError, match="Result.contact_state"):
        dataclasses.replace(ref, scenario=elastic, contact_state=ref.contact_state[:, :1])
