"""Flight conditions to trim for (FDC's ACTRIM menu, plus a steady sideslip).

Every condition is a frozen dataclass in SI units and radians, validated at construction. The
common fields come from `Condition`: the airspeed ``V`` and altitude ``H`` (positional), then,
keyword-only, the power setting, flaps, engine speed and heading. The power setting is given
either as the flight-path angle ``gamma`` (the manifold pressure is solved for) or as the manifold
pressure ``pz`` (γ is solved for); giving neither means γ = 0.

Each condition declares what trim needs of it, so a new condition is one new class:

- its own fields, each with its unit and valid range in the field's metadata (an `Interval`, or
  ``(lo, hi, open)``; the ranges of the common fields and of the body rates are the model's own
  domain `beaver_cas.model.DOMAIN`, so an absurd value is refused when the condition is built, not by
  the trim);
- `Condition.trim_parameters`: the names of its numbers that enter the trim equations, and
  `Condition.own_values` their values;
- `Condition.lateral_unknown`: the lateral unknown of its trim (β, or φ when β is given);
- `Condition.motion`: the constraints it adds, as the sideslip, attitude and body rates of the
  trimmed state in terms of the trim's unknowns (using the inverse kinematics of
  `beaver_cas.kinematics`);
- `Condition.trim_key`: what shapes its trim equations besides its numbers;
- optionally, each field's command-line option (``option`` in its metadata, with ``help`` and the
  fields that ``needs`` one of to act) and `Condition.from_options`, which builds the condition from
  the fields given on the command line.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Mapping
from typing import Any, ClassVar, Literal, NamedTuple

import casadi as ca
import numpy as np

from . import kinematics
from ._checks import Interval, require_finite, require_range
from ._types import Scalar
from .atmosphere import atmosphere
from .errors import ParameterError, ParameterTypeError
from .model import DOMAIN
from .variables import U, X

_HALF_PI = 0.5 * math.pi
_OPEN_HALF_TURN = Interval(-_HALF_PI, _HALF_PI, "rad", open_lo=True, open_hi=True)

CONDITION_TYPES: dict[str, type[Condition]] = {}
"""Condition classes by class name (used to read saved trims); every subclass adds itself."""

_STATE_FUNCTIONS: dict[tuple[Any, ...], ca.Function] = {}
_STATE_LOCK = threading.Lock()

GAMMA_MAX = math.radians(30.0)
"""Largest |γ| of a condition, and the bound of γ when it is a trim unknown [rad] (a steady climb or
descent of the Beaver is within about ±10°)."""
_GAMMA = Interval(-GAMMA_MAX, GAMMA_MAX, "rad")
_RADIUS = Interval(DOMAIN["xe"].lo, DOMAIN["xe"].hi, "m")

COMMON_PARAMETERS: tuple[str, ...] = ("V", "H", "psi", "df", "n", "power")
"""Names of the numbers every condition gives the trim equations (``power`` is γ [rad] or p_z ["Hg])."""


def _number(
    unit: str,
    default: Any = None,
    valid: Interval | None = None,
    *,
    option: str | None = None,
    help: str = "",
    needs: tuple[str, ...] = (),
) -> Any:
    """A numeric dataclass field in ``unit``, optionally with a valid range.

    ``option`` is its command-line option without the dashes (given in degrees, and ending in ``-deg``,
    for a field in rad or rad/s), ``help`` what the option does, and ``needs`` the fields of the same
    condition of which one must be given for the option to act.
    """
    return dataclasses.field(
        default=default, metadata={"unit": unit, "valid": valid, "option": option, "help": help, "needs": needs}
    )


def _choice(
    choices: tuple[str, ...], default: str, *, option: str | None = None, help: str = "", needs: tuple[str, ...] = ()
) -> Any:
    """A dataclass field that takes one of ``choices``; ``option``, ``help`` and ``needs`` as for `_number`."""
    return dataclasses.field(
        default=default, metadata={"choices": choices, "option": option, "help": help, "needs": needs}
    )


def field_range(field: dataclasses.Field[Any]) -> Interval | None:
    """The valid range of the numeric condition field ``field`` (its metadata's ``valid``), or None for any
    finite number.

    ``valid`` is an `Interval`, or ``(lo, hi, open)`` with both ends open or closed, in the field's unit.
    """
    valid = field.metadata.get("valid")
    if valid is None or isinstance(valid, Interval):
        return valid
    lo, hi, open_ = valid
    return Interval(lo, hi, field.metadata.get("unit", ""), open_lo=open_, open_hi=open_)


class TrimVariables(NamedTuple):
    """Symbols of the trim equations that a condition's `Condition.motion` may use.

    ``V`` [m/s], ``alpha`` and ``gamma`` [rad] (γ is a parameter or an unknown, depending on the
    power setting), the local gravity ``g`` [m/s²], ``lateral`` (the unknown named by
    `Condition.lateral_unknown`) and ``own``: the condition's own parameters by the names of
    `Condition.trim_parameters`.
    """

    V: Scalar
    alpha: Scalar
    gamma: Scalar
    g: Scalar
    lateral: Scalar
    own: Mapping[str, Scalar]


class Motion(NamedTuple):
    """Sideslip, attitude and body rates of a trimmed state.

    Attributes
    ----------
    beta : sideslip β [rad]. theta : pitch angle θ [rad]. phi : roll angle φ [rad].
    rates : the body rates p, q, r [rad/s].
    """

    beta: Scalar
    theta: Scalar
    phi: Scalar
    rates: kinematics.BodyRates


def steady_motion(
    v: TrimVariables, beta: Scalar, phi: Scalar, psi_dot: Scalar = 0.0, theta_dot: Scalar = 0.0, phi_dot: Scalar = 0.0
) -> Motion:
    """The motion at the flight-path angle γ of ``v`` with the given sideslip, roll angle and Euler rates.

    Parameters
    ----------
    v : the trim's symbols. beta : sideslip β [rad]. phi : roll angle φ [rad].
    psi_dot, theta_dot, phi_dot : Euler angle rates ψ̇, θ̇, φ̇ [rad/s].
    """
    theta = kinematics.pitch_for_climb(v.alpha, beta, phi, v.gamma)
    return Motion(beta, theta, phi, kinematics.body_rates(psi_dot, theta_dot, phi_dot, theta, phi))


@dataclasses.dataclass(frozen=True)
class Condition:
    """Common fields and behaviour of the flight conditions (not instantiated itself).

    Parameters
    ----------
    V : true airspeed [m/s], within the model's domain [1, 200] m/s.
    H : altitude [m], within [0, 11000] m.
    gamma : flight-path angle [rad], keyword-only, within ±`GAMMA_MAX` (±30°); or give ``pz``.
        Neither means γ = 0.
    pz : manifold pressure ["Hg], keyword-only, within (0, 60] "Hg; γ is then solved for.
    df : flap deflection [rad], keyword-only, within ±90° (the trim refuses a setting beyond the
        aircraft's limits).
    n : engine speed [RPM], keyword-only, within (0, 5000] RPM.
    psi : heading [rad], keyword-only, within ±1e6 rad.

    Every range is that of `beaver_cas.model.DOMAIN` but γ's; a value outside it raises
    `ParameterError` naming the field (``'WingsLevel.V'``), a value that is not a number
    `ParameterError` too.
    """

    kind: ClassVar[str]
    trim_parameters: ClassVar[tuple[str, ...]] = ()
    lateral_unknown: ClassVar[Literal["beta", "phi"]] = "beta"

    V: float = _number("m/s", dataclasses.MISSING, DOMAIN["V"], option="V", help="True airspeed")
    H: float = _number("m", dataclasses.MISSING, DOMAIN["H"], option="H", help="Altitude")
    _: dataclasses.KW_ONLY
    gamma: float | None = _number(
        "rad", None, _GAMMA, option="gamma-deg", help="Flight-path angle, p_z solved for (0 unless --pz is given)"
    )
    pz: float | None = _number('"Hg', None, DOMAIN["pz"], option="pz", help="Manifold pressure, gamma solved for")
    df: float = _number("rad", 0.0, DOMAIN["df"], option="flaps-deg", help="Flap deflection")
    n: float = _number("RPM", 1800.0, DOMAIN["n"], option="n", help="Engine speed")
    psi: float = _number("rad", 0.0, DOMAIN["psi"], option="psi-deg", help="Heading")

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        CONDITION_TYPES[cls.__name__] = cls

    def __post_init__(self) -> None:
        """Store every numeric field as a float, finite and within its range; check γ and p_z."""
        cls = type(self).__name__
        if type(self) is Condition:
            raise ParameterTypeError(
                "Condition",
                Condition,
                "Condition is the base of the flight conditions: use WingsLevel, SteadyTurn, ...",
            )
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            label = f"{cls}.{field.name}"
            choices = field.metadata.get("choices")
            if choices is not None and (not isinstance(value, str) or value not in choices):
                valid = ", ".join(map(repr, choices))
                raise ParameterError(label, value, f"{label} = {value!r} must be one of {valid}")
            if "unit" not in field.metadata:
                continue
            if value is None and field.default is None:
                continue
            interval = field_range(field)
            if interval is None:
                number = require_finite(label, value)
            else:
                lo, hi, unit = interval.lo, interval.hi, field.metadata["unit"]
                number = require_range(label, value, lo, hi, unit, open_lo=interval.open_lo, open_hi=interval.open_hi)
            object.__setattr__(self, field.name, number)
        if self.gamma is not None and self.pz is not None:
            raise ParameterError(
                f"{cls}.pz",
                self.pz,
                f'{cls}: give gamma = {self.gamma!r} rad or pz = {self.pz!r} "Hg, not both '
                "(the other one is solved for)",
            )

    @classmethod
    def own_fields(cls) -> tuple[dataclasses.Field[Any], ...]:
        """The fields of this kind of condition beyond the common ones of `Condition`."""
        common = {f.name for f in dataclasses.fields(Condition)}
        return tuple(f for f in dataclasses.fields(cls) if f.name not in common)

    @classmethod
    def from_options(cls, common: Mapping[str, Any], own: Mapping[str, Any]) -> Condition:
        """The condition of the fields given on the command line (SI units, radians).

        Parameters
        ----------
        common : the given fields of `Condition` by name.
        own : the given fields of this kind by name (at least one).
        """
        return cls(**common, **own)

    @property
    def power_given(self) -> Literal["gamma", "pz"]:
        """Which of γ and p_z the condition fixes (the other is solved for)."""
        return "pz" if self.pz is not None else "gamma"

    def trim_key(self) -> tuple[Any, ...]:
        """What shapes the trim equations besides the numbers: the kind, the power setting, and options."""
        return (type(self), self.power_given)

    def unknowns(self) -> tuple[str, ...]:
        """Names of the trim unknowns: α, the lateral unknown, δe, δa, δr and p_z (or γ)."""
        return ("alpha", self.lateral_unknown, "de", "da", "dr", "pz" if self.power_given == "gamma" else "gamma")

    def parameter_values(self) -> tuple[float, ...]:
        """The numbers of `COMMON_PARAMETERS` followed by those of `trim_parameters` (SI units, radians)."""
        power = self.pz if self.pz is not None else (self.gamma or 0.0)
        return (self.V, self.H, self.psi, self.df, self.n, power, *self.own_values())

    def own_values(self) -> tuple[float, ...]:
        """Values of `trim_parameters`, in that order."""
        return ()

    def motion(self, v: TrimVariables) -> Motion:
        """Sideslip, attitude and body rates of the trimmed state in terms of the trim's symbols ``v``
        (`TrimVariables`)."""
        raise NotImplementedError(f"{type(self).__name__} does not define its motion")

    def turn_rate_at(self, gamma: float) -> float:
        """The turn rate ψ̇ [rad/s] asked for, at flight-path angle ``gamma`` [rad]."""
        return 0.0

    def flight_state(self, V: ca.SX, P: ca.SX, w: ca.SX) -> tuple[ca.SX, ca.SX]:
        """State and input (12 each) of this kind of condition as expressions of its trim unknowns.

        The trimmed state is at the origin (x_e = y_e = 0), in still air (the wind inputs zero).

        Parameters
        ----------
        V : the airspeed [m/s] (a parameter, or an unknown of a performance optimum).
        P : the parameters, ordered as `COMMON_PARAMETERS` then `trim_parameters`.
        w : the unknowns, ordered as `unknowns`.
        """
        par = dict(zip(COMMON_PARAMETERS + self.trim_parameters, ca.vertsplit(P), strict=True))
        unknown = dict(zip(self.unknowns(), ca.vertsplit(w), strict=True))
        gamma = unknown["gamma"] if self.power_given == "pz" else par["power"]
        pz = unknown["pz"] if self.power_given == "gamma" else par["power"]
        own = {k: par[k] for k in self.trim_parameters}
        alpha = unknown["alpha"]
        g = atmosphere(par["H"]).g
        m = self.motion(TrimVariables(V, alpha, gamma, g, unknown[self.lateral_unknown], own))
        state = {
            "V": V,
            "alpha": alpha,
            "beta": m.beta,
            **m.rates._asdict(),
            "psi": par["psi"],
            "theta": m.theta,
            "phi": m.phi,
            "xe": 0.0,
            "ye": 0.0,
            "H": par["H"],
        }
        still_air: dict[str, Scalar] = dict.fromkeys(U.names[U.slice("wind")] + U.names[U.slice("wind_rates")], 0.0)
        inputs = {
            "de": unknown["de"],
            "da": unknown["da"],
            "dr": unknown["dr"],
            "df": par["df"],
            "n": par["n"],
            "pz": pz,
            **still_air,
        }
        return ca.vertcat(*(state[name] for name in X.names)), ca.vertcat(*(inputs[name] for name in U.names))

    def state_function(self) -> ca.Function:
        """``(w, P) -> (x, u)`` of `flight_state` at the given airspeed ``P[0]``, built once per `trim_key`."""
        key = self.trim_key()
        with _STATE_LOCK:
            function = _STATE_FUNCTIONS.get(key)
            if function is None:
                P = ca.SX.sym("P", len(COMMON_PARAMETERS) + len(self.trim_parameters))
                w = ca.SX.sym("w", len(self.unknowns()))
                x, u = self.flight_state(P[0], P, w)
                function = ca.Function("trim_point", [w, P], [x, u], ["w", "P"], ["x", "u"])
                _STATE_FUNCTIONS[key] = function
            return function

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form, with the condition's kind."""
        return {"kind": type(self).__name__, **dataclasses.asdict(self)}

    def __str__(self) -> str:
        values = dataclasses.asdict(self).items()
        fields = ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v!r}" for k, v in values if v is not None)
        return f"{type(self).__name__}({fields})"


@dataclasses.dataclass(frozen=True, kw_only=True)
class WingsLevel(Condition):
    """Steady straight wings-level flight, climbing or descending at γ.

    Parameters
    ----------
    V, H, gamma, pz, df, n, psi : as for `Condition` (V and H positional, the rest keyword-only).
    """

    kind: ClassVar[str] = "wings level"

    def motion(self, v: TrimVariables) -> Motion:
        """β solved for, φ = 0, no rotation."""
        return steady_motion(v, v.lateral, 0.0)


@dataclasses.dataclass(frozen=True, kw_only=True)
class SteadyTurn(Condition):
    """Steady turn at constant ψ̇, coordinated (no lateral load factor) or at a given bank.

    Parameters
    ----------
    V, H, gamma, pz, df, n, psi : as for `Condition`.
    turn_rate : ψ̇ [rad/s], positive to the right, within the model's body-rate domain ±10 rad/s;
        or give ``radius``.
    radius : radius of the flight path's horizontal projection [m], positive for a right turn,
        0 < |radius| <= 1e7 m (the model's distance domain) and V / |radius| <= 10 rad/s;
        ψ̇ = V cos γ / radius (FDC uses V / radius).
    coordinated : True for a coordinated turn (φ solved for, lateral load factor zero);
        False for an uncoordinated turn at the bank angle ``phi`` (β solved for).
    phi : roll angle [rad] of an uncoordinated turn, |phi| < 90°.

    A coordinated turn uses the local g(H) in G = ψ̇V/g, so that the lateral load factor is
    exactly zero (FDC uses g₀).
    """

    kind: ClassVar[str] = "steady turn"
    trim_parameters: ClassVar[tuple[str, ...]] = ("turn_rate", "radius_inv", "phi")

    turn_rate: float | None = _number(
        "rad/s", None, DOMAIN["r"], option="turn-rate-deg", help="Steady turn at this yaw rate"
    )
    radius: float | None = _number("m", None, _RADIUS, option="radius", help="Steady turn of this radius (+ right)")
    coordinated: bool = True
    phi: float | None = _number(
        "rad",
        None,
        _OPEN_HALF_TURN,
        option="phi-deg",
        needs=("turn_rate", "radius"),
        help="Uncoordinated turn at this roll angle",
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if (self.turn_rate is None) == (self.radius is None):
            raise ParameterError(
                "SteadyTurn.turn_rate",
                self.turn_rate,
                f"SteadyTurn: give turn_rate or radius, exactly one (got turn_rate = {self.turn_rate!r}, "
                f"radius = {self.radius!r})",
            )
        if self.radius is not None:
            if self.radius == 0.0:
                message = "SteadyTurn.radius = 0.0 is invalid: |radius| must be > 0 m"
                raise ParameterError("SteadyTurn.radius", 0.0, message)
            rate_max = DOMAIN["r"].hi
            if self.V / abs(self.radius) > rate_max:
                raise ParameterError(
                    "SteadyTurn.radius",
                    self.radius,
                    f"SteadyTurn.radius = {self.radius!r} m is too small: at V = {self.V!r} m/s it turns at "
                    f"{self.V / abs(self.radius):.6g} rad/s, beyond the model's body-rate domain of {rate_max:g} "
                    f"rad/s; |radius| must be >= {self.V / rate_max:.6g} m",
                )
        if not isinstance(self.coordinated, (bool, np.bool_)):
            message = f"SteadyTurn.coordinated = {self.coordinated!r} must be True or False"
            raise ParameterTypeError("SteadyTurn.coordinated", self.coordinated, message)
        object.__setattr__(self, "coordinated", bool(self.coordinated))
        if self.coordinated and self.phi is not None:
            raise ParameterError(
                "SteadyTurn.phi",
                self.phi,
                f"SteadyTurn.phi = {self.phi!r} is only for coordinated=False (a coordinated turn solves for phi)",
            )
        if not self.coordinated and self.phi is None:
            message = "SteadyTurn.phi is required when coordinated=False (the roll angle of the turn, rad)"
            raise ParameterError("SteadyTurn.phi", None, message)

    @classmethod
    def from_options(cls, common: Mapping[str, Any], own: Mapping[str, Any]) -> Condition:
        """A coordinated turn, or an uncoordinated one when the roll angle ``phi`` is given."""
        return cls(**common, **own, coordinated=own.get("phi") is None)

    def trim_key(self) -> tuple[Any, ...]:
        """Kind, power setting and whether the turn is coordinated."""
        return (*super().trim_key(), self.coordinated)

    def own_values(self) -> tuple[float, ...]:
        """ψ̇ (0 when a radius is given), 1/radius (0 when a rate is given) and φ (0 when coordinated)."""
        return (self.turn_rate or 0.0, 0.0 if self.radius is None else 1.0 / self.radius, self.phi or 0.0)

    def motion(self, v: TrimVariables) -> Motion:
        """ψ̇ = turn_rate + V cos γ / radius; φ from the turn coordination, or given with β solved for."""
        psi_dot = v.own["turn_rate"] + v.V * ca.cos(v.gamma) * v.own["radius_inv"]
        beta = v.lateral
        if self.coordinated:
            phi = kinematics.coordinated_bank(v.alpha, beta, psi_dot * v.V / v.g, v.gamma)
        else:
            phi = v.own["phi"]
        return steady_motion(v, beta, phi, psi_dot=psi_dot)

    def turn_rate_at(self, gamma: float) -> float:
        """``turn_rate``, or V cos γ / radius."""
        if self.turn_rate is not None:
            return self.turn_rate
        return self.V * math.cos(gamma) / self.radius  # type: ignore[operator]


@dataclasses.dataclass(frozen=True, kw_only=True)
class PullUp(Condition):
    """Steady pull-up: wings level at the instant θ̇ = ``pitch_rate`` [rad/s].

    Only ẋ₁…₆ = 0 holds, at that instant. ``pitch_rate`` is within the model's body-rate domain
    ±10 rad/s. Other parameters as for `Condition`.
    """

    kind: ClassVar[str] = "pull-up"
    trim_parameters: ClassVar[tuple[str, ...]] = ("pitch_rate",)

    pitch_rate: float = _number("rad/s", 0.0, DOMAIN["q"], option="pull-up-rate-deg", help="Pull-up at this pitch rate")

    def own_values(self) -> tuple[float, ...]:
        """θ̇."""
        return (self.pitch_rate,)

    def motion(self, v: TrimVariables) -> Motion:
        """β solved for, φ = 0, θ̇ = pitch_rate."""
        return steady_motion(v, v.lateral, 0.0, theta_dot=v.own["pitch_rate"])


@dataclasses.dataclass(frozen=True, kw_only=True)
class SteadyRoll(Condition):
    """Steady roll at ``roll_rate`` [rad/s] about the stability or the body x axis.

    For ``axis='stability'`` (FDC's default) the rate is about the stability x axis
    (p = φ̇ cos α, r = φ̇ sin α); for ``'body'`` p = φ̇. Only ẋ₁…₆ = 0 holds, at that instant.
    ``roll_rate`` is within the model's body-rate domain ±10 rad/s. Other parameters as for `Condition`.
    """

    kind: ClassVar[str] = "steady roll"
    trim_parameters: ClassVar[tuple[str, ...]] = ("roll_rate",)

    roll_rate: float = _number("rad/s", 0.0, DOMAIN["p"], option="roll-rate-deg", help="Steady roll at this rate")
    axis: Literal["stability", "body"] = _choice(
        ("stability", "body"), "stability", option="roll-axis", needs=("roll_rate",), help="Axis of the steady roll"
    )

    def trim_key(self) -> tuple[Any, ...]:
        """Kind, power setting and roll axis."""
        return (*super().trim_key(), self.axis)

    def own_values(self) -> tuple[float, ...]:
        """The roll rate."""
        return (self.roll_rate,)

    def motion(self, v: TrimVariables) -> Motion:
        """β solved for, φ = 0, rolling about the chosen axis."""
        rate = v.own["roll_rate"]
        if self.axis == "body":
            return steady_motion(v, v.lateral, 0.0, phi_dot=rate)
        level = steady_motion(v, v.lateral, 0.0)
        return level._replace(rates=kinematics.BodyRates(rate * ca.cos(v.alpha), 0.0, rate * ca.sin(v.alpha)))


@dataclasses.dataclass(frozen=True, kw_only=True)
class SteadySideslip(Condition):
    """Steady straight flight at a given sideslip ``beta`` [rad] (e.g. a crosswind approach).

    The roll angle, aileron and rudder are solved for; not in FDC. ``beta`` is within the model's
    domain |β| < 90°. Other parameters as for `Condition`.
    """

    kind: ClassVar[str] = "steady sideslip"
    trim_parameters: ClassVar[tuple[str, ...]] = ("beta",)
    lateral_unknown: ClassVar[Literal["beta", "phi"]] = "phi"

    beta: float = _number("rad", 0.0, DOMAIN["beta"], option="sideslip-deg", help="Steady straight sideslip")

    def own_values(self) -> tuple[float, ...]:
        """β."""
        return (self.beta,)

    def motion(self, v: TrimVariables) -> Motion:
        """β given, φ solved for, no rotation."""
        return steady_motion(v, v.own["beta"], v.lateral)
