"""Validation of the lateral stability analysis on rigid track (vbi_exudyn.stability): Klingel's
wavelength, Routh-Hurwitz's critical speed of Wickens' wheelset, and the time simulation's
onset of hunting against the eigenvalues' critical speed (docs/lateral_stability.md).

Each function returns (errors by quantity, detail, figure or None) for the registry."""

from __future__ import annotations

import numpy as np
from scipy import optimize

#: [m/s] the free wheelset's eigenvalue against Klingel: low enough that inertia shifts the
#: wavelength by m v^2 / f ~ 1e-5
KLINGEL_EIGEN_SPEED = 5.0
#: [m/s, s] its nonlinear time simulation from 1 mm: five periods of Klingel's motion
KLINGEL_SIM_SPEED, KLINGEL_SIM_DURATION = 10.0, 8.0
#: [N/m, N m/rad] (k_y, k_psi) of the Routh-Hurwitz cases: the free wheelset (its gravitational
#: stiffness alone, 4.2 m/s), soft springs, Zhai's lateral with soft yaw (critical speeds 20-228
#: m/s; Zhai's full primary yaw stiffness is stable beyond 2000 m/s)
HURWITZ_SPRINGS = ((0.0, 0.0), (0.0, 1e5), (1e6, 1e6), (1e7, 1e6), (1e7, 1e4))
#: [m/s] grid on which the critical speeds are bracketed before bisection
SPEED_GRID = np.linspace(0.5, 2000.0, 400)
#: [m] initial lateral displacement of the onset runs (a small disturbance: u ~ 1e-3 of the
#: saturation, so the runs are linear to ~3e-4 of the creep forces)
ONSET_DISTURBANCE = 1e-5
#: [s] length of each onset run: bogie 30 hunting periods at 3.7 Hz; the whole car 16 s, because
#: its second bogie's hunting mode (0.5 1/s more damped, 0.02 Hz apart) beats in the front
#: wheelset's envelope and biases an 8 s fit by -0.04 1/s at v_c (-3e-3 at 16 s)
ONSET_DURATION = {"bogie": 8.0, "car": 16.0}
#: [-] onset bracket (1 -+ this) v_c and the bisection's relative tolerance
ONSET_BRACKET, ONSET_RTOL = 0.1, 1e-3


def _car():
    from vbi_exudyn.library.vehicles import zhai_passenger

    return zhai_passenger()


def klingel_case() -> tuple[dict, str]:
    """The free wheelset's wavelength over Klingel's - 1: eigenvalue at KLINGEL_EIGEN_SPEED and
    nonlinear time simulation at KLINGEL_SIM_SPEED."""
    from vbi_exudyn.specs.creep import CreepContact
    from vbi_exudyn.stability import free_wheelset, least_damped, simulate, wavelength

    ws = free_wheelset(_car(), CreepContact())
    lk = ws.klingel_wavelength()
    l_eig = least_damped(ws, KLINGEL_EIGEN_SPEED).wavelength
    run = simulate(ws, KLINGEL_SIM_SPEED, duration=KLINGEL_SIM_DURATION, initial={"y": 1e-3})
    l_sim = wavelength(run, "y")
    errors = {"eigenvalue": abs(l_eig / lk - 1), "time simulation": abs(l_sim / lk - 1)}
    return errors, (f"Klingel {lk:.4f} m; eigenvalue at {KLINGEL_EIGEN_SPEED:g} m/s "
                    f"{l_eig:.4f} m, time simulation at {KLINGEL_SIM_SPEED:g} m/s {l_sim:.4f} m")


def hurwitz_case() -> tuple[dict, str]:
    """Wickens' wheelset without spin: |v_c(eigenvalues) / v_c(Routh-Hurwitz) - 1|, worst of
    HURWITZ_SPRINGS; the Hurwitz determinant is written from the parameters and its root found
    by brentq."""
    from vbi_exudyn.specs.creep import CreepContact
    from vbi_exudyn.stability import critical_speed, sprung_wheelset, wheelset_hurwitz

    car = _car()
    worst, lines = 0.0, []
    for ky, kpsi in HURWITZ_SPRINGS:
        ws = sprung_wheelset(car, CreepContact(spin=False), lateral_stiffness=ky,
                             yaw_stiffness=kpsi)
        f = ws.creep

        def h3(v, ws=ws, f=f, ky=ky, kpsi=kpsi):
            return wheelset_hurwitz(speed=v, mass=car.wheelset_mass,
                                    yaw_inertia=car.wheelset_yaw_inertia,
                                    lateral_stiffness=ky, yaw_stiffness=kpsi, f11=f.f11,
                                    f22=f.f22 * ws.lateral_load_transfer,
                                    wheel_radius=ws.wheel_radius,
                                    half_gauge=ws.half_gauge, conicity=ws.contact.conicity,
                                    axle_load=2 * ws.wheel_load)

        v_eig = critical_speed(ws, SPEED_GRID)
        unstable = np.array([not h3(v) > 0 for v in SPEED_GRID])
        i = int(np.argmax(unstable)) if unstable.any() and not unstable[0] else None
        if v_eig is None or i is None:
            raise RuntimeError(f"k_y = {ky:g}, k_psi = {kpsi:g}: no critical speed on the grid "
                               f"(eigenvalues: {v_eig}, Hurwitz sign change: {i})")
        v_rh = optimize.brentq(h3, SPEED_GRID[i - 1], SPEED_GRID[i], rtol=1e-12)
        worst = max(worst, abs(v_eig / v_rh - 1))
        lines.append(f"({ky:.0e}, {kpsi:.0e}): {v_eig:.3f} / {v_rh:.3f} m/s")
    return {"": worst}, "k_y, k_psi: eigenvalues / Routh-Hurwitz " + "; ".join(lines)


def onset_case(model: str) -> tuple[dict, str]:
    """``model`` "bogie" (Zhai's bogie under a laterally fixed body) or "car" (the whole car):
    |onset / v_c - 1|, v_c from the eigenvalues of the saturated law's tangent at rest, the
    onset bisected in the nonlinear time simulation (SHE saturation, flange) on the growth of
    the front wheelset's envelope from ONSET_DISTURBANCE."""
    from vbi_exudyn.specs.creep import CreepContact
    from vbi_exudyn.stability import (
        bogie,
        critical_speed,
        onset_speed,
        saturated_tangent,
        whole_car,
    )

    build, dof = {"bogie": (bogie, "y_1"), "car": (whole_car, "wheelset1.z")}[model]
    b = build(_car(), CreepContact())
    vc = critical_speed(saturated_tangent(b), np.linspace(10.0, 400.0, 40))
    v_kalker = critical_speed(b, np.linspace(10.0, 400.0, 40))
    vo = onset_speed(b, (1 - ONSET_BRACKET) * vc, (1 + ONSET_BRACKET) * vc, dof=dof,
                     disturbance=ONSET_DISTURBANCE, duration=ONSET_DURATION[model], rtol=ONSET_RTOL)
    return {"": abs(vo / vc - 1)}, (f"eigenvalues (saturated tangent) v_c = {vc:.3f} m/s "
                                    f"({vc * 3.6:.1f} km/h), time-simulation onset {vo:.3f} m/s "
                                    f"(bisection to {ONSET_RTOL:g}); Kalker's unsaturated "
                                    f"coefficients: {v_kalker:.3f} m/s")


#: [-] the condensation solver's runs at (1 -+ this) v_c of the whole car
VBI_BRACKET = 0.03
#: [s] and [s] their length and step; the growth rate is fitted after VBI_SETTLE
VBI_DURATION, VBI_DT, VBI_SETTLE = 10.0, 1e-3, 2.0
#: [m] the disturbance: alignment irregularities of 1-1.2 m wavelength only, far from the
#: hunting wavelength (~31 m), which start the lateral motion (~0.2 mm) without forcing it
VBI_WAVELENGTHS = (1.0, 1.2)


def bridge_solver_case(solver: str) -> tuple[dict, str]:
    """The whole car in a bridge formulation with creep, ``solver`` "condensation" (the 31-DOF
    car, its own creep law) or "exudyn" (once it implements creep); a 30 m bridge, then the
    rigid track beyond it: the growth rates of the front wheelset's lateral motion at
    (1 -+ VBI_BRACKET) v_c, interpolated to zero, against v_c from the eigenvalues of
    stability.whole_car's saturated tangent."""
    from vbi_exudyn import (
        Bridge,
        Irregularities,
        Scenario,
        SolverOptions,
        TrackPosition,
        solve,
        table1_section,
    )
    from vbi_exudyn.specs.creep import CreepContact
    from vbi_exudyn.stability import critical_speed, growth_rate, saturated_tangent, whole_car

    car, contact = _car(), CreepContact()
    vc = critical_speed(saturated_tangent(whole_car(car, contact)), np.linspace(10.0, 400.0, 40))
    bridge = Bridge(spans=(30.0,), section=table1_section(), elements_per_span=6,
                    track=TrackPosition(e1=-0.75, e2=0.75))
    speeds = ((1 - VBI_BRACKET) * vc, (1 + VBI_BRACKET) * vc)
    sigma = []
    for v in speeds:
        sc = Scenario(bridge=bridge, train=car, speed=v, creep=contact,
                      irregularities=Irregularities(seed=3, vertical=False, n_terms=50,
                                                    wavelengths=VBI_WAVELENGTHS),
                      front_start=0.0, duration=VBI_DURATION)
        r = solve(sc, solver, options=SolverOptions(dt=VBI_DT))
        i = r.vehicle_dofs.index("vehicle0.wheelset1.z")
        y = r.vehicle_equilibrium[i] + r.vehicle_displacement[:, i]
        settled = r.t > VBI_SETTLE
        sigma.append(growth_rate(r.t[settled], y[settled]))
    onset = speeds[0] - sigma[0] * (speeds[1] - speeds[0]) / (sigma[1] - sigma[0])
    return {"": abs(onset / vc - 1)}, (
        f"eigenvalues (saturated tangent) v_c = {vc:.3f} m/s; {solver}: growth "
        f"{sigma[0]:+.4f} 1/s at {speeds[0]:.2f} m/s, {sigma[1]:+.4f} 1/s at {speeds[1]:.2f} "
        f"m/s, zero at {onset:.3f} m/s")
