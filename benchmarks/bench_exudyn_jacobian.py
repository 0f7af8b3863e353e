"""The Exudyn formulation's Jacobian refresh: rate against condensation, Newton work, and outputs.

For the main job (whole crossing) and ten cars on seven spans (0.1 s from s = 190 m, as
``bench_exudyn.py``), both at dt = 1e-4 s, one process, back to back:

* condensation (the rate every ratio is taken against);
* the Exudyn modal bridge (40 modes) with ``ExudynOptions(jacobian_interval=n)`` for each ``n``
  of ``--intervals`` (1 = a fresh Jacobian every step; n > 1: exudyn's modified Newton keeps it,
  refreshed every n steps and whenever its contraction slows, ``ExudynModel.settings``);
* optionally (``--floor``) the same Exudyn system without the package's Python work in the
  step: contact rows frozen (bridge side at the time with the most axles on the deck), no
  post-step (recording) function, a pre-step that only moves the prescribed turntable
  (``_floor``), with exudyn's own timers: what
  exudyn's step costs by itself, at n = 1 and at the largest n.

Every case runs smooth and, with ``--excited``, also with German low irregularities and
hunting; ``--contractivity`` repeats the n > 1 rows for other values of exudyn's
``newton.modifiedNewtonContractivity`` (``exudyn_solver.MODIFIED_NEWTON_CONTRACTIVITY``).

Per row: integration steps per second (Exudyn: ``RunStats.options
["steps_per_second_integration"]``, the crossing's SolveDynamic alone, its user functions
included; condensation: the difference of a SHORT_DURATION run and the full one, the faster
of two each, as bench_condensation.py, so set-up cancels), the ratio to condensation, Newton iterations and
Jacobians per step, and the largest difference to the n = 1 run of the contact forces (raw
and 50 Hz low-passed), bridge histories and car-body accelerations, each relative to its peak.

    python benchmarks/bench_exudyn_jacobian.py                 # both cases, about 5 minutes
    python benchmarks/bench_exudyn_jacobian.py --quick         # smoke test
    python benchmarks/bench_exudyn_jacobian.py --intervals 1 10 20 --floor
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace

from _common import excitations, main_job, pin_threads, ten_cars

#: [s] time step of every case
DT = 1e-4
#: [-] modes of the modal bridge: the 40 these rows were measured with (the default basis is
#: now every mode below 300 Hz: 38 on the main job, ~285 on seven spans)
BENCH_MODES = 40
#: [s] duration of the ten-car case (as bench_exudyn.py)
TRAIN_DURATION = 0.1
#: [-] Jacobian intervals compared by default
INTERVALS = (1, 10, 20, 50)
#: [s] the short condensation run whose difference to the full one gives its integration rate
SHORT_DURATION = 0.01
#: [Hz] low-pass of the contact forces of the filtered comparison (the main job's cross-check)
FORCE_FILTER_HZ = 50.0
#: --quick: durations [s] of the two cases
QUICK_MAIN, QUICK_TRAIN = 0.03, 0.01
#: targets: Exudyn modal at least this fraction of the condensation rate
TARGET_MAIN, TARGET_TRAIN = 1 / 8, 1 / 4



def _cases(quick: bool):
    from vbi_exudyn import kmh

    v = kmh(300.0)
    main, train = main_job(v), ten_cars(v, TRAIN_DURATION)
    if quick:
        main, train = replace(main, duration=QUICK_MAIN), replace(train, duration=QUICK_TRAIN)
    return [("main job", main, TARGET_MAIN), ("ten cars, 7 spans", train, TARGET_TRAIN)]


def _differences(a, b, np) -> str:
    """Largest differences of ``a`` to ``b`` relative to b's peaks."""
    from vbi_exudyn.compare import lowpass

    rel = lambda x, y: float(np.max(np.abs(x - y)) / np.max(np.abs(y)))  # noqa: E731
    cf = rel(a.contact_forces, b.contact_forces)
    cf50 = (rel(lowpass(a.contact_forces, a.t, FORCE_FILTER_HZ),
                lowpass(b.contact_forces, b.t, FORCE_FILTER_HZ)) if len(a.t) > 30 else float("nan"))
    br = max(rel(a.bridge[q], b.bridge[q]) for q in b.bridge)
    cb = rel(np.nan_to_num(a.carbody_acceleration), np.nan_to_num(b.carbody_acceleration))
    return f"forces {cf:.1e} (50 Hz {cf50:.1e}), bridge {br:.1e}, car body {cb:.1e}"


def _newton_counts(model) -> tuple[float, float]:
    """(Newton iterations, Jacobians) per step of the last SolveDynamic."""
    solver = model.system.mbs.sys.get("dynamicSolver")
    it = solver.it
    steps = max(int(it.currentStepIndex), 1)
    return it.newtonStepsCount / steps, it.newtonJacobiCount / steps


def _floor(scenario, interval: int, np):
    """Integration rate of the Exudyn system without the package's Python work in the step: the
    contact rows frozen, no post-step (recording) function, and a pre-step that only moves the
    trajectory frame's prescribed turntable (one SetObjectParameter; without it the prescribed
    motion stops and the solve fails) and signals a Jacobian every ``interval`` steps as the
    model's pre-step does.  Wheel side and offsets stay at t = 0; the bridge side
    of every row is the one at the time of the window with the most axles on the deck (at
    t = 0 the main job's car is still before the deck: rows without bridge columns would time
    a system with the bridge decoupled).  Returns (steps/s, Newton iterations per step,
    exudyn's timer shares)."""
    from vbi_exudyn.solvers.base import OutputRequest
    from vbi_exudyn.solvers.exudyn_solver import ExudynModel, ExudynOptions

    model = ExudynModel(scenario, ExudynOptions(dt=DT, bridge="modal", modes=BENCH_MODES,
                                                jacobian_interval=interval), OutputRequest())
    from vbi_exudyn.solvers.exudyn_rows import crossing

    model.relax()  # the pre-run with its pre-step (rows of the rigid track), then frozen
    writer, system = model.writer, model.system
    writer.write(0.0, crossing(interval))
    v, rows = writer.track.arc_rate, writer.rows
    times = np.linspace(0.0, scenario.end_time, 101)
    on_deck = [sum(int(np.sum(rows.locate(b.offset + v * t)[0] >= 0)) for b in writer.batches)
               for t in times]
    t_rows = float(times[int(np.argmax(on_deck))])
    for b in writer.batches:
        s = b.offset + v * t_rows
        D, _ = writer._rail_frame(b, s)
        e, local = rows.element_rows(s, *writer._bridge_side(b, s, D))
        for k, conn in enumerate(b.connectors):
            if e[k] >= 0:
                system.mbs.SetObjectParameter(conn, "scalingMarker1", local[k] @ rows.modal[e[k]])
    mbs, sd, exu = system.mbs, system.mbs.systemData, system.exu
    acc = np.array(sd.GetODE2Coordinates_tt())
    sd.SetSystemState(sd.GetSystemState(), configuration=exu.ConfigurationType.Initial)
    sd.SetODE2Coordinates_tt(acc, configuration=exu.ConfigurationType.Initial)
    drive, offset, shift = system.turntable_drive, system.turntable_offset, system.t_shift

    calls = [0]

    def turntable_only(mbs_, t):
        mbs_.SetObjectParameter(drive, "offset", offset(t - shift))
        calls[0] += 1
        if calls[0] % interval == 0:  # the model's refresh rule (RowWriter.pre_step_function)
            mbs_.solverSignalJacobianUpdate = True
        return True

    mbs.SetPreStepUserFunction(turntable_only)
    n_steps = int(round(scenario.end_time / DT))
    ss = model.settings(dt=DT, t0=0.0, t1=n_steps * DT, initial_acc=False,
                        jacobian_interval=interval)
    ss.show.computationTime = True
    wall = time.perf_counter()
    mbs.SolveDynamic(ss)
    wall = time.perf_counter() - wall
    return n_steps / wall, _newton_counts(model)[0], _timer_shares(model)


def _timed_settings(settings):
    """``ExudynModel.settings`` with exudyn's timers switched on."""
    def timed(**kwargs):
        ss = settings(**kwargs)
        ss.show.computationTime = True
        return ss
    return timed


def _timer_shares(model) -> str:
    """Exudyn's timers of the last SolveDynamic as shares of its total (main items)."""
    timer = model.system.mbs.sys["dynamicSolver"].timer
    names = ("factorization", "totalJacobian", "ODE2RHS", "AERHS", "reactionForces",
             "newtonIncrement", "python", "overhead")
    total = max(timer.total, 1e-12)
    return ", ".join(f"{n} {100 * getattr(timer, n) / total:.0f} %" for n in names
                     if hasattr(timer, n))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--quick", action="store_true", help="short windows (smoke test)")
    ap.add_argument("--intervals", type=int, nargs="+", default=list(INTERVALS))
    ap.add_argument("--floor", action="store_true", help="also the no-user-function floor")
    ap.add_argument("--cases", nargs="+", choices=("main", "ten"), default=("main", "ten"))
    ap.add_argument("--excited", action="store_true",
                    help="also the excited runs (irregularities + hunting)")
    ap.add_argument("--contractivity", type=float, nargs="+", default=None,
                    help="modified-Newton contractivities of the n > 1 rows (default: the "
                         "module's MODIFIED_NEWTON_CONTRACTIVITY)")
    args = ap.parse_args()
    pin_threads(1)  # before numpy is imported
    import numpy as np

    from vbi_exudyn import SolverOptions, solve
    from vbi_exudyn.solvers import exudyn_solver
    from vbi_exudyn.solvers.base import OutputRequest
    from vbi_exudyn.solvers.exudyn_solver import ExudynModel, ExudynOptions

    intervals = sorted(set(args.intervals) | {1})
    contractivities = args.contractivity or [exudyn_solver.MODIFIED_NEWTON_CONTRACTIVITY]
    excite = excitations()
    kinds = ("smooth", "excited") if args.excited else ("smooth",)
    for key, (title, sc0, target) in zip(("main", "ten"), _cases(args.quick), strict=True):
        if key not in args.cases:
            continue
        for kind in kinds:
            sc = sc0 if kind == "smooth" else replace(sc0, **excite)
            print(f"\n{title}, {kind}: {sc.end_time:.3f} s, dt = {DT:g} s, Exudyn modal bridge "
                  "(40 modes)")
            solve(replace(sc, duration=10 * DT), "condensation")  # warm-up
            runs = [min((solve(d_sc, "condensation", options=SolverOptions(dt=DT))
                         for _ in range(2)), key=lambda r: r.stats.wall_time)
                    for d_sc in (replace(sc, duration=min(SHORT_DURATION, sc.end_time / 3)), sc)]
            rate_c = ((runs[1].stats.steps - runs[0].stats.steps)
                      / (runs[1].stats.wall_time - runs[0].stats.wall_time))
            print(f"  {'condensation':<30s} {rate_c:8.0f} steps/s", flush=True)
            ref = None
            rows = [(1, None)] + [(n, c) for n in intervals if n > 1 for c in contractivities]
            for n, c in rows:
                if c is not None:
                    exudyn_solver.MODIFIED_NEWTON_CONTRACTIVITY = c
                model = ExudynModel(sc, ExudynOptions(dt=DT, bridge="modal", modes=BENCH_MODES,
                                                      jacobian_interval=n), OutputRequest())
                model.settings = _timed_settings(model.settings)
                r = model.run()
                rate = r.stats.options["steps_per_second_integration"]
                its, jacs = _newton_counts(model)
                diff = "" if ref is None else _differences(r, ref, np)
                ref = ref or r
                verdict = "met" if rate >= target * rate_c else "missed"
                name = f"exudyn modal, jac {n}" + ("" if c is None else f", contr {c:g}")
                print(f"  {name:<30s} {rate:8.0f} steps/s  1/{rate_c / rate:5.1f} (target "
                      f"1/{1 / target:.0f}: {verdict}); Newton {its:.2f} it, {jacs:.3f} "
                      f"Jacobians per step  {diff}\n{'':32s}exudyn timers: "
                      f"{_timer_shares(model)}", flush=True)
            for n in ((1, max(intervals)) if args.floor else ()):
                rate, its, shares = _floor(sc, n, np)
                print(f"  {'floor, jac ' + str(n):<30s} {rate:8.0f} steps/s  "
                      f"1/{rate_c / rate:5.1f}; Newton {its:.2f} it per step; exudyn timers: "
                      f"{shares}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
