"""Atmosphere and air data (FDC blocks Atmosph, Airdata1–3).

International standard troposphere with altitude-dependent gravity, exactly as FDC 1.3 computes
it (the pressure exponent uses the local g(H), so that ẋ matches FDC).  Every function works on floats and
on CasADi expressions alike.

Only the pressure law keeps FDC's rounded constant (`LAMBDA_R`), because the state derivative
must match FDC.  The air-data outputs use the exact κR and 2/ρ₀, where FDC writes the rounded
401.8743 and 1.63265 (relative differences of 1e-7 and 1e-6).
"""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca

from ._types import Scalar

G0 = 9.80665
"""Standard gravity [m/s²]; also the unit of FDC's accelerations (FDC's help says m/s², they are in g₀)."""
R_AIR = 287.053
"""Gas constant of air [J/(kg·K)]."""
KAPPA = 1.4
"""Ratio of specific heats of air [-]."""
T0 = 288.15
"""Sea-level temperature [K]."""
P0 = 101325.0
"""Sea-level pressure [Pa]."""
LAPSE = 0.0065
"""Temperature lapse rate in the troposphere [K/m]."""
R_EARTH = 6371020.0
"""Earth radius used by the gravity model [m]."""
LAMBDA_R = 1.86584
"""λR of the pressure law as FDC writes it [m²/(s²·K)]; 0.0065 × 287.053 = 1.8658445 rounded.

FDC's stored state derivatives are reproduced to 1e-16 only with this rounded value."""
RHO0 = 1.225
"""Sea-level density of the equivalent and calibrated airspeeds [kg/m³]."""
H_MAX = 11000.0
"""Top of the troposphere, the highest altitude the model accepts [m]."""
SUTHERLAND_BETA = 1.458e-6
"""Sutherland constant [kg/(m·s·K^½)]."""
SUTHERLAND_S = 110.4
"""Sutherland temperature [K]."""


class Atmosphere(NamedTuple):
    """Atmospheric state at one altitude (FDC's yatm)."""

    rho: Scalar
    """Air density [kg/m³]."""
    ps: Scalar
    """Static pressure [Pa]."""
    T: Scalar
    """Static temperature [K]."""
    mu: Scalar
    """Dynamic viscosity [kg/(m·s)]."""
    g: Scalar
    """Gravitational acceleration [m/s²]."""


class AirData(NamedTuple):
    """Air-data quantities (FDC's yad1, yad2, yad3)."""

    a: Scalar
    """Speed of sound [m/s]."""
    Mach: Scalar
    """Mach number [-]."""
    qdyn: Scalar
    """Dynamic pressure ½ρV² [Pa]."""
    qc: Scalar
    """Impact pressure [Pa]."""
    Ve: Scalar
    """Equivalent airspeed [m/s]."""
    Vc: Scalar
    """Calibrated airspeed [m/s]."""
    Tt: Scalar
    """Total temperature [K]."""
    Re: Scalar
    """Unit Reynolds number [1/m]."""
    Rc: Scalar
    """Reynolds number based on the mean aerodynamic chord [-]."""


def atmosphere(H: Scalar) -> Atmosphere:
    """Standard troposphere at altitude ``H`` [m] above sea level."""
    T = T0 - LAPSE * H
    g = G0 * (R_EARTH / (R_EARTH + H)) ** 2
    ps = P0 * (T / T0) ** (g / LAMBDA_R)
    rho = ps / (R_AIR * T)
    mu = SUTHERLAND_BETA * T**1.5 / (T + SUTHERLAND_S)
    return Atmosphere(rho=rho, ps=ps, T=T, mu=mu, g=g)


def air_data(V: Scalar, atm: Atmosphere, cbar: Scalar) -> AirData:
    """Air data for true airspeed ``V`` [m/s] in atmosphere ``atm``, chord ``cbar`` [m]."""
    a = ca.sqrt(KAPPA * R_AIR * atm.T)
    mach = V / a
    qdyn = 0.5 * atm.rho * V**2
    qc = atm.ps * ((1.0 + 0.5 * (KAPPA - 1.0) * mach**2) ** (KAPPA / (KAPPA - 1.0)) - 1.0)
    ve = ca.sqrt(2.0 * qdyn / RHO0)
    vc = ca.sqrt(2.0 * KAPPA / (KAPPA - 1.0) * P0 / RHO0 * ((1.0 + qc / P0) ** ((KAPPA - 1.0) / KAPPA) - 1.0))
    tt = atm.T * (1.0 + 0.5 * (KAPPA - 1.0) * mach**2)
    re = atm.rho * V / atm.mu
    return AirData(a=a, Mach=mach, qdyn=qdyn, qc=qc, Ve=ve, Vc=vc, Tt=tt, Re=re, Rc=re * cbar)
