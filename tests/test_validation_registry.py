"""Every quick case of the validation registry passes its stated tolerance (the same cases feed
``vbi-exudyn validate`` and its HTML report)."""

from __future__ import annotations

import pytest

from validation.registry import REGISTRY, run_cases
from validation.report import write_report

QUICK = [c for c in REGISTRY if c.quick]


def test_registry_cases_are_documented():
    names = [c.name for c in REGISTRY]
    assert len(names) == len(set(names))
    for c in REGISTRY:
        assert c.kind in ("closed form", "literature", "formulation")
        assert c.source and c.quantity and c.why and c.tolerance > 0


@pytest.mark.parametrize("case", QUICK, ids=[c.name for c in QUICK])
def test_registry_case(case):
    (res,) = run_cases(names=[case.name])
    assert res.outcome is not None, res.error_message
    assert res.passed, f"{case.name}: error {res.outcome.error:.3e} > {case.tolerance:.1e} " \
                       f"({res.outcome.detail})"


def test_report_is_written(tmp_path):
    results = run_cases(names=["ss_beam_vertical_f1", "fryba_alpha_0.3"])
    page = write_report(results, tmp_path / "report.html").read_text()
    assert "2 of 2 cases pass" in page and "data:image/png;base64," in page
