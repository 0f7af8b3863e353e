"""The initial state of the condensed run and the projection onto the contact conditions.

* :func:`initial_state`: vehicles in static equilibrium on the rigid curve, bridge undeformed,
  accelerations from the constrained system;
* :func:`constrained_accelerations`: M a - W lambda = h, W^T a + w'' = 0 at one instant (the
  augmented form of Eqs. 20-22), optionally with multipliers prescribed (elastic contact's
  normal forces) or on the modal bridge;
* :class:`_Projector`: the least-norm correction of the wheelset coordinates onto g = 0, g' = 0
  (``stabilization="projection"``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from vbi_exudyn.assembly.coupled import ELEMENT_DOFS, MAX_CONTACTS, CoupledModel

#: [-] unknowns of the augmented system of the initial accelerations up to which it is solved
#: dense (one LAPACK call; scipy's sparse assembly of the blocks alone costs more below this)
DENSE_AUGMENTED_MAX = 600


def initial_state(cm: CoupledModel, *, basis: np.ndarray | None = None):
    """Initial (q, q', q'', lambda): vehicles in static equilibrium on the rigid curve entering
    at rest relative to the track, bridge undeformed; accelerations from the constrained system
    (of the modal bridge of mode shapes ``basis`` (n_B, n), if given: a_B in their span).
    """
    n_V, n_B = cm.n_V, cm.n_B
    q_V, v_V = cm.q_start_V.copy(), np.zeros(n_V)
    q_B, v_B = np.zeros(n_B), np.zeros(n_B)
    if (cm.profiles is not None or cm.hunting is not None) and cm.n_lambda:
        # rails with irregularities: the wheelsets start on them (g = 0, g' = 0), the rest of
        # the vehicle in its smooth-track equilibrium (a small initial transient follows)
        r, rd, _ = cm.excitation_start
        Q = _Projector(cm).Q
        q_V -= Q @ (cm.W_V.T @ q_V - r)
        v_V -= Q @ (cm.W_V.T @ v_V - rd)
    a_V, a_B, lam = constrained_accelerations(cm, 0.0, q_V, v_V, q_B, v_B,
                                              excitation=cm.excitation_start, basis=basis)
    return q_V, v_V, a_V, q_B, v_B, a_B, lam


def constrained_accelerations(cm: CoupledModel, t, q_V, v_V, q_B, v_B, *,
                              excitation: np.ndarray | None = None, prescribed=None,
                              basis: np.ndarray | None = None,
                              extra_force: np.ndarray | None = None,
                              extra_bridge_force: np.ndarray | None = None):
    """Solve M a - W lambda = h, W^T a + w'' = 0 at one instant (the augmented system, dense
    up to ``DENSE_AUGMENTED_MAX`` unknowns, sparse beyond); ``excitation`` (3, m): the rail
    profiles at ``t`` if known (``cm.excitation(t)`` otherwise).  ``prescribed`` (rows,
    values): multipliers given (elastic contact's normal forces), their conditions dropped.
    ``basis`` (n_B, n): the modal bridge's mode shapes -- its equations projected on them (M_m
    = Phi^T M Phi, h_m = Phi^T h_B, rows W_B Phi; dense, n_V + n + m unknowns) and the bridge
    accelerations returned as a_B = Phi a_m.  ``extra_force`` (n_V,), ``extra_bridge_force``
    (n_B,): generalised forces on the vehicles besides F_V and on the bridge besides its loads
    (creep's yaw moments and their reactions on the rail heads)."""
    if excitation is None:
        excitation = cm.excitation(t)
    fe = cm.fe
    idx, rows = cm.bridge_rows(cm.wheelset_positions(t), cm.wheelset_gamma(t))
    m, n_V, n_B = cm.n_lambda, cm.n_V, cm.n_B
    n_b = n_B if basis is None else basis.shape[1]  # bridge unknowns: FE DOFs or modes
    n = n_V + n_b + m
    dense = n <= DENSE_AUGMENTED_MAX or basis is not None
    # bridge rows in contact space as (m x n_B) matrices, dense or sparse
    WB, W1, W2 = (_rows_matrix(rows[:, d], idx, cm.valid, m, n_B, dense=dense) for d in range(3))
    v = cm.arc_rate
    h_V = cm.F_V - cm.C_V @ v_V - cm.K_V @ q_V
    if extra_force is not None:
        h_V = h_V + extra_force
    h_B = cm.bridge_load(t)[:n_B] - fe.C @ v_B - fe.K @ q_B
    if extra_bridge_force is not None:
        h_B = h_B + extra_bridge_force
    c = 2 * v * (W1 @ v_B) + v**2 * (W2 @ q_B) + excitation[2]
    M_B = fe.M
    if basis is not None:  # the modal bridge: its equations projected on the modes
        WB, h_B, M_B = WB @ basis, basis.T @ h_B, basis.T @ (fe.M @ basis)
    rhs = np.concatenate([h_V, h_B, c])
    if dense:
        A = np.zeros((n, n))
        lam = slice(n_V + n_b, n)
        A[:n_V, :n_V], A[:n_V, lam], A[lam, :n_V] = cm.M_V, -cm.W_V, cm.W_V.T
        A[n_V:n_V + n_b, n_V:n_V + n_b] = M_B.toarray() if sp.issparse(M_B) else M_B
        A[n_V:n_V + n_b, lam], A[lam, n_V:n_V + n_b] = WB.T, -WB
        if prescribed is not None:
            a_V, a_b, lam_ = _solve_prescribed(A, rhs, n_V, n_b, *prescribed)
        else:
            sol = np.linalg.solve(A, rhs)
            a_V, a_b, lam_ = sol[:n_V], sol[n_V:n_V + n_b], sol[n_V + n_b:]
        return a_V, (a_b if basis is None else basis @ a_b), lam_
    A = sp.bmat([[sp.csr_matrix(cm.M_V) if n_V else None, None,
                  -sp.csr_matrix(cm.W_V) if m else None],
                 [None, fe.M, WB.T if m else None],
                 [sp.csr_matrix(cm.W_V.T) if m else None, -WB if m else None, None]],
                format="csc") if n_V else fe.M.tocsc()
    if prescribed is not None:
        return _solve_prescribed(A, rhs, n_V, n_B, *prescribed)
    sol = spla.spsolve(A, rhs).reshape(n)
    return sol[:n_V], sol[n_V:n_V + n_B], sol[n_V + n_B:]


def _solve_prescribed(A, rhs, n_V: int, n_B: int, rows: np.ndarray, values: np.ndarray):
    """``constrained_accelerations``'s augmented system with the multipliers ``rows`` given
    (``values`` [N]): their columns moved to the right-hand side, their conditions dropped."""
    n = A.shape[0]
    fixed = n_V + n_B + np.asarray(rows)
    keep = np.setdiff1d(np.arange(n), fixed)
    b = rhs - A[:, fixed] @ values
    sol = np.zeros(n)
    sol[fixed] = values
    if sp.issparse(A):
        A = A.tocsc()
        sol[keep] = spla.spsolve(A[keep][:, keep].tocsc(), b[keep])
    else:
        sol[keep] = np.linalg.solve(A[np.ix_(keep, keep)], b[keep])
    return sol[:n_V], sol[n_V:n_V + n_B], sol[n_V + n_B:]


def _rows_matrix(rows, idx, valid, m, n_B, *, dense: bool = False):
    """(m x n_B) matrix from padded per-wheelset rows (K, 3, ELEMENT_DOFS) over ``idx``
    (K, ELEMENT_DOFS): sparse
    (CSR), or a dense array with ``dense``."""
    K = rows.shape[0]
    if m == 0:
        return np.zeros((0, n_B)) if dense else sp.csr_matrix((0, n_B))
    r = rows.reshape(K * MAX_CONTACTS, ELEMENT_DOFS)[valid]
    cols = np.repeat(idx, MAX_CONTACTS, axis=0)[valid]
    row_of = np.repeat(np.arange(m), cols.shape[1])
    if dense:
        mat = np.zeros((m, n_B + 1))
        np.add.at(mat, (row_of, cols.ravel()), r.ravel())
        return mat[:, :n_B]
    mat = sp.csr_matrix((r.ravel(), (row_of, cols.ravel())), shape=(m, n_B + 1))
    return mat[:, :n_B]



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

