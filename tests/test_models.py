"""Finds every scenario script in models/ and runs its quick variant (DOLFINx's demo test).

Each script exposes ``main(argv)`` accepting ``--quick`` and ``--out`` and asserts its own claims;
the full-resolution runs are under the slow marker.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

MODELS = sorted(p for p in (Path(__file__).parents[1] / "models").glob("*.py")
                if not p.name.startswith("_") and "def main(" in p.read_text())


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(f"models_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses under postponed annotations look their module up
    spec.loader.exec_module(mod)
    return mod


def test_there_are_scenario_scripts():
    assert {p.stem for p in MODELS} >= {"main_job", "radius_sweep", "multispan", "speed_study"}


@pytest.mark.parametrize("path", MODELS, ids=[p.stem for p in MODELS])
def test_scenario_script_quick(path, tmp_path):
    argv = ["--quick", "--out", str(tmp_path)]
    if path.stem == "main_job":  # the quick main job runs the fast formulation only
        argv += ["--solvers", "condensation"]
    _load(path).main(argv)
    assert any(tmp_path.glob("*.png")), "the script wrote no figure"


@pytest.mark.slow
@pytest.mark.parametrize("path", MODELS, ids=[p.stem for p in MODELS])
def test_scenario_script_full(path, tmp_path):
    _load(path).main(["--out", str(tmp_path)])


def test_a_claim_that_fails_stops_the_script_under_python_O_too():
    """The scripts check their claims with explicit raises (SystemExit naming the claim and the
    numbers), not asserts: a multispan result whose first span never rises fails the uplift
    claim; one that sags and rises passes it."""
    check = _load(next(p for p in MODELS if p.stem == "multispan"))._check_claims

    class Fake:
        def __init__(self, v1):
            self.bridge = {"vertical": np.column_stack([v1, v1]),
                           "radial": np.ones((v1.size, 2))}

    sag = np.array([0.0, -1e-3, -2e-3, -1e-3, 0.0])
    with pytest.raises(SystemExit, match="multispan: claim not met: 1 car.*sag and then rise"):
        check({(1, 2500.0): Fake(sag), (1, 20000.0): Fake(sag)}, (2500.0, 20000.0), (1,))
    rise = np.append(sag, 5e-4)
    radial_grows = Fake(rise)
    radial_grows.bridge["radial"] *= 2.0
    check({(1, 2500.0): radial_grows, (1, 20000.0): Fake(rise)}, (2500.0, 20000.0), (1,))


def test_viaduct_indices_and_cross_window(tmp_path):
    """models/viaduct.py, on its quick viaduct (4 spans, 2 cars): the per-car
    indices are post.safety's worst values split by car (their maxima over the cars equal the
    whole-train checks), the deck-acceleration envelope's peak is the EN check's worst, and the
    condensation solver agrees with the Exudyn modal bridge on a window with the whole train on
    the deck within the grid's tolerances (cross_window raises otherwise)."""
    from vbi_exudyn.post.eurocode import deck_acceleration_check
    from vbi_exudyn.post.safety import safety_checks

    viaduct = _load(Path(__file__).parents[1] / "models" / "viaduct.py")
    run = viaduct.main(["--quick", "--out", str(tmp_path)])
    cars, result = run["cars"], run["result"]
    assert [r["car"] for r in cars] == [0, 1]
    worst = {c.name.split(" (")[0].split(" [")[0]: c.worst for c in safety_checks(result)}
    for key, name in (("derail_factor", "derail factor"), ("offload_factor", "offload factor"),
                      ("carbody_vertical_m_s2", "car-body vertical acceleration"),
                      ("carbody_lateral_m_s2", "car-body lateral acceleration")):
        assert max(r[key] for r in cars) == pytest.approx(worst[name], rel=1e-12), key
    assert run["deck_acceleration"].max() == pytest.approx(
        deck_acceleration_check(result).value, rel=1e-12)
    case = viaduct.Viaduct(spans=viaduct.QUICK["spans"], cars=viaduct.QUICK["cars"],
                           elements=viaduct.QUICK["elements"])
    pairs = viaduct.cross_window(case)
    assert set(pairs) == {"condensation fe vs exudyn modal", "condensation modal vs exudyn modal",
                          "condensation fe vs condensation modal"}
    for ratios in pairs.values():
        assert set(ratios) >= {"bridge.vertical", "contact.normal"}
