r"""Moving loads on the linear bridge without time stepping: exact modal recurrences.

A train of constant axle loads (``MovingForce`` vehicles) on the linear bridge has no state of
its own: the bridge's response is the sum of its modal responses to a load history that is
known before the run.  This module computes that history for every axle and step at once and
integrates each mode by the exact discrete-time solution of a damped oscillator under a
piecewise-linear force; no finite-element system is solved per step (docs/en1991_check.md).

1. **Modal loads.**  An axle of mass m_p = P_p / g at deck arc s_p(t) = s_0 + v_s t + o_p
   loads the deck through the same rail rows as the step-by-step solvers (``assembly.rail``:
   Hermite v, w and the C1 torsion spline, cubic in xi = x / L_e on each element, Eq. 17 and
   the Gamma rows of Eq. 18 at the track centreline).  Per element e the rows times any basis B
   are tabulated once as cubic coefficients G[e, r] (``_DeckTables``); the loads of all axles
   and steps are then one sparse matrix A (steps x (element, power)) with entries m_p xi^r, and
   A @ G gives at once the modal forces f = Phi^T F (one column per mode) and the quasi-static
   responses R K^-1 F at the recorded points.  For a sweep of speeds (``solvers.train_sweep``) A @ G is
   tabulated once per train on an arc grid of the front axle and every speed reads every
   stride-th row.
2. **Exact recurrence** (Nigam & Jennings 1969, Bull. Seism. Soc. Am. 59(2) 909-922; Chopra,
   *Dynamics of Structures*, Sec. 5.2, "interpolation of excitation"): mode m,
   q'' + d_m q' + w_m^2 q = f_m(t), with f linear between the steps t_k, t_{k+1} = t_k + h, has
   x_{k+1} = E x_k + G0 f_k + G1 f_{k+1} (x = [q, q']) with E = exp(A h) and G0, G1 the
   integrals of the exponential against the two hat functions -- exact, whatever w h.  They are
   closed forms of the 2 x 2 system (``exact_recurrence``: E from the modal eigenvalues, G0 and G1
   by A^-1 from the step and ramp responses; equal to the matrix exponential of Van Loan's
   augmented system, Van Loan 1978, IEEE TAC 23(3), to round-off, tested), elementwise over
   the modes: no BLAS call, whose threads made the exponential of 134 small matrices 10-100
   times slower on a busy host.  The recurrence is an IIR filter of the force
   samples (``scipy.signal.lfilter``, one call per mode, no Python loop over steps).  The only
   approximation is the linear interpolation of f between samples: |f - f_lin| <= h^2 / 8
   max|f''| with f'' = v^2 d^2(phi_m row)/ds^2 P (docs/en1991_check.md bounds its effect).
3. **Static correction of the displacements** (the mode-acceleration method; Craig & Kurdila,
   *Fundamentals of Structural Dynamics*, Sec. 14.3): the displacement at a recorded point is
   R K^-1 F(t) + R Phi (q - W^-2 f): the modes above the basis respond quasi-statically and
   are kept exactly, so the displacements, the torsion and the pseudo-static responses of the
   dynamic factor converge with the FE's own static solution.
4. **... and of the accelerations**: R Phi q'' (q'' = f - d q' - w^2 q, the equation of motion
   at the samples) plus the second time derivative of the left-out modes' quasi-static
   response, R (K^-1 - Phi W^-2 Phi^T) F''(t), F'' from the same tables (the sampling's A'').
   It is a low-frequency signal the EN filter passes: without it the filtered deck
   acceleration moved with the basis by up to 0.9 %.
5. **The basis**: every FE mode below ``BASIS_FACTOR`` x the EN 1990 A2.4.4.2.1(4)P cut-off
   max(30 Hz, 1.5 f1, f3) (``basis_cutoff``), or the user's ``modes`` / ``modal_cutoff_hz``.
   The EN deck acceleration is low-passed at that cut-off (``post.eurocode``); modes well above
   it carry no counted acceleration and enter through the corrections.

:class:`MovingLoadSolver` (registered as "moving_load") fills the package's one
:class:`~vbi_exudyn.results.Result` with the condensation solver's fields, shapes and signs;
``api.solve`` chooses it for trains of moving forces unless another solver is named
(``choose_solver``).  :class:`MovingLoadModel` is the engine, built once per bridge and reused
for every train and speed of a check (``vbi_exudyn.en1991``).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.signal import lfilter

from vbi_exudyn.assembly.bridge_fe import build_bridge, node_arc_positions
from vbi_exudyn.assembly.bridge_matrices import modal_mode_count
from vbi_exudyn.assembly.contact import KIND_LOAD, gamma_matrix, gamma_row, rail_geometry
from vbi_exudyn.assembly.rail import DECK_DEGREE, RailKinematics
from vbi_exudyn.results import BRIDGE_QUANTITIES, Result, RunStats
from vbi_exudyn.solvers.base import (
    DEFAULT_MODAL_CUTOFF_HZ,
    LoopTime,
    Solver,
    TimeGrid,
    register_solver,
)
from vbi_exudyn.solvers.recording import FREQUENCIES_REPORTED, default_points

#: [-] the basis reaches this multiple of the EN 1990 A2.4.4.2.1(4)P cut-off f_max: the EN
#: filter (post.eurocode: 8th-order Butterworth forward and back, gain 0.99 at f_max) passes
#: 1 / (1 + (f / f_c)^16) of a mode at f, f_c = 1.33 f_max: 1.4e-3 at 2 f_max, 1.5e-5 at 3,
#: and the modes above respond quasi-statically, kept by the static corrections (items 3, 4).
#: Measured against the FE (docs/en1991_check.md): HSLM-A1..A10 at their peaks on the Table 1
#: span, 1 / 1.5 / 2 / 3 f_max: twist within 5.5e-3 / 4.2e-3 / 2.1e-3 / 2.1e-3; HSLM-A1 at
#: 360 km/h on eight 32 m spans (dense spectrum, modes just above 2 f_max still dynamic):
#: deck acceleration +5.1e-3 at 2 f_max, +1.6e-3 at 3
BASIS_FACTOR = 3.0
#: [-] powers of xi of a deck element's load rows (cubic: ``assembly.rail.DECK_DEGREE``)
POWERS = DECK_DEGREE + 1
#: [-] off-diagonal of Phi^T C Phi relative to its diagonal above which the modal damping is
#: refused as not classical: Rayleigh damping (pier springs in K) gives round-off, 3e-14
CLASSICAL_DAMPING_TOLERANCE = 1e-8
#: [-] a modal force at t_0 below this fraction of its largest value is round-off (a load on a
#: support, where the modes vanish): no start term (``modal_response``)
START_ROUND_OFF = 1e-12
#: [-] an axle's window of steps on the deck is found from s / (v_s h), widened by this many
#: steps against round-off (the exact test s in [0, L] then selects)
WINDOW_SLACK = 1e-9
#: [-] steps up to which the rows are sorted as 16-bit keys (numpy's radix sort)
RADIX_SORT_MAX = np.iinfo(np.uint16).max
#: name of the formulation in the registry and in RunStats
NAME = "moving_load"
#: the package's step-by-step formulation that ``choose_solver`` falls back to
STEP_BY_STEP = "condensation"


# ----------------------------------------------------------------------------- the recurrence
@dataclass(frozen=True)
class Recurrence:
    """Exact one-step maps of n damped modes under a piecewise-linear force (module docstring,
    item 2): x_{k+1} = E x_k + G0 f_k + G1 f_{k+1}, x = [q, q'] per mode.

    Attributes
    ----------
    E : (n, 2, 2) [-, s, 1/s] exp(A h), A = [[0, 1], [-w^2, -d]]
    G0, G1 : (n, 2) [s^2, s] responses to the hat functions of f_k and f_{k+1}
    omega2 : (n,) [1/s^2] w^2; damping : (n,) [1/s] d = 2 zeta w
    h : [s] the step
    """

    E: np.ndarray
    G0: np.ndarray
    G1: np.ndarray
    omega2: np.ndarray
    damping: np.ndarray
    h: float


def exact_recurrence(omega: np.ndarray, damping: np.ndarray, h: float) -> Recurrence:
    """The exact recurrence of modes ``omega`` [rad/s] with damping ``damping`` = 2 zeta w
    [1/s] over steps of ``h`` [s] (Nigam & Jennings 1969), in closed form per mode.

    With A = [[0, 1], [-w^2, -d]], a = d / 2 and w_d = sqrt(w^2 - a^2) (imaginary when the
    mode is overdamped):

        E = exp(A h) = e^(-a h) [C I + S (A + a I)],  C = cos(w_d h),  S = sin(w_d h) / w_d,
        Gf = A^-1 (E - I) b,        the response to a force held at 1 over the step,
        Gs = A^-1 (Gf - h b),       the response to the ramp f = t over the step,

    b = [0, 1], A^-1 = [[-d, -1], [w^2, 0]] / w^2; G0 = Gf - Gs / h, G1 = Gs / h.  E - I is
    formed from expm1 and C - 1 = -2 sin^2(w_d h / 2) so that a slow mode keeps its digits."""
    w2 = np.asarray(omega, dtype=float) ** 2
    d = np.asarray(damping, dtype=float)
    if not h > 0.0:
        raise ValueError(f"`h` = {h!r}: give a positive step [s]")
    a = 0.5 * d
    wd = np.sqrt((w2 - a * a).astype(complex))
    x = wd * h
    c = np.cos(x).real
    c_minus_1 = (-2.0 * np.sin(0.5 * x) ** 2).real
    safe = np.where(wd == 0.0, 1.0, wd)
    s_over = np.where(wd == 0.0, h, np.sin(x) / safe).real  # sin(w_d h) / w_d -> h
    decay = np.exp(-a * h)
    decay_m1 = np.expm1(-a * h)
    e12 = decay * s_over
    E = np.empty((w2.size, 2, 2))
    E[:, 0, 0] = decay * (c + a * s_over)
    E[:, 0, 1] = e12
    E[:, 1, 0] = -w2 * e12
    E[:, 1, 1] = decay * (c - a * s_over)
    e22_minus_1 = decay_m1 * c + c_minus_1 - decay * a * s_over
    gf_q = (-d * e12 - e22_minus_1) / w2
    gf_v = e12
    gs_q = (-d * gf_q - (gf_v - h)) / w2
    gs_v = gf_q
    Gf = np.column_stack([gf_q, gf_v])
    Gs = np.column_stack([gs_q, gs_v])
    return Recurrence(E=E, G0=Gf - Gs / h, G1=Gs / h, omega2=w2, damping=d, h=float(h))


def transfer_functions(rec: Recurrence) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(b_q, b_a, a) (n, 3) each: the recurrence of ``rec`` as filters of the force samples,
    q(z) = B_q(z) / A(z) F(z) and q''(z) = B_a(z) / A(z) F(z) in powers of z^-1.

    With x_{k+1} = E x_k + G0 f_k + G1 f_{k+1}: X(z) = (zI - E)^-1 (G0 + z G1) F(z) (up to the
    start term of ``modal_response``); (zI - E)^-1 = adj / (z^2 - tr E z + det E), so
    B_q = [G1_q, G0_q - E22 G1_q + E12 G1_v, -E22 G0_q + E12 G0_v] and
    B_v = [G1_v, E21 G1_q + G0_v - E11 G1_v, E21 G0_q - E11 G0_v]; q'' = f - d q' - w^2 q gives
    B_a = A - d B_v - w^2 B_q (the equation of motion at the samples)."""
    E, G0, G1 = rec.E, rec.G0, rec.G1
    e11, e12, e21, e22 = E[:, 0, 0], E[:, 0, 1], E[:, 1, 0], E[:, 1, 1]
    a = np.column_stack([np.ones_like(e11), -(e11 + e22), e11 * e22 - e12 * e21])
    b_q = np.column_stack([G1[:, 0], G0[:, 0] - e22 * G1[:, 0] + e12 * G1[:, 1],
                           -e22 * G0[:, 0] + e12 * G0[:, 1]])
    b_v = np.column_stack([G1[:, 1], e21 * G1[:, 0] + G0[:, 1] - e11 * G1[:, 1],
                           e21 * G0[:, 0] - e11 * G0[:, 1]])
    b_a = a - rec.damping[:, None] * b_v - rec.omega2[:, None] * b_q
    return b_q, b_a, a


def modal_response(rec: Recurrence, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(q, q'') (n_t, n) of the modes of ``rec`` at rest at t_0 under forces ``f`` (n_t, n)
    sampled at t_k = k h and linear between the samples [per mass-normalised mode]
    (:func:`modal_filters` of every mode)."""
    f = np.asarray(f, dtype=float)
    q, acc = modal_filters(rec, np.ascontiguousarray(f.T))
    return q.T, acc.T


def modal_filters(rec: Recurrence, fT: np.ndarray, *, q_rows: slice = slice(None),
                  acc_rows: slice = slice(None), dynamic: bool = False
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(q (n_q, n_t), q'' (n_acc, n_t)) of the modes ``q_rows`` and ``acc_rows`` (slices of
    the modes of ``rec``) at rest at t_0 under forces ``fT`` (n, n_t), one row per mode, sampled
    at t_k = k h and linear between the samples: each output only where it is read, the modes
    in neither not filtered.  ``dynamic``: q - f / w^2 instead of q (the dynamic part of the
    static correction, item 3).

    The recurrence as two filters per mode (:func:`transfer_functions`, no loop over steps):
    the common denominator once per mode (w = F / A, one ``lfilter``), the numerators as
    three-tap sums over the modes at once, q = B_q w, q'' = B_a w, and f / w^2 = A w / w^2
    (w is F / A from rest: f = A w exactly), so q - f / w^2 = (B_q - A / w^2) w.  The
    z-transform of u_k = G0 f_k + G1 f_{k+1} is (G0 + z G1) F(z) - z G1 f_0: a force already
    non-zero at t_0 (a load put on the deck at rest) subtracts the free response E^k G1 f_0,
    filtered from an impulse."""
    n, n_t = fT.shape
    modes = np.arange(n)
    q_idx, a_idx = modes[q_rows], modes[acc_rows]
    b_q, b_a, a = transfer_functions(rec)
    if dynamic:
        b_q = b_q - a / rec.omega2[:, None]
    used = np.union1d(q_idx, a_idx)
    w = np.empty((n, n_t))
    for m in used:
        w[m] = lfilter([1.0], a[m], fT[m])
    q, acc = _taps(b_q[q_rows], w[q_rows]), _taps(b_a[acc_rows], w[acc_rows])
    nonzero = used[fT[used, 0] != 0.0]
    peak = np.abs(fT[nonzero]).max(axis=1, initial=0.0)
    start = nonzero[np.abs(fT[nonzero, 0]) > START_ROUND_OFF * peak]
    if len(start):  # minus E^k G1 f_0: [q, q'] of the free response, q'' = -d q' - w^2 q
        E, G1 = rec.E[start], rec.G1[start]
        impulse = np.zeros(n_t)
        impulse[0] = 1.0
        b_x = np.column_stack([G1[:, 0], -E[:, 1, 1] * G1[:, 0] + E[:, 0, 1] * G1[:, 1],
                               np.zeros(len(start))])
        b_y = np.column_stack([G1[:, 1], E[:, 1, 0] * G1[:, 0] - E[:, 0, 0] * G1[:, 1],
                               np.zeros(len(start))])
        at_q = {int(m): i for i, m in enumerate(q_idx)}
        at_a = {int(m): i for i, m in enumerate(a_idx)}
        for i, m in enumerate(start):
            dq = lfilter(b_x[i], a[m], impulse) * fT[m, 0]
            if m in at_q:
                q[at_q[m]] -= dq
            if m in at_a:
                dv = lfilter(b_y[i], a[m], impulse) * fT[m, 0]
                acc[at_a[m]] += rec.damping[m] * dv + rec.omega2[m] * dq
    return q, acc


def _taps(b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(n, n_t) the three-tap numerators ``b`` (n, 3) applied to w (n, n_t):
    b_0 w_k + b_1 w_{k-1} + b_2 w_{k-2}."""
    out = b[:, :1] * w
    for lag in (1, 2):
        out[:, lag:] += b[:, lag:lag + 1] * w[:, :-lag]
    return out


# ----------------------------------------------------------------------------- the engine
def basis_cutoff(bridge) -> float:
    """[Hz] the default basis of the moving-load path: BASIS_FACTOR x max(30 Hz, 1.5 f1, f3)
    (EN 1990 A2.4.4.2.1(4)P, f1 and f3 the vertical bending modes, ``post.eurocode``)."""
    from vbi_exudyn.post.eurocode import vertical_modes

    return BASIS_FACTOR * vertical_modes(bridge).cutoff_hz


@dataclass(frozen=True)
class Outputs:
    """What a crossing recovers: deck responses as (arc position [m], quantity) pairs, the
    quantity one of ``results.BRIDGE_QUANTITIES``.

    ``displacement``: the response [m, rad] (static correction, item 3); ``acceleration``: its
    second time derivative; ``pseudo_static``: the paper's pseudo-static response (vertical to
    the weight, radial and torsion to the centrifugal force, ``solvers.recording``)."""

    displacement: tuple[tuple[float, str], ...] = ()
    acceleration: tuple[tuple[float, str], ...] = ()
    pseudo_static: tuple[tuple[float, str], ...] = ()

    @classmethod
    def every_quantity(cls, points, envelope=()) -> Outputs:
        """All three quantities of all three kinds at ``points``, displacements alone at
        ``envelope`` (a Result's histories and envelopes)."""
        at = tuple((float(s), q) for s in points for q in BRIDGE_QUANTITIES)
        env = tuple((float(s), q) for s in envelope for q in BRIDGE_QUANTITIES)
        return cls(displacement=at + env, acceleration=at, pseudo_static=at)


@dataclass(frozen=True)
class Histories:
    """One crossing on its time grid t (n_t,) [s]: ``displacement`` (n_t, n_d),
    ``acceleration`` (n_t, n_a), ``pseudo_static`` (n_t, n_s) in the order of the
    :class:`Outputs` pairs [m, rad, m/s^2, rad/s^2]; ``modal_force`` (n_t, n_modes)."""

    t: np.ndarray
    displacement: np.ndarray
    acceleration: np.ndarray
    pseudo_static: np.ndarray
    modal_force: np.ndarray


def _rows(fe, pairs) -> np.ndarray:
    """(len(pairs), n_dof) response rows of (s, quantity) pairs (``deck_response_matrix``)."""
    out = np.zeros((len(pairs), fe.n_dof))
    for q in BRIDGE_QUANTITIES:
        sel = [i for i, (_, qi) in enumerate(pairs) if qi == q]
        if sel:
            out[sel] = fe.deck_response_matrix(np.array([pairs[i][0] for i in sel]), (q,))
    return out


class MovingLoadModel:
    """The bridge's modes, recurrences and load tables, built once, read by every crossing.

    Parameters
    ----------
    bridge
        The Bridge spec.
    outputs
        The :class:`Outputs` every crossing recovers.
    modes, cutoff_hz
        The basis: ``modes`` lowest FE modes, else every mode below ``cutoff_hz`` [Hz], else
        (both None) below :func:`basis_cutoff`.
    """

    def __init__(self, bridge, outputs: Outputs, *, modes: int | None = None,
                 cutoff_hz: float | None = None) -> None:
        self.bridge = bridge
        self.fe = fe = build_bridge(bridge)
        self.outputs = outputs
        if modes is None:
            self.cutoff_hz = float(basis_cutoff(bridge) if cutoff_hz is None else cutoff_hz)
            modes = modal_mode_count(fe, modes=None, cutoff_hz=self.cutoff_hz)
        elif not 0 < int(modes) <= fe.n_dof:
            raise ValueError(f"`options.modes` = {modes!r}: must lie in [1, {fe.n_dof}] (the FE "
                             f"bridge's free DOFs)")
        else:
            self.cutoff_hz = float("nan")
        eig = fe.eigen(int(modes))
        phi = np.asarray(eig.shapes)
        D = phi.T @ (fe.C @ phi)
        diag = np.diag(D).copy()
        off = np.abs(D - np.diag(diag)).max(initial=0.0)
        if off > CLASSICAL_DAMPING_TOLERANCE * np.abs(diag).max():
            raise ValueError(f"`bridge.damping`: Phi^T C Phi is not diagonal (off-diagonal "
                             f"{off:.3g} of {np.abs(diag).max():.3g}); the moving-load path needs "
                             "classical damping; use solver='condensation'")
        self.n_modes = n_m = phi.shape[1]
        self.omega = np.asarray(eig.omega)
        self.frequencies_hz = np.asarray(eig.frequencies_hz)
        self.damping = diag  # 2 zeta w [1/s]
        R_d, R_a = _rows(fe, outputs.displacement), _rows(fe, outputs.acceleration)
        R_s = _rows(fe, outputs.pseudo_static)
        self.R_d_phi, self.R_a_phi = R_d @ phi, R_a @ phi  # (n_d, n_m), (n_a, n_m)
        static = np.vstack([R_d, R_a, R_s])
        X = np.atleast_2d(fe.static(static.T).reshape(fe.n_dof, -1))  # K^-1 R^T (K symmetric)
        # basis columns: the modes, the static responses of every displacement, acceleration
        # and pseudo-static row; the loads' products with it give the modal forces and the
        # static parts of the corrections (items 3, 4) at once
        basis = np.vstack([np.hstack([phi, X]), np.zeros((1, n_m + X.shape[1]))])
        self.rail = RailKinematics(fe)
        self.tables = _DeckTables(self.rail, basis)
        n_d, n_a = len(outputs.displacement), len(outputs.acceleration)
        self._acc = np.r_[np.arange(n_m), n_m + n_d + np.arange(n_a)]
        kinds = np.array([q for _, q in outputs.pseudo_static], dtype=object)
        self._ps_vertical = n_m + n_d + n_a + np.flatnonzero(kinds == "vertical")
        self._ps_horizontal = n_m + n_d + n_a + np.flatnonzero(kinds != "vertical")
        self._ps_order = np.argsort(np.r_[np.flatnonzero(kinds == "vertical"),
                                          np.flatnonzero(kinds != "vertical")])
        self._recurrences: dict[float, Recurrence] = {}

    def recurrence(self, h: float) -> Recurrence:
        """The exact recurrence of the basis over steps ``h`` [s] (kept per step)."""
        key = float(h)
        if key not in self._recurrences:
            self._recurrences[key] = exact_recurrence(self.omega, self.damping, key)
        return self._recurrences[key]

    def crossing(self, *, axle_mass: np.ndarray, axle_offset: np.ndarray, speed: float,
                 arc_rate: float, front_start: float, cant: float, track_radius: float,
                 g_load: float, g_static: float, h: float, steps: int) -> Histories:
        """One crossing at constant speed, at t_k = k h, k = 0..steps.

        Parameters
        ----------
        axle_mass : (n_a,) [kg] P / g of each axle; axle_offset : (n_a,) [m] behind the front
        speed : [m/s] along the track; arc_rate : [m/s] of the deck arc (speed R / R_t)
        front_start : [m] deck arc of the front axle at t = 0
        cant : [rad] track cant; track_radius : [m] (inf: straight)
        g_load, g_static : [m/s^2] the gravity of the loads and of the pseudo-static weight
            (0 without gravity)
        """
        t = np.arange(steps + 1) * h
        track = self.bridge.track
        a_c = 0.0 if not math.isfinite(track_radius) else speed**2 / track_radius
        c, s = math.cos(cant), math.sin(cant)
        rails = rail_geometry(centre_offset=track.centre_offset, lower_rail_height=track.h,
                              half_gauge=0.0, cant=cant)
        gam = gamma_matrix(KIND_LOAD, rails)  # (normal, tangential) rows at the centreline
        # a load axle's rail force per unit mass (assembly.coupled, prescribed loads), on the
        # bridge with the contact rows' sign: F = -rows^T load
        load_row = -((g_load * c + a_c * s) * gam[0] + (a_c * c - g_load * s) * gam[1])
        tables = self.tables
        n_m, n_d = self.n_modes, self.R_d_phi.shape[0]
        H = [tables.combine(load_row, slice(0, n_m + n_d)),  # modal forces, static responses
             tables.combine(-g_static * gamma_row(rails.centre, (1.0, 0.0)), self._ps_vertical),
             tables.combine(-a_c * gamma_row(rails.centre, (0.0, 1.0)), self._ps_horizontal)]
        A, A2 = tables.sampling(t, axle_mass, axle_offset, front_start, arc_rate)
        loads = A @ np.hstack(H)
        f = loads[:, :n_m]
        # q - f / w^2 (item 3) and q'' of every mode, one row per mode
        q, acc = modal_filters(self.recurrence(h), np.ascontiguousarray(f.T), dynamic=True)
        disp = loads[:, n_m:n_m + n_d] + (self.R_d_phi @ q).T
        # item 4: the residual flexibility's quasi-static acceleration R (K^-1 - Phi W^-2 Phi^T) F''
        loads2 = A2 @ tables.combine(load_row, self._acc)
        acc -= loads2[:, :n_m].T / self.omega[:, None] ** 2
        acceleration = (self.R_a_phi @ acc).T + loads2[:, n_m:]
        ps = loads[:, n_m + n_d:][:, self._ps_order]
        return Histories(t=t, displacement=disp, acceleration=acceleration, pseudo_static=ps,
                         modal_force=f)


class _DeckTables:
    """The deck elements' rail rows times a basis, as cubics in xi (module docstring, item 1).

    ``G[e, r, k, j]``: coefficient of xi^r of the rail quantity k ([v, w, r_x]) of element e
    on basis column j; the rows of a load with Gamma row gamma (3,) are sum_k gamma_k G[..., k, :].
    """

    def __init__(self, rail: RailKinematics, basis: np.ndarray) -> None:
        self.rail = rail
        n_el = rail.n_elements
        poly = rail.polynomials()[:n_el, :POWERS, 0]  # (n_el, POWERS, 3 quantities, SLOTS)
        PB = np.einsum("esd,edj->esj", rail.P[:n_el], basis[rail.idx[:n_el]])
        self.G = np.einsum("erks,esj->erkj", poly, PB)  # (n_el, POWERS, 3, n_cols)
        self.n_el = n_el
        self.node_s = np.asarray(rail.fe.node_s, dtype=float)

    def combine(self, gamma: np.ndarray, cols=slice(None)) -> np.ndarray:
        """((n_el * POWERS), n_cols) rows of a load of Gamma row ``gamma`` (3,)."""
        return np.einsum("erkj,k->erj", self.G[..., cols], gamma).reshape(self.n_el * POWERS, -1)

    def sampling(self, t: np.ndarray, mass: np.ndarray, offset: np.ndarray, front_start: float,
                 arc_rate: float) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """(A, A'') (n_t, n_el * POWERS) sparse: m_p xi^r of every axle p on the deck at every
        t, and its second time derivative m_p r (r - 1) xi^(r - 2) (v_s / ds_e)^2 (xi = (s -
        s_e) / ds_e on element e, s = s_0 + v_s t + o_p).

        Loads act on the deck only (``approaches=False``: s in [0, L], the last node in the
        last element), as in ``RailKinematics.locate``; built per axle over its time window on
        the deck, all axles at once, rows sorted once (entries of two axles on one element in
        one row are summed by the products)."""
        h = float(t[1] - t[0]) if len(t) > 1 else 1.0
        L = self.node_s[-1]
        n_t = len(t)
        s_first = front_start + offset  # (n_a,) at t = 0
        k0 = np.clip(np.ceil(-s_first / (arc_rate * h) - WINDOW_SLACK), 0, n_t).astype(int)
        k1 = np.clip(np.floor((L - s_first) / (arc_rate * h) + WINDOW_SLACK) + 1, 0,
                     n_t).astype(int)
        counts = np.maximum(k1, k0) - k0
        total = int(counts.sum())
        axle = np.repeat(np.arange(len(mass)), counts)
        start = np.repeat(np.cumsum(counts) - counts, counts)
        k = np.repeat(k0, counts) + (np.arange(total) - start)
        s = front_start + arc_rate * t[k] + offset[axle]
        on = (s >= 0.0) & (s <= L)
        k, s, axle = k[on], s[on], axle[on]
        e = np.clip(np.searchsorted(self.node_s, s, side="right") - 1, 0, self.n_el - 1)
        ds = self.node_s[e + 1] - self.node_s[e]
        xi = (s - self.node_s[e]) / ds
        m = mass[axle]
        vals = np.empty((len(xi), POWERS))  # m xi^r, r = 0..3 (DECK_DEGREE)
        vals[:, 0] = m
        for p in range(1, POWERS):
            vals[:, p] = vals[:, p - 1] * xi
        curv = np.zeros((len(xi), POWERS))  # m r (r - 1) xi^(r - 2) (v_s / ds)^2
        scale = m * (arc_rate / ds) ** 2
        for p in range(2, POWERS):
            curv[:, p] = p * (p - 1) * vals[:, p - 2] / m * scale
        r = np.arange(POWERS)
        cols = (e[:, None] * POWERS + r).ravel()
        # the entries by row: a stable sort of small integers is numpy's radix sort, O(n)
        rows = np.argsort(k.astype(np.uint16 if n_t <= RADIX_SORT_MAX else np.int64),
                          kind="stable")
        order = (rows[:, None] * POWERS + r).ravel()
        indptr = np.concatenate([[0], np.cumsum(np.bincount(k, minlength=n_t) * POWERS)])
        shape = (n_t, self.n_el * POWERS)
        return (sp.csr_matrix((vals.ravel()[order], cols[order], indptr), shape=shape),
                sp.csr_matrix((curv.ravel()[order], cols[order], indptr), shape=shape))


@functools.lru_cache(maxsize=16)
def moving_load_model(bridge, outputs: Outputs, modes: int | None = None,
                      cutoff_hz: float | None = None) -> MovingLoadModel:
    """The :class:`MovingLoadModel` of ``bridge`` (arguments as its), kept per arguments (a
    check crosses one bridge with hundreds of trains and speeds)."""
    return MovingLoadModel(bridge, outputs, modes=modes, cutoff_hz=cutoff_hz)


# ----------------------------------------------------------------------------- the solver
def moving_forces_only(scenario) -> bool:
    """True when every vehicle of the scenario's train is a ``MovingForce`` (no DOFs): the
    problem is then the linear bridge under known loads."""
    from vbi_exudyn.specs.vehicle import MovingForce

    return all(isinstance(v, MovingForce) for v in scenario.train.vehicles)


def choose_solver(scenario, options) -> str:
    """The solver ``api.solve`` runs when none is named: "moving_load" for trains of moving
    forces whose options it reads (the dt, the basis), else "condensation"."""
    import dataclasses

    if not moving_forces_only(scenario):
        return STEP_BY_STEP
    for f in dataclasses.fields(options):
        if f.name in MovingLoadSolver.reads or f.name in ("dt", "progress"):
            continue
        if f.default is not dataclasses.MISSING and getattr(options, f.name) != f.default:
            return STEP_BY_STEP
    return NAME


@register_solver
class MovingLoadSolver(Solver):
    """Moving forces on the modal bridge by exact modal recurrences (module docstring).

    Reads ``dt`` (the sampling of the loads and the outputs), ``modes`` and
    ``modal_cutoff_hz`` (the basis; at their defaults: :func:`basis_cutoff`)."""

    name = NAME
    reads = frozenset({"modes", "modal_cutoff_hz"})

    def _check_options(self, p) -> None:
        """The base checks, and the train: moving forces only (refused before the run
        estimate and with every other problem of the call, not inside the run)."""
        super()._check_options(p)
        sc = self.scenario
        if not moving_forces_only(sc):
            kinds = sorted({type(v).__name__ for v in sc.train.vehicles})
            p.add("scenario.train", f"vehicles {kinds}", f"the {NAME!r} solver runs trains of "
                  "MovingForce only (no vehicle DOFs); use solver='condensation'")

    def _integrate(self):
        sc, opt, grid = self.scenario, self.options, self.grid
        wall, cpu = time.perf_counter(), time.process_time()
        points = tuple(float(s) for s in (self.output.points or default_points(sc.bridge)))
        cutoff = None if opt.modal_cutoff_hz == DEFAULT_MODAL_CUTOFF_HZ else opt.modal_cutoff_hz
        outputs = Outputs.every_quantity(points, _node_positions(sc.bridge))
        model = moving_load_model(sc.bridge, outputs, opt.modes, cutoff)
        axles = _axles(sc)
        hist = crossing_of(model, sc, axles, grid)
        loop = LoopTime(wall=time.perf_counter() - wall, cpu=time.process_time() - cpu)
        return _result(sc, model, axles, hist, grid, loop, opt, len(points))


@functools.lru_cache(maxsize=16)
def _node_positions(bridge) -> tuple[float, ...]:
    """[m] the FE nodes of ``bridge`` (the envelopes' points), kept per bridge spec."""
    return tuple(float(s) for s in node_arc_positions(bridge))


@dataclass(frozen=True)
class _Axles:
    """The train's axles as the prescribed loads of ``assembly.coupled`` (running order)."""

    vehicle: np.ndarray  #: [-] (n_a,) vehicle index
    offset: np.ndarray  #: [m] (n_a,) behind the front axle
    mass: np.ndarray  #: [kg] (n_a,) load / g
    load: np.ndarray  #: [N] (n_a, 2) (normal, tangential) on the rail side


def _axles(sc) -> _Axles:
    train = sc.train
    vehicle, offset, mass = [], [], []
    for i, (veh, front) in enumerate(zip(train.vehicles, train.front_offsets, strict=True)):
        for off, load in zip(veh.axle_offsets, veh.axle_loads, strict=True):
            vehicle.append(i)
            offset.append(front + off)
            mass.append(load / sc.g)
    mass = np.array(mass)
    a_c = 0.0 if not math.isfinite(sc.track_radius) else sc.speed**2 / sc.track_radius
    g = sc.g if sc.gravity else 0.0
    c, s = math.cos(sc.cant_angle), math.sin(sc.cant_angle)
    load = np.column_stack([mass * (g * c + a_c * s), mass * (a_c * c - g * s)])
    return _Axles(vehicle=np.array(vehicle, dtype=int), offset=np.array(offset), mass=mass,
                  load=load)


def crossing_of(model: MovingLoadModel, sc, axles: _Axles, grid: TimeGrid) -> Histories:
    """The crossing of scenario ``sc`` on ``model`` over the run's time grid."""
    g = sc.g if sc.gravity else 0.0
    return model.crossing(axle_mass=axles.mass, axle_offset=axles.offset, speed=sc.speed,
                          arc_rate=sc.speed * sc.deck_arc_ratio, front_start=sc.front_start,
                          cant=sc.cant_angle, track_radius=sc.track_radius, g_load=g,
                          g_static=g, h=grid.dt, steps=grid.steps)


def _result(sc, model: MovingLoadModel, axles: _Axles, hist: Histories, grid: TimeGrid,
            loop: LoopTime, opt, n_p: int) -> Result:
    """The Result of the condensation solver's fields, shapes and signs
    (``solvers.recording.build_result``) from the crossing's histories."""
    keep = np.flatnonzero(grid.recorded(np.arange(grid.steps + 1)))
    t = hist.t[keep]
    nq = len(BRIDGE_QUANTITIES)
    values = hist.displacement.reshape(len(hist.t), -1, nq)
    vals = values[keep, :n_p]
    acc = hist.acceleration[keep].reshape(len(t), n_p, nq)
    ps = hist.pseudo_static[keep].reshape(len(t), n_p, nq)
    envelope = hist.displacement[:, n_p * nq:]  # (n_t, n_node * nq), reduced as one 2-D block
    env_min = envelope.min(axis=0).reshape(-1, nq)
    env_max = envelope.max(axis=0).reshape(-1, nq)
    n_t, n_w, n_v = len(t), len(axles.mass), len(sc.train.vehicles)
    forces = np.zeros((n_w, 3))
    forces[:, 0] = forces[:, 1] = 0.5 * axles.load[:, 0]
    forces[:, 2] = axles.load[:, 1]
    stats = RunStats(solver=NAME, steps=grid.steps, dt=opt.dt, wall_time=0.0,
                     max_constraint_residual=0.0, max_velocity_residual=0.0,
                     integration_time=loop.wall, integration_cpu_time=loop.cpu,
                     options={"bridge": "modal + static correction", "modes": model.n_modes,
                              "basis_cutoff_hz": model.cutoff_hz,
                              "method": "exact modal recurrence (piecewise-linear loads)",
                              "chosen_for": "a train of moving forces on the linear bridge"})
    q = {name: k for k, name in enumerate(BRIDGE_QUANTITIES)}
    return Result(
        scenario=sc, t=t, bridge_points=np.array([s for s, _ in model.outputs.acceleration[::nq]]),
        bridge={name: np.ascontiguousarray(vals[:, :n_p, k]) for name, k in q.items()},
        envelope_s=np.asarray(model.fe.node_s, dtype=float),
        envelope_min={name: env_min[:, k] for name, k in q.items()},
        envelope_max={name: env_max[:, k] for name, k in q.items()},
        pseudo_static={name: np.ascontiguousarray(ps[:, :n_p, k]) for name, k in q.items()},
        vehicle_dofs=(), vehicle_equilibrium=np.zeros(0),
        vehicle_displacement=np.zeros((n_t, 0)), vehicle_acceleration=np.zeros((n_t, 0)),
        carbody_acceleration=np.full((n_t, n_v, 2), np.nan),
        axle_vehicle=axles.vehicle, axle_offset=axles.offset,
        # the same prescribed forces at every sample: a read-only view, not n_t copies
        contact_forces=np.broadcast_to(forces, (n_t, n_w, 3)),
        static_contact_forces=forces.copy(), stats=stats, constraint_residual=np.zeros(n_t),
        bridge_frequencies=model.fe.eigen(FREQUENCIES_REPORTED).frequencies_hz,
        axle_mass=axles.mass.copy(),
        bridge_acceleration={name: np.ascontiguousarray(acc[:, :n_p, k]) for name, k in q.items()})


__all__ = ["BASIS_FACTOR", "Histories", "MovingLoadModel", "MovingLoadSolver", "Outputs", "Recurrence",
           "basis_cutoff", "choose_solver", "exact_recurrence", "modal_filters", "modal_response",
           "moving_forces_only", "moving_load_model", "transfer_functions"]
