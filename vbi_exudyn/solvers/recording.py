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
#: [-] output positions whose dense rows (positions x 3 x n_B) are built at once: the recorder
#: keeps sparse rows of every deck node, and the dense rows of all of them at once grew with
#: the square of the bridge (245 MB at 64 spans of 20 elements)
RECORDER_CHUNK_POINTS = 64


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
        s_all = np.concatenate([self.points, self.envelope_s])
        step = RECORDER_CHUNK_POINTS
        self.R = sp.vstack([sp.csr_matrix(fe.deck_response_matrix(s_all[i:i + step],
                                                                  BRIDGE_QUANTITIES))
                            for i in range(0, len(s_all), step)], format="csr")
        self.n_q = len(BRIDGE_QUANTITIES)
        self.n_p = len(self.points)
        #: dense rows of the recorded points only (n_p * 3, n_dof): deck accelerations are read
        #: with them from the bridge DOFs' accelerations (the rows are linear and constant in
        #: time, so the second time derivative of a response is the row times q_B'')
        self.R_points = self.R[:self.n_p * self.n_q].toarray()

    def read(self, q_B: np.ndarray) -> np.ndarray:
        """(n_p + n_e) x 3 values [vertical, radial, torsion] at points then envelope nodes."""
        return (self.R @ q_B).reshape(-1, self.n_q)

    def read_points(self, x_B: np.ndarray) -> np.ndarray:
        """(..., n_p, 3) [vertical, radial, torsion] at the recorded points of bridge DOF
        vectors ``x_B`` (..., n_dof) (displacements, or accelerations for deck accelerations)."""
        x_B = np.asarray(x_B)
        flat = x_B.reshape(-1, x_B.shape[-1])
        out = np.asarray(self.R_points @ flat.T).T
        return out.reshape(x_B.shape[:-1] + (self.n_p, self.n_q))


def acceleration_dict(values: np.ndarray) -> dict[str, np.ndarray]:
    """quantity -> (n_t, n_p) from recorded deck accelerations ``values`` (n_t, n_p, 3)."""
    return {q: np.ascontiguousarray(values[..., k]) for k, q in enumerate(BRIDGE_QUANTITIES)}


def pseudo_static(model, recorder: BridgeRecorder, t: np.ndarray) -> dict[str, np.ndarray]:
    """The paper's pseudo-static responses (Sec. 4) at the recorded points, (n_t, n_p) each.

    Vertical: the static response to the vehicles' weight; radial and torsion: to their
    centrifugal force -m v^2/R_t (horizontal, outward); each vehicle's mass split equally over
    its wheelsets (a moving force's axle: its load / g) and applied at the track centreline,
    rail-head height, at the axles' positions at ``t``.  It depends on the scenario only (not on
    a formulation's dynamics), so every formulation normalises by the same numbers; with
    balanced cant the radial pseudo-static response stays the centrifugal one, as in the
    paper.
    """
    from vbi_exudyn.assembly.contact import KIND_3D, gamma_row, rail_geometry
    from vbi_exudyn.assembly.rail import DECK_DEGREE

    fe, sc = model.fe, model.scenario
    R_pts = recorder.R_points
    X = np.atleast_2d(fe.static(R_pts.T).reshape(fe.n_dof, -1))  # (n_B, n_p*3), K symmetric
    X = np.vstack([X, np.zeros((1, X.shape[1]))])  # dummy DOF
    track = sc.bridge.track
    centre = rail_geometry(centre_offset=track.centre_offset, lower_rail_height=track.h,
                           half_gauge=0.0, cant=model.cant).centre
    # rows of a vertical (up) and a horizontal (+Z^t) unit force at the centreline
    gam = np.vstack([gamma_row(centre, (1.0, 0.0)), gamma_row(centre, (0.0, 1.0)),
                     np.zeros(3)])
    a_c = 0.0 if not np.isfinite(model.track_radius) else model.speed**2 / model.track_radius
    g = sc.g if sc.gravity else 0.0
    n_t, n_r = len(t), X.shape[1]
    out = {q: np.zeros((n_t, recorder.n_p)) for q in BRIDGE_QUANTITIES}
    if not len(model.axles) or not n_t:
        return out
    s = sc.front_start + model.arc_rate * t[:, None] + np.array([a.offset for a in model.axles])
    # 3D axles run on the rail's transitions too, planar wheels and loads on the deck only
    on_rail = np.array([a.kind == KIND_3D for a in model.axles])
    e, x = model.locate(s, approaches=np.broadcast_to(on_rail, s.shape))  # (n_t, n_a)
    # each axle's weight and centrifugal force on its rail segment: the segment's [v, w, r_x]
    # rows as polynomials in xi (``RailKinematics.polynomials``) weighed by the rows of a
    # vertical and a horizontal unit force (Eq. 17) and mapped onto the recorded responses
    # once per segment, (p, 2, n_p * 3); an axle stays on a segment for a range of steps, which
    # then costs its powers of xi, scaled by -m g and -m a_c
    rk = model.rail
    poly = rk.polynomials()[:, :, 0]  # values: (n_seg + 1, p, 3, SLOTS)
    on_segment = {}
    total = np.zeros((n_t, 2, n_r))  # [weight, centrifugal] over all axles
    for k, axle in enumerate(model.axles):
        scale = np.array([-axle.mass * g, -axle.mass * a_c])[:, None]
        ek = e[:, k]
        starts = np.flatnonzero(np.r_[True, ek[1:] != ek[:-1]])
        for t0, t1 in zip(starts, np.append(starts[1:], n_t), strict=True):
            seg = int(ek[t0])
            if seg >= model.off_segment:
                continue
            if seg not in on_segment:
                p = DECK_DEGREE + 1 if seg < rk.n_elements else poly.shape[1]
                PX = model.elem_P[seg] @ X[model.elem_idx[seg]]  # (SLOTS, n_p * 3)
                on_segment[seg] = gam[:2] @ poly[seg, :p] @ PX  # (p, 2, n_p * 3)
            Q = on_segment[seg]
            powers = (x[t0:t1, k] / rk.length[seg])[:, None] ** np.arange(Q.shape[0])
            total[t0:t1] += np.tensordot(powers, Q * scale, axes=1)
    for k, q in enumerate(BRIDGE_QUANTITIES):
        out[q] += total[:, 0 if q == "vertical" else 1, k::recorder.n_q]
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
                 env_min, env_max, residual, stats: RunStats,
                 bridge_acc: np.ndarray | None = None,
                 contact_state: np.ndarray | None = None,
                 static_lam: np.ndarray | None = None,
                 wheel_lateral: np.ndarray | None = None) -> Result:
    """Assemble a :class:`Result` from recorded histories of the paper's formulation.

    ``bridge_acc`` (n_t, n_p, 3): deck accelerations at the recorded points
    (:meth:`BridgeRecorder.read_points` of the bridge DOFs' accelerations); ``contact_state``
    (n_t, n_w, 2) bool: elastic contact's (rigid contact's is derived by Result); ``static_lam``
    (m,) [N]: the static multipliers (default the rigid ones, ``model.lam0``);
    ``wheel_lateral`` (n_t, n_w, 2) [N]: each wheel's lateral force (creep), None without."""
    n_p = recorder.n_p
    bridge = {q: bridge_vals[:, :n_p, k] for k, q in enumerate(BRIDGE_QUANTITIES)}
    emin = {q: env_min[n_p:, k] for k, q in enumerate(BRIDGE_QUANTITIES)}
    emax = {q: env_max[n_p:, k] for k, q in enumerate(BRIDGE_QUANTITIES)}
    forces = contact_table(model, lam)
    static = contact_table(model, model.lam0 if static_lam is None else static_lam)
    carbody = np.full((len(t), len(model.vehicles), 2), np.nan)
    for i, (iy, iz) in enumerate(carbody_indices(model)):
        if iy is not None:
            carbody[:, i, 0] = a_V[:, iy]
        if iz is not None:
            carbody[:, i, 1] = a_V[:, iz]
    return Result(
        scenario=model.scenario, t=t, bridge_points=recorder.points, bridge=bridge,
        envelope_s=recorder.envelope_s, envelope_min=emin, envelope_max=emax,
        pseudo_static=pseudo_static(model, recorder, t),
        vehicle_dofs=model.vehicle_dofs, vehicle_equilibrium=model.q0_V.copy(),
        vehicle_displacement=q_V - model.q0_V, vehicle_acceleration=a_V,
        carbody_acceleration=carbody,
        axle_vehicle=np.array([a.vehicle for a in model.axles]),
        axle_offset=np.array([a.offset for a in model.axles]),
        contact_forces=forces, static_contact_forces=static, stats=stats,
        constraint_residual=residual,
        bridge_frequencies=model.fe.eigen(FREQUENCIES_REPORTED).frequencies_hz,
        axle_mass=np.array([a.mass for a in model.axles]),
        bridge_acceleration={} if bridge_acc is None else acceleration_dict(bridge_acc),
        **({} if contact_state is None else {"contact_state": contact_state}),
        **({} if wheel_lateral is None else {"wheel_lateral_forces": wheel_lateral}))
