"""Per-run reductions: numbers computed from each run where it is computed, so a batch returns a table.

``simulate_batch(..., reduce={"t_60": At("H", 60.0), "alpha_max": Max("alpha")})`` adds one column per
reduction to the run table; without ``signals`` no trajectory is kept. A reduction is one of the
classes here or any callable taking the run (a `beaver_cas.results.SimResult`, or for an approach
batch its `beaver_cas.approach.ApproachResult`) and returning a number. A reduction that raises for
a run makes that run a ``'failed'`` row with the reason; the batch goes on.

Every reduction is over the run's output times (``dt``); a signal is any name the run has (states,
inputs, outputs, nav signals, labels, block states).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..errors import ParameterError, ParameterTypeError, one_line
from ..timeresponse import TimeResponse

OPERATORS = ("<=", ">=")
"""Comparisons of `When`."""


def _crossing(t: np.ndarray, s: np.ndarray) -> tuple[int, float] | None:
    """The first crossing of zero by ``s`` (samples at ``t``): the sample before it and the fraction to the next
    (linear interpolation, as `beaver_cas.batch.BatchResult.at`), None if ``s`` never reaches zero."""
    hit = np.flatnonzero((s[:-1] == 0.0) | (s[:-1] * s[1:] < 0.0) | ((s[1:] == 0.0) & (s[:-1] != 0.0)))
    if hit.size:
        j = int(hit[0])
        return j, 0.0 if s[j] == 0.0 else float(s[j] / (s[j] - s[j + 1]))
    if s.size == 1 and s[0] == 0.0:
        return 0, 0.0
    return None


@dataclasses.dataclass(frozen=True)
class At:
    """The value of ``of`` (a signal, or ``'t'`` for the time [s]) where ``signal`` first reaches ``level`` (in the
    signal's unit), interpolated linearly between the two samples around it; NaN if it never does."""

    signal: str
    level: float
    of: str = "t"

    def __call__(self, run: TimeResponse) -> float:
        s = np.asarray(run[self.signal], float) - self.level
        found = _crossing(run.t, s)
        if found is None:
            return math.nan
        j, f = found
        v = run.t if self.of == "t" else np.asarray(run[self.of], float)
        return float(v[j]) if f == 0.0 else float(v[j] + f * (v[j + 1] - v[j]))


@dataclasses.dataclass(frozen=True)
class Max:
    """The largest value of ``signal`` over the run (its unit); NaN for a run without samples."""

    signal: str

    def __call__(self, run: TimeResponse) -> float:
        v = np.asarray(run[self.signal], float)
        return float(v.max()) if v.size else math.nan


@dataclasses.dataclass(frozen=True)
class Min:
    """The smallest value of ``signal`` over the run (its unit); NaN for a run without samples."""

    signal: str

    def __call__(self, run: TimeResponse) -> float:
        v = np.asarray(run[self.signal], float)
        return float(v.min()) if v.size else math.nan


@dataclasses.dataclass(frozen=True)
class Peak:
    """The largest magnitude |``signal``| over the run (its unit); NaN for a run without samples."""

    signal: str

    def __call__(self, run: TimeResponse) -> float:
        v = np.asarray(run[self.signal], float)
        return float(np.abs(v).max()) if v.size else math.nan


@dataclasses.dataclass(frozen=True)
class RMS:
    """The root mean square of ``signal`` over the run's output samples, sqrt(mean(v²)) (its unit); with
    ``about_mean`` the standard deviation (about the run's mean)."""

    signal: str
    about_mean: bool = False

    def __call__(self, run: TimeResponse) -> float:
        v = np.asarray(run[self.signal], float)
        if not v.size:
            return math.nan
        if self.about_mean:
            v = v - v.mean()
        return float(np.sqrt(np.mean(v * v)))


@dataclasses.dataclass(frozen=True)
class When:
    """The first output time [s] at which ``signal`` ``op`` (``'<='`` or ``'>='``) ``value`` holds; NaN if never."""

    signal: str
    op: str
    value: float

    def __post_init__(self) -> None:
        if self.op not in OPERATORS:
            raise ParameterError("op", self.op, f"op = {self.op!r}; valid: {', '.join(OPERATORS)}")

    def __call__(self, run: TimeResponse) -> float:
        v = np.asarray(run[self.signal], float)
        hit = np.flatnonzero(v <= self.value if self.op == "<=" else v >= self.value)
        return float(run.t[hit[0]]) if hit.size else math.nan


Reductions = dict[str, Callable[[Any], Any]]
"""Checked reductions: column name -> reduction."""


def reads(reductions: Reductions) -> set[str] | None:
    """The signals ``reductions`` read (the time ``'t'`` left out), None when one is a callable of the user's."""
    names: set[str] = set()
    for fn in reductions.values():
        if not isinstance(fn, (At, Max, Min, Peak, RMS, When)):
            return None
        names.update(n for n in (fn.signal, getattr(fn, "of", "t")) if n != "t")
    return names


def check(reduce: Any) -> Reductions | None:
    """``reduce`` (None, or a mapping of column name -> reduction) checked: names are non-empty str, reductions
    callable; a `ParameterTypeError` naming ``reduce`` otherwise."""
    if reduce is None:
        return None
    if not isinstance(reduce, Mapping) or not reduce:
        raise ParameterTypeError(
            "reduce",
            reduce,
            f"reduce = {reduce!r} must be a non-empty mapping of column name -> reduction (At, Max, Min, Peak, RMS, "
            "When or a callable of the run)",
        )
    out: Reductions = {}
    for name, fn in reduce.items():
        if not isinstance(name, str) or not name:
            raise ParameterTypeError("reduce", name, f"reduce: the column name {name!r} must be a non-empty str")
        if not callable(fn):
            raise ParameterTypeError("reduce", fn, f"reduce[{name!r}] = {fn!r} is not a reduction (a callable)")
        out[name] = fn
    return out


def apply(reductions: Reductions, run: Any) -> tuple[dict[str, Any], str | None]:
    """Every reduction of ``run``: the values by column (NaN for those not computed), and the reason of the first
    that raised (None if none did)."""
    values: dict[str, Any] = dict.fromkeys(reductions, math.nan)
    for name, fn in reductions.items():
        try:
            value = fn(run)
        except Exception as exc:  # a user's reduction may raise anything: that run is a failed row
            return values, f"reduce[{name!r}] raised {type(exc).__name__}: {one_line(exc)}"
        values[name] = value.item() if isinstance(value, np.generic) else value
    return values, None
