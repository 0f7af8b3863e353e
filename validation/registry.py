"""One registry of validation cases: each has a name, its source (equation or figure), what is
compared, the reference, a tolerance and why.  It feeds the pytest suite
(tests/test_validation_registry.py) and the report (``vbi-exudyn validate``).

Three kinds, kept apart (STYLE 7): ``closed form`` / ``literature`` (physics tolerances) and
``formulation`` (formulation against formulation, tighter).  A case's ``run`` returns the
measured error in the unit its tolerance is given in, and optionally a figure.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

#: [m] the paper's Table 1 span
SPAN = 30.0


@dataclass(frozen=True)
class Outcome:
    """What a case measured: ``error`` (compared with the tolerance) and a one-line detail."""

    error: float
    detail: str
    figure: object = None  #: a matplotlib Figure, or None


@dataclass(frozen=True)
class ValidationCase:
    name: str
    kind: str  #: "closed form", "literature" or "formulation"
    source: str  #: equation, figure or reference
    quantity: str  #: what is compared, and how the error is measured
    tolerance: float  #: in the unit of Outcome.error
    why: str  #: why this tolerance
    run: Callable[[], Outcome] = field(repr=False)
    quick: bool = True  #: part of ``validate --quick`` and the default test suite


@dataclass
class CaseResult:
    case: ValidationCase
    outcome: Outcome | None
    seconds: float
    error_message: str = ""

    @property
    def passed(self) -> bool:
        return self.outcome is not None and self.outcome.error <= self.case.tolerance


# ----------------------------------------------------------------------------- builders
def _section():
    from vbi_exudyn import table1_section

    return table1_section()


def _straight(elements=20, ratio=0.02, **kw):
    from vbi_exudyn import Bridge, RayleighDamping

    return Bridge(spans=(SPAN,), section=_section(), elements_per_span=elements,
                  damping=RayleighDamping(ratio=ratio), **kw)


def _beam():
    s = _section()
    EI, mu = s.E * s.Iz, s.mass_per_length
    return EI, mu, np.pi / (2 * SPAN**2) * math.sqrt(EI / mu)


def _rel(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def _frequency_case(kind: str, elements: int) -> Outcome:
    from vbi_exudyn import build_bridge

    s = _section()
    fe = build_bridge(_straight(elements))
    modes = fe.eigen(8)
    full = np.array([fe.full(modes.shapes[:, j]) for j in range(8)])  # (8, n_nodes, 6)
    comp = {"vertical": 1, "lateral": 2, "torsion": 3}[kind]
    dominant = [j for j in range(8) if np.argmax(np.abs(full[j]).sum(axis=0)) == comp]
    f_fe = modes.frequencies_hz[dominant[0]]
    if kind == "torsion":
        f_ref = 1 / (2 * SPAN) * math.sqrt(s.shear_modulus * s.J / s.polar_mass)
    else:
        EI = s.E * (s.Iz if kind == "vertical" else s.Iy)
        f_ref = math.pi / (2 * SPAN**2) * math.sqrt(EI / s.mass_per_length)
    return Outcome(abs(f_fe / f_ref - 1), f"FE {f_fe:.5f} Hz vs closed form {f_ref:.5f} Hz")


def _curved_case(R: float) -> Outcome:
    from validation.curved_beam import curved_beam_out_of_plane_frequencies
    from vbi_exudyn import Bridge, build_bridge

    ref = curved_beam_out_of_plane_frequencies(_section(), SPAN, R, 3)[0]
    fe = build_bridge(Bridge(spans=(SPAN,), section=_section(), radius=R, elements_per_span=60))
    f = fe.eigen(6).frequencies_hz
    f_fe = f[np.argmin(np.abs(f - ref))]
    return Outcome(abs(f_fe / ref - 1), f"FE {f_fe:.5f} Hz vs Vlasov {ref:.5f} Hz (R = {R:g} m)")


def _fryba_case(alpha: float) -> Outcome:
    from validation.references import fryba_moving_force
    from vbi_exudyn import MovingForce, Scenario, solve

    EI, mu, f1 = _beam()
    v = alpha * 2 * f1 * SPAN
    sc = Scenario(bridge=_straight(ratio=0.0), train=MovingForce(axle_loads=(150e3,)), speed=v,
                  tail=0.3)
    r = solve(sc, dt=2e-4)
    ref = fryba_moving_force(r.t, P=150e3, v=v, L=SPAN, EI=EI, mu=mu, n_modes=30)
    w = r.bridge_displacement(SPAN / 2)
    return Outcome(_rel(w, ref), f"alpha = {alpha}: peak {1e3 * np.abs(ref).max():.4f} mm",
                   _overlay(r.t, w, ref, "midspan deflection [m]", f"moving force, alpha = {alpha}"))


def _sprung_case() -> Outcome:
    from validation.references import sprung_mass_modal
    from vbi_exudyn import OutputRequest, Scenario, SprungMass, TrackPosition, solve

    EI, mu, _ = _beam()
    bridge = _straight(ratio=0.0, track=TrackPosition(e1=-0.75, e2=0.75, h=0.0))
    p = dict(body_mass=30e3, stiffness=1.5e6, damping=3e4, wheel_mass=3e3)
    sc = Scenario(bridge=bridge, train=SprungMass(**p), speed=40.0)
    r = solve(sc, dt=1e-4, output=OutputRequest(every=10))
    ref = sprung_mass_modal(r.t, v=40.0, L=SPAN, EI=EI, mu=mu, zeta=0.0, n_modes=30, **p)
    err = max(_rel(r.bridge_displacement(SPAN / 2), ref["bridge_deflection"]),
              _rel(r.vehicle_acceleration[:, 0], ref["body_acceleration"]))
    return Outcome(err, "max of midspan deflection and body acceleration errors",
                   _overlay(r.t, r.vehicle_acceleration[:, 0], ref["body_acceleration"],
                            "body acceleration [m/s^2]", "sprung mass vs modal solution"))


def _cancellation_case() -> Outcome:
    """Free vibration after one force at the first cancellation speed vs at a nearby speed."""
    from validation.references import cancellation_speeds
    from vbi_exudyn import MovingForce, Scenario, solve

    _, _, f1 = _beam()
    amps = []
    for v in (cancellation_speeds(f1, SPAN, 1)[0], 0.8 * cancellation_speeds(f1, SPAN, 1)[0]):
        sc = Scenario(bridge=_straight(ratio=0.0), train=MovingForce(axle_loads=(150e3,)),
                      speed=v, tail=0.6)
        r = solve(sc, dt=2e-4)
        after = r.t > SPAN / v
        amps.append(np.max(np.abs(r.bridge_displacement(SPAN / 2)[after])))
    return Outcome(amps[0] / amps[1], f"free amplitude {amps[0]:.2e} m at v = 2 f1 L / 3 vs "
                   f"{amps[1]:.2e} m at 0.8 of it")


def _identity_case() -> Outcome:
    from vbi_exudyn import Bridge, Scenario, SolverOptions, default_car3d, kmh, solve

    sc = Scenario(bridge=Bridge(spans=(SPAN,), section=_section(), elements_per_span=4,
                                radius=2500.0), train=default_car3d(), speed=kmh(300),
                  duration=0.2)
    opt = SolverOptions(dt=5e-4, stabilization="none")
    a, b = solve(sc, "condensation", options=opt), solve(sc, "dense", options=opt)
    return Outcome(_rel(a.contact_forces, b.contact_forces), "contact forces, 400 steps")


def _exudyn_case() -> Outcome:
    from vbi_exudyn import Scenario, default_car3d, kmh, solve, table1_bridge
    from vbi_exudyn.compare import compare

    sc = Scenario(bridge=table1_bridge(radius=5000.0), train=default_car3d(), speed=kmh(300),
                  duration=0.2)
    a, b = solve(sc, "condensation"), solve(sc, "exudyn")
    cmp = compare(a, b, quantities=["bridge.vertical", "bridge.radial", "bridge.torsion"])
    worst = max(d.max_rel for d in cmp.diffs.values())
    return Outcome(float(worst), "max over bridge vertical/radial/torsion, 0.2 s of the main job",
                   _overlay(a.t, b.bridge["vertical"][:, 0], a.bridge["vertical"][:, 0],
                            "midspan vertical [m]", "exudyn vs condensation"))


def _half_car_three_modes() -> Outcome:
    """Paper Sec. 3, Fig. 6: a 4-DOF vehicle at 25 m/s over a simply supported bridge, FE
    against a 3-mode modal solution (Omenzetter's approach; our own modal solver)."""
    from validation.references import half_car_modal
    from vbi_exudyn import HalfCar, OutputRequest, Scenario, TrackPosition, solve
    from vbi_exudyn.library.vehicles import sks300_half_car

    EI, mu, _ = _beam()
    car: HalfCar = sks300_half_car()
    v = 25.0
    bridge = _straight(ratio=0.0, track=TrackPosition(e1=-0.75, e2=0.75, h=0.0))
    r = solve(Scenario(bridge=bridge, train=car, speed=v), dt=2e-4, output=OutputRequest(every=5))
    ref = half_car_modal(r.t, body_mass=car.body_mass, pitch_inertia=car.body_pitch_inertia,
                         half_wheelbase=car.half_wheelbase, stiffness=car.stiffness,
                         damping=car.damping, wheel_mass=car.wheel_mass, v=v, L=SPAN, EI=EI,
                         mu=mu, zeta=0.0, n_modes=3)
    e_b = _rel(r.bridge_displacement(SPAN / 2), ref["bridge_deflection"])
    e_v = _rel(r.vehicle_displacement[:, 0], ref["body_displacement"])
    return Outcome(max(e_b, e_v), f"bridge {e_b:.2%}, vehicle body {e_v:.2%} (paper: 1.16 %, "
                   "1.99 %)", _overlay(r.t, r.bridge_displacement(SPAN / 2),
                                       ref["bridge_deflection"], "midspan deflection [m]",
                                       "SKS-300 half car, 25 m/s: FE vs 3 modes"))


def _impact_spectrum(speed_parameters=(0.1, 0.2), dt=4e-4) -> Outcome:
    """Paper Fig. 9 (vertical): impact factor of eight moving loads against the speed
    parameter S, FE against the superposed closed-form series."""
    from validation.references import moving_forces, static_deflection
    from vbi_exudyn import MovingForce, Scenario, solve
    from vbi_exudyn.post.indices import impact_factor

    EI, mu, f1 = _beam()
    n, d, P = 8, 24.0, 150e3  # eight axles 24 m apart (one load pair per vehicle, Fig. 9)
    offsets = np.arange(n) * d
    worst, spec = 0.0, []
    for S in speed_parameters:
        v = S * 2 * np.pi * f1 * SPAN / np.pi  # Eq. (30): S = pi v / (omega L)
        sc = Scenario(bridge=_straight(ratio=0.0), speed=v, train=MovingForce(
            axle_loads=(P,) * n, axle_spacings=(d,) * (n - 1)))
        r = solve(sc, dt=dt)
        ref = moving_forces(r.t, loads=[P] * n, offsets=offsets, v=v, L=SPAN, EI=EI, mu=mu,
                            n_modes=30)
        stat = sum(static_deflection(SPAN / 2, v * r.t - o, P=P, L=SPAN, EI=EI) for o in offsets)
        i_fe = impact_factor(r.bridge_displacement(SPAN / 2), stat)
        i_ref = impact_factor(ref, stat)
        spec.append((S, i_fe, i_ref))
        worst = max(worst, abs(i_fe - i_ref))
    return Outcome(worst, "; ".join(f"S={S}: I={a:.4f} (ref {b:.4f})" for S, a, b in spec))


def _overlay(t, value, reference, ylabel, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(6, 4.5), sharex=True, constrained_layout=True)
    ax[0].plot(t, reference, label="reference")
    ax[0].plot(t, value, "--", label="vbi-exudyn")
    ax[0].set(ylabel=ylabel, title=title)
    ax[0].legend(fontsize=8)
    ax[1].plot(t, np.asarray(value) - np.asarray(reference), color="C3")
    ax[1].set(xlabel="t [s]", ylabel="difference")
    for a in ax:
        a.grid(alpha=0.3)
    return fig


REGISTRY: list[ValidationCase] = [
    ValidationCase("ss_beam_vertical_f1", "closed form", "f1 = pi/(2L^2) sqrt(EI/m)",
                   "first vertical frequency, 20 elements, relative error", 1e-3,
                   "issue 2: 0.1 % at 20 elements (Hermite cubic, error ~ h^4)",
                   lambda: _frequency_case("vertical", 20)),
    ValidationCase("ss_beam_lateral_f1", "closed form", "f1 = pi/(2L^2) sqrt(EI_y/m)",
                   "first lateral frequency, 20 elements, relative error", 1e-3,
                   "as the vertical", lambda: _frequency_case("lateral", 20)),
    ValidationCase("ss_beam_torsion_f1", "closed form", "f1 = 1/(2L) sqrt(GJ/rho I_p)",
                   "first torsional frequency, 40 elements, relative error", 1e-3,
                   "linear consistent torsion errs by (kh)^2/24: 1.03e-3 at 20, 2.6e-4 at 40 el",
                   lambda: _frequency_case("torsion", 40)),
    ValidationCase("curved_beam_R100", "closed form", "Vlasov curved beam without warping "
                   "(docs/curved_beam.md)", "first out-of-plane frequency, R = 100 m, 60 el",
                   5e-3, "issue 2: 0.5 %", lambda: _curved_case(100.0)),
    ValidationCase("curved_beam_R1000", "closed form", "as above", "R = 1000 m", 5e-3,
                   "issue 2: 0.5 %", lambda: _curved_case(1000.0)),
    ValidationCase("fryba_alpha_0.3", "closed form", "Fryba 1999 Ch. 1 series (undamped)",
                   "midspan history, max error / peak", 5e-3, "issue 2: 0.5 % of the peak",
                   lambda: _fryba_case(0.3)),
    ValidationCase("fryba_alpha_1.0", "closed form", "Fryba 1999 at the critical speed",
                   "midspan history, max error / peak", 5e-3, "issue 2: 0.5 % of the peak",
                   lambda: _fryba_case(1.0)),
    ValidationCase("sprung_mass_modal", "closed form", "independent modal solution "
                   "(validation/references.py, 30 modes, solve_ivp rtol 1e-10)",
                   "max of deflection and body-acceleration errors / peak", 1e-2,
                   "issue 2: 1 %", _sprung_case),
    ValidationCase("cancellation_speed", "literature", "Yang, Yau & Wu 2004: v = 2 f1 L/(2i+1)",
                   "free-vibration amplitude at the cancellation speed / at 0.8 of it", 5e-2,
                   "the first mode's free vibration vanishes; higher modes leave ~1 %",
                   _cancellation_case),
    ValidationCase("half_car_3_modes_fig6", "literature", "paper Sec. 3, Fig. 6 (Omenzetter "
                   "[42]: 3-mode modal solution)", "FE vs 3 modes: max error / peak of midspan "
                   "deflection and body displacement", 3e-2,
                   "the paper reports 1.16 % and 1.99 % for this comparison (mode truncation)",
                   _half_car_three_modes),
    ValidationCase("impact_factor_spectrum_fig9", "closed form", "paper Fig. 9(a), Eqs. 30-31; "
                   "superposed Fryba series", "max |I_FE - I_ref| at S = 0.1, 0.2", 5e-3,
                   "0.5 % of the peak deflection (Fryba tolerance) in units of the static one",
                   _impact_spectrum),
    ValidationCase("impact_factor_spectrum_fig9_full", "closed form", "as above, S = 0.05..0.3",
                   "max |I_FE - I_ref|", 5e-3, "as above",
                   lambda: _impact_spectrum((0.05, 0.1, 0.15, 0.2, 0.25, 0.3), 4e-4), quick=False),
    ValidationCase("condensed_vs_dense_eq23", "formulation", "paper Eq. 23 (literal, dense)",
                   "contact forces, max difference / peak", 1e-8,
                   "the same discrete equations: round-off only", _identity_case),
    ValidationCase("exudyn_vs_condensation_bridge", "formulation", "issue 3",
                   "bridge displacements, max difference / peak", 5e-3,
                   "issue 3: 0.5 % of the peak", _exudyn_case),
]


def run_cases(*, quick: bool = True, names: list[str] | None = None) -> list[CaseResult]:
    """Run the registered cases (``quick`` ones only by default); failures are recorded, not
    raised, so that one broken case does not hide the others."""
    out = []
    for case in REGISTRY:
        if (quick and not case.quick) or (names and case.name not in names):
            continue
        start = time.perf_counter()
        try:
            outcome, msg = case.run(), ""
        except Exception as err:  # noqa: BLE001  (reported in the table)
            outcome, msg = None, f"{type(err).__name__}: {err}"
        out.append(CaseResult(case, outcome, time.perf_counter() - start, msg))
    return out


def table(results: list[CaseResult]) -> str:
    """Plain-text table of the results."""
    lines = [f"{'case':32s} {'kind':12s} {'error':>10s} {'tol':>8s}  ok   time"]
    for r in results:
        err = "error" if r.outcome is None else f"{r.outcome.error:10.2e}"
        lines.append(f"{r.case.name:32s} {r.case.kind:12s} {err:>10s} {r.case.tolerance:8.1e}  "
                     f"{'yes' if r.passed else 'NO ':3s} {r.seconds:5.1f}s")
    return "\n".join(lines)
