"""Lateral stability on rigid track (vbi_exudyn.stability) against closed forms: Klingel's
kinematic wavelength, the free wheelset's instability, Routh-Hurwitz for Wickens' wheelset, the
linear equations as the Jacobian of the nonlinear forces, and the time simulation's onset of
hunting at the eigenvalues' critical speed."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vbi_exudyn.library.vehicles import zhai_passenger
from vbi_exudyn.specs.creep import CreepContact
from vbi_exudyn.stability import (
    bogie,
    critical_speed,
    eigenvalues,
    free_wheelset,
    growth_rate,
    least_damped,
    massless_yaw_critical_speed,
    rigid_bogie_wavelength,
    saturated_tangent,
    simulate,
    sprung_wheelset,
    wavelength,
    wheelset_hurwitz,
    whole_car,
)
from vbi_exudyn.stability.eigen import largest_real_part
from vbi_exudyn.stability.nonlinear import generalized_forces, she_factor
from vbi_exudyn.stability.systems import static_wheel_load

#: [kg m^2] Zhai's wheelset yaw inertia (set B, J_z)
YAW_INERTIA = 915.0
#: [-] the agreement asked of the wavelength against Klingel's
KLINGEL_TOL = 1e-2
#: [-] the agreement asked of the time simulation's onset against the eigenvalues' critical speed
ONSET_TOL = 5e-2


@pytest.fixture(scope="module")
def car():
    return zhai_passenger()


def test_massless_free_wheelset_hunts_at_klingels_wavelength(car):
    """The free wheelset in the massless limit follows Klingel's motion exactly: its
    eigenvalue's wavelength 2 pi v / omega is 2 pi sqrt(r0 l_a / gamma) at any speed (up to the
    gravitational stiffness and the spin terms against the creep forces: measured 4.3e-6)."""
    ws = free_wheelset(car, CreepContact(), mass_scale=1e-6)
    for v in (10.0, 50.0, 100.0):
        assert least_damped(ws, v).wavelength / ws.klingel_wavelength() - 1 == pytest.approx(
            0, abs=1e-5)


def test_free_wheelset_with_inertia_hunts_at_klingels_wavelength_at_low_speed(car):
    """With Zhai's mass and yaw inertia the wavelength departs from Klingel's as m v^2 / f
    (measured +3.6e-4 at 20 m/s, +1.2e-2 at 50 m/s); at 5 m/s far within the 1 % asked
    (measured 9e-6), in the eigenvalues and in the nonlinear time simulation (at 10 m/s from
    1 mm: measured 4.1e-5)."""
    ws = free_wheelset(car, CreepContact())
    assert abs(least_damped(ws, 5.0).wavelength / ws.klingel_wavelength() - 1) < KLINGEL_TOL / 100
    run = simulate(ws, 10.0, duration=8.0, initial={"y": 1e-3})
    assert abs(wavelength(run, "y") / ws.klingel_wavelength() - 1) < KLINGEL_TOL / 10


def test_free_wheelset_without_gravitational_stiffness_is_unstable_at_every_speed(car):
    """Wickens (2003, Sec. 4.2): with no suspension and no gravitational stiffness the
    quartic's a1 vanishes and H3 = -a0 a3^2 < 0: unstable at every speed."""
    ws = dataclasses.replace(free_wheelset(car, CreepContact()),
                             lateral_gravity=0.0)
    assert all(largest_real_part(ws, v) > 0 for v in np.geomspace(0.5, 300.0, 30))


def _params(ws, *, ky, kpsi):
    f = ws.creep
    return dict(lateral_stiffness=ky, yaw_stiffness=kpsi, f11=f.f11,
                f22=f.f22 * ws.lateral_load_transfer,
                wheel_radius=ws.wheel_radius, half_gauge=ws.half_gauge,
                conicity=ws.contact.conicity, axle_load=2 * ws.wheel_load)


@pytest.mark.parametrize("ky, kpsi", [(0.0, 0.0), (0.0, 1e5), (1e6, 1e6), (1e7, 1e6), (1e7, 1e4)])
def test_critical_speed_from_eigenvalues_is_routh_hurwitz(car, ky, kpsi):
    """Wickens' wheelset without spin: the eigenvalue bisection against the sign change of the
    Hurwitz determinant written from the parameters (eigen.wheelset_hurwitz), both to 1e-6.
    (0, 0) is the free wheelset, which its gravitational stiffness alone keeps stable below
    4.18 m/s (1.7 m/s with spin)."""
    ws = sprung_wheelset(car, CreepContact(spin=False),
                         lateral_stiffness=ky, yaw_stiffness=kpsi)
    vc = critical_speed(ws, np.linspace(0.5, 2000.0, 400))
    h = lambda v: wheelset_hurwitz(speed=v, mass=car.wheelset_mass,  # noqa: E731
                                   yaw_inertia=YAW_INERTIA, **_params(ws, ky=ky, kpsi=kpsi))
    assert h(vc * (1 - 1e-4)) > 0 > h(vc * (1 + 1e-4))


def test_critical_speed_without_yaw_inertia_is_the_closed_form(car):
    """In the limit of no yaw inertia the critical speed is eigen.massless_yaw_critical_speed's
    closed form (measured 6e-7 relative at I = 1e-3 kg m^2), and a yaw stiffness beyond
    2 f11 sqrt(l_a^3 gamma / r0) makes the wheelset stable at every speed."""
    for ky, kpsi in ((0.0, 1e5), (1e7, 1e6)):
        ws = sprung_wheelset(car, CreepContact(spin=False), yaw_inertia=1e-3,
                             lateral_stiffness=ky, yaw_stiffness=kpsi)
        ref = massless_yaw_critical_speed(mass=car.wheelset_mass, **_params(ws, ky=ky, kpsi=kpsi))
        assert critical_speed(ws, np.linspace(0.5, 2000.0, 400)) == pytest.approx(ref, rel=1e-5)
    stiff = sprung_wheelset(car, CreepContact(spin=False), yaw_inertia=1e-3,
                            lateral_stiffness=0.0, yaw_stiffness=1e7)
    assert massless_yaw_critical_speed(mass=car.wheelset_mass,
                                       **_params(stiff, ky=0.0, kpsi=1e7)) == np.inf
    assert critical_speed(stiff, np.linspace(0.5, 2000.0, 400)) is None


@pytest.mark.parametrize("spin, saturation, tol", [
    (True, "linear", 1e-6), (False, "linear", 1e-6), (False, "shen-hedrick-elkins", 1e-4),
    (True, "shen-hedrick-elkins", 1e-3)])
def test_linear_matrices_are_the_jacobian_of_the_nonlinear_forces(car, spin, saturation, tol):
    """The eigenvalue model's C_creep / v and K_creep (systems.py, assembled per wheelset; for
    the saturated law its tangent, systems.saturated_tangent) and the time simulation's forces
    per wheel (nonlinear.py, written separately) agree: central differences of the forces at
    the equilibrium, to round-off (1e-6 of the largest entry); saturated without spin to
    1e-4 (the law's 1 - u/3 has a kink at u = 0, which the differences' step 1e-7 sees:
    measured 1.8e-5); with spin and saturation to 1e-3, the tangent's left-out term (the spin
    moment's constant part times the change of the saturation factor: measured 1.3e-4)."""
    contact = CreepContact(spin=spin, saturation=saturation)
    b = saturated_tangent(bogie(car, contact))
    v, n, h = 80.0, b.n, 1e-7
    jq, jdq = np.zeros((n, n)), np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        jq[:, j] = (generalized_forces(b, v, e, 0 * e) - generalized_forces(b, v, -e, 0 * e)) / 2 / h
        jdq[:, j] = (generalized_forces(b, v, 0 * e, e) - generalized_forces(b, v, 0 * e, -e)) / 2 / h
    scale_k, scale_c = np.abs(b.creep_stiffness()).max(), np.abs(b.creep_damping()).max() / v
    assert np.abs(jq + b.creep_stiffness()).max() < tol * scale_k
    assert np.abs(jdq + b.creep_damping() / v).max() < tol * scale_c


def test_shen_hedrick_elkins_factor():
    """F'/F = 1 - u/3 + u^2/27 below u = 3, 1/u beyond: continuous at 3 with value and slope
    (F' = mu Q there, d F'/du = 0), 1 at u -> 0."""
    f = [she_factor(u) for u in (1e-9, 1.0, 3.0 - 1e-9, 3.0 + 1e-9, 6.0)]
    assert f[0] == pytest.approx(1.0)
    assert f[1] == pytest.approx(1 - 1 / 3 + 1 / 27)
    assert f[2] == pytest.approx(f[3]) and f[3] == pytest.approx(1 / 3)
    assert f[4] * 6.0 == pytest.approx(1.0)
    du = 1e-4
    assert (she_factor(3 - du) * (3 - du) - she_factor(3 - 2 * du) * (3 - 2 * du)) / du == \
        pytest.approx(0, abs=1e-3)


def test_time_simulation_onset_brackets_the_critical_speed(car):
    """Bogie of Zhai's car under a body that does not move laterally: a 0.01 mm disturbance
    decays at 0.97 v_c and grows at 1.03 v_c, v_c from the eigenvalues of the saturated law's
    tangent at rest (systems.saturated_tangent), so the onset of the limit cycle lies within
    3 % of it (5 % asked); the growth rates match the least damped eigenvalue's real part
    (measured 3e-3)."""
    b = bogie(car, CreepContact())
    tangent = saturated_tangent(b)
    vc = critical_speed(tangent, np.linspace(10.0, 400.0, 40))
    for factor, grows in ((1 - 0.6 * ONSET_TOL, False), (1 + 0.6 * ONSET_TOL, True)):
        run = simulate(b, factor * vc, duration=8.0, initial={"y_1": 1e-5})
        sigma = growth_rate(run.t, run.lateral("y_1"))
        assert (sigma > 0) == grows
        assert sigma == pytest.approx(least_damped(tangent, factor * vc).eigenvalue.real,
                                      rel=0.02)


@pytest.mark.slow
def test_hunting_grows_into_a_limit_cycle_on_the_flange(car):
    """Above the critical speed the hunting grows into a limit cycle: at 1.1 v_c from 1 mm, the
    peak lateral displacement of the last two 4 s windows agrees within 1 % (stationary) and
    exceeds the flangeway clearance (the flange bounds it)."""
    contact = CreepContact()
    b = bogie(car, contact)
    vc = critical_speed(saturated_tangent(b), np.linspace(10.0, 400.0, 40))
    run = simulate(b, 1.1 * vc, duration=20.0, initial={"y_1": 1e-3})
    y, t = np.abs(run.lateral("y_1")), run.t
    last, before = y[t > t[-1] - 4.0].max(), y[(t > t[-1] - 8.0) & (t <= t[-1] - 4.0)].max()
    assert last == pytest.approx(before, rel=1e-2)
    assert last > contact.flange_clearance


def test_whole_car_with_a_fixed_body_is_the_bogie(car):
    """The whole car (the package's 27-DOF assembly with wheelset yaws, systems.whole_car)
    against the separately written bogie under a laterally fixed body (systems.bogie): with the
    heights set to zero (no roll coupling, which the bogie model leaves out) and a body 1000x
    heavier (it stands still at the hunting frequency), the front bogie's critical speed is the
    bogie model's (measured 7e-5; 1e-3 covers the body's residual motion, ~1e-3 of the
    bogie's)."""
    contact = CreepContact()
    flat = dataclasses.replace(car, car_mass=1e3 * car.car_mass,
                               car_inertia=tuple(1e3 * j for j in car.car_inertia),
                               car_cg_above_secondary=1e-6, secondary_above_bogie_cg=0.0,
                               bogie_cg_above_axle=0.0)
    whole = whole_car(flat, contact, wheel_load=static_wheel_load(car))
    v_bogie = critical_speed(bogie(car, contact), np.linspace(10.0, 400.0, 40))
    assert critical_speed(whole, np.linspace(10.0, 400.0, 40)) == pytest.approx(v_bogie, rel=1e-3)


def test_stiff_massless_bogie_hunts_at_the_rigid_bogie_wavelength(car):
    """A bogie whose primary springs are near rigid (1e10 N/m), with no secondary stage and
    (almost) no mass, hunts kinematically at L_w sqrt(1 + (f22 / f11)(l_t / l_a)^2)
    (systems.rigid_bogie_wavelength; Wickens' form for f11 = f22): measured 2.4e-7 with k =
    1e10 N/m; the primary springs' compliance leaves 8e-4 at 1e8 N/m."""
    rigid = dataclasses.replace(
        car, primary_stiffness=(1e10, car.primary_stiffness[1], 1e10),
        secondary_stiffness=(1.0, car.secondary_stiffness[1], 1.0),
        secondary_damping=(0.0, car.secondary_damping[1], 0.0))
    b = bogie(rigid, CreepContact(spin=False), wheel_load=static_wheel_load(car))
    b = dataclasses.replace(b, mass=1e-6 * b.mass)
    ref = rigid_bogie_wavelength(b, car.half_wheelbase)
    for v in (5.0, 50.0):
        lam = eigenvalues(b, v)
        hunting = lam[lam.imag > 0][np.argmax(lam[lam.imag > 0].real)]
        assert 2 * np.pi * v / hunting.imag == pytest.approx(ref, rel=1e-4)


def test_refusals_name_the_argument_and_the_fix(car):
    """A car without a wheelset yaw inertia, an initial state on a DOF the system lacks, and a
    speed grid that starts above the critical speed are refused with the fix."""
    with pytest.raises(ValueError, match="wheelset_yaw_inertia.*dataclasses.replace"):
        bogie(dataclasses.replace(car, wheelset_yaw_inertia=None), CreepContact())
    b = bogie(car, CreepContact())
    with pytest.raises(ValueError, match=r"`initial` names \['y'\].*y_b"):
        simulate(b, 50.0, duration=0.1, initial={"y": 1e-3})
    with pytest.raises(ValueError, match="unstable already at the grid's first speed"):
        critical_speed(b, np.array([200.0, 300.0]))
