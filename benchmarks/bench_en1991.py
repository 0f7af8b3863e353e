"""The EN 1991-2 dynamic check in seconds: the moving-load path against its targets.

Measured in one run, each also as a ratio to the main job's condensation wall time (the paper's
Table 1 bridge, R = 5000 m, one 27-DOF car at 300 km/h, dt = 1e-4 s, ``solve(..., "condensation")``)
measured first in the same process:

(a) one HSLM-A1 crossing of the Table 1 span at 300 km/h, ``solve(scenario, dt=1e-3)`` (the
    moving-load path, chosen automatically): the first call (the bridge's modes and load tables
    built) and a warm call (median of REPEATS; a check's every crossing).  Targets <= 20 ms and
    <= 1/10 of the main job.  The same crossing by the condensation solver at dt = 1e-3 s for
    reference (``--no-step``: skipped);
(b) the full check of the Table 1 span (R = 5000 m): HSLM-A1..A10, 100-420 km/h in 5 km/h
    steps refined to 1 km/h at the peaks, report included (``run_check`` + ``write_check``).
    Targets <= 10 s and <= 30x the main job;
(c) the same on an eight-span continuous viaduct (8 x 32 m, Table 1 section, straight).
    Target <= 60 s;
(d) accuracy (``--accuracy``): at each train's governing speed of (b) and (c) (its peak deck
    acceleration) every peak the check reads against the condensation solver on the full FE
    bridge at dt = 2e-4 s (``en1991.check.case_summary`` of both).  Target 0.5 %.  Minutes per
    FE run on the viaduct: ``--accuracy-trains`` limits the trains there.

Wall and process CPU times are printed (on a shared host the CPU time is this process's share).

With ``--workers N`` (N > 1) (c) runs once more with N processes over the trains (the check's
default is one process: the cases are milliseconds each).

    python benchmarks/bench_en1991.py [--quick] [--accuracy] [--accuracy-trains 1,4,10]
                                      [--workers 2]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from vbi_exudyn import (  # noqa: E402
    Bridge,
    OutputRequest,
    Scenario,
    SolverOptions,
    default_car3d,
    kmh,
    solve,
    table1_bridge,
    table1_section,
)
from vbi_exudyn.en1991.check import (  # noqa: E402
    En1991Check,
    Layout,
    _Sweeper,
    _trains,
    case_summary,
    check_dt,
    run_check,
    scenario_of,
)
from vbi_exudyn.en1991.report import write_check  # noqa: E402
from vbi_exudyn.library.vehicles import hslm_a  # noqa: E402

#: [s] target of (a), and its ratio to the main job
TARGET_CROSSING, TARGET_CROSSING_RATIO = 0.020, 0.1
#: [s] target of (b) and its ratio; of (c)
TARGET_CHECK, TARGET_CHECK_RATIO, TARGET_VIADUCT = 10.0, 30.0, 60.0
#: [-] target of (d)
TARGET_ACCURACY = 5e-3
#: warm repetitions of (a)
REPEATS = 5
#: [s] the FE reference's step and the crossing's
FE_DT, CROSSING_DT = 2e-4, 1e-3
#: [km/h] line speed of the checks (the sweep reaches 1.2 x = 420 km/h)
LINE_SPEED = 350.0
#: the outputs compared in (d)
READ = ("deck_acc", "phi_dyn", "static_deflection", "deflection", "twist_mm")


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def _line(name, wall, cpu, main, target=None, ratio_target=None):
    parts = [f"{name:58s} wall {wall:8.3f} s  cpu {cpu:8.3f} s  {wall / main:7.3f} x main job"]
    if target is not None:
        parts.append(f"target <= {target:g} s: {'met' if wall <= target else 'MISSED'}")
    if ratio_target is not None:
        parts.append(f"<= {ratio_target:g} x: {'met' if wall <= ratio_target * main else 'MISSED'}")
    print("  ".join(parts), flush=True)


def viaduct() -> Bridge:
    """Eight continuous 32 m spans of the Table 1 section, straight (c)."""
    return Bridge(spans=(32.0,) * 8, section=table1_section(), radius=math.inf)


def accuracy(name: str, result, trains: set[str] | None) -> float:
    """(d) on the check ``result`` of bridge ``name``: one line per train, the worst |rel|."""
    spec = result.spec
    bridge = spec.bridge
    out = OutputRequest(points=Layout.of(bridge).points)
    worst = 0.0
    for tr in _trains(spec):
        if trains is not None and tr.name not in trains:
            continue
        v = max((r for r in result.rows if r["train"] == tr.name),
                key=lambda r: r["deck_acc"])["speed_kmh"]
        mine = _Sweeper(bridge, tr.force, dt=check_dt(bridge, spec.dt),
                        min_speed_kmh=spec.min_speed_kmh,
                        max_speed_kmh=spec.top_speed_kmh).peaks(v)
        sc = scenario_of(bridge, tr.force, v)
        (fe_result, wall, _) = _timed(lambda sc=sc: solve(sc, "condensation",
                                                          options=SolverOptions(dt=FE_DT),
                                                          output=out))
        fe = case_summary(fe_result, sc)
        rel = {k: mine[k] / fe[k] - 1.0 for k in READ}
        worst = max(worst, *(abs(x) for x in rel.values()))
        print(f"  {name:8s} {tr.name:9s} {v:8.3f} km/h  " + "  ".join(
            f"{k} {fe[k]:.4g} ({rel[k]:+.1e})" for k in READ) + f"  [FE {wall:.0f} s]", flush=True)
    return worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="HSLM-A1 only, a coarse grid")
    ap.add_argument("--no-step", action="store_true", help="skip the condensation crossing")
    ap.add_argument("--no-viaduct", action="store_true", help="skip (c)")
    ap.add_argument("--accuracy", action="store_true", help="run (d) (minutes)")
    ap.add_argument("--accuracy-trains", default="1,4,10",
                    help="HSLM-A trains of (d) on the viaduct")
    ap.add_argument("--workers", type=int, default=1,
                    help="also run (c) with this many processes over the trains (>1)")
    ap.add_argument("--out", default="out/bench_en1991")
    args = ap.parse_args(argv)
    main_sc = Scenario(bridge=table1_bridge(radius=5000.0), train=default_car3d(), speed=kmh(300))
    _, m1, _ = _timed(lambda: solve(main_sc, "condensation"))
    _, m2, mc = _timed(lambda: solve(main_sc, "condensation"))
    main_wall = min(m1, m2)
    print(f"main job (condensation, dt 1e-4 s): wall {main_wall:.3f} s (runs {m1:.3f}, "
          f"{m2:.3f} s), cpu {mc:.3f} s", flush=True)

    sc = Scenario(bridge=table1_bridge(), train=hslm_a(1), speed=kmh(300))
    opt = SolverOptions(dt=CROSSING_DT)
    r, w0, c0 = _timed(lambda: solve(sc, options=opt))
    warm = [_timed(lambda: solve(sc, options=opt)) for _ in range(REPEATS)]
    ww = statistics.median(w for _, w, _ in warm)
    wc = statistics.median(c for _, _, c in warm)
    print(f"(a) HSLM-A1, Table 1 span, 300 km/h, dt {CROSSING_DT:g} s, solver "
          f"{r.stats.solver!r} ({r.stats.options['modes']} modes, {r.stats.steps} steps)")
    _line("    first call (modes and load tables built)", w0, c0, main_wall)
    _line(f"    warm call (median of {REPEATS})", ww, wc, main_wall, TARGET_CROSSING,
          TARGET_CROSSING_RATIO)
    if not args.no_step:
        _, ws, cs = _timed(lambda: solve(sc, "condensation", options=opt))
        _line("    the same crossing, condensation (step by step)", ws, cs, main_wall)

    hslm = (1,) if args.quick else tuple(range(1, 11))
    step = 20.0 if args.quick else 5.0
    spec = En1991Check(bridge=table1_bridge(), max_speed_kmh=LINE_SPEED, hslm=hslm, step_kmh=step)
    out = Path(args.out)
    (res, wb, cb) = _timed(lambda: (lambda r: (r, write_check(r, out / "table1"))[0])(
        run_check(spec)))
    print(f"(b) full check, Table 1 span: {len(res.rows)} cases, {res.info['modes']} modes, "
          f"dt {1e3 * res.info['dt_s']:.3f} ms; {res.verdict()}")
    _line("    run_check + write_check", wb, cb, main_wall, TARGET_CHECK, TARGET_CHECK_RATIO)
    results = [("Table 1", res, None)]
    if not args.no_viaduct:
        spec8 = En1991Check(bridge=viaduct(), max_speed_kmh=LINE_SPEED, hslm=hslm, step_kmh=step)
        (res8, w8, c8) = _timed(lambda: (lambda r: (r, write_check(r, out / "viaduct"))[0])(
            run_check(spec8)))
        print(f"(c) full check, 8 x 32 m viaduct: {len(res8.rows)} cases, "
              f"{res8.info['modes']} modes, dt {1e3 * res8.info['dt_s']:.3f} ms; {res8.verdict()}")
        _line("    run_check + write_check", w8, c8, main_wall, TARGET_VIADUCT)
        if args.workers > 1:
            (_, wp, cp) = _timed(lambda: write_check(run_check(spec8, workers=args.workers),
                                                     out / "viaduct_pool"))
            _line(f"    the same, {args.workers} processes over the trains (cpu: this one's)",
                  wp, cp, main_wall, TARGET_VIADUCT)
        results.append(("viaduct", res8, {f"HSLM-A{k}" for k in
                                          map(int, args.accuracy_trains.split(","))}))
    if args.accuracy:
        print(f"(d) the check's peaks against the FE path (condensation, full FE, dt {FE_DT:g} s)"
              f" at each train's governing speed; (relative difference)")
        worst = max(accuracy(name, r, trains) for name, r, trains in results)
        print(f"    worst |relative difference| {worst:.2e}: target <= {TARGET_ACCURACY:g}: "
              f"{'met' if worst <= TARGET_ACCURACY else 'MISSED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
