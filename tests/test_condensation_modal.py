"""The condensation solver's modal bridge: ``SolverOptions(bridge="modal")``.

The modal bridge replaces S_B^-1 by Phi S_m^-1 Phi^T (``condensation._ModalSolver``): with every
mode kept it IS the FE bridge (an identity, to round-off), on both of the solver's paths and
with elastic contact; with fewer modes it is the Exudyn modal bridge's basis, so the
truncation changes both formulations' outputs alike (the cross-check of "the same basis").
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SPAN

from vbi_exudyn import (
    Bridge,
    HertzContact,
    Irregularities,
    Scenario,
    SolverOptions,
    Train,
    default_car3d,
    kmh,
    solve,
    table1_section,
)
from vbi_exudyn.specs.excitation import Hunting

#: [-] all modes kept: Phi S_m^-1 Phi^T = S_B^-1 in exact arithmetic; what separates the two is
#: the eigen-solver's round-off, measured (largest over bridge, contact forces, vehicle and deck
#: accelerations) 3.9e-13 / 1.2e-13 compact smooth / excited, 2.6e-14 large path, 1.7e-12
#: Hertz contact; the condensation identities' bound
FULL_BASIS_TOLERANCE = 1e-8
#: [-] the truncation's effect on the bridge seen by one formulation against the other's:
#: |(cond modal - cond FE) - (Exudyn modal - Exudyn FE)| / |cond modal - cond FE|.  Measured
#: (main job, 10 elements, 10 modes, 0.15 s): vertical 4.3e-4, radial 2.4e-3, torsion 2.7e-3,
#: against truncations of 1.2e-3 / 1.1e-2 / 4.9e-2 of the peaks and formulation differences of
#: 7e-5 / 2.3e-4 / 2.7e-3: what remains is the truncation's coupling with the formulations' own
#: difference.  A basis with the first mode swapped for the eleventh gives 8e2 / 5.9e-2 /
#: 2.3e-1, the second mode swapped 0.31 / 0.25 / 20 (the negative control below)
SAME_BASIS_TOLERANCE = 1e-2
#: [-] modes of the truncated basis in the same-basis check: few enough that the truncation
#: shows above the formulations' difference (bridge radial 1.1e-2 and torsion 4.9e-2 of the
#: peaks, against formulation differences of 2.3e-4 and 2.7e-3)
FEW_MODES = 10


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _small(*, excited: bool = False, contact="rigid", cars: int = 1, spans: int = 1,
           duration: float = 0.1):
    bridge = Bridge(spans=(SPAN,) * spans, section=table1_section(), elements_per_span=4,
                    radius=2500.0)
    extra = dict(irregularities=Irregularities(seed=2), hunting=Hunting(seed=3)) if excited else {}
    train = default_car3d() if cars == 1 else Train.uniform(default_car3d(), cars)
    return Scenario(bridge=bridge, train=train, speed=kmh(250), duration=duration,
                    contact=contact, front_start=10.0 if cars > 1 else 0.0, **extra)


def _n_dof(sc) -> int:
    from vbi_exudyn.assembly.coupled import CoupledModel

    return CoupledModel(sc).n_B


def _assert_same(a, b, tol=FULL_BASIS_TOLERANCE):
    for q in ("vertical", "radial", "torsion"):
        assert _rel(a.bridge[q], b.bridge[q]) < tol, q
    assert _rel(a.contact_forces, b.contact_forces) < tol
    assert _rel(a.vehicle_acceleration, b.vehicle_acceleration) < tol
    assert _rel(a.bridge_acceleration["vertical"], b.bridge_acceleration["vertical"]) < tol


@pytest.mark.parametrize("excited", [False, True])
def test_every_mode_kept_is_the_fe_bridge_on_the_compact_path(excited):
    sc = _small(excited=excited)
    fe = solve(sc, "condensation", dt=2e-4)
    modal = solve(sc, "condensation", options=SolverOptions(dt=2e-4, bridge="modal",
                                                            modes=_n_dof(sc)))
    _assert_same(modal, fe)
    assert modal.stats.options["bridge"] == "modal"
    assert modal.stats.options["modes"] == _n_dof(sc)
    assert fe.stats.options["bridge"] == "fe"


def test_every_mode_kept_is_the_fe_bridge_on_the_large_path(monkeypatch):
    """Five cars on two spans, forced onto the large path (column cache of Phi S_m^-1 Phi^T,
    banded solves replaced, refinement in a 60-multiplier contact space), excited."""
    from vbi_exudyn.solvers import condensation

    sc = _small(excited=True, cars=5, spans=2, duration=0.06)
    monkeypatch.setattr(condensation.solver, "DENSE_PROPAGATION_MAX_DOF", 0)
    fe = solve(sc, "condensation", dt=5e-4)
    modal = solve(sc, "condensation", options=SolverOptions(dt=5e-4, bridge="modal",
                                                            modes=_n_dof(sc)))
    assert condensation.BATCH_INVERSE_MAX < 3 * modal.contact_forces.shape[1]
    _assert_same(modal, fe)


def test_every_mode_kept_is_the_fe_bridge_with_elastic_contact():
    sc = _small(contact=HertzContact(), duration=0.05)
    fe = solve(sc, "condensation", dt=1e-4)
    modal = solve(sc, "condensation", options=SolverOptions(dt=1e-4, bridge="modal",
                                                            modes=_n_dof(sc)))
    _assert_same(modal, fe)


def test_truncation_converges_to_the_fe_bridge():
    """Fewer modes, larger difference; the difference is the truncation's (not zero, so the
    option is not the FE bridge in disguise)."""
    sc = _small(duration=0.15)
    fe = solve(sc, "condensation", dt=2e-4)
    errors = []
    for n in (4, 10, 20):
        r = solve(sc, "condensation", options=SolverOptions(dt=2e-4, bridge="modal", modes=n))
        errors.append(_rel(r.bridge["vertical"], fe.bridge["vertical"]))
    assert errors[0] > errors[1] > errors[2] > 0.0, errors


def test_the_truncation_is_the_same_in_both_formulations(section, monkeypatch):
    """The condensation and Exudyn modal bridges share one basis: the truncation moves both
    formulations' bridge responses alike, and a basis with one mode swapped does not."""
    from vbi_exudyn.solvers import condensation
    from vbi_exudyn.solvers.exudyn_solver import ExudynOptions

    bridge = Bridge(spans=(SPAN,), section=section, elements_per_span=10, radius=5000.0)
    sc = Scenario(bridge=bridge, train=default_car3d(), speed=kmh(300), duration=0.15)
    dt = 2e-4
    c_fe = solve(sc, "condensation", dt=dt)
    c_mod = solve(sc, "condensation", options=SolverOptions(dt=dt, bridge="modal",
                                                            modes=FEW_MODES))
    e_fe = solve(sc, "exudyn", options=ExudynOptions(dt=dt))
    e_mod = solve(sc, "exudyn", options=ExudynOptions(dt=dt, bridge="modal", modes=FEW_MODES))
    full = condensation.solver.modal_matrices

    def first_mode_swapped(fe, n):  # modes 2 .. n + 1: another basis of the same size
        phi, K, D = full(fe, n + 1)
        return phi[:, 1:], K[1:, 1:], D[1:, 1:]

    monkeypatch.setattr(condensation.solver, "modal_matrices", first_mode_swapped)
    c_other = solve(sc, "condensation", options=SolverOptions(dt=dt, bridge="modal",
                                                              modes=FEW_MODES))
    worst_other = 0.0
    for q in ("vertical", "radial", "torsion"):
        d_c = c_mod.bridge[q] - c_fe.bridge[q]
        d_e = e_mod.bridge[q] - e_fe.bridge[q]
        scale = float(np.max(np.abs(d_c)))
        assert scale > 0.0, q  # a truncation to see
        assert float(np.max(np.abs(d_c - d_e))) < SAME_BASIS_TOLERANCE * scale, q
        d_o = c_other.bridge[q] - c_fe.bridge[q]
        worst_other = max(worst_other, float(np.max(np.abs(d_o - d_e))) / scale)
    assert worst_other > SAME_BASIS_TOLERANCE  # the check can tell bases apart


def test_the_dense_reference_refuses_the_modal_bridge():
    with pytest.raises(ValueError) as info:
        solve(_small(), "dense", options=SolverOptions(bridge="modal"))
    message = str(info.value)
    assert "`solve.options.bridge` = 'modal'" in message
    assert "'condensation'" in message and "'exudyn'" in message


@pytest.mark.parametrize("kw, field", [({"bridge": "beams"}, "bridge"), ({"modes": 0}, "modes"),
                                       ({"modes": 2.5}, "modes")])
def test_bad_modal_options_are_named(kw, field):
    with pytest.raises(ValueError, match=f"`SolverOptions.{field}` = "):
        SolverOptions(**kw)


def test_more_modes_than_dofs_is_refused():
    sc = _small()
    with pytest.raises(ValueError, match=r"`options.modes` = 24: must lie in \[1, 23\]"):
        solve(sc, "condensation", options=SolverOptions(bridge="modal", modes=_n_dof(sc) + 1))


# ---------------------------------------------------------------- the default basis (cut-off)
#: [-] the issue's bound on every peak of the default modal bridge against the full FE's
#: (the same peaks within 0.5 %); the convergence study measured 1.1e-3 at the
#: default cut-off on the excited main job (deck radial; 200 Hz gives 4.4e-3 in the torsion)
DEFAULT_BASIS_PEAK_TOLERANCE = 5e-3


def test_the_default_basis_keeps_every_peak_of_the_excited_main_job():
    """models/modal_convergence.py's main-job case (the whole crossing) at the default cut-off:
    every peak a user reads within 0.5 % of the full FE's."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parents[1] / "models" / "modal_convergence.py"
    spec = importlib.util.spec_from_file_location("modal_convergence", path)
    study = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(study)
    name, sc, dt = study.cases()[0]
    fe = study.peaks(solve(sc, "condensation", dt=dt), sc)
    modal_result = solve(sc, "condensation", options=SolverOptions(dt=dt, bridge="modal"))
    modal = study.peaks(modal_result, sc)
    assert modal_result.stats.options["modes"] == study.modes_below(sc, 300.0)
    for key, value in fe.items():
        assert abs(modal[key] - value) <= DEFAULT_BASIS_PEAK_TOLERANCE * abs(value), key


def test_the_cut_off_chooses_every_mode_below_it():
    from vbi_exudyn.assembly.bridge_fe import BridgeFE
    from vbi_exudyn.assembly.bridge_matrices import modal_mode_count

    sc = _small()
    fe = BridgeFE(sc.bridge)
    f = fe.eigen(fe.n_dof).frequencies_hz
    cut = 0.5 * (f[5] + f[6])  # between the sixth and seventh mode
    assert modal_mode_count(fe, modes=None, cutoff_hz=cut) == 6
    r = solve(sc, "condensation", options=SolverOptions(dt=1e-3, bridge="modal",
                                                        modal_cutoff_hz=cut))
    assert r.stats.options["modes"] == 6
    with pytest.raises(ValueError, match=r"`options.modal_cutoff_hz` = 1.0: no FE mode below it"):
        modal_mode_count(fe, modes=None, cutoff_hz=1.0)


def test_modes_and_cut_off_together_are_refused():
    with pytest.raises(ValueError, match=r"`SolverOptions.modal_cutoff_hz` = 100.0: with `modes` "
                                         r"= 12 the basis is given twice"):
        SolverOptions(bridge="modal", modes=12, modal_cutoff_hz=100.0)
