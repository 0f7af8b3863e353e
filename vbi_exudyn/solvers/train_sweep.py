r"""One train's crossings at any speed on the moving-load engine: the loads tabulated once, the
modal coordinates of a crossing computed at every sample, each output row recovered only where
it is read (docs/en1991_check.md, "What a crossing computes").

An EN 1991-2 check crosses the bridge with each train at a hundred speeds
(``vbi_exudyn.en1991``).  :class:`TrainSweep` holds what every speed shares:

1. **The load tables** on the arc grid s_j = s_0 + j delta of the front axle
   (``solvers.moving_load``, item 1): a crossing at deck arc rate v_s sampled at
   h = stride delta / v_s (an integer stride) reads every stride-th row exactly -- no
   interpolation -- and the second time derivatives scale by v_s^2.  The rows are linear in the
   Gamma row of the loads, which depends on the speed (cant, centrifugal force): they are kept
   per rail quantity [v, w, r_x] the loads can load (``_row_basis``) and combined per crossing.
2. **Only the modes the loads drive**: a mode whose deck-table column is at round-off (on
   straight track the lateral and axial modes under vertical loads) has a round-off force at
   every speed; it is neither filtered nor read (FORCE_ROUND_OFF).
3. **Only the modes a row reads**: a vertical displacement row has round-off entries on the
   torsional and lateral modes, a torsion row on the vertical bending modes of a straight deck;
   each row's product runs over the modes it reads (ROW_ROUND_OFF).  Both prunings drop terms
   of relative size <= 1e-8: the results are those of the full basis to round-off.
4. **Combinations** (optional): further rows that are linear combinations C of the
   displacement rows (the deck twist over 3 m of the torsions at the FE nodes), with a bound of
   each one's largest value over a crossing that costs no product over the samples
   (:meth:`SweepCrossing.combination_bound`): |C u(t)| <= sum_b |c_b| max_j |C S_b(s_j)|
   + sum_m |(C R Phi)_m| max_k |q_m(t_k) - f_m(t_k) / w_m^2|, the static part's largest value
   over every tabulated row (a crossing reads a subset of them) and the triangle inequality over
   the modes; the same for the largest step between samples
   (:meth:`SweepCrossing.combination_step_bound`, the static part's over the rows a stride
   apart).  A caller evaluates exactly only the rows whose bounds can reach the largest value
   found (``en1991.check.largest_sampled_peak``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from vbi_exudyn.assembly.contact import KIND_LOAD, gamma_matrix, gamma_row, rail_geometry
from vbi_exudyn.solvers.moving_load import (
    Histories,
    MovingLoadModel,
    exact_recurrence,
    modal_filters,
)

#: [-] a mode whose deck-table column (its rail rows per element and power of xi, for every
#: Gamma row of the sweep) stays below this fraction of the largest mode's is not loaded (A >= 0:
#: its force is at most the train's mass x POWERS x that column): measured on eight straight
#: 32 m spans, the 36 lateral and axial modes of 134 at <= 3.6e-10, the others at >= 0.25
FORCE_ROUND_OFF = 1e-8
#: [-] a mode whose entries in the rows of one quantity stay below this fraction of their
#: largest is not read by them: measured there, the midspan deflections read 32 modes (the
#: others <= 2.3e-10, these >= 0.16), the torsions 64 (<= 3.9e-10 / >= 0.49), the deck
#: accelerations 33 (<= 4.6e-10 / >= 0.18)
ROW_ROUND_OFF = 1e-8


class TrainSweep:
    """One train's loads on ``model`` tabulated once over its front positions, for crossings at
    any speed (module docstring).

    Parameters
    ----------
    model
        The bridge's :class:`~vbi_exudyn.solvers.moving_load.MovingLoadModel`.
    axle_mass, axle_offset
        [kg], [m] (n_a,) the train's axles (P / g; behind the front axle).
    front_start
        [m] deck arc of the front axle at t = 0.
    delta
        [m] the finest arc step (stride 1).
    cant, straight
        The cant [rad], None when it follows the speed ("balanced"); whether the track is
        straight (fewer quantities kept).
    max_stride
        [-] the largest stride a crossing will read (the rows reach one stride past the end).
    combinations
        (n_c, n_d) [-] further rows as combinations of the model's displacement rows (module
        docstring, item 4), sparse or dense; None: none.
    """

    def __init__(self, model: MovingLoadModel, *, axle_mass: np.ndarray, axle_offset: np.ndarray,
                 front_start: float, delta: float, cant: float | None, straight: bool,
                 max_stride: int, combinations=None) -> None:
        self.model, self.delta, self.front_start = model, float(delta), float(front_start)
        length = model.rail.deck_length - front_start - float(np.min(axle_offset))
        self.rows = int(math.ceil(length / delta)) + 1 + int(max_stride)
        s = np.arange(self.rows) * delta  # front advance; "time" at unit rate
        A, A2 = model.tables.sampling(s, axle_mass, axle_offset, front_start, 1.0)
        track = model.bridge.track
        self._basis = basis = _row_basis(track, cant, straight)
        n_m, n_d = model.n_modes, model.R_d_phi.shape[0]
        n_a = model.R_a_phi.shape[0]
        tables = model.tables
        # item 2: a mode's force is A @ (its table column), A >= 0 of row sums <= the train's
        # mass x POWERS: a column at round-off gives a force at round-off
        G = np.stack([tables.combine(row, slice(0, n_m)) for row in basis])
        amp = np.abs(G).max(axis=(0, 1))
        loaded = np.flatnonzero(amp > FORCE_ROUND_OFF * amp.max())
        reads_d = _reads(model.R_d_phi[:, loaded], [q for _, q in model.outputs.displacement])
        reads_a = _reads(model.R_a_phi[:, loaded], [q for _, q in model.outputs.acceleration])
        self.combinations = None if combinations is None else sp.csr_matrix(combinations)
        if self.combinations is not None:
            C_phi = self.combinations @ model.R_d_phi[:, loaded]
            reads_c = _reads(C_phi, ["combination"] * C_phi.shape[0])
        else:
            C_phi, reads_c = np.zeros((0, len(loaded))), np.zeros((0, len(loaded)), dtype=bool)
        # the loaded modes in the order [read by accelerations only, by both, by displacements
        # only, by neither] (item 3): the modes filtered, those the displacements and those the
        # accelerations read are then slices
        by_d = reads_d.any(axis=0) | reads_c.any(axis=0)
        by_a = reads_a.any(axis=0)
        group = np.select([by_a & ~by_d, by_a & by_d, by_d], [0, 1, 2], 3)
        order = np.argsort(group, kind="stable")
        counts = np.bincount(group, minlength=4)
        self.loaded = loaded[order]
        self._a = slice(0, counts[0] + counts[1])
        self._q = slice(counts[0], counts[0] + counts[1] + counts[2])
        self._filtered = slice(0, self._q.stop)
        reads_d, reads_a, reads_c = reads_d[:, order], reads_a[:, order], reads_c[:, order]
        self._reads_d, self._reads_a = reads_d[:, self._q], reads_a[:, self._a]
        modes_q, modes_a = self.loaded[self._q], self.loaded[self._a]
        self._R_d, self._R_a = model.R_d_phi[:, modes_q], model.R_a_phi[:, modes_a]
        self._inv_w2_a = (1.0 / model.omega[modes_a] ** 2)[:, None]
        # the tables, (n_b, columns, rows) where a crossing reads all columns at its strided
        # rows (the modal forces, F'' and the static accelerations), (rows, n_b, columns) where
        # it reads a few columns (the static displacements)
        self._F = np.stack([(A @ tables.combine(row, self.loaded)).T for row in basis])
        self._S = np.stack([A @ tables.combine(row, slice(n_m, n_m + n_d)) for row in basis],
                           axis=1)
        acc_cols = np.r_[modes_a, n_m + n_d + np.arange(n_a)]
        self._F2 = np.stack([(A2 @ tables.combine(row, acc_cols)).T for row in basis])
        self.n_acc_modes = len(modes_a)
        if self.combinations is not None:
            self._C_phi = C_phi[:, order][:, self._q]
            self._reads_c = reads_c[:, self._q]
            # (n_b, n_c) the static part's largest |value| over every tabulated row, and
            # (max_stride, n_b, n_c) its largest step between rows stride apart
            static = [self.combinations @ np.ascontiguousarray(self._S[:, b].T)
                      for b in range(len(basis))]
            self._static_max = np.stack([np.abs(c).max(axis=1) for c in static])
            self._static_step = np.stack([np.stack([np.abs(c[:, k:] - c[:, :-k]).max(axis=1)
                                                    for c in static])
                                          for k in range(1, int(max_stride) + 1)])
        # the pseudo-static forces act at the centreline, whose position the cant leaves
        rails = rail_geometry(centre_offset=track.centre_offset, lower_rail_height=track.h,
                              half_gauge=0.0, cant=0.0)
        self.Yv = A @ tables.combine(gamma_row(rails.centre, (1.0, 0.0)), model._ps_vertical)
        self.Yh = A @ tables.combine(gamma_row(rails.centre, (0.0, 1.0)), model._ps_horizontal)
        self._coef_of = np.linalg.pinv(basis.T)  # (n_b, 3): a Gamma row's basis coefficients
        self._gammas: dict[float, np.ndarray] = {}

    def _gamma(self, cant: float) -> np.ndarray:
        """(2, 3) the (normal, tangential) Gamma rows of a load at the centreline at ``cant``
        [rad] (kept per cant: one for a fixed cant)."""
        if cant not in self._gammas:
            track = self.model.bridge.track
            rails = rail_geometry(centre_offset=track.centre_offset, lower_rail_height=track.h,
                                  half_gauge=0.0, cant=cant)
            self._gammas[cant] = gamma_matrix(KIND_LOAD, rails)
        return self._gammas[cant]

    def modal(self, *, speed: float, arc_rate: float, cant: float, track_radius: float,
              g_load: float, g_static: float, stride: int, steps: int) -> SweepCrossing:
        """The crossing at ``speed`` [m/s] (deck arc rate ``arc_rate``), sampled every ``stride``
        rows (h = stride delta / arc_rate), ``steps`` steps, as its modal coordinates at every
        sample (:class:`SweepCrossing`: the rows on demand); the rest as
        :meth:`MovingLoadModel.crossing`."""
        model = self.model
        if steps * stride >= self.rows:
            raise ValueError(f"`steps` = {steps!r} x `stride` = {stride!r}: beyond the "
                             f"{self.rows} tabulated rows of the train's crossing")
        h = stride * self.delta / arc_rate
        a_c = 0.0 if not math.isfinite(track_radius) else speed**2 / track_radius
        c, s = math.cos(cant), math.sin(cant)
        gam = self._gamma(cant)
        load_row = -((g_load * c + a_c * s) * gam[0] + (a_c * c - g_load * s) * gam[1])
        coef = self._coef_of @ load_row  # the load row in the basis (least squares)
        sel = slice(0, steps * stride + 1, stride)
        fT = _contract(coef, self._F[:, :, sel])
        loads2 = _contract(coef * arc_rate**2, self._F2[:, :, sel])
        m = self.loaded
        rec = exact_recurrence(model.omega[m], model.damping[m], h)
        q, acc = modal_filters(rec, fT, q_rows=self._q, acc_rows=self._a, dynamic=True)
        n_am = self.n_acc_modes
        acc -= loads2[:n_am] * self._inv_w2_a  # the residual's F'' (moving_load, item 4)
        ps = np.hstack([-g_static * self.Yv[sel], -a_c * self.Yh[sel]])
        return SweepCrossing(sweep=self, t=np.arange(steps + 1) * h, coef=coef, sel=sel,
                             force=fT, q=q, acc=acc, static2=loads2[n_am:],
                             pseudo_static=ps[:, model._ps_order])

    def crossing(self, **kwargs) -> Histories:
        """The crossing of :meth:`modal` (same arguments) with every output row recovered."""
        x = self.modal(**kwargs)
        f = np.zeros((len(x.t), self.model.n_modes))
        f[:, self.loaded] = x.force.T
        return Histories(t=x.t, displacement=x.displacement(), acceleration=x.acceleration(),
                         pseudo_static=x.pseudo_static, modal_force=f)


@dataclass(frozen=True)
class SweepCrossing:
    """One crossing of a :class:`TrainSweep`: the modal coordinates at every sample t (n_t,) [s],
    every output row on demand (module docstring).

    ``force`` (n_l, n_t): the loaded modes' forces; ``q`` (n_q, n_t): q - f / w^2 of the modes
    the displacement rows read; ``acc`` (n_qa, n_t): q'' - f'' / w^2 of those the acceleration
    rows read; ``static2`` (n_a, n_t): the acceleration rows' R K^-1 F''; ``pseudo_static``
    (n_t, n_s); ``coef`` (n_b,): the load row in the sweep's basis, ``sel`` its rows."""

    sweep: TrainSweep
    t: np.ndarray
    coef: np.ndarray
    sel: slice
    force: np.ndarray
    q: np.ndarray
    acc: np.ndarray
    static2: np.ndarray
    pseudo_static: np.ndarray

    @functools.cached_property
    def _q32(self) -> np.ndarray:
        """q in single precision, once per crossing (:func:`_recover`)."""
        return self.q.astype(np.float32)

    def static(self, rows) -> np.ndarray:
        """(n_t, k) R K^-1 F(t) of the displacement rows ``rows``."""
        S = self.sweep._S
        out = self.coef[0] * S[self.sel, 0, rows]
        for b in range(1, len(self.coef)):
            out += self.coef[b] * S[self.sel, b, rows]
        return out

    def displacement(self, rows=None) -> np.ndarray:
        """(n_t, k) the displacement rows ``rows`` (indices into the model's displacement
        outputs; None: all) [m, rad]."""
        sw = self.sweep
        rows = np.arange(sw._R_d.shape[0]) if rows is None else np.asarray(rows, dtype=int)
        return _recover(sw._R_d[rows], sw._reads_d[rows], self._q32, self.static(rows))

    def acceleration(self) -> np.ndarray:
        """(n_t, n_a) every acceleration row [m/s^2, rad/s^2] (a transposed view)."""
        return (self.sweep._R_a @ self.acc + self.static2).T

    def combination_bound(self) -> np.ndarray:
        """(n_c,) an upper bound of max_k |C u(t_k)| per combination row (module docstring,
        item 4)."""
        sw = self.sweep
        if sw.combinations is None:
            raise ValueError("`combinations`: the sweep has none; give TrainSweep(..., "
                             "combinations=C)")
        dynamic = np.abs(sw._C_phi) @ np.abs(self.q).max(axis=1)
        return np.abs(self.coef) @ sw._static_max + dynamic

    def combination_step_bound(self, stride: int) -> np.ndarray:
        """(n_c,) an upper bound of max_k |C u(t_k+1) - C u(t_k)| per combination row at the
        crossing's ``stride``: the static part's largest step over the tabulated rows stride
        apart plus the triangle inequality over the modes' largest steps."""
        sw = self.sweep
        if not 1 <= stride <= len(sw._static_step):
            raise ValueError(f"`stride` = {stride!r}: the sweep tabulated the steps of strides "
                             f"1..{len(sw._static_step)} (its max_stride)")
        step = np.abs(np.diff(self.q, axis=1)).max(axis=1, initial=0.0)
        return np.abs(self.coef) @ sw._static_step[stride - 1] + np.abs(sw._C_phi) @ step

    def combination(self, rows) -> np.ndarray:
        """(n_t, k) the combination rows ``rows`` (indices into C), exact."""
        sw = self.sweep
        rows = np.asarray(rows, dtype=int)
        C = sw.combinations[rows]
        cols = np.unique(C.indices)
        static = (C[:, cols] @ np.ascontiguousarray(self.static(cols).T)).T
        return _recover(sw._C_phi[rows], sw._reads_c[rows], self._q32, static)


def _contract(coef: np.ndarray, X: np.ndarray) -> np.ndarray:
    """sum_b coef_b X[b]: the load row's tables from the basis's (C-contiguous)."""
    out = coef[0] * X[0]
    for b in range(1, len(coef)):
        out += coef[b] * X[b]
    return out


def _recover(R: np.ndarray, reads: np.ndarray, q32: np.ndarray, static: np.ndarray
             ) -> np.ndarray:
    """(n_t, k) rows R (k, n_q) of the dynamic parts q32 (n_q, n_t) over the modes they read
    (``reads`` (k, n_q)) plus their static parts ``static`` (n_t, k).  In single precision:
    the dynamic part's 6e-8 round-off is far below the check's 0.5 % (half the time of the
    largest products on long decks); the static part, where the size of a displacement lies,
    stays double."""
    modes = np.flatnonzero(reads.any(axis=0))
    if len(modes) == 0:
        return np.array(static, dtype=float)
    Rm = R[:, modes].astype(np.float32)
    qm = q32 if len(modes) == q32.shape[0] else q32[modes]
    return static + (Rm @ qm).T


def _reads(R: np.ndarray, quantities) -> np.ndarray:
    """(n_rows, n_modes) bool: the modes whose entries in the rows of each quantity exceed
    ROW_ROUND_OFF of the largest entry of that quantity's rows (module docstring, item 3)."""
    q = np.asarray(quantities, dtype=object)
    ref = np.zeros(len(q))
    for name in set(quantities):
        rows = q == name
        ref[rows] = np.abs(R[rows]).max(initial=0.0)
    return np.abs(R) > ROW_ROUND_OFF * ref[:, None]


def _row_basis(track, cant: float | None, straight: bool) -> np.ndarray:
    """(n_b, 3) Gamma rows spanning every load row a crossing can have: the normal row alone
    on straight uncanted track (no centrifugal force), normal and tangential at a fixed cant,
    the three rail quantities when the cant follows the speed ("balanced")."""
    if cant is None:
        return np.eye(3)
    rails = rail_geometry(centre_offset=track.centre_offset, lower_rail_height=track.h,
                          half_gauge=0.0, cant=cant)
    gam = gamma_matrix(KIND_LOAD, rails)
    return gam[:1] if straight and cant == 0.0 else gam


__all__ = ["FORCE_ROUND_OFF", "ROW_ROUND_OFF", "SweepCrossing", "TrainSweep"]
