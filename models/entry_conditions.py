"""Paper Sec. 4.1, Fig. 12: radial car-body accelerations for the two entry limit cases.

One 27-DOF car (``default_car3d``) at 300 km/h over the curved single-span Table 1 bridge
without cant, R = 2500, 5000, 10000, 20000 m, for the paper's two limit cases of the entry
spiral -- ``entry="spiral"`` (a spiral long enough for the car to start in its curve
equilibrium) and ``entry="sudden"`` (straight track up to the bridge: undeformed, the
centrifugal force acting at t = 0) -- each with and without self-excitations (German
low-disturbance irregularities and wheelset hunting).

Writes

* ``fig12_radial_acceleration.png``: the paper's 8 panels, dimensional (a-d, left) and
  dimensionless = a / (-v^2/R) (e-h, right); rows: spiral with / without self-excitations,
  sudden with / without;
* ``exudyn_vs_condensation.png``: the Exudyn formulation over the condensation solver at
  R = 5000 m, both entries, no self-excitations, and their difference;
* ``peaks.csv``: per case the peak |radial| car-body acceleration (dimensional and
  dimensionless), the peak vertical one, and the comfort checks of ``post.safety``
  (Chinese code: 0.10 g lateral, 0.13 g vertical, 20 Hz low-pass);

and asserts the claims that follow from the physics:

* without self-excitations the sudden entry's dimensionless radial acceleration starts at
  1 - 2 k_z l_c^2 / (m_car v^2) for every R (the closed form of tests/test_hunting.py: the
  paper's "unity" less the pull of the lateral secondary springs on the chord between the
  bogie pivots), the spiral entry's at 0;
* with the spiral entry and no self-excitations the radial acceleration stays small compared
  with the sudden entry's;
* with self-excitations the peak dimensionless radial acceleration grows with R (paper: "the
  larger the radius the higher the dimensionless accelerations of the vehicle");
* the two formulations agree at R = 5000 m for both entries.

Whether the sudden entry exceeds the 0.10 g lateral limit (paper: "these limits can be
insufficient in the extreme case") depends on v^2/R and the vehicle: it is reported, not
asserted.

    python models/entry_conditions.py [--out DIR] [--quick] [--solver condensation]
"""

# (no ``from __future__ import annotations``: tests/test_models.py loads this file without
# registering it in sys.modules, where dataclasses would look up string annotations)
import argparse
import importlib.util
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from vbi_exudyn import (  # noqa: E402
    STANDARD_GRAVITY,
    Hunting,
    Irregularities,
    Scenario,
    default_car3d,
    kmh,
    solve,
    table1_bridge,
)
from vbi_exudyn.compare import DEFAULT_TOLERANCES  # noqa: E402
from vbi_exudyn.post.indices import CHINA_CARBODY_LATERAL_ACC_LIMIT  # noqa: E402
from vbi_exudyn.post.report import write_peaks  # noqa: E402
from vbi_exudyn.post.safety import safety_checks  # noqa: E402


@dataclass(frozen=True, kw_only=True)
class Study:
    """The study's parameters (paper Sec. 4.1, Fig. 12)."""

    radii: tuple[float, ...] = (2500.0, 5000.0, 10000.0, 20000.0)  #: [m] bridge radii
    speed: float = kmh(300)  #: [m/s]
    entries: tuple[str, ...] = ("spiral", "sudden")  #: [-] the paper's two limit cases
    seed: int = 1  #: [-] seed of the irregularity and hunting phases (same for every case)
    dt: float = 1e-4  #: [s] the paper's step
    elements_per_span: int = 20  #: [-] the Table 1 bridge's default mesh
    #: [-] harmonics of the irregularity profiles (the package default, 2000)
    irregularity_terms: int = Irregularities().n_terms
    exudyn_radius: float = 5000.0  #: [m] the radius of the formulation overlay
    tail: float = 0.0  #: [s] the paper's histories end when the car leaves the bridge


STUDY = Study()
#: quick variant (the test that runs every script): two radii, a 4x coarser step and mesh
#: (the radial car-body accelerations are the car's low-frequency suspension modes; 4e-4 s and
#: 10 elements change the peaks by < 1e-3 relative, the spiral entry's tiny unexcited peak by
#: 3e-4 m/s^2, measured at R = 5000 m) and 200 instead of 2000 harmonics (the profile
#: evaluation dominates an excited run; 200 terms still span the 1-80 m band: another sample)
QUICK = replace(STUDY, radii=(2500.0, 20000.0), dt=4e-4, elements_per_span=10,
                irregularity_terms=200)

#: [-] |dimensionless start - closed form| (sudden) and |start| (spiral): the closed form
#: neglects the sagitta-vs-chord geometry, Omega^2 and preload terms, ~1e-4
#: (tests/test_hunting.py); measured 1e-7 at R = 2500 m falling as 1/R^2 (sudden), 1e-15 (spiral)
START_TOLERANCE = 1e-3
#: [-] "small compared with the sudden entry": the spiral entry's peak |radial acceleration|
#: (no self-excitations) must stay an order of magnitude below the sudden entry's; it comes
#: only from the bridge's motion under the car (measured 1.5e-3 of the sudden entry's peak at
#: R = 2500 m, 8.6e-3 at R = 20000 m)
SPIRAL_SHARE_OF_SUDDEN = 0.1
#: [-] formulation against formulation: max |a_exudyn - a_condensation| over the pseudo-static
#: v^2/R, the paper's normalisation (2 % for car-body accelerations, compare.py);
#: judged on v^2/R, not on each history's own peak, because the spiral entry's peak is only
#: ~2e-3 v^2/R (a few mm/s^2, where the formulations differ by ~1e-3 m/s^2)
CROSS_TOLERANCE = DEFAULT_TOLERANCES["carbody.lateral"]
#: [-] the Exudyn record's first sample is the state before its initial accelerations are
#: computed (tests/test_entry_conditions.py); compare from the first step on
EXUDYN_FIRST_STEP = 1
#: [-] a dimensional panel shows the +-0.10 g limit lines when its peak reaches this share of
#: the limit; below it the lines would flatten the curves to zero (panel b: ~4e-3 of the limit)
LIMIT_LINE_SHARE = 0.2
#: the 8 panels of Fig. 12 in the caption's order: (entry, self-excitations), (a|e) to (d|h)
PANELS = (("spiral", True), ("spiral", False), ("sudden", True), ("sudden", False))


def scenario(study: Study, radius: float, entry: str, excited: bool) -> Scenario:
    """One car over the uncanted Table 1 bridge; front axle on the first support at t = 0."""
    excitations = dict(irregularities=Irregularities(seed=study.seed,
                                                     n_terms=study.irregularity_terms),
                       hunting=Hunting(seed=study.seed)) if excited else {}
    return Scenario(bridge=table1_bridge(radius=radius, cant=0.0,
                                         elements_per_span=study.elements_per_span),
                    train=default_car3d(), speed=study.speed, tail=study.tail, entry=entry,
                    name=f"R = {radius:g} m, {entry} entry, "
                         f"{'with' if excited else 'without'} self-excitations",
                    **excitations)


def geometry_pull(study: Study) -> float:
    """[-] 2 k_z l_c^2 / (m_car v^2): the lateral secondary springs' pull on the chord between
    the bogie pivots (sagitta l_c^2 / 2R), over the car body's centrifugal force m v^2/R."""
    car = default_car3d()
    return 2 * car.secondary_stiffness[2] * car.half_bogie_spacing**2 / (car.car_mass
                                                                          * study.speed**2)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/entry_conditions",
                    help="output folder of the tables and figures")
    ap.add_argument("--quick", action="store_true",
                    help="two radii, a 4x coarser step and mesh: a smoke test")
    ap.add_argument("--solver", default="condensation",
                    help="formulation that runs the cases ('condensation' or 'exudyn')")
    args = ap.parse_args(argv)
    study = QUICK if args.quick else STUDY
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res = {(R, e, x): solve(scenario(study, R, e, x), args.solver, dt=study.dt)
           for R in study.radii for e in study.entries for x in (True, False)}
    plot_fig12(res, study, out / "fig12_radial_acceleration.png")
    rows = peak_rows(res)
    write_peaks(rows, out / "peaks.csv")
    _check_claims(res, study)
    if importlib.util.find_spec("exudyn") is not None:
        cross = cross_check(study, args.solver, out / "exudyn_vs_condensation.png")
        for e, d in cross.items():
            print(f"exudyn vs {args.solver}, R = {study.exudyn_radius:g} m, {e} entry: "
                  f"max |difference| {d:.3e} m/s^2 = {d * study.exudyn_radius / study.speed**2:.2e}"
                  f" v^2/R")
            bound = CROSS_TOLERANCE * study.speed**2 / study.exudyn_radius
            if not d <= bound:
                raise SystemExit(f"entry_conditions: claim not met: Exudyn against {args.solver}, "
                                 f"{e} entry: max |difference| {d:.3e} m/s^2 > CROSS_TOLERANCE x "
                                 f"v^2/R = {bound:.3e} m/s^2")
    else:
        print("exudyn is not installed: no formulation overlay")
    print(f"wrote {out.resolve()}")
    return res


def peak_rows(res: dict) -> list[dict]:
    """Per case: peaks of the raw histories and the filtered comfort checks of post.safety."""
    rows = []
    for (R, e, x), r in sorted(res.items(), key=lambda kv: (kv[0][1], not kv[0][2], kv[0][0])):
        checks = {c.name.split(" [")[0]: c for c in safety_checks(r)}
        lat, ver = (checks["car-body lateral acceleration"],
                    checks["car-body vertical acceleration"])
        d = r.dimensionless_carbody_acceleration()[:, 0, 1]
        rows.append(dict(entry=e, self_excitations=x, radius_m=R,
                         start_dimensionless_radial=float(d[0]),
                         peak_radial_acc_m_s2=float(np.max(np.abs(r.carbody_acceleration[:, 0, 1]))),
                         peak_dimensionless_radial=float(np.max(np.abs(d))),
                         peak_vertical_acc_m_s2=float(np.max(np.abs(r.carbody_acceleration[:, 0, 0]))),
                         lateral_filtered_m_s2=lat.worst, lateral_limit_m_s2=lat.limit,
                         lateral_pass=lat.passed,
                         vertical_filtered_m_s2=ver.worst, vertical_limit_m_s2=ver.limit,
                         vertical_pass=ver.passed))
    return rows


def plot_fig12(res: dict, study: Study, path: Path) -> Path:
    """The paper's Fig. 12 layout: rows (a|e) .. (d|h), dimensional left, dimensionless right."""
    fig, ax = plt.subplots(4, 2, figsize=(12, 13), sharex=True, constrained_layout=True)
    for i, (entry, excited) in enumerate(PANELS):
        for R in study.radii:
            r = res[R, entry, excited]
            ax[i, 0].plot(r.t, r.carbody_acceleration[:, 0, 1], label=f"R = {R:g} m")
            ax[i, 1].plot(r.t, r.dimensionless_carbody_acceleration()[:, 0, 1],
                          label=f"R = {R:g} m")
        case = f"{entry} entry, {'with' if excited else 'without'} self-excitations"
        peak = max(np.max(np.abs(res[R, entry, excited].carbody_acceleration[:, 0, 1]))
                   for R in study.radii)
        limit = CHINA_CARBODY_LATERAL_ACC_LIMIT
        if peak > LIMIT_LINE_SHARE * limit:
            for sign in (1, -1):
                ax[i, 0].axhline(sign * limit, color="k", ls=":", lw=1,
                                 label="0.10 g comfort limit" if sign > 0 else None)
        else:  # a panel far below the limit keeps its own scale; the legend says so
            ax[i, 0].plot([], [], color="k", ls=":", lw=1,
                          label=f"0.10 g = {limit:.3f} m/s$^2$ (off scale)")
        ax[i, 0].set(ylabel="car-body radial acceleration [m/s$^2$]",
                     title=f"({'abcd'[i]}) {case}")
        ax[i, 1].set(ylabel="radial acc. / ($-v^2/R$) [-]", title=f"({'efgh'[i]}) {case}")
    for a in ax.ravel():
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    for a in ax[-1]:
        a.set_xlabel("t [s] (front axle on the first support at t = 0)")
    fig.suptitle(f"Fig. 12: one 27-DOF car at {study.speed * 3.6:g} km/h, single-span Table 1 "
                 "bridge, no cant")
    return _save(fig, path)


def cross_check(study: Study, solver: str, path: Path) -> dict[str, float]:
    """Exudyn over ``solver`` at ``study.exudyn_radius``, both entries, no self-excitations;
    returns entry -> max |a_exudyn - a_solver| [m/s^2] of the radial car-body acceleration."""
    fig, ax = plt.subplots(len(study.entries), 2, figsize=(12, 4 * len(study.entries)),
                           sharex=True, constrained_layout=True, squeeze=False)
    diffs = {}
    for i, entry in enumerate(study.entries):
        sc = scenario(study, study.exudyn_radius, entry, excited=False)
        ref, exu = solve(sc, solver, dt=study.dt), solve(sc, "exudyn", dt=study.dt)
        t = exu.t[EXUDYN_FIRST_STEP:]
        a_exu = exu.carbody_acceleration[EXUDYN_FIRST_STEP:, 0, 1]
        a_ref = np.interp(t, ref.t, ref.carbody_acceleration[:, 0, 1])
        diffs[entry] = float(np.max(np.abs(a_exu - a_ref)))
        ax[i, 0].plot(ref.t, ref.carbody_acceleration[:, 0, 1], label=solver)
        ax[i, 0].plot(t, a_exu, "--", label="exudyn")
        ax[i, 1].plot(t, a_exu - a_ref, label=f"exudyn - {solver}")
        ax[i, 0].set(ylabel="car-body radial acceleration [m/s$^2$]",
                     title=f"{entry} entry, R = {study.exudyn_radius:g} m, no self-excitations")
        ax[i, 1].set(ylabel="difference [m/s$^2$]",
                     title=f"max |difference| = {diffs[entry]:.2e} m/s$^2$ = "
                           f"{diffs[entry] * study.exudyn_radius / study.speed**2:.1e} $v^2/R$")
    for a in ax.ravel():
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    for a in ax[-1]:
        a.set_xlabel("t [s]")
    fig.suptitle("Exudyn formulation against the condensation solver")
    _save(fig, path)
    return diffs


def _check_claims(res: dict, study: Study) -> None:
    """The script's claims, raised as SystemExit with what failed (kept under python -O)."""
    radii = sorted(study.radii)
    closed_form = 1.0 - geometry_pull(study)
    start = lambda R, e, x: res[R, e, x].dimensionless_carbody_acceleration()[0, 0, 1]  # noqa: E731
    peak = lambda R, e, x: np.max(np.abs(res[R, e, x].carbody_acceleration[:, 0, 1]))  # noqa: E731
    peak_dimensionless = lambda R, e: np.max(np.abs(  # noqa: E731
        res[R, e, True].dimensionless_carbody_acceleration()[:, 0, 1]))
    for R in radii:
        # Fig. 12(h): the sudden entry starts at "unity" (our model: less the springs' pull)
        if not abs(start(R, "sudden", False) - closed_form) < START_TOLERANCE:
            raise SystemExit(f"entry_conditions: claim not met: R = {R:g} m, sudden entry: the "
                             f"dimensionless start {start(R, 'sudden', False):.6g} should be within "
                             f"START_TOLERANCE {START_TOLERANCE:g} of the closed form {closed_form:.6g}")
        # Fig. 12(f): the spiral entry starts in equilibrium
        if not abs(start(R, "spiral", False)) < START_TOLERANCE:
            raise SystemExit(f"entry_conditions: claim not met: R = {R:g} m, spiral entry: the "
                             f"dimensionless start {start(R, 'spiral', False):.3e} should be within "
                             f"START_TOLERANCE {START_TOLERANCE:g} of 0")
        # Fig. 12(b) against (d): without the jolt only the bridge's motion accelerates the car
        if not peak(R, "spiral", False) < SPIRAL_SHARE_OF_SUDDEN * peak(R, "sudden", False):
            raise SystemExit(f"entry_conditions: claim not met: R = {R:g} m: the spiral entry's peak "
                             f"{peak(R, 'spiral', False):.3e} m/s^2 should stay below "
                             f"SPIRAL_SHARE_OF_SUDDEN {SPIRAL_SHARE_OF_SUDDEN:g} x the sudden "
                             f"entry's {peak(R, 'sudden', False):.3e} m/s^2")
    # Fig. 12(e, g): with self-excitations, the larger R the higher the dimensionless peak
    for e in study.entries:
        p = [peak_dimensionless(R, e) for R in radii]
        if not np.all(np.diff(p) > 0):
            raise SystemExit(f"entry_conditions: claim not met: {e} entry with self-excitations: "
                             f"the dimensionless peak should grow with R: "
                             + ", ".join(f"R = {R:g} m: {v:.4g}" for R, v in zip(radii, p, strict=True)))
    # Fig. 12(c, d) against the 0.10 g comfort limit: reported, not asserted
    for e in study.entries:
        for x in (True, False):
            over = [R for R in radii if peak(R, e, x) > CHINA_CARBODY_LATERAL_ACC_LIMIT]
            print(f"{e} entry, {'with' if x else 'without'} self-excitations: peak |radial "
                  f"acceleration| above 0.10 g = {CHINA_CARBODY_LATERAL_ACC_LIMIT:.3f} m/s^2 "
                  f"(unfiltered) for R = {over or 'none'}")
    print(f"sudden entry starts at {closed_form:.4f} (closed form), limit radius for 0.10 g "
          f"without self-excitations v^2 (1 - pull) / (0.10 g) = "
          f"{study.speed**2 * closed_form / (0.10 * STANDARD_GRAVITY):.0f} m")


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


if __name__ == "__main__":
    main(sys.argv[1:])
