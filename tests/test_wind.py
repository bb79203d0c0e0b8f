"""Wind models (`beaver_cas.wind`): `ConstantWind` and `BoundaryLayerWind` components and profile, the
1 − cos `Gust`, `Dryden` filters and turbulence statistics, and the model's wind domain.

Expected values come from outside the code under test: hand values of the directions and the shear
profile, the 1 − cos gust shape, the Dryden filter equations and spectrum (FDC TURB2), and statistics of
seeded noise.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import cont2discrete, welch

import beaver_cas as bc
from beaver_cas import signals as sig
from beaver_cas.wind import Gust
from conftest import INPUT, STATE


def test_wind_components_and_directions() -> None:
    east = bc.ConstantWind(10.0, 270.0)
    assert east.velocity_ned(0.0, 0.0) == pytest.approx((0.0, 10.0, 0.0))
    assert bc.ConstantWind(10.0, 0.0).velocity_ned(0.0, 0.0) == pytest.approx((-10.0, 0.0, 0.0))
    back = bc.ConstantWind.from_components(3.0, -4.0)
    assert back.speed == pytest.approx(5.0) and back.velocity_ned(0.0, 0.0) == pytest.approx((3.0, -4.0, 0.0))
    shear = bc.BoundaryLayerWind(5.0, 270.0)
    assert float(shear.profile(9.14)) == pytest.approx(1.0, abs=2e-3)
    assert float(shear.profile(300.0)) == pytest.approx(2.8658, abs=1e-4) == float(shear.profile(1000.0))
    assert float(shear.profile(0.0)) == 0.0 and float(shear.profile(0.01)) == 0.0  # clipped (D9)


def test_dryden_filters_give_sigma_and_the_dryden_spectrum() -> None:
    turb = bc.Dryden(sigma=(1.5, 1.0, 0.7), L=(200.0, 150.0, 50.0), sample_time=0.1)
    V = 45.0
    sys = turb.filter_system(V)
    Ad, Bd, Cd, _, _ = cont2discrete((sys.A, sys.B, sys.C, sys.D), turb.sample_time, method="zoh")
    n = 400_000
    w = turb.noise(n, 7)
    x = np.zeros(5)
    ys = np.empty((n, 3))
    for k in range(n):  # exact discretisation of the same filters, same held noise
        ys[k] = Cd @ x
        x = Ad @ x + Bd @ w[k]
    ys = ys[1000:]
    np.testing.assert_allclose(ys.std(axis=0), turb.sigma, rtol=0.04)
    f, psd = welch(ys[:, 0], fs=1 / turb.sample_time, nperseg=4096)
    tau = 200.0 / V
    theory = 2 * 1.5**2 * (2 * tau) / (1 + (2 * math.pi * f * tau) ** 2)  # one-sided Φ_u
    band = (f > 0.005) & (f < 0.5)
    ratio = psd[band] / theory[band]
    assert np.median(ratio) == pytest.approx(1.0, abs=0.1)


def test_dryden_rates_follow_the_filter_equations() -> None:
    import casadi as ca

    turb = bc.Dryden(sigma=(1.2, 0.8, 0.5), L=(180.0, 90.0, 40.0))
    xt, w = np.array([0.3, -0.2, 0.4, 0.1, -0.5]), np.array([1.5, -0.7, 0.2])
    V = 42.0
    xs = ca.SX.sym("xt", 5)
    fn = ca.Function("d", [xs], list(turb.dynamics(xs, ca.DM(w), V)))
    xdot, vel, rate = (np.asarray(m).ravel() for m in fn(xt))
    ku = 1.2 * math.sqrt(2 * V / 180.0)
    assert xdot[0] == pytest.approx(w[0] - V / 180.0 * xt[0]) and vel[0] == pytest.approx(ku * xt[0])
    assert rate[0] == pytest.approx(ku * xdot[0])  # FDC TURB2: u̇_g = σ√(2V/L)·ẋ
    for k, (s, L) in enumerate(((0.8, 90.0), (0.5, 40.0))):
        x1, x2 = xt[1 + 2 * k], xt[2 + 2 * k]
        a0, a1 = (V / L) ** 2, 2 * V / L
        b0, b1 = s * math.sqrt(L / V) * a0, s * math.sqrt(3 * L / V) * (V / L)
        x1_dot = w[1 + k] - a1 * x1 - a0 * x2
        assert vel[1 + k] == pytest.approx(b1 * x1 + b0 * x2)
        assert rate[1 + k] == pytest.approx(b1 * x1_dot + b0 * x1)  # v̇_g = b1 ẋ1 + b0 x1


def test_turbulence_in_a_run_has_the_right_sigma_and_is_reproducible(cruise: bc.TrimPoint) -> None:
    turb = bc.Dryden(sigma=1.0, L=30.0, sample_time=0.05)  # short L: many correlation times in 600 s
    frozen = list(bc.BeaverModel.state_names)
    run = bc.simulate(cruise, 600.0, dt=0.05, turbulence=turb, xfix=frozen, seed=3)
    np.testing.assert_array_equal(run.x, np.tile(cruise.x, (run.t.size, 1)))  # every state held exactly
    std = run.u[:, 6:9].std(axis=0)
    np.testing.assert_allclose(std, 1.0, rtol=0.15)
    again = bc.simulate(cruise, 20.0, dt=0.05, turbulence=turb, seed=11)
    same = bc.simulate(cruise, 20.0, dt=0.05, turbulence=turb, seed=11)
    other = bc.simulate(cruise, 20.0, dt=0.05, turbulence=turb, seed=12)
    np.testing.assert_array_equal(again.x, same.x)
    assert np.abs(again.x - other.x).max() > 1e-3


def test_winds_obey_the_model_domain_during_a_run(cruise: bc.TrimPoint) -> None:
    with pytest.warns(bc.SimulationStoppedWarning):
        constant = bc.simulate(cruise, 5.0, {"uw": 150.0})
    assert constant.stopped == "uw = 150 m/s is outside [-100, 100] m/s at t = 0 s"
    with pytest.warns(bc.SimulationStoppedWarning):
        ramp = bc.simulate(
            cruise,
            5.0,
            {"uw": sig.ramp(200.0, 1.0, 2.0)},  # 100 m/s per s from t = 1 s,
            xfix=list(bc.default_model().state_names),
        )  # every state held: the wind alone
    crossing = 1.0 + 100.0 / 100.0
    assert ramp.stopped.startswith("uw = 1") and ramp.t[-1] == pytest.approx(crossing, abs=0.011)
    for wind, parameter in (
        (lambda: bc.ConstantWind(500.0, from_deg=270.0), "ConstantWind.speed"),
        (lambda: bc.ConstantWind(80.0, down=80.0), "ConstantWind.speed"),
        (lambda: bc.BoundaryLayerWind(40.0), "BoundaryLayerWind.speed_ref"),
        (lambda: bc.Gust(-120.0), "Gust.amplitude"),
    ):
        with pytest.raises(bc.ParameterError, match="beyond the model's wind domain") as err:
            wind()
        assert err.value.parameter == parameter
    assert bc.BoundaryLayerWind(34.0).speed_ref == 34.0  # 34 x 2.866 m/s at 300 m stays inside


def test_vertical_gust_follows_the_one_minus_cosine_shape(point: bc.TrimPoint) -> None:
    amp, length, start = 3.0, 120.0, 5.0
    V0 = point.x[STATE["V"]]
    calm = bc.simulate(point, 12.0)
    run = bc.simulate(point, 12.0, wind=Gust(amp, length, start, "w"))
    assert np.array_equal(run.t, calm.t)
    before = run.t <= start
    assert np.max(np.abs(run.x[before] - calm.x[before])) <= 1e-12
    assert np.max(np.abs(run.x[-1] - calm.x[-1])) > 0.1
    dist = np.clip(V0 * (run.t - start), 0.0, length)
    ww = amp / 2 * (1 - np.cos(math.pi * dist / length))
    ww_dot = np.where(
        (run.t >= start) & (dist < length), amp / 2 * math.pi * V0 / length * np.sin(math.pi * dist / length), 0.0
    )
    assert np.max(np.abs(run.u[:, INPUT["ww"]] - ww)) <= 1e-12
    assert np.max(np.abs(run.u[:, INPUT["ww_dot"]] - ww_dot)) <= 1e-9
    assert np.max(np.abs(run.u[:, [INPUT["uw"], INPUT["vw"], INPUT["uw_dot"], INPUT["vw_dot"]]])) == 0.0
