r"""The paper's matrix-condensation scheme (Eqs. 19-24) integrated with Newmark, efficiently.

Newmark on the condensed Eq. (23) is solved in the contact space, step by step, without ever
forming an (n x n) matrix per step.  The parts, a file each:

* :mod:`.step` -- the condensed step (Eqs. 19-24 and A.9 derived and cited there) on both paths;
* :mod:`.operators` -- the contact-space operators of a block of steps (rows, G, its solve);
* :mod:`.polynomials` -- the bridge rows and the pair blocks of G as polynomials;
* :mod:`.bridge` -- the bridge solvers: banded, modal, the column cache of S_B^-1;
* :mod:`.laws` -- the contact law, one strategy object per run (rigid, Hertz);
* :mod:`.elastic` -- elastic contact's rows and Newton on both paths;
* :mod:`.creep` -- creep: the tangential rows released to the creep forces, the 31-DOF car's
  wheelset yaw (docs/creep.md);
* :mod:`.initial` -- the initial state and the projection onto the contact conditions;
* :mod:`.history` -- the block history and the recorded outputs;
* :mod:`.solver` -- :class:`CondensationSolver`: build (the compact or the large run), advance,
  finish.

The step count, time grid, recording cadence and progress are the base class's
(:mod:`vbi_exudyn.solvers.base`); the modal bridge is docs/condensation_modal.md, elastic
contact docs/elastic_contact.md.  The literal dense Eq. (23) lives in
:mod:`vbi_exudyn.solvers.dense` as the reference.
"""

from vbi_exudyn.solvers.condensation.bridge import (
    _BandedSolver,
    _ColumnCache,
    _DenseBlocks,
    _ModalSolver,
    _NaturalLU,
)
from vbi_exudyn.solvers.condensation.elastic import ElasticCompactOperators, ElasticLargeOperators
from vbi_exudyn.solvers.condensation.initial import (
    DENSE_AUGMENTED_MAX,
    constrained_accelerations,
    initial_state,
)
from vbi_exudyn.solvers.condensation.laws import LAWS, ContactLaw, HertzLaw, RigidLaw, contact_law
from vbi_exudyn.solvers.condensation.operators import (
    BATCH_INVERSE_MAX,
    _CompactOperators,
    _ContactOperators,
    _LargeOperators,
)
from vbi_exudyn.solvers.condensation.polynomials import _PairPolynomials, _RowPolynomials, _runs
from vbi_exudyn.solvers.condensation.solver import DENSE_PROPAGATION_MAX_DOF, CondensationSolver

__all__ = ["BATCH_INVERSE_MAX", "DENSE_AUGMENTED_MAX", "DENSE_PROPAGATION_MAX_DOF", "LAWS",
           "CondensationSolver", "ContactLaw", "ElasticCompactOperators", "ElasticLargeOperators",
           "HertzLaw", "RigidLaw", "_BandedSolver", "_ColumnCache", "_CompactOperators",
           "_ContactOperators", "_DenseBlocks", "_LargeOperators", "_ModalSolver", "_NaturalLU",
           "_PairPolynomials", "_RowPolynomials", "_runs", "constrained_accelerations",
           "contact_law", "initial_state"]
