"""Recording bridge responses during a run and turning histories into a :class:`Result`.

Shared by every formulation: the output rows come from the (shared, separately validated) FE
model, and the pseudo-static responses are the FE bridge's static response to each
formulation's own static wheel forces.  No dynamics lives here.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from vbi_exudyn.results import BRIDGE_QUANTITIES, Result, RunStats

#: [-] bridge natural frequencies stored with every result (speed parameter, reports)
FREQUENCIES_REPORTED = 6


def default_points(bridge) -> tuple[float, ...]:
    """[m] arc positions of every midspan."""
    s = np.asarray(bridge.support_s + (bridge.length,)) if len(bridge.support_s) == len(
        bridge.spans) else np.asarray(bridge.support_s)
    return tuple(0.5 * (s[:-1] + s[1:]))


class BridgeRecorder:
    """Sparse rows that read bridge points and envelopes from the reduced bridge DOFs."""

    def __init__(self, fe, points: tuple[float, ...]) -> None:
        self.points = np.asarray(points, dtype=float)
        self.envelope_s = np.asarray(fe.node_s, dtype=float)
        rows = []
        for s in list(self.points) + list(self.envelope_s):
            for q in BRIDGE_QUANTITIES:
                idx, row = fe.deck_response_rows(float(s), q)
                r = np.zeros(fe.n_dof)
                np.add.at(r, idx, row)
                rows.append(r)
        self.R = sp.csr_matrix(np.array(rows).reshape(-1, fe.n_dof))
        self.n_q = len(BRIDGE_QUANTITIES)
        self.n_p = len(self.points)

    def read(self, q_B: np.ndarray) -> np.ndarray:
        """(n_p + n_e) x 3 values [vertical, radial, torsion] at points then envelope nodes."""
        return (self.R @ q_B).reshape(-1, self.n_q)


def pseudo_static(model, recorder: BridgeRecorder, t: np.ndarray,
                  static_forces: np.ndarray) -> dict[str, np.ndarray]:
    """Static bridge response to the vehicles' static contact forces at their positions at ``t``.

    Vertical uses the static normal forces, radial and torsion the static tangential forces (the
    paper's Sec. 4: weight for the vertical, centrifugal force for the radial direction).

    Parameters
    ----------
    model
        The :class:`~vbi_exudyn.solvers.coupled.CoupledModel` (rows and the FE model).
    static_forces
        (n_w, 3) [N] static [normal right, normal left, tangential] of every axle.
    """
    fe = model.fe
    # influence vectors: x_p = K^-1 r_p^T for every recorded point row (K symmetric)
    R_pts = recorder.R[: recorder.n_p * recorder.n_q].toarray()
    X = np.atleast_2d(fe.static(R_pts.T).reshape(fe.n_dof, -1))  # (n_B, n_p*3)
    X = np.vstack([X, np.zeros((1, X.shape[1]))])  # dummy DOF
    out = {q: np.zeros((len(t), recorder.n_p)) for q in BRIDGE_QUANTITIES}
    s_front = model.scenario.front_start + model.arc_rate * t
    for w, axle in enumerate(model.axles):
        f = static_forces[w].copy()
        if axle.kind != "3d":  # 2D/load axles: the whole normal force at the centreline row
            f = np.array([f[0] + f[1], 0.0, f[2]])
        idx, rows = model.bridge_rows(s_front + axle.offset,
                                      np.broadcast_to(model.axle_gamma3[w], (len(t), 3, 3)))
        # force on the bridge is -w_B lambda: response = -(w_B . x_p) lambda
        infl = np.einsum("tcj,tjk->tck", rows[:, 0], X[idx])  # (n_t, 3, n_p*3)
        vert = -(infl[:, 0, :] * f[0] + infl[:, 1, :] * f[1])
        lat = -infl[:, 2, :] * f[2]
        for k, q in enumerate(BRIDGE_QUANTITIES):
            out[q] += (vert if q == "vertical" else lat)[:, k::recorder.n_q]
    return out


def contact_table(model, lam: np.ndarray) -> np.ndarray:
    """(..., n_w, 3) [N] per-axle [normal right, normal left, tangential] from multipliers.

    Prescribed loads (moving forces, 2D vehicles' lateral force) are filled in too.
    """
    lam = np.asarray(lam)
    out = np.zeros(lam.shape[:-1] + (len(model.axles), 3))
    for w, a in enumerate(model.axles):
        n = a.lam.stop - a.lam.start
        if n == 3:
            out[..., w, :] = lam[..., a.lam]
        else:
            normal = lam[..., a.lam.start] if n == 1 else a.load[0]
            out[..., w, 0] = out[..., w, 1] = 0.5 * normal
            out[..., w, 2] = a.load[1]
    return out


def carbody_indices(model) -> list[tuple[int | None, int | None]]:
    """Global vehicle-DOF indices of each vehicle's body vertical and lateral coordinates."""
    out = []
    for i, v in enumerate(model.vehicles):
        names = list(v.dof_names)
        start = model.vehicle_start[i]
        body = names[0].split(".")[0] if names else None
        iy = start + names.index(f"{body}.y") if body and f"{body}.y" in names else None
        iz = start + names.index(f"{body}.z") if body and f"{body}.z" in names else None
        out.append((iy, iz))
    return out


def build_result(model, recorder: BridgeRecorder, *, solver: str, t, q_V, a_V, lam, bridge_vals,
                 env_min, env_max, residual, stats: RunStats) -> Result:
    """Assemble a :class:`Result` from recorded histories of the paper's formulation."""
    n_p = recorder.n_p
    bridge = {q: bridge_vals[:, :n_p, k] for k, q in enumerate(BRIDGE_QUANTITIES)}
    emin = {q: env_min[n_p:, k] for k, q in enumerate(BRIDGE_QUANTITIES)}
    emax = {q: env_max[n_p:, k] for k, q in enumerate(BRIDGE_QUANTITIES)}
    forces = contact_table(model, lam)
    static = contact_table(model, model.lam0)
    carbody = np.full((len(t), len(model.vehicles), 2), np.nan)
    for i, (iy, iz) in enumerate(carbody_indices(model)):
        if iy is not None:
            carbody[:, i, 0] = a_V[:, iy]
        if iz is not None:
            carbody[:, i, 1] = a_V[:, iz]
    return Result(
        scenario=model.scenario, t=t, bridge_points=recorder.points, bridge=bridge,
        envelope_s=recorder.envelope_s, envelope_min=emin, envelope_max=emax,
        pseudo_static=pseudo_static(model, recorder, t, static),
        vehicle_dofs=model.vehicle_dofs, vehicle_equilibrium=model.q0_V.copy(),
        vehicle_displacement=q_V - model.q0_V, vehicle_acceleration=a_V,
        carbody_acceleration=carbody,
        axle_vehicle=np.array([a.vehicle for a in model.axles]),
        axle_offset=np.array([a.offset for a in model.axles]),
        contact_forces=forces, static_contact_forces=static, stats=stats,
        constraint_residual=residual,
        bridge_frequencies=model.fe.eigen(FREQUENCIES_REPORTED).frequencies_hz)
