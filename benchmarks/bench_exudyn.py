"""Steps per second of the Exudyn formulation (full-FE and modal bridge) against condensation.

"exudyn modal jac" is the modal bridge with ``ExudynOptions(jacobian_interval=JACOBIAN_INTERVAL)``
(modified Newton on a Jacobian up to 9 steps old; outputs within 1e-5 of the default's).

Two cases (targets from issue 3, printed next to each figure), each run by every formulation in
the same process, one after the other, with the ratio to the condensation solver:

(a) main job: ``table1_bridge(radius=5000.0)`` (one 30 m span, 20 elements), one
    ``default_car3d()`` at 300 km/h, dt = 1e-4 s, the whole crossing (0.605 s, 6050 steps).
    Target >= 2,000 steps/s.
(b) ten ``default_car3d()`` (``Train.uniform(car, 10)``) on the 7 x 30 m continuous curved
    bridge (R = 5000 m, 20 elements per span, pier springs 1e8 N/m), dt = 1e-4 s, front axle
    starting at s = 190 m (as bench_condensation.py), TRAIN_DURATION of it.
    Target >= 300 steps/s.

What is timed.  ``result.stats.wall_time`` spans the whole ``Solver.run``.  For Exudyn that is
model building, the modal analysis (modal bridge), the damped 10 s pre-run to the initial
equilibrium (1000 steps of 1e-2 s), the main integration with its pre-step (contact rows) and
post-step (recording) user functions, and building the Result.  Every case is run twice, a short
(SHORT_DURATION) and a long run, and the rate is the difference of steps over the difference of
wall times: constant set-up (the pre-run included) cancels, per-step work stays in.  A first
short run before them is discarded (warm-up): on case (b) the first call's one-time costs made
the condensation figure 29,067 steps/s instead of ~1,000.  The
single-run figure (set-up included) is printed too.

Usage::

    python benchmarks/bench_exudyn.py            # full (about 3-5 minutes on one core)
    python benchmarks/bench_exudyn.py --quick    # smoke test
    python benchmarks/bench_exudyn.py --only condensation "exudyn fe"
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

#: the checkout this script lives in (benchmarked instead of another installed copy)
REPO = Path(__file__).resolve().parents[1]

#: [steps/s] issue 3 targets: main job, ten cars on seven spans
TARGET_MAIN, TARGET_TRAIN = 2_000.0, 300.0
#: [s] time step of every case (the paper's, the same for both formulations)
DT = 1e-4
#: [km/h] train speed
SPEED_KMH = 300.0
#: [s] short run whose wall time is subtracted (its set-up cancels)
SHORT_DURATION = 0.01
#: [s] timed window of case (b), and the front axle position at its start [m]
TRAIN_DURATION, TRAIN_FRONT_START = 0.1, 190.0
#: --quick: durations [s] of (a) and (b)
QUICK_MAIN, QUICK_TRAIN = 0.05, 0.02
#: steps between Jacobian refreshes of the "jac" variants (ExudynOptions.jacobian_interval;
#: the default refreshes every step, as issue 3 asks)
JACOBIAN_INTERVAL = 10
#: formulations: condensation, Exudyn with the full-FE or modal bridge, and the modal bridge
#: with the Jacobian refreshed every JACOBIAN_INTERVAL steps
FORMULATIONS = ("condensation", "exudyn fe", "exudyn modal", "exudyn modal jac")
#: case (b) runs without the full-FE Exudyn bridge unless ``--only`` asks for it: 7 x 20
#: elements as 140 ObjectGenericODE2 make it the slowest path by far (minutes for 0.05 s)
TRAIN_DEFAULT = ("condensation", "exudyn modal", "exudyn modal jac")


def _options(label: str):
    from vbi_exudyn import SolverOptions
    from vbi_exudyn.solvers.exudyn_solver import ExudynOptions

    if label == "condensation":
        return "condensation", SolverOptions(dt=DT)
    words = label.split()
    interval = JACOBIAN_INTERVAL if words[-1] == "jac" else 1
    return "exudyn", ExudynOptions(dt=DT, bridge=words[1], jacobian_interval=interval)


def _cases(quick: bool):
    from vbi_exudyn import (
        Bridge,
        Scenario,
        Supports,
        Train,
        default_car3d,
        kmh,
        table1_bridge,
        table1_section,
    )

    car, v = default_car3d(), kmh(SPEED_KMH)
    main = Scenario(bridge=table1_bridge(radius=5000.0), train=car, speed=v)
    train_bridge = Bridge(spans=(30.0,) * 7, section=table1_section(), radius=5000.0,
                          elements_per_span=20,
                          supports=Supports(pier_horizontal_stiffness=1e8))
    train = Scenario(bridge=train_bridge, train=Train.uniform(car, 10), speed=v,
                     front_start=TRAIN_FRONT_START, duration=TRAIN_DURATION)
    from dataclasses import replace

    if quick:
        main = replace(main, duration=QUICK_MAIN)
        train = replace(train, duration=QUICK_TRAIN)
    return [("(a) main job", main, TARGET_MAIN), ("(b) 10 cars, 7 spans", train, TARGET_TRAIN)]


def _rate(scenario, label: str) -> tuple[float, float, int]:
    """(differential steps/s, single-run steps/s, steps) of one formulation on one scenario."""
    from dataclasses import replace

    from vbi_exudyn import solve

    name, opt = _options(label)
    short_sc = replace(scenario, duration=SHORT_DURATION)
    solve(short_sc, name, options=opt)  # warm-up: first-call costs (imports, caches) stay out
    short = solve(short_sc, name, options=opt)
    long = solve(scenario, name, options=opt)
    dn = long.stats.steps - short.stats.steps
    dw = long.stats.wall_time - short.stats.wall_time
    return dn / dw, long.stats.steps / long.stats.wall_time, long.stats.steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--quick", action="store_true", help="shortened durations (smoke test)")
    ap.add_argument("--only", nargs="+", choices=FORMULATIONS, default=None,
                    help="formulations to run (default: all on (a), TRAIN_DEFAULT on (b))")
    args = ap.parse_args()
    os.environ.setdefault("EXUDYN_SUPPRESS_UI_WINDOW_OPEN", "1")
    sys.path.insert(0, str(REPO))
    import vbi_exudyn
    import vbi_exudyn.solvers.exudyn_solver  # noqa: F401  (registers "exudyn")

    print(f"vbi_exudyn from {Path(vbi_exudyn.__file__).parent}, dt = {DT:g} s, "
          f"{SPEED_KMH:g} km/h, {os.cpu_count()} CPUs")
    for k, (title, sc, target) in enumerate(_cases(args.quick)):
        labels = args.only or (FORMULATIONS if k == 0 else TRAIN_DEFAULT)
        print(f"\n{title}: {sc.end_time:.3f} s ({int(round(sc.end_time / DT))} steps), "
              f"target >= {target:,.0f} steps/s")
        ref = None
        for label in labels:
            t0 = time.perf_counter()
            rate, single, steps = _rate(sc, label)
            ratio = "" if ref is None else f"   1/{ref / rate:.1f} of condensation"
            if label == "condensation":
                ref = rate
            print(f"  {label:<17} {rate:9.0f} steps/s (single run with set-up {single:8.0f}), "
                  f"{steps} steps, {time.perf_counter() - t0:6.1f} s wall{ratio}", flush=True)


if __name__ == "__main__":
    main()
