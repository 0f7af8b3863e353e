"""``vbi-exudyn en1991 BRIDGE_FILE --max-speed 350``: the EN 1991-2 dynamic check as a command.

A bridge file is a Python script that defines BRIDGE (a ``vbi_exudyn.Bridge``), as a scenario
file defines SCENARIO.  Writes the table (check_table.csv, .parquet) and en1991_report.html
into ``--out`` and prints the checks and one verdict line.  Exit status as every command: 0
every check passed, 1 a check failed, 2 bad input (the bridge file, a train file, an option).
"""

from __future__ import annotations

import sys
from pathlib import Path

#: exit status of a failed check
EXIT_FAILED = 1


def add_command(sub, formatter, *, run_script, usage_error) -> None:
    """Add the ``en1991`` sub-command to ``sub`` (argparse sub-parsers); ``run_script`` and
    ``usage_error`` are the command line's script loader and user-error type."""
    p = sub.add_parser("en1991", help="the EN 1991-2 dynamic check of a bridge file (HSLM-A1..A10 "
                       "and train files): table, HTML report, verdict", formatter_class=formatter,
                       description=__doc__.split("\n\n")[0])
    p.add_argument("bridge", help="Python file defining BRIDGE (a vbi_exudyn.Bridge)")
    p.add_argument("--max-speed", type=float, required=True, metavar="KMH",
                   help="maximum line speed [km/h]; the sweep reaches 1.2 x (EN 1991-2 6.4.6.2)")
    p.add_argument("--train", action="append", default=[], metavar="CSV",
                   help="a train file (position_m,load_N per axle); repeat for more")
    p.add_argument("--hslm", default="1-10", help="HSLM-A trains: '1-10', '1,4,7' or 'none'")
    p.add_argument("--min-speed", type=float, default=None, metavar="KMH",
                   help="first speed [km/h] (default 100)")
    p.add_argument("--step", type=float, default=None, metavar="KMH",
                   help="coarse speed step [km/h] (default 5)")
    p.add_argument("--refine", type=float, default=None, metavar="KMH",
                   help="speed bracket of a refined peak [km/h] (default 1)")
    p.add_argument("--track", choices=("ballasted", "direct_fastened"), default="ballasted",
                   help="deck acceleration limit 3.5 or 5 m/s^2 (EN 1990 A2.4.4.2.1)")
    p.add_argument("--maintenance", choices=("careful", "standard"), default="careful",
                   help="Phi_2 or Phi_3 (EN 1991-2 6.4.5.2)")
    p.add_argument("--additional-damping", action="store_true",
                   help="add Delta zeta of EN 1991-2 Fig. 6.15 (spans below 30 m)")
    p.add_argument("--deflection-ratio", type=float, default=None, metavar="L/DELTA",
                   help="limit L / delta of the midspan deflections (default 600; give Fig. "
                        "A2.3's comfort value)")
    p.add_argument("--dt", type=float, default=None, help="time step [s] (default from f_max)")
    p.add_argument("--out", default="out/en1991", help="output folder")
    p.add_argument("--scheduler", default=None,
                   help="run the cases on the study layer (Dask): a scheduler address "
                        "tcp://HOST:PORT, 'local' (embedded cluster) or 'serial'; default: "
                        "in this process")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes: of --scheduler local (default one per core); without "
                        "--scheduler, processes over the trains (default 1: this process, the "
                        "cases being milliseconds each; 2 halves the wall time on a free "
                        "second core)")
    p.set_defaults(func=lambda args: run(args, run_script=run_script, usage_error=usage_error))


def _hslm(text: str, usage_error) -> tuple[int, ...]:
    text = text.strip().lower()
    if text == "none":
        return ()
    try:
        if "-" in text:
            a, b = (int(x) for x in text.split("-"))
            return tuple(range(a, b + 1))
        return tuple(int(x) for x in text.split(","))
    except ValueError:
        raise usage_error(f"--hslm {text!r}: give '1-10', a list '1,4,7' or 'none'") from None


def run(args, *, run_script, usage_error) -> int:
    """Run the command (module docstring); returns the exit status."""
    from vbi_exudyn.en1991.check import En1991Check, run_check
    from vbi_exudyn.en1991.report import write_check
    from vbi_exudyn.specs.axles import AxleTable
    from vbi_exudyn.specs.bridge import Bridge
    from vbi_exudyn.study.spec import StudyError

    bridge = run_script(args.bridge, kind="bridge", name="BRIDGE", cls=Bridge,
                        cls_name="vbi_exudyn.Bridge")
    trains, problems = [], []
    for path in args.train:
        try:
            trains.append(AxleTable.read_csv(path))
        except ValueError as err:
            problems += [f"--train {path}: {ln.strip()}" for ln in str(err).splitlines()[1:]]
    given = {"min_speed_kmh": args.min_speed, "step_kmh": args.step, "refine_kmh": args.refine,
             "deflection_ratio": args.deflection_ratio, "dt": args.dt}
    try:
        spec = En1991Check(bridge=bridge, max_speed_kmh=args.max_speed,
                           hslm=_hslm(args.hslm, usage_error), trains=tuple(trains),
                           track=args.track, maintenance=args.maintenance,
                           additional_damping=args.additional_damping,
                           **{k: v for k, v in given.items() if v is not None})
    except ValueError as err:
        problems += [ln.strip() for ln in str(err).splitlines()[1:]]
    if problems:
        raise usage_error("\n  ".join([f"{len(problems)} problem(s):", *problems]))
    try:
        result = run_check(spec, scheduler=args.scheduler, workers=args.workers, out=args.out,
                           progress=args.scheduler is not None)
    except (ValueError, StudyError) as err:
        raise usage_error(" ".join(ln.strip() for ln in str(err).splitlines())) from err
    paths = write_check(result, Path(args.out))
    for c in result.checks:
        print(c.line())
    print(f"wrote {', '.join(str(p) for p in paths)}")
    print(result.verdict())
    sys.stdout.flush()
    return 0 if result.passed else EXIT_FAILED


__all__ = ["add_command", "run"]
