"""Cross-validation grid: the Exudyn formulation (full-FE bridge) against the condensation solver.

Formulation against formulation (issue 3): straight and curved (R = 2500, 10000 m) track, one
and three vehicles, 100 and 300 km/h, no self-excitations, cant none and balanced (balanced only
on curves: on straight track it is none).  Both solvers share the scenario, the FE bridge and
the time step, nothing else.

Fast variants run by default: DURATION seconds on a coarser mesh (ELEMENTS_PER_SPAN), with the
train already partly on the bridge at t = 0 (``front_start``) so that within the run the whole
first car, and for three vehicles the second car too, loads the span.  The full-length grid
(the whole train crosses the 20-element Table 1 bridge) is marked slow.

Compared: bridge displacements (vertical, radial, torsion) unfiltered, within 0.5 % of the
peak; contact forces (normal, tangential) and the car-body vertical acceleration within 2 % of
the peak, contact forces after the CONTACT_FILTER_HZ low-pass applied to both histories (rigid
contact turns element crossings into one-step multiplier spikes that two integrators resolve
differently, tests/test_exudyn_solver.py); the car-body lateral acceleration against an
absolute scale (LATERAL_ACCELERATION_SCALE), not its own peak, which is tiny.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pytest

from vbi_exudyn import Scenario, SolverOptions, Train, default_car3d, kmh, solve, table1_bridge
from vbi_exudyn.compare import compare
from vbi_exudyn.results import BRIDGE_QUANTITIES

pytest.importorskip("exudyn")
from vbi_exudyn.solvers import exudyn_solver  # noqa: E402,F401  (registers "exudyn")

#: [-] issue 3: bridge displacements relative to their peak
BRIDGE_TOLERANCE = 5e-3
#: [-] issue 3: contact forces and car-body vertical acceleration relative to their peak
FORCE_TOLERANCE = 2e-2
#: [Hz] low-pass for contact forces (both histories), as in tests/test_exudyn_solver.py
CONTACT_FILTER_HZ = 50.0
#: [m/s^2] scale of the car-body LATERAL acceleration (tolerance 2 % of it): the comfort limit
#: 0.10 g (paper Sec. 4.1, ``post.indices.CHINA_CARBODY_LATERAL_ACC_LIMIT``), the scale on which
#: the quantity is used.  Not its own peak: without self-excitations that is a few 1e-3 to 1e-2
#: m/s^2, and the formulations differ there by a physical modelling choice, not an error.
#: Measured (0.1 s, R = 2500 / 5000 / 10000 m, 300 km/h, uncanted): difference 3.2e-3 / 1.7e-3 /
#: 8.6e-4 m/s^2, linear in v^2/R; with gravity off 1.5e-4 / 4.7e-5 / 1.5e-5 (20-50x less); with
#: every spring's axes taken from body_b (bogie, wheelset: rolls less) instead of body_a (car,
#: bogie) 1.2e-3 / 5.6e-4.  So it is the weight-carrying preload acting along spring axes that
#: roll with the body (0.10 rad at R = 5000 m uncanted): first order in roll x preload, which
#: the absolute model has exactly and the linearised one approximately (its equilibrium roll
#: is 3 % larger at R = 5000 m, 16 % at R = 2500 m); balanced cant (roll ~ 0) removes it
LATERAL_ACCELERATION_SCALE = 0.10 * 9.81
#: [-] tolerance per quantity, relative to its scale (differences())
TOLERANCES = {"bridge.vertical": BRIDGE_TOLERANCE, "bridge.radial": BRIDGE_TOLERANCE,
              "bridge.torsion": BRIDGE_TOLERANCE, "contact.normal": FORCE_TOLERANCE,
              "contact.tangential": FORCE_TOLERANCE, "carbody.vertical": FORCE_TOLERANCE,
              "carbody.lateral": FORCE_TOLERANCE}
#: [s] fast variants: length of the run
DURATION = 0.2
#: [-] fast variants: elements per span (the shared FE model; coarser, same in both solvers)
ELEMENTS_PER_SPAN = 10
#: [-] fraction of DURATION after which the car that completes the loading enters the span
#: (the first car's last axle for one vehicle, the second car's first axle for three)
ENTRY_FRACTION = 1.0 / 3.0
#: [s] histories are compared from this time on.  At t = 0 the Exudyn result holds its initial
#: state, the rigid-track equilibrium of the pre-run (multipliers = static wheel loads), while
#: the condensation solver reports the consistent multipliers of the flexible start with wheels
#: on the undeformed deck: a jump of up to 4 % of the wheel load in one sample, which the 50 Hz
#: filter would smear over 20 ms.  Measured (straight, one car, 100 km/h): normal force 4.0e-2
#: from t = 0, 1.3e-2 from 1e-4 s, 2.6e-3 from 5e-4 s on, unchanged after that
START_SKIP = 1e-3
#: [-] radial displacement is judged relative to max(its peak, RADIAL_FLOOR x the vertical peak):
#: on straight track it is a coupling effect of the eccentric track, 1e-3 of the vertical
#: (0.9 um), whose relative difference means nothing; on curves its peak is above the floor
RADIAL_FLOOR = 1e-2
#: [-] tangential contact forces are judged relative to max(their peak, DERAIL_LIMIT x the
#: static wheel load): the force enters the safety checks as Y/Q against the derailment limit
#: 0.8 (Eq. 33, post.indices); on straight or balanced track its peak is a few hundred N
DERAIL_LIMIT = 0.8
#: [s] the shared time step (the paper's; issue 3: the same dt for both)
DT = 1e-4


@dataclass(frozen=True)
class Case:
    radius: float  #: [m] inf = straight
    vehicles: int
    speed_kmh: float
    cant: str | float

    @property
    def id(self) -> str:
        geo = "straight" if not math.isfinite(self.radius) else f"R{self.radius:.0f}"
        cant = "balanced" if self.cant == "balanced" else "nocant"
        return f"{geo}-{self.vehicles}car-{self.speed_kmh:.0f}kmh-{cant}"


def _grid() -> list[Case]:
    cases = []
    for radius, cants in ((math.inf, (0.0,)), (2500.0, (0.0, "balanced")),
                          (10000.0, (0.0, "balanced"))):
        for cant in cants:
            for n in (1, 3):
                for v in (100.0, 300.0):
                    cases.append(Case(radius, n, v, cant))
    return cases


GRID = _grid()


def scenario(case: Case, *, fast: bool) -> Scenario:
    car = default_car3d()
    train = car if case.vehicles == 1 else Train.uniform(car, case.vehicles)
    kw = {"elements_per_span": ELEMENTS_PER_SPAN} if fast else {}
    bridge = table1_bridge(radius=case.radius, cant=case.cant, **kw)
    v = kmh(case.speed_kmh)
    if not fast:
        return Scenario(bridge=bridge, train=train, speed=v)
    if case.vehicles == 1:
        lag = -car.body_layout()["wheelset4"][0]  # [m] last axle behind the front axle
    else:
        lag = -train.front_offsets[1]  # [m] second car's front axle behind the train's front
    front = lag - ENTRY_FRACTION * v * DURATION
    return Scenario(bridge=bridge, train=train, speed=v, front_start=front, duration=DURATION)


def _from(result, t0: float):
    """The result's histories from ``t0`` on (every time-indexed field sliced alike)."""
    keep = result.t >= t0 - 1e-12
    fields = {n: getattr(result, n)[keep] for n in (
        "t", "vehicle_displacement", "vehicle_acceleration", "carbody_acceleration",
        "contact_forces", "constraint_residual")}
    fields["bridge"] = {q: v[keep] for q, v in result.bridge.items()}
    fields["pseudo_static"] = {q: v[keep] for q, v in result.pseudo_static.items()}
    return dataclasses.replace(result, **fields)


def differences(ref, exu) -> dict[str, tuple[float, float]]:
    """Quantity -> (max |difference|, the scale it is judged on); pass = ratio <= tolerance."""
    ref, exu = _from(ref, START_SKIP), _from(exu, START_SKIP)
    bridge = compare(ref, exu, quantities=[f"bridge.{q}" for q in BRIDGE_QUANTITIES])
    forces = compare(ref, exu, quantities=["contact.normal", "contact.tangential"],
                     cutoff_hz=CONTACT_FILTER_HZ)
    car = compare(ref, exu, quantities=["carbody.vertical"])
    d = {k: q for c in (bridge, forces, car) for k, q in c.diffs.items()}
    out = {k: (q.max_abs, q.reference_peak) for k, q in d.items()}
    out["bridge.radial"] = (d["bridge.radial"].max_abs, max(
        d["bridge.radial"].reference_peak, RADIAL_FLOOR * d["bridge.vertical"].reference_peak))
    wheel_load = float(np.max(np.abs(ref.static_contact_forces[:, :2])))
    out["contact.tangential"] = (d["contact.tangential"].max_abs, max(
        d["contact.tangential"].reference_peak, DERAIL_LIMIT * wheel_load))
    lat_ref = ref.carbody_acceleration[..., 1]
    lat_exu = np.column_stack([np.interp(ref.t, exu.t, exu.carbody_acceleration[:, i, 1])
                               for i in range(exu.carbody_acceleration.shape[1])])
    out["carbody.lateral"] = (float(np.max(np.abs(lat_exu - lat_ref))),
                              LATERAL_ACCELERATION_SCALE)
    return out


def check(case: Case, *, fast: bool) -> dict[str, float]:
    """Run both formulations, assert every quantity within its tolerance; returns the ratios."""
    sc = scenario(case, fast=fast)
    opt = SolverOptions(dt=DT)
    ref, exu = solve(sc, "condensation", options=opt), solve(sc, "exudyn", options=opt)
    ratios = {k: a / s for k, (a, s) in differences(ref, exu).items()}
    failures = [f"{k}: {r:.2e} > {TOLERANCES[k]:.1e}" for k, r in ratios.items()
                if r > TOLERANCES[k]]
    print(case.id, " ".join(f"{k}={r:.2e}" for k, r in ratios.items()))
    assert not failures, f"{case.id}: " + "; ".join(failures)
    return ratios


#: cases that differ by a known modelling difference, not an error: 300 km/h on R = 2500 m
#: without cant is 0.28 g unbalanced, the car body rolls 0.20-0.24 rad and the inner wheels
#: nearly unload (condensation: -0.2 kN, a lifting wheel; Exudyn +6.7 kN).  The linearised model
#: and the absolute one then differ in the static split of the wheel loads by 6 % of the peak
#: (measured: normal 6.6e-2, bridge torsion 2.5e-2, car-body vertical 2.4e-2; fast variants),
#: second order in the roll (main job, 0.14 g: 1.5e-2).  Strict: a pass would mean a change
KNOWN_DIFFERENCES = {"R2500-1car-300kmh-nocant", "R2500-3car-300kmh-nocant"}


def _marks(case: Case):
    if case.id in KNOWN_DIFFERENCES:
        return [pytest.mark.xfail(strict=True, reason="0.28 g unbalanced: large-roll difference "
                                  "between the linearised and the absolute model")]
    return []


@pytest.mark.parametrize("case", [pytest.param(c, id=c.id, marks=_marks(c)) for c in GRID])
def test_cross_validation_fast(case):
    check(case, fast=True)


@pytest.mark.slow
@pytest.mark.parametrize("case", [pytest.param(c, id=c.id, marks=_marks(c)) for c in GRID])
def test_cross_validation_full_length(case):
    check(case, fast=False)
