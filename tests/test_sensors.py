"""Sensor blocks (`beaver_cas.sensors`): factories, FDC's preset, and delays, quantisers, moving averages
and noise in a closed-loop run.

Expected values come from outside the code under test: invariants of the run's own state history
(delayed signals), hand formulas (quantiser levels, the lag of a moving average of a ramp) and statistics
of seeded noise.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import beaver_cas as bc
from beaver_cas import actuators, sensors, signals
from conftest import STATE, sink


# -- the blocks, without a run --------------------------------------------------------------------
def test_sensor_factories_validate() -> None:
    with pytest.raises(ValueError, match="samples"):
        sensors.moving_average("H", 1, 0.01)
    with pytest.raises(ValueError, match="sigma"):
        sensors.noise("H", -1.0)
    with pytest.raises(ValueError, match="step"):
        sensors.quantizer("H", 0.0)
    assert sensors.quantizer("H", 1.0).outputs == ("H_meas",)
    assert sensors.noise("V", 0.1, output="V_noisy").outputs == ("V_noisy",)


@given(value=st.floats(-1e4, 1e4), step=st.floats(0.01, 100.0))
def test_quantizer_rounds_to_the_nearest_step(value: float, step: float) -> None:
    block = sensors.quantizer("H", step)
    _, g = block.function(ca.DM.zeros(0), ca.DM([value]))
    out = float(g)
    assert abs(out - value) <= step / 2 * (1 + 1e-12) + 1e-9
    assert abs(out / step - round(out / step)) <= 1e-9


def test_fdc_sensor_subsets() -> None:
    assert [b.outputs for b in sensors.fdc(("H",))] == [("H_meas",)]
    assert [b.outputs for b in sensors.fdc("V")] == [("V_meas",)]
    with pytest.raises(ValueError, match="alpha"):
        sensors.fdc(("alpha",))


# -- in a closed-loop run -------------------------------------------------------------------------
def test_sensor_delay_of_altitude(point: bc.TrimPoint) -> None:
    """H_meas(t) = H(t − 0.4) − H0 at sample instants (an invariant of the run's own state history)."""
    run = bc.simulate(
        point,
        6.0,
        {"de": signals.doublet(math.radians(-3.0), 0.5, 2.0)},
        controllers=[sensors.delay("H", 0.4), sink("H_meas")],
    )
    H = run["H"] - point.x[STATE["H"]]
    meas = run.signals["H_meas"]
    assert np.ptp(H) > 1.0  # the altitude moves
    assert np.allclose(run.t[40:] - run.t[:-40], 0.4, atol=1e-9)
    assert np.max(np.abs(meas[40:] - H[:-40])) <= 1e-9
    assert np.all(meas[:40] == 0.0)


def test_quantizer_steps(point: bc.TrimPoint) -> None:
    step = 4 * 0.3048
    run = bc.simulate(
        point,
        10.0,
        {"h_raw": signals.ramp(10.0, 0.0, 10.0)},
        controllers=[sensors.quantizer("h_raw", step), sink("h_raw_meas")],
    )
    raw, out = run.signals["h_raw"], run.signals["h_raw_meas"]
    levels = out / step
    assert np.max(np.abs(levels - np.round(levels))) <= 1e-12
    assert np.max(np.abs(out - raw)) <= step / 2 + 1e-12
    assert np.all(np.diff(out) >= 0.0)
    assert set(np.round(levels).astype(int)) == set(range(0, round(10.0 / step) + 1))


def test_moving_average_of_a_ramp_lags_half_the_window(point: bc.TrimPoint) -> None:
    n, Ts, slope = 5, 0.02, 0.3
    run = bc.simulate(
        point,
        2.0,
        {"ramp_in": signals.ramp(slope * 2.0, 0.0, 2.0)},
        controllers=[sensors.moving_average("ramp_in", n, Ts), sink("ramp_in_meas")],
    )
    t, out = run.t, run.signals["ramp_in_meas"]
    samples = (np.abs(t / Ts - np.round(t / Ts)) < 1e-7) & (t >= (n - 1) * Ts - 1e-9)
    assert np.max(np.abs(out[samples] - slope * (t[samples] - (n - 1) * Ts / 2))) <= 1e-12
    # held between samples
    between = t[~samples & (t > 0.1)]
    before = np.floor(between / Ts + 1e-9) * Ts
    assert np.max(np.abs(out[~samples & (t > 0.1)] - slope * (before - (n - 1) * Ts / 2))) <= 1e-12


def test_noise_sensor_sigma_and_seed(point: bc.TrimPoint) -> None:
    sigma, Ts = 0.5, 0.01
    kwargs = {"inputs": {"zero": 0.0}, "controllers": [sensors.noise("zero", sigma, Ts), sink("zero_meas")]}
    run = bc.simulate(point, 100.0, seed=7, **kwargs)
    noise = run.signals["zero_meas"]
    N = noise.size
    assert np.std(noise) == pytest.approx(sigma, rel=4.0 / math.sqrt(2 * N))
    assert abs(np.mean(noise)) <= 4.0 * sigma / math.sqrt(N)
    # white: lag-1 correlation of the samples within 4/sqrt(N) of zero
    assert abs(np.corrcoef(noise[:-1], noise[1:])[0, 1]) <= 4.0 / math.sqrt(N)
    again = bc.simulate(point, 100.0, seed=7, **kwargs)
    other = bc.simulate(point, 100.0, seed=8, **kwargs)
    assert np.array_equal(again.signals["zero_meas"], noise)
    assert not np.array_equal(other.signals["zero_meas"], noise)


def test_fdc_sensor_preset() -> None:
    preset = sensors.fdc()
    delays = {b.outputs[0]: (b.inputs[0], len(b.states) * b.dt) for b in preset}
    assert delays == {
        "H_meas": ("H", pytest.approx(0.4)),
        "Hdot_meas": ("Hdot", pytest.approx(0.8)),
        "V_meas": ("V", pytest.approx(0.4)),
    }
    for kind in ("quantizer", "moving_average"):
        chain = sensors.fdc(altitude_filter=kind)
        outs = {lab for b in chain for lab in b.outputs}
        assert {"H_meas", "Hdot_meas", "V_meas"} <= outs
        h = next(b for b in chain if b.outputs == ("H_meas",))
        assert h.inputs == ("H_delayed",)
    average = next(b for b in sensors.fdc(altitude_filter="moving_average") if b.outputs == ("H_meas",))
    assert average.dt == pytest.approx(0.033) and len(average.states) == 9
    with pytest.raises(ValueError, match="altitude_filter"):
        sensors.fdc(altitude_filter="kalman")


def test_fdc_sensor_preset_in_a_run(point: bc.TrimPoint) -> None:
    """H_meas, Hdot_meas, V_meas are the signals delayed by 0.4, 0.8, 0.4 s (deviations)."""
    sinks = [sink(lab) for lab in ("H_meas", "Hdot_meas", "V_meas")]
    run = bc.simulate(
        point,
        4.0,
        {"de": signals.pulse(math.radians(-2.0), 0.2, 1.0)},
        controllers=[*sensors.fdc(sample_time=0.01), *sinks],
    )
    for name, lag in (("H", 40), ("Hdot", 80), ("V", 40)):
        value = run[name] - (point.x[STATE[name]] if name in STATE else run[name][0])
        assert np.max(np.abs(run.signals[f"{name}_meas"][lag:] - value[:-lag])) <= 1e-9
        assert np.ptp(value) > 1e-3
    # The default samples every 0.05 s: exact at those instants, interpolated in between.
    coarse = bc.simulate(
        point, 4.0, {"de": signals.pulse(math.radians(-2.0), 0.2, 1.0)}, controllers=[*sensors.fdc(), *sinks]
    )
    at_samples = np.flatnonzero(np.abs(coarse.t / 0.05 - np.round(coarse.t / 0.05)) < 1e-9)
    for name, lag in (("H", 40), ("Hdot", 80), ("V", 40)):
        value = coarse[name] - (point.x[STATE[name]] if name in STATE else coarse[name][0])
        k = at_samples[at_samples >= lag]
        assert np.max(np.abs(coarse.signals[f"{name}_meas"][k] - value[k - lag])) <= 1e-9


def test_shift_registers_and_quantiser_steps_have_bounds() -> None:
    with pytest.raises(bc.ParameterError, match="needs 10000 samples, more than 5000"):
        actuators.delay("de", 100.0)
    with pytest.raises(bc.ParameterError, match="needs 99999 samples"):
        sensors.moving_average("theta", 100_000, 0.01)
    with pytest.raises(bc.ParameterError, match="u/step would overflow"):
        sensors.quantizer("theta", 1e-320)
