"""Smoke test of benchmarks/bench_time_to_solution.py: it runs, prints one row per dt for both
cases, and the finer step converges.  Never a timing (the machine is shared)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

#: the benchmark under test
SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_time_to_solution.py"
#: [s] generous limit of the --quick run (a few seconds on a quiet host)
TIMEOUT = 300
#: [-] largest peak error the --quick run's dt = 2e-4 may show against its 5e-5 reference:
#: measured 0.003 % smooth, 0.006 % excited; 0.1 % is the accuracy the benchmark
#: is about, so a regression of the solver's convergence shows here
FINE_DT_MAX_ERROR = 1e-3
ROW = re.compile(r"^\s*(\d\.\de-\d\d)\s+(\d+)((?:\s+\d+\.\d+%){9})", re.MULTILINE)


def test_quick_run_prints_both_cases_and_converges():
    env = {**os.environ, "EXUDYN_SUPPRESS_UI_WINDOW_OPEN": "1"}
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quick"], capture_output=True,
                          text=True, timeout=TIMEOUT, env=env, cwd=SCRIPT.parents[1])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout
    for case in ("smooth", "excited"):
        assert re.search(rf"^{case} \(", out, re.MULTILINE), out
        assert re.search(rf"^{case}: 0\.1 % on every peak", out, re.MULTILINE) or re.search(
            rf"^{case}: no dt reaches 0\.1 %", out, re.MULTILINE), out
    rows = ROW.findall(out)
    assert len(rows) == 4, out  # two dts, two cases
    for dt, _, cells in rows:
        worst = float(cells.split()[-1].rstrip("%")) / 100
        if float(dt) == 2e-4:
            assert worst <= FINE_DT_MAX_ERROR, (dt, cells)
