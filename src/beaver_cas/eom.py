"""Equations of motion in (V, α, β, p, q, r) form with FDC's β̇ correction β̇ = β̇ᵤ/(1 − k)."""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np

from ._types import Scalar
from .forces import Force, Wrench


class AirRelativeRates(NamedTuple):
    """Time derivatives of airspeed [m/s²], angle of attack and sideslip [rad/s].

    Attributes
    ----------
    V_dot : V̇ [m/s²]. alpha_dot : α̇ [rad/s]. beta_dot : β̇ [rad/s].
    """

    V_dot: Scalar
    alpha_dot: Scalar
    beta_dot: Scalar


def air_relative_rates(
    V: Scalar, alpha: Scalar, beta: Scalar, p: Scalar, q: Scalar, r: Scalar, F: Force, m: Scalar
) -> AirRelativeRates:
    """V̇, α̇ and the uncorrected β̇ from the total force ``F`` [N] on mass ``m`` [kg].

    Parameters
    ----------
    V : airspeed [m/s]. alpha : angle of attack α [rad]. beta : sideslip β [rad].
    p : roll rate [rad/s]. q : pitch rate [rad/s]. r : yaw rate [rad/s].
    """
    ca_, sa = ca.cos(alpha), ca.sin(alpha)
    cb, sb = ca.cos(beta), ca.sin(beta)
    V_dot = (F.X * ca_ * cb + F.Y * sb + F.Z * sa * cb) / m
    alpha_dot = (-F.X * sa + F.Z * ca_) / (m * V * cb) - ca.tan(beta) * (p * ca_ + r * sa) + q
    beta_dot = (-F.X * ca_ * sb + F.Y * cb - F.Z * sa * sb) / (m * V) + p * sa - r * ca_
    return AirRelativeRates(V_dot, alpha_dot, beta_dot)


def beta_dot_correction(
    beta_dot_u: Scalar, rho: Scalar, beta: Scalar, b: Scalar, S: Scalar, CYbdot: Scalar, m: Scalar
) -> Scalar:
    """β̇ with the CYβ̇ side force folded in: β̇_u / (1 − k), k = ρ cosβ·b·S·CYβ̇/(4m) (FDC 1.3).

    Parameters
    ----------
    beta_dot_u : the uncorrected β̇_u [rad/s]. rho : air density ρ [kg/m³]. beta : sideslip β [rad].
    b : wing span [m]. S : wing area [m²]. CYbdot : the side-force derivative CYβ̇ [-]. m : mass [kg].
    """
    k = rho * ca.cos(beta) * b * S * CYbdot / (4.0 * m)
    return beta_dot_u / (1.0 - k)


def angular_accelerations(
    params: np.ndarray, M: Wrench, p: Scalar, q: Scalar, r: Scalar
) -> tuple[Scalar, Scalar, Scalar]:
    """ṗ, q̇, ṙ [rad/s²] from the NASA TP 2768 inertia parameters (`Aircraft.inertia_parameters`).

    ``M`` supplies the moments L, M, N [N·m]; ``p``, ``q``, ``r`` are the body rates [rad/s]; ``params``
    the 3 × 9 inertia parameters (rows ṗ, q̇, ṙ; columns L, M, N, p², pq, pr, q², qr, r²) in SI units.
    """
    terms = (M.L, M.M, M.N, p * p, p * q, p * r, q * q, q * r, r * r)
    p_dot, q_dot, r_dot = (sum(float(c) * t for c, t in zip(row, terms) if c != 0.0) for row in params)
    return p_dot, q_dot, r_dot
