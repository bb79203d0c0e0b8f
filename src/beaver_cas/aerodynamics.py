"""Aerodynamic model of the Beaver (FDC blocks Dimless and Aeromod; Tjee & Mulder, LR-556).

Polynomials in α, β, the dimensionless rates and the control deflections, valid from 35 to
55 m/s TAS with attached flow.  The β̇ side-force term CYbdot is not part of CY here: FDC feeds it
through the β̇ equation (`eom.beta_dot_correction`), as in FDC 1.3.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

from ._types import Scalar


class Coefficients(NamedTuple):
    """Dimensionless force and moment coefficients along / about the body axes.

    Attributes
    ----------
    CX, CY, CZ : force coefficients along body x, y, z [-].
    Cl, Cm, Cn : moment coefficients about body x (roll), y (pitch), z (yaw) [-].
    """

    CX: Scalar
    CY: Scalar
    CZ: Scalar
    Cl: Scalar
    Cm: Scalar
    Cn: Scalar


class Rates(NamedTuple):
    """Dimensionless body rates; qc̄/V uses the full chord, as the coefficients are defined."""

    pb2V: Scalar
    """p·b/(2V) [-]."""
    qcV: Scalar
    """q·c̄/V [-]."""
    rb2V: Scalar
    """r·b/(2V) [-]."""


def dimensionless_rates(V: Scalar, p: Scalar, q: Scalar, r: Scalar, b: Scalar, cbar: Scalar) -> Rates:
    """Dimensionless rates from airspeed ``V`` [m/s], the body rates ``p``, ``q``, ``r`` [rad/s], span ``b`` and
    mean aerodynamic chord ``cbar`` [m]."""
    return Rates(pb2V=p * b / (2.0 * V), qcV=q * cbar / V, rb2V=r * b / (2.0 * V))


def aero_coefficients(
    alpha: Scalar,
    beta: Scalar,
    rates: Rates,
    de: Scalar,
    da: Scalar,
    dr: Scalar,
    df: Scalar,
    c: Mapping[str, float],
) -> Coefficients:
    """Tjee & Mulder aerodynamic coefficients.

    Parameters
    ----------
    alpha, beta : angle of attack and sideslip [rad].
    rates : dimensionless rates (`dimensionless_rates`).
    de, da, dr, df : elevator, aileron, rudder and flap deflections [rad].
    c : coefficient table (`Aircraft.aero`).
    """
    pb, qc, rb = rates
    cx = (
        c["CX0"]
        + c["CXa"] * alpha
        + c["CXa2"] * alpha**2
        + c["CXa3"] * alpha**3
        + c["CXq"] * qc
        + c["CXdr"] * dr
        + c["CXdf"] * df
        + c["CXadf"] * alpha * df
    )
    cy = (
        c["CY0"]
        + c["CYb"] * beta
        + c["CYp"] * pb
        + c["CYr"] * rb
        + c["CYda"] * da
        + c["CYdr"] * dr
        + c["CYdra"] * alpha * dr
    )
    cz = (
        c["CZ0"]
        + c["CZa"] * alpha
        + c["CZa3"] * alpha**3
        + c["CZq"] * qc
        + c["CZde"] * de
        + c["CZdeb2"] * de * beta**2
        + c["CZdf"] * df
        + c["CZadf"] * alpha * df
    )
    cl = (
        c["Cl0"]
        + c["Clb"] * beta
        + c["Clp"] * pb
        + c["Clr"] * rb
        + c["Clda"] * da
        + c["Cldr"] * dr
        + c["Cldaa"] * alpha * da
    )
    cm = (
        c["Cm0"]
        + c["Cma"] * alpha
        + c["Cma2"] * alpha**2
        + c["Cmb2"] * beta**2
        + c["Cmq"] * qc
        + c["Cmr"] * rb
        + c["Cmde"] * de
        + c["Cmdf"] * df
    )
    cn = (
        c["Cn0"]
        + c["Cnb"] * beta
        + c["Cnb3"] * beta**3
        + c["Cnp"] * pb
        + c["Cnq"] * qc
        + c["Cnr"] * rb
        + c["Cnda"] * da
        + c["Cndr"] * dr
    )
    return Coefficients(cx, cy, cz, cl, cm, cn)
