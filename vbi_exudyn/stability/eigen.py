"""Linear stability of a lateral system against speed: eigenvalues, the least damped mode and the
critical speed where its real part crosses zero (a Hopf bifurcation of the straight run)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vbi_exudyn.stability.systems import LateralSystem

#: [-] relative width of the bracket at which the critical-speed bisection stops: 1e-6 of the
#: speed is far below every tolerance it is compared with (1e-2 and more)
CRITICAL_SPEED_RTOL = 1e-6


@dataclass(frozen=True)
class Mode:
    """The least damped eigenvalue of a system at one speed."""

    speed: float  #: [m/s]
    eigenvalue: complex  #: [1/s] sigma + i omega, omega >= 0

    @property
    def damping_ratio(self) -> float:
        """-sigma / |lambda| [-] (negative: the mode grows)."""
        return -self.eigenvalue.real / abs(self.eigenvalue)

    @property
    def wavelength(self) -> float:
        """2 pi v / omega [m]: the distance travelled in one period of the mode (inf if real)."""
        if self.eigenvalue.imag == 0:
            return np.inf
        return 2 * np.pi * self.speed / self.eigenvalue.imag


def eigenvalues(system: LateralSystem, speed: float) -> np.ndarray:
    """All 2n eigenvalues [1/s] of the linearised system at ``speed`` [m/s]."""
    return np.linalg.eigvals(system.state_matrix(speed))


def least_damped(system: LateralSystem, speed: float) -> Mode:
    """The eigenvalue with the largest real part at ``speed`` [m/s] (of a complex pair, the one
    with omega > 0): the hunting mode wherever it is the first to lose stability."""
    lam = eigenvalues(system, speed)
    top = lam[np.argmax(lam.real)]
    return Mode(speed, complex(top.real, abs(top.imag)))


def largest_real_part(system: LateralSystem, speed: float) -> float:
    """max Re(lambda) [1/s] over every eigenvalue: > 0 means unstable."""
    return float(eigenvalues(system, speed).real.max())


def stability_diagram(system: LateralSystem, speeds: np.ndarray) -> list[Mode]:
    """The least damped mode at each speed [m/s]."""
    return [least_damped(system, float(v)) for v in speeds]


def critical_speed(system: LateralSystem, speeds: np.ndarray) -> float | None:
    """The lowest speed [m/s] where the largest real part of the eigenvalues turns positive.

    ``speeds`` is a grid, ascending; the first interval whose ends differ in sign is bisected
    to ``CRITICAL_SPEED_RTOL``.  None if the system is stable on the whole grid; a ValueError if
    it is unstable already at the first speed (lower it)."""
    speeds = np.asarray(speeds, dtype=float)
    sign = [largest_real_part(system, v) > 0 for v in speeds]
    if sign[0]:
        raise ValueError(f"{system.name} is unstable already at the grid's first speed "
                         f"{speeds[0]} m/s: start the grid lower")
    if not any(sign):
        return None
    i = sign.index(True)
    lo, hi = speeds[i - 1], speeds[i]
    while hi - lo > CRITICAL_SPEED_RTOL * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if largest_real_part(system, mid) > 0 else (mid, hi)
    return 0.5 * (lo + hi)


def wheelset_hurwitz(*, speed: float, mass: float, yaw_inertia: float, lateral_stiffness: float,
                     yaw_stiffness: float, f11: float, f22: float, wheel_radius: float,
                     half_gauge: float, conicity: float, axle_load: float) -> float:
    """Routh-Hurwitz for Wickens' wheelset without spin, from its parameters (not from the
    assembled matrices): the characteristic quartic of

        m y'' + 2 f22 / v y' + (k_y + W gamma / l_a) y + 2 f22 psi = 0
        I psi'' + 2 f11 l_a^2 / v psi' + k_psi psi - 2 f11 l_a gamma / r0 y = 0

    is (m s^2 + c1 s + k1)(I s^2 + c2 s + k2) + 2 f22 kappa with c1 = 2 f22 / v,
    c2 = 2 f11 l_a^2 / v, k1 = k_y + W gamma / l_a, k2 = k_psi, kappa = 2 f11 l_a gamma / r0,
    so a4 = m I, a3 = m c2 + I c1, a2 = m k2 + c1 c2 + I k1, a1 = c1 k2 + c2 k1,
    a0 = k1 k2 + 2 f22 kappa.  With all a_i > 0 the wheelset is stable iff
    H3 = a3 a2 a1 - a4 a1^2 - a0 a3^2 > 0.  Returns H3 [SI], -inf if some a_i <= 0."""
    c1, c2 = 2 * f22 / speed, 2 * f11 * half_gauge**2 / speed
    k1 = lateral_stiffness + axle_load * conicity / half_gauge
    k2, kappa = yaw_stiffness, 2 * f11 * half_gauge * conicity / wheel_radius
    a4, a3 = mass * yaw_inertia, mass * c2 + yaw_inertia * c1
    a2 = mass * k2 + c1 * c2 + yaw_inertia * k1
    a1, a0 = c1 * k2 + c2 * k1, k1 * k2 + 2 * f22 * kappa
    if min(a4, a3, a2, a1, a0) <= 0:
        return -np.inf
    return a3 * a2 * a1 - a4 * a1**2 - a0 * a3**2


def massless_yaw_critical_speed(*, mass: float, lateral_stiffness: float, yaw_stiffness: float,
                                f11: float, f22: float, wheel_radius: float, half_gauge: float,
                                conicity: float, axle_load: float) -> float:
    """Critical speed [m/s] of Wickens' wheelset without spin in the limit of no yaw inertia:
    Routh-Hurwitz of the cubic left by :func:`wheelset_hurwitz` at I = 0
    (a2 a1 > a3 a0) reduces to

        v_c^2 = 4 f11 l_a^2 (f22 k_psi + f11 l_a^2 k1) / (m (4 f11^2 l_a^3 gamma / r0 - k_psi^2)),

    k1 = k_y + W gamma / l_a; inf (stable at every speed) when k_psi^2 >= 4 f11^2 l_a^3 gamma/r0."""
    la, k2 = half_gauge, yaw_stiffness
    k1 = lateral_stiffness + axle_load * conicity / la
    den = mass * (4 * f11**2 * la**3 * conicity / wheel_radius - k2**2)
    if den <= 0:
        return np.inf
    return float(np.sqrt(4 * f11 * la**2 * (f22 * k2 + f11 * la**2 * k1) / den))
