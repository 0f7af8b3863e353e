"""The rail profiles on the time grid (``ProfileTable``) against the direct sums of
Eq. (25), and both formulations' use of it against their direct-evaluation paths.

Regression against the direct sums: the table is the same function (same seed, same harmonics),
so it must reproduce ``Profile.with_derivatives`` to FFT round-off; ``TABLE_TOLERANCE`` is the
issue's bound.  The runs with the table and with the direct sums must agree to round-off of the
integration (``RUN_TOLERANCE``, relative to each output's peak).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vbi_exudyn import (
    Bridge,
    Hunting,
    Irregularities,
    Scenario,
    SolverOptions,
    default_car3d,
    kmh,
    solve,
    table1_section,
)
from vbi_exudyn.assembly.contact import rail_geometry
from vbi_exudyn.assembly.coupled import CoupledModel
from vbi_exudyn.assembly.profile_table import TABLE_CHUNK_STEPS, ProfileTable
from vbi_exudyn.specs.excitation import PROFILE_COMPONENTS

#: [m, -, 1/m] table values, slopes and curvatures within 1e-12 of the direct sums
#: (measured: 3e-16 at most, the FFT round-off of the chirp-z transform)
TABLE_TOLERANCE = 1e-12
#: [-] runs with the table against runs with the direct sums, relative to each output's peak
#: (measured 7e-13 on the excited grid cases: round-off of the integration)
RUN_TOLERANCE = 1e-9
#: [-] the same for Exudyn: its contact forces react to round-off of the offsets through the
#: Newton iterations -- scaling today's profile sums by (1 + 1e-15) changed them by 4.5e-8 of
#: their peak (R2500 balanced excited grid case, 0.2 s), as much as the table does (4.7e-8)
EXUDYN_RUN_TOLERANCE = 1e-6
#: [m/s] a contact rate of 300 km/h on a curve (deck arc rate)
RATE = 83.4
#: [s] the paper's step
DT = 1e-4


def _profiles(**kw):
    return Irregularities(seed=3, **kw).sample()


def _assert_table_matches_direct(table: ProfileTable, steps: np.ndarray) -> None:
    got = np.concatenate([table.window(int(j), int(j) + 1) for j in steps], axis=2)
    ref = table.direct(steps * table.dt)
    scale = np.max(np.abs(ref))
    assert scale > 1e-4  # a profile of millimetres, not zeros
    np.testing.assert_allclose(got, ref, rtol=0.0, atol=TABLE_TOLERANCE)


def test_table_equals_the_direct_sums_across_chunks():
    """Value, slope and curvature of both profiles under contacts far apart (a ten-car train),
    at steps in the first chunk, on both sides of a chunk boundary and many chunks later."""
    starts = np.array([-240.0, -120.5, -17.5, 0.0, 12.25])
    table = ProfileTable(_profiles(), start=starts, rate=RATE, dt=DT, steps=50_000)
    L = table.length
    assert L >= TABLE_CHUNK_STEPS  # default harmonics: a chunk of M - N + 1 >= 2048 steps
    steps = np.r_[0, 1, 2, L - 2, L - 1, L, L + 1, 7 * L + 5, 50_000]
    _assert_table_matches_direct(table, steps)


def test_window_across_a_chunk_boundary_is_the_concatenation_of_its_steps():
    table = ProfileTable(_profiles(), start=[3.0, -2.5], rate=RATE, dt=DT, steps=10_000,
                         derivatives=1)
    L = table.length
    block = table.window(L - 3, L + 4)
    single = np.concatenate([table.window(j, j + 1) for j in range(L - 3, L + 4)], axis=2)
    np.testing.assert_array_equal(block, single)
    assert block.shape == (len(PROFILE_COMPONENTS), 2, 7, 2)


def test_short_runs_get_one_short_chunk_and_switched_off_profiles_stay_zero():
    table = ProfileTable(_profiles(alignment=False), start=[1.0], rate=RATE, dt=1e-3, steps=40)
    assert table.length == 41
    w = table.window(0, 41)
    assert not np.any(w[1])  # alignment switched off
    _assert_table_matches_direct(table, np.array([0, 17, 40, 41, 90]))


def test_unevenly_spaced_harmonics_fall_back_to_the_direct_sums():
    prof = _profiles()
    bent = dataclasses.replace(prof.vertical, omega=prof.omega * (1 + 1e-3 * np.sin(prof.omega)))
    odd = dataclasses.replace(prof, vertical=bent)
    table = ProfileTable(odd, start=[5.0], rate=RATE, dt=DT, steps=100)
    assert not table.fast
    np.testing.assert_array_equal(table.window(0, 3), table.direct(np.arange(3) * DT))


def test_bad_arguments_are_refused_together():
    with pytest.raises(ValueError, match="dt.*derivatives.*steps|dt[\\s\\S]*derivatives"):
        ProfileTable(_profiles(), start=[0.0], rate=RATE, dt=-1.0, steps=-3, derivatives=3)


# ------------------------------------------------------------------ the formulations' use
def _scenario(duration: float = 0.02) -> Scenario:
    bridge = Bridge(spans=(30.0,), section=table1_section(), radius=5000.0, elements_per_span=10)
    return Scenario(bridge=bridge, train=default_car3d(), speed=kmh(300), front_start=5.0,
                    duration=duration, irregularities=Irregularities(seed=3),
                    hunting=Hunting(seed=5))


def test_condensation_grid_excitation_equals_the_direct_one_with_hunting():
    """r, r', r'' (time derivatives) of every contact, profiles from the table plus the hunting
    of each wheelset with its own seeded phase, against ``CoupledModel.excitation``."""
    cm = CoupledModel(_scenario())
    table = cm.excitation_table(DT, 300)
    j0, j1 = 150, 260
    got = cm.grid_excitation(table, DT, j0, j1)
    ref = cm.excitation(np.arange(j0, j1) * DT)
    tang = cm.contact_profile == 1
    assert len(set(cm.hunt_phase.tolist())) == len(cm.ws_axles)  # one phase per wheelset
    scale = np.max(np.abs(ref), axis=(1, 2))
    assert np.all(scale > 0) and np.any(ref[0][:, tang])
    for d in range(3):  # [m], [m/s], [m/s^2]: the arc bound times v^d
        np.testing.assert_allclose(got[d], ref[d], rtol=0.0,
                                   atol=TABLE_TOLERANCE * cm.arc_rate**d)


def test_condensation_tilted_rows_equal_the_direct_rows():
    """With hunting, the rows from the element cubics per Gamma column contracted with
    Gamma(t) equal the shape-function rows with Gamma(t) (Eq. 17 is linear in Gamma)."""
    from vbi_exudyn.solvers.condensation import _RowPolynomials, _runs

    cm = CoupledModel(_scenario())
    t = np.arange(0, 400) * DT
    s = cm.wheelset_positions(t)
    e, x = cm.locate(s)
    gamma = cm.wheelset_gamma(t)
    idx, rows = _RowPolynomials(cm, per_gamma_column=True).tilted_rows(e, x, _runs(e), gamma)
    idx_ref, rows_ref = cm.bridge_rows(s, gamma)
    np.testing.assert_array_equal(idx, idx_ref)
    np.testing.assert_allclose(rows, rows_ref, rtol=0.0, atol=1e-12 * np.max(np.abs(rows_ref)))


def _assert_runs_agree(a, b, tolerance: float) -> None:
    for name in ("contact_forces", "vehicle_displacement", "carbody_acceleration"):
        x, y = getattr(a, name), getattr(b, name)
        np.testing.assert_allclose(x, y, rtol=0.0, atol=tolerance * np.max(np.abs(x)),
                                   err_msg=name)
    for q, v in a.bridge.items():
        np.testing.assert_allclose(v, b.bridge[q], rtol=0.0,
                                   atol=tolerance * np.max(np.abs(v)), err_msg=q)


def test_condensation_run_with_the_table_equals_the_direct_sums(monkeypatch):
    sc = _scenario()
    table_run = solve(sc, "condensation", options=SolverOptions(dt=DT))
    monkeypatch.setattr(CoupledModel, "excitation_table", lambda self, dt, steps: None)
    direct_run = solve(sc, "condensation", options=SolverOptions(dt=DT))
    _assert_runs_agree(direct_run, table_run, RUN_TOLERANCE)


# ------------------------------------------------------------------------------ Exudyn
exudyn_solver = pytest.importorskip("vbi_exudyn.solvers.exudyn_solver")
exudyn_rows = pytest.importorskip("vbi_exudyn.solvers.exudyn_rows")


def test_exudyn_tilted_rail_points_are_rail_geometry():
    track = _scenario().bridge.track
    la, phi = np.array([0.75, 0.7175, 0.75]), np.array([0.01, -0.002, 0.1])
    got = exudyn_rows._tilted_rail_points(track.centre_offset, track.h, la, phi)
    for k in range(3):
        r = rail_geometry(centre_offset=track.centre_offset, lower_rail_height=track.h,
                          half_gauge=la[k], cant=phi[k])
        np.testing.assert_allclose(got[k], [r.right, r.left, r.centre], rtol=0, atol=1e-15)


def test_exudyn_profile_values_on_and_off_the_grid():
    """On the grid (with Exudyn's round-off drift of the time) the table moved by the slope;
    off the grid (the rate measurement's central differences) the direct sums; both equal the
    direct sums at the arc."""
    from vbi_exudyn.solvers.base import OutputRequest

    opt = exudyn_solver.ExudynOptions(dt=DT, bridge="modal", modes=4)
    writer = exudyn_solver.ExudynModel(_scenario(), opt, OutputRequest()).writer
    v = writer.track.arc_rate
    for b in writer.batches:
        assert b.profile_table is not None
        for t in (0.0, 37 * DT + 5e-13, 0.25 * DT, 150 * DT - 3e-12):
            s = b.offset + v * t
            got = writer._profile_values(b, s, t)
            elev, align = writer.profiles.vertical(s), writer.profiles.alignment(s)
            ref = np.stack([elev, align, elev, elev])  # elevation right, alignment, left, centre
            np.testing.assert_allclose(got, ref, rtol=0.0, atol=TABLE_TOLERANCE)


def test_exudyn_run_with_the_table_equals_the_direct_sums(monkeypatch):
    sc = _scenario(duration=0.01)
    opt = exudyn_solver.ExudynOptions(dt=DT, bridge="modal", modes=10)
    table_run = solve(sc, "exudyn", options=opt)
    monkeypatch.setattr(exudyn_rows.RowWriter, "_profile_table", lambda self, b: None)
    direct_run = solve(sc, "exudyn", options=opt)
    _assert_runs_agree(direct_run, table_run, EXUDYN_RUN_TOLERANCE)


#: [m], [-] rows from the pre-computed chunks against the per-step rows at the same grid time:
#: the same routines over (steps x axles) at once, so round-off only (offsets hold absolute
#: positions of ~30 m: 1e-14 m; rows are shape functions and directions of order one)
ROW_CHUNK_TOLERANCE = 1e-12


@pytest.mark.parametrize("bridge", ["modal", "fe"])
def test_exudyn_row_chunks_equal_the_per_step_rows(monkeypatch, bridge):
    """Every grid time of a run across several chunk boundaries (chunks of 7 steps): the
    chunk's directions, offsets, elements and bridge rows equal the per-step path's, with the
    profiles from the table and hunting of every wheelset."""
    from vbi_exudyn.solvers.base import OutputRequest

    monkeypatch.setattr(exudyn_rows, "ROW_CHUNK_STEPS", 7)
    opt = exudyn_solver.ExudynOptions(dt=DT, bridge=bridge, modes=10)
    writer = exudyn_solver.ExudynModel(_scenario(duration=0.003), opt, OutputRequest()).writer
    crossing = exudyn_rows.crossing(opt.jacobian_interval)
    v, rows = writer.track.arc_rate, writer.rows
    seen = set()
    for j in range(writer.grid_steps + 1):
        for b in writer.batches:
            chunk, k = writer._grid_rows(b, j * DT, crossing)
            assert chunk is not None and chunk.j0 + k == j
            seen.add(chunk.j0)
            s = b.offset + v * (j * DT)
            D, off = writer._rail_frame(b, s, j * DT)
            e, local = rows.element_rows(s, *writer._bridge_side(b, s, D))
            np.testing.assert_allclose(chunk.D[k], D, rtol=0, atol=ROW_CHUNK_TOLERANCE)
            np.testing.assert_allclose(chunk.off[k], off, rtol=0, atol=ROW_CHUNK_TOLERANCE)
            np.testing.assert_array_equal(chunk.element[k], e)
            assert np.any(e >= 0) and np.any(off != 0.0)
            if bridge == "modal":
                X1 = np.zeros_like(chunk.X1[k])
                X1[e >= 0] = np.matmul(local[e >= 0], rows.modal[e[e >= 0]])
                np.testing.assert_allclose(chunk.X1[k], X1, rtol=0, atol=ROW_CHUNK_TOLERANCE)
            else:
                np.testing.assert_allclose(chunk.local[k], local, rtol=0,
                                           atol=ROW_CHUNK_TOLERANCE)
    assert len(seen) > 3
    # off the grid (the rate measurement), the pre-run's rigid track: the per-step path
    assert writer._grid_rows(writer.batches[0], 0.25 * DT, crossing)[0] is None
    assert writer._grid_rows(writer.batches[0], 0.0, exudyn_rows.PRE_RUN)[0] is None


def test_exudyn_run_with_row_chunks_equals_the_per_step_rows(monkeypatch):
    sc = _scenario(duration=0.01)
    opt = exudyn_solver.ExudynOptions(dt=DT, bridge="modal", modes=10)
    monkeypatch.setattr(exudyn_rows, "ROW_CHUNK_STEPS", 30)
    chunk_run = solve(sc, "exudyn", options=opt)
    monkeypatch.setattr(exudyn_rows.RowWriter, "_grid_rows", lambda self, b, t, phase: (None, 0))
    step_run = solve(sc, "exudyn", options=opt)
    _assert_runs_agree(step_run, chunk_run, EXUDYN_RUN_TOLERANCE)
