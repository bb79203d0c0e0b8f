"""Flight conditions to trim for (FDC's ACTRIM menu, plus a steady sideslip).

Every condition is a frozen dataclass in SI units and radians, validated at construction.
The power setting is given either as the flight-path angle ``gamma`` (the manifold pressure is
solved for) or as the manifold pressure ``pz`` (γ is solved for); giving neither means γ = 0.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar, Literal

from ._checks import require_finite, require_range
from .atmosphere import H_MAX

_HALF_PI = 0.5 * math.pi
_RANGES: dict[str, tuple[float, float, str, bool]] = {
    "V": (0.0, math.inf, "m/s", True),
    "H": (0.0, H_MAX, "m", False),
    "n": (0.0, math.inf, "RPM", True),
    "pz": (0.0, math.inf, '"Hg', True),
    "gamma": (-_HALF_PI, _HALF_PI, "rad", True),
    "phi": (-_HALF_PI, _HALF_PI, "rad", True),
    "beta": (-_HALF_PI, _HALF_PI, "rad", True),
}
"""Valid range of the numeric fields that have one: (lo, hi, unit, whether both ends are open)."""
_NOT_NUMERIC = frozenset({"coordinated", "axis"})


class Condition:
    """Common behaviour of the flight conditions (not instantiated itself)."""

    kind: ClassVar[str]
    V: float
    H: float
    gamma: float | None
    pz: float | None
    df: float
    n: float
    psi: float

    def __post_init__(self) -> None:
        """Store every numeric field as a float, finite and within its range; check γ and p_z."""
        cls = type(self).__name__
        for field in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, field.name)
            if field.name in _NOT_NUMERIC or (value is None and field.default is None):
                continue
            label = f"{cls}.{field.name}"
            if field.name in _RANGES:
                lo, hi, unit, open_ = _RANGES[field.name]
                number = require_range(label, value, lo, hi, unit, open_lo=open_, open_hi=open_)
            else:
                number = require_finite(label, value)
            object.__setattr__(self, field.name, number)
        if self.gamma is not None and self.pz is not None:
            raise ValueError(
                f"{cls}: give gamma = {self.gamma!r} or pz = {self.pz!r}, not both (the other one is solved for)"
            )

    @property
    def power_given(self) -> Literal["gamma", "pz"]:
        """Which of γ and p_z the condition fixes (the other is solved for)."""
        return "pz" if self.pz is not None else "gamma"

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form, with the condition's kind."""
        return {"kind": type(self).__name__, **dataclasses.asdict(self)}  # type: ignore[call-overload]

    def __str__(self) -> str:
        values = dataclasses.asdict(self).items()  # type: ignore[call-overload]
        fields = ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v!r}" for k, v in values if v is not None)
        return f"{type(self).__name__}({fields})"


@dataclasses.dataclass(frozen=True, eq=True, repr=True)
class WingsLevel(Condition):
    """Steady straight wings-level flight, climbing or descending at γ.

    Parameters
    ----------
    V : true airspeed [m/s].
    H : altitude [m].
    gamma : flight-path angle [rad]; or give ``pz``. Neither means γ = 0.
    pz : manifold pressure ["Hg]; γ is then solved for.
    df : flap deflection [rad].
    n : engine speed [RPM].
    psi : heading [rad].
    """

    kind: ClassVar[str] = "wings level"
    V: float
    H: float
    gamma: float | None = None
    pz: float | None = None
    df: float = 0.0
    n: float = 1800.0
    psi: float = 0.0


@dataclasses.dataclass(frozen=True, eq=True, repr=True)
class SteadyTurn(Condition):
    """Steady turn at constant ψ̇, coordinated (no lateral load factor) or at a given bank.

    Parameters
    ----------
    V, H, gamma, pz, df, n, psi : as for `WingsLevel`.
    turn_rate : ψ̇ [rad/s], positive to the right; or give ``radius``.
    radius : radius of the flight path's horizontal projection [m], positive for a right turn;
        ψ̇ = V cos γ / radius (FDC uses V / radius).
    coordinated : True for a coordinated turn (φ solved for, lateral load factor zero);
        False for an uncoordinated turn at the bank angle ``phi`` (β solved for).
    phi : roll angle [rad] of an uncoordinated turn.
    """

    kind: ClassVar[str] = "steady turn"
    V: float
    H: float
    turn_rate: float | None = None
    radius: float | None = None
    gamma: float | None = None
    pz: float | None = None
    coordinated: bool = True
    phi: float | None = None
    df: float = 0.0
    n: float = 1800.0
    psi: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if (self.turn_rate is None) == (self.radius is None):
            raise ValueError(
                f"SteadyTurn: give turn_rate or radius, exactly one (got turn_rate = {self.turn_rate!r}, "
                f"radius = {self.radius!r})"
            )
        if self.radius is not None and self.radius == 0.0:
            raise ValueError("SteadyTurn.radius = 0.0 is invalid: |radius| must be > 0 m")
        if not isinstance(self.coordinated, bool):
            raise TypeError(f"SteadyTurn.coordinated = {self.coordinated!r} must be True or False")
        if self.coordinated and self.phi is not None:
            raise ValueError(
                f"SteadyTurn.phi = {self.phi!r} is only for coordinated=False (a coordinated turn solves for phi)"
            )
        if not self.coordinated and self.phi is None:
            raise ValueError("SteadyTurn.phi is required when coordinated=False (the roll angle of the turn, rad)")


@dataclasses.dataclass(frozen=True, eq=True, repr=True)
class PullUp(Condition):
    """Steady pull-up: wings level at the instant θ̇ = ``pitch_rate`` [rad/s].

    Only ẋ₁…₆ = 0 holds, at that instant. Other parameters as for `WingsLevel`.
    """

    kind: ClassVar[str] = "pull-up"
    V: float
    H: float
    pitch_rate: float = 0.0
    gamma: float | None = None
    pz: float | None = None
    df: float = 0.0
    n: float = 1800.0
    psi: float = 0.0


@dataclasses.dataclass(frozen=True, eq=True, repr=True)
class SteadyRoll(Condition):
    """Steady roll at ``roll_rate`` [rad/s] about the stability or the body x axis.

    For ``axis='stability'`` (FDC's default) the rate is about the stability x axis
    (p = φ̇ cos α, r = φ̇ sin α); for ``'body'`` p = φ̇. Only ẋ₁…₆ = 0 holds, at that instant.
    Other parameters as for `WingsLevel`.
    """

    kind: ClassVar[str] = "steady roll"
    V: float
    H: float
    roll_rate: float = 0.0
    axis: Literal["stability", "body"] = "stability"
    gamma: float | None = None
    pz: float | None = None
    df: float = 0.0
    n: float = 1800.0
    psi: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.axis not in ("stability", "body"):
            raise ValueError(f"SteadyRoll.axis = {self.axis!r} must be 'stability' or 'body'")


@dataclasses.dataclass(frozen=True, eq=True, repr=True)
class SteadySideslip(Condition):
    """Steady straight flight at a given sideslip ``beta`` [rad] (e.g. a crosswind approach).

    The roll angle, aileron and rudder are solved for; not in FDC. Other parameters as for
    `WingsLevel`.
    """

    kind: ClassVar[str] = "steady sideslip"
    V: float
    H: float
    beta: float = 0.0
    gamma: float | None = None
    pz: float | None = None
    df: float = 0.0
    n: float = 1800.0
    psi: float = 0.0


CONDITION_TYPES: dict[str, type[Condition]] = {
    cls.__name__: cls for cls in (WingsLevel, SteadyTurn, PullUp, SteadyRoll, SteadySideslip)
}
"""Condition classes by class name (used to read saved trims)."""
