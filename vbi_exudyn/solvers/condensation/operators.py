"""The contact-space operators of the condensed step, computed ahead for blocks of steps.

The contact positions s_k(t) = s0_k + v t are known in advance, so everything that depends on
time only -- the rows W_B, W_B', W_B'' (Eqs. 15-18), B^T, the contact-space matrix G = B^T S^-1
W (Eq. 22) or its inverse, the rail profiles -- is evaluated for a block of steps in one
vectorised pass; only state-dependent products remain in the time loop (:mod:`.step`).

* :class:`_ContactOperators`: what both paths share (the rows from :mod:`.polynomials`, the
  bridge part of G from the S_B^-1 pair blocks, the solve of the contact-space system: a
  batched inverse for small contact spaces, iterative refinement with the inverse of a nearby
  G for large ones);
* :class:`_CompactOperators`: small systems, every per-step product one matvec with a matrix
  over a gathered "contact state";
* :class:`_LargeOperators`: per wheelset over its element's gathered DOFs, the bridge part of G
  from the pair polynomials (:class:`~.polynomials._PairPolynomials`), with hunting Gamma kept
  apart and applied to vectors;
* :class:`_BlockDiagonal`: the vehicles' block-diagonal operators (Eq. 11) as batched products.

These are the rigid law's rows; elastic contact's subclasses (:mod:`.elastic`) change the normal
rows and the solve.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import numpy as np
import scipy.sparse as sp

from vbi_exudyn.assembly.coupled import ELEMENT_DOFS, MAX_CONTACTS, CoupledModel
from vbi_exudyn.solvers.base import TimeGrid
from vbi_exudyn.solvers.condensation.polynomials import _PairPolynomials, _RowPolynomials, _runs
from vbi_exudyn.solvers.newmark import NewmarkConstants

if TYPE_CHECKING:
    from vbi_exudyn.solvers.condensation.bridge import _ColumnCache, _DenseBlocks

#: [-] contact-space size up to which G^-1 is computed for a whole block at once
BATCH_INVERSE_MAX = 36
#: [-] most steps whose contact operators are computed ahead in one block
MAX_BLOCK_STEPS = 500
#: [-] the same for the compact path: its operators of a block then stay in cache
COMPACT_BLOCK_STEPS = 100
#: [B] memory one block of contact operators may take
BLOCK_MEMORY_BYTES = 200 * 2**20
#: [B] what the large path's block of operators should take (G and the rows: ~0.8 MB per step
#: at 32 spans / 16 cars), about the L3 cache's size: the loop reads them soon after
#: ``prepare`` writes them.  Measured at 32 spans / 16 cars excited, 500 steps, min of three
#: runs on the loaded host (load 2.6): blocks of 23 steps 1.22, 46 steps 1.10, 115 steps (the
#: ``BLOCK_MEMORY_BYTES`` block) 1.31 ms per step
LARGE_BLOCK_BYTES = 32 * 2**20

#: [-] normwise backward error |b - G x|_2 / (|G|_F |x|_2 + |b|_2) at which refinement stops:
#: the multipliers to ~1e-12 relative (cond(G) ~ 3 for ten cars on seven spans), four orders
#: below the tightest comparison in the tests (condensed vs dense, 1e-8); a fresh LU solve
#: attains ~2e-17, and every further factor ~300 costs one more iteration
REFINE_BACKWARD_ERROR = 1e-12
#: [-] refinement iterations with a stale inverse after which G is inverted afresh (each costs
#: two 120 x 120 matvecs, ~1/40 of the inversion)
REFINE_MAX_ITERATIONS = 6
#: [-] steps ahead of the current one whose G is inverted as the refinement's preconditioner
#: (about half the number of steps one inverse serves)
PRECONDITIONER_LEAD = 6
#: [-] steps of the hunting congruence Gamma G Gamma^T done at once (their G, 2 x 0.3 MB for 64
#: wheelsets, stay in cache through its three passes: 0.22 -> 0.14 ms per step measured); every
#: step's only with the batched inverse (small contact spaces), with refinement only for the
#: preconditioner's G (``_LargeOperators.split``: 0.42-0.48 ms for one step of 64 wheelsets)
CONGRUENCE_STEPS = 2
#: [-] the S_B^-1 pair blocks (``_element_pairs``, the compact path's bridge part) are gathered
#: afresh when more than 1/this of the wheelsets changed element since the previous run (else
#: only their rows and columns)
PAIR_REGATHER_FRACTION = 4
#: [-] the large path's pair polynomials (:class:`_PairPolynomials`) move their origin to a
#: run's first step when it lies more than this many element crossings (tau) after it: their
#: powers of tau stay below 2^6 where they are evaluated, and one move (a 7 x 7 product over
#: every pair) serves ~8 runs at 32 spans / 16 cars instead of one (0.035 -> 0.005 ms/step)
PAIR_ORIGIN_SPAN = 1.0


class _Layout:
    """Positions in the state vector [vehicles | bridge | dummy | one] of each kinematic row.

    The dummy DOF (always 0) absorbs the padding of element maps and the "off the bridge"
    element; the last entry holds the constant 1 in the displacement row (0 in the velocity
    and acceleration rows), so that constant and prescribed terms (F_V, rail profiles) ride in
    the columns of the per-step operators instead of costing separate additions.
    """

    def __init__(self, cm: CoupledModel) -> None:
        self.n_V, self.n_B = cm.n_V, cm.n_B
        self.n = cm.n_V + cm.n_B + 2
        self.dummy, self.one = self.n - 2, self.n - 1
        self.bridge = slice(cm.n_V, cm.n_V + cm.n_B)


class _ContactOperators:
    """Contact-space operators of a block of steps, computed ahead in one vectorised pass.

    The contact positions s_k(t) = s0_k + v t are known in advance, so everything that depends
    on time only -- the rows W_B, W_B', W_B'' (Eqs. 15-18), B^T, the contact-space matrix
    G = B^T S^-1 W or its inverse -- is evaluated for a block of steps at once.  Only
    state-dependent products remain in the time loop.  What both paths share lives here; each
    path's class (:class:`_CompactOperators`, :class:`_LargeOperators`) assembles the rows
    into the operators its loop applies (``_assemble``).

    Built once per run: the constant operators, the row polynomials, the rail profiles on the
    time grid.  :meth:`prepare` overwrites the operators of the current block (the attributes
    below marked "per block"); :meth:`solve` keeps the refinement's preconditioner and counts.
    """

    #: [-] most steps of one block of this path
    BLOCK_STEPS: ClassVar[int]

    def __init__(self, cm: CoupledModel, lay: _Layout, blocks: _DenseBlocks | _ColumnCache,
                 G_V: np.ndarray, *, nm: NewmarkConstants, grid: TimeGrid) -> None:
        self.cm, self.lay, self.G_V, self.grid = cm, lay, G_V, grid
        #: S_B^-1 restricted to pairs of segments (``_element_pairs`` reads it)
        self.blocks = blocks
        self.WVT = np.ascontiguousarray(cm.W_V.T)
        #: B^T = W^T + c1 W'^T + c2 W''^T (:mod:`.step`): c1 = 2 v gamma h, c2 = v^2 beta h^2,
        #: multiplied left to right (v^2 times ``nm.c_K`` rounds c2 one ulp apart, which elastic
        #: contact's Newton, stopping at 1e-12 of the load, carries into its accelerations)
        self.c1 = 2 * cm.arc_rate * nm.gamma * nm.h
        self.c2 = cm.arc_rate**2 * nm.beta * nm.h * nm.h
        K = len(cm.ws_axles)
        m = cm.n_lambda
        self.batched = m <= BATCH_INVERSE_MAX
        self.valid = cm.valid
        self.all_valid = len(cm.valid) == K * MAX_CONTACTS  # every wheelset 3D: no selections
        self._pair_elems = self._pairs = None  # cache of ``_element_pairs``
        self._inv = None  # inverse of a nearby G for ``solve`` (refinement)
        self._G_norm = 0.0  # its Frobenius norm
        self.refactorisations = self.refinements = self.direct_solves = 0
        d = ELEMENT_DOFS
        per_step = 8 * (K * K * d * d + 8 * K * MAX_CONTACTS * d + m * m)
        per_step += self._path_bytes_per_step(K, m)
        # the rows as cubics per element; with hunting (Gamma varying in time, Eq. 29) the
        # cubics of each Gamma column, contracted with Gamma(t) per block
        self.tilted = cm.hunting is not None and bool(cm.hunt_on.any())
        self.poly = _RowPolynomials(cm, per_gamma_column=self.tilted)
        self.table = cm.excitation_table(grid.dt, grid.steps)  # rail profiles on the grid
        # (never more steps than the run has: one block either way, a smaller history)
        #: [-] steps of the refinement's window: its preconditioner looks ahead no further than
        #: the window's end (``solve``): the block length of the memory estimate that holds the
        #: dense path's K^2 pair products per step, kept as the window while a block spans
        #: several windows (the preconditioners, hence the multipliers' round-off, stay those of
        #: one block per window)
        self.window = int(max(1, min(self.BLOCK_STEPS, grid.steps,
                                     BLOCK_MEMORY_BYTES // max(per_step, 1))))
        self.block = self.window * self._windows_per_block(K, m)
        # ---- per block (written by ``prepare``): steps j0 .. j1 - 1
        self.j0 = self.j1 = 0
        #: (nt, m, m) G^-1 (``batched``) or G^T (Fortran order, solved by refinement)
        self.G = np.zeros((0, m, m))
        #: (nt, K, 12) global state indices of each wheelset's element DOFs
        self.gidx_ws = np.zeros((0, K, d), dtype=np.intp)
        #: (nt, K, 3, 12) rows W_B, W_B' per wheelset (padded to 3 contacts)
        self.W0ws = self.W1ws = np.zeros((0, K, MAX_CONTACTS, d))
        #: (nt, 3, K, 3, 12) rows acting on [v~, u~, a0] at the contact DOFs: c - B_B^T a0
        self.R3ws = np.zeros((0, 3, K, MAX_CONTACTS, d))
        #: (3, nt, m) rail profile r and its time derivatives
        self.exc = np.zeros((3, 0, m))
        #: (nt, n_B) prescribed loads, or None
        self.f_B = None

    def _path_bytes_per_step(self, K: int, m: int) -> int:
        """[B] per step of a block taken by this path's own operators."""
        raise NotImplementedError

    def start(self, lam0: np.ndarray) -> None:
        """The multipliers ``lam0`` at t = 0 (an iterative law's first guess; the rigid rows
        solve each step afresh)."""

    def _windows_per_block(self, K: int, m: int) -> int:
        """[-] refinement windows (``window`` steps) one block of operators spans."""
        return 1

    def _assemble(self, nt: int) -> None:
        """This path's operators of the ``nt`` steps of the block from the shared rows."""
        raise NotImplementedError

    def prepare(self, step: int) -> None:
        """Compute the operators of steps ``step .. step + block - 1`` (clipped at the last)."""
        cm = self.cm
        self.j0, self.j1 = step, min(step + self.block, self.grid.steps + 1)
        t = self.grid.times(np.arange(self.j0, self.j1))
        nt = len(t)
        s = cm.wheelset_positions(t)
        e, x = cm.locate(s)
        runs = _runs(e)
        self.blocks.prepare(e, self.j0)  # S_B^-1 at the segments of this block
        gamma_t = None
        if not self.tilted:
            idx, rows = self.poly.rows(e, x, runs, out=self._buffer("rows", nt))
        else:  # hunting: Gamma varies in time (Eq. 29)
            gamma_t = cm.wheelset_gamma(t)
            idx, rows = self.poly.tilted_rows(e, x, runs, gamma_t,
                                              out=self._buffer("rows", nt),
                                              basis=self._buffer("basis", nt))
        W0, W1, W2 = rows[:, :, 0], rows[:, :, 1], rows[:, :, 2]  # (nt, K, 3, 12)
        Bb = self._contact_rows(W0, W1, W2)
        # only wheelsets on the deck during this block couple through the bridge
        on = np.flatnonzero(np.any(e < cm.off_segment, axis=0))
        # small contact spaces: G^-1 for the whole block at once; large ones: G^T (i.e. G in
        # Fortran order), solved per step by refinement (a batched inverse of 120 x 120 costs
        # ~6x an LU solve)
        transposed = not self.batched
        part = self._bridge_part_of(e, x, on, Bb, W0, runs, transposed=transposed,
                                    gamma=gamma_t)
        self._contact_matrices(part, on, transposed, gamma_t)
        # global state indices of each wheelset's element DOFs (bridge DOFs follow the n_V
        # vehicle DOFs)
        self.gidx_ws = cm.n_V + idx  # (nt, K, 12)
        self.W0ws, self.W1ws = W0, W1  # (nt, K, 3, 12) per wheelset, padded
        # (3, nt, m) rail profile r and its time derivatives (profiles from the table)
        self.exc = cm.grid_excitation(self.table, self.grid.dt, self.j0, self.j1)
        self.f_B = _bridge_loads(cm, t)  # (nt, n_B) prescribed loads, or None
        self._assemble(nt)

    def _buffer(self, name: str, nt: int) -> np.ndarray | None:
        """A buffer for ``nt`` steps of the block's ``name`` operator kept from block to block
        (None: allocated afresh; the large path keeps them)."""
        return None

    def _contact_rows(self, W0: np.ndarray, W1: np.ndarray, W2: np.ndarray) -> np.ndarray:
        """Bb = B_B^T's rows (W0 + c1 W1 + c2 W2) and ``R3ws``, the rows acting on [v~, u~,
        a0] at the contact DOFs, c - B_B^T a0 (:mod:`.step`), per wheelset (nt, 3, K, 3,
        12), from the rows (nt, K, 3, 12)."""
        Bb = W0 + self.c1 * W1 + self.c2 * W2
        v = self.cm.arc_rate
        self.R3ws = np.stack([2 * v * W1, v**2 * W2, Bb], axis=1)
        return Bb

    def _contact_matrices(self, part: np.ndarray, on: np.ndarray, transposed: bool,
                          gamma: np.ndarray | None) -> None:
        """``G`` of the block from the bridge part ``part`` (nt, 3 K_on, 3 K_on) of the
        wheelsets ``on``: placed among all wheelsets, the valid contacts selected, G_V added;
        inverted (``batched``) or kept transposed for ``solve``.  (``gamma``: the part already
        holds it.)"""
        nt, K = len(part), len(self.cm.ws_axles)
        if len(on) == K and part.flags.c_contiguous:  # every wheelset on: the part itself
            GB = part
        else:
            GB = np.zeros((nt, K * MAX_CONTACTS, K * MAX_CONTACTS))
        if GB is part:
            pass
        elif len(on) and on[-1] - on[0] + 1 == len(on):  # contiguous (one deck): a slice
            sl = slice(MAX_CONTACTS * on[0], MAX_CONTACTS * (on[-1] + 1))
            GB[:, sl, sl] = part
        else:
            rows_on = (MAX_CONTACTS * on[:, None] + np.arange(MAX_CONTACTS)).ravel()
            GB[:, rows_on[:, None], rows_on[None, :]] = part
        valid = self.valid
        if not self.all_valid:
            GB = GB[:, valid][:, :, valid]
        GB += (self.G_V.T if transposed else self.G_V)[None]
        GB = self._condition_rows(GB, transposed)
        if not len(valid):
            self.G = np.zeros((nt, 0, 0))
        else:
            self.G = GB if transposed else np.linalg.inv(GB)

    def _condition_rows(self, GB: np.ndarray, transposed: bool) -> np.ndarray:
        """G (nt, m, m) of the block (or its transpose) before it is inverted: a lateral law
        that prescribes some rows replaces them (creep, :mod:`.creep`); here unchanged."""
        return GB

    def _bridge_part_of(self, e, x, on, Bb, W0, runs, *, transposed: bool,
                        gamma: np.ndarray | None = None) -> np.ndarray:
        """B_B^T S_B^-1 W_B of the wheelsets ``on`` the deck (``_bridge_part``: the per-step
        rows ``Bb``, ``W0`` already hold Gamma(t), so ``gamma`` is not read here)."""
        return self._bridge_part(e[:, on], Bb[:, on], W0[:, on], runs, transposed=transposed)

    def _bridge_part(self, e: np.ndarray, Bb: np.ndarray, W0: np.ndarray, runs, *,
                     transposed: bool) -> np.ndarray:
        """B_B^T S_B^-1 W_B of the wheelsets on the deck, (nt, 3 K_on, 3 K_on) (or its
        transpose): Bb_k (S_B^-1 at elements e_k, e_l) W0_l^T for every wheelset pair.

        The element pairs stay the same over runs of steps (a wheelset crosses an element
        every L_e / (v h) steps): per run, the S_B^-1 blocks are gathered once and multiplied
        with the rows of all its steps together.  The second product is a batch of 3 x 12 .
        12 x 3 products written straight into the output's layout: with only 3 contiguous
        numbers per block, rearranging S_B^-1 W0^T for one large product cost twice as much.
        """
        nt, K = e.shape
        c, d = MAX_CONTACTS, ELEMENT_DOFS
        out = np.empty((nt, K, c, K, c))
        # out as (k, l, t, a, b): out[t] is G (rows k, a) or its transpose (rows l, b)
        view = out.transpose(1, 3, 0, 2, 4) if not transposed else out.transpose(3, 1, 0, 4, 2)
        for r0, r1 in runs:
            L = r1 - r0
            E = self._element_pairs(e[r0])  # (K, K, 12, 12)
            # S_B^-1 W0_l^T of every step of the run: (K, K, 12, L, 3)
            F = E @ W0[r0:r1].transpose(1, 3, 0, 2).reshape(1, K, d, L * c)
            F = F.reshape(K, K, d, L, c).transpose(0, 1, 3, 2, 4)  # (k, l, t, 12, b)
            np.matmul(Bb[r0:r1].transpose(1, 0, 2, 3)[:, None], F, out=view[:, :, r0:r1])
        return out.reshape(nt, c * K, c * K)

    def _element_pairs(self, elems: np.ndarray) -> np.ndarray:
        """S_B^-1 blocks (K, K, 12, 12) of the element pairs of wheelsets on ``elems`` (K,).

        Kept from the previous run: between two runs usually one wheelset changes element, so
        only its row and column of blocks are gathered again (the full gather moves K^2 144
        doubles, 1.3 MB for 40 wheelsets, per run of a few steps).
        """
        old = self._pair_elems
        if old is None or old.shape != elems.shape:
            changed = np.arange(len(elems))
        else:
            changed = np.flatnonzero(elems != old)
        if len(changed) * PAIR_REGATHER_FRACTION >= len(elems):
            self._pairs = self.blocks.gather(elems, elems)
        elif len(changed):
            E, ec = self._pairs, elems[changed]
            E[changed], E[:, changed] = self.blocks.gather_cross(ec, elems)
        self._pair_elems = elems.copy()
        return self._pairs

    def solve(self, j: int, rhs: np.ndarray, out: np.ndarray) -> None:
        """lambda = G^-1 rhs at step ``j`` of the block (Eq. 22 in the contact space)."""
        if self.batched:
            np.dot(self.G[j], rhs, out=out)
            return
        G = self._matvec(j)  # x -> G_n x
        if self._inv is not None and self._refine(G, rhs, out):
            return
        # a fresh preconditioner: the inverse of G a few steps ahead (known in advance), so
        # that the steps that use it see a G as close to it before as after; failing that, of
        # this step's G; failing that (refinement stalls only if G is ill-conditioned), LU
        for lead in (PRECONDITIONER_LEAD, 0):
            self.refactorisations += 1
            end = min(len(self.G), (j // self.window + 1) * self.window)  # the window's
            ahead = self._matrix(min(j + lead, end - 1))
            try:
                self._inv = np.linalg.inv(ahead)
            except np.linalg.LinAlgError as exc:
                raise np.linalg.LinAlgError(f"contact-space matrix singular near step "
                                            f"{self.j0 + j}: {exc}") from None
            self._G_norm = np.sqrt(np.einsum("ij,ij->", ahead, ahead))  # Frobenius norm
            if self._refine(G, rhs, out):
                return
        self.direct_solves += 1
        out[:] = np.linalg.solve(self._matrix(j), rhs)

    def _matrix(self, j: int) -> np.ndarray:
        """G (m, m) of step ``j`` of the block (refinement: stored transposed, so a Fortran-order
        view)."""
        return self.G[j].T

    def _matvec(self, j: int):
        """x -> G x at step ``j`` of the block (refinement's residual)."""
        return self.G[j].T.dot

    def _refine(self, G, b: np.ndarray, x: np.ndarray) -> bool:
        """Solve G x = b by iterative refinement with the inverse of a nearby G (Golub & Van
        Loan, Sec. 3.5.3): x += G_near^-1 (b - G x), ``G`` the product x -> G x
        (``_matvec``).  G changes by O(h) per step, so each iteration gains several digits;
        with the explicit inverse an iteration is two matvecs (a third of two triangular
        solves through f2py).  True when the normwise backward
        error |b - G x|_2 / (|G|_F |x|_2 + |b|_2) is below ``REFINE_BACKWARD_ERROR``; False, to
        take a fresh inverse, when it takes more than ``REFINE_MAX_ITERATIONS``.
        """
        inv = self._inv
        np.dot(inv, b, out=x)
        # |x| of the first solve: refinement changes x by far less than it relative to |x|
        bound = REFINE_BACKWARD_ERROR * (self._G_norm * np.sqrt(x @ x) + np.sqrt(b @ b))
        bound *= bound
        for _ in range(REFINE_MAX_ITERATIONS):
            r = b - G(x)
            if r @ r <= bound:
                return True
            self.refinements += 1
            x += inv @ r
        return False



class _CompactOperators(_ContactOperators):
    """The compact path's operators: every per-step product of the loop (:class:`_CompactLoop`)
    is one matvec with a matrix over a "contact state" gathered from the state.

    The loop gathers per step (one fancy index) the 12 DOFs of each wheelset's element in the
    rows [v~, u~, a0] (resp. [u, u']), the vehicle DOFs and the constant 1.  Over it the
    operators have a fixed block pattern: the buffers below are allocated once, with their
    constant parts, and their per-step parts are overwritten for each block (``_assemble``).
    """

    BLOCK_STEPS = COMPACT_BLOCK_STEPS

    def __init__(self, cm: CoupledModel, lay: _Layout, blocks: _DenseBlocks | _ColumnCache,
                 G_V: np.ndarray, *, nm: NewmarkConstants, grid: TimeGrid) -> None:
        super().__init__(cm, lay, blocks, G_V, nm=nm, grid=grid)
        L = self.block
        n, nv, m, K = lay.n, lay.n_V, cm.n_lambda, len(cm.ws_axles)
        kc = ELEMENT_DOFS * K
        #: (L, m, 3 kc + n_V + 1): c - B^T a0 = Hc . [Z at contacts; a0_V; 1]
        self.Hc = np.zeros((L, m, 3 * kc + nv + 1))
        self.Hc[:, :, 3 * kc:-1] = -self.WVT
        #: (L, 2 m, 2 kc + 2 n_V + 1): [g; g'] = Hg . [X at contacts; X_V; 1]
        self.Hg = np.zeros((L, 2 * m, 2 * kc + 2 * nv + 1))
        self.Hg[:, :m, 2 * kc:2 * kc + nv] = self.Hg[:, m:, 2 * kc + nv:-1] = self.WVT
        #: (L, kc + n_V, m) contact forces W lambda at [each wheelset's 12 element DOFs;
        #: vehicle DOFs], scattered onto the state by ``fidx``
        self.Wc = np.zeros((L, kc + nv, m))
        self.Wc[:, kc:] = self.cm.W_V
        self.fidx = np.zeros((L, kc + nv), dtype=np.intp)
        self.fidx[:, kc:] = np.arange(nv)
        #: flat indices into Z = [v~; u~; a0] (cidx) and X[:2] = [u; u'] (gidx_c) of the
        #: contact states
        self.cidx = np.zeros((L, 3 * kc + nv + 1), dtype=np.intp)
        self.cidx[:, 3 * kc:-1], self.cidx[:, -1] = 2 * n + np.arange(nv), n + lay.one
        self.gidx_c = np.zeros((L, 2 * kc + 2 * nv + 1), dtype=np.intp)
        self.gidx_c[:, 2 * kc:-1] = np.concatenate([np.arange(nv), n + np.arange(nv)])
        self.gidx_c[:, -1] = lay.one
        self.ar_m, self.kw = np.arange(m), cm.contact_wheelset

    def _path_bytes_per_step(self, K: int, m: int) -> int:
        return 8 * m * (6 * ELEMENT_DOFS * K + 3 * self.cm.n_V)  # Hc, Hg, Wc

    def _assemble(self, nt: int) -> None:
        """Per-step operators of the compact path (Eqs. A.1, A.3, A.9 and a = a0 + S^-1 W lambda),
        constant terms (F_V, rail profiles) in the column of the constant 1."""
        cm, lay = self.cm, self.lay
        n, m, K = lay.n, cm.n_lambda, len(cm.ws_axles)
        kc, ar, kw = ELEMENT_DOFS * K, self.ar_m, self.kw
        # the rows per contact (nt, m, 12) and (nt, 3, m, 12)
        W0 = self.W0ws.reshape(nt, K * MAX_CONTACTS, ELEMENT_DOFS)
        W1 = self.W1ws.reshape(nt, K * MAX_CONTACTS, ELEMENT_DOFS)
        R3 = self.R3ws.reshape(nt, 3, K * MAX_CONTACTS, ELEMENT_DOFS)
        if not self.all_valid:
            W0, W1, R3 = W0[:, self.valid], W1[:, self.valid], R3[:, :, self.valid]
        g = self.gidx_ws[:, :, None, :]  # (nt, K, 1, 12)
        self.cidx[:nt, :3 * kc] = (g + n * np.arange(3)[:, None]).reshape(nt, -1)
        self.gidx_c[:nt, :2 * kc] = (g + n * np.arange(2)[:, None]).reshape(nt, -1)
        Hc = self.Hc[:nt, :, :3 * kc].reshape(nt, m, K, 3, ELEMENT_DOFS)
        Hc[:, ar, kw] = R3.transpose(0, 2, 1, 3)
        self.Hc[:nt, :, -1] = self.exc[2]
        Hg = self.Hg[:nt, :, :2 * kc].reshape(nt, 2 * m, K, 2, ELEMENT_DOFS)
        Hg[:, ar, kw, 0] = Hg[:, m + ar, kw, 1] = -W0
        Hg[:, m + ar, kw, 0] = -cm.arc_rate * W1
        self.Hg[:nt, :m, -1], self.Hg[:nt, m:, -1] = -self.exc[0], -self.exc[1]
        self.fidx[:nt, :kc] = self.gidx_ws.reshape(nt, -1)
        Wc = self.Wc[:nt, :kc].reshape(nt, K, ELEMENT_DOFS, m)
        # bridge side of W = [W_V; -W_B^T] (Eq. 12); the indexed axes come first: (m, nt, 12)
        Wc[:, kw, :, ar] = -W0.transpose(1, 0, 2)


class _LargeOperators(_ContactOperators):
    """The large path's operators (:class:`_LargeLoop`): per wheelset over its element's
    gathered DOFs, and the bridge part of G from the rows' polynomials in the step."""

    BLOCK_STEPS = MAX_BLOCK_STEPS

    def __init__(self, cm: CoupledModel, lay: _Layout, blocks: _DenseBlocks | _ColumnCache,
                 G_V: np.ndarray, *, nm: NewmarkConstants, grid: TimeGrid) -> None:
        super().__init__(cm, lay, blocks, G_V, nm=nm, grid=grid)
        K, d, c = len(cm.ws_axles), ELEMENT_DOFS, MAX_CONTACTS
        #: with hunting and refinement: G^col and Gamma kept apart, G x formed as
        #: G_V x + Gamma (G^col (Gamma^T x)) (``_matvec``)
        self.split = self.tilted and not self.batched
        #: G_V per vehicle (``_matvec``: a batched product instead of the dense m x m one)
        lam_start = _vehicle_multiplier_starts(cm)
        self.G_V_blocks = _BlockDiagonal(G_V, lam_start, lam_start)
        #: the bridge part's pair blocks, kept from run to run: of G^T for refinement, of G
        #: for the batched inverse; with hunting those of the Gamma columns, of the transpose
        #: (G^col^T: the refinement's G^col as a Fortran-order view; ``_congruence`` returns
        #: the congruence of its input's transpose)
        self.pairs = _PairPolynomials(self.poly, blocks, c1=self.c1, c2=self.c2,
                                      xi_rate=cm.arc_rate * grid.dt / cm.segment_ds,
                                      transposed=not self.batched or self.tilted)
        #: the bridge part's buffer, reused from block to block (``_bridge_part_poly``)
        self._part_buffer = np.zeros(0)
        #: (steps of a block, ...) buffers of the per-block operators reused from block to
        #: block (``_buffer``): fresh ones cost their page faults every block
        shapes = {"rows": (K, 3, c, d), "R3k": (K, c, 3, d), "Dk": (K, 2 * c, 2 * d)}
        if self.tilted:  # the rows of the Gamma columns
            shapes["basis"] = (K, 3, c, d)
        self._buffers = {name: np.zeros((self.block,) + shape) for name, shape in shapes.items()}
        # ---- per block, with ``split`` (``_contact_matrices``)
        #: (nt, K_on, 3, 3) Gamma of the wheelsets on the deck and its transpose
        self.gamma_on = self.gammaT_on = np.zeros((0, 0, c, c))
        #: every wheelset on the deck and 3D: the multipliers are their padded contacts
        self.plain = True
        #: multiplier of each padded contact on the deck and contact on the deck of each
        #: multiplier (a zero appended to the vectors they index: ``_x_ext``, ``_w_ext``)
        self.pos_on = self.pos_m = np.zeros(0, dtype=np.intp)
        self._x_ext, self._w_ext = np.zeros(cm.n_lambda + 1), np.zeros(1)
        # ---- per block (``_assemble``)
        #: (nt, K, 3, 36) rows of c - B^T a0 over [v~; u~; a0] at each wheelset's DOFs
        self.R3k = np.zeros((0, K, c, 3 * d))
        #: (nt, K, 6, 24) drift rows [g; g'] over [u; u'] at each wheelset's DOFs (Eqs. A.1, A.3)
        self.Dk = np.zeros((0, K, 2 * c, 2 * d))
        #: flat state indices gathered by R3k (into [v~; u~; a0]) and Dk (into [u; u'])
        self.zidx = np.zeros((0, K, 3 * d), dtype=np.intp)
        self.xidx = np.zeros((0, K, 2 * d), dtype=np.intp)

    def _path_bytes_per_step(self, K: int, m: int) -> int:
        d = ELEMENT_DOFS  # R3k, Dk and their gather indices
        return 8 * K * (MAX_CONTACTS * 3 * d + 4 * MAX_CONTACTS * d + 5 * d)

    def _windows_per_block(self, K: int, m: int) -> int:
        """The windows (``window`` steps) nearest to what ``LARGE_BLOCK_BYTES`` holds at what a
        block step takes here: G (at most (3 K)^2, the bridge part itself), the rows (and
        their Gamma-column basis with hunting), R3k, Dk, their indices and the block history's
        states; at least one.  (The pair polynomials are kept from block to block: a block
        boundary costs only its fixed calls.)"""
        c, d = MAX_CONTACTS, ELEMENT_DOFS
        rows = (2 if self.tilted else 1) * 3 * K * c * d
        per_step = 8 * ((c * K) ** 2 + rows + K * (3 * c * d + 4 * c * d) + 3 * self.lay.n)
        per_step += 8 * 6 * K * d  # the gather indices (int64)
        steps = min(self.BLOCK_STEPS, self.grid.steps, LARGE_BLOCK_BYTES / max(per_step, 1))
        return max(1, round(steps / self.window))

    def _buffer(self, name: str, nt: int) -> np.ndarray:
        return self._buffers[name][:nt]

    def _contact_rows(self, W0: np.ndarray, W1: np.ndarray, W2: np.ndarray) -> None:
        """``R3k``, the rows of c - B^T a0 over [v~; u~; a0] at each wheelset's DOFs (nt, K,
        3, 36), written in place (the bridge part comes from the polynomials: no Bb returned).
        The same sums as the shared ``_contact_rows`` in one pass (its stack and transpose
        cost 69 us per step at 32 spans / 16 cars, this 38)."""
        nt, K, c, d = W0.shape
        R = self._buffer("R3k", nt)  # (nt, K, 3, [v~, u~, a0], 12)
        v = self.cm.arc_rate
        np.multiply(W1, 2 * v, out=R[:, :, :, 0])
        np.multiply(W2, v**2, out=R[:, :, :, 1])
        Bb = R[:, :, :, 2]
        np.multiply(W1, self.c1, out=Bb)
        Bb += W0
        Bb += self.c2 * W2
        self.R3k = R.reshape(nt, K, c, 3 * d)

    def _assemble(self, nt: int) -> None:
        """Per-wheelset operators of the large path over its element's gathered DOFs: the drift
        rows [g; g'] over [u; u'] (nt, K, 6, 24) (Eqs. A.1, A.3) and the flat state indices
        they and ``R3k`` gather."""
        n, d, c = self.lay.n, ELEMENT_DOFS, MAX_CONTACTS
        K = self.gidx_ws.shape[1]
        g = self.gidx_ws[:, :, None, :]
        self.zidx = (g + n * np.arange(3)[:, None]).reshape(nt, K, 3 * d)
        self.xidx = (g + n * np.arange(2)[:, None]).reshape(nt, K, 2 * d)
        D = self._buffer("Dk", nt)  # the zero block D[:, :, :c, d:] stays zero
        D[:, :, :c, :d] = self.W0ws
        D[:, :, c:, d:] = self.W0ws
        np.multiply(self.W1ws, self.cm.arc_rate, out=D[:, :, c:, :d])
        self.Dk = D

    def _bridge_part_of(self, e, x, on, Bb, W0, runs, *, transposed: bool,
                        gamma: np.ndarray | None = None) -> np.ndarray:
        """The bridge part from the pair polynomials (:class:`_PairPolynomials`), in the
        orientation they were built for (``pairs.transposed``: G^T for refinement, G for the
        batched inverse; with hunting those of the Gamma columns, G^col, the transpose's).
        With hunting and a batched inverse, the congruence of every step (``_congruence``);
        with refinement (``split``) G^col itself: ``_matvec`` applies Gamma to vectors."""
        part = self._bridge_part_poly(e[:, on], x[:, on], on, runs)
        if gamma is None or self.split:
            return part
        return self._congruence(part, gamma[:, on])

    def _bridge_part_poly(self, e: np.ndarray, x: np.ndarray, on: np.ndarray,
                          runs, *, pairs: _PairPolynomials | None = None,
                          buffer: str = "_part_buffer") -> np.ndarray:
        """``_bridge_part`` (nt, 3 K_on, 3 K_on) of the wheelsets ``on`` (elements ``e``,
        coordinates ``x`` (nt, K_on)) from the pair polynomials (``pairs``, default
        ``self.pairs``; written into the attribute named ``buffer``), run by run: moved to the
        run's first step, the blocks of the wheelsets that changed element formed afresh, then
        every step of the run at once; the rows and columns of the wheelsets on a transition
        (quintic rows) formed for the run alone, exactly as ``_RowPolynomials`` gives them.
        """
        pairs, poly = self.pairs if pairs is None else pairs, self.poly
        nt, K = e.shape
        c = MAX_CONTACTS
        # written into the previous block's buffer when it fits (that block's G is done with):
        # a fresh one per block cost its page faults, ~25 us per step at 32 spans / 16 cars
        size = nt * (c * K) ** 2
        buf = getattr(self, buffer)
        if buf.size < size:
            buf = np.empty(size)
            setattr(self, buffer, buf)
        out = buf[:size].reshape(nt, K, c, K, c)
        pairs.follow(on)
        if not K:
            return out.reshape(nt, 0, 0)
        xi = x / poly.length[e]
        for r0, r1 in runs:
            step = self.j0 + r0
            if (step - pairs.origin) * pairs.rho > PAIR_ORIGIN_SPAN:
                pairs.advance(step)
            pairs.update(e[r0], xi[r0], step)
            pairs.evaluate(r1 - r0, out[r0:r1], step)
            trans = np.flatnonzero(poly.on_transition(e[r0]))
            if len(trans):
                pairs.transition_blocks(e[r0], xi[r0], trans, r1 - r0, out[r0:r1])
        return out.reshape(nt, c * K, c * K)

    @staticmethod
    def _congruence(part: np.ndarray, gamma: np.ndarray) -> np.ndarray:
        """Gamma A^T Gamma^T of every step's ``part`` A (nt, 3 K, 3 K), Gamma block diagonal
        (``gamma`` (nt, K, 3, 3), Eq. 29): Gamma from the left, transpose, Gamma from the left
        (a few steps at a time: their matrices stay in cache through the three passes)."""
        nt, K, c = len(part), gamma.shape[1], MAX_CONTACTS
        res = np.empty((nt, c * K, c * K))
        for t0 in range(0, nt, CONGRUENCE_STEPS):
            g, n = gamma[t0:t0 + CONGRUENCE_STEPS], min(CONGRUENCE_STEPS, nt - t0)
            left = np.matmul(g, part[t0:t0 + n].reshape(n, K, c, c * K)).reshape(n, c * K, c * K)
            left = np.ascontiguousarray(left.transpose(0, 2, 1)).reshape(n, K, c, c * K)
            np.matmul(g, left, out=res[t0:t0 + n].reshape(n, K, c, c * K))
        return res

    def _contact_matrices(self, part: np.ndarray, on: np.ndarray, transposed: bool,
                          gamma: np.ndarray | None) -> None:
        """With hunting and refinement (``split``): ``G`` holds G^col's transpose of the
        wheelsets ``on`` (nt, 3 K_on, 3 K_on) and ``gamma_on``, ``gammaT_on`` their Gamma and
        its transpose (nt, K_on, 3, 3) per step; the maps between the valid contacts (the
        multipliers' order) and the padded contacts of the wheelsets on the deck
        (``_matvec``).  Otherwise the shared assembly."""
        if not self.split:
            super()._contact_matrices(part, on, transposed, gamma)
            return
        c, K, m = MAX_CONTACTS, len(self.cm.ws_axles), self.cm.n_lambda
        self.G = part
        self.gamma_on = gamma[:, on]
        self.gammaT_on = np.ascontiguousarray(self.gamma_on.transpose(0, 1, 3, 2))
        self.plain = self.all_valid and len(on) == K  # contacts = padded contacts on the deck
        rows_on = (c * on[:, None] + np.arange(c)).ravel()
        of_valid = np.full(c * K, m)  # padded contact -> multiplier (m: none, a zero)
        of_valid[self.valid] = np.arange(m)
        of_on = np.full(c * K, len(rows_on))  # padded contact -> contact on the deck (or a zero)
        of_on[rows_on] = np.arange(len(rows_on))
        self.pos_on, self.pos_m = of_valid[rows_on], of_on[self.valid]
        if len(self._w_ext) != len(rows_on) + 1:
            self._w_ext = np.zeros(len(rows_on) + 1)

    def _matvec(self, j: int):
        """x -> G x = G_V x + Gamma G^col Gamma^T x (``split``): Gamma block diagonal per
        wheelset (batched 3 x 3 products on vectors) around one matvec with G^col; the
        congruence is formed only for the preconditioner (``_matrix``)."""
        if not self.split:
            return super()._matvec(j)
        Gc, gam, gamT, G_V = self.G[j].T, self.gamma_on[j], self.gammaT_on[j], self.G_V_blocks
        n = len(gam)
        if self.plain:
            def matvec(x):
                y = np.matmul(gamT, x.reshape(n, MAX_CONTACTS, 1)).reshape(-1)
                w = np.matmul(gam, Gc.dot(y).reshape(n, MAX_CONTACTS, 1)).reshape(-1)
                w += G_V.matvec(x)
                return w
            return matvec
        pos_on, pos_m, xe, we = self.pos_on, self.pos_m, self._x_ext, self._w_ext

        def matvec(x):
            xe[:-1] = x
            y = np.matmul(gamT, xe[pos_on].reshape(n, MAX_CONTACTS, 1)).reshape(-1)
            we[:-1] = np.matmul(gam, Gc.dot(y).reshape(n, MAX_CONTACTS, 1)).reshape(-1)
            w = we[pos_m]
            w += G_V.matvec(x)
            return w
        return matvec

    def _matrix(self, j: int) -> np.ndarray:
        """G (m, m) of step ``j``; with ``split`` formed: G_V + the congruence of G^col."""
        if not self.split:
            return super()._matrix(j)
        res = self._congruence(self.G[j:j + 1], self.gamma_on[j:j + 1])[0]
        if not self.plain:
            full = np.zeros((len(res) + 1, len(res) + 1))
            full[:-1, :-1] = res
            res = full[np.ix_(self.pos_m, self.pos_m)]
        return res + self.G_V



def _bridge_loads(cm: CoupledModel, t: np.ndarray) -> np.ndarray | None:
    """(nt, n_B) prescribed axle loads on the bridge at times ``t``; None without loads."""
    if not len(cm.load_offset):
        return None
    return np.array([cm.bridge_load(ti)[:cm.n_B] for ti in t]).reshape(len(t), cm.n_B)



class _BlockDiagonal:
    """A block-diagonal matrix (one block per vehicle, Eq. 11) applied as one batched matmul
    when all blocks have the same shape (a uniform train), else as a sparse product.

    ``row_starts`` / ``col_starts`` partition rows and columns (vehicle DOFs or multipliers);
    with ``paired`` the columns are two halves, [v~ of every vehicle; u~ of every vehicle], each
    partitioned by ``col_starts``, and each block acts on its vehicle's part of both.
    """

    def __init__(self, M: np.ndarray, row_starts, col_starts, *, paired: bool = False) -> None:
        M = np.asarray(M, dtype=float)
        nb = len(row_starts) - 1
        halves = [np.asarray(col_starts)]
        if paired:
            halves.append(halves[0] + M.shape[1] // 2)
        blocks = [np.hstack([M[row_starts[i]:row_starts[i + 1], h[i]:h[i + 1]] for h in halves])
                  for i in range(nb)]
        self.sparse = sp.csr_matrix(M)
        # the batched path only for equal blocks that hold all of M (block diagonal indeed)
        uniform = nb > 0 and len({b.shape for b in blocks}) == 1
        whole = sum(np.count_nonzero(b) for b in blocks) == self.sparse.count_nonzero()
        self.stack = np.array(blocks) if uniform and whole else None
        if self.stack is not None:
            self.nb, self.q = nb, self.stack.shape[2]

    def matvec(self, x: np.ndarray) -> np.ndarray:
        """M x for x (columns,)."""
        if self.stack is None:
            return self.sparse @ x
        return np.matmul(self.stack, x.reshape(self.nb, self.q, 1)).reshape(-1)

    def matvec2(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """(M x_i)_i for two rows x (2, columns): returns (2, rows)."""
        if self.stack is None:
            y = (self.sparse @ x.T).T
        else:
            y = np.matmul(self.stack, x.reshape(2, self.nb, self.q, 1)).reshape(2, -1)
        if out is None:
            return y
        out[:] = y
        return out

    def matvec_pair(self, x: np.ndarray, out: np.ndarray) -> np.ndarray:
        """M [x_0; x_1] for x (2, half the columns), ``paired`` blocks."""
        if self.stack is None:
            out[:] = self.sparse @ x.reshape(-1)
        else:
            q = self.q // 2
            xb = x.reshape(2, self.nb, q).transpose(1, 0, 2).reshape(self.nb, self.q, 1)
            out[:] = np.matmul(self.stack, xb).reshape(-1)
        return out


def _vehicle_multiplier_starts(cm: CoupledModel) -> np.ndarray:
    """Start of each vehicle's multipliers (axles are in running order, vehicle by vehicle)."""
    starts = np.zeros(len(cm.vehicles) + 1, dtype=int)
    for a in cm.axles:
        starts[a.vehicle + 1] = max(starts[a.vehicle + 1], a.lam.stop)
    return np.maximum.accumulate(starts)

