"""Steps per second of the condensation solver, and its speed-up over the literal dense Eq. (23).

Three cases (targets from the performance issue, printed next to each figure):

(a) main job: ``table1_bridge(radius=5000.0)`` (one 30 m span, 20 elements), one
    ``default_car3d()`` at 300 km/h, dt = 1e-4 s, the whole crossing.  Target >= 20,000 steps/s.
(b) ten ``default_car3d()`` (``Train.uniform(car, 10)``, 249 m) on a 7 x 30 m continuous curved
    bridge (R = 5000 m, 20 elements per span, pier springs 1e8 N/m), dt = 1e-4 s, 1.0 s with the
    front axle starting at s = 190 m (the deck is as fully loaded as this train can load it).
    Target >= 3,000 steps/s.
(c) the literal dense reference (solver "dense") on case (b)'s system for a few hundred steps
    (fewer if one step takes longer than ``DENSE_SLOW_STEP``), and condensation / dense at that
    size.  Target >= 30x.

What is timed.  ``result.stats.wall_time`` spans the whole ``Solver.run``: assembly of the coupled
model, factorisation, initial state, the time loop and ``build_result`` (pseudo-static response).
To isolate the integration, every case is run twice, with a short and a long duration, and the
rate is the *difference* of steps over the difference of wall times: constant set-up cancels; the
per-step cost of recording and of building the result stays in (it is part of a run).  Both the
differential (integration) figure and the single-run figure (set-up included) are printed.

Usage::

    python benchmarks/bench_condensation.py            # full (about 2-3 minutes on one core)
    python benchmarks/bench_condensation.py --quick    # smoke test, a few seconds
    python benchmarks/bench_condensation.py --threads 4

BLAS threads default to 1 (set before numpy is imported), so figures compare across machines.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

#: the checkout this script lives in; benchmarked instead of whatever ``vbi_exudyn`` the
#: environment's (editable) install points at
REPO = Path(__file__).resolve().parents[1]

#: [steps/s] target of case (a), main job (performance issue)
TARGET_MAIN = 20_000.0
#: [steps/s] target of case (b), ten cars on seven spans
TARGET_TRAIN = 3_000.0
#: [-] target speed-up condensation / dense at the size of case (b)
TARGET_RATIO = 30.0

#: [s] time step of every case (the paper's 0.0001 s)
DT = 1e-4
#: [km/h] train speed of every case
SPEED_KMH = 300.0
#: [s] short run whose wall time is subtracted (the set-up it contains cancels)
SHORT_DURATION = 0.01
#: [s] timed window of case (b), and the front axle position at its start [m]
TRAIN_DURATION, TRAIN_FRONT_START = 1.0, 190.0
#: [-] dense-reference steps of the short and the long run in case (c)
DENSE_SHORT_STEPS, DENSE_LONG_STEPS = 10, 300
#: [s] per-step wall time above which the dense long run is cut to ``DENSE_SLOW_STEPS`` steps
DENSE_SLOW_STEP, DENSE_SLOW_STEPS = 0.5, 60
#: --quick: durations [s] of (a), (b) and the long dense run [steps]
QUICK_MAIN, QUICK_TRAIN, QUICK_DENSE_STEPS = 0.05, 0.03, 20

_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _parse() -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--quick", action="store_true", help="shortened durations (smoke test)")
    ap.add_argument("--threads", type=int, default=1,
                    help="BLAS/OpenMP threads (default 1; 0 = leave the environment alone)")
    return ap.parse_args()


def _blas_line(np) -> str:
    """One line naming the BLAS numpy was built against."""
    try:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        config = blas.get("openblas configuration", "")
        return f"{blas.get('name')} {blas.get('version')} | {config}"
    except Exception as exc:  # older numpy: no dict mode
        return f"unavailable ({exc})"


def _revision() -> str:
    """Commit of the checkout, "+dirty" if ``vbi_exudyn/`` differs from it (read-only git)."""
    git = ["git", "--no-optional-locks", "-C", str(REPO)]
    try:
        head = subprocess.run([*git, "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True, timeout=10).stdout.strip()
        dirty = subprocess.run([*git, "diff", "--quiet", "HEAD", "--", "vbi_exudyn"],
                               capture_output=True, timeout=10).returncode != 0
        return head + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _differential(run_short, run_long):
    """(integration steps/s, long result): rate from the difference of two runs."""
    short = run_short()
    long = run_long()
    d_steps = long.stats.steps - short.stats.steps
    d_time = long.stats.wall_time - short.stats.wall_time
    rate = d_steps / d_time if d_time > 0 else float("inf")
    return rate, short, long


def _verdict(value: float, target: float) -> str:
    return "met" if value >= target else "MISSED"


def main() -> int:
    args = _parse()
    if args.threads > 0:
        for var in _THREAD_VARS:
            os.environ[var] = str(args.threads)

    sys.path.insert(0, str(REPO))
    import numpy as np
    import scipy

    import vbi_exudyn
    from vbi_exudyn import (
        Bridge,
        Scenario,
        Supports,
        Train,
        build_bridge,
        default_car3d,
        kmh,
        solve,
        table1_bridge,
        table1_section,
    )

    print(f"vbi_exudyn from {Path(vbi_exudyn.__file__).parent} (revision {_revision()})")
    print(f"python {platform.python_version()}  numpy {np.__version__}  scipy {scipy.__version__}")
    print(f"BLAS: {_blas_line(np)}")
    threads = {v: os.environ.get(v, "unset") for v in _THREAD_VARS}
    print("threads: " + "  ".join(f"{k}={v}" for k, v in threads.items()))
    print(f"dt = {DT} s, speed = {SPEED_KMH} km/h{'  [--quick]' if args.quick else ''}")
    print("rate = (steps_long - steps_short) / (wall_long - wall_short): integration only, "
          "set-up cancels; 'incl. set-up' = steps / wall_time of the long run")
    print()
    speed = kmh(SPEED_KMH)
    car = default_car3d()

    # ---- (a) main job: one car, one span, whole crossing
    bridge_a = table1_bridge(radius=5000.0)
    sc_a = Scenario(bridge=bridge_a, train=Train.uniform(car, 1), speed=speed)
    long_a = sc_a if not args.quick else Scenario(bridge=bridge_a, train=sc_a.train, speed=speed,
                                                   duration=QUICK_MAIN)
    short_a = Scenario(bridge=bridge_a, train=sc_a.train, speed=speed, duration=SHORT_DURATION)
    rate_a, _, res_a = _differential(lambda: solve(short_a, dt=DT), lambda: solve(long_a, dt=DT))
    n_B_a = build_bridge(bridge_a).n_dof
    print(f"  (a) {res_a.stats.steps} steps ({'whole crossing' if not args.quick else 'quick'}, "
          f"T = {long_a.end_time:.4f} s), {len(res_a.vehicle_dofs)} vehicle + {n_B_a} bridge "
          f"DOFs; incl. set-up {res_a.stats.steps_per_second:.0f} steps/s "
          f"(wall {res_a.stats.wall_time:.3f} s)")
    print(f"main-job (1 car, 20 el) condensation [target >= {TARGET_MAIN:,.0f}, "
          f"{_verdict(rate_a, TARGET_MAIN)}]: {rate_a:.0f} steps/s")
    print()

    # ---- (b) ten cars on seven continuous curved spans
    bridge_b = Bridge(spans=(30.0,) * 7, section=table1_section(), radius=5000.0,
                      elements_per_span=20, supports=Supports(pier_horizontal_stiffness=1e8))
    train_b = Train.uniform(car, 10)

    def scen_b(duration: float) -> Scenario:
        return Scenario(bridge=bridge_b, train=train_b, speed=speed,
                        front_start=TRAIN_FRONT_START, duration=duration)

    dur_b = QUICK_TRAIN if args.quick else TRAIN_DURATION
    rate_b, _, res_b = _differential(lambda: solve(scen_b(SHORT_DURATION), dt=DT),
                                     lambda: solve(scen_b(dur_b), dt=DT))
    n_B_b = build_bridge(bridge_b).n_dof
    n_V_b = len(res_b.vehicle_dofs)
    n_ax = res_b.contact_forces.shape[1]
    offs = np.asarray(train_b.axle_offsets)
    fronts = TRAIN_FRONT_START + speed * np.linspace(0.0, dur_b, 1001)
    on_deck = [int(np.sum((0.0 <= f + offs) & (f + offs <= bridge_b.length))) for f in fronts]
    print(f"  (b) {res_b.stats.steps} steps, t = 0..{dur_b} s, front axle s = "
          f"{TRAIN_FRONT_START:.0f} -> {TRAIN_FRONT_START + speed * dur_b:.0f} m on a "
          f"{bridge_b.length:.0f} m deck (train {train_b.length:.0f} m, axles on the deck "
          f"{min(on_deck)}..{max(on_deck)} of {n_ax}); {n_V_b} vehicle + {n_B_b} bridge DOFs, "
          f"{3 * n_ax} multipliers; incl. set-up {res_b.stats.steps_per_second:.0f} steps/s "
          f"(wall {res_b.stats.wall_time:.2f} s)")
    print(f"train (10 cars, 7 spans, 140 el) condensation [target >= {TARGET_TRAIN:,.0f}, "
          f"{_verdict(rate_b, TARGET_TRAIN)}]: {rate_b:.0f} steps/s")
    print()

    # ---- (c) literal dense reference at the size of (b)
    probe = solve(scen_b(DENSE_SHORT_STEPS * DT), solver="dense", dt=DT)
    n_long = QUICK_DENSE_STEPS if args.quick else DENSE_LONG_STEPS
    if probe.stats.wall_time / probe.stats.steps > DENSE_SLOW_STEP and not args.quick:
        n_long = DENSE_SLOW_STEPS
    t0 = time.perf_counter()
    long_c = solve(scen_b(n_long * DT), solver="dense", dt=DT)
    d_steps = long_c.stats.steps - probe.stats.steps
    d_time = long_c.stats.wall_time - probe.stats.wall_time
    rate_c = d_steps / d_time if d_time > 0 else float("inf")
    print(f"  (c) dense: {probe.stats.steps} and {long_c.stats.steps} steps "
          f"(wall {probe.stats.wall_time:.2f} s and {long_c.stats.wall_time:.2f} s; "
          f"{1.0 / rate_c:.3f} s per step); n = {n_V_b + n_B_b} DOFs; "
          f"measured, not extrapolated ({time.perf_counter() - t0:.0f} s)")
    print(f"  (c) extrapolated: case (b)'s {res_b.stats.steps} steps would take "
          f"{res_b.stats.steps / rate_c:.0f} s with the dense reference")
    print(f"train size (n = {n_V_b + n_B_b}) dense reference: {rate_c:.1f} steps/s")
    ratio = rate_b / rate_c
    print(f"speed-up condensation/dense at size (b) [target >= {TARGET_RATIO:.0f}x, "
          f"{_verdict(ratio, TARGET_RATIO)}]: {ratio:.0f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
