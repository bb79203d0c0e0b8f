"""Names, units and descriptions of the model's states, inputs and outputs."""

from __future__ import annotations

import dataclasses
import functools
import operator
import sys
from collections.abc import Iterable, Mapping
from types import MappingProxyType
from typing import Any, SupportsIndex, overload

import casadi as ca
import numpy as np

from .errors import ParameterError, ParameterTypeError, UnknownNameError


@dataclasses.dataclass(frozen=True)
class SignalInfo:
    """One named signal of the model.

    Attributes
    ----------
    name : str
        Identifier used throughout beaver_cas (e.g. ``'alpha'``, ``'P_kW'``).
    unit : str
        Unit, ``'-'`` for dimensionless, ``'g'`` for multiples of g₀ (`beaver_cas.atmosphere.G0`).
    description : str
        What the signal is.
    """

    name: str
    unit: str
    description: str


class Signals(tuple[SignalInfo, ...]):
    """A tuple of `SignalInfo` that also answers by name.

    ``STATES.index('phi')`` is 8, ``'phi' in STATES`` is True and ``STATES['phi']`` is the
    `SignalInfo` of φ; position, slices, iteration and comparison are a tuple's (a slice is again
    a `Signals`). ``names`` are the names in order. An unknown name raises a `ParameterError`
    (a ``ValueError``, as ``tuple.index`` does) listing the valid ones; ``STATES['x']`` raises its
    `UnknownNameError`, which is also a ``KeyError``, as a mapping's lookup does.

    Parameters
    ----------
    infos : iterable of SignalInfo
        The signals, each name once.
    """

    def __new__(cls, infos: Iterable[SignalInfo] = ()) -> Signals:
        items = tuple(infos)
        for info in items:
            if not isinstance(info, SignalInfo):
                raise ParameterTypeError("infos", info, f"infos: {info!r} is not a SignalInfo")
        names = [info.name for info in items]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            shown = ", ".join(map(repr, repeated))
            raise ParameterError("infos", names, f"infos: {shown} appear more than once; each signal may appear once")
        return super().__new__(cls, items)

    def __reduce__(self) -> tuple[type[Signals], tuple[tuple[SignalInfo, ...]]]:
        return (type(self), (tuple(self),))

    @functools.cached_property
    def names(self) -> tuple[str, ...]:
        """The signals' names, in order."""
        return tuple(info.name for info in self)

    @functools.cached_property
    def _positions(self) -> dict[str, int]:
        return {name: i for i, name in enumerate(self.names)}

    def index(self, value: str | SignalInfo, start: SupportsIndex = 0, stop: SupportsIndex = sys.maxsize) -> int:
        """Position of the signal ``value``, given by name (or as its `SignalInfo`), between ``start`` and
        ``stop`` (as ``tuple.index``); `ParameterError` if absent."""
        if isinstance(value, str):
            position = self._positions.get(value)
            if position is not None and operator.index(start) <= position < operator.index(stop):
                return position
            raise ParameterError("name", value, f"name: unknown signal {value!r}; valid: {', '.join(self.names)}")
        return super().index(value, start, stop)

    def __contains__(self, value: object) -> bool:
        if isinstance(value, str):
            return value in self._positions
        return super().__contains__(value)

    @overload
    def __getitem__(self, key: SupportsIndex | str) -> SignalInfo: ...

    @overload
    def __getitem__(self, key: slice) -> Signals: ...

    def __getitem__(self, key: SupportsIndex | str | slice) -> SignalInfo | Signals:
        if isinstance(key, str):
            if key not in self._positions:
                message = f"name: unknown signal {key!r}; valid: {', '.join(self.names)}"
                raise UnknownNameError("name", key, message, self.names)
            return super().__getitem__(self._positions[key])
        if isinstance(key, slice):
            return Signals(super().__getitem__(key))
        return super().__getitem__(key)


STATES: Signals = Signals(
    (
        SignalInfo("V", "m/s", "true airspeed"),
        SignalInfo("alpha", "rad", "angle of attack"),
        SignalInfo("beta", "rad", "sideslip angle"),
        SignalInfo("p", "rad/s", "roll rate (body x)"),
        SignalInfo("q", "rad/s", "pitch rate (body y)"),
        SignalInfo("r", "rad/s", "yaw rate (body z)"),
        SignalInfo("psi", "rad", "yaw (heading) angle"),
        SignalInfo("theta", "rad", "pitch angle"),
        SignalInfo("phi", "rad", "roll angle"),
        SignalInfo("xe", "m", "position north (Earth x)"),
        SignalInfo("ye", "m", "position east (Earth y)"),
        SignalInfo("H", "m", "altitude above sea level"),
    )
)
"""The 12 states, in FDC's order (index them by position or by name: ``STATES.index('phi')``)."""

INPUTS: Signals = Signals(
    (
        SignalInfo("de", "rad", "elevator deflection, positive trailing edge down"),
        SignalInfo("da", "rad", "aileron deflection (right minus left), positive rolls left"),
        SignalInfo("dr", "rad", "rudder deflection, positive trailing edge left"),
        SignalInfo("df", "rad", "flap deflection, positive down"),
        SignalInfo("n", "RPM", "engine speed"),
        SignalInfo("pz", '"Hg', "manifold pressure"),
        SignalInfo("uw", "m/s", "air-mass velocity over the ground along body x"),
        SignalInfo("vw", "m/s", "air-mass velocity over the ground along body y"),
        SignalInfo("ww", "m/s", "air-mass velocity over the ground along body z"),
        SignalInfo("uw_dot", "m/s^2", "rate of change of uw in the body axes"),
        SignalInfo("vw_dot", "m/s^2", "rate of change of vw in the body axes"),
        SignalInfo("ww_dot", "m/s^2", "rate of change of ww in the body axes"),
    )
)
"""The 12 inputs, in FDC's order (index them by position or by name: ``INPUTS.index('pz')``)."""

STATE_NAMES: tuple[str, ...] = STATES.names
"""The names of the 12 states, in order: ``STATE_NAMES.index('phi')`` is 8."""
INPUT_NAMES: tuple[str, ...] = INPUTS.names
"""The names of the 12 inputs, in order."""


@dataclasses.dataclass(frozen=True)
class Layout:
    """Where each named signal sits in one vector (x or u), and the vector's named parts.

    Attributes
    ----------
    signals : tuple[SignalInfo, ...]
        The vector's signals, in order.
    parts : Mapping[str, tuple[str, str]]
        Named contiguous parts, each by its first and last signal.
    """

    signals: tuple[SignalInfo, ...]
    parts: Mapping[str, tuple[str, str]]

    @property
    def size(self) -> int:
        """Length of the vector."""
        return len(self.signals)

    @property
    def names(self) -> tuple[str, ...]:
        """The signals' names, in order."""
        return tuple(s.name for s in self.signals)

    def index(self, name: str) -> int:
        """Position of the signal ``name``; a `ParameterError` listing the valid names if unknown."""
        names = self.names
        if name not in names:
            raise ParameterError("name", name, f"name: unknown signal {name!r}; valid: {', '.join(names)}")
        return names.index(name)

    def slice(self, part: str) -> slice:
        """The positions of the named part ``part``, e.g. ``U.slice('wind')``; a `ParameterError` if unknown."""
        if part not in self.parts:
            raise ParameterError("part", part, f"part: unknown part {part!r}; valid: {', '.join(self.parts)}")
        first, last = self.parts[part]
        return slice(self.index(first), self.index(last) + 1)


@dataclasses.dataclass(frozen=True)
class Parts:
    """A vector made of named parts of given sizes, in order: where each part sits, and packing and unpacking.

    The loops of `beaver_cas.closedloop` describe their state, discrete-state, per-slot and per-run
    vectors this way, so that whoever packs a vector and whoever reads it use one definition.

    Attributes
    ----------
    sizes : Mapping[str, int]
        The parts' lengths by name, in the vector's order.
    """

    sizes: Mapping[str, int]

    def __post_init__(self) -> None:
        object.__setattr__(self, "sizes", MappingProxyType(dict(self.sizes)))

    @property
    def size(self) -> int:
        """Length of the vector."""
        return sum(self.sizes.values())

    def slice(self, part: str) -> slice:
        """The positions of ``part``; `ParameterError` listing the parts if unknown."""
        start = 0
        for name, size in self.sizes.items():
            if name == part:
                return slice(start, start + size)
            start += size
        raise ParameterError("part", part, f"part: unknown part {part!r}; valid: {', '.join(self.sizes)}")

    def unpack(self, vector: Any) -> dict[str, Any]:
        """Every part of ``vector`` (rows of a column vector, a CasADi expression or a 1-D/2-D array) by name."""
        return {name: vector[self.slice(name)] for name in self.sizes}

    def pack(self, parts: Mapping[str, Any]) -> np.ndarray:
        """The numpy vector of ``parts``, one entry per part: 1-D parts give a vector, 2-D parts (rows of
        the part, one column per slot or run) a matrix; a missing, unknown or mis-sized part is refused."""
        missing = [name for name in self.sizes if name not in parts]
        extra = [name for name in parts if name not in self.sizes]
        if missing or extra:
            raise ParameterError("parts", sorted(parts), f"parts: missing {missing}, unknown {extra}")
        blocks = [np.atleast_1d(np.asarray(parts[name], dtype=float)) for name in self.sizes]
        for (name, size), block in zip(self.sizes.items(), blocks):
            if block.shape[0] != size:
                raise ParameterError("parts", name, f"parts[{name!r}] has {block.shape[0]} rows, expected {size}")
        return np.concatenate(blocks, axis=0) if blocks else np.zeros(0)

    def stack(self, parts: Mapping[str, Any]) -> ca.SX:
        """The CasADi column vector of ``parts`` (expressions or numbers), in the vector's order."""
        return ca.vertcat(*(parts[name] for name in self.sizes)) if self.sizes else ca.SX(0, 1)


X = Layout(
    STATES,
    MappingProxyType(
        {
            "dynamic": ("V", "r"),  # the six states of the force and moment equations (zero in a trim)
            "air": ("V", "beta"),  # V, alpha, beta
            "rates": ("p", "r"),  # body rates
            "attitude": ("psi", "phi"),  # Euler angles
            "position": ("xe", "H"),  # north, east, altitude
        }
    ),
)
"""Layout of the state vector x: ``X.index('H')`` is 11, ``X.slice('position')`` is x[9:12]."""

U = Layout(
    INPUTS,
    MappingProxyType(
        {
            "controls": ("de", "pz"),  # control surfaces and engine
            "surfaces": ("de", "df"),
            "engine": ("n", "pz"),
            "wind": ("uw", "ww"),  # air-mass velocity along the body axes
            "wind_rates": ("uw_dot", "ww_dot"),
        }
    ),
)
"""Layout of the input vector u: ``U.slice('wind')`` is u[6:9], ``U.slice('wind_rates')`` u[9:12]."""

N_X = X.size
"""Number of states (12)."""
N_U = U.size
"""Number of inputs (12)."""

DISPLAY_DEGREES = frozenset(
    {"alpha", "beta", "psi", "theta", "phi", "de", "da", "dr", "df", "gamma", "gamma_air", "chi", "Phi"}
)
"""Signals in rad that tables and plots show in degrees."""
DISPLAY_DEGREES_PER_S = frozenset({"p", "q", "r"})
"""Signals in rad/s that tables and plots show in deg/s."""
