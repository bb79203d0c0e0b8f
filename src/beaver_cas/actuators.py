"""Actuator blocks (JSBSim's split of command and position): ``<input>_cmd`` in, ``<input>`` out.

Each factory returns a `Controller` whose output label is a model input (``de``, ``da``, ``dr``,
``df``, ``n``, ``pz``), so its output is added to the trim input; its input is the command
label (``de_cmd`` by default) that a controller writes. Effects apply in the order of the
blocks the user chains (e.g. ``rate_limit`` → ``first_order`` → the aircraft's position limits,
which `simulate` applies last, at the model input).
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import control

from ._checks import require_finite
from ._files import brief
from ._ops import saturate
from .aircraft import Aircraft
from .blocks import Controller, Expression, transport_delay
from .errors import ParameterError, ParameterTypeError
from .model import BeaverModel, default_model
from .variables import INPUTS

_CONTROLS = tuple(s.name for s in INPUTS[:6])
_RATES = {"de": "qcV", "da": "pb2V", "dr": "rb2V"}
"""The dimensionless rate each FDC actuator-and-cable model reads (cable stretch by hinge moments)."""


def _control(signal: str) -> str:
    if signal not in _CONTROLS:
        valid = ", ".join(_CONTROLS)
        raise ParameterError("signal", signal, f"signal = {signal!r} is not a control input; valid: {valid}")
    return signal


def _unit(signal: str) -> dict[str, str]:
    return {signal: next(s.unit for s in INPUTS if s.name == signal)}


def _position_limits(signal: str, limits: tuple[float, float] | None) -> tuple[float, float] | None:
    if limits is None:
        return None
    if isinstance(limits, (str, bytes)) or not isinstance(limits, Sequence) or len(limits) != 2:
        raise ParameterTypeError(
            "limits", limits, f"limits = {limits!r} must be None or (lower, upper) in the unit of {signal}"
        )
    lo, hi = (require_finite("limits", v) for v in limits)
    if not lo < hi:
        raise ParameterError("limits", limits, f"limits = {limits!r}: the lower limit must be below the upper one")
    return lo, hi


def _stops(rate: ca.SX, position: ca.SX, limits: tuple[float, float] | None) -> ca.SX:
    """The rate of a position that halts at its stops (it may leave a stop only inwards)."""
    if limits is None:
        return rate
    lo, hi = limits
    outward = ca.logic_or(ca.logic_and(position >= hi, rate > 0), ca.logic_and(position <= lo, rate < 0))
    return ca.if_else(outward, 0.0, rate)


def _position_output(position: ca.SX, limits: tuple[float, float] | None) -> ca.SX:
    return position if limits is None else saturate(position, *limits)


def _at_stops(limits: tuple[float, float] | None) -> dict[str, Expression]:
    if limits is None:
        return {}
    lo, hi = limits
    return {"position": lambda x, u: ca.logic_or(x[0] >= hi, x[0] <= lo)}


def first_order(
    signal: str, tau: float, command: str | None = None, limits: tuple[float, float] | None = None
) -> Controller:
    """First-order lag 1/(τs + 1) from ``command`` (``<signal>_cmd``) to the control ``signal``; τ [s].

    ``limits`` (lower, upper), in the signal's unit, are the actuator's stops: the position halts
    there; `beaver_cas.simulate.SimResult.saturation` reports the time at a stop as
    ``'<signal>_actuator.position'``.

    Parameters
    ----------
    signal : the control input driven (``de``, ``da``, ``dr``, ``df``, ``n``, ``pz``). tau : time constant τ [s], > 0.
    command : the input label; ``<signal>_cmd`` by default. limits : the stops, or None for none.
    """
    tau = require_finite("tau", tau, positive=True)
    signal = _control(signal)
    stops = _position_limits(signal, limits)
    return Controller(
        f"{signal}_actuator",
        ["position"],
        [command or f"{signal}_cmd"],
        [signal],
        lambda x, u: _stops((u[0] - x[0]) / tau, x[0], stops),
        lambda x, u: _position_output(x[0], stops),
        units=_unit(signal),
        saturations=_at_stops(stops),
    )


def second_order(
    signal: str, omega: float, zeta: float, command: str | None = None, limits: tuple[float, float] | None = None
) -> Controller:
    """Second-order actuator ω²/(s² + 2ζωs + ω²); ω [rad/s], ζ [-].

    ``limits`` are its stops (see `first_order`): at a stop the position halts and its rate decays
    at ω (only a command back inside moves it away).

    Parameters
    ----------
    signal : the control input driven, as for `first_order`. omega : natural frequency ω [rad/s], > 0.
    zeta : damping ratio ζ [-], > 0. command : the input label; ``<signal>_cmd`` by default.
    limits : the stops (lower, upper) in the signal's unit, or None for none.
    """
    omega = require_finite("omega", omega, positive=True)
    zeta = require_finite("zeta", zeta, positive=True)
    signal = _control(signal)
    stops = _position_limits(signal, limits)

    def dynamics(x: ca.SX, u: ca.SX) -> ca.SX:
        acceleration = omega**2 * (u[0] - x[0]) - 2 * zeta * omega * x[1]
        if stops is None:
            return ca.vertcat(x[1], acceleration)
        lo, hi = stops
        halted = ca.logic_or(ca.logic_and(x[0] >= hi, x[1] > 0), ca.logic_and(x[0] <= lo, x[1] < 0))
        inward = ca.if_else(x[0] >= hi, ca.fmin(acceleration, 0.0), ca.fmax(acceleration, 0.0))
        return ca.vertcat(ca.if_else(halted, 0.0, x[1]), ca.if_else(halted, inward - omega * x[1], acceleration))

    return Controller(
        f"{signal}_actuator",
        ["position", "rate"],
        [command or f"{signal}_cmd"],
        [signal],
        dynamics,
        lambda x, u: _position_output(x[0], stops),
        units=_unit(signal),
        saturations=_at_stops(stops),
    )


def rate_limit(
    signal: str, rate: float, command: str | None = None, output: str | None = None, sample_time: float = 0.01
) -> Controller:
    """Rate limiter: every ``sample_time`` [s] the output moves towards the command by at most
    ``rate``·``sample_time`` (``rate`` in the signal's unit per second), as JSBSim's actuator does per frame.

    Between samples the output moves linearly. Linearisation treats it as a pass-through. A
    non-finite command stays non-finite (it stops the run). `beaver_cas.simulate.SimResult.saturation`
    reports the time the rate limit acted as ``'<output>_rate_limit.rate'``.

    Parameters
    ----------
    signal : the signal limited (its unit is the rate's per second). rate : the largest rate [unit/s], > 0.
    command : the input label; ``<signal>_cmd`` by default. output : the output label; ``signal`` by default.
    sample_time : the period of the limiter's steps [s], > 0.
    """
    rate = require_finite("rate", rate, positive=True)
    sample_time = require_finite("sample_time", sample_time, positive=True)
    cmd, out = command or f"{signal}_cmd", output or signal
    step = rate * sample_time
    lin = Controller(f"{out}_rate_limit_linear", [], [cmd], [out], None, lambda x, u: u[0])
    return Controller(
        f"{out}_rate_limit",
        ["position"],
        [cmd],
        [out],
        dynamics=lambda x, u: x[0] + saturate(u[0] - x[0], -step, step),
        output=lambda x, u: x[0],
        hold=lambda x, y, s: y + s / sample_time * (x[0] - y),
        dt=sample_time,
        linear=lin,
        units=_unit(out) if out in _CONTROLS else {},
        saturations={"rate": lambda x, u: ca.fabs(u[0] - x[0]) > step},
    )


def delay(
    signal: str, delay: float, command: str | None = None, output: str | None = None, sample_time: float = 0.01
) -> Controller:
    """Transport delay of ``delay`` [s] on a command (see `beaver_cas.blocks.transport_delay`).

    Parameters
    ----------
    signal : the signal delayed. delay : the delay [s], >= 0. command : the input label; ``<signal>_cmd`` by
    default. output : the output label; ``signal`` by default. sample_time : the period of the delay line [s].
    """
    cmd, out = command or f"{signal}_cmd", output or signal
    return transport_delay(
        f"{out}_delay", cmd, out, delay, sample_time, unit=_unit(out).get(out, "") if out in _CONTROLS else ""
    )


_SURFACES = {"de": "elevator", "da": "aileron", "dr": "rudder"}
"""The `beaver_cas.aircraft.ActuatorSet` surface of each control input."""
_OUTPUT_SCALE = {"de": 1.0, "da": 2.0, "dr": 1.0}
"""FDC's actuator block doubles the aileron model's output (C·2); the data file keeps the stored C."""


def _aircraft_of(aircraft: Aircraft | BeaverModel | None, parameter: str = "aircraft") -> Aircraft:
    """The `Aircraft` of ``aircraft``: itself, a model's aircraft, or the bundled Beaver for None.

    A `ParameterTypeError` naming ``parameter`` for anything else.
    """
    if aircraft is None:
        return default_model().aircraft
    if isinstance(aircraft, BeaverModel):
        return aircraft.aircraft
    if isinstance(aircraft, Aircraft):
        return aircraft
    valid = "an Aircraft, a BeaverModel (its aircraft) or None for the bundled Beaver"
    message = f"{parameter} = {brief(aircraft)} must be {valid}, got {type(aircraft).__name__}"
    raise ParameterTypeError(parameter, aircraft, message)


def stored_speed(V: float, aircraft: Aircraft | BeaverModel | None = None, parameter: str = "V") -> float:
    """The airspeed [m/s] of ``aircraft``'s actuator models that ``V`` equals (45 is 45.0).

    A `ParameterError` naming ``parameter`` lists the speeds the aircraft data hold if ``V`` is
    none of them (or is not a finite number); ``aircraft`` as in `fdc`.
    """
    data = _aircraft_of(aircraft)
    speed = require_finite(parameter, V)
    if speed not in data.actuators:
        held = ", ".join(f"{v:g}" for v in data.actuators)
        if held:
            message = f"{parameter} = {V!r} m/s must be a speed of the actuator models of {data.name!r}: {held} m/s"
        else:
            message = f"{parameter} = {V!r} m/s: the aircraft data {data.name!r} hold no actuator models"
        raise ParameterError(parameter, V, message)
    return speed


def fdc(
    V: float = 45,
    commands: tuple[str, str, str] = ("de_cmd", "da_cmd", "dr_cmd"),
    aircraft: Aircraft | BeaverModel | None = None,
) -> list[Controller]:
    """The aircraft's actuator models for δe, δa, δr at ``V`` [m/s] (FDC's at 35, 45 or 55 m/s by default).

    State-space blocks from ``aircraft.actuators[V]`` (`beaver_cas.aircraft.ActuatorSet`) with
    inputs [command, dimensionless rate] (qc̄/V for the elevator, pb/2V for the ailerons, rb/2V
    for the rudder) and the deflection increment [rad] as output; the aileron output matrix is
    doubled, as FDC's block does (the data file keeps FDC's stored C). ``aircraft`` is an
    `Aircraft`, a `BeaverModel` (its aircraft: the one of the point you simulate) or None for the
    bundled Beaver, whose models are FDC's stored ``actmod35|45|55.dat``, third order; DC gains
    command → deflection at 45 m/s: 1.900, 1.429, 0.661. A ``V`` the aircraft data hold no
    models for is a `ParameterError` listing the speeds they hold.

    Parameters
    ----------
    V : the airspeed of the models [m/s]. commands : the input labels of the δe, δa, δr commands [rad].
    aircraft : Aircraft, BeaverModel or None, as above.
    """
    data = _aircraft_of(aircraft)
    speed = stored_speed(V, data)
    if isinstance(commands, (str, bytes)) or not isinstance(commands, Sequence) or len(commands) != 3:
        raise ParameterError(
            "commands", commands, f"commands = {commands!r} must be three labels: the δe, δa and δr commands"
        )
    models = data.actuators[speed]
    blocks = []
    for (signal, surface), cmd in zip(_SURFACES.items(), commands, strict=True):
        A, B, C, D = getattr(models, surface).arrays()
        labels = {"inputs": [cmd, _RATES[signal]], "outputs": [signal], "name": f"{signal}_actuator"}
        sys = control.ss(A, B, _OUTPUT_SCALE[signal] * C, D, **labels)
        blocks.append(Controller.from_lti(sys))
    return blocks


def fdc_delays(sample_time: float = 0.01) -> list[Controller]:
    """FDC's delay-and-limit block ahead of the actuators: 0.03 s on each of the δe, δa, δr commands.

    Inputs ``de_ref``, ``da_ref``, ``dr_ref`` (the autopilot's outputs); outputs ``de_cmd``,
    ``da_cmd``, ``dr_cmd``. The ±10° command limit is a saturation the autopilot applies.

    Parameters
    ----------
    sample_time : the period of the delay lines [s], > 0.
    """
    return [delay(s, 0.03, command=f"{s}_ref", output=f"{s}_cmd", sample_time=sample_time) for s in ("de", "da", "dr")]
