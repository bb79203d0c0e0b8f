"""Validation shared by the public constructors and functions."""

from __future__ import annotations

import math


def require_finite(name: str, value: object, *, positive: bool = False) -> float:
    """``value`` as a float, or a ``ValueError`` naming ``name``, the value and the valid range."""
    ok = not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
    if not ok or (positive and value <= 0.0):  # type: ignore[operator]
        raise ValueError(f"{name} = {value!r} must be a finite number{' > 0' if positive else ''}")
    return float(value)  # type: ignore[arg-type]
