"""Forces and moments along the body axes (FDC blocks FMdims, Gravity, Fwind)."""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca

from ._types import Scalar
from .aerodynamics import Coefficients


class Wrench(NamedTuple):
    """Forces [N] and moments [N·m] along and about the body axes.

    Attributes
    ----------
    X, Y, Z : forces along body x, y, z [N].
    L, M, N : moments about body x (roll), y (pitch), z (yaw) [N·m].
    """

    X: Scalar
    Y: Scalar
    Z: Scalar
    L: Scalar
    M: Scalar
    N: Scalar


class Force(NamedTuple):
    """A force along the body axes [N].

    Attributes
    ----------
    X, Y, Z : components along body x, y, z [N].
    """

    X: Scalar
    Y: Scalar
    Z: Scalar


def dimensional(coef: Coefficients, qdyn: Scalar, S: Scalar, b: Scalar, cbar: Scalar) -> Wrench:
    """Forces and moments from the coefficients ``coef`` at dynamic pressure ``qdyn`` [Pa] (FMdims), for wing
    area ``S`` [m²], span ``b`` [m] and mean aerodynamic chord ``cbar`` [m]."""
    qS = qdyn * S
    return Wrench(qS * coef.CX, qS * coef.CY, qS * coef.CZ, qS * b * coef.Cl, qS * cbar * coef.Cm, qS * b * coef.Cn)


def gravity(m: Scalar, g: Scalar, theta: Scalar, phi: Scalar) -> Force:
    """Weight of mass ``m`` [kg] in gravity ``g`` [m/s²] along the body axes, at pitch angle ``theta`` and roll
    angle ``phi`` [rad]."""
    w = m * g
    return Force(-w * ca.sin(theta), w * ca.cos(theta) * ca.sin(phi), w * ca.cos(theta) * ca.cos(phi))


def wind_forces(
    m: Scalar,
    p: Scalar,
    q: Scalar,
    r: Scalar,
    uw: Scalar,
    vw: Scalar,
    ww: Scalar,
    uw_dot: Scalar,
    vw_dot: Scalar,
    ww_dot: Scalar,
) -> Force:
    """Apparent force −m(V̇_w + ω × V_w) [N] of the air-mass motion (Fwind).

    Parameters
    ----------
    m : mass [kg].
    p, q, r : body rates [rad/s].
    uw, vw, ww : air-mass velocity over the ground along the body axes [m/s].
    uw_dot, vw_dot, ww_dot : its rate of change seen in the body axes [m/s²].
    """
    return Force(
        -m * (uw_dot + q * ww - r * vw),
        -m * (vw_dot - p * ww + r * uw),
        -m * (ww_dot + p * vw - q * uw),
    )
