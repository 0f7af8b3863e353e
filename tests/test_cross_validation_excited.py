"""Cross-validation with every self-excitation on: rail irregularities and wheelset hunting.

The agreement check with self-excitations: the Exudyn formulation (full-FE bridge) against
the condensation solver on the Table 1 curved bridge, R = 2500 and 10000 m, one 27-DOF car at 300 km/h, German
low-disturbance elevation and alignment profiles (Eq. 25-26, the scenario's one sample) and
hunting of every wheelset (Eqs. 27-29), cant none and balanced.  Bridge displacements within 1 %
of their peak, contact forces and car-body accelerations within 3 % (the car-body lateral
acceleration of its own peak: with hunting it is no longer tiny).

The two formulations share the sampled profiles and the hunting phases, nothing else: the
condensation solver feeds r, r', r'' into Eq. (24); Exudyn shifts its constraint offsets by r
and lets its integrator differentiate.  Both start in the static equilibrium on the rails as
they lie under the wheels at t = 0, the wheelsets following the profile's slope.

Scenarios, rules and tolerances: validation/cross.py (EXCITED_*), shared with the validation
registry.  Default suite: the fast windows except the registry's quick cases (run by
tests/test_validation_registry.py); the full crossing on the 20-element bridge is slow.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from vbi_exudyn import SolverOptions, solve

pytest.importorskip("exudyn")
from test_cross_validation import params  # noqa: E402

from vbi_exudyn.validation import cross  # noqa: E402


@pytest.mark.parametrize("case", params([c for c in cross.EXCITED_GRID
                                         if c.id not in cross.QUICK]))
def test_excited_cross_validation_fast(case):
    cross.check(case, fast=True)


@pytest.mark.slow
@pytest.mark.parametrize("case", params(cross.EXCITED_GRID))
def test_excited_cross_validation_full_length(case):
    cross.check(case, fast=False)


def test_excitation_really_acts():
    """Guard against a test that cannot fail: the excitation changes the contact forces by far
    more than the tolerance (else agreement would only repeat the smooth-track grid)."""
    rough_case = cross.Case(radius=10000.0, vehicles=1, speed_kmh=300.0, cant="balanced",
                            excited=True)
    smooth_case = dataclasses.replace(rough_case, excited=False)
    opt = SolverOptions(dt=cross.DT)
    smooth = solve(cross.scenario(smooth_case, fast=True), "condensation", options=opt)
    rough = solve(cross.scenario(rough_case, fast=True), "condensation", options=opt)
    change = np.max(np.abs(rough.contact_forces[..., :2] - smooth.contact_forces[..., :2]))
    assert change > 10 * cross.EXCITED_FORCE_TOLERANCE * np.max(
        np.abs(smooth.contact_forces[..., :2]))
    assert math.isfinite(change)
