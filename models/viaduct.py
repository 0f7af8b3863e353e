"""A long viaduct under a full train, written as the paper's Sec. 5 figures are.

32 x 32 m continuous spans (1,024 m) of the Table 1 section, 20 elements per span, curved in
plan at R = 7000 m with the cant balanced for the running speed (uncanted, 350 km/h on R 7000 m
is 1.35 m/s^2 of unbalanced lateral acceleration, a track no line is built with), pinned
vertical supports with horizontal pier springs of 1e8 N/m in both directions (the paper's Sec. 5
value); 16 Zhai cars (`default_car3d`) at 350 km/h
with the German low-disturbance irregularities and the hunting of every wheelset, the whole
crossing (the train's front from the viaduct's start until its last axle has left).

Written to ``--out``: the envelopes of deck vertical and radial displacement along the whole
viaduct (every element end), the envelope of the deck's vertical acceleration with
frequencies up to max(30 Hz, 1.5 f1, f3) (EN 1990 A2.4.4.2.1) at every midspan and quarter
point, and the running-safety indices of every car (derail and offload factors from the 20 Hz
low-passed contact forces, car-body vertical and lateral accelerations) against their limits,
as figures, ``envelopes.csv`` and ``cars.csv``.

Checked (explicit, an error names what failed): every span deflects downward under the train;
every index is finite; with ``--cross-window`` the condensation solver (full FE and modal
bridge) and the Exudyn modal bridge (the same basis) agree on a window with the whole train on
the viaduct within the cross-validation grid's tolerances (validation/cross.py, ten cars on
seven spans).

    python models/viaduct.py [--out DIR] [--dt S] [--quick] [--cross-window]

``--quick`` runs 4 spans and 2 cars at 1 ms (a smoke test of the script, seconds); the whole
crossing takes the condensation solver's time per step at 3,846 bridge DOFs and 64 wheelsets
(the benchmark benchmarks/bench_viaduct.py).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vbi_exudyn import (
    Bridge,
    OutputRequest,
    Scenario,
    SolverOptions,
    Supports,
    Train,
    default_car3d,
    kmh,
    solve,
    table1_section,
)
from vbi_exudyn.post import indices
from vbi_exudyn.post.eurocode import DECK_ACC_LIMITS, deck_acceleration
from vbi_exudyn.post.safety import SAFETY_FILTER_HZ, filtered_contact_forces
from vbi_exudyn.post.signal import filterable, lowpass
from vbi_exudyn.specs.excitation import Hunting, Irregularities

SPAN = 32.0  #: [m] a standard high-speed viaduct span (Beijing-Shanghai)
SPANS = 32  #: [-] continuous spans
RADIUS = 7000.0  #: [m] plan radius of the deck axis
CANT = "balanced"  #: the cant angle [rad], or "balanced" for the scenario's speed
PIER_SPRINGS = 1e8  #: [N/m] horizontal pier springs, the paper's Sec. 5 value
ELEMENTS_PER_SPAN = 20  #: [-] as the paper's bridges
CARS = 16  #: [-] a full 16-car high-speed train, ~400 m
SPEED = kmh(350)  #: [m/s]
#: [s] README "Choosing dt": 5e-4 s reaches 0.1 % on every peak of the excited main job
DT = 5e-4
#: [-] recorded points per span: its quarter points and midspan (deck accelerations are kept
#: only at recorded points; element ends carry the displacement envelopes)
POINTS_PER_SPAN = (0.25, 0.5, 0.75)
#: [-] keep every RECORD_EVERY-th step of the histories (envelopes use every step): at DT one
#: sample per 2.5 ms keeps frequencies to 200 Hz, above the EN deck filter's 30 Hz
RECORD_EVERY = 5
SEED = 2  #: [-] irregularity and hunting seed, as models/multispan.py
#: the quick smoke run: spans, cars, dt [s], elements per span
QUICK = {"spans": 4, "cars": 2, "dt": 1e-3, "elements": 6}
#: [s] the cross-check window (0.2 s) and the grid's time step for it
CROSS_WINDOW, CROSS_DT = 0.2, 1e-4
#: [-] the window starts with the train's front this far along the viaduct: the whole train is on
#: the deck (a 400 m train on 1,024 m) and the front stays clear of the far end
CROSS_FRONT_FRACTION = 0.7
#: [-] Exudyn modal bridge: modes per span, the grid's ten-car case's share (120 modes on 7 spans)
MODES_PER_SPAN = 120 / 7


@dataclass(frozen=True, kw_only=True)
class Viaduct:
    """The case's sizes (the defaults are the benchmark's viaduct)."""

    spans: int = SPANS  #: [-]
    cars: int = CARS  #: [-]
    elements: int = ELEMENTS_PER_SPAN  #: [-] beam elements per span
    radius: float = RADIUS  #: [m]
    cant: float | str = CANT  #: [rad] or "balanced"
    speed: float = SPEED  #: [m/s]

    def bridge(self) -> Bridge:
        return Bridge(spans=(SPAN,) * self.spans, section=table1_section(), radius=self.radius,
                      cant=self.cant, elements_per_span=self.elements,
                      supports=Supports(pier_horizontal_stiffness=PIER_SPRINGS))

    def train(self):
        car = default_car3d()
        return car if self.cars == 1 else Train.uniform(car, self.cars)

    def points(self) -> tuple[float, ...]:
        """[m] the recorded points: POINTS_PER_SPAN of every span."""
        return tuple(SPAN * (k + f) for k in range(self.spans) for f in POINTS_PER_SPAN)

    def scenario(self, **window) -> Scenario:
        return Scenario(bridge=self.bridge(), train=self.train(), speed=self.speed,
                        irregularities=Irregularities(seed=SEED), hunting=Hunting(seed=SEED),
                        **window)


def car_indices(result) -> list[dict[str, float]]:
    """The running-safety indices of every car: the worst over the run of each wheel's derail
    factor (Eq. 33) and each wheelset's offload factor (Eq. 34) from the contact forces
    low-passed at SAFETY_FILTER_HZ, and the car body's vertical and lateral accelerations
    low-passed the same way (post.safety's filters)."""
    forces = filtered_contact_forces(result)
    normal, tangential = forces[..., :2], forces[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        derail = np.where(normal > 0.0, 0.5 * np.abs(tangential)[..., None] / normal, np.inf)
        offload = np.abs(normal[..., 0] - normal[..., 1]) / np.sum(normal, axis=-1)
    acc = result.carbody_acceleration
    if filterable(result.t):
        acc = lowpass(acc, result.t, SAFETY_FILTER_HZ)
    rows = []
    for v in range(acc.shape[1]):
        axles = np.flatnonzero(result.axle_vehicle == v)
        rows.append({"car": v, "derail_factor": float(np.max(derail[:, axles])),
                     "offload_factor": float(np.max(offload[:, axles])),
                     "carbody_vertical_m_s2": float(np.max(np.abs(acc[:, v, 0]))),
                     "carbody_lateral_m_s2": float(np.max(np.abs(acc[:, v, 1])))})
    return rows


#: (key, limit, label) of each car index, the limits of post.safety's checks
CAR_LIMITS = (("derail_factor", indices.CHINA_DERAIL_LIMIT, "derail factor (Eq. 33) [-]"),
              ("offload_factor", indices.CHINA_OFFLOAD_LIMIT, "offload factor (Eq. 34) [-]"),
              ("carbody_vertical_m_s2", indices.CHINA_CARBODY_VERTICAL_ACC_LIMIT,
               "car-body vertical acceleration [m/s^2]"),
              ("carbody_lateral_m_s2", indices.CHINA_CARBODY_LATERAL_ACC_LIMIT,
               "car-body lateral acceleration [m/s^2]"))


def deck_acceleration_envelope(result) -> np.ndarray:
    """(n_p,) [m/s^2] the peak of the EN-filtered vertical deck acceleration at every recorded
    point (post.eurocode.deck_acceleration)."""
    return np.max(np.abs(deck_acceleration(result)), axis=0)


def check_claims(result, case: Viaduct, cars: list[dict[str, float]]) -> None:
    """The script's claims; raises RuntimeError naming the one that fails."""
    mid = np.array([SPAN * (k + 0.5) for k in range(case.spans)])
    env = np.interp(mid, result.envelope_s, result.envelope_min["vertical"])
    if not np.all(env < 0.0):
        bad = [int(k) for k in np.flatnonzero(env >= 0.0)]
        raise RuntimeError(f"spans {bad}: no downward deflection under the train "
                           f"(vertical envelope min {env[bad]} m); the train did not cross them")
    for row in cars:
        bad = [k for k, v in row.items() if not math.isfinite(v)]
        if bad:
            raise RuntimeError(f"car {row['car']}: {bad} not finite (a wheel lifted: normal "
                               "force <= 0 held in tension by the rigid contact)")


def plot(result, case: Viaduct, cars: list[dict[str, float]], acc_env: np.ndarray,
         out: Path) -> list[Path]:
    """The Sec. 5 layout: envelopes along the deck, the indices of every car."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mm = 1e3
    title = (f"{case.spans} x {SPAN:g} m viaduct, R = {case.radius:g} m ({case.cant} cant), "
             f"{case.cars} cars at "
             f"{case.speed * 3.6:.0f} km/h, irregularities + hunting")
    fig, ax = plt.subplots(3, 1, figsize=(11, 9), constrained_layout=True, sharex=True)
    s = result.envelope_s
    for q, a in (("vertical", ax[0]), ("radial", ax[1])):
        a.fill_between(s, result.envelope_min[q] * mm, result.envelope_max[q] * mm, alpha=0.35,
                       label="min..max over the crossing")
        a.plot(s, result.envelope_min[q] * mm, "C0-", lw=0.8)
        a.plot(s, result.envelope_max[q] * mm, "C0--", lw=0.8)
        a.set(ylabel=f"{q} displacement [mm]", title=f"deck {q} displacement envelope")
    ax[2].plot(result.bridge_points, acc_env, "C3o-", ms=3, lw=0.8,
               label="peak, EN 1990 A2.4.4.2.1 filter")
    ax[2].axhline(DECK_ACC_LIMITS["ballasted"], color="k", ls=":", label="limit, ballasted")
    ax[2].set(xlabel="arc position s [m]", ylabel="vertical acceleration [m/s^2]",
              title="deck vertical acceleration envelope (quarter points and midspans)")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(loc="best", fontsize=8)
    for k in range(1, case.spans):
        for a in ax:
            a.axvline(k * SPAN, color="0.85", lw=0.5, zorder=0)
    fig.suptitle(title)
    paths = [out / "viaduct_envelopes.png"]
    fig.savefig(paths[0], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(2, 2, figsize=(11, 7), constrained_layout=True)
    car = [r["car"] + 1 for r in cars]
    for a, (key, limit, label) in zip(ax.ravel(), CAR_LIMITS, strict=True):
        a.bar(car, [r[key] for r in cars], color="C0")
        a.axhline(limit, color="C3", ls="--", label=f"limit {limit:.3g}")
        a.set(xlabel="car (1 = front)", ylabel=label, title=label.split(" [")[0])
        a.grid(alpha=0.3, axis="y")
        a.legend(loc="best", fontsize=8)
    fig.suptitle(f"running safety of every car, 20 Hz low-pass\n{title}")
    paths.append(out / "viaduct_cars.png")
    fig.savefig(paths[1], dpi=110)
    plt.close(fig)
    return paths


def write_tables(result, cars: list[dict[str, float]], acc_env: np.ndarray, out: Path) -> None:
    with (out / "envelopes.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["s_m", "vertical_min_m", "vertical_max_m", "radial_min_m", "radial_max_m"])
        for j, s in enumerate(result.envelope_s):
            w.writerow([f"{s:.3f}", *(f"{result.envelope_min[q][j]:.6e}" if k == 0 else
                                      f"{result.envelope_max[q][j]:.6e}"
                                      for q in ("vertical", "radial") for k in (0, 1))])
    with (out / "deck_acceleration.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["s_m", "peak_vertical_acceleration_m_s2"])
        for s, a in zip(result.bridge_points, acc_env, strict=True):
            w.writerow([f"{s:.3f}", f"{a:.6e}"])
    with (out / "cars.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(cars[0]))
        w.writeheader()
        w.writerows(cars)


def cross_window(case: Viaduct) -> dict[str, dict[str, tuple[float, float]]]:
    """The condensation solver, with its full FE bridge and with its modal bridge, against the
    Exudyn modal bridge (the same basis: MODES_PER_SPAN modes per span) on CROSS_WINDOW with
    the whole train on the deck, judged on the grid's ten-car quantities and tolerances
    (validation/cross.py); the two condensation bridges against each other (the truncation
    alone) are printed.  Raises RuntimeError listing every quantity outside its tolerance.
    Returns pair -> quantity -> (ratio, tolerance) (tolerance nan: printed, not judged)."""
    from vbi_exudyn.solvers.exudyn_solver import ExudynOptions
    from vbi_exudyn.validation import cross

    sc = case.scenario(front_start=CROSS_FRONT_FRACTION * case.spans * SPAN,
                       duration=CROSS_WINDOW)
    modes = int(math.ceil(MODES_PER_SPAN * case.spans))
    runs = {"condensation fe": solve(sc, "condensation", options=SolverOptions(dt=CROSS_DT)),
            "condensation modal": solve(sc, "condensation", options=SolverOptions(
                dt=CROSS_DT, bridge="modal", modes=modes)),
            "exudyn modal": solve(sc, "exudyn", options=ExudynOptions(
                dt=CROSS_DT, bridge="modal", modes=modes))}
    runs = {k: cross.window(r, cross.EXCITED_START_SKIP) for k, r in runs.items()}
    grid_case = cross.Case(radius=case.radius, vehicles=case.cars, speed_kmh=case.speed * 3.6,
                           cant=case.cant, excited=True, spans=cross.MULTISPAN_SPANS)
    out, bad = {}, []
    for a, b, judged in (("condensation fe", "exudyn modal", True),
                         ("condensation modal", "exudyn modal", True),
                         ("condensation fe", "condensation modal", False)):
        d = cross.differences(runs[a], runs[b], lateral_scale=None)
        pair = out[f"{a} vs {b}"] = {q: (d[q][0] / d[q][1], tol if judged else math.nan)
                                     for q, tol in grid_case.tolerances.items()}
        print(f"  {a} vs {b} ({modes} modes{'' if judged else ', the truncation alone'}):")
        for q, (ratio, tol) in pair.items():
            print(f"    {q:22s} {ratio:.2e}" + (f" (tolerance {tol:.0e})" if judged else ""))
            if judged and not ratio <= tol:
                bad.append(f"{a} vs {b}: {q} {ratio:.2e} > {tol:.0e}")
    if bad:
        raise RuntimeError(f"the viaduct's cross-check ({modes} modes): " + "; ".join(bad))
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/viaduct", help="output folder of the tables and figures")
    ap.add_argument("--dt", type=float, default=None, help=f"[s] time step (default {DT:g})")
    ap.add_argument("--quick", action="store_true", help="4 spans, 2 cars: a smoke test")
    ap.add_argument("--cross-window", action="store_true",
                    help=f"also cross-check against Exudyn modal on a {CROSS_WINDOW:g} s window")
    args = ap.parse_args(argv)
    case = (Viaduct(spans=QUICK["spans"], cars=QUICK["cars"], elements=QUICK["elements"])
            if args.quick else Viaduct())
    dt = args.dt if args.dt is not None else (QUICK["dt"] if args.quick else DT)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = solve(case.scenario(), options=SolverOptions(dt=dt, progress=not args.quick),
                   output=OutputRequest(points=case.points(), every=RECORD_EVERY))
    cars = car_indices(result)
    acc_env = deck_acceleration_envelope(result)
    check_claims(result, case, cars)
    write_tables(result, cars, acc_env, out)
    figures = plot(result, case, cars, acc_env, out)
    worst = {key: max(r[key] for r in cars) for key, _, _ in CAR_LIMITS}
    print(f"{case.spans} spans, {case.cars} cars, {result.stats.steps} steps in "
          f"{result.stats.wall_time:.1f} s; peak deck acceleration {acc_env.max():.3f} m/s^2; "
          + ", ".join(f"{k} {v:.3g}" for k, v in worst.items()))
    cross = cross_window(case) if args.cross_window else None
    print(f"wrote {out.resolve()} ({', '.join(p.name for p in figures)})")
    return {"result": result, "cars": cars, "deck_acceleration": acc_env, "cross": cross}


if __name__ == "__main__":
    main(sys.argv[1:])
