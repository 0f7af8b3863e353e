r"""Wheel-rail contact state over time: lift intervals, time in the air, re-contact impacts.

The state is ``Result.contact_state``, (n_t, n_w, 2) bool [right (+Z^t), left wheel], True
while the wheel touches its rail.  Its meaning depends on the scenario's contact law:

* elastic (``HertzContact``): the wheel touches when its penetration is positive (the Hertz
  force is then positive); a lifted wheel carries no normal force and flies;
* rigid (the paper's, ``"rigid"``): the rail cannot let go, so the state is derived from the
  normal force's sign (``Result`` does it): False marks a wheel the rigid rail holds in
  tension, one that WOULD lift -- an indicator, not a flight: the wheel still follows the rail.

Intervals are read on the recorded samples: a lift interval starts at the first sample out of
contact and ends at the first sample back in contact (the re-contact), so both ends are known
to one recorded step.  The re-contact impact force is the largest normal force of that wheel
from the re-contact on, for ``RECONTACT_WINDOW`` or until it lifts again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: [s] how long after a re-contact its impact peak is looked for: 10 ms is more than one period
#: of the wheelset's contact mode (the Hertz spring of an 80 kN wheel load under a 1.4-2.4 t
#: wheelset: 160-210 Hz, 5-6 ms; assembly/hertz.contact_frequency), so the first and largest
#: compression peak falls inside, and short against the bridge's and car body's periods (0.2-1 s)
RECONTACT_WINDOW = 0.01
#: the wheels of an axle in ``contact_state`` and ``contact_forces``
WHEELS = ("right", "left")
#: [-] under elastic contact a wheel counts as touching while its normal force exceeds this
#: fraction of its static load (:func:`contact_state`, both formulations).  In flight the force
#: is exactly 0, but a wheel grazing the rail can be left by a Newton at round-off penetrations
#: (forces of 1e-11 N flickering from step to step after a wheel hop); 1e-6 of the load is a
#: penetration of 1e-4 of the static deflection
GRAZING_FRACTION = 1e-6


@dataclass(frozen=True)
class LiftInterval:
    """One wheel out of contact (or, under rigid contact, held in tension) for a while."""

    axle: int  #: [-] axle index (running order)
    wheel: int  #: [-] 0 = right (+Z^t), 1 = left
    start: float  #: [s] first recorded sample out of contact
    end: float  #: [s] first recorded sample back in contact; nan if lifted at the run's end
    recontact_peak: float  #: [N] largest normal force within RECONTACT_WINDOW of ``end``; nan if none
    start_index: int  #: [-] sample index of ``start``
    end_index: int  #: [-] sample index of ``end`` (n_t if lifted at the run's end)

    @property
    def duration(self) -> float:
        """[s] time in the air, ``end - start`` (nan while lifted at the run's end)."""
        return self.end - self.start


def state_from_normal_forces(normal: np.ndarray) -> np.ndarray:
    """(n_t, n_w, 2) bool: the rigid contact's state, True where the normal force [N] > 0 (False:
    the rail holds the wheel in tension, a wheel that would lift).  The same forces at every
    sample (a read-only broadcast view: moving loads) give the same read-only view of the
    state, not n_t copies."""
    normal = np.asarray(normal)
    if normal.ndim == 3 and normal.shape[0] > 1 and normal.strides[0] == 0:
        return np.broadcast_to(normal[:1] > 0.0, normal.shape)
    return normal > 0.0


def contact_state(forces: np.ndarray, static: np.ndarray) -> np.ndarray:
    """(n_t, n_w, 2) bool ``Result.contact_state`` of elastic contact from the recorded contact
    forces (n_t, n_w, 3) [N] and the static ones (n_w, 3) [N]: touching while the normal force
    exceeds ``GRAZING_FRACTION`` of the static load (for rigid contact ``Result`` derives its
    own, :func:`state_from_normal_forces`)."""
    return forces[..., :2] > GRAZING_FRACTION * np.abs(static[None, :, :2])


def lift_intervals(t: np.ndarray, in_contact: np.ndarray, normal: np.ndarray, *,
                   window: float = RECONTACT_WINDOW) -> list[LiftInterval]:
    """Every lift interval of every wheel, in (axle, wheel, start) order.

    Parameters
    ----------
    t
        (n_t,) [s] sample times.
    in_contact
        (n_t, n_w, 2) bool contact state (``Result.contact_state``).
    normal
        (n_t, n_w, 2) [N] normal forces (``Result.normal_forces``), for the re-contact peaks.
    window
        [s] how long after a re-contact its impact peak is looked for.
    """
    t = np.asarray(t, dtype=float)
    state = np.asarray(in_contact, dtype=bool)
    if state.shape != np.shape(normal) or state.shape[:1] != t.shape:
        raise ValueError(f"`in_contact` {state.shape}, `normal` {np.shape(normal)} and `t` "
                         f"{t.shape}: give (n_t, n_w, 2), (n_t, n_w, 2) and (n_t,)")
    n_t = len(t)
    out = []
    for w in range(state.shape[1]):
        for side in range(state.shape[2]):
            lifted = ~state[:, w, side]
            edges = np.diff(np.r_[0, lifted.astype(np.int8), 0])
            for i0, i1 in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1),
                              strict=True):
                end = float(t[i1]) if i1 < n_t else math.nan
                peak = math.nan
                if i1 < n_t:
                    stop = i1 + 1
                    while stop < n_t and t[stop] <= t[i1] + window and state[stop, w, side]:
                        stop += 1
                    peak = float(np.max(normal[i1:stop, w, side]))
                out.append(LiftInterval(axle=w, wheel=side, start=float(t[i0]), end=end,
                                        recontact_peak=peak, start_index=int(i0),
                                        end_index=int(i1)))
    return out


def time_in_air(t: np.ndarray, in_contact: np.ndarray) -> np.ndarray:
    """(n_w, 2) [s] total time each wheel spent out of contact: the sum over its lift
    intervals of (re-contact - first sample out), an interval still open at the end counted
    to the last sample."""
    t = np.asarray(t, dtype=float)
    state = np.asarray(in_contact, dtype=bool)
    out = np.zeros(state.shape[1:])
    for w in range(state.shape[1]):
        for side in range(state.shape[2]):
            edges = np.diff(np.r_[0, (~state[:, w, side]).astype(np.int8), 0])
            for i0, i1 in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1),
                              strict=True):
                out[w, side] += t[min(i1, len(t) - 1)] - t[i0]
    return out


def result_lift_intervals(result, *, window: float = RECONTACT_WINDOW) -> list[LiftInterval]:
    """:func:`lift_intervals` of a :class:`~vbi_exudyn.results.Result`."""
    return lift_intervals(result.t, result.contact_state, result.normal_forces, window=window)


def contact_mode_frequency(result, *, axle: int = 0, start: float = 0.0,
                           above: float = 0.0) -> float:
    """[Hz] the largest peak of axle ``axle``'s total normal force spectrum above ``above``
    [Hz], from the samples at t >= ``start`` [s] (mean removed, Hann window): the contact mode
    of elastic contact, to be read against ``assembly.hertz.contact_frequency``."""
    keep = result.t >= start
    x = result.normal_forces[keep, axle].sum(axis=-1)
    x = x - x.mean()
    spectrum = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    f = np.fft.rfftfreq(len(x), float(np.median(np.diff(result.t))))
    high = f > above
    if not high.any():
        raise ValueError(f"`above` = {above!r} Hz: at or above the Nyquist frequency of the "
                         f"samples ({f[-1]:g} Hz); give a lower bound")
    return float(f[high][np.argmax(spectrum[high])])


__all__ = ["LiftInterval", "contact_mode_frequency", "RECONTACT_WINDOW", "WHEELS", "lift_intervals",
           "result_lift_intervals", "state_from_normal_forces", "time_in_air"]
