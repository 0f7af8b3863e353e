"""One solver contract, a registry, and the immutable option objects.

A solver takes a :class:`~vbi_exudyn.specs.scenario.Scenario`, :class:`SolverOptions` (the
method and the step) and an :class:`OutputRequest` (what to record), and returns a
:class:`~vbi_exudyn.results.Result`.  The base class owns the public :meth:`Solver.run` (timing,
statistics); subclasses fill in one method, ``_integrate`` (scipy.integrate's OdeSolver pattern).
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

from vbi_exudyn.specs._validate import Problems

#: [s] default time step: the paper's 0.0001 s (Sec. 2.3, after Eq. 24)
DEFAULT_DT = 1e-4
#: Newmark average acceleration (trapezoidal rule): unconditionally stable, second order, no
#: numerical damping (Clough & Penzien [50])
AVERAGE_ACCELERATION = (0.25, 0.5)
STABILIZATIONS = ("none", "projection")


@dataclass(frozen=True, kw_only=True)
class SolverOptions:
    """The integration method and its step.

    Parameters
    ----------
    dt
        [s] time step.
    beta, gamma
        [-] Newmark parameters (default average acceleration, 1/4 and 1/2).
    stabilization
        "none" (the paper's acceleration-level constraint, Eq. 19) or "projection": after each
        step the wheelset coordinates are projected back onto the position- and velocity-level
        contact conditions (wheelsets are fully determined by their three contacts).
    progress
        Print progress of long runs to stderr.
    """

    dt: float = DEFAULT_DT  #: [s]
    beta: float = AVERAGE_ACCELERATION[0]  #: [-]
    gamma: float = AVERAGE_ACCELERATION[1]  #: [-]
    stabilization: str = "projection"  #: [-] "projection" (default) | "none"
    progress: bool = False  #: [-]

    def __post_init__(self) -> None:
        p = Problems("SolverOptions")
        p.positive("dt", self.dt)
        p.in_range("gamma", self.gamma, 0.0, 1.0)
        if not (0.0 < self.beta <= 0.5):
            p.add("beta", self.beta, "must lie in (0, 0.5]")
        if self.stabilization not in STABILIZATIONS:
            p.add("stabilization", self.stabilization, f"must be one of {STABILIZATIONS}")
        p.raise_if_any()


@dataclass(frozen=True, kw_only=True)
class OutputRequest:
    """What to record.

    Parameters
    ----------
    points
        [m] arc positions of the bridge points whose histories are kept; None = every midspan.
    every
        [-] keep every ``every``-th step (envelopes always use every step).
    """

    points: tuple[float, ...] | None = None  #: [m]
    every: int = 1  #: [-]

    def __post_init__(self) -> None:
        if self.points is not None:
            object.__setattr__(self, "points", tuple(float(s) for s in self.points))
        p = Problems("OutputRequest")
        p.positive_int("every", self.every)
        for i, s in enumerate(self.points or ()):
            p.non_negative(f"points[{i}]", s)
        p.raise_if_any()


class Solver(ABC):
    """A formulation of the vehicle-bridge problem.  Subclasses implement ``_integrate``."""

    name: ClassVar[str] = ""

    def __init__(self, scenario, options: SolverOptions, output: OutputRequest) -> None:
        self.scenario = scenario
        self.options = options
        self.output = output

    def run(self):
        """Integrate the scenario and return its :class:`~vbi_exudyn.results.Result`."""
        p = Problems("solve")
        length = self.scenario.bridge.length
        for i, s in enumerate(self.output.points or ()):
            if s > length:
                p.add(f"output.points[{i}]", s, f"must lie on the deck, 0 <= s <= {length:g} m")
        if self.options.dt > self.scenario.end_time:
            p.add("options.dt", self.options.dt, f"exceeds the run's duration "
                  f"{self.scenario.end_time:g} s; take a step of at most a fraction of it")
        p.raise_if_any()
        start = time.perf_counter()
        result = self._integrate()
        result.stats.wall_time = time.perf_counter() - start
        return result

    @abstractmethod
    def _integrate(self):
        """Build, integrate and fill a Result (stats.wall_time is set by ``run``)."""


SOLVERS: dict[str, type[Solver]] = {}


def register_solver(cls: type[Solver]) -> type[Solver]:
    """Class decorator adding a solver to :data:`SOLVERS` under its ``name``."""
    SOLVERS[cls.name] = cls
    return cls


def get_solver(name: str) -> type[Solver]:
    """The solver class registered as ``name``, or a ValueError listing the choices."""
    if name not in SOLVERS:
        raise ValueError(f"`solver` = {name!r}: unknown; choose one of {sorted(SOLVERS)}")
    return SOLVERS[name]
