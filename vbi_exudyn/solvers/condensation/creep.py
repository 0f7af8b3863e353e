r"""Creep: the lateral wheel-rail contact of the condensation solver as a force law (docs/creep.md).

With ``Scenario.creep`` each 3D wheelset's tangential constraint is released: its row of the
contact space becomes a prescribed force, the lateral resultant of the two rails on the
wheelset, and the wheelset's yaw ``psi`` (a DOF, the 31-DOF car) receives the creep's yaw
moment.  Per wheelset, from the state at t_{n+1} (y, y' the lateral displacement and
velocity of its contact point relative to the rail, i.e. the released row's g and g',
including the bridge's motion under the wheel and the rail profile; psi, psi' its yaw):

    xi_x = +-(-gamma y / r0 + l_a w / v),   w = psi' - v / R      (right +, left -)   (K1)
    xi_y = (y' + r') / v + psi                                                       (K2)
    omega = +-gamma / r0 + w / v                      (spin about the upward normal)    (K3)
    F_x = -f11 xi_x,  F_y = -f22 xi_y + f23 omega,  M = -f23 xi_y - f33 omega        (K4)

(Kalker's linear law, F = -f xi with xi the wheel's slip over v, written in our right-handed
axes x forward, Z^t lateral, Y^t up; f23, f33 only with ``spin``).  In (K2) r' [m/s] is
the rate of the rail's alignment under the wheel (v a'): y' + r' is the contact point's
lateral velocity relative to the rail's MATERIAL (at rest on rigid track; moving with the
deck's lateral velocity on the bridge), so a wheelset that follows a misaligned rail heading
along it (psi = -a') rolls without lateral creep.  The deck's own lateral slope under the
wheel (v w_B' q_B, ~1e-5 rad) stays in y': it is neglected as a heading.  (K1) holds the
curve: on radius R the wheelset rolls without longitudinal creep where gamma y / r0 = -l_a / R, i.e.
y = -r0 l_a / (gamma R), toward the OUTER rail (-Z^t).  Saturation (Shen, Hedrick & Elkins,
Veh. Syst. Dyn. 12, 1983): with F = |(F_x, F_y)| and u = F / (mu N)

    F_sat = mu N (u - u^2 / 3 + u^3 / 27) for u < 3,   mu N beyond;                  (K5)

(F_x, F_y, M) are scaled by F_sat / F.  The normal force N of each wheel is its current
multiplier, the coefficients those of its static load (``CreepContact.coefficients``).
Beside creep, the rail pushes each conical tread along its normal, tilted by the contact angle
gamma -+ phi_c with the roll phi_c = -gamma y / l_a the conicity imposes:

    Y_grav = -+N gamma (1 +- y / l_a)                   (right -, left +)             (K6)

summing to -gamma (N_r - N_l) - gamma (N_r + N_l) y / l_a: Wickens' gravitational stiffness
W gamma / l_a of a cone on knife-edge rails with equal loads (the load transfer of the
contact points' lateral shift is not in this model: its contact points stay at +-l_a).  And
beyond the clearance delta a flange spring k_f; the flanges run inside the rails, so a
wheelset displaced toward +Z^t closes the RIGHT wheel's flange on the right rail:

    Y_flange = -k_f (y - delta) on the right wheel for y > delta,
               -k_f (y + delta) on the left wheel for y < -delta.                     (K7)

The wheel's lateral force Y = F_y + Y_grav + Y_flange (``Result.wheel_lateral_forces``); the
wheelset's resultant Y_r + Y_l is the released row's prescribed multiplier (so it acts on the
wheelset and, equal and opposite, on the bridge through the same rail rows as the paper's
tangential force); the yaw moment l_a (F_x,r - F_x,l) + M_r + M_l acts on the wheelset only
(its reaction, the longitudinal couple on the two rails, is not applied to the deck: a yaw
torque of a few kN m on a beam model).

In the Newmark step the whole lateral law is explicit: its forces from the predictors
(u~, v~) of the step and the previous step's normal forces, then the normal rows solved with
them prescribed.  Explicit in the creep damping 2 f22 / v it is stable while
h < 2 m / (2 f22 / v) per wheelset (0.011 s for Zhai's car at 300 km/h, 3 ms at 70 km/h):
``MAX_CREEP_STEP_FRACTION`` refuses steps beyond half of that bound.  dt-convergence: tests/
test_condensation_creep.py measures it.
"""

from __future__ import annotations

import math

import numpy as np

from vbi_exudyn.assembly.coupled import CoupledModel
from vbi_exudyn.solvers.condensation.laws import RigidLaw
from vbi_exudyn.solvers.condensation.operators import _CompactOperators
from vbi_exudyn.solvers.condensation.step import _CompactLoop
from vbi_exudyn.specs.contact import is_rigid
from vbi_exudyn.specs.creep import CreepContact

#: [-] largest step as a fraction of the explicit creep law's stability bound h < 2 m v / c
#: (c = 2 f22 the wheelset's lateral creep damping times v): half of it keeps the explicit
#: step's amplification |1 - h c / m| <= 0 well inside the unit circle
MAX_CREEP_STEP_FRACTION = 0.5
#: [N] a wheel load below this carries no creep force (a lifted wheel): mu N of 1 N
SATURATION_MIN_LOAD = 1.0
#: [-] u = F / (mu N) beyond which (K5) is saturated: its cubic reaches mu N with zero slope
SHE_LIMIT = 3.0
#: [m], [rad] steps of the finite differences that linearise the law about a state for the
#: static equilibrium: the law is affine on each piece of (K7), so any step inside it is exact
LINEARISATION_STEP = 1e-6
#: [-] most iterations of the static equilibrium (flange piece, saturation's secant): 4-5
#: reach the tolerance on R = 1500 m
STATIC_FLANGE_ITERATIONS = 20
#: [m | rad] change of the static state at which its iteration stops: the finite-difference
#: linearisation's round-off floor is 3-6e-12 (measured on R = 1500 m)
STATIC_TOLERANCE = 1e-10
#: [-] sign of each wheel in (K1), (K3), (K6): right (+Z^t) wheel, left wheel
WHEEL_SIGN = np.array([1.0, -1.0])


def she_factor(force: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """(K5) F_sat / F for resultant creep forces ``force`` [N] and limits ``limit`` = mu N [N]
    (same shape); 1 at F = 0, 0 where the limit is 0."""
    force, limit = np.asarray(force, dtype=float), np.asarray(limit, dtype=float)
    u = np.divide(force, limit, out=np.full(force.shape, np.inf), where=limit > 0.0)
    uc = np.minimum(u, SHE_LIMIT)
    cubic = 1.0 - uc / 3.0 + uc * uc / 27.0  # F_sat / F below the limit
    sat = np.divide(limit, force, out=np.ones(force.shape), where=force > 0.0)
    return np.where(u < SHE_LIMIT, cubic, np.where(limit > 0.0, sat, 0.0))


class CreepForces:
    """The lateral law (K1)-(K7) of every wheelset of a coupled model, vectorised.

    Attributes (K wheelsets): ``T`` (K,) the released rows of lambda; ``N`` (K, 2) the normal
    rows [right, left]; ``psi`` (K,) the yaw DOFs among the vehicle DOFs; ``r0``, ``la`` (K,)
    [m]; ``f11``, ``f22``, ``f23``, ``f33`` (K, 2) Kalker's coefficients of each wheel at its
    static load ``load`` (K, 2) [N].
    """

    def __init__(self, cm: CoupledModel, spec: CreepContact, static_loads: np.ndarray) -> None:
        self.spec = spec
        self.speed = cm.speed
        self.curvature = 0.0 if math.isinf(cm.track_radius) else 1.0 / cm.track_radius
        T, N, psi, r0, la = [], [], [], [], []
        count: dict[int, int] = {}
        for a in cm.ws_axles:
            k = count.get(a.vehicle, 0)
            count[a.vehicle] = k + 1
            veh = cm.vehicles[a.vehicle]
            sl = veh.body_slices[f"wheelset{k + 1}"]
            psi.append(cm.vehicle_start[a.vehicle] + sl.start + 3)
            N.append((a.lam.start, a.lam.start + 1))
            T.append(a.lam.start + 2)
            ws = veh.wheelsets[k]
            r0.append(ws.wheel_radius)
            la.append(ws.half_gauge)
        self.T, self.N = np.array(T, dtype=int), np.array(N, dtype=int).reshape(-1, 2)
        self.psi = np.array(psi, dtype=int)
        self.r0, self.la = np.array(r0), np.array(la)
        self.load = np.asarray(static_loads, dtype=float).reshape(-1, 2)
        if len(self.T) and not (self.load > 0.0).all():
            raise ValueError(f"`Scenario.creep`: a wheel carries {self.load.min():.4g} N in the "
                             "static equilibrium on the rigid curve (the rail holds it in "
                             "tension); creep needs every wheel loaded: cant the curve or "
                             "lower the speed")
        coef = [[spec.coefficients(p, r) for p in pair] for pair, r in zip(self.load, self.r0,
                                                                           strict=True)]
        for name in ("f11", "f22", "f23", "f33"):
            setattr(self, name, np.array([[getattr(c, name) for c in pair] for pair in coef])
                    .reshape(-1, 2))

    @property
    def stable_step(self) -> float:
        """[s] the explicit law's stability bound 2 m v / (2 f22) of the lightest wheelset
        (m its mass; the car's other bodies only add inertia), inf without wheelsets."""
        return self._stable_step

    def set_masses(self, masses: np.ndarray) -> None:
        """The wheelsets' masses (K,) [kg] for :attr:`stable_step`."""
        damping = self.f22.sum(axis=1) / self.speed
        self._stable_step = float(np.min(2.0 * masses / damping)) if len(masses) else math.inf

    def forces(self, y, yd, psi, psid, normal, *, linear: bool = False):
        """The law at one instant for every wheelset: ``y`` (K,) [m] the contact points'
        lateral displacement relative to the rail, ``yd`` (K,) [m/s] their lateral velocity
        relative to the rail's material (y' + r' of (K2)), ``psi``, ``psid`` (K,)
        [rad], [rad/s] the yaw, ``normal`` (K, 2) [N] the wheel loads.  ``linear``: without
        saturation and flange (the static linearisation's law).

        Returns ``(lateral (K,) [N], yaw (K,) [N m], wheel (K, 2) [N])``: the resultant on
        each wheelset along +Z^t, the yaw moment about +Y^t, each wheel's lateral force."""
        spec, v = self.spec, self.speed
        gam, r0, la = spec.conicity, self.r0[:, None], self.la[:, None]
        y2 = np.asarray(y, dtype=float)[:, None]
        w = (np.asarray(psid, dtype=float) / v - self.curvature)[:, None]  # yaw rate / v
        xi_x = WHEEL_SIGN * (-gam * y2 / r0 + la * w)  # (K1)
        xi_y = (np.asarray(yd, dtype=float) / v + np.asarray(psi, dtype=float))[:, None]  # (K2)
        fx = -self.f11 * xi_x  # (K4)
        fy = -self.f22 * xi_y
        mz = np.zeros_like(fx)
        if spec.spin:
            omega = WHEEL_SIGN * gam / r0 + w  # (K3)
            fy = fy + self.f23 * omega
            mz = -self.f23 * xi_y - self.f33 * omega
        load = np.maximum(np.asarray(normal, dtype=float), 0.0)
        if not linear and spec.saturation == "shen-hedrick-elkins":  # (K5)
            limit = spec.friction * np.where(load > SATURATION_MIN_LOAD, load, 0.0)
            eps = she_factor(np.hypot(fx, fy), limit)
            fx, fy, mz = fx * eps, fy * eps, mz * eps
        wheel = fy - WHEEL_SIGN * load * gam * (1.0 + WHEEL_SIGN * y2 / la)  # (K6)
        if not linear:  # (K7): the right flange for y > delta, the left one for y < -delta
            gap = np.abs(y2[:, 0]) - spec.flange_clearance
            push = -spec.flange_stiffness * np.sign(y2[:, 0]) * np.maximum(gap, 0.0)
            wheel[:, 0] += np.where(y2[:, 0] > 0.0, push, 0.0)
            wheel[:, 1] += np.where(y2[:, 0] < 0.0, push, 0.0)
        yaw = self.la * (fx[:, 0] - fx[:, 1]) + mz.sum(axis=1)
        return wheel.sum(axis=1), yaw, wheel

    def affine(self, y, psi, normal, *, yd, linear: bool) -> tuple[np.ndarray, np.ndarray]:
        """The law at the lateral velocities ``yd`` and no yaw rate as affine maps about
        (``y``, ``psi``) (K,): (lateral, yaw) = c + D [dy; dpsi] per wheelset, returned as c
        (2, K) and D (2, 2, K) (exact on the piece of (K7) the state lies in: finite
        differences of an affine law)."""
        zero = np.zeros_like(y)
        base = np.array(self.forces(y, yd, psi, zero, normal, linear=linear)[:2])
        d = LINEARISATION_STEP
        dy = (np.array(self.forces(y + d, yd, psi, zero, normal, linear=linear)[:2]) - base) / d
        dp = (np.array(self.forces(y, yd, psi + d, zero, normal, linear=linear)[:2]) - base) / d
        return base, np.stack([dy, dp], axis=1)


class CreepLaw(RigidLaw):
    """Rigid normal contact with the lateral contact as creep forces (module docstring): the
    released rows ``free`` (one per wheelset) are prescribed forces, neither constraints nor
    gaps (never projected, not in the residual)."""

    name = "rigid+creep"

    def __init__(self, cm: CoupledModel, scenario) -> None:
        super().__init__(cm, scenario)
        if not is_rigid(scenario.contact):
            raise ValueError(f"`Scenario.contact` = {scenario.contact!r} with creep: the "
                             "condensation solver implements creep with the rigid normal "
                             "contact only; give contact='rigid', or solver='exudyn'")
        self.cm = cm
        N = np.array([(a.lam.start, a.lam.start + 1) for a in cm.ws_axles], dtype=int)
        self.creep = CreepForces(cm, scenario.creep, cm.lam0[N.ravel()])
        masses = np.array([cm.vehicles[a.vehicle].spec.wheelset_mass for a in cm.ws_axles])
        self.creep.set_masses(masses)
        self.free = self.creep.T
        #: (steps + 1, K, 2) [N] each wheel's lateral force at every step (filled by the loop)
        self.wheel_history: np.ndarray | None = None

    def check_step(self, dt: float) -> None:
        """Refuse a step beyond ``MAX_CREEP_STEP_FRACTION`` of the explicit law's bound."""
        bound = MAX_CREEP_STEP_FRACTION * self.creep.stable_step
        if dt > bound:
            raise ValueError(f"`options.dt` = {dt:g} s: the condensation solver treats creep "
                             f"explicitly, stable for steps below {self.creep.stable_step:.3g} s "
                             f"here (2 m v / (2 f22) of the wheelsets at {self.cm.speed:g} m/s); "
                             f"give dt <= {bound:.3g} s")

    def compact_operators(self, cm, lay, blocks, G_V, *, nm, grid) -> _CreepCompactOperators:
        self.check_step(nm.h)
        self.wheel_history = np.zeros((grid.steps + 1, len(self.free), 2))
        return _CreepCompactOperators(cm, lay, blocks, G_V, nm=nm, grid=grid, law=self)

    def large_operators(self, cm, lay, blocks, G_V, *, nm, grid):
        raise ValueError("`Scenario.creep` on a large bridge: the condensation solver "
                         "implements creep on its compact path only (bridges of up to "
                         "DENSE_PROPAGATION_MAX_DOF reduced DOFs); use fewer spans or "
                         "elements, or solver='exudyn'")

    compact_step = None  # set below: the loop class (defined after this class)

    def state_forces(self, q_V: np.ndarray, v_V: np.ndarray, g: np.ndarray, gd: np.ndarray,
                     lam: np.ndarray, *, linear: bool = False):
        """The law at a state: ``g`` (m,) the rows' g (the released rows': the lateral
        displacement), ``gd`` (m,) the contact points' velocity relative to the rails'
        material, ``lam`` (m,) the multipliers (normal rows)."""
        c = self.creep
        return c.forces(g[c.T], gd[c.T], q_V[c.psi], v_V[c.psi], lam[c.N], linear=linear)

    def initial_state(self, cm: CoupledModel, rigid_state, accelerations):
        """The vehicles' static equilibrium on the rigid rails with the creep law (the flange
        spring's piece and the saturation's secant found by iteration), at the rigid start's
        velocities (on rails with profiles the wheelsets follow their alignment), the bridge
        undeformed; then the accelerations with the released rows' forces prescribed and the
        yaw moments applied."""
        q_V, v_V, _a_V, q_B, v_B, _a_B, lam = rigid_state
        c, n, m = self.creep, cm.n_V, cm.n_lambda
        N = c.N.ravel()
        WN, WT = cm.W_V[:, N], cm.W_V[:, c.T]
        r = cm.excitation_start[0]
        load = cm.lam0[c.N]
        E = np.zeros((n, len(c.T)))  # unit yaw moments on the wheelsets
        E[c.psi, np.arange(len(c.T))] = 1.0
        A = np.zeros((n + len(N), n + len(N)))
        A[:n, n:], A[n:, :n] = -WN, WN.T
        q = q_V.copy()
        yd = WT.T @ v_V  # the start's lateral velocities (following the rails' alignment)
        for _ in range(STATIC_FLANGE_ITERATIONS):
            y, psi = WT.T @ q - r[c.T], q[c.psi]
            base, D = c.affine(y, psi, load, yd=yd, linear=False)
            # generalised force W_T lateral + E yaw, affine in q through y = W_T^T q - r, psi
            Jy, Jp = WT.T, E.T  # dy/dq, dpsi/dq
            lat_q = D[0, 0][:, None] * Jy + D[0, 1][:, None] * Jp
            yaw_q = D[1, 0][:, None] * Jy + D[1, 1][:, None] * Jp
            K_c = -(WT @ lat_q + E @ yaw_q)
            f0 = WT @ (base[0] - lat_q @ q) + E @ (base[1] - yaw_q @ q)
            A[:n, :n] = cm.K_V + K_c
            sol = np.linalg.solve(A, np.concatenate([cm.F_V + f0, r[N]]))
            q_new = sol[:n]
            done = np.abs(q_new - q).max() <= STATIC_TOLERANCE
            q = q_new
            if done:
                break
        else:
            raise RuntimeError("creep: the vehicles' static equilibrium with the creep law did "
                               f"not settle in {STATIC_FLANGE_ITERATIONS} iterations (a flange "
                               "chattering at its clearance, or saturated creep); lower the "
                               "speed or cant the curve")
        g, gd = np.zeros(m), np.zeros(m)
        g[c.T], gd[c.T] = WT.T @ q - r[c.T], yd
        lam_now = lam.copy()
        lam_now[N] = sol[n:]
        lateral, yaw, wheel = self.state_forces(q, v_V, g, gd, lam_now)
        a_V, a_B, lam_out = accelerations(cm, 0.0, q, v_V, q_B, v_B,
                                          excitation=cm.excitation_start,
                                          prescribed=(c.T, lateral), extra_force=E @ yaw)
        if self.wheel_history is not None:
            self.wheel_history[0] = wheel
        return q, v_V, a_V, q_B, v_B, a_B, lam_out

    def wheel_lateral_forces(self, every: int, count: int) -> np.ndarray:
        """(count, K, 2) [N] the recorded samples (every ``every``-th step) of each wheel's
        lateral force."""
        return self.wheel_history[::every][:count].copy()


class _CreepCompactOperators(_CompactOperators):
    """The compact operators with each released row of G an identity row: the contact-space
    solve returns the prescribed force there and the normal multipliers that go with it."""

    def __init__(self, cm, lay, blocks, G_V, *, nm, grid, law: CreepLaw) -> None:
        self.law = law
        super().__init__(cm, lay, blocks, G_V, nm=nm, grid=grid)

    def _condition_rows(self, GB: np.ndarray, transposed: bool) -> np.ndarray:
        T = self.law.free
        if transposed:  # G^T: G's rows are its columns
            GB[:, :, T] = 0.0
        else:
            GB[:, T, :] = 0.0
        GB[:, T, T] = 1.0
        return GB


class _CreepCompactLoop(_CompactLoop):
    """The compact step with the creep forces (module docstring): from the predictors the
    released rows' g, g' (the contact points' lateral motion relative to the rails) and the
    yaws, the law's forces; the yaw moments into a0, the lateral resultants prescribed in
    the contact-space solve."""

    def __init__(self, **kw) -> None:
        super().__init__(**kw)
        ops: _CreepCompactOperators = self.ops
        law = ops.law
        self.law, self.creep = law, law.creep
        m, T = self.lam.shape[1], law.free
        self.rows_T = np.concatenate([T, m + T])  # g and g' of the released rows
        self.nT = len(T)
        n_V = self.n_V = ops.lay.n_V
        self.Y_psi = np.ascontiguousarray(self.Sinv[:n_V, :n_V][:, self.creep.psi])
        self.pred = np.zeros(2 * self.n)  # [u~; v~] in the layout of X[:2]

    def _accelerations(self, j: int) -> None:
        lam = self.lam[j + 1]
        self._free_accelerations(j)
        Z, n, nv, c = self.Z, self.n, self.n_V, self.creep
        self.pred[:n], self.pred[n:] = Z[1], Z[0]
        gg = self.Hg[j][self.rows_T] @ self.pred[self.gidx[j]]
        y = gg[:self.nT]
        yd = gg[self.nT:] + self.ops.exc[1, j, self.law.free]  # (K2): relative to the material
        lateral, yaw, wheel = c.forces(y, yd, Z[1, c.psi], Z[0, c.psi], self.lam[j][c.N])
        self.a[:nv] += self.Y_psi @ yaw
        rhs = self._contact_rhs(j)
        rhs[self.law.free] = lateral
        self.ops.solve(j, rhs, lam)
        self._add_contact_accelerations(j, lam)
        self.law.wheel_history[self.ops.j0 + j] = wheel


CreepLaw.compact_step = _CreepCompactLoop


def creep_law(cm: CoupledModel, scenario) -> CreepLaw:
    """The lateral law of a scenario with ``Scenario.creep`` (rigid normal contact)."""
    return CreepLaw(cm, scenario)


__all__ = ["MAX_CREEP_STEP_FRACTION", "CreepForces", "CreepLaw", "creep_law", "she_factor"]
