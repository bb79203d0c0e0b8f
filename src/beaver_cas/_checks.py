"""Validation shared by the public constructors and functions.

Every check raises an error whose message names the parameter, the value received and what is
valid; none of them clips or corrects a value.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Iterable, Sequence

import numpy as np

from .errors import ParameterError, ParameterTypeError


def _real(value: object) -> float | None:
    """``value`` as a float if it is a real number (numpy scalars and 0-d arrays included), else None."""
    if isinstance(value, (bool, np.bool_)):
        return None
    if isinstance(value, np.ndarray):
        return float(value) if value.ndim == 0 and value.dtype.kind in "iuf" else None
    if isinstance(value, numbers.Real):
        try:
            return float(value)
        except OverflowError:  # an int beyond the float range
            return math.inf
    return None


def require_finite(name: str, value: object, *, positive: bool = False) -> float:
    """``value`` as a Python float, or a ``ValueError`` naming ``name``, the value and what is valid.

    Parameters
    ----------
    name : str
        The parameter's name as the user wrote it (e.g. ``'WingsLevel.V'``).
    value : object
        A real number: int, float, numpy integer or float scalar, or 0-d array; bool and strings
        are refused.
    positive : bool
        Also require ``value > 0``.
    """
    number = _real(value)
    if number is None or not math.isfinite(number) or (positive and number <= 0.0):
        shown = value if number is None else number
        message = f"{name} = {shown!r} must be a finite number{' > 0' if positive else ''}"
        raise ParameterError(name, value, message)
    return number


@dataclasses.dataclass(frozen=True)
class Interval:
    """A range of real numbers with closed or open ends, in a unit.

    Attributes
    ----------
    lo, hi : float
        The ends (may be ``-inf`` / ``inf`` with an open end).
    unit : str
        Unit of the numbers, as printed after the range.
    open_lo, open_hi : bool
        Whether the end itself is excluded.
    """

    lo: float
    hi: float
    unit: str = ""
    open_lo: bool = False
    open_hi: bool = False

    def contains(self, values: float | np.ndarray) -> np.ndarray:
        """Element-wise: is the value inside (NaN never is)."""
        v = np.asarray(values, dtype=float)
        above = v > self.lo if self.open_lo else v >= self.lo
        below = v < self.hi if self.open_hi else v <= self.hi
        return above & below

    def __str__(self) -> str:
        text = f"{'(' if self.open_lo else '['}{self.lo:g}, {self.hi:g}{')' if self.open_hi else ']'}"
        return f"{text} {self.unit}" if self.unit else text


def require_range(
    name: str, value: object, lo: float, hi: float, unit: str = "", *, open_lo: bool = False, open_hi: bool = False
) -> float:
    """``value`` as a float if finite and within [lo, hi] (ends open as asked), else a ``ValueError``.

    The message reads "NAME = VALUE is outside the valid range [lo, hi] unit", with ``(`` or ``)``
    for an open end.
    """
    number = require_finite(name, value)
    interval = Interval(lo, hi, unit, open_lo, open_hi)
    if not interval.contains(number):
        raise ParameterError(name, value, f"{name} = {number!r} is outside the valid range {interval}")
    return number


def require_seed(value: object, name: str = "seed") -> int | None:
    """A random seed: None, or an int ≥ 0 (numpy integers accepted, bool refused), as a Python int.

    Raises ``TypeError`` for another type and ``ValueError`` for a negative int.
    """
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterTypeError(name, value, f"{name} = {value!r} must be None or an int >= 0 (the random seed)")
    if value < 0:
        raise ParameterError(name, value, f"{name} = {value!r} must be None or an int >= 0 (the random seed)")
    return int(value)


def names_in(values: str | Iterable[str], valid: Iterable[str], parameter: str) -> list[str]:
    """The names ``values`` (a str is one name) as a list, each checked to be one of ``valid``.

    Raises ``TypeError`` naming ``parameter`` if ``values`` is neither a str nor an iterable, and
    ``ValueError`` naming the unknown name and listing the valid ones.
    """
    if isinstance(values, str):
        names = [values]
    elif isinstance(values, Iterable):
        names = list(values)
    else:
        raise ParameterTypeError(parameter, values, f"{parameter} = {values!r} must be a name or an iterable of names")
    allowed = tuple(valid)
    for name in names:
        if name not in allowed:
            raise ParameterError(parameter, name, f"{parameter}: unknown name {name!r}; valid: {', '.join(allowed)}")
    return names


def require_unique(names: Sequence[str], parameter: str) -> None:
    """A `ParameterError` naming ``parameter`` and the repeated names if ``names`` repeats one."""
    repeated = sorted({n for n in names if list(names).count(n) > 1})
    if repeated:
        raise ParameterError(
            parameter,
            list(names),
            f"{parameter} = {list(names)!r} repeats {', '.join(map(repr, repeated))}; each name may appear once",
        )


def require_bool(name: str, value: object) -> bool:
    """``value`` if it is True or False (numpy's bool accepted), else a `ParameterTypeError`."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ParameterTypeError(name, value, f"{name} = {value!r} must be True or False")


def require_int(name: str, value: object, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as a Python int (numpy integers accepted, bool refused) within [lo, hi], else a typed error.

    Parameters
    ----------
    name : str
        The parameter's name as the user wrote it.
    value : object
        An int or numpy integer.
    lo, hi : int, optional
        The smallest and largest valid values (no limit by default).

    Raises
    ------
    ParameterTypeError
        ``value`` is not an int: ``"NAME = VALUE must be an int"`` (``"... must be an int >= lo"`` when
        only ``lo`` is given).
    ParameterError
        ``value`` is outside [lo, hi]: ``"NAME = VALUE is outside the valid range [lo, hi]"``, or
        ``"NAME = VALUE must be an int >= lo"`` when only ``lo`` is given.
    """
    kind = f"an int >= {lo}" if lo is not None and hi is None else "an int"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterTypeError(name, value, f"{name} = {value!r} must be {kind}")
    number = int(value)
    if lo is not None and hi is None and number < lo:
        raise ParameterError(name, value, f"{name} = {number!r} must be {kind}")
    if (lo is not None and number < lo) or (hi is not None and number > hi):
        valid = f"[{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}]"
        raise ParameterError(name, value, f"{name} = {number!r} is outside the valid range {valid}")
    return number
