"""The condensation solver against its literal dense reference, closed forms and its own order.

Validation against closed forms (Fryba's moving force, an independent modal sprung-mass
solution) uses physics tolerances; condensation vs dense Eq. (23) is a formulation identity.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SPAN, beam_constants, straight_bridge

from vbi_exudyn import (
    Bridge,
    Hunting,
    MovingForce,
    OutputRequest,
    Scenario,
    SolverOptions,
    SprungMass,
    TrackPosition,
    Train,
    default_car3d,
    kmh,
    solve,
)
from vbi_exudyn.validation.references import fryba_moving_force, natural_frequencies, sprung_mass_modal

#: [-] the issue's bound: Newmark on Eq. (23) solved in the contact space is algebraically the
#: same step as the dense literal form, so only round-off may separate them
IDENTITY_TOLERANCE = 1e-8
#: [-] moving force vs Fryba's series, relative to the peak (issue: 0.5 %)
FRYBA_TOLERANCE = 5e-3
#: [-] sprung mass vs the independent modal solution, relative to the peak (issue: 1 %)
SPRUNG_MASS_TOLERANCE = 1e-2
#: [-] modes of the continuous reference: its truncation error at midspan is ~1/n^4 of w0
REFERENCE_MODES = 30


#: rails symmetric about the shear centre (e1 = -e2): no torsion from vertical wheel loads
CENTRED_TRACK = TrackPosition(e1=-0.75, e2=0.75, h=0.0)


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize("case", ["sprung_mass_straight", "car3d_curved", "two_cars_entering"])
def test_condensed_equals_literal_dense_eq23(section, case):
    if case == "sprung_mass_straight":
        bridge = straight_bridge(section, elements=6)
        train = SprungMass(body_mass=20e3, stiffness=2e6, damping=2e4, wheel_mass=1.5e3)
        sc = Scenario(bridge=bridge, train=train, speed=30.0)
    elif case == "car3d_curved":
        bridge = Bridge(spans=(SPAN,), section=section, elements_per_span=4, radius=2500.0)
        sc = Scenario(bridge=bridge, train=default_car3d(), speed=kmh(300), duration=0.25)
    else:  # wheelsets enter and leave during the run: the on-deck subset changes
        bridge = Bridge(spans=(SPAN,), section=section, elements_per_span=4, radius=5000.0)
        sc = Scenario(bridge=bridge, train=Train.uniform(default_car3d(), 2), speed=kmh(300),
                      front_start=10.0, duration=0.4)
    opt = SolverOptions(dt=5e-4, stabilization="none")
    fast = solve(sc, "condensation", options=opt)
    ref = solve(sc, "dense", options=opt)
    for q in ("vertical", "radial", "torsion"):
        if np.max(np.abs(ref.bridge[q])) > 0:
            assert _rel(fast.bridge[q], ref.bridge[q]) < IDENTITY_TOLERANCE, q
    assert _rel(fast.contact_forces, ref.contact_forces) < IDENTITY_TOLERANCE
    assert _rel(fast.vehicle_acceleration, ref.vehicle_acceleration) < IDENTITY_TOLERANCE
    assert fast.contact_forces.shape == ref.contact_forces.shape


@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.6, 1.0])
@pytest.mark.parametrize("damped", [False, True])
def test_moving_force_matches_fryba(section, alpha, damped):
    EI, mu, f1 = beam_constants(section)
    bridge = straight_bridge(section, ratio=0.02 if damped else 0.0)
    v = alpha * 2 * f1 * SPAN  # Fryba's speed parameter alpha = v / (2 f1 L)
    P = 150e3
    sc = Scenario(bridge=bridge, train=MovingForce(axle_loads=(P,)), speed=v, tail=0.4)
    res = solve(sc, "condensation", dt=2e-4)
    zeta, n_modes = 0.0, REFERENCE_MODES
    if damped:  # the FE bridge's Rayleigh damping evaluated at the continuum's vertical modes
        a, b = res_rayleigh(bridge)
        w = natural_frequencies(REFERENCE_MODES, L=SPAN, EI=EI, mu=mu)
        zeta = a / (2 * w) + b * w / 2
        # Rayleigh damping overdamps the high modes (zeta > 1); the closed form needs zeta < 1,
        # and those modes carry < 1e-4 of the midspan deflection (1/n^4 series), so drop them
        n_modes = int(np.argmax(zeta >= 1.0))
        zeta = zeta[:n_modes]
    ref = fryba_moving_force(res.t, P=P, v=v, L=SPAN, EI=EI, mu=mu, zeta=zeta, n_modes=n_modes)
    err = _rel(res.bridge_displacement(SPAN / 2, "vertical"), ref)
    assert err < FRYBA_TOLERANCE, f"alpha={alpha} damped={damped}: error {err:.2e} of the peak"


def res_rayleigh(bridge):
    from vbi_exudyn import build_bridge

    return build_bridge(bridge).rayleigh


def test_sprung_mass_matches_independent_modal_solution(section):
    EI, mu, f1 = beam_constants(section)
    # the 2D reference has no torsion: put the track on the shear centre so that the rail's
    # vertical motion is the beam's deflection alone (an eccentric rail also twists down)
    bridge = straight_bridge(section, ratio=0.0, track=CENTRED_TRACK)
    body, k, c, mw = 30e3, 1.5e6, 3e4, 3e3
    v = 40.0
    sc = Scenario(bridge=bridge, train=SprungMass(body_mass=body, stiffness=k, damping=c,
                                                   wheel_mass=mw), speed=v)
    res = solve(sc, dt=1e-4, output=OutputRequest(every=10))
    ref = sprung_mass_modal(res.t, body_mass=body, stiffness=k, damping=c, wheel_mass=mw, v=v,
                            L=SPAN, EI=EI, mu=mu, zeta=0.0, n_modes=REFERENCE_MODES)
    err_w = _rel(res.bridge_displacement(SPAN / 2), ref["bridge_deflection"])
    err_a = _rel(res.vehicle_acceleration[:, 0], ref["body_acceleration"])
    err_f = _rel(res.contact_forces[:, 0, 0] * 2, ref["contact_force"])
    assert err_w < SPRUNG_MASS_TOLERANCE, f"midspan deflection error {err_w:.2e}"
    assert err_a < SPRUNG_MASS_TOLERANCE, f"body acceleration error {err_a:.2e}"
    assert err_f < SPRUNG_MASS_TOLERANCE, f"contact force error {err_f:.2e}"


def test_newmark_is_second_order(section):
    """Observed order of the time integration on a smooth case (fit of log error vs log dt)."""
    bridge = straight_bridge(section, elements=8)
    train = SprungMass(body_mass=20e3, stiffness=1e6, damping=1e4, wheel_mass=1e3)
    sc = Scenario(bridge=bridge, train=train, speed=20.0, duration=0.6)
    ref = solve(sc, dt=2.5e-5)
    dts = np.array([8e-4, 4e-4, 2e-4])
    errs = []
    for dt in dts:
        r = solve(sc, dt=dt)
        # compare at common instants: the reference samples every dt/2.5e-5 steps
        stride = int(round(dt / 2.5e-5))
        errs.append(np.max(np.abs(r.bridge["vertical"][:, 0] - ref.bridge["vertical"][::stride, 0])))
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert 1.8 < slope < 2.3, f"observed order {slope:.2f} (errors {errs})"


#: [-] drift without projection, relative to the deflection peak, that must show as reported:
#: a tenth of the measured 1.4e-3, far above the round-off of an exact zero
DRIFT_REPORTED = 1e-4


def test_drift_is_reported_and_projection_removes_it(section):
    bridge = straight_bridge(section, elements=10)
    train = SprungMass(body_mass=20e3, stiffness=1e6, damping=1e4, wheel_mass=1e3)
    sc = Scenario(bridge=bridge, train=train, speed=25.0)
    plain = solve(sc, options=SolverOptions(dt=1e-3, stabilization="none"))
    proj = solve(sc, options=SolverOptions(dt=1e-3, stabilization="projection"))
    # the acceleration-level condition lets the position-level one drift where the rail's
    # curvature jumps (element joints: the rail is C1, assembly/rail.py) and through round-off
    # of the integration; the projection holds it to round-off.  Measured:
    # 1.4e-3 of the deflection peak with the C1 rail (more than 1e-2 with the earlier C0 torsion)
    peak = np.max(np.abs(plain.bridge["vertical"]))
    assert plain.stats.max_constraint_residual > DRIFT_REPORTED * peak
    assert proj.stats.max_constraint_residual == 0.0
    assert proj.stats.options["max_projection_correction"] < 1e-6 * peak * 1e3
    assert _rel(proj.bridge["vertical"], plain.bridge["vertical"]) < 5e-2


@pytest.mark.parametrize(("train_kind", "hunting"),
                         [("uniform", False), ("mixed", False), ("mixed", True)])
def test_large_path_equals_dense_and_compact(section, monkeypatch, train_kind, hunting):
    """The large-system loop (banded S_B, per-vehicle batched matmuls, contact-space
    refinement) is forced on a system small enough for the dense reference.  Five cars give 60
    multipliers, above ``BATCH_INVERSE_MAX``, so refinement solves G; the mixed train (a power
    car, a sprung mass, three passenger cars) has vehicle blocks of unequal shape (the sparse
    fallback of ``_BlockDiagonal``) and a planar wheel (fewer contacts than the padded three).
    Wheelsets enter and leave during the run.  With hunting (Gamma(t), Eq. 29) refinement
    applies Gamma to vectors around G^col (``_LargeOperators.split``), the congruence formed
    for the preconditioner only."""
    from vbi_exudyn.library.vehicles import zhai_power
    from vbi_exudyn.solvers import condensation

    car = default_car3d()
    if train_kind == "uniform":
        train = Train.uniform(car, 5)
    else:
        vehicles = (zhai_power(), SprungMass(body_mass=20e3, stiffness=2e6, damping=2e4,
                                             wheel_mass=1.5e3), car, car, car)
        train = Train(vehicles=vehicles, gaps=(5.0,) * 4)
    bridge = Bridge(spans=(SPAN, SPAN), section=section, elements_per_span=4, radius=5000.0)
    sc = Scenario(bridge=bridge, train=train, speed=kmh(300), front_start=40.0, duration=0.3,
                  hunting=Hunting() if hunting else None)
    opt = SolverOptions(dt=5e-4, stabilization="none")
    ref = solve(sc, "dense", options=opt)
    compact = solve(sc, "condensation", options=SolverOptions(dt=5e-4))
    monkeypatch.setattr(condensation.solver, "DENSE_PROPAGATION_MAX_DOF", 0)
    large = solve(sc, "condensation", options=opt)
    large_projected = solve(sc, "condensation", options=SolverOptions(dt=5e-4))
    assert condensation.BATCH_INVERSE_MAX < large.contact_forces.shape[1] * 3
    for q in ("vertical", "radial", "torsion"):
        assert _rel(large.bridge[q], ref.bridge[q]) < IDENTITY_TOLERANCE, q
        assert _rel(large_projected.bridge[q], compact.bridge[q]) < IDENTITY_TOLERANCE, q
    for fast, slow in ((large, ref), (large_projected, compact)):
        assert _rel(fast.contact_forces, slow.contact_forces) < IDENTITY_TOLERANCE
        assert _rel(fast.vehicle_acceleration, slow.vehicle_acceleration) < IDENTITY_TOLERANCE
    assert large.stats.max_constraint_residual > 0.0  # the drift is measured, not assumed


# ---------------------------------------------------------------- large path: S_B^-1 by columns
#: [-] cached-column pair blocks vs the dense inverse's, relative to the largest entry: the same
#: banded solves of the same columns, symmetrised the same way (bit for bit where LAPACK solves
#: each column alone; a few ulps otherwise)
COLUMN_CACHE_TOLERANCE = 1e-13
#: [-] growth of the large path's peak allocation from 8 to 16 spans relative to the growth
#: of the bridge's DOFs: at most linear, with 25 % for what does not scale (vehicles, the
#: contact space); an n_B^2 object (the dense path's S_B^-1 and its element-pair gather)
#: makes it ~2
LINEAR_MEMORY_GROWTH = 1.25


def _viaduct(spans: int, *, cars: int = 1, elements: int = 10, duration: float = 0.01):
    from vbi_exudyn import Supports, table1_section

    bridge = Bridge(spans=(32.0,) * spans, section=table1_section(), radius=7000.0,
                    elements_per_span=elements,
                    supports=Supports(pier_horizontal_stiffness=1e8))
    return Scenario(bridge=bridge, train=Train.uniform(default_car3d(), cars), speed=kmh(300),
                    front_start=0.5 * bridge.length, duration=duration)


def _effective_bridge(cm, dt=1e-3):
    from vbi_exudyn.solvers.newmark import newmark_constants

    return newmark_constants(dt, 0.25, 0.5).effective(cm.fe.M, cm.fe.C, cm.fe.K).tocsc()


def test_cached_column_pair_blocks_equal_the_dense_inverses():
    """The large path's S_B^-1 pair blocks from the columns of the segments under the train
    (one banded multi-RHS solve per segment first needed) equal the dense inverse's on a
    four-span viaduct, for deck elements on different spans, both transitions and the dummy
    segment; a segment the train has left is dropped and solved again when asked for."""
    from vbi_exudyn.assembly.coupled import CoupledModel
    from vbi_exudyn.solvers import condensation as C
    from vbi_exudyn.solvers.base import TimeGrid

    sc = _viaduct(4)
    cm = CoupledModel(sc)
    solver = C._BandedSolver(_effective_bridge(cm))
    Sinv = np.zeros((cm.n_B + 1, cm.n_B + 1))
    Sinv[:-1, :-1] = np.linalg.inv(_effective_bridge(cm).toarray())
    Sinv[:-1, :-1] = 0.5 * (Sinv[:-1, :-1] + Sinv[:-1, :-1].T)
    dense = C._DenseBlocks(Sinv, cm.elem_idx)
    grid = TimeGrid.of(sc, SolverOptions(dt=1e-3), OutputRequest())
    cache = C._ColumnCache(solver, cm, grid)
    segs = np.array([0, 3, 17, 25, 39, cm.rail.entry, cm.rail.exit, cm.off_segment])
    cache.prepare(segs, 0)
    scale = np.abs(Sinv).max()
    for rows, cols in [(segs, segs), (segs[:3], segs), (segs, segs[4:])]:
        np.testing.assert_allclose(cache.gather(rows, cols), dense.gather(rows, cols), rtol=0,
                                   atol=COLUMN_CACHE_TOLERANCE * scale)
    # far in the run every wheelset has left segment 0: dropped, solved again on demand
    late = int(cache.last_step[0]) + 1
    cache.prepare(np.array([39]), late)
    assert cache.slot[0] < 0 and cache.slot[39] > 0
    solved = cache.solved_segments
    cache.prepare(np.array([0, 39]), late)
    assert cache.solved_segments == solved + 1  # segment 0 again, 39 still held
    np.testing.assert_allclose(cache.gather(segs[:1], segs[4:5]), dense.gather(segs[:1], segs[4:5]),
                               rtol=0, atol=COLUMN_CACHE_TOLERANCE * scale)


#: [-] the large loop's SuperLU solve of S_B against the banded Cholesky solve, relative to the
#: largest entry: two backward-stable factorisations of a matrix of condition ~1e3 (measured
#: 1.5e-15 at 32 spans)
NATURAL_LU_TOLERANCE = 1e-13


def test_natural_lu_solves_as_the_banded_cholesky():
    """The large loop's S_B solves (``_NaturalLU``: SuperLU in the banded order, no pivoting)
    equal the set-up's banded Cholesky solves (``_BandedSolver``) on a four-span viaduct, and
    the LU factors stay inside the band (no pivoting fill)."""
    from vbi_exudyn.assembly.coupled import CoupledModel
    from vbi_exudyn.solvers import condensation as C

    cm = CoupledModel(_viaduct(4))
    S = _effective_bridge(cm)
    banded = C._BandedSolver(S)
    assert banded.banded
    lu = C._NaturalLU(S)
    b = np.random.default_rng(5).normal(size=(cm.n_B,))
    ref = banded.solve(b)
    np.testing.assert_allclose(lu.solve(b), ref, rtol=0,
                               atol=NATURAL_LU_TOLERANCE * np.abs(ref).max())
    coo = S.tocoo()
    kd = int(np.max(np.abs(coo.row - coo.col)))
    for factor in (lu.lu.L.tocoo(), lu.lu.U.tocoo()):
        assert np.max(np.abs(factor.row - factor.col)) <= kd


def test_large_path_memory_estimate_refuses_what_does_not_fit(monkeypatch):
    """A bridge whose large-path operators exceed the memory available is refused before the
    factorisation, with the estimate and the fix."""
    from vbi_exudyn.solvers import condensation

    monkeypatch.setattr(condensation.solver, "available_memory", lambda: 1e6)  # 1 MB
    with pytest.raises(ValueError, match=r"needs ~.*S_B\^-1 columns.*elements_per_span"):
        solve(_viaduct(16, elements=20), "condensation", options=SolverOptions(dt=1e-3))


def _large_path_peak(monkeypatch, spans: int):
    """[B] peak allocation of the large path's set-up and steps (the FE model built before and
    excluded: its dense eigen-analysis is its own), the bridge's DOFs, the run."""
    import tracemalloc

    from vbi_exudyn.assembly.coupled import CoupledModel
    from vbi_exudyn.solvers import condensation as C

    sc = _viaduct(spans, elements=20)
    cm = CoupledModel(sc)
    monkeypatch.setattr(C.solver, "CoupledModel", lambda scenario: cm)
    solver = C.CondensationSolver(sc, SolverOptions(dt=5e-4), OutputRequest())
    tracemalloc.start()
    try:
        run = solver._build()
        step = 1
        while step <= solver.grid.steps:
            step = solver._advance(run, step)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert isinstance(run.ops, C._LargeOperators)
    return peak, cm, solver, run


def test_large_path_memory_grows_linearly_with_the_bridge(monkeypatch):
    """From 8 to 16 spans (945 -> 1,889 bridge DOFs) the large path's peak allocation grows no
    faster than the DOFs (``LINEAR_MEMORY_GROWTH``): no n_B^2 object; and the column cache
    holds no more segments than its estimate."""
    from vbi_exudyn.assembly.coupled import ELEMENT_DOFS
    from vbi_exudyn.solvers import condensation as C

    p8, cm8, _, _ = _large_path_peak(monkeypatch, 8)
    p16, cm16, solver, run = _large_path_peak(monkeypatch, 16)
    dofs = cm16.n_B / cm8.n_B
    assert p16 / p8 < LINEAR_MEMORY_GROWTH * dofs, (p8 / 2**20, p16 / 2**20, dofs)
    per_segment = 8.0 * (cm16.n_B + 1) * ELEMENT_DOFS
    held = C._ColumnCache.bytes_estimate(cm16, solver.grid) / per_segment
    assert 0 < run.ops.blocks.peak_segments <= held
