r"""The paper's matrix-condensation scheme (Eqs. 19-24) integrated with Newmark, efficiently.

Newmark on the condensed Eq. (23) is, step for step, the same as Newmark on Eq. (10) with the
acceleration-level contact condition (Eq. 19) imposed at t_{n+1}: Eq. (23) holds for (u, u', u'')
exactly when M u'' = h + W lambda and W^T u'' + w'' = 0 with lambda from Eq. (22).  With the
Newmark predictors u~, v~ and u = u~ + beta h^2 a, u' = v~ + gamma h a, the step reads

    S a - W lambda = F - C v~ - K u~ ,          S = M + gamma h C + beta h^2 K     (constant)
    B^T a          = c ,                        B^T = W^T + 2 v gamma h W'^T + v^2 beta h^2 W''^T
    c = -(2 v W'^T v~ + v^2 W''^T u~ + v^2 r_c'')                                    (Eq. A.9)

(with W' = [0; -W_B'] and the paper's r_c = -r for a rail profile r, this is
c = 2 v W_B' . v~_B + v^2 W_B'' . u~_B + v^2 r'' in bridge rows)

so a = a0 + S^-1 W lambda with a0 = S^-1 (F - C v~ - K u~) and
(B^T S^-1 W) lambda = c - B^T a0.  This module solves exactly that, without ever forming an
(n x n) matrix per step:

* S is block diagonal (vehicles | bridge, Eq. 11) and constant on a curve of constant radius
  and speed: factorised once; S_V^-1 is dense per vehicle, S_B^-1 dense once (n_B^2 memory);
* the vehicle part of the contact-space matrix, W_V^T S_V^-1 W_V, is constant;
* the bridge part touches only the 12 DOFs of each loaded element: it is gathered from S_B^-1
  per step, (12 K)^2 numbers for K wheelsets on the bridge;
* the multipliers are found in the contact space (m = 3 per wheelset).

The literal dense Eq. (23) lives in :mod:`vbi_exudyn.solvers.dense` as the reference.
"""

from __future__ import annotations

import sys

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from vbi_exudyn.results import RunStats
from vbi_exudyn.solvers.base import Solver, register_solver
from vbi_exudyn.solvers.coupled import MAX_CONTACTS, CoupledModel
from vbi_exudyn.solvers.recording import BridgeRecorder, build_result, default_points

#: [-] bridge DOF count up to which S_B^-1 [C_B K_B] is kept dense (one matvec per step beats
#: two sparse products and a triangular solve below this size; measured in benchmarks/)
DENSE_PROPAGATION_MAX_DOF = 400
#: [-] bridge DOF count above which the dense S_B^-1 (n_B^2 doubles) is refused: 8000 DOFs
#: is 512 MB.  Larger bridges need a modal or column-cached variant (not implemented).
DENSE_INVERSE_MAX_DOF = 8000
#: [s] wall time between progress messages
PROGRESS_INTERVAL = 5.0


def initial_state(cm: CoupledModel):
    """Initial (q, q', q'', lambda): vehicles in static equilibrium on the rigid curve entering
    at rest relative to the track, bridge undeformed; accelerations from the constrained system.
    """
    n_V, n_B = cm.n_V, cm.n_B
    q_V, v_V = cm.q_start_V.copy(), np.zeros(n_V)
    q_B, v_B = np.zeros(n_B), np.zeros(n_B)
    if (cm.profiles is not None or cm.hunting is not None) and cm.n_lambda:
        # rails with irregularities: the wheelsets start on them (g = 0, g' = 0), the rest of
        # the vehicle in its smooth-track equilibrium (a small initial transient follows)
        r, rd, _ = cm.excitation(0.0)
        Q = _Projector(cm).Q
        q_V -= Q @ (cm.W_V.T @ q_V - r)
        v_V -= Q @ (cm.W_V.T @ v_V - rd)
    a_V, a_B, lam = constrained_accelerations(cm, 0.0, q_V, v_V, q_B, v_B)
    return q_V, v_V, a_V, q_B, v_B, a_B, lam


def constrained_accelerations(cm: CoupledModel, t, q_V, v_V, q_B, v_B):
    """Solve M a - W lambda = h, W^T a + w'' = 0 at one instant (sparse augmented system)."""
    fe = cm.fe
    idx, rows = cm.bridge_rows(cm.wheelset_positions(t), cm.wheelset_gamma(t))
    m = cm.n_lambda
    K = len(cm.ws_axles)
    n_B = cm.n_B
    # dense-in-contact-space bridge rows as a sparse (m x n_B) matrix
    WB = _rows_matrix(rows[:, 0], idx, cm.valid, m, n_B)
    W1 = _rows_matrix(rows[:, 1], idx, cm.valid, m, n_B)
    W2 = _rows_matrix(rows[:, 2], idx, cm.valid, m, n_B)
    v = cm.arc_rate
    h_V = cm.F_V - cm.C_V @ v_V - cm.K_V @ q_V
    h_B = cm.bridge_load(t)[:n_B] - fe.C @ v_B - fe.K @ q_B
    c = 2 * v * (W1 @ v_B) + v**2 * (W2 @ q_B) + cm.excitation(t)[2]
    n = cm.n_V + n_B + m
    A = sp.bmat([[sp.csr_matrix(cm.M_V) if cm.n_V else None, None,
                  -sp.csr_matrix(cm.W_V) if m else None],
                 [None, fe.M, WB.T if m else None],
                 [sp.csr_matrix(cm.W_V.T) if m else None, -WB if m else None, None]],
                format="csc") if cm.n_V else fe.M.tocsc()
    rhs = np.concatenate([h_V, h_B, c])
    sol = spla.spsolve(A, rhs).reshape(n)
    del K
    return sol[:cm.n_V], sol[cm.n_V:cm.n_V + n_B], sol[cm.n_V + n_B:]


def _rows_matrix(rows, idx, valid, m, n_B) -> sp.csr_matrix:
    """(m x n_B) sparse matrix from padded per-wheelset rows (K, 3, 12) over ``idx`` (K, 12)."""
    K = rows.shape[0]
    if m == 0:
        return sp.csr_matrix((0, n_B))
    r = rows.reshape(K * MAX_CONTACTS, 12)[valid]
    cols = np.repeat(idx, MAX_CONTACTS, axis=0)[valid]
    mat = sp.csr_matrix((r.ravel(), (np.repeat(np.arange(m), cols.shape[1]), cols.ravel())),
                        shape=(m, n_B + 1))
    return mat[:, :n_B]


class _ContactOperators:
    """Contact-space operators of a block of steps, computed ahead in one vectorised pass.

    The contact positions s_k(t) = s0_k + v t are known in advance, so everything that depends
    on time only -- the rows W_B, W_B', W_B'' (Eqs. 15-18), B^T, the contact-space matrix
    G = B^T S^-1 W and its inverse, and S_B^-1 W_B -- is evaluated for a block of steps at once.
    Only state-dependent products remain in the time loop.
    """

    def __init__(self, cm: CoupledModel, Sinv: np.ndarray, G_V: np.ndarray, *, h, beta, gamma):
        self.cm, self.Sinv, self.G_V = cm, Sinv, G_V
        self.h, self.c1, self.c2 = h, 2 * cm.arc_rate * gamma * h, cm.arc_rate**2 * beta * h * h
        K = len(cm.ws_axles)
        m = cm.n_lambda
        # S_B^-1 restricted to pairs of elements, (n_el+1, n_el+1, 12, 12): the gather of the
        # bridge part of G becomes a gather of contiguous 12 x 12 blocks
        ei = cm.elem_idx
        self.Epair = Sinv[ei[:, None, :, None], ei[None, :, None, :]]
        # S_B^-1 columns of each element's DOFs, (n_el+1, n_B+1, 12), for a = a0 + S^-1 W lambda
        self.cols = np.ascontiguousarray(Sinv[:, ei].transpose(1, 0, 2))
        per_step = 8 * (K * K * 144 + 8 * K * 3 * 12 + m * m)
        self.block = int(max(1, min(MAX_BLOCK_STEPS, BLOCK_MEMORY_BYTES // max(per_step, 1))))
        self.j0 = self.j1 = 0

    def prepare(self, step: int, last: int) -> None:
        """Compute the operators of steps ``step .. step + block - 1`` (clipped at ``last``)."""
        cm = self.cm
        self.j0, self.j1 = step, min(step + self.block, last + 1)
        t = np.arange(self.j0, self.j1) * self.h
        nt, K = len(t), len(cm.ws_axles)
        s = cm.wheelset_positions(t)
        e, _ = cm.locate(s)
        idx, rows = cm.bridge_rows(s, cm.wheelset_gamma(t))
        W0, W1, W2 = rows[:, :, 0], rows[:, :, 1], rows[:, :, 2]  # (nt, K, 3, 12)
        Bb = W0 + self.c1 * W1 + self.c2 * W2
        # only wheelsets on the deck during this block couple through the bridge
        on = np.flatnonzero(np.any(e < len(cm.elem_s0), axis=0))
        eo = e[:, on]
        E = self.Epair[eo[:, :, None], eo[:, None, :]]  # (nt, K_on, K_on, 12, 12)
        GB = np.zeros((nt, K, K, MAX_CONTACTS, MAX_CONTACTS))
        GB[:, on[:, None], on[None, :]] = (Bb[:, on, None] @ E) @ W0[:, None, on].swapaxes(-1, -2)
        valid = cm.valid
        GB = GB.swapaxes(2, 3).reshape(nt, K * MAX_CONTACTS, K * MAX_CONTACTS)
        all_valid = len(valid) == K * MAX_CONTACTS  # every wheelset 3D: no selection copies
        if not all_valid:
            GB = GB[:, valid][:, :, valid]
        GB += self.G_V[None]
        # small contact spaces: invert the whole block at once; large ones: keep G and solve
        # per step (a batched inverse of 120 x 120 costs ~6x an LU solve)
        self.batched = len(valid) <= BATCH_INVERSE_MAX
        self.G = (np.linalg.inv(GB) if self.batched else GB) if len(valid) else np.zeros((nt, 0, 0))
        flat = ((lambda a: a.reshape(nt, K * MAX_CONTACTS, 12)) if all_valid  # noqa: E731
                else (lambda a: a.reshape(nt, K * MAX_CONTACTS, 12)[:, valid]))
        self.elem = e
        # global state indices: bridge DOFs follow the vehicles' n_V DOFs
        self.gidx = cm.n_V + np.repeat(idx, MAX_CONTACTS, axis=1)[:, valid]  # (nt, m, 12)
        self.gidx_ws = cm.n_V + idx  # (nt, K, 12)
        self.W0, self.W1, self.W2, self.Bb = flat(W0), flat(W1), flat(W2), flat(Bb)
        self.W0ws = W0  # (nt, K, 3, 12) for the bridge acceleration update
        # rows acting on [v~, u~, a0] at the contact DOFs: c - B_B^T a0 (module docstring)
        self.R3 = np.stack([2 * cm.arc_rate * self.W1, cm.arc_rate**2 * self.W2, self.Bb],
                           axis=1)
        self.exc = cm.excitation(t)  # (3, nt, m) rail profile r and its time derivatives


#: [-] contact-space size up to which G^-1 is computed for a whole block at once
BATCH_INVERSE_MAX = 36
#: [-] most steps whose contact operators are computed ahead in one block
MAX_BLOCK_STEPS = 500
#: [B] memory one block of contact operators may take
BLOCK_MEMORY_BYTES = 200 * 2**20


@register_solver
class CondensationSolver(Solver):
    """The paper's scheme: Newmark on Eq. (23), solved in the contact space (module docstring)."""

    name = "condensation"

    def _integrate(self):
        sc, opt = self.scenario, self.options
        cm = CoupledModel(sc)
        fe = cm.fe
        h, beta, gamma, v = opt.dt, opt.beta, opt.gamma, cm.arc_rate
        n_V, n_B, m = cm.n_V, cm.n_B, cm.n_lambda
        if n_B > DENSE_INVERSE_MAX_DOF:
            raise ValueError(f"`bridge` has {n_B} DOFs: the condensation solver keeps S_B^-1 "
                             f"dense and accepts at most {DENSE_INVERSE_MAX_DOF}; use fewer "
                             "elements per span")
        # One state vector per kinematic quantity: [vehicles | bridge | dummy], the dummy DOF
        # (always 0) absorbs the padding of element maps and the "off the bridge" element.
        n = n_V + n_B + 1
        bs = slice(n_V, n_V + n_B)
        # ---- constant operators (Eq. 11 blocks): S = M + gamma h C + beta h^2 K
        S_V = cm.M_V + gamma * h * cm.C_V + beta * h**2 * cm.K_V
        Sinv_V = _block_inverse(S_V, cm.vehicle_start)
        Y_V = Sinv_V @ cm.W_V  # (n_V, m) accelerations of unit multipliers, constant
        G_V = cm.W_V.T @ Y_V  # (m, m) constant vehicle part of B^T S^-1 W
        WVT = np.ascontiguousarray(cm.W_V.T)  # (m, n_V) acts on the vehicle part of the state
        S_B = (fe.M + gamma * h * fe.C + beta * h**2 * fe.K).tocsc()
        lu = spla.splu(S_B)
        Sinv = np.zeros((n_B + 1, n_B + 1))  # padded with the dummy DOF
        Sinv[:n_B, :n_B] = lu.solve(np.eye(n_B))
        Sinv[:n_B, :n_B] = 0.5 * (Sinv[:n_B, :n_B] + Sinv[:n_B, :n_B].T)  # S_B is symmetric
        # unconstrained accelerations a0 = b - A [v~; u~], A = S^-1 [C K] (block diagonal)
        dense_prop = n_B <= DENSE_PROPAGATION_MAX_DOF
        b = np.zeros(n)
        b[:n_V] = Sinv_V @ cm.F_V
        if dense_prop:
            A = np.zeros((n, 2 * n))
            A[:n_V, :n_V], A[:n_V, n:n + n_V] = Sinv_V @ cm.C_V, Sinv_V @ cm.K_V
            A[bs, bs] = Sinv[:n_B, :n_B] @ fe.C.toarray()
            A[bs, n + n_V:n + n_V + n_B] = Sinv[:n_B, :n_B] @ fe.K.toarray()
        else:
            A_V = np.hstack([Sinv_V @ cm.C_V, Sinv_V @ cm.K_V])
            C_B, K_B = fe.C.tocsr(), fe.K.tocsr()
        has_loads = len(cm.load_offset) > 0
        ops = _ContactOperators(cm, Sinv, G_V, h=h, beta=beta, gamma=gamma)
        Q = _Projector(cm).Q if opt.stabilization == "projection" else None
        # ---- output
        points = self.output.points or default_points(sc.bridge)
        rec = BridgeRecorder(fe, points)
        R_out = rec.R.toarray() if dense_prop else rec.R
        n_steps = int(np.ceil(sc.end_time / h - _STEP_ROUNDING))
        every = self.output.every
        n_out = n_steps // every + 1
        t_out = np.zeros(n_out)
        qV_out, aV_out = np.zeros((n_out, n_V)), np.zeros((n_out, n_V))
        lam_out = np.zeros((n_out, m))
        br_out = np.zeros((n_out, len(rec.points) + len(rec.envelope_s), rec.n_q))
        res_out = np.zeros(n_out)
        # ---- initial state: X = [q; q'; q''] (3, n)
        X = np.zeros((3, n))
        (X[0, :n_V], X[1, :n_V], X[2, :n_V], X[0, bs], X[1, bs], X[2, bs],
         lam) = initial_state(cm)
        vals = rec.read(X[0, bs])
        env_min, env_max = vals.copy(), vals.copy()
        t_out[0], qV_out[0], aV_out[0], lam_out[0], br_out[0] = 0.0, X[0, :n_V], X[2, :n_V], lam, vals
        max_g = max_gd = max_corr = 0.0
        # Newmark as matrices on X: [v~; u~] = P X and [u; u'] = [u~; v~] + c a
        P = np.array([[0.0, 1.0, (1.0 - gamma) * h], [1.0, h, (0.5 - beta) * h * h]])
        c_upd = np.array([[beta * h * h], [gamma * h]])
        Z = np.zeros((3, n))  # [v~; u~; a0], gathered together at the contacts
        clock = _Progress(opt.progress, n_steps)
        lam_pad = np.zeros(len(cm.ws_axles) * MAX_CONTACTS)
        valid = cm.valid
        n_rows = vals.shape[0]
        j_out = 1
        for step in range(1, n_steps + 1):
            if step >= ops.j1:
                ops.prepare(step, n_steps)
            j = step - ops.j0
            t1 = step * h
            np.dot(P, X, out=Z[:2])  # Newmark predictors v~, u~
            # unconstrained accelerations a0 = S^-1 (F - C v~ - K u~)
            if dense_prop:
                np.subtract(b, A @ Z[:2].ravel(), out=Z[2])
                if has_loads:
                    Z[2, bs] += Sinv[:n_B, :n_B] @ cm.bridge_load(t1)[:n_B]
            else:
                Z[2, :n_V] = b[:n_V] - A_V @ Z[:2, :n_V].ravel()
                fB = cm.bridge_load(t1)[:n_B] if has_loads else 0.0
                Z[2, bs] = lu.solve(fB - C_B @ Z[0, bs] - K_B @ Z[1, bs])
            a0 = Z[2]
            # contact space: (B^T S^-1 W) lambda = c - B^T a0 (module docstring), with
            # c - B_B^T a0_B = [2 v W_B', v^2 W_B'', B_B] . [v~, u~, a0] at the contact DOFs
            gidx = ops.gidx[j]
            rhs = np.einsum("smj,smj->m", ops.R3[j], Z[:, gidx]) - WVT @ a0[:n_V] + ops.exc[2, j]
            lam = ops.G[j] @ rhs if ops.batched else np.linalg.solve(ops.G[j], rhs)
            # accelerations a = a0 + S^-1 W lambda, W = [W_V; -W_B]
            acc = a0.copy()
            acc[:n_V] += Y_V @ lam
            lam_pad[valid] = lam
            fW = np.einsum("kcj,kc->kj", ops.W0ws[j], lam_pad.reshape(-1, MAX_CONTACTS))
            if dense_prop:
                acc[n_V:] -= np.einsum("knj,kj->n", ops.cols[ops.elem[j]], fW)
            else:
                wl = np.bincount(ops.gidx_ws[j].ravel(), weights=fW.ravel(), minlength=n)
                acc[bs] -= lu.solve(wl[bs])
            acc[-1] = 0.0
            X[:2] = Z[1::-1] + c_upd * acc  # u = u~ + beta h^2 a, u' = v~ + gamma h a
            X[2] = acc
            # drift of the position- and velocity-level conditions (Eqs. A.1, A.3):
            # g = W_V^T q_V - W_B q_B,  g' = W_V^T q_V' - W_B q_B' - v W_B' q_B
            GG = X[:2, :n_V] @ WVT.T - np.einsum("mj,smj->sm", ops.W0[j], X[:2, gidx])
            GG[1] -= v * np.einsum("mj,mj->m", ops.W1[j], X[0, gidx])
            GG -= ops.exc[:2, j]
            if Q is not None:
                if m:
                    max_corr = max(max_corr, float(np.abs(GG[0]).max()))
                X[:2, :n_V] -= GG @ Q.T
                gmax = 0.0
            else:
                gmax = float(np.abs(GG[0]).max()) if m else 0.0
                max_g = max(max_g, gmax)
                max_gd = max(max_gd, float(np.abs(GG[1]).max()) if m else 0.0)
            vals = (R_out @ X[0, bs]).reshape(n_rows, 3)
            np.minimum(env_min, vals, out=env_min)
            np.maximum(env_max, vals, out=env_max)
            if step % every == 0:
                t_out[j_out], qV_out[j_out], aV_out[j_out] = t1, X[0, :n_V], acc[:n_V]
                lam_out[j_out], br_out[j_out], res_out[j_out] = lam, vals, gmax
                j_out += 1
            clock.tick(step)
        stats = RunStats(solver=self.name, steps=n_steps, dt=h, wall_time=0.0,
                         max_constraint_residual=max_g, max_velocity_residual=max_gd,
                         options={"beta": beta, "gamma": gamma,
                                  "stabilization": opt.stabilization,
                                  "max_projection_correction": max_corr})
        sl = slice(0, j_out)
        return build_result(cm, rec, solver=self.name, t=t_out[sl], q_V=qV_out[sl],
                            a_V=aV_out[sl], lam=lam_out[sl], bridge_vals=br_out[sl],
                            env_min=env_min, env_max=env_max, residual=res_out[sl], stats=stats)


#: steps are ceil(T/h - this): a duration that is an exact multiple of h gives no extra step
_STEP_ROUNDING = 1e-9


def _block_inverse(S: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Inverse of a block-diagonal matrix, block by block (vehicles are decoupled, Eq. 11)."""
    out = np.zeros_like(S)
    for a, b in zip(starts[:-1], starts[1:], strict=True):
        if b > a:
            out[a:b, a:b] = sla.inv(S[a:b, a:b])
    return out


class _Projector:
    """Projection onto g = 0 and g' = 0 through the wheelset coordinates.

    A wheelset's coordinates are fully determined by its contacts (3 DOFs, 3 conditions; a 2D
    wheel: 1 and 1), so the least-norm correction dq = -pinv(W_ws^T) g touches only them.
    ``Q`` (n_V x m) holds these blocks: q_V -= Q g.
    """

    def __init__(self, cm: CoupledModel) -> None:
        self.Q = np.zeros((cm.n_V, cm.n_lambda))
        for a in cm.ws_axles:
            cols = cm.W_V[:, a.lam]
            dofs = np.flatnonzero(np.any(cols != 0.0, axis=1))
            self.Q[np.ix_(dofs, np.arange(a.lam.start, a.lam.stop))] = np.linalg.pinv(cols[dofs].T)


class _Progress:
    def __init__(self, on: bool, total: int) -> None:
        import time

        self.on, self.total, self.time = on, total, time
        self.last = time.perf_counter()

    def tick(self, step: int) -> None:
        if self.on and self.time.perf_counter() - self.last > PROGRESS_INTERVAL:
            self.last = self.time.perf_counter()
            print(f"  step {step}/{self.total} ({100 * step / self.total:.0f}%)", file=sys.stderr)
