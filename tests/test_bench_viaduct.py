"""Smoke tests of benchmarks/bench_viaduct.py: its --quick run prints every row and
the exponent lines, a refused row is printed as its result, and the fits and the geometry are
right.  Only the output's shape is checked, never a timing (the machine is shared).
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

#: the benchmark under test
SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_viaduct.py"
#: [s] generous limit of the --quick run (it takes ~20 s on the shared 2-core machine)
TIMEOUT = 300
#: [-] exponents fitted from exact power laws agree to round-off
EXACT = 1e-9

sys.path.insert(0, str(SCRIPT.parent))
import bench_viaduct as bv  # noqa: E402


def test_quick_prints_every_row_and_the_exponents():
    pytest.importorskip("exudyn")
    env = {**os.environ, "EXUDYN_SUPPRESS_UI_WINDOW_OPEN": "1"}
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quick"], capture_output=True,
                          text=True, timeout=TIMEOUT, env=env, cwd=SCRIPT.parents[1])
    out = proc.stdout
    assert proc.returncode == 0, out + proc.stderr
    assert re.search(r"^baseline peak RSS \(imports only\): condensation \d+ MB, condensation "
                     r"hertz \d+ MB, condensation modal \d+ MB, exudyn modal \d+ MB$", out,
                     re.MULTILINE), out
    points = ({(s, bv.QUICK_SPAN_AXIS_CARS) for s in bv.QUICK_SPAN_COUNTS}
              | {(bv.QUICK_CAR_AXIS_SPANS, c) for c in bv.QUICK_CAR_COUNTS})
    for s, c in points:
        for label in bv.FORMULATIONS:
            for kind in ("smooth", "excited"):
                pattern = (rf"^\s+{s} spans\s+{c} cars {re.escape(label)}\s+{kind}\s+-?[\d.]+ "
                           rf"loop .* ms/step .* peak .* MB")
                assert re.search(pattern, out, re.MULTILINE), (s, c, label, kind, out)
    assert " refused: " not in out, out
    for label in bv.FORMULATIONS:
        for kind in ("smooth", "excited"):
            line = re.search(rf"^\s+exponent {re.escape(label)}\s+{kind}\s+(.*)$", out,
                             re.MULTILINE)
            assert line, (label, kind, out)
            assert re.search(r"spans p = \S+ loop .* memory p = \S+; cars p = \S+ loop .*; "
                             r"joint loop p_spans = \S+, p_cars = \S+ \(3 rows\)", line[1]), line[1]


def test_a_refused_row_prints_its_refusal(monkeypatch, capsys):
    """A solver's ValueError before any step (today: the condensation solver's dense-S_B^-1
    DOF limit) is the row's result, and its exponents are nan, not a crash."""
    message = "`bridge` has 11553 DOFs: the condensation solver keeps S_B^-1 dense"

    def refuse(row, steps):
        raise ValueError(message)

    monkeypatch.setattr(bv, "_imports", lambda label: None)
    monkeypatch.setattr(bv, "_run", refuse)
    row = bv.Row(label="condensation", spans=2, cars=1, excited=False, short=5, target=0.01,
                 min_extra=5, max_steps=50)
    record = bv.run_row(row)
    assert bv.timing(record, 0.0) == "ValueError: " + message
    # the driver prints it as the row's result and fits nothing through it
    monkeypatch.setattr(bv, "_child", lambda args: {"peak_rss": 1e8})
    monkeypatch.setattr(bv, "measure", lambda r: bv.timing(bv.run_row(r), 0.0))
    bv.main(["--quick", "--only", "condensation", "--smooth"])
    out = capsys.readouterr().out
    assert re.search(r"^\s+2 spans\s+1 cars condensation\s+smooth\s+refused: ValueError: "
                     + re.escape(message) + "$", out, re.MULTILINE), out
    assert "spans p = nan loop" in out and "joint loop p_spans = nan" in out, out


def test_fit_recovers_exact_power_laws():
    (p,) = bv.fit([[1], [2], [4], [8]], [3.0 * n**1.5 for n in (1, 2, 4, 8)])
    assert abs(p - 1.5) < EXACT
    pts = [(4, 4), (8, 10), (16, 16), (32, 16), (32, 1), (32, 8)]
    ps, pc = bv.fit([list(x) for x in pts], [2e-3 * s**1.2 * c**0.7 for s, c in pts])
    assert abs(ps - 1.2) < EXACT and abs(pc - 0.7) < EXACT
    assert all(math.isnan(x) for x in bv.fit([[1]], [1.0]))  # one point, one unknown
    assert all(math.isnan(x) for x in bv.fit([[1], [2]], [1.0, -1.0]))  # not positive


def test_the_span_axis_runs_the_most_cars_that_fit():
    """16 cars (401 m) on 16 spans and more; 4 and 8 spans hold fewer (module docstring), and
    the scenario puts every axle on the deck for the longest window."""
    from vbi_exudyn import Train, default_car3d

    car = default_car3d()
    for spans in bv.SPAN_COUNTS:
        n = bv.cars_that_fit(spans, bv.SPAN_AXIS_CARS, bv.MAX_TRAVEL)
        room = spans * bv.SPAN - 2 * bv.DECK_MARGIN - bv.MAX_TRAVEL
        assert Train.uniform(car, n).length <= room
        assert n == bv.SPAN_AXIS_CARS or Train.uniform(car, n + 1).length > room
        bv._scenario(spans, n, bv.ELEMENTS_PER_SPAN, bv.max_steps(bv.MAX_TRAVEL), excited=False)
    assert [bv.cars_that_fit(s, 16, bv.MAX_TRAVEL) for s in (4, 8, 16)] == [4, 9, 16]
    with pytest.raises(ValueError, match="do not stay on 4 x 32 m"):
        bv._scenario(4, 16, bv.ELEMENTS_PER_SPAN, 10, excited=False)
