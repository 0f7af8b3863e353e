"""Shared input checks for the frozen spec dataclasses.

Every spec collects *all* of its problems in a :class:`Problems` list during
``__post_init__`` and raises one :class:`ValueError` naming each field, the
offending value and the fix.  Keeping the checks here means every spec words
its errors the same way (scipy's ``_ivp.common`` does the same for its solvers).
"""

from __future__ import annotations

import math
from collections.abc import Iterable


class Problems:
    """Collects validation problems of one spec and raises them together.

    Parameters
    ----------
    owner
        Name of the spec class, used as the prefix of every message.
    """

    def __init__(self, owner: str) -> None:
        self.owner = owner
        self.items: list[str] = []

    def add(self, field: str, value: object, fix: str) -> None:
        """Record that ``field`` has the bad ``value``; ``fix`` says what is expected."""
        self.items.append(f"`{self.owner}.{field}` = {value!r}: {fix}")

    def positive(self, field: str, value: float) -> None:
        """Require a finite number > 0."""
        if not _finite(value) or value <= 0.0:
            self.add(field, value, "must be a finite number > 0")

    def non_negative(self, field: str, value: float) -> None:
        """Require a finite number >= 0."""
        if not _finite(value) or value < 0.0:
            self.add(field, value, "must be a finite number >= 0")

    def finite(self, field: str, value: float) -> None:
        """Require a finite real number."""
        if not _finite(value):
            self.add(field, value, "must be a finite real number")

    def in_range(self, field: str, value: float, low: float, high: float, why: str = "") -> None:
        """Require ``low < value < high`` (open interval)."""
        if not _finite(value) or not (low < value < high):
            reason = f" ({why})" if why else ""
            self.add(field, value, f"must lie strictly between {low} and {high}{reason}")

    def positive_int(self, field: str, value: int) -> None:
        """Require an integer >= 1."""
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            self.add(field, value, "must be an integer >= 1")

    def all_positive(self, field: str, values: Iterable[float]) -> None:
        """Require a non-empty sequence of finite numbers > 0."""
        try:
            vals = tuple(values)
        except TypeError:
            self.add(field, values, "must be a sequence of numbers > 0")
            return
        if not vals:
            self.add(field, vals, "must hold at least one value")
        for i, v in enumerate(vals):
            if not _finite(v) or v <= 0.0:
                self.add(f"{field}[{i}]", v, "must be a finite number > 0")

    def raise_if_any(self) -> None:
        """Raise one ``ValueError`` listing every recorded problem."""
        if self.items:
            head = f"invalid {self.owner} ({len(self.items)} problem{'s' * (len(self.items) > 1)}):"
            raise ValueError("\n  ".join([head, *self.items]))


def as_float_tuple(values: object) -> tuple | object:
    """``values`` as a tuple of floats, or unchanged when that is impossible (then the spec's
    own check reports the field with the value the user gave)."""
    try:
        return tuple(float(v) for v in values)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        return values


def _finite(value: object) -> bool:
    if isinstance(value, bool):  # True/False are ints in Python, never a physical quantity
        return False
    try:
        return math.isfinite(float(value))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False
