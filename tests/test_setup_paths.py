"""The fast set-up paths against the direct forms they replace.

Each set-up shortcut -- the preload stiffness as a tabulated linear map solved by Newton, one
kept eigen-analysis, the vectorised bridge rows, recorder rows and pseudo-static responses, the
dense initial accelerations -- must give what the direct computation gives, to round-off.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg as sla

from vbi_exudyn import Scenario, default_car3d, kmh, solve, table1_bridge
from vbi_exudyn.assembly import vehicle as vehicle_module
from vbi_exudyn.assembly.bridge_fe import build_bridge
from vbi_exudyn.assembly.contact import KIND_3D
from vbi_exudyn.assembly.coupled import ELEMENT_DOFS, CoupledModel
from vbi_exudyn.assembly.rail import RAIL_QUANTITIES, local_contact_rows
from vbi_exudyn.results import BRIDGE_QUANTITIES
from vbi_exudyn.solvers import condensation

#: [-] round-off bound of products and sums reordered (a few hundred terms of ~1e-16 each)
ROUND_OFF = 1e-12
#: [-] the preload fixed point's own tolerance (``PRELOAD_ITERATION_TOLERANCE``) with margin:
#: the plain iteration stops within ~c / (1 - c) of it (contraction c ~ 0.55)
FIXED_POINT = 1e-10
#: [-] dense LAPACK eigen-solvers agree on the lowest frequencies of the 119-DOF deck to ~1e-10
#: relative (their eigenvalues are exact to ~eps |K| / lambda_1)
EIGEN = 1e-9

SCENARIO = Scenario(bridge=table1_bridge(radius=5000.0), train=default_car3d(), speed=kmh(300))


@pytest.fixture(scope="module")
def preload_args():
    """The arguments ``_assemble_car3d`` hands the preload fixed point, and its answer."""
    seen = {}
    original = vehicle_module._preload_stiffness_fixed_point

    def spy(*args):
        seen["args"] = args
        seen["K_G"] = original(*args)
        return seen["K_G"]

    vehicle_module._preload_stiffness_fixed_point = spy
    try:
        vehicle_module.assemble_vehicle(default_car3d(), speed=kmh(300), radius=2500.0, cant=0.0)
    finally:
        vehicle_module._preload_stiffness_fixed_point = original
    return seen


def test_the_tabulated_preload_map_is_preload_stiffness(preload_args):
    K, F, W, springs, slices, n = preload_args["args"]
    table = vehicle_module._PreloadStiffnessMap(springs, slices, n)
    rng = np.random.default_rng(3)
    for scale in (0.0, 1e-3, 1e-1):
        q = scale * rng.standard_normal(n)
        direct = vehicle_module.preload_stiffness(springs, slices, q, n)
        assert np.max(np.abs(table(q) - direct)) <= ROUND_OFF * np.max(np.abs(direct))


def test_newton_reaches_the_fixed_point_of_the_plain_iteration(preload_args):
    K, F, W, springs, slices, n = preload_args["args"]
    K_G = preload_args["K_G"]
    q0 = vehicle_module._constrained_static(K + K_G, F, W)
    again = vehicle_module.preload_stiffness(springs, slices, q0, n)
    assert np.max(np.abs(again - K_G)) <= FIXED_POINT * np.max(np.abs(K_G))
    # the plain iteration q_{i+1} = (K + K_G(q_i))^-1 ... of the earlier code
    K_plain = np.zeros((n, n))
    for _ in range(200):
        q = vehicle_module._constrained_static(K + K_plain, F, W)
        K_next = vehicle_module.preload_stiffness(springs, slices, q, n)
        if np.max(np.abs(K_next - K_plain)) <= 1e-14 * np.max(np.abs(K_next)):
            break
        K_plain = K_next
    assert np.max(np.abs(K_plain - K_G)) <= FIXED_POINT * np.max(np.abs(K_G))


def test_one_eigen_analysis_serves_the_damping_and_the_result():
    fe = build_bridge(SCENARIO.bridge)
    lam = sla.eigh(fe.K.toarray(), fe.M.toarray(), eigvals_only=True)
    exact = np.sqrt(lam[:6]) / (2 * math.pi)
    six, two = fe.eigen(6), fe.eigen(2)
    assert np.allclose(six.frequencies_hz, exact, rtol=EIGEN, atol=0.0)
    assert np.array_equal(two.frequencies_hz, six.frequencies_hz[:2])
    # mass-normalised shapes, and a request beyond the kept modes is computed afresh
    assert np.allclose(six.shapes.T @ fe.M @ six.shapes, np.eye(6), atol=1e-10)
    assert fe.eigen(12).frequencies_hz.shape == (12,)


def test_vectorised_bridge_rows_equal_the_per_position_products():
    cm = CoupledModel(SCENARIO)
    s = np.linspace(-3.0, cm.length + 3.0, 157)[:, None] + cm.ws_offset
    gamma = np.broadcast_to(cm.ws_gamma, s.shape + cm.ws_gamma.shape[1:])
    idx, rows = cm.bridge_rows(s, gamma)
    e, x = cm.locate(s)
    assert np.array_equal(idx, cm.elem_idx[e])
    off = cm.off_segment  # rail segments: deck elements and the 3D wheelsets' transitions
    for i, k in zip(*np.nonzero(e < off), strict=True):  # the direct form, position by position
        el = e[i, k]
        shape = cm.rail.rows(np.array([el]), np.array([x[i, k]]))[0][:, RAIL_QUANTITIES]
        direct = local_contact_rows(shape, gamma[i, k]) @ cm.elem_P[el]
        assert np.max(np.abs(rows[i, k] - direct)) <= ROUND_OFF * np.abs(direct).max()
    assert np.all(rows[e == off] == 0.0)


def test_bridge_rows_of_no_positions_are_empty():
    # a moving-force run's wheelset rows: no constrained wheelsets (the Fryba case)
    cm = CoupledModel(SCENARIO)
    idx, rows = cm.bridge_rows(np.zeros((4, 0)), np.zeros((4, 0, 3, 3)))
    assert idx.shape == (4, 0, ELEMENT_DOFS) and rows.shape == (4, 0, 3, 3, ELEMENT_DOFS)


def test_recorder_rows_equal_deck_response_rows():
    fe = build_bridge(SCENARIO.bridge)
    s = np.array([0.0, 7.3, 15.0, fe.node_s[-1]])
    R = fe.deck_response_matrix(s, BRIDGE_QUANTITIES)
    for j, sj in enumerate(s):
        for k, q in enumerate(BRIDGE_QUANTITIES):
            idx, row = fe.deck_response_rows(float(sj), q)
            direct = np.zeros(fe.n_dof)
            np.add.at(direct, idx, row)
            assert np.max(np.abs(R[j * len(BRIDGE_QUANTITIES) + k] - direct)) <= ROUND_OFF


def test_pseudo_static_equals_static_solves_per_axle():
    # the direct form: per time, the bridge's static responses to the axles' weights
    # (vertical) and centrifugal forces (radial, torsion), load vectors from bridge_rows,
    # solved one by one and read by the recorder's point rows
    from vbi_exudyn.assembly.contact import gamma_row, rail_geometry
    from vbi_exudyn.solvers.recording import BridgeRecorder, default_points, pseudo_static

    cm = CoupledModel(SCENARIO)
    fe, sc = cm.fe, SCENARIO
    rec = BridgeRecorder(fe, default_points(sc.bridge))
    t = np.linspace(0.0, sc.end_time, 23)
    fast = pseudo_static(cm, rec, t)
    track = sc.bridge.track
    centre = rail_geometry(centre_offset=track.centre_offset, lower_rail_height=track.h,
                           half_gauge=0.0, cant=cm.cant).centre
    # rows of a vertical and a horizontal unit force at the centreline
    gam = np.vstack([gamma_row(centre, (1.0, 0.0)), gamma_row(centre, (0.0, 1.0)), np.zeros(3)])
    loads = {"weight": (0, sc.g), "centrifugal": (1, cm.speed**2 / cm.track_radius)}
    R = rec.R[:rec.n_p * rec.n_q].toarray()
    for i, ti in enumerate(t):
        resp = {}
        for name, (row, accel) in loads.items():
            q = np.zeros(fe.n_dof)
            for axle in cm.axles:
                s = sc.front_start + cm.arc_rate * ti + axle.offset
                idx, rows = cm.bridge_rows(np.array(s), gam, approaches=axle.kind == KIND_3D)
                f = np.zeros(fe.n_dof + 1)
                np.add.at(f, idx, -axle.mass * accel * rows[0, row])
                q += fe.static(f[:fe.n_dof])
            resp[name] = (R @ q).reshape(rec.n_p, rec.n_q)
        for k, quantity in enumerate(BRIDGE_QUANTITIES):
            direct = resp["weight" if quantity == "vertical" else "centrifugal"][:, k]
            scale = np.max(np.abs(fast[quantity]))
            assert np.max(np.abs(fast[quantity][i] - direct)) <= ROUND_OFF * scale


def test_pseudo_static_with_no_axle_on_the_deck_is_zero():
    from vbi_exudyn.solvers.recording import BridgeRecorder, default_points, pseudo_static

    cm = CoupledModel(replace(SCENARIO, front_start=-100.0))  # the car 100 m before the deck
    rec = BridgeRecorder(cm.fe, default_points(SCENARIO.bridge))
    for t in (np.zeros(0), np.array([0.0, 1e-3])):
        out = pseudo_static(cm, rec, t)
        assert all(v.shape == (len(t), rec.n_p) and not v.any() for v in out.values())


def test_dense_and_sparse_initial_accelerations_agree(monkeypatch):
    cm = CoupledModel(SCENARIO)
    state = (cm.q_start_V, np.zeros(cm.n_V), np.zeros(cm.n_B), np.zeros(cm.n_B))
    dense = condensation.constrained_accelerations(cm, 0.0, *state)
    monkeypatch.setattr(condensation.initial, "DENSE_AUGMENTED_MAX", 0)
    sparse = condensation.constrained_accelerations(cm, 0.0, *state)
    # floor 1 in each array's SI unit (m/s^2, N): the car's accelerations in its equilibrium at
    # t = 0 vanish, to round-off (2e-14 m/s^2 with the rail's transition rows), and must not be
    # judged on their own round-off
    for a, b in zip(dense, sparse, strict=True):
        assert np.max(np.abs(a - b)) <= 1e-9 * max(np.max(np.abs(b)), 1.0)


def test_set_up_and_integration_times_add_up():
    r = solve(replace(SCENARIO, duration=0.02), dt=1e-3)
    st = r.stats
    assert 0.0 < st.integration_time < st.wall_time
    assert st.integration_cpu_time > 0.0
    assert st.setup_time == pytest.approx(st.wall_time - st.integration_time)
