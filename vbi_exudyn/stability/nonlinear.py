r"""Nonlinear time simulation of a lateral system on rigid straight track: creep forces per wheel
with saturation, the flange as a stiff lateral spring beyond the flangeway clearance.

Per wheel (side s = +-1, static load Q), the linear creep forces of systems.py's module
docstring are saturated by Shen, Hedrick & Elkins (1983, *A comparison of alternative creep
force models for rail vehicle dynamic analysis*, Proc. 8th IAVSD Symposium): with the resultant
F = sqrt(F_x^2 + F_y^2) and u = F / (mu Q),

    F' = mu Q (u - u^2 / 3 + u^3 / 27)   for u < 3,   mu Q beyond,

and F_x, F_y and the spin moment are scaled by F' / F; the lateral force, times the load
transfer factor, goes to the wheelset.  The treads' constant spin preloads each contact, so at
small amplitude the equations are those of the saturated law's tangent at rest
(systems.saturated_tangent) and a small disturbance grows exactly where its least damped
eigenvalue crosses zero.  The flange adds, beyond the clearance d, the lateral force
-k_f (|y| - d) sign(y) on the wheelset.  Everything else (suspension, gravitational
stiffness, conical rolling radii r0 +- gamma y) stays linear.

The onset of hunting in the time domain: from a small initial lateral displacement, the growth
rate of the envelope of a wheelset's lateral motion (a straight-line fit of the log of its
peaks) changes sign at the onset speed, found by bisection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.signal import find_peaks

from vbi_exudyn.stability.systems import LateralSystem

#: [-] u beyond which Shen-Hedrick-Elkins' cubic is replaced by full sliding (its maximum)
SHE_SLIDING = 3.0
#: [-] relative and [m, rad] absolute tolerances of the integrator: the growth rates compared
#: with the eigenvalues are ~1e-2 1/s near onset, resolved to ~1e-5 1/s at these
RTOL, ATOL = 1e-8, 1e-12
#: [s] largest integrator step: 1/15 of the shortest period of the models' springs (primary
#: lateral 1e7 N/m or the 1.46e7 N/m flange on a 1.4 t wheelset: 13-16 Hz); RTOL governs the
#: step (1e-3 gives the same growth rates and wavelengths to 1e-8)
MAX_STEP = 5e-3
#: [-] share of the peaks, counted from the start, left out of the growth-rate fit (the
#: transient of the initial disturbance's other modes)
TRANSIENT_SHARE = 0.3
#: [-] fewest peaks a growth-rate fit needs
MIN_PEAKS = 6


def she_factor(u: float) -> float:
    """F' / F of Shen-Hedrick-Elkins' saturation at u = F_linear / (mu Q) >= 0 (module doc)."""
    return 1 - u / 3 + u * u / 27 if u < SHE_SLIDING else 1 / u


def wheel_creep(system: LateralSystem, speed: float, y: float, psi: float, dy: float,
                dpsi: float, side: int) -> tuple[float, float, float]:
    """(F_x, F_y, M) [N, N, N m] of the rail on the wheel at side ``side`` (+1: +Z^t), linear in
    the creepages and saturated if the contact says so (module doc; systems.py for the
    creepages)."""
    f, c = system.creep, system.contact
    xi_x = side * (system.half_gauge * dpsi / speed - c.conicity * y / system.wheel_radius)
    xi_y = dy / speed + psi
    # the coned tread's contact angle gamma adds the constant spin s gamma / r0 (systems.py)
    phi = dpsi / speed + side * c.conicity / system.wheel_radius if c.spin else 0.0
    f23, f33 = (f.f23, f.f33) if c.spin else (0.0, 0.0)
    fx, fy, mz = -f.f11 * xi_x, -f.f22 * xi_y + f23 * phi, -f23 * xi_y - f33 * phi
    if c.saturation == "linear":
        return fx, fy, mz
    limit = c.friction * system.wheel_load
    scale = she_factor(math.hypot(fx, fy) / limit)
    return scale * fx, scale * fy, scale * mz


def flange_force(system: LateralSystem, y: float) -> float:
    """Lateral force [N] of the flanges on a wheelset at lateral displacement ``y`` [m]."""
    gap = abs(y) - system.contact.flange_clearance
    return -math.copysign(system.contact.flange_stiffness * gap, y) if gap > 0 else 0.0


def generalized_forces(system: LateralSystem, speed: float, q: np.ndarray,
                       dq: np.ndarray) -> np.ndarray:
    """The rails' forces on the system's coordinates [N, N m]: creep of both wheels, flange and
    gravitational stiffness of every wheelset."""
    out = np.zeros(system.n)
    la = system.half_gauge
    for w in system.wheelsets:
        y, psi, dy, dpsi = q[w.lateral], q[w.yaw], dq[w.lateral], dq[w.yaw]
        for side in (1, -1):
            fx, fy, mz = wheel_creep(system, speed, y, psi, dy, dpsi, side)
            out[w.lateral] += fy * system.lateral_load_transfer
            out[w.yaw] += side * la * fx + mz  # F_x at z = s l_a: moment s l_a F_x about +Y
        out[w.lateral] += flange_force(system, y) - system.lateral_gravity * y
    return out


@dataclass(frozen=True)
class Run:
    """A time history of one lateral system at one speed."""

    speed: float  #: [m/s]
    t: np.ndarray  #: [s] (n_t,)
    q: np.ndarray  #: [m, rad] (n_t, n)
    dofs: tuple[str, ...]  #: [-] names of the columns of q

    def lateral(self, dof: str) -> np.ndarray:
        return self.q[:, self.dofs.index(dof)]


def simulate(system: LateralSystem, speed: float, *, duration: float, initial: dict[str, float],
             samples_per_second: float = 200.0) -> Run:
    """Integrate the nonlinear equations from rest at the displacements ``initial``
    (dof name -> value) for ``duration`` [s] at ``speed`` [m/s] (RK45, RTOL/ATOL/MAX_STEP)."""
    unknown = set(initial) - set(system.dofs)
    if unknown:
        raise ValueError(f"`initial` names {sorted(unknown)}, not DOFs of {system.name}: "
                         f"use some of {system.dofs}")
    n = system.n
    m, c, k = system.mass, system.damping, system.stiffness
    minv = np.linalg.inv(m)

    def rhs(_t, x):
        q, dq = x[:n], x[n:]
        f = generalized_forces(system, speed, q, dq) - c @ dq - k @ q
        return np.concatenate([dq, minv @ f])

    x0 = np.zeros(2 * n)
    for name, value in initial.items():
        x0[system.dofs.index(name)] = value
    t_eval = np.linspace(0.0, duration, int(duration * samples_per_second) + 1)
    sol = solve_ivp(rhs, (0.0, duration), x0, t_eval=t_eval, rtol=RTOL, atol=ATOL,
                    max_step=MAX_STEP)
    if not sol.success:
        raise RuntimeError(f"{system.name} at {speed} m/s: solve_ivp failed: {sol.message}")
    return Run(speed, sol.t, sol.y[:n].T, system.dofs)


def growth_rate(t: np.ndarray, x: np.ndarray) -> float:
    """sigma [1/s] of the envelope |x| ~ exp(sigma t): a least-squares line through the log of the
    positive peaks of |x| after the first TRANSIENT_SHARE of them."""
    peaks, _ = find_peaks(np.abs(x))
    peaks = peaks[int(TRANSIENT_SHARE * peaks.size):]
    if peaks.size < MIN_PEAKS:
        raise ValueError(f"{peaks.size} peaks after the transient, fewer than {MIN_PEAKS}: "
                         "simulate longer")
    return float(np.polyfit(t[peaks], np.log(np.abs(x[peaks])), 1)[0])


def wavelength(run: Run, dof: str, *, last_share: float = 0.5) -> float:
    """Mean distance [m] between upward zero crossings of ``dof`` over the run's last
    ``last_share`` (linearly interpolated crossing times, times the speed)."""
    x, t = run.lateral(dof), run.t
    start = int((1 - last_share) * t.size)
    x, t = x[start:], t[start:]
    i = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    if i.size < 2:
        raise ValueError(f"fewer than two upward zero crossings of {dof}: simulate longer")
    tc = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    return float(run.speed * np.mean(np.diff(tc)))


def onset_speed(system: LateralSystem, low: float, high: float, *, dof: str, disturbance: float,
                duration: float, rtol: float) -> float:
    """The speed [m/s] between ``low`` (decaying) and ``high`` (growing) at which the envelope
    of ``dof`` after the initial ``disturbance`` [m] stops decaying, bisected to ``rtol``."""

    def grows(v: float) -> bool:
        run = simulate(system, v, duration=duration, initial={dof: disturbance})
        return growth_rate(run.t, run.lateral(dof)) > 0

    if grows(low) or not grows(high):
        raise ValueError(f"onset_speed needs decay at `low` = {low} m/s and growth at "
                         f"`high` = {high} m/s: widen the bracket")
    while high - low > rtol * high:
        mid = 0.5 * (low + high)
        low, high = (low, mid) if grows(mid) else (mid, high)
    return 0.5 * (low + high)
