r"""The coupled vehicle-bridge system of the condensation scheme (Eqs. 10-14), assembled once.

Shared by the condensation solver and its literal dense reference (both are the paper's
formulation; the Exudyn formulation builds its own).  It holds

* the bridge FE model (reduced DOFs ``q_B``, sparse M^B, C^B, K^B, Eq. 9);
* the vehicles' trajectory-frame matrices stacked block-diagonally (Eq. 11) and their static
  equilibrium on the rigid track of the curve (the initial state);
* the wheelset contacts (Eq. 14): vehicle-side columns W^V (constant) and, for any time, the
  bridge-side rows W^B, dW^B/ds and d2W^B/ds2 at the moving contact points (Eqs. 15-18);
* prescribed axle loads (moving forces; the lateral force that keeps a 2D vehicle on a curve).

Multipliers are ordered wheelset by wheelset in running order, each wheelset's contacts as in
``contact.gamma_matrix``.  The constraint of one contact is (Eq. A.1)

    g = w_V . q_V - w_B(s(t)) . q_B + r(s) = 0 ,

and its second time derivative (Eq. A.9, s' = v)

    g'' = w_V . q_V'' - w_B . q_B'' - 2 v w_B' . q_B' - v^2 w_B'' . q_B + v^2 r'' = 0 .
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vbi_exudyn.assembly.bridge_fe import build_bridge
from vbi_exudyn.assembly.contact import (
    KIND_3D,
    KIND_LOAD,
    KIND_VERTICAL,
    gamma_3d_tilted,
    gamma_matrix,
    rail_geometry,
)
from vbi_exudyn.assembly.profile_table import ProfileTable
from vbi_exudyn.assembly.rail import ROW_DOFS, RailKinematics
from vbi_exudyn.assembly.vehicle import assemble_vehicle, static_equilibrium
from vbi_exudyn.specs.excitation import (
    ALIGNMENT,
    ELEVATION,
    ELEVATION_CENTRE,
    ELEVATION_LEFT,
    PROFILE_COMPONENTS,
    klingel_wavelength,
)

#: contacts per wheelset kind (Eq. 8: two normal + one tangential for a 3D wheelset)
CONTACTS_PER_KIND = {KIND_3D: 3, KIND_VERTICAL: 1}
#: the largest contact count of a wheelset; rows are padded to it for vectorised evaluation
MAX_CONTACTS = 3
#: reduced DOFs a contact row acts on at most (its segment's, ``assembly.rail.ROW_DOFS``: the
#: element's 12 and the torsion of its two neighbour nodes)
ELEMENT_DOFS = ROW_DOFS


@dataclass(frozen=True)
class Axle:
    """One axle of the train: a constrained wheelset or a prescribed load (moving force)."""

    vehicle: int  #: [-] vehicle index
    offset: float  #: [m] arc offset behind the train's front axle (<= 0)
    kind: str  #: "3d", "vertical" (constrained) or "load" (prescribed only)
    lam: slice  #: [-] slice of this axle's multipliers in the constrained set (empty for loads)
    load: tuple[float, float]  #: [N] prescribed (normal, tangential) force on the rail side
    mass: float = 0.0  #: [kg] the vehicle mass this axle carries (pseudo-static responses)


class CoupledModel:
    """Everything the paper's scheme needs, assembled once per scenario."""

    def __init__(self, scenario) -> None:
        self.scenario = scenario
        self.speed = float(scenario.speed)  # along the track centreline (the train's speed)
        # [m/s] rate of the contacts' DECK arc position: the track centreline runs at radius
        # R_t = R - z_c beside the deck axis, so the deck arc advances at v R / R_t
        self.arc_rate = self.speed * scenario.deck_arc_ratio
        self.fe = build_bridge(scenario.bridge)
        self.cant = scenario.cant_angle
        self.track_radius = scenario.track_radius
        train = scenario.train
        # linearised about the start: the curve equilibrium (spring axes turned by its roll),
        # or for a sudden entry the straight-track equilibrium (no roll, axes not turned)
        turned = scenario.entry != "sudden"
        #: creep (``Scenario.creep``): the wheelsets' yaw is a DOF (31-DOF cars)
        self.creep = getattr(scenario, "creep", None)
        yaw = self.creep is not None
        self.vehicles = [assemble_vehicle(spec, speed=self.speed, radius=self.track_radius,
                                          cant=self.cant, gravity=scenario.gravity, g=scenario.g,
                                          turned_axes=turned, wheelset_yaw=yaw)
                         for spec in train.vehicles]
        self._assemble_vehicles()
        self._assemble_axles(train.front_offsets)
        self._assemble_bridge_maps()
        self.profiles = scenario.profiles
        # which profile component (excitation.PROFILE_COMPONENTS) drives each multiplier: the
        # right and left rail's elevation and the alignment, a planar wheel the centre's
        kinds = []
        for a in self.ws_axles:
            kinds.extend([ELEVATION, ELEVATION_LEFT, ALIGNMENT] if a.kind == KIND_3D
                         else [ELEVATION_CENTRE])
        self.contact_profile = np.array(kinds, dtype=int)
        self.contact_wheelset = np.array([k for k, a in enumerate(self.ws_axles)
                                          for _ in range(a.lam.stop - a.lam.start)], dtype=int)
        self._setup_hunting(scenario.hunting)
        #: (3, m) the excitation at t = 0 (:meth:`excitation`; the start state and its
        #: accelerations read it, and its direct sums of Eq. 25 cost ~1 ms)
        self.excitation_start = self.excitation(0.0)
        self._settle_on_rails()

    def _settle_on_rails(self) -> None:
        """With rail profiles or hunting, start in the static equilibrium on the rails as they
        lie under the wheels at t = 0: [[K, -W], [W^T, 0]] [dq; dlam] = [0; r(0) - W^T q]
        (the rigid-track equilibrium of ``static_equilibrium`` with the contacts displaced by
        the excitation; linear, so one correction of the smooth-track state)."""
        if (self.profiles is None and self.hunting is None) or self.n_lambda == 0:
            return
        r0 = self.excitation_start[0]
        W, m = self.W_V, self.n_lambda
        A = np.block([[self.K_V, -W], [W.T, np.zeros((m, m))]])
        rhs = np.concatenate([np.zeros(self.n_V), r0 - W.T @ self.q_start_V])
        self.q_start_V = self.q_start_V + np.linalg.solve(A, rhs)[:self.n_V]

    def _setup_hunting(self, hunting) -> None:
        """Klingel wavelength (Eq. 28) and a seeded phase per 3D wheelset (Eq. 27)."""
        self.hunting = hunting
        K = len(self.ws_axles)
        self.hunt_on = np.array([a.kind == KIND_3D for a in self.ws_axles], dtype=bool)
        self.hunt_wavelength = np.full(K, np.inf)
        self.hunt_half_gauge = np.full(K, np.nan)
        self.hunt_phase = np.zeros(K)
        if hunting is None or not self.hunt_on.any():
            return
        k = 0
        for veh in self.vehicles:
            for ws in veh.wheelsets:
                if ws.kind == KIND_3D:
                    self.hunt_wavelength[k] = klingel_wavelength(ws.half_gauge, ws.wheel_radius,
                                                                 hunting.conicity)
                    self.hunt_half_gauge[k] = ws.half_gauge
                k += 1
        self.hunt_phase = hunting.phases(K)

    def hunting_motion(self, s: np.ndarray, derivative: int = 0) -> np.ndarray:
        """y_H (Eq. 27) of every wheelset at arc positions ``s`` (..., K) and its arc derivatives."""
        out = np.zeros(np.shape(s))
        if self.hunting is None:
            return out
        on = self.hunt_on
        k = 2 * np.pi / self.hunt_wavelength[on]
        arg = k * s[..., on] + self.hunt_phase[on]
        trig = (np.sin, np.cos, lambda x: -np.sin(x))[derivative]
        out[..., on] = self.hunting.amplitude * k**derivative * trig(arg)
        return out

    def wheelset_gamma(self, t: float | np.ndarray) -> np.ndarray:
        """Gamma (..., K, 3, 3) of every wheelset at time(s) ``t``: constant, or with hunting the
        roll phi_h = y_H mu / l_a added to the cant (Eqs. 18, 29), all wheelsets at once."""
        t = np.asarray(t, dtype=float)
        base = np.broadcast_to(self.ws_gamma, t.shape + self.ws_gamma.shape)
        if self.hunting is None or not self.hunt_on.any():
            return base
        out = base.copy()
        on = self.hunt_on
        y = self.hunting_motion(self.wheelset_positions(t))[..., on]
        phi = self.cant + y * self.hunting.conicity / self.hunt_half_gauge[on]
        track = self.scenario.bridge.track
        out[..., on, :, :] = gamma_3d_tilted(
            centre_offset=track.centre_offset, lower_rail_height=track.h,
            half_gauge=self.hunt_half_gauge[on], cant=phi)
        return out

    # ----------------------------------------------------------- vehicles
    def _assemble_vehicles(self) -> None:
        sizes = [v.n_dof for v in self.vehicles]
        self.vehicle_start = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        self.n_V = int(self.vehicle_start[-1])
        blocks = lambda name: _block_diag([getattr(v, name) for v in self.vehicles], self.n_V)  # noqa: E731
        self.M_V, self.C_V, self.K_V = blocks("M"), blocks("C"), blocks("K")
        self.F_V = (np.concatenate([v.F for v in self.vehicles]) if self.n_V else np.zeros(0))
        names = []
        for i, v in enumerate(self.vehicles):
            names.extend(f"vehicle{i}.{n}" for n in v.dof_names)
        self.vehicle_dofs = tuple(names)
        self.q0_V = np.zeros(self.n_V)  # equilibrium on the rigid curve (long entry spiral)
        self.q_start_V = np.zeros(self.n_V)  # the state the run starts from
        self.lam0_by_vehicle = []
        sudden = self.scenario.entry == "sudden"
        for i, v in enumerate(self.vehicles):
            sl = slice(self.vehicle_start[i], self.vehicle_start[i + 1])
            if v.n_dof:
                q0, lam0 = static_equilibrium(v)
                self.q0_V[sl] = q0
                # sudden entry: the equilibrium on straight, uncanted track (no lateral
                # deformation), the curve's forces switched on at t = 0
                self.q_start_V[sl] = static_equilibrium(assemble_vehicle(
                    v.spec, speed=self.speed, radius=math.inf, cant=0.0,
                    gravity=self.scenario.gravity, g=self.scenario.g,
                    wheelset_yaw=self.creep is not None))[0] if sudden else q0
            else:
                lam0 = np.zeros(0)
            self.lam0_by_vehicle.append(np.asarray(lam0, dtype=float))

    def _assemble_axles(self, front_offsets) -> None:
        sc = self.scenario
        track = sc.bridge.track
        a_c = 0.0 if math.isinf(self.track_radius) else self.speed**2 / self.track_radius
        g_eff = sc.g if sc.gravity else 0.0
        c, s = math.cos(self.cant), math.sin(self.cant)
        centre = gamma_matrix(KIND_LOAD, rail_geometry(
            centre_offset=track.centre_offset, lower_rail_height=track.h, half_gauge=0.0,
            cant=self.cant))
        # rows [normal at the centreline, nothing, lateral at the centreline] of 2D/load axles
        centre3 = np.vstack([centre[0], np.zeros(3), centre[1]])
        axles, gammas, gamma3, wv_cols, lam0 = [], [], [], [], []
        m = 0
        for i, (veh, front) in enumerate(zip(self.vehicles, front_offsets, strict=True)):
            k = 0
            for off, load in veh.point_loads:  # moving-force axle of mass load / g
                mass = load / sc.g
                axles.append(Axle(i, front + off, KIND_LOAD, slice(m, m),
                                  (mass * (g_eff * c + a_c * s), mass * (a_c * c - g_eff * s)),
                                  mass))
                gamma3.append(centre3)
            lateral_share = (veh.total_mass / len(veh.wheelsets)) if veh.wheelsets else 0.0
            for ws in veh.wheelsets:
                n_c = CONTACTS_PER_KIND[ws.kind]
                rails = rail_geometry(centre_offset=track.centre_offset, lower_rail_height=track.h,
                                      half_gauge=ws.half_gauge, cant=self.cant)
                gam = np.zeros((MAX_CONTACTS, 3))
                gam[:n_c] = gamma_matrix(ws.kind, rails)
                col = np.zeros((self.n_V, n_c))
                col[self.vehicle_start[i]:self.vehicle_start[i + 1]] = ws.W
                wv_cols.append(col)
                lam0.append(self.lam0_by_vehicle[i][k:k + n_c])
                k += n_c
                # a 2D vehicle has no lateral DOF: the rail must supply the lateral force that
                # keeps it on the curve, applied as a prescribed load (rigid in the lateral sense)
                lat = 0.0 if ws.kind == KIND_3D else lateral_share * (a_c * c - g_eff * s)
                axles.append(Axle(i, front + ws.offset, ws.kind, slice(m, m + n_c), (0.0, lat),
                                  lateral_share))
                gammas.append(gam)
                gamma3.append(gam if ws.kind == KIND_3D else centre3)
                m += n_c
        # vehicles come front first and wheelsets front to rear: axles are in running order
        self.axles = axles
        self.axle_gamma3 = np.array(gamma3).reshape(-1, 3, 3)
        self.n_lambda = m
        self.W_V = np.hstack(wv_cols) if wv_cols else np.zeros((self.n_V, 0))
        self.lam0 = np.concatenate(lam0) if lam0 else np.zeros(0)
        self.ws_axles = [a for a in axles if a.kind != KIND_LOAD]
        #: (K,) wheelsets that run on the rail's transitions before and after the deck (3D
        #: wheelsets); planar single-contact wheels act on the deck only (``assembly.rail``)
        self.ws_on_rail = np.array([a.kind == KIND_3D for a in self.ws_axles], dtype=bool)
        self.ws_offset = np.array([a.offset for a in self.ws_axles])
        self.ws_gamma = np.array(gammas).reshape(-1, MAX_CONTACTS, 3)
        self.ws_nc = np.array([a.lam.stop - a.lam.start for a in self.ws_axles], dtype=int)
        # position of each (wheelset, contact) pair in the padded (K, 3) layout, in lambda order
        self.valid = np.array([k * MAX_CONTACTS + c for k, a in enumerate(self.ws_axles)
                               for c in range(a.lam.stop - a.lam.start)], dtype=int)
        loaded = [a for a in axles if any(a.load)]
        self.load_offset = np.array([a.offset for a in loaded])
        self.load_values = np.array([a.load for a in loaded]).reshape(-1, 2)
        self.load_gamma = np.broadcast_to(centre, (len(loaded), 2, 3))

    # ------------------------------------------------------------- bridge
    def _assemble_bridge_maps(self) -> None:
        """The rail's row segments (``assembly.rail``): deck elements, the two C1 transitions
        and one dummy segment ``off_segment`` (all zero) for "off the rail's reach"; their maps
        ``elem_P`` (local entries from reduced DOFs) over ``elem_idx``, padded with a dummy
        DOF n_B (always zero)."""
        fe = self.fe
        self.n_B = fe.n_dof
        self.rail = RailKinematics(fe)
        self.elem_P = self.rail.P  # (n_seg + 1, SLOTS, ELEMENT_DOFS)
        self.elem_idx = self.rail.idx  # (n_seg + 1, ELEMENT_DOFS)
        self.off_segment = self.rail.off
        #: [m] start, arc length and local-coordinate length of each segment (dummy: 0, 1, 1)
        self.segment_s0, self.segment_ds = self.rail.s0, self.rail.ds
        self.segment_length = self.rail.length
        self.length = float(fe.bridge.length)

    def locate(self, s: np.ndarray, *, approaches: bool | np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """Row segment (``off_segment`` = off the rail's reach) and local coordinate x [m] of
        arc positions ``s`` (..., K) of the wheelsets; ``approaches`` as in
        :meth:`bridge_rows`."""
        return self.rail.locate(s, approaches=self._approaches(s, approaches))

    def _approaches(self, s, approaches):
        if approaches is not None:
            return approaches
        s = np.asarray(s)
        if s.size == 0:
            return np.zeros(s.shape, dtype=bool)
        if s.shape[-1:] != self.ws_on_rail.shape:
            raise ValueError(f"positions of shape {s.shape} are not per wheelset "
                             f"({len(self.ws_on_rail)}): pass `approaches`")
        return np.broadcast_to(self.ws_on_rail, s.shape)

    def bridge_rows(self, s: np.ndarray, gamma: np.ndarray, *,
                    approaches: bool | np.ndarray | None = None):
        """Reduced-DOF bridge rows of contacts at arc positions ``s``.

        Parameters
        ----------
        s
            (...,) [m] arc positions.
        gamma
            (..., n_c, 3) Gamma rows of each position.
        approaches
            Where the rail's transitions before and after the deck count (bools broadcastable
            to ``s``); None: per wheelset, ``ws_on_rail`` (``s`` then ends in the wheelset
            axis).  False for prescribed loads, which act on the deck only.

        Returns
        -------
        idx : (..., ELEMENT_DOFS) reduced DOF indices (dummy index n_B where padded or off)
        rows : (..., 3, n_c, ELEMENT_DOFS) [w_B, dw_B/ds, d2w_B/ds2] for each contact, over
            ``idx``: Gamma (Eq. 18) on the rail's [v, w, r_x] rows
            (``RailKinematics.contact_rows``, Eq. 17 with the C1 torsion spline)
        """
        s = np.asarray(s, dtype=float)
        return self.rail.contact_rows(s, gamma, approaches=self._approaches(s, approaches))

    # ------------------------------------------------------------- motion
    def wheelset_positions(self, t: float | np.ndarray) -> np.ndarray:
        """(..., K) [m] arc positions of the constrained wheelsets at time(s) ``t``."""
        s_front = self.scenario.front_start + self.arc_rate * np.asarray(t, dtype=float)
        return s_front[..., None] + self.ws_offset

    def excitation(self, t: float | np.ndarray) -> np.ndarray:
        """(3, ..., m) rail-profile displacement at each contact and its 1st and 2nd TIME
        derivatives [m, m/s, m/s^2] (d/dt = v d/ds): the contact condition is
        wheel = rail + profile (Sec. 2.4, Eq. A.1).  The profiles by their direct sums (Eq. 25);
        :meth:`grid_excitation` reads them from a table on the time grid instead."""
        return self._excitation(np.asarray(t, dtype=float), None)

    def excitation_table(self, dt: float, steps: int) -> ProfileTable | None:
        """The profiles and their arc derivatives under every wheelset on the time grid j dt,
        0 <= j <= steps (:class:`~vbi_exudyn.assembly.profile_table.ProfileTable`); None without
        profiles."""
        if self.profiles is None or self.n_lambda == 0:
            return None
        return ProfileTable(self.profiles, start=self.wheelset_positions(0.0), rate=self.arc_rate,
                            dt=dt, steps=steps)

    def grid_excitation(self, table: ProfileTable | None, dt: float, j0: int,
                        j1: int) -> np.ndarray:
        """:meth:`excitation` at t = j dt for steps j0 <= j < j1, the profiles read from
        ``table`` (:meth:`excitation_table` of the same dt) instead of summed afresh; hunting
        (one sine per wheelset) evaluated directly.  Equal to :meth:`excitation` to round-off."""
        t = np.arange(j0, j1) * dt
        return self._excitation(t, None if table is None else table.window(j0, j1))

    def _excitation(self, t: np.ndarray, values: np.ndarray | None) -> np.ndarray:
        """:meth:`excitation` at times ``t``; ``values`` (2, 3, ..., K): the profiles' r, r',
        r'' under each wheelset at ``t`` (a table's), or None to sum them here."""
        out = np.zeros((3,) + t.shape + (self.n_lambda,))
        if (self.profiles is None and self.hunting is None) or self.n_lambda == 0:
            return out
        s_ws = self.wheelset_positions(t)
        s = s_ws[..., self.contact_wheelset]
        if self.hunting is not None:  # Eq. (27): the wheelsets' lateral motion on the rails
            tang = self.contact_profile == ALIGNMENT
            for d in range(3):
                out[d][..., tang] += (self.hunting_motion(s_ws, d)[..., self.contact_wheelset]
                                      [..., tang] * self.arc_rate**d)
        if self.profiles is None:
            return out
        for kind in range(len(PROFILE_COMPONENTS)):
            sel = self.contact_profile == kind
            if sel.any() and self.profiles.is_active(kind):
                r = (self.profiles.component(kind, s[..., sel]) if values is None
                     else values[kind][..., self.contact_wheelset[sel]])
                for d in range(3):
                    out[d][..., sel] += r[d] * self.arc_rate**d
        return out

    def load_positions(self, t: float | np.ndarray) -> np.ndarray:
        """(..., P) [m] arc positions of the prescribed loads."""
        s_front = self.scenario.front_start + self.arc_rate * np.asarray(t, dtype=float)
        return s_front[..., None] + self.load_offset

    def bridge_load(self, t: float) -> np.ndarray:
        """(n_B + 1,) prescribed-load vector on the bridge at ``t`` (last entry the dummy DOF)."""
        f = np.zeros(self.n_B + 1)
        if len(self.load_offset):
            idx, rows = self.bridge_rows(self.load_positions(t), self.load_gamma, approaches=False)
            np.add.at(f, idx, -np.einsum("pcj,pc->pj", rows[:, 0], self.load_values))
        f[-1] = 0.0
        return f


def _block_diag(blocks: list[np.ndarray], n: int) -> np.ndarray:
    out = np.zeros((n, n))
    i = 0
    for b in blocks:
        k = b.shape[0]
        out[i:i + k, i:i + k] = b
        i += k
    return out
