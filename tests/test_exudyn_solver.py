"""The Exudyn formulation against the condensation solver (formulation vs formulation).

Tolerances: bridge displacements within 0.5 % of the peak, contact forces and
car-body accelerations within 2 %.  Contact forces are compared after ONE stated low-pass
filter applied to both histories (CONTACT_FILTER_HZ): rigid contact makes the multipliers jump
at every element crossing, and two different integrators (Newmark + projection vs
generalized-alpha at index 3) resolve those jumps differently for a few steps.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import straight_bridge

from vbi_exudyn import (
    Scenario,
    SolverOptions,
    SprungMass,
    TrackPosition,
    default_car3d,
    kmh,
    solve,
    table1_bridge,
)
from vbi_exudyn.compare import compare

pytest.importorskip("exudyn")
from vbi_exudyn.solvers import exudyn_solver  # noqa: E402,F401  (registers "exudyn")

#: [-] bridge displacements relative to their peak
BRIDGE_TOLERANCE = 5e-3
#: [-] contact forces and car-body accelerations relative to their peak
FORCE_TOLERANCE = 2e-2
#: [Hz] low-pass filter applied to both contact-force histories: element-crossing spikes last a
#: few steps (> 1 kHz content); the vehicle and bridge response of interest is below 30 Hz
CONTACT_FILTER_HZ = 50.0
#: [-] steady-state tangential force vs the centrifugal share (0.5 %)
CENTRIFUGAL_TOLERANCE = 5e-3
#: [-] gravity off, uncanted curve: static contact forces of both formulations.  The centrifugal
#: force alone shifts the car body 0.26 m outward; the condensation model linearises about the
#: undeformed geometry (plus the preload stiffness), the absolute model keeps the terms of second
#: order in that shift over the ~1.4 m suspension heights: measured 4.6e-3 of the peak force
STATIC_TOLERANCE = 1e-2

#: [-] static wheel loads from the damped pre-run vs the exact equilibrium: the pre-run leaves
#: a transient of e^-15 (DEFAULT_RELAXATION_TIME); measured 2e-9
EQUILIBRIUM_TOLERANCE = 1e-6

CENTRED_TRACK = TrackPosition(e1=-0.75, e2=0.75, h=0.0)


def test_package_imports_without_exudyn():
    code = "import sys, vbi_exudyn; assert 'exudyn' not in sys.modules, 'exudyn imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_sprung_mass_straight_matches_condensation(section):
    bridge = straight_bridge(section, elements=10, track=CENTRED_TRACK)
    train = SprungMass(body_mass=20e3, stiffness=2e6, damping=2e4, wheel_mass=1.5e3)
    sc = Scenario(bridge=bridge, train=train, speed=30.0)
    opt = SolverOptions(dt=5e-4)
    ref, exu = solve(sc, "condensation", options=opt), solve(sc, "exudyn", options=opt)
    cmp = compare(ref, exu, quantities=["bridge.vertical", "contact.normal"],
                  tolerances={"bridge.vertical": BRIDGE_TOLERANCE,
                              "contact.normal": FORCE_TOLERANCE})
    assert cmp.passed, cmp.table()
    np.testing.assert_allclose(exu.static_contact_forces, ref.static_contact_forces,
                               rtol=EQUILIBRIUM_TOLERANCE)
    assert exu.contact_forces.shape == ref.contact_forces.shape
    assert exu.vehicle_dofs == ref.vehicle_dofs


@pytest.fixture(scope="module")
def main_job_pair():
    """Main-job geometry shortened (0.3 s), balanced cant: Table 1 bridge, R = 5000 m."""
    sc = Scenario(bridge=table1_bridge(radius=5000.0, cant="balanced"), train=default_car3d(),
                  speed=kmh(300), duration=0.3)
    opt = SolverOptions(dt=1e-4)
    return solve(sc, "condensation", options=opt), solve(sc, "exudyn", options=opt)


def test_main_job_bridge_displacements(main_job_pair):
    ref, exu = main_job_pair
    cmp = compare(ref, exu, quantities=["bridge.vertical", "bridge.radial", "bridge.torsion"])
    assert cmp.passed, cmp.table()


def test_main_job_contact_and_carbody(main_job_pair):
    ref, exu = main_job_pair
    cmp = compare(ref, exu, quantities=["contact.normal", "carbody.vertical"],
                  cutoff_hz=CONTACT_FILTER_HZ)
    assert cmp.passed, cmp.table()
    assert exu.carbody_acceleration.shape == ref.carbody_acceleration.shape


def test_curved_tangential_force_is_centrifugal_share():
    """No cant: in steady curving the rails supply the whole centripetal force, from Exudyn's
    own rigid-body dynamics (``speed`` is the train's speed on the track centreline)."""
    bridge = table1_bridge(radius=5000.0, elements_per_span=4)
    car = default_car3d()
    sc = Scenario(bridge=bridge, train=car, speed=kmh(300), duration=0.01)
    res = solve(sc, "exudyn", options=SolverOptions(dt=1e-3))
    expected = car.total_mass * sc.speed**2 / sc.track_radius  # speed is along the centreline
    total = res.static_contact_forces[:, 2].sum()
    assert abs(total - expected) / expected < CENTRIFUGAL_TOLERANCE, (total, expected)


def test_curved_without_gravity_static_forces_agree():
    """Without the weight the uncanted curve agrees statically; with it the formulations differ
    by the weight's geometric (P-delta) stiffness, which only the absolute model has."""
    sc = Scenario(bridge=table1_bridge(radius=5000.0, elements_per_span=4), train=default_car3d(),
                  speed=kmh(300), duration=0.01, gravity=False)
    opt = SolverOptions(dt=1e-3)
    ref, exu = solve(sc, "condensation", options=opt), solve(sc, "exudyn", options=opt)
    scale = np.abs(ref.static_contact_forces).max()
    assert np.abs(exu.static_contact_forces - ref.static_contact_forces).max() / scale \
        < STATIC_TOLERANCE


def test_exudyn_options_name_the_bad_argument():
    from vbi_exudyn.solvers.exudyn_solver import ExudynOptions

    with pytest.raises(ValueError, match=r"(?s)`ExudynOptions.bridge` = 'beams'.*"
                                         r"`ExudynOptions.modes` = 0.*"
                                         r"`ExudynOptions.jacobian_interval` = 0"):
        ExudynOptions(bridge="beams", modes=0, jacobian_interval=0)


#: [-] the default Jacobian (kept for up to DEFAULT_JACOBIAN_INTERVAL steps, refreshed at once
#: when modified Newton contracts by less than MODIFIED_NEWTON_CONTRACTIVITY) against one
#: refreshed every step, relative to each quantity's peak: 1e-5 of what a user
#: reads.  Both converge to the same Newton tolerances (relative 1e-10, absolute 1e-10 m g), so
#: the states differ by what that tolerance leaves, amplified most in the index-3 multipliers
#: (raw contact forces).  Measured (the whole main-job crossing, modal bridge, the
#: C1 rail of assembly/rail.py): raw contact forces 8.0e-7 smooth / 7.6e-7 excited, 50 Hz
#: 9e-9 / 1.4e-8, bridge 3.7e-10, car body 2e-9 (with the earlier kinked rail the raw forces'
#: one-step spikes took it to 1.0e-5 / 2.5e-5); the short windows below stay inside the bounds
JACOBIAN_TOLERANCE = {"contact": 1e-5, "contact 50 Hz": 1e-5, "bridge": 1e-5, "carbody": 1e-5}
#: [-] modes of the modal bridge in the Jacobian comparison: the 40 the tolerances above were
#: measured with (the default basis, every mode below 300 Hz, is ~285 modes on the seven spans
#: and made the two ten-car cases 130 s each instead of 8-14 s; the Jacobian's effect does not
#: depend on the basis)
JACOBIAN_MODES = 40


def _jacobian_cases(long: bool):
    """(id, scenario): the main job and ten cars on seven spans (bench_exudyn.py's cases),
    smooth and excited; short windows with every axle on the deck, or the benchmark's."""
    from dataclasses import replace

    from vbi_exudyn import Bridge, Hunting, Irregularities, Supports, Train, table1_section

    car, v = default_car3d(), kmh(300)
    main = Scenario(bridge=table1_bridge(radius=5000.0), train=car, speed=v,
                    **({} if long else {"front_start": 20.0, "duration": 0.03}))
    seven = Bridge(spans=(30.0,) * 7, section=table1_section(), radius=5000.0,
                   elements_per_span=20, supports=Supports(pier_horizontal_stiffness=1e8))
    ten = Scenario(bridge=seven, train=Train.uniform(car, 10), speed=v, front_start=190.0,
                   duration=0.1 if long else 0.02)
    excite = {"irregularities": Irregularities(), "hunting": Hunting()}
    return [pytest.param(sc if kind == "smooth" else replace(sc, **excite),
                         id=f"{name}-{kind}")
            for name, sc in (("main", main), ("ten-cars", ten)) for kind in ("smooth", "excited")]


def _assert_same_as_every_step_jacobian(sc) -> None:
    from vbi_exudyn.compare import lowpass
    from vbi_exudyn.solvers.exudyn_solver import DEFAULT_JACOBIAN_INTERVAL, ExudynOptions

    ref = solve(sc, "exudyn", options=ExudynOptions(bridge="modal", modes=JACOBIAN_MODES,
                                                    jacobian_interval=1))
    got = solve(sc, "exudyn", options=ExudynOptions(bridge="modal", modes=JACOBIAN_MODES))
    assert got.stats.options["jacobian_interval"] == DEFAULT_JACOBIAN_INTERVAL > 1
    f = {k: lowpass(r.contact_forces, r.t, CONTACT_FILTER_HZ) for k, r in (("a", got),
                                                                           ("b", ref))}
    errs = {}
    for name, a, b in (("contact", got.contact_forces, ref.contact_forces),
                       ("contact 50 Hz", f["a"], f["b"]),
                       ("bridge", got.bridge["vertical"], ref.bridge["vertical"]),
                       ("carbody", got.carbody_acceleration, ref.carbody_acceleration)):
        errs[name] = np.abs(a - b).max() / np.abs(b).max()
    bad = {k: f"{e:.2e}" for k, e in errs.items() if not e < JACOBIAN_TOLERANCE[k]}
    assert not bad, f"over JACOBIAN_TOLERANCE: {bad} (all: {errs})"
    assert errs["contact"] > 0.0  # the two runs really took different Newton paths


@pytest.mark.parametrize("sc", _jacobian_cases(long=False))
def test_the_default_jacobian_gives_the_every_step_outputs(sc):
    """The default (a Jacobian kept for several steps; fewer Jacobians and factorisations,
    more Newton iterations) gives the every-step Jacobian's outputs to JACOBIAN_TOLERANCE, with
    every axle on the deck and the rows changing every step (its speed:
    benchmarks/bench_exudyn.py and bench_exudyn_jacobian.py)."""
    _assert_same_as_every_step_jacobian(sc)


@pytest.mark.slow
@pytest.mark.parametrize("sc", _jacobian_cases(long=True))
def test_the_default_jacobian_gives_the_every_step_outputs_long(sc):
    """The same over the benchmarks' windows: the main job's whole crossing, ten cars 0.1 s."""
    _assert_same_as_every_step_jacobian(sc)


def test_modal_bridge_is_the_fe_bridge_projected():
    """Modal matrices: Phi^T M Phi = I, Phi^T K Phi = diag(w^2), D = Phi^T C Phi (Rayleigh:
    diag(alpha + beta w^2)), and the modal contact row equals the FE row times Phi."""
    from vbi_exudyn import build_bridge
    from vbi_exudyn.assembly.bridge_matrices import modal_matrices
    from vbi_exudyn.solvers.exudyn_parts import RailRows

    fe = build_bridge(table1_bridge(radius=5000.0, elements_per_span=6))
    phi, K, D = modal_matrices(fe, 12)
    np.testing.assert_allclose(phi.T @ (fe.M @ phi), np.eye(12), atol=1e-9)
    np.testing.assert_allclose(phi.T @ (fe.K @ phi), K, rtol=1e-9, atol=1e-6 * K.max())
    a, b = fe.rayleigh
    np.testing.assert_allclose(D, np.diag(a + b * np.diag(K)), rtol=1e-8, atol=1e-8 * D.max())
    rows = RailRows(fe, phi)
    d = np.array([[0.0, 1.0, 0.0], [0.1, 0.0, 0.995]])
    e, loc = rows.element_rows(np.array([13.3]), np.array([[[0.4, 0.75], [0.4, 0.0]]]), d[None])
    e, loc = int(e[0]), loc[0]
    idx, r = rows.to_reduced(e, loc)
    np.testing.assert_allclose(loc @ rows.modal[e], r @ phi[idx], rtol=1e-12, atol=1e-14)
    with pytest.raises(ValueError, match="`options.modes`"):
        modal_matrices(fe, fe.n_dof + 1)



def test_rail_rows_of_many_axles_are_the_fe_deck_rows():
    """The pre-step's batched rail rows (one pass over all axles, some on the rail's
    transitions before and after the deck, some beyond them) against the FE model's own
    interpolation rows (bridge_fe.deck_response_rows, a separate code path): the shear centre
    moved along global Y is the vertical row, along the element's local z the radial row; a
    rail point 0.3 m above the centre adds the lever arm of the torsion, which at the nodes is
    the FE's nodal torsion (the rail's C1 torsion spline, assembly/rail.py, interpolates it;
    between nodes tests/test_rail_rows.py checks it).  On the curved deck the rows are in the
    track frame at s, the FE's in the element's chord frame: equal to second order in
    (s - s_mid) / R."""
    from vbi_exudyn import build_bridge
    from vbi_exudyn.assembly import beam
    from vbi_exudyn.assembly.rail import TRANSITION_LENGTH
    from vbi_exudyn.solvers.exudyn_parts import RailRows

    fe = build_bridge(table1_bridge(radius=500.0, elements_per_span=7))
    rows = RailRows(fe)
    rk = rows.rail
    L, Lt = 30.0, TRANSITION_LENGTH
    node = float(fe.node_s[2])
    s = np.array([-Lt - 0.5, -2.0, 0.0, 4.1, node, 13.3, 29.999, 30.0, 31.0, L + Lt + 0.5])
    e_ref = [fe.locate(float(x))[0] for x in s]
    on = [k for k, x in enumerate(s) if 0.0 <= x <= L]
    at_node = [k for k in on if np.min(np.abs(fe.node_s - s[k])) < 1e-12]
    expected = [e_ref[k] if k in on else rk.entry if -Lt <= x < 0 else rk.exit if L < x <= L + Lt
                else -1 for k, x in enumerate(s)]
    lat = np.array([beam.rotation_3(fe.elem_psi[max(e, 0)])[2] for e in e_ref])  # local z
    vert = np.broadcast_to([0.0, 1.0, 0.0], (len(s), 3))
    dirs = np.stack([vert, lat, lat], axis=1)
    pts = np.zeros((len(s), 3, 2))
    pts[:, 2] = (0.3, 0.0)  # third row: 0.3 m above the shear centre
    e, loc = rows.element_rows(s, pts, dirs)
    np.testing.assert_array_equal(e, expected)
    assert not loc[e < 0].any()
    assert np.all(np.abs(loc[(e == rk.entry) | (e == rk.exit)]).max(axis=-1) > 0)
    turn = 2.0 * (np.max(fe.elem_length) / (2.0 * fe.bridge.radius)) ** 2  # 2 x delta^2 / 2
    for k in on:
        idx, r = rows.to_reduced(int(e[k]), loc[k])
        checks = [(r[0], "vertical", 0.0), (r[1], "radial", 0.0)]
        if k in at_node:
            checks.append((r[2], "radial", 0.3))
        for row, quantity, lever in checks:
            jdx, ref = fe.deck_response_rows(float(s[k]), quantity)
            full, full_ref = np.zeros(fe.n_dof), np.zeros(fe.n_dof)
            np.add.at(full, idx, row)
            np.add.at(full_ref, jdx, ref)
            if lever:  # a point above the centre moves laterally by +lever r_x (r x p)
                jt, rt = fe.deck_response_rows(float(s[k]), "torsion")
                np.add.at(full_ref, jt, lever * rt)
            np.testing.assert_allclose(full, full_ref, rtol=0.0,
                                       atol=turn * np.abs(full_ref).max() + 1e-14)


#: [-] 2D vehicle on a curve: mean tangential force over the window vs the condensation
#: solver's prescribed share (m_total v^2/R_t per axle).  The Exudyn value is the ties' lateral
#: reaction, which carries a +-0.7 % oscillation (the bodies' residual bounce in the rotating
#: frame, measured at R = 2500 m, 100 km/h); its mean agrees to 1e-4
LATERAL_SHARE_TOLERANCE = 2e-3


@pytest.mark.parametrize("gravity", [True, False])
def test_2d_vehicle_on_a_curve_reports_its_lateral_holding_force(gravity):
    """A sprung mass has no lateral DOF: the track holds it on the curve through its ties.
    Exudyn reports that reaction as the axle's tangential force, as the condensation solver
    reports the share it prescribes; with gravity off the run must still converge (a fixed
    1e-12 N Newton tolerance once stalled on the round-off floor of the 2500 m circle)."""
    sm = SprungMass(body_mass=10000.0, stiffness=1e6, damping=1e4, wheel_mass=1000.0)
    sc = Scenario(bridge=table1_bridge(radius=2500.0, elements_per_span=6), train=sm,
                  speed=kmh(100), front_start=-5.0, duration=0.05, gravity=gravity)
    ref, exu = solve(sc, "condensation", dt=1e-4), solve(sc, "exudyn", dt=1e-4)
    share = ref.contact_forces[-1, 0, 2]
    assert share == pytest.approx(11000.0 * sc.speed**2 / sc.track_radius, rel=1e-9)
    assert np.mean(exu.contact_forces[1:, 0, 2]) == pytest.approx(share,
                                                                  rel=LATERAL_SHARE_TOLERANCE)
