"""The environment (`beaver_cas.environment`): winds rotated into the body axes with the attitude, the
rates of a shear along the state-fixed ẋ, and the rates of raw wind signals.

Expected values come from outside the code under test: the wind force −m C_bn dV_w/dt of a shear by hand,
the drift of a steady wind, the body-axis components of an Earth-frame gust, and the rate of a ramp.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import beaver_cas as bc
from beaver_cas import signals
from beaver_cas import signals as sig
from beaver_cas.wind import Gust
from conftest import DEG, STATE


def test_steady_wind_leaves_the_air_relative_motion_and_drifts_the_track(cruise: bc.TrimPoint) -> None:
    doublet = {"de": sig.doublet(1 * DEG, 1.0, 2.0), "da": sig.pulse(2 * DEG, 3.0, 1.0)}
    calm = bc.simulate(cruise, 30.0, doublet, dt=0.05)
    windy = bc.simulate(cruise, 30.0, doublet, dt=0.05, wind=bc.ConstantWind(12.0, 270.0))
    np.testing.assert_allclose(windy.x[:, :9], calm.x[:, :9], atol=1e-7)
    np.testing.assert_allclose(windy.x[:, 11], calm.x[:, 11], atol=1e-6)
    # wind from the west blows east at 12 m/s: the track drifts 12 t to the east, none north
    np.testing.assert_allclose(windy.x[:, 10] - calm.x[:, 10], 12.0 * windy.t, atol=1e-6)
    np.testing.assert_allclose(windy.x[:, 9], calm.x[:, 9], atol=1e-6)
    np.testing.assert_allclose(windy.y["X_w"], 0.0, atol=1e-9)  # a uniform steady wind exerts no force
    assert windy.y["Vg"][0] == pytest.approx(
        math.hypot(45 * math.cos(cruise.x[2]), 12 + 45 * math.sin(cruise.x[2])), rel=1e-3
    )


def test_shear_wind_force_is_minus_m_C_bn_dVw_dt() -> None:
    point = bc.trim(bc.WingsLevel(40.0, 100.0, gamma=4 * DEG))
    shear = bc.BoundaryLayerWind(6.0, 300.0)
    run = bc.simulate(point, 10.0, wind=shear, dt=0.5)
    m = 2288.231
    for k in (4, 12, 20):
        V, a, b, p, q, r, psi, theta, phi, _, _, H = run.x[k]
        h_dot = run.y["Hdot"][k]
        dV_dh = 6.0 * 0.2545 * H ** (0.2545 - 1) / 1.3470  # hand derivative of the profile
        d = math.radians(300.0)
        dvn = np.array([-math.cos(d), -math.sin(d), 0.0]) * dV_dh * h_dot
        cps, sps, ct, st, cp, sp = (
            math.cos(psi),
            math.sin(psi),
            math.cos(theta),
            math.sin(theta),
            math.cos(phi),
            math.sin(phi),
        )
        C_nb = np.array(
            [
                [ct * cps, sp * st * cps - cp * sps, cp * st * cps + sp * sps],
                [ct * sps, sp * st * sps + cp * cps, cp * st * sps - sp * cps],
                [-st, sp * ct, cp * ct],
            ]
        )
        expected = -m * C_nb.T @ dvn
        got = np.array([run.y["X_w"][k], run.y["Y_w"][k], run.y["Z_w"][k]])
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)
        assert abs(h_dot) > 1.0


def _shear_rate(speed_ref: float, h: float) -> float:
    """d/dh of the boundary-layer profile speed_ref (h^0.2545 − 0.4097)/1.3470 [1/s]."""
    return speed_ref * 0.2545 * h ** (0.2545 - 1.0) / 1.3470


def test_shear_with_altitude_held_gives_no_wind_force() -> None:
    climb = bc.trim(bc.WingsLevel(40.0, 50.0, gamma=math.radians(3.0)))
    shear = bc.BoundaryLayerWind(5.0)
    held = bc.simulate(climb, 5.0, wind=shear, xfix=["H"])
    assert held.stopped is None
    assert np.all(held["H"] == climb.x[STATE["H"]])
    for name in ("X_w", "Y_w", "Z_w"):
        assert np.max(np.abs(held.y[name])) <= 1e-9
    for name in ("V", "alpha", "beta", "p", "q", "r", "theta", "phi"):
        assert np.max(np.abs(held[name] - climb.x[STATE[name]])) <= 1e-8
    # free H: the wind force of the shear felt along Hdot, by hand at t = 0 (psi = phi = 0, q = 0):
    # Earth wind (-V_w(H), 0, 0); body force -m C_bn dV_w/dt = m V_w'(H) Hdot (cos theta, 0, sin theta)
    free = bc.simulate(climb, 5.0, wind=shear)
    m = bc.default_model().aircraft.m
    theta, H = climb.x[STATE["theta"]], climb.x[STATE["H"]]
    Hdot = climb.x[STATE["V"]] * math.sin(math.radians(3.0))
    force = m * _shear_rate(5.0, H) * Hdot
    assert abs(force) > 100.0
    assert free.y["X_w"][0] == pytest.approx(force * math.cos(theta), rel=1e-6)
    assert free.y["Z_w"][0] == pytest.approx(force * math.sin(theta), rel=1e-6)
    assert free.y["Y_w"][0] == pytest.approx(0.0, abs=1e-9)
    assert np.min(np.abs(free.y["X_w"])) > 0.5 * abs(force)


def test_earth_frame_gust_is_rotated_with_the_attitude(point: bc.TrimPoint) -> None:
    amp, length, start = 3.0, 120.0, 1.0
    run = bc.simulate(
        point, 8.0, {"da": signals.pulse(math.radians(3.0), 1.0, 1.0)}, wind=Gust(amp, length, start, "down")
    )
    dist = np.clip(point.x[STATE["V"]] * (run.t - start), 0.0, length)
    v = amp / 2 * (1 - np.cos(math.pi * dist / length))
    theta, phi = run["theta"], run["phi"]
    assert np.ptp(phi) > 0.01
    assert np.max(np.abs(run["uw"] - (-np.sin(theta) * v))) <= 1e-12
    assert np.max(np.abs(run["vw"] - np.sin(phi) * np.cos(theta) * v)) <= 1e-12
    assert np.max(np.abs(run["ww"] - np.cos(phi) * np.cos(theta) * v)) <= 1e-12


def test_raw_wind_ramp_gets_its_rate(point: bc.TrimPoint) -> None:
    run = bc.simulate(point, 5.0, {"ww": signals.ramp(2.0, 1.0, 2.0)})
    t = run.t
    assert np.max(np.abs(run["ww"] - np.clip(t - 1.0, 0.0, 2.0))) <= 1e-12
    during = (t >= 1.0) & (t < 3.0)
    assert np.max(np.abs(run["ww_dot"][during] - 1.0)) <= 1e-12
    assert np.max(np.abs(run["ww_dot"][~during])) <= 1e-12
    # the wind force of a body-axis ramp with q = r = 0 at t = 1: Z_w = -m ww_dot
    m = bc.default_model().aircraft.m
    assert run.y["Z_w"][np.searchsorted(t, 1.0)] == pytest.approx(-m, rel=1e-3)
