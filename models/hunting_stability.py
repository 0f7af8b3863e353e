"""Emergent hunting on rigid straight track: linear stability against the nonlinear time simulation.

Zhai's passenger car (``zhai_passenger``) with the default creep contact (``CreepContact()``:
conicity 1/20, Kalker's coefficients at the static wheel load, Shen-Hedrick-Elkins saturation,
Cooperrider's flange spring beyond 9.1 mm) and three lateral models of ``vbi_exudyn.stability``:

* the free wheelset (no suspension): its hunting at low speed is Klingel's kinematic motion;
* Wickens' sprung wheelset (the car's primary lateral and yaw springs to a frame moving at v);
* a bogie of the car (frame and two wheelsets, primary and secondary suspension) under a car
  body that moves at v without lateral motion;
* the whole car (the package's 27-DOF model with a yaw per wheelset, 23 DOFs on rigid track).

Writes ``hunting_stability.png`` (the stability diagram: damping ratio and wavelength of the
least damped mode against speed; the bogie's lateral motion below and above the critical speed;
its limit cycle), ``hunting_stability.csv`` (the numbers below) and
``critical_speed_vs_conicity.png`` / ``.csv`` (the bogie's and the car's critical speeds from
1/40 to 0.4 conicity), and asserts:

* the free wheelset's wavelength against Klingel's 2 pi sqrt(r0 l_a / gamma) within 1 %, from
  the eigenvalues at low speed and from the time simulation;
* for the bogie and the whole car, the onset of hunting in the time simulation (a 0.01 mm
  disturbance of the front wheelset decays below it and grows above it) within 5 % of the
  critical speed from the eigenvalues of the saturated law's tangent at rest (the treads'
  constant spin preloads every contact: ``saturated_tangent``);
* above the critical speed the motion settles into a limit cycle on the flanges (its amplitude
  stationary within 1 %, beyond the flangeway clearance).

Reported, not asserted: the critical speeds with Kalker's unsaturated coefficients (higher, by
6-10 %), the limit cycles' wavelengths over Klingel's and over the rigid bogie's
kinematic wavelength, and (full run) the lowest speed at which a large disturbance still ends
on the bogie's limit cycle (the bifurcation is subcritical: saturation and flange).

    python models/hunting_stability.py [--out DIR] [--quick]
"""

# (no ``from __future__ import annotations``: tests/test_models.py loads this file without
# registering it in sys.modules, where dataclasses would look up string annotations)
import argparse
import csv
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from vbi_exudyn import get_vehicle  # noqa: E402
from vbi_exudyn.specs.creep import CreepContact  # noqa: E402
from vbi_exudyn.stability import (  # noqa: E402
    bogie,
    critical_speed,
    free_wheelset,
    growth_rate,
    least_damped,
    onset_speed,
    rigid_bogie_wavelength,
    saturated_tangent,
    simulate,
    sprung_wheelset,
    stability_diagram,
    wavelength,
    whole_car,
)


@dataclass(frozen=True, kw_only=True)
class Study:
    """The study's parameters."""

    vehicle: str = "zhai_passenger"  #: [-] library name of the car
    contact: CreepContact = CreepContact()  #: [-] the creep contact
    speeds: tuple[float, float, int] = (5.0, 300.0, 120)  #: [m/s, m/s, -] diagram grid
    klingel_speed: float = 5.0  #: [m/s] free wheelset's eigenvalue against Klingel
    klingel_sim_speed: float = 10.0  #: [m/s] free wheelset's time simulation
    klingel_sim_duration: float = 8.0  #: [s] (five periods at 10 m/s)
    disturbance: float = 1e-5  #: [m] initial lateral displacement of the front wheelset
    growth_duration: float = 8.0  #: [s] run from which a growth rate is fitted (bogie)
    #: [s] the same for the whole car: its two bogies' hunting modes (0.02 Hz apart) beat in the
    #: front wheelset's envelope; an 8 s fit is biased by -0.04 1/s at v_c, a 16 s one by -3e-3
    car_growth_duration: float = 16.0
    onset_bracket: float = 0.1  #: [-] onset searched in (1 -+ this) v_c
    onset_rtol: float | None = 1e-3  #: [-] bisection tolerance; None: check the bracket only
    limit_cycle_factor: float = 1.1  #: [-] limit cycle run at this share of v_c
    limit_cycle_start: float = 1e-3  #: [m] its initial lateral displacement
    limit_cycle_duration: float = 20.0  #: [s]
    window: float = 4.0  #: [s] the stationarity check compares the last two such windows
    #: [-] equivalent conicities of the critical-speed sweep (new 1/40 to worn 0.4)
    conicities: tuple[float, ...] = tuple(np.geomspace(0.025, 0.4, 13))
    #: [m/s, m/s, -] speed grid of that sweep (a low conicity hunts beyond 300 m/s)
    sweep_speeds: tuple[float, float, int] = (2.0, 800.0, 200)
    #: [m] large disturbance of the subcritical search; None: skip it
    subcritical_start: float | None = 12e-3
    subcritical_rtol: float = 1e-2  #: [-] its bisection tolerance


STUDY = Study()
#: quick variant (the test that runs every script): the onset bracket checked at +-3 % instead of
#: bisected from 6 s runs (20 peaks), a shorter limit-cycle run (10 s: the amplitude settles
#: within ~6 s at 1.1 v_c from 1 mm) and no subcritical search
QUICK = replace(STUDY, speeds=(5.0, 300.0, 40), onset_bracket=0.03, onset_rtol=None,
                conicities=(0.025, 0.05, 0.1, 0.2, 0.4), sweep_speeds=(2.0, 800.0, 80),
                growth_duration=6.0, car_growth_duration=6.0, limit_cycle_duration=10.0,
                window=2.0,
                subcritical_start=None)

#: [-] the agreements asked of the model: wavelength against Klingel, onset against the critical speed
KLINGEL_TOL, ONSET_TOL = 1e-2, 5e-2
#: [-] a limit cycle's amplitude changes by less than this between the last two windows
STATIONARY_TOL = 1e-2


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/hunting_stability", help="output folder")
    ap.add_argument("--quick", action="store_true", help="bracket instead of bisection: a smoke test")
    args = ap.parse_args(argv)
    study = QUICK if args.quick else STUDY
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    car = get_vehicle(study.vehicle)
    systems = {"free wheelset": free_wheelset(car, study.contact),
               "sprung wheelset": sprung_wheelset(car, study.contact),
               "bogie": bogie(car, study.contact), "whole car": whole_car(car, study.contact)}
    speeds = np.linspace(*study.speeds)
    diagrams = {name: stability_diagram(saturated_tangent(s), speeds)
                for name, s in systems.items()}
    res = _klingel(study, systems["free wheelset"])
    lb = rigid_bogie_wavelength(saturated_tangent(systems["bogie"]), car.half_wheelbase)
    res["rigid_bogie_wavelength"] = lb
    res |= _hunting(study, "bogie", systems["bogie"], "y_1", speeds, lb)
    res |= _hunting(replace(study, growth_duration=study.car_growth_duration), "car",
                    systems["whole car"], "wheelset1.z", speeds, lb)
    if study.subcritical_start is not None:
        res["bogie_lowest_limit_cycle_speed"] = _lowest_limit_cycle(
            study, systems["bogie"], "y_1", res["bogie_critical_speed"])
    res["sprung_kalker_critical_speed"] = critical_speed(systems["sprung wheelset"], speeds)
    res["sprung_critical_speed"] = critical_speed(saturated_tangent(systems["sprung wheelset"]),
                                                  speeds)
    _figure(study, systems, diagrams, res, out / "hunting_stability.png")
    sweep = _conicity_sweep(study, car)
    _sweep_figure(study, sweep, out / "critical_speed_vs_conicity.png")
    with (out / "critical_speed_vs_conicity.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["conicity", "bogie_tangent", "bogie_kalker", "car_tangent", "car_kalker"])
        for g in study.conicities:
            w.writerow([g] + [sweep[k, law, g] for k in ("bogie", "car")
                              for law in ("tangent", "kalker")])
    res["conicity_sweep"] = sweep
    with (out / "hunting_stability.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["quantity", "value"])
        for k, v in res.items():
            if np.isscalar(v) or v is None:
                w.writerow([k, v])
    _check_claims(res, study)
    for k, v in res.items():
        if np.isscalar(v) or v is None:
            print(f"{k:36s} {v}")
    print(f"wrote {out.resolve()}")
    return res


def _klingel(study: Study, ws) -> dict:
    """The free wheelset's wavelength: eigenvalue at low speed, time simulation."""
    run = simulate(ws, study.klingel_sim_speed, duration=study.klingel_sim_duration,
                   initial={"y": 1e-3})
    return {"klingel_wavelength": ws.klingel_wavelength(),
            "free_wavelength_eigen": least_damped(ws, study.klingel_speed).wavelength,
            "free_wavelength_sim": wavelength(run, "y"), "free_run": run}


def _hunting(study: Study, key: str, system, dof: str, speeds, rigid_bogie: float) -> dict:
    """Critical speed, its onset in the time domain and the limit cycle of ``system`` (results
    keyed ``key``_...), the motion read on ``dof`` (the front wheelset's lateral)."""
    tangent = saturated_tangent(system)
    vc = critical_speed(tangent, speeds)
    if vc is None:
        raise SystemExit(f"hunting_stability: the {key} is stable up to {speeds[-1]} m/s: "
                         "raise the diagram's top speed")
    factors = (1 - study.onset_bracket, 1 + study.onset_bracket)
    runs = {f: simulate(system, f * vc, duration=study.growth_duration,
                        initial={dof: study.disturbance}) for f in factors}
    sigma = {f: growth_rate(r.t, r.lateral(dof)) for f, r in runs.items()}
    out = {"critical_speed": vc, "critical_speed_kmh": vc * 3.6,
           "kalker_critical_speed": critical_speed(system, speeds),
           "wavelength_at_critical": least_damped(tangent, vc).wavelength,
           "growth_below": sigma[factors[0]], "growth_above": sigma[factors[1]],
           "eigen_growth_below": least_damped(tangent, factors[0] * vc).eigenvalue.real,
           "eigen_growth_above": least_damped(tangent, factors[1] * vc).eigenvalue.real,
           "onset_speed": None, "bracket_runs": runs}
    if study.onset_rtol is not None:
        out["onset_speed"] = onset_speed(system, factors[0] * vc, factors[1] * vc, dof=dof,
                                         disturbance=study.disturbance,
                                         duration=study.growth_duration, rtol=study.onset_rtol)
        out["onset_over_critical_minus_1"] = out["onset_speed"] / vc - 1
    lc = simulate(system, study.limit_cycle_factor * vc, duration=study.limit_cycle_duration,
                  initial={dof: study.limit_cycle_start})
    y, t = np.abs(lc.lateral(dof)), lc.t
    out |= {"limit_cycle_run": lc, "limit_cycle_dof": dof, "limit_cycle_speed": lc.speed,
            "limit_cycle_amplitude": y[t > t[-1] - study.window].max(),
            "limit_cycle_amplitude_before": y[(t > t[-1] - 2 * study.window)
                                              & (t <= t[-1] - study.window)].max(),
            "limit_cycle_wavelength": wavelength(lc, dof, last_share=0.3)}
    out["limit_cycle_over_klingel"] = out["limit_cycle_wavelength"] / system.klingel_wavelength()
    out["limit_cycle_over_rigid_bogie"] = out["limit_cycle_wavelength"] / rigid_bogie
    return {f"{key}_{k}": v for k, v in out.items()}


def _conicity_sweep(study: Study, car) -> dict:
    """Critical speeds [m/s] of the bogie and the whole car against the conicity: the saturated
    tangent's and Kalker's (None where stable on the sweep's grid)."""
    speeds = np.linspace(*study.sweep_speeds)
    out = {}
    for gamma in study.conicities:
        contact = replace(study.contact, conicity=float(gamma))
        for key, build in (("bogie", bogie), ("car", whole_car)):
            system = build(car, contact)
            out[key, "tangent", gamma] = critical_speed(saturated_tangent(system), speeds)
            out[key, "kalker", gamma] = critical_speed(system, speeds)
    return out


def _sweep_figure(study: Study, sweep: dict, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    g = np.array(study.conicities)
    for key, color in (("bogie", "C2"), ("car", "C3")):
        for law, ls in (("tangent", "-"), ("kalker", "--")):
            v = [sweep[key, law, x] for x in study.conicities]
            v = np.array([np.nan if x is None else 3.6 * x for x in v])
            ax.semilogx(g, v, ls, color=color, marker="o", ms=3,
                        label=f"{key}, {'saturated tangent' if law == 'tangent' else 'Kalker'}")
    ax.axvline(study.contact.conicity, color="k", ls=":", lw=1, label="default conicity")
    ax.set(xlabel="equivalent conicity [-]", ylabel="critical speed [km/h]",
           title="Critical speed against conicity (rigid straight track)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _lowest_limit_cycle(study: Study, b, dof: str, vc: float) -> float:
    """The lowest speed [m/s] at which a large disturbance ends on a limit cycle (bisection
    between 0.5 v_c, assumed to decay, and v_c)."""

    def sustained(v: float) -> bool:
        run = simulate(b, v, duration=study.limit_cycle_duration,
                       initial={dof: study.subcritical_start})
        y, t = np.abs(run.lateral(dof)), run.t
        return y[t > t[-1] - study.window].max() > 0.5 * study.contact.flange_clearance

    lo, hi = 0.5 * vc, vc
    while hi - lo > study.subcritical_rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if sustained(mid) else (mid, hi)
    return 0.5 * (lo + hi)


def _check_claims(res: dict, study: Study) -> None:
    """The script's claims, raised as SystemExit with what failed (kept under python -O)."""
    lk = res["klingel_wavelength"]
    for key in ("free_wavelength_eigen", "free_wavelength_sim"):
        if not abs(res[key] / lk - 1) < KLINGEL_TOL:
            raise SystemExit(f"hunting_stability: claim not met: {key} = {res[key]:.4f} m should "
                             f"be within {KLINGEL_TOL:g} of Klingel's {lk:.4f} m")
    for key in ("bogie", "car"):
        r = {k[len(key) + 1:]: v for k, v in res.items() if k.startswith(key + "_")}
        if not (r["growth_below"] < 0 < r["growth_above"]):
            raise SystemExit(f"hunting_stability: claim not met: {key}: the disturbance should "
                             f"decay at {1 - study.onset_bracket:g} v_c and grow at "
                             f"{1 + study.onset_bracket:g} v_c: growth rates "
                             f"{r['growth_below']:.4g}, {r['growth_above']:.4g} 1/s")
        if study.onset_bracket > ONSET_TOL:
            if not abs(r["onset_over_critical_minus_1"]) < ONSET_TOL:
                raise SystemExit(f"hunting_stability: claim not met: {key}: onset "
                                 f"{r['onset_speed']:.3f} m/s should be within {ONSET_TOL:g} "
                                 f"of the critical speed {r['critical_speed']:.3f} m/s")
        amp, before = r["limit_cycle_amplitude"], r["limit_cycle_amplitude_before"]
        if not (abs(amp / before - 1) < STATIONARY_TOL and amp > study.contact.flange_clearance):
            raise SystemExit(f"hunting_stability: claim not met: {key}: the limit cycle's "
                             f"amplitude {amp * 1e3:.3f} mm (window before: {before * 1e3:.3f} "
                             f"mm) should be stationary within {STATIONARY_TOL:g} and beyond "
                             f"the clearance {study.contact.flange_clearance * 1e3:g} mm")


def _figure(study: Study, systems: dict, diagrams: dict, res: dict, path: Path) -> Path:
    fig, ax = plt.subplots(2, 2, figsize=(13, 9), constrained_layout=True)
    for name, modes in diagrams.items():
        v = np.array([m.speed for m in modes])
        ax[0, 0].plot(v * 3.6, [m.damping_ratio for m in modes], label=name)
        ax[0, 1].plot(v * 3.6, [m.wavelength for m in modes], label=name)
    ax[0, 0].axhline(0, color="k", lw=0.8)
    for key, ls in (("bogie", ":"), ("car", "-.")):
        vc = res[f"{key}_critical_speed"]
        ax[0, 0].axvline(vc * 3.6, color="k", ls=ls, label=f"{key} v_c = {vc * 3.6:.1f} km/h")
    ax[0, 0].set(xlabel="speed [km/h]", ylabel="damping ratio of the least damped mode [-]",
                 title="(a) stability diagram (saturated law's tangent at rest)",
                 ylim=(-0.2, 0.6))
    ax[0, 1].axhline(res["klingel_wavelength"], color="k", ls="--", label="Klingel")
    ax[0, 1].axhline(res["rigid_bogie_wavelength"], color="grey", ls="--",
                     label="rigid bogie (kinematic)")
    ax[0, 1].set(xlabel="speed [km/h]", ylabel="wavelength 2 pi v / omega [m]",
                 title="(b) wavelength of the least damped mode", ylim=(0, 60))
    for f, run in res["bogie_bracket_runs"].items():
        ax[1, 0].semilogy(run.t, np.abs(run.lateral("y_1")), lw=0.8,
                          label=f"{f:.2f} v_c: sigma = "
                                f"{growth_rate(run.t, run.lateral('y_1')):+.3f} 1/s")
    ax[1, 0].set(xlabel="t [s]", ylabel="|y_1| [m]",
                 title=f"(c) bogie, front wheelset from {study.disturbance * 1e3:g} mm")
    for key in ("bogie", "car"):
        lc, dof = res[f"{key}_limit_cycle_run"], res[f"{key}_limit_cycle_dof"]
        ax[1, 1].plot(lc.t * lc.speed, lc.lateral(dof) * 1e3, lw=0.8,
                      label=f"{key} at {lc.speed * 3.6:.0f} km/h: wavelength "
                            f"{res[f'{key}_limit_cycle_wavelength']:.2f} m = "
                            f"{res[f'{key}_limit_cycle_over_klingel']:.3f} x Klingel")
    for s in (1, -1):
        ax[1, 1].axhline(s * study.contact.flange_clearance * 1e3, color="k", ls=":",
                         label="flangeway clearance" if s > 0 else None)
    ax[1, 1].set(xlabel="distance [m]", ylabel="front wheelset lateral displacement [mm]",
                 title=f"(d) limit cycles at {study.limit_cycle_factor:g} v_c")
    for a in ax.ravel():
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle(f"Hunting on rigid straight track: wheelsets, bogie and car of "
                 f"{study.vehicle}, conicity {study.contact.conicity:g}")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


if __name__ == "__main__":
    main(sys.argv[1:])
