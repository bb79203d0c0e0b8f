"""Sensor blocks: transport delay, quantiser, moving average, seeded noise, and FDC's sensor set.

A sensor reads a signal by its label (a state, model output or nav signal gives its deviation
from the operating point) and writes a measured label (``H_meas`` by default) that controllers read.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import control

from ._checks import names_in, require_finite, require_int
from .blocks import Controller, pade, require_shift_register, transport_delay
from .errors import ParameterError

MIN_QUANTIZER_STEP = 1e-100
"""Smallest quantiser step (in the signal's unit): below it u/step overflows for large signals."""


def _out(signal: str, output: str | None) -> str:
    return output or f"{signal}_meas"


def delay(signal: str, delay: float, output: str | None = None, sample_time: float = 0.01) -> Controller:
    """The signal delayed by ``delay`` [s], exact on the sample grid (`beaver_cas.blocks.transport_delay`).

    Parameters
    ----------
    signal : the label read (a state, model output or nav signal: its deviation from the operating point).
    delay : the delay [s], >= 0. output : the measured label; ``<signal>_meas`` by default.
    sample_time : the period of the delay line [s], > 0.
    """
    out = _out(signal, output)
    return transport_delay(f"{out}_delay", signal, out, delay, sample_time)


def quantizer(signal: str, step: float, output: str | None = None) -> Controller:
    """Round the signal to multiples of ``step`` (in the signal's unit); linearised as a pass-through.

    Parameters
    ----------
    signal : the label read (a state, model output or nav signal: its deviation from the operating point).
    step : the quantum, in the signal's unit, >= `MIN_QUANTIZER_STEP`. output : the measured label;
    ``<signal>_meas`` by default.
    """
    step = require_finite("step", step, positive=True)
    if step < MIN_QUANTIZER_STEP:
        raise ParameterError(
            "step",
            step,
            f"step = {step!r} is below {MIN_QUANTIZER_STEP:g}: u/step would overflow "
            "(give the step in the signal's unit)",
        )
    out = _out(signal, output)
    lin = Controller(f"{out}_quantizer_linear", [], [signal], [out], None, lambda x, u: u[0])
    return Controller(
        f"{out}_quantizer", [], [signal], [out], None, lambda x, u: step * ca.floor(u[0] / step + 0.5), linear=lin
    )


def moving_average(signal: str, samples: int, sample_time: float, output: str | None = None) -> Controller:
    """Mean of the last ``samples`` samples taken every ``sample_time`` [s], held between samples.

    Linearised as a Padé delay of half the window, (samples − 1)·sample_time/2.

    Parameters
    ----------
    signal : the label read (a state, model output or nav signal: its deviation from the operating point).
    samples : the window, an int >= 2. sample_time : the sample period [s], > 0.
    output : the measured label; ``<signal>_meas`` by default.
    """
    samples = require_int("samples", samples, 2)
    sample_time = require_finite("sample_time", sample_time, positive=True)
    require_shift_register("samples", samples, samples - 1, "average fewer samples over a longer sample_time")
    out = _out(signal, output)
    n = samples
    lin = Controller.from_lti(
        control.ss(pade((n - 1) * sample_time / 2, 3), inputs=[signal], outputs=[out]), name=f"{out}_average_pade"
    )
    return Controller(
        f"{out}_average",
        [f"u{i}" for i in range(1, n)],
        [signal],
        [out],
        dynamics=lambda x, u: ca.vertcat(u[0], x[: n - 2]),
        output=lambda x, u: (u[0] + ca.sum1(x)) / n,
        dt=sample_time,
        linear=lin,
    )


def noise(signal: str, sigma: float, sample_time: float = 0.01, output: str | None = None) -> Controller:
    """The signal plus seeded white noise of standard deviation ``sigma`` (its unit), held over ``sample_time`` [s].

    The run's seed fixes the noise; linearisation ignores it.

    Parameters
    ----------
    signal : the label read (a state, model output or nav signal: its deviation from the operating point).
    sigma : the standard deviation, in the signal's unit, >= 0. sample_time : the hold period [s], > 0.
    output : the measured label; ``<signal>_meas`` by default.
    """
    sigma = require_finite("sigma", sigma)
    if sigma < 0.0:
        raise ParameterError("sigma", sigma, f"sigma = {sigma!r} must be >= 0")
    sample_time = require_finite("sample_time", sample_time, positive=True)
    out = _out(signal, output)
    scale = sigma * sample_time**0.5  # unit-PSD noise has variance 1/Ts
    lin = Controller(f"{out}_noise_linear", [], [signal], [out], None, lambda x, u: u[0])
    return Controller(
        f"{out}_noise",
        [],
        [signal],
        [out],
        None,
        lambda x, u: u[0] + scale * u[1],
        noise=1,
        noise_sample_time=sample_time,
        linear=lin,
    )


FT = 0.3048
"""Metres per foot."""
FDC_DELAYS = {"H": 0.4, "Hdot": 0.8, "V": 0.4}
"""FDC's sensor delays [s]."""


def fdc(
    signals: Sequence[str] = ("H", "Hdot", "V"), altitude_filter: str | None = None, sample_time: float = 0.05
) -> list[Controller]:
    """FDC's sensor set: H delayed 0.4 s, Ḣ 0.8 s, V 0.4 s (all other signals are ideal).

    The delays sample every ``sample_time`` [s] and interpolate linearly in between (exact at the
    samples; between them the error is (h²/8)·|ü|, below 1 mm for H in any Beaver manoeuvre).

    ``signals`` picks which of them to measure (every block output must be read by something);
    outputs ``H_meas``, ``Hdot_meas``, ``V_meas``. ``altitude_filter`` adds, after the H delay,
    ``'quantizer'`` (4 ft steps) or ``'moving_average'`` (10 samples at 0.033 s, FDC's APILOT3).
    """
    names = names_in(signals, tuple(FDC_DELAYS), "signals")
    if altitude_filter not in (None, "quantizer", "moving_average"):
        raise ParameterError(
            "altitude_filter",
            altitude_filter,
            f"altitude_filter = {altitude_filter!r} must be None, 'quantizer' or 'moving_average'",
        )
    blocks: list[Controller] = []
    for name in names:
        if name == "H" and altitude_filter is not None:
            blocks.append(delay("H", FDC_DELAYS["H"], output="H_delayed", sample_time=sample_time))
            blocks.append(
                quantizer("H_delayed", 4 * FT, output="H_meas")
                if altitude_filter == "quantizer"
                else moving_average("H_delayed", 10, 0.033, output="H_meas")
            )
        else:
            blocks.append(delay(name, FDC_DELAYS[name], sample_time=sample_time))
    return blocks
