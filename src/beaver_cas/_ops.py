"""Small CasADi expressions that several blocks share: a saturation that keeps NaN, an angle wrap."""

from __future__ import annotations

import math
from typing import Any, TypeVar

import casadi as ca

FINITE_MAX = 1e300
"""Magnitude beyond which `saturate` treats its input as non-finite."""

_Value = TypeVar("_Value", float, ca.SX, ca.MX, ca.DM)
"""A float or one kind of CasADi value: `saturate` and `wrap` return the kind they are given."""


def saturate(value: _Value, lo: Any, hi: Any) -> _Value:
    """``value`` held within [lo, hi]; NaN and ±inf come out as NaN, so that they are never flown as a limit.

    C's ``fmin``/``fmax`` return the other argument for NaN, so the plain clip would turn a NaN
    command into the lower limit and an infinite one into a limit; here a non-finite input stays
    visible (the simulator stops where a state becomes non-finite and names the signal). Floats
    in, a float out; CasADi expressions in, an expression out.

    Parameters
    ----------
    value : float or CasADi expression
        The signal, in its unit.
    lo, hi : float or CasADi expression
        The limits, in the same unit (``lo <= hi``).
    """
    if not isinstance(value, (ca.SX, ca.MX, ca.DM)):
        number = float(value)
        return min(max(number, lo), hi) if math.isfinite(number) else math.nan
    return ca.if_else(ca.fabs(value) <= FINITE_MAX, ca.fmin(ca.fmax(value, lo), hi), math.nan)


def wrap(angle: _Value) -> _Value:
    """``angle`` [rad] wrapped into (−π, π] (a float for a float, else an expression)."""
    if not isinstance(angle, (ca.SX, ca.MX, ca.DM)):
        return math.atan2(math.sin(angle), math.cos(angle))
    return ca.atan2(ca.sin(angle), ca.cos(angle))
