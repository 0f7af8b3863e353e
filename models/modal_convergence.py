"""Convergence of the modal bridge: which modes keep every peak a user reads.

The condensation solver runs each case with the full FE bridge and with the modal bridge of
every FE mode below a cut-off frequency (``SolverOptions(bridge="modal", modes=N)``, N = the
modes below the cut-off: the basis the Exudyn modal bridge uses too), and prints, per cut-off,
the relative difference of each peak to the full FE's:

* deck: vertical and radial midspan displacement, torsion, the EN 1990 A2.4.4.2.1 deck
  vertical acceleration (filtered to max(30 Hz, 1.5 f1, f3));
* wheel-rail: the largest normal contact force (raw), derail and offload factors (20 Hz);
* car body: vertical and lateral accelerations (20 Hz).

Cases: the main job (1 x 30 m, one car, 300 km/h, R 5000 m) excited (German low irregularities
+ hunting), the whole crossing at 1e-4 s; a viaduct of 8 x 32 m continuous spans (R 7000 m,
balanced cant, pier springs) under 6 cars at 350 km/h, excited, the whole crossing at 5e-4 s
(the README's step for 0.1 % on every excited peak).  The table is docs/condensation_modal.md's.

    python models/modal_convergence.py [--cutoffs 30 50 ...] [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from vbi_exudyn import SolverOptions, solve
from vbi_exudyn.assembly.bridge_fe import BridgeFE
from vbi_exudyn.assembly.bridge_matrices import modal_mode_count
from vbi_exudyn.post.summary import case_summary
from vbi_exudyn.specs.excitation import Hunting, Irregularities

#: [Hz] the cut-offs of the study
CUTOFFS = (30.0, 50.0, 80.0, 100.0, 150.0, 200.0, 300.0)
#: the peaks compared: label -> summary key (post.summary) or a Result reading
PEAKS = {
    "deck vertical": "midspan_vertical_max_abs_m",
    "deck radial": "midspan_radial_max_abs_m",
    "deck acc (EN)": "deck_vertical_acc_max_abs_m_s2",
    "derail": "derail_factor_max",
    "offload": "offload_factor_max",
    "carbody vert": "carbody_vertical_acc_max_abs_m_s2",
    "carbody lat": "carbody_lateral_acc_max_abs_m_s2",
}
SEED = 2  #: [-] irregularity and hunting seed
#: [-] the bound on every peak (the figure's line)
PEAK_TARGET = 5e-3
#: [-] smallest relative difference the figure shows (exact zeros on a log axis)
FLOOR_SHOWN = 1e-10
#: the viaduct case: spans, cars, dt [s]
VIADUCT = {"spans": 8, "cars": 6, "dt": 5e-4}
#: [s] the main job's step
MAIN_JOB_DT = 1e-4
#: --quick: durations [s] and cut-offs [Hz] (a smoke test of the script)
QUICK_DURATION = 0.05
QUICK_CUTOFFS = (50.0, 300.0)


def peaks(result, scenario) -> dict[str, float]:
    """label -> peak of one run (PEAKS, plus the raw torsion and normal force)."""
    row = case_summary(result, scenario)
    out = {k: float(row[key]) for k, key in PEAKS.items()}
    out["deck torsion"] = float(np.max(np.abs(result.bridge["torsion"])))
    out["normal force"] = float(np.max(result.contact_forces[..., 0]))
    return out


def cases(quick: bool = False):
    """(name, scenario, dt) of the study."""
    import models.main_job as mj
    from models.viaduct import Viaduct

    exc = dict(irregularities=Irregularities(seed=SEED), hunting=Hunting(seed=SEED))
    main = replace(mj.SCENARIO, **exc)
    via = Viaduct(spans=VIADUCT["spans"], cars=VIADUCT["cars"]).scenario()
    if quick:
        main, via = (replace(sc, duration=QUICK_DURATION) for sc in (main, via))
    return [("main job", main, MAIN_JOB_DT),
            (f"{VIADUCT['spans']} x 32 m, {VIADUCT['cars']} cars", via, VIADUCT["dt"])]


def modes_below(scenario, cutoff_hz: float, fe: BridgeFE | None = None) -> int:
    """[-] FE modes of the scenario's bridge below ``cutoff_hz`` (the solvers' own rule); ``fe``
    its FE model if at hand (its eigen-analysis is kept for the next cut-off)."""
    fe = BridgeFE(scenario.bridge) if fe is None else fe
    return modal_mode_count(fe, modes=None, cutoff_hz=cutoff_hz)


def study(cutoffs=CUTOFFS, quick: bool = False) -> list[dict]:
    """One row per (case, cut-off): the modes, the time per step and each peak's relative
    difference to the full FE's."""
    rows = []
    for name, sc, dt in cases(quick):
        t0 = time.perf_counter()
        ref = solve(sc, "condensation", options=SolverOptions(dt=dt))
        p_ref = peaks(ref, sc)
        rows.append({"case": name, "cutoff_hz": None, "modes": None,
                     "ms_per_step": 1e3 * ref.stats.integration_time / ref.stats.steps,
                     **{k: 0.0 for k in p_ref}})
        print(f"{name}: full FE {time.perf_counter() - t0:.1f} s, peaks "
              + ", ".join(f"{k} {v:.4g}" for k, v in p_ref.items()), flush=True)
        fe = BridgeFE(sc.bridge)  # one eigen-analysis, kept, for every cut-off
        for fc in cutoffs:
            n = modes_below(sc, fc, fe)
            r = solve(sc, "condensation", options=SolverOptions(dt=dt, bridge="modal", modes=n))
            p = peaks(r, sc)
            row = {"case": name, "cutoff_hz": fc, "modes": n,
                   "ms_per_step": 1e3 * r.stats.integration_time / r.stats.steps}
            row.update({k: _relative(p[k], p_ref[k]) for k in p_ref})
            rows.append(row)
            print(f"  {fc:5.0f} Hz {n:4d} modes {row['ms_per_step']:.3f} ms/step: "
                  + ", ".join(f"{k} {row[k]:.1e}" for k in p_ref), flush=True)
    return rows


def _relative(value: float, reference: float) -> float:
    """|value - reference| / |reference| (0 when both are 0, inf when only the reference is)."""
    diff = abs(value - reference)
    if reference == 0.0:
        return 0.0 if diff == 0.0 else math.inf
    return diff / abs(reference)


def markdown(rows: list[dict]) -> str:
    keys = [k for k in rows[0] if k not in ("case", "cutoff_hz", "modes", "ms_per_step")]
    lines = ["| case | cut-off [Hz] | modes | ms/step | " + " | ".join(keys) + " |",
             "|---" * (4 + len(keys)) + "|"]
    for r in rows:
        fc = "full FE" if r["cutoff_hz"] is None else f"{r['cutoff_hz']:g}"
        n = "-" if r["modes"] is None else str(r["modes"])
        lines.append(f"| {r['case']} | {fc} | {n} | {r['ms_per_step']:.3f} | "
                     + " | ".join(f"{r[k]:.1e}" for k in keys) + " |")
    return "\n".join(lines)


def plot(rows: list[dict], out: Path) -> Path:
    """modal_convergence.png: each peak's relative difference against the cut-off, one panel
    per case, the issue's 0.5 % and the default cut-off marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vbi_exudyn.solvers.base import DEFAULT_MODAL_CUTOFF_HZ

    names = list(dict.fromkeys(r["case"] for r in rows))
    keys = [k for k in rows[0] if k not in ("case", "cutoff_hz", "modes", "ms_per_step")]
    fig, axes = plt.subplots(1, len(names), figsize=(6.5 * len(names), 4.5), squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        mine = [r for r in rows if r["case"] == name and r["cutoff_hz"] is not None]
        fc = [r["cutoff_hz"] for r in mine]
        for k in keys:
            ax.semilogy(fc, [max(r[k], FLOOR_SHOWN) for r in mine], marker="o", label=k)
        ax.axhline(PEAK_TARGET, color="k", ls="--", lw=1, label="0.5 %")
        ax.axvline(DEFAULT_MODAL_CUTOFF_HZ, color="gray", ls=":", lw=1, label="default cut-off")
        ax.set(title=f"{name}: modes " + ", ".join(str(r["modes"]) for r in mine),
               xlabel="cut-off frequency [Hz]", ylabel="|peak modal - peak FE| / |peak FE|")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][-1].legend(fontsize=7, loc="upper right")
    fig.suptitle("Modal bridge against the full FE bridge, condensation solver, excited")
    fig.tight_layout()
    path = out / "modal_convergence.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cutoffs", type=float, nargs="+", default=list(CUTOFFS),
                    help="modal cut-off frequencies [Hz] to compare with the full FE bridge")
    ap.add_argument("--quick", action="store_true",
                    help=f"{QUICK_DURATION:g} s windows and cut-offs {QUICK_CUTOFFS}")
    ap.add_argument("--out", default="out/modal_convergence", help="folder of the tables")
    args = ap.parse_args(argv)
    cutoffs = QUICK_CUTOFFS if args.quick and args.cutoffs == list(CUTOFFS) else args.cutoffs
    rows = study(tuple(cutoffs), quick=args.quick)
    table = markdown(rows)
    print(table)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "modal_convergence.md").write_text(table + "\n")
    with (out / "modal_convergence.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    figure = plot(rows, out)
    print(f"wrote {out.resolve()} ({figure.name})")
    return rows


if __name__ == "__main__":
    main(sys.argv[1:])
