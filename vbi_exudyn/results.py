"""The one result type that every formulation fills (same fields, shapes, units and signs).

Shapes use ``n_t`` time samples, ``n_p`` recorded bridge points, ``n_e`` envelope points,
``n_v`` vehicles, ``n_q`` vehicle DOFs of the whole train, ``n_w`` wheelsets (axles).
Signs follow docs/conventions.md: bridge vertical +Y (deflection negative), radial toward
the centre of curvature, contact normal forces positive in compression, tangential forces
positive when the rail pushes the wheel toward +Z^t.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vbi_exudyn.post import contact, indices
from vbi_exudyn.specs.contact import RIGID, is_rigid

#: Bridge response quantities recorded at every requested point.
BRIDGE_QUANTITIES = ("vertical", "radial", "torsion")
#: Car-body acceleration components, in the body's trajectory frame.
CARBODY_COMPONENTS = ("vertical", "lateral")
#: [s] default interval of the histories written by ``to_npz``/``to_csv``: 1 kHz sampling is
#: 50x the 20 Hz of the code checks and 20x the 50 Hz of the cross-checks, and the main job's
#: histories take a tenth of the 0.1 ms steps' size.  The samples are taken, not averaged: a
#: one-step contact impulse is in the file only if it falls on a written sample, so ``every=1``
#: (every recorded sample) is the resolution for studying them
DEFAULT_WRITE_INTERVAL = 1e-3



def _check_arc(s: object) -> None:
    """``s`` is None or an arc position [m] (a real number)."""
    if s is not None and (isinstance(s, bool | str) or not np.isscalar(s)
                          or not np.isreal(s) or not np.isfinite(s)):
        raise ValueError(f"`s` = {s!r}: give the arc position [m] of a recorded bridge point (a "
                         "number, e.g. 15.0), or None for the first one")


def _output_path(path: str | Path, suffix: str, call: str) -> Path:
    """The file a ``to_*`` call writes: ``path`` (with ``suffix`` appended if it lacks it), its
    folder created; an empty name or an existing folder is refused."""
    if not isinstance(path, str | os.PathLike) or not str(path).strip():
        raise ValueError(f"`{call}` path = {path!r}: give a file name, e.g. 'run{suffix or '.csv'}'")
    out = Path(path)
    if suffix and out.suffix != suffix:
        out = out.with_name(out.name + suffix)
    if out.is_dir():
        raise ValueError(f"`{call}` path = {str(path)!r} is a folder: give a file name in it")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError) as err:
        raise ValueError(f"`{call}` path = {str(path)!r}: its folder {str(out.parent)!r} cannot be "
                         f"created ({err.strerror}: a file of that name is in the way)") from err
    return out


@contextlib.contextmanager
def _atomic_file(path: Path, mode: str, **kw):
    """An open temporary file beside ``path``, moved onto it when the block ends without error
    (removed otherwise)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, mode, **kw) as f:
            yield f
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)

@dataclass
class RunStats:
    """How the run went: counts [-], wall time [s], constraint residuals [m]."""

    solver: str
    steps: int
    dt: float  #: [s]
    wall_time: float  #: [s]
    max_constraint_residual: float  #: [m] max |g| of the position-level contact condition
    max_velocity_residual: float  #: [m/s] max |g'| of the velocity-level condition
    options: dict = field(default_factory=dict)
    #: [s] wall time of the time loop alone (set by the solver; nan if it does not measure it)
    integration_time: float = float("nan")
    #: [s] process CPU time of the time loop (nan if not measured): on a shared host the part
    #: of ``integration_time`` this process computed
    integration_cpu_time: float = float("nan")

    @property
    def steps_per_second(self) -> float:
        """[1/s] integration steps per wall-clock second."""
        return self.steps / self.wall_time if self.wall_time > 0 else float("inf")

    @property
    def setup_time(self) -> float:
        """[s] wall time outside the time loop: assembly, factorisations, the initial state and
        building the result (``wall_time - integration_time``; nan if the latter is unknown)."""
        return self.wall_time - self.integration_time


@dataclass
class Result:
    """Time histories and derived indices of one run.

    Attributes
    ----------
    t : (n_t,) [s]
    bridge_points : (n_p,) [m] arc positions of the recorded bridge points (midspans by default)
    bridge : dict quantity -> (n_t, n_p); "vertical" [m], "radial" [m], "torsion" [rad]
    bridge_acceleration : dict quantity -> (n_t, n_p): the same deck responses' second time
        derivatives, "vertical" [m/s^2], "radial" [m/s^2], "torsion" [rad/s^2], same signs, from
        each formulation's own accelerations (empty for results written before they existed)
    envelope_s : (n_e,) [m] arc positions of the envelope points along the deck
    envelope_min, envelope_max : dict quantity -> (n_e,) extreme values over the run
    pseudo_static : dict quantity -> (n_t, n_p): the paper's pseudo-static responses (Sec. 4):
        static bridge response to the vehicles' weight (vertical) and to their centrifugal
        force -m v^2/R (radial, torsion) at the same positions
    vehicle_dofs : (n_q,) names "vehicle<i>.<body>.<dof>"
    vehicle_equilibrium : (n_q,) [m, rad] static equilibrium on the rigid track of the curve
    vehicle_displacement, vehicle_acceleration : (n_t, n_q) relative to ``vehicle_equilibrium``
    carbody_acceleration : (n_t, n_v, 2) [m/s^2] [vertical, lateral] in the trajectory frame
        (nan for vehicles without a body)
    axle_vehicle : (n_w,) vehicle index of each axle; axle_offset : (n_w,) [m] behind the front
    contact_forces : (n_t, n_w, 3) [N] [normal right (+Z^t), normal left, tangential resultant];
        a single-contact (2D) wheel reports half its normal force on each side
    static_contact_forces : (n_w, 3) [N] the same in the initial static equilibrium
    contact_state : (n_t, n_w, 2) bool [right, left]: in contact (True) or lifted; under rigid
        contact derived from the normal forces' sign ("would lift", see the field's comment)
    wheel_lateral_forces : (n_t, n_w, 2) [N] with creep (``Scenario.creep``): each rail's
        lateral force on its wheel along +Z^t [right, left] (creep, the conical tread's normal
        force component and the flange, docs/creep.md); their sum is ``contact_forces[..., 2]``.
        Shape (0, 0, 2) without creep
    """

    scenario: object
    t: np.ndarray
    bridge_points: np.ndarray
    bridge: dict[str, np.ndarray]
    envelope_s: np.ndarray
    envelope_min: dict[str, np.ndarray]
    envelope_max: dict[str, np.ndarray]
    pseudo_static: dict[str, np.ndarray]
    vehicle_dofs: tuple[str, ...]
    vehicle_equilibrium: np.ndarray
    vehicle_displacement: np.ndarray
    vehicle_acceleration: np.ndarray
    carbody_acceleration: np.ndarray
    axle_vehicle: np.ndarray
    axle_offset: np.ndarray
    contact_forces: np.ndarray
    static_contact_forces: np.ndarray
    stats: RunStats
    constraint_residual: np.ndarray = field(default_factory=lambda: np.zeros(0))  #: (n_t,) [m]
    #: [Hz] the bridge's first natural frequencies (FE eigen-analysis), for Eq. (30)
    bridge_frequencies: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: [kg] (n_w,) vehicle mass carried by each axle (the paper's per-wheel shares, Fig. 17)
    axle_mass: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: quantity -> (n_t, n_p) deck accelerations at ``bridge_points`` [m/s^2, rad/s^2]
    bridge_acceleration: dict[str, np.ndarray] = field(default_factory=dict)
    #: (n_t, n_w, 2) bool [right, left wheel]: True while the wheel touches its rail
    #: (post/contact.py reads lift intervals from it).  A formulation with an elastic contact
    #: law fills it (penetration > 0).  Under rigid contact (``scenario.contact == "rigid"``)
    #: it is always derived here from the normal forces' sign, whatever was given: False is
    #: then a wheel the rigid rail holds in tension, one that WOULD lift (an indicator; the
    #: wheel still follows the rail)
    contact_state: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 2), dtype=bool))
    #: (n_t, n_w, 2) [N] with creep: each rail's lateral force on its wheel along +Z^t [right,
    #: left]; their sum is the tangential column of ``contact_forces``; (0, 0, 2) without creep
    wheel_lateral_forces: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 2)))

    def __post_init__(self) -> None:
        if is_rigid(getattr(self.scenario, "contact", RIGID)):
            self.contact_state = contact.state_from_normal_forces(self.contact_forces[..., :2])
            return
        shape = np.shape(self.contact_forces)[:-1] + (2,)
        if np.shape(self.contact_state) != shape:
            raise ValueError(f"`Result.contact_state` has shape {np.shape(self.contact_state)}: "
                             f"an elastic contact law's formulation gives (n_t, n_w, 2) = {shape}, "
                             "like the normal forces of contact_forces")

    # ------------------------------------------------------------- dimensionless
    def speed_parameter(self, omega: float | None = None) -> float:
        """Eq. (30): S = pi v / (omega L) with L the first span and omega [rad/s] the bridge's
        first natural circular frequency unless given."""
        if omega is None:
            if not len(self.bridge_frequencies):
                raise ValueError("`omega` = None: this result holds no bridge frequencies; give omega")
            omega = 2.0 * np.pi * float(self.bridge_frequencies[0])
        return float(indices.speed_parameter(self.scenario.speed, omega,
                                             self.scenario.bridge.spans[0]))

    def dimensionless_carbody_acceleration(self) -> np.ndarray:
        """(n_t, n_v, 2): car-body vertical acceleration over g and lateral over the
        pseudo-static radial acceleration -v^2/R (Sec. 4, Fig. 12); lateral is nan when straight."""
        sc = self.scenario
        out = self.carbody_acceleration.copy()
        out[..., 0] /= sc.g
        radius = sc.track_radius
        out[..., 1] = out[..., 1] / (-(sc.speed**2) / radius) if np.isfinite(radius) else np.nan
        return out

    # ------------------------------------------------------------------ bridge
    def bridge_displacement(self, s: float | None = None, quantity: str = "vertical") -> np.ndarray:
        """History (n_t,) of ``quantity`` at the recorded point nearest to arc ``s`` [m].

        ``s=None`` takes the first recorded point (the first midspan).
        """
        _check_quantity(quantity)
        _check_arc(s)
        j = 0 if s is None else int(np.argmin(np.abs(self.bridge_points - s)))
        if s is not None and abs(self.bridge_points[j] - s) > _POINT_MATCH_TOLERANCE:
            raise ValueError(f"`s` = {s!r}: no recorded bridge point there; recorded points are "
                             f"{np.round(self.bridge_points, 3).tolist()} m (pass `points=` to solve)")
        return self.bridge[quantity][:, j]

    def deck_acceleration(self, s: float | None = None, quantity: str = "vertical") -> np.ndarray:
        """History (n_t,) [m/s^2] (torsion [rad/s^2]) of the deck acceleration ``quantity`` at
        the recorded point nearest to arc ``s`` [m] (``None``: the first recorded point)."""
        _check_quantity(quantity)
        if quantity not in self.bridge_acceleration:
            raise ValueError("`result`: holds no deck accelerations (written by a version "
                             "before they were recorded); solve the scenario again")
        j = 0 if s is None else int(np.argmin(np.abs(self.bridge_points - s)))
        if s is not None and abs(self.bridge_points[j] - s) > _POINT_MATCH_TOLERANCE:
            raise ValueError(f"`s` = {s!r}: no recorded bridge point there; recorded points are "
                             f"{np.round(self.bridge_points, 3).tolist()} m (pass `points=` to solve)")
        return self.bridge_acceleration[quantity][:, j]

    def dimensionless_bridge(self, quantity: str = "vertical", s: float | None = None) -> np.ndarray:
        """Dynamic / pseudo-static response at a point (Sec. 4), using the peak pseudo-static.

        The paper normalises by *the* pseudo-static response; we use its extreme over the run
        (the static response with the vehicles at the worst position), which makes the
        dimensionless histories of different radii directly comparable.
        """
        j = 0 if s is None else int(np.argmin(np.abs(self.bridge_points - s)))
        ps = self.pseudo_static[quantity][:, j]
        return indices.dimensionless(self.bridge[quantity][:, j], _extreme(ps))

    def impact_factor(self, quantity: str = "vertical", s: float | None = None) -> float:
        """Eq. (31) at a recorded point: (R_d - R_s)/R_s with R_s the peak pseudo-static."""
        j = 0 if s is None else int(np.argmin(np.abs(self.bridge_points - s)))
        return float(indices.impact_factor(self.bridge[quantity][:, j],
                                           self.pseudo_static[quantity][:, j]))

    # ---------------------------------------------------------------- contacts
    @property
    def normal_forces(self) -> np.ndarray:
        """(n_t, n_w, 2) [N] normal contact forces [right, left]."""
        return self.contact_forces[..., :2]

    @property
    def tangential_forces(self) -> np.ndarray:
        """(n_t, n_w) [N] tangential contact resultant per wheelset."""
        return self.contact_forces[..., 2]

    def derail_factor(self) -> np.ndarray:
        """(n_t, n_w, 2) Eq. (33) per wheel, raw (unfiltered): half the tangential resultant
        over the normal force while both wheels of the wheelset carry load.

        A wheel that carries no load (elastic contact: lifted, force 0; rigid contact: force
        <= 0, the rail holding it in tension, see :attr:`wheel_lift`) has the factor 0 and its
        partner carries the whole resultant; where both carry none (the wheelset in the air)
        the factor is nan -- mask with :attr:`contact_state`, read the lift from
        ``vbi_exudyn.post.contact``.  No warnings (``post.indices.derail_factor_with_lift``).
        The code check reads it after the 20 Hz filter: :meth:`safety_checks`."""
        return indices.derail_factor_with_lift(self.normal_forces, self.tangential_forces)

    def nadal_ratio(self) -> np.ndarray:
        """(n_t, n_w, 2) Nadal's Y/Q per wheel, raw (unfiltered), with creep: |Y| / Q from
        :attr:`wheel_lateral_forces` and the normal forces (``post.indices.nadal_ratio``);
        its limit is ``scenario.creep.nadal_limit``.  Without creep (the paper's constraint
        gives no per-wheel lateral force) an error."""
        if not np.size(self.wheel_lateral_forces):
            raise ValueError("Result.nadal_ratio: this run has no per-wheel lateral forces "
                             "(Scenario.creep = None: the paper's tangential constraint); run "
                             "with creep=CreepContact(...) for Nadal's Y/Q, or read "
                             "derail_factor()")
        return indices.nadal_ratio(self.wheel_lateral_forces, self.normal_forces)

    def offload_factor(self) -> np.ndarray:
        """(n_t, n_w) Eq. (34) per wheelset, raw (unfiltered), in [0, 1]: the normal forces
        clipped at zero, so 1 where a wheel carries no load (lifted, or held in tension by a
        rigid rail) and where both carry none (``post.indices.offload_factor_with_lift``).
        The code check reads it after the 20 Hz filter: :meth:`safety_checks`."""
        return indices.offload_factor_with_lift(self.normal_forces)

    def safety_checks(self, *, cutoff_hz: float | None = None) -> list:
        """The code checks of the run as its verdict reads them: derail and offload factors and
        car-body accelerations after EN 14363's 20 Hz low-pass (``cutoff_hz`` None: that
        filter), each with its worst value, where and when, and the limit
        (``vbi_exudyn.post.safety.safety_checks``).  The raw :meth:`derail_factor` and
        :meth:`offload_factor` carry the contact's fast content, which the codes filter out."""
        from vbi_exudyn.post.safety import SAFETY_FILTER_HZ, safety_checks

        return safety_checks(self, cutoff_hz=SAFETY_FILTER_HZ if cutoff_hz is None else cutoff_hz)

    def filtered_contact_forces(self, cutoff_hz: float | None = None) -> np.ndarray:
        """(n_t, n_w, 3) [N] the contact forces after the code's low-pass (20 Hz unless
        ``cutoff_hz`` is given), the forces the safety checks read."""
        from vbi_exudyn.post.safety import SAFETY_FILTER_HZ, filtered_contact_forces

        return filtered_contact_forces(self, SAFETY_FILTER_HZ if cutoff_hz is None else cutoff_hz)

    @property
    def wheel_lift(self) -> bool:
        """True when any wheel's normal force went <= 0 (the rigid contact held it in tension)."""
        return bool(np.any(self.normal_forces <= 0.0))

    def dimensionless_contact_forces(self) -> np.ndarray:
        """(n_t, n_w, 3): normal forces over the static weight of a wheel (its axle's share
        m_a g / 2) and the tangential force over the axle's centrifugal share m_a v^2/R (Sec. 4,
        Fig. 17); nan where a share is zero (straight track, no gravity).  Results without axle
        masses fall back to the static contact forces of their initial equilibrium."""
        sc = self.scenario
        if len(self.axle_mass) == len(self.axle_offset) and len(self.axle_mass):
            a_c = sc.speed**2 / sc.track_radius if np.isfinite(sc.track_radius) else 0.0
            g = sc.g if sc.gravity else 0.0
            ref = np.stack([0.5 * self.axle_mass * g, 0.5 * self.axle_mass * g,
                            self.axle_mass * a_c], axis=-1)
        else:
            ref = self.static_contact_forces
        ref = np.where(ref == 0.0, np.nan, ref)
        return self.contact_forces / ref[None]

    # ------------------------------------------------------------------ export
    def write_step(self, every: int | None = None) -> int:
        """[-] the stride of the written histories: ``every`` recorded samples, or for None the
        stride nearest to ``DEFAULT_WRITE_INTERVAL`` (at least 1)."""
        if every is not None:
            if isinstance(every, bool) or not isinstance(every, int | np.integer) or every < 1:
                raise ValueError(f"`every` = {every!r}: must be an integer >= 1 (1 = every "
                                 "recorded sample) or None for one sample per "
                                 f"{DEFAULT_WRITE_INTERVAL:g} s")
            return int(every)
        if len(self.t) < 2:
            return 1
        dt = float(self.t[1] - self.t[0])
        return max(int(round(DEFAULT_WRITE_INTERVAL / dt)), 1) if dt > 0 else 1

    def to_npz(self, path: str | Path, *, every: int | None = None) -> Path:
        """Write every array to a compressed NPZ (dict keys flattened as ``bridge.vertical``).

        Histories are written at every ``every``-th recorded sample (None: one per
        ``DEFAULT_WRITE_INTERVAL``; 1: full resolution), stored as ``write_every``; envelopes
        and static values are always complete.  The folder is created if missing.  The file
        is written under a temporary name and moved into place (a failed write leaves no
        partial file); a name without the ``.npz`` suffix gets it, as numpy does, and the path
        returned is the file written.
        """
        path = _output_path(path, ".npz", "to_npz")
        k = self.write_step(every)
        n_t = len(self.t)

        def hist(a: np.ndarray) -> np.ndarray:
            return a[::k] if a.ndim and a.shape[0] == n_t else a

        arrays = {"t": self.t[::k], "bridge_points": self.bridge_points,
                  "envelope_s": self.envelope_s,
                  "vehicle_equilibrium": self.vehicle_equilibrium,
                  "vehicle_displacement": hist(self.vehicle_displacement),
                  "vehicle_acceleration": hist(self.vehicle_acceleration),
                  "carbody_acceleration": hist(self.carbody_acceleration),
                  "axle_vehicle": self.axle_vehicle, "axle_offset": self.axle_offset,
                  "contact_forces": hist(self.contact_forces),
                  "contact_state": hist(self.contact_state),
                  "static_contact_forces": self.static_contact_forces,
                  "constraint_residual": hist(self.constraint_residual),
                  "axle_mass": self.axle_mass, "bridge_frequencies": self.bridge_frequencies,
                  "vehicle_dofs": np.array(self.vehicle_dofs), "write_every": np.array(k)}
        if np.size(self.wheel_lateral_forces):  # creep's per-wheel lateral forces
            arrays["wheel_lateral_forces"] = hist(self.wheel_lateral_forces)
        for name, d in (("bridge", self.bridge), ("bridge_acceleration", self.bridge_acceleration),
                        ("envelope_min", self.envelope_min),
                        ("envelope_max", self.envelope_max), ("pseudo_static", self.pseudo_static)):
            for key, v in d.items():
                arrays[f"{name}.{key}"] = (hist(v) if name in ("bridge", "bridge_acceleration",
                                                          "pseudo_static") else v)
        arrays["stats"] = np.array(json.dumps(self.stats.__dict__ | {"solver": self.stats.solver},
                                              default=str))
        with _atomic_file(path, "wb") as f:
            np.savez_compressed(f, **arrays)
        return path

    def to_csv(self, path: str | Path, *, every: int | None = None) -> Path:
        """Write the main histories (bridge points, car-body accelerations, contact forces) at
        every ``every``-th recorded sample (None: one per ``DEFAULT_WRITE_INTERVAL``; 1: full
        resolution).  The folder is created if missing; the file is written under a temporary
        name and moved into place."""
        path = _output_path(path, "", "to_csv")
        k = self.write_step(every)
        cols = {"t [s]": self.t}
        for q in BRIDGE_QUANTITIES:
            unit = "rad" if q == "torsion" else "m"
            for j, s in enumerate(self.bridge_points):
                cols[f"bridge {q} at s={s:.3f} m [{unit}]"] = self.bridge[q][:, j]
        for q, acc in self.bridge_acceleration.items():
            unit = "rad/s^2" if q == "torsion" else "m/s^2"
            for j, s in enumerate(self.bridge_points):
                cols[f"bridge {q} acc at s={s:.3f} m [{unit}]"] = acc[:, j]
        for i in range(self.carbody_acceleration.shape[1]):
            for c, comp in enumerate(CARBODY_COMPONENTS):
                cols[f"vehicle{i} carbody {comp} acc [m/s^2]"] = self.carbody_acceleration[:, i, c]
        for w in range(self.contact_forces.shape[1]):
            for c, comp in enumerate(("normal right", "normal left", "tangential")):
                cols[f"axle{w} {comp} [N]"] = self.contact_forces[:, w, c]
        cols = {name: col[::k] for name, col in cols.items()}
        with _atomic_file(path, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(cols)
            writer.writerows(np.column_stack(list(cols.values())).tolist())
        return path

    def summary(self) -> dict[str, float]:
        """Peak values of the main responses, for printing and reports."""
        out = {}
        for q in BRIDGE_QUANTITIES:
            for j, s in enumerate(self.bridge_points):
                unit = "rad" if q == "torsion" else "m"
                out[f"peak |{q}| at s={s:.2f} m [{unit}]"] = float(np.max(np.abs(
                    self.bridge[q][:, j])))
        acc = self.carbody_acceleration
        if acc.size and np.isfinite(acc).any():
            out["peak |car-body vertical acc| [m/s^2]"] = float(np.nanmax(np.abs(acc[..., 0])))
            out["peak |car-body lateral acc| [m/s^2]"] = float(np.nanmax(np.abs(acc[..., 1])))
        out["peak normal force [N]"] = float(np.max(self.normal_forces))
        out["min normal force [N]"] = float(np.min(self.normal_forces))
        out["peak |tangential force| [N]"] = float(np.max(np.abs(self.tangential_forces)))
        out["peak derail factor [-]"] = float(np.nanmax(self.derail_factor(), initial=0.0))
        out["peak offload factor [-]"] = float(np.max(self.offload_factor()))
        out["max constraint residual [m]"] = self.stats.max_constraint_residual
        return out


#: [m] a requested arc position must be this close to a recorded point (rounding of user input).
_POINT_MATCH_TOLERANCE = 1e-6


def _check_quantity(q: str) -> None:
    if q not in BRIDGE_QUANTITIES:
        raise ValueError(f"`quantity` = {q!r}: must be one of {BRIDGE_QUANTITIES}")


def _extreme(x: np.ndarray) -> float:
    """The value of largest magnitude (keeps its sign)."""
    return float(x[np.argmax(np.abs(x))])


__all__ = ["BRIDGE_QUANTITIES", "CARBODY_COMPONENTS", "DEFAULT_WRITE_INTERVAL", "Result",
           "RunStats"]
