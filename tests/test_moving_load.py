"""The moving-load path (solvers/moving_load.py): exact recurrences, the load tables, the one
Result, the automatic choice, and its accuracy against the step-by-step FE path.

* the recurrence against scipy.signal.lsim with first-order-hold input (an independent exact
  discretisation of the same ODE under linear interpolation) and against the closed-form step
  response at a coarse step (exact whatever w h);
* the modal forces equal Phi^T of the FE load vector the condensation solver applies
  (CoupledModel.bridge_load), and the pseudo-static responses the recorder's, to round-off;
* the Result: the condensation solver's fields, shapes and signs; ``solve`` chooses the path
  for trains of moving forces and the step-by-step solver otherwise or when named;
* against the condensation solver on the full FE bridge at dt = 2e-4 s, every peak the EN check
  reads (en1991.check.case_summary) within the issue's 0.5 %: short trains of HSLM-A1 axles on
  the Table 1 span straight and curved and on three continuous spans (default suite), the
  HSLM-A trains at their peaks (slow).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.signal import lsim

from vbi_exudyn import (
    Bridge,
    MovingForce,
    OutputRequest,
    Scenario,
    SolverOptions,
    default_car3d,
    kmh,
    solve,
    table1_bridge,
    table1_section,
)
from vbi_exudyn.assembly.coupled import CoupledModel
from vbi_exudyn.en1991.check import Layout, case_summary, scenario_of
from vbi_exudyn.library.vehicles import hslm_a
from vbi_exudyn.solvers import moving_load as ml
from vbi_exudyn.specs.axles import AxleTable

#: [-] the recurrence against lsim and the closed form: both exact, round-off of ~1e3 steps
EXACT = 1e-10
#: [-] load vectors and pseudo-static responses: one definition, summed in another order
ROUND_OFF = 1e-12
#: [-] the issue's accuracy: every peak the EN check reads within 0.5 % of the FE path
ACCURACY = 5e-3
#: [s] the FE reference's step (the issue's)
FE_DT = 2e-4
#: [-] axles of the short trains of the default suite: HSLM-A1's power car and first coaches
SHORT_AXLES = 14


def _short_train(axles: int = SHORT_AXLES) -> MovingForce:
    full = AxleTable.from_vehicle(hslm_a(1))
    return AxleTable(positions=full.positions[:axles], loads=full.loads[:axles],
                     name=f"HSLM-A1 first {axles} axles").to_moving_force()


# ----------------------------------------------------------------------------- recurrence
def test_the_recurrence_is_lsim_with_linear_interpolation():
    w, d, h = np.array([25.0, 70.0, 300.0]), np.array([0.5, 3.0, 60.0]), 2e-3
    rec = ml.exact_recurrence(w, d, h)
    rng = np.random.default_rng(1)
    f = np.cumsum(rng.normal(size=(400, 3)), axis=0)
    f[0] = [1.0, 0.0, 2.0]  # loads on the deck at t = 0 (the start term)
    q, a = ml.modal_response(rec, f)
    t = np.arange(len(f)) * h
    for m in range(3):
        A = np.array([[0.0, 1.0], [-w[m] ** 2, -d[m]]])
        _, y, x = lsim((A, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))),
                       f[:, m], t, X0=[0.0, 0.0], interp=True)
        acc = f[:, m] - d[m] * x[:, 1] - w[m] ** 2 * x[:, 0]
        assert np.abs(q[:, m] - y).max() <= EXACT * np.abs(y).max()
        assert np.abs(a[:, m] - acc).max() <= EXACT * np.abs(acc).max()


#: [-] the closed-form recurrence against the matrix exponential of Van Loan's augmented
#: system, relative to each matrix's largest entry: the closed form cancels in A^-1 (E - I) for
#: a slow mode (relative round-off ~ eps / (w h)^2; measured 2.2e-12 at w h = 3e-4)
CLOSED_FORM = 1e-10


@pytest.mark.parametrize("h", [1e-4, 2e-3, 0.1])
def test_the_closed_form_recurrence_is_van_loans_exponential(h):
    w = np.concatenate([2 * np.pi * np.geomspace(0.5, 300.0, 25), [10.0, 10.0, 10.0]])
    # light damping, then critical (d = 2 w), nearly critical and overdamped
    d = np.concatenate([0.04 * w[:25], [20.0, 19.999999, 40.0]])
    rec = ml.exact_recurrence(w, d, h)
    for m in range(w.size):
        aug = np.zeros((4, 4))
        aug[0, 1], aug[1, 0], aug[1, 1], aug[1, 2], aug[2, 3] = 1.0, -w[m] ** 2, -d[m], 1.0, 1.0
        X = sla.expm(aug * h)
        E, Gf, Gs = X[:2, :2], X[:2, 2], X[:2, 3]
        for got, want in ((rec.E[m], E), (rec.G0[m], Gf - Gs / h), (rec.G1[m], Gs / h)):
            assert np.abs(got - want).max() <= CLOSED_FORM * np.abs(want).max()


@pytest.mark.parametrize("wh", [0.05, 0.5, 2.0])
def test_the_recurrence_is_exact_for_a_step_at_any_step_size(wh):
    w, zeta = 30.0, 0.05
    h = wh / w
    t = np.arange(200) * h
    f = np.ones((len(t), 1))
    f[0] = 0.0  # the force ramps from 0 to 1 over the first step, then holds
    q, _ = ml.modal_response(ml.exact_recurrence(np.array([w]), np.array([2 * zeta * w]), h), f)
    wd = w * math.sqrt(1 - zeta**2)

    def ramp(tau):  # response to f = tau (tau >= 0) from rest
        tau = np.maximum(tau, 0.0)
        s, c = np.sin(wd * tau), np.cos(wd * tau)
        e = np.exp(-zeta * w * tau)
        return (tau - 2 * zeta / w + e * (2 * zeta / w * c + (2 * zeta**2 - 1) / wd * s)) / w**2

    ref = (ramp(t) - ramp(t - h)) / h  # the linear ramp over [0, h], then the constant
    assert np.abs(q[:, 0] - ref).max() <= EXACT * np.abs(ref).max()


# ----------------------------------------------------------------------------- load tables
@pytest.mark.parametrize("radius", [math.inf, 2500.0])
def test_the_modal_forces_are_phi_transposed_of_the_fe_load_vector(radius):
    bridge = table1_bridge(radius=radius, elements_per_span=6)
    sc = Scenario(bridge=bridge, train=_short_train(6), speed=kmh(200), duration=0.4)
    cm = CoupledModel(sc)
    model = ml.MovingLoadModel(bridge, ml.Outputs.every_quantity((15.0,)), modes=10)
    grid = ml.TimeGrid(dt=0.02, steps=20, every=1)
    hist = ml.crossing_of(model, sc, ml._axles(sc), grid)
    phi = np.asarray(cm.fe.eigen(10).shapes)
    ref = np.array([phi.T @ cm.bridge_load(t)[:-1] for t in hist.t])
    assert np.abs(hist.modal_force - ref).max() <= ROUND_OFF * np.abs(ref).max()


@pytest.fixture(scope="module")
def pair():
    """A moving-force pair over a curve: the moving-load path and the condensation solver."""
    sc = Scenario(bridge=table1_bridge(radius=2500.0, elements_per_span=4),
                  train=MovingForce(axle_loads=(1.2e5, 1.2e5), axle_spacings=(2.5,)),
                  speed=kmh(100), duration=0.05)
    opt = SolverOptions(dt=1e-3)
    return sc, solve(sc, options=opt), solve(sc, "condensation", options=opt)


def test_solve_chooses_the_moving_load_path_for_moving_forces(pair):
    sc, auto, step = pair
    assert auto.stats.solver == "moving_load" and step.stats.solver == "condensation"
    assert "moving forces" in auto.stats.options["chosen_for"]
    car = dataclasses.replace(sc, train=default_car3d())
    assert ml.choose_solver(car, SolverOptions()) == "condensation"
    assert ml.choose_solver(sc, SolverOptions(stabilization="none")) == "condensation"
    assert ml.choose_solver(sc, SolverOptions(dt=1e-3, modes=8)) == "moving_load"


def test_the_moving_load_solver_refuses_vehicles_with_dofs():
    sc = Scenario(bridge=table1_bridge(elements_per_span=4), train=default_car3d(),
                  speed=kmh(100), duration=0.01)
    with pytest.raises(ValueError, match="MovingForce only"):
        solve(sc, "moving_load", dt=1e-3)
    # refused with the call's other problems, before the run estimate and the model
    with pytest.raises(ValueError) as err:
        solve(sc, "moving_load", options=SolverOptions(dt=1e-3, beta=0.3))
    assert "`solve.scenario.train`" in str(err.value) and "options.beta" in str(err.value)


def test_the_result_has_the_condensation_solvers_fields_and_shapes(pair):
    _, a, b = pair
    for f in dataclasses.fields(a):
        if f.name in ("scenario", "stats"):
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, dict):
            assert set(x) == set(y), f.name
            for k in x:
                assert np.shape(x[k]) == np.shape(y[k]), (f.name, k)
        else:
            assert np.shape(x) == np.shape(y), f.name
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.axle_mass, b.axle_mass)
    np.testing.assert_array_equal(a.static_contact_forces, b.static_contact_forces)
    np.testing.assert_allclose(a.bridge_frequencies, b.bridge_frequencies, rtol=1e-9)
    for q in ("vertical", "radial", "torsion"):
        ref = np.abs(b.pseudo_static[q]).max()
        assert np.abs(a.pseudo_static[q] - b.pseudo_static[q]).max() <= ROUND_OFF * ref, q


def test_the_same_signs_as_the_condensation_solver(pair):
    _, a, b = pair
    for q in ("vertical", "radial", "torsion"):
        i = np.argmax(np.abs(b.bridge[q][:, 0]))
        assert np.sign(a.bridge[q][i, 0]) == np.sign(b.bridge[q][i, 0]), q


# ----------------------------------------------------------------------------- accuracy
def _peaks_both(bridge, train, speed_kmh):
    sc = scenario_of(bridge, train, speed_kmh)
    out = OutputRequest(points=Layout.of(bridge).points)
    fe = solve(sc, "condensation", options=SolverOptions(dt=FE_DT), output=out)
    mine = solve(sc, options=SolverOptions(dt=FE_DT), output=out)
    assert mine.stats.solver == "moving_load"
    return case_summary(mine, sc), case_summary(fe, sc)


#: the outputs the check reads
READ = ("deck_acc", "phi_dyn", "static_deflection", "deflection", "twist_mm")


@pytest.mark.parametrize("bridge, speed", [
    (table1_bridge(radius=math.inf, elements_per_span=10), 262.0),
    (table1_bridge(radius=5000.0, elements_per_span=10), 262.0),
    (Bridge(spans=(20.0, 25.0, 20.0), section=table1_section(), radius=math.inf,
            elements_per_span=8), 230.0),
], ids=["straight", "curved", "three-spans"])
def test_every_peak_the_check_reads_within_half_a_percent_of_the_fe(bridge, speed):
    mine, fe = _peaks_both(bridge, _short_train(), speed)
    for k in READ:
        assert abs(mine[k] / fe[k] - 1.0) <= ACCURACY, (k, mine[k], fe[k])


@pytest.mark.slow
@pytest.mark.parametrize("k, speed", [(1, 261.875), (4, 313.0), (10, 394.375)])
@pytest.mark.parametrize("radius", [math.inf, 5000.0])
def test_hslm_trains_at_their_peaks_within_half_a_percent_of_the_fe(k, speed, radius):
    mine, fe = _peaks_both(table1_bridge(radius=radius), hslm_a(k), speed)
    for key in READ:
        assert abs(mine[key] / fe[key] - 1.0) <= ACCURACY, (key, mine[key], fe[key])


@pytest.mark.slow
def test_an_hslm_train_on_eight_continuous_spans_within_half_a_percent_of_the_fe():
    bridge = Bridge(spans=(32.0,) * 8, section=table1_section(), radius=math.inf)
    mine, fe = _peaks_both(bridge, hslm_a(4), 300.0)
    for key in READ:
        assert abs(mine[key] / fe[key] - 1.0) <= ACCURACY, (key, mine[key], fe[key])
