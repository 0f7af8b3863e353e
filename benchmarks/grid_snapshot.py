"""Snapshot every output of the cross-validation grid, and compare two snapshots.

A refactor that must not change behaviour is checked by running this before and
after it and comparing: every array of every case's `Result`, for each formulation, written
at full resolution to one NPZ per (case, solver).

    python benchmarks/grid_snapshot.py write DIR [--cases ID ...] [--solvers condensation exudyn]
    python benchmarks/grid_snapshot.py compare DIR_BEFORE DIR_AFTER

``compare`` prints, per array, the largest absolute difference divided by the array's largest
magnitude (``rel``), and the largest over everything.  Arrays present in one snapshot only are
listed (a new field is a change of outputs, not round-off).  Timing statistics are left out.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

#: arrays that hold wall-clock figures or run metadata, not outputs
SKIPPED = frozenset({"stats"})
#: relative difference printed as "equal to round-off" below this: a few hundred ulps of the
#: largest magnitude, what a reordering of sums in double precision produces over a 0.2 s run
ROUND_OFF = 1e-10


def write(out: Path, case_ids: list[str] | None, solvers: list[str]) -> None:
    from vbi_exudyn import SolverOptions, solve
    from vbi_exudyn.solvers.exudyn_solver import ExudynOptions

    try:
        from vbi_exudyn.validation import cross
    except ImportError:  # before ``validation/`` moved under the package's namespace
        from validation import cross

    out.mkdir(parents=True, exist_ok=True)
    # every contact law's grid where it exists (GRID alone is the rigid contact's)
    grid = getattr(cross, "CONTACT_GRID", cross.GRID)
    cases = [c for c in grid if case_ids is None or c.id in case_ids]
    for case in cases:
        sc = cross.scenario(case, fast=True)
        for name in solvers:
            if name == "condensation" and getattr(case, "refused", None):
                continue  # the condensation solver refuses it (cross.REFUSED)
            t0 = time.perf_counter()
            if name == "exudyn":
                modal = case.exudyn_bridge == "modal"  # the FE bridge takes no mode count
                options = ExudynOptions(dt=cross.DT, bridge=case.exudyn_bridge,
                                        modes=cross.MULTISPAN_MODES if modal else None)
            else:
                options = SolverOptions(dt=cross.DT)
            result = solve(sc, name, options=options)
            result.to_npz(out / f"{case.id}--{name}.npz", every=1)
            print(f"{case.id:45s} {name:13s} {time.perf_counter() - t0:6.1f} s", flush=True)


def compare(a: Path, b: Path) -> float:
    worst = 0.0
    names = sorted({p.name for p in a.glob("*.npz")} | {p.name for p in b.glob("*.npz")})
    for name in names:
        pa, pb = a / name, b / name
        if not (pa.exists() and pb.exists()):
            print(f"{name}: only in {'before' if pa.exists() else 'after'}")
            continue
        with np.load(pa) as za, np.load(pb) as zb:
            keys = sorted((set(za.files) | set(zb.files)) - SKIPPED)
            for key in keys:
                if key not in za.files or key not in zb.files:
                    print(f"{name} {key}: only in {'before' if key in za.files else 'after'}")
                    continue
                x, y = za[key], zb[key]
                if x.dtype.kind not in "fiu":
                    if not np.array_equal(x, y):
                        print(f"{name} {key}: differs (non-numeric)")
                    continue
                if x.shape != y.shape:
                    print(f"{name} {key}: shape {x.shape} -> {y.shape}")
                    worst = np.inf
                    continue
                scale = float(np.max(np.abs(x))) if x.size else 0.0
                diff = float(np.max(np.abs(x - y))) if x.size else 0.0
                rel = diff / scale if scale > 0 else diff
                if rel > ROUND_OFF:
                    print(f"{name} {key}: rel {rel:.3e} (abs {diff:.3e}, scale {scale:.3e})")
                worst = max(worst, rel)
    print(f"largest relative difference over {len(names)} files: {worst:.3e}")
    return worst


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    w = sub.add_parser("write")
    w.add_argument("out", type=Path)
    w.add_argument("--cases", nargs="*")
    w.add_argument("--solvers", nargs="*", default=["condensation", "exudyn"])
    c = sub.add_parser("compare")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    args = p.parse_args(argv)
    if args.command == "write":
        write(args.out, args.cases, args.solvers)
        return 0
    return 0 if compare(args.before, args.after) <= ROUND_OFF else 1


if __name__ == "__main__":
    sys.exit(main())
