"""Lateral stability of wheelsets, bogies and cars on rigid straight track
(docs/lateral_stability.md).

``systems``: the linearised lateral models (free and sprung wheelset, two-axle bogie, the whole
Car3D) with Kalker's linear creep at the static wheel load; ``eigen``: eigenvalues against
speed and the critical speed; ``nonlinear``: the time simulation (Shen-Hedrick-Elkins
saturation, flange spring) and the onset of the hunting limit cycle.
"""

from vbi_exudyn.stability.eigen import (
    Mode,
    critical_speed,
    eigenvalues,
    least_damped,
    massless_yaw_critical_speed,
    stability_diagram,
    wheelset_hurwitz,
)
from vbi_exudyn.stability.nonlinear import Run, growth_rate, onset_speed, simulate, wavelength
from vbi_exudyn.stability.systems import (
    LateralSystem,
    bogie,
    free_wheelset,
    rigid_bogie_wavelength,
    saturated_tangent,
    sprung_wheelset,
    whole_car,
)

__all__ = ["LateralSystem", "Mode", "Run", "bogie", "critical_speed", "eigenvalues",
           "free_wheelset", "growth_rate", "least_damped", "massless_yaw_critical_speed", "onset_speed",
           "rigid_bogie_wavelength", "saturated_tangent", "simulate", "sprung_wheelset", "stability_diagram",
           "wavelength", "wheelset_hurwitz", "whole_car"]
