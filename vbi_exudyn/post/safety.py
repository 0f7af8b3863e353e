"""Running-safety and comfort checks of one run against the Chinese code limits (paper ref. [53]).

Wheel-rail forces of rigid contact contain short impulses where the rail profile kinks (element
nodes, bridge ends) -- one formulation shows them as one-step spikes, another absorbs them in a
velocity projection -- so the checks, like measured forces in practice, use low-pass filtered
histories: EN 14363 evaluates wheel-rail forces after a 20 Hz low-pass filter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vbi_exudyn.compare import FILTER_ORDER, lowpass
from vbi_exudyn.post import indices

#: [Hz] low-pass applied to contact forces and car-body accelerations before the checks
#: (EN 14363's filter for wheel-rail forces)
SAFETY_FILTER_HZ = 20.0
#: [-] fewest samples the zero-phase filter is applied to (sosfiltfilt pads 3 x its order per
#: side; shorter histories are checked unfiltered)
MIN_FILTER_SAMPLES = 9 * FILTER_ORDER


@dataclass(frozen=True)
class SafetyCheck:
    """One index: its worst value, where and when, and whether the limit holds."""

    name: str
    limit: float
    worst: float
    time: float  #: [s]
    where: str  #: axle / wheel / vehicle of the worst value
    passed: bool

    def line(self) -> str:
        """One printable line."""
        verdict = "pass" if self.passed else "FAIL"
        return (f"{self.name:34s} worst {self.worst:8.3f} at t = {self.time:6.3f} s ({self.where}),"
                f" limit {self.limit:.3f}: {verdict}")


def safety_checks(result, *, cutoff_hz: float | None = SAFETY_FILTER_HZ) -> list[SafetyCheck]:
    """Derail factor (Eq. 33), offload factor (Eq. 34), car-body vertical and lateral
    accelerations against the limits 0.8, 0.6, 0.13 g and 0.10 g."""
    t = result.t
    forces = result.contact_forces
    acc = result.carbody_acceleration
    if cutoff_hz is not None and len(t) > MIN_FILTER_SAMPLES:
        forces = lowpass(forces, t, cutoff_hz)
        acc = np.where(np.isfinite(acc), lowpass(np.nan_to_num(acc), t, cutoff_hz), np.nan)
    normal, tang = forces[..., :2], forces[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        derail = np.where(normal > 0, 0.5 * np.abs(tang)[..., None] / normal, np.inf)
    offload = np.abs(normal[..., 0] - normal[..., 1]) / np.sum(normal, axis=-1)
    out = []
    i, w, side = np.unravel_index(np.argmax(derail), derail.shape)
    out.append(SafetyCheck("derail factor (Eq. 33)", indices.CHINA_DERAIL_LIMIT,
                           float(derail[i, w, side]), float(t[i]),
                           f"axle {w}, {'right' if side == 0 else 'left'} wheel",
                           bool(derail[i, w, side] <= indices.CHINA_DERAIL_LIMIT)))
    i, w = np.unravel_index(np.argmax(offload), offload.shape)
    out.append(SafetyCheck("offload factor (Eq. 34)", indices.CHINA_OFFLOAD_LIMIT,
                           float(offload[i, w]), float(t[i]), f"axle {w}",
                           bool(offload[i, w] <= indices.CHINA_OFFLOAD_LIMIT)))
    for c, (name, limit) in enumerate((("car-body vertical acceleration",
                                        indices.CHINA_CARBODY_VERTICAL_ACC_LIMIT),
                                       ("car-body lateral acceleration",
                                        indices.CHINA_CARBODY_LATERAL_ACC_LIMIT))):
        a = np.abs(acc[..., c])
        if not np.isfinite(a).any():
            continue
        i, veh = np.unravel_index(np.nanargmax(a), a.shape)
        out.append(SafetyCheck(f"{name} [m/s^2]", limit, float(a[i, veh]), float(t[i]),
                               f"vehicle {veh}", bool(a[i, veh] <= limit)))
    return out


def print_and_export(name: str, result, out, stem: str) -> None:
    """Print a run's statistics, peak responses and safety checks; write its NPZ and CSV."""
    from pathlib import Path

    out = Path(out)
    r = result
    print(f"\n[{name}] {r.stats.steps} steps in {r.stats.wall_time:.2f} s "
          f"({r.stats.steps_per_second:.0f} steps/s)")
    for key, value in r.summary().items():
        print(f"  {key:45s} {value: .6g}")
    for check in safety_checks(r):
        print("  " + check.line())
    r.to_npz(out / f"{stem}_{name}.npz")
    r.to_csv(out / f"{stem}_{name}.csv")
