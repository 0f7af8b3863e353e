"""Entry conditions on curved bridges in the Exudyn formulation (paper Sec. 4.1).

The paper's two limit cases: a long entry spiral (the vehicle starts in its curve equilibrium,
both formulations' default) and a sudden entry from straight, uncanted track (the straight-track
equilibrium put on the curve at t = 0).  Exudyn finds the straight-track state with its own
damped pre-run on a straight twin of the model and moves every body onto the curve's track
frames with that relative deformation; nothing is taken from the condensation solver.

Checked: the first car-body radial acceleration against the closed form of
tests/test_hunting.py (1 - 2 k_z l_c^2 / (m v^2) in the dimensionless form), and the whole
fast window against the condensation solver's sudden entry.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vbi_exudyn import SolverOptions, default_car3d, kmh, solve

pytest.importorskip("exudyn")
from vbi_exudyn.validation.cross import (  # noqa: E402
    BRIDGE_TOLERANCE,
    DT,
    FORCE_TOLERANCE,
    Case,
    differences,
    scenario,
    window,
)

#: [m/s^2] the car-body VERTICAL acceleration of a sudden entry is judged against the vertical
#: comfort limit 0.13 g (post.indices), not its own small peak: the -v^2/R lateral jolt rolls the
#: car body and the lateral spring forces, acting along the rolled axes of the absolute model,
#: give it a vertical component that the linear model has only to first order (measured,
#: R = 5000 m uncanted, 300 km/h: 5.5e-3 m/s^2, 12 % of its 4.5e-2 m/s^2 peak, 0.4 % of 0.13 g)
VERTICAL_ACCELERATION_SCALE = 0.13 * 9.81
#: [s] the Exudyn record's first sample is the state before its initial accelerations are
#: computed; from the first step on the two agree
FIRST_STEP = 1
#: [-] the closed form neglects the sagitta-vs-chord geometry, Omega^2 and preload terms (1e-4
#: in tests/test_hunting.py); the generalized-alpha start adds its own first-step transient
START_TOLERANCE = 5e-3
RADIUS, SPEED_KMH = 5000.0, 300.0


def _scenario():
    """The cross-validation grid's fast window of one uncanted car, entered suddenly."""
    case = Case(radius=RADIUS, vehicles=1, speed_kmh=SPEED_KMH, cant=0.0)
    return dataclasses.replace(scenario(case, fast=True), entry="sudden")


@pytest.fixture(scope="module")
def runs():
    sc = _scenario()
    opt = SolverOptions(dt=DT)
    return solve(sc, "condensation", options=opt), solve(sc, "exudyn", options=opt)


def test_sudden_entry_starts_with_the_closed_form_radial_acceleration(runs):
    ref, exu = runs
    car, v = default_car3d(), kmh(SPEED_KMH)
    pull = 2 * car.secondary_stiffness[2] * car.half_bogie_spacing**2 / (car.car_mass * v**2)
    a0_exu = exu.dimensionless_carbody_acceleration()[FIRST_STEP, 0, 1]
    a0_ref = ref.dimensionless_carbody_acceleration()[0, 0, 1]
    assert a0_exu == pytest.approx(1.0 - pull, abs=START_TOLERANCE)
    assert a0_ref == pytest.approx(1.0 - pull, abs=START_TOLERANCE)


def test_sudden_entry_agrees_with_the_condensation_solver(runs):
    ref, exu = runs
    ref_w, exu_w = window(ref, FIRST_STEP * DT), window(exu, FIRST_STEP * DT)
    d = differences(ref_w, exu_w, lateral_scale=None)  # the lateral jolt: its own peak
    ratios = {k: a / s for k, (a, s) in d.items()}
    lat = ref_w.carbody_acceleration[:, 0, 1]
    ratios["carbody.vertical"] = d["carbody.vertical"][0] / VERTICAL_ACCELERATION_SCALE
    tol = {k: BRIDGE_TOLERANCE if k.startswith("bridge") else FORCE_TOLERANCE for k in ratios}
    print("sudden entry", " ".join(f"{k}={r:.2e}" for k, r in ratios.items()))
    bad = [f"{k}: {r:.2e} > {tol[k]:.0e}" for k, r in ratios.items() if r > tol[k]]
    assert not bad, "; ".join(bad)
    # not vacuous: the sudden entry's lateral jolt is of the order of v^2/R
    assert np.max(np.abs(lat)) > 0.5 * kmh(SPEED_KMH) ** 2 / RADIUS
