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

Cases (a) and (b) are each run smooth and excited (German low irregularities,
``Irregularities()``, and hunting of every wheelset, ``Hunting()``, the paper's Secs. 4-5), back to
back in the same process, with the excited / smooth per-step cost printed (target <= 1.3).

What is timed.  ``result.stats.wall_time`` spans the whole ``Solver.run``: assembly of the coupled
model, factorisation, initial state, the time loop and ``build_result`` (pseudo-static response).
To isolate the integration, every row is run twice, with a short and a long duration, and the
rate is the *difference* of steps over the difference of wall times: constant set-up cancels; the
per-step cost of recording and of building the result stays in (it is part of a run).  The line
through both runs, wall = set-up + steps / rate, gives the set-up (everything before the first
step and after the last), printed apart from the integration in every row, and the single-run
figure (set-up included) is printed too.

Usage::

    python benchmarks/bench_condensation.py            # full (about 2-3 minutes on one core)
    python benchmarks/bench_condensation.py --quick    # smoke test, a few seconds
    python benchmarks/bench_condensation.py --threads 4
    python benchmarks/bench_condensation.py --cases a b   # without the dense reference

BLAS threads default to 1 (set before numpy is imported), so figures compare across machines.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

from _common import (
    TRAIN_FRONT_START,
    blas_line,
    excitations,
    main_job,
    pin_threads,
    revision,
    ten_cars,
    thread_line,
    train_bridge,
)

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
#: [s] timed window of case (b) (its front axle from _common.TRAIN_FRONT_START)
TRAIN_DURATION = 1.0
#: [-] dense-reference steps of the short and the long run in case (c)
DENSE_SHORT_STEPS, DENSE_LONG_STEPS = 10, 300
#: [s] per-step wall time above which the dense long run is cut to ``DENSE_SLOW_STEPS`` steps
DENSE_SLOW_STEP, DENSE_SLOW_STEPS = 0.5, 60
#: --quick: durations [s] of (a), (b) and the long dense run [steps]
QUICK_MAIN, QUICK_TRAIN, QUICK_DENSE_STEPS = 0.05, 0.03, 20
#: [-] per-step cost of an excited run at most this times the smooth run's
TARGET_EXCITED_RATIO = 1.3

def _parse() -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--quick", action="store_true", help="shortened durations (smoke test)")
    ap.add_argument("--threads", type=int, default=1,
                    help="BLAS/OpenMP threads (default 1; 0 = leave the environment alone)")
    ap.add_argument("--cases", nargs="+", choices=("a", "b", "c"), default=("a", "b", "c"),
                    help="cases to run (default all; c needs b's figure for its ratio)")
    return ap.parse_args()


def _differential(run_short, run_long):
    """(integration steps/s, short result, long result): rate from the difference of two runs."""
    short = run_short()
    long = run_long()
    d_steps = long.stats.steps - short.stats.steps
    d_time = long.stats.wall_time - short.stats.wall_time
    rate = d_steps / d_time if d_time > 0 else float("inf")
    return rate, short, long


def _setup_time(rate: float, long) -> float:
    """[s] set-up of a run: the intercept of wall = set-up + steps / rate through both runs."""
    return long.stats.wall_time - long.stats.steps / rate


def _smooth_and_excited(title: str, make, long_duration: float, target: float, solve, excite):
    """Rows "smooth" and "excited" of one case, back to back; returns (rates, long results).

    ``make(duration, **excitation)`` builds the scenario; each row prints its integration
    rate, its set-up and the single-run figure, then the excited / smooth per-step cost."""
    rates, results = {}, {}
    for label, exc in (("smooth", {}), ("excited", excite)):
        rate, _, res = _differential(lambda exc=exc: solve(make(SHORT_DURATION, **exc), dt=DT),
                                     lambda exc=exc: solve(make(long_duration, **exc), dt=DT))
        rates[label], results[label] = rate, res
        verdict = f" [target >= {target:,.0f}, {_verdict(rate, target)}]" if label == "smooth" else ""
        print(f"{title} {label:<7} condensation{verdict}: {rate:.0f} steps/s integration "
              f"({res.stats.steps} steps in {res.stats.steps / rate:.3f} s), set-up "
              f"{_setup_time(rate, res):.3f} s; incl. set-up {res.stats.steps_per_second:.0f} "
              f"steps/s (wall {res.stats.wall_time:.3f} s)", flush=True)
    ratio = rates["smooth"] / rates["excited"]
    ok = "met" if ratio <= TARGET_EXCITED_RATIO else "MISSED"
    print(f"{title} excited / smooth per-step cost [target <= {TARGET_EXCITED_RATIO}, {ok}]: "
          f"{ratio:.2f}")
    return rates, results


def _verdict(value: float, target: float) -> str:
    return "met" if value >= target else "MISSED"


def main() -> int:
    args = _parse()
    pin_threads(args.threads)
    import numpy as np
    import scipy

    import vbi_exudyn
    from vbi_exudyn import Scenario, build_bridge, kmh, solve

    print(f"vbi_exudyn from {Path(vbi_exudyn.__file__).parent} (revision {revision()})")
    print(f"python {platform.python_version()}  numpy {np.__version__}  scipy {scipy.__version__}")
    print(f"BLAS: {blas_line(np)}")
    print(thread_line())
    print(f"dt = {DT} s, speed = {SPEED_KMH} km/h{'  [--quick]' if args.quick else ''}")
    print("rate = (steps_long - steps_short) / (wall_long - wall_short): integration only, "
          "set-up cancels; 'incl. set-up' = steps / wall_time of the long run")
    print()
    speed = kmh(SPEED_KMH)
    excite = excitations()

    # ---- (a) main job: one car, one span, whole crossing (smooth and excited)
    whole_a = main_job(speed)
    end_a, bridge_a = whole_a.end_time, whole_a.bridge

    def scen_a(duration: float, **exc) -> Scenario:
        return main_job(speed, duration=duration, **exc)

    solve(scen_a(SHORT_DURATION, **excite), dt=DT)  # warm-up: first-call costs stay out
    if "a" in args.cases:
        dur_a = QUICK_MAIN if args.quick else end_a
        n_B_a = build_bridge(bridge_a).n_dof
        _, res_a = _smooth_and_excited("main-job (1 car, 20 el)", scen_a, dur_a, TARGET_MAIN,
                                       solve, excite)
        print(f"  (a) {'whole crossing' if not args.quick else 'quick'}, T = {dur_a:.4f} s, "
              f"{len(res_a['smooth'].vehicle_dofs)} vehicle + {n_B_a} bridge DOFs")
        print()

    # ---- (b) ten cars on seven continuous curved spans (smooth and excited)
    bridge_b = train_bridge()
    train_b = ten_cars(speed, TRAIN_DURATION).train

    def scen_b(duration: float, **exc) -> Scenario:
        return ten_cars(speed, duration, **exc)

    dur_b = QUICK_TRAIN if args.quick else TRAIN_DURATION
    n_B_b = build_bridge(bridge_b).n_dof
    rate_b = n_V_b = None
    if "b" in args.cases:
        offs = np.asarray(train_b.axle_offsets)
        n_ax = len(offs)
        fronts = TRAIN_FRONT_START + speed * np.linspace(0.0, dur_b, 1001)
        on_deck = [int(np.sum((0.0 <= f + offs) & (f + offs <= bridge_b.length)))
                   for f in fronts]
        rates_b, res_b = _smooth_and_excited("train (10 cars, 7 spans, 140 el)", scen_b, dur_b,
                                             TARGET_TRAIN, solve, excite)
        rate_b, res_b = rates_b["smooth"], res_b["smooth"]
        n_V_b = len(res_b.vehicle_dofs)
        print(f"  (b) t = 0..{dur_b} s, front axle s = "
              f"{TRAIN_FRONT_START:.0f} -> {TRAIN_FRONT_START + speed * dur_b:.0f} m on a "
              f"{bridge_b.length:.0f} m deck (train {train_b.length:.0f} m, axles on the deck "
              f"{min(on_deck)}..{max(on_deck)} of {n_ax}); {n_V_b} vehicle + {n_B_b} bridge "
              f"DOFs, {3 * n_ax} multipliers")
        print()
    if "c" not in args.cases:
        return 0
    if rate_b is None:
        raise SystemExit("bench_condensation: case `c` needs case `b` (its speed-up is "
                         "condensation / dense at (b)'s size): add `--cases b c`")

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
