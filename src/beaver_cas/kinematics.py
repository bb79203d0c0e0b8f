"""Kinematics: Euler angles, navigation over a flat non-rotating Earth, body velocities, flight path.

Each forward relation used by the model (body rates to Euler rates, body velocity to ground
velocity and flight path) has its inverse here, used by trim: `body_rates` inverts `euler_rates`,
`pitch_for_climb` gives the pitch angle of a flight-path angle, and `coordinated_bank` the roll
angle of a coordinated turn (Stevens & Lewis, "Aircraft Control and Simulation", the
rate-of-climb and turn-coordination constraints).
"""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca

from ._types import Scalar


class EulerRates(NamedTuple):
    """Euler angle rates [rad/s] (Z-Y-X order).

    Attributes
    ----------
    psi_dot : ψ̇ [rad/s]. theta_dot : θ̇ [rad/s]. phi_dot : φ̇ [rad/s].
    """

    psi_dot: Scalar
    theta_dot: Scalar
    phi_dot: Scalar


class BodyRates(NamedTuple):
    """Angular velocity along the body axes [rad/s].

    Attributes
    ----------
    p : roll rate [rad/s]. q : pitch rate [rad/s]. r : yaw rate [rad/s].
    """

    p: Scalar
    q: Scalar
    r: Scalar


class GroundVelocity(NamedTuple):
    """Velocity over the ground: north [m/s], east [m/s] and rate of climb [m/s].

    Attributes
    ----------
    xe_dot : north [m/s]. ye_dot : east [m/s]. H_dot : rate of climb [m/s].
    """

    xe_dot: Scalar
    ye_dot: Scalar
    H_dot: Scalar


class BodyVelocity(NamedTuple):
    """Velocity components along the body axes [m/s].

    Attributes
    ----------
    u : along body x [m/s]. v : along body y [m/s]. w : along body z [m/s].
    """

    u: Scalar
    v: Scalar
    w: Scalar


def euler_rates(p: Scalar, q: Scalar, r: Scalar, theta: Scalar, phi: Scalar) -> EulerRates:
    """ψ̇, θ̇, φ̇ from the body rates ``p``, ``q``, ``r`` [rad/s] and the angles ``theta``, ``phi`` [rad]."""
    psi_dot = (q * ca.sin(phi) + r * ca.cos(phi)) / ca.cos(theta)
    theta_dot = q * ca.cos(phi) - r * ca.sin(phi)
    phi_dot = p + psi_dot * ca.sin(theta)
    return EulerRates(psi_dot, theta_dot, phi_dot)


def body_rates(psi_dot: Scalar, theta_dot: Scalar, phi_dot: Scalar, theta: Scalar, phi: Scalar) -> BodyRates:
    """p, q, r [rad/s] from the Euler rates ``psi_dot``, ``theta_dot``, ``phi_dot`` [rad/s] and the angles
    ``theta``, ``phi`` [rad].

    The inverse of `euler_rates` (for |θ| < 90°).
    """
    return BodyRates(
        phi_dot - psi_dot * ca.sin(theta),
        theta_dot * ca.cos(phi) + psi_dot * ca.sin(phi) * ca.cos(theta),
        -theta_dot * ca.sin(phi) + psi_dot * ca.cos(phi) * ca.cos(theta),
    )


def pitch_for_climb(alpha: Scalar, beta: Scalar, phi: Scalar, gamma: Scalar) -> Scalar:
    """Pitch angle θ [rad] at which the air-relative velocity has flight-path angle ``gamma`` [rad], at angle
    of attack ``alpha``, sideslip ``beta`` and roll angle ``phi`` [rad].

    The rate-of-climb constraint: the inverse, in θ, of the flight-path angle of
    `ground_velocity` (`body_velocity` (V, α, β), ψ, θ, φ) without wind; the root with |θ| < 90°.
    """
    a = ca.cos(alpha) * ca.cos(beta)
    b = ca.sin(phi) * ca.sin(beta) + ca.cos(phi) * ca.sin(alpha) * ca.cos(beta)
    sg = ca.sin(gamma)
    return ca.atan((a * b + sg * ca.sqrt(a**2 - sg**2 + b**2)) / (a**2 - sg**2))


def coordinated_bank(alpha: Scalar, beta: Scalar, G: Scalar, gamma: Scalar) -> Scalar:
    """Roll angle φ [rad] of a coordinated turn, with ``G`` = ψ̇V/g [-], flight-path angle ``gamma``, angle of
    attack ``alpha`` and sideslip ``beta`` [rad].

    The turn-coordination constraint: at this φ, with θ = `pitch_for_climb` (α, β, φ, γ) and the
    body rates of the turn (`body_rates` (ψ̇, 0, 0, θ, φ)), the centripetal acceleration along the
    body y axis, r·u − p·w, equals the lateral component of gravity g cos θ sin φ, so the side
    force is zero.
    """
    a = 1.0 - G * ca.tan(alpha) * ca.sin(beta)
    b = ca.sin(gamma) / ca.cos(beta)
    c = 1.0 + G**2 * ca.cos(beta) ** 2
    num = G * ca.cos(beta) * ((a - b**2) + b * ca.tan(alpha) * ca.sqrt(c * (1.0 - b**2) + G**2 * ca.sin(beta) ** 2))
    den = ca.cos(alpha) * (a**2 - b**2 * (1.0 + c * ca.tan(alpha) ** 2))
    return ca.atan(num / den)


def body_velocity(V: Scalar, alpha: Scalar, beta: Scalar) -> BodyVelocity:
    """Air-relative velocity along the body axes for airspeed ``V`` [m/s], ``alpha`` and ``beta`` [rad]."""
    return BodyVelocity(V * ca.cos(alpha) * ca.cos(beta), V * ca.sin(beta), V * ca.sin(alpha) * ca.cos(beta))


def ground_velocity(body: BodyVelocity, psi: Scalar, theta: Scalar, phi: Scalar) -> GroundVelocity:
    """Rotate the body-axis velocity ``body`` [m/s] into north, east and up (FDC block xyHdot), at the Euler
    angles ``psi``, ``theta``, ``phi`` [rad]."""
    u, v, w = body
    t1 = u * ca.cos(theta) + (v * ca.sin(phi) + w * ca.cos(phi)) * ca.sin(theta)
    t2 = v * ca.cos(phi) - w * ca.sin(phi)
    return GroundVelocity(
        t1 * ca.cos(psi) - t2 * ca.sin(psi),
        t1 * ca.sin(psi) + t2 * ca.cos(psi),
        u * ca.sin(theta) - (v * ca.sin(phi) + w * ca.cos(phi)) * ca.cos(theta),
    )


def earth_to_body(north: Scalar, east: Scalar, down: Scalar, psi: Scalar, theta: Scalar, phi: Scalar) -> BodyVelocity:
    """Components along the body axes of a vector given as ``north``, ``east``, ``down`` (in its unit), at the
    Z-Y-X Euler angles ``psi``, ``theta``, ``phi`` [rad]."""
    sps, cps, st, ct, sp, cp = ca.sin(psi), ca.cos(psi), ca.sin(theta), ca.cos(theta), ca.sin(phi), ca.cos(phi)
    level_x = cps * north + sps * east
    level_y = -sps * north + cps * east
    return BodyVelocity(
        ct * level_x - st * down,
        sp * st * level_x + cp * level_y + sp * ct * down,
        cp * st * level_x - sp * level_y + cp * ct * down,
    )


def flight_path(velocity: GroundVelocity) -> tuple[Scalar, Scalar]:
    """Exact flight-path angle and track [rad] of ``velocity`` [m/s].

    Returns (γ, χ) with γ = atan2(Ḣ, √(ẋ_e² + ẏ_e²)) and χ = atan2(ẏ_e, ẋ_e) (0 = north,
    positive towards east).  For the ground velocity this is the ground-referenced flight path.
    """
    xd, yd, hd = velocity
    return ca.atan2(hd, ca.sqrt(xd**2 + yd**2)), ca.atan2(yd, xd)


def wind_axis_bank(alpha: Scalar, beta: Scalar, theta: Scalar, phi: Scalar) -> Scalar:
    """Bank angle μ [rad] of the air-relative velocity (wind) axes, exact, from ``alpha``, ``beta``,
    ``theta`` and ``phi`` [rad].

    The wind axes follow from the body axes by −α about y and then β about z; μ is their roll
    angle in Z-Y-X order.  FDC's output Φ = φ·cos(θ − α₀) approximates it.
    """
    sa, ca_, sb, cb = ca.sin(alpha), ca.cos(alpha), ca.sin(beta), ca.cos(beta)
    st, ct, sp, cp = ca.sin(theta), ca.cos(theta), ca.sin(phi), ca.cos(phi)
    # Down component of the wind axes' y and z unit vectors (third column of C_wn, rows 2 and 3).
    y_down = -ca_ * sb * (-st) + cb * (sp * ct) - sa * sb * (cp * ct)
    z_down = -sa * (-st) + ca_ * (cp * ct)
    return ca.atan2(y_down, z_down)
