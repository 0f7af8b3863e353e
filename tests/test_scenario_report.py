"""One scenario's HTML cross-validation report (vbi_exudyn.post.report), and the compare
floors it is judged with."""

from __future__ import annotations

import re

import numpy as np
import pytest

from vbi_exudyn import Bridge, Scenario, SprungMass, kmh, solve, table1_section
from vbi_exudyn.compare import compare, judging_floors
from vbi_exudyn.post.report import write_scenario_report


@pytest.fixture(scope="module")
def pair():
    """Two formulations of one small curved case: the condensed and the literal dense Eq. 23."""
    bridge = Bridge(spans=(30.0,), section=table1_section(), elements_per_span=4, radius=2500.0)
    sc = Scenario(bridge=bridge, train=SprungMass(body_mass=10000.0, stiffness=1e6,
                                                  damping=1e4, wheel_mass=1000.0),
                  speed=kmh(200), duration=0.1, name="report test")
    return sc, {"condensation": solve(sc, "condensation", dt=1e-3),
                "dense": solve(sc, "dense", dt=1e-3)}


def test_report_is_self_contained_and_complete(pair, tmp_path):
    sc, results = pair
    cmp = compare(results["condensation"], results["dense"], floors=judging_floors(
        results["condensation"]))
    fig = cmp.plot(tmp_path / "overlay.png")
    path = write_scenario_report(sc, results, [cmp], [(fig, "overlay")], tmp_path / "r.html")
    text = path.read_text()
    for heading in ("Scenario", "Runs", "Peak responses", "Safety and comfort",
                    "Cross-validation: dense against condensation", "Figures"):
        assert heading in text
    assert text.count("data:image/png;base64,") == 1
    assert not re.search(r"src=['\"](?!data:)", text), "the page refers to an outside file"
    assert "exudyn" in text and "numpy" in text  # the versions line
    assert "FAIL" not in text  # identical formulations: every quantity passes
    assert text.count("<tr class='pass'>") >= len(cmp.diffs)


def test_floors_judge_nearly_vanishing_quantities_on_their_scale(pair):
    _, results = pair
    ref = results["condensation"]
    floors = judging_floors(ref)
    assert floors["contact.tangential"] == pytest.approx(
        0.8 * np.max(ref.static_contact_forces[:, :2]))
    assert floors["bridge.radial"] == pytest.approx(
        1e-2 * np.max(np.abs(ref.bridge["vertical"])))
    plain = compare(ref, results["dense"])
    floored = compare(ref, results["dense"], floors={"bridge.radial": 1.0})
    d0, d1 = plain.diffs["bridge.radial"], floored.diffs["bridge.radial"]
    assert d1.max_abs == d0.max_abs and d1.reference_peak == 1.0
    assert d1.max_rel == pytest.approx(d0.max_abs)


def test_a_quantity_on_its_floor_prints_peak_floor_and_difference_in_units(pair):
    """The car-body lateral acceleration of the main job (peak 3.1 mm/s^2, the
    formulations 1.06 mm/s^2 apart) is judged on the 1 %-of-g floor, and the table says so."""
    from vbi_exudyn.compare import CARBODY_ACCELERATION_FLOOR, Comparison, QuantityDiff

    assert CARBODY_ACCELERATION_FLOOR == pytest.approx(0.0981)  # 1 % of g = 9.81 m/s^2
    d = QuantityDiff("carbody.lateral", 1.06e-3, 1.06e-3 / CARBODY_ACCELERATION_FLOOR,
                     CARBODY_ACCELERATION_FLOOR, 2e-2, peak=3.1e-3,
                     floor=CARBODY_ACCELERATION_FLOOR)
    assert d.on_floor and d.passed
    assert d.describe() == ("max difference 0.00106 m/s^2 = 1.08 % of the floor 0.0981 m/s^2 "
                            "(its peak 0.0031 m/s^2; the difference is 34.2 % of that), "
                            "tolerance 2 %")
    table = Comparison(t=np.zeros(1), reference={}, other={}, diffs={"carbody.lateral": d},
                       labels=("a", "b")).table()
    row = next(ln for ln in table.splitlines() if ln.startswith("car-body lateral acceleration"))
    assert row.split()[-8:] == ["0.0031", "0.0981", "0.00106", "1.08%", "2.0%", "yes", "(on",
                                "floor)"], row
    assert "car-body accelerations 2 % (of at least 1 % of g" in table


def test_the_html_comparison_table_carries_units(pair, tmp_path):
    sc, results = pair
    cmp = compare(results["condensation"], results["dense"])
    text = write_scenario_report(sc, results, [cmp], [], tmp_path / "r.html").read_text()
    for name in ("bridge vertical displacement [mm]", "normal contact force [kN]",
                 "car-body vertical acceleration [m/s^2]"):
        assert name in text, name
    assert "Tolerances: bridge 0.5 %" in text


def test_verdict_line_counts_groups_and_gives_each_known_cause_once():
    from vbi_exudyn.post.report import FAIL, KNOWN, PASS, Check, exit_status, failure_lines, verdict_line

    checks = [Check("a: limit", PASS, "worst 0.1", "code limits"),
              Check("a vs b: force (unfiltered)", KNOWN, "x = 1; y = 2", "cross", "impulses"),
              Check("a: wheel (unfiltered)", KNOWN, "min -3 kN", "contact", "impulses"),
              Check("a vs b: bridge", PASS, "0.1 %", "cross")]
    line = verdict_line(checks)
    assert line == ("verdict: PASS -- passed: code limits 1 of 1, cross 1 of 2, contact 0 of 1; "
                    "known differences: a vs b: force (unfiltered), a: wheel (unfiltered) -- "
                    "impulses"), line
    assert exit_status(checks) == 0
    checks.append(Check("b: limit", FAIL, "worst 0.9 > 0.8", "code limits"))
    assert verdict_line(checks).startswith("verdict: FAIL -- passed: code limits 1 of 2")
    assert "; 1 failed (one line each above);" in verdict_line(checks)
    assert failure_lines(checks) == ["  FAIL b: limit (worst 0.9 > 0.8)"]
    many = checks + [Check(f"c{i}: a long check name " * 3, FAIL, "worst 1e3 > 1 " * 5, "code limits")
                     for i in range(15)]
    assert len(verdict_line(many)) < len(verdict_line(checks)) + 10, "the line stays short"
    assert len(failure_lines(many)) == 16
    assert exit_status(checks) == 1


def _pair(raw_normal_rel):
    """A raw and a filtered comparison of two formulations: the bridge agrees in both, the
    normal contact force agrees filtered and differs by ``raw_normal_rel`` of its peak raw."""
    from vbi_exudyn.compare import Comparison, QuantityDiff

    def cmp(rel, cutoff):
        diffs = {"bridge.vertical": QuantityDiff("bridge.vertical", 1e-6, 1e-3, 1e-3, 5e-3,
                                                 peak=1e-3),
                 "contact.normal": QuantityDiff("contact.normal", rel * 8e4, rel, 8e4, 2e-2,
                                                peak=8e4)}
        return Comparison(t=np.zeros(1), reference={}, other={}, diffs=diffs,
                          labels=("condensation", "exudyn"), cutoff_hz=cutoff)

    return cmp(raw_normal_rel, None), cmp(1e-3, 50.0)


def test_raw_contact_disagreement_fails_unless_the_beam_end_kinks():
    """With the C1 rail an unfiltered contact-force difference beyond tolerance is a failure;
    only a train with planar vehicles or moving forces (kinked beam ends) makes it a known
    difference, with that cause."""
    from vbi_exudyn.post.report import FAIL, KINKED_BEAM_END, KNOWN, PASS, comparison_checks

    raw, filtered = _pair(0.5)
    status = {c.name: c.status for c in comparison_checks(raw, filtered)}
    assert status == {"exudyn vs condensation: bridge vertical displacement": PASS,
                      "exudyn vs condensation: normal contact force (unfiltered)": FAIL}, status
    known = comparison_checks(raw, filtered, kinked_end=True)
    assert [c.status for c in known] == [PASS, KNOWN] and known[1].why == KINKED_BEAM_END
    raw, filtered = _pair(1e-2)
    assert all(c.status == PASS for c in comparison_checks(raw, filtered))


def test_a_wheel_lift_in_one_formulation_only_fails():
    from types import SimpleNamespace

    from vbi_exudyn import Scenario, default_car3d, kmh, table1_bridge
    from vbi_exudyn.post.report import FAIL, PASS, lift_checks

    sc = Scenario(bridge=table1_bridge(radius=5000.0), train=default_car3d(), speed=kmh(300))
    on = np.full((5, 4, 2), 7e4)
    off = on.copy()
    off[2, 1, 0] = -1e3
    res = {"condensation": SimpleNamespace(normal_forces=on, scenario=sc),
           "exudyn": SimpleNamespace(normal_forces=off, scenario=sc)}
    (check,) = lift_checks(res)
    assert check.status == FAIL and "axle 2 right (exudyn only)" in check.detail, check
    res["exudyn"] = SimpleNamespace(normal_forces=on, scenario=sc)
    assert [c.status for c in lift_checks(res)] == [PASS]


def test_elastic_contact_checks_report_the_gap_law_and_the_lifts():
    """Under elastic contact a run's contact checks are the Hertz law and the lift intervals,
    not the rigid residual: the largest recorded gap equals (N_max / C_H)^(2/3) in both
    formulations on the main job (a gap 0.1 % off fails), and a hopping wheel is reported with
    its intervals, not as a failure."""
    import dataclasses
    import math

    from models.main_job import SCENARIO
    from vbi_exudyn import HertzContact, RailDefect, Scenario, SprungMass, kmh, solve, table1_bridge
    from vbi_exudyn.post.report import FAIL, PASS, contact_checks

    sc = dataclasses.replace(SCENARIO, bridge=table1_bridge(radius=5000.0, elements_per_span=10),
                             duration=0.02, contact=HertzContact())
    for solver in ("condensation", "exudyn"):
        r = solve(sc, solver, dt=1e-4)
        lift, law = contact_checks(solver, r)
        assert (lift.status, law.status) == (PASS, PASS), (lift, law)
        assert "no wheel lifted" in lift.detail
        off = dataclasses.replace(r, constraint_residual=1.001 * r.constraint_residual)
        assert contact_checks(solver, off)[1].status == FAIL
    veh = SprungMass(body_mass=10e3, stiffness=1e6, damping=1e4, wheel_mass=1e3)
    bump = RailDefect(position=10.0, length=1.0, depth=2e-3, kind="bump")
    hop = Scenario(bridge=table1_bridge(radius=math.inf, elements_per_span=10), train=veh,
                   speed=kmh(300), front_start=2.0, duration=0.15, defects=(bump,),
                   contact=HertzContact(coefficient=1e11))
    (lift,) = contact_checks("condensation", solve(hop, "condensation", dt=1e-4))
    assert lift.status == PASS and "lift interval" in lift.detail, lift
