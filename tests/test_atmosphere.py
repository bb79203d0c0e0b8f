"""Atmosphere and air data against the table of model.md §2.2 and textbook relations."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from beaver_cas import atmosphere as atm

# H, T, ps, rho, mu, g, a — model.md §2.2 check values.
TABLE = [
    (0.0, 288.15, 101325.000, 1.224999, 1.789380e-5, 9.806650, 340.2941),
    (609.6, 284.1876, 94214.201, 1.154913, 1.770198e-5, 9.804774, 337.9463),
    (1828.8, 276.2628, 81209.886, 1.024058, 1.731445e-5, 9.801022, 333.2010),
    (3048.0, 268.3380, 69706.539, 0.904960, 1.692162e-5, 9.797273, 328.3872),
]


@pytest.mark.parametrize(("H", "T", "ps", "rho", "mu", "g", "a"), TABLE)
def test_standard_atmosphere_table(H: float, T: float, ps: float, rho: float, mu: float, g: float, a: float) -> None:
    s = atm.atmosphere(H)
    assert pytest.approx(T, abs=5e-5) == s.T
    assert s.ps == pytest.approx(ps, abs=5e-4)
    assert s.rho == pytest.approx(rho, abs=5e-7)
    assert s.mu == pytest.approx(mu, abs=5e-12)
    assert s.g == pytest.approx(g, abs=5e-7)
    # the table's a uses FDC's rounded κR = 401.8743; beaver_cas uses 1.4 × 287.053 (1.2e-7 relative)
    assert atm.air_data(45.0, s, 1.5875).a == pytest.approx(a, rel=2e-7)


def test_gas_law_and_sea_level() -> None:
    s = atm.atmosphere(1234.5)
    assert s.ps == pytest.approx(s.rho * 287.053 * s.T, rel=1e-14)
    sl = atm.atmosphere(0.0)
    assert (sl.T, sl.ps, sl.g) == (288.15, 101325.0, 9.80665)


@given(V=st.floats(20.0, 80.0), H=st.floats(0.0, 4000.0))
def test_air_data_relations(V: float, H: float) -> None:
    s = atm.atmosphere(H)
    d = atm.air_data(V, s, 1.5875)
    assert d.qdyn == pytest.approx(0.5 * s.rho * V**2, rel=1e-14)
    assert d.Ve == pytest.approx(V * math.sqrt(s.rho / 1.225), rel=1e-5)
    # low-Mach expansion of the isentropic impact pressure: qc = qdyn (1 + M²/4 + M⁴/40 + ...)
    assert d.qc == pytest.approx(d.qdyn * (1 + d.Mach**2 / 4 + d.Mach**4 / 40), rel=1e-6)
    assert d.Tt == pytest.approx(s.T + V**2 / (2 * 1004.6855), rel=1e-6)  # cp = κR/(κ−1)
    assert d.Rc == pytest.approx(d.Re * 1.5875, rel=1e-14)


def test_calibrated_equals_true_airspeed_at_sea_level() -> None:
    d = atm.air_data(50.0, atm.atmosphere(0.0), 1.5875)
    assert d.Vc == pytest.approx(50.0, rel=1e-6)
    assert d.Ve == pytest.approx(50.0 * math.sqrt(101325.0 / (287.053 * 288.15) / 1.225), rel=1e-12)
