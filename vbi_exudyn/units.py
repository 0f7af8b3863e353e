"""Units at the user's edge.  Inside the package everything is SI (m, s, kg, N, rad)."""

from __future__ import annotations

#: [m/s^2] standard gravity used throughout ("g" of the conventions and of the code limits)
STANDARD_GRAVITY = 9.81

_KMH_PER_MS = 3.6  # 1 m/s = 3.6 km/h exactly


def kmh(speed_kmh: float) -> float:
    """Convert a speed from km/h to m/s (``kmh(300)`` -> 83.33 m/s)."""
    return float(speed_kmh) / _KMH_PER_MS


def to_kmh(speed: float) -> float:
    """Convert a speed from m/s to km/h."""
    return float(speed) * _KMH_PER_MS
