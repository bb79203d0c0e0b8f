"""Input signals for simulation: steps, pulses, doublets, 3-2-1-1s, ramps, sines, sampled data.

Every signal is a function of time t [s] that knows its breakpoints (where it or its slope
jumps). Between two breakpoints it is exactly c0 + c1·t + Σ aⱼ sin(ωⱼ t + φⱼ); the simulator
restarts the integrator at every breakpoint and feeds it these coefficients, so a pulse is
integrated as accurately as a smooth input. Signals add with ``+``; amplitudes are in the unit
of the input they drive (rad, RPM, "Hg, m/s).
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Sequence

import numpy as np

from ._checks import require_finite
from .errors import ParameterError
from .variables import INPUTS


@dataclasses.dataclass(frozen=True)
class Piece:
    """A signal between two breakpoints: c0 + c1·t + Σ a sin(ω t + φ) over ``sines`` (a, ω, φ).

    Attributes
    ----------
    c0 : value at t = 0 of the linear part, in the unit of the input. c1 : its slope [unit/s].
    sines : (a, ω, φ) of each sine term: amplitude [unit], angular frequency [rad/s], phase [rad].
    """

    c0: float = 0.0
    c1: float = 0.0
    sines: tuple[tuple[float, float, float], ...] = ()

    def __add__(self, other: Piece) -> Piece:
        return Piece(self.c0 + other.c0, self.c1 + other.c1, self.sines + other.sines)


class Signal:
    """Base class: a function of time with breakpoints; signals add with ``+``."""

    def breakpoints(self) -> tuple[float, ...]:
        """Times [s] where the signal or its slope jumps, increasing."""
        raise NotImplementedError

    def piece(self, t: float) -> Piece:
        """The exact local form on the interval that starts at ``t`` (right-continuous)."""
        raise NotImplementedError

    def value(self, t: float | np.ndarray) -> np.ndarray:
        """The signal at time(s) ``t`` [s] (right-continuous at breakpoints)."""
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty_like(ts)
        for i, ti in enumerate(ts):
            p = self.piece(float(ti))
            out[i] = p.c0 + p.c1 * ti + sum(a * math.sin(w * ti + ph) for a, w, ph in p.sines)
        return out

    def __add__(self, other: Signal) -> Signal:
        if not isinstance(other, Signal):
            return NotImplemented
        return Sum((self, other))

    def __radd__(self, other: object) -> Signal:
        if other == 0:  # support sum([...])
            return self
        return NotImplemented


@dataclasses.dataclass(frozen=True)
class Sum(Signal):
    """The sum of signals.

    Attributes
    ----------
    terms : tuple of Signal
        The signals added.
    """

    terms: tuple[Signal, ...]

    def breakpoints(self) -> tuple[float, ...]:
        return tuple(sorted({b for s in self.terms for b in s.breakpoints()}))

    def piece(self, t: float) -> Piece:
        total = Piece()
        for s in self.terms:
            total = total + s.piece(t)
        return total


@dataclasses.dataclass(frozen=True)
class Piecewise(Signal):
    """Piecewise-linear signal: from ``starts[k]`` on, value = c0[k] + c1[k]·t; 0 before ``starts[0]``.

    Attributes
    ----------
    starts : increasing start times of the pieces [s] (the first may be -inf).
    c0, c1 : value at t = 0 [unit] and slope [unit/s] of each piece's line, in the unit of the input.
    """

    starts: tuple[float, ...]
    c0: tuple[float, ...]
    c1: tuple[float, ...]

    def breakpoints(self) -> tuple[float, ...]:
        return tuple(t for t in self.starts if math.isfinite(t))

    def piece(self, t: float) -> Piece:
        k = int(np.searchsorted(self.starts, t, side="right")) - 1
        return Piece() if k < 0 else Piece(self.c0[k], self.c1[k])


@dataclasses.dataclass(frozen=True)
class Sine(Signal):
    """``amplitude`` · sin(2π ``frequency_hz`` (t − ``start``)) for t ≥ start, 0 before."""

    amplitude: float
    frequency_hz: float
    start: float = 0.0

    def __post_init__(self) -> None:
        require_finite("amplitude", self.amplitude)
        require_finite("start", self.start)
        require_finite("frequency_hz", self.frequency_hz, positive=True)

    def breakpoints(self) -> tuple[float, ...]:
        return (self.start,)

    def piece(self, t: float) -> Piece:
        if t < self.start:
            return Piece()
        w = 2.0 * math.pi * self.frequency_hz
        return Piece(sines=((self.amplitude, w, -w * self.start),))


def _levels(times: Sequence[float], levels: Sequence[float]) -> Piecewise:
    """Piecewise-constant signal taking levels[k] from times[k] on."""
    return Piecewise(tuple(float(t) for t in times), tuple(float(v) for v in levels), (0.0,) * len(levels))


def step(amplitude: float, start: float = 0.0) -> Signal:
    """``amplitude`` (in the unit of the input) from ``start`` [s] on."""
    require_finite("amplitude", amplitude)
    require_finite("start", start)
    return _levels([start], [amplitude])


def pulse(amplitude: float, start: float, duration: float) -> Signal:
    """``amplitude`` on [start, start + duration) [s], 0 elsewhere.

    Parameters
    ----------
    amplitude : in the unit of the input. start : when the pulse begins [s]. duration : its length [s], > 0.
    """
    require_finite("amplitude", amplitude)
    require_finite("start", start)
    require_finite("duration", duration, positive=True)
    return _levels([start, start + duration], [amplitude, 0.0])


def doublet(amplitude: float, start: float, duration: float) -> Signal:
    """+amplitude for the first half of [start, start + duration), −amplitude for the second.

    Parameters
    ----------
    amplitude : in the unit of the input. start : when the doublet begins [s].
    duration : its length, both halves [s], > 0.
    """
    require_finite("amplitude", amplitude)
    require_finite("start", start)
    require_finite("duration", duration, positive=True)
    return _levels([start, start + duration / 2, start + duration], [amplitude, -amplitude, 0.0])


def multistep(amplitudes: Sequence[float], start: float, step_duration: float) -> Signal:
    """Consecutive steps of ``step_duration`` [s] with the given levels, then 0.

    The 3-2-1-1 input is ``multistep([a, a, a, -a, -a, a, -a], start, dt)``.

    Parameters
    ----------
    amplitudes : the levels, in the unit of the input (at least one). start : when the first step begins [s].
    step_duration : the length of each step [s], > 0.
    """
    levels = [require_finite(f"amplitudes[{i}]", a) for i, a in enumerate(amplitudes)]
    if not levels:
        raise ParameterError("amplitudes", amplitudes, "amplitudes = [] must hold at least one level")
    require_finite("start", start)
    require_finite("step_duration", step_duration, positive=True)
    times = [start + i * step_duration for i in range(len(levels) + 1)]
    return _levels(times, [*levels, 0.0])


def ramp(amplitude: float, start: float, duration: float) -> Signal:
    """0 until ``start``, rising linearly to ``amplitude`` over ``duration`` [s], then held."""
    require_finite("amplitude", amplitude)
    require_finite("start", start)
    require_finite("duration", duration, positive=True)
    slope = amplitude / duration
    return Piecewise((start, start + duration), (-slope * start, amplitude), (slope, 0.0))


def sine(amplitude: float, frequency_hz: float, start: float = 0.0) -> Signal:
    """``amplitude`` · sin(2π f (t − start)) from ``start`` [s] on.

    Parameters
    ----------
    amplitude : in the unit of the input. frequency_hz : f [Hz], > 0. start : when the sine begins [s].
    """
    return Sine(amplitude, frequency_hz, start)


def sampled(times: Sequence[float], values: Sequence[float]) -> Signal:
    """Piecewise-linear interpolation of samples; the first and last values are held outside.

    Parameters
    ----------
    times : increasing sample times [s] (at least two).
    values : the signal at those times.
    """
    t = np.asarray(times, dtype=float)
    v = np.asarray(values, dtype=float)
    if t.ndim != 1 or t.size < 2 or v.shape != t.shape:
        bad, value = ("times", times) if t.ndim != 1 or t.size < 2 else ("values", values)
        raise ParameterError(
            bad, value, f"times and values must be 1-D of equal length >= 2, got {t.shape} and {v.shape}"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        bad, value = ("times", times) if not np.all(np.isfinite(t)) else ("values", values)
        raise ParameterError(bad, value, "times and values must be finite")
    if np.any(np.diff(t) <= 0.0):
        raise ParameterError("times", times, f"times = {t.tolist()} must be strictly increasing")
    slopes = np.diff(v) / np.diff(t)
    c0 = np.r_[v[0], v[:-1] - slopes * t[:-1], v[-1]]
    c1 = np.r_[0.0, slopes, 0.0]
    return Piecewise((-math.inf, *map(float, t)), tuple(map(float, c0)), tuple(map(float, c1)))


ANGLE_INPUTS: tuple[str, ...] = tuple(s.name for s in INPUTS if s.unit == "rad")
"""Inputs in radians (de, da, dr, df), whose command-line amplitude must carry ``deg`` or ``rad``."""
_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
_KINDS = {"step": (step, 2), "pulse": (pulse, 3), "doublet": (doublet, 3), "ramp": (ramp, 3), "sine": (sine, 3)}


def parse(text: str) -> tuple[str, Signal]:
    """Parse a command-line signal ``name=kind:amplitude:start[:duration]``.

    Kinds: ``step:A:start``, ``pulse:A:start:duration``, ``doublet:A:start:duration``,
    ``ramp:A:start:duration``, ``sine:A:frequency_hz:start``, ``3211:A:start:step_duration``.
    The amplitude of an angle input (`ANGLE_INPUTS`) needs its unit, ``2deg`` or ``0.035rad``;
    that of any other input or name is a bare number in its unit (RPM, "Hg, m/s, ...).

    Parameters
    ----------
    text : str
        The signal as typed, e.g. ``'de=doublet:2deg:1:2'``; times and durations in seconds.

    Returns
    -------
    str, Signal
        The name of the input it drives and the signal.
    """
    match = re.fullmatch(r"\s*(\w+)\s*=\s*(\w+)\s*:(.*)", text)
    if not match:
        raise ParameterError("text", text, f"signal {text!r}: expected name=kind:amplitude:start[:duration]")
    name, kind, rest = match.groups()
    if kind not in (*_KINDS, "3211"):
        raise ParameterError(
            "text", text, f"signal {text!r}: unknown kind {kind!r}; valid: {', '.join([*_KINDS, '3211'])}"
        )
    parts = [p.strip() for p in rest.split(":")]
    amp = re.fullmatch(r"([-+0-9.eE]+)\s*(deg|rad)?", parts[0])
    if not amp:
        raise ParameterError(
            "text", text, f"signal {text!r}: amplitude {parts[0]!r} is not a number (with deg or rad for an angle)"
        )
    try:
        number = float(amp.group(1))
        numbers = [float(p) for p in parts[1:]]
    except ValueError as exc:
        raise ParameterError("text", text, f"signal {text!r}: {exc}") from exc
    unit = amp.group(2)
    if name in ANGLE_INPUTS and unit is None:
        raise ParameterError(
            "text",
            text,
            f"signal {text!r}: {name} is an angle, so its amplitude needs a unit: {amp.group(1)}deg or "
            f"{math.radians(number):.2g}rad ({amp.group(1)} rad would be {math.degrees(number):.4g} deg)",
        )
    if name not in ANGLE_INPUTS and unit is not None:
        own = next((s.unit for s in INPUTS if s.name == name), f"{name}'s unit")
        raise ParameterError(
            "text",
            text,
            f"signal {text!r}: {name} is not an angle input ({', '.join(ANGLE_INPUTS)}), so its "
            f"amplitude {parts[0]!r} takes no {unit}; give a bare number in {own}",
        )
    amplitude = number * _UNITS[unit] if unit else number
    if kind == "3211":
        if len(numbers) != 2:
            raise ParameterError("text", text, f"signal {text!r}: 3211 takes amplitude:start:step_duration")
        a = amplitude
        return name, multistep([a, a, a, -a, -a, a, -a], numbers[0], numbers[1])
    make, n_args = _KINDS[kind]
    if len(numbers) != n_args - 1:
        raise ParameterError("text", text, f"signal {text!r}: {kind} takes {n_args} numbers separated by ':'")
    return name, make(amplitude, *numbers)  # type: ignore[operator]
