"""Wheelset hunting (Sec. 2.5, Eqs. 27-29) in the paper's formulation."""

from __future__ import annotations

import numpy as np
import pytest

from vbi_exudyn import Bridge, Scenario, SolverOptions, default_car3d, kmh, solve, table1_section
from vbi_exudyn.assembly.contact import KIND_3D, gamma_3d_tilted, gamma_matrix, rail_geometry
from vbi_exudyn.solvers.coupled import CoupledModel
from vbi_exudyn.specs.excitation import Hunting, klingel_wavelength

#: [-] formulation identity (condensation vs literal dense Eq. 23)
IDENTITY_TOLERANCE = 1e-8


def _scenario(**kw):
    bridge = Bridge(spans=(30.0,), section=table1_section(), elements_per_span=4, radius=2500.0)
    base = dict(bridge=bridge, train=default_car3d(), speed=kmh(250), duration=0.15,
                hunting=Hunting(seed=3))
    base.update(kw)
    return Scenario(**base)


def test_klingel_wavelength_of_the_paper():
    # Eq. (28) with l_a = 0.75 m, r_w = 0.455 m, mu = 1/20: 2 pi sqrt(6.825) = 16.415 m
    assert klingel_wavelength(0.75, 0.455, 1 / 20) == pytest.approx(16.4148, rel=1e-4)


def test_tilted_gamma_reduces_to_the_canted_track():
    for phi in (0.0, 0.05, -0.03):
        rails = rail_geometry(centre_offset=-2.63, lower_rail_height=1.2, half_gauge=0.75,
                              cant=phi)
        np.testing.assert_allclose(
            gamma_3d_tilted(centre_offset=-2.63, lower_rail_height=1.2, half_gauge=0.75,
                            cant=np.array(phi)), gamma_matrix(KIND_3D, rails), atol=1e-15)


def test_phases_are_seeded_and_motion_follows_eq27():
    a, b = CoupledModel(_scenario()), CoupledModel(_scenario())
    np.testing.assert_array_equal(a.hunt_phase, b.hunt_phase)
    c = CoupledModel(_scenario(hunting=Hunting(seed=4)))
    assert np.max(np.abs(a.hunt_phase - c.hunt_phase)) > 0.1
    s = a.wheelset_positions(0.07)
    expected = 3e-3 * np.sin(2 * np.pi * s / a.hunt_wavelength + a.hunt_phase)
    np.testing.assert_allclose(a.hunting_motion(s), expected, atol=1e-15)
    # Eq. (29): the contact plane of each wheelset rolls by y_H mu / l_a
    g = a.wheelset_gamma(0.07)
    phi = expected * (1 / 20) / 0.75
    np.testing.assert_allclose(g[:, 0, 1] / g[:, 0, 0], np.tan(a.cant + phi), rtol=1e-12)


def test_condensed_equals_dense_with_hunting():
    opt = SolverOptions(dt=5e-4, stabilization="none")
    sc = _scenario()
    fast, ref = solve(sc, "condensation", options=opt), solve(sc, "dense", options=opt)
    rel = np.max(np.abs(fast.contact_forces - ref.contact_forces)) / np.max(np.abs(ref.contact_forces))
    assert rel < IDENTITY_TOLERANCE


def test_wheelsets_hunt_with_the_prescribed_amplitude():
    """On the rigid approach (off the bridge) each wheelset's lateral contact point follows y_H."""
    sc = _scenario(front_start=-60.0, duration=0.3)
    r = solve(sc)
    names = list(r.vehicle_dofs)
    rw = default_car3d().wheel_radius
    z = r.vehicle_displacement[:, names.index("vehicle0.wheelset1.z")] + r.vehicle_equilibrium[
        names.index("vehicle0.wheelset1.z")]
    phi = r.vehicle_displacement[:, names.index("vehicle0.wheelset1.phi")] + r.vehicle_equilibrium[
        names.index("vehicle0.wheelset1.phi")]
    cm = CoupledModel(sc)
    y_h = cm.hunting_motion(cm.wheelset_positions(r.t))[:, 0]
    np.testing.assert_allclose(z - rw * phi, y_h, atol=1e-12)
    assert np.max(np.abs(r.tangential_forces)) > 0.0
