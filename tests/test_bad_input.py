"""Invalid specs: every one gives ONE ValueError that names the field and the offending value.

Table-driven (sympy's system validation and scipy's ``_ivp.common`` checks are the models): each
row builds one invalid object and states the field as the specs write it in backticks,
``Owner.field``, and the value whose ``repr`` the message must show.  A spec with several
problems must report all of them in one error (``_validate.Problems``).
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

import pytest

from vbi_exudyn import (
    SOLVERS,
    Bridge,
    Car3D,
    HalfCar,
    Hunting,
    Irregularities,
    MovingForce,
    OutputRequest,
    RayleighDamping,
    Scenario,
    Section,
    SolverOptions,
    SpringDamper,
    SprungMass,
    Supports,
    TrackPosition,
    Train,
    default_car3d,
    kmh,
    solve,
    table1_bridge,
    table1_section,
)
from vbi_exudyn.solvers.exudyn_solver import ExudynOptions
from vbi_exudyn.specs.bridge import MAX_PLAUSIBLE_CANT
from vbi_exudyn.specs.scenario import MAX_BALANCED_CANT

#: [m] a radius so tight that the balanced cant at 400 km/h exceeds ``MAX_BALANCED_CANT``
TIGHT_RADIUS = 1000.0
#: [km/h] the speed used with it
FAST_KMH = 400.0

_SECTION = dict(E=28.25e9, A=7.73, Iy=74.42, Iz=7.84, J=15.65, mass_per_length=41.74e3, nu=0.2)
_SPRUNG = dict(body_mass=10e3, stiffness=1e6, damping=1e4, wheel_mass=500.0)
_HALF = dict(body_mass=40e3, body_pitch_inertia=2e6, wheel_mass=6e3, stiffness=5e5,
             damping=9e4, half_wheelbase=8.75)
_SPRING = dict(name="s", body_a="car", point_a=(0.0, 0.0, 0.0), body_b="bogie1",
               point_b=(0.0, 0.0, 0.0), stiffness=(1e5, 1e5, 1e5), damping=(0.0, 0.0, 0.0))


def _car() -> Car3D:
    return default_car3d()


def _scenario(**kw) -> Scenario:
    base = dict(bridge=table1_bridge(), train=_car(), speed=kmh(300))
    base.update(kw)
    return Scenario(**base)


def _balanced_phi() -> str:
    """The 'value' Scenario reports for a too-large balanced cant (track radius, Eq. 32)."""
    track_radius = TIGHT_RADIUS - table1_bridge().track.centre_offset
    phi = math.atan(kmh(FAST_KMH) ** 2 / (track_radius * 9.81))
    assert phi > MAX_BALANCED_CANT  # the case below really is too large
    return f"balanced = {phi:.3f} rad"


# (id, builder, field as written in backticks, offending value)
CASES = [
    # ---- Section
    ("section-negative-mass", lambda: Section(**{**_SECTION, "mass_per_length": -41.74e3}),
     "Section.mass_per_length", -41.74e3),
    ("section-zero-E", lambda: Section(**{**_SECTION, "E": 0.0}), "Section.E", 0.0),
    ("section-nu-too-large", lambda: Section(**{**_SECTION, "nu": 0.5}), "Section.nu", 0.5),
    ("section-nu-too-small", lambda: Section(**{**_SECTION, "nu": -1.2}), "Section.nu", -1.2),
    ("section-no-nu-no-G", lambda: Section(**{**_SECTION, "nu": None}), "Section.nu", None),
    ("section-G-inconsistent", lambda: Section(**{**_SECTION, "G": 1.0e10}), "Section.G", 1.0e10),
    # ---- Bridge
    ("bridge-zero-span", lambda: Bridge(spans=(30.0, 0.0), section=table1_section()),
     "Bridge.spans[1]", 0.0),
    ("bridge-negative-radius", lambda: table1_bridge(radius=-5000.0), "Bridge.radius", -5000.0),
    ("bridge-zero-radius", lambda: table1_bridge(radius=0.0), "Bridge.radius", 0.0),
    ("bridge-more-than-half-circle", lambda: table1_bridge(radius=5.0), "Bridge.radius", 5.0),
    ("bridge-zero-elements", lambda: table1_bridge(elements_per_span=0),
     "Bridge.elements_per_span", 0),
    ("bridge-cant-in-degrees", lambda: table1_bridge(cant=5.0), "Bridge.cant", 5.0),
    ("bridge-cant-just-implausible", lambda: table1_bridge(cant=-1.5 * MAX_PLAUSIBLE_CANT),
     "Bridge.cant", -1.5 * MAX_PLAUSIBLE_CANT),
    ("bridge-cant-unknown-word", lambda: table1_bridge(cant="banked"), "Bridge.cant", "banked"),
    ("bridge-section-wrong-type", lambda: Bridge(spans=(30.0,), section="C50"),
     "Bridge.section", "C50"),
    # ---- Supports, RayleighDamping, TrackPosition
    ("supports-negative-pier-spring", lambda: Supports(pier_horizontal_stiffness=-1e8),
     "Supports.pier_horizontal_stiffness", -1e8),
    ("damping-ratio-one", lambda: RayleighDamping(ratio=1.0), "RayleighDamping.ratio", 1.0),
    ("damping-same-modes", lambda: RayleighDamping(modes=(2, 2)), "RayleighDamping.modes", (2, 2)),
    ("damping-mode-zero", lambda: RayleighDamping(modes=(0, 1)), "RayleighDamping.modes", (0, 1)),
    ("track-rails-swapped", lambda: TrackPosition(e1=3.38, e2=1.88), "TrackPosition.e2", 1.88),
    ("track-unknown-side", lambda: TrackPosition(side="left"), "TrackPosition.side", "left"),
    ("track-height-nan", lambda: TrackPosition(h=math.nan), "TrackPosition.h", math.nan),
    # ---- vehicles
    ("sprung-negative-mass", lambda: SprungMass(**{**_SPRUNG, "body_mass": -10e3}),
     "SprungMass.body_mass", -10e3),
    ("sprung-negative-damping", lambda: SprungMass(**{**_SPRUNG, "damping": -1.0}),
     "SprungMass.damping", -1.0),
    ("halfcar-zero-wheelbase", lambda: HalfCar(**{**_HALF, "half_wheelbase": 0.0}),
     "HalfCar.half_wheelbase", 0.0),
    ("halfcar-negative-wheel-mass", lambda: HalfCar(**{**_HALF, "wheel_mass": -1.0}),
     "HalfCar.wheel_mass", -1.0),
    ("car3d-negative-mass", lambda: replace(_car(), car_mass=-34e3), "Car3D.car_mass", -34e3),
    ("car3d-zero-wheel-radius", lambda: replace(_car(), wheel_radius=0.0),
     "Car3D.wheel_radius", 0.0),
    ("car3d-bogies-overlap", lambda: replace(_car(), half_bogie_spacing=1.0),
     "Car3D.half_bogie_spacing", 1.0),
    ("car3d-inertia-two-values", lambda: replace(_car(), car_inertia=(7.5e4, 2.1e6)),
     "Car3D.car_inertia", (7.5e4, 2.1e6)),
    ("car3d-negative-primary-stiffness",
     lambda: replace(_car(), primary_stiffness=(10e6, -0.55e6, 5e6)),
     "Car3D.primary_stiffness[1]", -0.55e6),
    ("car3d-negative-half-gauge", lambda: replace(_car(), half_gauge=-0.75),
     "Car3D.half_gauge", -0.75),
    ("spring-same-body", lambda: SpringDamper(**{**_SPRING, "body_b": "car"}),
     "SpringDamper.body_b", "car"),
    ("spring-negative-stiffness",
     lambda: SpringDamper(**{**_SPRING, "stiffness": (-1e5, 1e5, 1e5)}),
     "SpringDamper.stiffness[0]", -1e5),
    ("spring-empty-name", lambda: SpringDamper(**{**_SPRING, "name": ""}), "SpringDamper.name", ""),
    ("force-negative-load", lambda: MovingForce(axle_loads=(1e5, -1e5), axle_spacings=(2.5,)),
     "MovingForce.axle_loads[1]", -1e5),
    ("force-spacing-count", lambda: MovingForce(axle_loads=(1e5, 1e5)),
     "MovingForce.axle_spacings", ()),
    ("force-zero-spacing", lambda: MovingForce(axle_loads=(1e5, 1e5), axle_spacings=(0.0,)),
     "MovingForce.axle_spacings[0]", 0.0),
    # ---- Train
    ("train-vehicles-touch", lambda: Train(vehicles=(_car(), _car()), gaps=(0.0,)),
     "Train.gaps[0]", 0.0),
    ("train-vehicles-overlap", lambda: Train.uniform(_car(), 2, gap=-2.0), "Train.gaps[0]", -2.0),
    ("train-no-vehicles", lambda: Train(vehicles=()), "Train.vehicles", ()),
    ("train-gap-count", lambda: Train(vehicles=(_car(), _car())), "Train.gaps", ()),
    ("train-uniform-zero-count", lambda: Train.uniform(_car(), 0), "Train.uniform.count", 0),
    # ---- Scenario
    ("scenario-zero-speed", lambda: _scenario(speed=0.0), "Scenario.speed", 0.0),
    ("scenario-negative-speed", lambda: _scenario(speed=-kmh(300)), "Scenario.speed", -kmh(300)),
    ("scenario-zero-duration", lambda: _scenario(duration=0.0), "Scenario.duration", 0.0),
    ("scenario-negative-tail", lambda: _scenario(tail=-0.5), "Scenario.tail", -0.5),
    ("scenario-zero-g", lambda: _scenario(g=0.0), "Scenario.g", 0.0),
    ("scenario-front-start-inf", lambda: _scenario(front_start=-math.inf),
     "Scenario.front_start", -math.inf),
    ("scenario-balanced-cant-too-large",
     lambda: _scenario(bridge=table1_bridge(radius=TIGHT_RADIUS, cant="balanced"),
                       speed=kmh(FAST_KMH)),
     "Scenario.bridge.cant", _balanced_phi()),
    ("scenario-half-gauge-mismatch", lambda: _scenario(train=replace(_car(), half_gauge=0.70)),
     "Scenario.train.vehicles[0].half_gauge", 0.70),
    ("scenario-rails-too-close-for-car",
     lambda: _scenario(bridge=table1_bridge(track=TrackPosition(e1=1.88, e2=3.0))),
     "Scenario.train.vehicles[0].half_gauge", 0.75),
    # ---- SolverOptions, OutputRequest, solve
    ("options-zero-dt", lambda: SolverOptions(dt=0.0), "SolverOptions.dt", 0.0),
    ("options-negative-dt", lambda: SolverOptions(dt=-1e-4), "SolverOptions.dt", -1e-4),
    ("options-beta-too-large", lambda: SolverOptions(beta=0.6), "SolverOptions.beta", 0.6),
    ("options-gamma-one", lambda: SolverOptions(gamma=1.0), "SolverOptions.gamma", 1.0),
    ("options-unknown-stabilization", lambda: SolverOptions(stabilization="baumgarte"),
     "SolverOptions.stabilization", "baumgarte"),
    ("output-every-zero", lambda: OutputRequest(every=0), "OutputRequest.every", 0),
    ("output-negative-point", lambda: OutputRequest(points=(15.0, -1.0)),
     "OutputRequest.points[1]", -1.0),
    ("solve-negative-dt", lambda: solve(_scenario(), dt=-1e-4), "SolverOptions.dt", -1e-4),
    ("solve-unknown-solver", lambda: solve(_scenario(), solver="nope"), "solver", "nope"),
    # ---- gaps found by reviewing the specs (each once accepted or unclear)
    ("scenario-bridge-not-a-bridge", lambda: _scenario(bridge="x"), "Scenario.bridge", "x"),
    ("scenario-train-not-a-vehicle", lambda: _scenario(train="x"), "Scenario.train", "x"),
    ("train-vehicle-not-a-vehicle", lambda: Train(vehicles=("x",)), "Train.vehicles[0]", "x"),
    ("train-gap-not-a-number", lambda: Train(vehicles=(_car(), _car()), gaps=("a",)),
     "Train.gaps", ("a",)),
    ("moving-force-load-not-a-number", lambda: MovingForce(axle_loads=("a",)),
     "MovingForce.axle_loads[0]", "a"),
    ("damping-ratio-not-a-number", lambda: RayleighDamping(ratio="a"), "RayleighDamping.ratio", "a"),
    ("bridge-spans-a-string", lambda: Bridge(spans="abc", section=table1_section()),
     "Bridge.spans", "abc"),
    ("scenario-train-past-the-bridge", lambda: _scenario(front_start=1000.0),
     "Scenario.front_start", 1000.0),
    ("scenario-track-beyond-centre",
     lambda: _scenario(bridge=Bridge(spans=(5.0,), section=table1_section(), radius=2.0,
                                     track=TrackPosition(side="inner")), train=SprungMass(**_SPRUNG)),
     "Scenario.bridge.radius", 2.0),
    ("track-rails-of-two-tracks", lambda: TrackPosition(e1=-50.0, e2=50.0), "TrackPosition.e2", 50.0),
    ("scenario-speed-bool", lambda: _scenario(speed=True), "Scenario.speed", True),
    ("solve-point-off-the-deck", lambda: solve(_scenario(), output=OutputRequest(points=(100.0,))),
     "solve.output.points[0]", 100.0),
    ("solve-dt-longer-than-run", lambda: solve(_scenario(duration=1e-3), dt=1.0),
     "solve.options.dt", 1.0),
]


#: an internal constant's name (``MAX_PLAUSIBLE_CANT``), which no message may show a user
_CONSTANT_NAME = re.compile(r"\b[A-Z][A-Z0-9]*_[A-Z0-9_]+\b")


def _problem_lines(message: str) -> list[str]:
    """The problems of a ``Problems`` error (lines after the header), or the whole message."""
    lines = message.split("\n")
    return [ln.strip() for ln in lines[1:]] if lines[0].startswith("invalid ") else [message]


@pytest.mark.parametrize(("build", "field", "value"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_one_error_names_field_and_value(build, field, value):
    with pytest.raises(ValueError) as info:
        build()
    message = str(info.value)
    problems = _problem_lines(message)
    assert len(problems) == 1, f"expected one problem, got {len(problems)}:\n{message}"
    if message.startswith("invalid "):
        assert re.match(r"invalid \S+ \(1 problem\):", message), message
    assert problems[0].startswith(f"`{field}` = {value!r}:"), (
        f"message should start with `{field}` = {value!r}:\n{message}")
    assert not _CONSTANT_NAME.search(message), f"an internal constant name in:\n{message}"


def test_case_ids_are_unique_and_table_is_large():
    ids = [c[0] for c in CASES]
    assert len(set(ids)) == len(ids)
    assert len(ids) >= 24


def test_three_problems_reported_together():
    with pytest.raises(ValueError) as info:
        SprungMass(body_mass=-10e3, stiffness=0.0, damping=-1.0)
    message = str(info.value)
    assert message.startswith("invalid SprungMass (3 problems):"), message
    problems = _problem_lines(message)
    assert len(problems) == 3, message
    for field, value in (("body_mass", -10e3), ("stiffness", 0.0), ("damping", -1.0)):
        assert any(p.startswith(f"`SprungMass.{field}` = {value!r}:") for p in problems), message


def test_three_problems_across_bridge_fields():
    with pytest.raises(ValueError) as info:
        Bridge(spans=(30.0, -30.0), section=table1_section(), elements_per_span=0, cant=10.0)
    message = str(info.value)
    assert message.startswith("invalid Bridge (3 problems):"), message
    for needle in ("`Bridge.spans[1]` = -30.0:", "`Bridge.elements_per_span` = 0:",
                   "`Bridge.cant` = 10.0:"):
        assert needle in message, message


def test_unknown_solver_lists_the_registered_ones():
    with pytest.raises(ValueError) as info:
        solve(_scenario(), solver="nope")
    message = str(info.value)
    assert "`solver` = 'nope'" in message
    assert {"condensation", "dense"} <= set(SOLVERS)
    for name in SOLVERS:
        assert repr(name) in message, f"{name!r} missing from: {message}"


def test_dt_and_options_together_is_refused():
    with pytest.raises(ValueError, match=r"`dt` and `options` given together"):
        solve(_scenario(), dt=1e-4, options=SolverOptions())


# ---------------------------------------------------------------- mistakes a user makes
# Each of these once gave a bare TypeError, a MemoryError deep in a solver, an internal
# constant name, or ran on without a word.  (id, builder, fragments the message must hold)
_RING = dict(spans=(30.0,), section=table1_section(), radius=10.0, elements_per_span=20)
USER_MISTAKES = [
    ("misspelt-speed", lambda: _scenario(sped=83.0, speed=83.0),
     ["`Scenario.sped` = 83.0: unknown keyword; did you mean `speed`?"]),
    ("misspelt-cant", lambda: Bridge(spans=(30.0,), section=table1_section(), cnt=0.1),
     ["`Bridge.cnt` = 0.1: unknown keyword; did you mean `cant`?", "(Bridge takes spans, section, radius,"]),
    ("speed-as-string", lambda: _scenario(speed="300"),  # 300 m/s is implausible: km/h meant
     ["`Scenario.speed` = '300': must be a number [m/s], not the string '300'",
      "for km/h write speed=kmh(300)"]),
    ("plausible-speed-as-string", lambda: _scenario(speed="80"),
     ["`Scenario.speed` = '80': must be a number [m/s], not the string '80': write speed=80"]),
    ("dt-as-string", lambda: SolverOptions(dt="1e-4"),
     ["`SolverOptions.dt` = '1e-4': must be a number [s]"]),
    ("mass-with-unit", lambda: replace(_car(), car_mass="34 t"),
     ["`Car3D.car_mass` = '34 t': must be a number [kg], not a string"]),
    ("positional-arguments", lambda: Scenario(table1_bridge(), _car(), 83.0),
     ["keywords only", "Scenario(bridge=Bridge(...), train=Car3D(...), speed=83.0)"]),
    ("speed-forgotten", lambda: Scenario(bridge=table1_bridge(), train=_car()),
     ["`Scenario.speed` is missing: give speed=... [m/s]"]),
    ("misspelt-every", lambda: OutputRequest(evry=10), ["did you mean `every`?"]),
    ("misspelt-hunting", lambda: Hunting(amplitud=3e-3), ["did you mean `amplitude`?"]),
    ("misspelt-spectrum", lambda: Irregularities(spectum="german_low"),
     ["did you mean `spectrum`?"]),
    ("misspelt-exudyn-option", lambda: ExudynOptions(bridge_model="modal"),
     ["`ExudynOptions.bridge_model`", "did you mean `bridge`?"]),
    ("cant-in-degrees", lambda: table1_bridge(cant=5.0),
     ["must be <= 0.2 rad", "radians", "degrees or mm?"]),
    ("too-many-harmonics", lambda: Irregularities(n_terms=10**8),
     ["`Irregularities.n_terms` = 100000000: must be <= 100,000", "repeats only after"]),
    ("speed-1e5", lambda: _scenario(speed=1e5),
     ["`Scenario.speed` = 100000.0: must be <= 1000 m/s", "use kmh(...)"]),
    ("ten-metre-circle", lambda: _scenario(bridge=Bridge(**_RING)),
     ["`Scenario.bridge.radius` = 10.0: too tight for train.vehicles[0]", "10.2 m from its centre",
      "a radius >= 102 m"]),
    ("dt-1e-9", lambda: solve(_scenario(), dt=1e-9),
     ["run refused", "GiB of histories", "OutputRequest(every=", "larger dt (now 1e-09 s)"]),
    ("duration-1e6", lambda: solve(_scenario(duration=1e6)),
     ["run refused", "10,000,000,000 steps", "days", "shorter window"]),
    ("thousand-cars", lambda: solve(_scenario(train=Train.uniform(_car(), 1000))),
     ["run refused", "the run would take"]),
]


@pytest.mark.filterwarnings("ignore:Train of")
@pytest.mark.parametrize(("build", "fragments"), [c[1:] for c in USER_MISTAKES],
                         ids=[c[0] for c in USER_MISTAKES])
def test_user_mistake_is_one_clear_value_error(build, fragments):
    with pytest.raises(ValueError) as info:
        build()
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} missing from:\n{message}"
    assert not _CONSTANT_NAME.search(message), f"an internal constant name in:\n{message}"


def test_user_mistakes_table_is_large():
    assert len(USER_MISTAKES) >= 12


@pytest.mark.parametrize("spec", [Bridge, Section, Supports, RayleighDamping, TrackPosition,
                                  Scenario, Train, MovingForce, SprungMass, HalfCar, Car3D,
                                  SpringDamper, Irregularities, Hunting, SolverOptions,
                                  OutputRequest, ExudynOptions], ids=lambda c: c.__name__)
def test_every_spec_names_an_unknown_keyword_and_its_fields(spec):
    """The shared check (specs._validate.Spec), not per-class copies: every spec refuses an
    unknown keyword with the package's ValueError (still a TypeError for old callers)."""
    with pytest.raises(ValueError) as info:
        spec(not_a_field=1)
    assert isinstance(info.value, TypeError)
    assert f"`{spec.__name__}.not_a_field` = 1: unknown keyword" in str(info.value)


def test_a_train_of_a_thousand_cars_is_warned_about():
    with pytest.warns(UserWarning, match=r"Train of 1000 vehicles is \d+ m long"):
        Train.uniform(_car(), 1000)


def test_km_h_given_as_m_s_is_warned_about():
    with pytest.warns(UserWarning, match=r"was km/h meant\? use kmh") as record:
        _scenario(speed=300.0)
    assert record[0].filename == __file__  # the user's line, not the spec's (warn_user)


def test_several_bad_specs_are_collected_in_one_list():
    from vbi_exudyn.specs._validate import collecting, is_invalid

    with collecting() as errors:
        bridge = Bridge(spans=(30.0,), section=table1_section(), cnt=0.1)
        car = replace(_car(), car_mass=-1.0)
        sc = Scenario(bridge=bridge, train=car, speed=-3.0, durration=1.0)
    assert is_invalid(bridge) and is_invalid(car) and is_invalid(sc)
    text = "\n".join(errors)
    assert len(errors) == 3, text
    for needle in ("`Bridge.cnt`", "`Car3D.car_mass` = -1.0", "`Scenario.durration`",
                   "`Scenario.speed` = -3.0"):
        assert needle in text, text
