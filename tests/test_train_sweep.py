"""One train's sweep of speeds (solvers/train_sweep.py) and the check's twist on it.

* the sweep filters only the loaded modes and recovers each row over the modes it reads: every
  output equal to the full basis's one crossing (``MovingLoadModel.crossing``) on the same
  samples, to the single-precision round-off of the dynamic part; on straight track it does
  filter fewer modes than the basis (the pruning is not vacuous);
* the bound of the combination rows (the deck twist) holds at every row, and the check's
  twist from the rows its bound keeps (``largest_sampled_peak``) is the maximum over every row,
  with rows left out;
* ``largest_sampled_peak`` is the maximum over every row also where a row's sampled peak lies
  above its largest sample (VERTEX_DROP of the drop to a neighbour);
* ``run_check`` with a process pool over the trains gives the in-process rows.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vbi_exudyn import Bridge, table1_section
from vbi_exudyn.en1991.check import (
    VERTEX_DROP,
    En1991Check,
    _Sweeper,
    check_dt,
    largest_sampled_peak,
    run_check,
    sampled_peaks,
    scenario_of,
)
from vbi_exudyn.library.vehicles import hslm_a
from vbi_exudyn.solvers.base import step_count
from vbi_exudyn.solvers.moving_load import _axles

#: [-] the sweep against the full basis: the pruned terms are <= 1e-8 of their rows'
#: (train_sweep.FORCE_ROUND_OFF, ROW_ROUND_OFF) and the dynamic part is summed in single
#: precision (6e-8): measured 2e-7 of each output's peak
PRUNED = 2e-6
#: [-] an output row at round-off (a support) is compared with this fraction of the largest
FLOOR = 1e-6
#: [-] the twist from the rows the bound keeps against the maximum over every row: the same
#: rows' values, summed in another order
SAME = 1e-12
#: [km/h] the crossing compared
SPEED_KMH = 250.0


@pytest.fixture(scope="module")
def sweeper():
    """HSLM-A1 over three straight continuous spans (lateral and axial modes unloaded)."""
    bridge = Bridge(spans=(20.0, 25.0, 20.0), section=table1_section(), radius=math.inf,
                    elements_per_span=8)
    dt = check_dt(bridge, None)
    return _Sweeper(bridge, hslm_a(1), dt=dt, min_speed_kmh=SPEED_KMH, max_speed_kmh=300.0)


def _crossing_args(sw, speed_kmh):
    sc = scenario_of(sw.bridge, sw.train, speed_kmh)
    rate = sc.speed * sc.deck_arc_ratio
    stride = sw._stride(sc)
    g = sc.g
    return sc, dict(speed=sc.speed, arc_rate=rate, cant=sc.cant_angle,
                    track_radius=sc.track_radius, g_load=g, g_static=g, stride=stride,
                    steps=step_count(sc.end_time * rate, stride * sw.delta))


def test_the_sweep_is_the_full_basis_to_round_off(sweeper):
    sw = sweeper
    sc, args = _crossing_args(sw, SPEED_KMH)
    assert args["stride"] == 1  # the sweep's rows are the crossing's samples
    mine = sw.sweep.crossing(**args)
    ax = _axles(sc)
    full = sw.model.crossing(axle_mass=ax.mass, axle_offset=ax.offset, speed=sc.speed,
                             arc_rate=args["arc_rate"], front_start=sc.front_start,
                             cant=sc.cant_angle, track_radius=sc.track_radius, g_load=sc.g,
                             g_static=sc.g, h=sw.delta / args["arc_rate"], steps=args["steps"])
    assert len(sw.sweep.loaded) < sw.model.n_modes  # straight: modes left unloaded
    for name in ("displacement", "acceleration", "pseudo_static"):
        a, b = getattr(mine, name), getattr(full, name)
        scale = np.maximum(np.abs(b).max(axis=0), FLOOR * np.abs(b).max())
        assert (np.abs(a - b) / scale).max() <= PRUNED, name
    f, ref = mine.modal_force, full.modal_force  # the unloaded modes' round-off forces: 0
    assert np.abs(f - ref).max() <= PRUNED * np.abs(ref).max()


def test_the_twist_from_the_rows_its_bound_keeps_is_the_largest_of_all(sweeper):
    sw = sweeper
    _, args = _crossing_args(sw, SPEED_KMH)
    x = sw.sweep.modal(**args)
    n_c = sw.sweep.combinations.shape[0]
    every = x.combination(np.arange(n_c))
    bound, steps = x.combination_bound(), x.combination_step_bound(args["stride"])
    assert np.all(np.abs(every).max(axis=0) <= bound * (1 + SAME))
    assert np.all(np.abs(np.diff(every, axis=0)).max(axis=0) <= steps * (1 + SAME))
    evaluated = []

    def rows_of(idx):
        evaluated.extend(idx)
        return x.combination(idx)

    ours = largest_sampled_peak(bound, rows_of, steps)
    assert ours == pytest.approx(sampled_peaks(np.abs(every)).max(), rel=SAME)
    assert len(evaluated) < n_c  # rows were left out
    # and the check's layout reads the same twist from the torsions (case_peaks)
    torsion = x.displacement(np.arange(len(sw.layout.midspans), len(sw.layout.outputs.displacement)))
    ref = sampled_peaks(np.abs(sw.layout.twist_matrix @ torsion.T).T).max()
    assert ours == pytest.approx(ref, rel=PRUNED)


def test_the_largest_sampled_peak_where_the_parabola_rises_above_the_samples():
    t = np.arange(40) * 0.1
    rng = np.random.default_rng(3)
    centres = rng.uniform(1.0, 3.0, size=30)
    heights = rng.uniform(0.5, 1.0, size=30)
    y = heights * np.exp(-(((t[:, None] - centres) / 0.3) ** 2))  # peaks between samples
    bound = np.abs(y).max(axis=0)
    peaks = sampled_peaks(np.abs(y))
    steps = np.abs(np.diff(y, axis=0)).max(axis=0)
    assert np.any(peaks > bound)  # the vertex above the largest sample: the margin is needed
    assert np.all(peaks <= bound + VERTEX_DROP * np.minimum(bound, steps))
    for step_bound in (None, steps):
        ours = largest_sampled_peak(bound, lambda idx: y[:, idx], step_bound, first=2)
        assert ours == peaks.max()


def test_a_pool_over_the_trains_gives_the_rows_of_one_process():
    bridge = Bridge(spans=(20.0,), section=table1_section(), radius=math.inf,
                    elements_per_span=8)
    spec = En1991Check(bridge=bridge, hslm=(1, 2), min_speed_kmh=250.0,
                       max_speed_kmh=290.0 / 1.2, step_kmh=10.0, refine_kmh=5.0)
    here, pool = run_check(spec), run_check(spec, workers=2)
    assert [(r["train"], r["speed_kmh"]) for r in here.rows] == [
        (r["train"], r["speed_kmh"]) for r in pool.rows]
    assert all(a == b for a, b in zip(here.rows, pool.rows, strict=True))
