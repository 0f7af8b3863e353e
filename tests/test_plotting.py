"""Figures (post/plotting.py): what a reader relies on is on the figure --
physical names and units on every axis, every series drawn, the filter named, one line per
vehicle, tolerance bands and the verdict on comparison figures."""

from __future__ import annotations

import copy
import re

import numpy as np
import pytest
from conftest import straight_bridge

from vbi_exudyn import Scenario, SolverOptions, SprungMass, solve
from vbi_exudyn.compare import compare
from vbi_exudyn.post import plotting


@pytest.fixture(scope="module")
def result(section):
    sc = Scenario(bridge=straight_bridge(section, elements=6),
                  train=SprungMass(body_mass=20e3, stiffness=2e6, damping=2e4, wheel_mass=1.5e3),
                  speed=30.0)
    return solve(sc, options=SolverOptions(dt=1e-3))


@pytest.fixture
def figures(monkeypatch):
    """The figures the plotting functions would save, kept open for inspection."""
    kept = []

    def keep(fig, path):
        kept.append(fig)
        return path

    monkeypatch.setattr(plotting, "_save", keep)
    return kept


def _drawn_axes(fig):
    return [a for a in fig.axes if a.axison and a.lines]


def _assert_labelled(fig):
    """Every drawn axis names a quantity and carries a unit in brackets on both axes."""
    for a in _drawn_axes(fig):
        for label in (a.get_xlabel(), a.get_ylabel()):
            assert "[" in label and "]" in label, f"axis label without a unit: {label!r}"
            assert not re.search(r"[a-z]\.[a-z]", label), f"internal name as a label: {label!r}"


def test_comparison_figure_names_quantities_units_band_and_verdict(result, figures):
    other = copy.deepcopy(result)
    other.bridge["vertical"] = result.bridge["vertical"] * 1.01  # 1 % > 0.5 %: fails
    cmp = compare(result, other, quantities=["bridge.vertical", "contact.normal"])
    plotting.plot_comparison(cmp, "unused.png", bridge_points=result.bridge_points)
    fig, = figures
    _assert_labelled(fig)
    head = fig._suptitle.get_text()
    assert "FAIL" in head and "bridge vertical displacement" in head and "raw" in head
    diff_axes = fig.axes[1::2]
    assert all(a.patches for a in diff_axes), "no tolerance band"
    titles = [a.get_title() for a in diff_axes]
    assert "FAIL" in titles[0] and "pass" in titles[1]
    assert "mm" in titles[0] and "kN" in titles[1]


def test_comparison_figure_names_its_filter(result, figures):
    plotting.plot_comparison(compare(result, result, cutoff_hz=20.0), "unused.png")
    head = figures[0]._suptitle.get_text()
    assert "PASS" in head and "low-pass filtered at 20 Hz" in head


def test_vehicle_figure_draws_every_series_with_its_own_style(result, figures):
    other = copy.deepcopy(result)
    plotting.plot_vehicle_response({"condensation": result, "exudyn": other}, "unused.png")
    fig, = figures
    _assert_labelled(fig)
    for a in _drawn_axes(fig):
        styles = {(ln.get_linestyle(), ln.get_linewidth()) for ln in a.lines}
        assert len(styles) == 2, a.get_title()  # both series, distinguishable when they coincide
        assert a.get_legend() is not None
    titles = " ".join(a.get_title() for a in fig.axes)
    assert f"low-pass {plotting.INDEX_FILTER_HZ:g} Hz" in titles and "raw" in titles


def test_vehicle_figure_shows_a_lifting_wheel_as_a_gap_and_says_so(result, figures):
    lifted = copy.deepcopy(result)
    lifted.contact_forces = result.contact_forces.copy()
    lifted.contact_forces[len(result.t) // 2, 0, 0] = -1.0
    plotting.plot_vehicle_response({"a": result, "b": lifted}, "unused.png")
    fig, = figures
    derail = next(a for a in fig.axes if a.get_title().startswith("derail"))
    assert len(derail.lines) == 2  # the lifting result is drawn, not dropped
    assert np.isnan(derail.lines[1].get_ydata()).any()
    assert any("wheel lift" in t.get_text() for t in derail.texts)
