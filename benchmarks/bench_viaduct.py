"""Cost per step and peak memory of a long viaduct under a long train, with fitted growth exponents.

The viaduct benchmark: a continuous viaduct of 32 m spans (Table 1 section, ``table1_section()``,
``ELEMENTS_PER_SPAN`` elements per span, R = 7000 m, horizontal pier springs 1e8 N/m) under Zhai
cars (``Train.uniform(default_car3d(), n)``) at 350 km/h, dt = 1e-4 s, every axle on the deck at
every timed step (the train centred on the viaduct; the script checks it).  Two axes:

spans
    4, 8, 16, 32, 64 spans with 16 cars.  16 cars are 401 m long: 4 spans (128 m) hold 4 cars
    and 8 spans (256 m) hold 9, so those two rows run the most cars that fit (the row says how
    many).  The growth in spans is fitted over the 16-car rows (16, 32, 64 spans) and, with the
    short rows in, jointly with the car axis (below).
cars
    1, 4, 8, 16 cars on 32 spans (1,024 m).

Formulations (``FORMULATIONS``): the condensation solver with its full-FE bridge (rigid contact,
and elastic: ``HertzContact()``, the "condensation hertz" rows, ``ELASTIC``) and with its
modal bridge, and Exudyn with its modal bridge, both modal bridges at ``MODES_PER_SPAN`` modes
per span (the density the seven-span
cross-validation cases need, ``vbi_exudyn.validation.cross.MULTISPAN_MODES`` = 120 on 7 spans;
a fixed count would hide the growth with the length), each smooth and excited (German low
irregularities, ``Irregularities()``, and hunting of every wheelset, ``Hunting()``).  The Exudyn
rows stop at ``EXUDYN_MAX_SPANS`` = 16 spans by default and run their car axis on 16 spans (a
32-span Exudyn row takes about ten minutes; ``--exudyn-max-spans 64`` runs the whole axes).  A row a
solver refuses (today the condensation solver keeps S_B^-1 dense and refuses bridges above
8,000 DOFs) prints the refusal as its result.

What is timed.  Each row runs in its own process (``--row``), which first solves a one-span,
one-car warm-up (untimed: the process's first-call costs), then the row twice: a short window of
``SHORT_STEPS`` and a long one sized from it to take about ``TARGET_LOOP`` seconds of time loop
(at least ``MIN_EXTRA_STEPS`` more steps, at most ``MAX_TRAVEL`` of travel: tens of steps on the
slow rows, a few hundred on the fast ones; the machine is shared), or the whole ``MAX_TRAVEL``
if the short window predicts at most ``LONG_WINDOW_BUDGET`` for it.  It reports both runs'
wall times, time-loop times (``RunStats.integration_time``, the loop alone, measured by the
solver) and process CPU times, and its peak resident memory (``ru_maxrss``).  The per-step time
is the difference of the two loop times over the difference of steps (the loop's constant part
cancels, as the set-up does in bench_condensation.py's two runs); the set-up is the intercept of
``wall = set-up + steps x per-step`` through the long run (model building, factorisation or
modal analysis, initial state, Exudyn's pre-run, building the Result).  The same difference of
the loop's CPU times (``RunStats.integration_cpu_time``, "cpu": what this process computed,
steadier on a loaded host; nan where the solver does not time it, Exudyn) and of the runs' wall
times ("wall", bench_condensation.py's figure) are printed beside it: the wall difference, and
a difference of whole-run CPU times, drown in the set-up's jitter (10 s of 15-25 s set-ups at
32 spans on the loaded host) where the loop timers do not.  Where a solver does not time its
loop, the wall difference is the figure.

Memory.  The peak resident set of the row's process, and that less the peak of a process that
only imports the same modules (``baseline``, printed first): what the row's model and run
needed.

Growth exponents.  ``p`` of ``per_step ~ n^p`` is the slope of a least-squares line in log-log
over the rows of one axis with the same train (spans: 16, 32, 64 spans with 16 cars; cars: 1-16
cars on 32 spans), for the loop and the CPU figure, and of the memory above the baseline on the
span axis; ``joint`` fits ``log loop_per_step = c + p log(spans) + q log(cars)`` over every row
of both axes, the short viaducts with their fewer cars included.

Usage::

    python benchmarks/bench_viaduct.py                 # full: about 15 minutes on one core
    python benchmarks/bench_viaduct.py --quick         # smoke test, < 60 s
    python benchmarks/bench_viaduct.py --only condensation --smooth
    python benchmarks/bench_viaduct.py --axis spans --spans 4 8 16

BLAS/OpenMP threads are pinned to 1 before numpy is imported (as the other benchmarks).  The
machine may be shared: compare rows of one run, and read its load average (printed).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from _common import REPO, THREAD_VARS, pin_threads, revision

#: [m] span of the viaduct (32 m continuous spans)
SPAN = 32.0
#: [-] elements per span (Bridge's default; 3,777 bridge DOFs at 32 spans, 7,553 at 64)
ELEMENTS_PER_SPAN = 20
#: [m] plan radius
RADIUS = 7000.0
#: [N/m] horizontal pier springs (paper Sec. 5, as models/multispan.py)
PIER_STIFFNESS = 1e8
#: [km/h] train speed
SPEED_KMH = 350.0
#: [s] time step (the paper's)
DT = 1e-4
#: [-] spans of the span axis and cars on it (fewer where they do not fit: module docstring)
SPAN_COUNTS, SPAN_AXIS_CARS = (4, 8, 16, 32, 64), 16
#: [-] cars of the car axis and spans under them
CAR_COUNTS, CAR_AXIS_SPANS = (1, 4, 8, 16), 32
#: [-] steps of the short window of a row
SHORT_STEPS = 10
#: [s] CPU time the long window's loop should take (sized from the short run's time per step)
TARGET_LOOP = 1.0
#: [s] the long window runs its most steps (``MAX_TRAVEL``) when the short run's time per step
#: predicts at most this for them: that time carries the first block's one-time work (the pair
#: polynomials of every wheelset, the first profile chunk), ~10x the per-step at 32 spans / 16
#: cars, so sizing by ``TARGET_LOOP`` gave 130-240-step windows of ~1 ms steps (noise of the
#: shared host over a tenth of a second) where 514 steps take half a second
LONG_WINDOW_BUDGET = 5.0
#: [-] fewest steps the long window adds to the short one ("a few tens of steps")
MIN_EXTRA_STEPS = 40
#: [m] most travel of the long window: sets its most steps (514 at 350 km/h) and so the cars
#: that fit on the short viaducts
MAX_TRAVEL = 5.0
#: [m] clearance between the end axles and the abutments over the timed window
DECK_MARGIN = 1.0
#: [-] spans and steps of the warm-up solve each row's process runs first, untimed (the same
#: formulation and excitation with one car): the process's one-time costs (first calls, lazy
#: imports) made the short window's CPU time exceed the long one's without it
WARM_UP_SPANS, WARM_UP_STEPS = 1, 2
#: [-] Exudyn modal bridge: modes per span (120 on 7 spans, the cross-validation's converged
#: multi-span basis, vbi_exudyn.validation.cross.MULTISPAN_MODES)
MODES_PER_SPAN = 120 / 7
#: the reference row (the target: the 32-span, 16-car per-step time at most 15x the main
#: job's, in the same run): ``table1_bridge(radius=MAIN_JOB_RADIUS)`` (one 30 m span, 20
#: elements), one car at MAIN_JOB_SPEED_KMH, condensation, centred on the span; radius [m],
#: speed [km/h], and the largest-viaduct row it is compared with (spans, cars)
MAIN_JOB_RADIUS, MAIN_JOB_SPEED_KMH, MAIN_JOB_COMPARED = 5000.0, 300.0, (32, 16)
#: [-] longest viaduct of the Exudyn rows by default, and the spans under its car axis: its
#: modal bridge at 16 spans (274 modes) and 16 cars took 142 ms per step and 79 s of set-up
#: (modal analysis, pre-run), a three-minute row on the loaded host; 32 spans would take ~10
#: minutes a row.  ``--exudyn-max-spans 64`` runs the whole axes
EXUDYN_MAX_SPANS = 16
#: the formulation of the reference row
REFERENCE = "condensation"
#: formulation label -> (solver name, its options beyond dt)
FORMULATIONS = {"condensation": ("condensation", {}),
                "condensation hertz": ("condensation", {}),
                "condensation modal": ("condensation", {"bridge": "modal"}),
                "exudyn modal": ("exudyn", {"bridge": "modal"})}
#: the formulations run with elastic contact (``HertzContact()``), and the rigid one each is
#: compared with (the ratio of their per-step times is printed at the end)
ELASTIC = {"condensation hertz": "condensation"}
#: --quick: the axes (span counts with their cars, car counts on their spans), the windows
QUICK_SPAN_COUNTS, QUICK_SPAN_AXIS_CARS = (1, 2), 1
QUICK_CAR_COUNTS, QUICK_CAR_AXIS_SPANS = (1, 2), 2
QUICK_SHORT_STEPS, QUICK_TARGET_LOOP, QUICK_MIN_EXTRA, QUICK_MAX_TRAVEL = 5, 0.05, 100, 2.0
#: [s] --quick: ``LONG_WINDOW_BUDGET``
QUICK_LONG_WINDOW_BUDGET = 0.05
#: [s] --quick: Exudyn's damped pre-run to the initial equilibrium, shortened from its default
#: 10 s (a smoke test of the script, not of the equilibrium; it is set-up, not timed per step)
QUICK_RELAXATION_TIME = 1.0


@dataclass(frozen=True, kw_only=True)
class Row:
    """One row: a formulation on one viaduct and train, smooth or excited, and its windows."""

    label: str  #: formulation (FORMULATIONS)
    spans: int  #: [-]
    cars: int  #: [-]
    excited: bool  #: irregularities + hunting
    short: int  #: [-] steps of the short window
    target: float  #: [s] CPU time the long window's loop should take
    min_extra: int  #: [-] fewest steps the long window adds to the short one
    max_steps: int  #: [-] most steps of the long window (its travel on the deck)
    budget: float = LONG_WINDOW_BUDGET  #: [s] most steps when predicted within this
    elements: int = ELEMENTS_PER_SPAN  #: [-] per span
    relaxation_time: float | None = None  #: [s] Exudyn's pre-run (None: its default)
    main_job: bool = False  #: the main job's bridge, one car and speed instead (the reference)

    @property
    def key(self) -> tuple:
        return (self.label, self.spans, self.cars, self.excited, self.main_job)


def _scenario(spans: int, cars: int, elements: int, steps: int, *, excited: bool,
              main_job: bool = False, elastic: bool = False):
    """The viaduct under the train, centred, for ``steps`` steps (checked: all axles on); with
    ``main_job`` the main job's bridge, car and speed instead (MAIN_JOB_*), the car centred;
    with ``elastic`` Hertz contact (``HertzContact()``) instead of rigid."""
    from vbi_exudyn import (
        Bridge,
        HertzContact,
        Hunting,
        Irregularities,
        Scenario,
        Supports,
        Train,
        default_car3d,
        kmh,
        table1_bridge,
        table1_section,
    )

    if main_job:
        bridge, speed = table1_bridge(radius=MAIN_JOB_RADIUS), kmh(MAIN_JOB_SPEED_KMH)
    else:
        bridge = Bridge(spans=(SPAN,) * spans, section=table1_section(), radius=RADIUS,
                        elements_per_span=elements,
                        supports=Supports(pier_horizontal_stiffness=PIER_STIFFNESS))
        speed = kmh(SPEED_KMH)
    train = Train.uniform(default_car3d(), cars)
    travel = speed * steps * DT
    front = 0.5 * (bridge.length + train.length - travel)
    first, last = front + min(train.axle_offsets), front + max(train.axle_offsets) + travel
    if first < DECK_MARGIN or last > bridge.length - DECK_MARGIN:
        raise ValueError(f"{cars} cars ({train.length:.0f} m) do not stay on {spans} x {SPAN:g} m "
                         f"over {steps} steps (axles s = {first:.1f}..{last:.1f} m): fewer cars "
                         f"(cars_that_fit) or more spans")
    exc = {"irregularities": Irregularities(), "hunting": Hunting()} if excited else {}
    return Scenario(bridge=bridge, train=train, speed=speed, front_start=front,
                    duration=steps * DT, contact=HertzContact() if elastic else "rigid", **exc)


def max_steps(travel: float) -> int:
    """[-] steps of ``travel`` [m] at the benchmark's speed."""
    return int(travel / (SPEED_KMH / 3.6) / DT)


def cars_that_fit(spans: int, cars: int, travel: float) -> int:
    """The most cars up to ``cars`` that stay on ``spans`` spans over ``travel`` [m]."""
    from vbi_exudyn import Train, default_car3d

    length = spans * SPAN - 2 * DECK_MARGIN - travel
    while cars > 1 and Train.uniform(default_car3d(), cars).length > length:
        cars -= 1
    return cars


def _options(row: Row):
    from vbi_exudyn import SolverOptions

    name, extra = FORMULATIONS[row.label]
    if name == "exudyn":
        from vbi_exudyn.solvers.exudyn_solver import ExudynOptions

        if row.relaxation_time is not None:
            extra = {**extra, "relaxation_time": row.relaxation_time}
        return name, ExudynOptions(dt=DT, modes=int(round(MODES_PER_SPAN * row.spans)), **extra)
    if extra.get("bridge") == "modal":  # the same basis as the Exudyn modal rows
        extra = {**extra, "modes": int(round(MODES_PER_SPAN * row.spans))}
    return name, SolverOptions(dt=DT, **extra)


def _peak_rss() -> float:
    """[B] peak resident set of this process (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024.0


def _imports(label: str) -> None:
    os.environ.setdefault("EXUDYN_SUPPRESS_UI_WINDOW_OPEN", "1")
    sys.path.insert(0, str(REPO))
    import vbi_exudyn.solvers.condensation  # noqa: F401  (what every row loads)

    if FORMULATIONS[label][0] == "exudyn":
        import exudyn

        import vbi_exudyn.solvers.exudyn_solver  # noqa: F401  (registers "exudyn")

        exudyn.config.printToConsole = False  # per-body inertia notes would bury the rows


def _run(row: Row, steps: int) -> dict:
    """One solve of ``steps`` steps: steps, wall [s], and the time loop's wall and CPU time [s]
    (None where the solver does not time them)."""
    from vbi_exudyn import solve

    name, opt = _options(row)
    sc = _scenario(row.spans, row.cars, row.elements, steps, excited=row.excited,
                   main_job=row.main_job, elastic=row.label in ELASTIC)
    st = solve(sc, name, options=opt).stats
    known = lambda x: x if math.isfinite(x) else None  # noqa: E731
    return {"steps": st.steps, "wall": st.wall_time, "loop": known(st.integration_time),
            "loop_cpu": known(getattr(st, "integration_cpu_time", math.nan))}


def run_row(row: Row) -> dict:
    """Solve the row's short window, size the long one from it and solve that, in this
    process; a dict of what they took, or of the refusal (a solver's ValueError or
    MemoryError before any step: its message)."""
    _imports(row.label)
    from vbi_exudyn import build_bridge

    sc = _scenario(row.spans, row.cars, row.elements, row.short, excited=row.excited,
                   main_job=row.main_job, elastic=row.label in ELASTIC)
    out = {"row": asdict(row), "runs": [], "bridge_dofs": build_bridge(sc.bridge).n_dof,
           "axles": len(sc.train.axle_offsets)}
    try:
        # one-time costs of the process (first calls, lazy imports) stay out of both windows
        _run(replace(row, spans=WARM_UP_SPANS, cars=1), WARM_UP_STEPS)
        short = _run(row, row.short)
        out["runs"].append(short)
        per_step = (short["loop"] if short["loop"] is not None else short["wall"]) / short["steps"]
        long = (row.max_steps if per_step * row.max_steps <= row.budget else
                int(min(max(row.short + row.min_extra, row.target / max(per_step, 1e-9)),
                        row.max_steps)))
        out["runs"].append(_run(row, long))
    except (ValueError, MemoryError) as err:
        out["refused"] = f"{type(err).__name__}: " + " ".join(str(err).split())
    out["peak_rss"] = _peak_rss()
    return out


def baseline(label: str) -> float:
    """[B] peak resident set of a process that imports what a row of ``label`` imports."""
    _imports(label)
    return _peak_rss()


@dataclass(frozen=True)
class Timing:
    """What one row measured."""

    per_step: float  #: [s] loop-time difference / step difference (wall if no loop timer)
    per_step_cpu: float  #: [s] loop CPU-time difference / step difference (nan: not timed)
    per_step_wall: float  #: [s] wall-time difference / step difference
    setup: float  #: [s] long run's wall - its steps x per_step
    steps: tuple[int, int]  #: [-] of the short and the long window
    peak_rss: float  #: [B]
    bridge_dofs: int  #: [-]
    axles: int  #: [-]
    wall: float  #: [s] the row's process, start to end


def timing(record: dict, wall: float) -> Timing | str:
    """The row's Timing, or its refusal message."""
    if "refused" in record:
        return record["refused"]
    short, long = record["runs"]
    d_steps = long["steps"] - short["steps"]
    per_wall = (long["wall"] - short["wall"]) / d_steps
    def diff(key):
        if long[key] is None or short[key] is None:
            return math.nan
        return (long[key] - short[key]) / d_steps

    per_step = diff("loop") if long["loop"] is not None else per_wall
    return Timing(per_step=per_step, per_step_cpu=diff("loop_cpu"),
                  per_step_wall=per_wall, setup=long["wall"] - long["steps"] * per_step,
                  steps=(short["steps"], long["steps"]), peak_rss=record["peak_rss"],
                  bridge_dofs=record["bridge_dofs"], axles=record["axles"], wall=wall)


def _child(args: list[str]) -> dict:
    env = {**os.environ, **{v: "1" for v in THREAD_VARS}, "EXUDYN_SUPPRESS_UI_WINDOW_OPEN": "1"}
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), *args],
                          capture_output=True, text=True, env=env, cwd=REPO)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        return {"refused": f"process failed (exit {proc.returncode}): " + " | ".join(tail)}
    return json.loads(lines[-1])


def measure(row: Row) -> Timing | str:
    """Run ``row`` in its own process (peak memory of that process alone)."""
    t0 = time.perf_counter()
    record = _child(["--row", json.dumps(asdict(row))])
    return timing(record, time.perf_counter() - t0)


def fit(xs: list[list[float]], y: list[float], unknowns: int = 1) -> list[float]:
    """Exponents ``b`` of ``y = c prod_k x_k^b_k`` by least squares in log-log (``xs``: one
    list of ``unknowns`` values per point); nan where there are no more points than unknowns or
    a value is not positive (a window too short for the noise)."""
    import numpy as np

    k = len(xs[0]) if xs else unknowns
    if len(y) <= k or min(y) <= 0.0:
        return [math.nan] * k
    A = np.column_stack([np.ones(len(y)), np.log(np.asarray(xs, float))])
    coef, *_ = np.linalg.lstsq(A, np.log(np.asarray(y, float)), rcond=None)
    return [float(c) for c in coef[1:]]


def _mb(b: float) -> str:
    return f"{b / 2**20:,.0f}"


def _parse(argv) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--quick", action="store_true", help="two short axes, few steps (< 60 s)")
    ap.add_argument("--only", nargs="+", choices=tuple(FORMULATIONS), default=tuple(FORMULATIONS))
    ap.add_argument("--smooth", action="store_true", help="smooth rows only")
    ap.add_argument("--axis", choices=("spans", "cars", "both"), default="both")
    ap.add_argument("--spans", nargs="+", type=int, default=None, help="span axis counts")
    ap.add_argument("--cars", nargs="+", type=int, default=None, help="car axis counts")
    ap.add_argument("--elements", type=int, default=ELEMENTS_PER_SPAN, help="elements per span")
    ap.add_argument("--exudyn-max-spans", type=int, default=EXUDYN_MAX_SPANS,
                    help="longest viaduct of the Exudyn rows, and the spans of its car axis "
                         f"(default {EXUDYN_MAX_SPANS}: a 32-span row takes ~10 minutes)")
    ap.add_argument("--row", help=argparse.SUPPRESS)  # a child: one row as JSON
    ap.add_argument("--baseline", help=argparse.SUPPRESS)  # a child: the imports' peak memory
    return ap.parse_args(argv)


def _axes(args, label: str) -> dict[str, list[tuple[int, int]]]:
    """(spans, cars) of each axis of ``label``, the span axis' cars cut to what fits; Exudyn's
    viaducts cut to ``--exudyn-max-spans`` (its car axis on that many spans)."""
    q = args.quick
    span_counts = args.spans or (QUICK_SPAN_COUNTS if q else SPAN_COUNTS)
    car_counts = args.cars or (QUICK_CAR_COUNTS if q else CAR_COUNTS)
    span_cars, car_spans = ((QUICK_SPAN_AXIS_CARS, QUICK_CAR_AXIS_SPANS) if q
                            else (SPAN_AXIS_CARS, CAR_AXIS_SPANS))
    if FORMULATIONS[label][0] == "exudyn":
        span_counts = [n for n in span_counts if n <= args.exudyn_max_spans]
        car_spans = min(car_spans, args.exudyn_max_spans)
    travel = QUICK_MAX_TRAVEL if q else MAX_TRAVEL
    axes = {"spans": [(s, cars_that_fit(s, span_cars, travel)) for s in span_counts],
            "cars": [(car_spans, c) for c in car_counts]}
    for s, c in axes["cars"]:
        if cars_that_fit(s, c, travel) < c:
            raise SystemExit(f"bench_viaduct: {c} cars do not fit on {s} spans: fewer --cars")
    return {a: p for a, p in axes.items() if args.axis in (a, "both")}


def _exponent_line(label: str, kind: str, axes: dict, rows: dict, base: float) -> str:
    """One line of exponents of a formulation and kind: per axis (rows of the most cars on
    the span axis), memory above the baseline on the span axis, and the joint fit."""
    def measured(points):
        return [(s, c, rows[s, c]) for s, c in points if isinstance(rows.get((s, c)), Timing)]

    def both(pts, xs, unknowns=1):
        loop = fit(xs, [t.per_step for *_, t in pts], unknowns)
        cpu = fit(xs, [t.per_step_cpu for *_, t in pts], unknowns)
        return loop, cpu

    parts = []
    if "spans" in axes:
        most = max(c for _, c in axes["spans"])
        pts = measured([(s, c) for s, c in axes["spans"] if c == most])
        (p,), (pw,) = both(pts, [[s] for s, *_ in pts])
        (m,) = fit([[s] for s, *_ in pts], [t.peak_rss - base for *_, t in pts])
        parts.append(f"spans p = {p:.2f} loop / {pw:.2f} cpu (n = "
                     f"{', '.join(str(s) for s, *_ in pts)}, {most} cars), memory p = {m:.2f}")
    if "cars" in axes:
        pts = measured(axes["cars"])
        (q,), (qw,) = both(pts, [[c] for _, c, _ in pts])
        parts.append(f"cars p = {q:.2f} loop / {qw:.2f} cpu (n = "
                     f"{', '.join(str(c) for _, c, _ in pts)})")
    if len(axes) == 2:
        pts = measured(sorted(set(axes["spans"]) | set(axes["cars"])))
        (ps, pc), _ = both(pts, [[s, c] for s, c, _ in pts], 2)
        parts.append(f"joint loop p_spans = {ps:.2f}, p_cars = {pc:.2f} ({len(pts)} rows)")
    return f"  exponent {label:<13} {kind:<7} " + "; ".join(parts)


def _main_job_steps() -> int:
    """[-] most steps of the main job's car centred on its span with every axle on it."""
    from vbi_exudyn import Train, default_car3d, table1_bridge

    room = (table1_bridge(radius=MAIN_JOB_RADIUS).length - 2 * DECK_MARGIN
            - Train.uniform(default_car3d(), 1).length)
    return int(room / (MAIN_JOB_SPEED_KMH / 3.6) / DT)


def _row_line(row: Row, table: dict, base: float) -> str:
    """Measure ``row`` (once: a row on both axes is measured on the first) and its line."""
    where = (f"main job (1 x 30 m, 1 car, {MAIN_JOB_SPEED_KMH:g} km/h)" if row.main_job
             else f"{row.spans:>3} spans {row.cars:>2} cars")
    head = f"  {where} {row.label:<13} {'excited' if row.excited else 'smooth':<7}"
    if row.key in table:
        return f"{head} (the row above)"
    table[row.key] = tm = measure(row)
    if isinstance(tm, str):
        return f"{head} refused: {tm}"
    return (f"{head} {1e3 * tm.per_step:7.2f} loop {1e3 * tm.per_step_cpu:7.2f} cpu "
            f"{1e3 * tm.per_step_wall:7.2f} wall ms/step ({1 / tm.per_step:6.0f} steps/s), "
            f"set-up {tm.setup:6.2f} s, {tm.steps[0]}+{tm.steps[1]} steps, peak "
            f"{_mb(tm.peak_rss):>5} MB ({_mb(tm.peak_rss - base):>5} above), {tm.bridge_dofs} "
            f"bridge DOFs, {tm.axles} axles, row {tm.wall:5.1f} s")


def main(argv: list[str] | None = None) -> int:
    args = _parse(sys.argv[1:] if argv is None else argv)
    pin_threads(1)  # BLAS / OpenMP threads before numpy is imported
    if args.row:
        print(json.dumps(run_row(Row(**json.loads(args.row)))))
        return 0
    if args.baseline:
        print(json.dumps({"peak_rss": baseline(args.baseline)}))
        return 0
    sys.path.insert(0, str(REPO))

    t_start = time.perf_counter()
    q = args.quick
    windows = dict(short=QUICK_SHORT_STEPS if q else SHORT_STEPS,
                   target=QUICK_TARGET_LOOP if q else TARGET_LOOP,
                   budget=QUICK_LONG_WINDOW_BUDGET if q else LONG_WINDOW_BUDGET,
                   min_extra=QUICK_MIN_EXTRA if q else MIN_EXTRA_STEPS,
                   max_steps=max_steps(QUICK_MAX_TRAVEL if q else MAX_TRAVEL),
                   relaxation_time=QUICK_RELAXATION_TIME if q else None)
    kinds = (False,) if args.smooth else (False, True)
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"bench_viaduct: revision {revision()}, {SPAN:g} m spans, {args.elements} el/span, "
          f"R = {RADIUS:g} m, piers {PIER_STIFFNESS:g} N/m, {SPEED_KMH:g} km/h, dt = {DT:g} s, "
          f"short window {windows['short']} steps, long window for ~{windows['target']:g} s "
          f"(at most {windows['max_steps']} steps), {os.cpu_count()} CPUs, load average {load}"
          f"{'  [--quick]' if q else ''}")
    print("ms/step: loop = (loop_long - loop_short) / (steps_long - steps_short) from the "
          "solver's time-loop timer, cpu = the same from its CPU timer (nan: not timed), wall = "
          "from the runs' wall times; set-up = wall_long - steps_long x loop; memory = peak RSS "
          "of the row's process (above the imports-only baseline)")
    base = {label: _child(["--baseline", label]).get("peak_rss", math.nan) for label in args.only}
    print("baseline peak RSS (imports only): "
          + ", ".join(f"{label} {_mb(b)} MB" for label, b in base.items()))

    table: dict[tuple, Timing | str] = {}
    reference = {}
    if REFERENCE in args.only:
        for excited in kinds:
            row = Row(label=REFERENCE, spans=1, cars=1, excited=excited, main_job=True,
                      **{**windows, "max_steps": _main_job_steps()})
            print(_row_line(row, table, base[REFERENCE]), flush=True)
            reference[excited] = table[row.key]
    for label in args.only:  # one formulation after the other, the cheaper first
        for axis, points in _axes(args, label).items():
            print(f"\n{label}, {axis} axis: "
                  + ", ".join(f"{s} spans/{c} cars" for s, c in points))
            for s, c in points:
                for excited in kinds:
                    row = Row(label=label, spans=s, cars=c, excited=excited,
                              elements=args.elements, **windows)
                    print(_row_line(row, table, base[label]), flush=True)

    print("\ngrowth exponents p of ms/step ~ n^p and of the memory above the baseline "
          "(least squares in log-log; nan: too few rows or a refused one):")
    for label in args.only:
        for excited in kinds:
            rows = {(k[1], k[2]): v for k, v in table.items()
                    if k[0] == label and k[3] == excited and not k[4]}
            print(_exponent_line(label, "excited" if excited else "smooth", _axes(args, label),
                                 rows, base[label]))
    s, c = MAIN_JOB_COMPARED
    for label in args.only:
        for excited, ref in reference.items():
            tm = table.get((label, s, c, excited, False))
            if isinstance(ref, Timing) and isinstance(tm, Timing):
                print(f"  {s} spans / {c} cars {label} {'excited' if excited else 'smooth'} per "
                      f"step / the main job's (condensation): {tm.per_step / ref.per_step:.1f}x "
                      f"loop, {tm.per_step_cpu / ref.per_step_cpu:.1f}x cpu")
    for label, rigid in ELASTIC.items():
        for excited in kinds:
            tm, ref = (table.get((lb, s, c, excited, False)) for lb in (label, rigid))
            if isinstance(ref, Timing) and isinstance(tm, Timing):
                print(f"  {s} spans / {c} cars {label} {'excited' if excited else 'smooth'}: "
                      f"{1 / tm.per_step:.0f} steps/s against {rigid}'s (rigid contact) "
                      f"{1 / ref.per_step:.0f}, per step {tm.per_step / ref.per_step:.2f}x loop, "
                      f"{tm.per_step_cpu / ref.per_step_cpu:.2f}x cpu")
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"\ntotal {time.perf_counter() - t_start:.0f} s, load average {load}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
