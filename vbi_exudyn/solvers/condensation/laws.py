r"""The wheel-rail contact law of the condensed step, one strategy object chosen once per run.

A law (:class:`ContactLaw`) owns what the condensation solver does differently for it, so that
the solver (:mod:`.solver`) never branches on the law:

* its rows and its solve of the contact-space system: the operators of either path it builds
  (:meth:`ContactLaw.compact_operators`, :meth:`ContactLaw.large_operators`) and the large
  path's step (:attr:`ContactLaw.large_step`);
* its initial state (:meth:`ContactLaw.initial_state`) and the initial residual;
* the rows of lambda that are physical gaps, never projected (:attr:`ContactLaw.gaps`);
* its contact state and run statistics (:meth:`ContactLaw.contact_state`,
  :meth:`ContactLaw.run_options`).

:class:`RigidLaw` is the paper's (every contact at acceleration level, Eq. 19; the operators of
:mod:`.operators`); :class:`HertzLaw` elastic normal contact (:mod:`.elastic`, docs/
elastic_contact.md).  :func:`contact_law` picks one from the scenario's ``contact``
(``LAWS``, keyed by :func:`~vbi_exudyn.specs.contact.law_name`).

Elastic contact's initial state: the rigid static equilibrium lowered by the Hertz
deflection: a (semismooth) Newton on the vehicles' static equations with the normal forces
F_H(delta(q)), delta = -(W_N^T q - r_N), and the tangential rows rigid,

    [[K_V + W_N diag(k) W_N^T, -W_T], [W_T^T, 0]] [dq; dlambda_T] = -R ,

from the rigid state with each wheelset lowered by its rigid load's deflection (the wheel
loads of the 27-DOF car are statically indeterminate, so they may shift slightly; a wheel the
rigid rail held in tension -- uncanted sharp curves -- starts lifted, with k = 0), then the
accelerations with the normal forces prescribed.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from vbi_exudyn.assembly import hertz
from vbi_exudyn.assembly.coupled import MAX_CONTACTS, CoupledModel
from vbi_exudyn.post.contact import contact_state
from vbi_exudyn.solvers.condensation.elastic import (
    NEWTON_TOLERANCE,
    ElasticCompactOperators,
    ElasticLargeLoop,
    ElasticLargeOperators,
)
from vbi_exudyn.solvers.condensation.initial import _Projector
from vbi_exudyn.solvers.condensation.operators import _CompactOperators, _LargeOperators
from vbi_exudyn.solvers.condensation.step import _CompactLoop, _LargeLoop
from vbi_exudyn.solvers.recording import contact_table
from vbi_exudyn.specs.contact import HertzContact, law_name

#: [-] a planar (single-contact) wheel carries both wheels of its axle: two springs in parallel
SINGLE_CONTACT_SPRINGS = 2.0
#: [-] iterations of the initial static equilibrium's Newton (measured: 3-4 from the rigid one
#: on straight track, ~20 with a wheel near zero load on a sharp uncanted curve)
STATIC_MAX_ITERATIONS = 100
#: [-] smallest step fraction of its backtracking line search (then the step is taken anyway)
STATIC_MIN_STEP = 1.0 / 1024
#: [-] sufficient decrease of |R|^2 per unit step fraction (Armijo's condition, the usual 1e-4)
ARMIJO_DECREASE = 1e-4


def backtracking_step(residual, x: np.ndarray, step: np.ndarray, res: np.ndarray):
    """A Newton ``step`` from ``x`` halved until |R|^2 decreases sufficiently (Armijo) or the
    fraction falls below ``STATIC_MIN_STEP`` (then taken anyway): returns ``(x_new, out)``
    with ``out = residual(x_new)``, a tuple whose first item is the residual vector R (``res``
    at ``x``).  Shared by the static equilibria of the elastic and the creep laws."""
    norm, alpha = float(res @ res), 1.0
    while True:
        x_try = x + alpha * step
        out = residual(x_try)
        if float(out[0] @ out[0]) < (1.0 - ARMIJO_DECREASE * alpha) * norm \
                or alpha < STATIC_MIN_STEP:
            return x_try, out
        alpha *= 0.5


class ContactLaw:
    """The contact law of a condensed run (module docstring): the rigid law's behaviour; a law
    overrides what it changes.

    ``gaps`` (n_g,) int: the rows of lambda whose condition is a physical gap (elastic normal
    contact): never projected, their largest |g| the recorded residual; none for the rigid law.
    """

    #: the law's name (``Scenario.contact`` through :func:`~vbi_exudyn.specs.contact.law_name`)
    name: ClassVar[str] = "rigid"
    #: the large path's step
    large_step: ClassVar[type[_LargeLoop]] = _LargeLoop
    #: the compact path's step
    compact_step: ClassVar[type[_CompactLoop]] = _CompactLoop

    def __init__(self, cm: CoupledModel, scenario) -> None:
        self.gaps = np.zeros(0, dtype=np.intp)
        #: rows released to a force law (creep, :mod:`.creep`): never projected, no residual
        self.free = np.zeros(0, dtype=np.intp)

    def compact_operators(self, cm, lay, blocks, G_V, *, nm, grid) -> _CompactOperators:
        """The compact path's operators (:class:`~.operators._CompactOperators`' arguments)."""
        return _CompactOperators(cm, lay, blocks, G_V, nm=nm, grid=grid)

    def large_operators(self, cm, lay, blocks, G_V, *, nm, grid) -> _LargeOperators:
        """The large path's operators (:class:`~.operators._LargeOperators`' arguments)."""
        return _LargeOperators(cm, lay, blocks, G_V, nm=nm, grid=grid)

    def initial_state(self, cm: CoupledModel, rigid_state, accelerations):
        """(q_V, v_V, a_V, q_B, v_B, a_B, lambda) at t = 0 from the rigid one ``rigid_state``
        (:func:`~.initial.initial_state`'s tuple); ``accelerations``:
        :func:`~.initial.constrained_accelerations` of the run's bridge."""
        return rigid_state

    def initial_residual(self) -> float:
        """[m] the recorded residual at t = 0."""
        return 0.0

    def run_options(self, ops, steps: int) -> dict:
        """The law's entries of ``RunStats.options`` after ``steps`` steps of ``ops``."""
        return {}

    def contact_state(self, cm: CoupledModel, lam: np.ndarray):
        """(``Result.contact_state``, static multipliers) of the recorded multipliers ``lam``
        (n_t, m); (None, None): the Result derives the rigid law's from the forces' sign."""
        return None, None

    def wheel_lateral_forces(self, every: int, count: int) -> np.ndarray | None:
        """(count, K, 2) [N] each wheel's lateral force at the recorded samples, or None (the
        paper's constraint gives the wheelset's resultant only)."""
        return None


class RigidLaw(ContactLaw):
    """The paper's rigid contact: every contact condition at acceleration level (Eq. 19)."""


class HertzLaw(ContactLaw):
    """Hertz normal contact (``HertzContact``) per contact row of the condensation solver's
    lambda, the tangential resultant rigid.

    ``normal`` (m,) bool: the normal rows (contacts 0, 1 of a 3D wheelset, the one contact of
    a planar wheel); ``coefficient`` (m,) [N/m^1.5] C_H of each normal row (2 C_H planar),
    ``load`` (n_N,) [N] the static load P0 of each normal row for the linearised law (H4) (set
    by :meth:`initial_state`).
    """

    name = "hertz"
    large_step = ElasticLargeLoop

    def __init__(self, cm: CoupledModel, scenario) -> None:
        super().__init__(cm, scenario)
        if scenario.entry == "sudden":
            raise ValueError("`Scenario.entry` = 'sudden': with elastic contact the condensation "
                             "solver starts from the curve's own equilibrium only; give "
                             "entry='spiral' or contact='rigid'")
        law: HertzContact = scenario.contact
        self.law = law
        m = cm.n_lambda
        self.normal = np.zeros(m, dtype=bool)
        self.coefficient = np.zeros(m)
        for a in cm.ws_axles:
            n_c = a.lam.stop - a.lam.start
            veh = cm.scenario.train.vehicles[a.vehicle]
            c_h = law.coefficient_for(getattr(veh, "wheel_radius", None))
            rows = np.arange(a.lam.start, a.lam.stop)[:2 if n_c == MAX_CONTACTS else 1]
            self.normal[rows] = True
            self.coefficient[rows] = c_h if n_c == MAX_CONTACTS else SINGLE_CONTACT_SPRINGS * c_h
        self.N = np.flatnonzero(self.normal)
        self.T = np.flatnonzero(~self.normal)
        self.C = self.coefficient[self.N]
        self.load = np.full(len(self.N), np.nan)  # (n_N,) P0 of (H4)
        self.gaps = self.N

    def compact_operators(self, cm, lay, blocks, G_V, *, nm, grid) -> ElasticCompactOperators:
        return ElasticCompactOperators(cm, lay, blocks, G_V, nm=nm, grid=grid, law=self)

    def large_operators(self, cm, lay, blocks, G_V, *, nm, grid) -> ElasticLargeOperators:
        return ElasticLargeOperators(cm, lay, blocks, G_V, nm=nm, grid=grid, law=self)

    def force_and_stiffness(self, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """[N], [N/m] lambda_N and d lambda_N / d delta of the normal rows at penetrations
        ``delta`` (n_N,) [m]: (H1), or (H4) once ``load`` is set with ``linearised``."""
        if self.law.linearised and np.isfinite(self.load).all():
            k = hertz.linearised_stiffness(self.load, self.C)
            f = hertz.linearised_force(delta, self.C, self.load)
            return f, np.where(f > 0.0, k, 0.0)
        return hertz.hertz_force(delta, self.C), hertz.hertz_stiffness(delta, self.C)

    def initial_state(self, cm: CoupledModel, rigid_state, accelerations):
        """The rigid state ``rigid_state`` brought to the vehicles' static equilibrium with
        Hertz springs (module docstring), then the accelerations from ``accelerations`` with
        the normal forces prescribed.  Sets ``load`` (the static normal loads, P0 of H4)."""
        law = self
        q_V, v_V, _a_V, q_B, v_B, _a_B, _lam = rigid_state
        N, T, n = law.N, law.T, cm.n_V
        WN, WT = cm.W_V[:, law.N], cm.W_V[:, law.T]
        r = cm.excitation_start[0]
        lam0 = cm.lam0
        scale = float(np.abs(lam0[N]).max())
        if len(N) and lam0[N].min() <= 0.0:
            # every inner wheel in tension on the rigid rail: with unilateral contact the linearised
            # car (no geometric stiffness of its weight) has no equilibrium, it tips over the outer
            # rail -- measured on R = 2500 m uncanted at 300 km/h (inner loads -219 / -119 N): the
            # static Jacobian is singular (cond 6e15) with the inner wheels off
            raise ValueError(f"`Scenario.contact` = {law.law!r}: the smallest rigid static wheel load "
                             f"is {lam0[N].min():.4g} N (a wheel the rigid rail holds in tension): "
                             "with elastic contact the condensation solver's linearised car has no "
                             "static equilibrium (it would tip over the outer rail); cant the curve, "
                             "lower the speed, or use contact='rigid' or solver='exudyn' (absolute "
                             "kinematics)")
        # start: the rigid state with each wheelset lowered by its rigid load's deflection
        # (through its own coordinates only, the projector's Q: W_N^T dq = -delta, W_T^T dq = 0)
        Q = _Projector(cm).Q
        q = q_V - Q[:, N] @ hertz.static_deflection(np.maximum(lam0[N], 0.0), law.C)
        lamT = lam0[T].copy()
        A = np.zeros((n + len(T), n + len(T)))
        A[:n, n:], A[n:, :n] = -WT, WT.T

        def residual(q, lamT):
            delta = -(WN.T @ q - r[N])  # penetrations; a wheel with delta <= 0 carries nothing
            f = hertz.hertz_force(delta, law.C)
            return (np.concatenate([cm.K_V @ q - WN @ f - WT @ lamT - cm.F_V,  # K q - W lambda = F
                                    WT.T @ q - r[T]]), hertz.hertz_stiffness(delta, law.C))

        res, k = residual(q, lamT)
        for _ in range(STATIC_MAX_ITERATIONS):
            A[:n, :n] = cm.K_V + (WN * k) @ WN.T
            step = np.linalg.solve(A, -res)
            # backtracking on |R| (a wheel near zero load makes the plain Newton cycle between
            # touching and lifted: measured on R = 2500 m uncanted at 300 km/h)
            x, (res, k) = backtracking_step(lambda x: residual(x[:n], x[n:]),
                                            np.concatenate([q, lamT]), step, res)
            q, lamT = x[:n], x[n:]
            if np.abs(res).max() <= NEWTON_TOLERANCE * scale:
                break
        else:
            raise RuntimeError("elastic contact: the vehicles' static equilibrium with Hertz springs "
                               f"did not converge in {STATIC_MAX_ITERATIONS} Newton iterations "
                               f"(largest force residual {np.abs(res[:n]).max():.3e} N, smallest "
                               f"rigid static wheel load {lam0[N].min():.4g} N); use "
                               "contact='rigid' or solver='exudyn'")
        lam = np.zeros(cm.n_lambda)
        lam[N] = hertz.hertz_force(-(WN.T @ q - r[N]), law.C)
        lam[T] = lamT
        law.load = lam[N].copy()
        a_V, a_B, lam = accelerations(cm, 0.0, q, v_V, q_B, v_B, excitation=cm.excitation_start,
                                      prescribed=(N, lam[N]))
        return q, v_V, a_V, q_B, v_B, a_B, lam

    def initial_residual(self) -> float:
        """[m] the largest gap at t = 0: the static deflection."""
        return float(hertz.static_deflection(self.load, self.C).max(initial=0.0))

    def run_options(self, ops, steps: int) -> dict:
        return {"contact_newton_iterations": ops.iterations / max(steps, 1),
                "contact_newton_max_iterations": ops.max_iterations}

    def contact_state(self, cm: CoupledModel, lam: np.ndarray):
        """The state from the normal forces against the Hertz static equilibrium's (the
        multipliers at t = 0, as Exudyn's pre-run)."""
        static = lam[0]
        return contact_state(contact_table(cm, lam), contact_table(cm, static)), static


#: the condensation solver's contact laws by name (:func:`~vbi_exudyn.specs.contact.law_name`)
LAWS: dict[str, type[ContactLaw]] = {RigidLaw.name: RigidLaw, HertzLaw.name: HertzLaw}


def contact_law(cm: CoupledModel, scenario) -> ContactLaw:
    """The contact law of ``scenario`` (its ``contact``) on the coupled model ``cm``."""
    return LAWS[law_name(scenario.contact)](cm, scenario)
