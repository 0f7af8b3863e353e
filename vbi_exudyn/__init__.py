"""vbi-exudyn: 3D dynamic interaction between high-speed trains and straight or curved bridges.

A scenario script builds specs, runs a formulation and reads the result::

    from vbi_exudyn import Scenario, Train, solve, kmh, table1_bridge, default_car3d

    scenario = Scenario(bridge=table1_bridge(radius=5000.0),
                        train=Train.uniform(default_car3d(), 1), speed=kmh(300))
    result = solve(scenario, solver="condensation", dt=1e-4)
    result.bridge_displacement(15.0, "vertical"), result.contact_forces, result.derail_factor()

Three formulations behind one ``solve`` and one ``Result``:

- "condensation": the paper's (Dimitrakopoulos & Zeng 2015, Eqs. 19-24), the vehicle and contact
  unknowns condensed onto the bridge at every step;
- "dense": the same discrete equations assembled literally (Eq. 23), a reference for tests;
- "exudyn": an independent multibody model in Exudyn (rigid bodies, spring-dampers and moving
  contact constraints on the same FE bridge, or its modes); imports Exudyn only when run.

Axes, signs and units: the README's "Conventions" section; every spec field states its unit.
"""

from pathlib import Path as _Path

from vbi_exudyn import _checkout
from vbi_exudyn._version import __version__
from vbi_exudyn.api import solve
from vbi_exudyn.assembly.bridge_fe import BridgeFE, build_bridge, natural_frequencies
from vbi_exudyn.library.vehicles import VEHICLES, default_car3d, get_vehicle
from vbi_exudyn.results import Result, RunStats
from vbi_exudyn.solvers.base import SOLVERS, OutputRequest, Solver, SolverOptions, register_solver
from vbi_exudyn.specs.axles import AxleTable
from vbi_exudyn.specs.bridge import Bridge, RayleighDamping, Supports, TrackPosition, table1_bridge
from vbi_exudyn.specs.contact import HertzContact
from vbi_exudyn.specs.creep import CreepContact
from vbi_exudyn.specs.excitation import Hunting, Irregularities, RailDefect
from vbi_exudyn.specs.scenario import Scenario
from vbi_exudyn.specs.section import Section, table1_section
from vbi_exudyn.specs.train import Train
from vbi_exudyn.specs.vehicle import Car3D, HalfCar, MovingForce, SpringDamper, SprungMass
from vbi_exudyn.units import STANDARD_GRAVITY, kmh, to_kmh

# the repository's validation/ folder as vbi_exudyn.validation when run from a checkout
# (PYTHONPATH=<checkout>); an install maps it through pyproject's package-dir (_checkout.py)
_checkout.install(_Path(__file__).resolve().parent)

__all__ = [
    "SOLVERS", "STANDARD_GRAVITY", "VEHICLES", "AxleTable", "Bridge", "BridgeFE", "Car3D", "HalfCar",
    "CreepContact", "HertzContact", "Hunting", "RailDefect",
    "Irregularities", "MovingForce", "OutputRequest", "RayleighDamping", "Result", "RunStats", "Scenario",
    "Section", "Solver", "SolverOptions", "SpringDamper", "SprungMass", "Supports",
    "TrackPosition", "Train", "build_bridge", "default_car3d", "get_vehicle", "kmh",
    "natural_frequencies", "register_solver", "solve", "table1_bridge", "table1_section",
    "to_kmh", "__version__",
]
