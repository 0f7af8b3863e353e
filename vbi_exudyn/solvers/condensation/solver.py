"""The condensation solver: build the run, advance it block by block, finish its Result.

:class:`CondensationSolver` is the :class:`~vbi_exudyn.solvers.base.Solver` of the paper's
scheme (the step: :mod:`.step`).  ``_build`` makes the parts every run shares (the coupled
model, the contact law chosen once (:mod:`.laws`), the constant vehicle operators, the bridge
solver) and then one of two runs:

* compact (``_compact_run``: a small bridge, ``DENSE_PROPAGATION_MAX_DOF``, and a small
  contact-state product, ``COMPACT_MAX_ENTRIES``): S_B^-1 dense, every per-step product one
  matvec;
* large (``_large_run``): the banded factor of S_B (or the modes), the S_B^-1 columns of the
  segments under the train (:class:`~.bridge._ColumnCache`), refused up front when it would not
  fit in memory (:func:`_check_large_path_memory`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from vbi_exudyn.assembly.bridge_matrices import modal_matrices, modal_mode_count
from vbi_exudyn.assembly.coupled import ELEMENT_DOFS, MAX_CONTACTS, CoupledModel
from vbi_exudyn.results import RunStats
from vbi_exudyn.solvers.base import (
    MEMORY_FRACTION,
    LoopTime,
    ModelPart,
    ModelSize,
    Solver,
    TimeGrid,
    _size,
    available_memory,
    dense_vehicle_part,
    fe_assembly_part,
    recorded_rows_part,
    register_solver,
)
from vbi_exudyn.solvers.condensation.bridge import (
    BANDED_MAX_HALF_BANDWIDTH,
    _BandedSolver,
    _ColumnCache,
    _DenseBlocks,
    _ModalSolver,
)
from vbi_exudyn.solvers.condensation.creep import creep_law
from vbi_exudyn.solvers.condensation.history import _History
from vbi_exudyn.solvers.condensation.initial import (
    _Projector,
    constrained_accelerations,
    initial_state,
)
from vbi_exudyn.solvers.condensation.laws import LAWS, ContactLaw, contact_law
from vbi_exudyn.solvers.condensation.operators import (
    BLOCK_MEMORY_BYTES,
    MAX_BLOCK_STEPS,
    _ContactOperators,
    _Layout,
)
from vbi_exudyn.solvers.condensation.step import _ContactSpaceStep
from vbi_exudyn.solvers.newmark import NewmarkConstants, newmark_constants
from vbi_exudyn.solvers.recording import BridgeRecorder, build_result, default_points

#: [-] bridge DOF count up to which S_B^-1 [C_B K_B] is kept dense (one matvec per step beats
#: two sparse products and a triangular solve below this size; measured in benchmarks/)
DENSE_PROPAGATION_MAX_DOF = 400
#: the stabilization of ``SolverOptions(stabilization=None)``: wheelsets projected back onto the
#: position- and velocity-level contact conditions after each step (the drift of the paper's
#: acceleration-level scheme, "none", grows over long runs)
DEFAULT_STABILIZATION = "projection"
#: [-] contacts x state size up to which the per-step operators are dense matrices over the
#: whole state ("compact path": ~10 numpy calls per step; beyond it their assembly costs more
#: than the gathers they replace; measured in benchmarks/)
COMPACT_MAX_ENTRIES = 40_000


def _check_large_path_memory(cm: CoupledModel, grid: TimeGrid, modes: int | None = None) -> None:
    """Refuse a bridge whose large-path operators would not fit in memory, with the estimate
    and the fixes: the column cache, the banded factor (the modal bridge: Phi and Phi^T for
    ``modes`` modes), the pair blocks and one block of states and operators (the recorded
    histories are the base class's estimate)."""
    K, d = len(cm.ws_axles), ELEMENT_DOFS
    cache = _ColumnCache.bytes_estimate(cm, grid)
    factor = (8.0 * (BANDED_MAX_HALF_BANDWIDTH + 1) * cm.n_B if modes is None
              else 8.0 * 2 * modes * cm.n_B)
    pairs = 8.0 * 4 * K * K * d * d  # the pair blocks and their products per run
    # the block history's states (``_History.X``)
    states = 8.0 * 3 * (min(MAX_BLOCK_STEPS, grid.steps) + 1) * (cm.n_V + cm.n_B + 2)
    # one block of operators: G, the bridge part and its congruence (~4 m^2), the rows (~20 K
    # 3 x 16) per step, at most BLOCK_MEMORY_BYTES (``_LargeOperators._windows_per_block``)
    m, c = cm.n_lambda, MAX_CONTACTS
    operators = min(float(BLOCK_MEMORY_BYTES), 8.0 * (min(MAX_BLOCK_STEPS, grid.steps) + 1)
                    * (4 * m * m + 20 * K * c * d))
    need = cache + factor + pairs + states + operators
    available = available_memory()
    if need > MEMORY_FRACTION * available:
        raise ValueError(
            f"`bridge` ({cm.n_B} DOFs) under {K} wheelsets: the condensation solver needs "
            f"~{_size(need)} (S_B^-1 columns of the segments under the train {_size(cache)}, "
            f"{'banded factor' if modes is None else 'mode shapes'} {_size(factor)}, "
            f"pair blocks {_size(pairs)}, one block of states "
            f"{_size(states)} and of contact operators {_size(operators)}), more than "
            f"{MEMORY_FRACTION:.0%} "
            f"of the {_size(available)} available: use fewer elements per span "
            f"(Bridge.elements_per_span), a shorter train, or a machine with more memory")



def _block_inverse(S: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Inverse of a block-diagonal matrix, block by block (vehicles are decoupled, Eq. 11)."""
    out = np.zeros_like(S)
    for a, b in zip(starts[:-1], starts[1:], strict=True):
        if b > a:
            out[a:b, a:b] = sla.inv(S[a:b, a:b])
    return out



@dataclass(frozen=True)
class _Shared:
    """What both runs of ``CondensationSolver._build`` start from: the coupled model, its
    contact law, the Newmark constants, the layout, the vehicles' constant operators (Eq. 11
    blocks, S_V = M_V + gamma h C_V + beta h^2 K_V), the bridge solver and the modal basis."""

    cm: CoupledModel
    law: ContactLaw
    nm: NewmarkConstants
    lay: _Layout
    Sinv_V: np.ndarray  #: (n_V, n_V) S_V^-1, block diagonal per vehicle
    Y_V: np.ndarray  #: (n_V, m) S_V^-1 W_V: accelerations of unit multipliers, constant
    G_V: np.ndarray  #: (m, m) W_V^T S_V^-1 W_V, the constant vehicle part of G
    compact: bool  #: the compact run (module docstring), else the large one
    bridge: _BandedSolver | _ModalSolver  #: S_B^-1 b
    phi: np.ndarray | None  #: (n_B, modes) the modal bridge's mode shapes (None: FE bridge)
    modes: int | None  #: [-] modes of the modal bridge (None: the full FE bridge)


@dataclass(frozen=True)
class _CondensedRun:
    """What ``CondensationSolver._build`` makes: the model, the block operators of its path,
    the path's step, the block history and the contact law."""

    cm: CoupledModel
    rec: BridgeRecorder
    ops: _ContactOperators
    loop: _ContactSpaceStep
    hist: _History
    stabilization: str  #: the stabilization used ("projection" or "none")
    modes: int | None  #: [-] modes of the modal bridge (None: the full FE bridge)


    stabilization: str  #: the stabilization used ("projection" or "none")
    modes: int | None  #: [-] modes of the modal bridge (None: the full FE bridge)
    law: ContactLaw  #: the run's contact law


@register_solver
class CondensationSolver(Solver):
    """The paper's scheme: Newmark on Eq. (23), solved in the contact space (:mod:`.step`)."""

    name = "condensation"
    reads = frozenset({"beta", "gamma", "stabilization", "bridge", "modes", "modal_cutoff_hz"})
    #: the contact laws of :mod:`.laws`, on both paths
    contact_laws = tuple(LAWS)
    #: the paper's tangential constraint and creep (:mod:`.creep`, the compact path)
    lateral_laws = ("constraint", "creep")

    def _check_options(self, p) -> None:
        super()._check_options(p)
        if self.options.bridge == "beam":
            p.add("options.bridge", "beam", "the Exudyn beam-element bridge exists in the "
                  "'exudyn' solver only; give 'fe' or 'modal' here")

    def model_parts(self, size: ModelSize) -> tuple[ModelPart, ...]:
        """The FE assembly, the dense rows of the recorded points and the dense vehicle arrays
        (``CoupledModel`` assembles the vehicles' block diagonals as full n_V x n_V arrays)."""
        return (fe_assembly_part(size), recorded_rows_part(size), dense_vehicle_part(size))

    def _build(self) -> _CondensedRun:
        base = self._shared()
        return self._compact_run(base) if base.compact else self._large_run(base)

    def _shared(self) -> _Shared:
        """The parts both runs share (:class:`_Shared`); the contact law chosen here, once."""
        sc, opt, grid = self.scenario, self.options, self.grid
        cm = CoupledModel(sc)
        law = creep_law(cm, sc) if sc.creep is not None else contact_law(cm, sc)
        fe = cm.fe
        nm = newmark_constants(grid.dt, opt.beta, opt.gamma)
        # ---- constant operators (Eq. 11 blocks): S = M + gamma h C + beta h^2 K
        S_V = nm.effective(cm.M_V, cm.C_V, cm.K_V)
        Sinv_V = _block_inverse(S_V, cm.vehicle_start)
        Y_V = Sinv_V @ cm.W_V  # (n_V, m) accelerations of unit multipliers, constant
        G_V = cm.W_V.T @ Y_V  # (m, m) constant vehicle part of B^T S^-1 W
        lay = _Layout(cm)
        compact = cm.n_B <= DENSE_PROPAGATION_MAX_DOF and cm.n_lambda * lay.n <= COMPACT_MAX_ENTRIES
        modes = (modal_mode_count(fe, modes=opt.modes, cutoff_hz=opt.modal_cutoff_hz)
                 if opt.bridge == "modal" else None)
        if not compact:  # refuse what will not fit before the factorisation
            _check_large_path_memory(cm, grid, modes=modes)
        phi = None
        if modes is not None:  # S_B^-1 -> Phi S_m^-1 Phi^T (``_ModalSolver``): paths unchanged
            phi, K_m, D_m = modal_matrices(fe, modes)
            bridge = _ModalSolver(phi, nm.effective(np.eye(len(K_m)), D_m, K_m))
        else:
            bridge = _BandedSolver(nm.effective(fe.M, fe.C, fe.K).tocsc())
        return _Shared(cm=cm, law=law, nm=nm, lay=lay, Sinv_V=Sinv_V, Y_V=Y_V, G_V=G_V,
                       compact=compact, bridge=bridge, phi=phi, modes=modes)

    def _compact_run(self, base: _Shared) -> _CondensedRun:
        """Small bridge: S_B^-1 dense (one matvec per step), the compact operators and step."""
        cm, lay, nm, grid = base.cm, base.lay, base.nm, self.grid
        fe, n_V, n_B, n = cm.fe, cm.n_V, cm.n_B, lay.n
        Sinv = np.zeros((n_B + 1, n_B + 1))  # padded with the dummy DOF
        Sinv[:n_B, :n_B] = base.bridge.solve(np.eye(n_B))
        Sinv[:n_B, :n_B] = 0.5 * (Sinv[:n_B, :n_B] + Sinv[:n_B, :n_B].T)  # S_B symmetric
        ops = base.law.compact_operators(cm, lay, _DenseBlocks(Sinv, cm.elem_idx), base.G_V,
                                         nm=nm, grid=grid)
        Q, rec, hist = self._history(base, ops)
        # unconstrained accelerations a0 = S^-1 (F - C v~ - K u~) = A [v~; u~]
        Sinv_V = base.Sinv_V
        A = np.zeros((n, 2 * n))
        A[:n_V, :n_V], A[:n_V, n:n + n_V] = -Sinv_V @ cm.C_V, -Sinv_V @ cm.K_V
        A[:n_V, n + lay.one] = Sinv_V @ cm.F_V
        bs = lay.bridge
        A[bs, bs] = -Sinv[:n_B, :n_B] @ fe.C.toarray()
        A[bs, n + lay.bridge.start:n + lay.bridge.stop] = -Sinv[:n_B, :n_B] @ fe.K.toarray()
        loop = base.law.compact_step(nm=nm, ops=ops, hist=hist, lay=lay, Q=Q, A=A,
                                     Sinv_V=Sinv_V, Sinv_B=Sinv[:n_B, :n_B])
        return self._run(base, ops, loop, rec, hist, Q)

    def _large_run(self, base: _Shared) -> _CondensedRun:
        """Large bridge: S_B^-1 only at the segments under the train, as it moves; the large
        operators and step."""
        cm, lay, nm, grid = base.cm, base.lay, base.nm, self.grid
        fe, n_V, n_B, n = cm.fe, cm.n_V, cm.n_B, lay.n
        ops = base.law.large_operators(cm, lay, _ColumnCache(base.bridge, cm, grid), base.G_V,
                                       nm=nm, grid=grid)
        Q, rec, hist = self._history(base, ops)
        cC, cK = fe.C.tocoo(), fe.K.tocoo()  # bridge rows: -C v~ - K u~ (solved later)
        A_B = sp.csr_matrix((-np.concatenate([cC.data, cK.data]),
                             (np.concatenate([cC.row, cK.row]),
                              n_V + np.concatenate([cC.col, n + cK.col]))),
                            shape=(n_B, 2 * n))
        loop = base.law.large_step(nm=nm, ops=ops, hist=hist, lay=lay, Q=Q, A_B=A_B,
                                   bridge=base.bridge, cm=cm, Y_V=base.Y_V, Sinv_V=base.Sinv_V)
        return self._run(base, ops, loop, rec, hist, Q)

    def _history(self, base: _Shared, ops: _ContactOperators):
        """The projector (None without stabilization), the recorder and the block history."""
        cm, law = base.cm, base.law
        Q = _Projector(cm).Q if self._stabilization == "projection" else None
        if Q is not None:  # the law's physical gaps and released rows are never projected
            Q = Q.copy()
            Q[:, law.gaps] = 0.0
            Q[:, law.free] = 0.0
        rec = BridgeRecorder(cm.fe, self.output.points or default_points(self.scenario.bridge))
        hist = _History(ops.block, base.lay, cm.n_lambda, rec, self.grid, projected=Q is not None,
                        gaps=law.gaps, free=law.free)
        return Q, rec, hist

    @property
    def _stabilization(self) -> str:
        return self.options.stabilization or DEFAULT_STABILIZATION

    def _run(self, base: _Shared, ops: _ContactOperators, loop: _ContactSpaceStep,
             rec: BridgeRecorder, hist: _History, Q: np.ndarray | None) -> _CondensedRun:
        """The initial state X = [q; q'; q''] (3, n) of the law (the constant 1 in the last
        column) in the history's row 0, and the run."""
        cm, lay, law = base.cm, base.lay, base.law
        n_V = cm.n_V
        X0 = hist.X[0]
        accelerations = functools.partial(constrained_accelerations, basis=base.phi)
        (X0[0, :n_V], X0[1, :n_V], X0[2, :n_V], X0[0, lay.bridge], X0[1, lay.bridge],
         X0[2, lay.bridge], lam) = law.initial_state(cm, initial_state(cm, basis=base.phi),
                                                     accelerations)
        X0[0, lay.one] = 1.0
        hist.start(lam)
        ops.start(lam)
        hist.res[0] = law.initial_residual()
        return _CondensedRun(cm=cm, rec=rec, ops=ops, loop=loop, hist=hist,
                             stabilization=self._stabilization, modes=base.modes, law=law)

    def _advance(self, run: _CondensedRun, step: int) -> int:
        """One block of steps from ``step`` on: its operators, its steps, its outputs."""
        run.ops.prepare(step)
        nt = run.ops.j1 - run.ops.j0
        run.loop.run_block(run.hist.X, nt)
        run.hist.flush(run.ops.j0, nt)
        return run.ops.j1

    def _finish(self, run: _CondensedRun, loop: LoopTime):
        hist, opt = run.hist, self.options
        stats = RunStats(solver=self.name, steps=self.grid.steps, dt=opt.dt, wall_time=0.0,
                         integration_time=loop.wall, integration_cpu_time=loop.cpu,
                         max_constraint_residual=hist.max_g, max_velocity_residual=hist.max_gd,
                         options={"beta": opt.beta, "gamma": opt.gamma,
                                  "stabilization": run.stabilization, "bridge": opt.bridge,
                                  "modes": run.modes,  # None: the full FE bridge
                                  "max_projection_correction": hist.max_corr})
        stats.options.update(run.law.run_options(run.ops, self.grid.steps))
        sl = slice(0, hist.j_out)
        state, static_lam = run.law.contact_state(run.cm, hist.lam_out[sl])
        return build_result(run.cm, run.rec, solver=self.name, t=hist.t[sl], q_V=hist.q_V[sl],
                            a_V=hist.a_V[sl], lam=hist.lam_out[sl], bridge_vals=hist.bridge[sl],
                            env_min=hist.env_min, env_max=hist.env_max, residual=hist.res[sl],
                            stats=stats, bridge_acc=hist.bridge_acc[sl], contact_state=state,
                            static_lam=static_lam,
                            wheel_lateral=run.law.wheel_lateral_forces(self.grid.every,
                                                                       hist.j_out))


