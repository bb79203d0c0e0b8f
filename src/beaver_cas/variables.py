"""Names, units and descriptions of the model's states, inputs and outputs."""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class SignalInfo:
    """One named signal of the model.

    Attributes
    ----------
    name : str
        Identifier used throughout beaver_cas (e.g. ``'alpha'``, ``'P_kW'``).
    unit : str
        Unit, ``'-'`` for dimensionless, ``'g'`` for multiples of g₀ = 9.80665 m/s².
    description : str
        What the signal is.
    """

    name: str
    unit: str
    description: str


STATES: tuple[SignalInfo, ...] = (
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
"""The 12 states, in FDC's order."""

INPUTS: tuple[SignalInfo, ...] = (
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
"""The 12 inputs, in FDC's order."""

DISPLAY_DEGREES = frozenset({"alpha", "beta", "psi", "theta", "phi", "de", "da", "dr", "df", "gamma", "gamma_air", "chi",
                             "Phi"})  # fmt: skip
"""Signals in rad that tables and plots show in degrees."""
DISPLAY_DEGREES_PER_S = frozenset({"p", "q", "r"})
"""Signals in rad/s that tables and plots show in deg/s."""
