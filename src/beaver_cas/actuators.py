"""Actuator blocks (JSBSim's split of command and position): ``<input>_cmd`` in, ``<input>`` out.

Each factory returns a `Controller` whose output label is a model input (``de``, ``da``, ``dr``,
``df``, ``n``, ``pz``), so its output is added to the trim input; its input is the command
label (``de_cmd`` by default) that a controller writes. Effects apply in the order of the
blocks the user chains (e.g. ``rate_limit`` → ``first_order`` → the aircraft's position limits,
which `simulate` applies last, at the model input).
"""

from __future__ import annotations

import functools
import json
from importlib import resources

from collections.abc import Sequence

import casadi as ca
import control
import numpy as np

from ._checks import require_finite
from ._ops import saturate
from .blocks import Controller, Expression, transport_delay
from .errors import ParameterError, ParameterTypeError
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
        raise ParameterTypeError("limits", limits, f"limits = {limits!r} must be None or (lower, upper) in the unit of "
                                 f"{signal}")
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


def first_order(signal: str, tau: float, command: str | None = None,
                limits: tuple[float, float] | None = None) -> Controller:
    """First-order lag 1/(τs + 1) from ``command`` (``<signal>_cmd``) to the control ``signal``; τ [s].

    ``limits`` (lower, upper), in the signal's unit, are the actuator's stops: the position halts
    there; `beaver_cas.simulate.SimResult.saturation` reports the time at a stop as
    ``'<signal>_actuator.position'``.
    """
    tau = require_finite("tau", tau, positive=True)
    signal = _control(signal)
    stops = _position_limits(signal, limits)
    return Controller(f"{signal}_actuator", ["position"], [command or f"{signal}_cmd"], [signal],
                      lambda x, u: _stops((u[0] - x[0]) / tau, x[0], stops),
                      lambda x, u: _position_output(x[0], stops), units=_unit(signal), saturations=_at_stops(stops))


def second_order(signal: str, omega: float, zeta: float, command: str | None = None,
                 limits: tuple[float, float] | None = None) -> Controller:
    """Second-order actuator ω²/(s² + 2ζωs + ω²); ω [rad/s], ζ [-].

    ``limits`` are its stops (see `first_order`): at a stop the position halts and its rate decays
    at ω (only a command back inside moves it away).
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

    return Controller(f"{signal}_actuator", ["position", "rate"], [command or f"{signal}_cmd"], [signal], dynamics,
                      lambda x, u: _position_output(x[0], stops), units=_unit(signal), saturations=_at_stops(stops))


def rate_limit(signal: str, rate: float, command: str | None = None, output: str | None = None,
               sample_time: float = 0.01) -> Controller:
    """Rate limiter: every ``sample_time`` [s] the output moves towards the command by at most
    ``rate``·``sample_time`` (``rate`` in the signal's unit per second), as JSBSim's actuator does per frame.

    Between samples the output moves linearly. Linearisation treats it as a pass-through. A
    non-finite command stays non-finite (it stops the run). `beaver_cas.simulate.SimResult.saturation`
    reports the time the rate limit acted as ``'<output>_rate_limit.rate'``.
    """
    rate = require_finite("rate", rate, positive=True)
    sample_time = require_finite("sample_time", sample_time, positive=True)
    cmd, out = command or f"{signal}_cmd", output or signal
    step = rate * sample_time
    lin = Controller(f"{out}_rate_limit_linear", [], [cmd], [out], None, lambda x, u: u[0])
    return Controller(
        f"{out}_rate_limit", ["position"], [cmd], [out],
        dynamics=lambda x, u: x[0] + saturate(u[0] - x[0], -step, step),
        output=lambda x, u: x[0],
        hold=lambda x, y, s: y + s / sample_time * (x[0] - y),
        dt=sample_time, linear=lin, units=_unit(out) if out in _CONTROLS else {},
        saturations={"rate": lambda x, u: ca.fabs(u[0] - x[0]) > step},
    )


def delay(signal: str, delay: float, command: str | None = None, output: str | None = None,
          sample_time: float = 0.01) -> Controller:  # fmt: skip
    """Transport delay of ``delay`` [s] on a command (see `beaver_cas.blocks.transport_delay`)."""
    cmd, out = command or f"{signal}_cmd", output or signal
    return transport_delay(f"{out}_delay", cmd, out, delay, sample_time, unit=_unit(out).get(out, "") if out in _CONTROLS
                           else "")  # fmt: skip


FDC_SPEEDS = (35, 45, 55)
"""Airspeeds [m/s] of FDC's stored actuator-and-cable models."""


@functools.lru_cache(maxsize=None)
def _stored(V: int) -> dict[str, np.ndarray]:
    text = resources.files("beaver_cas").joinpath("data/actuators.json").read_text(encoding="utf-8")
    data = json.loads(text)[f"actmod{V}.dat"]
    return {k: np.array(v, dtype=float) for k, v in data.items()}


def fdc(V: int = 45, commands: tuple[str, str, str] = ("de_cmd", "da_cmd", "dr_cmd")) -> list[Controller]:
    """FDC's actuator-and-cable models for δe, δa, δr at ``V`` = 35, 45 or 55 m/s.

    Third-order state-space blocks with inputs [command, dimensionless rate] (qc̄/V for the
    elevator, pb/2V for the ailerons, rb/2V for the rudder) and the deflection increment [rad]
    as output, from FDC's stored ``actmod35|45|55.dat``; the aileron output matrix is doubled, as
    FDC's block does. DC gains command → deflection at 45 m/s: 1.900, 1.429, 0.661.
    """
    speed = require_finite("V", V)
    if speed not in FDC_SPEEDS:
        raise ParameterError("V", V, f"V = {V!r} must be one of {FDC_SPEEDS} m/s (the stored actuator models)")
    if isinstance(commands, (str, bytes)) or not isinstance(commands, Sequence) or len(commands) != 3:
        raise ParameterError("commands", commands, f"commands = {commands!r} must be three labels: the δe, δa and δr "
                             "commands")
    data = _stored(int(speed))
    blocks = []
    for signal, key, cmd in zip(("de", "da", "dr"), ("elv", "ail", "rud"), commands, strict=True):
        C = data[f"C{key}"] * (2.0 if key == "ail" else 1.0)
        sys = control.ss(data[f"A{key}"], data[f"B{key}"], C, data[f"D{key}"], inputs=[cmd, _RATES[signal]],
                         outputs=[signal], name=f"{signal}_actuator")  # fmt: skip
        blocks.append(Controller.from_lti(sys))
    return blocks


def fdc_delays(sample_time: float = 0.01) -> list[Controller]:
    """FDC's delay-and-limit block ahead of the actuators: 0.03 s on each of the δe, δa, δr commands.

    Inputs ``de_ref``, ``da_ref``, ``dr_ref`` (the autopilot's outputs); outputs ``de_cmd``,
    ``da_cmd``, ``dr_cmd``. The ±10° command limit is a saturation the autopilot applies.
    """
    return [delay(s, 0.03, command=f"{s}_ref", output=f"{s}_cmd", sample_time=sample_time) for s in ("de", "da", "dr")]

