"""Every quick case of the validation registry passes its stated tolerance (the same cases feed
``vbi-exudyn validate`` and its HTML report); a case registered as a known difference
(``expected_failure``) must stay outside its tolerance (strict: a pass would mean a change).

The formulation grid: its quick cases run here in the default
suite; the fast windows of issues 3 and 4 (vbi_exudyn.validation.cross.SMOOTH_GRID and EXCITED_GRID) run
in the default suite through tests/test_cross_validation*.py, so they are not repeated here;
the rest of the grid runs here under -m slow."""

from __future__ import annotations

from collections.abc import Mapping

import pytest

from vbi_exudyn.validation import cross
from vbi_exudyn.validation.registry import (
    CROSS_PREFIX,
    REGISTRY,
    CaseResult,
    Outcome,
    ValidationCase,
    run_cases,
)
from vbi_exudyn.validation.report import write_report

QUICK = [c for c in REGISTRY if c.quick]
#: grid cases the default suite runs through tests/test_cross_validation*.py
_IN_CROSS_TESTS = {CROSS_PREFIX + c.id for c in cross.SMOOTH_GRID + cross.EXCITED_GRID}
FULL = [c for c in REGISTRY if not c.quick and c.name not in _IN_CROSS_TESTS]


def test_registry_cases_are_documented():
    names = [c.name for c in REGISTRY]
    assert len(names) == len(set(names))
    for c in REGISTRY:
        assert c.kind in ("closed form", "literature", "formulation")
        assert c.source and c.quantity and c.why
        assert all(t > 0 for t in c.tolerances().values())
        assert c.expected_failure is None or c.expected_failure.strip()


def test_tolerance_reasons_are_physical_not_issue_numbers():
    """The report's tolerance column once read "issue 2", "issue 5 grid"; a user
    needs the physical reason."""
    import re

    for c in REGISTRY:
        for text in (c.why, c.source):
            assert not re.search(r"\bissue \d", text), f"{c.name}: {text!r}"


def test_formulation_grid_is_registered():
    """every grid case has a registry case with per-quantity tolerances; the quick
    subset covers straight, curved with excitations, the known difference and ten cars."""
    registered = {c.name: c for c in REGISTRY if c.kind == "formulation"}
    for case in cross.CONTACT_GRID:
        reg = registered[CROSS_PREFIX + case.id]
        assert isinstance(reg.tolerance, Mapping) and set(reg.tolerance) == set(case.quantities)
        assert reg.quick == (case.id in cross.QUICK)
        assert (reg.expected_failure is not None) == (case.id in cross.KNOWN_DIFFERENCES
                                                      or case.id in cross.REFUSED)
    quick = [cross.case_named(n) for n in cross.QUICK]
    assert any(c.vehicles == 10 for c in quick) and any(c.known_difference for c in quick)
    assert any(c.excited for c in quick) and any(c.radius == float("inf") for c in quick)


@pytest.mark.parametrize("case", QUICK, ids=[c.name for c in QUICK])
def test_registry_case(case):
    _check_case(case)


def _check_case(case):
    (res,) = run_cases(quick=case.quick, names=[case.name])
    assert res.outcome is not None, res.error_message
    print(case.name, res.verdict, res.outcome.detail)
    assert res.passed, f"{case.name}: {res.verdict}, error {res.outcome.error:.3e} vs " \
                       f"{res.tolerance:.1e} ({res.outcome.detail})"


@pytest.mark.slow  # the full-resolution cases (15-car Fig. 7 train: ~2 min, Fig. 9 spectrum)
@pytest.mark.parametrize("case", FULL, ids=[c.name for c in FULL])
def test_registry_case_full(case):
    _check_case(case)


def test_paper_sec3_cases_are_registered():
    """Paper Sec. 3 Figs. 6-9 each have a quick case; Figs. 7 and 9 also a full one."""
    quick = {c.name for c in QUICK}
    full = {c.name for c in FULL}
    assert {"half_car_3_modes_fig6", "train_2_cars_fig7_quick", "stiff_sprung_mass_curved_fig8",
            "load_pair_curved_vs_series_fig8", "impact_factor_spectrum_fig9"} <= quick
    assert {"train_15_cars_fig7", "impact_factor_spectrum_fig9_full"} <= full


def test_report_is_written(tmp_path):
    results = run_cases(names=["ss_beam_vertical_f1", "fryba_alpha_0.3"])
    page = write_report(results, tmp_path / "report.html").read_text()
    assert "2 of 2 cases pass" in page and "data:image/png;base64," in page


def test_known_difference_is_reported_as_such(tmp_path):
    """An expected failure outside its tolerance meets its expectation and shows as a known
    difference with its reason; inside its tolerance it is an unexpected pass (a change)."""
    tol = {"contact.normal": 2e-2, "bridge.vertical": 5e-3}

    def result(error):
        case = ValidationCase("demo", "formulation", "test", "per quantity", tol, "a demo source",
                              lambda: None, expected_failure="large roll")
        return CaseResult(case, Outcome(error, "detail", errors={"contact.normal": error,
                                                                  "bridge.vertical": 1e-3},
                                        worst="contact.normal"), 0.0)

    known, changed = result(6e-2), result(1e-2)
    assert known.verdict == "known difference" and known.passed
    assert known.tolerance == tol["contact.normal"]
    assert changed.verdict == "unexpected pass" and not changed.passed
    page = write_report([known], tmp_path / "report.html").read_text()
    assert "1 known difference" in page and "large roll" in page


def test_cross_check_raises_on_a_quantity_over_its_tolerance(monkeypatch):
    """cross.check raises (not asserts: python -O keeps it) naming the case and the quantity;
    within every tolerance it returns the run.  ``run`` is replaced by fixed ratios."""
    case = cross.SMOOTH_GRID[0]
    tol = case.tolerances
    over = {k: 0.5 * t for k, t in tol.items()}
    worst = next(iter(tol))
    over[worst] = 2.0 * tol[worst]
    for ratios in (over, {k: 0.5 * t for k, t in tol.items()}):
        monkeypatch.setattr(cross, "run", lambda c, *, fast, r=ratios: cross.CrossRun(
            case=c, reference=None, other=None, ratios=r))
        if ratios is over:
            with pytest.raises(cross.CrossValidationError, match=f"{case.id}: .*{worst}"):
                cross.check(case, fast=True)
        else:
            assert cross.check(case, fast=True).ratios == ratios
