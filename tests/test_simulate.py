"""Simulation: trimmed flight stays put, CVODES against RK4 and the linear model, reproducibility, state
fixing, substeps, batches, bad input and the CLI (wind physics and turbulence statistics: test_wind.py and
test_environment.py)."""

from __future__ import annotations

import math
from pathlib import Path

import control
import numpy as np
import pytest
from click.testing import CliRunner

import beaver_cas as bc
from beaver_cas import signals as sig
from beaver_cas.cli import main
from conftest import DEG


@pytest.mark.parametrize(
    "condition",
    [
        bc.WingsLevel(45.0, 1828.8),
        bc.SteadyTurn(45.0, 1000.0, turn_rate=3 * DEG),
        bc.WingsLevel(40.0, 500.0, gamma=3 * DEG),
    ],
    ids=str,
)
def test_trimmed_flight_stays_trimmed_for_60_s(condition: bc.Condition) -> None:
    point = bc.trim(condition)
    # A climb is steady only at constant air density: hold H (FIXSTATE), as FDC would.
    climbing = bool(condition.gamma)
    run = bc.simulate(point, 60.0, dt=0.1, xfix=["H"] if climbing else None)
    assert run.stopped is None and run.t[-1] == 60.0
    np.testing.assert_allclose(run.x[:, :6], np.tile(point.x[:6], (run.t.size, 1)), atol=1e-6)
    np.testing.assert_allclose(run.x[:, 7:9], np.tile(point.x[7:9], (run.t.size, 1)), atol=1e-6)
    psi_dot, _, _, xe_dot, ye_dot, h_dot = point.xdot[6:]
    np.testing.assert_allclose(run.x[:, 6], point.x[6] + psi_dot * run.t, atol=1e-5)
    np.testing.assert_allclose(run.y["gamma"], condition.gamma or 0.0, atol=1e-7)
    expected_H = point.x[11] + (0.0 if climbing else h_dot * run.t)
    np.testing.assert_allclose(run.x[:, 11], expected_H, atol=1e-4)


def rk4(
    model: bc.BeaverModel, x0: np.ndarray, u0: np.ndarray, signal: sig.Signal, channel: int, t_final: float, h: float
) -> np.ndarray:
    """Classic fixed-step RK4 of model.f, the input signal sampled at the stages."""

    def f(t: float, x: np.ndarray) -> np.ndarray:
        u = u0.copy()
        u[channel] += signal.value(t)[0]
        return np.asarray(model.f(x, u)).ravel()

    x, out = x0.copy(), [x0.copy()]
    for k in range(int(round(t_final / h))):
        t = k * h
        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h * (1 - 1e-12), x + h * k3)  # the left limit at a breakpoint ending the step
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x.copy())
    return np.array(out)


def test_cvodes_agrees_with_rk4_through_a_doublet(model: bc.BeaverModel, cruise: bc.TrimPoint) -> None:
    doublet = sig.doublet(3 * DEG, 0.5, 1.0)
    run = bc.simulate(cruise, 5.0, {"de": doublet}, dt=0.01, rtol=1e-10, atol=1e-10, method="cvodes")
    reference = rk4(model, cruise.x, cruise.u, doublet, 0, 5.0, 0.01)
    np.testing.assert_allclose(run.x, reference, rtol=0, atol=2e-7)
    assert np.abs(run.x[:, 4]).max() > 0.05  # the doublet moved the aircraft


def test_small_responses_agree_with_the_linear_model(cruise: bc.TrimPoint) -> None:
    amplitude = 0.05 * DEG
    run = bc.simulate(cruise, 20.0, {"de": sig.doublet(amplitude, 1.0, 2.0)}, dt=0.002)
    lin = bc.linearize(cruise, inputs=["de"])
    # forced_response interpolates the input linearly between samples: a fine grid keeps that small
    de = sig.doublet(amplitude, 1.0, 2.0).value(run.t)
    resp = control.forced_response(lin, T=run.t, U=de)
    idx = [0, 1, 4, 7, 11]
    deviation = run.x[:, idx] - cruise.x[idx]
    scale = np.abs(deviation).max(axis=0)
    err = np.abs(resp.states[idx].T - deviation).max(axis=0)
    assert np.all(err <= 0.01 * scale), err / scale


def test_xfix_holds_states_exactly(cruise: bc.TrimPoint) -> None:
    run = bc.simulate(cruise, 20.0, {"de": sig.step(-2 * DEG, 1.0)}, xfix="V", dt=0.1)
    assert np.all(run.x[:, 0] == cruise.x[0])
    assert np.abs(run.x[:, 7] - cruise.x[7]).max() > 0.01
    sym = bc.simulate(cruise, 20.0, {"da": sig.pulse(5 * DEG, 1.0, 1.0)}, xfix="symmetric", dt=0.1)
    for i in (2, 3, 5, 6, 8, 10):
        assert np.all(sym.x[:, i] == cruise.x[i])


def test_leaving_the_domain_stops_the_run_early() -> None:
    point = bc.trim(bc.WingsLevel(45.0, 30.0, gamma=-3 * DEG))
    with pytest.warns(bc.SimulationStoppedWarning, match="H = -"):
        run = bc.simulate(point, 60.0, dt=0.1)
    assert run.stopped is not None and run.stopped.startswith("H = -")
    assert run.t[-1] < 60.0 and np.all(run.x[:, 11] >= 0.0)
    assert run.t[-1] == pytest.approx(30.0 / (45.0 * math.sin(3 * DEG)), abs=0.2)


def test_signals_values_and_breakpoints() -> None:
    assert sig.step(2.0, 1.0).value([0.5, 1.0, 3.0]).tolist() == [0.0, 2.0, 2.0]
    assert sig.pulse(1.0, 1.0, 0.5).value([0.99, 1.0, 1.49, 1.5]).tolist() == [0.0, 1.0, 1.0, 0.0]
    d = sig.doublet(1.0, 1.0, 2.0)
    assert d.value([0.5, 1.5, 2.5, 3.5]).tolist() == [0.0, 1.0, -1.0, 0.0] and d.breakpoints() == (1.0, 2.0, 3.0)
    m = sig.multistep([3, 3, 3, -3, -3, 3, -3], 0.0, 1.0)
    assert m.value(np.arange(8) + 0.5).tolist() == [3, 3, 3, -3, -3, 3, -3, 0]
    r = sig.ramp(2.0, 1.0, 4.0)
    assert r.value([0.0, 1.0, 3.0, 5.0, 9.0]).tolist() == [0.0, 0.0, 1.0, 2.0, 2.0]
    s = sig.sine(2.0, 0.25, 1.0)
    assert s.value([0.5, 1.0, 2.0]) == pytest.approx([0.0, 0.0, 2.0])
    smp = sig.sampled([0.0, 1.0, 3.0], [0.0, 2.0, -2.0])
    assert smp.value([-1.0, 0.5, 2.0, 4.0]).tolist() == [0.0, 1.0, 0.0, -2.0]
    total = sig.step(1.0, 0.0) + sig.sine(1.0, 1.0, 2.0) + sig.pulse(1.0, 1.0, 1.0)
    assert total.breakpoints() == (0.0, 1.0, 2.0) and total.value([1.5])[0] == 2.0
    assert sum([sig.step(1.0), sig.step(2.0)]).value([1.0])[0] == 3.0
    assert sig.parse("de=doublet:2deg:1:2") == ("de", sig.doublet(2 * DEG, 1.0, 2.0))
    assert sig.parse("pz=step:1.5:3")[1].value([4.0])[0] == 1.5


def test_sine_and_ramp_inputs_are_integrated_exactly(model: bc.BeaverModel, cruise: bc.TrimPoint) -> None:
    wave = sig.sine(1 * DEG, 0.5, 0.3) + sig.ramp(-1 * DEG, 1.0, 2.0)
    run = bc.simulate(cruise, 4.0, {"dr": wave}, dt=0.01, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(run.u[:, 2] - cruise.u[2], wave.value(run.t), atol=1e-15)
    reference = rk4(model, cruise.x, cruise.u, wave, 2, 4.0, 0.01)
    np.testing.assert_allclose(run.x, reference, atol=2e-7)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda p: bc.simulate(p, 0.0), r"t_final = 0\.0 must be a finite number > 0"),
        (lambda p: bc.simulate(p, -5.0), r"t_final = -5\.0"),
        (lambda p: bc.simulate(p, 10.0, dt=0.0), r"dt = 0\.0"),
        (lambda p: bc.simulate(p, 10.0, {"elevator": sig.step(0.1)}), "'elevator' is neither a model input"),
        (lambda p: bc.simulate(p, 10.0, {"de": "0.1"}), "is not a signal"),
        (lambda p: bc.simulate(p, 10.0, wind="strong"), "not a wind model"),
        (lambda p: bc.simulate(p, 10.0, xfix=["Vee"]), "unknown name 'Vee'"),
        (lambda p: sig.pulse(1.0, 0.0, -1.0), r"duration = -1\.0 must be a finite number > 0"),
        (lambda p: sig.step(math.nan), r"amplitude = nan must be a finite number"),
        (lambda p: sig.sampled([0.0, 0.0], [1.0, 2.0]), "strictly increasing"),
        (lambda p: sig.multistep([], 0.0, 1.0), "at least one level"),
        (lambda p: sig.parse("de=wobble:1:2"), "unknown kind 'wobble'"),
        (lambda p: bc.Dryden(sigma=-1.0), r"Dryden\.sigma"),
        (lambda p: bc.Dryden(L=(1.0, 2.0)), "one number or three"),
        (lambda p: bc.ConstantWind(-3.0, 0.0), r"ConstantWind\.speed = -3\.0"),
    ],
)
def test_bad_arguments_raise_clear_errors(cruise: bc.TrimPoint, call, message: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises((ValueError, TypeError), match=message):
        call(cruise)


def test_batch_matches_single_runs(cruise: bc.TrimPoint) -> None:
    turb = bc.Dryden(sigma=1.0)
    runs = bc.simulate_batch(cruise, 10.0, seeds=[1, 2, 3], dt=0.05, turbulence=turb, chunk=2, progress=False)
    for seed, run in zip([1, 2, 3], runs):
        single = bc.simulate(cruise, 10.0, dt=0.05, turbulence=turb, seed=seed)
        np.testing.assert_allclose(run.x, single.x, rtol=0, atol=1e-12)
    inputs = [{"de": sig.pulse(a * DEG, 1.0, 0.5)} for a in (1.0, -1.0)]
    pair = bc.simulate_batch(cruise, 5.0, inputs=inputs, dt=0.05)
    assert pair[0].x[-1, 4] == pytest.approx(-(pair[1].x[-1, 4]), rel=0.05)
    assert len(bc.simulate_batch(cruise, 5.0, inputs=inputs, seeds=[1, 2, 3], dt=0.05, progress=False)) == 6


def test_result_frame_and_plot(tmp_path: Path, cruise: bc.TrimPoint) -> None:
    run = bc.simulate(cruise, 5.0, {"de": sig.doublet(1 * DEG, 1.0, 2.0)}, dt=0.1)
    frame = run.to_frame()
    assert frame.index.name == "t [s]" and "alpha [rad]" in frame and "P_kW [kW]" in frame
    assert frame.shape == (51, 12 + 12 + len(bc.OUTPUTS))
    assert run.to_frame(units=False)["V"].iloc[0] == 45.0 and run["qdyn"].shape == (51,)
    png = tmp_path / "run.png"
    run.plot(str(png))
    assert png.stat().st_size > 10_000


def test_cli_simulate(tmp_path: Path) -> None:
    csv, png = tmp_path / "r.csv", tmp_path / "r.png"
    result = CliRunner().invoke(
        main,
        [
            "simulate",
            "--V",
            "45",
            "--H",
            "1828.8",
            "--t-final",
            "10",
            "--input",
            "de=doublet:2deg:1:2",
            "--wind",
            "10@270",
            "--turbulence",
            "1.0",
            "--seed",
            "1",
            "--csv",
            str(csv),
            "--plot",
            str(png),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "1001 points" in result.output and csv.exists() and png.exists()
    bad = CliRunner().invoke(main, ["simulate", "--t-final", "-1"])
    assert bad.exit_code == 2 and "t_final" in bad.output
    bad_wind = CliRunner().invoke(main, ["simulate", "--wind", "ten"])
    assert bad_wind.exit_code == 2 and "SPEED@FROM_DEG" in bad_wind.output


def test_breakpoints_between_output_times_are_honoured(model: bc.BeaverModel, cruise: bc.TrimPoint) -> None:
    pulse = sig.pulse(2 * DEG, 1.005, 0.5)  # starts and ends between the 0.01 s output times
    run = bc.simulate(cruise, 3.0, {"de": pulse}, dt=0.01, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(run.t, np.arange(301) * 0.01, rtol=0, atol=1e-12)  # the output grid is dt's alone
    reference = rk4(model, cruise.x, cruise.u, pulse, 0, 3.0, 0.005)[::2]  # RK4 steps land on the breakpoints
    np.testing.assert_allclose(run.x, reference, atol=2e-7)
    np.testing.assert_array_equal(run.u[:, 0] - cruise.u[0], pulse.value(run.t))


def test_noise_samples_off_the_output_grid(cruise: bc.TrimPoint) -> None:
    run = bc.simulate(cruise, 3.0, dt=0.03, turbulence=bc.Dryden(sample_time=0.1), seed=2)
    assert run.stopped is None
    np.testing.assert_allclose(run.t, np.arange(101) * 0.03, rtol=0, atol=1e-12)  # noise samples are not outputs
    fine = bc.simulate(cruise, 3.0, dt=0.01, turbulence=bc.Dryden(sample_time=0.1), seed=2)
    np.testing.assert_allclose(run.x, fine.x[::3], atol=1e-7)  # the same noise, held over the same samples


# -- every run checks itself (issue "Every answer checks itself") -------------------------------
def _follower(actuator: bc.Controller) -> list:
    """de_cmd = theta − theta_ref (deviations; nose-up elevator is negative) into ``actuator``: the audit's loop."""
    law = control.ss([], [], [], [[-1.0, 1.0]], inputs=["theta_ref", "theta"], outputs=["de_cmd"], name="follow")
    return [law, actuator]


@pytest.mark.parametrize(
    "actuator",
    [
        bc.actuators.first_order("de", 3e-3),
        bc.actuators.second_order("de", 1000.0, 0.7),
        bc.actuators.second_order("de", 300.0, 0.1),
    ],
    ids=["tau-3ms", "omega-1000", "omega-300-zeta-0.1"],
)
def test_fast_actuators_get_substeps_and_agree_with_cvodes(cruise: bc.TrimPoint, actuator: bc.Controller) -> None:
    """RK4 behind a block far faster than the 0.01 s slot: substeps chosen from the loop's exact Jacobian."""
    inputs = {"theta_ref": sig.step(0.02, 0.5)}
    run = bc.simulate(cruise, 2.0, inputs, controllers=_follower(actuator))
    ref = bc.simulate(cruise, 2.0, inputs, controllers=_follower(actuator), method="cvodes", rtol=1e-10, atol=1e-10)
    assert run.stopped is None and ref.stopped is None
    assert run.integration.substeps > 1 and run.integration.fastest_in == "de_actuator"
    assert run.integration.fastest * run.integration.step <= 1.0  # |λ| h within the documented bound
    np.testing.assert_allclose(run["theta"], ref["theta"], atol=1e-6)
    np.testing.assert_allclose(run["V"], ref["V"], atol=1e-5)
    np.testing.assert_allclose(run.t, np.arange(201) * 0.01, atol=1e-12)  # substeps are not outputs


def test_a_loop_too_stiff_for_rk4_is_refused_naming_the_block(cruise: bc.TrimPoint) -> None:
    loop = _follower(bc.actuators.first_order("de", 1e-4))  # |λ| = 1e4 1/s against a 0.01 s slot
    with pytest.raises(bc.ParameterError, match="block 'de_actuator'.*method='cvodes'") as err:
        bc.simulate(cruise, 1.0, {"theta_ref": sig.step(0.02, 0.5)}, controllers=loop)
    assert err.value.parameter == "controllers"
    ref = bc.simulate(cruise, 1.0, {"theta_ref": sig.step(0.02, 0.5)}, controllers=loop, method="cvodes")
    assert ref.stopped is None and ref.integration.stiff  # CVODES switches to BDF for such a loop
    # behind a 0.1 ms lag the elevator follows its command, de = theta - theta_ref, a few tau after the step,
    # late by the lag's tau times the command's rate: |tau * theta_dot| < 1e-4 s * 0.05 rad/s
    late = ref.t > 0.6
    np.testing.assert_allclose(ref["de"][late] - cruise.u[0], (ref["theta"][late] - cruise.x[7]) - 0.02, atol=5e-6)


def test_a_long_step_is_substepped_not_blamed_on_the_aircraft(cruise: bc.TrimPoint) -> None:
    """max_step = 1 s against the roll subsidence (|λ| ≈ 5 1/s): RK4 alone diverged (audit 'max_step-1.0')."""
    pulse = {"da": sig.pulse(0.05, 1.0, 1.0)}
    run = bc.simulate(cruise, 30.0, pulse, max_step=1.0, dt=1.0)
    ref = bc.simulate(cruise, 30.0, pulse, dt=1.0, method="cvodes", rtol=1e-10, atol=1e-10)
    assert run.stopped is None and run.integration.substeps >= 4 and run.integration.fastest_in == "aircraft"
    np.testing.assert_allclose(run["phi"], ref["phi"], atol=1e-3)


def test_fast_input_sines_get_substeps(model: bc.BeaverModel, cruise: bc.TrimPoint) -> None:
    run = bc.simulate(cruise, 1.0, {"de": sig.sine(1e-3, 300.0 / (2 * math.pi))})  # 300 rad/s
    assert run.integration.fastest == pytest.approx(300.0) and run.integration.fastest_in == "inputs['de']"
    assert run.integration.substeps >= 4


@pytest.mark.parametrize(
    ("law", "value"),
    [(lambda x, u: u[0] + float("nan"), "nan"), (lambda x, u: 1e-3 / u[0], "inf")],  # 1/0 at the trim
    ids=["nan", "inf"],
)
def test_a_non_finite_command_stops_the_run_naming_block_and_label(cruise: bc.TrimPoint, law, value: str) -> None:  # type: ignore[no-untyped-def]
    block = bc.Controller("bad", [], ["theta"], ["de"], None, law)
    with pytest.warns(bc.SimulationStoppedWarning, match="'de' written by block 'bad'"):
        run = bc.simulate(cruise, 5.0, controllers=[block])
    assert run.stopped == f"the signal 'de' written by block 'bad' is {value} at t = 0 s" and run.t[-1] == 0.0
    assert np.all(np.isfinite(run.x))  # nothing non-finite is returned as flown


def test_a_nan_behind_a_rate_limiter_is_not_flown_as_a_limit(cruise: bc.TrimPoint) -> None:
    nan_at_1s = bc.Controller("bad", [], ["theta_ref"], ["de_cmd"], None, lambda x, u: u[0] * float("nan"))
    with pytest.warns(bc.SimulationStoppedWarning):
        run = bc.simulate(
            cruise, 3.0, {"theta_ref": sig.step(1.0, 1.0)}, controllers=[nan_at_1s, bc.actuators.rate_limit("de", 0.5)]
        )
    assert run.t[-1] < 1.05 and "non-finite" not in run.stopped and "nan" in run.stopped


@pytest.mark.parametrize(
    ("period", "samples"),
    [(1e6, 1), (2e5, 1), (0.1, 11), (0.0100000001, 100), (0.100000001, 10), (0.3, 4)],
)
def test_discrete_blocks_take_every_sample_once(cruise: bc.TrimPoint, period: float, samples: int) -> None:
    """A counter sampled at k·period, k = 0, 1, ... <= 1 s: each instant exactly once (audit 'disc-*')."""
    count = bc.Controller("count", ["k"], ["theta_ref"], ["z"], lambda x, u: x + 1, lambda x, u: x, dt=period)
    reader = bc.Controller("read", [], ["z"], ["df"], None, lambda x, u: 0.0 * u[0])
    run = bc.simulate(cruise, 1.2, {"theta_ref": 0.0}, controllers=[count, reader])
    z = run.signals["z"]
    resolution = 1e-9 * 1.2  # instants closer than 1e-9 * t_final are one point (simulate.TIME_RESOLUTION)
    expected = np.floor((run.t + resolution) / period)  # the counter's value at t: samples so far − 1
    np.testing.assert_array_equal(z, expected)
    assert z[run.t <= 1.0][-1] == samples - 1
    np.testing.assert_allclose(run.t, np.arange(121) * 0.01, atol=1e-12)  # the user's grid, not the samples'


def test_discrete_blocks_keep_the_output_grid(cruise: bc.TrimPoint) -> None:
    fast = bc.Controller("fast", ["s"], ["theta"], ["de"], lambda x, u: 0.5 * x, lambda x, u: x, dt=0.01)
    run = bc.simulate(cruise, 10.0, dt=0.1, controllers=[fast], turbulence=bc.Dryden(1.0), seed=1)
    np.testing.assert_allclose(run.t, np.arange(101) * 0.1, atol=1e-12)  # not 0.01 s (audit: 10x the memory)


def test_a_period_below_the_time_resolution_is_refused_with_both_numbers(cruise: bc.TrimPoint) -> None:
    tick = bc.Controller("tick", ["k"], ["theta"], ["de"], lambda x, u: x, lambda x, u: 0.0 * x, dt=1e-9)
    with pytest.raises(bc.ParameterError, match=r"dt = 1e-09 s is shorter than the time resolution of this 2 s run"):
        bc.simulate(cruise, 2.0, controllers=[tick])


def test_integrator_failure_on_the_first_slot_is_a_stopped_run(cruise: bc.TrimPoint) -> None:
    with pytest.warns(bc.SimulationStoppedWarning, match="integrator failed"):
        run = bc.simulate(cruise, 2.0, {"de": 0.01}, rtol=1e-20, atol=1e-20, method="cvodes")
    assert run.stopped.startswith("integrator failed after t = 0 s") and run.t.tolist() == [0.0]


def test_result_repr_is_one_line(cruise: bc.TrimPoint) -> None:
    run = bc.simulate(cruise, 2.0)
    assert repr(run) == "SimResult(t = 0 … 2 s, 201 samples, stopped=None)"


def test_numpy_scalars_and_bools_as_options(cruise: bc.TrimPoint) -> None:
    assert bc.simulate(cruise, 0.5, {"de": np.array(0.01)}, limits=np.bool_(True)).stopped is None
    with pytest.raises(TypeError, match="compiled = 'no' must be True or False"):
        bc.simulate(cruise, 0.5, compiled="no")
