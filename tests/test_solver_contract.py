"""The solver contract: what the base class owns, and the one Newmark step.

* options a formulation does not read are refused, naming the option, the value and the
  solvers that read it; every option is read by some solver;
* the step count and the time grid (exact multiples give no extra step; the recorded times are
  the grid's);
* the Newmark step against its closed form (undamped oscillator, average acceleration: a
  rotation by 2 arctan(omega h / 2) per step);
* the condensation models own their attributes: nothing is first assigned after ``__init__``,
  on the compact path as on the large one.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import SPAN

from vbi_exudyn import (
    Bridge,
    Hunting,
    OutputRequest,
    Scenario,
    SolverOptions,
    Train,
    default_car3d,
    kmh,
    solve,
)
from vbi_exudyn.solvers.base import SOLVERS, TimeGrid, step_count
from vbi_exudyn.solvers.exudyn_solver import ExudynOptions
from vbi_exudyn.solvers.newmark import NewmarkStep, newmark_constants

#: [-] closed-form Newmark step: 200 steps of round-off on values of order 1
NEWMARK_ROUND_OFF = 1e-12


def _scenario(section, *, radius=5000.0, duration=0.01):
    bridge = Bridge(spans=(SPAN,), section=section, elements_per_span=4, radius=radius)
    return Scenario(bridge=bridge, train=default_car3d(), speed=kmh(300), duration=duration)


# ---------------------------------------------------------------- options a solver does not read
@pytest.mark.parametrize("solver, options, field, value, readers", [
    ("exudyn", SolverOptions(beta=0.3), "beta", 0.3, ["'condensation'", "'dense'"]),
    ("exudyn", SolverOptions(gamma=0.6, beta=0.3), "gamma", 0.6, ["'condensation'", "'dense'"]),
    ("exudyn", ExudynOptions(stabilization="none"), "stabilization", "none",
     ["'condensation'", "'dense'"]),
    ("condensation", ExudynOptions(jacobian_interval=3), "jacobian_interval", 3, ["'exudyn'"]),
    ("dense", ExudynOptions(bridge="modal"), "bridge", "modal", ["'condensation'", "'exudyn'"]),
    ("dense", SolverOptions(modes=12), "modes", 12, ["'condensation'", "'exudyn'"]),
])
def test_an_option_the_solver_does_not_read_is_refused(section, solver, options, field, value,
                                                       readers):
    with pytest.raises(ValueError) as info:
        solve(_scenario(section), solver, options=options)
    message = str(info.value)
    assert f"`solve.options.{field}` = {value!r}: the {solver!r} solver does not read it" in message
    for r in readers:
        assert r in message, message


def test_the_dense_reference_refuses_projection(section):
    with pytest.raises(ValueError) as info:
        solve(_scenario(section), "dense", options=SolverOptions(stabilization="projection"))
    message = str(info.value)
    assert "`solve.options.stabilization` = 'projection'" in message
    assert "'condensation'" in message


def test_every_problem_is_reported_at_once(section):
    with pytest.raises(ValueError) as info:
        solve(_scenario(section), "exudyn", options=ExudynOptions(beta=0.3, gamma=0.6))
    message = str(info.value)
    assert "`solve.options.beta`" in message and "`solve.options.gamma`" in message, message


def test_every_option_is_read_by_some_solver_and_reads_name_real_fields():
    fields = {f.name for f in dataclasses.fields(ExudynOptions)}
    read = set().union(*(cls.reads for cls in SOLVERS.values()))
    assert read <= fields, read - fields
    from vbi_exudyn.solvers.base import BASE_OPTIONS
    assert fields - BASE_OPTIONS <= read, fields - BASE_OPTIONS - read


def test_defaults_run_on_every_solver_and_stabilization_resolves(section):
    sc = _scenario(section, duration=2e-3)
    for name in ("condensation", "dense"):
        r = solve(sc, name, options=SolverOptions(dt=5e-4))
        expected = "projection" if name == "condensation" else "none"
        assert r.stats.options["stabilization"] == expected, name


# ---------------------------------------------------------------- the time grid
def test_step_count_exact_multiple_gives_no_extra_step():
    assert 0.0015 / 3e-4 > 5  # 5.000000000000001: the round-off the rule is for
    assert step_count(0.0015, 3e-4) == 5
    assert 0.3 / 1e-4 < 3000  # 2999.9999999999995
    assert step_count(0.3, 1e-4) == 3000
    assert step_count(0.20001, 1e-4) == 2001
    assert step_count(1e-4, 1e-4) == 1


def test_recorded_times_are_the_grid(section):
    sc = _scenario(section, duration=0.0101)
    r = solve(sc, options=SolverOptions(dt=5e-4), output=OutputRequest(every=3))
    grid = TimeGrid(dt=5e-4, steps=step_count(sc.end_time, 5e-4), every=3)
    assert grid.steps == 21 and grid.samples == 8
    steps = np.arange(grid.steps + 1)
    np.testing.assert_array_equal(r.t, grid.times(steps[grid.recorded(steps)]))
    assert r.stats.steps == grid.steps


# ---------------------------------------------------------------- the one Newmark step
class _Oscillator(NewmarkStep):
    """u'' + omega^2 u = 0: the accelerations of the predictors, S a = -K u~ (C = 0)."""

    def __init__(self, omega, h):
        super().__init__(newmark_constants(h, 0.25, 0.5), 1)
        self.k = omega**2

    def _accelerations(self, j):
        self.Z[2] = -self.k * self.Z[1] / self.nm.effective(1.0, 0.0, self.k)

    def _end_step(self, j, X):
        pass


def test_newmark_step_is_a_rotation_by_the_closed_form_angle():
    """Average acceleration on an undamped oscillator (trapezoidal rule): (u, u'/omega) turns by
    theta = 2 arctan(omega h / 2) per step (Hughes, The Finite Element Method, Sec. 9.3)."""
    omega, h, n = 2 * math.pi * 3.0, 0.01, 200
    osc = _Oscillator(omega, h)
    X = np.zeros((n + 1, 3, 1))
    X[0, 0] = 1.0
    X[0, 2] = -omega**2
    osc.run_block(X, n)
    theta = 2 * math.atan(omega * h / 2)
    k = np.arange(n + 1)
    np.testing.assert_allclose(X[:, 0, 0], np.cos(k * theta), atol=NEWMARK_ROUND_OFF)
    np.testing.assert_allclose(X[:, 1, 0] / omega, -np.sin(k * theta), atol=NEWMARK_ROUND_OFF)


# ---------------------------------------------------------------- models own their attributes
@pytest.mark.parametrize("path", ["compact", "large", "large-hunting"])
def test_condensation_models_assign_nothing_after_init(section, monkeypatch, path):
    from vbi_exudyn.solvers import condensation

    sc = _scenario(section, radius=2500.0, duration=0.02)
    if path.startswith("large"):  # four cars: 48 multipliers, G solved by refinement
        monkeypatch.setattr(condensation.solver, "DENSE_PROPAGATION_MAX_DOF", 0)
        sc = dataclasses.replace(sc, train=Train.uniform(default_car3d(), 4), front_start=40.0,
                                 hunting=Hunting() if path == "large-hunting" else None)
    solver = condensation.CondensationSolver(sc, SolverOptions(dt=5e-4), OutputRequest())
    run = solver._build()
    expected = {"compact": condensation._CompactOperators,
                "large": condensation._LargeOperators,
                "large-hunting": condensation._LargeOperators}[path]
    assert type(run.ops) is expected
    assert run.ops.batched == (path == "compact")
    before = {name: set(vars(obj)) for name, obj in
              (("ops", run.ops), ("loop", run.loop), ("hist", run.hist))}
    step = 1
    while step <= solver.grid.steps:
        step = solver._advance(run, step)
    for name, obj in (("ops", run.ops), ("loop", run.loop), ("hist", run.hist)):
        assert set(vars(obj)) == before[name], (name, set(vars(obj)) ^ before[name])
    if path.startswith("large"):
        assert run.ops.refactorisations > 0  # the refinement's state was exercised
        assert run.ops.split == (path == "large-hunting")


@pytest.mark.parametrize("path", ["compact", "large"])
@pytest.mark.parametrize("law", ["rigid", "hertz"])
def test_condensation_contact_law_is_one_object_chosen_once(section, monkeypatch, path, law):
    """The condensation run's contact law is picked by name once (laws.contact_law) and builds
    that law's operators and step on either path; the rigid law has no gap rows, Hertz's are
    its normal rows (contacts 0, 1 of every 3D wheelset), never projected."""
    from vbi_exudyn import HertzContact
    from vbi_exudyn.solvers import condensation
    from vbi_exudyn.solvers.condensation import elastic, laws, operators, step

    sc = _scenario(section, duration=0.005)  # R = 5000 m: every rigid wheel load positive
    if law == "hertz":
        sc = dataclasses.replace(sc, contact=HertzContact())
    if path == "large":
        monkeypatch.setattr(condensation.solver, "DENSE_PROPAGATION_MAX_DOF", 0)
    run = condensation.CondensationSolver(sc, SolverOptions(dt=5e-4), OutputRequest())._build()
    assert condensation.CondensationSolver.contact_laws == tuple(laws.LAWS) == ("rigid", "hertz")
    assert type(run.law) is {"rigid": laws.RigidLaw, "hertz": laws.HertzLaw}[law]
    ops = {("rigid", "compact"): operators._CompactOperators,
           ("rigid", "large"): operators._LargeOperators,
           ("hertz", "compact"): elastic.ElasticCompactOperators,
           ("hertz", "large"): elastic.ElasticLargeOperators}[law, path]
    assert type(run.ops) is ops
    if path == "large":
        assert type(run.loop) is {"rigid": step._LargeLoop, "hertz": elastic.ElasticLargeLoop}[law]
    m = run.cm.n_lambda
    gaps = [] if law == "rigid" else [k for k in range(m) if k % 3 < 2]  # one 3D car: 4 x 3 rows
    np.testing.assert_array_equal(run.law.gaps, gaps)
    np.testing.assert_array_equal(run.hist.gaps, gaps)
