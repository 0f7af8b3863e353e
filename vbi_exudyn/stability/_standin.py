"""Local stand-in for specs/creep.py until the shared spec layer is merged (deleted then)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class KalkerCoefficients:
    a: float
    b: float
    f11: float
    f22: float
    f23: float
    f33: float


@dataclass(frozen=True, kw_only=True)
class CreepContact:
    conicity: float = 1.0 / 20.0
    friction: float = 0.3
    saturation: str = "shen-hedrick-elkins"
    kalker_factor: float = 1.0
    spin: bool = True
    flange_clearance: float = 8e-3
    flange_stiffness: float = 1e8

    def coefficients(self, normal_load: float, wheel_radius: float) -> KalkerCoefficients:
        s = self.kalker_factor * (normal_load / 56e3) ** (2 / 3)
        return KalkerCoefficients(a=6e-3, b=5e-3, f11=9.5e6 * s, f22=8.5e6 * s, f23=1.2e4 * s,
                                  f33=16.0 * s)
