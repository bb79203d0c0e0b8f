"""Wind and turbulence (FDC's WINDLIB, with its frame and noise defects fixed).

Wind is the velocity of the air mass over the ground in the Earth frame: north, east, down
components [m/s]. The simulator rotates it into the body axes with ψ, θ, φ and feeds the
wind-force term −m·C_bn·dV_w/dt exactly, differentiating the wind field inside the graph
(for a shear, dV_w/dH · Ḣ). Dryden turbulence is defined along the body axes, as in FDC and
MIL-F-8785C, and driven by band-limited white noise of unit two-sided power spectral density,
held over ``sample_time`` with variance 1/Ts from a seeded numpy Generator.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ._checks import _real, require_finite
from ._types import Scalar
from .errors import ParameterError, ParameterTypeError
from .model import DOMAIN

if TYPE_CHECKING:
    import control

WIND_MAX = DOMAIN["uw"].hi
"""Largest wind speed [m/s] a wind model may give: the model's domain of each body-axis wind component."""


def _within_domain(parameter: str, value: float, peak: float, scale: float = 1.0) -> None:
    """A `ParameterError` if a wind model's largest speed ``peak`` [m/s] exceeds `WIND_MAX`."""
    if peak > WIND_MAX:
        raise ParameterError(
            parameter,
            value,
            f"{parameter} = {value!r} gives {peak:.4g} m/s, beyond the model's wind "
            f"domain of {WIND_MAX:g} m/s per axis (valid: {parameter} <= {WIND_MAX / scale:.4g})",
        )


class Wind:
    """Base class of deterministic wind fields (a `Gust` gives `Gust.velocity` instead)."""

    def velocity_ned(self, t: Scalar, H: Scalar) -> tuple[Scalar, Scalar, Scalar]:
        """Air-mass velocity (north, east, down) [m/s] at time ``t`` [s] and altitude ``H`` [m]."""
        raise NotImplementedError


def _from_direction(speed: Scalar, from_deg: float) -> tuple[Scalar, Scalar]:
    """North and east components of a wind of ``speed`` blowing *from* ``from_deg`` (meteorological)."""
    d = math.radians(from_deg)
    return -speed * math.cos(d), -speed * math.sin(d)


@dataclasses.dataclass(frozen=True)
class ConstantWind(Wind):
    """Uniform steady wind of ``speed`` [m/s] from ``from_deg`` [deg, 0 = north, 90 = east].

    Wind from 270° blows towards the east. `from_components` takes north/east/down instead.

    Parameters
    ----------
    speed : horizontal wind speed [m/s], >= 0. from_deg : direction it blows from [deg].
    down : vertical component of the air mass's velocity, positive down [m/s].
    """

    speed: float = 0.0
    from_deg: float = 0.0
    down: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", require_finite("ConstantWind.speed", self.speed))
        object.__setattr__(self, "from_deg", require_finite("ConstantWind.from_deg", self.from_deg))
        object.__setattr__(self, "down", require_finite("ConstantWind.down", self.down))
        if self.speed < 0.0:
            raise ParameterError(
                "ConstantWind.speed", self.speed, f"ConstantWind.speed = {self.speed!r} must be >= 0 m/s"
            )
        _within_domain("ConstantWind.speed", self.speed, math.hypot(self.speed, self.down))
        _within_domain("ConstantWind.down", self.down, math.hypot(self.speed, self.down))

    @classmethod
    def from_components(cls, north: float, east: float, down: float = 0.0) -> ConstantWind:
        """Wind whose air mass moves with velocity (``north``, ``east``, ``down``) [m/s]."""
        north = require_finite("ConstantWind.north", north)
        east = require_finite("ConstantWind.east", east)
        down = require_finite("ConstantWind.down", down)
        speed = math.hypot(north, east)
        from_deg = math.degrees(math.atan2(-east, -north)) % 360.0 if speed > 0 else 0.0
        return cls(speed, from_deg, down)

    def velocity_ned(self, t: Scalar, H: Scalar) -> tuple[Scalar, Scalar, Scalar]:
        north, east = _from_direction(self.speed, self.from_deg)
        return north, east, self.down


@dataclasses.dataclass(frozen=True)
class BoundaryLayerWind(Wind):
    """Boundary-layer wind shear (AGARD R-632, FDC's BLwind), clipped at zero (FDC's is negative below 0.03 m).

    V_w(h) = speed_ref · (h^0.2545 − 0.4097)/1.3470 with h the height above ``ground`` [m]
    held within [0, 300] m: 1.0 × speed_ref at 9.14 m (30 ft), 2.866 × at 300 m and above,
    0 near the ground (FDC's profile turns negative below 0.03 m).

    Parameters
    ----------
    speed_ref : wind speed at 9.14 m (30 ft) [m/s].
    from_deg : direction the wind blows from [deg].
    ground : ground elevation above sea level [m].
    """

    speed_ref: float
    from_deg: float = 0.0
    ground: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed_ref", require_finite("BoundaryLayerWind.speed_ref", self.speed_ref))
        object.__setattr__(self, "from_deg", require_finite("BoundaryLayerWind.from_deg", self.from_deg))
        object.__setattr__(self, "ground", require_finite("BoundaryLayerWind.ground", self.ground))
        if self.speed_ref < 0.0:
            raise ParameterError(
                "BoundaryLayerWind.speed_ref",
                self.speed_ref,
                f"BoundaryLayerWind.speed_ref = {self.speed_ref!r} must be >= 0 m/s",
            )
        peak = float(self.profile(300.0))
        _within_domain("BoundaryLayerWind.speed_ref", self.speed_ref, peak * self.speed_ref, peak)

    def profile(self, h: Scalar) -> Scalar:
        """Speed ratio V_w(h)/speed_ref at height ``h`` [m] above the ground."""
        h = ca.fmin(ca.fmax(h, 0.0), 300.0)
        return ca.fmax((h**0.2545 - 0.4097) / 1.3470, 0.0)

    def velocity_ned(self, t: Scalar, H: Scalar) -> tuple[Scalar, Scalar, Scalar]:
        north, east = _from_direction(self.speed_ref * self.profile(H - self.ground), self.from_deg)
        return north, east, 0.0


_AXES = {
    "u": (1.0, 0.0, 0.0),
    "v": (0.0, 1.0, 0.0),
    "w": (0.0, 0.0, 1.0),
    "north": (1.0, 0.0, 0.0),
    "east": (0.0, 1.0, 0.0),
    "down": (0.0, 0.0, 1.0),
}


@dataclasses.dataclass(frozen=True)
class Gust(Wind):
    """Discrete (1 − cos) gust of MIL-F-8785C.

    With x = V_ref·(t − start) the distance flown into the gust,
    v = 0 for x < 0, v = (amplitude/2)(1 − cos(π x/length)) for 0 ≤ x ≤ length, and
    v = amplitude beyond (the gust rises over ``length`` and stays; add a second, negative gust
    to end it). V_ref is the run's initial true airspeed.

    Parameters
    ----------
    amplitude : gust velocity v_m [m/s] (the air mass moves this way; along +w is a downdraft).
    length : gust length d_m [m], > 0.
    start : time the aircraft enters the gust [s].
    direction : ``'u'``, ``'v'``, ``'w'`` (body axes, as MIL-F-8785C defines them), ``'north'``,
        ``'east'``, ``'down'`` (Earth axes, rotated with the attitude), or a unit vector
        (north, east, down).
    """

    amplitude: float
    length: float = 120.0
    start: float = 0.0
    direction: str | tuple[float, float, float] = "w"

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", require_finite("Gust.amplitude", self.amplitude))
        object.__setattr__(self, "length", require_finite("Gust.length", self.length))
        object.__setattr__(self, "start", require_finite("Gust.start", self.start))
        _within_domain("Gust.amplitude", self.amplitude, abs(self.amplitude))
        if self.length <= 0.0:
            raise ParameterError("Gust.length", self.length, f"Gust.length = {self.length!r} must be > 0 m")
        if self.start < 0.0:
            raise ParameterError("Gust.start", self.start, f"Gust.start = {self.start!r} must be >= 0 s")
        if isinstance(self.direction, str):
            if self.direction not in _AXES:
                raise ParameterError(
                    "Gust.direction",
                    self.direction,
                    f"Gust.direction = {self.direction!r}; valid: {', '.join(_AXES)} or a unit vector",
                )
        else:
            vec = _triple("Gust", "direction", self.direction)
            norm = math.sqrt(sum(v * v for v in vec))
            if abs(norm - 1.0) > 1e-9:
                raise ParameterError(
                    "Gust.direction",
                    self.direction,
                    f"Gust.direction = {self.direction!r} must be a unit vector (its norm is {norm:g})",
                )
            object.__setattr__(self, "direction", vec)

    @property
    def body_axes(self) -> bool:
        """True if the gust is along a body axis, False if fixed in the Earth frame."""
        return self.direction in ("u", "v", "w")

    def velocity(self, t: Scalar, V_ref: Scalar) -> tuple[Scalar, Scalar, Scalar]:
        """Gust velocity [m/s] along the body axes (``body_axes``) or north, east, down, at time ``t`` [s]
        for the aircraft's airspeed ``V_ref`` [m/s] (the gust's shape is in distance flown)."""
        x = ca.fmin(ca.fmax(V_ref * (t - self.start), 0.0), self.length)
        v = 0.5 * self.amplitude * (1.0 - ca.cos(math.pi * x / self.length))
        unit = _AXES[self.direction] if isinstance(self.direction, str) else self.direction
        return v * unit[0], v * unit[1], v * unit[2]


def _triple(owner: str, name: str, value: object) -> tuple[float, float, float]:
    """``value`` as three floats: one number (numpy scalars and 0-d arrays too) for all three, or three numbers."""
    where = f"{owner}.{name}"
    message = f"{where} = {value!r} must be one number or three (u, v, w)"
    values: tuple[object, ...]
    if isinstance(value, (bool, np.bool_)) or _real(value) is not None:
        values = (value,) * 3
    elif isinstance(value, Iterable):
        try:
            values = tuple(value)
        except TypeError:
            raise ParameterTypeError(where, value, message) from None
    else:
        raise ParameterTypeError(where, value, message)
    if len(values) != 3:
        raise ParameterError(where, value, message)
    u, v, w = (require_finite(f"{owner}.{name}[{i}]", item) for i, item in enumerate(values))
    return u, v, w


@dataclasses.dataclass(frozen=True)
class Dryden:
    """Dryden turbulence along the body axes of standard deviation ``sigma`` (normalised filters, seeded noise).

    Filters (unit two-sided white noise in): H_u = σ_u √(2L_u/V)/(1 + (L_u/V)s),
    H_v = σ_v √(L_v/V)(1 + √3 (L_v/V)s)/(1 + (L_v/V)s)², H_w like H_v. Their coefficients follow
    the live airspeed V (FDC's TURB2).

    Parameters
    ----------
    sigma : standard deviation [m/s], one value or (σ_u, σ_v, σ_w); FDC's default 1 m/s.
    L : scale length [m], one value or (L_u, L_v, L_w); FDC's default 150 m.
    sample_time : hold time Ts of the white noise [s]; noise samples have variance 1/Ts. The
        default 0.1 s resolves the turbulence well beyond the Beaver's fastest mode (6 rad/s,
        where the hold attenuates the spectrum by 1.5 %); keep Ts well below L/V.
    """

    sigma: float | tuple[float, float, float] = 1.0
    L: float | tuple[float, float, float] = 150.0
    sample_time: float = 0.1

    def __post_init__(self) -> None:
        sigma, L = _triple("Dryden", "sigma", self.sigma), _triple("Dryden", "L", self.L)
        object.__setattr__(self, "sigma", sigma)
        object.__setattr__(self, "L", L)
        if min(sigma) < 0.0:
            raise ParameterError("Dryden.sigma", self.sigma, f"Dryden.sigma = {self.sigma!r} must be >= 0 m/s")
        if min(L) <= 0.0:
            raise ParameterError("Dryden.L", self.L, f"Dryden.L = {self.L!r} must be > 0 m")
        object.__setattr__(self, "sample_time", require_finite("Dryden.sample_time", self.sample_time))
        if self.sample_time <= 0.0:
            raise ParameterError(
                "Dryden.sample_time", self.sample_time, f"Dryden.sample_time = {self.sample_time!r} must be > 0 s"
            )

    @classmethod
    def mil_low_altitude(cls, h: float, W20: float, sample_time: float = 0.1) -> Dryden:
        """MIL-F-8785C low-altitude model at height ``h`` [m] (10 to 300 m) for wind ``W20`` [m/s] at 20 ft.

        L_w = h, L_u = L_v = h/(0.177 + 0.000823 h)^1.2 (h in ft), σ_w = 0.1 W20,
        σ_u = σ_v = σ_w/(0.177 + 0.000823 h)^0.4; ``sample_time`` [s] is the hold period of the
        white noise, as in `Dryden`.
        """
        h = require_finite("Dryden.h", h)
        W20 = require_finite("Dryden.W20", W20)
        if not 10.0 <= h <= 300.0:
            raise ParameterError("Dryden.h", h, f"h = {h!r} is outside the low-altitude model's range [10, 300] m")
        if W20 < 0.0:
            raise ParameterError("Dryden.W20", W20, f"W20 = {W20!r} must be >= 0 m/s")
        h_ft = h / 0.3048
        k = 0.177 + 0.000823 * h_ft
        L_uv = h_ft / k**1.2 * 0.3048
        sigma_w = 0.1 * W20
        sigma_uv = sigma_w / k**0.4
        return cls((sigma_uv, sigma_uv, sigma_w), (L_uv, L_uv, h), sample_time)

    n_states = 5
    """Filter states: one for u, two each for v and w."""

    def dynamics(self, xt: ca.SX, noise: ca.SX, V: Scalar) -> tuple[ca.SX, ca.SX, ca.SX]:
        """Filter state derivative, velocities (u_g, v_g, w_g) [m/s] and their rates [m/s²].

        ``xt`` holds the 5 filter states (a symbol), ``noise`` the 3 white-noise inputs, ``V`` the
        airspeed. The rates are the derivative of the velocities along the filter dynamics at the
        current coefficients (by AD; like FDC's TURB2 they leave out the slow change of V).
        """
        su, sv, sw = self.sigma  # type: ignore[misc]
        Lu, Lv, Lw = self.L  # type: ignore[misc]
        derivs = [noise[0] - V / Lu * xt[0]]
        velocity = [su * ca.sqrt(2 * V / Lu) * xt[0]]
        for k, (s, L) in enumerate(((sv, Lv), (sw, Lw))):
            x1, x2 = xt[1 + 2 * k], xt[2 + 2 * k]
            a0, a1 = (V / L) ** 2, 2 * V / L
            b0, b1 = s * ca.sqrt(L / V) * (V / L) ** 2, s * ca.sqrt(3 * L / V) * (V / L)
            derivs += [noise[1 + k] - a1 * x1 - a0 * x2, x1]
            velocity.append(b1 * x1 + b0 * x2)
        xt_dot, vel = ca.vertcat(*derivs), ca.vertcat(*velocity)
        return xt_dot, vel, ca.jtimes(vel, xt, xt_dot)

    def noise(self, n: int, seed: int | np.random.Generator | None) -> np.ndarray:
        """``n`` held white-noise samples (n, 3) of variance 1/Ts (unit two-sided PSD), from ``seed`` (an int,
        a numpy Generator, or None for fresh noise)."""
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        return rng.standard_normal((n, 3)) / math.sqrt(self.sample_time)

    def filter_matrices(self, V: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """A, B, C, D of the turbulence filters at airspeed ``V`` [m/s] (`filter_system` as arrays).

        Built from the same expressions the simulator integrates, by CasADi's exact Jacobians.
        """
        xt, w = ca.SX.sym("xt", self.n_states), ca.SX.sym("w", 3)
        xdot, vel, _ = self.dynamics(xt, w, V)
        jac = ca.Function(
            "turbulence_jacobians",
            [xt, w],
            [ca.jacobian(xdot, xt), ca.jacobian(xdot, w), ca.jacobian(vel, xt), ca.jacobian(vel, w)],
        )
        A, B, C, D = (np.asarray(m) for m in jac(np.zeros(self.n_states), np.zeros(3)))
        return A, B, C, D

    def filter_system(self, V: float) -> control.StateSpace:
        """The turbulence filters at airspeed ``V`` [m/s] as a python-control system.

        Inputs: the three noises; outputs: u_g, v_g, w_g [m/s] (`filter_matrices`).
        """
        import control

        return control.ss(
            *self.filter_matrices(V), inputs=["w_u", "w_v", "w_w"], outputs=["u_g", "v_g", "w_g"], name="dryden"
        )
