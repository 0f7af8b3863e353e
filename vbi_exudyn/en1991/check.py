"""The EN 1991-2 dynamic check of a railway bridge under moving loads, as one call.

``run_check(En1991Check(bridge=..., max_speed_kmh=350))`` crosses the bridge with HSLM-A1..A10
(EN 1991-2 Annex E) and any other trains of axle loads (``specs.axles.AxleTable``, e.g. from
CSV files) at every speed of the EN 1991-2 6.4.6.2 grid -- from ``min_speed_kmh`` to 1.2 x the
maximum line speed in ``step_kmh`` steps, refined at every peak of each train's resonance
curves to ``refine_kmh`` (``post.eurocode.refine_speeds``, with the resonance speeds n0 D / i
of EN 1991-2 6.4.6.3 as candidates) -- on the moving-load path (``solvers.moving_load``: exact
modal recurrences, no FE time stepping), and reads for every case

* the peak deck vertical acceleration, frequencies up to max(30 Hz, 1.5 f1, f3) (EN 1990
  A2.4.4.2.1(4)P), at the midspan and quarter points of every span, against 3.5 m/s^2
  (ballasted) or 5 m/s^2 (direct fastened track);
* the deck twist over 3 m (EN 1990 A2.4.4.2.2(2)) from the torsion at every FE node, against
  the limit of the case's speed (4.5 / 3.0 / 1.5 mm);
* the vertical deflection of every midspan as L / delta (EN 1990 A2.4.4.3.2, passenger
  comfort), against ``deflection_ratio`` (docs/en1991_check.md: Fig. A2.3's value is the
  engineer's input; the default 600 is A2.4.4.2.3(1)'s bound);
* the dynamic factor phi'_dyn = max y_dyn / y_stat - 1 at every midspan (EN 1991-2
  6.4.6.5(3)), combined as (1 + phi'_dyn + w phi'') with phi'' of Annex C (w = 1/2 for
  carefully maintained track), and its effect on the static deflection of the train compared
  with Phi x LM71 (Phi_2 or Phi_3 of 6.4.5.2, L_Phi of Table 6.2): which of the two governs
  the design (informative, 6.4.6.5(3) asks for the more unfavourable).

Optionally the structural damping is increased by Delta zeta of EN 1991-2 6.4.6.3.1(3) Eq.
(6.13) / Fig. 6.15 (spans below 30 m).  With ``scheduler`` the cases run on the study layer
(``vbi_exudyn.study``, Dask); otherwise in this process, one train after the other, or in
``workers`` processes over the trains.  The result holds one row per case and one
line per check; ``write_check`` writes the table (CSV, Parquet) and the HTML report.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from vbi_exudyn.en1991 import clauses
from vbi_exudyn.post import eurocode
from vbi_exudyn.solvers.base import TimeGrid, step_count
from vbi_exudyn.solvers.moving_load import Outputs, crossing_of, moving_load_model
from vbi_exudyn.specs._validate import Problems, Spec

#: [-] HSLM-A trains of the check (EN 1991-2 Annex E, Table E.4)
HSLM_TRAINS = tuple(range(1, 11))
#: [-] EN 1991-2 6.4.6.2(1): the sweep reaches 1.2 x the maximum line speed
DESIGN_SPEED_FACTOR = 1.2
#: [km/h] default first speed: below EN 1991-2 6.4.6.2's 40 m/s (144 km/h), where no HSLM
#: resonance of a span above 2 Hz lies
DEFAULT_MIN_SPEED_KMH = 100.0
#: [km/h] the coarse grid and the bracket of a refined peak
DEFAULT_STEP_KMH, DEFAULT_REFINE_KMH = 5.0, 1.0
#: [-] refinement rounds at most: 5 km/h to 1 km/h takes 3, resonance candidates one more
MAX_REFINE_ROUNDS = 6
#: [-] the peaks refined: local maxima of a curve above this fraction of its largest value
REFINE_MIN_HEIGHT = 0.25
#: [-] samples per period of f_max (the EN cut-off) of the check's time grid.  Peaks are read
#: between the samples (``sampled_peaks``: the parabola through the largest sample and its
#: neighbours), whose error is O(h^4) where the sampled maximum's is (pi / N)^2 / 2 of the
#: content at f_max (0.5 % at N = 32).  Measured against the FE path at 0.2 ms over the
#: benchmark's 23 governing cases (docs/en1991_check.md): 16 keeps every peak within 2e-3
SAMPLES_PER_PERIOD = 16
#: [-] a sampled peak (``sampled_peaks``: the vertex of the parabola through the largest sample
#: y1 and its neighbours y0, y2 in [0, y1]) exceeds y1 by (y0 - y2)^2 / (8 (2 y1 - y0 - y2))
#: <= max(y1 - y0, y1 - y2) / 8: at most this fraction of the larger drop to a neighbour
#: (itself <= y1 and <= the largest step of the history)
VERTEX_DROP = 1.0 / 8.0
#: [-] twist rows evaluated first (the largest bounds) for the value the others must reach
FIRST_ROWS = 8
#: [-] a speed whose step is an exact multiple of the arc grid's up to round-off takes it
STRIDE_ROUND_OFF = 1e-9
#: [-] deflection limit L / delta: EN 1990 A2.4.4.2.3(1)'s L / 600 unless the engineer gives
#: the comfort value of Fig. A2.3 for the span, speed and number of spans
DEFAULT_DEFLECTION_RATIO = 600.0
#: [m] grid of the influence lines of the LM71 comparison
INFLUENCE_STEP = 0.05
TRACKS = tuple(eurocode.DECK_ACC_LIMITS)
#: the table's columns, in order (name, unit)
COLUMNS = (("train", "-"), ("speed_kmh", "km/h"), ("deck_acc", "m/s^2"), ("deck_acc_s", "m"),
           ("phi_dyn", "-"), ("static_deflection", "m"), ("deflection", "m"),
           ("span_over_deflection", "-"), ("twist_mm", "mm"), ("twist_limit_mm", "mm"),
           ("refined", "-"))


@dataclass(frozen=True, kw_only=True)
class En1991Check(Spec):
    """What the check crosses, how finely, and against which limits (module docstring).

    Parameters
    ----------
    bridge
        The Bridge spec.
    max_speed_kmh
        [km/h] maximum line speed; the sweep reaches 1.2 x (EN 1991-2 6.4.6.2).
    hslm
        HSLM-A trains k = 1..10 to run.
    trains
        Further trains: :class:`~vbi_exudyn.specs.axles.AxleTable` (or ``MovingForce``) specs,
        or lists of (position behind the front axle [m], load [N]) pairs.
    min_speed_kmh, step_kmh, refine_kmh
        [km/h] first speed, coarse step, refined bracket at the peaks.
    track
        "ballasted" (3.5 m/s^2) or "direct_fastened" (5 m/s^2), EN 1990 A2.4.4.2.1(4)P.
    maintenance
        "careful" (Phi_2, phi''/2) or "standard" (Phi_3, phi''), EN 1991-2 6.4.5.2, Annex C.
    additional_damping
        Add Delta zeta of EN 1991-2 Eq. (6.13) (spans below 30 m) to the bridge's damping ratio.
    deflection_ratio
        [-] the limit L / delta of the midspan deflections.
    dt
        [s] time step of the crossings at most; None: 1 / (SAMPLES_PER_PERIOD f_max).
    """

    bridge: object  #: [-] Bridge spec
    max_speed_kmh: float  #: [km/h] maximum line speed
    hslm: tuple[int, ...] = HSLM_TRAINS  #: [-] HSLM-A k
    trains: tuple = ()  #: [-] AxleTable / MovingForce specs
    min_speed_kmh: float = DEFAULT_MIN_SPEED_KMH  #: [km/h]
    step_kmh: float = DEFAULT_STEP_KMH  #: [km/h]
    refine_kmh: float = DEFAULT_REFINE_KMH  #: [km/h]
    track: str = "ballasted"  #: [-] "ballasted" | "direct_fastened"
    maintenance: str = "careful"  #: [-] "careful" | "standard"
    additional_damping: bool = False  #: [-] EN 1991-2 Eq. (6.13)
    deflection_ratio: float = DEFAULT_DEFLECTION_RATIO  #: [-] L / delta limit
    dt: float | None = None  #: [s] None: from f_max

    def __post_init__(self) -> None:
        from vbi_exudyn.specs.axles import AxleTable
        from vbi_exudyn.specs.bridge import Bridge
        from vbi_exudyn.specs.vehicle import MovingForce

        object.__setattr__(self, "hslm", tuple(self.hslm))
        p = Problems("En1991Check")
        trains = []
        for i, tr in enumerate(self.trains):  # a Python list of (position, load) pairs
            if isinstance(tr, list | tuple):
                try:
                    tr = AxleTable.from_rows(tr, name=f"train {i + 1}")
                except (ValueError, TypeError) as err:
                    p.add(f"trains[{i}]", "a list", " ".join(str(err).split("\n")[1:]).strip()
                          or "give (position [m], load [N]) pairs")
            trains.append(tr)
        object.__setattr__(self, "trains", tuple(trains))
        if not isinstance(self.bridge, Bridge):
            p.add("bridge", self.bridge, "give a Bridge spec")
        p.positive("max_speed_kmh", self.max_speed_kmh)
        p.positive("min_speed_kmh", self.min_speed_kmh)
        p.positive("step_kmh", self.step_kmh)
        p.positive("refine_kmh", self.refine_kmh)
        p.positive("deflection_ratio", self.deflection_ratio)
        if self.dt is not None:
            p.positive("dt", self.dt)
        if not p.items and self.min_speed_kmh >= DESIGN_SPEED_FACTOR * self.max_speed_kmh:
            p.add("min_speed_kmh", self.min_speed_kmh, f"must be below 1.2 x max_speed_kmh = "
                  f"{DESIGN_SPEED_FACTOR * self.max_speed_kmh:g} km/h")
        if not p.items and self.refine_kmh > self.step_kmh:
            p.add("refine_kmh", self.refine_kmh, f"must not exceed step_kmh = {self.step_kmh:g}")
        for i, k in enumerate(self.hslm):
            if k not in HSLM_TRAINS:
                p.add(f"hslm[{i}]", k, "give HSLM-A numbers 1..10")
        for i, tr in enumerate(self.trains):
            if not isinstance(tr, AxleTable | MovingForce | list | tuple):
                p.add(f"trains[{i}]", tr, "give an AxleTable (e.g. AxleTable.read_csv(path)) "
                      "or a MovingForce")
        if not self.hslm and not self.trains:
            p.add("hslm", self.hslm, "give at least one train (HSLM-A numbers or trains)")
        if self.track not in TRACKS:
            p.add("track", self.track, f"must be one of {TRACKS}")
        if self.maintenance not in clauses.MAINTENANCE:
            p.add("maintenance", self.maintenance, f"must be one of {tuple(clauses.MAINTENANCE)}")
        p.raise_if_any()

    @property
    def top_speed_kmh(self) -> float:
        """[km/h] 1.2 x the maximum line speed (EN 1991-2 6.4.6.2)."""
        return DESIGN_SPEED_FACTOR * self.max_speed_kmh

    @property
    def speeds_kmh(self) -> np.ndarray:
        """[km/h] the coarse grid, ``min_speed_kmh`` to the top speed (included)."""
        n = int(math.floor((self.top_speed_kmh - self.min_speed_kmh) / self.step_kmh + 1e-9))
        grid = self.min_speed_kmh + self.step_kmh * np.arange(n + 1)
        return grid if grid[-1] >= self.top_speed_kmh - 1e-9 else np.append(grid,
                                                                             self.top_speed_kmh)


# ----------------------------------------------------------------------------- what is read
@dataclass(frozen=True)
class Layout:
    """Where the check reads the deck: accelerations at the midspan and quarter points of every
    span, vertical displacement at every midspan, torsion at every FE node."""

    spans: tuple[float, ...]  #: [m]
    midspans: tuple[float, ...]  #: [m]
    acceleration_points: tuple[float, ...]  #: [m]
    nodes: tuple[float, ...]  #: [m]
    length: float  #: [m]
    rail_spacing: float  #: [m] e2 - e1

    @classmethod
    def of(cls, bridge) -> Layout:
        from vbi_exudyn.assembly.bridge_fe import node_arc_positions

        ends = np.concatenate([[0.0], np.cumsum(bridge.spans)])
        mid = 0.5 * (ends[:-1] + ends[1:])
        quarters = np.concatenate([ends[:-1] + f * np.diff(ends) for f in (0.25, 0.5, 0.75)])
        return cls(spans=tuple(float(x) for x in bridge.spans),
                   midspans=tuple(float(x) for x in mid),
                   acceleration_points=tuple(float(x) for x in np.sort(quarters)),
                   nodes=tuple(float(x) for x in node_arc_positions(bridge)),
                   length=float(ends[-1]),
                   rail_spacing=float(bridge.track.e2 - bridge.track.e1))

    @property
    def outputs(self) -> Outputs:
        """The moving-load path's rows of this layout."""
        return Outputs(displacement=tuple((s, "vertical") for s in self.midspans)
                       + tuple((s, "torsion") for s in self.nodes),
                       acceleration=tuple((s, "vertical") for s in self.acceleration_points),
                       pseudo_static=tuple((s, "vertical") for s in self.midspans))

    @functools.cached_property
    def twist_matrix(self):
        """(n_s, n_node) sparse [m/rad]: the deck twist over 3 m at the grid points of
        ``post.eurocode.twist_of_torsion`` is this times the nodal torsions (the twist is linear
        in them: the function's values for unit nodal torsions; each grid point reads <= 4)."""
        import scipy.sparse as sp

        _, M = eurocode.twist_of_torsion(np.array(self.nodes), np.eye(len(self.nodes)),
                                         self.length, self.rail_spacing)
        return sp.csr_matrix(M.T)

    @property
    def points(self) -> tuple[float, ...]:
        """[m] every point a step-by-step Result must record for :func:`case_summary`."""
        return tuple(np.unique(np.concatenate([self.nodes, self.midspans,
                                               self.acceleration_points])))


def sampled_peaks(y: np.ndarray) -> np.ndarray:
    """(n,) the largest value of each column of ``y`` (n_t, n) >= 0 between its samples: the
    vertex of the parabola through the largest sample and its two neighbours (exact for a
    peak that is locally quadratic; error O(h^4) for a smooth one, against O(h^2) for the
    sample itself), the sample itself at an end of the record."""
    n_t = y.shape[0]
    i = np.argmax(y, axis=0)
    cols = np.arange(y.shape[1])
    y1 = y[i, cols]
    y0, y2 = y[np.maximum(i - 1, 0), cols], y[np.minimum(i + 1, n_t - 1), cols]
    curv = y0 - 2.0 * y1 + y2
    ok = (i > 0) & (i < n_t - 1) & (curv < 0.0)
    return y1 - np.where(ok, (y0 - y2) ** 2 / (8.0 * np.where(ok, curv, -1.0)), 0.0)


def case_peaks(*, t, acceleration, deflection, static, torsion, layout: Layout, f_max: float,
               speed: float) -> dict[str, float]:
    """The row of one case from its histories: ``acceleration`` (n_t, n_acc) [m/s^2] at the
    acceleration points, ``deflection``/``static`` (n_t, n_span) [m] dynamic and pseudo-static
    vertical displacement at the midspans, ``torsion`` (n_t, n_node) [rad] at the FE nodes."""
    twist = sampled_peaks(np.abs(layout.twist_matrix @ torsion.T).T)
    return case_row(t=t, acceleration=acceleration, deflection=deflection, static=static,
                    twist=float(twist.max()), layout=layout, f_max=f_max, speed=speed)


def case_row(*, t, acceleration, deflection, static, twist: float, layout: Layout,
             f_max: float, speed: float) -> dict[str, float]:
    """:func:`case_peaks` with the largest deck twist over 3 m ``twist`` [m] given."""
    acc = sampled_peaks(np.abs(eurocode.lowpass_up_to(acceleration, t, f_max)))
    j = int(np.argmax(acc))
    y_dyn, y_stat = sampled_peaks(np.abs(deflection)), sampled_peaks(np.abs(static))
    ratio = np.array(layout.spans) / np.maximum(y_dyn, np.finfo(float).tiny)
    k = int(np.argmin(ratio))
    return {"deck_acc": float(acc[j]), "deck_acc_s": layout.acceleration_points[j],
            "phi_dyn": float(np.max(y_dyn / y_stat) - 1.0),
            "static_deflection": float(y_stat.max()), "deflection": float(y_dyn[k]),
            "span_over_deflection": float(ratio[k]),
            "twist_mm": 1e3 * twist,
            "twist_limit_mm": 1e3 * eurocode.twist_limit(speed)}


def largest_sampled_peak(bound: np.ndarray, rows_of, step_bound: np.ndarray | None = None,
                         first: int = FIRST_ROWS) -> float:
    """max over the rows j of ``sampled_peaks(|y_j|)``, the rows evaluated only where they can
    reach it: ``bound`` (n,) upper bounds of max_k |y_j(t_k)|, ``step_bound`` (n,) of
    max_k |y_j(t_k+1) - y_j(t_k)| (None: unknown); ``rows_of(idx)`` the rows idx exactly,
    (n_t, len(idx)).  The ``first`` rows of the largest bounds give a value L.  A row's sampled
    peak is at most its largest sample plus VERTEX_DROP x the larger drop to a neighbour, the
    drop at most the sample and the largest step: a row with bound + VERTEX_DROP x min(bound,
    step_bound) <= L cannot exceed L; the others are evaluated.  The result is the maximum over
    every row."""
    if len(bound) <= 2 * first:  # few rows: all at once
        return float(sampled_peaks(np.abs(rows_of(np.arange(len(bound))))).max())
    order = np.argsort(-bound, kind="stable")
    best = float(sampled_peaks(np.abs(rows_of(np.sort(order[:first])))).max())
    drop = bound if step_bound is None else np.minimum(bound, step_bound)
    rest = order[first:]
    rest = np.sort(rest[bound[rest] + VERTEX_DROP * drop[rest] > best])
    if len(rest):
        best = max(best, float(sampled_peaks(np.abs(rows_of(rest))).max()))
    return best


def case_summary(result, scenario) -> dict[str, float]:
    """:func:`case_peaks` of a Result recorded at ``Layout.of(bridge).points`` (any
    formulation: the study layer's summary, and the comparison with the FE path)."""
    layout = Layout.of(scenario.bridge)
    s = np.asarray(result.bridge_points, dtype=float)

    def at(points):
        return [int(np.argmin(np.abs(s - x))) for x in points]

    f_max = eurocode.vertical_modes(scenario.bridge).cutoff_hz
    return case_peaks(t=result.t, acceleration=result.bridge_acceleration["vertical"][:, at(
        layout.acceleration_points)], deflection=result.bridge["vertical"][:, at(layout.midspans)],
        static=result.pseudo_static["vertical"][:, at(layout.midspans)],
        torsion=result.bridge["torsion"][:, at(layout.nodes)], layout=layout, f_max=f_max,
        speed=scenario.speed)


# ----------------------------------------------------------------------------- one crossing
def checked_bridge(spec: En1991Check):
    """The bridge the check crosses: the spec's, with Delta zeta added to its damping ratio
    when ``additional_damping`` (EN 1991-2 6.4.6.3.1(3), the shortest span's)."""
    if not spec.additional_damping:
        return spec.bridge
    dz = clauses.additional_damping(min(spec.bridge.spans))
    damping = dataclasses.replace(spec.bridge.damping, ratio=spec.bridge.damping.ratio + dz)
    return dataclasses.replace(spec.bridge, damping=damping)


def check_dt(bridge, dt: float | None) -> float:
    """[s] the check's time step: ``dt``, or 1 / (SAMPLES_PER_PERIOD f_max) (f_max >= 30 Hz:
    at most 2.1 ms)."""
    if dt is not None:
        return float(dt)
    return 1.0 / (SAMPLES_PER_PERIOD * eurocode.vertical_modes(bridge).cutoff_hz)


def scenario_of(bridge, train, speed_kmh: float):
    """The Scenario of one case: ``train`` (MovingForce) at ``speed_kmh`` over ``bridge``,
    the front axle on the first support at t = 0, until the last axle has left."""
    from vbi_exudyn.specs.scenario import Scenario
    from vbi_exudyn.units import kmh

    return Scenario(bridge=bridge, train=train, speed=kmh(speed_kmh),
                    name=f"{train.name} {speed_kmh:g} km/h")


def crossing_peaks(bridge, train, speed_kmh: float, *, dt: float) -> dict[str, float]:
    """The row of one case on the moving-load path (the engine kept per bridge)."""
    from vbi_exudyn.solvers.moving_load import _axles

    layout = Layout.of(bridge)
    model = moving_load_model(bridge, layout.outputs)
    sc = scenario_of(bridge, train, speed_kmh)
    grid = TimeGrid(dt=dt, steps=step_count(sc.end_time, dt), every=1)
    h = crossing_of(model, sc, _axles(sc), grid)
    n = len(layout.midspans)
    return case_peaks(t=h.t, acceleration=h.acceleration, deflection=h.displacement[:, :n],
                      static=h.pseudo_static, torsion=h.displacement[:, n:], layout=layout,
                      f_max=eurocode.vertical_modes(bridge).cutoff_hz, speed=sc.speed)


class _Sweeper:
    """One train's crossings at any speed on the bridge's engine (``solvers.train_sweep``: its
    loads tabulated once on an arc grid, each speed reading every stride-th row, h <= dt; the
    deck twist a combination of the torsion rows, evaluated where its bound can reach the
    largest, :func:`largest_sampled_peak`)."""

    def __init__(self, bridge, train, *, dt: float, min_speed_kmh: float,
                 max_speed_kmh: float) -> None:
        from vbi_exudyn.solvers.moving_load import _axles
        from vbi_exudyn.solvers.train_sweep import TrainSweep

        self.bridge, self.train, self.dt = bridge, train, dt
        self.layout = layout = Layout.of(bridge)
        self.model = moving_load_model(bridge, layout.outputs)
        sc = scenario_of(bridge, train, min_speed_kmh)
        self.axles = _axles(sc)
        self.delta = dt * sc.speed * sc.deck_arc_ratio  # stride 1 at the slowest speed
        cant = bridge.cant
        n = len(layout.midspans)
        # the twist rows as combinations of the displacement rows (midspans, then torsions)
        twist = sp.hstack([sp.csr_matrix((layout.twist_matrix.shape[0], n)),
                           layout.twist_matrix]).tocsr()
        self.sweep = TrainSweep(self.model, axle_mass=self.axles.mass,
                                axle_offset=self.axles.offset, front_start=sc.front_start,
                                delta=self.delta, cant=None if isinstance(cant, str) else float(cant),
                                straight=not math.isfinite(bridge.radius),
                                max_stride=self._stride(scenario_of(bridge, train,
                                                                    max_speed_kmh)),
                                combinations=twist)
        self.f_max = eurocode.vertical_modes(bridge).cutoff_hz

    def _stride(self, sc) -> int:
        """[-] rows per step of scenario ``sc``: the largest with h <= dt."""
        rate = sc.speed * sc.deck_arc_ratio
        return max(int(math.floor(self.dt * rate / self.delta * (1 + STRIDE_ROUND_OFF))), 1)

    def peaks(self, speed_kmh: float) -> dict[str, float]:
        sc = scenario_of(self.bridge, self.train, speed_kmh)
        rate = sc.speed * sc.deck_arc_ratio
        stride = self._stride(sc)
        steps = step_count(sc.end_time * rate, stride * self.delta)
        g = sc.g if sc.gravity else 0.0
        x = self.sweep.modal(speed=sc.speed, arc_rate=rate, cant=sc.cant_angle,
                             track_radius=sc.track_radius, g_load=g, g_static=g,
                             stride=stride, steps=steps)
        n = len(self.layout.midspans)
        twist = largest_sampled_peak(x.combination_bound(), x.combination,
                                     x.combination_step_bound(stride))
        return case_row(t=x.t, acceleration=x.acceleration(), deflection=x.displacement(
            np.arange(n)), static=x.pseudo_static, twist=twist, layout=self.layout,
            f_max=self.f_max, speed=sc.speed)


# ----------------------------------------------------------------------------- the sweep
@dataclass(frozen=True)
class CheckLine:
    """One check of the verdict: the worst value over every case, its limit and clause."""

    name: str
    clause: str
    value: float
    limit: float
    unit: str
    where: str
    passed: bool
    binding: bool = True  #: False: informative (does not enter the verdict)

    def line(self) -> str:
        verdict = ("pass" if self.passed else "FAIL") if self.binding else (
            "covered" if self.passed else "governs")
        return (f"{self.name:44s} {self.value:9.4g} {self.unit:6s} (limit {self.limit:.4g}, "
                f"{self.clause}) {self.where}: {verdict}")


@dataclass
class CheckResult:
    """The rows (one per case), the checks, the bridge's numbers and the run's cost."""

    spec: En1991Check
    rows: list[dict]
    checks: list[CheckLine]
    info: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks if c.binding)

    def verdict(self) -> str:
        """The one verdict line."""
        worst = [c for c in self.checks if c.binding and not c.passed]
        name = self.info.get("bridge_name", "bridge")
        if not worst:
            a = self.checks[0]
            return (f"EN 1991-2 dynamic check of {name}: PASS ({len(self.rows)} cases, "
                    f"{len(self.info.get('trains', ()))} trains up to "
                    f"{self.spec.top_speed_kmh:g} km/h; deck acceleration {a.value:.3g} <= "
                    f"{a.limit:g} m/s^2 {a.where})")
        return (f"EN 1991-2 dynamic check of {name}: FAIL ("
                + "; ".join(f"{c.name} {c.value:.4g} {c.unit} vs {c.limit:.4g} {c.where}"
                            for c in worst) + ")")

    def curve(self, train: str, column: str) -> tuple[np.ndarray, np.ndarray]:
        """(speeds [km/h], values) of ``column`` for ``train``, by speed."""
        rows = sorted((r for r in self.rows if r["train"] == train), key=lambda r: r["speed_kmh"])
        return (np.array([r["speed_kmh"] for r in rows]),
                np.array([r[column] for r in rows], dtype=float))


@dataclass(frozen=True)
class _Train:
    name: str
    force: object  #: MovingForce
    coach_length: float | None  #: [m] D of an HSLM train (resonance candidates)


def _trains(spec: En1991Check) -> list[_Train]:
    from vbi_exudyn.library.vehicles import hslm_a
    from vbi_exudyn.specs.axles import AxleTable

    out = [_Train(f"HSLM-A{k}", hslm_a(k), eurocode.hslm_coach_length(k)) for k in spec.hslm]
    for tr in spec.trains:
        force = tr.to_moving_force() if isinstance(tr, AxleTable) else tr
        out.append(_Train(force.name, force, None))
    names = [t.name for t in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"invalid En1991Check:\n  `trains`: the names {dup} appear twice; name "
                         "each train once (a CSV file's '# name: ...' line)")
    return out


def _predicted(spec: En1991Check, n0: float, train: _Train) -> np.ndarray:
    if train.coach_length is None:
        return np.zeros(0)
    return 3.6 * eurocode.resonance_speeds(n0, train.coach_length)


def run_check(spec: En1991Check, *, scheduler=None, workers: int | None = None,
              out=None, progress: bool = False) -> CheckResult:
    """Run the check (module docstring).  ``scheduler`` (a Dask address, "serial", or
    "local" for an embedded cluster): the cases run on the study layer, stored under
    ``out``/store, round by round of the refinement (``workers``: the embedded cluster's);
    None: in this process, one train after the other (its load tables built, its speeds swept
    and refined, its tables dropped), or with ``workers`` > 1 in that many processes, one train
    per task (the bridge's engine built here first and inherited where processes fork)."""
    start = time.perf_counter()
    bridge = checked_bridge(spec)
    trains = _trains(spec)
    modes = eurocode.vertical_modes(bridge)
    dt = check_dt(bridge, spec.dt)
    layout = Layout.of(bridge)
    model = moving_load_model(bridge, layout.outputs)
    if scheduler is None:
        jobs = [(bridge, tr, spec, dt, modes.f1, progress) for tr in trains]
        n_proc = 1 if workers is None else max(1, min(int(workers), len(trains)))
        if n_proc == 1:
            per_train = [_sweep_train(*job) for job in jobs]
        else:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            methods = multiprocessing.get_all_start_methods()
            context = multiprocessing.get_context("fork" if "fork" in methods else None)
            with ProcessPoolExecutor(n_proc, mp_context=context) as pool:
                per_train = list(pool.map(_sweep_train_job, jobs))
        table = [r for rows in per_train for r in rows]
    else:
        table = _run_rounds_on_study(spec, bridge, trains, modes.f1, dt, scheduler, workers,
                                     out, progress)
    table = sorted(table, key=lambda r: (r["train"], r["speed_kmh"]))
    info = _bridge_info(spec, bridge, model, modes, dt, trains, layout, table)
    info["wall_time_s"] = time.perf_counter() - start
    return CheckResult(spec=spec, rows=table, checks=_checks(spec, table, info), info=info)


def _refinements(spec: En1991Check, n0: float, train: _Train, rows: dict[float, dict]
                 ) -> list[float]:
    """[km/h] the next speeds of ``train`` whose cases so far are ``rows`` (by speed): every
    peak of its deck-acceleration and dynamic-factor curves refined by
    ``post.eurocode.refine_speeds`` (module docstring), within the swept range, not yet run."""
    speeds = np.array(list(rows))
    new = set()
    for column in ("deck_acc", "phi_dyn"):
        values = np.array([rows[v][column] for v in speeds])
        for v in eurocode.refine_speeds(speeds, values, tolerance=spec.refine_kmh,
                                        predicted=_predicted(spec, n0, train),
                                        min_relative_height=REFINE_MIN_HEIGHT):
            key = round(float(v), 6)
            if spec.min_speed_kmh <= v <= spec.top_speed_kmh and key not in rows:
                new.add(key)
    return sorted(new)


def _sweep_train(bridge, train: _Train, spec: En1991Check, dt: float, n0: float,
                 progress: bool = False) -> list[dict]:
    """Every case of one train in this process: the coarse grid, then the refinement rounds
    (:func:`_refinements`) until none is left or MAX_REFINE_ROUNDS."""
    sweeper = _Sweeper(bridge, train.force, dt=dt, min_speed_kmh=spec.min_speed_kmh,
                       max_speed_kmh=spec.top_speed_kmh)
    rows: dict[float, dict] = {}
    pending = [float(v) for v in spec.speeds_kmh]
    for round_ in range(MAX_REFINE_ROUNDS + 1):
        for v in pending:
            rows[v] = {**sweeper.peaks(v), "train": train.name, "speed_kmh": v,
                       "refined": round_ > 0}
        pending = _refinements(spec, n0, train, rows)
        if not pending:
            break
    if progress:
        print(f"  [en1991] {train.name}: {len(rows)} cases", flush=True)
    return list(rows.values())


def _sweep_train_job(job) -> list[dict]:
    """:func:`_sweep_train` of one (bridge, train, spec, dt, n0, progress) task of a pool."""
    return _sweep_train(*job)


def _run_rounds_on_study(spec, bridge, trains, n0, dt, scheduler, workers, out, progress
                         ) -> list[dict]:
    """Every case on the study layer, one Study per refinement round over all trains."""
    rows: dict[str, dict[float, dict]] = {tr.name: {} for tr in trains}
    pending = [(tr.name, float(v)) for tr in trains for v in spec.speeds_kmh]
    by_name = {tr.name: tr for tr in trains}
    for round_ in range(MAX_REFINE_ROUNDS + 1):
        done = _run_on_study(bridge, by_name, pending, dt, scheduler, workers, out, progress)
        for name, v in pending:
            rows[name][v] = {**done[name, v], "train": name, "speed_kmh": v,
                             "refined": round_ > 0}
        if progress:
            total = sum(len(r) for r in rows.values())
            print(f"  [en1991] round {round_}: {len(pending)} cases ({total} in all)")
        pending = [(tr.name, v) for tr in trains
                   for v in _refinements(spec, n0, tr, rows[tr.name])]
        if not pending:
            break
    return [r for tr in trains for r in rows[tr.name].values()]


def _run_on_study(bridge, by_name, pending, dt, scheduler, workers, out, progress):
    """The pending cases on the study layer (Dask or serial): one Study per round, its store
    under ``out``/store (a re-run skips the cases already there)."""
    from pathlib import Path

    from vbi_exudyn.solvers.base import OutputRequest, SolverOptions
    from vbi_exudyn.study import Study
    from vbi_exudyn.study.runner import run_study

    layout = Layout.of(bridge)
    study = Study(name="en1991", build=lambda train, speed_kmh: scenario_of(
        bridge, by_name[train].force, speed_kmh), cases=tuple(
        {"train": n, "speed_kmh": v} for n, v in pending), solver="moving_load",
        options=SolverOptions(dt=dt), output=OutputRequest(points=layout.points),
        summary=case_summary)
    store = Path(out or "out/en1991") / "store"
    run = run_study(study, store, scheduler=None if scheduler == "local" else scheduler,
                    workers=workers, progress=progress)
    table = run.table
    bad = table[table["status"] != "ok"]
    if len(bad):
        raise RuntimeError(f"{len(bad)} cases failed on the study layer: "
                           f"{bad[['train', 'speed_kmh', 'error']].head().to_dict('records')}")
    keys = [c for c, _ in COLUMNS if c not in ("train", "speed_kmh", "refined")]
    return {(r["train"], float(r["speed_kmh"])): {k: float(r[k]) for k in keys}
            for r in table.to_dict("records")
            if (r["train"], float(r["speed_kmh"])) in set(pending)}


def _bridge_info(spec, bridge, model, modes, dt, trains, layout, table) -> dict:
    L_phi = clauses.determinant_length(bridge.spans)
    return {"bridge_name": getattr(spec.bridge, "name", "") or f"{len(bridge.spans)} x "
            + "/".join(f"{x:g}" for x in sorted(set(bridge.spans))) + " m bridge",
            "n0_hz": modes.f1, "f3_hz": modes.f3, "f_max_hz": modes.cutoff_hz,
            "modes": model.n_modes, "basis_cutoff_hz": model.cutoff_hz, "dt_s": dt,
            "damping_ratio": bridge.damping.ratio,
            "additional_damping": bridge.damping.ratio - spec.bridge.damping.ratio,
            "L_phi_m": L_phi, "Phi": clauses.dynamic_factor_phi(L_phi, spec.maintenance),
            "trains": [t.name for t in trains],
            "coach_length": {t.name: t.coach_length for t in trains},
            "cases": len(table), "solver": "moving_load (exact modal recurrences)",
            "lm71_deflection": _lm71_deflection(model, layout)}


def _lm71_deflection(model, layout: Layout) -> list[float]:
    """[m] the largest static midspan deflections under LM71 (alpha = 1), per midspan, from
    the influence lines of the FE bridge (the moving-load tables with one unit load)."""
    from vbi_exudyn.assembly.contact import gamma_row, rail_geometry

    s = np.arange(0.0, layout.length + 0.5 * INFLUENCE_STEP, INFLUENCE_STEP)
    s[-1] = min(s[-1], layout.length)
    tables = model.tables
    A, _ = tables.sampling(s, np.ones(1), np.zeros(1), 0.0, 1.0)
    track = model.bridge.track
    rails = rail_geometry(centre_offset=track.centre_offset, lower_rail_height=track.h,
                          half_gauge=0.0, cant=0.0)
    down = -gamma_row(rails.centre, (1.0, 0.0))  # a unit downward force at the centreline
    n_m, n = model.n_modes, len(layout.midspans)
    il = A @ tables.combine(down, slice(n_m, n_m + n))  # (n_s, n_mid) [m/N]
    return [clauses.lm71_effect(s, il[:, j]) for j in range(n)]


def _checks(spec: En1991Check, table: list[dict], info: dict) -> list[CheckLine]:
    def worst(key, sign=1.0):
        return max(table, key=lambda r: sign * r[key])

    def where(r):
        return f"{r['train']} at {r['speed_kmh']:g} km/h"

    limit = eurocode.DECK_ACC_LIMITS[spec.track]
    a = worst("deck_acc")
    out = [CheckLine("deck vertical acceleration", "EN 1990 A2.4.4.2.1(4)P", a["deck_acc"], limit,
                     "m/s^2", f"{where(a)}, s = {a['deck_acc_s']:.2f} m, {spec.track} track, "
                     f"up to {info['f_max_hz']:.1f} Hz", a["deck_acc"] <= limit)]
    tw = max(table, key=lambda r: r["twist_mm"] / r["twist_limit_mm"])
    out.append(CheckLine("deck twist over 3 m", "EN 1990 A2.4.4.2.2(2)", tw["twist_mm"],
                         tw["twist_limit_mm"], "mm", where(tw),
                         tw["twist_mm"] <= tw["twist_limit_mm"]))
    d = worst("span_over_deflection", -1.0)
    out.append(CheckLine("vertical deflection L / delta", "EN 1990 A2.4.4.3.2",
                         d["span_over_deflection"], spec.deflection_ratio, "-",
                         f"{where(d)} (delta {1e3 * d['deflection']:.2f} mm)",
                         d["span_over_deflection"] >= spec.deflection_ratio))
    phi = worst("phi_dyn")
    _, weight = clauses.MAINTENANCE[spec.maintenance]
    pp = clauses.irregularity_factor(info["L_phi_m"], info["n0_hz"], phi["speed_kmh"] / 3.6)
    factor = 1.0 + phi["phi_dyn"] + weight * pp
    hslm_static = max(r["static_deflection"] for r in table if r["train"] == phi["train"])
    lm71 = max(info["lm71_deflection"])
    ratio = factor * hslm_static / (info["Phi"] * lm71)
    info.update(phi_dyn=phi["phi_dyn"], phi_irregularity=pp, dynamic_envelope=factor,
                envelope_over_lm71=ratio)
    out.append(CheckLine("dynamic envelope / (Phi x LM71)", "EN 1991-2 6.4.6.5(3)", ratio, 1.0,
                         "-", f"(1 + phi'dyn {phi['phi_dyn']:.3f} + {weight:g} phi'' "
                         f"{pp:.3f}) x {phi['train']} static vs Phi = {info['Phi']:.3f} x LM71 "
                         f"(L_Phi {info['L_phi_m']:.1f} m), {where(phi)}", ratio <= 1.0,
                         binding=False))
    return out


__all__ = ["COLUMNS", "CheckLine", "CheckResult", "En1991Check", "Layout", "case_peaks",
           "case_row", "case_summary", "check_dt", "checked_bridge", "crossing_peaks",
           "largest_sampled_peak", "run_check", "scenario_of"]
