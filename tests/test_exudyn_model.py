"""The Exudyn model's structure: built once into named, frozen records; the
row writer, the recorder and the model own what their ``__init__`` makes, nothing more."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vbi_exudyn import MovingForce, OutputRequest, Scenario, Train, default_car3d, kmh, table1_bridge
from vbi_exudyn.specs.vehicle import SprungMass

pytest.importorskip("exudyn")
from vbi_exudyn.solvers import exudyn_rows  # noqa: E402
from vbi_exudyn.solvers.exudyn_record import Recorder  # noqa: E402
from vbi_exudyn.solvers.exudyn_solver import ExudynModel, ExudynOptions  # noqa: E402

#: [s] time step and window of the short runs
DT, DURATION = 1e-3, 0.01
#: [-] Euler-parameter rigid body: 3 positions and 4 parameters
BODY_COORDINATES = 7


@pytest.fixture(scope="module")
def model() -> ExudynModel:
    """A 27-DOF car, a sprung mass and a moving force on a curve: every record kind."""
    train = Train(vehicles=(default_car3d(), SprungMass(body_mass=2e4, stiffness=2e6, damping=2e4,
                                                        wheel_mass=1.5e3),
                            MovingForce(axle_loads=(1e5,))), gaps=(3.0, 3.0))
    sc = Scenario(bridge=table1_bridge(radius=2500.0, elements_per_span=4), train=train,
                  speed=kmh(100), duration=DURATION, front_start=25.0)
    return ExudynModel(sc, ExudynOptions(dt=DT, bridge="modal", modes=8), OutputRequest())


def test_records_are_frozen_and_complete(model):
    system = model.system
    records = [*system.bodies, *system.axles, *system.loads, system.bridge, system]
    for rec in records:
        field = dataclasses.fields(rec)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(rec, field, None)
    for body in system.bodies:
        assert body.ltg.shape == (BODY_COORDINATES,) and body.tie_ltg.shape == (6,)
        assert body.r0.shape == (3,) and body.A0.shape == (3, 3)
    for ax in system.axles:
        assert ax.lam_ltg.shape == (system.bridge.n_windows, ax.n_c)
        assert ax.x_ltg.shape == (3 * ax.n_c,)
        assert system.bodies[ax.body].vehicle == ax.vehicle
    # every wheel (contact axle or moving-force axle) has one output column, in running order
    outs = sorted([a.out for a in system.axles] + [ld.out for ld in system.loads])
    assert outs == list(range(system.n_wheels)) == list(range(len(model.sc.train.axle_offsets)))
    offsets = {w.out: w.offset for w in (*system.axles, *system.loads)}
    assert all(np.diff([offsets[k] for k in range(system.n_wheels)]) <= 0.0)  # front first


def test_nothing_is_assigned_after_init(model):
    """The writer and the model keep the attributes their ``__init__`` made through a whole
    run (pre-run, initial state, crossing); so does a recorder through its records."""
    keys = {"model": set(vars(model)), "writer": set(vars(model.writer))}
    model.run()
    assert set(vars(model)) == keys["model"]
    assert set(vars(model.writer)) == keys["writer"]
    rec = Recorder(model.system, model.writer, model.sc, model.output, n_steps=3, dt=DT,
                   progress=False)
    before = set(vars(rec))
    rec.record_initial()
    for k in range(1, 4):
        rec.step = k
        rec.record(k * DT)
    assert set(vars(rec)) == before


def test_the_pre_run_writes_rigid_track_rows(model):
    """PRE_RUN: no bridge side in the rows, the excitation frozen; the crossing: bridge rows
    under every axle on the deck (the fixture's axles start on the deck)."""
    writer = model.writer
    writer.write(0.0, exudyn_rows.PRE_RUN)
    assert all(not b.X1.any() for b in writer.batches)
    writer.write(0.0, exudyn_rows.crossing(1))
    assert all(b.X1[b.element >= 0].any() for b in writer.batches)
    assert any((b.element >= 0).any() for b in writer.batches)
